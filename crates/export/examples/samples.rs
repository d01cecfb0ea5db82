//! Writes sample exports (GLB, OBJ sequence, USDA, GIF, APNG) into a folder, for the
//! external checks in `tests/validate.sh` (Khronos glTF-Validator, usd-core).
//!
//! `cargo run -p inbetween-export --example samples -- OUT_DIR`

use export::{
    BezierKey, GltfCamera, GltfDocument, GltfMesh, GltfNode, MorphTarget, PointCache, Sampler,
    Track, TrackTarget, save_apng, save_gif, save_obj_sequence, save_point_cache,
};
use geom::{DQuat, DVec3, Mesh, Raster};
use std::path::PathBuf;

/// A document with every feature: a mesh with a morph target (weights STEP), a node with
/// LINEAR translation, CUBICSPLINE rotation and resampled scale, and an animated camera.
pub fn sample_document() -> GltfDocument {
    let cube = Mesh::unit_cube();
    let lifted: Vec<DVec3> = cube
        .positions
        .iter()
        .map(|p| if p.y > 0.0 { *p + DVec3::new(0.0, 0.5, 0.0) } else { *p })
        .collect();
    let sphere = Mesh::icosphere(0.5, 2);
    let mut doc = GltfDocument::new(24.0, 1.0);
    doc.meshes.push(GltfMesh {
        name: "cube".into(),
        mesh: cube,
        normals: true,
        targets: vec![MorphTarget { name: "lift".into(), positions: lifted }],
        weights: vec![0.0],
    });
    doc.meshes.push(GltfMesh {
        name: "ball".into(),
        mesh: sphere,
        normals: true,
        targets: vec![],
        weights: vec![],
    });
    doc.cameras.push(GltfCamera {
        name: "camera".into(),
        yfov: 40f64.to_radians(),
        aspect_ratio: Some(16.0 / 9.0),
        znear: 0.1,
        zfar: Some(100.0),
    });
    let mut cube_node = GltfNode::new("cube");
    cube_node.mesh = Some(0);
    let mut ball = GltfNode::new("ball");
    ball.mesh = Some(1);
    ball.translation = DVec3::new(1.5, 0.0, 0.0);
    cube_node.children.push(1);
    let mut cam = GltfNode::new("camera");
    cam.camera = Some(0);
    let eye = DVec3::new(3.0, 2.0, 5.0);
    cam.translation = eye;
    cam.rotation = GltfNode::look_at_rotation(eye, DVec3::ZERO, DVec3::Y);
    doc.nodes = vec![cube_node, ball, cam];
    doc.roots = vec![0, 2];
    doc.tracks.push(Track {
        node: 0,
        target: TrackTarget::Translation,
        sampler: Sampler::linear(
            vec![1.0, 13.0, 25.0],
            vec![0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0, 1.0, 0.0],
        ),
    });
    let q = |a: f64| {
        let q = DQuat::from_rotation_y(a);
        vec![q.x, q.y, q.z, q.w]
    };
    let key = |f: f64, a: f64, da: f64| BezierKey {
        frame: f,
        value: q(a),
        left: (f - 4.0, q(a - da)),
        right: (f + 4.0, q(a + da)),
    };
    doc.tracks.push(Track {
        node: 0,
        target: TrackTarget::Rotation,
        sampler: Sampler::from_bezier(&[
            key(1.0, 0.0, 0.1),
            key(13.0, 1.0, 0.1),
            key(25.0, 2.0, 0.1),
        ])
        .expect("handles at thirds"),
    });
    let frames: Vec<f64> = (1..=25).map(f64::from).collect();
    let scale: Vec<f64> = frames
        .iter()
        .flat_map(|f| {
            let s = 1.0 + 0.2 * (f * 0.3).sin();
            [s, 1.0 / s, s]
        })
        .collect();
    doc.tracks.push(Track {
        node: 1,
        target: TrackTarget::Scale,
        sampler: Sampler::resample_linear(&frames, &scale, 3, 1e-3, false).expect("samples"),
    });
    doc.tracks.push(Track {
        node: 0,
        target: TrackTarget::Weights,
        sampler: Sampler::step(vec![1.0, 7.0, 19.0], vec![0.0, 1.0, 0.25]),
    });
    doc.tracks.push(Track {
        node: 2,
        target: TrackTarget::Translation,
        sampler: Sampler::linear(vec![1.0, 25.0], vec![3.0, 2.0, 5.0, -3.0, 2.0, 5.0]),
    });
    doc
}

fn main() {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/export-samples".into()));
    std::fs::create_dir_all(&dir).expect("create output folder");
    let doc = sample_document();
    doc.save_glb(&dir.join("sample.glb")).expect("glb");
    // A static mesh only, and morph-only.
    let mut only_mesh = GltfDocument::new(30.0, 0.0);
    only_mesh.meshes.push(doc.meshes[1].clone());
    let mut n = GltfNode::new("ball");
    n.mesh = Some(0);
    only_mesh.nodes.push(n);
    only_mesh.roots.push(0);
    only_mesh.save_glb(&dir.join("static.glb")).expect("glb");
    // Sequences.
    let cube = Mesh::unit_cube();
    let frames: Vec<i64> = (1..=4).collect();
    let meshes: Vec<Mesh> = frames
        .iter()
        .map(|&f| {
            let mut m = cube.clone();
            for p in &mut m.positions {
                p.y *= 1.0 + 0.1 * f as f64;
            }
            m
        })
        .collect();
    save_obj_sequence(&dir, "mesh_####.obj", &frames, &meshes).expect("obj");
    let positions: Vec<Vec<DVec3>> = meshes.iter().map(|m| m.positions.clone()).collect();
    let fr: Vec<f64> = frames.iter().map(|&f| f as f64).collect();
    let cache =
        PointCache { name: "cube", mesh: &cube, frames: &fr, positions: &positions, fps: 24.0 };
    save_point_cache(&dir.join("cache.usda"), &cache).expect("usda");
    export::baked_morph_document("cube", &cube, &fr, &positions, 24.0)
        .expect("baked")
        .save_glb(&dir.join("baked.glb"))
        .expect("glb");
    let images: Vec<Raster> = (0..6)
        .map(|i| {
            let mut r = Raster::new(32, 24, [0.1, 0.1, 0.2, 1.0]).expect("size");
            for y in 8..16 {
                for x in 0..6 {
                    r.set(x + 4 * i, y, [1.0, 0.6, 0.2, 1.0]);
                }
            }
            r
        })
        .collect();
    save_gif(&dir.join("anim.gif"), &images, 24.0).expect("gif");
    save_apng(&dir.join("anim.png"), &images, 24.0).expect("apng");
    let (scene, frames) = scene_frames();
    export::scene_document(&scene, &frames)
        .expect("scene")
        .save_glb(&dir.join("scene.glb"))
        .expect("glb");
    println!("wrote samples to {}", dir.display());
}

/// A parent "rig" translating, a child "box" turning and deforming, an orbiting camera.
fn scene_frames() -> (scene::Scene, Vec<scene::Frame>) {
    use geom::DMat4;
    use std::sync::Arc;
    let mut b = scene::SceneBuilder::new();
    let rig = b.add_object("rig", scene::Span::default()).expect("new name");
    let bx = b.add_object("box", scene::Span::default()).expect("new name");
    if let Some(o) = b.object_mut(bx) {
        o.parent = Some(rig);
    }
    let scene = b.build().expect("valid scene");
    let frames = (1..=12)
        .map(|f| {
            let f = f as f64;
            let rig_m = DMat4::from_translation(DVec3::new(0.2 * f, 0.0, 0.0));
            let box_local = DMat4::from_rotation_y(0.3 * f);
            let mut mesh = Mesh::unit_cube();
            for p in &mut mesh.positions {
                p.y *= 1.0 + 0.05 * f;
            }
            let eye = DVec3::new(5.0 * (0.1 * f).sin(), 1.5, 5.0 * (0.1 * f).cos());
            scene::Frame {
                frame: f,
                time: f / 24.0,
                fps: 24.0,
                image_size: (640, 480),
                background: [0.0, 0.0, 0.0, 1.0],
                values: vec![],
                objects: vec![
                    scene::ObjectPose { local: rig_m, world: rig_m, geometry: None },
                    scene::ObjectPose {
                        local: box_local,
                        world: rig_m * box_local,
                        geometry: Some(Arc::new(mesh)),
                    },
                ],
                camera: Some(scene::CameraView {
                    object: scene::ObjectId::from_index(0),
                    eye,
                    target: Some(DVec3::ZERO),
                    view: DMat4::look_at_rh(eye, DVec3::ZERO, DVec3::Y),
                    fov_y: 0.7,
                    near: 0.1,
                    far: 100.0,
                }),
                outputs: vec![],
            }
        })
        .collect();
    (scene, frames)
}

//! glTF documents from evaluated scene frames ([`scene::Frame`]).

use crate::ExportError;
use crate::gltf::{
    GltfCamera, GltfDocument, GltfMesh, GltfNode, MorphTarget, Sampler, Track, TrackTarget,
};
use geom::{DMat4, DQuat, DVec3};
use std::sync::Arc;

/// A glTF document of a scene sampled at `frames` (evaluated frames, increasing):
///
/// - one node per scene object, in the object hierarchy, with the object's local `T·R·S` at
///   each frame as LINEAR translation / rotation / scale tracks (keys at every sampled frame,
///   exact there; keys that linear interpolation already reproduces to `1e-9` are dropped;
///   constant properties become the node's rest transform);
/// - an object's geometry as a mesh; when its points move (same topology), one morph target
///   per later frame with a LINEAR one-hot weight track (exact at every sampled frame);
/// - the active camera as a root node `camera` with its eye and view orientation sampled the
///   same way, and a perspective camera (field of view, near and far of the first frame,
///   aspect ratio of the image size).
///
/// Time 0 is the scene's first frame (`scene.settings.start`); frames before it are an error.
/// Errors: a mesh whose topology changes between frames ([`ExportError::TopologyChanges`]).
pub fn scene_document(
    scene: &scene::Scene,
    frames: &[scene::Frame],
) -> Result<GltfDocument, ExportError> {
    let first = frames.first().ok_or(ExportError::NoSamples)?;
    let fps = scene.settings.fps;
    let mut doc = GltfDocument::new(fps, scene.settings.start);
    let times: Vec<f64> = frames.iter().map(|f| f.frame).collect();
    let n_obj = scene.objects.len().min(first.objects.len());
    for (oi, obj) in scene.objects.iter().take(n_obj).enumerate() {
        let mut node = GltfNode::new(obj.name.clone());
        let poses: Vec<DMat4> =
            frames.iter().map(|f| f.objects.get(oi).map_or(DMat4::IDENTITY, |p| p.local)).collect();
        add_trs_tracks(&mut doc, oi, &mut node, &poses, &times)?;
        if let Some(mesh0) = first.objects[oi].geometry.as_ref() {
            let meshes: Vec<Option<&Arc<geom::Mesh>>> = frames
                .iter()
                .map(|f| f.objects.get(oi).and_then(|p| p.geometry.as_ref()))
                .collect();
            let same_topology = meshes.iter().all(|m| {
                m.is_some_and(|m| {
                    m.positions.len() == mesh0.positions.len() && m.raw_faces() == mesh0.raw_faces()
                })
            });
            if !same_topology {
                return Err(ExportError::TopologyChanges { object: obj.name.clone() });
            }
            let moving = meshes.iter().any(|m| m.is_some_and(|m| m.positions != mesh0.positions));
            let mesh_index = doc.meshes.len();
            let mut gm = GltfMesh {
                name: obj.name.clone(),
                mesh: (**mesh0).clone(),
                normals: true,
                targets: Vec::new(),
                weights: Vec::new(),
            };
            if moving {
                for (k, m) in meshes.iter().enumerate().skip(1) {
                    let m = m.ok_or(ExportError::NoSamples)?;
                    gm.targets.push(MorphTarget {
                        name: format!("frame_{}", crate::num::fmt_f64(times[k])),
                        positions: m.positions.clone(),
                    });
                }
                let n = gm.targets.len();
                gm.weights = vec![0.0; n];
                let mut values = vec![0.0; frames.len() * n];
                for k in 1..frames.len() {
                    values[k * n + (k - 1)] = 1.0;
                }
                doc.tracks.push(Track {
                    node: oi,
                    target: TrackTarget::Weights,
                    sampler: Sampler::linear(times.clone(), values),
                });
            }
            doc.meshes.push(gm);
            node.mesh = Some(mesh_index);
        }
        doc.nodes.push(node);
    }
    for (oi, obj) in scene.objects.iter().take(n_obj).enumerate() {
        match obj.parent {
            Some(p) if p.index() < n_obj => doc.nodes[p.index()].children.push(oi),
            _ => doc.roots.push(oi),
        }
    }
    if let Some(c0) = &first.camera {
        let ci = doc.nodes.len();
        let mut node = GltfNode::new("camera");
        let poses: Vec<DMat4> = frames
            .iter()
            .map(|f| f.camera.as_ref().map_or(c0.view.inverse(), |c| c.view.inverse()))
            .collect();
        add_trs_tracks(&mut doc, ci, &mut node, &poses, &times)?;
        let (w, h) = first.image_size;
        doc.cameras.push(GltfCamera {
            name: "camera".into(),
            yfov: c0.fov_y,
            aspect_ratio: (w > 0 && h > 0).then(|| w as f64 / h as f64),
            znear: c0.near,
            zfar: Some(c0.far),
        });
        node.camera = Some(0);
        doc.nodes.push(node);
        doc.roots.push(ci);
    }
    doc.validate()?;
    Ok(doc)
}

/// Rest transform and LINEAR tracks for a node from its matrices at each frame.
fn add_trs_tracks(
    doc: &mut GltfDocument,
    node_index: usize,
    node: &mut GltfNode,
    poses: &[DMat4],
    times: &[f64],
) -> Result<(), ExportError> {
    let mut t = Vec::with_capacity(poses.len() * 3);
    let mut r = Vec::with_capacity(poses.len() * 4);
    let mut s = Vec::with_capacity(poses.len() * 3);
    let mut prev: Option<DQuat> = None;
    for m in poses {
        let (scale, mut rot, tr) = m.to_scale_rotation_translation();
        if !(scale.is_finite() && rot.is_finite() && tr.is_finite()) {
            return Err(ExportError::NonFinite {
                what: "object transform",
                index: node_index,
                frame: 0,
            });
        }
        // Keep consecutive quaternions in one hemisphere (q and −q are the same rotation).
        if let Some(p) = prev
            && p.dot(rot) < 0.0
        {
            rot = -rot;
        }
        prev = Some(rot);
        t.extend([tr.x, tr.y, tr.z]);
        r.extend([rot.x, rot.y, rot.z, rot.w]);
        s.extend([scale.x, scale.y, scale.z]);
    }
    let constant = |v: &[f64], w: usize| v.chunks(w).all(|c| c == &v[..w]);
    node.translation = DVec3::new(t[0], t[1], t[2]);
    node.rotation = DQuat::from_xyzw(r[0], r[1], r[2], r[3]);
    node.scale = DVec3::new(s[0], s[1], s[2]);
    for (vals, w, target, rotation) in [
        (&t, 3, TrackTarget::Translation, false),
        (&r, 4, TrackTarget::Rotation, true),
        (&s, 3, TrackTarget::Scale, false),
    ] {
        if poses.len() > 1 && !constant(vals, w) {
            let sampler = Sampler::resample_linear(times, vals, w, 1e-9, rotation)?;
            doc.tracks.push(Track { node: node_index, target, sampler });
        }
    }
    Ok(())
}

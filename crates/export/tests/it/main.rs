//! Integration tests of inbetween-export: files are read back with independent decoders
//! (the `gltf` crate, `gif`, `png`) and compared with the inputs; samplers are checked
//! against closed forms.

use export::{
    BezierKey, ExportError, GltfCamera, GltfDocument, GltfMesh, GltfNode, Interp, MorphTarget,
    Sampler, Track, TrackTarget, VideoFormat, apng_delay, encode_apng, encode_gif,
    encode_video_with, find_in_path, gif_delays, write_glb,
};
use geom::{DQuat, DVec3, Mesh, Raster};
use test_support::assert_close;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("inbetween-export-it-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn doc_with_morph() -> GltfDocument {
    let cube = Mesh::unit_cube();
    let lifted: Vec<DVec3> =
        cube.positions.iter().map(|p| if p.y > 0.0 { *p + DVec3::Y * 0.5 } else { *p }).collect();
    let mut doc = GltfDocument::new(24.0, 1.0);
    doc.meshes.push(GltfMesh {
        name: "cube".into(),
        mesh: cube,
        normals: true,
        targets: vec![MorphTarget { name: "lift".into(), positions: lifted }],
        weights: vec![0.0],
    });
    doc.cameras.push(GltfCamera {
        name: "cam".into(),
        yfov: 0.7,
        aspect_ratio: Some(1.5),
        znear: 0.1,
        zfar: Some(50.0),
    });
    let mut n = GltfNode::new("cube");
    n.mesh = Some(0);
    let mut c = GltfNode::new("cam");
    c.camera = Some(0);
    c.translation = DVec3::new(0.0, 0.0, 4.0);
    doc.nodes = vec![n, c];
    doc.roots = vec![0, 1];
    doc.tracks.push(Track {
        node: 0,
        target: TrackTarget::Translation,
        sampler: Sampler::linear(
            vec![1.0, 25.0, 49.0],
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0],
        ),
    });
    doc.tracks.push(Track {
        node: 0,
        target: TrackTarget::Weights,
        sampler: Sampler::step(vec![1.0, 13.0], vec![0.0, 1.0]),
    });
    doc
}

#[test]
fn glb_reads_back_with_the_gltf_crate() {
    let doc = doc_with_morph();
    let bytes = doc.to_glb().unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, bytes.len());
    assert_eq!(bytes.len() % 4, 0);
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = g.blob.clone().unwrap();
    let mesh = g.meshes().next().unwrap();
    let extras = mesh.extras().as_ref().unwrap().get();
    assert_eq!(extras, r#"{"targetNames":["lift"]}"#);
    let prim = mesh.primitives().next().unwrap();
    let reader = prim.reader(|_| Some(&blob));
    let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    assert_eq!(pos.len(), 8);
    assert_eq!(pos[6], [0.5, 0.5, 0.5]);
    let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
    assert_eq!(idx.len(), 36); // 6 quads → 12 triangles
    let normals: Vec<[f32; 3]> = reader.read_normals().unwrap().collect();
    for n in normals {
        assert_close!((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt(), 1.0f32, 1e-6);
    }
    let mut targets = reader.read_morph_targets();
    let (tp, _, _) = targets.next().unwrap();
    let disp: Vec<[f32; 3]> = tp.unwrap().collect();
    assert_eq!(disp[6], [0.0, 0.5, 0.0]);
    assert_eq!(disp[0], [0.0, 0.0, 0.0]);
    // Animation: times in seconds from the start frame (frame 1 → 0 s, 25 → 1 s, 49 → 2 s).
    let anim = g.animations().next().unwrap();
    let channels: Vec<_> = anim.channels().collect();
    assert_eq!(channels.len(), 2);
    let r = channels[0].reader(|_| Some(&blob));
    let times: Vec<f32> = r.read_inputs().unwrap().collect();
    assert_eq!(times, vec![0.0, 1.0, 2.0]);
    match r.read_outputs().unwrap() {
        gltf::animation::util::ReadOutputs::Translations(t) => {
            assert_eq!(t.collect::<Vec<_>>()[2], [1.0, 1.0, 0.0])
        }
        _ => panic!("translation expected"),
    }
    assert_eq!(channels[1].sampler().interpolation(), gltf::animation::Interpolation::Step);
    let cam = g.cameras().next().unwrap();
    match cam.projection() {
        gltf::camera::Projection::Perspective(p) => {
            assert_eq!(p.yfov(), 0.7);
            assert_eq!(p.aspect_ratio(), Some(1.5));
        }
        _ => panic!("perspective expected"),
    }
}

#[test]
fn glb_container_pads_chunks() {
    let glb = write_glb(b"{}", &[1, 2, 3, 4, 5]);
    // 12 header + 8 + 4 (JSON "{}" + 2 spaces) + 8 + 8 (5 bytes + 3 zeros)
    assert_eq!(glb.len(), 40);
    assert_eq!(&glb[20..24], b"{}  ");
    assert_eq!(&glb[24..28], &8u32.to_le_bytes());
    assert_eq!(&glb[28..32], b"BIN\0");
    assert_eq!(&glb[37..40], &[0, 0, 0]);
}

/// Cubic Bézier value at parameter u.
fn bez(p: [f64; 4], u: f64) -> f64 {
    let v = 1.0 - u;
    v * v * v * p[0] + 3.0 * v * v * u * p[1] + 3.0 * v * u * u * p[2] + u * u * u * p[3]
}

#[test]
fn cubic_spline_from_thirds_handles_is_exact() {
    // Keys at 0, 6, 18 with handles at 1/3: the Bézier in time is x(u) = f0 + Δ·u, so the
    // value at frame f is bez(u = (f − f0)/Δ).
    let keys = vec![
        BezierKey {
            frame: 0.0,
            value: vec![0.0],
            left: (-2.0, vec![-1.0]),
            right: (2.0, vec![3.0]),
        },
        BezierKey {
            frame: 6.0,
            value: vec![5.0],
            left: (4.0, vec![6.0]),
            right: (10.0, vec![2.0]),
        },
        BezierKey {
            frame: 18.0,
            value: vec![-1.0],
            left: (14.0, vec![0.5]),
            right: (22.0, vec![-2.0]),
        },
    ];
    let s = Sampler::from_bezier(&keys).unwrap();
    assert_eq!(s.interpolation, Interp::CubicSpline);
    for i in 0..=60 {
        let f = 18.0 * i as f64 / 60.0;
        let expected = if f <= 6.0 {
            bez([0.0, 3.0, 6.0, 5.0], f / 6.0)
        } else {
            bez([5.0, 2.0, 0.5, -1.0], (f - 6.0) / 12.0)
        };
        assert_close!(s.eval(f, 1, false)[0], expected, 1e-12, "frame {f}");
    }
    let mut bad = keys.clone();
    bad[1].right.0 = 11.0;
    assert_eq!(Sampler::from_bezier(&bad), Err(ExportError::HandlesNotAtThirds { key: 1 }));
}

#[test]
fn resampling_stays_within_the_stated_error() {
    let frames: Vec<f64> = (0..=200).map(|i| i as f64 * 0.5).collect();
    let values: Vec<f64> = frames.iter().map(|f| (f * 0.1).sin() + 0.01 * f).collect();
    for tol in [1e-2, 1e-3, 1e-4] {
        let s = Sampler::resample_linear(&frames, &values, 1, tol, false).unwrap();
        assert!(s.frames.len() < frames.len());
        assert_eq!(s.frames[0], 0.0);
        assert_eq!(*s.frames.last().unwrap(), 100.0);
        for (f, v) in frames.iter().zip(&values) {
            assert!((s.eval(*f, 1, false)[0] - v).abs() <= tol, "tol {tol} at {f}");
        }
    }
    // A linear channel reduces to its two ends.
    let lin: Vec<f64> = frames.iter().map(|f| 2.0 * f - 1.0).collect();
    assert_eq!(Sampler::resample_linear(&frames, &lin, 1, 1e-9, false).unwrap().frames.len(), 2);
    // Rotations must fit both slerp (the spec, three.js) and normalised lerp (Blender's
    // importer): a one-radian turn keeps enough keys for both at every sample...
    let turn = |total: f64| -> Vec<f64> {
        frames
            .iter()
            .flat_map(|f| {
                let q = DQuat::from_rotation_y(f / 100.0 * total);
                [q.x, q.y, q.z, q.w]
            })
            .collect()
    };
    let nlerp_at = |s: &Sampler, f: f64| -> DQuat {
        let i = s.frames.partition_point(|x| *x <= f).clamp(1, s.frames.len() - 1);
        let (a, b) = (s.frames[i - 1], s.frames[i]);
        let t = ((f - a) / (b - a)).clamp(0.0, 1.0);
        let q = |k: usize| DQuat::from_slice(&s.values[4 * k..4 * k + 4]);
        let (qa, mut qb) = (q(i - 1), q(i));
        if qa.dot(qb) < 0.0 {
            qb = -qb;
        }
        (qa + (qb - qa) * t).normalize()
    };
    for tol in [1e-4, 1e-6] {
        let rot = turn(1.0);
        let s = Sampler::resample_linear(&frames, &rot, 4, tol, true).unwrap();
        assert!(s.frames.len() < frames.len(), "tol {tol}: {} keys", s.frames.len());
        for (k, f) in frames.iter().enumerate() {
            let want = DQuat::from_slice(&rot[4 * k..4 * k + 4]);
            let slerp = DQuat::from_slice(&s.eval(*f, 4, true));
            let nl = nlerp_at(&s, *f);
            for got in [slerp, nl] {
                let d = (got - want).length().min((got + want).length());
                assert!(d <= 2.0 * tol, "tol {tol} at {f}: {d}");
            }
        }
    }
    // ...and a tiny turn, where the two agree to 1e-9, needs only its ends.
    let s = Sampler::resample_linear(&frames, &turn(1e-3), 4, 1e-9, true).unwrap();
    assert_eq!(s.frames.len(), 2);
}

#[test]
fn bad_documents_are_rejected_before_writing() {
    let mut d = doc_with_morph();
    d.tracks[0].sampler.frames = vec![1.0, 1.0, 2.0];
    assert_eq!(d.to_glb().unwrap_err(), ExportError::TimesNotIncreasing { index: 1 });
    let mut d = doc_with_morph();
    d.tracks[0].sampler.frames[0] = 0.0;
    assert_eq!(d.to_glb().unwrap_err(), ExportError::BeforeStart { track: 0 });
    let mut d = doc_with_morph();
    d.nodes[0].children.push(0);
    assert_eq!(d.to_glb().unwrap_err(), ExportError::BadHierarchy { node: 0 });
    let mut d = doc_with_morph();
    d.tracks.push(Track {
        node: 1,
        target: TrackTarget::Weights,
        sampler: Sampler::step(vec![1.0], vec![1.0]),
    });
    assert_eq!(d.to_glb().unwrap_err(), ExportError::NoMorphTargets { track: 2 });
    let mut d = doc_with_morph();
    d.nodes[0].mesh = Some(5);
    assert_eq!(d.to_glb().unwrap_err(), ExportError::BadIndex { what: "mesh", index: 5, len: 1 });
    let mut d = doc_with_morph();
    d.fps = 0.0;
    assert_eq!(
        d.to_glb().unwrap_err().to_string(),
        "frames per second must be positive and finite, not 0"
    );
}

#[test]
fn camera_look_at_points_minus_z_at_the_target() {
    let eye = DVec3::new(3.0, 2.0, 5.0);
    let q = GltfNode::look_at_rotation(eye, DVec3::ZERO, DVec3::Y);
    let fwd = q * DVec3::NEG_Z;
    assert_close!(fwd.to_array(), (-eye).normalize().to_array(), 1e-12);
    assert!((q * DVec3::Y).y > 0.0);
}

fn frames(n: usize) -> Vec<Raster> {
    (0..n)
        .map(|i| {
            let mut r = Raster::new(20, 10, [0.0, 0.0, 0.0, 1.0]).unwrap();
            for x in 0..4 {
                r.set(x + 3 * i as u32, 4, [1.0, 0.5, 0.0, 1.0]);
            }
            r
        })
        .collect()
}

#[test]
fn gif_frames_decode_to_the_inputs() {
    let input = frames(5);
    let bytes = encode_gif(&input, 24.0).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(&bytes[..]).unwrap();
    let pal = dec.global_palette().unwrap().to_vec();
    assert_eq!(pal.len(), 2 * 3); // two colours, exact palette
    let (w, h) = (20usize, 10usize);
    let mut canvas = vec![[0u8; 3]; w * h];
    let mut k = 0;
    let delays = gif_delays(5, 24.0);
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.delay, delays[k]);
        if k > 0 {
            // Only the changed rectangle: row 4, columns 3(k−1) .. 3k+3.
            assert_eq!((f.top, f.height), (4, 1));
            assert!(f.width < 20);
        }
        for y in 0..f.height as usize {
            for x in 0..f.width as usize {
                let i = f.buffer[y * f.width as usize + x] as usize;
                canvas[(y + f.top as usize) * w + x + f.left as usize] =
                    [pal[3 * i], pal[3 * i + 1], pal[3 * i + 2]];
            }
        }
        let expected = input[k].to_rgba8();
        for (p, e) in canvas.iter().zip(expected.chunks_exact(4)) {
            assert_eq!(&p[..], &e[..3], "frame {k}");
        }
        k += 1;
    }
    assert_eq!(k, 5);
    assert_eq!(gif_delays(6, 24.0), vec![4, 4, 5, 4, 4, 4]);
    assert_eq!(gif_delays(24, 24.0).iter().map(|&d| d as u32).sum::<u32>(), 100);
}

#[test]
fn gif_with_many_colours_uses_one_quantised_palette() {
    let input: Vec<Raster> = (0..3)
        .map(|i| {
            let px = (0..64 * 64)
                .map(|k| [(k % 64) as f32 / 63.0, (k / 64) as f32 / 63.0, i as f32 / 2.0, 1.0])
                .collect();
            Raster::from_pixels(64, 64, px).unwrap()
        })
        .collect();
    let bytes = encode_gif(&input, 10.0).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(&bytes[..]).unwrap();
    assert_eq!(dec.global_palette().unwrap().len(), 256 * 3);
    let f = dec.read_next_frame().unwrap().unwrap();
    assert!(f.palette.is_none());
    // 12,288 colours in 256: a uniform 6 × 7 × 6 grid would leave a mean absolute error of
    // about 11 per channel; NeuQuant (sample factor 10) measured 17 here. Bound: 20.
    let exp = input[0].to_rgba8();
    assert_eq!(f.buffer.len(), exp.len());
    let mean: f64 = f
        .buffer
        .chunks_exact(4)
        .zip(exp.chunks_exact(4))
        .map(|(a, b)| (0..3).map(|c| (a[c] as f64 - b[c] as f64).abs()).sum::<f64>() / 3.0)
        .sum::<f64>()
        / (exp.len() / 4) as f64;
    assert!(mean < 20.0, "mean error {mean}");
}

#[test]
fn apng_decodes_to_the_inputs_with_exact_delays() {
    let input = frames(3);
    let bytes = encode_apng(&input, 24.0).unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = dec.read_info().unwrap();
    let actl = reader.info().animation_control().unwrap();
    assert_eq!(actl.num_frames, 3);
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    for f in &input {
        reader.next_frame(&mut buf).unwrap();
        let fc = reader.info().frame_control().unwrap();
        assert_eq!((fc.delay_num, fc.delay_den), (1, 24));
        assert_eq!(&buf[..], &f.to_rgba8()[..]);
    }
    assert_eq!(apng_delay(24.0), (1, 24));
    assert_eq!(apng_delay(30000.0 / 1001.0), (1001, 30000));
    assert_eq!(apng_delay(12.5), (2, 25));
}

#[test]
fn video_reports_missing_ffmpeg_with_an_install_hint() {
    let out = tmp("x.mp4");
    let e = encode_video_with(
        std::path::Path::new("/nonexistent/ffmpeg"),
        &out,
        &frames(2),
        24.0,
        VideoFormat::Mp4,
    )
    .unwrap_err();
    assert_eq!(e, ExportError::FfmpegNotFound);
    assert!(e.to_string().contains("apt-get install ffmpeg"));
    assert!(!out.exists() && !export::part_path(&out).exists());
    // PATH lookup finds executables only.
    let dir = tmp("bin");
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("tool");
    std::fs::write(&exe, "#!/bin/sh\n").unwrap();
    assert_eq!(find_in_path("tool", dir.as_os_str()), None);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
        let path = std::env::join_paths([std::path::Path::new("/nonexistent"), &dir]).unwrap();
        assert_eq!(find_in_path("tool", &path), Some(exe));
    }
}

#[test]
fn video_encodes_when_ffmpeg_is_present() {
    // Runs only where ffmpeg is installed (CI does not need it).
    let Some(ffmpeg) = export::find_ffmpeg() else { return };
    let input: Vec<Raster> =
        (0..6).map(|i| Raster::new(33, 17, [i as f32 / 6.0, 0.3, 0.6, 1.0]).unwrap()).collect();
    for (fmt, name, magic) in [
        (VideoFormat::Mp4, "v.mp4", &b"ftyp"[..]),
        (VideoFormat::WebM, "v.webm", &[0x1a, 0x45, 0xdf, 0xa3][..]),
    ] {
        let out = tmp(name);
        encode_video_with(&ffmpeg, &out, &input, 24.0, fmt).unwrap();
        let bytes = std::fs::read(&out).unwrap();
        let at = if fmt == VideoFormat::Mp4 { 4 } else { 0 };
        assert_eq!(&bytes[at..at + 4], magic, "{name}");
        // Deterministic: a second run gives the same bytes.
        encode_video_with(&ffmpeg, &out, &input, 24.0, fmt).unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), bytes, "{name}");
    }
}

/// A two-object scene (a parent "rig" and a child "box" whose mesh deforms) with a camera,
/// sampled at frames 1 to 4 by hand-made frames.
fn scene_and_frames() -> (scene::Scene, Vec<scene::Frame>) {
    use geom::DMat4;
    use std::sync::Arc;
    let mut b = scene::SceneBuilder::new();
    let rig = b.add_object("rig", scene::Span::default()).unwrap();
    let bx = b.add_object("box", scene::Span::default()).unwrap();
    b.object_mut(bx).unwrap().parent = Some(rig);
    let scene = b.build().unwrap();
    let frames = (1..=4)
        .map(|f| {
            let f = f as f64;
            let rig_m = DMat4::from_translation(DVec3::new(0.5 * f, 0.0, 0.0));
            let box_local = DMat4::from_rotation_y(0.2 * f);
            let mut mesh = Mesh::unit_cube();
            for p in &mut mesh.positions {
                p.y *= 1.0 + 0.1 * f;
            }
            let eye = DVec3::new(0.0, 1.0, 5.0 + f);
            scene::Frame {
                frame: f,
                time: f / 24.0,
                fps: 24.0,
                image_size: (64, 48),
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

#[test]
fn scene_frames_become_a_gltf_with_hierarchy_morphs_and_camera() {
    let (scene, frames) = scene_and_frames();
    let doc = export::scene_document(&scene, &frames).unwrap();
    assert_eq!(doc.nodes.len(), 3); // rig, box, camera
    assert_eq!(doc.nodes[0].children, vec![1]);
    assert_eq!(doc.roots, vec![0, 2]);
    // The deforming box: a morph target per later frame, one-hot weights.
    assert_eq!(doc.meshes[0].targets.len(), 3);
    let weights = doc.tracks.iter().find(|t| t.target == TrackTarget::Weights).unwrap();
    assert_eq!(weights.sampler.eval(3.0, 3, false), vec![0.0, 1.0, 0.0]);
    // The rig translates linearly: its track reduces to the two end keys, exact at frames.
    let tr =
        doc.tracks.iter().find(|t| t.node == 0 && t.target == TrackTarget::Translation).unwrap();
    assert_eq!(tr.sampler.frames, vec![1.0, 4.0]);
    assert_close!(tr.sampler.eval(3.0, 3, false), vec![1.5, 0.0, 0.0], 1e-12);
    // The camera node sits at the eye.
    let cam =
        doc.tracks.iter().find(|t| t.node == 2 && t.target == TrackTarget::Translation).unwrap();
    assert_close!(cam.sampler.eval(2.0, 3, false), vec![0.0, 1.0, 7.0], 1e-12);
    let bytes = doc.to_glb().unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    assert_eq!(g.nodes().count(), 3);
    assert_eq!(g.cameras().count(), 1);
    // Time 0 is the scene's first frame (1): frame 4 is 3/24 s.
    let anim = g.animations().next().unwrap();
    let blob = g.blob.clone().unwrap();
    let max_t = anim
        .channels()
        .flat_map(|c| c.reader(|_| Some(&blob)).read_inputs().unwrap().collect::<Vec<f32>>())
        .fold(0.0f32, f32::max);
    assert_close!(max_t, 3.0f32 / 24.0, 1e-7);
    // A topology change is refused with the object's name.
    let mut bad = frames.clone();
    bad[2].objects[1].geometry = Some(std::sync::Arc::new(Mesh::icosphere(1.0, 0)));
    assert_eq!(
        export::scene_document(&scene, &bad).unwrap_err(),
        ExportError::TopologyChanges { object: "box".into() }
    );
}

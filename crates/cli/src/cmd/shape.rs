//! `inbetween shape A B --method matching|star|axial|sphere|remesh --frames N -o DIR`: 3D shape
//! interpolation (§4.4) written as an OBJ sequence with one topology.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use geom::{DVec3, Mesh};
use shape::{
    ArapInterpolator, Axis, Interpolation, KeyShapes, SphereMap, SphereMapOptions, StarOptions,
    StarSampling, axial_sample, axial_triangles, merge, resample,
};

use crate::{Ctx, Failure};

/// How the correspondence is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Method {
    /// A and B already share one vertex–edge topology (§4.4.1).
    Matching,
    /// Both are star-shaped: rays from a kernel point (§4.4.2); the ends are approximated.
    Star,
    /// Axial slices along each object's automatic axis (§4.4.3); the ends are approximated.
    Axial,
    /// Certified sphere maps and the exact merged topology (§4.4.4); exact ends.
    Sphere,
    /// Compatible remeshing through the sphere maps: A's mesh carried onto B (compact; the
    /// last frame approximates B).
    Remesh,
}

/// How in-betweens are made from the two corresponding shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Interp {
    /// Vertex-by-vertex linear interpolation.
    Linear,
    /// As-rigid-as-possible (rotations and stretches per triangle, then a Poisson solve).
    Arap,
}

/// `inbetween shape ...`
#[derive(Args, Debug)]
pub(crate) struct ShapeCommand {
    /// The first shape (frame 1): .obj, .ply, .stl, .gltf or .glb.
    a: PathBuf,
    /// The last shape: .obj, .ply, .stl, .gltf or .glb.
    b: PathBuf,
    /// Correspondence method.
    #[arg(long, value_enum, default_value = "sphere")]
    method: Method,
    /// In-between interpolation.
    #[arg(long, value_enum, default_value = "linear")]
    interp: Interp,
    /// Number of frames written (at least 2; the first is A, the last B).
    #[arg(long, default_value_t = 30)]
    frames: usize,
    /// Output directory (created); frames are `frame_0001.obj` … .
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Star method: icosahedron subdivision level of the rays (10·4^L + 2 rays).
    #[arg(long, default_value_t = 5)]
    level: u32,
    /// Axial method: number of slices.
    #[arg(long, default_value_t = 64)]
    slices: usize,
    /// Axial method: rays per slice.
    #[arg(long, default_value_t = 64)]
    rays: usize,
    /// Outputs, comma-separated: `obj` (the frame sequence) and/or `glb` (`morph.glb`: the
    /// first frame with one morph target to the last and a weight animation over the frames
    /// at 24 fps; positions as 32-bit floats, as glTF requires).
    #[arg(long, default_value = "obj", value_delimiter = ',')]
    format: Vec<OutFormat>,
}

/// An output format of `inbetween shape`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum OutFormat {
    /// `frame_0001.obj` … (lossless coordinates).
    Obj,
    /// `morph.glb` with a morph target.
    Glb,
}

fn read(path: &Path) -> Result<Mesh, Failure> {
    Ok(inbetween_io::read_mesh(path)?.triangulated())
}

pub(crate) fn run(cmd: ShapeCommand, ctx: &Ctx) -> Result<(), Failure> {
    if cmd.frames < 2 {
        return Err(Failure::input(format!("--frames: must be at least 2, got {}", cmd.frames)));
    }
    if cmd.level > 8 {
        return Err(Failure::input(format!("--level: at most 8, got {}", cmd.level)));
    }
    let start = Instant::now();
    let a = read(&cmd.a)?;
    let b = read(&cmd.b)?;
    let name = |p: &Path| p.display().to_string();
    let (triangles, pa, pb): (Vec<[u32; 3]>, Vec<DVec3>, Vec<DVec3>) = match cmd.method {
        Method::Matching => {
            if a.vertex_count() != b.vertex_count() || a.triangles() != b.triangles() {
                return Err(Failure::input(format!(
                    "{} and {}: the meshes do not share one topology ({} vs {} vertices, {} vs {} triangles); use --method sphere",
                    name(&cmd.a),
                    name(&cmd.b),
                    a.vertex_count(),
                    b.vertex_count(),
                    a.triangles().len(),
                    b.triangles().len()
                )));
            }
            (a.triangles(), a.positions.clone(), b.positions.clone())
        }
        Method::Star => {
            let rays = StarSampling::new(StarOptions::DEFAULT.with_level(cmd.level));
            let (ha, ka) =
                rays.sample(&a).map_err(|e| Failure::input(format!("{}: {e}", name(&cmd.a))))?;
            let (hb, kb) =
                rays.sample(&b).map_err(|e| Failure::input(format!("{}: {e}", name(&cmd.b))))?;
            ctx.info(format!(
                "star: {} rays; kernel points {:?} (margin {:.3e}) and {:?} (margin {:.3e})",
                rays.rays.len(),
                ka.point.to_array(),
                ka.margin,
                kb.point.to_array(),
                kb.margin
            ));
            (rays.triangles.clone(), ha, hb)
        }
        Method::Axial => {
            let slice = |m: &Mesh, p: &Path| {
                Axis::automatic(m)
                    .and_then(|axis| axial_sample(m, &axis, cmd.slices, cmd.rays))
                    .map_err(|e| Failure::input(format!("{}: {e}", name(p))))
            };
            let sa = slice(&a, &cmd.a)?;
            let sb = slice(&b, &cmd.b)?;
            ctx.info(format!("axial: {} slices × {} rays", cmd.slices, cmd.rays));
            (axial_triangles(cmd.slices, cmd.rays), sa, sb)
        }
        Method::Remesh => {
            let map = |m: &Mesh, p: &Path| {
                SphereMap::new(m, SphereMapOptions::DEFAULT)
                    .map_err(|e| Failure::input(format!("{}: {e}", name(p))))
            };
            let sa = map(&a, &cmd.a)?;
            let sb = map(&b, &cmd.b)?;
            let pb = resample(&a, &sa, &b, &sb).map_err(|e| Failure::internal(e.to_string()))?;
            (a.triangles(), a.positions.clone(), pb)
        }
        Method::Sphere => {
            let map = |m: &Mesh, p: &Path| {
                SphereMap::new(m, SphereMapOptions::DEFAULT)
                    .map_err(|e| Failure::input(format!("{}: {e}", name(p))))
            };
            let sa = map(&a, &cmd.a)?;
            let sb = map(&b, &cmd.b)?;
            ctx.debug(format!(
                "sphere maps certified ({:?}, {:?}) after {:.2} s",
                sa.method,
                sb.method,
                start.elapsed().as_secs_f64()
            ));
            let m = merge(&a, &sa, &b, &sb).map_err(|e| Failure::internal(e.to_string()))?;
            ctx.info(format!(
                "merged topology: {} vertices, {} triangles, {} edge crossings",
                m.positions_a.len(),
                m.triangles.len(),
                m.crossings
            ));
            (m.triangles, m.positions_a, m.positions_b)
        }
    };
    let nv = pa.len();
    let keys = KeyShapes::from_triangles(triangles.clone(), nv, vec![pa, pb], vec![0.0, 1.0])
        .map_err(|e| Failure::internal(e.to_string()))?;
    let arap =
        match cmd.interp {
            Interp::Linear => None,
            Interp::Arap => Some(ArapInterpolator::new(keys.clone()).map_err(|e| {
                Failure::input(format!("{}: {e}; use --interp linear", name(&cmd.a)))
            })?),
        };
    std::fs::create_dir_all(&cmd.output).map_err(|e| {
        Failure::input(format!("{}: cannot create the directory: {e}", cmd.output.display()))
    })?;
    if cmd.format.contains(&OutFormat::Glb) {
        let path = cmd.output.join("morph.glb");
        let bytes = morph_glb(&triangles, &keys.key(0), &keys.key(1), cmd.frames)?;
        inbetween_io::write_atomic_bytes(&path, &bytes)?;
        ctx.info(format!("wrote {}", path.display()));
        if !cmd.format.contains(&OutFormat::Obj) {
            return Ok(());
        }
    }
    let times: Vec<f64> = (0..cmd.frames)
        .map(|i| if i + 1 == cmd.frames { 1.0 } else { i as f64 / (cmd.frames - 1) as f64 })
        .collect();
    let solved = arap.as_ref().map(|x| x.eval_many(&times, Interpolation::Linear));
    for (i, &t) in times.iter().enumerate() {
        let p = match &solved {
            None => keys.eval(t, Interpolation::Linear),
            Some(frames) => frames[i].clone(),
        };
        let mesh =
            Mesh::from_triangles(p, &triangles).map_err(|e| Failure::internal(e.to_string()))?;
        let path = cmd.output.join(format!("frame_{:04}.obj", i + 1));
        inbetween_io::obj::write(&path, &mesh)?;
    }
    ctx.info(format!(
        "wrote {} frames ({} vertices, {} triangles) to {} in {:.2} s",
        cmd.frames,
        nv,
        triangles.len(),
        cmd.output.display(),
        start.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// A binary glTF 2.0 file: one mesh (`base` positions, `triangles`), one morph target with
/// the displacements `target − base`, and an animation of its weight from 0 to 1 over
/// `frames` frames at 24 fps (linear).
fn morph_glb(
    triangles: &[[u32; 3]],
    base: &[DVec3],
    target: &[DVec3],
    frames: usize,
) -> Result<Vec<u8>, Failure> {
    let mut bin: Vec<u8> = Vec::new();
    let push_vec3 = |bin: &mut Vec<u8>, v: &[[f32; 3]]| {
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in v {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
                bin.extend_from_slice(&p[k].to_le_bytes());
            }
        }
        (lo, hi)
    };
    let pos: Vec<[f32; 3]> = base.iter().map(|p| p.as_vec3().to_array()).collect();
    let delta: Vec<[f32; 3]> =
        base.iter().zip(target).map(|(a, b)| (*b - *a).as_vec3().to_array()).collect();
    let (pmin, pmax) = push_vec3(&mut bin, &pos);
    let off_delta = bin.len();
    let (dmin, dmax) = push_vec3(&mut bin, &delta);
    let off_idx = bin.len();
    for t in triangles {
        for &i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let off_time = bin.len();
    let end = (frames.max(2) - 1) as f32 / 24.0;
    for x in [0.0f32, end] {
        bin.extend_from_slice(&x.to_le_bytes());
    }
    let off_w = bin.len();
    for x in [0.0f32, 1.0] {
        bin.extend_from_slice(&x.to_le_bytes());
    }
    let total = bin.len();
    let n = base.len();
    let json = serde_json::json!({
        "asset": { "version": "2.0", "generator": concat!("inbetween ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": "shape" }],
        "meshes": [{
            "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 2, "targets": [{ "POSITION": 1 }], "mode": 4 }],
            "weights": [0.0],
            "extras": { "targetNames": ["B"] }
        }],
        "buffers": [{ "byteLength": total }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": off_delta, "target": 34962 },
            { "buffer": 0, "byteOffset": off_delta, "byteLength": off_idx - off_delta, "target": 34962 },
            { "buffer": 0, "byteOffset": off_idx, "byteLength": off_time - off_idx, "target": 34963 },
            { "buffer": 0, "byteOffset": off_time, "byteLength": 8 },
            { "buffer": 0, "byteOffset": off_w, "byteLength": 8 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": pmin, "max": pmax },
            { "bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3", "min": dmin, "max": dmax },
            { "bufferView": 2, "componentType": 5125, "count": triangles.len() * 3, "type": "SCALAR" },
            { "bufferView": 3, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [end] },
            { "bufferView": 4, "componentType": 5126, "count": 2, "type": "SCALAR" }
        ],
        "animations": [{
            "name": "morph",
            "samplers": [{ "input": 3, "output": 4, "interpolation": "LINEAR" }],
            "channels": [{ "sampler": 0, "target": { "node": 0, "path": "weights" } }]
        }]
    });
    let mut js = serde_json::to_vec(&json).map_err(|e| Failure::internal(e.to_string()))?;
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let len = 12 + 8 + js.len() + 8 + bin.len();
    let len32 = u32::try_from(len).map_err(|_| {
        Failure::input(format!("morph.glb would be {len} bytes; glTF files are limited to 4 GiB"))
    })?;
    let mut out = Vec::with_capacity(len);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&len32.to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    Ok(out)
}

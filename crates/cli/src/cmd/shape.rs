//! `inbetween shape A B --method matching|star|axial|sphere|recursive|remesh --frames N -o DIR
//! [--landmarks pairs.json] [--format obj,glb]`: 3D shape interpolation (§4.4) written as an OBJ
//! sequence with one topology and/or a glTF file with a morph target.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use geom::{DVec3, Mesh};
use shape::{
    ArapInterpolator, Axis, Interpolation, KeyShapes, SphereMap, SphereMapOptions, StarOptions,
    StarSampling, axial_sample, axial_triangles, merge, recursive_subdivision, resample,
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
    /// Recursive subdivision (§4.4.5, Parent 1992): both objects split along corresponding
    /// paths until every piece is a triangle; exact ends, no sphere map.
    Recursive,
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
    /// Landmarks (`--method sphere|remesh|recursive`): a JSON list of up to 32
    /// `[vertex of A, vertex of B]` pairs (0-based; recursive needs at least 3); with
    /// `sphere` and `recursive` each pair becomes one shared vertex in every frame. Implies
    /// `--align`.
    #[arg(long, value_name = "FILE")]
    landmarks: Option<PathBuf>,
    /// Sphere and remesh methods: align B with A first (affine: least squares on 4 or more
    /// landmarks, otherwise bounding boxes), then rotate B's sphere map towards A's.
    #[arg(long)]
    align: bool,
    /// Outputs, comma-separated: `obj` (the frame sequence) and/or `glb` (`morph.glb`: with
    /// linear in-betweens the first frame plus one morph target `B` and a weight track over the
    /// frames at 24 fps; with ARAP one baked target per frame; 32-bit float positions, as glTF
    /// requires).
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

/// Most axial samples (`--slices × --rays`) per shape: 4 Mi points, about 100 MB per frame
/// (the star method's largest level, 8, has 655,362 rays).
const MAX_AXIAL_SAMPLES: usize = 1 << 22;

/// Most frames written.
const MAX_FRAMES: usize = 100_000;

/// Most frame vertices (`--frames` × the vertices of the common mesh) held in memory: 3 GB.
const MAX_FRAME_VERTICES: usize = 1 << 27;

/// Most landmark pairs accepted.
const MAX_LANDMARKS: usize = 32;

/// Reads `[[a, b], ...]` vertex pairs.
fn read_landmarks(path: &Path) -> Result<Vec<(u32, u32)>, Failure> {
    let bad = |what: String| Failure::input(format!("{}: {what}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let list = value.as_array().ok_or_else(|| bad("expected a list of [a, b] pairs".into()))?;
    if list.len() > MAX_LANDMARKS {
        return Err(bad(format!("{} landmark pairs; at most {MAX_LANDMARKS}", list.len())));
    }
    list.iter()
        .enumerate()
        .map(|(k, p)| {
            let pair = p.as_array().filter(|x| x.len() == 2);
            let idx =
                |i: usize| pair.and_then(|x| x[i].as_u64()).and_then(|v| u32::try_from(v).ok());
            match (idx(0), idx(1)) {
                (Some(a), Some(b)) => Ok((a, b)),
                _ => Err(bad(format!(
                    "landmark pair {k}: expected [vertex of A, vertex of B] (non-negative integers)"
                ))),
            }
        })
        .collect()
}

pub(crate) fn run(cmd: ShapeCommand, ctx: &Ctx) -> Result<(), Failure> {
    if cmd.frames < 2 {
        return Err(Failure::input(format!("--frames: must be at least 2, got {}", cmd.frames)));
    }
    if cmd.frames > MAX_FRAMES {
        return Err(Failure::input(format!(
            "--frames {}: at most {MAX_FRAMES}; write fewer frames",
            cmd.frames
        )));
    }
    if cmd.level > 8 {
        return Err(Failure::input(format!("--level: at most 8, got {}", cmd.level)));
    }
    if cmd.method == Method::Axial {
        if cmd.slices < 1 {
            return Err(Failure::input(format!("--slices: at least 1, got {}", cmd.slices)));
        }
        if cmd.rays < 3 {
            return Err(Failure::input(format!("--rays: at least 3, got {}", cmd.rays)));
        }
        if cmd.slices.saturating_mul(cmd.rays) > MAX_AXIAL_SAMPLES {
            return Err(Failure::input(format!(
                "--slices {} × --rays {}: at most {MAX_AXIAL_SAMPLES} samples per shape",
                cmd.slices, cmd.rays
            )));
        }
    }
    let start = Instant::now();
    let a = read(&cmd.a)?;
    let b = read(&cmd.b)?;
    let name = |p: &Path| p.display().to_string();
    let landmarks = match &cmd.landmarks {
        None => Vec::new(),
        Some(p) if matches!(cmd.method, Method::Recursive | Method::Sphere | Method::Remesh) => {
            let l = read_landmarks(p)?;
            shape::check_landmarks(&l, a.vertex_count(), b.vertex_count())
                .map_err(|e| Failure::input(format!("{}: {e}", p.display())))?;
            l
        }
        Some(p) => {
            return Err(Failure::input(format!(
                "{}: landmarks are supported by --method sphere, remesh and recursive",
                p.display()
            )));
        }
    };
    let landmark_name = cmd.landmarks.as_ref().map_or_else(|| name(&cmd.b), |p| name(p));
    // Sphere maps of A and of B (aligned and rotated towards A's when asked). With landmarks,
    // B's mesh may come back subdivided along the landmark paths (the same surface, B's
    // vertices first); the merge then uses that mesh.
    let maps = || -> Result<(SphereMap, Mesh, SphereMap), Failure> {
        let map = |m: &Mesh, p: &Path| {
            SphereMap::new(m, SphereMapOptions::DEFAULT)
                .map_err(|e| Failure::input(format!("{}: {e}", name(p))))
        };
        let sa = map(&a, &cmd.a)?;
        if !cmd.align && landmarks.is_empty() {
            return Ok((sa, b.clone(), map(&b, &cmd.b)?));
        }
        let fit = shape::affine_alignment(&a, &b, &landmarks);
        let b_aligned = fit.mesh(&b);
        let sb = map(&b_aligned, &cmd.b)?;
        let placed =
            shape::align_with_landmarks(&sa, &a, &b, &sb, &b_aligned.positions, &landmarks)
                .map_err(|e| Failure::input(format!("{landmark_name}: {e}")))?;
        if placed.subdivided {
            ctx.info(format!(
                "landmarks: B cut into landmark patches ({} vertices, {} added on its edges)",
                placed.mesh.vertex_count(),
                placed.mesh.vertex_count() - b.vertex_count()
            ));
        }
        Ok((sa, placed.mesh, placed.map))
    };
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
        Method::Recursive => {
            for (m, p) in [(&a, &cmd.a), (&b, &cmd.b)] {
                shape::check_closed_genus0(m)
                    .map_err(|e| Failure::input(format!("{}: {e}", name(p))))?;
            }
            let m = recursive_subdivision(&a, &b, &landmarks).map_err(|e| match e {
                shape::RecursiveError::Internal { .. } => Failure::internal(e.to_string()),
                _ => Failure::input(format!("{} / {}: {e}", name(&cmd.a), name(&cmd.b))),
            })?;
            ctx.info(format!(
                "recursive subdivision: {} vertices, {} triangles (A {} and B {} vertices)",
                m.positions_a.len(),
                m.triangles.len(),
                a.vertex_count(),
                b.vertex_count()
            ));
            (m.triangles, m.positions_a, m.positions_b)
        }
        Method::Remesh => {
            let (sa, b, sb) = maps()?;
            let pb = resample(&a, &sa, &b, &sb).map_err(|e| Failure::internal(e.to_string()))?;
            (a.triangles(), a.positions.clone(), pb)
        }
        Method::Sphere => {
            let (sa, b, sb) = maps()?;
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
    // Every frame is held in memory (the glTF writer needs them all): 24 bytes per vertex.
    if cmd.frames.saturating_mul(nv) > MAX_FRAME_VERTICES {
        return Err(Failure::input(format!(
            "--frames {}: {} frames of {nv} vertices exceed {MAX_FRAME_VERTICES} vertices in all; write fewer frames",
            cmd.frames, cmd.frames
        )));
    }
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
    let times: Vec<f64> = (0..cmd.frames)
        .map(|i| if i + 1 == cmd.frames { 1.0 } else { i as f64 / (cmd.frames - 1) as f64 })
        .collect();
    let frames: Vec<Vec<DVec3>> = match &arap {
        None => times.iter().map(|&t| keys.eval(t, Interpolation::Linear)).collect(),
        Some(x) => x.eval_many(&times, Interpolation::Linear),
    };
    if cmd.format.contains(&OutFormat::Obj) {
        for (i, p) in frames.iter().enumerate() {
            let mesh = Mesh::from_triangles(p.clone(), &triangles)
                .map_err(|e| Failure::internal(e.to_string()))?;
            let path = cmd.output.join(format!("frame_{:04}.obj", i + 1));
            inbetween_io::obj::write(&path, &mesh)?;
        }
    }
    if cmd.format.contains(&OutFormat::Glb) {
        let path = cmd.output.join("morph.glb");
        let doc = morph_document(&triangles, &frames, arap.is_none())?;
        doc.save_glb(&path).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
        ctx.info(format!("wrote {}", path.display()));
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

/// The glTF document of the morph (the export crate's writer): with linear in-betweens, the
/// first frame's mesh with one morph target `B` (the last frame) and a LINEAR weight track from
/// 0 to 1 over the frames, which replays every in-between exactly; with other in-betweens, the
/// frames baked as one target each ([`export::baked_morph_document`]). Frame 1 is time 0, 24 fps.
fn morph_document(
    triangles: &[[u32; 3]],
    frames: &[Vec<DVec3>],
    linear: bool,
) -> Result<export::GltfDocument, Failure> {
    let internal = |e: export::ExportError| Failure::internal(e.to_string());
    let first = frames.first().ok_or_else(|| Failure::internal("no frames"))?;
    let mesh = Mesh::from_triangles(first.clone(), triangles)
        .map_err(|e| Failure::internal(e.to_string()))?;
    let numbers: Vec<f64> = (1..=frames.len()).map(|f| f as f64).collect();
    if !linear {
        return export::baked_morph_document("shape", &mesh, &numbers, frames, FPS)
            .map_err(internal);
    }
    let last = frames.last().ok_or_else(|| Failure::internal("no frames"))?;
    let mut doc = export::GltfDocument::new(FPS, 1.0);
    doc.meshes.push(export::GltfMesh {
        name: "shape".into(),
        mesh,
        normals: false,
        targets: vec![export::MorphTarget { name: "B".into(), positions: last.clone() }],
        weights: vec![0.0],
    });
    let mut node = export::GltfNode::new("shape");
    node.mesh = Some(0);
    doc.nodes.push(node);
    doc.roots.push(0);
    doc.tracks.push(export::Track {
        node: 0,
        target: export::TrackTarget::Weights,
        sampler: export::Sampler::linear(vec![1.0, frames.len() as f64], vec![0.0, 1.0]),
    });
    Ok(doc)
}

/// Frame rate of `morph.glb`.
const FPS: f64 = 24.0;

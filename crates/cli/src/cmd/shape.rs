//! `inbetween shape A B --method matching|star|axial|sphere --frames N -o DIR`: 3D shape
//! interpolation (§4.4) written as an OBJ sequence with one topology.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use geom::{DVec3, Mesh};
use shape::{
    ArapInterpolator, Axis, Interpolation, KeyShapes, SphereMap, SphereMapOptions, StarOptions,
    StarSampling, axial_sample, axial_triangles, merge,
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

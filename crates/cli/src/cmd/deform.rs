//! `inbetween deform IN --spec deform.json -o OUT [--frames A-B]`: the deformers of §4.3.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::frames::parse_frame_list;
use crate::{Ctx, Failure};

/// `inbetween deform ...`
#[derive(Args, Debug)]
#[command(after_help = "\
The spec is {\"stages\": [ ... ]}, applied in order; each stage has a \"type\":
  lattice        FFD: origin/size or fit, rotation_deg, resolution, basis (bernstein, linear,
                 cardinal, catmull_rom, bspline; one or per axis), outside_policy, strength,
                 units, displacements [{index, delta}]  (the anchors' latspec.py schema)
  simple_deform  Blender's SimpleDeform: mode twist|bend|taper|stretch, angle (deg) or factor,
                 axis, limits, lock, origin {location, rotation_deg}
  pull           picking and pulling: seeds or seed_near, move, radius, falloff, k, metric
                 (euclidean, geodesic, edge_path, edge_hops), hops
  taper twist bend flare squash sine wave   global deformers with an optional frame
Any numeric field can be keyed: \"animate\": {\"angle\": [[1, 0], [24, 90]]}; with --frames
one file per frame is written (#### in OUT is replaced by the frame number).

Examples:
  inbetween deform bunny.obj --spec twist.json -o twisted.obj
  inbetween deform tube.ply --spec bend.json -o out/bend_####.obj --frames 1-24")]
pub(crate) struct DeformArgs {
    /// The input mesh: .obj, .ply, .stl, .gltf or .glb.
    input: PathBuf,
    /// The deformation spec (JSON).
    #[arg(long, value_name = "SPEC.json")]
    spec: PathBuf,
    /// The output mesh: .obj, .ply or .stl (vertex order equals the input's).
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
    /// Frames to write: `N`, `A-B` or a list such as `1-24,30,40-60x5` (needs `animate` keys).
    #[arg(long, value_name = "LIST")]
    frames: Option<String>,
    /// Write PLY and STL as ASCII text instead of binary.
    #[arg(long)]
    ascii: bool,
}

/// `out_####.obj` → `out_0007.obj`; without `#`, `out.obj` → `out_0007.obj`.
fn frame_path(pattern: &Path, frame: i64) -> PathBuf {
    let s = pattern.to_string_lossy();
    if let Some(start) = s.find('#') {
        let len = s[start..].chars().take_while(|c| *c == '#').count();
        let num = format!("{frame:0len$}");
        return PathBuf::from(format!("{}{}{}", &s[..start], num, &s[start + len..]));
    }
    let stem = pattern.file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = pattern.extension().map(|x| format!(".{}", x.to_string_lossy())).unwrap_or_default();
    pattern.with_file_name(format!("{stem}_{frame:04}{ext}"))
}

pub(crate) fn run(args: DeformArgs, ctx: &Ctx) -> Result<(), Failure> {
    inbetween_io::MeshFormat::from_path(&args.output)?;
    if args.input == args.output {
        return Err(Failure::input(format!(
            "{}: the output would overwrite the input",
            args.output.display()
        )));
    }
    let text = std::fs::read_to_string(&args.spec)
        .map_err(|e| Failure::input(format!("{}: cannot read: {e}", args.spec.display())))?;
    let spec = deform::Spec::from_json(&text)
        .map_err(|e| Failure::input(format!("{}: {e}", args.spec.display())))?;
    let mesh = inbetween_io::read_mesh(&args.input)?;
    let write = |path: &Path, spec: &deform::Spec| -> Result<(), Failure> {
        let pos = spec
            .apply(&mesh)
            .map_err(|e| Failure::input(format!("{}: {e}", args.spec.display())))?;
        let (idx, off) = mesh.raw_faces();
        let out = geom::Mesh::from_raw(pos, idx.to_vec(), off.to_vec())
            .map_err(|e| Failure::internal(format!("deformed mesh is invalid: {e}")))?;
        inbetween_io::write_mesh(path, &out, !args.ascii)?;
        Ok(())
    };
    match &args.frames {
        None => {
            write(&args.output, &spec)?;
            ctx.info(format!(
                "wrote {} ({} vertices, {} stages)",
                args.output.display(),
                mesh.vertex_count(),
                spec.stages().len()
            ));
        }
        Some(f) => {
            let frames = parse_frame_list("--frames", f)?;
            if let Some(dir) =
                frame_path(&args.output, frames[0]).parent().filter(|d| !d.as_os_str().is_empty())
            {
                std::fs::create_dir_all(dir).map_err(|e| {
                    Failure::input(format!("{}: cannot create the directory: {e}", dir.display()))
                })?;
            }
            if !spec.is_animated() {
                ctx.info("note: the spec has no \"animate\" keys; every frame is the same");
            }
            for &frame in &frames {
                let at = spec
                    .at_frame(frame as f64)
                    .map_err(|e| Failure::input(format!("{}: {e}", args.spec.display())))?;
                let path = frame_path(&args.output, frame);
                write(&path, &at)?;
                ctx.debug(format!("frame {frame}: wrote {}", path.display()));
            }
            ctx.info(format!("wrote {} frames ({f}) to {}", frames.len(), args.output.display()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_paths() {
        assert_eq!(frame_path(Path::new("out/f_####.obj"), 7), PathBuf::from("out/f_0007.obj"));
        assert_eq!(frame_path(Path::new("out/f.ply"), 12), PathBuf::from("out/f_0012.ply"));
    }
}

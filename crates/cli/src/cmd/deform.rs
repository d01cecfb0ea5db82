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
                 (euclidean, geodesic = Blender's connected, edge_path, edge_hops), hops,
                 blender_threads (geodesic: the CPU count of the Blender to agree with,
                 default this machine's; it matters from 1000 faces on)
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
    /// The output mesh: .obj, .ply, .stl, .glb or .gltf (vertex order equals the input's; glTF
    /// stores positions as 32-bit floats and polygons fan-triangulated).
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
        write_mesh(path, &out, !args.ascii)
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

/// Writes a mesh by extension: glTF through the export crate (`.glb` binary, `.gltf` JSON with
/// the buffer embedded as a base64 data URI), the rest through `inbetween_io`.
fn write_mesh(path: &Path, mesh: &geom::Mesh, binary: bool) -> Result<(), Failure> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext != "glb" && ext != "gltf" {
        return Ok(inbetween_io::write_mesh(path, mesh, binary)?);
    }
    let fail = |e: String| Failure::input(format!("{}: {e}", path.display()));
    let mut doc = export::GltfDocument::new(24.0, 1.0);
    doc.meshes.push(export::GltfMesh {
        name: "deformed".into(),
        mesh: mesh.clone(),
        normals: true,
        targets: Vec::new(),
        weights: Vec::new(),
    });
    let mut node = export::GltfNode::new("deformed");
    node.mesh = Some(0);
    doc.nodes.push(node);
    doc.roots.push(0);
    let glb = doc.to_glb().map_err(|e| fail(e.to_string()))?;
    let bytes = if ext == "glb" { glb } else { glb_to_gltf(&glb).map_err(fail)? };
    export::write_bytes_atomic(path, &bytes).map_err(|e| fail(e.to_string()))
}

/// The JSON form of a GLB: its JSON chunk with `buffers[0].uri` set to the BIN chunk as a
/// base64 data URI.
fn glb_to_gltf(glb: &[u8]) -> Result<Vec<u8>, String> {
    let u32_at = |o: usize| -> Result<usize, String> {
        let b = glb.get(o..o + 4).ok_or("truncated GLB")?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let json_len = u32_at(12)?;
    let json = glb.get(20..20 + json_len).ok_or("truncated GLB JSON chunk")?;
    let mut root: serde_json::Value =
        serde_json::from_slice(json).map_err(|e| format!("GLB JSON: {e}"))?;
    let bin_at = 20 + json_len;
    if glb.len() > bin_at + 8 {
        let bin_len = u32_at(bin_at)?;
        let bin = glb.get(bin_at + 8..bin_at + 8 + bin_len).ok_or("truncated GLB BIN chunk")?;
        if let Some(buf) = root.get_mut("buffers").and_then(|b| b.get_mut(0)) {
            buf["uri"] = serde_json::Value::String(format!(
                "data:application/octet-stream;base64,{}",
                base64(bin)
            ));
        }
    }
    serde_json::to_vec_pretty(&root).map_err(|e| e.to_string())
}

/// Standard base64 with padding (RFC 4648 §4).
fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_paths() {
        assert_eq!(frame_path(Path::new("out/f_####.obj"), 7), PathBuf::from("out/f_0007.obj"));
        assert_eq!(frame_path(Path::new("out/f.ply"), 12), PathBuf::from("out/f_0012.ply"));
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in
            [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foobar", "Zm9vYmFy")]
        {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}

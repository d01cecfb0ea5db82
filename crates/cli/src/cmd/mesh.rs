//! `inbetween mesh info|convert`.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Subcommand;
use inbetween_io::fmt_f64;

use crate::output::print;
use crate::{Ctx, Failure};

/// `inbetween mesh ...`
#[derive(Subcommand, Debug)]
pub(crate) enum MeshCommand {
    /// Print counts, bounds, closed/manifold/genus and volume of a mesh file.
    Info {
        /// An .obj, .ply, .stl, .gltf or .glb file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Convert a mesh between formats (chosen by the extensions).
    Convert {
        /// The input: .obj, .ply, .stl, .gltf or .glb.
        input: PathBuf,
        /// The output: .obj, .ply or .stl.
        output: PathBuf,
        /// Write PLY and STL as ASCII text (lossless numbers) instead of binary.
        #[arg(long)]
        ascii: bool,
    },
}

pub(crate) fn run(cmd: MeshCommand, ctx: &Ctx) -> Result<(), Failure> {
    match cmd {
        MeshCommand::Info { file, json } => info(&file, json),
        MeshCommand::Convert { input, output, ascii } => {
            // Refuse an unknown output format before reading anything.
            inbetween_io::MeshFormat::from_path(&output)?;
            if input == output {
                return Err(Failure::input(format!(
                    "{}: the output would overwrite the input",
                    output.display()
                )));
            }
            let mesh = inbetween_io::read_mesh(&input)?;
            ctx.debug(format!("read {}", input.display()));
            inbetween_io::write_mesh(&output, &mesh, !ascii)?;
            ctx.info(format!(
                "wrote {} ({} vertices, {} faces)",
                output.display(),
                mesh.vertex_count(),
                mesh.face_count()
            ));
            Ok(())
        }
    }
}

fn info(file: &std::path::Path, json: bool) -> Result<(), Failure> {
    let mesh = inbetween_io::read_mesh(file)?;
    let t = mesh.topology();
    let b = mesh.aabb();
    let volume = mesh.signed_volume();
    let area = mesh.area();
    let triangles = mesh.triangles().len();
    let genus = t.genus();
    let mut s = String::new();
    let v3 = |v: geom::DVec3| format!("[{}, {}, {}]", fmt_f64(v.x), fmt_f64(v.y), fmt_f64(v.z));
    if json {
        let obj = serde_json::json!({
            "file": file.display().to_string(),
            "vertices": t.vertices,
            "faces": t.faces,
            "triangles": triangles,
            "edges": t.edges,
            "boundary_edges": t.boundary_edges,
            "non_manifold_edges": t.non_manifold_edges,
            "inconsistent_edges": t.inconsistent_edges,
            "isolated_vertices": t.isolated_vertices,
            "components": t.components,
            "closed": t.is_closed(),
            "manifold": t.is_manifold(),
            "euler_characteristic": t.euler_characteristic,
            "genus": genus,
            "bounds": { "min": b.min.to_array(), "max": b.max.to_array(), "size": b.size().to_array() },
            "volume": if t.is_closed() { Some(volume) } else { None },
            "area": area,
        });
        let _ = writeln!(
            s,
            "{}",
            serde_json::to_string_pretty(&obj).map_err(|e| Failure::internal(e.to_string()))?
        );
    } else {
        let _ = writeln!(s, "file:        {}", file.display());
        let _ = writeln!(s, "vertices:    {}", t.vertices);
        let _ = writeln!(s, "faces:       {} ({triangles} triangles)", t.faces);
        let _ = writeln!(s, "edges:       {}", t.edges);
        let _ = writeln!(s, "components:  {}", t.components);
        let _ = writeln!(s, "bounds min:  {}", v3(b.min));
        let _ = writeln!(s, "bounds max:  {}", v3(b.max));
        let _ = writeln!(s, "size:        {}", v3(b.size()));
        let _ = writeln!(
            s,
            "closed:      {}{}",
            if t.is_closed() { "yes" } else { "no" },
            if t.boundary_edges > 0 {
                format!(" ({} boundary edges)", t.boundary_edges)
            } else {
                String::new()
            }
        );
        let mut why = Vec::new();
        if t.non_manifold_edges > 0 {
            why.push(format!("{} edges with 3+ faces", t.non_manifold_edges));
        }
        if t.inconsistent_edges > 0 {
            why.push(format!("{} inconsistently oriented edges", t.inconsistent_edges));
        }
        let _ = writeln!(
            s,
            "manifold:    {}{}",
            if t.is_manifold() { "yes" } else { "no" },
            if why.is_empty() { String::new() } else { format!(" ({})", why.join(", ")) }
        );
        let _ = writeln!(s, "euler (χ):   {}", t.euler_characteristic);
        let _ = writeln!(
            s,
            "genus:       {}",
            genus.map_or("n/a (not a closed manifold)".to_string(), |g| g.to_string())
        );
        if t.is_closed() {
            let note = if volume < 0.0 { " (negative: the faces point inward)" } else { "" };
            let _ = writeln!(s, "volume:      {}{note}", fmt_f64(volume));
        } else {
            let _ = writeln!(s, "volume:      n/a (open mesh)");
        }
        let _ = writeln!(s, "area:        {}", fmt_f64(area));
    }
    print(&s)
}

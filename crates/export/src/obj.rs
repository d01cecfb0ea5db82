//! Wavefront OBJ meshes and OBJ sequences (one file per frame), numbers written losslessly.

use crate::ExportError;
use crate::atomic::write_atomic;
use crate::num::fmt_f64;
use crate::pattern::frame_path;
use geom::Mesh;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `mesh` as OBJ text: one `v x y z` line per vertex (shortest round-trip decimals, so
/// reading the file back gives the same `f64` positions) and one `f` line per polygon with
/// 1-based indices. `name`, when given, becomes an `o` line.
pub fn write_obj(w: &mut dyn Write, mesh: &Mesh, name: Option<&str>) -> std::io::Result<()> {
    writeln!(w, "# inbetween")?;
    if let Some(n) = name {
        writeln!(w, "o {n}")?;
    }
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", fmt_f64(p.x), fmt_f64(p.y), fmt_f64(p.z))?;
    }
    for f in mesh.faces() {
        write!(w, "f")?;
        for &i in f {
            write!(w, " {}", i + 1)?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// Writes one mesh to `path` atomically (see [`write_obj`]).
pub fn save_obj(path: &Path, mesh: &Mesh) -> Result<(), ExportError> {
    check_finite(mesh, 0)?;
    write_atomic(path, |w| write_obj(w, mesh, None)).map_err(|e| ExportError::io(path, e))
}

/// Writes an OBJ sequence: frame `frames[i]` of `meshes[i]` goes to
/// [`frame_path`]`(pattern, frames[i])` inside `dir`. Returns the paths written.
pub fn save_obj_sequence(
    dir: &Path,
    pattern: &str,
    frames: &[i64],
    meshes: &[Mesh],
) -> Result<Vec<PathBuf>, ExportError> {
    if frames.len() != meshes.len() {
        return Err(ExportError::LengthMismatch {
            what: "frames and meshes",
            expected: frames.len(),
            got: meshes.len(),
        });
    }
    let mut out = Vec::with_capacity(frames.len());
    for (i, (&f, m)) in frames.iter().zip(meshes).enumerate() {
        check_finite(m, i)?;
        let path = dir.join(frame_path(pattern, f));
        write_atomic(&path, |w| write_obj(w, m, None)).map_err(|e| ExportError::io(&path, e))?;
        out.push(path);
    }
    Ok(out)
}

pub(crate) fn check_finite(mesh: &Mesh, frame: usize) -> Result<(), ExportError> {
    match mesh.positions.iter().position(|p| !p.is_finite()) {
        Some(vertex) => Err(ExportError::NonFinite { what: "vertex", index: vertex, frame }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::DVec3;

    #[test]
    fn obj_text_round_trips_positions_exactly() {
        let mut m = Mesh::unit_cube();
        m.positions[0] = DVec3::new(0.1, -1.0 / 3.0, 1e-17);
        let mut buf = Vec::new();
        write_obj(&mut buf, &m, Some("cube")).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let vs: Vec<DVec3> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
                DVec3::new(c[0], c[1], c[2])
            })
            .collect();
        assert_eq!(vs, m.positions);
        assert!(text.contains("\nf 1 4 3 2\n"));
        assert!(text.contains("o cube"));
    }
}

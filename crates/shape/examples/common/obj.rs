//! OBJ reading and writing shared by the development probes (not an example itself), through
//! `inbetween_io` as the CLI reads and writes meshes.

use std::path::Path;

use geom::{DVec3, Mesh};

/// Reads an OBJ file, its polygons fanned into triangles; panics on bad input.
pub(crate) fn read_obj(path: &str) -> Mesh {
    let m = inbetween_io::read_mesh(Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    Mesh::from_triangles(m.positions.clone(), &m.triangles()).expect("valid mesh")
}

/// Writes positions and triangles as an OBJ file (shortest round-trip numbers).
pub(crate) fn write_obj(path: &str, p: &[DVec3], t: &[[u32; 3]]) {
    let mesh = Mesh::from_triangles(p.to_vec(), t).expect("valid mesh");
    inbetween_io::write_mesh(Path::new(path), &mesh, false).unwrap_or_else(|e| panic!("{e}"));
}

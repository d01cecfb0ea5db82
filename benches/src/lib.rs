//! Shared fixtures for the criterion benches: deterministic test meshes and temp files.

use std::path::PathBuf;

use geom::Mesh;

/// An icosphere with at least `min_triangles` triangles (20·4ⁿ).
pub fn icosphere_with(min_triangles: usize) -> Mesh {
    let mut n = 0;
    while 20 * 4usize.pow(n) < min_triangles {
        n += 1;
    }
    Mesh::icosphere(1.0, n)
}

/// A path in the temp directory, unique to this process.
pub fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("inbetween-bench-{}-{name}", std::process::id()))
}

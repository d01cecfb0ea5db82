//! OBJ reading and writing shared by the development probes (not an example itself).

use geom::{DVec3, Mesh};

/// Reads the vertices and faces (fanned into triangles) of an OBJ file; panics on bad input.
pub(crate) fn read_obj(path: &str) -> Mesh {
    let text = std::fs::read_to_string(path).expect("readable OBJ");
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|s| s.parse().expect("number")).collect();
                v.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|s| s.split('/').next().unwrap().parse::<u32>().expect("index") - 1)
                    .collect();
                for k in 1..idx.len() - 1 {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Mesh::from_triangles(v, &f).expect("valid mesh")
}

/// Writes positions and triangles as an OBJ file (shortest round-trip numbers).
pub(crate) fn write_obj(path: &str, p: &[DVec3], t: &[[u32; 3]]) {
    use std::fmt::Write;
    let mut s = String::new();
    for v in p {
        writeln!(s, "v {:?} {:?} {:?}", v.x, v.y, v.z).unwrap();
    }
    for f in t {
        writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

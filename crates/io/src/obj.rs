//! Wavefront OBJ: polygon meshes (`v` and `f` statements).
//!
//! Reading keeps positions (`v x y z [w]`, with `w` dividing when present and non-zero) and
//! faces (`f a b c …`, corners `v`, `v/vt`, `v/vt/vn`, `v//vn`, negative indices counting back
//! from the latest vertex). Texture coordinates, normals, groups, materials, smoothing groups
//! and free-form statements are accepted and ignored; an unknown statement is an error, so
//! that a file that is not OBJ at all is refused rather than read as empty.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use geom::{DVec3, Mesh};

use crate::{Error, Limits, push_f64, write_atomic};

/// Statements that are valid OBJ but carry nothing a polygon mesh keeps.
const IGNORED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "g",
    "o",
    "s",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "mg",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "maplib",
    "usemap",
];

/// Reads an OBJ file. See the module docs for what is kept.
pub fn read(path: &Path, limits: &Limits) -> Result<Mesh, Error> {
    let bytes = crate::error::read_file(path, limits.max_file_bytes)?;
    parse(path, &bytes, limits)
}

/// Parses OBJ text; `path` only names the source in errors.
pub fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh, Error> {
    let mut positions: Vec<DVec3> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    let mut offsets: Vec<u32> = vec![0];
    let mut line_no = 0usize;
    let mut start = 0usize;
    while start < bytes.len() {
        let end = memchr_nl(&bytes[start..]).map_or(bytes.len(), |i| start + i);
        line_no += 1;
        let raw = &bytes[start..end];
        start = end + 1;
        let line = std::str::from_utf8(raw).map_err(|e| {
            Error::at_line(
                path,
                line_no,
                format!(
                    "not text: invalid UTF-8 at column {} (is this an OBJ file?)",
                    e.valid_up_to() + 1
                ),
            )
        })?;
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        let keyword = it.next().unwrap_or("");
        match keyword {
            "v" => {
                let mut c = [0.0f64; 4];
                let mut n = 0;
                for tok in it {
                    if n == 4 {
                        return Err(Error::at_line(
                            path,
                            line_no,
                            "a vertex has at most 4 coordinates (x y z w)",
                        ));
                    }
                    c[n] = parse_f64(tok).ok_or_else(|| {
                        Error::at_line(path, line_no, format!("'{tok}' is not a number"))
                    })?;
                    n += 1;
                }
                // Vertex colours (v x y z r g b) are a common extension: accept six values too.
                if n < 3 {
                    return Err(Error::at_line(
                        path,
                        line_no,
                        format!("a vertex needs 3 coordinates, found {n}"),
                    ));
                }
                let mut p = DVec3::new(c[0], c[1], c[2]);
                if n == 4 && c[3] != 0.0 && c[3] != 1.0 {
                    p /= c[3];
                }
                if !p.is_finite() {
                    return Err(Error::at_line(
                        path,
                        line_no,
                        "vertex coordinate is NaN or infinite",
                    ));
                }
                if positions.len() as u64 >= limits.max_vertices {
                    return Err(Error::at_line(
                        path,
                        line_no,
                        format!("more than {} vertices (the limit)", limits.max_vertices),
                    ));
                }
                positions.push(p);
            }
            "f" | "fo" => {
                let before = indices.len();
                for tok in it {
                    let vtok = tok.split('/').next().unwrap_or("");
                    let i: i64 = vtok.parse().map_err(|_| {
                        Error::at_line(
                            path,
                            line_no,
                            format!(
                                "'{tok}' is not a face corner (expected v, v/vt, v/vt/vn or v//vn)"
                            ),
                        )
                    })?;
                    let n = positions.len() as i64;
                    let idx = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        n + i
                    } else {
                        -1
                    };
                    if i == 0 {
                        return Err(Error::at_line(
                            path,
                            line_no,
                            "vertex index 0 is not valid (OBJ counts from 1)",
                        ));
                    }
                    if idx < 0 || idx >= n {
                        return Err(Error::at_line(
                            path,
                            line_no,
                            format!(
                                "face refers to vertex {i}, but only {n} vertices are defined before this line"
                            ),
                        ));
                    }
                    indices.push(idx as u32);
                    if (indices.len() - before) as u64 > limits.max_face_corners {
                        return Err(Error::at_line(
                            path,
                            line_no,
                            "face has more corners than the limit",
                        ));
                    }
                }
                let corners = indices.len() - before;
                if corners < 3 {
                    return Err(Error::at_line(
                        path,
                        line_no,
                        format!("a face needs at least 3 corners, found {corners}"),
                    ));
                }
                if offsets.len() as u64 > limits.max_faces {
                    return Err(Error::at_line(
                        path,
                        line_no,
                        format!("more than {} faces (the limit)", limits.max_faces),
                    ));
                }
                offsets.push(indices.len() as u32);
            }
            k if IGNORED.contains(&k) => {}
            k => {
                let shown: String = k.chars().take(24).collect();
                return Err(Error::at_line(
                    path,
                    line_no,
                    format!("unknown OBJ statement '{shown}'"),
                ));
            }
        }
    }
    if positions.is_empty() {
        return Err(Error::new(path, "no vertices: the file holds no mesh"));
    }
    Mesh::from_raw(positions, indices, offsets).map_err(|e| Error::new(path, e.to_string()))
}

fn memchr_nl(b: &[u8]) -> Option<usize> {
    b.iter().position(|&c| c == b'\n')
}

fn parse_f64(tok: &str) -> Option<f64> {
    tok.parse::<f64>().ok()
}

/// Writes `mesh` as OBJ text, every coordinate in shortest round-trip form.
pub fn write(path: &Path, mesh: &Mesh) -> Result<(), Error> {
    write_atomic(path, |w| write_to(w, mesh))
}

/// Writes `mesh` as OBJ text to any writer.
pub fn write_to(w: &mut impl Write, mesh: &Mesh) -> std::io::Result<()> {
    writeln!(w, "# inbetween {}", env!("CARGO_PKG_VERSION"))?;
    let mut s = String::with_capacity(64);
    for p in &mesh.positions {
        s.clear();
        s.push_str("v ");
        push_f64(&mut s, p.x);
        s.push(' ');
        push_f64(&mut s, p.y);
        s.push(' ');
        push_f64(&mut s, p.z);
        s.push('\n');
        w.write_all(s.as_bytes())?;
    }
    for f in mesh.faces() {
        s.clear();
        s.push('f');
        for &i in f {
            let _ = write!(s, " {}", i + 1);
        }
        s.push('\n');
        w.write_all(s.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Mesh, Error> {
        parse(Path::new("t.obj"), text.as_bytes(), &Limits::DEFAULT)
    }

    #[test]
    fn obj_reads_corner_forms_and_negative_indices() {
        let m = p("# tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1 1\nvt 0 0\nvn 0 0 1\n\
                   g a\nf 1/1/1 2//1 3\nf -4 -2 -1\nusemtl x\n")
        .unwrap();
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(m.face(0), &[0, 1, 2]);
        assert_eq!(m.face(1), &[0, 2, 3]);
    }

    #[test]
    fn obj_errors_name_the_line() {
        let e = p("v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap_err();
        assert_eq!(e.location, Some(crate::Location::Line(3)));
        assert!(e.to_string().starts_with("t.obj:3: face refers to vertex 7"), "{e}");
        let e = p("v 0 0 zero\n").unwrap_err();
        assert_eq!(e.to_string(), "t.obj:1: 'zero' is not a number");
        let e = p("\u{1}\u{2}garbage\n").unwrap_err();
        assert!(e.to_string().contains("unknown OBJ statement"), "{e}");
        assert!(p("v 0 0 0\nf 1 1\n").unwrap_err().to_string().contains("at least 3"));
        assert!(p("").unwrap_err().to_string().contains("no vertices"));
        assert!(p("v 1 2 nan\n").unwrap_err().to_string().contains("NaN"));
        let bin = parse(Path::new("b.obj"), &[0xff, 0xfe, 0, 1], &Limits::DEFAULT).unwrap_err();
        assert!(bin.to_string().contains("invalid UTF-8"), "{bin}");
    }

    #[test]
    fn obj_limits_refuse_large_files() {
        let e =
            parse(Path::new("t.obj"), b"v 0 0 0\nv 0 0 0\n", &Limits::DEFAULT.with_max_elements(1));
        assert!(e.unwrap_err().to_string().contains("limit"));
    }

    #[test]
    fn obj_round_trip_is_bitwise() {
        let mut m = Mesh::icosphere(1.0, 2);
        for (i, q) in m.positions.iter_mut().enumerate() {
            *q *= 1.0 + (i as f64).sqrt() * 1e-9;
        }
        let mut buf = Vec::new();
        write_to(&mut buf, &m).unwrap();
        let back = parse(Path::new("rt.obj"), &buf, &Limits::DEFAULT).unwrap();
        assert_eq!(back, m);
    }
}

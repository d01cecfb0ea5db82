//! STL (stereolithography), ASCII and binary.
//!
//! STL stores unconnected triangles; reading welds corners with bitwise-equal coordinates into
//! shared vertices, so topology checks work. Binary STL stores `f32`; writing binary rounds
//! coordinates to `f32`, writing ASCII keeps the shortest round-trip `f64` text.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use geom::{DVec3, Mesh};

use crate::{Error, Limits, push_f64, write_atomic};

/// Reads an STL file, ASCII or binary (detected from the size and the `solid` keyword).
pub fn read(path: &Path, limits: &Limits) -> Result<Mesh, Error> {
    let bytes = crate::error::read_file(path, limits.max_file_bytes)?;
    parse(path, &bytes, limits)
}

/// Parses STL bytes; `path` only names the source in errors.
pub fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh, Error> {
    let binary_size_matches = bytes.len() >= 84 && {
        let n = u32::from_le_bytes(bytes[80..84].try_into().expect("4 bytes")) as u64;
        84 + 50 * n == bytes.len() as u64
    };
    let looks_ascii = bytes.trim_ascii_start().starts_with(b"solid")
        && std::str::from_utf8(&bytes[..bytes.len().min(512)]).is_ok();
    if binary_size_matches {
        parse_binary(path, bytes, limits)
    } else if looks_ascii {
        parse_ascii(path, bytes, limits)
    } else if bytes.len() >= 84 {
        let n = u32::from_le_bytes(bytes[80..84].try_into().expect("4 bytes")) as u64;
        Err(Error::at_byte(
            path,
            80,
            format!(
                "binary STL header says {n} triangles ({} bytes), but the file has {} bytes (truncated or not STL)",
                84 + 50 * n,
                bytes.len()
            ),
        ))
    } else {
        Err(Error::new(path, "not an STL file: too short for binary STL and no 'solid' keyword"))
    }
}

struct Welder {
    map: HashMap<[u64; 3], u32>,
    positions: Vec<DVec3>,
}

impl Welder {
    fn index(&mut self, p: DVec3) -> u32 {
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let next = self.positions.len() as u32;
        *self.map.entry(key).or_insert_with(|| {
            self.positions.push(p);
            next
        })
    }
}

fn parse_binary(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh, Error> {
    let n = u32::from_le_bytes(bytes[80..84].try_into().expect("4 bytes")) as usize;
    if n as u64 > limits.max_faces {
        return Err(Error::at_byte(
            path,
            80,
            format!("{n} triangles, more than the limit of {}", limits.max_faces),
        ));
    }
    let mut w =
        Welder { map: HashMap::with_capacity(n / 2 + 3), positions: Vec::with_capacity(n / 2 + 3) };
    let mut tris = Vec::with_capacity(n);
    for t in 0..n {
        let base = 84 + 50 * t;
        let mut tri = [0u32; 3];
        for (k, c) in tri.iter_mut().enumerate() {
            let o = base + 12 + 12 * k;
            let f = |i: usize| {
                f32::from_le_bytes(bytes[o + 4 * i..o + 4 * i + 4].try_into().expect("4 bytes"))
                    as f64
            };
            let p = DVec3::new(f(0), f(1), f(2));
            if !p.is_finite() {
                return Err(Error::at_byte(
                    path,
                    o as u64,
                    format!("triangle {t} has a NaN or infinite coordinate"),
                ));
            }
            *c = w.index(p);
        }
        tris.push(tri);
    }
    if n == 0 {
        return Err(Error::at_byte(path, 80, "the file holds no triangles"));
    }
    Mesh::from_triangles(w.positions, &tris).map_err(|e| Error::new(path, e.to_string()))
}

fn parse_ascii(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh, Error> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&c| c == b'\n').count() + 1;
        Error::at_line(path, line, "not text: invalid UTF-8 in an ASCII STL file")
    })?;
    let mut w = Welder { map: HashMap::new(), positions: Vec::new() };
    let mut tris = Vec::new();
    let mut corners: Vec<u32> = Vec::with_capacity(3);
    let mut in_loop = false;
    let mut ended = false;
    let mut last_line = 0;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        last_line = line_no;
        let mut it = line.split_ascii_whitespace();
        let Some(k) = it.next() else { continue };
        let err = |m: String| Error::at_line(path, line_no, m);
        match k {
            "solid" => ended = false,
            "endsolid" => ended = true,
            "facet" | "endfacet" => {}
            "outer" => {
                in_loop = true;
                corners.clear();
            }
            "vertex" => {
                if !in_loop {
                    return Err(err("'vertex' outside 'outer loop'".into()));
                }
                let mut c = [0.0; 3];
                for v in &mut c {
                    let t = it.next().ok_or_else(|| err("a vertex needs 3 coordinates".into()))?;
                    *v = t.parse().map_err(|_| err(format!("'{t}' is not a number")))?;
                }
                let p = DVec3::from_array(c);
                if !p.is_finite() {
                    return Err(err("vertex coordinate is NaN or infinite".into()));
                }
                corners.push(w.index(p));
            }
            "endloop" => {
                if corners.len() != 3 {
                    return Err(err(format!("a facet needs 3 vertices, found {}", corners.len())));
                }
                tris.push([corners[0], corners[1], corners[2]]);
                if tris.len() as u64 > limits.max_faces {
                    return Err(err("more triangles than the limit".into()));
                }
                in_loop = false;
            }
            other => {
                let shown: String = other.chars().take(24).collect();
                return Err(err(format!("unknown STL keyword '{shown}'")));
            }
        }
    }
    if in_loop || !ended {
        return Err(Error::at_line(
            path,
            last_line,
            "unexpected end of file: missing 'endloop' or 'endsolid' (truncated?)",
        ));
    }
    if tris.is_empty() {
        return Err(Error::new(path, "the file holds no triangles"));
    }
    Mesh::from_triangles(w.positions, &tris).map_err(|e| Error::new(path, e.to_string()))
}

/// Writes `mesh` (fan-triangulated) as binary STL (`f32`) or ASCII STL (shortest round-trip
/// numbers). Facet normals are the unit triangle normals.
pub fn write(path: &Path, mesh: &Mesh, binary: bool) -> Result<(), Error> {
    write_atomic(path, |w| write_to(w, mesh, binary))
}

/// [`write()`] to any writer.
pub fn write_to(w: &mut impl Write, mesh: &Mesh, binary: bool) -> std::io::Result<()> {
    let tris = mesh.triangles();
    let p = |i: u32| mesh.positions[i as usize];
    if binary {
        let mut header = [0u8; 80];
        let tag = b"binary STL written by inbetween";
        header[..tag.len()].copy_from_slice(tag);
        w.write_all(&header)?;
        w.write_all(&(tris.len() as u32).to_le_bytes())?;
        for t in &tris {
            let n = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).normalize_or_zero();
            for v in [n, p(t[0]), p(t[1]), p(t[2])] {
                for c in v.to_array() {
                    w.write_all(&(c as f32).to_le_bytes())?;
                }
            }
            w.write_all(&[0, 0])?;
        }
    } else {
        writeln!(w, "solid inbetween")?;
        let mut s = String::new();
        for t in &tris {
            let n = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).normalize_or_zero();
            s.clear();
            let vec3 = |s: &mut String, v: DVec3| {
                push_f64(s, v.x);
                s.push(' ');
                push_f64(s, v.y);
                s.push(' ');
                push_f64(s, v.z);
                s.push('\n');
            };
            s.push_str("facet normal ");
            vec3(&mut s, n);
            s.push_str("outer loop\n");
            for &i in t {
                s.push_str("vertex ");
                vec3(&mut s, p(i));
            }
            s.push_str("endloop\nendfacet\n");
            w.write_all(s.as_bytes())?;
        }
        writeln!(w, "endsolid inbetween")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stl_round_trips_and_welds() {
        let cube = Mesh::unit_cube();
        for binary in [true, false] {
            let mut buf = Vec::new();
            write_to(&mut buf, &cube, binary).unwrap();
            let back = parse(Path::new("c.stl"), &buf, &Limits::DEFAULT).unwrap();
            assert_eq!(back.vertex_count(), 8, "binary = {binary}");
            assert_eq!(back.face_count(), 12);
            assert!(back.topology().is_closed());
            assert!((back.signed_volume() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn stl_errors() {
        let e = |b: &[u8]| parse(Path::new("x.stl"), b, &Limits::DEFAULT).unwrap_err().to_string();
        assert!(e(b"hello").contains("not an STL file"));
        let mut buf = Vec::new();
        write_to(&mut buf, &Mesh::unit_cube(), true).unwrap();
        assert!(e(&buf[..buf.len() - 7]).contains("truncated"));
        let mut ascii = Vec::new();
        write_to(&mut ascii, &Mesh::unit_cube(), false).unwrap();
        assert!(e(&ascii[..ascii.len() / 2]).starts_with("x.stl:"));
        assert!(
            e(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 q\n")
                .contains("x.stl:4: 'q' is not a number")
        );
    }
}

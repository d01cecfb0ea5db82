//! PLY (Stanford polygon format), ASCII and binary (little- and big-endian).
//!
//! Reading keeps the `vertex` element's `x`, `y`, `z` properties (any numeric type) and the
//! `face` element's `vertex_indices` (or `vertex_index`) list; every other element and property
//! is parsed and skipped. Writing uses `double` coordinates, so nothing is lost.

use std::io::Write;
use std::path::Path;

use geom::{DVec3, Mesh};

use crate::{Error, Limits, push_f64, write_atomic};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    /// `Some(count type)` for a list property.
    list: Option<Scalar>,
    ty: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    line: usize,
}

/// Reads a PLY file (see the module docs).
pub fn read(path: &Path, limits: &Limits) -> Result<Mesh, Error> {
    let bytes = crate::error::read_file(path, limits.max_file_bytes)?;
    parse(path, &bytes, limits)
}

/// Parses PLY bytes; `path` only names the source in errors.
pub fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh, Error> {
    // Header: lines of ASCII up to and including "end_header".
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(Error::at_line(
                path,
                line_no.max(1),
                "the header has no 'end_header' line (truncated or not PLY)",
            ));
        }
        let end = bytes[pos..].iter().position(|&c| c == b'\n').map_or(bytes.len(), |i| pos + i);
        line_no += 1;
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        if line_no == 1 && raw.trim_ascii() != b"ply" {
            return Err(Error::at_line(path, 1, "not a PLY file: the first line must be 'ply'"));
        }
        let line = std::str::from_utf8(raw)
            .map_err(|_| Error::at_line(path, line_no, "the header is not ASCII text"))?
            .trim_end_matches('\r')
            .trim();
        if line_no == 1 {
            if line != "ply" {
                return Err(Error::at_line(
                    path,
                    1,
                    "not a PLY file: the first line must be 'ply'",
                ));
            }
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match (it.next(), it.next()) {
                    (Some("ascii"), Some("1.0")) => Encoding::Ascii,
                    (Some("binary_little_endian"), Some("1.0")) => Encoding::BinaryLe,
                    (Some("binary_big_endian"), Some("1.0")) => Encoding::BinaryBe,
                    _ => {
                        return Err(Error::at_line(
                            path,
                            line_no,
                            format!("unknown format '{line}'"),
                        ));
                    }
                });
            }
            Some("element") => {
                let name = it
                    .next()
                    .ok_or_else(|| Error::at_line(path, line_no, "element without a name"))?;
                let count: u64 = it.next().and_then(|c| c.parse().ok()).ok_or_else(|| {
                    Error::at_line(path, line_no, "element count is not a non-negative integer")
                })?;
                let limit = if name == "face" { limits.max_faces } else { limits.max_vertices };
                if count > limit {
                    return Err(Error::at_line(
                        path,
                        line_no,
                        format!(
                            "element '{name}' has {count} items, more than the limit of {limit}"
                        ),
                    ));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                    line: line_no,
                });
            }
            Some("property") => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| Error::at_line(path, line_no, "property before any element"))?;
                let toks: Vec<&str> = it.collect();
                let bad = || Error::at_line(path, line_no, format!("malformed property '{line}'"));
                let prop = if toks.first() == Some(&"list") {
                    if toks.len() != 4 {
                        return Err(bad());
                    }
                    let ct = Scalar::parse(toks[1]).ok_or_else(bad)?;
                    if !ct.is_integer() {
                        return Err(Error::at_line(
                            path,
                            line_no,
                            "a list count must have an integer type",
                        ));
                    }
                    Property {
                        name: toks[3].to_string(),
                        list: Some(ct),
                        ty: Scalar::parse(toks[2]).ok_or_else(bad)?,
                    }
                } else {
                    if toks.len() != 2 {
                        return Err(bad());
                    }
                    Property {
                        name: toks[1].to_string(),
                        list: None,
                        ty: Scalar::parse(toks[0]).ok_or_else(bad)?,
                    }
                };
                el.props.push(prop);
            }
            Some("end_header") => break,
            Some(k) => {
                let shown: String = k.chars().take(24).collect();
                return Err(Error::at_line(
                    path,
                    line_no,
                    format!("unknown header keyword '{shown}'"),
                ));
            }
        }
    }
    let encoding =
        encoding.ok_or_else(|| Error::at_line(path, line_no, "the header has no 'format' line"))?;
    let vertex = elements.iter().position(|e| e.name == "vertex");
    let Some(vertex) = vertex else {
        return Err(Error::new(path, "no 'vertex' element in the header"));
    };
    let coord_idx: Vec<usize> = ["x", "y", "z"]
        .iter()
        .map(|n| {
            elements[vertex].props.iter().position(|p| p.name == *n && p.list.is_none()).ok_or_else(
                || {
                    Error::at_line(
                        path,
                        elements[vertex].line,
                        format!("the vertex element has no scalar property '{n}'"),
                    )
                },
            )
        })
        .collect::<Result<_, _>>()?;
    let face_prop = elements.iter().position(|e| e.name == "face").map(|fi| {
        let pi = elements[fi].props.iter().position(|p| {
            (p.name == "vertex_indices" || p.name == "vertex_index") && p.list.is_some()
        });
        (fi, pi)
    });
    if let Some((fi, None)) = face_prop {
        return Err(Error::at_line(
            path,
            elements[fi].line,
            "the face element has no 'vertex_indices' list",
        ));
    }
    if let Some((fi, Some(pi))) = face_prop
        && !elements[fi].props[pi].ty.is_integer()
    {
        return Err(Error::at_line(
            path,
            elements[fi].line,
            "vertex_indices must have an integer type",
        ));
    }
    // Binary bodies must at least hold the fixed-size part; check before allocating.
    if encoding != Encoding::Ascii {
        let min: u128 = elements
            .iter()
            .map(|e| {
                e.count as u128
                    * e.props
                        .iter()
                        .map(|p| p.list.map_or(p.ty.size(), |c| c.size()) as u128)
                        .sum::<u128>()
            })
            .sum();
        if min > (bytes.len() - pos) as u128 {
            return Err(Error::at_byte(
                path,
                bytes.len() as u64,
                format!(
                    "the body needs at least {min} bytes for the counts in the header, the file has {} (truncated?)",
                    bytes.len() - pos
                ),
            ));
        }
    }
    let nv = elements[vertex].count as usize;
    let mut positions = Vec::with_capacity(nv);
    let mut indices = Vec::new();
    let mut offsets = vec![0u32];
    let mut reader = Body { path, bytes, pos, line: line_no, encoding, tokens: Vec::new(), tok: 0 };
    for (ei, el) in elements.iter().enumerate() {
        for item in 0..el.count {
            reader.begin_item()?;
            let mut xyz = [0.0; 3];
            for (pi, prop) in el.props.iter().enumerate() {
                match prop.list {
                    None => {
                        let v = reader.scalar(prop.ty)?;
                        if ei == vertex
                            && let Some(k) = coord_idx.iter().position(|&c| c == pi)
                        {
                            xyz[k] = v;
                        }
                    }
                    Some(ct) => {
                        let n = reader.scalar(ct)?;
                        if !(0.0..=limits.max_face_corners as f64).contains(&n) {
                            return Err(reader
                                .err(format!("list length {n} is negative or above the limit")));
                        }
                        let keep = matches!(face_prop, Some((fi, Some(p))) if fi == ei && p == pi);
                        if keep && n < 3.0 {
                            return Err(reader.err(format!(
                                "face {item} has {n} corners; a face needs at least 3"
                            )));
                        }
                        for _ in 0..n as usize {
                            let v = reader.scalar(prop.ty)?;
                            if keep {
                                if v < 0.0 || v >= nv as f64 {
                                    return Err(reader.err(format!(
                                        "face {item} refers to vertex {v}, but there are {nv} vertices"
                                    )));
                                }
                                indices.push(v as u32);
                            }
                        }
                        if keep {
                            offsets.push(indices.len() as u32);
                        }
                    }
                }
            }
            if ei == vertex {
                let p = DVec3::from_array(xyz);
                if !p.is_finite() {
                    return Err(
                        reader.err(format!("vertex {item} has a NaN or infinite coordinate"))
                    );
                }
                positions.push(p);
            }
            reader.end_item()?;
        }
    }
    Mesh::from_raw(positions, indices, offsets).map_err(|e| Error::new(path, e.to_string()))
}

struct Body<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    encoding: Encoding,
    tokens: Vec<&'a str>,
    tok: usize,
}

impl<'a> Body<'a> {
    fn err(&self, msg: String) -> Error {
        match self.encoding {
            Encoding::Ascii => Error::at_line(self.path, self.line, msg),
            _ => Error::at_byte(self.path, self.pos as u64, msg),
        }
    }

    fn begin_item(&mut self) -> Result<(), Error> {
        if self.encoding != Encoding::Ascii {
            return Ok(());
        }
        loop {
            if self.pos >= self.bytes.len() {
                self.line += 1;
                return Err(self.err("unexpected end of file (truncated?)".into()));
            }
            let end = self.bytes[self.pos..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(self.bytes.len(), |i| self.pos + i);
            self.line += 1;
            let raw = &self.bytes[self.pos..end];
            self.pos = end + 1;
            let text = std::str::from_utf8(raw).map_err(|_| self.err("not ASCII text".into()))?;
            self.tokens = text.split_ascii_whitespace().collect();
            self.tok = 0;
            if !self.tokens.is_empty() {
                return Ok(());
            }
        }
    }

    fn end_item(&mut self) -> Result<(), Error> {
        if self.encoding == Encoding::Ascii && self.tok != self.tokens.len() {
            return Err(self.err(format!(
                "{} values on the line, {} expected",
                self.tokens.len(),
                self.tok
            )));
        }
        Ok(())
    }

    fn scalar(&mut self, ty: Scalar) -> Result<f64, Error> {
        if self.encoding == Encoding::Ascii {
            let Some(t) = self.tokens.get(self.tok) else {
                return Err(self.err("too few values on the line".into()));
            };
            self.tok += 1;
            let v: f64 = t.parse().map_err(|_| self.err(format!("'{t}' is not a number")))?;
            if ty.is_integer() && v.fract() != 0.0 {
                return Err(self.err(format!("'{t}' is not an integer")));
            }
            return Ok(v);
        }
        let n = ty.size();
        if self.pos + n > self.bytes.len() {
            return Err(self.err("unexpected end of file (truncated?)".into()));
        }
        let b = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        let le = self.encoding == Encoding::BinaryLe;
        macro_rules! get {
            ($t:ty) => {{
                let a = b.try_into().expect("size checked");
                (if le { <$t>::from_le_bytes(a) } else { <$t>::from_be_bytes(a) }) as f64
            }};
        }
        Ok(match ty {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16),
            Scalar::U16 => get!(u16),
            Scalar::I32 => get!(i32),
            Scalar::U32 => get!(u32),
            Scalar::F32 => get!(f32),
            Scalar::F64 => get!(f64),
        })
    }
}

/// Writes `mesh` as PLY: ASCII (`binary = false`, shortest round-trip numbers) or binary
/// little-endian. Coordinates are `double`, indices `int` with a `uchar` count, or a `int`
/// count for polygons of more than 255 corners.
pub fn write(path: &Path, mesh: &Mesh, binary: bool) -> Result<(), Error> {
    write_atomic(path, |w| write_to(w, mesh, binary))
}

/// [`write()`] to any writer.
pub fn write_to(w: &mut impl Write, mesh: &Mesh, binary: bool) -> std::io::Result<()> {
    let big = mesh.faces().any(|f| f.len() > 255);
    let count_ty = if big { "int" } else { "uchar" };
    write!(
        w,
        "ply\nformat {} 1.0\ncomment inbetween {}\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list {count_ty} int vertex_indices\nend_header\n",
        if binary { "binary_little_endian" } else { "ascii" },
        env!("CARGO_PKG_VERSION"),
        mesh.vertex_count(),
        mesh.face_count()
    )?;
    if binary {
        for p in &mesh.positions {
            for c in p.to_array() {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        for f in mesh.faces() {
            if big {
                w.write_all(&(f.len() as i32).to_le_bytes())?;
            } else {
                w.write_all(&[f.len() as u8])?;
            }
            for &i in f {
                w.write_all(&(i as i32).to_le_bytes())?;
            }
        }
    } else {
        let mut s = String::with_capacity(64);
        for p in &mesh.positions {
            s.clear();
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
            s.push_str(&f.len().to_string());
            for &i in f {
                s.push(' ');
                s.push_str(&i.to_string());
            }
            s.push('\n');
            w.write_all(s.as_bytes())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jitter(mut m: Mesh) -> Mesh {
        for (i, q) in m.positions.iter_mut().enumerate() {
            *q *= 1.0 + (i as f64 + 0.5).ln() * 1e-11;
        }
        m
    }

    #[test]
    fn ply_round_trips_ascii_and_binary_bitwise() {
        for binary in [false, true] {
            let m = jitter(Mesh::unit_cube());
            let mut buf = Vec::new();
            write_to(&mut buf, &m, binary).unwrap();
            let back = parse(Path::new("rt.ply"), &buf, &Limits::DEFAULT).unwrap();
            assert_eq!(back, m, "binary = {binary}");
        }
    }

    #[test]
    fn ply_reads_other_types_and_skips_extra_properties() {
        let mut body = Vec::new();
        body.extend(b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty uchar red\nproperty float y\nproperty float z\nproperty list uchar int extra\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n");
        for (i, p) in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]].iter().enumerate() {
            body.extend(p[0].to_be_bytes());
            body.push(200);
            body.extend(p[1].to_be_bytes());
            body.extend(p[2].to_be_bytes());
            body.push(1);
            body.extend((i as i32).to_be_bytes());
        }
        body.push(3);
        for i in 0u32..3 {
            body.extend(i.to_be_bytes());
        }
        let m = parse(Path::new("be.ply"), &body, &Limits::DEFAULT).unwrap();
        assert_eq!(m.positions[1], DVec3::X);
        assert_eq!(m.face(0), &[0, 1, 2]);
    }

    #[test]
    fn ply_errors_name_line_or_byte() {
        let e = |s: &[u8]| parse(Path::new("x.ply"), s, &Limits::DEFAULT).unwrap_err().to_string();
        assert!(e(b"plx\n").contains("x.ply:1: not a PLY file"));
        assert!(
            e(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
                .contains("end_header")
        );
        let hdr = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let bad_index = format!("{hdr}0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
        assert_eq!(
            e(bad_index.as_bytes()),
            "x.ply:13: face 0 refers to vertex 9, but there are 3 vertices"
        );
        let truncated = format!("{hdr}0 0 0\n1 0 0\n");
        assert!(e(truncated.as_bytes()).contains("unexpected end of file"));
        let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        assert!(e(huge.as_bytes()).contains("more than the limit"));
        let short = "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        assert!(e(short.as_bytes()).contains("truncated"));
    }
}

//! USD text (`.usda`) point caches: a mesh whose `points` are time-sampled per frame.
//!
//! The layer's time codes are the scene's frames (`timeCodesPerSecond` = fps), so frame `f`
//! is time code `f` exactly as in Houdini and Blender's USD importers. Points are `point3f`
//! (32-bit) written as the shortest decimals that read back as the same `f32`: USD's `Mesh`
//! schema declares `points` as `point3f[]`, so an `f32` is what any USD reader keeps; frame
//! times, fps and every other `double` are written as the shortest round-trip `f64`.

use crate::ExportError;
use crate::num::{fmt_f32, fmt_f64};
use geom::{DVec3, Mesh};
use std::io::Write;
use std::path::Path;

/// A baked point cache: one topology, positions per frame.
#[derive(Clone, Debug)]
pub struct PointCache<'a> {
    /// Prim name of the mesh (letters, digits and `_`; must not start with a digit).
    pub name: &'a str,
    /// The topology (and rest positions, written as the default `points`).
    pub mesh: &'a Mesh,
    /// Frames of the samples, strictly increasing.
    pub frames: &'a [f64],
    /// One position list per frame, each as long as `mesh.positions`.
    pub positions: &'a [Vec<DVec3>],
    /// Frames per second (`timeCodesPerSecond` and `framesPerSecond`).
    pub fps: f64,
}

fn valid_prim_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with(|c: char| c.is_ascii_digit())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Checks a point cache: name, sample counts and lengths, increasing frames, finite values.
pub fn validate_point_cache(c: &PointCache<'_>) -> Result<(), ExportError> {
    if !valid_prim_name(c.name) {
        return Err(ExportError::BadName { name: c.name.to_string() });
    }
    if c.frames.len() != c.positions.len() {
        return Err(ExportError::LengthMismatch {
            what: "frames and position lists",
            expected: c.frames.len(),
            got: c.positions.len(),
        });
    }
    if c.frames.is_empty() {
        return Err(ExportError::NoSamples);
    }
    if !(c.fps > 0.0 && c.fps.is_finite()) {
        return Err(ExportError::BadFps { fps: c.fps });
    }
    for (i, w) in c.frames.windows(2).enumerate() {
        if !crate::gltf::increasing(w[0], w[1]) {
            return Err(ExportError::TimesNotIncreasing { index: i + 1 });
        }
    }
    for (i, p) in c.positions.iter().enumerate() {
        if p.len() != c.mesh.positions.len() {
            return Err(ExportError::LengthMismatch {
                what: "points of a frame",
                expected: c.mesh.positions.len(),
                got: p.len(),
            });
        }
        if let Some(v) = p.iter().position(|q| !q.is_finite()) {
            return Err(ExportError::NonFinite { what: "vertex", index: v, frame: i });
        }
    }
    crate::obj::check_finite(c.mesh, 0)
}

fn points(w: &mut dyn Write, p: &[DVec3]) -> std::io::Result<()> {
    write!(w, "[")?;
    for (i, q) in p.iter().enumerate() {
        if i > 0 {
            write!(w, ", ")?;
        }
        write!(w, "({}, {}, {})", fmt_f32(q.x as f32), fmt_f32(q.y as f32), fmt_f32(q.z as f32))?;
    }
    write!(w, "]")
}

fn extent(p: &[DVec3]) -> String {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for q in p {
        for (k, v) in [q.x as f32, q.y as f32, q.z as f32].into_iter().enumerate() {
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    let f = |a: [f32; 3]| format!("({}, {}, {})", fmt_f32(a[0]), fmt_f32(a[1]), fmt_f32(a[2]));
    format!("[{}, {}]", f(lo), f(hi))
}

/// Writes the point cache as a `.usda` layer: `/Root` (Xform, the default prim) holding a
/// `Mesh` with `faceVertexCounts`, `faceVertexIndices`, rest `points`, `points.timeSamples`
/// and `extent.timeSamples`, `startTimeCode`/`endTimeCode` = first/last frame, Y up.
pub fn write_point_cache(w: &mut dyn Write, c: &PointCache<'_>) -> Result<(), ExportError> {
    validate_point_cache(c)?;
    let io = |e| ExportError::io(Path::new("<usda>"), e);
    (|| -> std::io::Result<()> {
        writeln!(w, "#usda 1.0")?;
        writeln!(w, "(")?;
        writeln!(w, "    defaultPrim = \"Root\"")?;
        writeln!(w, "    doc = \"inbetween point cache\"")?;
        writeln!(w, "    endTimeCode = {}", fmt_f64(c.frames[c.frames.len() - 1]))?;
        writeln!(w, "    framesPerSecond = {}", fmt_f64(c.fps))?;
        writeln!(w, "    metersPerUnit = 1")?;
        writeln!(w, "    startTimeCode = {}", fmt_f64(c.frames[0]))?;
        writeln!(w, "    timeCodesPerSecond = {}", fmt_f64(c.fps))?;
        writeln!(w, "    upAxis = \"Y\"")?;
        writeln!(w, ")")?;
        writeln!(w)?;
        writeln!(w, "def Xform \"Root\"")?;
        writeln!(w, "{{")?;
        writeln!(w, "    def Mesh \"{}\"", c.name)?;
        writeln!(w, "    {{")?;
        let counts: Vec<String> = c.mesh.faces().map(|f| f.len().to_string()).collect();
        writeln!(w, "        int[] faceVertexCounts = [{}]", counts.join(", "))?;
        let idx: Vec<String> = c.mesh.faces().flatten().map(|i| i.to_string()).collect();
        writeln!(w, "        int[] faceVertexIndices = [{}]", idx.join(", "))?;
        writeln!(w, "        uniform token orientation = \"rightHanded\"")?;
        writeln!(w, "        uniform token subdivisionScheme = \"none\"")?;
        writeln!(w, "        float3[] extent = {}", extent(&c.mesh.positions))?;
        writeln!(w, "        float3[] extent.timeSamples = {{")?;
        for (f, p) in c.frames.iter().zip(c.positions) {
            writeln!(w, "            {}: {},", fmt_f64(*f), extent(p))?;
        }
        writeln!(w, "        }}")?;
        write!(w, "        point3f[] points = ")?;
        points(w, &c.mesh.positions)?;
        writeln!(w)?;
        writeln!(w, "        point3f[] points.timeSamples = {{")?;
        for (f, p) in c.frames.iter().zip(c.positions) {
            write!(w, "            {}: ", fmt_f64(*f))?;
            points(w, p)?;
            writeln!(w, ",")?;
        }
        writeln!(w, "        }}")?;
        writeln!(w, "    }}")?;
        writeln!(w, "}}")?;
        Ok(())
    })()
    .map_err(io)
}

/// [`write_point_cache`] to `path`, atomically.
pub fn save_point_cache(path: &Path, c: &PointCache<'_>) -> Result<(), ExportError> {
    validate_point_cache(c)?;
    let mut buf = Vec::new();
    write_point_cache(&mut buf, c)?;
    crate::atomic::write_bytes_atomic(path, &buf).map_err(|e| ExportError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn usda_point_cache_has_samples_and_round_trips_f32() {
        let m = Mesh::unit_cube();
        let moved: Vec<DVec3> =
            m.positions.iter().map(|p| *p + DVec3::new(0.1, 0.0, 0.0)).collect();
        let c = PointCache {
            name: "cube",
            mesh: &m,
            frames: &[1.0, 2.0],
            positions: &[m.positions.clone(), moved.clone()],
            fps: 24.0,
        };
        let mut buf = Vec::new();
        write_point_cache(&mut buf, &c).unwrap();
        let s = String::from_utf8(buf).unwrap();
        assert!(s.starts_with("#usda 1.0\n"));
        assert!(s.contains("startTimeCode = 1\n") && s.contains("endTimeCode = 2\n"));
        assert!(s.contains("int[] faceVertexCounts = [4, 4, 4, 4, 4, 4]"));
        // Frame 2's first point: (-0.5 + 0.1) as f32 written shortest.
        let x = (-0.5f64 + 0.1) as f32;
        assert!(s.contains(&format!("2: [({}, -0.5, -0.5)", fmt_f32(x))), "{s}");
        let bad = PointCache { frames: &[2.0, 1.0], ..c.clone() };
        assert_eq!(validate_point_cache(&bad), Err(ExportError::TimesNotIncreasing { index: 1 }));
        let bad = PointCache { name: "1x", ..c };
        assert!(matches!(validate_point_cache(&bad), Err(ExportError::BadName { .. })));
    }

    /// Parses the `(x, y, z)` triples of one `points.timeSamples` line.
    fn parse_triples(line: &str) -> Vec<[f32; 3]> {
        let body = line.split_once(": [").expect("a sample line").1;
        body.trim_end_matches(',')
            .trim_end_matches(']')
            .split("), (")
            .map(|t| {
                let v: Vec<f32> = t
                    .trim_matches(|c| c == '(' || c == ')')
                    .split(", ")
                    .map(|x| x.parse().expect("a float"))
                    .collect();
                [v[0], v[1], v[2]]
            })
            .collect()
    }

    #[test]
    fn usda_points_and_times_read_back_bitwise() {
        // Awkward values: many digits, tiny and huge magnitudes, negative zero, subnormals.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let m = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let e = ((state & 63) as i32) - 40;
            m * 2f64.powi(e)
        };
        let mut m = Mesh::unit_cube();
        m.positions[0] = DVec3::new(-0.0, 1.0e-40, 3.0e38);
        let frames = [0.1, 1.0 / 3.0, 2.5, 1e7 + 0.25];
        let positions: Vec<Vec<DVec3>> = frames
            .iter()
            .map(|_| m.positions.iter().map(|_| DVec3::new(next(), next(), next())).collect())
            .collect();
        let c =
            PointCache { name: "m", mesh: &m, frames: &frames, positions: &positions, fps: 29.97 };
        let mut buf = Vec::new();
        write_point_cache(&mut buf, &c).unwrap();
        let s = String::from_utf8(buf).unwrap();
        let rest = s.lines().find(|l| l.trim_start().starts_with("point3f[] points = ")).unwrap();
        let rest = parse_triples(&format!("x: [{}", rest.split_once("= [").unwrap().1));
        for (p, q) in m.positions.iter().zip(&rest) {
            assert_eq!([p.x as f32, p.y as f32, p.z as f32].map(f32::to_bits), q.map(f32::to_bits));
        }
        let samples: Vec<&str> = s
            .lines()
            .skip_while(|l| !l.contains("points.timeSamples"))
            .skip(1)
            .take(frames.len())
            .collect();
        for ((line, f), ps) in samples.iter().zip(&frames).zip(&positions) {
            let t: f64 = line.trim_start().split_once(':').unwrap().0.parse().unwrap();
            assert_eq!(t.to_bits(), f.to_bits(), "time code {line}");
            let got = parse_triples(line);
            assert_eq!(got.len(), ps.len());
            for (p, q) in ps.iter().zip(&got) {
                let want = [p.x as f32, p.y as f32, p.z as f32];
                assert_eq!(want.map(f32::to_bits), q.map(f32::to_bits), "{line}");
            }
        }
        let fps: f64 = s
            .lines()
            .find_map(|l| l.trim().strip_prefix("timeCodesPerSecond = "))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(fps.to_bits(), 29.97f64.to_bits());
    }
}

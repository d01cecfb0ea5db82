//! Importers for other tools' correspondence files.
//!
//! - xmorph / libmorph `.mesh` (Gourlay): `M2`, then `nx ny`, then `nx·ny` lines `x y label`
//!   written column by column (`xi` outer, `yi` inner, as libmorph's `meshWrite`), pixel
//!   coordinates with y down and pixel centres at integers. Labels are ignored.
//! - BRL-CAD `pixmorph` line files: a header `a b p n`, then `n` lines
//!   `x1 y1 x2 y2 x3 y3 x4 y4` (the segment in image A, then in image B) in unit-square
//!   coordinates, scaled by the image width and height to pixel-centre coordinates. pix(5)
//!   images are stored bottom row first; pass `flip_y` to use the lines with top-down images
//!   (PNG).
//!
//! Both return image coordinates (pixel centres at `+ ½`), as the rest of the crate.

use std::fmt;

use geom::DVec2;

use crate::grid::{Grid, GridError};
use crate::line::{FeatureLine, LinePair, LineWeights};

/// Why a file could not be imported.
#[derive(Clone, Debug, PartialEq)]
pub enum ImportError {
    /// The header is missing or wrong (line 1-based).
    BadHeader {
        /// Line number.
        line: usize,
        /// What was expected.
        expected: &'static str,
    },
    /// A number could not be read.
    BadNumber {
        /// Line number (1-based).
        line: usize,
        /// The text.
        text: String,
    },
    /// The file ends before all values were read.
    Truncated {
        /// Values expected.
        expected: usize,
        /// Values found.
        got: usize,
    },
    /// The mesh is not a valid grid.
    Grid(GridError),
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImportError::BadHeader { line, expected } => {
                write!(f, "line {line}: expected {expected}")
            }
            ImportError::BadNumber { line, text } => {
                write!(f, "line {line}: {text:?} is not a number")
            }
            ImportError::Truncated { expected, got } => {
                write!(f, "file ends early: {got} of {expected} values read")
            }
            ImportError::Grid(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ImportError {}

/// Whitespace-separated tokens with their 1-based line numbers.
fn tokens(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t)))
}

fn number(line: usize, t: &str) -> Result<f64, ImportError> {
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ImportError::BadNumber { line, text: t.to_string() }),
    }
}

/// Reads an xmorph `.mesh` file.
pub fn read_xmorph_mesh(text: &str) -> Result<Grid, ImportError> {
    let mut tok = tokens(text);
    if !matches!(tok.next(), Some((1, "M2"))) {
        return Err(ImportError::BadHeader { line: 1, expected: "\"M2\"" });
    }
    let mut dims = [0usize; 2];
    for d in &mut dims {
        let (line, t) =
            tok.next().ok_or(ImportError::BadHeader { line: 2, expected: "\"nx ny\"" })?;
        *d = t
            .parse()
            .map_err(|_| ImportError::BadHeader { line, expected: "\"nx ny\" (integers)" })?;
    }
    let (nx, ny) = (dims[0], dims[1]);
    if nx < 2 || ny < 2 || nx.saturating_mul(ny) > 1 << 24 {
        return Err(ImportError::Grid(GridError::TooSmall { nx, ny }));
    }
    let mut rows = vec![vec![DVec2::ZERO; nx]; ny];
    let mut got = 0;
    for xi in 0..nx {
        for row in rows.iter_mut() {
            let mut v = [0.0; 2];
            for c in &mut v {
                let (line, t) =
                    tok.next().ok_or(ImportError::Truncated { expected: 3 * nx * ny, got })?;
                *c = number(line, t)?;
                got += 1;
            }
            // The label.
            let (line, t) =
                tok.next().ok_or(ImportError::Truncated { expected: 3 * nx * ny, got })?;
            number(line, t)?;
            got += 1;
            row[xi] = DVec2::new(v[0] + 0.5, v[1] + 0.5);
        }
    }
    Grid::new(&rows).map_err(ImportError::Grid)
}

/// Reads a `pixmorph` line file for `width × height` images: the global weights and the
/// pairs. Zero-length pairs are kept (the warp reports and skips them).
pub fn read_pixmorph_lines(
    text: &str,
    width: u32,
    height: u32,
    flip_y: bool,
) -> Result<(LineWeights, Vec<LinePair>), ImportError> {
    let mut tok = tokens(text);
    let mut head = [0.0; 3];
    for h in &mut head {
        let (line, t) =
            tok.next().ok_or(ImportError::BadHeader { line: 1, expected: "\"a b p n\"" })?;
        *h = number(line, t)?;
    }
    let (line, t) =
        tok.next().ok_or(ImportError::BadHeader { line: 1, expected: "\"a b p n\"" })?;
    let n: usize =
        t.parse().map_err(|_| ImportError::BadHeader { line, expected: "a line count n" })?;
    let weights = LineWeights { a: head[0], b: head[1], p: head[2] };
    let (w, h) = (width as f64, height as f64);
    let pt = |x: f64, y: f64| {
        let (cx, cy) = (w * x, h * y);
        let cy = if flip_y { h - 1.0 - cy } else { cy };
        DVec2::new(cx + 0.5, cy + 0.5)
    };
    let mut pairs = Vec::with_capacity(n.min(1 << 16));
    for k in 0..n {
        let mut v = [0.0; 8];
        for (i, c) in v.iter_mut().enumerate() {
            let (line, t) = tok
                .next()
                .ok_or(ImportError::Truncated { expected: n.saturating_mul(8), got: 8 * k + i })?;
            *c = number(line, t)?;
        }
        pairs.push(LinePair::new(
            FeatureLine::new(pt(v[0], v[1]), pt(v[2], v[3])),
            FeatureLine::new(pt(v[4], v[5]), pt(v[6], v[7])),
        ));
    }
    Ok((weights, pairs))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `morph_import` fuzz target's finding: a huge line count overflowed `8 * n` while the
    /// truncation error was being built.
    #[test]
    fn fuzz_regression_huge_line_count_is_truncation_not_overflow() {
        let e = read_pixmorph_lines("\n7\n6\n\n7\n8888888888888888888\n", 64, 48, true);
        assert!(e.is_err());
        let e = read_pixmorph_lines("1 2 0.5 18446744073709551615\n0 0 1 1\n", 64, 48, true)
            .unwrap_err();
        assert!(matches!(e, ImportError::Truncated { expected: usize::MAX, got: 4 }), "{e:?}");
    }

    #[test]
    fn xmorph_mesh_is_read_column_by_column() {
        let text = "M2\n2 3\n0 0 0\n0 5 0\n0 9 1\n7 0 0\n7 5 0\n7 9 0\n";
        let g = read_xmorph_mesh(text).unwrap();
        assert_eq!((g.nx(), g.ny()), (2, 3));
        assert_eq!(g.at(1, 0), DVec2::new(0.5, 5.5));
        assert_eq!(g.at(2, 1), DVec2::new(7.5, 9.5));
        assert_eq!(
            read_xmorph_mesh("M1\n2 2\n"),
            Err(ImportError::BadHeader { line: 1, expected: "\"M2\"" })
        );
        assert!(matches!(read_xmorph_mesh("M2\n2 2\n0 0 0\n"), Err(ImportError::Truncated { .. })));
        assert!(matches!(
            read_xmorph_mesh("M2\n2 2\n0 x 0"),
            Err(ImportError::BadNumber { line: 3, .. })
        ));
    }

    #[test]
    fn pixmorph_lines_scale_and_flip() {
        let text = "0.1 2 0.2 1\n0.25 0.5 0.75 0.5  0.25 0.25 0.75 0.25\n";
        let (w, pairs) = read_pixmorph_lines(text, 100, 50, false).unwrap();
        assert_eq!(w, LineWeights { a: 0.1, b: 2.0, p: 0.2 });
        assert_eq!(pairs[0].a.p, DVec2::new(25.5, 25.5));
        assert_eq!(pairs[0].b.q, DVec2::new(75.5, 13.0));
        let (_, flipped) = read_pixmorph_lines(text, 100, 50, true).unwrap();
        assert_eq!(flipped[0].a.p, DVec2::new(25.5, 24.5));
        assert!(matches!(
            read_pixmorph_lines("1 2 0.5 2\n0 0 1 1 0 0 1 1\n", 10, 10, false),
            Err(ImportError::Truncated { .. })
        ));
    }
}

//! The JSON project format.
//!
//! A superset of the reference scripts' JSON (`beier_neely_ref.py`, `mesh_warp_ref.py`), which
//! is accepted as is. Coordinates in the JSON are **centre coordinates** (the centre of pixel
//! row `i`, column `j` is at `(j, i)`, y down), as in the references; the loader converts them
//! to image coordinates (`+ ½`).
//!
//! ```text
//! {
//!   "width": 512, "height": 512,                  optional, checked against the images
//!   "images": {"a": "A.png", "b": "B.png"},       optional (extension)
//!   "a": 1.0, "b": 2.0, "p": 0.5,                 weight constants (Eq. 4.10)
//!   "t": 0.5, "frames": 1,                        one frame at t, or N frames t = k/(N−1)
//!   "interpolation": "endpoints" | "center",
//!   "dissolve": "linear" | "smoothstep" | "sigmoid:K" | "power:G",
//!   "pairs": [{"src": [[x, y], [x, y]], "dst": [[x, y], [x, y]], "a"?, "b"?, "p"?}, ...],
//!   "keys": [{"frame": f, "pairs": [...]}, ...]    instead of "pairs": animated sequences
//!   "src_mesh": [[[x, y], ...], ...], "dst_mesh": ...,   mesh morph instead of lines
//!   "keys": [{"frame": f, "src_mesh": ..., "dst_mesh": ...}, ...]
//!   "filter": "linear" | "box",                   mesh warp 1D filter
//!   extensions: "warp_curve", "cutoff", "sampling": "bilinear" | "bicubic",
//!   "antialias": "none" | "supersample" | "footprint", "supersample": S,
//!   "border": "clamp" | "constant", "bg": [r, g, b] (0–255), "perp_scale": bool,
//!   "dissolve_map": "map.png", "max_delay": 0.5,
//!   "blend": "srgb" | "linear" | "srgb-premultiplied" | "linear-premultiplied",
//!   "fit": "error" | "stretch" | "crop" | "letterbox", "spline": "catmull-rom" | "monotone"
//! }
//! ```
//! Unknown fields (`name`, `note`, `convention`, …) are ignored.

use std::fmt;

use geom::DVec2;
use serde::Deserialize;

use geom::Raster;

use crate::dissolve::{BlendSpace, Curve, CurveError, Dissolve};
use crate::field::{Antialias, FieldOptions};
use crate::grid::{CoverageFilter, Grid, GridError, GridKeys, GridMorph, GridOptions, GridSpline};
use crate::line::{FeatureLine, LineInterpolation, LinePair, LineWeights};
use crate::morph::{FeatureMorph, MorphError};
use crate::sample::{Border, Sampling};
use crate::sequence::{KeyError, LineKeys};

/// Why a project could not be read.
#[derive(Debug)]
pub enum ProjectError {
    /// The text is not valid JSON or does not have the expected shape.
    Json(serde_json::Error),
    /// A field has a value that is not allowed.
    BadField {
        /// The field name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Neither `pairs`, `keys` nor `src_mesh`/`dst_mesh` is present.
    NoCorrespondence,
    /// The keys are inconsistent.
    Keys(KeyError),
}

impl fmt::Display for ProjectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProjectError::Json(e) => write!(f, "project JSON: {e}"),
            ProjectError::BadField { field, message } => {
                write!(f, "project field {field:?}: {message}")
            }
            ProjectError::NoCorrespondence => {
                write!(f, "project has none of \"pairs\", \"keys\", \"src_mesh\"/\"dst_mesh\"")
            }
            ProjectError::Keys(e) => write!(f, "project \"keys\": {e}"),
        }
    }
}

impl std::error::Error for ProjectError {}

impl From<CurveError> for ProjectError {
    fn from(e: CurveError) -> Self {
        ProjectError::BadField { field: "dissolve", message: e.to_string() }
    }
}

#[derive(Deserialize)]
struct PairJson {
    src: [[f64; 2]; 2],
    dst: [[f64; 2]; 2],
    a: Option<f64>,
    b: Option<f64>,
    p: Option<f64>,
}

#[derive(Deserialize)]
struct KeyJson {
    frame: f64,
    pairs: Option<Vec<PairJson>>,
    src_mesh: Option<Vec<Vec<[f64; 2]>>>,
    dst_mesh: Option<Vec<Vec<[f64; 2]>>>,
}

#[derive(Deserialize)]
struct ImagesJson {
    a: Option<String>,
    b: Option<String>,
}

#[derive(Deserialize)]
struct ProjectJson {
    width: Option<u32>,
    height: Option<u32>,
    images: Option<ImagesJson>,
    a: Option<f64>,
    b: Option<f64>,
    p: Option<f64>,
    t: Option<f64>,
    frames: Option<u32>,
    interpolation: Option<String>,
    dissolve: Option<String>,
    warp_curve: Option<String>,
    pairs: Option<Vec<PairJson>>,
    keys: Option<Vec<KeyJson>>,
    src_mesh: Option<Vec<Vec<[f64; 2]>>>,
    dst_mesh: Option<Vec<Vec<[f64; 2]>>>,
    filter: Option<String>,
    cutoff: Option<f64>,
    sampling: Option<String>,
    antialias: Option<String>,
    supersample: Option<u32>,
    border: Option<String>,
    bg: Option<Vec<f64>>,
    perp_scale: Option<bool>,
    dissolve_map: Option<String>,
    max_delay: Option<f64>,
    blend: Option<String>,
    fit: Option<String>,
    spline: Option<String>,
}

/// A mesh given in the JSON: rows top to bottom, vertices left to right, image coordinates.
pub type MeshRows = Vec<Vec<DVec2>>;

/// What corresponds between the two images.
#[derive(Clone, Debug)]
pub enum Correspondence {
    /// Static line pairs.
    Lines(Vec<LinePair>),
    /// Line pairs keyed over frames.
    LineKeys(LineKeys),
    /// A mesh pair (A side, B side).
    Mesh(MeshRows, MeshRows),
    /// Mesh pairs keyed over frames: `(frame, A side, B side)`.
    MeshKeys(Vec<(f64, MeshRows, MeshRows)>),
}

/// A parsed project.
#[derive(Clone, Debug)]
pub struct Project {
    /// Declared canvas size, if any.
    pub size: Option<(u32, u32)>,
    /// Image paths of the extension `images` field.
    pub images: (Option<String>, Option<String>),
    /// Lines or meshes.
    pub correspondence: Correspondence,
    /// The time of a single frame (`t`, default ½).
    pub t: f64,
    /// Number of frames (default 1).
    pub frames: u32,
    /// Line interpolation.
    pub interpolation: LineInterpolation,
    /// Warp options (weights, sampling, …).
    pub field: FieldOptions,
    /// Warp curve `s(t)`.
    pub warp_curve: Curve,
    /// Dissolve curve `α(t)`.
    pub dissolve: Curve,
    /// Path of a grey dissolve-delay map.
    pub dissolve_map: Option<String>,
    /// Maximum delay of the map (default ½).
    pub max_delay: f64,
    /// Blend space.
    pub blend: BlendSpace,
    /// Mesh warp filter: `true` for `box`, `false` for `linear` (Fant-like, default).
    pub box_filter: bool,
    /// Mesh warp: Fritsch–Carlson monotone splines instead of Catmull-Rom (`"spline":
    /// "monotone"`; default Catmull-Rom as the references).
    pub monotone_spline: bool,
    /// Size-mismatch policy name (`error`, `stretch`, `crop`, `letterbox`).
    pub fit: Option<String>,
}

fn pt(c: [f64; 2]) -> DVec2 {
    DVec2::new(c[0] + 0.5, c[1] + 0.5)
}

fn pairs_from(js: &[PairJson], global: LineWeights) -> Vec<LinePair> {
    js.iter()
        .map(|p| {
            let weights = (p.a.is_some() || p.b.is_some() || p.p.is_some()).then(|| LineWeights {
                a: p.a.unwrap_or(global.a),
                b: p.b.unwrap_or(global.b),
                p: p.p.unwrap_or(global.p),
            });
            LinePair {
                a: FeatureLine::new(pt(p.src[0]), pt(p.src[1])),
                b: FeatureLine::new(pt(p.dst[0]), pt(p.dst[1])),
                weights,
            }
        })
        .collect()
}

fn mesh_from(rows: &[Vec<[f64; 2]>]) -> MeshRows {
    rows.iter().map(|r| r.iter().map(|&c| pt(c)).collect()).collect()
}

fn bad(field: &'static str, message: impl Into<String>) -> ProjectError {
    ProjectError::BadField { field, message: message.into() }
}

impl Project {
    /// Parses a project (or a reference script's JSON).
    pub fn from_json(text: &str) -> Result<Project, ProjectError> {
        let js: ProjectJson = serde_json::from_str(text).map_err(ProjectError::Json)?;
        let weights = LineWeights {
            a: js.a.unwrap_or(LineWeights::DEFAULT.a),
            b: js.b.unwrap_or(LineWeights::DEFAULT.b),
            p: js.p.unwrap_or(LineWeights::DEFAULT.p),
        };
        weights.validate().map_err(|e| bad("a/b/p", e.to_string()))?;
        let correspondence = if let Some(p) = &js.pairs {
            Correspondence::Lines(pairs_from(p, weights))
        } else if let (Some(s), Some(d)) = (&js.src_mesh, &js.dst_mesh) {
            Correspondence::Mesh(mesh_from(s), mesh_from(d))
        } else if let Some(keys) = &js.keys {
            if keys.iter().all(|k| k.pairs.is_some()) && !keys.is_empty() {
                let k = keys
                    .iter()
                    .map(|k| (k.frame, pairs_from(k.pairs.as_deref().unwrap_or(&[]), weights)))
                    .collect();
                Correspondence::LineKeys(LineKeys::new(k).map_err(ProjectError::Keys)?)
            } else if keys.iter().all(|k| k.src_mesh.is_some() && k.dst_mesh.is_some())
                && !keys.is_empty()
            {
                let mut k: Vec<_> = keys
                    .iter()
                    .map(|k| {
                        (
                            k.frame,
                            mesh_from(k.src_mesh.as_deref().unwrap_or(&[])),
                            mesh_from(k.dst_mesh.as_deref().unwrap_or(&[])),
                        )
                    })
                    .collect();
                k.sort_by(|a, b| a.0.total_cmp(&b.0));
                Correspondence::MeshKeys(k)
            } else {
                return Err(bad(
                    "keys",
                    "every key needs \"pairs\", or every key \"src_mesh\" and \"dst_mesh\"",
                ));
            }
        } else {
            return Err(ProjectError::NoCorrespondence);
        };
        let interpolation = match js.interpolation.as_deref() {
            None | Some("endpoints") => LineInterpolation::Endpoints,
            Some("center") => LineInterpolation::CenterAngleLength,
            Some(o) => {
                return Err(bad(
                    "interpolation",
                    format!("{o:?} is not \"endpoints\" or \"center\""),
                ));
            }
        };
        let sampling = match js.sampling.as_deref() {
            None | Some("bilinear") => Sampling::Bilinear,
            Some("bicubic") => Sampling::Bicubic,
            Some(o) => {
                return Err(bad("sampling", format!("{o:?} is not \"bilinear\" or \"bicubic\"")));
            }
        };
        let antialias = match (js.antialias.as_deref(), js.supersample) {
            (Some("footprint"), _) => Antialias::Footprint,
            (Some("none"), _) => Antialias::None,
            (None | Some("supersample"), Some(s)) => Antialias::Supersample(s),
            (Some("supersample"), None) => Antialias::Supersample(2),
            (None, None) => Antialias::None,
            (Some(o), _) => {
                return Err(bad(
                    "antialias",
                    format!("{o:?} is not none, supersample or footprint"),
                ));
            }
        };
        let bg = match &js.bg {
            None => [0.0, 0.0, 0.0, 1.0],
            Some(v) if v.len() == 3 || v.len() == 4 => {
                let c = |i: usize| (v.get(i).copied().unwrap_or(255.0) / 255.0) as f32;
                [c(0), c(1), c(2), c(3)]
            }
            Some(_) => return Err(bad("bg", "needs 3 or 4 values (0–255)")),
        };
        let border = match js.border.as_deref() {
            None | Some("clamp") => Border::Clamp,
            Some("constant") => Border::Constant(bg),
            Some(o) => {
                return Err(bad("border", format!("{o:?} is not \"clamp\" or \"constant\"")));
            }
        };
        let field = FieldOptions {
            weights,
            cutoff: js.cutoff,
            sampling,
            antialias,
            border,
            perp_scale: js.perp_scale.unwrap_or(false),
        };
        field.validate().map_err(|e| bad("options", e.to_string()))?;
        let blend = match js.blend.as_deref() {
            None | Some("srgb") => BlendSpace::Srgb,
            Some("linear") => BlendSpace::Linear,
            Some("srgb-premultiplied") => BlendSpace::SrgbPremultiplied,
            Some("linear-premultiplied") => BlendSpace::LinearPremultiplied,
            Some(o) => {
                return Err(bad(
                    "blend",
                    format!(
                        "{o:?} is not \"srgb\", \"linear\", \"srgb-premultiplied\" or \"linear-premultiplied\""
                    ),
                ));
            }
        };
        let box_filter = match js.filter.as_deref() {
            None | Some("linear") => false,
            Some("box") => true,
            Some(o) => return Err(bad("filter", format!("{o:?} is not \"linear\" or \"box\""))),
        };
        let t = js.t.unwrap_or(0.5);
        if !t.is_finite() {
            return Err(bad("t", "must be a finite number"));
        }
        let max_delay = js.max_delay.unwrap_or(0.5);
        if !(0.0..1.0).contains(&max_delay) {
            return Err(bad("max_delay", "must be in [0, 1)"));
        }
        let warp_curve = Curve::parse(js.warp_curve.as_deref().unwrap_or("linear"))
            .map_err(|e| bad("warp_curve", e.to_string()))?;
        let dissolve = Curve::parse(js.dissolve.as_deref().unwrap_or("linear"))?;
        let frames = js.frames.unwrap_or(1);
        if frames == 0 {
            return Err(bad("frames", "must be ≥ 1"));
        }
        Ok(Project {
            size: js.width.zip(js.height),
            images: js.images.map_or((None, None), |i| (i.a, i.b)),
            correspondence,
            t,
            frames,
            interpolation,
            field,
            warp_curve,
            dissolve,
            dissolve_map: js.dissolve_map,
            max_delay,
            blend,
            box_filter,
            monotone_spline: match js.spline.as_deref() {
                None | Some("catmull-rom") => false,
                Some("monotone") => true,
                Some(o) => {
                    return Err(bad(
                        "spline",
                        format!("{o:?} is not \"catmull-rom\" or \"monotone\""),
                    ));
                }
            },
            fit: js.fit,
        })
    }

    /// The time of frame `k` of `frames`: `k/(frames − 1)`, or `t` for a single frame.
    pub fn time_of(&self, k: u32) -> f64 {
        if self.frames <= 1 { self.t } else { k as f64 / (self.frames - 1) as f64 }
    }
}

impl Project {
    /// The feature morph of output frame `frame` (line keys are evaluated there), or `None`
    /// for a mesh project. The dissolve map, if any, must be set by the caller.
    pub fn feature_morph(&self, frame: f64) -> Option<FeatureMorph> {
        let pairs = match &self.correspondence {
            Correspondence::Lines(p) => p.clone(),
            Correspondence::LineKeys(k) => k.at(frame),
            _ => return None,
        };
        Some(FeatureMorph {
            pairs,
            field: self.field,
            interpolation: self.interpolation,
            warp_curve: self.warp_curve.clone(),
            dissolve: Dissolve { curve: self.dissolve.clone(), map: None, space: self.blend },
        })
    }

    /// The mesh morph of output frame `frame` (grid keys are evaluated there). A line
    /// project gives [`MorphError::Grid`]. The dissolve map, if any, must be set by the caller.
    pub fn grid_morph(&self, frame: f64) -> Result<GridMorph, MorphError> {
        let (a, b) = match &self.correspondence {
            Correspondence::Mesh(a, b) => (Grid::new(a), Grid::new(b)),
            Correspondence::MeshKeys(k) => {
                let ka: Result<Vec<_>, _> =
                    k.iter().map(|(f, a, _)| Grid::new(a).map(|g| (*f, g))).collect();
                let kb: Result<Vec<_>, _> =
                    k.iter().map(|(f, _, b)| Grid::new(b).map(|g| (*f, g))).collect();
                let ka = GridKeys::new(&ka.map_err(MorphError::Grid)?).map_err(MorphError::Grid)?;
                let kb = GridKeys::new(&kb.map_err(MorphError::Grid)?).map_err(MorphError::Grid)?;
                (Ok(ka.at(frame)), Ok(kb.at(frame)))
            }
            _ => return Err(MorphError::NoMesh),
        };
        let options = GridOptions {
            filter: if self.box_filter { CoverageFilter::Box } else { CoverageFilter::Linear },
            spline: if self.monotone_spline {
                GridSpline::Monotone
            } else {
                GridSpline::CatmullRom
            },
            ..GridOptions::DEFAULT
        };
        let (a, b) = (a.map_err(MorphError::Grid)?, b.map_err(MorphError::Grid)?);
        if (a.nx(), a.ny()) != (b.nx(), b.ny()) {
            return Err(MorphError::Grid(GridError::ShapeMismatch {
                a: (a.nx(), a.ny()),
                b: (b.nx(), b.ny()),
            }));
        }
        Ok(GridMorph {
            a,
            b,
            options,
            warp_curve: self.warp_curve.clone(),
            dissolve: Dissolve { curve: self.dissolve.clone(), map: None, space: self.blend },
        })
    }

    /// Output frame `frame` (index into the sequence) at time `t`, lines or mesh.
    pub fn morph_frame(
        &self,
        a: &Raster,
        b: &Raster,
        frame: u32,
        t: f64,
    ) -> Result<Raster, MorphError> {
        match self.feature_morph(frame as f64) {
            Some(m) => Ok(m.frame(a, b, t)?.image),
            None => Ok(self.grid_morph(frame as f64)?.frame(a, b, t)?.image),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_reference_lines_json_with_per_line_weights() {
        let text = r#"{"name": "x", "convention": "...", "a": 0.5, "b": 2, "p": 0.5, "t": 0.25,
            "pairs": [{"src": [[0, 0], [10, 0]], "dst": [[1, 1], [11, 1]], "b": 1.5}]}"#;
        let p = Project::from_json(text).unwrap();
        let Correspondence::Lines(l) = &p.correspondence else { panic!("lines expected") };
        assert_eq!(l[0].a.p, DVec2::new(0.5, 0.5));
        assert_eq!(l[0].weights, Some(LineWeights { a: 0.5, b: 1.5, p: 0.5 }));
        assert_eq!(p.t, 0.25);
        assert_eq!(p.field.weights.a, 0.5);
    }

    #[test]
    fn names_the_bad_field() {
        let e = Project::from_json(r#"{"pairs": [], "interpolation": "spline"}"#).unwrap_err();
        assert!(e.to_string().contains("interpolation"), "{e}");
        let e = Project::from_json(r#"{"a": 1}"#).unwrap_err();
        assert!(matches!(e, ProjectError::NoCorrespondence));
        let e = Project::from_json(r#"{"pairs": [{"src": [[0,0]], "dst": [[0,0],[1,1]]}]}"#)
            .unwrap_err();
        assert!(matches!(e, ProjectError::Json(_)));
        let e = Project::from_json(r#"{"pairs": [], "dissolve": "wobble"}"#).unwrap_err();
        assert!(e.to_string().contains("wobble"), "{e}");
    }

    #[test]
    fn grid_morph_refuses_grids_of_different_shapes() {
        let p = Project::from_json(
            r#"{"src_mesh": [[[0,0],[9,0]],[[0,9],[9,9]]],
                "dst_mesh": [[[0,0],[4,0],[9,0]],[[0,9],[4,9],[9,9]]]}"#,
        )
        .unwrap();
        let Err(e) = p.grid_morph(0.0) else { panic!("shapes differ") };
        assert_eq!(e.to_string(), "grids differ in shape: 2×2 vs 3×2");
    }
}

//! The JSON deformation spec `{"stages": [ ... ]}` (serde), applied in order to a mesh.
//!
//! Every stage is an object with a `"type"`:
//! - `"lattice"`: every field of the anchors' `latspec.py` schema as is (`origin`, `size`,
//!   `fit: {padding}`, `rotation_deg`, `resolution`, `interpolation`, `outside`, `strength`,
//!   `units`, `displacements: [{index, delta}]`, `random: {seed, amplitude}`), plus `basis`
//!   (one name or one per axis: `bernstein | linear | cardinal | catmull_rom | bspline`; default
//!   `bspline`), `outside_policy` (`untouched | extend | extrapolate | falloff`, default
//!   `untouched` for Bernstein, `extend` otherwise), `outside_falloff_distance` and `weights`
//!   (one per vertex).
//! - `"simple_deform"`: Blender's `SimpleDeform` (`mode`, `angle` degrees or `factor`, `axis`,
//!   `limits`, `lock`, `origin: {location, rotation_deg}`).
//! - `"pull"`: picking and pulling (`seeds` or `seed_near`, `move`, `radius`, `falloff`, `k`,
//!   `metric`, `hops`, `blender_threads`).
//! - `"taper"`, `"twist"`, `"bend"`, `"flare"`, `"squash"`, `"sine"`, `"wave"`: the global
//!   deformers of [`GlobalDeform`], each with an optional `frame: {location, rotation_deg}`.
//! - `"grid2d"`: Burtnyk's grid (`origin`, `spacing`, `resolution`, `displacements:
//!   [{index: [i, j], delta: [dx, dy]}]`, `plane`: `"xy" | "xz" | "yz"`).
//! - `"polyline"`: polyline deformation (`points`, `deformed`: lists of `[x, y]`, `plane`).
//! - `"cylindrical"` / `"spherical"`: Coquillart's lattices (`frame`, `radius`, `height`,
//!   `resolution: [nr, nθ, nz]`, `basis`, `displacements: [{index: [ir, iθ, iz], delta}]` in
//!   world units; collapsed nodes share one control point).
//!
//! Animation: any numeric field of a stage may be keyed by `"animate": {"field": [[frame,
//! value], ...]}` (values are numbers or arrays of numbers, linearly interpolated and held
//! beyond the ends); [`Spec::at_frame`] resolves them.
//!
//! `random` draws exactly numpy's `default_rng(seed).uniform(-1, 1, (nu, nv, nw, 3))`, as
//! latspec.py does, so a spec with `random` is the anchors' lattice.

use std::fmt;

use geom::{DAffine3, DMat3, DVec2, DVec3, EulerRot, Mesh};
use serde::Deserialize;
use serde_json::Value;

use crate::barr::{ChapterBend, Flare, Global, GlobalDeform, Profile, Sine, Squash, Wave};
use crate::basis::Basis;
use crate::curvilinear::{CurvilinearKind, CurvilinearLattice};
use crate::ffd::{FfdBinding, FfdOptions, OutsidePolicy};
use crate::grid2d::{Grid2, Grid2Binding};
use crate::lattice::{Lattice, Parallelepiped};
use crate::polyline::PolylineBinding;
use crate::pull::{Falloff, Metric, PullBinding, nearest_vertex};
use crate::simple_deform::{Axis, SimpleDeform, SimpleDeformMode};

/// Errors of parsing or applying a spec: the stage (index and type), the field and the problem.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    /// Index of the stage in `stages` (`None` for the whole document).
    pub stage: Option<usize>,
    /// The offending field (e.g. `"resolution[1]"`), or empty.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl SpecError {
    fn new(stage: Option<usize>, field: impl Into<String>, message: impl Into<String>) -> Self {
        SpecError { stage, field: field.into(), message: message.into() }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(s) = self.stage {
            write!(f, "stages[{s}]")?;
            if !self.field.is_empty() {
                write!(f, ".{}", self.field)?;
            }
            write!(f, ": ")?;
        } else if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for SpecError {}

/// A parsed spec: the stages in order, each kept as JSON (for animation) and parsed.
#[derive(Clone, Debug)]
pub struct Spec {
    raw: Vec<Value>,
    stages: Vec<Stage>,
}

/// One name or one per axis.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum OneOrThree {
    /// The same on every axis.
    One(String),
    /// Per axis.
    Three([String; 3]),
}

impl OneOrThree {
    fn names(&self) -> [String; 3] {
        match self {
            OneOrThree::One(s) => [s.clone(), s.clone(), s.clone()],
            OneOrThree::Three(a) => a.clone(),
        }
    }
}

/// `{"padding": p}`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fit {
    /// Growth of the bounding box on every side, as a fraction of its extent.
    #[serde(default = "default_padding")]
    pub padding: f64,
}

fn default_padding() -> f64 {
    0.05
}

/// One control-point displacement.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Displacement {
    /// `[i, j, k]`; negative values count from the end (as in Python).
    pub index: [i64; 3],
    /// The displacement (world units or fractions of the box size, see `units`).
    pub delta: [f64; 3],
}

/// `{"seed": s, "amplitude": a}`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomField {
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// Amplitude of the uniform normalised displacement.
    #[serde(default = "default_amp")]
    pub amplitude: f64,
}

fn default_amp() -> f64 {
    0.05
}

/// A lattice stage (latspec.py's schema plus `basis` and `outside_policy`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeStage {
    /// Box corner (control point 0, 0, 0).
    pub origin: Option<[f64; 3]>,
    /// Box edge lengths along its own axes.
    pub size: Option<[f64; 3]>,
    /// Fit the box to the input's bounds when origin/size are absent.
    pub fit: Option<Fit>,
    /// Box rotation `Rx·Ry·Rz` in degrees.
    #[serde(default)]
    pub rotation_deg: [f64; 3],
    /// Control points per axis.
    pub resolution: [i64; 3],
    /// Blender's interpolation names.
    pub interpolation: Option<OneOrThree>,
    /// Our basis names (takes precedence over `interpolation`).
    pub basis: Option<OneOrThree>,
    /// Blender's `use_outside`.
    #[serde(default)]
    pub outside: bool,
    /// Modifier strength.
    #[serde(default = "one")]
    pub strength: f64,
    /// `"world"` or `"normalized"`.
    #[serde(default = "world")]
    pub units: String,
    /// Control-point displacements.
    #[serde(default)]
    pub displacements: Vec<Displacement>,
    /// Random normalised displacements.
    pub random: Option<RandomField>,
    /// `untouched | extend | extrapolate | falloff`.
    pub outside_policy: Option<String>,
    /// Distance of the `falloff` policy.
    pub outside_falloff_distance: Option<f64>,
    /// Per-vertex weights.
    pub weights: Option<Vec<f64>>,
}

fn one() -> f64 {
    1.0
}
fn world() -> String {
    "world".into()
}

/// `{"location": [..], "rotation_deg": [..]}` (Blender's XYZ Euler).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Translation.
    #[serde(default)]
    pub location: [f64; 3],
    /// XYZ Euler angles in degrees (X applied first).
    #[serde(default)]
    pub rotation_deg: [f64; 3],
}

impl Placement {
    /// The world matrix.
    pub fn matrix(&self) -> DAffine3 {
        let r = self.rotation_deg.map(f64::to_radians);
        DAffine3::from_mat3_translation(
            DMat3::from_euler(EulerRot::ZYX, r[2], r[1], r[0]),
            DVec3::from_array(self.location),
        )
    }
}

/// A `SimpleDeform` stage.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimpleDeformStage {
    /// `twist | bend | taper | stretch`.
    pub mode: String,
    /// Degrees (twist, bend).
    pub angle: Option<f64>,
    /// Factor (taper, stretch).
    pub factor: Option<f64>,
    /// `"X" | "Y" | "Z"` (default X, as Blender).
    #[serde(default = "axis_x")]
    pub axis: String,
    /// Limits.
    #[serde(default = "limits01")]
    pub limits: [f64; 2],
    /// Locked axes.
    #[serde(default)]
    pub lock: Vec<String>,
    /// Origin frame.
    pub origin: Option<Placement>,
}

fn axis_x() -> String {
    "X".into()
}
fn limits01() -> [f64; 2] {
    [0.0, 1.0]
}

/// A pull stage.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PullStage {
    /// Seed vertex indices.
    pub seeds: Option<Vec<i64>>,
    /// Or: the vertex nearest to this point.
    pub seed_near: Option<[f64; 3]>,
    /// Displacement of the seeds.
    #[serde(rename = "move")]
    pub displacement: [f64; 3],
    /// Radius (not needed for `edge_hops` when `hops` is given).
    pub radius: Option<f64>,
    /// Falloff name (default smooth).
    #[serde(default = "smooth")]
    pub falloff: String,
    /// Eq. 4.1's k.
    #[serde(default)]
    pub k: i32,
    /// Metric name (default euclidean).
    #[serde(default = "euclid")]
    pub metric: String,
    /// Eq. 4.1's n for `edge_hops`.
    pub hops: Option<u32>,
    /// For `geodesic`: the thread count of the Blender to agree with (default: this machine's,
    /// [`crate::blender_thread_count`]); it changes Blender's result from 1000 faces on.
    pub blender_threads: Option<u32>,
}

fn smooth() -> String {
    "smooth".into()
}
fn euclid() -> String {
    "euclidean".into()
}

/// A global-deformer stage (`taper`, `twist`, `bend`, `flare`, `squash`, `sine`, `wave`).
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GlobalStage {
    /// Handle frame.
    pub frame: Option<Placement>,
    /// taper: `r(z) = a + b z`; twist: `θ(z)` in degrees `a + b z`.
    pub a: Option<f64>,
    /// Slope of the linear profile.
    pub b: Option<f64>,
    /// taper/twist: a `[[z, value], ...]` table instead (twist values in degrees).
    pub profile: Option<Vec<[f64; 2]>>,
    /// bend: centre y.
    pub y0: Option<f64>,
    /// bend: region start.
    pub z_min: Option<f64>,
    /// bend: region end.
    pub z_max: Option<f64>,
    /// bend: degrees per unit.
    pub rate_deg: Option<f64>,
    /// flare: start scales.
    pub start: Option<[f64; 2]>,
    /// flare: end scales.
    pub end: Option<[f64; 2]>,
    /// flare: bulge.
    pub curve: Option<f64>,
    /// Lower bound.
    pub low: Option<f64>,
    /// Upper bound.
    pub high: Option<f64>,
    /// squash: factor.
    pub factor: Option<f64>,
    /// squash: expand.
    pub expand: Option<f64>,
    /// squash: peak position.
    pub max_expand_pos: Option<f64>,
    /// sine/wave: amplitude.
    pub amplitude: Option<f64>,
    /// sine/wave: wavelength.
    pub wavelength: Option<f64>,
    /// sine/wave: offset in degrees.
    pub offset_deg: Option<f64>,
    /// sine/wave: dropoff.
    pub dropoff: Option<f64>,
    /// wave: inner radius.
    pub min_radius: Option<f64>,
    /// wave: outer radius.
    pub max_radius: Option<f64>,
}

/// A 2D displacement of grid point `[i, j]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Displacement2 {
    /// `[i, j]`.
    pub index: [usize; 2],
    /// `[dx, dy]`.
    pub delta: [f64; 2],
}

/// A `grid2d` stage.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid2dStage {
    /// Grid point `(0, 0)`.
    pub origin: [f64; 2],
    /// Cell size.
    pub spacing: [f64; 2],
    /// Points per axis (≥ 2).
    pub resolution: [usize; 2],
    /// Moved grid points.
    #[serde(default)]
    pub displacements: Vec<Displacement2>,
    /// `"xy"` (default), `"xz"` or `"yz"`.
    #[serde(default = "plane_xy")]
    pub plane: String,
}

fn plane_xy() -> String {
    "xy".into()
}

/// A `polyline` stage.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolylineStage {
    /// The rest polyline.
    pub points: Vec<[f64; 2]>,
    /// The moved polyline (same count).
    pub deformed: Vec<[f64; 2]>,
    /// `"xy"` (default), `"xz"` or `"yz"`.
    #[serde(default = "plane_xy")]
    pub plane: String,
}

/// A control-point displacement of a curvilinear lattice.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeDisplacement {
    /// `[ir, iθ, iz]` grid node.
    pub index: [usize; 3],
    /// World displacement.
    pub delta: [f64; 3],
}

/// A `cylindrical` or `spherical` stage.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurvilinearStage {
    /// Local → world placement (axis = local z).
    pub frame: Option<Placement>,
    /// Radius.
    pub radius: f64,
    /// Height (cylinder).
    #[serde(default = "one")]
    pub height: f64,
    /// `[nr, nθ, nz]`.
    pub resolution: [usize; 3],
    /// Basis (one or per axis; default bspline).
    pub basis: Option<OneOrThree>,
    /// Moved control points.
    #[serde(default)]
    pub displacements: Vec<NodeDisplacement>,
}

/// A parsed stage.
#[derive(Clone, Debug)]
pub enum Stage {
    /// FFD lattice.
    Lattice(Box<LatticeStage>),
    /// Blender `SimpleDeform`.
    SimpleDeform(SimpleDeformStage),
    /// Picking and pulling.
    Pull(PullStage),
    /// A global deformer, with its type name.
    Global(String, Box<GlobalStage>),
    /// 2D grid.
    Grid2d(Grid2dStage),
    /// Polyline.
    Polyline(PolylineStage),
    /// Cylindrical (`true`: spherical) lattice.
    Curvilinear(bool, Box<CurvilinearStage>),
}

impl Spec {
    /// Parses a spec document.
    pub fn from_json(text: &str) -> Result<Spec, SpecError> {
        let v: Value = serde_json::from_str(text)
            .map_err(|e| SpecError::new(None, "", format!("invalid JSON: {e}")))?;
        Spec::from_value(&v)
    }

    /// Parses a spec from a JSON value.
    pub fn from_value(v: &Value) -> Result<Spec, SpecError> {
        let stages = v.get("stages").and_then(Value::as_array).ok_or_else(|| {
            SpecError::new(None, "stages", "the spec must be an object with a \"stages\" array")
        })?;
        let raw: Vec<Value> = stages.clone();
        let stages =
            raw.iter().enumerate().map(|(i, s)| parse_stage(i, s)).collect::<Result<_, _>>()?;
        Ok(Spec { raw, stages })
    }

    /// The stages.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// Whether any stage has `animate` keys.
    pub fn is_animated(&self) -> bool {
        self.raw.iter().any(|s| s.get("animate").is_some())
    }

    /// The frame range covered by the keys (`None` when nothing is animated).
    pub fn key_range(&self) -> Option<(f64, f64)> {
        let mut r: Option<(f64, f64)> = None;
        for s in &self.raw {
            if let Some(Value::Object(a)) = s.get("animate") {
                for keys in a.values() {
                    for k in keys.as_array().into_iter().flatten() {
                        if let Some(f) = k.get(0).and_then(Value::as_f64) {
                            r = Some(r.map_or((f, f), |(lo, hi)| (lo.min(f), hi.max(f))));
                        }
                    }
                }
            }
        }
        r
    }

    /// The spec with every `animate` key resolved at `frame`.
    pub fn at_frame(&self, frame: f64) -> Result<Spec, SpecError> {
        let mut raw = self.raw.clone();
        for (i, s) in raw.iter_mut().enumerate() {
            let Some(anim) = s.get("animate").cloned() else { continue };
            let Value::Object(anim) = anim else {
                return Err(SpecError::new(Some(i), "animate", "must be an object of key lists"));
            };
            let obj = s.as_object_mut().expect("stage is an object");
            obj.remove("animate");
            for (field, keys) in anim {
                let v = interpolate_keys(&keys, frame)
                    .map_err(|m| SpecError::new(Some(i), format!("animate.{field}"), m))?;
                obj.insert(field, v);
            }
        }
        Spec::from_value(&serde_json::json!({ "stages": raw }))
    }

    /// Applies every stage in order to the mesh's positions; returns the new positions
    /// (same order as the input vertices).
    pub fn apply(&self, mesh: &Mesh) -> Result<Vec<DVec3>, SpecError> {
        let mut pos = mesh.positions.clone();
        for (i, st) in self.stages.iter().enumerate() {
            apply_stage(i, st, mesh, &mut pos)?;
            if let Some(v) = pos.iter().position(|p| !p.is_finite()) {
                return Err(SpecError::new(
                    Some(i),
                    "",
                    format!(
                        "moves vertex {v} to a non-finite position {}: a displacement, angle or factor is too large",
                        pos[v]
                    ),
                ));
            }
        }
        Ok(pos)
    }
}

fn interpolate_keys(keys: &Value, frame: f64) -> Result<Value, String> {
    let list = keys.as_array().ok_or("keys must be a list of [frame, value]")?;
    let mut k: Vec<(f64, &Value)> = Vec::new();
    for (n, e) in list.iter().enumerate() {
        let f =
            e.get(0).and_then(Value::as_f64).ok_or(format!("key {n}: [frame, value] expected"))?;
        let v = e.get(1).ok_or(format!("key {n}: missing value"))?;
        if let Some(last) = k.last()
            && f < last.0
        {
            return Err(format!("key {n}: frames must not decrease"));
        }
        k.push((f, v));
    }
    if k.is_empty() {
        return Err("no keys".into());
    }
    let i = k.partition_point(|e| e.0 <= frame);
    if i == 0 {
        return Ok(k[0].1.clone());
    }
    if i == k.len() {
        return Ok(k[k.len() - 1].1.clone());
    }
    let (a, b) = (k[i - 1], k[i]);
    let t = if b.0 > a.0 { (frame - a.0) / (b.0 - a.0) } else { 1.0 };
    lerp_value(a.1, b.1, t)
}

fn lerp_value(a: &Value, b: &Value, t: f64) -> Result<Value, String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap_or(0.0), y.as_f64().unwrap_or(0.0));
            Ok(serde_json::json!(x + (y - x) * t))
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => Ok(Value::Array(
            x.iter().zip(y).map(|(p, q)| lerp_value(p, q, t)).collect::<Result<_, _>>()?,
        )),
        _ => Err("keyed values must be numbers or equal-length arrays of numbers".into()),
    }
}

fn parse_stage(i: usize, v: &Value) -> Result<Stage, SpecError> {
    let ty = v
        .get("type")
        .and_then(Value::as_str)
        .ok_or_else(|| SpecError::new(Some(i), "type", "every stage needs a \"type\" string"))?
        .to_string();
    let mut body = v.clone();
    if let Some(o) = body.as_object_mut() {
        o.remove("type");
        o.remove("animate");
    }
    fn de<T: serde::de::DeserializeOwned>(i: usize, ty: &str, body: Value) -> Result<T, SpecError> {
        serde_json::from_value::<T>(body.clone()).map_err(|e| {
            let e = e.to_string();
            // serde names unknown and missing fields but not a field of the wrong type or value:
            // the field is the one whose removal changes the error (descending into objects).
            let mut path: Vec<String> = Vec::new();
            loop {
                let mut at = &body;
                for k in &path {
                    at = &at[k.as_str()];
                }
                let Some(obj) = at.as_object() else { break };
                let culprit = obj.keys().find(|k| {
                    let mut less = body.clone();
                    let mut node = &mut less;
                    for p in &path {
                        node = &mut node[p.as_str()];
                    }
                    if let Some(o) = node.as_object_mut() {
                        o.remove(*k);
                    }
                    serde_json::from_value::<T>(less)
                        .map_or_else(|e2| e2.to_string() != e, |_| true)
                });
                match culprit {
                    Some(k) => path.push(k.clone()),
                    None => break,
                }
            }
            SpecError::new(Some(i), path.join("."), format!("{ty}: {e}"))
        })
    }
    Ok(match ty.as_str() {
        "lattice" => Stage::Lattice(Box::new(de(i, &ty, body)?)),
        "simple_deform" => Stage::SimpleDeform(de(i, &ty, body)?),
        "pull" => Stage::Pull(de(i, &ty, body)?),
        "taper" | "twist" | "bend" | "flare" | "squash" | "sine" | "wave" => {
            Stage::Global(ty.clone(), Box::new(de(i, &ty, body)?))
        }
        "grid2d" => Stage::Grid2d(de(i, &ty, body)?),
        "polyline" => Stage::Polyline(de(i, &ty, body)?),
        "cylindrical" | "spherical" => {
            Stage::Curvilinear(ty == "spherical", Box::new(de(i, &ty, body)?))
        }
        other => {
            return Err(SpecError::new(
                Some(i),
                "type",
                format!(
                    "unknown stage type {other:?} (expected lattice, simple_deform, pull, taper, twist, bend, flare, squash, sine, wave, grid2d, polyline, cylindrical or spherical)"
                ),
            ));
        }
    })
}

/// numpy's `default_rng(seed).uniform(-1, 1)`, bit for bit: `SeedSequence(seed)` (the
/// `seed_seq_fe` hash, a pool of four 32-bit words) seeds `PCG64` (128-bit LCG, XSL-RR output),
/// and each draw is `−1 + 2 · (next_u64 >> 11) · 2⁻⁵³`. latspec.py's `random` field uses it, so
/// a spec with `random` moves the control points exactly as the anchors do.
pub(crate) struct NumpyUniform {
    state: u128,
    inc: u128,
}

impl NumpyUniform {
    const MULT: u128 = (2_549_297_995_355_413_924u128 << 64) + 4_865_540_595_714_422_341;

    /// `numpy.random.default_rng(seed)`.
    pub(crate) fn new(seed: u64) -> Self {
        const INIT_A: u32 = 0x43b0_d7e5;
        const MULT_A: u32 = 0x931e_8875;
        const INIT_B: u32 = 0x8b51_f9dd;
        const MULT_B: u32 = 0x58f3_8ded;
        const MIX_L: u32 = 0xca01_f9dd;
        const MIX_R: u32 = 0x4973_f715;
        let entropy: Vec<u32> = if seed >> 32 == 0 {
            vec![seed as u32]
        } else {
            vec![seed as u32, (seed >> 32) as u32]
        };
        let mut hash = INIT_A;
        let mut hashmix = |v: u32| {
            let mut v = v ^ hash;
            hash = hash.wrapping_mul(MULT_A);
            v = v.wrapping_mul(hash);
            v ^ (v >> 16)
        };
        let mix = |x: u32, y: u32| {
            let r = MIX_L.wrapping_mul(x).wrapping_sub(MIX_R.wrapping_mul(y));
            r ^ (r >> 16)
        };
        let mut pool = [0u32; 4];
        for (i, p) in pool.iter_mut().enumerate() {
            *p = hashmix(entropy.get(i).copied().unwrap_or(0));
        }
        for src in 0..4 {
            for dst in 0..4 {
                if src != dst {
                    let h = hashmix(pool[src]);
                    pool[dst] = mix(pool[dst], h);
                }
            }
        }
        let mut hash = INIT_B;
        let mut words = [0u64; 4];
        for (i, w) in words.iter_mut().enumerate() {
            let mut half = [0u32; 2];
            for (k, h) in half.iter_mut().enumerate() {
                let mut v = pool[(2 * i + k) % 4] ^ hash;
                hash = hash.wrapping_mul(MULT_B);
                v = v.wrapping_mul(hash);
                *h = v ^ (v >> 16);
            }
            *w = half[0] as u64 | (half[1] as u64) << 32;
        }
        let init_state = (words[0] as u128) << 64 | words[1] as u128;
        let init_seq = (words[2] as u128) << 64 | words[3] as u128;
        let mut g = NumpyUniform { state: 0, inc: init_seq << 1 | 1 };
        g.step();
        g.state = g.state.wrapping_add(init_state);
        g.step();
        g
    }

    fn step(&mut self) {
        self.state = self.state.wrapping_mul(Self::MULT).wrapping_add(self.inc);
    }

    /// `PCG64`'s next 64-bit output.
    fn next_u64(&mut self) -> u64 {
        self.step();
        let s = self.state;
        ((s >> 64) as u64 ^ s as u64).rotate_right((s >> 122) as u32)
    }

    /// The next `uniform(-1, 1)`.
    pub(crate) fn next(&mut self) -> f64 {
        -1.0 + 2.0 * ((self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0))
    }
}

/// The rest lattice, posed lattice and FFD options of a lattice stage, for the given input
/// positions (used by `fit`).
pub fn build_lattice(
    stage: usize,
    l: &LatticeStage,
    positions: &[DVec3],
) -> Result<(Lattice, Lattice, FfdOptions), SpecError> {
    let err = |f: &str, m: String| SpecError::new(Some(stage), f, m);
    let mut res = [0usize; 3];
    for (a, (r, &given)) in res.iter_mut().zip(&l.resolution).enumerate() {
        if given < 1 {
            return Err(err(
                &format!("resolution[{a}]"),
                format!("is {given}: every axis needs at least one control point"),
            ));
        }
        *r = given as usize;
    }
    let (origin, size) = match (l.origin, l.size) {
        (Some(o), Some(s)) => (DVec3::from_array(o), DVec3::from_array(s)),
        (None, None) | (Some(_), None) | (None, Some(_)) => {
            if l.origin.is_some() != l.size.is_some() {
                return Err(err(
                    if l.origin.is_some() { "size" } else { "origin" },
                    "origin and size go together".into(),
                ));
            }
            let pad = l.fit.as_ref().map_or(0.05, |f| f.padding);
            if !pad.is_finite() || pad <= -0.5 {
                return Err(err(
                    "fit.padding",
                    format!(
                        "must be a finite number above -0.5 (the box is the bounds grown by padding × extent on every side), got {pad}"
                    ),
                ));
            }
            if positions.is_empty() {
                return Err(err("fit", "cannot fit a box to a mesh without vertices".into()));
            }
            let b = geom::Aabb::from_points(positions);
            let ext = (b.max - b.min).max(DVec3::splat(1e-9));
            (b.min - ext * pad, ext * (1.0 + 2.0 * pad))
        }
    };
    if let Some(a) = (0..3).find(|&a| size[a] == 0.0) {
        return Err(err(&format!("size[{a}]"), "is 0: a zero-size box has no volume".into()));
    }
    let rot = DVec3::from_array(l.rotation_deg.map(f64::to_radians));
    let frame =
        Parallelepiped::from_box(origin, size, rot).map_err(|e| err("size", e.to_string()))?;
    let rest = Lattice::new(frame, res).map_err(|e| err("resolution", e.to_string()))?;
    // bases
    let names = match (&l.basis, &l.interpolation) {
        (Some(b), _) => b.names(),
        (None, Some(i)) => i.names(),
        (None, None) => ["bspline".to_string(), "bspline".to_string(), "bspline".to_string()],
    };
    let field = if l.basis.is_some() { "basis" } else { "interpolation" };
    let mut basis = [Basis::BSpline; 3];
    for a in 0..3 {
        basis[a] = Basis::from_name(&names[a]).ok_or_else(|| {
            err(
                field,
                format!(
                    "unknown basis {:?} (bernstein, linear, cardinal, catmull_rom, bspline)",
                    names[a]
                ),
            )
        })?;
    }
    let all_bern = basis.iter().all(|b| *b == Basis::Bernstein);
    let outside = match l.outside_policy.as_deref() {
        None => {
            if all_bern {
                OutsidePolicy::Untouched
            } else {
                OutsidePolicy::Extend
            }
        }
        Some("untouched") => OutsidePolicy::Untouched,
        Some("extend") => OutsidePolicy::Extend,
        Some("extrapolate") => OutsidePolicy::Extrapolate,
        Some("falloff") => {
            let d = l.outside_falloff_distance.ok_or_else(|| {
                err(
                    "outside_falloff_distance",
                    "is required with outside_policy \"falloff\"".into(),
                )
            })?;
            if !(d > 0.0 && d.is_finite()) {
                return Err(err("outside_falloff_distance", format!("must be positive, got {d}")));
            }
            OutsidePolicy::Falloff { distance: d }
        }
        Some(o) => {
            return Err(err(
                "outside_policy",
                format!("unknown policy {o:?} (untouched, extend, extrapolate, falloff)"),
            ));
        }
    };
    if !l.strength.is_finite() {
        return Err(err("strength", "is not finite".into()));
    }
    // displacements, normalised (box-local, fraction of size) like PyGeM's array_mu
    let r = crate::lattice::rotation_xyz(rot);
    let n = rest.len();
    let mut mu = vec![DVec3::ZERO; n];
    if let Some(rf) = &l.random {
        if !rf.amplitude.is_finite() {
            return Err(err("random.amplitude", "is not finite".into()));
        }
        let mut g = NumpyUniform::new(rf.seed);
        // numpy's (i, j, k, xyz) C order
        for i in 0..res[0] {
            for j in 0..res[1] {
                for k in 0..res[2] {
                    let d = DVec3::new(g.next(), g.next(), g.next()) * rf.amplitude;
                    mu[rest.index(i, j, k)] += d;
                }
            }
        }
    }
    let world = match l.units.as_str() {
        "world" => true,
        "normalized" => false,
        u => return Err(err("units", format!("must be \"world\" or \"normalized\", got {u:?}"))),
    };
    for (di, d) in l.displacements.iter().enumerate() {
        let mut ijk = [0usize; 3];
        for a in 0..3 {
            let x = d.index[a];
            let n = res[a] as i64;
            let y = if x < 0 { x + n } else { x };
            if !(0..n).contains(&y) {
                return Err(err(
                    &format!("displacements[{di}].index[{a}]"),
                    format!("{x} is out of range for {n} control points"),
                ));
            }
            ijk[a] = y as usize;
        }
        let delta = DVec3::from_array(d.delta);
        if !delta.is_finite() {
            return Err(err(
                &format!("displacements[{di}].delta"),
                "is not finite (NaN displacement)".into(),
            ));
        }
        let local = if world { (r.transpose() * delta) / size } else { delta };
        mu[rest.index(ijk[0], ijk[1], ijk[2])] += local;
    }
    let mut posed = rest.clone();
    for (idx, p) in posed.points_mut().iter_mut().enumerate() {
        *p += r * (mu[idx] * size);
    }
    if l.outside {
        posed = posed.with_outside_shell();
    }
    let opts = FfdOptions { basis, outside, strength: l.strength };
    Ok((rest, posed, opts))
}

fn plane_axes(p: &str) -> Option<(usize, usize)> {
    match p {
        "xy" => Some((0, 1)),
        "xz" => Some((0, 2)),
        "yz" => Some((1, 2)),
        _ => None,
    }
}

fn apply_stage(i: usize, st: &Stage, mesh: &Mesh, pos: &mut [DVec3]) -> Result<(), SpecError> {
    let err = |f: &str, m: String| SpecError::new(Some(i), f, m);
    match st {
        Stage::Lattice(l) => {
            let (rest, posed, opts) = build_lattice(i, l, pos)?;
            let mut b =
                FfdBinding::with_options(pos, &rest, opts).map_err(|e| err("", e.to_string()))?;
            if let Some(w) = &l.weights {
                b = b.with_weights(w.clone()).map_err(|e| err("weights", e.to_string()))?;
            }
            b.apply(&posed, pos).map_err(|e| err("", e.to_string()))?;
        }
        Stage::SimpleDeform(s) => {
            let mode = match s.mode.as_str() {
                "twist" => SimpleDeformMode::Twist,
                "bend" => SimpleDeformMode::Bend,
                "taper" => SimpleDeformMode::Taper,
                "stretch" => SimpleDeformMode::Stretch,
                m => {
                    return Err(err(
                        "mode",
                        format!("unknown mode {m:?} (twist, bend, taper, stretch)"),
                    ));
                }
            };
            let amount = match mode {
                SimpleDeformMode::Twist | SimpleDeformMode::Bend => s
                    .angle
                    .ok_or_else(|| err("angle", format!("is required for {}", s.mode)))?
                    .to_radians(),
                _ => {
                    s.factor.ok_or_else(|| err("factor", format!("is required for {}", s.mode)))?
                }
            };
            let axis = Axis::from_name(&s.axis)
                .ok_or_else(|| err("axis", format!("must be X, Y or Z, got {:?}", s.axis)))?;
            let mut lock = [false; 3];
            for (n, l) in s.lock.iter().enumerate() {
                let a = Axis::from_name(l).ok_or_else(|| {
                    err(&format!("lock[{n}]"), format!("must be X, Y or Z, got {l:?}"))
                })?;
                lock[a.index()] = true;
            }
            let mut d = SimpleDeform::new(mode, amount)
                .with_axis(axis)
                .with_limits(s.limits[0], s.limits[1])
                .with_lock(lock);
            if let Some(o) = &s.origin {
                d = d.with_origin(o.matrix());
            }
            d.apply(pos).map_err(|e| err("", e.to_string()))?;
        }
        Stage::Pull(p) => {
            let seeds: Vec<usize> = match (&p.seeds, p.seed_near) {
                (Some(s), _) => {
                    let mut out = Vec::with_capacity(s.len());
                    for (n, &x) in s.iter().enumerate() {
                        if x < 0 || x as usize >= pos.len() {
                            return Err(err(
                                &format!("seeds[{n}]"),
                                format!("{x} is out of range: the mesh has {} vertices", pos.len()),
                            ));
                        }
                        out.push(x as usize);
                    }
                    out
                }
                (None, Some(q)) => vec![
                    nearest_vertex(pos, DVec3::from_array(q))
                        .ok_or_else(|| err("seed_near", "the mesh has no vertices".into()))?,
                ],
                (None, None) => return Err(err("seeds", "give \"seeds\" or \"seed_near\"".into())),
            };
            let falloff = Falloff::from_name(&p.falloff, p.k).ok_or_else(|| {
                err("falloff", format!("unknown falloff {:?} (smooth, sphere, root, inverse_square, sharp, linear, constant, power)", p.falloff))
            })?;
            let metric = Metric::from_name(&p.metric).ok_or_else(|| {
                err(
                    "metric",
                    format!(
                        "unknown metric {:?} (euclidean, geodesic, edge_path, edge_hops)",
                        p.metric
                    ),
                )
            })?;
            let range = if metric == Metric::EdgeHops {
                match (p.hops, p.radius) {
                    (Some(h), _) => h as f64,
                    (None, Some(r)) => r,
                    _ => return Err(err("hops", "is required for metric edge_hops".into())),
                }
            } else {
                p.radius.ok_or_else(|| err("radius", "is required".into()))?
            };
            let mv = DVec3::from_array(p.displacement);
            if !mv.is_finite() {
                return Err(err("move", "has a NaN or infinite component".into()));
            }
            let m = Mesh::from_raw(
                pos.to_vec(),
                mesh.raw_faces().0.to_vec(),
                mesh.raw_faces().1.to_vec(),
            )
            .map_err(|e| err("", e.to_string()))?;
            let threads = match p.blender_threads {
                None => crate::blender_thread_count(),
                Some(t @ 1..=1024) => t as usize,
                Some(t) => {
                    return Err(err("blender_threads", format!("must be 1 to 1024, not {t}")));
                }
            };
            let b = PullBinding::for_blender_threads(&m, &seeds, metric, range, falloff, threads)
                .map_err(|e| {
                let f = if matches!(e, crate::pull::PullError::BadRadius { .. }) {
                    if metric == Metric::EdgeHops { "hops" } else { "radius" }
                } else {
                    ""
                };
                err(f, e.to_string())
            })?;
            b.apply(mv, pos).map_err(|e| err("move", e.to_string()))?;
        }
        Stage::Global(ty, g) => {
            let need =
                |v: Option<f64>, f: &str| v.ok_or_else(|| err(f, format!("is required for {ty}")));
            let d = match ty.as_str() {
                "taper" | "twist" => {
                    let deg = if ty == "twist" { std::f64::consts::PI / 180.0 } else { 1.0 };
                    let prof = if let Some(t) = &g.profile {
                        Profile::Table(t.iter().map(|e| (e[0], e[1] * deg)).collect())
                    } else {
                        Profile::Linear {
                            a: g.a.unwrap_or(if ty == "taper" { 1.0 } else { 0.0 }) * deg,
                            b: g.b.unwrap_or(0.0) * deg,
                        }
                    };
                    if ty == "taper" {
                        GlobalDeform::Taper(prof)
                    } else {
                        GlobalDeform::Twist(prof)
                    }
                }
                "bend" => GlobalDeform::Bend(ChapterBend {
                    y0: need(g.y0, "y0")?,
                    z_min: need(g.z_min, "z_min")?,
                    z_max: need(g.z_max, "z_max")?,
                    rate: need(g.rate_deg, "rate_deg")?.to_radians(),
                }),
                "flare" => GlobalDeform::Flare(Flare {
                    start: g.start.unwrap_or([1.0, 1.0]),
                    end: g.end.unwrap_or([1.0, 1.0]),
                    curve: g.curve.unwrap_or(0.0),
                    low: g.low.unwrap_or(-1.0),
                    high: g.high.unwrap_or(1.0),
                }),
                "squash" => GlobalDeform::Squash(Squash {
                    factor: need(g.factor, "factor")?,
                    expand: g.expand.unwrap_or(1.0),
                    max_expand_pos: g.max_expand_pos.unwrap_or(0.5),
                    low: g.low.unwrap_or(-1.0),
                    high: g.high.unwrap_or(1.0),
                }),
                "sine" => GlobalDeform::Sine(Sine {
                    amplitude: need(g.amplitude, "amplitude")?,
                    wavelength: g.wavelength.unwrap_or(2.0),
                    offset: g.offset_deg.unwrap_or(0.0).to_radians(),
                    dropoff: g.dropoff.unwrap_or(0.0),
                    low: g.low.unwrap_or(-1.0),
                    high: g.high.unwrap_or(1.0),
                }),
                _ => GlobalDeform::Wave(Wave {
                    amplitude: need(g.amplitude, "amplitude")?,
                    wavelength: g.wavelength.unwrap_or(1.0),
                    offset: g.offset_deg.unwrap_or(0.0).to_radians(),
                    dropoff: g.dropoff.unwrap_or(0.0),
                    min_radius: g.min_radius.unwrap_or(0.0),
                    max_radius: g.max_radius.unwrap_or(1.0),
                }),
            };
            let mut gl = Global::new(d);
            if let Some(f) = &g.frame {
                gl = gl.with_frame(f.matrix());
            }
            gl.apply(pos).map_err(|e| err("", e.to_string()))?;
        }
        Stage::Grid2d(g) => {
            let plane = plane_axes(&g.plane)
                .ok_or_else(|| err("plane", format!("must be xy, xz or yz, got {:?}", g.plane)))?;
            let mut grid =
                Grid2::new(DVec2::from_array(g.origin), DVec2::from_array(g.spacing), g.resolution)
                    .map_err(|e| err("", e.to_string()))?;
            for (n, d) in g.displacements.iter().enumerate() {
                let [a, b] = d.index;
                if a >= g.resolution[0] || b >= g.resolution[1] {
                    return Err(err(
                        &format!("displacements[{n}].index"),
                        format!(
                            "[{a}, {b}] is outside the {}×{} grid",
                            g.resolution[0], g.resolution[1]
                        ),
                    ));
                }
                let delta = DVec2::from_array(d.delta);
                if !delta.is_finite() {
                    return Err(err(&format!("displacements[{n}].delta"), "is not finite".into()));
                }
                let p = grid.point(a, b) + delta;
                grid.set_point(a, b, p);
            }
            let flat: Vec<DVec2> = pos.iter().map(|p| DVec2::new(p[plane.0], p[plane.1])).collect();
            let rest =
                Grid2::new(DVec2::from_array(g.origin), DVec2::from_array(g.spacing), g.resolution)
                    .map_err(|e| err("", e.to_string()))?;
            let b = Grid2Binding::new(&flat, &rest).map_err(|e| err("", e.to_string()))?;
            let mut out = vec![DVec2::ZERO; flat.len()];
            b.apply(&grid, &mut out).map_err(|e| err("", e.to_string()))?;
            for (p, q) in pos.iter_mut().zip(out) {
                p[plane.0] = q.x;
                p[plane.1] = q.y;
            }
        }
        Stage::Polyline(l) => {
            let plane = plane_axes(&l.plane)
                .ok_or_else(|| err("plane", format!("must be xy, xz or yz, got {:?}", l.plane)))?;
            let rest: Vec<DVec2> = l.points.iter().map(|p| DVec2::from_array(*p)).collect();
            let moved: Vec<DVec2> = l.deformed.iter().map(|p| DVec2::from_array(*p)).collect();
            let flat: Vec<DVec2> = pos.iter().map(|p| DVec2::new(p[plane.0], p[plane.1])).collect();
            let b = PolylineBinding::new(&rest, &flat).map_err(|e| err("points", e.to_string()))?;
            let mut out = vec![DVec2::ZERO; flat.len()];
            b.apply(&moved, &mut out).map_err(|e| err("deformed", e.to_string()))?;
            for (p, q) in pos.iter_mut().zip(out) {
                p[plane.0] = q.x;
                p[plane.1] = q.y;
            }
        }
        Stage::Curvilinear(spherical, c) => {
            let kind =
                if *spherical { CurvilinearKind::Spherical } else { CurvilinearKind::Cylindrical };
            let frame = c.frame.as_ref().map_or(DAffine3::IDENTITY, Placement::matrix);
            let mut lat = CurvilinearLattice::new(kind, frame, c.radius, c.height, c.resolution)
                .map_err(|e| err("", e.to_string()))?;
            for (n, d) in c.displacements.iter().enumerate() {
                let [a, b, z] = d.index;
                let r = lat.resolution();
                if a >= r[0] || b >= r[1] || z >= r[2] {
                    return Err(err(
                        &format!("displacements[{n}].index"),
                        format!(
                            "[{a}, {b}, {z}] is outside the {}×{}×{} lattice",
                            r[0], r[1], r[2]
                        ),
                    ));
                }
                let delta = DVec3::from_array(d.delta);
                if !delta.is_finite() {
                    return Err(err(&format!("displacements[{n}].delta"), "is not finite".into()));
                }
                let node = lat.node(a, b, z);
                lat.points[node] += delta;
            }
            let names = c.basis.as_ref().map_or(
                ["bspline".to_string(), "bspline".to_string(), "bspline".to_string()],
                OneOrThree::names,
            );
            let mut basis = [Basis::BSpline; 3];
            for a in 0..3 {
                basis[a] =
                    Basis::from_name(&names[a]).filter(|b| b.is_local()).ok_or_else(|| {
                        err(
                            "basis",
                            format!("{:?}: use linear, cardinal, catmull_rom or bspline", names[a]),
                        )
                    })?;
            }
            lat.deform(basis, pos).map_err(|e| err("", e.to_string()))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Mesh {
        Mesh::unit_cube()
    }

    fn e(json: &str) -> String {
        match Spec::from_json(json).and_then(|s| s.apply(&cube())) {
            Ok(_) => String::new(),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn spec_errors_name_the_field() {
        assert_eq!(
            e(r#"{"stages":[{"type":"lattice","resolution":[3,0,2]}]}"#),
            "stages[0].resolution[1]: is 0: every axis needs at least one control point"
        );
        assert_eq!(
            e(
                r#"{"stages":[{"type":"lattice","origin":[0,0,0],"size":[1,0,1],"resolution":[2,2,2]}]}"#
            ),
            "stages[0].size[1]: is 0: a zero-size box has no volume"
        );
        assert_eq!(
            e(r#"{"stages":[{"type":"pull","seeds":[3,99],"move":[0,0,1],"radius":1}]}"#),
            "stages[0].seeds[1]: 99 is out of range: the mesh has 8 vertices"
        );
        assert_eq!(
            e(
                r#"{"stages":[{"type":"pull","seeds":[0],"move":[0,0,1],"radius":1,"metric":"geodesic","blender_threads":0}]}"#
            ),
            "stages[0].blender_threads: must be 1 to 1024, not 0"
        );
        assert!(
            e(r#"{"stages":[{"type":"pull","seeds":[0],"move":[0,0,NaN],"radius":1}]}"#)
                .contains("invalid JSON")
        );
        assert_eq!(
            e(
                r#"{"stages":[{"type":"lattice","resolution":[2,2,2],"displacements":[{"index":[0,0,5],"delta":[0,0,1]}]}]}"#
            ),
            "stages[0].displacements[0].index[2]: 5 is out of range for 2 control points"
        );
        assert!(e(r#"{"stages":[{"type":"warp"}]}"#).contains("unknown stage type"));
        // A value of the wrong type is named by its field.
        assert!(
            e(r#"{"stages":[{"type":"lattice","resolution":[2,2,2],"random":{"seed":-1}}]}"#)
                .starts_with("stages[0].random.seed: lattice: invalid value: integer `-1`")
        );
        assert!(
            e(r#"{"stages":[{"type":"pull","seeds":[0],"move":[0,"up",0],"radius":1}]}"#)
                .starts_with("stages[0].move: pull:")
        );
        // Overflowing displacements are reported, not written.
        assert!(
            e(
                r#"{"stages":[{"type":"lattice","resolution":[2,2,2],"strength":1e300,"units":"normalized","displacements":[{"index":[1,1,1],"delta":[0,0,1e10]}]}]}"#
            )
            .contains("to a non-finite position")
        );
        assert!(
            e(r#"{"stages":[{"type":"lattice","resolution":[2,2,2],"basis":"cubic"}]}"#)
                .starts_with("stages[0].basis")
        );
        assert!(
            e(r#"{"stages":[{"type":"simple_deform","mode":"twist"}]}"#)
                .starts_with("stages[0].angle")
        );
    }

    #[test]
    fn random_field_draws_numpys_default_rng() {
        // numpy 2.4: [repr(x) for x in np.random.default_rng(seed).uniform(-1, 1, 5)]
        let cases: [(u64, [f64; 5]); 3] = [
            (
                0,
                [
                    0.2739233746429086,
                    -0.4604265724722594,
                    -0.9180529521276106,
                    -0.9669447289429418,
                    0.6265404784005448,
                ],
            ),
            (
                12345,
                [
                    -0.5453279550656607,
                    -0.36648332058049427,
                    0.5947309146654682,
                    0.3525093415019491,
                    -0.217780898796182,
                ],
            ),
            (
                (1 << 40) + 3,
                [
                    0.5473121701428489,
                    0.9917147604025329,
                    -0.05364217079214728,
                    -0.8702986159656052,
                    -0.6086962205421809,
                ],
            ),
        ];
        for (seed, want) in cases {
            let mut g = NumpyUniform::new(seed);
            let got: Vec<f64> = (0..5).map(|_| g.next()).collect();
            assert_eq!(got, want, "seed {seed}");
        }
    }

    #[test]
    fn spec_animation_interpolates_keys() {
        let s = Spec::from_json(
            r#"{"stages":[{"type":"simple_deform","mode":"twist","angle":0,"axis":"Z","animate":{"angle":[[1,0],[11,90]]}}]}"#,
        )
        .unwrap();
        assert!(s.is_animated());
        assert_eq!(s.key_range(), Some((1.0, 11.0)));
        let at = s.at_frame(6.0).unwrap();
        match &at.stages()[0] {
            Stage::SimpleDeform(d) => assert_eq!(d.angle, Some(45.0)),
            _ => unreachable!("a simple_deform stage"),
        }
        // identity at frame 1
        let p = s.at_frame(1.0).unwrap().apply(&cube()).unwrap();
        assert_eq!(p, cube().positions);
    }
}

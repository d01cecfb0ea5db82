//! glTF 2.0 export (through `gltf-json`) and the GLB container.
//!
//! # Time
//! glTF times are seconds; the scene's are frames. Frame `start_frame` (the scene's first
//! frame) is time 0 and frame `f` is `(f − start_frame) / fps` seconds. Blender's glTF
//! importer puts time 0 on its frame 0, three.js's `AnimationMixer` on `time = 0`. Keys before
//! `start_frame` are an error (glTF forbids negative times).
//!
//! # Samplers
//! - [`Interp::Step`] and [`Interp::Linear`] are exact for step and linear channels (glTF's
//!   LINEAR on rotations is a shortest-path slerp).
//! - [`Interp::CubicSpline`] is exact for Bézier channels whose handles sit at ⅓ and ⅔ of each
//!   segment in time ([`Sampler::from_bezier`]): the curve is then a cubic polynomial in time
//!   and its Hermite tangents are `3·(handle − key) / Δt`.
//! - Anything else is sampled and reduced to LINEAR keys within a stated error
//!   ([`Sampler::resample_linear`]).
//!
//! # Morph targets
//! Targets are stored as absolute positions and written as displacements; their names go into
//! `mesh.extras.targetNames` (the convention of Blender, three.js, Babylon.js), and weight
//! tracks animate the node's `weights`.

use crate::ExportError;
use crate::atomic::write_bytes_atomic;
use geom::{DMat3, DQuat, DVec3, Mesh};
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use json::{Index, Root};
use std::collections::BTreeMap;
use std::path::Path;

/// Interpolation of a [`Sampler`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    /// Holds each key's value until the next key.
    Step,
    /// Linear (slerp for rotations).
    Linear,
    /// Cubic Hermite with explicit in/out tangents.
    CubicSpline,
}

/// Keys of one animated property.
///
/// `values` holds `width` numbers per key, key after key (`width` is 3 for translation and
/// scale, 4 for rotation quaternions `x, y, z, w`, the morph-target count for weights).
/// For [`Interp::CubicSpline`], `in_tangents` and `out_tangents` have the same layout, in
/// value units **per frame** (they are converted to per second on export).
#[derive(Clone, Debug, PartialEq)]
pub struct Sampler {
    /// How values between keys are found.
    pub interpolation: Interp,
    /// Key frames, strictly increasing, none before the document's `start_frame`.
    pub frames: Vec<f64>,
    /// `width` values per key.
    pub values: Vec<f64>,
    /// Incoming tangents (cubic only), per frame.
    pub in_tangents: Vec<f64>,
    /// Outgoing tangents (cubic only), per frame.
    pub out_tangents: Vec<f64>,
}

/// A Bézier key: value and handle points (each handle a frame and a value of the same width).
#[derive(Clone, Debug, PartialEq)]
pub struct BezierKey {
    /// Key frame.
    pub frame: f64,
    /// Key value.
    pub value: Vec<f64>,
    /// Left handle `(frame, value)`.
    pub left: (f64, Vec<f64>),
    /// Right handle `(frame, value)`.
    pub right: (f64, Vec<f64>),
}

impl Sampler {
    /// A STEP sampler.
    pub fn step(frames: Vec<f64>, values: Vec<f64>) -> Sampler {
        Sampler {
            interpolation: Interp::Step,
            frames,
            values,
            in_tangents: Vec::new(),
            out_tangents: Vec::new(),
        }
    }

    /// A LINEAR sampler.
    pub fn linear(frames: Vec<f64>, values: Vec<f64>) -> Sampler {
        Sampler { interpolation: Interp::Linear, ..Sampler::step(frames, values) }
    }

    /// A lossless CUBICSPLINE sampler from Bézier keys whose handles sit at ⅓ and ⅔ of each
    /// segment in time (within `1e-9` of the segment length).
    ///
    /// On the segment `[f_k, f_{k+1}]` with `Δ = f_{k+1} − f_k`, a Bézier with control
    /// values `P₀ = v_k`, `P₁ = right_k`, `P₂ = left_{k+1}`, `P₃ = v_{k+1}` at frames
    /// `f_k + Δ·(0, ⅓, ⅔, 1)` is the cubic polynomial of the Hermite form with
    /// `out_k = 3(P₁ − P₀)/Δ` and `in_{k+1} = 3(P₃ − P₂)/Δ` (per frame): the glTF spline
    /// reproduces it exactly. The first key's in-tangent and the last key's out-tangent do
    /// not affect the curve; they are taken from their handles the same way.
    ///
    /// Errors: [`ExportError::HandlesNotAtThirds`] with the key index when a handle is
    /// elsewhere (resample with [`Sampler::resample_linear`] then), and width mismatches.
    pub fn from_bezier(keys: &[BezierKey]) -> Result<Sampler, ExportError> {
        let first = keys.first().ok_or(ExportError::NoSamples)?;
        let width = first.value.len();
        let mut s = Sampler {
            interpolation: Interp::CubicSpline,
            frames: Vec::with_capacity(keys.len()),
            values: Vec::with_capacity(keys.len() * width),
            in_tangents: Vec::with_capacity(keys.len() * width),
            out_tangents: Vec::with_capacity(keys.len() * width),
        };
        for (i, k) in keys.iter().enumerate() {
            if k.value.len() != width || k.left.1.len() != width || k.right.1.len() != width {
                return Err(ExportError::LengthMismatch {
                    what: "Bézier key values",
                    expected: width,
                    got: k.value.len().min(k.left.1.len()).min(k.right.1.len()),
                });
            }
            let prev = if i > 0 { Some(keys[i - 1].frame) } else { None };
            let next = keys.get(i + 1).map(|n| n.frame);
            let seg_in = prev.map_or(k.frame - k.left.0, |p| k.frame - p);
            let seg_out = next.map_or(k.right.0 - k.frame, |n| n - k.frame);
            let third = |seg: f64, off: f64| (off * 3.0 - seg).abs() <= 1e-9 * seg.abs().max(1.0);
            if let Some(p) = prev {
                if !increasing(p, k.frame) {
                    return Err(ExportError::TimesNotIncreasing { index: i });
                }
                if !third(seg_in, k.frame - k.left.0) {
                    return Err(ExportError::HandlesNotAtThirds { key: i });
                }
            }
            if next.is_some() && !third(seg_out, k.right.0 - k.frame) {
                return Err(ExportError::HandlesNotAtThirds { key: i });
            }
            s.frames.push(k.frame);
            s.values.extend_from_slice(&k.value);
            for c in 0..width {
                let din = k.frame - k.left.0;
                let dout = k.right.0 - k.frame;
                s.in_tangents.push(if din > 0.0 { (k.value[c] - k.left.1[c]) / din } else { 0.0 });
                s.out_tangents.push(if dout > 0.0 {
                    (k.right.1[c] - k.value[c]) / dout
                } else {
                    0.0
                });
            }
        }
        Ok(s)
    }

    /// Reduces dense samples `(frames[i], values[i·width..])` to LINEAR keys such that the
    /// linear (for `rotation`: slerp) interpolation of the kept keys is within `tolerance` of
    /// every given sample, componentwise. The first and last samples are always kept. Keys
    /// are chosen greedily (each segment as long as the bound allows), so the error is
    /// guaranteed at the sample frames; between samples it is that of linear interpolation of
    /// the original at the sampling rate.
    pub fn resample_linear(
        frames: &[f64],
        values: &[f64],
        width: usize,
        tolerance: f64,
        rotation: bool,
    ) -> Result<Sampler, ExportError> {
        if frames.is_empty() {
            return Err(ExportError::NoSamples);
        }
        if width == 0 || values.len() != frames.len() * width {
            return Err(ExportError::LengthMismatch {
                what: "sample values",
                expected: frames.len() * width,
                got: values.len(),
            });
        }
        if let Some(i) = frames.windows(2).position(|w| !increasing(w[0], w[1])) {
            return Err(ExportError::TimesNotIncreasing { index: i + 1 });
        }
        let v = |i: usize| &values[i * width..(i + 1) * width];
        let close = |est: &[f64], s: &[f64]| {
            est.iter().zip(s).all(|(e, s)| (e - s).abs() <= tolerance)
                // A quaternion and its negation are the same rotation.
                || (rotation && est.iter().zip(s).all(|(e, s)| (e + s).abs() <= tolerance))
        };
        // Rotations must fit both ways viewers interpolate LINEAR quaternions: slerp (the
        // glTF spec, three.js) and normalised component-wise lerp (Blender's importer keys
        // quaternion F-curves and interpolates them per component), so the motion is the same
        // in every tool, not only in the spec's.
        let fits = |a: usize, b: usize| {
            (a + 1..b).all(|m| {
                let t = (frames[m] - frames[a]) / (frames[b] - frames[a]);
                close(&interp(v(a), v(b), t, rotation), v(m))
                    && (!rotation || v(a).len() != 4 || close(&nlerp(v(a), v(b), t), v(m)))
            })
        };
        let mut keep = vec![0usize];
        let mut a = 0;
        while a + 1 < frames.len() {
            let mut b = a + 1;
            while b + 1 < frames.len() && fits(a, b + 1) {
                b += 1;
            }
            keep.push(b);
            a = b;
        }
        let mut out = Sampler::linear(Vec::new(), Vec::new());
        for &k in &keep {
            out.frames.push(frames[k]);
            out.values.extend_from_slice(v(k));
        }
        Ok(out)
    }

    /// Value at `frame` (width `width`), as a glTF viewer computes it (clamped at the ends).
    pub fn eval(&self, frame: f64, width: usize, rotation: bool) -> Vec<f64> {
        let n = self.frames.len();
        let v = |i: usize| &self.values[i * width..(i + 1) * width];
        if n == 0 {
            return vec![0.0; width];
        }
        if frame <= self.frames[0] {
            return v(0).to_vec();
        }
        if frame >= self.frames[n - 1] {
            return v(n - 1).to_vec();
        }
        let k = self.frames.partition_point(|&f| f <= frame) - 1;
        let (f0, f1) = (self.frames[k], self.frames[k + 1]);
        let t = (frame - f0) / (f1 - f0);
        match self.interpolation {
            Interp::Step => v(k).to_vec(),
            Interp::Linear => interp(v(k), v(k + 1), t, rotation),
            Interp::CubicSpline => {
                let d = f1 - f0;
                let (t2, t3) = (t * t, t * t * t);
                let out: Vec<f64> = (0..width)
                    .map(|c| {
                        (2.0 * t3 - 3.0 * t2 + 1.0) * v(k)[c]
                            + (t3 - 2.0 * t2 + t) * d * self.out_tangents[k * width + c]
                            + (-2.0 * t3 + 3.0 * t2) * v(k + 1)[c]
                            + (t3 - t2) * d * self.in_tangents[(k + 1) * width + c]
                    })
                    .collect();
                if rotation { normalize(out) } else { out }
            }
        }
    }
}

/// `b > a` (false when either is NaN).
pub(crate) fn increasing(a: f64, b: f64) -> bool {
    b > a
}

fn normalize(v: Vec<f64>) -> Vec<f64> {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 { v.into_iter().map(|x| x / n).collect() } else { v }
}

/// Linear interpolation, or for quaternions the glTF spec's shortest-path slerp.
fn interp(a: &[f64], b: &[f64], t: f64, rotation: bool) -> Vec<f64> {
    if !rotation || a.len() != 4 {
        return a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect();
    }
    let qa = DQuat::from_xyzw(a[0], a[1], a[2], a[3]);
    let mut qb = DQuat::from_xyzw(b[0], b[1], b[2], b[3]);
    if qa.dot(qb) < 0.0 {
        qb = -qb;
    }
    let q = qa.slerp(qb, t);
    vec![q.x, q.y, q.z, q.w]
}

/// Normalised component-wise lerp of two quaternions (the second flipped into the first's
/// hemisphere), as Blender's importer evaluates LINEAR rotation keys.
fn nlerp(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let sign = if dot < 0.0 { -1.0 } else { 1.0 };
    let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + (sign * y - x) * t).collect();
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 { q.iter().map(|x| x / n).collect() } else { q }
}

/// What a [`Track`] animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackTarget {
    /// Node translation (width 3).
    Translation,
    /// Node rotation quaternion `x, y, z, w` (width 4).
    Rotation,
    /// Node scale (width 3).
    Scale,
    /// Morph-target weights of the node's mesh (width = target count).
    Weights,
}

/// One animated property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Index into [`GltfDocument::nodes`].
    pub node: usize,
    /// The property.
    pub target: TrackTarget,
    /// Its keys.
    pub sampler: Sampler,
}

/// A morph target: the mesh's positions in that shape.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphTarget {
    /// Name (goes to `mesh.extras.targetNames`).
    pub name: String,
    /// Absolute positions, one per mesh vertex.
    pub positions: Vec<DVec3>,
}

/// A mesh to export (polygons are fan-triangulated).
#[derive(Clone, Debug, PartialEq)]
pub struct GltfMesh {
    /// Name.
    pub name: String,
    /// Geometry.
    pub mesh: Mesh,
    /// Write area-weighted vertex normals.
    pub normals: bool,
    /// Morph targets (may be empty).
    pub targets: Vec<MorphTarget>,
    /// Default weights, one per target.
    pub weights: Vec<f64>,
}

/// A perspective camera (looks down its node's −Z, Y up: the same as `render::Camera`).
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCamera {
    /// Name.
    pub name: String,
    /// Vertical field of view, radians.
    pub yfov: f64,
    /// Width / height (None: the viewport's).
    pub aspect_ratio: Option<f64>,
    /// Near distance.
    pub znear: f64,
    /// Far distance (None: infinite).
    pub zfar: Option<f64>,
}

/// A node of the scene graph.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfNode {
    /// Name.
    pub name: String,
    /// Index into [`GltfDocument::meshes`].
    pub mesh: Option<usize>,
    /// Index into [`GltfDocument::cameras`].
    pub camera: Option<usize>,
    /// Child node indices.
    pub children: Vec<usize>,
    /// Rest translation.
    pub translation: DVec3,
    /// Rest rotation.
    pub rotation: DQuat,
    /// Rest scale.
    pub scale: DVec3,
}

impl GltfNode {
    /// A node with identity transform and nothing attached.
    pub fn new(name: impl Into<String>) -> GltfNode {
        GltfNode {
            name: name.into(),
            mesh: None,
            camera: None,
            children: Vec::new(),
            translation: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            scale: DVec3::ONE,
        }
    }

    /// The rotation that points a node's −Z at `target` from `position` with +Y towards
    /// `up` (for camera nodes); identity when degenerate.
    pub fn look_at_rotation(position: DVec3, target: DVec3, up: DVec3) -> DQuat {
        let f = (target - position).normalize_or_zero();
        let r = f.cross(up).normalize_or_zero();
        if f == DVec3::ZERO || r == DVec3::ZERO {
            return DQuat::IDENTITY;
        }
        let u = r.cross(f);
        DQuat::from_mat3(&DMat3::from_cols(r, u, -f)).normalize()
    }
}

/// A whole glTF document: meshes, cameras, nodes, one scene and one animation.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfDocument {
    /// Frames per second of the scene.
    pub fps: f64,
    /// The scene's first frame, exported as time 0.
    pub start_frame: f64,
    /// Meshes.
    pub meshes: Vec<GltfMesh>,
    /// Cameras.
    pub cameras: Vec<GltfCamera>,
    /// Nodes.
    pub nodes: Vec<GltfNode>,
    /// Root nodes of the scene.
    pub roots: Vec<usize>,
    /// Animation tracks (exported as one animation).
    pub tracks: Vec<Track>,
    /// Name of the animation.
    pub animation_name: String,
}

impl GltfDocument {
    /// An empty document at `fps` starting at `start_frame`.
    pub fn new(fps: f64, start_frame: f64) -> GltfDocument {
        GltfDocument {
            fps,
            start_frame,
            meshes: Vec::new(),
            cameras: Vec::new(),
            nodes: Vec::new(),
            roots: Vec::new(),
            tracks: Vec::new(),
            animation_name: "inbetween".into(),
        }
    }

    /// Seconds of a frame: `(frame − start_frame) / fps`.
    pub fn seconds(&self, frame: f64) -> f64 {
        (frame - self.start_frame) / self.fps
    }

    fn width(&self, t: &Track) -> usize {
        match t.target {
            TrackTarget::Translation | TrackTarget::Scale => 3,
            TrackTarget::Rotation => 4,
            TrackTarget::Weights => self.nodes[t.node]
                .mesh
                .map_or(0, |m| self.meshes.get(m).map_or(0, |m| m.targets.len())),
        }
    }

    /// Checks indices, lengths, times and finiteness (everything the glTF validator would
    /// reject or warn about that this writer could produce).
    pub fn validate(&self) -> Result<(), ExportError> {
        if !(self.fps > 0.0 && self.fps.is_finite()) {
            return Err(ExportError::BadFps { fps: self.fps });
        }
        if !self.start_frame.is_finite() {
            return Err(ExportError::NonFinite { what: "start frame", index: 0, frame: 0 });
        }
        let idx = |what: &'static str, index: usize, len: usize| {
            if index < len { Ok(()) } else { Err(ExportError::BadIndex { what, index, len }) }
        };
        for (mi, m) in self.meshes.iter().enumerate() {
            crate::obj::check_finite(&m.mesh, mi)?;
            if m.mesh.face_count() == 0 {
                return Err(ExportError::EmptyMesh { mesh: mi });
            }
            if m.weights.len() != m.targets.len() {
                return Err(ExportError::LengthMismatch {
                    what: "mesh weights and targets",
                    expected: m.targets.len(),
                    got: m.weights.len(),
                });
            }
            for t in &m.targets {
                if t.positions.len() != m.mesh.positions.len() {
                    return Err(ExportError::LengthMismatch {
                        what: "morph target positions",
                        expected: m.mesh.positions.len(),
                        got: t.positions.len(),
                    });
                }
                if let Some(v) = t.positions.iter().position(|p| !p.is_finite()) {
                    return Err(ExportError::NonFinite {
                        what: "morph target vertex",
                        index: v,
                        frame: mi,
                    });
                }
            }
        }
        for c in &self.cameras {
            let ok = c.yfov > 0.0
                && c.yfov < std::f64::consts::PI
                && c.znear > 0.0
                && c.zfar.is_none_or(|f| f > c.znear && f.is_finite())
                && c.aspect_ratio.is_none_or(|a| a > 0.0 && a.is_finite());
            if !ok {
                return Err(ExportError::BadCamera { name: c.name.clone() });
            }
        }
        let mut parent = vec![None; self.nodes.len()];
        for (ni, n) in self.nodes.iter().enumerate() {
            if let Some(m) = n.mesh {
                idx("mesh", m, self.meshes.len())?;
            }
            if let Some(c) = n.camera {
                idx("camera", c, self.cameras.len())?;
            }
            if !(n.translation.is_finite() && n.rotation.is_finite() && n.scale.is_finite())
                || n.rotation.length() == 0.0
            {
                return Err(ExportError::NonFinite { what: "node transform", index: ni, frame: 0 });
            }
            for &c in &n.children {
                idx("node", c, self.nodes.len())?;
                if parent[c].is_some() || c == ni {
                    return Err(ExportError::BadHierarchy { node: c });
                }
                parent[c] = Some(ni);
            }
        }
        for &r in &self.roots {
            idx("node", r, self.nodes.len())?;
            if parent[r].is_some() {
                return Err(ExportError::BadHierarchy { node: r });
            }
        }
        // Cycles: walking up from any node must end.
        for start in 0..self.nodes.len() {
            let (mut n, mut steps) = (start, 0);
            while let Some(p) = parent[n] {
                n = p;
                steps += 1;
                if steps > self.nodes.len() {
                    return Err(ExportError::BadHierarchy { node: start });
                }
            }
        }
        for (ti, t) in self.tracks.iter().enumerate() {
            idx("node", t.node, self.nodes.len())?;
            let w = self.width(t);
            if w == 0 {
                return Err(ExportError::NoMorphTargets { track: ti });
            }
            let s = &t.sampler;
            if s.frames.is_empty() {
                return Err(ExportError::NoSamples);
            }
            let n = s.frames.len() * w;
            let tangents = if s.interpolation == Interp::CubicSpline { n } else { 0 };
            for (what, got, expected) in [
                ("track values", s.values.len(), n),
                ("track in-tangents", s.in_tangents.len(), tangents),
                ("track out-tangents", s.out_tangents.len(), tangents),
            ] {
                if got != expected {
                    return Err(ExportError::LengthMismatch { what, expected, got });
                }
            }
            let secs: Vec<f32> = s.frames.iter().map(|&f| self.seconds(f) as f32).collect();
            if s.frames.iter().any(|&f| f < self.start_frame) {
                return Err(ExportError::BeforeStart { track: ti });
            }
            if let Some(i) = secs.windows(2).position(|w| !increasing(w[0] as f64, w[1] as f64)) {
                return Err(ExportError::TimesNotIncreasing { index: i + 1 });
            }
            let all = s.frames.iter().chain(&s.values).chain(&s.in_tangents).chain(&s.out_tangents);
            if all.clone().any(|v| !v.is_finite()) {
                return Err(ExportError::NonFinite { what: "track value", index: ti, frame: 0 });
            }
            if t.target == TrackTarget::Rotation
                && s.values.chunks(4).any(|q| q.iter().map(|x| x * x).sum::<f64>() == 0.0)
            {
                return Err(ExportError::NonFinite {
                    what: "zero quaternion in track",
                    index: ti,
                    frame: 0,
                });
            }
        }
        Ok(())
    }

    /// The glTF JSON root and its binary buffer (for [`write_glb`]).
    pub fn to_gltf(&self) -> Result<(Root, Vec<u8>), ExportError> {
        self.validate()?;
        let mut b = Builder::default();
        let mut mesh_index = Vec::new();
        for m in &self.meshes {
            mesh_index.push(b.mesh(m));
        }
        for c in &self.cameras {
            b.root.push(json::Camera {
                name: Some(c.name.clone()),
                orthographic: None,
                perspective: Some(json::camera::Perspective {
                    aspect_ratio: c.aspect_ratio.map(|a| a as f32),
                    yfov: c.yfov as f32,
                    zfar: c.zfar.map(|f| f as f32),
                    znear: c.znear as f32,
                    extensions: None,
                    extras: Default::default(),
                }),
                type_: Valid(json::camera::Type::Perspective),
                extensions: None,
                extras: Default::default(),
            });
        }
        for n in &self.nodes {
            let q = n.rotation.normalize();
            b.root.push(json::Node {
                camera: n.camera.map(|c| Index::new(c as u32)),
                children: (!n.children.is_empty())
                    .then(|| n.children.iter().map(|&c| Index::new(c as u32)).collect()),
                extensions: None,
                extras: Default::default(),
                matrix: None,
                mesh: n.mesh.map(|m| mesh_index[m]),
                name: Some(n.name.clone()),
                rotation: (q != DQuat::IDENTITY).then_some(json::scene::UnitQuaternion([
                    q.x as f32, q.y as f32, q.z as f32, q.w as f32,
                ])),
                scale: (n.scale != DVec3::ONE).then_some([
                    n.scale.x as f32,
                    n.scale.y as f32,
                    n.scale.z as f32,
                ]),
                translation: (n.translation != DVec3::ZERO).then_some([
                    n.translation.x as f32,
                    n.translation.y as f32,
                    n.translation.z as f32,
                ]),
                skin: None,
                weights: None,
            });
        }
        let scene = b.root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: Some("scene".into()),
            nodes: self.roots.iter().map(|&r| Index::new(r as u32)).collect(),
        });
        b.root.scene = Some(scene);
        if !self.tracks.is_empty() {
            let mut channels = Vec::new();
            let mut samplers = Vec::new();
            for t in &self.tracks {
                let width = self.width(t);
                let s = &t.sampler;
                let secs: Vec<f32> = s.frames.iter().map(|&f| self.seconds(f) as f32).collect();
                let input = b.accessor(&secs, json::accessor::Type::Scalar, true, None);
                let per_sec = self.fps;
                let mut out: Vec<f32> = Vec::new();
                let fix = |vals: &[f64]| -> Vec<f64> {
                    if t.target == TrackTarget::Rotation && s.interpolation != Interp::CubicSpline {
                        vals.chunks(4).flat_map(|q| normalize(q.to_vec())).collect()
                    } else {
                        vals.to_vec()
                    }
                };
                let values = fix(&s.values);
                match s.interpolation {
                    Interp::CubicSpline => {
                        for k in 0..s.frames.len() {
                            let r = k * width..(k + 1) * width;
                            out.extend(
                                s.in_tangents[r.clone()].iter().map(|v| (v * per_sec) as f32),
                            );
                            out.extend(values[r.clone()].iter().map(|&v| v as f32));
                            out.extend(s.out_tangents[r].iter().map(|v| (v * per_sec) as f32));
                        }
                    }
                    _ => out.extend(values.iter().map(|&v| v as f32)),
                }
                let ty = match t.target {
                    TrackTarget::Translation | TrackTarget::Scale => json::accessor::Type::Vec3,
                    TrackTarget::Rotation => json::accessor::Type::Vec4,
                    TrackTarget::Weights => json::accessor::Type::Scalar,
                };
                let output = b.accessor(&out, ty, false, None);
                let sampler = json::animation::Sampler {
                    extensions: None,
                    extras: Default::default(),
                    input,
                    interpolation: Valid(match s.interpolation {
                        Interp::Step => json::animation::Interpolation::Step,
                        Interp::Linear => json::animation::Interpolation::Linear,
                        Interp::CubicSpline => json::animation::Interpolation::CubicSpline,
                    }),
                    output,
                };
                samplers.push(sampler);
                channels.push(json::animation::Channel {
                    sampler: Index::new(samplers.len() as u32 - 1),
                    target: json::animation::Target {
                        extensions: None,
                        extras: Default::default(),
                        node: Index::new(t.node as u32),
                        path: Valid(match t.target {
                            TrackTarget::Translation => json::animation::Property::Translation,
                            TrackTarget::Rotation => json::animation::Property::Rotation,
                            TrackTarget::Scale => json::animation::Property::Scale,
                            TrackTarget::Weights => json::animation::Property::MorphTargetWeights,
                        }),
                    },
                    extensions: None,
                    extras: Default::default(),
                });
            }
            b.root.push(json::Animation {
                extensions: None,
                extras: Default::default(),
                channels,
                name: Some(self.animation_name.clone()),
                samplers,
            });
        }
        b.root.asset.generator = Some("inbetween".into());
        if !b.bin.is_empty() {
            b.root.push(json::Buffer {
                byte_length: USize64::from(b.bin.len()),
                name: None,
                uri: None,
                extensions: None,
                extras: Default::default(),
            });
        }
        Ok((b.root, b.bin))
    }

    /// The document as GLB bytes.
    pub fn to_glb(&self) -> Result<Vec<u8>, ExportError> {
        let (root, bin) = self.to_gltf()?;
        let json = json::serialize::to_vec(&root)
            .map_err(|e| ExportError::Encode { format: "glTF JSON", message: e.to_string() })?;
        Ok(write_glb(&json, &bin))
    }

    /// Writes the document as a `.glb` file, atomically.
    pub fn save_glb(&self, path: &Path) -> Result<(), ExportError> {
        let bytes = self.to_glb()?;
        write_bytes_atomic(path, &bytes).map_err(|e| ExportError::io(path, e))
    }
}

/// The GLB container: a 12-byte header, a JSON chunk padded with spaces and a BIN chunk
/// padded with zeros to multiples of 4 bytes (glTF 2.0 §4.4). No BIN chunk when `bin` is empty.
pub fn write_glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.len() + pad(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.extend(std::iter::repeat_n(b' ', pad(json.len())));
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.extend(std::iter::repeat_n(0u8, pad(bin.len())));
    }
    out
}

#[derive(Default)]
struct Builder {
    root: Root,
    bin: Vec<u8>,
}

impl Builder {
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> Index<json::buffer::View> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// An f32 accessor of `ty` over `data`; `min_max` writes per-component bounds.
    fn accessor(
        &mut self,
        data: &[f32],
        ty: json::accessor::Type,
        min_max: bool,
        target: Option<json::buffer::Target>,
    ) -> Index<json::Accessor> {
        let n = ty.multiplicity();
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let (min, max) = if min_max {
            let mut lo = vec![f32::INFINITY; n];
            let mut hi = vec![f32::NEG_INFINITY; n];
            for c in data.chunks(n) {
                for k in 0..n {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            (Some(serde_json::json!(lo)), Some(serde_json::json!(hi)))
        } else {
            (None, None)
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(data.len() / n),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn mesh(&mut self, m: &GltfMesh) -> Index<json::Mesh> {
        use json::accessor::Type::Vec3;
        use json::buffer::Target::{ArrayBuffer, ElementArrayBuffer};
        let tri = m.mesh.triangulated();
        let f32s = |p: &[DVec3]| -> Vec<f32> {
            p.iter().flat_map(|v| [v.x as f32, v.y as f32, v.z as f32]).collect()
        };
        let mut attributes = BTreeMap::new();
        let pos = self.accessor(&f32s(&tri.positions), Vec3, true, Some(ArrayBuffer));
        attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
        if m.normals {
            let n: Vec<DVec3> = tri
                .vertex_normals()
                .into_iter()
                .map(|n| if n == DVec3::ZERO { DVec3::Y } else { n })
                .collect();
            let acc = self.accessor(&f32s(&n), Vec3, false, Some(ArrayBuffer));
            attributes.insert(Valid(json::mesh::Semantic::Normals), acc);
        }
        let idx: Vec<u8> = tri.triangles().iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&idx, Some(ElementArrayBuffer));
        let indices = self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(idx.len() / 4),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::U32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        });
        let base32 = f32s(&tri.positions);
        let targets: Vec<json::mesh::MorphTarget> = m
            .targets
            .iter()
            .map(|t| {
                // Displacements of the f32 positions, so base + displacement is the target
                // in f32 as closely as f32 allows.
                let d: Vec<f32> =
                    f32s(&t.positions).iter().zip(&base32).map(|(a, b)| a - b).collect();
                json::mesh::MorphTarget {
                    positions: Some(self.accessor(&d, Vec3, true, Some(ArrayBuffer))),
                    normals: None,
                    tangents: None,
                }
            })
            .collect();
        let extras = (!m.targets.is_empty()).then(|| {
            let names: Vec<&str> = m.targets.iter().map(|t| t.name.as_str()).collect();
            serde_json::value::to_raw_value(&serde_json::json!({ "targetNames": names }))
                .expect("a list of strings serialises")
        });
        self.root.push(json::Mesh {
            extensions: None,
            extras,
            name: Some(m.name.clone()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: None,
                mode: Valid(json::mesh::Mode::Triangles),
                targets: (!targets.is_empty()).then_some(targets),
            }],
            weights: (!m.weights.is_empty()).then(|| m.weights.iter().map(|&w| w as f32).collect()),
        })
    }
}

/// A document that plays a baked point cache: the first frame's positions are the mesh, every
/// later frame is a morph target named `frame_<N>` (N the frame, shortest decimal), and one
/// LINEAR weight track makes target `k` weigh 1 at its frame and 0 at the others, so a viewer
/// shows each frame exactly at its time and blends linearly in between (as a point cache
/// interpolates). The node is named `name`; time 0 is `frames[0]`.
pub fn baked_morph_document(
    name: &str,
    mesh: &Mesh,
    frames: &[f64],
    positions: &[Vec<DVec3>],
    fps: f64,
) -> Result<GltfDocument, ExportError> {
    if frames.len() != positions.len() {
        return Err(ExportError::LengthMismatch {
            what: "frames and position lists",
            expected: frames.len(),
            got: positions.len(),
        });
    }
    let first = positions.first().ok_or(ExportError::NoSamples)?;
    let mut base = mesh.clone();
    if first.len() != base.positions.len() {
        return Err(ExportError::LengthMismatch {
            what: "points of a frame",
            expected: base.positions.len(),
            got: first.len(),
        });
    }
    base.positions = first.clone();
    let targets: Vec<MorphTarget> = frames[1..]
        .iter()
        .zip(&positions[1..])
        .map(|(f, p)| MorphTarget {
            name: format!("frame_{}", crate::num::fmt_f64(*f)),
            positions: p.clone(),
        })
        .collect();
    let n = targets.len();
    let mut doc = GltfDocument::new(fps, frames[0]);
    doc.meshes.push(GltfMesh {
        name: name.to_string(),
        mesh: base,
        normals: true,
        weights: vec![0.0; n],
        targets,
    });
    let mut node = GltfNode::new(name);
    node.mesh = Some(0);
    doc.nodes.push(node);
    doc.roots.push(0);
    if n > 0 {
        let mut values = vec![0.0; frames.len() * n];
        for k in 1..frames.len() {
            values[k * n + (k - 1)] = 1.0;
        }
        doc.tracks.push(Track {
            node: 0,
            target: TrackTarget::Weights,
            sampler: Sampler::linear(frames.to_vec(), values),
        });
    }
    Ok(doc)
}

use std::collections::HashMap;
use std::fmt;

use geom::{DVec3, Mesh};
use rayon::prelude::*;

use crate::SparseDelta;
use crate::sparse::check_same_connectivity;

/// Why a blend-shape rig could not be built or evaluated.
#[derive(Clone, Debug, PartialEq)]
pub enum BlendError {
    /// Two lists that must match in length do not.
    LengthMismatch {
        /// What is being counted.
        what: &'static str,
        /// The count expected (the base's).
        expected: usize,
        /// The count found.
        got: usize,
    },
    /// A target's face differs from the base's face (corners are 1-based, as in OBJ).
    FaceDiffers {
        /// The face, counted from 0.
        face: usize,
        /// The base's corners.
        base: Vec<usize>,
        /// The target's corners.
        target: Vec<usize>,
    },
    /// A vertex index is not below the vertex count.
    VertexOutOfRange {
        /// The index.
        index: usize,
        /// The base's vertex count.
        vertex_count: usize,
    },
    /// Sparse indices must be strictly increasing.
    IndicesNotIncreasing {
        /// The position in the list where the order breaks.
        position: usize,
    },
    /// A position, delta or mask value is NaN or infinite.
    NonFinite {
        /// The vertex.
        vertex: usize,
    },
    /// A weight (or an in-between's weight) is NaN or infinite.
    BadWeight {
        /// The target.
        target: String,
        /// The value.
        value: f64,
    },
    /// Two targets share a name.
    DuplicateName(String),
    /// A name refers to no target.
    UnknownTarget(String),
    /// A target's in-betweens are unusable.
    BadInbetweens {
        /// The target.
        target: String,
        /// What is wrong.
        reason: String,
    },
    /// A combination target is driven by another combination target, or by none.
    BadCombination {
        /// The combination target.
        target: String,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for BlendError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BlendError::LengthMismatch { what, expected, got } => {
                write!(f, "{what}: {got} given, the base has {expected}")
            }
            BlendError::FaceDiffers { face, base, target } => write!(
                f,
                "face {} differs from the base's: {target:?} instead of {base:?} (targets must share the base's connectivity)",
                face + 1
            ),
            BlendError::VertexOutOfRange { index, vertex_count } => {
                write!(f, "vertex {index} does not exist (the base has {vertex_count} vertices)")
            }
            BlendError::IndicesNotIncreasing { position } => {
                write!(f, "sparse indices must be strictly increasing (at position {position})")
            }
            BlendError::NonFinite { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite value")
            }
            BlendError::BadWeight { target, value } => {
                write!(f, "target '{target}': weight {value} is not a finite number")
            }
            BlendError::DuplicateName(n) => write!(f, "two targets are named '{n}'"),
            BlendError::UnknownTarget(n) => write!(f, "no target is named '{n}'"),
            BlendError::BadInbetweens { target, reason } => {
                write!(f, "target '{target}': {reason}")
            }
            BlendError::BadCombination { target, reason } => {
                write!(f, "combination target '{target}': {reason}")
            }
        }
    }
}

impl std::error::Error for BlendError {}

/// How a target's delta follows its weight between in-between shapes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Inbetween {
    /// Piecewise linear through the shapes (Maya's default).
    #[default]
    Linear,
    /// Non-uniform Catmull-Rom through the shapes: tangents `(Dₖ₊₁ − Dₖ₋₁)/(wₖ₊₁ − wₖ₋₁)`,
    /// one-sided at the ends; C¹ in the weight.
    CatmullRom,
}

/// How a combination target's weight is formed from its drivers' weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combination {
    /// The product of the drivers' weights.
    Product,
    /// The smallest of the drivers' weights.
    Min,
}

/// What gives a target its weight.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Driver {
    /// Its own weight, set at evaluation.
    #[default]
    Weight,
    /// A corrective: `gain · combine(weights of the named targets)`; the drivers must be
    /// ordinary (weighted) targets.
    Combination {
        /// How the drivers' weights combine.
        kind: Combination,
        /// The driving targets, by name.
        of: Vec<String>,
        /// Multiplier of the combined weight (1 by default).
        gain: f64,
    },
}

/// One blend-shape target.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Unique name (glTF `targetNames`).
    pub name: String,
    /// `(weight, delta)` pairs, the shapes on the way: a plain target has one, at weight 1.
    /// Weights are finite, non-zero and distinct; the base sits at weight 0.
    pub shapes: Vec<(f64, SparseDelta)>,
    /// Interpolation between in-between shapes.
    pub inbetween: Inbetween,
    /// Optional per-vertex mask multiplying the delta, one value per base vertex.
    pub mask: Option<Vec<f64>>,
    /// Where the weight comes from.
    pub driver: Driver,
}

impl Target {
    /// A plain target: `delta` reached at weight 1.
    pub fn new(name: impl Into<String>, delta: SparseDelta) -> Target {
        Target {
            name: name.into(),
            shapes: vec![(1.0, delta)],
            inbetween: Inbetween::Linear,
            mask: None,
            driver: Driver::Weight,
        }
    }

    /// This target with in-between shapes: `(weight, delta)` pairs in any order, together
    /// with (or replacing, at equal weight) the shape it already has.
    #[must_use]
    pub fn with_inbetweens(mut self, shapes: Vec<(f64, SparseDelta)>, how: Inbetween) -> Target {
        for (w, d) in shapes {
            self.shapes.retain(|(x, _)| *x != w);
            self.shapes.push((w, d));
        }
        self.shapes.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.inbetween = how;
        self
    }

    /// This target with a per-vertex mask.
    #[must_use]
    pub fn with_mask(mut self, mask: Vec<f64>) -> Target {
        self.mask = Some(mask);
        self
    }

    /// This target as a corrective driven by other targets.
    #[must_use]
    pub fn with_combination(mut self, kind: Combination, of: Vec<String>) -> Target {
        self.driver = Driver::Combination { kind, of, gain: 1.0 };
        self
    }

    /// The coefficient of each shape (index into `shapes`) in the delta at weight `w`;
    /// the base's coefficient is dropped since its delta is zero.
    fn coefficients(&self, w: f64, out: &mut Vec<(usize, f64)>) {
        out.clear();
        // Knots: the base (index None) at 0 and the shapes, sorted by weight.
        let zero = self.shapes.partition_point(|(x, _)| *x < 0.0);
        let n = self.shapes.len() + 1;
        let knot = |j: usize| -> (f64, Option<usize>) {
            if j < zero {
                (self.shapes[j].0, Some(j))
            } else if j == zero {
                (0.0, None)
            } else {
                (self.shapes[j - 1].0, Some(j - 1))
            }
        };
        let push = |j: usize, c: f64, out: &mut Vec<(usize, f64)>| {
            if let (_, Some(s)) = knot(j)
                && c != 0.0
            {
                match out.iter_mut().find(|(i, _)| *i == s) {
                    Some(e) => e.1 += c,
                    None => out.push((s, c)),
                }
            }
        };
        // The segment [k, k+1] holding w (the first or last one outside).
        let mut k = 0;
        while k + 2 < n && knot(k + 1).0 <= w {
            k += 1;
        }
        let (x0, _) = knot(k);
        let (x1, _) = knot(k + 1);
        let h = x1 - x0;
        match self.inbetween {
            Inbetween::Linear => {
                let s = (w - x0) / h;
                push(k, 1.0 - s, out);
                push(k + 1, s, out);
            }
            Inbetween::CatmullRom => {
                // Tangent at knot j as coefficients on knots: (P[j+1] − P[j−1]) / (x[j+1] − x[j−1]).
                let tangent = |j: usize| -> [(usize, f64); 2] {
                    let (a, b) = (j.saturating_sub(1), (j + 1).min(n - 1));
                    let d = knot(b).0 - knot(a).0;
                    [(b, 1.0 / d), (a, -1.0 / d)]
                };
                if w < x0 || w > x1 {
                    // Linear extension along the end tangent.
                    let j = if w < x0 { k } else { k + 1 };
                    let dx = w - knot(j).0;
                    push(j, 1.0, out);
                    for (i, c) in tangent(j) {
                        push(i, c * dx, out);
                    }
                } else {
                    let s = (w - x0) / h;
                    let (s2, s3) = (s * s, s * s * s);
                    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                    let h10 = s3 - 2.0 * s2 + s;
                    let h01 = -2.0 * s3 + 3.0 * s2;
                    let h11 = s3 - s2;
                    push(k, h00, out);
                    push(k + 1, h01, out);
                    if h10 != 0.0 {
                        for (i, c) in tangent(k) {
                            push(i, c * h * h10, out);
                        }
                    }
                    if h11 != 0.0 {
                        for (i, c) in tangent(k + 1) {
                            push(i, c * h * h11, out);
                        }
                    }
                }
            }
        }
    }
}

/// A base shape and its targets; see the crate docs for the formula and guarantees.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BlendShapes {
    base: Vec<DVec3>,
    targets: Vec<Target>,
    /// Target indices in name order: the summation order.
    order: Vec<usize>,
}

/// Vertices per parallel work item.
const CHUNK: usize = 8192;

impl BlendShapes {
    /// A rig on the base positions, with no target yet.
    pub fn new(base: Vec<DVec3>) -> Result<BlendShapes, BlendError> {
        if let Some(v) = base.iter().position(|p| !p.is_finite()) {
            return Err(BlendError::NonFinite { vertex: v });
        }
        Ok(BlendShapes { base, targets: Vec::new(), order: Vec::new() })
    }

    /// Adds a target after checking it (unique name, indices in range, finite values,
    /// usable in-betweens, mask length, drivers that exist and are not combinations).
    pub fn add_target(&mut self, target: Target) -> Result<(), BlendError> {
        let n = self.base.len();
        if self.targets.iter().any(|t| t.name == target.name) {
            return Err(BlendError::DuplicateName(target.name));
        }
        let bad =
            |reason: String| BlendError::BadInbetweens { target: target.name.clone(), reason };
        if target.shapes.is_empty() {
            return Err(bad("it has no shape".into()));
        }
        for (i, (w, d)) in target.shapes.iter().enumerate() {
            if !w.is_finite() || *w == 0.0 {
                return Err(bad(format!(
                    "shape {i} has weight {w}; weights must be finite and non-zero (the base is weight 0)"
                )));
            }
            if i > 0 && target.shapes[i - 1].0 >= *w {
                return Err(bad("in-between weights must be distinct and sorted".into()));
            }
            if let Some(&last) = d.indices().last()
                && last as usize >= n
            {
                return Err(BlendError::VertexOutOfRange { index: last as usize, vertex_count: n });
            }
        }
        if let Some(mask) = &target.mask {
            if mask.len() != n {
                return Err(BlendError::LengthMismatch {
                    what: "mask values",
                    expected: n,
                    got: mask.len(),
                });
            }
            if let Some(v) = mask.iter().position(|m| !m.is_finite()) {
                return Err(BlendError::NonFinite { vertex: v });
            }
        }
        if let Driver::Combination { of, gain, .. } = &target.driver {
            let bad =
                |reason: String| BlendError::BadCombination { target: target.name.clone(), reason };
            if of.is_empty() {
                return Err(bad("it names no driving target".into()));
            }
            if !gain.is_finite() {
                return Err(bad(format!("gain {gain} is not finite")));
            }
            for d in of {
                match self.targets.iter().find(|t| &t.name == d) {
                    None => {
                        return Err(bad(format!(
                            "driver '{d}' is not a target (add drivers first)"
                        )));
                    }
                    Some(t) if t.driver != Driver::Weight => {
                        return Err(bad(format!("driver '{d}' is itself a combination target")));
                    }
                    Some(_) => {}
                }
            }
        }
        self.targets.push(target);
        self.order = (0..self.targets.len()).collect();
        let t = &self.targets;
        self.order.sort_by(|&a, &b| t[a].name.cmp(&t[b].name));
        Ok(())
    }

    /// Adds a plain target from a mesh with the base's connectivity.
    pub fn add_mesh_target(
        &mut self,
        name: &str,
        base: &Mesh,
        target: &Mesh,
    ) -> Result<(), BlendError> {
        check_same_connectivity(base, target)?;
        if base.positions != self.base {
            return Err(BlendError::LengthMismatch {
                what: "base positions (not this rig's base)",
                expected: self.base.len(),
                got: base.vertex_count(),
            });
        }
        self.add_target(Target::new(name, SparseDelta::from_meshes(base, target)?))
    }

    /// The base positions.
    pub fn base(&self) -> &[DVec3] {
        &self.base
    }

    /// The targets, in the order they were added.
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// The index of the target called `name`.
    pub fn target_index(&self, name: &str) -> Option<usize> {
        self.targets.iter().position(|t| t.name == name)
    }

    /// The effective weight of every target (combination targets computed from their
    /// drivers) given `weights`, one per target in the order added (values given for
    /// combination targets are ignored).
    pub fn effective_weights(&self, weights: &[f64]) -> Result<Vec<f64>, BlendError> {
        if weights.len() != self.targets.len() {
            return Err(BlendError::LengthMismatch {
                what: "weights",
                expected: self.targets.len(),
                got: weights.len(),
            });
        }
        let mut out = weights.to_vec();
        for (i, t) in self.targets.iter().enumerate() {
            match &t.driver {
                Driver::Weight => {
                    if !weights[i].is_finite() {
                        return Err(BlendError::BadWeight {
                            target: t.name.clone(),
                            value: weights[i],
                        });
                    }
                }
                Driver::Combination { kind, of, gain } => {
                    let ws = of
                        .iter()
                        .map(|d| weights[self.target_index(d).expect("checked when added")]);
                    let c = match kind {
                        Combination::Product => ws.product::<f64>(),
                        Combination::Min => ws.fold(f64::INFINITY, f64::min),
                    };
                    out[i] = if c == 0.0 { 0.0 } else { gain * c };
                }
            }
        }
        Ok(out)
    }

    /// [`effective_weights`](Self::effective_weights) from `(name, weight)` pairs; targets not
    /// named have weight 0.
    pub fn weights_by_name<'a>(
        &self,
        named: impl IntoIterator<Item = (&'a str, f64)>,
    ) -> Result<Vec<f64>, BlendError> {
        let mut w = vec![0.0; self.targets.len()];
        for (name, v) in named {
            let i = self
                .target_index(name)
                .ok_or_else(|| BlendError::UnknownTarget(name.to_string()))?;
            w[i] = v;
        }
        Ok(w)
    }

    /// The blended positions for `weights` (one per target, in the order added).
    pub fn evaluate(&self, weights: &[f64]) -> Result<Vec<DVec3>, BlendError> {
        let mut out = self.base.clone();
        self.evaluate_into(weights, &mut out)?;
        Ok(out)
    }

    /// [`evaluate`](Self::evaluate) into `out` (one position per base vertex), which is
    /// overwritten.
    pub fn evaluate_into(&self, weights: &[f64], out: &mut [DVec3]) -> Result<(), BlendError> {
        if out.len() != self.base.len() {
            return Err(BlendError::LengthMismatch {
                what: "output positions",
                expected: self.base.len(),
                got: out.len(),
            });
        }
        let eff = self.effective_weights(weights)?;
        // The active terms, in name order: (target, shape, coefficient).
        let mut terms: Vec<(usize, usize, f64)> = Vec::new();
        let mut coeffs = Vec::new();
        for &ti in &self.order {
            let w = eff[ti];
            if w == 0.0 {
                continue;
            }
            self.targets[ti].coefficients(w, &mut coeffs);
            terms.extend(coeffs.iter().map(|&(s, c)| (ti, s, c)));
        }
        out.copy_from_slice(&self.base);
        if terms.is_empty() {
            return Ok(());
        }
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(ci, chunk)| {
            let lo = (ci * CHUNK) as u32;
            let hi = lo + chunk.len() as u32;
            for &(ti, si, c) in &terms {
                let t = &self.targets[ti];
                let d = &t.shapes[si].1;
                let r = d.range(lo, hi);
                let (idx, del) = (&d.indices()[r.clone()], &d.deltas()[r]);
                match &t.mask {
                    None => {
                        for (&i, &dv) in idx.iter().zip(del) {
                            chunk[(i - lo) as usize] += c * dv;
                        }
                    }
                    Some(m) => {
                        for (&i, &dv) in idx.iter().zip(del) {
                            let mi = m[i as usize];
                            if mi != 0.0 {
                                chunk[(i - lo) as usize] += (c * mi) * dv;
                            }
                        }
                    }
                }
            }
        });
        Ok(())
    }

    /// A named-weights convenience: `evaluate(weights_by_name(named))`.
    pub fn evaluate_named<'a>(
        &self,
        named: impl IntoIterator<Item = (&'a str, f64)>,
    ) -> Result<Vec<DVec3>, BlendError> {
        let w = self.weights_by_name(named)?;
        self.evaluate(&w)
    }

    /// The linear terms of the rig, for formats whose morph targets are linear (glTF): one
    /// term per shape of every target (a plain target has one; a target with in-betweens has
    /// one per in-between), with the target's mask baked in, as absolute positions. Names are
    /// the target's name for its shape at weight 1 and `name@w` for the others.
    ///
    /// With [`term_weights`](Self::term_weights), `base + Σ cⱼ·(termⱼ − base)` equals
    /// [`evaluate`](Self::evaluate) up to rounding, for any weights.
    pub fn morph_terms(&self) -> Vec<(String, Vec<DVec3>)> {
        let mut out = Vec::new();
        for t in &self.targets {
            for (w, d) in &t.shapes {
                let mut p = self.base.clone();
                for (&i, &dv) in d.indices().iter().zip(d.deltas()) {
                    let m = t.mask.as_ref().map_or(1.0, |m| m[i as usize]);
                    p[i as usize] += m * dv;
                }
                let name = if *w == 1.0 { t.name.clone() } else { format!("{}@{w}", t.name) };
                out.push((name, p));
            }
        }
        out
    }

    /// The weight of each [`morph_terms`](Self::morph_terms) term for `weights` (one per
    /// target, in the order added).
    pub fn term_weights(&self, weights: &[f64]) -> Result<Vec<f64>, BlendError> {
        let eff = self.effective_weights(weights)?;
        let mut out = Vec::new();
        let mut coeffs = Vec::new();
        for (ti, t) in self.targets.iter().enumerate() {
            let first = out.len();
            out.resize(first + t.shapes.len(), 0.0);
            if eff[ti] != 0.0 {
                t.coefficients(eff[ti], &mut coeffs);
                for &(s, c) in &coeffs {
                    out[first + s] = c;
                }
            }
        }
        Ok(out)
    }

    /// Targets by name, for lookups.
    pub fn names(&self) -> HashMap<&str, usize> {
        self.targets.iter().enumerate().map(|(i, t)| (t.name.as_str(), i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use test_support::assert_close;

    fn grid(n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                DVec3::new(i as f64 * 0.1, (i as f64).sin(), if i % 3 == 0 { -0.0 } else { 1.5 })
            })
            .collect()
    }

    fn shape(base: &[DVec3], f: impl Fn(usize, DVec3) -> DVec3) -> Vec<DVec3> {
        base.iter().enumerate().map(|(i, &p)| f(i, p)).collect()
    }

    fn rig_with(base: &[DVec3], names: &[&str]) -> (BlendShapes, Vec<Vec<DVec3>>) {
        let mut rig = BlendShapes::new(base.to_vec()).unwrap();
        let mut shapes = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let s = shape(base, |i, p| {
                if (i + k) % 4 == 0 {
                    p + DVec3::new(0.3 + k as f64, -0.7, 0.1 * i as f64)
                } else {
                    p
                }
            });
            rig.add_target(Target::new(*name, SparseDelta::from_shapes(base, &s, 0.0).unwrap()))
                .unwrap();
            shapes.push(s);
        }
        (rig, shapes)
    }

    #[test]
    fn blend_zero_weights_give_the_base_bit_exactly() {
        let base = grid(100);
        let (rig, _) = rig_with(&base, &["a", "b", "c"]);
        let out = rig.evaluate(&[0.0, 0.0, 0.0]).unwrap();
        let bits =
            |v: &[DVec3]| v.iter().flat_map(|p| p.to_array().map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&out), bits(&base));
    }

    #[test]
    fn blend_weight_one_gives_the_target() {
        let base = grid(100);
        let (rig, shapes) = rig_with(&base, &["a", "b", "c"]);
        for k in 0..3 {
            let mut w = [0.0; 3];
            w[k] = 1.0;
            let out = rig.evaluate(&w).unwrap();
            for (o, s) in out.iter().zip(&shapes[k]) {
                assert_close!(o.to_array(), s.to_array(), 1e-12);
            }
        }
        // Weights outside [0, 1] extrapolate linearly: base + w·(target − base).
        let out = rig.evaluate(&[-0.5, 2.0, 0.0]).unwrap();
        for i in 0..base.len() {
            let e = base[i] - 0.5 * (shapes[0][i] - base[i]) + 2.0 * (shapes[1][i] - base[i]);
            assert_close!(out[i].to_array(), e.to_array(), 1e-12);
        }
    }

    #[test]
    fn blend_is_independent_of_target_order() {
        let base = grid(300);
        let names = ["smile", "blink", "jaw", "brow"];
        let (rig, _) = rig_with(&base, &names);
        let w = [0.3, 0.7, -0.2, 1.3];
        let out = rig.evaluate(&w).unwrap();
        // The same targets added in reverse order, with the weights permuted alike.
        let mut rev = BlendShapes::new(base.clone()).unwrap();
        for t in rig.targets().iter().rev() {
            rev.add_target(t.clone()).unwrap();
        }
        let wr: Vec<f64> = w.iter().rev().copied().collect();
        assert_eq!(rev.evaluate(&wr).unwrap(), out);
        let named = rig
            .evaluate_named([("jaw", -0.2), ("smile", 0.3), ("brow", 1.3), ("blink", 0.7)])
            .unwrap();
        assert_eq!(named, out);
    }

    #[test]
    fn inbetweens_pass_through_their_shapes() {
        let base = grid(50);
        let mid = shape(&base, |i, p| p + DVec3::new(1.0, (i as f64).cos(), 0.0));
        let full = shape(&base, |i, p| p + DVec3::new(0.5, 2.0, i as f64 * 0.01));
        let neg = shape(&base, |_, p| p - DVec3::Y);
        for how in [Inbetween::Linear, Inbetween::CatmullRom] {
            let t = Target::new("open", SparseDelta::from_shapes(&base, &full, 0.0).unwrap())
                .with_inbetweens(
                    vec![
                        (0.4, SparseDelta::from_shapes(&base, &mid, 0.0).unwrap()),
                        (-1.0, SparseDelta::from_shapes(&base, &neg, 0.0).unwrap()),
                    ],
                    how,
                );
            let mut rig = BlendShapes::new(base.clone()).unwrap();
            rig.add_target(t).unwrap();
            for (w, s) in [(0.4, &mid), (1.0, &full), (-1.0, &neg)] {
                let out = rig.evaluate(&[w]).unwrap();
                for (o, e) in out.iter().zip(s.iter()) {
                    assert_close!(o.to_array(), e.to_array(), 1e-12, "{how:?} at {w}");
                }
            }
            if how == Inbetween::Linear {
                // Halfway between the base (0) and the in-between (0.4).
                let out = rig.evaluate(&[0.2]).unwrap();
                for i in 0..base.len() {
                    assert_close!(out[i].to_array(), ((base[i] + mid[i]) * 0.5).to_array(), 1e-12);
                }
            }
        }
    }

    #[test]
    fn catmull_rom_inbetweens_reproduce_linear_motion_and_are_c1() {
        let base = grid(20);
        let d = DVec3::new(0.3, -1.0, 2.0);
        let at =
            |w: f64| SparseDelta::from_shapes(&base, &shape(&base, |_, p| p + w * d), 0.0).unwrap();
        let t = Target::new("t", at(1.0))
            .with_inbetweens(vec![(0.25, at(0.25)), (0.6, at(0.6))], Inbetween::CatmullRom);
        let mut rig = BlendShapes::new(base.clone()).unwrap();
        rig.add_target(t).unwrap();
        for w in [-0.5, 0.1, 0.25, 0.4, 0.6, 0.8, 1.0, 1.7] {
            let out = rig.evaluate(&[w]).unwrap();
            assert_close!((out[3] - base[3]).to_array(), (w * d).to_array(), 1e-12, "w = {w}");
        }
        // C¹ with curved in-betweens: one-sided difference quotients agree at the knot 0.6.
        let curved = |w: f64| {
            SparseDelta::from_shapes(
                &base,
                &shape(&base, |_, p| p + DVec3::new(w * w, w.sin(), 0.0)),
                0.0,
            )
            .unwrap()
        };
        let t = Target::new("c", curved(1.0))
            .with_inbetweens(vec![(0.3, curved(0.3)), (0.6, curved(0.6))], Inbetween::CatmullRom);
        let mut rig = BlendShapes::new(base.clone()).unwrap();
        rig.add_target(t).unwrap();
        let e = 1e-6;
        let f = |w: f64| rig.evaluate(&[w]).unwrap()[0];
        let left = (f(0.6) - f(0.6 - e)) / e;
        let right = (f(0.6 + e) - f(0.6)) / e;
        assert_close!(left.to_array(), right.to_array(), 1e-5);
    }

    #[test]
    fn combination_targets_activate_on_their_drivers() {
        let base = grid(40);
        let (mut rig, _) = rig_with(&base, &["a", "b"]);
        let fix = shape(&base, |i, p| p + DVec3::splat(i as f64 * 0.01));
        let corr = Target::new("a_b_fix", SparseDelta::from_shapes(&base, &fix, 0.0).unwrap())
            .with_combination(Combination::Product, vec!["a".into(), "b".into()]);
        rig.add_target(corr).unwrap();
        assert_eq!(rig.effective_weights(&[0.5, 0.8, 9.0]).unwrap(), vec![0.5, 0.8, 0.5 * 0.8]);
        assert_eq!(rig.effective_weights(&[0.5, 0.0, 9.0]).unwrap(), vec![0.5, 0.0, 0.0]);
        let only_a = rig.evaluate(&[1.0, 0.0, 0.0]).unwrap();
        let plain = {
            let (r, _) = rig_with(&base, &["a", "b"]);
            r.evaluate(&[1.0, 0.0]).unwrap()
        };
        assert_eq!(only_a, plain);
        let both = rig.evaluate(&[1.0, 1.0, 0.0]).unwrap();
        let (r2, _) = rig_with(&base, &["a", "b"]);
        let no_fix = r2.evaluate(&[1.0, 1.0]).unwrap();
        for i in 0..base.len() {
            assert_close!((both[i] - no_fix[i]).to_array(), (fix[i] - base[i]).to_array(), 1e-12);
        }
        let mut rig_min = BlendShapes::new(base.clone()).unwrap();
        for t in rig.targets() {
            let mut t = t.clone();
            if let Driver::Combination { kind, .. } = &mut t.driver {
                *kind = Combination::Min;
            }
            rig_min.add_target(t).unwrap();
        }
        assert_eq!(rig_min.effective_weights(&[0.5, 0.8, 0.0]).unwrap()[2], 0.5);
    }

    #[test]
    fn masks_scale_the_delta_per_vertex() {
        let base = grid(10);
        let s = shape(&base, |_, p| p + DVec3::X);
        let mask: Vec<f64> = (0..10).map(|i| if i < 5 { 0.0 } else { 0.5 }).collect();
        let mut rig = BlendShapes::new(base.clone()).unwrap();
        rig.add_target(
            Target::new("m", SparseDelta::from_shapes(&base, &s, 0.0).unwrap()).with_mask(mask),
        )
        .unwrap();
        let out = rig.evaluate(&[1.0]).unwrap();
        for i in 0..10 {
            let e = if i < 5 { base[i] } else { base[i] + 0.5 * DVec3::X };
            assert_eq!(out[i], e);
        }
    }

    #[test]
    fn blend_is_identical_at_one_and_two_threads() {
        let base = grid(50_000);
        let (rig, _) = rig_with(&base, &["a", "b", "c", "d"]);
        let w = [0.31, -0.7, 1.9, 0.05];
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| rig.evaluate(&w).unwrap())
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn blend_errors_name_the_problem() {
        let base = grid(4);
        let mut rig = BlendShapes::new(base.clone()).unwrap();
        let d = SparseDelta::new(4, vec![1, 3], vec![DVec3::X, DVec3::Y]).unwrap();
        rig.add_target(Target::new("a", d.clone())).unwrap();
        assert_eq!(
            rig.add_target(Target::new("a", d.clone())),
            Err(BlendError::DuplicateName("a".into()))
        );
        assert_eq!(
            SparseDelta::new(4, vec![1, 4], vec![DVec3::X; 2]),
            Err(BlendError::VertexOutOfRange { index: 4, vertex_count: 4 })
        );
        assert_eq!(
            SparseDelta::new(4, vec![2, 1], vec![DVec3::X; 2]),
            Err(BlendError::IndicesNotIncreasing { position: 1 })
        );
        assert!(matches!(rig.evaluate(&[f64::NAN]), Err(BlendError::BadWeight { .. })));
        assert!(matches!(rig.evaluate(&[1.0, 2.0]), Err(BlendError::LengthMismatch { .. })));
        assert_eq!(
            rig.evaluate_named([("nose", 1.0)]),
            Err(BlendError::UnknownTarget("nose".into()))
        );
        let c = Target::new("c", d.clone()).with_combination(Combination::Min, vec!["zz".into()]);
        assert!(rig.add_target(c).unwrap_err().to_string().contains("driver 'zz'"));
        let a = Mesh::from_triangles(base.clone(), &[[0, 1, 2], [0, 2, 3]]).unwrap();
        let b = Mesh::from_triangles(base.clone(), &[[0, 1, 2], [0, 3, 2]]).unwrap();
        let e = SparseDelta::from_meshes(&a, &b).unwrap_err();
        assert_eq!(
            e.to_string(),
            "face 2 differs from the base's: [1, 4, 3] instead of [1, 3, 4] (targets must share the base's connectivity)"
        );
        let bad = Target::new("z", d)
            .with_inbetweens(vec![(0.0, SparseDelta::default())], Inbetween::Linear);
        assert!(rig.add_target(bad).unwrap_err().to_string().contains("weight 0"));
    }

    #[test]
    fn morph_terms_reproduce_the_rig_linearly() {
        let base = grid(60);
        let (mut rig, _) = rig_with(&base, &["a", "b"]);
        let mid = shape(&base, |i, p| p + DVec3::new(0.0, 0.2 * i as f64, 1.0));
        let full = shape(&base, |_, p| p + DVec3::X);
        let t = Target::new("ib", SparseDelta::from_shapes(&base, &full, 0.0).unwrap())
            .with_inbetweens(
                vec![(0.5, SparseDelta::from_shapes(&base, &mid, 0.0).unwrap())],
                Inbetween::CatmullRom,
            )
            .with_mask((0..60).map(|i| (i % 3) as f64 / 2.0).collect());
        rig.add_target(t).unwrap();
        let fix = shape(&base, |_, p| p + DVec3::Z);
        rig.add_target(
            Target::new("fix", SparseDelta::from_shapes(&base, &fix, 0.0).unwrap())
                .with_combination(Combination::Min, vec!["a".into(), "ib".into()]),
        )
        .unwrap();
        let terms = rig.morph_terms();
        let names: Vec<&str> = terms.iter().map(|t| t.0.as_str()).collect();
        assert_eq!(names, ["a", "b", "ib@0.5", "ib", "fix"]);
        for w in [[0.3, -1.0, 0.25, 0.0], [1.0, 0.5, 0.8, 7.0], [0.0, 0.0, 1.4, 0.0]] {
            let c = rig.term_weights(&w).unwrap();
            let direct = rig.evaluate(&w).unwrap();
            for i in 0..base.len() {
                let mut p = base[i];
                for (j, (_, pos)) in terms.iter().enumerate() {
                    p += c[j] * (pos[i] - base[i]);
                }
                assert_close!(p.to_array(), direct[i].to_array(), 1e-12);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn plain_targets_are_linear_in_their_weights(w1 in -3.0f64..3.0, w2 in -3.0f64..3.0, a in -2.0f64..2.0) {
            let base = grid(30);
            let (rig, _) = rig_with(&base, &["x", "y"]);
            let p = rig.evaluate(&[w1, w2]).unwrap();
            let q = rig.evaluate(&[a * w1, a * w2]).unwrap();
            for i in 0..base.len() {
                let lhs = q[i] - base[i];
                let rhs = a * (p[i] - base[i]);
                prop_assert!((lhs - rhs).length() <= 1e-12 * (1.0 + rhs.length() * 10.0));
            }
        }
    }
}

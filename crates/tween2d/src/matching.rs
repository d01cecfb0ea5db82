//! Correspondence: turning the curves drawn at each key into point lists of one common length,
//! point `i` of every key being the same point of the curve.
//!
//! - **Point by point** (`Points`): the keys' vertices as given.
//! - **Bezier control points** (`Bezier`): curves of the same Bezier structure; the control
//!   points are interpolated and the Bezier is re-evaluated (the chapter's first alternative).
//! - **Normalized arc length** (`Resample`, the chapter's second alternative): pins (and the
//!   ends) split each key's curve into segments; inside a segment a point at normalized arc
//!   length λ of one key corresponds to the point at the same λ of every other key. The
//!   common point list is the union of every key's vertices (each at its own λ), plus optional
//!   evenly spaced samples, so every key's own vertices are kept: the key curve is reproduced
//!   exactly, not only approximately.
//! - **Closed curves**: the start point and the direction of every key are chosen so that the
//!   total travel from the previous key is smallest — the sum over `M` evenly spaced points of
//!   the distance each moves, measured after removing the motion of the centroid (otherwise a
//!   large translation makes every start look alike). `start` and `reverse` override.

use geom::DVec2;

use crate::error::TweenError;
use crate::keys::{Align, CurveMatch, KeyCurve, MatchMode, Shape};

/// Flattening tolerance of Bezier keys that are resampled (canvas units).
pub const FLATTEN_TOLERANCE: f64 = 0.05;

/// One curve after correspondence: the same number of points in every key.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Whether the curve is closed.
    pub closed: bool,
    /// Whether the points are Bezier control points (`3n + 1` open, `3n` closed).
    pub bezier: bool,
    /// The points of every key (one list per key, all of the same length).
    pub keys: Vec<Vec<DVec2>>,
    /// For each pin, its index in the common point list.
    pub pins: Vec<usize>,
    /// For each pin and key, the input index it was given as (for messages).
    pub pin_inputs: Vec<Vec<usize>>,
}

impl Track {
    /// Number of points per key.
    pub fn len(&self) -> usize {
        self.keys.first().map_or(0, Vec::len)
    }

    /// Whether the track has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Builds the track of curve `curve` from its drawing in every key (`drawn[k]`).
pub fn match_curve(curve: usize, drawn: &[&KeyCurve], m: &CurveMatch) -> Result<Track, TweenError> {
    let nk = drawn.len();
    let closed = drawn[0].closed;
    for (k, d) in drawn.iter().enumerate() {
        if d.closed != closed {
            return Err(TweenError::ClosedMismatch { curve, key: k, closed_in_first: closed });
        }
        if let Some(p) = d.shape.points().iter().position(|p| !p.is_finite()) {
            return Err(TweenError::NonFinite { curve, key: k, point: p });
        }
        let n = d.shape.points().len();
        match &d.shape {
            Shape::Points(_) => {
                let needed = if closed { 3 } else { 2 };
                if n < needed {
                    return Err(TweenError::TooFewPoints { curve, key: k, needed, got: n });
                }
            }
            Shape::Bezier(_) => {
                let ok = if closed { n >= 3 && n % 3 == 0 } else { n >= 4 && (n - 1) % 3 == 0 };
                if !ok {
                    return Err(TweenError::BezierCount { curve, key: k, got: n, closed });
                }
            }
        }
    }
    for (name, len) in
        [("start", m.start.as_ref().map(Vec::len)), ("reverse", m.reverse.as_ref().map(Vec::len))]
    {
        if let Some(l) = len
            && l != nk
        {
            return Err(TweenError::PerKeyLength {
                curve,
                what: name.into(),
                expected: nk,
                got: l,
            });
        }
    }
    for (j, pin) in m.pins.iter().enumerate() {
        if pin.len() != nk {
            return Err(TweenError::PerKeyLength {
                curve,
                what: format!("pin {j}"),
                expected: nk,
                got: pin.len(),
            });
        }
        for (k, &i) in pin.iter().enumerate() {
            let len = drawn[k].shape.points().len();
            if i >= len {
                return Err(TweenError::IndexOutOfRange {
                    curve,
                    what: format!("pin {j}"),
                    key: k,
                    index: i,
                    len,
                });
            }
        }
    }
    if let Some(s) = &m.start {
        for (k, &i) in s.iter().enumerate() {
            let len = drawn[k].shape.points().len();
            if i >= len {
                return Err(TweenError::IndexOutOfRange {
                    curve,
                    what: "start".into(),
                    key: k,
                    index: i,
                    len,
                });
            }
        }
    }
    let all_bezier = drawn.iter().all(|d| matches!(d.shape, Shape::Bezier(_)));
    let all_points = drawn.iter().all(|d| matches!(d.shape, Shape::Points(_)));
    let same_len = drawn.iter().all(|d| d.shape.points().len() == drawn[0].shape.points().len());
    let mode = match m.mode {
        MatchMode::Auto if m.pins.is_empty() && m.samples.is_none() && same_len => {
            if all_bezier {
                MatchMode::Bezier
            } else if all_points {
                MatchMode::Points
            } else {
                MatchMode::Resample
            }
        }
        MatchMode::Auto => MatchMode::Resample,
        other => other,
    };
    match mode {
        MatchMode::Bezier => {
            if let Some(k) = drawn.iter().position(|d| !matches!(d.shape, Shape::Bezier(_))) {
                return Err(TweenError::NotBezier { curve, key: k });
            }
            structural(curve, drawn, m, true)
        }
        MatchMode::Points => structural(curve, drawn, m, false),
        _ => resample(curve, drawn, m),
    }
}

/// Reorders a closed list to start at `start` and optionally run backwards; returns the map
/// old index → new index.
fn rotate(points: &[DVec2], start: usize, reverse: bool) -> (Vec<DVec2>, Vec<usize>) {
    let n = points.len();
    let new_of = |j: usize| {
        let d = (j + n - start) % n;
        if reverse { (n - d) % n } else { d }
    };
    let mut out = vec![DVec2::ZERO; n];
    let mut map = vec![0; n];
    for (j, &p) in points.iter().enumerate() {
        let i = new_of(j);
        out[i] = p;
        map[j] = i;
    }
    (out, map)
}

/// Sum of distances between corresponding points after removing the centroids.
fn travel(a: &[DVec2], b: &[DVec2], shift: usize, step: usize, reverse: bool) -> f64 {
    let n = a.len();
    let ca = centroid(a);
    let cb = centroid(b);
    let mut sum = 0.0;
    for (i, &p) in a.iter().enumerate() {
        let off = i * step;
        let j = if reverse { (shift + n * step - off % n) % n } else { (shift + off) % n };
        sum += ((p - ca) - (b[j] - cb)).length();
    }
    sum
}

fn centroid(p: &[DVec2]) -> DVec2 {
    p.iter().copied().sum::<DVec2>() / p.len().max(1) as f64
}

/// Point-by-point and Bezier control-point correspondence.
fn structural(
    curve: usize,
    drawn: &[&KeyCurve],
    m: &CurveMatch,
    bezier: bool,
) -> Result<Track, TweenError> {
    let nk = drawn.len();
    let mut keys: Vec<Vec<DVec2>> = Vec::with_capacity(nk);
    let mut maps: Vec<Vec<usize>> = Vec::with_capacity(nk);
    let n0 = drawn[0].shape.points().len();
    let closed = drawn[0].closed;
    let step = if bezier { 3 } else { 1 };
    for (k, d) in drawn.iter().enumerate() {
        let pts = d.shape.points();
        if pts.len() != n0 {
            let (expected, got, what) = if bezier {
                (n0 / 3, pts.len() / 3, "Bezier segments")
            } else {
                (n0, pts.len(), "points")
            };
            return Err(TweenError::CountMismatch { curve, key: k, expected, got, what });
        }
        let rev = m.reverse.as_ref().is_some_and(|r| r[k]);
        if !closed {
            let map: Vec<usize> = if rev { (0..n0).rev().collect() } else { (0..n0).collect() };
            let out = if rev { pts.iter().rev().copied().collect() } else { pts.to_vec() };
            keys.push(out);
            maps.push(map);
            continue;
        }
        let mut start = m.start.as_ref().map_or(0, |s| s[k]);
        if bezier && !start.is_multiple_of(3) {
            return Err(TweenError::BadPin {
                curve,
                pin: 0,
                key: k,
                message: format!("start {start} is not a Bezier anchor (a multiple of 3)"),
            });
        }
        let mut reverse = rev;
        let auto = m.align == Align::Always && k > 0;
        if auto {
            let prev = &keys[k - 1];
            let fixed_start = m.start.is_some();
            let fixed_dir = m.reverse.is_some();
            let mut best = (f64::INFINITY, start, reverse);
            let starts: Vec<usize> =
                if fixed_start { vec![start] } else { (0..n0).step_by(step).collect() };
            let dirs: &[bool] = if fixed_dir { &[false] } else { &[false, true] };
            for &s in &starts {
                for &r in dirs {
                    let r = if fixed_dir { reverse } else { r };
                    let c = travel(prev, pts, s, 1, r);
                    if c < best.0 {
                        best = (c, s, r);
                    }
                }
            }
            start = best.1;
            reverse = best.2;
        }
        let (out, map) = rotate(pts, start, reverse);
        keys.push(out);
        maps.push(map);
    }
    let mut pins = Vec::with_capacity(m.pins.len());
    for (j, pin) in m.pins.iter().enumerate() {
        let i0 = maps[0][pin[0]];
        for (k, &i) in pin.iter().enumerate() {
            if bezier && i % 3 != 0 {
                return Err(TweenError::BadPin {
                    curve,
                    pin: j,
                    key: k,
                    message: format!("control point {i} is a handle, not an anchor"),
                });
            }
            if maps[k][i] != i0 {
                return Err(TweenError::BadPin {
                    curve,
                    pin: j,
                    key: k,
                    message: format!(
                        "point {i} is matched to point {} of key 0 by point-by-point \
                         correspondence, not to point {}; use \"match\": \"resample\" to pin \
                         different points",
                        maps[k][i], pin[0]
                    ),
                });
            }
        }
        pins.push(i0);
    }
    Ok(Track { closed, bezier, keys, pins, pin_inputs: m.pins.clone() })
}

/// Flattens a Bezier shape into vertices; returns them and the vertex of each control point
/// that is an anchor (`usize::MAX` for handles).
fn flatten(shape: &Shape, closed: bool) -> (Vec<DVec2>, Vec<usize>) {
    match shape {
        Shape::Points(p) => (p.clone(), (0..p.len()).collect()),
        Shape::Bezier(c) => {
            let n = c.len();
            let segs = if closed { n / 3 } else { (n - 1) / 3 };
            let mut out = Vec::new();
            let mut map = vec![usize::MAX; n];
            for s in 0..segs {
                let p0 = c[3 * s];
                let p1 = c[3 * s + 1];
                let p2 = c[3 * s + 2];
                let p3 = c[(3 * s + 3) % n];
                map[3 * s] = out.len();
                out.push(p0);
                let dd = (p0 - 2.0 * p1 + p2).length().max((p1 - 2.0 * p2 + p3).length());
                let sub = ((0.75 * dd / FLATTEN_TOLERANCE).sqrt().ceil() as usize).clamp(1, 256);
                for i in 1..sub {
                    out.push(curves::kernels::bezier(p0, p1, p2, p3, i as f64 / sub as f64));
                }
            }
            if !closed {
                map[n - 1] = out.len();
                out.push(c[n - 1]);
            }
            (out, map)
        }
    }
}

/// A key's curve prepared for arc-length matching: vertices from the start in the chosen
/// direction, cumulative lengths, pins as vertex indices.
struct Prepared {
    pts: Vec<DVec2>,
    /// `cum[i]`: distance to vertex `i`; closed curves have one more entry (the total).
    cum: Vec<f64>,
    pins: Vec<usize>,
}

fn cumulative(pts: &[DVec2], closed: bool) -> Vec<f64> {
    let n = pts.len();
    let mut cum = Vec::with_capacity(n + 1);
    let mut acc = 0.0;
    cum.push(0.0);
    let segs = if closed { n } else { n - 1 };
    for i in 0..segs {
        acc += pts[i].distance(pts[(i + 1) % n]);
        cum.push(acc);
    }
    cum
}

/// The point at distance `s` along `pts`, searching vertices `lo..=hi` (index `n` is vertex 0
/// of a closed curve).
fn point_at(pts: &[DVec2], cum: &[f64], lo: usize, hi: usize, s: f64) -> DVec2 {
    let n = pts.len();
    if hi <= lo {
        return pts[lo % n];
    }
    let slice = &cum[lo..=hi];
    let i = (slice.partition_point(|&x| x <= s).clamp(1, slice.len() - 1) - 1) + lo;
    let (a, b) = (pts[i % n], pts[(i + 1) % n]);
    let len = cum[i + 1] - cum[i];
    let t = if len > 0.0 { ((s - cum[i]) / len).clamp(0.0, 1.0) } else { 0.0 };
    a.lerp(b, t)
}

/// `M` evenly spaced points of a closed curve from vertex 0 forwards.
fn uniform_closed(pts: &[DVec2], m: usize) -> Vec<DVec2> {
    let cum = cumulative(pts, true);
    let total = cum[pts.len()];
    (0..m).map(|i| point_at(pts, &cum, 0, pts.len(), total * i as f64 / m as f64)).collect()
}

/// Restarts a closed curve at distance `s0` from vertex 0 (inserting that point when it is not
/// a vertex) and optionally reverses it; `map[j]` is the new index of old vertex `j`.
fn restart(pts: &[DVec2], s0: f64, reverse: bool) -> (Vec<DVec2>, Vec<usize>) {
    let n = pts.len();
    let cum = cumulative(pts, true);
    let total = cum[n];
    let eps = 1e-12 * total.max(f64::MIN_POSITIVE);
    if let Some(i0) = (0..n).find(|&i| (cum[i] - s0).abs() <= eps) {
        return rotate(pts, i0, reverse);
    }
    let a = (cum.partition_point(|&x| x <= s0).clamp(1, n) - 1).min(n - 1);
    let x = point_at(pts, &cum, 0, n, s0);
    let mut out = Vec::with_capacity(n + 1);
    let mut map = vec![0; n];
    out.push(x);
    for step in 0..n {
        let j = if reverse { (a + n - step) % n } else { (a + 1 + step) % n };
        map[j] = out.len();
        out.push(pts[j]);
    }
    (out, map)
}

/// The normalized-arc-length correspondence (see the module docs).
fn resample(curve: usize, drawn: &[&KeyCurve], m: &CurveMatch) -> Result<Track, TweenError> {
    let nk = drawn.len();
    let closed = drawn[0].closed;
    let mut prepared: Vec<Prepared> = Vec::with_capacity(nk);
    let mut prev_uniform: Option<Vec<DVec2>> = None;
    let max_len = drawn.iter().map(|d| d.shape.points().len()).max().unwrap_or(0);
    let m_samples = (2 * max_len).clamp(64, 1024);
    for (k, d) in drawn.iter().enumerate() {
        let (pts, anchor) = flatten(&d.shape, closed);
        let mut pins = Vec::with_capacity(m.pins.len());
        for (j, pin) in m.pins.iter().enumerate() {
            let v = anchor[pin[k]];
            if v == usize::MAX {
                return Err(TweenError::BadPin {
                    curve,
                    pin: j,
                    key: k,
                    message: format!("control point {} is a Bezier handle, not an anchor", pin[k]),
                });
            }
            pins.push(v);
        }
        let rev = m.reverse.as_ref().map(|r| r[k]);
        let start = m.start.as_ref().map(|s| {
            let v = anchor[s[k]];
            if v == usize::MAX { None } else { Some(v) }
        });
        if let Some(None) = start {
            return Err(TweenError::BadPin {
                curve,
                pin: 0,
                key: k,
                message: "start is a Bezier handle, not an anchor".into(),
            });
        }
        let start = start.flatten().or_else(|| pins.first().copied());
        let (pts, map) = if !closed {
            if rev == Some(true) {
                let n = pts.len();
                (pts.into_iter().rev().collect(), (0..n).rev().collect())
            } else {
                let n = pts.len();
                (pts, (0..n).collect())
            }
        } else {
            let cum = cumulative(&pts, true);
            let total = cum[pts.len()];
            let auto = m.align != Align::None;
            // Candidate (start distance, reverse) pairs.
            let starts: Vec<f64> = match start {
                Some(v) => vec![cum[v]],
                None if auto && k > 0 => {
                    // Every vertex, and evenly spaced points in between.
                    let mut s: Vec<f64> = cum[..pts.len()].to_vec();
                    s.extend((0..m_samples).map(|i| total * i as f64 / m_samples as f64));
                    s
                }
                None => vec![0.0],
            };
            let dirs: Vec<bool> = match rev {
                Some(r) => vec![r],
                None if auto && k > 0 => vec![false, true],
                None => vec![false],
            };
            let (mut s0, mut r0) = (starts[0], dirs[0]);
            if (starts.len() > 1 || dirs.len() > 1)
                && let Some(prev) = &prev_uniform
            {
                let cp = centroid(prev);
                let mine = uniform_closed(&pts, m_samples);
                let cm = centroid(&mine);
                let mut best = f64::INFINITY;
                for &r in &dirs {
                    for &s in &starts {
                        if !pins_in_order(&pts, &cum, &pins, s, r) {
                            continue;
                        }
                        // Travel with this key restarted at distance s, direction r.
                        let sign = if r { -1.0 } else { 1.0 };
                        let mut c = 0.0;
                        for (i, &p) in prev.iter().enumerate() {
                            let d =
                                (s + sign * total * i as f64 / m_samples as f64).rem_euclid(total);
                            let q = point_at(&pts, &cum, 0, pts.len(), d);
                            c += ((p - cp) - (q - cm)).length();
                            if c >= best {
                                break;
                            }
                        }
                        if c < best {
                            best = c;
                            s0 = s;
                            r0 = r;
                        }
                    }
                }
            }
            restart(&pts, s0, r0)
        };
        let pins: Vec<usize> = pins.iter().map(|&v| map[v]).collect();
        for j in 1..pins.len() {
            if pins[j] <= pins[j - 1] {
                return Err(TweenError::PinsOutOfOrder { curve, key: k, pin: j });
            }
        }
        if closed {
            prev_uniform = Some(uniform_closed(&pts, m_samples));
        }
        let cum = cumulative(&pts, closed);
        prepared.push(Prepared { pts, cum, pins });
    }
    merge(closed, &prepared, m)
}

/// Whether restarting at distance `s` in direction `r` keeps the pins in increasing order.
fn pins_in_order(pts: &[DVec2], cum: &[f64], pins: &[usize], s: f64, r: bool) -> bool {
    let total = cum[pts.len()];
    let key = |v: usize| {
        let d = (cum[v] - s).rem_euclid(total);
        if r { (total - d).rem_euclid(total) } else { d }
    };
    pins.windows(2).all(|w| key(w[1]) > key(w[0]))
}

/// Node of the merged parameterization: a vertex index per key (start, pin or end).
#[derive(Clone)]
struct Node {
    idx: Vec<usize>,
    pins: Vec<usize>,
}

fn merge(closed: bool, keys: &[Prepared], m: &CurveMatch) -> Result<Track, TweenError> {
    let nk = keys.len();
    // Nodes: start, the pins, and (open) the end; a node at the same vertex as the previous
    // one in every key is merged into it.
    let mut nodes: Vec<Node> = vec![Node { idx: vec![0; nk], pins: Vec::new() }];
    for j in 0..m.pins.len() {
        let idx: Vec<usize> = keys.iter().map(|p| p.pins[j]).collect();
        let last = nodes.last_mut().expect("start node");
        if last.idx == idx {
            last.pins.push(j);
        } else {
            nodes.push(Node { idx, pins: vec![j] });
        }
    }
    if !closed {
        let idx: Vec<usize> = keys.iter().map(|p| p.pts.len() - 1).collect();
        let last = nodes.last().expect("start node");
        if last.idx != idx {
            nodes.push(Node { idx, pins: Vec::new() });
        }
    }
    // Spans between consecutive nodes (closed: the last wraps to the start at index n).
    let span_count = if closed { nodes.len() } else { nodes.len() - 1 };
    let span = |s: usize, k: usize| -> (usize, usize) {
        let lo = nodes[s].idx[k];
        let hi = if s + 1 < nodes.len() { nodes[s + 1].idx[k] } else { keys[k].pts.len() };
        (lo, hi)
    };
    // Span weights for extra samples: mean fraction of length.
    let mut span_frac = vec![0.0; span_count];
    for (k, p) in keys.iter().enumerate() {
        let total = *p.cum.last().expect("cumulative lengths");
        for (s, f) in span_frac.iter_mut().enumerate() {
            let (lo, hi) = span(s, k);
            if total > 0.0 {
                *f += (p.cum[hi] - p.cum[lo]) / total / nk as f64;
            }
        }
    }
    let mut out: Vec<Vec<DVec2>> = vec![Vec::new(); nk];
    let mut pin_index = vec![0; m.pins.len()];
    for s in 0..span_count {
        for &j in &nodes[s].pins {
            pin_index[j] = out[0].len();
        }
        for (k, p) in keys.iter().enumerate() {
            out[k].push(p.pts[nodes[s].idx[k]]);
        }
        // Interior parameters: (λ, key, vertex) of every key's interior vertices, plus samples.
        let mut params: Vec<(f64, usize, usize)> = Vec::new();
        for (k, p) in keys.iter().enumerate() {
            let (lo, hi) = span(s, k);
            let (a, b) = (p.cum[lo], p.cum[hi]);
            for v in lo + 1..hi {
                let lam = if b > a { (p.cum[v] - a) / (b - a) } else { 0.0 };
                params.push((lam, k, v));
            }
        }
        if let Some(total) = m.samples {
            let count = (total as f64 * span_frac[s]).round() as usize;
            for i in 1..=count {
                params.push((i as f64 / (count + 1) as f64, usize::MAX, 0));
            }
        }
        params.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut i = 0;
        while i < params.len() {
            let lam = params[i].0;
            let mut j = i;
            let mut own: Vec<Option<usize>> = vec![None; nk];
            while j < params.len() && params[j].0 - lam <= 1e-12 {
                let (_, k, v) = params[j];
                if k != usize::MAX && own[k].is_none() {
                    own[k] = Some(v);
                }
                j += 1;
            }
            for (k, p) in keys.iter().enumerate() {
                let q = match own[k] {
                    Some(v) => p.pts[v],
                    None => {
                        let (lo, hi) = span(s, k);
                        let (a, b) = (p.cum[lo], p.cum[hi]);
                        point_at(&p.pts, &p.cum, lo, hi, a + lam * (b - a))
                    }
                };
                out[k].push(q);
            }
            i = j;
        }
    }
    if !closed {
        let last = nodes.last().expect("end node");
        for &j in &last.pins {
            pin_index[j] = out[0].len();
        }
        for (k, p) in keys.iter().enumerate() {
            out[k].push(p.pts[last.idx[k]]);
        }
    }
    Ok(Track { closed, bezier: false, keys: out, pins: pin_index, pin_inputs: m.pins.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(p: &[[f64; 2]], closed: bool) -> KeyCurve {
        KeyCurve {
            shape: Shape::Points(p.iter().map(|&[x, y]| DVec2::new(x, y)).collect()),
            closed,
        }
    }

    #[test]
    fn resample_keeps_every_keys_vertices() {
        let a = poly(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], false);
        let b = poly(&[[0.0, 1.0], [4.0, 1.0]], false);
        let t = match_curve(0, &[&a, &b], &CurveMatch::default()).unwrap();
        assert_eq!(
            t.keys[0],
            vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(2.0, 0.0)]
        );
        assert_eq!(
            t.keys[1],
            vec![DVec2::new(0.0, 1.0), DVec2::new(2.0, 1.0), DVec2::new(4.0, 1.0)]
        );
    }

    #[test]
    fn closed_alignment_finds_the_rotation() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 1.5]];
        let a = poly(&sq, true);
        // Same shape, moved, listed from another start and backwards, different count.
        let mut pts: Vec<[f64; 2]> = sq.iter().map(|&[x, y]| [x + 5.0, y]).collect();
        pts.rotate_left(2);
        pts.reverse();
        let b = poly(&pts, true);
        let m = CurveMatch { samples: Some(0), ..CurveMatch::default() };
        let t = match_curve(0, &[&a, &b], &m).unwrap();
        for (p, q) in t.keys[0].iter().zip(&t.keys[1]) {
            assert!((*q - *p - DVec2::new(5.0, 0.0)).length() < 1e-9, "{p} {q}");
        }
    }

    #[test]
    fn pins_split_into_segments() {
        let a = poly(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]], false);
        let b = poly(&[[0.0, 0.0], [3.0, 0.0]], false);
        // Point 2 of the first key is pinned to the end of the second.
        let m = CurveMatch { pins: vec![vec![2, 1]], ..CurveMatch::default() };
        let t = match_curve(0, &[&a, &b], &m).unwrap();
        let p = t.pins[0];
        assert_eq!(t.keys[0][p], DVec2::new(2.0, 0.0));
        assert_eq!(t.keys[1][p], DVec2::new(3.0, 0.0));
    }
}

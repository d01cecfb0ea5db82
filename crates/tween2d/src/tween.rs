//! The in-betweener: per-point paths through many keys, and Reeves' moving point constraints.
//!
//! # Paths through the keys
//! After correspondence every curve is a list of `n` points per key. At a time `τ` between
//! keys `k` and `k + 1` (local parameter `u = (τ − tₖ)/(tₖ₊₁ − tₖ)`, eased by the optional
//! [`Ease`]) each point is a fixed combination of its positions in the surrounding keys:
//! linear (`(1 − u)Pₖ + uPₖ₊₁`, Figure 4.2), or cubic Hermite with cardinal tangents (arcs and
//! ease through several keys, Appendix B.5), or per-point centripetal/chordal Catmull-Rom. The
//! weights depend only on `τ`, so a frame costs a few multiply-adds per point.
//!
//! # Moving point constraints (Reeves 1981; Parent §4.1, Figs. 4.5–4.6)
//! A constrained point `c` follows its path `R(s)` during its span of keys, at the distance
//! `s(τ)` its speed channel gives. The constrained points (and, for open curves, the two ends,
//! which are interpolated like every other point — linearly by default, as the chapter says)
//! cut the curve into segments. Each segment between boundary points `a` and `b` is a patch
//! over `(u, τ)` whose `τ`-boundaries are the constraint paths and whose `u`-boundaries are the
//! key curves; the intermediate curve is the Coons Boolean sum of the interpolation across keys
//! `B_τ(u)` and the cubic-Hermite interpolation in `u` between the boundaries:
//!
//! ```text
//! C_τ(u) = B_τ(u) + h₀₀(u)·(A(τ) − B_τ(0)) + h₀₁(u)·(Z(τ) − B_τ(1))
//!        + h₁₀(u)·(A′(τ) − B′_τ(0)) + h₁₁(u)·(Z′(τ) − B′_τ(1))
//! h₀₀ = 2u³ − 3u² + 1,  h₀₁ = −2u³ + 3u²,  h₁₀ = u³ − 2u² + u,  h₁₁ = u³ − u²
//! ```
//!
//! `A(τ)`, `Z(τ)` are the boundary points (on their paths, or interpolated when free); the
//! boundary tangents `A′`, `Z′` are the key curves' tangents interpolated along the boundaries
//! with the same weights as the points, which equals `B′_τ`, so the tangent terms vanish and
//! the curve keeps its interpolated tangent at each constrained point. `u` is the normalized
//! arc length along the segment of `B_τ`. Hence: at a key `C_τ` is exactly the key curve; a
//! constrained point is exactly on its path at the distance its speed gives; with no
//! constraint `C_τ = B_τ`.
//!
//! Erratum of the chapter's wording: the figure calls the patch boundaries "C₁ and C₂q"; they
//! are the key curve segments at the span's first and last keys.

use curves::{ArcLengthTable, Channel, DistanceUnit, Ease, Path3};
use geom::{DVec2, DVec3};
use rayon::prelude::*;

use crate::error::TweenError;
use crate::keys::{Canvas, Keys, PathInterp, PathKind, Style};
use crate::matching::{Track, match_curve};

/// Arc-length accuracy of constraint paths (canvas units).
pub const PATH_ACCURACY: f64 = 1e-9;

/// One curve of an in-between frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameCurve {
    /// The points (polyline vertices, or Bezier control points when `bezier`).
    pub points: Vec<DVec2>,
    /// Whether it closes.
    pub closed: bool,
    /// Whether `points` are cubic Bezier control points (anchor, handle, handle, anchor, …).
    pub bezier: bool,
}

/// One frame of the in-betweened animation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// The output frame number.
    pub frame: f64,
    /// The key time it shows (after retiming).
    pub time: f64,
    /// The key it reproduces exactly, if it falls on one.
    pub key: Option<usize>,
    /// The curves, in key order.
    pub curves: Vec<FrameCurve>,
}

/// Distance along a constraint path against time.
#[derive(Clone, Debug)]
enum Speed {
    Channel {
        channel: Channel,
        unit: DistanceUnit,
    },
    /// Piecewise linear through (time, distance).
    Linear {
        times: Vec<f64>,
        dist: Vec<f64>,
    },
}

/// A constraint path: a curve with its arc-length table, or a single point (a point held
/// still: a path of one point, or of zero length).
#[derive(Clone, Debug)]
enum Route {
    Curve(ArcLengthTable),
    Fixed(DVec2),
}

impl Route {
    fn length(&self) -> f64 {
        match self {
            Route::Curve(t) => t.length(),
            Route::Fixed(_) => 0.0,
        }
    }

    fn point_at(&self, s: f64) -> DVec2 {
        match self {
            Route::Curve(t) => t.point_at(s).truncate(),
            Route::Fixed(p) => *p,
        }
    }

    fn project(&self, q: DVec2) -> f64 {
        match self {
            Route::Curve(t) => project(t, q),
            Route::Fixed(_) => 0.0,
        }
    }
}

#[derive(Clone, Debug)]
struct Moving {
    index: usize,
    from_time: f64,
    to_time: f64,
    route: Route,
    speed: Speed,
}

impl Moving {
    fn distance(&self, t: f64) -> f64 {
        let len = self.route.length();
        let d = match &self.speed {
            Speed::Channel { channel, unit } => {
                let v = channel.eval(t);
                match unit {
                    DistanceUnit::Length => v,
                    DistanceUnit::Fraction => v * len,
                }
            }
            Speed::Linear { times, dist } => {
                let i = (times.partition_point(|&x| x <= t).clamp(1, times.len() - 1)) - 1;
                let u = ((t - times[i]) / (times[i + 1] - times[i])).clamp(0.0, 1.0);
                dist[i] + u * (dist[i + 1] - dist[i])
            }
        };
        d.clamp(0.0, len)
    }

    fn point(&self, t: f64) -> DVec2 {
        self.route.point_at(self.distance(t))
    }
}

/// The largest coordinate a key point may have (drawing units).
pub const MAX_COORD: f64 = 1e7;

/// Prepared keys: correspondence done, constraints checked; evaluates any frame.
#[derive(Clone, Debug)]
pub struct Tween {
    canvas: Canvas,
    fps: f64,
    times: Vec<f64>,
    path: PathInterp,
    ease: Option<Ease>,
    timing: Option<Channel>,
    tracks: Vec<Track>,
    styles: Vec<Style>,
    moving: Vec<Moving>,
    /// Per track and key interval: the centroids at both keys and the Procrustes angle
    /// (for [`PathInterp::Rigid`]).
    frames: Vec<Vec<(DVec2, DVec2, f64)>>,
    /// Indices into `moving`, per track.
    by_track: Vec<Vec<usize>>,
}

fn path3(kind: PathKind, pts: &[DVec2]) -> Result<Path3, String> {
    let p3: Vec<DVec3> = pts.iter().map(|p| p.extend(0.0)).collect();
    let r = match kind {
        PathKind::Polyline => {
            if p3.len() < 2 {
                return Err(format!("the path needs at least 2 points, it has {}", p3.len()));
            }
            let segs = p3
                .windows(2)
                .map(|w| {
                    let d = w[1] - w[0];
                    [w[0], w[0] + d / 3.0, w[0] + 2.0 * d / 3.0, w[1]]
                })
                .collect();
            Path3::from_segments(segs, false)
        }
        PathKind::CatmullRom => Path3::catmull_rom(&p3, curves::CatmullRomKind::Centripetal, false),
        PathKind::Bezier => Path3::bezier(&p3),
    };
    r.map_err(|e| format!("path: {e}"))
}

/// The distance along `table` of the point nearest to `q`.
fn project(table: &ArcLengthTable, q: DVec2) -> f64 {
    let len = table.length();
    let n = 64 * table.path().segment_count().max(1);
    let d = |s: f64| (table.point_at(s).truncate() - q).length();
    let (mut best, mut best_d) = (0.0, f64::INFINITY);
    for i in 0..=n {
        let s = len * i as f64 / n as f64;
        let di = d(s);
        if di < best_d {
            best = s;
            best_d = di;
        }
    }
    let h = len / n as f64;
    let (mut lo, mut hi) = ((best - h).max(0.0), (best + h).min(len));
    for _ in 0..80 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if d(m1) < d(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    0.5 * (lo + hi)
}

impl Tween {
    /// Matches the curves and checks the constraints.
    pub fn new(keys: &Keys) -> Result<Tween, TweenError> {
        if keys.keys.is_empty() {
            return Err(TweenError::NoKeys);
        }
        if !(keys.fps > 0.0 && keys.fps.is_finite()) {
            return Err(TweenError::BadSetting {
                field: "fps",
                message: format!("must be positive, found {}", keys.fps),
            });
        }
        let c = &keys.canvas;
        if !(c.width > 0.0 && c.width.is_finite() && c.height > 0.0 && c.height.is_finite()) {
            return Err(TweenError::BadSetting {
                field: "canvas",
                message: format!(
                    "width and height must be positive, found {} × {}",
                    c.width, c.height
                ),
            });
        }
        // Coordinates far beyond any drawing make arc lengths and resampling counts explode
        // (a point at 1e216 hung the in-betweening: found by the `tween2d_keys` fuzz target).
        for (ki, k) in keys.keys.iter().enumerate() {
            for (ci, c) in k.curves.iter().enumerate() {
                if let Some(pi) = c
                    .shape
                    .points()
                    .iter()
                    .position(|p| !(p.x.abs() <= MAX_COORD && p.y.abs() <= MAX_COORD))
                {
                    return Err(TweenError::BadSetting {
                        field: "keys",
                        message: format!(
                            "key {ki} curve {ci} point {pi} is ({:e}, {:e}) — coordinates must \
                             lie within ±{MAX_COORD:e}",
                            c.shape.points()[pi].x,
                            c.shape.points()[pi].y
                        ),
                    });
                }
            }
        }
        let times: Vec<f64> = keys.keys.iter().map(|k| k.frame).collect();
        for i in 1..times.len() {
            if times[i].is_nan() || times[i] <= times[i - 1] {
                return Err(TweenError::KeysNotSorted {
                    index: i,
                    frame: times[i],
                    previous: times[i - 1],
                });
            }
        }
        let nc = keys.keys[0].curves.len();
        for (k, key) in keys.keys.iter().enumerate() {
            if key.curves.len() != nc {
                return Err(TweenError::CurveCount { key: k, expected: nc, got: key.curves.len() });
            }
        }
        if keys.matches.len() > nc {
            return Err(TweenError::UnknownCurve {
                field: "correspondence".into(),
                curve: keys.matches.len() - 1,
                count: nc,
            });
        }
        let tracks = (0..nc)
            .map(|i| {
                let drawn: Vec<_> = keys.keys.iter().map(|k| &k.curves[i]).collect();
                match_curve(i, &drawn, &keys.curve_match(i))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut moving = Vec::new();
        let mut by_track = vec![Vec::new(); nc];
        for (ci, con) in keys.constraints.iter().enumerate() {
            let bad = |message: String| TweenError::BadConstraint { constraint: ci, message };
            let track = tracks.get(con.curve).ok_or_else(|| {
                bad(format!("curve {} does not exist (the keys have {nc} curves)", con.curve))
            })?;
            let index = *track.pins.get(con.pin).ok_or_else(|| {
                bad(format!(
                    "pin {} does not exist (curve {} has {} pins; a constrained point must be \
                     pinned in every key)",
                    con.pin,
                    con.curve,
                    track.pins.len()
                ))
            })?;
            if con.to_key >= times.len() {
                return Err(bad(format!(
                    "key {} does not exist (there are {} keys)",
                    con.to_key,
                    times.len()
                )));
            }
            if con.to_key <= con.from_key {
                return Err(bad("the span must cover two or more keys".into()));
            }
            if track.bezier && index % 3 != 0 {
                return Err(bad("a constrained Bezier point must be an anchor".into()));
            }
            let route = if con.path.is_empty() {
                return Err(bad("the path has no points".into()));
            } else if con.path.iter().all(|&p| p == con.path[0]) {
                Route::Fixed(con.path[0])
            } else {
                let path = path3(con.path_kind, &con.path).map_err(bad)?;
                Route::Curve(
                    ArcLengthTable::new(&path, PATH_ACCURACY)
                        .map_err(|e| bad(format!("path: {e}")))?,
                )
            };
            let (t0, t1) = (times[con.from_key], times[con.to_key]);
            let speed = match &con.speed {
                Some(ch) => Speed::Channel { channel: ch.clone(), unit: con.unit },
                None => {
                    let mut ts = Vec::new();
                    let mut ds = Vec::new();
                    for (k, &tk) in times.iter().enumerate().take(con.to_key + 1).skip(con.from_key)
                    {
                        ts.push(tk);
                        ds.push(if k == con.from_key {
                            0.0
                        } else if k == con.to_key {
                            route.length()
                        } else {
                            route.project(track.keys[k][index])
                        });
                    }
                    if let Some(w) = ds.windows(2).position(|w| w[1] < w[0]) {
                        return Err(bad(format!(
                            "the point at key {} lies before its position at key {} along the \
                             path; give a \"speed\" channel for a path that goes back",
                            con.from_key + w + 1,
                            con.from_key + w
                        )));
                    }
                    Speed::Linear { times: ts, dist: ds }
                }
            };
            let m = Moving { index, from_time: t0, to_time: t1, route, speed };
            for &other in &by_track[con.curve] {
                let o: &Moving = &moving[other];
                if o.index == index && o.from_time < t1 && t0 < o.to_time {
                    return Err(bad(format!(
                        "its span overlaps another constraint on the same point (pin {})",
                        con.pin
                    )));
                }
            }
            let size = {
                let k = &track.keys[con.from_key];
                let (mut lo, mut hi) = (k[0], k[0]);
                for p in k {
                    lo = lo.min(*p);
                    hi = hi.max(*p);
                }
                (hi - lo).length()
            };
            let tol = con.tolerance.unwrap_or(1e-6 * (1.0 + size));
            for (k, &tk) in times.iter().enumerate().take(con.to_key + 1).skip(con.from_key) {
                let want = track.keys[k][index];
                let got = m.point(tk);
                let distance = (got - want).length();
                if distance.is_nan() || distance > tol {
                    return Err(TweenError::OffPath {
                        constraint: ci,
                        key: k,
                        frame: tk,
                        at_start: k == con.from_key,
                        distance,
                        tolerance: tol,
                        point: track.pin_inputs[con.pin][k],
                    });
                }
            }
            by_track[con.curve].push(moving.len());
            moving.push(m);
        }
        let frames = tracks
            .iter()
            .map(|tr| {
                tr.keys
                    .windows(2)
                    .map(|w| {
                        let n = w[0].len().max(1) as f64;
                        let ca = w[0].iter().copied().sum::<DVec2>() / n;
                        let cb = w[1].iter().copied().sum::<DVec2>() / n;
                        let (mut cross, mut dot) = (0.0, 0.0);
                        for (&p, &q) in w[0].iter().zip(&w[1]) {
                            let (a, b) = (p - ca, q - cb);
                            cross += a.perp_dot(b);
                            dot += a.dot(b);
                        }
                        let theta = if cross == 0.0 && dot == 0.0 { 0.0 } else { cross.atan2(dot) };
                        (ca, cb, theta)
                    })
                    .collect()
            })
            .collect();
        Ok(Tween {
            canvas: keys.canvas.clone(),
            frames,
            fps: keys.fps,
            times,
            path: keys.interpolation.path,
            ease: keys.interpolation.ease,
            timing: keys.interpolation.timing.clone(),
            styles: (0..nc).map(|i| keys.style(i)).collect(),
            tracks,
            moving,
            by_track,
        })
    }

    /// The canvas.
    pub fn canvas(&self) -> &Canvas {
        &self.canvas
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// The key times (frames).
    pub fn key_times(&self) -> &[f64] {
        &self.times
    }

    /// The matched curves (same point count in every key).
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The style of each curve.
    pub fn styles(&self) -> &[Style] {
        &self.styles
    }

    /// The first and last key frames.
    pub fn frame_range(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// The key time shown at output frame `frame` (the retiming channel, clamped to the keys).
    pub fn key_time(&self, frame: f64) -> f64 {
        let t = match &self.timing {
            Some(ch) => ch.eval(frame),
            None => frame,
        };
        let (a, b) = self.frame_range();
        if t.is_nan() { a } else { t.clamp(a, b) }
    }

    /// `count` output frames evenly spread from the first to the last key (both included).
    pub fn even_frames(&self, count: usize) -> Vec<f64> {
        let (a, b) = self.frame_range();
        match count {
            0 => Vec::new(),
            1 => vec![a],
            _ => {
                (0..count)
                    .map(|i| {
                        if i + 1 == count { b } else { a + (b - a) * i as f64 / (count - 1) as f64 }
                    })
                    .collect()
            }
        }
    }

    /// Key `k` as a frame (its curves exactly as matched), or `None` past the last key.
    pub fn key_frame(&self, k: usize) -> Option<Frame> {
        let time = *self.times.get(k)?;
        Some(Frame {
            frame: time,
            time,
            key: Some(k),
            curves: self
                .tracks
                .iter()
                .map(|t| FrameCurve {
                    points: t.keys[k].clone(),
                    closed: t.closed,
                    bezier: t.bezier,
                })
                .collect(),
        })
    }

    /// The frame at output frame `frame`.
    pub fn eval(&self, frame: f64) -> Frame {
        let mut f = Frame::default();
        self.eval_into(frame, &mut f);
        f
    }

    /// [`eval`](Self::eval) of many frames, in parallel (the same result for any thread count).
    pub fn eval_many(&self, frames: &[f64]) -> Vec<Frame> {
        frames.par_iter().map(|&f| self.eval(f)).collect()
    }

    /// Evaluates `frames` in parallel without keeping them: `visit(i, frame)` is called once
    /// per frame (from any thread, in any order) with frame `i` in a reused buffer. For
    /// long sequences of large drawings, where [`eval_many`](Self::eval_many) would hold every
    /// frame in memory.
    pub fn for_each_frame<F: Fn(usize, &Frame) + Sync>(&self, frames: &[f64], visit: F) {
        frames.par_iter().enumerate().for_each_init(Frame::default, |buf, (i, &f)| {
            self.eval_into(f, buf);
            visit(i, buf);
        });
    }

    /// Evaluates output frame `frame` into `out`, reusing its buffers.
    pub fn eval_into(&self, frame: f64, out: &mut Frame) {
        let t = self.key_time(frame);
        out.frame = frame;
        out.time = t;
        out.key = self.times.iter().position(|&k| k == t);
        out.curves.resize_with(self.tracks.len(), FrameCurve::default);
        let weights = self.weights(t);
        for (ti, (track, fc)) in self.tracks.iter().zip(out.curves.iter_mut()).enumerate() {
            fc.closed = track.closed;
            fc.bezier = track.bezier;
            fc.points.clear();
            if let Some(k) = out.key {
                fc.points.extend_from_slice(&track.keys[k]);
                continue;
            }
            self.base(ti, track, t, &weights, &mut fc.points);
            self.constrain(ti, track, t, &mut fc.points);
        }
    }

    /// Segment index and eased local parameter at key time `t` (not on a key).
    fn locate(&self, t: f64) -> (usize, f64) {
        let n = self.times.len();
        let k = (self.times.partition_point(|&x| x <= t).clamp(1, n - 1)) - 1;
        let u = ((t - self.times[k]) / (self.times[k + 1] - self.times[k])).clamp(0.0, 1.0);
        let u = match &self.ease {
            Some(e) if u > 0.0 && u < 1.0 => e.apply(u),
            _ => u,
        };
        (k, u)
    }

    /// The key weights at `t` for the linear and Hermite rules: `(key, weight)` pairs.
    fn weights(&self, t: f64) -> Vec<(usize, f64)> {
        let n = self.times.len();
        if n == 1 {
            return vec![(0, 1.0)];
        }
        let (k, u) = self.locate(t);
        match self.path {
            PathInterp::Linear | PathInterp::Rigid | PathInterp::CatmullRom { .. } => {
                vec![(k, 1.0 - u), (k + 1, u)]
            }
            PathInterp::Hermite { tension } => {
                let tm = &self.times;
                let dt = tm[k + 1] - tm[k];
                let (u2, u3) = (u * u, u * u * u);
                let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                let h10 = u3 - 2.0 * u2 + u;
                let h01 = -2.0 * u3 + 3.0 * u2;
                let h11 = u3 - u2;
                let mut w = vec![(k, h00), (k + 1, h01)];
                // M_k = a (P[kp] − P[km]) per unit u.
                let (km, kp) = (k.saturating_sub(1), k + 1);
                let a = dt * (1.0 - tension) / (tm[kp] - tm[km]);
                w.push((kp, a * h10));
                w.push((km, -a * h10));
                let (lm, lp) = (k, (k + 2).min(n - 1));
                let b = dt * (1.0 - tension) / (tm[lp] - tm[lm]);
                w.push((lp, b * h11));
                w.push((lm, -b * h11));
                // Merge equal keys so each key is read once.
                w.sort_by_key(|x| x.0);
                let mut merged: Vec<(usize, f64)> = Vec::with_capacity(4);
                for (i, x) in w {
                    match merged.last_mut() {
                        Some(last) if last.0 == i => last.1 += x,
                        _ => merged.push((i, x)),
                    }
                }
                merged
            }
        }
    }

    /// The interpolation across keys `B_τ` of every point of `track`.
    fn base(
        &self,
        ti: usize,
        track: &Track,
        t: f64,
        weights: &[(usize, f64)],
        out: &mut Vec<DVec2>,
    ) {
        let n = track.len();
        if self.path == PathInterp::Rigid && self.times.len() > 1 {
            let (k, u) = self.locate(t);
            let (ca, cb, theta) = self.frames[ti][k];
            let back = DVec2::from_angle(-theta);
            let turn = DVec2::from_angle(u * theta);
            let c = ca.lerp(cb, u);
            out.extend(track.keys[k].iter().zip(&track.keys[k + 1]).map(|(&p, &q)| {
                let a = p - ca;
                let b = back.rotate(q - cb);
                c + turn.rotate(a.lerp(b, u))
            }));
            return;
        }
        if let PathInterp::CatmullRom { kind } = self.path
            && self.times.len() > 1
        {
            let (k, u) = self.locate(t);
            let last = self.times.len() - 1;
            let p1 = &track.keys[k];
            let p2 = &track.keys[k + 1];
            out.extend((0..n).map(|i| {
                let p0 = if k > 0 { track.keys[k - 1][i] } else { 2.0 * p1[i] - p2[i] };
                let p3 = if k + 1 < last { track.keys[k + 2][i] } else { 2.0 * p2[i] - p1[i] };
                curves::catmull_rom(p0, p1[i], p2[i], p3, kind, u)
            }));
            return;
        }
        match weights {
            [(a, wa), (b, wb)] => {
                let (pa, pb) = (&track.keys[*a], &track.keys[*b]);
                out.extend(pa.iter().zip(pb).map(|(&x, &y)| x * *wa + y * *wb));
            }
            _ => {
                out.resize(n, DVec2::ZERO);
                for &(k, w) in weights {
                    for (o, &p) in out.iter_mut().zip(&track.keys[k]) {
                        *o += p * w;
                    }
                }
            }
        }
    }

    /// Applies the active moving point constraints of track `ti` at key time `t`.
    fn constrain(&self, ti: usize, track: &Track, t: f64, pts: &mut [DVec2]) {
        let n = pts.len();
        // (index, displacement, exact position) of every boundary.
        let mut bounds: Vec<(usize, DVec2, Option<DVec2>)> = self.by_track[ti]
            .iter()
            .map(|&m| &self.moving[m])
            .filter(|m| m.from_time < t && t < m.to_time)
            .map(|m| {
                let p = m.point(t);
                (m.index, p - pts[m.index], Some(p))
            })
            .collect();
        if bounds.is_empty() {
            return;
        }
        bounds.sort_by_key(|b| b.0);
        if !track.closed {
            if bounds[0].0 != 0 {
                bounds.insert(0, (0, DVec2::ZERO, None));
            }
            if bounds[bounds.len() - 1].0 != n - 1 {
                bounds.push((n - 1, DVec2::ZERO, None));
            }
        }
        let spans = if track.closed { bounds.len() } else { bounds.len() - 1 };
        let mut cum: Vec<f64> = Vec::with_capacity(n + 1);
        for s in 0..spans {
            let (a, da, _) = bounds[s];
            let (b, db, _) = bounds[(s + 1) % bounds.len()];
            // Indices a..=b as contiguous ranges, wrapping for closed curves (b ≤ a wraps;
            // one bound: a full loop back to a).
            let ranges = if b > a { [(a, b + 1), (0, 0)] } else { [(a, n), (0, b + 1)] };
            cum.clear();
            let mut acc = 0.0;
            let mut prev = pts[a];
            for &(lo, hi) in &ranges {
                for p in &pts[lo..hi] {
                    acc += (*p - prev).length();
                    prev = *p;
                    cum.push(acc);
                }
            }
            let len = cum.len() - 1;
            let total = acc;
            let mut j = 0;
            for &(lo, hi) in &ranges {
                for p in &mut pts[lo..hi] {
                    if j > 0 && j < len {
                        let u = if total > 0.0 { cum[j] / total } else { j as f64 / len as f64 };
                        let (u2, u3) = (u * u, u * u * u);
                        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                        let h01 = -2.0 * u3 + 3.0 * u2;
                        *p += da * h00 + db * h01;
                    }
                    j += 1;
                }
            }
        }
        for (i, _, exact) in bounds {
            if let Some(p) = exact {
                pts[i] = p;
            }
        }
    }
}

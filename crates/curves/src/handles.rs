//! Handle recalculation: Blender 4.2's `BKE_fcurve_handles_recalc` (classic per-key rule,
//! auto-clamping, vector and aligned handles, flat end keys, cycle-aware neighbours, and the
//! continuous-acceleration tridiagonal solve with limits), preceded by the per-key tangent
//! rules Blender lacks (Maya, Kochanek–Bartels, Fritsch–Carlson).
//!
//! The formulas are those of research/curves.md §C.1, verified against bpy by the anchor
//! model `blender_model.py` (which this file follows step by step).

use geom::DVec2;

use crate::channel::AutoSmoothing;
use crate::kernels;
use crate::key::{HandleType, Key};

/// What the recalculation needs to know about the channel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RecalcContext {
    pub(crate) smoothing: AutoSmoothing,
    /// Pre-extrapolation is constant (flat first key when fully auto).
    pub(crate) flat_start: bool,
    /// Post-extrapolation is constant (flat last key when fully auto).
    pub(crate) flat_end: bool,
    /// The curve repeats (cycle-aware auto handles).
    pub(crate) cyclic: bool,
    /// Maya non-weighted tangents: move every handle to ⅓ of its interval, keeping its slope.
    pub(crate) hermite: bool,
}

/// Blender's handle type as seen by its passes: our rule types are fixed by then (free).
fn bt(h: HandleType) -> HandleType {
    if h.is_rule() { HandleType::Free } else { h }
}

fn both_auto(k: &Key) -> bool {
    bt(k.handle_left_type).is_auto() && bt(k.handle_right_type).is_auto()
}

fn shifted(k: &Key, dx: f64, dy: f64) -> Key {
    let d = DVec2::new(dx, dy);
    Key {
        time: k.time + dx,
        value: k.value + dy,
        handle_left: k.handle_left + d,
        handle_right: k.handle_right + d,
        ..*k
    }
}

/// Recalculates the handles of `keys` (sorted by time) in place.
pub(crate) fn recalc(keys: &mut [Key], ctx: &RecalcContext) {
    let n = keys.len();
    if n == 0 {
        return;
    }
    rule_pass(keys);
    if n < 2 {
        return;
    }
    let mut locked = vec![false; n];
    let cyclic = ctx.cyclic && both_auto(&keys[0]) && both_auto(&keys[n - 1]);
    for i in 0..n {
        {
            let k = &mut keys[i];
            k.handle_left.x = k.handle_left.x.min(k.time);
            k.handle_right.x = k.handle_right.x.max(k.time);
        }
        let prev = if i > 0 {
            Some(keys[i - 1])
        } else if cyclic {
            Some(shifted(
                &keys[n - 2],
                keys[0].time - keys[n - 1].time,
                keys[0].value - keys[n - 1].value,
            ))
        } else {
            None
        };
        let next = if i + 1 < n {
            Some(keys[i + 1])
        } else if cyclic {
            Some(shifted(
                &keys[1],
                keys[n - 1].time - keys[0].time,
                keys[n - 1].value - keys[0].value,
            ))
        } else {
            None
        };
        classic(&mut keys[i], &mut locked[i], prev.as_ref(), next.as_ref(), ctx.smoothing);
        let end_flat = (i == 0 && ctx.flat_start) || (i == n - 1 && ctx.flat_end);
        if both_auto(&keys[i]) && !cyclic && (i == 0 || i == n - 1) && end_flat {
            let k = &mut keys[i];
            k.handle_left.y = k.value;
            k.handle_right.y = k.value;
            locked[i] = true;
        }
    }
    if cyclic && (locked[0] || locked[n - 1]) {
        for i in [0, n - 1] {
            let k = &mut keys[i];
            k.handle_left.y = k.value;
            k.handle_right.y = k.value;
            locked[i] = true;
        }
    }
    if ctx.smoothing == AutoSmoothing::ContAccel {
        smooth_all(keys, &locked, cyclic);
    }
    if ctx.hermite {
        to_thirds(keys);
    }
}

/// Moves every handle to ⅓ of its interval (the outer handles of the end keys to ⅓ of the
/// inner interval), keeping its slope: Maya's non-weighted (Hermite) tangents.
fn to_thirds(keys: &mut [Key]) {
    let n = keys.len();
    for i in 0..n {
        let left_w =
            if i > 0 { keys[i].time - keys[i - 1].time } else { keys[1].time - keys[0].time } / 3.0;
        let right_w = if i + 1 < n {
            keys[i + 1].time - keys[i].time
        } else {
            keys[n - 1].time - keys[n - 2].time
        } / 3.0;
        let k = &mut keys[i];
        let (ls, rs) = (k.left_slope(), k.right_slope());
        k.handle_left = DVec2::new(k.time - left_w, k.value - ls * left_w);
        k.handle_right = DVec2::new(k.time + right_w, k.value + rs * right_w);
    }
}

/// The per-key tangent rules (Maya, TCB, monotone): sets slopes with handles at ⅓ of the
/// adjacent intervals.
fn rule_pass(keys: &mut [Key]) {
    let n = keys.len();
    if !keys.iter().any(|k| k.handle_left_type.is_rule() || k.handle_right_type.is_rule()) {
        return;
    }
    let mono = if keys.iter().any(|k| {
        k.handle_left_type == HandleType::Monotone || k.handle_right_type == HandleType::Monotone
    }) {
        let xs: Vec<f64> = keys.iter().map(|k| k.time).collect();
        let ys: Vec<f64> = keys.iter().map(|k| k.value).collect();
        kernels::monotone_tangents(&xs, &ys)
    } else {
        Vec::new()
    };
    for i in 0..n {
        let k = keys[i];
        let prev = (i > 0).then(|| keys[i - 1]);
        let next = (i + 1 < n).then(|| keys[i + 1]);
        let din = prev.map(|p| k.time - p.time);
        let dout = next.map(|q| q.time - k.time);
        let sec_in = prev.map(|p| (k.value - p.value) / (k.time - p.time));
        let sec_out = next.map(|q| (q.value - k.value) / (q.time - k.time));
        let spline = match (prev, next) {
            (Some(p), Some(q)) => (q.value - p.value) / (q.time - p.time),
            _ => sec_in.or(sec_out).unwrap_or(0.0),
        };
        let interior = prev.is_some() && next.is_some();
        let extremum = match (prev, next) {
            (Some(p), Some(q)) => (p.value - k.value) * (q.value - k.value) >= 0.0,
            _ => false,
        };
        let slopes = |ty: HandleType| -> Option<(f64, f64)> {
            let s = match ty {
                HandleType::Spline => spline,
                HandleType::Clamped => {
                    let close =
                        |o: Option<Key>| o.is_some_and(|o| (o.value - k.value).abs() <= 0.05);
                    if close(prev) || close(next) { 0.0 } else { spline }
                }
                HandleType::Plateau => {
                    if !interior || extremum {
                        0.0
                    } else {
                        let (p, q) = (prev.unwrap_or(k), next.unwrap_or(k));
                        let yl = k.value - spline * (k.time - p.time) / 3.0;
                        let yr = k.value + spline * (q.time - k.time) / 3.0;
                        let passes = |y: f64, nb: f64| (y - nb) * (k.value - nb) < 0.0;
                        if passes(yl, p.value) || passes(yr, q.value) { 0.0 } else { spline }
                    }
                }
                HandleType::Flat => 0.0,
                HandleType::MayaAuto => match (sec_in, sec_out) {
                    (Some(a), Some(b)) => {
                        let (a3, b3) = (3.0 * a, 3.0 * b);
                        if spline * a3 <= 0.0 || spline * b3 <= 0.0 {
                            0.0
                        } else {
                            spline.signum() * spline.abs().min(a3.abs()).min(b3.abs())
                        }
                    }
                    _ => 0.0,
                },
                HandleType::Monotone => mono[i],
                HandleType::Tcb => return Some(tcb_slopes(&k, prev, next)),
                _ => return None,
            };
            Some((s, s))
        };
        let wl = din.or(dout).unwrap_or(3.0) / 3.0;
        let wr = dout.or(din).unwrap_or(3.0) / 3.0;
        let key = &mut keys[i];
        if let Some((s, _)) = slopes(key.handle_left_type) {
            key.handle_left = DVec2::new(key.time - wl, key.value - s * wl);
        }
        if let Some((_, s)) = slopes(key.handle_right_type) {
            key.handle_right = DVec2::new(key.time + wr, key.value + s * wr);
        }
    }
}

/// Kochanek–Bartels slopes `(incoming, outgoing)` per frame with the non-uniform timing
/// adjustment; end keys use the chord to their neighbour scaled by `1 − tension`.
fn tcb_slopes(k: &Key, prev: Option<Key>, next: Option<Key>) -> (f64, f64) {
    let tcb = k.tcb;
    match (prev, next) {
        (Some(p), Some(q)) => {
            let (din, dout) = (k.time - p.time, q.time - k.time);
            let (ts, td) = kernels::tcb_tangents(
                p.value,
                k.value,
                q.value,
                tcb.tension,
                tcb.continuity,
                tcb.bias,
            );
            (2.0 * ts / (din + dout), 2.0 * td / (din + dout))
        }
        (Some(p), None) => {
            let s = (1.0 - tcb.tension) * (k.value - p.value) / (k.time - p.time);
            (s, s)
        }
        (None, Some(q)) => {
            let s = (1.0 - tcb.tension) * (q.value - k.value) / (q.time - k.time);
            (s, s)
        }
        (None, None) => (0.0, 0.0),
    }
}

/// Blender's first pass for one key (`BKE_nurb_handle_calc_ex`, F-Curve flavour).
fn classic(
    k: &mut Key,
    locked: &mut bool,
    prev: Option<&Key>,
    next: Option<&Key>,
    smoothing: AutoSmoothing,
) {
    let (tl, tr) = (bt(k.handle_left_type), bt(k.handle_right_type));
    if tl == HandleType::Free && tr == HandleType::Free {
        return;
    }
    let p2 = k.point();
    let (p1, p3) = match (prev, next) {
        (Some(a), Some(c)) => (a.point(), c.point()),
        (None, Some(c)) => (2.0 * p2 - c.point(), c.point()),
        (Some(a), None) => (a.point(), 2.0 * p2 - a.point()),
        (None, None) => (p2 - DVec2::X, p2 + DVec2::X),
    };
    let da = p2 - p1;
    let db = p3 - p2;
    let mut la = if da.x == 0.0 { 1.0 } else { da.x };
    let mut lb = if db.x == 0.0 { 1.0 } else { db.x };
    if tl.is_auto() || tr.is_auto() {
        let tv = db / lb + da / la;
        let len = if smoothing == AutoSmoothing::None { tv.x * 2.5614 } else { 6.0 };
        if len != 0.0 {
            let (mut left_v, mut right_v) = (false, false);
            if smoothing == AutoSmoothing::None {
                la = la.min(5.0 * lb);
                lb = lb.min(5.0 * la);
            }
            let interior = prev.is_some() && next.is_some();
            if tl.is_auto() {
                let f = la / len;
                k.handle_left = p2 - tv * f;
                if tl == HandleType::AutoClamped && interior {
                    let (pv, nv) = (prev.map_or(0.0, |p| p.value), next.map_or(0.0, |q| q.value));
                    let (yd1, yd2) = (pv - k.value, nv - k.value);
                    if (yd1 <= 0.0 && yd2 <= 0.0) || (yd1 >= 0.0 && yd2 >= 0.0) {
                        k.handle_left.y = k.value;
                        *locked = true;
                    } else if yd1 <= 0.0 {
                        if pv > k.handle_left.y {
                            k.handle_left.y = pv;
                            left_v = true;
                        }
                    } else if pv < k.handle_left.y {
                        k.handle_left.y = pv;
                        left_v = true;
                    }
                }
            }
            if tr.is_auto() {
                let f = lb / len;
                k.handle_right = p2 + tv * f;
                if tr == HandleType::AutoClamped && interior {
                    let (pv, nv) = (prev.map_or(0.0, |p| p.value), next.map_or(0.0, |q| q.value));
                    let (yd1, yd2) = (pv - k.value, nv - k.value);
                    if (yd1 <= 0.0 && yd2 <= 0.0) || (yd1 >= 0.0 && yd2 >= 0.0) {
                        k.handle_right.y = k.value;
                        *locked = true;
                    } else if yd1 <= 0.0 {
                        if nv < k.handle_right.y {
                            k.handle_right.y = nv;
                            right_v = true;
                        }
                    } else if nv > k.handle_right.y {
                        k.handle_right.y = nv;
                        right_v = true;
                    }
                }
            }
            if left_v || right_v {
                let h1x = k.handle_left.x - k.time;
                let h2x = k.time - k.handle_right.x;
                if left_v {
                    k.handle_right.y = k.value + (k.value - k.handle_left.y) / h1x * h2x;
                } else {
                    k.handle_left.y = k.value + (k.value - k.handle_right.y) / h2x * h1x;
                }
            }
        }
    }
    if tl == HandleType::Vector {
        k.handle_left = p2 - da / 3.0;
    }
    if tr == HandleType::Vector {
        k.handle_right = p2 + db / 3.0;
    }
    if tl == HandleType::Free || tr == HandleType::Free {
        return;
    }
    if tl != HandleType::Aligned && tr != HandleType::Aligned {
        return;
    }
    // ALIGNED (nothing selected): the left handle turns away from the right one keeping its
    // Euclidean length in (frame, value) units, then the right one away from the new left.
    let la2 = nonzero((k.handle_left - p2).length());
    let lb2 = nonzero((k.handle_right - p2).length());
    if tl == HandleType::Aligned && lb2 > 1e-5 {
        let r = la2 / lb2;
        k.handle_left = p2 + (p2 - k.handle_right) * r;
    }
    if tr == HandleType::Aligned && la2 > 1e-5 {
        let r = lb2 / la2;
        k.handle_right = p2 + (p2 - k.handle_left) * r;
    }
}

fn nonzero(v: f64) -> f64 {
    if v == 0.0 { 1.0 } else { v }
}

/// Reusable buffers of the continuous-acceleration solve: one set serves every run of a
/// channel, so a channel with thousands of short runs (auto-clamped extremes split it) does
/// not allocate per run or per solver round.
#[derive(Default)]
struct Scratch {
    /// The nine per-key arrays of [`smooth_run`].
    run: Vec<f64>,
    /// The working system of [`solve_with_limits`] (a, b, c, d with locked rows replaced).
    sys: Vec<f64>,
    /// Solution of the current round.
    h: Vec<f64>,
    /// Thomas sweep coefficients and the Sherman–Morrison correction vectors.
    tri: Vec<f64>,
    locked: Vec<bool>,
    unlocks: Vec<u8>,
}

/// Thomas algorithm into `x`, with `cp` as scratch; `a[0]` and `c[n−1]` are ignored. `b[0]`
/// and `b[n−1]` may be overridden by `b0` and `bn` (the Sherman–Morrison modification),
/// which saves copying `b`.
fn tridiagonal(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    d: &[f64],
    (b0, bn): (f64, f64),
    cp: &mut [f64],
    x: &mut [f64],
) {
    let n = b.len();
    let bi = |i: usize| {
        if i == 0 {
            b0
        } else if i == n - 1 {
            bn
        } else {
            b[i]
        }
    };
    let cn = |i: usize| if i < n - 1 { c[i] } else { 0.0 };
    let m0 = bi(0);
    cp[0] = cn(0) / m0;
    x[0] = d[0] / m0;
    for i in 1..n {
        let m = bi(i) - a[i] * cp[i - 1];
        cp[i] = cn(i) / m;
        x[i] = (d[i] - a[i] * x[i - 1]) / m;
    }
    for i in (0..n - 1).rev() {
        x[i] -= cp[i] * x[i + 1];
    }
}

/// Periodic tridiagonal system (`a[0]` couples to `x[n−1]`, `c[n−1]` to `x[0]`) by
/// Sherman–Morrison, into `x`. `tri` is scratch.
fn cyclic_tridiagonal(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    d: &[f64],
    tri: &mut Vec<f64>,
    x: &mut [f64],
) {
    let n = b.len();
    if n == 1 {
        x[0] = d[0] / (a[0] + b[0] + c[0]);
        return;
    }
    tri.clear();
    tri.resize(3 * n, 0.0);
    let (cp, rest) = tri.split_at_mut(n);
    let (u, z) = rest.split_at_mut(n);
    if a[0] == 0.0 && c[n - 1] == 0.0 {
        tridiagonal(a, b, c, d, (b[0], b[n - 1]), cp, x);
        return;
    }
    let gamma = if b[0] != 0.0 { -b[0] } else { 1.0 };
    let ends = (b[0] - gamma, b[n - 1] - a[0] * c[n - 1] / gamma);
    // `a[0]` and `c[n−1]` are ignored by the Thomas sweep: the reduced system is (a, b', c).
    tridiagonal(a, b, c, d, ends, cp, x);
    u[0] = gamma;
    u[n - 1] = c[n - 1];
    tridiagonal(a, b, c, u, ends, cp, z);
    let fact = (x[0] + a[0] * x[n - 1] / gamma) / (1.0 + z[0] + a[0] * z[n - 1] / gamma);
    for i in 0..n {
        x[i] -= fact * z[i];
    }
}

/// Solve, then pin handles that overshoot their clamp range and release pinned ones whose
/// equation pulls them back inside (at most two releases per unknown), until stable. The
/// solution is left in `s.h`.
fn solve_with_limits(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    d: &[f64],
    hmin: &[f64],
    hmax: &[f64],
    s: &mut Scratch,
) {
    let n = b.len();
    s.h.clear();
    s.h.resize(n, 0.0);
    let unbounded = (0..n).all(|i| hmin[i] == f64::NEG_INFINITY && hmax[i] == f64::INFINITY);
    if unbounded {
        // No limits (plain auto handles): one solve, and nothing can overshoot unless the
        // solve gave NaN, which the general path handles as before.
        cyclic_tridiagonal(a, b, c, d, &mut s.tri, &mut s.h);
        if !s.h.iter().any(|v| v.is_nan()) {
            return;
        }
    }
    s.sys.clear();
    s.sys.extend_from_slice(a);
    s.sys.extend_from_slice(b);
    s.sys.extend_from_slice(c);
    s.sys.extend_from_slice(d);
    let (a1, rest) = s.sys.split_at_mut(n);
    let (b1, rest) = rest.split_at_mut(n);
    let (c1, d1) = rest.split_at_mut(n);
    s.locked.clear();
    s.locked.resize(n, false);
    s.unlocks.clear();
    s.unlocks.resize(n, 0);
    let (locked, unlocks, h) = (&mut s.locked, &mut s.unlocks, &mut s.h);
    // Each round either locks or unlocks; unlocks are bounded, so this terminates. The cap is
    // a guard against NaN input only.
    for _ in 0..(4 * n + 16) {
        cyclic_tridiagonal(a1, b1, c1, d1, &mut s.tri, h);
        let mut overshoot = false;
        let mut unlocked = false;
        let mut all_dirs = false;
        let mut locked_any = false;
        loop {
            for i in 0..n {
                if hmin[i] <= h[i] && h[i] <= hmax[i] {
                    continue;
                }
                overshoot = true;
                let target = if h[i] > hmax[i] { hmax[i] } else { hmin[i] };
                if target != 0.0 || all_dirs {
                    locked[i] = true;
                    a1[i] = 0.0;
                    b1[i] = 1.0;
                    c1[i] = 0.0;
                    d1[i] = target;
                    locked_any = true;
                }
            }
            all_dirs = true;
            if !overshoot || locked_any {
                break;
            }
        }
        if !locked_any {
            for i in 0..n {
                if !locked[i] || unlocks[i] >= 2 {
                    continue;
                }
                let state = a[i] * h[(i + n - 1) % n] + b[i] * h[i] + c[i] * h[(i + 1) % n] - d[i];
                let relax = -state * b[i];
                if (relax > 0.0 && h[i] < hmax[i]) || (relax < 0.0 && h[i] > hmin[i]) {
                    a1[i] = a[i];
                    b1[i] = b[i];
                    c1[i] = c[i];
                    d1[i] = d[i];
                    locked[i] = false;
                    unlocks[i] += 1;
                    unlocked = true;
                }
            }
        }
        if !(overshoot || unlocked) {
            return;
        }
    }
    cyclic_tridiagonal(a1, b1, c1, d1, &mut s.tri, h);
}

fn free_auto(k: &Key, locked: bool) -> bool {
    both_auto(k) && !locked
}

fn clamp_range(hmax: &mut [f64], hmin: &mut [f64], i: usize, dy: f64, clamped: bool) {
    if !clamped {
        return;
    }
    if dy > 0.0 {
        hmax[i] = hmax[i].min(dy);
        hmin[i] = 0.0;
    } else if dy < 0.0 {
        hmax[i] = 0.0;
        hmin[i] = hmin[i].max(dy);
    } else {
        hmax[i] = 0.0;
        hmin[i] = 0.0;
    }
}

fn output_handle(k: &mut Key, right: bool, dy: f64, endpoint: bool) {
    let (own, other) = if right {
        (bt(k.handle_right_type), bt(k.handle_left_type))
    } else {
        (bt(k.handle_left_type), bt(k.handle_right_type))
    };
    let av = |t: HandleType| t.is_auto() || t == HandleType::Vector;
    if !av(own) {
        return;
    }
    let p = k.point();
    let h = if right { &mut k.handle_right } else { &mut k.handle_left };
    h.y = k.value + dy;
    let h = *h;
    let o = if right { &mut k.handle_left } else { &mut k.handle_right };
    if other == HandleType::Aligned {
        let hl = (*o - p).length();
        let hl2 = (h - p).length();
        *o = p + (p - h) * (hl / hl2);
    } else if endpoint && av(other) {
        *o = 2.0 * p - h;
    }
}

/// Continuous-acceleration solve over `count` keys from `start` (wrapping if cyclic). The
/// unknown `h[i]` is the height of key i's right handle above the key (its time offset is a
/// third of the next interval); the left handle's height is `−h[i]/l[i]`.
fn smooth_run(
    keys: &mut [Key],
    locked: &[bool],
    start: usize,
    count: usize,
    cycle: bool,
    scratch: &mut Scratch,
) {
    let total = keys.len();
    if count < 2 {
        return;
    }
    let full = start == 0 && count == total && cycle;
    let first_i = start;
    let last_i = if start + count > total { start + count - total } else { start + count - 1 };
    let solve_end = |i: usize, ht: HandleType, end: bool| {
        ht == HandleType::Vector || (end && ht.is_auto() && !locked[i])
    };
    let mut s_first = solve_end(first_i, bt(keys[first_i].handle_right_type), start == 0);
    let mut s_last = solve_end(last_i, bt(keys[last_i].handle_left_type), start + count == total);
    if count == 2 && !full && s_first == s_last {
        return;
    }
    // One buffer for the nine per-key arrays, reused across runs.
    let mut buf = std::mem::take(&mut scratch.run);
    buf.clear();
    buf.resize(9 * count, 0.0);
    let (dx, rest) = buf.split_at_mut(count);
    let (dy, rest) = rest.split_at_mut(count);
    let (l, rest) = rest.split_at_mut(count);
    let (hmax, rest) = rest.split_at_mut(count);
    let (hmin, rest) = rest.split_at_mut(count);
    let (a, rest) = rest.split_at_mut(count);
    let (b, rest) = rest.split_at_mut(count);
    let (c, d) = rest.split_at_mut(count);
    dx.fill(f64::NAN);
    dy.fill(f64::NAN);
    let mut j = start + 1;
    for i in 1..count {
        dx[i] = keys[j].time - keys[j - 1].time;
        dy[i] = keys[j].value - keys[j - 1].value;
        if cycle && j == total - 1 {
            j = 0;
        }
        j += 1;
    }
    l.fill(1.0);
    if full {
        dx[0] = dx[count - 1];
        dy[0] = dy[count - 1];
        l[0] = dx[1] / dx[0];
        l[count - 1] = l[0];
    }
    for i in 1..count - 1 {
        l[i] = dx[i + 1] / dx[i];
    }
    hmax.fill(f64::INFINITY);
    hmin.fill(f64::NEG_INFINITY);
    let clamped = |k: &Key| {
        bt(k.handle_left_type) == HandleType::AutoClamped
            || bt(k.handle_right_type) == HandleType::AutoClamped
    };
    let mut cl_cur = clamped(&keys[first_i]);
    let mut j = start + 1;
    for i in 1..count {
        let cl_prev = cl_cur;
        cl_cur = clamped(&keys[j]);
        if cycle && j == total - 1 {
            j = 0;
            cl_cur = cl_cur || clamped(&keys[j]);
        }
        clamp_range(hmax, hmin, i - 1, dy[i], cl_prev);
        clamp_range(hmax, hmin, i, dy[i] * l[i], cl_cur);
        j += 1;
    }
    let continuous = |i: usize, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]| {
        a[i] = l[i] * l[i];
        b[i] = 2.0 * (l[i] + 1.0);
        c[i] = if i + 1 < count { 1.0 / l[i + 1] } else { 1.0 / l[0] };
        d[i] = dy[i] * l[i] * l[i] + if i + 1 < count { dy[i + 1] } else { dy[1] };
    };
    let mut first_adj = 0.0;
    let mut last_adj = 0.0;
    let mut n_solve = count;
    if full {
        n_solve = count - 1;
        hmin[0] = hmin[0].max(hmin[n_solve]);
        hmax[0] = hmax[0].min(hmax[n_solve]);
        s_first = true;
        s_last = true;
        continuous(0, a, b, c, d);
    } else {
        let handle_adj = |hx: f64, hy: f64, dxx: f64| {
            let fac = dxx / (hx + dxx / 3.0);
            let (hx, hy) = if fac < 1.0 { (hx * fac, hy * fac) } else { (hx, hy) };
            (hy, 1.0 - 3.0 * hx / dxx)
        };
        let fk = keys[first_i];
        if !s_first {
            let (hy, adj) =
                handle_adj(fk.handle_right.x - fk.time, fk.handle_right.y - fk.value, dx[1]);
            first_adj = adj;
            (a[0], b[0], c[0], d[0]) = (0.0, 1.0, 0.0, hy);
        } else {
            (a[0], b[0], c[0], d[0]) = (0.0, 2.0, 1.0 / l[1], dy[1]);
        }
        let lk = keys[last_i];
        let i = count - 1;
        if !s_last {
            let (hy, adj) =
                handle_adj(lk.time - lk.handle_left.x, lk.value - lk.handle_left.y, dx[i]);
            last_adj = adj;
            (a[i], b[i], c[i], d[i]) = (0.0, 1.0, 0.0, hy);
        } else {
            (a[i], b[i], c[i], d[i]) = (l[i] * l[i], 2.0 * l[i], 0.0, dy[i] * l[i] * l[i]);
        }
    }
    for i in 1..count - 1 {
        continuous(i, a, b, c, d);
    }
    if !full {
        if count > 2 || s_last {
            b[1] += l[1] * first_adj;
        }
        if count > 2 || s_first {
            b[count - 2] += last_adj;
        }
    }
    if full {
        a[0] = l[0] * l[0];
        solve_with_limits(
            &a[..n_solve],
            &b[..n_solve],
            &c[..n_solve],
            &d[..n_solve],
            &hmin[..n_solve],
            &hmax[..n_solve],
            scratch,
        );
        let h0 = scratch.h[0];
        scratch.h.push(h0);
    } else {
        solve_with_limits(a, b, c, d, hmin, hmax, scratch);
    }
    let h = &scratch.h;
    let mut j = start + 1;
    for i in 1..count - 1 {
        let end = j == total - 1;
        output_handle(&mut keys[j], false, -h[i] / l[i], end);
        if end {
            j = 0;
        }
        output_handle(&mut keys[j], true, h[i], end);
        j += 1;
    }
    if s_first {
        output_handle(&mut keys[first_i], true, h[0], start == 0);
    }
    if s_last {
        output_handle(
            &mut keys[last_i],
            false,
            -h[count - 1] / l[count - 1],
            start + count == total,
        );
    }
    scratch.run = buf;
}

fn smooth_all(keys: &mut [Key], locked: &[bool], cycle: bool) {
    let total = keys.len();
    let mut scratch = Scratch::default();
    let cycle =
        cycle && free_auto(&keys[0], locked[0]) && free_auto(&keys[total - 1], locked[total - 1]);
    let mut base = 0;
    if cycle {
        for i in 1..total - 1 {
            if !free_auto(&keys[i], locked[i]) {
                base = i;
                break;
            }
        }
        if base == 0 {
            smooth_run(keys, locked, 0, total, cycle, &mut scratch);
            return;
        }
    }
    let mut start = base;
    let mut count = 1;
    let mut j = start + 1;
    for _ in 1..total {
        if j == total - 1 && cycle {
            j = 0;
        }
        if !free_auto(&keys[j], locked[j]) {
            smooth_run(keys, locked, start, count + 1, cycle, &mut scratch);
            start = j;
            count = 1;
        } else {
            count += 1;
        }
        j += 1;
    }
    if count > 1 {
        smooth_run(keys, locked, start, count, cycle, &mut scratch);
    }
}

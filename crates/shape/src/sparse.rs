//! A small symmetric sparse matrix (CSR) and a deterministic Jacobi-preconditioned conjugate
//! gradient solver for three right-hand sides at once (x, y, z coordinates).

use geom::DVec3;

/// Tutte's barycentric map: every vertex not `fixed` becomes the average of its neighbours
/// (`neighbors(v)`), solved by conjugate gradients and polished by 20 Gauss–Seidel sweeps of
/// exact averages in a fixed order (deterministic). `pos` holds the fixed positions on entry.
pub(crate) fn tutte_average<'a>(
    pos: &mut [DVec3],
    fixed: &[bool],
    neighbors: impl Fn(usize) -> &'a [u32],
) {
    // Unit weights: every product and sum below is then exactly the unweighted one.
    tutte_weighted(pos, fixed, neighbors, |_, _| 1.0, false, 1e-16, 20);
}

/// Solves `pos_v = Σ_k w(v, k) pos_{n_k} / Σ_k w(v, k)` (`n_k = neighbors(v)[k]`, symmetric
/// positive weights) for the vertices not `fixed`: conjugate gradients to relative residual
/// `tol`, from the current positions (`from_pos`) or from zero, then `sweeps` weighted
/// Gauss–Seidel sweeps in a fixed order (deterministic).
pub(crate) fn tutte_weighted<'a>(
    pos: &mut [DVec3],
    fixed: &[bool],
    neighbors: impl Fn(usize) -> &'a [u32],
    weight: impl Fn(usize, usize) -> f64,
    from_pos: bool,
    tol: f64,
    sweeps: usize,
) {
    let n = pos.len();
    let mut idx = vec![u32::MAX; n];
    let mut free = Vec::new();
    for v in 0..n {
        if !fixed[v] {
            idx[v] = free.len() as u32;
            free.push(v);
        }
    }
    if free.is_empty() {
        return;
    }
    let mut trip = Vec::new();
    let mut b = vec![DVec3::ZERO; free.len()];
    for (i, &v) in free.iter().enumerate() {
        let mut diag = 0.0;
        for (k, &w) in neighbors(v).iter().enumerate() {
            let wt = weight(v, k);
            diag += wt;
            if fixed[w as usize] {
                b[i] += wt * pos[w as usize];
            } else {
                trip.push((i as u32, idx[w as usize], -wt));
            }
        }
        trip.push((i as u32, i as u32, diag));
    }
    let a = SymCsr::from_triplets(free.len(), trip);
    let mut x: Vec<DVec3> = if from_pos {
        free.iter().map(|&v| pos[v]).collect()
    } else {
        vec![DVec3::ZERO; free.len()]
    };
    a.solve_cg(&b, &mut x, tol, 40 * free.len() + 1000);
    for (i, &v) in free.iter().enumerate() {
        pos[v] = x[i];
    }
    for _ in 0..sweeps {
        for &v in &free {
            let mut s = DVec3::ZERO;
            let mut d = 0.0;
            for (k, &w) in neighbors(v).iter().enumerate() {
                let wt = weight(v, k);
                s += wt * pos[w as usize];
                d += wt;
            }
            pos[v] = s / d;
        }
    }
}

/// Symmetric positive (semi-)definite matrix in CSR form, full storage.
#[derive(Clone, Debug)]
pub(crate) struct SymCsr {
    pub(crate) offsets: Vec<usize>,
    pub(crate) cols: Vec<u32>,
    pub(crate) vals: Vec<f64>,
}

impl SymCsr {
    /// Builds the matrix from `(row, col, value)` triplets; duplicates are summed in a fixed
    /// order (sorted by row, then column, then insertion), so the result is deterministic.
    pub(crate) fn from_triplets(n: usize, mut trip: Vec<(u32, u32, f64)>) -> SymCsr {
        trip.sort_by_key(|a| (a.0, a.1));
        let mut offsets = vec![0usize; n + 1];
        let mut cols = Vec::with_capacity(trip.len());
        let mut vals: Vec<f64> = Vec::with_capacity(trip.len());
        let mut last: Option<(u32, u32)> = None;
        for (r, c, v) in trip {
            if last == Some((r, c)) {
                *vals.last_mut().expect("non-empty after first") += v;
                continue;
            }
            last = Some((r, c));
            cols.push(c);
            vals.push(v);
            offsets[r as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        SymCsr { offsets, cols, vals }
    }

    pub(crate) fn n(&self) -> usize {
        self.offsets.len() - 1
    }

    fn mul(&self, x: &[DVec3], y: &mut [DVec3]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = DVec3::ZERO;
            for k in self.offsets[i]..self.offsets[i + 1] {
                s += self.vals[k] * x[self.cols[k] as usize];
            }
            *yi = s;
        }
    }

    fn diagonal(&self) -> Vec<f64> {
        (0..self.n())
            .map(|i| {
                (self.offsets[i]..self.offsets[i + 1])
                    .find(|&k| self.cols[k] as usize == i)
                    .map_or(0.0, |k| self.vals[k])
            })
            .collect()
    }

    /// Solves `A x = b` column by column (x, y, z) with Jacobi-preconditioned CG, starting
    /// from `x`. Stops when every column's residual is below `rel_tol × |b|` or after
    /// `max_iter` iterations; returns the number of iterations used.
    pub(crate) fn solve_cg(
        &self,
        b: &[DVec3],
        x: &mut [DVec3],
        rel_tol: f64,
        max_iter: usize,
    ) -> usize {
        let n = self.n();
        let dinv: Vec<f64> =
            self.diagonal().iter().map(|&d| if d > 0.0 { 1.0 / d } else { 1.0 }).collect();
        let mut r = vec![DVec3::ZERO; n];
        self.mul(x, &mut r);
        for i in 0..n {
            r[i] = b[i] - r[i];
        }
        let norm2 = |v: &[DVec3]| v.iter().fold(DVec3::ZERO, |acc, p| acc + *p * *p);
        let bn = norm2(b);
        let tol2 = DVec3::new(
            (rel_tol * rel_tol * bn.x).max(1e-300),
            (rel_tol * rel_tol * bn.y).max(1e-300),
            (rel_tol * rel_tol * bn.z).max(1e-300),
        );
        let mut z: Vec<DVec3> = r.iter().zip(&dinv).map(|(r, d)| *r * *d).collect();
        let mut p = z.clone();
        let dot =
            |a: &[DVec3], b: &[DVec3]| a.iter().zip(b).fold(DVec3::ZERO, |s, (a, b)| s + *a * *b);
        let mut rz = dot(&r, &z);
        let mut ap = vec![DVec3::ZERO; n];
        for it in 0..max_iter {
            let rn = norm2(&r);
            if rn.x <= tol2.x && rn.y <= tol2.y && rn.z <= tol2.z {
                return it;
            }
            self.mul(&p, &mut ap);
            let pap = dot(&p, &ap);
            let alpha = DVec3::select(pap.cmpgt(DVec3::ZERO), rz / pap, DVec3::ZERO);
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * ap[i];
                z[i] = r[i] * dinv[i];
            }
            let rz_new = dot(&r, &z);
            let beta = DVec3::select(rz.cmpgt(DVec3::ZERO), rz_new / rz, DVec3::ZERO);
            rz = rz_new;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        max_iter
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cg_solves_path_laplacian() {
        // 1D Laplacian with Dirichlet ends folded in: tridiag(-1, 2, -1); solution known.
        let n = 50;
        let mut t = Vec::new();
        for i in 0..n as u32 {
            t.push((i, i, 2.0));
            if i > 0 {
                t.push((i, i - 1, -1.0));
            }
            if i + 1 < n as u32 {
                t.push((i, i + 1, -1.0));
            }
        }
        let a = SymCsr::from_triplets(n, t);
        let exact: Vec<DVec3> = (0..n).map(|i| DVec3::splat((i as f64 * 0.3).sin())).collect();
        let mut b = vec![DVec3::ZERO; n];
        a.mul(&exact, &mut b);
        let mut x = vec![DVec3::ZERO; n];
        a.solve_cg(&b, &mut x, 1e-13, 1000);
        for i in 0..n {
            assert!((x[i] - exact[i]).length() < 1e-9, "{i}");
        }
    }
}

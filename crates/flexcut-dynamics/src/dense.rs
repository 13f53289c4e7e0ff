//! Small dense LU with partial pivoting on preallocated storage (the iteration matrices of
//! machine models are a few hundred rows; allocation-free solves keep the step cheap).
//!
//! The matrices are saddle-point systems with mixed units: modal stiffness up to 1e9 next to
//! constraint rows of order 1, whose Schur-complement pivots are of order 1/k. A pivot test
//! relative to the largest entry would call such a matrix singular, so the matrix is first
//! equilibrated (Ruiz, "A scaling algorithm to equilibrate both rows and columns norms in
//! matrices", RAL-TR-2001-034: R A C with every row and column max-norm near 1) and the pivot
//! test applies to the scaled matrix.

/// An equilibrated dense LU factorisation with partial pivoting (module notes).
#[derive(Debug, Clone, Default)]
pub(crate) struct Lu {
    /// the order
    pub n: usize,
    /// row-major factors (L unit lower, U upper)
    a: Vec<f64>,
    piv: Vec<usize>,
    /// row and column scale factors R, C
    r: Vec<f64>,
    c: Vec<f64>,
}

impl Lu {
    /// Factorises the row-major n x n matrix `m`. Returns false if it is singular: a zero
    /// row or column, a non-finite entry, or a pivot below 1e-14 of the equilibrated matrix.
    pub(crate) fn factor(&mut self, m: &[f64], n: usize) -> bool {
        self.n = n;
        self.a.clear();
        self.a.extend_from_slice(&m[..n * n]);
        self.piv.clear();
        self.piv.extend(0..n);
        self.r.clear();
        self.r.resize(n, 1.0);
        self.c.clear();
        self.c.resize(n, 1.0);
        let a = &mut self.a;
        if !a.iter().all(|v| v.is_finite()) {
            return false;
        }
        let (mut rs, mut cs) = (vec![0.0f64; n], vec![0.0f64; n]);
        for _ in 0..6 {
            rs.iter_mut().for_each(|v| *v = 0.0);
            cs.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..n {
                for j in 0..n {
                    let v = a[i * n + j].abs();
                    rs[i] = rs[i].max(v);
                    cs[j] = cs[j].max(v);
                }
            }
            if rs.iter().chain(cs.iter()).any(|v| *v == 0.0) {
                return false;
            }
            if rs.iter().chain(cs.iter()).all(|v| (v - 1.0).abs() < 0.1) {
                break;
            }
            for i in 0..n {
                let fr = 1.0 / rs[i].sqrt();
                self.r[i] *= fr;
                for j in 0..n {
                    a[i * n + j] *= fr / cs[j].sqrt();
                }
            }
            for j in 0..n {
                self.c[j] /= cs[j].sqrt();
            }
        }
        let scale = 1.0;
        for k in 0..n {
            let mut p = k;
            let mut best = a[k * n + k].abs();
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 1e-14 * scale) {
                return false;
            }
            if p != k {
                for j in 0..n {
                    a.swap(k * n + j, p * n + j);
                }
                self.piv.swap(k, p);
            }
            let d = 1.0 / a[k * n + k];
            for i in k + 1..n {
                let f = a[i * n + k] * d;
                if f != 0.0 {
                    a[i * n + k] = f;
                    let (top, bottom) = a.split_at_mut(i * n);
                    let rk = &top[k * n + k + 1..k * n + n];
                    let ri = &mut bottom[k + 1..n];
                    for (x, y) in ri.iter_mut().zip(rk) {
                        *x -= f * y;
                    }
                } else {
                    a[i * n + k] = 0.0;
                }
            }
        }
        true
    }

    /// Solves A x = b in place.
    pub(crate) fn solve(&self, b: &mut [f64], tmp: &mut Vec<f64>) {
        let n = self.n;
        tmp.clear();
        tmp.extend(self.piv.iter().map(|&p| b[p] * self.r[p]));
        let a = &self.a;
        // the factors are row-major: each substitution row is one contiguous dot product
        for i in 0..n {
            tmp[i] -= dot(&a[i * n..i * n + i], &tmp[..i]);
        }
        for i in (0..n).rev() {
            let s = tmp[i] - dot(&a[i * n + i + 1..(i + 1) * n], &tmp[i + 1..n]);
            tmp[i] = s / a[i * n + i];
        }
        for i in 0..n {
            b[i] = tmp[i] * self.c[i];
        }
    }
}

/// x . y with four accumulators (a single running sum cannot be vectorised).
#[inline(always)]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    for (a, b) in x.chunks_exact(4).zip(y.chunks_exact(4)) {
        for e in 0..4 {
            acc[e] += a[e] * b[e];
        }
    }
    let tail = x.len() - x.len() % 4;
    let rest: f64 = x[tail..].iter().zip(&y[tail..]).map(|(a, b)| a * b).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn solves_a_pivoting_system() {
        let m = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut lu = Lu::default();
        assert!(lu.factor(&m, 3));
        let x = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3).map(|i| (0..3).map(|j| m[i * 3 + j] * x[j]).sum()).collect();
        let mut t = Vec::new();
        lu.solve(&mut b, &mut t);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
        assert!(!lu.factor(&[1.0, 2.0, 2.0, 4.0], 2));
    }

    /// A saddle point with stiffness 1e9 and a unit constraint row: the Schur pivot is
    /// -1e-9, far below 1e-14 of the largest entry, yet the system is well posed.
    #[test]
    fn regression_stiff_saddle_point_was_called_singular() {
        let k = 1e9;
        let m = [k, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0];
        let mut lu = Lu::default();
        assert!(lu.factor(&m, 3));
        let x = [2.0e-9, -1.0, 1.0];
        let mut b: Vec<f64> = (0..3).map(|i| (0..3).map(|j| m[i * 3 + j] * x[j]).sum()).collect();
        let mut t = Vec::new();
        lu.solve(&mut b, &mut t);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-12 * (1.0 + x[i].abs()), "{b:?}");
        }
    }
}

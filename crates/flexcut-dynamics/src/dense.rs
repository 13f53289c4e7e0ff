//! Small dense LU with partial pivoting on preallocated storage (the iteration matrices of
//! machine models are a few hundred rows; allocation-free solves keep the step cheap).

#[derive(Debug, Clone, Default)]
pub struct Lu {
    pub n: usize,
    /// row-major factors (L unit lower, U upper)
    a: Vec<f64>,
    piv: Vec<usize>,
}

impl Lu {
    /// Factorises the row-major n x n matrix `m`. Returns false if it is singular
    /// (pivot below `1e-300` or not finite).
    pub fn factor(&mut self, m: &[f64], n: usize) -> bool {
        self.n = n;
        self.a.clear();
        self.a.extend_from_slice(&m[..n * n]);
        self.piv.clear();
        self.piv.extend(0..n);
        let a = &mut self.a;
        let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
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
    pub fn solve(&self, b: &mut [f64], tmp: &mut Vec<f64>) {
        let n = self.n;
        tmp.clear();
        tmp.extend(self.piv.iter().map(|&p| b[p]));
        let a = &self.a;
        for i in 0..n {
            let mut s = tmp[i];
            for j in 0..i {
                s -= a[i * n + j] * tmp[j];
            }
            tmp[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = tmp[i];
            for j in i + 1..n {
                s -= a[i * n + j] * tmp[j];
            }
            tmp[i] = s / a[i * n + i];
        }
        b[..n].copy_from_slice(&tmp[..n]);
    }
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
}

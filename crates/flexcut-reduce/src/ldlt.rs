//! Sparse symmetric LDL^T factorisation (faer's supernodal factorisation, no pivoting) with
//! symbolic analysis done once per pattern and the inertia of D available after every numeric
//! factorisation.
//!
//! Sylvester's law of inertia: for A = K - sigma M = L D L^T with M positive definite, the number
//! of negative entries of D equals the number of eigenvalues of K x = lambda M x below sigma.
//! That is the Sturm-sequence check of the eigen solver.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltParams, LdltRegularization};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
    supernodal::SupernodalLdltRef,
};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Side, Spec};
use flexcut_fe::sparse::SymPattern;

use crate::error::{ReduceError, Result};

/// Counts of negative, zero and positive pivots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Inertia {
    pub negative: usize,
    pub zero: usize,
    pub positive: usize,
}

pub struct SparseLdlt {
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    /// factorisation workspace, kept between factorisations
    scratch: Vec<std::mem::MaybeUninit<u8>>,
    n: usize,
    par: Par,
    factorized: bool,
    pub inertia: Inertia,
}

impl SparseLdlt {
    /// Symbolic analysis (AMD ordering, supernodal structure) of a lower-triangle pattern.
    pub fn analyze(pattern: &SymPattern, par: Par) -> Result<Self> {
        Self::analyze_with(pattern, None, par)
    }

    /// Symbolic analysis with the geometric nested-dissection ordering when the coordinates of
    /// every DOF are known (AMD otherwise, or when nested dissection gives more fill).
    pub fn analyze_with(pattern: &SymPattern, dof_coords: Option<&[[f64; 3]]>, par: Par) -> Result<Self> {
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL, ..Default::default() };
        let amd = || {
            factorize_symbolic_cholesky(pattern.faer(), Side::Lower, SymmetricOrdering::Amd, params)
                .map_err(|e| ReduceError::Solver(format!("symbolic factorisation failed: {e:?}")))
        };
        let nd = dof_coords.and_then(|c| crate::ordering::nested_dissection(pattern, c));
        let symbolic = match nd {
            Some(fwd) => {
                let mut inv = vec![0u32; fwd.len()];
                for (new, &old) in fwd.iter().enumerate() {
                    inv[old as usize] = new as u32;
                }
                let perm = faer::perm::PermRef::new_checked(&fwd, &inv, fwd.len());
                let s_nd = factorize_symbolic_cholesky(pattern.faer(), Side::Lower, SymmetricOrdering::Custom(perm), params)
                    .map_err(|e| ReduceError::Solver(format!("symbolic factorisation failed: {e:?}")))?;
                s_nd
            }
            None => amd()?,
        };
        let len = symbolic.len_val();
        Ok(Self { symbolic, values: Vec::with_capacity(len), scratch: Vec::new(), n: pattern.n, par, factorized: false, inertia: Inertia::default() })
    }

    /// Number of stored entries of L (values) and its memory [bytes].
    pub fn factor_nnz(&self) -> usize {
        self.symbolic.len_val()
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Floating-point operations of one numeric factorisation (supernodal estimate:
    /// sum over supernodes of c^3/3 + c^2 r + c r^2 with c columns and r off-diagonal rows),
    /// the number of supernodes and the largest supernode (columns, rows).
    pub fn factor_flops(&self) -> (f64, usize, (usize, usize)) {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let b = s.supernode_begin();
                let e = s.supernode_end();
                let nps = s.nnz_per_super();
                let mut fl = 0.0;
                let mut big = (0, 0);
                for k in 0..s.n_supernodes() {
                    let c = (e[k] - b[k]) as f64;
                    let r = nps[k] as f64;
                    fl += c * c * c / 3.0 + c * c * r + c * r * r;
                    if (e[k] - b[k]) as usize > big.0 {
                        big = ((e[k] - b[k]) as usize, nps[k] as usize);
                    }
                }
                (fl, s.n_supernodes(), big)
            }
            _ => (0.0, 0, (0, 0)),
        }
    }

    /// Numeric factorisation of the matrix with lower-triangle values `a` on the analysed
    /// pattern. Returns the inertia. A zero pivot is an error (the caller moves the shift).
    pub fn factorize(&mut self, pattern: &SymPattern, a: &[f64]) -> Result<Inertia> {
        let mat = SparseColMatRef::new(pattern.faer(), a);
        let params: Spec<LdltParams, f64> = Default::default();
        let req = self.symbolic.factorize_numeric_ldlt_scratch::<f64>(self.par, params);
        let bytes = req.size_bytes() + req.align_bytes();
        if self.scratch.len() < bytes {
            self.scratch = Vec::new();
            self.scratch.try_reserve_exact(bytes).map_err(|_| ReduceError::Solver("out of memory for the factorisation workspace".into()))?;
            // SAFETY: MaybeUninit<u8> needs no initialisation
            unsafe { self.scratch.set_len(bytes) };
            let t = std::time::Instant::now();
            for b in self.scratch.iter_mut().step_by(4096) {
                b.write(0);
            }
            if std::env::var_os("FLEXCUT_PROFILE").is_some() {
                eprintln!("ldlt: scratch {:.1} MB touched in {:.3} s", bytes as f64 / 1e6, t.elapsed().as_secs_f64());
            }
        }
        let stack = MemStack::new(&mut self.scratch[..bytes]);
        let len = self.symbolic.len_val();
        if self.values.len() != len {
            self.values = Vec::new();
            self.values.try_reserve_exact(len).map_err(|_| ReduceError::Solver(format!("out of memory for the factor ({len} entries, {:.1} GB)", len as f64 * 8e-9)))?;
            // faer overwrites every entry; zero-fill keeps the Vec initialised
            let t = std::time::Instant::now();
            // touch the pages from all threads: first touch of fresh memory is slow on
            // virtual machines and this buffer is several GB
            {
                use rayon::prelude::*;
                let spare = self.values.spare_capacity_mut();
                spare.par_chunks_mut(1 << 18).for_each(|c| {
                    for v in c.iter_mut() {
                        v.write(0.0);
                    }
                });
                // SAFETY: every element was just initialised
                unsafe { self.values.set_len(len) };
            }
            if std::env::var_os("FLEXCUT_PROFILE").is_some() {
                eprintln!("ldlt: factor {:.1} MB touched in {:.3} s", len as f64 * 8e-6, t.elapsed().as_secs_f64());
            }
        }
        let reg = LdltRegularization { dynamic_regularization_signs: None, dynamic_regularization_delta: 0.0, dynamic_regularization_epsilon: 0.0 };
        self.factorized = false;
        let t = std::time::Instant::now();
        let r = self.symbolic
            .factorize_numeric_ldlt(&mut self.values, mat, Side::Lower, reg, self.par, stack, params)
            .map_err(|e| ReduceError::Singular(format!("{e:?}")));
        if std::env::var_os("FLEXCUT_PROFILE").is_some() {
            eprintln!("ldlt: numeric factorisation {:.3} s", t.elapsed().as_secs_f64());
        }
        r?;
        self.factorized = true;
        self.inertia = self.compute_inertia();
        if self.inertia.zero > 0 {
            return Err(ReduceError::Singular(format!("{} zero pivots", self.inertia.zero)));
        }
        Ok(self.inertia)
    }

    fn compute_inertia(&self) -> Inertia {
        let mut inertia = Inertia::default();
        let mut count = |d: f64| {
            if d < 0.0 {
                inertia.negative += 1
            } else if d > 0.0 {
                inertia.positive += 1
            } else {
                inertia.zero += 1
            }
        };
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let f = SupernodalLdltRef::new(s, &self.values);
                for k in 0..s.n_supernodes() {
                    let sn = f.supernode(k);
                    let v = sn.val();
                    for j in 0..v.ncols() {
                        count(v[(j, j)]);
                    }
                }
            }
            SymbolicCholeskyRaw::Simplicial(s) => {
                // the diagonal entry leads each column of the simplicial factor
                let cp = s.col_ptr();
                for j in 0..self.n {
                    count(self.values[cp[j] as usize]);
                }
            }
        }
        inertia
    }

    /// Solves A X = B in place for the columns of `rhs`.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        assert!(self.factorized, "solve before factorize");
        let req = self.symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), self.par);
        let mut mem = MemBuffer::new(req);
        let stack = MemStack::new(&mut mem);
        let f = LdltRef::new(&self.symbolic, &self.values);
        f.solve_in_place_with_conj(Conj::No, rhs, self.par, stack);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexcut_fe::sparse::SymCsc;

    #[test]
    fn inertia_counts_negative_pivots_and_solve_works() {
        // tridiagonal with diagonal (4, -3, 5, -2, 6) and off-diagonal 1: eigenvalues of mixed sign
        let d = [4.0, -3.0, 5.0, -2.0, 6.0];
        let mut t = Vec::new();
        for i in 0..5 {
            t.push((i as u32, i as u32, d[i]));
            if i > 0 {
                t.push((i as u32, i as u32 - 1, 1.0));
            }
        }
        let a = SymCsc::from_lower_triplets(5, &t);
        let mut f = SparseLdlt::analyze(&a.pattern, Par::Seq).unwrap();
        let inertia = f.factorize(&a.pattern, &a.values).unwrap();
        // count eigenvalues below zero densely
        let dense = a.to_dense();
        let m = faer::Mat::<f64>::from_fn(5, 5, |i, j| dense[j * 5 + i]);
        let ev = m.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let neg = ev.iter().filter(|&&v| v < 0.0).count();
        assert_eq!(inertia.negative, neg);
        assert_eq!(inertia.negative + inertia.positive, 5);
        let b = [1.0, 2.0, 3.0, 4.0, 5.0];
        let mut x = faer::Mat::<f64>::from_fn(5, 1, |i, _| b[i]);
        f.solve_in_place(x.as_mut());
        let xs: Vec<f64> = (0..5).map(|i| x[(i, 0)]).collect();
        let mut r = [0.0; 5];
        a.matvec(&xs, &mut r);
        for i in 0..5 {
            assert!((r[i] - b[i]).abs() < 1e-12);
        }
    }
}

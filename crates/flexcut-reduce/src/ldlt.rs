//! Sparse symmetric LDL^T factorisation (faer's supernodal factorisation, no pivoting) with
//! symbolic analysis done once per pattern and the inertia of D available after every numeric
//! factorisation.
//!
//! Sylvester's law of inertia: for A = K - sigma M = L D L^T with M positive definite, the number
//! of negative entries of D equals the number of eigenvalues of K x = lambda M x below sigma.
//! That is the Sturm-sequence check of the eigen solver.

use faer::dyn_stack::MemStack;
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

/// Systems at least this large solve several right-hand sides on parallel threads (below it the
/// solve is fast anyway and the threads' start-up shows).
const SPLIT_SOLVE_MIN_N: usize = 20_000;

/// Per supernode of a supernodal analysis: (flops c^3/3 + c^2 r + c r^2 of its factorisation,
/// columns c, off-diagonal rows r); empty for a simplicial one.
fn supernode_flops(symbolic: &SymbolicCholesky<u32>) -> Vec<(f64, usize, usize)> {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => {
            let (b, e, nps) = (s.supernode_begin(), s.supernode_end(), s.nnz_per_super());
            (0..s.n_supernodes())
                .map(|k| {
                    let (c, r) = ((e[k] - b[k]) as usize, nps[k] as usize);
                    let (cf, rf) = (c as f64, r as f64);
                    (cf * cf * cf / 3.0 + cf * cf * rf + cf * rf * rf, c, r)
                })
                .collect()
        }
        _ => Vec::new(),
    }
}

pub struct SparseLdlt {
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    /// factorisation workspace, kept between factorisations
    scratch: Vec<std::mem::MaybeUninit<u8>>,
    /// solve workspaces, one per share of the right-hand sides, kept between solves (a fresh
    /// one per solve faulted in tens of MB of new pages every Lanczos step on million-DOF
    /// models); taken by one solve at a time
    solve_scratch: std::sync::Mutex<Vec<Vec<std::mem::MaybeUninit<u8>>>>,
    /// values of K - sigma M for [`Self::factorize_shifted`], kept for the same reason
    shifted: Vec<f64>,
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
        let prof = std::env::var_os("FLEXCUT_PROFILE").is_some();
        let t = std::time::Instant::now();
        let nd = dof_coords.and_then(|c| crate::ordering::nested_dissection(pattern, c));
        if prof {
            eprintln!("ldlt: ordering {:.3} s", t.elapsed().as_secs_f64());
        }
        let t = std::time::Instant::now();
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
        if prof {
            eprintln!("ldlt: symbolic analysis {:.3} s", t.elapsed().as_secs_f64());
            let mut v = supernode_flops(&symbolic);
            let tot: f64 = v.iter().map(|x| x.0).sum();
            v.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
            let mut acc = 0.0;
            for (i, x) in v.iter().take(5).enumerate() {
                acc += x.0;
                eprintln!("  supernode {i}: c {} r {} {:.1} GFlop, cumulative {:.1} %", x.1, x.2, x.0 * 1e-9, 100.0 * acc / tot);
            }
        }
        let len = symbolic.len_val();
        Ok(Self { symbolic, values: Vec::with_capacity(len), scratch: Vec::new(), solve_scratch: Default::default(), shifted: Vec::new(), n: pattern.n, par, factorized: false, inertia: Inertia::default() })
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
        let per = supernode_flops(&self.symbolic);
        let fl = per.iter().map(|x| x.0).sum();
        // the first of the widest (most columns)
        let big = per.iter().fold((0, 0), |b, x| if x.1 > b.0 { (x.1, x.2) } else { b });
        (fl, per.len(), big)
    }

    /// Numeric factorisation of the matrix with lower-triangle values `a` on the analysed
    /// pattern. Returns the inertia. A zero pivot is an error (the caller moves the shift).
    pub fn factorize(&mut self, pattern: &SymPattern, a: &[f64]) -> Result<Inertia> {
        let mat = SparseColMatRef::new(pattern.faer(), a);
        let params: Spec<LdltParams, f64> = Default::default();
        let req = self.symbolic.factorize_numeric_ldlt_scratch::<f64>(self.par, params);
        let bytes = req.size_bytes() + req.align_bytes();
        let prof = std::env::var_os("FLEXCUT_PROFILE").is_some();
        // fresh buffers are faulted in by background threads while faer already works in
        // them (flexcut_fe::mem: page faults, not flops, dominated on virtual machines)
        let mut populating = Vec::new();
        if self.scratch.len() < bytes {
            self.scratch = Vec::new();
            self.scratch.try_reserve_exact(bytes).map_err(|_| ReduceError::Solver("out of memory for the factorisation workspace".into()))?;
            // SAFETY: MaybeUninit<u8> needs no initialisation
            unsafe { self.scratch.set_len(bytes) };
            // SAFETY: the scratch stays allocated until the guards drop at the end of this call
            populating.push(unsafe { flexcut_fe::mem::populate_in_background(self.scratch.as_mut_ptr() as *mut u8, bytes) });
            if prof {
                eprintln!("ldlt: scratch {:.1} MB allocated, faulted in the background", bytes as f64 / 1e6);
            }
        }
        let len = self.symbolic.len_val();
        if self.values.len() != len {
            self.values = Vec::new();
            self.values = flexcut_fe::mem::try_lazy_zeroed_vec(len)
                .ok_or_else(|| ReduceError::Solver(format!("out of memory for the factor ({len} entries, {:.1} GB)", len as f64 * 8e-9)))?;
            // SAFETY: as above, for the factor values
            populating.push(unsafe { flexcut_fe::mem::populate_in_background(self.values.as_mut_ptr() as *mut u8, len * 8) });
            if prof {
                eprintln!("ldlt: factor {:.1} MB allocated, faulted in the background", len as f64 * 8e-6);
            }
        }
        let stack = MemStack::new(&mut self.scratch[..bytes]);
        let reg = LdltRegularization { dynamic_regularization_signs: None, dynamic_regularization_delta: 0.0, dynamic_regularization_epsilon: 0.0 };
        self.factorized = false;
        let t = std::time::Instant::now();
        let r = self.symbolic
            .factorize_numeric_ldlt(&mut self.values, mat, Side::Lower, reg, self.par, stack, params)
            .map(|_| ())
            .map_err(|e| ReduceError::Singular(format!("{e:?}")));
        if prof {
            let (fl, ns, big) = self.factor_flops();
            let dt = t.elapsed().as_secs_f64();
            eprintln!("ldlt: numeric factorisation {dt:.3} s, {:.1} GFlop ({:.2} GFlop/s), {ns} supernodes, largest {big:?}", fl * 1e-9, fl * 1e-9 / dt);
        }
        drop(populating);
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
        let f = LdltRef::new(&self.symbolic, &self.values);
        let threads = match self.par {
            Par::Seq => 1,
            Par::Rayon(t) => t.get().min(rayon::current_num_threads()),
        };
        // several threads: one sequential solve per thread on its share of the columns (faer's
        // supernodal solve parallelises only inside the dense blocks, which are thin for a few
        // right-hand sides, so the threads idle otherwise)
        let split = threads >= 2 && rhs.ncols() >= 2 && self.n >= SPLIT_SOLVE_MIN_N;
        let (parts, inner) = if split { (threads.min(rhs.ncols()), Par::Seq) } else { (1, self.par) };
        // try_lock: a rayon thread waiting inside this solve may pick up another solve on the
        // same factor; that one gets workspaces of its own instead of deadlocking
        let mut own = Vec::new();
        let mut guard = self.solve_scratch.try_lock().ok();
        let pool: &mut Vec<Vec<std::mem::MaybeUninit<u8>>> = match guard.as_deref_mut() {
            Some(p) => p,
            None => &mut own,
        };
        pool.resize_with(parts, Vec::new);
        let per = rhs.ncols().div_ceil(parts).max(1);
        let req = self.symbolic.solve_in_place_scratch::<f64>(per, inner);
        let bytes = req.size_bytes() + req.align_bytes();
        let solve = |blk: MatMut<'_, f64>, buf: &mut Vec<std::mem::MaybeUninit<u8>>| {
            if buf.len() < bytes {
                buf.clear();
                buf.resize(bytes, std::mem::MaybeUninit::new(0));
            }
            f.solve_in_place_with_conj(Conj::No, blk, inner, MemStack::new(&mut buf[..bytes]));
        };
        if parts == 1 {
            solve(rhs, &mut pool[0]);
        } else {
            use rayon::prelude::*;
            rhs.par_col_chunks_mut(per).zip(pool.par_iter_mut()).for_each(|(blk, buf)| solve(blk, buf));
        }
    }

    /// Factorises K - s M for lower-triangle values of K and M on the analysed pattern.
    pub fn factorize_shifted(&mut self, pattern: &SymPattern, k: &[f64], m: &[f64], s: f64) -> Result<Inertia> {
        use rayon::prelude::*;
        let mut a = std::mem::take(&mut self.shifted);
        if a.len() != k.len() {
            a = flexcut_fe::mem::zeroed_vec(k.len());
        }
        a.par_iter_mut().zip(k.par_iter().zip(m.par_iter())).for_each(|(v, (x, y))| *v = x - s * y);
        let r = self.factorize(pattern, &a);
        self.shifted = a;
        r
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

//! Sparse symmetric LDL^T factorisation (faer's supernodal factorisation, no pivoting) with
//! symbolic analysis done once per pattern and the inertia of D available after every numeric
//! factorisation.
//!
//! Sylvester's law of inertia: for A = K - sigma M = L D L^T with M positive definite, the number
//! of negative entries of D equals the number of eigenvalues of K x = lambda M x below sigma.
//! That is the Sturm-sequence check of the eigen solver.

use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::ldlt::factor::{LdltParams, LdltRegularization};
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky, supernodal::SupernodalLdltRef};
use faer::{Conj, MatMut, Par, Side, Spec};
use flexcut_fe::sparse::SymPattern;

use crate::error::{ReduceError, Result};

/// Counts of negative, zero and positive pivots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Inertia {
    /// negative pivots: eigenvalues below the shift
    pub negative: usize,
    /// zero pivots
    pub zero: usize,
    /// positive pivots
    pub positive: usize,
}

/// Systems at least this large solve several right-hand sides on parallel threads (below it the
/// solve is fast anyway and the threads' start-up shows).
const SPLIT_SOLVE_MIN_N: usize = 20_000;

/// At most this many right-hand sides go through the tree-parallel solve; wider blocks are
/// compute-bound and split by columns instead.
const TREE_SOLVE_MAX_RHS: usize = 16;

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

/// A sparse LDL^T factorisation of a symmetric matrix (supernodal, with our parallel numeric
/// factorisation), reused over shifts on one pattern.
pub struct SparseLdlt {
    /// background threads faulting in a fresh `values` buffer from the analysis on (declared
    /// first: dropped, which joins them, before the buffer is freed)
    populating: Option<flexcut_fe::mem::Populate>,
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    /// factorisation workspace, kept between factorisations
    scratch: Vec<std::mem::MaybeUninit<u8>>,
    /// solve workspaces, one per share of the right-hand sides, kept between solves (a fresh
    /// one per solve faulted in tens of MB of new pages every Lanczos step on million-DOF
    /// models); taken by one solve at a time
    solve_scratch: std::sync::Mutex<Vec<Vec<std::mem::MaybeUninit<u8>>>>,
    /// buffers of the tree-parallel solve, kept for the same reason
    solve_work: std::sync::Mutex<crate::supernodal::SolveWork>,
    /// our parallel numeric factorisation's plan (None: faer's routine, for simplicial
    /// analyses)
    plan: Option<crate::supernodal::NumericPlan>,
    n: usize,
    par: Par,
    factorized: bool,
    /// the inertia of the last factorisation
    pub inertia: Inertia,
    /// the fill-reducing ordering and the candidates it was chosen from
    pub ordering: crate::ordering::OrderingReport,
}

impl SparseLdlt {
    /// Symbolic analysis (AMD ordering, supernodal structure) of a lower-triangle pattern.
    pub fn analyze(pattern: &SymPattern, par: Par) -> Result<Self> {
        Self::analyze_with(pattern, None, par)
    }

    /// Symbolic analysis with the fill-reducing ordering of least predicted work among METIS,
    /// AMD and (when the coordinates of every DOF are known) geometric nested dissection
    /// (`crate::ordering`).
    pub fn analyze_with(pattern: &SymPattern, dof_coords: Option<&[[f64; 3]]>, par: Par) -> Result<Self> {
        Self::analyze_ordered(pattern, dof_coords, crate::OrderingChoice::Best, par)
    }

    /// Symbolic analysis with the ordering candidates `choice` allows (all: the least
    /// predicted work).
    pub fn analyze_ordered(pattern: &SymPattern, dof_coords: Option<&[[f64; 3]]>, choice: crate::OrderingChoice, par: Par) -> Result<Self> {
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL, ..Default::default() };
        let amd = || factorize_symbolic_cholesky(pattern.faer(), Side::Lower, SymmetricOrdering::Amd, params).map_err(|e| ReduceError::Solver(format!("symbolic factorisation failed: {e:?}")));
        let prof = flexcut_trace::enabled();
        let t = std::time::Instant::now();
        let chosen = crate::ordering::choose(pattern, dof_coords, choice);
        if prof {
            flexcut_trace::trace!("ldlt: ordering {:.3} s (resident {:.0} MB)", t.elapsed().as_secs_f64(), flexcut_fe::mem::resident_mb());
            for c in chosen.iter().flat_map(|c| &c.1.candidates) {
                flexcut_trace::trace!("  {}: {:.3} s, predicted {:.0} entries, {:.1} GFlop", c.name, c.seconds, c.entries, c.flops * 1e-9);
            }
        }
        let t = std::time::Instant::now();
        let (symbolic, ordering) = match chosen {
            Some((fwd, report)) => {
                let mut inv = vec![0u32; fwd.len()];
                for (new, &old) in fwd.iter().enumerate() {
                    inv[old as usize] = new as u32;
                }
                let perm = faer::perm::PermRef::new_checked(&fwd, &inv, fwd.len());
                let s = factorize_symbolic_cholesky(pattern.faer(), Side::Lower, SymmetricOrdering::Custom(perm), params).map_err(|e| ReduceError::Solver(format!("symbolic factorisation failed: {e:?}")))?;
                (s, report)
            }
            None => (amd()?, crate::ordering::OrderingReport { chosen: "faer-amd", candidates: Vec::new() }),
        };
        if prof {
            flexcut_trace::trace!("ldlt: symbolic analysis {:.3} s (resident {:.0} MB)", t.elapsed().as_secs_f64(), flexcut_fe::mem::resident_mb());
            let mut v = supernode_flops(&symbolic);
            let tot: f64 = v.iter().map(|x| x.0).sum();
            let upper: f64 = v.iter().map(|x| (x.1 * x.1.saturating_sub(1) / 2) as f64).sum();
            flexcut_trace::trace!("  factor {} entries, of which {:.0} in the strict upper triangles of the diagonal blocks", symbolic.len_val(), upper);
            v.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
            let mut acc = 0.0;
            for (i, x) in v.iter().take(5).enumerate() {
                acc += x.0;
                flexcut_trace::trace!("  supernode {i}: c {} r {} {:.1} GFlop, cumulative {:.1} %", x.1, x.2, x.0 * 1e-9, 100.0 * acc / tot);
            }
        }
        let t = std::time::Instant::now();
        let plan = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let inv = symbolic.perm().map(|p| p.arrays().1);
                crate::supernodal::NumericPlan::new(s, &pattern.col_ptr, &pattern.row_idx, inv)
            }
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        if prof {
            flexcut_trace::trace!("ldlt: numeric plan {:.3} s (resident {:.0} MB)", t.elapsed().as_secs_f64(), flexcut_fe::mem::resident_mb());
        }
        let len = symbolic.len_val();
        // a large factor is allocated now and faulted in while the plan is built and the
        // matrix shifted (first touches of fresh memory cost 2-6 s per GB of vCPU time on the
        // benchmark machine, flexcut_fe::mem)
        let (values, populating) = match flexcut_fe::mem::try_lazy_zeroed_vec(len) {
            Some(mut v) if plan.is_some() && len * 8 >= 256 << 20 => {
                // SAFETY: the guard is stored beside the buffer and dropped first (field order)
                let g = unsafe { flexcut_fe::mem::populate_in_background(v.as_mut_ptr() as *mut u8, len * 8) };
                if prof {
                    flexcut_trace::trace!("ldlt: factor {:.1} MB allocated, faulted in the background", len as f64 * 8e-6);
                }
                (v, Some(g))
            }
            _ => (Vec::new(), None),
        };
        Ok(Self { populating, symbolic, values, scratch: Vec::new(), solve_scratch: Default::default(), solve_work: Default::default(), plan, n: pattern.n, par, factorized: false, inertia: Inertia::default(), ordering })
    }

    /// Number of stored entries of L (values) and its memory [bytes].
    pub fn factor_nnz(&self) -> usize {
        self.symbolic.len_val()
    }

    /// The order.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Threads the factorisation and the solves use (`par`, capped by rayon's pool).
    fn threads(&self) -> usize {
        match self.par {
            Par::Seq => 1,
            Par::Rayon(t) => t.get().min(rayon::current_num_threads()),
        }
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
        self.factorize_impl(pattern, crate::supernodal::Values::Plain(a), true, None)
    }

    /// `scattered_gemm`: false forces the portable update kernel of our factorisation;
    /// `split_min_flops`: overrides the subtree size for parallel splits (tests).
    fn factorize_impl(&mut self, pattern: &SymPattern, a: crate::supernodal::Values<'_>, scattered_gemm: bool, split_min_flops: Option<f64>) -> Result<Inertia> {
        use crate::supernodal::Values;
        assert_eq!(a.len(), pattern.nnz());
        let plain: Vec<f64>;
        let a_plain: &[f64] = match a {
            Values::Plain(v) => v,
            // faer's routine (simplicial analyses) needs the shifted values as one array
            Values::Shifted { k, m, sigma } if self.plan.is_none() => {
                plain = k.iter().zip(m).map(|(a, b)| a - sigma * b).collect();
                &plain
            }
            Values::Shifted { .. } => &[],
        };
        let params: Spec<LdltParams, f64> = Default::default();
        // our factorisation scatters A into the factor itself and needs no faer workspace
        let bytes = if self.plan.is_some() {
            0
        } else {
            let req = self.symbolic.factorize_numeric_ldlt_scratch::<f64>(self.par, params);
            req.size_bytes() + req.align_bytes()
        };
        let prof = flexcut_trace::enabled();
        // fresh buffers are faulted in by background threads while the factorisation already
        // works in them (flexcut_fe::mem: page faults, not flops, dominated on virtual machines)
        let mut populating = Vec::new();
        if self.scratch.len() < bytes {
            self.scratch = Vec::new();
            self.scratch.try_reserve_exact(bytes).map_err(|_| ReduceError::Solver("out of memory for the factorisation workspace".into()))?;
            // SAFETY: MaybeUninit<u8> needs no initialisation
            unsafe { self.scratch.set_len(bytes) };
            // SAFETY: the scratch stays allocated until the guards drop at the end of this call
            populating.push(unsafe { flexcut_fe::mem::populate_in_background(self.scratch.as_mut_ptr() as *mut u8, bytes) });
            if prof {
                flexcut_trace::trace!("ldlt: scratch {:.1} MB allocated, faulted in the background", bytes as f64 / 1e6);
            }
        }
        let len = self.symbolic.len_val();
        if self.values.len() != len {
            self.values = Vec::new();
            self.values = flexcut_fe::mem::try_lazy_zeroed_vec(len).ok_or_else(|| ReduceError::Solver(format!("out of memory for the factor ({len} entries, {:.1} GB)", len as f64 * 8e-9)))?;
            // SAFETY: as above, for the factor values
            populating.push(unsafe { flexcut_fe::mem::populate_in_background(self.values.as_mut_ptr() as *mut u8, len * 8) });
            if prof {
                flexcut_trace::trace!("ldlt: factor {:.1} MB allocated, faulted in the background", len as f64 * 8e-6);
            }
        }
        self.factorized = false;
        let t = std::time::Instant::now();
        let r = match (&self.plan, self.symbolic.raw()) {
            (Some(plan), SymbolicCholeskyRaw::Supernodal(s)) => {
                let cfg = crate::supernodal::Config { threads: self.threads(), scattered_gemm, split_min_flops: split_min_flops.unwrap_or(crate::supernodal::SPLIT_MIN_FLOPS) };
                crate::supernodal::factorize(s, plan, a, &mut self.values, cfg).map_err(|e| ReduceError::Singular(format!("zero pivot at column {} of the ordered matrix", e.column)))
            }
            _ => {
                let mat = SparseColMatRef::new(pattern.faer(), a_plain);
                let stack = MemStack::new(&mut self.scratch[..bytes]);
                let reg = LdltRegularization { dynamic_regularization_signs: None, dynamic_regularization_delta: 0.0, dynamic_regularization_epsilon: 0.0 };
                self.symbolic.factorize_numeric_ldlt(&mut self.values, mat, Side::Lower, reg, self.par, stack, params).map(|_| ()).map_err(|e| ReduceError::Singular(format!("{e:?}")))
            }
        };
        if prof {
            let (fl, ns, big) = self.factor_flops();
            let dt = t.elapsed().as_secs_f64();
            flexcut_trace::trace!("ldlt: numeric factorisation {dt:.3} s, {:.1} GFlop ({:.2} GFlop/s), {ns} supernodes, largest {big:?}", fl * 1e-9, fl * 1e-9 / dt);
        }
        drop(populating);
        self.populating = None;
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
        let threads = self.threads();
        // several threads: one sequential solve per thread on its share of the columns (faer's
        // supernodal solve parallelises only inside the dense blocks, which are thin for a few
        // right-hand sides, so the threads idle otherwise)
        // a few right-hand sides: the two halves of the elimination tree on two threads, each
        // reading only its half of the factor (the solve is memory-bound there)
        if let (Some(plan), SymbolicCholeskyRaw::Supernodal(s)) = (&self.plan, self.symbolic.raw()) {
            if threads >= 2 && rhs.ncols() <= TREE_SOLVE_MAX_RHS && self.n >= SPLIT_SOLVE_MIN_N && plan.has_solve_split() {
                let fwd = self.symbolic.perm().map(|p| p.arrays().0);
                let mut own = crate::supernodal::SolveWork::default();
                let mut guard = self.solve_work.try_lock().ok();
                let work = match guard.as_deref_mut() {
                    Some(w) => w,
                    None => &mut own,
                };
                crate::supernodal::solve_in_place(s, plan, &self.values, fwd, rhs, work, true);
                return;
            }
        }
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
        assert_eq!(k.len(), m.len());
        self.factorize_impl(pattern, crate::supernodal::Values::Shifted { k, m, sigma: s }, true, None)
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

    /// Lower triangle of a perturbed 7-point grid operator minus `shift` I on an
    /// nx x ny x nz grid (values from a fixed LCG), with the grid coordinates.
    fn grid(nx: usize, ny: usize, nz: usize, shift: f64) -> (SymCsc, Vec<[f64; 3]>) {
        let id = |i: usize, j: usize, k: usize| (i + nx * (j + ny * k)) as u32;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut t, mut xyz) = (Vec::new(), Vec::new());
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let a = id(i, j, k);
                    xyz.push([i as f64, j as f64, k as f64]);
                    t.push((a, a, 6.5 + rnd() - shift));
                    for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        let (ii, jj, kk) = (i + di, j + dj, k + dk);
                        if ii < nx && jj < ny && kk < nz {
                            let b = id(ii, jj, kk);
                            t.push((b.max(a), b.min(a), -1.0 + 0.2 * rnd()));
                        }
                    }
                }
            }
        }
        (SymCsc::from_lower_triplets(nx * ny * nz, &t), xyz)
    }

    #[test]
    fn parallel_supernodal_factor_equals_faers_on_an_indefinite_grid() {
        // shift 4 puts about a fifth of the spectrum (0.5..13) below zero: an indefinite factor
        let (a, xyz) = grid(15, 13, 12, 4.0);
        for (coords, name) in [(Some(&xyz[..]), "nested dissection"), (None, "AMD")] {
            let mut reference = SparseLdlt::analyze_with(&a.pattern, coords, Par::Seq).unwrap();
            reference.plan = None;
            let inertia_ref = reference.factorize(&a.pattern, &a.values).unwrap();
            assert!(inertia_ref.negative > 100 && inertia_ref.positive > 100, "{inertia_ref:?}");
            let scale = reference.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (par, gemm, split) in [(Par::Seq, true, None), (Par::rayon(2), true, Some(0.0)), (Par::rayon(2), false, Some(0.0)), (Par::rayon(3), true, Some(1e4))] {
                let mut ours = SparseLdlt::analyze_with(&a.pattern, coords, par).unwrap();
                assert!(ours.plan.is_some(), "{name}: no plan");
                let inertia = ours.factorize_impl(&a.pattern, crate::supernodal::Values::Plain(&a.values), gemm, split).unwrap();
                assert_eq!(inertia, inertia_ref, "{name} {par:?} gemm {gemm}");
                let diff = ours.values.iter().zip(&reference.values).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                assert!(diff <= 1e-11 * scale, "{name} {par:?} gemm {gemm}: factors differ by {diff:e} (scale {scale:e})");
            }
        }
    }

    #[test]
    fn tree_parallel_solve_equals_faers_solve() {
        // positive definite and well conditioned (spectrum about 0.5..13): rounding stays near 1e-15
        let (a, xyz) = grid(30, 28, 25, 0.0);
        let mut f = SparseLdlt::analyze_with(&a.pattern, Some(&xyz), Par::rayon(2)).unwrap();
        f.factorize(&a.pattern, &a.values).unwrap();
        let (plan, s) = match (&f.plan, f.symbolic.raw()) {
            (Some(p), SymbolicCholeskyRaw::Supernodal(s)) => (p, s),
            _ => panic!("no supernodal plan"),
        };
        assert!(plan.has_solve_split(), "grid without a balanced split");
        let n = a.n();
        let b = faer::Mat::<f64>::from_fn(n, 5, |i, j| ((i * 31 + j * 17) % 13) as f64 - 6.0);
        let mut x_ref = b.clone();
        let lref = LdltRef::new(&f.symbolic, &f.values);
        let req = f.symbolic.solve_in_place_scratch::<f64>(5, Par::Seq);
        let mut buf = faer::dyn_stack::MemBuffer::new(req);
        lref.solve_in_place_with_conj(Conj::No, x_ref.as_mut(), Par::Seq, MemStack::new(&mut buf));
        let fwd = f.symbolic.perm().map(|p| p.arrays().0);
        for parallel in [false, true] {
            let mut x = b.clone();
            let mut w = crate::supernodal::SolveWork::default();
            crate::supernodal::solve_in_place(s, plan, &f.values, fwd, x.as_mut(), &mut w, parallel);
            let d = (&x - &x_ref).norm_max() / x_ref.norm_max();
            assert!(d < 1e-12, "parallel {parallel}: relative difference {d:e}");
        }
        // and the residual of the public entry point (which takes the tree path here)
        let mut x = b.clone();
        f.solve_in_place(x.as_mut());
        let d = (&x - &x_ref).norm_max() / x_ref.norm_max();
        assert!(d < 1e-12, "solve_in_place: {d:e}");
    }

    #[test]
    fn parallel_supernodal_factor_reports_a_zero_pivot() {
        // a zero row and column: the pivot of that column is exactly zero
        let t = vec![(0u32, 0u32, 2.0), (1, 0, 1.0), (1, 1, 2.0), (2, 2, 0.0), (3, 3, 1.0), (3, 1, 0.5)];
        let a = SymCsc::from_lower_triplets(4, &t);
        let mut f = SparseLdlt::analyze(&a.pattern, Par::rayon(2)).unwrap();
        let e = f.factorize(&a.pattern, &a.values).unwrap_err().to_string();
        assert!(e.contains("zero pivot"), "{e}");
    }
}

//! Lowest eigenpairs of the generalized symmetric problem K x = lambda M x for large sparse
//! matrices: shift-invert block Lanczos in the M-inner product with full reorthogonalisation and
//! thick (Krylov–Schur) restarts, on a sparse LDL^T factorisation of K - sigma M.
//!
//! Operator: Op = (K - sigma M)^-1 M, self-adjoint in the M-inner product, with eigenvalues
//! theta = 1 / (lambda - sigma). With sigma < 0 and K positive semi-definite, K - sigma M is
//! positive definite and the largest theta belong to the lowest lambda, rigid-body modes
//! (lambda = 0) included: free-free bodies need no special treatment.
//!
//! Block Krylov relation kept throughout: Op V_a = V_a H_a + V_n B E^T, where V_a are the basis
//! vectors already multiplied by Op, V_n the newest block, B its coupling. Ritz pairs
//! (theta, V_a s) have residual ||Op y - theta y||_M = ||B s_last||. When the basis is full, the
//! wanted Ritz vectors are kept (thick restart) and the relation continues with an arrowhead H.
//! (Stewart, "A Krylov–Schur algorithm for large eigenproblems", SIMAX 23 (2001); Grimes, Lewis &
//! Simon, "A shifted block Lanczos algorithm for solving sparse symmetric generalized
//! eigenproblems", SIMAX 15 (1994), for the shift-invert setting and the Sturm check.)
//!
//! Two phases (the shift strategy of Grimes, Lewis & Simon, simplified):
//! - A: sigma_0 < 0. Converges the lowest eigenpairs quickly; stops when the wanted ones have
//!   converged or when the basis is first full, with Ritz estimates of the rest.
//! - B: sigma_1 just above the estimate of the highest wanted eigenvalue. The factorisation of
//!   K - sigma_1 M is indefinite; its inertia says exactly how many eigenvalues lie below
//!   sigma_1 (Sylvester). The converged pairs of phase A are locked (deflated), and Lanczos on
//!   (K - sigma_1 M)^-1 M runs until exactly that many have been found below sigma_1. The
//!   eigenvalues near the top of the range converge fast here, and the same factorisation is the
//!   Sturm-sequence check.
//! Sturm check: the number of negative pivots of K - s M is the number of eigenvalues below s
//! and must equal the number of converged eigenvalues below s, else modes were missed. When
//! phase A alone converges, K - s M is factorised at s just above the highest reported
//! eigenvalue for the check.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
use flexcut_fe::sparse::SymCsc;

use crate::basis::{self, BasisHandle};
use crate::error::{ReduceError, Result};
use crate::ldlt::{Inertia, SparseLdlt};
use crate::{NoProgress, Progress};

/// Which eigenpairs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Want {
    /// the lowest n
    Lowest(usize),
    /// all with lambda below this value [rad^2/s^2]
    Below(f64),
}

impl Want {
    /// All modes below `f_max` Hz.
    pub fn below_hz(f_max: f64) -> Self {
        let w = 2.0 * std::f64::consts::PI * f_max;
        Want::Below(w * w)
    }
}

/// Largest model [DOFs] solved densely when 10 k >= n modes are wanted (see `solve`).
pub const DENSE_MANY_MODES_MAX_N: usize = 3000;

/// Options of the eigen solver.
#[derive(Debug, Clone)]
pub struct EigenOptions {
    /// which eigenpairs
    pub want: Want,
    /// sigma, operator shift [rad^2/s^2]; default -(2 pi * 1 Hz)^2. Must be below the lowest
    /// eigenvalue (for a free body: negative).
    pub shift: Option<f64>,
    /// vectors per Lanczos block (>= the largest multiplicity expected: 6 rigid modes of a free
    /// body, pairs of symmetric sections)
    pub block_size: usize,
    /// relative residual tolerance on theta
    pub tol: f64,
    /// largest basis before a restart (default max(3k, k + 8 block))
    pub max_basis: Option<usize>,
    /// thick restarts before the solve fails
    pub max_restarts: usize,
    /// refuse more modes than this (a huge f_max)
    pub max_modes: usize,
    /// threads of the factorisation and the block operations
    pub par: Par,
    /// seed of the random start block (reproducible runs)
    pub seed: u64,
    /// coordinates [m] of every DOF (its node's position): groups the DOFs of a node for the
    /// ordering and enables the geometric nested dissection
    pub dof_coords: Option<std::sync::Arc<Vec<[f64; 3]>>>,
    /// the fill-reducing ordering candidates (default: all, the least predicted work taken)
    pub ordering: crate::OrderingChoice,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self { want: Want::Lowest(10), shift: None, block_size: 8, tol: 1e-10, max_basis: None, max_restarts: 300, max_modes: 5000, par: Par::rayon(0), seed: 0x5eed_f1e5, dof_coords: None, ordering: crate::OrderingChoice::Best }
    }
}

/// Result of the Sturm-sequence check.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct SturmCheck {
    /// s [rad^2/s^2]
    pub shift: f64,
    /// eigenvalues below s according to the inertia of K - s M
    pub count_below: usize,
    /// converged eigenvalues below s
    pub found_below: usize,
    /// count_below == found_below: no mode was missed
    pub passed: bool,
}

/// Work and wall time of an eigen solve.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct EigenStats {
    /// order of the problem
    pub n: usize,
    /// entries of the factor of K - sigma M
    pub factor_nnz: usize,
    /// work of one numeric factorisation of K - sigma M [flop]
    pub factor_flops: f64,
    /// the fill-reducing ordering used and the candidates' predicted factors
    pub ordering: crate::OrderingReport,
    /// numeric factorisations (the Sturm check's included)
    pub n_factorizations: usize,
    /// block solves with the factor
    pub n_block_solves: usize,
    /// thick restarts
    pub n_restarts: usize,
    /// largest Lanczos basis
    pub basis_size: usize,
    /// vectors per block
    pub block_size: usize,
    /// the shift sigma used [rad^2/s^2]
    pub shift: f64,
    /// ordering and symbolic analysis [s]
    pub seconds_analyze: f64,
    /// numeric factorisation [s]
    pub seconds_factorize: f64,
    /// Lanczos iterations [s]
    pub seconds_iterate: f64,
    /// the Sturm check [s]
    pub seconds_sturm: f64,
    /// solved densely (small problems)
    pub dense: bool,
}

/// The eigenpairs with their residuals and the Sturm check.
#[derive(Debug, Clone)]
pub struct EigenSolution {
    /// lambda = omega^2 [rad^2/s^2], ascending
    pub values: Vec<f64>,
    /// M-normalised eigenvectors (n x n_modes)
    pub vectors: Mat<f64>,
    /// ||K x - lambda M x|| / ||K x|| per mode (for modes with ||K x|| ~ 0, i.e. rigid-body
    /// modes, the denominator is ||K||_max * ||x|| instead)
    pub residuals: Vec<f64>,
    /// the inertia count against the modes found
    pub sturm: SturmCheck,
    /// work and time
    pub stats: EigenStats,
    /// lambda below which an eigenvalue is zero up to round-off [rad^2/s^2] (`rigid_floor`)
    pub zero_below: f64,
}

impl EigenSolution {
    /// The reported modes at zero frequency (rigid-body modes and mechanisms): more than six
    /// for one free body, or any on a constrained one, means a mechanism or unconnected parts.
    pub fn zero_modes(&self) -> usize {
        self.values.iter().filter(|v| v.abs() < self.zero_below).count()
    }

    /// The frequencies [Hz] of the eigenvalues.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.values.iter().map(|&l| lambda_to_hz(l)).collect()
    }
}

/// f = sqrt(lambda) / 2 pi, negative round-off eigenvalues of rigid modes give -sqrt(-lambda).
pub fn lambda_to_hz(l: f64) -> f64 {
    l.signum() * l.abs().sqrt() / (2.0 * std::f64::consts::PI)
}

/// Small deterministic generator for start vectors.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// The shift-invert operator.
struct Operator<'a> {
    m: &'a SymCsc,
    ldlt: SparseLdlt,
    solves: usize,
}

impl Operator<'_> {
    /// W = (K - sigma M)^-1 M X
    fn apply(&mut self, x: MatRef<'_, f64>) -> Mat<f64> {
        let mut w = Mat::<f64>::zeros(x.nrows(), x.ncols());
        mat_m_times(self.m, x, &mut w);
        self.ldlt.solve_in_place(w.as_mut());
        self.solves += 1;
        w
    }

    /// W = (K - sigma M)^-1 Y for Y = M X already known (the basis keeps M V), into `w`.
    fn apply_mx_into(&mut self, mx: MatRef<'_, f64>, mut w: MatMut<'_, f64>) {
        w.copy_from(mx);
        self.ldlt.solve_in_place(w);
        self.solves += 1;
    }
}

/// Buffers of [`mat_m_times_with`], kept between calls: on million-DOF models every call
/// would otherwise fault in a few hundred MB of fresh pages, which on this class of virtual
/// machine costs more than the arithmetic (README.md, performance).
#[derive(Default)]
pub(crate) struct MulScratch {
    xr: Vec<f64>,
    yr: Vec<f64>,
    parts: Vec<Vec<f64>>,
}

/// Y = M X for the columns of X (one pass over M for all columns).
pub(crate) fn mat_m_times(m: &SymCsc, x: MatRef<'_, f64>, y: &mut Mat<f64>) {
    mat_m_times_with(m, x, y.as_mut(), &mut MulScratch::default());
}

/// [`mat_m_times`] with reused buffers.
pub(crate) fn mat_m_times_with(m: &SymCsc, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>, s: &mut MulScratch) {
    let n = x.nrows();
    let p = x.ncols();
    s.xr.resize(n * p, 0.0);
    s.yr.resize(n * p, 0.0);
    let xr = &mut s.xr[..n * p];
    for c in 0..p {
        let col = x.col(c);
        for i in 0..n {
            xr[i * p + c] = col[i];
        }
    }
    m.spmm_rowmajor_with(&s.xr[..n * p], &mut s.yr[..n * p], p, &mut s.parts);
    let yr = &s.yr[..n * p];
    for c in 0..p {
        let mut col = y.as_mut().col_mut(c);
        for i in 0..n {
            col[i] = yr[i * p + c];
        }
    }
}

/// Rows of X processed together by the in-place products below (a small temporary each).
const ROW_CHUNK: usize = 1024;

/// X[:, 0..c] <- X[:, 0..a] S for S of a x c (c <= a), in place by row blocks.
fn right_mul_in_place(x: MatMut<'_, f64>, a: usize, s: MatRef<'_, f64>, par: Par) {
    use rayon::prelude::*;
    let c = s.ncols();
    debug_assert!(c <= a && s.nrows() == a);
    let job = |blk: MatMut<'_, f64>| {
        let mut tmp = Mat::<f64>::zeros(blk.nrows(), c);
        matmul(tmp.as_mut(), Accum::Replace, blk.as_ref().get(.., 0..a), s, 1.0, Par::Seq);
        blk.get_mut(.., 0..c).copy_from(tmp.as_ref());
    };
    match par {
        Par::Seq => {
            let n = x.nrows();
            let mut x = x;
            let mut r0 = 0;
            while r0 < n {
                let r1 = (r0 + ROW_CHUNK).min(n);
                job(x.as_mut().get_mut(r0..r1, ..));
                r0 = r1;
            }
        }
        _ => x.par_row_chunks_mut(ROW_CHUNK).for_each(job),
    }
}

/// Cholesky of a small SPD matrix (upper R with G = R^T R); None if not numerically SPD.
fn small_chol(g: &Mat<f64>) -> Option<Mat<f64>> {
    let p = g.nrows();
    let mut r = Mat::<f64>::zeros(p, p);
    let scale = (0..p).map(|i| g[(i, i)].abs()).fold(0.0, f64::max);
    for j in 0..p {
        let mut d = g[(j, j)];
        for k in 0..j {
            d -= r[(k, j)] * r[(k, j)];
        }
        if !(d > 1e-24 * scale.max(1e-300)) {
            return None;
        }
        let rjj = d.sqrt();
        r[(j, j)] = rjj;
        for i in j + 1..p {
            let mut s = g[(j, i)];
            for k in 0..j {
                s -= r[(k, j)] * r[(k, i)];
            }
            r[(j, i)] = s / rjj;
        }
    }
    Some(r)
}

/// X <- X R^-1 for a small upper triangular R: with the explicit inverse, one GEMM over the
/// tall X (a triangular solve on the transposed view walks X across its columns).
fn right_solve_upper(x: MatMut<'_, f64>, r: &Mat<f64>, par: Par) {
    let p = r.nrows();
    let mut rinv = Mat::<f64>::identity(p, p);
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(r.as_ref(), rinv.as_mut(), Par::Seq);
    right_mul_in_place(x, p, rinv.as_ref(), par);
}

/// Converged eigenvectors that later runs keep M-orthogonal to (deflation).
struct Locked {
    values: Vec<f64>,
    x: Mat<f64>,
    mx: Mat<f64>,
}

/// Which Ritz pairs a run is after.
#[derive(Clone, Copy, Debug)]
enum Select {
    /// the `k` largest theta (lowest lambda above sigma)
    Top(usize),
    /// all `count` eigenpairs with theta < 0 (lambda below sigma), most negative first
    Negatives(usize),
}

struct RunOut {
    /// converged eigenvalues lambda and their vectors (columns of x)
    values: Vec<f64>,
    x: Mat<f64>,
    /// lambda estimates (Ritz values, converged or not) in selection order
    estimates: Vec<f64>,
    complete: bool,
}

struct Lanczos<'o, 'a> {
    op: &'o mut Operator<'a>,
    locked: &'o Locked,
    n: usize,
    cap: usize,
    v: Mat<f64>,
    mv: Mat<f64>,
    h: Mat<f64>,
    m: usize,
    rng: Rng,
    /// the next block and M times it (n x p), reused every step
    w: Mat<f64>,
    mw: Mat<f64>,
    mul: MulScratch,
}

impl Lanczos<'_, '_> {
    /// One block step: W = Op M V_active, M-orthogonalised against the basis, its coefficients
    /// into H, normalised (W = Q B), pushed. Returns B; times the phases into `tprof`.
    fn extend(&mut self, p: usize, par: Par, tprof: &mut [f64; 5]) -> Mat<f64> {
        let a0 = self.m - p; // start of the active block
        let t0 = Instant::now();
        let mut w = std::mem::replace(&mut self.w, Mat::new());
        self.op.apply_mx_into(self.mv.get(.., a0..self.m), w.as_mut());
        tprof[0] += t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let coef = self.orth_against_basis(&mut w, par);
        self.w = w;
        tprof[1] += t0.elapsed().as_secs_f64();
        // fill H column block (symmetric)
        for r in 0..a0 {
            for c in 0..p {
                let v = coef[(r, c)];
                self.h[(r, a0 + c)] = v;
                self.h[(a0 + c, r)] = v;
            }
        }
        for r in 0..p {
            for c in 0..p {
                self.h[(a0 + r, a0 + c)] = 0.5 * (coef[(a0 + r, c)] + coef[(a0 + c, r)]);
            }
        }
        let t0 = Instant::now();
        let b = self.normalize_block(par);
        tprof[2] += t0.elapsed().as_secs_f64();
        let mnew = self.m;
        for r in 0..p {
            for c in 0..p {
                self.h[(mnew + r, a0 + c)] = b[(r, c)];
                self.h[(a0 + c, mnew + r)] = b[(r, c)];
            }
        }
        self.push_block();
        b
    }

    /// The M-normalised Ritz vectors V S[:, picked], written over the basis (no second n x nc
    /// allocation: fresh pages are the dominant cost on large models, docs/performance.md).
    fn ritz_vectors(&mut self, picked: &[usize], s: &Mat<f64>, a: usize, p: usize, par: Par) -> Mat<f64> {
        let nc = picked.len();
        let sk = Mat::<f64>::from_fn(a, nc, |r, c| s[(r, picked[c])]);
        right_mul_in_place(self.v.as_mut(), a, sk.as_ref(), par);
        let mut x = std::mem::replace(&mut self.v, Mat::new());
        x.truncate(self.n, nc);
        let mut c0 = 0;
        while c0 < nc {
            let c1 = (c0 + p).min(nc);
            mat_m_times_with(self.op.m, x.get(.., c0..c1), self.mw.get_mut(.., 0..c1 - c0), &mut self.mul);
            for j in c0..c1 {
                let nrm = x.col(j).iter().zip(self.mw.col(j - c0).iter()).map(|(a, b)| a * b).sum::<f64>().sqrt();
                x.col_mut(j).iter_mut().for_each(|v| *v /= nrm);
            }
            c0 = c1;
        }
        x
    }

    /// Thick restart on the Ritz vectors `keep` (Krylov–Schur): V, MV <- V S_keep, the newest
    /// block after them, H <- diag(theta_keep) with the coupling C = B S_last.
    #[allow(clippy::too_many_arguments)]
    fn thick_restart(&mut self, keep: &[usize], theta: &[f64], s: &Mat<f64>, b: &Mat<f64>, a: usize, p: usize, par: Par) {
        let l = keep.len();
        let sl = Mat::<f64>::from_fn(a, l, |r, c| s[(r, keep[c])]);
        right_mul_in_place(self.v.as_mut(), a, sl.as_ref(), par);
        right_mul_in_place(self.mv.as_mut(), a, sl.as_ref(), par);
        // the newest block moves down to follow the kept vectors (l + p <= a, no overlap)
        self.w.copy_from(self.v.get(.., a..a + p));
        self.v.get_mut(.., l..l + p).copy_from(self.w.as_ref());
        self.w.copy_from(self.mv.get(.., a..a + p));
        self.mv.get_mut(.., l..l + p).copy_from(self.w.as_ref());
        self.h.fill(0.0);
        for (j, &i) in keep.iter().enumerate() {
            self.h[(j, j)] = theta[i];
        }
        for r in 0..p {
            for j in 0..l {
                let mut v = 0.0;
                for c in 0..p {
                    v += b[(r, c)] * sl[(a - p + c, j)];
                }
                self.h[(l + r, j)] = v;
                self.h[(j, l + r)] = v;
            }
        }
        self.m = l + p;
    }

    /// M-orthogonalise W against the locked vectors and V[:, 0..m] (two passes each); returns
    /// the coefficients against V.
    fn orth_against_basis(&self, w: &mut Mat<f64>, par: Par) -> Mat<f64> {
        let m = self.m;
        let p = w.ncols();
        let nl = self.locked.x.ncols();
        let mut total = Mat::<f64>::zeros(m, p);
        for _ in 0..2 {
            if nl > 0 {
                let mut c = Mat::<f64>::zeros(nl, p);
                matmul(c.as_mut(), Accum::Replace, self.locked.mx.transpose(), w.as_ref(), 1.0, par);
                matmul(w.as_mut(), Accum::Add, self.locked.x.as_ref(), c.as_ref(), -1.0, par);
            }
            if m > 0 {
                let mut c = Mat::<f64>::zeros(m, p);
                matmul(c.as_mut(), Accum::Replace, self.mv.get(.., 0..m).transpose(), w.as_ref(), 1.0, par);
                matmul(w.as_mut(), Accum::Add, self.v.get(.., 0..m), c.as_ref(), -1.0, par);
                total += &c;
            }
        }
        total
    }

    /// M-orthonormalises W = self.w (already orthogonal to the basis) in place: afterwards
    /// self.w = Q and self.mw = M Q with W = Q B; returns B.
    fn normalize_block(&mut self, par: Par) -> Mat<f64> {
        let p = self.w.ncols();
        let n = self.n;
        mat_m_times_with(self.op.m, self.w.as_ref(), self.mw.as_mut(), &mut self.mul);
        let mut g = Mat::<f64>::zeros(p, p);
        matmul(g.as_mut(), Accum::Replace, self.w.transpose(), self.mw.as_ref(), 1.0, par);
        let diag_max = (0..p).map(|i| g[(i, i)]).fold(0.0, f64::max);
        if let Some(r1) = small_chol(&g) {
            let min_d = (0..p).map(|i| r1[(i, i)] * r1[(i, i)]).fold(f64::INFINITY, f64::min);
            if min_d > 1e-12 * diag_max {
                right_solve_upper(self.w.as_mut(), &r1, par);
                right_solve_upper(self.mw.as_mut(), &r1, par);
                matmul(g.as_mut(), Accum::Replace, self.w.transpose(), self.mw.as_ref(), 1.0, par);
                if let Some(r2) = small_chol(&g) {
                    right_solve_upper(self.w.as_mut(), &r2, par);
                    right_solve_upper(self.mw.as_mut(), &r2, par);
                    let mut b = Mat::<f64>::zeros(p, p);
                    matmul(b.as_mut(), Accum::Replace, r2.as_ref(), r1.as_ref(), 1.0, par);
                    return b;
                }
                // back to W = (W R1^-1) R1 for the fallback (rare: no copy kept on the fast path)
                right_mul_in_place(self.w.as_mut(), p, r1.as_ref(), par);
            }
        }
        let w = self.w.clone();
        // rank-deficient block (invariant subspace reached, repeated vectors): modified
        // Gram–Schmidt with random replacement of vanished columns
        let mut q = Mat::<f64>::zeros(n, p);
        let mut mq = Mat::<f64>::zeros(n, p);
        let mut b = Mat::<f64>::zeros(p, p);
        let norm0 = diag_max.sqrt().max(1e-300);
        for c in 0..p {
            let mut x = Mat::<f64>::from_fn(n, 1, |i, _| w[(i, c)]);
            let mut replaced = false;
            for attempt in 0..3 {
                for _ in 0..2 {
                    for k in 0..c {
                        let coef: f64 = (0..n).map(|i| mq[(i, k)] * x[(i, 0)]).sum();
                        if !replaced && attempt == 0 {
                            b[(k, c)] += coef;
                        }
                        for i in 0..n {
                            x[(i, 0)] -= coef * q[(i, k)];
                        }
                    }
                    let _ = self.orth_against_basis(&mut x, par);
                }
                let mut mx = Mat::<f64>::zeros(n, 1);
                mat_m_times(self.op.m, x.as_ref(), &mut mx);
                let nrm = (0..n).map(|i| x[(i, 0)] * mx[(i, 0)]).sum::<f64>().max(0.0).sqrt();
                if nrm > 1e-10 * norm0 || (replaced && nrm > 0.0) {
                    if !replaced {
                        b[(c, c)] = nrm;
                    }
                    for i in 0..n {
                        q[(i, c)] = x[(i, 0)] / nrm;
                        mq[(i, c)] = mx[(i, 0)] / nrm;
                    }
                    break;
                }
                // replace with a random vector pushed through the operator (stays in range(Op))
                let r = Mat::<f64>::from_fn(n, 1, |_, _| self.rng.next());
                x = self.op.apply(r.as_ref());
                replaced = true;
            }
        }
        self.w = q;
        self.mw = mq;
        b
    }

    /// Appends self.w (and self.mw = M w) to the basis.
    fn push_block(&mut self) {
        let p = self.w.ncols();
        let m = self.m;
        self.v.get_mut(.., m..m + p).copy_from(self.w.as_ref());
        self.mv.get_mut(.., m..m + p).copy_from(self.mw.as_ref());
        self.m += p;
    }
}

/// Dense symmetric eigen of H[0..a, 0..a] (ascending theta) and eigenvectors.
fn ritz(h: &Mat<f64>, a: usize) -> Result<(Vec<f64>, Mat<f64>)> {
    let hs = Mat::<f64>::from_fn(a, a, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
    let evd = hs.self_adjoint_eigen(Side::Lower).map_err(|e| ReduceError::Solver(format!("dense eigen failed: {e:?}")))?;
    let s = evd.S().column_vector();
    Ok(((0..a).map(|i| s[i]).collect(), evd.U().to_owned()))
}

/// Order of Ritz pairs for a selection: indices into the ascending theta list.
fn order_for(sel: Select, theta: &[f64]) -> Vec<usize> {
    let a = theta.len();
    match sel {
        Select::Top(_) => (0..a).rev().collect(),
        Select::Negatives(_) => {
            let mut neg: Vec<usize> = (0..a).filter(|&i| theta[i] < 0.0).collect(); // ascending: most negative first
            let pos: Vec<usize> = (0..a).rev().filter(|&i| theta[i] >= 0.0).collect();
            neg.extend(pos);
            neg
        }
    }
}

/// Block size and basis capacity (columns of the basis arrays) of a run after `nl` locked
/// pairs, or None when the system is too small for `k_target` pairs.
fn basis_dims(n: usize, nl: usize, k_target: usize, opts: &EigenOptions) -> Option<(usize, usize, usize)> {
    let p = opts.block_size.max(1).min(n.saturating_sub(nl).max(1));
    // about 3 k: each thick restart discards Krylov information, and on the 1M-DOF benchmark
    // (30 modes, block 8) a basis of 95 needed 17 block solves where 63 needed 21 (the solves
    // dominate; the basis costs 16 n bytes per vector)
    let default_basis = (3 * k_target).max(k_target + 8 * p);
    let m_max = opts.max_basis.unwrap_or(default_basis).max(k_target + 3 * p).min(n.saturating_sub(nl + p));
    if m_max < k_target + p {
        return None;
    }
    Some((p, m_max, m_max + p))
}

/// One Krylov–Schur run of the shift-invert operator at `sigma`.
#[allow(clippy::too_many_arguments)]
fn run(op: &mut Operator<'_>, locked: &Locked, sel: Select, sigma: f64, opts: &EigenOptions, stop_fraction: Option<f64>, basis: Option<BasisHandle>, stats: &mut EigenStats, progress: &dyn Progress) -> Result<RunOut> {
    let par = opts.par;
    let n = op.m.n();
    let nl = locked.x.ncols();
    let k_target = match sel {
        Select::Top(k) => k,
        Select::Negatives(c) => c,
    };
    let Some((p, m_max, cap)) = basis_dims(n, nl, k_target, opts) else {
        return Err(ReduceError::Input(format!("{k_target} eigenpairs asked of a system with {n} DOFs: use fewer modes")));
    };
    stats.basis_size = stats.basis_size.max(m_max);
    let t_setup = Instant::now();
    let (v, mv) = basis::take(basis, n, cap);
    if flexcut_trace::enabled() {
        flexcut_trace::trace!("lanczos: basis ready after {:.2} s", t_setup.elapsed().as_secs_f64());
    }
    let mut lz = Lanczos { n, cap, v, mv, h: Mat::<f64>::zeros(cap, cap), m: 0, rng: Rng(opts.seed.wrapping_add(nl as u64 * 7919) | 1), op, locked, w: Mat::new(), mw: Mat::<f64>::zeros(n, p), mul: MulScratch::default() };
    // start block: random vectors pushed through Op (removes components in the null space of M)
    let x0 = Mat::<f64>::from_fn(n, p, |_, _| lz.rng.next());
    let mut w0 = lz.op.apply(x0.as_ref());
    let _ = lz.orth_against_basis(&mut w0, par);
    lz.w = w0;
    let _ = lz.normalize_block(par);
    lz.push_block();
    let prof = flexcut_trace::enabled();
    if prof {
        flexcut_trace::trace!("lanczos: basis allocated and start block in {:.2} s", t_setup.elapsed().as_secs_f64());
    }
    let mut tprof = [0.0f64; 5];
    let mut restarts = 0usize;
    loop {
        let b = lz.extend(p, par, &mut tprof);
        let t0 = Instant::now();
        let a = lz.m - p; // applied vectors
        let (theta, s) = ritz(&lz.h, a)?;
        let res = residual_estimates(&b, &s, a, p);
        let conv = |i: usize| res[i] <= opts.tol * theta[i].abs();
        let order = order_for(sel, &theta);
        let (n_conv, done) = match sel {
            Select::Top(k) => {
                let c = order.iter().take_while(|&&i| conv(i)).count();
                (c, c >= k)
            }
            Select::Negatives(cnt) => {
                let c = order.iter().filter(|&&i| theta[i] < 0.0 && conv(i)).count();
                (c, c >= cnt)
            }
        };
        tprof[3] += t0.elapsed().as_secs_f64();
        if prof {
            flexcut_trace::trace!("lanczos sigma {sigma:.3e}: basis {a}, converged {n_conv}/{k_target}, apply {:.2} s, orth {:.2} s, normalize {:.2} s, ritz {:.2} s, restart {:.2} s", tprof[0], tprof[1], tprof[2], tprof[3], tprof[4]);
        }
        progress.advance((n_conv + nl).min(k_target + nl) as u64, (k_target + nl) as u64);
        let full = lz.m + p > lz.cap;
        // hand over to phase B when phase A stalls: many restarts with part converged
        let stop = match stop_fraction {
            Some(f) => full && (n_conv as f64 >= f * k_target as f64 || (restarts >= 20 && 3 * n_conv >= k_target)),
            None => false,
        };
        if done || stop {
            let t_fin = Instant::now();
            let picked: Vec<usize> = match sel {
                Select::Top(_) => order.iter().copied().take_while(|&i| conv(i)).collect(),
                Select::Negatives(_) => order.iter().copied().filter(|&i| theta[i] < 0.0 && conv(i)).collect(),
            };
            let x = lz.ritz_vectors(&picked, &s, a, p, par);
            let values: Vec<f64> = picked.iter().map(|&i| sigma + 1.0 / theta[i]).collect();
            let estimates: Vec<f64> = order.iter().map(|&i| sigma + 1.0 / theta[i]).collect();
            stats.n_restarts += restarts;
            if prof {
                flexcut_trace::trace!("lanczos: Ritz vectors in {:.2} s", t_fin.elapsed().as_secs_f64());
            }
            return Ok(RunOut { values, x, estimates, complete: done });
        }
        if full {
            let t0 = Instant::now();
            restarts += 1;
            if restarts > opts.max_restarts {
                return Err(ReduceError::NotConverged(format!("{n_conv} of {k_target} eigenpairs converged after {} restarts (basis {m_max}, block {p}); increase the block size or the basis, or move the shift", opts.max_restarts)));
            }
            // thick restart: keep the first l Ritz vectors in selection order
            let l = ((k_target + a) / 2).max(k_target + p / 2).min(a - p).max(1);
            lz.thick_restart(&order[..l], &theta, &s, &b, a, p, par);
            tprof[4] += t0.elapsed().as_secs_f64();
        }
    }
}

/// ||B s_last,i|| per Ritz pair i: the residual estimate of block Lanczos.
fn residual_estimates(b: &Mat<f64>, s: &Mat<f64>, a: usize, p: usize) -> Vec<f64> {
    (0..a)
        .map(|i| {
            let mut acc = 0.0;
            for r in 0..p {
                let mut v = 0.0;
                for c in 0..p {
                    v += b[(r, c)] * s[(a - p + c, i)];
                }
                acc += v * v;
            }
            acc.sqrt()
        })
        .collect()
}

/// Whether `k_want` modes of `n` DOFs go to the dense solver: when the basis would be a large
/// share of the space anyway, and when many modes are asked of a small model (thick-restart
/// Lanczos with a shift near zero stalls there: the high wanted modes are compressed together
/// in 1/(lambda - sigma)), while a dense solve of a few thousand DOFs takes seconds.
fn use_dense(n: usize, k_want: usize, opts: &EigenOptions) -> bool {
    n <= (3 * (k_want + 1) + 4 * opts.block_size.max(1) + 16).max(64) || (n <= DENSE_MANY_MODES_MAX_N && 10 * k_want >= n)
}

/// Solves the eigenproblem. `k` and `m` are symmetric lower-triangle matrices on the same
/// pattern.
pub fn solve(k: &SymCsc, m: &SymCsc, opts: &EigenOptions, progress: &dyn Progress) -> Result<EigenSolution> {
    if k.pattern != m.pattern && *k.pattern != *m.pattern {
        return Err(ReduceError::Input("K and M must share one sparsity pattern (use sparse::union)".into()));
    }
    let n = k.n();
    if n == 0 {
        return Err(ReduceError::Input("the system has no free DOFs (everything is fixed)".into()));
    }
    let sigma0 = opts.shift.unwrap_or(-(2.0 * std::f64::consts::PI).powi(2));
    let mut stats = EigenStats { n, shift: sigma0, block_size: opts.block_size, ..Default::default() };
    if flexcut_trace::enabled() {
        flexcut_trace::trace!("eigen: {n} DOFs, resident {:.0} MB at the start", flexcut_fe::mem::resident_mb());
    }
    let mut basis: Option<BasisHandle> = match opts.want {
        Want::Lowest(c) if !use_dense(n, c, opts) && n >= basis::AHEAD_MIN_N => basis_dims(n, 0, (c + 1).min(n), opts).map(|(_, _, cap)| basis::allocate_ahead(n, cap)),
        _ => None,
    };
    let t = Instant::now();
    let mut ldlt = SparseLdlt::analyze_ordered(&k.pattern, opts.dof_coords.as_ref().map(|c| c.as_slice()), opts.ordering, opts.par)?;
    stats.seconds_analyze = t.elapsed().as_secs_f64();
    stats.factor_nnz = ldlt.factor_nnz();
    stats.factor_flops = ldlt.factor_flops().0;
    stats.ordering = ldlt.ordering.clone();

    // for Below(lambda_max) the Sturm sequence says first how many modes there are
    let t = Instant::now();
    let (k_want, below) = match opts.want {
        Want::Lowest(c) => (c, None),
        Want::Below(lmax) => {
            let (inertia, s_used) = factorize_with_nudge(&mut ldlt, k, m, lmax)?;
            stats.n_factorizations += 1;
            let c = inertia.negative;
            if c > opts.max_modes {
                return Err(ReduceError::Input(format!("{c} modes lie below the requested maximum frequency {:.4} Hz, more than the limit of {} (lower the maximum frequency or ask for a number of modes)", lambda_to_hz(lmax), opts.max_modes)));
            }
            (c, Some((s_used, c)))
        }
    };
    stats.seconds_sturm += t.elapsed().as_secs_f64();
    if k_want == 0 {
        let sh = below.map(|b| b.0).unwrap_or(0.0);
        return Ok(EigenSolution { values: vec![], vectors: Mat::zeros(n, 0), residuals: vec![], sturm: SturmCheck { shift: sh, count_below: 0, found_below: 0, passed: true }, stats, zero_below: rigid_floor(k, m, sigma0) });
    }
    if k_want > n {
        return Err(ReduceError::Input(format!("{k_want} modes asked but the system has only {n} DOFs")));
    }

    // phase A operator at sigma_0
    let t = Instant::now();
    let inertia = ldlt.factorize_shifted(&k.pattern, &k.values, &m.values, sigma0).map_err(|e| match e {
        ReduceError::Singular(s) => ReduceError::Singular(format!("K - sigma M at sigma = {sigma0:.4e} ({s}); choose another shift sigma")),
        e => e,
    })?;
    stats.n_factorizations += 1;
    stats.seconds_factorize += t.elapsed().as_secs_f64();
    if inertia.negative > 0 {
        return Err(ReduceError::Input(format!("{} eigenvalues lie below the shift sigma = {sigma0:.4e} (K is not positive semi-definite, or the shift is too high): lower the shift", inertia.negative)));
    }

    let dense = use_dense(n, k_want, opts);
    stats.dense = dense;
    let floor = rigid_floor(k, m, sigma0);
    let ctx = Shared { k, m, k_want, below, sigma0, floor, opts, progress };
    let (mut values, mut vectors, sturm) = if dense { dense_pairs(&ctx, &mut stats)? } else { sparse_with_cluster(&ctx, ldlt, basis.take(), &mut stats)? };
    if !sturm.passed {
        return Err(ReduceError::Sturm(format!("{} eigenvalues lie below {:.6} Hz but {} were found; increase the block size or the number of modes", sturm.count_below, lambda_to_hz(sturm.shift), sturm.found_below)));
    }
    if values.len() < k_want {
        return Err(ReduceError::NotConverged(format!("{} of {k_want} eigenpairs converged", values.len())));
    }
    values.truncate(k_want);
    vectors = vectors.get(.., 0..k_want).to_owned();
    // report Rayleigh quotients x^T K x / x^T M x: second-order accurate in the vector error,
    // which matters for rigid-body modes (lambda ~ 0), whose Ritz values carry the
    // conditioning of K - sigma M
    let (rq, residuals) = rayleigh_and_residuals(k, m, &vectors, opts.block_size.max(1));
    for (v, q) in values.iter_mut().zip(&rq) {
        *v = *q;
    }
    // every reported eigenvalue below the Sturm shift: the count above compares Ritz values, a
    // poorly converged vector's Rayleigh quotient can lie above its Ritz value (and the shift)
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| **v >= sturm.shift) {
        return Err(ReduceError::Sturm(format!(
            "mode {} ({:.6} Hz) lies above the Sturm shift {:.6} Hz below which {} eigenvalues were counted: it is not converged (relative residual {:.2e}); tighten the tolerance or increase the block size",
            i + 1,
            lambda_to_hz(*v),
            lambda_to_hz(sturm.shift),
            sturm.count_below,
            residuals.get(i).copied().unwrap_or(f64::NAN)
        )));
    }
    Ok(EigenSolution { values, vectors, residuals, sturm, stats, zero_below: floor })
}

/// All pairs of the dense shift-invert problem (small systems), with the Sturm check on them.
fn dense_pairs(ctx: &Shared<'_>, stats: &mut EigenStats) -> Result<(Vec<f64>, Mat<f64>, SturmCheck)> {
    let Shared { k, m, k_want, below, sigma0, floor, .. } = *ctx;
    let t = Instant::now();
    let (values, vectors) = dense_shift_invert(k, m, sigma0)?;
    stats.seconds_iterate += t.elapsed().as_secs_f64();
    if values.len() < k_want {
        return Err(ReduceError::NotConverged(format!("only {} of {k_want} eigenpairs have finite eigenvalues (massless DOFs?)", values.len())));
    }
    let s = match below {
        Some((lmax, _)) => lmax,
        None => sturm_shift(&values, k_want, sigma0, floor),
    };
    let found = values.iter().filter(|&&l| l < s).count();
    let count = below.map(|b| b.1).unwrap_or(found);
    Ok((values, vectors, SturmCheck { shift: s, count_below: count, found_below: found, passed: count == found }))
}

/// The sparse phases (`sparse_pairs`) and, when the wanted modes end inside a rigid-body
/// cluster larger than computed, the whole cluster and one mode above it (regression: a
/// free-free plate with --modes 4 has six rigid modes and was refused).
fn sparse_with_cluster(ctx: &Shared<'_>, ldlt: SparseLdlt, basis: Option<BasisHandle>, stats: &mut EigenStats) -> Result<(Vec<f64>, Mat<f64>, SturmCheck)> {
    let Shared { k, m, k_want, below, sigma0, floor, .. } = *ctx;
    let n = k.n();
    let mut op = Operator { m, ldlt, solves: 0 };
    // one extra converged pair places the Sturm shift in a known gap
    let mut k_int = if below.is_some() { k_want } else { (k_want + 1).min(n) };
    let mut out = sparse_pairs(&mut op, ctx, k_int, basis, stats)?;
    let (values, _, st) = &out;
    // the wanted modes end in the rigid-body cluster, or on a repeated eigenvalue whose last
    // computed member is the last pair: compute the whole cluster and one mode above it
    let ends_in_cluster = below.is_none() && values.get(k_want - 1).is_some_and(|&l| l < floor || values.last().is_some_and(|&last| repeats(last, l) && values.len() > k_want));
    if !st.passed && ends_in_cluster && st.count_below > st.found_below && st.count_below < n {
        k_int = st.count_below + 1;
        let t = Instant::now();
        op.ldlt.factorize_shifted(&k.pattern, &k.values, &m.values, sigma0)?;
        stats.n_factorizations += 1;
        stats.seconds_factorize += t.elapsed().as_secs_f64();
        out = sparse_pairs(&mut op, ctx, k_int, None, stats)?;
    }
    stats.n_block_solves = op.solves;
    Ok(out)
}

/// What the sparse phases share with `solve`.
struct Shared<'a> {
    k: &'a SymCsc,
    m: &'a SymCsc,
    k_want: usize,
    /// for `Want::Below`: the shift used and the count below it
    below: Option<(f64, usize)>,
    sigma0: f64,
    /// rigid-body cluster bound [rad^2/s^2] (`rigid_floor`)
    floor: f64,
    opts: &'a EigenOptions,
    progress: &'a dyn Progress,
}

/// Phase A (Krylov–Schur at sigma_0 for `k_int` pairs) and, when it stalls, phase B (locked
/// pairs, shift above the wanted range); returns the pairs and the Sturm check. `op` holds the
/// factorisation at sigma_0 on entry and may hold another one on return.
fn sparse_pairs(op: &mut Operator<'_>, ctx: &Shared<'_>, k_int: usize, basis: Option<BasisHandle>, stats: &mut EigenStats) -> Result<(Vec<f64>, Mat<f64>, SturmCheck)> {
    let Shared { k, m, k_want, below, sigma0, floor, opts, progress } = *ctx;
    let n = k.n();
    let empty = Locked { values: vec![], x: Mat::zeros(n, 0), mx: Mat::zeros(n, 0) };
    let t = Instant::now();
    // phase A runs to convergence unless it stalls (see `run`): with the Sturm check at the
    // end this beat an early switch to phase B in the benchmarks (README.md)
    let frac = 2.0;
    let a = run(op, &empty, Select::Top(k_int), sigma0, opts, Some(frac), basis, stats, progress)?;
    stats.seconds_iterate += t.elapsed().as_secs_f64();
    let result = if a.complete {
        // phase A found everything: Sturm check at s (or the count for Below)
        let t = Instant::now();
        let out = match below {
            Some((lmax, count)) => {
                let found = a.values.iter().filter(|&&l| l < lmax).count();
                (a.values, a.x, SturmCheck { shift: lmax, count_below: count, found_below: found, passed: found == count })
            }
            None => {
                let s = sturm_shift(&a.values, k_want, sigma0, floor);
                let (inertia, s_used) = factorize_with_nudge(&mut op.ldlt, k, m, s)?;
                stats.n_factorizations += 1;
                let found = a.values.iter().filter(|&&l| l < s_used).count();
                (a.values, a.x, SturmCheck { shift: s_used, count_below: inertia.negative, found_below: found, passed: inertia.negative == found })
            }
        };
        stats.seconds_sturm += t.elapsed().as_secs_f64();
        out
    } else {
        // phase B: lock what converged, move the shift above the wanted range
        let mut mx = Mat::<f64>::zeros(n, a.x.ncols());
        mat_m_times(m, a.x.as_ref(), &mut mx);
        let locked = Locked { values: a.values.clone(), x: a.x, mx };
        let sigma1 = match below {
            Some((lmax, _)) => lmax,
            None => {
                let est = &a.estimates;
                let lk = est.get(k_want - 1).copied().unwrap_or(*est.last().unwrap());
                let next = est.get(k_want).copied().unwrap_or(lk * 1.1);
                lk + 0.5 * (next - lk).max(0.0).min(0.05 * lk.abs()) + 1e-6 * lk.abs()
            }
        };
        let t = Instant::now();
        let (inertia, sigma1) = factorize_with_nudge(&mut op.ldlt, k, m, sigma1)?;
        stats.n_factorizations += 1;
        stats.seconds_factorize += t.elapsed().as_secs_f64();
        let nu = inertia.negative;
        let nl_below = locked.values.iter().filter(|&&l| l < sigma1).count();
        let need = nu.saturating_sub(nl_below);
        let t = Instant::now();
        let b = if need > 0 { run(op, &locked, Select::Negatives(need), sigma1, opts, None, None, stats, progress)? } else { RunOut { values: vec![], x: Mat::zeros(n, 0), estimates: vec![], complete: true } };
        stats.seconds_iterate += t.elapsed().as_secs_f64();
        // merge locked and phase-B pairs
        let nb = b.values.len();
        let nlk = locked.values.len();
        let mut all: Vec<(f64, usize)> = locked.values.iter().copied().enumerate().map(|(i, v)| (v, i)).collect();
        all.extend(b.values.iter().copied().enumerate().map(|(i, v)| (v, nlk + i)));
        all.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap());
        let x = Mat::<f64>::from_fn(n, nlk + nb, |i, j| {
            let src = all[j].1;
            if src < nlk { locked.x[(i, src)] } else { b.x[(i, src - nlk)] }
        });
        let values: Vec<f64> = all.iter().map(|p| p.0).collect();
        let found = values.iter().filter(|&&l| l < sigma1).count();
        (values, x, SturmCheck { shift: sigma1, count_below: nu, found_below: found, passed: found == nu })
    };
    Ok(result)
}

/// Bound of the rigid-body cluster [rad^2/s^2]: eigenvalues below it are zero up to round-off.
/// It is the larger of 1e-6 |sigma| (about a thousandth of the shift's frequency) and the
/// round-off of an eigenvalue computed from K and M, `RIGID_NOISE` eps max_i K_ii / M_ii
/// (the diagonal ratio bounds the largest eigenvalue from below, the scale of the error of a
/// near-zero Ritz value). Regression: the rigid modes of a free-free tet10 plate came out at
/// up to 0.0009 Hz, above 1e-6 |sigma| (0.001 Hz is the bound for the default shift), and
/// the Sturm shift was put between two of them.
fn rigid_floor(k: &SymCsc, m: &SymCsc, sigma: f64) -> f64 {
    let ratio = k.diagonal().iter().zip(m.diagonal()).filter(|(_, mi)| *mi > 0.0).map(|(ki, mi)| ki / mi).fold(0.0, f64::max);
    (1e-6 * sigma.abs()).max(RIGID_NOISE * f64::EPSILON * ratio)
}

/// Multiple of eps max K_ii/M_ii below which an eigenvalue counts as round-off. The rigid
/// modes of the free-free plate lie at 2.5e-3 eps max K_ii/M_ii, so 10 leaves a factor 4000.
/// The bound only places the Sturm shift (above the cluster instead of inside it); an elastic
/// mode below it is still counted and found, so a generous bound costs nothing in correctness.
const RIGID_NOISE: f64 = 10.0;

/// Shift for the Sturm check: inside the gap above the k-th eigenvalue.
/// Eigenvalues below `floor` (`rigid_floor`) form the rigid-body cluster: their spread is
/// round-off, so a shift inside it would factorise the singular K (regression: three modes of
/// a free beam, all rigid, stopped on a zero pivot); when the wanted modes end in the cluster
/// the shift goes above the whole cluster.
fn sturm_shift(values: &[f64], k_want: usize, sigma: f64, floor: f64) -> f64 {
    let mut lk = values[k_want - 1];
    let in_cluster = lk < floor;
    let above = if in_cluster {
        lk = values.iter().copied().filter(|&l| l < floor).fold(lk, f64::max);
        floor
    } else {
        // a repeated eigenvalue (a symmetric part's pairs) is computed split by round-off: a
        // shift between its members would count the uncomputed one (regression: FV12's free
        // plate with 12 modes ends on one of a pair)
        lk = values.iter().copied().filter(|&l| repeats(l, lk)).fold(lk, f64::max);
        lk * (1.0 + 1e-9) + 1e-12 * sigma.abs()
    };
    let next = values.iter().copied().filter(|&l| l > above).fold(f64::INFINITY, f64::min);
    let scale = lk.abs().max(sigma.abs());
    let s = if next.is_finite() { lk + 0.5 * (next - lk).min(0.02 * scale) } else { lk + 0.01 * scale };
    // above the whole cluster, never inside its round-off band
    if in_cluster { s.max(2.0 * floor).min(if next.is_finite() { 0.5 * (floor + next) } else { f64::INFINITY }).max(floor) } else { s }
}

/// Relative spread below which two computed eigenvalues are one repeated eigenvalue [-]:
/// converged Ritz values of a repeated eigenvalue differ by round-off (1e-12 relative and
/// less); 1e-8 is far above that and far below the spacing of distinct FE eigenvalues, and
/// treating two close distinct ones as a pair only moves the Sturm shift above both.
const REPEATED: f64 = 1e-8;

fn repeats(l: f64, lk: f64) -> bool {
    (l - lk).abs() <= REPEATED * lk.abs()
}

/// Factorises K - s M; on a zero pivot moves s by a relative 1e-7 (up to 5 times).
fn factorize_with_nudge(ldlt: &mut SparseLdlt, k: &SymCsc, m: &SymCsc, s: f64) -> Result<(Inertia, f64)> {
    let mut s_try = s;
    for attempt in 0..6 {
        match ldlt.factorize_shifted(&k.pattern, &k.values, &m.values, s_try) {
            Ok(i) => return Ok((i, s_try)),
            Err(ReduceError::Singular(_)) if attempt < 5 => {
                s_try = s * (1.0 + 1e-7 * (attempt as f64 + 1.0)) + 1e-12;
            }
            Err(e) => return Err(e),
        }
    }
    unreachable!()
}

/// Rayleigh quotient x^T K x / x^T M x and residual ||K x - rq M x|| / ||K x|| per column, for
/// `chunk` columns at a time (small buffers, one pass over K and M per chunk).
fn rayleigh_and_residuals(k: &SymCsc, m: &SymCsc, vectors: &Mat<f64>, chunk: usize) -> (Vec<f64>, Vec<f64>) {
    let n = k.n();
    let nc = vectors.ncols();
    let kmax = k.max_abs();
    let mut rq = Vec::with_capacity(nc);
    let mut res = Vec::with_capacity(nc);
    let mut scratch = MulScratch::default();
    let w = chunk.min(nc).max(1);
    let mut kx = Mat::<f64>::zeros(n, w);
    let mut mx = Mat::<f64>::zeros(n, w);
    let mut c0 = 0;
    while c0 < nc {
        let c1 = (c0 + w).min(nc);
        let x = vectors.get(.., c0..c1);
        mat_m_times_with(k, x, kx.get_mut(.., 0..c1 - c0), &mut scratch);
        mat_m_times_with(m, x, mx.get_mut(.., 0..c1 - c0), &mut scratch);
        for j in 0..c1 - c0 {
            let (xc, kc, mc) = (x.col(j), kx.col(j), mx.col(j));
            let xk: f64 = (0..n).map(|i| xc[i] * kc[i]).sum();
            let xm: f64 = (0..n).map(|i| xc[i] * mc[i]).sum();
            let l = xk / xm;
            let r: f64 = (0..n).map(|i| (kc[i] - l * mc[i]).powi(2)).sum::<f64>().sqrt();
            let kxn: f64 = (0..n).map(|i| kc[i].powi(2)).sum::<f64>().sqrt();
            let xn: f64 = (0..n).map(|i| xc[i].powi(2)).sum::<f64>().sqrt();
            let denom = kxn.max(1e-8 * kmax * xn);
            rq.push(l);
            res.push(if denom > 0.0 { r / denom } else { 0.0 });
        }
        c0 = c1;
    }
    (rq, res)
}

/// Dense path for small systems: Cholesky of A = K - sigma M (positive definite), eigen of
/// L^-1 M L^-T. Returns (values ascending, vectors).
fn dense_shift_invert(k: &SymCsc, m: &SymCsc, sigma: f64) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = k.n();
    let kd = k.to_dense();
    let md = m.to_dense();
    let a = Mat::<f64>::from_fn(n, n, |i, j| kd[j * n + i] - sigma * md[j * n + i]);
    let llt = a.llt(Side::Lower).map_err(|_| ReduceError::Singular(format!("K - sigma M is not positive definite at sigma = {sigma:.4e}")))?;
    let l = llt.L();
    let mm = Mat::<f64>::from_fn(n, n, |i, j| md[j * n + i]);
    let mut x = mm.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let c = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c.self_adjoint_eigen(Side::Lower).map_err(|e| ReduceError::Solver(format!("dense eigen failed: {e:?}")))?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let tmax = (0..n).map(|i| s[i].abs()).fold(0.0, f64::max);
    // theta <= 0 (round-off) belongs to massless DOFs: infinite eigenvalues, dropped
    let mut pairs: Vec<(f64, usize)> = (0..n).filter(|&i| s[i] > 1e-13 * tmax).map(|i| (sigma + 1.0 / s[i], i)).collect();
    pairs.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let mut y = Mat::<f64>::from_fn(n, pairs.len(), |i, j| u[(i, pairs[j].1)]);
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    for j in 0..pairs.len() {
        let col: Vec<f64> = (0..n).map(|i| y[(i, j)]).collect();
        let nrm = m.inner(&col, &col).sqrt();
        for i in 0..n {
            y[(i, j)] /= nrm;
        }
    }
    Ok((pairs.iter().map(|p| p.0).collect(), y))
}

/// Convenience: solve with no progress reporting.
pub fn solve_quiet(k: &SymCsc, m: &SymCsc, opts: &EigenOptions) -> Result<EigenSolution> {
    solve(k, m, opts, &NoProgress)
}

//! Equations of motion of the constrained multibody system in absolute coordinates.
//!
//! Per body: position x (world, m), orientation R (unit quaternion; body-frame rotation
//! increments), modal coordinates q; velocities v (world, m/s), omega (body frame, rad/s),
//! q_dot. Virtual displacements delta = (dx world, dtheta body, dq). For a material point at
//! u = x0 + Phi q (body frame) the inertia terms are (Shabana, Dynamics of Multibody Systems,
//! ch. 5, in body-frame angular velocity):
//!
//!   M = [[m I, -R s~, R S_t], [s~ R^T, J(q), S_r(q)], [S_t^T R^T, S_r^T, M_qq]]
//!   g_x = R [w x (w x s) + 2 w x (S_t q_dot)]
//!   g_theta = w x (J w) + 2 sum_k q_dot_k (tr(P_k) w - P_k w)
//!   g_q,k = w^T P_k w - |w|^2 tr(P_k) + 2 w . sum_l q_dot_l W_lk
//!
//! with s = int(rho u), J = int(rho (u.u I - u u^T)), S_r = int(rho u~ Phi),
//! P_k = int(rho phi_k u^T), W_lk = int(rho phi_l x phi_k). Applied forces: gravity
//! (f_x = m g, f_theta = s x R^T g, f_q = S_t^T R^T g), elastic -K_qq q - D_qq q_dot, and
//! force elements through marker Jacobians. The residual is r = M a + g - f + G^T lambda
//! with constraints Phi(positions, t) = 0 and G = dPhi/d(delta).

use crate::dense::dot;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use flexcut_model::geom::{M3, V3, skew};
use flexcut_model::{BodyKind, BodyRef, ElementContext, ElementOutput, JointKind, MarkerState, Model};
use nalgebra::{Quaternion, UnitQuaternion};

/// Offsets of every body in the position and velocity vectors.
#[derive(Debug, Clone)]
pub struct Layout {
    /// length of the position vector (7 + n_k per body)
    pub n_pos: usize,
    /// length of the velocity vector (6 + n_k per body)
    pub n_vel: usize,
    /// first position coordinate of each body
    pub body_pos: Vec<usize>,
    /// first velocity coordinate of each body
    pub body_vel: Vec<usize>,
    /// modal coordinates of each body
    pub body_n: Vec<usize>,
    /// constraint rows per joint: (first row, count, has driver row last)
    pub joint_rows: Vec<(usize, usize, bool)>,
    /// constraint rows
    pub n_con: usize,
    /// first-order states per element
    pub el_state: Vec<(usize, usize)>,
    /// element states
    pub n_y: usize,
}

fn joint_row_count(k: JointKind) -> usize {
    match k {
        JointKind::Fixed => 6,
        JointKind::Revolute => 5,
        JointKind::Prismatic => 5,
        JointKind::Cylindrical => 4,
        JointKind::Spherical => 3,
        JointKind::Universal => 4,
        JointKind::Planar => 3,
        JointKind::Floating => 0,
    }
}

impl Layout {
    /// The velocity coordinates of body b (6 rigid, then its modal ones).
    pub fn body_block(&self, b: usize) -> std::ops::Range<usize> {
        self.body_vel[b]..self.body_vel[b] + 6 + self.body_n[b]
    }

    /// The body that velocity coordinate j belongs to.
    pub fn body_of_vel(&self, j: usize) -> Option<usize> {
        (0..self.body_vel.len()).find(|&b| self.body_block(b).contains(&j))
    }

    /// The layout of `model`: bodies in order, then constraint rows per joint, then element states.
    pub fn new(model: &Model) -> Self {
        let mut body_pos = Vec::new();
        let mut body_vel = Vec::new();
        let mut body_n = Vec::new();
        let (mut np, mut nv) = (0, 0);
        for b in &model.bodies {
            let n = b.n_modes();
            body_pos.push(np);
            body_vel.push(nv);
            body_n.push(n);
            np += 7 + n;
            nv += 6 + n;
        }
        let mut joint_rows = Vec::new();
        let mut nc = 0;
        for j in &model.joints {
            let c = joint_row_count(j.kind) + usize::from(j.driver.is_some());
            joint_rows.push((nc, c, j.driver.is_some()));
            nc += c;
        }
        let mut el_state = Vec::new();
        let mut ny = 0;
        for e in &model.elements {
            el_state.push((ny, e.n_states()));
            ny += e.n_states();
        }
        Self { n_pos: np, n_vel: nv, body_pos, body_vel, body_n, joint_rows, n_con: nc, el_state, n_y: ny }
    }
}

/// Positions of all bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct Positions(pub Vec<f64>);

impl Positions {
    /// The model's initial poses, modal coordinates 0 or as `<flexcut:initial link>` gives them.
    pub fn initial(model: &Model, layout: &Layout) -> Self {
        let mut p = vec![0.0; layout.n_pos];
        for (b, body) in model.bodies.iter().enumerate() {
            let o = layout.body_pos[b];
            p[o..o + 3].copy_from_slice(body.initial.t.as_slice());
            let q = body.initial.r.quaternion();
            p[o + 3] = q.w;
            p[o + 4] = q.i;
            p[o + 5] = q.j;
            p[o + 6] = q.k;
            if let Some(q0) = &body.start.modes {
                p[o + 7..o + 7 + q0.len()].copy_from_slice(q0);
            }
        }
        Positions(p)
    }
    /// Body b's frame origin (world) [m].
    pub fn x(&self, layout: &Layout, b: usize) -> V3 {
        let o = layout.body_pos[b];
        V3::new(self.0[o], self.0[o + 1], self.0[o + 2])
    }
    /// Body b's orientation.
    pub fn quat(&self, layout: &Layout, b: usize) -> UnitQuaternion<f64> {
        let o = layout.body_pos[b];
        UnitQuaternion::new_unchecked(Quaternion::new(self.0[o + 3], self.0[o + 4], self.0[o + 5], self.0[o + 6]))
    }
    /// Body b's modal coordinates [-].
    pub fn q<'a>(&'a self, layout: &Layout, b: usize) -> &'a [f64] {
        let o = layout.body_pos[b] + 7;
        &self.0[o..o + layout.body_n[b]]
    }
    /// pos <- pos (+) delta: x += dx, R <- R exp(dtheta), q += dq (delta in velocity layout).
    pub fn retract(&mut self, layout: &Layout, delta: &[f64]) {
        for b in 0..layout.body_pos.len() {
            let (po, vo, n) = (layout.body_pos[b], layout.body_vel[b], layout.body_n[b]);
            for k in 0..3 {
                self.0[po + k] += delta[vo + k];
            }
            let th = V3::new(delta[vo + 3], delta[vo + 4], delta[vo + 5]);
            if th.norm_squared() > 0.0 {
                let q = self.quat(layout, b) * UnitQuaternion::from_scaled_axis(th);
                let q = UnitQuaternion::new_normalize(*q.quaternion());
                let c = q.quaternion();
                self.0[po + 3] = c.w;
                self.0[po + 4] = c.i;
                self.0[po + 5] = c.j;
                self.0[po + 6] = c.k;
            }
            for k in 0..n {
                self.0[po + 7 + k] += delta[vo + 6 + k];
            }
        }
    }
}

/// What of a flexible body's deformation a marker follows: an interface node's translation and
/// rotation, an output node's translation, or nothing (the body frame only).
enum Follow<'a> {
    Frame,
    Interface(&'a flexcut_model::flexible::FlexInterface),
    Node(&'a flexcut_model::flexible::FlexData, usize),
}

impl<'a> Follow<'a> {
    fn of(kind: &'a BodyKind, mk: &flexcut_model::Marker) -> Self {
        match (kind, mk.interface, mk.node) {
            (BodyKind::Flexible(f), Some(i), _) => Follow::Interface(&f.interfaces[i]),
            (BodyKind::Flexible(f), None, Some(nd)) => Follow::Node(f, nd),
            _ => Follow::Frame,
        }
    }
    fn moves(&self) -> bool {
        !matches!(self, Follow::Frame)
    }
    /// Translation [m] and rotation [rad] per unit modal coordinate k, body axes.
    fn shape(&self, k: usize) -> (V3, V3) {
        match self {
            Follow::Frame => (V3::zeros(), V3::zeros()),
            Follow::Interface(itf) => (V3::from(itf.phi[k]), V3::from(itf.psi[k])),
            Follow::Node(f, nd) => (V3::from(f.shapes[k][*nd]), V3::zeros()),
        }
    }
}

/// Kinematics of a marker and its virtual-displacement maps: dp = Jp d, dtheta_world = Jr d
/// with d the velocity-level coordinates of its body (columns of length 6 + n).
#[derive(Debug, Clone)]
pub struct MarkerKin {
    /// its body (None: the ground)
    pub body: Option<usize>,
    /// position (world) [m]
    pub p: V3,
    /// orientation (world)
    pub r: M3,
    /// velocity (world) [m/s]
    pub v: V3,
    /// angular velocity (world) [rad/s]
    pub w: V3,
    /// acceleration (filled when asked) [m/s^2]
    pub acc: V3,
    /// angular acceleration (world, filled when asked) [rad/s^2]
    pub alpha: V3,
    /// dp = Jp d, one column per velocity coordinate of its body
    pub jp: Vec<V3>,
    /// dtheta_world = Jr d
    pub jr: Vec<V3>,
}

/// Per-body quantities at the current state (inertia and forces), computed once per
/// evaluation.
#[derive(Debug, Clone, Default)]
pub struct BodyEval {
    /// orientation R
    pub r: M3,
    /// origin (world) [m]
    pub x: V3,
    /// first moment s(q) in body axes [kg m]
    pub s: V3,
    /// inertia J(q) about the origin, body axes [kg m^2]
    pub j: M3,
    /// S_r(q) columns
    pub sr: Vec<V3>,
    /// P_k
    pub p: Vec<M3>,
    /// sum_l W_lk q_dot_l per mode k [kg/s] (the Coriolis terms of the modal rows)
    pub cor: Vec<V3>,
}

/// Scratch reused by every evaluation.
#[derive(Debug, Clone, Default)]
pub struct Work {
    /// per body
    pub bodies: Vec<BodyEval>,
    /// per marker (None until evaluated)
    pub markers: Vec<Option<MarkerKin>>,
    /// per force element, its last output
    pub el_out: Vec<ElementOutput>,
    /// marker states handed to an element
    pub ms: Vec<MarkerState>,
    /// scratch of the products of the body being evaluated (sum_l S_kl q_l, sum_l W_lk q_l, ...)
    pub fq: Vec<f64>,
    /// element histories (committed after accepted steps), by element
    pub histories: Vec<Option<Box<dyn flexcut_model::ElementHistory>>>,
    /// per body, the inertia load parameters p and K_G(p) = sum_c p_c kg_inertia[c] last formed
    /// (row-major n x n): the finite-difference columns of modal positions and rates (and,
    /// without gravity, of the frame's position) leave p unchanged, so they reuse it instead of
    /// summing twelve n x n matrices each
    pub kg_sum: Vec<([f64; 12], Vec<f64>)>,
}

/// Everything one evaluation produces.
#[derive(Debug, Clone)]
pub struct Eval {
    /// r = M a + g - f + G^T lambda
    pub r: Vec<f64>,
    /// Phi
    pub phi: Vec<f64>,
    /// G (n_con x n_vel, row-major)
    pub g: Vec<f64>,
    /// block-diagonal mass matrix (n_vel x n_vel, row-major)
    pub m: Vec<f64>,
    /// element state rates
    pub ydot: Vec<f64>,
    /// applied generalized forces per source (for inspection): gravity, elastic, elements, supports
    pub f_gravity: Vec<f64>,
    /// elastic and modal damping forces
    pub f_elastic: Vec<f64>,
    /// force-element forces
    pub f_elements: Vec<f64>,
    /// support penalty forces
    pub f_supports: Vec<f64>,
    /// geometric (stress) stiffening of flexible bodies under their inertia loads,
    /// -K_G(p) q on the modal rows (`FlexData::kg_inertia`)
    pub f_stiffening: Vec<f64>,
    /// quadratic velocity terms
    pub g_quad: Vec<f64>,
}

impl Eval {
    /// Zero buffers sized for layout `l`.
    pub fn new(l: &Layout) -> Self {
        Self {
            r: vec![0.0; l.n_vel],
            phi: vec![0.0; l.n_con],
            g: vec![0.0; l.n_con * l.n_vel],
            m: vec![0.0; l.n_vel * l.n_vel],
            ydot: vec![0.0; l.n_y],
            f_gravity: vec![0.0; l.n_vel],
            f_elastic: vec![0.0; l.n_vel],
            f_elements: vec![0.0; l.n_vel],
            f_supports: vec![0.0; l.n_vel],
            f_stiffening: vec![0.0; l.n_vel],
            g_quad: vec![0.0; l.n_vel],
        }
    }
}

/// What to compute.
#[derive(Debug, Clone, Copy)]
pub struct What {
    /// assemble the mass matrix
    pub mass: bool,
    /// kept for callers; the constraint Jacobian is always evaluated (regression: a stale G in
    /// G^T lambda made constraint forces do work, crates/flexcut-dynamics/tests/rigid.rs slider-crank)
    pub jacobian: bool,
    /// scale of gravity (load stepping)
    pub gravity_scale: f64,
    /// include the penalty forces of unilateral supports
    pub supports: bool,
    /// static solution: force elements write their static residuals instead of state rates
    pub statics: bool,
    /// a finite-difference column: only this body's coordinates differ from the state of the
    /// last evaluation into the same `Work`, so the other bodies, their markers and the force
    /// elements without a marker on it are taken from there instead of being recomputed
    pub only_body: Option<usize>,
    /// evaluate the bodies' own terms (inertia, gravity, elastic and stiffening forces) and
    /// the residual; false for a tangent column that takes them analytically
    /// (body_tangent.rs): only the body frames, markers, force elements, supports and
    /// constraint rows are evaluated, and `Eval::r` is left as it was
    pub body_terms: bool,
}

impl Default for What {
    fn default() -> Self {
        Self { mass: true, jacobian: true, gravity_scale: 1.0, supports: true, statics: false, only_body: None, body_terms: true }
    }
}

/// The evaluator: model + layout.
pub struct System<'a> {
    /// the model
    pub model: &'a Model,
    /// where each body's coordinates are
    pub layout: Layout,
    /// per flexible body, its O(n^2) invariants as matrices for matrix-vector products
    products: Vec<Option<Products>>,
}

/// A flexible body's invariants that enter an evaluation through sums over all modes, laid
/// out so each sum reads memory once and in order: they are most of the cost of an
/// evaluation at many modes (at 500 modes the 9 n^2 entries of F alone are 18 MB, read once
/// per Newton iteration). F_kl = S_kl - W_kl~ / 2 with S_kl its symmetric part: F_lk = F_kl^T
/// makes S symmetric in (k, l) and W antisymmetric, so both are kept as one triangle.
struct Products {
    /// S_kl for l >= k, row by row (k, then l = k..n), 6 entries each (xx, yy, zz, xy, xz, yz)
    /// [kg]
    s: Vec<f64>,
    /// W_lk for l > k, row by row, 3 entries each [kg]
    w: Vec<f64>,
    /// M_qq [kg m^2 per unit q^2], K_qq [N m], D_qq [N m s]
    m: Square,
    k: Square,
    d: Square,
}

/// An n x n modal matrix for y += A x: its diagonal when every off-diagonal entry is zero (an
/// orthonormalised super-element's M_qq, K_qq and modal D_qq, whose round-off couplings
/// `flexcut_model::flexible` zeroes when the body is read), its upper triangle row by row when it is symmetric (to 1e-12 of its largest entry: the
/// reductions form them as E^T K E), else all of it. The three products were a quarter of
/// the work of a residual of a 100-mode body while the matrices are diagonal.
enum Square {
    Diagonal(Vec<f64>),
    Symmetric(Vec<f64>),
    Full(Mat<f64>),
}

impl Square {
    fn of(v: &[f64], n: usize) -> Self {
        let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || v[i * n + j] == 0.0));
        if diagonal {
            return Square::Diagonal((0..n).map(|i| v[i * n + i]).collect());
        }
        let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let symmetric = (0..n).all(|i| (i + 1..n).all(|j| (v[i * n + j] - v[j * n + i]).abs() <= 1e-12 * max));
        if symmetric { Square::Symmetric((0..n).flat_map(|i| (i..n).map(move |j| (i, j))).map(|(i, j)| 0.5 * (v[i * n + j] + v[j * n + i])).collect()) } else { Square::Full(Mat::from_fn(n, n, |i, j| v[i * n + j])) }
    }

    /// y += A x
    fn add_times(&self, x: &[f64], y: &mut [f64]) {
        match self {
            Square::Diagonal(a) => y.iter_mut().zip(a.iter().zip(x)).for_each(|(y, (a, x))| *y += a * x),
            Square::Full(a) => {
                let dst = MatMut::from_column_major_slice_mut(y, a.nrows(), 1);
                matmul(dst, Accum::Add, a.as_ref(), MatRef::from_column_major_slice(x, x.len(), 1), 1.0, Par::Seq);
            }
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 (simd::avx2)
            Square::Symmetric(a) if simd::avx2() => unsafe { simd::sym_add(a, x, y) },
            Square::Symmetric(a) => sym_add_in(a, x, y),
        }
    }
}

impl Products {
    fn of(f: &flexcut_model::flexible::FlexData) -> Self {
        let n = f.n;
        let (mut s, mut w) = (Vec::with_capacity(3 * n * (n + 1)), Vec::with_capacity(3 * n * n));
        for k in 0..n {
            for l in k..n {
                // the two stored copies of a pair averaged: equal up to the round-off of their
                // integration
                let fs = (f.f_mom[k * n + l] + f.f_mom[k * n + l].transpose() + f.f_mom[l * n + k] + f.f_mom[l * n + k].transpose()) * 0.25;
                s.extend_from_slice(&[fs[(0, 0)], fs[(1, 1)], fs[(2, 2)], fs[(0, 1)], fs[(0, 2)], fs[(1, 2)]]);
                if l > k {
                    w.extend_from_slice(((f.w_mom[l * n + k] - f.w_mom[k * n + l]) * 0.5).as_slice());
                }
            }
        }
        Self { s, w, m: Square::of(&f.m_qq, n), k: Square::of(&f.k_qq, n), d: Square::of(&f.d_qq, n) }
    }

    /// y = sum_l S_kl x_l (s_times_in's layout).
    fn s_times(&self, x: &[f64], y: &mut Vec<f64>) {
        #[cfg(target_arch = "x86_64")]
        if simd::avx2() {
            // SAFETY: the CPU has AVX2 (simd::avx2)
            return unsafe { simd::s_times(&self.s, x, y) };
        }
        s_times_in(&self.s, x, y)
    }

    /// y = (sum_l W_lk x_l, sum_l W_lk z_l) (w_times_in's layout).
    fn w_times(&self, x: &[f64], z: &[f64], y: &mut Vec<f64>) {
        #[cfg(target_arch = "x86_64")]
        if simd::avx2() {
            // SAFETY: as in s_times
            return unsafe { simd::w_times(&self.w, x, z, y) };
        }
        w_times_in(&self.w, x, z, y)
    }
}

/// y_k = sum_l S_kl x_l over the triangle `s` (Products::s), 6 entries per mode. (Measured
/// against a layout entry by entry along l, which vectorises four-wide but reads six streams:
/// this one was faster at 100 and at 500 modes.)
#[inline(always)]
fn s_times_in(s: &[f64], x: &[f64], y: &mut Vec<f64>) {
    let n = x.len();
    y.clear();
    y.resize(6 * n, 0.0);
    let mut off = 0;
    for k in 0..n {
        let row = &s[off..off + 6 * (n - k)];
        off += 6 * (n - k);
        let xk = x[k];
        let mut acc: [f64; 6] = std::array::from_fn(|e| row[e] * xk);
        let (_, rest) = y.split_at_mut(6 * (k + 1));
        for ((blk, yl), &xl) in row[6..].chunks_exact(6).zip(rest.chunks_exact_mut(6)).zip(&x[k + 1..]) {
            for e in 0..6 {
                acc[e] += blk[e] * xl;
                yl[e] += blk[e] * xk;
            }
        }
        for e in 0..6 {
            y[6 * k + e] += acc[e];
        }
    }
}

/// y_k = (sum_l W_lk x_l, sum_l W_lk z_l) over the triangle `w` (Products::w), 6 entries per
/// mode: one pass over W for the modal coordinates and their rates.
#[inline(always)]
fn w_times_in(w: &[f64], x: &[f64], z: &[f64], y: &mut Vec<f64>) {
    let n = x.len();
    y.clear();
    y.resize(6 * n, 0.0);
    let mut off = 0;
    for k in 0..n {
        let row = &w[off..off + 3 * (n - k - 1)];
        off += 3 * (n - k - 1);
        let (xk, zk) = (x[k], z[k]);
        let mut acc = [0.0; 6];
        let (_, rest) = y.split_at_mut(6 * (k + 1));
        // the row holds W_lk for l > k; W_kl = -W_lk
        for (((blk, yl), &xl), &zl) in row.chunks_exact(3).zip(rest.chunks_exact_mut(6)).zip(&x[k + 1..]).zip(&z[k + 1..]) {
            for e in 0..3 {
                acc[e] += blk[e] * xl;
                acc[3 + e] += blk[e] * zl;
                yl[e] -= blk[e] * xk;
                yl[3 + e] -= blk[e] * zk;
            }
        }
        for e in 0..6 {
            y[6 * k + e] += acc[e];
        }
    }
}

/// Returns s . x and adds a s to y, in one pass over s (four partial sums, so both
/// vectorise).
#[inline(always)]
fn dot_axpy(s: &[f64], x: &[f64], a: f64, y: &mut [f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (sc, xc, yc) = (s.chunks_exact(4), x.chunks_exact(4), y.chunks_exact_mut(4));
    let done = s.len() - sc.remainder().len();
    for ((s4, x4), y4) in sc.zip(xc).zip(yc) {
        for i in 0..4 {
            acc[i] += s4[i] * x4[i];
            y4[i] += s4[i] * a;
        }
    }
    let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in done..s.len() {
        sum += s[i] * x[i];
        y[i] += s[i] * a;
    }
    sum
}

/// y += A x over the upper triangle `a` (row by row) of a symmetric A.
#[inline(always)]
fn sym_add_in(a: &[f64], x: &[f64], y: &mut [f64]) {
    let n = x.len();
    let mut off = 0;
    for k in 0..n {
        let row = &a[off..off + n - k];
        off += n - k;
        let (head, tail) = y.split_at_mut(k + 1);
        head[k] += row[0] * x[k] + dot_axpy(&row[1..], &x[k + 1..], x[k], tail);
    }
}

/// The O(n^2) kernels compiled a second time for AVX2, chosen at run time: one binary that
/// is fast on the machines that have it. The same operations in the same order (no fused
/// multiply-add), so results do not depend on the machine.
#[cfg(target_arch = "x86_64")]
mod simd {
    /// Whether this CPU has AVX2 (the detection is cached by std).
    pub(super) fn avx2() -> bool {
        std::is_x86_feature_detected!("avx2")
    }

    /// `s_times_in` with AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2 (`avx2()`).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn s_times(s: &[f64], x: &[f64], y: &mut Vec<f64>) {
        super::s_times_in(s, x, y)
    }

    /// `w_times_in` with AVX2.
    ///
    /// # Safety
    /// As `s_times`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn w_times(w: &[f64], x: &[f64], z: &[f64], y: &mut Vec<f64>) {
        super::w_times_in(w, x, z, y)
    }

    /// `sym_add_in` with AVX2.
    ///
    /// # Safety
    /// As `s_times`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sym_add(a: &[f64], x: &[f64], y: &mut [f64]) {
        super::sym_add_in(a, x, y)
    }
}

impl<'a> System<'a> {
    /// The evaluator of `model`.
    pub fn new(model: &'a Model) -> Self {
        let products = model.bodies.iter().map(|b| b.flex().map(Products::of)).collect();
        Self { model, layout: Layout::new(model), products }
    }

    /// Fresh evaluation scratch, with new element histories.
    pub fn work(&self) -> Work {
        let mut w = Work { bodies: vec![BodyEval::default(); self.model.bodies.len()], markers: vec![None; self.model.markers.len()], ..Default::default() };
        for e in &self.model.elements {
            w.el_out.push(ElementOutput::new(e.markers().len(), e.n_states(), e.channels().len()));
            w.histories.push(e.new_history());
        }
        w
    }

    /// Commits the element histories at the end of an accepted step; `work.markers` must hold
    /// the marker kinematics of that state (`Integrator::step` ends with an evaluation at it).
    pub fn commit(&self, t: f64, y: &[f64], work: &mut Work) {
        let l = &self.layout;
        for (ei, el) in self.model.elements.iter().enumerate() {
            let Some(mut h) = work.histories[ei].take() else { continue };
            gather_marker_states(el.markers(), &work.markers, &mut work.ms);
            let (yo, yn) = l.el_state[ei];
            let ctx = ElementContext { t, markers: &work.ms, states: &y[yo..yo + yn], statics: false, history: None };
            el.commit(&ctx, h.as_mut());
            work.histories[ei] = Some(h);
        }
    }

    fn body_eval(&self, pos: &Positions, vel: &[f64], b: usize, out: &mut BodyEval, fq: &mut Vec<f64>) {
        let l = &self.layout;
        let body = &self.model.bodies[b];
        out.r = *pos.quat(l, b).to_rotation_matrix().matrix();
        out.x = pos.x(l, b);
        match &body.kind {
            BodyKind::Rigid { first_moment, inertia, .. } => {
                out.s = *first_moment;
                out.j = *inertia;
                out.sr.clear();
                out.p.clear();
            }
            BodyKind::Flexible(f) => {
                let n = f.n;
                let q = pos.q(l, b);
                let mut s = f.first_moment;
                for k in 0..n {
                    s += f.s_t[k] * q[k];
                }
                out.s = s;
                let pr = self.products[b].as_ref().expect("a flexible body has its products");
                // sum_l W_lk q_l = S_r,k(q) - S_r,k(0), and sum_l W_lk q_dot_l
                let vo = l.body_vel[b];
                pr.w_times(q, &vel[vo + 6..vo + 6 + n], fq);
                out.sr.clear();
                out.sr.extend((0..n).map(|k| f.s_r0[k] + V3::new(fq[6 * k], fq[6 * k + 1], fq[6 * k + 2])));
                out.cor.clear();
                out.cor.extend((0..n).map(|k| V3::new(fq[6 * k + 3], fq[6 * k + 4], fq[6 * k + 5])));
                // Fq_k = sum_l F_kl q_l = sum_l S_kl q_l - (sum_l W_kl q_l)~ / 2, W_kl = -W_lk
                // (F - F^T = -W~ with W as system.rs's header defines it)
                pr.s_times(q, fq);
                let fq_k = |k: usize| {
                    let y = &fq[6 * k..6 * k + 6];
                    let a = (out.sr[k] - f.s_r0[k]) * 0.5;
                    M3::new(y[0], y[3] - a.z, y[4] + a.y, y[3] + a.z, y[1], y[5] - a.x, y[4] - a.y, y[5] + a.x, y[2])
                };
                // Delta U2 = sum_l q_l (X_l + X_l^T) + sum_k q_k Fq_k
                let mut du2 = M3::zeros();
                for k in 0..n {
                    du2 += (f.x_mom[k] + f.x_mom[k].transpose() + fq_k(k)) * q[k];
                }
                out.j = f.inertia + M3::identity() * du2.trace() - du2;
                out.p.clear();
                out.p.extend((0..n).map(|k| f.x_mom[k].transpose() + fq_k(k)));
            }
        }
    }

    /// Marker kinematics from the body evaluation.
    fn marker_kin(&self, pos: &Positions, vel: &[f64], acc: Option<&[f64]>, m: usize, be: &[BodyEval], jac: bool) -> MarkerKin {
        let mk = &self.model.markers[m];
        let l = &self.layout;
        match mk.body {
            BodyRef::Ground => MarkerKin { body: None, p: mk.local.t, r: mk.local.matrix(), v: V3::zeros(), w: V3::zeros(), acc: V3::zeros(), alpha: V3::zeros(), jp: vec![], jr: vec![] },
            BodyRef::Body(b) => {
                let e = &be[b];
                let n = l.body_n[b];
                let vo = l.body_vel[b];
                let v = V3::new(vel[vo], vel[vo + 1], vel[vo + 2]);
                let w = V3::new(vel[vo + 3], vel[vo + 4], vel[vo + 5]);
                let qd = &vel[vo + 6..vo + 6 + n];
                let mut u = mk.local.t;
                let mut ud = V3::zeros();
                let mut th = V3::zeros();
                let mut thd = V3::zeros();
                let follow = Follow::of(&self.model.bodies[b].kind, mk);
                if follow.moves() {
                    let q = pos.q(l, b);
                    for k in 0..n {
                        let (phi, psi) = follow.shape(k);
                        u += phi * q[k];
                        ud += phi * qd[k];
                        th += psi * q[k];
                        thd += psi * qd[k];
                    }
                }
                let rl = *UnitQuaternion::from_scaled_axis(th).to_rotation_matrix().matrix();
                let p = e.x + e.r * u;
                let r = e.r * rl * mk.local.matrix();
                let pv = v + e.r * (w.cross(&u) + ud);
                let ww = e.r * (w + thd);
                let mut a_out = V3::zeros();
                let mut alpha = V3::zeros();
                if let Some(a) = acc {
                    let ax = V3::new(a[vo], a[vo + 1], a[vo + 2]);
                    let wd = V3::new(a[vo + 3], a[vo + 4], a[vo + 5]);
                    let mut udd = V3::zeros();
                    let mut thdd = V3::zeros();
                    if follow.moves() {
                        for k in 0..n {
                            let (phi, psi) = follow.shape(k);
                            udd += phi * a[vo + 6 + k];
                            thdd += psi * a[vo + 6 + k];
                        }
                    }
                    a_out = ax + e.r * (wd.cross(&u) + w.cross(&w.cross(&u)) + 2.0 * w.cross(&ud) + udd);
                    // d/dt (R (w + thd)) with dR/dt = R w~ (w in body axes)
                    alpha = e.r * (wd + thdd + w.cross(&thd));
                }
                let (mut jp, mut jr) = (Vec::new(), Vec::new());
                if jac {
                    jp.reserve(6 + n);
                    jr.reserve(6 + n);
                    for k in 0..3 {
                        jp.push(V3::ith(k, 1.0));
                        jr.push(V3::zeros());
                    }
                    // dp = -R u~ dtheta ; dtheta_w = R dtheta
                    let ru = -(e.r * skew(&u));
                    for k in 0..3 {
                        jp.push(ru.column(k).into_owned());
                        jr.push(e.r.column(k).into_owned());
                    }
                    for k in 0..n {
                        let (phi, psi) = follow.shape(k);
                        jp.push(e.r * phi);
                        jr.push(e.r * psi);
                    }
                }
                MarkerKin { body: Some(b), p, r, v: pv, w: ww, acc: a_out, alpha, jp, jr }
            }
        }
    }

    /// Reaction force and torque (world frame) that the joint applies to its child marker j:
    /// F = -sum_r lambda_r dPhi_r/dp_j, T = -sum_r lambda_r dPhi_r/dtheta_j.
    pub fn joint_reaction(&self, t: f64, pos: &Positions, vel: &[f64], acc: &[f64], lambda: &[f64], joint: usize, work: &mut Work) -> (V3, V3, MarkerKin) {
        let jt = &self.model.joints[joint];
        let mi = self.marker(pos, vel, acc, jt.marker_i, work);
        let mj = self.marker(pos, vel, acc, jt.marker_j, work);
        let (r0, _, _) = self.layout.joint_rows[joint];
        let (mut f, mut tq) = (V3::zeros(), V3::zeros());
        let mut k = 0;
        joint_rows(jt.kind, jt.driver.as_ref().map(|d| d.value(t)), &mi, &mj, &mut |_, _, _, dpj, dtj| {
            f -= dpj * lambda[r0 + k];
            tq -= dtj * lambda[r0 + k];
            k += 1;
        });
        (f, tq, mi)
    }

    /// Marker kinematics (with acceleration) for outputs.
    pub fn marker(&self, pos: &Positions, vel: &[f64], acc: &[f64], m: usize, work: &mut Work) -> MarkerKin {
        if let BodyRef::Body(b) = self.model.markers[m].body {
            self.body_frame(pos, b, &mut work.bodies[b]);
        }
        self.marker_kin(pos, vel, Some(acc), m, &work.bodies, false)
    }

    /// Evaluates the residual r = M a + g - f + G^T lambda, constraints and element rates.
    #[allow(clippy::too_many_arguments)]
    pub fn eval(&self, t: f64, pos: &Positions, vel: &[f64], acc: &[f64], lambda: &[f64], y: &[f64], what: What, work: &mut Work, out: &mut Eval) {
        self.clear_outputs(what, out);
        self.body_kinematics(pos, vel, what, work);
        if what.body_terms {
            self.body_forces(pos, vel, what, work, out);
        }
        self.marker_kinematics(pos, vel, what, work);
        self.element_forces(t, y, what, work, out);
        if what.supports {
            self.support_forces(work, out);
        }
        self.constraint_rows(t, what, work, out);
        if what.body_terms {
            self.stiffening_forces(pos, vel, acc, what, work, out);
            self.residual(acc, lambda, work, out);
        }
    }

    /// The stress stiffening of the flexible bodies that carry `kg_inertia`: f = -K_G(p) q with
    /// p = (R^T (a0 - g), alpha, w_x^2, w_y^2, w_z^2, w_x w_y, w_x w_z, w_y w_z) of the body
    /// frame at this iterate (the accelerations are the iterate's; the Newton matrix leaves out
    /// their small dependence, of the order of q). Every body each time: it reads the
    /// accelerations, which a finite-difference column of another body also moves.
    fn stiffening_forces(&self, pos: &Positions, vel: &[f64], acc: &[f64], what: What, work: &mut Work, out: &mut Eval) {
        let l = &self.layout;
        let g = self.model.gravity * what.gravity_scale;
        out.f_stiffening.iter_mut().for_each(|x| *x = 0.0);
        if work.kg_sum.len() != self.model.bodies.len() {
            work.kg_sum = vec![([f64::NAN; 12], Vec::new()); self.model.bodies.len()];
        }
        for (b, body) in self.model.bodies.iter().enumerate() {
            let Some(f) = body.flex().filter(|f| !f.kg_inertia.is_empty()) else { continue };
            let (vo, n) = (l.body_vel[b], l.body_n[b]);
            let r = &work.bodies[b].r;
            let (a0, alpha) = match acc.get(vo..vo + 6) {
                Some(a) => (V3::new(a[0], a[1], a[2]), V3::new(a[3], a[4], a[5])),
                None => (V3::zeros(), V3::zeros()),
            };
            let lin = r.transpose() * (a0 - g);
            let w = V3::new(vel[vo + 3], vel[vo + 4], vel[vo + 5]);
            let p = [lin.x, lin.y, lin.z, alpha.x, alpha.y, alpha.z, w.x * w.x, w.y * w.y, w.z * w.z, w.x * w.y, w.x * w.z, w.y * w.z];
            let q = pos.q(l, b);
            let (p_last, sum) = &mut work.kg_sum[b];
            if *p_last != p {
                sum.clear();
                sum.resize(n * n, 0.0);
                for (pc, kg) in p.iter().zip(&f.kg_inertia).filter(|(pc, _)| **pc != 0.0) {
                    sum.iter_mut().zip(kg).for_each(|(s, k)| *s += pc * k);
                }
                *p_last = p;
            }
            for k in 0..n {
                let row = &sum[k * n..(k + 1) * n];
                out.f_stiffening[vo + 6 + k] = -dot(row, q);
            }
        }
    }

    /// Whether body `b` is recomputed by this evaluation (every body, or only the perturbed one
    /// of a finite-difference column).
    fn fresh(what: What, b: Option<usize>) -> bool {
        what.only_body.is_none() || b == what.only_body
    }

    /// Zeroes what this evaluation recomputes: a finite-difference column (`What::only_body`)
    /// keeps the unperturbed evaluation in `out` and clears only the perturbed body's parts.
    fn clear_outputs(&self, what: What, out: &mut Eval) {
        let l = &self.layout;
        let nv = l.n_vel;
        match what.only_body {
            _ if !what.body_terms => {}
            None => {
                for v in [&mut out.f_gravity, &mut out.f_elastic, &mut out.g_quad] {
                    v.iter_mut().for_each(|x| *x = 0.0);
                }
                if what.mass {
                    out.m.iter_mut().for_each(|x| *x = 0.0);
                }
            }
            Some(b) => {
                let rows = l.body_block(b);
                for v in [&mut out.f_gravity, &mut out.f_elastic, &mut out.g_quad] {
                    v[rows.clone()].iter_mut().for_each(|x| *x = 0.0);
                }
                if what.mass {
                    for i in rows.clone() {
                        out.m[i * nv + rows.start..i * nv + rows.end].iter_mut().for_each(|x| *x = 0.0);
                    }
                }
            }
        }
        for v in [&mut out.f_elements, &mut out.f_supports] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
    }

    /// Each body's frame and modal kinematics (`BodyEval`).
    fn body_kinematics(&self, pos: &Positions, vel: &[f64], what: What, work: &mut Work) {
        let model = self.model;
        let mut fq = std::mem::take(&mut work.fq);
        for b in 0..model.bodies.len() {
            if !Self::fresh(what, Some(b)) {
                continue;
            }
            let mut be = std::mem::take(&mut work.bodies[b]);
            if what.body_terms {
                self.body_eval(pos, vel, b, &mut be, &mut fq);
            } else {
                self.body_frame(pos, b, &mut be);
            }
            work.bodies[b] = be;
        }
        work.fq = fq;
    }

    /// Only body b's frame (R, x) in `be`: all that marker kinematics read; the inertia
    /// quantities are recomputed by the next evaluation of the body's terms.
    fn body_frame(&self, pos: &Positions, b: usize, be: &mut BodyEval) {
        be.r = *pos.quat(&self.layout, b).to_rotation_matrix().matrix();
        be.x = pos.x(&self.layout, b);
    }

    /// Inertia (mass matrix blocks, quadratic velocity terms), gravity and elastic forces per
    /// body.
    fn body_forces(&self, pos: &Positions, vel: &[f64], what: What, work: &Work, out: &mut Eval) {
        let l = &self.layout;
        let model = self.model;
        let g = model.gravity * what.gravity_scale;
        let nv = l.n_vel;
        for (b, body) in model.bodies.iter().enumerate() {
            if !Self::fresh(what, Some(b)) {
                continue;
            }
            let e = &work.bodies[b];
            let (vo, n) = (l.body_vel[b], l.body_n[b]);
            let w = V3::new(vel[vo + 3], vel[vo + 4], vel[vo + 5]);
            let qd = &vel[vo + 6..vo + 6 + n];
            let mass = body.mass();
            let st = skew(&e.s);
            let rst = -(e.r * st);
            // mass matrix blocks
            if what.mass {
                let mut put = |i: usize, j: usize, v: f64| out.m[(vo + i) * nv + vo + j] = v;
                for i in 0..3 {
                    put(i, i, mass);
                    for j in 0..3 {
                        put(i, 3 + j, rst[(i, j)]);
                        put(3 + j, i, rst[(i, j)]);
                        put(3 + i, 3 + j, e.j[(i, j)]);
                    }
                }
                if let BodyKind::Flexible(f) = &body.kind {
                    for k in 0..n {
                        let rs = e.r * f.s_t[k];
                        for i in 0..3 {
                            put(i, 6 + k, rs[i]);
                            put(6 + k, i, rs[i]);
                            put(3 + i, 6 + k, e.sr[k][i]);
                            put(6 + k, 3 + i, e.sr[k][i]);
                        }
                        for k2 in 0..n {
                            put(6 + k, 6 + k2, f.m_qq[k * n + k2]);
                        }
                    }
                }
            }
            // quadratic velocity terms
            let mut gx = w.cross(&w.cross(&e.s));
            let mut gth = w.cross(&(e.j * w));
            let rtg = e.r.transpose() * g;
            out.f_gravity[vo..vo + 3].copy_from_slice((g * mass).as_slice());
            out.f_gravity[vo + 3..vo + 6].copy_from_slice(e.s.cross(&rtg).as_slice());
            if let BodyKind::Flexible(f) = &body.kind {
                let q = pos.q(l, b);
                let pr = self.products[b].as_ref().expect("a flexible body has its products");
                let rows = vo + 6..vo + 6 + n;
                // the elastic force -(K_qq q + D_qq q_dot)
                out.f_elastic[rows.clone()].iter_mut().for_each(|x| *x = 0.0);
                pr.k.add_times(q, &mut out.f_elastic[rows.clone()]);
                pr.d.add_times(qd, &mut out.f_elastic[rows.clone()]);
                out.f_elastic[rows].iter_mut().for_each(|x| *x = -*x);
                let mut stqd = V3::zeros();
                for k in 0..n {
                    stqd += f.s_t[k] * qd[k];
                    let tr = e.p[k].trace();
                    gth += 2.0 * qd[k] * (w * tr - e.p[k] * w);
                    out.g_quad[vo + 6 + k] = w.dot(&(e.p[k] * w)) - w.norm_squared() * tr + 2.0 * w.dot(&e.cor[k]);
                    out.f_gravity[vo + 6 + k] = f.s_t[k].dot(&rtg);
                }
                gx += 2.0 * w.cross(&stqd);
            }
            let gxw = e.r * gx;
            out.g_quad[vo..vo + 3].copy_from_slice(gxw.as_slice());
            out.g_quad[vo + 3..vo + 6].copy_from_slice(gth.as_slice());
        }
    }

    /// Every marker's kinematics, with Jacobians (those of a finite-difference column's body).
    fn marker_kinematics(&self, pos: &Positions, vel: &[f64], what: What, work: &mut Work) {
        let model = self.model;
        for m in 0..model.markers.len() {
            if what.only_body.is_none() || work.markers[m].as_ref().is_none_or(|k| Self::fresh(what, k.body)) {
                work.markers[m] = Some(self.marker_kin(pos, vel, None, m, &work.bodies, true));
            }
        }
    }

    /// The force elements' forces and state rates (those on a finite-difference column's body).
    fn element_forces(&self, t: f64, y: &[f64], what: What, work: &mut Work, out: &mut Eval) {
        let l = &self.layout;
        let model = self.model;
        for (ei, el) in model.elements.iter().enumerate() {
            gather_marker_states(el.markers(), &work.markers, &mut work.ms);
            let (yo, yn) = l.el_state[ei];
            let ctx = ElementContext { t, markers: &work.ms, states: &y[yo..yo + yn], statics: what.statics, history: work.histories[ei].as_deref() };
            let o = &mut work.el_out[ei];
            if what.only_body.is_none() || el.markers().iter().any(|&m| work.markers[m].as_ref().is_some_and(|k| k.body == what.only_body)) {
                o.clear();
                el.evaluate(&ctx, o);
            }
            add_element_force(el.markers(), o, &work.markers, l, &mut out.f_elements);
            out.ydot[yo..yo + yn].copy_from_slice(&o.state_rates);
        }
    }

    /// Unilateral supports as penalty forces (dynamics).
    fn support_forces(&self, work: &Work, out: &mut Eval) {
        let l = &self.layout;
        let model = self.model;
        for s in &model.supports {
            let k = work.markers[s.marker].as_ref().unwrap();
            let gap = s.normal.dot(&k.p) - s.offset;
            if gap < 0.0 {
                let rate = s.normal.dot(&k.v);
                let fn_ = (-s.stiffness * gap - s.damping * rate).max(0.0);
                if let Some(b) = k.body {
                    let vo = l.body_vel[b];
                    let f = s.normal * fn_;
                    for c in 0..k.jp.len() {
                        out.f_supports[vo + c] += k.jp[c].dot(&f);
                    }
                }
            }
        }
    }

    /// The constraint rows Phi and G of every joint (G is always needed: the residual carries
    /// G^T lambda).
    fn constraint_rows(&self, t: f64, what: What, work: &Work, out: &mut Eval) {
        let l = &self.layout;
        let model = self.model;
        let nv = l.n_vel;
        if what.only_body.is_none() {
            out.g.iter_mut().for_each(|x| *x = 0.0);
        }
        for (ji, jt) in model.joints.iter().enumerate() {
            let (r0, count, _) = l.joint_rows[ji];
            let mi = work.markers[jt.marker_i].as_ref().unwrap();
            let mj = work.markers[jt.marker_j].as_ref().unwrap();
            if what.only_body.is_some() {
                if mi.body != what.only_body && mj.body != what.only_body {
                    continue;
                }
                out.g[r0 * nv..(r0 + count) * nv].iter_mut().for_each(|x| *x = 0.0);
            }
            let mut k = 0;
            let jac = true;
            joint_rows(jt.kind, jt.driver.as_ref().map(|d| d.value(t)), mi, mj, &mut |v, dpi, dti, dpj, dtj| {
                project_row(out, r0 + k, nv, l, mi, mj, jac, v, dpi, dti, dpj, dtj);
                k += 1;
            });
        }
    }

    /// y += M_b x for body b's block of the mass matrix (system.rs's header) at the body
    /// evaluation in `work`; x and y are the body's 6 + n velocity-level entries.
    pub(crate) fn add_mass_times(&self, b: usize, work: &Work, x: &[f64], y: &mut [f64]) {
        let body = &self.model.bodies[b];
        let e = &work.bodies[b];
        let (a0, al) = (V3::new(x[0], x[1], x[2]), V3::new(x[3], x[4], x[5]));
        let mut ux = al.cross(&e.s);
        let mut rth = e.s.cross(&(e.r.transpose() * a0)) + e.j * al;
        if let BodyKind::Flexible(f) = &body.kind {
            let qdd = &x[6..];
            ux += weighted_sum_v(&f.s_t, qdd);
            rth += weighted_sum_v(&e.sr, qdd);
            let rta = e.r.transpose() * a0;
            let pr = self.products[b].as_ref().expect("a flexible body has its products");
            pr.m.add_times(qdd, &mut y[6..]);
            for (k, yk) in y[6..].iter_mut().enumerate() {
                *yk += f.s_t[k].dot(&rta) + e.sr[k].dot(&al);
            }
        }
        let rx = a0 * body.mass() + e.r * ux;
        for i in 0..3 {
            y[i] += rx[i];
            y[3 + i] += rth[i];
        }
    }

    /// r = g_quad - f + M a + G^T lambda from the parts evaluated above.
    fn residual(&self, acc: &[f64], lambda: &[f64], work: &Work, out: &mut Eval) {
        let l = &self.layout;
        let model = self.model;
        let nv = l.n_vel;
        // residual
        for i in 0..nv {
            out.r[i] = out.g_quad[i] - out.f_gravity[i] - out.f_elastic[i] - out.f_stiffening[i] - out.f_elements[i] - out.f_supports[i];
        }
        // M a, body by body from its blocks, not from `out.m`: an evaluation that does not
        // assemble the mass matrix still gets the residual right
        for b in 0..model.bodies.len() {
            let r = l.body_block(b);
            self.add_mass_times(b, work, &acc[r.clone()], &mut out.r[r]);
        }
        // G^T lambda, a joint's rows over the coordinates of its (at most two) bodies
        for (ji, jt) in model.joints.iter().enumerate() {
            let (r0, count, _) = l.joint_rows[ji];
            let (bi, bj) = (work.markers[jt.marker_i].as_ref().unwrap().body, work.markers[jt.marker_j].as_ref().unwrap().body);
            for b in [bi, if bj == bi { None } else { bj }].into_iter().flatten() {
                let cols = l.body_block(b);
                for c in r0..r0 + count {
                    let lc = lambda[c];
                    if lc != 0.0 {
                        for i in cols.clone() {
                            out.r[i] += out.g[c * nv + i] * lc;
                        }
                    }
                }
            }
        }
    }
}

/// sum_l v_l x_l of 3-vectors
fn weighted_sum_v(v: &[V3], x: &[f64]) -> V3 {
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    let mut pairs = v.chunks_exact(2).zip(x.chunks_exact(2));
    for (vv, xx) in &mut pairs {
        for e in 0..3 {
            a[e] += vv[0][e] * xx[0];
            b[e] += vv[1][e] * xx[1];
        }
    }
    if v.len() % 2 == 1 {
        let (vl, xl) = (v[v.len() - 1], x[v.len() - 1]);
        for e in 0..3 {
            a[e] += vl[e] * xl;
        }
    }
    V3::new(a[0] + b[0], a[1] + b[1], a[2] + b[2])
}

/// Adds an element's forces and couples at its markers (`markers`, kinematics `kin`) to the
/// generalized forces `f` through the marker Jacobians [N, N m]; markers on the ground add
/// nothing. The residual and the energy balance (`energy.rs`) both map them this way.
pub(crate) fn add_element_force(markers: &[usize], o: &ElementOutput, kin: &[Option<MarkerKin>], l: &Layout, f: &mut [f64]) {
    for (slot, &m) in markers.iter().enumerate() {
        let k = kin[m].as_ref().expect("marker kinematics evaluated before the element forces");
        if let Some(b) = k.body {
            let vo = l.body_vel[b];
            for c in 0..k.jp.len() {
                f[vo + c] += k.jp[c].dot(&o.forces[slot]) + k.jr[c].dot(&o.torques[slot]);
            }
        }
    }
}

/// The kinematics an element sees of its markers, from the evaluated marker kinematics.
pub(crate) fn gather_marker_states(ids: &[usize], markers: &[Option<MarkerKin>], out: &mut Vec<MarkerState>) {
    out.clear();
    for &m in ids {
        let k = markers[m].as_ref().unwrap();
        out.push(MarkerState { position: k.p, rotation: k.r, velocity: k.v, angular_velocity: k.w });
    }
}

/// Projects constraint rows onto the body coordinates.
fn project_row(out: &mut Eval, r: usize, nv: usize, l: &Layout, mi: &MarkerKin, mj: &MarkerKin, jac: bool, value: f64, dpi: V3, dti: V3, dpj: V3, dtj: V3) {
    out.phi[r] = value;
    if jac {
        for (mk, dp, dt) in [(mi, dpi, dti), (mj, dpj, dtj)] {
            if let Some(b) = mk.body {
                let vo = l.body_vel[b];
                for c in 0..mk.jp.len() {
                    out.g[r * nv + vo + c] += mk.jp[c].dot(&dp) + mk.jr[c].dot(&dt);
                }
            }
        }
    }
}

/// Relative rotation angle of marker j about z_i, measured from x_i [rad] (in (-pi, pi]).
pub fn joint_angle(mi: &MarkerKin, mj: &MarkerKin) -> f64 {
    let xi = mi.r.column(0).into_owned();
    let yi = mi.r.column(1).into_owned();
    let xj = mj.r.column(0).into_owned();
    yi.dot(&xj).atan2(xi.dot(&xj))
}

/// Displacement of marker j along z_i [m].
pub fn joint_displacement(mi: &MarkerKin, mj: &MarkerKin) -> f64 {
    mi.r.column(2).dot(&(mj.p - mi.p))
}

fn wrap(a: f64) -> f64 {
    let tp = 2.0 * std::f64::consts::PI;
    let mut x = a % tp;
    if x > std::f64::consts::PI {
        x -= tp;
    } else if x <= -std::f64::consts::PI {
        x += tp;
    }
    x
}

/// The constraint rows of a joint: `row(value, dPhi/dp_i, dPhi/dtheta_i, dPhi/dp_j,
/// dPhi/dtheta_j)` per row (world-frame derivative vectors).
pub fn joint_rows(kind: JointKind, drive: Option<f64>, mi: &MarkerKin, mj: &MarkerKin, row: &mut dyn FnMut(f64, V3, V3, V3, V3)) {
    let xi = mi.r.column(0).into_owned();
    let yi = mi.r.column(1).into_owned();
    let zi = mi.r.column(2).into_owned();
    let xj = mj.r.column(0).into_owned();
    let yj = mj.r.column(1).into_owned();
    let zj = mj.r.column(2).into_owned();
    let d = mj.p - mi.p;
    let z = V3::zeros();
    let pos3 = |rows: &mut dyn FnMut(f64, V3, V3, V3, V3)| {
        for k in 0..3 {
            let e = V3::ith(k, 1.0);
            rows(d[k], -e, z, e, z);
        }
    };
    // a_i . d with a_i a marker-i axis
    let perp = |rows: &mut dyn FnMut(f64, V3, V3, V3, V3), a: V3| rows(a.dot(&d), -a, a.cross(&d), a, z);
    // a_i . b_j
    let dot = |rows: &mut dyn FnMut(f64, V3, V3, V3, V3), a: V3, b: V3| rows(a.dot(&b), z, a.cross(&b), z, b.cross(&a));
    let rows = row;
    match kind {
        JointKind::Spherical => pos3(rows),
        JointKind::Revolute => {
            pos3(rows);
            dot(rows, xi, zj);
            dot(rows, yi, zj);
        }
        JointKind::Prismatic => {
            perp(rows, xi);
            perp(rows, yi);
            dot(rows, zi, xj);
            dot(rows, zi, yj);
            dot(rows, xi, yj);
        }
        JointKind::Cylindrical => {
            perp(rows, xi);
            perp(rows, yi);
            dot(rows, xi, zj);
            dot(rows, yi, zj);
        }
        JointKind::Fixed => {
            pos3(rows);
            dot(rows, zi, xj);
            dot(rows, zi, yj);
            dot(rows, xi, yj);
        }
        JointKind::Universal => {
            pos3(rows);
            dot(rows, zi, zj);
        }
        JointKind::Planar => {
            perp(rows, zi);
            dot(rows, xi, zj);
            dot(rows, yi, zj);
        }
        JointKind::Floating => {}
    }
    if let Some(target) = drive {
        if kind.rotates() {
            let ang = joint_angle(mi, mj);
            rows(wrap(ang - target), z, -zi, z, zi);
        } else {
            rows(zi.dot(&d) - target, -zi, zi.cross(&d), zi, z);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic spread of values in [-1, 1].
    fn value(i: usize) -> f64 {
        ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 2.0
    }

    /// A diagonal matrix is kept as its diagonal, a matrix with one coupling as its triangle, a
    /// non-symmetric one in full; each gives A x.
    #[test]
    fn modal_matrices_are_kept_diagonal_symmetric_or_full_and_multiply_alike() {
        let n = 4;
        // K_qq of an orthonormalised body as read: omega^2 from 1e3 to 1e9
        let mut diag = vec![0.0; n * n];
        for i in 0..n {
            diag[i * n + i] = 10f64.powi(3 + 2 * i as i32);
        }
        let mut sym = diag.clone();
        sym[1] = 5.0;
        sym[n] = 5.0;
        let mut full = sym.clone();
        full[1] = 6.0;
        let x: Vec<f64> = (0..n).map(|i| value(i + 3)).collect();
        for (v, kind) in [(&diag, "diagonal"), (&sym, "symmetric"), (&full, "full")] {
            let a = Square::of(v, n);
            let got = match &a {
                Square::Diagonal(_) => "diagonal",
                Square::Symmetric(_) => "symmetric",
                Square::Full(_) => "full",
            };
            assert_eq!(got, kind);
            let mut y = vec![1.0; n];
            a.add_times(&x, &mut y);
            for i in 0..n {
                let want = 1.0 + (0..n).map(|j| v[i * n + j] * x[j]).sum::<f64>();
                assert!((y[i] - want).abs() <= 1e-11 * want.abs().max(1.0), "{kind}, row {i}: {} against {want}", y[i]);
            }
        }
    }

    /// The triangle kernels against the plain double sums over all pairs, for odd and even
    /// sizes (the four-wide chunks' tails), on the generic and the AVX2 path alike, which
    /// must agree to the bit (the same operations in the same order).
    #[test]
    fn the_triangle_kernels_equal_the_full_sums() {
        for n in [1usize, 2, 5, 8, 13] {
            let x: Vec<f64> = (0..n).map(|i| value(i + 7)).collect();
            // S_kl symmetric in (k, l), each 3x3 block symmetric; W_lk = -W_kl
            let s_full = |k: usize, l: usize, e: usize| value(31 * k.min(l) + 17 * k.max(l) + e);
            let w_full = |l: usize, k: usize, e: usize| {
                if l == k {
                    0.0
                } else if l > k {
                    value(13 * l + 5 * k + e)
                } else {
                    -value(13 * k + 5 * l + e)
                }
            };
            let a_full = |i: usize, j: usize| value(11 * i.min(j) + 3 * i.max(j));
            let s: Vec<f64> = (0..n).flat_map(|k| (k..n).flat_map(move |l| (0..6).map(move |e| s_full(k, l, e)))).collect();
            let w: Vec<f64> = (0..n).flat_map(|k| (k + 1..n).flat_map(move |l| (0..3).map(move |e| w_full(l, k, e)))).collect();
            let a: Vec<f64> = (0..n).flat_map(|i| (i..n).map(move |j| a_full(i, j))).collect();
            let z: Vec<f64> = (0..n).map(|i| value(i + 29)).collect();
            let (mut ys, mut yw, mut ya) = (Vec::new(), Vec::new(), vec![0.5; n]);
            s_times_in(&s, &x, &mut ys);
            w_times_in(&w, &x, &z, &mut yw);
            sym_add_in(&a, &x, &mut ya);
            for k in 0..n {
                for e in 0..6 {
                    let want: f64 = (0..n).map(|l| s_full(k, l, e) * x[l]).sum();
                    assert!((ys[6 * k + e] - want).abs() < 1e-13, "S, n {n}, k {k}");
                }
                for e in 0..3 {
                    let want: f64 = (0..n).map(|l| w_full(l, k, e) * x[l]).sum();
                    assert!((yw[6 * k + e] - want).abs() < 1e-13, "W x, n {n}, k {k}");
                    let want: f64 = (0..n).map(|l| w_full(l, k, e) * z[l]).sum();
                    assert!((yw[6 * k + 3 + e] - want).abs() < 1e-13, "W z, n {n}, k {k}");
                }
                let want: f64 = 0.5 + (0..n).map(|j| a_full(k, j) * x[j]).sum::<f64>();
                assert!((ya[k] - want).abs() < 1e-13, "A, n {n}, k {k}");
            }
            #[cfg(target_arch = "x86_64")]
            if simd::avx2() {
                let (mut ys2, mut yw2, mut ya2) = (Vec::new(), Vec::new(), vec![0.5; n]);
                // SAFETY: AVX2 was detected
                unsafe {
                    simd::s_times(&s, &x, &mut ys2);
                    simd::w_times(&w, &x, &z, &mut yw2);
                    simd::sym_add(&a, &x, &mut ya2);
                }
                assert!(ys == ys2 && yw == yw2 && ya == ya2, "the AVX2 path differs, n {n}");
            }
        }
    }
}

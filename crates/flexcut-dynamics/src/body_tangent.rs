//! Analytic tangents of a body's own residual terms: the inertia M(R, q) a + g(R, q, w, q_dot),
//! gravity, the elastic and modal damping forces and the stress stiffening (system.rs gives
//! the terms and their symbols). A finite-difference column of these terms cost one evaluation
//! of the body, O(n^2) 3x3 products for n modes, per coordinate: a rebuild of the iteration
//! matrix of a 100-mode body was 200 such evaluations (about 1.7 ms of every step of the
//! engine bench's 100-mode pendulum). Here one pass over the same products gives all columns.
//!
//! With the body-frame increments R <- R exp(dtheta~): d(R u)/dtheta = -R u~ and
//! d(R^T a)/dtheta = (R^T a)~. With b = R^T (a0 - g), ds/dq_l = S_t,l, dP_k/dq_l = F_kl,
//! dS_r,k/dq_l = W_lk and dJ/dq_l = tr(D_l) I - D_l, D_l = X_l + X_l^T + sum_k q_k (F_lk + F_kl):
//!
//!   r_x = m a0 + R u_x - m g, u_x = alpha x s + w x (w x s) + 2 w x (S_t q_dot) + S_t q_ddot
//!   dr_x/dtheta = -R u_x~, dr_theta/dtheta = s~ b~,
//!   dr_q,k/dtheta = ((S_t,k + z_k) x b)^T, z_k = ((K_G,c q)_k)_{c = 0,1,2} (the stiffening's
//!   translational load parameters are b itself).
//!
//! Left out, as the finite differences left them out: the stiffening's dependence on the
//! angular acceleration parameters (of the order of q; the iteration matrix's acceleration
//! part is the mass matrix).

use crate::system::BodyEval;
use flexcut_model::geom::{M3, V3, skew};
use flexcut_model::{Body, BodyKind};

/// The state of one body the tangent is taken at: its velocity and acceleration coordinates
/// (6 + n each: v [m/s] world, w [rad/s] body, q_dot [1/s]; a0 [m/s^2], alpha [rad/s^2],
/// q_ddot [1/s^2]), its modal coordinates q [-] and gravity g [m/s^2] (world, scaled).
pub(crate) struct BodyPoint<'a> {
    pub q: &'a [f64],
    pub vel: &'a [f64],
    pub acc: &'a [f64],
    pub g: V3,
    /// K_G(p) = sum_c p_c kg_inertia[c] at this state (row-major n x n), when the body carries
    /// stress stiffening
    pub kg_sum: Option<&'a [f64]>,
}

/// Adds K = dr_b/d(delta_b) and C = dr_b/dv_b of body `body`'s own terms into the row-major
/// `nv x nv` matrices `k` and `c` at the body's block starting at `vo`.
pub(crate) fn add_body_tangent(body: &Body, e: &BodyEval, p: &BodyPoint<'_>, vo: usize, nv: usize, k: &mut [f64], c: &mut [f64]) {
    let n = p.q.len();
    let w = V3::new(p.vel[3], p.vel[4], p.vel[5]);
    let qd = &p.vel[6..6 + n];
    let (a0, al) = (V3::new(p.acc[0], p.acc[1], p.acc[2]), V3::new(p.acc[3], p.acc[4], p.acc[5]));
    let qdd = &p.acc[6..6 + n];
    let b = e.r.transpose() * (a0 - p.g);
    let mut kk = |i: usize, j: usize, v: f64| k[(vo + i) * nv + vo + j] += v;
    let put3 = |put: &mut dyn FnMut(usize, usize, f64), i0: usize, j0: usize, m: &M3| {
        for i in 0..3 {
            for j in 0..3 {
                put(i0 + i, j0 + j, m[(i, j)]);
            }
        }
    };
    let flex = match &body.kind {
        BodyKind::Flexible(f) => Some(f),
        BodyKind::Rigid { .. } => None,
    };
    // S_t q_dot and the frame rows' vector u_x: r_x = m a0 + R u_x - m g
    let mut stqd = V3::zeros();
    let mut u_x = al.cross(&e.s) + w.cross(&w.cross(&e.s));
    if let Some(f) = flex {
        for l in 0..n {
            stqd += f.s_t[l] * qd[l];
            u_x += f.s_t[l] * qdd[l];
        }
    }
    u_x += 2.0 * w.cross(&stqd);
    put3(&mut kk, 0, 3, &(-(e.r * skew(&u_x))));
    put3(&mut kk, 3, 3, &(skew(&e.s) * skew(&b)));
    // velocity derivatives of the frame rows
    let mut cc = |i: usize, j: usize, v: f64| c[(vo + i) * nv + vo + j] += v;
    let dgx_dw = w * e.s.transpose() + M3::identity() * w.dot(&e.s) - 2.0 * e.s * w.transpose() - 2.0 * skew(&stqd);
    put3(&mut cc, 0, 3, &(e.r * dgx_dw));
    let mut dgth_dw = skew(&w) * e.j - skew(&(e.j * w));
    if flex.is_some() {
        for (l, &qdl) in qd.iter().enumerate() {
            dgth_dw += 2.0 * qdl * (M3::identity() * e.p[l].trace() - e.p[l]);
        }
    }
    put3(&mut cc, 3, 3, &dgth_dw);
    let Some(f) = flex else { return };
    modal_columns(f, e, p, w, al, b, qd, qdd, &mut kk, &mut cc);
    modal_rows(f, e, p, w, al, b, qd, &mut kk, &mut cc);
}

/// The columns of the modal coordinates and rates in the frame rows (x, theta).
#[allow(clippy::too_many_arguments)]
fn modal_columns(f: &flexcut_model::flexible::FlexData, e: &BodyEval, p: &BodyPoint<'_>, w: V3, al: V3, b: V3, qd: &[f64], qdd: &[f64], kk: &mut dyn FnMut(usize, usize, f64), cc: &mut dyn FnMut(usize, usize, f64)) {
    let n = p.q.len();
    for l in 0..n {
        let st = f.s_t[l];
        let kx = e.r * (al.cross(&st) + w.cross(&w.cross(&st)));
        let cx = e.r * (2.0 * w.cross(&st));
        // D_l = X_l + X_l^T + sum_k q_k (F_lk + F_kl)
        let mut d = f.x_mom[l] + f.x_mom[l].transpose();
        let mut gyro = V3::zeros();
        let mut srdd = V3::zeros();
        for kq in 0..n {
            let (flk, fkl) = (&f.f_mom[l * n + kq], &f.f_mom[kq * n + l]);
            if p.q[kq] != 0.0 {
                d += (flk + fkl) * p.q[kq];
            }
            if qd[kq] != 0.0 {
                gyro += 2.0 * qd[kq] * (w * fkl.trace() - fkl * w);
            }
            srdd += f.w_mom[l * n + kq] * qdd[kq];
        }
        let dj = M3::identity() * d.trace() - d;
        let kth = st.cross(&b) + dj * al + srdd + w.cross(&(dj * w)) + gyro;
        let cth = 2.0 * (w * e.p[l].trace() - e.p[l] * w);
        for i in 0..3 {
            kk(i, 6 + l, kx[i]);
            cc(i, 6 + l, cx[i]);
            kk(3 + i, 6 + l, kth[i]);
            cc(3 + i, 6 + l, cth[i]);
        }
    }
}

/// The modal rows: their frame columns (theta, w) and modal columns (q, q_dot).
#[allow(clippy::too_many_arguments)]
fn modal_rows(f: &flexcut_model::flexible::FlexData, e: &BodyEval, p: &BodyPoint<'_>, w: V3, al: V3, b: V3, qd: &[f64], kk: &mut dyn FnMut(usize, usize, f64), cc: &mut dyn FnMut(usize, usize, f64)) {
    let n = p.q.len();
    let w2 = w.norm_squared();
    // (K_G,c q) for the load parameters that depend on the state: c = 0..3 (b, on R) and
    // c = 6..12 (products of w)
    let kgq: Vec<Vec<f64>> = if p.kg_sum.is_some() { f.kg_inertia.iter().map(|m| (0..n).map(|r| m[r * n..(r + 1) * n].iter().zip(p.q).map(|(a, x)| a * x).sum()).collect()).collect() } else { Vec::new() };
    // dp_c/dw for c = 6..12: w_x^2, w_y^2, w_z^2, w_x w_y, w_x w_z, w_y w_z
    let dp_dw = [V3::new(2.0 * w.x, 0.0, 0.0), V3::new(0.0, 2.0 * w.y, 0.0), V3::new(0.0, 0.0, 2.0 * w.z), V3::new(w.y, w.x, 0.0), V3::new(w.z, 0.0, w.x), V3::new(0.0, w.z, w.y)];
    for kr in 0..n {
        let mut z = V3::zeros();
        let mut cw_st = V3::zeros();
        if !kgq.is_empty() {
            z = V3::new(kgq[0][kr], kgq[1][kr], kgq[2][kr]);
            for (c, d) in dp_dw.iter().enumerate() {
                cw_st += d * kgq[6 + c][kr];
            }
        }
        let kth = (f.s_t[kr] + z).cross(&b);
        let pk = &e.p[kr];
        let mut cor = V3::zeros();
        for (l, &qdl) in qd.iter().enumerate() {
            if qdl != 0.0 {
                cor += f.w_mom[l * n + kr] * qdl;
            }
        }
        let cw = (pk + pk.transpose()) * w - 2.0 * pk.trace() * w + 2.0 * cor + cw_st;
        for i in 0..3 {
            kk(6 + kr, 3 + i, kth[i]);
            cc(6 + kr, 3 + i, cw[i]);
        }
        for l in 0..n {
            let fkl = &f.f_mom[kr * n + l];
            let wlk = f.w_mom[l * n + kr];
            let mut kq = wlk.dot(&al) + w.dot(&(fkl * w)) - w2 * fkl.trace() + f.k_qq[kr * n + l];
            if let Some(kg) = p.kg_sum {
                kq += kg[kr * n + l];
            }
            kk(6 + kr, 6 + l, kq);
            cc(6 + kr, 6 + l, 2.0 * w.dot(&wlk) + f.d_qq[kr * n + l]);
        }
    }
}

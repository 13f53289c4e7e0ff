//! Finite-difference tangents of the residual: the iteration matrix's stiffness and damping
//! (dr/d(delta), dr/dv) and the sensitivities of the element states, column by column; a
//! column of body b re-evaluates only b, its markers and the elements and joints on it.

use crate::state::{State, Workspace, eval_into, mask_redundant};
use crate::system::{System, What};

/// Perturbation size for finite differences of coordinate `value`.
pub fn fd_step(value: f64) -> f64 {
    1e-7 * (1.0 + value.abs())
}

/// Tangent stiffness K = dr/d(delta) and damping C = dr/dv by finite differences (forward,
/// or central when `central`), and element-rate sensitivities; row-major n_vel x n_vel.
/// Returns (K, C, dydot/ddelta, dydot/dv, dr/dy, dydot/dy).
#[allow(clippy::type_complexity)]
pub fn tangents(sys: &System<'_>, st: &State, what: What, central: bool, ws: &mut Workspace) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let l = &sys.layout;
    let (nv, ny) = (l.n_vel, l.n_y);
    let w_nomass = What { mass: true, jacobian: true, ..what };
    eval_into(sys, st, w_nomass, ws);
    let r0 = ws.eval.r.clone();
    let y0 = ws.eval.ydot.clone();
    let mut k = vec![0.0; nv * nv];
    let mut c = vec![0.0; nv * nv];
    let mut yk = vec![0.0; ny * nv];
    let mut yc = vec![0.0; ny * nv];
    let mut ry = vec![0.0; nv * ny];
    let mut yy = vec![0.0; ny * ny];
    let mut delta = vec![0.0; nv];
    let mut s = st.clone();
    let col = |sys: &System<'_>, s: &State, ws: &mut Workspace, w: What, out_r: &mut Vec<f64>, out_y: &mut Vec<f64>| {
        sys.eval(s.t, &s.pos, &s.vel, &s.acc, &s.lambda, &s.y, w, &mut ws.work, &mut ws.eval2);
        ws.stats.residual_evaluations += 1;
        mask_redundant(&ws.redundant, l.n_vel, &mut ws.eval2);
        out_r.clear();
        out_r.extend_from_slice(&ws.eval2.r);
        out_y.clear();
        out_y.extend_from_slice(&ws.eval2.ydot);
    };
    let (mut rp, mut rm, mut ypp, mut ym) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    // a body's coordinates move only that body, its markers and the elements on them: the
    // columns of body b re-evaluate those and take the rest from the unperturbed evaluation
    // (most of the cost of a rebuild was the other elements, e.g. a 180-pick drum evaluated
    // once per track-frame coordinate); after b's last column its part is put back (its own
    // columns recompute it anyway; restoring after each one cost a 500-mode body a copy of its
    // mass block per column)
    let base = (ws.work.markers.clone(), ws.work.el_out.clone());
    // the columns' evaluations start from the unperturbed one
    ws.eval2 = ws.eval.clone();
    let on = |m: usize, b: usize| base.0[m].as_ref().is_some_and(|k| k.body == Some(b));
    let restore = |ws: &mut Workspace, b: usize| {
        // b's block of the mass matrix, its rows of the per-source forces, and the constraint
        // rows of the joints on b, as unperturbed
        let rows = l.body_block(b);
        for i in rows.clone() {
            let (lo, hi) = (i * nv + rows.start, i * nv + rows.end);
            ws.eval2.m[lo..hi].copy_from_slice(&ws.eval.m[lo..hi]);
        }
        ws.eval2.g_quad[rows.clone()].copy_from_slice(&ws.eval.g_quad[rows.clone()]);
        ws.eval2.f_gravity[rows.clone()].copy_from_slice(&ws.eval.f_gravity[rows.clone()]);
        ws.eval2.f_elastic[rows.clone()].copy_from_slice(&ws.eval.f_elastic[rows.clone()]);
        for (ji, jt) in sys.model.joints.iter().enumerate() {
            if on(jt.marker_i, b) || on(jt.marker_j, b) {
                let (r0, count, _) = l.joint_rows[ji];
                ws.eval2.g[r0 * nv..(r0 + count) * nv].copy_from_slice(&ws.eval.g[r0 * nv..(r0 + count) * nv]);
                ws.eval2.phi[r0..r0 + count].copy_from_slice(&ws.eval.phi[r0..r0 + count]);
            }
        }
        // (b's own BodyEval is read only by evaluations that recompute it)
        for m in (0..base.0.len()).filter(|&m| on(m, b)) {
            ws.work.markers[m] = base.0[m].clone();
        }
        for (e, el) in sys.model.elements.iter().enumerate() {
            if el.markers().iter().any(|&m| on(m, b)) {
                ws.work.el_out[e] = base.1[e].clone();
            }
        }
    };
    // scale of each coordinate for the step size
    for j in 0..nv {
        let ob = l.body_of_vel(j);
        let w_col = What { only_body: ob, ..w_nomass };
        // positions
        let eps = if central { 1e-6 } else { 1e-7 };
        delta.iter_mut().for_each(|d| *d = 0.0);
        delta[j] = eps;
        s.pos = st.pos.clone();
        s.pos.retract(l, &delta);
        col(sys, &s, ws, w_col, &mut rp, &mut ypp);
        if central {
            delta[j] = -eps;
            s.pos = st.pos.clone();
            s.pos.retract(l, &delta);
            col(sys, &s, ws, w_col, &mut rm, &mut ym);
            for i in 0..nv {
                k[i * nv + j] = (rp[i] - rm[i]) / (2.0 * eps);
            }
            for i in 0..ny {
                yk[i * nv + j] = (ypp[i] - ym[i]) / (2.0 * eps);
            }
        } else {
            for i in 0..nv {
                k[i * nv + j] = (rp[i] - r0[i]) / eps;
            }
            for i in 0..ny {
                yk[i * nv + j] = (ypp[i] - y0[i]) / eps;
            }
        }
        s.pos = st.pos.clone();
        // velocities
        let epsv = if central { 1e-5 * (1.0 + st.vel[j].abs()) } else { fd_step(st.vel[j]) };
        s.vel[j] = st.vel[j] + epsv;
        col(sys, &s, ws, w_col, &mut rp, &mut ypp);
        if central {
            s.vel[j] = st.vel[j] - epsv;
            col(sys, &s, ws, w_col, &mut rm, &mut ym);
            for i in 0..nv {
                c[i * nv + j] = (rp[i] - rm[i]) / (2.0 * epsv);
            }
            for i in 0..ny {
                yc[i * nv + j] = (ypp[i] - ym[i]) / (2.0 * epsv);
            }
        } else {
            for i in 0..nv {
                c[i * nv + j] = (rp[i] - r0[i]) / epsv;
            }
            for i in 0..ny {
                yc[i * nv + j] = (ypp[i] - y0[i]) / epsv;
            }
        }
        s.vel[j] = st.vel[j];
        if let Some(b) = ob.filter(|&b| j + 1 == l.body_block(b).end) {
            restore(ws, b);
        }
    }
    let w_col = w_nomass;
    for j in 0..ny {
        let eps = if central { 1e-5 * (1.0 + st.y[j].abs()) } else { fd_step(st.y[j]) };
        s.y[j] = st.y[j] + eps;
        col(sys, &s, ws, w_col, &mut rp, &mut ypp);
        if central {
            s.y[j] = st.y[j] - eps;
            col(sys, &s, ws, w_col, &mut rm, &mut ym);
            for i in 0..nv {
                ry[i * ny + j] = (rp[i] - rm[i]) / (2.0 * eps);
            }
            for i in 0..ny {
                yy[i * ny + j] = (ypp[i] - ym[i]) / (2.0 * eps);
            }
        } else {
            for i in 0..nv {
                ry[i * ny + j] = (rp[i] - r0[i]) / eps;
            }
            for i in 0..ny {
                yy[i * ny + j] = (ypp[i] - y0[i]) / eps;
            }
        }
        s.y[j] = st.y[j];
    }
    ws.stats.jacobian_evaluations += 1;
    // leave ws.eval at the unperturbed state
    eval_into(sys, st, w_nomass, ws);
    (k, c, yk, yc, ry, yy)
}

//! Tangents of the residual: the iteration matrix's stiffness and damping (dr/d(delta),
//! dr/dv) and the sensitivities of the element states. The bodies' own terms (inertia,
//! gravity, elastic, stiffening) are analytic (body_tangent.rs); what reaches a body through
//! its markers (force elements, supports, the joints' G^T lambda) and the element state rates
//! are finite differences, column by column: a column of body b re-evaluates only b's frame,
//! its markers and the elements and joints on them, O(markers x modes), not the body.

use crate::body_tangent::{BodyPoint, add_body_tangent};
use crate::state::{State, Workspace, eval_into, mask_redundant};
use crate::system::{Eval, System, What};

/// Perturbation size for finite differences of coordinate `value`.
pub fn fd_step(value: f64) -> f64 {
    1e-7 * (1.0 + value.abs())
}

/// The change of the marker-borne residual terms from `e0` to `e`: -(f_elements + f_supports)
/// + G^T lambda over the constraint rows `rows` (first row, count) that may have changed.
fn marker_borne(e0: &Eval, e: &Eval, lambda: &[f64], rows: &[(usize, usize)], nv: usize, out: &mut Vec<f64>) {
    out.clear();
    out.extend((0..nv).map(|i| -(e.f_elements[i] - e0.f_elements[i]) - (e.f_supports[i] - e0.f_supports[i])));
    for &(r0, count) in rows {
        for cr in r0..r0 + count {
            let lc = lambda.get(cr).copied().unwrap_or(0.0);
            if lc != 0.0 {
                let (g, g0) = (&e.g[cr * nv..(cr + 1) * nv], &e0.g[cr * nv..(cr + 1) * nv]);
                out.iter_mut().zip(g.iter().zip(g0)).for_each(|(o, (a, b))| *o += (a - b) * lc);
            }
        }
    }
}

/// Adds every body's analytic tangent of its own terms at `st`, from the evaluation in `ws`.
fn add_body_terms(sys: &System<'_>, st: &State, what: What, ws: &Workspace, k: &mut [f64], c: &mut [f64]) {
    let l = &sys.layout;
    let g = sys.model.gravity * what.gravity_scale;
    for (b, body) in sys.model.bodies.iter().enumerate() {
        let (vo, n) = (l.body_vel[b], l.body_n[b]);
        let stiffening = body.flex().is_some_and(|f| !f.kg_inertia.is_empty());
        let kg_sum = ws.work.kg_sum.get(b).filter(|_| stiffening).map(|s| s.1.as_slice());
        let p = BodyPoint { q: st.pos.q(l, b), vel: &st.vel[vo..vo + 6 + n], acc: &st.acc[vo..vo + 6 + n], g, kg_sum };
        add_body_tangent(body, &ws.work.bodies[b], &p, vo, l.n_vel, k, c);
    }
}

/// Tangent stiffness K = dr/d(delta) and damping C = dr/dv (the bodies' own terms analytic,
/// the marker-borne terms by forward, or central when `central`, differences), and
/// element-rate sensitivities; row-major n_vel x n_vel.
/// Returns (K, C, dydot/ddelta, dydot/dv, dr/dy, dydot/dy).
#[allow(clippy::type_complexity)]
pub fn tangents(sys: &System<'_>, st: &State, what: What, central: bool, ws: &mut Workspace) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let l = &sys.layout;
    let (nv, ny) = (l.n_vel, l.n_y);
    let w_full = What { mass: true, jacobian: true, body_terms: true, ..what };
    // ws.eval stays this unperturbed evaluation: the columns evaluate into ws.eval2
    eval_into(sys, st, w_full, ws);
    let mut k = vec![0.0; nv * nv];
    let mut c = vec![0.0; nv * nv];
    add_body_terms(sys, st, what, ws, &mut k, &mut c);
    let mut yk = vec![0.0; ny * nv];
    let mut yc = vec![0.0; ny * nv];
    let mut ry = vec![0.0; nv * ny];
    let mut yy = vec![0.0; ny * ny];
    let mut delta = vec![0.0; nv];
    let mut s = st.clone();
    let lambda = st.lambda.clone();
    // a body's coordinates move only that body's frame, its markers and the elements and
    // joints on them: the columns of body b re-evaluate those and take the rest from the
    // unperturbed evaluation (most of the cost of a rebuild was the other elements, e.g. a
    // 180-pick drum evaluated once per track-frame coordinate); after b's last column its part
    // is put back
    let base = (ws.work.markers.clone(), ws.work.el_out.clone(), ws.work.bodies.clone());
    ws.eval2 = ws.eval.clone();
    let on = |m: usize, b: usize| base.0[m].as_ref().is_some_and(|k| k.body == Some(b));
    // the constraint rows of the joints on each body (all rows for a column of no body)
    let all_rows: Vec<(usize, usize)> = l.joint_rows.iter().map(|&(r0, count, _)| (r0, count)).collect();
    let rows_on: Vec<Vec<(usize, usize)>> = (0..sys.model.bodies.len()).map(|b| sys.model.joints.iter().zip(&all_rows).filter(|(jt, _)| on(jt.marker_i, b) || on(jt.marker_j, b)).map(|(_, r)| *r).collect()).collect();
    let col = |sys: &System<'_>, s: &State, ws: &mut Workspace, w: What, rows: &[(usize, usize)], out_r: &mut Vec<f64>, out_y: &mut Vec<f64>| {
        sys.eval(s.t, &s.pos, &s.vel, &s.acc, &s.lambda, &s.y, w, &mut ws.work, &mut ws.eval2);
        ws.stats.residual_evaluations += 1;
        mask_redundant(&ws.redundant, l.n_vel, &mut ws.eval2);
        marker_borne(&ws.eval, &ws.eval2, &lambda, rows, nv, out_r);
        out_y.clear();
        out_y.extend_from_slice(&ws.eval2.ydot);
    };
    let (mut rp, mut rm, mut ypp, mut ym) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let restore = |ws: &mut Workspace, b: usize| {
        for &(r0, count) in &rows_on[b] {
            ws.eval2.g[r0 * nv..(r0 + count) * nv].copy_from_slice(&ws.eval.g[r0 * nv..(r0 + count) * nv]);
            ws.eval2.phi[r0..r0 + count].copy_from_slice(&ws.eval.phi[r0..r0 + count]);
        }
        for m in (0..base.0.len()).filter(|&m| on(m, b)) {
            ws.work.markers[m] = base.0[m].clone();
        }
        for (e, el) in sys.model.elements.iter().enumerate() {
            if el.markers().iter().any(|&m| on(m, b)) {
                ws.work.el_out[e] = base.1[e].clone();
            }
        }
        ws.work.bodies[b].r = base.2[b].r;
        ws.work.bodies[b].x = base.2[b].x;
    };
    // scale of each coordinate for the step size
    for j in 0..nv {
        let ob = l.body_of_vel(j);
        let w_col = What { only_body: ob, body_terms: false, ..w_full };
        let rows = ob.map_or(all_rows.as_slice(), |b| rows_on[b].as_slice());
        // positions
        let eps = if central { 1e-6 } else { 1e-7 };
        delta.iter_mut().for_each(|d| *d = 0.0);
        delta[j] = eps;
        s.pos = st.pos.clone();
        s.pos.retract(l, &delta);
        col(sys, &s, ws, w_col, rows, &mut rp, &mut ypp);
        if central {
            delta[j] = -eps;
            s.pos = st.pos.clone();
            s.pos.retract(l, &delta);
            col(sys, &s, ws, w_col, rows, &mut rm, &mut ym);
            for i in 0..nv {
                k[i * nv + j] += (rp[i] - rm[i]) / (2.0 * eps);
            }
            for i in 0..ny {
                yk[i * nv + j] = (ypp[i] - ym[i]) / (2.0 * eps);
            }
        } else {
            for i in 0..nv {
                k[i * nv + j] += rp[i] / eps;
            }
            for i in 0..ny {
                yk[i * nv + j] = (ypp[i] - ws.eval.ydot[i]) / eps;
            }
        }
        s.pos = st.pos.clone();
        // velocities
        let epsv = if central { 1e-5 * (1.0 + st.vel[j].abs()) } else { fd_step(st.vel[j]) };
        s.vel[j] = st.vel[j] + epsv;
        col(sys, &s, ws, w_col, rows, &mut rp, &mut ypp);
        if central {
            s.vel[j] = st.vel[j] - epsv;
            col(sys, &s, ws, w_col, rows, &mut rm, &mut ym);
            for i in 0..nv {
                c[i * nv + j] += (rp[i] - rm[i]) / (2.0 * epsv);
            }
            for i in 0..ny {
                yc[i * nv + j] = (ypp[i] - ym[i]) / (2.0 * epsv);
            }
        } else {
            for i in 0..nv {
                c[i * nv + j] += rp[i] / epsv;
            }
            for i in 0..ny {
                yc[i * nv + j] = (ypp[i] - ws.eval.ydot[i]) / epsv;
            }
        }
        s.vel[j] = st.vel[j];
        if let Some(b) = ob.filter(|&b| j + 1 == l.body_block(b).end) {
            restore(ws, b);
        }
    }
    // element states move only the elements
    let w_col = What { only_body: None, body_terms: false, ..w_full };
    let rows: &[(usize, usize)] = &[];
    for j in 0..ny {
        let eps = if central { 1e-5 * (1.0 + st.y[j].abs()) } else { fd_step(st.y[j]) };
        s.y[j] = st.y[j] + eps;
        col(sys, &s, ws, w_col, rows, &mut rp, &mut ypp);
        if central {
            s.y[j] = st.y[j] - eps;
            col(sys, &s, ws, w_col, rows, &mut rm, &mut ym);
            for i in 0..nv {
                ry[i * ny + j] = (rp[i] - rm[i]) / (2.0 * eps);
            }
            for i in 0..ny {
                yy[i * ny + j] = (ypp[i] - ym[i]) / (2.0 * eps);
            }
        } else {
            for i in 0..nv {
                ry[i * ny + j] = rp[i] / eps;
            }
            for i in 0..ny {
                yy[i * ny + j] = (ypp[i] - ws.eval.ydot[i]) / eps;
            }
        }
        s.y[j] = st.y[j];
    }
    ws.stats.jacobian_evaluations += 1;
    // the element-state columns left their last outputs in the workspace: the unperturbed ones
    // back (the bodies' frames and the markers they recomputed are the unperturbed ones), so
    // ws is as the unperturbed evaluation left it
    if ny > 0 {
        ws.work.el_out.clone_from(&base.1);
    }
    (k, c, yk, yc, ry, yy)
}

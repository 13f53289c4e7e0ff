//! Initial conditions: assembly of the constraints (positions), consistent velocities (joint
//! rates and drivers) and consistent accelerations and multipliers.

use crate::dense::Lu;
use crate::state::{State, Workspace, eval_into};
use crate::system::{System, What};
use flexcut_model::geom::{V3, skew};

/// Why consistent initial conditions could not be found.
#[derive(Debug, thiserror::Error)]
pub enum InitError {
    /// the position constraints could not be satisfied
    #[error("the constraints cannot be assembled: |Phi| = {residual:.3e} after {iterations} iterations (check joint positions and loop closures; worst row {row} of joint '{joint}')")]
    Assembly {
        /// |Phi| left [m or rad]
        residual: f64,
        /// Newton iterations taken
        iterations: usize,
        /// the worst constraint row
        row: usize,
        /// its joint
        joint: String,
    },
    /// a start given by `<flexcut:initial link>` that the constraints change by more than its
    /// tolerance
    #[error("line {line}: <flexcut:initial link=\"{link}\"> {what} = ({}) contradicts the joints, which imply ({}) there: a change of {change:.3e} beyond the tolerance {tolerance:e} (in the unit of {what}); correct the start, or raise tolerance=\"...\" to let the projection adjust it", fmt_list(.given), fmt_list(.consistent))]
    Contradicted {
        /// the link
        link: String,
        /// the given quantity (xyz, rpy, linear, angular, modes, modal_rates)
        what: &'static str,
        /// as given [SI]
        given: Vec<f64>,
        /// what the constraints imply [SI]
        consistent: Vec<f64>,
        /// the largest change of a component (rpy: the rotation angle) [SI]
        change: f64,
        /// the element's tolerance [SI]
        tolerance: f64,
        /// line of the `<flexcut:initial>` element
        line: usize,
    },
    /// a singular system
    #[error("singular system in the initial {what} analysis (a massless body, or constraints that lock each other in a way the redundancy check cannot resolve)")]
    Singular {
        /// which analysis (velocities, accelerations)
        what: &'static str,
    },
}

fn joint_of_row(sys: &System<'_>, row: usize) -> String {
    for (j, &(r0, c, _)) in sys.layout.joint_rows.iter().enumerate() {
        if row >= r0 && row < r0 + c {
            return sys.model.joints[j].name.clone();
        }
    }
    "?".into()
}

/// Moves the positions onto Phi = 0 by least-norm Gauss–Newton corrections.
pub fn assemble(sys: &System<'_>, st: &mut State, ws: &mut Workspace) -> Result<usize, InitError> {
    let l = &sys.layout;
    let (nv, nc) = (l.n_vel, l.n_con);
    if nc == 0 {
        return Ok(0);
    }
    let mut lu = Lu::default();
    let mut tmp = Vec::new();
    let given = Given::positions(sys);
    // all rows take part (the regularised least-norm step copes with dependent rows); the
    // redundant ones are found at the assembled configuration
    ws.redundant.clear();
    for it in 0..60 {
        eval_into(sys, st, What { mass: false, jacobian: true, ..Default::default() }, ws);
        let phi = ws.eval.phi.clone();
        let (row, res) = phi.iter().enumerate().fold((0, 0.0f64), |b, (i, v)| if v.abs() > b.1 { (i, v.abs()) } else { b });
        if res < 1e-12 {
            crate::state::detect_redundant(sys, st, ws);
            check_positions(sys, st, ws, &given)?;
            return Ok(it);
        }
        if it == 59 {
            return Err(InitError::Assembly { residual: res, iterations: it, row, joint: joint_of_row(sys, row) });
        }
        // the least-norm step over the rows C = [G; S]: (C C^T + eps I) mu = [Phi; 0],
        // delta = -C^T mu, where S holds the given start's rows the constraints leave free
        // (delta = 0 along them keeps what the user gave)
        let mut c = ws.eval.g.clone();
        let mut rhs = phi.clone();
        for row in given.free_rows(sys, st, &ws.eval.g, nc) {
            c.extend_from_slice(&row);
            rhs.push(0.0);
        }
        let nr = rhs.len();
        let mut a = vec![0.0; nr * nr];
        let mut dmax: f64 = 0.0;
        for i in 0..nr {
            for j in 0..nr {
                a[i * nr + j] = (0..nv).map(|k| c[i * nv + k] * c[j * nv + k]).sum();
            }
            dmax = dmax.max(a[i * nr + i]);
        }
        for i in 0..nr {
            a[i * nr + i] += 1e-12 * dmax.max(1e-300);
        }
        if !lu.factor(&a, nr) {
            return Err(InitError::Singular { what: "assembly" });
        }
        lu.solve(&mut rhs, &mut tmp);
        let delta: Vec<f64> = (0..nv).map(|k| -(0..nr).map(|i| c[i * nv + k] * rhs[i]).sum::<f64>()).collect();
        st.pos.retract(l, &delta);
    }
    unreachable!()
}

/// Numbers for messages: nine decimals, trailing zeros dropped (round-off of a solve reads 0).
fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| {
            let s = format!("{x:.9}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" { "0".to_string() } else { s.to_string() }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The values a `<flexcut:initial link>` gives, each as rows over the velocity coordinates
/// (a position-level value's rows map a correction delta to its change).
struct Given {
    items: Vec<GivenItem>,
}

struct GivenItem {
    body: usize,
    what: &'static str,
    /// as given: the target of the rows [SI]
    value: Vec<f64>,
}

impl Given {
    /// xyz, rpy and modes of every body.
    fn positions(sys: &System<'_>) -> Self {
        Self::collect(sys, true)
    }
    /// linear, angular and modal_rates of every body.
    fn velocities(sys: &System<'_>) -> Self {
        Self::collect(sys, false)
    }
    fn collect(sys: &System<'_>, positions: bool) -> Self {
        let mut items = Vec::new();
        for (b, body) in sys.model.bodies.iter().enumerate() {
            let s = &body.start;
            let v3 = |v: &V3| vec![v.x, v.y, v.z];
            let list: [(&'static str, Option<Vec<f64>>); 3] = if positions {
                [("xyz", s.xyz.as_ref().map(v3)), ("rpy", s.rpy.as_ref().map(v3)), ("modes", s.modes.clone())]
            } else {
                [("linear", s.linear.as_ref().map(v3)), ("angular", s.angular.as_ref().map(v3)), ("modal_rates", s.modal_rates.clone())]
            };
            for (what, value) in list {
                if let Some(value) = value {
                    items.push(GivenItem { body: b, what, value });
                }
            }
        }
        Given { items }
    }

    /// The rows of one item at the current positions: the item's value changes by rows * delta.
    fn rows(sys: &System<'_>, st: &State, item: &GivenItem) -> Vec<Vec<f64>> {
        let l = &sys.layout;
        let (b, nv) = (item.body, l.n_vel);
        let vo = l.body_vel[b];
        let body = &sys.model.bodies[b];
        let r = *st.pos.quat(l, b).to_rotation_matrix().matrix();
        // the link frame rides on the floating frame: its origin moves by dx + R (dtheta x u_L)
        // and it turns by R dtheta (world)
        let ru = r * skew(&body.link_in_body.t);
        let r_link = r * body.link_in_body.r.to_rotation_matrix().matrix();
        let mut rows = Vec::new();
        match item.what {
            "xyz" | "linear" | "rpy" | "angular" => {
                let lin = matches!(item.what, "xyz" | "linear");
                let mut world = vec![vec![0.0; nv]; 3];
                for (k, row) in world.iter_mut().enumerate() {
                    for j in 0..3 {
                        if lin {
                            row[vo + j] = if j == k { 1.0 } else { 0.0 };
                            row[vo + 3 + j] = -ru[(k, j)];
                        } else {
                            row[vo + 3 + j] = r[(k, j)];
                        }
                    }
                }
                if body.start.link_axes && matches!(item.what, "linear" | "angular") {
                    // components in the link's axes: R_L^T times the world rows
                    for k in 0..3 {
                        rows.push((0..nv).map(|c| (0..3).map(|j| r_link[(j, k)] * world[j][c]).sum()).collect());
                    }
                } else {
                    rows = world;
                }
            }
            _ => {
                for k in 0..item.value.len() {
                    let mut row = vec![0.0; nv];
                    row[vo + 6 + k] = 1.0;
                    rows.push(row);
                }
            }
        }
        rows
    }

    /// Every item's rows that are independent of the constraint rows `g` (n_con rows) and of
    /// the earlier kept rows: the directions the constraints leave to the user.
    fn free_rows(&self, sys: &System<'_>, st: &State, g: &[f64], nc: usize) -> Vec<Vec<f64>> {
        let nv = sys.layout.n_vel;
        let rows: Vec<Vec<f64>> = self.items.iter().flat_map(|it| Self::rows(sys, st, it)).collect();
        keep_independent(g, nc, nv, rows)
    }
}

/// The rows of `extra` that are independent of the `nc` rows of `g` and of the earlier kept
/// ones (Gram–Schmidt in row order, as the redundancy check of the joints).
fn keep_independent(g: &[f64], nc: usize, nv: usize, extra: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let mut stacked = g[..nc * nv].to_vec();
    for r in &extra {
        stacked.extend_from_slice(r);
    }
    let red = crate::state::redundant_rows(&stacked, nc + extra.len(), nv);
    extra.into_iter().enumerate().filter(|(i, _)| !red[nc + i]).map(|(_, r)| r).collect()
}

/// The current value of a given item (xyz: the link origin, rpy: the link's roll, pitch, yaw,
/// modes: q) and its change from what was given (rpy: the rotation angle between the two).
fn position_change(sys: &System<'_>, st: &State, item: &GivenItem) -> (Vec<f64>, f64) {
    let l = &sys.layout;
    let b = item.body;
    let body = &sys.model.bodies[b];
    let link = flexcut_model::geom::Pose { t: st.pos.x(l, b), r: st.pos.quat(l, b) }.mul(&body.link_in_body);
    match item.what {
        "xyz" => {
            let v = vec![link.t.x, link.t.y, link.t.z];
            let d = v.iter().zip(&item.value).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            (v, d)
        }
        "rpy" => {
            let (r, p, y) = link.r.euler_angles();
            let given = nalgebra::UnitQuaternion::from_euler_angles(item.value[0], item.value[1], item.value[2]);
            (vec![r, p, y], link.r.angle_to(&given))
        }
        _ => {
            let q = st.pos.q(l, b);
            let v = q[..item.value.len()].to_vec();
            let d = v.iter().zip(&item.value).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            (v, d)
        }
    }
}

/// Compares each given value with what the projection made of it: beyond the element's
/// tolerance an error, a smaller change beyond round-off a warning.
fn judge(sys: &System<'_>, ws: &mut Workspace, item: &GivenItem, now: Vec<f64>, change: f64) -> Result<(), InitError> {
    let body = &sys.model.bodies[item.body];
    let tol = body.start.tolerance;
    let scale = item.value.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    if change > tol {
        return Err(InitError::Contradicted { link: body.name.clone(), what: item.what, given: item.value.clone(), consistent: now, change, tolerance: tol, line: body.start.line });
    }
    if change > 1e-9 * scale {
        ws.stats.warn(format!(
            "line {}: <flexcut:initial link=\"{}\"> {} adjusted to the joints: given ({}), used ({}), a change of {change:.3e} within the tolerance {tol:e}",
            body.start.line,
            body.name,
            item.what,
            fmt_list(&item.value),
            fmt_list(&now)
        ));
    }
    Ok(())
}

fn check_positions(sys: &System<'_>, st: &State, ws: &mut Workspace, given: &Given) -> Result<(), InitError> {
    for item in &given.items {
        let (now, change) = position_change(sys, st, item);
        judge(sys, ws, item, now, change)?;
    }
    Ok(())
}

/// dPhi/dt at fixed positions (driver rows) by central differences in time.
fn phi_t(sys: &System<'_>, st: &State, ws: &mut Workspace) -> Vec<f64> {
    let eps = 1e-6;
    let mut s = st.clone();
    s.t = st.t + eps;
    eval_into(sys, &s, What { mass: false, jacobian: false, ..Default::default() }, ws);
    let p1 = ws.eval.phi.clone();
    s.t = st.t - eps;
    eval_into(sys, &s, What { mass: false, jacobian: false, ..Default::default() }, ws);
    p1.iter().zip(&ws.eval.phi).map(|(a, b)| (a - b) / (2.0 * eps)).collect()
}

/// Velocities: the M-weighted least-norm v (minimum kinetic energy) with G v + Phi_t = 0, the
/// prescribed initial joint rates (URDF joints with a `<flexcut:initial velocity>`) and the
/// given body velocities (`<flexcut:initial link>` linear, angular, modal_rates), and modal
/// rates 0 where none is given and the constraints leave them free. A given
/// value the constraints determine is replaced by the value they imply (checked against the
/// element's tolerance: an error beyond it, a warning within).
pub fn velocities(sys: &System<'_>, st: &mut State, ws: &mut Workspace) -> Result<(), InitError> {
    let l = &sys.layout;
    let (nv, nc) = (l.n_vel, l.n_con);
    eval_into(sys, st, What::default(), ws);
    let m = ws.eval.m.clone();
    let g = ws.eval.g.clone();
    let pt = phi_t(sys, st, ws);
    // extra rows: joint rates of undriven joints with an initial velocity
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for j in &sys.model.joints {
        if j.initial_velocity == 0.0 || j.driver.is_some() {
            continue;
        }
        let mi = sys.marker(&st.pos, &st.vel, &st.acc, j.marker_i, &mut ws.work);
        let zi = mi.r.column(2).into_owned();
        let rot = j.kind.rotates();
        // the drive-row Jacobian: rotation (w_j - w_i).z_i, translation z_i.(v_j - v_i)
        let mut row = vec![0.0; nv];
        let jac = marker_jacobians(sys, st, ws, j.marker_i, j.marker_j);
        for (side, (body, jp, jr)) in jac.iter().enumerate() {
            let sgn = if side == 0 { -1.0 } else { 1.0 };
            if let Some(b) = body {
                let vo = l.body_vel[*b];
                for c in 0..jp.len() {
                    row[vo + c] += sgn * if rot { jr[c].dot(&zi) } else { jp[c].dot(&zi) };
                }
            }
        }
        rows.push((row, j.initial_velocity));
    }
    // a given row the constraints, the joint rates or an earlier given row already determine
    // is left to them (its value is checked below)
    let given = Given::velocities(sys);
    let mut kept: Vec<f64> = Vec::with_capacity((nc + rows.len()) * nv);
    for c in 0..nc {
        let on = !ws.is_redundant(c);
        kept.extend((0..nv).map(|k| if on { g[c * nv + k] } else { 0.0 }));
    }
    for (row, _) in &rows {
        kept.extend_from_slice(row);
    }
    // the rows of each given item at this configuration (the check below reads them again)
    let item_rows: Vec<Vec<Vec<f64>>> = given.items.iter().map(|item| Given::rows(sys, st, item)).collect();
    for (item, irows) in given.items.iter().zip(&item_rows) {
        for (row, value) in irows.iter().zip(&item.value) {
            if !keep_independent(&kept, kept.len() / nv, nv, vec![row.clone()]).is_empty() {
                kept.extend_from_slice(row);
                rows.push((row.clone(), *value));
            }
        }
    }
    // the elastic rates the user did not give start at 0 (the body moves rigidly at t = 0)
    // unless the constraints or the rows above determine them: a minimum-energy solve would
    // otherwise trade frame motion for modal rates through the coupling M_rq of the frame and
    // the modes, and a flexible rotor given a spin would start with a spurious whirl
    // (one pass over all of them: a body of 500 modes would otherwise orthogonalise 500 times)
    for row in keep_independent(&kept, kept.len() / nv, nv, unstated_modal_rates(sys)) {
        rows.push((row, 0.0));
    }
    let nr = nc + rows.len();
    let n = nv + nr;
    let mut a = vec![0.0; n * n];
    for i in 0..nv {
        for k in 0..nv {
            a[i * n + k] = m[i * nv + k];
        }
    }
    for c in 0..nc {
        for k in 0..nv {
            a[(nv + c) * n + k] = g[c * nv + k];
            a[k * n + nv + c] = g[c * nv + k];
        }
    }
    for (r, (row, _)) in rows.iter().enumerate() {
        for k in 0..nv {
            a[(nv + nc + r) * n + k] = row[k];
            a[k * n + nv + nc + r] = row[k];
        }
    }
    for c in 0..nc {
        if ws.is_redundant(c) {
            a[(nv + c) * n + nv + c] = 1.0;
        }
    }
    let mut b = vec![0.0; n];
    for c in 0..nc {
        b[nv + c] = -pt[c];
    }
    for (r, (_, v)) in rows.iter().enumerate() {
        b[nv + nc + r] = *v;
    }
    let mut lu = Lu::default();
    if !lu.factor(&a, n) {
        return Err(InitError::Singular { what: "velocity" });
    }
    let mut tmp = Vec::new();
    lu.solve(&mut b, &mut tmp);
    st.vel.copy_from_slice(&b[..nv]);
    for (item, irows) in given.items.iter().zip(&item_rows) {
        let now: Vec<f64> = irows.iter().map(|row| row.iter().zip(&st.vel).map(|(a, v)| a * v).sum()).collect();
        let change = now.iter().zip(&item.value).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        judge(sys, ws, item, now, change)?;
    }
    Ok(())
}

/// The rows q_dot_k of every flexible body's modal rates that no `modal_rates` gives.
fn unstated_modal_rates(sys: &System<'_>) -> Vec<Vec<f64>> {
    let l = &sys.layout;
    let mut rows = Vec::new();
    for (b, body) in sys.model.bodies.iter().enumerate() {
        let given = body.start.modal_rates.as_ref().map_or(0, |v| v.len());
        for k in given..l.body_n[b] {
            let mut row = vec![0.0; l.n_vel];
            row[l.body_vel[b] + 6 + k] = 1.0;
            rows.push(row);
        }
    }
    rows
}

/// (body, Jp columns, Jr columns) of two markers.
#[allow(clippy::type_complexity)]
fn marker_jacobians(sys: &System<'_>, st: &State, ws: &mut Workspace, mi: usize, mj: usize) -> Vec<(Option<usize>, Vec<flexcut_model::geom::V3>, Vec<flexcut_model::geom::V3>)> {
    eval_into(sys, st, What::default(), ws);
    [mi, mj]
        .iter()
        .map(|&m| {
            let k = ws.work.markers[m].as_ref().unwrap();
            (k.body, k.jp.clone(), k.jr.clone())
        })
        .collect()
}

/// Accelerations and multipliers from [[M, G^T], [G, 0]] [a; lambda] = [f - g; -c], with the
/// constraint acceleration bias c = d/dt(G v + Phi_t) along the motion (finite differences).
pub fn accelerations(sys: &System<'_>, st: &mut State, ws: &mut Workspace) -> Result<(), InitError> {
    let l = &sys.layout;
    let (nv, nc) = (l.n_vel, l.n_con);
    // bias
    let eps = 1e-6;
    let phidot = |s: &State, ws: &mut Workspace| -> Vec<f64> {
        let pt = phi_t(sys, s, ws);
        eval_into(sys, s, What { mass: false, jacobian: true, ..Default::default() }, ws);
        (0..nc).map(|c| (0..nv).map(|k| ws.eval.g[c * nv + k] * s.vel[k]).sum::<f64>() + pt[c]).collect()
    };
    let mut sp = st.clone();
    let dv: Vec<f64> = st.vel.iter().map(|v| v * eps).collect();
    sp.pos.retract(l, &dv);
    sp.t = st.t + eps;
    let p1 = phidot(&sp, ws);
    let mut sm = st.clone();
    let dvm: Vec<f64> = st.vel.iter().map(|v| -v * eps).collect();
    sm.pos.retract(l, &dvm);
    sm.t = st.t - eps;
    let p0 = phidot(&sm, ws);
    let bias: Vec<f64> = p1.iter().zip(&p0).map(|(a, b)| (a - b) / (2.0 * eps)).collect();
    // f - g: -r at a = 0, lambda = 0
    let mut s0 = st.clone();
    s0.acc.iter_mut().for_each(|x| *x = 0.0);
    s0.lambda.iter_mut().for_each(|x| *x = 0.0);
    eval_into(sys, &s0, What::default(), ws);
    let n = nv + nc;
    let mut a = vec![0.0; n * n];
    for i in 0..nv {
        for k in 0..nv {
            a[i * n + k] = ws.eval.m[i * nv + k];
        }
    }
    for c in 0..nc {
        for k in 0..nv {
            a[(nv + c) * n + k] = ws.eval.g[c * nv + k];
            a[k * n + nv + c] = ws.eval.g[c * nv + k];
        }
    }
    for c in 0..nc {
        if ws.is_redundant(c) {
            a[(nv + c) * n + nv + c] = 1.0;
        }
    }
    let mut b = vec![0.0; n];
    for i in 0..nv {
        b[i] = -ws.eval.r[i];
    }
    for c in 0..nc {
        b[nv + c] = -bias[c];
    }
    let mut lu = Lu::default();
    if !lu.factor(&a, n) {
        return Err(InitError::Singular { what: "acceleration" });
    }
    let mut tmp = Vec::new();
    lu.solve(&mut b, &mut tmp);
    st.acc.copy_from_slice(&b[..nv]);
    st.acc_alpha.copy_from_slice(&b[..nv]);
    st.lambda.copy_from_slice(&b[nv..]);
    Ok(())
}

//! Static equilibrium: Newton on -f(q) + G^T lambda = 0, Phi(q) = 0 (and element rates = 0),
//! with gravity applied in load steps. With unilateral supports every Newton step is the
//! convex QP
//!
//!   min 1/2 d^T K d + r0^T d + sum_k 1/2 k_k c_k^2
//!   s.t. G d = -Phi,  c_k >= 0,  c_k + n_k . (J_k d) >= -gap_k
//!
//! (c_k: compression of support k's penalty spring, gap_k = n_k . p_k - offset), solved with
//! clarabel; its equality multipliers are the joint forces lambda and its inequality
//! multipliers the support forces k_k c_k.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::dense::Lu;
use crate::state::{State, Workspace, eval_into, tangents};
use crate::system::{System, What};

/// Why no static equilibrium was found.
#[derive(Debug, thiserror::Error)]
pub enum StaticsError {
    #[error(
        "no static equilibrium found: Newton stalled at load factor {load:.3} after {iterations} iterations (residual {residual:.3e}); a free body or mechanism without stiffness cannot be in static equilibrium: fix it, drive it, or start the run from the assembly (start=\"assembly\")"
    )]
    /// Newton stalled
    NoConvergence {
        /// the load factor reached [-]
        load: f64,
        /// iterations taken
        iterations: usize,
        /// the residual left
        residual: f64,
    },
    /// the static stiffness matrix is singular
    #[error("the static stiffness matrix is singular at load factor {load:.3}: some motion has no stiffness (a free body, an undriven mechanism); fix it, drive it, or use start=\"assembly\"")]
    Singular {
        /// the load factor [-]
        load: f64,
    },
    /// the unilateral-support QP failed (the solver's message)
    #[error("support QP failed: {0}")]
    Qp(String),
}

/// Result of a static analysis.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct StaticsReport {
    /// Newton iterations over all load steps
    pub iterations: usize,
    /// load steps taken
    pub load_steps: usize,
    /// final |r| and |Phi|
    pub residual: f64,
    /// max |Phi| [m or rad]
    pub constraint_violation: f64,
    /// support forces [N] (compression positive), by support
    pub support_forces: Vec<f64>,
    /// Newton steps taken on a regularised tangent (a motion had no stiffness, e.g. rollers
    /// not yet touching the ground)
    pub regularised_steps: usize,
}

/// Largest position increment of a static Newton step [m, rad or modal units] (trust region,
/// see `equilibrium`): small against machine dimensions, large against contact penetrations
/// and elastic deflections; a start far from equilibrium takes more, shorter steps.
pub const STEP_LIMIT: f64 = 0.05;

/// Finds the static equilibrium starting from `st` (velocities and accelerations are set to
/// zero).
pub fn equilibrium(sys: &System<'_>, st: &mut State, ws: &mut Workspace) -> Result<StaticsReport, StaticsError> {
    let l = &sys.layout;
    let (nv, nc, ny) = (l.n_vel, l.n_con, l.n_y);
    st.vel.iter_mut().for_each(|v| *v = 0.0);
    st.acc.iter_mut().for_each(|v| *v = 0.0);
    st.acc_alpha.iter_mut().for_each(|v| *v = 0.0);
    let steps = sys.model.solver.load_steps.max(1);
    let mut rep = StaticsReport { load_steps: steps, ..Default::default() };
    let has_supports = !sys.model.supports.is_empty();
    let mut lu = Lu::default();
    let mut tmp = Vec::new();
    let mut support_forces = vec![0.0; sys.model.supports.len()];
    let profile = flexcut_trace::enabled();
    for step in 1..=steps {
        let load = step as f64 / steps as f64;
        let what = What { mass: true, jacobian: true, gravity_scale: load, supports: false, statics: true, only_body: None, body_terms: true };
        let mut converged = false;
        let mut last = f64::INFINITY;
        for it in 0..200 {
            let (k, _c, yk, _yc, ry, yy) = tangents(sys, st, what, false, ws);
            let ev = &ws.eval;
            let rnorm = ev.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let pnorm = ev.phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let ynorm = ev.ydot.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            rep.iterations += 1;
            let n = nv + nc + ny;
            let delta: Vec<f64>;
            // relative increment of the element states (a preload, a pressure): converged
            // positions alone do not mean converged states (regression: a locked cylinder's
            // preload stopped 0.15 N short of m g)
            let mut ymove = 0.0f64;
            let mut clipped = false;
            if has_supports {
                let (d, lam, sf) = support_qp(sys, st, ws, &k, what)?;
                delta = d;
                st.lambda.copy_from_slice(&lam);
                support_forces = sf;
            } else {
                let mut m = vec![0.0; n * n];
                for i in 0..nv {
                    for j in 0..nv {
                        m[i * n + j] = k[i * nv + j];
                    }
                    for c in 0..nc {
                        m[i * n + nv + c] = ev.g[c * nv + i];
                        m[(nv + c) * n + i] = ev.g[c * nv + i];
                    }
                    for j in 0..ny {
                        m[i * n + nv + nc + j] = ry[i * ny + j];
                        m[(nv + nc + j) * n + i] = yk[j * nv + i];
                    }
                }
                for i in 0..ny {
                    for j in 0..ny {
                        m[(nv + nc + i) * n + nv + nc + j] = yy[i * ny + j];
                    }
                }
                for c in 0..nc {
                    if ws.is_redundant(c) {
                        m[(nv + c) * n + nv + c] = 1.0;
                    }
                }
                let mut regularised = false;
                if !lu.factor(&m, n) {
                    // a motion without stiffness, often a machine whose rollers do not touch
                    // the ground yet (penalty contact has no stiffness across a gap): take a
                    // Levenberg–Marquardt step on K + lambda M, at most STEP_LIMIT long, until
                    // the contacts close and the true tangent is regular again
                    let kmax = (0..nv).map(|i| k[i * nv + i].abs()).fold(0.0, f64::max);
                    let mmax = (0..nv).map(|i| ev.m[i * nv + i].abs()).fold(0.0, f64::max).max(1e-300);
                    let mut lambda = 1e-8 * kmax.max(1.0) / mmax;
                    for _ in 0..6 {
                        let mut mr = m.clone();
                        for i in 0..nv {
                            mr[i * n + i] += lambda * ev.m[i * nv + i].abs().max(1e-12 * mmax);
                        }
                        if lu.factor(&mr, n) {
                            regularised = true;
                            break;
                        }
                        lambda *= 100.0;
                    }
                    if !regularised {
                        return Err(StaticsError::Singular { load });
                    }
                    rep.regularised_steps += 1;
                }
                let mut rhs: Vec<f64> = ev.r.iter().map(|x| -x).chain(ev.phi.iter().map(|x| -x)).chain(ev.ydot.iter().map(|x| -x)).collect();
                lu.solve(&mut rhs, &mut tmp);
                // trust region on every step: a saturating force (a friction cap, a contact
                // about to open) makes the tangent nearly singular, and one full Newton step
                // would throw the machine off its contacts
                let big = rhs[..nv].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                if big > STEP_LIMIT {
                    let f = STEP_LIMIT / big;
                    rhs.iter_mut().for_each(|v| *v *= f);
                    clipped = true;
                }
                for c in 0..nc {
                    st.lambda[c] += rhs[nv + c];
                }
                for j in 0..ny {
                    st.y[j] += rhs[nv + nc + j];
                    ymove = ymove.max(rhs[nv + nc + j].abs() / (1.0 + st.y[j].abs()));
                }
                delta = rhs[..nv].to_vec();
            }
            let dmax = delta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if profile {
                flexcut_trace::trace!("statics load {load:.3} it {it}: |r| {rnorm:.3e}, |phi| {pnorm:.3e}, |ydot| {ynorm:.3e}, |dx| {dmax:.3e}, regularised steps {}", rep.regularised_steps);
            }
            st.pos.retract(l, &delta);
            let scale = 1.0 + rnorm.max(1e-300);
            rep.residual = rnorm;
            rep.constraint_violation = pnorm;
            if dmax < 1e-11 && pnorm < 1e-9 && ynorm <= 1e-9 * (1.0 + ynorm) && ymove < 1e-12 {
                converged = true;
                break;
            }
            if !clipped && (it > 30 && dmax > 0.9 * last || it >= 60) {
                break;
            }
            last = dmax;
            let _ = scale;
        }
        if !converged {
            return Err(StaticsError::NoConvergence { load, iterations: rep.iterations, residual: rep.residual });
        }
    }
    // final multipliers at zero motion
    eval_into(sys, st, What { supports: false, ..Default::default() }, ws);
    rep.support_forces = support_forces;
    Ok(rep)
}

/// One Newton step with unilateral supports as a QP: returns (delta, lambda, support forces).
fn support_qp(sys: &System<'_>, st: &State, ws: &mut Workspace, k: &[f64], what: What) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), StaticsError> {
    let l = &sys.layout;
    let (nv, nc) = (l.n_vel, l.n_con);
    let supports = &sys.model.supports;
    let ns = supports.len();
    eval_into(sys, st, what, ws);
    let ev = ws.eval.clone();
    // r0 = residual without the current constraint forces
    let mut r0 = ev.r.clone();
    for c in 0..nc {
        for i in 0..nv {
            r0[i] -= ev.g[c * nv + i] * st.lambda[c];
        }
    }
    let nx = nv + ns;
    // P: the symmetric part of K with its eigenvalues mirrored to |lambda| + rho, and the
    // support stiffness. A body resting on supports is stable only with the supports: gravity
    // alone makes K indefinite (tipping), and a QP needs a convex objective. Directions
    // without stiffness (a body on frictionless supports can slide and yaw) get the proximal
    // term rho. Both changes act on the Newton step only: at the fixed point d = 0 the
    // optimality conditions do not contain P, so the equilibrium is unchanged (a modified
    // Newton method, linear convergence where K was modified).
    let ksup = supports.iter().fold(0.0f64, |m, s| m.max(s.stiffness));
    let kmax = k.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(ksup).max(1.0);
    let rho = 1e-7 * kmax;
    let ks = faer::Mat::<f64>::from_fn(nv, nv, |i, j| 0.5 * (k[i * nv + j] + k[j * nv + i]));
    let evd = ks.self_adjoint_eigen(faer::Side::Lower).map_err(|e| StaticsError::Qp(format!("eigen decomposition of the stiffness: {e:?}")))?;
    let (u, lam) = (evd.U(), evd.S().column_vector());
    let mut pd = faer::Mat::<f64>::zeros(nv, nv);
    for e in 0..nv {
        let w = lam[e].abs() + rho;
        for i in 0..nv {
            let ui = u[(i, e)] * w;
            if ui == 0.0 {
                continue;
            }
            for j in i..nv {
                pd[(i, j)] += ui * u[(j, e)];
            }
        }
    }
    let mut pi = Vec::new();
    let mut pj = Vec::new();
    let mut pv = Vec::new();
    for i in 0..nv {
        for j in i..nv {
            let v = pd[(i, j)];
            if v.abs() > 1e-14 * kmax {
                pi.push(i);
                pj.push(j);
                pv.push(v);
            }
        }
    }
    for (s, sp) in supports.iter().enumerate() {
        pi.push(nv + s);
        pj.push(nv + s);
        pv.push(sp.stiffness);
    }
    let p = CscMatrix::new_from_triplets(nx, nx, pi, pj, pv);
    let mut q = r0.clone();
    q.extend(std::iter::repeat_n(0.0, ns));
    // constraints: G d + s = -Phi (zero cone); -c + s = 0 (>= 0); -(c + n.J d) + s = gap (>= 0)
    let mut ai = Vec::new();
    let mut aj = Vec::new();
    let mut av = Vec::new();
    let mut b = Vec::new();
    // redundant constraint rows are left out (their multipliers stay 0)
    let kept: Vec<usize> = (0..nc).filter(|&c| !ws.is_redundant(c)).collect();
    let ne = kept.len();
    for (row, &c) in kept.iter().enumerate() {
        for i in 0..nv {
            let g = ev.g[c * nv + i];
            if g != 0.0 {
                ai.push(row);
                aj.push(i);
                av.push(g);
            }
        }
        b.push(-ev.phi[c]);
    }
    for s in 0..ns {
        ai.push(ne + s);
        aj.push(nv + s);
        av.push(-1.0);
        b.push(0.0);
    }
    for (s, sp) in supports.iter().enumerate() {
        let mk = ws.work.markers[sp.marker].as_ref().unwrap().clone();
        let gap = sp.normal.dot(&mk.p) - sp.offset;
        let row = ne + ns + s;
        if let Some(bd) = mk.body {
            let vo = l.body_vel[bd];
            for c in 0..mk.jp.len() {
                let v = sp.normal.dot(&mk.jp[c]);
                if v != 0.0 {
                    ai.push(row);
                    aj.push(vo + c);
                    av.push(-v);
                }
            }
        }
        ai.push(row);
        aj.push(nv + s);
        av.push(-1.0);
        b.push(gap);
    }
    let a = CscMatrix::new_from_triplets(ne + 2 * ns, nx, ai, aj, av);
    let cones = [SupportedConeT::ZeroConeT(ne), SupportedConeT::NonnegativeConeT(2 * ns)];
    let settings = DefaultSettingsBuilder::default().verbose(false).max_iter(200).build().map_err(|e| StaticsError::Qp(format!("{e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| StaticsError::Qp(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    if !matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(StaticsError::Qp(format!("status {:?} (is the equilibrium stable, are the supports below the body?)", sol.status)));
    }
    let d = sol.x[..nv].to_vec();
    let mut lam = vec![0.0; nc];
    for (row, &c) in kept.iter().enumerate() {
        lam[c] = sol.z[row];
    }
    let forces: Vec<f64> = (0..ns).map(|s| sol.z[ne + ns + s]).collect();
    Ok((d, lam, forces))
}

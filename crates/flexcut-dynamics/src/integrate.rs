//! Generalized-alpha time integration of the index-3 equations of motion on the Lie group
//! R^3 x SO(3) x R^n of every body (Arnold & Brüls, "Convergence of the generalized-alpha
//! scheme for constrained mechanical systems", Multibody Syst. Dyn. 18 (2007); Brüls, Cardona
//! & Arnold, "Lie group generalized-alpha time integration of constrained flexible multibody
//! systems", Mech. Mach. Theory 48 (2012)). With spectral radius rho_inf (Chung & Hulbert,
//! J. Appl. Mech. 60 (1993)):
//!
//!   alpha_m = (2 rho - 1)/(rho + 1), alpha_f = rho/(rho + 1), gamma = 1/2 - alpha_m + alpha_f,
//!   beta = (1 - alpha_m + alpha_f)^2 / 4
//!   (1 - alpha_m) at_{n+1} + alpha_m at_n = (1 - alpha_f) a_{n+1} + alpha_f a_n
//!   Delta = h v_n + h^2 (1/2 - beta) at_n + h^2 beta at_{n+1},  q_{n+1} = q_n (+) Delta
//!   v_{n+1} = v_n + h (1 - gamma) at_n + h gamma at_{n+1}
//!
//! and M a + g - f + G^T lambda = 0, Phi = 0 at t_{n+1}, solved by Newton in (a, lambda, y)
//! with the constraint rows scaled by 1/(beta' h^2). rho_inf = 1 gives the trapezoidal rule
//! (no numerical damping); rho_inf < 1 damps modes with omega h >> 1 by rho_inf per step.
//! Force-element states y follow the trapezoidal rule. The iteration matrix (finite
//! differences for the tangent stiffness and damping) is kept while Newton converges well and
//! the step size does not change.

use std::time::Instant;

use crate::checkpoint::{self, Checkpoint, CheckpointError, Cursor};
use crate::state::{Interval, State, Stats, Workspace, eval_into, tangents};
use crate::system::{System, What};

/// Generalized-alpha parameters.
#[derive(Debug, Clone, Copy)]
pub struct Alpha {
    /// alpha_m [-]
    pub am: f64,
    /// alpha_f [-]
    pub af: f64,
    /// gamma [-]
    pub gamma: f64,
    /// beta [-]
    pub beta: f64,
}

impl Alpha {
    /// The parameters of spectral radius rho_inf at infinite frequency (Chung & Hulbert 1993).
    pub fn from_rho(rho: f64) -> Self {
        let am = (2.0 * rho - 1.0) / (rho + 1.0);
        let af = rho / (rho + 1.0);
        let gamma = 0.5 - am + af;
        let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
        Self { am, af, gamma, beta }
    }
    /// beta' = beta (1 - alpha_f) / (1 - alpha_m): positions change by beta' h^2 per unit acceleration.
    pub fn beta_p(&self) -> f64 {
        self.beta * (1.0 - self.af) / (1.0 - self.am)
    }
    /// gamma' = gamma (1 - alpha_f) / (1 - alpha_m): velocities change by gamma' h per unit acceleration.
    pub fn gamma_p(&self) -> f64 {
        self.gamma * (1.0 - self.af) / (1.0 - self.am)
    }
}

/// Why a time step failed.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// Newton did not converge within the allowed iterations
    #[error("Newton did not converge at t = {t:.6} s with h = {h:.3e} s after {iterations} iterations (residual {residual:.3e})")]
    NoConvergence {
        /// time [s]
        t: f64,
        /// step size [s]
        h: f64,
        /// Newton iterations taken
        iterations: usize,
        /// the last scaled increment [-]
        residual: f64,
    },
    /// the iteration matrix could not be factorised
    #[error("the iteration matrix is singular at t = {t:.6} s (redundant constraints, or a body without mass)")]
    Singular {
        /// time [s]
        t: f64,
    },
    /// a coordinate became NaN or infinite
    #[error("non-finite state at t = {t:.6} s: body '{body}' coordinate {coordinate}")]
    NonFinite {
        /// time [s]
        t: f64,
        /// the body
        body: String,
        /// which of its coordinates
        coordinate: String,
    },
    /// a force source returned a non-finite value
    #[error("non-finite {what} at t = {t:.6} s from {source_name}")]
    NonFiniteForce {
        /// time [s]
        t: f64,
        /// what was not finite (force, torque, state rate)
        what: &'static str,
        /// the force source (element, support, gravity)
        source_name: String,
    },
    /// the step was halved below the minimum
    #[error("step size {h:.3e} s fell below the minimum {min:.3e} s at t = {t:.6} s")]
    StepTooSmall {
        /// time [s]
        t: f64,
        /// step size [s]
        h: f64,
        /// the smallest step allowed [s]
        min: f64,
    },
    /// the caller's interrupt flag was set
    #[error("stopped on request at t = {t:.6} s")]
    Interrupted {
        /// time [s]
        t: f64,
    },
}

/// One integrator with its reused iteration matrix.
pub struct Integrator<'s, 'm> {
    /// the system integrated
    pub sys: &'s System<'m>,
    /// scratch, statistics and the energy balance
    pub ws: Workspace,
    /// the generalized-alpha parameters
    pub alpha: Alpha,
    /// step size the current factorisation was built for
    jac_h: f64,
    jac_ok: bool,
    /// Newton convergence: scaled increment [-]
    pub newton_tol: f64,
    /// Newton iterations before a step fails
    pub max_newton: usize,
    /// |Phi| accepted after convergence [m, rad]
    pub phi_tol: f64,
    /// a trace sink installed (`flexcut_trace`): every Newton iteration goes to it
    profile: bool,
    /// set by the caller (e.g. on SIGINT): `run` stops before its next step with
    /// `StepError::Interrupted`, the state consistent at the last accepted step
    pub interrupt: Option<&'s std::sync::atomic::AtomicBool>,
    /// the coordinate increment Delta of the last trial (of the accepted step after `step`)
    delta: Vec<f64>,
}

/// Outcome of one step.
#[derive(Debug, Clone, Copy)]
pub struct StepReport {
    /// Newton iterations of the step
    pub iterations: usize,
    /// local error estimate (weighted, 1 = at tolerance), when asked
    pub error: f64,
}

impl<'s, 'm> Integrator<'s, 'm> {
    /// An integrator with the model's Newton settings and spectral radius `rho_inf`.
    pub fn new(sys: &'s System<'m>, rho_inf: f64) -> Self {
        let s = &sys.model.solver;
        Self { sys, ws: Workspace::new(sys), alpha: Alpha::from_rho(rho_inf), jac_h: 0.0, jac_ok: false, newton_tol: s.newton_tol, max_newton: s.max_newton, phi_tol: 1e-9, profile: flexcut_trace::enabled(), interrupt: None, delta: Vec::new() }
    }

    /// Builds and factorises the iteration matrix at the trial state, its time in
    /// `Stats::matrix_seconds`.
    fn build_matrix(&mut self, trial: &State, h: f64) -> bool {
        let started = std::time::Instant::now();
        let ok = self.build_and_factor(trial, h);
        self.ws.stats.matrix_seconds += started.elapsed().as_secs_f64();
        ok
    }

    /// `build_matrix` without the timing.
    fn build_and_factor(&mut self, trial: &State, h: f64) -> bool {
        let l = &self.sys.layout;
        let (nv, nc, ny) = (l.n_vel, l.n_con, l.n_y);
        let n = nv + nc + ny;
        let (bp, gp) = (self.alpha.beta_p() * h * h, self.alpha.gamma_p() * h);
        let (k, c, yk, yc, ry, yy) = tangents(self.sys, trial, What::default(), false, &mut self.ws);
        let ev = &self.ws.eval;
        let m = &mut self.ws.mat;
        m.clear();
        m.resize(n * n, 0.0);
        for i in 0..nv {
            for j in 0..nv {
                m[i * n + j] = ev.m[i * nv + j] + gp * c[i * nv + j] + bp * k[i * nv + j];
            }
            for cc in 0..nc {
                m[i * n + nv + cc] = ev.g[cc * nv + i];
            }
            for j in 0..ny {
                m[i * n + nv + nc + j] = ry[i * ny + j];
            }
        }
        for cc in 0..nc {
            for j in 0..nv {
                m[(nv + cc) * n + j] = ev.g[cc * nv + j];
            }
            if self.ws.redundant.get(cc).copied().unwrap_or(false) {
                m[(nv + cc) * n + nv + cc] = 1.0;
            }
        }
        // y rows: y - y_n - h/2 (ydot_n + ydot)
        for i in 0..ny {
            for j in 0..nv {
                m[(nv + nc + i) * n + j] = -0.5 * h * (gp * yc[i * nv + j] + bp * yk[i * nv + j]);
            }
            for j in 0..ny {
                m[(nv + nc + i) * n + nv + nc + j] = if i == j { 1.0 } else { 0.0 } - 0.5 * h * yy[i * ny + j];
            }
        }
        self.ws.stats.factorizations += 1;
        let ok = self.ws.lu.factor(&self.ws.mat, n);
        self.jac_ok = ok;
        self.jac_h = h;
        ok
    }

    /// Trial kinematics from the current acceleration guess; the increment of the coordinates
    /// is kept in `delta` (after an accepted step, that step's).
    fn trial(&mut self, st: &State, a: &[f64], h: f64, out: &mut State) {
        let al = self.alpha;
        let nv = self.sys.layout.n_vel;
        let mut delta = std::mem::take(&mut self.delta);
        delta.resize(nv, 0.0);
        for i in 0..nv {
            let at = ((1.0 - al.af) * a[i] + al.af * st.acc[i] - al.am * st.acc_alpha[i]) / (1.0 - al.am);
            out.acc_alpha[i] = at;
            delta[i] = h * st.vel[i] + h * h * (0.5 - al.beta) * st.acc_alpha[i] + h * h * al.beta * at;
            out.vel[i] = st.vel[i] + h * (1.0 - al.gamma) * st.acc_alpha[i] + h * al.gamma * at;
            out.acc[i] = a[i];
        }
        out.pos = st.pos.clone();
        out.pos.retract(&self.sys.layout, &delta);
        self.delta = delta;
        out.t = st.t + h;
    }

    /// Names what made the residual non-finite: the trial state itself (a body coordinate),
    /// a force element's output, or the body's own inertia/elastic terms.
    fn non_finite_source(&self, trial: &State) -> StepError {
        if let Err(e) = check_finite(self.sys, trial) {
            return e;
        }
        let t = trial.t;
        for (e, out) in self.ws.work.el_out.iter().enumerate() {
            let bad = out.forces.iter().chain(&out.torques).any(|v| !v.iter().all(|x| x.is_finite()));
            if bad {
                return StepError::NonFiniteForce { t, what: "force", source_name: format!("force element '{}'", self.sys.model.elements[e].name()) };
            }
            if !out.state_rates.iter().all(|x| x.is_finite()) {
                return StepError::NonFiniteForce { t, what: "state rate", source_name: format!("force element '{}'", self.sys.model.elements[e].name()) };
            }
        }
        let l = &self.sys.layout;
        for (b, body) in self.sys.model.bodies.iter().enumerate() {
            let vo = l.body_vel[b];
            if !self.ws.eval.r[vo..vo + 6 + l.body_n[b]].iter().all(|x| x.is_finite()) {
                return StepError::NonFiniteForce { t, what: "residual", source_name: format!("body '{}' (inertia, gravity or elastic forces)", body.name) };
            }
        }
        StepError::NonFiniteForce { t, what: "constraint residual", source_name: "the joints (check driver tables)".into() }
    }

    /// One step from `st` with size h; on success `st` holds the new state.
    pub fn step(&mut self, st: &mut State, h: f64, estimate_error: bool) -> Result<StepReport, StepError> {
        let (nv, ny) = (self.sys.layout.n_vel, self.sys.layout.n_y);
        let bp = self.alpha.beta_p() * h * h;
        // a step shortened to land on an output time differs from the last by round-off of
        // t (a few ulps of t, 1.8e-15 s at t = 8 s): not a new step size (regression: with a
        // 1e-12 h test every step of a 1 ms run rebuilt its matrix from t = 8 s on, 8x the
        // cost per simulated second of the EBZ75 and the surface miner)
        if (self.jac_h - h).abs() > STEP_CHANGE * h {
            self.jac_ok = false;
        }
        let mut trial = st.clone();
        let mut a = st.acc.clone();
        trial.lambda = st.lambda.clone();
        trial.y = st.y.clone();
        // y_n rates
        let ydot_n = if ny > 0 {
            eval_into(self.sys, st, What { mass: false, jacobian: false, ..Default::default() }, &mut self.ws);
            self.ws.eval.ydot.clone()
        } else {
            vec![]
        };
        // matrices built in this step, and iterations since the last one
        let mut builds = 0usize;
        let mut since_build = 0usize;
        // the fraction of the Newton update taken: 1, or 0.5 once the iteration cycles (below)
        let mut relax = 1.0;
        let mut last_inc = f64::INFINITY;
        let mut iters = 0;
        loop {
            iters += 1;
            self.trial(st, &a, h, &mut trial);
            if !self.jac_ok {
                if !self.build_matrix(&trial, h) {
                    return Err(StepError::Singular { t: st.t + h });
                }
                since_build = 0;
                builds += 1;
            }
            eval_into(self.sys, &trial, What { mass: false, jacobian: false, ..Default::default() }, &mut self.ws);
            if !self.ws.eval.r.iter().chain(&self.ws.eval.phi).chain(&self.ws.eval.ydot).all(|v| v.is_finite()) {
                return Err(self.non_finite_source(&trial));
            }
            let phi_max = self.newton_rhs(st, &trial, &ydot_n, h, bp);
            let mut tmp = std::mem::take(&mut self.ws.tmp);
            self.ws.lu.solve(&mut self.ws.rhs, &mut tmp);
            self.ws.tmp = tmp;
            if relax != 1.0 {
                self.ws.rhs.iter_mut().for_each(|v| *v *= relax);
            }
            let (dpos, dy) = self.apply_update(&mut a, &mut trial, bp);
            self.ws.stats.newton_iterations += 1;
            let scale: f64 = (0..nv).fold(0.0f64, |m, i| m.max((h * trial.vel[i]).abs())) + 1e-6;
            let inc = dpos / scale;
            // round-off floor of position updates: a few ulps of the coordinates
            let xmax = trial.pos.0.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let at_floor = dpos <= 8.0 * f64::EPSILON * xmax;
            // stagnation at the round-off of a very stiff residual (k x eps): increments that no
            // longer shrink and are far below any physical length (regression: a 1e12 N/m
            // spring stalled at 3e-14 m and the step was halved for nothing)
            let stalled = iters >= 3 && inc >= 0.5 * last_inc && dpos <= 1e-11 * xmax;
            let converged = (inc <= self.newton_tol || at_floor || stalled) && dy <= self.newton_tol && phi_max <= self.phi_tol.max(1e-3 * scale * self.newton_tol);
            if self.profile {
                let line = format!("inc {inc:.3e} (dpos {dpos:.3e}{}, scale {scale:.3e}), dy {dy:.3e}{}, |phi| {phi_max:.3e}, rebuilt {}, relax {relax}", self.largest_move(), self.largest_state_move(), builds > 0);
                flexcut_trace::trace!("newton t {:.6} h {h:.3e} it {iters}: {line}", st.t);
            }
            if converged {
                break;
            }
            let rebuilt = builds > 0;
            // a slow or diverging iteration with a matrix from an earlier step: rebuild
            let slow = iters >= 3 && inc > 0.5 * last_inc;
            // with a matrix built in this step, rebuild again when the iterate has moved on since:
            // a matrix from before a roller left or touched the ground makes the iteration
            // converge linearly or diverge slowly
            since_build += 1;
            let stale = rebuilt && slow && since_build >= 3 && builds < MAX_BUILDS_PER_STEP;
            // still slow with fresh matrices: the iterate cycles across a kink of the residual
            // (a roller at lift-off, a pick at the rock face); half updates break the cycle
            // (regression, tests/surface_miner.rs: at 20 mm/s a lightly loaded roller of the
            // flexible track frames flipped its friction state from one iteration to the next,
            // 33 halved steps up to t = 2 s with one rebuild per step, 1 now)
            if slow && rebuilt && since_build >= 3 && builds >= 2 {
                relax = 0.5;
            }
            if ((slow || iters > self.max_newton / 2) && !rebuilt) || stale {
                self.jac_ok = false;
                continue;
            }
            // a diverging iteration on a fresh matrix: stop before the iterate leaves the finite
            // numbers and is reported as the model's fault (regression: the surface miner at
            // 20 mm/s reached positions of 1e114 m in 19 iterations at t = 1.978 s and ended with
            // "non-finite force ... engine_mounts" instead of halving the step)
            let diverging = !inc.is_finite() || (rebuilt && iters >= 4 && inc > 1e3 && inc > last_inc);
            if iters >= self.max_newton || diverging {
                self.jac_ok = false;
                return Err(StepError::NoConvergence { t: st.t + h, h, iterations: iters, residual: inc });
            }
            last_inc = inc;
        }
        self.trial(st, &a, h, &mut trial);
        // final constraint violation for the statistics; this evaluation at the accepted state
        // also leaves its marker kinematics and element forces in the workspace for
        // `System::commit`. The bodies' own terms (the O(n^2) modal sums, a fifth of a step's
        // work at 100 modes) are not redone: those of the last iterate, one converged update
        // away (below newton_tol of the step's motion), serve the energy balance
        eval_into(self.sys, &trial, What { mass: false, jacobian: false, body_terms: false, ..Default::default() }, &mut self.ws);
        let phi_max = self.ws.eval.phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.ws.stats.max_constraint_violation = self.ws.stats.max_constraint_violation.max(phi_max);
        let err = if estimate_error { self.local_error(st, &trial, h) } else { 0.0 };
        check_finite(self.sys, &trial)?;
        *st = trial;
        Ok(StepReport { iterations: iters, error: err })
    }

    /// The Newton right-hand side -(r, phi / beta' h^2, trapezoidal residual of y) at the
    /// evaluated trial state into `ws.rhs`; returns max |phi|.
    fn newton_rhs(&mut self, st: &State, trial: &State, ydot_n: &[f64], h: f64, bp: f64) -> f64 {
        let ev = &self.ws.eval;
        let rhs = &mut self.ws.rhs;
        rhs.clear();
        rhs.extend(ev.r.iter().map(|x| -x));
        rhs.extend(ev.phi.iter().map(|x| -x / bp));
        for i in 0..self.sys.layout.n_y {
            rhs.push(-(trial.y[i] - st.y[i] - 0.5 * h * (ydot_n[i] + ev.ydot[i])));
        }
        ev.phi.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// Adds the solved update `ws.rhs` to the accelerations, multipliers and element states;
    /// returns the largest position change beta' h^2 |da| [m or rad] and the largest relative
    /// state change.
    fn apply_update(&self, a: &mut [f64], trial: &mut State, bp: f64) -> (f64, f64) {
        let l = &self.sys.layout;
        let (nv, nc, ny) = (l.n_vel, l.n_con, l.n_y);
        let dx = &self.ws.rhs;
        let mut dpos: f64 = 0.0;
        for i in 0..nv {
            a[i] += dx[i];
            dpos = dpos.max((bp * dx[i]).abs());
        }
        for c in 0..nc {
            trial.lambda[c] += dx[nv + c];
        }
        let mut dy: f64 = 0.0;
        for i in 0..ny {
            trial.y[i] += dx[nv + nc + i];
            dy = dy.max(dx[nv + nc + i].abs() / (1.0 + trial.y[i].abs()));
        }
        (dpos, dy)
    }

    /// Profiling: the coordinate the last update moved most, which body keeps the iteration
    /// from converging (" at 'arm' dof 7").
    fn largest_move(&self) -> String {
        let l = &self.sys.layout;
        let im = (0..l.n_vel).max_by(|&i, &j| self.ws.rhs[i].abs().total_cmp(&self.ws.rhs[j].abs())).unwrap_or(0);
        let bi = l.body_of_vel(im).unwrap_or(0);
        format!(" at '{}' dof {}", self.sys.model.bodies[bi].name, im - l.body_vel[bi])
    }

    /// Profiling: the element state the last update moved most (empty without states).
    fn largest_state_move(&self) -> String {
        let l = &self.sys.layout;
        let off = l.n_vel + l.n_con;
        let iy = (0..l.n_y).max_by(|&i, &j| self.ws.rhs[off + i].abs().total_cmp(&self.ws.rhs[off + j].abs()));
        iy.and_then(|iy| (0..l.el_state.len()).find(|&e| l.el_state[e].0 <= iy && iy < l.el_state[e].0 + l.el_state[e].1).map(|e| format!(" at '{}' state {}", self.sys.model.elements[e].name(), iy - l.el_state[e].0))).unwrap_or_default()
    }

    /// The local error estimate (Géradin & Cardona 2001, 11.2), e = h^2 (beta - 1/6)
    /// (at_{n+1} - at_n), as the largest ratio to atol + rtol |h v| over the coordinates.
    fn local_error(&self, st: &State, trial: &State, h: f64) -> f64 {
        let s = &self.sys.model.solver;
        let c = (self.alpha.beta - 1.0 / 6.0).abs().max(1.0 / 24.0);
        let mut err = 0.0f64;
        for i in 0..self.sys.layout.n_vel {
            let e = h * h * c * (trial.acc_alpha[i] - st.acc_alpha[i]);
            let w = s.atol + s.rtol * (h * trial.vel[i]).abs();
            err = err.max(e.abs() / w);
        }
        err
    }
}

/// Relative change of the step size that rebuilds the iteration matrix [-]: the matrix holds
/// beta' h^2 K + gamma' h C, so 1e-6 changes it by 2e-6, far below what slows Newton.
const STEP_CHANGE: f64 = 1e-6;

/// Matrices built per step at most: the first, and two more if the iteration stalls.
const MAX_BUILDS_PER_STEP: usize = 3;

fn check_finite(sys: &System<'_>, st: &State) -> Result<(), StepError> {
    let l = &sys.layout;
    for (b, body) in sys.model.bodies.iter().enumerate() {
        let (po, vo, n) = (l.body_pos[b], l.body_vel[b], l.body_n[b]);
        let names = ["x", "y", "z", "qw", "qx", "qy", "qz"];
        for k in 0..7 + n {
            if !st.pos.0[po + k].is_finite() {
                let c = if k < 7 { names[k].to_string() } else { format!("q{}", k - 6) };
                return Err(StepError::NonFinite { t: st.t, body: body.name.clone(), coordinate: c });
            }
        }
        let vn = ["vx", "vy", "vz", "wx", "wy", "wz"];
        for k in 0..6 + n {
            if !st.vel[vo + k].is_finite() {
                let c = if k < 6 { vn[k].to_string() } else { format!("dq{}", k - 5) };
                return Err(StepError::NonFinite { t: st.t, body: body.name.clone(), coordinate: c });
            }
        }
    }
    Ok(())
}

/// Runs from `st` to `t_end`, calling `record` at every output time (and at the start).
/// Fixed steps unless the model asks for adaptive stepping; a failed step is retried with
/// half the size (reported in the statistics).
pub fn run(integ: &mut Integrator<'_, '_>, st: &mut State, t_end: f64, h0: f64, output: Option<f64>, record: &mut dyn FnMut(&State, &mut Workspace)) -> Result<(), StepError> {
    struct Sampler<'a>(&'a mut dyn FnMut(&State, &mut Workspace));
    impl Observer for Sampler<'_> {
        fn sample(&mut self, st: &State, ws: &mut Workspace) {
            (self.0)(st, ws)
        }
    }
    run_planned(integ, st, t_end, h0, output, &Plan::default(), &mut Sampler(record))
}

/// What a run reports as it goes: every output sample, and its checkpoints.
pub trait Observer {
    /// An output sample at `st` (the start's too, unless the run resumes).
    fn sample(&mut self, st: &State, ws: &mut Workspace);
    /// A checkpoint taken at the sample just reported (`Plan::checkpoint_every`), or why it
    /// could not be taken.
    fn checkpoint(&mut self, _ck: Result<Checkpoint, CheckpointError>) {}
}

/// Checkpoints and resumption of a run.
#[derive(Debug, Clone, Default)]
pub struct Plan {
    /// take a checkpoint at the first output sample at or after every multiple of this
    /// interval of simulated time [s] (None: none)
    pub checkpoint_every: Option<f64>,
    /// continue a run from a checkpoint's cursor (`checkpoint::restore`): `st` is its state
    /// and its start sample is not reported again
    pub resume: Option<Cursor>,
}

/// `run` with checkpoints and resumption (`Plan`), reporting to `obs`.
pub fn run_planned(integ: &mut Integrator<'_, '_>, st: &mut State, t_end: f64, h0: f64, output: Option<f64>, plan: &Plan, obs: &mut dyn Observer) -> Result<(), StepError> {
    let t0 = Instant::now();
    let settings = integ.sys.model.solver.clone();
    let adaptive = settings.adaptive;
    if !integ.ws.energy.started() {
        // the start's kinetic energy needs the mass matrix there
        eval_into(integ.sys, st, What { mass: true, jacobian: false, ..Default::default() }, &mut integ.ws);
        let ws = &mut integ.ws;
        ws.energy.start(integ.sys, st, &ws.eval, &ws.work);
    }
    // output times t0 + k dt, counted rather than summed, so that they do not drift
    let (mut h, t_first, mut n_out, mut timeline) = match &plan.resume {
        Some(c) => (c.h, c.t_first, c.n_out, Timeline::resume(c, t_end)),
        None => {
            obs.sample(st, &mut integ.ws);
            (h0, st.t, 1u64, Timeline::new(st.t, t_end, &integ.ws.stats))
        }
    };
    let mut next_out = output.map(|dt| t_first + n_out as f64 * dt);
    let eps_t = 1e-12 * t_end.abs().max(1.0);
    let every = plan.checkpoint_every.filter(|e| e.is_finite() && *e > 0.0);
    // checkpoint times t_first + k every, counted like the output times
    let mut n_ck = every.map(|e| next_checkpoint(st.t, t_first, e)).unwrap_or(0);
    let histories = integ.ws.work.histories.iter().any(Option::is_some);
    let mut last_ck = st.t;
    let mut outcome = Ok(());
    while st.t < t_end - eps_t {
        timeline.at(st.t, &mut integ.ws.stats);
        if integ.interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
            outcome = Err(StepError::Interrupted { t: st.t });
            break;
        }
        // the last step is shortened only when it is shorter by more than round-off of t: a run
        // ending at T then takes the steps a longer run takes up to T (regression: the end
        // step of a 0.5 s run was 1e-3 s less a few ulps, and its last sample differed in the
        // tenth digit from the same sample of a 1 s run, so a resume from it did too)
        let rest = t_end - st.t;
        let mut hs = (if rest < h - eps_t { rest } else { h }).min(settings.max_step);
        if let Some(to) = next_out {
            if st.t + hs > to - eps_t {
                hs = to - st.t;
            }
        }
        let backup = st.clone();
        match integ.step(st, hs, adaptive) {
            Ok(rep) => {
                if adaptive && rep.error > 1.0 {
                    *st = backup;
                    integ.ws.stats.rejected_steps += 1;
                    h = hs * (0.9 * rep.error.powf(-1.0 / 3.0)).clamp(0.2, 0.9);
                    if h < settings.min_step {
                        return Err(StepError::StepTooSmall { t: st.t, h, min: settings.min_step });
                    }
                    continue;
                }
                integ.ws.stats.steps += 1;
                // the step's last evaluation was at this state (see `Integrator::step`)
                let ws = &mut integ.ws;
                ws.energy.step(integ.sys, &integ.delta, st, &ws.eval, &ws.work);
                if histories {
                    integ.sys.commit(st.t, &st.y, &mut integ.ws.work);
                }
                integ.ws.stats.min_step = integ.ws.stats.min_step.min(hs);
                integ.ws.stats.max_step = integ.ws.stats.max_step.max(hs);
                if adaptive {
                    let fac = if rep.error > 0.0 { (0.9 * rep.error.powf(-1.0 / 3.0)).clamp(0.2, 2.0) } else { 2.0 };
                    h = (hs * fac).min(settings.max_step);
                } else if h < h0 * (1.0 - 1e-9) {
                    // a halved fixed step grows back after each success (regression: it stayed
                    // halved for the rest of the run, 8x the steps on the default machine)
                    h = (2.0 * h).min(h0);
                }
                let sampled = match (next_out, output) {
                    (Some(to), Some(dt)) => {
                        let on = (st.t - to).abs() <= eps_t;
                        if on {
                            st.t = to;
                            obs.sample(st, &mut integ.ws);
                            n_out += 1;
                            next_out = Some(t_first + n_out as f64 * dt);
                        }
                        on
                    }
                    _ => {
                        obs.sample(st, &mut integ.ws);
                        n_out += 1;
                        true
                    }
                };
                if let Some(e) = every.filter(|&e| sampled && st.t >= t_first + n_ck as f64 * e - eps_t) {
                    obs.checkpoint(checkpoint::capture(integ, st, timeline.cursor(h, t_first, n_out)));
                    last_ck = st.t;
                    // the resumed run starts with a fresh iteration matrix: so does this one, so
                    // that both take the same Newton iterates from here on
                    integ.jac_ok = false;
                    n_ck = next_checkpoint(st.t, t_first, e);
                }
            }
            Err(StepError::NoConvergence { .. }) | Err(StepError::Singular { .. }) if hs > settings.min_step => {
                *st = backup;
                integ.ws.stats.rejected_steps += 1;
                let msg = format!("t = {:.6} s: Newton failed with h = {hs:.3e} s, step halved", st.t);
                integ.ws.stats.warn(msg);
                h = 0.5 * hs;
            }
            Err(e) => return Err(e),
        }
    }
    timeline.close(st.t, &mut integ.ws.stats);
    if let Some(w) = integ.ws.energy.warning() {
        integ.ws.stats.warn(w);
    }
    integ.ws.stats.wall_seconds += t0.elapsed().as_secs_f64();
    // a finished run ends with a checkpoint of its last state, so that it can be continued to
    // a longer duration (not after a stop: the uninterrupted run would not have rebuilt its
    // matrix there, and the resumed one would then differ from it by the Newton tolerance)
    if every.is_some() && outcome.is_ok() && st.t > last_ck {
        obs.checkpoint(checkpoint::capture(integ, st, timeline.cursor(h, t_first, n_out)));
    }
    outcome
}

/// Index of the first checkpoint time t_first + k every after `t` [-].
fn next_checkpoint(t: f64, t_first: f64, every: f64) -> u64 {
    ((t - t_first) / every + 1e-9).floor() as u64 + 1
}

/// Cuts a run into about 50 stretches of simulated time (at least 1 s each, or a tenth of a
/// shorter run) and books each one's work into `Stats::timeline`.
struct Timeline {
    width: f64,
    next: f64,
    start: Instant,
    last: Interval,
}

impl Timeline {
    /// The stretch width of a run from `t0` to `t_end` [s].
    fn width(t0: f64, t_end: f64) -> f64 {
        let span = (t_end - t0).max(0.0);
        (span / 50.0).max((span / 10.0).min(1.0)).max(f64::MIN_POSITIVE)
    }

    fn new(t0: f64, t_end: f64, stats: &Stats) -> Self {
        let width = Self::width(t0, t_end);
        Self { width, next: t0 + width, start: Instant::now(), last: Self::totals(stats, 0.0) }
    }

    /// The timeline of a resumed run: the stretches of the run it continues.
    fn resume(c: &Cursor, t_end: f64) -> Self {
        let width = Self::width(c.t_first, t_end);
        // the wall time of the interrupted run's open stretch is lost with its process
        let mut last = c.timeline_last.clone();
        last.wall_s = 0.0;
        Self { width, next: c.timeline_next, start: Instant::now(), last }
    }

    /// Where the run is, for a checkpoint: step size `h`, start time and output count.
    fn cursor(&self, h: f64, t_first: f64, n_out: u64) -> Cursor {
        Cursor { h, t_first, n_out, timeline_next: self.next, timeline_last: self.last.clone() }
    }

    fn totals(s: &Stats, wall: f64) -> Interval {
        Interval { t_end_s: 0.0, steps: s.steps, rejected_steps: s.rejected_steps, newton_iterations: s.newton_iterations, factorizations: s.factorizations, wall_s: wall }
    }

    /// Books the stretch that ended if t reached its end.
    fn at(&mut self, t: f64, stats: &mut Stats) {
        if t >= self.next - 1e-9 * self.width {
            self.book(t, stats);
            while self.next <= t + 1e-9 * self.width {
                self.next += self.width;
            }
        }
    }

    fn close(&mut self, t: f64, stats: &mut Stats) {
        if stats.steps > self.last.steps || stats.rejected_steps > self.last.rejected_steps {
            self.book(t, stats);
        }
    }

    fn book(&mut self, t: f64, stats: &mut Stats) {
        let now = Self::totals(stats, self.start.elapsed().as_secs_f64());
        stats.timeline.push(Interval {
            t_end_s: t,
            steps: now.steps - self.last.steps,
            rejected_steps: now.rejected_steps - self.last.rejected_steps,
            newton_iterations: now.newton_iterations - self.last.newton_iterations,
            factorizations: now.factorizations - self.last.factorizations,
            wall_s: now.wall_s - self.last.wall_s,
        });
        self.last = now;
    }
}

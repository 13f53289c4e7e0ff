//! The state of a simulation and the shared numerical workspace.

use crate::dense::Lu;
use crate::system::{Eval, Positions, System, What, Work};

/// Everything that changes during a run.
#[derive(Debug, Clone)]
pub struct State {
    /// t [s]
    pub t: f64,
    /// positions (x world, unit quaternion, modal coordinates per body)
    pub pos: Positions,
    /// velocities (v world, omega body, q_dot)
    pub vel: Vec<f64>,
    /// accelerations
    pub acc: Vec<f64>,
    /// generalized-alpha pseudo-accelerations
    pub acc_alpha: Vec<f64>,
    /// Lagrange multipliers (constraint forces)
    pub lambda: Vec<f64>,
    /// first-order states of force elements
    pub y: Vec<f64>,
}

impl State {
    /// The model's initial poses at rest, element states at their initial values.
    pub fn initial(sys: &System<'_>) -> Self {
        let l = &sys.layout;
        let mut y = Vec::with_capacity(l.n_y);
        for e in &sys.model.elements {
            y.extend(e.initial_states());
        }
        Self { t: 0.0, pos: Positions::initial(sys.model, l), vel: vec![0.0; l.n_vel], acc: vec![0.0; l.n_vel], acc_alpha: vec![0.0; l.n_vel], lambda: vec![0.0; l.n_con], y }
    }
}

/// Solver statistics of a run.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// accepted steps
    pub steps: usize,
    /// steps rejected by the error estimate
    pub rejected_steps: usize,
    /// Newton iterations of all steps
    pub newton_iterations: usize,
    /// factorisations of the iteration matrix
    pub factorizations: usize,
    /// builds of the iteration matrix (tangents: analytic for the bodies' own terms, finite
    /// differences for the rest)
    pub jacobian_evaluations: usize,
    /// wall-clock time spent building and factorising iteration matrices [s] (the rest of a
    /// step's time is its Newton iterations)
    #[serde(default)]
    pub matrix_seconds: f64,
    /// residual evaluations
    pub residual_evaluations: usize,
    /// smallest step taken [s]
    pub min_step: f64,
    /// largest step taken [s]
    pub max_step: f64,
    /// wall-clock time of the integration [s]
    pub wall_seconds: f64,
    /// largest |Phi| after a converged step [m or rad]
    pub max_constraint_violation: f64,
    /// the first `MAX_WARNINGS` warnings
    pub warnings: Vec<String>,
    /// warnings left out of `warnings` once it was full (a list that was cut says so)
    pub warnings_dropped: usize,
    /// the work per stretch of simulated time (`integrate::run`): whether a long run gets
    /// dearer as it goes
    pub timeline: Vec<Interval>,
}

/// Work done over one stretch of simulated time, ending at `t_end_s`.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Interval {
    /// end of the stretch [s] (simulated)
    pub t_end_s: f64,
    /// accepted steps in it
    pub steps: usize,
    /// rejected steps in it
    pub rejected_steps: usize,
    /// Newton iterations in it
    pub newton_iterations: usize,
    /// factorisations in it
    pub factorizations: usize,
    /// wall-clock time spent on it [s]
    pub wall_s: f64,
}

/// Most warnings kept in `Stats::warnings` [-]: enough to see where trouble starts; the rest are
/// counted in `warnings_dropped`.
pub const MAX_WARNINGS: usize = 50;

impl Stats {
    /// Keeps `msg` while fewer than `MAX_WARNINGS` are kept, else counts it as dropped.
    pub fn warn(&mut self, msg: String) {
        if self.warnings.len() < MAX_WARNINGS {
            self.warnings.push(msg);
        } else {
            self.warnings_dropped += 1;
        }
    }
}

/// Scratch shared by integration, statics and linearisation.
pub struct Workspace {
    /// evaluation scratch and the element histories
    pub work: Work,
    pub(crate) eval: Eval,
    pub(crate) eval2: Eval,
    pub(crate) lu: Lu,
    pub(crate) mat: Vec<f64>,
    pub(crate) rhs: Vec<f64>,
    pub(crate) tmp: Vec<f64>,
    /// the solver statistics of the run
    pub stats: Stats,
    /// constraint rows found linearly dependent on earlier rows (redundant constraints, e.g.
    /// the out-of-plane rows of a planar four-bar of revolute joints); empty until detected.
    /// Their Jacobian rows and residuals are zeroed and their multipliers held at 0.
    pub redundant: Vec<bool>,
    /// the run's energy balance (`energy.rs`), kept by `integrate::run`
    pub energy: crate::energy::Energy,
}

impl Workspace {
    /// Scratch sized for `sys`.
    pub fn new(sys: &System<'_>) -> Self {
        Self {
            work: sys.work(),
            eval: Eval::new(&sys.layout),
            eval2: Eval::new(&sys.layout),
            lu: Lu::default(),
            mat: Vec::new(),
            rhs: Vec::new(),
            tmp: Vec::new(),
            stats: Stats { min_step: f64::INFINITY, ..Default::default() },
            redundant: Vec::new(),
            energy: Default::default(),
        }
    }

    /// Whether constraint row `c` is redundant (removed).
    pub fn is_redundant(&self, c: usize) -> bool {
        self.redundant.get(c).copied().unwrap_or(false)
    }
}

/// Finds the redundant constraint rows of G (n_con x n_vel, row-major) by Gram–Schmidt in
/// row order (twice, for orthogonality): a row whose component orthogonal to the earlier
/// kept rows is below `1e-8` of its own norm is redundant. Row order is joint order, so
/// tree joints are kept and loop-closing joints lose their dependent rows, as in Adams's
/// redundant-constraint analysis. Driver rows are never dependent on a consistent model.
pub fn redundant_rows(g: &[f64], nc: usize, nv: usize) -> Vec<bool> {
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut out = vec![false; nc];
    for c in 0..nc {
        let row = &g[c * nv..(c + 1) * nv];
        let n0 = row.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n0 == 0.0 {
            out[c] = true;
            continue;
        }
        let mut v: Vec<f64> = row.to_vec();
        for _ in 0..2 {
            for b in &basis {
                let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
                v.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
            }
        }
        let n1 = v.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n1 < 1e-8 * n0 {
            out[c] = true;
        } else {
            v.iter_mut().for_each(|x| *x /= n1);
            basis.push(v);
        }
    }
    out
}

/// Detects the redundant constraints at the current configuration (after assembly) and
/// records which joints lost rows as warnings.
pub fn detect_redundant(sys: &System<'_>, st: &State, ws: &mut Workspace) {
    let l = &sys.layout;
    ws.redundant.clear();
    sys.eval(st.t, &st.pos, &st.vel, &st.acc, &st.lambda, &st.y, What { mass: false, jacobian: true, ..Default::default() }, &mut ws.work, &mut ws.eval);
    let red = redundant_rows(&ws.eval.g, l.n_con, l.n_vel);
    for (j, &(r0, c, _)) in l.joint_rows.iter().enumerate() {
        let n = (r0..r0 + c).filter(|&r| red[r]).count();
        if n > 0 {
            ws.stats.warn(format!("joint '{}': {n} of its {c} constraint equations are redundant and were removed; the reactions in those directions are carried by other joints (statically indeterminate, as in Adams)", sys.model.joints[j].name));
        }
    }
    ws.redundant = red;
}

/// Evaluates into `ws.eval`.
pub fn eval_into(sys: &System<'_>, st: &State, what: What, ws: &mut Workspace) {
    sys.eval(st.t, &st.pos, &st.vel, &st.acc, &st.lambda, &st.y, what, &mut ws.work, &mut ws.eval);
    ws.stats.residual_evaluations += 1;
    mask_redundant(&ws.redundant, sys.layout.n_vel, &mut ws.eval);
}

pub(crate) fn mask_redundant(red: &[bool], nv: usize, ev: &mut crate::system::Eval) {
    for (c, _) in red.iter().enumerate().filter(|(_, r)| **r) {
        ev.phi[c] = 0.0;
        ev.g[c * nv..(c + 1) * nv].iter_mut().for_each(|v| *v = 0.0);
    }
}

pub use crate::tangent::{fd_step, tangents};

/// The drawings of every element at `st` (one scene per element, for recordings): evaluates
/// the system once so each element draws with the forces it applies at this state.
pub fn element_scenes(sys: &System<'_>, st: &State, ws: &mut Workspace, scenes: &mut Vec<flexcut_model::Scene>) {
    eval_into(sys, st, What { mass: false, jacobian: false, ..Default::default() }, ws);
    let n = sys.model.elements.len();
    scenes.resize_with(n, Default::default);
    let w = &mut ws.work;
    for (ei, el) in sys.model.elements.iter().enumerate() {
        scenes[ei].clear();
        crate::system::gather_marker_states(el.markers(), &w.markers, &mut w.ms);
        let (yo, yn) = sys.layout.el_state[ei];
        let ctx = flexcut_model::ElementContext { t: st.t, markers: &w.ms, states: &st.y[yo..yo + yn], statics: false, history: w.histories[ei].as_deref() };
        el.draw(&ctx, &w.el_out[ei], &mut scenes[ei]);
    }
}

#[cfg(test)]
mod warning_tests {
    /// summary.json kept at most 50 warnings against 1 028 rejections without saying the list
    /// was cut.
    #[test]
    fn a_cut_warning_list_counts_what_it_dropped() {
        let mut s = super::Stats::default();
        for i in 0..60 {
            s.warn(format!("w{i}"));
        }
        assert_eq!(s.warnings.len(), super::MAX_WARNINGS);
        assert_eq!(s.warnings_dropped, 60 - super::MAX_WARNINGS);
        assert_eq!(s.warnings[0], "w0");
    }
}

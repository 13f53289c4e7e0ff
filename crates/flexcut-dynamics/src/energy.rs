//! Energy balance of a run: where the machine's energy comes from and where it goes.
//!
//! Along an exact solution of M a + g_quad = f - G^T lambda the kinetic energy
//! T = 1/2 v^T M v changes by the power of the applied and constraint forces,
//! dT/dt = v^T (f - G^T lambda) (g_quad carries the 1/2 v^T dM/dt v of the floating frame,
//! Shabana, Dynamics of Multibody Systems, 3rd ed., 2005, ch. 5). Split by source:
//!
//!   T + U - (T + U)(0) = W_gravity + W_damping + sum_e W_e + sum_j W_j + W_supports + E_num
//!
//! with U = 1/2 q^T K q the strain energy of the flexible bodies, W_damping = -int q_dot^T D
//! q_dot dt their modal damping, W_e = int sum_markers (F . v + tau . omega) dt the work of force
//! element e on the machine (negative: the element takes energy, e.g. picks cutting rock or a
//! damper), W_j = -int lambda_j^T G_j v dt the work of joint j (a driver's input; an ideal joint
//! without a driver does none) and E_num the energy the integrator itself adds (> 0) or removes
//! (< 0). Each step adds to a work W = 1/2 (f_n + f_{n+1}) . Delta with f the source's
//! generalized force and Delta the step's increment of the coordinates (the increment the
//! integrator retracts with), which is exact for a linear spring and for gravity, so E_num is
//! the integrator's own energy error; generalized-alpha with rho_inf < 1 removes energy from
//! modes with omega h >> 1 by design (Chung & Hulbert 1993), so a small negative E_num is
//! expected and a growing positive one is a numerical fault, not physics.

use crate::state::State;
use crate::system::{Eval, System, Work, add_element_force};

/// Share of the throughput the integrator may add before a run warns [-]: the demo boom, the
/// EBZ75 and the surface miner add none (they lose 1e-6 ... 5e-5 of it to numerical damping).
pub(crate) const ADDED_MAX: f64 = 1e-3;

/// The energy accounts of a run [J], in channel order (`Energy::names`); saved in checkpoints.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Energy {
    started: bool,
    /// T + U at the start [J]
    e0: f64,
    /// generalized force of every work source at the last accepted step [N, N m]
    force: Vec<Vec<f64>>,
    /// work of every source since the start [J]
    work: Vec<f64>,
    /// sum of |work| of every source over every step [J]: the energy that passed through
    throughput: f64,
    /// kinetic energy per body and strain energy per flexible body at the last step [J]
    kinetic: Vec<f64>,
    strain: Vec<f64>,
    /// the sources, in `work` order
    sources: Vec<Source>,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
enum Source {
    Gravity,
    Damping(usize),
    Element(usize),
    Joint(usize),
    /// the joints without a driver, together (an ideal joint does no work)
    Joints,
    Supports,
    /// the stress stiffening of a flexible body's inertia loads (not conservative in general:
    /// it draws on the frame's motion)
    Stiffening(usize),
}

/// The run's energy figures for its summary [J].
#[derive(Debug, Clone, serde::Serialize)]
pub struct EnergySummary {
    /// kinetic + strain energy at the end [J]
    pub mechanical_j: f64,
    /// work per source over the run [J] (`gravity`, `<body>.damping`, the element names,
    /// `<joint>.driver`, `joints` for the ideal joints together, `supports`)
    pub work_j: Vec<(String, f64)>,
    /// energy added by the integrator (negative: removed) [J]
    pub numerical_j: f64,
    /// energy that passed through the machine (the sum of every source's |work| per step) [J]
    pub throughput_j: f64,
    /// numerical_j / throughput_j [-]
    pub numerical_share: f64,
}

impl Energy {
    fn sources(sys: &System<'_>) -> Vec<Source> {
        let m = sys.model;
        let mut s = vec![Source::Gravity];
        s.extend(m.bodies.iter().enumerate().filter(|(_, b)| b.flex().is_some()).map(|(b, _)| Source::Damping(b)));
        s.extend(m.bodies.iter().enumerate().filter(|(_, b)| b.flex().is_some_and(|f| !f.kg_inertia.is_empty())).map(|(b, _)| Source::Stiffening(b)));
        s.extend((0..m.elements.len()).map(Source::Element));
        s.extend(m.joints.iter().enumerate().filter(|(_, j)| j.driver.is_some()).map(|(j, _)| Source::Joint(j)));
        s.push(Source::Joints);
        if !m.supports.is_empty() {
            s.push(Source::Supports);
        }
        s
    }

    fn source_name(sys: &System<'_>, s: Source) -> String {
        let m = sys.model;
        match s {
            Source::Gravity => "gravity".into(),
            Source::Damping(b) => format!("{}.damping", m.bodies[b].name),
            Source::Element(e) => m.elements[e].name().to_string(),
            Source::Joint(j) => format!("{}.driver", m.joints[j].name),
            Source::Joints => "joints".into(),
            Source::Supports => "supports".into(),
            Source::Stiffening(b) => format!("{}.stiffening", m.bodies[b].name),
        }
    }

    /// Channel names, e.g. `energy.kinetic.arm [J]`, `energy.work.cut [J]`,
    /// `energy.total.numerical [J]` (the names are `energy.<account>.<item>`).
    pub fn names(sys: &System<'_>) -> Vec<String> {
        let m = sys.model;
        let mut n: Vec<String> = m.bodies.iter().map(|b| format!("energy.kinetic.{} [J]", b.name)).collect();
        n.extend(m.bodies.iter().filter(|b| b.flex().is_some()).map(|b| format!("energy.strain.{} [J]", b.name)));
        n.extend(Self::sources(sys).into_iter().map(|s| format!("energy.work.{} [J]", Self::source_name(sys, s))));
        n.push("energy.total.numerical [J]".into());
        n
    }

    /// Takes the state evaluated (with the mass matrix) in `eval`/`work` as the start.
    pub fn start(&mut self, sys: &System<'_>, st: &State, eval: &Eval, work: &Work) {
        self.sources = Self::sources(sys);
        self.force = self.forces(sys, st, eval, work);
        self.work = vec![0.0; self.sources.len()];
        self.throughput = 0.0;
        self.levels(sys, st, work);
        self.e0 = self.mechanical();
        self.started = true;
    }

    /// Whether the accounts were started (the first accepted state recorded).
    pub fn started(&self) -> bool {
        self.started
    }

    /// Whether these accounts (read back from a checkpoint) belong to `sys`: its sources, one
    /// generalized force per source of the model's size, finite numbers.
    pub fn fits(&self, sys: &System<'_>) -> Result<(), String> {
        let want = Self::sources(sys);
        let nv = sys.layout.n_vel;
        let n_flex = sys.model.bodies.iter().filter(|b| b.flex().is_some()).count();
        if !self.started {
            return Err("the energy accounts were never started".into());
        }
        if self.sources != want || self.work.len() != want.len() || self.force.len() != want.len() || self.force.iter().any(|f| f.len() != nv) {
            return Err(format!("the energy accounts hold {} sources, the model has {}", self.sources.len(), want.len()));
        }
        if self.kinetic.len() != sys.model.bodies.len() || self.strain.len() != n_flex {
            return Err(format!("the energy accounts hold {} kinetic and {} strain energies, the model has {} bodies, {n_flex} of them flexible", self.kinetic.len(), self.strain.len(), sys.model.bodies.len()));
        }
        let all = self.force.iter().flatten().chain(&self.work).chain(&self.kinetic).chain(&self.strain).chain([&self.e0, &self.throughput]);
        if !all.into_iter().all(|x| x.is_finite()) {
            return Err("the energy accounts hold non-finite numbers".into());
        }
        Ok(())
    }

    /// Adds a step with coordinate increment `delta` that ended at the state evaluated in
    /// `eval`/`work`.
    pub fn step(&mut self, sys: &System<'_>, delta: &[f64], st: &State, eval: &Eval, work: &Work) {
        let f = self.forces(sys, st, eval, work);
        for (k, fk) in f.iter().enumerate() {
            let w: f64 = fk.iter().zip(&self.force[k]).zip(delta).map(|((a, b), d)| 0.5 * (a + b) * d).sum();
            self.work[k] += w;
            self.throughput += w.abs();
        }
        self.force = f;
        self.levels(sys, st, work);
    }

    /// Kinetic plus strain energy at the last step [J].
    fn mechanical(&self) -> f64 {
        self.kinetic.iter().sum::<f64>() + self.strain.iter().sum::<f64>()
    }

    /// Energy added by the integrator since the start [J].
    pub fn numerical(&self) -> f64 {
        self.mechanical() - self.e0 - self.work.iter().sum::<f64>()
    }

    /// The values of `names`, in order.
    pub fn values(&self) -> Vec<f64> {
        let mut v = self.kinetic.clone();
        v.extend(&self.strain);
        v.extend(&self.work);
        v.push(self.numerical());
        v
    }

    /// A warning when the integrator added more than `ADDED_MAX` of the energy that passed
    /// through the machine: then the results carry energy no physics put there.
    pub fn warning(&self) -> Option<String> {
        let added = self.numerical();
        (self.throughput > 0.0 && added > ADDED_MAX * self.throughput).then(|| {
            format!(
                "the integrator added {added:.3e} J, {:.2} % of the {:.3e} J that passed through the machine (energy.total.numerical): a smaller step or a smaller rho_inf would show whether the results depend on it",
                100.0 * added / self.throughput,
                self.throughput
            )
        })
    }

    /// The balance for summary.json: work per source, stored energy, the integrator's share.
    pub fn summary(&self, sys: &System<'_>) -> EnergySummary {
        let numerical = self.numerical();
        EnergySummary {
            mechanical_j: self.mechanical(),
            work_j: self.sources.iter().zip(&self.work).map(|(s, w)| (Self::source_name(sys, *s), *w)).collect(),
            numerical_j: numerical,
            throughput_j: self.throughput,
            numerical_share: if self.throughput > 0.0 { numerical / self.throughput } else { 0.0 },
        }
    }

    /// Kinetic energy per body (its diagonal block of M at the evaluated state, which an
    /// evaluation without the assembled mass matrix has too) and strain energy per flexible
    /// body.
    fn levels(&mut self, sys: &System<'_>, st: &State, work: &Work) {
        let l = &sys.layout;
        let vel = &st.vel;
        self.kinetic.clear();
        self.strain.clear();
        let mut mv = Vec::new();
        for (b, body) in sys.model.bodies.iter().enumerate() {
            let r = l.body_block(b);
            mv.clear();
            mv.resize(r.len(), 0.0);
            sys.add_mass_times(b, work, &vel[r.clone()], &mut mv);
            let t: f64 = vel[r].iter().zip(&mv).map(|(v, m)| v * m).sum();
            self.kinetic.push(0.5 * t);
            if let Some(f) = body.flex() {
                let q = st.pos.q(l, b);
                let n = q.len();
                let u: f64 = (0..n).map(|i| q[i] * (0..n).map(|j| f.k_qq[i * n + j] * q[j]).sum::<f64>()).sum();
                self.strain.push(0.5 * u);
            }
        }
    }

    /// Generalized force of every source at the evaluated state [N, N m].
    fn forces(&self, sys: &System<'_>, st: &State, eval: &Eval, work: &Work) -> Vec<Vec<f64>> {
        let m = sys.model;
        let l = &sys.layout;
        let nv = l.n_vel;
        let vel = &st.vel;
        // -G_j^T lambda_j, the joint's force on the bodies
        let joint_force = |j: usize, f: &mut [f64]| {
            let (r0, count, _) = l.joint_rows[j];
            for c in r0..r0 + count {
                for (fi, g) in f.iter_mut().zip(&eval.g[c * nv..(c + 1) * nv]) {
                    *fi -= st.lambda[c] * g;
                }
            }
        };
        self.sources
            .iter()
            .map(|s| {
                let mut f = vec![0.0; nv];
                match *s {
                    Source::Gravity => f.copy_from_slice(&eval.f_gravity),
                    Source::Damping(b) => {
                        let fl = m.bodies[b].flex().expect("a damping source is a flexible body");
                        let (vo, n) = (l.body_vel[b], l.body_n[b]);
                        let qd = &vel[vo + 6..vo + 6 + n];
                        for i in 0..n {
                            f[vo + 6 + i] = -(0..n).map(|j| fl.d_qq[i * n + j] * qd[j]).sum::<f64>();
                        }
                    }
                    Source::Element(e) => add_element_force(m.elements[e].markers(), &work.el_out[e], &work.markers, l, &mut f),
                    Source::Joint(j) => joint_force(j, &mut f),
                    Source::Joints => (0..m.joints.len()).filter(|&j| m.joints[j].driver.is_none()).for_each(|j| joint_force(j, &mut f)),
                    Source::Supports => f.copy_from_slice(&eval.f_supports),
                    Source::Stiffening(b) => {
                        let rows = l.body_block(b);
                        f[rows.clone()].copy_from_slice(&eval.f_stiffening[rows]);
                    }
                }
                f
            })
            .collect()
    }
}

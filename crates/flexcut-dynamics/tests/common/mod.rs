//! What the engine's tests share: a model from text through the Spec API (no file) and a run
//! of it.

#![allow(dead_code)]

use flexcut_dynamics::{Integrator, Recorder, State, Stats, System, initial, run, statics};
use flexcut_model::{Model, Spec};

/// A model from its text, with the shipped element types.
pub fn load(text: &str) -> Model {
    flexcut_model::compile(&Spec::from_text(text, "m.urdf", "."), &flexcut_elements::registry()).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs from the assembled start (consistent velocities and accelerations) to `t_end` with
/// step `h`, sampling at `output` (None: every step).
pub fn simulate(m: &Model, t_end: f64, h: f64, output: Option<f64>) -> (Recorder, Stats) {
    run_recorded(m, t_end, h, output, false)
}

/// `simulate`, from the static equilibrium when `equilibrium`; the recorder holds the sensors'
/// channels and then the energy balance's.
pub fn run_recorded(m: &Model, t_end: f64, h: f64, output: Option<f64>, equilibrium: bool) -> (Recorder, Stats) {
    let sys = System::new(m);
    let mut integ = Integrator::new(&sys, m.solver.rho_inf);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut integ.ws).unwrap();
    if equilibrium {
        statics::equilibrium(&sys, &mut st, &mut integ.ws).unwrap_or_else(|e| panic!("{e}"));
    }
    initial::velocities(&sys, &mut st, &mut integ.ws).unwrap();
    initial::accelerations(&sys, &mut st, &mut integ.ws).unwrap();
    let mut rec = Recorder::with_energy(&sys);
    run(&mut integ, &mut st, t_end, h, output, &mut |s, ws| rec.sample(&sys, s, ws)).unwrap_or_else(|e| panic!("{e}"));
    (rec, integ.ws.stats.clone())
}

/// A recorded channel by its full name, e.g. "bob.z [m]".
pub fn channel<'a>(rec: &'a Recorder, name: &str) -> &'a [f64] {
    rec.channel(name).unwrap_or_else(|| panic!("no channel {name}: {:?}", rec.names))
}

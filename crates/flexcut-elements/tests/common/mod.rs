//! What the element tests share: models from text through the Spec API (no files), runs from
//! the assembled start or the static equilibrium, and channel look-ups.

#![allow(dead_code)]

use flexcut_dynamics::{Integrator, Recorder, State, Stats, System, initial, run, statics};
use flexcut_model::{Model, Spec};

/// A model from its text with the shipped element types, or the problems it has.
pub fn compile(text: &str) -> Result<Model, String> {
    flexcut_model::compile(&Spec::from_text(text, "m.urdf", "."), &flexcut_elements::registry()).map_err(|e| e.to_string())
}

/// A model from its text that must compile.
pub fn model(text: &str) -> Model {
    compile(text).unwrap_or_else(|e| panic!("{e}"))
}

/// Relative difference of a and b [-].
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A time simulation from the assembled start (and the static equilibrium when asked), with
/// consistent velocities and accelerations, sampled every step or at `output` intervals [s].
pub fn simulate(m: &Model, t_end: f64, h: f64, output: Option<f64>, equilibrium: bool) -> (Recorder, Stats) {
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

/// A recorded channel by its full name, e.g. "cyl.force [N]".
pub fn channel<'a>(rec: &'a Recorder, name: &str) -> &'a [f64] {
    rec.channel(name).unwrap_or_else(|| panic!("no channel {name}: {:?}", rec.names))
}

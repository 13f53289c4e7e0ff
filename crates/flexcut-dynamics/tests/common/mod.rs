//! What the engine's tests share: a model from text through the Spec API (no file) and a run
//! of it.

// helpers shared by this crate's test files: `pub` for them, not an API
#![allow(unreachable_pub)]
#![allow(dead_code)]

use flexcut_dynamics::{Recorder, Stats};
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
    flexcut_dynamics::simulate(m, t_end, h, output, equilibrium).unwrap_or_else(|e| panic!("{e}"))
}

/// A recorded channel by its full name, e.g. "bob.z [m]".
pub fn channel<'a>(rec: &'a Recorder, name: &str) -> &'a [f64] {
    rec.channel(name).unwrap_or_else(|| panic!("no channel {name}: {:?}", rec.names))
}

//! What the element tests share: models from text through the Spec API (no files), runs from
//! the assembled start or the static equilibrium, and channel look-ups.

// helpers shared by this crate's test files: `pub` for them, not an API
#![allow(unreachable_pub)]
#![allow(dead_code)]

use flexcut_dynamics::{Recorder, Stats};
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
    flexcut_dynamics::simulate(m, t_end, h, output, equilibrium).unwrap_or_else(|e| panic!("{e}"))
}

/// A recorded channel by its full name, e.g. "cyl.force [N]".
pub fn channel<'a>(rec: &'a Recorder, name: &str) -> &'a [f64] {
    rec.channel(name).unwrap_or_else(|| panic!("no channel {name}: {:?}", rec.names))
}

//! flexcut-elements: force elements plugged into the engine through
//! `flexcut_model::ForceElement`. [`register`] adds them to a registry under their XML names.

mod actuator;
mod bushing;
pub mod cylinder;
mod force;
mod load_history;
mod motor;
mod spring;
pub mod terrain;
pub mod track;

use flexcut_model::Registry;

/// All element types of this crate.
pub fn register(r: &mut Registry) {
    r.register("spring", spring::PARAMS, spring::build);
    r.register("bushing", bushing::PARAMS, bushing::build);
    r.register("force", force::PARAMS, force::build);
    r.register("load_history", load_history::PARAMS, load_history::build);
    r.register("cylinder", cylinder::PARAMS, cylinder::build);
    r.register("track", track::PARAMS, track::build);
    r.register("actuator", actuator::PARAMS, actuator::build);
    r.register("motor", motor::PARAMS, motor::build);
}

/// A registry with every element type of this crate (the CLI adds `flexcut_cutting::register`).
pub fn registry() -> Registry {
    let mut r = Registry::default();
    register(&mut r);
    r
}

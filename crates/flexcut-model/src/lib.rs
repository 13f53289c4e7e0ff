//! flexcut-model: the machine description (URDF + flexcut extension elements) turned into an
//! immutable, validated [`Model`]; the force-element plug-in surface.
//!
//! File -> [`Spec`] (the text as written, with lossless edits for sweeps) -> [`compile`]
//! (roxmltree + urdf-rs, checks, every problem with its line) -> `Model`. The engine
//! (flexcut-dynamics) reads only `Model`.

pub mod draw;
pub mod flexible;
pub mod geom;
pub mod load;
mod model;
pub mod params;
pub mod plugin;
pub mod spec;

pub use draw::{Drawing, Scene, Shape};
pub use load::{ModelError, NAMESPACE, compile, load};
pub use model::*;
pub use plugin::{Attrs, ElementContext, ElementHistory, ElementOutput, ElementSpec, ForceElement, MarkerState, Problem, Registry};
pub use spec::{Spec, SpecError};

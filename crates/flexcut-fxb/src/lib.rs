//! flexcut-fxb: the super-element file (`.fxb`) that carries a reduced flexible body from the
//! FE side (`flexcut-reduce` writes it) to the engine (`flexcut-model` reads it), with the plain
//! data both sides share: interface couplings, mass properties, stress measures, the dense
//! symmetric generalized eigen solver, and atomic file writes. It depends on no other flexcut crate, so the engine
//! builds without the FE stack.

mod atomic;
pub mod dense;
mod error;
pub mod npz;
pub mod stress;
pub mod superelement;
mod types;

pub use atomic::write_atomic;
pub use error::{FxbError, Result};
pub use superelement::SuperElement;
pub use types::{Coupling, MassProperties};

//! flexcut-reduce: eigen solver, Craig–Bampton reduction, super-element files and matrix import.

mod basis;
pub mod cb;
pub mod eigen;
mod error;
mod geometric;
pub mod import;
pub mod ldlt;
mod ordering;
pub mod reduced;
pub(crate) mod supernodal;
pub mod transient;

pub use error::{ReduceError, Result};
pub use ordering::{OrderingCandidate, OrderingChoice, OrderingReport};
/// The super-element file lives in `flexcut-fxb` (below the engine); re-exported for the FE side.
pub use flexcut_fxb::{npz, superelement};

/// Progress reporting for long computations; the CLI implements it with indicatif, libraries
/// and tests use [`NoProgress`].
pub trait Progress: Sync {
    /// A new phase starts (e.g. "factorise", "lanczos").
    fn phase(&self, _name: &str) {}
    /// `done` of `total` units of the current phase are complete.
    fn advance(&self, _done: u64, _total: u64) {}
}

/// Reports nothing.
pub struct NoProgress;
impl Progress for NoProgress {}

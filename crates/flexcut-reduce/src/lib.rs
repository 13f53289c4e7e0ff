//! flexcut-reduce: eigen solver, Craig–Bampton reduction, super-element files and matrix import.

pub mod cb;
pub mod eigen;
pub mod error;
pub mod import;
pub mod ldlt;
pub mod npz;
pub mod ordering;
pub mod superelement;
pub mod supernodal;

pub use error::{ReduceError, Result};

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

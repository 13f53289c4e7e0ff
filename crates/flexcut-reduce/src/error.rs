//! Errors of the reduction crate.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    #[error(transparent)]
    Fe(#[from] flexcut_fe::FeError),

    #[error(transparent)]
    Fxb(#[from] flexcut_fxb::FxbError),

    // the OS error in the message, not as a `source`: a printed error chain quotes it once
    #[error("{path}: cannot read: {err}")]
    Io { path: PathBuf, err: std::io::Error },

    /// A factorisation met a zero pivot: the matrix is singular at this shift.
    #[error("singular matrix: {0}")]
    Singular(String),

    #[error("sparse solver: {0}")]
    Solver(String),

    #[error("eigen solver did not converge: {0}")]
    NotConverged(String),

    #[error("Sturm check failed: {0}")]
    Sturm(String),

    #[error("{path}: not a valid flexcut super-element file: {msg}")]
    BadFile { path: PathBuf, msg: String },

    #[error("{path}:{line}: {msg}")]
    Import { path: PathBuf, line: usize, msg: String },

    #[error("{0}")]
    Input(String),
}

pub type Result<T, E = ReduceError> = std::result::Result<T, E>;

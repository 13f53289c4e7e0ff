//! Errors of the super-element crate.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum FxbError {
    // the OS error in the message, not as a `source`: a printed error chain quotes it once
    #[error("{path}: cannot read: {err}")]
    Io { path: PathBuf, err: std::io::Error },

    #[error("{path}: cannot write: {err}")]
    Write { path: PathBuf, err: std::io::Error },

    #[error("{path}: not a valid flexcut super-element file: {msg}")]
    BadFile { path: PathBuf, msg: String },

    /// A dense factorisation failed: the matrix is not positive definite.
    #[error("singular matrix: {0}")]
    Singular(String),

    #[error("dense eigen solver: {0}")]
    Solver(String),

    #[error("{0}")]
    Input(String),
}

pub type Result<T, E = FxbError> = std::result::Result<T, E>;

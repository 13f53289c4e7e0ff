//! Typed errors of the FE core. Every variant says where the problem is (file and line, element,
//! node or set) and what was expected, so that a user can fix the input without a debugger.

use std::fmt;
use std::path::PathBuf;

/// A place in an input file: path and 1-based line number (0 when the format has no lines, e.g.
/// binary Gmsh files, where `offset` gives the byte offset instead).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub file: PathBuf,
    pub line: usize,
}

impl Location {
    pub fn new(file: impl Into<PathBuf>, line: usize) -> Self {
        Self { file: file.into(), line }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 { write!(f, "{}:{}", self.file.display(), self.line) } else { write!(f, "{}", self.file.display()) }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum FeError {
    // the OS error is part of the message and not a `source`, so that a printed error chain
    // quotes it once
    #[error("{path}: cannot read: {err}")]
    Io { path: PathBuf, err: std::io::Error },

    /// A write (`write_atomic`) or another error of the super-element crate.
    #[error(transparent)]
    Fxb(#[from] flexcut_fxb::FxbError),

    #[error("{loc}: {msg}")]
    Parse { loc: Location, msg: String },

    #[error("{loc}: field {field} is not a number: '{text}' (expected {expected})")]
    NonNumeric { loc: Location, field: usize, text: String, expected: &'static str },

    #[error("{loc}: unknown element type '{name}' (supported: {supported})")]
    UnknownElementType { loc: Location, name: String, supported: String },

    #[error("{loc}: element {element} references node {node}, which is not defined")]
    UndefinedNode { loc: Location, element: u64, node: u64 },

    #[error("{loc}: {what} '{name}' is not defined{hint}")]
    UnknownName { loc: Location, what: &'static str, name: String, hint: String },

    #[error("unknown {what} '{name}'{hint}")]
    UnknownSet { what: &'static str, name: String, hint: String },

    #[error("element {element} ({kind}) has no section assigned: no *SOLID SECTION, *BEAM SECTION, *MASS or *ROTARY INERTIA covers it (define one for an element set that contains it)")]
    MissingSection { element: u64, kind: String },

    #[error("{context}: material '{material}' has no {property} (expected {expected})")]
    MissingMaterialProperty { context: String, material: String, property: &'static str, expected: &'static str },

    #[error("element {element} ({kind}) is inverted or degenerate: Jacobian determinant {det_j:.4e} at integration point {point} (expected > 0; check the node order or the geometry)")]
    InvertedElement { element: u64, kind: String, det_j: f64, point: usize },

    #[error("element {element} (beam): {msg}")]
    BadBeam { element: u64, msg: String },

    #[error("{path}: truncated binary data: needed {needed} bytes for {what} at byte offset {offset}, file has {available}")]
    Truncated { path: PathBuf, what: String, offset: usize, needed: usize, available: usize },

    #[error("parameter {name} = {value}: {expected}")]
    BadParameter { name: String, value: String, expected: String },

    #[error("constraint '{name}': {msg}")]
    Constraint { name: String, msg: String },

    #[error("{0}")]
    Other(String),
}

pub type Result<T, E = FeError> = std::result::Result<T, E>;

/// Severity of a non-fatal diagnostic produced while reading a mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// Expected and harmless (e.g. an analysis step skipped on purpose).
    Note,
    /// Something the user should look at: input that was ignored.
    Warning,
}

/// A note or warning with its source location.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    pub severity: Severity,
    pub loc: Location,
    pub msg: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self.severity {
            Severity::Note => "note",
            Severity::Warning => "warning",
        };
        write!(f, "{s}: {}: {}", self.loc, self.msg)
    }
}

/// "did you mean" hint listing a few available names.
pub(crate) fn available_hint<'a>(names: impl Iterator<Item = &'a String>) -> String {
    let v: Vec<&String> = names.take(12).collect();
    if v.is_empty() { " (the mesh defines no sets of this kind)".to_string() } else { format!(" (defined: {})", v.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")) }
}

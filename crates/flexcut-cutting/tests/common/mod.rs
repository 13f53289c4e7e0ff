//! What the cutting tests share: models from text through the Spec API with the shipped
//! element and cutting-head types, runs and channel look-ups (the element tests' helpers), and
//! the study 000 bench head.

// helpers shared by this crate's test files: `pub` for them, not an API
#![allow(unreachable_pub)]
#![allow(dead_code)]

use flexcut_model::{Model, Spec};

#[path = "../../../flexcut-elements/tests/common/mod.rs"]
mod elements;
#[allow(unused_imports)]
pub use elements::{channel, rel, simulate};

mod heads;
pub use heads::*;

/// The registry of every element type (the elements' and the cutting head).
fn registry() -> flexcut_model::Registry {
    let mut r = flexcut_elements::registry();
    flexcut_cutting::register(&mut r);
    r
}

/// A model from its text, relative files resolved in `dir`, or the problems it has (their
/// file named `dir/m.urdf`).
pub fn model_in(dir: &std::path::Path, text: &str) -> Result<Model, String> {
    flexcut_model::compile(&Spec::from_text(text, dir.join("m.urdf"), dir), &registry()).map_err(|e| e.to_string())
}

/// A model from its text that must compile, with a directory for its files.
pub fn model(text: &str) -> (tempfile::TempDir, Model) {
    let dir = tempfile::tempdir().unwrap();
    let m = model_in(dir.path(), text).unwrap_or_else(|e| panic!("{e}"));
    (dir, m)
}

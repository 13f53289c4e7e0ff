//! flexcut as a library: what the command line does, as functions with typed inputs and outputs.
//! The CLI (`src/main.rs` and its command modules) parses arguments, prints, writes files and
//! maps errors to exit codes; what a script or another program needs to call lives here.
//!
//! - [`registry`]: every shipped force-element type (springs, bushings, cylinders, tracks,
//!   motors, cutting heads), the one set-up of the element registry.
//! - [`load_model`] / [`compile_model`]: a machine model from its file or from a `Spec`.
//! - [`fatigue`]: fatigue of a flexible body over a run, per output node.
//! - [`fe_input`]: a mesh or imported matrices read, fixed and assembled (`modes`, `reduce`);
//!   the material table.
//! - [`reduction`]: an FE input's modes and its Craig–Bampton super-element (`modes`,
//!   `reduce`), with their statistics and phase timings.
//! - [`run`]: a model directory end to end as its run.toml says (reductions cached by
//!   content hash, equilibrium, simulation, system modes), in child processes.
//! - [`simulation`]: a machine model simulated into an output directory (outputs.csv,
//!   summary.json, checkpoints, a recording), resumable; [`checkpoint`] its checkpoint file.
//! - [`system_modes`]: what `system-modes` reports of a linearised machine: the modes up to
//!   a frequency, their JSON and plot, an FRF between two markers, a recording.
//! - [`sweep`]: a parameter grid over a model, its points simulated in parallel and summarised
//!   in a table; shards of it and their merge.
//! - [`study`]: a design study: variables (mesh-script parameters, model attributes), each
//!   design's pipeline in its own cached directory, a design of experiments and NSGA-II, the
//!   table, Pareto front, response surfaces, plots and report.
//! - [`columnar`]: a run's samples as Parquet (outputs.parquet), with units and sensors in
//!   the fields' metadata.
//! - [`outputs`]: a run's outputs.csv (or outputs.parquet) read back, its completion checked, a skipped start.
//! - [`timings`]: wall time per phase.
//! - [`transient`]: the direct transient of an FE input under step loads (Newmark on the
//!   full K and M), the reference a super-element's response is judged by.
//! - [`validation`]: the validation suite (cases, checks, the report); [`process`] the child
//!   processes it runs.

//!
//! # Example
//!
//! The demo boom simulated for a second, then a sweep of its swing speed (two points, run in
//! parallel) summarised by the cutting head's X load after the first half second:
//!
//! ```no_run
//! use flexcut::simulation::{self, SimulateOptions};
//! use flexcut::sweep::{self, SweepOptions, SweepParam};
//!
//! let model = std::path::PathBuf::from("models/demo_boom/boom.urdf");
//! let run = SimulateOptions { model: model.clone(), duration: Some(1.0), step: None, out: "out/demo".into(), checkpoint_every: 0.0, resume: false, recording: None, interrupt: None, format: Default::default() };
//! let r = simulation::simulate(&run, &mut simulation::Quiet)?;
//! println!("{} steps, {} Newton iterations, {} factorisations", r.stats.steps, r.stats.newton_iterations, r.stats.factorizations);
//!
//! let params = vec![SweepParam::parse("driver[joint=slew].speed=0.0068,0.0136")?];
//! let plan = sweep::plan(SweepOptions { model, params, metrics: vec!["abs(cut.fx [N])".into()], duration: Some(2.0), skip: 0.5, out: "out/sweep".into(), shard: None })?;
//! let table = plan.run(None, &sweep::Quiet)?;
//! let (csv, _json) = table.write("out/sweep".as_ref())?;
//! println!("{} points, {} failed: {}", table.rows.len(), table.failed(), csv.display());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod checkpoint;
pub mod columnar;
pub mod exchange;
pub mod fatigue;
pub mod fe_input;
pub mod outputs;
pub mod process;
pub mod reduction;
pub mod run;
pub mod simulation;
pub mod study;
pub mod sweep;
pub mod system_modes;
pub mod timings;
pub mod transient;
pub mod validation;

pub use flexcut_model::{Model, ModelError, Registry, Spec};

/// A file or directory that cannot be read, written, created or started: what was being done,
/// the path and the OS error (the library's error types carry it as their `Io` variant).
#[derive(Debug, thiserror::Error)]
#[error("{what} {}: {err}", .path.display())]
pub struct FileError {
    /// what was being done ("cannot read", "cannot create", ...)
    pub what: &'static str,
    /// the file or directory
    pub path: std::path::PathBuf,
    /// the OS error
    pub err: std::io::Error,
}

/// The registry of every force-element type flexcut ships (`flexcut-elements` and
/// `flexcut-cutting`).
pub fn registry() -> Registry {
    let mut reg = flexcut_elements::registry();
    flexcut_cutting::register(&mut reg);
    reg
}

/// The parameter reference (docs/parameters.md): the parameter tables and every element's
/// attributes.
pub fn parameter_reference() -> String {
    flexcut_model::params::reference_markdown(&registry())
}

/// A machine model read from its file with every shipped element type; the model's warnings
/// are in `Model::warnings`.
pub fn load_model(path: &std::path::Path) -> Result<Model, ModelError> {
    flexcut_model::load(path, &registry())
}

/// A machine model compiled from a `Spec` (text and edits) with every shipped element type.
pub fn compile_model(spec: &Spec) -> Result<Model, ModelError> {
    flexcut_model::compile(spec, &registry())
}

//! A bundled machine model end to end, as its `run.toml` describes: its meshes reduced
//! (skipped when the super-element was made from the same mesh, by its hash, with the same
//! arguments, and is still the file that was made), the static equilibrium, the simulation and
//! the system modes, into one output directory. Each step is a child `flexcut` process (the
//! run file holds the `reduce` command's arguments); a stop request reaches the running child,
//! which closes its files.
//!
//! run.toml:
//! ```toml
//! model = "ebz75.urdf"
//! [[reduce]]
//! mesh = "../../meshes/gyration_platform/platform.msh"   # relative to run.toml
//! output = "platform.fxb"                                 # relative to run.toml
//! args = ["--material", "q235a", "--interface", "...", "--modes", "20", "--orthonormalize"]
//! ```

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Deserialize;

use crate::timings::Phases;

/// A model directory's run.toml.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFile {
    /// the model file, relative to run.toml
    pub model: String,
    /// the super-elements to make first
    #[serde(default)]
    pub reduce: Vec<Reduction>,
}

/// One super-element to make: `flexcut reduce MESH ARGS -o OUTPUT`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reduction {
    /// the mesh, relative to run.toml
    pub mesh: String,
    /// the super-element file, relative to run.toml
    pub output: String,
    /// the `reduce` command's arguments
    pub args: Vec<String>,
}

/// Why a run cannot start or did not finish.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// run.toml cannot be read
    #[error("cannot read {} (a model directory with a run.toml): {err}", .path.display())]
    Read {
        /// the file
        path: PathBuf,
        /// the OS error
        err: std::io::Error,
    },
    /// run.toml does not fit its format
    #[error("{}: {msg}", .path.display())]
    Format {
        /// the file
        path: PathBuf,
        /// the parser's message, with line and column
        msg: String,
    },
    /// a mesh to reduce cannot be read (for its hash)
    #[error("{}: reduce mesh: {err}", .file.display())]
    Mesh {
        /// the run.toml
        file: PathBuf,
        /// what is wrong with the mesh
        err: flexcut_fe::FeError,
    },
    /// a directory or file of the run
    #[error(transparent)]
    Io(#[from] crate::FileError),
    /// an output that cannot be written
    #[error(transparent)]
    Write(#[from] flexcut_fxb::FxbError),
    /// a step's child process failed; its standard error follows
    #[error("flexcut {} failed:\n{stderr}", .args.join(" "))]
    Step {
        /// the child's arguments
        args: Vec<String>,
        /// what it wrote on standard error
        stderr: String,
    },
    /// the system modes' JSON cannot be read back
    #[error("system-modes wrote no JSON: {0}")]
    Modes(serde_json::Error),
}

type Result<T> = std::result::Result<T, RunError>;

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions<'a> {
    /// the `flexcut` executable the steps run in
    pub exe: PathBuf,
    /// the model directory holding run.toml, or the run file itself
    pub dir: PathBuf,
    /// the output directory
    pub out: PathBuf,
    /// simulated time [s]; None: the model's
    pub duration: Option<f64>,
    /// a Rerun recording of the simulation
    pub rrd: Option<PathBuf>,
    /// set by the caller to stop: the running step is asked to stop and closes its files
    pub interrupt: Option<&'a AtomicBool>,
}

/// What a run tells its caller while it goes.
pub trait RunObserver {
    /// A line the user should see: the cache's decisions, the steps' warnings and notes.
    fn note(&mut self, _msg: &str) {}
    /// The signal passed on to the running step when the interrupt flag is set (SIGTERM
    /// unless the caller received another).
    fn stop_signal(&self) -> i32 {
        libc::SIGTERM
    }
}

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// the simulation's own summary (what `flexcut simulate` prints)
    pub simulate: String,
    /// the system modes' frequencies [Hz]
    pub system_modes_hz: Vec<f64>,
    /// the super-elements reused from the cache
    pub reused: Vec<PathBuf>,
    /// the super-elements made by this run
    pub reduced: Vec<PathBuf>,
    /// wall time per step
    pub phases: Phases,
}

/// What a super-element was made from, kept next to it as `<output>.source.json`, with the
/// SHA-256 of the super-element file itself: a file truncated or replaced by another reduction
/// after the stamp was written no longer matches and is reduced again.
#[derive(Debug, serde::Serialize, Deserialize, PartialEq)]
struct Made {
    mesh_hash: String,
    args: Vec<String>,
    #[serde(default)]
    fxb_sha256: String,
}

/// SHA-256 of a file, hex; None when it cannot be read.
fn file_sha256(path: &Path) -> Option<String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).ok()?;
    Some(format!("{:x}", Sha256::digest(&bytes)))
}

/// Why a cached super-element cannot be reused (None: it can).
pub fn stale(output: &Path, mesh_hash: &str, args: &[String]) -> Option<String> {
    if !output.exists() {
        return Some("not made yet".into());
    }
    let stamp = stamp_of(output);
    let Some(made) = std::fs::read_to_string(&stamp).ok().and_then(|s| serde_json::from_str::<Made>(&s).ok()) else {
        return Some(format!("no readable stamp {}", stamp.display()));
    };
    if made.mesh_hash != mesh_hash {
        return Some("the mesh changed".into());
    }
    if made.args != args {
        return Some("the reduction arguments changed".into());
    }
    match file_sha256(output) {
        Some(h) if h == made.fxb_sha256 => None,
        _ => Some(format!("{} is not the file the stamp was written for (its content hash differs: truncated or replaced)", output.display())),
    }
}

/// The stamp next to a super-element: `<output>.source.json`.
fn stamp_of(output: &Path) -> PathBuf {
    output.with_extension("fxb.source.json")
}

/// Reads a run file (`dir/run.toml`, or `dir` itself when it is a file).
pub fn read_run_file(dir: &Path) -> Result<(PathBuf, RunFile)> {
    let file = if dir.is_dir() { dir.join("run.toml") } else { dir.to_path_buf() };
    let text = std::fs::read_to_string(&file).map_err(|err| RunError::Read { path: file.clone(), err })?;
    let spec: RunFile = toml::from_str(&text).map_err(|e| RunError::Format { path: file.clone(), msg: e.to_string() })?;
    Ok((file, spec))
}

/// Runs a model directory end to end: reductions (cached), equilibrium.json, the simulation
/// (outputs.csv, summary.json), system_modes.json and its plot.
pub fn run(o: &RunOptions<'_>, obs: &mut dyn RunObserver) -> Result<RunReport> {
    let (file, spec) = read_run_file(&o.dir)?;
    let base = file.parent().unwrap_or(Path::new(".")).to_path_buf();
    std::fs::create_dir_all(&o.out).map_err(|err| RunError::Io(crate::FileError { what: "cannot create", path: o.out.clone(), err }))?;
    let mut phases = Phases::default();
    let mut steps = Steps { o, obs };
    let (mut reused, mut reduced) = (Vec::new(), Vec::new());
    for r in &spec.reduce {
        let t = Instant::now();
        let output = base.join(&r.output);
        if steps.reduce(&file, &base, r)? {
            reduced.push(output);
            phases.add(&format!("reduce {}", r.output), t);
        } else {
            reused.push(output);
            phases.add(&format!("reduce {} (cached)", r.output), t);
        }
    }
    let model = base.join(&spec.model).display().to_string();
    let t = Instant::now();
    let eq = steps.flexcut(&["equilibrium".into(), model.clone(), "--json".into()])?;
    flexcut_fxb::write_atomic(&o.out.join("equilibrium.json"), eq.as_bytes())?;
    phases.add("equilibrium", t);
    let t = Instant::now();
    let mut args = vec!["simulate".to_string(), model.clone(), "--out".into(), o.out.display().to_string()];
    if let Some(d) = o.duration {
        args.extend(["--duration".into(), d.to_string()]);
    }
    if let Some(r) = &o.rrd {
        args.extend(["--rrd".into(), r.display().to_string()]);
    }
    let simulate = steps.flexcut(&args)?;
    phases.add("simulate", t);
    let t = Instant::now();
    let modes = steps.flexcut(&["system-modes".into(), model, "--json".into(), "--plot".into(), o.out.join("system_modes").display().to_string()])?;
    flexcut_fxb::write_atomic(&o.out.join("system_modes.json"), modes.as_bytes())?;
    phases.add("system modes", t);
    let v: serde_json::Value = serde_json::from_str(&modes).map_err(RunError::Modes)?;
    let system_modes_hz = v["frequencies_hz"].as_array().map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect()).unwrap_or_default();
    Ok(RunReport { simulate, system_modes_hz, reused, reduced, phases })
}

/// The run's child processes.
struct Steps<'a, 'o> {
    o: &'a RunOptions<'o>,
    obs: &'a mut dyn RunObserver,
}

impl Steps<'_, '_> {
    /// Makes one super-element unless the cache holds it; true when it was made.
    fn reduce(&mut self, file: &Path, base: &Path, r: &Reduction) -> Result<bool> {
        let mesh = base.join(&r.mesh);
        let output = base.join(&r.output);
        let m = flexcut_fe::read_mesh(&mesh, &flexcut_fe::ReadOptions::default()).map_err(|err| RunError::Mesh { file: file.to_path_buf(), err })?;
        match stale(&output, &m.hash, &r.args) {
            None => {
                self.obs.note(&format!("reusing {} (made from {} with hash {}... and the same arguments; file hash checked)", output.display(), mesh.display(), &m.hash[..12.min(m.hash.len())]));
                return Ok(false);
            }
            Some(why) if output.exists() => self.obs.note(&format!("note: {} is reduced again: {why}", output.display())),
            Some(_) => {}
        }
        let mut args = vec!["reduce".to_string(), mesh.display().to_string()];
        args.extend(r.args.iter().cloned());
        args.extend(["-o".to_string(), output.display().to_string()]);
        self.obs.note(&format!("reducing {} -> {}", mesh.display(), output.display()));
        self.flexcut(&args)?;
        let fxb_sha256 = file_sha256(&output).ok_or_else(|| RunError::Io(crate::FileError { what: "cannot read back", path: output.clone(), err: std::io::Error::other("the reduction's output is not readable") }))?;
        let made = Made { mesh_hash: m.hash.clone(), args: r.args.clone(), fxb_sha256 };
        flexcut_fxb::write_atomic(&stamp_of(&output), serde_json::to_string_pretty(&made).expect("a stamp serialises").as_bytes())?;
        Ok(true)
    }

    /// Runs `flexcut ARGS` to its end: its warnings and notes to the observer, its standard
    /// output returned.
    fn flexcut(&mut self, args: &[String]) -> Result<String> {
        let o = crate::process::output_forwarding(crate::process::child(&self.o.exe).args(args), self.o.interrupt, self.obs.stop_signal()).map_err(|err| RunError::Io(crate::FileError { what: "cannot start", path: self.o.exe.clone(), err }))?;
        for l in String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.starts_with("warning") || l.starts_with("note")) {
            self.obs.note(l);
        }
        if !o.status.success() {
            return Err(RunError::Step { args: args.to_vec(), stderr: String::from_utf8_lossy(&o.stderr).to_string() });
        }
        Ok(String::from_utf8_lossy(&o.stdout).to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each reason the cache gives, in the order it checks them.
    #[test]
    fn a_cached_super_element_is_reused_only_when_mesh_arguments_and_file_match() {
        let d = tempfile::tempdir().unwrap();
        let fxb = d.path().join("b.fxb");
        let args = vec!["--modes".to_string(), "4".into()];
        assert_eq!(stale(&fxb, "h1", &args).as_deref(), Some("not made yet"));
        std::fs::write(&fxb, b"super-element").unwrap();
        assert!(stale(&fxb, "h1", &args).unwrap().starts_with("no readable stamp"));
        let made = Made { mesh_hash: "h1".into(), args: args.clone(), fxb_sha256: file_sha256(&fxb).unwrap() };
        std::fs::write(stamp_of(&fxb), serde_json::to_string(&made).unwrap()).unwrap();
        assert_eq!(stale(&fxb, "h1", &args), None);
        assert_eq!(stale(&fxb, "h2", &args).as_deref(), Some("the mesh changed"));
        assert_eq!(stale(&fxb, "h1", &args[..1]).as_deref(), Some("the reduction arguments changed"));
        std::fs::write(&fxb, b"super-elemen").unwrap();
        assert!(stale(&fxb, "h1", &args).unwrap().contains("its content hash differs"));
    }
}

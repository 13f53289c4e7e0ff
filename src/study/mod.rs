//! Design studies: vary a component's dimensions (a mesh script's parameters) and model
//! attributes, run each design's pipeline (mesh -> reduce -> simulate -> fatigue, or any
//! commands), read its responses, and search the design space: a design of experiments (full
//! grid, Latin hypercube), then NSGA-II on the objectives under the constraints.
//!
//! - Each design runs in its own directory `designs/<key>/`, the key a SHA-256 of everything
//!   the design's results depend on (its variables' values, the steps as they will run, the
//!   model text, the run file's reduction arguments, the content of every file the steps name);
//!   its `result.json` is written last, atomically, so that a repeated or interrupted study
//!   reuses every finished design and redoes only the unfinished ones. A failed design is
//!   recorded with its error (and kept failed in a repeat unless retried), never fatal.
//! - A batch of designs (the design of experiments, one generation) runs in parallel
//!   (`jobs`); with a shard K/N a process runs the batch's designs i with i mod N = K - 1 and
//!   waits for the other shards' results in the shared output directory before the next
//!   generation. The optimisation's draws are seeded and its inputs are the results read back
//!   from the files, so every shard proposes the same next generation.
//! - Outputs (`report`): study.csv and study.parquet (variables, responses, violation,
//!   feasibility, Pareto rank per design), pareto.csv, plots (each response against each
//!   variable; the Pareto front with the chosen designs labelled) and report.md (best designs
//!   per objective, a compromise design, linear and quadratic response surfaces with their R^2,
//!   main effects).

mod design;
pub mod doe;
pub mod file;
pub mod nsga2;
mod report;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use design::DesignResult;
pub use file::{Sense, StudyFile};
pub use report::{Fit, StudyOutputs};

use crate::sweep::Shard;

/// Why a study cannot be planned or did not finish (one design's failure is not here: it is in
/// that design's result).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// the study file or the run file does not fit its format (the message names the part)
    #[error("{}: {msg}", .path.display())]
    Format {
        /// the file
        path: PathBuf,
        /// what is wrong, with the variable, step, response or table named
        msg: String,
    },
    /// a file or directory of the study
    #[error(transparent)]
    Io(#[from] crate::FileError),
    /// a file that cannot be written
    #[error(transparent)]
    Write(#[from] flexcut_fxb::FxbError),
    /// the model
    #[error(transparent)]
    Model(#[from] flexcut_model::ModelError),
    /// a model attribute a variable sets
    #[error("{file}: variable '{var}': {err}")]
    Attr {
        /// the study file
        file: PathBuf,
        /// the variable
        var: String,
        /// what the model says
        err: flexcut_model::SpecError,
    },
    /// other shards' designs that did not appear in time
    #[error("shard {k}/{n}: waited {waited:.0} s for {missing} design(s) of {stage} that other shards run (first: {first}); is every shard running on the same output directory? (--wait sets the limit)")]
    Wait {
        /// this shard
        k: usize,
        /// the number of shards
        n: usize,
        /// how long it waited [s]
        waited: f64,
        /// designs still without a result
        missing: usize,
        /// the batch
        stage: String,
        /// the first missing design's directory
        first: String,
    },
    /// the study was asked to stop; finished designs are kept
    #[error("stopped ({0}): the finished designs are kept; run the study again to continue")]
    Stopped(String),
    /// a plot or table of the outputs
    #[error(transparent)]
    Post(#[from] flexcut_post::PostError),
}

type Result<T> = std::result::Result<T, StudyError>;

/// How to run a study.
#[derive(Debug, Clone)]
pub struct StudyOptions<'a> {
    /// the study file
    pub file: PathBuf,
    /// the output directory (designs/, the tables, plots and report)
    pub out: PathBuf,
    /// the flexcut executable the `flexcut` and `reduce` steps run
    pub exe: PathBuf,
    /// designs run at once
    pub jobs: usize,
    /// this process's slice of each batch (None: all of it)
    pub shard: Option<Shard>,
    /// how long a shard waits for the other shards' designs of a batch [s]
    pub wait_s: f64,
    /// run failed designs again instead of reusing their failure
    pub retry_failed: bool,
    /// set by the caller to stop: running steps are asked to stop, no design starts
    pub interrupt: Option<&'a AtomicBool>,
}

/// What a study tells its caller while it runs (from several threads at once).
pub trait StudyObserver: Sync {
    /// A batch starts: its name, its designs, how many are already finished.
    fn batch(&self, _stage: &str, _designs: usize, _cached: usize) {}
    /// A design of the batch finished (`ok`: it has responses); `done` of `total` run here.
    fn design_finished(&self, _key: &str, _ok: bool, _done: usize, _total: usize) {}
    /// The signal passed on to running steps when the interrupt flag is set.
    fn stop_signal(&self) -> i32 {
        libc::SIGTERM
    }
}

/// An observer that takes nothing.
pub struct Quiet;
impl StudyObserver for Quiet {}

/// A checked study: its file, the resolved model and run file, ready to run designs.
#[derive(Debug)]
pub struct Study {
    /// the study as written
    pub file: StudyFile,
    path: PathBuf,
    dir: PathBuf,
    /// the model text with absolute file references (None: no model)
    model: Option<flexcut_model::Spec>,
    /// the run file's reductions: output (as written) -> (mesh absolute, args, output absolute)
    reductions: HashMap<String, (PathBuf, Vec<String>, PathBuf)>,
}

/// One design: its variables' values, as the pipeline receives them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Values {
    /// value per variable, in the study's order, in the variable's unit
    pub x: Vec<f64>,
    /// the same as written into the steps' arguments
    pub text: Vec<String>,
}

/// One design evaluated in a study.
#[derive(Debug, Clone)]
pub struct Evaluated {
    /// the design's number in the study (order of first appearance)
    pub id: usize,
    /// the batch that first proposed it (`doe`, `generation 3`)
    pub stage: String,
    /// its key (the directory name under designs/)
    pub key: String,
    /// its variables
    pub values: Values,
    /// its result
    pub result: DesignResult,
    /// whether this process ran it (false: reused from the output directory)
    pub ran_here: bool,
}

/// What a study did.
#[derive(Debug)]
pub struct StudyReport {
    /// every design, in the order of first appearance
    pub designs: Vec<Evaluated>,
    /// the optimisation's last population (design ids; the design of experiments without an
    /// optimisation)
    pub population: Vec<usize>,
    /// the outputs written (None: a shard other than the first, which writes nothing)
    pub outputs: Option<StudyOutputs>,
    /// wall time [s]
    pub seconds: f64,
}

impl StudyReport {
    /// Designs run by this process.
    pub fn ran(&self) -> usize {
        self.designs.iter().filter(|d| d.ran_here).count()
    }
    /// Designs without responses.
    pub fn failed(&self) -> usize {
        self.designs.iter().filter(|d| d.result.error.is_some()).count()
    }
}

/// Reads and checks a study file: its format, the run file, the model and every model
/// attribute a variable sets.
pub fn load(path: &Path) -> Result<Study> {
    let file = file::read(path)?;
    let dir = std::path::absolute(path.parent().unwrap_or(Path::new("."))).map_err(|err| StudyError::Io(crate::FileError { what: "cannot resolve", path: path.to_path_buf(), err }))?;
    let mut reductions = HashMap::new();
    let mut model_path = file.model.as_ref().map(|m| dir.join(m));
    if let Some(r) = &file.run {
        let (run_path, run) = crate::run::read_run_file(&dir.join(r)).map_err(|e| StudyError::Format { path: path.to_path_buf(), msg: format!("run = \"{r}\": {e}") })?;
        let base = run_path.parent().unwrap_or(Path::new(".")).to_path_buf();
        model_path = Some(base.join(&run.model));
        for red in run.reduce {
            reductions.insert(red.output.clone(), (base.join(&red.mesh), red.args.clone(), base.join(&red.output)));
        }
        for (i, s) in file.steps.iter().enumerate() {
            if let Some(o) = &s.reduce {
                if !reductions.contains_key(o) {
                    let known: Vec<&String> = reductions.keys().collect();
                    return Err(StudyError::Format { path: path.to_path_buf(), msg: format!("step {} ('{}'): reduce = \"{o}\": the run file {} has no [[reduce]] with that output (it has {known:?})", i + 1, s.name, run_path.display()) });
                }
            }
        }
    }
    let model = match model_path {
        Some(m) => {
            let mut spec = flexcut_model::Spec::read(&m)?;
            spec.absolute_paths().map_err(|err| StudyError::Attr { file: path.to_path_buf(), var: "(model paths)".into(), err })?;
            // every attribute a variable sets must select one element: refused before anything runs
            let mut t = spec.clone();
            for v in file.variables.iter().filter(|v| v.attr.is_some()) {
                let (el, at) = v.attr.as_deref().and_then(|a| a.rsplit_once('.')).unwrap_or_default();
                let probe = v.min.or(v.levels.as_ref().and_then(|l| l.first().copied())).unwrap_or_default();
                t.set(el, at, &probe.to_string()).map_err(|err| StudyError::Attr { file: path.to_path_buf(), var: v.name.clone(), err })?;
            }
            Some(spec)
        }
        None => None,
    };
    let study = Study { file, path: path.to_path_buf(), dir, model, reductions };
    study.check_placeholders()?;
    Ok(study)
}

impl Study {
    /// The study file's directory (absolute): `{study}` in the steps.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Every `{...}` in the steps names a variable or a placeholder.
    fn check_placeholders(&self) -> Result<()> {
        for (i, s) in self.file.steps.iter().enumerate() {
            for a in s.command.iter().chain(&s.flexcut).flatten().chain(&s.mesh).chain(&s.stdout) {
                let mut rest = a.as_str();
                while let Some(open) = rest.find('{') {
                    let close = rest[open..].find('}').map(|c| c + open).ok_or_else(|| self.format(format!("step {} ('{}'): argument '{a}': a '{{' without '}}'", i + 1, s.name)))?;
                    let name = &rest[open + 1..close];
                    let known = ["study", "design", "model"].contains(&name) || self.file.variables.iter().any(|v| v.name == name);
                    if !known {
                        let vars: Vec<&str> = self.file.variables.iter().map(|v| v.name.as_str()).collect();
                        return Err(self.format(format!("step {} ('{}'): argument '{a}': {{{name}}} is neither a variable ({}) nor {{study}}, {{design}} or {{model}}", i + 1, s.name, vars.join(", "))));
                    }
                    if name == "model" && self.model.is_none() {
                        return Err(self.format(format!("step {} ('{}'): {{model}} needs a model (model = ... or run = ...)", i + 1, s.name)));
                    }
                    rest = &rest[close + 1..];
                }
            }
        }
        Ok(())
    }

    fn format(&self, msg: String) -> StudyError {
        StudyError::Format { path: self.path.clone(), msg }
    }

    /// The values of a design at scaled coordinates `u` in [0, 1] (one per variable): a range
    /// variable at min + u (max - min) rounded to its resolution, a levels-only variable at
    /// the level whose share of [0, 1] holds u.
    pub fn values(&self, u: &[f64]) -> Values {
        let (mut x, mut text) = (Vec::new(), Vec::new());
        for (v, &u) in self.file.variables.iter().zip(u) {
            let (val, digits) = match (v.min, v.max, &v.levels) {
                (Some(lo), Some(hi), _) => {
                    let res = resolution(v, lo, hi);
                    let raw = lo + u.clamp(0.0, 1.0) * (hi - lo);
                    (((raw / res).round() * res).clamp(lo, hi), decimals(res))
                }
                (_, _, Some(l)) => {
                    let i = ((u.clamp(0.0, 1.0) * l.len() as f64) as usize).min(l.len() - 1);
                    (l[i], None)
                }
                _ => unreachable!("checked by file::check"),
            };
            let t = match digits {
                Some(d) => format!("{val:.d$}"),
                None => format!("{val}"),
            };
            x.push(t.parse().unwrap_or(val));
            text.push(t);
        }
        Values { x, text }
    }

    /// The scaled coordinates of `values` (range variables only; a levels-only variable gives
    /// its level's share).
    fn scaled(&self, values: &Values) -> Vec<f64> {
        self.scaled_of(&values.x)
    }

    /// The scaled coordinates of variable values `x` (in the study's order): a range
    /// variable's share of its range, a levels-only variable's level at the middle of its
    /// share of [0, 1], the inverse of `values`.
    fn scaled_of(&self, x: &[f64]) -> Vec<f64> {
        self.file
            .variables
            .iter()
            .zip(x)
            .map(|(v, &x)| match (v.min, v.max, &v.levels) {
                (Some(lo), Some(hi), _) => (x - lo) / (hi - lo),
                (_, _, Some(l)) => (l.iter().position(|y| *y == x).unwrap_or(0) as f64 + 0.5) / l.len() as f64,
                _ => 0.0,
            })
            .collect()
    }

    /// The baseline design's values (None: the study has none).
    fn baseline(&self) -> Option<Values> {
        let b = self.file.baseline.as_ref()?;
        let x: Vec<f64> = self.file.variables.iter().map(|v| b[&v.name]).collect();
        Some(self.values(&self.scaled_of(&x)))
    }

    /// The design of experiments' points, scaled.
    fn doe_points(&self) -> Vec<Vec<f64>> {
        match self.file.doe.method.as_str() {
            "grid" => {
                let levels: Vec<Vec<f64>> = self.file.variables.iter().map(|v| v.levels.clone().expect("checked: a grid has levels")).collect();
                doe::grid(&levels).iter().map(|x| self.scaled_of(x)).collect()
            }
            _ => {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.file.doe.seed);
                doe::latin_hypercube(self.file.doe.samples.unwrap_or(2), self.file.variables.len(), &mut rng)
            }
        }
    }

    /// The objectives of a result, each minimised, and its total constraint violation
    /// (+infinity for a failed design).
    pub fn objectives(&self, r: &DesignResult) -> (Vec<f64>, f64) {
        let get = |name: &str| r.responses.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        if r.error.is_some() {
            return (vec![f64::INFINITY; self.file.objectives.len()], f64::INFINITY);
        }
        let f = self.file.objectives.iter().map(|o| get(&o.response).map(|v| if o.sense == Sense::Max { -v } else { v }).unwrap_or(f64::INFINITY)).collect();
        let mut violation = 0.0;
        for c in &self.file.constraints {
            let v = get(&c.response).unwrap_or(f64::NAN);
            if !v.is_finite() {
                violation += f64::INFINITY;
                continue;
            }
            // violations relative to the bound, so that constraints of different units add up
            let scale = |b: f64| if b != 0.0 { b.abs() } else { 1.0 };
            if let Some(hi) = c.max {
                violation += ((v - hi) / scale(hi)).max(0.0);
            }
            if let Some(lo) = c.min {
                violation += ((lo - v) / scale(lo)).max(0.0);
            }
        }
        (f, violation)
    }
}

/// A variable's resolution: as given, else 1e-5 of its range rounded down to a power of ten.
fn resolution(v: &file::Variable, lo: f64, hi: f64) -> f64 {
    v.resolution.unwrap_or_else(|| 10f64.powf(((hi - lo) * 1e-5).log10().floor()))
}

/// The decimals that show a multiple of `res` exactly (None: `res` is not a power of ten).
fn decimals(res: f64) -> Option<usize> {
    let d = -res.log10();
    ((d - d.round()).abs() < 1e-9).then(|| d.round().max(0.0) as usize)
}

/// Runs a study: the design of experiments, then the optimisation's generations; writes the
/// outputs (the first shard only, when sharded).
pub fn run(study: &Study, o: &StudyOptions<'_>, obs: &dyn StudyObserver) -> Result<StudyReport> {
    let t0 = Instant::now();
    std::fs::create_dir_all(o.out.join("designs")).map_err(|err| StudyError::Io(crate::FileError { what: "cannot create", path: o.out.join("designs"), err }))?;
    let mut runner = Runner { study, o, obs, designs: Vec::new() };
    let baseline = match study.baseline() {
        Some(b) => runner.batch("baseline", &[b])?.first().copied(),
        None => None,
    };
    let doe: Vec<Values> = study.doe_points().iter().map(|u| study.values(u)).collect();
    let mut pop = runner.batch("doe", &doe)?;
    let mut population = pop.clone();
    if let Some(opt) = &study.file.optimize {
        let n = opt.population.unwrap_or(pop.len()).max(4);
        let settings = nsga2::Settings { eta_c: opt.eta_c.unwrap_or(20.0), eta_m: opt.eta_m.unwrap_or(20.0), p_c: opt.p_c.unwrap_or(0.9) };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opt.seed);
        let mut points: Vec<nsga2::Point> = pop.iter().map(|&i| runner.point(i)).collect();
        if points.len() > n {
            let keep = nsga2::select(&points, n);
            points = keep.iter().map(|&i| points[i].clone()).collect();
            population = keep.iter().map(|&i| population[i]).collect();
        }
        for g in 1..=opt.generations {
            let kids: Vec<Values> = nsga2::children(&points, n, &settings, &mut rng).iter().map(|u| study.values(u)).collect();
            pop = runner.batch(&format!("generation {g}"), &kids)?;
            let all: Vec<nsga2::Point> = points.iter().cloned().chain(pop.iter().map(|&i| runner.point(i))).collect();
            let ids: Vec<usize> = population.iter().copied().chain(pop.iter().copied()).collect();
            let keep = nsga2::select(&all, n);
            points = keep.iter().map(|&i| all[i].clone()).collect();
            population = keep.iter().map(|&i| ids[i]).collect();
        }
    }
    let outputs = match o.shard {
        Some(s) if s.k != 1 => None,
        _ => Some(report::write(study, &runner.designs, baseline, &o.out)?),
    };
    population.sort_unstable();
    population.dedup();
    Ok(StudyReport { designs: runner.designs, population, outputs, seconds: t0.elapsed().as_secs_f64() })
}

/// A study's designs so far and how to run more.
struct Runner<'s, 'o, 'a> {
    study: &'s Study,
    o: &'o StudyOptions<'a>,
    obs: &'o dyn StudyObserver,
    designs: Vec<Evaluated>,
}

impl Runner<'_, '_, '_> {
    /// A design as the optimisation sees it.
    fn point(&self, i: usize) -> nsga2::Point {
        let d = &self.designs[i];
        let (f, violation) = self.study.objectives(&d.result);
        nsga2::Point { x: self.study.scaled(&d.values), f, violation }
    }

    /// Evaluates a batch: each design's index in `designs` (reused, run here, or run by
    /// another shard and read back).
    fn batch(&mut self, stage: &str, values: &[Values]) -> Result<Vec<usize>> {
        let keyed: Vec<(String, &Values)> = values.iter().map(|v| design::key(self.study, v).map(|k| (k, v))).collect::<Result<_>>()?;
        // unique designs not yet known to this study, in the batch's order
        let mut fresh: Vec<(String, Values)> = Vec::new();
        for (k, v) in &keyed {
            if !self.designs.iter().any(|d| &d.key == k) && !fresh.iter().any(|(f, _)| f == k) {
                fresh.push((k.clone(), (*v).clone()));
            }
        }
        let dir = |k: &str| self.o.out.join("designs").join(k);
        let finished = |k: &str| design::reusable(self.study, &dir(k), k, self.o.retry_failed);
        let todo = fresh.iter().filter(|(k, _)| finished(k).is_none()).count();
        self.obs.batch(stage, fresh.len(), fresh.len() - todo);
        // shards split the batch by position among the new designs, which every shard lists
        // alike; whether a design is finished differs with the moment a shard looks
        let shard = self.o.shard.unwrap_or(Shard { k: 1, n: 1 });
        let mine: Vec<&(String, Values)> = fresh.iter().enumerate().filter(|(i, (k, _))| i % shard.n == shard.k - 1 && finished(k).is_none()).map(|(_, d)| d).collect();
        let done = AtomicUsize::new(0);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(self.o.jobs.max(1)).build().map_err(|e| StudyError::Io(crate::FileError { what: "cannot start threads for", path: self.o.out.clone(), err: std::io::Error::other(e.to_string()) }))?;
        let ran: Vec<(String, Option<String>)> = pool.install(|| {
            mine.par_iter()
                .map(|(k, v)| {
                    if self.o.interrupt.is_some_and(|f| f.load(Ordering::SeqCst)) {
                        return (k.clone(), Some("not started".to_string()));
                    }
                    let r = design::run(self.study, self.o, self.obs, k, v, &dir(k));
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    self.obs.design_finished(k, r.as_ref().is_ok_and(|r| r.error.is_none()), n, mine.len());
                    (k.clone(), r.err())
                })
                .collect()
        });
        if self.o.interrupt.is_some_and(|f| f.load(Ordering::SeqCst)) {
            return Err(StudyError::Stopped(format!("{} of {} designs of {stage} finished", ran.iter().filter(|r| r.1.is_none()).count(), ran.len())));
        }
        self.wait_for(stage, &fresh, &dir)?;
        let ran_here: Vec<&String> = ran.iter().map(|(k, _)| k).collect();
        for (k, v) in fresh {
            let result = design::read_result(&dir(&k)).expect("waited for every result");
            let id = self.designs.len();
            self.designs.push(Evaluated { id, stage: stage.to_string(), ran_here: ran_here.contains(&&k), key: k, values: v, result });
        }
        Ok(keyed.iter().map(|(k, _)| self.designs.iter().position(|d| &d.key == k).expect("every key of the batch is known")).collect())
    }

    /// Waits until every design of the batch has its result (other shards write them).
    fn wait_for(&self, stage: &str, fresh: &[(String, Values)], dir: &dyn Fn(&str) -> PathBuf) -> Result<()> {
        let t = Instant::now();
        loop {
            let missing: Vec<&String> = fresh.iter().map(|(k, _)| k).filter(|k| design::read_result(&dir(k)).is_none()).collect();
            let Some(first) = missing.first() else { return Ok(()) };
            let shard = self.o.shard.unwrap_or(Shard { k: 1, n: 1 });
            if t.elapsed().as_secs_f64() > self.o.wait_s || shard.n == 1 {
                return Err(StudyError::Wait { k: shard.k, n: shard.n, waited: t.elapsed().as_secs_f64(), missing: missing.len(), stage: stage.to_string(), first: dir(first).display().to_string() });
            }
            if self.o.interrupt.is_some_and(|f| f.load(Ordering::SeqCst)) {
                return Err(StudyError::Stopped(format!("while waiting for other shards' designs of {stage}")));
            }
            std::thread::sleep(Duration::from_millis(500));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(vars: &str) -> Study {
        let text = format!("{vars}\n[[response]]\nname = \"r\"\njson = \"r.json\"\npointer = \"/r\"\n[doe]\nmethod = \"lhs\"\nsamples = 4\n");
        let file: StudyFile = toml::from_str(&text).unwrap();
        Study { file, path: "s.toml".into(), dir: "/s".into(), model: None, reductions: HashMap::new() }
    }

    /// Sampled values stay inside the bounds, are rounded to the resolution and written with
    /// exactly its decimals; a levels-only variable takes its levels in equal shares of [0, 1].
    #[test]
    fn values_are_bounded_rounded_and_written_at_the_resolution() {
        let s = study("[[variable]]\nname = \"t\"\nmin = 0.025\nmax = 0.030\nresolution = 1e-5\n[[variable]]\nname = \"n\"\nlevels = [2.0, 4.0, 8.0]\n");
        let v = s.values(&[0.0, 0.0]);
        assert_eq!((v.x.clone(), v.text.clone()), (vec![0.025, 2.0], vec!["0.02500".to_string(), "2".into()]));
        let v = s.values(&[1.0, 1.0]);
        assert_eq!((v.x.clone(), v.text.clone()), (vec![0.03, 8.0], vec!["0.03000".to_string(), "8".into()]));
        let v = s.values(&[0.123456, 0.5]);
        assert_eq!((v.text[0].as_str(), v.x[1]), ("0.02562", 4.0));
        // out of [0, 1] (never proposed, but clamped)
        assert_eq!(s.values(&[1.7, -3.0]).x, vec![0.03, 2.0]);
        // the default resolution: 1e-5 of the range as a power of ten (range 0.005 -> 1e-8)
        let d = study("[[variable]]\nname = \"t\"\nmin = 0.025\nmax = 0.030\n");
        assert_eq!(d.values(&[0.5]).text[0], "0.02750000");
        // scaled() inverts values() for range variables
        assert!((s.scaled(&s.values(&[0.4, 0.9]))[0] - 0.4).abs() < 1e-3);
    }
}

//! `flexcut sweep`: the library's parameter grid (`flexcut::sweep`) from the command line: the
//! grid planned and checked, its points run in this process with a progress bar, the table
//! printed (or its JSON) and written; `--merge` joins shard tables. SIGINT/SIGTERM stop the
//! running points at their next step.

use std::path::PathBuf;

use anyhow::{Result, bail};
use flexcut::sweep::{self, Shard, SweepError, SweepOptions, SweepParam};

/// The library's error with the flags the user typed (`param` is `--param`, ...).
fn with_flags(e: SweepError) -> anyhow::Error {
    match e {
        SweepError::Input(m) => anyhow::anyhow!("--{m}"),
        SweepError::Select(e) => anyhow::anyhow!("--param {e}"),
        SweepError::Skip(e) => anyhow::anyhow!("--{e}"),
        SweepError::Missing { what, example } => anyhow::anyhow!("flexcut sweep needs at least one --{what} ({example})"),
        e => e.into(),
    }
}

/// Points done, on a progress bar.
struct Bar(crate::progress::Bar);
impl sweep::SweepObserver for Bar {
    fn point_finished(&self, _point: usize, _ok: bool, done: usize, _total: usize) {
        self.0.set(done as u64);
    }
    fn stop_reason(&self) -> Option<String> {
        crate::signals::received().map(str::to_string)
    }
}

#[allow(clippy::too_many_arguments)]
pub fn sweep(model: PathBuf, params: Vec<String>, metrics: Vec<String>, duration: Option<f64>, out: PathBuf, shard: Option<String>, skip: f64, json: bool) -> Result<()> {
    let params: Vec<SweepParam> = params.iter().map(|p| SweepParam::parse(p)).collect::<Result<_, _>>().map_err(with_flags)?;
    let shard = shard.map(|s| Shard::parse(&s)).transpose().map_err(with_flags)?;
    let plan = sweep::plan(SweepOptions { model, params, metrics, duration, skip, out: out.clone(), shard }).map_err(with_flags)?;
    let (k, n) = shard.map(|s| (s.k, s.n)).unwrap_or((1, 1));
    eprintln!("sweep: {} grid points, this process runs {} ({k}/{n}), {} in parallel", plan.grid_points(), plan.points(), rayon::current_num_threads());
    crate::signals::install();
    let bar = Bar(crate::progress::Bar::new(plan.points() as u64, "sweep"));
    let table = plan.run(Some(crate::signals::flag()), &bar);
    bar.0.finish();
    let table = table.map_err(with_flags)?;
    let (csv, json_path) = table.write(&out)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&table.json())?);
    } else {
        println!("{}", table.csv().trim_end());
    }
    let json_name = json_path.file_name().unwrap_or_default().to_string_lossy().to_string();
    let msg = format!("wrote {} and {json_name} ({} points, {} failed) in {:.1} s", csv.display(), table.rows.len(), table.failed(), table.seconds);
    if json {
        eprintln!("{msg}")
    } else {
        println!("{msg}")
    }
    if table.failed() > 0 {
        bail!("{} grid point(s) failed (see the error column)", table.failed());
    }
    Ok(())
}

/// `flexcut sweep --merge`: shard tables joined into `out`.
pub fn merge(inputs: Vec<PathBuf>, out: PathBuf) -> Result<()> {
    let m = sweep::merge(&inputs).map_err(|e| match e {
        SweepError::Merge(msg) if msg.starts_with("merge:") => anyhow::anyhow!("--{msg}"),
        e => e.into(),
    })?;
    flexcut_fe::write_atomic(&out, m.csv.as_bytes())?;
    println!("merged {} shard files, {} grid points, into {}", m.files.len(), m.points, out.display());
    Ok(())
}

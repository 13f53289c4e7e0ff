//! `flexcut study STUDY.toml`: the library's design study (`flexcut::study`) from the command
//! line: each batch and each finished design on stderr, the best designs and the files
//! written on stdout (or the summary as JSON); SIGINT/SIGTERM stop the running designs, which
//! run again next time.

use std::path::PathBuf;
use std::sync::Mutex;

use anyhow::{Result, bail};
use flexcut::study::{self, StudyOptions};
use flexcut::sweep::Shard;

/// Batches and designs as lines on stderr (a study runs for hours; a line per design stays in
/// a cluster job's log, where a progress bar would not).
struct Lines(Mutex<std::time::Instant>);
impl study::StudyObserver for Lines {
    fn batch(&self, stage: &str, designs: usize, cached: usize) {
        eprintln!("study: {stage}: {designs} new designs, {cached} finished before (reused)");
    }
    fn design_finished(&self, key: &str, ok: bool, done: usize, total: usize) {
        let t = self.0.lock().map(|t| t.elapsed().as_secs_f64()).unwrap_or(0.0);
        eprintln!("study: design {key} {} ({done}/{total}, {t:.0} s)", if ok { "done" } else { "FAILED (see its result.json)" });
    }
    fn stop_signal(&self) -> i32 {
        crate::signals::number().unwrap_or(libc::SIGTERM)
    }
}

#[allow(clippy::too_many_arguments)]
pub fn study(file: PathBuf, out: PathBuf, jobs: Option<usize>, shard: Option<String>, wait: f64, retry_failed: bool, json: bool) -> Result<()> {
    let shard = shard.map(|s| Shard::parse(&s)).transpose().map_err(|e| anyhow::anyhow!("--{e}"))?;
    if !(wait.is_finite() && wait >= 0.0) {
        bail!("--wait {wait}: expected seconds >= 0");
    }
    let s = study::load(&file)?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    if jobs == 0 {
        bail!("--jobs 0: expected at least 1 design at a time");
    }
    crate::signals::install();
    let opts = StudyOptions { file, out: out.clone(), exe: std::env::current_exe()?, jobs, shard, wait_s: wait, retry_failed, interrupt: Some(crate::signals::flag()) };
    let r = study::run(&s, &opts, &Lines(Mutex::new(std::time::Instant::now())))?;
    let Some(o) = &r.outputs else {
        println!("shard {}: ran {} designs in {:.0} s; shard 1 writes the study's tables and report into {}", shard.map(|s| format!("{}/{}", s.k, s.n)).unwrap_or_default(), r.ran(), r.seconds, out.display());
        return Ok(());
    };
    if json {
        let base = o.baseline.map(|i| &r.designs[i]).filter(|b| b.result.error.is_none());
        let one = |d: &study::Evaluated| {
            let responses: serde_json::Map<String, serde_json::Value> = d.result.responses.iter().map(|(n, v)| (n.clone(), serde_json::Value::from(*v))).collect();
            // (x - x_baseline) / |x_baseline| per response
            let relative: Option<serde_json::Map<String, serde_json::Value>> =
                base.map(|b| d.result.responses.iter().filter_map(|(n, v)| b.result.responses.iter().find(|(m, _)| m == n).map(|(_, v0)| (n.clone(), serde_json::Value::from((v - v0) / v0.abs())))).collect());
            serde_json::json!({"design": d.id, "stage": d.stage, "key": d.key, "variables": s.file.variables.iter().zip(&d.values.x).map(|(v, x)| (v.name.clone(), serde_json::Value::from(*x))).collect::<serde_json::Map<_, _>>(), "responses": responses, "relative_to_baseline": relative, "error": d.result.error, "ran_here": d.ran_here})
        };
        let best: serde_json::Map<String, serde_json::Value> = o.best.iter().map(|(n, i)| (n.clone(), (*i).into())).collect();
        // the chosen designs in full, so that a validation case can name their responses by path
        let best_designs: serde_json::Map<String, serde_json::Value> = o.best.iter().map(|(n, i)| (n.clone(), one(&r.designs[*i]))).collect();
        let fits: Vec<serde_json::Value> = o.fits.iter().map(|f| serde_json::json!({"response": f.response, "linear_r2": f.linear_r2, "quadratic_r2": f.quadratic_r2, "quadratic_rms": f.quadratic_rms, "effects": f.effects})).collect();
        let designs: Vec<serde_json::Value> = r.designs.iter().map(one).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"designs": designs, "pareto": o.pareto, "population": r.population, "best": best, "best_designs": best_designs, "compromise": o.compromise, "compromise_design": o.compromise.map(|i| one(&r.designs[i])), "baseline": o.baseline, "baseline_design": o.baseline.map(|i| one(&r.designs[i])), "fits": fits, "ran": r.ran(), "failed": r.failed(), "seconds": r.seconds})
            )?
        );
    } else {
        println!("{} designs ({} run now, {} reused), {} failed; Pareto front: {} designs", r.designs.len(), r.ran(), r.designs.len() - r.ran(), r.failed(), o.pareto.len());
        for (n, i) in &o.best {
            println!("best {n}: design {i}");
        }
        if let Some(c) = o.compromise {
            println!("compromise: design {c}");
        }
        println!("wrote {} files into {} (report.md, study.csv, study.parquet, pareto.csv, plots/) in {:.1} s", o.files.len(), out.display(), r.seconds);
    }
    Ok(())
}

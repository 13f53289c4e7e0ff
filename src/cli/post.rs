//! Post-processing commands: `post` (statistics, spectra, plots and a report of a run's
//! channels) and `fatigue` (stress histories of a flexible body from its modal coordinates,
//! rainflow, Goodman, Miner: damage and life per node, hot spots, a life map).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;

use crate::progress::Phases;
use flexcut::outputs::OutputsError;

/// The library's error with the flags the user typed: `skip` is `--skip`, and allowing
/// incomplete outputs is `--allow-incomplete`.
fn with_flags(e: OutputsError) -> anyhow::Error {
    match e {
        OutputsError::Skip(m) if m.starts_with("skip ") => anyhow::anyhow!("--{m}"),
        e @ OutputsError::Incomplete { .. } => anyhow::anyhow!("{e} (--allow-incomplete)"),
        e => e.into(),
    }
}

#[allow(clippy::too_many_arguments)]
pub fn post(run: PathBuf, channels: Vec<String>, report_dir: Option<PathBuf>, nperseg: usize, skip: f64, allow_incomplete: bool) -> Result<()> {
    let mut phases = Phases::default();
    let t0 = Instant::now();
    let named = !channels.is_empty();
    let r = flexcut::outputs::report(&flexcut::outputs::ReportOptions { run, channels, dir: report_dir, nperseg, skip, allow_incomplete }).map_err(|e| match e {
        OutputsError::Channel(m) if m.starts_with("channel '") && named => anyhow::anyhow!("--{m}"),
        OutputsError::Channel(m) if !named => anyhow::anyhow!("{m} (--channel)"),
        e => with_flags(e),
    })?;
    phases.add("read, statistics, spectra, plots", t0);
    println!("{:<40} {:>12} {:>12} {:>12} {:>14}  peaks", "channel", "mean", "RMS", "peak mean 5%", "variation");
    for c in &r.channels {
        let s = &c.stats;
        let peaks = c.peaks.iter().map(|p| format!("{:.2} Hz ({:.3e})", p.frequency, p.value)).collect::<Vec<_>>().join(", ");
        println!("{:<40} {:>12} {:>12} {:>12} {:>14}  {}", c.channel, format!("{:.4e}", s.mean), format!("{:.4e}", s.rms), format!("{:.4e}", s.peak_mean_5), format!("{:.4}", s.variation), peaks);
    }
    println!("wrote {} ({} channels, {} figures)", r.dir.join("report.md").display(), r.channels.len(), r.figures);
    eprintln!("{}", phases.line());
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub fn fatigue(model_path: PathBuf, run: PathBuf, body: String, material: String, mean: String, top: usize, skip: f64, out: Option<PathBuf>, as_json: bool, allow_incomplete: bool) -> Result<()> {
    let mut phases = Phases::default();
    let t0 = Instant::now();
    let o = flexcut::fatigue::FatigueOptions { model: model_path, run, body: body.clone(), material, mean: mean.clone(), top, skip, out, allow_incomplete };
    let r = flexcut::fatigue::assess(&o).map_err(|e| match e {
        flexcut::fatigue::FatigueError::Input(m) if m.starts_with("body '") || m.starts_with("mean '") => anyhow::anyhow!("--{m}"),
        flexcut::fatigue::FatigueError::Outputs(e) => with_flags(e),
        flexcut::fatigue::FatigueError::NoStressModes(f) => anyhow::anyhow!("the super-element {f} has no stress modes (reduce it without --no-stress)"),
        e => e.into(),
    })?;
    phases.add("read, stress histories, rainflow, damage, write", t0);
    if as_json {
        println!("{}", serde_json::to_string_pretty(&r.summary)?);
        return Ok(());
    }
    println!("fatigue of '{body}' ({} nodes, {} material, {} mean-stress correction) over {:.3} s of {}", r.nodes.len(), r.material.name, mean, r.duration_s, r.csv.display());
    println!("{:>10} {:>36} {:>14} {:>14} {:>14} {:>14}", "node", "position [m]", "damage", "life [rep.]", "life [s]", "max vM [MPa]");
    for n in &r.lowest_life {
        let c = n.position;
        println!("{:>10} {:>36} {:>14.4e} {:>14.4e} {:>14.4e} {:>14.2}", n.node, format!("({:.4}, {:.4}, {:.4})", c[0], c[1], c[2]), n.damage, n.life_repeats(), r.duration_s * n.life_repeats(), n.max_von_mises_pa / 1e6);
    }
    println!("wrote {} and fatigue.json, life_map.png/.svg", r.dir.join("fatigue.csv").display());
    eprintln!("{}", phases.line());
    Ok(())
}

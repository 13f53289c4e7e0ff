//! `flexcut run MODEL_DIR`: the library's end-to-end run of a model directory
//! (`flexcut::run`) with its notes on stderr, the simulation's summary and the system modes
//! printed; SIGINT/SIGTERM are passed on to the running step.

use std::path::PathBuf;

use anyhow::Result;

/// The terminal: notes on stderr, the signal received passed on.
struct Terminal;
impl flexcut::run::RunObserver for Terminal {
    fn note(&mut self, msg: &str) {
        eprintln!("{msg}");
    }
    fn stop_signal(&self) -> i32 {
        crate::signals::number().unwrap_or(libc::SIGTERM)
    }
}

pub fn run(dir: PathBuf, out: PathBuf, duration: Option<f64>, rrd: Option<PathBuf>) -> Result<()> {
    let exe = std::env::current_exe()?;
    crate::signals::install();
    let opts = flexcut::run::RunOptions { exe, dir, out: out.clone(), duration, rrd, interrupt: Some(crate::signals::flag()) };
    let r = flexcut::run::run(&opts, &mut Terminal)?;
    let f: Vec<String> = r.system_modes_hz.iter().take(6).map(|x| format!("{x:.3}")).collect();
    print!("{}", r.simulate);
    println!("system modes [Hz]: {} ...; wrote {}/equilibrium.json, outputs.csv, summary.json, system_modes.json, system_modes.png/.svg", f.join(", "), out.display());
    eprintln!("{}", r.phases.line());
    Ok(())
}

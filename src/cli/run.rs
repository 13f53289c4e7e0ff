//! `flexcut run MODEL_DIR`: a bundled machine model end to end, as its `run.toml` describes:
//! reduce its meshes (skipped when the super-element was made from the same mesh, by its
//! hash, with the same arguments), static equilibrium, the simulation, system modes; outputs
//! in one directory.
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
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::Deserialize;

use crate::progress::Phases;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunFile {
    model: String,
    #[serde(default)]
    reduce: Vec<Reduce>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Reduce {
    mesh: String,
    output: String,
    args: Vec<String>,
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
fn stale(output: &Path, stamp: &Path, mesh_hash: &str, args: &[String]) -> Option<String> {
    if !output.exists() {
        return Some("not made yet".into());
    }
    let Some(made) = std::fs::read_to_string(stamp).ok().and_then(|s| serde_json::from_str::<Made>(&s).ok()) else {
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

use flexcut::process::child;

/// Runs a child to its end and collects its output; a stop request to this process (SIGINT,
/// SIGTERM) is passed on to the child, which closes its files and marks them incomplete.
fn output_forwarding(cmd: &mut Command) -> std::io::Result<std::process::Output> {
    let mut ch = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn()?;
    // both pipes drained while the child runs, so that a full pipe cannot stall it
    let out = drain(ch.stdout.take());
    let err = drain(ch.stderr.take());
    let mut forwarded = false;
    let status = loop {
        if let Some(s) = ch.try_wait()? {
            break s;
        }
        if !forwarded && crate::signals::flag().load(std::sync::atomic::Ordering::SeqCst) {
            crate::signals::forward(&ch);
            forwarded = true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Ok(std::process::Output { status, stdout: out.join().unwrap_or_default(), stderr: err.join().unwrap_or_default() })
}

/// Reads a child's pipe to its end on a thread of its own.
fn drain<R: std::io::Read + Send + 'static>(pipe: Option<R>) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut v = Vec::new();
        if let Some(mut p) = pipe {
            let _ = p.read_to_end(&mut v);
        }
        v
    })
}

fn flexcut(exe: &Path, args: &[String]) -> Result<String> {
    let o = output_forwarding(child(exe).args(args)).with_context(|| format!("starting {}", exe.display()))?;
    eprint!("{}", String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.starts_with("warning") || l.starts_with("note")).map(|l| format!("{l}\n")).collect::<String>());
    if !o.status.success() {
        bail!("flexcut {} failed:\n{}", args.join(" "), String::from_utf8_lossy(&o.stderr));
    }
    Ok(String::from_utf8_lossy(&o.stdout).to_string())
}

pub fn run(dir: PathBuf, out: PathBuf, duration: Option<f64>, rrd: Option<PathBuf>) -> Result<()> {
    let mut phases = Phases::default();
    let file = if dir.is_dir() { dir.join("run.toml") } else { dir.clone() };
    let base = file.parent().unwrap_or(Path::new(".")).to_path_buf();
    let text = std::fs::read_to_string(&file).with_context(|| format!("reading {} (a model directory with a run.toml)", file.display()))?;
    let spec: RunFile = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let exe = std::env::current_exe()?;
    crate::signals::install();
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    for r in &spec.reduce {
        let t = Instant::now();
        let mesh = base.join(&r.mesh);
        let output = base.join(&r.output);
        let m = flexcut_fe::read_mesh(&mesh, &flexcut_fe::ReadOptions::default()).with_context(|| format!("{}: reduce mesh", file.display()))?;
        let stamp = output.with_extension("fxb.source.json");
        match stale(&output, &stamp, &m.hash, &r.args) {
            None => {
                eprintln!("reusing {} (made from {} with hash {}... and the same arguments; file hash checked)", output.display(), mesh.display(), &m.hash[..12.min(m.hash.len())]);
                phases.add(&format!("reduce {} (cached)", r.output), t);
                continue;
            }
            Some(why) if output.exists() => eprintln!("note: {} is reduced again: {why}", output.display()),
            Some(_) => {}
        }
        let mut args = vec!["reduce".to_string(), mesh.display().to_string()];
        args.extend(r.args.iter().cloned());
        args.extend(["-o".to_string(), output.display().to_string()]);
        eprintln!("reducing {} -> {}", mesh.display(), output.display());
        flexcut(&exe, &args)?;
        let fxb_sha256 = file_sha256(&output).with_context(|| format!("reading back {}", output.display()))?;
        let made = Made { mesh_hash: m.hash.clone(), args: r.args.clone(), fxb_sha256 };
        flexcut_fe::write_atomic(&stamp, serde_json::to_string_pretty(&made)?.as_bytes())?;
        phases.add(&format!("reduce {}", r.output), t);
    }
    let model = base.join(&spec.model).display().to_string();
    let t = Instant::now();
    let eq = flexcut(&exe, &["equilibrium".into(), model.clone(), "--json".into()])?;
    flexcut_fe::write_atomic(&out.join("equilibrium.json"), eq.as_bytes())?;
    phases.add("equilibrium", t);
    let t = Instant::now();
    let mut args = vec!["simulate".to_string(), model.clone(), "--out".into(), out.display().to_string()];
    if let Some(d) = duration {
        args.extend(["--duration".into(), d.to_string()]);
    }
    if let Some(r) = &rrd {
        args.extend(["--rrd".into(), r.display().to_string()]);
    }
    let sim = flexcut(&exe, &args)?;
    phases.add("simulate", t);
    let t = Instant::now();
    let modes = flexcut(&exe, &["system-modes".into(), model.clone(), "--json".into(), "--plot".into(), out.join("system_modes").display().to_string()])?;
    flexcut_fe::write_atomic(&out.join("system_modes.json"), modes.as_bytes())?;
    phases.add("system modes", t);
    let v: serde_json::Value = serde_json::from_str(&modes)?;
    let f: Vec<String> = v["frequencies_hz"].as_array().map(|a| a.iter().take(6).map(|x| format!("{:.3}", x.as_f64().unwrap_or(f64::NAN))).collect()).unwrap_or_default();
    print!("{sim}");
    println!("system modes [Hz]: {} ...; wrote {}/equilibrium.json, outputs.csv, summary.json, system_modes.json, system_modes.png/.svg", f.join(", "), out.display());
    eprintln!("{}", phases.line());
    Ok(())
}

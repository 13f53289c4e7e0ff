//! Long runs (issue 17): the bundled EBZ75 roadheader and the surface miner cut for 60 s
//! (`flexcut run models/<m> --duration 60`), and the cost of every stretch of the run is read
//! from its `summary.json` (`solver.timeline`): whether a run gets dearer as it goes, how many
//! steps it halves, and how much energy the integrator added or removed.
//!
//! `cargo bench --bench long_run` (about 10 min on 2 cores; `FLEXCUT_LONG_RUN_S` sets the
//! simulated time, `FLEXCUT_LONG_RUN_MODELS` a comma-separated subset). It writes its section
//! of `docs/performance.md` (between the `long_run` markers) with the date and the machine,
//! and the raw figures to `$CARGO_TARGET_DIR/long_run.json`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde_json::Value;

#[path = "support/perf_doc.rs"]
mod perf_doc;

struct Figures {
    model: String,
    simulated: f64,
    wall: f64,
    summary: Value,
}

fn run_model(model: &str, seconds: f64, out: &Path) -> Figures {
    let t = Instant::now();
    let status = Command::new(env!("CARGO_BIN_EXE_flexcut")).current_dir(perf_doc::root()).args(["run", &format!("models/{model}"), "--duration", &seconds.to_string(), "--out"]).arg(out).status().expect("flexcut runs");
    assert!(status.success(), "flexcut run models/{model} --duration {seconds} failed");
    let wall = t.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    Figures { model: model.into(), simulated: seconds, wall, summary: serde_json::from_str(&text).expect("summary.json is JSON") }
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Wall seconds per simulated second over the stretches whose end lies in (a, b] of the run.
fn cost(timeline: &[Value], a: f64, b: f64) -> (f64, f64) {
    let (mut wall, mut span, mut fact, mut t_prev) = (0.0, 0.0, 0.0, 0.0);
    for iv in timeline {
        let t = num(&iv["t_end_s"]);
        if t > a + 1e-9 && t <= b + 1e-9 {
            wall += num(&iv["wall_s"]);
            fact += num(&iv["factorizations"]);
            span += t - t_prev;
        }
        t_prev = t;
    }
    (wall / span.max(1e-12), fact / span.max(1e-12))
}

fn section(figs: &[Figures]) -> String {
    let mut s = String::from("One `flexcut run` at a time (the simulation on one thread).\n\n");
    s.push_str("| model | simulated | steps | halved steps | Newton iterations | factorisations | wall (simulate) | wall per simulated s: first fifth / last fifth | factorisations per simulated s: first / last fifth | energy added by the integrator / throughput |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for f in figs {
        let sv = &f.summary["solver"];
        let tl = sv["timeline"].as_array().cloned().unwrap_or_default();
        let d = f.simulated;
        let (c0, f0) = cost(&tl, 0.0, d / 5.0);
        let (c1, f1) = cost(&tl, 4.0 * d / 5.0, d);
        let e = &f.summary["energy"];
        s.push_str(&format!(
            "| {} | {} s | {} | {} | {} | {} | {:.0} s ({:.0} s with reduction and modes) | {:.2} s / {:.2} s | {:.0} / {:.0} | {:+.2e} |\n",
            f.model,
            d,
            sv["steps"],
            sv["rejected_steps"],
            sv["newton_iterations"],
            sv["factorizations"],
            num(&sv["wall_seconds"]),
            f.wall,
            c0,
            c1,
            f0,
            f1,
            num(&e["numerical_share"])
        ));
    }
    s.push_str("\nCost per stretch of simulated time (`solver.timeline` of each run's summary.json):\n\n");
    for f in figs {
        s.push_str(&format!("- {}: ", f.model));
        let tl = f.summary["solver"]["timeline"].as_array().cloned().unwrap_or_default();
        let parts: Vec<String> = tl.iter().step_by((tl.len() / 10).max(1)).map(|iv| format!("{:.0} s: {:.2} s wall, {} halved, {} factorisations", num(&iv["t_end_s"]), num(&iv["wall_s"]), iv["rejected_steps"], iv["factorizations"])).collect();
        s.push_str(&parts.join("; "));
        s.push('\n');
    }
    s
}

fn main() {
    // `cargo bench` passes `--bench`; a `cargo test --benches` run only checks that this builds
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let seconds: f64 = std::env::var("FLEXCUT_LONG_RUN_S").ok().and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let models = std::env::var("FLEXCUT_LONG_RUN_MODELS").unwrap_or_else(|_| "ebz75,surface_miner".into());
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mut figs = Vec::new();
    for m in models.split(',').map(str::trim).filter(|m| !m.is_empty()) {
        eprintln!("long_run: {m}, {seconds} s simulated");
        figs.push(run_model(m, seconds, &dir.path().join(m)));
    }
    let text = section(&figs);
    println!("{text}");
    perf_doc::write_section("long_run", "Long runs (`cargo bench --bench long_run`)", &text);
    let json: Vec<Value> = figs.iter().map(|f| serde_json::json!({"model": f.model, "simulated_s": f.simulated, "wall_s": f.wall, "solver": f.summary["solver"], "energy": f.summary["energy"]})).collect();
    let out = PathBuf::from(std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into())).join("long_run.json");
    let tmp = out.with_extension("json.tmp");
    if std::fs::write(&tmp, serde_json::to_string_pretty(&json).unwrap()).is_ok() {
        std::fs::rename(&tmp, &out).ok();
    }
}

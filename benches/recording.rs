//! What a Rerun recording costs (issue 7): the default machine run (models/demo_boom: 2 s,
//! 1 ms steps, 500 output samples/s, the flexible arm's 6 020-node surface, 40 picks, the
//! carved rock face, 12 rollers) without a recording, with one at every output sample, and
//! with the scene at every 10th sample (`--rrd-every 10`). Each iteration is a whole run from
//! the static equilibrium, as `flexcut simulate` does it; the recording's share is the
//! difference of the means. File sizes are printed and written to
//! `$CARGO_TARGET_DIR/recording.json`; README.md quotes them. Run:
//! `cargo bench --bench recording`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "support/perf_doc.rs"]
mod perf_doc;

use criterion::Criterion;
use flexcut_dynamics::{Integrator, Recorder, State, System, initial, run, statics};

/// One run of the model; with `rrd`, a recording with the scene at every `every`-th output
/// sample. Returns the file size [bytes] (0 without a recording).
fn simulate(model: &flexcut_model::Model, rrd: Option<(&Path, usize)>) -> u64 {
    let sys = System::new(model);
    let s = &model.solver;
    let mut integ = Integrator::new(&sys, s.rho_inf);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut integ.ws).unwrap();
    statics::equilibrium(&sys, &mut st, &mut integ.ws).unwrap();
    initial::accelerations(&sys, &mut st, &mut integ.ws).unwrap();
    let mut rec = Recorder::new(&sys);
    let mut r = rrd.map(|(p, every)| flexcut_rerun::Recording::create(p, model, "bench", flexcut_rerun::Options { every, ..Default::default() }).unwrap());
    if let Some(r) = r.as_mut() {
        r.set_channels(&rec);
    }
    run(&mut integ, &mut st, s.duration, s.step, s.output_interval, &mut |st, ws| {
        rec.sample(&sys, st, ws);
        if let Some(r) = r.as_mut() {
            r.frame(&sys, st, ws).unwrap();
        }
    })
    .unwrap();
    match r {
        Some(mut r) => {
            r.series(&rec).unwrap();
            r.finish().unwrap().bytes
        }
        None => 0,
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args().warm_up_time(Duration::from_secs(1)).sample_size(10).measurement_time(Duration::from_secs(20));
    let dir = tempfile::tempdir().unwrap();
    let model_path = common::readme_job(dir.path());
    let model = flexcut::load_model(&model_path).unwrap();
    let cases: [(&str, Option<usize>); 3] = [("no recording", None), ("--rrd (every sample)", Some(1)), ("--rrd --rrd-every 10", Some(10))];
    let mut rows = Vec::new();
    let mut g = c.benchmark_group("recording");
    for (name, every) in cases {
        let path = dir.path().join(format!("run_{}.rrd", every.unwrap_or(0)));
        let mut total = Duration::ZERO;
        let mut count = 0u32;
        let mut bytes = 0;
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let t = Instant::now();
                for _ in 0..iters {
                    bytes = simulate(&model, every.map(|e| (path.as_path(), e)));
                }
                let e = t.elapsed();
                total += e;
                count += iters as u32;
                e
            })
        });
        rows.push((name, total.as_secs_f64() / count.max(1) as f64, bytes));
    }
    g.finish();
    let base = rows[0].1;
    let mut table = String::from("| run (demo machine, 2 s simulated) | mean wall time | recording's share of the run | file size |\n|---|---|---|---|\n");
    let mut json = Vec::new();
    for (name, t, bytes) in &rows {
        let share = (t - base) / t;
        table.push_str(&format!("| {name} | {t:.2} s | {:.0} % | {:.1} MB |\n", 100.0 * share, *bytes as f64 / 1e6));
        json.push(serde_json::json!({"case": name, "seconds": t, "added_fraction_of_run": (t - base) / base, "share_of_run": share, "bytes": bytes}));
    }
    println!("\n{table}");
    // `cargo bench` passes --bench; a `cargo test --benches` run only checks that it runs
    if std::env::args().any(|a| a == "--bench") {
        let body = format!(
            "The demo-boom job (2 s simulated, 1 001 output samples at 500 Hz) from its static equilibrium, mean of the criterion samples; the scene holds the arm's surface twice (true scale and amplified), the picks, the carved rock face, the rollers and the joint frames, plus every time series.\n\n{table}\nThe cost is the flexible surface: per frame its vertex positions, their von Mises colours and the file writer's compression. For long runs use `--rrd-every` (the time series are never decimated)."
        );
        perf_doc::write_section("recording", "Recordings (`cargo bench --bench recording`)", &body);
    }
    let out = PathBuf::from(std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into())).join("recording.json");
    let tmp = out.with_extension("json.tmp");
    if std::fs::write(&tmp, serde_json::to_string_pretty(&json).unwrap()).is_ok() {
        std::fs::rename(&tmp, &out).ok();
    }
    c.final_summary();
}

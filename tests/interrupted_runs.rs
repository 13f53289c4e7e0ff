//! Runs that are stopped (SIGINT, SIGTERM) or killed (SIGKILL) halfway (issue 17): the outputs
//! written so far are closed and readable, the directory says it is incomplete, `post` refuses
//! it unless asked, and `flexcut run` passes a stop on to its simulation instead of orphaning
//! it.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A pendulum that would run for 10^4 s (10^7 steps): only a signal ends it in a test.
fn long_pendulum(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::root().join("tests/models/pendulum.urdf")).unwrap().replace(r#"duration="2""#, r#"duration="1e4" output_rate="100""#);
    assert!(text.contains("1e4"));
    let p = dir.join("pendulum.urdf");
    std::fs::write(&p, text).unwrap();
    p
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: a pid this test spawned
    unsafe {
        libc::kill(child.id() as libc::pid_t, sig);
    }
}

/// Waits until the run has written its header and some samples.
fn wait_for_samples(csv: &Path) {
    let t = Instant::now();
    while std::fs::read_to_string(csv).map(|s| s.lines().count()).unwrap_or(0) < 600 {
        assert!(t.elapsed() < Duration::from_secs(60), "no samples in {} after 60 s", csv.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Every line of outputs.csv has the header's number of fields and parses.
fn check_csv(csv: &Path) -> usize {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let n = lines.next().unwrap().split(',').count();
    let mut rows = 0;
    for (i, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), n, "line {} of {}: {} fields, the header has {n}", i + 2, csv.display(), f.len());
        assert!(f.iter().all(|x| x.parse::<f64>().is_ok()), "line {}: {l}", i + 2);
        rows += 1;
    }
    rows
}

fn no_temporary_files(dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).filter(|n| n.contains(".tmp") || n.ends_with(".partial")).collect();
    assert!(left.is_empty(), "temporary files left in {}: {left:?}", dir.display());
}

fn flexcut(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).output().unwrap()
}

#[test]
fn a_run_stopped_by_sigint_closes_its_files_and_says_it_did_not_complete() {
    let dir = tempfile::tempdir().unwrap();
    let model = long_pendulum(dir.path());
    let out = dir.path().join("out");
    let ch = spawn(&["simulate", model.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    wait_for_samples(&out.join("outputs.csv"));
    signal(&ch, libc::SIGINT);
    let o = ch.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a stopped run exits with an error");
    assert!(err.contains("stopped by SIGINT at t = ") && err.contains("\"completed\": false"), "{err}");
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert!(s["status"].as_str().unwrap().starts_with("stopped by SIGINT"), "{}", s["status"]);
    // the samples so far are all there, each line whole
    let rows = check_csv(&out.join("outputs.csv"));
    assert_eq!(rows as u64, s["samples"].as_u64().unwrap());
    assert!(s["solver"]["steps"].as_u64().unwrap() > 0);
    no_temporary_files(&out);
    // post refuses the directory, and says how to use it anyway
    let p = flexcut(&["post", out.to_str().unwrap()]);
    let perr = String::from_utf8_lossy(&p.stderr);
    assert!(!p.status.success() && perr.contains("did not complete") && perr.contains("--allow-incomplete") && perr.contains("summary.json"), "{perr}");
    assert!(!out.join("report").exists(), "a refused post writes nothing");
    let p = flexcut(&["post", out.to_str().unwrap(), "--allow-incomplete", "--channel", "pivot.q [rad]"]);
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
}

#[test]
fn a_killed_run_leaves_a_directory_that_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let model = long_pendulum(dir.path());
    let out = dir.path().join("out");
    // an earlier complete run in the same directory
    std::fs::create_dir_all(&out).unwrap();
    let mut ch = spawn(&["simulate", model.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    wait_for_samples(&out.join("outputs.csv"));
    signal(&ch, libc::SIGKILL);
    ch.wait().unwrap();
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert!(s["status"].as_str().unwrap().contains("killed"), "{}", s["status"]);
    // the blocks written so far are whole lines (the last one may be cut by the kill)
    let text = std::fs::read_to_string(out.join("outputs.csv")).unwrap();
    assert!(text.lines().count() > 500);
    let p = flexcut(&["post", out.to_str().unwrap()]);
    assert!(!p.status.success() && String::from_utf8_lossy(&p.stderr).contains("did not complete"));
}

/// `flexcut run` asked to stop (SIGTERM to its own process, not the group) stops its
/// simulation, which closes its files; nothing keeps running.
#[test]
fn run_passes_a_stop_on_to_its_simulation() {
    let dir = tempfile::tempdir().unwrap();
    long_pendulum(dir.path());
    std::fs::write(dir.path().join("run.toml"), "model = \"pendulum.urdf\"\n").unwrap();
    let out = dir.path().join("out");
    let ch = spawn(&["run", dir.path().to_str().unwrap(), "--out", out.to_str().unwrap()]);
    wait_for_samples(&out.join("outputs.csv"));
    signal(&ch, libc::SIGTERM);
    let t = Instant::now();
    let o = ch.wait_with_output().unwrap();
    assert!(t.elapsed() < Duration::from_secs(30), "run took {:?} to stop", t.elapsed());
    assert!(!o.status.success());
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert!(s["status"].as_str().unwrap().starts_with("stopped by SIGTERM"), "{}", s["status"]);
    check_csv(&out.join("outputs.csv"));
    // no simulate of this output directory is left running
    std::thread::sleep(Duration::from_millis(200));
    let needle = out.to_str().unwrap();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            assert!(!(cmd.contains("simulate") && cmd.contains(needle)), "still running: {cmd}");
        }
    }
}

/// A sweep's points run in the sweep's own process: a stop reaches every running point,
/// which closes its files; the table is still written, each stopped row saying by what.
#[test]
fn a_sweep_stopped_by_sigterm_closes_its_points_and_writes_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let model = long_pendulum(dir.path());
    let out = dir.path().join("sweep");
    let ch = spawn(&["sweep", model.to_str().unwrap(), "--param", "solver.step=1e-3,2e-3", "--metric", "pivot.q [rad]", "--out", out.to_str().unwrap()]);
    wait_for_samples(&out.join("point_00000/outputs.csv"));
    wait_for_samples(&out.join("point_00001/outputs.csv"));
    signal(&ch, libc::SIGTERM);
    let t = Instant::now();
    let o = ch.wait_with_output().unwrap();
    assert!(t.elapsed() < Duration::from_secs(30), "sweep took {:?} to stop", t.elapsed());
    assert!(!o.status.success());
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
    for (p, row) in ["point_00000", "point_00001"].iter().zip(table.lines().skip(1)) {
        assert!(row.contains("stopped by SIGTERM"), "{row}");
        let s = summary(&out.join(p));
        assert_eq!(s["completed"], false);
        assert!(s["status"].as_str().unwrap().starts_with("stopped by SIGTERM"), "{}", s["status"]);
        check_csv(&out.join(p).join("outputs.csv"));
        no_temporary_files(&out.join(p));
    }
}

/// The numbers of a run, from its summary: what a resumed run must reproduce exactly.
fn run_numbers(s: &serde_json::Value) -> (serde_json::Value, serde_json::Value, serde_json::Value, serde_json::Value) {
    (s["solver"]["steps"].clone(), s["solver"]["newton_iterations"].clone(), s["energy"]["numerical_j"].clone(), s["energy"]["work_j"].clone())
}

fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// `simulate --resume` continues from the checkpoint: outputs.csv is byte for byte that of a
/// run that was never stopped, and so are the step and Newton counts and the energy accounts.
/// The demo boom has every kind of saved state: a flexible arm, cylinder pressures, track
/// contact, and the rock its cutting head carves (an element history).
#[test]
fn a_resumed_run_writes_what_an_uninterrupted_run_writes() {
    let dir = tempfile::tempdir().unwrap();
    // the demo boom with its arm reduced into the temporary directory (a clean clone has no
    // arm.fxb: it is made by the documented reduce command)
    let model = common::readme_job(dir.path());
    let m = model.to_str().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    ok(&flexcut(&["simulate", m, "--duration", "1.0", "--checkpoint-every", "0.4", "--out", a.to_str().unwrap()]));
    // the same run ended at 0.8 s, on its second checkpoint (a run stopped between checkpoints,
    // whose later rows the resumed run drops, is the SIGINT test below)
    ok(&flexcut(&["simulate", m, "--duration", "0.8", "--checkpoint-every", "0.4", "--out", b.to_str().unwrap()]));
    let err = ok(&flexcut(&["simulate", m, "--duration", "1.0", "--checkpoint-every", "0.4", "--out", b.to_str().unwrap(), "--resume"]));
    assert!(err.contains("from its checkpoint at t = 0.800000 s"), "{err}");
    let (ta, tb) = (std::fs::read(a.join("outputs.csv")).unwrap(), std::fs::read(b.join("outputs.csv")).unwrap());
    assert!(ta == tb, "outputs.csv differs after the resume ({} vs {} bytes)", ta.len(), tb.len());
    let (sa, sb) = (summary(&a), summary(&b));
    assert_eq!(sb["completed"], true);
    assert_eq!(run_numbers(&sa), run_numbers(&sb));
    assert_eq!(sb["checkpoints"]["resumed_from_s"], 0.8);
    no_temporary_files(&b);
    // a finished run continues too (to a longer duration), from its last checkpoint at its end
    let err = ok(&flexcut(&["simulate", m, "--duration", "1.2", "--checkpoint-every", "0.4", "--out", a.to_str().unwrap(), "--resume"]));
    assert!(err.contains("at t = 1.000000 s"), "{err}");
    assert_eq!(check_csv(&a.join("outputs.csv")), 601);
}

/// A run stopped by SIGINT at an arbitrary moment resumes to the numbers of the run that was
/// never stopped.
#[test]
fn a_run_stopped_by_sigint_resumes_to_the_uninterrupted_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let model = long_pendulum(dir.path());
    let m = model.to_str().unwrap();
    let out = dir.path().join("out");
    let ch = spawn(&["simulate", m, "--out", out.to_str().unwrap(), "--checkpoint-every", "1"]);
    // enough samples that a checkpoint (every 1 s = 100 samples) was written
    wait_for_samples(&out.join("outputs.csv"));
    signal(&ch, libc::SIGINT);
    ch.wait_with_output().unwrap();
    let stopped = summary(&out);
    let t_stop = stopped["solver"]["timeline"].as_array().unwrap().last().unwrap()["t_end_s"].as_f64().unwrap();
    assert!(t_stop >= 5.0, "stopped at {t_stop} s");
    let t_end = format!("{}", t_stop.ceil() + 2.0);
    ok(&flexcut(&["simulate", m, "--out", out.to_str().unwrap(), "--checkpoint-every", "1", "--duration", &t_end, "--resume"]));
    let whole = dir.path().join("whole");
    ok(&flexcut(&["simulate", m, "--out", whole.to_str().unwrap(), "--checkpoint-every", "1", "--duration", &t_end]));
    assert!(std::fs::read(out.join("outputs.csv")).unwrap() == std::fs::read(whole.join("outputs.csv")).unwrap(), "outputs.csv differs after the resume");
    assert_eq!(run_numbers(&summary(&out)), run_numbers(&summary(&whole)));
}

/// A checkpoint is used only for the run it belongs to: a changed model, a damaged file, another
/// step or a duration that ends before it are refused with the reason, and the outputs are left
/// as they were.
#[test]
fn resume_refuses_a_checkpoint_that_does_not_belong_to_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("pendulum.urdf");
    std::fs::copy(common::root().join("tests/models/pendulum.urdf"), &model).unwrap();
    let (m, out) = (model.to_str().unwrap(), dir.path().join("out"));
    let o = out.to_str().unwrap();
    ok(&flexcut(&["simulate", m, "--out", o, "--duration", "1", "--checkpoint-every", "0.5"]));
    let csv = std::fs::read(out.join("outputs.csv")).unwrap();
    let refused = |args: &[&str], want: &str| {
        let r = flexcut(args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success() && err.contains(want), "{args:?}: expected '{want}' in: {err}");
        assert!(std::fs::read(out.join("outputs.csv")).unwrap() == csv, "{args:?} changed outputs.csv");
        no_temporary_files(&out);
    };
    refused(&["simulate", m, "--out", o, "--duration", "1", "--resume"], "duration 1 s: the checkpoint");
    refused(&["simulate", m, "--out", o, "--duration", "2", "--step", "5e-4", "--resume"], "resume it with the same step");
    refused(&["simulate", m, "--out", o, "--checkpoint-every=-1", "--resume"], "--checkpoint-every -1");
    refused(&["simulate", m, "--out", dir.path().join("none").to_str().unwrap(), "--duration", "2", "--resume"], "cannot read the checkpoint");
    // one byte of the state changed
    let ck = out.join("checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();
    let mut bad = good.clone();
    let k = bad.len() / 2;
    bad[k] ^= 0x10;
    std::fs::write(&ck, &bad).unwrap();
    refused(&["simulate", m, "--out", o, "--duration", "2", "--resume"], "checksum does not match");
    std::fs::write(&ck, &good[..good.len() - 40]).unwrap();
    refused(&["simulate", m, "--out", o, "--duration", "2", "--resume"], "checksum does not match");
    std::fs::write(&ck, &good).unwrap();
    // the model edited since (a changed length)
    let text = std::fs::read_to_string(&model).unwrap();
    std::fs::write(&model, text.replacen("<robot", "<!-- edited -->\n<robot", 1)).unwrap();
    refused(&["simulate", m, "--out", o, "--duration", "2", "--resume"], "other contents");
    std::fs::write(&model, text).unwrap();
    ok(&flexcut(&["simulate", m, "--out", o, "--duration", "2", "--resume"]));
}

/// Rewrites a checkpoint's header through `edit` (as JSON) with the library's own reader and
/// writer, so the file stays valid (length line, checksum).
fn edit_checkpoint(path: &Path, edit: &dyn Fn(&mut serde_json::Value)) {
    let header = flexcut::checkpoint::read(path).unwrap();
    let histories = header.checkpoint.histories.clone();
    let mut v = serde_json::to_value(&header).unwrap();
    edit(&mut v);
    let mut header: flexcut::checkpoint::Header = serde_json::from_value(v).unwrap();
    header.checkpoint.histories = histories;
    flexcut::checkpoint::write(path, header).unwrap();
}

/// Regression (found by the checkpoint fuzzer): a checkpoint whose energy accounts held one
/// source less than the model panicked with "index out of bounds" in the first step; it is
/// refused, as is one whose sample count does not fit its time.
#[test]
fn regression_a_checkpoint_with_fewer_energy_sources_panicked() {
    let dir = tempfile::tempdir().unwrap();
    let model = common::root().join("tests/models/pendulum.urdf");
    let (m, out) = (model.to_str().unwrap(), dir.path().join("out"));
    let o = out.to_str().unwrap();
    ok(&flexcut(&["simulate", m, "--out", o, "--duration", "0.5", "--checkpoint-every", "0.25"]));
    let ck = out.join("checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();
    edit_checkpoint(&ck, &|h| {
        for k in ["sources", "work", "force"] {
            h["checkpoint"]["energy"][k].as_array_mut().unwrap().pop();
        }
    });
    let r = flexcut(&["simulate", m, "--out", o, "--duration", "1", "--resume"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("does not fit this model") && err.contains("energy accounts hold"), "{err}");
    std::fs::write(&ck, &good).unwrap();
    edit_checkpoint(&ck, &|h| {
        h["checkpoint"]["cursor"]["n_out"] = 3.into();
        h["samples"] = 3.into();
    });
    let r = flexcut(&["simulate", m, "--out", o, "--duration", "1", "--resume"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.code() == Some(1) && err.contains("not at the checkpoint's t"), "{err}");
}

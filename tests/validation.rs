//! `flexcut validate`: the bundled suite's fast subset passes (cargo test runs it), a failing
//! case fails the run, a known gap that passes is reported for promotion, a malformed case
//! is an error naming its file.

use std::path::Path;
use std::process::Command;

mod common;
use common::root;

fn validate(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_flexcut")).arg("validate").args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stdout).to_string(), String::from_utf8_lossy(&o.stderr).to_string())
}

#[test]
fn the_fast_suite_passes_and_reports_its_known_gaps() {
    let dir = tempfile::tempdir().unwrap();
    let suite = root().join("validation");
    let (code, out, err) = validate(&["--fast", "--dir", suite.to_str().unwrap(), "--report", dir.path().to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    for case in ["astm_e1049_rainflow", "cantilever_hex20", "locked_cylinder_stiffness", "locked_cylinder_frequency", "track_weight", "study002_swing_cylinder"] {
        assert!(out.lines().any(|l| l.starts_with(case) && l.ends_with("pass")), "{case}:\n{out}");
    }
    assert!(!out.contains("FAIL") && !out.contains("ERROR"), "{out}");
    let report = std::fs::read_to_string(dir.path().join("validation.md")).unwrap();
    assert!(report.contains("| astm_e1049_rainflow | cycles of range 4 |"));
    assert!(dir.path().join("cantilever_hex20.png").exists() && dir.path().join("cantilever_hex20.svg").exists());
    // known gaps: the EBZ230 bench cases run (models/ebz230_bench) and stay far from the
    // published loads; the slow runnable ones (platform mass, EBZ75 stresses and head
    // accelerations, surface-miner modes) have their own tests (gyration_platform.rs,
    // ebz75.rs, surface_miner.rs)
    let gaps = ["study000_bench_peak_loads", "study000_valve_sweeps"];
    let mut args = gaps.to_vec();
    args.extend_from_slice(&["--dir", suite.to_str().unwrap()]);
    let (code, out, _) = validate(&args);
    assert_eq!(code, 0, "{out}");
    let summary = out.lines().last().unwrap();
    assert!(summary.contains("2 cases: 0 pass, 0 fail, 0 error, 2 known gaps (2 run, 0 not run)"), "{summary}");
    let (_, list, _) = validate(&["--list", "--dir", suite.to_str().unwrap()]);
    assert!(list.contains("study002_ebz75_platform") && list.contains("known-gap"));
}

fn case(dir: &Path, name: &str, text: &str) {
    std::fs::create_dir_all(dir.join(name)).unwrap();
    std::fs::write(dir.join(name).join("case.toml"), text).unwrap();
    std::fs::write(dir.join(name).join("h.txt"), "0 2 0 2 0").unwrap();
}

#[test]
fn failing_cases_fail_the_run_and_passing_gaps_are_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let body = |expected: &str, published: f64| {
        format!(
            "title = \"t\"\nsource = \"s\"\nexpected = \"{expected}\"\nreason = \"r\"\n[run]\nargs = [\"rainflow\", \"{{case}}/h.txt\", \"--json\"]\n[[check]]\nquantity = \"cycles of range 2\"\nvalue = [\"histogram\", 0, \"count\"]\npublished = {published}\ntolerance = 1e-9\nwhy = \"exact\"\n"
        )
    };
    // 0 2 0 2 0: two full cycles of range 2 (four half ranges)
    case(dir.path(), "wrong", &body("pass", 3.0));
    let (code, out, err) = validate(&["--dir", dir.path().to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("FAIL") && err.contains("1 validation case(s) failed"), "{out}{err}");
    std::fs::remove_dir_all(dir.path().join("wrong")).unwrap();
    case(dir.path(), "gap", &body("known-gap", 2.0));
    let (code, out, _) = validate(&["--dir", dir.path().to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(out.contains("known gap, now passes") && out.contains("1 known gaps now passing"), "{out}");
    // a known gap without its reason is refused, naming the file
    case(dir.path(), "bad", "title = \"t\"\nsource = \"s\"\nexpected = \"known-gap\"\n[[check]]\nquantity = \"q\"\npublished = 1.0\ntolerance = 0.1\nwhy = \"w\"\n");
    let (code, out, _) = validate(&["--dir", dir.path().to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(out.contains("bad") && out.contains("needs a reason"), "{out}");
    let (code, _, err) = validate(&["nope", "--dir", dir.path().to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("no validation case 'nope'"));
}

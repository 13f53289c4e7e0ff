//! `flexcut study`: a cantilever section study whose Pareto front is known in closed form, its
//! cache (a repeated study runs nothing; more generations run only the new designs), an
//! interrupted study resumed, and a failing design recorded without stopping the study.

use std::path::{Path, PathBuf};
use std::process::Command;

fn flexcut(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).output().unwrap()
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/examples/study")
}

fn json_run(study: &Path, out: &Path) -> serde_json::Value {
    let o = flexcut(&["study", study.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json", "--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The study with its mesh-free pipeline copied next to a changed study file.
fn study_copy(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    std::fs::copy(example().join("beam.py"), dir.join("beam.py")).unwrap();
    let text = std::fs::read_to_string(example().join("cantilever.toml")).unwrap();
    let p = dir.join("cantilever.toml");
    std::fs::write(&p, edit(text)).unwrap();
    p
}

/// Closed form (docs/examples/study/cantilever.toml): with A = m / (rho L), the least root
/// stress of any section of that mass is 6 F L / (A h1) when A >= b0 h1, else 6 F L b0 / A^2.
fn front_stress(mass: f64) -> f64 {
    let (rho, l, f, b0, h1) = (7850.0, 1.0, 1.0e4, 0.02, 0.12);
    let a = mass / (rho * l);
    if a >= b0 * h1 { 6.0 * f * l / (a * h1) } else { 6.0 * f * l * b0 / (a * a) }
}

/// The inverted generational distance of `found` (mass, stress) to the closed-form front: the
/// mean, over 200 front points evenly spaced in mass, of the distance to the nearest design,
/// both objectives scaled by the front's ranges (Coello and Reyes Sierra 2004's measure).
fn igd(found: &[(f64, f64)]) -> f64 {
    let (m0, m1) = (7850.0 * 0.02 * 0.04, 7850.0 * 0.06 * 0.12);
    let (s_hi, s_lo) = (front_stress(m0), front_stress(m1));
    (0..200)
        .map(|k| {
            let m = m0 + (m1 - m0) * k as f64 / 199.0;
            let s = front_stress(m);
            found.iter().map(|(a, b)| (((a - m) / (m1 - m0)).powi(2) + ((b - s) / (s_hi - s_lo)).powi(2)).sqrt()).fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / 200.0
}

#[test]
fn a_cantilever_study_finds_the_closed_form_pareto_front() {
    let d = tempfile::tempdir().unwrap();
    let v = json_run(&example().join("cantilever.toml"), d.path());
    let designs = v["designs"].as_array().unwrap();
    let pareto: Vec<usize> = v["pareto"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect();
    assert!(pareto.len() >= 20, "{} designs on the front", pareto.len());
    let resp = |i: usize, n: &str| designs[i]["responses"][n].as_f64().unwrap();
    let pts = |ids: &[usize]| ids.iter().map(|&i| (resp(i, "mass"), resp(i, "stress"))).collect::<Vec<_>>();
    // no front design below the closed-form front, and the median one within 2 % above it
    // (measured 1.5 %: designs that an early generation left in a gap of the final population
    // stay on the front of all designs until a later one dominates them)
    let mut excess: Vec<f64> = pts(&pareto).iter().map(|(m, s)| s / front_stress(*m) - 1.0).collect();
    excess.sort_by(f64::total_cmp);
    assert!(excess[0] > -1e-9, "a design below the closed-form front: {}", excess[0]);
    assert!(excess[excess.len() / 2] < 0.02, "median front design {:.2} % above the closed-form front", 100.0 * excess[excess.len() / 2]);
    // inverted generational distance to 200 points of the closed-form front (objectives scaled
    // by its ranges): 0.0097 measured after 15 generations; the front of the design of
    // experiments alone is at least three times farther
    let doe: Vec<usize> = (0..designs.len()).filter(|&i| designs[i]["stage"] == "doe").collect();
    let doe_front: Vec<usize> =
        doe.iter().copied().filter(|&i| !doe.iter().any(|&j| resp(j, "mass") <= resp(i, "mass") && resp(j, "stress") <= resp(i, "stress") && (resp(j, "mass") < resp(i, "mass") || resp(j, "stress") < resp(i, "stress")))).collect();
    let (igd_final, igd_doe) = (igd(&pts(&pareto)), igd(&pts(&doe_front)));
    assert!(igd_final < 0.015, "IGD {igd_final}");
    assert!(igd_doe > 3.0 * igd_final, "the optimisation did not improve on its design of experiments: IGD {igd_doe} -> {igd_final}");
    // and the front spans the trade-off: its ends near the lightest section (b0 h0) and the
    // least-stressed one (b1 h1)
    let m_min = pareto.iter().map(|&i| resp(i, "mass")).fold(f64::INFINITY, f64::min);
    let s_min = pareto.iter().map(|&i| resp(i, "stress")).fold(f64::INFINITY, f64::min);
    assert!(m_min < 1.03 * 7850.0 * 0.02 * 0.04, "lightest front design {m_min} kg");
    assert!(s_min < 1.03 * 6.0e4 / (0.06 * 0.12 * 0.12), "least stress on the front {s_min} Pa");
    for f in ["report.md", "study.csv", "study.parquet", "pareto.csv", "plots/pareto.png", "plots/pareto.svg", "plots/mass_vs_b.png", "plots/stress_vs_h.svg"] {
        assert!(d.path().join(f).is_file(), "{f} missing");
    }
    let report = std::fs::read_to_string(d.path().join("report.md")).unwrap();
    assert!(report.contains("## Response surfaces and main effects") && report.contains("best mass: design"), "{report}");
    // mass = rho b h L is bilinear: the quadratic surface (with its b h term) fits it exactly
    let fit = v["fits"].as_array().unwrap().iter().find(|f| f["response"] == "mass").unwrap();
    assert!(fit["quadratic_r2"].as_f64().unwrap() > 1.0 - 1e-9, "{fit}");
}

#[test]
fn a_repeated_study_reuses_every_design_and_more_generations_run_only_new_ones() {
    let d = tempfile::tempdir().unwrap();
    let s2 = study_copy(d.path(), |t| t.replace("generations = 15", "generations = 2"));
    let out = d.path().join("out");
    let a = json_run(&s2, &out);
    let n_a = a["designs"].as_array().unwrap().len();
    assert_eq!(a["ran"].as_u64().unwrap() as usize, n_a);
    let again = json_run(&s2, &out);
    assert_eq!(again["ran"], 0, "a repeated study ran designs again");
    assert_eq!(again["pareto"], a["pareto"]);
    // the first two generations are the same designs (seeded draws on the same results)
    let s4 = study_copy(d.path(), |t| t.replace("generations = 15", "generations = 4"));
    let b = json_run(&s4, &out);
    let n_b = b["designs"].as_array().unwrap().len();
    assert!(n_b > n_a);
    assert_eq!(b["ran"].as_u64().unwrap() as usize, n_b - n_a, "only the new generations' designs run");
    for (x, y) in a["designs"].as_array().unwrap().iter().zip(b["designs"].as_array().unwrap()) {
        assert_eq!(x["key"], y["key"]);
    }
}

/// SIGTERM part way: the study stops with an error, the finished designs keep their results,
/// and the study run again runs only the others.
#[test]
fn an_interrupted_study_resumes_without_redoing_finished_designs() {
    let d = tempfile::tempdir().unwrap();
    // each design takes at least 0.4 s, so the signal lands mid-batch
    let slow = d.path().join("slow.py");
    std::fs::write(&slow, "import subprocess, sys, time\ntime.sleep(0.4)\nsys.stdout.write(subprocess.run([sys.executable] + sys.argv[1:], capture_output=True, text=True).stdout)\n").unwrap();
    let s = study_copy(d.path(), |t| t.replace("\"python3\", \"{study}/beam.py\"", "\"python3\", \"{study}/slow.py\", \"{study}/beam.py\"").replace("generations = 15", "generations = 0"));
    let out = d.path().join("out");
    let ch = Command::new(env!("CARGO_BIN_EXE_flexcut")).args(["study", s.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2", "--json"]).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    // the signal once the first design has finished (bounded: a study that never finishes one
    // fails the count below)
    let finished_now = || std::fs::read_dir(out.join("designs")).map(|d| d.filter(|e| e.as_ref().unwrap().path().join("result.json").is_file()).count()).unwrap_or(0);
    let t = std::time::Instant::now();
    while finished_now() == 0 && t.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    unsafe { libc::kill(ch.id() as i32, libc::SIGTERM) };
    let o = ch.wait_with_output().unwrap();
    assert!(!o.status.success(), "the stopped study reported success");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("stopped") && err.contains("run the study again to continue"), "{err}");
    let finished = std::fs::read_dir(out.join("designs")).unwrap().filter(|e| e.as_ref().unwrap().path().join("result.json").is_file()).count();
    assert!(finished > 0 && finished < 20, "{finished} designs finished before the signal");
    let v = json_run(&s, &out);
    assert_eq!(v["designs"].as_array().unwrap().len(), 20);
    assert_eq!(v["ran"].as_u64().unwrap() as usize, 20 - finished, "finished designs ran again");
    assert_eq!(v["failed"], 0);
}

/// A step that fails for some designs: their rows carry the step's message, the study ends
/// normally with the others, a constraint marks the infeasible ones, and --retry-failed runs
/// only the failed designs again.
#[test]
fn a_failed_design_is_recorded_and_does_not_stop_the_study() {
    let d = tempfile::tempdir().unwrap();
    let s = study_copy(d.path(), |t| {
        let t = t.replace("\"{b}\", \"{h}\"]", "\"{b}\", \"{h}\", \"--fail-above\", \"0.1\"]");
        let t = t.replace("min = 0.02\nmax = 0.06", "levels = [0.02, 0.04]").replace("min = 0.04\nmax = 0.12", "levels = [0.04, 0.08, 0.11]");
        let t = t.replace("method = \"lhs\"", "method = \"grid\"");
        let t = t[..t.find("[optimize]").unwrap()].to_string();
        format!("{t}\n[[constraint]]\nresponse = \"stress\"\nmax = 1.0e9\n")
    });
    let out = d.path().join("out");
    let v = json_run(&s, &out);
    let designs = v["designs"].as_array().unwrap();
    assert_eq!(designs.len(), 6);
    assert_eq!(v["failed"], 2);
    for x in designs.iter().filter(|x| !x["error"].is_null()) {
        let e = x["error"].as_str().unwrap();
        assert!(e.contains("step 'beam' (1 of 1) failed") && e.contains("above 0.1 m: refused"), "{e}");
    }
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.contains("refused")).count(), 2, "{csv}");
    // b = 0.02, h = 0.04: 1.875e9 Pa > 1e9 Pa; the only infeasible design that ran
    let infeasible: Vec<&str> = csv.lines().skip(1).filter(|l| l.contains(",false,") && !l.contains("refused")).collect();
    assert_eq!(infeasible.len(), 1, "{csv}");
    assert!(infeasible[0].contains(",0.02,0.04,"), "{}", infeasible[0]);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Failed designs"), "{report}");
    let o = flexcut(&["study", s.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json", "--retry-failed"]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["ran"], 2, "--retry-failed runs the failed designs only");
}

/// Bad study files are refused before anything runs, naming the part.
#[test]
fn bad_study_files_name_what_is_wrong() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        ("\"{b}\", \"{h}\"]", "\"{b}\", \"{width}\"]", "{width} is neither a variable (b, h) nor {study}, {design} or {model}"),
        ("pointer = \"/mass_kg\"", "pointer = \"/mass_kg\"\ncsv = \"o.csv\"", "response 1 ('mass'): expected json + pointer, or csv + column + stat"),
        ("generations = 15", "generations = 15\npopulation = 2", "optimize: population must be at least 4"),
    ];
    for (from, to, want) in cases {
        let s = study_copy(d.path(), |t| t.replace(from, to));
        let o = flexcut(&["study", s.to_str().unwrap(), "--out", d.path().join("o").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("cantilever.toml") && err.contains(want), "{want}: {err}");
        assert!(!d.path().join("o").exists(), "an output directory was made for a bad study file");
    }
}

/// Two shards on one output directory, started together, wait for each other between batches
/// and give the table of the same study run in one process (every column but the wall time).
#[test]
fn two_shards_give_the_table_of_one_process() {
    let d = tempfile::tempdir().unwrap();
    let s = study_copy(d.path(), |t| t.replace("generations = 15", "generations = 2"));
    let shared = d.path().join("shared");
    let spawn = |k: &str| {
        Command::new(env!("CARGO_BIN_EXE_flexcut"))
            .args(["study", s.to_str().unwrap(), "--out", shared.to_str().unwrap(), "--shard", k, "--jobs", "1", "--wait", "120"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("1/2"), spawn("2/2"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success() && b.status.success(), "{}\n{}", String::from_utf8_lossy(&a.stderr), String::from_utf8_lossy(&b.stderr));
    assert!(String::from_utf8_lossy(&b.stdout).contains("shard 2/2: ran"), "{}", String::from_utf8_lossy(&b.stdout));
    let local = d.path().join("local");
    json_run(&s, &local);
    let table = |p: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(p.join("study.csv")).unwrap();
        let head: Vec<String> = text.lines().next().unwrap().split(',').map(str::to_string).collect();
        let secs = head.iter().position(|h| h == "seconds").unwrap();
        text.lines().map(|l| l.split(',').enumerate().filter(|(i, _)| *i != secs).map(|(_, c)| c).collect::<Vec<_>>().join(",")).collect()
    };
    assert_eq!(table(&shared), table(&local));
}

/// A response added to the study file after its designs ran is read from their files; no
/// design runs again, and none shows an empty value.
#[test]
fn a_response_added_later_is_read_from_the_finished_designs() {
    let d = tempfile::tempdir().unwrap();
    let s = study_copy(d.path(), |t| t.replace("generations = 15", "generations = 0"));
    let out = d.path().join("out");
    json_run(&s, &out);
    let s2 = study_copy(d.path(), |t| {
        let t = t.replace("generations = 15", "generations = 0");
        t.replacen("[[objective]]", "[[response]]\nname = \"stress_again\"\nunit = \"Pa\"\njson = \"beam.json\"\npointer = \"/root_stress_pa\"\n\n[[objective]]", 1)
    });
    let v = json_run(&s2, &out);
    assert_eq!(v["ran"], 0);
    for x in v["designs"].as_array().unwrap() {
        assert_eq!(x["responses"]["stress_again"], x["responses"]["stress"], "{x}");
    }
}

//! The Tesmec 1150XHD surface miner of study 001 end to end (models/surface_miner): `flexcut
//! run` as its README says (the frame, boom, boom-holder and track-frame reductions, then a
//! second run reusing them),
//! statics on the tracks (the rollers carry the 53 t), the system modes that study 001 names
//! (engine assembly near 3 Hz, boom pitch near 5 Hz, frame flexure near 10 Hz, identified by
//! their energy shares), and the tractor-speed trends: mean drum torque rises with the
//! tractor speed (5, 12, 20 mm/s) and the boom cylinders are compressed more (study 001,
//! section 4.3 and Fig. 17).

mod common;
use common::{flexcut_ok, rel, root};

/// Index of the first mode whose kinetic (or strain, `strain`) energy share in `bodies` is
/// above `share`, between `lo` and `hi` Hz.
fn mode(v: &serde_json::Value, bodies: &[&str], share: f64, lo: f64, hi: f64, strain: bool) -> Option<(usize, f64)> {
    let names: Vec<&str> = v["bodies"].as_array().unwrap().iter().map(|b| b.as_str().unwrap()).collect();
    let key = if strain { "strain_energy_share" } else { "kinetic_energy_share" };
    v["frequencies_hz"].as_array().unwrap().iter().enumerate().find_map(|(i, f)| {
        let f = f.as_f64().unwrap();
        let e: f64 = bodies.iter().map(|b| v[key][i][names.iter().position(|n| n == b).unwrap()].as_f64().unwrap()).sum();
        (f > lo && f < hi && e > share).then_some((i, f))
    })
}

/// The model and its run.toml in a fresh directory (the mesh paths made absolute).
fn model_dir() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let run_toml = std::fs::read_to_string(root().join("models/surface_miner/run.toml")).unwrap().replace("../../meshes/", &format!("{}/meshes/", root().display()));
    std::fs::write(dir.path().join("run.toml"), run_toml).unwrap();
    let model = dir.path().join("surface_miner.urdf");
    std::fs::copy(root().join("models/surface_miner/surface_miner.urdf"), &model).unwrap();
    (dir, model)
}

fn summary(out: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn surface_miner_stands_on_its_tracks_has_the_studys_modes_and_cuts_harder_when_faster() {
    let readme = std::fs::read_to_string(root().join("models/surface_miner/README.md")).unwrap();
    assert!(readme.contains("flexcut run models/surface_miner --out out/surface_miner"), "the README's one command");
    let (dir, model) = model_dir();
    let out = dir.path().join("out");
    let d = dir.path().to_str().unwrap();
    let (_, err) = flexcut_ok(&["run", d, "--out", out.to_str().unwrap(), "--duration", "0.3"]);
    assert!(err.contains("reducing") && !err.contains("reusing"), "{err}");
    for f in ["equilibrium.json", "outputs.csv", "summary.json", "system_modes.json", "system_modes.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let (_, err) = flexcut_ok(&["run", d, "--out", out.to_str().unwrap(), "--duration", "0.3"]);
    assert!(err.matches("reusing").count() == 4, "{err}");

    // statics: the 12 rollers carry the whole machine, 53.07 t (study 001: close to 53 t)
    let eq: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("equilibrium.json")).unwrap()).unwrap();
    let s = &eq["sensors"];
    let carried = s["track_l.normal_total [N]"].as_f64().unwrap() + s["track_r.normal_total [N]"].as_f64().unwrap();
    // frame, boom, 4 track frames and 2 holder brackets from their meshes (steel, 7850 kg/m^3:
    // the volumes make.py prints), deck, cabin, engine and drum as the URDF gives them
    let mass = 7850.0 * (1.839 + 0.45 + 4.0 * 0.319 + 2.0 * 0.03825) + 10500.0 + 2000.0 + 6000.0 + 6000.0;
    // statics (analytic): the rollers carry the weight of what the model holds
    assert!(rel(carried, mass * 9.81) < 1e-6, "the tracks carry {carried} N for {mass} kg");
    // a consistency check, not validation: the model's masses were chosen to total the
    // study's 53 t (models/surface_miner/README.md), and this pins their sum
    assert!(rel(mass, 53000.0) < 0.01);

    // system modes at the static equilibrium (study 001: about 3, 5 and 10 Hz)
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("system_modes.json")).unwrap()).unwrap();
    let (ie, fe) = mode(&v, &["engine"], 0.9, 2.5, 3.5, false).expect("an engine-assembly mode near 3 Hz");
    let (ib, fb) = mode(&v, &["boom", "drum"], 0.9, 4.0, 6.0, false).expect("a boom pitch mode near 5 Hz");
    let (iff, ff) = mode(&v, &["frame"], 0.7, 8.0, 12.0, true).expect("a frame-flexure mode near 10 Hz");
    // 3 Hz is a calibration (the engine mounts are fitted to it: this checks the assembly);
    // 5 and 10 Hz are predictions, within the 20 % that study 001's "about" allows (the
    // validation case's tolerance)
    assert!((fe - 3.0).abs() < 0.1 && (fb - 5.0).abs() < 1.0 && (ff - 10.0).abs() < 2.0, "{fe} {fb} {ff} Hz");
    // the validation case reduces the same meshes with the same arguments as run.toml
    let case = std::fs::read_to_string(root().join("validation/study001_surface_miner_modes/case.toml")).unwrap();
    let case_toml: toml::Value = toml::from_str(&case).unwrap();
    let run: toml::Value = toml::from_str(&std::fs::read_to_string(root().join("models/surface_miner/run.toml")).unwrap()).unwrap();
    let setups: Vec<Vec<String>> = case_toml["setup"].as_array().unwrap().iter().map(|c| c["args"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().to_string()).collect()).collect();
    for r in run["reduce"].as_array().unwrap() {
        let mesh = r["mesh"].as_str().unwrap().replace("../../", "{root}/");
        let mut want = vec!["reduce".to_string(), mesh];
        want.extend(r["args"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().to_string()));
        want.extend(["-o".to_string(), r["output"].as_str().unwrap().to_string()]);
        assert!(setups.contains(&want), "run.toml's reduction {want:?} is not a setup of the validation case");
    }
    // the validation case reads these modes by their index
    for (i, q) in [(ie, "engine"), (ib, "boom"), (iff, "frame")] {
        assert!(case.contains(&format!("value = [\"frequencies_hz\", {i}] # {q}")), "{q} mode at index {i}:\n{case}");
    }

    // tractor speed: 2 s at 5, 12 and 20 mm/s, statistics over the last second (the 20 mm/s
    // point is also the regression run of the Newton divergence guard in integrate.rs: without
    // it this run ended at t = 1.978 s with "non-finite force ... engine_mounts"; and of the
    // cycling guard there and the bounded lateral force of track.rs, see below)
    let sw = dir.path().join("sweep");
    let (json, _) = flexcut_ok(&[
        "sweep",
        model.to_str().unwrap(),
        "--param",
        "driver[joint=base].speed=0.005,0.012,0.020",
        "--metric",
        "drum_cut.cutting_torque [N m]",
        "--metric",
        "boom_cyl_l.length [m]",
        "--metric",
        "drum_cut.power [W]",
        "--duration",
        "2.0",
        "--skip",
        "1.0",
        "--out",
        sw.to_str().unwrap(),
        "--json",
    ]);
    let p: serde_json::Value = serde_json::from_str(&json).unwrap();
    let get = |i: usize, m: &str| p["points"][i]["metrics"][m]["mean"].as_f64().unwrap();
    let torque: Vec<f64> = (0..3).map(|i| get(i, "drum_cut.cutting_torque [N m]")).collect();
    let length: Vec<f64> = (0..3).map(|i| get(i, "boom_cyl_l.length [m]")).collect();
    assert!(torque[0] > 1e3 && torque[1] > torque[0] && torque[2] > torque[1], "mean drum torque {torque:?} N m");
    assert!(length[1] < length[0] && length[2] < length[1], "boom cylinder lengths {length:?} m");
    // regression: where the rearmost rollers of the flexible track frames lift off (from
    // t = 1.9 s at 20 mm/s), Newton cycled on their friction state and the integrator rebuilt
    // its matrix only once per step: 33 halved steps up to t = 2 s (with the lateral force
    // already bounded; 222 in 3 s before that); now 1
    for i in 0..3 {
        let s = summary(&sw.join(format!("point_{i:05}")));
        assert!(s["solver"]["rejected_steps"].as_u64().unwrap() <= 3, "point {i}: {}", s["solver"]);
    }
    // the cutting power stays within the 336 kW engine (study 001)
    assert!((0..3).all(|i| get(i, "drum_cut.power [W]") < 336e3));
}

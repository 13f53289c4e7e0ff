//! The EBZ75 model end to end: `flexcut run` as models/ebz75/README.md says (reduction, then
//! a second run reusing it by the mesh hash), then equilibrium (the slewing bearing carries everything), a short swing-cutting run
//! (cylinder kinematics, cutting power within the 75 kW motor of study 002), system modes.

mod common;
use common::{flexcut_ok, rel, root};

#[test]
fn ebz75_reduces_stands_swings_and_cuts() {
    let dir = tempfile::tempdir().unwrap();
    let readme = std::fs::read_to_string(root().join("models/ebz75/README.md")).unwrap();
    assert!(readme.contains("flexcut run models/ebz75 --out out/ebz75"), "the README's one command");
    // and the project README's main job is this run
    let main = std::fs::read_to_string(root().join("README.md")).unwrap();
    let quick = main.split("## Quick start").nth(1).unwrap().split("```sh").nth(1).unwrap().split("```").next().unwrap().to_string();
    assert_eq!(quick.trim(), "cargo build --release\ntarget/release/flexcut run models/ebz75 --out out/ebz75", "{quick}");
    // the model directory copied, its mesh path made absolute
    let run_toml = std::fs::read_to_string(root().join("models/ebz75/run.toml")).unwrap().replace("../../meshes/", &format!("{}/meshes/", root().display()));
    std::fs::write(dir.path().join("run.toml"), run_toml).unwrap();
    let model = dir.path().join("ebz75.urdf");
    std::fs::copy(root().join("models/ebz75/ebz75.urdf"), &model).unwrap();
    let out0 = dir.path().join("out0");
    let (_, err) = flexcut_ok(&["run", dir.path().to_str().unwrap(), "--out", out0.to_str().unwrap(), "--duration", "0.2"]);
    assert!(err.contains("reducing") && !err.contains("reusing"), "{err}");
    for f in ["equilibrium.json", "outputs.csv", "summary.json", "system_modes.json", "system_modes.png"] {
        assert!(out0.join(f).exists(), "{f}");
    }
    // a second run reuses the super-element (same mesh hash, same arguments)
    let (_, err) = flexcut_ok(&["run", dir.path().to_str().unwrap(), "--out", out0.to_str().unwrap(), "--duration", "0.2"]);
    assert!(err.contains("reusing"), "{err}");
    let fxb = dir.path().join("platform.fxb");
    let m = model.to_str().unwrap();
    // statics: the bearing carries platform (mesh mass), arm (1800 kg) and head (600 kg)
    let (out, _) = flexcut_ok(&["equilibrium", m, "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (o, _) = flexcut_ok(&["inspect", fxb.to_str().unwrap(), "--json"]);
    let platform = serde_json::from_str::<serde_json::Value>(&o).unwrap()["mass"]["mass"].as_f64().unwrap();
    // a consistency check: the base plate thickness is calibrated to study 002's 740.15 kg
    assert!(rel(platform, 740.15) < 1e-3, "{platform}");
    let slew = v["reactions"].as_array().unwrap().iter().find(|r| r["joint"] == "slew").unwrap();
    let fz = slew["force_world_N"][2].as_f64().unwrap();
    assert!(rel(fz.abs(), (platform + 1800.0 + 600.0) * 9.81) < 1e-6, "{fz}");
    // the swing cylinders in the middle position: AB = 646.7 mm (study 002), an input of the
    // model's geometry (a consistency check)
    assert!((v["sensors"]["swing_l.length [m]"].as_f64().unwrap() - 0.6467).abs() < 5e-4);
    assert!((v["sensors"]["swing_r.length [m]"].as_f64().unwrap() - 0.6467).abs() < 5e-4);

    // 1 s of left-to-right swing cutting
    let run = dir.path().join("run");
    flexcut_ok(&["simulate", m, "--duration", "1.0", "--out", run.to_str().unwrap()]);
    let csv = std::fs::read_to_string(run.join("outputs.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let col = |n: &str| -> Vec<f64> {
        let i = head.iter().position(|h| *h == n).unwrap_or_else(|| panic!("no column {n}"));
        rows.iter().map(|r| r[i]).collect()
    };
    // swing kinematics: the left cylinder extends and the right one retracts at the rate of the
    // slewing angle (the same lever geometry mirrored), and the slew reaches 1.1 m/min at 3 m
    let (q, l_l, l_r) = (col("slew.q [rad]"), col("swing_l.length [m]"), col("swing_r.length [m]"));
    let n = q.len() - 1;
    // the ramp to 1.1 m/min / 3.0 m takes 0.5 s, symmetric: at 1 s the platform has turned
    // omega (1 s - 0.25 s) (velocities of the index-3 integration carry 1e-5 noise; angles not)
    assert!(rel(q[n], 1.1 / 60.0 / 3.0 * 0.75) < 1e-6, "{}", q[n]);
    assert!(l_l[n] > l_l[0] && l_r[n] < l_r[0]);
    let rate = (l_l[n] - l_l[n - 50]) / (q[n] - q[n - 50]);
    // dL/dtheta at the middle: AB x AA'-chord geometry gives about 0.37 m/rad (187.9 mm over
    // 30 deg is 0.359 m/rad on average)
    assert!(rate > 0.3 && rate < 0.45, "{rate} m/rad");
    // plausibility, not validation: the cutting power stays below the 75 kW motor of study
    // 002. The model's cutting depth is not yet set from the study's full-load point (75 kW
    // at 1.1 m/min), so no tighter bound follows from the study; at least 1 kW: it cuts.
    let p = col("cut.power [W]");
    let peak = p.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 1e3 && peak < 75e3, "peak power {peak} W");

    // a long run (issue 17): 12 s of cutting at a steady cost, the integrator adding no energy
    let long = dir.path().join("long");
    flexcut_ok(&["simulate", m, "--duration", "12", "--out", long.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(long.join("summary.json")).unwrap()).unwrap();
    let tl = v["solver"]["timeline"].as_array().unwrap();
    let fact = |i: usize| tl[i]["factorizations"].as_u64().unwrap();
    let newton = |i: usize| tl[i]["newton_iterations"].as_u64().unwrap();
    assert_eq!(tl.len(), 12, "{tl:?}");
    // the first second holds the ramps; before the fix of the step-size test, every step from
    // 8 s on rebuilt its matrix (999 in the ninth second, 15 in the first)
    let early = (1..4).map(fact).max().unwrap();
    for i in 8..12 {
        assert!(fact(i) <= 4 * early.max(10), "second {}: {} factorisations, at most {early} in seconds 2-4", i + 1, fact(i));
        assert!(newton(i) <= 2 * newton(1), "second {}: {} Newton iterations, {} in the second one", i + 1, newton(i), newton(1));
    }
    assert!(v["solver"]["rejected_steps"].as_u64().unwrap() <= 12, "{}", v["solver"]["rejected_steps"]);
    let share = v["energy"]["numerical_share"].as_f64().unwrap();
    assert!(share < 1e-4, "the integrator added {share} of the energy throughput");
    // and it still cuts at the end: the last 0.5 s draw power from the head's driver
    let csv = std::fs::read_to_string(long.join("outputs.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let ip = head.iter().position(|h| *h == "cut.power [W]").unwrap();
    let tail: Vec<f64> = csv.lines().skip(1).map(|l| l.split(',').nth(ip).unwrap().parse::<f64>().unwrap()).collect();
    let late = &tail[tail.len() - 250..];
    assert!(late.iter().sum::<f64>() / late.len() as f64 > 1e3, "not cutting at the end of 12 s");

    // system modes: the first is the arm on the lifting cylinder's oil column. A plausibility
    // band, not validation: study 002 publishes the platform's own modes, not the machine's;
    // below 1 Hz the arm would hang on a mechanism
    let (out, _) = flexcut_ok(&["system-modes", m, "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f0 = v["frequencies_hz"][0].as_f64().unwrap();
    assert!(f0 > 1.0 && f0 < 20.0, "{f0} Hz");

    // the fatigue study of study 002 (section 3, Figs. 20-24): left-to-right and right-to-left
    // swing at 1.1 and 1.65 m/min, 2 s each, fatigue of the platform over the last 1.5 s.
    // Study 002 reports: higher stress left to right than right to left (364.57 against 258.71
    // MPa), stress rising and life falling with swing speed. The model must show the same
    // trends (the values depend on the assumed head, rock and geometry: see the README).
    let text = std::fs::read_to_string(&model).unwrap();
    let variant = |left_to_right: bool, speed_m_min: f64| -> String {
        let w = speed_m_min / 60.0 / 3.0;
        let mut t = text.replace(r#"speed="0.0061111111" ramp_time="0.5""#, &format!(r#"speed="{}" ramp_time="0.5""#, if left_to_right { w } else { -w }));
        if !left_to_right {
            // the wall on the other side: rock frame x along +y (out of the rock at y = -0.352)
            t = t
                .replace(r#"<flexcut:marker name="wall" link="world" xyz="0 0.352 0" rpy="0 0 -1.5707963267948966"/>"#, r#"<flexcut:marker name="wall" link="world" xyz="0 -0.352 0" rpy="0 0 1.5707963267948966"/>"#)
                .replace(r#"rock_origin="3.35 0.9""#, r#"rock_origin="-3.95 0.9""#);
        }
        assert_ne!(t, text);
        t
    };
    let mut results = Vec::new();
    for (ltr, name) in [(true, "left_to_right"), (false, "right_to_left")] {
        for speed in [1.1, 1.65] {
            let file = dir.path().join(format!("{name}_{speed}.urdf"));
            std::fs::write(&file, variant(ltr, speed)).unwrap();
            let run = dir.path().join(format!("run_{name}_{speed}"));
            flexcut_ok(&["simulate", file.to_str().unwrap(), "--out", run.to_str().unwrap()]);
            let (out, _) = flexcut_ok(&["fatigue", file.to_str().unwrap(), run.to_str().unwrap(), "--body", "platform", "--skip", "0.5", "--json"]);
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            let stress = v["max_von_mises_pa"].as_f64().unwrap();
            let life = v["lowest_life"][0]["life_s"].as_f64().unwrap();
            eprintln!("{name} {speed} m/min: max von Mises {:.1} MPa, lowest life {life:.4e} s", stress / 1e6);
            results.push((ltr, speed, stress, life));
        }
    }
    let get = |ltr: bool, speed: f64| results.iter().find(|r| r.0 == ltr && r.1 == speed).unwrap();
    for ltr in [true, false] {
        let (slow, fast) = (get(ltr, 1.1), get(ltr, 1.65));
        assert!(fast.2 > slow.2, "stress rises with swing speed: {results:?}");
        assert!(fast.3 < slow.3, "life falls with swing speed: {results:?}");
    }
    for speed in [1.1, 1.65] {
        assert!(get(true, speed).2 > get(false, speed).2, "left to right is the harder direction: {results:?}");
    }
}

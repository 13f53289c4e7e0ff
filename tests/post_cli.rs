//! `flexcut post` and `flexcut fatigue` end to end on hand-made run outputs whose answers are
//! closed forms: a sine channel's statistics and spectral peak, and the Miner damage of a
//! flexible body driven through one mode with a constant amplitude (EN 1993-1-9 curve).

use std::path::Path;

use flexcut_fe::mesh::ElementKind;
use flexcut_post::fatigue;
use flexcut_post::stress;

mod common;
use common::{beam_superelement, flexcut_ok, rel};

fn write_csv(path: &Path, names: &[String], t: &[f64], cols: &[Vec<f64>]) {
    let mut s = String::from("time [s]");
    for n in names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (i, ti) in t.iter().enumerate() {
        s.push_str(&format!("{ti:.12e}"));
        for c in cols {
            s.push_str(&format!(",{:.12e}", c[i]));
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn post_reports_the_statistics_and_spectrum_of_a_sine_channel() {
    let dir = tempfile::tempdir().unwrap();
    let (fs, n) = (500.0, 1000);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    // 25 Hz is a bin of the 2 s record (df = 0.5 Hz): amplitude 3 kN on a 10 kN mean
    let x: Vec<f64> = t.iter().map(|t| 1e4 + 3e3 * (2.0 * std::f64::consts::PI * 25.0 * t).sin()).collect();
    write_csv(&dir.path().join("outputs.csv"), &["head.fx [N]".into(), "other.q [m]".into()], &t, &[x, vec![0.0; n]]);
    let (out, _) = flexcut_ok(&["post", dir.path().to_str().unwrap()]);
    assert!(out.contains("head.fx [N]") && !out.contains("other.q"), "default channels are loads: {out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("report/post.json")).unwrap()).unwrap();
    let c = &v["channels"][0];
    assert!(rel(c["stats"]["mean"].as_f64().unwrap(), 1e4) < 1e-9);
    // RMS of mean + sine: sqrt(m^2 + A^2 / 2)
    assert!(rel(c["stats"]["rms"].as_f64().unwrap(), (1e8f64 + 4.5e6).sqrt()) < 1e-9);
    assert!(rel(c["stats"]["variation"].as_f64().unwrap(), 3e3 / 2f64.sqrt() / 1e4) < 1e-9);
    assert!((c["peaks"][0]["frequency"].as_f64().unwrap() - 25.0).abs() < 1e-6);
    assert!(rel(c["peaks"][0]["value"].as_f64().unwrap(), 3e3) < 1e-6);
    let report = std::fs::read_to_string(dir.path().join("report/report.md")).unwrap();
    assert!(report.contains("| head.fx [N] |") && report.contains("head_fx__N_time.png"));
    assert!(dir.path().join("report/head_fx__N_psd.svg").exists());
    // a named column that is not there is a clear error
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexcut")).args(["post", dir.path().to_str().unwrap(), "--channel", "nope [N]"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--channel 'nope [N]'"));
}

/// The body's first modal coordinate alternates between +a and -a (n cycles), the others stay
/// 0: the stress at a node is q1 S1(node), its signed von Mises history alternates between
/// +-a vM(S1), so rainflow gives n cycles of range 2 a vM(S1) at zero mean and Miner's sum is
/// D = n / N(2 a vM(S1)) on the Q235A curve (EN 1993-1-9 category 160).
#[test]
fn fatigue_of_a_body_driven_through_one_mode_is_n_over_n() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = beam_superelement(dir.path(), "bar", ElementKind::Hex8, [1.0, 0.1, 0.1], [10, 1, 1], 4);
    let model = dir.path().join("m.urdf");
    std::fs::write(
        &model,
        format!(
            r#"<robot name="f" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="bar"/>
  <joint name="clamp" type="fixed"><parent link="world"/><child link="bar"/></joint>
  <flexcut:flexible link="bar" file="{}" xyz="0 -0.05 -0.05"/>
  <flexcut:attach joint="clamp" child_interface="xmin"/>
  <flexcut:sensor name="bar_q" type="modal" link="bar"/>
</robot>"#,
            fxb.display()
        ),
    )
    .unwrap();
    let m = flexcut::load_model(&model).unwrap();
    let f = m.bodies[0].flex().unwrap();
    let vm1: Vec<f64> = f.stress_modes[0].iter().map(stress::von_mises).collect();
    let worst = (0..vm1.len()).max_by(|&a, &b| vm1[a].total_cmp(&vm1[b])).unwrap();
    // amplitude so that the most stressed node sees a 200 MPa range (above the knee)
    let a = 100e6 / vm1[worst];
    let cycles = 50;
    let n = 2 * cycles + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let names: Vec<String> = (0..f.n).map(|k| format!("bar_q.q{} [-]", k + 1)).collect();
    let mut cols = vec![vec![0.0; n]; f.n];
    cols[0] = (0..n).map(|i| if i % 2 == 0 { -a } else { a }).collect();
    let run = dir.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    write_csv(&run.join("outputs.csv"), &names, &t, &cols);
    let (out, _) = flexcut_ok(&["fatigue", model.to_str().unwrap(), run.to_str().unwrap(), "--body", "bar", "--material", "q235a"]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("fatigue/fatigue.json")).unwrap()).unwrap();
    let q = fatigue::material("q235a").unwrap();
    let low = &v["lowest_life"][0];
    assert_eq!(low["node"].as_i64().unwrap(), f.node_ids[worst], "{out}");
    // the CSV of the run has 12 significant digits: the range is exact to ~1e-11
    let want = cycles as f64 / q.curve.cycles(2.0 * a * vm1[worst]);
    assert!(rel(low["damage"].as_f64().unwrap(), want) < 1e-9, "{} vs {want}", low["damage"]);
    assert!(rel(low["life_s"].as_f64().unwrap(), 1.0 / want) < 1e-9, "the history lasts 1 s");
    assert!(rel(low["max_von_mises_pa"].as_f64().unwrap(), 100e6) < 1e-9);
    // every node: damage from its own range, none where the range is below the cut-off
    let csv = std::fs::read_to_string(run.join("fatigue/fatigue.csv")).unwrap();
    let mut checked = 0;
    for line in csv.lines().skip(1) {
        let c: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let nd = f.node_ids.iter().position(|&id| id == c[0] as i64).unwrap();
        let d = cycles as f64 / q.curve.cycles(2.0 * a * vm1[nd]);
        // fatigue.csv carries 10 significant digits
        assert!((c[6] - d).abs() <= 1e-8 * d.max(1e-300), "node {}: {} vs {d}", c[0], c[6]);
        checked += 1;
    }
    assert!(checked > 40);
    assert!(run.join("fatigue/life_map.png").exists() && run.join("fatigue/life_map.svg").exists());
    // a rigid body or a missing body is a clear error
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexcut")).args(["fatigue", model.to_str().unwrap(), run.to_str().unwrap(), "--body", "nope"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("--body 'nope'"));
}

/// The stress sensor of a flexible body: its tensor is sum q_k S_k at the node (recomputed
/// here from the equilibrium's modal coordinates), von Mises and the principal stresses
/// follow from it (the principal stresses' sum is the trace, and von Mises from them equals
/// the recorded one).
#[test]
fn stress_sensor_reports_the_tensor_von_mises_and_principal_stresses() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = beam_superelement(dir.path(), "bar", ElementKind::Hex8, [1.0, 0.1, 0.1], [10, 1, 1], 4);
    let reg = flexcut::registry();
    let text = |node: i64| {
        format!(
            r#"<robot name="s" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="bar"/>
  <joint name="clamp" type="fixed"><parent link="world"/><child link="bar"/></joint>
  <flexcut:flexible link="bar" file="{}" xyz="0 -0.05 -0.05"/>
  <flexcut:attach joint="clamp" child_interface="xmin"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:sensor name="s" type="stress" link="bar" nodes="{node}"/>
</robot>"#,
            fxb.display()
        )
    };
    let model = dir.path().join("m.urdf");
    std::fs::write(&model, text(1)).unwrap();
    let m = flexcut_model::load(&model, &reg).unwrap();
    let f = m.bodies[0].flex().unwrap();
    // the root's top fibre carries the largest bending stress under gravity: take the node of
    // largest von Mises in the first mode
    let vm1: Vec<f64> = f.stress_modes[0].iter().map(stress::von_mises).collect();
    let nd = (0..vm1.len()).max_by(|&a, &b| vm1[a].total_cmp(&vm1[b])).unwrap();
    let id = f.node_ids[nd];
    std::fs::write(&model, text(id)).unwrap();
    let (out, _) = flexcut_ok(&["equilibrium", model.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let q: Vec<f64> = v["bodies"][0]["modal"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let s = |c: &str| v["sensors"][format!("s.{id}.{c} [Pa]")].as_f64().unwrap_or_else(|| panic!("no channel {c}"));
    let mut t = [0.0; 6];
    for (k, qk) in q.iter().enumerate() {
        for c in 0..6 {
            t[c] += qk * f.stress_modes[k][nd][c];
        }
    }
    let scale = t.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(scale > 1e3, "the node is stressed under gravity: {scale} Pa");
    for (c, name) in ["s11", "s22", "s33", "s12", "s13", "s23"].iter().enumerate() {
        assert!((s(name) - t[c]).abs() < 1e-6 * scale, "{name}: {} vs {}", s(name), t[c]);
    }
    let (p1, p2, p3) = (s("p1"), s("p2"), s("p3"));
    assert!(p1 >= p2 && p2 >= p3);
    assert!((p1 + p2 + p3 - (t[0] + t[1] + t[2])).abs() < 1e-6 * scale);
    let vm_p = (0.5 * ((p1 - p2).powi(2) + (p2 - p3).powi(2) + (p3 - p1).powi(2))).sqrt();
    assert!((vm_p - s("mises")).abs() < 1e-6 * scale);
    assert!((s("mises") - stress::von_mises(&t)).abs() < 1e-6 * scale);
}

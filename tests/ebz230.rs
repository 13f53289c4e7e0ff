//! The EBZ230 1/3-scale cutting bench of study 000 end to end (models/ebz230_bench): `flexcut
//! run` as its README says, then what the model must show whatever its assumed dimensions:
//! the alternating valve's frequency is the dominant line of the rotary cylinder's chamber pressure
//! (30 Hz, then 45 Hz when the sweep parameter changes it), the swing advances into the wall
//! at about the study's 1 m/min, and the head cuts rock.
//! Its loads against the published ones: validation/study000_* (known gaps, run by
//! tests/validation.rs).

mod common;
use common::{flexcut_ok, root};
use flexcut_post::spectrum;

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// Frequency [Hz] of the largest line of the rotary cylinder's piston-side pressure after `skip` s.
fn valve_line(csv: &str, skip: f64) -> f64 {
    let t = column(csv, "time [s]");
    let f = column(csv, "swing_cyl.p1 [Pa]");
    let fs = 1.0 / (t[1] - t[0]);
    let k = t.iter().position(|&x| x >= skip).unwrap();
    // the mean removed: the swing load's level would leak into the first bins
    let mean = f[k..].iter().sum::<f64>() / (f.len() - k) as f64;
    let x: Vec<f64> = f[k..].iter().map(|v| v - mean).collect();
    let s = spectrum::amplitude(&x, fs, spectrum::Window::Hann).unwrap();
    spectrum::peaks(&s, 1, 0.0, true)[0].frequency
}

#[test]
fn ebz230_bench_swings_vibrates_at_the_valve_frequency_and_cuts() {
    let readme = std::fs::read_to_string(root().join("models/ebz230_bench/README.md")).unwrap();
    assert!(readme.contains("flexcut run models/ebz230_bench --out out/ebz230_bench"), "the README's one command");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    flexcut_ok(&["run", root().join("models/ebz230_bench").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    for f in ["equilibrium.json", "outputs.csv", "summary.json", "system_modes.json", "system_modes.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("outputs.csv")).unwrap();
    // 1.5 s of steady cutting at 500 Hz: bins of 0.67 Hz, the line interpolated
    let f = valve_line(&csv, 1.5);
    assert!((f - 30.0).abs() < 0.2, "dominant line of the rotary cylinder's chamber pressure at {f} Hz, the valve runs at 30 Hz");
    let q = column(&csv, "swing.q [rad]");
    assert!(*q.last().unwrap() > 0.005, "the swing advanced {} rad", q.last().unwrap());
    let vol = column(&csv, "cut.removed_volume [m^3]");
    assert!(*vol.last().unwrap() > 1e-5, "removed {} m^3", vol.last().unwrap());
    // the swing keeps about the study's 1 m/min at the head's middle (1.7125 m from the axis):
    // the compensated swing flow against the cutting load, plus the valve's own net flow
    let t = column(&csv, "time [s]");
    let qd = column(&csv, "swing.qdot [rad/s]");
    let k = t.iter().position(|&x| x >= 1.0).unwrap();
    let mean = qd[k..].iter().sum::<f64>() / (qd.len() - k) as f64;
    let set = (1.0 / 60.0) / 1.7125;
    assert!((mean - set).abs() < 0.3 * set, "mean swing speed {mean} rad/s, set {set} rad/s");
    let p = column(&csv, "cut.power [W]");
    assert!(p[k..].iter().sum::<f64>() > 0.0, "the head does work on the wall");

    // the valve frequency is a parameter the sweep changes: at 45 Hz the line moves with it
    let sw = dir.path().join("sweep");
    let (json, _) = flexcut_ok(&["sweep", root().join("models/ebz230_bench/bench.urdf").to_str().unwrap(), "--param", "swing_cyl.frequency=45", "--metric", "abs(cut.fx [N])", "--out", sw.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["points"][0]["params"]["swing_cyl.frequency"], 45.0);
    let f45 = valve_line(&std::fs::read_to_string(sw.join("point_00000/outputs.csv")).unwrap(), 1.5);
    assert!((f45 - 45.0).abs() < 0.2, "{f45} Hz");
    assert!(sw.join("sweep.json").exists() && sw.join("sweep.csv").exists());
}

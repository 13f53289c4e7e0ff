//! `flexcut sweep`: a 2 x 2 grid over the oil-column validation model, run whole and in
//! three shards whose merge equals the whole; the mean cylinder force is the weight at every
//! point; a parameter that names nothing fails before any run.

use std::process::Command;

mod common;
use common::{flexcut_ok, root};

fn rows(path: &std::path::Path) -> Vec<Vec<String>> {
    // drop the wall-time column ("seconds"), which differs between runs
    let text = std::fs::read_to_string(path).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let sec = head.iter().position(|h| *h == "seconds").unwrap();
    text.lines().map(|l| l.split(',').enumerate().filter(|(i, _)| *i != sec).map(|(_, c)| c.to_string()).collect()).collect()
}

#[test]
fn sweep_shards_merge_to_the_whole_grid() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("column.urdf");
    std::fs::copy(root().join("validation/locked_cylinder_stiffness/column.urdf"), &model).unwrap();
    let m = model.to_str().unwrap();
    let grid = ["--param", "cyl.bulk_modulus=1.4e9,1.8e9", "--param", "cyl.damping=2e3,8e3", "--metric", "cyl.force [N]", "--duration", "0.2"];
    let whole = dir.path().join("whole");
    let mut args = vec!["sweep", m];
    args.extend_from_slice(&grid);
    args.extend_from_slice(&["--out", whole.to_str().unwrap()]);
    flexcut_ok(&args);
    let all = rows(&whole.join("sweep.csv"));
    assert_eq!(all.len(), 5, "header + 4 points");
    assert_eq!(all[0][1..3], ["cyl.bulk_modulus".to_string(), "cyl.damping".to_string()]);
    assert_eq!(all[4][1..3], ["1.8e9".to_string(), "8e3".to_string()]);
    // the cylinder carries the 1000 kg mass at every point: mean force m g (the start is the
    // static equilibrium, so the run stays there)
    let mean = all[0].iter().position(|h| h == "cyl.force [N] mean").unwrap();
    for r in &all[1..] {
        let f: f64 = r[mean].parse().unwrap();
        assert!((f - 9810.0).abs() < 1e-3 * 9810.0, "{r:?}");
    }
    let shards = dir.path().join("shards");
    for k in 1..=3 {
        let s = format!("{k}/3");
        let mut args = vec!["sweep", m];
        args.extend_from_slice(&grid);
        args.extend_from_slice(&["--out", shards.to_str().unwrap(), "--shard", &s]);
        flexcut_ok(&args);
    }
    assert!(shards.join("sweep_3_of_3.csv").exists());
    let merged = dir.path().join("merged.csv");
    flexcut_ok(&["sweep", "--merge", shards.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_eq!(rows(&merged), all, "the shards together are the whole grid, bit for bit");
    // nothing left next to the model
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().contains(".sweep-")).collect();
    assert!(left.is_empty());
    // an element without a name, picked by another attribute: the swing mechanism of study
    // 002 at 15 and 30 degrees (30 degrees: A'B = 834.6 mm, validation/study002_swing_cylinder)
    let swing = dir.path().join("swing.urdf");
    std::fs::copy(root().join("validation/study002_swing_cylinder/swing.urdf"), &swing).unwrap();
    let sw = dir.path().join("swing_sweep");
    flexcut_ok(&["sweep", swing.to_str().unwrap(), "--param", "driver[joint=slew_swung].initial=0.2617993877991494,0.5235987755982988", "--metric", "cylinder_swung.length [m]", "--duration", "0.01", "--out", sw.to_str().unwrap()]);
    let t = rows(&sw.join("sweep.csv"));
    let mc = t[0].iter().position(|h| h == "cylinder_swung.length [m] mean").unwrap();
    let (l15, l30): (f64, f64) = (t[1][mc].parse().unwrap(), t[2][mc].parse().unwrap());
    assert!(l15 > 0.6467 && l15 < l30 && (l30 - 0.8346).abs() < 5e-4, "{l15} {l30}");
    // a parameter naming nothing fails before running
    let o = Command::new(env!("CARGO_BIN_EXE_flexcut")).args(["sweep", m, "--param", "nosuch.attr=1,2", "--metric", "cyl.force [N]", "--out", dir.path().join("x").to_str().unwrap()]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no element named or tagged 'nosuch'"));
    assert!(!dir.path().join("x/point_00000").exists());
}

//! Rerun recordings (`--rrd`), read back with rerun's own decoder (re_log_encoding through
//! `flexcut_rerun::read`): the entity paths, one scene frame per output sample, the flexible
//! arm's surface equal to the FE surface plus the deformation computed here from the CSV's
//! modal coordinates, its interface node where the tip sensor says it is, and every time
//! series equal to the CSV of the same run. When the Rerun CLI of the same version is on the
//! PATH (`pip install rerun-sdk==0.36.3`, as .ci/run does), `rerun rrd verify` checks the files.

use std::path::Path;
use std::process::Command;

use flexcut_rerun::read::{Decoded, read};

mod common;
use common::{flexcut_ok, readme_job, root};

/// The CSV as (header, rows).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(|s| s.to_string()).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    (head, rows)
}

fn col(head: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = head.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

/// The Rerun CLI of the SDK's version, if installed.
fn rerun_cli() -> Option<String> {
    let _ = Command::new("rerun").args(["analytics", "disable"]).output();
    let out = Command::new("rerun").arg("--version").output().ok()?;
    let v = String::from_utf8_lossy(&out.stdout).to_string();
    (out.status.success() && v.contains("0.36.3")).then_some(v)
}

fn verify_with_rerun_cli(p: &Path) {
    match rerun_cli() {
        Some(_) => {
            let out = Command::new("rerun").args(["rrd", "verify"]).arg(p).output().unwrap();
            assert!(out.status.success(), "rerun rrd verify {}:\n{}{}", p.display(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        }
        None => eprintln!("note: the Rerun CLI 0.36.3 is not on the PATH; `rerun rrd verify` skipped (pip install rerun-sdk==0.36.3)"),
    }
}

fn times(d: &Decoded, entity: &str, component: &str) -> Vec<f64> {
    d.rows(entity, component).iter().filter_map(|r| r.sim_time).collect()
}

#[test]
fn simulation_recording_matches_the_csv_and_the_fe_surface() {
    let dir = tempfile::tempdir().unwrap();
    let model_path = readme_job(dir.path());
    let m = model_path.to_str().unwrap();
    let out = dir.path().join("out");
    let rrd = out.join("run.rrd");
    flexcut_ok(&["simulate", m, "--duration", "0.1", "--out", out.to_str().unwrap(), "--rrd", rrd.to_str().unwrap(), "--rrd-amplify", "50"]);
    assert!(!out.join("run.rrd.partial").exists());
    let (head, rows) = csv(&out.join("outputs.csv"));
    let t_csv = col(&head, &rows, "time [s]");
    let d = read(&rrd).unwrap();
    assert!(d.has_blueprint, "the default layout is stored");

    // entity paths
    for e in [
        "info",
        "machine/bodies/chassis",
        "machine/bodies/chassis/visual/0",
        "machine/bodies/turret",
        "machine/bodies/arm",
        "machine/bodies/arm/surface",
        "machine/bodies/arm/surface_amplified",
        "machine/bodies/head",
        "machine/joints/slew",
        "machine/joints/luff",
        "machine/elements/lift/body",
        "machine/elements/cut/picks",
        "machine/elements/cut/pick_forces",
        "machine/elements/cut/rock",
        "machine/elements/track_l/rollers",
        "machine/elements/track_l/contact",
        "machine/elements/track_l/ground",
        "machine/bodies/arm/outline",
        "machine/reactions/luff",
        "machine/elements/lift/eye_forces",
        "machine/elements/cut/resultant",
        "series/cut/W/power",
        "series/cut/items_N/p1.Z",
        "series/lift/N/force",
        "series/head_acc/m_per_s2/x",
        "modal/arm/q1",
        "stress/arm/peak_mises",
        "solver/count/newton_iterations",
        "solver/s/step_size",
        "solver/count/rejected_steps",
        "legend/von_Mises_stress/bar",
        "legend/von_Mises_stress/ticks",
    ] {
        assert!(d.entities.contains_key(e), "no entity {e}; have {:?}", d.entities.keys().collect::<Vec<_>>());
    }

    // one scene frame per output sample, at the CSV's times
    let t_frames = times(&d, "machine/bodies/chassis", "Transform3D:translation");
    assert_eq!(t_frames.len(), t_csv.len(), "frames vs output samples");
    for (a, b) in t_frames.iter().zip(&t_csv) {
        assert!((a - b).abs() < 2e-9, "{a} vs {b}");
    }
    assert_eq!(times(&d, "machine/bodies/arm/surface", "Mesh3D:vertex_positions").len(), t_csv.len());

    // every time series equals its CSV column (the CSV has 10 significant digits); the modal
    // sensor's columns are the modal coordinates, recorded once
    let mut n_series = 0;
    for (i, name) in head.iter().enumerate().skip(1) {
        let entity = match name.strip_prefix("arm_modal.") {
            Some(q) => format!("modal/arm/{}", q.trim_end_matches(" [-]")),
            None => flexcut_rerun::series_path(name).iter().map(|p| p.unescaped_str().to_string()).collect::<Vec<_>>().join("/"),
        };
        assert!(!d.entities.contains_key(&format!("series/{name}")), "{name} recorded twice");
        let rows_s = d.rows(&entity, "Scalars:scalars");
        assert_eq!(rows_s.len(), rows.len(), "{name}");
        for (r, row) in rows_s.iter().zip(&rows) {
            let (a, b) = (r.numbers[0], row[i]);
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-300) + 1e-300, "{name} at t = {:?}: rrd {a} vs csv {b}", r.sim_time);
        }
        n_series += 1;
    }
    assert!(n_series > 100, "{n_series}");

    // the solver's step: the model's fixed 1 ms while no step was retried (two steps per 2 ms
    // output interval of output_rate="500")
    let h = d.rows("solver/s/step_size", "Scalars:scalars");
    let rej = d.rows("solver/count/rejected_steps", "Scalars:scalars");
    assert_eq!(h.len(), rows.len());
    for i in 2..h.len() {
        let hi = h[i].numbers[0];
        assert!(hi > 0.0 && hi <= 1e-3 + 1e-12, "{hi}");
        // a halved step grows back within the next interval at the latest
        if rej[i].numbers[0] == 0.0 && rej[i - 1].numbers[0] == 0.0 {
            assert!((hi - 1e-3).abs() < 1e-12, "t = {:?}: {hi}", h[i].sim_time);
        }
    }

    // the 40 picks are drawn at every frame
    let picks = d.rows("machine/elements/cut/picks", "Points3D:positions");
    assert_eq!(picks.len(), t_csv.len());
    assert_eq!(picks[0].numbers.len(), 3 * 40);

    // the arm's surface at the last frame: X0 + sum_k q_k phi_k with q from the CSV, computed
    // here from the model's flexible-body data
    let model = flexcut::load_model(&model_path).unwrap();
    let arm = model.bodies.iter().find(|b| b.name == "arm").unwrap().flex().unwrap();
    let k = rows.len() - 1;
    let q: Vec<f64> = (0..arm.n).map(|j| col(&head, &rows, &format!("arm_modal.q{} [-]", j + 1))[k]).collect();
    assert!(q.iter().any(|v| v.abs() > 0.0), "the arm deforms");
    let verts = &d.rows("machine/bodies/arm/surface", "Mesh3D:vertex_positions")[k].numbers;
    let amp = &d.rows("machine/bodies/arm/surface_amplified", "Mesh3D:vertex_positions")[k].numbers;
    // the recorded vertices are the output nodes the surface triangles use, in order of first
    // use (flexcut_rerun::Surface)
    let mut surface_nodes: Vec<usize> = Vec::new();
    let mut seen = vec![false; arm.node_coords.len()];
    for t in &arm.triangles {
        for &i in t {
            if !seen[i as usize] {
                seen[i as usize] = true;
                surface_nodes.push(i as usize);
            }
        }
    }
    assert_eq!(verts.len(), 3 * surface_nodes.len());
    assert!(surface_nodes.len() < arm.node_coords.len(), "interior nodes are not drawn");
    let mut max_u: f64 = 0.0;
    for (j, &nd) in surface_nodes.iter().enumerate() {
        let x0 = arm.node_coords[nd];
        for c in 0..3 {
            let u: f64 = (0..arm.n).map(|m| q[m] * arm.shapes[m][nd][c]).sum();
            max_u = max_u.max(u.abs());
            // f32 positions: 1.2e-7 relative to coordinates of up to 1.6 m
            assert!((verts[3 * j + c] - (x0[c] + u)).abs() < 4e-7, "node {nd} comp {c}: {} vs {}", verts[3 * j + c], x0[c] + u);
            assert!((amp[3 * j + c] - (x0[c] + 50.0 * u)).abs() < 4e-7, "amplified node {nd} comp {c}");
        }
    }
    assert!(max_u > 1e-7, "max elastic displacement {max_u} m");
    let tris = &d.rows("machine/bodies/arm/surface", "Mesh3D:triangle_indices");
    assert_eq!(tris.len(), 1, "static triangles");
    assert_eq!(tris[0].numbers.len(), 3 * arm.triangles.len());
    let (t0, j0) = (arm.triangles[0], &tris[0].numbers[..3]);
    for c in 0..3 {
        assert_eq!(surface_nodes[j0[c] as usize], t0[c] as usize, "triangles renumbered to the drawn vertices");
    }

    // the interface node pin_b, moved by the recorded arm transform, is where the arm_tip
    // marker sensor of the CSV says it is (independent path: the marker kinematics)
    let ib = arm.interfaces.iter().position(|i| i.name == "pin_b").unwrap();
    let labels = &d.rows("machine/bodies/arm/interfaces", "Points3D:labels")[0].texts;
    assert_eq!(labels[ib], "pin_b");
    let ipos = &d.rows("machine/bodies/arm/interfaces", "Points3D:positions")[k].numbers;
    let tr = &d.rows("machine/bodies/arm", "Transform3D:translation")[k].numbers;
    let qt = &d.rows("machine/bodies/arm", "Transform3D:quaternion")[k].numbers;
    let rq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qt[3], qt[0], qt[1], qt[2]));
    let local = nalgebra::Vector3::new(ipos[3 * ib], ipos[3 * ib + 1], ipos[3 * ib + 2]);
    let world = nalgebra::Vector3::new(tr[0], tr[1], tr[2]) + rq * local;
    for (c, ax) in ["x", "y", "z"].iter().enumerate() {
        let s = col(&head, &rows, &format!("arm_tip.{ax} [m]"))[k];
        assert!((world[c] - s).abs() < 2e-6, "pin_b {ax}: recorded {} vs sensor {s}", world[c]);
    }
    verify_with_rerun_cli(&rrd);
    every_view_shows_what_the_recording_holds(&d);
    stress_colours_share_one_scale_over_the_run(&d, &out.join("summary.json"));
    // force arrows: labelled with the element's name and the load in kN
    let lift = &d.rows("machine/elements/lift/eye_forces", "Arrows3D:labels");
    assert_eq!(lift.len(), t_csv.len());
    assert!(lift[0].texts[0].starts_with("lift: ") && lift[0].texts[0].ends_with(" kN"), "{:?}", lift[0].texts);
    let luff = &d.rows("machine/reactions/luff", "Arrows3D:labels");
    assert!(luff[0].texts[0].starts_with("luff: ") && luff[0].texts[0].contains(" kN"), "{:?}", luff[0].texts);
    // the info states each arrow scale and each colour scale with its values in MPa / kN
    let info = &d.rows("info", "TextDocument:text").last().unwrap().texts[0];
    assert!(info.contains("joint reaction force [N]: 1 m long per ") && info.contains("von Mises stress: 0.0 MPa .. "), "{info}");
    // a name the viewer shows, and an id of this run
    assert!(d.recording_name.as_deref().is_some_and(|n| n.starts_with("demo_boom: simulate")), "{:?}", d.recording_name);
    let id = d.recording_id.clone().unwrap();
    assert!(id.starts_with("flexcut-demo_boom_simulate-"), "{id}");

    // decimation: every 5th output sample in the scene, all samples in the series
    let rrd5 = out.join("run5.rrd");
    let (_, err) = flexcut_ok(&["simulate", m, "--duration", "0.1", "--out", out.to_str().unwrap(), "--rrd", rrd5.to_str().unwrap(), "--rrd-every", "5"]);
    assert!(err.contains("MB"), "the size is reported: {err}");
    let d5 = read(&rrd5).unwrap();
    assert_eq!(times(&d5, "machine/bodies/chassis", "Transform3D:translation").len(), t_csv.len().div_ceil(5));
    assert_eq!(d5.rows("series/cut/W/power", "Scalars:scalars").len(), t_csv.len());
    assert!(std::fs::metadata(&rrd5).unwrap().len() < std::fs::metadata(&rrd).unwrap().len());
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["recording"]["frames"].as_u64().unwrap() as usize, t_csv.len().div_ceil(5));
    assert_ne!(d5.recording_id, d.recording_id, "two runs of one model are two recordings");
    // --rrd-id names the recording
    let rrd_id = out.join("named.rrd");
    flexcut_ok(&["simulate", m, "--duration", "0.01", "--out", out.to_str().unwrap(), "--rrd", rrd_id.to_str().unwrap(), "--rrd-id", "boom-run-7"]);
    assert_eq!(read(&rrd_id).unwrap().recording_id.as_deref(), Some("boom-run-7"));
}

/// Every view of the stored layout shows entities of the recording, by rerun's own query
/// matching on rerun's own paths (parts escaped as the viewer reads them), and every entity the
/// recording holds is in some view. (Regression: the system-mode views queried `modes/<n>/**`
/// while the animations were logged under the one escaped part `modes\/<n>`, so every mode
/// view was empty; joining the parts unescaped hid it.)
fn every_view_shows_what_the_recording_holds(d: &Decoded) {
    let views = d.views();
    assert!(!views.is_empty());
    let paths = d.entity_paths();
    for v in &views {
        let shown = paths.iter().filter(|p| v.shows(p)).count();
        assert!(shown > 0, "view '{}' ({}) with {:?} shows nothing of {} entities", v.name, v.class, v.queries, paths.len());
    }
    for p in &paths {
        let s = p.to_string();
        if s.starts_with("/__properties") || s == "/" {
            continue;
        }
        assert!(views.iter().any(|v| v.shows(p)), "entity {s} is in no view");
    }
}

/// One fixed colour scale over the run: the scale in summary.json is the largest peak of the
/// recorded per-frame peak stress, and at the frame of that peak some vertex has the map's top
/// colour while at the first frame (the equilibrium, lower stress) none has.
fn stress_colours_share_one_scale_over_the_run(d: &Decoded, summary: &Path) {
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    let scales = s["recording"]["scales"].as_array().unwrap();
    let vm = scales.iter().find(|x| x["quantity"] == "von Mises stress [MPa]").expect("a stress scale");
    let max = vm["max"].as_f64().unwrap();
    let peak = d.rows("stress/arm/peak_mises", "Scalars:scalars");
    let (k, top) = peak.iter().enumerate().fold((0, 0.0), |a, (i, r)| if r.numbers[0] > a.1 { (i, r.numbers[0]) } else { a });
    assert!((top * 1e6 - max).abs() < 1e-6 * max, "peak {top} MPa vs scale {max} Pa");
    let colours = d.rows("machine/bodies/arm/surface", "Mesh3D:vertex_colors");
    assert_eq!(colours.len(), peak.len(), "colours at every scene frame");
    let red = flexcut_rerun::colour_seq(1.0);
    let packed = u32::from_be_bytes(red) as f64;
    assert!(colours[k].numbers.contains(&packed), "the peak frame reaches the top colour");
    if peak[0].numbers[0] < 0.9 * top {
        assert!(!colours[0].numbers.contains(&packed), "a lower-stress frame does not");
    }
}

#[test]
fn system_modes_recording_animates_and_labels_every_mode() {
    let dir = tempfile::tempdir().unwrap();
    let model_path = readme_job(dir.path());
    let rrd = dir.path().join("modes.rrd");
    let (out, _) = flexcut_ok(&["system-modes", model_path.to_str().unwrap(), "--json", "--rrd", rrd.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f: Vec<f64> = v["frequencies_hz"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let d = read(&rrd).unwrap();
    assert_eq!(v["recording"]["modes"].as_u64().unwrap() as usize, f.len());
    for (i, fi) in f.iter().enumerate() {
        let n = i + 1;
        let label = &d.rows(&format!("modes/{n}/label"), "TextDocument:text");
        assert_eq!(label.len(), 1, "mode {n}");
        assert!(label[0].texts[0].contains(&format!("{fi:.4} Hz")), "mode {n}: {}", label[0].texts[0]);
        assert!(label[0].texts[0].contains("kinetic energy share"));
        // the damped values beside it are those of the damped mode of the same shape
        match &v["damped_pair"][i] {
            serde_json::Value::Null => assert!(!label[0].texts[0].contains("damping ratio"), "{}", label[0].texts[0]),
            p => {
                let j = p["damped"].as_u64().unwrap() as usize;
                let fd = v["damped_natural_frequencies_hz"][j].as_f64().unwrap();
                assert!(p["mac"].as_f64().unwrap() >= 0.5);
                assert!(label[0].texts[0].contains(&format!("damped: {fd:.4} Hz")), "{}", label[0].texts[0]);
            }
        }
        // the mode's tab shows the moving arm (rerun's own query matching)
        let surf = d.entity_paths().into_iter().find(|p| p.to_string() == format!("/modes/{n}/bodies/arm/surface")).expect("a surface part by part");
        assert!(d.views().iter().any(|vw| vw.class == "3D" && vw.name.starts_with(&format!("mode {n}: ")) && vw.shows(&surf)), "mode {n}'s view shows its surface");
        let frames = d.rows(&format!("modes/{n}/bodies/chassis"), "Transform3D:translation");
        assert_eq!(frames.len(), 24, "mode {n}: one period of 24 frames");
        assert!(frames.iter().all(|r| r.mode_phase.is_some() && r.sim_time.is_none()));
        assert_eq!(d.rows(&format!("modes/{n}/bodies/arm/surface"), "Mesh3D:vertex_positions").len(), 24);
        // colours once per mode (latest-at keeps them), no second amplification of a mode
        assert_eq!(d.rows(&format!("modes/{n}/bodies/arm/surface"), "Mesh3D:vertex_colors").len(), 1);
        assert!(!d.entities.contains_key(&format!("modes/{n}/bodies/arm/surface_amplified")));
    }
    // the machine at the linearisation state is drawn as well
    assert_eq!(d.rows("machine/bodies/arm/surface", "Mesh3D:vertex_positions").len(), 1);
    for vw in d.views() {
        assert!(d.entity_paths().iter().any(|p| vw.shows(p)), "view '{}' shows nothing", vw.name);
    }
    verify_with_rerun_cli(&rrd);
    // --fmax cuts the table and the recording alike
    let rrd2 = dir.path().join("modes2.rrd");
    let (out2, _) = flexcut_ok(&["system-modes", model_path.to_str().unwrap(), "--json", "--fmax", "100", "--rrd", rrd2.to_str().unwrap()]);
    let v2: serde_json::Value = serde_json::from_str(&out2).unwrap();
    let f2: Vec<f64> = v2["frequencies_hz"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(f2, f.iter().copied().filter(|x| *x <= 100.0).collect::<Vec<_>>());
    assert_eq!(read(&rrd2).unwrap().entities.keys().filter(|k| k.starts_with("modes/") && k.ends_with("/label")).count(), f2.len());
}

#[test]
fn component_modes_recording_matches_the_mode_table() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("arm_modes.rrd");
    let mesh = root().join("meshes/demo_arm/arm.msh");
    let (out, _) = flexcut_ok(&["modes", mesh.to_str().unwrap(), "--material", "steel", "--modes", "8", "--json", "--rrd", rrd.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f: Vec<f64> = v["frequencies_hz"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(f.len(), 8);
    let d = read(&rrd).unwrap();
    for (i, fi) in f.iter().enumerate() {
        let n = i + 1;
        let label = &d.rows(&format!("modes/{n}/label"), "TextDocument:text")[0].texts[0];
        assert!(label.contains(&format!("{fi:.6} Hz")), "{label}");
        let mut frames = d.rows(&format!("modes/{n}/surface"), "Mesh3D:vertex_positions").to_vec();
        assert_eq!(frames.len(), 24);
        frames.sort_by_key(|r| r.mode_phase.unwrap());
        assert!(frames.iter().enumerate().all(|(i, r)| r.mode_phase == Some(i as i64)));
        // frame 0 is the undeformed surface (sin 0 = 0); frame 6 is the quarter period, the
        // largest displacement: 5 % of the mesh's diagonal
        let (a, b) = (&frames[0].numbers, &frames[6].numbers);
        let dmax = a.chunks(3).zip(b.chunks(3)).map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()).fold(0.0, f64::max);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in a.chunks(3) {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
        assert!((dmax - 0.05 * diag).abs() < 1e-4 * diag, "mode {n}: {dmax} vs {}", 0.05 * diag);
    }
    verify_with_rerun_cli(&rrd);
}

#[test]
fn bad_recording_options_and_paths_are_clear_errors() {
    let model = root().join("tests/models/pendulum.urdf");
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).output().unwrap();
        (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).to_string())
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let m = model.to_str().unwrap();
    let (code, err) = run(&["simulate", m, "--duration", "0.01", "--out", out.to_str().unwrap(), "--rrd", "x.rrd", "--rrd-every", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("--rrd-every 0: expected K >= 1"), "{err}");
    let (code, err) = run(&["simulate", m, "--duration", "0.01", "--out", out.to_str().unwrap(), "--rrd", "x.rrd", "--rrd-amplify=-2"]);
    assert_eq!(code, 1);
    assert!(err.contains("--rrd-amplify -2: expected a factor > 0"), "{err}");
    // a directory that cannot be created: the error names the file
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let target = blocker.join("sub/run.rrd");
    let (code, err) = run(&["simulate", m, "--duration", "0.01", "--out", out.to_str().unwrap(), "--rrd", target.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains(&format!("{}: cannot write the recording", target.display())), "{err}");
    // a mesh without solid elements has no surface for the modes
    let beam = dir.path().join("beam.inp");
    flexcut_ok(&["generate", "beam", "--size", "1", "--cells", "10", "-o", beam.to_str().unwrap()]);
    let (code, err) = run(&["modes", beam.to_str().unwrap(), "--material", "steel", "--modes", "3", "--rrd", dir.path().join("b.rrd").to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("has no solid elements"), "{err}");
    assert!(!dir.path().join("b.rrd").exists());
}

/// A long run is decimated by default to about 2000 scene frames (and says so); its time
/// series keep every sample; --rrd-every 1 records every frame.
#[test]
fn long_runs_are_decimated_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let model = root().join("tests/models/pendulum.urdf");
    let rrd = dir.path().join("long.rrd");
    let out = dir.path().join("o");
    let (_, err) = flexcut_ok(&["simulate", model.to_str().unwrap(), "--duration", "2.5", "--step", "1e-3", "--out", out.to_str().unwrap(), "--rrd", rrd.to_str().unwrap()]);
    let (_, rows) = csv(&out.join("outputs.csv"));
    assert_eq!(rows.len(), 2501);
    assert!(err.contains("2501 output samples") && err.contains("every 2-th"), "{err}");
    let d = read(&rrd).unwrap();
    let body = d.entities.keys().find(|k| k.starts_with("machine/bodies/") && k.matches('/').count() == 2).unwrap().clone();
    assert_eq!(times(&d, &body, "Transform3D:translation").len(), 1251);
    let series = d.entities.keys().find(|k| k.starts_with("series/")).unwrap().clone();
    assert_eq!(d.rows(&series, "Scalars:scalars").len(), 2501);
    let rrd1 = dir.path().join("all.rrd");
    flexcut_ok(&["simulate", model.to_str().unwrap(), "--duration", "2.5", "--step", "1e-3", "--out", out.to_str().unwrap(), "--rrd", rrd1.to_str().unwrap(), "--rrd-every", "1"]);
    assert_eq!(times(&read(&rrd1).unwrap(), &body, "Transform3D:translation").len(), 2501);
}

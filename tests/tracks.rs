//! Track–ground penalty contact (issue 4 acceptance, track part; study 001 eqs. 2–3): a rigid
//! box on 8 rollers settles with total normal force m g and penetration m g / (n k_g); its
//! bounce, pitch and roll frequencies on the rollers equal the analytic ones; a block pushed
//! sideways needs mu F_n; the tractor advances at the prescribed v_tract over rough ground;
//! bad height-field files are clear errors.

mod common;

use std::f64::consts::PI;

use flexcut_dynamics::{Recorder, State, System, Workspace, initial, linear, statics};
use flexcut_model::Model;

use common::{channel, equilibrium_sample, model_in as load_in, rel};

fn simulate(m: &Model, t_end: f64, h: f64, equilibrium: bool) -> Recorder {
    common::simulate(m, t_end, h, None, equilibrium).0
}

/// m [kg], I_xx, I_yy, I_zz [kg m^2], k_g [N/m]
const M: f64 = 4000.0;
const IXX: f64 = 900.0;
const IYY: f64 = 2500.0;
const IZZ: f64 = 3000.0;
const KG: f64 = 1e8;
const G: f64 = 9.81;
/// roller x positions [m] on each side (y = +-0.8 m), 0.5 m below the centre of mass, r = 0.1 m
const XS: [f64; 4] = [-0.9, -0.3, 0.3, 0.9];
const YS: f64 = 0.8;
const ZR: f64 = -0.5;
const R: f64 = 0.1;

/// A box on a floating joint (centre of mass at the link origin) with a left and a right
/// track of four rollers each. `z0` is the initial height of the centre of mass.
fn box_model(z0: f64, track: &str, extra: &str) -> String {
    let mut markers = String::new();
    for (side, y) in [("l", YS), ("r", -YS)] {
        for (i, x) in XS.iter().enumerate() {
            markers.push_str(&format!("  <flexcut:marker name=\"{side}{i}\" link=\"box\" xyz=\"{x} {y} {ZR}\"/>\n"));
        }
    }
    format!(
        r#"<robot name="box_on_tracks" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="box"><inertial><mass value="{M}"/><inertia ixx="{IXX}" iyy="{IYY}" izz="{IZZ}" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="box"/><origin xyz="0 0 {z0}"/><axis xyz="1 0 0"/></joint>
{markers}  <flexcut:marker name="cg" link="box"/>
  <flexcut:track name="left" rollers="l0 l1 l2 l3" radius="{R}" kg="{KG}" {track}/>
  <flexcut:track name="right" rollers="r0 r1 r2 r3" radius="{R}" kg="{KG}" {track}/>
  <flexcut:gravity xyz="0 0 -{G}"/>
  <flexcut:sensor name="left" type="element" element="left"/>
  <flexcut:sensor name="right" type="element" element="right"/>
  <flexcut:sensor name="cg" type="marker" marker="cg"/>
  <flexcut:sensor name="cgv" type="marker" marker="cg" quantity="velocity"/>
{extra}</robot>"#
    )
}

/// Dropped from 0.1 mm of penetration, the box settles (contact damping) with total normal
/// force m g to 1e-6 and every roller at the penetration of the contact law for m g / n:
/// m g / (n k_g) + delta_0 / 2 (the stiffness builds up over the first delta_0, track.rs).
#[test]
fn box_on_rollers_settles_with_total_normal_force_m_g() {
    let dir = tempfile::tempdir().unwrap();
    let m = load_in(dir.path(), &box_model(-ZR + R - 1e-4, "", "")).unwrap();
    let rec = simulate(&m, 1.0, 1e-3, false);
    let n = rec.time.len() - 1;
    let total = channel(&rec, "left.normal_total [N]")[n] + channel(&rec, "right.normal_total [N]")[n];
    assert!(rel(total, M * G) < 1e-6, "total normal force {total} N vs m g {} N", M * G);
    let expect = M * G / (8.0 * KG) + 0.5 * flexcut_elements::track::CONTACT_ONSET;
    for side in ["left", "right"] {
        for i in 1..=4 {
            let d = channel(&rec, &format!("{side}.r{i}.penetration [m]"))[n];
            assert!(rel(d, expect) < 1e-5, "{side} roller {i}: {d} m vs {expect} m");
        }
        assert_eq!(channel(&rec, &format!("{side}.in_contact [-]"))[n], 4.0);
    }
}

/// Static equilibrium on the rollers, then the system modes. With the rollers' centres a
/// distance h = 0.5 m below the centre of mass and their ground contacts h_c = h + r = 0.6 m
/// below it, the potential sum 1/2 k_g delta_i^2 of a pitch rotation theta (delta_i = delta_0
/// + x_i theta + z_i theta^2 / 2, k_g delta_0 = m g / n) gives K_pitch = k_g sum x_i^2 - m g h;
/// bounce K = n k_g. The sticking friction bristles (stiffness sigma = k_g, at the contact
/// points) couple sway y and roll phi: K = n sigma [[1, h_c], [h_c, h_c^2]] + diag(0, k_g sum
/// y_i^2 - m g h), M = diag(m, I_xx); yaw: K = sigma sum x_i^2 (lateral friction only). Frequencies from
/// det(K - omega^2 M) = 0 over 2 pi. (There is no longitudinal friction: surge is free.)
#[test]
fn bounce_pitch_and_roll_frequencies_on_the_rollers_are_analytic() {
    let dir = tempfile::tempdir().unwrap();
    let m = load_in(dir.path(), &box_model(-ZR + R - 1e-4, "", "")).unwrap();
    let sys = System::new(&m);
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut ws).unwrap();
    let rep = statics::equilibrium(&sys, &mut st, &mut ws).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::new(&sys);
    rec.statics = true;
    rec.sample(&sys, &st, &mut ws);
    let total = channel(&rec, "left.normal_total [N]")[0] + channel(&rec, "right.normal_total [N]")[0];
    assert!(rel(total, M * G) < 1e-9, "static total {total} N ({rep:?})");
    let lin = linear::linearize(&sys, &st, &mut ws).unwrap();
    let modes = linear::modes(&sys, &lin).unwrap();
    let f: Vec<f64> = modes.undamped.iter().map(|m| m.frequency_hz).collect();
    let (h, hc, n) = (-ZR, -ZR + R, 8.0);
    let sx2: f64 = 2.0 * XS.iter().map(|x| x * x).sum::<f64>();
    let sy2 = n * YS * YS;
    let hz = |w2: f64| w2.sqrt() / (2.0 * PI);
    let bounce = hz(n * KG / M);
    let pitch = hz((KG * sx2 - M * G * h) / IYY);
    let yaw = hz(KG * sx2 / IZZ);
    // sway-roll pair: det([[a - w2 m, b], [b, c - w2 I]]) = 0
    let (a, b, c) = (n * KG, n * KG * hc, n * KG * hc * hc + KG * sy2 - M * G * h);
    let (qa, qb, qc) = (M * IXX, -(a * IXX + c * M), a * c - b * b);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let (sway_roll_1, sway_roll_2) = (hz((-qb - disc) / (2.0 * qa)), hz((-qb + disc) / (2.0 * qa)));
    for (what, want) in [("bounce", bounce), ("pitch", pitch), ("yaw", yaw), ("sway-roll 1", sway_roll_1), ("sway-roll 2", sway_roll_2)] {
        let best = f.iter().cloned().fold(f64::INFINITY, |b, x| if (x - want).abs() < (b - want).abs() { x } else { b });
        assert!(rel(best, want) < 1e-5, "{what}: {want} Hz expected, modes {f:?}");
    }
}

/// A lateral push of 1.1 mu m g slides the block with acceleration 0.1 mu g; under 0.9 mu m g
/// it sticks (Dahl bristles: a presliding deflection below mu F_n / sigma, no creep).
#[test]
fn block_pushed_sideways_needs_mu_times_the_normal_force() {
    let dir = tempfile::tempdir().unwrap();
    let mu = 0.6;
    let accel = |ratio: f64| {
        let push = format!(
            r#"  <flexcut:force name="push" marker="cg" fy="{}"/>
  <flexcut:solver step="1e-3" start="assembly"/>
"#,
            ratio * mu * M * G
        );
        let m = load_in(dir.path(), &box_model(-ZR + R - M * G / (8.0 * KG), "", &push)).unwrap();
        let rec = simulate(&m, 0.6, 1e-3, false);
        let vy = channel(&rec, "cgv.y [m/s]");
        let t = &rec.time;
        let i1 = t.iter().position(|&x| x >= 0.3).unwrap();
        let n = t.len() - 1;
        ((vy[n] - vy[i1]) / (t[n] - t[i1]), vy[n])
    };
    let (a, _) = accel(1.1);
    let want = 0.1 * mu * G;
    assert!(rel(a, want) < 1e-2, "sliding acceleration {a} m/s^2 vs {want} m/s^2");
    let (a, v) = accel(0.9);
    assert!(v.abs() < 1e-6 && a.abs() < 1e-4, "speed {v} m/s, acceleration {a} m/s^2 under 0.9 mu F_n");
}

/// Study 001 prescribes the tractor's longitudinal motion at a constant v_tract (12 mm/s is
/// one of its test speeds): a floating joint with a constant-speed driver along x. Over a
/// rough ground (RMS 5 mm) the box advances exactly at v_tract while the rollers follow the
/// ground; the mean total normal force stays m g.
#[test]
fn tractor_advances_at_v_tract_over_rough_ground() {
    let dir = tempfile::tempdir().unwrap();
    let v = 0.012;
    let extra = format!(
        r#"  <flexcut:driver joint="free" type="constant_speed" speed="{v}"/>
  <flexcut:solver step="1e-3"/>
"#
    );
    let ground = r#"ground="rough" ground_roughness="0.005" ground_correlation="0.3" ground_origin="-3 -2" ground_size="6 4" ground_cell="0.05" ground_height="0""#;
    let extra = extra.replace("<flexcut:solver step=\"1e-3\"/>", "<flexcut:solver step=\"1e-3\" start=\"assembly\"/>");
    // dropped from 2 cm above the mean ground (RMS 5 mm), it lands and settles while it drives
    let m = load_in(dir.path(), &box_model(-ZR + R + 0.02, ground, &extra)).unwrap();
    let rec = simulate(&m, 2.0, 1e-3, false);
    let x = channel(&rec, "cg.x [m]");
    let n = rec.time.len() - 1;
    assert!((x[n] - x[0] - v * rec.time[n]).abs() < 1e-9, "advanced {} m in {} s", x[n] - x[0], rec.time[n]);
    let tot: Vec<f64> = (0..=n).map(|i| channel(&rec, "left.normal_total [N]")[i] + channel(&rec, "right.normal_total [N]")[i]).collect();
    let mean = tot[n / 2..].iter().sum::<f64>() / (n - n / 2 + 1) as f64;
    assert!(rel(mean, M * G) < 1e-3, "mean normal force {mean} N");
    assert!(channel(&rec, "left.off_field [-]").iter().all(|&c| c == 0.0));
}

#[test]
fn missing_height_field_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let err = load_in(dir.path(), &box_model(0.6, r#"ground="file" ground_file="nowhere.asc""#, "")).unwrap_err();
    assert!(err.contains("nowhere.asc") && err.contains("cannot read the height-field file") && err.contains("m.urdf:14"), "{err}");
}

#[test]
fn malformed_height_field_file_is_an_error_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ground.asc"), "ncols 4\nnrows 3\nxllcorner -2\nyllcorner -2\ncellsize 1\n0 0 0 0\n0 0 0\n0 0 0 0\n").unwrap();
    let err = load_in(dir.path(), &box_model(0.6, r#"ground_file="ground.asc""#, "")).unwrap_err();
    assert!(err.contains("ground.asc:7: 3 values in this row, expected ncols = 4"), "{err}");
    std::fs::write(dir.path().join("ground.asc"), "ncols 4\nnrows 3\nxllcorner -2\nyllcorner -2\ncellsize 1\nNODATA_value -9999\n0 0 0 0\n0 -9999 0 0\n0 0 0 0\n").unwrap();
    let err = load_in(dir.path(), &box_model(0.6, r#"ground_file="ground.asc""#, "")).unwrap_err();
    assert!(err.contains("ground.asc:8: column 2: no-data cell"), "{err}");
}

/// A valid ESRI grid of the plane z = 0.001 y (first row = largest y, as the format says):
/// in the static solution the left track (y = +0.8 m) stands 1.6 mm higher than the right.
#[test]
fn height_field_from_an_esri_grid_is_used() {
    let dir = tempfile::tempdir().unwrap();
    // 5 x 5 cells of 1 m centred from (-2, -2) to (2, 2)
    let mut text = String::from("ncols 5\nnrows 5\nxllcenter -2\nyllcenter -2\ncellsize 1\n");
    for row in 0..5 {
        let h = 0.001 * (2.0 - row as f64);
        text.push_str(&format!("{h} {h} {h} {h} {h}\n"));
    }
    std::fs::write(dir.path().join("ground.asc"), text).unwrap();
    let sensors = r#"  <flexcut:sensor name="l0" type="marker" marker="l0"/>
  <flexcut:sensor name="r0" type="marker" marker="r0"/>
"#;
    // start with both tracks in contact (left 1.8 mm, right 0.2 mm deep): balanced on one line
    // of rollers the static Newton iteration has no tangent to follow (see README, statics)
    let m = load_in(dir.path(), &box_model(-ZR + R - 1e-3, r#"ground_file="ground.asc""#, sensors)).unwrap();
    let (rec, _) = equilibrium_sample(&m);
    let dz = channel(&rec, "l0.z [m]")[0] - channel(&rec, "r0.z [m]")[0];
    assert!((dz - 0.0016).abs() < 1e-7, "left-right height difference {dz} m");
    let l = channel(&rec, "left.normal_total [N]")[0];
    let r = channel(&rec, "right.normal_total [N]")[0];
    // the normals lean by 1 mrad: their lateral part, held by the sticking rollers 0.6 m below
    // the centre of mass, shifts m g * 1e-3 * 0.6 / 1.6 = 14.7 N from one track to the other
    assert!(rel(l + r, M * G) < 1e-5, "{l} N + {r} N");
    assert!(((r - l) / 2.0 - M * G * 1e-3 * (-ZR + R) / (2.0 * YS)).abs() < 0.5, "{l} N, {r} N");
}

/// Rollers at the interface nodes of a flexible undercarriage: a free steel beam (1 x 0.1 x
/// 0.05 m, Craig–Bampton, 12 modes) stands on two rollers at its end interfaces. In the static
/// equilibrium they carry its weight, half each (symmetry), and the penetration is
/// m g / (2 k_g) plus nothing else: the beam's own sag between the supports does not change
/// the contact forces of a statically determinate support. A soft roll bushing holds the
/// rotation about the line through the two rollers, which nothing else fixes.
#[test]
fn rollers_at_interface_nodes_of_a_flexible_body_carry_its_weight() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = common::beam_superelement(dir.path(), "frame", flexcut_fe::mesh::ElementKind::Hex20, [1.0, 0.1, 0.05], [20, 2, 1], 12);
    let mass = 7850.0 * 1.0 * 0.1 * 0.05;
    let kg = 1e7;
    let r = 0.05;
    let text = format!(
        r#"<robot name="flex_undercarriage" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="frame"/>
  <joint name="free" type="floating"><parent link="world"/><child link="frame"/><origin xyz="0 0 {z0}"/></joint>
  <flexcut:flexible link="frame" file="{}" xyz="0 -0.05 -0.025" damping="0.05"/>
  <flexcut:attach joint="free" child_interface="xmin"/>
  <flexcut:marker name="front" link="frame" interface="xmax"/>
  <flexcut:marker name="rear" link="frame" interface="xmin"/>
  <flexcut:marker name="hold" link="world" xyz="0 0 {z0}"/>
  <flexcut:bushing name="roll" marker1="hold" marker2="rear" krx="1e3"/>
  <flexcut:track name="track" rollers="rear front" radius="{r}" kg="{kg}"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:sensor name="track" type="element" element="track"/>
</robot>"#,
        fxb.display(),
        z0 = r - 1e-4
    );
    let m = load_in(dir.path(), &text).unwrap_or_else(|e| panic!("{e}"));
    let (rec, _) = equilibrium_sample(&m);
    let total = channel(&rec, "track.normal_total [N]")[0];
    assert!(rel(total, mass * G) < 1e-6, "{total} N vs m g {} N", mass * G);
    for i in 1..=2 {
        let fi = channel(&rec, &format!("track.r{i}.normal [N]"))[0];
        assert!(rel(fi, mass * G / 2.0) < 1e-6, "roller {i}: {fi} N");
        let d = channel(&rec, &format!("track.r{i}.penetration [m]"))[0];
        assert!(rel(d, mass * G / (2.0 * kg) + 0.5 * flexcut_elements::track::CONTACT_ONSET) < 1e-6, "roller {i}: {d} m");
    }
}

//! The energy balance of a run (crates/flexcut-dynamics/src/energy.rs) against closed-form
//! energies, and the cost of long runs (issue 17: long runs that stay healthy).

mod common;

use flexcut_dynamics::{Recorder, Stats};

/// g [m/s^2], the models' gravity
const G: f64 = 9.81;

/// The 2 kg point-like bob 0.5 m from a revolute pivot about y of tests/models/pendulum.urdf,
/// released from `theta0` [rad] (0: hanging) under gravity, with spectral radius `rho`, its bob
/// position recorded.
fn pendulum(theta0: f64, rho: f64) -> String {
    let text = include_str!("../../../tests/models/pendulum.urdf").to_string();
    let out = text.replace(r#"position="0.2""#, &format!(r#"position="{theta0}""#)).replace(r#"rho_inf="1.0""#, &format!(r#"rho_inf="{rho}""#)).replace(
        "<flexcut:solver",
        &format!("<flexcut:marker name=\"bob_centre\" link=\"arm\" xyz=\"0 0 -0.5\"/>\n  <flexcut:gravity xyz=\"0 0 -{G}\"/>\n  <flexcut:sensor name=\"bob_centre\" type=\"marker\" marker=\"bob_centre\" quantity=\"position\"/>\n  <flexcut:solver"),
    );
    assert!(out.contains(&format!(r#"rho_inf="{rho}""#)) && out.contains("bob_centre"), "tests/models/pendulum.urdf changed");
    out
}

/// Runs `m` from its assembled start to `t_end` [s] with output every `output` [s] (else every
/// step), recording the energy channels too.
fn simulate(m: &flexcut_model::Model, t_end: f64, output: Option<f64>) -> (Recorder, Stats) {
    common::run_recorded(m, t_end, m.solver.step, output, false)
}

fn last(rec: &Recorder, name: &str) -> f64 {
    *common::channel(rec, name).last().unwrap()
}

/// Gravity's work on a pendulum is m g times the height the bob lost (closed form), the
/// kinetic energy is that work (no other source), and the trapezoidal rule (rho_inf = 1) adds
/// or removes next to nothing.
#[test]
fn gravity_work_on_a_pendulum_is_m_g_times_the_height_lost() {
    let m = common::load(&pendulum(std::f64::consts::FRAC_PI_2, 1.0));
    let (rec, _) = simulate(&m, 1.3, None);
    let z = common::channel(&rec, "bob_centre.z [m]");
    let (z0, z1) = (z[0], *z.last().unwrap());
    let mgl = 2.0 * G * 0.5;
    let w_g = last(&rec, "energy.work.gravity [J]");
    let expected = 2.0 * G * (z0 - z1);
    assert!((w_g - expected).abs() < 1e-4 * mgl, "gravity work {w_g} J, m g (z0 - z1) = {expected} J");
    let t = last(&rec, "energy.kinetic.arm [J]");
    assert!((t - expected).abs() < 1e-4 * mgl, "kinetic energy {t} J, gravity work {expected} J");
    let num = last(&rec, "energy.total.numerical [J]");
    assert!(num.abs() < 1e-5 * mgl, "the trapezoidal rule added {num} J of {mgl} J");
    // an ideal joint does no work
    assert!(last(&rec, "energy.work.joints [J]").abs() < 1e-6 * mgl);
}

/// With rho_inf < 1 generalized-alpha removes energy from a mode with omega h = 0.32 (Chung &
/// Hulbert 1993), never adds it: a 1 kg slider on a 1e5 N/m spring released 10 mm from its free
/// length (E0 = 1/2 k x0^2 = 5 J). The spring's work is minus the change of its closed-form
/// potential 1/2 k (L - L0)^2, so the numerical energy is the change of T + V.
#[test]
fn numerical_damping_removes_energy() {
    let text = r#"<robot name="oscillator" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="slider"><inertial><mass value="1"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="world"/><child link="slider"/><axis xyz="1 0 0"/></joint>
  <flexcut:marker name="anchor" link="world" xyz="-1 0 0"/>
  <flexcut:marker name="eye" link="slider"/>
  <flexcut:spring name="spring" marker1="anchor" marker2="eye" k="1e5" length0="0.99"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver step="1e-3" rho_inf="0.6" start="assembly" newton_tol="1e-12"/>
  <flexcut:sensor name="spring" type="element" element="spring"/>
</robot>"#;
    let m = common::load(text);
    let (rec, _) = simulate(&m, 1.0, None);
    let e0 = 0.5 * 1e5 * 0.01f64.powi(2);
    let len = common::channel(&rec, "spring.length [m]");
    let w = common::channel(&rec, "energy.work.spring [J]");
    let num = common::channel(&rec, "energy.total.numerical [J]");
    for (k, (&l, &wk)) in len.iter().zip(w).enumerate() {
        // 1/2 (f_n + f_n+1) . Delta is exact for a linear spring
        let v = 0.5 * 1e5 * (l - 0.99).powi(2);
        assert!((wk + v - e0).abs() < 1e-9 * e0, "sample {k}: spring work {wk} J, -(V - V0) = {} J", e0 - v);
        assert!(num[k] < 1e-9 * e0, "sample {k}: the integrator added {} J of {e0} J", num[k]);
    }
    let (mid, end) = (num[num.len() / 2], *num.last().unwrap());
    eprintln!("numerical energy: {mid:.4} J at 0.5 s, {end:.4} J at 1 s of E0 = {e0} J");
    assert!(end < mid && mid < -0.05 * e0, "the removed energy grows: {mid} J at half time, {end} J at the end");
}

/// A driver that spins a flywheel (I = 10 kg m^2) up to omega = 5 rad/s supplies its kinetic
/// energy 1/2 I omega^2 = 125 J (closed form).
#[test]
fn a_driver_supplies_the_kinetic_energy_of_the_flywheel_it_spins_up() {
    let text = r#"<robot name="flywheel" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="wheel"><inertial><mass value="50"/><inertia ixx="5" iyy="5" izz="10" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="world"/><child link="wheel"/><axis xyz="0 0 1"/></joint>
  <flexcut:driver joint="spin" type="ramp" speed="5" ramp_time="0.5"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver step="1e-3" rho_inf="0.8" start="assembly" newton_tol="1e-12"/>
</robot>"#;
    let m = common::load(text);
    let (rec, _) = simulate(&m, 1.0, None);
    let w = last(&rec, "energy.work.spin.driver [J]");
    let t = last(&rec, "energy.kinetic.wheel [J]");
    assert!((t - 125.0).abs() < 1e-6 * 125.0, "kinetic energy {t} J, 1/2 I omega^2 = 125 J");
    assert!((w - 125.0).abs() < 1e-3 * 125.0, "driver work {w} J, 1/2 I omega^2 = 125 J");
}

/// Regression (issue 17): a step shortened to land on an output time differed from the step
/// size by the round-off of t, which exceeded the 1e-12 h the iteration matrix was kept for
/// once t passed 8 s at h = 1 ms: every step from then on rebuilt it (999 of 1000 on the EBZ75
/// from 8 to 9 s, 8x the cost per simulated second). Here a pendulum with 2 ms outputs keeps
/// its matrix through 12 s.
#[test]
fn regression_iteration_matrix_was_rebuilt_every_step_after_8_s() {
    let m = common::load(&pendulum(0.3, 0.8));
    let (_, stats) = simulate(&m, 12.0, Some(2e-3));
    let tl = &stats.timeline;
    assert_eq!(tl.len(), 12, "one stretch per simulated second: {tl:?}");
    let first = tl[1].factorizations.max(1);
    for iv in &tl[8..] {
        assert!(iv.factorizations <= 3 * first, "from t = 8 s on: {} factorisations in the second ending at {} s, {} in the second one", iv.factorizations, iv.t_end_s, first);
        assert!(iv.factorizations < 100, "{iv:?}");
    }
    // the output times are t0 + k dt, not a drifting sum
    assert_eq!(tl.last().unwrap().t_end_s, 12.0);
}

/// Regression: the kinetic energy was 1/2 v^T M v with the mass matrix of the last assembly,
/// which Newton iterations without a rebuild no longer refresh; for a body whose frame is not
/// at its centre of mass M turns with the body, so a tumbling free body's kinetic energy
/// drifted. Free flight without gravity conserves it (analytically: 1/2 m v_c^2 + 1/2 w^T J_c w
/// with v_c and w constant in magnitude), and the trapezoidal rule keeps it.
#[test]
fn regression_kinetic_energy_used_a_stale_mass_matrix() {
    let text = r#"<robot name="tumble" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="box"><inertial><origin xyz="0.4 0.1 0"/><mass value="3"/><inertia ixx="0.2" iyy="0.3" izz="0.4" ixy="0.01" ixz="0" iyz="0.02"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="box"/></joint>
  <flexcut:initial link="box" linear="0.2 0 0.1" angular="1.5 4 -2.5" frame="world"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver step="1e-3" rho_inf="1" start="assembly"/>
</robot>"#;
    let m = common::load(text);
    let (rec, _) = simulate(&m, 1.0, None);
    let t = common::channel(&rec, "energy.kinetic.box [J]");
    let (t0, spread) = (t[0], t.iter().fold(0.0f64, |a, v| a.max((v - t[0]).abs())));
    assert!(t0 > 1.0, "the start's kinetic energy {t0} J");
    // measured: 3.0e-6 of t0 (2.6 J of 8.3 J with the stale matrix); the spread does not
    // fall with h (2.0e-5 J at h = 0.5 ms), so it is the Newton tolerance's, not the rule's
    assert!(spread < 1e-5 * t0, "kinetic energy of free flight varies by {spread} J of {t0} J");
}

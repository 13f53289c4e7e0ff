//! The Spec API: a model built from text, without a file; edits through `Spec::set` reach the
//! compiled model, and a problem is reported at its line of the text.

use flexcut_model::{Registry, Spec, compile};

const PENDULUM: &str = r#"<robot name="pendulum" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="arm">
    <inertial><origin xyz="0 0 -0.5"/><mass value="2.0"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="pivot" type="continuous"><parent link="world"/><child link="arm"/><axis xyz="0 1 0"/></joint>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="1e-3" duration="2"/>
</robot>
"#;

#[test]
fn a_spec_from_text_compiles_and_its_edits_reach_the_model() {
    let reg = Registry::default();
    let mut spec = Spec::from_text(PENDULUM, "pendulum.urdf", ".");
    let m = compile(&spec, &reg).unwrap();
    assert_eq!(m.bodies.len(), 1);
    assert_eq!(m.bodies[0].mass(), 2.0);
    assert_eq!((m.solver.step, m.solver.duration), (1e-3, 2.0));
    spec.set("solver", "duration", "7.5").unwrap();
    spec.set("gravity", "xyz", "0 0 -1.62").unwrap();
    let m = compile(&spec, &reg).unwrap();
    assert_eq!(m.solver.duration, 7.5);
    assert_eq!(m.gravity.z, -1.62);
}

#[test]
fn a_bad_value_set_in_a_spec_is_reported_at_its_line() {
    let mut spec = Spec::from_text(PENDULUM, "pendulum.urdf", ".");
    spec.set("solver", "step", "-1").unwrap();
    let err = compile(&spec, &Registry::default()).unwrap_err().to_string();
    assert!(err.contains("pendulum.urdf:9:") && err.contains("step"), "{err}");
}

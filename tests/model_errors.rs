//! Bad machine models: one test per case, asserting the message and the line (issue 3
//! acceptance), through the command line so exit codes and the absence of panics count too.

use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!err.contains("panicked"), "{err}");
    (out.status.code().unwrap_or(-1), err)
}

fn expect(dir: &Path, text: &str, needles: &[&str]) {
    let p = dir.join("m.urdf");
    std::fs::write(&p, text).unwrap();
    let (code, err) = run(&["equilibrium", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    for n in needles {
        assert!(err.contains(n), "expected '{n}' in:\n{err}");
    }
}

const HEAD: &str = r#"<robot name="t" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
"#;
const ARM: &str = r#"  <link name="arm"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
"#;

#[test]
fn malformed_xml() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}{ARM}  <joint name=\"j\" type=\"fixed\"><parent link=\"world\"/>\n</robot>"), &["m.urdf:5:", "malformed XML"]);
}

#[test]
fn unknown_extension_element() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}{ARM}  <flexcut:hydrant name=\"h\"/>\n</robot>"), &["m.urdf:4:", "unknown extension element <flexcut:hydrant>", "spring"]);
}

#[test]
fn unknown_extension_attribute() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}{ARM}  <flexcut:gravity xyz=\"0 0 -9.81\" strength=\"2\"/>\n</robot>"), &["m.urdf:4:", "unknown attribute 'strength'"]);
}

#[test]
fn missing_superelement_file() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}  <link name=\"boom\"/>\n  <flexcut:flexible link=\"boom\" file=\"boom.fxb\"/>\n</robot>"), &["m.urdf:4:", "boom.fxb does not exist", "flexcut reduce"]);
}

#[test]
fn joint_to_unknown_link() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}{ARM}  <joint name=\"j\" type=\"revolute\">\n    <parent link=\"world\"/><child link=\"boom\"/></joint>\n</robot>"), &["m.urdf:4:", "joint 'j': child link 'boom' is not defined"]);
}

#[test]
fn interface_node_not_in_the_superelement() {
    let dir = tempfile::tempdir().unwrap();
    // a real super-element with interfaces xmin and xmax
    let fxb = dir.path().join("b.fxb");
    let mesh = dir.path().join("b.inp");
    let exe = env!("CARGO_BIN_EXE_flexcut");
    assert!(Command::new(exe).args(["generate", "box", "--elements", "hex8i", "--size", "1,0.1,0.1", "--cells", "6,1,1", "-o", mesh.to_str().unwrap()]).status().unwrap().success());
    assert!(Command::new(exe).args(["reduce", mesh.to_str().unwrap(), "--interface", "xmin", "--interface", "xmax", "--modes", "4", "-o", fxb.to_str().unwrap()]).status().unwrap().success());
    let text = format!(
        "{HEAD}  <link name=\"boom\"/>\n  <joint name=\"j\" type=\"fixed\"><parent link=\"world\"/><child link=\"boom\"/></joint>\n  <flexcut:flexible link=\"boom\" file=\"b.fxb\"/>\n  <flexcut:attach joint=\"j\" child_interface=\"pin_c\"/>\n</robot>"
    );
    expect(dir.path(), &text, &["m.urdf:4:", "no interface node 'pin_c'", "xmin, xmax"]);
}

#[test]
fn zero_mass() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}  <link name=\"arm\"><inertial><mass value=\"0\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n</robot>"), &["m.urdf:3:", "link 'arm': mass 0 kg must be > 0"]);
}

#[test]
fn missing_inertial_and_bad_inertia() {
    let dir = tempfile::tempdir().unwrap();
    expect(dir.path(), &format!("{HEAD}  <link name=\"arm\"/>\n</robot>"), &["m.urdf:3:", "link 'arm' has no <inertial>"]);
    expect(dir.path(), &format!("{HEAD}  <link name=\"arm\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"3\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n</robot>"), &["m.urdf:3:", "not physical", "triangle inequality"]);
}

#[test]
fn every_problem_is_reported_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{HEAD}  <link name=\"arm\"/>\n  <flexcut:spring name=\"s\" marker1=\"nowhere\" marker2=\"arm.tip\" k=\"-5\"/>\n  <flexcut:solver rho_inf=\"1.5\"/>\n</robot>");
    expect(dir.path(), &text, &["5 problems", "m.urdf:3:", "m.urdf:4:", "marker1=\"nowhere\"", "marker2=\"arm.tip\"", "k=\"-5\"", "m.urdf:5:", "rho_inf"]);
}

/// Regression (cascading reports): a joint rejected for a misplaced interface left its child
/// links without a pose, reported as "part of a joint cycle", and every sensor on the joint as
/// "joint not defined". One mistake must give one report.
#[test]
fn regression_rejected_joint_cascaded_into_cycle_and_sensor_reports() {
    let dir = tempfile::tempdir().unwrap();
    let fxb = dir.path().join("b.fxb");
    let mesh = dir.path().join("b.inp");
    let exe = env!("CARGO_BIN_EXE_flexcut");
    assert!(Command::new(exe).args(["generate", "box", "--elements", "hex8i", "--size", "1,0.1,0.1", "--cells", "6,1,1", "-o", mesh.to_str().unwrap()]).status().unwrap().success());
    assert!(Command::new(exe).args(["reduce", mesh.to_str().unwrap(), "--interface", "xmin", "--interface", "xmax", "--modes", "4", "-o", fxb.to_str().unwrap()]).status().unwrap().success());
    // the interface xmin is at (0, 0.05, 0.05) in the mesh: the joint frame is 0.07 m off
    let text = format!(
        "{HEAD}  <link name=\"boom\"/>\n{}  <joint name=\"j\" type=\"revolute\"><parent link=\"world\"/><child link=\"boom\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"0\" velocity=\"0\"/></joint>\n  <joint name=\"k\" type=\"fixed\"><parent link=\"boom\"/><child link=\"arm\"/><origin xyz=\"1 0.05 0.05\"/></joint>\n  <flexcut:flexible link=\"boom\" file=\"b.fxb\"/>\n  <flexcut:attach joint=\"j\" child_interface=\"xmin\"/>\n  <flexcut:attach joint=\"k\" parent_interface=\"xmax\"/>\n  <flexcut:sensor name=\"j\" type=\"joint\" joint=\"j\"/>\n</robot>",
        ARM
    );
    let p = dir.path().join("m.urdf");
    std::fs::write(&p, &text).unwrap();
    let (code, err) = run(&["equilibrium", p.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("1 problem") && err.contains("joint 'j': interface node 'xmin'"), "{err}");
    assert!(!err.contains("cycle") && !err.contains("not defined"), "{err}");
}

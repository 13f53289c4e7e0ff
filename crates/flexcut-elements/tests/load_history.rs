//! `<flexcut:load_history>` driving a free 2 kg mass on a slide (no gravity): a triangular
//! force pulse read from a CSV, 0 to 5 N over 0.5 s and back to 0 N at 1 s, nothing after it.
//! Closed form: the impulse 2.5 N s leaves 1.25 m/s; x(1) = 0.625 m (integrating a = F / m
//! twice over the two ramps), x(2) = 0.625 + 1.25 = 1.875 m. (A pulse that ends in a jump
//! moves the mass half a step's impulse further: the integrator averages a discontinuous
//! force over the step.) The same file in the marker's axes turned onto the slide gives the
//! same motion; a file without a load column is refused with its name.

mod common;

use flexcut_model::Spec;

fn model(dir: &std::path::Path, marker_rpy: &str, extra: &str) -> Result<flexcut_model::Model, String> {
    let text = format!(
        r#"<robot name="lh" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="mass"><inertial><mass value="2"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="world"/><child link="mass"/><axis xyz="0 0 1"/></joint>
  <flexcut:marker name="m" link="mass" rpy="{marker_rpy}"/>
  <flexcut:load_history name="push" marker="m" file="load.csv" {extra}/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver start="assembly"/>
  <flexcut:sensor name="slide" type="joint" joint="slide"/>
</robot>"#
    );
    flexcut_model::compile(&Spec::from_text(text, dir.join("m.urdf"), dir), &flexcut_elements::registry()).map_err(|e| e.to_string())
}

fn positions(m: &flexcut_model::Model) -> (f64, f64) {
    let (rec, _) = common::simulate(m, 2.0, 1e-3, Some(0.5), false);
    let q = common::channel(&rec, "slide.q [m]");
    let at = |t: f64| q[rec.time.iter().position(|x| (x - t).abs() < 1e-9).unwrap()];
    (at(1.0), at(2.0))
}

#[test]
fn a_force_pulse_from_a_file_moves_a_free_mass_as_the_closed_form_says() {
    let dir = tempfile::tempdir().unwrap();
    // the pulse sampled every 0.1 s, its peak on a sample: linear interpolation is exact
    let mut csv = String::from("time [s],fz [N],fx [N]\n");
    for k in 0..=10 {
        let t = k as f64 * 0.1;
        let f = 10.0 * t.min(1.0 - t);
        csv.push_str(&format!("{t},{f},{f}\n"));
    }
    std::fs::write(dir.path().join("load.csv"), &csv).unwrap();
    let (x1, x2) = positions(&model(dir.path(), "0 0 0", r#"prefix="""#).unwrap());
    let (w1, w2) = (0.625, 1.875);
    assert!(common::rel(x1, w1) < 1e-4 && common::rel(x2, w2) < 1e-4, "x(1) = {x1} m (closed form {w1}), x(2) = {x2} m ({w2})");
    // frame="marker": the file's fx along the marker's x, turned onto world z; fz then along
    // world -x, which the slide does not move along
    let (y1, y2) = positions(&model(dir.path(), "0 -1.5707963267948966 0", r#"frame="marker""#).unwrap());
    assert!(common::rel(y1, w1) < 1e-4 && common::rel(y2, w2) < 1e-4, "{y1} {y2}");
    // a file without the prefixed columns: refused, naming the file and the columns it lacks
    let e = model(dir.path(), "0 0 0", r#"prefix="cut.""#).unwrap_err();
    assert!(e.contains("m.urdf:6") && e.contains("load.csv") && e.contains("none of the load columns `cut.fx [N]`"), "{e}");
}

//! Cutting-head models the cutting tests and the root package's tests share.

// helpers shared by this crate's test files: `pub` for them, not an API
#![allow(unreachable_pub)]

/// Study 000's bench head (its section "Cutting experimental bench"; docs/references.md): diameter 350 mm, 36 r/min, swing 1 m/min,
/// pick-force formula with the seed values; its 41 picks (the study does not publish their
/// table) sit on 3 spiral starts over 14 cutting lines 25 mm apart, the last line with two
/// (an explicit pick table). A longitudinal head (axis into the face) embedded `depth` into the face swings
/// sideways (+y) into the side wall of its sump hole. The rock grid's depth direction is the
/// direction the head advances into the rock, here the swing: the rock frame's x axis is -y,
/// the grid spans the face plane's x (0 to -depth) and z, so each cutting line (its own x)
/// cuts its own columns.
pub fn bench_head_text(depth: f64, gap: f64, extra: &str) -> String {
    let (r, lines, td) = (0.175, 14usize, 0.025);
    let picks: Vec<String> = (0..lines).flat_map(|j| (0..3).map(move |s| (j, s))).take(41).map(|(j, s)| format!("{} {r} {}", j as f64 * td, j as f64 * 25.0 + s as f64 * 120.0)).collect();
    let picks = picks.join("; ");
    format!(
        r#"<robot name="bench_head" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="boom"><inertial><mass value="500"/><inertia ixx="10" iyy="10" izz="10" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="head"><inertial><mass value="80"/><inertia ixx="2" iyy="2" izz="2" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="swing" type="prismatic"><parent link="world"/><child link="boom"/><origin xyz="{xb} 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="spin" type="continuous"><parent link="boom"/><child link="head"/><origin rpy="0 -1.5707963267948966 0"/><axis xyz="0 0 1"/></joint>
  <flexcut:driver joint="swing" type="constant_speed" speed="{vb}"/>
  <flexcut:driver joint="spin" type="constant_speed" speed="{w}"/>
  <flexcut:marker name="head" link="head"/>
  <flexcut:marker name="wall" link="world" xyz="0 {wall} 0" rpy="0 0 -1.5707963267948966"/>
  <flexcut:cutting_head name="cut" marker="head" rock="wall" model="pick_formula" picks="{picks}"
      radius="{r}" length="{len}" spacing="{td}" rock_origin="{y0} -0.3" rock_size="{depth} 0.6"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver step="1e-3" start="assembly"/>
  <flexcut:sensor name="cut" type="element" element="cut"/>
{extra}</robot>"#,
        xb = 0.01,
        y0 = -depth,
        vb = 1.0 / 60.0,
        w = 36.0 * 2.0 * std::f64::consts::PI / 60.0,
        wall = 0.175 + gap,
        len = (lines - 1) as f64 * td
    )
}

//! Constant force and torque at a marker, world frame (`<flexcut:force>`): loads for statics
//! and tests.

use flexcut_model::geom::V3;
use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement};

/// The attributes of `<flexcut:force>` (world frame).
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker", "", "-", Range::Marker, "", "the point loaded"),
    p("fx", "F_x", "N", Range::Real, "0", "force along world x"),
    p("fy", "F_y", "N", Range::Real, "0", "force along world y"),
    p("fz", "F_z", "N", Range::Real, "0", "force along world z"),
    p("tx", "T_x", "N m", Range::Real, "0", "torque about world x"),
    p("ty", "T_y", "N m", Range::Real, "0", "torque about world y"),
    p("tz", "T_z", "N m", Range::Real, "0", "torque about world z"),
];

/// `<flexcut:force>` (module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Force {
    /// the element's name
    pub name: String,
    /// the model marker index
    pub markers: [usize; 1],
    /// F [N], world frame
    pub force: V3,
    /// T [N m], world frame
    pub torque: V3,
}

/// The factory of `<flexcut:force>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m = a.marker_id("marker");
    let mut g = |keys: [&str; 3]| -> Option<V3> {
        let [x, y, z] = keys.map(|k| a.num(k));
        Some(V3::new(x?, y?, z?))
    };
    let force = g(["fx", "fy", "fz"]);
    let torque = g(["tx", "ty", "tz"]);
    Some(Box::new(Force { name, markers: [m?], force: force?, torque: torque? }))
}

impl ForceElement for Force {
    fn type_name(&self) -> &'static str {
        "force"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        vec![]
    }
    fn evaluate(&self, _ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        out.forces[0] = self.force;
        out.torques[0] = self.torque;
    }
}

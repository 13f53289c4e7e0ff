//! Constant force and torque at a marker, world frame (`<flexcut:force>`): loads for statics
//! and tests.

use flexcut_model::geom::V3;
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement};

pub const ATTRS: &[&str] = &["name", "marker", "fx", "fy", "fz", "tx", "ty", "tz"];

#[derive(Debug, Clone)]
pub struct Force {
    pub name: String,
    pub markers: [usize; 1],
    /// F [N], world frame
    pub force: V3,
    /// T [N m], world frame
    pub torque: V3,
}

pub fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m = a.marker_id("marker");
    let mut g = |k: &str| a.f64_opt(k, |_| true, "a number").unwrap_or(0.0);
    let force = V3::new(g("fx"), g("fy"), g("fz"));
    let torque = V3::new(g("tx"), g("ty"), g("tz"));
    Some(Box::new(Force { name, markers: [m?], force, torque }))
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

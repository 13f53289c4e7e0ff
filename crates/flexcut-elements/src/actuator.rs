//! Point-to-point actuator force from a table (`<flexcut:actuator>`): F(t) along the line
//! between two markers, positive pushing them apart, linear between the table's points and
//! held at the end values outside it.

use flexcut_model::geom::V3;
use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement, Problem};

/// The attributes of `<flexcut:actuator>`.
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker1", "", "-", Range::Marker, "", "first end"),
    p("marker2", "", "-", Range::Marker, "", "second end"),
    p("times", "t_k", "s", Range::List, "", "increasing times of the table"),
    p("forces", "F_k", "N", Range::List, "", "the force at each time, positive pushing the markers apart"),
];

/// `<flexcut:actuator>` (module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Actuator {
    /// the element's name
    pub name: String,
    /// model marker indices [marker1, marker2]
    pub markers: [usize; 2],
    /// t_k [s], increasing
    pub times: Vec<f64>,
    /// F_k [N]
    pub forces: Vec<f64>,
}

fn list(text: &str) -> Option<Vec<f64>> {
    text.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).map(|s| s.parse::<f64>().ok().filter(|v| v.is_finite())).collect()
}

/// The factory of `<flexcut:actuator>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m1 = a.marker_id("marker1");
    let m2 = a.marker_id("marker2");
    let times = a.str("times");
    let forces = a.str("forces");
    let (times, forces) = (times?, forces?);
    match (list(&times), list(&forces)) {
        (Some(t), Some(f)) if t.len() == f.len() && !t.is_empty() && t.windows(2).all(|w| w[1] > w[0]) => Some(Box::new(Actuator { name, markers: [m1?, m2?], times: t, forces: f })),
        _ => {
            let line = a.line_of("times");
            a.problems.push(Problem::new(line, format!("actuator '{name}': times (s) and forces (N) must be number lists of equal length, times increasing")));
            None
        }
    }
}

impl Actuator {
    /// F(t) [N]
    pub(crate) fn force(&self, t: f64) -> f64 {
        flexcut_model::interp_clamped(&self.times, &self.forces, t)
    }
}

impl ForceElement for Actuator {
    fn type_name(&self) -> &'static str {
        "actuator"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        vec!["length [m]".into(), "force [N]".into()]
    }
    fn draw(&self, ctx: &ElementContext<'_>, out: &ElementOutput, scene: &mut flexcut_model::Scene) {
        let strip = vec![flexcut_model::draw::arr(&ctx.markers[0].position), flexcut_model::draw::arr(&ctx.markers[1].position)];
        scene.push("body", "force [N]", flexcut_model::Shape::Lines { strips: vec![strip], values: vec![out.channels[1]] });
        scene.push("eye_forces", "cylinder force [N]", flexcut_model::Shape::Forces { origins: ctx.markers.iter().map(|m| flexcut_model::draw::arr(&m.position)).collect(), forces: out.forces.iter().map(flexcut_model::draw::arr).collect() });
    }
    fn evaluate(&self, ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        let d = ctx.markers[1].position - ctx.markers[0].position;
        let l = d.norm();
        let e = if l > 0.0 { d / l } else { V3::zeros() };
        let f = self.force(ctx.t);
        out.forces[0] = -e * f;
        out.forces[1] = e * f;
        out.channels[0] = l;
        out.channels[1] = f;
    }
}

//! Translational spring-damper between two markers (`<flexcut:spring>`).
//!
//! With d = p2 - p1, L = |d|, e = d / L: tension f = k (L - L0) + c dL/dt + f0; the force on
//! marker 1 is +f e, on marker 2 -f e (a pulling spring draws the markers together).

use flexcut_model::geom::V3;
use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement};

/// The attributes of `<flexcut:spring>`.
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker1", "", "-", Range::Marker, "", "first end"),
    p("marker2", "", "-", Range::Marker, "", "second end"),
    p("k", "k", "N/m", Range::NonNegative, "", "stiffness"),
    p("c", "c", "N s/m", Range::NonNegative, "0", "damping"),
    p("length0", "L0", "m", Range::Positive, "", "free length; default the markers' distance in the assembled initial configuration"),
    p("preload", "f0", "N", Range::Real, "0", "tension at L = L0"),
];

/// `<flexcut:spring>` (module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Spring {
    /// the element's name
    pub name: String,
    /// model marker indices [marker1, marker2]
    pub markers: [usize; 2],
    /// k, stiffness [N/m], >= 0
    pub k: f64,
    /// c, damping [N s/m], >= 0
    pub c: f64,
    /// L0, free length [m]; None: the initial length
    pub length0: Option<f64>,
    /// f0, tension at L = L0 [N]
    pub preload: f64,
}

/// The factory of `<flexcut:spring>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m1 = a.marker_id("marker1");
    let m2 = a.marker_id("marker2");
    let k = a.req("k");
    let c = a.num("c");
    let l0 = a.num("length0");
    let f0 = a.num("preload");
    Some(Box::new(Spring { name, markers: [m1?, m2?], k: k?, c: c?, length0: l0, preload: f0? }))
}

impl Spring {
    fn geometry(&self, ctx: &ElementContext<'_>) -> (f64, V3, f64) {
        let d = ctx.markers[1].position - ctx.markers[0].position;
        let l = d.norm();
        let e = if l > 0.0 { d / l } else { V3::zeros() };
        let ldot = e.dot(&(ctx.markers[1].velocity - ctx.markers[0].velocity));
        (l, e, ldot)
    }
    fn free_length(&self) -> f64 {
        self.length0.unwrap_or(0.0)
    }
}

impl ForceElement for Spring {
    fn type_name(&self) -> &'static str {
        "spring"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        vec!["length [m]".into(), "rate [m/s]".into(), "force [N]".into()]
    }
    fn bind(&mut self, initial: &ElementContext<'_>) {
        if self.length0.is_none() {
            self.length0 = Some((initial.markers[1].position - initial.markers[0].position).norm());
        }
    }
    fn evaluate(&self, ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        let (l, e, ldot) = self.geometry(ctx);
        let f = self.k * (l - self.free_length()) + self.c * ldot + self.preload;
        out.forces[0] = e * f;
        out.forces[1] = -e * f;
        out.channels[0] = l;
        out.channels[1] = ldot;
        out.channels[2] = f;
    }
    fn potential_energy(&self, ctx: &ElementContext<'_>) -> f64 {
        let (l, _, _) = self.geometry(ctx);
        let s = l - self.free_length();
        0.5 * self.k * s * s + self.preload * s
    }
}

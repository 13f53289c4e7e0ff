//! Rotary motor with a torque limit (`<flexcut:motor>`): drives the rotation of marker 2
//! relative to marker 1 about marker 1's z axis towards a set speed, as a speed-controlled
//! drive whose torque saturates (a cutting motor that slows down when the rock demands more
//! than it can give):
//!   T = T_max tanh(k (omega_set - omega) / T_max),   omega = (w2 - w1) . z1
//! (proportional control with gain k [N m s/rad] for small errors, smoothly limited at T_max).
//! Marker 2 receives +T z1, marker 1 the reaction -T z1.

use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement};

/// The attributes of `<flexcut:motor>`.
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker1", "", "-", Range::Marker, "", "the stator: its z axis is the motor axis"),
    p("marker2", "", "-", Range::Marker, "", "the rotor"),
    p("speed", "omega_set", "rad/s", Range::Real, "", "set speed of marker 2 relative to marker 1 about z1"),
    p("torque_max", "T_max", "N m", Range::Positive, "", "torque limit"),
    p("gain", "k", "N m s/rad", Range::Positive, "", "speed-control gain for small speed errors"),
];

/// `<flexcut:motor>` (module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Motor {
    /// the element's name
    pub name: String,
    /// model marker indices [marker1, marker2]
    pub markers: [usize; 2],
    /// omega_set [rad/s]
    pub speed: f64,
    /// T_max [N m]
    pub torque_max: f64,
    /// k [N m s/rad]
    pub gain: f64,
}

/// The factory of `<flexcut:motor>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m1 = a.marker_id("marker1");
    let m2 = a.marker_id("marker2");
    let speed = a.req("speed");
    let tmax = a.req("torque_max");
    let gain = a.req("gain");
    Some(Box::new(Motor { name, markers: [m1?, m2?], speed: speed?, torque_max: tmax?, gain: gain? }))
}

impl ForceElement for Motor {
    fn type_name(&self) -> &'static str {
        "motor"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        vec!["speed [rad/s]".into(), "torque [N m]".into(), "power [W]".into()]
    }
    fn evaluate(&self, ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        let (m1, m2) = (&ctx.markers[0], &ctx.markers[1]);
        let z = m1.rotation.column(2).into_owned();
        let omega = (m2.angular_velocity - m1.angular_velocity).dot(&z);
        let t = self.torque_max * (self.gain * (self.speed - omega) / self.torque_max).tanh();
        out.torques[0] = -z * t;
        out.torques[1] = z * t;
        out.channels[0] = omega;
        out.channels[1] = t;
        out.channels[2] = t * omega;
    }
}

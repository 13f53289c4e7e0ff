//! Linear 6-DOF bushing between two markers (`<flexcut:bushing>`).
//!
//! In the frame of marker 1: relative translation d = R1^T (p2 - p1) and rotation vector
//! theta = log(R1^T R2); F = -K d - C d_dot, T = -Kr theta - Cr w_rel (diagonal stiffness and
//! damping per axis). The force acts on marker 2 as R1 F and on marker 1 as -R1 F, with the
//! couple of the force pair added to marker 1's torque so that the pair is in equilibrium.

use flexcut_model::geom::V3;
use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement};
use nalgebra::{Rotation3, UnitQuaternion};

/// The attributes of `<flexcut:bushing>` (axes of marker 1).
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker1", "", "-", Range::Marker, "", "first marker: its axes are the bushing's"),
    p("marker2", "", "-", Range::Marker, "", "second marker"),
    p("kx", "k_x", "N/m", Range::NonNegative, "0", "translational stiffness along x1"),
    p("ky", "k_y", "N/m", Range::NonNegative, "0", "translational stiffness along y1"),
    p("kz", "k_z", "N/m", Range::NonNegative, "0", "translational stiffness along z1"),
    p("cx", "c_x", "N s/m", Range::NonNegative, "0", "translational damping along x1"),
    p("cy", "c_y", "N s/m", Range::NonNegative, "0", "translational damping along y1"),
    p("cz", "c_z", "N s/m", Range::NonNegative, "0", "translational damping along z1"),
    p("krx", "k_rx", "N m/rad", Range::NonNegative, "0", "rotational stiffness about x1"),
    p("kry", "k_ry", "N m/rad", Range::NonNegative, "0", "rotational stiffness about y1"),
    p("krz", "k_rz", "N m/rad", Range::NonNegative, "0", "rotational stiffness about z1"),
    p("crx", "c_rx", "N m s/rad", Range::NonNegative, "0", "rotational damping about x1"),
    p("cry", "c_ry", "N m s/rad", Range::NonNegative, "0", "rotational damping about y1"),
    p("crz", "c_rz", "N m s/rad", Range::NonNegative, "0", "rotational damping about z1"),
];

/// `<flexcut:bushing>` (module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Bushing {
    /// the element's name
    pub name: String,
    /// model marker indices [marker1, marker2]
    pub markers: [usize; 2],
    /// translational stiffness per axis of marker 1 [N/m]
    pub k: [f64; 3],
    /// translational damping [N s/m]
    pub c: [f64; 3],
    /// rotational stiffness [N m/rad]
    pub kr: [f64; 3],
    /// rotational damping [N m s/rad]
    pub cr: [f64; 3],
}

/// The factory of `<flexcut:bushing>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m1 = a.marker_id("marker1");
    let m2 = a.marker_id("marker2");
    let mut get = |keys: [&str; 3]| -> Option<[f64; 3]> {
        let [x, y, z] = keys.map(|k| a.num(k));
        Some([x?, y?, z?])
    };
    let k = get(["kx", "ky", "kz"]);
    let c = get(["cx", "cy", "cz"]);
    let kr = get(["krx", "kry", "krz"]);
    let cr = get(["crx", "cry", "crz"]);
    Some(Box::new(Bushing { name, markers: [m1?, m2?], k: k?, c: c?, kr: kr?, cr: cr? }))
}

impl ForceElement for Bushing {
    fn type_name(&self) -> &'static str {
        "bushing"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        ["dx [m]", "dy [m]", "dz [m]", "fx [N]", "fy [N]", "fz [N]", "tx [N m]", "ty [N m]", "tz [N m]"].iter().map(|s| s.to_string()).collect()
    }
    fn evaluate(&self, ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        let (m1, m2) = (&ctx.markers[0], &ctx.markers[1]);
        let r1t = m1.rotation.transpose();
        let d = r1t * (m2.position - m1.position);
        // rate of d in marker 1's frame: R1^T (v2 - v1 - w1 x (p2 - p1))
        let dd = r1t * (m2.velocity - m1.velocity - m1.angular_velocity.cross(&(m2.position - m1.position)));
        let rel = Rotation3::from_matrix_unchecked(r1t * m2.rotation);
        let th = UnitQuaternion::from_rotation_matrix(&rel).scaled_axis();
        let wr = r1t * (m2.angular_velocity - m1.angular_velocity);
        let mut f = V3::zeros();
        let mut t = V3::zeros();
        for i in 0..3 {
            f[i] = -self.k[i] * d[i] - self.c[i] * dd[i];
            t[i] = -self.kr[i] * th[i] - self.cr[i] * wr[i];
        }
        let fw = m1.rotation * f;
        let tw = m1.rotation * t;
        out.forces[1] = fw;
        out.torques[1] = tw;
        out.forces[0] = -fw;
        out.torques[0] = -tw - (m2.position - m1.position).cross(&fw);
        out.channels[..3].copy_from_slice(d.as_slice());
        out.channels[3..6].copy_from_slice(f.as_slice());
        out.channels[6..9].copy_from_slice(t.as_slice());
    }
    fn potential_energy(&self, ctx: &ElementContext<'_>) -> f64 {
        let (m1, m2) = (&ctx.markers[0], &ctx.markers[1]);
        let d = m1.rotation.transpose() * (m2.position - m1.position);
        let rel = Rotation3::from_matrix_unchecked(m1.rotation.transpose() * m2.rotation);
        let th = UnitQuaternion::from_rotation_matrix(&rel).scaled_axis();
        (0..3).map(|i| 0.5 * self.k[i] * d[i] * d[i] + 0.5 * self.kr[i] * th[i] * th[i]).sum()
    }
}

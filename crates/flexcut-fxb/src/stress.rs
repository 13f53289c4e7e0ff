//! Stress measures of a stress tensor given as (s11, s22, s33, s12, s13, s23) [Pa], the Abaqus
//! component order of the super-element's stress modes: the one von Mises and principal-stress
//! formula of flexcut (FE stress recovery, the recorder's stress sensors, fatigue, recordings).

use nalgebra::{Matrix3, SymmetricEigen};

/// von Mises stress sqrt(0.5 ((s11-s22)^2 + (s22-s33)^2 + (s33-s11)^2) + 3 (s12^2 + s13^2 +
/// s23^2)) [Pa].
pub fn von_mises(s: &[f64; 6]) -> f64 {
    let (a, b, c) = (s[0] - s[1], s[1] - s[2], s[2] - s[0]);
    (0.5 * (a * a + b * b + c * c) + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])).sqrt()
}

/// Principal stresses, largest first [Pa].
pub fn principal(s: &[f64; 6]) -> [f64; 3] {
    let m = Matrix3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2]);
    let e = SymmetricEigen::new(m).eigenvalues;
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(|a, b| b.total_cmp(a));
    v
}

/// Signed von Mises stress [Pa]: von Mises with the sign of the principal stress of largest
/// magnitude, so that a uniaxial history keeps its tension/compression cycles for rainflow
/// counting (a common fatigue equivalent stress for proportional loading; the sign choice is
/// as fatigue post-processors such as nCode DesignLife offer it).
pub fn signed_von_mises(s: &[f64; 6]) -> f64 {
    let p = principal(s);
    let big = if p[0].abs() >= p[2].abs() { p[0] } else { p[2] };
    von_mises(s) * if big < 0.0 { -1.0 } else { 1.0 }
}

#[cfg(test)]
mod tests {
    /// Uniaxial sigma: von Mises sigma; pure shear tau: sqrt(3) tau; principal stresses of a
    /// plane shear tau: tau, 0, -tau; the signed von Mises of uniaxial compression is negative.
    #[test]
    fn uniaxial_and_shear_by_hand() {
        assert_eq!(super::von_mises(&[100.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 100.0);
        assert!((super::von_mises(&[0.0, 0.0, 0.0, 10.0, 0.0, 0.0]) - 10.0 * 3f64.sqrt()).abs() < 1e-12);
        let p = super::principal(&[0.0, 0.0, 0.0, 10.0, 0.0, 0.0]);
        assert!((p[0] - 10.0).abs() < 1e-12 && p[1].abs() < 1e-12 && (p[2] + 10.0).abs() < 1e-12, "{p:?}");
        assert_eq!(super::signed_von_mises(&[-50.0, 0.0, 0.0, 0.0, 0.0, 0.0]), -50.0);
    }
}

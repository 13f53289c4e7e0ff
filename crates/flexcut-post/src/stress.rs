//! Stress measures of a stress tensor given as (s11, s22, s33, s12, s13, s23) [Pa] (the
//! Abaqus component order of the super-element's stress modes), and hot-spot lists.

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

/// A hot spot: the node, where it is [m], its largest von Mises stress [Pa] and when [s].
#[derive(Debug, Clone, serde::Serialize)]
pub struct HotSpot {
    pub node: i64,
    pub position: [f64; 3],
    pub max_von_mises: f64,
    pub time: f64,
}

/// The `n` nodes of largest peak von Mises stress, largest first: `mises[node][sample]`.
pub fn hot_spots(ids: &[i64], coords: &[[f64; 3]], time: &[f64], mises: &[Vec<f64>], n: usize) -> Vec<HotSpot> {
    let mut v: Vec<HotSpot> = mises
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (k, m) = s.iter().enumerate().fold((0, f64::NEG_INFINITY), |a, (k, &v)| if v > a.1 { (k, v) } else { a });
            HotSpot { node: ids[i], position: coords[i], max_von_mises: m, time: time.get(k).copied().unwrap_or(f64::NAN) }
        })
        .collect();
    v.sort_by(|a, b| b.max_von_mises.total_cmp(&a.max_von_mises));
    v.truncate(n);
    v
}

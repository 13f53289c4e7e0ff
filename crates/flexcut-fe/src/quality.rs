//! Mesh checks that no reader error catches: parts not connected to each other (each brings
//! six more rigid-body modes, often unnoticed as "12 zero modes") and badly shaped tetrahedra
//! (a sliver gives a spurious low mode while every other check passes).
//!
//! Tetrahedron quality: the mean-ratio measure q = 6 sqrt(2) V / l_rms^3 of its corner nodes
//! (V the volume, l_rms the root mean square of its six edge lengths): 1 for the regular
//! tetrahedron, towards 0 for slivers and needles (Liu & Joe 1994, see docs/references.md).

use crate::mesh::{ElementKind, Mesh};

/// Mean ratio below which a tetrahedron counts as badly shaped [-]: meshers (Gmsh, Netgen)
/// aim at 0.3 and above; below 0.05 an element's stiffness is dominated by one direction.
pub const TET_QUALITY_MIN: f64 = 0.05;

/// What the checks found.
#[derive(Debug, Clone, Default)]
pub struct Quality {
    /// node count of each connected part (by shared element nodes), largest first; nodes of no
    /// element are not counted
    pub parts: Vec<usize>,
    /// tetrahedra below `TET_QUALITY_MIN`: (element id, mean ratio), worst first
    pub bad_tets: Vec<(u64, f64)>,
    /// the lowest tetrahedron mean ratio (1 without tetrahedra)
    pub worst_tet: f64,
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Mean ratio q of a tetrahedron with corners `p`.
pub fn tet_mean_ratio(p: [[f64; 3]; 4]) -> f64 {
    let d = |a: usize, b: usize| [p[b][0] - p[a][0], p[b][1] - p[a][1], p[b][2] - p[a][2]];
    let (u, v, w) = (d(0, 1), d(0, 2), d(0, 3));
    let vol = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])).abs() / 6.0;
    let mut l2 = 0.0;
    for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        let e = d(a, b);
        l2 += e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    }
    let l_rms = (l2 / 6.0).sqrt();
    if l_rms > 0.0 { 6.0 * 2f64.sqrt() * vol / l_rms.powi(3) } else { 0.0 }
}

/// Connected parts and tetrahedron shapes of a mesh.
pub fn check(mesh: &Mesh) -> Quality {
    let n = mesh.coords.len();
    let mut parent: Vec<usize> = (0..n).collect();
    let mut used = vec![false; n];
    let mut bad = Vec::new();
    let mut worst = 1.0f64;
    for e in &mesh.elements {
        if let Some(&first) = e.nodes.first() {
            used[first] = true;
            for &nd in &e.nodes[1..] {
                used[nd] = true;
                let (a, b) = (find(&mut parent, first), find(&mut parent, nd));
                if a != b {
                    parent[a] = b;
                }
            }
        }
        if matches!(e.kind, ElementKind::Tet4 | ElementKind::Tet10) && e.nodes.len() >= 4 {
            let q = tet_mean_ratio([0, 1, 2, 3].map(|k| mesh.coords[e.nodes[k]]));
            worst = worst.min(q);
            if q < TET_QUALITY_MIN {
                bad.push((e.id, q));
            }
        }
    }
    let mut counts = std::collections::HashMap::new();
    for i in (0..n).filter(|&i| used[i]) {
        *counts.entry(find(&mut parent, i)).or_insert(0usize) += 1;
    }
    let mut parts: Vec<usize> = counts.into_values().collect();
    parts.sort_unstable_by(|a, b| b.cmp(a));
    bad.sort_by(|a, b| a.1.total_cmp(&b.1));
    Quality { parts, bad_tets: bad, worst_tet: worst }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_regular_tetrahedron_has_mean_ratio_one_and_a_sliver_almost_zero() {
        let s = 1.0 / 2f64.sqrt();
        let regular = [[1.0, 0.0, -s], [-1.0, 0.0, -s], [0.0, 1.0, s], [0.0, -1.0, s]];
        assert!((tet_mean_ratio(regular) - 1.0).abs() < 1e-12);
        // four nearly coplanar corners: a sliver
        let sliver = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 1e-3]];
        assert!(tet_mean_ratio(sliver) < 1e-2);
    }
}

//! Post-processing on the mesh: boundary surface triangulation (for visualisation) and nodal
//! stress recovery from a displacement field (for stress modes).

use std::collections::HashMap;

use rayon::prelude::*;

use crate::beam::{self, BeamData};
use crate::dofs::DofSystem;
use crate::error::Result;
use crate::mesh::{ElementKind, Mesh, Property};
use crate::solid::{self, Iso, SolidTables};

/// Triangles (node indices, outward normals) of the boundary of the solid elements: faces that
/// belong to exactly one element. Quadratic faces are split into 4 (triangles) or 6 (quads)
/// triangles through their mid-side nodes so the surface follows curved geometry.
pub fn boundary_triangles(mesh: &Mesh) -> Vec<[u32; 3]> {
    let mut count: HashMap<Vec<usize>, (usize, Vec<usize>)> = HashMap::new();
    for el in &mesh.elements {
        if !el.kind.is_solid() {
            continue;
        }
        for f in solid::faces(el.kind) {
            let nodes: Vec<usize> = f.iter().map(|&i| el.nodes[i]).collect();
            let n_corner = if nodes.len() == 3 || nodes.len() == 6 { 3 } else { 4 };
            let mut key: Vec<usize> = nodes[..n_corner].to_vec();
            key.sort_unstable();
            let e = count.entry(key).or_insert((0, nodes));
            e.0 += 1;
        }
    }
    let mut faces: Vec<Vec<usize>> = count.into_values().filter(|(c, _)| *c == 1).map(|(_, f)| f).collect();
    faces.sort();
    let mut tris = Vec::new();
    for f in faces {
        let t = |a: usize, b: usize, c: usize| [f[a] as u32, f[b] as u32, f[c] as u32];
        match f.len() {
            3 => tris.push(t(0, 1, 2)),
            4 => {
                tris.push(t(0, 1, 2));
                tris.push(t(0, 2, 3));
            }
            6 => {
                // corners 0 1 2, mids 3 (0-1), 4 (1-2), 5 (2-0)
                tris.push(t(0, 3, 5));
                tris.push(t(3, 1, 4));
                tris.push(t(5, 4, 2));
                tris.push(t(3, 4, 5));
            }
            8 => {
                // corners 0..3, mids 4 (0-1), 5 (1-2), 6 (2-3), 7 (3-0)
                tris.push(t(0, 4, 7));
                tris.push(t(4, 1, 5));
                tris.push(t(5, 2, 6));
                tris.push(t(6, 3, 7));
                tris.push(t(4, 5, 6));
                tris.push(t(4, 6, 7));
            }
            _ => {}
        }
    }
    tris
}

/// What a node's 6 stress values mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[repr(u8)]
pub enum StressKind {
    /// no stress at this node (interface or mass node)
    None = 0,
    /// averaged solid stress tensor (s11, s22, s33, s12, s13, s23) [Pa]
    Solid = 1,
    /// beam section resultants (N, V1, V2, T, M1, M2) [N, N m], averaged over the elements
    /// meeting at the node
    Beam = 2,
}

/// Which nodes carry which kind of stress.
pub fn stress_kinds(mesh: &Mesh) -> Vec<StressKind> {
    let mut k = vec![StressKind::None; mesh.n_nodes()];
    for el in &mesh.elements {
        let s = if el.kind.is_solid() {
            StressKind::Solid
        } else if el.kind == ElementKind::Beam2 {
            StressKind::Beam
        } else {
            continue;
        };
        for &n in &el.nodes {
            if k[n] != StressKind::Solid {
                k[n] = s;
            }
        }
    }
    k
}

/// Nodal stresses from a full-DOF displacement vector: each solid element evaluates its stress
/// at its nodes, and a node takes the average over its solid elements; beam-only nodes take the
/// average section resultants.
pub fn nodal_stress(mesh: &Mesh, dofs: &DofSystem, u_full: &[f64]) -> Result<Vec<[f64; 6]>> {
    let n = mesh.n_nodes();
    let kinds = stress_kinds(mesh);
    let chunk = 2048;
    let n_el = mesh.elements.len();
    let parts: Vec<Result<(Vec<[f64; 6]>, Vec<u32>)>> = (0..n_el.div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut sum = vec![[0.0; 6]; n];
            let mut cnt = vec![0u32; n];
            let mut tables: Vec<(ElementKind, SolidTables)> = Vec::new();
            for e in c * chunk..((c + 1) * chunk).min(n_el) {
                let el = &mesh.elements[e];
                let x: Vec<[f64; 3]> = el.nodes.iter().map(|&i| mesh.coords[i]).collect();
                match &el.property {
                    Property::Solid { material } if el.kind.is_solid() => {
                        let m = &mesh.materials[*material];
                        let iso = Iso { e: m.youngs_modulus.unwrap_or(0.0), nu: m.poisson_ratio.unwrap_or(0.0), rho: 0.0 };
                        let ti = match tables.iter().position(|(k, _)| *k == el.kind) {
                            Some(i) => i,
                            None => {
                                tables.push((el.kind, SolidTables::new(el.kind)));
                                tables.len() - 1
                            }
                        };
                        let u: Vec<f64> = el.nodes.iter().flat_map(|&i| dofs.node_translation(u_full, i)).collect();
                        let mut out = vec![[0.0; 6]; el.nodes.len()];
                        solid::nodal_stresses(&tables[ti].1, el.id, &x, iso, &u, &mut out)?;
                        for (a, &nd) in el.nodes.iter().enumerate() {
                            for k in 0..6 {
                                sum[nd][k] += out[a][k];
                            }
                            cnt[nd] += 1;
                        }
                    }
                    Property::Beam { material, section, n1, .. } => {
                        let m = &mesh.materials[*material];
                        let d = BeamData { e: m.youngs_modulus.unwrap_or(0.0), nu: m.poisson_ratio.unwrap_or(0.0), rho: 0.0, section: *section, n1: *n1 };
                        let mut u = Vec::with_capacity(12);
                        for &nd in &el.nodes {
                            let o = dofs.node_offset[nd];
                            u.extend_from_slice(&u_full[o..o + 6]);
                        }
                        let f = beam::section_forces(el.id, x[0], x[1], &d, &u)?;
                        for (a, &nd) in el.nodes.iter().enumerate() {
                            if kinds[nd] == StressKind::Beam {
                                for k in 0..6 {
                                    sum[nd][k] += f[a][k];
                                }
                                cnt[nd] += 1;
                            }
                        }
                    }
                    _ => {}
                }
            }
            Ok((sum, cnt))
        })
        .collect();
    let mut sum = vec![[0.0; 6]; n];
    let mut cnt = vec![0u32; n];
    for p in parts {
        let (s, c) = p?;
        for i in 0..n {
            if c[i] > 0 {
                for k in 0..6 {
                    sum[i][k] += s[i][k];
                }
                cnt[i] += c[i];
            }
        }
    }
    for i in 0..n {
        if cnt[i] > 0 {
            for k in 0..6 {
                sum[i][k] /= cnt[i] as f64;
            }
        }
    }
    Ok(sum)
}

//! A Craig–Bampton super-element prepared for the floating frame of reference formulation.
//!
//! The body frame is the super-element's (mesh) frame. The deformation basis is the set of
//! free-free elastic modes of the reduced body (the orthonormalised Craig–Bampton basis without
//! its six rigid-body modes): they are mass-orthogonal to rigid motion, so the frame follows
//! the body's mean motion (int rho phi = 0, int rho x x phi = 0 at q = 0) and the reduced
//! body keeps the static exactness of the constraint modes for interface loads. The inertia
//! terms follow from the stored invariants (ARCHITECTURE.md, "Flexible body inertia").

use std::path::Path;

use flexcut_fxb::npz::Data;
use flexcut_fxb::superelement::SuperElement;

use crate::geom::{M3, V3};

/// How the modal damping of a flexible body is set.
#[derive(Debug, Clone, PartialEq)]
pub enum FlexDamping {
    /// the ratios stored in the super-element file (Adams default unless `reduce --damping`)
    FromFile,
    /// zeta for every elastic mode [-]
    Uniform(f64),
    /// D = alpha M + beta K (alpha [1/s], beta [s])
    Rayleigh {
        /// mass-proportional [1/s]
        alpha: f64,
        /// stiffness-proportional [s]
        beta: f64,
    },
}

/// One interface node: where markers attach.
#[derive(Debug, Clone)]
pub struct FlexInterface {
    /// the interface's name in the super-element
    pub name: String,
    /// node position in the body (mesh) frame [m]
    pub position: V3,
    /// translation per unit modal coordinate, 3 x n (row-major rows x, y, z) [m]
    pub phi: Vec<[f64; 3]>,
    /// rotation per unit modal coordinate, 3 x n [rad]
    pub psi: Vec<[f64; 3]>,
}

/// Everything the engine needs of a flexible body.
#[derive(Debug, Clone)]
pub struct FlexData {
    /// the super-element file it was read from
    pub file: String,
    /// n, elastic modal coordinates
    pub n: usize,
    /// frequencies of the kept elastic modes [Hz]
    pub frequencies_hz: Vec<f64>,
    /// the highest fixed-interface normal-mode frequency the reduction kept [Hz] (infinite when
    /// it kept none): above it the super-element's dynamics rest on its constraint modes alone,
    /// so system modes there are outside the range the reduction represents
    pub fixed_interface_hz_max: f64,
    /// m [kg]
    pub mass: f64,
    /// s0 = int(rho x) dV [kg m]
    pub first_moment: V3,
    /// J_O = int(rho (x.x I - x x^T)) dV about the frame origin [kg m^2]
    pub inertia: M3,
    /// S_t columns: int(rho phi_k) dV [kg] (about zero for elastic modes of a free body)
    pub s_t: Vec<V3>,
    /// S_r columns at q = 0: int(rho x x phi_k) dV [kg m]
    pub s_r0: Vec<V3>,
    /// X_k = int(rho x phi_k^T) dV [kg m]
    pub x_mom: Vec<M3>,
    /// F_kl = int(rho phi_k phi_l^T) dV [kg], index k * n + l
    pub f_mom: Vec<M3>,
    /// W_lk = int(rho phi_l x phi_k) dV [kg], index l * n + k
    pub w_mom: Vec<V3>,
    /// M_qq, K_qq, D_qq (row-major n x n)
    pub m_qq: Vec<f64>,
    /// K_qq = E^T K E, modal stiffness [N m] (q dimensionless, shapes in m), row-major n x n
    pub k_qq: Vec<f64>,
    /// D_qq, modal damping [N m s], row-major n x n
    pub d_qq: Vec<f64>,
    /// the interface nodes, where markers and joints attach
    pub interfaces: Vec<FlexInterface>,
    /// output nodes (ids and positions) and stress per unit modal coordinate,
    /// stress[k][node] = 6 components (Abaqus order), stress_kind per node
    pub node_ids: Vec<i64>,
    /// positions of the output nodes in the body frame [m]
    pub node_coords: Vec<[f64; 3]>,
    /// stress per unit modal coordinate: stress_modes[k][node] [Pa]
    pub stress_modes: Vec<Vec<[f64; 6]>>,
    /// per output node: 0 no stress, 1 solid stress, 2 beam section resultants
    pub stress_kind: Vec<u8>,
    /// surface triangles over the output nodes (visualisation)
    pub triangles: Vec<[u32; 3]>,
    /// node translations per unit modal coordinate at all output nodes: shapes[k][node]
    pub shapes: Vec<Vec<[f64; 3]>>,
    /// geometric stiffness of the twelve unit inertia loads on the elastic coordinates (each
    /// row-major n x n) [N m per unit load parameter], empty when stress stiffening is off:
    /// K_G(p) = sum_c p_c kg_inertia[c] with p = (a0 - g [m/s^2], alpha [rad/s^2],
    /// w_x^2, w_y^2, w_z^2, w_x w_y, w_x w_z, w_y w_z [rad^2/s^2]) in the body frame
    /// (flexcut-reduce, geometric.rs)
    pub kg_inertia: Vec<Vec<f64>>,
}

fn arr<'a>(se: &'a SuperElement, name: &str) -> Result<(&'a [f64], &'a [usize]), String> {
    se.f64(name).map_err(|e| e.to_string())
}

/// Builds the FFR data from a super-element. `modes`: keep the first N elastic modes (None:
/// all). Errors are messages for the model loader.
/// `geometric`: load the stress stiffening of the inertia loads (the file must hold
/// `kg_inertia`).
pub fn from_superelement(se: &SuperElement, path: &Path, modes: Option<usize>, damping: &FlexDamping, geometric: bool) -> Result<FlexData, String> {
    let r = &se.manifest.reduction;
    if r.n_fixed_dofs > 0 {
        return Err(format!("{}: the super-element was reduced with {} fixed DOFs; a multibody body must be reduced free (no fixed DOFs) and attached by joints", path.display(), r.n_fixed_dofs));
    }
    let (w2, el) = Elastic::select(se, path, modes)?;
    let n = el.n;
    let (k_s, _) = arr(se, "k_r")?;
    let (m_s, _) = arr(se, "m_r")?;
    let m_qq = without_roundoff_couplings(el.project(m_s), n);
    let k_qq = without_roundoff_couplings(el.project(k_s), n);
    let freqs: Vec<f64> = el.sel.iter().map(|&i| hz(w2[i])).collect();
    let (fi_hz, _) = arr(se, "fixed_interface_hz")?;
    let fixed_interface_hz_max = fi_hz.iter().copied().filter(|f| f.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    let fixed_interface_hz_max = if fixed_interface_hz_max.is_finite() { fixed_interface_hz_max } else { f64::INFINITY };
    let d_qq = without_roundoff_couplings(damping_matrix(se, &el, &w2, &m_qq, &k_qq, damping)?, n);
    let kg_inertia = if geometric {
        let (kg, _) = arr(se, "kg_inertia").map_err(|e| format!("{}: {e} (reduce with --geometric-stiffness)", path.display()))?;
        let nr = el.nr;
        kg.chunks(nr * nr).map(|c| el.project(c)).collect()
    } else {
        Vec::new()
    };
    // linear inertia couplings
    let (s_t_s, _) = arr(se, "s_t")?;
    let (s_r_s, _) = arr(se, "s_r")?;
    let s_t: Vec<V3> = (0..n).map(|k| el.column3(s_t_s, k)).collect();
    let s_r0: Vec<V3> = (0..n).map(|k| el.column3(s_r_s, k)).collect();
    let (x_mom, f_mom, w_mom) = second_moments(se, path, &el)?;
    let mp = se.manifest.mass;
    let c = mp.center_of_mass;
    let first_moment = V3::new(c[0], c[1], c[2]) * mp.mass;
    let inertia = M3::from_fn(|a, b| mp.inertia_origin[a][b]);
    // nodal data
    let (shapes_s, sh) = arr(se, "shapes")?;
    let n_out = sh[1];
    let (coords, _) = arr(se, "node_coords")?;
    let interfaces = interfaces(se, path, &el, n_out, coords)?;
    let shapes: Vec<Vec<[f64; 3]>> = (0..n).map(|k| (0..n_out).map(|nd| el.node_value::<3>(shapes_s, n_out, nd, k)).collect()).collect();
    let (st, _) = arr(se, "stress_modes")?;
    let stress_modes: Vec<Vec<[f64; 6]>> = (0..n).map(|k| (0..n_out).map(|nd| el.node_value::<6>(st, n_out, nd, k)).collect()).collect();
    let node_ids = match &se.arrays["node_ids"].data {
        Data::I64(v) => v.clone(),
        _ => vec![],
    };
    let stress_kind = match &se.arrays["stress_kind"].data {
        Data::U8(v) => v.clone(),
        _ => vec![],
    };
    let triangles = match &se.arrays["triangles"].data {
        Data::U32(v) => v.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
        _ => vec![],
    };
    Ok(FlexData {
        file: path.display().to_string(),
        n,
        frequencies_hz: freqs,
        fixed_interface_hz_max,
        mass: mp.mass,
        first_moment,
        inertia,
        s_t,
        s_r0,
        x_mom,
        f_mom,
        w_mom,
        m_qq,
        k_qq,
        d_qq,
        interfaces,
        node_ids,
        node_coords: coords.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
        stress_modes,
        stress_kind,
        triangles,
        shapes,
        kg_inertia,
    })
}

/// f = sign(lambda) sqrt|lambda| / 2 pi [Hz] of an eigenvalue lambda [rad^2/s^2].
fn hz(l: f64) -> f64 {
    l.signum() * l.abs().sqrt() / (2.0 * std::f64::consts::PI)
}

/// The elastic coordinates kept: columns `sel` of Y (orthonormal free-free modes in the stored
/// coordinates, row-major nr x nr), E = Y[:, sel].
struct Elastic {
    nr: usize,
    n: usize,
    y: Vec<f64>,
    sel: Vec<usize>,
}

impl Elastic {
    /// The free-free modes of the stored body (w2 [rad^2/s^2] and E), checked for six
    /// rigid-body modes, with the first `modes` elastic ones kept.
    fn select(se: &SuperElement, path: &Path, modes: Option<usize>) -> Result<(Vec<f64>, Self), String> {
        let r = &se.manifest.reduction;
        let nr = r.n_reduced;
        let (w2, y): (Vec<f64>, Vec<f64>) = if r.basis == "orthonormal" {
            let (k_s, _) = arr(se, "k_r")?;
            let w2: Vec<f64> = (0..nr).map(|i| k_s[i * nr + i]).collect();
            (w2, (0..nr * nr).map(|i| if i / nr == i % nr { 1.0 } else { 0.0 }).collect())
        } else {
            let (k_cb, _) = arr(se, "k_cb")?;
            let (m_cb, _) = arr(se, "m_cb")?;
            let (w2, x) = flexcut_fxb::dense::generalized_eigen(k_cb, m_cb, nr).map_err(|e| e.to_string())?;
            (w2, (0..nr * nr).map(|i| x[(i / nr, i % nr)]).collect())
        };
        if nr < 7 {
            return Err(format!("{}: {nr} reduced coordinates leave no elastic mode after the six rigid-body modes", path.display()));
        }
        let f6 = hz(w2[5]).abs();
        let f7 = hz(w2[6]).abs();
        if !(f6 < 1e-3 * f7 || f6 < 1e-2) {
            return Err(format!("{}: the sixth free-free mode ({f6:.4} Hz) is not a rigid-body mode next to the first elastic one ({f7:.4} Hz); is the body free?", path.display()));
        }
        let avail = nr - 6;
        let n = modes.unwrap_or(avail);
        if n > avail {
            return Err(format!("{}: {n} elastic modes asked, the super-element has {avail}", path.display()));
        }
        Ok((w2, Self { nr, n, y, sel: (6..6 + n).collect() }))
    }

    /// E[j, k]: stored coordinate j of elastic mode k.
    fn e(&self, j: usize, k: usize) -> f64 {
        self.y[j * self.nr + self.sel[k]]
    }

    /// E^T A E (A row-major nr x nr) as row-major n x n.
    fn project(&self, a: &[f64]) -> Vec<f64> {
        let (nr, n) = (self.nr, self.n);
        let mut ae = vec![0.0; nr * n];
        for i in 0..nr {
            for k in 0..n {
                ae[i * n + k] = (0..nr).map(|j| a[i * nr + j] * self.e(j, k)).sum();
            }
        }
        let mut out = vec![0.0; n * n];
        for k in 0..n {
            for l in 0..n {
                out[k * n + l] = (0..nr).map(|i| self.e(i, k) * ae[i * n + l]).sum();
            }
        }
        out
    }

    /// Column k of A E for A row-major 3 x nr.
    fn column3(&self, a: &[f64], k: usize) -> V3 {
        let nr = self.nr;
        V3::new((0..nr).map(|j| a[j] * self.e(j, k)).sum(), (0..nr).map(|j| a[nr + j] * self.e(j, k)).sum(), (0..nr).map(|j| a[2 * nr + j] * self.e(j, k)).sum())
    }

    /// The W-component value of elastic mode k at output node `node` from a stored field
    /// (nr x n_out x W).
    fn node_value<const W: usize>(&self, data: &[f64], n_out: usize, node: usize, k: usize) -> [f64; W] {
        let mut v = [0.0; W];
        for (c, vc) in v.iter_mut().enumerate() {
            *vc = (0..self.nr).map(|j| data[(j * n_out + node) * W + c] * self.e(j, k)).sum();
        }
        v
    }
}

/// D_qq: modal damping 2 zeta omega m_k on the (mass-normalised) diagonal, or Rayleigh.
/// The n x n matrix `a` (row-major) with its off-diagonal entries of at most 1e-12 of the
/// geometric mean of their two diagonal entries set to zero: an orthonormalised body's modal
/// matrices are diagonal up to the round-off of the congruence that formed them, and the
/// engine keeps a diagonal matrix as its diagonal (a quarter of a 100-mode body's residual);
/// zeroing them here makes the residual, its analytic tangent, the energies and the
/// linearisation all read the same matrix.
fn without_roundoff_couplings(mut a: Vec<f64>, n: usize) -> Vec<f64> {
    for i in 0..n {
        for j in 0..n {
            if i != j && a[i * n + j].abs() <= 1e-12 * (a[i * n + i] * a[j * n + j]).abs().sqrt() {
                a[i * n + j] = 0.0;
            }
        }
    }
    a
}

fn damping_matrix(se: &SuperElement, el: &Elastic, w2: &[f64], m_qq: &[f64], k_qq: &[f64], damping: &FlexDamping) -> Result<Vec<f64>, String> {
    let n = el.n;
    Ok(match damping {
        FlexDamping::FromFile | FlexDamping::Uniform(_) => {
            let (zeta_file, _) = arr(se, "damping_ratio")?;
            let mut d = vec![0.0; n * n];
            for k in 0..n {
                let z = match damping {
                    FlexDamping::Uniform(z) => *z,
                    _ => zeta_file.get(el.sel[k]).copied().unwrap_or(0.0),
                };
                d[k * n + k] = 2.0 * z * w2[el.sel[k]].max(0.0).sqrt() * m_qq[k * n + k];
            }
            d
        }
        FlexDamping::Rayleigh { alpha, beta } => (0..n * n).map(|i| alpha * m_qq[i] + beta * k_qq[i]).collect(),
    })
}

/// The second moments X_k, F_kl, W_lk of the kept modes: Q' = T^T Q T with
/// a' = [1, x, E-combinations of phi].
#[allow(clippy::type_complexity)]
fn second_moments(se: &SuperElement, path: &Path, el: &Elastic) -> Result<(Vec<M3>, Vec<M3>, Vec<V3>), String> {
    let (nr, n) = (el.nr, el.n);
    let (q, qs) = arr(se, "mass_moments")?;
    let na = qs[0];
    if na != 4 + 3 * nr {
        return Err(format!("{}: mass_moments has size {na}, expected {}", path.display(), 4 + 3 * nr));
    }
    let qa = |i: usize, j: usize| q[i * na + j];
    // qe[i][k*3+c] = sum_j Q[i][4+3j+c] E_jk  (i over the stored a-index)
    let mut qe = vec![0.0; na * 3 * n];
    for i in 0..na {
        for k in 0..n {
            for c in 0..3 {
                qe[i * 3 * n + 3 * k + c] = (0..nr).map(|j| qa(i, 4 + 3 * j + c) * el.e(j, k)).sum();
            }
        }
    }
    let x_mom: Vec<M3> = (0..n).map(|k| M3::from_fn(|a, b| qe[(1 + a) * 3 * n + 3 * k + b])).collect();
    let mut f_mom = vec![M3::zeros(); n * n];
    for k in 0..n {
        for l in 0..n {
            f_mom[k * n + l] = M3::from_fn(|a, b| (0..nr).map(|j| el.e(j, k) * qe[(4 + 3 * j + a) * 3 * n + 3 * l + b]).sum());
        }
    }
    let mut w_mom = vec![V3::zeros(); n * n];
    for l in 0..n {
        for k in 0..n {
            let f = &f_mom[l * n + k];
            w_mom[l * n + k] = V3::new(f[(1, 2)] - f[(2, 1)], f[(2, 0)] - f[(0, 2)], f[(0, 1)] - f[(1, 0)]);
        }
    }
    Ok((x_mom, f_mom, w_mom))
}

/// The interface nodes with their translations and rotations per kept mode.
fn interfaces(se: &SuperElement, path: &Path, el: &Elastic, n_out: usize, coords: &[f64]) -> Result<Vec<FlexInterface>, String> {
    let (shapes_s, _) = arr(se, "shapes")?;
    let (rot_s, _) = arr(se, "shape_rotations")?;
    let itf_index = match &se.arrays["interface_index"].data {
        Data::U32(v) => v.clone(),
        _ => return Err("interface_index is not uint32".into()),
    };
    let mut interfaces = Vec::new();
    for (i, info) in se.manifest.interfaces.iter().enumerate() {
        let node = itf_index[i] as usize;
        if node >= n_out {
            return Err(format!("{}: interface '{}' has no output node", path.display(), info.name));
        }
        interfaces.push(FlexInterface {
            name: info.name.clone(),
            position: V3::new(coords[3 * node], coords[3 * node + 1], coords[3 * node + 2]),
            phi: (0..el.n).map(|k| el.node_value::<3>(shapes_s, n_out, node, k)).collect(),
            psi: (0..el.n).map(|k| el.node_value::<3>(rot_s, n_out, node, k)).collect(),
        });
    }
    Ok(interfaces)
}

impl FlexData {
    /// The stress at output node `node` for modal coordinates `q`: sum_k q_k sigma_k(node),
    /// (s11, s22, s33, s12, s13, s23) [Pa] for solid nodes (`stress_kind` 1), section
    /// resultants for beam nodes (2). The one modal stress recovery of flexcut.
    pub fn stress_at(&self, q: &[f64], node: usize) -> [f64; 6] {
        let mut s = [0.0; 6];
        for (qk, modes) in q.iter().zip(&self.stress_modes) {
            let sm = &modes[node];
            for c in 0..6 {
                s[c] += qk * sm[c];
            }
        }
        s
    }

    /// The interface of that name.
    pub fn interface(&self, name: &str) -> Option<usize> {
        self.interfaces.iter().position(|i| i.name == name)
    }

    /// The output node of mesh node id `id` (an index into `node_ids`).
    pub fn output_node(&self, id: i64) -> Option<usize> {
        self.node_ids.iter().position(|&n| n == id)
    }
}

#[cfg(test)]
mod tests {
    use super::without_roundoff_couplings;

    /// Round-off couplings of a diagonal K_qq (omega^2 from 1e3 to 1e9) become exact zeros, a
    /// real coupling stays, the diagonal is untouched.
    #[test]
    fn roundoff_couplings_are_zeroed_and_real_ones_kept() {
        let n = 4;
        let d = |i: usize| 10f64.powi(3 + 2 * i as i32);
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = if i == j { d(i) } else { 1e-14 * (d(i) * d(j)).sqrt() };
            }
        }
        a[1] = 5.0;
        a[n] = 5.0;
        let b = without_roundoff_couplings(a.clone(), n);
        for i in 0..n {
            for j in 0..n {
                let want = if i == j || (i.min(j), i.max(j)) == (0, 1) { a[i * n + j] } else { 0.0 };
                assert_eq!(b[i * n + j], want, "entry ({i}, {j})");
            }
        }
    }
}

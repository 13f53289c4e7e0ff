//! Craig–Bampton reduction (Craig & Bampton, "Coupling of substructures for dynamic analyses",
//! AIAA J. 6 (1968) 1313-1319).
//!
//! With the independent DOFs split into boundary B (the interface nodes' DOFs) and interior I:
//!   constraint modes     Psi_I = -K_II^-1 K_IB          (static response to unit boundary motion)
//!   fixed-interface modes K_II Phi = M_II Phi Omega^2   (lowest n or all below f_max)
//!   basis T = [[I, 0], [Psi_I, Phi]],  K_cb = T^T K T,  M_cb = T^T M T.
//! The constraint modes make the reduction exact for static loads applied at the boundary.
//! Optional orthonormalisation solves K_cb X = M_cb X W^2 (dense, n_r small): the stored basis
//! T X then has diagonal mass (identity) and stiffness (W^2), and every coordinate a frequency,
//! as in Adams MNF files; the first six are the rigid-body modes of a free body.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use flexcut_fe::dofs::{Coupling, DofSystem};
use flexcut_fe::massprops::{self, MassProperties};
use flexcut_fe::mesh::Mesh;
use flexcut_fe::recover;
use flexcut_fe::sparse::SymCsc;
use rayon::prelude::*;

use crate::Progress;
use crate::eigen::{self, EigenOptions, EigenStats, Want, lambda_to_hz};
use crate::error::{ReduceError, Result};
use crate::geometric;
use crate::ldlt::SparseLdlt;
use crate::npz::Array;
use crate::superelement::{FORMAT_NAME, FORMAT_VERSION, InterfaceInfo, Manifest, ReductionInfo, SourceInfo, SuperElement, default_units};

/// Modal damping ratios of the free-free modes of the reduced body.
#[derive(Debug, Clone, PartialEq)]
pub enum Damping {
    /// Adams Solver's default for flexible bodies (FLEX_BODY without CRATIO): 1 % for modes
    /// under 100 Hz, 10 % under 1 kHz, 100 % above (Adams Solver reference, FLEX_BODY
    /// statement). Rigid-body modes get 0.
    AdamsDefault,
    /// The same ratio for every elastic mode.
    Uniform(f64),
}

impl Damping {
    /// The damping ratio [-] of a free-free mode of frequency f [Hz] (0 for rigid-body modes).
    pub fn ratio(&self, f_hz: f64, rigid: bool) -> f64 {
        if rigid {
            return 0.0;
        }
        match self {
            Damping::AdamsDefault => {
                if f_hz < 100.0 {
                    0.01
                } else if f_hz < 1000.0 {
                    0.1
                } else {
                    1.0
                }
            }
            Damping::Uniform(z) => *z,
        }
    }
    /// The rule in words, for the manifest.
    pub fn describe(&self) -> String {
        match self {
            Damping::AdamsDefault => "adams-default (1% < 100 Hz, 10% < 1 kHz, 100% above)".into(),
            Damping::Uniform(z) => format!("uniform {z}"),
        }
    }
}

/// What a Craig–Bampton reduction keeps and how.
#[derive(Debug, Clone)]
pub struct CbOptions {
    /// fixed-interface modes to keep
    pub modes: Want,
    /// store the free-free modes of the reduced body as its basis (mass-normalised, diagonal K)
    pub orthonormalize: bool,
    /// the modal damping rule
    pub damping: Damping,
    /// the eigen solver's options for the fixed-interface modes
    pub eigen: EigenOptions,
    /// write stress modes (needs elements)
    pub stress_modes: bool,
    /// lumped mass was used (recorded in the file)
    pub lumped_mass: bool,
    /// the mesh or matrices reduced (recorded in the file)
    pub source: SourceInfo,
    /// also store the geometric stiffness of the twelve unit inertia loads (`kg_inertia`,
    /// crate::geometric), for stress stiffening in large motion
    pub geometric_stiffness: bool,
    /// the interfaces that hold the body while its inertia stress is computed (names; empty:
    /// every interface)
    pub geometric_support: Vec<String>,
}

/// Work and wall time of a reduction.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct CbStats {
    /// independent DOFs of the full model
    pub n_full: usize,
    /// interface coordinates
    pub n_boundary: usize,
    /// fixed-interface modes kept
    pub n_modes: usize,
    /// constraint modes [s]
    pub seconds_constraint_modes: f64,
    /// fixed-interface modes [s]
    pub seconds_eigen: f64,
    /// projection of K and M [s]
    pub seconds_project: f64,
    /// mode shapes, stress modes and inertia invariants [s]
    pub seconds_outputs: f64,
    /// the eigen solver's statistics
    pub eigen: Option<EigenStats>,
    /// geometric stiffness of the inertia loads [s] (0 when not asked for)
    pub seconds_geometric: f64,
    /// largest |K_cb(B, modes)| / max|K_cb|: zero in exact arithmetic
    pub coupling_residual: f64,
}

/// A reduction in memory: the super-element plus the bases used by tests.
pub struct Reduction {
    /// the super-element to write
    pub superelement: SuperElement,
    /// Craig–Bampton basis on the independent DOFs (n x n_r)
    pub basis: Mat<f64>,
    /// work and time
    pub stats: CbStats,
}

/// Craig–Bampton reduction of the assembled system (K, M on the independent DOFs of `dofs`).
pub fn reduce(mesh: &Mesh, dofs: &DofSystem, k: &SymCsc, m: &SymCsc, opts: &CbOptions, progress: &dyn Progress) -> Result<Reduction> {
    let n = k.n();
    let par = opts.eigen.par;
    let mut stats = CbStats { n_full: n, ..Default::default() };
    let split = Split::new(dofs, n)?;
    let nb = split.boundary.len();
    stats.n_boundary = nb;
    let (kii, interior) = k.principal_submatrix(&split.keep());
    let (mii0, _) = m.principal_submatrix(&split.keep());
    let mii = SymCsc { pattern: kii.pattern.clone(), values: mii0.values };

    progress.phase("constraint modes");
    let t = Instant::now();
    let (psi, kii_factor) = constraint_modes(k, &kii, &interior, &split, opts)?;
    stats.seconds_constraint_modes = t.elapsed().as_secs_f64();

    progress.phase("fixed-interface modes");
    let t = Instant::now();
    let (lam, phi) = fixed_interface_modes(&kii, &mii, &interior, opts, &mut stats, progress)?;
    stats.seconds_eigen = t.elapsed().as_secs_f64();
    let nm = lam.len();
    stats.n_modes = nm;
    let nr = nb + nm;
    if nr == 0 {
        return Err(ReduceError::Input("nothing to reduce to: no interfaces and no modes".into()));
    }

    progress.phase("project");
    let t = Instant::now();
    let basis = cb_basis(n, &split.boundary, &interior, &psi, &phi);
    let k_cb = project(k, &basis, par);
    let m_cb = project(m, &basis, par);
    stats.coupling_residual = coupling_residual(&k_cb, nb, nr);
    stats.seconds_project = t.elapsed().as_secs_f64();

    // free-free modes of the reduced body (always computed: frequencies, damping)
    let (w2, x) = dense_generalized(&k_cb, &m_cb, nr)?;
    let modal_hz: Vec<f64> = w2.iter().map(|&l| lambda_to_hz(l)).collect();
    let damping = modal_damping(&modal_hz, &opts.damping);
    let (transform, k_r, m_r, stored) = stored_basis(&basis, &x, &k_cb, &m_cb, opts.orthonormalize, par);
    let kg_inertia = if opts.geometric_stiffness {
        progress.phase("geometric stiffness of the inertia loads");
        let t = Instant::now();
        let Some(kii) = kii_factor.as_ref() else {
            return Err(ReduceError::Input("geometric stiffness: the body needs interface DOFs and interior DOFs".into()));
        };
        let support = support_mask(dofs, &opts.geometric_support)?;
        let inp = geometric::Inputs { mesh, dofs, k, m, interior: &interior, boundary: &split.boundary, support: &support, kii, stored: &stored, par };
        let kg = geometric::inertia_geometric_stiffness(&inp)?;
        stats.seconds_geometric = t.elapsed().as_secs_f64();
        Some(kg)
    } else {
        None
    };

    progress.phase("mode shapes and stress modes");
    let t = Instant::now();
    let out = node_outputs(mesh, dofs, &stored, opts.stress_modes)?;
    let inertia = inertia_invariants(mesh, dofs, m, &stored, &out.node_fields, par)?;
    stats.seconds_outputs = t.elapsed().as_secs_f64();

    let manifest = manifest(mesh, dofs, opts, &split.first_coord, &stats, inertia.mass, nb, nm);
    let mut arrays = std::collections::BTreeMap::new();
    let sq = |v: Vec<f64>| Array::f64(vec![nr, nr], v);
    let n_out = out.nodes.len();
    let n_tri = out.triangles.len() / 3;
    let interface_index: Vec<u32> = dofs.interfaces.iter().map(|itf| out.index[itf.node]).collect();
    let na = 4 + 3 * nr;
    arrays.insert("k_r".into(), sq(k_r));
    arrays.insert("m_r".into(), sq(m_r));
    arrays.insert("k_cb".into(), sq(k_cb));
    arrays.insert("m_cb".into(), sq(m_cb));
    arrays.insert("transform".into(), sq(transform));
    arrays.insert("fixed_interface_hz".into(), Array::f64(vec![nm], lam.iter().map(|&l| lambda_to_hz(l)).collect()));
    arrays.insert("modal_hz".into(), Array::f64(vec![nr], modal_hz));
    arrays.insert("damping_ratio".into(), Array::f64(vec![nr], damping));
    arrays.insert("node_ids".into(), Array::i64(vec![n_out], out.nodes.iter().map(|&i| mesh.node_ids[i] as i64).collect()));
    arrays.insert("node_coords".into(), Array::f64(vec![n_out, 3], out.nodes.iter().flat_map(|&i| mesh.coords[i]).collect()));
    arrays.insert("shapes".into(), Array::f64(vec![nr, n_out, 3], out.shapes));
    arrays.insert("shape_rotations".into(), Array::f64(vec![nr, n_out, 3], out.rotations));
    arrays.insert("stress_kind".into(), Array::u8(vec![n_out], out.stress_kind));
    arrays.insert("stress_modes".into(), Array::f64(vec![nr, n_out, 6], out.stress));
    arrays.insert("triangles".into(), Array::u32(vec![n_tri, 3], out.triangles));
    arrays.insert("interface_index".into(), Array::u32(vec![interface_index.len()], interface_index));
    arrays.insert("s_t".into(), Array::f64(vec![3, nr], inertia.s_t));
    arrays.insert("s_r".into(), Array::f64(vec![3, nr], inertia.s_r));
    arrays.insert("mass_moments".into(), Array::f64(vec![na, na], inertia.moments));
    if let Some(kg) = kg_inertia {
        arrays.insert("kg_inertia".into(), Array::f64(vec![geometric::N_LOAD_CASES, nr, nr], kg));
    }
    let superelement = SuperElement { manifest, arrays };
    superelement.validate().map_err(ReduceError::Input)?;
    Ok(Reduction { superelement, basis, stats })
}

/// Per boundary DOF (interface order): whether its interface is one of `names` (all when empty).
fn support_mask(dofs: &DofSystem, names: &[String]) -> Result<Vec<bool>> {
    for n in names {
        if !dofs.interfaces.iter().any(|i| &i.name == n) {
            let known: Vec<&str> = dofs.interfaces.iter().map(|i| i.name.as_str()).collect();
            return Err(ReduceError::Input(format!("--geometric-support {n}: no interface of that name (interfaces: {})", known.join(", "))));
        }
    }
    Ok(dofs.interfaces.iter().zip(&dofs.interface_dofs).flat_map(|(i, d)| std::iter::repeat_n(names.is_empty() || names.contains(&i.name), d.len())).collect())
}

/// The independent DOFs split into the interfaces' (boundary, in interface order) and the rest.
struct Split {
    is_b: Vec<bool>,
    boundary: Vec<usize>,
    /// first reduced coordinate of each interface
    first_coord: Vec<usize>,
}

impl Split {
    fn new(dofs: &DofSystem, n: usize) -> Result<Self> {
        let mut is_b = vec![false; n];
        let mut boundary: Vec<usize> = Vec::new();
        let mut first_coord = Vec::new();
        for dl in &dofs.interface_dofs {
            first_coord.push(boundary.len());
            for &d in dl {
                if is_b[d as usize] {
                    return Err(ReduceError::Input("two interfaces share a DOF".into()));
                }
                is_b[d as usize] = true;
                boundary.push(d as usize);
            }
        }
        Ok(Self { is_b, boundary, first_coord })
    }

    fn keep(&self) -> Vec<bool> {
        self.is_b.iter().map(|b| !b).collect()
    }
}

/// Psi = -K_II^-1 K_IB (interior x boundary): the static shapes of unit interface motions.
/// Also returns the factorisation of K_II (None without boundary or interior DOFs).
fn constraint_modes(k: &SymCsc, kii: &SymCsc, interior: &[usize], split: &Split, opts: &CbOptions) -> Result<(Mat<f64>, Option<SparseLdlt>)> {
    let n = k.n();
    let (ni, nb) = (interior.len(), split.boundary.len());
    let mut psi = Mat::<f64>::zeros(ni, nb);
    if nb == 0 || ni == 0 {
        return Ok((psi, None));
    }
    let mut new_of = vec![usize::MAX; n];
    for (i, &o) in interior.iter().enumerate() {
        new_of[o] = i;
    }
    let mut b_of = vec![usize::MAX; n];
    for (c, &d) in split.boundary.iter().enumerate() {
        b_of[d] = c;
    }
    // -K_IB
    let (p, is_b) = (&k.pattern, &split.is_b);
    for j in 0..n {
        for q in p.col_ptr[j] as usize..p.col_ptr[j + 1] as usize {
            let i = p.row_idx[q] as usize;
            let v = k.values[q];
            if is_b[j] && !is_b[i] {
                psi[(new_of[i], b_of[j])] -= v;
            } else if is_b[i] && !is_b[j] {
                psi[(new_of[j], b_of[i])] -= v;
            }
        }
    }
    let coords: Option<Vec<[f64; 3]>> = opts.eigen.dof_coords.as_ref().map(|c| interior.iter().map(|&o| c[o]).collect());
    let mut f = SparseLdlt::analyze_ordered(&kii.pattern, coords.as_deref(), opts.eigen.ordering, opts.eigen.par)?;
    let inertia = f.factorize(&kii.pattern, &kii.values).map_err(|_| singular_interior())?;
    if inertia.negative > 0 {
        return Err(singular_interior());
    }
    f.solve_in_place(psi.as_mut());
    Ok((psi, Some(f)))
}

/// The fixed-interface modes: eigenpairs of (K_II, M_II), with the eigen statistics in `stats`.
fn fixed_interface_modes(kii: &SymCsc, mii: &SymCsc, interior: &[usize], opts: &CbOptions, stats: &mut CbStats, progress: &dyn Progress) -> Result<(Vec<f64>, Mat<f64>)> {
    if interior.is_empty() || opts.modes == Want::Lowest(0) {
        return Ok((vec![], Mat::<f64>::zeros(interior.len(), 0)));
    }
    let coords = opts.eigen.dof_coords.as_ref().map(|c| std::sync::Arc::new(interior.iter().map(|&o| c[o]).collect::<Vec<_>>()));
    let eo = EigenOptions { want: opts.modes, dof_coords: coords, ..opts.eigen.clone() };
    let sol = eigen::solve(kii, mii, &eo, progress)?;
    stats.eigen = Some(sol.stats.clone());
    Ok((sol.values, sol.vectors))
}

/// T = [I 0; Psi Phi] on the independent DOFs (n x (n_b + n_m)).
fn cb_basis(n: usize, boundary: &[usize], interior: &[usize], psi: &Mat<f64>, phi: &Mat<f64>) -> Mat<f64> {
    let (nb, nm) = (boundary.len(), phi.ncols());
    let mut basis = Mat::<f64>::zeros(n, nb + nm);
    for (c, &d) in boundary.iter().enumerate() {
        basis[(d, c)] = 1.0;
    }
    for (i, &o) in interior.iter().enumerate() {
        for c in 0..nb {
            basis[(o, c)] = psi[(i, c)];
        }
        for c in 0..nm {
            basis[(o, nb + c)] = phi[(i, c)];
        }
    }
    basis
}

/// max |K_cb(B, modes)| / max |K_cb|: zero in exact arithmetic.
fn coupling_residual(k_cb: &[f64], nb: usize, nr: usize) -> f64 {
    let kmax = k_cb.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut coupling: f64 = 0.0;
    for r in 0..nb {
        for c in nb..nr {
            coupling = coupling.max(k_cb[r * nr + c].abs());
        }
    }
    if kmax > 0.0 { coupling / kmax } else { 0.0 }
}

/// The damping ratio of each free-free mode; rigid-body modes (below 1 mHz, or 1e-4 of the
/// first elastic one) are told apart for the damping law.
pub(crate) fn modal_damping(modal_hz: &[f64], law: &Damping) -> Vec<f64> {
    let f_elastic = modal_hz.iter().copied().filter(|f| f.abs() > 1e-3).fold(f64::INFINITY, f64::min);
    let rigid: Vec<bool> = modal_hz.iter().map(|f| f.abs() < 1e-3 || (f_elastic.is_finite() && f.abs() < 1e-4 * f_elastic)).collect();
    modal_hz.iter().zip(&rigid).map(|(&f, &r)| law.ratio(f, r)).collect()
}

/// The basis the file stores, with its transform from the Craig–Bampton coordinates and the
/// reduced matrices in it: the free-free modes X (orthonormal) or T itself.
fn stored_basis(basis: &Mat<f64>, x: &Mat<f64>, k_cb: &[f64], m_cb: &[f64], orthonormalize: bool, par: Par) -> (Vec<f64>, Vec<f64>, Vec<f64>, Mat<f64>) {
    let (n, nr) = (basis.nrows(), basis.ncols());
    if orthonormalize {
        let xt: Vec<f64> = (0..nr * nr).map(|i| x[(i / nr, i % nr)]).collect();
        let kr = congruence(k_cb, &xt, nr);
        let mr = congruence(m_cb, &xt, nr);
        let mut sb = Mat::<f64>::zeros(n, nr);
        matmul(sb.as_mut(), Accum::Replace, basis.as_ref(), x.as_ref(), 1.0, par);
        (xt, kr, mr, sb)
    } else {
        let id: Vec<f64> = (0..nr * nr).map(|i| if i / nr == i % nr { 1.0 } else { 0.0 }).collect();
        (id, k_cb.to_vec(), m_cb.to_vec(), basis.clone())
    }
}

/// Each stored mode at the output nodes (the nodes with DOFs): translations, rotations, stress
/// modes, the translation field at every node (for the inertia invariants) and the surface.
struct NodeOutputs {
    nodes: Vec<usize>,
    /// output index of each mesh node (u32::MAX: not an output node)
    index: Vec<u32>,
    shapes: Vec<f64>,
    rotations: Vec<f64>,
    stress: Vec<f64>,
    stress_kind: Vec<u8>,
    triangles: Vec<u32>,
    node_fields: Vec<Vec<[f64; 3]>>,
}

type ModeOutputs = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<[f64; 3]>);

fn node_outputs(mesh: &Mesh, dofs: &DofSystem, stored: &Mat<f64>, stress_modes: bool) -> Result<NodeOutputs> {
    let (n, nr) = (stored.nrows(), stored.ncols());
    let nodes: Vec<usize> = (0..mesh.n_nodes()).filter(|&i| dofs.node_ndof[i] > 0).collect();
    let mut index = vec![u32::MAX; mesh.n_nodes()];
    for (k2, &nd) in nodes.iter().enumerate() {
        index[nd] = k2 as u32;
    }
    let n_out = nodes.len();
    let has_solids = mesh.elements.iter().any(|e| e.kind.is_solid() || e.kind == flexcut_fe::ElementKind::Beam2);
    let stress_on = stress_modes && has_solids;
    let per_mode: Vec<Result<ModeOutputs>> = (0..nr)
        .into_par_iter()
        .map(|c| {
            let q: Vec<f64> = (0..n).map(|i| stored[(i, c)]).collect();
            let mut full = vec![0.0; dofs.n_full];
            dofs.expand(&q, &mut full);
            let mut sh = Vec::with_capacity(3 * n_out);
            let mut rot = Vec::with_capacity(3 * n_out);
            let mut trans_all = vec![[0.0; 3]; mesh.n_nodes()];
            for (nd, tr) in trans_all.iter_mut().enumerate() {
                *tr = dofs.node_translation(&full, nd);
            }
            for &nd in &nodes {
                sh.extend_from_slice(&trans_all[nd]);
                let o = dofs.node_offset[nd];
                if dofs.node_ndof[nd] == 6 {
                    rot.extend_from_slice(&full[o + 3..o + 6]);
                } else {
                    rot.extend_from_slice(&[0.0; 3]);
                }
            }
            let mut st = vec![0.0; 6 * n_out];
            if stress_on {
                let s = recover::nodal_stress(mesh, dofs, &full)?;
                for (k2, &nd) in nodes.iter().enumerate() {
                    st[6 * k2..6 * k2 + 6].copy_from_slice(&s[nd]);
                }
            }
            Ok((sh, rot, st, trans_all))
        })
        .collect();
    let mut shapes = Vec::with_capacity(nr * n_out * 3);
    let mut rotations = Vec::with_capacity(nr * n_out * 3);
    let mut stress = Vec::with_capacity(nr * n_out * 6);
    let mut node_fields: Vec<Vec<[f64; 3]>> = Vec::with_capacity(nr);
    for r in per_mode {
        let (a, b, c, d) = r?;
        shapes.extend(a);
        rotations.extend(b);
        stress.extend(c);
        node_fields.push(d);
    }
    let kinds = recover::stress_kinds(mesh);
    let stress_kind: Vec<u8> = nodes.iter().map(|&nd| if stress_on { kinds[nd] as u8 } else { 0 }).collect();
    let triangles: Vec<u32> = recover::boundary_triangles(mesh).iter().flat_map(|t| t.map(|i| index[i as usize])).collect();
    Ok(NodeOutputs { nodes, index, shapes, rotations, stress, stress_kind, triangles, node_fields })
}

/// What the floating frame of reference needs: mass properties, the couplings S_t, S_r of the
/// stored modes with the rigid-body motions, and the mass moments of [1, x, shapes].
struct Inertia {
    mass: MassProperties,
    s_t: Vec<f64>,
    s_r: Vec<f64>,
    moments: Vec<f64>,
}

fn inertia_invariants(mesh: &Mesh, dofs: &DofSystem, m: &SymCsc, stored: &Mat<f64>, node_fields: &[Vec<[f64; 3]>], par: Par) -> Result<Inertia> {
    let (n, nr) = (stored.nrows(), stored.ncols());
    // mass properties by integration (or from M for imported matrices)
    let mut mass = massprops::mass_properties(mesh)?;
    let rb = dofs.rigid_body_vectors(mesh, [0.0; 3]);
    let rbm: Vec<Vec<f64>> = rb
        .par_iter()
        .map(|v| {
            let mut y = vec![0.0; n];
            m.matvec(v, &mut y);
            y
        })
        .collect();
    if mass.mass == 0.0 {
        mass = massprops::from_rigid_products(&rb, &rbm);
    }
    let mut s_t = vec![0.0; 3 * nr];
    let mut s_r = vec![0.0; 3 * nr];
    for c in 0..nr {
        for a in 0..3 {
            s_t[a * nr + c] = (0..n).map(|i| rbm[a][i] * stored[(i, c)]).sum();
            s_r[a * nr + c] = (0..n).map(|i| rbm[3 + a][i] * stored[(i, c)]).sum();
        }
    }
    let ms = if mesh.elements.is_empty() { diagonal_scalar_mass(mesh, dofs, m) } else { massprops::scalar_mass(mesh)? };
    let moments = mass_moments(mesh, &ms, node_fields, par);
    Ok(Inertia { mass, s_t, s_r, moments })
}

/// Q = A^T M_s A for A = [1, x, y, z, shape fields] over the nodes (M_s the scalar mass).
fn mass_moments(mesh: &Mesh, ms: &SymCsc, node_fields: &[Vec<[f64; 3]>], par: Par) -> Vec<f64> {
    let na = 4 + 3 * node_fields.len();
    let nn = mesh.n_nodes();
    let mut a = Mat::<f64>::zeros(nn, na);
    for i in 0..nn {
        a[(i, 0)] = 1.0;
        for c in 0..3 {
            a[(i, 1 + c)] = mesh.coords[i][c];
        }
        for (kk, f) in node_fields.iter().enumerate() {
            for c in 0..3 {
                a[(i, 4 + 3 * kk + c)] = f[i][c];
            }
        }
    }
    let mut msa = Mat::<f64>::zeros(nn, na);
    let cols: Vec<Vec<f64>> = (0..na)
        .into_par_iter()
        .map(|c| {
            let x: Vec<f64> = (0..nn).map(|i| a[(i, c)]).collect();
            let mut y = vec![0.0; nn];
            ms.matvec(&x, &mut y);
            y
        })
        .collect();
    for (c, y) in cols.iter().enumerate() {
        for i in 0..nn {
            msa[(i, c)] = y[i];
        }
    }
    let mut q = Mat::<f64>::zeros(na, na);
    matmul(q.as_mut(), Accum::Replace, a.transpose(), msa.as_ref(), 1.0, par);
    (0..na * na).map(|i| 0.5 * (q[(i / na, i % na)] + q[(i % na, i / na)])).collect()
}

#[allow(clippy::too_many_arguments)]
fn manifest(mesh: &Mesh, dofs: &DofSystem, opts: &CbOptions, first_coord: &[usize], stats: &CbStats, mass: MassProperties, nb: usize, nm: usize) -> Manifest {
    let interfaces: Vec<InterfaceInfo> = dofs
        .interfaces
        .iter()
        .enumerate()
        .map(|(i, itf)| InterfaceInfo {
            name: itf.name.clone(),
            node_id: mesh.node_ids[itf.node] as i64,
            coupling: itf.coupling,
            position: mesh.coords[itf.node],
            n_slaves: itf.slaves.len(),
            first_coordinate: first_coord[i],
            n_coordinates: dofs.interface_dofs[i].len(),
        })
        .collect();
    let requested = match opts.modes {
        Want::Lowest(c) => format!("modes={c}"),
        Want::Below(l) => format!("fmax={} Hz", lambda_to_hz(l)),
    };
    Manifest {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        units: default_units(),
        created_by: format!("flexcut {}", env!("CARGO_PKG_VERSION")),
        source: opts.source.clone(),
        reduction: ReductionInfo {
            method: "craig-bampton".into(),
            requested,
            n_boundary: nb,
            n_modes: nm,
            n_reduced: nb + nm,
            basis: if opts.orthonormalize { "orthonormal".into() } else { "craig-bampton".into() },
            shift: stats.eigen.as_ref().map(|e| e.shift).unwrap_or(0.0),
            lumped_mass: opts.lumped_mass,
            damping: opts.damping.describe(),
            n_full_dofs: stats.n_full,
            n_fixed_dofs: dofs.n_fixed,
        },
        interfaces,
        mass,
        arrays: Default::default(),
        notes: Vec::new(),
    }
}

fn singular_interior() -> ReduceError {
    ReduceError::Singular("K_II (the body with its interface DOFs held) is singular: a rigid-body motion or mechanism is not restrained by the interfaces; add an interface or fix DOFs".into())
}

/// T^T A T for a sparse symmetric A, row-major n_r x n_r, symmetrised.
pub fn project(a: &SymCsc, t: &Mat<f64>, par: Par) -> Vec<f64> {
    let n = a.n();
    let nr = t.ncols();
    let cols: Vec<Vec<f64>> = (0..nr)
        .into_par_iter()
        .map(|c| {
            let x: Vec<f64> = (0..n).map(|i| t[(i, c)]).collect();
            let mut y = vec![0.0; n];
            a.matvec(&x, &mut y);
            y
        })
        .collect();
    let at = Mat::<f64>::from_fn(n, nr, |i, j| cols[j][i]);
    let mut r = Mat::<f64>::zeros(nr, nr);
    matmul(r.as_mut(), Accum::Replace, t.transpose(), at.as_ref(), 1.0, par);
    (0..nr * nr).map(|i| 0.5 * (r[(i / nr, i % nr)] + r[(i % nr, i / nr)])).collect()
}

/// X^T A X for dense row-major matrices.
fn congruence(a: &[f64], x: &[f64], n: usize) -> Vec<f64> {
    let am = Mat::<f64>::from_fn(n, n, |i, j| a[i * n + j]);
    let xm = Mat::<f64>::from_fn(n, n, |i, j| x[i * n + j]);
    let r = xm.transpose() * &am * &xm;
    (0..n * n).map(|i| 0.5 * (r[(i / n, i % n)] + r[(i % n, i / n)])).collect()
}

/// Dense K x = w^2 M x with M positive definite (`flexcut_fxb::dense::generalized_eigen`).
pub fn dense_generalized(k: &[f64], m: &[f64], n: usize) -> Result<(Vec<f64>, Mat<f64>)> {
    Ok(flexcut_fxb::dense::generalized_eigen(k, m, n)?)
}

/// Scalar nodal mass from the diagonal translational blocks of an imported M (lumped): the
/// best available when no elements are known.
fn diagonal_scalar_mass(mesh: &Mesh, dofs: &DofSystem, m: &SymCsc) -> SymCsc {
    let d = m.diagonal();
    let mut t = Vec::new();
    for i in 0..mesh.n_nodes() {
        let mut s = 0.0;
        let mut cnt = 0;
        for c in 0..3.min(dofs.node_ndof[i] as usize) {
            if let flexcut_fe::DofMap::Indep(q) = dofs.map[dofs.node_offset[i] + c] {
                s += d[q as usize];
                cnt += 1;
            }
        }
        if cnt > 0 {
            t.push((i as u32, i as u32, s / cnt as f64));
        }
    }
    SymCsc::from_lower_triplets(mesh.n_nodes(), &t)
}

/// Coupling of each interface as text (for reports).
pub fn coupling_name(c: Coupling) -> &'static str {
    match c {
        Coupling::Rbe2 => "rbe2",
        Coupling::Rbe3 => "rbe3",
        Coupling::Node => "node",
    }
}

//! Shared helpers of the FE and reduction tests: analytic beam references and small
//! pipelines (mesh -> DOFs -> K, M -> modes). The root package's tests use them too
//! (tests/common/mod.rs includes this file).

// helpers shared by this crate's test files: `pub` for them, not an API
#![allow(unreachable_pub)]
#![allow(dead_code)]

use flexcut_fe::mesh::{FixedDof, Mesh};
use flexcut_fe::{Assembled, AssemblyOptions, DofSystem, InterfaceDef, assemble};
use flexcut_reduce::eigen::{self, EigenOptions, EigenSolution, Want};

pub const PI: f64 = std::f64::consts::PI;

/// beta_n L of the clamped-free Euler–Bernoulli beam, roots of 1 + cos(x) cosh(x) = 0
/// (Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1).
pub const EB_CLAMPED_FREE: [f64; 4] = [1.875_104_068_711_961, 4.694_091_132_974_175, 7.854_757_438_237_613, 10.995_540_734_875_467];

/// Euler–Bernoulli cantilever bending frequencies [Hz]: f = (beta L)^2 / (2 pi L^2) sqrt(E I / (rho A)).
pub fn eb_cantilever_hz(e: f64, rho: f64, area: f64, i: f64, l: f64) -> Vec<f64> {
    EB_CLAMPED_FREE.iter().map(|b| b * b / (2.0 * PI * l * l) * (e * i / (rho * area)).sqrt()).collect()
}

/// Timoshenko cantilever (clamped at x = 0, free at x = L) bending frequencies [Hz], from the
/// exact solution of
///   kappa G A (w'' - psi') + rho A w^2 w = 0,   E I psi'' + kappa G A (w' - psi) + rho I w^2 psi = 0
/// with w = A1 cosh px + A2 sinh px + A3 cos qx + A4 sin qx (below the cut-off frequency),
/// psi from the first equation, and the 4x4 determinant of w(0) = psi(0) = 0,
/// E I psi'(L) = 0, kappa G A (w'(L) - psi(L)) = 0 bracketed and bisected.
pub fn timoshenko_cantilever_hz(e: f64, nu: f64, rho: f64, area: f64, i: f64, kappa: f64, l: f64, n: usize) -> Vec<f64> {
    let g = e / (2.0 * (1.0 + nu));
    let kga = kappa * g * area;
    let det = |w: f64| -> f64 {
        let w2 = w * w;
        // a L^4 + b L^2 + c = 0 in L = lambda^2
        let a = kga * e * i;
        let b = kga * rho * i * w2 + rho * area * w2 * e * i;
        let c = rho * area * w2 * (rho * i * w2 - kga);
        let disc = (b * b - 4.0 * a * c).sqrt();
        let l1 = (-b + disc) / (2.0 * a); // > 0 below cut-off
        let l2 = (-b - disc) / (2.0 * a); // < 0
        let p = l1.sqrt();
        let q = (-l2).sqrt();
        let c1 = rho * area * w2 / kga;
        let g1 = (p * p + c1) / p;
        let g2 = (c1 - q * q) / q;
        let (ch, sh, co, si) = ((p * l).cosh(), (p * l).sinh(), (q * l).cos(), (q * l).sin());
        // scale hyperbolic columns to keep the determinant finite for high modes
        let s = 1.0 / ch;
        let m = [[s, 0.0, 1.0, 0.0], [0.0, g1 * s, 0.0, -g2], [g1 * p * ch * s, g1 * p * sh * s, g2 * q * co, g2 * q * si], [(p - g1) * sh * s, (p - g1) * ch * s, -(q + g2) * si, (q + g2) * co]];
        det4(&m)
    };
    let mut out = Vec::new();
    let wmax = 2.0 * PI * 1e6;
    let mut w = 1e-3;
    let mut fprev = det(w);
    let dw = 0.5;
    while out.len() < n && w < wmax {
        let w1 = w * 1.002 + dw;
        let f1 = det(w1);
        if fprev.signum() != f1.signum() {
            let (mut a, mut b, mut fa) = (w, w1, fprev);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                let fm = det(mid);
                if fm.signum() == fa.signum() {
                    a = mid;
                    fa = fm;
                } else {
                    b = mid;
                }
            }
            out.push(0.5 * (a + b) / (2.0 * PI));
        }
        w = w1;
        fprev = f1;
    }
    out
}

fn det4(m: &[[f64; 4]; 4]) -> f64 {
    let mut a = *m;
    let mut d = 1.0;
    for c in 0..4 {
        let p = (c..4).max_by(|&x, &y| a[x][c].abs().partial_cmp(&a[y][c].abs()).unwrap()).unwrap();
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            d = -d;
        }
        d *= a[c][c];
        for r in c + 1..4 {
            let f = a[r][c] / a[c][c];
            for k in c..4 {
                a[r][k] -= f * a[c][k];
            }
        }
    }
    d
}

/// Cowper's shear coefficient of a rectangle (J. Appl. Mech. 33 (1966), table 1).
pub fn kappa_rect(nu: f64) -> f64 {
    10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
}

/// All DOFs of the nodes of `set` fixed.
pub fn fix_set(mesh: &Mesh, set: &str) -> Vec<FixedDof> {
    mesh.node_set(set).unwrap().iter().flat_map(|&n| (0..6).map(move |d| FixedDof { node: n, dof: d })).collect()
}

pub fn assembled(mesh: &Mesh, fixed: &[FixedDof], itfs: Vec<InterfaceDef>) -> (DofSystem, Assembled) {
    let dofs = DofSystem::new(mesh, itfs, fixed).unwrap();
    let a = assemble(mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
    (dofs, a)
}

pub fn lowest(a: &Assembled, n: usize) -> EigenSolution {
    eigen::solve_quiet(&a.k, &a.m, &EigenOptions { want: Want::Lowest(n), ..Default::default() }).unwrap()
}

/// Indices of bending modes along `axis` (0, 1, 2): the mean displacement of the nodes of
/// `tip` (the free end face) points along `axis` and the face moves as a whole (torsion
/// moves it antisymmetrically, with a near-zero mean).
pub fn bending_modes(mesh: &Mesh, dofs: &DofSystem, sol: &EigenSolution, tip: &str, axis: usize) -> Vec<usize> {
    let tipn = mesh.node_set(tip).unwrap();
    let mut out = Vec::new();
    for c in 0..sol.values.len() {
        let q: Vec<f64> = (0..dofs.n_indep).map(|i| sol.vectors[(i, c)]).collect();
        let mut full = vec![0.0; dofs.n_full];
        dofs.expand(&q, &mut full);
        let umax = (0..mesh.n_nodes()).map(|nd| dofs.node_translation(&full, nd).iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max);
        let mut mean = [0.0f64; 3];
        let mut mabs = [0.0f64; 3];
        for &nd in tipn {
            let t = dofs.node_translation(&full, nd);
            for k in 0..3 {
                mean[k] += t[k];
                mabs[k] += t[k].abs();
            }
        }
        let dom = (0..3).max_by(|&a, &b| mean[a].abs().partial_cmp(&mean[b].abs()).unwrap()).unwrap();
        let tip_mean = mean[axis].abs() / tipn.len() as f64;
        // torsion of a beam model has no translations at all: compare with the rotations (x 1 m)
        let rmax = full.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if dom == axis && mean[axis].abs() > 0.9 * mabs[axis] && tip_mean > 0.1 * umax && umax > 1e-3 * rmax {
            out.push(c);
        }
    }
    out
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The workspace root (where README.md, tests/data and models/ are), from whichever package's
/// tests run.
pub fn workspace_root() -> std::path::PathBuf {
    let here = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors().find(|p| p.join("Cargo.toml").exists() && p.join("crates").is_dir()).map(|p| p.to_path_buf()).unwrap_or(here)
}

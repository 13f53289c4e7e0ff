//! Flexible (Craig–Bampton, floating frame of reference) bodies in the multibody engine
//! (issue 3 acceptance): a cantilever super-element on a fixed joint reproduces the full FE
//! static deflection under gravity and a tip load and the FE frequencies; a spinning rod
//! stretches by rho Omega^2 L^3 / (3 E); two flexible bodies joined end to end behave as one.

mod common;
use common::*;
use std::path::Path;

use faer::Par;
use flexcut_dynamics::{Integrator, Recorder, State, System, Workspace, initial, linear, run, statics};
use flexcut_fe::dofs::{InterfaceSpec, resolve_interfaces};
use flexcut_fe::mesh::{ElementKind, FixedDof};
use flexcut_fe::{AssemblyOptions, DofSystem, assemble};
use flexcut_reduce::ldlt::SparseLdlt;

const L: f64 = 1.0;
const B: f64 = 0.1;
const H: f64 = 0.05;

fn cantilever_model(fxb: &Path, extra: &str, gravity: &str) -> String {
    // the root interface node sits at (0, B/2, H/2) in the mesh: place the mesh frame so that
    // it is at the beam link's origin, which the fixed joint puts at the world origin
    format!(
        r#"<robot name="cantilever" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <joint name="clamp" type="fixed"><parent link="world"/><child link="beam"/></joint>
  <flexcut:flexible link="beam" file="{}" xyz="0 {} {}"/>
  <flexcut:attach joint="clamp" child_interface="xmin"/>
  <flexcut:marker name="tip" link="beam" interface="xmax"/>
  <flexcut:gravity xyz="{gravity}"/>
  {extra}
  <flexcut:sensor name="tip" type="marker" marker="tip"/>
</robot>"#,
        fxb.display(),
        -B / 2.0,
        -H / 2.0
    )
}

fn load(dir: &Path, text: &str) -> flexcut_model::Model {
    let p = dir.join("m.urdf");
    std::fs::write(&p, text).unwrap();
    flexcut_model::load(&p, &flexcut_elements::registry()).unwrap_or_else(|e| panic!("{e}"))
}

/// Full FE of the same mesh, root interface node clamped: the static displacement of every
/// independent DOF under the load vector built by `load_fn`, and the DOF system.
fn full_fe(load_fn: &dyn Fn(&flexcut_fe::Mesh, &DofSystem, &flexcut_fe::Assembled) -> Vec<f64>) -> (DofSystem, Vec<f64>) {
    let mut mesh = flexcut_fe::generate::box_mesh(ElementKind::Hex20, [L, B, H], [20, 2, 1], [0.0; 3], flexcut_fe::mesh::Material::new("steel", 210e9, 0.3, 7850.0));
    let specs = [InterfaceSpec::parse("xmin:rbe2").unwrap(), InterfaceSpec::parse("xmax:rbe2").unwrap()];
    let itfs = resolve_interfaces(&mut mesh, &specs, 1.0).unwrap();
    let root = itfs[0].node;
    let fixed: Vec<FixedDof> = (0..6).map(|d| FixedDof { node: root, dof: d }).collect();
    let dofs = DofSystem::new(&mesh, itfs, &fixed).unwrap();
    let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
    let f = load_fn(&mesh, &dofs, &a);
    let mut rhs = faer::Mat::<f64>::from_fn(a.k.n(), 1, |i, _| f[i]);
    let mut ldlt = SparseLdlt::analyze(&a.k.pattern, Par::Seq).unwrap();
    ldlt.factorize(&a.k.pattern, &a.k.values).unwrap();
    ldlt.solve_in_place(rhs.as_mut());
    let u = (0..a.k.n()).map(|i| rhs[(i, 0)]).collect();
    (dofs, u)
}

/// `full_fe`'s displacement of the tip interface node.
fn full_fe_tip(load_fn: &dyn Fn(&flexcut_fe::Mesh, &DofSystem, &flexcut_fe::Assembled) -> Vec<f64>) -> [f64; 3] {
    let (dofs, u) = full_fe(load_fn);
    let td = &dofs.interface_dofs[1];
    [u[td[0] as usize], u[td[1] as usize], u[td[2] as usize]]
}

fn equilibrium_tip(model: &flexcut_model::Model) -> (f64, f64, f64) {
    let sys = System::new(model);
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut ws).unwrap();
    let mut rec = Recorder::new(&sys);
    rec.sample(&sys, &st, &mut ws);
    let p0 = [rec.data[0][0], rec.data[1][0], rec.data[2][0]];
    statics::equilibrium(&sys, &mut st, &mut ws).unwrap();
    rec.sample(&sys, &st, &mut ws);
    (rec.data[0][1] - p0[0], rec.data[1][1] - p0[1], rec.data[2][1] - p0[2])
}

#[test]
fn cantilever_static_deflection_equals_the_full_fe_solution() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = beam_superelement(dir.path(), "beam", ElementKind::Hex20, [L, B, H], [20, 2, 1], 20);
    // tip load: constraint modes make the reduction exact; the floating frame is geometrically
    // nonlinear (the load keeps its world direction while the body rotates by about
    // deflection/L), which differs from linear FE by (deflection/L)^2 ~ 1e-10 at 10 N
    let m = load(dir.path(), &cantilever_model(&fxb, r#"<flexcut:force name="p" marker="tip" fz="-10"/>"#, "0 0 0"));
    let (_, _, dz) = equilibrium_tip(&m);
    let fe = full_fe_tip(&|_, dofs, a| {
        let mut f = vec![0.0; a.k.n()];
        f[dofs.interface_dofs[1][2] as usize] = -10.0;
        f
    });
    assert!(rel(dz, fe[2]) < 1e-6, "tip load: multibody {dz} m, FE {} m", fe[2]);
    // gravity: a distributed load, captured by the 20 fixed-interface modes to 1e-3
    let m = load(dir.path(), &cantilever_model(&fxb, "", "0 0 -9.81"));
    let (_, _, dz) = equilibrium_tip(&m);
    let fe = full_fe_tip(&|mesh, dofs, a| {
        let rb = dofs.rigid_body_vectors(mesh, [0.0; 3]);
        let mut f = vec![0.0; a.k.n()];
        a.m.matvec(&rb[2], &mut f);
        f.iter_mut().for_each(|v| *v *= -9.81);
        f
    });
    assert!(rel(dz, fe[2]) < 1e-3, "gravity: multibody {dz} m, FE {} m", fe[2]);
    // and beam theory, q L^4 / (8 E I) within 2 %
    let q = 7850.0 * B * H * 9.81;
    let eb = -q / (8.0 * 210e9 * B * H.powi(3) / 12.0);
    assert!(rel(dz, eb) < 0.02, "{dz} vs {eb}");
}

#[test]
fn cantilever_system_modes_equal_the_fe_frequencies() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = beam_superelement(dir.path(), "beam", ElementKind::Hex20, [L, B, H], [20, 2, 1], 20);
    let m = load(dir.path(), &cantilever_model(&fxb, "", "0 0 0"));
    let sys = System::new(&m);
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut ws).unwrap();
    statics::equilibrium(&sys, &mut st, &mut ws).unwrap();
    let lin = linear::linearize(&sys, &st, &mut ws).unwrap();
    let modes = linear::modes(&sys, &lin).unwrap();
    // full FE, root clamped
    let mut mesh = flexcut_fe::generate::box_mesh(ElementKind::Hex20, [L, B, H], [20, 2, 1], [0.0; 3], flexcut_fe::mesh::Material::new("steel", 210e9, 0.3, 7850.0));
    let specs = [InterfaceSpec::parse("xmin:rbe2").unwrap(), InterfaceSpec::parse("xmax:rbe2").unwrap()];
    let itfs = resolve_interfaces(&mut mesh, &specs, 1.0).unwrap();
    let root = itfs[0].node;
    let fixed: Vec<FixedDof> = (0..6).map(|d| FixedDof { node: root, dof: d }).collect();
    let (_, a) = assembled(&mesh, &fixed, itfs);
    let fe = lowest(&a, 6).frequencies_hz();
    for i in 0..6 {
        let f = modes.undamped[i].frequency_hz;
        assert!(rel(f, fe[i]) < 1e-3, "mode {}: system {f} Hz, FE {} Hz", i + 1, fe[i]);
        // all the energy is in the one body
        assert!((modes.undamped[i].kinetic_share[0] - 1.0).abs() < 1e-9);
        assert!((modes.undamped[i].strain_share[0] - 1.0).abs() < 1e-3, "strain share {}", modes.undamped[i].strain_share[0]);
    }
}

/// A rod spinning at Omega about an axis through its root stretches under the centrifugal
/// load rho Omega^2 x: sigma(x) = rho Omega^2 (L^2 - x^2) / 2, u(L) = rho Omega^2 L^3 / (3 E)
/// (any strength-of-materials text on rotating bars, e.g. Timoshenko & Goodier, Theory of
/// Elasticity, 3rd ed., art. 134, in its one-dimensional limit). Spin softening changes it by
/// (Omega / omega_axial)^2 ~ 1e-3 here.
#[test]
fn spinning_rod_stretches_under_centrifugal_load() {
    let dir = tempfile::tempdir().unwrap();
    let a = 0.04;
    let (_, fxb) = beam_superelement(dir.path(), "rod", ElementKind::Hex20, [L, a, a], [20, 1, 1], 30);
    let omega = 300.0;
    let text = format!(
        r#"<robot name="spin" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="rod"/>
  <joint name="hub" type="continuous"><parent link="world"/><child link="rod"/><axis xyz="0 0 1"/></joint>
  <flexcut:flexible link="rod" file="{}" xyz="0 {} {}" damping="0.3"/>
  <flexcut:attach joint="hub" child_interface="xmin"/>
  <flexcut:marker name="tip" link="rod" interface="xmax"/>
  <flexcut:driver joint="hub" type="ramp" speed="{omega}" ramp_time="0.15"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver step="2e-4" rho_inf="0.6" start="assembly"/>
  <flexcut:sensor name="tip" type="marker" marker="tip"/>
</robot>"#,
        fxb.display(),
        -a / 2.0,
        -a / 2.0
    );
    let m = load(dir.path(), &text);
    let sys = System::new(&m);
    let (mut integ, mut st) = assembled_start(&sys, m.solver.rho_inf);
    let mut rec = Recorder::new(&sys);
    run(&mut integ, &mut st, 0.4, 2e-4, None, &mut |s, ws| rec.sample(&sys, s, ws)).unwrap();
    let n = rec.time.len();
    let r: Vec<f64> = (0..n).map(|i| (rec.data[0][i].powi(2) + rec.data[1][i].powi(2)).sqrt()).collect();
    // mean radial stretch over the last 0.1 s
    let tail = &r[n - 500..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64 - L;
    let exact = 7850.0 * omega * omega * L.powi(3) / (3.0 * 210e9);
    assert!(rel(mean, exact) < 0.02, "stretch {mean:e} m vs {exact:e} m");
    // the rod turned at the driven speed: about (0.4 - 0.15/2) * Omega rad
    assert!(integ.ws.stats.max_constraint_violation < 1e-8);
}

/// Flexible-to-flexible joint: two 1 m cantilever super-elements joined tip to root by a
/// fixed joint behave as one 2 m beam (full FE of the 2 m mesh, root clamped), frequencies
/// within the truncation of the two reductions.
#[test]
fn two_flexible_bodies_joined_end_to_end_behave_as_one_beam() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = beam_superelement(dir.path(), "half", ElementKind::Hex20, [L, B, H], [20, 2, 1], 24);
    let text = format!(
        r#"<robot name="two_halves" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="a"/>
  <link name="b"/>
  <joint name="clamp" type="fixed"><parent link="world"/><child link="a"/></joint>
  <joint name="splice" type="fixed"><parent link="a"/><child link="b"/><origin xyz="{L} 0 0"/></joint>
  <flexcut:flexible link="a" file="{f}" xyz="0 {y} {z}"/>
  <flexcut:flexible link="b" file="{f}" xyz="0 {y} {z}"/>
  <flexcut:attach joint="clamp" child_interface="xmin"/>
  <flexcut:attach joint="splice" parent_interface="xmax" child_interface="xmin"/>
  <flexcut:gravity xyz="0 0 0"/>
</robot>"#,
        f = fxb.display(),
        y = -B / 2.0,
        z = -H / 2.0
    );
    let m = load(dir.path(), &text);
    let sys = System::new(&m);
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut ws).unwrap();
    statics::equilibrium(&sys, &mut st, &mut ws).unwrap();
    let lin = linear::linearize(&sys, &st, &mut ws).unwrap();
    let modes = linear::modes(&sys, &lin).unwrap();
    // full 2 m beam: clamp x = 0 through a rigid coupling like the super-element's
    let mut mesh = flexcut_fe::generate::box_mesh(ElementKind::Hex20, [2.0 * L, B, H], [40, 2, 1], [0.0; 3], flexcut_fe::mesh::Material::new("steel", 210e9, 0.3, 7850.0));
    let specs = [InterfaceSpec::parse("xmin:rbe2").unwrap()];
    let itfs = resolve_interfaces(&mut mesh, &specs, 1.0).unwrap();
    let root = itfs[0].node;
    let fixed: Vec<FixedDof> = (0..6).map(|d| FixedDof { node: root, dof: d }).collect();
    let (_, a) = assembled(&mesh, &fixed, itfs);
    let fe = lowest(&a, 4).frequencies_hz();
    for i in 0..4 {
        let f = modes.undamped[i].frequency_hz;
        // the splice couples the two end faces rigidly (RBE2 on both sides): slightly stiffer
        assert!(rel(f, fe[i]) < 0.01, "mode {}: {f} Hz vs one-piece FE {} Hz", i + 1, fe[i]);
    }
    // energy is shared by both bodies
    let k = &modes.undamped[0].kinetic_share;
    assert!(k[0] > 0.05 && k[1] > 0.5, "{k:?}");
}

/// The finite-difference columns of the iteration matrix re-evaluate only the perturbed body,
/// its markers, the force elements and joints on it (`What::only_body`) and take the rest from
/// the unperturbed evaluation: the residual, constraints and element rates of such a column
/// equal those of a full evaluation at the perturbed state, for every coordinate of a model
/// with two flexible bodies on a joint, a track, a spring between them and a bushing to ground.
#[test]
fn a_jacobian_column_from_the_perturbed_body_alone_equals_the_full_evaluation() {
    use flexcut_dynamics::{State, System, What, Workspace, initial};
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = common::beam_superelement(dir.path(), "beam", flexcut_fe::mesh::ElementKind::Hex20, [1.0, 0.1, 0.05], [10, 2, 1], 6);
    let text = format!(
        r#"<robot name="two_beams" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="a"/>
  <link name="b"/>
  <link name="c"><inertial><mass value="20"/><inertia ixx="1" iyy="2" izz="3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="a"/><origin xyz="0 0 0.0499"/></joint>
  <flexcut:flexible link="a" file="{f}" xyz="0 -0.05 -0.025" damping="0.05"/>
  <flexcut:attach joint="free" child_interface="xmin"/>
  <joint name="hinge" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/></joint>
  <flexcut:flexible link="b" file="{f}" xyz="0 -0.05 -0.025" damping="0.05"/>
  <flexcut:attach joint="hinge" parent_interface="xmax" child_interface="xmin"/>
  <joint name="tip" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/></joint>
  <flexcut:attach joint="tip" parent_interface="xmax"/>
  <flexcut:marker name="a_rear" link="a" interface="xmin"/>
  <flexcut:marker name="a_mid" link="a" xyz="0.5 0 0"/>
  <flexcut:marker name="b_mid" link="b" xyz="0.5 0 0"/>
  <flexcut:marker name="hold" link="world" xyz="0 0 0.0499"/>
  <flexcut:track name="track" rollers="a_rear a_mid" radius="0.05" kg="1e7"/>
  <flexcut:spring name="s" marker1="a_mid" marker2="b_mid" k="2e4" c="50"/>
  <flexcut:bushing name="hold" marker1="hold" marker2="a_rear" kx="1e4" ky="1e4" kz="1e4" krx="1e3" kry="1e3" krz="1e3"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
</robot>"#,
        f = fxb.display()
    );
    let m = common::model_in(dir.path(), &text).unwrap_or_else(|e| panic!("{e}"));
    let sys = System::new(&m);
    let l = &sys.layout;
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut ws).unwrap();
    // a state away from rest: velocities, accelerations, multipliers and element states set
    let wave = |i: usize, s: f64| s * ((i as f64 * 0.7).sin() + 0.3);
    for i in 0..l.n_vel {
        st.vel[i] = wave(i, 0.05);
        st.acc[i] = wave(i + 3, 0.5);
    }
    for c in 0..l.n_con {
        st.lambda[c] = wave(c + 7, 100.0);
    }
    for j in 0..l.n_y {
        st.y[j] = wave(j + 11, 1e-6);
    }
    let full = What::default();
    let (mut work, mut base) = (sys.work(), flexcut_dynamics::system::Eval::new(l));
    sys.eval(st.t, &st.pos, &st.vel, &st.acc, &st.lambda, &st.y, full, &mut work, &mut base);
    let nb = l.body_vel.len();
    assert!(nb == 3 && l.body_n[0] > 0 && l.body_n[1] > 0);
    let mut checked = 0;
    for b in 0..nb {
        for j in l.body_block(b) {
            for velocity in [false, true] {
                let mut s = st.clone();
                if velocity {
                    s.vel[j] += 1e-3;
                } else {
                    let mut d = vec![0.0; l.n_vel];
                    d[j] = 1e-3;
                    s.pos.retract(l, &d);
                }
                // the column: from a copy of the unperturbed evaluation and its work
                let (mut w1, mut e1) = (work.clone(), base.clone());
                sys.eval(s.t, &s.pos, &s.vel, &s.acc, &s.lambda, &s.y, What { only_body: Some(b), ..full }, &mut w1, &mut e1);
                let (mut w2, mut e2) = (sys.work(), flexcut_dynamics::system::Eval::new(l));
                sys.eval(s.t, &s.pos, &s.vel, &s.acc, &s.lambda, &s.y, full, &mut w2, &mut e2);
                let scale = e2.r.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for (what, x, y) in [("r", &e1.r, &e2.r), ("phi", &e1.phi, &e2.phi), ("ydot", &e1.ydot, &e2.ydot)] {
                    let d = x.iter().zip(y.iter()).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                    assert!(d <= 1e-12 * scale, "body {b} coordinate {j} (velocity {velocity}): {what} differs by {d}");
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * l.n_vel);

    // and the whole matrices, with the columns' restores between bodies
    let (ek, ec) = tangent_errors(&sys, &st, &mut ws);
    assert!(ek < 1e-6 && ec < 1e-6, "K differs by {ek}, C by {ec} (relative, entry by entry)");
}

/// The largest entry-by-entry difference of K = dr/d(delta) and C = dr/dv from `tangents`
/// (the bodies' own terms analytic, the marker-borne terms central differences) from central
/// differences of full evaluations, relative to the entry, beyond the differences' round-off.
fn tangent_errors(sys: &System<'_>, st: &State, ws: &mut flexcut_dynamics::Workspace) -> (f64, f64) {
    let full = flexcut_dynamics::What::default();
    let l = &sys.layout;
    let (k, c, ..) = flexcut_dynamics::state::tangents(sys, st, full, true, ws);
    let nv = l.n_vel;
    let at = |s: &State| {
        let (mut w2, mut e2) = (sys.work(), flexcut_dynamics::system::Eval::new(l));
        sys.eval(s.t, &s.pos, &s.vel, &s.acc, &s.lambda, &s.y, full, &mut w2, &mut e2);
        e2.r
    };
    // the round-off of a central difference of row i with step eps: a few ulps of the
    // magnitude of the terms that sum to r_i, over 2 eps
    let (mut w0, mut e0) = (sys.work(), flexcut_dynamics::system::Eval::new(l));
    sys.eval(st.t, &st.pos, &st.vel, &st.acc, &st.lambda, &st.y, full, &mut w0, &mut e0);
    let size: Vec<f64> = (0..nv).map(|i| [&e0.r, &e0.g_quad, &e0.f_gravity, &e0.f_elastic, &e0.f_elements, &e0.f_supports, &e0.f_stiffening].iter().map(|v| v[i].abs()).sum()).collect();
    let mut reference = [vec![0.0; nv * nv], vec![0.0; nv * nv]];
    let mut noise = [vec![0.0; nv * nv], vec![0.0; nv * nv]];
    for j in 0..nv {
        for velocity in 0..2 {
            let eps = if velocity == 1 { 1e-6 * (1.0 + st.vel[j].abs()) } else { 1e-6 };
            let shifted = |sign: f64| {
                let mut s = st.clone();
                if velocity == 1 {
                    s.vel[j] += sign * eps;
                } else {
                    let mut d = vec![0.0; nv];
                    d[j] = sign * eps;
                    s.pos.retract(l, &d);
                }
                at(&s)
            };
            let (rp, rm) = (shifted(1.0), shifted(-1.0));
            for i in 0..nv {
                reference[velocity][i * nv + j] = (rp[i] - rm[i]) / (2.0 * eps);
                noise[velocity][i * nv + j] = 16.0 * f64::EPSILON * size[i] / (2.0 * eps);
            }
        }
    }
    let err = |m: &[f64], r: &[f64], noise: &[f64]| {
        let mut worst = 0.0f64;
        for (ij, (x, y)) in m.iter().zip(r).enumerate() {
            let beyond = ((x - y).abs() - noise[ij]).max(0.0);
            if beyond > 0.0 {
                worst = worst.max(beyond / y.abs());
            }
        }
        worst
    };
    (err(&k, &reference[0], &noise[0]), err(&c, &reference[1], &noise[1]))
}

/// The analytic tangent of a flexible body's own terms (body_tangent.rs) at a state where all
/// of them are large: a free solid beam with stress stiffening, tumbling at tens of rad/s while
/// it vibrates and accelerates, under gravity, equals central differences of the residual.
#[test]
fn the_analytic_tangent_of_a_tumbling_stiffened_body_equals_finite_differences() {
    use flexcut_dynamics::{State, System, Workspace};
    let dir = tempfile::tempdir().unwrap();
    let a = 0.04;
    let (_, fxb) = superelement_with(dir.path(), "spin", ElementKind::Hex20, [L, a, a], [10, 1, 1], &["xmin:rbe2"], 8, false, true);
    let text = format!(
        r#"<robot name="tumble" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <joint name="free" type="floating"><parent link="world"/><child link="beam"/></joint>
  <flexcut:flexible link="beam" file="{}" xyz="0 {} {}" damping="0.02" geometric_stiffening="true"/>
  <flexcut:attach joint="free" child_interface="xmin"/>
  <flexcut:gravity xyz="1 -2 -9.81"/>
  <flexcut:solver start="assembly"/>
</robot>"#,
        fxb.display(),
        -a / 2.0,
        -a / 2.0
    );
    let m = load(dir.path(), &text);
    let sys = System::new(&m);
    let l = &sys.layout;
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    let wave = |i: usize, s: f64| s * ((i as f64 * 0.7).sin() + 0.3);
    let mut d = vec![0.0; l.n_vel];
    for i in 0..l.n_vel {
        // a turned frame and modal coordinates of a deflection of about a millimetre
        d[i] = if i < 6 { wave(i, 0.8) } else { wave(i, 1e-3) };
        st.vel[i] = if i < 6 { wave(i + 5, 30.0) } else { wave(i + 5, 0.5) };
        st.acc[i] = if i < 6 { wave(i + 3, 200.0) } else { wave(i + 3, 50.0) };
    }
    st.pos.retract(l, &d);
    let (ek, ec) = tangent_errors(&sys, &st, &mut ws);
    eprintln!("tumbling body: K differs by {ek:.2e}, C by {ec:.2e} (relative, entry by entry)");
    assert!(ek < 1e-6 && ec < 1e-6, "K differs by {ek}, C by {ec}");
}

/// The tip of the clamped beam under a step load of 10 N from rest, undamped: the full FE
/// model integrated directly (Newmark average acceleration on its sparse LDL^T,
/// `flexcut_reduce::transient`) against the Craig–Bampton body in the multibody engine with
/// 5, 10, 20 and 40 fixed-interface modes (generalized-alpha with rho_inf = 1, the same
/// rule on a linear system), both with h = 1e-4 s over 2.5 periods of the first bending
/// mode (41.6 Hz). The constraint modes hold the static deflection exactly, so what is left
/// is the dynamics of the truncated modes: the error falls as modes are added.
#[test]
fn a_step_response_converges_to_the_full_fe_transient_as_modes_are_added() {
    let (h, t_end, force): (f64, f64, f64) = (1e-4, 0.06, -10.0);
    let steps = (t_end / h).round() as usize;
    // the full model: root interface clamped, the load on the tip interface's z DOF
    let mut mesh = flexcut_fe::generate::box_mesh(ElementKind::Hex20, [L, B, H], [20, 2, 1], [0.0; 3], flexcut_fe::mesh::Material::new("steel", 210e9, 0.3, 7850.0));
    let specs = [InterfaceSpec::parse("xmin:rbe2").unwrap(), InterfaceSpec::parse("xmax:rbe2").unwrap()];
    let itfs = resolve_interfaces(&mut mesh, &specs, 1.0).unwrap();
    let fixed: Vec<FixedDof> = (0..6).map(|d| FixedDof { node: itfs[0].node, dof: d }).collect();
    let dofs = DofSystem::new(&mesh, itfs, &fixed).unwrap();
    let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
    let tip_z = dofs.interface_dofs[1][2] as usize;
    let step_load = |_: f64, f: &mut [f64]| {
        f.fill(0.0);
        f[tip_z] = force;
    };
    let full = flexcut_reduce::transient::newmark(&flexcut_reduce::transient::NewmarkRequest { k: &a.k, m: &a.m, load: &step_load, step: h, steps, record: &[tip_z] }).unwrap();
    assert_eq!((full.factorizations, full.solves), (2, steps + 1), "one factorisation for the start, one for every step");
    let fe = &full.u[0];
    let peak = fe.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let dir = tempfile::tempdir().unwrap();
    let mut errors = Vec::new();
    for n in [5, 10, 20, 40] {
        let (_, fxb) = beam_superelement(dir.path(), &format!("b{n}"), ElementKind::Hex20, [L, B, H], [20, 2, 1], n);
        let extra = format!(r#"<flexcut:force name="p" marker="tip" fz="{force}"/><flexcut:solver step="{h}" rho_inf="1" start="assembly"/>"#);
        let m = load(dir.path(), &cantilever_model(&fxb, &extra, "0 0 0"));
        let (rec, _) = simulate(&m, t_end, h, None, false);
        let z = channel(&rec, "tip.z [m]");
        assert_eq!(z.len(), fe.len(), "{n} modes: one sample per step");
        let err = z.iter().zip(fe).map(|(zc, f)| (zc - z[0] - f).abs()).fold(0.0f64, f64::max) / peak;
        errors.push(err);
    }
    eprintln!("full FE: {} DOFs, peak tip deflection {peak:.6e} m; max error of the CB response relative to the peak for 5/10/20/40 modes: {errors:?}", a.k.n());
    // the undamped step response overshoots to about twice the static deflection
    let stat = full_fe_tip(&|_, dofs, a| {
        let mut f = vec![0.0; a.k.n()];
        f[dofs.interface_dofs[1][2] as usize] = force;
        f
    })[2];
    assert!((peak / stat.abs() - 2.0).abs() < 0.1, "peak {peak} against the static {stat}");
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "the error must fall as modes are added: {errors:?}");
    }
    // measured: 3.6e-3, 9.8e-4, 3.4e-4, 7.3e-5
    assert!(errors[0] < 1e-2 && errors[3] < 2e-4, "{errors:?}");
}

/// An integrator at the model's assembled start, with consistent velocities and accelerations.
fn assembled_start<'s, 'm>(sys: &'s System<'m>, rho_inf: f64) -> (Integrator<'s, 'm>, State) {
    let mut integ = Integrator::new(sys, rho_inf);
    let mut st = State::initial(sys);
    initial::assemble(sys, &mut st, &mut integ.ws).unwrap();
    initial::velocities(sys, &mut st, &mut integ.ws).unwrap();
    initial::accelerations(sys, &mut st, &mut integ.ws).unwrap();
    (integ, st)
}

/// The undamped system frequencies of `text`'s model linearised at t = 1 s of its run (the
/// hub brought to speed by a 0.5 s ramp) [Hz].
fn spinning_frequencies(dir: &Path, text: &str) -> Vec<f64> {
    let m = load(dir, text);
    let sys = System::new(&m);
    let (mut integ, mut st) = assembled_start(&sys, m.solver.rho_inf);
    run(&mut integ, &mut st, 1.0, 1e-3, None, &mut |_, _| {}).unwrap();
    let lin = linear::linearize(&sys, &st, &mut integ.ws).unwrap();
    linear::modes(&sys, &lin).unwrap().undamped.iter().map(|md| md.frequency_hz).collect()
}

fn spinning_solid(fxb: &Path, a: f64, omega: f64, stiffening: bool) -> String {
    format!(
        r#"<robot name="spin" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <joint name="hub" type="continuous"><parent link="world"/><child link="beam"/><axis xyz="0 0 1"/></joint>
  <flexcut:flexible link="beam" file="{}" xyz="0 {} {}" damping="0" geometric_stiffening="{stiffening}"/>
  <flexcut:attach joint="hub" child_interface="xmin"/>
  <flexcut:driver joint="hub" type="ramp" speed="{omega}" ramp_time="0.5"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver start="assembly"/>
</robot>"#,
        fxb.display(),
        -a / 2.0,
        -a / 2.0
    )
}

/// Stress stiffening of a solid (Hex20) super-element: a square steel cantilever spinning about
/// its root at lambda = Omega sqrt(rho A L^4 / E I) = 4 raises its flapwise bending frequencies
/// by mu(4) / mu(0) = 5.58500 / 3.51602 = 1.58845 and 24.27335 / 22.03449 = 1.10161 (the
/// Frobenius series of Wright et al. 1982, validation/rotating_cantilever/southwell.py) and its
/// first chordwise one by sqrt(mu^2 - lambda^2) / mu(0) = 1.10856; without the stiffening the
/// second flapwise one falls instead. The ratio to the same mesh's non-rotating frequency takes
/// the mesh's own error out; the linearisation is taken in the turning frames (regression: it
/// held the body-frame rates fixed and the first modes lost their centrifugal stiffness).
#[test]
fn stress_stiffening_lifts_a_spinning_solid_cantilever_to_the_southwell_frequencies() {
    let dir = tempfile::tempdir().unwrap();
    let a = 0.04;
    let (_, fxb) = superelement_with(dir.path(), "spin", ElementKind::Hex20, [L, a, a], [20, 1, 1], &["xmin:rbe2"], 12, false, true);
    let scale = a * (210e9f64 / (12.0 * 7850.0)).sqrt() / (L * L);
    let f0 = spinning_frequencies(dir.path(), &spinning_solid(&fxb, a, 1e-6, true));
    let f = spinning_frequencies(dir.path(), &spinning_solid(&fxb, a, 4.0 * scale, true));
    let (chord1, flap1, flap2) = (f[0] / f0[0], f[1] / f0[0], f[3] / f0[3]);
    eprintln!("non-rotating {:.4} / {:.4} Hz; lambda 4: {f:?}, ratios {chord1:.5} {flap1:.5} {flap2:.5}", f0[0], f0[3]);
    assert!(rel(flap1, 1.58845) < 1e-2, "first flapwise ratio {flap1} vs 1.58845");
    assert!(rel(chord1, 1.10856) < 1e-2, "first chordwise ratio {chord1} vs 1.10856");
    assert!(rel(flap2, 1.10161) < 5e-3, "second flapwise ratio {flap2} vs 1.10161");
    let off = spinning_frequencies(dir.path(), &spinning_solid(&fxb, a, 4.0 * scale, false));
    assert!(off[3] < f0[3], "without stiffening the second flapwise mode falls: {off:?}");
}

/// `geometric_stiffening="true"` on a super-element reduced without `--geometric-stiffness` is
/// refused, naming the attribute, the file and the flag.
#[test]
fn geometric_stiffening_without_kg_inertia_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = superelement(dir.path(), "plain", ElementKind::Hex8I, [1.0, 0.1, 0.1], [10, 1, 1], &["xmin:rbe2"], 4, false);
    let p = dir.path().join("m.urdf");
    std::fs::write(&p, spinning_solid(&fxb, 0.1, 5.0, true)).unwrap();
    let err = flexcut_model::load(&p, &flexcut_elements::registry()).err().expect("refused").to_string();
    assert!(err.contains("geometric_stiffening") && err.contains("plain.fxb") && err.contains("--geometric-stiffness"), "{err}");
}

/// Node sensors (issue 19): the deformation of any output node of a flexible body. Under
/// gravity the cantilever's tip node, seen from the clamped root interface, sags as the tip
/// marker does (the same point: the tip face's centroid, where the RBE2 reference sits) and as
/// beam theory says; its velocity is the time derivative of its displacement.
#[test]
fn node_sensors_give_the_deformation_of_any_node() {
    let dir = tempfile::tempdir().unwrap();
    let (mesh, fxb) = beam_superelement(dir.path(), "beam", ElementKind::Hex20, [L, B, H], [20, 2, 1], 20);
    let tip = (0..mesh.n_nodes()).find(|&i| (mesh.coords[i][0] - L).abs() < 1e-12 && (mesh.coords[i][1] - B / 2.0).abs() < 1e-12 && (mesh.coords[i][2] - H / 2.0).abs() < 1e-12).expect("a mid-edge node at the tip face's centroid");
    let id = mesh.node_ids[tip];
    let sensors = format!(
        r#"<flexcut:sensor name="n" type="node" link="beam" nodes="{id}" interface="xmin"/>
  <flexcut:sensor name="nv" type="node" link="beam" nodes="{id}" quantity="velocity" interface="xmin"/>"#
    );
    let m = load(dir.path(), &cantilever_model(&fxb, &sensors, "0 0 -9.81"));
    let (dx, dy, dz) = equilibrium_tip(&m);
    let (rec, _) = equilibrium_sample(&m);
    let uz = channel(&rec, &format!("n.{id}.uz [m]"))[0];
    let ux = channel(&rec, &format!("n.{id}.ux [m]"))[0];
    assert!(rel(uz, dz) < 1e-6 && (ux - dx).abs() < 1e-3 * dz.abs() && dy.abs() < 1e-12, "node {uz} m, marker {dz} m");
    let q = 7850.0 * B * H * 9.81;
    let eb = -q / (8.0 * 210e9 * B * H.powi(3) / 12.0);
    assert!(rel(uz, eb) < 0.02, "{uz} vs beam theory {eb}");
    // released from the undeformed shape: the tip node oscillates; v = du/dt
    let (rec, _) = simulate(&m, 0.01, 1e-4, None, false);
    let (u, v) = (channel(&rec, &format!("n.{id}.uz [m]")), channel(&rec, &format!("nv.{id}.vz [m/s]")));
    let vmax = v.iter().fold(0.0f64, |t, x| t.max(x.abs()));
    let mut worst = 0.0f64;
    for k in 1..u.len() - 1 {
        worst = worst.max(((u[k + 1] - u[k - 1]) / 2e-4 - v[k]).abs());
    }
    assert!(vmax > 1e-4 && worst < 2e-2 * vmax, "central differences of u off v by {worst:e} m/s of {vmax:e}");
}

/// A free steel beam (1 m, 0.05 m square section, no gravity; a link without a parent joint) reduced with its root as the
/// only interface and orthonormalised: its modal coordinates are the free-free elastic modes.
fn free_beam(fxb: &Path, initial: &str) -> String {
    let a = 0.05;
    format!(
        r#"<robot name="free" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <flexcut:flexible link="beam" file="{}" xyz="0 {} {}"/>
  <flexcut:marker name="o" link="beam"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver start="assembly" rho_inf="1.0"/>
  {initial}
  <flexcut:sensor name="modal" type="modal" link="beam"/>
  <flexcut:sensor name="ov" type="marker" marker="o" quantity="velocity"/>
  <flexcut:sensor name="ow" type="marker" marker="o" quantity="angular_velocity"/>
</robot>"#,
        fxb.display(),
        -a / 2.0,
        -a / 2.0
    )
}

/// `<flexcut:initial link modes>` releases a free beam from its first elastic mode: the modal
/// coordinate swings as q0 cos(2 pi f1 t). Reference: the free-free Euler–Bernoulli beam,
/// f1 = 4.7300^2 / (2 pi L^2) sqrt(E I / (rho A)) = 265.8 Hz (Blevins, Formulas for Natural
/// Frequency and Mode Shape, table 8-1), within 3 % (shear and the Hex20 mesh); the traced
/// frequency against the super-element's own f1 is a consistency check of the engine (1 %).
#[test]
fn given_modal_coordinates_start_a_free_vibration_at_the_modes_frequency() {
    let dir = tempfile::tempdir().unwrap();
    let a = 0.05;
    let (_, fxb) = superelement(dir.path(), "beam", ElementKind::Hex20, [L, a, a], [20, 1, 1], &["xmin:rbe2"], 6, false);
    let q0 = 1e-3;
    let m = load(dir.path(), &free_beam(&fxb, &format!(r#"<flexcut:initial link="beam" modes="{q0}"/>"#)));
    let f1 = m.bodies[0].flex().unwrap().frequencies_hz[0];
    let eb = 4.7300f64.powi(2) / (2.0 * std::f64::consts::PI * L * L) * (210e9 * a * a / (12.0 * 7850.0)).sqrt();
    assert!(rel(f1, eb) < 0.03, "super-element f1 {f1} Hz vs Euler-Bernoulli {eb} Hz");
    let h = 2e-5;
    let (rec, stats) = simulate(&m, 10.0 / f1, h, None, false);
    assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
    let q = channel(&rec, "modal.q1 [-]");
    let w = 2.0 * std::f64::consts::PI * f1;
    let worst = rec.time.iter().zip(q).map(|(t, q)| (q - q0 * (w * t).cos()).abs()).fold(0.0, f64::max);
    // measured: f1 = 264.0 Hz (0.7 % below 265.8), worst 5.6e-3 q0: the trapezoidal rule's
    // period error (w h)^2 / 12 = 9.2e-5 over ten periods is a phase of 5.8e-3 rad
    assert!(worst < 1e-2 * q0, "q1 off q0 cos(w t) by {:.2e} of q0 over ten periods", worst / q0);
}

/// On a flexible link whose mesh frame is offset from the link frame, the given linear and
/// angular velocities are the link origin's and the link's: the link origin starts at rest
/// while the body spins about it.
#[test]
fn a_flexible_link_given_a_spin_turns_about_its_link_origin() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = superelement(dir.path(), "beam", ElementKind::Hex20, [L, 0.05, 0.05], [10, 1, 1], &["xmin:rbe2"], 4, false);
    let m = load(dir.path(), &free_beam(&fxb, r#"<flexcut:initial link="beam" linear="0 0 0" angular="0 0 10"/>"#));
    let (rec, stats) = simulate(&m, 1e-4, 1e-4, None, false);
    assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
    let v: Vec<f64> = ["ov.x [m/s]", "ov.y [m/s]", "ov.z [m/s]"].iter().map(|c| channel(&rec, c)[0]).collect();
    let wz = channel(&rec, "ow.z [rad/s]")[0];
    assert!(v.iter().all(|x| x.abs() < 1e-9) && (wz - 10.0).abs() < 1e-9, "link origin velocity {v:?}, spin {wz}");
}

/// Regression: a flexible body spun up by a joint rate started with modal rates from the
/// minimum-energy solve: the constraint at the root lets the solve trade the frame's motion for
/// elastic rates (q_dot = -M_qq^-1 M_qr v on the root's constraint), so a beam spun about its
/// root started bending backwards at a rate. The rates the user does not give start at 0 where
/// the constraints leave them free: the body starts moving rigidly.
#[test]
fn regression_a_spun_flexible_body_started_with_modal_rates_from_the_minimum_energy_solve() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = superelement(dir.path(), "beam", ElementKind::Hex20, [L, 0.05, 0.05], [10, 1, 1], &["xmin:rbe2"], 4, false);
    let text = format!(
        r#"<robot name="hub" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <joint name="hub" type="continuous"><parent link="world"/><child link="beam"/><axis xyz="0 0 1"/></joint>
  <flexcut:flexible link="beam" file="{}" xyz="0 -0.025 -0.025"/>
  <flexcut:attach joint="hub" child_interface="xmin"/>
  <flexcut:initial joint="hub" velocity="10"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver start="assembly"/>
</robot>"#,
        fxb.display()
    );
    let m = load(dir.path(), &text);
    let sys = System::new(&m);
    let mut ws = Workspace::new(&sys);
    let (st, _) = flexcut::simulation::start(&sys, &mut ws, false, true, &mut flexcut::timings::Phases::default()).unwrap();
    let rates = &st.vel[6..];
    assert_eq!(rates.len(), 4);
    // before: -0.72, 0.22, -1.03, 0.45 1/s against the spin of 10 rad/s
    assert!(rates.iter().all(|q| q.abs() < 1e-9), "modal rates {rates:?}");
    assert!((st.vel[5] - 10.0).abs() < 1e-9, "spin {:?}", &st.vel[..6]);
}

/// Modal coordinates given with a start from the static equilibrium, which would replace them,
/// are refused at load with the element's line.
#[test]
fn given_modal_coordinates_need_a_start_from_the_assembly() {
    let dir = tempfile::tempdir().unwrap();
    let (_, fxb) = superelement(dir.path(), "beam", ElementKind::Hex20, [L, 0.05, 0.05], [10, 1, 1], &["xmin:rbe2"], 4, false);
    let text = free_beam(&fxb, r#"<flexcut:initial link="beam" modes="1e-3"/>"#);
    let err = model_in(dir.path(), &text.replace(r#"start="assembly" "#, "")).unwrap_err();
    assert!(err.contains("start=\"assembly\"") && err.contains("m.urdf:8:"), "{err}");
    let text = free_beam(&fxb, r#"<flexcut:initial link="beam" modes="1e-3 0 0 0 0"/>"#);
    let err = model_in(dir.path(), &text).unwrap_err();
    assert!(err.contains("has 5 values") && err.contains("4 modal coordinates"), "{err}");
}

/// `<flexcut:marker node="ID">` on any output node of a flexible body follows that node through
/// the mode shapes and carries loads: 100 N down at a mid-span node on the top face of the
/// clamped beam deflects the tip and the node as the full FE model of the same mesh with the
/// load at that node (the Craig–Bampton basis with 20 fixed-interface modes is not exact for a
/// load between the interfaces: measured below).
#[test]
fn a_marker_at_any_node_follows_its_deformation_and_carries_loads() {
    let dir = tempfile::tempdir().unwrap();
    let (mesh, fxb) = beam_superelement(dir.path(), "beam", ElementKind::Hex20, [L, B, H], [20, 2, 1], 20);
    let at = |i: usize, x: [f64; 3]| (0..3).all(|c| (mesh.coords[i][c] - x[c]).abs() < 1e-12);
    let mid = (0..mesh.n_nodes()).find(|&i| at(i, [L / 2.0, B / 2.0, H])).expect("a node at mid-span on the top face");
    let id = mesh.node_ids[mid];
    let extra = format!(r#"<flexcut:marker name="mid" link="beam" node="{id}"/><flexcut:force name="p" marker="mid" fz="-100"/>"#);
    let text = cantilever_model(&fxb, &extra, "0 0 0").replace("</robot>", "  <flexcut:sensor name=\"mid\" type=\"marker\" marker=\"mid\"/>\n</robot>");
    let m = load(dir.path(), &text);
    let (_, _, tip) = equilibrium_tip(&m);
    let (rec, _) = equilibrium_sample(&m);
    let node_z = channel(&rec, "mid.z [m]")[0] - H / 2.0;
    let z_of = |dofs: &DofSystem| match dofs.map[dofs.node_offset[mid] + 2] {
        flexcut_fe::DofMap::Indep(q) => q as usize,
        _ => panic!("the mid-span node's z is not an independent DOF"),
    };
    let (dofs, u) = full_fe(&|_, dofs, a| {
        let mut f = vec![0.0; a.k.n()];
        f[z_of(dofs)] = -100.0;
        f
    });
    let (td, fe_node) = (&dofs.interface_dofs[1], u[z_of(&dofs)]);
    let fe = [u[td[0] as usize], u[td[1] as usize], u[td[2] as usize]];
    // measured: tip 5e-6, the loaded node 1.4e-3 (its local deflection needs more modes)
    assert!(rel(tip, fe[2]) < 1e-4, "tip: multibody {tip} m, FE {} m", fe[2]);
    assert!(rel(node_z, fe_node) < 5e-3, "loaded node: multibody {node_z} m, FE {fe_node} m");
    // a node the super-element does not hold, or a node and an interface at once, are refused
    for (attrs, want) in [("node=\"999999\"", "not an output node"), ("node=\"x\"", "not a mesh node id"), (&*format!("node=\"{id}\" interface=\"xmax\""), "not both")] {
        let bad = cantilever_model(&fxb, &format!(r#"<flexcut:marker name="bad" link="beam" {attrs}/>"#), "0 0 0");
        let err = model_in(dir.path(), &bad).unwrap_err();
        assert!(err.contains(want) && err.contains("marker 'bad'"), "{attrs}: {err}");
    }
}

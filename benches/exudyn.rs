//! flexcut and Exudyn side by side on the same models, in one run (issue 19).
//!
//! For each model the bench builds the mesh once and hands both codes the same data: flexcut
//! reduces it to a Craig–Bampton super-element (RBE2 interfaces, fixed-interface modes); the
//! free K and M, the node coordinates and the model's parameters go to `benches/exudyn/peer.py`,
//! which builds the same model in Exudyn (its own Hurty–Craig–Bampton modes of the same
//! matrices on the same node sets, `ObjectFFRFreducedOrder`) and integrates it. Both use
//! generalized-alpha with the same spectral radius and step, both record the traced points at
//! every step, and both are timed without their setup. The bench reports steps/s, Newton
//! iterations and matrix builds per step, and the traces' agreement: flexcut against Exudyn at
//! the step h, and each code against itself at h/2 (how far each is from its converged trace).
//!
//! Models (steel, E = 210 GPa, nu = 0.3, rho = 7850 kg/m^3; sizes are round numbers of a
//! benchmark, not a validated machine):
//! - `rotor`: a 1 x 0.1 x 0.1 m shaft (Hex8I, 20 x 2 x 2 cells, 8 fixed-interface modes plus
//!   the 6 constraint modes of its second end) floating on two bearing spring-dampers at its end
//!   faces (k = 1e7 N/m, c = 2e3 N s/m radially, the same axially at one end), started at
//!   3 000 r/min about its axis and released under gravity; again on a 10 x 1 x 1 mesh of the
//!   same shaft (44 nodes instead of 189), since only Exudyn's cost follows the mesh.
//! - `pendulum`: a 1 x 0.1 x 0.1 m beam (8 modes) on a revolute joint at its root, released
//!   horizontally under gravity.
//! - `machine`: a rigid turret (500 kg) on a vertical revolute, started slewing at 0.5 rad/s,
//!   carrying two flexible boom sections (each 1 x 0.1 x 0.1 m, 8 modes, two interfaces) on
//!   horizontal revolutes in a chain and a rigid 100 kg head fixed to the last; released with
//!   the booms horizontal under gravity.
//!
//! `cargo bench --bench exudyn` (needs `pip install exudyn==1.13.6 scipy`); figures in
//! docs/performance.md. Run with RAYON_NUM_THREADS=1: Exudyn's solver runs on one thread.

use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "support/perf_doc.rs"]
mod perf_doc;

use flexcut_dynamics::{Integrator, Recorder, System};
use flexcut_fe::mesh::{ElementKind, Material};
use flexcut_fe::{AssemblyOptions, DofSystem, assemble};
use serde_json::{Value, json};

const KIND: ElementKind = ElementKind::Hex8I;
const SIZE: [f64; 3] = [1.0, 0.1, 0.1];
/// the cells of the bench mesh (189 nodes) and of a coarser one (44 nodes) on which the
/// rotor runs again: Exudyn's reduced-order body works on nodal quantities, flexcut's on the
/// super-element's invariants, so only one of the two costs follows the mesh
const CELLS: [usize; 3] = [20, 2, 2];
const COARSE: [usize; 3] = [10, 1, 1];
const MODES: usize = 8;
/// the mesh's first corner [m]: the beam's axis on the x axis of its frame, so that a spin
/// about the axis moves the floating frame's origin not at all (an origin off the axis
/// travels on a circle, and both codes integrate that circle with the step's error)
const ORIGIN: [f64; 3] = [0.0, -SIZE[1] / 2.0, -SIZE[2] / 2.0];
/// spectral radius at infinite frequency, both codes
const RHO_INF: f64 = 0.8;
/// gravity [m/s^2]
const G: [f64; 3] = [0.0, 0.0, -9.81];

/// Writes the free stiffness and mass matrices of the bench's mesh as MatrixMarket
/// (symmetric, lower triangle; equation 3 i + c for node i, direction c) and its node
/// coordinates, for the peer.
fn write_free_matrices(dir: &Path, name: &str, cells: [usize; 3]) {
    let mesh = flexcut_fe::generate::box_mesh(KIND, SIZE, cells, ORIGIN, Material::new("steel", 210e9, 0.3, 7850.0));
    let dofs = DofSystem::new(&mesh, vec![], &[]).unwrap();
    let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
    let n = 3 * mesh.node_ids.len();
    for (m, suffix) in [(&a.k, "K"), (&a.m, "M")] {
        let p = &m.pattern;
        let mut lines = Vec::new();
        for j in 0..p.n {
            for k in p.col_ptr[j] as usize..p.col_ptr[j + 1] as usize {
                let i = p.row_idx[k] as usize;
                let eq = |d: usize| {
                    let (node, c) = dofs.indep_owner[d];
                    3 * node as usize + c as usize
                };
                let (r, c) = (eq(i).max(eq(j)), eq(i).min(eq(j)));
                lines.push(format!("{} {} {:.17e}", r + 1, c + 1, m.values[k]));
            }
        }
        let text = format!("%%MatrixMarket matrix coordinate real symmetric\n{n} {n} {}\n{}\n", lines.len(), lines.join("\n"));
        std::fs::write(dir.join(format!("{name}_{suffix}.mtx")), text).unwrap();
    }
    let nodes: Vec<String> = mesh.coords.iter().map(|p| format!("{:.17e} {:.17e} {:.17e}", p[0], p[1], p[2])).collect();
    std::fs::write(dir.join(format!("{name}_nodes.txt")), nodes.join("\n") + "\n").unwrap();
}

/// The fixed-interface frequencies a super-element file holds [Hz].
fn fixed_hz(fxb: &Path) -> Vec<f64> {
    let se = flexcut_reduce::superelement::SuperElement::read(fxb).unwrap();
    match &se.arrays["fixed_interface_hz"].data {
        flexcut_reduce::npz::Data::F64(v) => v.clone(),
        _ => panic!("fixed_interface_hz is not float64"),
    }
}

struct Case {
    name: &'static str,
    what: String,
    /// the mesh files' stem
    mesh: &'static str,
    /// flexcut's fixed-interface frequencies of the super-element [Hz]
    fixed_hz: Vec<f64>,
    /// the URDF, given the super-element file
    urdf: String,
    /// the peer's description (case.json without steps and step)
    peer: Value,
    /// flexcut marker sensors traced, named as the peer's traces
    traces: Vec<&'static str>,
    /// the compared components of the traced points (1 = x, 2 = y, 3 = z) and why others are not
    components: (&'static [usize], &'static str),
    step: f64,
    steps: usize,
}

/// A flexible body entry of the peer's case: the bench mesh, its frame at `position`, the
/// beam's axis through the frame's origin.
fn peer_body(name: &str, mesh: &str, position: [f64; 3], boundaries: &[f64], angular: [f64; 3], velocity: [f64; 3]) -> Value {
    json!({"name": name, "mesh": mesh, "offset": [0.0, 0.0, 0.0], "boundaries_x": boundaries, "modes": MODES,
           "position": position, "angular_velocity": angular, "velocity": velocity, "gravity": G})
}

fn at(body: &str, boundary: usize) -> Value {
    json!({"body": body, "boundary": boundary})
}

fn ground(x: [f64; 3]) -> Value {
    json!({"body": "ground", "at": x})
}

fn flexible(link: &str, fxb: &Path) -> String {
    format!(r#"<flexcut:flexible link="{link}" file="{}" damping="0"/>"#, fxb.display())
}

/// A model file: `body` between the world link and the gravity and solver lines all cases share.
fn robot(name: &str, body: &str, step: f64) -> String {
    format!(
        r#"<robot name="{name}" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  {body}
  <flexcut:gravity xyz="{} {} {}"/>
  <flexcut:solver step="{step}" rho_inf="{RHO_INF}" start="assembly"/>
</robot>"#,
        G[0], G[1], G[2]
    )
}

fn rotor(two: &Path, mesh: &'static str, nodes: usize) -> Case {
    let (k, c) = (1e7, 2e3);
    let w = 3000.0 * 2.0 * std::f64::consts::PI / 60.0;
    let urdf = robot(
        "rotor",
        &format!(
            r#"<link name="rotor"/>
  <joint name="free" type="floating"><parent link="world"/><child link="rotor"/></joint>
  {flex}
  <flexcut:attach joint="free" child_interface="xmin"/>
  <flexcut:marker name="g0" link="world"/>
  <flexcut:marker name="g1" link="world" xyz="1 0 0"/>
  <flexcut:marker name="end0" link="rotor" interface="xmin"/>
  <flexcut:marker name="end1" link="rotor" interface="xmax"/>
  <flexcut:bushing name="bearing0" marker1="g0" marker2="end0" kx="{k}" ky="{k}" kz="{k}" cx="{c}" cy="{c}" cz="{c}"/>
  <flexcut:bushing name="bearing1" marker1="g1" marker2="end1" ky="{k}" kz="{k}" cy="{c}" cz="{c}"/>
  <flexcut:initial link="rotor" angular="{w} 0 0"/>
  <flexcut:sensor name="end1" type="marker" marker="end1" quantity="position"/>
  <flexcut:sensor name="end0" type="marker" marker="end0" quantity="position"/>"#,
            flex = flexible("rotor", two)
        ),
        1e-4,
    );
    let peer = json!({
        "flexible": [peer_body("rotor", mesh, [0.0; 3], &[0.0, 1.0], [w, 0.0, 0.0], [0.0; 3])],
        "bearings": [
            {"marker1": ground([0.0; 3]), "marker2": at("rotor", 0), "k": [k, k, k], "c": [c, c, c]},
            {"marker1": ground([1.0, 0.0, 0.0]), "marker2": at("rotor", 1), "k": [0.0, k, k], "c": [0.0, c, c]}
        ],
        "traces": [{"name": "end1", "body": "rotor", "boundary": 1}, {"name": "end0", "body": "rotor", "boundary": 0}]
    });
    let what = format!("spinning rotor on two bearing spring-dampers, 3000 r/min, 8 + 6 modes, {nodes}-node mesh");
    Case {
        name: "rotor",
        what,
        mesh,
        fixed_hz: fixed_hz(two),
        urdf,
        peer,
        traces: vec!["end1", "end0"],
        components: (
            &[2, 3],
            "rotor: radial components only; the axial one, a vibration that the sudden centrifugal load starts in modes up to 2.6 kHz (4 steps per period at h = 0.1 ms), is resolved by neither code at this step (each differs from its own h/2 run by half its range) and is left out",
        ),
        step: 1e-4,
        steps: 10_000,
    }
}

fn pendulum(two: &Path) -> Case {
    let urdf = robot(
        "flexible_pendulum",
        &format!(
            r#"<link name="beam"/>
  <joint name="pivot" type="revolute"><parent link="world"/><child link="beam"/><axis xyz="0 1 0"/></joint>
  {flex}
  <flexcut:attach joint="pivot" child_interface="xmin"/>
  <flexcut:marker name="tip" link="beam" interface="xmax"/>
  <flexcut:sensor name="tip" type="marker" marker="tip" quantity="position"/>"#,
            flex = flexible("beam", two)
        ),
        1e-3,
    );
    let peer = json!({
        "flexible": [peer_body("beam", "bar", [0.0; 3], &[0.0, 1.0], [0.0; 3], [0.0; 3])],
        "joints": [{"marker1": ground([0.0; 3]), "marker2": at("beam", 0), "constrained": [1, 1, 1, 1, 0, 1]}],
        "traces": [{"name": "tip", "body": "beam", "boundary": 1}]
    });
    Case { name: "pendulum", what: "flexible pendulum under gravity, revolute at the root, 8 + 6 modes".into(), mesh: "bar", fixed_hz: fixed_hz(two), urdf, peer, traces: vec!["tip"], components: (&[1, 2, 3], ""), step: 1e-3, steps: 2_000 }
}

/// Largest difference of two traces over the samples at the same times (every `stride`-th
/// sample of `fine`), over the range of `coarse`'s component: each component of each point.
fn disagreement(coarse: &[[f64; 4]], fine: &[[f64; 4]], stride: usize, components: &[usize]) -> f64 {
    let mut worst: f64 = 0.0;
    for &c in components {
        let (lo, hi) = coarse.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s[c]), hi.max(s[c])));
        let range = hi - lo;
        // a component that moves less than 1 um (1e-6 of the models' 1 m size: a bearing's
        // sideways drift of 1e-8 m) has no range to compare with
        if range < 1e-6 {
            continue;
        }
        for (i, a) in coarse.iter().enumerate() {
            let Some(b) = fine.get(i * stride) else { break };
            assert!((a[0] - b[0]).abs() < 1e-9, "sample {i}: t = {} s against {} s", a[0], b[0]);
            worst = worst.max((a[c] - b[c]).abs() / range);
        }
    }
    worst
}

/// The peer's traces as (t, x, y, z) samples.
fn peer_traces(v: &Value) -> std::collections::BTreeMap<String, Vec<[f64; 4]>> {
    let col = |t: &Value, c: &str| -> Vec<f64> { t[c].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    v["traces"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(name, t)| {
            let (tt, x, y, z) = (col(t, "t"), col(t, "x"), col(t, "y"), col(t, "z"));
            (name.clone(), (0..tt.len()).map(|i| [tt[i], x[i], y[i], z[i]]).collect())
        })
        .collect()
}

/// The worst disagreement over a case's traced points.
fn worst(case: &Case, a: &std::collections::BTreeMap<String, Vec<[f64; 4]>>, b: &std::collections::BTreeMap<String, Vec<[f64; 4]>>, stride: usize) -> f64 {
    case.traces.iter().map(|n| disagreement(&a[*n], &b[*n], stride, case.components.0)).fold(0.0, f64::max)
}

fn machine(two: &Path) -> Case {
    let w = 0.5;
    let urdf = robot(
        "machine",
        &format!(
            r#"<link name="turret"><inertial><mass value="500"/><inertia ixx="50" iyy="50" izz="50" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="boom1"/>
  <link name="boom2"/>
  <link name="head"><inertial><mass value="100"/><inertia ixx="2" iyy="2" izz="2" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slew" type="continuous"><parent link="world"/><child link="turret"/><axis xyz="0 0 1"/></joint>
  <joint name="luff1" type="revolute"><parent link="turret"/><child link="boom1"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/></joint>
  <joint name="luff2" type="revolute"><parent link="boom1"/><child link="boom2"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="head" type="fixed"><parent link="boom2"/><child link="head"/><origin xyz="1 0 0"/></joint>
  {f1}
  {f2}
  <flexcut:attach joint="luff1" child_interface="xmin"/>
  <flexcut:attach joint="luff2" parent_interface="xmax" child_interface="xmin"/>
  <flexcut:attach joint="head" parent_interface="xmax"/>
  <flexcut:initial joint="slew" velocity="{w}"/>
  <flexcut:marker name="tip1" link="boom1" interface="xmax"/>
  <flexcut:marker name="tip2" link="boom2" interface="xmax"/>
  <flexcut:sensor name="tip1" type="marker" marker="tip1" quantity="position"/>
  <flexcut:sensor name="tip2" type="marker" marker="tip2" quantity="position"/>"#,
            f1 = flexible("boom1", two),
            f2 = flexible("boom2", two)
        ),
        1e-3,
    );
    // the rigid co-rotation with the turret: v = omega x r
    let rigid = |name: &str, m: f64, i: f64, p: [f64; 3]| json!({"name": name, "mass": m, "inertia": i, "position": p, "velocity": [0.0, w * p[0], 0.0], "angular_velocity": [0.0, 0.0, w], "gravity": G});
    let peer = json!({
        "flexible": [peer_body("boom1", "bar", [0.0, 0.0, 0.5], &[0.0, 1.0], [0.0, 0.0, w], [0.0; 3]), peer_body("boom2", "bar", [1.0, 0.0, 0.5], &[0.0, 1.0], [0.0, 0.0, w], [0.0, w, 0.0])],
        "rigid": [rigid("turret", 500.0, 50.0, [0.0; 3]), rigid("head", 100.0, 2.0, [2.0, 0.0, 0.5])],
        "joints": [
            {"marker1": ground([0.0; 3]), "marker2": {"body": "turret", "at": [0.0, 0.0, 0.0]}, "constrained": [1, 1, 1, 1, 1, 0]},
            {"marker1": {"body": "turret", "at": [0.0, 0.0, 0.5]}, "marker2": at("boom1", 0), "constrained": [1, 1, 1, 1, 0, 1]},
            {"marker1": at("boom1", 1), "marker2": at("boom2", 0), "constrained": [1, 1, 1, 1, 0, 1]},
            {"marker1": at("boom2", 1), "marker2": {"body": "head", "at": [0.0, 0.0, 0.0]}, "constrained": [1, 1, 1, 1, 1, 1]}
        ],
        "traces": [{"name": "tip1", "body": "boom1", "boundary": 1}, {"name": "tip2", "body": "boom2", "boundary": 1}]
    });
    Case {
        name: "machine",
        what: "machine: rigid turret slewing, two flexible boom sections (8 + 6 modes each), rigid head; 4 joints".into(),
        mesh: "bar",
        fixed_hz: fixed_hz(two),
        urdf,
        peer,
        traces: vec!["tip1", "tip2"],
        components: (&[1, 2, 3], ""),
        step: 1e-3,
        steps: 1_000,
    }
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let reduce = |name: &str, cells: [usize; 3]| {
        write_free_matrices(dir.path(), name, cells);
        common::superelement_at(dir.path(), name, KIND, SIZE, cells, ORIGIN, &["xmin:rbe2", "xmax:rbe2"], MODES, false, false).1
    };
    let (fine, coarse) = (reduce("bar", CELLS), reduce("coarse", COARSE));
    let nodes = |c: [usize; 3]| (c[0] + 1) * (c[1] + 1) * (c[2] + 1);
    let cases = vec![rotor(&fine, "bar", nodes(CELLS)), rotor(&coarse, "coarse", nodes(COARSE)), pendulum(&fine), machine(&fine)];
    let only = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let mut table = String::from(
        "| model | coordinates (flexcut / Exudyn) | steps | flexcut steps/s | Exudyn steps/s | speed ratio | Newton its/step (flexcut / Exudyn) | matrix builds (flexcut / Exudyn) | flexcut vs Exudyn at h | flexcut h vs h/2 | Exudyn h vs h/2 | fixed-interface frequencies |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    let mut notes = Vec::new();
    for case in cases.iter().filter(|c| only.as_deref().is_none_or(|o| c.name.contains(o))) {
        // flexcut's runs take a fraction of a second: one to warm up (the first case ran 30 %
        // slower without it), then the median of three, against the machine's noise (Exudyn's
        // take seconds, one each for modified and full Newton)
        let mut runs: Vec<Run> = (0..4).map(|_| run_flexcut(dir.path(), case, case.step)).skip(1).collect();
        runs.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
        let fx = runs.swap_remove(1);
        let fx2 = run_flexcut(dir.path(), case, case.step / 2.0);
        // the h/2 run gives only a converged trace, so one Newton variant (Exudyn's default) is enough
        let (ex, ex2) = (run_exudyn(dir.path(), case, case.step), run_exudyn_with(dir.path(), case, case.step / 2.0, true));
        let (et, et2) = (peer_traces(&ex), peer_traces(&ex2));
        let samples = et[case.traces[0]].len();
        assert!(ex["ok"].as_bool().unwrap() && samples == case.steps + 1, "{}: Exudyn stopped after {samples} samples", case.name);
        let (cross, own, peer_own) = (worst(case, &fx.traces, &et, 1), worst(case, &fx.traces, &fx2.traces, 2), worst(case, &et, &et2, 2));
        let ex_hz: Vec<f64> = ex["eigen_hz"].as_array().unwrap().iter().map(|f| f.as_f64().unwrap()).collect();
        assert_eq!(ex_hz.len(), case.fixed_hz.len(), "{}: Exudyn has {:?} Hz, flexcut {:?} Hz", case.name, ex_hz, case.fixed_hz);
        let hz_diff = ex_hz.iter().zip(&case.fixed_hz).map(|(a, b)| (a - b).abs() / b).fold(0.0, f64::max);
        let fx_rate = case.steps as f64 / fx.seconds;
        let ex_rate = case.steps as f64 / ex["solve_seconds"].as_f64().unwrap();
        let ex_newton = ex["newton_iterations"].as_f64().unwrap() / case.steps as f64;
        table.push_str(&format!(
            "| {} | {} / {} | {} x {} s | {:.0} | {:.0} ({}) | {:.1}x | {:.2} / {:.2} | {} / {} | {:.2e} | {:.2e} | {:.2e} | {:.1}-{:.1} Hz, {:.1e} apart |\n",
            case.what,
            fx.coordinates,
            ex["coordinates"],
            case.steps,
            case.step,
            fx_rate,
            ex_rate,
            if ex["modified_newton"].as_bool().unwrap() { "modified Newton" } else { "full Newton" },
            fx_rate / ex_rate,
            fx.newton as f64 / case.steps as f64,
            ex_newton,
            fx.builds,
            ex["jacobians"],
            cross,
            own,
            peer_own,
            case.fixed_hz[0],
            case.fixed_hz[case.fixed_hz.len() - 1],
            hz_diff
        ));
        json.push(json!({"model": case.name, "steps": case.steps, "step": case.step, "flexcut_steps_per_second": fx_rate, "exudyn_steps_per_second": ex_rate,
            "flexcut_newton_per_step": fx.newton as f64 / case.steps as f64, "exudyn_newton_per_step": ex_newton, "flexcut_builds": fx.builds, "exudyn_jacobians": ex["jacobians"],
            "flexcut_vs_exudyn": cross, "flexcut_h_vs_h2": own, "exudyn_h_vs_h2": peer_own, "exudyn_fixed_interface_hz": ex_hz, "flexcut_fixed_interface_hz": case.fixed_hz, "frequencies_apart": hz_diff}));
        if !case.components.1.is_empty() && !notes.contains(&format!("- {}", case.components.1)) {
            notes.push(format!("- {}", case.components.1));
        }
        println!("{}: flexcut {fx_rate:.0} steps/s, Exudyn {ex_rate:.0} steps/s; traces {cross:.2e} apart (flexcut h/2: {own:.2e}, Exudyn h/2: {peer_own:.2e})", case.name);
    }
    println!("\n{table}");
    if std::env::args().any(|a| a == "--bench") && only.is_none() {
        let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all".into());
        let version = std::process::Command::new("python3").args(["-c", "import exudyn; print(exudyn.__version__)"]).output().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string()).unwrap_or_default();
        let body = format!(
            "Exudyn {version} (PyPI) and this build, one after the other in the same run, on the same meshes: the same free K and M, the same RBE2 node sets and the same number of fixed-interface modes (each code computes its own Craig–Bampton basis of them). Generalized-alpha, rho_inf = {RHO_INF}, the same step h; Exudyn with its defaults otherwise (modified Newton, relative tolerance 1e-8), flexcut with its own (Newton with Jacobian reuse, newton_tol 1e-8); both record the traced points at every step; setup excluded from both times; flexcut's time the median of three runs after one to warm up; RAYON_NUM_THREADS = {threads}. \"Traces\": the largest difference of the traced points' coordinates over the run, over that coordinate's range (components that move less than 1 um left out); \"Fixed-interface frequencies\": the range of flexcut's and the largest relative difference from Exudyn's, the check that both bodies are the same; \"h vs h/2\": each code against its own run at half the step, how far each is from its converged trace; Exudyn's figure is the faster of its modified and full Newton.\n\n{table}\n{}\n",
            notes.join("\n")
        );
        perf_doc::write_section("exudyn", "flexcut and Exudyn side by side (`RAYON_NUM_THREADS=1 cargo bench --bench exudyn`)", &body);
        let out = PathBuf::from(std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into())).join("exudyn.json");
        std::fs::write(&out, serde_json::to_string_pretty(&json).unwrap()).ok();
    }
}

struct Run {
    seconds: f64,
    coordinates: usize,
    newton: u64,
    builds: usize,
    /// trace name -> samples (t, x, y, z) at every step, t = 0 first
    traces: std::collections::BTreeMap<String, Vec<[f64; 4]>>,
}

fn run_flexcut(dir: &Path, case: &Case, h: f64) -> Run {
    let model = common::model_in(dir, &case.urdf).unwrap_or_else(|e| panic!("{e}"));
    let sys = System::new(&model);
    let mut integ = Integrator::new(&sys, model.solver.rho_inf);
    let mut phases = flexcut::timings::Phases::default();
    let (mut st, _) = flexcut::simulation::start(&sys, &mut integ.ws, false, true, &mut phases).unwrap();
    let mut rec = Recorder::new(&sys);
    rec.sample(&sys, &st, &mut integ.ws);
    let steps = (case.steps as f64 * case.step / h).round() as usize;
    let t = Instant::now();
    for _ in 0..steps {
        integ.step(&mut st, h, false).unwrap();
        rec.sample(&sys, &st, &mut integ.ws);
    }
    let seconds = t.elapsed().as_secs_f64();
    let mut traces = std::collections::BTreeMap::new();
    for name in &case.traces {
        let col = |c: &str| rec.names.iter().position(|n| n.starts_with(&format!("{name}.{c} "))).unwrap_or_else(|| panic!("no channel {name}.{c} in {:?}", rec.names));
        let (x, y, z) = (col("x"), col("y"), col("z"));
        let v = (0..rec.time.len()).map(|i| [rec.time[i], rec.data[x][i], rec.data[y][i], rec.data[z][i]]).collect();
        traces.insert(name.to_string(), v);
    }
    Run { seconds, coordinates: st.vel.len(), newton: integ.ws.stats.newton_iterations as u64, builds: integ.ws.stats.factorizations, traces }
}

/// The peer at step `h`, with modified Newton (its default) and with full Newton: the faster.
fn run_exudyn(dir: &Path, case: &Case, h: f64) -> Value {
    let a = run_exudyn_with(dir, case, h, true);
    let b = run_exudyn_with(dir, case, h, false);
    let t = |v: &Value| v["solve_seconds"].as_f64().unwrap();
    if t(&b) < t(&a) { b } else { a }
}

fn run_exudyn_with(dir: &Path, case: &Case, h: f64, modified_newton: bool) -> Value {
    let case_dir = dir.join(format!("{}_{}_{}_{}", case.name, case.mesh, h, modified_newton));
    std::fs::create_dir_all(&case_dir).unwrap();
    for f in ["K.mtx", "M.mtx", "nodes.txt"] {
        let f = format!("{}_{f}", case.mesh);
        std::fs::copy(dir.join(&f), case_dir.join(&f)).unwrap();
    }
    let mut peer = case.peer.clone();
    peer["steps"] = json!((case.steps as f64 * case.step / h).round() as usize);
    peer["step"] = json!(h);
    peer["rho_inf"] = json!(RHO_INF);
    peer["modified_newton"] = json!(modified_newton);
    std::fs::write(case_dir.join("case.json"), serde_json::to_string_pretty(&peer).unwrap()).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/exudyn/peer.py");
    let out = std::process::Command::new("python3").arg(&script).arg(&case_dir).output().expect("python3");
    if !out.status.success() {
        panic!("{} failed (needs `pip install exudyn==1.13.6 scipy`):\n{}\n{}", script.display(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    }
    serde_json::from_str(&std::fs::read_to_string(case_dir.join("exudyn.json")).unwrap()).unwrap()
}

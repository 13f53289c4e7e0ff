//! Multibody engine performance (issue 3): the cost of one implicit time step.
//!
//! - `one_flexible_body`: one Craig–Bampton body (steel beam 1 x 0.1 x 0.1 m, Hex8I, one
//!   interface node at x = 0 and 8 fixed-interface modes, so 8 elastic coordinates on top of
//!   the floating frame) on a revolute joint, swinging under gravity from horizontal.
//! - `modal_coordinates/n`: the same pendulum with a 3 m beam and n = 10 ... 500 modes
//!   (issue 19's targets: 100 modes at or below 200 us per step, 500 at or below 5 ms). Each
//!   row also gives the mean cost of one Newton iteration (the step's time without its matrix
//!   builds, per iteration) and of one build of the iteration matrix (tangents and dense LU,
//!   `Stats::matrix_seconds`), so a change shows where it acts.
//! - `stiffening/spinning_beam_n_modes/on|off`: the n-mode beam spun at 20 rad/s about its root,
//!   with and without stress stiffening (the cost of `kg_inertia` per step, same run).
//! - `machine_3_flexible_10_rigid`: a 13-body machine (below), from its static equilibrium,
//!   while the turret slews.
//!
//! Each iteration is one `Integrator::step` (HHT/generalized-alpha, rho_inf = 0.8, h = 1 ms,
//! Newton with Jacobian reuse), continuing the same motion. Run on one thread:
//! `RAYON_NUM_THREADS=1 cargo bench --bench engine`. Steps/s = 1 / (time per iteration);
//! the figures are printed and written to `$CARGO_TARGET_DIR/engine.json`; README.md quotes them.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "support/perf_doc.rs"]
mod perf_doc;

use criterion::{BenchmarkId, Criterion};
use flexcut_dynamics::{Integrator, State, System, initial, statics};
use flexcut_fe::mesh::ElementKind;

const H: f64 = 1e-3;

/// Writes a steel box-beam super-element (Hex8I) with the given interfaces and `modes`
/// fixed-interface modes (the integration tests' helper).
fn superelement(dir: &Path, name: &str, size: [f64; 3], cells: [usize; 3], interfaces: &[&str], modes: usize) -> PathBuf {
    common::superelement(dir, name, ElementKind::Hex8I, size, cells, interfaces, modes, false).1
}

fn pendulum_model(fxb: &Path, b: f64) -> String {
    format!(
        r#"<robot name="flexible_pendulum" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <joint name="pivot" type="revolute"><parent link="world"/><child link="beam"/><axis xyz="0 1 0"/></joint>
  <flexcut:flexible link="beam" file="{}" xyz="0 {} {}" damping="0.01"/>
  <flexcut:attach joint="pivot" child_interface="xmin"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="{H}" rho_inf="0.8" start="assembly"/>
</robot>"#,
        fxb.display(),
        -b / 2.0,
        -b / 2.0
    )
}

/// The pendulum's beam spinning about a vertical axis through its root at a constant 20 rad/s,
/// with its stress stiffening on or off.
fn spinning_model(fxb: &Path, b: f64, stiffening: bool) -> String {
    format!(
        r#"<robot name="spinning_beam" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="beam"/>
  <joint name="hub" type="continuous"><parent link="world"/><child link="beam"/><axis xyz="0 0 1"/></joint>
  <flexcut:flexible link="beam" file="{}" xyz="0 {} {}" damping="0.01" geometric_stiffening="{stiffening}"/>
  <flexcut:attach joint="hub" child_interface="xmin"/>
  <flexcut:driver joint="hub" type="constant_speed" speed="20"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="{H}" rho_inf="0.8" start="assembly"/>
</robot>"#,
        fxb.display(),
        -b / 2.0,
        -b / 2.0
    )
}

/// A 13-body machine: chassis on the ground; two tracks and a cab on 6-DOF bushings; two
/// stabiliser legs and a counterweight on sprung prismatic joints; a conveyor and a turret on
/// revolutes (the turret slews at 0.3 rad/s); three flexible boom sections (each 8 modes,
/// two interfaces) in a chain of revolutes held by rotational bushings; a rigid head on the
/// last section. Masses and stiffnesses are round numbers of roadheader size (assumptions for
/// a benchmark, not a validated machine).
fn machine_model(fxb: &Path, forces: bool) -> String {
    let rigid = |name: &str, m: f64, i: f64| format!(r#"<link name="{name}"><inertial><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial></link>"#);
    let links = [
        rigid("chassis", 20000.0, 3e4),
        rigid("track_l", 3000.0, 2000.0),
        rigid("track_r", 3000.0, 2000.0),
        rigid("cab", 800.0, 300.0),
        rigid("leg_l", 300.0, 30.0),
        rigid("leg_r", 300.0, 30.0),
        rigid("counterweight", 2000.0, 500.0),
        rigid("conveyor", 1500.0, 2000.0),
        rigid("turret", 3000.0, 900.0),
        rigid("head", 1200.0, 150.0),
    ]
    .join("\n  ");
    let b = 0.05;
    // the force-element variant: the chassis stands on two tracks of 8 rollers (flat ground,
    // 1 mm initial penetration) instead of being fixed, the luff of the first boom section is
    // held by a hydraulic cylinder (pressure states, valves closed) instead of a bushing, and
    // the counterweight by a locked cylinder instead of a spring
    let (ground_joint, luff1, counterweight, tracks) = if forces {
        let mut t = String::new();
        for (side, y) in [("l", 1.2), ("r", -1.2)] {
            let names: Vec<String> = (0..8).map(|i| format!("{side}{i}")).collect();
            for (i, n) in names.iter().enumerate() {
                t.push_str(&format!("<flexcut:marker name=\"{n}\" link=\"chassis\" xyz=\"{} {y} -0.6\"/>\n  ", -1.75 + 0.5 * i as f64));
            }
            t.push_str(&format!("<flexcut:track name=\"rollers_{side}\" rollers=\"{}\" radius=\"0.1\" kg=\"1e8\" ground_height=\"-0.699\"/>\n  ", names.join(" ")));
        }
        (
            r#"<joint name="ground" type="floating"><parent link="world"/><child link="chassis"/></joint>"#,
            r#"<flexcut:marker name="tu_cyl" link="turret" xyz="0.2 0 -0.3"/><flexcut:cylinder name="lift" marker1="tu_cyl" marker2="b1b" mode="hydraulic" bore="0.16" rod="0.09" stroke="1.0" extension="0.5" dead_volume1="1e-3" dead_volume2="1e-3" damping="2e4"/>"#,
            r#"<flexcut:cylinder name="counterweight" marker1="tu_cw" marker2="cw" mode="locked" bore="0.1" rod="0.05" stroke="0.4" extension="0.2" dead_volume1="5e-4" dead_volume2="5e-4" damping="1e4"/>"#,
            t,
        )
    } else {
        (
            r#"<joint name="ground" type="fixed"><parent link="world"/><child link="chassis"/></joint>"#,
            r#"<flexcut:bushing name="luff1" marker1="tu_l1" marker2="b1a" kry="2e7" cry="2e4"/>"#,
            r#"<flexcut:spring name="counterweight" marker1="tu_cw" marker2="cw" k="1e7" c="1e4"/>"#,
            String::new(),
        )
    };
    format!(
        r#"<robot name="machine" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  {links}
  <link name="boom1"/><link name="boom2"/><link name="boom3"/>
  {ground_joint}
  <joint name="track_l" type="floating"><parent link="chassis"/><child link="track_l"/><origin xyz="0 1.2 -0.5"/></joint>
  <joint name="track_r" type="floating"><parent link="chassis"/><child link="track_r"/><origin xyz="0 -1.2 -0.5"/></joint>
  <joint name="cab" type="floating"><parent link="chassis"/><child link="cab"/><origin xyz="-1 0.8 1"/></joint>
  <joint name="leg_l" type="prismatic"><parent link="chassis"/><child link="leg_l"/><origin xyz="-2 1 0"/><axis xyz="0 0 1"/></joint>
  <joint name="leg_r" type="prismatic"><parent link="chassis"/><child link="leg_r"/><origin xyz="-2 -1 0"/><axis xyz="0 0 1"/></joint>
  <joint name="conveyor" type="revolute"><parent link="chassis"/><child link="conveyor"/><origin xyz="-2.5 0 0.8"/><axis xyz="0 1 0"/></joint>
  <joint name="slew" type="revolute"><parent link="chassis"/><child link="turret"/><origin xyz="1 0 1"/><axis xyz="0 0 1"/></joint>
  <joint name="counterweight" type="prismatic"><parent link="turret"/><child link="counterweight"/><origin xyz="-0.8 0 0.2"/><axis xyz="1 0 0"/></joint>
  <joint name="luff1" type="revolute"><parent link="turret"/><child link="boom1"/><origin xyz="0.5 0 0.3"/><axis xyz="0 1 0"/></joint>
  <joint name="luff2" type="revolute"><parent link="boom1"/><child link="boom2"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="luff3" type="revolute"><parent link="boom2"/><child link="boom3"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="head" type="fixed"><parent link="boom3"/><child link="head"/><origin xyz="1 0 0"/></joint>
  <flexcut:flexible link="boom1" file="{f}" xyz="0 -{b} -{b}"/>
  <flexcut:flexible link="boom2" file="{f}" xyz="0 -{b} -{b}"/>
  <flexcut:flexible link="boom3" file="{f}" xyz="0 -{b} -{b}"/>
  <flexcut:attach joint="luff1" child_interface="xmin"/>
  <flexcut:attach joint="luff2" parent_interface="xmax" child_interface="xmin"/>
  <flexcut:attach joint="luff3" parent_interface="xmax" child_interface="xmin"/>
  <flexcut:attach joint="head" parent_interface="xmax"/>
  <flexcut:marker name="ch_tl" link="chassis" xyz="0 1.2 -0.5"/><flexcut:marker name="tl" link="track_l"/>
  <flexcut:marker name="ch_tr" link="chassis" xyz="0 -1.2 -0.5"/><flexcut:marker name="tr" link="track_r"/>
  <flexcut:marker name="ch_cab" link="chassis" xyz="-1 0.8 1"/><flexcut:marker name="cab" link="cab"/>
  <flexcut:marker name="ch_ll" link="chassis" xyz="-2 1 0.5"/><flexcut:marker name="ll" link="leg_l"/>
  <flexcut:marker name="ch_lr" link="chassis" xyz="-2 -1 0.5"/><flexcut:marker name="lr" link="leg_r"/>
  <flexcut:marker name="ch_cv" link="chassis" xyz="-2.5 0 0.8"/><flexcut:marker name="cv" link="conveyor"/>
  <flexcut:marker name="tu_cw" link="turret" xyz="-0.3 0 0.2"/><flexcut:marker name="cw" link="counterweight"/>
  <flexcut:marker name="tu_l1" link="turret" xyz="0.5 0 0.3"/><flexcut:marker name="b1a" link="boom1" interface="xmin"/>
  <flexcut:marker name="b1b" link="boom1" interface="xmax"/><flexcut:marker name="b2a" link="boom2" interface="xmin"/>
  <flexcut:marker name="b2b" link="boom2" interface="xmax"/><flexcut:marker name="b3a" link="boom3" interface="xmin"/>
  <flexcut:bushing name="track_l" marker1="ch_tl" marker2="tl" kx="1e8" ky="1e8" kz="1e8" krx="1e8" kry="1e8" krz="1e8" cx="1e5" cy="1e5" cz="1e5" crx="1e5" cry="1e5" crz="1e5"/>
  <flexcut:bushing name="track_r" marker1="ch_tr" marker2="tr" kx="1e8" ky="1e8" kz="1e8" krx="1e8" kry="1e8" krz="1e8" cx="1e5" cy="1e5" cz="1e5" crx="1e5" cry="1e5" crz="1e5"/>
  <flexcut:bushing name="cab" marker1="ch_cab" marker2="cab" kx="1e6" ky="1e6" kz="1e6" krx="1e6" kry="1e6" krz="1e6" cx="1e4" cy="1e4" cz="1e4" crx="1e4" cry="1e4" crz="1e4"/>
  <flexcut:spring name="leg_l" marker1="ch_ll" marker2="ll" k="1e7" c="1e4"/>
  <flexcut:spring name="leg_r" marker1="ch_lr" marker2="lr" k="1e7" c="1e4"/>
  <flexcut:bushing name="conveyor" marker1="ch_cv" marker2="cv" kry="1e7" cry="1e4"/>
  {counterweight}
  {luff1}
  {tracks}
  <flexcut:bushing name="luff2" marker1="b1b" marker2="b2a" kry="2e7" cry="2e4"/>
  <flexcut:bushing name="luff3" marker1="b2b" marker2="b3a" kry="2e7" cry="2e4"/>
  <flexcut:driver joint="slew" type="ramp" speed="0.3" ramp_time="0.5"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="{H}" rho_inf="0.8" start="equilibrium"/>
</robot>"#,
        f = fxb.display()
    )
}

/// A surface-miner drum (assumed: 1.2 m diameter, 3 m wide, 60 lines 50 mm apart x 2 starts =
/// 120 picks, 30 r/min, Shao's model; study 001's test domain: immersion 250 mm, tractor
/// 12 mm/s) cutting the floor layer ahead of it, 20 mm into it at the start.
fn drum_model() -> String {
    format!(
        r#"<robot name="drum120" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="frame"><inertial><mass value="5000"/><inertia ixx="100" iyy="100" izz="100" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="drum"><inertial><mass value="2000"/><inertia ixx="300" iyy="300" izz="300" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="advance" type="prismatic"><parent link="world"/><child link="frame"/><origin xyz="0 0 0.35"/><axis xyz="1 0 0"/></joint>
  <joint name="spin" type="continuous"><parent link="frame"/><child link="drum"/><origin xyz="0 -1.5 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <flexcut:driver joint="advance" type="constant_speed" speed="0.012"/>
  <flexcut:driver joint="spin" type="constant_speed" speed="{w}"/>
  <flexcut:marker name="drum" link="drum"/>
  <flexcut:marker name="front" link="world" xyz="0.58 0 0" rpy="0 0 3.141592653589793"/>
  <flexcut:cutting_head name="cut" marker="drum" rock="front" model="shao" lines="60" starts="2" lead="12"
      radius="0.6" spacing="0.05" rock_origin="-1.6 -0.25" rock_size="3.2 0.25"/>
  <flexcut:gravity xyz="0 0 0"/>
  <flexcut:solver step="1e-3" start="assembly"/>
</robot>"#,
        w = 30.0 * 2.0 * std::f64::consts::PI / 60.0
    )
}

fn load(dir: &Path, name: &str, text: &str) -> flexcut_model::Model {
    let _ = name;
    common::model_in(dir, text).unwrap_or_else(|e| panic!("{e}"))
}

struct Figure {
    case: String,
    coordinates: usize,
    bodies: usize,
    /// mean over every measured step, Jacobian rebuilds included [s]
    seconds_per_step: f64,
    steps: u64,
    newton_per_step: f64,
    /// mean time of one Newton iteration, the matrix builds left out [s]
    iteration_seconds: f64,
    /// mean time of one build and factorisation of the iteration matrix [s]
    build_seconds: f64,
    factorisations: usize,
    /// memory held by element histories (carved rock) at the end [bytes]
    history_bytes: usize,
}

/// Runs `f` on an integrator at `model`'s start (its static equilibrium when `equilibrium`),
/// with consistent velocities and accelerations.
fn from_start<R>(model: &flexcut_model::Model, equilibrium: bool, f: impl FnOnce(&mut Integrator<'_, '_>, &mut State) -> R) -> R {
    let sys = System::new(model);
    let mut integ = Integrator::new(&sys, model.solver.rho_inf);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut integ.ws).unwrap();
    if equilibrium {
        statics::equilibrium(&sys, &mut st, &mut integ.ws).unwrap();
    }
    initial::velocities(&sys, &mut st, &mut integ.ws).unwrap();
    initial::accelerations(&sys, &mut st, &mut integ.ws).unwrap();
    f(&mut integ, &mut st)
}

/// The figures of `count` steps that took `total`; every step of `integ` must have been
/// timed, so its statistics and `total` cover the same steps.
fn figure(model: &flexcut_model::Model, integ: &Integrator<'_, '_>, st: &State, total: Duration, count: u64) -> Figure {
    let s = &integ.ws.stats;
    let iterations = s.newton_iterations.max(1) as f64;
    Figure {
        iteration_seconds: (total.as_secs_f64() - s.matrix_seconds).max(0.0) / iterations,
        build_seconds: s.matrix_seconds / s.factorizations.max(1) as f64,
        case: String::new(),
        coordinates: st.vel.len(),
        bodies: model.bodies.len(),
        seconds_per_step: total.as_secs_f64() / count.max(1) as f64,
        steps: count,
        newton_per_step: s.newton_iterations as f64 / count.max(1) as f64,
        factorisations: s.factorizations,
        history_bytes: integ.ws.work.histories.iter().flatten().map(|h| h.memory_bytes()).sum(),
    }
}

/// Benchmarks steps of `model` from its start state for about `seconds` of wall time; returns
/// the mean over all measured steps.
fn bench_steps(c: &mut Criterion, group: &str, id: BenchmarkId, model: &flexcut_model::Model, equilibrium: bool, seconds: u64) -> Figure {
    from_start(model, equilibrium, |integ, st| {
        let mut total = Duration::ZERO;
        let mut count = 0u64;
        let mut g = c.benchmark_group(group);
        // long enough to span several Jacobian rebuilds, which dominate at many modes
        g.measurement_time(Duration::from_secs(seconds));
        g.bench_function(id, |bch| {
            bch.iter_custom(|iters| {
                let t = Instant::now();
                for _ in 0..iters {
                    integ.step(st, H, false).unwrap();
                }
                let e = t.elapsed();
                total += e;
                count += iters;
                e
            })
        });
        g.finish();
        figure(model, integ, st, total, count)
    })
}

/// The first `steps` steps of `model` from its start, timed: for the cutting cases, whose cost
/// per step grows as the cut goes on (a time-bounded measurement would let a faster build
/// run further into the rock and report a dearer mean: the drum's mean over its first 10 000
/// steps was a sixth of that over 50 000 to 60 000).
fn window_steps(model: &flexcut_model::Model, steps: u64) -> Figure {
    from_start(model, false, |integ, st| {
        let t = Instant::now();
        for _ in 0..steps {
            integ.step(st, H, false).unwrap();
        }
        figure(model, integ, st, t.elapsed(), steps)
    })
}

/// Steps of a cutting case's fixed window: 30 s of simulated time at h = 1 ms.
const CUT_WINDOW: u64 = 30_000;

fn main() {
    let mut c = Criterion::default().configure_from_args().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3)).sample_size(20);
    let dir = tempfile::tempdir().unwrap();
    let mut figs = Vec::new();

    let fxb = superelement(dir.path(), "beam8", [1.0, 0.1, 0.1], [10, 1, 1], &["xmin:rbe2"], 8);
    let m = load(dir.path(), "one", &pendulum_model(&fxb, 0.1));
    let f = bench_steps(&mut c, "engine", BenchmarkId::new("one_flexible_body_8_modes", 8), &m, false, 3);
    figs.push(Figure { case: "one flexible body, 8 modes, revolute".into(), ..f });

    for &n in &[10usize, 20, 50, 100, 200, 500] {
        let fxb = superelement(dir.path(), &format!("beam{n}"), [3.0, 0.3, 0.3], [40, 3, 3], &["xmin:rbe2"], n);
        let m = load(dir.path(), &format!("n{n}"), &pendulum_model(&fxb, 0.3));
        let f = bench_steps(
            &mut c,
            "modal_coordinates",
            BenchmarkId::from_parameter(n),
            &m,
            false,
            if n >= 500 {
                60
            } else if n >= 200 {
                15
            } else {
                3
            },
        );
        figs.push(Figure { case: format!("one flexible body, {n} modes"), ..f });
    }

    // stress stiffening (issue 22): a beam spinning about its root at 20 rad/s, the same
    // super-element (it holds kg_inertia) with geometric_stiffening on and off
    for &n in &[8usize, 50] {
        let (_, fxb) = common::superelement_with(dir.path(), &format!("spin{n}"), ElementKind::Hex8I, [3.0, 0.3, 0.3], [40, 3, 3], &["xmin:rbe2"], n, false, true);
        for on in [false, true] {
            let m = load(dir.path(), "spin", &spinning_model(&fxb, 0.3, on));
            let label = if on { "on" } else { "off" };
            let f = bench_steps(&mut c, "stiffening", BenchmarkId::new(format!("spinning_beam_{n}_modes"), label), &m, false, 3);
            figs.push(Figure { case: format!("spinning beam, {n} modes, geometric stiffening {label}"), ..f });
        }
    }

    let fxb = superelement(dir.path(), "boom", [1.0, 0.1, 0.1], [10, 1, 1], &["xmin:rbe2", "xmax:rbe2"], 8);
    let m = load(dir.path(), "machine", &machine_model(&fxb, false));
    let f = bench_steps(&mut c, "engine", BenchmarkId::new("machine_3_flexible_10_rigid", 13), &m, true, 3);
    figs.push(Figure { case: "machine: 3 flexible (8 modes each) + 10 rigid".into(), ..f });
    let m = load(dir.path(), "machine_forces", &machine_model(&fxb, true));
    let f = bench_steps(&mut c, "engine", BenchmarkId::new("machine_2_cylinders_16_rollers", 13), &m, true, 3);
    figs.push(Figure { case: "same machine on 2 tracks (16 rollers) with 2 hydraulic cylinders".into(), ..f });

    // a filtered run (`cargo bench --bench engine -- modal_coordinates/100`) skips the cutting
    // windows unless the filter names them: they are not criterion benchmarks and would run anyway
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let cutting = filter.as_deref().is_none_or(|f| "cutting".contains(f) || f.contains("cutting"));
    // cutting heads: study 000's bench head (41 picks, pick-force formula) swinging into a side
    // wall, and a surface-miner drum (120 picks, Shao) cutting a 250 mm floor layer
    // study 000's bench head embedded 0.3 m and 20 mm into the side wall it swings into
    if cutting {
        let m = load(dir.path(), "head41", &common::bench_head_text(0.3, -0.02, ""));
        let f = window_steps(&m, CUT_WINDOW);
        figs.push(Figure { case: format!("cutting head, 41 picks (study 000 bench head) swinging into rock, first {} s", CUT_WINDOW / 1000), ..f });
        let m = load(dir.path(), "drum120", &drum_model());
        let f = window_steps(&m, CUT_WINDOW);
        figs.push(Figure { case: format!("surface-miner drum, 120 picks, cutting a floor layer, first {} s", CUT_WINDOW / 1000), ..f });
    }

    let mut table = String::from(
        "| case | bodies | velocity coordinates | mean time per step | steps/s | Newton iterations/step | per iteration | per matrix build | steps measured | factorisations | history memory |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    for f in &figs {
        table.push_str(&format!(
            "| {} | {} | {} | {:.1} us | {:.0} | {:.2} | {:.1} us | {:.1} us | {} | {} | {:.2} MB |\n",
            f.case,
            f.bodies,
            f.coordinates,
            f.seconds_per_step * 1e6,
            1.0 / f.seconds_per_step,
            f.newton_per_step,
            f.iteration_seconds * 1e6,
            f.build_seconds * 1e6,
            f.steps,
            f.factorisations,
            f.history_bytes as f64 / 1e6
        ));
        json.push(serde_json::json!({"case": f.case, "bodies": f.bodies, "coordinates": f.coordinates, "seconds_per_step": f.seconds_per_step, "steps_per_second": 1.0 / f.seconds_per_step, "newton_iterations_per_step": f.newton_per_step, "seconds_per_iteration": f.iteration_seconds, "seconds_per_matrix_build": f.build_seconds, "steps": f.steps, "factorisations": f.factorisations, "history_bytes": f.history_bytes}));
    }
    println!("\n{table}");
    // `cargo bench` passes --bench; a `cargo test --benches` run only checks that it runs
    if std::env::args().any(|a| a == "--bench") && filter.is_none() {
        let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all".into());
        let body = format!(
            "Generalized-alpha, rho_inf = 0.8, h = 1 ms, Newton with Jacobian reuse; RAYON_NUM_THREADS = {threads}. Each case continues one motion for the whole measurement (the cutting cases: exactly their first 30 s, since their cost grows as the cut goes on); the mean includes the rebuilds of the iteration matrix (analytic tangents of the bodies' own terms, finite differences of what reaches them through markers, and a dense LU) whenever Newton slows down; \"per iteration\" is the step time without the rebuilds, per Newton iteration.\n\n{table}"
        );
        perf_doc::write_section("engine", "Multibody engine: time steps (`RAYON_NUM_THREADS=1 cargo bench --bench engine`)", &body);
    }
    let out = PathBuf::from(std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into())).join("engine.json");
    let tmp = out.with_extension("json.tmp");
    if std::fs::write(&tmp, serde_json::to_string_pretty(&json).unwrap()).is_ok() {
        std::fs::rename(&tmp, &out).ok();
    }
    c.final_summary();
}

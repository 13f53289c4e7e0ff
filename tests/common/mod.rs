//! Shared helpers of the integration tests: analytic references and small pipelines.
#![allow(dead_code)]

use flexcut_fe::mesh::Mesh;
use flexcut_fe::{AssemblyOptions, DofSystem, assemble};
use flexcut_reduce::eigen::{EigenOptions, Want};

#[path = "../../crates/flexcut-reduce/tests/common/mod.rs"]
mod fe;
#[allow(unused_imports)]
pub use fe::*;

/// Reduces a steel box mesh (`generate::box_mesh`) with the given interfaces (e.g.
/// "xmin:rbe2") and `modes` fixed-interface modes, orthonormalised, and writes `dir/name.fxb`.
#[allow(clippy::too_many_arguments)]
pub fn superelement(dir: &std::path::Path, name: &str, kind: flexcut_fe::mesh::ElementKind, size: [f64; 3], cells: [usize; 3], interfaces: &[&str], modes: usize, stress_modes: bool) -> (Mesh, std::path::PathBuf) {
    superelement_with(dir, name, kind, size, cells, interfaces, modes, stress_modes, false)
}

/// As `superelement`, with the geometric stiffness of the inertia loads stored when
/// `geometric` (every interface a support).
#[allow(clippy::too_many_arguments)]
pub fn superelement_with(dir: &std::path::Path, name: &str, kind: flexcut_fe::mesh::ElementKind, size: [f64; 3], cells: [usize; 3], interfaces: &[&str], modes: usize, stress_modes: bool, geometric: bool) -> (Mesh, std::path::PathBuf) {
    superelement_at(dir, name, kind, size, cells, [0.0; 3], interfaces, modes, stress_modes, geometric)
}

/// As `superelement_with`, the box's first corner at `origin` [m] (the super-element's frame
/// stays at the mesh's origin).
#[allow(clippy::too_many_arguments)]
pub fn superelement_at(
    dir: &std::path::Path,
    name: &str,
    kind: flexcut_fe::mesh::ElementKind,
    size: [f64; 3],
    cells: [usize; 3],
    origin: [f64; 3],
    interfaces: &[&str],
    modes: usize,
    stress_modes: bool,
    geometric: bool,
) -> (Mesh, std::path::PathBuf) {
    use flexcut_fe::dofs::{InterfaceSpec, resolve_interfaces};
    use flexcut_reduce::cb::{self, CbOptions, Damping};
    use flexcut_reduce::superelement::SourceInfo;
    let mut mesh = flexcut_fe::generate::box_mesh(kind, size, cells, origin, flexcut_fe::mesh::Material::new("steel", 210e9, 0.3, 7850.0));
    let specs: Vec<InterfaceSpec> = interfaces.iter().map(|s| InterfaceSpec::parse(s).unwrap()).collect();
    let itfs = resolve_interfaces(&mut mesh, &specs, 1.0).unwrap();
    let dofs = DofSystem::new(&mesh, itfs, &[]).unwrap();
    let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
    let opts = CbOptions {
        modes: Want::Lowest(modes),
        orthonormalize: true,
        damping: Damping::Uniform(0.0),
        eigen: EigenOptions::default(),
        stress_modes,
        lumped_mass: false,
        source: SourceInfo { path: "generated".into(), hash: mesh.hash.clone(), kind: "generated".into() },
        geometric_stiffness: geometric,
        geometric_support: vec![],
    };
    let red = cb::reduce(&mesh, &dofs, &a.k, &a.m, &opts, &flexcut_reduce::NoProgress).unwrap();
    let p = dir.join(format!("{name}.fxb"));
    red.superelement.write(&p).unwrap();
    (mesh, p)
}

/// Reduces a box mesh with interfaces at x = 0 and x = L (rigid couplings), stress modes
/// included, and writes the super-element file.
pub fn beam_superelement(dir: &std::path::Path, name: &str, kind: flexcut_fe::mesh::ElementKind, size: [f64; 3], cells: [usize; 3], modes: usize) -> (Mesh, std::path::PathBuf) {
    superelement(dir, name, kind, size, cells, &["xmin:rbe2", "xmax:rbe2"], modes, true)
}

/// Writes `text` as `dir/m.urdf` and loads it with every shipped element type.
pub fn model_in(dir: &std::path::Path, text: &str) -> Result<flexcut_model::Model, String> {
    let p = dir.join("m.urdf");
    std::fs::write(&p, text).unwrap();
    flexcut::load_model(&p).map_err(|e| e.to_string())
}

/// A model from text in a fresh temporary directory (kept alive by the returned guard).
pub fn model(text: &str) -> (tempfile::TempDir, flexcut_model::Model) {
    let dir = tempfile::tempdir().unwrap();
    let m = model_in(dir.path(), text).unwrap_or_else(|e| panic!("{e}"));
    (dir, m)
}

/// The static equilibrium of a model from its assembled start, sampled once with the element
/// channels as the static solution sees them; also returns the state.
pub fn equilibrium_sample(m: &flexcut_model::Model) -> (flexcut_dynamics::Recorder, flexcut_dynamics::State) {
    use flexcut_dynamics::{Recorder, State, System, Workspace, initial, statics};
    let sys = System::new(m);
    let mut ws = Workspace::new(&sys);
    let mut st = State::initial(&sys);
    initial::assemble(&sys, &mut st, &mut ws).unwrap();
    statics::equilibrium(&sys, &mut st, &mut ws).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::new(&sys);
    rec.statics = true;
    rec.sample(&sys, &st, &mut ws);
    (rec, st)
}

/// A time simulation from the assembled start (and the static equilibrium when asked), with
/// consistent velocities and accelerations, sampled every step or at `output` intervals [s].
pub fn simulate(m: &flexcut_model::Model, t_end: f64, h: f64, output: Option<f64>, equilibrium: bool) -> (flexcut_dynamics::Recorder, flexcut_dynamics::Stats) {
    flexcut_dynamics::simulate(m, t_end, h, output, equilibrium).unwrap_or_else(|e| panic!("{e}"))
}

/// A recorded channel by its full name, e.g. "cyl.force [N]".
pub fn channel<'a>(rec: &'a flexcut_dynamics::Recorder, name: &str) -> &'a [f64] {
    rec.channel(name).unwrap_or_else(|| panic!("no channel {name}: {:?}", rec.names))
}

#[path = "../../crates/flexcut-cutting/tests/common/heads.rs"]
mod heads;
#[allow(unused_imports)]
pub use heads::*;

/// The package root (where README.md and models/ are).
pub fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn flexcut_ok(args: &[&str]) -> (String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "flexcut {args:?} failed:\n{stderr}");
    (stdout, stderr)
}

/// The demo-boom job, word for word from docs/getting-started.md (linked from the README), with
/// the output paths moved into a temporary directory (the model file is copied next to the
/// super-element it references).
pub fn readme_job(dir: &std::path::Path) -> std::path::PathBuf {
    let readme = std::fs::read_to_string(root().join("docs/getting-started.md")).unwrap();
    let quick = readme.split("## A smaller machine: the demo boom").nth(1).unwrap().split("```sh").nth(1).unwrap().split("```").next().unwrap().replace("\\\n", " ");
    let reduce = quick.lines().find(|l| l.contains("flexcut reduce")).expect("docs/getting-started.md has the reduce command");
    let simulate = quick.lines().find(|l| l.contains("flexcut simulate")).expect("docs/getting-started.md has the simulate command");
    assert!(reduce.contains("-o models/demo_boom/arm.fxb") && simulate.contains("models/demo_boom/boom.urdf"), "{quick}");
    let fxb = dir.join("arm.fxb");
    let model = dir.join("boom.urdf");
    std::fs::copy(root().join("models/demo_boom/boom.urdf"), &model).unwrap();
    let mut args: Vec<String> = reduce.split_whitespace().skip_while(|w| *w != "reduce").map(|s| s.to_string()).collect();
    for a in args.iter_mut() {
        if a == "models/demo_boom/arm.fxb" {
            *a = fxb.display().to_string();
        } else if a.starts_with("meshes/") {
            *a = root().join(&*a).display().to_string();
        }
    }
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    flexcut_ok(&a);
    model
}

//! FE core performance (issues 2 and 21): assembly throughput and the time for the lowest modes
//! of Tet10 meshes from 100k to 1M DOFs (a slender unstructured bar made by Gmsh, a stocky bar,
//! plates, the gyration platform), with peak memory, the ordering chosen and its factor, and
//! CalculiX 2.20 `*FREQUENCY` on the same decks in the same run (when `ccx` is installed),
//! reporting the ratio; then `flexcut reduce` of the platform and the 1M-DOF plate.
//!
//! `cargo bench --bench fe_eigen` runs everything (about 25 minutes, most of it CalculiX on the
//! 1M mesh); `-- --quick` skips the 1M-DOF cases, `-- --no-ccx` skips CalculiX. The slender bar
//! needs Gmsh's Python module (`pip install gmsh`); without it that row says so. The table is
//! printed and written to `$CARGO_TARGET_DIR/fe_eigen.json` and to the `fe_eigen` section of
//! docs/performance.md (with the date, the machine and which cases this run included).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use criterion::{BenchmarkId, Criterion, Throughput};

#[path = "support/perf_doc.rs"]
mod perf_doc;
use flexcut_fe::generate;
use flexcut_fe::mesh::{ElementKind, FixedDof, Material, Mesh};
use flexcut_fe::{AssemblyOptions, DofSystem, ReadOptions, assemble, read_mesh};

/// Where a case's mesh comes from.
enum Source {
    /// a structured Tet10 box (`generate::box_mesh`): size [m], cells
    Box([f64; 3], [usize; 3]),
    /// a Gmsh mesh made by `benches/support/<script>` with the element size [m]
    Script(&'static str, f64),
    /// a Gmsh mesh of the repository
    File(&'static str),
}

/// Mounting pads written as node sets `pad1`, `pad2`, ... into a box case's deck: the nodes of
/// its top face (z = lz) within `PAD_RADIUS` of each centre (x, y) [m]; the reduction's
/// interfaces (faces that share an edge cannot both be rigid couplings).
const PLATE_PADS: &[[f64; 2]] = &[[0.25, 0.25], [1.75, 0.25], [0.25, 1.35], [1.75, 1.35]];

/// Radius of a mounting pad [m]: a bolted flange's contact patch, assumed.
const PAD_RADIUS: f64 = 0.08;

struct Case {
    name: &'static str,
    source: Source,
    /// node set clamped in both codes (None: free-free)
    fix: Option<&'static str>,
    modes: usize,
    big: bool,
    /// pad centres to write as node sets (`PLATE_PADS`), none for most cases
    pads: &'static [[f64; 2]],
}

const CASES: &[Case] = &[
    // slender (boom-like), unstructured: the geometric ordering's weak shape (issue 21)
    Case { name: "slender bar 1 x 0.1 x 0.1 m, Gmsh, clamped", source: Source::Script("slender_bar.py", 0.01), fix: Some("root"), modes: 30, big: false, pads: &[] },
    // a stocky bar: separators are cross-sections
    Case { name: "bar 2 x 0.3 x 0.3 m", source: Source::Box([2.0, 0.3, 0.3], [55, 8, 8]), fix: None, modes: 30, big: false, pads: &[] },
    // plates (platform-like), 100k and 1M DOFs
    Case { name: "plate 0.64 x 0.5 x 0.06 m", source: Source::Box([0.64, 0.5, 0.06], [45, 36, 2]), fix: None, modes: 30, big: false, pads: &[] },
    // the EBZ75 gyration platform (ribs, ears, bolt holes)
    Case { name: "gyration platform, Gmsh", source: Source::File("meshes/gyration_platform/platform.msh"), fix: None, modes: 60, big: false, pads: &[] },
    Case { name: "plate 2.0 x 1.6 x 0.06 m", source: Source::Box([2.0, 1.6, 0.06], [145, 116, 2]), fix: None, modes: 30, big: true, pads: PLATE_PADS },
];

/// `flexcut reduce` jobs timed after the modes (no CalculiX counterpart is run).
struct ReduceCase {
    name: &'static str,
    /// index into CASES of the mesh
    mesh: usize,
    interfaces: &'static [&'static str],
    modes: usize,
}

const REDUCE: &[ReduceCase] = &[
    // the interfaces of models/ebz75 (meshes/gyration_platform/README.md)
    ReduceCase {
        name: "gyration platform, 5 interfaces",
        mesh: 3,
        interfaces: &["bearing:rbe2@0,0,0", "arm_pivot:rbe2@0.60,0,0.388107", "lift:rbe2@0.40,0,0.158107", "swing_l:rbe2@-0.556953,0.321557,0.019054", "swing_r:rbe2@-0.556953,-0.321557,0.019054"],
        modes: 30,
    },
    ReduceCase { name: "plate 2.0 x 1.6 x 0.06 m, 4 mounting pads", mesh: 4, interfaces: &["pad1:rbe2", "pad2:rbe2", "pad3:rbe2", "pad4:rbe2"], modes: 30 },
];

/// The mesh of a case (None when its generator is not available, e.g. no Gmsh).
fn case_mesh(case: &Case, work: &Path) -> Option<Mesh> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |p: &Path| read_mesh(p, &ReadOptions { default_material: Some(steel()), ..Default::default() }).ok();
    match case.source {
        Source::Box(size, cells) => {
            let mut mesh = generate::box_mesh(ElementKind::Tet10, size, cells, [0.0; 3], steel());
            for (i, c) in case.pads.iter().enumerate() {
                let on = |x: &[f64; 3]| (x[2] - size[2]).abs() < 1e-9 && (x[0] - c[0]).hypot(x[1] - c[1]) <= PAD_RADIUS;
                let nodes: Vec<usize> = (0..mesh.n_nodes()).filter(|&n| on(&mesh.coords[n])).collect();
                mesh.node_sets.insert(format!("pad{}", i + 1), nodes);
            }
            Some(mesh)
        }
        Source::Script(script, size) => {
            let out = work.join("script.msh");
            let ok = Command::new("python3").arg(root.join("benches/support").join(script)).arg(size.to_string()).arg(&out).status().map(|s| s.success()).unwrap_or(false);
            if ok { read(&out) } else { None }
        }
        Source::File(rel) => read(&root.join(rel)),
    }
}

fn steel() -> Material {
    Material::new("steel", 210e9, 0.3, 7850.0)
}

/// Runs a command, returns (wall seconds, peak RSS in MB, stdout, success, the last line of
/// stderr).
fn measured(mut cmd: Command) -> (f64, f64, String, bool, String) {
    let t = Instant::now();
    let child = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("spawn");
    let pid = child.id() as i32;
    let (mut stdout, mut stderr) = (child.stdout.expect("stdout"), child.stderr.expect("stderr"));
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).ok();
        s
    });
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut s).ok();
        s.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").to_string()
    });
    let mut status = 0;
    // SAFETY: plain wait4 on our own child
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    let wall = t.elapsed().as_secs_f64();
    let out = reader.join().unwrap();
    let last_err = err_reader.join().unwrap();
    (wall, ru.ru_maxrss as f64 / 1024.0, out, status == 0, last_err)
}

fn ccx_frequencies(dat: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dat).unwrap_or_default();
    let mut out = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        if line.contains("E I G E N V A L U E   O U T P U T") {
            inside = true;
            continue;
        }
        if inside {
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.len() == 5 && f[0].parse::<usize>().is_ok() {
                out.push(f[3].parse::<f64>().unwrap());
            } else if !out.is_empty() && f.is_empty() {
                break;
            }
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let no_ccx = args.iter().any(|a| a == "--no-ccx");
    let work = tempfile::tempdir().unwrap();

    // criterion: assembly throughput (elements/s) on the 100k plate and Gmsh reading
    let mut c = Criterion::default().sample_size(10).configure_from_args();
    {
        let mesh = case_mesh(&CASES[2], work.path()).expect("plate");
        let dofs = DofSystem::new(&mesh, vec![], &[]).unwrap();
        let mut g = c.benchmark_group("assembly");
        g.throughput(Throughput::Elements(mesh.elements.len() as u64));
        g.bench_with_input(BenchmarkId::new("tet10", format!("{} DOF", dofs.n_indep)), &(), |b, _| b.iter(|| assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap()));
        g.finish();
        let arm = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/demo_arm/arm.msh");
        let mut g = c.benchmark_group("read");
        g.throughput(Throughput::Bytes(std::fs::metadata(&arm).unwrap().len()));
        g.bench_function("gmsh ascii demo arm", |b| b.iter(|| read_mesh(&arm, &ReadOptions::default()).unwrap()));
        g.finish();
    }
    c.final_summary();

    // scale runs: whole `flexcut modes` processes, free-free, lowest 30 modes
    let exe = env!("CARGO_BIN_EXE_flexcut");
    let have_ccx = !no_ccx && Command::new("ccx").arg("-v").output().is_ok();
    let mut rows = Vec::new();
    let mut meshes: Vec<Option<PathBuf>> = vec![None; CASES.len()];
    for (ci, case) in CASES.iter().enumerate().filter(|(_, c)| !quick || !c.big) {
        let Some(mesh) = case_mesh(case, work.path()) else {
            eprintln!("{}: mesh not available (Gmsh's Python module missing?), case skipped", case.name);
            rows.push(serde_json::json!({ "case": case.name, "skipped": "mesh generator not available" }));
            continue;
        };
        let n_dof = 3 * mesh.n_nodes();
        let deck: PathBuf = work.path().join(format!("m{ci}.inp"));
        let fix = case.fix.map(|set| format!("*BOUNDARY\n{set}, 1, 3\n")).unwrap_or_default();
        generate::write_inp(&mesh, &deck, &format!("{fix}*STEP\n*FREQUENCY\n{}\n*END STEP\n", case.modes)).unwrap();
        meshes[ci] = Some(deck.clone());
        // assembly throughput of this mesh (median of 3)
        let dofs = DofSystem::new(&mesh, vec![], &Vec::<FixedDof>::new()).unwrap();
        let mut ts: Vec<f64> = (0..3)
            .map(|_| {
                let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
                a.stats.symbolic_seconds + a.stats.numeric_seconds
            })
            .collect();
        ts.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let elem_per_s = mesh.elements.len() as f64 / ts[1];
        drop(dofs);
        let mut cmd = Command::new(exe);
        cmd.args(["modes", deck.to_str().unwrap(), "--modes", &case.modes.to_string(), "--json"]);
        let (wall, rss, out, ok, err) = measured(cmd);
        assert!(ok, "flexcut failed on {}: {err}", case.name);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let f: Vec<f64> = v["frequencies_hz"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let factor = v["stats"]["factor_nnz"].as_u64().unwrap_or(0);
        let gflop = v["stats"]["factor_flops"].as_f64().unwrap_or(f64::NAN) * 1e-9;
        let ordering = v["stats"]["ordering"]["chosen"].as_str().unwrap_or("?").to_string();
        let predicted: Vec<String> = v["stats"]["ordering"]["candidates"].as_array().map(|a| a.iter().map(|c| format!("{} {:.0}", c["name"].as_str().unwrap_or("?"), c["flops"].as_f64().unwrap_or(f64::NAN) * 1e-9)).collect()).unwrap_or_default();
        // rigid-body modes are round-off in both codes: compared from the first elastic one
        let first_elastic = if case.fix.is_some() { 0 } else { 6 };
        let (mut cw, mut cr, mut agree) = (f64::NAN, f64::NAN, f64::NAN);
        if have_ccx {
            let mut cmd = Command::new("ccx");
            let job = format!("m{ci}");
            cmd.arg(&job).current_dir(work.path()).env("OMP_NUM_THREADS", "2");
            let (w, r, _, ok, _) = measured(cmd);
            if ok {
                cw = w;
                cr = r;
                let fc = ccx_frequencies(&work.path().join(format!("{job}.dat")));
                agree = f.iter().zip(&fc).skip(first_elastic).map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
            }
        }
        let row = serde_json::json!({
            "case": case.name, "elements": mesh.elements.len(), "dofs": n_dof, "modes": case.modes,
            "assembly_elements_per_s": elem_per_s, "flexcut_s": wall, "flexcut_peak_mb": rss,
            "factor_entries": factor, "factor_gflop": gflop, "ordering": ordering, "predicted_gflop": predicted.join(", "),
            "ccx_s": cw, "ccx_peak_mb": cr, "ratio_ccx_over_flexcut": cw / wall,
            "max_rel_diff_elastic": agree, "first_elastic_hz": f.get(first_elastic),
        });
        eprintln!("{row}");
        rows.push(row);
    }
    // reductions (no CalculiX counterpart)
    let mut reduce_rows = Vec::new();
    for rc in REDUCE {
        let Some(deck) = &meshes[rc.mesh] else { continue };
        let mut cmd = Command::new(exe);
        cmd.args(["reduce", deck.to_str().unwrap(), "--modes", &rc.modes.to_string(), "--json", "-o"]).arg(work.path().join("r.fxb"));
        for i in rc.interfaces {
            cmd.args(["--interface", i]);
        }
        let (wall, rss, _, ok, err) = measured(cmd);
        let _ = std::fs::remove_file(work.path().join("r.fxb"));
        // a failed job is a row that says so: the other rows took most of an hour
        let row = if ok { serde_json::json!({ "case": rc.name, "modes": rc.modes, "flexcut_reduce_s": wall, "flexcut_reduce_peak_mb": rss }) } else { serde_json::json!({ "case": rc.name, "modes": rc.modes, "failed": err }) };
        eprintln!("{row}");
        reduce_rows.push(row);
    }
    let mut table = String::from(
        "| mesh | elements | DOFs | modes | assembly [elements/s] | ordering (predicted GFlop of each) | factor [M entries] | factor [GFlop] | flexcut [s] | peak [MB] | CalculiX [s] | peak [MB] | CalculiX / flexcut | max rel. diff. elastic modes |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        if let Some(why) = r["skipped"].as_str() {
            table.push_str(&format!("| {} | not run: {why} |||||||||||||\n", r["case"].as_str().unwrap()));
            continue;
        }
        let num = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        table.push_str(&format!(
            "| {} | {} | {} | {} | {:.0} | {} ({}) | {:.1} | {:.1} | {:.1} | {:.0} | {:.1} | {:.0} | {:.1} | {:.1e} |\n",
            r["case"].as_str().unwrap(),
            r["elements"],
            r["dofs"],
            r["modes"],
            num("assembly_elements_per_s"),
            r["ordering"].as_str().unwrap_or("?"),
            r["predicted_gflop"].as_str().unwrap_or(""),
            num("factor_entries") * 1e-6,
            num("factor_gflop"),
            num("flexcut_s"),
            num("flexcut_peak_mb"),
            num("ccx_s"),
            num("ccx_peak_mb"),
            num("ratio_ccx_over_flexcut"),
            num("max_rel_diff_elastic"),
        ));
    }
    if !reduce_rows.is_empty() {
        table.push_str("\n`flexcut reduce` (Craig–Bampton, stress modes included, whole process):\n\n| job | modes | wall [s] | peak [MB] |\n|---|---|---|---|\n");
        for r in &reduce_rows {
            match r["failed"].as_str() {
                Some(err) => table.push_str(&format!("| {} | {} | failed: {err} | |\n", r["case"].as_str().unwrap(), r["modes"])),
                None => table.push_str(&format!("| {} | {} | {:.1} | {:.0} |\n", r["case"].as_str().unwrap(), r["modes"], r["flexcut_reduce_s"].as_f64().unwrap(), r["flexcut_reduce_peak_mb"].as_f64().unwrap())),
            }
        }
    }
    println!("\n{table}");
    let scope = match (quick, have_ccx) {
        (false, true) => "every case, CalculiX 2.20 in the same run".to_string(),
        (true, true) => "`--quick`: the 1M-DOF plate not run; CalculiX 2.20 in the same run".to_string(),
        (q, false) => format!("{}CalculiX not run (NaN columns)", if q { "`--quick`: the 1M-DOF plate not run; " } else { "" }),
    };
    let body = format!(
        "Lowest modes of Tet10 meshes (free-free ones with their six rigid-body modes): whole `flexcut modes` processes and CalculiX `*FREQUENCY` (SPOOLES/ARPACK, `OMP_NUM_THREADS=2`) on the same decks, one after the other; wall time and peak resident memory of each whole process. The ordering is the one flexcut chose by predicted work among METIS, geometric nested dissection and AMD (`--ordering` forces one); the factor columns are its factor of K - sigma M. This run: {scope}.\n\n{table}"
    );
    perf_doc::write_section("fe_eigen", "FE core: assembly and modes (`cargo bench --bench fe_eigen`)", &body);
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let _ = std::fs::write(Path::new(&target).join("fe_eigen.json"), serde_json::to_string_pretty(&serde_json::json!({ "modes": rows, "reduce": reduce_rows })).unwrap());
}

//! The FE commands: `modes`, `reduce`, `inspect` and `generate`, their flags turned into the
//! library's requests (`flexcut::reduction`), its results printed, its errors named by the
//! flags the user typed.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use flexcut::fe_input::InputError;
use flexcut::reduction::ReductionError;
use flexcut_fe::generate;
use flexcut_fe::mesh::{ElementKind, FixedDof};
use flexcut_reduce::cb;
use flexcut_reduce::eigen::lambda_to_hz;
use flexcut_reduce::superelement::SuperElement;
use serde_json::json;

use crate::progress::Bar;
use crate::{ExportArgs, GenerateArgs, ImportReducedArgs, InputArgs, InspectArgs, ModesArgs, ReduceArgs, SolverArgs, TransientArgs, report_recording};

impl SolverArgs {
    fn settings(&self) -> flexcut::reduction::EigenSettings {
        flexcut::reduction::EigenSettings { modes: self.modes, fmax_hz: self.fmax, shift_hz: self.shift_hz, block: self.block, tol: self.tol, ordering: self.ordering }
    }
}

impl InputArgs {
    fn fe_input(&self) -> flexcut::fe_input::FeInput {
        flexcut::fe_input::FeInput { path: self.input.clone(), units: self.units.clone(), material: self.material.clone(), fix: self.fix.clone(), free: self.free, lumped: self.lumped, c3d8_full: self.c3d8_full }
    }
}

/// The library's error with the flags the user typed (`shift_hz` is `--shift-hz`, the output
/// `-o`, the surface of the modes `--rrd`).
fn with_flags(e: ReductionError, input: &Path) -> anyhow::Error {
    match e {
        ReductionError::Invalid { param: "output", msg } => anyhow::anyhow!("-o {msg}"),
        ReductionError::Invalid { param: "surface", .. } => anyhow::anyhow!("--rrd: {} has no solid elements, so no surface to draw the modes on", input.display()),
        ReductionError::Invalid { param: "modes", msg } if msg.starts_with("and fmax") => anyhow::anyhow!("give either --modes or --fmax"),
        ReductionError::Invalid { param, msg } => anyhow::anyhow!("--{} {msg}", param.replace('_', "-")),
        ReductionError::Input(InputError::EmptyFixSet { set, input }) => anyhow::anyhow!("--fix {set}: the set has no nodes in {}; nothing would be fixed", input.display()),
        ReductionError::Input(InputError::NoMaterial { input }) => anyhow::anyhow!("{}: the mesh carries no material; give one with --material (steel, q235a, aluminium or E=..,nu=..,rho=..)", input.display()),
        e => e.into(),
    }
}

/// The terminal's channels for the library: notes on stderr, progress bars for the assembly
/// and the solver.
fn run_observed<T>(solver_bar: &str, f: impl FnOnce(&mut flexcut::reduction::Observers<'_>) -> T) -> T {
    let assembly = Bar::new(0, "assemble");
    let solver = Bar::new(0, solver_bar);
    // the library's notes name its parameters; the terminal names the flags
    let mut notes = |n: String| eprintln!("{}", n.replace("(read with units ", "(read with --units ").replace("read it with units mm", "give --units mm").replace("ignored (free)", "ignored (--free)"));
    let progress = |d: usize, total: usize| {
        assembly.set_length(total as u64);
        assembly.set(d as u64)
    };
    let r = f(&mut flexcut::reduction::Observers { notes: &mut notes, assembly: &progress, solver: &solver });
    assembly.finish();
    solver.finish();
    r
}

pub fn run_modes(a: ModesArgs) -> Result<()> {
    let req = flexcut::reduction::ModesRequest { input: a.input.fe_input(), eigen: a.solver.settings(), surface: a.rrd.is_some() };
    let r = run_observed("eigen", |obs| flexcut::reduction::modes(&req, obs)).map_err(|e| with_flags(e, &a.input.input))?;
    let (sys, sol, f) = (&r.system, &r.solution, &r.frequencies_hz);
    let mut phases = r.phases.clone();
    let st = &sol.stats;
    let rrd = match &a.rrd {
        Some(p) => {
            let t = Instant::now();
            let s = flexcut::reduction::modes_recording(p, a.rrd_id.as_deref(), &r)?;
            phases.add("recording", t);
            report_recording(&s);
            Some(s)
        }
        None => None,
    };
    if a.json {
        let out = r.json(rrd.as_ref(), &phases);
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("{:>5}  {:>16}  {:>12}", "mode", "frequency [Hz]", "residual");
        for (i, (fi, r)) in f.iter().zip(&sol.residuals).enumerate() {
            println!("{:>5}  {:>16.6}  {:>12.2e}", i + 1, fi, r);
        }
        println!("Sturm check: {} eigenvalues below {:.6} Hz, {} found: {}", sol.sturm.count_below, lambda_to_hz(sol.sturm.shift), sol.sturm.found_below, if sol.sturm.passed { "passed" } else { "FAILED" });
        println!("{} DOFs, mass {:.6} kg, factor {} entries and {:.1} GFlop ({} ordering), {} block solves, {} restarts", sys.k.n(), sys.mass_kg, st.factor_nnz, st.factor_flops * 1e-9, st.ordering.chosen, st.n_block_solves, st.n_restarts);
    }
    eprintln!("{}", phases.line());
    Ok(())
}

pub fn run_reduce(a: ReduceArgs) -> Result<()> {
    let req = flexcut::reduction::ReduceRequest {
        input: a.input.fe_input(),
        eigen: a.solver.settings(),
        interfaces: a.interfaces.clone(),
        orthonormalize: a.orthonormalize,
        damping: a.damping,
        stress_modes: !a.no_stress,
        geometric_stiffness: a.geometric_stiffness,
        geometric_support: a.geometric_support.clone(),
        output: a.output.clone(),
    };
    let r = run_observed("reduce", |obs| flexcut::reduction::reduce(&req, obs)).map_err(|e| with_flags(e, &a.input.input))?;
    let (s, se, size) = (&r.stats, &r.superelement, r.bytes);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "output": a.output,
                "bytes": size,
                "n_boundary": s.n_boundary,
                "n_modes": s.n_modes,
                "fixed_interface_hz": se.f64("fixed_interface_hz")?.0,
                "modal_hz": se.f64("modal_hz")?.0,
                "mass": se.manifest.mass,
                "timings_s": r.phases.map(),
            }))?
        );
    } else {
        println!("wrote {} ({:.1} MB): {} interface DOFs + {} fixed-interface modes = {} coordinates, basis {}", a.output.display(), size as f64 / 1e6, s.n_boundary, s.n_modes, s.n_boundary + s.n_modes, se.manifest.reduction.basis);
        print_summary(se);
    }
    eprintln!("{}", r.phases.line());
    Ok(())
}

pub fn run_transient(a: TransientArgs) -> Result<()> {
    let loads = a.loads.iter().map(|l| flexcut::transient::StepLoad::parse(l)).collect::<std::result::Result<Vec<_>, _>>().map_err(|e| with_flags(e, &a.input.input))?;
    let req = flexcut::transient::TransientRequest { input: a.input.fe_input(), interfaces: a.interfaces.clone(), loads, step: a.step, duration: a.duration, record: a.record.clone() };
    flexcut::reduction::check_writable(&a.output).map_err(|e| with_flags(e, &a.input.input))?;
    let r = run_observed("transient", |obs| flexcut::transient::transient(&req, obs)).map_err(|e| with_flags(e, &a.input.input))?;
    flexcut::transient::write_csv(&r, &a.output)?;
    let peak = |u: &[f64]| u.iter().fold(0.0f64, |m, x| if x.abs() > m.abs() { *x } else { m });
    if a.json {
        let records: serde_json::Map<String, serde_json::Value> =
            r.records.iter().map(|(n, u)| (n.clone(), json!({"final_m": u.iter().map(|c| c.last().copied().unwrap_or(0.0)).collect::<Vec<_>>(), "peak_m": u.iter().map(|c| peak(c)).collect::<Vec<_>>()}))).collect();
        println!("{}", serde_json::to_string_pretty(&json!({"output": a.output, "n_dofs": r.n_dofs, "steps": r.time.len() - 1, "factorizations": r.factorizations, "solves": r.solves, "records": records, "timings_s": r.phases.map()}))?);
    } else {
        println!("{} DOFs, {} steps of {} s: {} factorisations, {} solves; wrote {}", r.n_dofs, r.time.len() - 1, a.step, r.factorizations, r.solves, a.output.display());
        for (n, u) in &r.records {
            println!("  {n}: peak ({:.6e}, {:.6e}, {:.6e}) m", peak(&u[0]), peak(&u[1]), peak(&u[2]));
        }
    }
    eprintln!("{}", r.phases.line());
    Ok(())
}

fn print_summary(se: &SuperElement) {
    let m = &se.manifest.mass;
    println!("mass {:.6} kg, centre of mass ({:.6}, {:.6}, {:.6}) m", m.mass, m.center_of_mass[0], m.center_of_mass[1], m.center_of_mass[2]);
    println!("inertia about the centre of mass [kg m^2]:");
    for r in &m.inertia_com {
        println!("  {:>14.6e} {:>14.6e} {:>14.6e}", r[0], r[1], r[2]);
    }
    println!("interfaces:");
    for i in &se.manifest.interfaces {
        println!(
            "  {:<16} node {:>8} {:<5} at ({:.6}, {:.6}, {:.6}) m, {} slaves, coordinates {}..{}",
            i.name,
            i.node_id,
            cb::coupling_name(i.coupling),
            i.position[0],
            i.position[1],
            i.position[2],
            i.n_slaves,
            i.first_coordinate,
            i.first_coordinate + i.n_coordinates
        );
    }
    if let Ok((f, _)) = se.f64("fixed_interface_hz") {
        println!("clamped at the interfaces [Hz]: {}", fmt_list(f));
    }
    if let Ok((f, _)) = se.f64("modal_hz") {
        println!("free-free (reduced body) [Hz]: {}", fmt_list(f));
    }
    if !se.manifest.notes.is_empty() {
        println!("imported body:");
        for n in &se.manifest.notes {
            println!("  - {n}");
        }
    }
}

pub fn run_import_reduced(a: ImportReducedArgs) -> Result<()> {
    let req = flexcut::exchange::ImportRequest {
        input: a.input.clone(),
        format: a.format.as_deref().map(flexcut::exchange::ReducedFormat::parse).transpose()?,
        coordinates: a.coordinates.clone(),
        generalized: a.generalized.clone(),
        stiffness_name: a.stiffness_name.clone(),
        mass_name: a.mass_name.clone(),
        shapes_name: a.shapes_name.clone(),
        units: a.units.clone(),
        interfaces: a.interfaces.clone(),
        damping: a.damping,
    };
    let (se, report) = flexcut::exchange::import_reduced(&req)?;
    se.write(&a.output).with_context(|| format!("writing {}", a.output.display()))?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "output": a.output,
                "n_reduced": se.n_reduced(),
                "interfaces": se.manifest.interfaces,
                "mass": se.manifest.mass,
                "modal_hz": report.modal_hz,
                "fixed_interface_hz": se.f64("fixed_interface_hz")?.0,
                "rigid_residual": report.rigid_residual,
                "notes": report.notes,
            }))?
        );
    } else {
        let r = &se.manifest.reduction;
        let rows = if r.basis == "modal" { format!("6 rigid-body + {} modes", r.n_modes - 6) } else { format!("{} interface rows, {} modal", r.n_boundary, r.n_modes) };
        println!("wrote {}: {} coordinates ({rows}) from {} ({})", a.output.display(), r.n_reduced, a.input.display(), se.manifest.source.kind);
        print_summary(&se);
    }
    Ok(())
}

pub fn run_export(a: ExportArgs) -> Result<()> {
    let se = SuperElement::read(&a.file)?;
    let format = flexcut::exchange::ExportFormat::parse(&a.format)?;
    let files = flexcut::exchange::export(&se, format, &a.output)?;
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

fn fmt_list(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().take(40).map(|x| format!("{x:.4}")).collect();
    if v.len() > 40 { format!("{} ... ({} in all)", s.join(", "), v.len()) } else { s.join(", ") }
}

pub fn run_inspect(a: InspectArgs) -> Result<()> {
    let se = SuperElement::read(&a.file)?;
    if a.json {
        let mut arrays = BTreeMap::new();
        for (k, v) in &se.arrays {
            arrays.insert(k.clone(), json!({"shape": v.shape, "dtype": v.data.dtype()}));
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "format": se.manifest.format,
                "version": se.manifest.version,
                "source": se.manifest.source,
                "reduction": se.manifest.reduction,
                "mass": se.manifest.mass,
                "interfaces": se.manifest.interfaces,
                "fixed_interface_hz": se.f64("fixed_interface_hz")?.0,
                "modal_hz": se.f64("modal_hz")?.0,
                "damping_ratio": se.f64("damping_ratio")?.0,
                "notes": se.manifest.notes,
                "arrays": arrays,
            }))?
        );
    } else {
        let r = &se.manifest.reduction;
        println!("{} version {}, from {} ({}, sha256 {})", se.manifest.format, se.manifest.version, se.manifest.source.path, se.manifest.source.kind, &se.manifest.source.hash);
        println!("{}: {} boundary + {} modes = {} coordinates, basis {}, requested {}, damping {}", r.method, r.n_boundary, r.n_modes, r.n_reduced, r.basis, r.requested, r.damping);
        print_summary(&se);
    }
    Ok(())
}

fn parse_list(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().with_context(|| format!("{what} '{s}': not numbers"))?;
    if v.len() != n {
        bail!("{what} '{s}': expected {n} comma-separated values");
    }
    Ok(v)
}

/// `SET` (every DOF) or `SET:D` / `SET:A-B` (DOFs 1-6, 1-based as in *BOUNDARY) of `--fix`,
/// as the set and the 0-based DOFs.
fn fixed_dofs(spec: &str) -> Result<(&str, std::ops::Range<u8>)> {
    let Some((set, dofs)) = spec.split_once(':') else { return Ok((spec, 0..6)) };
    let bad = || anyhow::anyhow!("--fix {spec}: expected SET or SET:DOFS with DOFS a DOF 1-6 or a range A-B (e.g. xmin_zmin:3)");
    let (a, b) = dofs.split_once('-').unwrap_or((dofs, dofs));
    let (a, b): (u8, u8) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if set.is_empty() || !(1..=6).contains(&a) || !(a..=6).contains(&b) {
        return Err(bad());
    }
    Ok((set, a - 1..b))
}

pub fn run_generate(a: GenerateArgs) -> Result<()> {
    let mat = flexcut::fe_input::material(&a.material)?;
    let mut mesh = match a.shape.as_str() {
        "box" => {
            let kind = match a.elements.to_ascii_lowercase().as_str() {
                "tet4" | "c3d4" => ElementKind::Tet4,
                "tet10" | "c3d10" => ElementKind::Tet10,
                "hex8" => ElementKind::Hex8,
                // the deck name means Abaqus's element (selectively reduced)
                "hex8b" | "c3d8" => ElementKind::Hex8B,
                "hex8i" | "c3d8i" => ElementKind::Hex8I,
                "hex20" | "c3d20" => ElementKind::Hex20,
                other => bail!("--elements {other}: expected tet4, tet10, hex8, hex8b, hex8i or hex20"),
            };
            let s = parse_list(&a.size, 3, "--size")?;
            let c = parse_list(&a.cells, 3, "--cells")?;
            if c.iter().any(|&x| x < 1.0 || x.fract() != 0.0) || s.iter().any(|&x| !(x > 0.0)) {
                bail!("--size must be positive and --cells positive integers");
            }
            let mut m = generate::box_mesh(kind, [s[0], s[1], s[2]], [c[0] as usize, c[1] as usize, c[2] as usize], [0.0; 3], mat);
            if let Some(deg) = a.skew {
                if !(deg.is_finite() && deg >= 10.0 && deg <= 170.0) {
                    bail!("--skew {deg}: expected the angle between the x and y edges in 10..170 deg (90: no skew)");
                }
                generate::skew_xy(&mut m, deg.to_radians());
            }
            m
        }
        "beam" if a.skew.is_some() => bail!("--skew: only a box can be skewed"),
        "beam" => {
            let l = parse_list(&a.size, 1, "--size")?[0];
            let n = parse_list(&a.cells, 1, "--cells")?[0] as usize;
            let (kind, dims) = a.section.split_once(':').context("--section: expected rect:a,b | circ:r | pipe:r,t")?;
            let d: Vec<f64> = dims.split(',').map(|x| x.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().context("--section: not numbers")?;
            let profile = match (kind, d.as_slice()) {
                ("rect", [a, b]) => flexcut_fe::BeamProfile::Rect { a: *a, b: *b },
                ("circ", [r]) => flexcut_fe::BeamProfile::Circ { r: *r },
                ("pipe", [r, t]) => flexcut_fe::BeamProfile::Pipe { r: *r, t: *t },
                _ => bail!("--section {}: expected rect:a,b | circ:r | pipe:r,t", a.section),
            };
            generate::beam_mesh(l, n, profile, mat, [0.0; 3])?
        }
        other => bail!("shape '{other}': expected box or beam"),
    };
    for spec in &a.fix {
        let (set, dofs) = fixed_dofs(spec)?;
        for n in mesh.node_set(set)?.to_vec() {
            for d in dofs.clone() {
                mesh.boundary.push(FixedDof { node: n, dof: d });
            }
        }
    }
    let step = match a.ccx_frequency {
        Some(n) => format!("*STEP\n*FREQUENCY\n{n}\n*NODE FILE\nU\n*END STEP\n"),
        None => String::new(),
    };
    generate::write_inp(&mesh, &a.output, &step)?;
    println!("wrote {}: {} nodes, {} elements", a.output.display(), mesh.n_nodes(), mesh.elements.len());
    Ok(())
}

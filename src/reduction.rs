//! Component modes and Craig–Bampton reduction of an FE input, as library calls: `modes` and
//! `reduce` of the command line without their printing. The input is read and assembled by
//! [`crate::fe_input`]; its notes and the reduction's warnings go to the caller's callback,
//! progress to the caller's [`Progress`]; the results come back with their statistics and the
//! wall time per phase.

use std::path::{Path, PathBuf};
use std::time::Instant;

use flexcut_fe::dofs::InterfaceSpec;
use flexcut_reduce::Progress;
use flexcut_reduce::cb::{self, CbOptions, CbStats, Damping};
use flexcut_reduce::eigen::{self, EigenOptions, EigenSolution, Want, lambda_to_hz};
use flexcut_reduce::superelement::SuperElement;

use crate::fe_input::{FeInput, FeSystem, InputError};
use crate::timings::Phases;

/// Loosest Lanczos tolerance accepted [-]: a relative residual of 1e-4 already moves a
/// frequency by about 1e-8 relative (the error goes with the square of the residual); looser
/// ones gave modes above their own Sturm bound that the check could not catch.
pub const TOL_MAX: f64 = 1e-4;

/// Largest modal damping ratio accepted [-]: 10 is ten times critical, far beyond any
/// structure; more is a mistyped value (a percentage given as a ratio is at most 100).
const DAMPING_MAX: f64 = 10.0;

/// Modes wanted, and the settings of the Lanczos solver.
#[derive(Debug, Clone)]
pub struct EigenSettings {
    /// the number of modes (not with `fmax_hz`)
    pub modes: Option<usize>,
    /// all modes below this frequency [Hz] (not with `modes`)
    pub fmax_hz: Option<f64>,
    /// shift of the shift-invert operator as a frequency f [Hz] (sigma = -(2 pi f)^2); None: 1 Hz
    pub shift_hz: Option<f64>,
    /// Lanczos block size [-]
    pub block: usize,
    /// relative residual tolerance of the Lanczos iteration [-], at most [`TOL_MAX`]
    pub tol: f64,
    /// the fill-reducing ordering candidates (default: all, the least predicted work taken)
    pub ordering: flexcut_reduce::OrderingChoice,
}

impl Default for EigenSettings {
    /// The CLI's defaults: block 8 (one cache-friendly block of vectors per solve), tolerance
    /// 1e-10 (frequencies to about 1e-20 relative, far below any FE model's own error).
    fn default() -> Self {
        EigenSettings { modes: None, fmax_hz: None, shift_hz: None, block: 8, tol: 1e-10, ordering: flexcut_reduce::OrderingChoice::Best }
    }
}

/// Why modes or a reduction cannot be computed or written.
#[derive(Debug, thiserror::Error)]
pub enum ReductionError {
    /// a setting out of its range, named by its parameter (`tol`, `shift_hz`, `block`,
    /// `modes`, `fmax`, `damping`, `interface`, `output`, `surface`)
    #[error("{param} {msg}")]
    Invalid {
        /// the parameter
        param: &'static str,
        /// its value and what was expected
        msg: String,
    },
    /// the FE input
    #[error(transparent)]
    Input(#[from] InputError),
    /// the eigen solve or the reduction
    #[error(transparent)]
    Reduce(#[from] flexcut_reduce::ReduceError),
    /// the super-element file
    #[error("writing {}: {err}", .path.display())]
    Write {
        /// the file
        path: PathBuf,
        /// what failed
        err: flexcut_fxb::FxbError,
    },
}

type Result<T> = std::result::Result<T, ReductionError>;

fn invalid(param: &'static str, msg: String) -> ReductionError {
    ReductionError::Invalid { param, msg }
}

impl EigenSettings {
    /// The modes wanted, checked; `default_modes` when neither a number nor a frequency is given.
    pub fn want(&self, default_modes: usize) -> Result<Want> {
        if !(self.tol.is_finite() && self.tol > 0.0 && self.tol <= TOL_MAX) {
            return Err(invalid("tol", format!("{}: expected a relative residual in (0, {TOL_MAX:e}]", self.tol)));
        }
        if let Some(f) = self.shift_hz {
            if !(f.is_finite() && f >= 0.0) {
                return Err(invalid("shift_hz", format!("{f}: expected a finite frequency >= 0 Hz")));
            }
        }
        if self.block == 0 {
            return Err(invalid("block", "0: expected a block size >= 1".into()));
        }
        match (self.modes, self.fmax_hz) {
            (Some(_), Some(_)) => Err(invalid("modes", "and fmax both given: give one of them".into())),
            (Some(0), None) => Err(invalid("modes", "0: expected at least one mode".into())),
            (Some(n), None) => Ok(Want::Lowest(n)),
            (None, Some(f)) if !(f.is_finite() && f > 0.0) => Err(invalid("fmax", format!("{f}: expected a finite frequency > 0 Hz"))),
            (None, Some(f)) => Ok(Want::below_hz(f)),
            (None, None) => Ok(Want::Lowest(default_modes)),
        }
    }

    /// The eigen solver's options for `want`.
    pub fn options(&self, want: Want) -> EigenOptions {
        EigenOptions { want, shift: self.shift_hz.map(|f| -(2.0 * std::f64::consts::PI * f).powi(2)), block_size: self.block.max(1), tol: self.tol, ordering: self.ordering, ..Default::default() }
    }
}

/// The caller's channels: notes and warnings (text), the assembly's progress (elements done,
/// of all) and the solver's progress.
pub struct Observers<'a> {
    /// notes and warnings, each a line (warnings start with "warning:")
    pub notes: &'a mut dyn FnMut(String),
    /// the assembly's progress: elements done, of all
    pub assembly: &'a (dyn Fn(usize, usize) + Sync),
    /// the eigen solve's or reduction's progress
    pub solver: &'a dyn Progress,
}

/// The FE system of `input`, with the read and assembly times in `phases`.
fn load(input: &FeInput, interfaces: &[InterfaceSpec], obs: &mut Observers<'_>, phases: &mut Phases) -> Result<FeSystem> {
    let sys = crate::fe_input::load(input, interfaces, obs.notes, obs.assembly)?;
    phases.seconds("read", sys.read_s);
    if sys.assembly.is_some() {
        phases.seconds("assemble", sys.assemble_s);
    }
    Ok(sys)
}

/// What `modes` computes: the lowest modes of an FE input.
#[derive(Debug, Clone, Default)]
pub struct ModesRequest {
    /// the mesh or imported matrices
    pub input: FeInput,
    /// the modes wanted and the solver's settings
    pub eigen: EigenSettings,
    /// also the boundary triangles of the solid elements, to draw the modes on (checked
    /// before the solve, which can take minutes)
    pub surface: bool,
}

/// The modes of an FE input.
pub struct ModesReport {
    /// the input file
    pub input: PathBuf,
    /// the assembled system
    pub system: FeSystem,
    /// eigenvalues, vectors, residuals, Sturm check and solver statistics
    pub solution: EigenSolution,
    /// the natural frequencies [Hz]
    pub frequencies_hz: Vec<f64>,
    /// the mesh surface (boundary triangles of the solid elements), when asked for
    pub surface: Vec<[u32; 3]>,
    /// wall time per phase
    pub phases: Phases,
}

impl ModesReport {
    /// As the JSON document `modes --json` prints: frequencies [Hz], eigenvalues [rad^2/s^2],
    /// residuals, the Sturm check, DOFs, mass [kg], solver statistics, phase times, the
    /// source, and the recording when one was written.
    pub fn json(&self, recording: Option<&flexcut_rerun::Summary>, phases: &Phases) -> serde_json::Value {
        let (sys, sol) = (&self.system, &self.solution);
        serde_json::json!({
            "recording": recording,
            "frequencies_hz": self.frequencies_hz,
            "eigenvalues": sol.values,
            "residuals": sol.residuals,
            "sturm": sol.sturm,
            "n_dofs": sys.k.n(),
            "mass_kg": sys.mass_kg,
            "stats": sol.stats,
            "timings_s": phases.map(),
            "source": sys.source,
        })
    }

    /// The mode shapes as node translations [m per unit modal coordinate, M-normalised]:
    /// `shape[mode][node]` for every node of the mesh (fixed nodes at zero).
    pub fn node_shapes(&self) -> Vec<Vec<[f64; 3]>> {
        let (sys, sol) = (&self.system, &self.solution);
        let mut full = vec![0.0; sys.dofs.map.len()];
        (0..self.frequencies_hz.len())
            .map(|k| {
                let q: Vec<f64> = (0..sol.vectors.nrows()).map(|i| sol.vectors[(i, k)]).collect();
                sys.dofs.expand(&q, &mut full);
                (0..sys.mesh.coords.len()).map(|nd| sys.dofs.node_translation(&full, nd)).collect()
            })
            .collect()
    }
}

/// The lowest modes of an FE input (10 unless the deck's *FREQUENCY or the request says
/// otherwise); zero-frequency modes that reveal a mechanism are warned of through `notes`.
pub fn modes(req: &ModesRequest, obs: &mut Observers<'_>) -> Result<ModesReport> {
    // the settings checked before the input is read (the default number of modes comes from
    // the deck's *FREQUENCY, so the request is built again below)
    req.eigen.want(10)?;
    let mut phases = Phases::default();
    let system = load(&req.input, &[], obs, &mut phases)?;
    let surface = if req.surface { flexcut_fe::recover::boundary_triangles(&system.mesh) } else { Vec::new() };
    if req.surface && surface.is_empty() {
        return Err(invalid("surface", format!("({}): no solid elements, so no surface to draw the modes on", req.input.path.display())));
    }
    let want = req.eigen.want(system.mesh.requested_modes.unwrap_or(10))?;
    let mut opts = req.eigen.options(want);
    opts.dof_coords = Some(std::sync::Arc::new(system.dofs.indep_coords(&system.mesh)));
    let t = Instant::now();
    let solution = eigen::solve(&system.k, &system.m, &opts, obs.solver)?;
    phases.add("eigen", t);
    let st = &solution.stats;
    phases.extra("factorise", st.seconds_factorize + st.seconds_analyze);
    phases.extra("lanczos", st.seconds_iterate);
    phases.extra("sturm", st.seconds_sturm);
    // DOFs removed by fix sets or the deck's *BOUNDARY: then no mode may be at zero frequency
    if let Some(w) = zero_mode_warning(&req.input.path, &solution, system.n_fixed > 0) {
        (obs.notes)(w);
    }
    let frequencies_hz = solution.frequencies_hz();
    Ok(ModesReport { input: req.input.path.clone(), system, solution, frequencies_hz, surface, phases })
}

/// Zero-frequency modes beyond a free body's six, or any on a constrained body: a mechanism or
/// parts that are not connected (for imported matrices, which carry no mesh to check, this is
/// the only sign).
fn zero_mode_warning(input: &Path, sol: &EigenSolution, constrained: bool) -> Option<String> {
    let z = sol.zero_modes();
    let below = lambda_to_hz(sol.zero_below);
    if constrained && z > 0 {
        Some(format!("warning: {}: {z} of the modes are at zero frequency (below {below:.3e} Hz) although DOFs are fixed: the constraints leave a mechanism (a part not held, or a loose node)", input.display()))
    } else if !constrained && z > 6 {
        Some(format!("warning: {}: {z} of the modes are at zero frequency (below {below:.3e} Hz), more than the six rigid-body modes of one free body: the model has a mechanism or parts that are not connected", input.display()))
    } else {
        None
    }
}

/// The modes of a report on its mesh surface, as a Rerun recording (24 frames per period).
pub fn modes_recording(path: &Path, recording_id: Option<&str>, r: &ModesReport) -> std::result::Result<flexcut_rerun::Summary, flexcut_rerun::RrdError> {
    let sys = &r.system;
    let mut index = vec![u32::MAX; sys.mesh.coords.len()];
    let mut nodes = Vec::new();
    for t in &r.surface {
        for &i in t {
            if index[i as usize] == u32::MAX {
                index[i as usize] = nodes.len() as u32;
                nodes.push(i as usize);
            }
        }
    }
    let tris: Vec<[u32; 3]> = r.surface.iter().map(|t| t.map(|i| index[i as usize])).collect();
    let coords: Vec<[f64; 3]> = nodes.iter().map(|&i| sys.mesh.coords[i]).collect();
    let mut full = vec![0.0; sys.dofs.map.len()];
    let sol = &r.solution;
    let mut modes = Vec::with_capacity(r.frequencies_hz.len());
    for (k, &fk) in r.frequencies_hz.iter().enumerate() {
        let q: Vec<f64> = (0..sol.vectors.nrows()).map(|i| sol.vectors[(i, k)]).collect();
        sys.dofs.expand(&q, &mut full);
        modes.push(flexcut_rerun::ComponentMode { frequency_hz: fk, residual: sol.residuals[k], shape: nodes.iter().map(|&nd| sys.dofs.node_translation(&full, nd)).collect() });
    }
    flexcut_rerun::component_modes(path, &format!("`{}`", r.input.display()), &coords, &tris, &modes, 24, recording_id)
}

/// What `reduce` computes: a Craig–Bampton super-element of an FE input, written to a file.
#[derive(Debug, Clone)]
pub struct ReduceRequest {
    /// the mesh or imported matrices
    pub input: FeInput,
    /// the fixed-interface modes wanted (10 by default) and the solver's settings
    pub eigen: EigenSettings,
    /// interfaces: `SET[:rbe2|rbe3|node][@x,y,z | @#nodeid]`
    pub interfaces: Vec<String>,
    /// orthonormalise the reduced basis (diagonal mass and stiffness)
    pub orthonormalize: bool,
    /// one modal damping ratio for all elastic modes [-]; None: 1 %/10 %/100 % below 100 Hz /
    /// 1 kHz / above (the Adams/Flex default)
    pub damping: Option<f64>,
    /// compute stress modes (for stresses and fatigue)
    pub stress_modes: bool,
    /// store the geometric stiffness of the unit inertia loads (stress stiffening in large
    /// motion, `kg_inertia`)
    pub geometric_stiffness: bool,
    /// the interfaces that hold the body while its inertia stress is computed (empty: all)
    pub geometric_support: Vec<String>,
    /// the super-element file (.fxb)
    pub output: PathBuf,
}

/// A super-element made and written.
pub struct ReduceReport {
    /// the file written
    pub output: PathBuf,
    /// its size [bytes]
    pub bytes: u64,
    /// the reduction's statistics
    pub stats: CbStats,
    /// the super-element
    pub superelement: SuperElement,
    /// wall time per phase
    pub phases: Phases,
}

/// Reduces an FE input to a Craig–Bampton super-element and writes it (atomically). The
/// output's directory is checked to take a file before any work: a reduction that ran for
/// minutes used to fail only when writing its result.
pub fn reduce(req: &ReduceRequest, obs: &mut Observers<'_>) -> Result<ReduceReport> {
    check_writable(&req.output)?;
    let mut phases = Phases::default();
    let specs: Vec<InterfaceSpec> = req.interfaces.iter().map(|s| InterfaceSpec::parse(s)).collect::<std::result::Result<_, _>>().map_err(InputError::from)?;
    if specs.is_empty() {
        (obs.notes)("warning: no interface given: the super-element has modal coordinates only and nothing to attach joints to".into());
    }
    let damping = match req.damping {
        Some(z) if !(0.0..=DAMPING_MAX).contains(&z) => return Err(invalid("damping", format!("{z}: expected a damping ratio between 0 and {DAMPING_MAX}"))),
        Some(z) => Damping::Uniform(z),
        None => Damping::AdamsDefault,
    };
    let want = req.eigen.want(10)?;
    let system = load(&req.input, &specs, obs, &mut phases)?;
    let opts = CbOptions {
        modes: want,
        orthonormalize: req.orthonormalize,
        damping,
        eigen: EigenOptions { dof_coords: Some(std::sync::Arc::new(system.dofs.indep_coords(&system.mesh))), ..req.eigen.options(want) },
        stress_modes: req.stress_modes,
        lumped_mass: req.input.lumped,
        source: system.source.clone(),
        geometric_stiffness: req.geometric_stiffness,
        geometric_support: req.geometric_support.clone(),
    };
    let t = Instant::now();
    let red = cb::reduce(&system.mesh, &system.dofs, &system.k, &system.m, &opts, obs.solver)?;
    phases.add("reduce", t);
    let s = &red.stats;
    phases.extra("constraint modes", s.seconds_constraint_modes);
    phases.extra("eigen", s.seconds_eigen);
    phases.extra("project", s.seconds_project);
    phases.extra("outputs", s.seconds_outputs);
    if req.geometric_stiffness {
        phases.extra("geometric stiffness", s.seconds_geometric);
    }
    let t = Instant::now();
    red.superelement.write(&req.output).map_err(|err| ReductionError::Write { path: req.output.clone(), err })?;
    phases.add("write", t);
    let bytes = std::fs::metadata(&req.output).map(|m| m.len()).unwrap_or(0);
    Ok(ReduceReport { output: req.output.clone(), bytes, stats: red.stats, superelement: red.superelement, phases })
}

/// Checks that `path` can be written: its directory exists (or is made) and takes a file (a
/// probe next to the target, removed at once).
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| invalid("output", format!("{}: cannot create the directory {}: {e}", path.display(), dir.display())))?;
    let probe = tempfile::Builder::new().prefix(".flexcut-write-probe").tempfile_in(dir).map_err(|e| invalid("output", format!("{}: the directory {} is not writable: {e}", path.display(), dir.display())))?;
    drop(probe);
    Ok(())
}

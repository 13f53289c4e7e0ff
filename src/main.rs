//! flexcut command line: the commands and their flags, dispatched to the modules of `src/cli/`
//! (which print what the `flexcut` library returns). With `src/cli/`, the only place `anyhow`
//! is used.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, Parser, Subcommand};

#[path = "cli/fe.rs"]
mod fe;
#[path = "cli/machine.rs"]
mod machine;
#[path = "cli/post.rs"]
mod post;
#[path = "cli/progress.rs"]
mod progress;
#[path = "cli/run.rs"]
mod run;
#[path = "cli/signals.rs"]
mod signals;
#[path = "cli/study.rs"]
mod study;
#[path = "cli/sweep.rs"]
mod sweep;
#[path = "cli/validate.rs"]
mod validate;

#[derive(Parser)]
#[command(name = "flexcut", version, about = "Flexible multibody FE reduction for mining machines", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies and mode residuals of a mesh (or imported matrices).
    Modes(ModesArgs),
    /// Craig–Bampton reduction to a super-element file (.fxb).
    Reduce(ReduceArgs),
    /// Direct transient of the full FE model: step loads on interfaces from rest, Newmark
    /// average acceleration on the sparse K and M (the reference a reduction is judged by).
    Transient(TransientArgs),
    /// Mass, centre of mass, inertia, interfaces and frequencies of a super-element.
    Inspect(InspectArgs),
    /// A super-element reduced by another code (Nastran DMIG punch, MBDyn .fem, the plain
    /// TOML + MatrixMarket format) into a flexcut super-element file, checked on the way.
    ImportReduced(ImportReducedArgs),
    /// A flexcut super-element written for another code: MBDyn's modal element (.fem) or the
    /// plain format (a directory with body.toml).
    Export(ExportArgs),
    /// Writes a structured mesh of a box or a straight beam as an Abaqus deck.
    Generate(GenerateArgs),
    /// The parameter reference of the model file: every extension element's attributes with
    /// unit, values and default (Markdown, docs/parameters.md).
    Parameters,
    /// Time simulation of a machine model (URDF + flexcut extensions).
    Simulate(SimulateArgs),
    /// Static equilibrium of a machine model.
    Equilibrium(ModelArgs),
    /// System modes (undamped and damped) of a machine model at its equilibrium.
    SystemModes(SystemModesArgs),
    /// Statistics, spectra, plots and a Markdown report of a run's output channels.
    Post(PostArgs),
    /// Fatigue of a flexible body from a run: stress histories from its modal coordinates,
    /// rainflow (ASTM E1049), Goodman, Miner; damage and life per node, hot spots, a life map.
    Fatigue(FatigueArgs),
    /// Runs the validation cases (validation/<case>/case.toml) against published data.
    Validate(ValidateArgs),
    /// Rainflow cycle count (ASTM E1049-85) of a history file.
    Rainflow(RainflowArgs),
    /// A parameter grid over a model: one simulation per point, one table row of channel
    /// statistics each; in parallel, or one shard of the grid (--shard K/N); --merge joins shards.
    Sweep(SweepArgs),
    /// A design study (study.toml): vary mesh-script parameters and model attributes, run each
    /// design's pipeline (mesh, reduce, simulate, fatigue...) in its own cached directory, a
    /// design of experiments then NSGA-II; the table, Pareto front, plots and report.
    Study(StudyArgs),
    /// A bundled machine model end to end (its run.toml): reduce its meshes (cached by mesh
    /// hash), equilibrium, simulation, system modes.
    Run(RunArgs),
}

#[derive(Args)]
struct RunArgs {
    /// Model directory holding run.toml (e.g. models/ebz75)
    dir: PathBuf,
    /// Output directory
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Simulated time [s] (default: the model's)
    #[arg(long)]
    duration: Option<f64>,
    /// Also write a Rerun recording of the simulation
    #[arg(long)]
    rrd: Option<PathBuf>,
}

#[derive(Args)]
struct SweepArgs {
    /// Model file (not with --merge)
    model: Option<PathBuf>,
    /// NAME.ATTR=V1,V2,...: an attribute of the element named (or tagged) NAME (repeatable: the grid is the product)
    #[arg(long = "param")]
    params: Vec<String>,
    /// A channel of outputs.csv summarised per point (mean, RMS, peak mean 5 %, variation; repeatable); abs(CHANNEL) summarises its magnitude, band(CHANNEL, F_LO, F_HI) its content between F_LO and F_HI Hz after the skip (e.g. band(point_a.z [m/s^2], 3, 20))
    #[arg(long = "metric")]
    metrics: Vec<String>,
    /// Print the table as JSON on stdout (sweep.json is written either way)
    #[arg(long)]
    json: bool,
    /// Simulated time per point [s] (default: the model's)
    #[arg(long)]
    duration: Option<f64>,
    /// Leave out the first seconds of each run from the statistics [s]
    #[arg(long, default_value_t = 0.0)]
    skip: f64,
    /// Output directory (one run directory per point, sweep.csv or sweep_K_of_N.csv); with --merge, the merged table file
    #[arg(long, default_value = "sweep")]
    out: PathBuf,
    /// Run only the grid points i with i mod N = K - 1 (K/N, 1-based), e.g. a Slurm array task
    #[arg(long)]
    shard: Option<String>,
    /// Join shard tables (files or directories holding sweep_K_of_N.csv) into --out
    #[arg(long, num_args = 1..)]
    merge: Vec<PathBuf>,
}

#[derive(Args)]
struct StudyArgs {
    /// The study file (study.toml)
    file: PathBuf,
    /// Output directory: designs/<key>/ per design, study.csv, study.parquet, pareto.csv, plots/, report.md
    #[arg(long, default_value = "study")]
    out: PathBuf,
    /// Designs run at once (default: the number of cores)
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only the designs i of each batch with i mod N = K - 1 (K/N, 1-based), e.g. a Slurm array task; every shard uses the same --out, waits for the others between generations, and shard 1 writes the outputs
    #[arg(long)]
    shard: Option<String>,
    /// How long a shard waits for the other shards' designs of a batch [s]
    #[arg(long, default_value_t = 86400.0)]
    wait: f64,
    /// Run failed designs again (default: their recorded failure is reused)
    #[arg(long)]
    retry_failed: bool,
    /// Print the designs, the Pareto front and the fits as JSON
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ValidateArgs {
    /// Cases to run (default: all)
    cases: Vec<String>,
    /// Directory of the cases
    #[arg(long, default_value = "validation")]
    dir: PathBuf,
    /// Write validation.md, validation.json and the comparison plots (one per case and unit) here
    #[arg(long)]
    report: Option<PathBuf>,
    /// Only the cases marked fast = true (the subset cargo test runs)
    #[arg(long)]
    fast: bool,
    /// List the cases and their expected status
    #[arg(long)]
    list: bool,
    /// With --list: every case with its checks (kind, published value, tolerance, expected,
    /// calibration) and calibrated parameters, as JSON
    #[arg(long, requires = "list")]
    json: bool,
}

#[derive(Args)]
struct RainflowArgs {
    /// History: numbers separated by commas, spaces or newlines
    file: PathBuf,
    /// Print JSON: cycles (range, mean, count, from, to) and the histogram
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct PostArgs {
    /// A run's output directory (with outputs.csv) or an outputs.csv
    run: PathBuf,
    /// A channel to analyse, as in the CSV header (repeatable; default: the loads, torques,
    /// powers, pressures and accelerations, without per-pick and per-roller channels)
    #[arg(long = "channel")]
    channels: Vec<String>,
    /// Report directory (default: RUN/report)
    #[arg(long)]
    report: Option<PathBuf>,
    /// Welch segment length [samples]
    #[arg(long, default_value_t = 256)]
    nperseg: usize,
    /// Leave out the first seconds (start-up transients) [s]
    #[arg(long, default_value_t = 0.0)]
    skip: f64,
    /// Analyse a run that did not complete (stopped, failed or killed: its summary.json says
    /// "completed": false) over the samples it wrote
    #[arg(long)]
    allow_incomplete: bool,
}

#[derive(Args)]
struct FatigueArgs {
    /// Model file the run was made with
    model: PathBuf,
    /// The run's output directory (with outputs.csv holding the body's modal coordinates)
    run: PathBuf,
    /// The flexible body
    #[arg(long)]
    body: String,
    /// Fatigue material: q235a or s355 (strengths and S-N curve with their sources in the README)
    #[arg(long, default_value = "q235a")]
    material: String,
    /// Mean-stress correction: goodman or none
    #[arg(long, default_value = "goodman")]
    mean: String,
    /// Number of nodes listed (lowest life, highest stress)
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Leave out the first seconds [s]
    #[arg(long, default_value_t = 0.0)]
    skip: f64,
    /// Output directory (default: RUN/fatigue)
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary (fatigue.json) instead of the table
    #[arg(long)]
    json: bool,
    /// Assess a run that did not complete (its summary.json says "completed": false) over the
    /// samples it wrote
    #[arg(long)]
    allow_incomplete: bool,
}

#[derive(Args)]
struct ModelArgs {
    /// Model file (URDF with flexcut extension elements)
    model: PathBuf,
    /// Print JSON
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct SimulateArgs {
    /// Model file (URDF with flexcut extension elements)
    model: PathBuf,
    /// Simulated time [s] (default: the model's <flexcut:solver duration>)
    #[arg(long)]
    duration: Option<f64>,
    /// Time step [s] (default: the model's)
    #[arg(long)]
    step: Option<f64>,
    /// Output directory (outputs.csv, outputs.parquet, summary.json, checkpoint.bin)
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Simulated time between checkpoints (OUT/checkpoint.bin, replaced each time) [s]; 0: none
    /// [default: 10, and 0 with --format parquet]
    #[arg(long, value_name = "S")]
    checkpoint_every: Option<f64>,
    /// The tables of the samples: both (outputs.csv streamed as the run goes and
    /// outputs.parquet at its end), csv, or parquet (instead of outputs.csv; no checkpoints
    /// or --resume, which continue from outputs.csv)
    #[arg(long, value_enum, default_value = "both")]
    format: machine::Format,
    /// Continue the stopped run in --out from its checkpoint: outputs.csv is cut back to the
    /// checkpoint and appended to; the numbers are those of a run that was never stopped
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    rrd: RrdArgs,
}

/// Rerun recording options.
#[derive(Args, Clone)]
pub struct RrdArgs {
    /// Write a Rerun recording (.rrd) of the run to this file (open it with the Rerun viewer
    /// 0.36.3: `pip install rerun-sdk==0.36.3`, then `rerun FILE`)
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
    /// Record the 3D scene at every K-th output sample (time series keep every sample);
    /// default: every sample, up to 2000 scene frames per run (a longer run is decimated to
    /// stay near 2000, and says so)
    #[arg(long, value_name = "K")]
    pub rrd_every: Option<usize>,
    /// Amplification of the elastic deformation in the `surface_amplified` entities (1: none)
    #[arg(long, value_name = "A", default_value_t = 100.0)]
    pub rrd_amplify: f64,
    /// Force-arrow scale [m/N] for every load kind (default: per kind, its typical magnitude
    /// over the run is a tenth of the machine's size; the info panel states each scale)
    #[arg(long, value_name = "M_PER_N")]
    pub rrd_force_scale: Option<f64>,
    /// Recording id (default: unique per run, so that recordings of one model open side by
    /// side; recordings given the same id merge into one in the viewer)
    #[arg(long, value_name = "ID")]
    pub rrd_id: Option<String>,
}

/// The one line a written recording gets on stderr, and its warnings.
pub fn report_recording(s: &flexcut_rerun::Summary) {
    let what = if s.modes > 0 && s.samples <= 1 { format!("{} modes", s.modes) } else { format!("{} frames, {} samples", s.frames, s.samples) };
    eprintln!("wrote {} ({what}, {:.1} MB, {:.2} s, recording id {})", s.path.display(), s.bytes as f64 / 1e6, s.seconds, s.id);
    for sc in &s.scales {
        eprintln!("  colour scale {}: {} .. {}", sc.quantity, flexcut_rerun::eng_as(sc.min, &sc.unit, sc.max), flexcut_rerun::eng_as(sc.max, &sc.unit, sc.max));
    }
    for w in &s.warnings {
        eprintln!("warning: recording: {w}");
    }
}

impl RrdArgs {
    /// The recording options, the flags checked; `every` is `--rrd-every` or 1 (a run of many
    /// samples chooses its own through `flexcut::simulation::RecordingRequest`).
    pub fn options(&self) -> Result<flexcut_rerun::Options> {
        let every = match self.rrd_every {
            Some(0) => bail!("--rrd-every 0: expected K >= 1 (every K-th output sample)"),
            k => k.unwrap_or(1),
        };
        if !(self.rrd_amplify.is_finite() && self.rrd_amplify > 0.0) {
            bail!("--rrd-amplify {}: expected a factor > 0", self.rrd_amplify);
        }
        if let Some(s) = self.rrd_force_scale {
            if !(s.is_finite() && s > 0.0) {
                bail!("--rrd-force-scale {s}: expected a scale > 0 m/N");
            }
        }
        if let Some(id) = &self.rrd_id {
            if id.trim().is_empty() {
                bail!("--rrd-id '{id}': expected a non-empty id");
            }
        }
        Ok(flexcut_rerun::Options { every, amplify: self.rrd_amplify, force_scale: self.rrd_force_scale, recording_id: self.rrd_id.clone(), ..Default::default() })
    }
}

/// Scene frames a recording holds by default: a 13 000-node flexible surface costs about
/// 0.4 MB a frame, so 2000 frames stay under a gigabyte.

#[derive(Args)]
struct SystemModesArgs {
    /// Model file (URDF with flexcut extension elements)
    model: PathBuf,
    /// Print JSON: frequencies_hz, damping_ratios, energy shares by body
    #[arg(long)]
    json: bool,
    /// Linearise at the assembled initial configuration instead of the static equilibrium
    #[arg(long, conflicts_with = "at_time")]
    at_start: bool,
    /// Linearise at this time [s] of a simulation of the model (started as the model says)
    #[arg(long)]
    at_time: Option<f64>,
    /// List (and record) only the modes up to this frequency [Hz]
    #[arg(long, value_name = "HZ")]
    fmax: Option<f64>,
    /// Frequency response: FROM_MARKER:dx,dy,dz:TO_MARKER:dx,dy,dz (acceleration per force)
    #[arg(long)]
    frf: Option<String>,
    /// Frequencies of the response: fmin,fmax,count [Hz] (log spaced)
    #[arg(long, default_value = "1,1000,200")]
    frf_range: String,
    /// Write the frequency response as CSV here
    #[arg(long)]
    frf_out: Option<PathBuf>,
    /// Plot the mode table (frequency per mode, labelled with the body holding most of its
    /// kinetic energy) to STEM.png and STEM.svg
    #[arg(long, value_name = "STEM")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    rrd: RrdArgs,
}

#[derive(Args, Clone)]
struct InputArgs {
    /// Mesh (.inp, .msh), imported matrices (.toml import description, or a CalculiX job.sti
    /// with job.mas, job.dof and job.inp next to it)
    input: PathBuf,
    /// Unit system of the input: si, mm-t-s (mm, tonne, s, MPa), mm (coordinates in mm, rest SI)
    #[arg(long, default_value = "si")]
    units: String,
    /// Material for solid elements without one (Gmsh meshes): steel, q235a, aluminium, or
    /// E=<Pa>,nu=<->,rho=<kg/m3>
    #[arg(long)]
    material: Option<String>,
    /// Fix all DOFs of the nodes of this set (repeatable); *BOUNDARY of a deck applies as well
    #[arg(long = "fix")]
    fix: Vec<String>,
    /// Ignore the *BOUNDARY conditions of the deck
    #[arg(long)]
    free: bool,
    /// Lumped (diagonal) mass instead of consistent mass
    #[arg(long)]
    lumped: bool,
    /// Read a deck's C3D8 as CalculiX does (plain 2x2x2 integration) instead of as Abaqus does
    /// (selectively reduced integration: the volumetric strain's element mean, B-bar)
    #[arg(long)]
    c3d8_full: bool,
}

#[derive(Args, Clone)]
struct SolverArgs {
    /// Number of modes
    #[arg(long, conflicts_with = "fmax")]
    modes: Option<usize>,
    /// All modes below this frequency [Hz]
    #[arg(long)]
    fmax: Option<f64>,
    /// Shift of the shift-invert operator, as a frequency [Hz] (sigma = -(2 pi f)^2); default 1 Hz
    #[arg(long)]
    shift_hz: Option<f64>,
    /// Lanczos block size
    #[arg(long, default_value_t = 8)]
    block: usize,
    /// Relative residual tolerance of the Lanczos iteration
    #[arg(long, default_value_t = 1e-10)]
    tol: f64,
    /// Fill-reducing ordering of the factor: best (the least predicted work of METIS, geometric
    /// nested dissection and AMD), or one of metis, geometric, amd
    #[arg(long, default_value = "best", value_parser = |s: &str| s.parse::<flexcut_reduce::OrderingChoice>())]
    ordering: flexcut_reduce::OrderingChoice,
}

#[derive(Args)]
struct ModesArgs {
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    solver: SolverArgs,
    /// Print JSON instead of a table
    #[arg(long)]
    json: bool,
    /// Write the mode shapes on the mesh surface as a Rerun recording (.rrd) to this file
    #[arg(long, value_name = "FILE")]
    rrd: Option<PathBuf>,
    /// Recording id (default: unique per run)
    #[arg(long, value_name = "ID", requires = "rrd")]
    rrd_id: Option<String>,
}

#[derive(Args)]
struct TransientArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Interface (a point to load or record), as `reduce --interface` takes it:
    /// SET[:rbe2|rbe3|node][@x,y,z], e.g. xmax:rbe2 (repeatable)
    #[arg(long = "interface", value_name = "SPEC")]
    interfaces: Vec<String>,
    /// Step load from t = 0 on an interface's reference point: NAME:fx,fy,fz[,mx,my,mz] [N, N m]
    /// (repeatable)
    #[arg(long = "load", value_name = "NAME:F")]
    loads: Vec<String>,
    /// Time step h [s]
    #[arg(long)]
    step: f64,
    /// Simulated time [s]
    #[arg(long)]
    duration: f64,
    /// Interface whose translations are written (repeatable; default: every interface)
    #[arg(long, value_name = "NAME")]
    record: Vec<String>,
    /// CSV of the recorded translations (time [s], NAME.ux [m], ...)
    #[arg(short, long, default_value = "transient.csv")]
    output: PathBuf,
    /// Print a JSON summary (DOFs, work counts, each record's final and peak translation)
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ReduceArgs {
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    solver: SolverArgs,
    /// Interface: SET[:rbe2|rbe3|node][@x,y,z | @#nodeid] (repeatable). Default coupling rbe2,
    /// default interface node: new node at the centroid of the set
    #[arg(long = "interface", required = false)]
    interfaces: Vec<String>,
    /// Orthonormalise the reduced basis (diagonal mass and stiffness, a frequency per coordinate)
    #[arg(long)]
    orthonormalize: bool,
    /// Modal damping ratio for all elastic modes (default: Adams default 1 %/10 %/100 % below
    /// 100 Hz / 1 kHz / above)
    #[arg(long)]
    damping: Option<f64>,
    /// Do not compute stress modes
    #[arg(long)]
    no_stress: bool,
    /// Also store the geometric stiffness of the unit inertia loads (array kg_inertia): stress
    /// stiffening of the body under its own centrifugal and acceleration loads in large motion
    /// (a spinning blade, a fast-swinging boom); the model uses it unless a body says
    /// geometric_stiffening="false"
    #[arg(long)]
    geometric_stiffness: bool,
    /// With --geometric-stiffness: an interface that holds the body while its inertia stress is
    /// computed (repeatable; default every interface). Name only the joints that carry the
    /// body's inertia: an interface kept for a sensor must not hold the tip of a spinning blade
    #[arg(long = "geometric-support", value_name = "INTERFACE")]
    geometric_support: Vec<String>,
    /// Output super-element file
    #[arg(short, long)]
    output: PathBuf,
    /// Print a JSON summary
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ImportReducedArgs {
    /// The plain map (.toml), Nastran punch (.pch/.bdf/.dat), Abaqus/CalculiX substructure (.mtx)
    /// or MBDyn file (.fem)
    input: PathBuf,
    /// plain, nastran, abaqus or mbdyn (default: from the extension)
    #[arg(long)]
    format: Option<String>,
    /// Nastran: a bulk-data file with the GRID cards of the interface grids (repeatable; the
    /// punch itself is searched first); Abaqus: the deck with the *NODE cards of the retained nodes
    #[arg(long = "coordinates", value_name = "FILE")]
    coordinates: Vec<PathBuf>,
    /// Abaqus: a node of the user element that carries generalized (modal) DOFs (repeatable;
    /// default: the nodes that no *NODE card of the deck places)
    #[arg(long = "generalized", value_name = "NODE")]
    generalized: Vec<i64>,
    /// Nastran: the stiffness matrix's DMIG name (default KAAX)
    #[arg(long)]
    stiffness_name: Option<String>,
    /// Nastran: the mass matrix's DMIG name (default MAAX)
    #[arg(long)]
    mass_name: Option<String>,
    /// Nastran: a rectangular DMIG (IFO 2) of the physical shapes per reduced coordinate (rows
    /// grid DOFs with GRID cards, columns the a-set), e.g. PHIGX: output nodes for markers and the
    /// surface
    #[arg(long)]
    shapes_name: Option<String>,
    /// Nastran, Abaqus: the file's units, si (default) or mm-t-s
    #[arg(long)]
    units: Option<String>,
    /// NAME=NODE: names an interface node (repeatable); for an MBDyn body it also chooses the
    /// interfaces (default every node of the file, named n<id>)
    #[arg(long = "interface", value_name = "NAME=NODE")]
    interfaces: Vec<String>,
    /// Modal damping ratio of every elastic mode (default: the file's damping matrix, else the
    /// Adams default 1 %/10 %/100 % below 100 Hz / 1 kHz / above)
    #[arg(long)]
    damping: Option<f64>,
    /// Output super-element file
    #[arg(short, long)]
    output: PathBuf,
    /// Print a JSON summary
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ExportArgs {
    /// The super-element file (.fxb)
    file: PathBuf,
    /// mbdyn (a .fem file) or plain (a directory)
    #[arg(long)]
    format: String,
    /// Output file (mbdyn) or directory (plain)
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args)]
struct InspectArgs {
    file: PathBuf,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct GenerateArgs {
    /// box or beam
    shape: String,
    /// Element type: tet4, tet10, hex8, hex8i, hex20 (box) ; beam elements for beam
    #[arg(long, default_value = "tet10")]
    elements: String,
    /// Size lx,ly,lz [m] (box) or length [m] (beam)
    #[arg(long)]
    size: String,
    /// Cells nx,ny,nz (box) or number of elements (beam)
    #[arg(long)]
    cells: String,
    /// Beam section: rect:a,b | circ:r | pipe:r,t  [m]
    #[arg(long, default_value = "rect:0.1,0.1")]
    section: String,
    /// Material: steel, q235a, aluminium or E=..,nu=..,rho=..
    #[arg(long, default_value = "steel")]
    material: String,
    /// Box only: the angle between its x and y edges [deg] (default 90, a rectangular box; 45
    /// makes NAFEMS FV22's rhombic plate); the y edges keep their length
    #[arg(long, value_name = "DEG")]
    skew: Option<f64>,
    /// Fix the nodes of a set with *BOUNDARY: SET (all DOFs, e.g. xmin) or SET:DOFS with DOFS
    /// a DOF 1-6 or a range (xmin_zmin:3 fixes u_z on that edge); repeatable
    #[arg(long, value_name = "SET[:DOFS]")]
    fix: Vec<String>,
    /// Append a CalculiX *FREQUENCY step with this many modes
    #[arg(long)]
    ccx_frequency: Option<usize>,
    #[arg(short, long)]
    output: PathBuf,
}

fn main() {
    // `flexcut ... | head` must end quietly when the pipe closes, as Unix tools do, instead of
    // panicking on the failed write (Rust ignores SIGPIPE by default)
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // the libraries' diagnostic trace (factorisations, Lanczos, Newton iterations) goes to
    // stderr when asked for; the libraries themselves never print
    if std::env::var_os("FLEXCUT_PROFILE").is_some() {
        flexcut_trace::install(Box::new(|l| eprintln!("{l}")));
    }
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Modes(a) => fe::run_modes(a),
        Command::Reduce(a) => fe::run_reduce(a),
        Command::Transient(a) => fe::run_transient(a),
        Command::Inspect(a) => fe::run_inspect(a),
        Command::ImportReduced(a) => fe::run_import_reduced(a),
        Command::Export(a) => fe::run_export(a),
        Command::Generate(a) => fe::run_generate(a),
        Command::Parameters => {
            print!("{}", flexcut::parameter_reference());
            Ok(())
        }
        Command::Simulate(a) => machine::simulate(a.model, a.duration, a.step, a.out, &a.rrd, &machine::Checkpoints { every: a.checkpoint_every, resume: a.resume }, a.format),
        Command::Equilibrium(a) => machine::equilibrium(a.model, a.json),
        Command::Validate(a) => validate::validate(a.cases, a.dir, a.report, a.fast, a.list, a.json),
        Command::Rainflow(a) => validate::rainflow(a.file, a.json),
        Command::Run(a) => run::run(a.dir, a.out, a.duration, a.rrd),
        Command::Study(a) => study::study(a.file, a.out, a.jobs, a.shard, a.wait, a.retry_failed, a.json),
        Command::Sweep(a) => {
            if !a.merge.is_empty() {
                sweep::merge(a.merge, a.out)
            } else {
                match a.model {
                    Some(m) => sweep::sweep(m, a.params, a.metrics, a.duration, a.out, a.shard, a.skip, a.json),
                    None => Err(anyhow::anyhow!("flexcut sweep needs a MODEL (or --merge SHARDS...)")),
                }
            }
        }
        Command::Post(a) => post::post(a.run, a.channels, a.report, a.nperseg, a.skip, a.allow_incomplete),
        Command::Fatigue(a) => post::fatigue(a.model, a.run, a.body, a.material, a.mean, a.top, a.skip, a.out, a.json, a.allow_incomplete),
        Command::SystemModes(a) => machine::system_modes(a.model, a.json, a.at_start, a.at_time, a.fmax, a.frf, a.frf_range, a.frf_out, a.plot, &a.rrd),
    };
    if let Err(e) = r {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

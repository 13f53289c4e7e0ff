//! The FE side: `modes` and `reduce` of a mesh or imported matrices, and super-element files.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;

use flexcut::fe_input::FeInput;
use flexcut::reduction::{EigenSettings, ModesRequest, Observers, ReduceRequest};
use flexcut_reduce::superelement::SuperElement as Fxb;

use crate::arrays::{matrix, vector};
use crate::errors;
use crate::progress::Callback;

/// The FE input as the CLI's input flags build it.
fn input(mesh: PathBuf, fix: Option<Vec<String>>, material: Option<String>, units: &str, free: bool, lumped: bool) -> FeInput {
    FeInput { path: mesh, units: units.to_string(), material, fix: fix.unwrap_or_default(), free, lumped, c3d8_full: false }
}

/// The eigen settings, the CLI's defaults where not given.
fn eigen(n: Option<usize>, fmax: Option<f64>, shift_hz: Option<f64>, block: Option<usize>, tol: Option<f64>) -> EigenSettings {
    let d = EigenSettings::default();
    EigenSettings { modes: n, fmax_hz: fmax, shift_hz, block: block.unwrap_or(d.block), tol: tol.unwrap_or(d.tol), ..d }
}

/// Runs `f` with the GIL released, notes collected and progress sent to the callback.
fn observed<T: Send>(py: Python<'_>, progress: Option<Bound<'_, PyAny>>, f: impl FnOnce(&mut Observers<'_>) -> T + Send) -> PyResult<(T, Vec<String>)> {
    let cb = Callback::new(progress);
    let (r, notes) = py.detach(|| {
        let mut notes = Vec::new();
        let mut note = |n: String| notes.push(n);
        let assembly = |done: usize, total: usize| cb.call(done as u64, total as u64, false);
        let r = f(&mut Observers { notes: &mut note, assembly: &assembly, solver: &cb });
        (r, notes)
    });
    if let Some(e) = cb.take_error() {
        return Err(e);
    }
    emit_notes(py, &notes)?;
    Ok((r, notes))
}

fn emit_notes(py: Python<'_>, notes: &[String]) -> PyResult<()> {
    crate::emit_warnings(py, notes)
}

/// The lowest natural modes of an FE component.
///
/// Reads `mesh` (Abaqus .inp, Gmsh .msh, or an import description .toml / CalculiX .sti of
/// exported matrices), fixes the node sets in `fix`, and solves for `n` modes or all modes
/// below `fmax` [Hz] (10 by default, or the deck's *FREQUENCY) with the shift-invert block
/// Lanczos solver and its Sturm check, exactly as `flexcut modes` does. `material` is a name
/// (steel, q235a, aluminium) or "E=..,nu=..,rho=.." in SI units; `units` the mesh's unit
/// system (si, mm-t-s, mm). `rrd` writes a Rerun recording of the shapes on the mesh surface.
/// `progress(phase, done, total)` is called while it runs.
#[pyfunction]
#[pyo3(signature = (mesh, *, fix = None, n = None, fmax = None, material = None, units = "si", free = false, lumped = false, shift_hz = None, block = None, tol = None, rrd = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn modes(
    py: Python<'_>,
    mesh: PathBuf,
    fix: Option<Vec<String>>,
    n: Option<usize>,
    fmax: Option<f64>,
    material: Option<String>,
    units: &str,
    free: bool,
    lumped: bool,
    shift_hz: Option<f64>,
    block: Option<usize>,
    tol: Option<f64>,
    rrd: Option<PathBuf>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Modes> {
    let req = ModesRequest { input: input(mesh, fix, material, units, free, lumped), eigen: eigen(n, fmax, shift_hz, block, tol), surface: rrd.is_some() };
    let (r, _) = observed(py, progress, |obs| flexcut::reduction::modes(&req, obs))?;
    let r = r.map_err(errors::reduction)?;
    let mut phases = r.phases.clone();
    let recording = match &rrd {
        Some(p) => {
            let t = std::time::Instant::now();
            let s = py.detach(|| flexcut::reduction::modes_recording(p, None, &r)).map_err(|e| errors::io("cannot write the recording", p, e))?;
            phases.add("recording", t);
            Some(s)
        }
        None => None,
    };
    let json = r.json(recording.as_ref(), &phases);
    let shapes = r.node_shapes();
    let sys = &r.system;
    let n_nodes = sys.mesh.coords.len();
    Ok(Modes { json, frequencies: r.frequencies_hz.clone(), shapes: shapes.iter().flat_map(|m| m.iter().flatten().copied()).collect(), n_nodes, node_ids: sys.mesh.node_ids.clone(), node_coords: sys.mesh.coords.iter().flatten().copied().collect() })
}

/// The natural modes of an FE component (`flexcut.modes`).
#[pyclass(module = "flexcut", frozen)]
pub(crate) struct Modes {
    json: serde_json::Value,
    frequencies: Vec<f64>,
    /// mode-major: [mode][node][xyz]
    shapes: Vec<f64>,
    n_nodes: usize,
    node_ids: Vec<u64>,
    node_coords: Vec<f64>,
}

#[pymethods]
impl Modes {
    /// Natural frequencies f [Hz], ascending.
    #[getter]
    fn frequencies<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, &self.frequencies)
    }
    /// Eigenvalues lambda = omega^2 [rad^2/s^2].
    #[getter]
    fn eigenvalues<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_vector(py, &self.json["eigenvalues"])
    }
    /// Relative residuals ||K x - lambda M x|| / ||K x|| per mode [-].
    #[getter]
    fn residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_vector(py, &self.json["residuals"])
    }
    /// The Sturm check: count_below, found_below, shift [rad^2/s^2], passed.
    #[getter]
    fn sturm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::from_json(py, &self.json["sturm"])
    }
    /// The mode shapes as node translations, shape (modes, nodes, 3), M-normalised [m per
    /// unit modal coordinate]; fixed nodes are zero.
    #[getter]
    fn shapes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::arrays::array(py, &[self.frequencies.len(), self.n_nodes, 3], self.shapes.clone())
    }
    /// The mesh's node ids, in the order of the shapes' node axis.
    #[getter]
    fn node_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        crate::arrays::ints(py, &self.node_ids)
    }
    /// Node coordinates [m], shape (nodes, 3).
    #[getter]
    fn node_coords<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, self.n_nodes, 3, self.node_coords.clone())
    }
    /// Independent DOFs of the solved system [-].
    #[getter]
    fn n_dofs(&self) -> u64 {
        self.json["n_dofs"].as_u64().unwrap_or(0)
    }
    /// Total mass [kg].
    #[getter]
    fn mass(&self) -> f64 {
        self.json["mass_kg"].as_f64().unwrap_or(f64::NAN)
    }
    /// Everything `flexcut modes --json` prints (frequencies, eigenvalues, residuals, Sturm
    /// check, solver statistics, timings, source), as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::from_json(py, &self.json)
    }
    fn __len__(&self) -> usize {
        self.frequencies.len()
    }
    fn __repr__(&self) -> String {
        let mut s = format!("<flexcut.Modes: {} modes of {} DOFs, mass {:.6} kg>\n", self.frequencies.len(), self.n_dofs(), self.mass());
        s.push_str(&format!("{:>5}  {:>16}  {:>12}\n", "mode", "frequency [Hz]", "residual"));
        let res = self.json["residuals"].as_array().cloned().unwrap_or_default();
        for (i, f) in self.frequencies.iter().enumerate() {
            s.push_str(&format!("{:>5}  {:>16.6}  {:>12.2e}\n", i + 1, f, res.get(i).and_then(|r| r.as_f64()).unwrap_or(f64::NAN)));
        }
        let st = &self.json["sturm"];
        let shift = st["shift"].as_f64().unwrap_or(f64::NAN);
        s.push_str(&format!("Sturm check: {} eigenvalues below {:.6} Hz, {} found: {}", st["count_below"], flexcut_reduce::eigen::lambda_to_hz(shift), st["found_below"], if st["passed"] == true { "passed" } else { "FAILED" }));
        s
    }
}

fn json_vector<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let x: Vec<f64> = v.as_array().map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect()).unwrap_or_default();
    Ok(vector(py, &x))
}

/// A Craig–Bampton super-element of an FE component.
///
/// `interfaces` are as `flexcut reduce --interface` takes them ("NAME:rbe2@x,y,z",
/// "NAME:rbe3@SET", "NAME:node@ID", ...); `modes` fixed-interface modes (10 by default) or all
/// below `fmax` [Hz]. `output` is the .fxb file to write (None: none is kept; `.write(path)`
/// writes it later). `damping` is the modal damping ratio [-], `stress_modes` whether stress
/// modes are kept (needed by fatigue and stress sensors); `geometric_stiffness` stores the stress
/// stiffening of the inertia loads, with the interfaces `geometric_support` (None: all) held.
#[pyfunction]
#[pyo3(signature = (mesh, interfaces, *, modes = None, fmax = None, fix = None, material = None, units = "si", free = false, lumped = false, orthonormalize = false, damping = None, stress_modes = true, geometric_stiffness = false, geometric_support = None, output = None, shift_hz = None, block = None, tol = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn reduce(
    py: Python<'_>,
    mesh: PathBuf,
    interfaces: Vec<String>,
    modes: Option<usize>,
    fmax: Option<f64>,
    fix: Option<Vec<String>>,
    material: Option<String>,
    units: &str,
    free: bool,
    lumped: bool,
    orthonormalize: bool,
    damping: Option<f64>,
    stress_modes: bool,
    geometric_stiffness: bool,
    geometric_support: Option<Vec<String>>,
    output: Option<PathBuf>,
    shift_hz: Option<f64>,
    block: Option<usize>,
    tol: Option<f64>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<SuperElement> {
    // without an output the library writes into a temporary directory, removed on return
    let tmp = match &output {
        Some(_) => None,
        None => Some(tempfile::tempdir().map_err(|e| errors::io("cannot create a temporary directory in", &std::env::temp_dir(), e))?),
    };
    let out = output.clone().unwrap_or_else(|| tmp.as_ref().map(|t| t.path().join("superelement.fxb")).unwrap_or_default());
    let req = ReduceRequest {
        input: input(mesh, fix, material, units, free, lumped),
        eigen: eigen(modes, fmax, shift_hz, block, tol),
        interfaces,
        orthonormalize,
        damping,
        stress_modes,
        geometric_stiffness,
        geometric_support: geometric_support.unwrap_or_default(),
        output: out,
    };
    let (r, _) = observed(py, progress, |obs| flexcut::reduction::reduce(&req, obs))?;
    let r = r.map_err(errors::reduction)?;
    let stats = serde_json::json!({"n_boundary": r.stats.n_boundary, "n_modes": r.stats.n_modes, "bytes": r.bytes, "timings_s": r.phases.map()});
    Ok(SuperElement { se: r.superelement, path: output, stats: Some(stats) })
}

/// A super-element reduced by another code (`flexcut import-reduced`): a Nastran DMIG punch,
/// an MBDyn `.fem` or the plain `body.toml`; `format` "plain", "nastran" or "mbdyn" (None: from
/// the extension); `interfaces` "NAME=NODE" names (MBDyn: chooses) interface nodes;
/// `coordinates`, `stiffness_name`, `mass_name`, `shapes_name`, `units` for a punch (`coordinates`,
/// `units` and `generalized`, the nodes of the generalized DOFs, for an Abaqus `.mtx`); `damping` the modal damping
/// ratio [-] (None: the file's, else the Adams default). Checked as the command line checks it;
/// `output` writes the .fxb.
#[pyfunction]
#[pyo3(signature = (path, *, format = None, interfaces = None, coordinates = None, stiffness_name = None, mass_name = None, shapes_name = None, units = None, generalized = None, damping = None, output = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn import_reduced(
    py: Python<'_>,
    path: PathBuf,
    format: Option<String>,
    interfaces: Option<Vec<String>>,
    coordinates: Option<Vec<PathBuf>>,
    stiffness_name: Option<String>,
    mass_name: Option<String>,
    shapes_name: Option<String>,
    units: Option<String>,
    generalized: Option<Vec<i64>>,
    damping: Option<f64>,
    output: Option<PathBuf>,
) -> PyResult<SuperElement> {
    use flexcut::exchange::{ImportRequest, ReducedFormat, import_reduced};
    let format = format.as_deref().map(ReducedFormat::parse).transpose().map_err(errors::reduce)?;
    let req = ImportRequest { input: path, format, coordinates: coordinates.unwrap_or_default(), generalized: generalized.unwrap_or_default(), stiffness_name, mass_name, shapes_name, units, interfaces: interfaces.unwrap_or_default(), damping };
    let (se, report) = py.detach(|| import_reduced(&req)).map_err(errors::reduce)?;
    if let Some(p) = &output {
        py.detach(|| se.write(p)).map_err(|e| errors::io("cannot write", p, e))?;
    }
    let stats = serde_json::json!({"rigid_residual": report.rigid_residual, "notes": report.notes});
    Ok(SuperElement { se, path: output, stats: Some(stats) })
}

/// A Craig–Bampton super-element (.fxb): its manifest and named arrays.
#[pyclass(module = "flexcut", frozen)]
pub(crate) struct SuperElement {
    se: Fxb,
    path: Option<PathBuf>,
    stats: Option<serde_json::Value>,
}

fn read_fxb(path: &Path) -> PyResult<Fxb> {
    Fxb::read(path).map_err(|e| errors::InputError::new_err(format!("{}: {e}", path.display())))
}

#[pymethods]
impl SuperElement {
    /// Reads a super-element file (.fxb), checking every array's shape and content.
    #[staticmethod]
    fn read(py: Python<'_>, path: PathBuf) -> PyResult<SuperElement> {
        let se = py.detach(|| read_fxb(&path))?;
        Ok(SuperElement { se, path: Some(path), stats: None })
    }
    /// Writes the super-element to `path` (atomically: a temporary name, then renamed).
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.se.write(&path)).map_err(|e| errors::io("cannot write", &path, e))
    }
    /// Writes the body for another code: `format` "mbdyn" (the .fem file `path`) or "plain" (the
    /// directory `path` with body.toml); returns the files written.
    fn export(&self, py: Python<'_>, format: &str, path: PathBuf) -> PyResult<Vec<PathBuf>> {
        let f = flexcut::exchange::ExportFormat::parse(format).map_err(errors::reduce)?;
        py.detach(|| flexcut::exchange::export(&self.se, f, &path)).map_err(errors::reduce)
    }
    /// What an imported body's data is exact in and what was approximated (empty for flexcut's
    /// own reductions).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.se.manifest.notes.clone()
    }
    /// The file it was read from or written to by `reduce` (None for a reduction kept in memory).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }
    /// The names of its arrays (docs/superelement-file.md says what each holds).
    #[getter]
    fn arrays(&self) -> Vec<String> {
        self.se.arrays.keys().cloned().collect()
    }
    /// The array `name` as numpy (float64, int64, uint32 or uint8, in its stored shape).
    fn array<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let a = self.se.arrays.get(name).ok_or_else(|| errors::InputError::new_err(format!("array '{name}': the super-element has none of that name (it has {})", self.arrays().join(", "))))?;
        crate::arrays::of_data(py, &a.shape, &a.data)
    }
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, name)
    }
    /// The reduced stiffness matrix K_r [N/m, N, N m] over the reduced coordinates.
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "k_r")
    }
    /// The reduced mass matrix M_r [kg, kg m, kg m^2] over the reduced coordinates.
    #[getter]
    fn mass_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "m_r")
    }
    /// Fixed-interface natural frequencies [Hz].
    #[getter]
    fn fixed_interface_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "fixed_interface_hz")
    }
    /// Free-free natural frequencies of the reduced body [Hz].
    #[getter]
    fn modal_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, "modal_hz")
    }
    /// Reduced coordinates: interface DOFs plus fixed-interface modes [-].
    #[getter]
    fn n_reduced(&self) -> usize {
        self.se.n_reduced()
    }
    /// Mass properties: mass [kg], solid volume [m^3], centre of mass [m], inertia about the
    /// origin and the centre of mass [kg m^2].
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.manifest_part(py, "mass")
    }
    /// The interfaces: name, node, coupling, position [m], first coordinate, coordinates.
    #[getter]
    fn interfaces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.manifest_part(py, "interfaces")
    }
    /// The whole manifest (format, units, source, reduction, interfaces, mass, arrays).
    #[getter]
    fn manifest<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.se.manifest).map_err(|e| errors::Error::new_err(format!("internal: manifest JSON: {e}")))?;
        crate::from_json(py, &v)
    }
    /// The reduction's statistics (interface DOFs, modes, bytes, timings) when made by
    /// `flexcut.reduce`, else None.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.stats.as_ref().map(|s| crate::from_json(py, s)).transpose()
    }
    fn __repr__(&self) -> String {
        let m = &self.se.manifest;
        let names: Vec<&str> = m.interfaces.iter().map(|i| i.name.as_str()).collect();
        format!("<flexcut.SuperElement: {} interface DOFs + {} modes, mass {:.6} kg, interfaces {}>", m.reduction.n_boundary, m.reduction.n_modes, m.mass.mass, names.join(", "))
    }
}

impl SuperElement {
    fn manifest_part<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.se.manifest).map_err(|e| errors::Error::new_err(format!("internal: manifest JSON: {e}")))?;
        crate::from_json(py, &v[key])
    }
}

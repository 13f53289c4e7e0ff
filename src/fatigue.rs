//! Fatigue of a flexible body over a run (study 002's assessment of the gyration platform):
//! at every output node with a solid stress, the stress tensor from the run's modal coordinates
//! and the super-element's stress modes (`FlexData::stress_at`), its signed von Mises history,
//! the ASTM E1049-85 rainflow count, and Miner's damage with the material's S-N curve and the
//! chosen mean-stress correction (`flexcut_post::fatigue`).

use flexcut_model::flexible::FlexData;
use flexcut_post::fatigue::{self, FatigueMaterial, MeanStress};
use flexcut_post::{rainflow, stress};
use rayon::prelude::*;

/// One output node's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct NodeLife {
    /// index into the super-element's output nodes
    pub index: usize,
    /// the mesh's node id
    pub node: i64,
    /// position in the body frame [m]
    pub position: [f64; 3],
    /// largest von Mises stress over the history [Pa] and the sample it occurs at
    pub max_von_mises_pa: f64,
    /// the sample of that maximum
    pub max_at_sample: usize,
    /// Miner damage of one pass of the history [-]
    pub damage: f64,
}

impl NodeLife {
    /// Life in repeats of the analysed history [-] (infinite without damage).
    pub fn life_repeats(&self) -> f64 {
        fatigue::life(self.damage)
    }
}

/// Why a fatigue assessment cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum FatigueError {
    /// the super-element has no stress modes (its file)
    #[error("the super-element {0} has no stress modes (reduce it with stress modes)")]
    NoStressModes(String),
    /// the histories do not match the body's modes
    #[error("{got} modal coordinate histories given, the body has {want} modes")]
    Coordinates {
        /// histories given
        got: usize,
        /// modes of the body
        want: usize,
    },
    /// the model file
    #[error(transparent)]
    Model(#[from] flexcut_model::ModelError),
    /// a body, material or option that does not fit (which and why)
    #[error("{0}")]
    Input(String),
    /// the run's outputs
    #[error(transparent)]
    Outputs(#[from] crate::outputs::OutputsError),
    /// the material table or the life map
    #[error(transparent)]
    Post(#[from] flexcut_post::PostError),
    /// a result file
    #[error(transparent)]
    Write(#[from] flexcut_fxb::FxbError),
    /// the output directory
    #[error("cannot create {}: {err}", .path.display())]
    Io {
        /// the directory
        path: std::path::PathBuf,
        /// the OS error
        err: std::io::Error,
    },
    /// two histories of different lengths (their sample counts)
    #[error("the modal coordinate histories have different lengths ({0} and {1} samples)")]
    Lengths(usize, usize),
}

/// The fatigue result at every output node with a stress of `f`, for the modal coordinate
/// histories `q` (one slice per mode, all of one length: the samples to assess), in parallel
/// over the nodes.
pub fn node_lives(f: &FlexData, q: &[&[f64]], material: &FatigueMaterial, mean: MeanStress) -> Result<Vec<NodeLife>, FatigueError> {
    if f.stress_modes.is_empty() || f.stress_kind.iter().all(|&k| k == 0) {
        return Err(FatigueError::NoStressModes(f.file.clone()));
    }
    if q.len() != f.n {
        return Err(FatigueError::Coordinates { got: q.len(), want: f.n });
    }
    let samples = q.first().map(|c| c.len()).unwrap_or(0);
    if let Some(c) = q.iter().find(|c| c.len() != samples) {
        return Err(FatigueError::Lengths(samples, c.len()));
    }
    let nodes: Vec<usize> = (0..f.node_ids.len()).filter(|&i| f.stress_kind[i] != 0).collect();
    Ok(nodes.par_iter().map(|&nd| node_life(f, q, samples, nd, material, mean)).collect())
}

/// One node: signed von Mises history -> rainflow -> damage; peak von Mises and its sample.
fn node_life(f: &FlexData, q: &[&[f64]], samples: usize, nd: usize, material: &FatigueMaterial, mean: MeanStress) -> NodeLife {
    let mut svm = Vec::with_capacity(samples);
    let (mut vmax, mut kmax) = (0.0f64, 0usize);
    let mut qi = vec![0.0; q.len()];
    for j in 0..samples {
        qi.iter_mut().zip(q).for_each(|(v, qk)| *v = qk[j]);
        let s = f.stress_at(&qi, nd);
        let v = stress::von_mises(&s);
        if v > vmax {
            vmax = v;
            kmax = j;
        }
        svm.push(stress::signed_von_mises(&s));
    }
    let cycles = rainflow::count(&svm);
    NodeLife { index: nd, node: f.node_ids[nd], position: f.node_coords[nd], max_von_mises_pa: vmax, max_at_sample: kmax, damage: fatigue::damage(&cycles, &material.curve, material.s_u, mean) }
}

/// What to assess.
#[derive(Debug, Clone)]
pub struct FatigueOptions {
    /// the model file
    pub model: std::path::PathBuf,
    /// a run directory of it, or its outputs.csv
    pub run: std::path::PathBuf,
    /// the flexible body
    pub body: String,
    /// a built-in material (`flexcut_post::fatigue::materials`)
    pub material: String,
    /// `goodman` or `none`
    pub mean: String,
    /// nodes listed in the summary (lowest lives and highest stresses)
    pub top: usize,
    /// start of the analysed window [s] after the record's start
    pub skip: f64,
    /// where the results go (None: `fatigue/` next to outputs.csv)
    pub out: Option<std::path::PathBuf>,
    /// accept the outputs of a run that did not complete
    pub allow_incomplete: bool,
}

/// A body's fatigue over a run, as written to fatigue.json.
#[derive(Debug, Clone)]
pub struct FatigueReport {
    /// every node, as in fatigue.csv
    pub nodes: Vec<NodeLife>,
    /// the `top` nodes of lowest life, most damaged first
    pub lowest_life: Vec<NodeLife>,
    /// the analysed span [s]
    pub duration_s: f64,
    /// fatigue.json's content
    pub summary: serde_json::Value,
    /// the output directory (fatigue.csv, fatigue.json, life_map.png/.svg)
    pub dir: std::path::PathBuf,
    /// the material used
    pub material: FatigueMaterial,
    /// outputs.csv read
    pub csv: std::path::PathBuf,
}

/// The fatigue of `o.body` over the run `o.run`: damage and life per node, hot spots, a life
/// map, written to `fatigue.csv`, `fatigue.json` and `life_map.png/.svg`.
pub fn assess(o: &FatigueOptions) -> Result<FatigueReport, FatigueError> {
    use crate::outputs::{Csv, check_complete, csv_of, skip_index};
    let model = crate::load_model(&o.model)?;
    let body = &o.body;
    let b = model.body_index(body).ok_or_else(|| FatigueError::Input(format!("body '{body}': {} has no body of that name (bodies: {})", o.model.display(), model.bodies.iter().map(|b| b.name.as_str()).collect::<Vec<_>>().join(", "))))?;
    let f = model.bodies[b].flex().ok_or_else(|| FatigueError::Input(format!("body '{body}' is rigid: fatigue needs a flexible body with stress modes")))?;
    if f.stress_modes.is_empty() || f.stress_kind.iter().all(|&k| k == 0) {
        return Err(FatigueError::NoStressModes(f.file.clone()));
    }
    let mat = fatigue::material(&o.material)?;
    let corr = match o.mean.as_str() {
        "goodman" => MeanStress::Goodman,
        "none" => MeanStress::None,
        m => return Err(FatigueError::Input(format!("mean '{m}': expected goodman or none"))),
    };
    let csv_path = csv_of(&o.run);
    check_complete(&csv_path, o.allow_incomplete)?;
    let csv = Csv::read(&csv_path)?;
    // the body's modal coordinates: a modal sensor's columns, or the default sensor's
    let sensor = model.sensors.iter().find(|s| matches!(s.kind, flexcut_model::SensorKind::Modal { body } if body == b)).map(|s| s.name.clone()).unwrap_or_else(|| format!("{body}.modal"));
    let q: Vec<&[f64]> = (0..f.n)
        .map(|k| {
            let name = format!("{sensor}.q{} [-]", k + 1);
            csv.column(&name).ok_or_else(|| FatigueError::Input(format!("{}: no column '{name}': record the body's modal coordinates with <flexcut:sensor type=\"modal\" link=\"{body}\"/>", csv_path.display())))
        })
        .collect::<Result<_, _>>()?;
    let t_all = csv.time();
    let start = skip_index(t_all, o.skip, &csv_path)?;
    let time = &t_all[start..];
    let duration = time[time.len() - 1] - time[0];
    if !(duration > 0.0) {
        return Err(FatigueError::Input(format!("{}: after skipping {} s no time span is left", csv_path.display(), o.skip)));
    }
    let q_run: Vec<&[f64]> = q.iter().map(|c| &c[start..]).collect();
    let nodes = node_lives(f, &q_run, &mat, corr)?;
    let dir = o.out.clone().unwrap_or_else(|| csv_path.parent().unwrap_or(std::path::Path::new(".")).join("fatigue"));
    let mut csv_out = String::from("node,x [m],y [m],z [m],max von Mises [Pa],time of max [s],damage [-],life [repeats],life [s]\n");
    for n in &nodes {
        let c = n.position;
        csv_out.push_str(&format!("{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}\n", n.node, c[0], c[1], c[2], n.max_von_mises_pa, time[n.max_at_sample], n.damage, n.life_repeats(), duration * n.life_repeats()));
    }
    std::fs::create_dir_all(&dir).map_err(|err| FatigueError::Io { path: dir.clone(), err })?;
    flexcut_fe::write_atomic(&dir.join("fatigue.csv"), csv_out.as_bytes())?;
    let mut by_life: Vec<&NodeLife> = nodes.iter().collect();
    // most damaged first; undamaged nodes by their peak stress
    by_life.sort_by(|a, b| b.damage.total_cmp(&a.damage).then(b.max_von_mises_pa.total_cmp(&a.max_von_mises_pa)));
    let mut by_peak: Vec<&NodeLife> = nodes.iter().collect();
    by_peak.sort_by(|a, b| b.max_von_mises_pa.total_cmp(&a.max_von_mises_pa));
    let hot: Vec<stress::HotSpot> = by_peak.iter().take(o.top).map(|n| stress::HotSpot { node: n.node, position: n.position, max_von_mises: n.max_von_mises_pa, time: time[n.max_at_sample] }).collect();
    let coords: Vec<[f64; 3]> = nodes.iter().map(|n| n.position).collect();
    // life map: nodes in the body's x-y plane coloured by log10 of life in repeats
    let lives: Vec<f64> = nodes.iter().map(NodeLife::life_repeats).collect();
    let map = life_map(&dir.join("life_map"), &format!("{body}: fatigue life (log10 repeats of the history), x-y projection"), &coords, &lives)?;
    let worst: Vec<_> =
        by_life.iter().take(o.top).map(|n| serde_json::json!({"node": n.node, "position_m": n.position, "damage": n.damage, "life_repeats": n.life_repeats(), "life_s": duration * n.life_repeats(), "max_von_mises_pa": n.max_von_mises_pa})).collect();
    let max_vm = by_peak.first().map(|n| n.max_von_mises_pa).unwrap_or(0.0);
    let summary = serde_json::json!({"model": o.model, "run": csv_path, "body": body, "material": mat, "mean_stress": o.mean, "duration_s": duration, "skip_s": o.skip, "nodes": nodes.len(), "max_von_mises_pa": max_vm, "lowest_life": worst, "hot_spots": hot, "life_map": map});
    flexcut_fe::write_atomic(&dir.join("fatigue.json"), serde_json::to_string_pretty(&summary).unwrap_or_default().as_bytes())?;
    let lowest_life = by_life.iter().take(o.top).map(|n| (*n).clone()).collect();
    Ok(FatigueReport { nodes, lowest_life, duration_s: duration, summary, dir, material: mat, csv: csv_path })
}

/// A scatter of nodes (x-y projection) coloured by log10 life, PNG and SVG.
fn life_map(stem: &std::path::Path, title: &str, coords: &[[f64; 3]], life: &[f64]) -> Result<Vec<std::path::PathBuf>, FatigueError> {
    // plotted as one series per life decade so the legend reads as a colour scale
    let finite: Vec<f64> = life.iter().filter(|l| l.is_finite()).map(|l| l.log10()).collect();
    let lo = finite.iter().cloned().fold(f64::INFINITY, f64::min).floor();
    let hi = finite.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil();
    let mut series: Vec<flexcut_post::plot::Series> = Vec::new();
    if lo.is_finite() {
        let mut d = lo;
        while d < hi.max(lo + 1.0) {
            let pts: Vec<usize> = (0..coords.len()).filter(|&i| life[i].is_finite() && life[i].log10() >= d && life[i].log10() < d + 1.0).collect();
            if !pts.is_empty() {
                series.push(flexcut_post::plot::Series { label: format!("1e{d:.0} - 1e{:.0}", d + 1.0), x: pts.iter().map(|&i| coords[i][0]).collect(), y: pts.iter().map(|&i| coords[i][1]).collect() });
            }
            d += 1.0;
        }
    }
    let inf: Vec<usize> = (0..coords.len()).filter(|&i| life[i].is_infinite()).collect();
    let grey = !inf.is_empty();
    if grey {
        series.push(flexcut_post::plot::Series { label: "no damage".into(), x: inf.iter().map(|&i| coords[i][0]).collect(), y: inf.iter().map(|&i| coords[i][1]).collect() });
    }
    Ok(flexcut_post::plot::scatter(stem, title, "x [m]", "y [m]", &series, grey)?)
}

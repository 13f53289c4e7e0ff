//! Rerun `.rrd` recordings of flexcut runs, written with the rerun SDK's file sink (no viewer,
//! no network). This is the only crate that depends on rerun.
//!
//! Entity paths (all positions in metres, world frame z-up; every path built part by part,
//! never from a string with `/` inside one part):
//! - `machine/bodies/<body>`: the body frame (Transform3D per frame); its children are in body
//!   coordinates: `visual/<i>` (URDF visuals) and, for flexible bodies, `surface` (the FE
//!   surface triangulation deformed by the modal coordinates at true scale, coloured by the
//!   recovered von Mises stress on one fixed scale over the run), `surface_amplified` (the
//!   elastic deformation multiplied by the amplification factor stated in `info`, coloured by
//!   its magnitude), `outline` (the undeformed surface's feature edges, faint) and `interfaces`
//!   (the interface nodes, labelled, moved by their own shape rows). Vertex j of a surface is
//!   output node j in order of first use by the triangles, see `Surface`.
//! - `machine/joints/<joint>`: the joint's parent-marker frame (axes);
//!   `machine/reactions/<joint>`: the reaction force on its child marker (arrow, labelled).
//! - `machine/elements/<element>/<item>`: what each force element draws (cylinders as lines
//!   coloured by force with their force arrows, picks and their force vectors, the head's
//!   resultant, the rock face as it is carved, track rollers with contact forces, the ground).
//!   Arrows have one length scale per load kind, stated in `info`.
//! - `series/<sensor>/<unit>/<channel>`: every output channel of the run (the CSV columns)
//!   on the `sim_time` timeline, grouped by unit (`series_path`); `modal/<body>/q<k>`: modal
//!   coordinates, named by mode and frequency; `stress/<body>/peak_mises`: the peak surface
//!   stress per frame; `solver/<unit>/<quantity>`: mean step size, Newton iterations and
//!   rejected steps per output interval.
//! - `modes/<n>/...`: system or component modes, each animated over one period on the
//!   `mode_phase` timeline, with `modes/<n>/label` giving frequency, the damped mode of the
//!   same shape, energy shares and whether the mode is above the reduction's range.
//! - `legend/<k>/bar`, `legend/<k>/ticks`: a colour bar per colour scale, with values.
//! - `info`: a text document with the model, the colour scales with their values, the
//!   force-arrow scales and the amplification factor.
//!
//! Each recording has its own id (unique per run unless `Options::recording_id` names one) and
//! a name, so that recordings of one model open side by side in one viewer.

mod blueprint;
mod colour;
mod component;
pub mod read;
mod recording;
mod surface;

use std::path::PathBuf;

use rerun::{EntityPath, EntityPathPart};

pub use colour::{ColourMap, Scale, colour_div, colour_seq, display_unit, eng, eng_as, split_unit};
pub use component::{ComponentMode, component_modes};
pub use recording::{Recording, mode_tab_names};
pub use surface::{Surface, feature_edges, interface_positions};

/// The timeline of simulation time [s].
pub const SIM_TIME: &str = "sim_time";
/// The timeline of mode animations (frame index within one period).
pub const MODE_PHASE: &str = "mode_phase";

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    /// the file cannot be created or finished
    #[error("{path}: cannot write the recording: {msg}")]
    Write {
        /// the .rrd file
        path: PathBuf,
        /// why
        msg: String,
    },
    /// the SDK refused a logged item
    #[error("recording {path}: {msg}")]
    Log {
        /// the .rrd file
        path: PathBuf,
        /// what and why
        msg: String,
    },
}

/// What to record and how.
#[derive(Debug, Clone)]
pub struct Options {
    /// record the 3D scene at every k-th output sample (time series always get every sample)
    pub every: usize,
    /// record changing element meshes (the carved rock face) at every k-th scene frame: a
    /// fine face mesh at every frame would dominate the file
    pub mesh_every: usize,
    /// A, the factor on the elastic deformation in `surface_amplified` [-] (1: that entity is
    /// not written)
    pub amplify: f64,
    /// force-arrow scale [m/N] for every load kind; None: per kind, the kind's typical
    /// magnitude over the run (90th percentile) is a tenth of the machine's size
    pub force_scale: Option<f64>,
    /// frames per period of a mode animation
    pub mode_frames: usize,
    /// the recording id; None: unique per run (model, command, time, process)
    pub recording_id: Option<String>,
}

impl Default for Options {
    fn default() -> Self {
        Self { every: 1, mesh_every: 10, amplify: 100.0, force_scale: None, mode_frames: 24, recording_id: None }
    }
}

/// One colour scale of a recording, in SI units.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ScaleSummary {
    /// with the display unit, e.g. "von Mises stress [MPa]"
    pub quantity: String,
    /// the bottom of the scale (SI unit)
    pub min: f64,
    /// the top of the scale (SI unit)
    pub max: f64,
    /// the SI unit of `min` and `max`
    pub unit: String,
}

/// What was written.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// the .rrd file
    pub path: PathBuf,
    /// the recording id (the viewer merges recordings of one id)
    pub id: String,
    /// file size [bytes]
    pub bytes: u64,
    /// scene frames written on the `sim_time` timeline
    pub frames: usize,
    /// samples of each time series
    pub samples: usize,
    /// modes written
    pub modes: usize,
    /// wall time spent building and writing the recording [s]
    pub seconds: f64,
    /// the fixed colour scales
    pub scales: Vec<ScaleSummary>,
    /// what could not be recorded (e.g. a visual mesh format rerun does not read)
    pub warnings: Vec<String>,
}

/// An entity path from its parts, each escaped as one part.
pub(crate) fn ep(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

/// An entity path part made of letters, digits and `_` only: "m/s^2" -> "m_per_s2".
pub(crate) fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        match c {
            '/' => out.push_str("_per_"),
            ' ' | '.' | '-' => out.push('_'),
            c if c.is_ascii_alphanumeric() || c == '_' => out.push(c),
            _ => {}
        }
    }
    out
}

/// Where a run's output channel ("head.fx [N]", "cut.p12.Z [N]") is recorded:
/// `series/<sensor>/<unit>/<channel>` ("series/head/N/fx"); per-item channels such as a
/// pick's go under `series/<sensor>/items_<unit>/<item.quantity>` so that they get a view of
/// their own and do not flatten the sensor's other curves.
pub fn series_path(channel: &str) -> EntityPath {
    let (sensor, rest) = channel.split_once('.').unwrap_or(("value", channel));
    let (name, unit) = colour::split_unit(rest);
    let u = recording::unit_slug(unit);
    let group = if name.contains('.') { format!("items_{u}") } else { u };
    ep(&["series", sensor, &group, name])
}

/// A recording id unique to this run: what, wall-clock nanoseconds and process id.
pub(crate) fn unique_id(what: &str) -> String {
    let ns = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    format!("flexcut-{}-{ns:x}-{}", slug(what), std::process::id())
}

/// The recording's name, logged once the stream exists: with the builder's name alone the
/// viewer's Sources panel shows `<unknown>` for a file written by the file sink.
pub(crate) fn send_properties(rec: &rerun::RecordingStream, name: &str) -> rerun::RecordingStreamResult<()> {
    rec.send_recording_name(name)
}

/// A recording's temporary file (`<target>.rrd.partial`): removed when dropped unless `keep`
/// was called, so a run that fails or is stopped halfway leaves no partial file behind.
pub(crate) struct Partial {
    pub path: PathBuf,
    armed: bool,
}

impl Partial {
    pub(crate) fn new(path: PathBuf) -> Self {
        Partial { path, armed: true }
    }
    /// The file was renamed to its target: nothing to remove.
    pub(crate) fn keep(mut self) {
        self.armed = false;
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if self.armed {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

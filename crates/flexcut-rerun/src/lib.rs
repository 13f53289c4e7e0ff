//! Rerun `.rrd` recordings of flexcut runs, written with the rerun SDK's file sink (no viewer,
//! no network). This is the only crate that depends on rerun.
//!
//! Entity paths (all positions in metres, world frame z-up unless said otherwise):
//! - `machine/bodies/<body>`: the body frame (Transform3D per frame); its children are in body
//!   coordinates: `visual/<i>` (URDF visuals) and, for flexible bodies, `surface` (the FE
//!   surface triangulation deformed by the modal coordinates at true scale, coloured by the
//!   recovered von Mises stress) and `surface_amplified` (the elastic deformation multiplied by
//!   the amplification factor stated in `info`; vertex j is output node j of the surface in
//!   order of first use by the triangles, see `Surface`), and `interfaces` (the interface
//!   nodes, labelled, moved by their own shape rows).
//! - `machine/joints/<joint>`: the joint's parent-marker frame (axes).
//! - `machine/elements/<element>/<item>`: what each force element draws (cylinders as lines
//!   coloured by force, picks and their force vectors, the rock face as it is carved, track
//!   rollers with contact forces, the ground).
//! - `series/<sensor>/<channel [unit]>`: every output channel of the run (the CSV columns), on
//!   the `sim_time` timeline; `modal/<body>/q<k> [-]`: modal coordinates;
//!   `solver/<quantity>`: mean step size, Newton iterations and rejected steps per output
//!   interval.
//! - `modes/<n>/...`: system or component modes, each animated over one period on the
//!   `mode_phase` timeline, with `modes/<n>/label` giving frequency, damping and energy shares.
//! - `info`: a text document with the model, the colour scales, force-arrow scale and the
//!   amplification factor.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use flexcut_dynamics::linear::Modes;
use flexcut_dynamics::{Positions, Recorder, State, System, Workspace, element_scenes};
use flexcut_model::geom::{M3, Pose, V3};
use flexcut_model::flexible::FlexData;
use flexcut_model::{BodyKind, Geometry, Model, Scene, Shape};
use rerun::{EntityPath, EntityPathPart, RecordingStream, TimeColumn};

/// The timeline of simulation time [s].
pub const SIM_TIME: &str = "sim_time";
/// The timeline of mode animations (frame index within one period).
pub const MODE_PHASE: &str = "mode_phase";

#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    #[error("{path}: cannot write the recording: {msg}")]
    Write { path: PathBuf, msg: String },
    #[error("recording {path}: {msg}")]
    Log { path: PathBuf, msg: String },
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
    /// force-arrow scale [m/N]; None: chosen so that an arrow of the machine's weight is a
    /// fifth of the model's size
    pub force_scale: Option<f64>,
    /// frames per period of a mode animation
    pub mode_frames: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self { every: 1, mesh_every: 10, amplify: 100.0, force_scale: None, mode_frames: 24 }
    }
}

/// What was written.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub path: PathBuf,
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
}

fn ep(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

fn f3(v: &V3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn a3(v: &[f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

fn transform(t: &V3, r: &M3) -> rerun::Transform3D {
    let q = nalgebra::UnitQuaternion::from_matrix(r);
    let c = q.quaternion();
    rerun::Transform3D::from_translation_rotation(f3(t), rerun::Quaternion::from_xyzw([c.i as f32, c.j as f32, c.k as f32, c.w as f32]))
}

fn pose_transform(p: &Pose) -> rerun::Transform3D {
    transform(&p.t, &p.matrix())
}

/// Sequential colour map (dark blue -> cyan -> yellow -> red) of s in [0, 1].
pub fn colour_seq(s: f64) -> [u8; 4] {
    let s = if s.is_finite() { s.clamp(0.0, 1.0) } else { 0.0 };
    let stops = [[0.19, 0.07, 0.55], [0.0, 0.65, 0.9], [0.2, 0.85, 0.35], [0.98, 0.85, 0.1], [0.85, 0.1, 0.05]];
    let x = s * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| ((stops[i][k] * (1.0 - f) + stops[i + 1][k] * f) * 255.0).round() as u8;
    [c(0), c(1), c(2), 255]
}

/// Diverging colour map (blue for s = -1, grey for 0, red for +1).
pub fn colour_div(s: f64) -> [u8; 4] {
    let s = if s.is_finite() { s.clamp(-1.0, 1.0) } else { 0.0 };
    let g = [0.75, 0.75, 0.75];
    let e = if s < 0.0 { [0.1, 0.25, 0.9] } else { [0.9, 0.12, 0.1] };
    let a = s.abs();
    let c = |k: usize| ((g[k] * (1.0 - a) + e[k] * a) * 255.0).round() as u8;
    [c(0), c(1), c(2), 255]
}

fn color(c: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// Sequential colours of non-negative magnitudes scaled by their largest (mode shapes).
fn magnitude_colours(v: &[f64]) -> Vec<rerun::Color> {
    let top = v.iter().fold(0.0f64, |a, x| a.max(*x));
    v.iter().map(|x| color(colour_seq(if top > 0.0 { x / top } else { 0.0 }))).collect()
}

/// The drawn surface of a flexible body: the output nodes its surface triangles use, in the
/// order of first use (vertex j of the recorded mesh is output node `nodes[j]`), the
/// triangles renumbered to them, and the surface nodes' shape and stress rows gathered once,
/// mode-major and in f32 (display data: a frame is then a few contiguous axpys, which is what
/// keeps recording a 13 000-node surface at every output sample affordable).
/// Interior nodes are not recorded (they are not seen).
#[derive(Debug, Clone, Default)]
pub struct Surface {
    pub nodes: Vec<usize>,
    pub triangles: Vec<[u32; 3]>,
    /// X0 per surface node [m]
    x0: Vec<[f64; 3]>,
    /// phi[k][j * 3 + c]: translation c of surface node j per unit q_k [m]
    phi: Vec<Vec<f32>>,
    /// sigma[k][j * 6 + c]: stress component c per unit q_k [Pa]
    sigma: Vec<Vec<f32>>,
}

fn axpy(acc: &mut [f64], a: f64, x: &[f32]) {
    for (y, v) in acc.iter_mut().zip(x) {
        *y += a * *v as f64;
    }
}

impl Surface {
    pub fn of(f: &FlexData) -> Self {
        let mut index = vec![u32::MAX; f.node_coords.len()];
        let mut nodes = Vec::new();
        let mut triangles = Vec::with_capacity(f.triangles.len());
        for t in &f.triangles {
            triangles.push(t.map(|i| {
                let i = i as usize;
                if index[i] == u32::MAX {
                    index[i] = nodes.len() as u32;
                    nodes.push(i);
                }
                index[i]
            }));
        }
        let phi = f.shapes.iter().map(|sk| nodes.iter().flat_map(|&nd| sk[nd].map(|v| v as f32)).collect()).collect();
        let sigma = if f.stress_modes.len() == f.shapes.len() { f.stress_modes.iter().map(|sk| nodes.iter().flat_map(|&nd| sk[nd].map(|v| v as f32)).collect()).collect() } else { Vec::new() };
        let x0 = nodes.iter().map(|&i| f.node_coords[i]).collect();
        Surface { nodes, triangles, x0, phi, sigma }
    }

    /// Elastic displacements u = sum_k q_k phi_k per surface node [m].
    pub fn displacements(&self, q: &[f64]) -> Vec<[f64; 3]> {
        let mut u = vec![0.0; 3 * self.x0.len()];
        for (qk, pk) in q.iter().zip(&self.phi) {
            if *qk != 0.0 {
                axpy(&mut u, *qk, pk);
            }
        }
        u.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
    }

    /// Positions in the body frame [m]: X0 + amp * u.
    pub fn positions(&self, u: &[[f64; 3]], amp: f64) -> Vec<[f64; 3]> {
        self.x0.iter().zip(u).map(|(x, d)| [x[0] + amp * d[0], x[1] + amp * d[1], x[2] + amp * d[2]]).collect()
    }

    /// |u| per surface node [m] for modal coordinates `q`.
    pub fn displacement(&self, q: &[f64]) -> Vec<f64> {
        self.displacements(q).iter().map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()).collect()
    }

    /// von Mises stress [Pa] per surface node recovered from the stress modes for modal
    /// coordinates `q` (zero when the super-element has no stress modes).
    pub fn mises(&self, q: &[f64]) -> Vec<f64> {
        if self.sigma.is_empty() {
            return vec![0.0; self.nodes.len()];
        }
        let mut s = vec![0.0; 6 * self.x0.len()];
        for (qk, sk) in q.iter().zip(&self.sigma) {
            if *qk != 0.0 {
                axpy(&mut s, *qk, sk);
            }
        }
        s.chunks(6).map(|c| flexcut_post::stress::von_mises(&[c[0], c[1], c[2], c[3], c[4], c[5]])).collect()
    }
}

/// Interface node positions in the body frame [m] for modal coordinates `q`: X_i + sum_k q_k
/// phi_ik, from the interfaces' own shape rows (the path the joints use).
pub fn interface_positions(f: &FlexData, q: &[f64]) -> Vec<[f64; 3]> {
    f.interfaces
        .iter()
        .map(|i| {
            let mut p = [i.position.x, i.position.y, i.position.z];
            for (k, &qk) in q.iter().enumerate().take(i.phi.len()) {
                for c in 0..3 {
                    p[c] += qk * i.phi[k][c];
                }
            }
            p
        })
        .collect()
}

/// A recording being written: created at a temporary name next to the target and renamed by
/// `finish`, so an interrupted run never leaves a half-written file under the target name.
pub struct Recording<'m> {
    rec: RecordingStream,
    tmp: PathBuf,
    path: PathBuf,
    model: &'m Model,
    opts: Options,
    seconds: f64,
    samples: usize,
    frames: usize,
    modes: usize,
    scenes: Vec<Scene>,
    /// running maxima of |value| per colour-scaled entity
    scale: HashMap<String, f64>,
    /// meshes whose triangles were logged, with their count
    triangles: HashMap<String, usize>,
    fixed_done: HashSet<String>,
    force_scale: f64,
    /// the model's size [m] (axes lengths, mode amplitudes)
    size: f64,
    /// drawn surface per body (empty for rigid bodies)
    surfaces: Vec<Surface>,
    times: Vec<f64>,
    /// modal[body][k][sample]
    modal: Vec<Vec<Vec<f64>>>,
    step_size: Vec<f64>,
    newton: Vec<f64>,
    last_newton: usize,
    rejected: Vec<f64>,
    last_rejected: usize,
    last_steps: usize,
    last_t: f64,
}

/// The model's size [m]: the diagonal of the box around body origins and flexible nodes, at
/// least 1 m (a single small body still gets readable arrows and axes).
fn model_size(model: &Model) -> f64 {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    let mut add = |p: V3| {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    };
    for b in &model.bodies {
        add(b.initial.t);
        if let Some(f) = b.flex() {
            for x in &f.node_coords {
                add(b.initial.transform(&V3::new(x[0], x[1], x[2])));
            }
        }
    }
    for m in &model.markers {
        if m.body == flexcut_model::BodyRef::Ground {
            add(m.local.t);
        }
    }
    let d = (hi - lo).norm();
    if d.is_finite() { d.max(1.0) } else { 1.0 }
}

impl<'m> Recording<'m> {
    /// Opens `path` (written as `<path>.partial` until `finish`) and logs the static parts:
    /// info, visuals, surface triangulations, the default layout.
    pub fn create(path: &Path, model: &'m Model, what: &str, opts: Options) -> Result<Self, RrdError> {
        let started = Instant::now();
        let tmp = path.with_extension("rrd.partial");
        let werr = |msg: String| RrdError::Write { path: path.to_path_buf(), msg };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| werr(e.to_string()))?;
        }
        let rec = rerun::RecordingStreamBuilder::new("flexcut").recording_id(format!("flexcut-{}", model.name)).recording_name(format!("{} ({what})", model.name)).save(&tmp).map_err(|e| werr(e.to_string()))?;
        rec.set_log_time_enabled(false);
        let size = model_size(model);
        let weight = model.gravity.norm() * model.bodies.iter().map(|b| b.mass()).sum::<f64>();
        let force_scale = opts.force_scale.unwrap_or(if weight > 0.0 { 0.2 * size / weight } else { 0.2 * size / 1e4 });
        let modal = model.bodies.iter().map(|b| vec![Vec::new(); b.n_modes()]).collect();
        let mut r = Recording {
            rec,
            tmp,
            path: path.to_path_buf(),
            model,
            opts,
            seconds: 0.0,
            samples: 0,
            frames: 0,
            modes: 0,
            scenes: Vec::new(),
            scale: HashMap::new(),
            triangles: HashMap::new(),
            fixed_done: HashSet::new(),
            force_scale,
            size,
            surfaces: model.bodies.iter().map(|b| b.flex().map(Surface::of).unwrap_or_default()).collect(),
            times: Vec::new(),
            modal,
            step_size: Vec::new(),
            newton: Vec::new(),
            last_newton: 0,
            rejected: Vec::new(),
            last_rejected: 0,
            last_steps: 0,
            last_t: f64::NAN,
        };
        r.rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(|e| r.err(e))?;
        let info = format!(
            "# flexcut recording: {what}\n\nmodel: `{}` ({})\n\n- units: SI (m, N, Pa, s)\n- flexible bodies: `surface` at true scale, coloured by von Mises stress [Pa] (running maximum); `surface_amplified` with the elastic deformation x {} \n- force arrows: {:.3e} m per N (an arrow of {:.3e} N is 1 m long)\n- element colours: diverging blue (negative) / red (positive) on the running maximum of |value| per entity; sequential for non-negative quantities\n- scene every {} output samples, changing meshes every {} scene frames\n",
            model.name,
            model.source.display(),
            r.opts.amplify,
            force_scale,
            1.0 / force_scale,
            r.opts.every,
            r.opts.mesh_every
        );
        r.rec.log_static("info", &rerun::TextDocument::from_markdown(info)).map_err(|e| r.err(e))?;
        r.log_body_statics("machine")?;
        r.seconds += started.elapsed().as_secs_f64();
        Ok(r)
    }

    fn err(&self, e: impl std::fmt::Display) -> RrdError {
        RrdError::Log { path: self.path.clone(), msg: e.to_string() }
    }

    /// Visuals and surface triangulations under `<root>/bodies/<body>`.
    fn log_body_statics(&mut self, root: &str) -> Result<(), RrdError> {
        let model = self.model;
        for body in &model.bodies {
            for (i, v) in body.visuals.iter().enumerate() {
                let path = ep(&[root, "bodies", &body.name, "visual", &i.to_string()]);
                let p = body.link_in_body.mul(&v.origin);
                self.rec.log_static(path.clone(), &pose_transform(&p)).map_err(|e| self.err(e))?;
                let grey = color([170, 170, 180, 255]);
                let res = match &v.geometry {
                    Geometry::Box { size } => self.rec.log_static(path, &rerun::Boxes3D::from_half_sizes([[0.5 * size[0] as f32, 0.5 * size[1] as f32, 0.5 * size[2] as f32]]).with_colors([grey])),
                    Geometry::Cylinder { radius, length } => self.rec.log_static(path, &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_colors([grey])),
                    Geometry::Sphere { radius } => self.rec.log_static(path, &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([grey])),
                    Geometry::Mesh { file, scale } => match rerun::Asset3D::from_file_path(file) {
                        Ok(a) => {
                            let sp = ep(&[root, "bodies", &body.name, "visual", &i.to_string(), "mesh"]);
                            self.rec.log_static(sp.clone(), &rerun::Transform3D::from_scale([scale[0] as f32, scale[1] as f32, scale[2] as f32])).map_err(|e| self.err(e))?;
                            self.rec.log_static(sp, &a)
                        }
                        Err(e) => {
                            eprintln!("warning: recording: visual mesh {} of body '{}' not recorded: {e} (Rerun reads .stl, .obj, .gltf, .glb)", file.display(), body.name);
                            Ok(())
                        }
                    },
                };
                res.map_err(|e| self.err(e))?;
            }
            if let BodyKind::Flexible(f) = &body.kind {
                let names: Vec<String> = f.interfaces.iter().map(|i| i.name.clone()).collect();
                self.rec.log_static(ep(&[root, "bodies", &body.name, "interfaces"]), &rerun::Points3D::update_fields().with_labels(names).with_radii([rerun::Radius::new_ui_points(6.0)])).map_err(|e| self.err(e))?;
                if f.triangles.is_empty() {
                    continue;
                }
                let tris: Vec<[u32; 3]> = self.surfaces[self.model.body_index(&body.name).unwrap()].triangles.clone();
                let ents = if root == "machine" { self.surface_entities() } else { vec!["surface"] };
                for ent in ents {
                    let path = ep(&[root, "bodies", &body.name, ent]);
                    self.rec.log_static(path, &rerun::Mesh3D::update_fields().with_triangle_indices(tris.clone())).map_err(|e| self.err(e))?;
                }
            }
        }
        Ok(())
    }

    fn surface_entities(&self) -> Vec<&'static str> {
        if self.opts.amplify != 1.0 { vec!["surface", "surface_amplified"] } else { vec!["surface"] }
    }

    /// Running maximum of |v| for an entity's colour scale.
    fn scale_for(&mut self, key: &str, values: &[f64]) -> f64 {
        let m = values.iter().fold(0.0f64, |a, v| if v.is_finite() { a.max(v.abs()) } else { a });
        let e = self.scale.entry(key.to_string()).or_insert(0.0);
        *e = e.max(m);
        *e
    }

    fn colours(&mut self, key: &str, values: &[f64]) -> Vec<rerun::Color> {
        let s = self.scale_for(key, values);
        let seq = values.iter().all(|v| *v >= 0.0);
        values
            .iter()
            .map(|v| {
                let x = if s > 0.0 { v / s } else { 0.0 };
                color(if seq { colour_seq(x) } else { colour_div(x) })
            })
            .collect()
    }

    /// One output sample of a run: the scene (every `every`-th sample) and the solver
    /// statistics and modal coordinates (every sample).
    pub fn frame(&mut self, sys: &System<'_>, st: &State, ws: &mut Workspace) -> Result<(), RrdError> {
        let t0 = Instant::now();
        let l = &sys.layout;
        self.times.push(st.t);
        for (b, body) in self.model.bodies.iter().enumerate() {
            let q = st.pos.q(l, b);
            for k in 0..body.n_modes() {
                self.modal[b][k].push(q[k]);
            }
        }
        // mean accepted step over the output interval (0 at the first sample)
        let steps = ws.stats.steps - self.last_steps.min(ws.stats.steps);
        let h = if self.last_t.is_finite() && steps > 0 { (st.t - self.last_t) / steps as f64 } else { 0.0 };
        self.last_t = st.t;
        self.last_steps = ws.stats.steps;
        self.step_size.push(h);
        self.newton.push((ws.stats.newton_iterations - self.last_newton.min(ws.stats.newton_iterations)) as f64);
        self.last_newton = ws.stats.newton_iterations;
        self.rejected.push((ws.stats.rejected_steps - self.last_rejected.min(ws.stats.rejected_steps)) as f64);
        self.last_rejected = ws.stats.rejected_steps;
        let every = self.opts.every.max(1);
        if self.samples % every == 0 {
            self.rec.set_duration_secs(SIM_TIME, st.t);
            self.scene(sys, &st.pos, "machine", None)?;
            self.joints(sys, st, ws)?;
            self.elements(sys, st, ws)?;
            self.frames += 1;
        }
        self.samples += 1;
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Body transforms and deformed surfaces at `pos` under `<root>/bodies`.
    /// Body transforms and deformed surfaces at `pos` under `<root>/bodies`. A run's frame
    /// (`peak` None) colours the surfaces by von Mises stress and writes the amplified copy
    /// too; a mode animation frame writes the true-scale surface only (the mode amplitude is
    /// already a display scale) and, at its first frame, colours it by the displacement
    /// magnitude at the peak of the period (`peak`), which latest-at keeps for the others.
    fn scene(&mut self, sys: &System<'_>, pos: &Positions, root: &str, peak: Option<(&Positions, bool)>) -> Result<(), RrdError> {
        let l = &sys.layout;
        let model = self.model;
        for (b, body) in model.bodies.iter().enumerate() {
            let x = pos.x(l, b);
            let r = pos.quat(l, b).to_rotation_matrix().into_inner();
            self.rec.log(ep(&[root, "bodies", &body.name]), &transform(&x, &r)).map_err(|e| self.err(e))?;
            if let BodyKind::Flexible(f) = &body.kind {
                let q = pos.q(l, b);
                let ip: Vec<[f32; 3]> = interface_positions(f, q).iter().map(a3).collect();
                self.rec.log(ep(&[root, "bodies", &body.name, "interfaces"]), &rerun::Points3D::update_fields().with_positions(ip)).map_err(|e| self.err(e))?;
                if f.triangles.is_empty() {
                    continue;
                }
                let surf = &self.surfaces[b];
                let u = surf.displacements(q);
                let v: Vec<[f32; 3]> = surf.positions(&u, 1.0).iter().map(a3).collect();
                let path = ep(&[root, "bodies", &body.name, "surface"]);
                match peak {
                    None => {
                        let values = surf.mises(q);
                        let amplified = (self.opts.amplify != 1.0).then(|| surf.positions(&u, self.opts.amplify));
                        let colours = self.colours(&format!("{root}/{}/stress", body.name), &values);
                        self.rec.log(path, &rerun::Mesh3D::update_fields().with_vertex_positions(v).with_vertex_colors(colours.clone())).map_err(|e| self.err(e))?;
                        if let Some(a) = amplified {
                            let va: Vec<[f32; 3]> = a.iter().map(a3).collect();
                            self.rec.log(ep(&[root, "bodies", &body.name, "surface_amplified"]), &rerun::Mesh3D::update_fields().with_vertex_positions(va).with_vertex_colors(colours)).map_err(|e| self.err(e))?;
                        }
                    }
                    Some((peak_pos, first)) => {
                        let mut arch = rerun::Mesh3D::update_fields().with_vertex_positions(v);
                        if first {
                            arch = arch.with_vertex_colors(magnitude_colours(&surf.displacement(peak_pos.q(l, b))));
                        }
                        self.rec.log(path, &arch).map_err(|e| self.err(e))?;
                    }
                }
            }
        }
        Ok(())
    }

    fn joints(&mut self, sys: &System<'_>, st: &State, ws: &mut Workspace) -> Result<(), RrdError> {
        let size = self.size;
        for jt in &self.model.joints {
            let k = sys.marker(&st.pos, &st.vel, &st.acc, jt.marker_i, &mut ws.work);
            let path = ep(&["machine", "joints", &jt.name]);
            if self.frames == 0 {
                self.rec.log_static(path.clone(), &rerun::TransformAxes3D::new((0.04 * size) as f32)).map_err(|e| self.err(e))?;
            }
            self.rec.log(path, &transform(&k.p, &k.r)).map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    fn elements(&mut self, sys: &System<'_>, st: &State, ws: &mut Workspace) -> Result<(), RrdError> {
        let mut scenes = std::mem::take(&mut self.scenes);
        element_scenes(sys, st, ws, &mut scenes);
        let mesh_frame = self.frames % self.opts.mesh_every.max(1) == 0;
        for (ei, sc) in scenes.iter().enumerate() {
            let name = self.model.elements[ei].name().to_string();
            for d in &sc.items {
                let key = format!("{name}/{}", d.path);
                if d.fixed && self.fixed_done.contains(&key) {
                    continue;
                }
                let path = ep(&["machine", "elements", &name, &d.path]);
                let res = match &d.shape {
                    Shape::Lines { strips, values } => {
                        let c = self.colours(&key, values);
                        let s: Vec<Vec<[f32; 3]>> = strips.iter().map(|s| s.iter().map(a3).collect()).collect();
                        let arch = rerun::LineStrips3D::new(s).with_colors(c).with_radii([rerun::Radius::new_ui_points(3.0)]).with_labels(values.iter().map(|v| format!("{v:.4e} {}", d.quantity)));
                        if d.fixed { self.rec.log_static(path, &arch) } else { self.rec.log(path, &arch) }
                    }
                    Shape::Points { positions, radius, values } => {
                        let c = self.colours(&key, values);
                        let arch = rerun::Points3D::new(positions.iter().map(a3)).with_colors(c).with_radii([*radius as f32]);
                        if d.fixed { self.rec.log_static(path, &arch) } else { self.rec.log(path, &arch) }
                    }
                    Shape::Forces { origins, forces } => {
                        let s = self.force_scale;
                        let arch = rerun::Arrows3D::from_vectors(forces.iter().map(|f| [(f[0] * s) as f32, (f[1] * s) as f32, (f[2] * s) as f32])).with_origins(origins.iter().map(a3));
                        if d.fixed { self.rec.log_static(path, &arch) } else { self.rec.log(path, &arch) }
                    }
                    Shape::Mesh { vertices, triangles, values } => {
                        if !d.fixed && !mesh_frame {
                            continue;
                        }
                        let mut arch = rerun::Mesh3D::update_fields().with_vertex_positions(vertices.iter().map(a3));
                        if !values.is_empty() {
                            let c = self.colours(&key, values);
                            arch = arch.with_vertex_colors(c);
                        } else {
                            arch = arch.with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(140, 120, 100, 255));
                        }
                        // triangles only when they change (latest-at keeps the earlier ones)
                        if self.triangles.get(&key) != Some(&triangles.len()) {
                            arch = arch.with_triangle_indices(triangles.clone());
                            self.triangles.insert(key.clone(), triangles.len());
                        }
                        if d.fixed { self.rec.log_static(path, &arch) } else { self.rec.log(path, &arch) }
                    }
                };
                res.map_err(|e| self.err(e))?;
                if d.fixed {
                    self.fixed_done.insert(key);
                }
            }
        }
        self.scenes = scenes;
        Ok(())
    }

    /// Every channel of the run's recorder as a time series (columnar), plus the modal
    /// coordinates and solver statistics collected by `frame`.
    pub fn series(&mut self, rec: &Recorder) -> Result<(), RrdError> {
        let t0 = Instant::now();
        for (name, data) in rec.names.iter().zip(&rec.data) {
            let (sensor, ch) = name.split_once('.').unwrap_or((name.as_str(), "value"));
            self.column(ep(&["series", sensor, ch]), name, &rec.time, data)?;
        }
        let times = std::mem::take(&mut self.times);
        let modal = std::mem::take(&mut self.modal);
        for (b, body) in self.model.bodies.iter().enumerate() {
            for (k, v) in modal[b].iter().enumerate() {
                let ch = format!("q{} [-]", k + 1);
                self.column(ep(&["modal", &body.name, &ch]), &format!("{}.{ch}", body.name), &times, v)?;
            }
        }
        let (h, n, r) = (std::mem::take(&mut self.step_size), std::mem::take(&mut self.newton), std::mem::take(&mut self.rejected));
        self.column(ep(&["solver", "step_size [s]"]), "mean accepted step over the output interval [s]", &times, &h)?;
        self.column(ep(&["solver", "newton_iterations [-]"]), "Newton iterations per output interval [-]", &times, &n)?;
        self.column(ep(&["solver", "rejected_steps [-]"]), "rejected steps per output interval [-]", &times, &r)?;
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn column(&mut self, path: EntityPath, label: &str, t: &[f64], v: &[f64]) -> Result<(), RrdError> {
        self.rec.log_static(path.clone(), &rerun::SeriesLines::new().with_names([label.to_string()])).map_err(|e| self.err(e))?;
        let cols = rerun::Scalars::new(v.iter().copied()).columns_of_unit_batches().map_err(|e| self.err(e))?;
        self.rec.send_columns(path, [TimeColumn::new_duration_secs(SIM_TIME, t.iter().copied())], cols).map_err(|e| self.err(e))?;
        Ok(())
    }

    /// Each system mode as an animation of one period (timeline `mode_phase`) of the whole
    /// machine about the linearisation state, under `modes/<n>`, with a label.
    pub fn system_modes(&mut self, sys: &System<'_>, st: &State, modes: &Modes) -> Result<(), RrdError> {
        let t0 = Instant::now();
        let l = &sys.layout;
        let size = self.size;
        // the animations live on their own timeline only
        self.rec.reset_time();
        for (i, (m, shape)) in modes.undamped.iter().zip(&modes.shapes).enumerate() {
            let n = i + 1;
            let root = format!("modes/{n}");
            // amplitude: the largest displacement of a body origin or flexible node is 5 % of
            // the model's size (display only; mode shapes have no physical amplitude)
            let mut dmax: f64 = 0.0;
            for (b, body) in self.model.bodies.iter().enumerate() {
                let vo = l.body_vel[b];
                dmax = dmax.max(V3::new(shape[vo], shape[vo + 1], shape[vo + 2]).norm());
                dmax = dmax.max(V3::new(shape[vo + 3], shape[vo + 4], shape[vo + 5]).norm() * 0.5 * size);
                if let Some(f) = body.flex() {
                    let q = &shape[vo + 6..vo + 6 + f.n];
                    dmax = self.surfaces[b].displacement(q).into_iter().fold(dmax, f64::max);
                }
            }
            let amp = if dmax > 0.0 { 0.05 * size / dmax } else { 0.0 };
            let shares: Vec<String> = modes.bodies.iter().zip(&m.kinetic_share).filter(|(_, s)| **s > 0.005).map(|(b, s)| format!("{b} {:.1} %", 100.0 * s)).collect();
            let strain: Vec<String> = modes.bodies.iter().zip(&m.strain_share).filter(|(_, s)| **s > 0.005).map(|(b, s)| format!("{b} {:.1} %", 100.0 * s)).collect();
            let damped = modes.damped.get(i);
            let label = format!(
                "## System mode {n}: {:.4} Hz\n\n- damped: {}\n- kinetic energy share: {}\n- strain energy share: {}\n- animation amplitude: x {amp:.3e} (display scale)",
                m.frequency_hz,
                damped.map(|d| format!("{:.4} Hz, damping ratio {:.4}", d.frequency_hz, d.damping_ratio)).unwrap_or_else(|| "-".into()),
                shares.join(", "),
                if strain.is_empty() { "-".into() } else { strain.join(", ") }
            );
            self.rec.log_static(ep(&["modes", &n.to_string(), "label"]), &rerun::TextDocument::from_markdown(label)).map_err(|e| self.err(e))?;
            self.log_body_statics(&root)?;
            let nf = self.opts.mode_frames.max(4);
            let at = |s: f64| {
                let delta: Vec<f64> = shape.iter().map(|v| s * v).collect();
                let mut pos = st.pos.clone();
                pos.retract(l, &delta);
                pos
            };
            let peak = at(amp);
            for k in 0..nf {
                let pos = at((2.0 * std::f64::consts::PI * k as f64 / nf as f64).sin() * amp);
                self.rec.set_time_sequence(MODE_PHASE, k as i64);
                self.scene(sys, &pos, &root, Some((&peak, k == 0)))?;
            }
            self.modes += 1;
        }
        self.rec.disable_timeline(MODE_PHASE);
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// The default layout: the 3D machine, the modes (one tab each), the time series grouped
    /// by sensor, and the info text.
    /// Call it before logging data, so that a viewer opening a partly loaded file already
    /// shows this layout; `modes`: how many modes `system_modes` will write.
    pub fn layout(&mut self, sensors: &[String], modes: usize) -> Result<(), RrdError> {
        send_layout(&self.rec, sensors, modes, true).map_err(|e| self.err(e))
    }

    /// Flushes, closes and renames the file to its target name.
    pub fn finish(self) -> Result<Summary, RrdError> {
        let t0 = Instant::now();
        let werr = |msg: String| RrdError::Write { path: self.path.clone(), msg };
        self.rec.flush_blocking().map_err(|e| werr(e.to_string()))?;
        let Recording { rec, tmp, path, frames, samples, modes, seconds, .. } = self;
        drop(rec);
        std::fs::rename(&tmp, &path).map_err(|e| RrdError::Write { path: path.clone(), msg: format!("renaming {}: {e}", tmp.display()) })?;
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        Ok(Summary { path, bytes, frames, samples, modes, seconds: seconds + t0.elapsed().as_secs_f64() })
    }
}

/// A blueprint: the machine's 3D view (when `machine`), a tab per mode (3D view and its
/// label), time-series tabs (per sensor and the solver statistics) and the info document.
fn send_layout(rec: &RecordingStream, sensors: &[String], modes: usize, machine: bool) -> rerun::RecordingStreamResult<()> {
    use rerun::blueprint::{Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial3DView, Tabs, TextDocumentView, TimeSeriesView, Vertical};
    let mut left: Vec<ContainerLike> = Vec::new();
    if machine {
        left.push(Spatial3DView::new("machine").with_origin("/").with_contents(["machine/**"]).into());
    }
    if modes > 0 {
        let tabs: Vec<ContainerLike> = (1..=modes)
            .map(|n| {
                let n = n.to_string();
                Vertical::new([Spatial3DView::new(format!("mode {n}")).with_origin("/").with_contents([format!("modes/{n}/**")]).into(), TextDocumentView::new(format!("mode {n} label")).with_origin(ep(&["modes", &n, "label"])).into()])
                    .with_row_shares([4.0, 1.0])
                    .into()
            })
            .collect();
        left.push(Tabs::new(tabs).into());
    }
    let mut right: Vec<ContainerLike> = Vec::new();
    if !sensors.is_empty() {
        let mut tabs: Vec<ContainerLike> = sensors.iter().map(|s| TimeSeriesView::new(s.as_str()).with_origin(ep(&["series", s])).into()).collect();
        tabs.push(TimeSeriesView::new("modal coordinates").with_origin("modal").into());
        tabs.push(TimeSeriesView::new("solver").with_origin("solver").into());
        right.push(Tabs::new(tabs).into());
    }
    right.push(TextDocumentView::new("info").with_origin("info").into());
    let bp = Blueprint::new(Horizontal::new([Vertical::new(left).into(), Vertical::new(right).into()]).with_column_shares([3.0, 2.0]));
    bp.send(rec, BlueprintActivation { make_active: true, make_default: true })
}

/// One component mode for `component_modes`: frequency [Hz] and nodal translations [m per
/// unit modal amplitude] of the surface nodes.
pub struct ComponentMode {
    pub frequency_hz: f64,
    pub residual: f64,
    pub shape: Vec<[f64; 3]>,
}

/// Writes the component modes of an FE model (`flexcut modes --rrd`): the surface mesh
/// (`coords` [m], `triangles` into them) under `modes/<n>/surface`, each animated over one
/// period on the `mode_phase` timeline and coloured by displacement magnitude, with a label.
pub fn component_modes(path: &Path, title: &str, coords: &[[f64; 3]], triangles: &[[u32; 3]], modes: &[ComponentMode], frames: usize) -> Result<Summary, RrdError> {
    let t0 = Instant::now();
    let tmp = path.with_extension("rrd.partial");
    let werr = |msg: String| RrdError::Write { path: path.to_path_buf(), msg };
    let lerr = |e: &dyn std::fmt::Display| RrdError::Log { path: path.to_path_buf(), msg: e.to_string() };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| werr(e.to_string()))?;
    }
    let rec = rerun::RecordingStreamBuilder::new("flexcut").recording_id("flexcut-modes").recording_name(format!("component modes of {title}")).save(&tmp).map_err(|e| werr(e.to_string()))?;
    rec.set_log_time_enabled(false);
    send_layout(&rec, &[], modes.len(), false).map_err(|e| lerr(&e))?;
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(|e| lerr(&e))?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for c in coords {
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    let size = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let size = if size.is_finite() && size > 0.0 { size } else { 1.0 };
    rec.log_static("info", &rerun::TextDocument::from_markdown(format!("# flexcut component modes\n\n{title}\n\n{} surface nodes, {} triangles, {} modes; each mode animated over one period on the `mode_phase` timeline with its largest displacement 5 % of the model size ({size:.3} m), coloured by displacement magnitude", coords.len(), triangles.len(), modes.len()))).map_err(|e| lerr(&e))?;
    let nf = frames.max(4);
    for (i, m) in modes.iter().enumerate() {
        let n = (i + 1).to_string();
        let magnitudes: Vec<f64> = m.shape.iter().map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()).collect();
        let dmax = magnitudes.iter().cloned().fold(0.0, f64::max);
        let amp = if dmax > 0.0 { 0.05 * size / dmax } else { 0.0 };
        rec.log_static(ep(&["modes", &n, "label"]), &rerun::TextDocument::from_markdown(format!("## Mode {n}: {:.6} Hz\n\nrelative residual {:.2e}; animation amplitude x {amp:.3e} (display scale)", m.frequency_hz, m.residual))).map_err(|e| lerr(&e))?;
        let surf = ep(&["modes", &n, "surface"]);
        rec.log_static(surf.clone(), &rerun::Mesh3D::update_fields().with_triangle_indices(triangles.to_vec())).map_err(|e| lerr(&e))?;
        let colours = magnitude_colours(&magnitudes);
        for k in 0..nf {
            let s = (2.0 * std::f64::consts::PI * k as f64 / nf as f64).sin() * amp;
            let v: Vec<[f32; 3]> = coords.iter().zip(&m.shape).map(|(x, d)| [(x[0] + s * d[0]) as f32, (x[1] + s * d[1]) as f32, (x[2] + s * d[2]) as f32]).collect();
            rec.set_time_sequence(MODE_PHASE, k as i64);
            let mut arch = rerun::Mesh3D::update_fields().with_vertex_positions(v);
            if k == 0 {
                arch = arch.with_vertex_colors(colours.clone());
            }
            rec.log(surf.clone(), &arch).map_err(|e| lerr(&e))?;
        }
    }
    rec.flush_blocking().map_err(|e| werr(e.to_string()))?;
    drop(rec);
    std::fs::rename(&tmp, path).map_err(|e| werr(format!("renaming {}: {e}", tmp.display())))?;
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    Ok(Summary { path: path.to_path_buf(), bytes, frames: 0, samples: 0, modes: modes.len(), seconds: t0.elapsed().as_secs_f64() })
}

/// Reading recordings back with rerun's own decoder (tests, `flexcut rrd-info`).
pub mod read {
    use std::collections::BTreeMap;
    use std::path::Path;

    use rerun::external::arrow::array::{Array, AsArray};
    use rerun::external::arrow::datatypes::{DataType, Float32Type, Float64Type, Int64Type, UInt8Type, UInt32Type};
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};

    use super::RrdError;

    /// One logged row of one component: its times and its values flattened to numbers (or
    /// strings for text components).
    #[derive(Debug, Clone, Default)]
    pub struct Row {
        /// on the `sim_time` timeline [s]; None for static rows
        pub sim_time: Option<f64>,
        pub mode_phase: Option<i64>,
        pub numbers: Vec<f64>,
        pub texts: Vec<String>,
    }

    /// A decoded recording: entity path (parts joined by '/', unescaped) -> component (e.g.
    /// "Mesh3D:vertex_positions") -> rows in file order. Only the recording store (not the
    /// blueprint).
    #[derive(Debug, Default)]
    pub struct Decoded {
        pub entities: BTreeMap<String, BTreeMap<String, Vec<Row>>>,
        /// whether a default blueprint (layout) was stored
        pub has_blueprint: bool,
        pub chunks: usize,
    }

    impl Decoded {
        pub fn rows(&self, entity: &str, component: &str) -> &[Row] {
            self.entities.get(entity).and_then(|c| c.get(component)).map(|v| v.as_slice()).unwrap_or(&[])
        }
    }

    fn flatten(a: &dyn Array, nums: &mut Vec<f64>, texts: &mut Vec<String>) {
        match a.data_type() {
            DataType::Float64 => nums.extend(a.as_primitive::<Float64Type>().values().iter().copied()),
            DataType::Float32 => nums.extend(a.as_primitive::<Float32Type>().values().iter().map(|v| *v as f64)),
            DataType::UInt32 => nums.extend(a.as_primitive::<UInt32Type>().values().iter().map(|v| *v as f64)),
            DataType::UInt8 => nums.extend(a.as_primitive::<UInt8Type>().values().iter().map(|v| *v as f64)),
            DataType::Int64 => nums.extend(a.as_primitive::<Int64Type>().values().iter().map(|v| *v as f64)),
            DataType::FixedSizeList(..) => flatten(a.as_fixed_size_list().values().as_ref(), nums, texts),
            DataType::List(_) => flatten(a.as_list::<i32>().values().as_ref(), nums, texts),
            DataType::Utf8 => texts.extend(a.as_string::<i32>().iter().map(|s| s.unwrap_or_default().to_string())),
            DataType::Struct(_) => {
                for c in a.as_struct().columns() {
                    flatten(c.as_ref(), nums, texts);
                }
            }
            _ => {}
        }
    }

    /// Decodes every chunk of the file.
    pub fn read(path: &Path) -> Result<Decoded, RrdError> {
        let err = |msg: String| RrdError::Log { path: path.to_path_buf(), msg };
        let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
        let dec = DecoderApp::decode_eager(std::io::BufReader::new(f)).map_err(|e| err(e.to_string()))?;
        let mut out = Decoded::default();
        for msg in dec {
            let msg = msg.map_err(|e| err(e.to_string()))?;
            let LogMsg::ArrowMsg(store, am) = msg else { continue };
            if store.kind() != rerun::StoreKind::Recording {
                out.has_blueprint = true;
                continue;
            }
            let chunk = Chunk::from_arrow_msg(&am).map_err(|e| err(e.to_string()))?;
            out.chunks += 1;
            let name: Vec<&str> = chunk.entity_path().iter().map(|p| p.unescaped_str()).collect();
            let name = name.join("/");
            let sim = chunk.timelines().get(&rerun::TimelineName::from_static_str(super::SIM_TIME)).map(|c| c.times_raw().to_vec());
            let phase = chunk.timelines().get(&rerun::TimelineName::from_static_str(super::MODE_PHASE)).map(|c| c.times_raw().to_vec());
            let ent = out.entities.entry(name).or_default();
            for desc in chunk.components().component_descriptors() {
                let Some(list) = chunk.components().get_array(desc.component) else { continue };
                let rows = ent.entry(desc.component.to_string()).or_default();
                for i in 0..chunk.num_rows() {
                    if list.is_null(i) {
                        continue;
                    }
                    let mut r = Row { sim_time: sim.as_ref().map(|t| t[i] as f64 * 1e-9), mode_phase: phase.as_ref().map(|t| t[i]), ..Default::default() };
                    flatten(list.value(i).as_ref(), &mut r.numbers, &mut r.texts);
                    rows.push(r);
                }
            }
        }
        Ok(out)
    }
}

//! The recording of a run or of system modes: geometry as the run goes, colours and force
//! arrows at the end, when every value of the run is known and one fixed scale per quantity
//! kind can be chosen (so a colour or an arrow length means the same in every frame).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use flexcut_dynamics::linear::Modes;
use flexcut_dynamics::{Positions, Recorder, State, System, Workspace, element_scenes};
use flexcut_model::geom::{M3, Pose, V3};
use flexcut_model::{BodyKind, Geometry, Model, Scene, SensorKind, Shape};
use rerun::{EntityPath, RecordingStream, TimeColumn};

use crate::blueprint::{self, Camera, Node, except, under};
use crate::colour::{self, Scale, color, eng, split_unit};
use crate::surface::{Surface, interface_positions};
use crate::{MODE_PHASE, Options, RrdError, SIM_TIME, Summary, ep, series_path, slug};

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

/// Quantity of the joint-reaction arrows.
const REACTION: &str = "joint reaction force [N]";
/// Quantity of the stress colours of flexible bodies.
const STRESS: &str = "von Mises stress [Pa]";
/// Quantity of the colours of the amplified copies.
const ELASTIC: &str = "elastic displacement [m]";
/// Quantity of mode-shape colours.
const MODE_DISP: &str = "displacement relative to the mode's largest [%]";
/// Arrow length of the typical load of a kind, as a share of the machine's size [-]: a tenth
/// is long enough to see and leaves room for peaks of a few times the typical value.
const ARROW_SHARE: f64 = 0.1;
/// Percentile of a kind's nonzero magnitudes over the run taken as its typical load [-]: the
/// largest peak (an impact) would shrink every other arrow.
const TYPICAL: f64 = 0.9;

/// Which archetype a deferred colour belongs to.
#[derive(Debug, Clone, Copy)]
enum Target {
    Lines,
    Points,
    Mesh,
}

/// Colour values logged at the end, on their fixed scale.
struct Colours {
    /// sim_time [s]; None for static items
    t: Option<f64>,
    path: EntityPath,
    target: Target,
    quantity: String,
    values: Vec<f32>,
}

/// Force arrows logged at the end, on their kind's scale.
struct Arrows {
    t: f64,
    path: EntityPath,
    quantity: String,
    origins: Vec<[f32; 3]>,
    forces: Vec<[f64; 3]>,
    /// the label's name part per arrow (None: no labels, e.g. many picks)
    names: Option<Vec<String>>,
}

/// A recording being written: created at a temporary name next to the target and renamed by
/// `finish`, so an interrupted run never leaves a half-written file under the target name.
pub struct Recording<'m> {
    rec: RecordingStream,
    /// declared after `rec`: the stream closes its file before the partial file is removed
    tmp: crate::Partial,
    path: PathBuf,
    model: &'m Model,
    what: String,
    id: String,
    opts: Options,
    seconds: f64,
    samples: usize,
    frames: usize,
    modes: usize,
    warnings: Vec<String>,
    scenes: Vec<Scene>,
    /// meshes whose triangles were logged, with their count
    triangles: HashMap<String, usize>,
    fixed_done: HashSet<String>,
    /// box around the machine [m] and its diagonal (at least 1 m)
    bbox: ([f64; 3], [f64; 3]),
    size: f64,
    /// drawn surface per body (empty for rigid bodies)
    surfaces: Vec<Surface>,
    times: Vec<f64>,
    /// modal[body][k][sample]
    modal: Vec<Vec<Vec<f64>>>,
    /// output-sample index and time of each scene frame
    scene_frames: Vec<(usize, f64)>,
    /// peak von Mises stress [Pa] and elastic displacement [m] per body per scene frame
    stress_peak: Vec<Vec<f64>>,
    disp_peak: Vec<Vec<f64>>,
    colours: Vec<Colours>,
    arrows: Vec<Arrows>,
    /// the channels whose series the layout shows, and the mode tab names
    channels: Vec<String>,
    mode_tabs: Vec<String>,
    layout_sent: bool,
    step_size: Vec<f64>,
    newton: Vec<f64>,
    last_newton: usize,
    rejected: Vec<f64>,
    last_rejected: usize,
    last_steps: usize,
    last_t: f64,
}

/// The box around body origins and flexible nodes at the initial poses [m].
fn model_box(model: &Model) -> ([f64; 3], [f64; 3]) {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    let mut add = |p: V3| {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    };
    for b in &model.bodies {
        add(b.initial.t);
        // the visuals, as spheres around their centres
        for v in &b.visuals {
            let c = b.initial.mul(&b.link_in_body.mul(&v.origin)).t;
            let r = match &v.geometry {
                Geometry::Box { size } => 0.5 * (size[0] * size[0] + size[1] * size[1] + size[2] * size[2]).sqrt(),
                Geometry::Cylinder { radius, length } => (radius * radius + 0.25 * length * length).sqrt(),
                Geometry::Sphere { radius } => *radius,
                Geometry::Mesh { .. } => 0.0,
            };
            add(c - V3::repeat(r / 3f64.sqrt()));
            add(c + V3::repeat(r / 3f64.sqrt()));
        }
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
    if !(lo.iter().all(|v| v.is_finite()) && hi.iter().all(|v| v.is_finite())) {
        return ([-0.5; 3], [0.5; 3]);
    }
    // at least 1 m across, so that a single small body still gets readable arrows and axes
    let c = (lo + hi) / 2.0;
    let d = (hi - lo).norm();
    if d < 1.0 {
        let h = V3::repeat(0.5 / 3f64.sqrt());
        lo = lo.inf(&(c - h));
        hi = hi.sup(&(c + h));
    }
    ([lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z])
}

/// The tab name of each of the first `count` system modes: "mode 3: 32.6 Hz, arm 67 %" (the
/// body with the largest kinetic energy share).
pub fn mode_tab_names(modes: &Modes, count: usize) -> Vec<String> {
    modes
        .undamped
        .iter()
        .take(count)
        .enumerate()
        .map(|(i, m)| {
            let (b, s) = m.kinetic_share.iter().enumerate().fold((0, 0.0), |a, (k, &s)| if s > a.1 { (k, s) } else { a });
            let flag = if m.beyond_reduction() { " (beyond reduction)" } else { "" };
            format!("mode {}: {:.4} Hz, {} {:.0} %{flag}", i + 1, m.frequency_hz, modes.bodies.get(b).map(|s| s.as_str()).unwrap_or("-"), 100.0 * s)
        })
        .collect()
}

impl<'m> Recording<'m> {
    /// Opens `path` (written as `<path>.partial` until `finish`) and logs the static parts:
    /// visuals, surface triangulations and outlines.
    pub fn create(path: &Path, model: &'m Model, what: &str, opts: Options) -> Result<Self, RrdError> {
        let started = Instant::now();
        let tmp = path.with_extension("rrd.partial");
        let werr = |msg: String| RrdError::Write { path: path.to_path_buf(), msg };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| werr(e.to_string()))?;
        }
        let id = opts.recording_id.clone().unwrap_or_else(|| crate::unique_id(&format!("{}-{}", model.name, what.split_whitespace().next().unwrap_or("run"))));
        let name = format!("{}: {what}", model.name);
        let rec = rerun::RecordingStreamBuilder::new("flexcut").recording_id(id.clone()).recording_name(name.clone()).save(&tmp).map_err(|e| werr(e.to_string()))?;
        crate::send_properties(&rec, &name).map_err(|e| werr(e.to_string()))?;
        rec.set_log_time_enabled(false);
        let bbox = model_box(model);
        let size = {
            let (lo, hi) = bbox;
            ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
        };
        let nb = model.bodies.len();
        let mut r = Recording {
            rec,
            tmp: crate::Partial::new(tmp),
            path: path.to_path_buf(),
            model,
            what: what.to_string(),
            id,
            opts,
            seconds: 0.0,
            samples: 0,
            frames: 0,
            modes: 0,
            warnings: Vec::new(),
            scenes: Vec::new(),
            triangles: HashMap::new(),
            fixed_done: HashSet::new(),
            bbox,
            size,
            surfaces: model.bodies.iter().map(|b| b.flex().map(Surface::of).unwrap_or_default()).collect(),
            times: Vec::new(),
            modal: model.bodies.iter().map(|b| vec![Vec::new(); b.n_modes()]).collect(),
            scene_frames: Vec::new(),
            stress_peak: vec![Vec::new(); nb],
            disp_peak: vec![Vec::new(); nb],
            colours: Vec::new(),
            arrows: Vec::new(),
            channels: Vec::new(),
            mode_tabs: Vec::new(),
            layout_sent: false,
            step_size: Vec::new(),
            newton: Vec::new(),
            last_newton: 0,
            rejected: Vec::new(),
            last_rejected: 0,
            last_steps: 0,
            last_t: f64::NAN,
        };
        // at the root, so that every view (whatever its origin) is z-up
        r.rec.log_static(EntityPath::root(), &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(|e| r.err(e))?;
        r.log_body_statics(&["machine"], None)?;
        r.seconds += started.elapsed().as_secs_f64();
        Ok(r)
    }

    /// The run's output channels, for the layout's time-series tabs (a modal sensor's channels
    /// are shown once, as the modal coordinates). Call it before the first `frame`: the layout
    /// goes out with the first frame, so that a viewer opening a partly written file shows it.
    pub fn set_channels(&mut self, rec: &Recorder) {
        let modal_sensors: Vec<String> = rec.sensors().iter().filter(|s| matches!(s.kind, SensorKind::Modal { .. })).map(|s| format!("{}.", s.name)).collect();
        self.channels = rec.names.iter().filter(|n| !modal_sensors.iter().any(|p| n.starts_with(p.as_str()))).cloned().collect();
    }

    /// The first `count` system modes get a tab each in the layout (call before `frame`).
    pub fn set_modes(&mut self, modes: &Modes, count: usize) {
        self.mode_tabs = mode_tab_names(modes, count.min(modes.undamped.len()));
    }

    fn err(&self, e: impl std::fmt::Display) -> RrdError {
        RrdError::Log { path: self.path.clone(), msg: e.to_string() }
    }

    fn flexible(&self) -> impl Iterator<Item = &flexcut_model::Body> {
        self.model.bodies.iter().filter(|b| b.flex().is_some_and(|f| !f.triangles.is_empty()))
    }

    /// Visuals, surface triangulations and outlines under `<root>/bodies/<body>`; `tint`: a
    /// colour per body for the visuals (mode shapes), else grey.
    fn log_body_statics(&mut self, root: &[&str], tint: Option<&[rerun::Color]>) -> Result<(), RrdError> {
        let model = self.model;
        let at = |rest: &[&str]| -> EntityPath { ep(&[root, rest].concat()) };
        for (bi, body) in model.bodies.iter().enumerate() {
            let grey = tint.map(|t| t[bi]).unwrap_or(color([170, 170, 180, 255]));
            for (i, v) in body.visuals.iter().enumerate() {
                let is = i.to_string();
                let path = at(&["bodies", &body.name, "visual", &is]);
                let p = body.link_in_body.mul(&v.origin);
                self.rec.log_static(path.clone(), &pose_transform(&p)).map_err(|e| self.err(e))?;
                let res = match &v.geometry {
                    Geometry::Box { size } => self.rec.log_static(path, &rerun::Boxes3D::from_half_sizes([[0.5 * size[0] as f32, 0.5 * size[1] as f32, 0.5 * size[2] as f32]]).with_colors([grey])),
                    Geometry::Cylinder { radius, length } => self.rec.log_static(path, &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_colors([grey])),
                    Geometry::Sphere { radius } => self.rec.log_static(path, &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([grey])),
                    Geometry::Mesh { file, scale } => match rerun::Asset3D::from_file_path(file) {
                        Ok(a) => {
                            let sp = at(&["bodies", &body.name, "visual", &is, "mesh"]);
                            self.rec.log_static(sp.clone(), &rerun::Transform3D::from_scale([scale[0] as f32, scale[1] as f32, scale[2] as f32])).map_err(|e| self.err(e))?;
                            self.rec.log_static(sp, &a)
                        }
                        Err(e) => {
                            if root == ["machine"] {
                                self.warnings.push(format!("visual mesh {} of body '{}' not recorded: {e} (Rerun reads .stl, .obj, .gltf, .glb)", file.display(), body.name));
                            }
                            Ok(())
                        }
                    },
                };
                res.map_err(|e| self.err(e))?;
            }
            if let BodyKind::Flexible(f) = &body.kind {
                let names: Vec<String> = f.interfaces.iter().map(|i| i.name.clone()).collect();
                self.rec.log_static(at(&["bodies", &body.name, "interfaces"]), &rerun::Points3D::update_fields().with_labels(names).with_radii([rerun::Radius::new_ui_points(6.0)])).map_err(|e| self.err(e))?;
                if f.triangles.is_empty() {
                    continue;
                }
                let surf = &self.surfaces[bi];
                let tris = surf.triangles.clone();
                let outline: Vec<Vec<[f32; 3]>> = surf.outline().iter().map(|e| vec![a3(&surf.rest()[e[0] as usize]), a3(&surf.rest()[e[1] as usize])]).collect();
                let mut ents = vec!["surface"];
                if root == ["machine"] && self.opts.amplify != 1.0 {
                    ents.push("surface_amplified");
                }
                for ent in ents {
                    self.rec.log_static(at(&["bodies", &body.name, ent]), &rerun::Mesh3D::update_fields().with_triangle_indices(tris.clone())).map_err(|e| self.err(e))?;
                }
                // the undeformed shape, faint, under the amplified deformation and the modes
                let faint = color([90, 90, 100, 255]);
                self.rec.log_static(at(&["bodies", &body.name, "outline"]), &rerun::LineStrips3D::new(outline).with_colors([faint]).with_radii([rerun::Radius::new_ui_points(0.6)])).map_err(|e| self.err(e))?;
            }
        }
        Ok(())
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
            self.scene_frames.push((self.samples, st.t));
            self.machine_frame(sys, &st.pos)?;
            self.joints(sys, st, ws)?;
            self.elements(sys, st, ws)?;
            self.frames += 1;
            if !self.layout_sent {
                self.send_layout()?;
            }
        }
        self.samples += 1;
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Body transforms and the deformed surfaces (true scale and amplified) of a run's frame;
    /// the peaks of stress and elastic displacement are kept for the scales.
    fn machine_frame(&mut self, sys: &System<'_>, pos: &Positions) -> Result<(), RrdError> {
        let model = self.model;
        for (b, body) in model.bodies.iter().enumerate() {
            let Some(q) = self.body_frame(sys, pos, &["machine"], b)? else { continue };
            let surf = &self.surfaces[b];
            let u = surf.displacements(q);
            let v: Vec<[f32; 3]> = surf.positions(&u, 1.0).iter().map(a3).collect();
            let peak_s = surf.mises(q).into_iter().fold(0.0, f64::max);
            let peak_u = u.iter().map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()).fold(0.0, f64::max);
            let amplified = (self.opts.amplify != 1.0).then(|| surf.positions(&u, self.opts.amplify));
            self.stress_peak[b].push(peak_s);
            self.disp_peak[b].push(peak_u);
            self.rec.log(ep(&["machine", "bodies", &body.name, "surface"]), &rerun::Mesh3D::update_fields().with_vertex_positions(v)).map_err(|e| self.err(e))?;
            if let Some(a) = amplified {
                let va: Vec<[f32; 3]> = a.iter().map(a3).collect();
                self.rec.log(ep(&["machine", "bodies", &body.name, "surface_amplified"]), &rerun::Mesh3D::update_fields().with_vertex_positions(va)).map_err(|e| self.err(e))?;
            }
        }
        Ok(())
    }

    fn joints(&mut self, sys: &System<'_>, st: &State, ws: &mut Workspace) -> Result<(), RrdError> {
        let size = self.size;
        for (j, jt) in self.model.joints.iter().enumerate() {
            let k = sys.marker(&st.pos, &st.vel, &st.acc, jt.marker_i, &mut ws.work);
            let path = ep(&["machine", "joints", &jt.name]);
            if self.frames == 0 {
                self.rec.log_static(path.clone(), &rerun::TransformAxes3D::new((0.04 * size) as f32)).map_err(|e| self.err(e))?;
            }
            self.rec.log(path, &transform(&k.p, &k.r)).map_err(|e| self.err(e))?;
            if st.lambda.is_empty() {
                continue;
            }
            let (f, _, _) = sys.joint_reaction(st.t, &st.pos, &st.vel, &st.acc, &st.lambda, j, &mut ws.work);
            self.arrows.push(Arrows { t: st.t, path: ep(&["machine", "reactions", &jt.name]), quantity: REACTION.into(), origins: vec![f3(&k.p)], forces: vec![[f.x, f.y, f.z]], names: Some(vec![jt.name.clone()]) });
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
                let t = (!d.fixed).then_some(st.t);
                let mut defer = |target: Target, values: &[f64]| {
                    if !values.is_empty() && d.quantity != "-" {
                        self.colours.push(Colours { t, path: path.clone(), target, quantity: d.quantity.to_string(), values: values.iter().map(|v| *v as f32).collect() });
                    }
                };
                let res = match &d.shape {
                    Shape::Lines { strips, values } => {
                        defer(Target::Lines, values);
                        let s: Vec<Vec<[f32; 3]>> = strips.iter().map(|s| s.iter().map(a3).collect()).collect();
                        let (q, u) = split_unit(d.quantity);
                        let arch = rerun::LineStrips3D::new(s).with_radii([rerun::Radius::new_ui_points(3.0)]).with_labels(values.iter().map(|v| format!("{name}: {q} {}", eng(*v, u))));
                        if d.fixed { self.rec.log_static(path, &arch) } else { self.rec.log(path, &arch) }
                    }
                    Shape::Points { positions, radius, values } => {
                        defer(Target::Points, values);
                        let arch = rerun::Points3D::new(positions.iter().map(a3)).with_radii([*radius as f32]);
                        if d.fixed { self.rec.log_static(path, &arch) } else { self.rec.log(path, &arch) }
                    }
                    Shape::Forces { origins, forces } => {
                        // a few arrows get labels; a drum's picks would bury the scene in text
                        let names = (forces.len() <= 2).then(|| vec![name.clone(); forces.len()]);
                        self.arrows.push(Arrows { t: st.t, path, quantity: d.quantity.to_string(), origins: origins.iter().map(a3).collect(), forces: forces.clone(), names });
                        Ok(())
                    }
                    Shape::Mesh { vertices, triangles, values } => {
                        if !d.fixed && !mesh_frame {
                            continue;
                        }
                        let mut arch = rerun::Mesh3D::update_fields().with_vertex_positions(vertices.iter().map(a3));
                        if values.is_empty() {
                            arch = arch.with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(140, 120, 100, 255));
                        } else {
                            defer(Target::Mesh, values);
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

    /// Every channel of the run's recorder as a time series (columnar), grouped by unit under
    /// its sensor, plus the modal coordinates (once, named by mode and frequency; a modal
    /// sensor's channels are these) and the solver statistics collected by `frame`.
    pub fn series(&mut self, rec: &Recorder) -> Result<(), RrdError> {
        let t0 = Instant::now();
        if self.channels.is_empty() {
            self.set_channels(rec);
        }
        let shown: HashSet<String> = self.channels.iter().cloned().collect();
        for (name, data) in rec.names.iter().zip(&rec.data) {
            if shown.contains(name) {
                self.column(series_path(name), name.split_once('.').map(|p| p.1).unwrap_or(name), &rec.time, data)?;
            }
        }
        let times = self.times.clone();
        let modal = std::mem::take(&mut self.modal);
        for (b, body) in self.model.bodies.iter().enumerate() {
            let freqs = body.flex().map(|f| f.frequencies_hz.clone()).unwrap_or_default();
            for (k, v) in modal[b].iter().enumerate() {
                let label = match freqs.get(k) {
                    Some(f) => format!("q{} ({:.1} Hz) [-]", k + 1, f),
                    None => format!("q{} [-]", k + 1),
                };
                self.column(ep(&["modal", &body.name, &format!("q{}", k + 1)]), &label, &times, v)?;
            }
        }
        self.modal = modal;
        let (h, n, r) = (std::mem::take(&mut self.step_size), std::mem::take(&mut self.newton), std::mem::take(&mut self.rejected));
        self.column(ep(&["solver", "s", "step_size"]), "mean accepted step over the output interval [s]", &times, &h)?;
        self.column(ep(&["solver", "count", "newton_iterations"]), "Newton iterations per output interval [-]", &times, &n)?;
        self.column(ep(&["solver", "count", "rejected_steps"]), "rejected steps per output interval [-]", &times, &r)?;
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn column(&mut self, path: EntityPath, label: &str, t: &[f64], v: &[f64]) -> Result<(), RrdError> {
        self.rec.log_static(path.clone(), &rerun::SeriesLines::new().with_names([label.to_string()])).map_err(|e| self.err(e))?;
        let cols = rerun::Scalars::new(v.iter().copied()).columns_of_unit_batches().map_err(|e| self.err(e))?;
        self.rec.send_columns(path, [TimeColumn::new_duration_secs(SIM_TIME, t.iter().copied())], cols).map_err(|e| self.err(e))?;
        Ok(())
    }

    /// The first `count` system modes, each an animation of one period (timeline `mode_phase`)
    /// of the whole machine about the linearisation state, under `modes/<n>`, with a label;
    /// every body coloured by its total displacement (rigid motion and deformation) at the
    /// peak of the period, relative to the mode's largest.
    pub fn system_modes(&mut self, sys: &System<'_>, st: &State, modes: &Modes, count: usize) -> Result<(), RrdError> {
        let t0 = Instant::now();
        let l = &sys.layout;
        // the animations live on their own timeline only
        self.rec.reset_time();
        let count = count.min(modes.undamped.len());
        for (i, shape) in modes.shapes.iter().enumerate().take(count) {
            let n = (i + 1).to_string();
            let root = ["modes", n.as_str()];
            let at = |s: f64| {
                let delta: Vec<f64> = shape.iter().map(|v| s * v).collect();
                let mut pos = st.pos.clone();
                pos.retract(l, &delta);
                pos
            };
            // amplitude: the largest displacement of any drawn point is 5 % of the model's size
            // (display only; mode shapes have no physical amplitude), measured at a small
            // amplitude where the motion is linear in it; a rigid body's rotation counts with
            // half the model's size as its lever
            let smax = shape.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let eps = if smax > 0.0 { 1e-6 * self.size / smax } else { 0.0 };
            let small = at(eps);
            let mut dmax = largest(&self.total_displacements(sys, &st.pos, &small));
            for b in 0..self.model.bodies.len() {
                let vo = l.body_vel[b];
                dmax = dmax.max(eps * V3::new(shape[vo + 3], shape[vo + 4], shape[vo + 5]).norm() * 0.5 * self.size);
            }
            let amp = if dmax > 0.0 { 0.05 * self.size * eps / dmax } else { 0.0 };
            let peak = at(amp);
            let d_peak = self.total_displacements(sys, &st.pos, &peak);
            let top = largest(&d_peak);
            let scale = Scale::of(split_unit(MODE_DISP).0, "%", 0.0, 100.0);
            let colour = |d: f64| color(scale.colour(if top > 0.0 { 100.0 * d / top } else { 0.0 }));
            let tint: Vec<rerun::Color> = d_peak.iter().map(|(o, _)| colour(*o)).collect();
            let surface_colours: Vec<Vec<rerun::Color>> = d_peak.iter().map(|(_, nodes)| nodes.iter().map(|d| colour(*d)).collect()).collect();
            self.rec.log_static(ep(&["modes", &n, "label"]), &rerun::TextDocument::from_markdown(mode_label(modes, i, amp))).map_err(|e| self.err(e))?;
            self.log_body_statics(&root, Some(&tint))?;
            let nf = self.opts.mode_frames.max(4);
            for k in 0..nf {
                let pos = at((2.0 * std::f64::consts::PI * k as f64 / nf as f64).sin() * amp);
                self.rec.set_time_sequence(MODE_PHASE, k as i64);
                self.mode_frame(sys, &pos, &root, (k == 0).then_some(surface_colours.as_slice()))?;
            }
            self.modes += 1;
        }
        self.rec.disable_timeline(MODE_PHASE);
        self.mode_tabs = mode_tab_names(modes, count);
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Per body, the displacement between `a` and `b` [m] of its origin and of each surface
    /// node (rigid motion and deformation together).
    fn total_displacements(&self, sys: &System<'_>, a: &Positions, b: &Positions) -> Vec<(f64, Vec<f64>)> {
        let l = &sys.layout;
        self.model
            .bodies
            .iter()
            .enumerate()
            .map(|(bi, _)| {
                let (xa, xb) = (a.x(l, bi), b.x(l, bi));
                let (ra, rb) = (a.quat(l, bi).to_rotation_matrix().into_inner(), b.quat(l, bi).to_rotation_matrix().into_inner());
                let surf = &self.surfaces[bi];
                let nodes = if surf.nodes.is_empty() {
                    Vec::new()
                } else {
                    let (ua, ub) = (surf.positions(&surf.displacements(a.q(l, bi)), 1.0), surf.positions(&surf.displacements(b.q(l, bi)), 1.0));
                    ua.iter().zip(&ub).map(|(p, q)| ((xb + rb * V3::from(*q)) - (xa + ra * V3::from(*p))).norm()).collect()
                };
                ((xb - xa).norm(), nodes)
            })
            .collect()
    }

    /// Body `b`'s transform and, for a flexible body, its interface nodes at `pos` under
    /// `<root>/bodies/<body>`; returns the body's modal coordinates when it has a drawn surface.
    fn body_frame<'p>(&mut self, sys: &System<'_>, pos: &'p Positions, root: &[&str], b: usize) -> Result<Option<&'p [f64]>, RrdError> {
        let l = &sys.layout;
        let body = &self.model.bodies[b];
        let x = pos.x(l, b);
        let r = pos.quat(l, b).to_rotation_matrix().into_inner();
        self.rec.log(ep(&[root, &["bodies", &body.name]].concat()), &transform(&x, &r)).map_err(|e| self.err(e))?;
        let BodyKind::Flexible(f) = &body.kind else { return Ok(None) };
        let q = pos.q(l, b);
        let ip: Vec<[f32; 3]> = interface_positions(f, q).iter().map(a3).collect();
        self.rec.log(ep(&[root, &["bodies", &body.name, "interfaces"]].concat()), &rerun::Points3D::update_fields().with_positions(ip)).map_err(|e| self.err(e))?;
        Ok((!f.triangles.is_empty()).then_some(q))
    }

    /// Body transforms and surfaces of a mode animation frame; at the first frame the
    /// surfaces' colours per body (latest-at keeps them for the others).
    fn mode_frame(&mut self, sys: &System<'_>, pos: &Positions, root: &[&str], colours: Option<&[Vec<rerun::Color>]>) -> Result<(), RrdError> {
        let model = self.model;
        for (b, body) in model.bodies.iter().enumerate() {
            let Some(q) = self.body_frame(sys, pos, root, b)? else { continue };
            let surf = &self.surfaces[b];
            let v: Vec<[f32; 3]> = surf.positions(&surf.displacements(q), 1.0).iter().map(a3).collect();
            let mut arch = rerun::Mesh3D::update_fields().with_vertex_positions(v);
            if let Some(c) = colours {
                arch = arch.with_vertex_colors(c[b].clone());
            }
            self.rec.log(ep(&[root, &["bodies", &body.name, "surface"]].concat()), &arch).map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    /// The fixed scale of every coloured quantity, from all values the recording holds.
    fn scales(&self) -> BTreeMap<String, Scale> {
        let mut range: BTreeMap<String, (f64, f64)> = BTreeMap::new();
        let mut add = |q: &str, v: f64| {
            if v.is_finite() {
                let e = range.entry(q.to_string()).or_insert((f64::INFINITY, f64::NEG_INFINITY));
                *e = (e.0.min(v), e.1.max(v));
            }
        };
        for c in &self.colours {
            for v in &c.values {
                add(&c.quantity, *v as f64);
            }
        }
        let has_stress = self.surfaces.iter().any(|s| s.has_stress());
        for (b, p) in self.stress_peak.iter().enumerate() {
            if self.surfaces[b].has_stress() {
                p.iter().for_each(|v| add(STRESS, *v));
            }
        }
        if has_stress && !self.scene_frames.is_empty() {
            add(STRESS, 0.0);
        }
        if self.opts.amplify != 1.0 {
            for p in &self.disp_peak {
                p.iter().for_each(|v| add(ELASTIC, *v));
            }
            if self.disp_peak.iter().any(|p| !p.is_empty()) {
                add(ELASTIC, 0.0);
            }
        }
        if self.modes > 0 {
            add(MODE_DISP, 0.0);
            add(MODE_DISP, 100.0);
        }
        range
            .into_iter()
            .map(|(q, (lo, hi))| {
                let (name, unit) = split_unit(&q);
                // magnitudes (von Mises stress, displacement, shares) are never negative: their
                // scale starts at 0 whatever the smallest value seen
                let magnitude = q == STRESS || q == ELASTIC || q == MODE_DISP;
                (q.clone(), Scale::of(name, unit, if magnitude { 0.0 } else { lo }, hi))
            })
            .collect()
    }

    /// Colours of the flexible bodies' surfaces on the stress and displacement scales, at
    /// every scene frame (recomputed from the modal coordinates of that sample).
    fn surface_colours(&mut self, scales: &BTreeMap<String, Scale>) -> Result<(), RrdError> {
        let frames = self.scene_frames.clone();
        for (b, body) in self.model.bodies.iter().enumerate() {
            let surf = &self.surfaces[b];
            if surf.nodes.is_empty() {
                continue;
            }
            for &(sample, t) in &frames {
                let q: Vec<f64> = self.modal[b].iter().map(|qk| qk[sample]).collect();
                self.rec.set_duration_secs(SIM_TIME, t);
                if let Some(s) = scales.get(STRESS).filter(|_| surf.has_stress()) {
                    let v: Vec<f32> = surf.mises(&q).iter().map(|x| *x as f32).collect();
                    self.rec.log(ep(&["machine", "bodies", &body.name, "surface"]), &rerun::Mesh3D::update_fields().with_vertex_colors(s.colours(&v))).map_err(|e| self.err(e))?;
                }
                if let Some(s) = scales.get(ELASTIC) {
                    let v: Vec<f32> = surf.displacement(&q).iter().map(|x| *x as f32).collect();
                    self.rec.log(ep(&["machine", "bodies", &body.name, "surface_amplified"]), &rerun::Mesh3D::update_fields().with_vertex_colors(s.colours(&v))).map_err(|e| self.err(e))?;
                }
            }
            if let Some(s) = scales.get(STRESS).filter(|_| surf.has_stress()) {
                let f = colour::display_unit("Pa", s.max).1;
                let peak: Vec<f64> = self.stress_peak[b].iter().map(|v| v * f).collect();
                let times: Vec<f64> = frames.iter().map(|f| f.1).collect();
                let label = format!("peak von Mises stress of the surface [{}]", colour::display_unit("Pa", s.max).0);
                self.column(ep(&["stress", &body.name, "peak_mises"]), &label, &times, &peak)?;
            }
        }
        Ok(())
    }

    /// The deferred element colours and force arrows, on their fixed scales.
    fn element_colours_and_arrows(&mut self, scales: &BTreeMap<String, Scale>) -> Result<Vec<(String, f64)>, RrdError> {
        for c in std::mem::take(&mut self.colours) {
            let Some(s) = scales.get(&c.quantity) else { continue };
            let col = s.colours(&c.values);
            let res = match c.t {
                Some(t) => {
                    self.rec.set_duration_secs(SIM_TIME, t);
                    match c.target {
                        Target::Lines => self.rec.log(c.path, &rerun::LineStrips3D::update_fields().with_colors(col)),
                        Target::Points => self.rec.log(c.path, &rerun::Points3D::update_fields().with_colors(col)),
                        Target::Mesh => self.rec.log(c.path, &rerun::Mesh3D::update_fields().with_vertex_colors(col)),
                    }
                }
                None => match c.target {
                    Target::Lines => self.rec.log_static(c.path, &rerun::LineStrips3D::update_fields().with_colors(col)),
                    Target::Points => self.rec.log_static(c.path, &rerun::Points3D::update_fields().with_colors(col)),
                    Target::Mesh => self.rec.log_static(c.path, &rerun::Mesh3D::update_fields().with_vertex_colors(col)),
                },
            };
            res.map_err(|e| self.err(e))?;
        }
        // one arrow scale per load kind [m/N]
        let mut mags: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for a in &self.arrows {
            let e = mags.entry(a.quantity.clone()).or_default();
            e.extend(a.forces.iter().map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt()).filter(|m| *m > 0.0 && m.is_finite()));
        }
        let arrow_scale: BTreeMap<String, (f64, f64)> = mags
            .into_iter()
            .map(|(q, mut m)| {
                m.sort_by(f64::total_cmp);
                let typical = if m.is_empty() { 0.0 } else { m[((m.len() - 1) as f64 * TYPICAL).round() as usize] };
                let s = self.opts.force_scale.unwrap_or(if typical > 0.0 { ARROW_SHARE * self.size / typical } else { 0.0 });
                (q, (s, typical))
            })
            .collect();
        for a in std::mem::take(&mut self.arrows) {
            let (s, _) = arrow_scale[&a.quantity];
            let (_, unit) = split_unit(&a.quantity);
            self.rec.set_duration_secs(SIM_TIME, a.t);
            let mut arch = rerun::Arrows3D::from_vectors(a.forces.iter().map(|f| [(f[0] * s) as f32, (f[1] * s) as f32, (f[2] * s) as f32])).with_origins(a.origins);
            if let Some(names) = a.names {
                arch = arch.with_labels(names.iter().zip(&a.forces).map(|(n, f)| format!("{n}: {}", eng((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt(), unit))));
            }
            self.rec.log(a.path, &arch).map_err(|e| self.err(e))?;
        }
        Ok(arrow_scale
            .into_iter()
            .map(|(q, (s, typ))| {
                let u = split_unit(&q).1;
                let line = if s > 0.0 { format!("{q}: 1 m long per {} (typical load {}, drawn {:.0} % of the machine's size)", eng(1.0 / s, u), eng(typ, u), 100.0 * typ * s / self.size) } else { format!("{q}: no load in this recording") };
                (line, s)
            })
            .collect())
    }

    /// Colour bars: per scale an image and tick labels under `legend/<quantity>`.
    fn legends(&mut self, scales: &BTreeMap<String, Scale>, shown: &[String]) -> Result<(), RrdError> {
        for (q, s) in scales.iter().filter(|(q, _)| shown.contains(q)) {
            let k = legend_key(q);
            let (pos, lab) = colour::bar_ticks(s);
            self.rec.log_static(ep(&["legend", &k, "bar"]), &colour::bar_image(s)).map_err(|e| self.err(e))?;
            self.rec.log_static(ep(&["legend", &k, "ticks"]), &rerun::Points2D::new(pos).with_labels(lab).with_radii([rerun::Radius::new_ui_points(2.0)]).with_colors([color([230, 230, 230, 255])])).map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    /// The quantities that will get a colour scale (known from the first scene frame on).
    fn coloured_quantities(&self) -> Vec<String> {
        let mut q: Vec<String> = Vec::new();
        let mut add = |s: &str| {
            if !q.iter().any(|x| x == s) {
                q.push(s.to_string());
            }
        };
        if self.frames > 0 && self.surfaces.iter().any(|s| s.has_stress()) {
            add(STRESS);
        }
        if self.frames > 0 && self.opts.amplify != 1.0 && self.flexible().next().is_some() {
            add(ELASTIC);
        }
        for c in &self.colours {
            add(&c.quantity);
        }
        if !self.mode_tabs.is_empty() {
            // a modes recording shows the modes only: their colours are the one scale in view
            return vec![MODE_DISP.to_string()];
        }
        q
    }

    fn send_layout(&mut self) -> Result<(), RrdError> {
        let legends: Vec<(EntityPath, String)> = self
            .coloured_quantities()
            .iter()
            .map(|q| {
                let (name, unit) = split_unit(q);
                (ep(&["legend", &legend_key(q)]), if unit.is_empty() { name.to_string() } else { format!("colours: {name}") })
            })
            .collect();
        blueprint::send(&self.rec, &self.layout(&legends)).map_err(|e| self.err(e))?;
        self.layout_sent = true;
        Ok(())
    }

    /// The layout: the machine (true scale, coloured by stress) and the amplified deformation
    /// over the undeformed outline, a tab per mode, the time series per sensor grouped by unit,
    /// the info text and the colour bars; every 3D view framed on the machine.
    fn layout(&self, legends: &[(EntityPath, String)]) -> Node {
        let camera = Some(Camera::framing(self.bbox.0, self.bbox.1));
        let machine = ep(&["machine"]);
        let mut left = Vec::new();
        if self.frames > 0 && self.mode_tabs.is_empty() {
            let mut views = Vec::new();
            let mut contents = vec![under(&machine)];
            let mut deformed = vec![under(&ep(&["machine", "bodies"]))];
            for b in self.flexible() {
                contents.push(except(&ep(&["machine", "bodies", &b.name, "surface_amplified"])));
                contents.push(except(&ep(&["machine", "bodies", &b.name, "outline"])));
                deformed.push(except(&ep(&["machine", "bodies", &b.name, "surface"])));
            }
            let title = if self.surfaces.iter().any(|s| s.has_stress()) { "machine (true scale, von Mises stress)" } else { "machine" };
            views.push(Node::view("3D", title, EntityPath::root(), contents, camera));
            if self.opts.amplify != 1.0 && self.flexible().next().is_some() {
                views.push(Node::view("3D", format!("elastic deformation x {} over the undeformed outline", self.opts.amplify), EntityPath::root(), deformed, camera));
            }
            left.push(Node::tabs(None, views));
        }
        if !self.mode_tabs.is_empty() {
            let tabs = self
                .mode_tabs
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let n = (i + 1).to_string();
                    let root = ep(&["modes", &n]);
                    Node::vertical(
                        Some(name.clone()),
                        vec![
                            Node::view("3D", name.clone(), EntityPath::root(), vec![under(&root)], camera),
                            Node::view("TextDocument", format!("mode {n} label"), ep(&["modes", &n, "label"]), vec![under(&ep(&["modes", &n, "label"])), format!("+ {}", ep(&["modes", &n, "label"]))], None),
                        ],
                        Some(vec![4.0, 1.0]),
                    )
                })
                .collect();
            left.push(Node::tabs(None, tabs));
        }
        let mut right = Vec::new();
        let series = self.series_tabs();
        if !series.is_empty() {
            right.push(Node::tabs(None, series));
        }
        // the colour bars first (the stress one opens), then the info text
        let mut bottom: Vec<Node> = legends.iter().map(|(root, title)| Node::view("2D", title.clone(), root.clone(), vec![under(root)], None)).collect();
        bottom.push(Node::view("TextDocument", "info", ep(&["info"]), vec![format!("+ {}", ep(&["info"]))], None));
        right.push(Node::tabs(None, bottom));
        let shares = (right.len() == 2).then(|| vec![3.0, 2.0]);
        Node::horizontal(vec![Node::vertical(None, left, None), Node::vertical(None, right, shares)], Some(vec![3.0, 2.0]))
    }

    /// A tab per sensor with a view per unit group, the modal coordinates per body, the peak
    /// stress, and the solver statistics.
    fn series_tabs(&self) -> Vec<Node> {
        let mut groups: Vec<(String, Vec<(EntityPath, String)>)> = Vec::new();
        for ch in &self.channels {
            let (sensor, _) = ch.split_once('.').unwrap_or((ch.as_str(), ""));
            let path = series_path(ch);
            let group = EntityPath::new(path.iter().take(3).cloned().collect());
            let gname = group_name(ch);
            match groups.iter_mut().find(|g| g.0 == sensor) {
                Some(g) => {
                    if !g.1.iter().any(|(p, _)| *p == group) {
                        g.1.push((group, gname));
                    }
                }
                None => groups.push((sensor.to_string(), vec![(group, gname)])),
            }
        }
        let mut tabs: Vec<Node> = groups.into_iter().map(|(sensor, views)| Node::vertical(Some(sensor), views.into_iter().map(|(g, name)| Node::view("TimeSeries", name, g.clone(), vec![under(&g)], None)).collect(), None)).collect();
        let modal: Vec<Node> = self
            .model
            .bodies
            .iter()
            .filter(|b| b.n_modes() > 0)
            .map(|b| {
                let o = ep(&["modal", &b.name]);
                Node::view("TimeSeries", format!("{} modal coordinates [-]", b.name), o.clone(), vec![under(&o)], None)
            })
            .collect();
        let run = !self.channels.is_empty();
        if !modal.is_empty() && run {
            tabs.push(Node::vertical(Some("modal coordinates".into()), modal, None));
        }
        let stress: Vec<Node> = self
            .model
            .bodies
            .iter()
            .zip(&self.surfaces)
            .filter(|(_, s)| s.has_stress())
            .map(|(b, _)| {
                let o = ep(&["stress", &b.name]);
                Node::view("TimeSeries", format!("{} peak von Mises stress", b.name), o.clone(), vec![under(&o)], None)
            })
            .collect();
        if !stress.is_empty() && run {
            tabs.push(Node::vertical(Some("stress".into()), stress, None));
        }
        if run {
            tabs.push(Node::vertical(
                Some("solver".into()),
                vec![
                    Node::view("TimeSeries", "mean step size [s]", ep(&["solver", "s"]), vec![under(&ep(&["solver", "s"]))], None),
                    Node::view("TimeSeries", "Newton iterations and rejected steps per output interval [-]", ep(&["solver", "count"]), vec![under(&ep(&["solver", "count"]))], None),
                ],
                None,
            ));
        }
        tabs
    }

    /// The info text: model, units, colour scales with their values, arrow scales.
    fn info(&self, scales: &BTreeMap<String, Scale>, arrows: &[(String, f64)]) -> String {
        let mut s = format!(
            "# flexcut recording: {}\n\nmodel: `{}` ({})\n\nrecording id: `{}`\n\n- units: SI inside; values shown in the units engineers read (kN, MPa, mm)\n- flexible bodies: `surface` at true scale, coloured by von Mises stress; `surface_amplified` with the elastic deformation x {}, coloured by its magnitude, over the faint undeformed `outline` (its own view)\n- scene every {} output samples, changing meshes every {} scene frames\n\n## Colour scales (fixed over the recording)\n",
            self.what,
            self.model.name,
            self.model.source.display(),
            self.id,
            self.opts.amplify,
            self.opts.every,
            self.opts.mesh_every
        );
        for sc in scales.values() {
            s.push_str(&format!("- {}\n", sc.describe()));
        }
        if !arrows.is_empty() {
            s.push_str("\n## Force arrows (one scale per load kind)\n");
            for (line, _) in arrows {
                s.push_str(&format!("- {line}\n"));
            }
        }
        s
    }

    /// Logs the colours, arrows, legends, info and layout, flushes, closes and renames the file
    /// to its target name.
    pub fn finish(mut self) -> Result<Summary, RrdError> {
        let t0 = Instant::now();
        let scales = self.scales();
        // before the deferred colours are used up: they say which quantities the layout shows
        let shown = self.coloured_quantities();
        self.surface_colours(&scales)?;
        let arrows = self.element_colours_and_arrows(&scales)?;
        self.legends(&scales, &shown)?;
        let info = self.info(&scales, &arrows);
        self.rec.log_static(ep(&["info"]), &rerun::TextDocument::from_markdown(info)).map_err(|e| self.err(e))?;
        if !self.layout_sent {
            self.send_layout()?;
        }
        let werr = |msg: String| RrdError::Write { path: self.path.clone(), msg };
        self.rec.flush_blocking().map_err(|e| werr(e.to_string()))?;
        let Recording { rec, tmp, path, frames, samples, modes, seconds, id, warnings, .. } = self;
        drop(rec);
        std::fs::rename(&tmp.path, &path).map_err(|e| RrdError::Write { path: path.clone(), msg: format!("renaming {}: {e}", tmp.path.display()) })?;
        tmp.keep();
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        let scales = scales.values().map(|s| crate::ScaleSummary { quantity: s.title(), min: s.min(), max: s.max, unit: s.unit.clone() }).collect();
        Ok(Summary { path, id, bytes, frames, samples, modes, seconds: seconds + t0.elapsed().as_secs_f64(), scales, warnings })
    }
}

/// The largest displacement [m] of `total_displacements`' body origins and surface nodes.
fn largest(d: &[(f64, Vec<f64>)]) -> f64 {
    d.iter().flat_map(|(o, nodes)| std::iter::once(*o).chain(nodes.iter().copied())).fold(0.0, f64::max)
}

/// A unit group's view name: "fx, fy, fz [N]"; per-item channels "p1.Z" as "p*: X, Y, Z [N]".
fn group_name(ch: &str) -> String {
    let (_, rest) = ch.split_once('.').unwrap_or(("", ch));
    let (_, unit) = split_unit(rest);
    let item = rest.split_once('.').map(|(i, _)| i.trim_end_matches(|c: char| c.is_ascii_digit()));
    match item {
        Some(p) => format!("per item ({p}1, {p}2, ...) [{unit}]"),
        None => format!("[{}]", if unit.is_empty() { "-" } else { unit }).replace("[[", "["),
    }
}

/// The label of mode `i`: frequency, its damped partner, energy shares, amplitude.
fn mode_label(modes: &Modes, i: usize, amp: f64) -> String {
    let m = &modes.undamped[i];
    let shares: Vec<String> = modes.bodies.iter().zip(&m.kinetic_share).filter(|(_, s)| **s > 0.005).map(|(b, s)| format!("{b} {:.1} %", 100.0 * s)).collect();
    let strain: Vec<String> = modes.bodies.iter().zip(&m.strain_share).filter(|(_, s)| **s > 0.005).map(|(b, s)| format!("{b} {:.1} %", 100.0 * s)).collect();
    let damped = match modes.pairs.get(i).copied().flatten() {
        Some(p) => {
            let d = &modes.damped[p.damped];
            format!("{:.4} Hz, damping ratio {:.4} (same shape: MAC {:.3})", d.frequency_hz, d.damping_ratio, p.mac)
        }
        None if modes.real.iter().any(|r| r.kind == flexcut_dynamics::linear::RealKind::Overdamped { of: i }) => "overdamped (real poles)".into(),
        None => "no damped mode of this shape (mixed by damping)".into(),
    };
    let range = match m.reduction_limit_hz {
        Some(l) if m.beyond_reduction() => format!("\n- **above the reduction's range**: the super-elements it moves keep fixed-interface modes up to {l:.1} Hz"),
        _ => String::new(),
    };
    format!(
        "## System mode {}: {:.4} Hz\n\n- damped: {damped}\n- kinetic energy share: {}\n- strain energy share: {}{range}\n- colours: displacement relative to the mode's largest (0 .. 100 %)\n- animation amplitude: x {amp:.3e} (display scale)",
        i + 1,
        m.frequency_hz,
        shares.join(", "),
        if strain.is_empty() { "-".into() } else { strain.join(", ") }
    )
}

/// The entity path part of a quantity's legend: "von Mises stress [Pa]" -> "von_Mises_stress".
fn legend_key(quantity: &str) -> String {
    slug(split_unit(quantity).0)
}

/// Slug of a unit for an entity path part: "m/s^2" -> "m_per_s2", "" -> "dimensionless".
pub(crate) fn unit_slug(unit: &str) -> String {
    slug(if unit.is_empty() || unit == "-" { "dimensionless" } else { unit })
}

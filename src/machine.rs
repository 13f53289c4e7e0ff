//! Machine-model commands: simulate, equilibrium, system-modes.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use flexcut_dynamics::initial;
use flexcut_dynamics::linear;
use flexcut_dynamics::statics;
use flexcut_dynamics::{Integrator, Recorder, State, System, Workspace, run};
use flexcut_model::Model;
use serde_json::json;

use crate::progress::Phases;

pub fn load(path: &PathBuf) -> Result<Model> {
    let m = flexcut::load_model(path)?;
    for w in &m.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(m)
}

/// Assembly, consistent velocities or static equilibrium, and (for a time integration)
/// consistent accelerations. Without `dynamic` the multipliers stay those of the static
/// solution (the reactions of `equilibrium` are its own, not a re-solve's round-off).
fn start(sys: &System<'_>, ws: &mut Workspace, equilibrium: bool, dynamic: bool, phases: &mut Phases) -> Result<(State, Option<statics::StaticsReport>)> {
    let mut st = State::initial(sys);
    let t = Instant::now();
    initial::assemble(sys, &mut st, ws)?;
    phases.add("assembly", t);
    let mut rep = None;
    if equilibrium {
        let t = Instant::now();
        rep = Some(statics::equilibrium(sys, &mut st, ws)?);
        phases.add("equilibrium", t);
    } else {
        initial::velocities(sys, &mut st, ws)?;
    }
    if dynamic {
        initial::accelerations(sys, &mut st, ws)?;
    }
    Ok((st, rep))
}

/// Samples appended to outputs.csv per block [-]: 1 s of a 500 Hz output, so a run that is
/// killed loses at most that much.
const CSV_BLOCK: usize = 500;

/// outputs.csv written as the run goes: the header first, then blocks of samples, flushed.
struct CsvStream {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    written: usize,
    error: Option<std::io::Error>,
}

impl CsvStream {
    /// Appends to an existing outputs.csv that holds `rec`'s samples (a resumed run).
    fn append_to(path: PathBuf, rec: &Recorder) -> Result<Self> {
        let f = std::fs::OpenOptions::new().append(true).open(&path).with_context(|| format!("cannot append to {}", path.display()))?;
        Ok(Self { path, file: std::io::BufWriter::new(f), written: rec.time.len(), error: None })
    }

    fn create(path: PathBuf, rec: &Recorder) -> Result<Self> {
        use std::io::Write;
        let f = std::fs::File::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
        let mut file = std::io::BufWriter::new(f);
        file.write_all(rec.csv_header().as_bytes()).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Self { path, file, written: 0, error: None })
    }

    /// Appends the samples not written yet once a block is full (or all of them, `all`).
    fn append(&mut self, rec: &Recorder, all: bool) {
        use std::io::Write;
        let n = rec.time.len();
        if self.error.is_some() || n == self.written || (!all && n - self.written < CSV_BLOCK) {
            return;
        }
        let r = self.file.write_all(rec.csv_rows(self.written..n).as_bytes()).and_then(|_| self.file.flush());
        match r {
            Ok(()) => self.written = n,
            Err(e) => self.error = Some(e),
        }
    }

    fn finish(mut self, rec: &Recorder) -> Result<()> {
        self.append(rec, true);
        match self.error {
            Some(e) => Err(anyhow::anyhow!("cannot write {}: {e}", self.path.display())),
            None => Ok(()),
        }
    }
}

/// Checkpoint options of `simulate`.
pub struct Checkpoints {
    /// simulated time between checkpoints [s] (0: none)
    pub every: f64,
    /// continue the run in the output directory from its checkpoint
    pub resume: bool,
}

/// What `simulate` does with every sample and checkpoint of the run.
struct Outputs<'a, 'm> {
    sys: &'a System<'m>,
    rec: Recorder,
    stream: CsvStream,
    rrd: Option<flexcut_rerun::Recording<'m>>,
    rrd_err: Option<flexcut_rerun::RrdError>,
    bar: crate::progress::Bar,
    h: f64,
    /// checkpoint file, and the header fields that do not change
    ck_path: PathBuf,
    model: PathBuf,
    model_sha256: String,
    /// why the last checkpoint failed (a run goes on without it)
    ck_err: Option<String>,
    ck_written: usize,
    ck_last_t: Option<f64>,
}

impl flexcut_dynamics::Observer for Outputs<'_, '_> {
    fn sample(&mut self, st: &State, ws: &mut Workspace) {
        self.rec.sample(self.sys, st, ws);
        self.stream.append(&self.rec, false);
        if let Some(r) = self.rrd.as_mut() {
            if self.rrd_err.is_none() {
                self.rrd_err = r.frame(self.sys, st, ws).err();
            }
        }
        self.bar.set((st.t / self.h) as u64);
    }

    fn checkpoint(&mut self, ck: Result<flexcut_dynamics::Checkpoint, flexcut_dynamics::CheckpointError>) {
        let ck = match ck {
            Ok(ck) => ck,
            Err(e) => {
                self.ck_err = Some(e.to_string());
                return;
            }
        };
        // the samples a resumed run keeps must be on disk before the checkpoint names them
        self.stream.append(&self.rec, true);
        if let Some(e) = &self.stream.error {
            self.ck_err = Some(format!("cannot write {}: {e}", self.stream.path.display()));
            return;
        }
        let t = ck.t;
        let header = crate::checkpoint::Header { model_sha256: self.model_sha256.clone(), model: self.model.clone(), step_s: self.h, samples: self.rec.time.len(), unwrap: self.rec.unwrap_memory(), checkpoint: ck, histories: vec![] };
        match crate::checkpoint::write(&self.ck_path, header) {
            Ok(()) => {
                self.ck_written += 1;
                self.ck_last_t = Some(t);
            }
            Err(e) => self.ck_err = Some(format!("{e:#}")),
        }
    }
}

/// Where a resumed run continues from: its state and cursor, the samples so far.
fn resume(path: &std::path::Path, out: &std::path::Path, model_sha256: &str, h: f64, duration: f64, integ: &mut Integrator<'_, '_>, rec: &mut Recorder) -> Result<(State, flexcut_dynamics::Cursor, usize, String)> {
    let ck_path = out.join(crate::checkpoint::FILE);
    let header = crate::checkpoint::read(&ck_path)?;
    if header.model_sha256 != model_sha256 {
        bail!("{}: written by a run of {} with other contents (model file or super-elements changed since); it cannot continue a run of {}", ck_path.display(), header.model.display(), path.display());
    }
    if header.step_s != h {
        bail!("{}: the run used --step {} s; resume it with the same step (not {h} s)", ck_path.display(), header.step_s);
    }
    if duration <= header.checkpoint.t {
        bail!("--duration {duration}: the checkpoint in {} is at t = {} s; give a longer duration to continue", ck_path.display(), header.checkpoint.t);
    }
    if header.samples as u64 != header.checkpoint.cursor.n_out {
        bail!("{}: {} samples in outputs.csv but {} taken by the run; the file is inconsistent", ck_path.display(), header.samples, header.checkpoint.cursor.n_out);
    }
    rec.set_unwrap_memory(&header.unwrap).map_err(|e| anyhow::anyhow!("{}: {e}", ck_path.display()))?;
    // the samples up to the checkpoint, from outputs.csv; the rows after it are dropped
    let csv = out.join("outputs.csv");
    let text = std::fs::read_to_string(&csv).with_context(|| format!("cannot read {} to resume the run", csv.display()))?;
    let mut lines = text.lines();
    let head = rec.csv_header();
    if lines.next() != Some(head.trim_end()) {
        bail!("{}: its header is not this model's channels; it cannot be continued", csv.display());
    }
    // the kept rows as written (header and the checkpoint's samples), to cut the file back to
    let mut kept = head.clone();
    for (i, line) in lines.take(header.samples).enumerate() {
        kept.push_str(line);
        kept.push('\n');
        let v: Vec<f64> = line.split(',').map(str::parse).collect::<Result<_, _>>().map_err(|_| anyhow::anyhow!("{} line {}: not a row of numbers", csv.display(), i + 2))?;
        rec.push_row(v[0], &v[1..]).map_err(|e| anyhow::anyhow!("{} line {}: {e}", csv.display(), i + 2))?;
    }
    if rec.time.len() != header.samples {
        bail!("{}: {} samples, the checkpoint was taken after {}; the outputs were changed since", csv.display(), rec.time.len(), header.samples);
    }
    let samples = header.samples;
    let (st, cursor) = flexcut_dynamics::checkpoint::restore(integ, header.checkpoint).map_err(|e| anyhow::anyhow!("{}: {e}", ck_path.display()))?;
    Ok((st, cursor, samples, kept))
}

pub fn simulate(path: PathBuf, duration: Option<f64>, step: Option<f64>, out: PathBuf, rrd: &crate::RrdArgs, ck: &Checkpoints) -> Result<()> {
    let mut phases = Phases::default();
    let t = Instant::now();
    let model = load(&path)?;
    phases.add("load", t);
    let sys = System::new(&model);
    let s = &model.solver;
    let duration = duration.unwrap_or(s.duration);
    let h = step.unwrap_or(s.step);
    check_span("--duration", duration, h)?;
    if !(ck.every.is_finite() && ck.every >= 0.0) {
        bail!("--checkpoint-every {}: expected a simulated time >= 0 s (0: no checkpoints)", ck.every);
    }
    // output samples of the run: one per output interval, else one per step
    let samples = (duration / s.output_interval.unwrap_or(h)).ceil() as usize + 1;
    let rrd_opts = rrd.options(samples)?;
    let mut integ = Integrator::new(&sys, s.rho_inf);
    crate::signals::install();
    integ.interrupt = Some(crate::signals::flag());
    let model_sha256 = crate::checkpoint::fingerprint(&path, &model)?;
    let mut rec = Recorder::with_energy(&sys);
    let csv = out.join("outputs.csv");
    let (mut st, srep, cursor) = if ck.resume {
        let (st, cursor, n, kept) = resume(&path, &out, &model_sha256, h, duration, &mut integ, &mut rec)?;
        // outputs.csv cut back to the checkpoint's samples before the run appends to it
        flexcut_fe::write_atomic(&csv, kept.as_bytes())?;
        eprintln!("resuming {} from its checkpoint at t = {:.6} s ({n} samples kept)", path.display(), st.t);
        (st, None, Some(cursor))
    } else {
        let (st, srep) = start(&sys, &mut integ.ws, s.start_from_equilibrium, true, &mut phases)?;
        (st, srep, None)
    };
    let resumed_from = cursor.as_ref().map(|_| st.t);
    // the directory is marked incomplete before its outputs are touched, so that `post` and
    // `fatigue` refuse a directory a killed run left half-written
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let summary_path = out.join("summary.json");
    let marker = json!({"completed": false, "model": path, "status": "running, or stopped without closing its files (killed or crashed)", "pid": std::process::id(), "resumed_from_s": resumed_from});
    flexcut_fe::write_atomic(&summary_path, serde_json::to_string_pretty(&marker)?.as_bytes())?;
    let stream = match resumed_from {
        Some(_) => CsvStream::append_to(csv.clone(), &rec)?,
        None => CsvStream::create(csv.clone(), &rec)?,
    };
    let rrd_rec = match &rrd.rrd {
        Some(p) => {
            let mut r = flexcut_rerun::Recording::create(p, &model, &format!("simulate {}", path.display()), rrd_opts)?;
            r.set_channels(&rec);
            Some(r)
        }
        None => None,
    };
    let t = Instant::now();
    let n_steps = (duration / h).ceil() as u64;
    let ck_path = out.join(crate::checkpoint::FILE);
    let mut obs = Outputs { sys: &sys, rec, stream, rrd: rrd_rec, rrd_err: None, bar: crate::progress::Bar::new(n_steps, "simulate"), h, ck_path, model: path.clone(), model_sha256, ck_err: None, ck_written: 0, ck_last_t: None };
    let plan = flexcut_dynamics::Plan { checkpoint_every: (ck.every > 0.0).then_some(ck.every), resume: cursor };
    let outcome = flexcut_dynamics::run_planned(&mut integ, &mut st, duration, h, s.output_interval, &plan, &mut obs);
    let Outputs { rec, stream, rrd: rrd_rec, rrd_err, bar, ck_err, ck_written, ck_last_t, ck_path, .. } = obs;
    bar.finish();
    stream.finish(&rec)?;
    if let Some(e) = &ck_err {
        integ.ws.stats.warn(format!("checkpoint not written: {e}"));
    }
    let checkpoints = json!({"every_s": ck.every, "written": ck_written, "last_t_s": ck_last_t, "file": ck_last_t.map(|_| ck_path.clone()), "resumed_from_s": resumed_from});
    let stopped = match outcome {
        Ok(()) => None,
        Err(flexcut_dynamics::StepError::Interrupted { t }) => Some(t),
        Err(e) => {
            let failed = json!({"completed": false, "model": path, "status": format!("failed: {e}"), "samples": rec.time.len(), "solver": &integ.ws.stats, "energy": integ.ws.energy.summary(&sys), "checkpoints": checkpoints});
            flexcut_fe::write_atomic(&summary_path, serde_json::to_string_pretty(&failed)?.as_bytes())?;
            return Err(anyhow::Error::new(e).context(format!("simulating {} (outputs.csv holds the samples up to the failure; summary.json says \"completed\": false)", path.display())));
        }
    };
    if let Some(e) = rrd_err {
        return Err(e.into());
    }
    phases.add("integrate", t);
    let rrd_summary = match rrd_rec {
        Some(mut r) => {
            r.series(&rec)?;
            let s = r.finish()?;
            phases.extra("recording", s.seconds);
            crate::report_recording(&s);
            Some(s)
        }
        None => None,
    };
    let stats = &integ.ws.stats;
    let energy = integ.ws.energy.summary(&sys);
    let status = match stopped {
        Some(t) => format!("stopped by {} at t = {t:.6} s of {duration} s", crate::signals::received().unwrap_or("a request")),
        None => "completed".to_string(),
    };
    let summary = json!({
        "completed": stopped.is_none(),
        "status": status,
        "model": path,
        "duration_s": duration,
        "step_s": h,
        "samples": rec.time.len(),
        "channels": rec.names,
        "solver": stats,
        "energy": &energy,
        "steps_per_second": stats.steps as f64 / stats.wall_seconds.max(1e-12),
        "equilibrium": srep,
        "checkpoints": checkpoints,
        "recording": rrd_summary,
        "timings_s": phases.map(),
    });
    flexcut_fe::write_atomic(&summary_path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    println!(
        "{} steps ({} rejected), {} Newton iterations, {} factorisations in {:.3} s ({:.0} steps/s); max |Phi| {:.2e}; wrote {} ({} samples x {} channels) and summary.json",
        stats.steps,
        stats.rejected_steps,
        stats.newton_iterations,
        stats.factorizations,
        stats.wall_seconds,
        stats.steps as f64 / stats.wall_seconds.max(1e-12),
        stats.max_constraint_violation,
        csv.display(),
        rec.time.len(),
        rec.names.len()
    );
    println!(
        "energy: {:.4e} J passed through the machine; the integrator added {:.3e} J ({:+.2e} of it; negative: numerical damping); per source in summary.json `energy`, over time in the energy.* columns",
        energy.throughput_j, energy.numerical_j, energy.numerical_share
    );
    if let Some(t) = ck_last_t {
        println!("checkpoint: {} at t = {t:.6} s ({ck_written} written this run); continue a stopped run with `flexcut simulate --resume --out {}`", ck_path.display(), out.display());
    }
    for w in stats.warnings.iter().take(10) {
        eprintln!("warning: {w}");
    }
    let more = stats.warnings.len().saturating_sub(10) + stats.warnings_dropped;
    if more > 0 {
        eprintln!("warning: {more} more warnings ({} in summary.json `solver.warnings`, {} counted in `solver.warnings_dropped`)", stats.warnings.len().saturating_sub(10), stats.warnings_dropped);
    }
    phases.print();
    if let Some(t) = stopped {
        bail!("{status}: {} holds the samples up to t = {t:.6} s and summary.json says \"completed\": false", csv.display());
    }
    Ok(())
}

pub fn equilibrium(path: PathBuf, as_json: bool) -> Result<()> {
    let mut phases = Phases::default();
    let model = load(&path)?;
    let sys = System::new(&model);
    let mut ws = Workspace::new(&sys);
    let (st, rep) = start(&sys, &mut ws, true, false, &mut phases)?;
    let mut rec = Recorder::new(&sys);
    rec.statics = true;
    rec.sample(&sys, &st, &mut ws);
    let rep = rep.unwrap();
    let bodies: Vec<_> = model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let x = st.pos.x(&sys.layout, b);
            let q = st.pos.quat(&sys.layout, b);
            json!({"name": body.name, "position_m": [x.x, x.y, x.z], "rpy_rad": flexcut_model::geom::rpy(&q), "modal": st.pos.q(&sys.layout, b)})
        })
        .collect();
    let reactions: Vec<_> = model
        .joints
        .iter()
        .enumerate()
        .map(|(j, jt)| {
            let (f, t, _) = sys.joint_reaction(st.t, &st.pos, &st.vel, &st.acc, &st.lambda, j, &mut ws.work);
            json!({"joint": jt.name, "force_world_N": [f.x, f.y, f.z], "torque_world_Nm": [t.x, t.y, t.z]})
        })
        .collect();
    let out = json!({"iterations": rep.iterations, "residual": rep.residual, "constraint_violation": rep.constraint_violation, "support_forces_N": rep.support_forces, "bodies": bodies, "reactions": reactions,
        "sensors": rec.names.iter().zip(&rec.data).map(|(n, d)| (n.clone(), d[0])).collect::<std::collections::BTreeMap<_, _>>()});
    if as_json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("static equilibrium in {} Newton iterations, residual {:.2e}, max |Phi| {:.2e}", rep.iterations, rep.residual, rep.constraint_violation);
        for b in &bodies {
            println!("  {:<20} at {}", b["name"].as_str().unwrap(), b["position_m"]);
        }
        for r in &reactions {
            println!("  joint {:<16} force {} N, torque {} N m (world)", r["joint"].as_str().unwrap(), r["force_world_N"], r["torque_world_Nm"]);
        }
        for (k, v) in out["support_forces_N"].as_array().unwrap().iter().enumerate() {
            println!("  support {:<14} {} N", model.supports[k].name, v);
        }
    }
    phases.print();
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub fn system_modes(path: PathBuf, as_json: bool, at_start: bool, at_time: Option<f64>, fmax: Option<f64>, frf: Option<String>, frf_range: String, frf_out: Option<PathBuf>, plot: Option<PathBuf>, rrd: &crate::RrdArgs) -> Result<()> {
    let rrd_opts = rrd.options(1)?;
    let mut phases = Phases::default();
    let model = load(&path)?;
    if let Some(t) = at_time {
        check_span("--at-time", t, model.solver.step)?;
    }
    let sys = System::new(&model);
    let mut integ = Integrator::new(&sys, model.solver.rho_inf);
    let (mut st, _) = match at_time {
        Some(_) => start(&sys, &mut integ.ws, model.solver.start_from_equilibrium, true, &mut phases)?,
        None => start(&sys, &mut integ.ws, !at_start, false, &mut phases)?,
    };
    let at = match at_time {
        Some(t_lin) => {
            let t = Instant::now();
            run(&mut integ, &mut st, t_lin, model.solver.step, None, &mut |_, _| {}).with_context(|| format!("simulating {} to t = {t_lin} s", path.display()))?;
            phases.add("integrate", t);
            format!("t = {t_lin} s of a simulation")
        }
        None if at_start => "the assembled initial configuration".to_string(),
        None => "the static equilibrium".to_string(),
    };
    let mut ws = integ.ws;
    let t = Instant::now();
    let lin = linear::linearize(&sys, &st, &mut ws)?;
    let modes = linear::modes(&sys, &lin)?;
    phases.add("linearise + modes", t);
    if let Some(f) = fmax {
        if !(f.is_finite() && f > 0.0) {
            bail!("--fmax {f}: expected a frequency > 0 Hz");
        }
    }
    // the undamped modes shown (ascending, so a prefix)
    let shown: Vec<usize> = (0..modes.undamped.len()).filter(|&i| fmax.is_none_or(|f| modes.undamped[i].frequency_hz <= f)).collect();
    let mut rrd_summary = None;
    if let Some(p) = &rrd.rrd {
        let t = Instant::now();
        let mut r = flexcut_rerun::Recording::create(p, &model, &format!("system modes of {} at {at}", path.display()), rrd_opts)?;
        r.set_modes(&modes, shown.len());
        r.frame(&sys, &st, &mut ws)?;
        r.system_modes(&sys, &st, &modes, shown.len())?;
        let s = r.finish()?;
        phases.add("recording", t);
        crate::report_recording(&s);
        rrd_summary = Some(s);
    }
    let und: Vec<f64> = shown.iter().map(|&i| modes.undamped[i].frequency_hz).collect();
    if let Some(stem) = &plot {
        let labels: Vec<String> = shown
            .iter()
            .map(|&i| (i, &modes.undamped[i]))
            .map(|(i, m)| {
                let (b, s) = m.kinetic_share.iter().enumerate().fold((0, 0.0), |a, (k, &s)| if s > a.1 { (k, s) } else { a });
                format!("{} {} {:.0}%", i + 1, modes.bodies.get(b).map(|s| s.as_str()).unwrap_or("-"), 100.0 * s)
            })
            .collect();
        let files = flexcut_post::plot::bars(stem, &format!("system modes of {} at {at}", model.name), "undamped frequency [Hz]", &labels, &und, true)?;
        eprintln!("wrote {}", files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let damped_f: Vec<f64> = modes.damped.iter().map(|m| m.frequency_hz).collect();
    let damped_z: Vec<f64> = modes.damped.iter().map(|m| m.damping_ratio).collect();
    if let Some(spec) = &frf {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 4 {
            bail!("--frf {spec}: expected FROM_MARKER:dx,dy,dz:TO_MARKER:dx,dy,dz");
        }
        let dir = |s: &str| -> Result<[f64; 3]> {
            let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().with_context(|| format!("--frf direction '{s}'"))?;
            if v.len() != 3 {
                bail!("--frf direction '{s}': three numbers");
            }
            if !(v.iter().all(|x| x.is_finite()) && v.iter().any(|x| *x != 0.0)) {
                bail!("--frf direction '{s}': expected a finite, non-zero direction (a zero one gives an all-zero response)");
            }
            Ok([v[0], v[1], v[2]])
        };
        let mi = model.marker_index(parts[0]).with_context(|| format!("--frf: no marker '{}'", parts[0]))?;
        let mo = model.marker_index(parts[2]).with_context(|| format!("--frf: no marker '{}'", parts[2]))?;
        let r: Vec<f64> = frf_range.split(',').map(|x| x.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().context("--frf-range")?;
        if r.len() != 3 || !(r[0] > 0.0 && r[1] > r[0] && r[2] >= 2.0) {
            bail!("--frf-range: fmin,fmax,count with 0 < fmin < fmax, count >= 2");
        }
        let n = r[2] as usize;
        let freqs: Vec<f64> = (0..n).map(|i| r[0] * (r[1] / r[0]).powf(i as f64 / (n - 1) as f64)).collect();
        let h = linear::frf(&sys, &st, &mut ws, &lin, mi, dir(parts[1])?, mo, dir(parts[3])?, &freqs);
        let mut csv = String::from("frequency [Hz],magnitude [(m/s^2)/N],phase [rad]\n");
        for (f, (a, p)) in freqs.iter().zip(&h) {
            csv.push_str(&format!("{f:.12e},{a:.12e},{p:.12e}\n"));
        }
        let outp = frf_out.clone().unwrap_or_else(|| PathBuf::from("frf.csv"));
        flexcut_fe::write_atomic(&outp, csv.as_bytes())?;
        eprintln!("wrote {} ({} frequencies)", outp.display(), n);
    }
    if as_json {
        let pairs: Vec<serde_json::Value> = shown
            .iter()
            .map(|m| match modes.pairs[*m] {
                Some(p) => json!({"damped": p.damped, "mac": p.mac}),
                None => serde_json::Value::Null,
            })
            .collect();
        let out = json!({
            "recording": rrd_summary,
            "linearised_at": at,
            "fmax_hz": fmax,
            "bodies": modes.bodies,
            "frequencies_hz": und,
            "beyond_reduction": shown.iter().map(|&i| modes.undamped[i].beyond_reduction()).collect::<Vec<_>>(),
            "reduction_limit_hz": shown.iter().map(|&i| modes.undamped[i].reduction_limit_hz).collect::<Vec<_>>(),
            "damped_pair": pairs,
            "damped_natural_frequencies_hz": damped_f,
            "damped_oscillation_frequencies_hz": modes.damped.iter().map(|m| m.oscillation_hz).collect::<Vec<_>>(),
            "damping_ratios": damped_z,
            "damped_unmatched": modes.unmatched,
            "real_poles": modes.real,
            "kinetic_energy_share": shown.iter().map(|&i| modes.undamped[i].kinetic_share.clone()).collect::<Vec<_>>(),
            "strain_energy_share": shown.iter().map(|&i| modes.undamped[i].strain_share.clone()).collect::<Vec<_>>(),
            "damped_kinetic_energy_share": modes.damped.iter().map(|m| m.kinetic_share.clone()).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", mode_table(&modes, &shown, &at, fmax));
    }
    phases.print();
    Ok(())
}

/// Most integration steps a run may ask for [-]: 1e8 steps of 1 ms are 28 h of machine time, days
/// of wall time at the engine's 10^3 steps/s; more is a mistyped step or duration, not a study.
const MAX_STEPS: f64 = 1e8;

/// A simulated time span `t` [s] (named by its flag) with step `h` [s]: both finite and > 0, at
/// most `MAX_STEPS` steps.
fn check_span(flag: &str, t: f64, h: f64) -> Result<()> {
    if !(t.is_finite() && t > 0.0) {
        bail!("{flag} {t}: expected a finite time > 0 s");
    }
    if !(h.is_finite() && h > 0.0) {
        bail!("--step {h}: expected a finite step > 0 s");
    }
    let n = (t / h).ceil();
    if n > MAX_STEPS {
        bail!("{flag} {t} s with a step of {h} s is {n:.3e} steps; at most {MAX_STEPS:.0e} per run (check --step, --duration or the model's solver step)");
    }
    Ok(())
}

/// The mode table: each undamped mode with the damped mode of the same shape (MAC), then the
/// damped modes without an undamped partner and the real poles, and a note on the modes above
/// the range the super-elements' reductions represent.
fn mode_table(modes: &linear::Modes, shown: &[usize], at: &str, fmax: Option<f64>) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "system modes at {at}");
    let _ = writeln!(s, "{:>4} {:>14} {:>14} {:>10} {:>6}  energy share (kinetic) by body", "mode", "undamped [Hz]", "damped [Hz]", "zeta", "MAC");
    let share = |m: &linear::Mode| -> String { modes.bodies.iter().zip(&m.kinetic_share).filter(|(_, s)| **s > 0.01).map(|(b, s)| format!("{b} {:.0}%", 100.0 * s)).collect::<Vec<_>>().join(", ") };
    let mut beyond = 0;
    for &i in shown {
        let m = &modes.undamped[i];
        let flag = if m.beyond_reduction() {
            beyond += 1;
            " *"
        } else {
            "  "
        };
        let (df, z, mac) = match modes.pairs[i] {
            Some(p) => {
                let d = &modes.damped[p.damped];
                (format!("{:.5}", d.frequency_hz), format!("{:.4}", d.damping_ratio), format!("{:.3}", p.mac))
            }
            None if modes.real.iter().any(|r| r.kind == linear::RealKind::Overdamped { of: i }) => ("overdamped".into(), "> 1".into(), String::new()),
            None => ("-".into(), String::new(), String::new()),
        };
        let _ = writeln!(s, "{:>4} {:>12.5}{flag} {df:>14} {z:>10} {mac:>6}  {}", i + 1, m.frequency_hz, share(m));
    }
    if shown.len() < modes.undamped.len() {
        let _ = writeln!(s, "({} modes above --fmax {} Hz not listed)", modes.undamped.len() - shown.len(), fmax.unwrap_or(f64::INFINITY));
    }
    if beyond > 0 {
        let lim = shown.iter().filter_map(|&i| modes.undamped[i].reduction_limit_hz).fold(f64::INFINITY, f64::min);
        let _ = writeln!(s, "* {beyond} modes lie above the highest fixed-interface frequency kept by a super-element they move (from {lim:.1} Hz): the reduction does not represent them; keep more modes in `reduce` or cut the table with --fmax");
    }
    let overdamped: Vec<String> = modes
        .real
        .iter()
        .filter_map(|r| match r.kind {
            linear::RealKind::Overdamped { of } => Some(format!("mode {}: tau {:.4e} s", of + 1, r.time_constant_s)),
            _ => None,
        })
        .collect();
    if !overdamped.is_empty() {
        let _ = writeln!(s, "overdamped modes (real poles, time constant tau = 1/rate): {}", overdamped.join("; "));
    }
    if !modes.unmatched.is_empty() {
        let _ = writeln!(s, "damped modes with no undamped partner (element states, or shapes mixed by damping; MAC < {}):", linear::MAC_PAIR_MIN);
        for &j in &modes.unmatched {
            let d = &modes.damped[j];
            let _ = writeln!(s, "     {:>14.5} Hz  zeta {:.4}  {}", d.frequency_hz, d.damping_ratio, share(d));
        }
    }
    let states: Vec<String> = modes.real.iter().filter(|r| r.kind == linear::RealKind::ElementState).map(|r| format!("{:.4e}", r.time_constant_s)).collect();
    if !states.is_empty() {
        let _ = writeln!(s, "first-order element-state modes, time constants [s]: {}", states.join(", "));
    }
    s
}

//! A study's outputs: the table of every design (CSV and Parquet), the Pareto front, the
//! response surfaces and main effects, the plots and the Markdown report.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use flexcut_post::plot::{self, Label, Series};

use super::{Evaluated, Result, Study, StudyError, nsga2};

/// A response surface of one response over the scaled variables (each in [0, 1] over its
/// range), fitted by least squares to the designs that have responses.
#[derive(Debug, Clone)]
pub struct Fit {
    /// the response
    pub response: String,
    /// R^2 of the linear surface
    pub linear_r2: f64,
    /// R^2 of the full quadratic surface (None: fewer designs than its terms + 2)
    pub quadratic_r2: Option<f64>,
    /// the quadratic surface's root-mean-square residual (in the response's unit): the scatter
    /// no smooth dependence on the variables explains (e.g. a re-meshed hot spot's mesh noise)
    pub quadratic_rms: Option<f64>,
    /// main effects: the linear surface's change of the response over each variable's range
    /// (in the response's unit)
    pub effects: Vec<f64>,
    /// the designs fitted
    pub designs: usize,
}

/// What the outputs say and where they are.
#[derive(Debug, Clone)]
pub struct StudyOutputs {
    /// the files written
    pub files: Vec<PathBuf>,
    /// the feasible non-dominated designs' ids, by the first objective
    pub pareto: Vec<usize>,
    /// (objective's response, the best feasible design's id) per objective
    pub best: Vec<(String, usize)>,
    /// the front's design nearest the ideal point (objectives scaled to [0, 1] over the front)
    pub compromise: Option<usize>,
    /// a response surface per response
    pub fits: Vec<Fit>,
    /// the baseline design's id
    pub baseline: Option<usize>,
}

/// Per design: (Pareto front number, 0 = first; violation).
fn ranks(study: &Study, designs: &[Evaluated]) -> Vec<(usize, f64)> {
    let pts: Vec<nsga2::Point> = designs
        .iter()
        .map(|d| {
            let (f, violation) = study.objectives(&d.result);
            nsga2::Point { x: vec![], f, violation }
        })
        .collect();
    let mut r = vec![(usize::MAX, 0.0); designs.len()];
    if study.file.objectives.is_empty() {
        return pts.iter().map(|p| (usize::MAX, p.violation)).collect();
    }
    for (fi, front) in nsga2::fronts(&pts).iter().enumerate() {
        for &i in front {
            r[i] = (fi, pts[i].violation);
        }
    }
    r
}

fn response(d: &Evaluated, name: &str) -> f64 {
    d.result.responses.iter().find(|(n, _)| n == name).map(|(_, v)| *v).unwrap_or(f64::NAN)
}

/// Writes study.csv, study.parquet, pareto.csv, plots/ and report.md into `out`.
pub fn write(study: &Study, designs: &[Evaluated], baseline: Option<usize>, out: &Path) -> Result<StudyOutputs> {
    let rk = ranks(study, designs);
    let feasible = |i: usize| designs[i].result.error.is_none() && rk[i].1 == 0.0;
    let mut pareto: Vec<usize> = (0..designs.len()).filter(|&i| feasible(i) && rk[i].0 == 0).collect();
    let first_obj = study.file.objectives.first().map(|o| o.response.clone());
    if let Some(o) = &first_obj {
        pareto.sort_by(|&a, &b| response(&designs[a], o).total_cmp(&response(&designs[b], o)));
    }
    let best: Vec<(String, usize)> = study
        .file
        .objectives
        .iter()
        .enumerate()
        .filter_map(|(k, o)| (0..designs.len()).filter(|&i| feasible(i)).min_by(|&a, &b| study.objectives(&designs[a].result).0[k].total_cmp(&study.objectives(&designs[b].result).0[k])).map(|i| (o.response.clone(), i)))
        .collect();
    let compromise = compromise(study, designs, &pareto);
    let fits: Vec<Fit> = study.file.responses.iter().filter_map(|r| fit_response(study, designs, &r.name)).collect();
    let mut files = Vec::new();
    let csv = table_csv(study, designs, &rk, |_| true);
    files.push(write_file(&out.join("study.csv"), csv.as_bytes())?);
    files.push(write_file(&out.join("pareto.csv"), table_csv(study, designs, &rk, |i| pareto.contains(&i)).as_bytes())?);
    files.push(write_file(&out.join("study.parquet"), &parquet(study, designs, &rk).map_err(|msg| StudyError::Format { path: out.join("study.parquet"), msg })?)?);
    files.extend(plots(study, designs, &Chosen { pareto: &pareto, best: &best, compromise, baseline }, out)?);
    let md = markdown(study, designs, &rk, &Chosen { pareto: &pareto, best: &best, compromise, baseline }, &fits);
    files.push(write_file(&out.join("report.md"), md.as_bytes())?);
    Ok(StudyOutputs {
        files,
        pareto: pareto.iter().map(|&i| designs[i].id).collect(),
        best: best.iter().map(|(n, i)| (n.clone(), designs[*i].id)).collect(),
        compromise: compromise.map(|i| designs[i].id),
        fits,
        baseline: baseline.map(|i| designs[i].id),
    })
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    flexcut_fxb::write_atomic(path, bytes)?;
    Ok(path.to_path_buf())
}

/// The front's design nearest the ideal point, the objectives scaled to [0, 1] over the front.
fn compromise(study: &Study, designs: &[Evaluated], pareto: &[usize]) -> Option<usize> {
    let f: Vec<Vec<f64>> = pareto.iter().map(|&i| study.objectives(&designs[i].result).0).collect();
    let m = study.file.objectives.len();
    let lo: Vec<f64> = (0..m).map(|k| f.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min)).collect();
    let hi: Vec<f64> = (0..m).map(|k| f.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max)).collect();
    let dist = |v: &Vec<f64>| (0..m).map(|k| if hi[k] > lo[k] { ((v[k] - lo[k]) / (hi[k] - lo[k])).powi(2) } else { 0.0 }).sum::<f64>();
    (0..pareto.len()).min_by(|&a, &b| dist(&f[a]).total_cmp(&dist(&f[b]))).map(|j| pareto[j])
}

/// Least squares of y on the columns of `a` (rows = designs); (coefficients, R^2, RMS residual).
fn least_squares(a: &nalgebra::DMatrix<f64>, y: &[f64]) -> Option<(Vec<f64>, f64, f64)> {
    let b = nalgebra::DVector::from_column_slice(y);
    let c = a.clone().svd(true, true).solve(&b, 1e-12).ok()?;
    let fitted = a * &c;
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let ss_tot: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let ss_res: f64 = y.iter().zip(fitted.iter()).map(|(v, f)| (v - f).powi(2)).sum();
    let r2 = if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else if ss_res <= 1e-24 {
        1.0
    } else {
        f64::NAN
    };
    Some((c.iter().copied().collect(), r2, (ss_res / y.len() as f64).sqrt()))
}

/// The linear and quadratic surfaces of one response over the designs with responses.
fn fit_response(study: &Study, designs: &[Evaluated], name: &str) -> Option<Fit> {
    let ok: Vec<&Evaluated> = designs.iter().filter(|d| d.result.error.is_none()).collect();
    let n = study.file.variables.len();
    if ok.len() < n + 2 {
        return None;
    }
    let x: Vec<Vec<f64>> = ok.iter().map(|d| study.scaled(&d.values)).collect();
    let y: Vec<f64> = ok.iter().map(|d| response(d, name)).collect();
    let lin = nalgebra::DMatrix::from_fn(ok.len(), n + 1, |r, c| if c == 0 { 1.0 } else { x[r][c - 1] });
    let (c, linear_r2, _) = least_squares(&lin, &y)?;
    let pairs: Vec<(usize, usize)> = (0..n).flat_map(|j| (j..n).map(move |k| (j, k))).collect();
    let terms = 1 + n + pairs.len();
    let quadratic = (ok.len() >= terms + 2)
        .then(|| {
            let q = nalgebra::DMatrix::from_fn(ok.len(), terms, |r, col| match col {
                0 => 1.0,
                c if c <= n => x[r][c - 1],
                c => {
                    let (j, k) = pairs[c - n - 1];
                    x[r][j] * x[r][k]
                }
            });
            least_squares(&q, &y).map(|(_, r2, rms)| (r2, rms))
        })
        .flatten();
    Some(Fit { response: name.to_string(), linear_r2, quadratic_r2: quadratic.map(|q| q.0), quadratic_rms: quadratic.map(|q| q.1), effects: c[1..].to_vec(), designs: ok.len() })
}

fn unit(u: &str) -> String {
    if u.is_empty() { String::new() } else { format!(" [{u}]") }
}

/// The design table, one row per design `keep` accepts.
fn table_csv(study: &Study, designs: &[Evaluated], rk: &[(usize, f64)], keep: impl Fn(usize) -> bool) -> String {
    let f = &study.file;
    let mut s = String::from("design,stage,key");
    for v in &f.variables {
        s.push_str(&format!(",{}{}", v.name, unit(&v.unit)));
    }
    for r in &f.responses {
        s.push_str(&format!(",{}{}", r.name, unit(&r.unit)));
    }
    s.push_str(",violation,feasible,front,seconds,error\n");
    for (i, d) in designs.iter().enumerate().filter(|(i, _)| keep(*i)) {
        s.push_str(&format!("{},{},{}", d.id, d.stage, d.key));
        for t in &d.values.text {
            s.push_str(&format!(",{t}"));
        }
        for r in &f.responses {
            let v = response(d, &r.name);
            if v.is_finite() { s.push_str(&format!(",{v:.9e}")) } else { s.push(',') }
        }
        let ok = d.result.error.is_none();
        let front = if rk[i].0 == usize::MAX || !ok { String::new() } else { (rk[i].0 + 1).to_string() };
        let viol = if ok { format!("{:.6e}", rk[i].1) } else { String::new() };
        let err = d.result.error.as_deref().map(|e| format!("\"{}\"", e.replace('"', "'"))).unwrap_or_default();
        s.push_str(&format!(",{viol},{},{front},{:.3},{err}\n", ok && rk[i].1 == 0.0, d.result.seconds));
    }
    s
}

/// The design table as Parquet (units in the column names, as in study.csv).
fn parquet(study: &Study, designs: &[Evaluated], rk: &[(usize, f64)]) -> std::result::Result<Vec<u8>, String> {
    let f = &study.file;
    let mut fields = vec![Field::new("design", DataType::Int64, false), Field::new("stage", DataType::Utf8, false), Field::new("key", DataType::Utf8, false)];
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(Int64Array::from(designs.iter().map(|d| d.id as i64).collect::<Vec<_>>())),
        Arc::new(StringArray::from(designs.iter().map(|d| d.stage.clone()).collect::<Vec<_>>())),
        Arc::new(StringArray::from(designs.iter().map(|d| d.key.clone()).collect::<Vec<_>>())),
    ];
    for (j, v) in f.variables.iter().enumerate() {
        fields.push(Field::new(format!("{}{}", v.name, unit(&v.unit)), DataType::Float64, false));
        cols.push(Arc::new(Float64Array::from(designs.iter().map(|d| d.values.x[j]).collect::<Vec<_>>())));
    }
    for r in &f.responses {
        fields.push(Field::new(format!("{}{}", r.name, unit(&r.unit)), DataType::Float64, true));
        cols.push(Arc::new(Float64Array::from(designs.iter().map(|d| Some(response(d, &r.name)).filter(|v| v.is_finite())).collect::<Vec<_>>())));
    }
    fields.push(Field::new("violation", DataType::Float64, true));
    cols.push(Arc::new(Float64Array::from(rk.iter().zip(designs).map(|(r, d)| d.result.error.is_none().then_some(r.1)).collect::<Vec<_>>())));
    fields.push(Field::new("feasible", DataType::Boolean, false));
    cols.push(Arc::new(BooleanArray::from(rk.iter().zip(designs).map(|(r, d)| d.result.error.is_none() && r.1 == 0.0).collect::<Vec<_>>())));
    fields.push(Field::new("front", DataType::Int64, true));
    cols.push(Arc::new(Int64Array::from(rk.iter().zip(designs).map(|(r, d)| (d.result.error.is_none() && r.0 != usize::MAX).then_some(r.0 as i64 + 1)).collect::<Vec<_>>())));
    fields.push(Field::new("seconds", DataType::Float64, false));
    cols.push(Arc::new(Float64Array::from(designs.iter().map(|d| d.result.seconds).collect::<Vec<_>>())));
    fields.push(Field::new("error", DataType::Utf8, true));
    cols.push(Arc::new(StringArray::from(designs.iter().map(|d| d.result.error.clone()).collect::<Vec<_>>())));
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), cols).map_err(|e| e.to_string())?;
    let mut buf = Vec::new();
    let mut w = parquet::arrow::ArrowWriter::try_new(&mut buf, batch.schema(), None).map_err(|e| e.to_string())?;
    w.write(&batch).map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}

/// Each response against each variable, and the first two objectives' Pareto front.
fn plots(study: &Study, designs: &[Evaluated], chosen: &Chosen<'_>, out: &Path) -> Result<Vec<PathBuf>> {
    let (pareto, best, compromise) = (chosen.pareto, chosen.best, chosen.compromise);
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).map_err(|err| StudyError::Io(crate::FileError { what: "cannot create", path: dir.clone(), err }))?;
    let f = &study.file;
    // failed designs have no responses to draw
    let feasible: Vec<Option<bool>> = designs.iter().map(|d| d.result.error.is_none().then(|| study.objectives(&d.result).1 == 0.0)).collect();
    let mut files = Vec::new();
    for r in &f.responses {
        for (j, v) in f.variables.iter().enumerate() {
            let pick = |want: bool| Series {
                label: if want { "feasible".into() } else { "violates a constraint".into() },
                x: designs.iter().zip(&feasible).filter(|(_, ok)| **ok == Some(want)).map(|(d, _)| d.values.x[j]).collect(),
                y: designs.iter().zip(&feasible).filter(|(_, ok)| **ok == Some(want)).map(|(d, _)| response(d, &r.name)).collect(),
            };
            let series: Vec<Series> = [pick(true), pick(false)].into_iter().filter(|s| !s.x.is_empty()).collect();
            let grey = series.len() == 2;
            files.extend(plot::scatter(&dir.join(format!("{}_vs_{}", r.name, v.name)), &format!("{}: {} against {}", title(study), r.name, v.name), &format!("{}{}", v.name, unit(&v.unit)), &format!("{}{}", r.name, unit(&r.unit)), &series, grey)?);
        }
    }
    if f.objectives.len() >= 2 {
        let (a, b) = (&f.objectives[0].response, &f.objectives[1].response);
        let ua = f.responses.iter().find(|r| &r.name == a).map(|r| unit(&r.unit)).unwrap_or_default();
        let ub = f.responses.iter().find(|r| &r.name == b).map(|r| unit(&r.unit)).unwrap_or_default();
        let on_front = |i: usize| pareto.contains(&i);
        let front = Series { label: "Pareto front (feasible, non-dominated)".into(), x: pareto.iter().map(|&i| response(&designs[i], a)).collect(), y: pareto.iter().map(|&i| response(&designs[i], b)).collect() };
        let rest_idx: Vec<usize> = (0..designs.len()).filter(|&i| !on_front(i) && designs[i].result.error.is_none()).collect();
        let rest = Series { label: "other designs".into(), x: rest_idx.iter().map(|&i| response(&designs[i], a)).collect(), y: rest_idx.iter().map(|&i| response(&designs[i], b)).collect() };
        let mut labels: Vec<Label> = best.iter().map(|(o, i)| Label { x: response(&designs[*i], a), y: response(&designs[*i], b), text: format!("  design {} (best {o})", designs[*i].id) }).collect();
        if let Some(c) = compromise.filter(|c| !best.iter().any(|(_, i)| i == c)) {
            labels.push(Label { x: response(&designs[c], a), y: response(&designs[c], b), text: format!("  design {} (compromise)", designs[c].id) });
        }
        if let Some(c) = chosen.baseline.filter(|&c| designs[c].result.error.is_none()) {
            labels.push(Label { x: response(&designs[c], a), y: response(&designs[c], b), text: format!("  design {} (baseline)", designs[c].id) });
        }
        files.extend(plot::labelled_scatter(&dir.join("pareto"), &format!("{}: Pareto front", title(study)), &format!("{a}{ua}"), &format!("{b}{ub}"), &[front, rest], true, &labels)?);
    }
    Ok(files)
}

fn title(study: &Study) -> String {
    if study.file.title.is_empty() { "design study".into() } else { study.file.title.clone() }
}

/// A design's variables and responses as `name = value unit, ...`.
fn describe(study: &Study, d: &Evaluated) -> String {
    let vars = study.file.variables.iter().zip(&d.values.text).map(|(v, t)| format!("{} = {t}{}", v.name, if v.unit.is_empty() { String::new() } else { format!(" {}", v.unit) }));
    let resp = study.file.responses.iter().map(|r| format!("{} = {:.6e}{}", r.name, response(d, &r.name), if r.unit.is_empty() { String::new() } else { format!(" {}", r.unit) }));
    vars.chain(resp).collect::<Vec<_>>().join(", ")
}

/// The designs the report singles out (indices into the designs).
struct Chosen<'a> {
    pareto: &'a [usize],
    best: &'a [(String, usize)],
    compromise: Option<usize>,
    baseline: Option<usize>,
}

/// The chosen designs' responses against the baseline's: change and relative change, and
/// each best design's gain in RMS residuals of its response's quadratic surface (a gain of one
/// or two residuals may be the scatter the surface does not explain, e.g. re-meshing).
fn against_baseline(study: &Study, designs: &[Evaluated], c: &Chosen<'_>, fits: &[Fit]) -> String {
    let Some(b) = c.baseline.filter(|&b| designs[b].result.error.is_none()) else { return String::new() };
    let mut rows: Vec<(String, usize)> = c.best.iter().map(|(o, i)| (format!("best {o}"), *i)).collect();
    if let Some(k) = c.compromise {
        rows.push(("compromise".into(), k));
    }
    let f = &study.file;
    let mut s = format!("\n## Against the baseline (design {}: {})\n\n| design | |", designs[b].id, describe(study, &designs[b]));
    for r in &f.responses {
        s.push_str(&format!(" change of {}{} | relative |", r.name, unit(&r.unit)));
    }
    s.push_str(&format!("\n|{}\n", "---|".repeat(2 + 2 * f.responses.len())));
    for (what, i) in rows {
        s.push_str(&format!("| {} | {what} |", designs[i].id));
        for r in &f.responses {
            let (x, x0) = (response(&designs[i], &r.name), response(&designs[b], &r.name));
            s.push_str(&format!(" {:+.4e} | {:+.2} % |", x - x0, 100.0 * (x - x0) / x0.abs()));
        }
        s.push('\n');
    }
    for (o, i) in c.best {
        let rms = fits.iter().find(|f| &f.response == o).and_then(|f| f.quadratic_rms).filter(|r| *r > 0.0);
        if let Some(rms) = rms {
            let gain = response(&designs[*i], o) - response(&designs[b], o);
            s.push_str(&format!("\nBest {o}: {gain:+.4e} against the baseline, {:+.1} RMS residuals ({rms:.4e}) of the quadratic surface of {o}.", gain / rms));
        }
    }
    s.push('\n');
    s
}

fn markdown(study: &Study, designs: &[Evaluated], rk: &[(usize, f64)], chosen: &Chosen<'_>, fits: &[Fit]) -> String {
    let (pareto, best, compromise) = (chosen.pareto, chosen.best, chosen.compromise);
    let f = &study.file;
    let failed = designs.iter().filter(|d| d.result.error.is_some()).count();
    let feasible = designs.iter().zip(rk).filter(|(d, r)| d.result.error.is_none() && r.1 == 0.0).count();
    let mut s = format!(
        "# {}\n\nStudy file `{}`: {} designs ({} run by this process, {} reused from earlier runs), {failed} failed, {feasible} feasible.\n\n",
        title(study),
        study.path.display(),
        designs.len(),
        designs.iter().filter(|d| d.ran_here).count(),
        designs.iter().filter(|d| !d.ran_here).count()
    );
    s.push_str(&format!("Design of experiments: {}{}", f.doe.method, f.doe.samples.map(|n| format!(", {n} samples, seed {}", f.doe.seed)).unwrap_or_default()));
    if let Some(o) = &f.optimize {
        s.push_str(&format!("; then NSGA-II, {} generations of {} designs, seed {}", o.generations, o.population.unwrap_or(designs.iter().filter(|d| d.stage == "doe").count()), o.seed));
    }
    s.push_str(".\n\n## Variables\n\n| variable | unit | range or levels | source |\n|---|---|---|---|\n");
    for v in &f.variables {
        let r = match (v.min, v.max, &v.levels) {
            (Some(a), Some(b), _) => format!("{a} to {b}"),
            (_, _, Some(l)) => format!("{l:?}"),
            _ => String::new(),
        };
        s.push_str(&format!("| {} | {} | {r} | {} |\n", v.name, v.unit, v.source));
    }
    s.push_str("\n## Objectives and constraints\n\n");
    for o in &f.objectives {
        s.push_str(&format!("- {} {}\n", if o.sense == super::Sense::Min { "minimise" } else { "maximise" }, o.response));
    }
    for c in &f.constraints {
        s.push_str(&format!("- {}{}{}\n", c.response, c.min.map(|x| format!(" >= {x:e}")).unwrap_or_default(), c.max.map(|x| format!(" <= {x:e}")).unwrap_or_default()));
    }
    if !best.is_empty() {
        s.push_str("\n## Best designs\n\n");
        for (o, i) in best {
            s.push_str(&format!("- best {o}: design {} ({}): {}\n", designs[*i].id, designs[*i].stage, describe(study, &designs[*i])));
        }
        if let Some(c) = compromise {
            s.push_str(&format!("- compromise (the front's design nearest the ideal point, objectives scaled over the front): design {}: {}\n", designs[c].id, describe(study, &designs[c])));
        }
    }
    s.push_str(&against_baseline(study, designs, chosen, fits));
    if !pareto.is_empty() {
        let shown = if pareto.len() > 40 { format!("; every {}th shown here, by the first objective", pareto.len().div_ceil(40)) } else { String::new() };
        s.push_str(&format!("\n## Pareto front ({} designs, all in pareto.csv{shown})\n\n| design | stage |", pareto.len()));
        for v in &f.variables {
            s.push_str(&format!(" {}{} |", v.name, unit(&v.unit)));
        }
        for r in &f.responses {
            s.push_str(&format!(" {}{} |", r.name, unit(&r.unit)));
        }
        s.push_str(&format!("\n|{}\n", "---|".repeat(2 + f.variables.len() + f.responses.len())));
        // a long front is thinned to 40 rows spread along the first objective (pareto.csv has all)
        let every = pareto.len().div_ceil(40);
        for i in pareto.iter().enumerate().filter(|(j, _)| j % every == 0 || *j + 1 == pareto.len()).map(|(_, &i)| i) {
            s.push_str(&format!("| {} | {} |", designs[i].id, designs[i].stage));
            for t in &designs[i].values.text {
                s.push_str(&format!(" {t} |"));
            }
            for r in &f.responses {
                s.push_str(&format!(" {:.6e} |", response(&designs[i], &r.name)));
            }
            s.push('\n');
        }
    }
    if !fits.is_empty() {
        s.push_str("\n## Response surfaces and main effects\n\nLeast squares over the designs with responses, each variable scaled to [0, 1] over its range. A main effect is the linear surface's change of the response over the variable's whole range; R^2 says how much of the designs' spread each surface explains (a low R^2: the effects are not to be trusted).\n\n| response | designs | R^2 linear | R^2 quadratic | RMS residual, quadratic |");
        for v in &f.variables {
            s.push_str(&format!(" effect of {} |", v.name));
        }
        s.push_str(&format!("\n|{}\n", "---|".repeat(5 + f.variables.len())));
        for fit in fits {
            let q = fit.quadratic_r2.map(|r| format!("{r:.4}")).unwrap_or_else(|| "(too few designs)".into());
            let rms = fit.quadratic_rms.map(|r| format!("{r:.4e}")).unwrap_or_default();
            s.push_str(&format!("| {} | {} | {:.4} | {q} | {rms} |", fit.response, fit.designs, fit.linear_r2));
            for e in &fit.effects {
                s.push_str(&format!(" {e:+.4e} |"));
            }
            s.push('\n');
        }
    }
    let failed: Vec<&Evaluated> = designs.iter().filter(|d| d.result.error.is_some()).collect();
    if !failed.is_empty() {
        s.push_str("\n## Failed designs\n\n");
        for d in failed {
            s.push_str(&format!("- design {} (designs/{}): {}\n", d.id, d.key, d.result.error.as_deref().unwrap_or_default()));
        }
    }
    s.push_str("\n## Time per step\n\n| step | designs run | mean [s] | max [s] |\n|---|---|---|---|\n");
    for st in &f.steps {
        let t: Vec<f64> = designs.iter().filter_map(|d| d.result.steps.iter().find(|(n, _)| n == &st.name).map(|(_, t)| *t)).collect();
        if !t.is_empty() {
            s.push_str(&format!("| {} | {} | {:.2} | {:.2} |\n", st.name, t.len(), t.iter().sum::<f64>() / t.len() as f64, t.iter().copied().fold(0.0, f64::max)));
        }
    }
    s.push_str("\nPlots: `plots/` (each response against each variable");
    if f.objectives.len() >= 2 {
        s.push_str("; `pareto.png`, the front with the chosen designs labelled");
    }
    s.push_str(").\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plane is fitted exactly (R^2 = 1) and its coefficients are the main effects.
    #[test]
    fn least_squares_recovers_a_plane() {
        let x = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.5, 0.2]];
        let y: Vec<f64> = x.iter().map(|p| 2.0 + 3.0 * p[0] - 1.5 * p[1]).collect();
        let a = nalgebra::DMatrix::from_fn(5, 3, |r, c| if c == 0 { 1.0 } else { x[r][c - 1] });
        let (c, r2, rms) = least_squares(&a, &y).unwrap();
        assert!(rms < 1e-12);
        assert!((c[0] - 2.0).abs() < 1e-12 && (c[1] - 3.0).abs() < 1e-12 && (c[2] + 1.5).abs() < 1e-12, "{c:?}");
        assert!((r2 - 1.0).abs() < 1e-12);
    }
}

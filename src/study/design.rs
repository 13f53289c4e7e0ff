//! One design of a study: its key, its directory, its pipeline run step by step as child
//! processes, its responses read from the files the steps wrote, and its `result.json`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::file::{Response, Step};
use super::{Result, Study, StudyObserver, StudyOptions, Values};

/// The file name of a design's result.
pub const RESULT: &str = "result.json";

/// The file name of a design's model in its directory.
const MODEL: &str = "model.urdf";

/// A design's result as its `result.json` holds it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct DesignResult {
    /// the design's key
    pub key: String,
    /// (variable, value as the steps received it)
    pub variables: Vec<(String, String)>,
    /// (response, value in its unit); empty when the design failed
    pub responses: Vec<(String, f64)>,
    /// why the design has no responses
    pub error: Option<String>,
    /// wall time [s]
    pub seconds: f64,
    /// (step, wall time [s]) of the steps that ran
    pub steps: Vec<(String, f64)>,
}

/// A design's result, when its directory holds a readable one.
pub fn read_result(dir: &Path) -> Option<DesignResult> {
    std::fs::read_to_string(dir.join(RESULT)).ok().and_then(|s| serde_json::from_str(&s).ok())
}

/// A finished design's result, when it can be reused: its key matches, it did not fail (or
/// failures are kept), and it has every response the study asks for. A response added to the
/// study file since is read from the design's files and the result rewritten; when those
/// files are gone (cleaned up), None: the design runs again rather than show no value.
pub fn reusable(study: &Study, dir: &Path, key: &str, retry_failed: bool) -> Option<DesignResult> {
    let mut r = read_result(dir).filter(|r| r.key == key && (r.error.is_none() || !retry_failed))?;
    let missing = r.error.is_none() && study.file.responses.iter().any(|q| !r.responses.iter().any(|(n, _)| n == &q.name));
    if missing {
        r.responses = responses(study, dir).ok()?;
        let text = serde_json::to_string_pretty(&r).expect("a result serialises");
        flexcut_fxb::write_atomic(&dir.join(RESULT), text.as_bytes()).ok()?;
    }
    Some(r)
}

/// `{NAME}`, `{study}`, `{design}` and `{model}` replaced in one argument.
fn substitute(study: &Study, v: &Values, arg: &str, design: &str) -> String {
    let mut out = arg.replace("{study}", &study.dir.display().to_string());
    for (var, t) in study.file.variables.iter().zip(&v.text) {
        out = out.replace(&format!("{{{}}}", var.name), t);
    }
    let model = Path::new(design).join(MODEL);
    out.replace("{design}", design).replace("{model}", &model.display().to_string())
}

/// The design's key: SHA-256 of its variables' values, its steps with the variables and
/// `{study}` filled in, the model text, the run file's reduction arguments and the content of
/// every existing file an argument names (a mesh script edited changes every key); 20 hex
/// digits.
pub fn key(study: &Study, v: &Values) -> Result<String> {
    let mut h = Sha256::new();
    for (var, t) in study.file.variables.iter().zip(&v.text) {
        h.update(format!("var {}={t}\n", var.name));
    }
    for s in &study.file.steps {
        h.update(serde_json::to_string(s).expect("a step serialises"));
        for a in s.command.iter().chain(&s.flexcut).flatten() {
            let a = substitute(study, v, a, "{design}");
            h.update(format!("arg {a}\n"));
            let p = Path::new(&a);
            if p.is_absolute() && p.is_file() {
                if let Ok(bytes) = std::fs::read(p) {
                    h.update(Sha256::digest(&bytes));
                }
            }
        }
        if let Some((mesh, args, _)) = s.reduce.as_ref().and_then(|o| study.reductions.get(o)) {
            h.update(format!("reduce {} {}\n", mesh.display(), args.join(" ")));
        }
    }
    if let Some(m) = design_model(study, v, Path::new("{design}"))? {
        h.update(m);
    }
    Ok(format!("{:x}", h.finalize())[..20].to_string())
}

/// The design's model text: the variables' attributes set, the run file's super-elements
/// replaced by the design's own (in `dir`); None without a model.
fn design_model(study: &Study, v: &Values, dir: &Path) -> Result<Option<String>> {
    let Some(spec) = &study.model else { return Ok(None) };
    let mut t = spec.clone();
    for (var, text) in study.file.variables.iter().zip(&v.text) {
        if let Some((el, at)) = var.attr.as_deref().and_then(|a| a.rsplit_once('.')) {
            t.set(el, at, text).map_err(|err| super::StudyError::Attr { file: study.path.clone(), var: var.name.clone(), err })?;
        }
    }
    for s in &study.file.steps {
        if let Some((_, _, output)) = s.reduce.as_ref().and_then(|o| study.reductions.get(o)) {
            let own = dir.join(output.file_name().unwrap_or_default());
            t.replace_file(output, &own).map_err(|err| super::StudyError::Attr { file: study.path.clone(), var: format!("(step '{}')", s.name), err })?;
        }
    }
    Ok(Some(t.text().to_string()))
}

/// Runs one design into `dir` and writes its result (a failure is a result with its error).
/// Err only when the study was asked to stop: the design then has no result and runs again.
pub fn run(study: &Study, o: &StudyOptions<'_>, obs: &dyn StudyObserver, key: &str, v: &Values, dir: &Path) -> std::result::Result<DesignResult, String> {
    let t0 = Instant::now();
    let mut steps = Vec::new();
    let outcome = pipeline(study, o, obs, v, dir, &mut steps).and_then(|()| responses(study, dir));
    let stopped = o.interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst));
    if stopped && outcome.is_err() {
        return Err("stopped".into());
    }
    if outcome.is_ok() {
        for c in &study.file.cleanup {
            let _ = std::fs::remove_file(dir.join(c));
        }
    }
    let (responses, error) = match outcome {
        Ok(r) => (r, None),
        Err(e) => (Vec::new(), Some(e)),
    };
    let variables = study.file.variables.iter().zip(&v.text).map(|(var, t)| (var.name.clone(), t.clone())).collect();
    let r = DesignResult { key: key.to_string(), variables, responses, error, seconds: t0.elapsed().as_secs_f64(), steps };
    let text = serde_json::to_string_pretty(&r).expect("a result serialises");
    // a result that cannot be written leaves the design to be run again
    flexcut_fxb::write_atomic(&dir.join(RESULT), text.as_bytes()).map_err(|e| e.to_string())?;
    Ok(r)
}

/// The design's directory, its model and its steps; Err: the message of the result.
fn pipeline(study: &Study, o: &StudyOptions<'_>, obs: &dyn StudyObserver, v: &Values, dir: &Path, times: &mut Vec<(String, f64)>) -> std::result::Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let dir = std::path::absolute(dir).map_err(|e| format!("cannot resolve {}: {e}", dir.display()))?;
    if let Some(text) = design_model(study, v, &dir).map_err(|e| e.to_string())? {
        flexcut_fxb::write_atomic(&dir.join(MODEL), text.as_bytes()).map_err(|e| e.to_string())?;
    }
    let n = study.file.steps.len();
    for (i, s) in study.file.steps.iter().enumerate() {
        let t = Instant::now();
        let args = step_args(study, v, s, &dir);
        let (program, rest): (PathBuf, &[String]) = if s.command.is_some() { (PathBuf::from(&args[0]), &args[1..]) } else { (o.exe.clone(), &args[..]) };
        let mut cmd = crate::process::child(&program);
        cmd.args(rest).current_dir(&dir);
        let out = crate::process::output_forwarding(&mut cmd, o.interrupt, obs.stop_signal()).map_err(|e| format!("step '{}' ({} of {n}): cannot start {}: {e}", s.name, i + 1, program.display()))?;
        let log = dir.join(format!("{:02}_{}.log", i + 1, s.name.replace(|c: char| !c.is_ascii_alphanumeric(), "_")));
        let mut text = format!("$ {} {}\n", program.display(), rest.join(" "));
        if s.stdout.is_none() {
            text.push_str(&String::from_utf8_lossy(&out.stdout));
        }
        text.push_str(&String::from_utf8_lossy(&out.stderr));
        let _ = flexcut_fxb::write_atomic(&log, text.as_bytes());
        if let Some(f) = &s.stdout {
            let f = dir.join(substitute(study, v, f, &dir.display().to_string()));
            flexcut_fxb::write_atomic(&f, &out.stdout).map_err(|e| format!("step '{}': {e}", s.name))?;
        }
        times.push((s.name.clone(), t.elapsed().as_secs_f64()));
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let tail: Vec<&str> = err.lines().rev().take(6).collect::<Vec<_>>().into_iter().rev().collect();
            return Err(format!("step '{}' ({} of {n}) failed ({}): {}", s.name, i + 1, out.status, tail.join(" | ")));
        }
    }
    Ok(())
}

/// A step's arguments with the placeholders filled in (for `reduce`, the whole flexcut
/// command line).
fn step_args(study: &Study, v: &Values, s: &Step, dir: &Path) -> Vec<String> {
    let d = dir.display().to_string();
    if let Some((mesh, args, output)) = s.reduce.as_ref().and_then(|o| study.reductions.get(o)) {
        let mesh = s.mesh.as_ref().map(|m| dir.join(substitute(study, v, m, &d))).unwrap_or_else(|| mesh.clone());
        let mut a = vec!["reduce".to_string(), mesh.display().to_string()];
        a.extend(args.iter().cloned());
        a.extend(["-o".to_string(), dir.join(output.file_name().unwrap_or_default()).display().to_string()]);
        return a;
    }
    s.command.iter().chain(&s.flexcut).flatten().map(|a| substitute(study, v, a, &d)).collect()
}

/// Every response of the design, read from its directory.
fn responses(study: &Study, dir: &Path) -> std::result::Result<Vec<(String, f64)>, String> {
    study.file.responses.iter().map(|r| response(r, dir).map(|x| (r.name.clone(), x)).map_err(|e| format!("response '{}': {e}", r.name))).collect()
}

fn response(r: &Response, dir: &Path) -> std::result::Result<f64, String> {
    let x = if let (Some(f), Some(p)) = (&r.json, &r.pointer) {
        let path = dir.join(f);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{}: not JSON: {e}", path.display()))?;
        let n = v.pointer(p).ok_or_else(|| format!("{}: nothing at {p}", path.display()))?;
        n.as_f64().ok_or_else(|| format!("{}: {p} is {n}, not a number", path.display()))?
    } else {
        let (f, col, stat) = (r.csv.as_deref().unwrap_or_default(), r.column.as_deref().unwrap_or_default(), r.stat.as_deref().unwrap_or_default());
        let path = dir.join(f);
        let (head, cols) = numeric_csv(&path)?;
        let column = |name: &str| head.iter().position(|h| h == name).map(|i| cols[i].as_slice());
        let c = column(col).ok_or_else(|| format!("{}: no column '{col}'", path.display()))?;
        // a time series (outputs.csv) skips its start; another table (fatigue.csv) has no time
        let start = if head.first().is_some_and(|h| h == "time [s]") { crate::outputs::skip_index(&cols[0], r.skip, &path).map_err(|e| e.to_string())? } else { 0 };
        let ranges: Vec<(&[f64], f64, f64)> = r.within.iter().map(|(w, [lo, hi])| column(w).map(|v| (v, *lo, *hi)).ok_or_else(|| format!("{}: within: no column '{w}'", path.display()))).collect::<std::result::Result<_, _>>()?;
        let rows: Vec<f64> = (start..c.len()).filter(|&i| ranges.iter().all(|(v, lo, hi)| (*lo..=*hi).contains(&v[i]))).map(|i| c[i]).collect();
        statistic(&rows, stat).ok_or_else(|| format!("{}: column '{col}' has no samples after {} s{}", path.display(), r.skip, if r.within.is_empty() { "" } else { " within the given ranges" }))?
    };
    if !x.is_finite() {
        return Err(format!("{x} is not a finite number"));
    }
    Ok(x)
}

/// A CSV of numbers with a header: (column names, columns); an empty cell is NaN, anything
/// else that is not a number is refused with its line and column.
fn numeric_csv(path: &Path) -> std::result::Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().ok_or_else(|| format!("{}: empty", path.display()))?.split(',').map(|h| h.trim().to_string()).collect();
    let mut cols = vec![Vec::new(); head.len()];
    for (ln, l) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != head.len() {
            return Err(format!("{}: line {}: {} cells, the header has {}", path.display(), ln + 2, cells.len(), head.len()));
        }
        for ((c, h), col) in cells.iter().zip(&head).zip(cols.iter_mut()) {
            let c = c.trim();
            col.push(if c.is_empty() { f64::NAN } else { c.parse().map_err(|_| format!("{}: line {}, column '{h}': '{c}' is not a number", path.display(), ln + 2))? });
        }
    }
    Ok((head, cols))
}

/// A statistic of samples (None: no samples).
fn statistic(c: &[f64], stat: &str) -> Option<f64> {
    if c.is_empty() {
        return None;
    }
    let n = c.len() as f64;
    Some(match stat {
        "max" => c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        "min" => c.iter().copied().fold(f64::INFINITY, f64::min),
        "max_abs" => c.iter().map(|x| x.abs()).fold(0.0, f64::max),
        "mean" => c.iter().sum::<f64>() / n,
        "rms" => (c.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
        "last" => c[c.len() - 1],
        _ => flexcut_post::stats::summary(c).ok()?.peak_mean_5,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A region's peak: the rows of fatigue.csv whose coordinates lie in the ranges.
    #[test]
    fn a_csv_response_within_ranges_takes_only_those_rows() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("fatigue.csv"), "node,x [m],z [m],max von Mises [Pa]\n1,0.0,0.0,1e8\n2,0.4,0.01,3e8\n3,0.45,0.2,5e8\n4,0.9,0.0,4e8\n").unwrap();
        let text = "name = \"s\"\ncsv = \"fatigue.csv\"\ncolumn = \"max von Mises [Pa]\"\nstat = \"max\"\n";
        let mut r: Response = toml::from_str(text).unwrap();
        assert_eq!(response(&r, d.path()).unwrap(), 5e8);
        r.within.insert("x [m]".into(), [0.3, 0.5]);
        r.within.insert("z [m]".into(), [0.0, 0.04]);
        assert_eq!(response(&r, d.path()).unwrap(), 3e8);
        r.within.insert("x [m]".into(), [2.0, 3.0]);
        assert!(response(&r, d.path()).unwrap_err().contains("no samples after 0 s within the given ranges"));
        r.within.insert("y [m]".into(), [0.0, 1.0]);
        assert!(response(&r, d.path()).unwrap_err().contains("within: no column 'y [m]'"));
    }

    #[test]
    fn statistics_of_a_column() {
        let c = [1.0, -3.0, 2.0];
        assert_eq!(statistic(&c, "max"), Some(2.0));
        assert_eq!(statistic(&c, "min"), Some(-3.0));
        assert_eq!(statistic(&c, "max_abs"), Some(3.0));
        assert_eq!(statistic(&c, "mean"), Some(0.0));
        assert!((statistic(&c, "rms").unwrap() - (14.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(statistic(&c, "last"), Some(2.0));
        assert_eq!(statistic(&[], "max"), None);
    }
}

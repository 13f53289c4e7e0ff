//! `flexcut validate`: runs the validation cases of `validation/<case>/case.toml` (in
//! parallel), compares each extracted quantity with its published value, prints the table,
//! writes a Markdown report with one comparison plot per case, and fails when a case that is
//! expected to pass does not (known gaps are reported and counted, never failed; a known gap
//! that now passes is flagged so it can be promoted).
//!
//! case.toml:
//! ```toml
//! title = "..."
//! source = "study, table/figure/equation, page"
//! expected = "pass"            # or "known-gap"
//! reason = "..."               # why it is a known gap (what the model lacks)
//! fast = true                  # part of `cargo test`'s subset
//! copy = ["{root}/models/x/x.urdf"]  # files copied into the working directory (optional)
//! [[setup]]                    # commands run first (optional)
//! args = ["generate", "box", "...", "-o", "deck.inp"]
//! [run]                        # the command whose --json output is checked (absent: not run)
//! args = ["modes", "deck.inp", "--modes", "8", "--json"]
//! [[check]]
//! quantity = "first bending frequency [Hz]"
//! value = ["frequencies_hz", 0]  # path into the JSON output: keys and indices
//! published = 83.55
//! tolerance = 0.03             # relative
//! why = "why this tolerance"
//! ```
//! Arguments may use `{case}` (the case directory) and `{root}` (the directory holding
//! `validation/`); commands run in a fresh temporary directory, so cases never write into the
//! repository.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use flexcut_post::plot::{self, Comparison};
use flexcut_post::report::Report;
use rayon::prelude::*;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    title: String,
    source: String,
    expected: String,
    #[serde(default)]
    reason: Option<String>,
    #[serde(default)]
    fast: bool,
    /// files copied into the working directory first (e.g. a model next to the super-element
    /// a setup command writes)
    #[serde(default)]
    copy: Vec<String>,
    #[serde(default)]
    setup: Vec<Cmd>,
    #[serde(default)]
    run: Option<Cmd>,
    check: Vec<Check>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Cmd {
    args: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Check {
    quantity: String,
    #[serde(default)]
    value: Vec<toml::Value>,
    published: f64,
    tolerance: f64,
    why: String,
}

/// The outcome of one check.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub case: String,
    pub quantity: String,
    pub published: f64,
    pub flexcut: Option<f64>,
    pub error: Option<f64>,
    pub tolerance: f64,
    /// why this tolerance
    pub why: String,
    pub pass: bool,
}

impl Row {
    /// The check's row for the value flexcut gave (None: not run or not found).
    fn of(case: &str, k: &Check, value: Option<f64>) -> Row {
        let error = value.map(|x| (x - k.published).abs() / k.published.abs().max(1e-300));
        Row { case: case.to_string(), quantity: k.quantity.clone(), published: k.published, flexcut: value, error, tolerance: k.tolerance, why: k.why.clone(), pass: error.map(|e| e <= k.tolerance).unwrap_or(false) }
    }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct CaseResult {
    pub name: String,
    pub title: String,
    pub source: String,
    pub expected: String,
    pub reason: Option<String>,
    /// pass, fail, known-gap, known-gap-now-passes, not-run (known gap without a run), error
    pub status: String,
    pub message: Option<String>,
    pub rows: Vec<Row>,
    pub seconds: f64,
}

fn load(dir: &Path) -> Result<CaseFile> {
    let p = dir.join("case.toml");
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    let c: CaseFile = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
    match c.expected.as_str() {
        "pass" => {}
        "known-gap" => {
            if c.reason.as_deref().map(str::trim).unwrap_or("").is_empty() {
                bail!("{}: expected = \"known-gap\" needs a reason (what the model lacks)", p.display());
            }
        }
        e => bail!("{}: expected = \"{e}\": expected \"pass\" or \"known-gap\"", p.display()),
    }
    if c.check.is_empty() {
        bail!("{}: no [[check]]", p.display());
    }
    for (i, k) in c.check.iter().enumerate() {
        if !(k.tolerance.is_finite() && k.tolerance > 0.0) {
            bail!("{}: check {} ('{}'): tolerance {} must be > 0 (relative)", p.display(), i + 1, k.quantity, k.tolerance);
        }
        if c.run.is_some() && k.value.is_empty() {
            bail!("{}: check {} ('{}'): value = [...] (the path into the JSON output) is missing", p.display(), i + 1, k.quantity);
        }
    }
    if c.expected == "pass" && c.run.is_none() {
        bail!("{}: a case expected to pass needs a [run]", p.display());
    }
    Ok(c)
}

fn expand(args: &[String], case: &Path, root: &Path) -> Vec<String> {
    args.iter().map(|a| a.replace("{case}", &case.display().to_string()).replace("{root}", &root.display().to_string())).collect()
}

fn run_cmd(exe: &Path, args: &[String], cwd: &Path) -> Result<String> {
    let out = crate::run::child(exe).args(args).current_dir(cwd).output().with_context(|| format!("starting {}", exe.display()))?;
    if !out.status.success() {
        bail!("flexcut {} failed: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).lines().rev().take(5).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join(" / "));
    }
    Ok(String::from_utf8_lossy(&out.stdout).to_string())
}

fn extract(v: &serde_json::Value, path: &[toml::Value]) -> Result<f64> {
    let mut cur = v;
    for p in path {
        cur = match p {
            toml::Value::String(k) => cur.get(k).with_context(|| format!("no key '{k}'"))?,
            toml::Value::Integer(i) => cur.get(*i as usize).with_context(|| format!("no index {i}"))?,
            other => bail!("path element {other}: expected a key or an index"),
        };
    }
    cur.as_f64().with_context(|| format!("the value at {path:?} is not a number: {cur}"))
}

fn run_case(exe: &Path, root: &Path, dir: &Path) -> CaseResult {
    let t0 = Instant::now();
    let name = dir.file_name().unwrap().to_string_lossy().to_string();
    let c = match load(dir) {
        Ok(c) => c,
        Err(e) => return CaseResult { name, title: String::new(), source: String::new(), expected: "pass".into(), reason: None, status: "error".into(), message: Some(format!("{e:#}")), rows: vec![], seconds: 0.0 },
    };
    let mut res = CaseResult { name: name.clone(), title: c.title.clone(), source: c.source.clone(), expected: c.expected.clone(), reason: c.reason.clone(), status: String::new(), message: None, rows: vec![], seconds: 0.0 };
    let gap = c.expected == "known-gap";
    let Some(run) = &c.run else {
        res.rows = c.check.iter().map(|k| Row::of(&name, k, None)).collect();
        res.status = "not-run".into();
        return res;
    };
    let outcome = (|| -> Result<serde_json::Value> {
        let work = tempfile::tempdir().context("temporary directory")?;
        for f in expand(&c.copy, dir, root) {
            let src = PathBuf::from(&f);
            let name = src.file_name().with_context(|| format!("copy = [\"{f}\"]: not a file"))?;
            std::fs::copy(&src, work.path().join(name)).with_context(|| format!("copying {f}"))?;
        }
        for s in &c.setup {
            run_cmd(exe, &expand(&s.args, dir, root), work.path())?;
        }
        let out = run_cmd(exe, &expand(&run.args, dir, root), work.path())?;
        serde_json::from_str(&out).with_context(|| format!("flexcut {}: the output is not JSON (add --json)", run.args.join(" ")))
    })();
    match outcome {
        Err(e) => {
            res.status = if gap { "known-gap".into() } else { "error".into() };
            res.message = Some(format!("{e:#}"));
            res.rows = c.check.iter().map(|k| Row::of(&name, k, None)).collect();
        }
        Ok(v) => {
            let mut all = true;
            for k in &c.check {
                let got = extract(&v, &k.value);
                if let Err(e) = &got {
                    res.message = Some(format!("{}: {e:#}", k.quantity));
                }
                let row = Row::of(&name, k, got.ok());
                all &= row.pass;
                res.rows.push(row);
            }
            res.status = match (gap, all) {
                (false, true) => "pass",
                (false, false) => "fail",
                (true, true) => "known-gap-now-passes",
                (true, false) => "known-gap",
            }
            .into();
        }
    }
    res.seconds = t0.elapsed().as_secs_f64();
    res
}

/// A relative value as a percentage, with enough digits for tight tolerances.
fn pct(v: f64) -> String {
    if v == 0.0 {
        "0 %".into()
    } else if v < 1e-3 {
        format!("{:.1e} %", 100.0 * v)
    } else {
        format!("{:.2} %", 100.0 * v)
    }
}

/// The case directories under `dir` (those with a case.toml), sorted.
fn cases(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.join("case.toml").exists()).collect();
    v.sort();
    Ok(v)
}

pub fn validate(names: Vec<String>, dir: PathBuf, report: Option<PathBuf>, fast: bool, list: bool) -> Result<()> {
    let t0 = Instant::now();
    let exe = std::env::current_exe().context("locating the flexcut binary")?;
    let dir = dir.canonicalize().with_context(|| format!("--dir {}: no such directory", dir.display()))?;
    let root = dir.parent().unwrap_or(&dir).to_path_buf();
    let mut all = cases(&dir)?;
    if !names.is_empty() {
        for n in &names {
            if !all.iter().any(|p| p.file_name().map(|f| f == n.as_str()).unwrap_or(false)) {
                bail!("no validation case '{n}' in {} (cases: {})", dir.display(), all.iter().map(|p| p.file_name().unwrap().to_string_lossy().to_string()).collect::<Vec<_>>().join(", "));
            }
        }
        all.retain(|p| names.iter().any(|n| p.file_name().map(|f| f == n.as_str()).unwrap_or(false)));
    }
    if fast {
        all.retain(|p| load(p).map(|c| c.fast).unwrap_or(true));
    }
    if list {
        for p in &all {
            let c = load(p)?;
            println!("{:<36} {:<10} {}", p.file_name().unwrap().to_string_lossy(), c.expected, c.title);
        }
        return Ok(());
    }
    let results: Vec<CaseResult> = all.par_iter().map(|p| run_case(&exe, &root, p)).collect();
    println!("{:<34} {:<44} {:>13} {:>13} {:>9} {:>9}  result", "case", "quantity", "published", "flexcut", "error", "tol.");
    for r in &results {
        for row in &r.rows {
            println!(
                "{:<34} {:<44} {:>13.6e} {:>13} {:>9} {:>9}  {}",
                r.name,
                row.quantity,
                row.published,
                row.flexcut.map(|v| format!("{v:.6e}")).unwrap_or_else(|| "-".into()),
                row.error.map(pct).unwrap_or_else(|| "-".into()),
                pct(row.tolerance),
                match (r.status.as_str(), row.pass) {
                    ("pass", _) | ("fail", true) => "pass",
                    ("fail", false) => "FAIL",
                    ("known-gap-now-passes", _) => "known gap, now passes",
                    ("known-gap", _) | ("not-run", _) => "known gap",
                    _ => "ERROR",
                }
            );
        }
        if let Some(m) = &r.message {
            if r.status == "error" || r.status == "fail" {
                println!("  {}: {m}", r.name);
            }
        }
    }
    let count = |s: &str| results.iter().filter(|r| r.status == s).count();
    let (pass, fail, err, gap, gap_run, promoted) = (count("pass"), count("fail"), count("error"), count("known-gap") + count("not-run"), count("known-gap"), count("known-gap-now-passes"));
    println!("{} cases: {pass} pass, {fail} fail, {err} error, {gap} known gaps ({gap_run} run, {} not run), {promoted} known gaps now passing; {:.1} s", results.len(), count("not-run"), t0.elapsed().as_secs_f64());
    if let Some(rdir) = report {
        let mut rep = Report::new("flexcut validation report");
        rep.para(&format!("{} cases: {pass} pass, {fail} fail, {err} error, {gap} known gaps, {promoted} known gaps now passing. Run time {:.1} s (cases in parallel).", results.len(), t0.elapsed().as_secs_f64()));
        let rows: Vec<Vec<String>> = results
            .iter()
            .flat_map(|r| {
                r.rows.iter().map(move |row| {
                    vec![
                        r.name.clone(),
                        row.quantity.clone(),
                        format!("{:.6e}", row.published),
                        row.flexcut.map(|v| format!("{v:.6e}")).unwrap_or_else(|| "-".into()),
                        row.error.map(pct).unwrap_or_else(|| "-".into()),
                        pct(row.tolerance),
                        r.status.clone(),
                        row.why.clone(),
                    ]
                })
            })
            .collect();
        rep.table(&["case", "quantity", "published", "flexcut", "error", "tolerance", "status", "why this tolerance"], &rows);
        for r in &results {
            rep.heading(&format!("{}: {}", r.name, r.title));
            rep.para(&format!("Source: {}. Expected: {}{}.", r.source, r.expected, r.reason.as_ref().map(|s| format!(" ({s})")).unwrap_or_default()));
            if let Some(m) = &r.message {
                rep.para(&format!("Message: {m}"));
            }
            let items: Vec<Comparison> = r.rows.iter().filter_map(|row| row.flexcut.map(|v| Comparison { label: row.quantity.clone(), published: row.published, computed: v, tolerance: row.tolerance })).collect();
            if !items.is_empty() {
                plot::comparison(&rdir.join(&r.name), &r.title, "value", &items)?;
                rep.figure(&r.title, &format!("{}.png", r.name));
            }
        }
        rep.write(&rdir.join("validation.md"))?;
        flexcut_fe::write_atomic(&rdir.join("validation.json"), serde_json::to_string_pretty(&results)?.as_bytes())?;
        println!("wrote {}", rdir.join("validation.md").display());
    }
    if fail + err > 0 {
        bail!("{} validation case(s) failed that are not declared known gaps", fail + err);
    }
    Ok(())
}

/// `flexcut rainflow FILE`: the ASTM E1049 cycle count of a history (numbers separated by
/// commas, whitespace or newlines).
/// Largest magnitude of a history value [unit of the history]: ranges and means of values up
/// to 1e300 stay finite.
const HISTORY_MAX: f64 = 1e300;

pub fn rainflow(file: PathBuf, as_json: bool) -> Result<()> {
    let text = std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    let mut x = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        for w in line.split(|c: char| c == ',' || c.is_whitespace()).filter(|w| !w.is_empty()) {
            let v = w.parse::<f64>().with_context(|| format!("{}: line {}: '{w}' is not a number", file.display(), ln + 1))?;
            // Rust parses "nan" and "inf": a history with them has no cycles to count; and
            // ranges of values near f64::MAX overflow (found by tests/fuzz_readers.rs: -1e308
            // to 1e308 gave an infinite range)
            if !v.is_finite() {
                bail!("{}: line {}: '{w}' is not a finite number", file.display(), ln + 1);
            }
            if v.abs() > HISTORY_MAX {
                bail!("{}: line {}: '{w}' exceeds {HISTORY_MAX:e} in magnitude: the cycle ranges would overflow", file.display(), ln + 1);
            }
            x.push(v);
        }
    }
    if x.len() < 2 {
        bail!("{}: {} values, a history needs at least 2", file.display(), x.len());
    }
    let cycles = flexcut_post::rainflow::count(&x);
    let hist = flexcut_post::rainflow::histogram(&cycles, 0.0);
    if as_json {
        let table: Vec<_> = hist.iter().map(|(r, c)| serde_json::json!({"range": r, "count": c})).collect();
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({"cycles": cycles, "histogram": table}))?);
    } else {
        println!("{:>14} {:>8}", "range", "cycles");
        for (r, c) in &hist {
            println!("{r:>14.6e} {c:>8.1}");
        }
    }
    Ok(())
}

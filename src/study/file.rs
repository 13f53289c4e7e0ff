//! The study file (`study.toml`): variables, the pipeline per design, responses, objectives,
//! constraints, the design of experiments and the optimisation; read and checked as a whole
//! before anything runs.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::StudyError;

/// A study file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// a title for the report
    #[serde(default)]
    pub title: String,
    /// a run file (run.toml) whose model and `[[reduce]]` arguments the pipeline uses,
    /// relative to the study file
    pub run: Option<String>,
    /// the model file, relative to the study file (when there is no run file)
    pub model: Option<String>,
    /// the design variables
    #[serde(rename = "variable")]
    pub variables: Vec<Variable>,
    /// the pipeline of each design, in order
    #[serde(rename = "step", default)]
    pub steps: Vec<Step>,
    /// what is read from each design's files
    #[serde(rename = "response")]
    pub responses: Vec<Response>,
    /// responses to minimise or maximise
    #[serde(rename = "objective", default)]
    pub objectives: Vec<Objective>,
    /// bounds on responses
    #[serde(rename = "constraint", default)]
    pub constraints: Vec<Constraint>,
    /// the design of experiments (the optimisation's first population)
    pub doe: Doe,
    /// the multi-objective optimisation after the design of experiments
    pub optimize: Option<Optimize>,
    /// a reference design (e.g. the current one), run first and compared with in the report:
    /// a value per variable
    pub baseline: Option<std::collections::BTreeMap<String, f64>>,
    /// files removed from a design's directory once its responses are read (e.g. a 290 MB
    /// super-element), relative to the design's directory
    #[serde(default)]
    pub cleanup: Vec<String>,
}

/// One design variable: a range (for the Latin hypercube and the optimisation) or levels (for
/// the grid), used in the pipeline's arguments as `{NAME}` and, with `attr`, set on the model.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    /// the name (letters, digits, `_`): `{NAME}` in the steps, the column header
    pub name: String,
    /// its unit, for the tables (SI)
    #[serde(default)]
    pub unit: String,
    /// the lower bound
    pub min: Option<f64>,
    /// the upper bound
    pub max: Option<f64>,
    /// the values of a grid (or the only values a sample may take)
    pub levels: Option<Vec<f64>>,
    /// the smallest step the pipeline resolves: a sampled value is rounded to it (default:
    /// 1e-5 of the range, as a power of ten)
    pub resolution: Option<f64>,
    /// a model attribute set to the value, `ELEMENT.ATTR` as `flexcut sweep --param` selects it
    pub attr: Option<String>,
    /// where the range comes from
    #[serde(default)]
    pub source: String,
}

/// One step of a design's pipeline, run in the design's directory: exactly one of `command`
/// (a program), `flexcut` (a flexcut command) or `reduce` (flexcut reduce with the run
/// file's arguments for that output).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// a name for messages and the log file
    pub name: String,
    /// a program and its arguments
    pub command: Option<Vec<String>>,
    /// a flexcut command's arguments
    pub flexcut: Option<Vec<String>>,
    /// the `output` of one of the run file's `[[reduce]]` entries: that reduction, of `mesh`
    pub reduce: Option<String>,
    /// the mesh `reduce` reduces (default: the run file's), relative to the design's directory
    pub mesh: Option<String>,
    /// a file (in the design's directory) that receives the step's standard output
    pub stdout: Option<String>,
}

/// One response: a number in a JSON file (`json` + `pointer`) or a statistic of a CSV column
/// (`csv` + `column` + `stat`), in a design's directory.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Response {
    /// the name (the column header)
    pub name: String,
    /// its unit (SI), for the tables
    #[serde(default)]
    pub unit: String,
    /// a JSON file
    pub json: Option<String>,
    /// the number's JSON pointer (RFC 6901), e.g. `/max_von_mises_pa`
    pub pointer: Option<String>,
    /// a CSV file (e.g. outputs.csv)
    pub csv: Option<String>,
    /// its column
    pub column: Option<String>,
    /// `max`, `min`, `max_abs`, `mean`, `rms`, `peak_mean_5` or `last`
    pub stat: Option<String>,
    /// the first seconds of the CSV left out (its first column is time) [s]
    #[serde(default)]
    pub skip: f64,
    /// only the rows whose columns lie in these closed ranges, e.g. the nodes of a region of
    /// fatigue.csv: `within = { "x [m]" = [0.3, 0.5], "z [m]" = [0.0, 0.04] }`
    #[serde(default)]
    pub within: std::collections::BTreeMap<String, [f64; 2]>,
}

/// Minimise or maximise a response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    /// smaller is better
    Min,
    /// larger is better
    Max,
}

/// An objective.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// the response
    pub response: String,
    /// its direction
    pub sense: Sense,
}

/// A constraint: the response within [min, max].
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// the response
    pub response: String,
    /// the lower bound (in the response's unit)
    pub min: Option<f64>,
    /// the upper bound
    pub max: Option<f64>,
}

/// The design of experiments.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Doe {
    /// `grid` (every combination of the variables' levels) or `lhs` (Latin hypercube)
    pub method: String,
    /// the number of Latin-hypercube samples
    pub samples: Option<usize>,
    /// the Latin hypercube's seed
    #[serde(default)]
    pub seed: u64,
}

/// The optimisation (NSGA-II).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optimize {
    /// `nsga2`
    pub method: String,
    /// designs per generation (default: the design of experiments' size)
    pub population: Option<usize>,
    /// generations after the design of experiments
    pub generations: usize,
    /// the seed of the selection, crossover and mutation draws
    #[serde(default)]
    pub seed: u64,
    /// SBX distribution index (default 20, Deb et al. 2002)
    pub eta_c: Option<f64>,
    /// polynomial mutation distribution index (default 20)
    pub eta_m: Option<f64>,
    /// crossover probability (default 0.9)
    pub p_c: Option<f64>,
}

/// The statistics a CSV response may take.
pub const STATS: [&str; 7] = ["max", "min", "max_abs", "mean", "rms", "peak_mean_5", "last"];

/// Reads a study file and checks every part of it that does not need the pipeline to run.
pub fn read(path: &Path) -> Result<StudyFile, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|err| StudyError::Io(crate::FileError { what: "cannot read", path: path.to_path_buf(), err }))?;
    let f: StudyFile = toml::from_str(&text).map_err(|e| StudyError::Format { path: path.to_path_buf(), msg: e.to_string() })?;
    check(&f).map_err(|msg| StudyError::Format { path: path.to_path_buf(), msg })?;
    Ok(f)
}

fn check(f: &StudyFile) -> Result<(), String> {
    if f.variables.is_empty() {
        return Err("no [[variable]]: a study needs at least one design variable".into());
    }
    let mut names: Vec<&str> = Vec::new();
    for (i, v) in f.variables.iter().enumerate() {
        let at = format!("variable {} ('{}')", i + 1, v.name);
        if v.name.is_empty() || !v.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("{at}: a name is letters, digits and '_' (it is written {{NAME}} in the steps)"));
        }
        if ["study", "design", "model"].contains(&v.name.as_str()) {
            return Err(format!("{at}: '{}' is a placeholder of its own ({{study}}, {{design}}, {{model}}); choose another name", v.name));
        }
        if names.contains(&v.name.as_str()) {
            return Err(format!("{at}: a second variable of that name"));
        }
        names.push(&v.name);
        match (v.min, v.max, &v.levels) {
            (Some(lo), Some(hi), _) if !(lo.is_finite() && hi.is_finite() && lo < hi) => return Err(format!("{at}: expected finite min < max, got {lo} and {hi}")),
            (Some(_), Some(_), _) => {}
            (None, None, Some(l)) if !l.is_empty() && l.iter().all(|x| x.is_finite()) => {}
            (None, None, Some(_)) => return Err(format!("{at}: levels must be at least one finite number")),
            _ => return Err(format!("{at}: expected min and max (a range), or levels")),
        }
        if let Some(r) = v.resolution {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!("{at}: resolution must be > 0, got {r}"));
            }
        }
        if v.attr.as_deref().is_some_and(|a| !a.contains('.')) {
            return Err(format!("{at}: attr is ELEMENT.ATTR (as flexcut sweep --param), got '{}'", v.attr.as_deref().unwrap_or_default()));
        }
    }
    for (i, s) in f.steps.iter().enumerate() {
        let kinds = [s.command.is_some(), s.flexcut.is_some(), s.reduce.is_some()].iter().filter(|k| **k).count();
        if kinds != 1 {
            return Err(format!("step {} ('{}'): expected exactly one of command, flexcut or reduce", i + 1, s.name));
        }
        if s.command.as_ref().is_some_and(|c| c.is_empty()) || s.flexcut.as_ref().is_some_and(|c| c.is_empty()) {
            return Err(format!("step {} ('{}'): an empty command", i + 1, s.name));
        }
        if s.reduce.is_some() && f.run.is_none() {
            return Err(format!("step {} ('{}'): a reduce step takes its arguments from the run file: name it with run = \"run.toml\"", i + 1, s.name));
        }
    }
    let mut rnames: Vec<&str> = Vec::new();
    for (i, r) in f.responses.iter().enumerate() {
        let at = format!("response {} ('{}')", i + 1, r.name);
        if r.name.is_empty() || rnames.contains(&r.name.as_str()) || names.contains(&r.name.as_str()) {
            return Err(format!("{at}: a response needs a name of its own (not a variable's or another response's)"));
        }
        rnames.push(&r.name);
        match (&r.json, &r.pointer, &r.csv, &r.column, &r.stat) {
            (Some(_), Some(p), None, None, None) if p.is_empty() || p.starts_with('/') => {}
            (Some(_), Some(p), None, None, None) => return Err(format!("{at}: a JSON pointer starts with '/', got '{p}'")),
            (None, None, Some(_), Some(_), Some(s)) if STATS.contains(&s.as_str()) => {}
            (None, None, Some(_), Some(_), Some(s)) => return Err(format!("{at}: stat '{s}': expected one of {}", STATS.join(", "))),
            _ => return Err(format!("{at}: expected json + pointer, or csv + column + stat")),
        }
        if !r.within.is_empty() && r.csv.is_none() {
            return Err(format!("{at}: within selects rows of a CSV response (csv + column + stat)"));
        }
        if let Some((c, [lo, hi])) = r.within.iter().find(|(_, [lo, hi])| !(lo.is_finite() && hi.is_finite() && lo <= hi)) {
            return Err(format!("{at}: within '{c}': expected finite [low, high] with low <= high, got [{lo}, {hi}]"));
        }
        if !(r.skip.is_finite() && r.skip >= 0.0) {
            return Err(format!("{at}: skip must be >= 0 s"));
        }
    }
    if f.responses.is_empty() {
        return Err("no [[response]]: a study needs at least one response".into());
    }
    for o in &f.objectives {
        if !rnames.contains(&o.response.as_str()) {
            return Err(format!("objective '{}': no response of that name (responses: {})", o.response, rnames.join(", ")));
        }
    }
    for c in &f.constraints {
        if !rnames.contains(&c.response.as_str()) {
            return Err(format!("constraint '{}': no response of that name (responses: {})", c.response, rnames.join(", ")));
        }
        if c.min.is_none() && c.max.is_none() {
            return Err(format!("constraint '{}': expected min, max or both", c.response));
        }
    }
    match f.doe.method.as_str() {
        "grid" => {
            if let Some(v) = f.variables.iter().find(|v| v.levels.is_none()) {
                return Err(format!("doe: a grid needs levels for every variable; '{}' has none", v.name));
            }
        }
        "lhs" => match f.doe.samples {
            Some(n) if n >= 2 => {}
            _ => return Err("doe: a Latin hypercube needs samples >= 2".into()),
        },
        m => return Err(format!("doe: method '{m}': expected grid or lhs")),
    }
    if let Some(o) = &f.optimize {
        if o.method != "nsga2" {
            return Err(format!("optimize: method '{}': expected nsga2", o.method));
        }
        if f.objectives.is_empty() {
            return Err("optimize: needs at least one [[objective]]".into());
        }
        if o.population.is_some_and(|p| p < 4) {
            return Err("optimize: population must be at least 4".into());
        }
        if let Some(v) = f.variables.iter().find(|v| v.min.is_none()) {
            return Err(format!("optimize: variable '{}' has levels only; NSGA-II needs a range (min, max) for every variable", v.name));
        }
        for (k, x) in [("eta_c", o.eta_c), ("eta_m", o.eta_m)] {
            if x.is_some_and(|x| !(x.is_finite() && x >= 0.0)) {
                return Err(format!("optimize: {k} must be >= 0"));
            }
        }
        if o.p_c.is_some_and(|p| !(0.0..=1.0).contains(&p)) {
            return Err("optimize: p_c must be in [0, 1]".into());
        }
    }
    if let Some(b) = &f.baseline {
        for v in &f.variables {
            let x = *b.get(&v.name).ok_or_else(|| format!("baseline: no value for variable '{}'", v.name))?;
            let inside = match (v.min, v.max, &v.levels) {
                (Some(lo), Some(hi), _) => (lo..=hi).contains(&x),
                (_, _, Some(l)) => l.contains(&x),
                _ => false,
            };
            if !inside {
                return Err(format!("baseline: {} = {x} is outside the variable's range or levels", v.name));
            }
        }
        if let Some(k) = b.keys().find(|k| !names.contains(&k.as_str())) {
            return Err(format!("baseline: '{k}' is not a variable ({})", names.join(", ")));
        }
    }
    if f.run.is_some() && f.model.is_some() {
        return Err("expected run (a run.toml) or model, not both".into());
    }
    if f.variables.iter().any(|v| v.attr.is_some()) && f.run.is_none() && f.model.is_none() {
        return Err("a variable with attr sets a model attribute: name the model (model = ...) or the run file (run = ...)".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
[[variable]]
name = "b"
min = 0.02
max = 0.06
[[step]]
name = "beam"
command = ["python3", "{study}/beam.py", "{b}"]
stdout = "r.json"
[[response]]
name = "mass"
json = "r.json"
pointer = "/mass"
[[objective]]
response = "mass"
sense = "min"
[doe]
method = "lhs"
samples = 8
"#;

    fn err(text: &str) -> String {
        let f: StudyFile = toml::from_str(text).unwrap();
        check(&f).unwrap_err()
    }

    #[test]
    fn a_study_file_is_checked_before_anything_runs() {
        let f: StudyFile = toml::from_str(OK).unwrap();
        check(&f).unwrap();
        assert!(err(&OK.replace("max = 0.06", "max = 0.01")).contains("variable 1 ('b'): expected finite min < max"));
        assert!(err(&OK.replace("name = \"b\"", "name = \"b c\"")).contains("letters, digits and '_'"));
        assert!(err(&OK.replace("pointer = \"/mass\"", "pointer = \"mass\"")).contains("starts with '/'"));
        assert!(err(&OK.replace("response = \"mass\"", "response = \"stress\"")).contains("objective 'stress': no response of that name (responses: mass)"));
        assert!(err(&OK.replace("method = \"lhs\"", "method = \"grid\"")).contains("a grid needs levels for every variable; 'b' has none"));
        assert!(err(&OK.replace("samples = 8", "samples = 1")).contains("samples >= 2"));
        assert!(err(&OK.replace("stdout = \"r.json\"", "stdout = \"r.json\"\nflexcut = [\"modes\"]")).contains("exactly one of command, flexcut or reduce"));
        assert!(err(&format!("{OK}\n[optimize]\nmethod = \"moga\"\ngenerations = 2\n")).contains("method 'moga': expected nsga2"));
        let e = toml::from_str::<StudyFile>(&OK.replace("samples = 8", "samples = 8\nsample = 3")).unwrap_err().to_string();
        assert!(e.contains("unknown field `sample`"), "{e}");
    }
}

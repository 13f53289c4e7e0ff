//! Parameters declared once: name, symbol, unit, range, default and the source of the default.
//! The table drives parsing and validation (`solver_settings` in load.rs), the attributes an
//! element allows, the defaults of `SolverSettings`, the error messages, and the generated
//! parameter reference (`reference_markdown`, docs/parameters.md).

use crate::model::SolverSettings;

/// What values a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// a finite number > 0
    Positive,
    /// a finite number in [lo, hi]
    Closed(f64, f64),
    /// an integer > 0
    Count,
    /// one of these words
    Word(&'static [&'static str]),
}

/// One attribute of an extension element.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// the attribute, e.g. `step`
    pub name: &'static str,
    /// its symbol in the equations, e.g. `h`
    pub symbol: &'static str,
    /// SI unit, `-` for none
    pub unit: &'static str,
    pub range: Range,
    /// the default as written in a file (empty: none, the attribute decides a mode)
    pub default: &'static str,
    /// what it is, and why the default is what it is
    pub doc: &'static str,
}

impl Param {
    /// What the parameter expects, for error messages and the reference.
    pub fn expected(&self) -> String {
        let unit = if self.unit == "-" { String::new() } else { format!(" {}", self.unit) };
        match self.range {
            Range::Positive => format!("a number > 0{unit}"),
            Range::Closed(lo, hi) => format!("a number in [{lo}, {hi}]{unit}"),
            Range::Count => "a whole number > 0".into(),
            Range::Word(w) => w.join(" or "),
        }
    }

    /// The value `v` checked against the range: the number (words: their index).
    pub fn parse(&self, v: &str) -> Result<f64, String> {
        let v = v.trim();
        let ok = match self.range {
            Range::Positive => v.parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0),
            Range::Closed(lo, hi) => v.parse::<f64>().ok().filter(|x| x.is_finite() && (lo..=hi).contains(x)),
            Range::Count => v.parse::<usize>().ok().filter(|k| *k > 0).map(|k| k as f64),
            Range::Word(w) => w.iter().position(|x| *x == v).map(|i| i as f64),
        };
        ok.ok_or_else(|| format!("{}=\"{v}\": expected {}", self.name, self.expected()))
    }
}

/// `<flexcut:solver>`: the integrator and the static solution.
pub const SOLVER: &[Param] = &[
    Param { name: "step", symbol: "h", unit: "s", range: Range::Positive, default: "1e-3", doc: "time step (the first of an adaptive run); the default takes 5 steps per period of a 200 Hz mode" },
    Param { name: "duration", symbol: "T", unit: "s", range: Range::Positive, default: "1", doc: "simulated time of `simulate`" },
    Param {
        name: "rho_inf",
        symbol: "rho_inf",
        unit: "-",
        range: Range::Closed(0.0, 1.0),
        default: "0.8",
        doc: "spectral radius of generalized-alpha at infinite frequency (Chung & Hulbert 1993); 0.8 damps unresolved high-frequency modes mildly, 1 is the trapezoidal rule",
    },
    Param { name: "adaptive", symbol: "", unit: "-", range: Range::Word(&["false", "true"]), default: "false", doc: "step size from the local error estimate (Geradin & Cardona 2001, 11.2) instead of fixed steps" },
    Param { name: "rtol", symbol: "", unit: "-", range: Range::Positive, default: "1e-4", doc: "relative tolerance of the local error (adaptive)" },
    Param { name: "atol", symbol: "", unit: "m or rad", range: Range::Positive, default: "1e-6", doc: "absolute tolerance of the local error (adaptive)" },
    Param { name: "min_step", symbol: "h_min", unit: "s", range: Range::Positive, default: "1e-9", doc: "smallest step a failing step may be halved to before the run stops" },
    Param { name: "max_step", symbol: "h_max", unit: "s", range: Range::Positive, default: "inf", doc: "largest step (adaptive)" },
    Param { name: "newton_tol", symbol: "", unit: "-", range: Range::Positive, default: "1e-8", doc: "Newton convergence: position increment relative to the step's motion" },
    Param { name: "max_newton", symbol: "", unit: "-", range: Range::Count, default: "12", doc: "Newton iterations before a step is halved" },
    Param { name: "output_rate", symbol: "f_out", unit: "Hz", range: Range::Positive, default: "", doc: "output samples per second, independent of the step (default: every step)" },
    Param { name: "start", symbol: "", unit: "-", range: Range::Word(&["equilibrium", "assembly"]), default: "equilibrium", doc: "start a simulation from the static equilibrium or from the assembled initial configuration" },
    Param { name: "load_steps", symbol: "", unit: "-", range: Range::Count, default: "1", doc: "load steps of the static solution (more for strongly nonlinear supports)" },
];

/// The attribute names of a table.
pub fn names(table: &[Param]) -> Vec<&'static str> {
    table.iter().map(|p| p.name).collect()
}

/// The value of `name` in `table` as a number (its default; words: their index).
fn default_of(table: &[Param], name: &str) -> f64 {
    let p = table.iter().find(|p| p.name == name).expect("a parameter of the table");
    if p.default == "inf" { f64::INFINITY } else { p.parse(p.default).expect("a table default is in its own range") }
}

/// `SolverSettings` with every value at the table's default.
pub fn solver_defaults() -> SolverSettings {
    let d = |n: &str| default_of(SOLVER, n);
    SolverSettings {
        rho_inf: d("rho_inf"),
        step: d("step"),
        duration: d("duration"),
        adaptive: d("adaptive") == 1.0,
        rtol: d("rtol"),
        atol: d("atol"),
        min_step: d("min_step"),
        max_step: d("max_step"),
        newton_tol: d("newton_tol"),
        max_newton: d("max_newton") as usize,
        output_interval: None,
        start_from_equilibrium: d("start") == 0.0,
        load_steps: d("load_steps") as usize,
    }
}

/// Sets `name` of `s` to the checked value `x` (`Param::parse`).
pub fn set_solver(s: &mut SolverSettings, name: &str, x: f64) {
    match name {
        "step" => s.step = x,
        "duration" => s.duration = x,
        "rho_inf" => s.rho_inf = x,
        "adaptive" => s.adaptive = x == 1.0,
        "rtol" => s.rtol = x,
        "atol" => s.atol = x,
        "min_step" => s.min_step = x,
        "max_step" => s.max_step = x,
        "newton_tol" => s.newton_tol = x,
        "max_newton" => s.max_newton = x as usize,
        "output_rate" => s.output_interval = Some(1.0 / x),
        "start" => s.start_from_equilibrium = x == 0.0,
        "load_steps" => s.load_steps = x as usize,
        _ => unreachable!("every SOLVER parameter has a slot: {name}"),
    }
}

/// The parameter reference, as Markdown (docs/parameters.md is this text for the shipped
/// registry): the tables with unit, range and default; for the elements whose attributes are
/// not in a table yet, their attribute names.
pub fn reference_markdown(builtin: &[(&str, &[&str])], registry: &crate::plugin::Registry) -> String {
    let mut s = String::from("# Parameter reference\n\nGenerated from the parameter tables in `crates/flexcut-model/src/params.rs` and the element registry (`flexcut parameters` prints it; a test keeps this file equal to it). Units SI.\n");
    for (element, table) in [("solver", SOLVER)] {
        s.push_str(&format!("\n## `<flexcut:{element}>`\n\n| attribute | symbol | unit | values | default | meaning |\n|---|---|---|---|---|---|\n"));
        for p in table {
            let default = if p.default.is_empty() { "(none)" } else { p.default };
            s.push_str(&format!("| `{}` | {} | {} | {} | {} | {} |\n", p.name, p.symbol, p.unit, p.expected(), default, p.doc));
        }
    }
    s.push_str("\n## Elements whose attributes are not in a table yet\n\nTheir units, ranges and defaults are in docs/model-reference.md and in each element's module documentation; the names below are what the model reader accepts.\n\n| element | attributes |\n|---|---|\n");
    let mut rows: Vec<(String, String)> = builtin.iter().map(|(k, a)| (k.to_string(), a.join(", "))).collect();
    rows.extend(registry.types.iter().map(|(k, (_, a))| (k.to_string(), a.join(", "))));
    rows.sort();
    for (k, a) in rows {
        s.push_str(&format!("| `<flexcut:{k}>` | {a} |\n"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every table default is in its own range, and the defaults are what the engine uses.
    #[test]
    fn defaults_parse_and_are_the_settings_defaults() {
        let s = solver_defaults();
        assert_eq!((s.step, s.duration, s.rho_inf, s.max_newton, s.load_steps), (1e-3, 1.0, 0.8, 12, 1));
        assert!(s.start_from_equilibrium && !s.adaptive && s.max_step.is_infinite() && s.output_interval.is_none());
        assert!(SOLVER.iter().find(|p| p.name == "rho_inf").unwrap().parse("1.5").unwrap_err().contains("expected a number in [0, 1]"));
        assert!(SOLVER.iter().find(|p| p.name == "max_newton").unwrap().parse("2.5").is_err());
    }
}

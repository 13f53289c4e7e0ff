//! A load history at a marker (`<flexcut:load_history>`): force and moment components read
//! from a CSV file, linear between its samples, so that a computed or measured load (a cutting
//! head's loads on prescribed kinematics, a strain-gauge record) drives a model.
//!
//! The file: a header line, then one sample per line, comma-separated. The column `time [s]`
//! holds increasing times; the load columns are `{prefix}fx [N]`, `fy [N]`, `fz [N]`,
//! `tx [N m]`, `ty [N m]`, `tz [N m]` (any of them; an absent one is zero), so a flexcut
//! outputs.csv drives a model directly: `file="run/outputs.csv" prefix="cut."` applies the
//! cutting head's loads of that run. Components are in the world frame, or in the marker's
//! own axes with `frame="marker"` (the studies' head-frame loads), times `scale`.
//! Before the first sample the first values act; after the last, none (`after="zero"`), the
//! last values (`"hold"`) or the record again from its start (`"repeat"`, a periodic load).

use flexcut_model::geom::V3;
use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementOutput, ForceElement, Problem};

/// Most samples a load history holds [-]: 10^7 samples are 2.8 h at 1 kHz, 560 MB of f64 for
/// seven columns; more is a file that is not a load history (and would size memory without
/// bound).
const MAX_SAMPLES: usize = 10_000_000;

/// The load columns, after the prefix: forces [N], then moments [N m].
const COLUMNS: [&str; 6] = ["fx [N]", "fy [N]", "fz [N]", "tx [N m]", "ty [N m]", "tz [N m]"];

/// The attributes of `<flexcut:load_history>`.
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker", "", "-", Range::Marker, "", "the point loaded (the load acts on its body)"),
    p("file", "", "-", Range::File, "", "the CSV file: `time [s]` and any of `{prefix}fx [N]` ... `{prefix}tz [N m]`"),
    p("prefix", "", "-", Range::Text, "", "the load columns' prefix, e.g. `cut.` for a cutting head's channels of a flexcut outputs.csv"),
    p("frame", "", "-", Range::Word(&["world", "marker"]), "world", "axes of the components: world, or the marker's own (a head frame)"),
    p("scale", "", "-", Range::Real, "1", "factor on every component (e.g. 1000 for a file in kN and kN m)"),
    p("after", "", "-", Range::Word(&["zero", "hold", "repeat"]), "zero", "after the last sample: no load (the record ended; assumption: a history is not extended unless asked), the last values, or the record again"),
];

/// `<flexcut:load_history>` (module documentation).
#[derive(Debug, Clone)]
pub(crate) struct LoadHistory {
    /// the element's name
    pub name: String,
    /// the model marker index
    pub markers: [usize; 1],
    /// t_k [s], increasing
    pub times: Vec<f64>,
    /// the six components at each time, scaled [N, N m]
    pub loads: [Vec<f64>; 6],
    /// components in the marker's axes (else world)
    pub in_marker_frame: bool,
    /// after the last sample
    pub after: After,
}

/// What acts after the last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum After {
    Zero,
    Hold,
    Repeat,
}

/// The factory of `<flexcut:load_history>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let m = a.marker_id("marker");
    let frame = a.word("frame");
    let scale = a.num("scale");
    let after = a.word("after");
    let prefix = if a.has("prefix") { a.str("prefix") } else { Some(String::new()) };
    let Some(path) = a.path_opt("file") else {
        a.problems.push(Problem::new(a.spec.line, format!("load_history '{name}': file=\"...\" is required (a CSV with `time [s]` and load columns)")));
        return None;
    };
    let (m, frame, scale, after, prefix) = (m?, frame?, scale?, after?, prefix?);
    match read(&path, &prefix, scale) {
        Ok((times, loads)) => {
            let after = match after {
                "hold" => After::Hold,
                "repeat" => After::Repeat,
                _ => After::Zero,
            };
            Some(Box::new(LoadHistory { name, markers: [m], times, loads, in_marker_frame: frame == "marker", after }))
        }
        Err(msg) => {
            let line = a.line_of("file");
            a.problems.push(Problem::new(line, format!("load_history '{name}': {}: {msg}", path.display())));
            None
        }
    }
}

/// The times and the six scaled components of a load-history file (absent columns zero).
fn read(path: &std::path::Path, prefix: &str, scale: f64) -> Result<(Vec<f64>, [Vec<f64>; 6]), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().ok_or("empty file, expected a header line")?.split(',').map(str::trim).collect();
    let ti = head.iter().position(|h| *h == "time [s]").ok_or_else(|| format!("line 1: no column `time [s]` (columns: {})", head.join(", ")))?;
    let cols: Vec<Option<usize>> = COLUMNS.iter().map(|c| head.iter().position(|h| *h == format!("{prefix}{c}"))).collect();
    if cols.iter().all(Option::is_none) {
        return Err(format!("line 1: none of the load columns {} (with prefix \"{prefix}\")", COLUMNS.map(|c| format!("`{prefix}{c}`")).join(", ")));
    }
    let mut times = Vec::new();
    let mut loads: [Vec<f64>; 6] = Default::default();
    for (k, l) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let line = k + 2;
        if times.len() == MAX_SAMPLES {
            return Err(format!("line {line}: more than {MAX_SAMPLES} samples"));
        }
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        let num = |i: usize| -> Result<f64, String> {
            let s = f.get(i).ok_or_else(|| format!("line {line}: {} fields, the header has {}", f.len(), head.len()))?;
            s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("line {line}, column `{}`: '{s}' is not a finite number", head[i]))
        };
        let t = num(ti)?;
        if let Some(&prev) = times.last() {
            if !(t > prev) {
                return Err(format!("line {line}: time {t} s does not increase (the previous sample is at {prev} s)"));
            }
        }
        times.push(t);
        for (c, col) in cols.iter().enumerate() {
            loads[c].push(match col {
                Some(i) => scale * num(*i)?,
                None => 0.0,
            });
        }
    }
    if times.len() < 2 {
        return Err(format!("{} samples, expected at least two", times.len()));
    }
    Ok((times, loads))
}

impl LoadHistory {
    /// The force [N] and moment [N m] at t [s], in the file's axes (before the frame turn).
    pub(crate) fn at(&self, t: f64) -> (V3, V3) {
        let (t0, t1) = (self.times[0], self.times[self.times.len() - 1]);
        let t = match self.after {
            After::Zero if t > t1 => return (V3::zeros(), V3::zeros()),
            After::Repeat if t > t1 => t0 + (t - t0).rem_euclid(t1 - t0),
            _ => t,
        };
        let c = |k: usize| flexcut_model::interp_clamped(&self.times, &self.loads[k], t);
        (V3::new(c(0), c(1), c(2)), V3::new(c(3), c(4), c(5)))
    }
}

impl ForceElement for LoadHistory {
    fn type_name(&self) -> &'static str {
        "load_history"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        COLUMNS.iter().map(|c| format!("{c} (world)")).collect()
    }
    fn evaluate(&self, ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        let (f, m) = self.at(ctx.t);
        let (f, m) = if self.in_marker_frame {
            let r = &ctx.markers[0].rotation;
            (r * f, r * m)
        } else {
            (f, m)
        };
        out.forces[0] = f;
        out.torques[0] = m;
        out.channels[..6].copy_from_slice(&[f.x, f.y, f.z, m.x, m.y, m.z]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn history(after: After) -> LoadHistory {
        LoadHistory { name: "h".into(), markers: [0], times: vec![1.0, 2.0, 3.0], loads: [vec![0.0, 10.0, 0.0], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![5.0, 5.0, 5.0]], in_marker_frame: false, after }
    }

    /// Linear between samples, the first values before the record, and after it what `after`
    /// says: nothing, the last values, or the record again from its start.
    #[test]
    fn a_history_is_linear_between_samples_and_ends_as_asked() {
        let h = history(After::Zero);
        assert_eq!(h.at(0.5).0.x, 0.0);
        assert_eq!(h.at(1.5).0.x, 5.0);
        assert_eq!(h.at(2.25).0.x, 7.5);
        assert_eq!(h.at(2.25).1.z, 5.0);
        assert_eq!(h.at(3.5), (V3::zeros(), V3::zeros()));
        assert_eq!(history(After::Hold).at(3.5).1.z, 5.0);
        // repeat: 3.5 s is 1.5 s of the 2 s record again
        assert!((history(After::Repeat).at(3.5).0.x - 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_file_is_checked_line_by_line() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("l.csv");
        let err = |text: &str| {
            std::fs::write(&f, text).unwrap();
            read(&f, "cut.", 1.0).unwrap_err()
        };
        assert!(err("t,fx [N]\n0,1\n").contains("no column `time [s]`"));
        assert!(err("time [s],fx [N]\n0,1\n1,2\n").contains("none of the load columns `cut.fx [N]`"));
        assert!(err("time [s],cut.fx [N]\n0,1\n0,2\n").contains("line 3: time 0 s does not increase"));
        assert!(err("time [s],cut.fx [N]\n0,1\n1,x\n").contains("line 3, column `cut.fx [N]`: 'x' is not a finite number"));
        assert!(err("time [s],cut.fx [N]\n0,1\n").contains("1 samples, expected at least two"));
        std::fs::write(&f, "time [s],cut.fx [N],cut.tz [N m]\n0,1,2\n1,3,4\n").unwrap();
        let (t, l) = read(&f, "cut.", 1000.0).unwrap();
        assert_eq!((t, l[0].clone(), l[5].clone(), l[1].clone()), (vec![0.0, 1.0], vec![1000.0, 3000.0], vec![2000.0, 4000.0], vec![0.0, 0.0]));
    }
}

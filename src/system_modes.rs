//! What `system-modes` reports of a linearised machine ([`crate::simulation::linearise`]), as
//! library calls: the modes shown (up to a frequency), their JSON document and bar plot, the
//! frequency response between two markers, and a Rerun recording of the mode shapes.

use std::path::{Path, PathBuf};

use flexcut_dynamics::linear;
use flexcut_model::Model;
use serde_json::json;

use crate::simulation::Linearised;

/// Why a system-modes output cannot be made. The messages name the parameter (`fmax`, `frf`,
/// `frf_range`) as the caller's input.
#[derive(Debug, thiserror::Error)]
pub enum SystemModesError {
    /// a value out of its range, named by its parameter
    #[error("{param} {msg}")]
    Invalid {
        /// the parameter
        param: &'static str,
        /// the value and what was expected
        msg: String,
    },
    /// the bar plot
    #[error(transparent)]
    Plot(#[from] flexcut_post::PostError),
    /// the FRF file
    #[error(transparent)]
    Write(#[from] flexcut_fxb::FxbError),
    /// the recording
    #[error(transparent)]
    Recording(#[from] flexcut_rerun::RrdError),
}

type Result<T> = std::result::Result<T, SystemModesError>;

fn invalid(param: &'static str, msg: String) -> SystemModesError {
    SystemModesError::Invalid { param, msg }
}

/// The undamped modes at or below `fmax` [Hz] (all without it), by index: a prefix, as the
/// modes ascend.
pub fn shown(lin: &Linearised<'_>, fmax: Option<f64>) -> Result<Vec<usize>> {
    if let Some(f) = fmax {
        if !(f.is_finite() && f > 0.0) {
            return Err(invalid("fmax", format!("{f}: expected a frequency > 0 Hz")));
        }
    }
    let u = &lin.modes.undamped;
    Ok((0..u.len()).filter(|&i| fmax.is_none_or(|f| u[i].frequency_hz <= f)).collect())
}

/// The system modes as a JSON document: the undamped modes shown with their damped partners
/// (MAC), reduction limits and energy shares per body, the damped modes, the real poles.
pub fn json(lin: &Linearised<'_>, shown: &[usize], fmax: Option<f64>, recording: Option<&flexcut_rerun::Summary>) -> serde_json::Value {
    let modes = &lin.modes;
    let pairs: Vec<serde_json::Value> = shown
        .iter()
        .map(|m| match modes.pairs[*m] {
            Some(p) => json!({"damped": p.damped, "mac": p.mac}),
            None => serde_json::Value::Null,
        })
        .collect();
    json!({
        "recording": recording,
        "linearised_at": lin.at,
        "fmax_hz": fmax,
        "bodies": modes.bodies,
        "frequencies_hz": shown.iter().map(|&i| modes.undamped[i].frequency_hz).collect::<Vec<_>>(),
        "beyond_reduction": shown.iter().map(|&i| modes.undamped[i].beyond_reduction()).collect::<Vec<_>>(),
        "reduction_limit_hz": shown.iter().map(|&i| modes.undamped[i].reduction_limit_hz).collect::<Vec<_>>(),
        "damped_pair": pairs,
        "damped_natural_frequencies_hz": modes.damped.iter().map(|m| m.frequency_hz).collect::<Vec<_>>(),
        "damped_oscillation_frequencies_hz": modes.damped.iter().map(|m| m.oscillation_hz).collect::<Vec<_>>(),
        "damping_ratios": modes.damped.iter().map(|m| m.damping_ratio).collect::<Vec<_>>(),
        "damped_unmatched": modes.unmatched,
        "real_poles": modes.real,
        "kinetic_energy_share": shown.iter().map(|&i| modes.undamped[i].kinetic_share.clone()).collect::<Vec<_>>(),
        "strain_energy_share": shown.iter().map(|&i| modes.undamped[i].strain_share.clone()).collect::<Vec<_>>(),
        "damped_kinetic_energy_share": modes.damped.iter().map(|m| m.kinetic_share.clone()).collect::<Vec<_>>(),
    })
}

/// A bar plot of the undamped frequencies shown, each labelled with the body holding most of
/// its kinetic energy (`stem`.png and .svg); returns the files written.
pub fn plot(model: &Model, lin: &Linearised<'_>, shown: &[usize], stem: &Path) -> Result<Vec<PathBuf>> {
    let modes = &lin.modes;
    let labels: Vec<String> = shown
        .iter()
        .map(|&i| (i, &modes.undamped[i]))
        .map(|(i, m)| {
            let (b, s) = m.kinetic_share.iter().enumerate().fold((0, 0.0), |a, (k, &s)| if s > a.1 { (k, s) } else { a });
            format!("{} {} {:.0}%", i + 1, modes.bodies.get(b).map(|s| s.as_str()).unwrap_or("-"), 100.0 * s)
        })
        .collect();
    let f: Vec<f64> = shown.iter().map(|&i| modes.undamped[i].frequency_hz).collect();
    Ok(flexcut_post::plot::bars(stem, &format!("system modes of {} at {}", model.name, lin.at), "undamped frequency [Hz]", &labels, &f, true)?)
}

/// A frequency response: a unit force at one marker in one direction, the acceleration at
/// another marker in another direction.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfRequest {
    /// the marker the force acts at
    pub from: String,
    /// the force's direction (world) [-]
    pub from_dir: [f64; 3],
    /// the marker whose acceleration is taken
    pub to: String,
    /// the acceleration's direction (world) [-]
    pub to_dir: [f64; 3],
    /// the frequencies [Hz]
    pub frequencies_hz: Vec<f64>,
}

impl FrfRequest {
    /// Parses `FROM_MARKER:dx,dy,dz:TO_MARKER:dx,dy,dz` and `fmin,fmax,count` (count
    /// frequencies spaced logarithmically from fmin to fmax [Hz]).
    pub fn parse(spec: &str, range: &str) -> Result<FrfRequest> {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 4 {
            return Err(invalid("frf", format!("{spec}: expected FROM_MARKER:dx,dy,dz:TO_MARKER:dx,dy,dz")));
        }
        let r: Vec<f64> = range.split(',').map(|x| x.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|e| invalid("frf_range", format!("{range}: {e}")))?;
        if r.len() != 3 || !(r[0] > 0.0 && r[1] > r[0] && r[2] >= 2.0) {
            return Err(invalid("frf_range", format!("{range}: expected fmin,fmax,count with 0 < fmin < fmax, count >= 2")));
        }
        let n = r[2] as usize;
        let frequencies_hz = (0..n).map(|i| r[0] * (r[1] / r[0]).powf(i as f64 / (n - 1) as f64)).collect();
        Ok(FrfRequest { from: parts[0].into(), from_dir: direction(parts[1])?, to: parts[2].into(), to_dir: direction(parts[3])?, frequencies_hz })
    }
}

/// A finite, non-zero direction `dx,dy,dz` (a zero one gives an all-zero response).
fn direction(s: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|e| invalid("frf", format!("direction '{s}': {e}")))?;
    if v.len() != 3 {
        return Err(invalid("frf", format!("direction '{s}': three numbers")));
    }
    if !(v.iter().all(|x| x.is_finite()) && v.iter().any(|x| *x != 0.0)) {
        return Err(invalid("frf", format!("direction '{s}': expected a finite, non-zero direction (a zero one gives an all-zero response)")));
    }
    Ok([v[0], v[1], v[2]])
}

/// The frequency response of the linearised machine: magnitude [(m/s^2)/N] and phase [rad]
/// at each frequency.
pub fn frf(model: &Model, lin: &mut Linearised<'_>, req: &FrfRequest) -> Result<Vec<(f64, f64)>> {
    let marker = |name: &str| model.marker_index(name).ok_or_else(|| invalid("frf", format!("marker '{name}': the model has no such marker")));
    let (mi, mo) = (marker(&req.from)?, marker(&req.to)?);
    Ok(linear::frf(&lin.sys, &lin.st, &mut lin.ws, &lin.lin, mi, req.from_dir, mo, req.to_dir, &req.frequencies_hz))
}

/// An FRF as CSV: frequency [Hz], magnitude [(m/s^2)/N], phase [rad].
pub fn frf_csv(req: &FrfRequest, h: &[(f64, f64)]) -> String {
    let mut csv = String::from("frequency [Hz],magnitude [(m/s^2)/N],phase [rad]\n");
    for (f, (a, p)) in req.frequencies_hz.iter().zip(h) {
        csv.push_str(&format!("{f:.12e},{a:.12e},{p:.12e}\n"));
    }
    csv
}

/// The machine at its linearisation point and the mode shapes shown, as a Rerun recording.
pub fn recording(path: &Path, model: &Model, lin: &mut Linearised<'_>, shown: &[usize], title: &str, opts: flexcut_rerun::Options) -> Result<flexcut_rerun::Summary> {
    let mut r = flexcut_rerun::Recording::create(path, model, title, opts)?;
    r.set_modes(&lin.modes, shown.len());
    r.frame(&lin.sys, &lin.st, &mut lin.ws)?;
    r.system_modes(&lin.sys, &lin.st, &lin.modes, shown.len())?;
    Ok(r.finish()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frf_requests_parse_and_refuse_what_would_give_no_response() {
        let r = FrfRequest::parse("a:1,0,0:b:0,0,1", "1,100,3").unwrap();
        assert_eq!((r.from.as_str(), r.to.as_str(), r.from_dir, r.to_dir), ("a", "b", [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]));
        // logarithmic: 1, 10, 100 Hz
        assert!((r.frequencies_hz[1] - 10.0).abs() < 1e-12 && (r.frequencies_hz[2] - 100.0).abs() < 1e-12, "{:?}", r.frequencies_hz);
        for (spec, range, param) in [("a:1,0,0:b", "1,100,3", "frf"), ("a:0,0,0:b:0,0,1", "1,100,3", "frf"), ("a:1,0:b:0,0,1", "1,100,3", "frf"), ("a:1,0,0:b:0,0,1", "100,1,3", "frf_range"), ("a:1,0,0:b:0,0,1", "1,100", "frf_range")] {
            let e = FrfRequest::parse(spec, range).unwrap_err();
            assert!(matches!(e, SystemModesError::Invalid { param: p, .. } if p == param), "{spec} {range}: {e}");
        }
    }
}

//! `flexcut sweep`: a parameter grid over a model, each point simulated and summarised in one
//! table row (statistics of chosen channels); in parallel on this machine, or one slice of
//! the grid per process (`--shard K/N`, e.g. a Slurm array task) with `--merge` joining the
//! slices' tables.
//!
//! A parameter is `NAME.ATTR=V1,V2,...`: the attribute ATTR of the model element whose
//! `name` is NAME (a cylinder, cutting head, track, joint, link...; sensors are skipped; of
//! several, the one that has ATTR; `TAG:NAME.ATTR` picks by tag as well), or of the one element whose tag is NAME
//! (`solver`, `gravity`), or `TAG[KEY=VALUE].ATTR` for an element without a name, e.g.
//! `driver[joint=slew].speed` (the swing speed). Each grid point's model is written next to the
//! original (so relative file references still resolve) under a temporary name and removed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rayon::prelude::*;

#[derive(Debug, Clone)]
pub struct Param {
    pub element: String,
    pub attr: String,
    pub values: Vec<String>,
}

impl Param {
    pub fn parse(s: &str) -> Result<Param> {
        // the '=' of the values is the first one after a TAG[KEY=VALUE] selector's ']'
        let from = match (s.find('['), s.find(']')) {
            (Some(a), Some(b)) if a < b => b,
            _ => 0,
        };
        let eq = s[from..].find('=').map(|i| i + from).with_context(|| format!("--param '{s}': expected NAME.ATTR=V1,V2,..."))?;
        let (lhs, rhs) = (&s[..eq], &s[eq + 1..]);
        let (element, attr) = lhs.rsplit_once('.').with_context(|| format!("--param '{s}': expected NAME.ATTR before '=' (e.g. lift.supply_pressure)"))?;
        let values: Vec<String> = rhs.split(',').map(|v| v.trim().to_string()).filter(|v| !v.is_empty()).collect();
        if element.is_empty() || attr.is_empty() || values.is_empty() {
            bail!("--param '{s}': expected NAME.ATTR=V1,V2,... with at least one value");
        }
        Ok(Param { element: element.into(), attr: attr.into(), values })
    }
    fn label(&self) -> String {
        format!("{}.{}", self.element, self.attr)
    }
}

/// One grid point: its index and parameter values.
fn grid(params: &[Param]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![vec![]];
    for p in params {
        out = out.into_iter().flat_map(|row| p.values.iter().map(move |v| [row.clone(), vec![v.clone()]].concat())).collect();
    }
    out
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (k, n) = s.split_once('/').with_context(|| format!("--shard '{s}': expected K/N, e.g. 3/8"))?;
    let (k, n): (usize, usize) = (k.trim().parse().with_context(|| format!("--shard '{s}': K is not a number"))?, n.trim().parse().with_context(|| format!("--shard '{s}': N is not a number"))?);
    if n == 0 || k == 0 || k > n {
        bail!("--shard {k}/{n}: expected 1 <= K <= N");
    }
    Ok((k, n))
}

/// Simulates one model file into `out` (outputs.csv, summary.json).
fn run_point(exe: &Path, model: &Path, duration: Option<f64>, out: &Path) -> Result<()> {
    let mut cmd = crate::run::child(exe);
    cmd.arg("simulate").arg(model).arg("--out").arg(out);
    if let Some(d) = duration {
        cmd.arg("--duration").arg(d.to_string());
    }
    if crate::signals::flag().load(std::sync::atomic::Ordering::SeqCst) {
        bail!("not started: the sweep was asked to stop");
    }
    let o = crate::run::output_forwarding(&mut cmd).context("starting flexcut simulate")?;
    if !o.status.success() {
        bail!("{}", String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.starts_with("error")).collect::<Vec<_>>().join(" / "));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub fn sweep(model: PathBuf, params: Vec<String>, metrics: Vec<String>, duration: Option<f64>, out: PathBuf, shard: Option<String>, skip: f64, json: bool) -> Result<()> {
    // before any point runs: a skip at or beyond the record used to fall back to the whole record
    crate::post::check_skip(skip)?;
    if let Some(d) = duration {
        if skip >= d {
            bail!("--skip {skip}: each point records {d:.6} s (--duration); the skip must leave part of the record");
        }
    }
    crate::signals::install();
    let t0 = Instant::now();
    let params: Vec<Param> = params.iter().map(|p| Param::parse(p)).collect::<Result<_>>()?;
    if params.is_empty() {
        bail!("flexcut sweep needs at least one --param NAME.ATTR=V1,V2,...");
    }
    if metrics.is_empty() {
        bail!("flexcut sweep needs at least one --metric CHANNEL (a column of outputs.csv, e.g. 'cut.fx [N]')");
    }
    let spec = flexcut_model::Spec::read(&model)?;
    let points = grid(&params);
    let (k, n) = match &shard {
        Some(s) => parse_shard(s)?,
        None => (1, 1),
    };
    let mine: Vec<usize> = (0..points.len()).filter(|i| i % n == k - 1).collect();
    // every model text first: a bad parameter is reported before anything runs; the copies
    // live in the points' directories, so their file attributes are made absolute
    let texts: Vec<String> = mine
        .iter()
        .map(|&i| {
            let mut t = spec.clone();
            for (p, v) in params.iter().zip(&points[i]) {
                t.set(&p.element, &p.attr, v).map_err(|e| anyhow::anyhow!("--param {e}"))?;
            }
            t.absolute_paths()?;
            Ok(t.text().to_string())
        })
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let exe = std::env::current_exe()?;
    let stem = model.file_stem().unwrap_or_default().to_string_lossy().to_string();
    eprintln!("sweep: {} grid points, this process runs {} ({}/{n}), {} in parallel", points.len(), mine.len(), k, rayon::current_num_threads());
    let rows: Vec<(usize, Result<Vec<(f64, f64, f64, f64)>>, f64)> = mine
        .par_iter()
        .zip(&texts)
        .map(|(&i, t)| {
            let ts = Instant::now();
            let r = (|| -> Result<Vec<(f64, f64, f64, f64)>> {
                let run_dir = out.join(format!("point_{i:05}"));
                std::fs::create_dir_all(&run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
                let tmp = run_dir.join(format!(".{stem}.sweep-{}.urdf", std::process::id()));
                std::fs::write(&tmp, t).with_context(|| format!("writing {}", tmp.display()))?;
                let r = run_point(&exe, &tmp, duration, &run_dir);
                let _ = std::fs::remove_file(&tmp);
                r?;
                crate::post::check_complete(&run_dir.join("outputs.csv"), false)?;
                let csv = crate::post::Csv::read(&run_dir.join("outputs.csv"))?;
                let start = crate::post::skip_index(csv.time(), skip, &run_dir.join("outputs.csv"))?;
                metrics
                    .iter()
                    .map(|m| {
                        // abs(CHANNEL): the magnitude, e.g. a compressive load's peaks (study 000's
                        // peak loads are the top 5 % of the load, whatever its sign convention)
                        let (name, abs) = match m.strip_prefix("abs(").and_then(|r| r.strip_suffix(')')) {
                            Some(inner) => (inner, true),
                            None => (m.as_str(), false),
                        };
                        let c = csv.column(name).with_context(|| format!("--metric '{m}': no such column in outputs.csv"))?;
                        let c: Vec<f64> = c[start..].iter().map(|v| if abs { v.abs() } else { *v }).collect();
                        let s = flexcut_post::stats::summary(&c)?;
                        Ok((s.mean, s.rms, s.peak_mean_5, s.variation))
                    })
                    .collect()
            })();
            (i, r, ts.elapsed().as_secs_f64())
        })
        .collect();
    let mut table = String::from("point");
    for p in &params {
        table.push_str(&format!(",{}", p.label()));
    }
    for m in &metrics {
        for s in ["mean", "rms", "peak_mean_5", "variation"] {
            table.push_str(&format!(",{m} {s}"));
        }
    }
    table.push_str(",seconds,error\n");
    let mut failed = 0;
    for (i, r, secs) in &rows {
        table.push_str(&i.to_string());
        for v in &points[*i] {
            table.push_str(&format!(",{v}"));
        }
        match r {
            Ok(vals) => {
                for (a, b, c, d) in vals {
                    table.push_str(&format!(",{a:.9e},{b:.9e},{c:.9e},{d:.9e}"));
                }
                table.push_str(&format!(",{secs:.3},\n"));
            }
            Err(e) => {
                failed += 1;
                table.push_str(&",".repeat(4 * metrics.len()));
                table.push_str(&format!(",{secs:.3},\"{}\"\n", format!("{e:#}").replace('"', "'")));
            }
        }
    }
    let name = if shard.is_some() { format!("sweep_{k}_of_{n}.csv") } else { "sweep.csv".to_string() };
    flexcut_fe::write_atomic(&out.join(&name), table.as_bytes())?;
    // the same rows as JSON: {"points": [{"point", "params": {label: value}, "metrics": {metric:
    // {"mean", "rms", "peak_mean_5", "variation"}}, "seconds", "error"}]}
    let doc = serde_json::json!({"points": rows.iter().map(|(i, r, secs)| {
        let params: serde_json::Map<String, serde_json::Value> = params.iter().zip(&points[*i]).map(|(p, v)| (p.label(), v.parse::<f64>().map(serde_json::Value::from).unwrap_or_else(|_| serde_json::Value::from(v.clone())))).collect();
        let (mets, err) = match r {
            Ok(vals) => (metrics.iter().zip(vals).map(|(m, (a, b, c, d))| (m.clone(), serde_json::json!({"mean": a, "rms": b, "peak_mean_5": c, "variation": d}))).collect::<serde_json::Map<_, _>>(), serde_json::Value::Null),
            Err(e) => (serde_json::Map::new(), serde_json::Value::from(format!("{e:#}"))),
        };
        serde_json::json!({"point": i, "params": params, "metrics": mets, "seconds": secs, "error": err})
    }).collect::<Vec<_>>()});
    let json_name = name.replace(".csv", ".json");
    flexcut_fe::write_atomic(&out.join(&json_name), serde_json::to_string_pretty(&doc)?.as_bytes())?;
    if json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("{}", table.trim_end());
    }
    let msg = format!("wrote {} and {json_name} ({} points, {failed} failed) in {:.1} s", out.join(&name).display(), rows.len(), t0.elapsed().as_secs_f64());
    if json {
        eprintln!("{msg}")
    } else {
        println!("{msg}")
    }
    if failed > 0 {
        bail!("{failed} grid point(s) failed (see the error column)");
    }
    Ok(())
}

/// Joins shard tables (same header) into one, sorted by grid point.
pub fn merge(inputs: Vec<PathBuf>, out: PathBuf) -> Result<()> {
    let mut files: Vec<PathBuf> = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(&p)?.filter_map(|e| e.ok().map(|e| e.path())).filter(|f| f.file_name().map(|n| n.to_string_lossy().starts_with("sweep_") && n.to_string_lossy().ends_with(".csv")).unwrap_or(false)).collect();
            v.sort();
            files.extend(v);
        } else {
            files.push(p);
        }
    }
    if files.is_empty() {
        bail!("--merge: no sweep_K_of_N.csv files found");
    }
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let mut lines = text.lines();
        let h = lines.next().with_context(|| format!("{}: empty", f.display()))?.to_string();
        match &header {
            None => header = Some(h),
            Some(h0) if *h0 != h => bail!("{}: its header differs from {}'s: shards of different sweeps?", f.display(), files[0].display()),
            _ => {}
        }
        for (ln, l) in lines.enumerate() {
            let i: usize = l.split(',').next().unwrap_or("").parse().with_context(|| format!("{}: line {}: no grid point index", f.display(), ln + 2))?;
            if rows.iter().any(|(j, _)| *j == i) {
                bail!("{}: line {}: grid point {i} appears in two shards", f.display(), ln + 2);
            }
            rows.push((i, l.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    let mut text = header.unwrap();
    text.push('\n');
    for (_, l) in &rows {
        text.push_str(l);
        text.push('\n');
    }
    flexcut_fe::write_atomic(&out, text.as_bytes())?;
    println!("merged {} shard files, {} grid points, into {}", files.len(), rows.len(), out.display());
    Ok(())
}

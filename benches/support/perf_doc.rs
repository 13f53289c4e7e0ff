//! The benchmarks' figures in `docs/performance.md`: each benchmark owns one section between
//! `<!-- NAME:begin ... -->` and `<!-- NAME:end -->` and replaces it with the date and the
//! machine; nothing there is edited by hand.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The package root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// CPU model and the cores this process may use.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())).unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    format!("{cpu}, {cores} cores available")
}

/// Now, UTC, to the minute.
pub fn date() -> String {
    std::process::Command::new("date").arg("-u").arg("+%Y-%m-%d %H:%M UTC").output().ok().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string()).unwrap_or_default()
}

fn markers(name: &str) -> (String, String) {
    (format!("<!-- {name}:begin (written by `cargo bench --bench {name}`) -->"), format!("<!-- {name}:end -->"))
}

/// Replaces benchmark `name`'s section of docs/performance.md with `body` (a `## ` heading
/// and its text; the date and machine line is added), or appends it, through a temporary
/// file renamed into place.
pub fn write_section(name: &str, title: &str, body: &str) {
    write_section_in(&root().join("docs/performance.md"), name, title, body);
}

fn write_section_in(path: &Path, name: &str, title: &str, body: &str) {
    let (begin, end) = markers(name);
    let text = format!("{begin}\n## {title}\n\n{}, {}.\n\n{}\n{end}\n", date(), machine(), body.trim_end());
    let old = std::fs::read_to_string(path).unwrap_or_else(|_| "# Performance\n\nFigures written by the benchmarks in `benches/`, each with its date and machine.\n\n".into());
    let new = match (old.find(&begin), old.find(&end)) {
        (Some(a), Some(b)) if b > a => format!("{}{}{}", &old[..a], text, old[b + end.len()..].trim_start_matches('\n')),
        _ => format!("{}\n\n{text}", old.trim_end()),
    };
    let tmp = path.with_extension(format!("md.tmp{}", std::process::id()));
    std::fs::write(&tmp, new).expect("write docs/performance.md");
    std::fs::rename(&tmp, path).expect("rename docs/performance.md");
}

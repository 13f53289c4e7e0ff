//! Progress bars (indicatif, on stderr, hidden when stderr is not a terminal) and per-phase
//! timings.

use std::collections::BTreeMap;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar that also implements the library's `Progress` trait.
pub struct Bar {
    pb: ProgressBar,
}

impl Bar {
    pub fn new(len: u64, prefix: &str) -> Self {
        let pb = ProgressBar::new(len);
        pb.set_style(ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {msg} ({elapsed})").unwrap().progress_chars("=> "));
        pb.set_prefix(prefix.to_string());
        Self { pb }
    }
    pub fn set(&self, v: u64) {
        self.pb.set_position(v);
    }
    pub fn set_length(&self, len: u64) {
        self.pb.set_length(len);
    }
    pub fn finish(&self) {
        self.pb.finish_and_clear();
    }
}

impl flexcut_reduce::Progress for Bar {
    fn phase(&self, name: &str) {
        self.pb.set_message(name.to_string());
    }
    fn advance(&self, done: u64, total: u64) {
        self.pb.set_length(total);
        self.pb.set_position(done);
    }
}

/// Wall-clock time per phase, printed at the end of a command.
#[derive(Default)]
pub struct Phases {
    list: Vec<(String, f64)>,
}

impl Phases {
    pub fn add(&mut self, name: &str, since: Instant) {
        self.list.push((name.to_string(), since.elapsed().as_secs_f64()));
    }
    /// A phase measured elsewhere (a library's own timing) [s].
    pub fn seconds(&mut self, name: &str, seconds: f64) {
        self.list.push((name.to_string(), seconds));
    }
    pub fn extra(&mut self, name: &str, seconds: f64) {
        self.list.push((format!("  {name}"), seconds));
    }
    pub fn map(&self) -> BTreeMap<String, f64> {
        self.list.iter().map(|(k, v)| (k.trim().to_string(), *v)).collect()
    }
    pub fn print(&self) {
        let s: Vec<String> = self.list.iter().map(|(k, v)| format!("{}: {v:.3} s", k.trim())).collect();
        eprintln!("timings: {}", s.join(", "));
    }
}

//! Progress bars (indicatif, on stderr, hidden when stderr is not a terminal); the per-phase
//! timings are the library's `timings::Phases`.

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

pub use flexcut::timings::Phases;

//! A progress bar for long runs: indicatif on a terminal, nothing otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar over env steps that shows episodes and the last evaluation.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar of `total` steps, shown only when `enabled` and stderr is a terminal.
    pub fn new(total: u64, enabled: bool, label: &str) -> Self {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.set_prefix(label.to_string());
            bar
        });
        Self { bar }
    }

    /// Updates position and message.
    pub fn set(&self, step: u64, episodes: u64, last_eval: f64) {
        if let Some(bar) = &self.bar {
            bar.set_position(step);
            if step % 1000 < 64 {
                bar.set_message(format!("episodes {episodes}, last eval {last_eval:.1}"));
            }
        }
    }

    /// Removes the bar.
    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

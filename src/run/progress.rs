//! Progress bars for long runs: indicatif on a terminal, nothing otherwise;
//! during an evaluation the message shows its episode and step.
//! A run draws its own bar, or one line of a shared [`MultiProgress`] when
//! `hirl reproduce` runs several jobs at once.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Where a run's progress goes.
#[derive(Debug, Clone, Default)]
pub enum ProgressMode {
    /// No bar.
    #[default]
    Off,
    /// A bar of its own on stderr (only on a terminal).
    Bar,
    /// A line in a shared group.
    Group(MultiProgress),
}

/// A progress bar over env steps that shows episodes and the last evaluation.
pub struct Progress {
    bar: Option<ProgressBar>,
}

fn style() -> ProgressStyle {
    ProgressStyle::with_template(
        "{prefix:32} [{elapsed_precise}] {bar:30} {pos}/{len} ({per_sec}, eta {eta}) {msg}",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
}

impl Progress {
    /// A bar of `total` steps labelled `label`.
    pub fn new(total: u64, mode: &ProgressMode, label: &str) -> Self {
        let bar = match mode {
            ProgressMode::Off => None,
            ProgressMode::Bar => std::io::stderr()
                .is_terminal()
                .then(|| ProgressBar::new(total)),
            ProgressMode::Group(m) => Some(m.add(ProgressBar::new(total))),
        };
        if let Some(b) = &bar {
            b.set_style(style());
            b.set_prefix(label.to_string());
        }
        Self { bar }
    }

    /// Updates position and message.
    pub fn set(&self, step: u64, episodes: u64, last_eval: f64) {
        if let Some(bar) = &self.bar {
            bar.set_position(step);
            bar.set_message(format!("ep {episodes}, eval {last_eval:.1}"));
        }
    }

    /// Shows that an evaluation is running: its episode (0-based, of
    /// `episodes`) and the steps that episode has taken.
    pub fn evaluating(&self, episode: usize, episodes: usize, t: u64) {
        if let Some(bar) = &self.bar {
            bar.set_message(format!(
                "evaluating: episode {}/{episodes}, step {t}",
                episode + 1
            ));
        }
    }

    /// Removes the bar.
    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

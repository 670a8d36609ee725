//! Progress of long runs on stderr: an indicatif bar on a terminal, plain
//! lines elsewhere (a log file, nohup, a Slurm task); during an evaluation
//! the bar's message shows its episode and step. A run draws its own bar,
//! or one line of a shared [`MultiProgress`] when `hirl reproduce` runs
//! several jobs at once. Counts and rates print as integers with thousands
//! separators (`12,000/100,000`, `2,554/s`).
//!
//! A line is printed after an evaluation, at most one every
//! [`LINE_INTERVAL`] (`HIRL_PROGRESS_SECS` seconds, if set), and between
//! evaluations further apart than [`HEARTBEAT`], one every [`HEARTBEAT`].

use indicatif::{HumanCount, MultiProgress, ProgressBar, ProgressState, ProgressStyle};
use std::cell::Cell;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Where a run's progress goes.
#[derive(Debug, Clone, Default)]
pub enum ProgressMode {
    /// Nothing.
    #[default]
    Off,
    /// A bar of its own on stderr on a terminal, else [`ProgressMode::Lines`].
    Bar,
    /// Plain progress lines on stderr.
    Lines,
    /// A line in a shared group of bars.
    Group(MultiProgress),
}

/// The least time between two progress lines.
pub const LINE_INTERVAL: Duration = Duration::from_secs(30);

/// The longest time without a progress line while a run trains.
pub const HEARTBEAT: Duration = Duration::from_secs(300);

/// [`LINE_INTERVAL`], or `HIRL_PROGRESS_SECS` seconds.
fn line_interval() -> Duration {
    std::env::var("HIRL_PROGRESS_SECS")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map_or(LINE_INTERVAL, Duration::from_secs_f64)
}

/// Plain lines: `<label>: step 12,000/100,000 (12%), eval 23.4, 2,554 steps/s, 0:01:05`.
struct Lines {
    label: String,
    total: u64,
    interval: Duration,
    started: Instant,
    /// The first step seen (a resumed run starts past 0) and when.
    first: Cell<Option<(u64, Instant)>>,
    last_line: Cell<Option<Instant>>,
}

impl Lines {
    fn print(&self, step: u64, episodes: u64, last_eval: f64) {
        let now = Instant::now();
        let (first_step, since) = self.first.get().unwrap_or((step, now));
        let secs = now.duration_since(since).as_secs_f64();
        let rate = if secs > 0.0 && step > first_step {
            format!(
                ", {} steps/s",
                HumanCount(((step - first_step) as f64 / secs).round() as u64)
            )
        } else {
            String::new()
        };
        let elapsed = self.started.elapsed().as_secs();
        eprintln!(
            "{}: step {}/{} ({}%), {episodes} episodes, eval {last_eval:.1}{rate}, {}:{:02}:{:02}",
            self.label,
            HumanCount(step),
            HumanCount(self.total),
            step * 100 / self.total.max(1),
            elapsed / 3600,
            elapsed / 60 % 60,
            elapsed % 60
        );
        self.last_line.set(Some(now));
    }

    /// Whether `wait` has passed since the last line (or none was printed).
    fn due(&self, wait: Duration) -> bool {
        self.last_line.get().is_none_or(|t| t.elapsed() >= wait)
    }
}

enum Shown {
    Nothing,
    Bar(ProgressBar),
    Lines(Lines),
}

/// A run's progress over env steps: episodes and the last evaluation.
pub struct Progress {
    shown: Shown,
}

fn style() -> ProgressStyle {
    ProgressStyle::with_template(
        "{prefix:32} [{elapsed_precise}] {bar:30} {human_pos}/{human_len} ({rate}, eta {eta}) {msg}",
    )
    .map(|s| {
        s.with_key("rate", |state: &ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{}/s", HumanCount(state.per_sec().round() as u64));
        })
    })
    .unwrap_or_else(|_| ProgressStyle::default_bar())
}

impl Progress {
    /// Progress of `total` steps labelled `label`.
    pub fn new(total: u64, mode: &ProgressMode, label: &str) -> Self {
        let bar = |b: ProgressBar| {
            b.set_style(style());
            b.set_prefix(label.to_string());
            Shown::Bar(b)
        };
        let lines = || {
            Shown::Lines(Lines {
                label: label.to_string(),
                total,
                interval: line_interval(),
                started: Instant::now(),
                first: Cell::new(None),
                last_line: Cell::new(None),
            })
        };
        let shown = match mode {
            ProgressMode::Off => Shown::Nothing,
            ProgressMode::Bar if std::io::stderr().is_terminal() => bar(ProgressBar::new(total)),
            ProgressMode::Bar | ProgressMode::Lines => lines(),
            ProgressMode::Group(m) => bar(m.add(ProgressBar::new(total))),
        };
        Self { shown }
    }

    /// Updates position and message (a line when [`HEARTBEAT`] passed).
    pub fn set(&self, step: u64, episodes: u64, last_eval: f64) {
        match &self.shown {
            Shown::Nothing => {}
            Shown::Bar(bar) => {
                bar.set_position(step);
                bar.set_message(format!("ep {episodes}, eval {last_eval:.1}"));
            }
            Shown::Lines(lines) => {
                if lines.first.get().is_none() {
                    lines.first.set(Some((step, Instant::now())));
                }
                if lines.last_line.get().is_some() && lines.due(HEARTBEAT) {
                    lines.print(step, episodes, last_eval);
                }
            }
        }
    }

    /// An evaluation at `step` has ended with mean return `last_eval`.
    pub fn evaluated(&self, step: u64, episodes: u64, last_eval: f64) {
        match &self.shown {
            Shown::Lines(lines) if lines.due(lines.interval) => {
                lines.print(step, episodes, last_eval);
            }
            Shown::Lines(_) => {}
            _ => self.set(step, episodes, last_eval),
        }
    }

    /// Shows that an evaluation is running: its episode (0-based, of
    /// `episodes`) and the steps that episode has taken.
    pub fn evaluating(&self, episode: usize, episodes: usize, t: u64) {
        if let Shown::Bar(bar) = &self.shown {
            bar.set_message(format!(
                "evaluating: episode {}/{episodes}, step {t}",
                episode + 1
            ));
        }
    }

    /// Removes the bar.
    pub fn finish(self) {
        if let Shown::Bar(bar) = self.shown {
            bar.finish_and_clear();
        }
    }
}

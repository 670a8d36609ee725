//! TensorBoard event files of a run (`--tensorboard DIR`): the evaluation
//! rows of the CSV as scalar summaries, so `tensorboard --logdir DIR` shows
//! runs live, as SB3, CleanRL and XuanCe runs are watched.
//!
//! One folder per run, `DIR/<env>__<label>__<seed>` (named like the CSV;
//! `reproduce` passes `DIR/<experiment>` as `DIR`).
//! Every evaluation writes one event whose step is the env step and whose
//! wall time is the Unix time, holding one scalar per defined value:
//! [`tag`] maps a CSV column to its tag (`eval/return_mean`,
//! `eval/return_std`, `rollout/episodes`, `rollout/train_return`,
//! `time/sps`, `time/wall_s`, and `train/<metric>` for every training
//! metric by its CSV name). Undefined (NaN) values are left out.
//!
//! Each session (a fresh run, or a resumed one) opens a new event file
//! whose first events are the file version and a `SessionLog` START at the
//! first step it will log; TensorBoard then drops what an earlier session
//! of the folder logged from that step on (the rows a resume cut from the
//! CSV, or a previous run's), so the folder shows what the CSV holds.
//!
//! Format: TFRecord framing (`u64` length, masked CRC32C of the length,
//! data, masked CRC32C of the data; CRC32C from the `crc32c` crate) around
//! `Event` protobuf messages encoded by `prost`, the messages declared
//! below with prost's derive macros (field numbers as in TensorFlow's
//! `event.proto` and `summary.proto`). No maintained Rust crate writes this
//! format: `tensorboard-rs` (last release March 2022, on protobuf 2 and
//! image 0.23) is marked not active by its author.

use super::csv_log::{env_in_file_name, Row, FIXED_COLUMNS};
use prost::Message;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// `tensorflow.Event` (the fields hirl writes).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    /// Seconds since the Unix epoch.
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    /// Global step (env steps).
    #[prost(int64, tag = "2")]
    pub step: i64,
    #[prost(oneof = "What", tags = "3, 5, 7")]
    pub what: Option<What>,
}

/// The `what` oneof of [`Event`].
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum What {
    /// `brain.Event:2` in the first event of a file.
    #[prost(string, tag = "3")]
    FileVersion(String),
    #[prost(message, tag = "5")]
    Summary(Summary),
    #[prost(message, tag = "7")]
    SessionLog(SessionLog),
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with a `simple_value`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SummaryValue {
    #[prost(string, tag = "1")]
    pub tag: String,
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}

/// `tensorflow.SessionLog`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SessionLog {
    /// 1 = START.
    #[prost(int32, tag = "1")]
    pub status: i32,
}

/// `SessionLog.SessionStatus.START`.
const SESSION_START: i32 = 1;

/// `x` with TensorFlow's CRC mask (`rotate right 15, add 0xa282ead8`).
fn masked_crc(bytes: &[u8]) -> u32 {
    crc32c::crc32c(bytes)
        .rotate_right(15)
        .wrapping_add(0xa282_ead8)
}

/// One TFRecord: length, masked CRC of the length, data, masked CRC of the data.
pub fn record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
    out
}

/// The TensorBoard tag of a CSV column.
pub fn tag(column: &str) -> String {
    match column {
        "eval_return_mean" => "eval/return_mean".into(),
        "eval_return_std" => "eval/return_std".into(),
        "episodes" => "rollout/episodes".into(),
        "train_return" => "rollout/train_return".into(),
        "sps" => "time/sps".into(),
        "wall_s" => "time/wall_s".into(),
        name => format!("train/{name}"),
    }
}

/// `DIR/<env>__<label>__<seed>`: the run's folder under `dir`.
pub fn run_dir(dir: &Path, env: &str, label: &str, seed: u64) -> PathBuf {
    dir.join(format!("{}__{label}__{seed}", env_in_file_name(env)))
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "localhost".into())
}

/// One session's event file in a run folder.
pub struct TensorBoardLog {
    path: PathBuf,
    out: File,
    tags: Vec<String>,
}

impl TensorBoardLog {
    /// Creates the run folder `dir` if missing and a new event file in it
    /// (`events.out.tfevents.<unix time>.<host>.<pid>.<n>`), starting a
    /// session at `first_step` (0 for a fresh run; the first step after the
    /// checkpoint's last evaluation for a resumed one). `metric_names` are
    /// the CSV's metric columns after [`FIXED_COLUMNS`].
    pub fn create(dir: &Path, first_step: u64, metric_names: &[String]) -> std::io::Result<Self> {
        let io_err = |p: &Path, e: std::io::Error| {
            std::io::Error::new(e.kind(), format!("{}: {e}", p.display()))
        };
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        let wall = now();
        let base = format!(
            "events.out.tfevents.{:010}.{}.{}",
            wall as u64,
            host_name(),
            std::process::id()
        );
        // A new file each session, even within one second.
        let mut n = 0;
        let path = loop {
            let p = dir.join(format!("{base}.{n}"));
            if !p.exists() {
                break p;
            }
            n += 1;
        };
        let out = File::create(&path).map_err(|e| io_err(&path, e))?;
        let tags = FIXED_COLUMNS[5..]
            .iter()
            .map(|c| tag(c))
            .chain(metric_names.iter().map(|m| tag(m)))
            .collect();
        let mut log = Self { path, out, tags };
        let step = first_step as i64;
        log.write_event(&Event {
            wall_time: wall,
            step,
            what: Some(What::FileVersion("brain.Event:2".into())),
        })?;
        log.write_event(&Event {
            wall_time: wall,
            step,
            what: Some(What::SessionLog(SessionLog {
                status: SESSION_START,
            })),
        })?;
        Ok(log)
    }

    /// The event file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write_event(&mut self, event: &Event) -> std::io::Result<()> {
        self.out.write_all(&record(&event.encode_to_vec()))?;
        self.out.flush()
    }

    /// Writes one evaluation row: one scalar per defined value, at step
    /// `row.step`.
    pub fn write(&mut self, row: &Row) -> std::io::Result<()> {
        let values = [
            row.wall_s,
            row.eval_return_mean,
            row.eval_return_std,
            row.episodes as f64,
        ]
        .into_iter()
        .chain(row.metrics.iter().copied());
        let value = self
            .tags
            .iter()
            .zip(values)
            .filter(|(_, v)| !v.is_nan())
            .map(|(t, v)| SummaryValue {
                tag: t.clone(),
                simple_value: Some(v as f32),
            })
            .collect();
        self.write_event(&Event {
            wall_time: now(),
            step: row.step as i64,
            what: Some(What::Summary(Summary { value })),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_crc_of_known_bytes() {
        // CRC32C("123456789") = 0xE3069283 (the standard check value).
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        let expected = 0xe306_9283u32.rotate_right(15).wrapping_add(0xa282_ead8);
        assert_eq!(masked_crc(b"123456789"), expected);
    }

    #[test]
    fn record_frames_length_and_data() {
        let r = record(b"abc");
        assert_eq!(r.len(), 8 + 4 + 3 + 4);
        assert_eq!(&r[..8], &3u64.to_le_bytes());
        assert_eq!(&r[12..15], b"abc");
        assert_eq!(&r[15..], &masked_crc(b"abc").to_le_bytes());
    }

    #[test]
    fn tags_group_columns() {
        assert_eq!(tag("eval_return_mean"), "eval/return_mean");
        assert_eq!(tag("td_loss"), "train/td_loss");
        assert_eq!(tag("sps"), "time/sps");
    }
}

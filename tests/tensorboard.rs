//! `--tensorboard DIR`: a run's event files hold its CSV. The records are
//! checked in Rust (framing and CRCs, one summary per CSV row) and, with
//! the Python-envs venv, read back by TensorBoard's own event reader
//! (`tests/python/check_tensorboard.py`: every value of every CSV column at
//! its step, tags as `run::tensorboard::tag` names them); a resumed run and
//! a re-run into the same folder show exactly what the final CSV holds.
//!
//! The Python half skips (one line) when the venv or its `tensorboard`
//! package is missing, unless `HIRL_REQUIRE_SETUP=1`.

mod python;

mod common;
use hirl::report::load::parse_table;
use hirl::run::launch::{prepare, RunRequest};
use hirl::run::tensorboard::{run_dir, Event, What};
use hirl::run::{CheckpointOptions, RunError};
use prost::Message;
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    common::scratch::scratch_dir("hirl-tb", name)
}

fn request(csv: &Path, tb: &Path) -> RunRequest {
    let mut r = RunRequest::new("CartPole-v1", "dqn", 3000, 5);
    r.overrides = vec![
        ("learning_starts".into(), toml::Value::Integer(500)),
        (
            "net_arch".into(),
            toml::Value::Array(vec![toml::Value::Integer(32)]),
        ),
        ("batch_size".into(), toml::Value::Integer(32)),
    ];
    r.eval_every = 500;
    r.eval_episodes = 2;
    r.out = Some(csv.to_path_buf());
    r.tensorboard = Some(tb.to_path_buf());
    r
}

/// Every event of every file in `run`, in file-name order; each record's
/// length and data CRCs are checked.
fn events(run: &Path) -> Vec<Vec<Event>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(run)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            assert!(name.starts_with("events.out.tfevents."), "{name}");
            let bytes = std::fs::read(f).unwrap();
            let mut out = Vec::new();
            let mut at = 0;
            while at < bytes.len() {
                let len_bytes = &bytes[at..at + 8];
                let len = u64::from_le_bytes(len_bytes.try_into().unwrap()) as usize;
                let crc = |b: &[u8]| crc32c::crc32c(b).rotate_right(15).wrapping_add(0xa282_ead8);
                let stored = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
                assert_eq!(stored(at + 8), crc(len_bytes), "{name}: length CRC");
                let data = &bytes[at + 12..at + 12 + len];
                assert_eq!(stored(at + 12 + len), crc(data), "{name}: data CRC");
                out.push(Event::decode(data).unwrap());
                at += 16 + len;
            }
            out
        })
        .collect()
}

fn csv_steps(csv: &Path) -> Vec<i64> {
    let text = std::fs::read_to_string(csv).unwrap();
    let t = parse_table(csv, &text).unwrap();
    t.rows.iter().map(|(_, r)| r[4].parse().unwrap()).collect()
}

fn summary_steps(events: &[Event]) -> Vec<i64> {
    events
        .iter()
        .filter(|e| matches!(e.what, Some(What::Summary(_))))
        .map(|e| e.step)
        .collect()
}

fn check_with_tensorboard(test: &str, csv: &Path, run: &Path) {
    if python::need_modules(test, &["tensorboard"]) {
        let out = python::run_checker("check_tensorboard.py", &[csv, run]);
        eprint!("{out}");
    }
}

#[test]
fn event_files_hold_the_csv() {
    let d = dir("fresh");
    let (csv, tb) = (d.join("run.csv"), d.join("tb"));
    prepare(request(&csv, &tb)).unwrap().train().unwrap();
    let run = run_dir(&tb, "CartPole-v1", "dqn", 5);
    assert_eq!(run, tb.join("CartPole-v1__dqn__5"));
    let files = events(&run);
    assert_eq!(files.len(), 1);
    let first = &files[0];
    assert_eq!(
        first[0].what,
        Some(What::FileVersion("brain.Event:2".into()))
    );
    assert!(matches!(first[1].what, Some(What::SessionLog(ref s)) if s.status == 1));
    assert_eq!(summary_steps(first), csv_steps(&csv));
    let Some(What::Summary(last)) = &first.last().unwrap().what else {
        panic!("last event is not a summary")
    };
    let tags: Vec<&str> = last.value.iter().map(|v| v.tag.as_str()).collect();
    for t in [
        "eval/return_mean",
        "train/loss",
        "train/epsilon",
        "time/sps",
    ] {
        assert!(tags.contains(&t), "{t} missing from {tags:?}");
    }
    check_with_tensorboard("event_files_hold_the_csv", &csv, &run);
    // A re-run into the same folder: its session start hides the first run.
    std::fs::remove_file(&csv).unwrap();
    prepare(request(&csv, &tb)).unwrap().train().unwrap();
    assert_eq!(events(&run).len(), 2);
    check_with_tensorboard("event_files_hold_the_csv (re-run)", &csv, &run);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn resumed_run_shows_what_its_csv_holds() {
    let d = dir("resume");
    let (csv, tb) = (d.join("run.csv"), d.join("tb"));
    let ckpt = hirl::run::setup::checkpoint_path(&csv);
    let run_part = |stop_at| {
        let mut r = request(&csv, &tb);
        r.checkpoint = CheckpointOptions {
            every: 500,
            resume: true,
            stop_at,
            ..CheckpointOptions::default()
        };
        match prepare(r).unwrap().train() {
            Ok(_) | Err(RunError::Paused { .. }) => {}
            Err(e) => panic!("{e}"),
        }
    };
    // The run in three processes, A, B and C. A pauses at 1200 (evaluations
    // 0, 500, 1000). B goes on to 2200 (1500, 2000), then "dies": its
    // checkpoint is replaced by A's, as if it had been killed before saving
    // one. C resumes from 1200 to the end; TensorBoard must drop B's rows.
    run_part(Some(1200));
    let saved = d.join("at-1200.ckpt");
    std::fs::copy(&ckpt, &saved).unwrap();
    run_part(Some(2200));
    std::fs::copy(&saved, &ckpt).unwrap();
    run_part(None);
    let run = run_dir(&tb, "CartPole-v1", "dqn", 5);
    let files = events(&run);
    assert_eq!(files.len(), 3, "one event file per process");
    let start = |f: &[Event]| {
        f.iter()
            .find(|e| matches!(e.what, Some(What::SessionLog(_))))
            .unwrap()
            .step
    };
    assert_eq!(start(&files[0]), 0);
    assert_eq!(
        start(&files[1]),
        1001,
        "after the checkpoint's last evaluation"
    );
    assert_eq!(start(&files[2]), 1001);
    assert_eq!(summary_steps(&files[1]), [1500, 2000]);
    let mut steps = summary_steps(&files[0]);
    steps.extend(summary_steps(&files[2]));
    assert_eq!(steps, csv_steps(&csv));
    check_with_tensorboard("resumed_run_shows_what_its_csv_holds", &csv, &run);
    std::fs::remove_dir_all(d).unwrap();
}

//! Results CSVs through the `csv` crate: labels and metric names with a
//! comma, a quote or a line break round-trip through the writer
//! (`run::csv_log`) and the reader (`report::load`), also across a resume
//! cut; and every committed `results/**/*.csv`, rewritten row by row by the
//! writer, comes out byte for byte the same (quoting only when necessary,
//! floats formatted as before).

mod common;
use hirl::report::load::{parse_file_name, parse_run, parse_table};
use hirl::run::csv_log::{partial_path, CsvLog, Row, RunId, FIXED_COLUMNS};
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    common::scratch::scratch_dir("hirl-csv-rt", name)
}

const LABEL: &str = "hi-dqn,\"k=2\"";

fn awkward_id() -> RunId {
    RunId {
        experiment: "ablation, \"quoted\"\nsecond line".into(),
        env: "CartPole-v1".into(),
        algo: LABEL.into(),
        seed: 7,
    }
}

fn awkward_metrics() -> Vec<String> {
    vec![
        "loss,td".into(),
        "q \"mean\"".into(),
        "multi\nline".into(),
        "plain".into(),
    ]
}

fn row(step: u64) -> Row {
    Row {
        step,
        wall_s: step as f64 / 1000.0,
        eval_return_mean: step as f64 * 0.5 + 0.25,
        eval_return_std: 0.125,
        episodes: step / 10,
        metrics: vec![1.5, f64::NAN, -2.0e-7, step as f64],
    }
}

/// The header and rows of `path` as text, checked against what was written.
fn check_file(path: &Path, id: &RunId, steps: &[u64]) {
    let text = std::fs::read_to_string(path).unwrap();
    let table = parse_table(path, &text).unwrap();
    let mut header: Vec<String> = FIXED_COLUMNS.iter().map(|c| c.to_string()).collect();
    header.extend(awkward_metrics());
    assert_eq!(table.header, header);
    let got: Vec<u64> = table
        .rows
        .iter()
        .map(|(_, r)| r[4].parse().unwrap())
        .collect();
    assert_eq!(got, steps);
    for (_, r) in &table.rows {
        assert_eq!(r[0], id.experiment);
        assert_eq!(r[2], id.algo);
        assert_eq!(r[10], "", "NaN is an empty field");
        assert_eq!(r[11], "-0.0000002");
    }
    // The report loader reads the same file (file name = env__label__seed).
    let run = parse_run("e", path, &text).unwrap();
    assert_eq!(run.algo, LABEL);
    let steps_read: Vec<u64> = run.points.iter().map(|p| p.step).collect();
    assert_eq!(steps_read, steps);
    assert_eq!(
        run.points[0].eval_return_mean,
        row(steps[0]).eval_return_mean
    );
}

#[test]
fn awkward_labels_round_trip() {
    let d = dir("awkward");
    let path = d.join(format!("CartPole-v1__{LABEL}__7.csv"));
    assert_eq!(
        parse_file_name(&path).unwrap(),
        ("CartPole-v1".into(), LABEL.into(), 7)
    );
    let mut log = CsvLog::create(&path, awkward_id(), awkward_metrics()).unwrap();
    for s in [0, 100, 200] {
        log.write(&row(s)).unwrap();
    }
    log.finish().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.starts_with("experiment,env,algo,seed,step,"),
        "plain names are not quoted: {text}"
    );
    assert!(text.contains("\"loss,td\",\"q \"\"mean\"\"\",\"multi\nline\",plain\n"));
    check_file(&path, &awkward_id(), &[0, 100, 200]);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn awkward_labels_survive_a_resume_cut() {
    let d = dir("resume");
    let path = d.join(format!("CartPole-v1__{LABEL}__7.csv"));
    let mut log = CsvLog::create(&path, awkward_id(), awkward_metrics()).unwrap();
    log.write(&row(0)).unwrap();
    log.write(&row(100)).unwrap();
    let at = log.digest().unwrap();
    log.write(&row(200)).unwrap();
    drop(log);
    // Resumed from the checkpoint at 100: the row at 200 is cut and rewritten.
    let mut log = CsvLog::resume(&path, awkward_id(), awkward_metrics(), at).unwrap();
    log.write(&row(200)).unwrap();
    log.write(&row(300)).unwrap();
    log.finish().unwrap();
    assert!(!partial_path(&path).exists());
    check_file(&path, &awkward_id(), &[0, 100, 200, 300]);
    std::fs::remove_dir_all(d).unwrap();
}

fn csvs(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            csvs(&p, out);
        } else if p.extension().is_some_and(|x| x == "csv") {
            out.push(p);
        }
    }
}

fn num(field: &str) -> f64 {
    if field.is_empty() {
        f64::NAN
    } else {
        field.parse().unwrap()
    }
}

#[test]
fn committed_results_are_rewritten_byte_for_byte() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let mut files = Vec::new();
    csvs(&root, &mut files);
    assert!(
        !files.is_empty(),
        "no committed CSVs under {}",
        root.display()
    );
    let d = dir("committed");
    for (i, file) in files.iter().enumerate() {
        let text = std::fs::read_to_string(file).unwrap();
        let table = parse_table(file, &text).unwrap();
        let n = FIXED_COLUMNS.len();
        assert_eq!(table.header[..n], FIXED_COLUMNS, "{}", file.display());
        let first = &table.rows.first().expect("rows").1;
        let id = RunId {
            experiment: first[0].clone(),
            env: first[1].clone(),
            algo: first[2].clone(),
            seed: first[3].parse().unwrap(),
        };
        let out = d.join(format!("{i}.csv"));
        let mut log = CsvLog::create(&out, id, table.header[n..].to_vec()).unwrap();
        for (_, r) in &table.rows {
            log.write(&Row {
                step: r[4].parse().unwrap(),
                wall_s: num(&r[5]),
                eval_return_mean: num(&r[6]),
                eval_return_std: num(&r[7]),
                episodes: r[8].parse().unwrap(),
                metrics: r[n..].iter().map(|f| num(f)).collect(),
            })
            .unwrap();
        }
        log.finish().unwrap();
        let rewritten = std::fs::read_to_string(&out).unwrap();
        assert!(
            rewritten == text,
            "{} changes when rewritten by the csv writer",
            file.display()
        );
    }
    eprintln!("{} committed CSVs rewritten byte for byte", files.len());
    std::fs::remove_dir_all(d).unwrap();
}

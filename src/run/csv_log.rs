//! Evaluation rows as CSV (docs/evaluation.md): one row per evaluation, columns
//! `experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes`
//! first, then the training metrics by name.
//!
//! Rows go to `<out>.partial` as they are produced (flushed each row) and the
//! file is renamed to `<out>` when the run completes, so a complete CSV is
//! never half-written. The log keeps the CRC-32C of what it has written
//! ([`CsvLog::digest`], part of a checkpoint), so a resumed `.partial` whose
//! first bytes are not the ones the checkpoint saw is refused.
//!
//! Records go through the `csv` crate ([`csv_writer`]): a field is quoted
//! only when it holds a comma, a quote or a line break (so a label or metric
//! name with one round-trips through [`crate::report::load`]), lines end in
//! `\n`, and floats are formatted by this module (shortest round-trip form,
//! NaN as an empty field, `wall_s` with three decimals).

use std::fs::File;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

/// An env id as it appears in run file names (`<env>__<label>__<seed>`):
/// `/` becomes `_` (`ALE/Amidar-v5` -> `ALE_Amidar-v5`).
#[must_use]
pub fn env_in_file_name(env: &str) -> String {
    env.replace('/', "_")
}

/// The fixed leading columns.
pub const FIXED_COLUMNS: [&str; 9] = [
    "experiment",
    "env",
    "algo",
    "seed",
    "step",
    "wall_s",
    "eval_return_mean",
    "eval_return_std",
    "episodes",
];

/// Columns whose values depend on the machine's speed, not on the seed.
pub const TIMING_COLUMNS: [&str; 2] = ["wall_s", "sps"];

/// Identifies a run in every row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunId {
    pub experiment: String,
    pub env: String,
    pub algo: String,
    pub seed: u64,
}

/// One evaluation row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub step: u64,
    pub wall_s: f64,
    pub eval_return_mean: f64,
    pub eval_return_std: f64,
    /// Training episodes finished so far.
    pub episodes: u64,
    /// Metric values in the order of the logger's metric names (NaN when not yet defined).
    pub metrics: Vec<f64>,
}

/// Incremental CSV writer.
pub struct CsvLog {
    id: RunId,
    metric_names: Vec<String>,
    partial: PathBuf,
    path: PathBuf,
    out: csv::Writer<Digested>,
}

/// The length and CRC-32C of the bytes a [`CsvLog`] has written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Digest {
    pub len: u64,
    pub crc32c: u32,
}

/// A file that keeps the [`Digest`] of everything written to it.
struct Digested {
    file: File,
    digest: Digest,
}

impl Write for Digested {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.digest.crc32c = crc32c::crc32c_append(self.digest.crc32c, &buf[..n]);
        self.digest.len += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// The CSV dialect of every results file: comma-separated, `\n`-terminated,
/// fields quoted only when necessary. Readers of these files use the same
/// crate ([`crate::report::load`]).
pub fn csv_writer<W: Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .quote_style(csv::QuoteStyle::Necessary)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w)
}

/// A `csv` error as an I/O error naming `path`.
fn csv_err(path: &Path, e: csv::Error) -> std::io::Error {
    let kind = match e.kind() {
        csv::ErrorKind::Io(io) => io.kind(),
        _ => std::io::ErrorKind::InvalidData,
    };
    std::io::Error::new(kind, format!("{}: {e}", path.display()))
}

fn io_err(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

impl CsvLog {
    /// Creates `<path>.partial` (and missing parent folders) and writes the header.
    pub fn create(path: &Path, id: RunId, metric_names: Vec<String>) -> std::io::Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        }
        let partial = partial_path(path);
        let file = File::create(&partial).map_err(|e| io_err(&partial, e))?;
        let mut log = Self {
            id,
            metric_names,
            partial,
            path: path.to_path_buf(),
            out: csv_writer(Digested {
                file,
                digest: Digest::default(),
            }),
        };
        let header: Vec<&str> = FIXED_COLUMNS
            .iter()
            .copied()
            .chain(log.metric_names.iter().map(String::as_str))
            .collect();
        log.out
            .write_record(&header)
            .map_err(|e| csv_err(&log.partial, e))?;
        log.out.flush()?;
        Ok(log)
    }

    /// Reopens `<path>.partial` of an interrupted run, checks that its
    /// first `at.len` bytes are the ones the checkpoint saw (`at`, from
    /// [`CsvLog::digest`]) and cuts it there, dropping any rows written
    /// after it; new rows are appended.
    pub fn resume(
        path: &Path,
        id: RunId,
        metric_names: Vec<String>,
        at: Digest,
    ) -> std::io::Result<Self> {
        let partial = partial_path(path);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&partial)
            .map_err(|e| io_err(&partial, e))?;
        let found = file.metadata()?.len();
        let refuse = |kind, what: String| {
            Err(io_err(
                &partial,
                std::io::Error::new(
                    kind,
                    format!("{what}: the file is not the one its checkpoint was written with"),
                ),
            ))
        };
        if found < at.len {
            return refuse(
                std::io::ErrorKind::UnexpectedEof,
                format!("{found} bytes, the checkpoint expects at least {}", at.len),
            );
        }
        let mut kept = vec![0u8; at.len as usize];
        std::io::Read::read_exact(&mut file, &mut kept).map_err(|e| io_err(&partial, e))?;
        let crc = crc32c::crc32c(&kept);
        if crc != at.crc32c {
            return refuse(
                std::io::ErrorKind::InvalidData,
                format!(
                    "its first {} bytes have CRC-32C {crc:08x}, the checkpoint recorded {:08x}",
                    at.len, at.crc32c
                ),
            );
        }
        file.set_len(at.len)?;
        file.seek(std::io::SeekFrom::End(0))?;
        Ok(Self {
            id,
            metric_names,
            partial,
            path: path.to_path_buf(),
            out: csv_writer(Digested { file, digest: at }),
        })
    }

    /// The length and CRC-32C of everything written so far (each row is
    /// flushed as it is written).
    pub fn digest(&mut self) -> std::io::Result<Digest> {
        self.out.flush()?;
        Ok(self.out.get_ref().digest)
    }

    /// Appends one row and flushes it.
    pub fn write(&mut self, row: &Row) -> std::io::Result<()> {
        let mut fields = vec![
            self.id.experiment.clone(),
            self.id.env.clone(),
            self.id.algo.clone(),
            self.id.seed.to_string(),
            row.step.to_string(),
            format!("{:.3}", row.wall_s),
            fmt_f64(row.eval_return_mean),
            fmt_f64(row.eval_return_std),
            row.episodes.to_string(),
        ];
        fields.extend(row.metrics.iter().map(|&m| fmt_f64(m)));
        self.out
            .write_record(&fields)
            .map_err(|e| csv_err(&self.partial, e))?;
        self.out.flush()
    }

    /// Renames the partial file to its final name.
    pub fn finish(mut self) -> std::io::Result<PathBuf> {
        self.out.flush()?;
        drop(self.out);
        std::fs::rename(&self.partial, &self.path).map_err(|e| io_err(&self.path, e))?;
        Ok(self.path)
    }
}

/// `<path>.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_header_rows_and_renames() {
        let dir = std::env::temp_dir().join(format!("hirl-csv-{}", std::process::id()));
        let path = dir.join("run.csv");
        let id = RunId {
            experiment: "e".into(),
            env: "CartPole-v1".into(),
            algo: "dqn".into(),
            seed: 1,
        };
        let mut log = CsvLog::create(&path, id, vec!["loss".into()]).unwrap();
        assert!(partial_path(&path).exists() && !path.exists());
        log.write(&Row {
            step: 10,
            wall_s: 0.5,
            eval_return_mean: 9.5,
            eval_return_std: 0.5,
            episodes: 3,
            metrics: vec![f64::NAN],
        })
        .unwrap();
        log.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes,loss\n\
             e,CartPole-v1,dqn,1,10,0.500,9.5,0.5,3,\n"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn resume_cuts_rows_after_the_checkpoint() {
        let dir = std::env::temp_dir().join(format!("hirl-csv-resume-{}", std::process::id()));
        let path = dir.join("run.csv");
        let id = RunId {
            experiment: "e".into(),
            env: "CartPole-v1".into(),
            algo: "dqn".into(),
            seed: 1,
        };
        let row = |step| Row {
            step,
            wall_s: 0.0,
            eval_return_mean: 1.0,
            eval_return_std: 0.0,
            episodes: 0,
            metrics: vec![],
        };
        let mut log = CsvLog::create(&path, id.clone(), vec![]).unwrap();
        log.write(&row(1)).unwrap();
        let at = log.digest().unwrap();
        log.write(&row(2)).unwrap();
        drop(log);
        // A changed byte before the checkpoint's length is refused.
        let partial = partial_path(&path);
        let good = std::fs::read(&partial).unwrap();
        let mut bad = good.clone();
        bad[at.len as usize - 3] ^= 1;
        std::fs::write(&partial, &bad).unwrap();
        let e = CsvLog::resume(&path, id.clone(), vec![], at).err().unwrap();
        assert!(e.to_string().contains(".partial"), "{e}");
        std::fs::write(&partial, &good).unwrap();
        let mut log = CsvLog::resume(&path, id.clone(), vec![], at).unwrap();
        log.write(&row(3)).unwrap();
        log.finish().unwrap();
        let mut reader = csv::Reader::from_path(&path).unwrap();
        let steps: Vec<String> = reader
            .records()
            .map(|r| r.unwrap()[4].to_string())
            .collect();
        assert_eq!(steps, ["1", "3"]);
        assert!(
            CsvLog::resume(&path, id, vec![], at).is_err(),
            "no partial file left"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}

//! The results manifest, `<out>/<experiment>/manifest.toml`: which `hirl`
//! build (git commit, embedded by `build.rs`) and which spec (the hash of
//! its `spec.toml`, quick or full budgets) wrote the CSVs beside it.
//!
//! `hirl reproduce` (and `hirl slurm`) claim a results folder before any run
//! writes there: a folder without a manifest gets ours; a folder whose
//! manifest names another build or spec is refused with
//! [`ManifestError::Mismatch`], unless mixing is allowed, in which case the
//! manifest takes our identity and lists the earlier ones under
//! `mixed_with`, so the mix stays visible.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The git commit this `hirl` was built from (`<sha>-dirty` when its
/// sources differed from the commit, `unknown` outside git).
pub const COMMIT: &str = env!("HIRL_GIT_COMMIT");

/// The manifest's file name inside a results folder.
pub const FILE: &str = "manifest.toml";

/// Errors of reading, writing or matching a manifest.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    #[error(
        "{}: these results were written by hirl commit {} from spec {} ({} budgets); this is commit {} with spec {} ({} budgets). Write into another --out, or pass --allow-mixed to add to them anyway (recorded in the manifest)",
        path.display(), found.commit, found.spec_hash, found.budgets, ours.commit, ours.spec_hash, ours.budgets
    )]
    Mismatch {
        path: PathBuf,
        found: Box<Manifest>,
        ours: Box<Manifest>,
    },
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
}

/// What wrote a results folder.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub experiment: String,
    /// [`COMMIT`] of the writing build.
    pub commit: String,
    /// [`spec_hash`] of the spec's text.
    pub spec_hash: String,
    /// `quick` or `full`.
    pub budgets: String,
    /// Identities (`commit spec_hash budgets`) of results written here
    /// before `--allow-mixed` changed it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mixed_with: Vec<String>,
    /// The experiment whose spec the runs come from, when they were copied
    /// here from its results (a quick or partial run kept apart, so that
    /// the full-budget folder cannot mistake it for complete runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

/// FNV-1a (64 bit) of the spec's bytes, as `fnv1a64:<16 hex digits>`:
/// stable across platforms and Rust versions.
pub fn spec_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

impl Manifest {
    /// This build's identity for `experiment` with spec text `spec`.
    pub fn ours(experiment: &str, spec: &str, quick: bool) -> Self {
        Self {
            experiment: experiment.to_string(),
            commit: COMMIT.to_string(),
            spec_hash: spec_hash(spec),
            budgets: if quick { "quick" } else { "full" }.to_string(),
            mixed_with: Vec::new(),
            source: None,
        }
    }

    fn identity(&self) -> String {
        format!("{} {} {}", self.commit, self.spec_hash, self.budgets)
    }

    fn same_as(&self, other: &Manifest) -> bool {
        self.identity() == other.identity() && self.experiment == other.experiment
    }

    /// Reads the manifest of results folder `dir`, if it has one.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, ManifestError> {
        let path = dir.join(FILE);
        let err = |message: String| ManifestError::File {
            path: path.clone(),
            message,
        };
        match std::fs::read_to_string(&path) {
            Ok(text) => toml::from_str(&text)
                .map(Some)
                .map_err(|e| err(e.to_string())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(err(e.to_string())),
        }
    }

    /// Claims results folder `dir` (created if missing) for this identity:
    /// see the module doc. Safe when many processes (array tasks) claim
    /// the same folder at once: the first manifest is created atomically.
    pub fn claim(&self, dir: &Path, allow_mixed: bool) -> Result<(), ManifestError> {
        let path = dir.join(FILE);
        let io = |e: std::io::Error| ManifestError::File {
            path: path.clone(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        loop {
            match Self::read(dir)? {
                Some(found) if found.same_as(self) => return Ok(()),
                Some(found) if allow_mixed => {
                    let mut mixed = found.mixed_with.clone();
                    mixed.push(found.identity());
                    let merged = Manifest {
                        mixed_with: mixed,
                        ..self.clone()
                    };
                    eprintln!(
                        "warning: {}: adding results of {} to results of {} (--allow-mixed)",
                        path.display(),
                        self.identity(),
                        found.identity()
                    );
                    let tmp = merged.write_tmp(dir)?;
                    return std::fs::rename(&tmp, &path).map_err(io);
                }
                Some(found) => {
                    return Err(ManifestError::Mismatch {
                        path,
                        found: Box::new(found),
                        ours: Box::new(self.clone()),
                    })
                }
                None => {
                    // Written aside, then linked into place: fails if
                    // another process got there first (then compare).
                    let tmp = self.write_tmp(dir)?;
                    let linked = std::fs::hard_link(&tmp, &path);
                    let _ = std::fs::remove_file(&tmp);
                    match linked {
                        Ok(()) => return Ok(()),
                        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                        Err(e) => return Err(io(e)),
                    }
                }
            }
        }
    }

    /// Writes this manifest to a file private to this process in `dir`.
    fn write_tmp(&self, dir: &Path) -> Result<PathBuf, ManifestError> {
        let tmp = dir.join(format!("{FILE}.{}.tmp", std::process::id()));
        std::fs::write(&tmp, self.to_text()).map_err(|e| ManifestError::File {
            path: tmp.clone(),
            message: e.to_string(),
        })?;
        Ok(tmp)
    }

    fn to_text(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!("# Written by hirl: the build and spec these results come from.\n{body}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_hash_is_fnv1a() {
        // FNV-1a 64 of the empty string and of "a" (published test vectors).
        assert_eq!(spec_hash(""), "fnv1a64:cbf29ce484222325");
        assert_eq!(spec_hash("a"), "fnv1a64:af63dc4c8601ec8c");
    }

    #[test]
    fn claim_refuses_another_identity_unless_mixing() {
        let dir = std::env::temp_dir().join(format!("hirl-manifest-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let ours = Manifest::ours("e", "spec", true);
        ours.claim(&dir, false).unwrap();
        ours.claim(&dir, false).unwrap();
        let other = Manifest::ours("e", "spec changed", true);
        let e = other.claim(&dir, false).unwrap_err();
        assert!(e.to_string().contains("--allow-mixed"), "{e}");
        assert!(matches!(e, ManifestError::Mismatch { .. }));
        other.claim(&dir, true).unwrap();
        let now = Manifest::read(&dir).unwrap().unwrap();
        assert_eq!(now.spec_hash, spec_hash("spec changed"));
        assert_eq!(now.mixed_with, vec![ours.identity()]);
        other.claim(&dir, false).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The experiment argument of `hirl reproduce` and `hirl slurm`: a name
//! under `--experiments` (`table1-discrete`), or a path to an experiment's
//! `spec.toml` or to the folder holding it (`path/to/my-exp/spec.toml`,
//! `path/to/my-exp`). The folder's name is the experiment's name: its
//! results go to `<out>/<name>/`.

use hirl::config::ConfigError;
use std::path::{Path, PathBuf};

/// The specs folder and the experiment name that `arg` stands for.
pub fn resolve(arg: &str, experiments: &Path) -> Result<(PathBuf, String), ConfigError> {
    // A name is one plain path component: `experiments.join` of an
    // absolute path (or of `a/b`) would be that path, not a name.
    let mut parts = Path::new(arg).components();
    let is_name = matches!(
        (parts.next(), parts.next()),
        (Some(std::path::Component::Normal(_)), None)
    );
    if is_name && experiments.join(arg).join("spec.toml").is_file() {
        return Ok((experiments.to_path_buf(), arg.to_string()));
    }
    let path = Path::new(arg);
    let folder = if path.is_dir() && path.join("spec.toml").is_file() {
        path.to_path_buf()
    } else if path.is_file() && path.file_name().is_some_and(|f| f == "spec.toml") {
        path.parent().unwrap_or(Path::new("")).to_path_buf()
    } else if path.is_file() {
        return Err(ConfigError::BadArgument {
            flag: "experiment",
            value: arg.to_string(),
            expected: "an experiment name, or a spec file named spec.toml in a folder named \
                       for the experiment (its results go to <out>/<folder name>/)",
        });
    } else if arg.contains('/') || arg.ends_with(".toml") {
        return Err(ConfigError::File {
            path: arg.to_string(),
            message: "no such spec.toml, nor a folder holding one".into(),
        });
    } else {
        // A name: the spec loader says it is unknown, with the known ones.
        return Ok((experiments.to_path_buf(), arg.to_string()));
    };
    // `.`, `..` or the current folder have no name of their own.
    let folder = match folder.file_name() {
        Some(_) => folder,
        None => std::fs::canonicalize(if folder.as_os_str().is_empty() {
            Path::new(".")
        } else {
            &folder
        })
        .map_err(|e| ConfigError::File {
            path: folder.display().to_string(),
            message: e.to_string(),
        })?,
    };
    let name = folder
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| ConfigError::File {
            path: folder.display().to_string(),
            message: "an experiment folder needs a UTF-8 name".into(),
        })?
        .to_string();
    let dir = match folder.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((dir, name))
}

//! A fresh, empty scratch folder per test: `<temp>/<prefix>-<pid>-<name>`,
//! removed first if an earlier run left it.

use std::path::PathBuf;

pub fn scratch_dir(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

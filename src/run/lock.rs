//! One writer per run: an exclusive `flock(2)` on `<output>.lock` (the
//! run's CSV, or its checkpoint when it has no CSV), taken before the run
//! reads or writes anything and held until it ends. The OS releases the lock
//! when the process dies, however it dies, so a killed run never leaves a
//! lock that blocks the next one.
//!
//! The lock file holds the holder's pid (for the message of a second
//! process) and is removed, while still locked, when the run ends. A process
//! that locked a file since removed (it opened the path before the removal)
//! sees that the path no longer names its file and tries again, so two
//! processes never both hold a run.

use std::fs::File;
use std::io::{Read, Write};
use std::os::unix::fs::MetadataExt;
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};

/// The held lock of one run (released on drop).
#[derive(Debug)]
pub struct RunLock {
    file: File,
    path: PathBuf,
}

/// `<output>.lock`.
#[must_use]
pub fn lock_path(output: &Path) -> PathBuf {
    let mut s = output.as_os_str().to_owned();
    s.push(".lock");
    PathBuf::from(s)
}

fn named(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("lock file {}: {e}", path.display()))
}

impl RunLock {
    /// Takes the lock of the run writing `output` if no other process
    /// holds it (`None`: another one does; see [`RunLock::holder`]).
    pub fn try_acquire(output: &Path) -> std::io::Result<Option<RunLock>> {
        let path = lock_path(output);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| named(dir, e))?;
        }
        loop {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| named(&path, e))?;
            // SAFETY: flock(2) on a descriptor this function owns.
            if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
                let e = std::io::Error::last_os_error();
                return match e.raw_os_error() {
                    Some(libc::EWOULDBLOCK) => Ok(None),
                    _ => Err(named(&path, e)),
                };
            }
            let ours = file.metadata().map_err(|e| named(&path, e))?;
            let same = std::fs::metadata(&path)
                .is_ok_and(|m| m.dev() == ours.dev() && m.ino() == ours.ino());
            if !same {
                // Removed by the holder that just finished: lock the new file.
                continue;
            }
            let mut lock = RunLock { file, path };
            lock.file
                .set_len(0)
                .and_then(|()| write!(lock.file, "{}", std::process::id()))
                .map_err(|e| named(&lock.path, e))?;
            return Ok(Some(lock));
        }
    }

    /// The pid recorded by the process holding the lock of `output`, if
    /// it can be read.
    #[must_use]
    pub fn holder(output: &Path) -> Option<u32> {
        let mut text = String::new();
        File::open(lock_path(output))
            .ok()?
            .read_to_string(&mut text)
            .ok()?;
        text.trim().parse().ok()
    }

    /// The lock file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // Removed while still locked; closing the file releases the lock.
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_holder_at_a_time_and_released_on_drop() {
        let dir = std::env::temp_dir().join(format!("hirl-lock-{}", std::process::id()));
        let out = dir.join("run.csv");
        let a = RunLock::try_acquire(&out).unwrap().expect("free");
        assert!(RunLock::try_acquire(&out).unwrap().is_none(), "held");
        assert_eq!(RunLock::holder(&out), Some(std::process::id()));
        drop(a);
        assert!(!lock_path(&out).exists(), "removed when released");
        let b = RunLock::try_acquire(&out).unwrap();
        assert!(b.is_some(), "free again");
        drop(b);
        std::fs::remove_dir_all(dir).unwrap();
    }
}

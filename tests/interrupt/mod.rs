//! Test helper: start a `hirl` command and kill it (SIGKILL) part-way, after
//! it has written its first checkpoint.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// Runs `cmd`, waits for `checkpoint` to appear, lets it go on for 300 ms
/// (so rows after the checkpoint may be written too) and kills it. Panics if
/// it finishes before that.
#[allow(dead_code)]
pub fn kill_after_checkpoint(mut cmd: Command, checkpoint: &Path) {
    let mut child = cmd.spawn().unwrap();
    while !checkpoint.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before its first checkpoint"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    assert!(
        !child.wait().unwrap().success(),
        "the run was to be killed part-way, it finished"
    );
    assert!(checkpoint.exists());
}

/// Runs `cmd`, waits for `checkpoint` to appear and sends it `signal`
/// (e.g. `libc::SIGUSR1`); returns its output once it has exited. Panics if
/// it finishes before its first checkpoint.
#[allow(dead_code)]
pub fn signal_after_checkpoint(
    mut cmd: Command,
    checkpoint: &Path,
    signal: i32,
) -> std::process::Output {
    use std::process::Stdio;
    let child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as i32;
    let mut child = child;
    while !checkpoint.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before its first checkpoint"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
    child.wait_with_output().unwrap()
}

/// The rows of a CSV with its timing columns (`wall_s`, `sps`) removed.
#[allow(dead_code)]
pub fn untimed_csv(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|h| *h != "wall_s" && *h != "sps")
        .collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(f, _)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

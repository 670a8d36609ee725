//! Test helper: start a `hirl` command and kill it (SIGKILL) part-way, after
//! it has written its first checkpoint.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// Runs `cmd`, waits for `checkpoint` to appear, lets it go on for 300 ms
/// (so rows after the checkpoint may be written too) and kills it. Panics if
/// it finishes before that.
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

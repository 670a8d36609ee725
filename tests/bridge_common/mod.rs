//! Shared helpers of the bridge tests: the skip rule for a missing venv.
#![allow(dead_code)]

use hirl::env::gym::python::{python_available, python_path};

/// `true` if the bridge's Python exists. Otherwise prints a one-line skip
/// message and returns `false`, or panics when `HIRL_REQUIRE_SETUP=1`.
pub fn need_python(test: &str) -> bool {
    if python_available() {
        return true;
    }
    let msg = format!(
        "{test}: no Python at {} (run scripts/setup-python-envs.sh or set HIRL_PYTHON)",
        python_path().display()
    );
    if std::env::var("HIRL_REQUIRE_SETUP").as_deref() == Ok("1") {
        panic!("HIRL_REQUIRE_SETUP=1 but {msg}");
    }
    eprintln!("skipped: {msg}");
    false
}

/// Runs `script` with the bridge's Python; returns its stdout.
pub fn run_python(script: &str) -> String {
    let out = std::process::Command::new(python_path())
        .arg("-c")
        .arg(script)
        .output()
        .expect("run python");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

/// Parses the replay scripts' lines: `<obs hex of f32 or u8 bytes> <reward
/// hex of f64 bits> <terminated 0/1> <truncated 0/1>`.
pub fn parse_replay(text: &str, u8_obs: bool) -> Vec<(Vec<f32>, u64, bool, bool)> {
    text.lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let bytes: Vec<u8> = (0..f[0].len() / 2)
                .map(|i| u8::from_str_radix(&f[0][2 * i..2 * i + 2], 16).expect("hex"))
                .collect();
            let obs = if u8_obs {
                bytes.iter().map(|&b| f32::from(b)).collect()
            } else {
                bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect()
            };
            let r = u64::from_str_radix(f[1], 16).expect("reward hex");
            (obs, r, f[2] == "1", f[3] == "1")
        })
        .collect()
}

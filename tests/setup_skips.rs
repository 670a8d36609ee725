//! What `cargo test` leaves out for lack of an optional set-up, said where
//! libtest shows it: a test that needs the Python-envs venv or MuJoCo is
//! ignored with the script as its reason (`build.rs` sets `cfg(hirl_python)`
//! and `cfg(hirl_mujoco)` when it finds them, and both under
//! `HIRL_REQUIRE_SETUP=1`, where a missing set-up fails instead). Checked
//! here: the build found what this run finds, every test that returns early
//! without a set-up carries the attribute, and the native CarRacing tests,
//! compiled only with `--features box2d`, are listed without it.

use std::path::{Path, PathBuf};

const PYTHON: &str =
    r#"#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]"#;
const MUJOCO: &str = r#"#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]"#;

fn require_setup() -> bool {
    std::env::var("HIRL_REQUIRE_SETUP").is_ok_and(|v| v == "1")
}

#[test]
fn the_build_found_the_set_ups_this_run_finds() {
    let python = hirl::env::gym::python::python_path();
    let mujoco = hirl::env::backends::mujoco::available();
    if require_setup() {
        assert!(
            python.exists(),
            "HIRL_REQUIRE_SETUP=1 but no Python at {}: run scripts/setup-python-envs.sh",
            python.display()
        );
        if let Err(e) = &mujoco {
            panic!("HIRL_REQUIRE_SETUP=1 but {e}: run scripts/setup-mujoco.sh");
        }
        return;
    }
    let stale = "`touch build.rs` (the set-up scripts do) and test again";
    assert_eq!(
        cfg!(hirl_python),
        python.exists(),
        "the build's Python-envs venv and this run's ({}) differ: {stale}",
        python.display()
    );
    match (cfg!(hirl_mujoco), &mujoco) {
        (true, Err(e)) => panic!("the build found MuJoCo, but {e}"),
        (false, Ok(())) => panic!("the build found no MuJoCo, this run does: {stale}"),
        _ => {}
    }
}

/// Each `#[test]` of `file` with its attribute lines and body.
fn tests_of(text: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    for (i, l) in lines.iter().enumerate() {
        let Some(name) = l.strip_prefix("fn ").and_then(|r| r.split('(').next()) else {
            continue;
        };
        let attrs: Vec<&str> = lines[..i]
            .iter()
            .rev()
            .take_while(|a| a.starts_with("#["))
            .copied()
            .collect();
        if !attrs.contains(&"#[test]") {
            continue;
        }
        let end = lines[i..].iter().position(|b| *b == "}").unwrap_or(0);
        out.push((
            name.to_string(),
            attrs.join("\n"),
            lines[i..i + end].join("\n"),
        ));
    }
    out
}

/// The set-up a test body skips without: an early return on a missing
/// venv (`if !need_python(..)`, `if !python::need_modules(..)`) or a
/// missing MuJoCo (`if !ready()`, `if let Err(why) = mujoco_ready()`, no
/// headers). A cross-check run only when the venv is there
/// (`if need_modules(..) { .. }`) is part of a test that runs anyway.
fn skips_without(body: &str) -> Option<&'static str> {
    let head: String = body.lines().take(8).collect::<Vec<_>>().join("\n");
    let python = [
        "if !need_python(",
        "::need_python(",
        "if !python::need_modules(",
    ];
    let mujoco = [
        "if !ready()",
        "= mujoco_ready()",
        "mujoco/mujoco.h\").exists()",
    ];
    if python.iter().any(|g| head.contains(g)) {
        Some(PYTHON)
    } else if mujoco.iter().any(|g| head.contains(g)) {
        Some(MUJOCO)
    } else {
        None
    }
}

fn rs_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_test_that_skips_without_a_set_up_is_ignored_without_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut bad = Vec::new();
    let mut marked = 0;
    // This file's own test of the scan holds guards in a string.
    for f in rs_files(&root.join("tests"))
        .iter()
        .filter(|f| !f.ends_with("setup_skips.rs"))
    {
        let text = std::fs::read_to_string(f).unwrap();
        for (name, attrs, body) in tests_of(&text) {
            let want = skips_without(&body);
            let has: Vec<&str> = [PYTHON, MUJOCO]
                .into_iter()
                .filter(|a| attrs.contains(a))
                .collect();
            marked += has.len();
            if let Some(a) = want.filter(|a| !has.contains(a)) {
                bad.push(format!("{}: {name} needs {a}", f.display()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "tests that pass silently without their set-up:\n{}",
        bad.join("\n")
    );
    // The tests of the bridge, of MuJoCo, of the Gymnasium checkers.
    assert!(marked >= 35, "only {marked} tests carry a set-up attribute");
}

#[test]
fn the_guard_scan_finds_each_kind_of_guard() {
    let text = "#[test]\nfn a() {\n    if !need_python(\"a\") {\n        return;\n    }\n}\n\
                #[test]\nfn b() {\n    if !ready() {\n        return;\n    }\n}\n\
                #[test]\nfn c() {\n    if python::need_modules(\"c\", &[\"x\"]) {\n        check();\n    }\n}\n";
    let found: Vec<_> = tests_of(text)
        .iter()
        .map(|(n, _, b)| (n.clone(), skips_without(b)))
        .collect();
    assert_eq!(
        found,
        vec![
            ("a".to_string(), Some(PYTHON)),
            ("b".to_string(), Some(MUJOCO)),
            ("c".to_string(), None)
        ]
    );
}

/// Stands for tests/carracing_native.rs, which a build without the `box2d`
/// feature leaves out: listed as ignored with its set-up, and run
/// (`--include-ignored`) it fails saying what it needs.
#[cfg(not(feature = "box2d"))]
#[test]
#[ignore = "needs scripts/setup-box2d.sh and a build with --features box2d"]
fn native_car_racing_against_gymnasium() {
    panic!(
        "tests/carracing_native.rs runs in a build with --features box2d: \
         run scripts/setup-box2d.sh, then cargo test --release --features box2d --test carracing_native"
    );
}

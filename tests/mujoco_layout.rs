//! The `mjModel` / `mjData` offsets of `hirl::env::backends::mujoco::layout`
//! against the installed MuJoCo 3.17.0 headers: compiles
//! `scripts/mujoco_layout.c` (`offsetof` on the real structs) with the system C
//! compiler and compares every printed value. Needs `scripts/setup-mujoco.sh`
//! (listed as ignored without it, failing under `HIRL_REQUIRE_SETUP=1`).

use hirl::env::backends::mujoco::layout;
use std::path::PathBuf;
use std::process::Command;

fn mujoco_dir() -> PathBuf {
    std::env::var_os("HIRL_MUJOCO_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".mujoco"),
        PathBuf::from,
    )
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn layout_offsets_match_the_3_17_0_headers() {
    let include = mujoco_dir().join("include");
    if !include.join("mujoco/mujoco.h").exists() {
        assert!(
            std::env::var("HIRL_REQUIRE_SETUP").as_deref() != Ok("1"),
            "HIRL_REQUIRE_SETUP=1 but no MuJoCo headers in {}: run scripts/setup-mujoco.sh",
            include.display()
        );
        eprintln!("skipped: no MuJoCo headers (run scripts/setup-mujoco.sh)");
        return;
    }
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/mujoco_layout.c");
    let exe = std::env::temp_dir().join(format!("hirl-mujoco-layout-{}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .arg("-I")
        .arg(&include)
        .arg("-o")
        .arg(&exe)
        .arg(&src)
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {cc:?}: {e}"));
    assert!(status.success(), "compiling {} failed", src.display());
    let out = Command::new(&exe).output().expect("run layout program");
    std::fs::remove_file(&exe).ok();
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let mut printed = std::collections::HashMap::new();
    for line in text.lines() {
        let (k, v) = line.split_once(' ').expect("name value");
        printed.insert(k.to_string(), v.parse::<usize>().expect("number"));
    }
    assert_eq!(
        printed.get("mjVERSION_HEADER").copied(),
        Some(layout::VERSION as usize),
        "headers are not MuJoCo {}",
        layout::VERSION_STRING
    );
    for (name, off) in layout::TABLE {
        assert_eq!(
            printed.get(*name),
            Some(off),
            "{name}: layout.rs says {off}, the headers say {:?}",
            printed.get(*name)
        );
    }
    // every printed field is checked
    assert_eq!(printed.len(), layout::TABLE.len() + 1);
}

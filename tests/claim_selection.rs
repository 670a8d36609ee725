//! `cargo test --release claim` (the README's claim command) must select
//! every test in `proofs-tests/`: each test function's name contains `claim`.

#[test]
fn every_proofs_test_is_selected_by_the_claim_filter() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs-tests");
    let mut missing = Vec::new();
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        let path = entry.path();
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines().peekable();
        while let Some(line) = lines.next() {
            if line.trim() != "#[test]" {
                continue;
            }
            // The next `fn` line after the attribute (other attributes may sit between).
            let name = lines
                .by_ref()
                .map(str::trim)
                .find(|l| l.starts_with("fn ") || l.contains(" fn "))
                .and_then(|l| l.split("fn ").nth(1))
                .and_then(|l| l.split('(').next())
                .unwrap_or_default()
                .to_string();
            n += 1;
            if !name.contains("claim") {
                missing.push(format!("{}: {name}", path.display()));
            }
        }
    }
    assert!(n >= 20, "only {n} tests found in proofs-tests/");
    assert!(
        missing.is_empty(),
        "not selected by `claim`:\n{}",
        missing.join("\n")
    );
}

/// Every file in `proofs-tests/` is a test target of `hirl-core` (the claims
/// about the HI-RL layer alone) or of `hirl` (the claims that need networks),
/// so `cargo test` at the top runs it.
#[test]
fn every_proofs_test_file_is_a_test_target() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifests = [
        std::fs::read_to_string(root.join("Cargo.toml")).unwrap(),
        std::fs::read_to_string(root.join("crates/hirl-core/Cargo.toml")).unwrap(),
    ];
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(root.join("proofs-tests"))
        .unwrap()
        .flatten()
    {
        let name = entry.file_name().to_string_lossy().into_owned();
        if !name.ends_with(".rs") {
            continue;
        }
        let target = format!("proofs-tests/{name}\"");
        if !manifests.iter().any(|m| m.contains(&target)) {
            missing.push(name);
        }
    }
    assert!(missing.is_empty(), "not a [[test]] target: {missing:?}");
}

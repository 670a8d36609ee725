//! `python/tests/reference.json` is exactly what `hirl_core_reference::reference()`
//! generates from hirl-core now, so the Python package's tests compare against
//! the current Rust values. After a deliberate change of hirl-core's numbers,
//! rewrite it with `HIRL_BLESS=1 cargo test --release -p hirl-core-reference`.

use std::path::PathBuf;

fn fixture_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/reference.json")
}

#[test]
fn the_python_fixture_is_what_hirl_core_computes() {
    let value = hirl_core_reference::reference().expect("reference inputs are valid");
    let text = serde_json::to_string_pretty(&value).expect("JSON serialises") + "\n";
    let path = fixture_path();
    if std::env::var_os("HIRL_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &text).expect("fixture is writable");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == text,
        "{} is not what hirl-core computes now; if the change is deliberate, run \
         HIRL_BLESS=1 cargo test --release -p hirl-core-reference",
        path.display()
    );
}

#[test]
fn the_reference_is_deterministic() {
    let a = hirl_core_reference::reference().expect("reference inputs are valid");
    let b = hirl_core_reference::reference().expect("reference inputs are valid");
    assert_eq!(a, b);
}

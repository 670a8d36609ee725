//! The workspace's layering, checked on its syntax trees: no module uses a
//! module of a layer above it, and no two files import each other, directly
//! or round a cycle.
//!
//! Every crate of the workspace is read (`Cargo.toml`'s package and its
//! `[workspace] members`: each library, binary and bench), by
//! `layering/graph.rs`: the module trees from the `mod` declarations, every
//! `use` tree, path and macro token stream resolved to the file that defines
//! what it names (re-exports followed). Rules:
//! 1. in the layered crates ([`LAYERS`]), a module uses only modules of its
//!    own layer or one below, never the crate root (which sits above every
//!    layer);
//! 2. no import cycle between files, in any crate. A module and its
//!    descendants are one unit here: a parent's `mod.rs` re-exporting
//!    (`pub use`) or using its children while they use what it declares is
//!    the Rust idiom, so edges from a module into its own descendants are
//!    left out (paths through a parent's re-exports reach the file that
//!    defines the item, so two siblings importing each other through their
//!    parent are a cycle). [`ALLOWED_EDGES`] lists edges left out on
//!    purpose;
//! 3. the trees are read as written: every file parses, a `#[path]` keeps
//!    a module's file inside its parent's folder (`src/bin/hirl.rs` keeps
//!    its `finish` module in `src/bin/hirl/`), no `include!` of Rust source,
//!    every `.rs` file of `src/` and `benches/` belongs to exactly one
//!    module tree, inside its crate's folder.
//!
//! The binaries (`src/bin`), benches and the Python extension
//! (`python/`, pyo3, with its reference-fixture crate `python/reference`)
//! sit above every layer and may use any public item of the crates they
//! depend on (the compiler already stops them from using private ones and
//! the library from naming them), so rules 2 and 3 are what is checked on
//! them: rule 3 is what stops a binary from compiling a library file as its
//! own module.
//!
//! The fixture tests below write small source trees, each with one way of
//! breaking the rules, and check that it is found.

mod common;
mod layering {
    pub mod graph;
}

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use layering::graph::{self, CrateSpec, Graph};

/// The layered crates' top-level modules, bottom to top: a module may use
/// modules of its own layer and of the layers before it. `hirl` re-exports
/// `hirl_core`'s modules under the same names (`hirl::fusion`); paths
/// through those re-exports reach `hirl_core`'s files.
const LAYERS: &[(&str, &[&str])] = &[
    (
        "hirl_core",
        &["checkpoint", "fusion", "concept", "belief", "tabular"],
    ),
    (
        "hirl",
        &["env", "nn", "buffer", "config", "agent", "run", "report"],
    ),
];

/// File-level edges left out of the cycle check: (from, to, why).
const ALLOWED_EDGES: &[(&str, &str, &str)] = &[];

/// The crates of the workspace at `root`, and the folders whose `.rs` files
/// must all belong to one of them.
fn workspace(root: &Path) -> (Vec<CrateSpec>, Vec<PathBuf>) {
    let read = |p: &Path| -> toml::Value {
        let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    };
    let top = read(&root.join("Cargo.toml"));
    let mut packages = vec![root.to_path_buf()];
    if let Some(members) = top
        .get("workspace")
        .and_then(|w| w.get("members"))
        .and_then(|m| m.as_array())
    {
        packages.extend(members.iter().map(|m| root.join(m.as_str().unwrap())));
    }
    let mut crates = Vec::new();
    let mut scan = Vec::new();
    for pkg in packages {
        let manifest = read(&pkg.join("Cargo.toml"));
        let name = manifest["package"]["name"]
            .as_str()
            .unwrap()
            .replace('-', "_");
        let lib = manifest
            .get("lib")
            .and_then(|l| l.get("name"))
            .and_then(|n| n.as_str())
            .map_or(name.clone(), str::to_string);
        let src = pkg.join("src");
        let bin = src.join("bin");
        if src.join("lib.rs").exists() {
            crates.push(CrateSpec {
                label: lib.clone(),
                extern_name: Some(lib),
                root: src.join("lib.rs"),
                dir: src.clone(),
                exclude: vec![bin.clone()],
            });
        }
        if src.join("main.rs").exists() {
            crates.push(CrateSpec {
                label: format!("bin:{name}"),
                extern_name: None,
                root: src.join("main.rs"),
                dir: src.clone(),
                exclude: vec![bin.clone()],
            });
        }
        for (folder, kind) in [(bin, "bin"), (pkg.join("benches"), "bench")] {
            let Ok(entries) = std::fs::read_dir(&folder) else {
                continue;
            };
            let mut roots: Vec<PathBuf> = entries
                .flatten()
                .map(|e| e.path())
                .filter_map(|p| {
                    if p.extension().is_some_and(|e| e == "rs") {
                        Some(p)
                    } else {
                        Some(p.join("main.rs")).filter(|m| m.exists())
                    }
                })
                .collect();
            roots.sort();
            for r in roots {
                let own = r.parent().unwrap().to_path_buf();
                let stem = if r.ends_with("main.rs") { &own } else { &r };
                let stem = stem.file_stem().unwrap().to_string_lossy().into_owned();
                crates.push(CrateSpec {
                    label: format!("{kind}:{stem}"),
                    extern_name: None,
                    root: r.clone(),
                    dir: own,
                    exclude: Vec::new(),
                });
            }
        }
        scan.push(src);
        scan.push(pkg.join("benches"));
    }
    (crates, scan)
}

/// Rank of a file in [`LAYERS`]: `Ok(None)` outside the layered crates,
/// `Ok(Some(usize::MAX))` for a layered crate's root, `Err` for a top-level
/// module the table does not list.
fn rank(g: &Graph, f: usize) -> Result<Option<usize>, String> {
    let krate = &g.crates[g.files[f].krate].label;
    let mut before = 0;
    for (c, mods) in LAYERS {
        if c == krate {
            return match g.top(f) {
                None => Ok(Some(usize::MAX)),
                Some(top) => match mods.iter().position(|m| *m == top) {
                    Some(i) => Ok(Some(before + i)),
                    None => Err(format!(
                        "{} ({}) is not in LAYERS for {c}: add `{top}` to its layers",
                        g.files[f].name,
                        g.files[f].path.display()
                    )),
                },
            };
        }
        before += mods.len();
    }
    Ok(None)
}

fn layer_violations(g: &Graph) -> Vec<String> {
    let mut bad: BTreeSet<String> = BTreeSet::new();
    for f in 0..g.files.len() {
        if let Err(e) = rank(g, f) {
            bad.insert(e);
        }
    }
    for e in &g.edges {
        let (Ok(Some(rf)), to) = (rank(g, e.from), rank(g, e.to)) else {
            continue;
        };
        if rf == usize::MAX {
            continue;
        }
        let (from, target) = (&g.files[e.from].name, &g.files[e.to].name);
        let why = match to {
            Ok(Some(usize::MAX)) => "the crate root, above every layer: name the module instead",
            Ok(Some(rt)) if rt > rf => "a layer above it",
            Ok(None) => "a crate outside the layers",
            _ => continue,
        };
        bad.insert(format!(
            "{}: {from} uses {target} (`{}`), {why}",
            g.at(e),
            e.path
        ));
    }
    bad.into_iter().collect()
}

/// Cycles between files, leaving out re-exports from a module's own
/// descendants and `allowed` (from, to) names.
fn cycle_violations(g: &Graph, allowed: &[(&str, &str, &str)]) -> Vec<String> {
    let kept: Vec<&graph::Edge> = g
        .edges
        .iter()
        .filter(|e| !g.is_ancestor(e.from, e.to))
        .filter(|e| {
            !allowed
                .iter()
                .any(|(a, b, _)| g.files[e.from].name == *a && g.files[e.to].name == *b)
        })
        .collect();
    let pairs: Vec<(usize, usize)> = kept.iter().map(|e| (e.from, e.to)).collect();
    graph::cycles(g.files.len(), &pairs)
        .into_iter()
        .map(|c| {
            let steps: Vec<String> = c
                .windows(2)
                .map(|w| {
                    let e = kept
                        .iter()
                        .find(|e| e.from == w[0] && e.to == w[1])
                        .unwrap();
                    format!(
                        "  {} uses {} (`{}`, {})",
                        g.files[w[0]].name,
                        g.files[w[1]].name,
                        e.path,
                        g.at(e)
                    )
                })
                .collect();
            format!("import cycle:\n{}", steps.join("\n"))
        })
        .collect()
}

/// Everything wrong with the workspace at `root`.
fn check(root: &Path, allowed: &[(&str, &str, &str)]) -> (Graph, Vec<String>) {
    let (crates, scan) = workspace(root);
    let g = Graph::build(root, &crates, &scan);
    let mut bad = g.problems.clone();
    bad.extend(layer_violations(&g));
    bad.extend(cycle_violations(&g, allowed));
    (g, bad)
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_sources_are_read_as_written() {
    let (crates, scan) = workspace(repo());
    let g = Graph::build(repo(), &crates, &scan);
    assert!(
        g.problems.is_empty(),
        "sources not read as written:\n{}",
        g.problems.join("\n")
    );
    let labels: BTreeSet<&str> = g.crates.iter().map(|c| c.label.as_str()).collect();
    for want in [
        "hirl",
        "hirl_core",
        "_native",
        "hirl_core_reference",
        "bin:hirl",
        "bin:figures",
        "bench:envs",
    ] {
        assert!(
            labels.contains(want),
            "crate {want} not found in {labels:?}"
        );
    }
    let core_tops: BTreeSet<&str> = (0..g.files.len())
        .filter(|&f| g.crates[g.files[f].krate].label == "hirl_core")
        .filter_map(|f| g.top(f))
        .collect();
    assert_eq!(
        core_tops,
        LAYERS[0].1.iter().copied().collect(),
        "hirl-core's top-level modules are its layers"
    );
    assert!(g.files.len() > 150, "only {} files found", g.files.len());
    // A few edges any reading of the sources must find.
    for (from, to) in [
        ("hirl::run::train", "hirl::env::core::vec_env"),
        ("hirl::agent::dqn", "hirl_core::fusion::smoothing"),
        ("bin:hirl", "hirl::run::launch"),
    ] {
        let (a, b) = (g.node(from).unwrap(), g.node(to).unwrap());
        assert!(
            g.edges.iter().any(|e| e.from == a && e.to == b),
            "no edge {from} -> {to}"
        );
    }
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let (g, _) = check(repo(), ALLOWED_EDGES);
    let bad = layer_violations(&g);
    assert!(bad.is_empty(), "layering broken:\n{}", bad.join("\n"));
}

#[test]
fn no_import_cycles_between_files() {
    let (g, _) = check(repo(), ALLOWED_EDGES);
    let bad = cycle_violations(&g, ALLOWED_EDGES);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    for (a, b, why) in ALLOWED_EDGES {
        let found = g
            .edges
            .iter()
            .any(|e| g.files[e.from].name == *a && g.files[e.to].name == *b);
        assert!(
            found,
            "ALLOWED_EDGES lists {a} -> {b} ({why}), an edge no longer there"
        );
    }
}

// ---------------------------------------------------------------- fixtures

/// A small valid workspace: `env` below `nn` below `run`, `run` using `env`.
const BASE: &[(&str, &str)] = &[
    ("Cargo.toml", "[package]\nname = \"hirl\"\n"),
    ("src/lib.rs", "pub mod env;\npub mod nn;\npub mod run;\n"),
    (
        "src/env/mod.rs",
        "mod vec_env;\npub use vec_env::VecEnv;\npub struct Obs;\n",
    ),
    ("src/env/vec_env.rs", "pub struct VecEnv(pub super::Obs);\n"),
    ("src/nn/mod.rs", "pub struct Adam;\n"),
    (
        "src/run/mod.rs",
        "pub struct RunConfig;\npub fn train(_: &crate::env::VecEnv) {}\n",
    ),
    (
        "src/bin/tool.rs",
        "fn main() {\n    let _ = hirl::run::RunConfig;\n}\n",
    ),
    ("benches/speed.rs", "fn main() {}\n"),
];

/// [`BASE`] with `files` added or replaced, in a fresh folder.
fn write_fixture(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = common::scratch::scratch_dir("layering", name);
    for (path, text) in BASE
        .iter()
        .filter(|(p, _)| !files.iter().any(|(q, _)| q == p))
        .chain(files)
    {
        let p = dir.join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
    }
    dir
}

/// [`BASE`] with `files` added or replaced, checked.
fn fixture(name: &str, files: &[(&str, &str)]) -> (Graph, Vec<String>) {
    let dir = write_fixture(name, files);
    let out = check(&dir, &[]);
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// The fixture breaks the rules, and one complaint contains every `needle`.
fn assert_fails(name: &str, files: &[(&str, &str)], needles: &[&str]) {
    let (_, bad) = fixture(name, files);
    assert!(
        bad.iter().any(|b| needles.iter().all(|n| b.contains(n))),
        "{name}: no complaint containing {needles:?}; got:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_base_fixture_passes_and_its_edges_are_found() {
    let (g, bad) = fixture("base", &[]);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    let edge = |a: &str, b: &str| {
        let (a, b) = (g.node(a).unwrap(), g.node(b).unwrap());
        g.edges.iter().any(|e| e.from == a && e.to == b)
    };
    assert!(
        edge("hirl::run", "hirl::env::vec_env"),
        "re-export followed"
    );
    assert!(edge("hirl::env::vec_env", "hirl::env"));
    assert!(edge("bin:tool", "hirl::run"));
}

#[test]
fn super_super_paths_are_resolved() {
    assert_fails(
        "super-super",
        &[(
            "src/env/vec_env.rs",
            "pub struct VecEnv(pub super::Obs);\n\
             pub fn f(_: super::super::run::RunConfig) {}\n",
        )],
        &[
            "src/env/vec_env.rs:2",
            "hirl::env::vec_env uses hirl::run",
            "layer above",
        ],
    );
}

#[test]
fn nested_use_groups_are_resolved() {
    let files = [(
        "src/env/vec_env.rs",
        "use crate::{nn::{Adam}, run::RunConfig};\n\
         pub struct VecEnv(pub super::Obs, Adam, RunConfig);\n",
    )];
    assert_fails(
        "groups",
        &files,
        &["hirl::env::vec_env uses hirl::nn", "nn::Adam"],
    );
    assert_fails(
        "groups",
        &files,
        &["hirl::env::vec_env uses hirl::run", "run::RunConfig"],
    );
}

#[test]
fn crate_root_re_exports_are_followed() {
    assert_fails(
        "root-re-export",
        &[
            (
                "src/lib.rs",
                "pub mod env;\npub mod nn;\npub mod run;\npub use run::train as train_fn;\n",
            ),
            (
                "src/env/mod.rs",
                "mod vec_env;\npub use vec_env::VecEnv;\npub struct Obs;\n\
                 pub fn go(v: &VecEnv) { crate::train_fn(v) }\n",
            ),
        ],
        &[
            "src/env/mod.rs:4",
            "hirl::env uses hirl::run",
            "crate::train_fn",
        ],
    );
}

#[test]
fn exported_macros_naming_dollar_crate_count() {
    assert_fails(
        "macro",
        &[
            (
                "src/env/mod.rs",
                "mod macros;\nmod vec_env;\npub use vec_env::VecEnv;\npub struct Obs;\n",
            ),
            (
                "src/env/macros.rs",
                "#[macro_export]\nmacro_rules! train_here {\n    ($v:expr) => {\n        \
                 $crate::run::train($v)\n    };\n}\n",
            ),
        ],
        &[
            "src/env/macros.rs:4",
            "hirl::env::macros uses hirl::run",
            "$crate::run::train",
        ],
    );
}

#[test]
fn glob_imports_of_the_crate_root_are_followed() {
    let files = [(
        "src/env/mod.rs",
        "use crate::*;\nmod vec_env;\npub use vec_env::VecEnv;\npub struct Obs;\n\
         pub fn go(v: &VecEnv) { run::train(v) }\n",
    )];
    assert_fails(
        "glob",
        &files,
        &["src/env/mod.rs:5", "hirl::env uses hirl::run", "run::train"],
    );
    assert_fails(
        "glob",
        &files,
        &["hirl::env uses hirl (`crate`), the crate root"],
    );
}

#[test]
fn cycles_through_a_parents_re_exports_are_found() {
    assert_fails(
        "cycle",
        &[
            (
                "src/env/mod.rs",
                "mod a;\nmod b;\nmod vec_env;\npub use a::A;\npub use b::B;\n\
                 pub use vec_env::VecEnv;\npub struct Obs;\n",
            ),
            ("src/env/a.rs", "pub struct A(pub Option<Box<super::B>>);\n"),
            ("src/env/b.rs", "pub struct B(pub Option<Box<super::A>>);\n"),
        ],
        &[
            "import cycle",
            "hirl::env::a uses hirl::env::b",
            "hirl::env::b uses hirl::env::a",
        ],
    );
}

#[test]
fn a_comment_marker_inside_a_string_hides_nothing() {
    assert_fails(
        "string-slashes",
        &[(
            "src/env/vec_env.rs",
            "pub struct VecEnv(pub super::Obs);\n\
             pub fn url(v: &VecEnv) -> &'static str { let u = \"http://example.org\"; crate::run::train(v); u }\n",
        )],
        &["src/env/vec_env.rs:2", "hirl::env::vec_env uses hirl::run"],
    );
}

#[test]
fn path_attributes_cannot_move_a_module_out_of_its_parents_folder() {
    // `run/helper.rs` is compiled as `env::helper`, where its use of `run`
    // breaks the layering.
    let files = [
        (
            "src/env/mod.rs",
            "#[path = \"../run/helper.rs\"]\nmod helper;\nmod vec_env;\n\
                 pub use vec_env::VecEnv;\npub struct Obs;\n",
        ),
        (
            "src/run/helper.rs",
            "pub fn cfg() -> crate::run::RunConfig { crate::run::RunConfig }\n",
        ),
    ];
    assert_fails(
        "path-attr",
        &files,
        &["src/run/helper.rs:1", "hirl::env::helper uses hirl::run"],
    );
    assert_fails(
        "path-attr",
        &files,
        &[
            "src/env/mod.rs:1",
            "#[path = \"../run/helper.rs\"]",
            "outside src/env",
        ],
    );
    // Inside the declaring module's folder, `#[path]` is no trick.
    let (_, bad) = fixture(
        "path-attr-inside",
        &[
            (
                "src/bin/tool.rs",
                "#[path = \"tool/extra.rs\"]\nmod extra;\nfn main() {}\n",
            ),
            (
                "src/bin/tool/extra.rs",
                "pub fn run() -> hirl::run::RunConfig { hirl::run::RunConfig }\n",
            ),
        ],
    );
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn binaries_cannot_compile_library_files_as_their_own_modules() {
    let files = [(
        "src/bin/tool.rs",
        "#[path = \"../env/vec_env.rs\"]\nmod vec_env;\nfn main() {}\n",
    )];
    assert_fails("bin-path", &files, &["src/bin/tool.rs:1", "#[path"]);
    assert_fails(
        "bin-path",
        &files,
        &["src/env/vec_env.rs is compiled twice"],
    );
    assert_fails("bin-path", &files, &["outside bin:tool's folder"]);
}

#[test]
fn benches_that_do_not_parse_and_stray_files_are_reported() {
    assert_fails(
        "bench-parse",
        &[("benches/speed.rs", "fn main() {\n    let x = ;\n}\n")],
        &["benches/speed.rs:2", "does not parse"],
    );
    assert_fails(
        "stray",
        &[("src/env/stale.rs", "pub struct Old;\n")],
        &["src/env/stale.rs is in no crate's module tree"],
    );
    assert_fails(
        "include",
        &[
            (
                "src/nn/mod.rs",
                "pub struct Adam;\ninclude!(\"extra.rs\");\n",
            ),
            ("src/nn/extra.rs", ""),
        ],
        &["src/nn/mod.rs:2", "include!(\"extra.rs\")"],
    );
}

#[test]
fn paths_inside_strings_and_comments_do_not_count() {
    let (g, bad) = fixture(
        "strings",
        &[(
            "src/env/vec_env.rs",
            "//! Stepped by [`crate::run::train`].\n\
             pub struct VecEnv(pub super::Obs);\n\
             /* use crate::run::RunConfig;\n   crate::nn::Adam */\n\
             pub const NOTE: &str = \"crate::run::train, crate::nn::Adam\";\n\
             pub fn f() -> &'static str { \"/* crate::run */\" } // crate::run::train\n\
             pub fn g() -> String { format!(\"{}\", \"crate::run::RunConfig\") }\n",
        )],
    );
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    let (a, b) = (
        g.node("hirl::env::vec_env").unwrap(),
        g.node("hirl::run").unwrap(),
    );
    assert!(!g.edges.iter().any(|e| e.from == a && e.to == b));
}

#[test]
fn a_parent_re_exporting_and_using_its_children_is_not_a_cycle() {
    // `a` uses `super::Obs`; `env/mod.rs` re-exports `a::A` and uses it.
    let (g, bad) = fixture(
        "parent",
        &[
            (
                "src/env/mod.rs",
                "mod a;\nmod vec_env;\npub use a::A;\npub use vec_env::VecEnv;\npub struct Obs;\n\
                 pub fn first() -> A { A(Obs) }\n",
            ),
            ("src/env/a.rs", "pub struct A(pub super::Obs);\n"),
        ],
    );
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    let (a, env) = (
        g.node("hirl::env::a").unwrap(),
        g.node("hirl::env").unwrap(),
    );
    assert!(g.edges.iter().any(|e| e.from == a && e.to == env));
    assert!(g.edges.iter().any(|e| e.from == env && e.to == a));
}

#[test]
fn edges_listed_as_allowed_are_left_out() {
    let files = [
        (
            "src/env/mod.rs",
            "mod a;\nmod b;\nmod vec_env;\npub use vec_env::VecEnv;\npub struct Obs;\n",
        ),
        (
            "src/env/a.rs",
            "pub struct A(pub Option<Box<super::b::B>>);\n",
        ),
        (
            "src/env/b.rs",
            "pub struct B(pub Option<Box<super::a::A>>);\n",
        ),
    ];
    let dir = write_fixture("allowed", &files);
    let (_, bad) = check(&dir, &[("hirl::env::b", "hirl::env::a", "test")]);
    let (_, strict) = check(&dir, &[]);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    assert!(
        strict.iter().any(|b| b.contains("import cycle")),
        "{strict:?}"
    );
}

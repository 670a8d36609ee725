//! The crate's layering, checked on its sources: no module imports from a
//! module above it, and no import cycle between modules.
//!
//! Every `crate::a::b` and `super::a` path in `src/` and in
//! `crates/hirl-core/src/` (comments stripped) is resolved to the deepest
//! module file it names. The five bottom layers live in `hirl-core` and are
//! re-exported by `hirl` under the same names, so `crate::fusion` in `hirl`
//! names `hirl-core`'s `fusion`. Two rules:
//! 1. top-level modules use only modules below them in [`LAYERS`] (the order
//!    `src/lib.rs` and `crates/hirl-core/src/lib.rs` document);
//! 2. the module graph has no cycle, apart from the Rust idiom of a parent
//!    re-exporting its children (edges from a module into its own
//!    descendants are left out).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers that live in `hirl-core` (the bottom of [`LAYERS`]).
const CORE: &[&str] = &["checkpoint", "fusion", "concept", "belief", "tabular"];

/// Bottom to top: a module may use only those before it.
const LAYERS: &[&str] = &[
    "checkpoint",
    "fusion",
    "concept",
    "belief",
    "tabular",
    "env",
    "nn",
    "buffer",
    "config",
    "agent",
    "run",
    "report",
];

type Module = Vec<String>;

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `src/a/b.rs` and `src/a/b/mod.rs` -> `[a, b]`; `src/lib.rs` -> `[]`.
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|s| s == "mod" || s == "lib") {
        parts.pop();
    }
    parts
}

fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn ident_run(s: &str) -> Vec<String> {
    // `a::b::c` (stops at `{`, `*` or anything not an identifier)
    let mut out = Vec::new();
    for seg in s.split("::") {
        let id: String = seg
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if id.is_empty() || id != seg.trim_end() && !seg.starts_with(&id) {
            break;
        }
        let whole = seg.len() == id.len();
        out.push(id);
        if !whole {
            break;
        }
    }
    out
}

/// The paths a file names, as module-relative segment lists.
fn referenced(file_mod: &Module, is_mod_rs: bool, text: &str) -> Vec<Module> {
    let mut out = Vec::new();
    for (prefix, base) in [("crate::", Some(Vec::new())), ("super::", None)] {
        let mut rest = text;
        while let Some(i) = rest.find(prefix) {
            let before = rest[..i].chars().last();
            rest = &rest[i + prefix.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let base = base.clone().unwrap_or_else(|| {
                // `super` of a/b.rs is a; of a/b/mod.rs also a.
                let mut m = file_mod.clone();
                let _ = is_mod_rs;
                m.pop();
                m
            });
            // `super::{x, y::z}`: each item of the group.
            if let Some(group) = rest.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let mut m = base.clone();
                    m.extend(ident_run(item.trim()));
                    out.push(m);
                }
            } else {
                let mut m = base;
                m.extend(ident_run(rest));
                out.push(m);
            }
        }
    }
    out
}

fn deepest(known: &BTreeSet<Module>, path: &Module) -> Module {
    (0..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|m| known.contains(m))
        .unwrap_or_default()
}

/// The module graph of both crates: `hirl-core`'s modules and `hirl`'s, in
/// one namespace (no module name is in both: checked).
fn graph() -> BTreeMap<Module, BTreeSet<Module>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut g = crate_graph(&root.join("crates/hirl-core/src"), &[]);
    let core_tops: BTreeSet<String> = g.keys().filter_map(|m| m.first().cloned()).collect();
    assert_eq!(
        core_tops,
        CORE.iter().map(|s| s.to_string()).collect(),
        "hirl-core's top-level modules"
    );
    let core_known: Vec<Module> = g.keys().cloned().collect();
    let top = crate_graph(&root.join("src"), &core_known);
    for (m, edges) in top {
        assert!(
            m.is_empty() || !g.contains_key(&m),
            "{} exists in both crates",
            m.join("::")
        );
        g.entry(m).or_default().extend(edges);
    }
    g
}

/// One crate's graph; `external` are modules of a crate it re-exports.
fn crate_graph(src: &Path, external: &[Module]) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = Vec::new();
    rs_files(src, &mut files);
    files.retain(|f| !f.starts_with(src.join("bin")));
    let mut known: BTreeSet<Module> = files.iter().map(|f| module_of(src, f)).collect();
    known.extend(external.iter().cloned());
    let mut g = BTreeMap::new();
    for f in &files {
        let m = module_of(src, f);
        let text = strip_comments(&std::fs::read_to_string(f).unwrap());
        let is_mod = f.file_name().is_some_and(|n| n == "mod.rs");
        let edges: BTreeSet<Module> = referenced(&m, is_mod, &text)
            .iter()
            .map(|p| deepest(&known, p))
            .filter(|t| !t.is_empty() && !t.starts_with(&m))
            .collect();
        g.insert(m, edges);
    }
    g
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let g = graph();
    let rank = |m: &Module| {
        LAYERS
            .iter()
            .position(|l| m.first().is_some_and(|f| f == l))
    };
    let mut bad = Vec::new();
    for (from, tos) in &g {
        let Some(rf) = rank(from) else {
            if !from.is_empty() {
                bad.push(format!("{} is not in LAYERS", from.join("::")));
            }
            continue;
        };
        for to in tos {
            match rank(to) {
                Some(rt) if rt > rf => bad.push(format!(
                    "{} uses {} (a layer above it)",
                    from.join("::"),
                    to.join("::")
                )),
                None => bad.push(format!(
                    "{} uses unknown {}",
                    from.join("::"),
                    to.join("::")
                )),
                _ => {}
            }
        }
    }
    assert!(bad.is_empty(), "layering broken:\n{}", bad.join("\n"));
    assert!(g.len() > 50, "only {} modules found", g.len());
}

#[test]
fn no_import_cycles_between_modules() {
    let g = graph();
    // Depth-first search for a back edge; report the cycle.
    fn visit(
        m: &Module,
        g: &BTreeMap<Module, BTreeSet<Module>>,
        state: &mut BTreeMap<Module, u8>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        state.insert(m.clone(), 1);
        stack.push(m.clone());
        for t in g.get(m).into_iter().flatten() {
            match state.get(t).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|s| s == t).unwrap();
                    let mut c = stack[i..].to_vec();
                    c.push(t.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(t, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(m.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in g.keys() {
        if state.get(m).copied().unwrap_or(0) == 0 {
            let cycle = visit(m, &g, &mut state, &mut Vec::new());
            assert!(
                cycle.is_none(),
                "import cycle: {}",
                cycle
                    .unwrap()
                    .iter()
                    .map(|m| m.join("::"))
                    .collect::<Vec<_>>()
                    .join(" -> ")
            );
        }
    }
}

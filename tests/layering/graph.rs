//! The file-level import graph of Rust crates, read from their syntax trees
//! (`syn`), so strings and comments never count.
//!
//! Each crate's module tree is built from its root file and its `mod`
//! declarations (inline modules belong to the file they are written in).
//! Then every path the sources name is resolved the way rustc resolves it:
//! - `use` trees, flattened (nested groups, `self`, renames, globs);
//! - paths in code and types, outside `use` (`syn::visit`);
//! - paths in macro token streams that start with `crate`, `$crate`,
//!   `super`, `self` or a crate's name (`macro_rules!` bodies and macro
//!   calls alike).
//!
//! A path's first segment is `crate`, `self`, `super` (chains too), a name
//! in the module's scope (its items, child modules, `use` bindings and glob
//! imports) or another analysed crate's name. Names found through a `use`
//! (`pub use` re-exports included) are followed to the module that defines
//! the item, so `crate::train_fn` reaches `run/train.rs` when the root says
//! `pub use run::train as train_fn`. Paths that resolve to nothing analysed
//! (`std`, other crates, local variables) are no edge.
//!
//! The graph has one node per file and one edge per (file, file) pair that
//! a path joins, with the first such path kept for messages.
//!
//! [`Graph::problems`] lists what keeps a tree from being read as written:
//! parse errors, `#[path]` attributes that put a module's file outside its
//! parent's folder, `include!` of Rust sources, module
//! files declared twice or missing, files outside their crate's folder, and
//! `.rs` files that no module tree reaches.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use proc_macro2::{Delimiter, Spacing, TokenStream, TokenTree};
use syn::ext::IdentExt;
use syn::spanned::Spanned;
use syn::visit::Visit;

/// One crate to analyse.
#[derive(Debug, Clone)]
pub struct CrateSpec {
    /// Shown in node names: the library's name (`hirl`, `hirl_core`), or
    /// `bin:NAME` / `bench:NAME`.
    pub label: String,
    /// The name other crates' paths use for it (libraries only).
    pub extern_name: Option<String>,
    /// `src/lib.rs`, `src/bin/x.rs`, `benches/x.rs`.
    pub root: PathBuf,
    /// The folder its module files must live in.
    pub dir: PathBuf,
    /// Folders inside `dir` that hold other crates (`src/bin` of a library).
    pub exclude: Vec<PathBuf>,
}

/// How a path reached its target; an edge shows the first kind in this
/// order that joins its two files (a re-export only if nothing else does).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// A private `use`.
    Use,
    /// A path in code or a type.
    Code,
    /// A path in the tokens of a macro or an attribute.
    Macro,
    /// `pub use` (any `pub(..)`): a re-export.
    ReExport,
}

/// A file of a module tree.
#[derive(Debug, Clone)]
pub struct FileNode {
    /// Relative to the analysed root folder.
    pub path: PathBuf,
    /// Index into [`Graph::crates`].
    pub krate: usize,
    /// The file's module path inside its crate (`[]` for the root).
    pub module: Vec<String>,
    /// `label::a::b`.
    pub name: String,
}

/// `from` names something that `to` defines.
#[derive(Debug, Clone)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub kind: Kind,
    pub line: usize,
    /// The path as written.
    pub path: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Res {
    Module(usize),
    /// An item defined in the module: a type (`true`, it can be followed
    /// by `::`) or a value or macro.
    Item(usize, bool),
}

#[derive(Debug, Clone)]
struct UseDecl {
    /// The name bound; `None` for a glob.
    name: Option<String>,
    path: Vec<String>,
    public: bool,
}

#[derive(Debug, Clone)]
struct Module {
    krate: usize,
    /// Inside its crate (inline modules included).
    path: Vec<String>,
    file: usize,
    parent: Option<usize>,
    /// name -> (module, public)
    children: BTreeMap<String, (usize, bool)>,
    /// name -> [(defining module, public, is a type)]
    items: BTreeMap<String, Vec<(usize, bool, bool)>>,
    uses: Vec<UseDecl>,
}

#[derive(Debug, Clone)]
struct Ref {
    file: usize,
    scope: usize,
    path: Vec<String>,
    /// A glob import's base: names a module.
    glob: bool,
    kind: Kind,
    line: usize,
}

/// The analysed crates.
#[derive(Debug)]
pub struct Graph {
    pub crates: Vec<CrateSpec>,
    pub files: Vec<FileNode>,
    pub edges: Vec<Edge>,
    pub problems: Vec<String>,
    modules: Vec<Module>,
    roots: Vec<usize>,
}

fn unraw(id: &proc_macro2::Ident) -> String {
    id.unraw().to_string()
}

fn line_of(span: proc_macro2::Span) -> usize {
    span.start().line
}

/// `use` tree -> (bound name, path, is glob).
fn flatten_use(
    tree: &syn::UseTree,
    prefix: &mut Vec<String>,
    out: &mut Vec<(Option<String>, Vec<String>, bool)>,
) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(unraw(&p.ident));
            flatten_use(&p.tree, prefix, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => {
            let name = unraw(&n.ident);
            if name == "self" {
                out.push((prefix.last().cloned(), prefix.clone(), false));
            } else {
                let mut p = prefix.clone();
                p.push(name.clone());
                out.push((Some(name), p, false));
            }
        }
        syn::UseTree::Rename(r) => {
            let name = unraw(&r.ident);
            let bound = unraw(&r.rename);
            let mut p = prefix.clone();
            if name != "self" {
                p.push(name);
            }
            out.push(((bound != "_").then_some(bound), p, false));
        }
        syn::UseTree::Glob(_) => out.push((None, prefix.clone(), true)),
        syn::UseTree::Group(g) => {
            for t in &g.items {
                flatten_use(t, prefix, out);
            }
        }
    }
}

fn is_punct(t: Option<&TokenTree>, c: char) -> bool {
    matches!(t, Some(TokenTree::Punct(p)) if p.as_char() == c)
}

/// `::` at `toks[i..]`.
fn colon2(toks: &[TokenTree], i: usize) -> bool {
    matches!(toks.get(i), Some(TokenTree::Punct(p)) if p.as_char() == ':' && p.spacing() == Spacing::Joint)
        && is_punct(toks.get(i + 1), ':')
}

/// Paths in a macro's tokens that start with one of `starts` (or `$crate`):
/// `(path, is a glob, line)`;
/// `a::{b, c::*}` groups are flattened like `use` trees.
fn macro_paths(
    ts: TokenStream,
    starts: &BTreeSet<String>,
    out: &mut Vec<(Vec<String>, bool, usize)>,
) {
    let toks: Vec<TokenTree> = ts.into_iter().collect();
    let mut i = 0;
    while i < toks.len() {
        match &toks[i] {
            TokenTree::Group(g) => macro_paths(g.stream(), starts, out),
            TokenTree::Ident(id) => {
                let first = unraw(id);
                let inside_path = i >= 2 && colon2(&toks, i - 2);
                let before = i.checked_sub(1).and_then(|j| toks.get(j));
                let field = is_punct(before, '.');
                let dollar = first == "crate" && is_punct(before, '$');
                if starts.contains(&first) && !inside_path && !field && colon2(&toks, i + 1) {
                    // Extend over `:: ident`, ending at `::{..}` or `::*`.
                    let mut j = i + 1;
                    while colon2(&toks, j) {
                        match toks.get(j + 2) {
                            Some(TokenTree::Ident(_)) => j += 3,
                            Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                                j += 3;
                                break;
                            }
                            Some(TokenTree::Punct(p)) if p.as_char() == '*' => {
                                j += 3;
                                break;
                            }
                            _ => break,
                        }
                    }
                    let line = line_of(id.span());
                    let stream: TokenStream = toks[i..j].iter().cloned().collect();
                    match syn::parse2::<syn::UseTree>(stream) {
                        Ok(tree) => {
                            let mut flat = Vec::new();
                            flatten_use(&tree, &mut Vec::new(), &mut flat);
                            for (_, mut p, glob) in flat {
                                if dollar {
                                    p[0] = "$crate".into();
                                }
                                out.push((p, glob, line));
                            }
                        }
                        Err(_) => {
                            let mut p: Vec<String> = toks[i..j]
                                .iter()
                                .filter_map(|t| match t {
                                    TokenTree::Ident(id) => Some(unraw(id)),
                                    _ => None,
                                })
                                .collect();
                            if dollar {
                                p[0] = "$crate".into();
                            }
                            out.push((p, false, line));
                        }
                    }
                    for t in &toks[i..j] {
                        if let TokenTree::Group(g) = t {
                            macro_paths(g.stream(), starts, out);
                        }
                    }
                    i = j;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
}

/// Collects the paths of code (not `use` items at module level, which the
/// builder reads itself) into `refs`.
struct Collector<'a> {
    file: usize,
    scope: usize,
    starts: &'a BTreeSet<String>,
    refs: &'a mut Vec<Ref>,
    problems: &'a mut Vec<String>,
    shown: &'a Path,
}

impl Collector<'_> {
    fn push(&mut self, path: Vec<String>, glob: bool, kind: Kind, line: usize) {
        self.refs.push(Ref {
            file: self.file,
            scope: self.scope,
            path,
            glob,
            kind,
            line,
        });
    }

    fn tokens(&mut self, tokens: &TokenStream) {
        let mut found = Vec::new();
        macro_paths(tokens.clone(), self.starts, &mut found);
        for (path, glob, line) in found {
            self.push(path, glob, Kind::Macro, line);
        }
    }
}

impl<'ast> Visit<'ast> for Collector<'_> {
    fn visit_path(&mut self, p: &'ast syn::Path) {
        if p.leading_colon.is_none() {
            let path = p.segments.iter().map(|s| unraw(&s.ident)).collect();
            self.push(path, false, Kind::Code, line_of(p.span()));
        }
        syn::visit::visit_path(self, p);
    }

    // `pub(in crate::x)` names a scope, not a dependency.
    fn visit_visibility(&mut self, _: &'ast syn::Visibility) {}

    // A `use` in a block: its paths count; its names stay in the block.
    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        if u.leading_colon.is_some() {
            return;
        }
        let mut flat = Vec::new();
        flatten_use(&u.tree, &mut Vec::new(), &mut flat);
        for (_, path, glob) in flat {
            self.push(path, glob, Kind::Use, line_of(u.span()));
        }
    }

    // `#[derive(crate::x::Y)]`, `#[cfg_attr(.., ..)]`: paths in the tokens.
    fn visit_meta_list(&mut self, m: &'ast syn::MetaList) {
        self.visit_path(&m.path);
        self.tokens(&m.tokens);
    }

    fn visit_macro(&mut self, m: &'ast syn::Macro) {
        self.visit_path(&m.path);
        if m.path.is_ident("include") {
            if let Ok(lit) = syn::parse2::<syn::LitStr>(m.tokens.clone()) {
                if lit.value().ends_with(".rs") {
                    self.problems.push(format!(
                        "{}:{}: include!(\"{}\") pastes Rust source in; make it a module",
                        self.shown.display(),
                        line_of(m.span()),
                        lit.value()
                    ));
                }
            }
        }
        self.tokens(&m.tokens);
    }
}

fn path_attr(attrs: &[syn::Attribute]) -> Option<String> {
    attrs.iter().find_map(|a| match &a.meta {
        syn::Meta::NameValue(nv) if nv.path.is_ident("path") => match &nv.value {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) => Some(s.value()),
            _ => None,
        },
        _ => None,
    })
}

fn has_attr(attrs: &[syn::Attribute], name: &str) -> bool {
    attrs.iter().any(|a| a.path().is_ident(name))
}

fn public(vis: &syn::Visibility) -> bool {
    !matches!(vis, syn::Visibility::Inherited)
}

/// The `.rs` files under `dir`, sorted.
pub fn rs_files(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let p = entry.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out.sort();
    out
}

struct Builder {
    base: PathBuf,
    g: Graph,
    refs: Vec<Ref>,
    /// canonical file -> its node
    seen: BTreeMap<PathBuf, usize>,
    starts: BTreeSet<String>,
}

impl Builder {
    fn shown(&self, p: &Path) -> PathBuf {
        let p = p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
        p.strip_prefix(&self.base).unwrap_or(&p).to_path_buf()
    }

    fn new_module(
        &mut self,
        krate: usize,
        path: Vec<String>,
        file: usize,
        parent: Option<usize>,
    ) -> usize {
        self.g.modules.push(Module {
            krate,
            path,
            file,
            parent,
            children: BTreeMap::new(),
            items: BTreeMap::new(),
            uses: Vec::new(),
        });
        self.g.modules.len() - 1
    }

    /// Loads `file` as module `module` of crate `krate`; returns its module.
    /// `children_dir` is where its `mod x;` files are.
    fn load_file(
        &mut self,
        krate: usize,
        file: &Path,
        module: Vec<String>,
        parent: Option<usize>,
        children_dir: &Path,
    ) -> usize {
        let shown = self.shown(file);
        let label = &self.g.crates[krate].label;
        let name = if module.is_empty() {
            label.clone()
        } else {
            format!("{label}::{}", module.join("::"))
        };
        let canon = file.canonicalize().unwrap_or_else(|_| file.to_path_buf());
        if let Some(&other) = self.seen.get(&canon) {
            self.g.problems.push(format!(
                "{} is compiled twice: as {} and as {name}",
                shown.display(),
                self.g.files[other].name
            ));
        }
        let spec = &self.g.crates[krate];
        let outside =
            !canon.starts_with(&spec.dir) || spec.exclude.iter().any(|d| canon.starts_with(d));
        if outside {
            self.g.problems.push(format!(
                "{} is module {name}, but lies outside {}'s folder {}",
                shown.display(),
                spec.label,
                self.shown(&spec.dir).display()
            ));
        }
        self.g.files.push(FileNode {
            path: shown.clone(),
            krate,
            module: module.clone(),
            name,
        });
        let f = self.g.files.len() - 1;
        self.seen.entry(canon).or_insert(f);
        let m = self.new_module(krate, module, f, parent);
        let text = match std::fs::read_to_string(file) {
            Ok(t) => t,
            Err(e) => {
                self.g
                    .problems
                    .push(format!("{}: cannot read: {e}", shown.display()));
                return m;
            }
        };
        match syn::parse_file(&text) {
            Ok(ast) => self.items(f, m, &ast.items, children_dir, file),
            Err(e) => {
                let at = e.span().start();
                self.g.problems.push(format!(
                    "{}:{}:{}: does not parse: {e}",
                    shown.display(),
                    at.line,
                    at.column + 1
                ));
            }
        }
        m
    }

    /// `mod name { .. }` or `mod name;` in module `m` of file `f` (its
    /// children's files in `dir`).
    fn declare_mod(&mut self, f: usize, m: usize, im: &syn::ItemMod, dir: &Path, file: &Path) {
        let shown = self.shown(file);
        let at = format!("{}:{}", shown.display(), line_of(im.span()));
        let name = unraw(&im.ident);
        let path_attr = path_attr(&im.attrs);
        if let Some(p) = &path_attr {
            let target = file.parent().unwrap().join(p);
            let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
            if !canon(&target).starts_with(canon(dir)) {
                self.g.problems.push(format!(
                    "{at}: #[path = \"{p}\"] on `mod {name}` puts its file outside {}, \
                     the folder of its module's files",
                    self.shown(dir).display()
                ));
            }
        }
        let mut path = self.g.modules[m].path.clone();
        path.push(name.clone());
        let krate = self.g.modules[m].krate;
        let child = if let Some((_, inner)) = &im.content {
            let c = self.new_module(krate, path, f, Some(m));
            self.items(f, c, inner, &dir.join(&name), file);
            c
        } else if let Some(p) = &path_attr {
            let target = file.parent().unwrap().join(p);
            let cdir = target.parent().unwrap().to_path_buf();
            self.load_file(krate, &target, path, Some(m), &cdir)
        } else {
            let flat = dir.join(format!("{name}.rs"));
            let nested = dir.join(&name).join("mod.rs");
            let (a, b) = (self.shown(&flat), self.shown(&nested));
            let target = match (flat.exists(), nested.exists()) {
                (true, false) => flat,
                (false, true) => nested,
                (true, true) => {
                    let (a, b) = (a.display(), b.display());
                    self.g
                        .problems
                        .push(format!("{at}: `mod {name}` has two files, {a} and {b}"));
                    flat
                }
                (false, false) => {
                    let (a, b) = (a.display(), b.display());
                    self.g
                        .problems
                        .push(format!("{at}: `mod {name}` has no file ({a} or {b})"));
                    return;
                }
            };
            self.load_file(krate, &target, path, Some(m), &dir.join(&name))
        };
        self.g.modules[m]
            .children
            .insert(name, (child, public(&im.vis)));
    }

    fn add_item(&mut self, m: usize, name: String, definer: usize, public: bool, ty: bool) {
        self.g.modules[m]
            .items
            .entry(name)
            .or_default()
            .push((definer, public, ty));
    }

    fn items(&mut self, f: usize, m: usize, items: &[syn::Item], dir: &Path, file: &Path) {
        let shown = self.shown(file);
        for item in items {
            match item {
                syn::Item::Mod(im) => self.declare_mod(f, m, im, dir, file),
                syn::Item::Use(u) => {
                    if u.leading_colon.is_some() {
                        continue;
                    }
                    let mut flat = Vec::new();
                    flatten_use(&u.tree, &mut Vec::new(), &mut flat);
                    let kind = if public(&u.vis) {
                        Kind::ReExport
                    } else {
                        Kind::Use
                    };
                    for (name, path, glob) in flat {
                        if name.is_some() || glob {
                            self.g.modules[m].uses.push(UseDecl {
                                name,
                                path: path.clone(),
                                public: public(&u.vis),
                            });
                        }
                        self.refs.push(Ref {
                            file: f,
                            scope: m,
                            path,
                            glob,
                            kind,
                            line: line_of(u.span()),
                        });
                    }
                }
                other => {
                    let v = |vis: &syn::Visibility| public(vis);
                    let named = match other {
                        syn::Item::Const(i) => Some((&i.ident, v(&i.vis), false)),
                        syn::Item::Enum(i) => Some((&i.ident, v(&i.vis), true)),
                        syn::Item::Fn(i) => Some((&i.sig.ident, v(&i.vis), false)),
                        syn::Item::Static(i) => Some((&i.ident, v(&i.vis), false)),
                        syn::Item::Struct(i) => Some((&i.ident, v(&i.vis), true)),
                        syn::Item::Trait(i) => Some((&i.ident, v(&i.vis), true)),
                        syn::Item::TraitAlias(i) => Some((&i.ident, v(&i.vis), true)),
                        syn::Item::Type(i) => Some((&i.ident, v(&i.vis), true)),
                        syn::Item::Union(i) => Some((&i.ident, v(&i.vis), true)),
                        syn::Item::Macro(i) => i.ident.as_ref().map(|id| (id, false, false)),
                        _ => None,
                    };
                    if let Some((id, public, ty)) = named {
                        self.add_item(m, unraw(id), m, public, ty);
                    }
                    if let syn::Item::Macro(i) = other {
                        if let (Some(id), true) = (&i.ident, has_attr(&i.attrs, "macro_export")) {
                            let root = self.g.roots[self.g.modules[m].krate];
                            self.add_item(root, unraw(id), m, true, false);
                        }
                    }
                    if let syn::Item::ForeignMod(fm) = other {
                        for fi in &fm.items {
                            let (id, vis) = match fi {
                                syn::ForeignItem::Fn(i) => (&i.sig.ident, &i.vis),
                                syn::ForeignItem::Static(i) => (&i.ident, &i.vis),
                                _ => continue,
                            };
                            self.add_item(m, unraw(id), m, public(vis), false);
                        }
                    }
                    let mut c = Collector {
                        file: f,
                        scope: m,
                        starts: &self.starts,
                        refs: &mut self.refs,
                        problems: &mut self.g.problems,
                        shown: &shown,
                    };
                    c.visit_item(other);
                }
            }
        }
    }
}

impl Graph {
    /// Reads `crates` (their `root`s and `mod` files), resolves every path,
    /// and checks that `scan` (folders of `.rs` files) holds no file outside
    /// the module trees. `base` is the folder paths are shown relative to.
    pub fn build(base: &Path, crates: &[CrateSpec], scan: &[PathBuf]) -> Graph {
        let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
        let crates: Vec<CrateSpec> = crates
            .iter()
            .map(|c| CrateSpec {
                dir: canon(&c.dir),
                exclude: c.exclude.iter().map(|d| canon(d)).collect(),
                ..c.clone()
            })
            .collect();
        let mut starts: BTreeSet<String> = ["crate", "super", "self"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        starts.extend(crates.iter().filter_map(|c| c.extern_name.clone()));
        let mut b = Builder {
            base: canon(base),
            g: Graph {
                crates: crates.clone(),
                files: Vec::new(),
                edges: Vec::new(),
                problems: Vec::new(),
                modules: Vec::new(),
                roots: Vec::new(),
            },
            refs: Vec::new(),
            seen: BTreeMap::new(),
            starts,
        };
        // Root modules first, so `#[macro_export]` can reach them; the root
        // file then fills module `roots[k]`.
        for (k, c) in crates.iter().enumerate() {
            let dir = c.root.parent().unwrap().to_path_buf();
            let m = b.g.modules.len();
            b.g.roots.push(m);
            let got = b.load_file(k, &c.root, Vec::new(), None, &dir);
            assert_eq!(got, m, "the root file's module is the crate's first");
        }
        for dir in scan {
            for f in rs_files(dir) {
                if !b.seen.contains_key(&canon(&f)) {
                    b.g.problems.push(format!(
                        "{} is in no crate's module tree (no `mod` declares it)",
                        b.shown(&f).display()
                    ));
                }
            }
        }
        let refs = std::mem::take(&mut b.refs);
        let mut g = b.g;
        let mut best: BTreeMap<(usize, usize), Edge> = BTreeMap::new();
        for r in &refs {
            let mut guard = BTreeSet::new();
            for res in g.resolve(r.scope, &r.path, r.glob, &mut guard) {
                let (Res::Module(t) | Res::Item(t, _)) = res;
                let to = g.modules[t].file;
                if to == r.file {
                    continue;
                }
                let e = Edge {
                    from: r.file,
                    to,
                    kind: r.kind,
                    line: r.line,
                    path: r.path.join("::"),
                };
                best.entry((r.file, to))
                    .and_modify(|old| {
                        if (e.kind, e.line) < (old.kind, old.line) {
                            *old = e.clone();
                        }
                    })
                    .or_insert(e);
            }
        }
        g.edges = best.into_values().collect();
        g
    }

    fn root_of(&self, m: usize) -> usize {
        self.roots[self.modules[m].krate]
    }

    /// `inner` is `outer` or inside it.
    fn within(&self, inner: usize, outer: usize) -> bool {
        let mut cur = Some(inner);
        while let Some(c) = cur {
            if c == outer {
                return true;
            }
            cur = self.modules[c].parent;
        }
        false
    }

    /// What `path`, written in module `scope`, names; `ty`: the path is
    /// followed by `::` (only modules and types then).
    fn resolve(
        &self,
        scope: usize,
        path: &[String],
        ty: bool,
        guard: &mut BTreeSet<(usize, String)>,
    ) -> Vec<Res> {
        let Some(first) = path.first() else {
            return Vec::new();
        };
        let last = path.len() == 1;
        let mut cur: Vec<Res> = match first.as_str() {
            "crate" | "$crate" => vec![Res::Module(self.root_of(scope))],
            "self" => vec![Res::Module(scope)],
            "super" => self.modules[scope]
                .parent
                .map(Res::Module)
                .into_iter()
                .collect(),
            name => {
                let found = self.lookup(scope, name, scope, ty || !last, guard);
                if found.is_empty() {
                    self.crates
                        .iter()
                        .position(|c| c.extern_name.as_deref() == Some(name))
                        .map(|k| Res::Module(self.roots[k]))
                        .into_iter()
                        .collect()
                } else {
                    found
                }
            }
        };
        for (i, seg) in path.iter().enumerate().skip(1) {
            let want_ty = ty || i + 1 < path.len();
            let mut next = Vec::new();
            for r in cur {
                match r {
                    Res::Module(m) => match seg.as_str() {
                        "super" => next.extend(self.modules[m].parent.map(Res::Module)),
                        "self" => next.push(Res::Module(m)),
                        _ => {
                            let found = self.lookup(m, seg, scope, want_ty, guard);
                            let unknown = found.is_empty()
                                && (!want_ty
                                    || self.lookup(m, seg, scope, false, guard).is_empty());
                            if unknown {
                                // Not modelled (e.g. made by a macro): the module.
                                next.push(Res::Item(m, true));
                            }
                            next.extend(found);
                        }
                    },
                    // An associated item or a variant.
                    Res::Item(d, _) => next.push(Res::Item(d, true)),
                }
            }
            next.sort();
            next.dedup();
            cur = next;
        }
        cur
    }

    /// What `name` means in module `m`, seen from module `from`; `ty`: only
    /// modules and types.
    fn lookup(
        &self,
        m: usize,
        name: &str,
        from: usize,
        ty: bool,
        guard: &mut BTreeSet<(usize, String)>,
    ) -> Vec<Res> {
        if !guard.insert((m, name.to_string())) {
            return Vec::new();
        }
        let inside = self.within(from, m);
        let md = &self.modules[m];
        let mut out = Vec::new();
        if let Some(&(c, public)) = md.children.get(name) {
            if public || inside {
                out.push(Res::Module(c));
            }
        }
        for &(d, public, is_ty) in md.items.get(name).into_iter().flatten() {
            if (public || inside) && (is_ty || !ty) {
                out.push(Res::Item(d, is_ty));
            }
        }
        for u in &md.uses {
            if u.name.as_deref() == Some(name) && (u.public || inside) {
                out.extend(self.resolve(m, &u.path, ty, guard));
            }
        }
        if out.is_empty() {
            for u in &md.uses {
                if u.name.is_none() && (u.public || inside) {
                    for base in self.resolve(m, &u.path, true, guard) {
                        if let Res::Module(g) = base {
                            if g != m {
                                out.extend(self.lookup(g, name, m, ty, guard));
                            }
                        }
                    }
                }
            }
        }
        guard.remove(&(m, name.to_string()));
        out.sort();
        out.dedup();
        out
    }

    /// The module path of `f`'s first segment below its crate (`env` for
    /// `hirl::env::gym::batch`); `None` for a crate root.
    pub fn top(&self, f: usize) -> Option<&str> {
        self.files[f].module.first().map(String::as_str)
    }

    /// `anc` is `f`'s module or an ancestor of it, in the same crate.
    pub fn is_ancestor(&self, anc: usize, f: usize) -> bool {
        let (a, b) = (&self.files[anc], &self.files[f]);
        a.krate == b.krate && b.module.starts_with(&a.module)
    }

    /// `file:line` of an edge.
    pub fn at(&self, e: &Edge) -> String {
        format!("{}:{}", self.files[e.from].path.display(), e.line)
    }

    /// Node index by name.
    pub fn node(&self, name: &str) -> Option<usize> {
        self.files.iter().position(|f| f.name == name)
    }
}

/// The strongly connected components of more than one node, each as a
/// shortest cycle through its smallest node.
pub fn cycles(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut adj = vec![Vec::new(); n];
    for &(a, b) in edges {
        adj[a].push(b);
    }
    // Tarjan's algorithm, iterative.
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on = vec![false; n];
    let mut stack = Vec::new();
    let mut comps: Vec<Vec<usize>> = Vec::new();
    let mut next = 0;
    for s in 0..n {
        if index[s] != usize::MAX {
            continue;
        }
        let mut work = vec![(s, 0usize)];
        while let Some(&mut (v, ref mut i)) = work.last_mut() {
            if *i == 0 {
                index[v] = next;
                low[v] = next;
                next += 1;
                stack.push(v);
                on[v] = true;
            }
            if *i < adj[v].len() {
                let w = adj[v][*i];
                *i += 1;
                if index[w] == usize::MAX {
                    work.push((w, 0));
                } else if on[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(u, _)) = work.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                let mut comp = Vec::new();
                loop {
                    let w = stack.pop().unwrap();
                    on[w] = false;
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                if comp.len() > 1 {
                    comps.push(comp);
                }
            }
        }
    }
    comps
        .into_iter()
        .map(|comp| {
            let set: BTreeSet<usize> = comp.iter().copied().collect();
            let start = *set.first().unwrap();
            // Breadth-first search back to `start` inside the component.
            let mut prev = vec![usize::MAX; n];
            let mut queue = std::collections::VecDeque::from([start]);
            let mut end = None;
            'bfs: while let Some(v) = queue.pop_front() {
                for &w in &adj[v] {
                    if !set.contains(&w) {
                        continue;
                    }
                    if w == start {
                        end = Some(v);
                        break 'bfs;
                    }
                    if prev[w] == usize::MAX {
                        prev[w] = v;
                        queue.push_back(w);
                    }
                }
            }
            let mut path = vec![start];
            let mut v = end.unwrap();
            while v != start {
                path.push(v);
                v = prev[v];
            }
            path.push(start);
            let last = path.len() - 1;
            path[1..last].reverse();
            path
        })
        .collect()
}

//! The architecture of `docs/architecture.md`, checked so that it cannot regress:
//!
//! - `walker-sim`, the library beneath every front end, links no window or GPU crate, and
//!   the front end depends on it alone;
//! - no source file imports another that imports it back, directly or through others;
//! - inside `walker-control` the layers only import downward
//!   (gait ← controllers ← scenario ← stability ← design);
//! - every screenshot golden is registered in `screenshots/goldens.toml` (which
//!   `tests/screenshots.rs` renders) and listed in `screenshots/README.md`;
//! - the repository stands alone: every repository path a source, doc or asset cites exists
//!   (the rule is on [`every_cited_file_exists`]), and none points outside it.
//!
//! The import graph is read from the sources with a small scanner (paths after `crate::`,
//! `super::`, `self::` and a file's own child modules, `use` groups expanded) rather than by
//! `cargo-modules`, which would add a rust-analyzer build of several minutes to every CI run.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use walker_tests::repo;

/// The crates whose sources are checked, by folder.
const CRATES: &[&str] = &[
    "physics", "control", "twin", "sim", "app", "tests", "python",
];

/// `walker-control`'s layers, lowest first: a module may import its own layer and those below.
const CONTROL_LAYERS: &[&str] = &[
    "gait",
    "controllers",
    "scenario",
    "stability",
    "design",
    "feet",
    "running",
];

/// Crates a front end may link and the library must not.
const UI_CRATES: &[&str] = &["bevy", "winit", "wgpu", "egui", "naga"];

#[test]
fn walker_sim_links_no_window_or_gpu_crate() {
    assert_links_no_ui("walker-sim");
}

#[test]
fn the_python_package_links_no_window_or_gpu_crate() {
    assert_links_no_ui("walker-py");
}

fn assert_links_no_ui(package: &str) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .current_dir(repo())
        .args([
            "tree",
            "-p",
            package,
            "--edges",
            "normal,build",
            "--prefix",
            "none",
            "--offline",
        ])
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8(out.stdout).expect("utf-8");
    assert!(
        tree.lines().any(|l| l.starts_with("walker-control ")),
        "cargo tree does not list walker-control under {package}:\n{tree}"
    );
    let ui: BTreeSet<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| {
            UI_CRATES.iter().any(|p| {
                name == p
                    || name.starts_with(&format!("{p}_"))
                    || name.starts_with(&format!("{p}-"))
            })
        })
        .collect();
    assert!(ui.is_empty(), "{package} depends on {ui:?}");
}

#[test]
fn the_front_ends_depend_on_walker_sim_alone() {
    for front_end in ["app", "python"] {
        let path = repo().join(front_end).join("Cargo.toml");
        let manifest = std::fs::read_to_string(&path).expect("Cargo.toml");
        let ours: Vec<&str> = manifest
            .lines()
            .filter_map(|l| l.trim().split(['.', ' ', '=']).next())
            .filter(|name| name.starts_with("walker-"))
            .collect();
        assert_eq!(ours, ["walker-sim"], "{front_end} depends on {ours:?}");
    }
}

#[test]
fn no_source_file_imports_another_that_imports_it_back() {
    let graph = Graph::of_workspace();
    let cycles = graph.cycles();
    assert!(
        cycles.is_empty(),
        "import cycles:\n{}",
        cycles
            .iter()
            .map(|c| c.join(" -> "))
            .collect::<Vec<_>>()
            .join("\n")
    );
    // The scanner sees the imports it should (a check of the check).
    assert!(graph.imports("control/src/controllers/mpc.rs", "control/src/gait/hzd.rs"));
    assert!(graph.imports("app/src/viewer/panel.rs", "app/src/viewer/live.rs"));
}

#[test]
fn control_layers_import_only_downward() {
    let graph = Graph::of_workspace();
    let layer = |file: &str| {
        let rest = file.strip_prefix("control/src/")?;
        let first = rest.split('/').next()?.trim_end_matches(".rs");
        CONTROL_LAYERS.iter().position(|l| *l == first)
    };
    let mut upward = Vec::new();
    for (from, tos) in &graph.edges {
        let Some(a) = layer(from) else { continue };
        for to in tos {
            if let Some(b) = layer(to)
                && b > a
            {
                upward.push(format!(
                    "{from} ({}) imports {to} ({})",
                    CONTROL_LAYERS[a], CONTROL_LAYERS[b]
                ));
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
    assert!(layer("control/src/design/problem.rs") == Some(4));
}

/// The goldens' registry is the one list: every PNG in `screenshots/` is registered (so
/// `tests/screenshots.rs` renders it), every entry has its PNG and its scenario, and the
/// README's table is the one the registry generates.
#[test]
fn every_screenshot_golden_is_registered_listed_and_has_its_scenario() {
    let dir = repo().join("screenshots");
    let registry = walker_app::goldens::Registry::load(&repo()).expect("goldens.toml");
    let mut pngs = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("screenshots/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "png") {
            pngs.push(path.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    pngs.sort();
    let mut registered: Vec<String> = registry.golden.iter().map(|g| g.name.clone()).collect();
    registered.sort();
    assert_eq!(pngs, registered, "screenshots/*.png against goldens.toml");
    for g in &registry.golden {
        assert!(
            repo().join(&g.scenario).is_file(),
            "golden `{}`: no scenario {}",
            g.name,
            g.scenario.display()
        );
    }
    let readme = std::fs::read_to_string(dir.join("README.md")).expect("screenshots/README.md");
    assert_eq!(
        registry.with_table(&readme).unwrap(),
        readme,
        "screenshots/README.md's table is not the registry's"
    );
}

/// Files (relative to the repository) and the files each imports.
struct Graph {
    edges: BTreeMap<String, BTreeSet<String>>,
}

impl Graph {
    fn of_workspace() -> Graph {
        let root = repo();
        let mut edges = BTreeMap::new();
        for krate in CRATES {
            let src = root.join(krate).join("src");
            if !src.join("lib.rs").exists() {
                continue;
            }
            let modules = module_files(&src);
            for (path, file) in &modules {
                let text = std::fs::read_to_string(file).expect("source");
                let children: BTreeSet<String> = modules
                    .keys()
                    .filter(|p| p.len() == path.len() + 1 && p.starts_with(path))
                    .map(|p| p.last().unwrap().clone())
                    .collect();
                let targets: BTreeSet<String> = references(&strip_comments(&text), &children)
                    .into_iter()
                    .map(|r| {
                        let absolute = match r.base {
                            Base::Crate => r.segments,
                            Base::Super(n) => {
                                let keep = path.len().saturating_sub(n);
                                [&path[..keep], &r.segments[..]].concat()
                            }
                            Base::SelfModule => [&path[..], &r.segments[..]].concat(),
                        };
                        let mut k = absolute.len();
                        while !modules.contains_key(&absolute[..k]) {
                            k -= 1;
                        }
                        relative(&root, &modules[&absolute[..k]])
                    })
                    .filter(|t| *t != relative(&root, file))
                    .collect();
                edges.insert(relative(&root, file), targets);
            }
        }
        Graph { edges }
    }

    fn imports(&self, from: &str, to: &str) -> bool {
        self.edges.get(from).is_some_and(|t| t.contains(to))
    }

    /// Every strongly connected component of more than one file, as a cycle through it.
    fn cycles(&self) -> Vec<Vec<String>> {
        let nodes: Vec<&String> = self.edges.keys().collect();
        let reach = |from: &String| {
            let mut seen = BTreeSet::new();
            let mut stack = vec![from.clone()];
            while let Some(n) = stack.pop() {
                for t in self.edges.get(&n).into_iter().flatten() {
                    if seen.insert(t.clone()) {
                        stack.push(t.clone());
                    }
                }
            }
            seen
        };
        let reachable: BTreeMap<&String, BTreeSet<String>> =
            nodes.iter().map(|n| (*n, reach(n))).collect();
        let mut done = BTreeSet::new();
        let mut cycles = Vec::new();
        for n in &nodes {
            if done.contains(*n) || !reachable[n].contains(*n) {
                continue;
            }
            let component: Vec<String> = nodes
                .iter()
                .filter(|m| reachable[n].contains(**m) && reachable[*m].contains(*n))
                .map(|m| (*m).clone())
                .collect();
            done.extend(component.iter().cloned());
            cycles.push(component);
        }
        cycles
    }
}

fn relative(root: &Path, file: &Path) -> String {
    let root = root.canonicalize().expect("root");
    let file = file.canonicalize().expect("file");
    file.strip_prefix(&root)
        .expect("inside the repository")
        .to_string_lossy()
        .replace('\\', "/")
}

/// Module path → file, for a crate's `src/` (lib.rs is the root; main.rs is another crate).
fn module_files(src: &Path) -> BTreeMap<Vec<String>, PathBuf> {
    let mut out = BTreeMap::new();
    out.insert(Vec::new(), src.join("lib.rs"));
    let mut stack = vec![(src.to_path_buf(), Vec::<String>::new())];
    while let Some((dir, prefix)) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("source dir") {
            let path = entry.expect("entry").path();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                let module = [&prefix[..], std::slice::from_ref(&name)].concat();
                if path.join("mod.rs").exists() {
                    out.insert(module.clone(), path.join("mod.rs"));
                }
                stack.push((path, module));
            } else if path.extension().is_some_and(|e| e == "rs")
                && !(prefix.is_empty() && (name == "lib" || name == "main"))
                && name != "mod"
            {
                out.insert([&prefix[..], &[name]].concat(), path);
            }
        }
    }
    out
}

enum Base {
    Crate,
    /// `super::` this many times (an inline `mod tests` counts as the file itself).
    Super(usize),
    SelfModule,
}

struct Reference {
    base: Base,
    segments: Vec<String>,
}

/// Source without comments and string literals (a path in a string is not an import).
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < b.len() {
        if b[i] == '/' && b.get(i + 1) == Some(&'/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if b[i] == '/' && b.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == '\'' && b.get(i + 2) == Some(&'\'') {
            // A char literal such as '{' (lifetimes have no closing quote).
            i += 3;
        } else if b[i] == '\'' && b.get(i + 1) == Some(&'\\') {
            i += 2;
            while i < b.len() && b[i] != '\'' {
                i += 1;
            }
            i += 1;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The module paths a file refers to: `crate::a::b`, `super::x`, `self::y`, `child::z`, with
/// `use` groups (`crate::{a, b::{c, d}}`) expanded.
fn references(text: &str, children: &BTreeSet<String>) -> Vec<Reference> {
    let chars: Vec<char> = text.chars().collect();
    let mut refs = Vec::new();
    // Brace depths at which inline `mod name {` blocks opened.
    let mut inline_mods: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    let mut last_word = String::new();
    let mut pending_mod = false;
    while i < chars.len() {
        let c = chars[i];
        if c == '{' {
            depth += 1;
            if pending_mod {
                inline_mods.push(depth);
                pending_mod = false;
            }
            i += 1;
            continue;
        }
        if c == '}' {
            if inline_mods.last() == Some(&depth) {
                inline_mods.pop();
            }
            depth = depth.saturating_sub(1);
            i += 1;
            continue;
        }
        if c == ';' {
            pending_mod = false;
        }
        if !is_ident(c) || (i > 0 && (is_ident(chars[i - 1]) || chars[i - 1] == ':')) {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && is_ident(chars[i]) {
            i += 1;
        }
        let word: String = chars[start..i].iter().collect();
        if last_word == "mod" {
            pending_mod = true;
        }
        last_word = word.clone();
        let followed_by_path = chars.get(i) == Some(&':') && chars.get(i + 1) == Some(&':');
        if !followed_by_path {
            continue;
        }
        let base = match word.as_str() {
            "crate" => Base::Crate,
            "self" => Base::SelfModule,
            "super" => {
                let mut n = 1;
                let mut j = i + 2;
                while chars[j..].starts_with(&['s', 'u', 'p', 'e', 'r', ':', ':']) {
                    n += 1;
                    j += 7;
                }
                i = j - 2;
                // Inside an inline module, the first `super` is the file itself.
                if inline_mods.is_empty() {
                    Base::Super(n)
                } else if n == 1 {
                    Base::SelfModule
                } else {
                    Base::Super(n - 1)
                }
            }
            w if children.contains(w) && inline_mods.is_empty() => {
                refs.push(Reference {
                    base: Base::SelfModule,
                    segments: vec![w.to_string()],
                });
                continue;
            }
            _ => continue,
        };
        i += 2;
        let mut trees = Vec::new();
        parse_tree(&chars, &mut i, &mut Vec::new(), &mut trees);
        for segments in trees {
            refs.push(Reference {
                base: match base {
                    Base::Crate => Base::Crate,
                    Base::Super(n) => Base::Super(n),
                    Base::SelfModule => Base::SelfModule,
                },
                segments,
            });
        }
    }
    refs
}

/// Parses a use tree at `chars[*i..]` (after a `::`), pushing every full path.
fn parse_tree(chars: &[char], i: &mut usize, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let skip_ws = |i: &mut usize| {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
    };
    skip_ws(i);
    if chars.get(*i) == Some(&'{') {
        *i += 1;
        loop {
            skip_ws(i);
            match chars.get(*i) {
                Some('}') => {
                    *i += 1;
                    return;
                }
                Some(',') => *i += 1,
                None => return,
                _ => {
                    let before = *i;
                    parse_tree(chars, i, &mut prefix.clone(), out);
                    if *i == before {
                        *i += 1;
                    }
                }
            }
        }
    }
    let start = *i;
    while *i < chars.len() && is_ident(chars[*i]) {
        *i += 1;
    }
    if *i == start {
        out.push(prefix.clone());
        return;
    }
    prefix.push(chars[start..*i].iter().collect());
    if chars.get(*i) == Some(&':') && chars.get(*i + 1) == Some(&':') {
        *i += 2;
        parse_tree(chars, i, prefix, out);
    } else {
        out.push(prefix.clone());
    }
}

/// Paths that look like citations but name what a command or a test writes, not a file of
/// the repository (each with its reason).
const NOT_CITATIONS: &[(&str, &str)] = &[
    (
        "screenshots/failures",
        "tests/screenshots.rs writes a mismatch there",
    ),
    (
        "screenshots/my-fall.png",
        "the worked example of `walker golden add`",
    ),
    (
        "assets/scenarios/my-fall.toml",
        "the worked example of `walker golden add`",
    ),
    (
        "control/src/design/problem.rs",
        "a module path the layer test classifies",
    ),
];

/// The repository stands alone: every repository path that a source, doc, asset or script
/// cites exists, every relative markdown link resolves, and nothing points outside the
/// repository to the notes the project was specified with.
///
/// The rule, precisely. Files: every `.rs`, `.md`, `.toml`, `.py`, `.pyi`, `.sh`, `.yaml`
/// and `Dockerfile` under the root, outside hidden folders and `target/`. A **cited path** is
/// a maximal run of `[A-Za-z0-9_./-]` that is not preceded by one of those characters and
/// begins with a top-level folder of the repository and `/` (`docs/model.md`,
/// `assets/scenarios/`); a trailing `.` or `,` is punctuation. It is a template, not a
/// citation, when the character after it is `{`, `<`, `*` or `[` (`hzd-{v}.json`) or when a
/// component is an upper-case placeholder (`NAME.png`, `DIR`); [`NOT_CITATIONS`] lists the
/// few others. It is taken from the repository root. A **markdown link** is `](target)` in a
/// `.md` file, where the target has no scheme (`https:`) and is not only an `#anchor`; it is
/// taken from the linking file's folder, without its `#anchor`.
#[test]
fn every_cited_file_exists() {
    let root = repo();
    let tops: Vec<String> = std::fs::read_dir(&root)
        .expect("root")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && n != "target")
        .collect();
    let outside = ["..", "/shared"].concat();
    let mut missing = Vec::new();
    let mut checked = 0;
    for file in cited_sources(&root) {
        let text = std::fs::read_to_string(&file).unwrap_or_default();
        let name = relative(&root, &file);
        if text.contains(&outside) {
            missing.push(format!(
                "{name}: cites `{outside}/...`, outside the repository"
            ));
        }
        for path in cited_paths(&text, &tops) {
            checked += 1;
            let listed = NOT_CITATIONS
                .iter()
                .any(|(p, _)| *p == path.trim_end_matches('/'));
            if !root.join(&path).exists() && !listed {
                missing.push(format!("{name}: cites {path}"));
            }
        }
        if name.ends_with(".md") {
            for target in markdown_links(&text) {
                checked += 1;
                if !file.parent().unwrap().join(&target).exists() {
                    missing.push(format!("{name}: links to {target}"));
                }
            }
        }
    }
    assert!(
        checked > 500,
        "only {checked} citations found: is the scanner blind?"
    );
    assert!(missing.is_empty(), "{}", missing.join("\n"));
    println!("{checked} citations checked");
}

/// The files [`every_cited_file_exists`] reads.
fn cited_sources(root: &Path) -> Vec<PathBuf> {
    const EXTENSIONS: &[&str] = &["rs", "md", "toml", "py", "pyi", "sh", "yaml"];
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("folder") {
            let path = entry.expect("entry").path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                if !name.starts_with('.') && name != "target" && name != "__pycache__" {
                    stack.push(path);
                }
            } else if name == "Dockerfile"
                || path
                    .extension()
                    .is_some_and(|e| EXTENSIONS.contains(&e.to_string_lossy().as_ref()))
            {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The repository paths `text` cites (the rule of [`every_cited_file_exists`]).
fn cited_paths(text: &str, tops: &[String]) -> Vec<String> {
    let is_path = |c: char| c.is_ascii_alphanumeric() || "_./-".contains(c);
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        if !is_path(chars[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && is_path(chars[i]) {
            i += 1;
        }
        let run: String = chars[start..i].iter().collect();
        let run = run.trim_end_matches(['.', ',']);
        let template = chars.get(i).is_some_and(|c| "{<*[".contains(*c));
        let placeholder = run.split('/').any(|c| {
            let stem = c.split('.').next().unwrap_or("");
            !stem.is_empty() && stem.chars().all(|ch| ch.is_ascii_uppercase() || ch == '_')
        });
        let cites = tops
            .iter()
            .any(|t| run.len() > t.len() + 1 && run.starts_with(&format!("{t}/")));
        if cites && !template && !placeholder {
            out.push(run.to_string());
        }
    }
    out
}

/// The relative targets of the markdown links `](target)` in `text`, without anchors.
fn markdown_links(text: &str) -> Vec<String> {
    text.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .filter(|t| !t.contains(char::is_whitespace) && !t.is_empty())
        .filter(|t| !t.starts_with('#') && !t.contains(':'))
        .map(|t| t.split('#').next().unwrap().to_string())
        .collect()
}

#[test]
fn the_citation_scanner_finds_paths_and_skips_templates() {
    let tops = ["docs".to_string(), "assets".to_string()];
    let text = "see `docs/model.md`, assets/gaits/ and docs/cli.md. Not ../docs/y.md, \
                assets/gaits/hzd-{v}.json, screenshots/NAME.png, docs/NAME.md, mydocs/z.md";
    assert_eq!(
        cited_paths(text, &tops),
        ["docs/model.md", "assets/gaits/", "docs/cli.md"]
    );
    let md = "[a](model.md) [b](../README.md#top) [c](https://x.org/a) [d](#here) [e](x.md \"t\")";
    assert_eq!(markdown_links(md), ["model.md", "../README.md"]);
}

//! Issue 24: data flows one way (ARCHITECTURE.md). The edges allowed between the
//! library's top-level modules are written down once, here, each module after every
//! module it may use, so the allowed graph has no circle; any other `crate::…` path in a
//! module's code fails, and so does a circle among the files of one module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module of the library and the modules it may use, lowest first.
const ALLOWED: &[(&str, &[&str])] = &[
    ("math", &[]),
    ("det", &[]),
    ("rng", &[]),
    ("config", &[]),
    ("grid", &[]),
    ("sensors", &["config", "math"]),
    ("io", &["config", "grid", "math", "sensors"]),
    ("speech", &["io", "math", "rng"]),
    ("lexicon", &["config", "det", "io", "math", "rng", "speech"]),
    (
        "concepts",
        &["config", "det", "lexicon", "math", "rng", "speech"],
    ),
    ("session", &["grid", "io", "math", "sensors", "speech"]),
    (
        "sim",
        &[
            "config", "grid", "math", "rng", "sensors", "session", "speech",
        ],
    ),
    (
        "slam",
        &["config", "grid", "io", "math", "rng", "sensors", "session"],
    ),
    (
        "engine",
        &[
            "concepts", "config", "det", "lexicon", "math", "rng", "sensors", "session", "slam",
            "speech",
        ],
    ),
    (
        "eval",
        &[
            "concepts", "det", "engine", "grid", "io", "lexicon", "math", "rng", "session",
            "speech",
        ],
    ),
    (
        "report",
        &[
            "concepts", "det", "engine", "eval", "io", "lexicon", "math", "rng", "session",
            "speech",
        ],
    ),
    ("render", &["engine", "grid", "io", "math", "report", "sim"]),
    (
        "nav",
        &[
            "eval", "grid", "io", "math", "rng", "sensors", "sim", "slam",
        ],
    ),
    (
        "experiment",
        &[
            "concepts", "config", "engine", "eval", "io", "lexicon", "math", "nav", "render",
            "report", "rng", "sensors", "session", "sim", "slam", "speech",
        ],
    ),
];

/// The `.rs` files under `dir`, sorted.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
    files.sort();
    files
}

/// Per line of code (comments skipped), the identifiers following `prefix` (`crate::`).
fn paths_after(text: &str, prefix: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find(prefix) {
            let after = &rest[at + prefix.len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let boundary =
                at == 0 || !rest[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_');
            if boundary && !name.is_empty() {
                found.push((n + 1, name));
            }
            rest = after;
        }
    }
    found
}

/// The top-level module a file of `src/` belongs to (`src/sim/world.rs` → `sim`).
fn module_of(file: &Path) -> Option<String> {
    let relative = file.strip_prefix("src").ok()?;
    let first = relative.components().next()?.as_os_str().to_str()?;
    Some(first.trim_end_matches(".rs").to_string())
}

#[test]
fn the_allowed_edges_form_layers() {
    let mut earlier: BTreeSet<&str> = BTreeSet::new();
    for (module, uses) in ALLOWED {
        for used in *uses {
            assert!(
                earlier.contains(used),
                "{module} may use {used}, which is not listed before it"
            );
        }
        assert!(earlier.insert(module), "{module} is listed twice");
    }
    // Every library module is listed (the CLI, `main` and `lib` stand above them all).
    for file in sources(Path::new("src")) {
        let module = module_of(&file).unwrap();
        if !["cli", "main", "lib"].contains(&module.as_str()) {
            assert!(
                earlier.contains(module.as_str()),
                "{module} is not in ALLOWED"
            );
        }
    }
}

#[test]
fn no_module_uses_one_it_may_not() {
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let mut violations = Vec::new();
    for file in sources(Path::new("src")) {
        let module = module_of(&file).unwrap();
        let Some(uses) = allowed.get(module.as_str()) else {
            continue;
        };
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, used) in paths_after(&text, "crate::") {
            if used != module && !uses.contains(&used.as_str()) {
                violations.push(format!(
                    "{}:{line}: {module} uses crate::{used} (it may use {uses:?})",
                    file.display()
                ));
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_files_of_a_module_do_not_use_each_other_in_a_circle() {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir("src")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for dir in dirs {
        let module = dir.file_name().unwrap().to_str().unwrap().to_string();
        // Per file (its `mod.rs` re-exports the others and is left out), the files of
        // the same module it names through `super::` or `crate::{module}::`.
        let stem = |p: &Path| p.file_stem().unwrap().to_str().unwrap().to_string();
        let files: BTreeSet<String> = sources(&dir)
            .iter()
            .map(|p| stem(p))
            .filter(|s| s != "mod")
            .collect();
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for path in sources(&dir) {
            let from = stem(&path);
            if from == "mod" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let own = format!("crate::{module}::");
            let named = paths_after(&text, "super::")
                .into_iter()
                .chain(paths_after(&text, &own));
            let targets = edges.entry(from.clone()).or_default();
            for (_, to) in named {
                if to != from && files.contains(&to) {
                    targets.insert(to);
                }
            }
        }
        // Depth-first search for a back edge.
        fn visit(
            node: &str,
            edges: &BTreeMap<String, BTreeSet<String>>,
            path: &mut Vec<String>,
            done: &mut BTreeSet<String>,
        ) -> Option<Vec<String>> {
            if let Some(at) = path.iter().position(|n| n == node) {
                let mut circle = path[at..].to_vec();
                circle.push(node.to_string());
                return Some(circle);
            }
            if done.contains(node) {
                return None;
            }
            path.push(node.to_string());
            for next in edges.get(node).into_iter().flatten() {
                if let Some(circle) = visit(next, edges, path, done) {
                    return Some(circle);
                }
            }
            path.pop();
            done.insert(node.to_string());
            None
        }
        let mut done = BTreeSet::new();
        for file in &files {
            let circle = visit(file, &edges, &mut Vec::new(), &mut done);
            assert!(
                circle.is_none(),
                "src/{module}: {}",
                circle.unwrap_or_default().join(" → ")
            );
        }
    }
}

#[test]
fn a_new_upward_edge_is_caught() {
    // The scanner the tests above rely on: paths in code count, comments do not.
    let text =
        "use crate::sim::World; // crate::engine\n/// [`crate::eval`]\nlet x = crate::slam::run();";
    let found: Vec<String> = paths_after(text, "crate::")
        .into_iter()
        .map(|p| p.1)
        .collect();
    assert_eq!(found, ["sim", "slam"]);
    assert_eq!(paths_after("mycrate::x", "crate::"), []);
}

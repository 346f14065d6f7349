//! The layout of the core holds: no file of `crates/core/src` takes part in a cycle of
//! imports. A file imports another when it names a path into it (`use crate::…`,
//! `use super::…`, or a path written inline in code); a `mod` declaration is not an
//! import. Every path resolves to the deepest module file it names, so an import through
//! a re-export (`crate::Error` through `lib.rs`, `crate::control::Task` through
//! `control/mod.rs`) is an import of the re-exporting file, and counts. Unit-test modules
//! are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A crate's module files by module path (`[]` is `lib.rs`).
struct Crate {
    root: PathBuf,
    modules: BTreeMap<Vec<String>, PathBuf>,
}

impl Crate {
    fn read(root: &Path) -> Self {
        let mut modules = BTreeMap::new();
        let mut stack = vec![root.to_path_buf()];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.extension().is_some_and(|e| e == "rs") {
                    modules.insert(module_path(root, &path), path);
                }
            }
        }
        Self {
            root: root.to_path_buf(),
            modules,
        }
    }

    /// The deepest module file named by `segments`, read from module `base`.
    fn resolve(&self, mut base: Vec<String>, segments: &[&str]) -> Vec<String> {
        for s in segments {
            let mut next = base.clone();
            next.push(s.to_string());
            if !self.modules.contains_key(&next) {
                break;
            }
            base = next;
        }
        base
    }

    fn name(&self, module: &[String]) -> String {
        let p = &self.modules[module];
        p.strip_prefix(&self.root).unwrap().display().to_string()
    }
}

fn module_path(root: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(root).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    match last.as_str() {
        "lib.rs" | "main.rs" | "mod.rs" => {}
        other => parts.push(other.trim_end_matches(".rs").to_string()),
    }
    parts
}

/// Expands `a::{b, c::{d, e}}` into `a::b`, `a::c::d`, `a::c::e`.
fn expand(tree: &str) -> Vec<String> {
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let Some(open) = tree.find('{') else {
        return vec![tree];
    };
    let (prefix, inner) = (&tree[..open], &tree[open + 1..tree.len() - 1]);
    let mut items = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    items.push(&inner[start..]);
    items
        .into_iter()
        .filter(|s| !s.is_empty())
        .flat_map(|s| expand(s).into_iter().map(move |e| format!("{prefix}{e}")))
        .collect()
}

/// The paths a file names: `(in an inline module, path)` for every `use` item and every
/// inline `crate::…` / `super::…` path, comments left out.
fn named_paths(source: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    let mut inline = false;
    let mut test_module = false;
    let mut cfg_test = false;
    let mut statement: Option<(bool, String)> = None;
    for line in source.lines() {
        let code = line.split("//").next().unwrap_or("");
        if !line.starts_with(' ') && line.contains("mod ") && line.trim_end().ends_with('{') {
            inline = true;
            test_module = cfg_test;
        } else if line == "}" {
            inline = false;
            test_module = false;
        }
        // Unit tests (`#[cfg(test)] mod tests { … }`) are left out: they may compare a
        // kernel with its twin, which the library's own structure does not.
        cfg_test = line.starts_with("#[cfg(") && line.contains("test");
        if test_module {
            continue;
        }
        let trimmed = code.trim_start();
        if statement.is_none() {
            for lead in ["pub(crate) use ", "pub(super) use ", "pub use ", "use "] {
                if let Some(rest) = trimmed.strip_prefix(lead) {
                    statement = Some((inline, rest.to_string()));
                    break;
                }
            }
            if statement.is_none() {
                for key in ["crate::", "super::"] {
                    let mut at = 0;
                    while let Some(i) = code[at..].find(key) {
                        let start = at + i;
                        let before = code[..start].chars().next_back();
                        let path: String = code[start..]
                            .chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                            .collect();
                        if !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                            out.push((inline, path.clone()));
                        }
                        at = start + path.len().max(1);
                    }
                }
                continue;
            }
        } else if let Some((_, s)) = statement.as_mut() {
            s.push_str(trimmed);
        }
        if let Some((inl, s)) = statement.take() {
            match s.find(';') {
                Some(end) => {
                    for p in expand(&s[..end]) {
                        out.push((inl, p));
                    }
                }
                None => statement = Some((inl, s)),
            }
        }
    }
    out
}

/// The import graph: file → the files it imports.
fn graph(krate: &Crate) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut edges: BTreeMap<_, BTreeSet<_>> = BTreeMap::new();
    for (module, path) in &krate.modules {
        let source = std::fs::read_to_string(path).unwrap();
        let targets = edges.entry(module.clone()).or_default();
        for (inline, p) in named_paths(&source) {
            let segments: Vec<&str> = p.split("::").filter(|s| !s.is_empty()).collect();
            let (base, rest) = match segments.first() {
                Some(&"crate") => (vec![], &segments[1..]),
                Some(&"super") => {
                    // `super` of an inline module is the file's own module; of a file,
                    // its parent (a `mod.rs`'s parent folder module).
                    let mut m = module.clone();
                    let mut rest = &segments[..];
                    if inline {
                        rest = &rest[1..];
                    }
                    while rest.first() == Some(&"super") {
                        m.pop();
                        rest = &rest[1..];
                    }
                    (m, rest)
                }
                Some(first) => {
                    // A path from a child module of this file (`pub use task::Task;`),
                    // else an external crate or a local item.
                    let mut child = module.clone();
                    child.push(first.to_string());
                    if inline || !krate.modules.contains_key(&child) {
                        continue;
                    }
                    (module.clone(), &segments[..])
                }
                None => continue,
            };
            let target = krate.resolve(base, rest);
            if &target != module {
                targets.insert(target);
            }
        }
    }
    edges
}

/// Every cycle's files (the strongly connected components with more than one file).
fn cycles(edges: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<Vec<Vec<String>>> {
    // Two files are in one cycle when each reaches the other.
    let reach = |from: &Vec<String>| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for m in edges.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    stack.push(m.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<_, _> = edges.keys().map(|k| (k.clone(), reach(k))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for k in edges.keys() {
        if done.contains(k) || !reaches[k].contains(k) {
            continue;
        }
        let comp: Vec<_> = edges
            .keys()
            .filter(|m| reaches[k].contains(*m) && reaches[*m].contains(k))
            .cloned()
            .collect();
        done.extend(comp.iter().cloned());
        out.push(comp);
    }
    out
}

fn check(crate_src: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(crate_src);
    let krate = Crate::read(&root);
    assert!(
        krate.modules.len() > 1,
        "no modules under {}",
        root.display()
    );
    let edges = graph(&krate);
    let found = cycles(&edges);
    let report: Vec<String> = found
        .iter()
        .map(|c| {
            let files: Vec<String> = c.iter().map(|m| krate.name(m)).collect();
            let arrows: Vec<String> = c
                .iter()
                .flat_map(|a| {
                    edges[a]
                        .iter()
                        .filter(|b| c.contains(b))
                        .map(|b| format!("{} -> {}", krate.name(a), krate.name(b)))
                        .collect::<Vec<_>>()
                })
                .collect();
            format!("[{}]: {}", files.join(", "), arrows.join("; "))
        })
        .collect();
    assert!(
        report.is_empty(),
        "import cycles in {crate_src}:\n{}",
        report.join("\n")
    );
}

#[test]
fn the_core_has_no_import_cycle() {
    check("crates/core/src");
}

/// The checker itself finds a cycle, and an import through a re-export.
#[test]
fn the_checker_sees_cycles() {
    let dir = std::env::temp_dir().join(format!("opspace-house-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("b")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a;\nmod b;\npub use a::X;\n").unwrap();
    std::fs::write(src.join("a.rs"), "use crate::b::c::Y;\npub struct X;\n").unwrap();
    std::fs::write(src.join("b/mod.rs"), "pub mod c;\n").unwrap();
    std::fs::write(
        src.join("b/c.rs"),
        "pub struct Y;\nfn f() -> crate::X { crate::X }\n",
    )
    .unwrap();
    let krate = Crate::read(&src);
    let found = cycles(&graph(&krate));
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(found.len(), 1, "{:?}", found);
    assert_eq!(found[0].len(), 3, "lib.rs, a.rs and b/c.rs: {:?}", found[0]);
}

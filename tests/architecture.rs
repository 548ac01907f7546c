//! The layers hold: within each of talus's crates, the modules import one
//! another without a circle (the crates themselves cannot: cargo refuses a
//! dependency cycle, and a crate names only those below it in its
//! Cargo.toml). Read from the source tree, the way ARCHITECTURE.md draws
//! it: module A imports B when A's code (tests left out) names `crate::B`,
//! or `super::B` from a file at the crate's top.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crates, bottom layer first, with their source folders.
const CRATES: [(&str, &str); 4] = [
    ("talus_solver", "crates/solver/src"),
    ("talus_sim", "crates/sim/src"),
    ("talus_gpu", "crates/gpu/src"),
    ("talus", "src"),
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a file under `root`: `a/b.rs` and `a/b/mod.rs` are
/// `[a, b]`; lib.rs and main.rs the crate's root, `[]`.
fn module_of(root: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The identifiers that follow each `prefix` in `text` (`crate::x` gives x).
fn names_after<'a>(text: &'a str, prefix: &str) -> Vec<&'a str> {
    text.match_indices(prefix)
        .filter(|(at, _)| {
            // `super::` inside `crate::a::super::` is not a start.
            text[..*at]
                .chars()
                .next_back()
                .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':'))
        })
        .map(|(at, _)| {
            let rest = &text[at + prefix.len()..];
            let end = rest
                .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .filter(|name| !name.is_empty())
        .collect()
}

/// Which top modules each top module of the crate in `src` imports.
fn imports(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let module = module_of(src, &file);
        let Some(top) = module.first() else { continue };
        let text = std::fs::read_to_string(&file).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let mut named = names_after(code, "crate::");
        if module.len() == 1 {
            named.extend(names_after(code, "super::"));
        }
        let entry = edges.entry(top.clone()).or_default();
        entry.extend(
            named
                .into_iter()
                .filter(|n| {
                    src.join(format!("{n}.rs")).is_file() || src.join(n).join("mod.rs").is_file()
                })
                .map(str::to_string),
        );
        entry.remove(top);
    }
    edges
}

/// A circle through `from`, if there is one: the path back to it.
fn circle_through(edges: &BTreeMap<String, BTreeSet<String>>, from: &str) -> Option<Vec<String>> {
    let mut stack = vec![(from.to_string(), vec![from.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((at, path)) = stack.pop() {
        for next in edges.get(&at).into_iter().flatten() {
            if next == from {
                let mut circle = path.clone();
                circle.push(from.to_string());
                return Some(circle);
            }
            if seen.insert(next.clone()) {
                let mut longer = path.clone();
                longer.push(next.clone());
                stack.push((next.clone(), longer));
            }
        }
    }
    None
}

#[test]
fn no_module_of_a_crate_imports_in_a_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut circles = Vec::new();
    let mut modules = 0;
    for (name, dir) in CRATES {
        let edges = imports(&root.join(dir));
        modules += edges.len();
        for module in edges.keys() {
            if let Some(circle) = circle_through(&edges, module) {
                circles.push(format!("{name}: {}", circle.join(" -> ")));
            }
        }
    }
    assert!(modules > 30, "the tree was read: {modules} modules");
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}

#[test]
fn no_crate_names_a_crate_above_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut upward = Vec::new();
    for (layer, (name, dir)) in CRATES.iter().enumerate() {
        let mut files = Vec::new();
        rust_files(&root.join(dir), &mut files);
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for (above, _) in &CRATES[layer..] {
                if *above != "talus" && text.contains(&format!("{above}::")) && above != name {
                    upward.push(format!("{}: {above}", file.display()));
                }
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

/// The reading finds a circle where there is one.
#[test]
fn a_circle_is_found() {
    let edges: BTreeMap<String, BTreeSet<String>> = [("a", "b"), ("b", "c"), ("c", "a")]
        .into_iter()
        .map(|(x, y)| (x.to_string(), BTreeSet::from([y.to_string()])))
        .collect();
    assert_eq!(
        circle_through(&edges, "a").unwrap(),
        ["a", "b", "c", "a"].map(String::from)
    );
    assert_eq!(
        names_after(
            "use crate::space::Real; x::super::y; super::kernel",
            "super::"
        ),
        ["kernel"]
    );
}

//! The library's folders form layers: the validity layer and everything below it know nothing
//! of the planners, and no two folders depend on each other (ARCHITECTURE.md). Read from the
//! source: every `crate::FOLDER` path outside comments is a dependency of its file's folder.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The folders below the manipulation planners, which must never name them.
const BELOW_THE_PLANNERS: [&str; 8] =
    ["path", "collision", "kinematics", "geometry", "grasp", "config", "contact", "planner"];

/// Each top-level module of crates/dexcore/src and the modules its files name.
fn dependencies() -> BTreeMap<String, BTreeSet<String>> {
    let src = crate::common::root().join("crates/dexcore/src");
    let mut deps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("source folder") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let module = top_module(&src, &path);
                let named = deps.entry(module.clone()).or_default();
                named.extend(named_modules(&std::fs::read_to_string(&path).expect("source")));
                named.remove(&module);
            }
        }
    }
    deps
}

/// `geometry` for `src/geometry/mesh/obj.rs`, `bench` for `src/bench.rs`.
fn top_module(src: &Path, file: &Path) -> String {
    let relative = file.strip_prefix(src).expect("under src");
    let first = relative.components().next().expect("a component").as_os_str().to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// The modules named as `crate::NAME` in `text`, line comments left out.
fn named_modules(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            let name: String = rest.chars().take_while(|c| c.is_ascii_lowercase() || *c == '_').collect();
            let preceded_by_ident = code[..i].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_');
            if !name.is_empty() && !preceded_by_ident {
                out.insert(name);
            }
        }
    }
    out
}

#[test]
fn nothing_below_the_planners_names_them() {
    let deps = dependencies();
    for folder in BELOW_THE_PLANNERS {
        let named = deps.get(folder).unwrap_or_else(|| panic!("no module `{folder}`"));
        assert!(!named.contains("manipulation"), "`{folder}` names `manipulation`: {named:?}");
    }
}

#[test]
fn no_two_modules_depend_on_each_other() {
    let deps = dependencies();
    assert!(deps.len() > 10, "{} modules read", deps.len());
    for (a, named) in &deps {
        for b in named {
            let back = deps.get(b).is_some_and(|n| n.contains(a));
            assert!(!back, "`{a}` and `{b}` name each other");
        }
    }
}

#[test]
fn the_reader_finds_paths_and_skips_comments() {
    let text = "use crate::path::{World};\n// crate::manipulation is not named here\nlet x = \
                my_crate::scene::Scene; crate::geometry::Surface::new();";
    let named: Vec<String> = named_modules(text).into_iter().collect();
    assert_eq!(named, ["geometry", "path"]);
}

//! The top-level modules of each layered crate (fmi2, the master, the controller) form no
//! circle: every `src/**/*.rs` (its library code: the `#[cfg(test)]` items and comments left
//! out) is read for `crate::a::…` and `super::…` references (`super::` resolved relative to the
//! file), each counted as an edge from the file's top-level module to the top-level module `a`
//! it names, and the graph of those edges must be acyclic, with each crate's bottom layer
//! importing nothing of the crate.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The `.rs` files under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a file under `src` (`a/b.rs` → `[a, b]`, `a/mod.rs` → `[a]`, `lib.rs`
/// → `[]`).
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let mut parts: Vec<String> = file
        .strip_prefix(src)
        .unwrap()
        .with_extension("")
        .iter()
        .map(|p| p.to_str().unwrap().to_owned())
        .collect();
    if parts
        .last()
        .is_some_and(|p| p == "mod" || p == "lib" || p == "main")
    {
        parts.pop();
    }
    parts
}

/// The library code of a file: its `#[cfg(test)]` items and line comments left out.
fn library_code(text: &str) -> String {
    let mut code = String::new();
    // Inside a `#[cfg(test)]` item: the depth of its braces, once one opened.
    let mut skipping: Option<Option<usize>> = None;
    for line in text.lines() {
        let line = match line.find("//") {
            Some(at) => &line[..at],
            None => line,
        };
        if line.trim_start().starts_with("#[cfg(test)]") {
            skipping = Some(None);
            continue;
        }
        if let Some(depth) = skipping {
            let mut depth = depth;
            for c in line.chars() {
                match c {
                    '{' => depth = Some(depth.unwrap_or(0) + 1),
                    '}' => depth = depth.map(|d| d - 1),
                    _ => {}
                }
            }
            let ended = depth == Some(0) || (depth.is_none() && line.trim_end().ends_with(';'));
            skipping = if ended { None } else { Some(depth) };
            continue;
        }
        code.push_str(line);
        code.push('\n');
    }
    code
}

fn ident(text: &str) -> String {
    text.chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// The heads of the items of a `{a, b::C, d::{e, f}}` group that starts `text` (after `{`).
fn group_heads(text: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut item_start = true;
    for (at, c) in text.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => item_start = true,
            c if c.is_whitespace() => {}
            _ if item_start && depth == 0 => {
                heads.push(ident(&text[at..]));
                item_start = false;
            }
            _ => {}
        }
    }
    heads
}

/// Top-level module → the other top-level modules of the crate its library code names.
fn module_graph(krate: &str) -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(krate)
        .join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in &files {
        let path = module_path(&src, file);
        if let Some(top) = path.first() {
            graph.entry(top.clone()).or_default();
        }
    }
    for file in &files {
        let path = module_path(&src, file);
        let Some(top) = path.first() else { continue };
        let code = library_code(&fs::read_to_string(file).unwrap());
        let mut targets = Vec::new();
        for (at, _) in code
            .match_indices("crate::")
            .chain(code.match_indices("super::"))
        {
            let before = code[..at].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue; // `x::super::` or part of a longer name; `$crate::` is counted
            }
            // The module the path starts from, and the rest.
            let mut base: Vec<String> = Vec::new();
            let mut rest = &code[at..];
            if let Some(r) = rest.strip_prefix("crate::") {
                rest = r;
            } else {
                base = path.clone();
                while let Some(r) = rest.strip_prefix("super::") {
                    base.pop();
                    rest = r;
                }
            }
            if let Some(first) = base.first() {
                targets.push(first.clone());
            } else if let Some(group) = rest.strip_prefix('{') {
                targets.extend(group_heads(group));
            } else {
                targets.push(ident(rest));
            }
        }
        let deps = graph.get_mut(top).unwrap();
        for target in targets {
            if &target != top && ["self", "super"].iter().all(|s| *s != target) {
                deps.insert(target);
            }
        }
    }
    let names: BTreeSet<String> = graph.keys().cloned().collect();
    for deps in graph.values_mut() {
        deps.retain(|d| names.contains(d));
    }
    graph
}
/// A circle of the graph, if there is one (depth-first search with colours).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        done: &mut BTreeSet<String>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|n| n == node) {
            let mut cycle = path[at..].to_vec();
            cycle.push(node.to_owned());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_owned());
        for next in &graph[node] {
            if let Some(cycle) = visit(next, graph, done, path) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(node.to_owned());
        None
    }
    let mut done = BTreeSet::new();
    for node in graph.keys() {
        if let Some(cycle) = visit(node, graph, &mut done, &mut Vec::new()) {
            return Some(cycle);
        }
    }
    None
}

/// The crates whose modules are layered.
const CRATES: [&str; 3] = ["fmi2", "master", "fmu-controller"];

#[test]
fn the_modules_form_no_circle() {
    for krate in CRATES {
        let graph = module_graph(krate);
        if let Some(cycle) = find_cycle(&graph) {
            panic!("{krate}: module circle: {}", cycle.join(" → "));
        }
    }
}

fn assert_bottom(graph: &BTreeMap<String, BTreeSet<String>>, krate: &str, bottom: &[&str]) {
    for m in bottom {
        assert!(graph[*m].is_empty(), "{krate}: {m} imports {:?}", graph[*m]);
    }
}

#[test]
fn the_bottom_layers_import_nothing_of_their_crate() {
    let fmi2 = module_graph("fmi2");
    assert_bottom(&fmi2, "fmi2", &["types", "state", "uri"]);
    assert!(!fmi2["model_description"].contains("xml"));

    let master = module_graph("master");
    assert_bottom(
        &master,
        "master",
        &[
            "integrator",
            "value",
            "probe",
            "interrupt",
            "pool",
            "xml_attrs",
        ],
    );
    // The errors sit just above: they name the typed errors of the importer, the solver and
    // the values, never the system or the algorithm.
    let error: Vec<&str> = master["error"].iter().map(String::as_str).collect();
    assert_eq!(error, ["import", "integrator", "value"]);
    assert!(!master["section"].contains("record"));

    let controller = module_graph("fmu-controller");
    assert_bottom(&controller, "fmu-controller", &["error"]);
    assert!(controller["config"]
        .iter()
        .all(|m| m != "params" && m != "controller"));
}

#[test]
fn the_cycle_finder_finds_one() {
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("a", vec!["b"]),
        ("b", vec!["c"]),
        ("c", vec!["a"]),
        ("d", vec![]),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v.into_iter().map(str::to_owned).collect()))
    .collect();
    assert_eq!(
        find_cycle(&graph).unwrap(),
        ["a", "b", "c", "a"].map(str::to_owned).to_vec()
    );
}

#[test]
fn groups_and_super_are_read() {
    assert_eq!(group_heads("a, b::C, d::{e, f}}, g"), ["a", "b", "d"]);
    let src = Path::new("src");
    assert_eq!(module_path(src, Path::new("src/a/mod.rs")), ["a"]);
    assert_eq!(module_path(src, Path::new("src/a/b.rs")), ["a", "b"]);
    assert!(module_path(src, Path::new("src/lib.rs")).is_empty());
    let code = library_code(
        "use crate::a;\n#[cfg(test)]\nmod tests {\n    use crate::b;\n}\n#[cfg(test)]\nuse crate::c;\nuse crate::d; // crate::e\n",
    );
    assert_eq!(code, "use crate::a;\nuse crate::d; \n");
}

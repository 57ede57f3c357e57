//! No import cycle between the files of `src/`: each file's `use crate::…`
//! and `use super::…` lines, and the `crate::…`/`super::…` paths written
//! inline, name the files it depends on; the test fails on any cycle among
//! them that the allow-list below does not name exactly. A file and the
//! files it declares (`mod x;`, reached without `crate::`) are not edges.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The cycles still to be taken apart, each as the sorted files of one
/// strongly connected group. The list is exact: a group that is no longer
/// there fails the test as well as a new one, so it is emptied as they go.
const ALLOWED: &[&[&str]] = &[];

fn source_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            source_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a file: `src/fmi/api.rs` is `fmi::api`, `src/fmi/mod.rs` is `fmi`.
fn module_of(relative: &str) -> Vec<String> {
    let mut path: Vec<String> = relative
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if matches!(
        path.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        path.pop();
    }
    path
}

/// The file that holds the longest prefix of a module path that is a file.
fn file_of(files: &BTreeSet<String>, path: &[String]) -> String {
    for n in (1..=path.len()).rev() {
        let stem = path[..n].join("/");
        for candidate in [format!("{stem}.rs"), format!("{stem}/mod.rs")] {
            if files.contains(&candidate) {
                return candidate;
            }
        }
    }
    "lib.rs".into()
}

/// `a::{b, c::{d}}` as `a::b`, `a::c::d`.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        let path = tree.split(" as ").next().unwrap_or(tree);
        return vec![path.trim().to_string()];
    };
    let (prefix, body) = (&tree[..open], &tree[open + 1..tree.len() - 1]);
    let mut parts = vec![String::new()];
    let mut depth = 0;
    for c in body.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(String::new());
                continue;
            }
            _ => {}
        }
        parts.last_mut().expect("one part at least").push(c);
    }
    (parts.iter().filter(|p| !p.trim().is_empty()))
        .flat_map(|p| expand(p))
        .map(|p| format!("{prefix}{p}"))
        .collect()
}

/// The code of a file without its comments (doc comments name paths too).
fn without_comments(text: &str) -> String {
    let lines = text.lines().map(|line| match line.find("//") {
        Some(at) => &line[..at],
        None => line,
    });
    lines.collect::<Vec<_>>().join("\n")
}

/// Every `crate::…`/`super::…` path of a file: its `use` trees and inline paths.
fn paths_in(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("use ") {
        let after = &rest[at + 4..];
        let boundary = at == 0 || !rest.as_bytes()[at - 1].is_ascii_alphanumeric();
        if boundary && (after.starts_with("crate::") || after.starts_with("super::")) {
            let end = after.find(';').unwrap_or(after.len());
            out.extend(expand(&after[..end]));
        }
        rest = after;
    }
    let bytes = code.as_bytes();
    for root in ["crate::", "super::"] {
        for (at, _) in code.match_indices(root) {
            let before = at.checked_sub(1).map(|k| bytes[k]);
            if before.is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b':') {
                continue;
            }
            // The root of a `use` tree: read whole above.
            let head = code[..at].trim_end();
            if let Some(rest) = head.strip_suffix("use")
                && !rest.ends_with(|c: char| c.is_ascii_alphanumeric() || c == '_')
            {
                continue;
            }
            let end = code[at..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .map_or(code.len(), |n| at + n);
            out.push(code[at..end].trim_end_matches(':').to_string());
        }
    }
    out
}

/// Which files each file of `src/` depends on.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut paths = Vec::new();
    source_files(src, &mut paths);
    let relative = |p: &PathBuf| {
        let r = p.strip_prefix(src).expect("under src/");
        r.to_string_lossy().replace('\\', "/")
    };
    let files: BTreeSet<String> = paths.iter().map(relative).collect();
    let mut edges = BTreeMap::new();
    for path in &paths {
        let file = relative(path);
        let module = module_of(&file);
        let code = without_comments(&std::fs::read_to_string(path).expect("a source file"));
        let mut targets = BTreeSet::new();
        for used in paths_in(&code) {
            let mut segments = used.split("::").map(str::trim).filter(|s| !s.is_empty());
            let mut target = match segments.next() {
                Some("crate") => Vec::new(),
                _ => module[..module.len().saturating_sub(1)].to_vec(),
            };
            for segment in segments {
                match segment {
                    "super" => {
                        target.pop();
                    }
                    "self" => {}
                    name => target.push(name.to_string()),
                }
            }
            let to = file_of(&files, &target);
            if to != file {
                targets.insert(to);
            }
        }
        edges.insert(file, targets);
    }
    edges
}

/// The groups of two or more files that reach each other (Tarjan).
fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> BTreeSet<Vec<String>> {
    struct Search<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, (usize, usize)>,
        stack: Vec<&'a str>,
        groups: BTreeSet<Vec<String>>,
    }
    impl<'a> Search<'a> {
        fn visit(&mut self, v: &'a str) {
            let n = self.index.len();
            self.index.insert(v, (n, n));
            self.stack.push(v);
            for w in self.edges.get(v).into_iter().flatten() {
                let low = match self.index.get(w.as_str()) {
                    None => {
                        self.visit(w);
                        self.index[w.as_str()].1
                    }
                    Some(&(i, _)) if self.stack.contains(&w.as_str()) => i,
                    Some(_) => continue,
                };
                let entry = self.index.get_mut(v).expect("visited");
                entry.1 = entry.1.min(low);
            }
            let (i, low) = self.index[v];
            if i == low {
                let at = self
                    .stack
                    .iter()
                    .position(|&x| x == v)
                    .expect("on the stack");
                let mut group: Vec<String> = self.stack.drain(at..).map(String::from).collect();
                if group.len() > 1 {
                    group.sort();
                    self.groups.insert(group);
                }
            }
        }
    }
    let mut search = Search {
        edges,
        index: BTreeMap::new(),
        stack: Vec::new(),
        groups: BTreeSet::new(),
    };
    for v in edges.keys() {
        if !search.index.contains_key(v.as_str()) {
            search.visit(v);
        }
    }
    search.groups
}

#[test]
fn no_import_cycle_between_the_files_of_src() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let edges = graph(&src);
    let found = cycles(&edges);
    let allowed: BTreeSet<Vec<String>> = ALLOWED
        .iter()
        .map(|group| group.iter().map(|s| s.to_string()).collect())
        .collect();
    let shown = |groups: &BTreeSet<Vec<String>>| {
        let lines = groups.iter().map(|g| format!("  {}", g.join(" <-> ")));
        lines.collect::<Vec<_>>().join("\n")
    };
    let new: BTreeSet<_> = found.difference(&allowed).cloned().collect();
    let gone: BTreeSet<_> = allowed.difference(&found).cloned().collect();
    assert!(
        new.is_empty(),
        "import cycles between files of src/:\n{}",
        shown(&new)
    );
    assert!(
        gone.is_empty(),
        "allowed cycles that are gone (take them off ALLOWED):\n{}",
        shown(&gone)
    );
}

#[test]
fn the_reader_sees_use_trees_and_inline_paths() {
    let code = "use crate::a::{b, c::{d as e}};\nfn f() { crate::g::h(); super::i::j }\n";
    assert_eq!(
        paths_in(code),
        [
            "crate::a::b",
            "crate::a::c::d",
            "crate::g::h",
            "super::i::j"
        ]
    );
}

#[test]
fn a_cycle_is_found_and_a_chain_is_not() {
    let edges = |pairs: &[(&str, &str)]| {
        let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in pairs {
            map.entry(a.to_string()).or_default().insert(b.to_string());
            map.entry(b.to_string()).or_default();
        }
        map
    };
    let found = cycles(&edges(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]));
    assert_eq!(
        found,
        BTreeSet::from([vec!["a".into(), "b".into(), "c".into()]])
    );
    assert!(cycles(&edges(&[("a", "b"), ("b", "c"), ("a", "c")])).is_empty());
}

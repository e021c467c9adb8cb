//! Rules of the source's shape that no compiler checks, read from the files
//! themselves:
//! - no circle between the files of a crate: a file's uses (`use crate::...`,
//!   `use super::...` and paths written inline) point one way, so what two files
//!   both need lives below both (BEST_PRACTICES.md, rule 23);
//! - no function of the daemon over 120 lines (rule 24);
//! - one module makes a loaned iceoryx2 sample whole: at most one `assume_init`
//!   outside tests (rule 25).
//!
//! Comments, strings and `#[cfg(test)]` modules are left out before reading paths.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const CRATES: [&str; 10] = [
    "policies", "cloud", "schemas", "state", "daemon", "client", "cli", "benches", "bridge", "tests",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            out.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// `text` with comments, string and character literals blanked (newlines kept, so
/// line numbers stay), and everything from a `#[cfg(test)]` on dropped.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(at) => &text[..at],
        None => text,
    };
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let keep_newlines = |s: &[u8], out: &mut String| {
        for &c in s {
            out.push(if c == b'\n' { '\n' } else { ' ' });
        }
    };
    while i < b.len() {
        let rest = &b[i..];
        if rest.starts_with(b"//") {
            let end = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
            keep_newlines(&rest[..end], &mut out);
            i += end;
        } else if rest.starts_with(b"/*") {
            let end = text[i + 2..].find("*/").map_or(rest.len(), |e| e + 4);
            keep_newlines(&rest[..end], &mut out);
            i += end;
        } else if rest.starts_with(b"r#\"") || rest.starts_with(b"r\"") {
            let hashes = rest[1..].iter().take_while(|&&c| c == b'#').count();
            let close = format!("\"{}", "#".repeat(hashes));
            let from = i + 2 + hashes;
            let end = text[from..]
                .find(&close)
                .map_or(b.len(), |e| from + e + close.len());
            keep_newlines(&b[i..end], &mut out);
            i = end;
        } else if rest[0] == b'"' {
            let mut j = 1;
            while j < rest.len() && rest[j] != b'"' {
                j += if rest[j] == b'\\' { 2 } else { 1 };
            }
            keep_newlines(&rest[..(j + 1).min(rest.len())], &mut out);
            i += j + 1;
        } else if rest[0] == b'\''
            && rest.len() > 2
            && (rest[2] == b'\'' || (rest[1] == b'\\' && rest.len() > 3))
        {
            // A character literal ('a', '\n', '\''), not a lifetime.
            let end = if rest[1] == b'\\' {
                rest[2..]
                    .iter()
                    .position(|&c| c == b'\'')
                    .map_or(rest.len(), |e| e + 3)
            } else {
                3
            };
            keep_newlines(&rest[..end], &mut out);
            i += end;
        } else {
            out.push(rest[0] as char);
            i += 1;
        }
    }
    out
}

/// The module path of a source file of crate source dir `src` (`a/b.rs` and
/// `a/b/mod.rs` are `[a, b]`; `lib.rs` and `main.rs` the root).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts
}

/// The file of the longest prefix of `path` that is a module of `src`.
fn file_of(src: &Path, path: &[String]) -> Option<PathBuf> {
    (1..=path.len()).rev().find_map(|n| {
        let base = path[..n].iter().fold(src.to_path_buf(), |p, s| p.join(s));
        [base.with_extension("rs"), base.join("mod.rs")]
            .into_iter()
            .find(|f| f.is_file())
    })
}

/// `a::{b, c::{d, e}}` as `[a::b, a::c::d, a::c::e]`.
fn expand(tree: &str) -> Vec<String> {
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let Some(open) = tree.find('{') else {
        return vec![tree];
    };
    let (head, inner) = (
        &tree[..open],
        &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())],
    );
    let mut items = Vec::new();
    let (mut depth, mut current) = (0, String::new());
    for c in inner.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    items.push(current);
    items
        .iter()
        .filter(|i| !i.is_empty())
        .flat_map(|i| expand(i).into_iter().map(move |e| format!("{head}{e}")))
        .collect()
}

/// Every `crate::` or `super::` path `code` names, as (head, segments).
fn paths_in(code: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    let words = |p: &str| -> Vec<String> {
        p.split("::")
            .filter(|s| !s.is_empty() && *s != "self" && *s != "*")
            .map(str::to_string)
            .collect()
    };
    // `use` trees, braces expanded.
    let mut at = 0;
    while let Some(found) = code[at..].find("use ") {
        let start = at + found;
        at = start + 4;
        // A `use` item starts a statement (after whitespace, `;`, `{` or `}`).
        if start > 0
            && !matches!(
                code.as_bytes()[start - 1],
                b' ' | b'\n' | b'\t' | b';' | b'{' | b'}'
            )
        {
            continue;
        }
        let Some(end) = code[start..].find(';') else { break };
        let tree = &code[start + 4..start + end];
        for path in expand(tree) {
            for head in ["crate::", "super::"] {
                if let Some(rest) = path.strip_prefix(head) {
                    out.push((head.trim_end_matches(':').to_string(), words(rest)));
                }
            }
        }
    }
    // Paths written inline.
    let bytes = code.as_bytes();
    for head in ["crate::", "super::"] {
        let mut at = 0;
        while let Some(found) = code[at..].find(head) {
            let start = at + found;
            at = start + head.len();
            if start > 0
                && (bytes[start - 1].is_ascii_alphanumeric()
                    || bytes[start - 1] == b'_'
                    || bytes[start - 1] == b':')
            {
                continue;
            }
            let end = code[at..]
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .map_or(code.len(), |e| at + e);
            out.push((head.trim_end_matches(':').to_string(), words(&code[at..end])));
        }
    }
    out
}

/// Items the crate root re-exports (`pub use module::{A, B}`): the module they are in.
fn reexports(src: &Path) -> BTreeMap<String, Vec<String>> {
    let mut out = BTreeMap::new();
    for root in ["lib.rs", "main.rs"] {
        let Ok(text) = std::fs::read_to_string(src.join(root)) else {
            continue;
        };
        let code = code_of(&text);
        let mut at = 0;
        while let Some(found) = code[at..].find("pub use ") {
            let start = at + found + "pub use ".len();
            let Some(end) = code[start..].find(';') else { break };
            at = start + end;
            for path in expand(&code[start..start + end]) {
                let mut segments: Vec<String> = path.split("::").map(str::to_string).collect();
                if let Some(name) = segments.pop() {
                    let name = name.split(" as ").last().unwrap_or(&name).to_string();
                    out.entry(name).or_insert(segments);
                }
            }
        }
    }
    out
}

/// Each file of crate source dir `src` and the files of the same crate it refers to.
fn file_graph(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let reexported = reexports(src);
    let mut graph = BTreeMap::new();
    for file in rust_files(src) {
        let code = code_of(&std::fs::read_to_string(&file).unwrap());
        let here = module_of(src, &file);
        let mut targets = BTreeSet::new();
        for (head, mut segments) in paths_in(&code) {
            if head == "super" {
                let mut base = here.clone();
                base.pop();
                base.extend(segments);
                segments = base;
            }
            if let Some(first) = segments.first()
                && file_of(src, &segments[..1]).is_none()
                && let Some(module) = reexported.get(first)
            {
                segments = module
                    .iter()
                    .cloned()
                    .chain(segments.into_iter().skip(1))
                    .collect();
            }
            if let Some(target) = file_of(src, &segments)
                && target != file
                && !["lib.rs", "main.rs"].contains(&target.file_name().unwrap().to_str().unwrap())
            {
                targets.insert(target);
            }
        }
        graph.insert(file, targets);
    }
    graph
}

/// The strongly connected components of more than one file (Tarjan's algorithm).
fn circles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct Search<'g> {
        graph: &'g BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'g PathBuf, usize>,
        low: BTreeMap<&'g PathBuf, usize>,
        stack: Vec<&'g PathBuf>,
        found: Vec<Vec<PathBuf>>,
    }
    impl<'g> Search<'g> {
        fn visit(&mut self, v: &'g PathBuf) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            for w in self.graph.get(v).into_iter().flatten() {
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let low = self.low[v].min(self.low[w]);
                    self.low.insert(v, low);
                } else if self.stack.contains(&w) {
                    let low = self.low[v].min(self.index[w]);
                    self.low.insert(v, low);
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    component.push(w.clone());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    self.found.push(component);
                }
            }
        }
    }
    let mut search = Search {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !search.index.contains_key(v) {
            search.visit(v);
        }
    }
    search.found
}

#[test]
fn no_crate_has_a_circle_between_its_files() {
    let mut found = Vec::new();
    for krate in CRATES {
        let src = root().join(krate).join("src");
        let graph = file_graph(&src);
        assert!(graph.len() > 1 || krate == "tests", "{krate}: no sources read");
        for circle in circles(&graph) {
            let names: Vec<String> = circle
                .iter()
                .map(|f| f.strip_prefix(&src).unwrap().display().to_string())
                .collect();
            found.push(format!("{krate}: {}", names.join(" <-> ")));
        }
    }
    assert!(
        found.is_empty(),
        "files that use each other (move what both need into a module below both):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_circle_finder_finds_a_circle() {
    // A crate of three files where a and b use each other, and c uses a.
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::write(src.join("lib.rs"), "mod a;\nmod b;\nmod c;\npub use a::A;\n").unwrap();
    std::fs::write(
        src.join("a.rs"),
        "use crate::b::B;\n// use crate::c::C;\npub struct A;\n",
    )
    .unwrap();
    std::fs::write(
        src.join("b.rs"),
        "pub struct B(crate::A);\nconst S: &str = \"crate::c::X\";\n",
    )
    .unwrap();
    std::fs::write(src.join("c.rs"), "use super::{a::A, b};\n").unwrap();
    let graph = file_graph(src);
    let found = circles(&graph);
    assert_eq!(found.len(), 1, "{graph:?}");
    let mut names: Vec<String> = found[0]
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.rs", "b.rs"]);
    assert!(graph[&src.join("c.rs")].contains(&src.join("b.rs")));
}

/// Each function of `code` (as `code_of` left it) with its first line and length in
/// lines, from `fn` to its closing brace.
fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let bytes = code.as_bytes();
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(found) = code[at..].find("fn ") {
        let start = at + found;
        at = start + 3;
        if start > 0 && (bytes[start - 1].is_ascii_alphanumeric() || bytes[start - 1] == b'_') {
            continue;
        }
        let name: String = code[at..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        // The body: the first `{` after the signature (a `;` first: no body).
        let Some(open) = code[at..].find(['{', ';']).map(|o| at + o) else {
            break;
        };
        if bytes[open] == b';' {
            continue;
        }
        let mut depth = 0;
        let mut close = open;
        for (i, &c) in bytes[open..].iter().enumerate() {
            match c {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        close = open + i;
                        break;
                    }
                }
                _ => {}
            }
        }
        let line = code[..start].matches('\n').count() + 1;
        let lines = code[start..=close].matches('\n').count() + 1;
        out.push((name, line, lines));
    }
    out
}

#[test]
fn no_daemon_function_is_over_120_lines() {
    let src = root().join("daemon").join("src");
    let mut long = Vec::new();
    for file in rust_files(&src) {
        let code = code_of(&std::fs::read_to_string(&file).unwrap());
        for (name, line, lines) in functions(&code) {
            if lines > 120 {
                long.push(format!(
                    "{}:{line} fn {name}: {lines} lines",
                    file.strip_prefix(&src).unwrap().display()
                ));
            }
        }
    }
    assert!(
        long.is_empty(),
        "daemon functions over 120 lines (split them into stages, each a function with one job):\n{}",
        long.join("\n")
    );
}

#[test]
fn the_function_measure_counts_a_body_from_fn_to_its_brace() {
    let code = code_of("fn a() {\n    let x = \"}\";\n    {\n    }\n}\nfn b();\nfn c() -> u8 { 1 }\n");
    assert_eq!(
        functions(&code),
        [("a".to_string(), 1, 5), ("c".to_string(), 7, 1)]
    );
}

#[test]
fn one_module_makes_a_loaned_sample_whole() {
    let mut sites = Vec::new();
    for krate in CRATES {
        for dir in ["src", "benches", "examples"] {
            let base = root().join(krate).join(dir);
            for file in rust_files(&base) {
                let rel = file.strip_prefix(root()).unwrap().display().to_string();
                // Test code may write raw bytes into a request to test the daemon.
                if krate == "tests" || rel.contains("/tests") {
                    continue;
                }
                let code = code_of(&std::fs::read_to_string(&file).unwrap());
                for (i, line) in code.lines().enumerate() {
                    if line.contains("assume_init") {
                        sites.push(format!("{rel}:{}", i + 1));
                    }
                }
            }
        }
    }
    assert!(
        sites.len() == 1 && sites[0].starts_with("schemas/src/sample.rs:"),
        "`assume_init` at {sites:?}: make samples whole with `inhand_schemas::sample` instead, whose one site is the only one"
    );
}

#[test]
fn no_error_is_a_bare_string() {
    let mut sites = Vec::new();
    for krate in CRATES {
        for dir in ["src", "benches", "tests", "examples"] {
            let base = root().join(krate).join(dir);
            for file in rust_files(&base) {
                let code = code_of(&std::fs::read_to_string(&file).unwrap());
                for (i, line) in code.lines().enumerate() {
                    let compact: String = line.chars().filter(|c| !c.is_whitespace()).collect();
                    if compact.contains(",String>") && compact.contains("Result<") {
                        let rel = file.strip_prefix(root()).unwrap().display().to_string();
                        sites.push(format!("{rel}:{}", i + 1));
                    }
                }
            }
        }
    }
    assert!(
        sites.is_empty(),
        "errors as String (name an error enum after the operation, with thiserror):\n{}",
        sites.join("\n")
    );
}

//! The library's layers (docs/architecture.md): every top-level module may use only the modules
//! below it in [`LAYERS`], so no import runs upward and no two modules import each other.
//!
//! The check reads the library's source files, removes comments, string and character
//! literals, and collects every path that names another top-level module: `crate::m…` (also
//! `$crate::` in macros, and the groups of `use crate::{m, n::…}`) and `super::…` chains that
//! climb to the crate root. A path to a crate-root item (`crate::Error`) counts as an import of
//! the root, which is above every module. Documentation links are comments: they are not
//! imports and are not checked.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layer order, lowest first: a module may import only modules before it.
const LAYERS: &[&str] = &[
    "float",    // the floating-point functions core lacks (libm without std)
    "check",    // input validation: the input error and the checks every layer uses
    "interval", // the outward-rounded kernel and the interval vector types
    "network",  // networks and their exact evaluation
    "io",       // file formats: networks (JSON, ONNX, NNet), VNN-LIB, decimal text of bounds
    "bounds",   // network output bounds (IBP, CROWN), float32 read errors
    "system",   // the model: plant, coupling, bounds, discretisation, timing, signals
    "zonotope", // zonotopes under the same rounding discipline
    "design",   // gain design and verification (design::Failure, DesignError)
    "error",    // the crate's Error, wrapping check::InputError and design::Failure
    "observer", // the interval and set-membership observers, the bank
    "monitor",  // verdicts, alerts, faults
    "shield",   // runtime assurance
    "limit",    // the exact LP hull
    "config",   // the system file: assembles the model, design, observer, monitor, bank, shield
    "plan",     // the nominal monitor as borrowed constants stepped with core only; its export
    "runtime",  // the per-sample monitor, its records and stream adapters
    "scenario", // simulations, campaigns and the paper's studies
];

/// One import of a module by another.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Import {
    /// The importing top-level module.
    from: String,
    /// The imported top-level module ("crate" for an item of the crate root).
    to: String,
    /// The file and line of the path.
    at: String,
}

/// Source text with comments, string literals and character literals replaced by spaces
/// (newlines kept, so line numbers stay).
fn code_only(source: &str) -> String {
    let s: Vec<char> = source.chars().collect();
    let mut out = String::with_capacity(source.len());
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < s.len() {
        let c = s[i];
        let next = s.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < s.len() && s[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0usize;
            while i < s.len() {
                if s[i] == '/' && s.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if s[i] == '*' && s.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(s[i]));
                    i += 1;
                }
            }
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_char(i.checked_sub(1).map(|j| s[j])) {
            // a raw string r"…", r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while s.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if s.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= s.len() {
                    break;
                }
                if s[j] == '"' && (0..hashes).all(|k| s.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            for &ch in &s[i..j.min(s.len())] {
                out.push(blank(ch));
            }
            i = j;
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < s.len() && s[i] != '"' {
                if s[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < s.len() {
                    out.push(blank(s[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c == '\'' {
            // a character literal ('x', '\n', '\u{1F600}', '"'), or a lifetime ('a)
            let end = if next == Some('\\') {
                (i + 2..s.len()).find(|&j| s[j] == '\'')
            } else if s.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(end) => {
                    for _ in i..=end {
                        out.push(' ');
                    }
                    i = end + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_char(c: Option<char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || c == '_')
}

/// The tokens of code (identifiers, `::`, braces, other punctuation one character each), with
/// their line numbers.
fn tokens(code: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (n, line) in code.lines().enumerate() {
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if c.is_alphanumeric() || c == '_' || c == '$' {
                let start = i;
                i += 1;
                while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                out.push((chars[start..i].iter().collect(), n + 1));
            } else if c == ':' && chars.get(i + 1) == Some(&':') {
                out.push(("::".to_string(), n + 1));
                i += 2;
            } else if c.is_whitespace() {
                i += 1;
            } else {
                out.push((c.to_string(), n + 1));
                i += 1;
            }
        }
    }
    out
}

/// The module path of a source file relative to `src` (`design/hinf.rs` → design::hinf,
/// `design/mod.rs` → design, `lib.rs` → the root).
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if let Some(last) = parts.pop() {
        let stem = last.trim_end_matches(".rs").to_string();
        if stem != "mod" && stem != "lib" {
            parts.push(stem);
        }
    }
    parts
}

/// The top-level modules named by the paths in `source` (a file at module path `path`), each
/// with its line: for `crate::m` and `$crate::m` the `m` (or "crate" for a root item),
/// for `crate::{m, n::x}` every first name in the group, for `super::…` chains that reach the
/// root the next name. Inline modules (`mod tests { … }`) deepen the path for `super::`.
fn named_modules(source: &str, path: &[String], top_level: &BTreeSet<String>) -> Vec<(String, usize)> {
    let toks = tokens(&code_only(source));
    let mut found = Vec::new();
    let root_item = |name: &str| if top_level.contains(name) { name.to_string() } else { "crate".to_string() };
    // the inline modules open at each brace depth
    let mut depth = 0usize;
    let mut inline: Vec<(usize, String)> = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        let (t, line) = (&toks[i].0, toks[i].1);
        match t.as_str() {
            "{" => depth += 1,
            "}" => {
                depth = depth.saturating_sub(1);
                while inline.last().is_some_and(|(d, _)| *d > depth) {
                    inline.pop();
                }
            }
            "mod" if toks.get(i + 2).is_some_and(|(t, _)| t == "{") => {
                if let Some((name, _)) = toks.get(i + 1) {
                    inline.push((depth + 1, name.clone()));
                }
            }
            "crate" | "$crate" if toks.get(i + 1).is_some_and(|(t, _)| t == "::") => {
                let preceded_by_path = i > 0 && toks[i - 1].0 == "::";
                if !preceded_by_path {
                    match toks.get(i + 2).map(|(t, _)| t.as_str()) {
                        Some("{") => {
                            // a group: the first name of each comma-separated entry at depth 1
                            let mut level = 0usize;
                            let mut expect_name = true;
                            let mut j = i + 2;
                            while j < toks.len() {
                                match toks[j].0.as_str() {
                                    "{" => {
                                        level += 1;
                                        expect_name = level == 1;
                                    }
                                    "}" => {
                                        level -= 1;
                                        if level == 0 {
                                            break;
                                        }
                                    }
                                    "," if level == 1 => expect_name = true,
                                    name if expect_name && level == 1 => {
                                        if name != "self" {
                                            found.push((root_item(name), toks[j].1));
                                        }
                                        expect_name = false;
                                    }
                                    _ => {}
                                }
                                j += 1;
                            }
                        }
                        Some(name) => found.push((root_item(name), line)),
                        None => {}
                    }
                }
            }
            "super" if i == 0 || toks[i - 1].0 != "::" => {
                let mut here: Vec<String> = path.to_vec();
                here.extend(inline.iter().map(|(_, name)| name.clone()));
                let mut j = i;
                while toks.get(j).is_some_and(|(t, _)| t == "super") && toks.get(j + 1).is_some_and(|(t, _)| t == "::")
                {
                    here.pop();
                    j += 2;
                }
                if here.is_empty() {
                    if let Some((name, _)) = toks.get(j) {
                        if name != "{" && name != "*" {
                            found.push((root_item(name), line));
                        }
                    }
                }
                i = j.max(i + 1);
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    found
}

/// Every import between two different top-level modules in `files` (path relative to `src`,
/// source text). The root (`lib.rs`) declares the modules and re-exports; it is above all of
/// them and is not itself checked.
fn imports(files: &[(PathBuf, String)], top_level: &BTreeSet<String>) -> Vec<Import> {
    let mut out = Vec::new();
    for (relative, source) in files {
        let path = module_path(relative);
        let Some(from) = path.first() else { continue };
        for (to, line) in named_modules(source, &path, top_level) {
            if &to != from {
                out.push(Import { from: from.clone(), to, at: format!("{}:{line}", relative.display()) });
            }
        }
    }
    out.sort();
    out
}

/// The problems of `files` against `order`: undeclared modules, imports against the order and
/// cycles between top-level modules. Empty: the layers hold.
fn violations(files: &[(PathBuf, String)], top_level: &BTreeSet<String>, order: &[&str]) -> Vec<String> {
    let mut problems = Vec::new();
    let rank: BTreeMap<&str, usize> = order.iter().enumerate().map(|(i, m)| (*m, i)).collect();
    for m in top_level {
        if !rank.contains_key(m.as_str()) {
            problems.push(format!("module `{m}` is not in the layer order"));
        }
    }
    let found = imports(files, top_level);
    let mut graph: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for import in &found {
        graph.entry(&import.from).or_default().insert(&import.to);
        let upward = match (rank.get(import.from.as_str()), rank.get(import.to.as_str())) {
            (Some(from), Some(to)) => to > from,
            // the crate root is above every module
            _ => import.to == "crate",
        };
        if upward {
            problems.push(format!("{}: `{}` imports `{}`, a layer above it", import.at, import.from, import.to));
        }
    }
    for cycle in cycles(&graph) {
        problems.push(format!("import cycle: {}", cycle.join(" → ")));
    }
    problems
}

/// One cycle through each strongly connected set of modules that has one (as a path that
/// returns to its start), found by depth-first search.
fn cycles<'a>(graph: &BTreeMap<&'a str, BTreeSet<&'a str>>) -> Vec<Vec<&'a str>> {
    fn visit<'a>(
        node: &'a str,
        graph: &BTreeMap<&'a str, BTreeSet<&'a str>>,
        stack: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
        out: &mut Vec<Vec<&'a str>>,
    ) {
        if let Some(start) = stack.iter().position(|n| *n == node) {
            let mut cycle = stack[start..].to_vec();
            cycle.push(node);
            out.push(cycle);
            return;
        }
        if !done.insert(node) {
            return;
        }
        stack.push(node);
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, stack, done, out);
        }
        stack.pop();
    }
    let mut out = Vec::new();
    let mut done = BTreeSet::new();
    for node in graph.keys() {
        visit(node, graph, &mut Vec::new(), &mut done, &mut out);
    }
    out
}

/// The library's source files, relative to `src`, with their text.
fn library_sources() -> (Vec<(PathBuf, String)>, BTreeSet<String>) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let mut pending = vec![src.clone()];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).expect("src is readable") {
            let path = entry.expect("a directory entry").path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).expect("a source file is UTF-8");
                files.push((path.strip_prefix(&src).expect("under src").to_path_buf(), text));
            }
        }
    }
    files.sort();
    let lib = files.iter().find(|(p, _)| p == Path::new("lib.rs")).map(|(_, t)| t.clone()).expect("src/lib.rs");
    (files, declared_modules(&lib))
}

/// The modules `lib.rs` declares (`mod m;` or `pub mod m;`).
fn declared_modules(lib: &str) -> BTreeSet<String> {
    let toks = tokens(&code_only(lib));
    toks.windows(3).filter(|w| w[0].0 == "mod" && w[2].0 == ";").map(|w| w[1].0.clone()).collect()
}

fn synthetic(files: &[(&str, &str)]) -> Vec<(PathBuf, String)> {
    files.iter().map(|(p, t)| (PathBuf::from(p), t.to_string())).collect()
}

#[test]
fn the_library_keeps_its_layers() {
    let (files, top_level) = library_sources();
    assert!(files.len() >= 40 && top_level.len() >= 15, "read {} files, {} modules", files.len(), top_level.len());
    let found = imports(&files, &top_level);
    assert!(found.len() >= 100, "only {} imports found: the scan is broken", found.len());
    for m in LAYERS {
        assert!(top_level.contains(*m), "the layer order names `{m}`, which lib.rs does not declare");
    }
    let problems = violations(&files, &top_level, LAYERS);
    assert!(problems.is_empty(), "the layers do not hold:\n{}", problems.join("\n"));
}

#[test]
fn an_upward_import_added_to_the_library_is_found() {
    let (mut files, top_level) = library_sources();
    let kernel = files.iter_mut().find(|(p, _)| p == Path::new("interval/kernel.rs")).expect("interval/kernel.rs");
    kernel.1.push_str("\nfn upward() -> usize { std::mem::size_of::<crate::runtime::Runtime>() }\n");
    let problems = violations(&files, &top_level, LAYERS);
    assert!(problems.iter().any(|p| p.contains("`interval` imports `runtime`")), "{problems:?}");
    assert!(problems.iter().any(|p| p.starts_with("import cycle:") && p.contains("interval")), "{problems:?}");
}

#[test]
fn the_checker_reads_paths_not_comments_or_strings() {
    let top: BTreeSet<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
    let files = synthetic(&[
        ("a.rs", "//! Uses [`crate::c`] in its docs only.\nconst S: &str = \"crate::c::X\";\nconst R: &str = r#\"crate::c\"#;\nconst Q: char = '\"';\nfn f<'x>(v: &'x u8) -> &'x u8 { v }\n/* crate::c::Y */\n"),
        ("b.rs", "use crate::{a::One, c as see, self};\n"),
        ("c/mod.rs", "mod inner;\nfn g() { crate::b::h(); }\n"),
        ("c/inner.rs", "use super::g;\nuse super::super::a::Two;\nmod tests { use super::*; use super::super::super::b; }\n"),
    ]);
    let found: Vec<(String, String)> = imports(&files, &top).into_iter().map(|i| (i.from, i.to)).collect();
    let expected: Vec<(String, String)> = [("b", "a"), ("b", "c"), ("c", "a"), ("c", "b"), ("c", "b")]
        .iter()
        .map(|(f, t)| (f.to_string(), t.to_string()))
        .collect();
    assert_eq!(found, expected);
    // with the order a < b < c, c may use a and b; b using c is upward, and b ↔ c is a cycle
    let problems = violations(&files, &top, &["a", "b", "c"]);
    assert_eq!(problems.len(), 2, "{problems:?}");
    assert!(problems[0].contains("b.rs:1: `b` imports `c`"), "{problems:?}");
    assert!(problems[1].starts_with("import cycle: b → c → b"), "{problems:?}");
    // a root item is above every module; an undeclared module is reported
    let root =
        synthetic(&[("a.rs", "fn f() -> crate::Result<()> { Ok(()) }\nmacro_rules! m { () => { $crate::b::X } }\n")]);
    let problems = violations(&root, &top, &["a", "b"]);
    assert!(problems.iter().any(|p| p.contains("`a` imports `crate`")), "{problems:?}");
    assert!(problems.iter().any(|p| p.contains("`a` imports `b`")), "{problems:?}");
    assert!(problems.iter().any(|p| p.contains("module `c` is not in the layer order")), "{problems:?}");
}

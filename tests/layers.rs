//! The source's layering: every `crate::` and `super::` path in src/ points to the same
//! layer or one below it, and no two files reach each other (directly or around a
//! cycle). Test modules (`#[cfg(test)]`) are left out: a unit test may build its input
//! with a tool (the demo head of `tools::fixtures`), the code it tests may not.
//!
//! The layers, bottom to top, are the folders under src/ (docs/architecture.md):
//! core → io → clean → retarget → solve → morph → export → pipeline → tools.
//! lib.rs and main.rs sit above them all.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const LAYERS: &[&str] = &[
    "core", "io", "clean", "retarget", "solve", "morph", "export", "pipeline", "tools",
];

/// One source file: its module path (`["solve", "laplacian"]`) and its text.
struct Source {
    module: Vec<String>,
    text: String,
}

fn sources(root: &Path) -> Vec<Source> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(root, &mut files);
    files
        .into_iter()
        .map(|file| {
            let rel = file.strip_prefix(root).unwrap();
            let mut module: Vec<String> = rel
                .iter()
                .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
                .collect();
            if module.last().is_some_and(|m| m == "mod") {
                module.pop();
            }
            if module == ["lib"] || module == ["main"] {
                module.clear();
            }
            let text = std::fs::read_to_string(&file).unwrap();
            Source { module, text }
        })
        .collect()
}

/// The code without comments, string and char literals, and `#[cfg(test)]` items.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let rest = &text[i..];
        if rest.starts_with("//") {
            i += rest.find('\n').unwrap_or(rest.len());
        } else if rest.starts_with("/*") {
            let mut depth = 0;
            while i < b.len() {
                if text[i..].starts_with("/*") {
                    depth += 1;
                    i += 2;
                } else if text[i..].starts_with("*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if let Some(len) = raw_string_len(rest) {
            i += len;
            out.push_str("\"\"");
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a).
            if let Some(escaped) = rest.strip_prefix("'\\") {
                i += 2 + escaped.find('\'').unwrap() + 1;
                out.push_str("' '");
            } else if rest.chars().nth(2) == Some('\'') {
                i += rest.char_indices().nth(3).map_or(rest.len(), |(k, _)| k);
                out.push_str("' '");
            } else {
                out.push('\'');
                i += 1;
            }
        } else {
            let c = rest.chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    strip_test_items(&out)
}

/// `r"…"`, `r#"…"#`, `br"…"`: the literal's length in bytes, if one starts here.
fn raw_string_len(s: &str) -> Option<usize> {
    let start = if s.starts_with("br") {
        2
    } else if s.starts_with('r') {
        1
    } else {
        return None;
    };
    let hashes = s[start..].bytes().take_while(|&c| c == b'#').count();
    if s.as_bytes().get(start + hashes) != Some(&b'"') {
        return None;
    }
    let close = format!("\"{}", "#".repeat(hashes));
    let body = start + hashes + 1;
    Some(body + s[body..].find(&close)? + close.len())
}

/// Drops every item that follows `#[cfg(test)]`: up to its `;` or its matching `}`.
fn strip_test_items(code: &str) -> String {
    let mut out = String::new();
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at..];
        let mut depth = 0;
        let mut end = item.len();
        for (k, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = k + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// Every path that starts with `crate::` or `super::`, `use` groups expanded:
/// `crate::{a::{b, c}, d}` gives `crate::a::b`, `crate::a::c`, `crate::d`.
fn paths(code: &str) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let b = code.as_bytes();
    for head in ["crate", "super"] {
        let mut from = 0;
        while let Some(k) = code[from..].find(head).map(|k| k + from) {
            from = k + head.len();
            let before_ok = k == 0
                || !(b[k - 1].is_ascii_alphanumeric() || b[k - 1] == b'_' || b[k - 1] == b':');
            if before_ok && code[from..].starts_with("::") {
                expand(&code[k..], &mut Vec::new(), &mut found);
            }
        }
    }
    found
}

/// Reads one path (with groups) at the start of `s`, adding each to `out`; returns the
/// bytes it used.
fn expand(s: &str, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    let depth = prefix.len();
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if i < b.len() && b[i] == b'{' {
            i += 1;
            loop {
                while i < b.len() && (b[i].is_ascii_whitespace() || b[i] == b',') {
                    i += 1;
                }
                if i >= b.len() || b[i] == b'}' {
                    i += 1;
                    break;
                }
                i += expand(&s[i..], prefix, out);
            }
            prefix.truncate(depth);
            return i;
        }
        let start = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'*') {
            i += 1;
        }
        if i > start {
            let seg = &s[start..i];
            if seg != "self" && seg != "*" {
                prefix.push(seg.to_string());
            }
        }
        let mut j = i;
        while j < b.len() && b[j].is_ascii_whitespace() {
            j += 1;
        }
        if s[j..].starts_with("::") {
            i = j + 2;
            continue;
        }
        out.push(prefix.clone());
        prefix.truncate(depth);
        return i.max(1);
    }
}

/// The module a path names: its longest prefix that is a module of the crate.
fn resolve(
    from: &[String],
    path: &[String],
    modules: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let mut abs: Vec<String> = from.to_vec();
    let mut segs = path.iter();
    for s in segs.by_ref() {
        match s.as_str() {
            "crate" => abs.clear(),
            "super" => {
                abs.pop();
            }
            _ => {
                abs.push(s.clone());
                break;
            }
        }
    }
    abs.extend(segs.cloned());
    (1..=abs.len())
        .rev()
        .map(|n| abs[..n].to_vec())
        .find(|m| modules.contains(m))
}

fn layer(module: &[String]) -> usize {
    match module.first() {
        None => LAYERS.len(),
        Some(top) => LAYERS
            .iter()
            .position(|l| l == top)
            .unwrap_or_else(|| panic!("src/{top}: not a layer folder ({LAYERS:?})")),
    }
}

/// Strongly connected components of more than one module (Tarjan).
fn cycles(graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<Vec<Vec<String>>> {
    struct T<'a> {
        g: &'a BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        index: BTreeMap<&'a Vec<String>, usize>,
        low: BTreeMap<&'a Vec<String>, usize>,
        stack: Vec<&'a Vec<String>>,
        on: BTreeSet<&'a Vec<String>>,
        out: Vec<Vec<Vec<String>>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a Vec<String>) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        for w in t.g.get(v).into_iter().flatten() {
            let Some((w, _)) = t.g.get_key_value(w) else {
                continue;
            };
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on.remove(w);
                comp.push(w.clone());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        g: graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

/// Edges from each file's module to the modules its paths name (a module's path to
/// its own children is not an edge: `mod.rs` declares and re-exports them).
fn import_graph(srcs: &[Source]) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let modules: BTreeSet<Vec<String>> = srcs.iter().map(|s| s.module.clone()).collect();
    let mut graph = BTreeMap::new();
    for s in srcs {
        let mut to = BTreeSet::new();
        for p in paths(&code_only(&s.text)) {
            if let Some(m) = resolve(&s.module, &p, &modules)
                && m != s.module
                && !m.starts_with(&s.module)
            {
                to.insert(m);
            }
        }
        graph.insert(s.module.clone(), to);
    }
    graph
}

fn name(m: &[String]) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

fn src_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_file_imports_from_a_layer_above_it() {
    let srcs = sources(&src_root());
    let graph = import_graph(&srcs);
    let mut upward = Vec::new();
    for (from, tos) in &graph {
        for to in tos {
            if layer(to) > layer(from) {
                upward.push(format!("{} → {}", name(from), name(to)));
            }
        }
    }
    assert!(
        upward.is_empty(),
        "imports from a layer above:\n  {}",
        upward.join("\n  ")
    );
}

#[test]
fn no_import_cycles_between_files() {
    let srcs = sources(&src_root());
    // A mod.rs re-exporting its children is the module's face, not a dependency: the
    // cycle test looks at what each file uses, children included.
    let graph = import_graph(&srcs);
    let found: Vec<String> = cycles(&graph)
        .iter()
        .map(|c| c.iter().map(|m| name(m)).collect::<Vec<_>>().join(" ↔ "))
        .collect();
    assert!(found.is_empty(), "import cycles:\n  {}", found.join("\n  "));
}

#[test]
fn at_most_twelve_entries_under_src() {
    let entries: Vec<String> = std::fs::read_dir(src_root())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        entries.len() <= 12,
        "src/ has {} entries: {entries:?}",
        entries.len()
    );
    for l in LAYERS {
        let m = src_root().join(l).join("mod.rs");
        let text = std::fs::read_to_string(&m).unwrap_or_else(|e| panic!("{}: {e}", m.display()));
        assert!(
            text.starts_with("//!"),
            "{} does not say what the stage takes and gives",
            m.display()
        );
    }
}

/// The checker itself: a planted upward import and a planted cycle are found, and
/// comments, strings and test modules are not read as imports.
#[test]
fn the_checker_finds_what_it_looks_for() {
    let src = |module: &[&str], text: &str| Source {
        module: module.iter().map(|s| s.to_string()).collect(),
        text: text.to_string(),
    };
    let srcs = vec![
        src(&["core"], "pub mod geom;"),
        src(
            &["core", "geom"],
            "use crate::tools::{x::{self, Y}, fixtures};\n",
        ),
        src(&["tools"], "pub mod fixtures; pub mod x;"),
        src(
            &["tools", "fixtures"],
            "// crate::io\nconst S: &str = \"crate::io\";\nuse super::x::Z;",
        ),
        src(
            &["tools", "x"],
            "#[cfg(test)]\nmod tests { use crate::io; }\nfn f() { crate::tools::fixtures::g(); }",
        ),
        src(
            &["io"],
            "fn f<'a>(c: char) -> bool { c == '{' }\nuse crate::core::geom;",
        ),
    ];
    let g = import_graph(&srcs);
    let geom = vec!["core".to_string(), "geom".to_string()];
    let to: Vec<String> = g[&geom].iter().map(|m| name(m)).collect();
    assert_eq!(to, ["tools::fixtures", "tools::x"]);
    let io = vec!["io".to_string()];
    assert_eq!(
        g[&io].iter().map(|m| name(m)).collect::<Vec<_>>(),
        ["core::geom"]
    );
    let c = cycles(&g);
    assert_eq!(c.len(), 1);
    assert_eq!(
        c[0].iter().map(|m| name(m)).collect::<Vec<_>>(),
        ["tools::fixtures", "tools::x"]
    );
}

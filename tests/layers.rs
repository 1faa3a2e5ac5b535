//! The library's layers point one way, as `src/lib.rs` says, and its files and functions
//! stay small enough to read: checked on the source text, so that it stays true.
//!
//! Every `crate::…` path and every `super::…` path that climbs to the crate root names
//! the top-level module it reaches (an item the crate root re-exports, such as
//! `crate::Error`, counts as the module it comes from); a file of module `m` may only
//! reach the modules [`allowed`] lists for `m`, and the graph of all such references has
//! no cycle. The size rules cover every Rust file of the project: `src/`, `tests/`,
//! `benches/`, `examples/` and `fuzz/`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The top-level modules a module may import. `None`: any (but no cycles).
fn allowed(module: &str) -> Option<&'static [&'static str]> {
    match module {
        // Leaves: the error type, colour, reading files, sizes and memory limits.
        "error" | "files" | "color" | "memory" => Some(&[]),
        // Rays, bounds, shapes and their hits, offsets: nothing else of ours.
        "geom" => Some(&[]),
        // One trait, Embree and our BVH behind it: geom, and the crate's one error type
        // (a leaf, so no layer above is reached through it).
        "accel" => Some(&["geom", "error"]),
        // Materials, textures, spectra, lights: no scene, integrator, film or CLI.
        "shading" => Some(&["geom", "color", "error", "files", "memory"]),
        // The image and its files.
        "film" => Some(&["color", "error", "files", "geom"]),
        _ => None,
    }
}

/// The folders whose Rust files the size rules cover, from the manifest's directory.
const SIZED_DIRS: &[&str] = &["src", "tests", "benches", "examples", "fuzz"];

/// Longest file and function, in lines.
const MAX_FILE_LINES: usize = 600;
const MAX_FN_LINES: usize = 80;

/// Files allowed past [`MAX_FILE_LINES`], as (path from the manifest's directory, reason):
/// for data tables, numbers rather than code. None is today: the largest,
/// `src/shading/cie_1931.rs` (the CIE 1931 observer, 1 nm steps), has 480 lines.
const LONG_FILES: &[(&str, &str)] = &[];

/// Functions allowed past [`MAX_FN_LINES`], as (`path::name`, reason).
const LONG_FUNCTIONS: &[(&str, &str)] = &[];

/// The manifest's directory: the project's root, wherever the test runs from.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `src/…/x.rs` → its module path (`["geom", "offset"]`; `mod.rs` is its folder's).
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("under src");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// `path` from the manifest's directory, with `/` between its parts on every system.
fn relative(path: &Path) -> String {
    let rel = path.strip_prefix(root()).unwrap_or(path);
    rel.iter().map(|p| p.to_string_lossy()).collect::<Vec<_>>().join("/")
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// The identifier at the start of `s` (empty if there is none).
fn ident(s: &str) -> &str {
    let end = s.bytes().position(|c| !is_ident(c)).unwrap_or(s.len());
    &s[..end]
}

/// Whether the `"` at `i` opens a raw string (`r"`, `r#"`, `br#"`…): its count of `#`.
fn raw_string_hashes(b: &[u8], i: usize) -> Option<usize> {
    let mut start = i;
    while start > 0 && b[start - 1] == b'#' {
        start -= 1;
    }
    let prefix_ok = start > 0
        && b[start - 1] == b'r'
        && (start < 2
            || !is_ident(b[start - 2])
            || (b"bc".contains(&b[start - 2]) && (start < 3 || !is_ident(b[start - 3]))));
    prefix_ok.then_some(i - start)
}

/// The end (exclusive) of the literal whose opening quote is at `i`.
fn literal_end(text: &str, i: usize) -> Option<usize> {
    let b = text.as_bytes();
    if b[i] == b'"' {
        if let Some(hashes) = raw_string_hashes(b, i) {
            let close = format!("\"{}", "#".repeat(hashes));
            return Some(text[i + 1..].find(&close).map_or(b.len(), |p| i + 1 + p + close.len()));
        }
        let mut j = i + 1;
        while j < b.len() && b[j] != b'"' {
            j += if b[j] == b'\\' { 2 } else { 1 };
        }
        return Some((j + 1).min(b.len()));
    }
    // A char literal ('"', '\n', '\'', 'é'); a lifetime or label ('a, 'static) is not one.
    if b.get(i + 1) == Some(&b'\\') {
        let close = text.get(i + 3..)?.find('\'')?;
        return Some(i + 3 + close + 1);
    }
    let c = text[i + 1..].chars().next()?;
    (b.get(i + 1 + c.len_utf8()) == Some(&b'\'')).then_some(i + 2 + c.len_utf8())
}

/// The source with comments blanked and the contents of string and char literals blanked
/// (their text could look like paths or braces). Line breaks stay, so lines still count.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            let end = text[i..].find('\n').map_or(b.len(), |p| i + p);
            blank(&mut out, i, end);
            i = end;
        } else if b[i..].starts_with(b"/*") {
            let (mut depth, mut j) = (0, i);
            while j < b.len() {
                if b[j..].starts_with(b"/*") {
                    depth += 1;
                    j += 2;
                } else if b[j..].starts_with(b"*/") {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, i, j.min(b.len()));
            i = j;
        } else if let Some(end) = (b[i] == b'"' || b[i] == b'\'').then(|| literal_end(text, i)).flatten() {
            // Keep the quotes, blank what is between them.
            blank(&mut out, i + 1, end.saturating_sub(1).max(i + 1));
            i = end;
        } else {
            i += 1;
        }
    }
    String::from_utf8(out).expect("only whole characters were blanked")
}

/// The index just past the `}` that closes the `{` at `open` (the end, if none does).
fn matching_brace(code: &str, open: usize) -> usize {
    let mut depth = 0usize;
    for (i, c) in code.bytes().enumerate().skip(open) {
        match c {
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
    }
    code.len()
}

/// The byte ranges of the bodies of inline modules (`mod tests { … }`): a `super::`
/// inside one climbs out of it before it climbs out of the file's module.
fn inline_modules(code: &str) -> Vec<(usize, usize)> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    for (k, _) in code.match_indices("mod ") {
        if k > 0 && is_ident(b[k - 1]) {
            continue;
        }
        let after = &code[k + 4..];
        let name = ident(after.trim_start());
        let rest = after.trim_start()[name.len()..].trim_start();
        if !name.is_empty() && rest.starts_with('{') {
            let open = code.len() - rest.len();
            out.push((open, matching_brace(code, open)));
        }
    }
    out
}

/// The items of a path's tail after `crate::`: the tail itself for `geom::Ray…`, and
/// `Error`, `files::read` for `{Error, files::read}…`.
fn items(tail: &str) -> Vec<&str> {
    let Some(group) = tail.strip_prefix('{') else { return vec![tail] };
    let body = &group[..matching_brace(tail, 0).saturating_sub(2).min(group.len())];
    let (mut out, mut depth, mut start) = (Vec::new(), 0, 0);
    for (i, c) in body.bytes().enumerate() {
        match c {
            b'{' => depth += 1,
            b'}' => depth -= 1,
            b',' if depth == 0 => {
                out.push(body[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(body[start..].trim());
    out.into_iter().filter(|n| !n.is_empty()).collect()
}

/// The first name of each of a path tail's [`items`]: `geom`; `Error`, `files`.
fn first_names(tail: &str) -> Vec<&str> {
    items(tail).into_iter().map(ident).filter(|n| !n.is_empty()).collect()
}

/// Where the crate root's `pub use m::{A, b::B};` items come from: `A` → `m`, `B` → `m`.
fn root_reexports(lib_code: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for (k, _) in lib_code.match_indices("pub use ") {
        let stmt = &lib_code[k + "pub use ".len()..];
        let stmt = &stmt[..stmt.find(';').unwrap_or(stmt.len())];
        let module = ident(stmt);
        let Some(tail) = stmt[module.len()..].strip_prefix("::") else { continue };
        // Each leaf of `a::{B, c::D as E}` is re-exported by its last name: `B`, `E`.
        for leaf in tail.split([',', '{', '}']).map(str::trim).filter(|l| !l.is_empty() && !l.ends_with("::")) {
            let name = leaf.rsplit(" as ").next().unwrap_or(leaf);
            let name = name.rsplit("::").next().unwrap_or(name).trim();
            out.insert(ident(name).to_string(), module.to_string());
        }
    }
    out
}

/// What the crate root names: its top-level modules and the items it re-exports.
struct Root {
    tops: BTreeSet<String>,
    reexports: BTreeMap<String, String>,
}

impl Root {
    /// The top-level module `name` (right after the crate root) belongs to, if any.
    fn module_of(&self, name: &str) -> Option<String> {
        if self.tops.contains(name) { Some(name.to_string()) } else { self.reexports.get(name).cloned() }
    }
}

/// The top-level modules `code` (a file of module path `at`) reaches through `crate::`
/// and through `super::` chains that climb to the crate root.
fn references(code: &str, at: &[String], root: &Root) -> BTreeSet<String> {
    let b = code.as_bytes();
    let boundary = |k: usize| k == 0 || !is_ident(b[k - 1]) && b[k - 1] != b'$';
    let inline = inline_modules(code);
    let mut found = BTreeSet::new();
    for (k, _) in code.match_indices("crate::") {
        if boundary(k) {
            found.extend(first_names(&code[k + "crate::".len()..]).into_iter().filter_map(|n| root.module_of(n)));
        }
    }
    for (k, _) in code.match_indices("super::") {
        if !boundary(k) || code[..k].ends_with("super::") {
            continue;
        }
        let mut rest = &code[k..];
        let mut up = 0;
        while let Some(r) = rest.strip_prefix("super::") {
            up += 1;
            rest = r;
        }
        let depth = at.len() + inline.iter().filter(|(open, close)| (*open..*close).contains(&k)).count();
        if up >= depth {
            found.extend(first_names(rest).into_iter().filter_map(|n| root.module_of(n)));
        }
    }
    found
}

/// The Rust files under `dir`, sorted, leaving out build output (`target/`).
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut paths: Vec<PathBuf> = entries.map(|e| e.expect("a directory entry").path()).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "target") {
                rust_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn read(file: &Path) -> String {
    std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

/// Per top-level module of the library, the top-level modules its files reach, with
/// one file that does, for messages.
fn graph() -> BTreeMap<String, BTreeMap<String, PathBuf>> {
    let src = root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let lib: Vec<&PathBuf> = files.iter().filter(|f| !f.starts_with(src.join("bin"))).collect();
    let tops = lib.iter().filter_map(|f| module_path(&src, f).first().cloned()).collect();
    let root = Root { tops, reexports: root_reexports(&code_only(&read(&src.join("lib.rs")))) };
    assert!(root.tops.contains("geom") && root.reexports.contains_key("Error"), "src/lib.rs was not understood");
    let mut graph: BTreeMap<String, BTreeMap<String, PathBuf>> = BTreeMap::new();
    for file in lib {
        let at = module_path(&src, file);
        let Some(top) = at.first().cloned() else { continue };
        let entry = graph.entry(top.clone()).or_default();
        for r in references(&code_only(&read(file)), &at, &root) {
            if r != top {
                entry.entry(r).or_insert_with(|| file.clone());
            }
        }
    }
    graph
}

#[test]
fn layers_import_only_what_they_may() {
    let mut wrong = Vec::new();
    for (module, uses) in graph() {
        let Some(ok) = allowed(&module) else { continue };
        for (used, file) in uses {
            if !ok.contains(&used.as_str()) {
                wrong.push(format!("{module} imports {used} ({})", relative(&file)));
            }
        }
    }
    assert!(wrong.is_empty(), "layering broken:\n{}", wrong.join("\n"));
}

/// A cycle among `graph`'s modules, as `a → b → a`, if there is one.
fn find_cycle(graph: &BTreeMap<String, BTreeMap<String, PathBuf>>) -> Option<String> {
    // Depth-first search for a back edge, reporting the cycle it closes.
    fn visit<'a>(
        m: &'a str,
        graph: &'a BTreeMap<String, BTreeMap<String, PathBuf>>,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<String> {
        if let Some(at) = path.iter().position(|p| *p == m) {
            let mut cycle: Vec<&str> = path[at..].to_vec();
            cycle.push(m);
            return Some(cycle.join(" → "));
        }
        if !done.insert(m) {
            return None;
        }
        path.push(m);
        for used in graph.get(m).into_iter().flat_map(BTreeMap::keys) {
            if let Some(c) = visit(used, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|m| visit(m, graph, &mut Vec::new(), &mut done))
}

#[test]
fn modules_have_no_import_cycles() {
    if let Some(cycle) = find_cycle(&graph()) {
        panic!("import cycle: {cycle}");
    }
}

/// The functions of `code` (already [`code_only`]) longer than [`MAX_FN_LINES`], as
/// (name, lines): from the line of `fn` to the line of its body's closing brace.
fn long_functions(code: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    let b = code.as_bytes();
    for (k, _) in code.match_indices("fn ") {
        if k > 0 && is_ident(b[k - 1]) {
            continue;
        }
        let name = ident(code[k + 3..].trim_start());
        if name.is_empty() {
            continue;
        }
        // The body is the first `{` outside parentheses and brackets (`[f32; 3]`), unless
        // a `;` comes first: a declaration, which has none.
        let mut depth = 0i32;
        let start = k + 3;
        let open = code[start..].bytes().enumerate().find_map(|(i, c)| {
            match c {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b'{' | b';' if depth == 0 => return Some((start + i, c)),
                _ => {}
            }
            None
        });
        let Some((open, b'{')) = open else { continue };
        let lines = code[k..matching_brace(code, open)].lines().count();
        if lines > MAX_FN_LINES {
            out.push((name.to_string(), lines));
        }
    }
    out
}

/// Every Rust file the size rules cover.
fn sized_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in SIZED_DIRS {
        let dir = root().join(dir);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        }
    }
    files
}

#[test]
fn files_and_functions_stay_short() {
    let files = sized_files();
    assert!(files.iter().any(|f| f.ends_with("src/lib.rs")), "no sources found under {}", root().display());
    let (mut wrong, mut long_files, mut long_fns) = (Vec::new(), BTreeSet::new(), BTreeSet::new());
    for file in files {
        let text = read(&file);
        let rel = relative(&file);
        let lines = text.lines().count();
        if lines > MAX_FILE_LINES {
            long_files.insert(rel.clone());
            if !LONG_FILES.iter().any(|(f, _)| *f == rel) {
                wrong.push(format!("{rel}: {lines} lines (at most {MAX_FILE_LINES})"));
            }
        }
        for (name, n) in long_functions(&code_only(&text)) {
            let full = format!("{rel}::{name}");
            if !LONG_FUNCTIONS.iter().any(|(f, _)| *f == full) {
                wrong.push(format!("{rel}: fn {name} has {n} lines (at most {MAX_FN_LINES})"));
            }
            long_fns.insert(full);
        }
    }
    // An exception that no longer applies goes, so that the lists stay true.
    for (f, _) in LONG_FILES.iter().filter(|(f, _)| !long_files.contains(*f)) {
        wrong.push(format!("{f} is listed in LONG_FILES but is not long (or is gone)"));
    }
    for (f, _) in LONG_FUNCTIONS.iter().filter(|(f, _)| !long_fns.contains(*f)) {
        wrong.push(format!("{f} is listed in LONG_FUNCTIONS but is not long (or is gone)"));
    }
    assert!(wrong.is_empty(), "too long:\n{}", wrong.join("\n"));
}

/// The checker itself, on text whose answer is known: each rule catches a violation.
#[test]
fn the_checker_finds_paths_and_long_functions() {
    let tops: BTreeSet<String> = ["geom", "accel", "film", "scene", "shading", "error"].map(String::from).into();
    let lib = "pub mod error;\npub use error::{Error, Result};\npub use scene::load::{self as l, Scene as S};\n";
    let reexports = root_reexports(lib);
    assert_eq!(reexports.get("Result").map(String::as_str), Some("error"));
    assert_eq!(reexports.get("S").map(String::as_str), Some("scene"));
    assert_eq!(reexports.get("l").map(String::as_str), Some("scene"));
    let root = Root { tops, reexports };
    let set = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<BTreeSet<_>>();
    let at = vec!["shading".to_string(), "material".to_string()];
    let code = code_only(
        "use crate::geom::Ray; // crate::scene in a comment\nlet s = \"crate::film\";\nuse super::super::accel::Hit;\n",
    );
    assert_eq!(references(&code, &at, &root), set(&["geom", "accel"]));
    // One `super::` from shading/material.rs stays inside shading.
    assert!(references("use super::fresnel;", &at, &root).is_empty());
    // Groups, root re-exports, raw strings and char literals.
    let code = code_only("use crate::{Error, film::Film};\nlet t = r#\"a \"crate::scene\" b\"#;\nlet q = '\"';\n");
    assert_eq!(references(&code, &at, &root), set(&["error", "film"]));
    // Inside `mod tests { … }`, `super::super::` climbs out of the test module first.
    let code = "mod tests {\n    use super::super::scene::X;\n}\nuse super::super::scene::Y;\n";
    assert_eq!(references(code, &at, &root), set(&["scene"]));
    assert!(references(&code[..code.find("}\n").unwrap()], &at, &root).is_empty());
    // A cycle, and the layering of one module.
    let edge = |to: &str| BTreeMap::from([(to.to_string(), PathBuf::new())]);
    let cyclic = BTreeMap::from([("a".to_string(), edge("b")), ("b".to_string(), edge("a"))]);
    assert_eq!(find_cycle(&cyclic).as_deref(), Some("a → b → a"));
    assert!(find_cycle(&BTreeMap::from([("a".to_string(), edge("b"))])).is_none());
    assert!(!allowed("geom").unwrap().contains(&"scene"));
    // Long functions: counted in physical lines, array types in the signature, braces in
    // strings, multi-line literals and a declaration without a body.
    let long = format!("fn big(a: [f32; 3]) {{\n{}}}\nfn small() {{ 1 }}\nfn decl();\n", "x;\n".repeat(90));
    assert_eq!(long_functions(&code_only(&long)), vec![("big".to_string(), 92)]);
    let text = format!("fn text() {{\n    let s = \"}}{}\";\n}}\n", "\n".repeat(85));
    assert_eq!(long_functions(&code_only(&text)), vec![("text".to_string(), 88)]);
    assert!(long_functions(&code_only(&format!("fn f() {{\n{}}}\n", "x;\n".repeat(78)))).is_empty());
}

//! The sources of a crate as the checker reads them: every library file by module path, with
//! test code, comments and string literals removed, and the paths the text names (a small
//! lexer of its own: the check needs only comments, strings, paths and `use` trees).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A crate's sources: module path (segments) → the file's text with test code, comments and
/// strings removed.
pub type Sources = BTreeMap<Vec<String>, String>;

pub fn module(path: &str) -> Vec<String> {
    path.split("::").filter(|s| !s.is_empty()).map(str::to_string).collect()
}

/// Every library source file of the crate at `src`, by module path (the binary's `main.rs` is
/// another crate: it uses the library by its name).
pub fn read_crate(src: &Path) -> Sources {
    let mut files = Vec::new();
    collect(src, &mut files);
    let mut out = Sources::new();
    for f in files {
        let rel = f.strip_prefix(src).unwrap().with_extension("");
        let mut segs: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
        match segs.last().map(String::as_str) {
            Some("main" | "tests" | "testing") => continue,
            Some("lib") if segs.len() == 1 => segs.clear(),
            Some("mod") => {
                segs.pop();
            }
            _ => {}
        }
        out.insert(segs, strip(&std::fs::read_to_string(&f).unwrap()));
    }
    out
}

pub fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The text up to the first `#[cfg(test)]`, without comments, string and character literals.
pub fn strip(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    let c: Vec<char> = text.chars().collect();
    let (mut out, mut i) = (String::new(), 0);
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            i = skip_block_comment(&c, i);
        } else if c[i] == 'r' && (next == Some('"') || next == Some('#')) && !ident_char(c.get(i.wrapping_sub(1))) {
            i = skip_raw_string(&c, i);
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i = skip_string(&c, i);
            out.push_str("\"\"");
        } else if c[i] == '\'' && (c.get(i + 2) == Some(&'\'') || next == Some('\\')) {
            i = skip_char(&c, i);
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn ident_char(c: Option<&char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || *c == '_')
}

fn skip_block_comment(c: &[char], mut i: usize) -> usize {
    let mut depth = 0;
    while i + 1 < c.len() {
        if c[i] == '/' && c[i + 1] == '*' {
            depth += 1;
            i += 2;
        } else if c[i] == '*' && c[i + 1] == '/' {
            depth -= 1;
            i += 2;
            if depth == 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    c.len()
}

fn skip_raw_string(c: &[char], mut i: usize) -> usize {
    i += 1;
    let mut hashes = 0;
    while c.get(i) == Some(&'#') {
        hashes += 1;
        i += 1;
    }
    i += 1; // the opening quote
    while i < c.len() {
        if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        i += 1;
    }
    c.len()
}

fn skip_string(c: &[char], mut i: usize) -> usize {
    i += 1;
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    c.len()
}

fn skip_char(c: &[char], mut i: usize) -> usize {
    i += 1;
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '\'' => return i + 1,
            _ => i += 1,
        }
    }
    c.len()
}

/// Every path of `text`: those of `use` trees (braces expanded) and every other `a::b::c`.
pub fn paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = text;
    let mut plain = String::new();
    while let Some(at) = find_use(rest) {
        plain.push_str(&rest[..at]);
        let end = rest[at..].find(';').map_or(rest.len(), |e| at + e);
        expand(&rest[at + 3..end], &mut Vec::new(), &mut out);
        rest = &rest[end..];
    }
    plain.push_str(rest);
    let c: Vec<char> = plain.chars().collect();
    let mut i = 0;
    while i < c.len() {
        if (c[i].is_alphabetic() || c[i] == '_')
            && !ident_char(c.get(i.wrapping_sub(1)))
            && c.get(i.wrapping_sub(1)) != Some(&':')
        {
            let (path, end) = read_path(&c, i);
            if path.len() > 1 {
                out.push(path);
            }
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

/// The byte offset of the next `use` keyword.
fn find_use(text: &str) -> Option<usize> {
    let b = text.as_bytes();
    let mut from = 0;
    while let Some(k) = text[from..].find("use ") {
        let at = from + k;
        let before = if at == 0 { b' ' } else { b[at - 1] };
        if !(before.is_ascii_alphanumeric() || before == b'_') {
            return Some(at);
        }
        from = at + 4;
    }
    None
}

/// `a::b::c` starting at `i`: its segments and the index after it.
fn read_path(c: &[char], mut i: usize) -> (Vec<String>, usize) {
    let mut segs = Vec::new();
    loop {
        let start = i;
        while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
            i += 1;
        }
        segs.push(c[start..i].iter().collect());
        if c.get(i) == Some(&':')
            && c.get(i + 1) == Some(&':')
            && c.get(i + 2).is_some_and(|x| x.is_alphabetic() || *x == '_')
        {
            i += 2;
        } else {
            return (segs, i);
        }
    }
}

/// The paths of a `use` tree `tree` under `prefix`.
fn expand(tree: &str, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let tree = tree.trim();
    let (head, group) = match tree.find('{') {
        Some(b) => (&tree[..b], Some(&tree[b + 1..tree.rfind('}').unwrap_or(tree.len())])),
        None => (tree, None),
    };
    let head = head.split(" as ").next().unwrap_or("").trim().trim_end_matches("::");
    let n = prefix.len();
    prefix.extend(head.split("::").map(str::trim).filter(|s| !s.is_empty() && *s != "*").map(str::to_string));
    match group {
        Some(g) => {
            for item in split_top(g) {
                if item.trim() == "self" {
                    out.push(prefix.clone());
                } else {
                    expand(item, prefix, out);
                }
            }
        }
        None => out.push(prefix.clone()),
    }
    prefix.truncate(n);
}

/// `a, b::{c, d}, e` split at the commas outside braces.
fn split_top(g: &str) -> Vec<&str> {
    let (mut out, mut depth, mut start) = (Vec::new(), 0, 0);
    for (i, ch) in g.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(&g[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&g[start..]);
    out.into_iter().filter(|s| !s.trim().is_empty()).collect()
}

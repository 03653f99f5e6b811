//! The house rules on size (issue 17): no source file over 900 lines and no function over 200 lines in `src/`
//! or `exporters/src`, so that every function can be read at once. Lines are counted from a function's `fn`
//! line to its closing brace; braces inside strings, characters and comments are skipped.

use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 900;
const MAX_FN_LINES: usize = 200;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Each line with its code only: comments and the insides of string and character literals blanked, so that
/// only real braces remain.
fn code_lines(text: &str) -> Vec<String> {
    let (mut out, mut block_depth, mut raw_hashes): (Vec<String>, usize, Option<usize>) =
        (Vec::new(), 0, None);
    let mut in_str = false;
    for line in text.lines() {
        let c: Vec<char> = line.chars().collect();
        let mut s = String::new();
        let mut i = 0;
        while i < c.len() {
            if block_depth > 0 {
                if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    block_depth -= 1;
                    i += 2;
                } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    block_depth += 1;
                    i += 2;
                } else {
                    i += 1;
                }
            } else if let Some(h) = raw_hashes {
                if c[i] == '"' && c[i + 1..].iter().take(h).filter(|&&x| x == '#').count() == h {
                    raw_hashes = None;
                    i += 1 + h;
                } else {
                    i += 1;
                }
            } else if in_str {
                if c[i] == '\\' {
                    i += 2;
                } else {
                    in_str = c[i] != '"';
                    i += 1;
                }
            } else if c[i] == '/' && c.get(i + 1) == Some(&'/') {
                break;
            } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                block_depth = 1;
                i += 2;
            } else if c[i] == 'r' && matches!(c.get(i + 1), Some('"' | '#')) && !ident_before(&c, i)
            {
                let h = c[i + 1..].iter().take_while(|&&x| x == '#').count();
                if c.get(i + 1 + h) == Some(&'"') {
                    raw_hashes = Some(h);
                    i += 2 + h;
                } else {
                    s.push(c[i]);
                    i += 1;
                }
            } else if c[i] == '"' {
                in_str = true;
                i += 1;
            } else if c[i] == '\'' {
                // A character literal ('x', '\n', '\u{..}') or a lifetime ('a).
                let close = if c.get(i + 1) == Some(&'\\') {
                    c[i + 2..]
                        .iter()
                        .position(|&x| x == '\'')
                        .map(|p| i + 2 + p)
                } else if c.get(i + 2) == Some(&'\'') {
                    Some(i + 2)
                } else {
                    None
                };
                i = close.map_or(i + 1, |p| p + 1);
            } else {
                s.push(c[i]);
                i += 1;
            }
        }
        out.push(s);
    }
    out
}

fn ident_before(c: &[char], i: usize) -> bool {
    i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_')
}

/// `(name, first line, line count)` of every function with a body.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let lines = code_lines(text);
    let mut out = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        let Some(name) = fn_name(l) else { continue };
        // The body starts at the first `{` after the signature, unless a `;` ends it first (a declaration).
        let mut depth = 0usize;
        let mut started = false;
        'scan: for (j, m) in lines.iter().enumerate().skip(k) {
            let from = if j == k {
                l.find("fn ").unwrap_or(0)
            } else {
                0
            };
            for ch in m[from..].chars() {
                match ch {
                    ';' if !started => break 'scan,
                    '{' => {
                        depth += 1;
                        started = true;
                    }
                    '}' if started => {
                        depth -= 1;
                        if depth == 0 {
                            out.push((name.clone(), k + 1, j - k + 1));
                            break 'scan;
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    out
}

fn fn_name(line: &str) -> Option<String> {
    let mut rest = line.trim_start();
    for prefix in [
        "pub(crate) ",
        "pub(super) ",
        "pub ",
        "const ",
        "async ",
        "unsafe ",
        "extern \"C\" ",
    ] {
        rest = rest.strip_prefix(prefix).unwrap_or(rest);
    }
    let rest = rest.strip_prefix("fn ")?;
    let name: String = rest
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    (!name.is_empty()).then_some(name)
}

fn too_long() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("exporters/src"), &mut files);
    files.sort();
    let mut bad = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let rel = f.strip_prefix(root).unwrap().display();
        let n = text.lines().count();
        if n > MAX_FILE_LINES {
            bad.push(format!("{rel}: {n} lines (at most {MAX_FILE_LINES})"));
        }
        for (name, line, len) in functions(&text) {
            if len > MAX_FN_LINES {
                bad.push(format!(
                    "{rel}:{line}: fn {name} is {len} lines (at most {MAX_FN_LINES})"
                ));
            }
        }
    }
    bad
}

#[test]
fn no_file_or_function_is_too_long() {
    let bad = too_long();
    assert!(bad.is_empty(), "too long:\n{}", bad.join("\n"));
}

#[test]
fn the_counter_sees_function_bodies_and_skips_braces_in_strings_and_comments() {
    let src = "fn a() {\n    let s = \"}}}\";\n    // }\n    let c = '}';\n    /* } */\n}\n\nfn b(x: u8) -> u8;\n\npub(crate) fn c<'a>(x: &'a str) -> &'a str {\n    let r = r#\"}\"#;\n    x\n}\n";
    assert_eq!(
        functions(src),
        [("a".to_string(), 1, 6), ("c".to_string(), 10, 4)]
    );
    // Long enough to fail.
    let long = format!(
        "fn big() {{\n{}}}\n",
        "    let _ = 1;\n".repeat(MAX_FN_LINES)
    );
    assert_eq!(functions(&long)[0].2, MAX_FN_LINES + 2);
}

//! The code's shape, as docs/architecture.md states it: no function in
//! src/ over 80 lines and no file over 450, so that each piece can be read
//! whole; and no pointer to material outside the repository.

use std::path::{Path, PathBuf};

use crate::common::source::code;

const MAX_FUNCTION_LINES: usize = 80;
const MAX_FILE_LINES: usize = 450;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn all_sources() -> Vec<PathBuf> {
    let mut files = Vec::new();
    sources(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    files.sort();
    assert!(files.len() > 50, "found {} source files", files.len());
    files
}

/// (name, first line, length) of every function with a body.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let stripped = code(text);
    let lines: Vec<&str> = stripped.lines().collect();
    let mut found = Vec::new();
    for (i, &code) in lines.iter().enumerate() {
        let Some(at) = code.find("fn ") else { continue };
        let before = code[..at].trim();
        let keywords = ["", "pub", "const", "unsafe", "async", "extern"];
        let qualified = before.split_whitespace().all(|w| {
            keywords.contains(&w) || w.starts_with("pub(") || w == "\"\"" || w == "extern"
        });
        if !qualified || !(at == 0 || code[..at].ends_with(' ')) {
            continue;
        }
        let name: String = code[at + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i32, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            let c = *l;
            if !opened && c.trim_end().ends_with(';') && !c.contains('{') {
                break; // a declaration without a body
            }
            for ch in c.chars() {
                match ch {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth <= 0 {
                found.push((name.clone(), i + 1, j - i + 1));
                break;
            }
        }
    }
    found
}

#[test]
fn the_scanner_measures_functions_and_skips_literals() {
    let text = "fn a() {\n    let s = \"}\";\n    let c = '{';\n}\n\npub(crate) fn b<'x>(y: &'x str) -> &'x str {\n    // } in a comment\n    y\n}\n";
    assert_eq!(
        functions(text),
        [("a".to_string(), 1, 4), ("b".to_string(), 6, 4)]
    );
}

#[test]
fn no_function_in_src_is_longer_than_80_lines() {
    let mut long = Vec::new();
    let mut seen = 0;
    for path in all_sources() {
        let text = std::fs::read_to_string(&path).unwrap();
        for (name, line, len) in functions(&text) {
            seen += 1;
            if len > MAX_FUNCTION_LINES {
                long.push(format!("{}:{line} {name}: {len} lines", path.display()));
            }
        }
    }
    assert!(seen > 500, "the scanner found only {seen} functions");
    assert!(long.is_empty(), "split these:\n{}", long.join("\n"));
}

#[test]
fn no_file_in_src_is_longer_than_450_lines() {
    let long: Vec<String> = all_sources()
        .into_iter()
        .filter_map(|p| {
            let n = std::fs::read_to_string(&p).unwrap().lines().count();
            (n > MAX_FILE_LINES).then(|| format!("{}: {n} lines", p.display()))
        })
        .collect();
    assert!(long.is_empty(), "split these:\n{}", long.join("\n"));
}

#[test]
fn nothing_points_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = all_sources();
    files.push(root.join("README.md"));
    let mut hits = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        for (i, line) in text.lines().enumerate() {
            let issue = line
                .match_indices("issue ")
                .any(|(at, _)| line[at + 6..].starts_with(|c: char| c.is_ascii_digit()));
            if issue || line.contains("MODEL.md") || line.contains("../shared") {
                hits.push(format!("{}:{}: {line}", path.display(), i + 1));
            }
        }
    }
    assert!(hits.is_empty(), "{}", hits.join("\n"));
    // The decisions the code cites (D1–D12) are defined in the repository.
    let decisions = std::fs::read_to_string(root.join("docs/decisions.md")).unwrap();
    for d in 1..=12 {
        assert!(
            decisions.contains(&format!("D{d}")),
            "docs/decisions.md lacks D{d}"
        );
    }
}

//! Pages of the docs that tests keep true: generated regions, quoted
//! figures and the wrapping the pages use.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Checks (or, when blessing, writes) the region `name` of `page`.
pub fn region(page: &str, name: &str, text: &str) {
    let path = root().join(page);
    let doc = std::fs::read_to_string(&path).unwrap();
    let (open, close) = (
        format!("<!-- generated: {name} -->\n"),
        format!("<!-- end: {name} -->"),
    );
    let start = doc
        .find(&open)
        .unwrap_or_else(|| panic!("{page} has no region {name}"))
        + open.len();
    let end = start + doc[start..].find(&close).expect("the region is closed");
    let want = format!("{}\n", text.trim_end());
    if std::env::var_os("STICKLEG_BLESS_DOCS").is_some() {
        let new = format!("{}{want}{}", &doc[..start], &doc[end..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        &doc[start..end],
        want,
        "{page}, region {name}: the page says otherwise than the commands give now (STICKLEG_BLESS_DOCS=1 writes it)"
    );
}

/// Asserts that `page` quotes `fragment` (a figure a test measured, as the
/// prose writes it).
pub fn quotes(page: &str, fragment: &str) {
    let doc = std::fs::read_to_string(root().join(page)).unwrap();
    let flat = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(fragment),
        "{page} should say `{fragment}` (measured now)"
    );
}

/// Prose wrapped at 76 columns, as the pages are.
pub fn wrap(text: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > 76 {
            out.push_str(&line);
            out.push('\n');
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(&line);
    out
}

/// A whole number with its thousands apart: 494 803.
pub fn grouped(n: &str) -> String {
    let mut out = String::new();
    for (i, c) in n.chars().enumerate() {
        if i > 0 && (n.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// A results table's header and rows (comment lines skipped).
pub fn csv_table(text: &str) -> (Vec<&str>, Vec<Vec<&str>>) {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap_or("").split(',').collect();
    (header, lines.map(|l| l.split(',').collect()).collect())
}

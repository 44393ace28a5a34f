//! Rust source reduced to its code, for the tests that scan src/ (the
//! floors of the imports, the length of functions).

/// `text` with every `//` comment dropped, every string literal made `""`
/// and every character literal made `' '`, its line breaks kept: what is
/// left is code, so a brace, a semicolon or a `crate::` path inside a
/// literal or a comment is not counted. Lifetimes (`'a`) are kept.
pub fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            '"' => {
                while let Some(d) = chars.next() {
                    match d {
                        // An escape, among them a `\` continuation: the
                        // line break it escapes is kept.
                        '\\' => out.extend(chars.next().filter(|&e| e == '\n')),
                        '"' => break,
                        '\n' => out.push('\n'),
                        _ => {}
                    }
                }
                out.push_str("\"\"");
            }
            '\'' => {
                // A char literal ('x', '\n', '\u{7f}', '{'), not a lifetime ('a).
                let rest: String = chars.clone().take(10).collect();
                let len = if rest.starts_with('\\') && rest.len() > 2 {
                    // The escaped character, then the closing quote.
                    rest.get(2..).and_then(|r| r.find('\'')).map(|i| i + 3)
                } else if rest.chars().nth(1) == Some('\'') {
                    Some(rest.chars().next().map_or(0, char::len_utf8) + 1)
                } else {
                    None
                };
                match len {
                    Some(n) => {
                        let mut taken = 0;
                        while taken < n {
                            taken += chars.next().map_or(n, char::len_utf8);
                        }
                        out.push_str("' '");
                    }
                    None => out.push('\''),
                }
            }
            _ => out.push(c),
        }
    }
    out
}

#[test]
fn literals_and_comments_are_blanked_and_lines_kept() {
    assert_eq!(
        code("let s = \"crate::x\"; // crate::y\nlet c = '{'; let e = '\\''; fn f<'a>() {}\n"),
        "let s = \"\"; \nlet c = ' '; let e = ' '; fn f<'a>() {}\n"
    );
    assert_eq!(code("\"a\nb\" x\n"), "\n\"\" x\n");
    // A `\` continuation inside a literal keeps the line it ends.
    assert_eq!(
        code("let s = \"a \\\n   b \\\n   c\";\nok\n"),
        "let s = \n\n\"\";\nok\n"
    );
    assert_eq!(
        code("let q = '\"'; let u = '\\u{7f}'; ok\n"),
        "let q = ' '; let u = ' '; ok\n"
    );
}

//! `stickleg view`: one self-contained HTML page that animates a run.
//!
//! The page is the template `page.html` with its style sheet, its script
//! and the run's data (see [`data`]) written into it: it loads nothing
//! else, so it opens offline, from a mail attachment or a CI artefact.
//! The script draws on two canvases: the leg (a top view turning with α,
//! a side view with β, the four muscles shaded by their moduli) and the
//! time-aligned traces (motoneuron rasters, C1–C4, α, β).

pub mod data;
pub mod gif;

use std::fmt::Display;

pub use data::{ViewData, Window};

const PAGE: &str = include_str!("page.html");
const STYLE: &str = include_str!("view.css");
const SCRIPT: &str = include_str!("view.js");

/// Why a folder cannot be shown, worded for the user: all are bad input.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// A file or column the view needs is not there.
    #[error("{0}")]
    Missing(String),
    /// A file that is there but breaks a rule, with its place.
    #[error("{place}: {rule}")]
    Bad { place: String, rule: String },
    /// The window flags do not fit the trace.
    #[error("{0}")]
    Range(String),
}

impl ViewError {
    pub fn bad(place: impl Display, rule: impl Display) -> ViewError {
        ViewError::Bad {
            place: place.to_string(),
            rule: rule.to_string(),
        }
    }
}

/// Text safe inside HTML element content and attribute values.
fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page for `data`.
pub fn render(data: &ViewData) -> String {
    let json = serde_json::to_string(data).expect("view data serialise");
    // Inside <script>, "</script" or "<!--" in a string would end or
    // change the element; `<` can only occur inside JSON strings, where
    // \u003c is the same character.
    let json = json.replace('<', "\\u003c");
    let title = if data.title.is_empty() {
        "stickleg run".to_string()
    } else {
        data.title.clone()
    };
    fill(
        PAGE,
        &[
            ("title", &escape_html(&title)),
            ("description", &escape_html(&data.description)),
            ("style", STYLE),
            ("script", SCRIPT),
            ("data", &json),
        ],
    )
}

/// The template with each `{{name}}` replaced, in one pass over the
/// template (so nothing inside a value is ever taken for a placeholder).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        let end = rest[start..].find("}}").map(|e| start + e);
        let name = end.map(|e| &rest[start + 2..e]);
        match values.iter().find(|(k, _)| Some(*k) == name) {
            Some((_, v)) => {
                out.push_str(&rest[..start]);
                out.push_str(v);
                rest = &rest[end.unwrap() + 2..];
            }
            None => {
                out.push_str(&rest[..start + 2]);
                rest = &rest[start + 2..];
            }
        }
    }
    out.push_str(rest);
    out
}

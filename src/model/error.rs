//! Errors of model files: each names the JSON path and the rule broken.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A scenario or model file that cannot be read (its path says which).
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Not JSON, an unknown or missing field, or a wrong type.
    #[error("{file}: at `{path}`: {message}")]
    Parse {
        file: String,
        path: String,
        message: String,
    },
    /// Parsed, but a value breaks a rule of the model.
    #[error("{file}: `{path}`: {rule}, got {got}")]
    Invalid {
        file: String,
        path: String,
        rule: String,
        got: String,
    },
    /// Valid, but without a cell or input a command needs.
    #[error("{file}: {needed_by} needs {missing}, which the model does not have")]
    Lacks {
        file: String,
        needed_by: String,
        missing: String,
    },
}

impl ModelError {
    /// A value of `file` at `path` that breaks `rule`; `got` shows what was found.
    pub fn invalid(
        file: &str,
        path: impl Into<String>,
        rule: impl Into<String>,
        got: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            file: file.to_string(),
            path: path.into(),
            rule: rule.into(),
            got: got.into(),
        }
    }

    /// The JSON path the error refers to, if any.
    pub fn json_path(&self) -> Option<&str> {
        match self {
            Self::Parse { path, .. } | Self::Invalid { path, .. } => Some(path),
            Self::Io { .. } | Self::Lacks { .. } => None,
        }
    }

    /// The error with its JSON path rewritten by `f` (a path of a migrated
    /// file named where the file on disk has it).
    pub(crate) fn map_path(mut self, f: impl Fn(&str) -> String) -> Self {
        if let Self::Parse { path, .. } | Self::Invalid { path, .. } = &mut self {
            *path = f(path);
        }
        self
    }
}

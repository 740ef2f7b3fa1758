//! The engine's error type. Every message names what was wrong and, where it
//! helps, what would be accepted instead.

use std::path::PathBuf;

/// Errors the engine reports to the CLI and the app.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("the text is empty: type at least one letter")]
    EmptyText,
    #[error(
        "the font has no glyph for {chars}; supported: a-z, A-Z, 0-9, space, newline and basic punctuation"
    )]
    UnsupportedCharacters { chars: String },
    #[error("the text has {count} letters, more than the limit of {limit}")]
    TooManyLetters { count: usize, limit: usize },
    #[error("no silhouette matches the prompt \"{prompt}\"; closest prompts: {suggestions}")]
    UnknownPrompt { prompt: String, suggestions: String },
    #[error("the prompt is empty: name a figure such as \"camel\", or give a silhouette file")]
    EmptyPrompt,
    #[error("cannot read silhouette file {path}: {reason}")]
    Silhouette { path: PathBuf, reason: String },
    #[error("invalid parameter {field}: {reason}")]
    InvalidParam { field: String, reason: String },
    #[error("cannot parse parameters from {source_name}: {reason}")]
    ParamsFile { source_name: String, reason: String },
    #[error("invalid layout: {0}")]
    Layout(String),
    #[error("invalid project: {0}")]
    Project(String),
    #[error("the optimisation stopped at iteration {iteration}: {what} became non-finite; the last finite state is kept")]
    NonFinite { iteration: usize, what: String },
    #[error("Stage 2: {0}")]
    Stage2(crate::stage2::Stage2Error),
    #[error("readability scorer: {0}")]
    Scorer(#[from] crate::scorer::ScorerError),
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Other(String),
}

/// The engine's result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn param(field: &str, reason: impl Into<String>) -> Self {
        Error::InvalidParam {
            field: field.to_owned(),
            reason: reason.into(),
        }
    }
}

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
    #[error(
        "the prompt has {count} characters, more than the limit of {limit}: name the figure in a few words"
    )]
    PromptTooLong { count: usize, limit: usize },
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
    Stage2(#[from] Stage2Error),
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
    #[error("cannot {what} the output folder {path}: {source}")]
    OutputFolder {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error("the prior in {dir}: {reason}")]
    Prior { dir: PathBuf, reason: String },
    #[error("device {device}: {reason}")]
    Device { device: String, reason: String },
    #[error("not enough memory: {0}")]
    Budget(String),
    #[error("{0}")]
    Other(String),
}

/// An error and its causes in one line, each message once: the engine's
/// messages already include their cause (`path: reason`), so printing the
/// chain as is (`{:#}`) would say the reason twice.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let m = c.to_string();
        if !out.contains(&m) {
            out.push_str(": ");
            out.push_str(&m);
        }
        cause = c.source();
    }
    out
}

/// Why Stage 2 refused its input (its settings are checked where they are
/// made, `Stage2Config::from_params`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Stage2Error {
    /// Width or height is 0.
    #[error("output image is empty ({width}×{height})")]
    EmptyImage { width: usize, height: usize },
    /// Width or height exceeds [`crate::params::MAX_OUTPUT_SIZE`].
    #[error("output image {width}×{height} is too large: each side must be at most {limit} px")]
    TooLarge {
        width: usize,
        height: usize,
        limit: usize,
    },
    /// A buffer's length differs from what the image size asks for.
    #[error("{what} has {got} values, expected {expected}")]
    SizeMismatch {
        what: String,
        expected: usize,
        got: usize,
    },
    /// The input has no letters.
    #[error("no letters to realise")]
    NoLetters,
    /// A letter's geometry is unusable (no joints, bad edge, NaN, ...).
    #[error("letter {letter}: {reason}")]
    InvalidLetter { letter: usize, reason: String },
}

/// The engine's result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A file that could not be written, with the encoder's or the system's error.
    pub fn write(path: impl Into<PathBuf>, source: impl std::error::Error + Send + Sync + 'static) -> Self {
        Error::Write {
            path: path.into(),
            source: Box::new(source),
        }
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_says_each_cause_once_and_keeps_the_source() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Error::io("/x/project.json", io);
        assert_eq!(one_line(&e), "/x/project.json: no such file");
        let source = std::error::Error::source(&e).map(ToString::to_string);
        assert_eq!(
            source.as_deref(),
            Some("no such file"),
            "the I/O error is kept as the source"
        );

        let enc = std::io::Error::other("disk full");
        let w = Error::write("/x/a.png", enc);
        assert_eq!(one_line(&w), "cannot write /x/a.png: disk full");
    }

    #[test]
    fn too_large_names_the_limit() {
        let e = Stage2Error::TooLarge {
            width: 9000,
            height: 10,
            limit: crate::params::MAX_OUTPUT_SIZE,
        };
        assert!(e.to_string().contains("8192"), "{e}");
    }
}

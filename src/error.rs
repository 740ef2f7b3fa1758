//! The engine's error type. Every message names what was wrong and, where it
//! helps, what would be accepted instead.

use std::path::PathBuf;

/// Errors the engine reports to the CLI and the app.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The text has no letter.
    #[error("the text is empty: type at least one letter")]
    EmptyText,
    /// The text has characters the font has no glyph for.
    #[error("the font \"{font}\" has no glyph for {chars}; with it Telligram draws {supported}")]
    UnsupportedCharacters {
        /// The font (`layout.font`).
        font: String,
        /// What kind of characters Telligram draws with that kind of font.
        supported: &'static str,
        /// Those characters, each once: quoted, with their code points.
        chars: String,
    },
    /// The font `layout.font` names cannot be used.
    #[error("the font \"{font}\" cannot be used: {reason}")]
    Font {
        /// The font as the settings name it.
        font: String,
        /// What is wrong.
        reason: String,
    },
    /// The text has more letters than `layout.max_letters` allows.
    #[error("the text has {count} letters, more than the limit of {limit}")]
    TooManyLetters {
        /// Letters in the text.
        count: usize,
        /// The most allowed.
        limit: usize,
    },
    /// The silhouette library has nothing for the prompt, not even through WordNet.
    #[error("no silhouette matches the prompt \"{prompt}\"; closest prompts: {suggestions}")]
    UnknownPrompt {
        /// The prompt as given.
        prompt: String,
        /// The closest library names, comma-separated (`none` when there are none).
        suggestions: String,
    },
    /// The prompt is empty and no silhouette file is given.
    #[error("the prompt is empty: name a figure such as \"camel\", or give a silhouette file")]
    EmptyPrompt,
    /// The prompt is longer than the lookup accepts.
    #[error(
        "the prompt has {count} characters, more than the limit of {limit}: name the figure in a few words"
    )]
    PromptTooLong {
        /// Characters in the prompt.
        count: usize,
        /// The most allowed.
        limit: usize,
    },
    /// A user's silhouette file (SVG or PNG) could not be read or used.
    #[error("cannot read silhouette file {path}: {reason}")]
    Silhouette {
        /// The file.
        path: PathBuf,
        /// What was wrong with it.
        reason: String,
    },
    /// A setting is out of its range or inconsistent with another.
    #[error("invalid parameter {field}: {reason}")]
    InvalidParam {
        /// The setting's path, such as `stage1.steps`.
        field: String,
        /// What was wrong and what is accepted.
        reason: String,
    },
    /// A TOML or JSON settings text could not be parsed (unknown keys included).
    #[error("cannot parse parameters from {source_name}: {reason}")]
    ParamsFile {
        /// Where the text came from: a path or a description.
        source_name: String,
        /// The parser's message.
        reason: String,
    },
    /// A layout or a saved state that does not fit the text (poses, joints, bounds).
    #[error("invalid layout: {0}")]
    Layout(String),
    /// A project file that cannot be opened (version, fields, state).
    #[error("invalid project: {0}")]
    Project(String),
    /// Stage 1 met a NaN or an infinity and stopped.
    #[error("the optimisation stopped at iteration {iteration}: {what} became non-finite; the last finite state is kept")]
    NonFinite {
        /// The iteration it stopped at.
        iteration: usize,
        /// The quantity that became non-finite.
        what: String,
    },
    /// Stage 2 refused its input.
    #[error("Stage 2: {0}")]
    Stage2(#[from] Stage2Error),
    /// The readability scorer failed (its weights, training or evaluation).
    #[error("readability scorer: {0}")]
    Scorer(#[from] crate::scorer::ScorerError),
    /// A libtorch call failed.
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A job's output folder could not be made or replaced.
    #[error("cannot {what} the output folder {path}: {source}")]
    OutputFolder {
        /// What could not be done to it: `create` or `write to`.
        what: &'static str,
        /// The folder.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// An output file could not be written (an encoder's error or the system's).
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A TorchScript prior's folder is unusable, or the prior cannot serve the run.
    #[error("the prior in {dir}: {reason}")]
    Prior {
        /// The prior's folder.
        dir: PathBuf,
        /// What was wrong.
        reason: String,
    },
    /// The requested device (`cpu`, `cuda:N`) cannot be used.
    #[error("device {device}: {reason}")]
    Device {
        /// The device as named in the settings.
        device: String,
        /// Why not.
        reason: String,
    },
    /// The run would need more memory than is free; the message names what to lower.
    #[error("not enough memory: {0}")]
    Budget(String),
    /// Anything else, with its whole message (embedded assets, encoders, parsers).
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
    EmptyImage {
        /// Width in px.
        width: usize,
        /// Height in px.
        height: usize,
    },
    /// Width or height exceeds `crate::params::MAX_OUTPUT_SIZE`.
    #[error("output image {width}×{height} is too large: each side must be at most {limit} px")]
    TooLarge {
        /// Width in px.
        width: usize,
        /// Height in px.
        height: usize,
        /// The largest side allowed, px.
        limit: usize,
    },
    /// A buffer's length differs from what the image size asks for.
    #[error("{what} has {got} values, expected {expected}")]
    SizeMismatch {
        /// The buffer.
        what: String,
        /// Its length for this image size.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// The input has no letters.
    #[error("no letters to realise")]
    NoLetters,
    /// A letter's geometry is unusable (no joints, bad edge, NaN, ...).
    #[error("letter {letter}: {reason}")]
    InvalidLetter {
        /// The letter's index in the input.
        letter: usize,
        /// What is wrong with it.
        reason: String,
    },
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

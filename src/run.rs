//! [`Run`]: one run as plain data — the text, where its silhouettes come
//! from, the seed, the params, the hand-set poses and the pins. The project
//! file, the app's document, the CLI's jobs and the app's worker and Stage 2
//! requests all hold a `Run`; nothing else describes one.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::layout::Pose;
use crate::params::Params;

/// Where a run's silhouettes come from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Silhouette {
    /// A word the silhouette library resolves (`camel`).
    Prompt(String),
    /// A user's SVG or PNG file.
    File(PathBuf),
}

impl Silhouette {
    /// What a user typed: a name ending in `.svg`/`.png` is a file, anything
    /// else a library prompt (trimmed).
    pub fn from_typed(s: &str) -> Self {
        let t = s.trim();
        let lower = t.to_ascii_lowercase();
        if lower.ends_with(".svg") || lower.ends_with(".png") {
            Silhouette::File(PathBuf::from(t))
        } else {
            Silhouette::Prompt(t.to_owned())
        }
    }

    /// As a user would type it (the prompt, or the file's path).
    pub fn typed(&self) -> String {
        match self {
            Silhouette::Prompt(p) => p.clone(),
            Silhouette::File(p) => p.display().to_string(),
        }
    }

    /// The user's file, if the silhouette is one.
    pub fn file(&self) -> Option<&Path> {
        match self {
            Silhouette::File(p) => Some(p),
            Silhouette::Prompt(_) => None,
        }
    }

    /// Whether nothing was named.
    pub fn is_empty(&self) -> bool {
        match self {
            Silhouette::Prompt(p) => p.trim().is_empty(),
            Silhouette::File(p) => p.as_os_str().is_empty(),
        }
    }
}

impl Default for Silhouette {
    fn default() -> Self {
        Silhouette::Prompt(String::new())
    }
}

/// One run of the pipeline, as plain data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Run {
    /// The text to lay out (lines split at newlines).
    pub text: String,
    /// The figure: a library prompt or a user's file.
    pub silhouette: Silhouette,
    /// The seed of every random choice of the run.
    pub seed: u64,
    /// The settings.
    pub params: Params,
    /// Per-letter initial poses set by hand (reading order); `None` where the
    /// automatic layout applies.
    pub overrides: Vec<Option<Pose>>,
    /// Pinned letters (reading order), also before Stage 1 has run.
    pub pins: Vec<bool>,
}

impl Run {
    /// A run of `text` towards `silhouette` (as typed: a prompt or a file).
    pub fn new(text: &str, silhouette: &str, seed: u64, params: Params) -> Self {
        Run {
            text: text.to_owned(),
            silhouette: Silhouette::from_typed(silhouette),
            seed,
            params,
            overrides: Vec::new(),
            pins: Vec::new(),
        }
    }

    /// "TEXT — prompt", for titles and reports.
    pub fn title(&self) -> String {
        format!("{} — {}", self.text.replace('\n', " "), self.silhouette.typed())
    }
}

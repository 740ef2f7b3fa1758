//! The project file (`project.json`): what the CLI writes and the app opens —
//! text, prompt, seed, params, hand-placed poses and the Stage 1 state.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::layout::Pose;
use crate::params::Params;
use crate::stage1::State;

/// The current project file version.
pub const VERSION: u32 = 1;

/// An editable project.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Project {
    pub version: u32,
    pub text: String,
    /// A library prompt, or the path of a silhouette file.
    pub prompt: String,
    pub seed: u64,
    #[serde(default)]
    pub params: Params,
    /// Per-letter initial poses set by hand (reading order), where set.
    #[serde(default)]
    pub overrides: Vec<Option<Pose>>,
    /// Pinned letters (reading order), also before Stage 1 has run.
    #[serde(default)]
    pub pins: Vec<bool>,
    /// The Stage 1 state, once it has run.
    #[serde(default)]
    pub state: Option<State>,
}

impl Project {
    pub fn new(text: &str, prompt: &str, seed: u64, params: Params) -> Self {
        Project {
            version: VERSION,
            text: text.to_owned(),
            prompt: prompt.to_owned(),
            seed,
            params,
            overrides: Vec::new(),
            pins: Vec::new(),
            state: None,
        }
    }

    /// Parses and checks a project; the message says what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        let p: Project = serde_json::from_str(text)
            .map_err(|e| Error::Project(format!("not a Telligram project file: {e}")))?;
        if p.version != VERSION {
            return Err(Error::Project(format!(
                "project file version {} is not supported (this build reads version {VERSION})",
                p.version
            )));
        }
        p.params.validate()?;
        Ok(p)
    }

    /// Reads a project file; the file is never modified.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_json(&text).map_err(|e| match e {
            Error::Project(m) => Error::Project(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Writes the project atomically (a temporary file, then a rename), so a
    /// crash mid-write never leaves a half-written project behind.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Other(e.to_string()))?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text + "\n").map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    }
}

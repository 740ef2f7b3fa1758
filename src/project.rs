//! The project file (`project.json`): what the CLI writes and the app opens —
//! a [`Run`] (text, silhouette, seed, params, hand-placed poses, pins) and the
//! Stage 1 state.
//!
//! Version 2 names the silhouette as `"silhouette": {"prompt": "camel"}` or
//! `{"file": "shape.svg"}`; version 1 files (a `"prompt"` string that was a
//! library word or a path) still open. A job also writes `"iou"`: the state's
//! IoU with the prompt's silhouettes as it measured it, so `telligram realize`
//! reports it without reading the silhouette library (optional: files without
//! it, such as the app's, open as before).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::layout::Pose;
use crate::params::Params;
use crate::run::{Run, Silhouette};
use crate::stage1::State;

/// The current project file version.
pub const VERSION: u32 = 2;

/// An editable project: a run and, once Stage 1 ran, its state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Project {
    pub run: Run,
    /// The Stage 1 state, once it has run.
    pub state: Option<State>,
    /// Best IoU of the state's occupancy (particle 0, semantic resolution)
    /// with the prompt's silhouettes, measured by the job that saved it;
    /// `None` where nobody measured it (the app does not) or without a state.
    pub iou: Option<f64>,
}

/// The file as written (version 2) or read (1 or 2).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectFile {
    version: u32,
    text: String,
    /// Version 1: a library prompt, or the path of a silhouette file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    prompt: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    silhouette: Option<Silhouette>,
    seed: u64,
    #[serde(default)]
    params: Params,
    #[serde(default)]
    overrides: Vec<Option<Pose>>,
    #[serde(default)]
    pins: Vec<bool>,
    #[serde(default)]
    state: Option<State>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    iou: Option<f64>,
}

impl Project {
    pub fn new(run: Run) -> Self {
        Project {
            run,
            state: None,
            iou: None,
        }
    }

    /// Parses and checks a project; the message says what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        let f: ProjectFile = serde_json::from_str(text)
            .map_err(|e| Error::Project(format!("not a Telligram project file: {e}")))?;
        let silhouette = match (f.version, f.silhouette, f.prompt) {
            (1, None, Some(p)) => Silhouette::from_typed(&p),
            (2, Some(s), None) => s,
            (1 | 2, _, _) => {
                return Err(Error::Project(format!(
                    "a version {} project names its silhouette with {}",
                    f.version,
                    if f.version == 1 {
                        "\"prompt\""
                    } else {
                        "\"silhouette\""
                    }
                )))
            }
            (v, _, _) => {
                return Err(Error::Project(format!(
                    "project file version {v} is not supported (this build reads versions 1 and {VERSION})"
                )))
            }
        };
        f.params.validate()?;
        if let Some(iou) = f.iou.filter(|v| !(0.0..=1.0).contains(v)) {
            return Err(Error::Project(format!(
                "\"iou\" must be between 0 and 1, got {iou}"
            )));
        }
        Ok(Project {
            run: Run {
                text: f.text,
                silhouette,
                seed: f.seed,
                params: f.params,
                overrides: f.overrides,
                pins: f.pins,
            },
            // An IoU describes a state: without one it means nothing.
            iou: f.state.as_ref().and(f.iou),
            state: f.state,
        })
    }

    /// The file's text (version 2).
    pub fn to_json(&self) -> Result<String> {
        let r = &self.run;
        let f = ProjectFile {
            version: VERSION,
            text: r.text.clone(),
            prompt: None,
            silhouette: Some(r.silhouette.clone()),
            seed: r.seed,
            params: r.params.clone(),
            overrides: r.overrides.clone(),
            pins: r.pins.clone(),
            state: self.state.clone(),
            iou: self.state.as_ref().and(self.iou),
        };
        serde_json::to_string_pretty(&f).map_err(|e| Error::Other(format!("cannot write the project: {e}")))
    }

    /// Reads a project file; the file is never modified.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_PROJECT_BYTES, "a project file")?;
        Self::from_json(&text).map_err(|e| match e {
            Error::Project(m) => Error::Project(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Writes the project atomically (a temporary file, then a rename), so a
    /// crash mid-write never leaves a half-written project behind.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json()?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text + "\n").map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    }
}

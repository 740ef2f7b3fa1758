//! The project file (`project.json`) and what it holds: a [`Project`], a
//! [`Run`] (text, silhouette, seed, params, hand-placed poses, pins) with its
//! Stage 1 state — the one type the CLI's jobs, the app's document and the
//! app's worker and Stage 2 requests all hold.
//!
//! Version 2 names the silhouette as `"silhouette": {"prompt": "camel"}` or
//! `{"file": "shape.svg"}`; version 1 files (a `"prompt"` string that was a
//! library word or a path) still open. A job also writes `"iou"`: the state's
//! IoU with the prompt's silhouettes as it measured it, so `telligram realize`
//! reports it without reading the silhouette library (optional: files without
//! it, such as the app's, open as before); [`ProjectFile`] is the file with it.
//! `"controls"` holds the designer's [`Controls`] as they were chosen; a file
//! without them (older ones, or a params file's run) reads them back from its
//! params and seed ([`Controls::from_run`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::controls::Controls;
use crate::error::{Error, Result};
use crate::layout::Pose;
use crate::params::Params;
use crate::run::{Run, Silhouette};
use crate::stage1::State;

/// The current project file version.
pub(crate) const VERSION: u32 = 2;

/// A run and, once Stage 1 ran, its state: an editable project.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Project {
    /// The run (its pins are the ones chosen before a run starts; a run's
    /// pins live in its state, and [`set_pinned`](Self::set_pinned) keeps the
    /// two alike).
    pub run: Run,
    /// The Stage 1 state, once it has run (a run continues from it).
    pub state: Option<State>,
    /// The controls as the designer chose them (the run's params hold what
    /// they mean; [`Controls::apply_to_run`]).
    pub controls: Controls,
}

/// A project as its file holds it: with the IoU the job that saved it measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProjectFile {
    /// The project.
    pub project: Project,
    /// Best IoU of the state's occupancy (particle 0, semantic resolution)
    /// with the prompt's silhouettes, measured by the job that saved it;
    /// `None` where nobody measured it (the app does not) or without a state.
    pub iou: Option<f64>,
}

/// The file as written (version 2) or read (1 or 2).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileJson {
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    controls: Option<Controls>,
}

impl Project {
    /// A run that has not started.
    pub fn new(run: Run) -> Self {
        let controls = Controls::from_run(&run);
        Project {
            run,
            state: None,
            controls,
        }
    }

    /// A run and the state it ended in; the run's pins become the state's
    /// (the letters pinned as it ended).
    pub fn ended(mut run: Run, state: State) -> Self {
        run.pins = state.pins();
        let controls = Controls::from_run(&run);
        Project {
            run,
            state: Some(state),
            controls,
        }
    }

    /// Parses and checks a project file (see [`ProjectFile::from_json`]).
    pub fn from_json(text: &str) -> Result<Self> {
        ProjectFile::from_json(text).map(|f| f.project)
    }

    /// The file's text (version 2), with no IoU.
    pub fn to_json(&self) -> Result<String> {
        ProjectFile::new(self.clone()).to_json()
    }

    /// Reads a project file (see [`ProjectFile::load`]).
    pub fn load(path: &Path) -> Result<Self> {
        ProjectFile::load(path).map(|f| f.project)
    }

    /// Writes the project atomically, with no IoU (see [`ProjectFile::save`]).
    pub fn save(&self, path: &Path) -> Result<()> {
        ProjectFile::new(self.clone()).save(path)
    }

    /// Whether letter `i` (reading order) is pinned.
    pub fn is_pinned(&self, i: usize) -> bool {
        self.run.pins.get(i).copied().unwrap_or(false)
    }

    /// Pins or unpins letter `i`, in the run and in every particle of its state.
    pub fn set_pinned(&mut self, i: usize, pinned: bool) {
        if self.run.pins.len() <= i {
            self.run.pins.resize(i + 1, false);
        }
        self.run.pins[i] = pinned;
        if let Some(s) = &mut self.state {
            for p in &mut s.particles {
                if let Some(l) = p.letters.get_mut(i) {
                    l.pinned = pinned;
                }
            }
        }
    }

    /// Sets letter `i`'s hand pose, growing the override list as needed; the
    /// state, which started from another layout, is dropped.
    pub fn set_override(&mut self, i: usize, pose: Pose) {
        if self.run.overrides.len() <= i {
            self.run.overrides.resize(i + 1, None);
        }
        self.run.overrides[i] = Some(pose);
        self.state = None;
    }
}

/// Gives the settings newer than a project file, where its params (if any)
/// do not name them, the value it ran with when it was written.
fn reopen_as_written(text: &str, params: &mut Params) {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        return;
    };
    let lacks = |pointer: &str| v.pointer(pointer).is_none();
    if lacks("/params/stage1/figure_start") {
        // Written before runs started in the figure: from the row.
        params.stage1.figure_start = false;
    }
    if lacks("/params/layout/stroke_contrast") {
        // Written when Stage 1 drew every stroke at one radius: its state
        // was formed so, and reopens drawn so (whatever the default).
        params.layout.stroke_contrast = 0.0;
    }
    if lacks("/params/stage1/overlap_rise") {
        // Written when the overlap weight stayed constant.
        params.stage1.overlap_rise = 1.0;
    }
}

impl ProjectFile {
    /// The file of a project nobody measured.
    pub fn new(project: Project) -> Self {
        ProjectFile { project, iou: None }
    }

    /// Parses and checks a project file; the message says what is wrong. A
    /// file that names no pins (older ones) takes its state's.
    pub fn from_json(text: &str) -> Result<Self> {
        let mut f: FileJson = serde_json::from_str(text)
            .map_err(|e| Error::Project(format!("not a Telligram project file: {e}")))?;
        reopen_as_written(text, &mut f.params);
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
        if let Some(c) = &f.controls {
            c.validate()
                .map_err(|e| Error::Project(format!("\"controls\": {e}")))?;
        }
        let mut pins = f.pins;
        if pins.is_empty() {
            pins = f.state.as_ref().map(State::pins).unwrap_or_default();
        }
        let run = Run {
            text: f.text,
            silhouette,
            seed: f.seed,
            params: f.params,
            overrides: f.overrides,
            pins,
        };
        let controls = f.controls.unwrap_or_else(|| Controls::from_run(&run));
        Ok(ProjectFile {
            project: Project {
                run,
                state: f.state.clone(),
                controls,
            },
            // An IoU describes a state: without one it means nothing.
            iou: f.state.and(f.iou),
        })
    }

    /// The file's text (version 2).
    pub fn to_json(&self) -> Result<String> {
        let (r, state) = (&self.project.run, &self.project.state);
        let f = FileJson {
            version: VERSION,
            text: r.text.clone(),
            prompt: None,
            silhouette: Some(r.silhouette.clone()),
            seed: r.seed,
            params: r.params.clone(),
            overrides: r.overrides.clone(),
            pins: r.pins.clone(),
            state: state.clone(),
            iou: state.as_ref().and(self.iou),
            controls: Some(self.project.controls),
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

    /// Writes the file atomically (a temporary file, then a rename), so a
    /// crash mid-write never leaves a half-written project behind.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json()?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text + "\n").map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project() -> Project {
        let mut run = Run {
            text: "camel".into(),
            silhouette: Silhouette::Prompt("camel".into()),
            ..Run::default()
        };
        let controls = Controls {
            figure: 0.8,
            fill: 0.9,
            weight: 0.3,
            variation: 11,
        };
        controls.apply_to_run(&mut run);
        Project {
            run,
            state: None,
            controls,
        }
    }

    #[test]
    fn the_controls_are_saved_and_read_back() {
        let p = project();
        let text = p.to_json().unwrap();
        assert!(text.contains("\"controls\""), "{text}");
        assert_eq!(Project::from_json(&text).unwrap(), p);
    }

    #[test]
    fn a_file_from_before_the_figure_start_runs_from_the_row() {
        let old = r#"{"version": 1, "text": "ox", "prompt": "ox", "seed": 3}"#;
        let f = ProjectFile::from_json(old).unwrap();
        assert!(!f.project.run.params.stage1.figure_start);
        // Params written before the setting existed: the same.
        let now = project();
        assert!(now.run.params.stage1.figure_start);
        let text = now.to_json().unwrap();
        let back = Project::from_json(&text).unwrap();
        assert!(back.run.params.stage1.figure_start, "a file of today keeps it");
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if let Some(s1) = v.pointer_mut("/params/stage1").and_then(|s| s.as_object_mut()) {
            s1.remove("figure_start");
        }
        let before = Project::from_json(&v.to_string()).unwrap();
        assert!(!before.run.params.stage1.figure_start);
    }

    #[test]
    fn a_file_from_before_the_stroke_contrast_draws_one_width() {
        let mut now = project();
        now.run.params.layout.stroke_contrast = 1.0;
        let text = now.to_json().unwrap();
        assert_eq!(
            Project::from_json(&text)
                .unwrap()
                .run
                .params
                .layout
                .stroke_contrast,
            1.0
        );
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if let Some(l) = v.pointer_mut("/params/layout").and_then(|s| s.as_object_mut()) {
            l.remove("stroke_contrast");
        }
        let before = Project::from_json(&v.to_string()).unwrap();
        assert_eq!(before.run.params.layout.stroke_contrast, 0.0);
    }

    #[test]
    fn a_file_from_before_the_overlap_rise_keeps_its_overlap_weight_constant() {
        let now = project();
        let text = now.to_json().unwrap();
        let reopened = Project::from_json(&text).unwrap().run.params.stage1.overlap_rise;
        assert_eq!(reopened, now.run.params.stage1.overlap_rise);
        assert_eq!(reopened, 20.0, "the default");
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let stage1 = v
            .pointer_mut("/params/stage1")
            .and_then(|s| s.as_object_mut())
            .unwrap();
        assert!(stage1.remove("overlap_rise").is_some());
        let before = Project::from_json(&v.to_string()).unwrap();
        assert_eq!(before.run.params.stage1.overlap_rise, 1.0);
    }

    #[test]
    fn a_file_without_controls_reads_them_from_its_params() {
        let p = project();
        let mut v: serde_json::Value = serde_json::from_str(&p.to_json().unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("controls");
        let back = Project::from_json(&v.to_string()).unwrap();
        assert_eq!(back.run, p.run);
        let c = back.controls;
        assert!(
            (c.figure - 0.8).abs() < 1e-9 && (c.fill - 0.9).abs() < 1e-9,
            "{c:?}"
        );
        assert!((c.weight - 0.3).abs() < 1e-9 && c.variation == 11, "{c:?}");
        // The oldest form: version 1, a prompt string, no params, no controls.
        let old = r#"{"version": 1, "text": "ox", "prompt": "ox", "seed": 3}"#;
        let back = Project::from_json(old).unwrap();
        assert_eq!(
            back.controls,
            Controls {
                variation: 3,
                ..Controls::default()
            }
        );
    }

    #[test]
    fn controls_out_of_range_are_refused_by_name() {
        let p = project();
        let text = p.to_json().unwrap().replace("\"figure\": 0.8", "\"figure\": 2.0");
        let e = Project::from_json(&text).unwrap_err().to_string();
        assert!(
            e.contains("\"controls\": invalid parameter figure: must be between 0 and 1, got 2"),
            "{e}"
        );
    }
}

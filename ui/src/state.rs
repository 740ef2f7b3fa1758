//! Saved state, apart from live state (threads, channels, textures, caches):
//! the [`Document`] being edited (what a project file holds) and the app's own
//! [`AppData`] (recent files, the last explicit save, view toggles), both serde
//! with `#[serde(default)]` so older files keep loading.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::Context as _;
use serde::{Deserialize, Serialize};
use telligram::layout::Pose;
use telligram::params::Params;
use telligram::project::Project;
use telligram::run::Run;
use telligram::stage1::State;

/// The project being edited: a run and the state of its last Stage 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Document {
    /// The run (its pins are the ones chosen before a run starts; a run's
    /// pins live in its state).
    pub run: Run,
    /// The Stage 1 state of the last run, if any (continues on Start).
    pub stage1: Option<State>,
}

impl Document {
    pub fn new(text: &str, prompt: &str, seed: u64, params: Params) -> Self {
        Document {
            run: Run::new(text, prompt, seed, params),
            stage1: None,
        }
    }

    /// The project file for this document (the same format the CLI writes).
    pub fn to_project(&self) -> Project {
        let mut run = self.run.clone();
        run.overrides = trim_overrides(&run.overrides);
        Project {
            run,
            state: self.stage1.clone(),
            // The app does not measure the IoU; a value carried over from an
            // opened file would not describe a state changed since.
            iou: None,
        }
    }

    pub fn from_project(p: Project) -> Self {
        let mut run = p.run;
        if run.pins.is_empty() {
            run.pins = p
                .state
                .as_ref()
                .and_then(|s| s.particles.first())
                .map(|part| part.letters.iter().map(|l| l.pinned).collect())
                .unwrap_or_default();
        }
        Document { run, stage1: p.state }
    }

    /// The layout part that undo/redo tracks.
    pub fn layout_doc(&self) -> LayoutDoc {
        LayoutDoc {
            text: self.run.text.clone(),
            overrides: self.run.overrides.clone(),
            pins: self.run.pins.clone(),
        }
    }

    /// Restores an undo/redo step. A changed layout invalidates the last run.
    pub fn set_layout_doc(&mut self, l: LayoutDoc) {
        if l.text != self.run.text || l.overrides != self.run.overrides {
            self.stage1 = None;
        }
        self.run.text = l.text;
        self.run.overrides = l.overrides;
        self.run.pins = l.pins;
    }

    pub fn is_pinned(&self, i: usize) -> bool {
        self.run.pins.get(i).copied().unwrap_or(false)
    }

    pub fn set_pinned(&mut self, i: usize, pinned: bool) {
        if self.run.pins.len() <= i {
            self.run.pins.resize(i + 1, false);
        }
        self.run.pins[i] = pinned;
        if let Some(s) = &mut self.stage1 {
            for p in &mut s.particles {
                if let Some(l) = p.letters.get_mut(i) {
                    l.pinned = pinned;
                }
            }
        }
    }

    /// Sets letter `i`'s hand pose, growing the override list as needed.
    pub fn set_override(&mut self, i: usize, pose: Pose) {
        if self.run.overrides.len() <= i {
            self.run.overrides.resize(i + 1, None);
        }
        self.run.overrides[i] = Some(pose);
        self.stage1 = None;
    }
}

/// Drops trailing `None`s: the file stays small and equal layouts compare equal.
fn trim_overrides(o: &[Option<Pose>]) -> Vec<Option<Pose>> {
    let end = o.iter().rposition(Option::is_some).map_or(0, |i| i + 1);
    o[..end].to_vec()
}

/// What undo/redo restores: the text (line order) and the hand-set poses.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutDoc {
    pub text: String,
    pub overrides: Vec<Option<Pose>>,
    pub pins: Vec<bool>,
}

/// What the canvas shows on top of the letters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct View {
    pub occupancy: bool,
    pub x0: bool,
    pub skeleton: bool,
    pub letters: bool,
    /// The live final calligram (Stage 2 at preview size while Stage 1 runs).
    pub calligram: bool,
}

impl Default for View {
    fn default() -> Self {
        View {
            occupancy: true,
            x0: false,
            skeleton: true,
            letters: true,
            calligram: false,
        }
    }
}

/// The app's own data, kept in `<data dir>/app.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AppData {
    /// Recently opened or saved projects, newest first.
    pub recent: Vec<PathBuf>,
    /// When the user last saved a project explicitly (ms since the Unix epoch).
    pub last_explicit_save_ms: Option<u64>,
    pub view: View,
}

/// How many recent files are kept.
pub const MAX_RECENT: usize = 10;

impl AppData {
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("app.json")
    }

    /// Loads the app data; a missing file is the default, a corrupt one an error.
    pub fn load(dir: &Path) -> anyhow::Result<AppData> {
        let path = Self::path(dir);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .with_context(|| format!("{} is not valid app data", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(AppData::default()),
            Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
        }
    }

    /// Writes the app data atomically.
    pub fn save(&self, dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let path = Self::path(dir);
        let tmp = path.with_extension("json.tmp");
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(&tmp, text + "\n").with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))
    }

    /// Puts `path` first in the recent list.
    pub fn add_recent(&mut self, path: &Path) {
        let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        self.recent.retain(|p| p != &path);
        self.recent.insert(0, path);
        self.recent.truncate(MAX_RECENT);
    }
}

/// Milliseconds since the Unix epoch.
pub fn unix_ms(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn document_round_trips_through_project() {
        let mut d = Document::new("CA\nMEL", "camel", 3, Params::default());
        d.set_override(1, Pose::new(0.4, 0.5, 0.02, 0.02, 0.1));
        let p = d.to_project();
        assert_eq!(p.run.overrides.len(), 2);
        let back = Document::from_project(p);
        assert_eq!(back.run.text, d.run.text);
        assert_eq!(back.run.overrides, d.run.overrides);
    }

    #[test]
    fn app_data_tolerates_missing_fields() {
        let d: AppData = serde_json::from_str(r#"{"recent": ["/a.json"]}"#).unwrap();
        assert_eq!(d.recent.len(), 1);
        assert!(d.view.occupancy);
    }
}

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
use telligram::stage1::State;

/// The project being edited.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Document {
    pub text: String,
    /// A library prompt, or the path of a `.svg`/`.png` silhouette.
    pub prompt: String,
    pub seed: u64,
    pub params: Params,
    /// Hand-set poses, reading order; `None` where the automatic layout applies.
    pub overrides: Vec<Option<Pose>>,
    /// Pins chosen before a run starts (a run's pins live in its state).
    pub pins: Vec<bool>,
    /// The Stage 1 state of the last run, if any (continues on Start).
    pub stage1: Option<State>,
}

impl Document {
    pub fn new(text: &str, prompt: &str, seed: u64, params: Params) -> Self {
        Document {
            text: text.to_owned(),
            prompt: prompt.to_owned(),
            seed,
            params,
            ..Document::default()
        }
    }

    /// The project file for this document (the same format the CLI writes).
    pub fn to_project(&self) -> Project {
        let mut p = Project::new(&self.text, &self.prompt, self.seed, self.params.clone());
        p.overrides = trim_overrides(&self.overrides);
        p.pins = self.pins.clone();
        p.state = self.stage1.clone();
        p
    }

    pub fn from_project(p: Project) -> Self {
        let from_state = || {
            p.state
                .as_ref()
                .and_then(|s| s.particles.first())
                .map(|part| part.letters.iter().map(|l| l.pinned).collect())
                .unwrap_or_default()
        };
        let pins = if p.pins.is_empty() {
            from_state()
        } else {
            p.pins.clone()
        };
        Document {
            text: p.text,
            prompt: p.prompt,
            seed: p.seed,
            params: p.params,
            overrides: p.overrides,
            pins,
            stage1: p.state,
        }
    }

    /// The layout part that undo/redo tracks.
    pub fn layout_doc(&self) -> LayoutDoc {
        LayoutDoc {
            text: self.text.clone(),
            overrides: self.overrides.clone(),
            pins: self.pins.clone(),
        }
    }

    /// Restores an undo/redo step. A changed layout invalidates the last run.
    pub fn set_layout_doc(&mut self, l: LayoutDoc) {
        if l.text != self.text || l.overrides != self.overrides {
            self.stage1 = None;
        }
        self.text = l.text;
        self.overrides = l.overrides;
        self.pins = l.pins;
    }

    pub fn is_pinned(&self, i: usize) -> bool {
        self.pins.get(i).copied().unwrap_or(false)
    }

    pub fn set_pinned(&mut self, i: usize, pinned: bool) {
        if self.pins.len() <= i {
            self.pins.resize(i + 1, false);
        }
        self.pins[i] = pinned;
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
        if self.overrides.len() <= i {
            self.overrides.resize(i + 1, None);
        }
        self.overrides[i] = Some(pose);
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
}

impl Default for View {
    fn default() -> Self {
        View {
            occupancy: true,
            x0: false,
            skeleton: true,
            letters: true,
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
        assert_eq!(p.overrides.len(), 2);
        let back = Document::from_project(p);
        assert_eq!(back.text, d.text);
        assert_eq!(back.overrides, d.overrides);
    }

    #[test]
    fn app_data_tolerates_missing_fields() {
        let d: AppData = serde_json::from_str(r#"{"recent": ["/a.json"]}"#).unwrap();
        assert_eq!(d.recent.len(), 1);
        assert!(d.view.occupancy);
    }
}

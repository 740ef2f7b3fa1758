//! Saved state, apart from live state (threads, channels, textures, caches):
//! the document being edited is a [`Project`] (what a project file holds; its
//! undo steps are [`LayoutDoc`]s) and the app's own [`AppData`] (recent
//! files, the last explicit save, view toggles) is serde with
//! `#[serde(default)]` so older files keep loading.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::Context as _;
use serde::{Deserialize, Serialize};
use telligram::{Pose, Project};

/// The project file for the app's document: the same format the CLI writes,
/// with trailing automatic poses left out (the file stays small and equal
/// layouts compare equal). The app measures no IoU.
pub fn for_file(doc: &Project) -> Project {
    let mut p = doc.clone();
    p.run.overrides = trim_overrides(&p.run.overrides);
    p
}

/// Drops trailing `None`s.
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

impl LayoutDoc {
    /// The layout part of a document that undo/redo tracks.
    pub fn of(doc: &Project) -> Self {
        LayoutDoc {
            text: doc.run.text.clone(),
            overrides: doc.run.overrides.clone(),
            pins: doc.run.pins.clone(),
        }
    }

    /// Restores this step into `doc`. A changed layout invalidates the last run.
    pub fn restore(self, doc: &mut Project) {
        if self.text != doc.run.text || self.overrides != doc.run.overrides {
            doc.state = None;
        }
        doc.run.text = self.text;
        doc.run.overrides = self.overrides;
        doc.run.pins = self.pins;
    }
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
    /// The figure guide: the target silhouettes, faint, behind the canvas.
    pub guide: bool,
}

impl Default for View {
    fn default() -> Self {
        View {
            occupancy: true,
            x0: false,
            skeleton: true,
            letters: true,
            calligram: false,
            guide: false,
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
    /// Auto (type to see) as the user last set it; `None` until they do.
    pub auto: Option<bool>,
    /// The designer's saved presets, in the order saved.
    pub presets: Vec<crate::designer::Preset>,
    /// How many variants *Run variants* starts (`None`: the default, 4).
    pub variants: Option<usize>,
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
        use telligram::{Params, Run};
        let mut d = Project::new(Run::new("CA\nMEL", "camel", 3, Params::default()));
        d.set_override(1, Pose::new(0.4, 0.5, 0.02, 0.02, 0.1));
        d.run.overrides.push(None);
        let p = for_file(&d);
        assert_eq!(p.run.overrides.len(), 2);
        let back = Project::from_json(&p.to_json().unwrap()).unwrap();
        assert_eq!(back.run.text, d.run.text);
        assert_eq!(back.run.overrides, p.run.overrides);
    }

    #[test]
    fn app_data_tolerates_missing_fields() {
        let d: AppData = serde_json::from_str(r#"{"recent": ["/a.json"]}"#).unwrap();
        assert_eq!(d.recent.len(), 1);
        assert!(d.view.occupancy);
    }
}

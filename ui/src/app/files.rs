//! Projects on disk: open, save, autosave and recovery, app data.

use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

use telligram::Project;

use super::{FilePurpose, TelligramApp};
use crate::file_dialog::DialogKind;
use crate::state::{self, unix_ms};
use crate::toolbar::Banner;

impl TelligramApp {
    // ---- files ----

    pub(super) fn open_project(&mut self, path: &Path) {
        match Project::load(path) {
            Ok(p) => {
                self.live.clear();
                self.doc = p;
                self.after_load(Some(path.to_owned()));
                self.data.add_recent(path);
                self.save_app_data();
                self.banner = Some(Banner::info(format!("Opened {}", path.display())));
                self.fall_back_if_font_missing();
            }
            Err(e) => self.banner = Some(Banner::error(file_error("open", path, e))),
        }
    }

    /// A project whose font this machine lacks (or cannot read) opens in
    /// the Hershey font instead, with a banner that names the font and why;
    /// its Stage 1 state was made with the other font's skeletons, so it
    /// starts from the layout. The file stays as it is until saved.
    fn fall_back_if_font_missing(&mut self) {
        let layout = &self.doc.run.params.layout;
        if layout.font == telligram::HERSHEY {
            return;
        }
        let Err(e) = telligram::SkeletonFont::load(&layout.font, layout.joint_spacing) else {
            return;
        };
        self.doc.run.params.layout.font = telligram::HERSHEY.to_owned();
        let had_state = self.doc.state.take().is_some();
        self.controls.reset_to(&self.doc.run.params);
        self.preview = None;
        self.saved_scene = None;
        self.saved_variants = None;
        self.banner = Some(Banner::error(format!(
            "{}. Showing the project in {} instead{}; pick another font under Advanced (Layout). The file is unchanged until you save.",
            telligram::one_line(&e),
            telligram::HERSHEY,
            if had_state {
                " (its Stage 1 state needs the missing font's skeletons: it starts again from the layout)"
            } else {
                ""
            },
        )));
    }

    pub(super) fn after_load(&mut self, path: Option<PathBuf>) {
        self.project_path = path;
        self.history.clear();
        self.controls.reset_to(&self.doc.run.params);
        self.saved_doc = self.doc.clone();
        self.autosaved_doc = self.doc.clone();
        self.autosave.mark_clean();
        self.selected = None;
        self.preview = None;
        self.saved_scene = None;
        self.saved_variants = None;
    }

    pub(super) fn save_as(&mut self) {
        let default = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or_else(|| "project.json".to_owned(), |n| n.to_string_lossy().into_owned());
        self.ask_file(
            FilePurpose::SaveProject,
            DialogKind::Save,
            "Save project",
            &default,
            &["json"],
        );
    }

    pub(super) fn save_project(&mut self, path: &Path) {
        match state::for_file(&self.doc).save(path) {
            Ok(()) => {
                self.project_path = Some(path.to_owned());
                self.saved_doc = self.doc.clone();
                self.autosaved_doc = self.doc.clone();
                self.autosave.mark_clean();
                self.data.last_explicit_save_ms = Some(unix_ms(SystemTime::now()));
                self.data.add_recent(path);
                self.save_app_data();
                self.banner = Some(Banner::info(format!("Saved {}", path.display())));
            }
            Err(e) => self.banner = Some(Banner::error(file_error("save", path, e))),
        }
    }

    pub(super) fn save_app_data(&mut self) {
        if let Err(e) = self.data.save(&self.data_dir) {
            self.banner = Some(Banner::error(format!("{e:#}")));
        }
    }

    pub(super) fn restore_autosave(&mut self) {
        if let Some(r) = self.recovery.take() {
            self.live.clear();
            self.doc = r.project;
            self.after_load(None);
            // Restored work is not saved anywhere yet.
            self.saved_doc = Project::default();
            self.banner = Some(Banner::info("Restored the autosave; save it to keep it"));
        }
    }

    /// Autosaves a changed document when the interval has passed, or at once
    /// after a change that matters (`autosave_now`: a run's end or pause,
    /// Stage 2's result). A change not yet written asks for a frame when it
    /// falls due, so the timer fires even while nothing else repaints.
    pub(super) fn autosave_tick(&mut self, ctx: &egui::Context) {
        let urgent = std::mem::take(&mut self.autosave_now);
        if self.recovery.is_some() {
            return; // do not overwrite what the user may still restore
        }
        if self.doc != self.autosaved_doc {
            self.autosave.mark_dirty();
        }
        let now = Instant::now();
        if self.autosave.is_dirty() && (urgent || self.autosave.due(now)) {
            self.autosaved_doc = self.doc.clone();
            if let Err(e) = self.autosave.write(&state::for_file(&self.doc), now) {
                self.banner = Some(Banner::error(format!("{e:#}")));
            }
        } else if let Some(wait) = self.autosave.wait(now) {
            ctx.request_repaint_after(wait);
        }
    }

    /// Writes a pending autosave now (on exit).
    pub fn flush_autosave(&mut self) {
        if self.recovery.is_none() && self.doc != self.autosaved_doc {
            self.autosaved_doc = self.doc.clone();
            let _ = self.autosave.write(&state::for_file(&self.doc), Instant::now());
        }
    }
}

/// "cannot open PATH: reason", saying the path once (the engine's messages
/// for files already start with it).
fn file_error(verb: &str, path: &Path, e: telligram::Error) -> String {
    match e {
        telligram::Error::Io { source, .. } => format!("cannot {verb} {}: {source}", path.display()),
        telligram::Error::Project(m) => format!("cannot {verb} {m}"),
        other => format!("cannot {verb} {}: {other}", path.display()),
    }
}

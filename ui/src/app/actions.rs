//! How the panels' actions change the document and drive the worker.

use super::{FilePurpose, Redo, TelligramApp};
use crate::canvas::CanvasEvent;
use crate::designer::DesignerAction;
use crate::editor::{self, EditorAction};
use crate::export::Answer;
use crate::file_dialog::{DialogKind, DialogOutcome, FileDialog, FileRequest};
use crate::realize::{RealizeJob, Realized};
use crate::state::LayoutDoc;
use crate::toolbar::{Banner, ToolbarAction};
use crate::worker::RunStatus;
use crate::worker::{Command, Event, RunRequest};
use telligram::{Project, Silhouette};

impl TelligramApp {
    // ---- worker ----

    pub(super) fn poll_worker(&mut self, ctx: &egui::Context) {
        for e in self.live.poll(ctx) {
            match e {
                Event::Failed(m) => {
                    self.banner = Some(Banner::error(format!("Stage 1 could not start: {m}")))
                }
                Event::Error(m) => self.banner = Some(Banner::error(format!("Stage 1: {m}"))),
                Event::ParamsRejected { error, in_force } => {
                    self.banner = Some(Banner::error(format!("Parameters refused: {error}")));
                    self.doc.run.params = *in_force;
                    self.controls.reset_to(&self.doc.run.params);
                    self.controls.error = Some(error);
                }
                Event::Status(s) => {
                    // The state a run stops in is saved at once, not on the
                    // next timer tick (which may never come while the app idles).
                    if matches!(s, RunStatus::Paused | RunStatus::Finished | RunStatus::Stopped) {
                        self.autosave_now = true;
                    }
                }
                Event::Progress(_) => {}
            }
        }
        if std::mem::take(&mut self.live.fresh) {
            if let Some(p) = &self.live.latest {
                self.doc.state = Some(p.state.clone());
                self.doc.run.pins = p.state.pins();
                if std::mem::take(&mut self.sync_params) && p.snapshot.params != self.doc.run.params {
                    self.doc.run.params = p.snapshot.params.clone();
                    self.controls.reset_to(&self.doc.run.params);
                }
            }
        }
    }

    /// The live calligram: a preview of another text or of a cleared run is
    /// dropped; while a run is active and the Calligram view is on, the newest
    /// state is realised at preview size as the throttle allows (not while
    /// Realize runs or its result covers the canvas). Never blocks.
    pub(super) fn poll_live_calligram(&mut self, ctx: &egui::Context) {
        let stale = self.live.latest.is_none() || self.live_calligram.is_stale(&self.doc.run.text);
        if stale && !self.live_calligram.is_empty() {
            self.live_calligram.clear();
        }
        let variants = self.live.scenes.len().max(1);
        let want = match &self.live.latest {
            Some(p)
                // Not only while running: a finished or stopped run gets one
                // preview of its last state (the state check in `update`).
                // The realised calligram covering the canvas needs none, but
                // the variants grid's cells still do.
                if self.data.view.calligram
                    && self.realizing.is_none()
                    && (variants > 1 || !(self.show_calligram && self.realized.is_some())) =>
            {
                Some((&self.doc.run, &p.state))
            }
            _ => None,
        };
        self.live_calligram.update(ctx, want, variants);
    }

    pub(super) fn start(&mut self, ctx: &egui::Context) {
        if self.live.is_active() {
            return;
        }
        if let Err(e) = self.doc.run.params.validate() {
            self.banner = Some(Banner::error(e.to_string()));
            return;
        }
        let steps = self.doc.run.params.stage1.steps;
        if let Some(done) = self
            .doc
            .state
            .as_ref()
            .map(|s| s.iteration)
            .filter(|&i| i >= steps)
        {
            // Continuing a finished run would run no iteration and only clear
            // what the canvas shows of it.
            self.banner = Some(Banner::info(format!(
                "Stage 1 is finished ({done} of {steps} iterations): raise steps (Advanced › Run) to go on from here, or Reset to run again from the layout"
            )));
            return;
        }
        let req = RunRequest {
            project: self.doc.clone(),
            start_paused: false,
        };
        self.banner = None;
        self.sync_params = true;
        match self.live.start(req, ctx) {
            Ok(()) => self.auto_state.runs_started += 1,
            Err(e) => self.banner = Some(Banner::error(format!("cannot start the Stage 1 worker: {e}"))),
        }
    }

    /// Starts Stage 2 on the newest Stage 1 state (live or saved).
    pub(super) fn realize(&mut self, ctx: &egui::Context) {
        if self.realizing.is_some() {
            return;
        }
        let Some(state) = self.current_state().cloned() else {
            self.banner = Some(Banner::error(
                "run Stage 1 first: there is nothing to realise yet",
            ));
            return;
        };
        let project = Project {
            run: self.doc.run.clone(),
            state: Some(state),
            controls: self.doc.controls,
        };
        let ctx = ctx.clone();
        match RealizeJob::spawn(project, move || ctx.request_repaint()) {
            Ok(job) => {
                self.realizing = Some(job);
                if !self.auto_state.quiet_realize {
                    self.banner = Some(Banner::info("Realizing (Stage 2)…"));
                }
            }
            Err(e) => self.banner = Some(Banner::error(format!("cannot start Stage 2: {e}"))),
        }
    }

    /// Takes Stage 2's result when it is there. Never blocks.
    pub(super) fn poll_realize(&mut self) {
        let Some(job) = &mut self.realizing else { return };
        let Some(result) = job.poll() else { return };
        self.realizing = None;
        match result {
            Ok(c) => {
                let warnings: Vec<String> = c
                    .output
                    .letters
                    .iter()
                    .flat_map(|l| l.warnings.iter().map(move |w| format!("'{}': {w}", l.ch)))
                    .collect();
                let quiet = std::mem::take(&mut self.auto_state.quiet_realize);
                if warnings.is_empty() && quiet {
                    // Auto's: no banner, which would move the panels while the designer types.
                    let since = self.auto_state.last_edit.map_or(String::new(), |t| {
                        format!(", {:.2} s after the last edit", t.elapsed().as_secs_f64())
                    });
                    eprintln!("telligram-ui: Auto: realized in {:.0} ms{since}", c.stage2_ms);
                } else {
                    self.banner = Some(if warnings.is_empty() {
                        Banner::info(format!("Realized in {:.0} ms", c.stage2_ms))
                    } else {
                        Banner::info(format!("Realized with warnings: {}", warnings.join("; ")))
                    });
                }
                let title = self.doc.run.title();
                self.realized = Some(Realized::new(c, title));
                self.auto_state.calligrams_made += 1;
                self.autosave_now = true;
                self.show_calligram = true;
            }
            Err(e) => {
                self.auto_state.quiet_realize = false;
                self.banner = Some(Banner::error(format!("Stage 2 failed: {e}")))
            }
        }
    }

    /// Asks for a file to export the realised calligram to.
    pub(super) fn export(&mut self, svg: bool) {
        if self.realized.is_none() {
            self.banner = Some(Banner::error("Realize first: there is no calligram to export"));
            return;
        }
        let (title, ext, purpose) = if svg {
            ("Export SVG", "svg", FilePurpose::ExportSvg)
        } else {
            ("Export PNG", "png", FilePurpose::ExportPng)
        };
        let name = format!("{}.{ext}", self.text_stem());
        self.ask_file(purpose, DialogKind::Save, title, &name, &[ext]);
    }

    /// Writes the realised calligram to `path` with the export settings in force.
    pub(super) fn write_export(&mut self, path: &std::path::Path, svg: bool) {
        let Some(r) = &self.realized else { return };
        let export = &self.doc.run.params.export;
        let written = if svg {
            r.write_svg(path, export)
        } else {
            r.write_png(path, export)
        };
        self.banner = Some(match written {
            Ok(what) => Banner::info(format!("Exported {what}")),
            Err(e) => Banner::error(e),
        });
    }

    /// A file name for exports: the text's first word (`camel.svg` for CAMEL).
    pub(super) fn text_stem(&self) -> String {
        let word: String = self
            .doc
            .run
            .text
            .split_whitespace()
            .next()
            .unwrap_or("")
            .chars()
            .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_')
            .flat_map(char::to_lowercase)
            .collect();
        if word.is_empty() {
            "calligram".to_owned()
        } else {
            word
        }
    }

    /// Asks for a file: the dialog answers now, or the in-app dialog opens and
    /// answers in a later frame ([`Self::file_dialog_ui`]).
    pub(super) fn ask_file(
        &mut self,
        purpose: FilePurpose,
        kind: DialogKind,
        title: &str,
        name: &str,
        exts: &[&str],
    ) {
        if self.file_dialog.is_some() {
            return;
        }
        let req = FileRequest {
            kind,
            title: title.to_owned(),
            default_name: name.to_owned(),
            exts: exts.iter().map(|e| (*e).to_owned()).collect(),
            start_dir: self.last_dir.clone().or_else(|| {
                self.project_path
                    .as_ref()
                    .and_then(|p| p.parent())
                    .map(|d| d.to_owned())
            }),
        };
        match self.dialog.choose(&req) {
            Answer::Path(p) => self.file_chosen(purpose, p),
            Answer::Cancelled => {}
            Answer::InApp => {
                eprintln!(
                    "telligram-ui: file dialog: {} (no desktop portal answered)",
                    req.title
                );
                self.file_dialog = Some((FileDialog::new(req), purpose));
            }
        }
    }

    /// Draws the in-app file dialog, if one is open, and acts on its answer.
    pub(super) fn file_dialog_ui(&mut self, ctx: &egui::Context) {
        let Some((dialog, purpose)) = &mut self.file_dialog else {
            return;
        };
        let purpose = *purpose;
        if let Some(outcome) = dialog.show(ctx) {
            self.file_dialog = None;
            // The dialog's field had the keyboard: give it back to the
            // shortcuts now, not a frame later.
            if let Some(id) = ctx.memory(|m| m.focused()) {
                ctx.memory_mut(|m| m.surrender_focus(id));
            }
            if let DialogOutcome::Picked(p) = outcome {
                self.file_chosen(purpose, p);
            }
            ctx.request_repaint();
        }
    }

    /// Does what the file was asked for.
    pub(super) fn file_chosen(&mut self, purpose: FilePurpose, path: std::path::PathBuf) {
        if let Some(dir) = path.parent().filter(|d| d.is_dir()) {
            self.last_dir = Some(dir.to_owned());
        }
        match purpose {
            FilePurpose::OpenProject => self.open_project(&path),
            FilePurpose::SaveProject => self.save_project(&path),
            FilePurpose::ExportSvg => self.write_export(&path, true),
            FilePurpose::ExportPng => self.write_export(&path, false),
            FilePurpose::Silhouette => self.use_silhouette_file(&path),
            FilePurpose::ExportVariants => self.export_variants(path),
        }
    }

    /// Makes a user's SVG/PNG the prompt (from the File button or a drop).
    pub(super) fn use_silhouette_file(&mut self, path: &std::path::Path) {
        if self.live.is_active() {
            self.banner = Some(Banner::error(
                "Stop the run to change the silhouette (the prompt is locked while Stage 1 runs)",
            ));
            return;
        }
        self.doc.run.silhouette = Silhouette::File(path.to_owned());
        self.apply_editor(EditorAction::PromptChanged);
        self.banner = Some(Banner::info(format!("Silhouette from {}", path.display())));
    }

    /// Files dropped on the window: a project opens, an SVG/PNG becomes the
    /// silhouette, an exported prior folder (or its `manifest.json`) becomes the prior.
    pub(super) fn dropped_files(&mut self, files: &[egui::DroppedFileHandle]) {
        let Some(path) = files.first().map(|f| f.path().to_owned()) else {
            return;
        };
        let prior_dir = if path.is_dir() {
            Some(path.clone())
        } else if path.file_name().is_some_and(|n| n == "manifest.json") {
            path.parent().map(std::path::Path::to_owned)
        } else {
            None
        };
        if let Some(dir) = prior_dir {
            self.use_prior_folder(&dir);
            return;
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        match ext.as_str() {
            "svg" | "png" => self.use_silhouette_file(&path),
            "json" => self.open_project(&path),
            _ => {
                self.banner = Some(Banner::error(format!(
                    "{} is not a silhouette (SVG or PNG) or a project (.json)",
                    path.display()
                )))
            }
        }
    }

    /// A TorchScript prior folder as the run's prior (`prior.model`), when its
    /// manifest reads; the prompt line then answers from its embeddings.
    pub(super) fn use_prior_folder(&mut self, dir: &std::path::Path) {
        match telligram::Manifest::load(dir) {
            Ok(m) => {
                self.controls.edit.prior.model = telligram::PriorChoice::TorchScript(dir.to_owned());
                self.apply_params();
                self.controls.reset_to(&self.doc.run.params);
                self.banner = Some(Banner::info(format!(
                    "Neural prior: {} ({} prompts)",
                    m.name,
                    m.condition.prompts.keys().filter(|p| !p.is_empty()).count()
                )));
            }
            Err(e) => self.banner = Some(Banner::error(e.to_string())),
        }
    }

    /// Space: start, pause or resume, whichever the run allows.
    pub(super) fn toggle_run(&mut self, ctx: &egui::Context) {
        let a = match self.live.status {
            _ if !self.live.is_active() => ToolbarAction::Start,
            Some(RunStatus::Running) => ToolbarAction::Pause,
            Some(RunStatus::Paused) => ToolbarAction::Resume,
            _ => return,
        };
        self.apply_toolbar(ctx, a);
    }

    /// Forgets the run's result: back to the layout editor.
    pub(super) fn clear_result(&mut self) {
        self.live.clear();
        self.realized = None;
        self.show_calligram = false;
        self.doc.state = None;
        self.saved_scene = None;
        self.saved_variants = None;
    }

    // ---- actions ----

    pub(super) fn apply_toolbar(&mut self, ctx: &egui::Context, a: ToolbarAction) {
        match a {
            ToolbarAction::New => {
                self.live.clear();
                let mut doc = Project::default();
                doc.run.params = self.doc.run.params.clone();
                doc.controls = self.doc.controls;
                doc.run.seed = doc.controls.variation;
                self.doc = doc;
                self.after_load(None);
            }
            ToolbarAction::Open => self.ask_file(
                FilePurpose::OpenProject,
                DialogKind::Open,
                "Open project",
                "",
                &["json"],
            ),
            ToolbarAction::OpenRecent(p) => self.open_project(&p),
            ToolbarAction::Save => match self.project_path.clone() {
                Some(p) => self.save_project(&p),
                None => self.save_as(),
            },
            ToolbarAction::SaveAs => self.save_as(),
            ToolbarAction::Undo | ToolbarAction::Redo if !self.live.is_active() => {
                let cur = LayoutDoc::of(&self.doc);
                let step = if a == ToolbarAction::Undo {
                    self.history.undo(cur)
                } else {
                    self.history.redo(cur)
                };
                if let Some(l) = step {
                    l.restore(&mut self.doc);
                    if self.doc.state.is_none() {
                        self.clear_result();
                    }
                }
            }
            ToolbarAction::Undo | ToolbarAction::Redo => {}
            ToolbarAction::Start => self.start(ctx),
            ToolbarAction::Realize => self.realize(ctx),
            ToolbarAction::ExportSvg => self.export(true),
            ToolbarAction::ExportPng => self.export(false),
            ToolbarAction::ShowCalligram(show) => self.show_calligram = show,
            ToolbarAction::StartPause => self.toggle_run(ctx),
            ToolbarAction::Pause => {
                self.live.send(Command::Pause);
            }
            ToolbarAction::Resume => {
                self.live.send(Command::Resume);
            }
            ToolbarAction::Stop => {
                self.live.send(Command::Stop);
            }
            ToolbarAction::Reset => {
                self.live_calligram.clear();
                if !self.live.send(Command::Reset {
                    seed: Some(self.doc.run.seed),
                }) {
                    self.clear_result();
                }
            }
        }
        ctx.request_repaint();
    }

    pub(super) fn apply_editor(&mut self, a: EditorAction) {
        match a {
            EditorAction::TextChanged { before, record_undo } => {
                if record_undo {
                    self.history.record(before.clone());
                }
                let (old, new) = (
                    telligram::text_letters(&before.text),
                    telligram::text_letters(&self.doc.run.text),
                );
                if old != new {
                    let keep = old.iter().zip(&new).take_while(|(a, b)| a == b).count();
                    self.doc.run.overrides.truncate(keep);
                    self.doc.run.pins.truncate(keep);
                }
                self.clear_result();
                self.auto_edit(Redo::Stage1);
            }
            EditorAction::PromptChanged => {
                if !self.live.is_active() && self.live.latest.is_some() {
                    // The shown result was for another prompt; the layout stays.
                    self.clear_result();
                }
                self.auto_edit(Redo::Stage1);
            }
            EditorAction::ChooseSilhouetteFile => self.ask_file(
                FilePurpose::Silhouette,
                DialogKind::Open,
                "Choose a silhouette",
                "",
                &["svg", "png"],
            ),
            EditorAction::MoveLine { line, up } => {
                let layout = &self.doc.run.params.layout;
                let moved = self
                    .fonts
                    .get(&layout.font, layout.joint_spacing)
                    .ok()
                    .and_then(|f| {
                        editor::move_line(
                            &LayoutDoc::of(&self.doc),
                            line,
                            up,
                            f,
                            &self.doc.run.params.layout,
                        )
                    });
                if let Some(l) = moved {
                    self.record_layout(l);
                }
            }
            EditorAction::RealignLine(line) => {
                let l = editor::realign_line(&LayoutDoc::of(&self.doc), line);
                self.record_layout(l);
            }
            EditorAction::ResetLayout => {
                let mut l = LayoutDoc::of(&self.doc);
                l.overrides.clear();
                self.record_layout(l);
            }
            EditorAction::Select(i) => self.selected = Some(i),
            EditorAction::SetPinned { letter, pinned } => self.set_pinned(letter, pinned),
        }
    }

    /// Applies a layout edit as one undo step.
    pub(super) fn record_layout(&mut self, l: LayoutDoc) {
        let before = LayoutDoc::of(&self.doc);
        if l != before {
            self.history.record(before);
            l.restore(&mut self.doc);
            if self.doc.state.is_none() {
                self.clear_result();
            }
            self.auto_edit(Redo::Stage1);
        }
    }

    pub(super) fn set_pinned(&mut self, letter: usize, pinned: bool) {
        self.doc.set_pinned(letter, pinned);
        if !self.live.send(Command::SetPinned {
            index: letter,
            pinned,
        }) {
            for s in &mut self.live.scenes {
                if let Some(l) = s.letters.get_mut(letter) {
                    l.pinned = pinned;
                }
            }
        }
    }

    pub(super) fn apply_canvas(&mut self, e: CanvasEvent) {
        match e {
            CanvasEvent::Select(i) => self.selected = i,
            CanvasEvent::DragStarted => self.drag_before = Some(LayoutDoc::of(&self.doc)),
            CanvasEvent::SetPose { letter, pose } => {
                if pose.is_finite() && pose.sx > 0.0 && pose.sy > 0.0 {
                    self.doc.set_override(letter, pose);
                }
            }
            CanvasEvent::DragEnded => {
                if let Some(before) = self.drag_before.take() {
                    if before != LayoutDoc::of(&self.doc) {
                        self.history.record(before);
                        self.auto_edit(Redo::Stage1);
                    }
                }
            }
            CanvasEvent::TogglePin(i) => {
                let p = self.doc.is_pinned(i);
                self.set_pinned(i, !p);
            }
        }
    }

    pub(super) fn apply_params(&mut self) {
        match self.controls.edit.validate() {
            Ok(()) => {
                self.controls.error = None;
                if self.controls.edit != self.doc.run.params {
                    self.doc.run.params = self.controls.edit.clone();
                    self.live
                        .send(Command::SetParams(Box::new(self.doc.run.params.clone())));
                }
            }
            Err(e) => self.controls.error = Some(e.to_string()),
        }
    }

    /// A designer control: writes it into the params being edited (the
    /// engine's one mapping, [`telligram::Control::apply`]); true when the
    /// params changed and need applying.
    pub(super) fn apply_designer(&mut self, a: DesignerAction) -> bool {
        match a {
            DesignerAction::Moved(c) => {
                c.apply(c.get(&self.doc.controls), &mut self.controls.edit);
                // The Advanced rows typed as text (the radius list) show the new values.
                let edit = self.controls.edit.clone();
                self.controls.reset_to(&edit);
                self.auto_edit(if c.moves_stage1() {
                    Redo::Stage1
                } else {
                    Redo::Stage2
                });
                true
            }
            DesignerAction::Variation => {
                self.doc.run.seed = self.doc.controls.variation;
                if self.auto() {
                    self.auto_edit(Redo::Stage1);
                } else if self.live.is_active() {
                    self.live_calligram.clear();
                    self.live.send(Command::Reset {
                        seed: Some(self.doc.run.seed),
                    });
                }
                false
            }
            DesignerAction::Auto(on) => {
                self.set_auto(on);
                false
            }
            DesignerAction::SavePreset => {
                let name = self.preset_name.trim().to_owned();
                if telligram::ShippedPreset::named(&name).is_ok() {
                    self.banner = Some(Banner::error(format!(
                        "\"{name}\" is a preset Telligram ships: save yours under another name"
                    )));
                    return false;
                }
                let preset = crate::designer::Preset {
                    name: name.clone(),
                    controls: self.doc.controls,
                };
                match self.data.presets.iter_mut().find(|p| p.name == name) {
                    Some(p) => *p = preset,
                    None => self.data.presets.push(preset),
                }
                self.save_app_data();
                self.banner = Some(Banner::info(format!("Preset \"{name}\" saved")));
                false
            }
            DesignerAction::PickPreset(i) => {
                let Some(p) = self.preset_list().into_iter().nth(i) else {
                    return false;
                };
                if let Err(e) = p.controls.validate() {
                    self.banner = Some(Banner::error(format!("Preset \"{}\": {e}", p.name)));
                    return false;
                }
                self.doc.controls = p.applied_to(&self.doc.controls);
                for c in telligram::Control::ALL {
                    c.apply(c.get(&self.doc.controls), &mut self.controls.edit);
                }
                let edit = self.controls.edit.clone();
                self.controls.reset_to(&edit);
                self.auto_edit(Redo::Stage1);
                true
            }
        }
    }
}

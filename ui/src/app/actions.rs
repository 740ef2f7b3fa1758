//! How the panels' actions change the document and drive the worker.

use telligram::layout;

use super::TelligramApp;
use crate::canvas::CanvasEvent;
use crate::editor::{self, EditorAction};
use crate::realize::{RealizeJob, RealizeRequest, Realized};
use crate::state::{Document, LayoutDoc};
use crate::toolbar::{Banner, ToolbarAction};
use crate::worker::{Command, Event, RunRequest};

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
                    self.doc.params = *in_force;
                    self.controls.reset_to(&self.doc.params);
                    self.controls.error = Some(error);
                }
                Event::Status(_) | Event::Progress(_) => {}
            }
        }
        if std::mem::take(&mut self.live.fresh) {
            if let Some(p) = &self.live.latest {
                self.doc.stage1 = Some(p.state.clone());
                if let Some(first) = p.snapshot.particles.first() {
                    self.doc.pins = first.letters.iter().map(|l| l.pinned).collect();
                }
                if std::mem::take(&mut self.sync_params) && p.snapshot.params != self.doc.params {
                    self.doc.params = p.snapshot.params.clone();
                    self.controls.reset_to(&self.doc.params);
                }
            }
        }
    }

    pub(super) fn start(&mut self, ctx: &egui::Context) {
        if self.live.is_active() {
            return;
        }
        if let Err(e) = self.doc.params.validate() {
            self.banner = Some(Banner::error(e.to_string()));
            return;
        }
        let req = RunRequest {
            text: self.doc.text.clone(),
            prompt: self.doc.prompt.trim().to_owned(),
            params: self.doc.params.clone(),
            seed: self.doc.seed,
            overrides: self.doc.overrides.clone(),
            pins: self.doc.pins.clone(),
            state: self.doc.stage1.clone(),
            start_paused: false,
        };
        self.banner = None;
        self.sync_params = true;
        if let Err(e) = self.live.start(req, ctx) {
            self.banner = Some(Banner::error(format!("cannot start the Stage 1 worker: {e}")));
        }
    }

    /// Starts Stage 2 on the newest Stage 1 state (live or saved).
    pub(super) fn realize(&mut self, ctx: &egui::Context) {
        if self.realizing.is_some() {
            return;
        }
        let state = self
            .live
            .latest
            .as_ref()
            .map(|p| p.state.clone())
            .or_else(|| self.doc.stage1.clone());
        let Some(state) = state else {
            self.banner = Some(Banner::error(
                "run Stage 1 first: there is nothing to realise yet",
            ));
            return;
        };
        let req = RealizeRequest {
            text: self.doc.text.clone(),
            prompt: self.doc.prompt.trim().to_owned(),
            params: self.doc.params.clone(),
            seed: self.doc.seed,
            overrides: self.doc.overrides.clone(),
            state,
        };
        let ctx = ctx.clone();
        match RealizeJob::spawn(req, move || ctx.request_repaint()) {
            Ok(job) => {
                self.realizing = Some(job);
                self.banner = Some(Banner::info("Realizing (Stage 2)…"));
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
                self.banner = Some(if warnings.is_empty() {
                    Banner::info(format!("Realized in {:.0} ms", c.stage2_ms))
                } else {
                    Banner::info(format!("Realized with warnings: {}", warnings.join("; ")))
                });
                let title = format!("{} — {}", self.doc.text.replace('\n', " "), self.doc.prompt);
                self.realized = Some(Realized::new(c, self.doc.params.clone(), title));
                self.show_calligram = true;
            }
            Err(e) => self.banner = Some(Banner::error(format!("Stage 2 failed: {e}"))),
        }
    }

    /// Exports the realised calligram through the dialog; errors go to the banner.
    pub(super) fn export(&mut self, svg: bool) {
        let Some(r) = &self.realized else {
            self.banner = Some(Banner::error("Realize first: there is no calligram to export"));
            return;
        };
        let (title, name, ext) = if svg {
            ("Export SVG", "calligram.svg", "svg")
        } else {
            ("Export PNG", "calligram.png", "png")
        };
        let Some(path) = self.dialog.save_path(title, name, ext) else {
            return;
        };
        let written = if svg {
            r.write_svg(&path)
        } else {
            r.write_png(&path)
        };
        self.banner = Some(match written {
            Ok(()) => Banner::info(format!("Exported {}", path.display())),
            Err(e) => Banner::error(e),
        });
    }

    /// Forgets the run's result: back to the layout editor.
    pub(super) fn clear_result(&mut self) {
        self.live.clear();
        self.realized = None;
        self.show_calligram = false;
        self.doc.stage1 = None;
        self.saved_scene = None;
    }

    // ---- actions ----

    pub(super) fn apply_toolbar(&mut self, ctx: &egui::Context, a: ToolbarAction) {
        match a {
            ToolbarAction::New => {
                self.live.clear();
                self.doc = Document {
                    params: self.doc.params.clone(),
                    ..Document::default()
                };
                self.after_load(None);
            }
            ToolbarAction::Open => {
                if let Some(p) = self.dialog.open_path("Open project", &["json"]) {
                    self.open_project(&p);
                }
            }
            ToolbarAction::OpenRecent(p) => self.open_project(&p),
            ToolbarAction::Save => match self.project_path.clone() {
                Some(p) => self.save_project(&p),
                None => self.save_as(),
            },
            ToolbarAction::SaveAs => self.save_as(),
            ToolbarAction::Undo | ToolbarAction::Redo if !self.live.is_active() => {
                let cur = self.doc.layout_doc();
                let step = if a == ToolbarAction::Undo {
                    self.history.undo(cur)
                } else {
                    self.history.redo(cur)
                };
                if let Some(l) = step {
                    self.doc.set_layout_doc(l);
                    if self.doc.stage1.is_none() {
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
                if !self.live.send(Command::Reset {
                    seed: Some(self.doc.seed),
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
                let (old, new) = (layout::letters(&before.text), layout::letters(&self.doc.text));
                if old != new {
                    let keep = old.iter().zip(&new).take_while(|(a, b)| a == b).count();
                    self.doc.overrides.truncate(keep);
                    self.doc.pins.truncate(keep);
                }
                self.clear_result();
            }
            EditorAction::PromptChanged => {
                if !self.live.is_active() && self.live.latest.is_some() {
                    // The shown result was for another prompt; the layout stays.
                    self.clear_result();
                }
            }
            EditorAction::ChooseSilhouetteFile => {
                if let Some(p) = self.dialog.open_path("Choose a silhouette", &["svg", "png"]) {
                    self.doc.prompt = p.display().to_string();
                }
            }
            EditorAction::MoveLine { line, up } => {
                let moved = self
                    .fonts
                    .get(self.doc.params.layout.joint_spacing)
                    .ok()
                    .and_then(|f| {
                        editor::move_line(&self.doc.layout_doc(), line, up, f, &self.doc.params.layout)
                    });
                if let Some(l) = moved {
                    self.record_layout(l);
                }
            }
            EditorAction::RealignLine(line) => {
                let l = editor::realign_line(&self.doc.layout_doc(), line);
                self.record_layout(l);
            }
            EditorAction::ResetLayout => {
                let mut l = self.doc.layout_doc();
                l.overrides.clear();
                self.record_layout(l);
            }
            EditorAction::Select(i) => self.selected = Some(i),
            EditorAction::SetPinned { letter, pinned } => self.set_pinned(letter, pinned),
        }
    }

    /// Applies a layout edit as one undo step.
    pub(super) fn record_layout(&mut self, l: LayoutDoc) {
        let before = self.doc.layout_doc();
        if l != before {
            self.history.record(before);
            self.doc.set_layout_doc(l);
            if self.doc.stage1.is_none() {
                self.clear_result();
            }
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
            CanvasEvent::DragStarted => self.drag_before = Some(self.doc.layout_doc()),
            CanvasEvent::SetPose { letter, pose } => {
                if pose.is_finite() && pose.sx > 0.0 && pose.sy > 0.0 {
                    self.doc.set_override(letter, pose);
                }
            }
            CanvasEvent::DragEnded => {
                if let Some(before) = self.drag_before.take() {
                    if before != self.doc.layout_doc() {
                        self.history.record(before);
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
                if self.controls.edit != self.doc.params {
                    self.doc.params = self.controls.edit.clone();
                    self.live
                        .send(Command::SetParams(Box::new(self.doc.params.clone())));
                }
            }
            Err(e) => self.controls.error = Some(e.to_string()),
        }
    }

    pub(super) fn apply_seed(&mut self, reset: bool) {
        if reset {
            self.live.send(Command::Reset {
                seed: Some(self.doc.seed),
            });
        }
    }
}

//! [`TelligramApp`]: the window, its panels, and how their actions change the
//! document, the worker and the files. Drawing happens first; the actions the
//! panels return are applied after, so no panel holds the app borrowed.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context as _;
use egui::{Key, KeyboardShortcut, Modifiers, Ui};
use telligram::font::SkeletonFont;
use telligram::layout;
use telligram::project::Project;
use telligram::stage1::Snapshot;

use crate::autosave::{self, Autosave, Recovery};
use crate::canvas::{self, CanvasEvent, CanvasInput, CanvasState, Layers};
use crate::controls::{self, ControlsState};
use crate::editor::{self, EditorAction, EditorInfo, EditorState};
use crate::export::{NoDialog, RfdDialog, SaveDialog};
use crate::history::History;
use crate::live::Live;
use crate::plot;
use crate::scene::Scene;
use crate::state::{unix_ms, AppData, Document, LayoutDoc};
use crate::toolbar::{self, Banner, StatusInfo, ToolbarAction, ToolbarInfo};
use crate::variants;
use crate::worker::{Command, Event, RunRequest, RunStatus};

/// How the app is set up: where its data lives, how it asks for files, and
/// what it opens with.
pub struct AppConfig {
    /// Autosave, recent files and app data (`TELLIGRAM_DATA_DIR`, else XDG).
    pub data_dir: PathBuf,
    pub dialog: Box<dyn SaveDialog>,
    /// The document the app starts with.
    pub document: Document,
    /// A project to open at start (instead of `document`).
    pub open: Option<PathBuf>,
    pub autosave_interval: Duration,
    /// Offer to restore a newer autosave at start.
    pub offer_recovery: bool,
    /// Show it/s, ms and clock times (image snapshots turn them off).
    pub show_timings: bool,
}

impl AppConfig {
    /// Headless defaults: no dialogs, an empty document, autosave every 5 s.
    pub fn new(data_dir: impl Into<PathBuf>) -> Self {
        AppConfig {
            data_dir: data_dir.into(),
            dialog: Box::new(NoDialog),
            document: Document::default(),
            open: None,
            autosave_interval: Duration::from_secs(5),
            offer_recovery: true,
            show_timings: true,
        }
    }

    /// The desktop app: native dialogs, the default data dir, a starter word.
    pub fn desktop() -> Self {
        AppConfig {
            dialog: Box::new(RfdDialog),
            document: Document::new("CAMEL", "camel", 0, Default::default()),
            ..AppConfig::new(autosave::default_data_dir())
        }
    }

    pub fn with_dialog(mut self, d: impl SaveDialog + 'static) -> Self {
        self.dialog = Box::new(d);
        self
    }

    pub fn with_document(mut self, d: Document) -> Self {
        self.document = d;
        self
    }
}

/// The editor's preview of the layout, rebuilt when its inputs change.
struct Preview {
    text: String,
    params: telligram::params::LayoutParams,
    overrides: Vec<Option<layout::Pose>>,
    pins: Vec<bool>,
    scene: Result<Scene, String>,
}

/// The skeleton font for the current joint spacing, parsed once per spacing.
#[derive(Default)]
struct FontCache(Option<(f64, Result<SkeletonFont, String>)>);

impl FontCache {
    fn get(&mut self, spacing: f64) -> Result<&SkeletonFont, String> {
        if !matches!(&self.0, Some((s, _)) if *s == spacing) {
            let f = SkeletonFont::embedded(spacing).map_err(|e| e.to_string());
            self.0 = Some((spacing, f));
        }
        match &self.0 {
            Some((_, Ok(f))) => Ok(f),
            Some((_, Err(e))) => Err(e.clone()),
            None => Err("no font".into()),
        }
    }
}

/// The Telligram desktop app.
pub struct TelligramApp {
    data_dir: PathBuf,
    dialog: Box<dyn SaveDialog>,
    show_timings: bool,
    doc: Document,
    data: AppData,
    project_path: Option<PathBuf>,
    /// The document as last saved explicitly (for "modified").
    saved_doc: Document,
    /// The document as last autosaved.
    autosaved_doc: Document,
    autosave: Autosave,
    recovery: Option<Recovery>,
    history: History<LayoutDoc>,
    editor: EditorState,
    controls: ControlsState,
    canvas: CanvasState,
    drag_before: Option<LayoutDoc>,
    live: Live,
    selected: Option<usize>,
    banner: Option<Banner>,
    fonts: FontCache,
    preview: Option<Preview>,
    saved_scene: Option<(telligram::stage1::State, Scene)>,
    /// The first progress of a run syncs the params in force back to the document.
    sync_params: bool,
}

impl TelligramApp {
    pub fn new(config: AppConfig) -> Self {
        // Parse the silhouette library in the background: the first prompt lookup needs it.
        let _ = std::thread::Builder::new()
            .name("library-load".into())
            .spawn(|| telligram::library::Library::embedded().map(|_| ()));
        let mut banner = None;
        let data = AppData::load(&config.data_dir).unwrap_or_else(|e| {
            banner = Some(Banner::error(format!("{e:#} (using defaults)")));
            AppData::default()
        });
        let recovery = if config.offer_recovery {
            autosave::find_recovery(&config.data_dir, data.last_explicit_save_ms).unwrap_or_else(|e| {
                banner = Some(Banner::error(format!("{e:#}")));
                None
            })
        } else {
            None
        };
        let doc = config.document;
        let mut app = TelligramApp {
            autosave: Autosave::new(&config.data_dir, config.autosave_interval),
            data_dir: config.data_dir,
            dialog: config.dialog,
            show_timings: config.show_timings,
            controls: ControlsState::new(&doc.params),
            saved_doc: doc.clone(),
            autosaved_doc: doc.clone(),
            doc,
            data,
            project_path: None,
            recovery,
            history: History::default(),
            editor: EditorState::default(),
            canvas: CanvasState::default(),
            drag_before: None,
            live: Live::default(),
            selected: None,
            banner,
            fonts: FontCache::default(),
            preview: None,
            saved_scene: None,
            sync_params: false,
        };
        if let Some(p) = config.open {
            app.open_project(&p);
        }
        app
    }

    // ---- read access, for tests and the bench ----

    pub fn document(&self) -> &Document {
        &self.doc
    }

    /// The newest snapshot from the worker.
    pub fn latest_snapshot(&self) -> Option<&Snapshot> {
        self.live.latest.as_ref().map(|p| &p.snapshot)
    }

    pub fn status(&self) -> Option<RunStatus> {
        self.live.status
    }

    /// Progress events received from the worker in this run.
    pub fn progress_received(&self) -> usize {
        self.live.received
    }

    pub fn banner_text(&self) -> Option<&str> {
        self.banner.as_ref().map(|b| b.text.as_str())
    }

    pub fn has_recovery_offer(&self) -> bool {
        self.recovery.is_some()
    }

    pub fn worker_thread_name(&self) -> Option<&str> {
        self.live.thread_name()
    }

    pub fn project_path(&self) -> Option<&Path> {
        self.project_path.as_deref()
    }

    pub fn autosave_path(&self) -> &Path {
        self.autosave.path()
    }

    pub fn set_dialog(&mut self, d: Box<dyn SaveDialog>) {
        self.dialog = d;
    }

    /// Runs a toolbar action as if its button was clicked.
    pub fn toolbar_action(&mut self, ctx: &egui::Context, a: ToolbarAction) {
        self.apply_toolbar(ctx, a);
    }

    // ---- the frame ----

    /// The whole window for one frame.
    pub fn ui_root(&mut self, ui: &mut Ui) {
        let ctx = ui.ctx().clone();
        self.poll_worker(&ctx);
        let mut tool_actions = self.shortcuts(ui);
        let mut editor_actions = Vec::new();
        let mut canvas_events = Vec::new();
        let mut picked = None;
        let mut params_changed = false;
        let mut seed_action = None;

        egui::Panel::top("toolbar").show(ui, |ui| {
            tool_actions.extend(toolbar::toolbar_ui(ui, &self.toolbar_info()));
            self.banners_ui(ui);
        });
        egui::Panel::bottom("status").show(ui, |ui| toolbar::status_ui(ui, &self.status_info()));
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size(190.0)
            .show(ui, |ui| {
                ui.columns(2, |cols| {
                    cols[0].strong("Losses");
                    plot::loss_plot_ui(&mut cols[0], &self.live.losses);
                    cols[1].strong("Variants");
                    picked = variants::variants_ui(
                        &mut cols[1],
                        &self.live.scenes,
                        &self.live.textures,
                        &self.data.view,
                    );
                });
            });
        egui::Panel::left("editor")
            .resizable(true)
            .default_size(290.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let letters = self.letter_list();
                    let layout_error = self.layout_error();
                    let info = EditorInfo {
                        letters: &letters,
                        selected: self.selected,
                        locked: self.live.is_active(),
                        layout_error: layout_error.as_deref(),
                    };
                    editor_actions = editor::editor_ui(ui, &mut self.editor, &mut self.doc, &info);
                });
            });
        egui::Panel::right("params")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    seed_action = controls::seed_ui(ui, &mut self.doc.seed, self.live.is_active());
                    params_changed = controls::params_ui(ui, &mut self.controls, self.live.is_active());
                });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            if canvas::view_toggles_ui(ui, &mut self.data.view) {
                self.save_app_data();
            }
            canvas_events = self.canvas_panel(ui);
        });

        for a in editor_actions {
            self.apply_editor(a);
        }
        for e in canvas_events {
            self.apply_canvas(e);
        }
        if params_changed {
            self.apply_params();
        }
        if let Some(new_seed) = seed_action {
            self.apply_seed(new_seed);
        }
        if let Some(j) = picked {
            self.live.send(Command::PickParticle(j));
        }
        for a in tool_actions {
            self.apply_toolbar(&ctx, a);
        }
        self.autosave_tick();
    }

    fn shortcuts(&mut self, ui: &Ui) -> Vec<ToolbarAction> {
        if ui.ctx().egui_wants_keyboard_input() {
            return Vec::new();
        }
        let shift_cmd = Modifiers::COMMAND | Modifiers::SHIFT;
        let table = [
            (KeyboardShortcut::new(shift_cmd, Key::Z), ToolbarAction::Redo),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::Y),
                ToolbarAction::Redo,
            ),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::Z),
                ToolbarAction::Undo,
            ),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::S),
                ToolbarAction::Save,
            ),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::O),
                ToolbarAction::Open,
            ),
        ];
        ui.input_mut(|i| {
            table
                .into_iter()
                .filter(|(k, _)| i.consume_shortcut(k))
                .map(|(_, a)| a)
                .take(1)
                .collect()
        })
    }

    fn toolbar_info(&self) -> ToolbarInfo<'_> {
        ToolbarInfo {
            can_undo: self.history.can_undo(),
            can_redo: self.history.can_redo(),
            status: self.live.status,
            active: self.live.is_active(),
            has_result: self.live.latest.is_some() || self.doc.stage1.is_some(),
            recent: &self.data.recent,
        }
    }

    fn status_info(&self) -> StatusInfo<'_> {
        let snap = self.latest_snapshot();
        StatusInfo {
            status: self.live.status,
            iteration: snap.map(|s| (s.iteration, s.steps)).or_else(|| {
                self.doc
                    .stage1
                    .as_ref()
                    .map(|s| (s.iteration, self.doc.params.stage1.steps))
            }),
            losses: snap.filter(|s| s.iteration > 0).map(|s| s.losses),
            rate: self.live.iterations_per_second(),
            ms_per_iteration: snap.filter(|s| s.iteration > 0).map(|s| s.timings.total_ms),
            path: self.project_path.as_deref(),
            dirty: self.doc != self.saved_doc,
            autosaved: None,
            show_timings: self.show_timings,
        }
    }

    fn banners_ui(&mut self, ui: &mut Ui) {
        if let Some(r) = &self.recovery {
            let when = if self.show_timings {
                autosave::clock(r.saved_at)
            } else {
                "recently".to_owned()
            };
            match toolbar::recovery_ui(ui, &when, &r.project.text.replace('\n', " / ")) {
                Some(true) => self.restore_autosave(),
                Some(false) => {
                    self.recovery = None;
                    if let Err(e) = self.autosave.discard() {
                        self.banner = Some(Banner::error(format!("{e:#}")));
                    }
                }
                None => {}
            }
        }
        if let Some(b) = &self.banner {
            if toolbar::banner_ui(ui, b) {
                self.banner = None;
            }
        }
    }

    // ---- worker ----

    fn poll_worker(&mut self, ctx: &egui::Context) {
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

    fn start(&mut self, ctx: &egui::Context) {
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

    /// Forgets the run's result: back to the layout editor.
    fn clear_result(&mut self) {
        self.live.clear();
        self.doc.stage1 = None;
        self.saved_scene = None;
    }

    // ---- actions ----

    fn apply_toolbar(&mut self, ctx: &egui::Context, a: ToolbarAction) {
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

    fn apply_editor(&mut self, a: EditorAction) {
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
    fn record_layout(&mut self, l: LayoutDoc) {
        let before = self.doc.layout_doc();
        if l != before {
            self.history.record(before);
            self.doc.set_layout_doc(l);
            if self.doc.stage1.is_none() {
                self.clear_result();
            }
        }
    }

    fn set_pinned(&mut self, letter: usize, pinned: bool) {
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

    fn apply_canvas(&mut self, e: CanvasEvent) {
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

    fn apply_params(&mut self) {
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

    fn apply_seed(&mut self, reset: bool) {
        if reset {
            self.live.send(Command::Reset {
                seed: Some(self.doc.seed),
            });
        }
    }

    // ---- canvas ----

    fn canvas_panel(&mut self, ui: &mut Ui) -> Vec<CanvasEvent> {
        self.refresh_preview();
        let editable = !self.live.is_active() && self.live.latest.is_none() && self.doc.stage1.is_none();
        let empty = Scene::default();
        let (scene, layers, overlay): (&Scene, Layers, Option<String>) =
            if let Some(s) = self.live.scenes.first() {
                (s, self.live.textures.layers(0, &self.data.view), None)
            } else if self.doc.stage1.is_some() {
                self.refresh_saved_scene();
                let s = self.saved_scene.as_ref().map_or(&empty, |(_, s)| s);
                (
                    s,
                    Layers::default(),
                    Some("Saved Stage 1 state: Start continues it, Reset returns to the layout".to_owned()),
                )
            } else {
                match self.preview.as_ref().map(|p| &p.scene) {
                    Some(Ok(s)) if !s.letters.is_empty() => (s, Layers::default(), None),
                    Some(Err(e)) if !self.doc.text.trim().is_empty() => {
                        (&empty, Layers::default(), Some(e.clone()))
                    }
                    _ => (&empty, Layers::default(), Some("Type a text to begin".to_owned())),
                }
            };
        if self.live.status == Some(RunStatus::Preparing) && self.live.latest.is_none() {
            ui.weak("Preparing the prior...");
        }
        let input = CanvasInput {
            scene,
            layers,
            view: &self.data.view,
            selected: self.selected.filter(|i| *i < scene.letters.len()),
            editable,
            stroke_radius_font: self.doc.params.layout.stroke_radius,
            overlay: overlay.as_deref(),
        };
        canvas::canvas_ui(ui, &mut self.canvas, &input)
    }

    fn refresh_preview(&mut self) {
        let fresh = self.preview.as_ref().is_some_and(|p| {
            p.text == self.doc.text
                && p.params == self.doc.params.layout
                && p.overrides == self.doc.overrides
                && p.pins == self.doc.pins
        });
        if fresh {
            return;
        }
        let params = self.doc.params.layout.clone();
        let (text, overrides, pins) = (
            self.doc.text.clone(),
            self.doc.overrides.clone(),
            self.doc.pins.clone(),
        );
        let scene = self.fonts.get(params.joint_spacing).and_then(|f| {
            layout::layout(&text, f, &params, params.max_letters, &overrides)
                .map(|l| Scene::from_layout(&l, f, params.stroke_radius, &pins))
                .map_err(|e| e.to_string())
        });
        self.preview = Some(Preview {
            text,
            params,
            overrides,
            pins,
            scene,
        });
    }

    fn refresh_saved_scene(&mut self) {
        let Some(state) = self.doc.stage1.clone() else {
            self.saved_scene = None;
            return;
        };
        if self.saved_scene.as_ref().is_some_and(|(s, _)| *s == state) {
            return;
        }
        let radius = self.doc.params.layout.stroke_radius;
        let scene = self
            .fonts
            .get(self.doc.params.layout.joint_spacing)
            .map(|f| Scene::from_state(&state, 0, f, radius))
            .unwrap_or_default();
        self.saved_scene = Some((state, scene));
    }

    fn layout_error(&self) -> Option<String> {
        if self.doc.text.trim().is_empty() {
            return None;
        }
        match self.preview.as_ref().map(|p| &p.scene) {
            Some(Err(e)) => Some(e.clone()),
            _ => None,
        }
    }

    /// The letters and pins the editor lists: from the run if there is one.
    fn letter_list(&self) -> Vec<(char, bool)> {
        let scene = self
            .live
            .scenes
            .first()
            .or(match self.preview.as_ref().map(|p| &p.scene) {
                Some(Ok(s)) => Some(s),
                _ => None,
            });
        match scene {
            Some(s) => s.letters.iter().map(|l| (l.ch, l.pinned)).collect(),
            None => Vec::new(),
        }
    }

    // ---- files ----

    fn open_project(&mut self, path: &Path) {
        match Project::load(path).with_context(|| format!("cannot open {}", path.display())) {
            Ok(p) => {
                self.live.clear();
                self.doc = Document::from_project(p);
                self.after_load(Some(path.to_owned()));
                self.data.add_recent(path);
                self.save_app_data();
                self.banner = Some(Banner::info(format!("Opened {}", path.display())));
            }
            Err(e) => self.banner = Some(Banner::error(format!("{e:#}"))),
        }
    }

    fn after_load(&mut self, path: Option<PathBuf>) {
        self.project_path = path;
        self.history.clear();
        self.controls.reset_to(&self.doc.params);
        self.saved_doc = self.doc.clone();
        self.autosaved_doc = self.doc.clone();
        self.autosave.mark_clean();
        self.selected = None;
        self.preview = None;
        self.saved_scene = None;
    }

    fn save_as(&mut self) {
        let default = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or_else(|| "project.json".to_owned(), |n| n.to_string_lossy().into_owned());
        if let Some(p) = self.dialog.save_path("Save project", &default, "json") {
            self.save_project(&p);
        }
    }

    fn save_project(&mut self, path: &Path) {
        let res = self
            .doc
            .to_project()
            .save(path)
            .with_context(|| format!("cannot save {}", path.display()));
        match res {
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
            Err(e) => self.banner = Some(Banner::error(format!("{e:#}"))),
        }
    }

    fn save_app_data(&mut self) {
        if let Err(e) = self.data.save(&self.data_dir) {
            self.banner = Some(Banner::error(format!("{e:#}")));
        }
    }

    fn restore_autosave(&mut self) {
        if let Some(r) = self.recovery.take() {
            self.live.clear();
            self.doc = Document::from_project(r.project);
            self.after_load(None);
            // Restored work is not saved anywhere yet.
            self.saved_doc = Document::default();
            self.banner = Some(Banner::info("Restored the autosave; save it to keep it"));
        }
    }

    fn autosave_tick(&mut self) {
        if self.recovery.is_some() {
            return; // do not overwrite what the user may still restore
        }
        if self.doc != self.autosaved_doc {
            self.autosave.mark_dirty();
        }
        let now = Instant::now();
        if self.autosave.due(now) {
            self.autosaved_doc = self.doc.clone();
            if let Err(e) = self.autosave.write(&self.doc.to_project(), now) {
                self.banner = Some(Banner::error(format!("{e:#}")));
            }
        }
    }

    /// Writes a pending autosave now (on exit).
    pub fn flush_autosave(&mut self) {
        if self.recovery.is_none() && self.doc != self.autosaved_doc {
            self.autosaved_doc = self.doc.clone();
            let _ = self.autosave.write(&self.doc.to_project(), Instant::now());
        }
    }
}

impl eframe::App for TelligramApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.ui_root(ui);
    }

    fn on_exit(&mut self) {
        self.flush_autosave();
    }
}

//! [`TelligramApp`]: the window and its panels. Drawing happens first; the
//! actions the panels return are applied after (`actions.rs`), so no panel
//! holds the app borrowed. `preview.rs` builds what the canvas shows;
//! `files.rs` opens, saves, autosaves and recovers projects; `auto.rs` is
//! Auto (type to see).

mod actions;
mod auto;
mod files;
mod grid;
mod preview;

use auto::AutoState;
pub use auto::{Redo, AUTO_DEBOUNCE};

use preview::{FontCache, Preview};

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui::{Key, KeyboardShortcut, Modifiers, Ui};
use telligram::{Run, Snapshot};

use crate::autosave::{self, Autosave, Recovery};
use crate::canvas::{self, CanvasState};
use crate::controls::{self, ControlsState};
use crate::designer;
use crate::editor::{self, EditorInfo, EditorState};
use crate::export::{InAppDialog, NoDialog, RfdDialog, SaveDialog};
use crate::file_dialog::FileDialog;
use crate::history::History;
use crate::live::Live;
use crate::live_calligram::LiveCalligram;
use crate::plot;
use crate::realize::{RealizeJob, Realized};
use crate::scene::Scene;
use crate::state::{AppData, LayoutDoc};
use crate::targets::{self, TargetsState};
use crate::toolbar::{self, Banner, StatusInfo, ToolbarAction, ToolbarInfo};
use crate::variants;
use crate::worker::RunStatus;
use telligram::Project;

/// How the app is set up: where its data lives, how it asks for files, and
/// what it opens with.
pub struct AppConfig {
    /// Autosave, recent files and app data (`TELLIGRAM_DATA_DIR`, else XDG).
    pub data_dir: PathBuf,
    pub dialog: Box<dyn SaveDialog>,
    /// The document the app starts with.
    pub document: Project,
    /// A project to open at start (instead of `document`).
    pub open: Option<PathBuf>,
    pub autosave_interval: Duration,
    /// Offer to restore a newer autosave at start.
    pub offer_recovery: bool,
    /// Show it/s, ms and clock times (image snapshots turn them off).
    pub show_timings: bool,
    /// Whether Auto is on where the app's data holds no choice yet: on in
    /// the desktop app, off in headless tests (which start runs by hand).
    pub auto: bool,
    /// Auto's quiet time after the last edit ([`AUTO_DEBOUNCE`]).
    pub auto_debounce: Duration,
}

impl AppConfig {
    /// Headless defaults: no dialogs, an empty document, autosave every 5 s.
    pub fn new(data_dir: impl Into<PathBuf>) -> Self {
        AppConfig {
            data_dir: data_dir.into(),
            dialog: Box::new(NoDialog),
            document: Project::default(),
            open: None,
            autosave_interval: Duration::from_secs(5),
            offer_recovery: true,
            show_timings: true,
            auto: false,
            auto_debounce: AUTO_DEBOUNCE,
        }
    }

    /// The desktop app: native dialogs (the in-app one where no portal
    /// answers, or always with `TELLIGRAM_FILE_DIALOG=builtin`), the default
    /// data dir, a starter word.
    pub fn desktop() -> Self {
        let dialog: Box<dyn SaveDialog> = match std::env::var("TELLIGRAM_FILE_DIALOG").as_deref() {
            Ok("builtin") => Box::new(InAppDialog),
            _ => Box::new(RfdDialog),
        };
        AppConfig {
            dialog,
            document: Project::new(Run::new("CAMEL", "camel", 0, Default::default())),
            auto: true,
            ..AppConfig::new(autosave::default_data_dir())
        }
    }

    pub fn with_dialog(mut self, d: impl SaveDialog + 'static) -> Self {
        self.dialog = Box::new(d);
        self
    }

    pub fn with_document(mut self, d: Project) -> Self {
        self.document = d;
        self
    }
}

/// What a file asked for is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilePurpose {
    OpenProject,
    SaveProject,
    ExportSvg,
    ExportPng,
    Silhouette,
    /// The folder Export all writes the variants into.
    ExportVariants,
}

/// The Telligram desktop app.
pub struct TelligramApp {
    data_dir: PathBuf,
    dialog: Box<dyn SaveDialog>,
    show_timings: bool,
    doc: Project,
    data: AppData,
    project_path: Option<PathBuf>,
    /// The document as last saved explicitly (for "modified").
    saved_doc: Project,
    /// The document as last autosaved.
    autosaved_doc: Project,
    autosave: Autosave,
    /// A change that matters happened (a run ended or paused, Stage 2
    /// finished): the next tick autosaves without waiting for the interval.
    autosave_now: bool,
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
    saved_scene: Option<(telligram::State, Scene)>,
    /// The scenes of a saved state's particles for the variants grid (one per
    /// particle, when it has several), built once per state.
    saved_variants: Option<(telligram::State, Vec<Scene>)>,
    /// The first progress of a run syncs the params in force back to the document.
    sync_params: bool,
    /// Stage 2 in progress, and its last result.
    realizing: Option<RealizeJob>,
    realized: Option<Realized>,
    show_calligram: bool,
    /// Stage 2 at preview size on the newest Stage 1 state (the Calligram view).
    live_calligram: LiveCalligram,
    /// The in-app file dialog while it is open, and what it is for.
    file_dialog: Option<(FileDialog, FilePurpose)>,
    /// The folder of the last file chosen (where the next dialog starts).
    last_dir: Option<PathBuf>,
    targets: TargetsState,
    /// A Space press waits for its release: a pan on the canvas in between is not a start/pause.
    space_armed: bool,
    /// The banner text last written to stderr.
    logged_banner: Option<String>,
    /// Auto's timer and what it owes.
    auto_state: AutoState,
    /// Auto where the app's data has no choice.
    auto_default: bool,
    /// The preset name being typed.
    preset_name: String,
    /// The canvas drew the figure guide in the last frame.
    guide_shown: bool,
    /// Export all in progress.
    exporting: Option<crate::export_all::ExportAllJob>,
}

impl TelligramApp {
    pub fn new(config: AppConfig) -> Self {
        // Parse the silhouette library in the background: the first prompt lookup needs it.
        let _ = std::thread::Builder::new()
            .name("library-load".into())
            .spawn(|| telligram::Library::embedded().map(|_| ()));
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
            autosave_now: false,
            data_dir: config.data_dir,
            dialog: config.dialog,
            show_timings: config.show_timings,
            controls: ControlsState::new(&doc.run.params),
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
            saved_variants: None,
            sync_params: false,
            realizing: None,
            realized: None,
            show_calligram: false,
            live_calligram: LiveCalligram::default(),
            file_dialog: None,
            last_dir: None,
            targets: TargetsState::default(),
            space_armed: false,
            logged_banner: None,
            auto_state: AutoState::new(config.auto_debounce),
            auto_default: config.auto,
            preset_name: String::new(),
            guide_shown: false,
            exporting: None,
        };
        if let Some(p) = config.open {
            app.open_project(&p);
        }
        app
    }

    // ---- read access, for tests and the bench ----

    pub fn document(&self) -> &Project {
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

    /// Whether Stage 2 is running.
    pub fn is_realizing(&self) -> bool {
        self.realizing.is_some()
    }

    /// The realised calligram, once Stage 2 has run.
    pub fn calligram(&self) -> Option<&telligram::Calligram> {
        self.realized.as_ref().map(|r| &r.calligram)
    }

    /// The editor's layout as the canvas draws it (before a run), if the
    /// text lays out.
    pub fn layout_scene(&self) -> Option<&crate::scene::Scene> {
        self.preview.as_ref().and_then(|p| p.scene.as_ref().ok())
    }

    /// The live run's scene of particle `j` as the canvas draws it (its
    /// outline letters' bent outlines included once the outline thread has
    /// built them), if a run has shown one.
    pub fn live_scene(&self, j: usize) -> Option<&crate::scene::Scene> {
        self.live.scenes.get(j)
    }

    /// The newest live calligram preview (Stage 2 at preview size), if any.
    pub fn live_calligram(&self) -> Option<&telligram::Calligram> {
        self.live_calligram.calligram()
    }

    /// How many variants the newest live preview shows (each variant's own
    /// calligram; 0 before the first preview).
    pub fn live_variants_shown(&self) -> usize {
        self.live_calligram.variants_shown()
    }

    /// Live calligram previews received since the app started.
    pub fn live_calligrams_received(&self) -> usize {
        self.live_calligram.received
    }

    /// Whether a live calligram preview is being made now.
    pub fn is_previewing(&self) -> bool {
        self.live_calligram.is_busy()
    }

    /// The live calligram's thread, once started.
    pub fn preview_thread_name(&self) -> Option<&str> {
        self.live_calligram.thread_name()
    }

    /// The canvas's view toggles.
    pub fn view(&self) -> &crate::state::View {
        &self.data.view
    }

    /// Sets the view toggles as their checkboxes would (and saves them).
    pub fn set_view(&mut self, view: crate::state::View) {
        if view != self.data.view {
            self.data.view = view;
            self.save_app_data();
        }
    }

    /// Where the canvas's paper sits: its zoom and pan.
    pub fn canvas_view(&self) -> canvas::ZoomPan {
        self.canvas.view()
    }

    /// The in-app file dialog's request, while it is open.
    pub fn open_file_dialog(&self) -> Option<(&crate::file_dialog::FileRequest, FilePurpose)> {
        self.file_dialog.as_ref().map(|(d, p)| (d.request(), *p))
    }

    /// Whether the canvas drew the figure guide in the last frame.
    pub fn figure_guide_shown(&self) -> bool {
        self.guide_shown
    }

    /// The ids of the target silhouettes shown for the prompt.
    pub fn target_ids(&self) -> Vec<String> {
        self.targets.ids()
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
        self.poll_realize();
        self.poll_live_calligram(&ctx);
        self.poll_export_all(&ctx);
        let mut tool_actions = self.shortcuts(ui);
        let mut editor_actions = Vec::new();
        let mut canvas_events = Vec::new();
        let mut variant_actions = Vec::new();
        let mut params_changed = false;
        let mut designer_actions = Vec::new();
        let mut exclude = None;

        egui::Panel::top("toolbar").show(ui, |ui| {
            let info = self.toolbar_info();
            let controls = &mut self.controls;
            let mut export_options = |ui: &mut Ui| {
                params_changed |= controls::export_options_ui(ui, controls);
            };
            tool_actions.extend(toolbar::toolbar_ui(ui, &info, &mut export_options));
            self.banners_ui(ui);
        });
        egui::Panel::bottom("status").show(ui, |ui| toolbar::status_ui(ui, &self.status_info()));
        if self.live.scenes.is_empty() {
            self.refresh_saved_variant_scenes();
        }
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size(200.0)
            .min_size(150.0)
            .show(ui, |ui| {
                ui.columns(2, |cols| {
                    cols[0].strong("Losses");
                    plot::loss_plot_ui(&mut cols[0], &self.live.losses);
                    let (scenes, textures) = if self.live.scenes.is_empty() {
                        let saved = self.saved_variants.as_ref().map(|(_, v)| v.as_slice());
                        (saved.unwrap_or(&[]), None)
                    } else {
                        (self.live.scenes.as_slice(), Some(&self.live.textures))
                    };
                    let calligrams = (0..scenes.len())
                        .map(|j| {
                            self.live_calligram
                                .variant_texture_id(j)
                                .filter(|_| self.data.view.calligram && !self.live.scenes.is_empty())
                        })
                        .collect();
                    let info = variants::VariantsInfo {
                        scenes,
                        textures,
                        calligrams,
                        view: &self.data.view,
                        count: self.variants_count(),
                        exporting: self.exporting.as_ref().map(|e| e.progress),
                        running: self.live.is_active(),
                    };
                    variant_actions = variants::variants_ui(&mut cols[1], &info);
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
                        locked: self.live.is_active() && !self.auto(),
                        layout_error: layout_error.as_deref(),
                    };
                    editor_actions = editor::editor_ui(ui, &mut self.editor, &mut self.doc, &info);
                    ui.add_space(6.0);
                    exclude = targets::targets_ui(
                        ui,
                        &mut self.targets,
                        &self.doc.run.silhouette.typed(),
                        &self.doc.run.params.prior,
                    );
                });
            });
        egui::Panel::right("params")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let mut auto = self.auto();
                    let presets = self.preset_list();
                    designer_actions = designer::designer_ui(
                        ui,
                        &mut self.doc.controls,
                        &mut auto,
                        &presets,
                        &mut self.preset_name,
                    );
                    ui.add_space(4.0);
                    egui::CollapsingHeader::new("Advanced")
                        .default_open(false)
                        .show(ui, |ui| {
                            params_changed |=
                                controls::params_ui(ui, &mut self.controls, self.live.is_active());
                        });
                });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            let shows_calligram = self.show_calligram && self.realized.is_some();
            let zoom = (!shows_calligram).then_some(&mut self.canvas);
            if canvas::view_toggles_ui(ui, &mut self.data.view, zoom) {
                self.save_app_data();
            }
            if shows_calligram {
                let target = self.guide_texture(ui.ctx());
                if let Some(r) = &mut self.realized {
                    crate::realize::calligram_ui(ui, r, &self.doc.run.params.export, target);
                }
            } else {
                canvas_events = self.canvas_panel(ui);
            }
        });

        for a in editor_actions {
            self.apply_editor(a);
        }
        for e in canvas_events {
            self.apply_canvas(e);
        }
        if let Some(v) = exclude {
            self.controls.edit.prior.exclude = v;
            params_changed = true;
            self.auto_edit(Redo::Stage1);
        }
        for a in designer_actions {
            params_changed |= self.apply_designer(a);
        }
        if params_changed {
            self.apply_params();
        }
        for a in variant_actions {
            self.apply_variants(&ctx, a);
        }
        for a in tool_actions {
            self.apply_toolbar(&ctx, a);
        }
        let dropped = ui.input(|i| i.raw.dropped_files.clone());
        if !dropped.is_empty() {
            self.dropped_files(&dropped);
        }
        drop_hint_ui(&ctx);
        self.file_dialog_ui(&ctx);
        self.auto_tick(&ctx);
        self.autosave_tick(&ctx);
        self.log_banner();
    }

    /// Each new banner also goes to stderr: a log of what the app told the
    /// user (and what scripted runs, like the real-window test, wait on).
    fn log_banner(&mut self) {
        let text = self.banner.as_ref().map(|b| b.text.as_str());
        if text != self.logged_banner.as_deref() {
            if let Some(t) = text {
                eprintln!("telligram-ui: {t}");
            }
            self.logged_banner = text.map(str::to_owned);
        }
    }

    fn shortcuts(&mut self, ui: &Ui) -> Vec<ToolbarAction> {
        if self.file_dialog.is_some() || ui.ctx().egui_wants_keyboard_input() {
            self.space_armed = false;
            return Vec::new();
        }
        let (space_down, space_up) = ui.input(|i| {
            let mut down = false;
            let mut up = false;
            for e in &i.events {
                if let egui::Event::Key {
                    key: Key::Space,
                    pressed,
                    repeat: false,
                    modifiers,
                    ..
                } = e
                {
                    if *pressed && modifiers.is_none() {
                        down = true;
                    } else if !*pressed {
                        up = true;
                    }
                }
            }
            (down, up)
        });
        let mut out = Vec::new();
        if space_down {
            self.canvas.take_space_pan();
            self.space_armed = true;
        }
        if space_up && std::mem::take(&mut self.space_armed) && !self.canvas.take_space_pan() {
            out.push(ToolbarAction::StartPause);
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
            (KeyboardShortcut::new(shift_cmd, Key::S), ToolbarAction::SaveAs),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::S),
                ToolbarAction::Save,
            ),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::O),
                ToolbarAction::Open,
            ),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::R),
                ToolbarAction::Realize,
            ),
            (KeyboardShortcut::new(shift_cmd, Key::E), ToolbarAction::ExportPng),
            (
                KeyboardShortcut::new(Modifiers::COMMAND, Key::E),
                ToolbarAction::ExportSvg,
            ),
        ];
        let picked: Option<ToolbarAction> = ui.input_mut(|i| {
            table
                .into_iter()
                .find(|(k, _)| i.consume_shortcut(k))
                .map(|(_, a)| a)
        });
        // A shortcut does what its button would: nothing while the button is off.
        out.extend(picked.filter(|a| self.toolbar_info().allows(a)));
        out
    }

    fn toolbar_info(&self) -> ToolbarInfo {
        ToolbarInfo {
            can_undo: self.history.can_undo(),
            can_redo: self.history.can_redo(),
            status: self.live.status,
            active: self.live.is_active(),
            has_result: self.live.latest.is_some() || self.doc.state.is_some(),
            recent: self.data.recent.clone(),
            realizing: self.realizing.is_some(),
            realized: self.realized.as_ref().map(|_| self.show_calligram),
        }
    }

    fn status_info(&self) -> StatusInfo<'_> {
        let snap = self.latest_snapshot();
        StatusInfo {
            status: self.live.status,
            iteration: snap.map(|s| (s.iteration, s.steps)).or_else(|| {
                self.doc
                    .state
                    .as_ref()
                    .map(|s| (s.iteration, self.doc.run.params.stage1.steps))
            }),
            losses: snap.filter(|s| s.iteration > 0).map(|s| s.losses),
            rate: self.live.iterations_per_second(),
            ms_per_iteration: snap.filter(|s| s.iteration > 0).map(|s| s.timings.total_ms),
            path: self.project_path.as_deref(),
            dirty: self.doc != self.saved_doc,
            autosaved: self.autosave.written_at.map(autosave::clock),
            preview: self.data.view.calligram.then(|| {
                (
                    self.live_calligram.status_line(self.show_timings),
                    self.live_calligram.error(),
                )
            }),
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
            match toolbar::recovery_ui(ui, &when, &r.project.run.text.replace('\n', " / ")) {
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
}

impl eframe::App for TelligramApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.ui_root(ui);
    }

    fn on_exit(&mut self) {
        self.flush_autosave();
    }
}

/// While files are dragged over the window: what dropping them does.
fn drop_hint_ui(ctx: &egui::Context) {
    let hovering = ctx.input(|i| !i.raw.hovered_files.is_empty());
    if !hovering {
        return;
    }
    let screen = ctx.content_rect();
    let painter = ctx.layer_painter(egui::LayerId::new(
        egui::Order::Foreground,
        egui::Id::unique("drop-hint"),
    ));
    painter.rect_filled(screen, 0.0, egui::Color32::from_black_alpha(150));
    painter.text(
        screen.center(),
        egui::Align2::CENTER_CENTER,
        "Drop an SVG or PNG to use it as the silhouette, a project .json to open it, or a prior folder",
        egui::FontId::proportional(20.0),
        egui::Color32::WHITE,
    );
}

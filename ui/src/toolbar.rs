//! The toolbar (top), the banners under it (errors, recovery) and the status
//! bar (bottom).
//!
//! The toolbar has three groups: project (New, Open, Recent, Save, Save as),
//! edit (Undo, Redo) and Stage 1 (Start, Pause, Resume, Stop, Reset). A fourth
//! group, Stage 2 (Realize, Export), goes after the Stage 1 group: see
//! [`stage2_group_ui`].

use std::path::PathBuf;

use egui::{Color32, Grid, RichText, Ui};

use crate::worker::RunStatus;

/// What the user asked for from the toolbar (or a shortcut).
#[derive(Clone, Debug, PartialEq)]
pub enum ToolbarAction {
    New,
    Open,
    OpenRecent(PathBuf),
    Save,
    SaveAs,
    Undo,
    Redo,
    Start,
    Pause,
    Resume,
    Stop,
    Reset,
    /// Stage 2 on the current Stage 1 state.
    Realize,
    ExportSvg,
    ExportPng,
    /// Switch the canvas between the Stage 1 view and the realised calligram.
    ShowCalligram(bool),
    /// Space: start, pause or resume, whichever the run allows.
    StartPause,
}

/// The keyboard shortcuts, as the Help menu lists them.
pub const SHORTCUTS: [(&str, &str); 14] = [
    ("Space", "Start / pause / resume Stage 1"),
    ("Ctrl+R", "Realize (Stage 2)"),
    ("Ctrl+S", "Save the project"),
    ("Ctrl+Shift+S", "Save the project as"),
    ("Ctrl+O", "Open a project"),
    ("Ctrl+E", "Export SVG"),
    ("Ctrl+Shift+E", "Export PNG"),
    ("Ctrl+Z", "Undo a layout edit"),
    ("Ctrl+Shift+Z / Ctrl+Y", "Redo"),
    ("Mouse wheel", "Zoom the canvas about the pointer"),
    ("Middle drag, Space+drag", "Pan the canvas"),
    ("Drag, Shift+drag, Ctrl+drag", "Move, scale, rotate a letter"),
    ("Right-click a letter", "Pin / unpin it"),
    ("Drop a file", "SVG/PNG: the silhouette; .json: open the project"),
];

/// What the toolbar needs to know to enable its buttons.
pub struct ToolbarInfo {
    pub can_undo: bool,
    pub can_redo: bool,
    pub status: Option<RunStatus>,
    /// A worker is alive.
    pub active: bool,
    /// A run's result (live or saved) is shown.
    pub has_result: bool,
    pub recent: Vec<PathBuf>,
    /// Stage 2 is running.
    pub realizing: bool,
    /// A realised calligram exists, and whether the canvas shows it.
    pub realized: Option<bool>,
}

impl ToolbarInfo {
    /// Whether `a` can run now: the toolbar enables its buttons with this and
    /// the keyboard shortcuts obey it too.
    pub fn allows(&self, a: &ToolbarAction) -> bool {
        use ToolbarAction as A;
        let s = self.status;
        match a {
            A::Undo => !self.active && self.can_undo,
            A::Redo => !self.active && self.can_redo,
            A::Start => !self.active,
            A::Pause => s == Some(RunStatus::Running),
            A::Resume => s == Some(RunStatus::Paused),
            A::Stop => self.active,
            A::Reset => self.active || self.has_result,
            A::Realize => self.has_result && !self.realizing,
            A::ExportSvg | A::ExportPng => self.realized.is_some(),
            A::New
            | A::Open
            | A::OpenRecent(_)
            | A::Save
            | A::SaveAs
            | A::ShowCalligram(_)
            | A::StartPause => true,
        }
    }
}

/// The toolbar; `export_options` draws the export settings in their menu.
pub fn toolbar_ui(
    ui: &mut Ui,
    info: &ToolbarInfo,
    export_options: &mut dyn FnMut(&mut Ui),
) -> Vec<ToolbarAction> {
    let mut out = Vec::new();
    let mut picked = None;
    let mut toggled = None;
    let mut button = |ui: &mut Ui, label: &str, hint: &str, action: ToolbarAction| {
        if ui
            .add_enabled(info.allows(&action), egui::Button::new(label))
            .on_hover_text(hint)
            .clicked()
        {
            out.push(action);
        }
    };
    ui.horizontal_wrapped(|ui| {
        button(ui, "New", "A new, empty project", ToolbarAction::New);
        button(ui, "Open", "Open a project.json (Ctrl+O)", ToolbarAction::Open);
        ui.add_enabled_ui(!info.recent.is_empty(), |ui| {
            ui.menu_button("Recent", |ui| {
                for p in &info.recent {
                    if ui.button(p.display().to_string()).clicked() {
                        picked = Some(p.clone());
                        ui.close();
                    }
                }
            });
        });
        button(ui, "Save", "Save the project (Ctrl+S)", ToolbarAction::Save);
        button(
            ui,
            "Save as",
            "Save the project under a new name (Ctrl+Shift+S)",
            ToolbarAction::SaveAs,
        );
        ui.separator();
        button(ui, "Undo", "Undo a layout edit (Ctrl+Z)", ToolbarAction::Undo);
        button(
            ui,
            "Redo",
            "Redo a layout edit (Ctrl+Shift+Z)",
            ToolbarAction::Redo,
        );
        ui.separator();
        button(
            ui,
            "Start",
            "Run Stage 1 (continues a stopped or saved run) (Space)",
            ToolbarAction::Start,
        );
        button(
            ui,
            "Pause",
            "Pause after the current iteration (Space)",
            ToolbarAction::Pause,
        );
        button(ui, "Resume", "Continue the run (Space)", ToolbarAction::Resume);
        button(ui, "Stop", "End the run, keeping its result", ToolbarAction::Stop);
        button(
            ui,
            "Reset",
            "Back to the initial layout (with the current seed)",
            ToolbarAction::Reset,
        );
        ui.separator();
        button(
            ui,
            if info.realizing { "Realizing…" } else { "Realize" },
            "Stage 2: turn the current occupancy into readable glyphs (Ctrl+R)",
            ToolbarAction::Realize,
        );
        button(
            ui,
            "Export SVG",
            "Save the realised calligram as vector paths (Ctrl+E)",
            ToolbarAction::ExportSvg,
        );
        button(
            ui,
            "Export PNG",
            "Save the realised calligram as a PNG (Ctrl+Shift+E)",
            ToolbarAction::ExportPng,
        );
        // Stays open while the designer ticks several options.
        egui::containers::menu::MenuButton::new("Export options")
            .config(
                egui::containers::menu::MenuConfig::new()
                    .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside),
            )
            .ui(ui, |ui| {
                ui.set_min_width(260.0);
                ui.label("Saved with the project; used by Export SVG / PNG and the preview.");
                export_options(ui);
            });
        if let Some(shown) = info.realized {
            let mut show = shown;
            if ui.checkbox(&mut show, "Show calligram").changed() {
                toggled = Some(show);
            }
        }
        ui.separator();
        ui.menu_button("Help", |ui| {
            ui.strong("Keyboard and mouse");
            Grid::new("shortcuts")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    for (keys, what) in SHORTCUTS {
                        ui.monospace(keys);
                        ui.label(what);
                        ui.end_row();
                    }
                });
        });
    });
    if let Some(p) = picked {
        out.push(ToolbarAction::OpenRecent(p));
    }
    if let Some(show) = toggled {
        out.push(ToolbarAction::ShowCalligram(show));
    }
    out
}

/// A dismissible message under the toolbar.
#[derive(Clone, Debug, PartialEq)]
pub struct Banner {
    pub error: bool,
    pub text: String,
}

impl Banner {
    pub fn error(text: impl Into<String>) -> Self {
        Banner {
            error: true,
            text: text.into(),
        }
    }

    pub fn info(text: impl Into<String>) -> Self {
        Banner {
            error: false,
            text: text.into(),
        }
    }
}

/// Shows the banner; true when the user dismissed it.
pub fn banner_ui(ui: &mut Ui, banner: &Banner) -> bool {
    let (fill, fg) = if banner.error {
        (Color32::from_rgb(120, 30, 30), Color32::from_rgb(255, 230, 230))
    } else {
        (Color32::from_rgb(30, 70, 110), Color32::from_rgb(225, 240, 255))
    };
    let mut dismissed = false;
    egui::Frame::new()
        .fill(fill)
        .inner_margin(6.0)
        .corner_radius(4.0)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(RichText::new(&banner.text).color(fg));
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    dismissed = ui.button("Dismiss").clicked();
                });
            });
        });
    dismissed
}

/// The recovery offer; `Some(true)` to restore, `Some(false)` to discard.
pub fn recovery_ui(ui: &mut Ui, when: &str, text: &str) -> Option<bool> {
    let mut answer = None;
    egui::Frame::new()
        .fill(Color32::from_rgb(90, 70, 20))
        .inner_margin(6.0)
        .corner_radius(4.0)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(
                    RichText::new(format!(
                        "An autosaved project (\"{text}\", {when}) is newer than your last save."
                    ))
                    .color(Color32::from_rgb(255, 240, 200)),
                );
                if ui.button("Restore autosave").clicked() {
                    answer = Some(true);
                }
                if ui.button("Discard autosave").clicked() {
                    answer = Some(false);
                }
            });
        });
    answer
}

/// What the status bar shows.
pub struct StatusInfo<'a> {
    pub status: Option<RunStatus>,
    pub iteration: Option<(usize, usize)>,
    pub losses: Option<telligram::Losses>,
    pub rate: Option<f64>,
    pub ms_per_iteration: Option<f64>,
    pub path: Option<&'a std::path::Path>,
    pub dirty: bool,
    pub autosaved: Option<String>,
    /// The live calligram's line while its view is on, and why its newest preview failed.
    pub preview: Option<(String, Option<&'a str>)>,
    /// Timings change from run to run: image snapshot tests hide them.
    pub show_timings: bool,
}

pub fn status_ui(ui: &mut Ui, s: &StatusInfo<'_>) {
    ui.horizontal(|ui| {
        let state = s.status.map_or("idle", RunStatus::label);
        ui.label(format!("Stage 1: {state}"));
        if let Some((it, steps)) = s.iteration {
            ui.separator();
            ui.label(format!("Iteration {it} / {steps}"));
        }
        if let Some(l) = s.losses {
            ui.separator();
            ui.label(format!(
                "loss {:.4} (vsd {:.4}, overlap {:.4}, inside {:.4}, single {:.4}, area {:.4})",
                l.total, l.vsd, l.overlap, l.inside, l.single, l.area
            ));
        }
        if s.show_timings {
            if let Some(r) = s.rate {
                ui.separator();
                ui.label(format!("{r:.0} it/s"));
            }
            if let Some(ms) = s.ms_per_iteration {
                ui.label(format!("({ms:.1} ms/it)"));
            }
        }
        if let Some((line, error)) = &s.preview {
            ui.separator();
            let r = ui.label(line);
            if let Some(e) = error {
                r.on_hover_text(*e);
            }
        }
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            if s.show_timings {
                if let Some(a) = &s.autosaved {
                    ui.weak(format!("autosaved {a}"));
                }
            }
            let name = s
                .path
                .map_or_else(|| "unsaved project".to_owned(), |p| p.display().to_string());
            ui.weak(if s.dirty {
                format!("{name} (modified)")
            } else {
                name
            });
        });
    });
}

//! The parameter panel (right): one widget per entry of the engine's settings
//! table [`telligram::FIELDS`], with the field's doc as hover text and the table's
//! range and widget kind, grouped by section in collapsing headers. Nothing
//! here repeats a doc or a range: a new `Params` field gets its control from
//! its declaration. The panel edits a copy; the app validates it and sends the
//! whole `Params` to the worker.

use std::collections::BTreeMap;

use egui::{Button, CollapsingHeader, DragValue, Grid, Response, Slider, Ui};
use telligram::{
    CountWidget, DeviceChoice, FieldKind, FieldSpec, FieldValue, FieldValueMut, NumberWidget, Params,
    PriorChoice,
};

/// The Run section's fields: shown open at the top, not again under Stage 1.
pub const RUN_FIELDS: [&str; 3] = ["stage1.steps", "stage1.particles", "stage1.update"];

/// The sections after Run: the params section, its title, open at the start.
pub const SECTIONS: [(&str, &str, bool); 5] = [
    ("layout", "Layout", false),
    ("stage1", "Stage 1", true),
    ("prior", "Prior", false),
    ("stage2", "Stage 2", false),
    ("export", "Export", false),
];

/// The panel's state: the params being edited and text buffers for the
/// fields typed as text (colours and lists of numbers).
pub struct ControlsState {
    /// What the widgets show (may be invalid while the user edits).
    pub edit: Params,
    /// What the user is typing into each text field, by field path; parsed
    /// into `edit` on every change that parses.
    texts: BTreeMap<&'static str, String>,
    /// The engine's validation message for `edit`, if it is refused.
    pub error: Option<String>,
}

impl ControlsState {
    pub fn new(p: &Params) -> Self {
        let texts = telligram::FIELDS
            .iter()
            .filter_map(|f| match (f.get)(p) {
                FieldValue::Text(s) => Some((f.path, s.to_owned())),
                FieldValue::Prior(m) => Some((f.path, m.to_string())),
                FieldValue::Numbers(v) => Some((f.path, format_numbers(v))),
                _ => None,
            })
            .collect();
        ControlsState {
            edit: p.clone(),
            texts,
            error: None,
        }
    }

    /// Shows `p` (after an open, a rejection, or an undo).
    pub fn reset_to(&mut self, p: &Params) {
        *self = ControlsState::new(p);
    }
}

fn format_numbers(v: &[f64]) -> String {
    v.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
}

fn parse_numbers(s: &str) -> Option<Vec<f64>> {
    s.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().ok())
        .collect()
}

/// The whole panel; true when `st.edit` changed this frame.
pub fn params_ui(ui: &mut Ui, st: &mut ControlsState, running: bool) -> bool {
    if let Some(e) = &st.error {
        ui.colored_label(egui::Color32::from_rgb(200, 60, 50), e);
    }
    let mut changed = section_ui(ui, "Run", true, st, running, |f| RUN_FIELDS.contains(&f.path));
    for (key, title, open) in SECTIONS {
        changed |= section_ui(ui, title, open, st, running, |f| {
            f.section() == key && !RUN_FIELDS.contains(&f.path)
        });
    }
    changed
}

/// The export settings on their own (the toolbar's "Export options"): the
/// same rows as the panel's Export section, editing the same params.
pub fn export_options_ui(ui: &mut Ui, st: &mut ControlsState) -> bool {
    Grid::new("export-options")
        .num_columns(2)
        .show(ui, |ui| rows_ui(ui, st, false, |f| f.section() == "export"))
        .inner
}

/// A collapsing header with a two-column grid of the fields `show` picks.
fn section_ui(
    ui: &mut Ui,
    title: &str,
    open: bool,
    st: &mut ControlsState,
    running: bool,
    show: impl Fn(&FieldSpec) -> bool,
) -> bool {
    CollapsingHeader::new(title)
        .default_open(open)
        .show(ui, |ui| {
            Grid::new(title)
                .num_columns(2)
                .spacing([8.0, 4.0])
                .show(ui, |ui| rows_ui(ui, st, running, show))
                .inner
        })
        .body_returned
        .unwrap_or(false)
}

fn rows_ui(ui: &mut Ui, st: &mut ControlsState, running: bool, show: impl Fn(&FieldSpec) -> bool) -> bool {
    let mut changed = false;
    for f in telligram::FIELDS.iter().filter(|f| show(f)) {
        changed |= field_row(ui, f, st, running);
    }
    changed
}

/// One grid row: the label (or an empty cell before a checkbox) and the widget.
fn field_row(ui: &mut Ui, f: &FieldSpec, st: &mut ControlsState, running: bool) -> bool {
    let label = f.label();
    let mut doc = f.doc();
    if running && f.path == "stage1.resolution" {
        doc.push_str(" Changes with a new run, not during one.");
    }
    let ControlsState { edit, texts, error } = st;
    let changed = match (f.kind, (f.get_mut)(edit)) {
        (FieldKind::Bool, FieldValueMut::Bool(v)) => {
            ui.label("");
            ui.checkbox(v, label).on_hover_text(&doc).changed()
        }
        (kind, value) => {
            let l = ui.label(label).on_hover_text(&doc);
            let text = texts.entry(f.path).or_default();
            let (r, changed) = value_ui(ui, f.path, kind, value, text, error);
            r.labelled_by(l.id).on_hover_text(&doc);
            changed
        }
    };
    ui.end_row();
    changed
}

/// The widget for one value; its response (for the label and hover text) and
/// whether the value changed.
fn value_ui(
    ui: &mut Ui,
    path: &'static str,
    kind: FieldKind,
    value: FieldValueMut<'_>,
    text: &mut String,
    error: &mut Option<String>,
) -> (Response, bool) {
    let changed = |r: Response| {
        let c = r.changed();
        (r, c)
    };
    match (kind, value) {
        (FieldKind::Count { min, max, widget }, FieldValueMut::Count(v)) => changed(match widget {
            CountWidget::Slider => ui.add(Slider::new(v, min..=max)),
            CountWidget::Drag => ui.add(DragValue::new(v).range(min..=max).speed(1.0)),
        }),
        (FieldKind::Number { range, widget }, FieldValueMut::Number(v)) => {
            let r = range.min..=range.max;
            changed(match widget {
                NumberWidget::Slider => ui.add(Slider::new(v, r)),
                NumberWidget::Log => ui.add(Slider::new(v, r).logarithmic(true)),
                NumberWidget::Drag(speed) => ui.add(DragValue::new(v).range(r).speed(speed)),
            })
        }
        (FieldKind::Choice { names }, FieldValueMut::Choice(c)) => {
            let before = c.index();
            let r = egui::ComboBox::from_id_salt(path)
                .selected_text(names.get(before).copied().unwrap_or("?"))
                .show_ui(ui, |ui| {
                    for (i, name) in names.iter().enumerate() {
                        if ui.selectable_label(c.index() == i, *name).clicked() {
                            c.set_index(i);
                        }
                    }
                })
                .response;
            (r, c.index() != before)
        }
        (FieldKind::Color, FieldValueMut::Text(v)) => color_ui(ui, v, text),
        (FieldKind::Numbers { .. }, FieldValueMut::Numbers(v)) => {
            let r = ui.text_edit_singleline(text);
            if !r.changed() {
                return (r, false);
            }
            match parse_numbers(text) {
                Some(parsed) => {
                    *v = parsed;
                    (r, true)
                }
                None => {
                    *error = Some(format!("invalid parameter {path}: numbers separated by commas"));
                    (r, false)
                }
            }
        }
        (FieldKind::Strings { .. }, FieldValueMut::Strings(v)) => strings_ui(ui, v),
        (FieldKind::Prior, FieldValueMut::Prior(v)) => prior_ui(ui, path, v, text),
        (FieldKind::Font, FieldValueMut::Text(v)) => font_ui(ui, path, v, text),
        (FieldKind::Device, FieldValueMut::Device(v)) => device_ui(ui, path, v),
        // Unreachable: the engine's tests check every entry fits its value.
        (_, _) => (ui.label("?"), false),
    }
}

/// The font: a list of the built-in fonts, and a text field for a font
/// file's path or an installed family (applied as typed; a font that cannot
/// be used says so under the canvas, naming it).
fn font_ui(ui: &mut Ui, path: &str, v: &mut String, text: &mut String) -> (Response, bool) {
    let mut changed = false;
    let r = ui.vertical(|ui| {
        let combo = egui::ComboBox::from_id_salt(path)
            .selected_text(v.as_str())
            .width(180.0)
            .show_ui(ui, |ui| {
                let mut pick = |ui: &mut Ui, name: &str| {
                    if ui.selectable_label(v.as_str() == name, name).clicked() && v.as_str() != name {
                        *v = name.to_owned();
                        *text = name.to_owned();
                        changed = true;
                    }
                };
                for name in std::iter::once(telligram::HERSHEY).chain(telligram::SHIPPED_FONTS) {
                    pick(ui, name);
                }
                let installed = telligram::installed_font_families();
                if !installed.is_empty() {
                    ui.separator();
                    ui.weak("Installed");
                    for name in installed {
                        pick(ui, name);
                    }
                }
            })
            .response;
        let edit = ui
            .add(egui::TextEdit::singleline(text).hint_text("font file path or installed family"))
            .on_hover_text(
                "A .ttf/.otf/.ttc file, or the family name of an installed font; Enter applies it",
            );
        if edit.lost_focus() && text.trim() != v.as_str() {
            *v = text.trim().to_owned();
            changed = true;
        }
        combo.union(edit)
    });
    (r.inner, changed)
}

/// `#rrggbb` as text beside a colour picker.
fn color_ui(ui: &mut Ui, v: &mut String, text: &mut String) -> (Response, bool) {
    let mut changed = false;
    let r = ui.horizontal(|ui| {
        let edit = ui.text_edit_singleline(text);
        if edit.changed() {
            *v = text.trim().to_owned();
            changed = true;
        }
        if let Some(mut rgb) = telligram::parse_color(v) {
            let pick = ui.color_edit_button_srgb(&mut rgb);
            if pick.changed() {
                *v = format!("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
                *text = v.clone();
                changed = true;
            }
            edit.union(pick)
        } else {
            edit
        }
    });
    (r.inner, changed)
}

/// The prior selector: the embedded silhouette prior, or a TorchScript model
/// folder typed into a field (applied when the field loses focus or on Enter,
/// so a half-typed path never reaches the worker).
fn prior_ui(ui: &mut Ui, path: &'static str, v: &mut PriorChoice, text: &mut String) -> (Response, bool) {
    const NEURAL: &str = "TorchScript model";
    let neural = !v.is_embedded();
    if let Some(dir) = text.strip_prefix("torchscript:") {
        *text = dir.to_owned();
    } else if text == "embedded" {
        text.clear();
    }
    let mut changed = false;
    // "TorchScript model" picked but no folder given yet: remembered by the UI.
    let pending = egui::Id::unique(path).with("neural-pending");
    let mut pick_neural = neural || ui.data(|d| d.get_temp::<bool>(pending).unwrap_or(false));
    let r = ui.vertical(|ui| {
        let combo = egui::ComboBox::from_id_salt(path)
            .selected_text(if pick_neural {
                NEURAL
            } else {
                "Embedded silhouettes"
            })
            .show_ui(ui, |ui| {
                if ui.selectable_label(!neural, "Embedded silhouettes").clicked() {
                    if neural {
                        *v = PriorChoice::Embedded;
                        changed = true;
                    }
                    pick_neural = false;
                }
                if ui.selectable_label(neural, NEURAL).clicked() {
                    pick_neural = true;
                }
            })
            .response;
        ui.data_mut(|d| d.insert_temp(pending, pick_neural && !neural));
        if !pick_neural {
            return combo;
        }
        let field = ui.add(
            egui::TextEdit::singleline(text)
                .hint_text("folder from scripts/export_prior.py")
                .desired_width(180.0),
        );
        let typed = text.trim();
        // Enter also ends a single-line edit.
        if field.lost_focus() && !typed.is_empty() {
            let want = PriorChoice::TorchScript(typed.into());
            if *v != want {
                *v = want;
                changed = true;
            }
        }
        combo.union(field)
    });
    (r.inner, changed)
}

/// The device: the CPU and each CUDA device this machine has (a saved value
/// naming another machine's GPU stays listed, so the choice is visible).
fn device_ui(ui: &mut Ui, path: &'static str, v: &mut DeviceChoice) -> (Response, bool) {
    let mut names: Vec<DeviceChoice> = std::iter::once(DeviceChoice::Cpu)
        .chain((0..telligram::cuda_devices()).map(DeviceChoice::Cuda))
        .collect();
    if !names.contains(v) {
        names.push(*v);
    }
    let before = *v;
    let r = egui::ComboBox::from_id_salt(path)
        .selected_text(v.to_string())
        .show_ui(ui, |ui| {
            for n in &names {
                if ui.selectable_label(v == n, n.to_string()).clicked() {
                    *v = *n;
                }
            }
            if telligram::cuda_devices() == 0 {
                ui.weak("no CUDA GPU here");
            }
        })
        .response;
    (r, *v != before)
}

/// A list of ids shown read-only (the Targets panel edits `prior.exclude`):
/// how many, and a button that empties it.
fn strings_ui(ui: &mut Ui, v: &mut Vec<String>) -> (Response, bool) {
    let mut changed = false;
    let r = ui.horizontal(|ui| {
        let count = ui.label(format!("{} switched off", v.len()));
        if !v.is_empty()
            && ui
                .add(Button::new("Use all"))
                .on_hover_text("Switch every library silhouette back on")
                .clicked()
        {
            v.clear();
            changed = true;
        }
        count
    });
    (r.inner, changed)
}

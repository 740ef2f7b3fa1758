//! The designer's controls at the top of the right panel: *Figure ↔
//! Legibility*, *Fill*, *Weight*, *Variation* with *New variation*, and the
//! *Auto* switch. They edit a [`telligram::Controls`]; what each one means in
//! `Params` is the engine's ([`telligram::Control::apply`]), so the app, the
//! CLI's `--figure`/`--fill`/`--weight`/`--variation` and the project file
//! agree. Every engine setting stays below, under *Advanced*. Presets are
//! named sets of the three sliders: the shipped ones ([`telligram::PRESETS`])
//! first, then the user's, saved with the app's data.

use egui::{DragValue, Slider, Ui};
use serde::{Deserialize, Serialize};
use telligram::{Control, Controls};

/// A named set of controls (the app's data keeps the list). Picking one sets
/// Figure, Fill and Weight; the variation stays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Preset {
    pub name: String,
    pub controls: Controls,
}

impl Preset {
    /// A preset Telligram ships, as the list shows it.
    pub fn shipped(p: &telligram::ShippedPreset) -> Self {
        Preset {
            name: p.name.to_owned(),
            controls: p.applied_to(&Controls::default()),
        }
    }

    /// `to` with this preset's Figure, Fill and Weight.
    pub fn applied_to(&self, to: &Controls) -> Controls {
        Controls {
            variation: to.variation,
            ..self.controls
        }
    }
}

/// What the designer did this frame, for the app to apply after drawing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DesignerAction {
    /// A control moved to the value now in the controls.
    Moved(Control),
    /// The variation (the run's seed) changed to the one now in the controls.
    Variation,
    /// Auto was switched on or off.
    Auto(bool),
    /// Save the controls as a preset under the name typed.
    SavePreset,
    /// Use the preset at this index of the list.
    PickPreset(usize),
}

/// The slider's label (also its accessible name).
pub fn label(c: Control) -> &'static str {
    match c {
        Control::Figure => "Figure – Legibility",
        Control::Fill => "Fill",
        Control::Weight => "Weight",
    }
}

/// The panel: the three sliders, the variation row, the presets, Auto.
/// `name` is the preset name being typed.
pub fn designer_ui(
    ui: &mut Ui,
    controls: &mut Controls,
    auto: &mut bool,
    presets: &[Preset],
    name: &mut String,
) -> Vec<DesignerAction> {
    let mut out = Vec::new();
    egui::Grid::new("designer")
        .num_columns(2)
        .spacing([8.0, 6.0])
        .show(ui, |ui| {
            for c in Control::ALL {
                let l = ui.strong(label(c)).on_hover_text(c.doc());
                let mut v = c.get(controls);
                // Figure reads left to right as its name does: the figure (1) on the left.
                let range = if c == Control::Figure {
                    1.0..=0.0
                } else {
                    0.0..=1.0
                };
                let r = ui
                    .add(Slider::new(&mut v, range).show_value(false))
                    .labelled_by(l.id)
                    .on_hover_text(c.doc());
                if r.changed() && v != c.get(controls) {
                    c.set(controls, v);
                    out.push(DesignerAction::Moved(c));
                }
                ui.end_row();
            }
            let l = ui.strong("Variation");
            ui.horizontal(|ui| {
                let r = ui
                    .add(DragValue::new(&mut controls.variation).speed(1.0))
                    .labelled_by(l.id)
                    .on_hover_text("Which variation: the run's seed (its noise and starts)");
                if r.changed() {
                    out.push(DesignerAction::Variation);
                }
                if ui
                    .button("New variation")
                    .on_hover_text("The same word and figure from the next seed")
                    .clicked()
                {
                    controls.variation = controls.variation.wrapping_add(1);
                    out.push(DesignerAction::Variation);
                }
            });
            ui.end_row();
            presets_row(ui, presets, name, &mut out);
        });
    if ui
        .checkbox(auto, "Auto")
        .on_hover_text(
            "After an edit (text, prompt, layout, a control) and a short pause, run Stage 1 again \
             from the layout and realise the calligram when it ends; Start and Realize stay for \
             running by hand",
        )
        .changed()
    {
        out.push(DesignerAction::Auto(*auto));
    }
    out
}

/// The preset list (picking one applies it) and a name field with Save preset.
fn presets_row(ui: &mut Ui, presets: &[Preset], name: &mut String, out: &mut Vec<DesignerAction>) {
    let l = ui.strong("Preset");
    ui.vertical(|ui| {
        egui::ComboBox::from_id_salt("preset")
            .selected_text(if presets.is_empty() {
                "none saved"
            } else {
                "choose…"
            })
            .show_ui(ui, |ui| {
                for (i, p) in presets.iter().enumerate() {
                    if ui.selectable_label(false, &p.name).clicked() {
                        out.push(DesignerAction::PickPreset(i));
                    }
                }
            })
            .response
            .labelled_by(l.id)
            .on_hover_text("Set Figure, Fill and Weight from a saved preset");
        ui.horizontal(|ui| {
            let field = ui
                .add(
                    egui::TextEdit::singleline(name)
                        .hint_text("preset name")
                        .desired_width(110.0),
                )
                .on_hover_text("The name to save the current controls under");
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            let save = ui
                .add_enabled(!name.trim().is_empty(), egui::Button::new("Save preset"))
                .on_hover_text(
                    "Save Figure, Fill and Weight under this name (one with the same name is replaced)",
                );
            if (save.clicked() || enter) && !name.trim().is_empty() {
                out.push(DesignerAction::SavePreset);
            }
        });
    });
    ui.end_row();
}

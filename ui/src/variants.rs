//! The variants grid: N variations of the document run side by side — the
//! VSD particles of one Stage 1 run (`stage1.particles`), each its own layout
//! from its own noise — each cell showing its live final calligram (the
//! `stage2-preview` thread realises every particle) over its skeleton, or
//! the skeleton alone until a preview arrives. Clicking a cell (or its *Use*
//! button) makes that variant the document: particle 0, the one Stage 1
//! continues, Realize realises and the project saves. *Export all* writes
//! every variant (SVG, PNG, its own project) and a contact sheet.

use egui::{DragValue, Sense, TextureId, Ui, Vec2};

use crate::canvas::{paint_scene, CanvasTextures, Layers};
use crate::scene::Scene;
use crate::state::View;

/// What a cell shows once its calligram has arrived: that alone.
const CALLIGRAM_ONLY: View = View {
    occupancy: false,
    x0: false,
    skeleton: false,
    letters: false,
    calligram: true,
    guide: false,
};

/// Side of one variant's cell, points.
const THUMB: f32 = 132.0;
/// The variants a run gets when the user has not chosen.
pub const DEFAULT_VARIANTS: usize = 4;
/// The most variants the grid runs (each costs a Stage 1 particle).
pub const MAX_VARIANTS: usize = 8;

/// What the grid shows.
pub struct VariantsInfo<'a> {
    /// One scene per particle (the live run's, or a saved state's).
    pub scenes: &'a [Scene],
    /// The live run's layers (occupancy, x0), when the scenes are live.
    pub textures: Option<&'a CanvasTextures>,
    /// Each particle's live calligram preview, where one has arrived.
    pub calligrams: Vec<Option<TextureId>>,
    pub view: &'a View,
    /// The number of variants to run (the user's choice).
    pub count: usize,
    /// `Some((done, total))` while Export all writes.
    pub exporting: Option<(usize, usize)>,
    /// Whether a run is in progress (the particle count cannot change under it).
    pub running: bool,
}

/// What the user asked of the grid this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VariantsAction {
    /// Make variant `j` the document.
    Pick(usize),
    /// The number of variants to run changed.
    Count(usize),
    /// Run Stage 1 again from the layout with this many variants.
    Run(usize),
    /// Back to one run (no variants).
    Single,
    /// Export every variant and a contact sheet.
    ExportAll,
}

/// The grid; returns what the user did.
pub fn variants_ui(ui: &mut Ui, info: &VariantsInfo<'_>) -> Vec<VariantsAction> {
    let mut out = Vec::new();
    let n = info.scenes.len();
    ui.horizontal_wrapped(|ui| {
        let mut count = info.count;
        let label = ui.label("Variants");
        if ui
            .add(DragValue::new(&mut count).range(2..=MAX_VARIANTS))
            .labelled_by(label.id)
            .on_hover_text("How many variations run side by side (Stage 1 particles)")
            .changed()
        {
            out.push(VariantsAction::Count(count));
        }
        if ui
            .button(format!("Run {count} variants"))
            .on_hover_text("Run Stage 1 again from the layout with this many variations")
            .clicked()
        {
            out.push(VariantsAction::Run(count));
        }
        if n > 1 && ui.button("Single run").on_hover_text("Back to one run").clicked() {
            out.push(VariantsAction::Single);
        }
        let export = match info.exporting {
            Some((done, total)) => format!("Exporting {done} of {total}…"),
            None => "Export all…".to_owned(),
        };
        if ui
            .add_enabled(n > 1 && info.exporting.is_none(), egui::Button::new(export))
            .on_hover_text(
                "Write every variant (SVG, PNG and its project) into a folder, with a contact sheet",
            )
            .clicked()
        {
            out.push(VariantsAction::ExportAll);
        }
    });
    if n < 2 {
        ui.weak(if info.running {
            "One run: Run variants starts again with several side by side."
        } else {
            "Run variants to see several variations side by side and pick one."
        });
        return out;
    }
    egui::ScrollArea::horizontal().show(ui, |ui| {
        ui.horizontal(|ui| {
            for (j, scene) in info.scenes.iter().enumerate() {
                ui.vertical(|ui| {
                    let (rect, resp) = ui.allocate_exact_size(Vec2::splat(THUMB), Sense::click());
                    let calligram = info.calligrams.get(j).copied().flatten();
                    if calligram.is_some() {
                        // The variant's calligram alone: its letters and skeleton
                        // under it would only blur a cell this small.
                        let layers = Layers {
                            calligram,
                            ..Layers::default()
                        };
                        paint_scene(ui.painter(), rect, scene, layers, &CALLIGRAM_ONLY, None);
                    } else {
                        let layers = match info.textures {
                            Some(t) => t.layers(j, info.view),
                            None => Layers::default(),
                        };
                        paint_scene(ui.painter(), rect, scene, layers, info.view, None);
                    }
                    let colour = if j == 0 {
                        egui::Color32::from_rgb(255, 196, 0)
                    } else if resp.hovered() {
                        egui::Color32::from_gray(150)
                    } else {
                        egui::Color32::from_gray(210)
                    };
                    ui.painter().rect_stroke(
                        rect,
                        0.0,
                        egui::Stroke::new(if j == 0 { 2.0 } else { 1.0 }, colour),
                        egui::StrokeKind::Outside,
                    );
                    if resp.clicked() && j != 0 {
                        out.push(VariantsAction::Pick(j));
                    }
                    let label = if j == 0 {
                        "Variant 1: the document".to_owned()
                    } else {
                        format!("Use variant {}", j + 1)
                    };
                    if ui.add_enabled(j != 0, egui::Button::new(label)).clicked() {
                        out.push(VariantsAction::Pick(j));
                    }
                });
            }
        });
    });
    out
}

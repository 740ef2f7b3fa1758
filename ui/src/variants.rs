//! The variants strip: every particle as a small canvas, side by side; the
//! picked one becomes particle 0 and is what the main canvas follows.

use egui::{Sense, Ui, Vec2};

use crate::canvas::{paint_scene, CanvasTextures};
use crate::scene::Scene;
use crate::state::View;

/// Side of one variant's canvas, points.
const THUMB: f32 = 120.0;

/// The strip; returns the particle the user picked, if any.
pub fn variants_ui(ui: &mut Ui, scenes: &[Scene], textures: &CanvasTextures, view: &View) -> Option<usize> {
    if scenes.len() < 2 {
        ui.weak("Set particles above 1 to see variants side by side.");
        return None;
    }
    let mut picked = None;
    egui::ScrollArea::horizontal().show(ui, |ui| {
        ui.horizontal(|ui| {
            for (j, scene) in scenes.iter().enumerate() {
                ui.vertical(|ui| {
                    let (rect, _) = ui.allocate_exact_size(Vec2::splat(THUMB), Sense::hover());
                    paint_scene(ui.painter(), rect, scene, textures.layers(j, view), view, None);
                    if j == 0 {
                        ui.painter().rect_stroke(
                            rect,
                            0.0,
                            egui::Stroke::new(2.0, egui::Color32::from_rgb(255, 196, 0)),
                            egui::StrokeKind::Outside,
                        );
                    }
                    let label = if j == 0 {
                        "Current".to_owned()
                    } else {
                        format!("Pick variant {}", j + 1)
                    };
                    let button = ui.add_enabled(j != 0, egui::Button::new(label));
                    if button.clicked() {
                        picked = Some(j);
                    }
                });
            }
        });
    });
    picked
}

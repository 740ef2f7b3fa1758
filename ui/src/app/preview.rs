//! What the canvas shows: the editor's layout preview, a saved state, or the
//! live run, and the letter list the editor panel mirrors.

use egui::Ui;
use telligram::SkeletonFont;

use super::TelligramApp;
use crate::canvas::{self, CanvasEvent, CanvasInput, Layers};
use crate::scene::Scene;
use crate::worker::RunStatus;

/// The editor's preview of the layout, rebuilt when its inputs change.
pub(super) struct Preview {
    pub(super) text: String,
    pub(super) params: telligram::LayoutParams,
    pub(super) overrides: Vec<Option<telligram::Pose>>,
    pub(super) pins: Vec<bool>,
    pub(super) scene: Result<Scene, String>,
}

/// The skeleton font for the current font choice and joint spacing, loaded
/// once per pair (the engine caches outline fonts' skeletons too).
#[derive(Default)]
pub(super) struct FontCache(Option<(String, f64, Result<SkeletonFont, String>)>);

impl FontCache {
    pub(super) fn get(&mut self, font: &str, spacing: f64) -> Result<&SkeletonFont, String> {
        if !matches!(&self.0, Some((n, s, _)) if n == font && *s == spacing) {
            let f = SkeletonFont::load(font, spacing).map_err(|e| e.to_string());
            self.0 = Some((font.to_owned(), spacing, f));
        }
        match &self.0 {
            Some((_, _, Ok(f))) => Ok(f),
            Some((_, _, Err(e))) => Err(e.clone()),
            None => Err("no font".into()),
        }
    }
}

impl TelligramApp {
    // ---- canvas ----

    /// The figure guide's texture when the guide is on and the prompt has
    /// targets (and notes whether one is shown).
    pub(super) fn guide_texture(&mut self, ctx: &egui::Context) -> Option<egui::TextureId> {
        let guide = if self.data.view.guide {
            self.targets
                .guide(ctx, &self.doc.run.silhouette.typed(), &self.doc.run.params.prior)
        } else {
            None
        };
        self.guide_shown = guide.is_some();
        guide
    }

    pub(super) fn canvas_panel(&mut self, ui: &mut Ui) -> Vec<CanvasEvent> {
        self.refresh_preview();
        let editable = !self.live.is_active() && self.live.latest.is_none() && self.doc.state.is_none();
        let empty = Scene::default();
        let guide = self.guide_texture(ui.ctx());
        let (scene, mut layers, overlay): (&Scene, Layers, Option<String>) =
            if let Some(s) = self.live.scenes.first() {
                let mut layers = self.live.textures.layers(0, &self.data.view);
                layers.calligram = self
                    .live_calligram
                    .texture_id()
                    .filter(|_| self.data.view.calligram);
                (s, layers, None)
            } else if let Some(done) = self.doc.state.as_ref().map(|s| s.iteration) {
                self.refresh_saved_scene();
                let s = self.saved_scene.as_ref().map_or(&empty, |(_, s)| s);
                let note = if done >= self.doc.run.params.stage1.steps {
                    "Saved Stage 1 state, finished: Realize draws it, Reset returns to the layout"
                } else {
                    "Saved Stage 1 state: Start continues it, Reset returns to the layout"
                };
                (s, Layers::default(), Some(note.to_owned()))
            } else {
                match self.preview.as_ref().map(|p| &p.scene) {
                    Some(Ok(s)) if !s.letters.is_empty() => (s, Layers::default(), None),
                    Some(Err(e)) if !self.doc.run.text.trim().is_empty() => {
                        (&empty, Layers::default(), Some(e.clone()))
                    }
                    _ => (&empty, Layers::default(), Some("Type a text to begin".to_owned())),
                }
            };
        layers.guide = guide;
        if self.live.status == Some(RunStatus::Preparing) && self.live.latest.is_none() {
            ui.weak("Preparing the prior...");
        }
        let input = CanvasInput {
            scene,
            layers,
            view: &self.data.view,
            selected: self.selected.filter(|i| *i < scene.letters.len()),
            editable,
            stroke_radius_font: self.doc.run.params.layout.stroke_radius,
            overlay: overlay.as_deref(),
        };
        canvas::canvas_ui(ui, &mut self.canvas, &input)
    }

    pub(super) fn refresh_preview(&mut self) {
        let fresh = self.preview.as_ref().is_some_and(|p| {
            p.text == self.doc.run.text
                && p.params == self.doc.run.params.layout
                && p.overrides == self.doc.run.overrides
                && p.pins == self.doc.run.pins
        });
        if fresh {
            return;
        }
        let params = self.doc.run.params.layout.clone();
        let (text, overrides, pins) = (
            self.doc.run.text.clone(),
            self.doc.run.overrides.clone(),
            self.doc.run.pins.clone(),
        );
        let scene = self.fonts.get(&params.font, params.joint_spacing).and_then(|f| {
            telligram::layout(&text, f, &params, params.max_letters, &overrides)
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

    pub(super) fn refresh_saved_scene(&mut self) {
        let Some(state) = self.doc.state.clone() else {
            self.saved_scene = None;
            return;
        };
        if self.saved_scene.as_ref().is_some_and(|(s, _)| *s == state) {
            return;
        }
        let layout = &self.doc.run.params.layout;
        let radius = layout.stroke_radius;
        let scene = self
            .fonts
            .get(&layout.font, layout.joint_spacing)
            .map(|f| Scene::from_state(&state, 0, f, radius))
            .unwrap_or_default();
        self.saved_scene = Some((state, scene));
    }

    pub(super) fn layout_error(&self) -> Option<String> {
        if self.doc.run.text.trim().is_empty() {
            return None;
        }
        match self.preview.as_ref().map(|p| &p.scene) {
            Some(Err(e)) => Some(e.clone()),
            _ => None,
        }
    }

    /// The letters, pins and live readability the editor lists: from the run if there is one.
    pub(super) fn letter_list(&self) -> Vec<(char, bool, Option<f32>)> {
        let scene = self
            .live
            .scenes
            .first()
            .or(match self.preview.as_ref().map(|p| &p.scene) {
                Some(Ok(s)) => Some(s),
                _ => None,
            });
        match scene {
            Some(s) => s
                .letters
                .iter()
                .map(|l| (l.ch, l.pinned, l.readability))
                .collect(),
            None => Vec::new(),
        }
    }
}

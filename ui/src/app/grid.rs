//! The variants grid's actions: how many variants to run, running them,
//! making one the document, and Export all.

use super::{FilePurpose, TelligramApp};
use crate::export_all::ExportAllJob;
use crate::file_dialog::DialogKind;
use crate::scene::Scene;
use crate::toolbar::Banner;
use crate::variants::{VariantsAction, DEFAULT_VARIANTS, MAX_VARIANTS};
use crate::worker::Command;

impl TelligramApp {
    /// How many variants *Run variants* starts.
    pub fn variants_count(&self) -> usize {
        self.data
            .variants
            .unwrap_or(DEFAULT_VARIANTS)
            .clamp(2, MAX_VARIANTS)
    }

    /// The preset list: the shipped presets, then the user's.
    pub fn preset_list(&self) -> Vec<crate::designer::Preset> {
        telligram::PRESETS
            .iter()
            .map(crate::designer::Preset::shipped)
            .chain(self.data.presets.iter().cloned())
            .collect()
    }

    /// Whether Export all is writing.
    pub fn is_exporting_variants(&self) -> bool {
        self.exporting.is_some()
    }

    /// Builds the scenes of a saved state's particles, when it has several
    /// (a project opened with its variants), once per state: an outline
    /// font's letters are bent on the way, too costly to redo every frame.
    pub(super) fn refresh_saved_variant_scenes(&mut self) {
        let Some(state) = self.doc.state.as_ref().filter(|s| s.particles.len() > 1) else {
            self.saved_variants = None;
            return;
        };
        if self.saved_variants.as_ref().is_some_and(|(s, _)| s == state) {
            return;
        }
        let layout = &self.doc.run.params.layout;
        let radius = layout.stroke_radius;
        let scenes = match self.fonts.get(&layout.font, layout.joint_spacing) {
            Ok(f) => (0..state.particles.len())
                .map(|j| Scene::from_state(state, j, f, radius))
                .collect(),
            Err(_) => Vec::new(),
        };
        self.saved_variants = Some((state.clone(), scenes));
    }

    pub(super) fn apply_variants(&mut self, ctx: &egui::Context, a: VariantsAction) {
        match a {
            VariantsAction::Count(n) => {
                self.data.variants = Some(n.clamp(2, MAX_VARIANTS));
                self.save_app_data();
            }
            VariantsAction::Run(n) => self.run_variants(ctx, n),
            VariantsAction::Single => self.run_variants(ctx, 1),
            VariantsAction::Pick(j) => self.pick_variant(ctx, j),
            VariantsAction::ExportAll => self.ask_export_variants(),
        }
    }

    /// Runs Stage 1 again from the layout with `n` particles (hand-set poses
    /// and pins kept); with Auto on, the calligram is realised at the end.
    pub fn run_variants(&mut self, ctx: &egui::Context, n: usize) {
        let n = n.clamp(1, MAX_VARIANTS);
        self.controls.edit.stage1.particles = n;
        self.doc.run.params.stage1.particles = n;
        let edit = self.controls.edit.clone();
        self.controls.reset_to(&edit);
        self.clear_result();
        self.live_calligram.clear();
        if n > 1 && !self.data.view.calligram {
            // Each cell shows its variant's calligram as it forms.
            self.data.view.calligram = true;
            self.save_app_data();
        }
        self.auto_state.realize_when_done = self.auto();
        self.start(ctx);
    }

    /// Makes variant `j` the document: particle 0, the one Stage 1 continues
    /// and Stage 2 realises. A live run swaps at its next iteration; a
    /// finished or saved state swaps here, and its calligram is made again.
    pub fn pick_variant(&mut self, ctx: &egui::Context, j: usize) {
        if j == 0 {
            return;
        }
        if self.live.is_active() {
            self.live.send(Command::PickParticle(j));
            self.live_calligram.clear();
            return;
        }
        let Some(state) = self.doc.state.as_mut().filter(|s| j < s.particles.len()) else {
            return;
        };
        state.particles.swap(0, j);
        self.live.swap_particles(ctx, j);
        self.live_calligram.clear();
        self.saved_scene = None;
        self.saved_variants = None;
        self.autosave_now = true;
        if self.realized.take().is_some() || self.auto() {
            self.show_calligram = false;
            self.realize(ctx);
        }
    }

    fn ask_export_variants(&mut self) {
        let n = self.current_state().map_or(0, |s| s.particles.len());
        if n < 2 {
            self.banner = Some(Banner::error(
                "Run variants first: there is one variant to export",
            ));
            return;
        }
        let name = format!("{}-variants", self.text_stem());
        self.ask_file(
            FilePurpose::ExportVariants,
            DialogKind::Save,
            "Export all variants into a folder",
            &name,
            &[],
        );
    }

    /// The newest state: the live run's, else the document's.
    pub(super) fn current_state(&self) -> Option<&telligram::State> {
        self.live
            .latest
            .as_ref()
            .map(|p| &p.state)
            .or(self.doc.state.as_ref())
    }

    /// Starts Export all into the folder chosen.
    pub(super) fn export_variants(&mut self, dir: std::path::PathBuf) {
        if self.exporting.is_some() {
            return;
        }
        if dir.is_file() {
            self.banner = Some(Banner::error(format!(
                "{} is a file: Export all writes a folder",
                dir.display()
            )));
            return;
        }
        let Some(state) = self.current_state().cloned() else {
            self.banner = Some(Banner::error("run Stage 1 first: there is nothing to export yet"));
            return;
        };
        // No wake-up from the thread: `poll_export_all` looks every 100 ms.
        match ExportAllJob::spawn(self.doc.run.clone(), state, dir, || {}) {
            Ok(job) => {
                self.banner = Some(Banner::info(format!(
                    "Exporting {} variants into {}…",
                    job.progress.1,
                    job.dir.display()
                )));
                self.exporting = Some(job);
            }
            Err(e) => self.banner = Some(Banner::error(format!("cannot start Export all: {e}"))),
        }
    }

    /// Takes Export all's result when it is there. Never blocks.
    pub(super) fn poll_export_all(&mut self, ctx: &egui::Context) {
        let Some(job) = &mut self.exporting else { return };
        let Some(result) = job.poll() else {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
            return;
        };
        let dir = job.dir.clone();
        self.exporting = None;
        self.banner = Some(match result {
            Ok(folders) => Banner::info(format!(
                "Exported {} variants into {} (SVG, PNG and project each; {})",
                folders.len(),
                dir.display(),
                telligram::CONTACT_SHEET
            )),
            Err(e) => Banner::error(format!("Export all failed: {e}")),
        });
    }
}

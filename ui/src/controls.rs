//! The parameter panel (right): every [`Params`] field, grouped by section in
//! collapsing headers, with the engine's valid ranges. The panel edits a copy;
//! the app validates it and sends the whole `Params` to the worker.

use std::ops::RangeInclusive;

use egui::{CollapsingHeader, DragValue, Grid, Slider, Ui};
use telligram::params::{Params, RendererKind, UpdateRule, MAX_OUTPUT_SIZE, MAX_RESOLUTION};

/// The panel's state: the params being edited and text buffers for non-numeric fields.
pub struct ControlsState {
    /// What the widgets show (may be invalid while the user edits).
    pub edit: Params,
    radius_factors: String,
    color: String,
    /// The engine's validation message for `edit`, if it is refused.
    pub error: Option<String>,
}

impl ControlsState {
    pub fn new(p: &Params) -> Self {
        ControlsState {
            edit: p.clone(),
            radius_factors: format_factors(&p.stage2.radius_factors),
            color: p.export.color.clone(),
            error: None,
        }
    }

    /// Shows `p` (after an open, a rejection, or an undo).
    pub fn reset_to(&mut self, p: &Params) {
        *self = ControlsState::new(p);
    }
}

fn format_factors(v: &[f64]) -> String {
    v.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
}

/// How a number is edited.
#[derive(Clone, Copy)]
enum Widget {
    Slider,
    Log,
    /// A drag value with this speed per point.
    Drag(f64),
}

struct Rows<'a> {
    changed: bool,
    ui: &'a mut Ui,
}

impl Rows<'_> {
    fn f64(&mut self, name: &str, doc: &str, v: &mut f64, range: RangeInclusive<f64>, w: Widget) {
        let label = self.ui.label(name).on_hover_text(doc);
        let r = match w {
            Widget::Slider => self.ui.add(Slider::new(v, range)),
            Widget::Log => self.ui.add(Slider::new(v, range).logarithmic(true)),
            Widget::Drag(speed) => self.ui.add(DragValue::new(v).range(range).speed(speed)),
        };
        self.changed |= r.labelled_by(label.id).on_hover_text(doc).changed();
        self.ui.end_row();
    }

    fn usize(&mut self, name: &str, doc: &str, v: &mut usize, range: RangeInclusive<usize>, drag: bool) {
        let label = self.ui.label(name).on_hover_text(doc);
        let r = if drag {
            self.ui.add(DragValue::new(v).range(range).speed(1.0))
        } else {
            self.ui.add(Slider::new(v, range))
        };
        self.changed |= r.labelled_by(label.id).on_hover_text(doc).changed();
        self.ui.end_row();
    }

    fn bool(&mut self, name: &str, doc: &str, v: &mut bool) {
        self.ui.label("");
        self.changed |= self.ui.checkbox(v, name).on_hover_text(doc).changed();
        self.ui.end_row();
    }
}

fn section(ui: &mut Ui, title: &str, open: bool, body: impl FnOnce(&mut Rows<'_>)) -> bool {
    let mut changed = false;
    CollapsingHeader::new(title).default_open(open).show(ui, |ui| {
        Grid::new(title)
            .num_columns(2)
            .spacing([8.0, 4.0])
            .show(ui, |ui| {
                let mut rows = Rows { changed: false, ui };
                body(&mut rows);
                changed = rows.changed;
            });
    });
    changed
}

/// The whole panel; true when `st.edit` changed this frame.
pub fn params_ui(ui: &mut Ui, st: &mut ControlsState, running: bool) -> bool {
    let mut changed = false;
    if let Some(e) = &st.error {
        ui.colored_label(egui::Color32::from_rgb(200, 60, 50), e);
    }
    let p = &mut st.edit;
    changed |= run_section(ui, p);
    changed |= section(ui, "Layout", false, |r| {
        let l = &mut p.layout;
        r.f64(
            "letter_spacing",
            "Extra space between letters, font units (a capital is 21 units tall).",
            &mut l.letter_spacing,
            0.0..=20.0,
            Widget::Drag(0.05),
        );
        r.f64(
            "line_spacing",
            "Baseline-to-baseline distance as a multiple of the font's 32-unit pitch.",
            &mut l.line_spacing,
            0.5..=4.0,
            Widget::Slider,
        );
        r.f64(
            "margin",
            "Empty border kept around the initial layout, fraction of the canvas side.",
            &mut l.margin,
            0.0..=0.4,
            Widget::Slider,
        );
        r.f64(
            "stroke_radius",
            "Stroke radius of the skeleton letters, font units (fixed during Stage 1).",
            &mut l.stroke_radius,
            0.2..=8.0,
            Widget::Slider,
        );
        r.f64(
            "joint_spacing",
            "Largest distance between neighbouring skeleton joints, font units (applies at the next start).",
            &mut l.joint_spacing,
            0.5..=20.0,
            Widget::Slider,
        );
        r.usize(
            "max_letters",
            "Most letters a text may have.",
            &mut l.max_letters,
            1..=200,
            true,
        );
    });
    changed |= section(ui, "Stage 1", true, |r| stage1_rows(r, p, running));
    changed |= section(ui, "Prior", false, |r| {
        let q = &mut p.prior;
        r.f64(
            "temperature",
            "Posterior temperature of the closed-form prior.",
            &mut q.temperature,
            1e-4..=10.0,
            Widget::Log,
        );
        r.usize(
            "augmentations",
            "Augmented copies per library silhouette (applies at the next start).",
            &mut q.augmentations,
            1..=256,
            true,
        );
        r.f64(
            "max_shift",
            "Largest augmentation shift, fraction of the canvas side.",
            &mut q.max_shift,
            0.0..=0.3,
            Widget::Slider,
        );
        r.f64(
            "max_scale",
            "Largest augmentation scale change (0.1 = 10%).",
            &mut q.max_scale,
            0.0..=0.5,
            Widget::Slider,
        );
        r.bool("flip", "Whether mirrored copies join the library.", &mut q.flip);
        r.usize(
            "max_silhouettes",
            "Most library silhouettes used for one prompt.",
            &mut q.max_silhouettes,
            1..=256,
            true,
        );
        r.f64(
            "prior margin",
            "Margin around a silhouette fitted to the canvas, fraction of the side.",
            &mut q.margin,
            0.0..=0.4,
            Widget::Slider,
        );
        r.f64(
            "guidance_scale",
            "Classifier-free guidance scale (neural priors only).",
            &mut q.guidance_scale,
            0.0..=50.0,
            Widget::Drag(0.1),
        );
    });
    changed |= stage2_section(ui, p, &mut st.radius_factors, &mut st.error);
    changed |= export_section(ui, p, &mut st.color);
    changed
}

fn run_section(ui: &mut Ui, p: &mut Params) -> bool {
    let mut changed = false;
    CollapsingHeader::new("Run").default_open(true).show(ui, |ui| {
        Grid::new("run")
            .num_columns(2)
            .spacing([8.0, 4.0])
            .show(ui, |ui| {
                let mut r = Rows { changed: false, ui };
                r.usize(
                    "steps",
                    "Optimisation steps.",
                    &mut p.stage1.steps,
                    1..=1_000_000,
                    true,
                );
                r.usize(
                    "particles",
                    "VSD particles (variants from different seeds); 1 is SDS.",
                    &mut p.stage1.particles,
                    1..=16,
                    false,
                );
                let label = r.ui.label("update").on_hover_text("The update rule (paper §5).");
                let before = p.stage1.update;
                egui::ComboBox::from_id_salt("update rule")
                    .selected_text(update_name(p.stage1.update))
                    .show_ui(r.ui, |ui| {
                        for u in [UpdateRule::Hierarchical, UpdateRule::Smoothed, UpdateRule::Direct] {
                            ui.selectable_value(&mut p.stage1.update, u, update_name(u));
                        }
                    })
                    .response
                    .labelled_by(label.id);
                r.changed |= p.stage1.update != before;
                r.ui.end_row();
                changed = r.changed;
            });
    });
    changed
}

pub fn update_name(u: UpdateRule) -> &'static str {
    match u {
        UpdateRule::Direct => "direct",
        UpdateRule::Smoothed => "smoothed",
        UpdateRule::Hierarchical => "hierarchical",
    }
}

fn stage1_rows(r: &mut Rows<'_>, p: &mut Params, running: bool) {
    let s = &mut p.stage1;
    let res_doc = if running {
        "Semantic resolution, pixels square (changes with a new run, not during one)."
    } else {
        "Semantic resolution, pixels square."
    };
    r.usize(
        "resolution",
        res_doc,
        &mut s.resolution,
        16..=MAX_RESOLUTION,
        true,
    );
    let label =
        r.ui.label("renderer")
            .on_hover_text("Fused: the fast CPU path (renderer, morphology and losses in Rust). Reference: libtorch ops with autograd for all of it.");
    let before = s.renderer;
    egui::ComboBox::from_id_salt("renderer")
        .selected_text(match s.renderer {
            RendererKind::Fused => "fused",
            RendererKind::Reference => "reference",
        })
        .show_ui(r.ui, |ui| {
            ui.selectable_value(&mut s.renderer, RendererKind::Fused, "fused");
            ui.selectable_value(&mut s.renderer, RendererKind::Reference, "reference");
        })
        .response
        .labelled_by(label.id);
    r.changed |= s.renderer != before;
    r.ui.end_row();
    r.f64(
        "w_sem",
        "Weight of the score-distillation term.",
        &mut s.w_sem,
        0.0..=10_000.0,
        Widget::Drag(1.0),
    );
    r.f64(
        "lambda_overlap",
        "Weight of the letter-overlap penalty.",
        &mut s.lambda_overlap,
        0.0..=1_000.0,
        Widget::Drag(0.05),
    );
    r.f64(
        "lambda_single",
        "Weight of the single-component term.",
        &mut s.lambda_single,
        0.0..=1_000.0,
        Widget::Drag(0.1),
    );
    r.f64(
        "lambda_area",
        "Weight of the area-share floor that keeps letters from shrinking to dots.",
        &mut s.lambda_area,
        0.0..=1_000.0,
        Widget::Drag(0.05),
    );
    r.f64(
        "min_area_share",
        "A letter's area below this fraction of the mean letter area is penalised.",
        &mut s.min_area_share,
        0.0..=1.0,
        Widget::Slider,
    );
    r.f64(
        "lambda_read",
        "Weight of the readability term: the scorer's −log P(letter) on each letter's upright crop, pulled back to its joints (0: off; readability is still shown).",
        &mut s.lambda_read,
        0.0..=1_000.0,
        Widget::Drag(0.1),
    );
    r.usize(
        "read_every",
        "The readability term runs every this many iterations; its last gradients are reused in between.",
        &mut s.read_every,
        1..=1000,
        false,
    );
    r.f64(
        "read_ramp",
        "Share of the run over which lambda_read rises from 0 to its value (0: full weight from the start).",
        &mut s.read_ramp,
        0.0..=1.0,
        Widget::Slider,
    );
    r.f64(
        "max_rotation",
        "Soft limit on a letter's rotation, degrees.",
        &mut s.max_rotation,
        0.0..=180.0,
        Widget::Slider,
    );
    r.f64(
        "max_aspect",
        "Soft limit on a letter's aspect ratio against its template (one-bar letters are exempt).",
        &mut s.max_aspect,
        1.0..=100.0,
        Widget::Log,
    );
    r.f64(
        "max_shear",
        "Soft limit on a letter's shear (horizontal shift per unit of height).",
        &mut s.max_shear,
        0.0..=10.0,
        Widget::Slider,
    );
    r.f64(
        "limit_stiffness",
        "Share of the excess beyond a limit taken back each iteration (0: limits off).",
        &mut s.limit_stiffness,
        0.0..=1.0,
        Widget::Slider,
    );
    r.f64(
        "step_size",
        "Step length, canvas units per iteration, after the per-letter normaliser.",
        &mut s.step_size,
        1e-6..=0.1,
        Widget::Log,
    );
    r.f64(
        "final_step_fraction",
        "The step length at the last iteration, as a fraction of step_size.",
        &mut s.final_step_fraction,
        0.0..=1.0,
        Widget::Slider,
    );
    r.f64(
        "skeleton_step",
        "Share of the step given to the skeleton part (the affine part gets 1).",
        &mut s.skeleton_step,
        0.0..=4.0,
        Widget::Slider,
    );
    r.f64(
        "lambda_aff",
        "Ridge weight of the affine projection.",
        &mut s.lambda_aff,
        0.0..=10.0,
        Widget::Drag(1e-4),
    );
    r.f64(
        "lambda_skel",
        "Laplacian smoothing of the skeleton residual (hierarchical rule).",
        &mut s.lambda_skel,
        0.0..=100.0,
        Widget::Drag(0.05),
    );
    r.f64(
        "lambda_smooth",
        "Laplacian smoothing of the smoothed joint update.",
        &mut s.lambda_smooth,
        0.0..=100.0,
        Widget::Drag(0.05),
    );
    r.f64(
        "normaliser_decay",
        "Decay of the per-letter step normaliser.",
        &mut s.normaliser_decay,
        0.0..=0.9999,
        Widget::Slider,
    );
    r.f64(
        "t_max",
        "Diffusion time at the first iteration.",
        &mut s.t_max,
        0.01..=0.999,
        Widget::Slider,
    );
    r.f64(
        "t_min",
        "Diffusion time at the last iteration (at most t_max).",
        &mut s.t_min,
        0.001..=0.999,
        Widget::Slider,
    );
    r.f64(
        "softness",
        "Edge softness of the rendered capsules, pixels.",
        &mut s.softness,
        0.05..=8.0,
        Widget::Slider,
    );
    r.usize(
        "close_radius",
        "Soft-close radius, pixels.",
        &mut s.close_radius,
        0..=64,
        false,
    );
    r.f64(
        "close_temperature",
        "Soft-close LogSumExp temperature.",
        &mut s.close_temperature,
        0.02..=10.0,
        Widget::Log,
    );
    r.usize(
        "border_band",
        "Width of the image-border band where closing is suppressed, pixels (at most resolution / 4).",
        &mut s.border_band,
        0..=MAX_RESOLUTION / 4,
        true,
    );
}

fn stage2_section(ui: &mut Ui, p: &mut Params, factors: &mut String, error: &mut Option<String>) -> bool {
    section(ui, "Stage 2", false, |r| {
        let t = &mut p.stage2;
        r.usize(
            "output_size",
            "Output resolution, pixels on the long side.",
            &mut t.output_size,
            64..=MAX_OUTPUT_SIZE,
            true,
        );
        r.f64(
            "band_width",
            "Width of the Voronoi protection band, pixels at 1024.",
            &mut t.band_width,
            0.0..=100.0,
            Widget::Drag(0.1),
        );
        let label =
            r.ui.label("radius_factors")
                .on_hover_text("Candidate fill radii, multiples of the stroke radius, comma-separated.");
        if r.ui.text_edit_singleline(factors).labelled_by(label.id).changed() {
            let parsed: Result<Vec<f64>, _> = factors
                .split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::parse::<f64>)
                .collect();
            match parsed {
                Ok(v) => {
                    t.radius_factors = v;
                    r.changed = true;
                }
                Err(_) => {
                    *error =
                        Some("invalid parameter stage2.radius_factors: numbers separated by commas".into())
                }
            }
        }
        r.ui.end_row();
        r.f64(
            "readability_weight",
            "Weight of readability in the radius score.",
            &mut t.readability_weight,
            0.0..=100.0,
            Widget::Drag(0.05),
        );
        r.f64(
            "coverage_weight",
            "Weight of region coverage in the radius score.",
            &mut t.coverage_weight,
            0.0..=100.0,
            Widget::Drag(0.05),
        );
        r.usize(
            "fit_iterations",
            "Iterations of hull-guided skeleton fitting.",
            &mut t.fit_iterations,
            0..=1000,
            true,
        );
        r.f64(
            "min_glyph_height",
            "Smallest glyph height, fraction of the output size.",
            &mut t.min_glyph_height,
            0.0..=0.5,
            Widget::Slider,
        );
    })
}

fn export_section(ui: &mut Ui, p: &mut Params, color: &mut String) -> bool {
    section(ui, "Export", false, |r| export_rows(r, &mut p.export, color))
}

/// The export settings on their own (the toolbar's "Export options"): the
/// same rows as the panel's Export section, editing the same params.
pub fn export_options_ui(ui: &mut Ui, st: &mut ControlsState) -> bool {
    Grid::new("export-options")
        .num_columns(2)
        .show(ui, |ui| {
            let mut r = Rows { changed: false, ui };
            export_rows(&mut r, &mut st.edit.export, &mut st.color);
            r.changed
        })
        .inner
}

fn export_rows(r: &mut Rows<'_>, e: &mut telligram::params::ExportParams, color: &mut String) {
    {
        let label = r.ui.label("color").on_hover_text("Ink colour as #rrggbb.");
        r.ui.horizontal(|ui| {
            if ui.text_edit_singleline(color).labelled_by(label.id).changed() {
                e.color = color.trim().to_owned();
                r.changed = true;
            }
            if let Some(mut rgb) = telligram::params::parse_color(&e.color) {
                if ui
                    .color_edit_button_srgb(&mut rgb)
                    .labelled_by(label.id)
                    .changed()
                {
                    e.color = format!("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
                    *color = e.color.clone();
                    r.changed = true;
                }
            }
        });
        r.ui.end_row();
        r.bool(
            "color_per_letter",
            "One colour per letter from a built-in palette.",
            &mut e.color_per_letter,
        );
        r.bool(
            "transparent",
            "Transparent instead of white background.",
            &mut e.transparent,
        );
        r.usize(
            "png_size",
            "PNG size, pixels on the long side.",
            &mut e.png_size,
            16..=MAX_OUTPUT_SIZE,
            true,
        );
        r.bool(
            "letter_crops",
            "Exports also write one PNG crop per letter, into a NAME_letters folder beside the file.",
            &mut e.letter_crops,
        );
    }
}

/// The seed row. Returns `Some(true)` when a running Stage 1 should restart
/// with the new seed, `Some(false)` when the seed changed for the next start.
pub fn seed_ui(ui: &mut Ui, seed: &mut u64, running: bool) -> Option<bool> {
    let mut out = None;
    ui.horizontal(|ui| {
        let label = ui.strong("Seed");
        if ui
            .add(DragValue::new(seed).speed(1.0))
            .labelled_by(label.id)
            .on_hover_text("The run's seed (noise and variants)")
            .changed()
        {
            out = Some(false);
        }
        let hint = if running {
            "Restart Stage 1 with the next seed"
        } else {
            "Use the next seed"
        };
        if ui.button("Next seed").on_hover_text(hint).clicked() {
            *seed = seed.wrapping_add(1);
            out = Some(running);
        }
    });
    out
}

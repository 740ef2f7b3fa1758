//! Every setting of the pipeline, as data: one serde [`Params`] shared by the
//! CLI (TOML/JSON file + flags), the app's controls and the project file.
//!
//! Defaults follow the paper's Table 2 where it applies and DESIGN.md's
//! prototype findings where the embedded prior needs other values. Unknown keys
//! are errors that name the key: a silently ignored typo costs an hour.
//!
//! ```
//! let p = telligram::params::Params::from_toml_str("[stage1]\nsteps = 50\n").unwrap();
//! assert_eq!(p.stage1.steps, 50);
//! assert!(telligram::params::Params::from_toml_str("[stage1]\nstepz = 5\n").is_err());
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// All settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub layout: LayoutParams,
    pub stage1: Stage1Params,
    pub prior: PriorParams,
    pub stage2: Stage2Params,
    pub export: ExportParams,
}

/// How the text is laid out before Stage 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LayoutParams {
    /// Extra space between letters, font units (a capital is 21 units tall).
    pub letter_spacing: f64,
    /// Baseline-to-baseline distance as a multiple of the font's 32-unit pitch.
    pub line_spacing: f64,
    /// Empty border kept around the initial layout, as a fraction of the canvas side.
    pub margin: f64,
    /// Stroke radius of the skeleton letters, font units (fixed during Stage 1).
    pub stroke_radius: f64,
    /// Largest distance between neighbouring skeleton joints, font units.
    pub joint_spacing: f64,
    /// Most letters a text may have.
    pub max_letters: usize,
}

impl Default for LayoutParams {
    fn default() -> Self {
        LayoutParams {
            letter_spacing: 1.0,
            line_spacing: 1.0,
            margin: 0.12,
            stroke_radius: 1.6,
            joint_spacing: 1.6,
            max_letters: 40,
        }
    }
}

/// The update rule of Stage 1 (paper §5: direct, smoothed, hierarchical).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum UpdateRule {
    /// The full force goes into the joints.
    Direct,
    /// (I + λL)⁻¹ G into the joints.
    Smoothed,
    /// Affine projection first, then the smoothed residual (the paper's method).
    Hierarchical,
}

/// Which path computes Stage 1's render, morphology and losses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum RendererKind {
    /// The CPU hot path: the fused Rust renderer and objective with analytic
    /// gradients (only the prior's query runs on libtorch).
    Fused,
    /// Plain libtorch tensor ops with autograd for all of it (any device; the reference).
    Reference,
}

/// Stage 1: semantic occupancy formation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stage1Params {
    /// Optimisation steps.
    pub steps: usize,
    /// Semantic resolution: the occupancy is rendered at this many pixels square.
    pub resolution: usize,
    /// VSD particles (layouts from different seeds); 1 is SDS.
    pub particles: usize,
    pub update: UpdateRule,
    pub renderer: RendererKind,
    /// Edge softness of the rendered capsules, pixels at the semantic resolution.
    pub softness: f64,
    /// Soft-close radius r, pixels at the semantic resolution.
    pub close_radius: usize,
    /// Soft-close LogSumExp temperature τ (on α in [0, 1]).
    pub close_temperature: f64,
    /// Width of the image-border band where closing is suppressed, pixels.
    pub border_band: usize,
    /// w_sem: weight of the score-distillation term.
    pub w_sem: f64,
    /// λ_overlap: weight of the letter-overlap penalty.
    pub lambda_overlap: f64,
    /// λ_single: weight of the single-component term.
    pub lambda_single: f64,
    /// λ_area: weight of the area-share floor that keeps letters from shrinking to dots.
    pub lambda_area: f64,
    /// A letter's area below this fraction of its area at the start is penalised.
    pub min_area_share: f64,
    /// Smallest letter scale, as a fraction of the initial layout scale (per axis):
    /// a soft floor on shrinking, well below what a figure needs, that stops a
    /// letter from collapsing to a dot (DESIGN.md §3).
    pub min_scale: f64,
    /// Largest letter scale, as a multiple of the initial layout scale (per axis).
    pub max_scale: f64,
    /// λ_aff: ridge weight of the affine projection.
    pub lambda_aff: f64,
    /// λ_skel: Laplacian smoothing weight of the skeleton residual (hierarchical rule).
    pub lambda_skel: f64,
    /// λ: Laplacian smoothing weight of the smoothed joint update.
    pub lambda_smooth: f64,
    /// η: step length, canvas units per iteration, after the per-letter normaliser.
    pub step_size: f64,
    /// The step length at the last iteration, as a fraction of `step_size` (linear decay).
    pub final_step_fraction: f64,
    /// Share of the step given to the skeleton part (the affine part gets 1).
    pub skeleton_step: f64,
    /// Decay of the per-letter step normaliser (a running mean of the squared force).
    pub normaliser_decay: f64,
    /// Diffusion time at the first iteration (t in (0, 1)).
    pub t_max: f64,
    /// Diffusion time at the last iteration.
    pub t_min: f64,
    /// λ_read: weight of the readability term, the scorer's −log P(letter) on
    /// each letter's image-frame crop (upright, cropped to its ink), pulled back
    /// to the joints; 0 turns it off (readability is still measured and shown).
    pub lambda_read: f64,
    /// The readability term is evaluated every this many iterations; its last
    /// gradients are reused in between.
    pub read_every: usize,
    /// Share of the run over which `lambda_read` rises linearly from 0 to its
    /// value, so the figure forms before legibility is asked for (0: full
    /// weight from the first iteration).
    pub read_ramp: f64,
    /// Soft limit on a letter's rotation, degrees.
    pub max_rotation: f64,
    /// Soft limit on a letter's aspect ratio against its template (≥ 1; one-bar
    /// letters such as I and l are exempt).
    pub max_aspect: f64,
    /// Soft limit on a letter's shear (horizontal shift per unit of height).
    pub max_shear: f64,
    /// Share of the excess beyond a limit taken back each iteration, in [0, 1];
    /// 0 turns the limits off.
    pub limit_stiffness: f64,
}

impl Default for Stage1Params {
    fn default() -> Self {
        Stage1Params {
            steps: 400,
            resolution: 96,
            particles: 1,
            update: UpdateRule::Hierarchical,
            renderer: RendererKind::Fused,
            softness: 0.5,
            close_radius: 4,
            close_temperature: 0.1,
            border_band: 3,
            w_sem: 120.0,
            lambda_overlap: 1.0,
            lambda_single: 12.0,
            lambda_area: 4.0,
            min_area_share: 0.5,
            min_scale: 0.5,
            max_scale: 8.0,
            lambda_aff: 1e-3,
            lambda_skel: 4.0,
            lambda_smooth: 0.5,
            step_size: 2.5e-3,
            final_step_fraction: 0.25,
            skeleton_step: 0.25,
            normaliser_decay: 0.9,
            t_max: 0.98,
            t_min: 0.4,
            lambda_read: 20.0,
            read_every: 4,
            read_ramp: 0.5,
            max_rotation: 20.0,
            max_aspect: 2.0,
            max_shear: 0.3,
            limit_stiffness: 0.2,
        }
    }
}

/// The score prior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PriorParams {
    /// Posterior temperature of the closed-form prior: the softmax logits are
    /// −‖x_t − √ᾱ x_i‖² / (2(1 − ᾱ)) multiplied by this.
    pub temperature: f64,
    /// Augmented copies per library silhouette (shift, scale, flip).
    pub augmentations: usize,
    /// Largest augmentation shift, fraction of the canvas side.
    pub max_shift: f64,
    /// Largest augmentation scale change (0.1 = ±10%).
    pub max_scale: f64,
    /// Whether mirrored copies join the library.
    pub flip: bool,
    /// Most library silhouettes used for one prompt.
    pub max_silhouettes: usize,
    /// Margin around a silhouette fitted to the canvas, fraction of the side.
    pub margin: f64,
    /// Classifier-free guidance scale (neural priors only).
    pub guidance_scale: f64,
    /// Library silhouettes switched off (ids `set:name`, as `telligram prompts`
    /// lists them): the prior leaves them out and takes the next ones. Ids
    /// that are not among the prompt's silhouettes are ignored.
    pub exclude: Vec<String>,
}

impl Default for PriorParams {
    fn default() -> Self {
        PriorParams {
            temperature: 0.02,
            augmentations: 8,
            max_shift: 0.03,
            max_scale: 0.08,
            flip: true,
            max_silhouettes: 6,
            margin: 0.08,
            guidance_scale: 7.5,
            exclude: Vec::new(),
        }
    }
}

/// Stage 2: readable glyph realisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stage2Params {
    /// Output resolution, pixels on the long side.
    pub output_size: usize,
    /// Full width of the Voronoi protection band, pixels at 1024 (scaled with the size).
    pub band_width: f64,
    /// Candidate fill radii, as multiples of the Stage 1 stroke radius.
    pub radius_factors: Vec<f64>,
    /// Weight of readability in the radius score.
    pub readability_weight: f64,
    /// Weight of region coverage in the radius score.
    pub coverage_weight: f64,
    /// Iterations of the joint refinement after the affine template fit (0: affine only).
    pub fit_iterations: usize,
    /// Smallest glyph height, fraction of the output size, for collapsed letters.
    pub min_glyph_height: f64,
}

impl Default for Stage2Params {
    fn default() -> Self {
        Stage2Params {
            output_size: 1024,
            band_width: 3.0,
            // Measured (README, "Quality"): an independent OCR reads the thin
            // strokes of the skeleton font best; thick radii read worse and close
            // counters. The scorer chooses between two light weights by
            // readability alone (52.1 % → 55.3 % Tesseract against
            // [1, 1.25, 1.5, 2] with coverage 0.1, 3 seeds, same figure).
            radius_factors: vec![1.0, 1.25],
            readability_weight: 1.0,
            coverage_weight: 0.0,
            // The template is placed by the moment-matched affine fit alone: the
            // joint refinement towards the support bent strokes and cost
            // readability (44.7 → 56.3 % Tesseract on the quality set, seed 0).
            fit_iterations: 0,
            min_glyph_height: 0.016,
        }
    }
}

/// How results are written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExportParams {
    /// Ink colour as #rrggbb.
    pub color: String,
    /// One colour per letter from a built-in palette instead of `color`.
    pub color_per_letter: bool,
    /// Transparent instead of white background.
    pub transparent: bool,
    /// PNG size, pixels on the long side.
    pub png_size: usize,
    /// The app's exports also write one PNG crop per letter (into a
    /// `NAME_letters` folder beside the file); the CLI always writes them.
    pub letter_crops: bool,
}

impl Default for ExportParams {
    fn default() -> Self {
        ExportParams {
            color: "#111111".to_owned(),
            color_per_letter: false,
            transparent: false,
            png_size: 1024,
            letter_crops: false,
        }
    }
}

/// The largest output image side accepted, pixels (Stage 2's own limit).
pub const MAX_OUTPUT_SIZE: usize = crate::stage2::MAX_SIDE;
/// The largest semantic resolution accepted, pixels.
pub const MAX_RESOLUTION: usize = 512;

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::param(field, format!("must be a positive number, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::param(field, format!("must be zero or more, got {v}")))
    }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::param(
            field,
            format!("must be between {lo} and {hi}, got {v}"),
        ))
    }
}

fn count(field: &str, v: usize, lo: usize, hi: usize) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Error::param(
            field,
            format!("must be between {lo} and {hi}, got {v}"),
        ))
    }
}

impl Params {
    /// Parses TOML; unknown keys and wrong types are errors naming the key.
    pub fn from_toml_str(s: &str) -> Result<Self> {
        let p: Params = toml::from_str(s).map_err(|e| Error::ParamsFile {
            source_name: "TOML".into(),
            reason: e.message().to_owned()
                + &e.span()
                    .map(|r| format!(" (at byte {})", r.start))
                    .unwrap_or_default(),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// Parses JSON; unknown keys and wrong types are errors naming the key.
    pub fn from_json_str(s: &str) -> Result<Self> {
        let p: Params = serde_json::from_str(s).map_err(|e| Error::ParamsFile {
            source_name: "JSON".into(),
            reason: e.to_string(),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// Loads a `.toml` or `.json` file (by extension; TOML otherwise).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let parsed = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
            Self::from_json_str(&text)
        } else {
            Self::from_toml_str(&text)
        };
        parsed.map_err(|e| match e {
            Error::ParamsFile { reason, .. } => Error::ParamsFile {
                source_name: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let l = &self.layout;
        non_negative("layout.letter_spacing", l.letter_spacing)?;
        in_range("layout.line_spacing", l.line_spacing, 0.5, 4.0)?;
        in_range("layout.margin", l.margin, 0.0, 0.4)?;
        in_range("layout.stroke_radius", l.stroke_radius, 0.2, 8.0)?;
        in_range("layout.joint_spacing", l.joint_spacing, 0.5, 20.0)?;
        count("layout.max_letters", l.max_letters, 1, 200)?;

        let s = &self.stage1;
        count("stage1.steps", s.steps, 1, 1_000_000)?;
        count("stage1.resolution", s.resolution, 16, MAX_RESOLUTION)?;
        count("stage1.particles", s.particles, 1, 16)?;
        in_range("stage1.softness", s.softness, 0.05, 8.0)?;
        count("stage1.close_radius", s.close_radius, 0, 64)?;
        in_range("stage1.close_temperature", s.close_temperature, 0.02, 10.0)?;
        count("stage1.border_band", s.border_band, 0, s.resolution / 4)?;
        for (f, v) in [
            ("stage1.w_sem", s.w_sem),
            ("stage1.lambda_overlap", s.lambda_overlap),
            ("stage1.lambda_single", s.lambda_single),
            ("stage1.lambda_area", s.lambda_area),
            ("stage1.lambda_aff", s.lambda_aff),
            ("stage1.lambda_skel", s.lambda_skel),
            ("stage1.lambda_smooth", s.lambda_smooth),
            ("stage1.skeleton_step", s.skeleton_step),
        ] {
            non_negative(f, v)?;
        }
        in_range("stage1.min_area_share", s.min_area_share, 0.0, 1.0)?;
        in_range("stage1.min_scale", s.min_scale, 0.01, 1.0)?;
        in_range("stage1.max_scale", s.max_scale, 1.0, 100.0)?;
        in_range("stage1.step_size", s.step_size, 1e-6, 0.1)?;
        in_range("stage1.final_step_fraction", s.final_step_fraction, 0.0, 1.0)?;
        in_range("stage1.normaliser_decay", s.normaliser_decay, 0.0, 0.9999)?;
        in_range("stage1.t_max", s.t_max, 0.01, 0.999)?;
        in_range("stage1.t_min", s.t_min, 0.001, s.t_max)?;
        in_range("stage1.lambda_read", s.lambda_read, 0.0, 1000.0)?;
        count("stage1.read_every", s.read_every, 1, 1000)?;
        in_range("stage1.read_ramp", s.read_ramp, 0.0, 1.0)?;
        in_range("stage1.max_rotation", s.max_rotation, 0.0, 180.0)?;
        in_range("stage1.max_aspect", s.max_aspect, 1.0, 100.0)?;
        in_range("stage1.max_shear", s.max_shear, 0.0, 10.0)?;
        in_range("stage1.limit_stiffness", s.limit_stiffness, 0.0, 1.0)?;

        let p = &self.prior;
        positive("prior.temperature", p.temperature)?;
        count("prior.augmentations", p.augmentations, 1, 256)?;
        in_range("prior.max_shift", p.max_shift, 0.0, 0.3)?;
        in_range("prior.max_scale", p.max_scale, 0.0, 0.5)?;
        count("prior.max_silhouettes", p.max_silhouettes, 1, 256)?;
        in_range("prior.margin", p.margin, 0.0, 0.4)?;
        non_negative("prior.guidance_scale", p.guidance_scale)?;
        if p.exclude.iter().any(|id| id.trim().is_empty()) {
            return Err(Error::param("prior.exclude", "has an empty silhouette id"));
        }

        let t = &self.stage2;
        count("stage2.output_size", t.output_size, 64, MAX_OUTPUT_SIZE)?;
        non_negative("stage2.band_width", t.band_width)?;
        if t.radius_factors.is_empty() {
            return Err(Error::param(
                "stage2.radius_factors",
                "needs at least one candidate",
            ));
        }
        for v in &t.radius_factors {
            positive("stage2.radius_factors", *v)?;
        }
        non_negative("stage2.readability_weight", t.readability_weight)?;
        non_negative("stage2.coverage_weight", t.coverage_weight)?;
        count("stage2.fit_iterations", t.fit_iterations, 0, 1000)?;
        in_range("stage2.min_glyph_height", t.min_glyph_height, 0.0, 0.5)?;

        let e = &self.export;
        parse_color(&e.color)
            .ok_or_else(|| Error::param("export.color", format!("must be #rrggbb, got \"{}\"", e.color)))?;
        count("export.png_size", e.png_size, 16, MAX_OUTPUT_SIZE)?;
        Ok(())
    }
}

/// Parses `#rrggbb`.
pub fn parse_color(s: &str) -> Option<[u8; 3]> {
    let h = s.strip_prefix('#')?;
    if h.len() != 6 || !h.is_ascii() {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&h[i..i + 2], 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let p = Params::default();
        p.validate().unwrap();
        let t = toml::to_string(&p).unwrap();
        assert_eq!(Params::from_toml_str(&t).unwrap(), p);
        let j = serde_json::to_string(&p).unwrap();
        assert_eq!(Params::from_json_str(&j).unwrap(), p);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Params::from_toml_str("[stage1]\nstepz = 3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("stepz"), "{e}");
        let e = Params::from_json_str(r#"{"prior": {"temprature": 1}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("temprature"), "{e}");
    }

    #[test]
    fn bad_values_are_named() {
        let e = Params::from_toml_str("[stage1]\nsteps = 0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("stage1.steps"), "{e}");
        let e = Params::from_toml_str("[layout]\nstroke_radius = -1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("layout.stroke_radius"), "{e}");
        let e = Params::from_json_str(r#"{"stage1": {"softness": NaN}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("softness") || e.contains("JSON"), "{e}");
        let mut p = Params::default();
        p.prior.temperature = f64::NAN;
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("prior.temperature"));
    }
}

//! Every setting of the pipeline, as data: one serde [`Params`] shared by the
//! CLI (TOML/JSON file + flags), the app's controls and the project file.
//!
//! Defaults follow the paper's Table 2 where it applies and the findings of
//! docs/DESIGN.md §3.10 and §4 where the embedded prior needs other values. Unknown keys
//! are errors that name the key: a silently ignored typo costs an hour.
//!
//! ```
//! let p = telligram::Params::from_toml_str("[stage1]\nsteps = 50\n").unwrap();
//! assert_eq!(p.stage1.steps, 50);
//! assert!(telligram::Params::from_toml_str("[stage1]\nstepz = 5\n").is_err());
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub(crate) mod fields;

use fields::{count, count_slider, drag, log_slider, slider, Kind, Range};

/// The update rule of Stage 1 (paper §5: direct, smoothed, hierarchical).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RendererKind {
    /// The CPU hot path: the fused Rust renderer and objective with analytic
    /// gradients (only the prior's query runs on libtorch).
    Fused,
    /// Plain libtorch tensor ops with autograd for all of it (any device; the reference).
    Reference,
}

fields::choice_enum!(UpdateRule {
    Hierarchical = "hierarchical",
    Smoothed = "smoothed",
    Direct = "direct",
});

/// What Stage 2 does where two letters' strokes cross.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Crossings {
    /// Both letters are cut along the boundary between their regions (a thin
    /// white seam through the crossing).
    Cut,
    /// Each letter keeps its whole stroke; the strokes overprint, as two pen
    /// strokes do, and merge where they cross.
    Overprint,
    /// Each letter keeps its whole stroke and the later letter passes over the
    /// earlier one with a thin white outline (the band's width) knocked out
    /// of the earlier one, as interlocking lettering is drawn.
    Knockout,
}

fields::choice_enum!(Crossings {
    Cut = "cut",
    Overprint = "overprint",
    Knockout = "knockout",
});

fields::choice_enum!(RendererKind {
    Fused = "fused",
    Reference = "reference",
});

// Every setting, declared once: `/// doc` then `name: type = default, kind;`.
// The macro writes the structs (serde, `Default`) and the table `FIELDS` that
// `validate`, the app's controls panel and the tests read.
fields::params! {
    /// All settings.
    pub struct Params {
        /// How the text is laid out before Stage 1.
        layout: LayoutParams {
            /// Extra space between letters, font units (a capital is 21 units tall).
            letter_spacing: f64 = 1.0, drag(Range::NON_NEGATIVE, 0.05);
            /// Baseline-to-baseline distance as a multiple of the font's 32-unit pitch.
            line_spacing: f64 = 1.0, slider(0.5, 4.0);
            /// Empty border kept around the initial layout, as a fraction of the canvas side.
            margin: f64 = 0.12, slider(0.0, 0.4);
            /// Stroke radius of the skeleton letters, font units (fixed during Stage 1):
            /// the width Stage 1 forms the figure with. Stage 2 draws the letters at
            /// `stage2.radius_factors` of it, then fills (README, "Quality": 3 with
            /// factors 0.6–0.8 keeps more figure than 1.6 drawn at 1–1.25, at the same
            /// readability).
            stroke_radius: f64 = 3.0, slider(0.2, 8.0);
            /// How much of an outline font's own stroke contrast Stage 1 draws: each
            /// edge's radius is `stroke_radius` times the font's half-width there over
            /// its typical one, raised to this power (0: one width for every stroke;
            /// 1: the font's thick and thin strokes, more figure for 3 points less
            /// reading, README "Fonts"; applies at the next start). No effect on the
            /// Hershey font.
            stroke_contrast: f64 = 0.0, slider(0.0, 1.0);
            /// Largest distance between neighbouring skeleton joints, font units
            /// (applies at the next start).
            joint_spacing: f64 = 1.6, slider(0.5, 20.0);
            /// Most letters a text may have.
            max_letters: usize = 40, count(1, 200);
            /// The letters' typeface: `Hershey Simplex` (the single-stroke skeleton
            /// font), a shipped outline font (`DejaVu Sans`, `Liberation Serif`,
            /// `League Spartan Black`, `Dancing Script`, `DejaVu Sans Mono`, `EB
            /// Garamond`), the path of a TTF/OTF/TTC
            /// file (`file.ttc#1` for a collection's second face) or an installed
            /// family. Outline fonts become centre-line skeletons (README, "Fonts").
            font: String = crate::font::HERSHEY.to_owned(), Kind::Font;
        }

        /// Stage 1: semantic occupancy formation.
        stage1: Stage1Params {
            /// Optimisation steps.
            steps: usize = 400, count(1, 1_000_000);
            /// Semantic resolution: the occupancy is rendered at this many pixels square.
            resolution: usize = 96, count(16, MAX_RESOLUTION);
            /// VSD particles (layouts from different seeds); 1 is SDS.
            particles: usize = 1, count_slider(1, MAX_PARTICLES);
            /// Starts an SDS run (one particle) explores: the first `start_fraction`
            /// of the run optimises this many starts side by side (the layout and
            /// jittered copies, each with its own noise, independent of each other)
            /// and then keeps the one the prior finds nearest its figure. 1 explores
            /// nothing; ignored with several particles (VSD explores by itself).
            starts: usize = 3, count_slider(1, 8);
            /// Share of the run the starts are explored for, in (0, 0.9].
            start_fraction: f64 = 0.2, slider(0.01, 0.9);
            /// Whether the run starts with every letter placed in its own part of
            /// the figure (the prior's clean estimate of the laid-out row, split in
            /// reading order, each letter a share as wide as the letter) instead of
            /// the row itself (README, "Letters started in the figure"). A layout
            /// with hand-set poses or pinned letters is kept as it is.
            figure_start: bool = true, Kind::Bool;
            /// The update rule (paper §5): hierarchical (affine projection, then the
            /// smoothed residual: the paper's method), smoothed ((I + λL)⁻¹ G into
            /// the joints) or direct (the full force into the joints).
            update: UpdateRule = UpdateRule::Hierarchical,
                Kind::Choice { names: UpdateRule::NAMES };
            /// Which path computes the render, morphology and losses: fused (the fast
            /// CPU path, in Rust with analytic gradients) or reference (libtorch ops
            /// with autograd for all of it, on any device).
            renderer: RendererKind = RendererKind::Fused,
                Kind::Choice { names: RendererKind::NAMES };
            /// Where Stage 1's tensors and the prior run: `cpu`, `cuda` or `cuda:N`
            /// (applies at the next start; on CUDA the reference renderer runs on
            /// the GPU, the fused renderer is the CPU path).
            device: DeviceChoice = DeviceChoice::Cpu, Kind::Device;
            /// Edge softness of the rendered capsules, pixels at the semantic resolution.
            softness: f64 = 0.5, slider(0.05, 8.0);
            /// Soft-close radius r, pixels at the semantic resolution.
            close_radius: usize = 4, count_slider(0, 64);
            /// Soft-close LogSumExp temperature τ (on α in [0, 1]).
            close_temperature: f64 = 0.1, log_slider(0.02, 10.0);
            /// Width of the image-border band where closing is suppressed, pixels
            /// (at most resolution / 4).
            border_band: usize = 3, count(0, MAX_RESOLUTION / 4);
            /// w_sem: weight of the score-distillation term.
            w_sem: f64 = 120.0, drag(Range::NON_NEGATIVE, 1.0);
            /// λ_overlap: weight of the letter-overlap penalty.
            lambda_overlap: f64 = 1.0, drag(Range::NON_NEGATIVE, 0.05);
            /// How far λ_overlap rises once the figure has formed: from half way
            /// through the run the overlap weight grows along ((2·i / steps − 1)⁺)²
            /// to this many times `lambda_overlap` at the last step, so that letters
            /// laid over each other are pushed apart late. 1 keeps it constant.
            // Measured (README, "Letters pushed apart late"): 20 reads 2.9 points
            // more in place on seeds 0–2 and 3–5 alike, the own crops −1.0 / +2.0,
            // the figure the same (final IoU −0.003 / −0.006); constant weights
            // that push as hard cost figure.
            overlap_rise: f64 = 20.0, log_slider(1.0, 100.0);
            /// λ_clear: weight of the clearance term, which keeps each letter's centre
            /// line `clearance` stroke radii from every other letter's, so that a
            /// stroke laid across a neighbour (an `l` on an `e`) is pushed off it. 0
            /// (the default) turns it off; the Figure control's legibility half raises
            /// it to 0.1, where the letters read in place about twice as often and the
            /// figure is much weaker (README, "Letters kept apart").
            lambda_clear: f64 = 0.0, drag(Range::NON_NEGATIVE, 0.001);
            /// The clearance term's distance between two letters' centre lines, in
            /// stroke radii (2: Stage 1's strokes just touch).
            clearance: f64 = 2.5, drag(Range::NON_NEGATIVE, 0.05);
            /// λ_inside: weight of the interior term, which keeps each letter's
            /// ink out of the other letters' convex hulls (a letter laid over
            /// another, a stroke in the mouth of a `c`), rising with λ_overlap's
            /// schedule. 0 turns it off; the Figure control lowers it to 0 towards
            /// both ends (reached at 0.75 towards the figure, against the
            /// clearance term towards legibility).
            // Measured (README, "Letters kept out of each other"; full set, 3
            // seeds): 12 reads about 10 points more in place for the same own
            // crops, for about 10 points of the final top-5; 5 and 8 give less
            // reading for nearly the same figure, 40 loses the own crops.
            lambda_inside: f64 = 12.0, drag(Range::NON_NEGATIVE, 0.05);
            /// λ_single: weight of the single-component term.
            lambda_single: f64 = 12.0, drag(Range::NON_NEGATIVE, 0.1);
            /// λ_area: weight of the area-share floor that keeps letters from shrinking to dots.
            lambda_area: f64 = 4.0, drag(Range::NON_NEGATIVE, 0.05);
            /// A letter's area below this fraction of its area at the start is penalised.
            min_area_share: f64 = 0.5, slider(0.0, 1.0);
            /// Smallest letter scale, as a fraction of the initial layout scale (per axis):
            /// a soft floor on shrinking, well below what a figure needs, that stops a
            /// letter from collapsing to a dot (docs/DESIGN.md §3.4).
            min_scale: f64 = 0.5, slider(0.01, 1.0);
            /// Largest letter scale, as a multiple of the initial layout scale (per axis).
            max_scale: f64 = 8.0, log_slider(1.0, 100.0);
            /// λ_aff: ridge weight of the affine projection.
            lambda_aff: f64 = 1e-3, drag(Range::NON_NEGATIVE, 1e-4);
            /// λ_skel: Laplacian smoothing weight of the skeleton residual (hierarchical rule).
            lambda_skel: f64 = 4.0, drag(Range::NON_NEGATIVE, 0.05);
            /// λ: Laplacian smoothing weight of the smoothed joint update.
            lambda_smooth: f64 = 0.5, drag(Range::NON_NEGATIVE, 0.05);
            /// η: step length, canvas units per iteration, after the per-letter normaliser.
            step_size: f64 = 2.5e-3, log_slider(1e-6, 0.1);
            /// The step length at the last iteration, as a fraction of `step_size` (linear decay).
            final_step_fraction: f64 = 0.25, slider(0.0, 1.0);
            /// Share of the step given to the skeleton part (the affine part gets 1).
            skeleton_step: f64 = 0.25, drag(Range::NON_NEGATIVE, 0.01);
            /// Decay of the per-letter step normaliser (a running mean of the squared force).
            normaliser_decay: f64 = 0.9, slider(0.0, 0.9999);
            /// Diffusion time at the first iteration (t in (0, 1)).
            t_max: f64 = 0.98, slider(0.01, 0.999);
            /// Diffusion time at the last iteration (at most `t_max`).
            t_min: f64 = 0.4, slider(0.001, 0.999);
            /// λ_read: weight of the readability term, the scorer's −log P(letter) on
            /// each letter's image-frame crop (upright, cropped to its ink), pulled back
            /// to the joints; 0 turns it off (readability is still measured and shown).
            lambda_read: f64 = 20.0, drag(Range::new(0.0, 1000.0), 0.1);
            /// The readability term is evaluated every this many iterations; its last
            /// gradients are reused in between.
            read_every: usize = 4, count_slider(1, 1000);
            /// Share of the run over which `lambda_read` rises linearly from 0 to its
            /// value, so the figure forms before legibility is asked for (0: full
            /// weight from the first iteration).
            read_ramp: f64 = 0.5, slider(0.0, 1.0);
            /// Letters the scorer already reads with at least this probability get no
            /// readability force, so the figure is not traded for legibility a letter
            /// already has; below it the force rises to its full weight over 0.2 of
            /// probability. 1 applies the term to every letter at full weight.
            read_target: f64 = 1.0, slider(0.0, 1.0);
            /// How much of its neighbours' ink the readability term shows a letter:
            /// 0 judges each letter alone in its crop; 1 judges it in place, its
            /// square cut from the whole drawing as a reader sees it, so a neighbour's
            /// stroke that spoils its reading is pushed out of it.
            read_in_place: f64 = 0.0, slider(0.0, 1.0);
            /// Soft limit on a letter's rotation, degrees.
            max_rotation: f64 = 20.0, slider(0.0, 180.0);
            /// Soft limit on a letter's aspect ratio against its template (≥ 1; one-bar
            /// letters such as I and l are exempt).
            max_aspect: f64 = 2.0, log_slider(1.0, 100.0);
            /// Soft limit on a letter's shear (horizontal shift per unit of height).
            max_shear: f64 = 0.3, slider(0.0, 10.0);
            /// Share of the excess beyond a limit taken back each iteration, in [0, 1];
            /// 0 turns the limits off.
            limit_stiffness: f64 = 0.2, slider(0.0, 1.0);
        }

        /// The score prior.
        prior: PriorParams {
            /// Posterior temperature of the closed-form prior: the softmax logits are
            /// −‖x_t − √ᾱ x_i‖² / (2(1 − ᾱ)) multiplied by this.
            temperature: f64 = 0.02, drag(Range::POSITIVE, 0.001);
            /// Augmented copies per library silhouette (shift, scale, flip; applies at
            /// the next start). 1 is the silhouettes as drawn: copies blur the prior's
            /// target (README, "Quality": 8 copies cost Stage 1 0.07 of median IoU).
            augmentations: usize = 1, count(1, 256);
            /// Largest augmentation shift, fraction of the canvas side.
            max_shift: f64 = 0.03, slider(0.0, 0.3);
            /// Largest augmentation scale change (0.1 = ±10%).
            max_scale: f64 = 0.08, slider(0.0, 0.5);
            /// Whether mirrored copies join the library.
            flip: bool = true, Kind::Bool;
            /// Most library silhouettes used for one prompt.
            max_silhouettes: usize = 6, count(1, 256);
            /// Margin around a silhouette fitted to the canvas, fraction of the side.
            margin: f64 = 0.08, slider(0.0, 0.4);
            /// Which prior Stage 1 distils from: `embedded` (the closed-form prior over
            /// the silhouette library, offline on any CPU) or `torchscript:DIR` (a
            /// neural diffusion model exported by `scripts/export_prior.py`; the prompt
            /// needs a text embedding in DIR).
            model: PriorChoice = PriorChoice::Embedded, Kind::Prior;
            /// Classifier-free guidance scale (neural priors only; 1 turns guidance off).
            guidance_scale: f64 = 7.5, drag(Range::NON_NEGATIVE, 0.1);
            /// Library silhouettes switched off (ids `set:name`, as `telligram prompts`
            /// lists them): the prior leaves them out and takes the next ones. Ids
            /// that are not among the prompt's silhouettes are ignored.
            exclude: Vec<String> = Vec::new(), Kind::Strings { what: "silhouette id", max: 100_000 };
        }

        /// Stage 2: readable glyph realisation.
        stage2: Stage2Params {
            /// Output resolution, pixels on the long side.
            output_size: usize = 1024, count(64, MAX_OUTPUT_SIZE);
            /// Full width of the Voronoi protection band between letters' regions, pixels
            /// at 1024 (scaled with the size). It shows where `crossings` cuts or knocks
            /// out. Overprinted (the default), each letter's stroke is drawn whole across
            /// it and the fill keeps its own white, about a stroke wide, towards other
            /// letters, so the band does not change the calligram.
            // Measured (README, "What keeps `camel` from reading by eye"): 3, 8 and 14
            // give the same calligram for camel, fish, BEAR and apple.
            band_width: f64 = 3.0, drag(Range::NON_NEGATIVE, 0.1);
            /// Candidate fill radii, as multiples of the Stage 1 stroke radius
            /// (comma-separated in the app).
            // Measured (README, "Quality"): an independent OCR reads the thin
            // strokes of the skeleton font best; thick radii read worse and close
            // counters. The scorer chooses between two light weights by
            // readability alone (52.1 % → 55.3 % Tesseract against
            // [1, 1.25, 1.5, 2] with coverage 0.1, 3 seeds, same figure). With
            // Stage 1 at stroke radius 3 the letters are drawn thinner than it
            // (0.6–0.8: 55.6 % against 53.5 % at 1–1.25 with fill 0.25); 0.7–0.9
            // with fill 0.6 since 2026-12-18: seeds 0–2 57.6 % against 56.3 %,
            // seeds 3–5 51.8 % against 51.1 %, the final calligram's IoU 0.40 →
            // 0.44 and coverage 0.48 → 0.52 on both (README, "Bolder final letters").
            // Since 2026-12-22 the factors apply to each letter's own size
            // (`weight_follows_size`): 0.5–0.65 with fill 0.3 read 55.9 % against
            // 56.8 % at the defaults before, the final calligram's IoU 0.44 → 0.49
            // and coverage 0.52 → 0.60 (README, "Letters as bold as they are large").
            // With crossings overprinted (since 2026-12-22) a bolder weight no
            // longer costs the letters their crossings: 0.65–0.85 with fill 0.6
            // cover the occupancy 0.73 (README, "Where letters cross").
            radius_factors: Vec<f64> = vec![0.65, 0.85],
                // Each candidate is one more realisation of every letter.
                Kind::Numbers { item: Range::POSITIVE, what: "candidate", max: 16 };
            /// Weight of readability in the radius score.
            readability_weight: f64 = 1.0, drag(Range::NON_NEGATIVE, 0.05);
            /// Weight of region coverage in the radius score.
            coverage_weight: f64 = 0.0, drag(Range::NON_NEGATIVE, 0.05);
            /// Iterations of the joint refinement after the affine template fit (0: affine only).
            // The template is placed by the moment-matched affine fit alone: the
            // joint refinement towards the support bent strokes and cost
            // readability (44.7 → 56.3 % Tesseract on the quality set, seed 0).
            fit_iterations: usize = 0, count(0, 1000);
            /// How far the final letters keep Stage 1's bends: 0 draws each letter
            /// as its readable form placed on its region (an affine fit), 1 as
            /// Stage 1 bent it; between, each joint goes that far from the one to
            /// the other. An outline font's outline follows its skeleton's bones.
            // Measured (README, "Letters that keep Stage 1's bends"; full set, 3
            // seeds, Tesseract on the letters' own crops): 0 reads 71.9 % at
            // final IoU 0.593 and coverage 0.73, 0.5 72.0 % at 0.608 and 0.76,
            // 0.75 71.0 % at 0.625 and 0.78, 1 65.3 % at 0.635 and 0.79.
            bend: f64 = 0.75, slider(0.0, 1.0);
            /// Smallest glyph height, fraction of the output size, for collapsed letters.
            min_glyph_height: f64 = 0.016, slider(0.0, 0.5);
            /// How far each letter fills its region: 0 draws the letter as a thin
            /// stroke, 0.5 as a bold stroke whose width follows the room around it,
            /// 0.75 with its strokes moved to the middle of that room and as wide as
            /// it, 1 fills the whole region but for thin white lines along the
            /// letter's own counters and between its strokes (from 0.75 the white
            /// kept there narrows).
            // Measured (README, "Letters that fill their region"; full set, 3 seeds,
            // the same Stage 1 states): 0.55 (strokes centred a fifth of the way)
            // reads 56.8 % with coverage 0.47 against 55.6 % and 0.46 for the
            // uncentred stroke at 0.5; 0.6 and 0.625 cover 0.49-0.50 but read 54.9 %
            // (with the letters drawn at 0.6–0.8). With them at 0.7–0.9 (since
            // 2026-12-18) 0.6 reads 57.6 % at coverage 0.52, 0.55 56.8 % at 0.51.
            // With the letters' weight following their size (since 2026-12-22) the
            // strokes are bold already: 0.3 reads 55.9 % at coverage 0.60, 0
            // 55.8 % at 0.60, 0.6 54.4 % at 0.61. Overprinted, 0.6 and 0.3 read
            // alike (73.9 % both at 0.6–0.8, coverage 0.70 against 0.70).
            fill: f64 = 0.6, slider(0.0, 1.0);
            /// Smallest gap kept open between parts of a letter that are far apart
            /// along its skeleton (legs of `n`, arms of `E`, sides of a counter), in
            /// multiples of the stroke radius.
            min_gap: f64 = 2.0, drag(Range::NON_NEGATIVE, 0.1);
            /// Growth of those gaps with the strokes' thickness: 1 keeps the white
            /// between two filled strokes about as wide as half of each stroke.
            gap_growth: f64 = 0.5, drag(Range::NON_NEGATIVE, 0.05);
            /// How far a letter's drawn weight follows its size: 0 draws every
            /// letter with the layout's one stroke (a letter Stage 1 made twice as
            /// large looks half as bold), 1 scales each letter's stroke with its
            /// size against the layout's (the font's proportions kept; at most
            /// 2.5 times the stroke, at least 0.75 times).
            // Measured (README, "Letters as bold as they are large"): Stage 1
            // leaves most letters 1.6–2.6 times their layout size, so with one
            // stroke they are drawn light and much of the figure stays white.
            weight_follows_size: f64 = 1.0, slider(0.0, 1.0);
            /// Where two letters' strokes cross: cut (both cut along the boundary
            /// between their regions), overprint (each keeps its whole stroke, the
            /// strokes merge) or knockout (each keeps its whole stroke, the later
            /// letter passes over the earlier one with a thin white outline).
            // Measured (README, "Where letters cross"; full set, 3 seeds, the
            // defaults of before otherwise): Tesseract on each letter's own crop
            // 55.9 % cut, 75.4 % overprinted, 49.7 % knocked out; on the letter's
            // box cut from the calligram 28.1, 27.0 and 26.8 %: the crossings
            // were most of what the own crops missed, and in place the three
            // read alike.
            crossings: Crossings = Crossings::Overprint,
                Kind::Choice { names: Crossings::NAMES };
        }

        /// How results are written.
        export: ExportParams {
            /// Ink colour as #rrggbb.
            color: String = "#111111".to_owned(), Kind::Color;
            /// One colour per letter from a built-in palette instead of `color`.
            color_per_letter: bool = false, Kind::Bool;
            /// Transparent instead of white background.
            transparent: bool = false, Kind::Bool;
            /// PNG size, pixels on the long side.
            png_size: usize = 1024, count(16, MAX_OUTPUT_SIZE);
            /// The app's exports also write one PNG crop per letter (into a
            /// `NAME_letters` folder beside the file); the CLI always writes them.
            letter_crops: bool = false, Kind::Bool;
        }
    }
}

/// The largest output image side accepted, pixels (Stage 2's and the
/// exports' limit).
pub(crate) const MAX_OUTPUT_SIZE: usize = 8192;
/// The largest semantic resolution accepted, pixels.
pub(crate) const MAX_RESOLUTION: usize = 512;
/// The most VSD particles (`stage1.particles`, and a saved state's).
pub(crate) const MAX_PARTICLES: usize = 16;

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
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_PARAMS_BYTES, "a params file")?;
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

    /// Checks every field; the error names the first bad one. Each field's
    /// own range comes from its [`FIELDS`] entry; the checks below it are the
    /// ranges that depend on another field.
    pub fn validate(&self) -> Result<()> {
        for f in FIELDS {
            f.check(self)?;
        }
        let s = &self.stage1;
        fields::check_count("stage1.border_band", s.border_band, 0, s.resolution / 4)?;
        Range::new(0.001, s.t_max).check("stage1.t_min", s.t_min)?;
        self.stage2.check_weights()
    }

    /// Checks the `stage2` section alone, as [`validate`](Self::validate)
    /// does: what Stage 2's settings are made from.
    pub(crate) fn validate_stage2(&self) -> Result<()> {
        for f in FIELDS.iter().filter(|f| f.section() == "stage2") {
            f.check(self)?;
        }
        self.stage2.check_weights()
    }
}

impl Stage1Params {
    /// λ_overlap at iteration `it`: `lambda_overlap` for the first half of
    /// the run, then rising along ((2·it / steps − 1)⁺)² to `overlap_rise`
    /// times it at the last step (and past it, when a run goes on).
    pub fn overlap_weight(&self, it: usize) -> f64 {
        self.lambda_overlap * self.overlap_rise_at(it)
    }

    /// λ_inside at iteration `it`: it rises with λ_overlap
    /// ([`Self::overlap_weight`]).
    pub fn inside_weight(&self, it: usize) -> f64 {
        self.lambda_inside * self.overlap_rise_at(it)
    }

    /// The late rise's factor at iteration `it`: 1 for the first half of the
    /// run, then 1 + (`overlap_rise` − 1)·((2·it / steps − 1)⁺)².
    fn overlap_rise_at(&self, it: usize) -> f64 {
        let t = (2.0 * it as f64 / self.steps.max(1) as f64 - 1.0).clamp(0.0, 1.0);
        1.0 + (self.overlap_rise - 1.0) * t * t
    }
}

impl Stage2Params {
    /// A candidate's score needs one of its two weights.
    fn check_weights(&self) -> Result<()> {
        if self.readability_weight + self.coverage_weight <= 0.0 {
            return Err(Error::param(
                "stage2.readability_weight",
                "cannot be 0 while stage2.coverage_weight is 0 too",
            ));
        }
        Ok(())
    }
}

/// Which prior a run distils from (`prior.model`), parsed once as the
/// settings load; written as the setting's text (`embedded`,
/// `torchscript:DIR`), so files keep their spelling.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PriorChoice {
    /// The closed-form prior over the embedded silhouette library.
    Embedded,
    /// A TorchScript denoiser exported into this folder.
    TorchScript(std::path::PathBuf),
}

impl PriorChoice {
    /// `embedded` or `torchscript:DIR`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let s = s.trim();
        if s == "embedded" {
            return Ok(PriorChoice::Embedded);
        }
        match s.strip_prefix("torchscript:") {
            Some(dir) if !dir.trim().is_empty() => Ok(PriorChoice::TorchScript(dir.trim().into())),
            Some(_) => Err("torchscript: needs a folder, as in torchscript:/path/to/prior".into()),
            None => Err(format!(
                "must be \"embedded\" or \"torchscript:DIR\", got \"{s}\""
            )),
        }
    }

    /// Whether this is the embedded prior.
    pub fn is_embedded(&self) -> bool {
        matches!(self, PriorChoice::Embedded)
    }
}

impl std::fmt::Display for PriorChoice {
    /// The setting's text.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PriorChoice::Embedded => f.write_str("embedded"),
            PriorChoice::TorchScript(d) => write!(f, "torchscript:{}", d.display()),
        }
    }
}

/// Where Stage 1 runs (`stage1.device`), parsed once as the settings load;
/// written as the setting's text (`cpu`, `cuda:N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceChoice {
    /// The CPU.
    Cpu,
    /// A CUDA device by index.
    Cuda(usize),
}

impl DeviceChoice {
    /// `cpu`, `cuda` (device 0) or `cuda:N`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        match s.trim() {
            "cpu" => Ok(DeviceChoice::Cpu),
            "cuda" => Ok(DeviceChoice::Cuda(0)),
            other => other
                .strip_prefix("cuda:")
                .and_then(|n| n.parse().ok())
                .map(DeviceChoice::Cuda)
                .ok_or_else(|| format!("must be cpu, cuda or cuda:N, got \"{other}\"")),
        }
    }

    /// The libtorch device, once this machine is known to have it: a missing
    /// CUDA is an error that says so, never a crash inside libtorch.
    pub fn to_device(self) -> Result<tch::Device> {
        match self {
            DeviceChoice::Cpu => Ok(tch::Device::Cpu),
            DeviceChoice::Cuda(i) => {
                let name = format!("cuda:{i}");
                if !tch::Cuda::is_available() {
                    return Err(Error::Device {
                        device: name,
                        reason: "libtorch sees no CUDA GPU here (no NVIDIA GPU or driver); use --device cpu"
                            .into(),
                    });
                }
                let n = tch::Cuda::device_count().max(0) as usize;
                if i >= n {
                    return Err(Error::Device {
                        device: name,
                        reason: format!(
                            "this machine has {n} CUDA device(s): cuda:0 to cuda:{}",
                            n.saturating_sub(1)
                        ),
                    });
                }
                Ok(tch::Device::Cuda(i))
            }
        }
    }
}

impl std::fmt::Display for DeviceChoice {
    /// The setting's text.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DeviceChoice::Cpu => f.write_str("cpu"),
            DeviceChoice::Cuda(i) => write!(f, "cuda:{i}"),
        }
    }
}

/// Serde for a setting held as an enum but written as its text: `Display`
/// out, `parse` in (the error names the setting, as `validate` would).
macro_rules! text_setting {
    ($ty:ty, $path:literal) => {
        impl Serialize for $ty {
            fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
                s.collect_str(self)
            }
        }
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
                let text = String::deserialize(d)?;
                <$ty>::parse(&text).map_err(|reason| serde::de::Error::custom(format!("{}: {reason}", $path)))
            }
        }
    };
}
text_setting!(PriorChoice, "prior.model");
text_setting!(DeviceChoice, "stage1.device");

/// How many CUDA devices libtorch sees here (asked once: the first question
/// loads the CUDA runtime).
pub fn cuda_devices() -> usize {
    static N: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *N.get_or_init(|| {
        if tch::Cuda::is_available() {
            tch::Cuda::device_count().max(0) as usize
        } else {
            0
        }
    })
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
    fn the_overlap_weight_rises_only_in_the_second_half() {
        let mut p = Params::default().stage1;
        p.steps = 400;
        p.lambda_overlap = 2.0;
        p.overlap_rise = 1.0;
        assert!([0, 200, 300, 400, 900]
            .iter()
            .all(|&it| p.overlap_weight(it) == 2.0));
        p.overlap_rise = 21.0;
        let w: Vec<f64> = (0..=500).map(|it| p.overlap_weight(it)).collect();
        assert!(w[..=200].iter().all(|&v| v == 2.0), "{:?}", &w[..=200]);
        assert!(w.windows(2).all(|v| v[1] >= v[0]));
        assert!((w[300] - 2.0 * (1.0 + 20.0 * 0.25)).abs() < 1e-9, "{}", w[300]);
        assert!((w[400] - 42.0).abs() < 1e-9 && (w[500] - 42.0).abs() < 1e-9);
        let e = Params::from_toml_str("[stage1]\noverlap_rise = 0.5\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("overlap_rise"), "{e}");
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

    /// The messages `validate` gave before it read the table.
    #[test]
    fn messages_are_unchanged() {
        type Edit = fn(&mut Params);
        let cases: Vec<(Edit, &str)> = vec![
            (
                |p| p.layout.letter_spacing = -1.0,
                "layout.letter_spacing: must be zero or more, got -1",
            ),
            (
                |p| p.layout.line_spacing = 5.0,
                "layout.line_spacing: must be between 0.5 and 4, got 5",
            ),
            (
                |p| p.layout.max_letters = 0,
                "layout.max_letters: must be between 1 and 200, got 0",
            ),
            (
                |p| p.stage1.steps = 0,
                "stage1.steps: must be between 1 and 1000000, got 0",
            ),
            (
                |p| p.stage1.border_band = 30,
                "stage1.border_band: must be between 0 and 24, got 30",
            ),
            (
                |p| p.stage1.t_min = 0.99,
                "stage1.t_min: must be between 0.001 and 0.98, got 0.99",
            ),
            (
                |p| p.stage1.w_sem = f64::NAN,
                "stage1.w_sem: must be zero or more, got NaN",
            ),
            (
                |p| p.prior.temperature = 0.0,
                "prior.temperature: must be a positive number, got 0",
            ),
            (
                |p| p.prior.exclude = vec![" ".into()],
                "prior.exclude: has an empty silhouette id",
            ),
            (
                |p| p.stage2.radius_factors.clear(),
                "stage2.radius_factors: needs at least one candidate",
            ),
            (
                |p| p.stage2.radius_factors = vec![1.0; 5000],
                "stage2.radius_factors: has 5000 entries, more than the limit of 16 (candidates)",
            ),
            (
                |p| p.stage2.radius_factors = vec![1.0, -2.0],
                "stage2.radius_factors: must be a positive number, got -2",
            ),
            (
                |p| p.export.color = "red".into(),
                "export.color: must be #rrggbb, got \"red\"",
            ),
            (
                |p| p.export.png_size = 8,
                "export.png_size: must be between 16 and 8192, got 8",
            ),
        ];
        for (edit, want) in cases {
            let mut p = Params::default();
            edit(&mut p);
            let e = p.validate().unwrap_err().to_string();
            assert!(e.ends_with(want), "{e:?} does not end with {want:?}");
        }
    }
}

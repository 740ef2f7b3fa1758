//! Stage 2's settings: the `stage2` section of [`Params`] as Stage 2 reads it,
//! made in one place ([`Stage2Config::from_params`]), and the few constants
//! Stage 2 keeps for itself. There is no other source of Stage 2 settings:
//! the product's defaults are `Params::default()`'s.

use crate::error::Result;
use crate::params::Params;

/// Resolution (long side, px) at which the pixel lengths of Stage 2's
/// settings are given; they are scaled by max(width, height) / this, so one
/// config serves every output resolution.
pub(crate) const REFERENCE_SIZE: f32 = 1024.0;
/// Spacing of Voronoi sites along the fitted skeletons (px at
/// [`REFERENCE_SIZE`]): smaller follows the skeletons more closely, and the
/// cost grows as 1 / spacing.
pub(crate) const SITE_SPACING: f32 = 2.0;
/// Lower bound on any candidate radius (px at [`REFERENCE_SIZE`]).
pub(crate) const MIN_RADIUS: f32 = 1.0;
/// Fraction of the mean support offset a joint moves per refinement
/// iteration (`stage2.fit_iterations`), in [0, 1].
pub(crate) const FIT_STEP: f32 = 0.5;
/// Laplacian smoothing of the joints' displacements over the edge graph per
/// refinement iteration, in [0, 1]: 0 moves joints independently, 1 replaces
/// each displacement by its neighbours' mean (keeps strokes from crossing).
pub(crate) const FIT_SMOOTHING: f32 = 0.5;
/// Largest scale change of the affine template fit along any axis (≥ 1): the
/// template is stretched by at most this factor and shrunk by at most its
/// inverse, so a stray support cannot squash a letter flat.
pub(crate) const MAX_FIT_SCALE: f32 = 3.0;
/// Largest distance a joint may move during refinement, away from its
/// affine-fitted position, in multiples of the stroke radius (bounds distortion).
pub(crate) const MAX_JOINT_SHIFT: f32 = 1.0;
/// A glyph smaller than this fraction of Dilate(S_k, r_min) (the letter's
/// thinnest unconstrained rendering) counts as erased and is rescued.
pub(crate) const MIN_GLYPH_FRACTION: f32 = 0.2;

/// Everything Stage 2 reads, in the units and the precision it computes
/// with (f32; lengths in px at `REFERENCE_SIZE`). Made only by
/// [`from_params`](Self::from_params): each field is a `stage2` setting of
/// [`Params`] or one of the constants above, and a config is valid once made.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage2Config {
    /// [`REFERENCE_SIZE`].
    pub(crate) reference_size: f32,
    /// `stage2.band_width`: full width of the protection band C around the
    /// Voronoi separators (px at `reference_size`); 0 disables the Voronoi
    /// band (the one-pixel seam between regions is always kept).
    pub(crate) band_width: f32,
    /// [`SITE_SPACING`].
    pub(crate) site_spacing: f32,
    /// `stage2.radius_factors`: candidate radii as multiples of the letter's
    /// Stage 1 stroke radius; each becomes one candidate glyph G_k(r).
    pub(crate) radius_factors: Vec<f32>,
    /// [`MIN_RADIUS`].
    pub(crate) min_radius: f32,
    /// `stage2.readability_weight`: weight of readability in a candidate's score.
    pub(crate) readability_weight: f32,
    /// `stage2.coverage_weight`: weight of coverage |G_k(r)| / |M_k| in a
    /// candidate's score.
    pub(crate) coverage_weight: f32,
    /// `stage2.fit_iterations`: refinement iterations after the affine fit
    /// (0: affine only).
    pub(crate) fit_iterations: usize,
    /// `stage2.bend`: how far the letters keep Stage 1's bends, in [0, 1].
    pub(crate) bend: f32,
    /// [`FIT_STEP`].
    pub(crate) fit_step: f32,
    /// [`FIT_SMOOTHING`].
    pub(crate) fit_smoothing: f32,
    /// [`MAX_FIT_SCALE`].
    pub(crate) max_fit_scale: f32,
    /// [`MAX_JOINT_SHIFT`].
    pub(crate) max_joint_shift: f32,
    /// [`MIN_GLYPH_FRACTION`].
    pub(crate) min_glyph_fraction: f32,
    /// `stage2.min_glyph_height` as px at `reference_size`: the smallest
    /// extent (longer side of the skeleton's box) of a fallback glyph whose
    /// skeleton collapsed.
    pub(crate) min_glyph_extent: f32,
    /// `stage2.fill`: how far a letter fills its region, in [0, 1] (0: the thin stroke).
    pub(crate) fill: f32,
    /// `stage2.min_gap`: smallest gap between far parts of a letter, multiples
    /// of its stroke radius.
    pub(crate) min_gap: f32,
    /// `stage2.gap_growth`: growth of those gaps with the distance to the nearer part.
    pub(crate) gap_growth: f32,
    /// `stage2.weight_follows_size`: the exponent of a letter's scale (against
    /// the layout's) in its stroke radius.
    pub(crate) weight_follows_size: f32,
    /// `layout.stroke_radius`: the stroke radius in font units, which gives the
    /// layout's scale (input stroke px / this = px per font unit).
    pub(crate) stroke_font_units: f32,
    /// `stage2.crossings`: what happens where two letters' strokes cross.
    pub(crate) crossings: crate::params::Crossings,
}

impl Stage2Config {
    /// Stage 2's settings for `params`: the `stage2` section checked (the
    /// error names the first bad setting, as `Params::validate` does) and
    /// converted to f32, the fractions of the output size it gives as lengths
    /// made px at `REFERENCE_SIZE`, the rest the constants of this module.
    pub fn from_params(params: &Params) -> Result<Self> {
        params.validate_stage2()?;
        let p = &params.stage2;
        Ok(Stage2Config {
            reference_size: REFERENCE_SIZE,
            band_width: p.band_width as f32,
            site_spacing: SITE_SPACING,
            radius_factors: p.radius_factors.iter().map(|v| *v as f32).collect(),
            min_radius: MIN_RADIUS,
            readability_weight: p.readability_weight as f32,
            coverage_weight: p.coverage_weight as f32,
            fit_iterations: p.fit_iterations,
            bend: p.bend as f32,
            fit_step: FIT_STEP,
            fit_smoothing: FIT_SMOOTHING,
            max_fit_scale: MAX_FIT_SCALE,
            max_joint_shift: MAX_JOINT_SHIFT,
            min_glyph_fraction: MIN_GLYPH_FRACTION,
            min_glyph_extent: (p.min_glyph_height * f64::from(REFERENCE_SIZE)) as f32,
            fill: p.fill as f32,
            min_gap: p.min_gap as f32,
            gap_growth: p.gap_growth as f32,
            weight_follows_size: p.weight_follows_size as f32,
            stroke_font_units: params.layout.stroke_radius as f32,
            crossings: p.crossings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_product_defaults_make_stage2_settings() {
        let params = Params::default();
        let c = Stage2Config::from_params(&params).unwrap();
        let p = &params.stage2;
        assert_eq!(c.band_width, p.band_width as f32);
        let factors: Vec<f32> = p.radius_factors.iter().map(|v| *v as f32).collect();
        assert_eq!(c.radius_factors, factors);
        assert_eq!(c.readability_weight, p.readability_weight as f32);
        assert_eq!(c.coverage_weight, p.coverage_weight as f32);
        assert_eq!(c.fit_iterations, p.fit_iterations);
        assert_eq!(c.bend, p.bend as f32);
        assert_eq!(c.fill, p.fill as f32);
        assert_eq!(c.min_gap, p.min_gap as f32);
        assert_eq!(c.gap_growth, p.gap_growth as f32);
        assert_eq!(c.weight_follows_size, p.weight_follows_size as f32);
        assert_eq!(c.stroke_font_units, params.layout.stroke_radius as f32);
        assert_eq!(c.min_glyph_extent, (p.min_glyph_height * 1024.0) as f32);
        assert_eq!(
            (c.reference_size, c.site_spacing, c.min_radius),
            (REFERENCE_SIZE, SITE_SPACING, MIN_RADIUS)
        );
        assert_eq!(
            (
                c.fit_step,
                c.fit_smoothing,
                c.max_fit_scale,
                c.max_joint_shift,
                c.min_glyph_fraction
            ),
            (
                FIT_STEP,
                FIT_SMOOTHING,
                MAX_FIT_SCALE,
                MAX_JOINT_SHIFT,
                MIN_GLYPH_FRACTION
            )
        );
    }

    #[test]
    fn bad_settings_name_their_field() {
        type Edit = fn(&mut Params);
        let cases: Vec<(Edit, &str)> = vec![
            (|p| p.stage2.band_width = f64::NAN, "stage2.band_width"),
            (|p| p.stage2.radius_factors.clear(), "stage2.radius_factors"),
            (
                |p| p.stage2.radius_factors = vec![1.0, -2.0],
                "stage2.radius_factors",
            ),
            (|p| p.stage2.coverage_weight = -1.0, "stage2.coverage_weight"),
            (|p| p.stage2.fill = 1.5, "stage2.fill"),
            (|p| p.stage2.bend = -0.1, "stage2.bend"),
            (|p| p.stage2.fit_iterations = 5000, "stage2.fit_iterations"),
            (
                |p| {
                    p.stage2.readability_weight = 0.0;
                    p.stage2.coverage_weight = 0.0;
                },
                "stage2.readability_weight",
            ),
        ];
        for (edit, field) in cases {
            let mut p = Params::default();
            edit(&mut p);
            let e = Stage2Config::from_params(&p).unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
            assert!(p.validate().is_err(), "{field}: Params::validate agrees");
        }
    }

    #[test]
    fn other_sections_do_not_concern_stage2() {
        let mut p = Params::default();
        p.stage1.steps = 0;
        assert!(Stage2Config::from_params(&p).is_ok());
    }
}

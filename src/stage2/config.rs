//! Stage 2 settings and errors.

use std::fmt;

use crate::params::Stage2Params;

/// Largest accepted output width or height, in pixels.
pub const MAX_SIDE: usize = 8192;

/// Stage 2 settings. Lengths marked "px at `reference_size`" are scaled by
/// max(width, height) / `reference_size`, so one config serves every output
/// resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage2Config {
    /// Resolution (long side, px) at which the px lengths below are given.
    pub reference_size: f32,
    /// Full width of the protection band C around Voronoi separators
    /// (px at `reference_size`); 0 disables the Voronoi band (the one-pixel
    /// seam between regions is always kept).
    pub band_width: f32,
    /// Spacing of Voronoi sites along fitted skeletons (px at `reference_size`).
    /// Smaller follows the skeletons more closely; cost grows as 1/spacing.
    pub site_spacing: f32,
    /// Candidate filling radii as multiples of the letter's Stage 1 stroke
    /// radius; each becomes one candidate glyph G_k(r). Must be non-empty.
    pub radius_factors: Vec<f32>,
    /// Lower bound on any candidate radius (px at `reference_size`).
    pub min_radius: f32,
    /// Weight of readability in a candidate's score.
    pub readability_weight: f32,
    /// Weight of coverage |G_k(r)| / |M_k| in a candidate's score.
    pub coverage_weight: f32,
    /// Local refinement iterations after the affine fit (0: affine only).
    pub fit_iterations: usize,
    /// Fraction of the mean support offset applied to joints per iteration, in [0, 1].
    pub fit_step: f32,
    /// Laplacian smoothing of joint displacements over the edge graph per
    /// iteration, in [0, 1]: 0 moves joints independently, 1 replaces each
    /// displacement by its neighbours' mean (keeps strokes from crossing).
    pub fit_smoothing: f32,
    /// Largest scale change of the affine fit along any axis (>= 1): the
    /// template is stretched by at most this factor and shrunk by at most its inverse.
    pub max_fit_scale: f32,
    /// Largest distance a joint may move during refinement, away from its
    /// affine-fitted position, in multiples of the stroke radius (bounds distortion).
    pub max_joint_shift: f32,
    /// A glyph smaller than this fraction of Dilate(S_k, r_min) (the letter's
    /// thinnest unconstrained rendering) counts as erased, in [0, 1].
    pub min_glyph_fraction: f32,
    /// Minimum extent (longer side of the skeleton's bbox) of a fallback glyph
    /// whose skeleton collapsed (px at `reference_size`).
    pub min_glyph_extent: f32,
    /// Ramer–Douglas–Peucker tolerance for glyph contours (px).
    pub contour_tolerance: f32,
    /// How far a letter fills its region, in [0, 1] (0: the thin stroke).
    pub fill: f32,
    /// Smallest gap between far parts of a letter, multiples of its stroke radius.
    pub min_gap: f32,
    /// Growth of those gaps with the distance to the nearer part.
    pub gap_growth: f32,
}

impl Default for Stage2Config {
    fn default() -> Self {
        Stage2Config {
            reference_size: 1024.0,
            band_width: 3.0,
            site_spacing: 2.0,
            radius_factors: vec![1.0, 1.5, 2.0, 3.0, 4.0, 6.0],
            min_radius: 1.0,
            // Readability leads; coverage decides among readable candidates.
            readability_weight: 1.0,
            coverage_weight: 0.5,
            fit_iterations: 6,
            fit_step: 0.5,
            fit_smoothing: 0.5,
            max_fit_scale: 3.0,
            max_joint_shift: 1.0,
            min_glyph_fraction: 0.2,
            min_glyph_extent: 16.0,
            contour_tolerance: 0.5,
            fill: 0.5,
            min_gap: 2.0,
            gap_growth: 0.5,
        }
    }
}

impl Stage2Config {
    /// The config for the user's Stage 2 settings: their fields, converted to
    /// f32; lengths the params give as fractions of the output size become px
    /// at [`reference_size`](Self::reference_size); every other field keeps
    /// its default.
    pub fn from_params(p: &Stage2Params) -> Self {
        let base = Stage2Config::default();
        Stage2Config {
            band_width: p.band_width as f32,
            radius_factors: p.radius_factors.iter().map(|v| *v as f32).collect(),
            readability_weight: p.readability_weight as f32,
            coverage_weight: p.coverage_weight as f32,
            fit_iterations: p.fit_iterations,
            fill: p.fill as f32,
            min_gap: p.min_gap as f32,
            gap_growth: p.gap_growth as f32,
            min_glyph_extent: (p.min_glyph_height * f64::from(base.reference_size)) as f32,
            ..base
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Stage2Error> {
        let bad = |field: &'static str, reason: &str| {
            Err(Stage2Error::InvalidConfig {
                field,
                reason: reason.to_string(),
            })
        };
        let positive = [
            ("reference_size", self.reference_size),
            ("site_spacing", self.site_spacing),
            ("max_fit_scale", self.max_fit_scale),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, &format!("must be finite and > 0, got {v}"));
            }
        }
        let non_negative = [
            ("band_width", self.band_width),
            ("min_radius", self.min_radius),
            ("readability_weight", self.readability_weight),
            ("coverage_weight", self.coverage_weight),
            ("max_joint_shift", self.max_joint_shift),
            ("min_glyph_extent", self.min_glyph_extent),
            ("contour_tolerance", self.contour_tolerance),
            ("min_gap", self.min_gap),
            ("gap_growth", self.gap_growth),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, &format!("must be finite and >= 0, got {v}"));
            }
        }
        let unit = [
            ("fit_step", self.fit_step),
            ("fit_smoothing", self.fit_smoothing),
            ("min_glyph_fraction", self.min_glyph_fraction),
            ("fill", self.fill),
        ];
        for (field, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return bad(field, &format!("must be in [0, 1], got {v}"));
            }
        }
        if self.max_fit_scale < 1.0 {
            return bad(
                "max_fit_scale",
                &format!("must be >= 1, got {}", self.max_fit_scale),
            );
        }
        if self.readability_weight + self.coverage_weight <= 0.0 {
            return bad(
                "readability_weight",
                "readability_weight and coverage_weight cannot both be 0",
            );
        }
        if self.radius_factors.is_empty() {
            return bad("radius_factors", "needs at least one candidate");
        }
        if let Some(v) = self.radius_factors.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return bad(
                "radius_factors",
                &format!("every factor must be finite and > 0, got {v}"),
            );
        }
        if self.fit_iterations > 1000 {
            return bad(
                "fit_iterations",
                &format!("at most 1000, got {}", self.fit_iterations),
            );
        }
        Ok(())
    }
}

/// Why Stage 2 refused its input.
#[derive(Clone, Debug, PartialEq)]
pub enum Stage2Error {
    /// A config field is NaN, out of range or empty.
    InvalidConfig { field: &'static str, reason: String },
    /// Width or height is 0.
    EmptyImage { width: usize, height: usize },
    /// Width or height exceeds [`MAX_SIDE`].
    TooLarge {
        width: usize,
        height: usize,
        limit: usize,
    },
    /// A buffer's length differs from what the image size asks for.
    SizeMismatch {
        what: String,
        expected: usize,
        got: usize,
    },
    /// The input has no letters.
    NoLetters,
    /// A letter's geometry is unusable (no joints, bad edge, NaN, ...).
    InvalidLetter { letter: usize, reason: String },
}

impl fmt::Display for Stage2Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stage2Error::InvalidConfig { field, reason } => {
                write!(f, "invalid Stage 2 config: {field} {reason}")
            }
            Stage2Error::EmptyImage { width, height } => {
                write!(f, "output image is empty ({width}×{height})")
            }
            Stage2Error::TooLarge { width, height, limit } => {
                write!(
                    f,
                    "output image {width}×{height} is too large: each side must be at most {limit} px"
                )
            }
            Stage2Error::SizeMismatch { what, expected, got } => {
                write!(f, "{what} has {got} values, expected {expected}")
            }
            Stage2Error::NoLetters => write!(f, "no letters to realise"),
            Stage2Error::InvalidLetter { letter, reason } => write!(f, "letter {letter}: {reason}"),
        }
    }
}

impl std::error::Error for Stage2Error {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        assert_eq!(Stage2Config::default().validate(), Ok(()));
    }

    #[test]
    fn from_params_keeps_the_old_mapping() {
        let p = Stage2Params {
            band_width: 2.5,
            radius_factors: vec![1.0, 1.25, 3.0],
            readability_weight: 0.75,
            coverage_weight: 0.1,
            fit_iterations: 3,
            min_glyph_height: 0.016,
            ..Stage2Params::default()
        };
        let c = Stage2Config::from_params(&p);
        // The hand mapping this replaces, field by field.
        let old = Stage2Config {
            band_width: 2.5,
            radius_factors: vec![1.0, 1.25, 3.0],
            readability_weight: 0.75_f64 as f32,
            coverage_weight: 0.1_f64 as f32,
            fit_iterations: 3,
            min_glyph_extent: (0.016 * 1024.0) as f32,
            ..Stage2Config::default()
        };
        assert_eq!(c, old);
        assert_eq!(
            Stage2Config::from_params(&Stage2Params::default()).validate(),
            Ok(())
        );
    }

    #[test]
    fn bad_values_name_their_field() {
        let cases: Vec<(Stage2Config, &str)> = vec![
            (
                Stage2Config {
                    band_width: f32::NAN,
                    ..Default::default()
                },
                "band_width",
            ),
            (
                Stage2Config {
                    site_spacing: 0.0,
                    ..Default::default()
                },
                "site_spacing",
            ),
            (
                Stage2Config {
                    radius_factors: vec![],
                    ..Default::default()
                },
                "radius_factors",
            ),
            (
                Stage2Config {
                    radius_factors: vec![1.0, -2.0],
                    ..Default::default()
                },
                "radius_factors",
            ),
            (
                Stage2Config {
                    fit_step: 1.5,
                    ..Default::default()
                },
                "fit_step",
            ),
            (
                Stage2Config {
                    max_fit_scale: 0.5,
                    ..Default::default()
                },
                "max_fit_scale",
            ),
            (
                Stage2Config {
                    coverage_weight: -1.0,
                    ..Default::default()
                },
                "coverage_weight",
            ),
            (
                Stage2Config {
                    readability_weight: 0.0,
                    coverage_weight: 0.0,
                    ..Default::default()
                },
                "readability_weight",
            ),
        ];
        for (config, field) in cases {
            match config.validate() {
                Err(Stage2Error::InvalidConfig { field: f, reason }) => {
                    assert_eq!(f, field, "{reason}");
                    assert!(!reason.is_empty());
                }
                other => panic!("{field}: expected an error, got {other:?}"),
            }
        }
    }

    #[test]
    fn too_large_names_the_limit() {
        let e = Stage2Error::TooLarge {
            width: 9000,
            height: 10,
            limit: MAX_SIDE,
        };
        assert!(e.to_string().contains("8192"), "{e}");
    }
}

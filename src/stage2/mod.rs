//! Stage 2 — readability-constrained glyph realisation (docs/DESIGN.md §4; paper §4.2).
//!
//! Turns Stage 1's occupancy M and per-letter skeletons back into readable
//! glyphs, per letter k:
//!
//! 1. support = occupied pixels with α_k > 0.5 and its convex hull Π_k (`hull.rs`);
//! 2. the readable template skeleton is fitted into Π_k onto that mass (`fit.rs`);
//! 3. every occupied pixel goes to the nearest fitted skeleton, giving M_k (`regions.rs`);
//! 4. Voronoi separators between different letters' skeletons, thickened, give
//!    the protection band C (`voronoi.rs`);
//! 5. candidate radii (multiples of the letter's stroke: the layout's stroke
//!    times the letter's size against the layout's, `stage2.weight_follows_size`)
//!    are scored by readability and coverage and the glyph is
//!    Ĝ_k = (Dilate(S_k, r_k) ∩ M_k) \ C_k (`radius.rs`); a letter is never erased;
//! 6. glyphs become vector paths (`contour.rs`).
//!
//! Coordinates are output pixels, x right, y down; pixel (x, y) has its centre
//! at (x + 0.5, y + 0.5) (`raster.rs`).
//!
//! ```
//! use kurbo::{Affine, Point};
//! use telligram::{realize_stage2, FontFrame, LetterInput, MaskRect, Params, Readability};
//! use telligram::{Stage2Config, Stage2Input};
//!
//! /// A scorer that finds everything readable.
//! struct Any;
//! impl Readability for Any {
//!     fn probabilities(&self, c: &[MaskRect<'_>], _: &FontFrame, _: char) -> Vec<f32> {
//!         vec![1.0; c.len()]
//!     }
//! }
//!
//! // An "I" (one vertical stroke) in a 64×64 occupancy slab.
//! let (w, h) = (64, 64);
//! let mut occupancy = vec![0.0; w * h];
//! for y in 4..60 {
//!     for x in 26..38 {
//!         occupancy[y * w + x] = 1.0;
//!     }
//! }
//! let joints = vec![Point::new(32.0, 8.0), Point::new(32.0, 56.0)];
//! let letter = LetterInput {
//!     ch: 'I',
//!     joints: joints.clone(),
//!     template: joints,
//!     edges: vec![[0, 1]],
//!     frame: FontFrame { to_pixels: Affine::new([2.3, 0.0, 0.0, 2.3, 22.8, 5.7]), advance: 8.0 },
//!     support: Vec::new(), // rendered from `joints`
//!     stroke_radius: 3.0,
//!     radii: Vec::new(),
//!     pinned: false,
//!     outline: Vec::new(),
//!     curves: kurbo::BezPath::new(),
//! };
//! let input = Stage2Input { width: w, height: h, occupancy, letters: vec![letter] };
//! // The product's Stage 2 settings.
//! let config = Stage2Config::from_params(&Params::default())?;
//! let out = realize_stage2(&input, &config, &Any)?;
//! let glyph = &out.letters[0];
//! assert!(glyph.glyph.area() > 0 && glyph.path.starts_with('M'));
//! assert_eq!(out.max_region_ratio, 1.0);
//! # Ok::<(), telligram::Error>(())
//! ```

mod check;
pub(crate) mod config;
pub(crate) mod contour;
mod fallback;
pub(crate) mod fill;
pub(crate) mod fit;
pub(crate) mod geom;
pub(crate) mod hull;
pub(crate) mod outline;
pub(crate) mod radius;
pub(crate) mod raster;
pub(crate) mod regions;
pub(crate) mod voronoi;

pub(crate) mod pipeline;
mod work;

pub(crate) use config::Stage2Config;
pub(crate) use pipeline::realize;
pub(crate) use radius::CandidateScore;
pub(crate) use raster::BoxMask;

use kurbo::Point;

use crate::readability::FontFrame;

/// One letter as Stage 1 left it, in reading order.
#[derive(Clone, Debug)]
pub struct LetterInput {
    /// The letter.
    pub ch: char,
    /// Stage 1's final (deformed) skeleton joints, output pixels. Used to
    /// render the support when `support` is empty.
    pub joints: Vec<Point>,
    /// The same joints undeformed (the readable letter) placed by the
    /// letter's Stage 1 pose, output pixels; same length as `joints`.
    pub template: Vec<Point>,
    /// Skeleton edges (joint index pairs), shared by `joints` and `template`.
    /// Empty: every joint is a dot.
    pub edges: Vec<[u32; 2]>,
    /// Font units → output pixels for the template placement.
    pub frame: FontFrame,
    /// The letter's soft mask α_k, W·H row-major, or empty: then the support is
    /// rendered from `joints` as capsules of `stroke_radius` (what α_k > 0.5 is).
    pub support: Vec<f32>,
    /// Stage 1 stroke radius, output pixels (finite, >= 0; raised to
    /// `min_radius` where smaller).
    pub stroke_radius: f32,
    /// Each edge's Stage 1 radius as a factor of `stroke_radius` (an outline
    /// font's thick and thin strokes; finite, >= 0, one per edge), or empty:
    /// every edge is `stroke_radius`. The support is drawn so.
    pub radii: Vec<f32>,
    /// Pinned letters were not moved by Stage 1: their template is kept as the
    /// fitted skeleton (no fitting).
    pub pinned: bool,
    /// The outline font's own outline of the letter, font units (`frame`
    /// places it), closed contours as line segments; empty: the letter is
    /// drawn from its skeleton (the Hershey font).
    pub outline: Vec<[Point; 2]>,
    /// The same outline as the font's own lines and Béziers (font units,
    /// `frame` places it; one closed subpath per contour), or empty: the SVG
    /// then traces the letter's pixels. Carried along with the letter's bends,
    /// it is the letter's path wherever the glyph keeps the whole outline.
    pub curves: kurbo::BezPath,
}

/// Everything Stage 2 needs.
#[derive(Clone, Debug)]
pub struct Stage2Input {
    /// Output image size in pixels, each side in 1..=`MAX_OUTPUT_SIZE`.
    pub width: usize,
    /// Output image height in pixels, in the same bounds.
    pub height: usize,
    /// Stage 1 filled occupancy M at output resolution, W·H row-major, in
    /// [0, 1]; occupied means > 0.5 (NaN is unoccupied).
    pub occupancy: Vec<f32>,
    /// The letters, in reading order.
    pub letters: Vec<LetterInput>,
}

/// One realised letter.
#[derive(Clone, Debug)]
pub struct LetterOutput {
    /// The letter.
    pub ch: char,
    /// Fitted skeleton S_k (same joints and edges as the input), output pixels.
    pub fitted_joints: Vec<Point>,
    /// The template frame composed with the fitted affine map (and the
    /// fallback's rescaling, if any): where the letter's em box now sits.
    pub fitted_frame: FontFrame,
    /// Convex hull Π_k of the support, positive shoelace area in image
    /// coordinates (clockwise on screen).
    pub hull: Vec<Point>,
    /// Chosen filling radius r_k of the thin stroke, output pixels.
    pub radius: f32,
    /// How far the glyph fills its region beyond that stroke, in [0, the
    /// requested `fill`] (less where more would read worse or close a counter).
    pub fill: f32,
    /// The scorer's P(ch | glyph) of the glyph kept.
    pub readability: f32,
    /// Every candidate, ascending radius.
    pub candidates: Vec<CandidateScore>,
    /// The glyph Ĝ_k over its own bounding box (never empty while any part
    /// of the letter lies in the image).
    pub glyph: BoxMask,
    /// SVG path data of the glyph (absolute M/L/Q/C/Z, two decimals, output
    /// pixels); fill with `fill-rule` nonzero. An outline font's letter that
    /// keeps its whole outline is the font's own curves carried with its
    /// bends, plus its fill beyond them traced (the two overlap, so evenodd
    /// would open them); any other glyph is its pixels traced into curves.
    pub path: String,
    /// The path is drawn clipped to [`Stage2Output::occupied_path`]: an
    /// outline font's letter drawn from its curves whose outline runs past
    /// the occupied pixels M (the glyph is kept to M).
    pub clipped: bool,
    /// |M_k|: pixels of the letter's region.
    pub region_area: usize,
    /// |Ĝ_k| / Σ_j |Ĝ_j|.
    pub area_ratio: f32,
    /// True when the glyph is the unconstrained fallback Dilate(S_k, r_min).
    pub fallback: bool,
    /// What went wrong for this letter, for the report; empty when nothing did.
    pub warnings: Vec<String>,
}

/// Stage 2's result.
#[derive(Clone, Debug)]
pub struct Stage2Output {
    /// Output image width in pixels (the input's).
    pub width: usize,
    /// Output image height in pixels (the input's).
    pub height: usize,
    /// W·H row-major: the occupied pixels M (`occupied` of the input's occupancy).
    pub occupied: Vec<bool>,
    /// SVG path data of M's outline, what a [`LetterOutput::clipped`] letter
    /// is clipped to (non-zero fill); empty when no letter is clipped.
    pub occupied_path: String,
    /// W·H row-major: −1 background, else the index of the letter owning the pixel.
    pub labels: Vec<i32>,
    /// W·H row-major: the protection band C restricted to occupied pixels
    /// (thickened Voronoi separators plus the one-pixel seam where two regions
    /// meet, which guarantees glyphs of different letters never 4-touch).
    pub band: Vec<bool>,
    /// The realised letters, in the input's order.
    pub letters: Vec<LetterOutput>,
    /// |M|: occupied pixels.
    pub occupied_area: usize,
    /// max_k |M_k| / |M| (0 when nothing is occupied).
    pub max_region_ratio: f32,
    /// Population variance of |M_k| / |M| over the letters.
    pub region_variance: f32,
}

/// The occupied pixels M of an occupancy: > 0.5 (NaN is unoccupied).
pub(crate) fn occupied(occupancy: &[f32]) -> Vec<bool> {
    occupancy.iter().map(|&v| v > 0.5).collect()
}

#[cfg(test)]
mod tests;

//! The contract between Stage 2 and the readability scorer.
//!
//! Stage 2 proposes candidate glyphs for a letter (binary masks at output
//! resolution) and asks a [`Readability`] how well each reads as the intended
//! character. The embedded scorer judges each mask as a reader sees it, in the
//! image frame (upright, cropped to its ink, centred in a square; see
//! `scorer::crop`); the letter's [`FontFrame`] is passed along for scorers
//! that want the glyph's own frame. The em-box metrics below are the skeleton
//! font's, used where glyphs are drawn in their font frame (training data).

use kurbo::Affine;

/// Font-unit metrics of the skeleton font's em box (Hershey Simplex, y down).
pub(crate) const CAP_TOP: f32 = 1.0;
#[expect(dead_code, reason = "the em box's metrics stay written down whole")]
pub(crate) const X_HEIGHT_TOP: f32 = 8.0;
pub(crate) const BASELINE: f32 = 22.0;
pub(crate) const DESCENDER: f32 = 29.0;
/// The square crop in font units: centred on the glyph's box
/// (x = advance / 2, y = `CROP_CENTRE_Y`), side `CROP_SIDE`.
pub(crate) const CROP_CENTRE_Y: f32 = 14.5;
pub(crate) const CROP_SIDE: f32 = 37.0;
/// Side of the scorer's input image in pixels.
pub(crate) const CROP_PX: usize = 32;

/// Where a letter's font frame sits in the output image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FontFrame {
    /// Maps font units to output pixels.
    pub to_pixels: Affine,
    /// The glyph's advance width in font units (its box is x in [0, advance]).
    pub advance: f32,
}

impl FontFrame {
    /// The frame of a letter placed on the canvas by `to_canvas` (font units
    /// to canvas units, [0, 1]²), in an output image `res` pixels square.
    pub fn on_canvas(to_canvas: Affine, res: f64, advance: f32) -> Self {
        FontFrame {
            to_pixels: Affine::new((Affine::scale(res) * to_canvas).as_coeffs()),
            advance,
        }
    }
}

/// A binary mask over a rectangle of the output image.
#[derive(Clone, Debug)]
pub struct MaskRect<'a> {
    /// Left pixel column of the rectangle in the output image.
    pub x0: usize,
    /// Top pixel row of the rectangle.
    pub y0: usize,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major, `width * height`, true = ink.
    pub ink: &'a [bool],
}

/// Scores how well candidate glyphs read as a character.
pub trait Readability {
    /// P(`ch` | glyph) in [0, 1] for each candidate mask of one letter, all
    /// placed by the same `frame`.
    fn probabilities(&self, candidates: &[MaskRect<'_>], frame: &FontFrame, ch: char) -> Vec<f32>;
}

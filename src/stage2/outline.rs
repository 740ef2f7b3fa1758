//! Letters drawn from an outline font's own outline: the font's contours,
//! placed by the letter's fitted frame (font units → output pixels), filled
//! with the non-zero rule and kept inside the letter's region M_k with the
//! protection band removed — the same room a skeleton letter's stroke has.
//! The fill then grows it from there like a thin stroke.

use kurbo::{Affine, Point};

use super::radius::Region;
use super::raster::BoxMask;
use crate::font::outline::fill_nonzero;

/// The outline `segments` (font units) under `to_pixels`, clipped to letter
/// k's room in `region`; cropped to its ink (empty when none is left).
pub(crate) fn outline_glyph(segments: &[[Point; 2]], to_pixels: Affine, region: &Region<'_>) -> BoxMask {
    let rect = region.rect;
    if rect.is_empty() || segments.is_empty() {
        return BoxMask::default();
    }
    let origin = Point::new(rect.x0 as f64, rect.y0 as f64);
    let px: Vec<[Point; 2]> = segments
        .iter()
        .map(|s| s.map(|p| (to_pixels * p - origin).to_point()))
        .collect();
    let (rw, rh) = (rect.width(), rect.height());
    let mut m = BoxMask::empty_over(rect);
    m.ink = fill_nonzero(&px, rw, rh);
    for (j, ink) in m.ink.iter_mut().enumerate() {
        let i = (rect.y0 + j / rw) * region.width + rect.x0 + j % rw;
        *ink = *ink && region.labels[i] == region.letter && !region.band[i];
    }
    m.cropped()
}

/// Half the mean width of a glyph's strokes, pixels: its area over the
/// length of its skeleton, halved (0 for no skeleton).
pub(crate) fn half_width(glyph: &BoxMask, joints: &[Point], segs: &[[usize; 2]]) -> f64 {
    let len: f64 = segs
        .iter()
        .filter_map(|&[a, b]| Some(joints.get(a)?.distance(*joints.get(b)?)))
        .sum();
    if len > 0.0 {
        glyph.area() as f64 / len / 2.0
    } else {
        0.0
    }
}

//! Letters drawn from an outline font's own outline: the font's contours,
//! placed by the letter's fitted frame (font units → output pixels), filled
//! with the non-zero rule and kept inside the letter's region M_k with the
//! protection band removed — the same room a skeleton letter's stroke has.
//! The fill then grows it from there like a thin stroke.

use kurbo::{Affine, Point};

use super::radius::Region;
use super::raster::{BoxMask, PixRect};
use crate::font::outline::fill_nonzero;

/// A letter's whole outline (from [`whole_outline`]) kept to letter k's room
/// in `region` (M_k, the band removed); cropped to its ink (empty when none
/// is left).
pub(crate) fn in_region(whole: &BoxMask, region: &Region<'_>) -> BoxMask {
    let rect = region.rect;
    if rect.is_empty() {
        return BoxMask::default();
    }
    let mut m = BoxMask::empty_over(rect);
    let rw = rect.width();
    for (j, ink) in m.ink.iter_mut().enumerate() {
        let (x, y) = (rect.x0 + j % rw, rect.y0 + j / rw);
        let i = y * region.width + x;
        *ink = whole.contains(x, y) && region.labels[i] == region.letter && !region.band[i];
    }
    m.cropped()
}

/// The whole outline `segments` (font units) under `to_pixels`, filled within
/// `clip` (the image), not kept to any region: [`in_region`] keeps it to the
/// letter's room, and a crossing letter keeps the rest of it where it runs
/// over its neighbours (`stage2.crossings`). Cropped to its ink.
pub(crate) fn whole_outline(segments: &[[Point; 2]], to_pixels: Affine, clip: PixRect) -> BoxMask {
    let mut bbox = PixRect::default();
    let px: Vec<[Point; 2]> = segments.iter().map(|s| s.map(|p| to_pixels * p)).collect();
    for p in px.iter().flatten() {
        if p.x.is_finite() && p.y.is_finite() {
            let x =
                p.x.floor()
                    .clamp(clip.x0 as f64, clip.x1.saturating_sub(1) as f64) as usize;
            let y =
                p.y.floor()
                    .clamp(clip.y0 as f64, clip.y1.saturating_sub(1) as f64) as usize;
            bbox.include(x, y);
        }
    }
    if bbox.is_empty() || clip.is_empty() {
        return BoxMask::default();
    }
    bbox = PixRect {
        x0: bbox.x0,
        y0: bbox.y0,
        x1: (bbox.x1 + 1).min(clip.x1),
        y1: (bbox.y1 + 1).min(clip.y1),
    };
    let origin = Point::new(bbox.x0 as f64, bbox.y0 as f64);
    let local: Vec<[Point; 2]> = px.iter().map(|s| s.map(|p| (p - origin).to_point())).collect();
    let mut m = BoxMask::empty_over(bbox);
    m.ink = fill_nonzero(&local, bbox.width(), bbox.height());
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

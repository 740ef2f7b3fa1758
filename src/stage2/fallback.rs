//! A letter must never be erased.
//!
//! When a letter's selected glyph is empty or tiny next to its own thinnest
//! rendering Dilate(S_k, r_min) (its region was swallowed by neighbours), the
//! glyph becomes that rendering without the region constraint; a collapsed
//! skeleton is first rescaled to a minimum extent. A letter with no support
//! in the occupancy (Stage 1 pushed it out of the figure; not pinned) is
//! always drawn so:
//! the pipeline gives it no region, sets it upright at the word's median size
//! (its Stage 1 pose stretched it for nothing) and moves it wholly inside the
//! image.
//! Unconstrained glyphs are then carved away from the other letters' glyphs
//! (keeping a one-pixel gap) unless carving would make them tiny again, in
//! which case they are drawn over their neighbours and say so.

use kurbo::{Affine, Point};

use super::geom::bounds;
use super::raster::{skeleton_mask, BoxMask, PixRect};
use super::work::Work;
use super::LetterOutput;

/// Thresholds of the rescue, in output pixels.
pub(super) struct Limits {
    /// Smallest candidate radius.
    pub r_min: f64,
    /// A glyph below this fraction of Dilate(S_k, r_min) counts as erased.
    pub min_fraction: f64,
    /// Minimum extent of a rescued skeleton.
    pub min_extent: f64,
}

/// A replacement glyph for one letter.
pub(super) struct Rescue {
    glyph: BoxMask,
    r_min: f64,
    min_fraction: f64,
    /// New skeleton and frame when the skeleton had to be rescaled.
    rescaled: Option<(Vec<Point>, Affine)>,
    /// What the report says of it; `None`: the letter's own warning says it.
    warning: Option<String>,
}

/// Decides whether letter `l`, whose selected glyph has `area` pixels, needs
/// rescuing, and prepares the replacement.
pub(super) fn rescue(l: &Work, area: usize, limits: &Limits, image: PixRect) -> Option<Rescue> {
    let (skeleton, transform, base_frame) = rescue_skeleton(l, limits.min_extent);
    let glyph = skeleton_mask(&skeleton, &l.segs, limits.r_min, image);
    let tiny = area == 0 || (area as f64) < limits.min_fraction * glyph.area() as f64;
    if !tiny {
        return None;
    }
    let warning = format!(
        "glyph {} ({area} px against {} px at the smallest radius); drawn outside its region at radius {:.2}",
        if area == 0 { "was erased" } else { "was tiny" },
        glyph.area(),
        limits.r_min
    );
    let rescaled = (transform != Affine::IDENTITY).then(|| (skeleton, transform * base_frame));
    Some(Rescue {
        glyph,
        r_min: limits.r_min,
        min_fraction: limits.min_fraction,
        rescaled,
        warning: Some(warning),
    })
}

impl Rescue {
    /// The same rescue without its warning (the letter's own says why).
    pub(super) fn quiet(self) -> Self {
        Rescue {
            warning: None,
            ..self
        }
    }
}

/// Installs the rescues into `letters`, carving each away from the glyphs
/// already placed (normal glyphs first, then rescues in reading order).
pub(super) fn apply(letters: &mut [LetterOutput], rescues: Vec<(usize, Rescue)>, w: usize, h: usize) {
    if rescues.is_empty() {
        return;
    }
    let mut owner = vec![-1i32; w * h];
    let rescued: Vec<usize> = rescues.iter().map(|(k, _)| *k).collect();
    for (k, l) in letters.iter().enumerate().filter(|(k, _)| !rescued.contains(k)) {
        paint(&mut owner, w, &l.glyph, k as i32);
    }
    for (k, r) in rescues {
        let Some(out) = letters.get_mut(k) else {
            continue;
        };
        out.warnings.extend(r.warning);
        let carved = carve(&r.glyph, &owner, w, h, k as i32);
        let keep_carved = carved.area() > 0 && carved.area() as f64 >= r.min_fraction * r.glyph.area() as f64;
        out.glyph = if keep_carved {
            carved
        } else {
            if carved.area() < r.glyph.area() {
                out.warnings.push("glyph overlaps its neighbours".to_string());
            }
            r.glyph
        };
        if let Some((joints, frame)) = r.rescaled {
            out.warnings
                .push("skeleton had collapsed; rescaled to the minimum extent".to_string());
            out.fitted_joints = joints;
            out.fitted_frame.to_pixels = frame;
        }
        out.radius = r.r_min as f32;
        out.fill = 0.0;
        out.fallback = true;
        paint(&mut owner, w, &out.glyph, k as i32);
    }
}

fn paint(owner: &mut [i32], w: usize, glyph: &BoxMask, k: i32) {
    for (x, y) in glyph.pixels() {
        owner[y * w + x] = k;
    }
}

/// `glyph` minus pixels that belong to, or 4-touch, another letter's glyph.
fn carve(glyph: &BoxMask, owner: &[i32], w: usize, h: usize, k: i32) -> BoxMask {
    let other = |x: usize, y: usize| {
        let o = owner[y * w + x];
        o >= 0 && o != k
    };
    let mut out = glyph.clone();
    for (i, ink) in out.ink.iter_mut().enumerate() {
        if !*ink {
            continue;
        }
        let (x, y) = (glyph.x0 + i % glyph.width, glyph.y0 + i / glyph.width);
        let touches = other(x, y)
            || (x > 0 && other(x - 1, y))
            || (x + 1 < w && other(x + 1, y))
            || (y > 0 && other(x, y - 1))
            || (y + 1 < h && other(x, y + 1));
        *ink = !touches;
    }
    out.cropped()
}

/// The skeleton a rescue draws: the fitted one, or — when its extent is below
/// `min_extent` — the larger of the fitted and template shapes, centred on the
/// fitted skeleton and scaled up to `min_extent`. Returns the skeleton, the
/// transform applied and the frame that transform acts on.
fn rescue_skeleton(l: &Work, min_extent: f64) -> (Vec<Point>, Affine, Affine) {
    let extent = |pts: &[Point]| bounds(pts).map_or(0.0, |r| r.width().max(r.height()));
    let centre = |pts: &[Point]| bounds(pts).map_or(Point::ZERO, |r| r.center());
    let fitted_extent = extent(&l.joints);
    if fitted_extent >= min_extent {
        return (l.joints.clone(), Affine::IDENTITY, l.frame);
    }
    let c = centre(&l.joints);
    let (src, base, base_frame) = if extent(&l.template) > fitted_extent {
        (
            &l.template,
            Affine::translate(c - centre(&l.template)),
            l.template_frame,
        )
    } else {
        (&l.joints, Affine::IDENTITY, l.frame)
    };
    let src_extent = extent(src);
    let s = if src_extent > 1e-9 && src_extent < min_extent {
        min_extent / src_extent
    } else {
        1.0
    };
    let transform = Affine::scale_about(s, c) * base;
    let skeleton = src.iter().map(|&p| transform * p).collect();
    (skeleton, transform, base_frame)
}

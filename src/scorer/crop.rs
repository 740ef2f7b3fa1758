//! Sampling a glyph mask into the scorer's input the way a reader sees the
//! glyph: upright in the image frame, cropped to its ink, centred in a square
//! of side `(1 + 2 · INK_MARGIN) · max(ink width, ink height)`, sampled to
//! `CROP_PX`×`CROP_PX` grey values.
//!
//! No pose is undone: rotation, stretch and shear stay visible to the scorer,
//! exactly as they are in `letters/NNN_C.png` (which uses the same square, see
//! [`ink_square`]). Each crop pixel is the fraction of its n×n sub-samples
//! (n from 2 to 8, from how many mask pixels one crop pixel covers) that land
//! on ink. Pixel (x, y) of the output image covers [x, x + 1) × [y, y + 1).
//! A mask without ink, or whose `ink` is shorter than `width * height`, reads
//! as paper where data is missing.

use kurbo::Point;

use crate::readability::{MaskRect, CROP_PX};

/// Paper kept on each side of the ink, as a fraction of the ink's longer side.
pub(crate) const INK_MARGIN: f64 = 0.12;

/// The ink's bounding box in image pixels, `[x0, y0, x1, y1)`, if there is ink.
pub(crate) fn ink_bounds(mask: &MaskRect<'_>) -> Option<[usize; 4]> {
    let (w, h) = (mask.width, mask.height);
    let mut b: Option<[usize; 4]> = None;
    for y in 0..h {
        for x in 0..w {
            if mask.ink.get(y * w + x).copied().unwrap_or(false) {
                let e = b.get_or_insert([x, y, x + 1, y + 1]);
                e[0] = e[0].min(x);
                e[1] = e[1].min(y);
                e[2] = e[2].max(x + 1);
                e[3] = e[3].max(y + 1);
            }
        }
    }
    b.map(|[x0, y0, x1, y1]| [x0 + mask.x0, y0 + mask.y0, x1 + mask.x0, y1 + mask.y0])
}

/// The crop square for ink spanning `[x0, x1) × [y0, y1)` (any unit):
/// its centre and side.
pub(crate) fn ink_square(x0: f64, y0: f64, x1: f64, y1: f64) -> (Point, f64) {
    let side = (x1 - x0).max(y1 - y0).max(1e-9) * (1.0 + 2.0 * INK_MARGIN);
    (Point::new((x0 + x1) / 2.0, (y0 + y1) / 2.0), side)
}

/// The `CROP_PX`² crop of `mask` in the image frame, row-major, values in
/// [0, 1] (1 = ink); all paper when the mask has no ink.
pub fn crop_ink(mask: &MaskRect<'_>) -> Vec<f32> {
    let mut out = vec![0.0f32; CROP_PX * CROP_PX];
    let Some([bx0, by0, bx1, by1]) = ink_bounds(mask) else {
        return out;
    };
    let (centre, side) = ink_square(bx0 as f64, by0 as f64, bx1 as f64, by1 as f64);
    let step = side / CROP_PX as f64;
    let n = (step.ceil() as usize).clamp(2, 8);
    let inv_n = 1.0 / n as f64;
    let weight = 1.0 / (n * n) as f32;
    let ox = centre.x - side / 2.0 - mask.x0 as f64;
    let oy = centre.y - side / 2.0 - mask.y0 as f64;
    let (w, h) = (mask.width as f64, mask.height as f64);
    for (j, row) in out.chunks_mut(CROP_PX).enumerate() {
        for (i, px) in row.iter_mut().enumerate() {
            let mut hits = 0u32;
            for sj in 0..n {
                let my = (oy + (j as f64 + (sj as f64 + 0.5) * inv_n) * step).floor();
                if my < 0.0 || my >= h {
                    continue;
                }
                for si in 0..n {
                    let mx = (ox + (i as f64 + (si as f64 + 0.5) * inv_n) * step).floor();
                    if mx < 0.0 || mx >= w {
                        continue;
                    }
                    let idx = my as usize * mask.width + mx as usize;
                    if mask.ink.get(idx).copied().unwrap_or(false) {
                        hits += 1;
                    }
                }
            }
            *px = hits as f32 * weight;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(w: usize, h: usize, ink: &[bool]) -> MaskRect<'_> {
        MaskRect {
            x0: 0,
            y0: 0,
            width: w,
            height: h,
            ink,
        }
    }

    #[test]
    fn empty_and_degenerate_masks_do_not_panic() {
        let ink: Vec<bool> = Vec::new();
        assert!(crop_ink(&rect(0, 0, &ink)).iter().all(|&v| v == 0.0));
        // Claimed size larger than the data, huge offsets.
        let ink = vec![true; 10];
        let m = MaskRect {
            x0: usize::MAX / 4,
            y0: 3,
            width: 100,
            height: 100,
            ink: &ink,
        };
        assert_eq!(crop_ink(&m).len(), CROP_PX * CROP_PX);
        assert!(crop_ink(&rect(100, 100, &ink)).iter().any(|&v| v > 0.0));
    }

    #[test]
    fn ink_is_centred_and_scaled_to_the_square() {
        // A 20×60 bar anywhere in a 200×200 image fills the crop's middle
        // column band: height 60 / (60 · 1.24) of the crop.
        for (ox, oy) in [(10usize, 20usize), (150, 130)] {
            let (w, h) = (200, 200);
            let mut ink = vec![false; w * h];
            for y in oy..oy + 60 {
                for x in ox..ox + 20 {
                    ink[y * w + x] = true;
                }
            }
            let crop = crop_ink(&rect(w, h, &ink));
            let total: f32 = crop.iter().sum();
            let s = CROP_PX as f64 / (60.0 * (1.0 + 2.0 * INK_MARGIN));
            let expected = 20.0 * 60.0 * s * s;
            assert!((total as f64 - expected).abs() < 6.0, "{total} vs {expected}");
            let c = CROP_PX / 2;
            assert!(crop[c * CROP_PX + c] > 0.99);
            assert_eq!(crop[c * CROP_PX + 1], 0.0, "left of the bar is paper");
            assert_eq!(crop[CROP_PX + c], 0.0, "the margin above is paper");
        }
    }

    #[test]
    fn a_rotated_glyph_gives_a_different_crop() {
        // An L and the same L turned a quarter: the crop shows the turn.
        let (w, h) = (64, 64);
        let mut l = vec![false; w * h];
        for y in 10..50 {
            for x in 10..16 {
                l[y * w + x] = true;
            }
        }
        for y in 44..50 {
            for x in 10..40 {
                l[y * w + x] = true;
            }
        }
        let turned: Vec<bool> = (0..w * h).map(|i| l[(i % w) * w + (w - 1 - i / w)]).collect();
        let a = crop_ink(&rect(w, h, &l));
        let b = crop_ink(&rect(w, h, &turned));
        let diff: f32 = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).sum();
        assert!(diff > 100.0, "{diff}");
    }
}

//! Sampling a glyph mask into the scorer's input: a `CROP_PX`×`CROP_PX` grey
//! image of the square of side `CROP_SIDE` font units centred at
//! (advance / 2, `CROP_CENTRE_Y`) in the letter's font frame.
//!
//! Each crop pixel is the fraction of its n×n sub-samples (n from 2 to 8,
//! chosen from how many mask pixels one crop pixel covers) whose font-unit
//! position, mapped through `frame.to_pixels`, lands on ink. Pixel (x, y) of the
//! output image covers [x, x + 1) × [y, y + 1). Positions outside the mask
//! rectangle, and a mask whose `ink` is shorter than `width * height`, read as
//! paper; a degenerate or non-finite frame gives an empty crop.

use crate::readability::{FontFrame, MaskRect, CROP_CENTRE_Y, CROP_PX, CROP_SIDE};

/// Font units per crop pixel.
pub const UNITS_PER_CROP_PX: f64 = CROP_SIDE as f64 / CROP_PX as f64;

/// Font-unit position of the crop square's top-left corner for a glyph of
/// `advance` font units.
pub fn crop_origin(advance: f32) -> [f64; 2] {
    let half = CROP_SIDE as f64 / 2.0;
    [advance as f64 / 2.0 - half, CROP_CENTRE_Y as f64 - half]
}

/// The 32×32 (`CROP_PX`²) crop of `mask` in the font frame `frame`, row-major,
/// values in [0, 1] (1 = ink).
pub fn crop_from_mask(mask: &MaskRect<'_>, frame: &FontFrame) -> Vec<f32> {
    let mut out = vec![0.0f32; CROP_PX * CROP_PX];
    let [a, b, c, d, e, f] = frame.to_pixels;
    if !frame.to_pixels.iter().all(|v| v.is_finite()) || !frame.advance.is_finite() {
        return out;
    }
    let (w, h) = (mask.width, mask.height);
    if w == 0 || h == 0 || mask.ink.is_empty() {
        return out;
    }
    // Output pixels covered by one crop pixel along each axis (geometric mean).
    let px_per_crop_px = (a * d - b * c).abs().sqrt() * UNITS_PER_CROP_PX;
    let n = (px_per_crop_px.ceil() as usize).clamp(2, 8);
    let inv_n = 1.0 / n as f64;
    let weight = 1.0 / (n * n) as f32;
    let [ox, oy] = crop_origin(frame.advance);
    let (x0, y0) = (mask.x0 as f64, mask.y0 as f64);
    for (j, row) in out.chunks_mut(CROP_PX).enumerate() {
        for (i, px) in row.iter_mut().enumerate() {
            let mut hits = 0u32;
            for sj in 0..n {
                let v = oy + (j as f64 + (sj as f64 + 0.5) * inv_n) * UNITS_PER_CROP_PX;
                for si in 0..n {
                    let u = ox + (i as f64 + (si as f64 + 0.5) * inv_n) * UNITS_PER_CROP_PX;
                    let mx = (a * u + c * v + e - x0).floor();
                    let my = (b * u + d * v + f - y0).floor();
                    if mx < 0.0 || my < 0.0 || mx >= w as f64 || my >= h as f64 {
                        continue;
                    }
                    let idx = my as usize * w + mx as usize;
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

    fn frame(scale: f64, advance: f32) -> FontFrame {
        FontFrame {
            to_pixels: [scale, 0.0, 0.0, scale, 10.0, 20.0],
            advance,
        }
    }

    #[test]
    fn empty_and_degenerate_masks_do_not_panic() {
        let ink: Vec<bool> = Vec::new();
        let m = MaskRect {
            x0: 0,
            y0: 0,
            width: 0,
            height: 0,
            ink: &ink,
        };
        assert!(crop_from_mask(&m, &frame(4.0, 20.0)).iter().all(|&v| v == 0.0));
        // Claimed size larger than the data, huge offsets, NaN frame.
        let ink = vec![true; 10];
        let m = MaskRect {
            x0: usize::MAX / 2,
            y0: 3,
            width: 100,
            height: 100,
            ink: &ink,
        };
        assert_eq!(crop_from_mask(&m, &frame(4.0, 20.0)).len(), CROP_PX * CROP_PX);
        let m = MaskRect {
            x0: 0,
            y0: 0,
            width: 100,
            height: 100,
            ink: &ink,
        };
        let _ = crop_from_mask(&m, &frame(4.0, 20.0));
        let nan = FontFrame {
            to_pixels: [f64::NAN; 6],
            advance: 10.0,
        };
        assert!(crop_from_mask(&m, &nan).iter().all(|&v| v == 0.0));
        let zero = FontFrame {
            to_pixels: [0.0; 6],
            advance: 10.0,
        };
        let _ = crop_from_mask(&m, &zero);
    }

    #[test]
    fn full_mask_fills_crop_and_geometry_is_right() {
        // Mask = font-unit rectangle x in [0, 20], y in [1, 22] at 4 px/unit.
        let s = 4.0;
        let (w, h) = (200, 200);
        let mut ink = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let u = (x as f64 + 0.5 - 10.0) / s;
                let v = (y as f64 + 0.5 - 20.0) / s;
                ink[y * w + x] = (0.0..20.0).contains(&u) && (1.0..22.0).contains(&v);
            }
        }
        let m = MaskRect {
            x0: 0,
            y0: 0,
            width: w,
            height: h,
            ink: &ink,
        };
        let crop = crop_from_mask(&m, &frame(s, 20.0));
        let total: f32 = crop.iter().sum();
        let expected = (20.0 * 21.0) / (UNITS_PER_CROP_PX * UNITS_PER_CROP_PX);
        assert!((total as f64 - expected).abs() < 8.0, "{total} vs {expected}");
        // Centre pixel is ink, corners are paper.
        assert!(crop[16 * CROP_PX + 16] > 0.99);
        assert_eq!(crop[0], 0.0);
        // The same glyph seen through a MaskRect that starts at (5, 15), still
        // holding all the ink, gives the same crop.
        let sub: Vec<bool> = (15..h)
            .flat_map(|y| (5..w).map(move |x| (x, y)))
            .map(|(x, y)| ink[y * w + x])
            .collect();
        let m2 = MaskRect {
            x0: 5,
            y0: 15,
            width: w - 5,
            height: h - 15,
            ink: &sub,
        };
        let crop2 = crop_from_mask(&m2, &frame(s, 20.0));
        let diff: f32 = crop.iter().zip(&crop2).map(|(a, b)| (a - b).abs()).sum();
        assert!(diff < 1e-3, "{diff}");
    }
}

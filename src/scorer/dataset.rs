//! Seeded, deterministic generation of labelled crops.
//!
//! Every training batch is a pure function of (seed, batch index), so batches
//! can be produced on several threads and still arrive identical. A sample is:
//!
//! * with probability `p_reject`: "not a character" (empty, blobs, scribbles,
//!   smooth noise, a filled box);
//! * otherwise a uniformly drawn character from the skeleton font (probability
//!   `p_skeleton`, capsule radius uniform in `radius`) or from a uniformly drawn
//!   training font (dilated or eroded by `delta` font units half the time,
//!   coverage threshold in 0.3–0.7);
//! * distorted by a random [`Warp`] unless it is one of the `p_clean` clean ones
//!   (rotation ±25°, shear ±0.35, anisotropic scale up to about 2.8:1, elastic
//!   bending: what calligram letters show and still read);
//! * with probability `p_hard` instead a hard negative of that glyph, labelled
//!   "not a character": turned sideways or stretched past 4:1, counters
//!   closed, inflated into a blob, or broken ([`hard_negative`]);
//! * drawn on a canvas of log-uniform size in `canvas` pixels around its
//!   distorted ink with a random sub-pixel offset, then cropped in the image
//!   frame (upright, to its ink, in a square: [`crop_ink`](super::crop::crop_ink)).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::glyphs::{Glyph, GlyphSet, Pt, Shape};
use super::render::{
    draw_strokes, fill_lines, morph, render_crop, render_mask, warped_bounds, AugmentRanges, Canvas, Style,
    Warp,
};
use super::{CROP_LEN, NUM_CLASSES, REJECT};
use crate::readability::{BASELINE, CAP_TOP, DESCENDER};

/// What the generator draws from.
#[derive(Clone, Debug)]
pub(crate) struct GlyphBank {
    pub(crate) fonts: Vec<GlyphSet>,
    pub(crate) skeleton: GlyphSet,
}

/// Mixture and augmentation settings.
#[derive(Clone, Debug)]
pub struct DataConfig {
    /// Probability of a "not a character" sample (empty, blobs, scribbles, noise, a box).
    pub p_reject: f32,
    /// Hard negatives made from real glyphs (`hard_negative`), labelled "not a character".
    pub p_hard: f32,
    /// Probability that a character is drawn from the skeleton font rather than a training font.
    pub p_skeleton: f32,
    /// Probability that a character is left undistorted.
    pub p_clean: f32,
    /// Skeleton capsule radius range, font units.
    pub radius: (f32, f32),
    /// Outline dilation (> 0) / erosion (< 0) range, font units.
    pub delta: (f32, f32),
    /// Canvas size range in pixels over the (distorted) glyph's ink square.
    pub canvas: (f32, f32),
    /// The distortion's ranges.
    pub ranges: AugmentRanges,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            p_reject: 0.05,
            p_hard: 0.15,
            p_skeleton: 0.35,
            p_clean: 0.15,
            radius: (0.8, 5.0),
            delta: (-0.7, 1.5),
            canvas: (32.0, 128.0),
            ranges: AugmentRanges::default(),
        }
    }
}

/// Crops (`n * CROP_LEN`, row-major) and labels (`n`).
#[derive(Clone, Debug, Default)]
pub(crate) struct Samples {
    pub(crate) crops: Vec<f32>,
    pub(crate) labels: Vec<i64>,
}

impl Samples {
    pub(crate) fn len(&self) -> usize {
        self.labels.len()
    }
    #[expect(dead_code, reason = "`len`'s companion")]
    pub(crate) fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
    fn push(&mut self, crop: Vec<f32>, label: usize) {
        debug_assert_eq!(crop.len(), CROP_LEN);
        self.crops.extend(crop);
        self.labels.push(label as i64);
    }
}

/// The RNG of item `index` of stream `stream` under `seed`.
pub(crate) fn rng_for(seed: u64, stream: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    rng.set_stream(index);
    rng
}

/// Characters whose shape is one bar (their width says nothing).
const THIN: &str = "Il1ij!";
/// Characters that still read (as themselves) turned sideways.
const TURN_SAFE: &str = "0oOxXlI18HNZzsS";

fn random_size<R: Rng>(rng: &mut R, cfg: &DataConfig) -> usize {
    let (lo, hi) = (cfg.canvas.0.max(8.0).ln(), cfg.canvas.1.max(8.0).ln());
    rng.gen_range(lo..=hi.max(lo)).exp().round() as usize
}

/// How a sample is drawn before cropping.
enum Kind {
    /// Readable: within the distortions calligram letters show.
    Readable,
    /// Turned sideways (55–125°) or stretched past 4:1: no longer reads.
    Extreme,
}

/// The random style of one sample.
fn random_style<R: Rng>(rng: &mut R, glyph: &Glyph, cfg: &DataConfig, kind: Kind) -> Style {
    let radius = rng.gen_range(cfg.radius.0..=cfg.radius.1);
    let mut style = Style::clean(radius);
    let clean = matches!(kind, Kind::Readable) && rng.gen::<f32>() < cfg.p_clean;
    if !clean {
        let mut ranges = cfg.ranges.clone();
        if let Kind::Extreme = kind {
            ranges.rotate_deg = 0.0;
        }
        style.warp = Warp::random(rng, glyph.advance, &ranges);
        if let Kind::Extreme = kind {
            let thin = THIN.contains(glyph.ch);
            if TURN_SAFE.contains(glyph.ch) || rng.gen::<bool>() {
                // Stretched past 4:1 (a bar may only be widened).
                let f = rng.gen_range(4.0f32..7.0);
                let (fx, fy) = if thin || rng.gen::<bool>() {
                    (f.sqrt(), 1.0 / f.sqrt())
                } else {
                    (1.0 / f.sqrt(), f.sqrt())
                };
                let a = style.warp.a;
                style.warp.a = [a[0] * fx, a[1] * fy, a[2] * fx, a[3] * fy];
            } else {
                let th =
                    rng.gen_range(55.0f32..125.0).to_radians() * if rng.gen::<bool>() { 1.0 } else { -1.0 };
                let (s, c) = th.sin_cos();
                let a = style.warp.a;
                style.warp.a = [
                    c * a[0] - s * a[2],
                    c * a[1] - s * a[3],
                    s * a[0] + c * a[2],
                    s * a[1] + c * a[3],
                ];
            }
        }
        if matches!(glyph.shape, Shape::Filled(_)) {
            style.threshold = rng.gen_range(0.3..0.7);
            if rng.gen::<bool>() {
                style.delta = rng.gen_range(cfg.delta.0..=cfg.delta.1);
            }
        }
    }
    style
}

/// `glyph` drawn with `style` on a canvas around its warped box, `size` px.
fn draw<R: Rng>(rng: &mut R, glyph: &Glyph, style: &Style, size: usize) -> (Vec<bool>, Canvas) {
    let pad = match glyph.shape {
        Shape::Strokes(_) => style.radius,
        Shape::Filled(_) => style.delta.max(0.0),
    };
    let (lo, hi) = warped_bounds(glyph, &style.warp, pad + 0.5);
    let canvas = Canvas::around(lo, hi, size, [rng.gen_range(0.0..1.0), rng.gen_range(0.0..1.0)]);
    (render_mask(glyph, style, &canvas), canvas)
}

/// One augmented, readable crop of `glyph`.
pub(crate) fn augmented_crop<R: Rng>(rng: &mut R, glyph: &Glyph, cfg: &DataConfig) -> Vec<f32> {
    let style = random_style(rng, glyph, cfg, Kind::Readable);
    let size = random_size(rng, cfg);
    let (ink, canvas) = draw(rng, glyph, &style, size);
    canvas.crop(&ink)
}

/// A hard negative made from a real glyph: turned sideways or over-stretched,
/// counters closed, inflated into a blob, or with a stroke broken away.
/// `None` when the glyph cannot give the drawn kind (no counter to close).
pub(crate) fn hard_negative<R: Rng>(rng: &mut R, glyph: &Glyph, cfg: &DataConfig) -> Option<Vec<f32>> {
    let which = rng.gen_range(0..10);
    let kind = if which < 4 { Kind::Extreme } else { Kind::Readable };
    let style = random_style(rng, glyph, cfg, kind);
    let size = random_size(rng, cfg);
    let (mut ink, canvas) = draw(rng, glyph, &style, size);
    let n = canvas.size;
    let area = |m: &[bool]| m.iter().filter(|&&b| b).count();
    match which {
        0..=3 => {}
        4..=6 => {
            // Closed counters: the glyph with its holes filled.
            let filled = crate::flood::fill_holes(&ink, n, n);
            if (area(&filled) as f64) < 1.15 * area(&ink) as f64 {
                return None;
            }
            ink = filled;
        }
        7 | 8 => {
            // A blob: inflated until strokes merge, holes filled.
            if THIN.contains(glyph.ch) {
                return None;
            }
            let grow = rng.gen_range(3.5f32..7.0) * canvas.scale as f32;
            ink = crate::flood::fill_holes(&morph(&ink, n, grow), n, n);
        }
        _ => {
            // Broken: a third or more of the ink cut away by discs.
            let before = area(&ink);
            let pts: Vec<usize> = (0..ink.len()).filter(|&i| ink[i]).collect();
            if pts.is_empty() {
                return None;
            }
            let r = rng.gen_range(0.2f32..0.32) * n as f32;
            for _ in 0..2 {
                let c = pts[rng.gen_range(0..pts.len())];
                let (cx, cy) = ((c % n) as f32, (c / n) as f32);
                for (i, v) in ink.iter_mut().enumerate() {
                    let (dx, dy) = ((i % n) as f32 - cx, (i / n) as f32 - cy);
                    if dx * dx + dy * dy <= r * r {
                        *v = false;
                    }
                }
            }
            if area(&ink) * 3 > before * 2 {
                return None;
            }
        }
    }
    Some(canvas.crop(&ink))
}

fn ellipse(c: Pt, r: Pt, rot: f32) -> Vec<[Pt; 2]> {
    let (s, co) = rot.sin_cos();
    let pts: Vec<Pt> = (0..32)
        .map(|k| {
            let t = k as f32 / 32.0 * std::f32::consts::TAU;
            let (x, y) = (r[0] * t.cos(), r[1] * t.sin());
            [c[0] + co * x - s * y, c[1] + s * x + co * y]
        })
        .collect();
    (0..32).map(|k| [pts[k], pts[(k + 1) % 32]]).collect()
}

/// One "not a character" crop.
pub(crate) fn reject_crop<R: Rng>(rng: &mut R, cfg: &DataConfig) -> Vec<f32> {
    let advance = rng.gen_range(10.0f32..26.0);
    let canvas = Canvas::new(
        random_size(rng, cfg),
        advance,
        [rng.gen_range(0.0..1.0), rng.gen_range(0.0..1.0)],
    );
    let n = canvas.size;
    let id = Warp::identity();
    let centre = [advance / 2.0, (CAP_TOP + BASELINE) / 2.0];
    let mut ink = vec![false; n * n];
    match rng.gen_range(0..10) {
        0 => {} // empty
        1..=3 => {
            // Blobs.
            let mut lines = Vec::new();
            for _ in 0..rng.gen_range(1..=3) {
                let c = [
                    centre[0] + rng.gen_range(-4.0..4.0),
                    centre[1] + rng.gen_range(-5.0..5.0),
                ];
                let r = [rng.gen_range(4.0..13.0), rng.gen_range(4.0..13.0)];
                lines.extend(ellipse(c, r, rng.gen_range(0.0..3.2)));
            }
            ink = fill_lines(&lines, &id, &canvas, 0.5);
        }
        4..=6 => {
            // Scribbles: many random strokes.
            let strokes: Vec<Vec<Pt>> = (0..rng.gen_range(5..=9))
                .map(|_| {
                    (0..rng.gen_range(2..=4))
                        .map(|_| {
                            [
                                rng.gen_range(-2.0..advance + 2.0),
                                rng.gen_range(CAP_TOP - 2.0..DESCENDER),
                            ]
                        })
                        .collect()
                })
                .collect();
            draw_strokes(&strokes, rng.gen_range(0.8..3.0), &id, &canvas, &mut ink);
        }
        7 | 8 => {
            // Smooth noise.
            let waves: Vec<(f32, f32, f32)> = (0..4)
                .map(|_| {
                    let k = std::f32::consts::TAU / rng.gen_range(4.0f32..12.0);
                    let d = rng.gen_range(0.0f32..std::f32::consts::TAU);
                    (
                        k * d.cos(),
                        k * d.sin(),
                        rng.gen_range(0.0..std::f32::consts::TAU),
                    )
                })
                .collect();
            let thr = rng.gen_range(-0.8f32..0.8);
            for (i, v) in ink.iter_mut().enumerate() {
                let u = canvas.origin[0] as f32 + (i % n) as f32 / canvas.scale as f32;
                let w = canvas.origin[1] as f32 + (i / n) as f32 / canvas.scale as f32;
                let f: f32 = waves
                    .iter()
                    .map(|(kx, ky, ph)| (kx * u + ky * w + ph).sin())
                    .sum();
                *v = f > thr;
            }
        }
        _ => {
            // A filled box around the glyph area.
            let (x0, x1) = (rng.gen_range(-3.0..3.0), advance + rng.gen_range(-3.0..3.0));
            let (y0, y1) = (rng.gen_range(-2.0..6.0), rng.gen_range(18.0..30.0));
            let b = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
            let lines: Vec<[Pt; 2]> = (0..4).map(|k| [b[k], b[(k + 1) % 4]]).collect();
            ink = fill_lines(&lines, &id, &canvas, 0.5);
        }
    }
    canvas.crop(&ink)
}

/// Training batch `index` of stream `seed`: `size` samples.
pub(crate) fn batch(bank: &GlyphBank, cfg: &DataConfig, seed: u64, index: u64, size: usize) -> Samples {
    let mut rng = rng_for(seed, 1, index);
    let mut out = Samples::default();
    for _ in 0..size {
        if rng.gen::<f32>() < cfg.p_reject || bank.fonts.is_empty() && bank.skeleton.glyphs.is_empty() {
            let crop = reject_crop(&mut rng, cfg);
            out.push(crop, REJECT);
            continue;
        }
        let class = rng.gen_range(0..NUM_CLASSES);
        let use_skeleton = bank.fonts.is_empty() || rng.gen::<f32>() < cfg.p_skeleton;
        let set = if use_skeleton {
            &bank.skeleton
        } else {
            &bank.fonts[rng.gen_range(0..bank.fonts.len())]
        };
        match set.glyphs.get(class) {
            Some(g) => {
                if rng.gen::<f32>() < cfg.p_hard {
                    if let Some(crop) = hard_negative(&mut rng, g, cfg) {
                        out.push(crop, REJECT);
                        continue;
                    }
                }
                let crop = augmented_crop(&mut rng, g, cfg);
                out.push(crop, class);
            }
            None => {
                let crop = reject_crop(&mut rng, cfg);
                out.push(crop, REJECT);
            }
        }
    }
    out
}

/// Clean crops of every glyph of `sets` (skeletons at `radius`) on a canvas of
/// `canvas` pixels (128 ≈ 3.5 px per font unit).
pub(crate) fn clean_set(sets: &[GlyphSet], radius: f32, canvas: usize) -> Samples {
    let mut out = Samples::default();
    for set in sets {
        for (class, g) in set.glyphs.iter().enumerate() {
            let c = Canvas::new(canvas, g.advance, [0.0, 0.0]);
            out.push(render_crop(g, &Style::clean(radius), &c), class);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scorer::glyphs::parse_skeleton;

    #[test]
    fn batches_are_deterministic_and_labelled() {
        let json = std::fs::read_to_string(crate::scorer::DEFAULT_SKELETON_FONT).expect("skeleton");
        let bank = GlyphBank {
            fonts: Vec::new(),
            skeleton: parse_skeleton(&json).expect("parse"),
        };
        let cfg = DataConfig {
            p_reject: 0.3,
            ..Default::default()
        };
        let a = batch(&bank, &cfg, 7, 3, 64);
        let b = batch(&bank, &cfg, 7, 3, 64);
        let c = batch(&bank, &cfg, 7, 4, 64);
        assert_eq!(a.crops, b.crops);
        assert_eq!(a.labels, b.labels);
        assert_ne!(a.crops, c.crops);
        assert_eq!(a.crops.len(), 64 * CROP_LEN);
        assert!(a.labels.iter().all(|&l| (0..=REJECT as i64).contains(&l)));
        assert!(a.crops.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}

//! Readability inside Stage 1 (the paper's stated future work): each letter
//! is rendered alone into the scorer's image-frame crop — upright, cropped to
//! its ink, centred in a square, exactly as Stage 2's glyphs and
//! `letters/NNN_C.png` are judged — and the trained scorer's
//! −log P(letter | crop) is back-propagated through the network and the fused
//! renderer to the letter's joints.
//!
//! The crop square is treated as fixed for the gradient (where the letter is
//! does not matter, only how it looks) and is jittered a little at every
//! evaluation (scale and shift), so the optimiser cannot tune the letter to one
//! exact sampling grid of the scorer: an honest term, not a bigger weight.
//! The term runs every `read_every` iterations; in between its last joint
//! gradients are reused.

use kurbo::{Point, Vec2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::render_fused::{self, Canvas, LetterGeom, Render};
use crate::error::{Error, Result};
use crate::readability::CROP_PX;
use crate::scorer::crop::ink_square;
use crate::scorer::Scorer;

/// Relative jitter of the crop square per evaluation (side and centre).
const JITTER: f64 = 0.06;
/// Edge softness of the crop render, crop pixels (about one pixel of anti-aliasing).
const CROP_SOFTNESS: f32 = 0.5;

/// The crop of one letter: where its square lies in the semantic image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CropFrame {
    /// Top-left corner of the square, semantic pixels.
    pub(crate) origin: Point,
    /// Crop pixels per semantic pixel.
    pub(crate) scale: f64,
}

impl CropFrame {
    /// The ink square of a letter drawn from `points` (semantic pixels) with
    /// capsules of `radius`, the same square Stage 2's crops use.
    pub(crate) fn of_letter(points: &[[f32; 2]], radius: f64) -> Option<CropFrame> {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in points {
            for a in 0..2 {
                lo[a] = lo[a].min(f64::from(p[a]) - radius);
                hi[a] = hi[a].max(f64::from(p[a]) + radius);
            }
        }
        if !(lo[0].is_finite() && hi[0].is_finite() && lo[1].is_finite() && hi[1].is_finite()) {
            return None;
        }
        let (c, side) = ink_square(lo[0], lo[1], hi[0], hi[1]);
        Some(CropFrame {
            origin: c - Vec2::splat(side / 2.0),
            scale: CROP_PX as f64 / side,
        })
    }

    /// The same square, scaled about its centre by `1 + ds` and shifted by
    /// `(dx, dy)` of its side.
    fn jittered(self, ds: f64, dx: f64, dy: f64) -> CropFrame {
        let side = CROP_PX as f64 / self.scale;
        let new_side = side * (1.0 + ds);
        let c = Point::new(
            self.origin.x + side / 2.0 + dx * side,
            self.origin.y + side / 2.0 + dy * side,
        );
        CropFrame {
            origin: c - Vec2::splat(new_side / 2.0),
            scale: CROP_PX as f64 / new_side,
        }
    }

    fn to_crop(self, p: [f32; 2]) -> [f32; 2] {
        [
            ((f64::from(p[0]) - self.origin.x) * self.scale) as f32,
            ((f64::from(p[1]) - self.origin.y) * self.scale) as f32,
        ]
    }
}

/// One letter to judge: its character, semantic-pixel joints and edges.
pub struct LetterView<'a> {
    /// The letter.
    pub ch: char,
    /// Its joints, semantic pixels.
    pub points: &'a [[f32; 2]],
    /// Its edges, as pairs of indices into `points`.
    pub edges: &'a [[u32; 2]],
}

/// What one evaluation gives back per letter.
#[derive(Clone, Debug, Default)]
pub struct Judgement {
    /// P(letter | crop), case and skeleton twins counted together; 1 for
    /// characters the scorer does not know.
    pub readability: Vec<f32>,
    /// d(−log P)/d joint, semantic pixels (zeros for unknown characters).
    pub grads: Vec<Vec<[f32; 2]>>,
}

/// One letter's crop: its square and its joints in crop pixels.
struct Placed {
    frame: CropFrame,
    points: Vec<[f32; 2]>,
}

/// Renders every letter into its (jittered) crop: the crops (`[K, 32, 32]`)
/// and where each letter was placed, for the backward pass.
fn render_crops(
    letters: &[LetterView<'_>],
    radius: f64,
    mut rng: Option<ChaCha8Rng>,
    renders: &mut Vec<Render>,
) -> (Vec<f32>, Vec<Placed>) {
    renders.resize_with(letters.len(), Default::default);
    let mut crops = Vec::with_capacity(letters.len() * CROP_PX * CROP_PX);
    let mut placed = Vec::with_capacity(letters.len());
    for (l, render) in letters.iter().zip(renders.iter_mut()) {
        let mut frame = CropFrame::of_letter(l.points, radius).unwrap_or(CropFrame {
            origin: Point::ZERO,
            scale: 1.0,
        });
        if let Some(r) = rng.as_mut() {
            frame = frame.jittered(
                r.gen_range(-JITTER..JITTER),
                r.gen_range(-JITTER..JITTER) / 2.0,
                r.gen_range(-JITTER..JITTER) / 2.0,
            );
        }
        let points: Vec<[f32; 2]> = l.points.iter().map(|&p| frame.to_crop(p)).collect();
        let geom = [LetterGeom {
            points: &points,
            edges: l.edges,
        }];
        render_fused::render_into(&crop_canvas(radius, frame), &geom, render);
        crops.extend_from_slice(render.alpha());
        placed.push(Placed { frame, points });
    }
    (crops, placed)
}

fn crop_canvas(radius: f64, frame: CropFrame) -> Canvas {
    Canvas {
        width: CROP_PX,
        height: CROP_PX,
        radius: (radius * frame.scale) as f32,
        softness: CROP_SOFTNESS,
    }
}

/// Scores `letters` and, when `with_grad`, the gradient of Σ −log P with
/// respect to every joint. `seed` drives the crop jitter (`None`: no jitter).
pub fn judge(
    scorer: &Scorer,
    letters: &[LetterView<'_>],
    radius: f64,
    seed: Option<u64>,
    with_grad: bool,
    renders: &mut Vec<Render>,
) -> Result<Judgement> {
    if letters.is_empty() {
        return Ok(Judgement::default());
    }
    let (crops, placed) = render_crops(letters, radius, seed.map(ChaCha8Rng::seed_from_u64), renders);
    let chars: Vec<char> = letters.iter().map(|l| l.ch).collect();
    let (readability, grad_crops) = scorer
        .readability_and_grad(&crops, &chars, with_grad)
        .map_err(|e| Error::Other(format!("readability term: {e}")))?;
    let mut grads = Vec::with_capacity(letters.len());
    for (k, (l, p)) in letters.iter().zip(&placed).enumerate() {
        let Some(g) = grad_crops.as_ref() else {
            grads.push(vec![[0.0; 2]; l.points.len()]);
            continue;
        };
        let frame = p.frame;
        let geom = [LetterGeom {
            points: &p.points,
            edges: l.edges,
        }];
        let n = CROP_PX * CROP_PX;
        let g_crop = render_fused::backward(
            &crop_canvas(radius, frame),
            &geom,
            &renders[k],
            &g[k * n..(k + 1) * n],
        );
        // p_crop = (p − origin) · scale, so dL/dp = scale · dL/dp_crop.
        let s = frame.scale as f32;
        grads.push(
            g_crop
                .into_iter()
                .next()
                .unwrap_or_default()
                .into_iter()
                .map(|v| [v[0] * s, v[1] * s])
                .collect(),
        );
    }
    Ok(Judgement { readability, grads })
}

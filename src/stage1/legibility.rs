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
    /// Each edge's radius as a factor of the stroke radius (empty: all 1).
    pub radii: &'a [f32],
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

/// One letter's crop: its square, and the letters drawn into it (the letter
/// itself first, then the neighbours whose ink reaches the square) with their
/// joints in crop pixels.
struct Placed {
    frame: CropFrame,
    members: Vec<usize>,
    points: Vec<Vec<[f32; 2]>>,
}

/// Ink box of a letter's capsules, semantic pixels: `[x0, y0, x1, y1]`.
fn ink_box(points: &[[f32; 2]], radius: f64) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for p in points {
        let (x, y) = (f64::from(p[0]), f64::from(p[1]));
        b = [
            b[0].min(x - radius),
            b[1].min(y - radius),
            b[2].max(x + radius),
            b[3].max(y + radius),
        ];
    }
    b
}

/// Renders every letter into its (jittered) crop: the crops (`[K, 32, 32]`)
/// and where each letter was placed, for the backward pass. With a positive
/// `context` a crop also shows the neighbours' ink that falls in the letter's
/// square, each neighbour's α scaled by `context` (the soft union
/// `1 − (1 − α_own) Π (1 − context · α_j)`).
fn render_crops(
    letters: &[LetterView<'_>],
    radius: f64,
    context: f32,
    mut rng: Option<ChaCha8Rng>,
    renders: &mut Vec<Render>,
) -> (Vec<f32>, Vec<Placed>) {
    renders.resize_with(letters.len(), Default::default);
    let n = CROP_PX * CROP_PX;
    let boxes: Vec<[f64; 4]> = if context > 0.0 {
        letters.iter().map(|l| ink_box(l.points, radius)).collect()
    } else {
        Vec::new()
    };
    let mut crops = Vec::with_capacity(letters.len() * n);
    let mut placed = Vec::with_capacity(letters.len());
    for (k, (l, render)) in letters.iter().zip(renders.iter_mut()).enumerate() {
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
        let mut members = vec![k];
        if context > 0.0 {
            let side = CROP_PX as f64 / frame.scale;
            let (x0, y0) = (frame.origin.x, frame.origin.y);
            for (j, b) in boxes.iter().enumerate() {
                if j != k && b[0] < x0 + side && b[2] > x0 && b[1] < y0 + side && b[3] > y0 {
                    members.push(j);
                }
            }
        }
        let points: Vec<Vec<[f32; 2]>> = members
            .iter()
            .map(|&j| letters[j].points.iter().map(|&p| frame.to_crop(p)).collect())
            .collect();
        let geom: Vec<LetterGeom<'_>> = members
            .iter()
            .zip(&points)
            .map(|(&j, pts)| LetterGeom {
                points: pts,
                edges: letters[j].edges,
                radii: letters[j].radii,
            })
            .collect();
        render_fused::render_into(&crop_canvas(radius, frame), &geom, render);
        let alpha = render.alpha();
        if members.len() == 1 {
            crops.extend_from_slice(&alpha[..n]);
        } else {
            for i in 0..n {
                let mut clear = 1.0 - alpha[i];
                for m in 1..members.len() {
                    clear *= 1.0 - context * alpha[m * n + i];
                }
                crops.push(1.0 - clear);
            }
        }
        placed.push(Placed {
            frame,
            members,
            points,
        });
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
/// Each letter is judged alone in its crop; [`judge_in_place`] also shows it
/// its neighbours' ink.
pub fn judge(
    scorer: &Scorer,
    letters: &[LetterView<'_>],
    radius: f64,
    seed: Option<u64>,
    with_grad: bool,
    renders: &mut Vec<Render>,
) -> Result<Judgement> {
    judge_in_place(scorer, letters, radius, 0.0, seed, with_grad, renders)
}

/// [`judge`] with each letter's crop showing its neighbours' ink within the
/// letter's square, each neighbour's opacity scaled by `context` in [0, 1]
/// (0: the letter alone, as [`judge`]; 1: the letter as it stands in the
/// calligram, the way a reader sees it). The gradient then reaches the
/// neighbours too: a stroke of another letter that spoils this one's reading
/// is pushed out of its square.
pub fn judge_in_place(
    scorer: &Scorer,
    letters: &[LetterView<'_>],
    radius: f64,
    context: f64,
    seed: Option<u64>,
    with_grad: bool,
    renders: &mut Vec<Render>,
) -> Result<Judgement> {
    if letters.is_empty() {
        return Ok(Judgement::default());
    }
    let context = if context.is_finite() {
        context.clamp(0.0, 1.0) as f32
    } else {
        0.0
    };
    let (crops, placed) = render_crops(
        letters,
        radius,
        context,
        seed.map(ChaCha8Rng::seed_from_u64),
        renders,
    );
    let chars: Vec<char> = letters.iter().map(|l| l.ch).collect();
    let (readability, grad_crops) = scorer
        .readability_and_grad(&crops, &chars, with_grad)
        .map_err(|e| Error::Other(format!("readability term: {e}")))?;
    let mut grads: Vec<Vec<[f32; 2]>> = letters.iter().map(|l| vec![[0.0; 2]; l.points.len()]).collect();
    let Some(g) = grad_crops.as_ref() else {
        return Ok(Judgement { readability, grads });
    };
    let n = CROP_PX * CROP_PX;
    let mut grad_alpha = Vec::new();
    for (k, p) in placed.iter().enumerate() {
        let g_union = &g[k * n..(k + 1) * n];
        let m = p.members.len();
        grad_alpha.clear();
        if m == 1 {
            grad_alpha.extend_from_slice(g_union);
        } else {
            // d union / d α_i = c_i Π_{j≠i} (1 − c_j α_j), c_own = 1.
            let alpha = renders[k].alpha();
            grad_alpha.resize(m * n, 0.0);
            for i in 0..m {
                let ci = if i == 0 { 1.0 } else { context };
                for px in 0..n {
                    let mut rest = 1.0;
                    for j in (0..m).filter(|&j| j != i) {
                        let cj = if j == 0 { 1.0 } else { context };
                        rest *= 1.0 - cj * alpha[j * n + px];
                    }
                    grad_alpha[i * n + px] = g_union[px] * ci * rest;
                }
            }
        }
        let geom: Vec<LetterGeom<'_>> = p
            .members
            .iter()
            .zip(&p.points)
            .map(|(&j, pts)| LetterGeom {
                points: pts,
                edges: letters[j].edges,
                radii: letters[j].radii,
            })
            .collect();
        let g_crop = render_fused::backward(&crop_canvas(radius, p.frame), &geom, &renders[k], &grad_alpha);
        // p_crop = (p − origin) · scale, so dL/dp = scale · dL/dp_crop.
        let s = p.frame.scale as f32;
        for (&j, gj) in p.members.iter().zip(g_crop) {
            for (a, b) in grads[j].iter_mut().zip(gj) {
                a[0] += b[0] * s;
                a[1] += b[1] * s;
            }
        }
    }
    Ok(Judgement { readability, grads })
}

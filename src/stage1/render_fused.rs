//! Fused soft-capsule renderer with analytic gradients and local support.
//!
//! Each letter is a graph of points joined by edges; every edge is a capsule
//! (a segment thickened by the stroke radius `r`). For a pixel centre `x`,
//! with `d_e(x)` the distance to segment `e`:
//!
//! ```text
//! z_e   = (r - d_e) / s                       softness s > 0
//! φ(z)  = max(softplus(z) - softplus(-C), 0)  C = CUTOFF
//! A_k   = sum_{e in letter k} φ(z_e)
//! α_k   = 1 - exp(-A_k)                       soft union of the letter's capsules
//! ```
//!
//! φ is softplus lowered by its value at `z = -C` (softplus(-10) ≈ 4.5e-5) and
//! clipped there: continuous, with φ' = σ(z) inside, and exactly 0 for
//! `z <= -C`. So a capsule has compact support, its bounding box grown by
//! `r + C·s`, and skipping the pixels outside drops nothing: the cost is
//! proportional to stroke area rather than `edges × pixels`, which is what
//! lets the optimiser call forward + backward every iteration. The libtorch
//! reference renderer computes the same φ densely.
//!
//! Why the product form: `exp(φ(z)) = max((1 + e^z) / (1 + e^-C), 1)`, so the
//! forward pass multiplies `D_k = exp(A_k)` by that per pixel-edge (one exp, no
//! log, no division, and the max is the support test) and inverts once per
//! pixel. `T_k = exp(-A_k) = 1/D_k` is kept for the backward pass, where
//!
//! ```text
//! dL/dz_e = g_k · T_k · σ(z_e),   dz/dd = -1/s,
//! dd/da = (1-t)·(c-x)/d,  dd/db = t·(c-x)/d       c = a + t(b-a), the closest point
//! ```
//!
//! (clamped `t` sends everything to that endpoint; `d == 0` contributes 0, a
//! valid subgradient). Both passes recompute the geometry instead of storing
//! it per pixel-edge, visit only each row's exact support interval, and use a
//! branch-free polynomial `exp` so the inner loops vectorise (AVX2 picked at
//! run time). `render_into_threads` / `backward_into_threads` split the
//! letters between two threads from 8 letters on (fewer do not repay the
//! thread on the 2-core target); each letter is still drawn by one thread
//! into its own buffer, so the result does not depend on the split.
//!
//! Accuracy vs the dense f64 model: |Δα| < 1e-5 (f32 rounding and the
//! polynomial exp; ~1e-6 seen in the tests).
//!
//! Layout: images are row-major, pixel `(i, j)` (column, row) has centre
//! `(i + 0.5, j + 0.5)`, x right, y down; per-letter buffers are stacked
//! letter-major (`K × H × W`).
//!
//! Robustness: edges whose indices are out of range, or whose endpoints are
//! non-finite (NaN/inf) or so large their length overflows, are skipped (they
//! draw nothing and get zero gradient). A zero-length edge is a dot; its
//! gradient goes to its first endpoint (`t = 0`). Geometry outside the image
//! simply touches no pixels. A canvas with non-finite radius or softness not
//! finite and > 0 draws nothing. Buffers whose sizes do not match the canvas
//! are treated as absent (zero gradient), never indexed out of bounds.
//! Needs Rust 1.88+ (`slice::as_chunks`).

use super::simd::avx2_dispatch;
use super::threads::in_parallel;

/// A capsule only affects pixels with `z_e > -CUTOFF`, where its φ is above 0.
/// 10 rather than a larger value keeps the support small (render forward +
/// backward ~25 % faster than 14) while the shift, softplus(-10) ≈ 4.5e-5 of
/// A per capsule, stays far below anything visible in a mask.
pub(crate) const CUTOFF: f32 = 10.0;

/// `softplus(-CUTOFF)`, the amount φ lowers softplus by.
pub(crate) fn tail_shift() -> f64 {
    (-f64::from(CUTOFF)).exp().ln_1p()
}

/// Transmittance below this is flushed to 0 so the backward pass never works
/// on denormals (slow on x86); α is 1 to f32 precision there anyway.
const TINY_TRANSMITTANCE: f32 = 1e-30;

/// Pixels closer than this to a segment get no gradient from it (direction undefined).
const MIN_DIST: f32 = 1e-12;

/// Pixel spans are padded to a multiple of this (one AVX or two SSE vectors),
/// so vectorised loops never fall into a scalar epilogue.
const LANES: usize = 8;

/// One letter: points in pixel coordinates and edges as index pairs into `points`.
#[derive(Clone, Copy, Debug)]
pub struct LetterGeom<'a> {
    /// Joints, pixels.
    pub points: &'a [[f32; 2]],
    /// Edges, as pairs of indices into `points`.
    pub edges: &'a [[u32; 2]],
    /// Each edge's radius as a factor of the canvas's (an outline font's
    /// thick and thin strokes); empty, or an edge past its end: 1.
    pub radii: &'a [f32],
}

/// Image size and stroke parameters shared by all letters (radius and softness in pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Canvas {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Capsule radius, pixels (each letter's edges scale it by their `radii`).
    pub radius: f32,
    /// Width of the capsules' soft edge, pixels (> 0).
    pub softness: f32,
}

impl Canvas {
    fn pixels(&self) -> usize {
        self.width.saturating_mul(self.height)
    }
}

/// Forward result: per-letter masks plus what the backward pass needs.
/// Reuse one value across iterations with `render_into` to avoid reallocating.
#[derive(Clone, Debug, Default)]
pub struct Render {
    /// α_k per pixel, `K × H × W`, letter-major, row-major within a letter.
    alpha: Vec<f32>,
    /// `exp(-A_k)`, same layout as `alpha`.
    transmittance: Vec<f32>,
    /// Per letter, the rows `[first, end)` its capsules reach; outside them
    /// its α is 0 and its T is 1 (kept so from one render to the next, so
    /// only these rows are rewritten).
    rows: Vec<(usize, usize)>,
    /// Pixel-centre x coordinates `i + 0.5`, a load instead of an int→float
    /// conversion in the inner loops.
    col_centres: Vec<f32>,
    /// (width, height, letters) this render was made for.
    dims: (usize, usize, usize),
}

impl Render {
    /// α_k per pixel, `K × H × W`, letter-major, row-major within a letter.
    pub fn alpha(&self) -> &[f32] {
        &self.alpha
    }

    /// The masks, taken out.
    pub fn into_alpha(self) -> Vec<f32> {
        self.alpha
    }

    /// Per letter, the rows `[first, end)` outside which its α is 0.
    pub fn rows(&self) -> &[(usize, usize)] {
        &self.rows
    }

    /// `exp(-A_k)` per pixel, same layout as `alpha`.
    pub fn transmittance(&self) -> &[f32] {
        &self.transmittance
    }
}

/// Per-call constants of the pixel kernel.
#[derive(Clone, Copy)]
struct Kernel {
    radius: f32,
    inv_softness: f32,
    /// How far past its radius a capsule's support reaches, `CUTOFF·s`.
    fringe: f32,
    /// `exp(-softplus(-CUTOFF)) = 1 / (1 + e^-CUTOFF)`.
    tail: f32,
}

impl Kernel {
    /// `None` (nothing is drawn) unless the radius is finite and the softness finite and positive.
    fn new(canvas: &Canvas) -> Option<Self> {
        let (r, s) = (canvas.radius, canvas.softness);
        (r.is_finite() && s.is_finite() && s > 0.0).then(|| Kernel {
            radius: r,
            inv_softness: 1.0 / s,
            fringe: CUTOFF * s,
            tail: (-tail_shift()).exp() as f32,
        })
    }
}

/// Per-edge constants: start point, direction, scaled direction, the unit direction
/// and length for per-row spans, and the clipped row range.
#[derive(Clone, Copy, Debug)]
struct Capsule {
    ax: f32,
    ay: f32,
    ex: f32,
    ey: f32,
    /// `(b - a) / |b - a|²`, so the projection is one dot product.
    px: f32,
    py: f32,
    ux: f32,
    uy: f32,
    len: f32,
    /// This capsule's radius, pixels.
    radius: f32,
    /// Support radius `radius + CUTOFF·s`, inflated a hair so rounding never
    /// drops a pixel that the `z > -CUTOFF` test would keep.
    reach: f32,
    rows: (usize, usize),
}

impl Capsule {
    /// `None` when the edge is unusable (non-finite) or touches no pixel;
    /// `radius` and `fringe` as in [`Kernel`].
    fn new(a: [f32; 2], b: [f32; 2], radius: f32, fringe: f32, width: usize, height: usize) -> Option<Self> {
        if !a.iter().chain(&b).all(|v| v.is_finite()) || !radius.is_finite() {
            return None;
        }
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len2 = ex * ex + ey * ey;
        if !len2.is_finite() {
            return None;
        }
        // A (near) zero-length segment is a point: t = 0 and no side band.
        let (inv_len2, len) = if len2 > f32::MIN_POSITIVE {
            (1.0 / len2, len2.sqrt())
        } else {
            (0.0, 0.0)
        };
        let (ux, uy) = if len > 0.0 {
            (ex / len, ey / len)
        } else {
            (0.0, 0.0)
        };
        let reach = (radius + fringe) * (1.0 + 1e-4) + 1e-3;
        let rows = pixel_range(a[1].min(b[1]) - reach, a[1].max(b[1]) + reach, height);
        let cols = pixel_range(a[0].min(b[0]) - reach, a[0].max(b[0]) + reach, width);
        if cols.0 >= cols.1 || rows.0 >= rows.1 {
            return None;
        }
        Some(Capsule {
            ax: a[0],
            ay: a[1],
            ex,
            ey,
            px: ex * inv_len2,
            py: ey * inv_len2,
            ux,
            uy,
            len,
            radius,
            reach,
            rows,
        })
    }

    /// Closest-point parameter `t` and offset `q = x - c` from the closest point `c`.
    #[inline(always)]
    fn offset(&self, x: f32, y: f32) -> (f32, f32, f32) {
        let (dx, dy) = (x - self.ax, y - self.ay);
        let t = dx * self.px + dy * self.py;
        // Written as selects (maxps/minps); a NaN projection maps to 0, never panics.
        let t = if t > 0.0 { t } else { 0.0 };
        let t = if t < 1.0 { t } else { 1.0 };
        (t, dx - t * self.ex, dy - t * self.ey)
    }

    /// Columns of the row with centre `y` that the support can reach. The
    /// capsule is convex, so its intersection with the row is one interval:
    /// the union of what the two end disks and the side band give. This skips
    /// the box corners (~25% of a short edge's box).
    fn row_span(&self, y: f32, width: usize) -> (usize, usize) {
        let r = self.reach;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (px, py) in [(self.ax, self.ay), (self.ax + self.ex, self.ay + self.ey)] {
            let h2 = r * r - (y - py) * (y - py);
            if h2 > 0.0 {
                let h = h2.sqrt();
                lo = lo.min(px - h);
                hi = hi.max(px + h);
            }
        }
        if self.len > 0.0 {
            // Band: |n·(p-a)| <= r and 0 <= u·(p-a) <= len, with p = (ax + s, y).
            let dy = y - self.ay;
            let across = linear_span(-self.uy, self.ux * dy, -r, r);
            let along = linear_span(self.ux, self.uy * dy, 0.0, self.len);
            let (s0, s1) = (across.0.max(along.0), across.1.min(along.1));
            if s0 <= s1 {
                lo = lo.min(self.ax + s0);
                hi = hi.max(self.ax + s1);
            }
        }
        pad_to_lanes(pixel_range(lo, hi, width), width)
    }
}

/// Interval of `s` with `lo <= c·s + off <= hi` (empty is `(inf, -inf)`).
fn linear_span(c: f32, off: f32, lo: f32, hi: f32) -> (f32, f32) {
    if c.abs() <= f32::MIN_POSITIVE {
        if lo <= off && off <= hi {
            (f32::NEG_INFINITY, f32::INFINITY)
        } else {
            (f32::INFINITY, f32::NEG_INFINITY)
        }
    } else {
        let (s0, s1) = ((lo - off) / c, (hi - off) / c);
        (s0.min(s1), s0.max(s1))
    }
}

/// Half-open range of pixel indices whose centres `i + 0.5` lie in `[lo, hi]`, clipped to `0..n`.
/// Uses truncating casts on clamped non-negative values instead of
/// `ceil`/`floor`, which are libm calls on baseline x86-64 (this runs per row).
fn pixel_range(lo: f32, hi: f32, n: usize) -> (usize, usize) {
    let nf = n as f32;
    // Clamps written as selects map NaN to 0; `as usize` saturates.
    let clip = |v: f32| if v > 0.0 { v.min(nf) } else { 0.0 };
    // First index: ceil(lo - 0.5); end (exclusive): floor(hi - 0.5) + 1 = floor(hi + 0.5).
    let v = clip(lo - 0.5);
    let t = v as usize;
    let first = if (t as f32) < v { t + 1 } else { t };
    let end = (clip(hi + 0.5) as usize).min(n);
    if first < end {
        (first, end)
    } else {
        (0, 0)
    }
}

/// Grows a non-empty span to a multiple of `LANES` inside `0..width`, so the
/// pixel loops run only full vector blocks; the extra pixels fail the
/// `z > -CUTOFF` test and contribute nothing.
fn pad_to_lanes((i0, i1): (usize, usize), width: usize) -> (usize, usize) {
    if i0 >= i1 {
        return (i0, i1);
    }
    let padded = (i1 - i0).div_ceil(LANES) * LANES;
    if padded >= width {
        return (0, width);
    }
    let end = (i0 + padded).min(width);
    (end - padded, end)
}

/// Valid capsules of a letter with their endpoint indices; bad edges are skipped.
fn capsules<'a>(
    canvas: &Canvas,
    kernel: &Kernel,
    letter: &LetterGeom<'a>,
) -> impl Iterator<Item = (usize, usize, Capsule)> + 'a {
    let (width, height) = (canvas.width, canvas.height);
    let (radius, fringe) = (kernel.radius, kernel.fringe);
    let (points, radii) = (letter.points, letter.radii);
    letter.edges.iter().enumerate().filter_map(move |(e, &[ia, ib])| {
        let (ia, ib) = (ia as usize, ib as usize);
        let (a, b) = (points.get(ia)?, points.get(ib)?);
        let r = radius * radii.get(e).copied().unwrap_or(1.0);
        Capsule::new(*a, *b, r, fringe, width, height).map(|cap| (ia, ib, cap))
    })
}

/// Branch-free `e^x` as `2^k · 2^f` (`k = round(x·log2 e)`, `|f| <= 1/2`) with
/// a degree-5 near-minimax polynomial for `2^f` (abs. error 8e-8). Relative
/// error is ~1e-6 for |x| <= 16, the range the kernel uses (z in (-14, r/s]),
/// dominated by rounding `x·log2 e` in f32, and ~4e-6 at the ±80 clamp that
/// keeps the result a normal float (NaN maps to e^-80). Inlined so the pixel
/// loops vectorise, which `f32::exp` (a libm call) prevents.
#[inline(always)]
pub(super) fn fast_exp(x: f32) -> f32 {
    // 1.5·2^23: adding it rounds to an integer held in the low mantissa bits.
    const ROUND: f32 = 12_582_912.0;
    // Selects, not f32::max/min: one maxps/minps each, and NaN becomes -80.
    let x = if x > -80.0 { x } else { -80.0 };
    let x = if x < 80.0 { x } else { 80.0 };
    let u = x * std::f32::consts::LOG2_E;
    let shifted = u + ROUND;
    let f = u - (shifted - ROUND);
    let mut p = 1.339_086_3e-3;
    p = p * f + 9.676_032e-3;
    p = p * f + 5.550_357e-2;
    p = p * f + 2.402_210_7e-1;
    p = p * f + 6.931_472e-1;
    p = p * f + 1.000_000_1;
    // |k| <= 116, so k + 127 is a valid biased exponent.
    let k = shifted.to_bits().wrapping_sub(ROUND.to_bits()) as i32;
    p * f32::from_bits(((k + 127) as u32) << 23)
}

/// Forward pass into fresh buffers. See `render_into`.
pub fn render(canvas: &Canvas, letters: &[LetterGeom]) -> Render {
    let mut out = Render::default();
    render_into(canvas, letters, &mut out);
    out
}

/// Forward pass reusing `out`'s allocations: fills `out.alpha` (`K × H × W`)
/// and the transmittance kept for [`backward_into`].
pub(crate) fn render_into(canvas: &Canvas, letters: &[LetterGeom], out: &mut Render) {
    render_into_threads(canvas, letters, out, 1);
}

/// [`render_into`] with the letters split between up to `threads` (1 or 2)
/// threads by their pixel work; the result is the same bit for bit, since
/// every letter is drawn by one thread into its own buffer.
pub(crate) fn render_into_threads(canvas: &Canvas, letters: &[LetterGeom], out: &mut Render, threads: usize) {
    let hw = canvas.pixels();
    let total = letters.len().saturating_mul(hw);
    let dims = (canvas.width, canvas.height, letters.len());
    if out.dims != dims || out.alpha.len() != total || out.transmittance.len() != total {
        // Another size: every pixel starts blank, with no rows drawn.
        out.transmittance.clear();
        out.transmittance.resize(total, 1.0);
        out.alpha.clear();
        out.alpha.resize(total, 0.0);
        out.rows.clear();
    }
    out.rows.resize(letters.len(), (0, 0));
    out.dims = dims;
    out.col_centres.clear();
    out.col_centres.extend((0..canvas.width).map(|i| i as f32 + 0.5));
    if hw == 0 {
        return;
    }
    let kernel = Kernel::new(canvas);
    let (width, xs) = (canvas.width, &out.col_centres);
    let draw_all =
        |letters: &[LetterGeom], trans: &mut [f32], alpha: &mut [f32], rows: &mut [(usize, usize)]| {
            let buffers = trans.chunks_exact_mut(hw).zip(alpha.chunks_exact_mut(hw));
            for ((letter, (trans, alpha)), rows) in letters.iter().zip(buffers).zip(rows) {
                // Blank the rows the last render drew, then draw this one's.
                let old = rows.0 * width..rows.1 * width;
                trans[old.clone()].fill(1.0);
                alpha[old].fill(0.0);
                *rows = kernel.as_ref().map_or((0, 0), |k| letter_rows(canvas, k, letter));
                let new = rows.0 * width..rows.1 * width;
                // Accumulate D = Π exp(φ) = exp(A) first: no division per
                // pixel-edge, and D only grows, so it cannot go denormal
                // (overflow to inf means α = 1).
                if let Some(kernel) = &kernel {
                    forward_letter(canvas, kernel, letter, trans, xs);
                }
                finish_letter(&mut trans[new.clone()], &mut alpha[new]);
            }
        };
    let m = kernel.map_or(letters.len(), |k| split_point(canvas, &k, letters, threads));
    let (trans_a, trans_b) = out.transmittance.split_at_mut(m * hw);
    let (alpha_a, alpha_b) = out.alpha.split_at_mut(m * hw);
    let (rows_a, rows_b) = out.rows.split_at_mut(m);
    in_parallel(
        m < letters.len(),
        || draw_all(&letters[m..], trans_b, alpha_b, rows_b),
        || draw_all(&letters[..m], trans_a, alpha_a, rows_a),
    );
}

/// The rows `[first, end)` a letter's capsules reach (`(0, 0)`: none).
fn letter_rows(canvas: &Canvas, kernel: &Kernel, letter: &LetterGeom) -> (usize, usize) {
    capsules(canvas, kernel, letter)
        .map(|(_, _, c)| c.rows)
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
        .unwrap_or((0, 0))
}

avx2_dispatch! {
    /// Turns a letter's `D = exp(A)` into `T = 1/D` in place and writes `α = 1 − T`.
    fn finish_letter(trans: &mut [f32], alpha: &mut [f32]) {
        for (tr, a) in trans.iter_mut().zip(alpha.iter_mut()) {
            let t = 1.0 / *tr;
            // Flush tiny T to 0 so the backward pass never multiplies denormals.
            let t = if t < TINY_TRANSMITTANCE { 0.0 } else { t };
            *tr = t;
            *a = 1.0 - t;
        }
    }
}

/// `exp(φ(z)) = max((1 + e^z) · tail, 1)`: 1 outside the support.
#[inline(always)]
fn capsule_factor(cap: &Capsule, k: &Kernel, x: f32, y: f32) -> f32 {
    let (_, qx, qy) = cap.offset(x, y);
    let z = (cap.radius - (qx * qx + qy * qy).sqrt()) * k.inv_softness;
    let f = (1.0 + fast_exp(z)) * k.tail;
    // A select (maxps); also keeps rounding from taking D below 1.
    if f > 1.0 {
        f
    } else {
        1.0
    }
}

avx2_dispatch! {
    /// Multiplies each capsule's `exp(φ(z))` into the letter's `D = exp(A)`.
    fn forward_letter(
        canvas: &Canvas,
        k: &Kernel,
        letter: &LetterGeom,
        dens: &mut [f32],
        xs: &[f32],
    ) {
        let width = canvas.width;
        for (_, _, cap) in capsules(canvas, k, letter) {
            for j in cap.rows.0..cap.rows.1 {
                let y = j as f32 + 0.5;
                let (i0, i1) = cap.row_span(y, width);
                // Equal-length slices and a plain indexed loop: the shape the
                // loop vectoriser reliably handles (no bounds checks, and no
                // scalar epilogue since spans are padded to LANES).
                let n = i1 - i0;
                let d = &mut dens[j * width + i0..][..n];
                let x = &xs[i0..][..n];
                for i in 0..n {
                    d[i] *= capsule_factor(&cap, k, x[i], y);
                }
            }
        }
    }
}

/// Backward pass into fresh buffers. See `backward_into`.
pub fn backward(
    canvas: &Canvas,
    letters: &[LetterGeom],
    fwd: &Render,
    grad_alpha: &[f32],
) -> Vec<Vec<[f32; 2]>> {
    let mut out = Vec::new();
    backward_into(canvas, letters, fwd, grad_alpha, &mut out);
    out
}

/// Backward pass: given `dL/dα` (`K × H × W`, same layout as `alpha`), writes
/// `dL/dp` for every point of every letter into `out` (one `Vec` per letter,
/// same order as its points), reusing `out`'s allocations. If `fwd` was
/// rendered for another canvas size or letter count, or `grad_alpha` has the
/// wrong length, all gradients are zero.
pub(crate) fn backward_into(
    canvas: &Canvas,
    letters: &[LetterGeom],
    fwd: &Render,
    grad_alpha: &[f32],
    out: &mut Vec<Vec<[f32; 2]>>,
) {
    backward_into_threads(canvas, letters, fwd, grad_alpha, out, 1);
}

/// [`backward_into`] split between up to `threads` (1 or 2) threads like
/// [`render_into_threads`]; the same result bit for bit.
pub(crate) fn backward_into_threads(
    canvas: &Canvas,
    letters: &[LetterGeom],
    fwd: &Render,
    grad_alpha: &[f32],
    out: &mut Vec<Vec<[f32; 2]>>,
    threads: usize,
) {
    out.resize_with(letters.len(), Vec::new);
    for (grads, letter) in out.iter_mut().zip(letters) {
        grads.clear();
        grads.resize(letter.points.len(), [0.0; 2]);
    }
    let hw = canvas.pixels();
    let total = letters.len().saturating_mul(hw);
    let consistent = fwd.dims == (canvas.width, canvas.height, letters.len())
        && fwd.transmittance.len() == total
        && grad_alpha.len() == total
        && fwd.col_centres.len() == canvas.width;
    let Some(kernel) = Kernel::new(canvas).filter(|_| consistent && hw > 0) else {
        return;
    };
    let backward_all = |letters: &[LetterGeom], out: &mut [Vec<[f32; 2]>], grad: &[f32], trans: &[f32]| {
        let per_letter = grad.chunks_exact(hw).zip(trans.chunks_exact(hw));
        for ((letter, grads), (grad, trans)) in letters.iter().zip(out.iter_mut()).zip(per_letter) {
            let pixels = LetterPixels {
                grad,
                trans,
                xs: &fwd.col_centres,
            };
            backward_letter(canvas, &kernel, letter, &pixels, grads);
        }
    };
    let m = split_point(canvas, &kernel, letters, threads);
    let (out_a, out_b) = out.split_at_mut(m);
    let (grad_a, grad_b) = grad_alpha.split_at(m * hw);
    let (trans_a, trans_b) = fwd.transmittance.split_at(m * hw);
    in_parallel(
        m < letters.len(),
        || backward_all(&letters[m..], out_b, grad_b, trans_b),
        || backward_all(&letters[..m], out_a, grad_a, trans_a),
    );
}

const MIN_LETTERS_TO_SPLIT: usize = 8;

/// Where to split `letters` between two threads: the first index whose
/// preceding letters hold half the estimated pixel work (capsule support
/// areas); `letters.len()` (all on the calling thread) with one thread.
fn split_point(canvas: &Canvas, kernel: &Kernel, letters: &[LetterGeom], threads: usize) -> usize {
    // Below this many letters a second thread costs more to start than it
    // saves (measured: 5 letters 1.9 → 2.5 ms per iteration, 10 letters 2.7 → 2.4).
    if threads < 2 || letters.len() < MIN_LETTERS_TO_SPLIT {
        return letters.len();
    }
    let work: Vec<f32> = letters
        .iter()
        .map(|l| {
            capsules(canvas, kernel, l)
                .map(|(_, _, c)| (c.len + 2.0 * c.reach) * 2.0 * c.reach)
                .sum()
        })
        .collect();
    let total: f32 = work.iter().sum();
    let mut acc = 0.0;
    for (i, w) in work.iter().enumerate() {
        if acc + w / 2.0 >= total / 2.0 {
            return i.max(1);
        }
        acc += w;
    }
    letters.len()
}

/// One letter's inputs to the backward pass (`dL/dα`, `T`, column centres).
struct LetterPixels<'a> {
    grad: &'a [f32],
    trans: &'a [f32],
    xs: &'a [f32],
}

avx2_dispatch! {
    /// Adds each of the letter's capsules' endpoint gradients into `grads`.
    fn backward_letter(
        canvas: &Canvas,
        k: &Kernel,
        letter: &LetterGeom,
        px: &LetterPixels,
        grads: &mut [[f32; 2]],
    ) {
        for (ia, ib, cap) in capsules(canvas, k, letter) {
            let [da, db] = edge_gradient(&cap, k, px, canvas.width);
            // Indices were validated by `capsules`; `get_mut` keeps this panic-free regardless.
            for (i, d) in [(ia, da), (ib, db)] {
                if let Some(p) = grads.get_mut(i) {
                    p[0] += d[0];
                    p[1] += d[1];
                }
            }
        }
    }
}

/// Gradient of L w.r.t. one capsule's endpoints `[dL/da, dL/db]`.
///
/// Per pixel, `w = g·T·σ(z)/d` and `dL/dc = w·q/s` with `q = x - c`; splitting
/// by `(1-t, t)` needs only the sums `Σ w·q` and `Σ w·t·q`. They are kept in
/// `LANES` independent accumulators per sum (lane = pixel offset in its row
/// span mod `LANES`), registers rather than memory, and reduced once per edge;
/// the order is fixed, so the result does not depend on the thread.
#[inline(always)]
fn edge_gradient(cap: &Capsule, k: &Kernel, px: &LetterPixels, width: usize) -> [[f32; 2]; 2] {
    let mut acc = [[0.0f32; LANES]; 4];
    for j in cap.rows.0..cap.rows.1 {
        let y = j as f32 + 0.5;
        let (i0, i1) = cap.row_span(y, width);
        if i0 >= i1 {
            continue;
        }
        let n = i1 - i0;
        let g = &px.grad[j * width + i0..][..n];
        let tr = &px.trans[j * width + i0..][..n];
        let x = &px.xs[i0..][..n];
        let (gc, g_rest) = g.as_chunks::<LANES>();
        let (tc, t_rest) = tr.as_chunks::<LANES>();
        let (xc, x_rest) = x.as_chunks::<LANES>();
        for ((g, tr), x) in gc.iter().zip(tc).zip(xc) {
            for l in 0..LANES {
                let (px, py, t) = pixel_weight(cap, k, x[l], y, g[l] * tr[l]);
                acc[0][l] += px;
                acc[1][l] += py;
                acc[2][l] += t * px;
                acc[3][l] += t * py;
            }
        }
        // Only a span as wide as a canvas whose width is not a multiple of
        // LANES has a remainder.
        for (l, ((g, tr), x)) in g_rest.iter().zip(t_rest).zip(x_rest).enumerate() {
            let (px, py, t) = pixel_weight(cap, k, *x, y, g * tr);
            acc[0][l] += px;
            acc[1][l] += py;
            acc[2][l] += t * px;
            acc[3][l] += t * py;
        }
    }
    let s = acc.map(|a| a.iter().sum::<f32>());
    let inv_s = k.inv_softness;
    [
        [(s[0] - s[2]) * inv_s, (s[1] - s[3]) * inv_s],
        [s[2] * inv_s, s[3] * inv_s],
    ]
}

/// Returns `(w·qx, w·qy, t)` with `w = g·T·σ(z)/d`, or zero weight outside
/// the support or on the segment itself.
#[inline(always)]
fn pixel_weight(cap: &Capsule, k: &Kernel, x: f32, y: f32, grad_trans: f32) -> (f32, f32, f32) {
    let (t, qx, qy) = cap.offset(x, y);
    let d = (qx * qx + qy * qy).sqrt();
    let z = (cap.radius - d) * k.inv_softness;
    // σ(z) = e^z / (1 + e^z): accurate for small σ, where 1 - 1/(1+e^z) would cancel.
    let e = fast_exp(z);
    let w = if z > -CUTOFF && d > MIN_DIST {
        grad_trans * e / ((1.0 + e) * d)
    } else {
        0.0
    };
    (w * qx, w * qy, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny xorshift64* RNG so tests need no crates.
    struct Rng(u64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        /// Uniform in [lo, hi).
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            let u = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
            lo + (hi - lo) * u
        }
    }

    fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
        assert!(
            (a - b).abs() <= tol,
            "{what}: {a} vs {b} (diff {}, tol {tol})",
            (a - b).abs()
        );
    }

    /// Owned letter data; `geom()` borrows it as the renderer's input type.
    struct Letter {
        points: Vec<[f32; 2]>,
        edges: Vec<[u32; 2]>,
        /// Per-edge radius factors (empty: all 1).
        radii: Vec<f32>,
    }

    fn geoms(letters: &[Letter]) -> Vec<LetterGeom<'_>> {
        letters
            .iter()
            .map(|l| LetterGeom {
                points: &l.points,
                edges: &l.edges,
                radii: &l.radii,
            })
            .collect()
    }

    /// About every other letter has its own radius factor per edge (an
    /// outline font's thick and thin strokes); the rest none (the canvas's).
    fn some_radii(rng: &mut Rng, edges: usize) -> Vec<f32> {
        if rng.next_u64().is_multiple_of(2) {
            (0..edges).map(|_| rng.range(0.5, 1.8)).collect()
        } else {
            Vec::new()
        }
    }

    /// Letter-like random graphs: a random-walk polyline plus a few chords.
    fn random_letters(rng: &mut Rng, k: usize, n_points: usize, w: f32, h: f32) -> Vec<Letter> {
        (0..k)
            .map(|_| {
                let mut p = [rng.range(0.2 * w, 0.8 * w), rng.range(0.2 * h, 0.8 * h)];
                let mut points = Vec::new();
                for _ in 0..n_points {
                    points.push(p);
                    p[0] = (p[0] + rng.range(-4.0, 4.0)).clamp(-3.0, w + 3.0);
                    p[1] = (p[1] + rng.range(-4.0, 4.0)).clamp(-3.0, h + 3.0);
                }
                let n = n_points as u32;
                let mut edges: Vec<[u32; 2]> = (1..n).map(|i| [i - 1, i]).collect();
                for _ in 0..n_points / 5 {
                    let a = (rng.next_u64() % n as u64) as u32;
                    let b = (rng.next_u64() % n as u64) as u32;
                    edges.push([a, b]);
                }
                let radii = some_radii(rng, edges.len());
                Letter { points, edges, radii }
            })
            .collect()
    }

    /// Smallest distance from any pixel centre to segment a-b.
    fn min_centre_dist(a: [f32; 2], b: [f32; 2]) -> f64 {
        let (lo_x, hi_x) = (
            a[0].min(b[0]).floor() as i32 - 1,
            a[0].max(b[0]).ceil() as i32 + 1,
        );
        let (lo_y, hi_y) = (
            a[1].min(b[1]).floor() as i32 - 1,
            a[1].max(b[1]).ceil() as i32 + 1,
        );
        let mut best = f64::INFINITY;
        for j in lo_y..=hi_y {
            for i in lo_x..=hi_x {
                best = best.min(seg_dist64([i as f64 + 0.5, j as f64 + 0.5], a, b));
            }
        }
        best
    }

    /// Random-walk letters whose segments keep `margin` px from every pixel
    /// centre, so finite differences never straddle the d = 0 kink.
    fn clean_letters(rng: &mut Rng, k: usize, n_points: usize, w: f32, h: f32, margin: f64) -> Vec<Letter> {
        (0..k)
            .map(|_| {
                let mut points = vec![[rng.range(0.3 * w, 0.7 * w), rng.range(0.3 * h, 0.7 * h)]];
                while points.len() < n_points {
                    let p = points[points.len() - 1];
                    let q = [p[0] + rng.range(-4.0, 4.0), p[1] + rng.range(-4.0, 4.0)];
                    if min_centre_dist(p, q) > margin {
                        points.push(q);
                    }
                }
                let n = n_points as u32;
                let mut edges: Vec<[u32; 2]> = (1..n).map(|i| [i - 1, i]).collect();
                while edges.len() < n_points + 1 {
                    let a = (rng.next_u64() % n as u64) as u32;
                    let b = (rng.next_u64() % n as u64) as u32;
                    if min_centre_dist(points[a as usize], points[b as usize]) > margin {
                        edges.push([a, b]);
                    }
                }
                let radii = some_radii(rng, edges.len());
                Letter { points, edges, radii }
            })
            .collect()
    }

    fn softplus64(z: f64) -> f64 {
        z.max(0.0) + (-z.abs()).exp().ln_1p()
    }

    fn seg_dist64(x: [f64; 2], a: [f32; 2], b: [f32; 2]) -> f64 {
        let (ax, ay) = (a[0] as f64, a[1] as f64);
        let (ex, ey) = (b[0] as f64 - ax, b[1] as f64 - ay);
        let (dx, dy) = (x[0] - ax, x[1] - ay);
        let len2 = ex * ex + ey * ey;
        let t = if len2 > 0.0 {
            ((dx * ex + dy * ey) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((dx - t * ex).powi(2) + (dy - t * ey).powi(2)).sqrt()
    }

    /// Every pixel × every edge, φ in f64.
    fn dense_alpha(c: &Canvas, letters: &[LetterGeom]) -> Vec<f64> {
        let (r, s) = (c.radius as f64, c.softness as f64);
        let mut out = Vec::new();
        for l in letters {
            for j in 0..c.height {
                for i in 0..c.width {
                    let x = [i as f64 + 0.5, j as f64 + 0.5];
                    let mut a = 0.0;
                    for (e, &[ia, ib]) in l.edges.iter().enumerate() {
                        let r = r * l.radii.get(e).map_or(1.0, |&f| f as f64);
                        if let (Some(&pa), Some(&pb)) = (l.points.get(ia as usize), l.points.get(ib as usize))
                        {
                            a += (softplus64((r - seg_dist64(x, pa, pb)) / s) - tail_shift()).max(0.0);
                        }
                    }
                    out.push(-(-a).exp_m1());
                }
            }
        }
        out
    }

    fn canvas(width: usize, height: usize, radius: f32, softness: f32) -> Canvas {
        Canvas {
            width,
            height,
            radius,
            softness,
        }
    }

    #[test]
    fn fast_exp_matches_f64() {
        let worst = |lo: f32, hi: f32| {
            (0..=200_000)
                .map(|i| {
                    let x = lo + (hi - lo) * i as f32 / 200_000.0;
                    let want = (x as f64).exp();
                    ((fast_exp(x) as f64 - want) / want).abs()
                })
                .fold(0.0, f64::max)
        };
        let (kernel_range, full_range) = (worst(-16.0, 16.0), worst(-80.0, 80.0));
        eprintln!("fast_exp max rel. error: {kernel_range:.2e} on ±16, {full_range:.2e} on ±80");
        assert!(kernel_range < 1.5e-6);
        assert!(full_range < 1e-5);
        assert!(fast_exp(f32::NAN).is_finite());
        assert_close(fast_exp(1e9) as f64, (80.0f64).exp(), 1e29, "clamp high");
    }

    #[test]
    fn row_spans_cover_the_support() {
        let mut rng = Rng(99);
        let c = canvas(64, 48, 1.6, 0.5);
        let k = Kernel::new(&c).expect("valid canvas");
        for n in 0..500 {
            let a = [rng.range(-20.0, 84.0), rng.range(-20.0, 68.0)];
            let len = if n % 10 == 0 { 0.0 } else { rng.range(0.0, 30.0) };
            let ang = rng.range(0.0, std::f32::consts::TAU);
            let b = [a[0] + len * ang.cos(), a[1] + len * ang.sin()];
            let cap = Capsule::new(a, b, k.radius, k.fringe, c.width, c.height);
            for j in 0..c.height {
                let y = j as f32 + 0.5;
                let span = match cap {
                    Some(cap) if (cap.rows.0..cap.rows.1).contains(&j) => cap.row_span(y, c.width),
                    _ => (0, 0),
                };
                for i in 0..c.width {
                    let d = seg_dist64([i as f64 + 0.5, y as f64], a, b);
                    let z = (c.radius as f64 - d) / c.softness as f64;
                    if z > -CUTOFF as f64 + 1e-3 {
                        assert!(
                            span.0 <= i && i < span.1,
                            "pixel ({i}, {j}) z={z} outside {span:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn forward_matches_dense() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let mut worst = 0.0f64;
        for &(r, s) in &[(1.6, 0.5), (3.0, 1.0), (0.7, 0.3)] {
            for _ in 0..3 {
                let c = canvas(48, 40, r, s);
                let letters = random_letters(&mut rng, 3, 16, 48.0, 40.0);
                let g = geoms(&letters);
                let fwd = render(&c, &g);
                let dense = dense_alpha(&c, &g);
                assert_eq!(fwd.alpha().len(), dense.len());
                for (i, (&a, &b)) in fwd.alpha().iter().zip(&dense).enumerate() {
                    worst = worst.max((a as f64 - b).abs());
                    assert_close(a as f64, b, 1e-5, &format!("alpha[{i}] r={r} s={s}"));
                }
            }
        }
        eprintln!("forward vs dense: max |Δα| = {worst:.2e}");
    }

    /// L = Σ w·α in f64 over the f32 forward.
    fn loss(c: &Canvas, letters: &[LetterGeom], w: &[f32]) -> f64 {
        let fwd = render(c, letters);
        fwd.alpha()
            .iter()
            .zip(w)
            .map(|(&a, &w)| a as f64 * w as f64)
            .sum()
    }

    #[test]
    fn backward_matches_finite_differences() {
        let mut rng = Rng(0xdead_beef_cafe_f00d);
        let (mut worst, mut worst_abs) = (0.0f64, 0.0f64);
        for &(r, s) in &[(1.6, 0.5), (3.0, 1.0)] {
            let c = canvas(40, 36, r, s);
            let mut letters = clean_letters(&mut rng, 2, 10, 40.0, 36.0, 0.03);
            let w: Vec<f32> = (0..2 * c.pixels()).map(|_| rng.range(-1.0, 1.0)).collect();
            let grads = {
                let g = geoms(&letters);
                backward(&c, &g, &render(&c, &g), &w)
            };
            let h = 1e-2f32;
            for (k, gk) in grads.iter().enumerate() {
                for (p, gp) in gk.iter().enumerate() {
                    for (axis, &an) in gp.iter().enumerate() {
                        let orig = letters[k].points[p][axis];
                        letters[k].points[p][axis] = orig + h;
                        let lp = loss(&c, &geoms(&letters), &w);
                        letters[k].points[p][axis] = orig - h;
                        let lm = loss(&c, &geoms(&letters), &w);
                        letters[k].points[p][axis] = orig;
                        let fd = (lp - lm) / (2.0 * h as f64);
                        let an = an as f64;
                        // Relative to max(|fd|, 1): f32 forward noise puts an
                        // absolute floor of ~2e-4 under the FD estimate.
                        let scale = fd.abs().max(1.0);
                        worst = worst.max((an - fd).abs() / scale);
                        worst_abs = worst_abs.max((an - fd).abs());
                        let what = format!("dL/dp[{k}][{p}][{axis}] r={r} s={s}");
                        assert_close(an, fd, 1e-3 * scale, &what);
                    }
                }
            }
        }
        eprintln!("backward vs FD: max error {worst:.2e} relative to max(|fd|,1), {worst_abs:.2e} absolute");
    }

    #[test]
    fn odd_inputs_do_not_panic() {
        let c = canvas(32, 24, 1.6, 0.5);
        let far = Letter {
            points: vec![[-1e6, -1e6], [-2e6, 5e5], [1e30, 1e30], [-3e38, 3e38]],
            edges: vec![[0, 1], [2, 3], [1, 2]],
            radii: vec![],
        };
        let dot = Letter {
            points: vec![[10.3, 12.7]],
            edges: vec![[0, 0]],
            radii: vec![],
        };
        let bad = Letter {
            points: vec![[5.0, 5.0], [f32::NAN, 3.0], [f32::INFINITY, 1.0]],
            edges: vec![[0, 7], [9, 0], [u32::MAX, u32::MAX], [0, 1], [2, 0]],
            radii: vec![f32::NAN, f32::INFINITY, -3.0, f32::NAN],
        };
        let empty = Letter {
            points: vec![],
            edges: vec![],
            radii: vec![],
        };
        let no_edges = Letter {
            points: vec![[3.0, 4.0]],
            edges: vec![[0, 1]],
            radii: vec![],
        };
        let letters = [far, dot, bad, empty, no_edges];
        let g = geoms(&letters);
        let fwd = render(&c, &g);
        let hw = c.pixels();
        assert_eq!(fwd.alpha().len(), letters.len() * hw);
        let letter = |k: usize| &fwd.alpha()[k * hw..(k + 1) * hw];
        for k in [0, 2, 3, 4] {
            assert!(letter(k).iter().all(|&a| a == 0.0), "letter {k} should be blank");
        }
        // The dot renders like a point capsule, matching the dense reference.
        let dense = dense_alpha(&c, &g[1..2]);
        for (&a, &b) in letter(1).iter().zip(&dense) {
            assert_close(a as f64, b, 1e-5, "dot");
        }
        assert!(letter(1).iter().any(|&a| a > 0.5));

        let grads = backward(&c, &g, &fwd, &vec![1.0; letters.len() * hw]);
        assert_eq!(grads.len(), letters.len());
        for (gk, l) in grads.iter().zip(&letters) {
            assert_eq!(gk.len(), l.points.len());
            assert!(gk.iter().flatten().all(|v| v.is_finite()));
        }
        assert!(grads[0].iter().chain(&grads[2]).flatten().all(|&v| v == 0.0));

        // Mismatched buffers and degenerate canvases: zero gradients, no panic.
        let short = backward(&c, &g, &fwd, &[1.0; 3]);
        assert!(short.iter().flatten().flatten().all(|&v| v == 0.0));
        let other = canvas(7, 5, 1.6, 0.5);
        let wrong = backward(&other, &g, &fwd, &vec![1.0; letters.len() * 35]);
        assert!(wrong.iter().flatten().flatten().all(|&v| v == 0.0));
        for c in [
            canvas(0, 10, 1.6, 0.5),
            canvas(10, 0, 1.6, 0.5),
            canvas(10, 10, 1.6, 0.0),
            canvas(10, 10, f32::NAN, f32::NAN),
            canvas(10, 10, -1.0, 0.5),
        ] {
            let f = render(&c, &g);
            assert_eq!(f.alpha().len(), letters.len() * c.pixels());
            let _ = backward(&c, &g, &f, &vec![1.0; f.alpha().len()]);
        }
        // NaN inside an otherwise valid letter draws nothing for that edge only.
        let nan_pt = Letter {
            points: vec![[5.0, 5.0], [9.0, 5.0], [f32::NAN, f32::NAN]],
            edges: vec![[0, 1], [1, 2]],
            radii: vec![],
        };
        let g = geoms(std::slice::from_ref(&nan_pt));
        let f = render(&c, &g);
        assert!(f.alpha().iter().all(|a| a.is_finite()));
        assert!(f.alpha().iter().any(|&a| a > 0.5));
    }

    #[test]
    fn horizontal_capsule_profile() {
        let (r, s) = (1.6f32, 0.5f32);
        let c = canvas(64, 48, r, s);
        // Centre line y = 24.5 runs through the centres of row 24.
        let line = Letter {
            points: vec![[10.0, 24.5], [50.0, 24.5]],
            edges: vec![[0, 1]],
            radii: vec![],
        };
        // Same line split in two at x = 30.5, a pixel centre.
        let split = Letter {
            points: vec![[10.0, 24.5], [30.5, 24.5], [50.0, 24.5]],
            edges: vec![[0, 1], [1, 2]],
            radii: vec![],
        };
        let letters = [line, split];
        let g = geoms(&letters);
        let fwd = render(&c, &g);
        let hw = c.pixels();
        let at = |k: usize, i: usize, j: usize| fwd.alpha()[k * hw + j * c.width + i] as f64;
        let sp = softplus64((r / s) as f64) - tail_shift();
        // On the centre line d = 0, so A = φ(r/s).
        assert_close(at(0, 20, 24), 1.0 - (-sp).exp(), 1e-6, "centre");
        // At the joint both edges have d = 0: A = 2·φ(r/s).
        assert_close(at(1, 30, 24), 1.0 - (-2.0 * sp).exp(), 1e-6, "joint");
        assert_close(at(1, 20, 24), at(0, 20, 24), 1e-6, "away from the joint");
        for i in 0..c.width {
            for m in 1..=24 {
                assert_close(at(0, i, 24 - m), at(0, i, 24 + m), 1e-6, "symmetry");
            }
        }
        assert!(at(0, 30, 24) > at(0, 30, 26) && at(0, 30, 26) > at(0, 30, 28));
        assert_eq!(at(0, 63, 24), 0.0);

        // Pixel centres exactly on the segment: finite gradients; a symmetric loss has no y pull.
        let grads = backward(&c, &g, &fwd, &vec![1.0; 2 * hw]);
        assert!(grads.iter().flatten().flatten().all(|v| v.is_finite()));
        for p in grads.iter().flatten() {
            assert_close(p[1] as f64, 0.0, 1e-4, "y gradient");
        }
        // Growing the line outward increases coverage.
        assert!(grads[0][0][0] < 0.0 && grads[0][1][0] > 0.0);
    }

    #[test]
    fn render_into_reuses_buffers() {
        let mut rng = Rng(42);
        let c = canvas(50, 30, 1.6, 0.5);
        let a = random_letters(&mut rng, 4, 12, 50.0, 30.0);
        let b = random_letters(&mut rng, 2, 12, 50.0, 30.0);
        let w: Vec<f32> = (0..4 * c.pixels()).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut fwd = Render::default();
        let mut grads = Vec::new();
        render_into(&c, &geoms(&a), &mut fwd);
        render_into(&c, &geoms(&b), &mut fwd);
        backward_into(&c, &geoms(&b), &fwd, &w[..2 * c.pixels()], &mut grads);
        render_into(&c, &geoms(&a), &mut fwd);
        backward_into(&c, &geoms(&a), &fwd, &w, &mut grads);
        let fresh = render(&c, &geoms(&a));
        assert_eq!(fwd.alpha(), fresh.alpha());
        assert_eq!(fwd.transmittance(), fresh.transmittance());
        assert_eq!(grads, backward(&c, &geoms(&a), &fresh, &w));
    }

    /// Letters that move between renders into the same buffers leave nothing
    /// behind: only the rows each letter reaches are rewritten, and they are
    /// always what a fresh render gives; α is 0 outside them.
    #[test]
    fn moving_letters_leave_no_trace() {
        let mut rng = Rng(7);
        let c = canvas(40, 60, 1.6, 0.5);
        let mut fwd = Render::default();
        for step in 0..6 {
            // Small letters in a band that moves down and back up.
            let mut letters = random_letters(&mut rng, 3, 8, 40.0, 12.0);
            let dy = [0.0, 20.0, 45.0, 10.0, 50.0, 0.0][step];
            for l in &mut letters {
                for p in &mut l.points {
                    p[1] += dy;
                }
            }
            render_into(&c, &geoms(&letters), &mut fwd);
            let fresh = render(&c, &geoms(&letters));
            assert_eq!(fwd.alpha(), fresh.alpha(), "step {step}");
            assert_eq!(fwd.transmittance(), fresh.transmittance(), "step {step}");
            assert_eq!(fwd.rows(), fresh.rows());
            let hw = c.pixels();
            for (k, &(r0, r1)) in fwd.rows().iter().enumerate() {
                assert!(r0 < r1 && r1 <= c.height, "letter {k}: rows {r0}..{r1}");
                let letter = &fwd.alpha()[k * hw..(k + 1) * hw];
                assert!(letter[..r0 * c.width]
                    .iter()
                    .chain(&letter[r1 * c.width..])
                    .all(|&a| a == 0.0));
            }
        }
    }
}

//! Stage 1's objective on the CPU, fused: the same morphology and shape terms
//! as [`super::losses::particle_terms`] (the libtorch reference, which stays the
//! path for other devices and the check of this one), written as plain loops
//! over `f32` images with hand-written gradients.
//!
//! Forward, per particle, from the per-letter masks `a_k` (`K × H × W`):
//!
//! ```text
//! α      = 1 − Π_k (1 − a_k)                       soft union
//! δ(x)   = τ · ln box_r(exp((x − 1)/τ)) + 1        LogSumExp dilation (box mean,
//! ε(x)   = 1 − δ(1 − x)                             borders count valid pixels only)
//! safe   = B·α + (1 − B)·ε(δ(α))                    border-safe close
//! occ    = fill(safe)                               reconstruction from the border
//! L_ov   = mean relu(Σ_k a_k − 1)
//! L_sing = mean α·(1 − c(safe))                     c detached
//! L_area = mean_k relu(s_min − mean(a_k)/ā_k)²
//! ```
//!
//! Backward runs the chain in reverse: the reconstruction passes each pixel's
//! gradient to the pixel whose value it holds (the exact subgradient the
//! reference's gather gives), the box means are their own transposes with the
//! valid counts, and the union's gradient is the product over the other letters.
//! `tests/integration/objective.rs` checks values and gradients against the
//! reference on random and real layouts.

use super::morphology::{connectivity_values, fill_sources, NONE};
use super::render_fused::{fast_exp, Render};
use crate::params::Stage1Params;

/// One particle's forward results and what its backward pass needs.
/// Reuse one value across iterations: the buffers keep their allocations.
#[derive(Clone, Debug, Default)]
pub struct ParticleObjective {
    /// Image side lengths and letter count of the last forward pass.
    pub dims: (usize, usize, usize),
    /// The filled occupancy fill(close(α)), `H × W`.
    pub occupancy: Vec<f32>,
    /// The overlap and area terms, which need only the masks.
    pub mask: MaskTerms,
    /// L_single: occupancy outside the connected figure.
    pub single: f64,
    union: Vec<f32>,
    dilate: Dilation,
    erode: Dilation,
    safe: Vec<f32>,
    /// Per pixel, the pixel of `safe` its occupancy holds ([`NONE`]: a hole, 1).
    sources: Vec<u32>,
    connectivity: Vec<f32>,
    scratch: Vec<f32>,
    /// d L / d a_k of the last backward pass (`K × H × W`), kept so its
    /// allocation is reused; see [`Stage1`](super::Stage1)'s fused path.
    pub grad_alpha: Vec<f32>,
}

/// The letters' masks `K × H × W` (letter-major) and, per letter, the rows
/// outside which its mask is 0 ([`Render::rows`]): work per letter stays in
/// its rows. No rows (as [`Masks::dense`] gives): every row.
#[derive(Clone, Copy, Debug)]
pub struct Masks<'a> {
    /// The masks, `K × H × W`, letter-major.
    pub alpha: &'a [f32],
    /// Per letter, its rows `r0..r1` (empty: every row of every letter).
    pub rows: &'a [(usize, usize)],
}

impl<'a> Masks<'a> {
    /// Masks with no row bounds.
    pub fn dense(alpha: &'a [f32]) -> Self {
        Masks { alpha, rows: &[] }
    }

    /// Letter `kk`'s pixel range within its own `n`-pixel image (`w` wide).
    pub(crate) fn span(&self, kk: usize, k: usize, w: usize, n: usize) -> std::ops::Range<usize> {
        match self.rows.get(kk) {
            Some(&(r0, r1)) if self.rows.len() == k => {
                let start = (r0 * w).min(n);
                start..(r1 * w).clamp(start, n)
            }
            _ => 0..n,
        }
    }
}

impl<'a> From<&'a Render> for Masks<'a> {
    fn from(r: &'a Render) -> Self {
        Masks {
            alpha: r.alpha(),
            rows: r.rows(),
        }
    }
}

/// The terms of the letters' masks alone (overlap and area), apart from the
/// morphology so that the two can run on different threads.
#[derive(Clone, Debug, Default)]
pub struct MaskTerms {
    /// L_overlap: letters' masks covering one another.
    pub overlap: f64,
    /// The area-share floor's term.
    pub area: f64,
    /// Each letter's rendered area, fraction of the canvas.
    pub areas: Vec<f64>,
    /// Σ_k a_k per pixel (the overlap term's input).
    coverage: Vec<f32>,
    /// Per letter, d L_area / d mean(a_k) without the weight.
    area_grad: Vec<f64>,
}

impl MaskTerms {
    /// Overlap and area of `masks` (`K` images of `h × w`); `area0` is
    /// each letter's reference area (empty or 0: the areas themselves).
    pub fn compute(&mut self, masks: Masks, (h, w): (usize, usize), p: &Stage1Params, area0: &[f64]) {
        let n = h * w;
        let alpha_k = masks.alpha;
        let k = alpha_k.len().checked_div(n).unwrap_or(0);
        let npx = n.max(1) as f64;
        let sum = &mut self.coverage;
        sum.clear();
        sum.resize(n, 0.0);
        for (kk, a) in alpha_k.chunks_exact(n.max(1)).take(k).enumerate() {
            let span = masks.span(kk, k, w, n);
            for (s, &v) in sum[span.clone()].iter_mut().zip(&a[span]) {
                *s += v;
            }
        }
        let overlap: f64 = sum.iter().map(|&s| f64::from((s - 1.0).max(0.0))).sum();
        self.overlap = overlap / npx;
        // Zeros outside a letter's rows add nothing: the sums are the same.
        self.areas = (0..k)
            .map(|kk| {
                alpha_k[kk * n..(kk + 1) * n][masks.span(kk, k, w, n)]
                    .iter()
                    .map(|&v| f64::from(v))
                    .sum::<f64>()
                    / npx
            })
            .collect();
        self.area_grad.clear();
        let mut area = 0.0;
        for (kk, &a) in self.areas.iter().enumerate() {
            let reference = area0.get(kk).copied().filter(|v| *v > 0.0).unwrap_or(a).max(1e-9) as f32 as f64;
            let short = (p.min_area_share - a / reference).max(0.0);
            area += short * short;
            self.area_grad.push(-2.0 * short / reference / k.max(1) as f64);
        }
        self.area = area / k.max(1) as f64;
    }
}

/// What one soft dilation keeps for its backward pass.
#[derive(Clone, Debug, Default)]
struct Dilation {
    /// exp((x − 1)/τ) per pixel.
    e: Vec<f32>,
    /// The box mean of `e` (after both passes).
    boxed: Vec<f32>,
    out: Vec<f32>,
}

/// Below this a box mean is clamped (as the reference's `clamp_min(1e-30)`).
const MIN_BOX: f32 = 1e-30;

/// `dst = Σ_{|d| ≤ r} src shifted by d` along rows, the window cut at the
/// line's ends: a sum of shifted slices, so the loops vectorise.
fn box_sum_rows(src: &[f32], dst: &mut [f32], w: usize, r: usize) {
    for (s, d) in src.chunks_exact(w).zip(dst.chunks_exact_mut(w)) {
        d.copy_from_slice(s);
        for o in 1..=r.min(w.saturating_sub(1)) {
            for (dv, sv) in d[..w - o].iter_mut().zip(&s[o..]) {
                *dv += sv;
            }
            for (dv, sv) in d[o..].iter_mut().zip(&s[..w - o]) {
                *dv += sv;
            }
        }
    }
}

/// The same along columns: each output row is a sum of whole input rows.
fn box_sum_cols(src: &[f32], dst: &mut [f32], h: usize, w: usize, r: usize) {
    for y in 0..h {
        let (lo, hi) = (y.saturating_sub(r), (y + r).min(h - 1));
        let d = &mut dst[y * w..(y + 1) * w];
        d.copy_from_slice(&src[lo * w..(lo + 1) * w]);
        for yy in lo + 1..=hi {
            for (dv, sv) in d.iter_mut().zip(&src[yy * w..(yy + 1) * w]) {
                *dv += sv;
            }
        }
    }
}

/// 1 / (the number of valid taps) at each position of a line of `len`.
fn inverse_counts(len: usize, r: usize) -> Vec<f32> {
    (0..len)
        .map(|i| 1.0 / ((i + r).min(len - 1) - i.saturating_sub(r) + 1) as f32)
        .collect()
}

/// The box mean over `[i − r, i + r]` ∩ the image, rows then columns (the
/// reference's two `avg_pool2d` passes, `count_include_pad = false`), of `src`
/// into `dst`; `tmp` is scratch.
fn box_mean_2d(src: &[f32], dst: &mut [f32], tmp: &mut [f32], (h, w): (usize, usize), r: usize) {
    let (inv_x, inv_y) = (inverse_counts(w, r), inverse_counts(h, r));
    box_sum_rows(src, tmp, w, r);
    for row in tmp.chunks_exact_mut(w) {
        for (v, c) in row.iter_mut().zip(&inv_x) {
            *v *= c;
        }
    }
    box_sum_cols(tmp, dst, h, w, r);
    for (row, c) in dst.chunks_exact_mut(w).zip(&inv_y) {
        for v in row {
            *v *= c;
        }
    }
}

/// The transpose of [`box_mean_2d`] (the box sums are symmetric; the counts
/// move to the input side), applied in reverse order: columns, then rows.
fn box_mean_2d_transpose(src: &[f32], dst: &mut [f32], tmp: &mut [f32], (h, w): (usize, usize), r: usize) {
    let (inv_x, inv_y) = (inverse_counts(w, r), inverse_counts(h, r));
    for ((t, s), c) in tmp.chunks_exact_mut(w).zip(src.chunks_exact(w)).zip(&inv_y) {
        for (tv, sv) in t.iter_mut().zip(s) {
            *tv = sv * c;
        }
    }
    box_sum_cols(tmp, dst, h, w, r);
    for row in dst.chunks_exact_mut(w) {
        for (v, c) in row.iter_mut().zip(&inv_x) {
            *v *= c;
        }
    }
    tmp.copy_from_slice(dst);
    box_sum_rows(tmp, dst, w, r);
}

/// Branch-free natural logarithm of a positive normal float: the exponent
/// from the bits, the mantissa reduced to [√½, √2) and ln m = 2·atanh((m−1)/(m+1))
/// by its odd series to t⁹ (|t| ≤ 0.172, truncation below 1e-9); within a few
/// f32 ulps of `f32::ln`, and it vectorises.
#[inline(always)]
fn fast_ln(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e += i32::from(big);
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = 2.0 + t2 * (2.0 / 3.0 + t2 * (2.0 / 5.0 + t2 * (2.0 / 7.0 + t2 * (2.0 / 9.0))));
    e as f32 * std::f32::consts::LN_2 + t * series
}

impl Dilation {
    /// δ_r^τ(x) into `self.out`; `flip` dilates 1 − x instead (for erosion).
    fn forward(
        &mut self,
        x: &[f32],
        (h, w): (usize, usize),
        r: usize,
        tau: f32,
        flip: bool,
        tmp: &mut Vec<f32>,
    ) {
        let n = h * w;
        let inv_tau = 1.0 / tau;
        self.e.resize(n, 0.0);
        if flip {
            for (e, &v) in self.e.iter_mut().zip(x) {
                *e = fast_exp(-v * inv_tau);
            }
        } else {
            for (e, &v) in self.e.iter_mut().zip(x) {
                *e = fast_exp((v - 1.0) * inv_tau);
            }
        }
        tmp.resize(n, 0.0);
        self.boxed.resize(n, 0.0);
        box_mean_2d(&self.e, &mut self.boxed, tmp, (h, w), r);
        self.out.resize(n, 0.0);
        for (o, &b) in self.out.iter_mut().zip(&self.boxed) {
            let b = if b > MIN_BOX { b } else { MIN_BOX };
            *o = tau * fast_ln(b) + 1.0;
        }
    }

    /// dL/dx from dL/dδ (`g`), into `g_x` (overwritten). With `flip` the
    /// input was 1 − x, and the output is taken as 1 − δ: the signs cancel.
    fn backward(
        &self,
        g: &[f32],
        (h, w): (usize, usize),
        r: usize,
        tau: f32,
        g_x: &mut [f32],
        tmp: &mut Vec<f32>,
    ) {
        let n = h * w;
        let mut g_box = vec![0.0f32; n];
        for ((t, &gv), &b) in g_box.iter_mut().zip(g).zip(&self.boxed) {
            *t = if b >= MIN_BOX { gv * tau / b } else { 0.0 };
        }
        tmp.resize(n, 0.0);
        box_mean_2d_transpose(&g_box, g_x, tmp, (h, w), r);
        let inv_tau = 1.0 / tau;
        for (gx, &e) in g_x.iter_mut().zip(&self.e) {
            *gx *= e * inv_tau;
        }
    }
}

impl ParticleObjective {
    /// The forward pass for `masks` (`K × H × W`), border band `band`
    /// (`H × W`, 1 inside), `area0` each letter's reference area (empty or 0:
    /// the areas themselves).
    pub fn forward(
        &mut self,
        masks: Masks,
        (h, w): (usize, usize),
        band: &[f32],
        p: &Stage1Params,
        area0: &[f64],
    ) {
        self.morphology(masks, (h, w), band, p);
        self.shape_terms(masks, p, area0);
    }

    /// The union, the border-safe close and the hole fill (sets `occupancy`).
    pub fn morphology(&mut self, masks: Masks, (h, w): (usize, usize), band: &[f32], p: &Stage1Params) {
        let n = h * w;
        let alpha_k = masks.alpha;
        let k = alpha_k.len().checked_div(n).unwrap_or(0);
        self.dims = (h, w, k);
        // 1 − Π_k (1 − a_k), letter by letter (in its rows: elsewhere the
        // factor is 1) so the loops vectorise.
        self.union.clear();
        self.union.resize(n, 1.0);
        for (kk, a) in alpha_k.chunks_exact(n.max(1)).take(k).enumerate() {
            let span = masks.span(kk, k, w, n);
            for (t, &v) in self.union[span.clone()].iter_mut().zip(&a[span]) {
                *t *= 1.0 - v;
            }
        }
        for t in &mut self.union {
            *t = 1.0 - *t;
        }
        let (r, tau) = (p.close_radius, p.close_temperature as f32);
        if r == 0 {
            self.dilate.out.clone_from(&self.union);
            self.erode.out.clone_from(&self.union);
        } else {
            self.dilate
                .forward(&self.union, (h, w), r, tau, false, &mut self.scratch);
            self.erode
                .forward(&self.dilate.out, (h, w), r, tau, true, &mut self.scratch);
            for v in &mut self.erode.out {
                *v = 1.0 - *v;
            }
        }
        self.safe.clear();
        self.safe.extend(
            band.iter()
                .zip(&self.union)
                .zip(&self.erode.out)
                .map(|((&b, &a), &c)| b * a + (1.0 - b) * c),
        );
        fill_sources(&self.safe, h, w, &mut self.sources);
        self.occupancy.clear();
        self.occupancy.extend(self.sources.iter().map(
            |&s| {
                if s == NONE {
                    1.0
                } else {
                    self.safe[s as usize]
                }
            },
        ));
    }

    /// Overlap, single-component and area terms (after [`Self::morphology`]).
    pub fn shape_terms(&mut self, masks: Masks, p: &Stage1Params, area0: &[f64]) {
        let (h, w, _) = self.dims;
        self.mask.compute(masks, (h, w), p, area0);
        self.single_term();
    }

    /// The single-component term (after [`Self::morphology`]); the rest of
    /// the shape terms are [`Self::mask`]'s.
    pub fn single_term(&mut self) {
        let (h, w, _) = self.dims;
        let npx = (h * w).max(1) as f64;
        self.connectivity = connectivity_values(&self.safe, h, w);
        self.single = self
            .union
            .iter()
            .zip(&self.connectivity)
            .map(|(&a, &c)| f64::from(a * (1.0 - c)))
            .sum::<f64>()
            / npx;
    }

    /// The shape terms' weighted sum λ_ov·L_ov + λ_single·L_single + λ_area·L_area.
    pub fn weighted_shape(&self, p: &Stage1Params) -> f64 {
        self.mask.overlap * p.lambda_overlap + self.single * p.lambda_single + self.mask.area * p.lambda_area
    }

    /// dL/da_k (`K × H × W`, into `g_alpha_k`) of L = Σ_px g_occ·occ +
    /// λ_ov·L_ov + λ_single·L_single + λ_area·L_area, after [`Self::forward`]
    /// on the same `masks`. With row bounds, each letter's gradient is
    /// computed in its rows (where its capsules can change its mask) and is
    /// 0 outside them.
    pub fn backward(
        &mut self,
        masks: Masks,
        band: &[f32],
        g_occ: &[f32],
        p: &Stage1Params,
        g_alpha_k: &mut Vec<f32>,
    ) {
        let (h, w, k) = self.dims;
        let n = h * w;
        let npx = n.max(1) as f32;
        let alpha_k = masks.alpha;
        g_alpha_k.resize(k * n, 0.0);
        let spans: Vec<_> = (0..k).map(|kk| masks.span(kk, k, w, n)).collect();
        for (g, span) in g_alpha_k.chunks_exact_mut(n.max(1)).zip(&spans) {
            g[..span.start].fill(0.0);
            g[span.end..].fill(0.0);
        }
        if n == 0
            || alpha_k.len() != k * n
            || g_occ.len() != n
            || band.len() != n
            || self.mask.coverage.len() != n
            || self.mask.area_grad.len() != k
        {
            g_alpha_k.fill(0.0);
            return;
        }
        // Through the fill: each pixel's gradient goes to its source.
        let mut g_safe = vec![0.0f32; n];
        for (&s, &g) in self.sources.iter().zip(g_occ) {
            if s != NONE {
                g_safe[s as usize] += g;
            }
        }
        // Through the border-safe close into dL/dα.
        let (r, tau) = (p.close_radius, p.close_temperature as f32);
        let mut g_union: Vec<f32> = g_safe.iter().zip(band).map(|(&g, &b)| g * b).collect();
        let g_closed: Vec<f32> = g_safe.iter().zip(band).map(|(&g, &b)| g * (1.0 - b)).collect();
        if r == 0 {
            for (u, c) in g_union.iter_mut().zip(&g_closed) {
                *u += c;
            }
        } else {
            let mut g_dilated = vec![0.0f32; n];
            self.erode
                .backward(&g_closed, (h, w), r, tau, &mut g_dilated, &mut self.scratch);
            let mut g_x = vec![0.0f32; n];
            self.dilate
                .backward(&g_dilated, (h, w), r, tau, &mut g_x, &mut self.scratch);
            for (u, g) in g_union.iter_mut().zip(&g_x) {
                *u += g;
            }
        }
        // The single-component term on α (c detached).
        let ws = p.lambda_single as f32 / npx;
        for (u, &c) in g_union.iter_mut().zip(&self.connectivity) {
            *u += ws * (1.0 - c);
        }
        // Through the union, plus overlap and area, per letter.
        let wo = p.lambda_overlap as f32 / npx;
        let area: Vec<f32> = self
            .mask
            .area_grad
            .iter()
            .map(|g| (g * p.lambda_area) as f32 / npx)
            .collect();
        // dα/da_k = Π_{l ≠ k} (1 − a_l): prefix products into the output,
        // then suffix products on the way back, letter by letter.
        let mut running = vec![1.0f32; n];
        for ((g, a), span) in g_alpha_k
            .chunks_exact_mut(n)
            .zip(alpha_k.chunks_exact(n))
            .zip(&spans)
        {
            let span = span.clone();
            g[span.clone()].copy_from_slice(&running[span.clone()]);
            for (r, &v) in running[span.clone()].iter_mut().zip(&a[span]) {
                *r *= 1.0 - v;
            }
        }
        // Overlap: relu'(Σ_k a_k − 1), the same for every letter.
        let over: Vec<f32> = self
            .mask
            .coverage
            .iter()
            .map(|&s| if s > 1.0 { wo } else { 0.0 })
            .collect();
        running.fill(1.0);
        for kk in (0..k).rev() {
            let span = spans[kk].clone();
            let g = &mut g_alpha_k[kk * n..(kk + 1) * n][span.clone()];
            let a = &alpha_k[kk * n..(kk + 1) * n][span.clone()];
            for ((((gv, r), &v), &gu), &o) in g
                .iter_mut()
                .zip(running[span.clone()].iter_mut())
                .zip(a)
                .zip(&g_union[span.clone()])
                .zip(&over[span])
            {
                *gv = gu * *gv * *r + o + area[kk];
                *r *= 1.0 - v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_mean_transpose_is_the_adjoint() {
        // <B x, y> = <x, Bᵀ y> for random x, y, border windows included.
        let (h, w) = (7, 9);
        let x: Vec<f32> = (0..h * w).map(|i| ((i * 37 % 11) as f32) / 11.0).collect();
        let y: Vec<f32> = (0..h * w).map(|i| ((i * 53 % 13) as f32) / 13.0 - 0.4).collect();
        for r in [1, 2, 5, 12] {
            let (mut bx, mut bty, mut tmp) = (vec![0.0; h * w], vec![0.0; h * w], vec![0.0; h * w]);
            box_mean_2d(&x, &mut bx, &mut tmp, (h, w), r);
            box_mean_2d_transpose(&y, &mut bty, &mut tmp, (h, w), r);
            let lhs: f32 = bx.iter().zip(&y).map(|(a, b)| a * b).sum();
            let rhs: f32 = x.iter().zip(&bty).map(|(a, b)| a * b).sum();
            assert!((lhs - rhs).abs() < 1e-4, "r {r}: {lhs} vs {rhs}");
        }
        // A constant stays constant under the mean.
        let ones = vec![1.0f32; h * w];
        let (mut out, mut tmp) = (vec![0.0; h * w], vec![0.0; h * w]);
        box_mean_2d(&ones, &mut out, &mut tmp, (h, w), 3);
        assert!(out.iter().all(|v| (v - 1.0).abs() < 1e-6));
    }

    #[test]
    fn fast_ln_matches_the_library() {
        let mut worst = 0.0f32;
        let mut x = 1e-30f32;
        while x < 4.0 {
            worst = worst.max((fast_ln(x) - x.ln()).abs() / x.ln().abs().max(1.0));
            x *= 1.0007;
        }
        assert!(worst < 1e-6, "worst error {worst}");
    }
}

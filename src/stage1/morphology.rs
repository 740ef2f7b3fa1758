//! Soft morphology on the rendered mask (paper §4.1): LogSumExp dilation and
//! erosion over separable box windows, the soft close, the border band where
//! closing is suppressed, reconstruction hole filling from the border, and the
//! soft connectivity of the main component.
//!
//! The soft operators are libtorch ops (autograd, any device). Reconstruction
//! is a sequential two-pass scan in Rust that also records, for every pixel,
//! which pixel's value it inherited; the result is then a libtorch gather of
//! the input at those sources, so autograd passes the exact subgradient.

use tch::{Kind, Tensor};

use crate::flood::{self, Neighbours};

/// Soft dilation δ_r^τ: τ · log(mean over the (2r+1)² box of exp(x/τ)), for
/// `x` in [0, 1] of shape `[N, 1, H, W]`. Equal to x on constant images, to the
/// box maximum as τ → 0. Computed as exp((x − 1)/τ) so nothing overflows.
pub(crate) fn soft_dilate(x: &Tensor, r: usize, tau: f64) -> Tensor {
    if r == 0 {
        return x.shallow_clone();
    }
    let k = 2 * r as i64 + 1;
    let e = ((x - 1.0) / tau).exp();
    let rows = e.avg_pool2d([1, k], [1, 1], [0, r as i64], false, false, None::<i64>);
    let boxed = rows.avg_pool2d([k, 1], [1, 1], [r as i64, 0], false, false, None::<i64>);
    boxed.clamp_min(1e-30).log() * tau + 1.0
}

/// Soft erosion ε_r^τ(x) = 1 − δ_r^τ(1 − x).
pub(crate) fn soft_erode(x: &Tensor, r: usize, tau: f64) -> Tensor {
    -soft_dilate(&(-x + 1.0), r, tau) + 1.0
}

/// Soft close ε(δ(x)).
pub(crate) fn soft_close(x: &Tensor, r: usize, tau: f64) -> Tensor {
    soft_erode(&soft_dilate(x, r, tau), r, tau)
}

/// The border band B `[H, W]` (1 within `width` pixels of the image edge).
pub fn border_band(h: usize, w: usize, width: usize, device: tch::Device) -> Tensor {
    Tensor::from_slice(&border_band_values(h, w, width))
        .reshape([h as i64, w as i64])
        .to_device(device)
}

/// [`border_band`] as row-major values.
pub fn border_band_values(h: usize, w: usize, width: usize) -> Vec<f32> {
    let mut v = vec![0f32; h * w];
    for y in 0..h {
        for x in 0..w {
            let edge = x.min(y).min(w - 1 - x).min(h - 1 - y);
            if edge < width {
                v[y * w + x] = 1.0;
            }
        }
    }
    v
}

/// Border-safe close: the close everywhere except in the band, where the input stays.
pub(crate) fn border_safe_close(x: &Tensor, band: &Tensor, r: usize, tau: f64) -> Tensor {
    let closed = soft_close(x, r, tau);
    band * x + (-band + 1.0) * closed
}

/// Grayscale reconstruction by dilation of `marker` under `mask` (8-connected,
/// radius-1 steps until stable): m ← min(δ(m), mask). Returns the value and, per
/// pixel, the index of the pixel whose `mask` value it holds (`None` where the
/// result is 0 from the marker never arriving). Marker values must be ≤ mask.
///
/// Vincent's hybrid algorithm: one forward and one backward raster scan, then a
/// FIFO queue finishes what the scans could not reach, so the cost stays a few
/// passes over the image whatever the shape.
#[cfg(test)]
pub(crate) fn reconstruct(mask: &[f32], marker: &[f32], h: usize, w: usize) -> (Vec<f32>, Vec<Option<u32>>) {
    let (values, sources) = reconstruct_raw(mask, marker, h, w);
    let sources = sources.into_iter().map(|s| (s != NONE).then_some(s)).collect();
    (values, sources)
}

/// [`reconstruct`] with [`NONE`] for "no source".
fn reconstruct_raw(mask: &[f32], marker: &[f32], h: usize, w: usize) -> (Vec<f32>, Vec<u32>) {
    let n = h * w;
    if n == 0 || mask.len() < n || marker.len() < n {
        return (vec![0.0; n], vec![NONE; n]);
    }
    // Work on the image framed by one pixel of mask 0: a frame pixel never
    // rises above 0, so it never passes a value on, and no neighbour needs a
    // bounds check. Indices below are into the framed image.
    let pw = w + 2;
    let framed = pw * (h + 2);
    let mut fmask = vec![0f32; framed];
    let mut m = vec![0f32; framed];
    let mut src = vec![NONE; framed];
    for y in 0..h {
        let row = (y + 1) * pw + 1;
        let (mask, marker) = (&mask[y * w..][..w], &marker[y * w..][..w]);
        let (fm, mv, sv) = (&mut fmask[row..][..w], &mut m[row..][..w], &mut src[row..][..w]);
        for x in 0..w {
            fm[x] = mask[x];
            mv[x] = marker[x].min(mask[x]);
            sv[x] = if mv[x] > 0.0 { (row + x) as u32 } else { NONE };
        }
    }
    // Pixel i takes the best of neighbour values `best` (from `best_src`).
    let raise = |m: &mut [f32], src: &mut [u32], i: usize, best: f32, best_src: u32| -> bool {
        let v = best.min(fmask[i]);
        if v > m[i] {
            m[i] = v;
            src[i] = if fmask[i] <= best { i as u32 } else { best_src };
            true
        } else if src[i] == NONE && best > 0.0 && fmask[i] <= best {
            // The marker reaches this pixel but its mask is 0: the value is
            // mask[i] itself, so the gradient belongs to it.
            src[i] = i as u32;
            false
        } else {
            false
        }
    };
    // The raster scans, a row at a time. A pixel's neighbours already visited
    // by the forward scan are, in the order they are tried, left, up-left, up
    // and up-right (mirrored for the backward scan): the first with the
    // largest value wins. The three in the row before are final for the whole
    // row, so their best is found for the row at once; only the chain along
    // the row is serial, with the pixel just done carried in registers.
    let mut near_v = vec![0f32; pw];
    let mut near_s = vec![NONE; pw];
    let mut spread = vec![false; w];
    let mut queue = std::collections::VecDeque::new();
    for fwd in [true, false] {
        for y in 0..h {
            let row = if fwd { y + 1 } else { h - y } * pw;
            let other = if fwd { row - pw } else { row + pw };
            // Columns x - 1, x, x + 1 of the other row start at offsets 0, 1, 2.
            let order = if fwd { [0, 1, 2] } else { [2, 1, 0] };
            best_of_three(
                order.map(|o| (&m[other + o..][..w], &src[other + o..][..w])),
                &mut near_v[1..=w],
                &mut near_s[1..=w],
            );
            let (nv, ns) = (&near_v[1..=w], &near_s[1..=w]);
            let (mut prev_v, mut prev_s) = (0.0f32, NONE);
            for step in 0..w {
                let x = if fwd { step } else { w - 1 - step };
                // The neighbour along the row is tried first: it wins ties.
                let (best, best_src) = if prev_v > 0.0 && prev_v >= nv[x] {
                    (prev_v, prev_s)
                } else {
                    (nv[x], ns[x])
                };
                let i = row + 1 + x;
                raise(&mut m, &mut src, i, best, best_src);
                (prev_v, prev_s) = (m[i], src[i]);
            }
            if !fwd {
                // Seed the queue, in scan order, where a neighbour the
                // backward scan visited before can still rise from i.
                spread_flags(&m, &fmask, row, pw, w, &mut spread);
                for x in (1..=w).rev() {
                    if spread[x - 1] {
                        queue.push_back(row + x);
                    }
                }
            }
        }
    }
    let ring: [isize; 8] = {
        let p = pw as isize;
        [-p - 1, -p, -p + 1, -1, 1, p - 1, p, p + 1]
    };
    while let Some(i) = queue.pop_front() {
        for o in ring {
            let j = (i as isize + o) as usize;
            let (v, vs) = (m[i], src[i]);
            if raise(&mut m, &mut src, j, v, vs) {
                queue.push_back(j);
            }
        }
    }
    // Framed index → image index, by table: a division per pixel cost
    // more than the scans.
    let mut unframed = vec![NONE; framed];
    for y in 0..h {
        let row = (y + 1) * pw + 1;
        for (x, u) in unframed[row..row + w].iter_mut().enumerate() {
            *u = (y * w + x) as u32;
        }
    }
    let unframe = |f: u32| unframed.get(f as usize).copied().unwrap_or(NONE);
    let mut values = Vec::with_capacity(n);
    let mut sources = Vec::with_capacity(n);
    for y in 0..h {
        let row = (y + 1) * pw + 1;
        values.extend_from_slice(&m[row..row + w]);
        sources.extend(src[row..row + w].iter().map(|&s| unframe(s)));
    }
    (values, sources)
}

/// Per pixel, the first of three candidates with the largest value above 0
/// (value and source; `(0, NONE)` if none is above 0). Branch-free, so it vectorises.
#[inline(always)]
fn best_of_three(cands: [(&[f32], &[u32]); 3], out_v: &mut [f32], out_s: &mut [u32]) {
    let n = out_v.len().min(out_s.len());
    let [(v0, s0), (v1, s1), (v2, s2)] = cands.map(|(v, s)| (&v[..n], &s[..n]));
    let (out_v, out_s) = (&mut out_v[..n], &mut out_s[..n]);
    for i in 0..n {
        let (mut best, mut best_src) = (0.0f32, NONE);
        for (v, s) in [(v0[i], s0[i]), (v1[i], s1[i]), (v2[i], s2[i])] {
            let better = v > best;
            best = if better { v } else { best };
            best_src = if better { s } else { best_src };
        }
        out_v[i] = best;
        out_s[i] = best_src;
    }
}

/// For each pixel of framed row `row` (columns 1..=w, into `out[x - 1]`):
/// whether a neighbour the backward scan visits before it (right, and the
/// three below) is below it and can still rise (under its mask).
#[inline(always)]
fn spread_flags(m: &[f32], fmask: &[f32], row: usize, pw: usize, w: usize, out: &mut [bool]) {
    let out = &mut out[..w];
    let cur = &m[row + 1..][..w];
    let neighbours =
        [row + 2, row + pw + 2, row + pw + 1, row + pw].map(|s| (&m[s..][..w], &fmask[s..][..w]));
    for (x, o) in out.iter_mut().enumerate() {
        let mut any = false;
        for (mv, fv) in neighbours {
            any |= (mv[x] < cur[x]) & (mv[x] < fv[x]);
        }
        *o = any;
    }
}

/// No source (the marker never arrived); the value [`fill_sources`] reports for a hole.
pub(crate) const NONE: u32 = u32::MAX;

/// A value gathered through reconstruction sources: `input[src]` where a source
/// exists, `fallback` elsewhere, differentiable in `input` (`[H, W]`).
fn gather_sources(input: &Tensor, src: &[Option<u32>], fallback: f64) -> Tensor {
    let size = input.size();
    let idx: Vec<i64> = src
        .iter()
        .enumerate()
        .map(|(i, s)| s.map_or(i as i64, |s| s as i64))
        .collect();
    let has: Vec<f32> = src.iter().map(|s| f32::from(u8::from(s.is_some()))).collect();
    let device = input.device();
    let idx = Tensor::from_slice(&idx).to_device(device);
    let has = Tensor::from_slice(&has).to_device(device);
    let g = input.reshape([-1]).index_select(0, &idx);
    (&g * &has + (-&has + 1.0) * fallback).reshape(size)
}

/// Hole filling by reconstruction from the border (paper eq. for m^(t+1)):
/// β = 1 − α_safe, the marker starts as β on the image border, and
/// α_fill = 1 − m*. Pixels the border cannot reach become 1. `alpha_safe` is `[H, W]`.
pub(crate) fn fill_holes(alpha_safe: &Tensor) -> Tensor {
    let size = alpha_safe.size();
    let (h, w) = (size[0] as usize, size[1] as usize);
    let mut src = Vec::new();
    fill_sources(&to_vec(alpha_safe), h, w, &mut src);
    let src: Vec<Option<u32>> = src.iter().map(|&s| (s != NONE).then_some(s)).collect();
    // 1 − m* = 1 − β[src] = α_safe[src]; unreached pixels are holes: 1.
    gather_sources(alpha_safe, &src, 1.0)
}

/// The hole fill of `alpha_safe` (`H × W`) as sources: per pixel, the pixel
/// whose value the filled image holds there, or [`NONE`] for a hole (value 1).
pub(crate) fn fill_sources(alpha_safe: &[f32], h: usize, w: usize, out: &mut Vec<u32>) {
    let beta: Vec<f32> = alpha_safe.iter().map(|v| 1.0 - v).collect();
    let mut marker = vec![0f32; h * w];
    for y in 0..h {
        for x in 0..w {
            if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                marker[y * w + x] = beta[y * w + x];
            }
        }
    }
    let (_, src) = reconstruct_raw(&beta, &marker, h, w);
    *out = src;
}

/// Soft connectivity c(x) of the main component of `alpha` (`[H, W]`, detached):
/// the reconstruction of `alpha` from a seed (the largest 8-connected component
/// of α > 0.5), so pixels joined to the main body get ≈ their α and detached
/// blobs get the weakest link of their best path to it.
pub(crate) fn connectivity(alpha: &Tensor) -> Tensor {
    let size = alpha.size();
    let (h, w) = (size[0] as usize, size[1] as usize);
    let c = connectivity_values(&to_vec(alpha), h, w);
    Tensor::from_slice(&c)
        .reshape([h as i64, w as i64])
        .to_device(alpha.device())
}

/// [`connectivity`] of an `H × W` image in plain values.
pub(crate) fn connectivity_values(a: &[f32], h: usize, w: usize) -> Vec<f32> {
    let seed = largest_component(a, h, w, 0.5);
    let marker: Vec<f32> = a
        .iter()
        .zip(&seed)
        .map(|(v, s)| if *s { *v } else { 0.0 })
        .collect();
    reconstruct_raw(a, &marker, h, w).0
}

/// The largest 8-connected component of `v > thr` (the first found in
/// raster order among equals); every pixel when no pixel is above `thr`,
/// so that an image without a body counts as all one piece.
pub(crate) fn largest_component(v: &[f32], h: usize, w: usize, thr: f32) -> Vec<bool> {
    let n = h * w;
    if v.len() < n || n == 0 {
        return vec![false; n];
    }
    let body: Vec<bool> = v[..n].iter().map(|&x| x > thr).collect();
    let c = flood::components(&body, w, h, Neighbours::Eight);
    // The first of the largest, in raster order.
    let mut best: Option<(usize, u32)> = None;
    for (l, &size) in c.sizes.iter().enumerate() {
        if best.is_none_or(|(b, _)| size > b) {
            best = Some((size, l as u32));
        }
    }
    match best {
        Some((_, l)) => c.labels.iter().map(|&x| x == l).collect(),
        None => vec![true; n],
    }
}

/// A float tensor's values on the CPU, row-major.
pub(crate) fn to_vec(t: &Tensor) -> Vec<f32> {
    let flat = t
        .detach()
        .to_kind(Kind::Float)
        .to_device(tch::Device::Cpu)
        .reshape([-1]);
    Vec::<f32>::try_from(&flat).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(h: usize, w: usize, f: impl Fn(usize, usize) -> f32) -> Tensor {
        let v: Vec<f32> = (0..h * w).map(|i| f(i % w, i / w)).collect();
        Tensor::from_slice(&v).reshape([h as i64, w as i64])
    }

    /// Reconstruction by its definition: m ← min(max over the 3×3 box of m,
    /// mask) until nothing changes.
    fn reconstruct_by_iteration(mask: &[f32], marker: &[f32], h: usize, w: usize) -> Vec<f32> {
        let mut m: Vec<f32> = marker.iter().zip(mask).map(|(a, b)| a.min(*b)).collect();
        loop {
            let mut next = m.clone();
            for y in 0..h {
                for x in 0..w {
                    let mut best = m[y * w + x];
                    for yy in y.saturating_sub(1)..(y + 2).min(h) {
                        for xx in x.saturating_sub(1)..(x + 2).min(w) {
                            best = best.max(m[yy * w + xx]);
                        }
                    }
                    next[y * w + x] = best.min(mask[y * w + x]);
                }
            }
            if next == m {
                return m;
            }
            m = next;
        }
    }

    #[test]
    fn reconstruction_matches_its_definition_and_names_true_sources() {
        let (h, w) = (23, 31);
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32
        };
        for round in 0..6 {
            // Plateaus (quantised values) make ties, which the sources must survive.
            let mask: Vec<f32> = (0..h * w).map(|_| (rnd() * 5.0).floor() / 4.0).collect();
            let marker: Vec<f32> = (0..h * w)
                .map(|i| if i % (7 + round) == 0 { rnd() } else { 0.0 })
                .collect();
            let (values, sources) = reconstruct(&mask, &marker, h, w);
            assert_eq!(
                values,
                reconstruct_by_iteration(&mask, &marker, h, w),
                "round {round}"
            );
            for (i, (v, s)) in values.iter().zip(&sources).enumerate() {
                match s {
                    Some(s) => {
                        let s = *s as usize;
                        assert!(
                            *v == mask[s] || *v == marker[s].min(mask[s]),
                            "pixel {i} holds {v}, its source {s} has mask {} and marker {}",
                            mask[s],
                            marker[s]
                        );
                    }
                    None => assert_eq!(*v, 0.0, "pixel {i} has a value but no source"),
                }
            }
        }
    }

    #[test]
    fn hole_filling_fills_a_ring() {
        let ring = img(32, 32, |x, y| {
            let d = ((x as f32 - 15.5).powi(2) + (y as f32 - 15.5).powi(2)).sqrt();
            if (7.0..10.0).contains(&d) {
                1.0
            } else {
                0.0
            }
        });
        let filled = to_vec(&fill_holes(&ring));
        assert!(filled[16 * 32 + 16] > 0.99, "centre {}", filled[16 * 32 + 16]);
        assert!(filled[0] < 0.01);
        assert!(filled[16 * 32 + 2] < 0.01);
    }

    #[test]
    fn hole_filling_passes_gradient_to_the_outline() {
        let ring = img(16, 16, |x, y| {
            if (4..12).contains(&x) && (4..12).contains(&y) && !((6..10).contains(&x) && (6..10).contains(&y))
            {
                1.0
            } else {
                0.0
            }
        })
        .set_requires_grad(true);
        let filled = fill_holes(&ring);
        filled.sum(Kind::Float).backward();
        let g = to_vec(&ring.grad());
        // Outline and background pixels hold their own value; hole pixels are constant.
        assert_eq!(g[4 * 16 + 4], 1.0);
        assert_eq!(g[0], 1.0);
        assert_eq!(g[8 * 16 + 8], 0.0);
    }

    #[test]
    fn soft_dilate_keeps_constants_and_grows_shapes() {
        let c = img(8, 8, |_, _| 0.3).view([1, 1, 8, 8]);
        let d = to_vec(&soft_dilate(&c, 2, 0.1));
        assert!(d.iter().all(|v| (v - 0.3).abs() < 1e-5));
        let dot = img(9, 9, |x, y| if x == 4 && y == 4 { 1.0 } else { 0.0 }).view([1, 1, 9, 9]);
        let d = to_vec(&soft_dilate(&dot, 1, 0.05));
        assert!(d[3 * 9 + 3] > 0.8, "{}", d[3 * 9 + 3]);
        assert!(d[0] < 0.05);
    }

    #[test]
    fn border_band_keeps_a_shape_off_the_border() {
        // A bar two pixels from the left edge: closing alone seals the gap to
        // the edge (the window has no background beyond it), the band does not.
        let (h, w) = (24, 24);
        let bar = img(h, w, |x, y| {
            if (2..6).contains(&x) && (4..20).contains(&y) {
                1.0
            } else {
                0.0
            }
        });
        let x4 = bar.view([1, 1, h as i64, w as i64]);
        let closed = soft_close(&x4, 3, 0.1).view([h as i64, w as i64]);
        let band = border_band(h, w, 3, tch::Device::Cpu);
        let safe = border_safe_close(&x4, &band, 3, 0.1).view([h as i64, w as i64]);
        let gap = 12 * w; // pixel (0, 12): between the bar and the edge
        assert!(
            to_vec(&fill_holes(&closed))[gap] > 0.5,
            "plain close should seal the gap"
        );
        assert!(
            to_vec(&fill_holes(&safe))[gap] < 0.5,
            "the band must keep the gap open"
        );
    }

    #[test]
    fn connectivity_marks_detached_blobs() {
        let v = img(20, 20, |x, y| {
            if (2..10).contains(&x) && (2..10).contains(&y) || (15..17).contains(&x) && (15..17).contains(&y)
            {
                1.0
            } else {
                0.0
            }
        });
        let c = to_vec(&connectivity(&v));
        assert!(c[5 * 20 + 5] > 0.99);
        assert!(c[15 * 20 + 15] < 0.01);
    }
}

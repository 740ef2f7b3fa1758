//! Glyph rasterisation and augmentation for training and evaluation.
//!
//! A glyph (outline or skeleton, in its font frame) is warped in font units
//! (affine: rotation, shear, anisotropic scale, translation about the glyph
//! centre, plus a smooth elastic displacement), drawn into a binary mask
//! covering its crop square at some resolution (outlines: coverage thresholded;
//! skeletons: capsules of a radius), thickened or thinned by an exact Euclidean
//! dilation/erosion, and finally sampled with [`crop_ink`] — upright, cropped
//! to its ink, in a square — the crop Stage 2's glyphs and Stage 1's letters
//! are judged by, so training crops and product crops go through one code path.

use ab_glyph_rasterizer::{point, Rasterizer};
use rand::Rng;

use super::crop::{crop_ink, ink_square};
use super::glyphs::{Glyph, Pt, Shape};
use crate::readability::{MaskRect, BASELINE, CAP_TOP, CROP_CENTRE_Y, CROP_SIDE};

/// Font-unit position of the em-box square's top-left corner for a glyph of
/// `advance` font units (the square [`Canvas::new`] covers).
fn crop_origin(advance: f32) -> [f64; 2] {
    let half = CROP_SIDE as f64 / 2.0;
    [advance as f64 / 2.0 - half, CROP_CENTRE_Y as f64 - half]
}

/// A geometric distortion in font units: `p -> c + A (p - c) + t + elastic(p)`.
#[derive(Clone, Debug)]
pub(crate) struct Warp {
    pub(crate) centre: Pt,
    pub(crate) a: [f32; 4],
    pub(crate) t: Pt,
    /// Elastic terms: (wave vector, phase, amplitude vector) of
    /// `amp * sin(k . p + phase)`.
    pub(crate) waves: Vec<([f32; 2], f32, [f32; 2])>,
}

/// Ranges of the random augmentation.
#[derive(Clone, Debug)]
pub struct AugmentRanges {
    /// Rotation range, degrees (±).
    pub rotate_deg: f32,
    /// Horizontal shear range (±).
    pub shear: f32,
    /// Horizontal and vertical scale factor ranges.
    pub scale_x: (f32, f32),
    /// The vertical one.
    pub scale_y: (f32, f32),
    /// Translation in font units (each axis, ±).
    pub translate: f32,
    /// Elastic amplitude per wave in font units (3 waves).
    pub elastic: f32,
}

impl Default for AugmentRanges {
    fn default() -> Self {
        AugmentRanges {
            rotate_deg: 25.0,
            shear: 0.35,
            scale_x: (0.6, 1.5),
            scale_y: (0.65, 1.7),
            translate: 1.5,
            elastic: 1.2,
        }
    }
}

impl Warp {
    /// No distortion.
    pub(crate) fn identity() -> Warp {
        Warp {
            centre: [0.0, 0.0],
            a: [1.0, 0.0, 0.0, 1.0],
            t: [0.0, 0.0],
            waves: Vec::new(),
        }
    }

    /// A random distortion about the centre of a glyph box of width `advance`.
    pub(crate) fn random<R: Rng>(rng: &mut R, advance: f32, r: &AugmentRanges) -> Warp {
        let th = rng.gen_range(-r.rotate_deg..=r.rotate_deg).to_radians();
        let sh = rng.gen_range(-r.shear..=r.shear);
        let sx = rng.gen_range(r.scale_x.0..=r.scale_x.1);
        let sy = rng.gen_range(r.scale_y.0..=r.scale_y.1);
        let (s, c) = th.sin_cos();
        // A = R(th) * [[1, sh], [0, 1]] * diag(sx, sy)
        let m = [sx, sh * sy, 0.0, sy];
        let a = [
            c * m[0] - s * m[2],
            c * m[1] - s * m[3],
            s * m[0] + c * m[2],
            s * m[1] + c * m[3],
        ];
        let t = [
            rng.gen_range(-r.translate..=r.translate),
            rng.gen_range(-r.translate..=r.translate),
        ];
        let mut waves = Vec::new();
        if r.elastic > 0.0 {
            for _ in 0..3 {
                let lambda = rng.gen_range(10.0f32..28.0);
                let dir = rng.gen_range(0.0f32..std::f32::consts::TAU);
                let k = std::f32::consts::TAU / lambda;
                let amp = [
                    rng.gen_range(-r.elastic..=r.elastic),
                    rng.gen_range(-r.elastic..=r.elastic),
                ];
                waves.push((
                    [k * dir.cos(), k * dir.sin()],
                    rng.gen_range(0.0..std::f32::consts::TAU),
                    amp,
                ));
            }
        }
        let centre = [advance / 2.0, (CAP_TOP + BASELINE) / 2.0];
        Warp { centre, a, t, waves }
    }

    pub(crate) fn apply(&self, p: Pt) -> Pt {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let mut q = [
            self.centre[0] + self.a[0] * dx + self.a[1] * dy + self.t[0],
            self.centre[1] + self.a[2] * dx + self.a[3] * dy + self.t[1],
        ];
        for (k, phase, amp) in &self.waves {
            let s = (k[0] * p[0] + k[1] * p[1] + phase).sin();
            q[0] += amp[0] * s;
            q[1] += amp[1] * s;
        }
        q
    }
}

/// A square binary mask over a glyph's crop square, `size` pixels a side,
/// `scale` pixels per font unit, plus a sub-pixel offset.
#[derive(Clone, Debug)]
pub(crate) struct Canvas {
    pub(crate) size: usize,
    pub(crate) scale: f64,
    pub(crate) origin: [f64; 2],
    pub(crate) offset: [f64; 2],
}

impl Canvas {
    /// The canvas of `size` pixels over the crop square of a glyph of `advance`.
    pub(crate) fn new(size: usize, advance: f32, offset: [f64; 2]) -> Canvas {
        let size = size.max(1);
        Canvas {
            size,
            scale: size as f64 / CROP_SIDE as f64,
            origin: crop_origin(advance),
            offset,
        }
    }

    fn to_px(&self, p: Pt) -> [f32; 2] {
        [
            ((p[0] as f64 - self.origin[0]) * self.scale + self.offset[0]) as f32,
            ((p[1] as f64 - self.origin[1]) * self.scale + self.offset[1]) as f32,
        ]
    }

    /// Samples `ink` (this canvas' mask) into the scorer's image-frame crop.
    pub(crate) fn crop(&self, ink: &[bool]) -> Vec<f32> {
        crop_ink(&MaskRect {
            x0: 0,
            y0: 0,
            width: self.size,
            height: self.size,
            ink,
        })
    }
}
impl Canvas {
    /// A canvas of `size` pixels over the ink square of the font-unit box
    /// `[lo, hi]` with some room to spare, so a strongly distorted glyph is
    /// drawn whole at a useful resolution.
    pub(crate) fn around(lo: Pt, hi: Pt, size: usize, offset: [f64; 2]) -> Canvas {
        let (c, side) = ink_square(lo[0] as f64, lo[1] as f64, hi[0] as f64, hi[1] as f64);
        let side = side * 1.1;
        Canvas {
            size: size.max(1),
            scale: size.max(1) as f64 / side,
            origin: [c.x - side / 2.0, c.y - side / 2.0],
            offset,
        }
    }
}

/// The font-unit bounding box of `glyph` after `warp`, grown by `pad`.
pub(crate) fn warped_bounds(glyph: &Glyph, warp: &Warp, pad: f32) -> (Pt, Pt) {
    let mut lo = [f32::INFINITY; 2];
    let mut hi = [f32::NEG_INFINITY; 2];
    let mut add = |p: Pt| {
        let q = warp.apply(p);
        for a in 0..2 {
            lo[a] = lo[a].min(q[a]);
            hi[a] = hi[a].max(q[a]);
        }
    };
    match &glyph.shape {
        Shape::Filled(lines) => lines.iter().for_each(|l| {
            add(l[0]);
            add(l[1]);
        }),
        Shape::Strokes(strokes) => strokes.iter().flatten().for_each(|&p| add(p)),
    }
    if !lo[0].is_finite() {
        return ([0.0, 0.0], [glyph.advance.max(1.0), BASELINE]);
    }
    // Elastic waves move points between the sampled ones by up to their amplitude.
    let wave: f32 = warp.waves.iter().map(|w| w.2[0].abs().max(w.2[1].abs())).sum();
    let pad = pad + wave;
    ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
}

/// Fills closed contours (line segments, font units) after `warp`, thresholding
/// the anti-aliased coverage at `threshold`.
pub(crate) fn fill_lines(lines: &[[Pt; 2]], warp: &Warp, canvas: &Canvas, threshold: f32) -> Vec<bool> {
    let n = canvas.size;
    let mut r = Rasterizer::new(n, n);
    // The rasterizer accumulates along rows, so keep x inside the raster.
    let xmax = n as f32 - 1e-3;
    let px = |p: Pt| {
        let q = canvas.to_px(warp.apply(p));
        point(q[0].clamp(0.0, xmax), q[1])
    };
    for l in lines {
        r.draw_line(px(l[0]), px(l[1]));
    }
    let mut ink = vec![false; n * n];
    r.for_each_pixel(|i, a| {
        if let Some(v) = ink.get_mut(i) {
            *v = a >= threshold;
        }
    });
    ink
}

/// Draws polylines (font units) after `warp` as capsules of `radius` font units
/// (a pixel is ink when its centre is within the radius of a segment).
pub(crate) fn draw_strokes(strokes: &[Vec<Pt>], radius: f32, warp: &Warp, canvas: &Canvas, ink: &mut [bool]) {
    let n = canvas.size;
    let rad = (radius as f64 * canvas.scale) as f32;
    let r2 = rad * rad;
    for stroke in strokes {
        // Subdivide so the elastic warp bends long segments.
        let mut pts: Vec<[f32; 2]> = Vec::new();
        for (i, &p) in stroke.iter().enumerate() {
            if i > 0 {
                let q = stroke[i - 1];
                let len = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                let steps = if warp.waves.is_empty() {
                    1
                } else {
                    (len / 1.5).ceil().max(1.0) as usize
                };
                for k in 1..steps {
                    let t = k as f32 / steps as f32;
                    pts.push(canvas.to_px(warp.apply([q[0] + t * (p[0] - q[0]), q[1] + t * (p[1] - q[1])])));
                }
            }
            pts.push(canvas.to_px(warp.apply(p)));
        }
        if pts.len() == 1 {
            let p = pts[0];
            pts.push(p);
        }
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let x_lo = ((a[0].min(b[0]) - rad).floor().max(0.0)) as usize;
            let y_lo = ((a[1].min(b[1]) - rad).floor().max(0.0)) as usize;
            let x_hi = ((a[0].max(b[0]) + rad).ceil().min(n as f32)).max(0.0) as usize;
            let y_hi = ((a[1].max(b[1]) + rad).ceil().min(n as f32)).max(0.0) as usize;
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            for y in y_lo..y_hi {
                let py = y as f32 + 0.5;
                for x in x_lo..x_hi {
                    let pxf = x as f32 + 0.5;
                    let t = if len2 > 0.0 {
                        (((pxf - a[0]) * dx + (py - a[1]) * dy) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let (ex, ey) = (pxf - a[0] - t * dx, py - a[1] - t * dy);
                    if ex * ex + ey * ey <= r2 {
                        ink[y * n + x] = true;
                    }
                }
            }
        }
    }
}

/// 1-D squared distance transform (Felzenszwalb & Huttenlocher) of `f` into `d`.
fn edt_1d(f: &[f32], d: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    let s_of = |q: usize, p: usize| {
        ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) / (2.0 * (q as f32 - p as f32))
    };
    for q in 1..n {
        let mut s = s_of(q, v[k]);
        // z[0] is -inf, so this stops at k = 0 at the latest.
        while s <= z[k] {
            k -= 1;
            s = s_of(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        *dq = (q as f32 - p as f32).powi(2) + f[p];
    }
}

/// Squared Euclidean distance (pixels) from each pixel to the nearest pixel
/// whose value in `mask` equals `target` (`f32::MAX`-ish when there is none).
pub(crate) fn sq_distance_to(mask: &[bool], n: usize, target: bool) -> Vec<f32> {
    const FAR: f32 = 1e12;
    let mut g: Vec<f32> = mask
        .iter()
        .map(|&m| if m == target { 0.0 } else { FAR })
        .collect();
    let (mut f, mut d) = (vec![0.0f32; n], vec![0.0f32; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0f32; n + 1]);
    for x in 0..n {
        for y in 0..n {
            f[y] = g[y * n + x];
        }
        edt_1d(&f, &mut d, &mut v, &mut z);
        for y in 0..n {
            g[y * n + x] = d[y];
        }
    }
    for y in 0..n {
        f.copy_from_slice(&g[y * n..(y + 1) * n]);
        edt_1d(&f, &mut d, &mut v, &mut z);
        g[y * n..(y + 1) * n].copy_from_slice(&d);
    }
    g
}

/// Grows (`delta_px > 0`) or shrinks (`< 0`) the ink of a square mask by a
/// Euclidean distance in pixels.
pub(crate) fn morph(mask: &[bool], n: usize, delta_px: f32) -> Vec<bool> {
    if delta_px == 0.0 || mask.len() != n * n {
        return mask.to_vec();
    }
    let r2 = delta_px * delta_px;
    if delta_px > 0.0 {
        sq_distance_to(mask, n, true).iter().map(|&d| d <= r2).collect()
    } else {
        sq_distance_to(mask, n, false).iter().map(|&d| d > r2).collect()
    }
}

/// How a glyph is to be drawn.
#[derive(Clone, Debug)]
pub(crate) struct Style {
    pub(crate) warp: Warp,
    /// Skeleton glyphs: capsule radius in font units.
    pub(crate) radius: f32,
    /// Outline glyphs: dilation (> 0) or erosion (< 0) in font units.
    pub(crate) delta: f32,
    /// Outline glyphs: coverage threshold for the binary mask.
    pub(crate) threshold: f32,
}

impl Style {
    /// Undistorted, radius `radius` for skeletons, unchanged outlines.
    pub(crate) fn clean(radius: f32) -> Style {
        Style {
            warp: Warp::identity(),
            radius,
            delta: 0.0,
            threshold: 0.5,
        }
    }
}

/// The binary mask of `glyph` drawn with `style` on `canvas`.
pub(crate) fn render_mask(glyph: &Glyph, style: &Style, canvas: &Canvas) -> Vec<bool> {
    let n = canvas.size;
    match &glyph.shape {
        Shape::Filled(lines) => {
            let ink = fill_lines(lines, &style.warp, canvas, style.threshold);
            if style.delta == 0.0 {
                return ink;
            }
            let delta_px = (style.delta as f64 * canvas.scale) as f32;
            let out = morph(&ink, n, delta_px);
            // Do not let erosion wipe out thin glyphs.
            let before = ink.iter().filter(|&&b| b).count();
            let after = out.iter().filter(|&&b| b).count();
            if delta_px < 0.0 && after * 2 < before {
                ink
            } else {
                out
            }
        }
        Shape::Strokes(strokes) => {
            let mut ink = vec![false; n * n];
            draw_strokes(strokes, style.radius, &style.warp, canvas, &mut ink);
            ink
        }
    }
}

/// `glyph` drawn with `style` on `canvas`, as a crop.
pub(crate) fn render_crop(glyph: &Glyph, style: &Style, canvas: &Canvas) -> Vec<f32> {
    canvas.crop(&render_mask(glyph, style, canvas))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::readability::CROP_PX;

    fn brute(mask: &[bool], n: usize) -> Vec<f32> {
        (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f32, (i / n) as f32);
                (0..n * n)
                    .filter(|&j| mask[j])
                    .map(|j| ((j % n) as f32 - x).powi(2) + ((j / n) as f32 - y).powi(2))
                    .fold(1e12, f32::min)
            })
            .collect()
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let n = 17;
        let mask: Vec<bool> = (0..n * n).map(|i| (i * 7919) % 23 == 0).collect();
        assert_eq!(sq_distance_to(&mask, n, true), brute(&mask, n));
    }

    #[test]
    fn strokes_and_fills_render_in_place() {
        let canvas = Canvas::new(128, 20.0, [0.0, 0.0]);
        let g = Glyph {
            ch: 'l',
            advance: 20.0,
            shape: Shape::Strokes(vec![vec![[10.0, 1.0], [10.0, 22.0]]]),
        };
        let crop = render_crop(&g, &Style::clean(1.5), &canvas);
        let ink: f32 = crop.iter().sum();
        // A capsule 3 units wide and 24 tall fills the crop's height less the
        // margin: 32 / (24 · 1.24) ≈ 1.075 px per unit, 70 units² ≈ 81 px.
        assert!((ink - 81.0).abs() < 10.0, "{ink}");
        assert!(
            crop[16 * CROP_PX + 16] > 0.9 && crop[16 * CROP_PX + 4] == 0.0,
            "centred bar"
        );
        let square = vec![
            [[5.0, 5.0], [15.0, 5.0]],
            [[15.0, 5.0], [15.0, 15.0]],
            [[15.0, 15.0], [5.0, 15.0]],
            [[5.0, 15.0], [5.0, 5.0]],
        ];
        let g = Glyph {
            ch: 'o',
            advance: 20.0,
            shape: Shape::Filled(square),
        };
        // A filled square fills the crop less its margin: (32 / 1.24)² ≈ 666 px.
        let ink: f32 = render_crop(&g, &Style::clean(0.0), &canvas).iter().sum();
        assert!((ink - 666.0).abs() < 30.0, "{ink}");
        // Grown, it is scaled back to the same square, only its corners round.
        let mut st = Style::clean(0.0);
        st.delta = 2.0;
        let grown: f32 = render_crop(&g, &st, &canvas).iter().sum();
        assert!(grown < ink && grown > 0.9 * ink, "{grown} vs {ink}");
    }
}

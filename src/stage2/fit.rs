//! Hull-guided skeleton fitting: the letter's readable template skeleton is
//! placed onto the mass Stage 2 allocated to it.
//!
//! 1. Affine fit by moments: the template's rasterised capsules and the support
//!    are matched in mean and covariance with the symmetric (rotation-free)
//!    map A Σ_t A = Σ_s — the Gaussian optimal-transport map, i.e. the smallest
//!    affine motion that matches the two mass distributions. Its scales are
//!    clamped so a stray support cannot squash a letter flat.
//! 2. A few refinement iterations: each joint moves toward the mean of the
//!    support pixels nearest to its incident segments (offsets taken
//!    perpendicular to the segment, so strokes neither grow into their round
//!    caps nor shrink), the displacements are Laplacian-smoothed over the
//!    edge graph, capped in total, and every joint is kept inside the hull Π_k.

use kurbo::{Affine, Point, Vec2};

use super::geom::{linear_about, mat_mul, project_on_segment, sym_apply};
use super::hull;
use super::raster::{BoxMask, NONE};
use super::regions::{nearest_segments, Segment};

/// Settings of one fit, in output pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FitParams {
    pub iterations: usize,
    pub step: f64,
    pub smoothing: f64,
    pub max_scale: f64,
    /// Largest distance a joint may move away from its affine-fitted position.
    pub max_shift: f64,
}

/// First and second moments of a pixel set (pixel centres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Moments {
    pub mean: Point,
    pub cxx: f64,
    pub cxy: f64,
    pub cyy: f64,
    pub count: usize,
}

/// Moments of a mask's ink, or `None` if it has none. The 1/12 px² of a
/// pixel's own extent keeps one-pixel-wide sets non-degenerate.
pub(crate) fn moments(mask: &BoxMask) -> Option<Moments> {
    let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
    for (x, y) in mask.pixels() {
        n += 1;
        sx += x as f64 + 0.5;
        sy += y as f64 + 0.5;
    }
    if n == 0 {
        return None;
    }
    let mean = Point::new(sx / n as f64, sy / n as f64);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for (x, y) in mask.pixels() {
        let d = Point::new(x as f64 + 0.5, y as f64 + 0.5) - mean;
        cxx += d.x * d.x;
        cxy += d.x * d.y;
        cyy += d.y * d.y;
    }
    let k = 1.0 / n as f64;
    Some(Moments {
        mean,
        cxx: cxx * k + 1.0 / 12.0,
        cxy: cxy * k,
        cyy: cyy * k + 1.0 / 12.0,
        count: n,
    })
}

/// The affine map taking the template mass `t` onto the support mass `s`:
/// x -> m_s + A (x - m_t) with A symmetric positive definite,
/// A = Σ_t^{-1/2} (Σ_t^{1/2} Σ_s Σ_t^{1/2})^{1/2} Σ_t^{-1/2}, eigenvalues
/// clamped to [1 / max_scale, max_scale].
pub(crate) fn moment_fit(t: &Moments, s: &Moments, max_scale: f64) -> Affine {
    let pos = |l: f64| l.max(1e-9);
    let t_half = sym_apply(t.cxx, t.cxy, t.cyy, |l| pos(l).sqrt());
    let t_inv_half = sym_apply(t.cxx, t.cxy, t.cyy, |l| 1.0 / pos(l).sqrt());
    let s_mat = [[s.cxx, s.cxy], [s.cxy, s.cyy]];
    let inner = mat_mul(mat_mul(t_half, s_mat), t_half);
    // `inner` is symmetric up to rounding; average the off-diagonals.
    let off = 0.5 * (inner[0][1] + inner[1][0]);
    let inner_half = sym_apply(inner[0][0], off, inner[1][1], |l| pos(l).sqrt());
    let a = mat_mul(mat_mul(t_inv_half, inner_half), t_inv_half);
    let off = 0.5 * (a[0][1] + a[1][0]);
    let lo = 1.0 / max_scale;
    let a = sym_apply(a[0][0], off, a[1][1], |l| l.clamp(lo, max_scale));
    let fit = linear_about(a, t.mean, s.mean);
    if fit.is_finite() {
        fit
    } else {
        Affine::translate(s.mean - t.mean)
    }
}

/// Moves `joints` toward the support mass (see the module docs). `base` are
/// the affine-fitted positions the total motion is measured from.
pub(crate) fn refine(
    joints: &mut [Point],
    segs: &[[usize; 2]],
    support: &BoxMask,
    hull_pts: &[Point],
    p: &FitParams,
) {
    let n = joints.len();
    if n == 0 || segs.is_empty() || support.area() == 0 || p.iterations == 0 {
        return;
    }
    let base = joints.to_vec();
    let mut neighbours = vec![Vec::new(); n];
    for &[i, j] in segs {
        if i != j && i < n && j < n {
            neighbours[i].push(j);
            neighbours[j].push(i);
        }
    }
    let rect = support.rect();
    for _ in 0..p.iterations {
        let segments: Vec<Segment> = segs
            .iter()
            .map(|&[i, j]| Segment {
                a: joints[i],
                b: joints[j],
                letter: 0,
            })
            .collect();
        let (seg_of, _) = nearest_segments(&segments, rect, Some(&support.ink));
        let mut acc = vec![Vec2::ZERO; n];
        let mut weight = vec![0.0f64; n];
        for (k, &s) in seg_of.iter().enumerate() {
            if s == NONE {
                continue;
            }
            let [i, j] = segs[s as usize];
            let (a, b) = (joints[i], joints[j]);
            let px = Point::new(
                (rect.x0 + k % rect.width()) as f64 + 0.5,
                (rect.y0 + k / rect.width()) as f64 + 0.5,
            );
            let (t, q) = project_on_segment(px, a, b);
            let mut off = px - q;
            let len = a.distance(b);
            if len > 1e-9 {
                let u = (b - a) * (1.0 / len);
                off = off - u * off.dot(u);
            }
            acc[i] += off * (1.0 - t);
            weight[i] += 1.0 - t;
            acc[j] += off * t;
            weight[j] += t;
        }
        let step: Vec<Vec2> = (0..n)
            .map(|i| {
                if weight[i] > 1e-9 {
                    acc[i] * (p.step / weight[i])
                } else {
                    Vec2::ZERO
                }
            })
            .collect();
        for i in 0..n {
            let mut d = step[i];
            if !neighbours[i].is_empty() {
                let mean = neighbours[i].iter().fold(Vec2::ZERO, |m, &j| m + step[j])
                    * (1.0 / neighbours[i].len() as f64);
                d = d * (1.0 - p.smoothing) + mean * p.smoothing;
            }
            let mut q = joints[i] + d;
            let shift = q - base[i];
            let len = shift.hypot();
            if len > p.max_shift {
                q = base[i] + shift * (p.max_shift / len);
            }
            joints[i] = hull::project_into(hull_pts, q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage2::geom::tests::assert_approx;
    use crate::stage2::raster::{skeleton_mask, PixRect};

    const L: [[usize; 2]; 2] = [[0, 1], [1, 2]];

    fn ell(origin: Point, s: f64) -> Vec<Point> {
        vec![
            origin,
            origin + Vec2::new(0.0, 60.0 * s),
            origin + Vec2::new(40.0 * s, 60.0 * s),
        ]
    }

    fn params() -> FitParams {
        FitParams {
            iterations: 8,
            step: 0.5,
            smoothing: 0.5,
            max_scale: 3.0,
            max_shift: 10.0,
        }
    }

    /// Affine fit followed by refinement, as the pipeline does it.
    fn fit(template: &[Point], support: &BoxMask, r: f64) -> Vec<Point> {
        let clip = PixRect::full(200, 200);
        let t_mass = skeleton_mask(template, &L, r, clip);
        let a = moment_fit(
            &moments(&t_mass).expect("mass"),
            &moments(support).expect("mass"),
            3.0,
        );
        let h = hull::pixel_hull(support.row_extents());
        let mut j: Vec<Point> = template.iter().map(|&p| hull::project_into(&h, a * p)).collect();
        refine(&mut j, &L, support, &h, &params());
        j
    }

    fn max_error(a: &[Point], b: &[Point]) -> f64 {
        a.iter().zip(b).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max)
    }

    #[test]
    fn matching_template_stays_put() {
        let t = ell(Point::new(50.0, 40.0), 1.0);
        let support = skeleton_mask(&t, &L, 6.0, PixRect::full(200, 200));
        let j = fit(&t, &support, 6.0);
        let e = max_error(&j, &t);
        assert!(e < 1.0, "moved by {e}: {j:?}");
    }

    #[test]
    fn offset_and_scaled_template_moves_onto_support() {
        let truth = ell(Point::new(60.0, 50.0), 1.3);
        let support = skeleton_mask(&truth, &L, 6.0, PixRect::full(200, 200));
        let t = ell(Point::new(30.0, 20.0), 1.0);
        let j = fit(&t, &support, 6.0);
        let e = max_error(&j, &truth);
        assert!(e < 4.0, "error {e}: {j:?} vs {truth:?}");
        let before = max_error(&t, &truth);
        assert!(e < 0.1 * before, "error {e} vs {before} before fitting");
        let h = hull::pixel_hull(support.row_extents());
        assert!(j.iter().all(|&p| hull::contains(&h, p)));
    }

    #[test]
    fn refinement_pulls_a_shifted_stroke_back() {
        // An "I" whose support is 3 px to the right: refinement alone (no
        // affine) recentres it.
        let truth = vec![Point::new(53.0, 20.0), Point::new(53.0, 90.0)];
        let support = skeleton_mask(&truth, &[[0, 1]], 6.0, PixRect::full(120, 120));
        let h = hull::pixel_hull(support.row_extents());
        let mut j = vec![Point::new(50.0, 20.0), Point::new(50.0, 90.0)];
        refine(&mut j, &[[0, 1]], &support, &h, &params());
        for (p, q) in j.iter().zip(&truth) {
            assert_approx(p.x, q.x, 0.3);
            // Along the stroke nothing pulls.
            assert_approx(p.y, q.y, 1e-9);
        }
    }

    #[test]
    fn moment_fit_scales_are_clamped() {
        let t = Moments {
            mean: Point::ZERO,
            cxx: 100.0,
            cxy: 0.0,
            cyy: 100.0,
            count: 1,
        };
        let s = Moments {
            mean: Point::new(5.0, 5.0),
            cxx: 1e6,
            cxy: 0.0,
            cyy: 1e-6,
            count: 1,
        };
        let a = moment_fit(&t, &s, 3.0);
        assert_approx(a.as_coeffs()[0], 3.0, 1e-9);
        assert_approx(a.as_coeffs()[3], 1.0 / 3.0, 1e-9);
        assert_approx((a * Point::ZERO).x, 5.0, 1e-9);
    }

    #[test]
    fn identical_moments_give_identity() {
        let m = Moments {
            mean: Point::new(3.0, 4.0),
            cxx: 20.0,
            cxy: 5.0,
            cyy: 9.0,
            count: 10,
        };
        let a = moment_fit(&m, &m, 3.0);
        for (got, want) in a.as_coeffs().iter().zip(Affine::IDENTITY.as_coeffs()) {
            assert_approx(*got, want, 1e-9);
        }
    }
}

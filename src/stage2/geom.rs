//! The small geometry Stage 2 needs on top of kurbo's `Point`, `Vec2`,
//! `Affine` and `Rect` (output pixels, x right, y down): segment queries,
//! bounds, and the symmetric 2×2 algebra of the moment fit.

use kurbo::{Affine, Point, Rect};

/// Closest point to `p` on segment `a`–`b`: (parameter t in [0, 1], point).
/// A zero-length segment returns (0, a).
pub(crate) fn project_on_segment(p: Point, a: Point, b: Point) -> (f64, Point) {
    let d = b - a;
    let l2 = d.hypot2();
    if l2 <= 1e-18 {
        return (0.0, a);
    }
    let t = ((p - a).dot(d) / l2).clamp(0.0, 1.0);
    (t, a + d * t)
}

/// Distance from `p` to segment `a`–`b`.
pub(crate) fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    p.distance(project_on_segment(p, a, b).1)
}

/// Shoelace area Σ (xᵢ yᵢ₊₁ − xᵢ₊₁ yᵢ) / 2 of a closed loop: positive when
/// it turns clockwise on screen (y down), as Stage 2's hulls and outer
/// contours do; negative for holes.
pub(crate) fn shoelace_area(pts: &[Point]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| pts[i].to_vec2().cross(pts[(i + 1) % n].to_vec2()))
        .sum::<f64>()
        * 0.5
}

/// Axis-aligned bounds of points, or `None` for an empty set.
pub(crate) fn bounds(points: &[Point]) -> Option<Rect> {
    let first = *points.first()?;
    Some(
        points
            .iter()
            .fold(Rect::from_points(first, first), |r, &p| r.union_pt(p)),
    )
}

/// The map x -> `to` + m (x - `from`) for a row-major 2×2 matrix m.
pub(crate) fn linear_about(m: [[f64; 2]; 2], from: Point, to: Point) -> Affine {
    let e = to.x - (m[0][0] * from.x + m[0][1] * from.y);
    let f = to.y - (m[1][0] * from.x + m[1][1] * from.y);
    Affine::new([m[0][0], m[1][0], m[0][1], m[1][1], e, f])
}

/// Eigen-decomposition of a symmetric 2×2 matrix [[a, b], [b, c]]:
/// eigenvalues (l1 >= l2) and the unit eigenvector of l1.
pub(crate) fn sym_eigen(a: f64, b: f64, c: f64) -> (f64, f64, kurbo::Vec2) {
    let mean = 0.5 * (a + c);
    let diff = 0.5 * (a - c);
    let rad = (diff * diff + b * b).sqrt();
    let (l1, l2) = (mean + rad, mean - rad);
    // atan2 picks the major axis without dividing by a possibly zero b.
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    (l1, l2, kurbo::Vec2::from_angle(theta))
}

/// f(M) for a symmetric 2×2 matrix M = [[a, b], [b, c]], applying `f` to its
/// eigenvalues; returned row-major.
pub(crate) fn sym_apply(a: f64, b: f64, c: f64, f: impl Fn(f64) -> f64) -> [[f64; 2]; 2] {
    let (l1, l2, v) = sym_eigen(a, b, c);
    let (f1, f2) = (f(l1), f(l2));
    // M = f1 v vᵀ + f2 w wᵀ with w ⟂ v.
    let w = v.turn_90();
    [
        [f1 * v.x * v.x + f2 * w.x * w.x, f1 * v.x * v.y + f2 * w.x * w.y],
        [f1 * v.y * v.x + f2 * w.y * w.x, f1 * v.y * v.y + f2 * w.y * w.y],
    ]
}

pub(crate) fn mat_mul(p: [[f64; 2]; 2], q: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            p[0][0] * q[0][0] + p[0][1] * q[1][0],
            p[0][0] * q[0][1] + p[0][1] * q[1][1],
        ],
        [
            p[1][0] * q[0][0] + p[1][1] * q[1][0],
            p[1][0] * q[0][1] + p[1][1] * q[1][1],
        ],
    ]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Asserts |a - b| <= tol and prints both values when it fails.
    #[track_caller]
    pub(crate) fn assert_approx(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "expected {b}, got {a} (tolerance {tol})");
    }

    #[test]
    fn projection_clamps_to_the_segment() {
        let (t, q) = project_on_segment(Point::new(-3.0, 1.0), Point::ZERO, Point::new(4.0, 0.0));
        assert_approx(t, 0.0, 1e-12);
        assert_approx(q.x, 0.0, 1e-12);
        let d = segment_distance(Point::new(2.0, 3.0), Point::ZERO, Point::new(4.0, 0.0));
        assert_approx(d, 3.0, 1e-12);
        let d = segment_distance(Point::new(1.0, 1.0), Point::ZERO, Point::ZERO);
        assert_approx(d, 2f64.sqrt(), 1e-12);
    }

    #[test]
    fn shoelace_is_positive_clockwise_on_screen() {
        let square = [
            Point::ZERO,
            Point::new(2.0, 0.0),
            Point::new(2.0, 2.0),
            Point::new(0.0, 2.0),
        ];
        assert_approx(shoelace_area(&square), 4.0, 1e-12);
        let mut hole = square;
        hole.reverse();
        assert_approx(shoelace_area(&hole), -4.0, 1e-12);
    }

    #[test]
    fn bounds_cover_every_point() {
        assert_eq!(bounds(&[]), None);
        let r = bounds(&[Point::new(1.0, 5.0), Point::new(-2.0, 3.0), Point::new(4.0, 4.0)]);
        assert_eq!(r, Some(Rect::new(-2.0, 3.0, 4.0, 5.0)));
    }

    #[test]
    fn linear_about_maps_from_onto_to() {
        let a = linear_about(
            [[2.0, 1.0], [0.0, 3.0]],
            Point::new(1.0, 1.0),
            Point::new(5.0, -1.0),
        );
        let p = a * Point::new(1.0, 1.0);
        assert_approx(p.x, 5.0, 1e-12);
        assert_approx(p.y, -1.0, 1e-12);
        let q = a * Point::new(2.0, 1.0);
        assert_approx(q.x, 7.0, 1e-12);
        assert_approx(q.y, -1.0, 1e-12);
    }

    #[test]
    fn symmetric_square_root_squares_back() {
        let (a, b, c) = (5.0, 2.0, 3.0);
        let r = sym_apply(a, b, c, f64::sqrt);
        let m = mat_mul(r, r);
        assert_approx(m[0][0], a, 1e-9);
        assert_approx(m[0][1], b, 1e-9);
        assert_approx(m[1][1], c, 1e-9);
        let id = sym_apply(1.0, 0.0, 1.0, |l| l);
        assert_approx(id[0][1], 0.0, 1e-12);
    }
}

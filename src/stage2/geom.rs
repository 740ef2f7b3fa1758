//! Small 2-D helpers shared by the Stage 2 files.
//!
//! Kept local so that this module needs nothing but std; in the engine they map
//! one-to-one onto kurbo's `Point`/`Vec2`/`Affine` (same coefficient order).

use std::ops::{Add, AddAssign, Mul, Sub};

/// A point or vector in output pixels (x right, y down).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pt {
    pub x: f64,
    pub y: f64,
}

impl Pt {
    pub const ZERO: Pt = Pt { x: 0.0, y: 0.0 };

    pub const fn new(x: f64, y: f64) -> Self {
        Pt { x, y }
    }

    pub fn from_f32(p: [f32; 2]) -> Self {
        Pt::new(f64::from(p[0]), f64::from(p[1]))
    }

    pub fn to_f32(self) -> [f32; 2] {
        [self.x as f32, self.y as f32]
    }

    pub fn dot(self, o: Pt) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// z of the 3-D cross product; > 0 when `o` turns clockwise on screen
    /// (counter-clockwise in y-up maths).
    pub fn cross(self, o: Pt) -> f64 {
        self.x * o.y - self.y * o.x
    }

    pub fn length_sq(self) -> f64 {
        self.dot(self)
    }

    pub fn length(self) -> f64 {
        self.length_sq().sqrt()
    }

    pub fn distance(self, o: Pt) -> f64 {
        (self - o).length()
    }

    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for Pt {
    type Output = Pt;
    fn add(self, o: Pt) -> Pt {
        Pt::new(self.x + o.x, self.y + o.y)
    }
}

impl AddAssign for Pt {
    fn add_assign(&mut self, o: Pt) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Pt {
    type Output = Pt;
    fn sub(self, o: Pt) -> Pt {
        Pt::new(self.x - o.x, self.y - o.y)
    }
}

impl Mul<f64> for Pt {
    type Output = Pt;
    fn mul(self, s: f64) -> Pt {
        Pt::new(self.x * s, self.y * s)
    }
}

/// Closest point to `p` on segment `a`–`b`: (parameter t in [0, 1], point).
/// A zero-length segment returns (0, a).
pub fn project_on_segment(p: Pt, a: Pt, b: Pt) -> (f64, Pt) {
    let d = b - a;
    let l2 = d.length_sq();
    if l2 <= 1e-18 {
        return (0.0, a);
    }
    let t = ((p - a).dot(d) / l2).clamp(0.0, 1.0);
    (t, a + d * t)
}

/// Distance from `p` to segment `a`–`b`.
pub fn segment_distance(p: Pt, a: Pt, b: Pt) -> f64 {
    p.distance(project_on_segment(p, a, b).1)
}

/// Axis-aligned bounds of points: (min, max), or `None` for an empty set.
pub fn bounds(points: &[Pt]) -> Option<(Pt, Pt)> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(lo, hi), p| {
        (
            Pt::new(lo.x.min(p.x), lo.y.min(p.y)),
            Pt::new(hi.x.max(p.x), hi.y.max(p.y)),
        )
    }))
}

/// A 2-D affine map with kurbo's coefficients `[a, b, c, d, e, f]`:
/// (x, y) -> (a x + c y + e, b x + d y + f).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine(pub [f64; 6]);

impl Affine {
    pub const IDENTITY: Affine = Affine([1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);

    pub fn translate(t: Pt) -> Self {
        Affine([1.0, 0.0, 0.0, 1.0, t.x, t.y])
    }

    /// Uniform scale by `s` about `centre`.
    pub fn scale_about(s: f64, centre: Pt) -> Self {
        Affine([s, 0.0, 0.0, s, centre.x * (1.0 - s), centre.y * (1.0 - s)])
    }

    /// The map x -> `to` + m (x - `from`) for a row-major 2×2 matrix m.
    pub fn linear_about(m: [[f64; 2]; 2], from: Pt, to: Pt) -> Self {
        let e = to.x - (m[0][0] * from.x + m[0][1] * from.y);
        let f = to.y - (m[1][0] * from.x + m[1][1] * from.y);
        Affine([m[0][0], m[1][0], m[0][1], m[1][1], e, f])
    }

    pub fn apply(&self, p: Pt) -> Pt {
        let [a, b, c, d, e, f] = self.0;
        Pt::new(a * p.x + c * p.y + e, b * p.x + d * p.y + f)
    }

    /// `self ∘ inner`: apply `inner` first, then `self` (kurbo's `self * inner`).
    pub fn compose(&self, inner: &Affine) -> Affine {
        let [a, b, c, d, e, f] = self.0;
        let [a2, b2, c2, d2, e2, f2] = inner.0;
        Affine([
            a * a2 + c * b2,
            b * a2 + d * b2,
            a * c2 + c * d2,
            b * c2 + d * d2,
            a * e2 + c * f2 + e,
            b * e2 + d * f2 + f,
        ])
    }

    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

/// Eigen-decomposition of a symmetric 2×2 matrix [[a, b], [b, c]]:
/// eigenvalues (l1 >= l2) and the unit eigenvector of l1.
pub fn sym_eigen(a: f64, b: f64, c: f64) -> (f64, f64, Pt) {
    let mean = 0.5 * (a + c);
    let diff = 0.5 * (a - c);
    let rad = (diff * diff + b * b).sqrt();
    let (l1, l2) = (mean + rad, mean - rad);
    // atan2 picks the major axis without dividing by a possibly zero b.
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    (l1, l2, Pt::new(theta.cos(), theta.sin()))
}

/// f(M) for a symmetric 2×2 matrix M = [[a, b], [b, c]], applying `f` to its
/// eigenvalues; returned row-major.
pub fn sym_apply(a: f64, b: f64, c: f64, f: impl Fn(f64) -> f64) -> [[f64; 2]; 2] {
    let (l1, l2, v) = sym_eigen(a, b, c);
    let (f1, f2) = (f(l1), f(l2));
    // M = f1 v vᵀ + f2 w wᵀ with w ⟂ v.
    let w = Pt::new(-v.y, v.x);
    [
        [f1 * v.x * v.x + f2 * w.x * w.x, f1 * v.x * v.y + f2 * w.x * w.y],
        [f1 * v.y * v.x + f2 * w.y * w.x, f1 * v.y * v.y + f2 * w.y * w.y],
    ]
}

pub fn mat_mul(p: [[f64; 2]; 2], q: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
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
        let (t, q) = project_on_segment(Pt::new(-3.0, 1.0), Pt::ZERO, Pt::new(4.0, 0.0));
        assert_approx(t, 0.0, 1e-12);
        assert_approx(q.x, 0.0, 1e-12);
        let d = segment_distance(Pt::new(2.0, 3.0), Pt::ZERO, Pt::new(4.0, 0.0));
        assert_approx(d, 3.0, 1e-12);
        let d = segment_distance(Pt::new(1.0, 1.0), Pt::ZERO, Pt::ZERO);
        assert_approx(d, 2f64.sqrt(), 1e-12);
    }

    #[test]
    fn compose_applies_inner_first() {
        let s = Affine::scale_about(2.0, Pt::ZERO);
        let t = Affine::translate(Pt::new(1.0, 0.0));
        let p = s.compose(&t).apply(Pt::new(1.0, 1.0));
        assert_approx(p.x, 4.0, 1e-12);
        assert_approx(p.y, 2.0, 1e-12);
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

//! Soft limits on what a reader tolerates: rotation, aspect ratio against the
//! template and shear, measured on the letter's whole linear map from font
//! units to the canvas (its pose times the least-squares affine fit of its
//! deformed skeleton to the template).
//!
//! After every update, the part of each measure beyond its limit is pulled
//! back by the fraction `limit_stiffness`: the pose takes rotation and aspect,
//! the skeleton takes shear. A letter inside its limits is not touched.

use kurbo::{Affine, Point};

use crate::layout::Pose;

/// The limits, in the units of `Params` (degrees, ratio, shear factor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PoseLimits {
    pub(crate) max_rotation_deg: f64,
    pub(crate) max_aspect: f64,
    pub(crate) max_shear: f64,
    pub(crate) stiffness: f64,
}

/// A 2×2 matrix `[[a, b], [c, d]]` as the linear map (x, y) -> (a x + b y, c x + d y).
type Mat = [[f64; 2]; 2];

fn mul(p: Mat, q: Mat) -> Mat {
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

fn inverse(m: Mat) -> Option<Mat> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    (det.abs() > 1e-18 && det.is_finite())
        .then(|| [[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]])
}

fn of_affine(a: Affine) -> Mat {
    let c = a.as_coeffs();
    [[c[0], c[2]], [c[1], c[3]]]
}

/// The ridge least-squares linear map B taking the centred template onto the
/// centred joints (directions the template does not span stay identity).
pub(crate) fn skeleton_fit(template: &[Point], joints: &[[f64; 2]]) -> Mat {
    let n = template.len().min(joints.len()).max(1) as f64;
    let tm = template.iter().fold((0.0, 0.0), |s, p| (s.0 + p.x, s.1 + p.y));
    let jm = joints.iter().fold((0.0, 0.0), |s, p| (s.0 + p[0], s.1 + p[1]));
    let (tm, jm) = ((tm.0 / n, tm.1 / n), (jm.0 / n, jm.1 / n));
    // Ridge weight: a small share of the template's own spread.
    let mut tt = [[0.0; 2]; 2];
    let mut qt = [[0.0; 2]; 2];
    for (t, q) in template.iter().zip(joints) {
        let t = [t.x - tm.0, t.y - tm.1];
        let q = [q[0] - jm.0, q[1] - jm.1];
        for i in 0..2 {
            for j in 0..2 {
                tt[i][j] += t[i] * t[j];
                qt[i][j] += q[i] * t[j];
            }
        }
    }
    let ridge = 1e-3 * (tt[0][0] + tt[1][1]).max(1e-9);
    for i in 0..2 {
        tt[i][i] += ridge;
        qt[i][i] += ridge;
    }
    inverse(tt).map_or([[1.0, 0.0], [0.0, 1.0]], |inv| mul(qt, inv))
}

/// QR of a linear map: A = R(θ) · [[a, b], [0, d]] with a > 0; returns (θ, a, b, d).
fn qr(m: Mat) -> (f64, f64, f64, f64) {
    let a = m[0][0].hypot(m[1][0]).max(1e-12);
    let theta = m[1][0].atan2(m[0][0]);
    let b = (m[0][0] * m[0][1] + m[1][0] * m[1][1]) / a;
    let d = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / a;
    (theta, a, b, d)
}

/// Rotation (rad), log aspect ln(a / |d|) and shear b / |d| of a linear map.
pub(crate) fn decompose(m: Mat) -> (f64, f64, f64) {
    let (theta, a, b, d) = qr(m);
    let d = d.abs().max(1e-12);
    (theta, (a / d).ln(), b / d)
}

/// Wraps an angle to [−π, π).
fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

/// Pulls `pose` and `joints` (the letter's local skeleton, font units) back
/// towards the limits. `thin` letters (I, l, 1, ...) have no meaningful
/// aspect: their aspect is left free.
pub(crate) fn apply(
    limits: &PoseLimits,
    pose: &mut Pose,
    joints: &mut [[f64; 2]],
    template: &[Point],
    thin: bool,
) {
    let k = limits.stiffness.clamp(0.0, 1.0);
    if k == 0.0 || template.len() != joints.len() {
        return;
    }
    let b = skeleton_fit(template, joints);
    let (theta, log_aspect, _) = decompose(mul(of_affine(pose.linear()), b));
    let max_rot = limits.max_rotation_deg.to_radians();
    let theta = wrap(theta);
    pose.rot -= k * (theta - theta.clamp(-max_rot, max_rot));
    if !thin {
        // Aspect: shrink the long axis and grow the short one, area kept.
        let max_log = limits.max_aspect.max(1.0).ln();
        let excess = log_aspect - log_aspect.clamp(-max_log, max_log);
        let f = (-k * excess / 2.0).exp();
        pose.sx *= f;
        pose.sy /= f;
    }
    // Shear lives in the skeleton: the pose has none of its own.
    let p = of_affine(pose.linear());
    let (theta2, a2, b2, d2) = qr(mul(p, b));
    let shear = b2 / d2.abs().max(1e-12);
    let excess = shear - shear.clamp(-limits.max_shear, limits.max_shear);
    if excess == 0.0 {
        return;
    }
    let (sin, cos) = theta2.sin_cos();
    let u = [[a2, b2 - k * excess * d2.abs()], [0.0, d2]];
    let target = mul([[cos, -sin], [sin, cos]], u);
    if let Some(p_inv) = inverse(p) {
        apply_linear_change(joints, template, b, mul(p_inv, target));
    }
}

/// Moves joints by (B2 − B)(t − t̄): the skeleton's affine part becomes B2.
fn apply_linear_change(joints: &mut [[f64; 2]], template: &[Point], b: Mat, b2: Mat) {
    let n = template.len().max(1) as f64;
    let tm = template
        .iter()
        .fold((0.0, 0.0), |s, p| (s.0 + p.x / n, s.1 + p.y / n));
    for (q, t) in joints.iter_mut().zip(template) {
        let t = [t.x - tm.0, t.y - tm.1];
        for i in 0..2 {
            q[i] += (b2[i][0] - b[i][0]) * t[0] + (b2[i][1] - b[i][1]) * t[1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> PoseLimits {
        PoseLimits {
            max_rotation_deg: 20.0,
            max_aspect: 2.0,
            max_shear: 0.3,
            stiffness: 0.5,
        }
    }

    /// An "L": a vertical bar and a foot, font units.
    fn ell() -> Vec<Point> {
        (0..=10)
            .map(|i| Point::new(0.0, 2.0 * i as f64))
            .chain((1..=5).map(|i| Point::new(2.0 * i as f64, 20.0)))
            .collect()
    }

    fn joints_of(m: Mat, t: &[Point]) -> Vec<[f64; 2]> {
        t.iter()
            .map(|p| [m[0][0] * p.x + m[0][1] * p.y, m[1][0] * p.x + m[1][1] * p.y])
            .collect()
    }

    #[test]
    fn decompose_reads_back_rotation_aspect_and_shear() {
        let (s, c) = 0.4f64.sin_cos();
        let u = [[3.0, 0.5 * 1.5], [0.0, 1.5]];
        let m = mul([[c, -s], [s, c]], u);
        let (theta, log_aspect, shear) = decompose(m);
        assert!((theta - 0.4).abs() < 1e-9, "{theta}");
        assert!((log_aspect - 2f64.ln()).abs() < 1e-9, "{log_aspect}");
        assert!((shear - 0.5).abs() < 1e-9, "{shear}");
        let t = ell();
        let b = skeleton_fit(&t, &joints_of(m, &t));
        for i in 0..2 {
            for j in 0..2 {
                assert!((b[i][j] - m[i][j]).abs() < 3e-2, "{b:?} vs {m:?}");
            }
        }
    }

    #[test]
    fn limits_hold_after_repeated_pulls_and_spare_letters_inside_them() {
        let t = ell();
        let mut pose = Pose::new(0.5, 0.5, 0.02, 0.08, 0.9);
        let mut joints = joints_of([[1.0, 0.8], [0.0, 1.0]], &t);
        for _ in 0..60 {
            apply(&limits(), &mut pose, &mut joints, &t, false);
        }
        let b = skeleton_fit(&t, &joints);
        let (theta, log_aspect, shear) = decompose(mul(of_affine(pose.linear()), b));
        assert!(
            theta.abs().to_degrees() <= 20.5,
            "rotation {}",
            theta.to_degrees()
        );
        assert!(
            log_aspect.abs() <= 2f64.ln() + 0.02,
            "aspect {}",
            log_aspect.exp()
        );
        assert!(shear.abs() <= 0.31, "shear {shear}");
        // Inside the limits nothing moves.
        let mut pose2 = Pose::new(0.5, 0.5, 0.05, 0.06, 0.1);
        let mut joints2 = joints_of([[1.0, 0.1], [0.0, 1.0]], &t);
        let (p0, j0) = (pose2, joints2.clone());
        apply(&limits(), &mut pose2, &mut joints2, &t, false);
        assert_eq!(pose2, p0);
        assert_eq!(joints2, j0);
    }

    #[test]
    fn thin_letters_keep_their_aspect_and_zero_stiffness_is_off() {
        let t: Vec<Point> = (0..=10).map(|i| Point::new(0.0, 2.0 * i as f64)).collect();
        let mut pose = Pose::new(0.5, 0.5, 0.02, 0.2, 0.0);
        let mut joints = joints_of([[1.0, 0.0], [0.0, 1.0]], &t);
        apply(&limits(), &mut pose, &mut joints, &t, true);
        assert_eq!((pose.sx, pose.sy), (0.02, 0.2));
        let mut off = limits();
        off.stiffness = 0.0;
        let mut pose = Pose::new(0.5, 0.5, 0.02, 0.08, 1.2);
        apply(&off, &mut pose, &mut joints, &t, false);
        assert_eq!(pose.rot, 1.2);
    }
}

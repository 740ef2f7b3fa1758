//! Binary mask → closed vector paths.
//!
//! Boundaries are traced along pixel edges with foreground 4-connected and
//! background 8-connected (at a diagonal "saddle" the two foreground pixels are
//! kept apart), then each loop's vertices are replaced by the midpoints of its
//! unit edges — the iso-0.5 marching-squares contour of the pixel centres —
//! so that staircases become straight lines, and simplified with
//! Ramer–Douglas–Peucker.
//!
//! Orientation: outer loops have positive shoelace area in image coordinates
//! (clockwise on screen, y down), holes negative; the path therefore fills the
//! same pixels under SVG `fill-rule` `nonzero` and `evenodd`. Pixels outside the
//! mask's rectangle count as background, so masks touching the border close.

use kurbo::{BezPath, CubicBez, ParamCurve, ParamCurveDeriv, PathEl, Point, Vec2};

use super::geom::{segment_distance, shoelace_area};
use crate::flood::{self, Neighbours};

/// One connected (4-connected) piece of a mask: its outline and its holes.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Polygon {
    /// Positive shoelace area (see the module docs).
    pub outer: Vec<Point>,
    /// Negative shoelace area each.
    pub holes: Vec<Vec<Point>>,
}

/// Directions in the order E, S, W, N: turning right (clockwise on screen) is +1.
const DIRS: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// Traces `mask` (row-major `width`×`height`) into polygons with holes, in
/// mask coordinates shifted by `origin` (e.g. a bbox mask's x0, y0), each loop
/// simplified with tolerance `tolerance` px (0 keeps every midpoint).
pub(crate) fn trace(
    mask: &[bool],
    width: usize,
    height: usize,
    origin: Vec2,
    tolerance: f32,
) -> Vec<Polygon> {
    if width == 0 || height == 0 || mask.len() != width * height {
        return Vec::new();
    }
    let fg = |x: i64, y: i64| -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < width
            && (y as usize) < height
            && mask[y as usize * width + x as usize]
    };
    let component = flood::components(mask, width, height, Neighbours::Four).labels;
    // Pixel p's boundary edge with direction d is bit d of visited[p]; the edge
    // has p on its right (top side heading E, right side S, bottom W, left N).
    let mut visited = vec![0u8; width * height];
    let mut polygons: Vec<Polygon> = Vec::new();
    let mut poly_of_component = vec![usize::MAX; component.iter().filter(|&&c| c != u32::MAX).count().max(1)];
    let mut holes: Vec<(u32, Vec<Point>)> = Vec::new();
    for y in 0..height as i64 {
        for x in 0..width as i64 {
            if !fg(x, y) {
                continue;
            }
            for d in 0..4 {
                let (ox, oy) = outward(d);
                let p = y as usize * width + x as usize;
                if fg(x + ox, y + oy) || visited[p] & (1 << d) != 0 {
                    continue;
                }
                let midpoints = follow(x, y, d, &fg, width, &mut visited);
                let area = shoelace_area(&midpoints);
                let mut loop_pts = simplify_closed(&midpoints, f64::from(tolerance));
                for q in &mut loop_pts {
                    *q += origin;
                }
                let c = component[p];
                if area > 0.0 {
                    poly_of_component[c as usize] = polygons.len();
                    polygons.push(Polygon {
                        outer: loop_pts,
                        holes: Vec::new(),
                    });
                } else {
                    holes.push((c, loop_pts));
                }
            }
        }
    }
    for (c, hole) in holes {
        if let Some(poly) = polygons.get_mut(poly_of_component[c as usize]) {
            poly.holes.push(hole);
        }
    }
    polygons
}

/// The neighbour across pixel side `d` (top for E, right for S, ...).
fn outward(d: usize) -> (i64, i64) {
    let (dx, dy) = DIRS[(d + 3) % 4];
    (dx, dy)
}

/// Start vertex of pixel (x, y)'s boundary edge with direction `d`.
fn edge_start(x: i64, y: i64, d: usize) -> (i64, i64) {
    match d {
        0 => (x, y),
        1 => (x + 1, y),
        2 => (x + 1, y + 1),
        _ => (x, y + 1),
    }
}

/// The pixel on the right of the edge leaving vertex (vx, vy) in direction d.
fn right_pixel(vx: i64, vy: i64, d: usize) -> (i64, i64) {
    match d {
        0 => (vx, vy),
        1 => (vx - 1, vy),
        2 => (vx - 1, vy - 1),
        _ => (vx, vy - 1),
    }
}

/// Follows one boundary loop from pixel (x, y)'s edge `d`, marking edges
/// visited; returns the midpoints of its unit edges.
fn follow(
    x: i64,
    y: i64,
    d: usize,
    fg: &impl Fn(i64, i64) -> bool,
    width: usize,
    visited: &mut [u8],
) -> Vec<Point> {
    let mut pts = Vec::new();
    let (mut px, mut py, mut d) = (x, y, d);
    loop {
        let idx = py as usize * width + px as usize;
        if visited[idx] & (1 << d) != 0 {
            break;
        }
        visited[idx] |= 1 << d;
        let (sx, sy) = edge_start(px, py, d);
        let (dx, dy) = DIRS[d];
        pts.push(Point::new(
            sx as f64 + 0.5 * dx as f64,
            sy as f64 + 0.5 * dy as f64,
        ));
        let (vx, vy) = (sx + dx, sy + dy);
        // Ahead-right pixel decides: background → turn right around this
        // pixel (also at saddles: foreground stays 4-connected); else the
        // ahead-left pixel: background → straight, foreground → turn left.
        let ahead_right = right_pixel(vx, vy, d);
        let left = (d + 3) % 4;
        let ahead_left = right_pixel(vx, vy, left);
        let (nd, owner) = if !fg(ahead_right.0, ahead_right.1) {
            ((d + 1) % 4, (px, py))
        } else if !fg(ahead_left.0, ahead_left.1) {
            (d, ahead_right)
        } else {
            (left, ahead_left)
        };
        (px, py, d) = (owner.0, owner.1, nd);
    }
    pts
}

/// Ramer–Douglas–Peucker on a closed loop, keeping its orientation. The loop
/// is split at its first point and the point farthest from it; an explicit
/// stack avoids deep recursion on long loops.
pub(crate) fn simplify_closed(pts: &[Point], tolerance: f64) -> Vec<Point> {
    simplify_indices(pts, tolerance)
        .into_iter()
        .map(|i| pts[i])
        .collect()
}

/// The indices [`simplify_closed`] keeps, in order.
fn simplify_indices(pts: &[Point], tolerance: f64) -> Vec<usize> {
    let n = pts.len();
    if n <= 3 || tolerance <= 0.0 {
        return (0..n).collect();
    }
    let pt = |i: usize| pts[i % n];
    let far = (1..n)
        .max_by(|&a, &b| pt(0).distance(pt(a)).total_cmp(&pt(0).distance(pt(b))))
        .unwrap_or(n / 2);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[far] = true;
    // Ranges over the unrolled index space [0, n]; index n is point 0 again.
    let mut stack = vec![(0usize, far), (far, n)];
    while let Some((s, e)) = stack.pop() {
        let (a, b) = (pt(s), pt(e));
        let mut best = (0.0, 0usize);
        for i in s + 1..e {
            let d = segment_distance(pt(i), a, b);
            if d > best.0 {
                best = (d, i);
            }
        }
        if best.0 > tolerance {
            keep[best.1 % n] = true;
            stack.push((s, best.1));
            stack.push((best.1, e));
        }
    }
    (0..n).filter(|&i| keep[i]).collect()
}

/// How far the smoothed outline's vertices may lie from the curves fitted to
/// them, px.
const CURVE_TOLERANCE: f64 = 0.5;
/// A vertex where the outline turns by more than this (its cosine: about 46°),
/// measured over [`CORNER_REACH`] vertices each side, stays a corner: its
/// curve handles are empty. The traced outline turns by 45° at each step of
/// a staircase, so a slope's steps smooth into one stroke while a letter's
/// own corners stay sharp.
const CORNER_COS: f64 = 0.7;
/// How many traced vertices each side a corner is measured over.
const CORNER_REACH: usize = 3;
/// Passes of the [1, 2, 1] / 4 smoothing before simplification (corners held).
/// The curves start from every traced midpoint (`trace` with tolerance 0).
const SMOOTHING_PASSES: usize = 3;

/// The polygons as smooth curves, in each loop's own orientation: the traced
/// outline (unit-edge midpoints) smoothed with its corners held, then cut at
/// its corners and each piece fitted with as few cubic Béziers as stay
/// within [`CURVE_TOLERANCE`] of it ([`fit_loop`]). What the SVG holds and
/// the PNG is drawn from.
pub(crate) fn curves(polygons: &[Polygon]) -> BezPath {
    let mut out = BezPath::new();
    for poly in polygons {
        for lp in std::iter::once(&poly.outer).chain(&poly.holes) {
            if lp.len() < 3 {
                continue;
            }
            let corner = corners(lp);
            let smooth = smooth_closed(lp, &corner);
            fit_loop(&mut out, &smooth, &corner);
        }
    }
    out
}

/// Which vertices of a closed loop are corners ([`CORNER_COS`]).
fn corners(pts: &[Point]) -> Vec<bool> {
    let n = pts.len();
    (0..n)
        .map(|i| {
            if n < 2 * CORNER_REACH + 1 {
                return false;
            }
            let (a, b, c) = (
                pts[(i + n - CORNER_REACH) % n],
                pts[i],
                pts[(i + CORNER_REACH) % n],
            );
            let (u, v) = (b - a, c - b);
            let (lu, lv) = (u.hypot(), v.hypot());
            lu > 0.0 && lv > 0.0 && u.dot(v) < CORNER_COS * lu * lv
        })
        .collect()
}

/// [`SMOOTHING_PASSES`] of [1, 2, 1] / 4 along a closed loop, corners held.
fn smooth_closed(pts: &[Point], fixed: &[bool]) -> Vec<Point> {
    let n = pts.len();
    let mut cur = pts.to_vec();
    for _ in 0..SMOOTHING_PASSES {
        cur = (0..n)
            .map(|i| {
                if fixed[i] {
                    return cur[i];
                }
                let (a, b, c) = (cur[(i + n - 1) % n], cur[i], cur[(i + 1) % n]);
                Point::new((a.x + 2.0 * b.x + c.x) / 4.0, (a.y + 2.0 * b.y + c.y) / 4.0)
            })
            .collect();
    }
    cur
}

/// One closed loop of dense points (about a pixel apart) as few cubic
/// Béziers: cut at its `corner` vertices (or, with none, at its first
/// point, where the tangent is kept continuous), each piece fitted with one
/// cubic whose end tangents follow the points (least-squares handle lengths,
/// the points' parameters refined by Newton steps, as in Schneider's
/// "An algorithm for automatically fitting digitized curves", 1990) and split
/// at its worst point until every point lies within [`CURVE_TOLERANCE`].
fn fit_loop(out: &mut BezPath, pts: &[Point], corner: &[bool]) {
    let n = pts.len();
    if n < 3 {
        return;
    }
    let (start, closed_smooth) = match corner.iter().position(|&c| c) {
        Some(c) => (c, false),
        None => (0, true),
    };
    // The loop unrolled from `start`, that point repeated at the end.
    let ring: Vec<Point> = (0..=n).map(|k| pts[(start + k) % n]).collect();
    let sharp: Vec<bool> = (0..=n).map(|k| corner[(start + k) % n]).collect();
    let tangent_at = |k: usize, forward: bool| -> Vec2 {
        // The tangent of the unrolled loop at `k`: across its neighbours
        // at a smooth point, one-sided (into the piece) at a corner.
        let at = |k: isize| ring[k.rem_euclid(n as isize) as usize];
        let k = k as isize;
        let t = if sharp[k as usize] && !(closed_smooth && (k == 0 || k == n as isize)) {
            if forward {
                at(k + 2) - at(k)
            } else {
                at(k - 2) - at(k)
            }
        } else if forward {
            at(k + 2) - at(k - 2)
        } else {
            at(k - 2) - at(k + 2)
        };
        unit(t)
    };
    out.move_to(ring[0]);
    let mut a = 0;
    for b in (1..=n).filter(|&k| k == n || sharp[k]) {
        if b - a < 2 {
            out.line_to(ring[b]);
        } else {
            fit_piece(out, &ring[a..=b], tangent_at(a, true), tangent_at(b, false), 0);
        }
        a = b;
    }
    out.close_path();
}

/// Unit vector along `v` (zero for a zero vector).
fn unit(v: Vec2) -> Vec2 {
    let l = v.hypot();
    if l > 1e-12 && l.is_finite() {
        v / l
    } else {
        Vec2::ZERO
    }
}

/// Deepest splitting of one piece of a loop.
const MAX_FIT_DEPTH: u32 = 12;

/// Appends cubics (from the current point, `pts[0]`) through `pts` to its
/// last point, leaving along `t0` and arriving against `t1` (unit tangents,
/// `t1` pointing back into the piece).
fn fit_piece(out: &mut BezPath, pts: &[Point], t0: Vec2, t1: Vec2, depth: u32) {
    let n = pts.len();
    let p3 = pts[n - 1];
    if n <= 2 {
        out.line_to(p3);
        return;
    }
    // Chord-length parameters.
    let mut u = vec![0.0; n];
    for i in 1..n {
        u[i] = u[i - 1] + pts[i].distance(pts[i - 1]);
    }
    let total = u[n - 1];
    if total <= 1e-9 {
        out.line_to(p3);
        return;
    }
    for v in &mut u {
        *v /= total;
    }
    let mut c = fit_cubic(pts, &u, t0, t1);
    for _ in 0..3 {
        let (err, _) = fit_error(&c, pts, &u);
        if err <= CURVE_TOLERANCE {
            break;
        }
        for (t, &p) in u.iter_mut().zip(pts) {
            *t = newton(&c, p, *t);
        }
        c = fit_cubic(pts, &u, t0, t1);
    }
    let (err, worst) = fit_error(&c, pts, &u);
    if err <= CURVE_TOLERANCE || depth >= MAX_FIT_DEPTH || n < 4 {
        out.curve_to(c.p1, c.p2, c.p3);
        return;
    }
    // Split at the worst point, with the tangent across it.
    let k = worst.clamp(1, n - 2);
    let mid = unit(pts[(k + 1).min(n - 1)] - pts[k - 1]);
    fit_piece(out, &pts[..=k], t0, -mid, depth + 1);
    fit_piece(out, &pts[k..], mid, t1, depth + 1);
}

/// The cubic from `pts[0]` along `t0` to the last point against `t1` whose
/// two handle lengths best fit `pts` at parameters `u` (least squares); a
/// third of the chord each where the system is singular or gives a handle
/// that is not forward.
fn fit_cubic(pts: &[Point], u: &[f64], t0: Vec2, t1: Vec2) -> CubicBez {
    let n = pts.len();
    let (p0, p3) = (pts[0], pts[n - 1]);
    let (mut c00, mut c01, mut c11, mut x0, mut x1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&p, &t) in pts.iter().zip(u) {
        let s = 1.0 - t;
        let (b0, b1, b2, b3) = (s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t);
        let (a0, a1) = (t0 * b1, t1 * b2);
        c00 += a0.dot(a0);
        c01 += a0.dot(a1);
        c11 += a1.dot(a1);
        let rest = p.to_vec2() - (p0.to_vec2() * (b0 + b1) + p3.to_vec2() * (b2 + b3));
        x0 += a0.dot(rest);
        x1 += a1.dot(rest);
    }
    let det = c00 * c11 - c01 * c01;
    let chord = p0.distance(p3);
    let (mut l0, mut l1) = if det.abs() > 1e-12 {
        ((x0 * c11 - x1 * c01) / det, (c00 * x1 - c01 * x0) / det)
    } else {
        (chord / 3.0, chord / 3.0)
    };
    let eps = 1e-6 * chord;
    if !(l0 > eps && l1 > eps && l0.is_finite() && l1.is_finite()) {
        (l0, l1) = (chord / 3.0, chord / 3.0);
    }
    CubicBez::new(p0, p0 + t0 * l0, p3 + t1 * l1, p3)
}

/// The largest distance from a point to the cubic at its parameter, and
/// that point's index.
fn fit_error(c: &CubicBez, pts: &[Point], u: &[f64]) -> (f64, usize) {
    let mut worst = (0.0, 0);
    for (i, (&p, &t)) in pts.iter().zip(u).enumerate() {
        let d = c.eval(t).distance(p);
        if d > worst.0 || !d.is_finite() {
            worst = (if d.is_finite() { d } else { f64::MAX }, i);
        }
    }
    worst
}

/// One Newton step towards the parameter of the point of `c` nearest `p`.
fn newton(c: &CubicBez, p: Point, t: f64) -> f64 {
    let d1 = c.deriv();
    let d2 = d1.deriv();
    let diff = c.eval(t) - p;
    let (q1, q2) = (d1.eval(t).to_vec2(), d2.eval(t).to_vec2());
    let den = q1.dot(q1) + diff.dot(q2);
    if den.abs() < 1e-12 || !den.is_finite() {
        return t;
    }
    (t - diff.dot(q1) / den).clamp(0.0, 1.0)
}

/// SVG path data of a path: absolute `M`, `L`, `Q`, `C` and `Z`, two decimals.
pub(crate) fn bez_svg(path: &BezPath) -> String {
    use std::fmt::Write;
    let mut d = String::new();
    let mut put = |cmd: char, pts: &[Point]| {
        if !d.is_empty() {
            d.push(' ');
        }
        d.push(cmd);
        for (i, p) in pts.iter().enumerate() {
            if i > 0 {
                d.push(' ');
            }
            // Writing to a String cannot fail.
            let _ = write!(d, "{:.2} {:.2}", p.x, p.y);
        }
    };
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => put('M', &[p]),
            PathEl::LineTo(p) => put('L', &[p]),
            PathEl::QuadTo(a, b) => put('Q', &[a, b]),
            PathEl::CurveTo(a, b, c) => put('C', &[a, b, c]),
            PathEl::ClosePath => put('Z', &[]),
        }
    }
    d
}

/// SVG path data for polygons: absolute `M x y L x y ... Z` per loop, two
/// decimals, loops separated by spaces (the traced polygons as they are; the
/// product writes [`curves`]).
#[cfg(test)]
pub(crate) fn svg_path(polygons: &[Polygon]) -> String {
    use std::fmt::Write;
    let mut d = String::new();
    for poly in polygons {
        for lp in std::iter::once(&poly.outer).chain(&poly.holes) {
            for (i, p) in lp.iter().enumerate() {
                if !d.is_empty() {
                    d.push(' ');
                }
                let cmd = if i == 0 { 'M' } else { 'L' };
                // Writing to a String cannot fail.
                let _ = write!(d, "{cmd}{:.2} {:.2}", p.x, p.y);
            }
            if !lp.is_empty() {
                d.push_str(" Z");
            }
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage2::geom::tests::assert_approx;

    fn disc(w: usize, h: usize, cx: f64, cy: f64, r_out: f64, r_in: f64) -> Vec<bool> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 + 0.5 - cx, (i / w) as f64 + 0.5 - cy);
                let d = (x * x + y * y).sqrt();
                d <= r_out && d >= r_in
            })
            .collect()
    }

    fn total_area(polys: &[Polygon]) -> f64 {
        polys
            .iter()
            .map(|p| shoelace_area(&p.outer) + p.holes.iter().map(|h| shoelace_area(h)).sum::<f64>())
            .sum()
    }

    /// Parses `d` back into loops, checking it only uses absolute M/L/Z.
    fn parse_path(d: &str) -> Vec<Vec<[f32; 2]>> {
        let mut loops = Vec::new();
        let mut cur: Vec<[f32; 2]> = Vec::new();
        let mut tokens = d.split_whitespace().peekable();
        while let Some(tok) = tokens.next() {
            if tok == "Z" {
                loops.push(std::mem::take(&mut cur));
                continue;
            }
            let (cmd, x) = tok.split_at(1);
            assert!(cmd == "M" || cmd == "L", "unexpected command in {tok}");
            assert_eq!(cmd == "M", cur.is_empty(), "M must start a loop: {tok}");
            let y = tokens.next().expect("y after x");
            let p = [
                x.parse::<f32>().expect("x number"),
                y.parse::<f32>().expect("y number"),
            ];
            assert!(
                x.split('.').nth(1).is_some_and(|f| f.len() == 2),
                "two decimals: {x}"
            );
            cur.push(p);
        }
        assert!(cur.is_empty(), "path must end with Z");
        loops
    }

    #[test]
    fn disc_gives_one_loop_with_its_area() {
        let (w, h) = (64, 64);
        let m = disc(w, h, 32.0, 30.0, 20.0, 0.0);
        let n = m.iter().filter(|&&b| b).count() as f64;
        let polys = trace(&m, w, h, Vec2::ZERO, 0.5);
        assert_eq!(polys.len(), 1);
        assert!(polys[0].holes.is_empty());
        assert!(shoelace_area(&polys[0].outer) > 0.0);
        assert_approx(total_area(&polys), n, 0.02 * n);
        let loops = parse_path(&svg_path(&polys));
        assert_eq!(loops.len(), 1);
        // RDP actually simplified the staircase.
        assert!(loops[0].len() < 100, "{} points", loops[0].len());
    }

    #[test]
    fn ring_gives_outer_and_hole() {
        let (w, h) = (64, 64);
        let m = disc(w, h, 32.0, 32.0, 25.0, 12.0);
        let n = m.iter().filter(|&&b| b).count() as f64;
        let polys = trace(&m, w, h, Vec2::new(10.0, 20.0), 0.5);
        assert_eq!(polys.len(), 1);
        assert_eq!(polys[0].holes.len(), 1);
        assert!(shoelace_area(&polys[0].holes[0]) < 0.0);
        assert_approx(total_area(&polys), n, 0.03 * n);
        assert_eq!(parse_path(&svg_path(&polys)).len(), 2);
        // The origin shifts coordinates.
        let min_x = polys[0].outer.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        assert_approx(min_x, 10.0 + 7.0, 1.0);
    }

    #[test]
    fn border_touching_and_saddles() {
        // Full 3×2 mask touching every border.
        let polys = trace(&[true; 6], 3, 2, Vec2::ZERO, 0.0);
        assert_eq!(polys.len(), 1);
        assert_approx(shoelace_area(&polys[0].outer), 6.0 - 0.5, 1e-9);
        // Diagonal pixels are separate 4-components → two loops.
        let m = [true, false, false, true];
        assert_eq!(trace(&m, 2, 2, Vec2::ZERO, 0.5).len(), 2);
        // A 3×3 block with a hole in the middle.
        let mut m = [true; 9];
        m[4] = false;
        let polys = trace(&m, 3, 3, Vec2::ZERO, 0.0);
        assert_eq!(polys.len(), 1);
        assert_eq!(polys[0].holes.len(), 1);
    }

    /// The loops of a curve path, each as its signed area.
    fn loop_areas(path: &BezPath) -> Vec<f64> {
        use kurbo::Shape;
        let mut areas = Vec::new();
        let mut cur = BezPath::new();
        for el in path.elements() {
            cur.push(*el);
            if *el == PathEl::ClosePath {
                areas.push(cur.area());
                cur = BezPath::new();
            }
        }
        areas
    }

    #[test]
    fn curves_are_smooth_few_and_keep_area_orientation_and_corners() {
        let (w, h) = (96, 96);
        // A disc: one loop of a few curves, its area kept, on the circle.
        let m = disc(w, h, 48.0, 46.0, 30.0, 0.0);
        let n = m.iter().filter(|&&b| b).count() as f64;
        let path = curves(&trace(&m, w, h, Vec2::ZERO, 0.0));
        let areas = loop_areas(&path);
        assert_eq!(areas.len(), 1);
        assert_approx(areas[0], n, 0.02 * n);
        let segments = path
            .elements()
            .iter()
            .filter(|e| matches!(e, PathEl::CurveTo(..)))
            .count();
        // Fitted piece by piece: a circle of radius 30 px is a handful of
        // cubics (6 measured), not one per traced vertex.
        assert!((4..=12).contains(&segments), "{segments} curves");
        let mut worst: f64 = 0.0;
        kurbo::flatten(&path, 0.05, |el| {
            if let PathEl::MoveTo(p) | PathEl::LineTo(p) = el {
                worst = worst.max(((p - Point::new(48.0, 46.0)).hypot() - 30.0).abs());
            }
        });
        assert!(worst < 0.6, "{worst:.2} px off the circle");
        // A ring: outer loop positive, hole negative.
        let ring = disc(w, h, 48.0, 48.0, 30.0, 14.0);
        let areas = loop_areas(&curves(&trace(&ring, w, h, Vec2::ZERO, 0.0)));
        assert_eq!(areas.len(), 2);
        assert!(areas[0] > 0.0 && areas[1] < 0.0, "{areas:?}");
        // A square keeps its corners: the path comes within a pixel of each.
        let sq: Vec<bool> = (0..w * h)
            .map(|i| (20..60).contains(&(i % w)) && (20..60).contains(&(i / w)))
            .collect();
        let path = curves(&trace(&sq, w, h, Vec2::ZERO, 0.0));
        for c in [(20.0, 20.0), (60.0, 20.0), (60.0, 60.0), (20.0, 60.0)] {
            let c = Point::new(c.0, c.1);
            let mut near = f64::MAX;
            kurbo::flatten(&path, 0.05, |el| {
                if let PathEl::MoveTo(p) | PathEl::LineTo(p) = el {
                    near = near.min((p - c).hypot());
                }
            });
            assert!(near < 1.0, "corner {c:?}: {near:.2} px");
        }
        assert!(bez_svg(&curves(&[])).is_empty());
        assert!(bez_svg(&path).starts_with('M') && bez_svg(&path).ends_with('Z'));
    }

    #[test]
    fn empty_and_bad_masks() {
        assert!(trace(&[], 0, 0, Vec2::ZERO, 0.5).is_empty());
        assert!(trace(&[false; 4], 2, 2, Vec2::ZERO, 0.5).is_empty());
        assert!(trace(&[true; 3], 2, 2, Vec2::ZERO, 0.5).is_empty());
        assert_eq!(svg_path(&[]), "");
    }
}

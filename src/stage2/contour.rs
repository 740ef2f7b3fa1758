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

use kurbo::{Point, Vec2};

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
    let n = pts.len();
    if n <= 3 || tolerance <= 0.0 {
        return pts.to_vec();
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
    (0..n).filter(|&i| keep[i]).map(|i| pts[i]).collect()
}

/// SVG path data for polygons: absolute `M x y L x y ... Z` per loop, two
/// decimals, loops separated by spaces.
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

    #[test]
    fn empty_and_bad_masks() {
        assert!(trace(&[], 0, 0, Vec2::ZERO, 0.5).is_empty());
        assert!(trace(&[false; 4], 2, 2, Vec2::ZERO, 0.5).is_empty());
        assert!(trace(&[true; 3], 2, 2, Vec2::ZERO, 0.5).is_empty());
        assert_eq!(svg_path(&[]), "");
    }
}

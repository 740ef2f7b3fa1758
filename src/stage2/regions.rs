//! Region assignment: every occupied pixel gets the letter of its nearest
//! fitted skeleton, L(x) = argmin_k d(x, S_k).
//!
//! Skeleton segments are rasterised into seed pixels (each remembers its
//! segment), an exact Euclidean distance transform with nearest-seed indices
//! (Felzenszwalb–Huttenlocher) finds every pixel's nearest seed in O(W·H), and
//! the distance is then measured exactly to that seed's segment. The nearest
//! seed is within half a pixel diagonal of the nearest segment point, so labels
//! and distances are exact up to that sub-pixel slack.

use kurbo::{Point, Vec2};

use super::geom::project_on_segment;
use super::raster::{stamp_segment, PixRect, NONE};

/// A segment of some letter's fitted skeleton.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Segment {
    pub a: Point,
    pub b: Point,
    pub letter: u32,
}

/// Seeds whose centres lie within this distance of a segment: > √2/2 so every
/// pixel the segment passes through is a seed.
const SEED_RADIUS: f64 = 0.75;

/// For each pixel of a `w`×`h` grid, the index of the nearest pixel with
/// `seeds[i] != NONE` (nearest by centre distance), or `NONE` without seeds.
pub(crate) fn nearest_seed(w: usize, h: usize, seeds: &[u32]) -> Vec<u32> {
    let n = w * h;
    if seeds.len() != n || n == 0 {
        return vec![NONE; n];
    }
    // Pass 1, per column: the row of the nearest seed in the same column.
    // Swept row by row so memory is read in order.
    let mut col = vec![NONE; n];
    let mut last = vec![NONE; w];
    for y in 0..h {
        for x in 0..w {
            if seeds[y * w + x] != NONE {
                last[x] = y as u32;
            }
            col[y * w + x] = last[x];
        }
    }
    last.fill(NONE);
    for y in (0..h).rev() {
        for x in 0..w {
            if seeds[y * w + x] != NONE {
                last[x] = y as u32;
            }
            let below = last[x];
            let above = col[y * w + x];
            if below != NONE && (above == NONE || below as usize - y < y - above as usize) {
                col[y * w + x] = below;
            }
        }
    }
    // Pass 2, per row: lower envelope of parabolas (x - q)² + g(q)², where
    // g(q) is the column distance found above.
    let mut out = vec![NONE; n];
    let mut v = vec![0usize; w];
    let mut z = vec![0f64; w + 1];
    for y in 0..h {
        let row = &col[y * w..(y + 1) * w];
        let f = |q: usize| {
            let sy = row[q] as f64;
            (sy - y as f64) * (sy - y as f64)
        };
        let mut k: usize = 0;
        let mut any = false;
        for (q, _) in row.iter().enumerate().filter(|(_, &s)| s != NONE) {
            if !any {
                any = true;
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                continue;
            }
            let fq = f(q) + (q * q) as f64;
            let cut = |p: usize| (fq - (f(p) + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            // z[0] = −∞ stops the pop loop at k = 0.
            let mut s = cut(v[k]);
            while s <= z[k] {
                k -= 1;
                s = cut(v[k]);
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        if !any {
            continue;
        }
        let mut k = 0;
        for x in 0..w {
            while z[k + 1] < x as f64 {
                k += 1;
            }
            let q = v[k];
            out[y * w + x] = row[q] * w as u32 + q as u32;
        }
    }
    out
}

/// Seeds for `segments` on a grid covering `rect` of the image: each seed pixel
/// holds the index of the (last drawn) segment through it.
pub(crate) fn seed_grid(segments: &[Segment], rect: PixRect) -> Vec<u32> {
    let (w, h) = (rect.width(), rect.height());
    let mut grid = vec![NONE; w * h];
    let origin = Vec2::new(rect.x0 as f64, rect.y0 as f64);
    for (i, s) in segments.iter().enumerate() {
        stamp_segment(
            &mut grid,
            w,
            h,
            (s.a - origin, s.b - origin),
            SEED_RADIUS,
            i as u32,
        );
    }
    // A segment entirely outside the grid leaves no seed; nothing more to do.
    grid
}

/// Per-pixel nearest segment over `rect`: (segment index or NONE, distance to
/// it in pixels, +∞ where there is none). Pixels with `mask` false (when
/// given, row-major over `rect`) are skipped and get (NONE, +∞).
pub(crate) fn nearest_segments(
    segments: &[Segment],
    rect: PixRect,
    mask: Option<&[bool]>,
) -> (Vec<u32>, Vec<f32>) {
    let (w, h) = (rect.width(), rect.height());
    let seeds = seed_grid(segments, rect);
    let nearest = nearest_seed(w, h, &seeds);
    let mut seg = vec![NONE; w * h];
    let mut dist = vec![f32::INFINITY; w * h];
    for i in 0..w * h {
        if mask.is_some_and(|m| !m.get(i).copied().unwrap_or(false)) || nearest[i] == NONE {
            continue;
        }
        let s = seeds[nearest[i] as usize];
        let Some(segment) = segments.get(s as usize) else {
            continue;
        };
        let p = Point::new((rect.x0 + i % w) as f64 + 0.5, (rect.y0 + i / w) as f64 + 0.5);
        let (_, q) = project_on_segment(p, segment.a, segment.b);
        seg[i] = s;
        dist[i] = p.distance(q) as f32;
    }
    (seg, dist)
}

/// Labels of the whole image: −1 where not occupied, else the letter of the
/// nearest segment; plus each pixel's distance to that letter's skeleton.
/// With no segment inside the image every pixel is −1.
pub(crate) fn assign_regions(
    segments: &[Segment],
    width: usize,
    height: usize,
    occupied: &[bool],
) -> (Vec<i32>, Vec<f32>) {
    let (seg, dist) = nearest_segments(segments, PixRect::full(width, height), Some(occupied));
    let labels = seg
        .iter()
        .map(|&s| match segments.get(s as usize) {
            Some(segment) => segment.letter as i32,
            None => -1,
        })
        .collect();
    (labels, dist)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage2::geom::{segment_distance, tests::assert_approx};

    #[test]
    fn edt_matches_brute_force() {
        let (w, h) = (37, 23);
        let mut seeds = vec![NONE; w * h];
        for (i, &(x, y)) in [(3, 4), (30, 2), (17, 20), (18, 20), (0, 22)].iter().enumerate() {
            seeds[y * w + x] = i as u32;
        }
        let nearest = nearest_seed(w, h, &seeds);
        for y in 0..h {
            for x in 0..w {
                let d2 = |i: usize| {
                    let (sx, sy) = ((i % w) as i64, (i / w) as i64);
                    (sx - x as i64).pow(2) + (sy - y as i64).pow(2)
                };
                let best = (0..w * h).filter(|&i| seeds[i] != NONE).map(d2).min();
                let got = nearest[y * w + x] as usize;
                assert_eq!(Some(d2(got)), best, "pixel ({x}, {y})");
            }
        }
    }

    #[test]
    fn no_seeds_and_empty_grids() {
        assert!(nearest_seed(0, 5, &[]).is_empty());
        assert!(nearest_seed(4, 4, &[NONE; 16]).iter().all(|&v| v == NONE));
        let (labels, _) = assign_regions(&[], 3, 3, &[true; 9]);
        assert!(labels.iter().all(|&l| l == -1));
    }

    #[test]
    fn labels_follow_the_nearest_skeleton() {
        let segs = [
            Segment {
                a: Point::new(10.0, 5.0),
                b: Point::new(10.0, 35.0),
                letter: 0,
            },
            Segment {
                a: Point::new(30.0, 5.0),
                b: Point::new(30.0, 35.0),
                letter: 1,
            },
        ];
        let (w, h) = (40, 40);
        let mut occ = vec![true; w * h];
        occ[0] = false;
        let (labels, dist) = assign_regions(&segs, w, h, &occ);
        assert_eq!(labels[0], -1);
        for y in 0..h {
            for x in 1..w {
                let p = Point::new(x as f64 + 0.5, y as f64 + 0.5);
                let d0 = segment_distance(p, segs[0].a, segs[0].b);
                let d1 = segment_distance(p, segs[1].a, segs[1].b);
                let i = y * w + x;
                if (d0 - d1).abs() > 1.0 {
                    assert_eq!(labels[i], if d0 < d1 { 0 } else { 1 }, "({x}, {y})");
                }
                assert_approx(f64::from(dist[i]), d0.min(d1), 1.0);
            }
        }
    }
}

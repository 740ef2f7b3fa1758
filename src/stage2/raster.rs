//! Pixel grids and capsule rasterisation.
//!
//! Convention used by all of Stage 2: pixel (x, y) covers [x, x+1) × [y, y+1) in
//! output pixels and its centre is (x + 0.5, y + 0.5); a pixel is inside a shape
//! when its centre is.

use kurbo::Point;

use crate::flood::{self, Neighbours};

/// Marks "no seed / no label" in index grids.
pub(crate) const NONE: u32 = u32::MAX;

/// A half-open pixel rectangle [x0, x1) × [y0, y1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixRect {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// One past the last column.
    pub x1: usize,
    /// One past the last row.
    pub y1: usize,
}

impl PixRect {
    /// The whole `width × height` image.
    pub fn full(width: usize, height: usize) -> Self {
        PixRect {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Columns covered (0 when inverted).
    pub fn width(&self) -> usize {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows covered (0 when inverted).
    pub fn height(&self) -> usize {
        self.y1.saturating_sub(self.y0)
    }

    /// Whether it covers no pixel.
    pub fn is_empty(&self) -> bool {
        self.width() == 0 || self.height() == 0
    }

    /// Grows the rectangle to include pixel (x, y).
    pub fn include(&mut self, x: usize, y: usize) {
        if self.is_empty() {
            *self = PixRect {
                x0: x,
                y0: y,
                x1: x + 1,
                y1: y + 1,
            };
        } else {
            self.x0 = self.x0.min(x);
            self.y0 = self.y0.min(y);
            self.x1 = self.x1.max(x + 1);
            self.y1 = self.y1.max(y + 1);
        }
    }
}

/// Indices i in [min, max) with lo <= i + 0.5 <= hi, as a half-open range.
fn centre_range(lo: f64, hi: f64, min: usize, max: usize) -> Option<(usize, usize)> {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return None;
    }
    let first = (lo - 0.5).ceil().max(min as f64);
    let last = (hi - 0.5).floor().min(max as f64 - 1.0);
    if last < first {
        return None;
    }
    Some((first as usize, last as usize + 1))
}

/// Calls `f(y, x_start, x_end)` (x_end exclusive) for each row of pixels whose
/// centres lie within `r` of segment `a`–`b`, clipped to `clip`.
///
/// Rows are spanned analytically (a capsule is convex, so each row meets it in
/// one interval): cost is one interval per row, independent of the width.
pub(crate) fn capsule_spans(
    a: Point,
    b: Point,
    r: f64,
    clip: PixRect,
    mut f: impl FnMut(usize, usize, usize),
) {
    if !(a.is_finite() && b.is_finite() && r.is_finite()) || r < 0.0 || clip.is_empty() {
        return;
    }
    let Some((ys, ye)) = centre_range(a.y.min(b.y) - r, a.y.max(b.y) + r, clip.y0, clip.y1) else {
        return;
    };
    for y in ys..ye {
        let yc = y as f64 + 0.5;
        if let Some((lo, hi)) = capsule_row(a, b, r, yc) {
            if let Some((xs, xe)) = centre_range(lo, hi, clip.x0, clip.x1) {
                f(y, xs, xe);
            }
        }
    }
}

/// The x-interval where the horizontal line y = `yc` meets the capsule.
fn capsule_row(a: Point, b: Point, r: f64, yc: f64) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for p in [a, b] {
        let dy = yc - p.y;
        if dy.abs() <= r {
            let h = (r * r - dy * dy).sqrt();
            lo = lo.min(p.x - h);
            hi = hi.max(p.x + h);
        }
    }
    let d = b - a;
    let l2 = d.hypot2();
    if l2 > 1e-18 {
        // The slab between the end caps: 0 <= t(x) <= 1 and |perp(x)| <= r,
        // both linear in x along the row.
        let mut range = (f64::NEG_INFINITY, f64::INFINITY);
        let t_c = ((yc - a.y) * d.y - a.x * d.x) / l2;
        clip_linear(&mut range, d.x / l2, t_c, 0.0, 1.0);
        let rl = r * l2.sqrt();
        let p_c = d.x * (yc - a.y) + d.y * a.x;
        clip_linear(&mut range, -d.y, p_c, -rl, rl);
        if range.0 <= range.1 {
            lo = lo.min(range.0);
            hi = hi.max(range.1);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Intersects `range` with {x : lo <= k x + c <= hi}.
fn clip_linear(range: &mut (f64, f64), k: f64, c: f64, lo: f64, hi: f64) {
    if k.abs() < 1e-15 {
        if c < lo || c > hi {
            *range = (f64::INFINITY, f64::NEG_INFINITY);
        }
        return;
    }
    let (u, v) = ((lo - c) / k, (hi - c) / k);
    range.0 = range.0.max(u.min(v));
    range.1 = range.1.min(u.max(v));
}

/// A binary mask over a rectangle of the output image (the glyph and support
/// representation): pixel (x0 + i, y0 + j) is `ink[j * width + i]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BoxMask {
    /// Left column of the rectangle in the output image.
    pub x0: usize,
    /// Top row of the rectangle.
    pub y0: usize,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major, `width * height`, true = ink.
    pub ink: Vec<bool>,
}

impl BoxMask {
    /// Removes 4-connected pieces smaller than `fraction` of the largest one
    /// (the largest always stays, so a glyph is never emptied).
    pub fn drop_islands(&mut self, fraction: f64) {
        let c = flood::components(&self.ink, self.width, self.height, Neighbours::Four);
        let (label, sizes) = (c.labels, c.sizes);
        let largest = sizes.iter().copied().max().unwrap_or(0);
        let keep: Vec<bool> = sizes
            .iter()
            .map(|&n| n == largest || n as f64 >= fraction * largest as f64)
            .collect();
        for (ink, l) in self.ink.iter_mut().zip(&label) {
            if *ink && keep.get(*l as usize).is_some_and(|k| !k) {
                *ink = false;
            }
        }
    }

    /// Counters: 4-connected pieces of paper inside the rectangle that do not
    /// reach its edge, each at least `min_fraction` of the rectangle's area
    /// (and 4 px) — the holes of `e`, `a`, `o`, `B`, `8`. A hole smaller than
    /// that reads as a blot, not an open counter.
    pub fn counters(&self, min_fraction: f64) -> usize {
        let (w, h) = (self.width, self.height);
        if w < 3 || h < 3 || self.ink.len() != w * h {
            return 0;
        }
        let paper: Vec<bool> = self.ink.iter().map(|&b| !b).collect();
        let c = flood::components(&paper, w, h, Neighbours::Four);
        let min = (min_fraction * (w * h) as f64).max(4.0);
        c.sizes
            .iter()
            .zip(&c.on_edge)
            .filter(|&(&size, &edge)| !edge && size as f64 >= min)
            .count()
    }

    /// An all-false mask over `rect`.
    pub fn empty_over(rect: PixRect) -> Self {
        BoxMask {
            x0: rect.x0,
            y0: rect.y0,
            width: rect.width(),
            height: rect.height(),
            ink: vec![false; rect.width() * rect.height()],
        }
    }

    /// The rectangle the mask covers.
    pub fn rect(&self) -> PixRect {
        PixRect {
            x0: self.x0,
            y0: self.y0,
            x1: self.x0 + self.width,
            y1: self.y0 + self.height,
        }
    }

    /// Number of ink pixels.
    pub fn area(&self) -> usize {
        self.ink.iter().filter(|&&b| b).count()
    }

    /// Whether image pixel (x, y) is ink (false outside the rectangle).
    pub fn contains(&self, x: usize, y: usize) -> bool {
        x >= self.x0
            && y >= self.y0
            && x < self.x0 + self.width
            && y < self.y0 + self.height
            && self.ink[(y - self.y0) * self.width + x - self.x0]
    }

    /// Image coordinates of every ink pixel, row by row.
    pub fn pixels(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.ink
            .iter()
            .enumerate()
            .filter(|(_, b)| **b)
            .map(|(i, _)| (self.x0 + i % self.width.max(1), self.y0 + i / self.width.max(1)))
    }

    /// (y, first x, last x) of every row with ink, in image coordinates.
    pub fn row_extents(&self) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::new();
        for (j, row) in self.ink.chunks(self.width.max(1)).enumerate() {
            let first = row.iter().position(|&b| b);
            let last = row.iter().rposition(|&b| b);
            if let (Some(a), Some(b)) = (first, last) {
                out.push((self.y0 + j, self.x0 + a, self.x0 + b));
            }
        }
        out
    }

    /// The same ink over its tightest rectangle (empty mask if no ink).
    pub fn cropped(&self) -> BoxMask {
        let mut bbox = PixRect::default();
        for (x, y) in self.pixels() {
            bbox.include(x, y);
        }
        let mut out = BoxMask::empty_over(bbox);
        for (x, y) in self.pixels() {
            out.ink[(y - bbox.y0) * bbox.width() + x - bbox.x0] = true;
        }
        out
    }

    /// The ink of both masks over the rectangle that holds both.
    pub fn union(&self, other: &BoxMask) -> BoxMask {
        if other.area() == 0 {
            return self.clone();
        }
        if self.area() == 0 {
            return other.clone();
        }
        let mut rect = self.rect();
        rect.include(other.x0, other.y0);
        rect.include(other.x0 + other.width - 1, other.y0 + other.height - 1);
        let mut out = BoxMask::empty_over(rect);
        for (x, y) in self.pixels().chain(other.pixels()) {
            out.ink[(y - rect.y0) * rect.width() + x - rect.x0] = true;
        }
        out
    }

    /// This mask without its pixels within `r` pixels (centre to centre) of
    /// `other`'s ink, cropped: `other` knocked out of it with a white outline
    /// `r` wide (`r` 0 removes only the pixels both hold).
    pub fn knocked_out_by(&self, other: &BoxMask, r: f64) -> BoxMask {
        let r = r.max(0.0);
        let (reach, r2) = (r.ceil() as usize, r * r);
        let near = |x: usize, y: usize| {
            let (x0, x1) = (x.saturating_sub(reach), x + reach);
            let (y0, y1) = (y.saturating_sub(reach), y + reach);
            (y0..=y1).any(|oy| {
                (x0..=x1).any(|ox| {
                    let (dx, dy) = (ox as f64 - x as f64, oy as f64 - y as f64);
                    dx * dx + dy * dy <= r2 && other.contains(ox, oy)
                })
            })
        };
        let mut out = self.clone();
        let touches = other.area() > 0
            && self.x0 < other.x0 + other.width + reach
            && other.x0 < self.x0 + self.width + reach
            && self.y0 < other.y0 + other.height + reach
            && other.y0 < self.y0 + self.height + reach;
        if !touches {
            return out;
        }
        for (i, ink) in out.ink.iter_mut().enumerate() {
            if *ink && near(self.x0 + i % self.width, self.y0 + i / self.width) {
                *ink = false;
            }
        }
        out.cropped()
    }

    /// A view for the readability scorer.
    pub fn as_rect(&self) -> crate::readability::MaskRect<'_> {
        crate::readability::MaskRect {
            x0: self.x0,
            y0: self.y0,
            width: self.width,
            height: self.height,
            ink: &self.ink,
        }
    }
}

/// Rasterises a skeleton (segments over `joints`) dilated by `r`, clipped to
/// `clip`, into a mask over the ink's bounding box.
pub(crate) fn skeleton_mask(joints: &[Point], segs: &[[usize; 2]], r: f64, clip: PixRect) -> BoxMask {
    skeleton_mask_radii(joints, segs, r, &[], clip)
}

/// [`skeleton_mask`] with segment `i`'s radius `r` times `factors[i]` (1
/// past the list's end).
pub(crate) fn skeleton_mask_radii(
    joints: &[Point],
    segs: &[[usize; 2]],
    r: f64,
    factors: &[f32],
    clip: PixRect,
) -> BoxMask {
    let mut bbox = PixRect::default();
    let mut spans = Vec::new();
    for (k, &[i, j]) in segs.iter().enumerate() {
        let (Some(&a), Some(&b)) = (joints.get(i), joints.get(j)) else {
            continue;
        };
        let r = r * factors.get(k).map_or(1.0, |&f| f64::from(f));
        capsule_spans(a, b, r, clip, |y, xs, xe| {
            bbox.include(xs, y);
            bbox.include(xe - 1, y);
            spans.push((y, xs, xe));
        });
    }
    let mut mask = BoxMask::empty_over(bbox);
    for (y, xs, xe) in spans {
        let row = (y - bbox.y0) * bbox.width();
        mask.ink[row + xs - bbox.x0..row + xe - bbox.x0].fill(true);
    }
    mask
}

/// Writes `value` into `grid` (row-major, `clip_w` × `clip_h`) for every pixel
/// within `r` of the segment, given in the grid's own pixel coordinates.
pub(crate) fn stamp_segment(
    grid: &mut [u32],
    clip_w: usize,
    clip_h: usize,
    seg: (Point, Point),
    r: f64,
    value: u32,
) {
    let clip = PixRect::full(clip_w, clip_h);
    capsule_spans(seg.0, seg.1, r, clip, |y, xs, xe| {
        grid[y * clip_w + xs..y * clip_w + xe].fill(value);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage2::geom::tests::assert_approx;

    #[test]
    fn counters_count_holes_that_are_big_enough() {
        // A 20×30 box: rings around (10, 8) and (10, 22) make an "8".
        let mask = |holes: &[(f64, f64, f64)]| {
            let (w, h) = (20usize, 30usize);
            let mut m = BoxMask::empty_over(PixRect::full(w, h));
            for y in 0..h {
                for x in 0..w {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let in_ring = [(10.0, 8.0), (10.0, 22.0)]
                        .iter()
                        .any(|(cx, cy)| ((px - cx).powi(2) + (py - cy).powi(2)).sqrt() < 7.5);
                    let in_hole = holes
                        .iter()
                        .any(|(cx, cy, r)| ((px - cx).powi(2) + (py - cy).powi(2)).sqrt() < *r);
                    m.ink[y * w + x] = in_ring && !in_hole;
                }
            }
            m
        };
        assert_eq!(mask(&[]).counters(0.01), 0, "a filled blob has no counter");
        assert_eq!(mask(&[(10.0, 8.0, 4.0)]).counters(0.01), 1);
        assert_eq!(mask(&[(10.0, 8.0, 4.0), (10.0, 22.0, 4.0)]).counters(0.01), 2);
        // A pinhole is a blot, not an open counter.
        assert_eq!(mask(&[(10.0, 8.0, 4.0), (10.0, 22.0, 0.8)]).counters(0.01), 1);
        assert_eq!(BoxMask::default().counters(0.01), 0);
    }

    fn count(a: Point, b: Point, r: f64, w: usize, h: usize) -> usize {
        let mut n = 0;
        capsule_spans(a, b, r, PixRect::full(w, h), |_, xs, xe| n += xe - xs);
        n
    }

    fn brute(a: Point, b: Point, r: f64, w: usize, h: usize) -> usize {
        let mut n = 0;
        for y in 0..h {
            for x in 0..w {
                let p = Point::new(x as f64 + 0.5, y as f64 + 0.5);
                if crate::stage2::geom::segment_distance(p, a, b) <= r {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn spans_match_brute_force() {
        let cases = [
            (Point::new(10.2, 11.7), Point::new(40.9, 30.1), 5.3),
            (Point::new(20.0, 5.0), Point::new(20.0, 45.0), 3.0),
            (Point::new(5.0, 20.5), Point::new(45.0, 20.5), 2.2),
            (Point::new(25.0, 25.0), Point::new(25.0, 25.0), 7.5),
            (Point::new(-10.0, -4.0), Point::new(60.0, 70.0), 4.0),
        ];
        for (a, b, r) in cases {
            assert_eq!(count(a, b, r, 50, 50), brute(a, b, r, 50, 50), "{a:?} {b:?} {r}");
        }
    }

    #[test]
    fn disc_area_is_close_to_pi_r_squared() {
        let n = count(Point::new(50.0, 50.0), Point::new(50.0, 50.0), 20.0, 100, 100) as f64;
        assert_approx(n, std::f64::consts::PI * 400.0, 30.0);
    }

    #[test]
    fn bad_input_draws_nothing() {
        assert_eq!(
            count(Point::new(f64::NAN, 1.0), Point::new(3.0, 3.0), 2.0, 10, 10),
            0
        );
        assert_eq!(count(Point::new(1.0, 1.0), Point::new(3.0, 3.0), -1.0, 10, 10), 0);
        assert_eq!(count(Point::new(1.0, 1.0), Point::new(3.0, 3.0), 2.0, 0, 0), 0);
        let m = skeleton_mask(&[Point::new(500.0, 500.0)], &[[0, 0]], 3.0, PixRect::full(10, 10));
        assert!(m.rect().is_empty() && m.ink.is_empty() && m.row_extents().is_empty());
    }

    #[test]
    fn small_islands_are_dropped_and_the_largest_kept() {
        let mut m = BoxMask {
            x0: 0,
            y0: 0,
            width: 10,
            height: 4,
            ink: vec![false; 40],
        };
        for y in 0..4 {
            for x in 0..5 {
                m.ink[y * 10 + x] = true;
            }
        }
        m.ink[9] = true; // a one-pixel island
        m.drop_islands(0.1);
        assert_eq!(m.area(), 20);
        let mut tiny = BoxMask {
            x0: 0,
            y0: 0,
            width: 3,
            height: 1,
            ink: vec![true, false, true],
        };
        tiny.drop_islands(0.9);
        assert_eq!(tiny.area(), 2, "equal pieces are all kept");
    }

    #[test]
    fn box_mask_queries() {
        let m = skeleton_mask(
            &[Point::new(5.0, 5.0), Point::new(9.0, 5.0)],
            &[[0, 1]],
            1.0,
            PixRect::full(20, 20),
        );
        assert_eq!(m.area(), 12);
        assert!(m.contains(6, 4) && !m.contains(6, 7) && !m.contains(100, 100));
        assert_eq!(m.row_extents(), vec![(4, 4, 9), (5, 4, 9)]);
        let c = m.cropped();
        assert_eq!((c.area(), c.rect()), (m.area(), m.rect()));
        assert_eq!(m.as_rect().ink.len(), m.width * m.height);
    }
}

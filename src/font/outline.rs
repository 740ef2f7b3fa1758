//! Skeleton letters from an outline font (TTF, OTF or a face of a TTC).
//!
//! Stage 1 deforms joint graphs, so an outline font's glyphs are turned into
//! centre-line graphs: each outline is filled at [`PX_PER_UNIT`] pixels per
//! font unit (non-zero winding, as the font format fills it), thinned to a
//! one-pixel centre line (Zhang–Suen), pruned of the short branches thinning
//! grows into corners and serifs, and traced into polylines between the
//! skeleton's junctions and ends; [`super::build_joint_graph`] then makes the
//! joint graph, as it does for the Hershey strokes. Thinning keeps the
//! glyph's topology: one graph component per outline part and one cycle per
//! counter (`o` 1, `B` 2, `l` 0; tested for every alphanumeric of the shipped
//! fonts).
//!
//! The glyphs are placed in the skeleton font's frame: the cap height (the
//! top of `H`) spans [`metrics::CAP_TOP`, `metrics::BASELINE`] and each glyph
//! keeps its own advance, as the scorer's outline fonts do.

use ab_glyph::{Font, FontVec, OutlineCurve};
use kurbo::{BezPath, Point};

use super::graph::MERGE_EPS;
use super::metrics;
use crate::flood::{self, Neighbours};

/// Raster resolution of the extraction, pixels per font unit (a capital is
/// 21 units, so 126 px tall).
pub(crate) const PX_PER_UNIT: f64 = 6.0;

/// A branch from a skeleton end to a junction is a spur (dropped) when it is
/// shorter than this many times the stroke's half-width at the junction:
/// thinning grows such branches into the corners of a stroke, and they end
/// inside it; a real arm (of `T`, `r`, `f`, even in a black weight) reaches
/// out past it.
pub(crate) const SPUR: f64 = 1.2;

/// Half-length of the bar a dot (`i`, `.`) becomes, font units.
pub(crate) const DOT: f64 = 0.5;

/// Tolerance of the polyline simplification, font units.
pub(crate) const SIMPLIFY: f64 = 0.2;

/// A point of a flattened outline, font units of the letter's frame (y down).
pub(crate) type Pt = [f32; 2];

/// The scale from the font's units to the frame's: the cap height (the top of
/// `H`) becomes 21 units. `None` when the font has no usable `H`.
pub(crate) fn frame_scale(font: &FontVec) -> Option<f32> {
    font.outline(font.glyph_id('H'))
        // ab_glyph stores the top (y up) in `bounds.min.y`; take the larger.
        .map(|o| o.bounds.min.y.max(o.bounds.max.y))
        .filter(|&c| c > 0.0 && c.is_finite())
        .map(|cap| (metrics::BASELINE - metrics::CAP_TOP) as f32 / cap)
}

/// The glyph of `ch` as closed outline contours flattened to line segments
/// in the letter's frame (scaled by `s` from [`frame_scale`]), with its
/// advance. `None` when the font has no glyph for `ch`; an empty list of
/// segments for a glyph that draws nothing (a space).
pub(crate) fn glyph_segments(font: &FontVec, ch: char, s: f32) -> Option<(f32, Vec<[Pt; 2]>)> {
    glyph_outline(font, ch, s).map(|g| (g.advance, g.lines))
}

/// A glyph's outline in the letter's frame (font units, y down).
pub(crate) struct GlyphOutline {
    pub(crate) advance: f32,
    /// The contours flattened to line segments.
    pub(crate) lines: Vec<[Pt; 2]>,
    /// The font's own contours: its lines and quadratic or cubic Béziers,
    /// each contour a closed subpath.
    pub(crate) curves: BezPath,
}

/// [`glyph_segments`] with the font's own curves beside the flattened lines.
pub(crate) fn glyph_outline(font: &FontVec, ch: char, s: f32) -> Option<GlyphOutline> {
    let id = font.glyph_id(ch);
    if id.0 == 0 {
        return None;
    }
    let baseline = metrics::BASELINE as f32;
    let map = |p: ab_glyph::Point| -> Pt { [p.x * s, baseline - p.y * s] };
    let kp = |p: Pt| Point::new(f64::from(p[0]), f64::from(p[1]));
    let mut lines = Vec::new();
    let mut curves = BezPath::new();
    // The current point and the open contour's start, if any.
    let mut at: Option<Pt> = None;
    let mut first: Option<Pt> = None;
    if let Some(outline) = font.outline(id) {
        for curve in &outline.curves {
            let (start, end) = match *curve {
                OutlineCurve::Line(a, b) => (map(a), map(b)),
                OutlineCurve::Quad(a, _, c) => (map(a), map(c)),
                OutlineCurve::Cubic(a, _, _, d) => (map(a), map(d)),
            };
            // The font lists its contours' curves one after another: a curve
            // that does not start where the last one ended starts a contour.
            if at != Some(start) {
                if at.is_some() {
                    curves.close_path();
                }
                curves.move_to(kp(start));
                first = Some(start);
            }
            match *curve {
                OutlineCurve::Line(a, b) => {
                    lines.push([map(a), map(b)]);
                    curves.line_to(kp(map(b)));
                }
                OutlineCurve::Quad(a, b, c) => {
                    flatten_into(&mut lines, &[map(a), map(b), map(c)]);
                    curves.quad_to(kp(map(b)), kp(map(c)));
                }
                OutlineCurve::Cubic(a, b, c, d) => {
                    flatten_into(&mut lines, &[map(a), map(b), map(c), map(d)]);
                    curves.curve_to(kp(map(b)), kp(map(c)), kp(map(d)));
                }
            }
            at = Some(end);
            // Back at its start, the contour is closed (the next one may
            // start at the same point).
            if first == Some(end) {
                curves.close_path();
                at = None;
                first = None;
            }
        }
        if at.is_some() {
            curves.close_path();
        }
    }
    Some(GlyphOutline {
        advance: font.h_advance_unscaled(id) * s,
        lines,
        curves,
    })
}

/// Appends a quadratic or cubic Bézier (control points `pts`) as line
/// segments, about one per font unit of its control polygon.
fn flatten_into(out: &mut Vec<[Pt; 2]>, pts: &[Pt]) {
    let len: f32 = pts.windows(2).map(|w| dist(w[0], w[1])).sum();
    let steps = (len.ceil() as usize).clamp(1, 24);
    let eval = |t: f32| -> Pt {
        let u = 1.0 - t;
        match pts.len() {
            3 => {
                let (a, b, c) = (u * u, 2.0 * u * t, t * t);
                [
                    a * pts[0][0] + b * pts[1][0] + c * pts[2][0],
                    a * pts[0][1] + b * pts[1][1] + c * pts[2][1],
                ]
            }
            4 => {
                let (a, b, c, d) = (u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t);
                [
                    a * pts[0][0] + b * pts[1][0] + c * pts[2][0] + d * pts[3][0],
                    a * pts[0][1] + b * pts[1][1] + c * pts[2][1] + d * pts[3][1],
                ]
            }
            _ => [u * pts[0][0] + t * pts[1][0], u * pts[0][1] + t * pts[1][1]],
        }
    };
    let mut prev = pts[0];
    for k in 1..=steps {
        let p = eval(k as f32 / steps as f32);
        out.push([prev, p]);
        prev = p;
    }
}

fn dist(a: Pt, b: Pt) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// A glyph filled on a pixel grid: `ink[y * w + x]`, pixel (x, y) centred at
/// `origin + ((x, y) + 0.5) / PX_PER_UNIT` in font units.
#[derive(Clone, Debug)]
pub(crate) struct GlyphRaster {
    pub(crate) w: usize,
    pub(crate) h: usize,
    pub(crate) origin: Point,
    pub(crate) ink: Vec<bool>,
}

impl GlyphRaster {
    /// Fills the contours `segments` (non-zero winding) with a two-pixel
    /// empty border; `None` when there is nothing to fill.
    pub(crate) fn fill(segments: &[[Pt; 2]]) -> Option<GlyphRaster> {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in segments.iter().flatten() {
            let (x, y) = (f64::from(p[0]), f64::from(p[1]));
            if !(x.is_finite() && y.is_finite()) {
                return None;
            }
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        if segments.is_empty() || x1 - x0 > 1e4 || y1 - y0 > 1e4 {
            return None;
        }
        let pad = 2.0 / PX_PER_UNIT;
        let origin = Point::new(x0 - pad, y0 - pad);
        let w = ((x1 - x0) * PX_PER_UNIT).ceil() as usize + 5;
        let h = ((y1 - y0) * PX_PER_UNIT).ceil() as usize + 5;
        let to_px = |p: &Pt| {
            Point::new(
                (f64::from(p[0]) - origin.x) * PX_PER_UNIT,
                (f64::from(p[1]) - origin.y) * PX_PER_UNIT,
            )
        };
        let px: Vec<[Point; 2]> = segments.iter().map(|s| [to_px(&s[0]), to_px(&s[1])]).collect();
        let mut ink = fill_nonzero(&px, w, h);
        fill_slivers(&mut ink, w, h);
        ink.iter()
            .any(|&b| b)
            .then_some(GlyphRaster { w, h, origin, ink })
    }

    /// Font-unit position of pixel (x, y)'s centre.
    fn at(&self, x: f64, y: f64) -> Point {
        Point::new(
            self.origin.x + (x + 0.5) / PX_PER_UNIT,
            self.origin.y + (y + 0.5) / PX_PER_UNIT,
        )
    }

    /// Connected parts of the ink (8-neighbours).
    #[cfg(test)]
    pub(crate) fn parts(&self) -> usize {
        flood::components(&self.ink, self.w, self.h, Neighbours::Eight)
            .sizes
            .len()
    }

    /// Enclosed holes: background parts (4-neighbours) that do not reach
    /// the border, with their areas in pixels.
    #[cfg(test)]
    pub(crate) fn holes(&self) -> Vec<usize> {
        let bg: Vec<bool> = self.ink.iter().map(|&b| !b).collect();
        let c = flood::components(&bg, self.w, self.h, Neighbours::Four);
        c.sizes
            .iter()
            .zip(&c.on_edge)
            .filter(|(_, &e)| !e)
            .map(|(&n, _)| n)
            .collect()
    }
}

/// Fills closed contours given as line segments in pixel coordinates
/// (non-zero winding) on a `w` × `h` grid: pixel (x, y), centred at
/// (x + 0.5, y + 0.5), is ink when the contours wind around its centre.
pub(crate) fn fill_nonzero(segments: &[[Point; 2]], w: usize, h: usize) -> Vec<bool> {
    let mut ink = vec![false; w * h];
    let mut crossings: Vec<(f64, i32)> = Vec::new();
    for y in 0..h {
        let yc = y as f64 + 0.5;
        crossings.clear();
        for &[a, b] in segments {
            if (a.y <= yc) == (b.y <= yc) {
                continue;
            }
            let t = (yc - a.y) / (b.y - a.y);
            crossings.push((a.x + t * (b.x - a.x), if b.y > a.y { 1 } else { -1 }));
        }
        crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut winding = 0;
        for pair in crossings.windows(2) {
            winding += pair[0].1;
            if winding == 0 {
                continue;
            }
            let from = (pair[0].0 - 0.5).ceil().max(0.0) as usize;
            let to = (pair[1].0 - 0.5).floor();
            if to < 0.0 {
                continue;
            }
            for x in from..=(to as usize).min(w.saturating_sub(1)) {
                ink[y * w + x] = true;
            }
        }
    }
    ink
}

/// Holes smaller than this (font units squared) are slivers where two
/// contours of the outline meet, not counters: they are filled before
/// thinning.
pub(crate) const MIN_HOLE: f64 = 1.0;

/// Fills the enclosed background parts smaller than [`MIN_HOLE`].
fn fill_slivers(ink: &mut [bool], w: usize, h: usize) {
    let bg: Vec<bool> = ink.iter().map(|&b| !b).collect();
    let c = flood::components(&bg, w, h, Neighbours::Four);
    let min = (MIN_HOLE * PX_PER_UNIT * PX_PER_UNIT) as usize;
    for (i, &l) in c.labels.iter().enumerate() {
        let l = l as usize;
        if l < c.sizes.len() && !c.on_edge[l] && c.sizes[l] < min {
            ink[i] = true;
        }
    }
}

/// Thins the 2×2 blocks thinning leaves (a square dot's centre): one
/// pixel of each goes, so the block is a path, not a four-pixel loop.
fn break_blocks(m: &mut [bool], w: usize, h: usize) {
    for y in 0..h.saturating_sub(1) {
        for x in 0..w.saturating_sub(1) {
            let block = [y * w + x, y * w + x + 1, (y + 1) * w + x, (y + 1) * w + x + 1];
            if block.iter().all(|&i| m[i]) {
                // The corner with the fewest neighbours outside the block.
                let outside = |i: usize| -> usize {
                    let (px, py) = ((i % w) as i64, (i / w) as i64);
                    NEIGHBOURS
                        .iter()
                        .filter(|(dx, dy)| {
                            let (nx, ny) = (px + dx, py + dy);
                            nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h && {
                                let j = ny as usize * w + nx as usize;
                                m[j] && !block.contains(&j)
                            }
                        })
                        .count()
                };
                if let Some(&i) = block.iter().min_by_key(|&&i| outside(i)) {
                    m[i] = false;
                }
            }
        }
    }
}

/// The eight neighbours, clockwise from north (Zhang–Suen's P2..P9).
const NEIGHBOURS: [(i64, i64); 8] = [
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
];

/// Zhang–Suen thinning: peels the boundary in two alternating sub-passes
/// until only a one-pixel-wide centre line is left. Topology is kept (no
/// part splits, no hole opens or closes). The raster has an empty border.
fn thin(ink: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut m = ink.to_vec();
    let mut drop = Vec::new();
    loop {
        let mut changed = false;
        for pass in 0..2 {
            drop.clear();
            for y in 1..h.saturating_sub(1) {
                for x in 1..w.saturating_sub(1) {
                    let i = y * w + x;
                    if !m[i] {
                        continue;
                    }
                    let p: [bool; 8] =
                        NEIGHBOURS.map(|(dx, dy)| m[(y as i64 + dy) as usize * w + (x as i64 + dx) as usize]);
                    let b = p.iter().filter(|&&v| v).count();
                    if !(2..=6).contains(&b) {
                        continue;
                    }
                    let a = (0..8).filter(|&k| !p[k] && p[(k + 1) % 8]).count();
                    if a != 1 {
                        continue;
                    }
                    // p[0]=N, p[2]=E, p[4]=S, p[6]=W: the first pass peels south-east
                    // boundaries and corners, the second north-west ones.
                    let ok = if pass == 0 {
                        !(p[2] && p[4] && (p[0] || p[6]))
                    } else {
                        !(p[0] && p[6] && (p[2] || p[4]))
                    };
                    if ok {
                        drop.push(i);
                    }
                }
            }
            changed |= !drop.is_empty();
            for &i in &drop {
                m[i] = false;
            }
        }
        if !changed {
            return m;
        }
    }
}

/// The one-pixel skeleton as a graph: pixel neighbours, where a diagonal
/// neighbour counts only when no pixel beside both links them already (so a
/// staircase is a path, not a chain of triangles).
struct PixelGraph<'a> {
    on: &'a [bool],
    w: usize,
    h: usize,
}

impl PixelGraph<'_> {
    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (x, y) = ((i % self.w) as i64, (i / self.w) as i64);
        let on = |x: i64, y: i64| -> bool {
            x >= 0
                && y >= 0
                && x < self.w as i64
                && y < self.h as i64
                && self.on[y as usize * self.w + x as usize]
        };
        NEIGHBOURS.into_iter().filter_map(move |(dx, dy)| {
            if !on(x + dx, y + dy) {
                return None;
            }
            if dx != 0 && dy != 0 && (on(x + dx, y) || on(x, y + dy)) {
                return None;
            }
            Some((y + dy) as usize * self.w + (x + dx) as usize)
        })
    }

    fn degree(&self, i: usize) -> usize {
        self.neighbours(i).count()
    }
}

/// One traced branch of the skeleton: its pixels from one node to another
/// (both ends included), and whether each end is a free end (degree 1).
struct Branch {
    pixels: Vec<usize>,
    free: [bool; 2],
}

/// Traces the skeleton `on` into branches between nodes (pixels whose degree
/// is not 2; neighbouring junction pixels are one node) plus closed loops.
fn branches(on: &[bool], w: usize, h: usize) -> Vec<Branch> {
    let g = PixelGraph { on, w, h };
    let deg: Vec<usize> = (0..on.len())
        .map(|i| if on[i] { g.degree(i) } else { 0 })
        .collect();
    let is_node = |i: usize| on[i] && deg[i] != 2;
    let mut used = vec![false; on.len()];
    let mut out = Vec::new();
    for start in 0..on.len() {
        if !is_node(start) {
            continue;
        }
        if deg[start] == 0 {
            out.push(Branch {
                pixels: vec![start],
                free: [true, true],
            });
            continue;
        }
        for first in g.neighbours(start).collect::<Vec<_>>() {
            if is_node(first) {
                // Two nodes side by side: one link, traced from the lower index.
                if start < first {
                    out.push(Branch {
                        pixels: vec![start, first],
                        free: [deg[start] == 1, deg[first] == 1],
                    });
                }
                continue;
            }
            if used[first] {
                continue;
            }
            let mut pixels = vec![start, first];
            used[first] = true;
            let (mut prev, mut cur) = (start, first);
            loop {
                let next = g.neighbours(cur).find(|&n| n != prev && (is_node(n) || !used[n]));
                let Some(next) = next else { break };
                pixels.push(next);
                if is_node(next) {
                    break;
                }
                used[next] = true;
                (prev, cur) = (cur, next);
            }
            let end = *pixels.last().unwrap_or(&start);
            out.push(Branch {
                free: [deg[start] == 1, is_node(end) && deg[end] == 1],
                pixels,
            });
        }
    }
    // Loops with no node (an `o`'s ring): start anywhere.
    for start in 0..on.len() {
        if !on[start] || deg[start] != 2 || used[start] {
            continue;
        }
        used[start] = true;
        let mut pixels = vec![start];
        let (mut prev, mut cur) = (usize::MAX, start);
        loop {
            let next = g.neighbours(cur).find(|&n| n != prev && !used[n]);
            let Some(next) = next else { break };
            used[next] = true;
            pixels.push(next);
            (prev, cur) = (cur, next);
        }
        pixels.push(start);
        out.push(Branch {
            pixels,
            free: [false, false],
        });
    }
    out
}

/// Gives every part of the ink that thinning erased completely its deepest
/// pixel back. Zhang–Suen deletes a 2 × 2 block whole, so a small round dot
/// (EB Garamond's `i`) could vanish and the letter lose a part; the pixel
/// becomes a dot's short bar in [`centre_lines`].
fn keep_every_part(ink: &[bool], on: &mut [bool], w: usize, h: usize) {
    let parts = flood::components(ink, w, h, Neighbours::Eight);
    let mut kept = vec![false; parts.sizes.len()];
    for (i, &l) in parts.labels.iter().enumerate() {
        if on[i] && (l as usize) < kept.len() {
            kept[l as usize] = true;
        }
    }
    for (part, _) in kept.iter().enumerate().filter(|(_, &k)| !k) {
        let deepest = (0..ink.len())
            .filter(|&i| parts.labels[i] as usize == part)
            .map(|i| (half_width(ink, w, h, i), i))
            .fold(None, |best: Option<(f64, usize)>, c| match best {
                Some(b) if b.0 >= c.0 => Some(b),
                _ => Some(c),
            });
        if let Some((_, i)) = deepest {
            on[i] = true;
        }
    }
}

/// Each joint's distance to the nearest segment of the outline (font
/// units): a centre-line joint's stroke half-width.
pub(crate) fn joint_widths(joints: &[Point], outline: &[[Point; 2]]) -> Vec<f64> {
    joints
        .iter()
        .map(|&p| {
            outline
                .iter()
                .map(|&[a, b]| crate::stage2::geom::segment_distance(p, a, b))
                .fold(f64::INFINITY, f64::min)
        })
        .map(|d| if d.is_finite() { d } else { 0.0 })
        .collect()
}

/// Distance (pixels) from ink pixel `i` to the nearest background pixel.
fn half_width(ink: &[bool], w: usize, h: usize, i: usize) -> f64 {
    let (x, y) = ((i % w) as i64, (i / w) as i64);
    let mut best = f64::MAX;
    for r in 1..(w.max(h) as i64) {
        if (r as f64) > best {
            break;
        }
        for dy in -r..=r {
            for dx in -r..=r {
                if dx.abs() != r && dy.abs() != r {
                    continue;
                }
                let (nx, ny) = (x + dx, y + dy);
                let bg = nx < 0
                    || ny < 0
                    || nx >= w as i64
                    || ny >= h as i64
                    || !ink[ny as usize * w + nx as usize];
                if bg {
                    best = best.min(((dx * dx + dy * dy) as f64).sqrt());
                }
            }
        }
    }
    best
}

/// The centre-line polylines of a filled glyph, font units: thinned, spurs
/// pruned, traced between junctions and ends, simplified.
pub(crate) fn centre_lines(r: &GlyphRaster) -> Vec<Vec<Point>> {
    let (w, h) = (r.w, r.h);
    let mut on = thin(&r.ink, w, h);
    break_blocks(&mut on, w, h);
    keep_every_part(&r.ink, &mut on, w, h);
    // Prune spurs until none is left (each pass can expose the next).
    for _ in 0..8 {
        let mut pruned = false;
        for b in branches(&on, w, h) {
            let junction = match b.free {
                [true, false] => b.pixels.len() - 1,
                [false, true] => 0,
                _ => continue,
            };
            let len = b.pixels.len() as f64 - 1.0;
            let limit = SPUR * half_width(&r.ink, w, h, b.pixels[junction]);
            if len < limit {
                let keep = b.pixels[junction];
                for &p in &b.pixels {
                    if p != keep {
                        on[p] = false;
                    }
                }
                pruned = true;
            }
        }
        if !pruned {
            break;
        }
    }
    let all = branches(&on, w, h);
    let on_ref = &on;
    all.iter()
        .map(|b| {
            let pts: Vec<Point> = b
                .pixels
                .iter()
                .map(|&i| r.at((i % w) as f64, (i / w) as f64))
                .collect();
            match pts[..] {
                // A dot thinned to one pixel: a short bar across it, so that
                // it has an edge to draw and bend (no loop: a dot is no counter).
                [p] => vec![p - kurbo::Vec2::new(DOT, 0.0), p + kurbo::Vec2::new(DOT, 0.0)],
                _ => {
                    let mut line = simplify(&pts, SIMPLIFY);
                    // Thinning stops half a stroke short of each free end:
                    // the centre line is carried on to the outline's end.
                    for (end, free) in [(0, b.free[0]), (1, b.free[1])] {
                        let n = b.pixels.len();
                        let (tip, back) = if end == 0 {
                            (0, (n - 1).min(3))
                        } else {
                            (n - 1, n.saturating_sub(4))
                        };
                        let dir = pts[tip] - pts[back];
                        if !free || dir.hypot() < 1e-9 {
                            continue;
                        }
                        let reach = half_width(&r.ink, w, h, b.pixels[tip]) / PX_PER_UNIT;
                        let p = pts[tip] + dir.normalize() * reach;
                        // Not where the joint graph would join it to another stroke.
                        let near_other = (0..on_ref.len()).any(|i| {
                            on_ref[i]
                                && !b.pixels.contains(&i)
                                && r.at((i % w) as f64, (i / w) as f64).distance(p) < 2.0 * MERGE_EPS
                        });
                        if near_other {
                            continue;
                        }
                        if end == 0 {
                            line[0] = p;
                        } else if let Some(last) = line.last_mut() {
                            *last = p;
                        }
                    }
                    line
                }
            }
        })
        .collect()
}

/// Douglas–Peucker simplification of a polyline (ends kept).
pub(crate) fn simplify(pts: &[Point], tol: f64) -> Vec<Point> {
    if pts.len() <= 2 {
        return pts.to_vec();
    }
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (pa, pb) = (pts[a], pts[b]);
        let seg = pb - pa;
        let len2 = seg.hypot2();
        let (mut far, mut far_d) = (a, 0.0);
        for (k, &p) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = if len2 < 1e-12 {
                (p - pa).hypot()
            } else {
                let t = ((p - pa).dot(seg) / len2).clamp(0.0, 1.0);
                (p - (pa + seg * t)).hypot()
            };
            if d > far_d {
                far = k;
                far_d = d;
            }
        }
        if far_d > tol {
            keep[far] = true;
            stack.push((a, far));
            stack.push((far, b));
        }
    }
    pts.iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(&p, _)| p)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(cx: f32, cy: f32, r: f32, ccw: bool) -> Vec<[Pt; 2]> {
        let n = 64;
        (0..n)
            .map(|k| {
                let a = |k: usize| {
                    let t = k as f32 / n as f32 * std::f32::consts::TAU * if ccw { -1.0 } else { 1.0 };
                    [cx + r * t.cos(), cy + r * t.sin()]
                };
                [a(k), a(k + 1)]
            })
            .collect()
    }

    /// The rectangle [x0, x1] × [y0, y1] as a closed contour.
    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Vec<[Pt; 2]> {
        vec![
            [[x0, y0], [x1, y0]],
            [[x1, y0], [x1, y1]],
            [[x1, y1], [x0, y1]],
            [[x0, y1], [x0, y0]],
        ]
    }

    #[test]
    fn a_ring_fills_with_one_hole_and_thins_to_one_loop() {
        let mut segs = ring(10.0, 10.0, 8.0, false);
        segs.extend(ring(10.0, 10.0, 5.0, true));
        let r = GlyphRaster::fill(&segs).unwrap();
        assert_eq!(r.parts(), 1);
        assert_eq!(r.holes().len(), 1);
        let lines = centre_lines(&r);
        assert_eq!(lines.len(), 1, "{lines:?}");
        let l = &lines[0];
        assert!(l.first() == l.last(), "a closed loop");
        for p in l {
            let d = ((p.x - 10.0).powi(2) + (p.y - 10.0).powi(2)).sqrt();
            assert!((d - 6.5).abs() < 0.6, "on the ring's middle: {d}");
        }
    }

    /// A joint's width is the stroke's half-width there: a bar's joints
    /// measure half its width (the ends less: they sit in its end caps), and
    /// a serif face's `o` is thick at its sides and thin at its top and
    /// bottom, as the font draws it.
    #[test]
    fn joints_keep_the_fonts_stroke_width() {
        use crate::font::SkeletonFont;
        // A 3 × 20 bar: every joint but the two ends is 1.5 from its sides.
        let segs = rect(0.0, 0.0, 3.0, 20.0);
        let r = GlyphRaster::fill(&segs).unwrap();
        let g = crate::font::build_joint_graph(&centre_lines(&r), 1.6);
        let outline: Vec<[Point; 2]> = segs
            .iter()
            .map(|s| s.map(|p| Point::new(f64::from(p[0]), f64::from(p[1]))))
            .collect();
        let w = joint_widths(&g.joints, &outline);
        assert_eq!(w.len(), g.joints.len());
        let inner: Vec<f64> = g
            .joints
            .iter()
            .zip(&w)
            .filter(|(p, _)| p.y > 2.0 && p.y < 18.0)
            .map(|(_, &w)| w)
            .collect();
        assert!(inner.len() > 5);
        assert!(inner.iter().all(|w| (w - 1.5).abs() < 0.25), "{inner:?}");

        let font = SkeletonFont::load("Liberation Serif", 1.6).unwrap();
        let o = font.glyph('o').unwrap();
        assert_eq!(o.widths.len(), o.joints.len());
        let (lo, hi) = o
            .joints
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.y), a.1.max(p.y)));
        let mid = 0.5 * (lo + hi);
        let (mut sides, mut ends) = (Vec::new(), Vec::new());
        for (p, &w) in o.joints.iter().zip(&o.widths) {
            if (p.y - mid).abs() < 0.15 * (hi - lo) {
                sides.push(w);
            } else if (p.y - mid).abs() > 0.45 * (hi - lo) {
                ends.push(w);
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let reference = font.reference_width().unwrap();
        eprintln!(
            "Liberation Serif o: sides {:.2}, top and bottom {:.2}, the font's {reference:.2}",
            mean(&sides),
            mean(&ends)
        );
        assert!(!sides.is_empty() && !ends.is_empty());
        assert!(mean(&sides) > 1.8 * mean(&ends), "{sides:?} {ends:?}");
        assert!(reference > mean(&ends) && reference < mean(&sides));
        for name in crate::font::SHIPPED_FONTS {
            let w = SkeletonFont::load(name, 1.6).unwrap().reference_width().unwrap();
            eprintln!("{name}: typical stroke half-width {w:.2} font units");
            assert!((0.3..4.0).contains(&w), "{name}: {w}");
        }
        assert!(SkeletonFont::embedded(1.6).unwrap().reference_width().is_none());
        assert!(SkeletonFont::embedded(1.6)
            .unwrap()
            .glyph('o')
            .unwrap()
            .widths
            .is_empty());
    }

    /// Every alphanumeric of every shipped font: the skeleton's joint graph
    /// has one component per outline part and one cycle per counter.
    #[test]
    fn shipped_fonts_keep_every_glyphs_parts_and_holes() {
        use crate::font::{SkeletonFont, SHIPPED_FONTS};
        let mut wrong = Vec::new();
        for name in SHIPPED_FONTS {
            let font = SkeletonFont::load(name, 1.6).unwrap();
            let (data, index) = super::super::font_bytes(name).unwrap();
            let face = FontVec::try_from_vec_and_index(data, index).unwrap();
            let s = frame_scale(&face).unwrap();
            for ch in ('0'..='9').chain('a'..='z').chain('A'..='Z') {
                let (_, segs) = glyph_segments(&face, ch, s).unwrap();
                let r = GlyphRaster::fill(&segs).unwrap();
                let g = font.glyph(ch).unwrap();
                let (parts, _) = crate::font::graph::components(g.joints.len(), &g.edges);
                let cycles = g.edges.len() + parts - g.joints.len();
                let holes = r.holes();
                if (parts, cycles) != (r.parts(), holes.len()) {
                    wrong.push(format!(
                        "{name} {ch:?}: graph {parts} parts {cycles} cycles, glyph {} parts, holes {holes:?}",
                        r.parts(),
                    ));
                }
            }
            let holes = |ch| {
                let g = font.glyph(ch).unwrap();
                g.edges.len() + crate::font::graph::components(g.joints.len(), &g.edges).0 - g.joints.len()
            };
            // A script face draws its own loops (Dancing Script's `l`); the
            // check against the glyph above covers it.
            if name != "Dancing Script" {
                assert_eq!(
                    [holes('o'), holes('B'), holes('8'), holes('l')],
                    [1, 2, 2, 0],
                    "{name}"
                );
            }
        }
        assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    }

    #[test]
    fn a_dot_that_thinning_erases_keeps_a_centre_line() {
        // A 2 × 2 pixel block (Zhang–Suen deletes it whole) beside a stem:
        // the glyph has two parts, so its centre lines must have two.
        let (w, h) = (12, 24);
        let mut ink = vec![false; w * h];
        for (x, y) in [(3, 3), (4, 3), (3, 4), (4, 4)] {
            ink[y * w + x] = true;
        }
        for y in 8..22 {
            for x in 2..6 {
                ink[y * w + x] = true;
            }
        }
        let thinned = thin(&ink, w, h);
        assert!(!thinned[3 * w + 3] && !thinned[3 * w + 4] && !thinned[4 * w + 3] && !thinned[4 * w + 4]);
        let r = GlyphRaster {
            w,
            h,
            origin: Point::ZERO,
            ink,
        };
        let lines = centre_lines(&r);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(
            lines.iter().any(|l| l.iter().all(|p| p.y < 1.0)),
            "no line at the dot: {lines:?}"
        );
    }

    #[test]
    fn a_bar_thins_to_one_straight_line_without_spurs() {
        let r = GlyphRaster::fill(&rect(0.0, 0.0, 3.0, 20.0)).unwrap();
        let lines = centre_lines(&r);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert_eq!(lines[0].len(), 2, "straight: {:?}", lines[0]);
        let (a, b) = (lines[0][0], lines[0][1]);
        assert!((a.x - 1.5).abs() < 0.3 && (b.x - 1.5).abs() < 0.3);
        assert!((a.y - b.y).abs() > 15.0, "runs most of the bar: {a:?} {b:?}");
    }
}

//! Filling a letter's region: the letter grows from its thin stroke into its
//! region M_k (the band C removed) the way the letters of a compact calligram
//! fill their shape, while its own negative space stays open.
//!
//! The negative space is found on the skeleton graph, not on a template of
//! holes: a pixel is kept open when two parts of the letter's skeleton that
//! are *far apart along the skeleton* are both about as near to it — the legs
//! of `n` and `m`, the arms of `E`, the two ends of `c`, the sides of a counter
//! (`o`, `e`, `a`, `B`), a dot and its stem. Parts are far apart when the walk
//! along the skeleton between their nearest points is longer than the straight
//! line between them by more than [`DETOUR`] times the pixel's distance (the
//! two sides of an `o`'s counter are; the two arms at the inner corner of an
//! `L` are not, so corners fill), and when the pixel lies *between* them (the
//! two feet on opposite sides of it) — or both feet are free ends of the
//! skeleton (the mouth of `c`, the ends of `s`): outside a letter's arch, beyond
//! two strokes that merely point the same way, there is no negative space to
//! keep. Such a pixel is open when
//!
//! ```text
//! d_far − d_near < min_gap + gap_growth · d_near
//! ```
//!
//! i.e. within a band around the medial line between the two parts whose width
//! grows with the strokes' thickness: two parallel strokes D apart keep a gap
//! of at least `min_gap`, and with `gap_growth` = 1 each stroke's half-width
//! stops at (D − min_gap) / 3 — strokes and the white between them in the
//! proportions of a bold typeface.
//!
//! The fill itself: the glyph is the thin stroke Stage 2's radius selection
//! chose, united with a variable-width stroke over the open pixels of the
//! region: each joint gets a radius, and each segment is a capsule whose
//! radius runs from one joint's to the other's. Up to f = [`STROKE_FILL`] a
//! joint's radius grows from the thin radius to its clearance (its distance
//! to the nearest pixel that may not take ink), smoothed along the skeleton
//! so the width varies gently, as a typeface's does. From there to
//! [`CENTRED_FILL`] the strokes move across themselves towards the middle of
//! the room they stand in and widen to the clearance they find there: a
//! stroke that Stage 1 left beside the figure's edge grows into the room on
//! its other side, and the letter keeps even, smooth strokes. Beyond it the
//! radii rise on towards the farthest open pixel of the region and the stroke
//! is clipped by what may take ink, while the white kept between far parts
//! narrows ([`narrower`]: `min_gap` to [`FILLED_GAP`] of itself, `gap_growth`
//! to 0), so at f = 1 the letter fills its whole region but for thin white
//! lines along its counters and between its strokes, as a compact calligram's
//! letters do. Letters drawn bold for their size already reach the wider
//! rule's white at the centred fill, so this last part is where most of the
//! figure comes from. The added part is opened morphologically (spikes and
//! one-pixel necks go). Each letter tries a few fills up to the requested one
//! and keeps the fullest that the readability scorer still reads about as
//! well as the thin stroke and that keeps every counter the thin stroke has.

use kurbo::Point;

use super::geom::project_on_segment;
use super::radius::{Query, Region, MIN_COUNTER_FRACTION};
use super::raster::{BoxMask, PixRect, NONE};
use super::regions::nearest_seed;

/// Two skeleton points are "far apart along the skeleton" when the walk
/// between them exceeds their straight distance by more than this times the
/// pixel's distance to the skeleton (opposite sides of a round counter: ≈ 1.14;
/// the inner corner of a right angle: ≈ 0.59).
pub(crate) const DETOUR: f64 = 0.85;

/// Fills tried per letter, as fractions of the requested fill, fullest first;
/// the thin stroke (0) is always the last resort.
pub(crate) const FILL_STEPS: [f64; 4] = [1.0, 0.75, 0.5, 0.25];

/// A filled candidate counts as readable when the scorer's probability is at
/// least the thin stroke's minus this.
pub(crate) const READ_TOLERANCE: f64 = 0.15;

/// The white kept between two letters' fills, as a fraction of `min_gap`
/// (constant, as the white lines between a compact calligram's letters are).
pub(crate) const LETTER_GAP: f64 = 0.5;

/// Radius of the morphological opening of the added fill, as a fraction of
/// the letter's stroke radius.
pub(crate) const OPEN_FRACTION: f64 = 0.5;

/// How a letter's negative space is kept open (output pixels).
#[derive(Clone, Copy, Debug)]
pub(crate) struct GapRule {
    /// Smallest gap between far parts, px.
    pub(crate) min_gap: f64,
    /// Growth of the gap with the distance to the nearer part (γ above).
    pub(crate) growth: f64,
    /// Distances below this count as this in the detour test (the stroke
    /// radius: parts meeting at a joint are never far at the joint).
    pub(crate) floor: f64,
}

/// A letter's skeleton: joints and segments (joint index pairs).
#[derive(Clone, Copy)]
pub(crate) struct Skeleton<'a> {
    pub(crate) joints: &'a [Point],
    pub(crate) segs: &'a [[usize; 2]],
}

impl Skeleton<'_> {
    /// Each joint's neighbours along the segments (self-loops and segments
    /// naming a joint that does not exist left out).
    fn neighbours(&self) -> Vec<Vec<usize>> {
        let n = self.joints.len();
        let mut out = vec![Vec::new(); n];
        for &[a, b] in self.segs {
            if a < n && b < n && a != b {
                out[a].push(b);
                out[b].push(a);
            }
        }
        out
    }
}

/// The result of filling one letter.
pub(crate) struct Filled {
    pub(crate) glyph: BoxMask,
    /// The fill used, in [0, requested].
    pub(crate) fill: f64,
    /// The scorer's probability of the glyph kept.
    pub(crate) readability: f64,
}

/// Shortest walks along the skeleton between joints (n × n, row-major;
/// +∞ between disconnected parts).
fn joint_geodesics(sk: Skeleton<'_>) -> Vec<f64> {
    let n = sk.joints.len();
    let mut g = vec![f64::INFINITY; n * n];
    for i in 0..n {
        g[i * n + i] = 0.0;
    }
    for &[a, b] in sk.segs {
        if a < n && b < n {
            let l = sk.joints[a].distance(sk.joints[b]);
            g[a * n + b] = g[a * n + b].min(l);
            g[b * n + a] = g[b * n + a].min(l);
        }
    }
    // Floyd–Warshall: a letter has at most a few hundred joints.
    for k in 0..n {
        for i in 0..n {
            let gik = g[i * n + k];
            if gik.is_infinite() {
                continue;
            }
            for j in 0..n {
                let v = gik + g[k * n + j];
                if v < g[i * n + j] {
                    g[i * n + j] = v;
                }
            }
        }
    }
    g
}

/// The nearest point of one segment to a pixel.
#[derive(Clone, Copy)]
struct Foot {
    seg: usize,
    /// Distance along the segment from its first joint.
    along: f64,
    point: Point,
    dist: f64,
    /// The foot is a free end of the skeleton (a joint with one segment).
    end: bool,
}

/// Walk along the skeleton between two feet.
fn walk(sk: Skeleton<'_>, geo: &[f64], lens: &[f64], a: &Foot, b: &Foot) -> f64 {
    if a.seg == b.seg {
        return (a.along - b.along).abs();
    }
    let n = sk.joints.len();
    let [a0, a1] = sk.segs[a.seg];
    let [b0, b1] = sk.segs[b.seg];
    let ends_a = [(a0, a.along), (a1, lens[a.seg] - a.along)];
    let ends_b = [(b0, b.along), (b1, lens[b.seg] - b.along)];
    let mut best = f64::INFINITY;
    for (ja, da) in ends_a {
        for (jb, db) in ends_b {
            best = best.min(da + geo[ja * n + jb] + db);
        }
    }
    best
}

/// Where a letter's own negative space lies (see the module docs), measured once under a rule and
/// then opened under it or any narrower one ([`Gaps::open`]): per pixel of the
/// region's rectangle its distances to the nearer part of the skeleton and to
/// the nearest far part (infinite where none is far, between and within the
/// rule's reach).
pub(crate) struct Gaps {
    near: Vec<f64>,
    far: Vec<f64>,
}

impl Gaps {
    pub(crate) fn measure(region: &Region<'_>, sk: Skeleton<'_>, rule: &GapRule) -> Gaps {
        let rect = region.rect;
        let (rw, rh) = (rect.width(), rect.height());
        let mut gaps = Gaps {
            near: vec![0.0; rw * rh],
            far: vec![f64::INFINITY; rw * rh],
        };
        let segs: Vec<[usize; 2]> = sk
            .segs
            .iter()
            .copied()
            .filter(|&[a, b]| a < sk.joints.len() && b < sk.joints.len())
            .collect();
        if segs.len() < 2 {
            return gaps;
        }
        let sk = Skeleton {
            joints: sk.joints,
            segs: &segs,
        };
        let geo = joint_geodesics(sk);
        let lens: Vec<f64> = segs
            .iter()
            .map(|&[a, b]| sk.joints[a].distance(sk.joints[b]))
            .collect();
        let mut degree = vec![0usize; sk.joints.len()];
        for &[a, b] in &segs {
            degree[a] += 1;
            degree[b] += 1;
        }
        let mut feet: Vec<Foot> = Vec::with_capacity(segs.len());
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                if region.labels[y * region.width + x] != region.letter {
                    continue;
                }
                let p = Point::new(x as f64 + 0.5, y as f64 + 0.5);
                feet.clear();
                for (s, &[a, b]) in segs.iter().enumerate() {
                    let (t, q) = project_on_segment(p, sk.joints[a], sk.joints[b]);
                    let end = (t <= 0.0 && degree[a] == 1) || (t >= 1.0 && degree[b] == 1);
                    feet.push(Foot {
                        seg: s,
                        along: t * lens[s],
                        point: q,
                        dist: p.distance(q),
                        end,
                    });
                }
                let Some(near) = feet.iter().min_by(|u, v| u.dist.total_cmp(&v.dist)).copied() else {
                    continue;
                };
                let j = (y - rect.y0) * rw + x - rect.x0;
                gaps.near[j] = near.dist;
                let limit = near.dist + rule.min_gap + rule.growth * near.dist;
                let detour = DETOUR * near.dist.max(rule.floor);
                let to_near = near.point - p;
                gaps.far[j] = feet
                    .iter()
                    .filter(|f| {
                        f.seg != near.seg
                            && f.dist < limit
                            && ((near.end && f.end) || to_near.dot(f.point - p) < 0.0)
                            && walk(sk, &geo, &lens, &near, f) - near.point.distance(f.point) > detour
                    })
                    .map(|f| f.dist)
                    .fold(f64::INFINITY, f64::min);
            }
        }
        gaps
    }

    /// The open pixels under `rule` (no wider than the rule measured with).
    pub(crate) fn open(&self, rule: &GapRule) -> Vec<bool> {
        self.near
            .iter()
            .zip(&self.far)
            .map(|(&d, &f)| f < d + rule.min_gap + rule.growth * d)
            .collect()
    }
}

/// For every pixel of the region's rectangle: whether it lies in the white
/// kept between this letter and another one — within [`LETTER_GAP`] ·
/// `min_gap` / 2 of a neighbouring letter's region (a constant white, as
/// between a compact calligram's letters). Borders with the paper around the
/// figure do not count.
pub(crate) fn between_letters(region: &Region<'_>, rule: &GapRule) -> Vec<bool> {
    let rect = region.rect;
    let (rw, rh) = (rect.width(), rect.height());
    let mut open = vec![false; rw * rh];
    let margin = (LETTER_GAP * rule.min_gap / 2.0).ceil() as usize + 1;
    let height = region.labels.len() / region.width.max(1);
    let (ex0, ey0) = (rect.x0.saturating_sub(margin), rect.y0.saturating_sub(margin));
    let (ex1, ey1) = (
        (rect.x1 + margin).min(region.width),
        (rect.y1 + margin).min(height),
    );
    let (ew, eh) = (ex1 - ex0, ey1 - ey0);
    let mut seeds = vec![NONE; ew * eh];
    let mut any = false;
    for y in ey0..ey1 {
        for x in ex0..ex1 {
            let l = region.labels[y * region.width + x];
            if l >= 0 && l != region.letter {
                seeds[(y - ey0) * ew + x - ex0] = ((y - ey0) * ew + x - ex0) as u32;
                any = true;
            }
        }
    }
    if !any {
        return open;
    }
    let nearest = nearest_seed(ew, eh, &seeds);
    for y in rect.y0..rect.y1 {
        for x in rect.x0..rect.x1 {
            let i = y * region.width + x;
            if region.labels[i] != region.letter {
                continue;
            }
            let j = (y - ey0) * ew + x - ex0;
            let s = nearest[j];
            if s == NONE {
                continue;
            }
            let (sx, sy) = ((s as usize % ew) as f64, (s as usize / ew) as f64);
            let b = ((sx - (x - ex0) as f64).powi(2) + (sy - (y - ey0) as f64).powi(2)).sqrt();
            open[(y - rect.y0) * rw + x - rect.x0] = 2.0 * b < LETTER_GAP * rule.min_gap;
        }
    }
    open
}

/// Passes of the smoothing of the joints' radii along the skeleton.
pub(crate) const RADIUS_SMOOTHING_PASSES: usize = 3;

/// For each pixel of the region's box, the nearest pixel that may not take
/// ink (outside M_k, the band, the letter's negative space, the white towards
/// other letters), or [`NONE`] when every pixel may.
fn nearest_forbidden(allowed: &[bool], rect: PixRect) -> Vec<u32> {
    let seeds: Vec<u32> = (0..allowed.len())
        .map(|j| if allowed[j] { NONE } else { j as u32 })
        .collect();
    nearest_seed(rect.width(), rect.height(), &seeds)
}

/// Each joint's clearance: its distance to the nearest pixel that may not
/// take ink (`near` from [`nearest_forbidden`]; outside the region's box
/// counts as such).
fn joint_clearance(near: &[u32], rect: PixRect, sk: Skeleton<'_>) -> Vec<f64> {
    let (rw, rh) = (rect.width(), rect.height());
    sk.joints
        .iter()
        .map(|p| {
            let (x, y) = (p.x - rect.x0 as f64, p.y - rect.y0 as f64);
            if !(x >= 0.0 && y >= 0.0 && x < rw as f64 && y < rh as f64) {
                return 0.0;
            }
            let (px, py) = (x as usize, y as usize);
            let edge = (x.min(rw as f64 - x)).min(y.min(rh as f64 - y));
            let s = near[py * rw + px];
            let to_forbidden = if s == NONE {
                f64::INFINITY
            } else {
                let (sx, sy) = ((s as usize % rw) as f64 + 0.5, (s as usize / rw) as f64 + 0.5);
                ((sx - x).powi(2) + (sy - y).powi(2)).sqrt() - 0.5
            };
            to_forbidden.min(edge).max(0.0)
        })
        .collect()
}

/// The fill at which the variable-width stroke reaches its clearance.
pub(crate) const STROKE_FILL: f64 = 0.5;

/// The fill at which the strokes stand in the middle of their room.
// Measured (README, "Letters that fill their region"): centring the strokes
// before widening them reads as well as the variable-width stroke at 0.5 or
// better, with more figure; past this fill the radii grow on into the region.
pub(crate) const CENTRED_FILL: f64 = 0.75;

/// At fill 1 the white kept between far parts of a letter narrows to this
/// fraction of `min_gap`, no longer growing with the strokes: from
/// [`CENTRED_FILL`] to 1 the letter's own gaps close in linearly towards the
/// thin white lines of a compact calligram.
pub(crate) const FILLED_GAP: f64 = 0.25;

/// The gap rule at fill `f`: `rule` up to [`CENTRED_FILL`], then narrowing
/// to [`FILLED_GAP`] at 1.
pub(crate) fn narrower(rule: &GapRule, f: f64) -> GapRule {
    let v = ((f - CENTRED_FILL) / (1.0 - CENTRED_FILL)).clamp(0.0, 1.0);
    GapRule {
        min_gap: rule.min_gap * (1.0 - (1.0 - FILLED_GAP) * v),
        growth: rule.growth * (1.0 - v),
        floor: rule.floor,
    }
}

/// The variable-width stroke at fill `f` (the allowed pixels it covers).
///
/// Up to [`STROKE_FILL`] each joint's radius grows from `thin` to its
/// clearance ([`joint_radii`]). From there to [`CENTRED_FILL`] the joints move
/// across their strokes towards the middle of the room ([`centred`]) and each
/// takes the clearance it has there, so a stroke beside the figure's edge
/// becomes as wide as the room on both of its sides. Beyond it every radius
/// rises on towards `r_full` (the farthest open pixel), clipped by what may
/// take ink, so at 1 the letter fills its whole open region — more figure,
/// less of a typeface's even stroke.
fn fill_stroke(
    allowed: &[bool],
    near: &[u32],
    rect: PixRect,
    sk: Skeleton<'_>,
    thin: f64,
    r_full: f64,
    f: f64,
) -> Vec<bool> {
    if f <= STROKE_FILL {
        let radii = joint_radii(&joint_clearance(near, rect, sk), sk, thin, f / STROKE_FILL);
        return variable_stroke(allowed, rect, sk, &radii);
    }
    let u = ((f - STROKE_FILL) / (CENTRED_FILL - STROKE_FILL)).min(1.0);
    let moved = centred(allowed, rect, sk, u);
    let sk = Skeleton {
        joints: &moved,
        segs: sk.segs,
    };
    let mut radii = joint_radii(&joint_clearance(near, rect, sk), sk, thin, 1.0);
    if f > CENTRED_FILL {
        let v = ((f - CENTRED_FILL) / (1.0 - CENTRED_FILL)).min(1.0);
        for r in &mut radii {
            *r += v * (r_full - *r).max(0.0);
        }
    }
    variable_stroke(allowed, rect, sk, &radii)
}

/// Each joint's stroke radius at fill `f`: from `thin` towards its clearance,
/// smoothed along the skeleton (a joint's radius moves towards its
/// neighbours' mean) and never beyond its clearance, so the width varies
/// gently along a stroke as a typeface's does.
fn joint_radii(clearance: &[f64], sk: Skeleton<'_>, thin: f64, f: f64) -> Vec<f64> {
    let n = clearance.len();
    let cap: Vec<f64> = clearance
        .iter()
        .map(|&c| thin + f * (c - thin).max(0.0))
        .collect();
    let mut r = cap.clone();
    let neighbours = sk.neighbours();
    for _ in 0..RADIUS_SMOOTHING_PASSES {
        let prev = r.clone();
        for j in 0..n {
            if neighbours[j].is_empty() {
                continue;
            }
            let mean = neighbours[j].iter().map(|&k| prev[k]).sum::<f64>() / neighbours[j].len() as f64;
            r[j] = (0.5 * prev[j] + 0.5 * mean).min(cap[j]);
        }
    }
    r
}

/// How far the allowed room reaches from `p` along `u` (px, half-pixel steps).
fn room_reach(allowed: &[bool], rect: PixRect, p: Point, u: kurbo::Vec2) -> f64 {
    let rw = rect.width();
    let inside = |q: Point| {
        let (x, y) = (q.x - rect.x0 as f64, q.y - rect.y0 as f64);
        x >= 0.0
            && y >= 0.0
            && x < rw as f64
            && y < rect.height() as f64
            && allowed[y as usize * rw + x as usize]
    };
    if !inside(p) {
        return 0.0;
    }
    let mut t = 0.0;
    let limit = (rw + rect.height()) as f64;
    while t < limit && inside(p + u * (t + 0.5)) {
        t += 0.5;
    }
    t
}

/// The joints moved, by `u` in [0, 1] of the way, to the middle of the room
/// across their stroke (the allowed pixels along the stroke's normal): a
/// stroke beside the figure's edge moves towards the open side, so that
/// growing it to its clearance fills the room on both sides. Junctions and
/// isolated joints stay; the offsets are smoothed along the skeleton.
fn centred(allowed: &[bool], rect: PixRect, sk: Skeleton<'_>, u: f64) -> Vec<Point> {
    let n = sk.joints.len();
    let neighbours = sk.neighbours();
    let mut offset: Vec<kurbo::Vec2> = (0..n)
        .map(|j| {
            let p = sk.joints[j];
            let t = match neighbours[j].as_slice() {
                [a] => sk.joints[*a] - p,
                [a, b] => sk.joints[*b] - sk.joints[*a],
                _ => return kurbo::Vec2::ZERO,
            };
            let len = t.hypot();
            if len < 1e-9 {
                return kurbo::Vec2::ZERO;
            }
            let normal = kurbo::Vec2::new(-t.y, t.x) / len;
            let (a, b) = (
                room_reach(allowed, rect, p, normal),
                room_reach(allowed, rect, p, -normal),
            );
            normal * (0.5 * (a - b) * u)
        })
        .collect();
    for _ in 0..RADIUS_SMOOTHING_PASSES {
        let prev = offset.clone();
        for j in 0..n {
            if !(1..=2).contains(&neighbours[j].len()) {
                continue;
            }
            let mean = neighbours[j]
                .iter()
                .fold(kurbo::Vec2::ZERO, |acc, &k| acc + prev[k])
                / neighbours[j].len() as f64;
            offset[j] = prev[j] * 0.5 + mean * 0.5;
        }
    }
    sk.joints.iter().zip(&offset).map(|(&p, &o)| p + o).collect()
}

/// The allowed pixels within the variable-width stroke: each segment a
/// capsule whose radius goes linearly from one joint's radius to the other's.
fn variable_stroke(allowed: &[bool], rect: PixRect, sk: Skeleton<'_>, radii: &[f64]) -> Vec<bool> {
    let rw = rect.width();
    let mut out = vec![false; rw * rect.height()];
    for (j, o) in out.iter_mut().enumerate() {
        if !allowed[j] {
            continue;
        }
        let p = Point::new((rect.x0 + j % rw) as f64 + 0.5, (rect.y0 + j / rw) as f64 + 0.5);
        *o = sk.segs.iter().any(|&[a, b]| {
            let (Some(&pa), Some(&pb), Some(&ra), Some(&rb)) =
                (sk.joints.get(a), sk.joints.get(b), radii.get(a), radii.get(b))
            else {
                return false;
            };
            let (t, q) = project_on_segment(p, pa, pb);
            p.distance(q) <= ra + t * (rb - ra)
        });
    }
    out
}

/// Morphological opening of `mask` (w × h) by a disc of radius `r` px.
fn open_mask(mask: &[bool], w: usize, h: usize, r: f64) -> Vec<bool> {
    if r <= 0.0 || w == 0 || h == 0 {
        return mask.to_vec();
    }
    let dist2 = |from: &[u32], i: usize| -> f64 {
        let s = from[i];
        if s == NONE {
            return f64::INFINITY;
        }
        let (sx, sy) = ((s as usize % w) as f64, (s as usize / w) as f64);
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        (sx - x).powi(2) + (sy - y).powi(2)
    };
    // Erode: ink farther than r from any paper (outside the box is paper).
    let paper: Vec<u32> = (0..w * h)
        .map(|i| if mask[i] { NONE } else { i as u32 })
        .collect();
    let near_paper = nearest_seed(w, h, &paper);
    let r2 = r * r;
    let eroded: Vec<u32> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let edge = (x.min(w - 1 - x).min(y).min(h - 1 - y) + 1) as f64;
            let inside = mask[i] && dist2(&near_paper, i) > r2 && edge > r;
            if inside {
                i as u32
            } else {
                NONE
            }
        })
        .collect();
    // Dilate the eroded ink back by r.
    let near_core = nearest_seed(w, h, &eroded);
    (0..w * h)
        .map(|i| mask[i] && dist2(&near_core, i) <= r2)
        .collect()
}

/// Fills letter k's region up to `fill` (see the module docs), starting from
/// `thin`, the glyph the radius selection chose (read `thin_read` by the
/// scorer, with `counters` open counters).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fill(
    region: &Region<'_>,
    sk: Skeleton<'_>,
    rule: &GapRule,
    thin: &BoxMask,
    thin_radius: f64,
    thin_read: f64,
    fill: f64,
    stroke: f64,
    q: &Query<'_>,
) -> Filled {
    let keep_thin = || Filled {
        glyph: thin.clone(),
        fill: 0.0,
        readability: thin_read,
    };
    if fill.is_nan() || fill <= 0.0 || region.rect.is_empty() {
        return keep_thin();
    }
    let rect = region.rect;
    let (rw, rh) = (rect.width(), rect.height());
    let gaps = Gaps::measure(region, sk, rule);
    let neighbours = between_letters(region, rule);
    // The region's pixels that may take ink under a rule, the farthest one's
    // distance and each pixel's nearest one that may not.
    let room = |rule: &GapRule| {
        let mut open = gaps.open(rule);
        for (o, n) in open.iter_mut().zip(&neighbours) {
            *o |= *n;
        }
        let mut allowed = vec![false; rw * rh];
        let mut r_full = thin_radius;
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let i = y * region.width + x;
                let j = (y - rect.y0) * rw + x - rect.x0;
                if region.labels[i] == region.letter && !region.band[i] && !open[j] {
                    allowed[j] = true;
                    r_full = r_full.max(f64::from(region.dist[i]));
                }
            }
        }
        let near = nearest_forbidden(&allowed, rect);
        (allowed, r_full, near)
    };
    let base = room(rule);
    let thin_counters = thin.counters(MIN_COUNTER_FRACTION);
    let mut masks = Vec::with_capacity(FILL_STEPS.len());
    for step in FILL_STEPS {
        let f = (fill * step).min(1.0);
        let narrowed;
        let (allowed, r_full, near) = if f > CENTRED_FILL {
            narrowed = room(&narrower(rule, f));
            (&narrowed.0, narrowed.1, &narrowed.2)
        } else {
            (&base.0, base.1, &base.2)
        };
        let added = fill_stroke(allowed, near, rect, sk, thin_radius, r_full, f);
        let added = open_mask(&added, rw, rh, OPEN_FRACTION * stroke);
        let mut m = BoxMask::empty_over(rect);
        for (j, ink) in m.ink.iter_mut().enumerate() {
            let (x, y) = (rect.x0 + j % rw, rect.y0 + j / rw);
            *ink = added[j] || thin.contains(x, y);
        }
        let m = m.cropped();
        if m.area() > 0 && m.counters(MIN_COUNTER_FRACTION) >= thin_counters {
            masks.push((f, m));
        }
    }
    if masks.is_empty() {
        return keep_thin();
    }
    let rects: Vec<_> = masks.iter().map(|(_, m)| m.as_rect()).collect();
    let probs = q.scorer.probabilities(&rects, q.frame, q.ch);
    let floor = thin_read - READ_TOLERANCE;
    for k in 0..masks.len() {
        let p = probs.get(k).copied().map_or(0.0, f64::from);
        if p.is_finite() && p >= floor {
            let (f, glyph) = masks.swap_remove(k);
            return Filled {
                glyph,
                fill: f,
                readability: p,
            };
        }
    }
    keep_thin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodesics_follow_the_graph() {
        let joints = [
            Point::new(0.0, 0.0),
            Point::new(3.0, 0.0),
            Point::new(3.0, 4.0),
            Point::new(9.0, 9.0),
        ];
        let segs = [[0, 1], [1, 2]];
        let g = joint_geodesics(Skeleton {
            joints: &joints,
            segs: &segs,
        });
        assert_eq!(g[2], 7.0);
        assert_eq!(g[4 + 2], 4.0);
        assert!(g[3].is_infinite());
    }

    #[test]
    fn a_fuller_fill_narrows_the_gaps_and_keeps_them_open() {
        // An `n`: two legs 20 px apart joined at the top, in a 40 px square region.
        let (w, h) = (40, 40);
        let labels = vec![0i32; w * h];
        let dist = vec![0.0f32; w * h];
        let band = vec![false; w * h];
        let region = Region {
            rect: PixRect {
                x0: 0,
                y0: 0,
                x1: w,
                y1: h,
            },
            width: w,
            labels: &labels,
            dist: &dist,
            band: &band,
            letter: 0,
        };
        let joints = [
            Point::new(10.0, 35.0),
            Point::new(10.0, 8.0),
            Point::new(30.0, 8.0),
            Point::new(30.0, 35.0),
        ];
        let segs = [[0, 1], [1, 2], [2, 3]];
        let sk = Skeleton {
            joints: &joints,
            segs: &segs,
        };
        let rule = GapRule {
            min_gap: 6.0,
            growth: 0.5,
            floor: 3.0,
        };
        let gaps = Gaps::measure(&region, sk, &rule);
        let row = |open: &[bool]| -> Vec<usize> { (0..w).filter(|x| open[25 * w + x]).collect() };
        // Up to the centred fill the rule is the letter's own.
        for f in [0.0, 0.5, CENTRED_FILL] {
            let r = narrower(&rule, f);
            assert_eq!((r.min_gap, r.growth), (rule.min_gap, rule.growth));
        }
        let wide = row(&gaps.open(&rule));
        let narrow = row(&gaps.open(&narrower(&rule, 1.0)));
        // Between the legs, about the middle: |d_far − d_near| < 6 + 0.5 d_near,
        // then < 1.5.
        assert_eq!(wide, (16..24).collect::<Vec<_>>());
        assert_eq!(narrow, vec![19, 20]);
        // Halfway the gap is between the two.
        let half = row(&gaps.open(&narrower(&rule, 0.875)));
        assert!(half.len() < wide.len() && half.len() > narrow.len(), "{half:?}");
    }

    #[test]
    fn opening_removes_spikes_and_keeps_bodies() {
        let (w, h) = (40, 30);
        let mut m = vec![false; w * h];
        for y in 5..25 {
            for x in 5..25 {
                m[y * w + x] = true;
            }
        }
        // A one-pixel spike out of the square.
        for x in 25..38 {
            m[15 * w + x] = true;
        }
        let o = open_mask(&m, w, h, 2.0);
        assert!(!o[15 * w + 32], "the spike is gone");
        assert!(o[15 * w + 15] && o[6 * w + 6], "the body stays");
    }

    #[test]
    fn a_stroke_beside_the_edge_moves_to_the_middle_of_its_room() {
        // A room 40 px wide; a vertical stroke 5 px from its left side.
        let rect = PixRect {
            x0: 0,
            y0: 0,
            x1: 40,
            y1: 60,
        };
        let allowed = vec![true; 40 * 60];
        let joints: Vec<Point> = (0..6).map(|k| Point::new(5.5, 5.0 + 10.0 * k as f64)).collect();
        let segs: Vec<[usize; 2]> = (0..5).map(|k| [k, k + 1]).collect();
        let sk = Skeleton {
            joints: &joints,
            segs: &segs,
        };
        let half = centred(&allowed, rect, sk, 0.5);
        let full = centred(&allowed, rect, sk, 1.0);
        // The middle joints: halfway, then all the way to x = 20.
        for j in 1..5 {
            assert!((half[j].x - 12.75).abs() < 1.5, "joint {j} at {:?}", half[j]);
            assert!((full[j].x - 20.0).abs() < 1.5, "joint {j} at {:?}", full[j]);
            assert!((full[j].y - joints[j].y).abs() < 1e-9, "moved along the stroke");
        }
        // Wider there than beside the edge: the room on both sides.
        let near = nearest_forbidden(&allowed, rect);
        let before = joint_clearance(&near, rect, sk);
        let moved = Skeleton {
            joints: &full,
            segs: &segs,
        };
        let after = joint_clearance(&near, rect, moved);
        assert!(after[2] > 3.0 * before[2], "{} against {}", after[2], before[2]);
    }
}

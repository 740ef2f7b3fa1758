//! Letters drawn from an outline font's own outline: the font's contours,
//! placed by the letter's fitted frame (font units → output pixels), carried
//! along with its skeleton's bends ([`Bones`]), filled with the non-zero rule
//! and kept inside the letter's region M_k with the protection band removed —
//! the same room a skeleton letter's stroke has. The fill then grows it from
//! there like a thin stroke.

use kurbo::{
    Affine, BezPath, CubicBez, Line, ParamCurve, ParamCurveArclen, PathEl, PathSeg, Point, QuadBez, Vec2,
};

use super::geom::project_on_segment;

use super::radius::Region;
use super::raster::{BoxMask, PixRect};
use crate::font::outline::{fill_nonzero, simplify};

/// A letter's whole outline (from [`whole_outline`]) kept to letter k's room
/// in `region` (M_k, the band removed); cropped to its ink (empty when none
/// is left).
pub(crate) fn in_region(whole: &BoxMask, region: &Region<'_>) -> BoxMask {
    let rect = region.rect;
    if rect.is_empty() {
        return BoxMask::default();
    }
    let mut m = BoxMask::empty_over(rect);
    let rw = rect.width();
    for (j, ink) in m.ink.iter_mut().enumerate() {
        let (x, y) = (rect.x0 + j % rw, rect.y0 + j / rw);
        let i = y * region.width + x;
        *ink = whole.contains(x, y) && region.labels[i] == region.letter && !region.band[i];
    }
    m.cropped()
}

/// The longest piece of an outline edge carried as a straight line, px.
const PIECE: f64 = 2.0;

/// At most this many pieces per edge (a degenerate, huge edge stays cheap).
const MAX_PIECES: usize = 4096;

/// A letter's skeleton before and after its bends (output pixels, the same
/// joints and segments): each point of its outline follows the bones near it
/// (linear blend skinning). A bone maps its rest segment onto its bent one —
/// the distance along it stretched with the bone, the distance across it kept,
/// so a stroke keeps its width — and a point takes the weighted mean of its
/// bones' maps, weight 1 / (d² + reach²)² for a bone d px away: the bones of
/// its own stroke carry it, a stroke across a counter hardly does.
#[derive(Clone, Copy)]
pub(crate) struct Bones<'a> {
    pub(crate) rest: &'a [Point],
    pub(crate) bent: &'a [Point],
    pub(crate) segs: &'a [[usize; 2]],
    /// About the stroke's half-width, px (at least 1 is used).
    pub(crate) reach: f64,
    /// Bones farther than this from a point, px, are left out of its mean
    /// (their weight is tiny; a point with no bone this near takes them all).
    /// Infinite for Stage 2; the app's canvas, which bends outlines on every
    /// snapshot, leaves out bones beyond [`CANVAS_CUTOFF`] reaches.
    pub(crate) cutoff: f64,
    /// How the rest pose was placed (font units → px), to keep the font's
    /// own stroke width across each bone: a placement that stretches a
    /// letter more one way than the other widens or thins its strokes, and
    /// the distance across a bone is then scaled back to the font's width
    /// times the placement's mean scale (the square root of its
    /// determinant). `None` keeps the placed width.
    pub(crate) font_frame: Option<Affine>,
}

impl Bones<'_> {
    /// Whether the bones moved at all (else every point stays where it is).
    fn moved(&self) -> bool {
        self.rest.len() == self.bent.len() && self.rest.iter().zip(self.bent).any(|(a, b)| a != b)
    }

    /// An outline's segments (output pixels, on the rest pose) carried with
    /// the bones, each cut first into pieces of at most [`PIECE`] px so that
    /// a long straight edge (the side of a stem) bends with them.
    pub(crate) fn carry_outline(&self, segments: impl Iterator<Item = [Point; 2]>) -> Vec<[Point; 2]> {
        let widths = self.width_factors();
        if !self.moved() && widths.iter().all(|&k| (k - 1.0).abs() < 1e-9) {
            return segments.collect();
        }
        let mut out = Vec::new();
        for [a, b] in segments {
            let len = a.distance(b);
            let pieces = if len.is_finite() {
                ((len / PIECE).ceil() as usize).clamp(1, MAX_PIECES)
            } else {
                1
            };
            let mut from = self.carry(a, &widths);
            for k in 1..=pieces {
                let to = self.carry(a.lerp(b, k as f64 / pieces as f64), &widths);
                out.push([from, to]);
                from = to;
            }
        }
        out
    }

    /// The font's own curves (output pixels, on the rest pose) carried with
    /// the bones as Béziers: each line, quadratic or cubic becomes cubics
    /// whose control points are its own carried (lines that stay straight
    /// stay lines), split in half where the carried curve would stray more
    /// than [`CARRY_TOLERANCE`] from the carried points of the font's curve —
    /// a bend is smooth on the scale of a stroke, so a few pieces per curve
    /// follow it. Unmoved bones leave the path as it is.
    pub(crate) fn carry_path(&self, path: &BezPath) -> BezPath {
        let widths = self.width_factors();
        if !self.moved() && widths.iter().all(|&k| (k - 1.0).abs() < 1e-9) {
            return path.clone();
        }
        let carry = |p: Point| self.carry(p, &widths);
        let mut out = BezPath::new();
        let (mut at, mut start) = (Point::ZERO, Point::ZERO);
        for el in path.elements() {
            match *el {
                PathEl::MoveTo(p) => {
                    out.move_to(carry(p));
                    (at, start) = (p, p);
                }
                PathEl::LineTo(p) => {
                    carry_seg(&mut out, PathSeg::Line(Line::new(at, p)), &carry, 0);
                    at = p;
                }
                PathEl::QuadTo(a, b) => {
                    carry_seg(&mut out, PathSeg::Quad(QuadBez::new(at, a, b)), &carry, 0);
                    at = b;
                }
                PathEl::CurveTo(a, b, c) => {
                    carry_seg(&mut out, PathSeg::Cubic(CubicBez::new(at, a, b, c)), &carry, 0);
                    at = c;
                }
                PathEl::ClosePath => {
                    if at != start {
                        carry_seg(&mut out, PathSeg::Line(Line::new(at, start)), &carry, 0);
                    }
                    out.close_path();
                    at = start;
                }
            }
        }
        out
    }

    /// Per bone, the factor on the distance across it that gives the font's
    /// own width at the placement's mean scale (1 without a `font_frame`,
    /// for an even placement and for a zero-length bone): for a bone along
    /// u (px), 1 / (√|det A| · |A⁻¹u|), A the placement's linear part.
    fn width_factors(&self) -> Vec<f64> {
        let n = self.rest.len();
        // A = [[c0, c2], [c1, c3]].
        let c = self.font_frame.map(|f| f.as_coeffs());
        let det = c.map_or(0.0, |c| c[0] * c[3] - c[1] * c[2]);
        self.segs
            .iter()
            .map(|&[a, b]| {
                let Some(c) = c.filter(|_| det.abs() > 1e-12 && det.is_finite()) else {
                    return 1.0;
                };
                if a >= n || b >= n {
                    return 1.0;
                }
                let u = self.rest[b] - self.rest[a];
                let len = u.hypot();
                if len <= 1e-9 {
                    return 1.0;
                }
                let u = u / len;
                let inv = Vec2::new(c[3] * u.x - c[2] * u.y, -c[1] * u.x + c[0] * u.y) / det;
                let k = 1.0 / (det.abs().sqrt() * inv.hypot());
                if k.is_finite() && k > 0.0 {
                    k
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// Where `p` (output pixels, on the rest pose) goes with the bones (on
    /// bones that did not move: `p`, up to rounding; [`Bones::carry_outline`]
    /// then leaves the outline as it is).
    fn carry(&self, p: Point, widths: &[f64]) -> Point {
        if !p.is_finite() {
            return p;
        }
        if self.cutoff.is_finite() {
            if let Some(q) = self.carry_within(p, self.cutoff, widths) {
                return q;
            }
        }
        self.carry_within(p, f64::INFINITY, widths).unwrap_or(p)
    }

    /// [`Bones::carry`] by the bones within `cutoff` px of `p`; `None` when
    /// there is none.
    fn carry_within(&self, p: Point, cutoff: f64, widths: &[f64]) -> Option<Point> {
        let s2 = self.reach.max(1.0).powi(2);
        let weight = |d: f64| 1.0 / (d * d + s2).powi(2);
        let (mut sum, mut total) = (Vec2::ZERO, 0.0);
        let mut add = |moved: Point, d: f64| {
            let w = weight(d);
            sum += (moved - p) * w;
            total += w;
        };
        let n = self.rest.len();
        let mut any_bone = false;
        for (s, &[a, b]) in self.segs.iter().enumerate() {
            if a >= n || b >= n {
                continue;
            }
            any_bone = true;
            let (a0, b0, a1, b1) = (self.rest[a], self.rest[b], self.bent[a], self.bent[b]);
            if cutoff.is_finite() {
                // The bone's box farther than the cutoff: the bone is too.
                let gx = (a0.x.min(b0.x) - p.x).max(p.x - a0.x.max(b0.x));
                let gy = (a0.y.min(b0.y) - p.y).max(p.y - a0.y.max(b0.y));
                if gx > cutoff || gy > cutoff {
                    continue;
                }
            }
            let (_, q) = project_on_segment(p, a0, b0);
            let d = p.distance(q);
            if d > cutoff {
                continue;
            }
            let (l0, l1) = ((b0 - a0).hypot(), (b1 - a1).hypot());
            if l0 < 1e-9 || l1 < 1e-9 {
                add(p + ((a1 - a0) + (b1 - b0)) * 0.5, d);
                continue;
            }
            let (u0, u1) = ((b0 - a0) / l0, (b1 - a1) / l1);
            let along = (p - a0).dot(u0) / l0;
            let across = (p - a0).cross(u0) * widths.get(s).copied().unwrap_or(1.0);
            add(a1 + (b1 - a1) * along + Vec2::new(u1.y, -u1.x) * across, d);
        }
        if !any_bone {
            // Dots only: each joint carries the points near it.
            for (a0, a1) in self.rest.iter().zip(self.bent) {
                add(p + (*a1 - *a0), p.distance(*a0));
            }
        }
        if total > 0.0 && total.is_finite() {
            Some(p + sum / total)
        } else if cutoff.is_finite() {
            None
        } else {
            Some(p)
        }
    }
}

/// How far a carried Bézier may stray from the carried points of the font's
/// curve it stands for, px ([`Bones::carry_path`]).
pub(crate) const CARRY_TOLERANCE: f64 = 0.25;

/// At most this many halvings of one font curve when it is carried.
const MAX_HALVINGS: u32 = 8;

/// Appends `seg` (the current point is its start, carried) carried by
/// `carry` as a cubic (or a line, where the carried line stays straight),
/// halving it while the cubic strays from the carried curve.
fn carry_seg(out: &mut BezPath, seg: PathSeg, carry: &impl Fn(Point) -> Point, depth: u32) {
    let c = match seg {
        PathSeg::Line(l) => CubicBez::new(l.p0, l.p0.lerp(l.p1, 1.0 / 3.0), l.p0.lerp(l.p1, 2.0 / 3.0), l.p1),
        PathSeg::Quad(q) => q.raise(),
        PathSeg::Cubic(c) => c,
    };
    let moved = CubicBez::new(carry(c.p0), carry(c.p1), carry(c.p2), carry(c.p3));
    let strays = [0.25, 0.5, 0.75]
        .iter()
        .map(|&t| carry(seg.eval(t)).distance(moved.eval(t)))
        .fold(0.0, f64::max);
    let long = seg.arclen(0.1) > 4.0 * CARRY_TOLERANCE;
    if (strays > CARRY_TOLERANCE || !strays.is_finite()) && long && depth < MAX_HALVINGS {
        let (a, b) = seg.subdivide();
        carry_seg(out, a, carry, depth + 1);
        carry_seg(out, b, carry, depth + 1);
        return;
    }
    let chord = Line::new(moved.p0, moved.p3);
    let straight = matches!(seg, PathSeg::Line(_))
        && [moved.p1, moved.p2].iter().all(|&p| {
            let (_, q) = project_on_segment(p, chord.p0, chord.p1);
            p.distance(q) < 0.01
        });
    if straight {
        out.line_to(moved.p3);
    } else {
        out.curve_to(moved.p1, moved.p2, moved.p3);
    }
}

/// The whole outline `segments` (font units) under `to_pixels`, carried along
/// with the letter's `bones`, filled within `clip` (the image), not kept to
/// any region: [`in_region`] keeps it to the letter's room, and a crossing
/// letter keeps the rest of it where it runs over its neighbours
/// (`stage2.crossings`). Cropped to its ink.
pub(crate) fn whole_outline(
    segments: &[[Point; 2]],
    to_pixels: Affine,
    bones: &Bones<'_>,
    clip: PixRect,
) -> BoxMask {
    let mut bbox = PixRect::default();
    let px = bones.carry_outline(segments.iter().map(|s| s.map(|p| to_pixels * p)));
    for p in px.iter().flatten() {
        if p.x.is_finite() && p.y.is_finite() {
            let x =
                p.x.floor()
                    .clamp(clip.x0 as f64, clip.x1.saturating_sub(1) as f64) as usize;
            let y =
                p.y.floor()
                    .clamp(clip.y0 as f64, clip.y1.saturating_sub(1) as f64) as usize;
            bbox.include(x, y);
        }
    }
    if bbox.is_empty() || clip.is_empty() {
        return BoxMask::default();
    }
    bbox = PixRect {
        x0: bbox.x0,
        y0: bbox.y0,
        x1: (bbox.x1 + 1).min(clip.x1),
        y1: (bbox.y1 + 1).min(clip.y1),
    };
    let origin = Point::new(bbox.x0 as f64, bbox.y0 as f64);
    let local: Vec<[Point; 2]> = px.iter().map(|s| s.map(|p| (p - origin).to_point())).collect();
    let mut m = BoxMask::empty_over(bbox);
    m.ink = fill_nonzero(&local, bbox.width(), bbox.height());
    m.cropped()
}

/// A glyph's outline (font units) placed by `place` (font units → canvas)
/// and carried from its template's joints, placed the same way, to `joints`
/// (the same joints on the canvas, bent) as Stage 2 carries it at `bend` 1:
/// what the app's canvas draws for a live run's outline letters. `px` is the
/// pixels one canvas unit spans (the outline's edges are cut into pieces of
/// [`PIECE`] px of it) and `reach` the stroke's half-width, canvas units.
/// With joints that do not match the template's, the outline is only placed.
pub(crate) fn bent_outline(
    outline: &[[Point; 2]],
    template: &[Point],
    edges: &[[u32; 2]],
    place: Affine,
    joints: &[Point],
    reach: f64,
    px: f64,
) -> Vec<[Point; 2]> {
    let px = if px.is_finite() && px > 0.0 { px } else { 1.0 };
    let to_px = Affine::scale(px) * place;
    let mismatch = template.len() != joints.len();
    let rest: Vec<Point> = template.iter().map(|&p| to_px * p).collect();
    let bent: Vec<Point> = joints.iter().map(|&p| (p.to_vec2() * px).to_point()).collect();
    let segs: Vec<[usize; 2]> = edges.iter().map(|&[a, b]| [a as usize, b as usize]).collect();
    let bones = Bones {
        rest: &rest,
        bent: if mismatch { &rest } else { &bent },
        segs: &segs,
        reach: reach * px,
        cutoff: CANVAS_CUTOFF * (reach * px).max(1.0),
        font_frame: Some(to_px),
    };
    let back = Affine::scale(1.0 / px);
    let carried = bones.carry_outline(outline.iter().map(|s| s.map(|p| to_px * p)));
    // The pieces joined again into runs and simplified, so a canvas drawing
    // them each frame has about the outline's own number of edges.
    let mut out = Vec::with_capacity(outline.len());
    let mut run: Vec<Point> = Vec::new();
    let flush = |run: &mut Vec<Point>, out: &mut Vec<[Point; 2]>| {
        for w in simplify(run, DRAWN_TOLERANCE).windows(2) {
            out.push([back * w[0], back * w[1]]);
        }
        run.clear();
    };
    for [a, b] in carried {
        if run.last() != Some(&a) {
            flush(&mut run, &mut out);
            run.push(a);
        }
        run.push(b);
    }
    flush(&mut run, &mut out);
    out
}

/// Bones this many reaches from a point are left out when [`bent_outline`]
/// carries it (their weight is under 1/100 of a bone at the point's own
/// stroke): a letter's far strokes cost nothing per point.
const CANVAS_CUTOFF: f64 = 3.0;

/// How far [`bent_outline`]'s simplified edges may stray from the carried
/// outline, px.
const DRAWN_TOLERANCE: f64 = 1.0;

/// Half the mean width of a glyph's strokes, pixels: its area over the
/// length of its skeleton, halved (0 for no skeleton).
pub(crate) fn half_width(glyph: &BoxMask, joints: &[Point], segs: &[[usize; 2]]) -> f64 {
    let len: f64 = segs
        .iter()
        .filter_map(|&[a, b]| Some(joints.get(a)?.distance(*joints.get(b)?)))
        .sum();
    if len > 0.0 {
        glyph.area() as f64 / len / 2.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bones that did not move leave the outline as it is; a bone turned
    /// a quarter turn about its start carries a point beside it round with
    /// it, the same distance across, and a point halfway along stays halfway.
    #[test]
    fn points_follow_their_bones_and_keep_their_distance_across() {
        let rest = [Point::new(0.0, 0.0), Point::new(100.0, 0.0)];
        let segs = [[0, 1]];
        let still = Bones {
            rest: &rest,
            bent: &rest,
            segs: &segs,
            reach: 5.0,
            cutoff: f64::INFINITY,
            font_frame: None,
        };
        let edge = [Point::new(37.25, 6.5), Point::new(80.0, -3.0)];
        assert_eq!(still.carry_outline([edge].into_iter()), vec![edge]);
        let turned = [Point::new(0.0, 0.0), Point::new(0.0, 200.0)];
        let bones = Bones {
            rest: &rest,
            bent: &turned,
            segs: &segs,
            reach: 5.0,
            cutoff: f64::INFINITY,
            font_frame: None,
        };
        let q = bones.carry(Point::new(50.0, 6.0), &bones.width_factors());
        assert!(q.distance(Point::new(-6.0, 100.0)) < 1e-9, "{q:?}");
    }

    /// Two strokes 60 px apart, one bent: the points of the other stroke
    /// hardly move (its own bone carries them), and the bent stroke's do.
    #[test]
    fn a_far_bone_hardly_moves_a_point() {
        let rest = [
            Point::new(0.0, 0.0),
            Point::new(0.0, 100.0),
            Point::new(60.0, 0.0),
            Point::new(60.0, 100.0),
        ];
        let mut bent = rest;
        bent[1] = Point::new(30.0, 100.0);
        let segs = [[0, 1], [2, 3]];
        let bones = Bones {
            rest: &rest,
            bent: &bent,
            segs: &segs,
            reach: 5.0,
            cutoff: f64::INFINITY,
            font_frame: None,
        };
        let p = Point::new(65.0, 100.0);
        let w = bones.width_factors();
        assert!(bones.carry(p, &w).distance(p) < 0.2, "{:?}", bones.carry(p, &w));
        let on_bent = bones.carry(Point::new(5.0, 100.0), &bones.width_factors());
        // The bent stroke's own point: 5 px across its moved end, as before.
        let across = on_bent.distance(Point::new(30.0, 100.0));
        assert!((across - 5.0).abs() < 0.2 && on_bent.x > 30.0, "{on_bent:?}");
    }

    /// A placement that stretches x three times more than y: a point 6 px
    /// beside a vertical bone (2 font units) is drawn at the font's 2 units
    /// times the mean scale √3; beside a horizontal bone (6 units across)
    /// at 6√3 px; without the placement it stays where it is.
    #[test]
    fn a_stretched_placement_keeps_the_fonts_width_across_a_bone() {
        let rest = [
            Point::new(0.0, 0.0),
            Point::new(0.0, 100.0),
            Point::new(200.0, 300.0),
            Point::new(400.0, 300.0),
        ];
        let segs = [[0, 1], [2, 3]];
        let bones = |frame| Bones {
            rest: &rest,
            bent: &rest,
            segs: &segs,
            reach: 5.0,
            cutoff: f64::INFINITY,
            font_frame: frame,
        };
        let stretched = bones(Some(Affine::scale_non_uniform(3.0, 1.0)));
        let w = stretched.width_factors();
        assert!(
            (w[0] - 1.0 / 3f64.sqrt()).abs() < 1e-12 && (w[1] - 3f64.sqrt()).abs() < 1e-12,
            "{w:?}"
        );
        let q = stretched.carry(Point::new(6.0, 50.0), &w);
        assert!(
            (q.x - 2.0 * 3f64.sqrt()).abs() < 0.05 && (q.y - 50.0).abs() < 0.05,
            "{q:?}"
        );
        let q = stretched.carry(Point::new(300.0, 306.0), &w);
        assert!((q.y - (300.0 + 6.0 * 3f64.sqrt())).abs() < 0.05, "{q:?}");
        let plain = bones(None);
        let p = Point::new(6.0, 50.0);
        assert!(plain.carry(p, &plain.width_factors()).distance(p) < 1e-9);
        let even = bones(Some(Affine::scale(2.5)));
        assert!(even.width_factors().iter().all(|&k| (k - 1.0).abs() < 1e-12));
        // An even placement with still bones leaves the outline as it is.
        let edge = [Point::new(1.0, 2.0), Point::new(30.0, 40.0)];
        assert_eq!(even.carry_outline([edge].into_iter()), vec![edge]);
    }

    /// The canvas's bent outline of a DejaVu Sans `l`: with its joints
    /// where the pose puts the template, the placed outline itself; with
    /// them moved as a whole, the outline moved the same; with the top half
    /// of the stem pushed sideways, the top of the outline follows it and
    /// the foot stays; with joints that are not the glyph's, only placed.
    #[test]
    fn the_canvas_outline_follows_the_joints() {
        let font = crate::font::SkeletonFont::load("DejaVu Sans", 1.6).expect("a shipped font");
        let g = font.glyph('l').expect("a glyph for l");
        let place = Affine::translate((0.3, 0.2)) * Affine::scale(0.01);
        let placed: Vec<[Point; 2]> = g.outline.iter().map(|s| s.map(|p| place * p)).collect();
        let on_canvas: Vec<Point> = g.joints.iter().map(|&p| place * p).collect();
        let (reach, px) = (0.01, 1024.0);
        // Unmoved, the outline is only placed (and simplified within 1 px:
        // a straight run of the font's flattened curve may merge).
        let still = g.bent_outline(place, &on_canvas, reach, px);
        assert!(still.len() <= placed.len() && still.len() * 2 > placed.len());
        for p in still.iter().flatten() {
            let d = placed
                .iter()
                .map(|s| s[0].distance(*p))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "{p:?} is a vertex of the placed outline");
        }
        let shift = Vec2::new(0.05, -0.02);
        let moved: Vec<Point> = on_canvas.iter().map(|&p| p + shift).collect();
        let out = g.bent_outline(place, &moved, reach, px);
        let (lo, hi) = bounds_of(&out);
        let (plo, phi) = bounds_of(&placed);
        assert!((lo - (plo + shift)).hypot() < 1e-6 && (hi - (phi + shift)).hypot() < 1e-6);
        // The top half of the stem pushed right by 0.05, the foot kept (the
        // outline's top and foot edges compared).
        let (top, foot) = (plo.y, phi.y);
        let mid = (top + foot) / 2.0;
        let leaned: Vec<Point> = on_canvas
            .iter()
            .map(|&p| p + Vec2::new(0.05 * ((mid - p.y) / (mid - top)).clamp(0.0, 1.0), 0.0))
            .collect();
        let out = g.bent_outline(place, &leaned, reach, px);
        let xs_near = |y: f64| -> f64 {
            let xs: Vec<f64> = out
                .iter()
                .flatten()
                .filter(|p| (p.y - y).abs() < 0.004)
                .map(|p| p.x)
                .collect();
            xs.iter().sum::<f64>() / xs.len().max(1) as f64
        };
        let (lo, hi) = bounds_of(&out);
        let (x_top, x_foot) = (xs_near(lo.y), xs_near(hi.y));
        let x_placed = (plo.x + phi.x) / 2.0;
        assert!(
            x_top - x_placed > 0.03,
            "the top leans: {x_top} against {x_placed}"
        );
        assert!(
            (x_foot - x_placed).abs() < 0.01,
            "the foot stays: {x_foot} against {x_placed}"
        );
        assert_eq!(g.bent_outline(place, &moved[1..], reach, px).len(), still.len());
        // Bent, the 2 px pieces are joined again and simplified: far fewer edges.
        let pieces: f64 = placed
            .iter()
            .map(|s| (s[0].distance(s[1]) * px / PIECE).ceil())
            .sum();
        assert!(
            ((out.len() * 10) as f64) < pieces,
            "{} edges for {pieces} pieces",
            out.len()
        );
    }

    fn bounds_of(segs: &[[Point; 2]]) -> (Vec2, Vec2) {
        let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        for p in segs.iter().flatten() {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        (lo, hi)
    }
}

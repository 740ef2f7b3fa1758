//! Voronoi-assisted separation: the protection band C.
//!
//! Sites are sampled along every fitted skeleton; spade's Delaunay triangulation
//! gives the Voronoi diagram as its dual, and only Voronoi edges dual to
//! Delaunay edges between sites of *different* letters are kept: they are the
//! separators between letters. Infinite edges (dual to convex-hull edges) and the
//! all-collinear case (no triangles at all) become rays/lines clipped to the
//! image. The separators are rasterised as capsules of half the band width.

use kurbo::{Point, Vec2};
use spade::handles::VoronoiVertex;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use super::raster::{capsule_spans, PixRect};
use super::regions::Segment;

/// A Voronoi site: a point on letter `letter`'s fitted skeleton.
#[derive(Clone, Copy, Debug)]
struct Site {
    pos: Point2<f64>,
    letter: u32,
}

impl HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// Points every ≤ `spacing` px along each segment (both ends included).
fn sample_sites(segments: &[Segment], spacing: f64) -> Vec<Site> {
    let mut sites = Vec::new();
    for s in segments {
        let len = s.a.distance(s.b);
        let n = if spacing > 0.0 && len.is_finite() {
            ((len / spacing).ceil() as usize).clamp(1, 100_000)
        } else {
            1
        };
        for i in 0..=n {
            let p = s.a + (s.b - s.a) * (i as f64 / n as f64);
            let pos = Point2::new(p.x, p.y);
            if spade::validate_vertex(&pos).is_ok() {
                sites.push(Site {
                    pos,
                    letter: s.letter,
                });
            }
        }
    }
    sites
}

/// Separator segments between different letters' sites, clipped to the
/// rectangle [0, width] × [0, height] grown by `margin`.
pub(crate) fn separators(
    segments: &[Segment],
    spacing: f64,
    width: f64,
    height: f64,
    margin: f64,
) -> Vec<(Point, Point)> {
    let sites = sample_sites(segments, spacing);
    let letters = sites
        .iter()
        .map(|s| s.letter)
        .collect::<std::collections::BTreeSet<_>>();
    if letters.len() < 2 {
        return Vec::new();
    }
    // bulk_load deduplicates coincident sites; it only fails on invalid
    // coordinates, which sample_sites already filtered out.
    let Ok(dt) = DelaunayTriangulation::<Site>::bulk_load(sites) else {
        return Vec::new();
    };
    // Long enough to leave the clip box from anywhere inside it.
    let far = 4.0 * (width + height + margin + 1.0);
    let lo = Point::new(-margin, -margin);
    let hi = Point::new(width + margin, height + margin);
    let mut out = Vec::new();
    for edge in dt.undirected_edges() {
        let [v0, v1] = edge.vertices();
        if v0.data().letter == v1.data().letter {
            continue;
        }
        let (p0, p1) = (to_pt(v0.position()), to_pt(v1.position()));
        let directed = edge.as_directed();
        let voronoi = directed.as_voronoi_edge();
        // The dual edge lies on the perpendicular bisector of p0–p1.
        let along = {
            let d = p1 - p0;
            d.turn_90() * (1.0 / d.length().max(1e-12))
        };
        let mid = p0.midpoint(p1);
        let ends = match (voronoi.from(), voronoi.to()) {
            (VoronoiVertex::Inner(f0), VoronoiVertex::Inner(f1)) => {
                Some((to_pt(f0.circumcenter()), to_pt(f1.circumcenter())))
            }
            (VoronoiVertex::Inner(f), VoronoiVertex::Outer(_))
            | (VoronoiVertex::Outer(_), VoronoiVertex::Inner(f)) => {
                let c = to_pt(f.circumcenter());
                // The ray leaves the triangulation on the hull side with no
                // triangle: the side of p0–p1 away from the inner face's
                // third vertex.
                let third = f
                    .vertices()
                    .iter()
                    .map(|v| to_pt(v.position()).to_vec2())
                    .sum::<Vec2>()
                    * (1.0 / 3.0);
                let dir = if (third.to_point() - mid).dot(along) > 0.0 {
                    along * -1.0
                } else {
                    along
                };
                Some((c, c + dir * far))
            }
            // All sites collinear: the whole bisector separates.
            (VoronoiVertex::Outer(_), VoronoiVertex::Outer(_)) => {
                Some((mid - along * far, mid + along * far))
            }
        };
        if let Some((a, b)) = ends {
            if let Some(clipped) = clip_segment(a, b, lo, hi) {
                out.push(clipped);
            }
        }
    }
    out
}

fn to_pt(p: Point2<f64>) -> Point {
    Point::new(p.x, p.y)
}

/// Liang–Barsky clipping of segment a–b to the box [lo, hi].
fn clip_segment(a: Point, b: Point, lo: Point, hi: Point) -> Option<(Point, Point)> {
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ] {
        if p.abs() < 1e-15 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then(|| (a + d * t0, a + d * t1))
}

/// The protection band over the image: pixels within `band_width / 2` of a
/// separator.
pub(crate) fn protection_band(
    segments: &[Segment],
    spacing: f64,
    band_width: f64,
    width: usize,
    height: usize,
) -> Vec<bool> {
    let mut band = vec![false; width * height];
    let half = 0.5 * band_width;
    if half <= 0.0 {
        return band;
    }
    let clip = PixRect::full(width, height);
    for (a, b) in separators(segments, spacing, width as f64, height as f64, half + 1.0) {
        capsule_spans(a, b, half, clip, |y, xs, xe| {
            band[y * width + xs..y * width + xe].fill(true)
        });
    }
    band
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertical(x: f64, letter: u32) -> Segment {
        Segment {
            a: Point::new(x, 10.0),
            b: Point::new(x, 90.0),
            letter,
        }
    }

    #[test]
    fn band_runs_between_two_strokes() {
        let segs = [vertical(30.0, 0), vertical(70.0, 1)];
        let band = protection_band(&segs, 2.0, 4.0, 100, 100);
        // Midline x = 50 is in the band along the whole height (the Voronoi
        // edges of two parallel strokes extend to infinity on both ends).
        for y in 0..100 {
            assert!(band[y * 100 + 49] || band[y * 100 + 50], "row {y}");
            assert!(!band[y * 100 + 40] && !band[y * 100 + 60], "row {y}");
        }
    }

    #[test]
    fn one_letter_or_none_gives_no_band() {
        let segs = [vertical(30.0, 0), vertical(70.0, 0)];
        assert!(protection_band(&segs, 2.0, 4.0, 100, 100).iter().all(|&b| !b));
        assert!(protection_band(&[], 2.0, 4.0, 10, 10).iter().all(|&b| !b));
        assert!(protection_band(&[], 2.0, 4.0, 0, 0).is_empty());
    }

    #[test]
    fn collinear_sites_still_separate() {
        // Two horizontal strokes on the same line: all sites collinear.
        let segs = [
            Segment {
                a: Point::new(10.0, 50.0),
                b: Point::new(40.0, 50.0),
                letter: 0,
            },
            Segment {
                a: Point::new(60.0, 50.0),
                b: Point::new(90.0, 50.0),
                letter: 1,
            },
        ];
        let band = protection_band(&segs, 3.0, 4.0, 100, 100);
        for y in 0..100 {
            assert!(band[y * 100 + 49] || band[y * 100 + 50], "row {y}");
        }
        assert!(!band[50 * 100 + 30]);
    }

    #[test]
    fn clipping() {
        let c = clip_segment(
            Point::new(-10.0, 5.0),
            Point::new(20.0, 5.0),
            Point::ZERO,
            Point::new(10.0, 10.0),
        );
        let (a, b) = c.expect("crosses the box");
        assert!(
            (a.x - 0.0).abs() < 1e-9 && (b.x - 10.0).abs() < 1e-9,
            "{a:?} {b:?}"
        );
        assert!(clip_segment(
            Point::new(-10.0, -5.0),
            Point::new(20.0, -5.0),
            Point::ZERO,
            Point::new(10.0, 10.0)
        )
        .is_none());
    }
}

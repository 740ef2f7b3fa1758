//! Convex hull Π_k of a letter's support (Andrew's monotone chain) and the
//! point-in-hull / projection queries the fitting needs.
//!
//! Hull vertices are ordered so that the shoelace area Σ (xᵢ yᵢ₊₁ − xᵢ₊₁ yᵢ) / 2
//! is positive in image coordinates (clockwise as seen on screen with y down,
//! counter-clockwise in y-up maths); collinear points are dropped.

use kurbo::Point;

use super::geom::project_on_segment;

/// Convex hull of `points` (non-finite points are ignored). Degenerate inputs
/// give degenerate hulls: none → empty, one distinct point → `[p]`, all
/// collinear → the two extreme points.
pub(crate) fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut pts: Vec<Point> = points.iter().copied().filter(|p| p.is_finite()).collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<Point> = Vec::with_capacity(pts.len() + 1);
    // Lower chain left→right, then upper chain right→left; `<= 0` drops
    // collinear points and reflex turns.
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2 {
                let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
                if (b - a).cross(p - b) <= 0.0 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push(p);
        }
        // The chain's last point is the next chain's first.
        hull.pop();
    }
    if hull.len() < 3 {
        // All collinear: the two chains met only at the extremes.
        return vec![pts[0], pts[pts.len() - 1]];
    }
    hull
}

/// Hull of the union of pixel squares given per row as (y, x_min, x_max):
/// only each row's extreme pixels can be hull vertices, so this costs O(rows).
pub(crate) fn pixel_hull(rows: impl IntoIterator<Item = (usize, usize, usize)>) -> Vec<Point> {
    let mut corners = Vec::new();
    for (y, x_min, x_max) in rows {
        let (y0, y1) = (y as f64, y as f64 + 1.0);
        let (x0, x1) = (x_min as f64, x_max as f64 + 1.0);
        corners.extend([
            Point::new(x0, y0),
            Point::new(x0, y1),
            Point::new(x1, y0),
            Point::new(x1, y1),
        ]);
    }
    convex_hull(&corners)
}

/// True when `p` lies inside or on the hull (degenerate hulls: on the point
/// or segment, within `1e-9`).
pub(crate) fn contains(hull: &[Point], p: Point) -> bool {
    match hull.len() {
        0 => false,
        1 | 2 => project_into(hull, p).distance(p) <= 1e-9,
        n => (0..n).all(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            (b - a).cross(p - a) >= -1e-9
        }),
    }
}

/// `p` itself when it is inside the hull, else the nearest point of the hull's
/// boundary. An empty hull leaves `p` unchanged.
pub(crate) fn project_into(hull: &[Point], p: Point) -> Point {
    match hull.len() {
        0 => p,
        1 => hull[0],
        2 => project_on_segment(p, hull[0], hull[1]).1,
        n => {
            if contains(hull, p) {
                return p;
            }
            let mut best = hull[0];
            let mut best_d = f64::INFINITY;
            for i in 0..n {
                let q = project_on_segment(p, hull[i], hull[(i + 1) % n]).1;
                let d = q.distance(p);
                if d < best_d {
                    best_d = d;
                    best = q;
                }
            }
            best
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage2::geom::{shoelace_area as area, tests::assert_approx};

    #[test]
    fn square_with_interior_points() {
        let mut pts = vec![
            Point::new(0.0, 0.0),
            Point::new(4.0, 0.0),
            Point::new(4.0, 4.0),
            Point::new(0.0, 4.0),
            Point::new(2.0, 0.0), // on an edge: dropped as collinear
        ];
        for i in 1..4 {
            for j in 1..4 {
                pts.push(Point::new(i as f64, j as f64));
            }
        }
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4, "{h:?}");
        assert_approx(area(&h), 16.0, 1e-12);
        assert!(contains(&h, Point::new(2.0, 2.0)));
        assert!(contains(&h, Point::new(4.0, 2.0)));
        assert!(!contains(&h, Point::new(4.1, 2.0)));
        let q = project_into(&h, Point::new(6.0, 1.0));
        assert_approx(q.x, 4.0, 1e-12);
        assert_approx(q.y, 1.0, 1e-12);
    }

    #[test]
    fn collinear_points_give_the_extremes() {
        let pts: Vec<Point> = (0..5).map(|i| Point::new(i as f64, 2.0 * i as f64)).collect();
        let h = convex_hull(&pts);
        assert_eq!(h, vec![Point::new(0.0, 0.0), Point::new(4.0, 8.0)]);
        assert!(contains(&h, Point::new(2.0, 4.0)));
        assert!(!contains(&h, Point::new(2.0, 5.0)));
    }

    #[test]
    fn single_and_empty_and_nan() {
        let p = Point::new(3.0, 1.0);
        assert_eq!(convex_hull(&[p, p, p]), vec![p]);
        assert!(convex_hull(&[]).is_empty());
        assert_eq!(convex_hull(&[Point::new(f64::NAN, 0.0), p]), vec![p]);
        assert_eq!(project_into(&[p], Point::new(9.0, 9.0)), p);
        assert_eq!(project_into(&[], Point::new(9.0, 9.0)), Point::new(9.0, 9.0));
    }

    #[test]
    fn pixel_hull_covers_pixel_squares() {
        // A single pixel is a unit square; a 3×2 block is a 3×2 rectangle.
        assert_approx(area(&pixel_hull([(5, 7, 7)])), 1.0, 1e-12);
        let h = pixel_hull([(0, 0, 2), (1, 0, 2)]);
        assert_approx(area(&h), 6.0, 1e-12);
    }
}

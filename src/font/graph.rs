//! Polylines to joint graphs: merge coincident points, split strokes where they
//! cross or where one stroke ends on another, then subdivide long edges.
//!
//! Shared joints matter for Stage 1: a skeleton whose touching strokes are
//! separate pieces tears apart under deformation, a connected graph bends.

use kurbo::{Point, Vec2};

/// Points closer than this (font units) are one joint; a stroke end this close
/// to another stroke joins it.
pub const MERGE_EPS: f64 = 0.75;

/// A glyph skeleton: joints and undirected edges between them.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct JointGraph {
    pub(crate) joints: Vec<Point>,
    pub(crate) edges: Vec<[u32; 2]>,
}

impl JointGraph {
    /// Connected components, as a component index per joint.
    #[cfg(test)]
    pub(crate) fn components(&self) -> (usize, Vec<usize>) {
        components(self.joints.len(), &self.edges)
    }
}

/// Connected components of a graph with `n` nodes: (count, label per node).
pub fn components(n: usize, edges: &[[u32; 2]]) -> (usize, Vec<usize>) {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for e in edges {
        let (a, b) = (e[0] as usize, e[1] as usize);
        if a < n && b < n {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra] = rb;
            }
        }
    }
    let mut label = vec![usize::MAX; n];
    let mut count = 0;
    let mut out = vec![0; n];
    for (i, o) in out.iter_mut().enumerate() {
        let r = find(&mut parent, i);
        if label[r] == usize::MAX {
            label[r] = count;
            count += 1;
        }
        *o = label[r];
    }
    (count, out)
}

/// Builds the joint graph of a glyph from its strokes (font units).
pub(crate) fn build_joint_graph(strokes: &[Vec<Point>], spacing: f64) -> JointGraph {
    let mut g = JointGraph::default();
    for stroke in strokes {
        let mut prev: Option<u32> = None;
        for &p in stroke {
            if !p.is_finite() {
                continue;
            }
            let id = add_joint(&mut g.joints, p);
            if let Some(q) = prev {
                add_edge(&mut g.edges, q, id);
            }
            prev = Some(id);
        }
        // A one-point stroke is a dot: keep it as a joint with a zero-length edge.
        if stroke.len() == 1 {
            if let Some(q) = prev {
                g.edges.push([q, q]);
            }
        }
    }
    // A crossing can put a new joint on a third stroke ('*'), so repeat until stable.
    loop {
        let before = (g.joints.len(), g.edges.len());
        split_at_touches(&mut g);
        split_at_crossings(&mut g);
        if (g.joints.len(), g.edges.len()) == before {
            break;
        }
    }
    subdivide(&mut g, spacing);
    g
}

fn add_joint(joints: &mut Vec<Point>, p: Point) -> u32 {
    if let Some(i) = joints.iter().position(|q| q.distance(p) < MERGE_EPS) {
        return i as u32;
    }
    joints.push(p);
    (joints.len() - 1) as u32
}

fn add_edge(edges: &mut Vec<[u32; 2]>, a: u32, b: u32) {
    if a == b {
        return;
    }
    let e = [a.min(b), a.max(b)];
    if !edges.contains(&e) {
        edges.push(e);
    }
}

/// Closest-point parameter of `p` on segment a-b, clamped to [0, 1].
fn project(p: Point, a: Point, b: Point) -> f64 {
    let ab: Vec2 = b - a;
    let len2 = ab.hypot2();
    if len2 == 0.0 {
        return 0.0;
    }
    ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
}

/// A joint lying on the interior of an edge it does not belong to splits that edge.
fn split_at_touches(g: &mut JointGraph) {
    let mut changed = true;
    while changed {
        changed = false;
        'outer: for ei in 0..g.edges.len() {
            let [a, b] = g.edges[ei];
            if a == b {
                continue;
            }
            let (pa, pb) = (g.joints[a as usize], g.joints[b as usize]);
            for j in 0..g.joints.len() as u32 {
                if j == a || j == b {
                    continue;
                }
                let p = g.joints[j as usize];
                let t = project(p, pa, pb);
                if t <= 0.0 || t >= 1.0 {
                    continue;
                }
                if pa.lerp(pb, t).distance(p) < MERGE_EPS {
                    g.edges.swap_remove(ei);
                    add_edge(&mut g.edges, a, j);
                    add_edge(&mut g.edges, j, b);
                    changed = true;
                    break 'outer;
                }
            }
        }
    }
}

/// Proper crossing of segments p1-p2 and p3-p4: the point, if interior to both.
fn crossing(p1: Point, p2: Point, p3: Point, p4: Point) -> Option<Point> {
    let d1 = p2 - p1;
    let d2 = p4 - p3;
    let den = d1.cross(d2);
    if den.abs() < 1e-12 {
        return None;
    }
    let t = (p3 - p1).cross(d2) / den;
    let u = (p3 - p1).cross(d1) / den;
    let eps = 1e-9;
    (t > eps && t < 1.0 - eps && u > eps && u < 1.0 - eps).then(|| p1 + d1 * t)
}

/// Strokes that cross share a joint at the crossing.
fn split_at_crossings(g: &mut JointGraph) {
    let mut changed = true;
    while changed {
        changed = false;
        'outer: for i in 0..g.edges.len() {
            for j in (i + 1)..g.edges.len() {
                let [a, b] = g.edges[i];
                let [c, d] = g.edges[j];
                if a == c || a == d || b == c || b == d || a == b || c == d {
                    continue;
                }
                let p = |k: u32| g.joints[k as usize];
                if let Some(x) = crossing(p(a), p(b), p(c), p(d)) {
                    let m = add_joint(&mut g.joints, x);
                    // Remove the higher index first so the lower stays valid.
                    g.edges.swap_remove(j);
                    g.edges.swap_remove(i);
                    for (u, v) in [(a, m), (m, b), (c, m), (m, d)] {
                        add_edge(&mut g.edges, u, v);
                    }
                    changed = true;
                    break 'outer;
                }
            }
        }
    }
}

/// Edges longer than `spacing` get evenly spaced intermediate joints.
fn subdivide(g: &mut JointGraph, spacing: f64) {
    let old = std::mem::take(&mut g.edges);
    for [a, b] in old {
        let (pa, pb) = (g.joints[a as usize], g.joints[b as usize]);
        let len = pa.distance(pb);
        let pieces = (len / spacing).ceil().max(1.0) as usize;
        if a == b || pieces == 1 {
            g.edges.push([a, b]);
            continue;
        }
        let mut prev = a;
        for k in 1..pieces {
            g.joints.push(pa.lerp(pb, k as f64 / pieces as f64));
            let id = (g.joints.len() - 1) as u32;
            g.edges.push([prev, id]);
            prev = id;
        }
        g.edges.push([prev, b]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_strokes_share_a_joint() {
        let x = vec![
            vec![Point::new(0.0, 0.0), Point::new(10.0, 10.0)],
            vec![Point::new(0.0, 10.0), Point::new(10.0, 0.0)],
        ];
        let g = build_joint_graph(&x, 100.0);
        assert_eq!(g.components().0, 1);
        assert!(g.joints.iter().any(|p| p.distance(Point::new(5.0, 5.0)) < 1e-9));
        assert_eq!(g.edges.len(), 4);
    }

    #[test]
    fn stroke_ending_on_another_joins_it() {
        let t = vec![
            vec![Point::new(0.0, 0.0), Point::new(10.0, 0.0)],
            vec![Point::new(5.0, 0.3), Point::new(5.0, 10.0)],
        ];
        let g = build_joint_graph(&t, 100.0);
        assert_eq!(g.components().0, 1);
    }

    #[test]
    fn long_edges_are_subdivided() {
        let s = vec![vec![Point::new(0.0, 0.0), Point::new(10.0, 0.0)]];
        let g = build_joint_graph(&s, 1.6);
        assert_eq!(g.edges.len(), 7);
        for [a, b] in &g.edges {
            assert!(g.joints[*a as usize].distance(g.joints[*b as usize]) <= 1.6 + 1e-9);
        }
    }
}

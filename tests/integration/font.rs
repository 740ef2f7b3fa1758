//! The skeleton font: coverage, connectivity per stroke group, joint spacing.

use kurbo::Point;
use telligram::{graph_components, SkeletonFont, MERGE_EPS};

const SPACING: f64 = 1.6;

fn raw_strokes() -> std::collections::BTreeMap<char, Vec<Vec<Point>>> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fonts/hershey_simplex.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut out = std::collections::BTreeMap::new();
    for (k, g) in v["glyphs"].as_object().unwrap() {
        let ch = k.chars().next().unwrap();
        let strokes = g["strokes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                s.as_array()
                    .unwrap()
                    .iter()
                    .map(|p| Point::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                    .collect()
            })
            .collect();
        out.insert(ch, strokes);
    }
    out
}

fn seg_dist(p: Point, a: Point, b: Point) -> f64 {
    let ab = b - a;
    let t = if ab.hypot2() == 0.0 {
        0.0
    } else {
        ((p - a).dot(ab) / ab.hypot2()).clamp(0.0, 1.0)
    };
    p.distance(a + ab * t)
}

fn segments_touch(a: Point, b: Point, c: Point, d: Point) -> bool {
    let cross = |o: Point, p: Point, q: Point| (p - o).cross(q - o);
    let (d1, d2, d3, d4) = (cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d));
    let proper = d1 * d2 < 0.0 && d3 * d4 < 0.0;
    proper
        || seg_dist(a, c, d) < MERGE_EPS
        || seg_dist(b, c, d) < MERGE_EPS
        || seg_dist(c, a, b) < MERGE_EPS
        || seg_dist(d, a, b) < MERGE_EPS
}

/// Strokes that touch or cross form one group; the count of groups.
fn stroke_groups(strokes: &[Vec<Point>]) -> usize {
    let n = strokes.len();
    let mut edges = Vec::new();
    for i in 0..n {
        for j in (i + 1)..n {
            let touch = strokes[i].windows(2).any(|s| {
                strokes[j]
                    .windows(2)
                    .any(|t| segments_touch(s[0], s[1], t[0], t[1]))
            }) || strokes[i]
                .iter()
                .any(|p| strokes[j].iter().any(|q| p.distance(*q) < MERGE_EPS));
            if touch {
                edges.push([i as u32, j as u32]);
            }
        }
    }
    graph_components(n, &edges).0
}

#[test]
fn alphanumerics_are_present() {
    let font = SkeletonFont::embedded(SPACING).unwrap();
    for ch in ('a'..='z').chain('A'..='Z').chain('0'..='9') {
        let g = font.glyph(ch).unwrap_or_else(|| panic!("missing {ch}"));
        assert!(!g.is_blank(), "{ch} draws nothing");
        assert!(g.advance > 0.0);
    }
    for ch in ".,!?-'".chars() {
        assert!(font.glyph(ch).is_some(), "missing punctuation {ch}");
    }
}

#[test]
fn each_stroke_group_is_one_connected_graph_with_close_joints() {
    let font = SkeletonFont::embedded(SPACING).unwrap();
    for (ch, strokes) in raw_strokes() {
        let g = font.glyph(ch).unwrap();
        let (count, _) = graph_components(g.joints.len(), &g.edges);
        let groups = stroke_groups(&strokes);
        assert_eq!(
            count, groups,
            "{ch:?}: {count} graph components for {groups} stroke groups"
        );
        for [a, b] in &g.edges {
            let d = g.joints[*a as usize].distance(g.joints[*b as usize]);
            assert!(d <= SPACING + 1e-9, "{ch:?}: joints {a}-{b} are {d} apart");
        }
        // Every joint is used by an edge: no stray points.
        for i in 0..g.joints.len() as u32 {
            assert!(
                g.edges.iter().any(|e| e.contains(&i)),
                "{ch:?}: joint {i} has no edge"
            );
        }
    }
}

#[test]
fn crossing_strokes_share_joints() {
    // 'X' is drawn as two crossing strokes, 't' as a stem crossed by a bar.
    let font = SkeletonFont::embedded(SPACING).unwrap();
    for ch in ['X', 't', 'f', '+'] {
        let g = font.glyph(ch).unwrap();
        assert_eq!(
            graph_components(g.joints.len(), &g.edges).0,
            1,
            "{ch} should be one connected graph"
        );
    }
}

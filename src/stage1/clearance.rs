//! The clearance term: letters keep their skeletons apart.
//!
//! The overlap term counts ink that two letters' masks share, which is small
//! when a thin stroke crosses another letter (an `l` laid across an `e`, the
//! foot of a `c` run into an `a`), yet such a crossing is what spoils the
//! reading. This term looks at the skeletons instead: every joint of a letter
//! closer than `c` pixels to another letter's centre line pays
//!
//! ```text
//! φ(d) = (c − d)₊² / c
//! ```
//!
//! and the force goes both ways, onto the joint and onto the two ends of the
//! other letter's nearest segment, so the pair is pushed apart and the word is
//! not pushed as a whole. `c` is `stage1.clearance` stroke radii; two centre
//! lines `2` radii apart have their strokes just touching in Stage 1.

/// One particle's clearance energy and its gradient, added to `grads`
/// (per letter, per joint, d E / d p in pixels, scaled by `weight`).
///
/// `geo[k]` are letter `k`'s joints in pixels and `edges[k]` its joint
/// graph's edges; a joint in no edge counts as a point of its letter's line.
/// Returns Σ φ over every joint and every other letter (unweighted).
pub(crate) fn add_clearance(
    geo: &[Vec<[f32; 2]>],
    edges: &[&[[u32; 2]]],
    clearance_px: f32,
    weight: f32,
    grads: &mut [Vec<[f32; 2]>],
) -> f64 {
    let c = clearance_px;
    if !c.is_finite() || c <= 0.0 || geo.len() < 2 {
        return 0.0;
    }
    let segments: Vec<Vec<[usize; 2]>> = geo
        .iter()
        .zip(edges)
        .map(|(joints, e)| letter_segments(joints.len(), e))
        .collect();
    let boxes: Vec<Option<[f32; 4]>> = geo.iter().map(|j| bounds(j)).collect();
    let mut energy = 0.0f64;
    for (k, joints) in geo.iter().enumerate() {
        let Some(bk) = boxes[k] else { continue };
        for (j, other) in geo.iter().enumerate() {
            if j == k || segments[j].is_empty() {
                continue;
            }
            let Some(bj) = boxes[j] else { continue };
            if bk[0] > bj[2] + c || bj[0] > bk[2] + c || bk[1] > bj[3] + c || bj[1] > bk[3] + c {
                continue;
            }
            for (qi, q) in joints.iter().enumerate() {
                let Some((d, t, seg, near)) = nearest(q, other, &segments[j]) else {
                    continue;
                };
                if d >= c {
                    continue;
                }
                let e = (c - d) * (c - d) / c;
                energy += f64::from(e);
                if d <= 1e-6 {
                    continue; // on the line: no direction to push in
                }
                // dφ/dq = −2 (c − d)/c · (q − near)/d.
                let s = weight * -2.0 * (c - d) / c / d;
                let g = [s * (q[0] - near[0]), s * (q[1] - near[1])];
                if let Some(v) = grads.get_mut(k).and_then(|l| l.get_mut(qi)) {
                    v[0] += g[0];
                    v[1] += g[1];
                }
                // The segment's ends take the opposite force, split by where
                // the nearest point lies along it.
                for (end, share) in [(seg[0], 1.0 - t), (seg[1], t)] {
                    if let Some(v) = grads.get_mut(j).and_then(|l| l.get_mut(end)) {
                        v[0] -= share * g[0];
                        v[1] -= share * g[1];
                    }
                }
            }
        }
    }
    energy
}

/// A letter's centre line as joint pairs: its edges, plus a point segment for
/// each joint no edge touches (a dot).
fn letter_segments(n: usize, edges: &[[u32; 2]]) -> Vec<[usize; 2]> {
    let mut used = vec![false; n];
    let mut out = Vec::with_capacity(edges.len());
    for e in edges {
        let (a, b) = (e[0] as usize, e[1] as usize);
        if a < n && b < n {
            used[a] = true;
            used[b] = true;
            out.push([a, b]);
        }
    }
    out.extend(used.iter().enumerate().filter(|(_, u)| !**u).map(|(i, _)| [i, i]));
    out
}

fn bounds(joints: &[[f32; 2]]) -> Option<[f32; 4]> {
    let first = joints.first()?;
    Some(
        joints
            .iter()
            .fold([first[0], first[1], first[0], first[1]], |b, q| {
                [b[0].min(q[0]), b[1].min(q[1]), b[2].max(q[0]), b[3].max(q[1])]
            }),
    )
}

/// The nearest point to `q` on a letter's segments: (distance, parameter
/// along the segment, the segment, the point).
fn nearest(
    q: &[f32; 2],
    joints: &[[f32; 2]],
    segments: &[[usize; 2]],
) -> Option<(f32, f32, [usize; 2], [f32; 2])> {
    let mut best: Option<(f32, f32, [usize; 2], [f32; 2])> = None;
    for &seg in segments {
        let (a, b) = (joints[seg[0]], joints[seg[1]]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if len2 > 1e-12 {
            (((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let p = [a[0] + t * ab[0], a[1] + t * ab[1]];
        let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
        if best.is_none_or(|b| d2 < b.0) {
            best = Some((d2, t, seg, p));
        }
    }
    best.map(|(d2, t, s, p)| (d2.sqrt(), t, s, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar(x: f32, y0: f32, y1: f32, n: usize) -> (Vec<[f32; 2]>, Vec<[u32; 2]>) {
        let joints: Vec<[f32; 2]> = (0..n)
            .map(|i| [x, y0 + (y1 - y0) * i as f32 / (n - 1) as f32])
            .collect();
        let edges = (0..n as u32 - 1).map(|i| [i, i + 1]).collect();
        (joints, edges)
    }

    #[test]
    fn letters_far_apart_pay_nothing() {
        let (a, ea) = bar(0.0, 0.0, 10.0, 5);
        let (b, eb) = bar(20.0, 0.0, 10.0, 5);
        let mut g = vec![vec![[0.0; 2]; 5]; 2];
        let e = add_clearance(&[a, b], &[&ea, &eb], 6.0, 1.0, &mut g);
        assert_eq!(e, 0.0);
        assert!(g.iter().flatten().all(|v| *v == [0.0, 0.0]));
    }

    #[test]
    fn close_letters_are_pushed_apart_and_the_pair_not_as_a_whole() {
        let (a, ea) = bar(0.0, 0.0, 10.0, 5);
        let (b, eb) = bar(3.0, 0.0, 10.0, 5);
        let mut g = vec![vec![[0.0; 2]; 5]; 2];
        let e = add_clearance(&[a, b], &[&ea, &eb], 6.0, 1.0, &mut g);
        // Each of the ten joints is 3 px from the other bar: (6 − 3)² / 6 each.
        assert!((e - 10.0 * 1.5).abs() < 1e-4, "{e}");
        // Descent (−g) moves the left bar left and the right bar right.
        assert!(g[0].iter().all(|v| v[0] > 0.0 && v[1].abs() < 1e-5));
        assert!(g[1].iter().all(|v| v[0] < 0.0 && v[1].abs() < 1e-5));
        let net: f32 = g.iter().flatten().map(|v| v[0]).sum();
        assert!(net.abs() < 1e-4, "net force {net}");
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let (a, ea) = bar(0.0, 0.0, 10.0, 4);
        let (mut b, eb) = bar(2.5, 1.0, 7.0, 3);
        b[1][0] = 1.7;
        let energy = |a: &[[f32; 2]], b: &[[f32; 2]]| {
            let mut g = vec![vec![[0.0; 2]; 4], vec![[0.0; 2]; 3]];
            add_clearance(&[a.to_vec(), b.to_vec()], &[&ea, &eb], 5.0, 1.0, &mut g)
        };
        let mut g = vec![vec![[0.0; 2]; 4], vec![[0.0; 2]; 3]];
        add_clearance(&[a.clone(), b.clone()], &[&ea, &eb], 5.0, 1.0, &mut g);
        let h = 1e-3f32;
        for i in 0..b.len() {
            for ax in 0..2 {
                let (mut bp, mut bm) = (b.clone(), b.clone());
                bp[i][ax] += h;
                bm[i][ax] -= h;
                let fd = (energy(&a, &bp) - energy(&a, &bm)) / (2.0 * f64::from(h));
                assert!(
                    (fd - f64::from(g[1][i][ax])).abs() < 2e-2,
                    "joint {i} axis {ax}: {fd} vs {}",
                    g[1][i][ax]
                );
            }
        }
    }

    #[test]
    fn a_dot_counts_as_part_of_its_letter() {
        let (a, ea) = bar(0.0, 0.0, 10.0, 5);
        let dot = vec![[2.0, 5.0]];
        let mut g = vec![vec![[0.0; 2]; 5], vec![[0.0; 2]; 1]];
        let e = add_clearance(&[a, dot], &[&ea, &[]], 6.0, 1.0, &mut g);
        assert!(e > 0.0);
        assert!(
            g[1][0][0] < 0.0,
            "the dot is pushed right (descent −g): {:?}",
            g[1][0]
        );
    }
}

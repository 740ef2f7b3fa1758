//! The interior term: a letter's ink kept out of the other letters' hulls.
//!
//! Letters that touch side by side leave each other's insides alone; a letter
//! laid over another (the `e` of `camel` on the legs of its `m`, a stroke in
//! the mouth of a `c`) puts its ink inside the other's convex hull, where the
//! overlap term sees only the few pixels the strokes share. Each letter pays
//! for its mask inside the hulls of the others:
//!
//! ```text
//! L_in = mean_px Σ_k a_k · max_{j ≠ k} H_j
//! ```
//!
//! with `H_j` letter `j`'s hull (the convex hull of its joints, rasterised at
//! pixel centres, held fixed in the gradient), so d L_in / d a_k is
//! max_{j ≠ k} H_j / n_px. A letter of one stroke (`l`, `I`) has little or no
//! inside.
//! Both renderers use the same hulls ([`others_hulls`]).

use super::objective::Masks;

/// Per letter, the hulls of every other letter (`K × res²`, letter-major,
/// 1 inside one of them), from the letters' joints in pixels. Each hull is
/// drawn once and counted per pixel: a pixel lies in another letter's hull
/// when more hulls than the letter's own cover it.
pub(crate) fn others_hulls(geo: &[Vec<[f32; 2]>], res: usize) -> Vec<f32> {
    let n = res * res;
    let hulls: Vec<Vec<bool>> = geo.iter().map(|j| hull_mask(&convex_hull(j), res)).collect();
    let mut count = vec![0u16; n];
    for h in &hulls {
        for (c, &inside) in count.iter_mut().zip(h) {
            *c += u16::from(inside);
        }
    }
    let mut out = vec![0.0f32; geo.len() * n];
    for (o, h) in out.chunks_exact_mut(n.max(1)).zip(&hulls) {
        for ((v, &c), &own) in o.iter_mut().zip(&count).zip(h) {
            if c > u16::from(own) {
                *v = 1.0;
            }
        }
    }
    out
}

/// L_in of the masks against [`others_hulls`]; adds `weight` · d L_in / d a_k
/// to `g_alpha` (`K × res²`) within each letter's rows (where its gradient
/// lives, [`Masks`]).
pub(crate) fn add_interior(
    masks: Masks,
    others: &[f32],
    res: usize,
    weight: f32,
    g_alpha: &mut [f32],
) -> f64 {
    let n = res * res;
    let alpha = masks.alpha;
    if n == 0 || alpha.len() != others.len() || g_alpha.len() != others.len() {
        return 0.0;
    }
    let k = alpha.len() / n;
    let npx = n as f32;
    let mut energy = 0.0f64;
    for kk in 0..k {
        let span = masks.span(kk, k, res, n);
        let at = kk * n;
        for i in at + span.start..at + span.end {
            let h = others[i];
            if h > 0.0 {
                energy += f64::from(alpha[i] * h);
                g_alpha[i] += weight * h / npx;
            }
        }
    }
    energy / f64::from(npx)
}

/// The convex hull of `points`, counter-clockwise (monotone chain); fewer
/// than three corners when they do not span an area.
fn convex_hull(points: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let mut p: Vec<[f32; 2]> = points
        .iter()
        .copied()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .collect();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let turn =
        |o: [f32; 2], a: [f32; 2], b: [f32; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f32; 2]> = Vec::with_capacity(p.len() + 1);
    // The lower chain left to right, then the upper one back.
    for chain in [p.clone(), p.iter().rev().copied().collect()] {
        let start = hull.len();
        for q in chain {
            while hull.len() >= start + 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// The pixel centres inside the convex polygon `hull` (counter-clockwise);
/// none when it has no area.
fn hull_mask(hull: &[[f32; 2]], res: usize) -> Vec<bool> {
    let mut m = vec![false; res * res];
    if hull.len() < 3 {
        return m;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for q in hull {
        x0 = x0.min(q[0]);
        y0 = y0.min(q[1]);
        x1 = x1.max(q[0]);
        y1 = y1.max(q[1]);
    }
    let lo = |v: f32| (v.floor().max(0.0) as usize).min(res);
    let hi = |v: f32| ((v.ceil() + 1.0).max(0.0) as usize).min(res);
    for y in lo(y0)..hi(y1) {
        for x in lo(x0)..hi(x1) {
            let c = [x as f32 + 0.5, y as f32 + 0.5];
            m[y * res + x] = hull
                .iter()
                .zip(hull.iter().cycle().skip(1))
                .all(|(a, b)| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) >= 0.0);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square ring of joints from (x, y), `side` pixels.
    fn square(x: f32, y: f32, side: f32) -> Vec<[f32; 2]> {
        vec![
            [x, y],
            [x + side, y],
            [x + side, y + side],
            [x, y + side],
            [x + side / 2.0, y],
        ]
    }

    #[test]
    fn a_hull_is_the_inside_of_the_joints() {
        let m = hull_mask(&convex_hull(&square(2.0, 3.0, 4.0)), 10);
        let inside: Vec<(usize, usize)> = (0..100).filter(|i| m[*i]).map(|i| (i % 10, i / 10)).collect();
        // Pixel centres 2.5 … 5.5 across, 3.5 … 6.5 down.
        assert_eq!(inside.len(), 16, "{inside:?}");
        assert!(inside
            .iter()
            .all(|&(x, y)| (2..6).contains(&x) && (3..7).contains(&y)));
        // A bar has no inside.
        let bar = [[1.0, 1.0], [1.0, 5.0], [1.0, 8.0]];
        assert!(!hull_mask(&convex_hull(&bar), 10).iter().any(|v| *v));
    }

    #[test]
    fn only_ink_inside_another_letter_pays_and_is_pushed() {
        let res = 12;
        let n = res * res;
        // Letter 0 a square at the top left; letter 1 a bar far right.
        let geo = vec![square(1.0, 1.0, 5.0), vec![[10.0, 1.0], [10.0, 10.0]]];
        let others = others_hulls(&geo, res);
        // Letter 1 sees letter 0's hull; letter 0 sees nothing (a bar).
        assert!(others[..n].iter().all(|v| *v == 0.0));
        assert_eq!(others[n..].iter().filter(|v| **v > 0.0).count(), 25);
        // Letter 1's ink beside its bar pays nothing; ink at (3, 3) pays.
        let mut alpha = vec![0.0f32; 2 * n];
        alpha[n + 3 * res + 10] = 1.0;
        let mut g = vec![0.0f32; 2 * n];
        assert_eq!(add_interior(Masks::dense(&alpha), &others, res, 1.0, &mut g), 0.0);
        alpha[n + 3 * res + 3] = 0.5;
        g.fill(0.0);
        let e = add_interior(Masks::dense(&alpha), &others, res, 2.0, &mut g);
        assert!((e - 0.5 / n as f64).abs() < 1e-9, "{e}");
        // The gradient is the weighted hull: descent lowers the ink inside.
        assert!((g[n + 3 * res + 3] - 2.0 / n as f32).abs() < 1e-9);
        assert_eq!(g[n + 3 * res + 10], 0.0);
        assert!(g[..n].iter().all(|v| *v == 0.0));
    }

    #[test]
    fn the_gradient_stays_in_the_letters_rows() {
        let res = 12;
        let n = res * res;
        let geo = vec![square(1.0, 1.0, 8.0), vec![[5.0, 5.0]]];
        let others = others_hulls(&geo, res);
        let alpha = vec![0.0f32; 2 * n];
        let mut g = vec![0.0f32; 2 * n];
        let rows = [(0, res), (4, 6)];
        let masks = Masks {
            alpha: &alpha,
            rows: &rows,
        };
        add_interior(masks, &others, res, 1.0, &mut g);
        let rows: Vec<usize> = (0..n).filter(|i| g[n + i] != 0.0).map(|i| i / res).collect();
        assert!(
            !rows.is_empty() && rows.iter().all(|r| (4..6).contains(r)),
            "{rows:?}"
        );
    }
}

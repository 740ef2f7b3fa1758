//! The three update rules' linear algebra (paper §4.1, §5): ridge projection of
//! a letter's joint forces onto its affine basis, and the graph-Laplacian
//! smoothing (I + λL)⁻¹ G, factorised once per letter since the graph is fixed.

use kurbo::{Point, Vec2};

/// Affine coefficients of a force: translation (x, y), isotropic scale,
/// rotation and anisotropic scale (along the letter's own axes), the last three
/// as rates about the letter's centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct AffineCoeffs {
    pub(crate) tx: f64,
    pub(crate) ty: f64,
    pub(crate) scale: f64,
    pub(crate) rot: f64,
    pub(crate) aniso: f64,
}

impl AffineCoeffs {
    fn to_array(self) -> [f64; 5] {
        [self.tx, self.ty, self.scale, self.rot, self.aniso]
    }
    fn from_array(a: [f64; 5]) -> Self {
        AffineCoeffs {
            tx: a[0],
            ty: a[1],
            scale: a[2],
            rot: a[3],
            aniso: a[4],
        }
    }
}

/// The five basis displacement fields at joint `p` for a letter centred at `c`
/// whose own x axis points along `axis` (unit).
fn basis(p: Point, c: Point, axis: Vec2) -> [Vec2; 5] {
    let r = p - c;
    let perp = Vec2::new(-axis.y, axis.x);
    // Anisotropic: stretch along the letter's x axis, squeeze along its y axis.
    let (u, v) = (r.dot(axis), r.dot(perp));
    [
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 1.0),
        r,
        Vec2::new(-r.y, r.x),
        axis * u - perp * v,
    ]
}

/// The affine displacement B a at joint `p`.
pub(crate) fn affine_displacement(a: &AffineCoeffs, p: Point, c: Point, axis: Vec2) -> Vec2 {
    basis(p, c, axis)
        .iter()
        .zip(a.to_array())
        .map(|(b, k)| *b * k)
        .fold(Vec2::ZERO, |s, v| s + v)
}

/// argmin_a ‖G − B a‖² + λ ‖a‖², for forces `g` at joints `p`.
pub(crate) fn project_affine(p: &[Point], g: &[Vec2], c: Point, axis: Vec2, lambda: f64) -> AffineCoeffs {
    let mut ata = [[0.0f64; 5]; 5];
    let mut atg = [0.0f64; 5];
    for (pi, gi) in p.iter().zip(g) {
        let b = basis(*pi, c, axis);
        for r in 0..5 {
            atg[r] += b[r].dot(*gi);
            for s in 0..5 {
                ata[r][s] += b[r].dot(b[s]);
            }
        }
    }
    for (r, row) in ata.iter_mut().enumerate() {
        row[r] += lambda;
    }
    AffineCoeffs::from_array(solve5(ata, atg))
}

/// Solves a symmetric positive semi-definite 5×5 system by Gaussian elimination
/// with partial pivoting; singular directions get 0.
fn solve5(mut a: [[f64; 5]; 5], mut b: [f64; 5]) -> [f64; 5] {
    let n = 5;
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        b.swap(col, piv);
        if a[col][col].abs() < 1e-300 {
            continue;
        }
        let pivot = a[col];
        for row in (col + 1)..n {
            let f = a[row][col] / pivot[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot[col..]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 5];
    for row in (0..n).rev() {
        if a[row][row].abs() < 1e-300 {
            continue;
        }
        let s: f64 = ((row + 1)..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
}

/// (I + λL) for a joint graph, Cholesky-factorised (dense: letters have tens of joints).
#[derive(Clone, Debug)]
pub(crate) struct Smoother {
    n: usize,
    /// Lower-triangular factor, row-major n×n.
    l: Vec<f64>,
}

/// The graph Laplacian of `n` joints and `edges` (dense, row-major).
pub(crate) fn laplacian(n: usize, edges: &[[u32; 2]]) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for &[a, b] in edges {
        let (a, b) = (a as usize, b as usize);
        if a == b || a >= n || b >= n {
            continue;
        }
        m[a * n + a] += 1.0;
        m[b * n + b] += 1.0;
        m[a * n + b] -= 1.0;
        m[b * n + a] -= 1.0;
    }
    m
}

impl Smoother {
    pub(crate) fn new(n: usize, edges: &[[u32; 2]], lambda: f64) -> Self {
        let mut a = laplacian(n, edges);
        for v in a.iter_mut() {
            *v *= lambda;
        }
        for i in 0..n {
            a[i * n + i] += 1.0;
        }
        // I + λL is symmetric positive definite for λ ≥ 0, so Cholesky succeeds.
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let s: f64 = (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum();
                if i == j {
                    l[i * n + i] = (a[i * n + i] - s).max(1e-12).sqrt();
                } else {
                    l[i * n + j] = (a[i * n + j] - s) / l[j * n + j];
                }
            }
        }
        Smoother { n, l }
    }

    /// (I + λL)⁻¹ g, each coordinate separately.
    pub(crate) fn smooth(&self, g: &[Vec2]) -> Vec<Vec2> {
        let xs: Vec<f64> = g.iter().map(|v| v.x).collect();
        let ys: Vec<f64> = g.iter().map(|v| v.y).collect();
        let (sx, sy) = (self.solve(&xs), self.solve(&ys));
        sx.into_iter().zip(sy).map(|(x, y)| Vec2::new(x, y)).collect()
    }

    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n.min(b.len());
        let l = &self.l;
        let mut y = vec![0.0; n];
        for i in 0..n {
            let s: f64 = (0..i).map(|k| l[i * self.n + k] * y[k]).sum();
            y[i] = (b[i] - s) / l[i * self.n + i];
        }
        let mut x = vec![0.0; n];
        for i in (0..n).rev() {
            let s: f64 = ((i + 1)..n).map(|k| l[k * self.n + i] * x[k]).sum();
            x[i] = (y[i] - s) / l[i * self.n + i];
        }
        x
    }
}

/// Laplacian energy Σ_edges ‖g_a − g_b‖² of a field on the graph.
#[cfg(test)]
pub(crate) fn laplacian_energy(g: &[Vec2], edges: &[[u32; 2]]) -> f64 {
    edges
        .iter()
        .filter(|[a, b]| (*a as usize) < g.len() && (*b as usize) < g.len())
        .map(|[a, b]| (g[*a as usize] - g[*b as usize]).hypot2())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn letter() -> (Vec<Point>, Vec<[u32; 2]>) {
        let p: Vec<Point> = (0..12)
            .map(|i| Point::new((i % 4) as f64 * 0.01 + 0.4, (i / 4) as f64 * 0.015 + 0.45))
            .collect();
        let e: Vec<[u32; 2]> = (0..11).map(|i| [i, i + 1]).collect();
        (p, e)
    }

    #[test]
    fn exact_affine_force_is_absorbed() {
        let (p, _) = letter();
        let c = Point::new(0.415, 0.465);
        let axis = Vec2::new(0.8, 0.6);
        let truth = AffineCoeffs {
            tx: 0.3,
            ty: -0.2,
            scale: 0.5,
            rot: -0.7,
            aniso: 0.25,
        };
        let g: Vec<Vec2> = p
            .iter()
            .map(|q| affine_displacement(&truth, *q, c, axis))
            .collect();
        let a = project_affine(&p, &g, c, axis, 1e-12);
        let resid: f64 = p
            .iter()
            .zip(&g)
            .map(|(q, gi)| (*gi - affine_displacement(&a, *q, c, axis)).hypot2())
            .sum();
        let total: f64 = g.iter().map(|v| v.hypot2()).sum();
        assert!(resid < 1e-12 * total.max(1.0), "residual {resid} of {total}");
    }

    #[test]
    fn smoothing_lowers_laplacian_energy() {
        let (p, e) = letter();
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 10_000) as f64 / 5_000.0 - 1.0
        };
        let g: Vec<Vec2> = p.iter().map(|_| Vec2::new(rnd(), rnd())).collect();
        let a = project_affine(&p, &g, Point::new(0.415, 0.465), Vec2::new(1.0, 0.0), 1e-3);
        let resid: Vec<Vec2> = p
            .iter()
            .zip(&g)
            .map(|(q, gi)| *gi - affine_displacement(&a, *q, Point::new(0.415, 0.465), Vec2::new(1.0, 0.0)))
            .collect();
        let smooth = Smoother::new(p.len(), &e, 4.0).smooth(&resid);
        assert!(laplacian_energy(&smooth, &e) < laplacian_energy(&resid, &e));
    }

    #[test]
    fn smoother_with_zero_lambda_is_identity() {
        let (p, e) = letter();
        let g: Vec<Vec2> = p.iter().map(|q| Vec2::new(q.x, -q.y)).collect();
        let s = Smoother::new(p.len(), &e, 0.0).smooth(&g);
        for (a, b) in s.iter().zip(&g) {
            assert!((*a - *b).hypot() < 1e-12);
        }
    }
}

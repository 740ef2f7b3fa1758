//! The fused CPU objective against the libtorch reference: the occupancy, every
//! shape term and the gradient dL/da_k of their weighted sum plus a pixel
//! gradient on the occupancy (the score-distillation handoff), on random masks,
//! real layouts, masks touching the image border and shapes with holes.

use tch::{Kind, Tensor};
use telligram::{
    border_band, border_band_values, particle_terms, ObjectiveMasks, Params, ParticleObjective, Pipeline,
    Stage1Params,
};

/// A small deterministic generator (no test depends on a crate's RNG stream).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// Worst differences between the two paths for masks `alpha` (`K × n × n`).
struct Agreement {
    occupancy: f32,
    terms: f64,
    /// max |Δg| / max |g_reference|.
    gradient: f32,
}

fn compare(alpha: &[f32], k: usize, n: usize, p: &Stage1Params, seed: u64) -> Agreement {
    let mut rng = Lcg(seed);
    let g_occ: Vec<f32> = (0..n * n).map(|_| rng.next() - 0.5).collect();
    let area0: Vec<f64> = (0..k).map(|i| if i % 2 == 0 { 0.0 } else { 0.2 }).collect();

    let a = Tensor::from_slice(alpha)
        .reshape([k as i64, n as i64, n as i64])
        .set_requires_grad(true);
    let band = border_band(n, n, p.border_band, tch::Device::Cpu);
    let t = particle_terms(&a, &band, p, &area0);
    let g = Tensor::from_slice(&g_occ).reshape([n as i64, n as i64]);
    let total = (&t.occupancy * &g).sum(Kind::Float)
        + &t.overlap * p.lambda_overlap
        + &t.single * p.lambda_single
        + &t.area * p.lambda_area;
    total.backward();
    let occ_ref = Vec::<f32>::try_from(t.occupancy.detach().reshape([-1])).unwrap();
    let grad_ref = Vec::<f32>::try_from(a.grad().reshape([-1])).unwrap();
    let terms_ref = [
        t.overlap.double_value(&[]),
        t.single.double_value(&[]),
        t.area.double_value(&[]),
    ];

    let band_px = border_band_values(n, n, p.border_band);
    let mut o = ParticleObjective::default();
    o.forward(ObjectiveMasks::dense(alpha), (n, n), &band_px, p, &area0);
    let mut grad = Vec::new();
    o.backward(ObjectiveMasks::dense(alpha), &band_px, &g_occ, p, &mut grad);

    let max_diff = |x: &[f32], y: &[f32]| x.iter().zip(y).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    let scale = grad_ref.iter().map(|v| v.abs()).fold(0.0f32, f32::max).max(1e-12);
    let terms = [o.mask.overlap, o.single, o.mask.area]
        .iter()
        .zip(terms_ref)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1e-6))
        .fold(0.0, f64::max);
    assert_eq!(o.mask.areas.len(), k);
    for (x, y) in o.mask.areas.iter().zip(&t.areas) {
        crate::assert_close(*x, *y, 1e-6);
    }
    Agreement {
        occupancy: max_diff(&o.occupancy, &occ_ref),
        terms,
        gradient: max_diff(&grad, &grad_ref) / scale,
    }
}

#[track_caller]
fn assert_agrees(a: &Agreement, what: &str) {
    eprintln!(
        "{what}: occupancy {:.2e}, terms {:.2e}, gradient {:.2e}",
        a.occupancy, a.terms, a.gradient
    );
    assert!(a.occupancy < 1e-4, "{what}: occupancy differs by {}", a.occupancy);
    assert!(
        a.terms < 1e-3,
        "{what}: a shape term differs by {} (relative)",
        a.terms
    );
    assert!(
        a.gradient < 2e-3,
        "{what}: gradient differs by {} of its largest value",
        a.gradient
    );
}

/// Random soft discs and bars, some cut by the image border.
fn random_masks(k: usize, n: usize, seed: u64) -> Vec<f32> {
    let mut rng = Lcg(seed);
    let mut out = vec![0.0f32; k * n * n];
    for kk in 0..k {
        let (cx, cy) = (rng.next() * n as f32, rng.next() * n as f32);
        let rad = 2.0 + rng.next() * n as f32 / 4.0;
        for y in 0..n {
            for x in 0..n {
                let d = ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt();
                let v = 1.0 / (1.0 + ((d - rad) / 0.7).exp());
                out[kk * n * n + y * n + x] = (v + 0.05 * rng.next()).min(1.0);
            }
        }
    }
    out
}

#[test]
fn fused_objective_matches_the_reference_on_random_masks() {
    let p = Stage1Params::default();
    for seed in 0..4 {
        let a = random_masks(3, 40, seed);
        assert_agrees(
            &compare(&a, 3, 40, &p, seed),
            &format!("random masks, seed {seed}"),
        );
    }
    // Other radii and temperatures, no band, no close.
    for (r, tau, band) in [(2, 0.05, 0), (6, 0.2, 5), (0, 0.1, 3)] {
        let p = Stage1Params {
            close_radius: r,
            close_temperature: tau,
            border_band: band,
            ..Stage1Params::default()
        };
        let a = random_masks(4, 32, 7 + r as u64);
        assert_agrees(
            &compare(&a, 4, 32, &p, 11),
            &format!("r {r}, τ {tau}, band {band}"),
        );
    }
}

#[test]
fn fused_objective_matches_the_reference_on_real_layouts() {
    for (text, seed) in [("camel", 1), ("BOB\n80", 2), ("a e o", 3)] {
        let params = Params::default();
        let n = params.stage1.resolution;
        let mut run = Pipeline::new(text, "camel", seed, params.clone()).unwrap();
        for _ in 0..20 {
            run.stage1.step().unwrap();
        }
        let alpha = run.stage1.render_letters(0, n);
        let k = alpha.len() / (n * n);
        assert_agrees(&compare(&alpha, k, n, &params.stage1, seed), text);
    }
}

#[test]
fn fused_objective_fills_holes_and_keeps_the_border_open() {
    // A ring (its hole is filled) and a bar against the left edge (the band
    // keeps the gap to the edge open): the same occupancy and gradients as the
    // reference, and the fill really happened.
    let n = 32;
    let mut a = vec![0.0f32; 2 * n * n];
    for y in 0..n {
        for x in 0..n {
            let d = ((x as f32 - 20.5).powi(2) + (y as f32 - 15.5).powi(2)).sqrt();
            a[y * n + x] = if (5.0..8.0).contains(&d) { 0.95 } else { 0.0 };
            a[n * n + y * n + x] = if (1..4).contains(&x) && (6..26).contains(&y) {
                0.9
            } else {
                0.0
            };
        }
    }
    let p = Stage1Params::default();
    assert_agrees(&compare(&a, 2, n, &p, 5), "ring and border bar");
    let band = border_band_values(n, n, p.border_band);
    let mut o = ParticleObjective::default();
    o.forward(ObjectiveMasks::dense(&a), (n, n), &band, &p, &[]);
    // The soft close lowers the 0.95 ring to about 0.84; the hole takes that value.
    assert!(o.occupancy[15 * n + 20] > 0.8, "the ring's hole is filled");
    assert!(o.occupancy[15 * n] < 0.5, "the gap to the border stays open");
}

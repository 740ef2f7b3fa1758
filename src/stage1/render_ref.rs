//! The reference renderer: the same soft capsules as the fused renderer, as
//! plain libtorch tensor ops over every pixel × every segment, differentiated by
//! autograd. It runs on any device (the GPU path) and is what the fused
//! renderer is tested against.
//!
//! Per pixel x and capsule e (segment a–b, radius r, softness s):
//! z = (r − d(x, ab)) / s, A_k = Σ_e φ(z), α_k = 1 − exp(−A_k), with
//! φ(z) = max(softplus(z) − softplus(−C), 0) ([`CUTOFF`] C; see the fused
//! renderer).

use tch::{Device, Kind, Tensor};

use super::render_fused::tail_shift;
#[cfg(doc)]
use super::render_fused::CUTOFF;

/// Pixel centres of an `h × w` image as a `[h·w, 2]` tensor of (x, y).
pub(crate) fn pixel_grid(h: usize, w: usize, device: Device) -> Tensor {
    let opts = (Kind::Float, device);
    let xs = Tensor::arange(w as i64, opts) + 0.5;
    let ys = Tensor::arange(h as i64, opts) + 0.5;
    let gy = ys.unsqueeze(1).expand([h as i64, w as i64], false);
    let gx = xs.unsqueeze(0).expand([h as i64, w as i64], false);
    Tensor::stack(&[gx, gy], 2).reshape([(h * w) as i64, 2])
}

/// Each letter's joints (pixel coordinates) as a `[n_k, 2]` leaf tensor on
/// `device` that autograd differentiates against.
pub(crate) fn joint_leaves(letters: &[Vec<[f32; 2]>], device: Device) -> Vec<Tensor> {
    letters
        .iter()
        .map(|pts| {
            let flat: Vec<f32> = pts.iter().flatten().copied().collect();
            Tensor::from_slice(&flat)
                .reshape([-1, 2])
                .to_device(device)
                .set_requires_grad(true)
        })
        .collect()
}

/// The per-letter masks `[K, h, w]` for joints (`[n_k, 2]` pixel coordinates,
/// possibly requiring grad) and edges per letter, each edge's radius
/// `radius` times its factor in `radii` (per letter; a letter or edge past
/// its end: 1). Out-of-range edges are skipped.
pub fn render(
    joints: &[Tensor],
    edges: &[Vec<[u32; 2]>],
    radii: &[Vec<f32>],
    h: usize,
    w: usize,
    radius: f64,
    softness: f64,
) -> Tensor {
    let device = joints.first().map(|j| j.device()).unwrap_or(Device::Cpu);
    let grid = pixel_grid(h, w, device);
    let mut out = Vec::with_capacity(joints.len());
    for (k, (j, e)) in joints.iter().zip(edges).enumerate() {
        let n = j.size().first().copied().unwrap_or(0) as u32;
        let factors = radii.get(k).map_or(&[][..], Vec::as_slice);
        let (mut valid, mut r): (Vec<i64>, Vec<f32>) = (Vec::new(), Vec::new());
        for (i, [a, b]) in e.iter().enumerate() {
            if *a < n && *b < n {
                valid.extend([*a as i64, *b as i64]);
                r.push((radius * f64::from(factors.get(i).copied().unwrap_or(1.0))) as f32);
            }
        }
        if valid.is_empty() {
            out.push(Tensor::zeros([h as i64, w as i64], (Kind::Float, device)));
            continue;
        }
        let idx = Tensor::from_slice(&valid).to_device(device).reshape([-1, 2]);
        let a = j.index_select(0, &idx.select(1, 0)); // [E, 2]
        let b = j.index_select(0, &idx.select(1, 1));
        let ab = &b - &a;
        let ab2 = (&ab * &ab)
            .sum_dim_intlist([1i64].as_slice(), false, Kind::Float)
            .clamp_min(1e-12); // [E]
        let ap = grid.unsqueeze(1) - a.unsqueeze(0); // [P, E, 2]
        let t = ((&ap * ab.unsqueeze(0)).sum_dim_intlist([2i64].as_slice(), false, Kind::Float)
            / ab2.unsqueeze(0))
        .clamp(0.0, 1.0);
        let diff = ap - t.unsqueeze(2) * ab.unsqueeze(0);
        let d = ((&diff * &diff).sum_dim_intlist([2i64].as_slice(), false, Kind::Float) + 1e-12).sqrt(); // [P, E]
        let r = Tensor::from_slice(&r).to_device(device); // [E]
        let z = (r.unsqueeze(0) - d) / softness;
        let a_sum = (z.softplus() - tail_shift()).clamp_min(0.0).sum_dim_intlist(
            [1i64].as_slice(),
            false,
            Kind::Float,
        );
        out.push((-(-a_sum).exp() + 1.0).reshape([h as i64, w as i64]));
    }
    if out.is_empty() {
        return Tensor::zeros([0, h as i64, w as i64], (Kind::Float, device));
    }
    Tensor::stack(&out, 0)
}

/// The union of the letters' masks: α = 1 − Π_k (1 − α_k), from `[K, h, w]`.
pub(crate) fn union(alpha_k: &Tensor) -> Tensor {
    if alpha_k.size()[0] == 0 {
        return alpha_k.sum_dim_intlist([0i64].as_slice(), false, Kind::Float);
    }
    -(-alpha_k + 1.0).prod_dim_int(0, false, Kind::Float) + 1.0
}

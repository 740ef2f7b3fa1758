//! Score distillation: the SDS gradient and VSD over particles.
//!
//! For particle j with clean render x^j (diffusion space) and noise ε^j at
//! level ᾱ, the pixel-space gradient is w(t) (ε̂_prior − ε̂_q), where ε̂_q is
//! the closed-form score of the particles' own distribution: the posterior mean
//! over the particles' renders, as in the silhouette prior. With one particle
//! that mean is x^j itself, so ε̂_q = ε exactly and VSD is SDS.

use tch::{Kind, Tensor};

use super::silhouette::posterior_weights;
use super::{Condition, ScorePrior};
use crate::error::Result;

/// What one distillation step produced.
pub(crate) struct Distilled {
    /// The gradient w.r.t. the clean renders, `[N, 1, H, W]` (no grad).
    pub(crate) grad: Tensor,
    /// The prior's x0 estimate, `[N, 1, H, W]`.
    pub(crate) x0_prior: Tensor,
}

/// ε̂_q for `x_t` `[N, 1, H, W]`: the particles' closed-form score.
pub(crate) fn particle_eps(x_t: &Tensor, x: &Tensor, alpha_bar: f64, temperature: f64) -> Result<Tensor> {
    let shape = x_t.size();
    let n = shape.first().copied().unwrap_or(0);
    let flat_t = x_t.f_reshape([n, -1])?;
    let flat_x = x.f_reshape([n, -1])?;
    let norms = flat_x
        .f_mul(&flat_x)?
        .f_sum_dim_intlist([1i64].as_slice(), false, Kind::Float)?;
    let w = posterior_weights(&flat_t, &flat_x, &norms, alpha_bar, temperature)?;
    let x0_q = w.f_matmul(&flat_x)?.f_reshape(shape.as_slice())?;
    Ok(x_t
        .f_sub(&x0_q.f_mul_scalar(alpha_bar.sqrt())?)?
        .f_div_scalar((1.0 - alpha_bar).sqrt())?)
}

/// The VSD gradient for clean renders `x` (diffusion space, `[N, 1, H, W]`,
/// detached) with noise `eps` of the same shape. w(t) = 1 − ᾱ (DreamFusion).
/// `temperature` is the particles' closed-form score's; `None` treats every
/// particle as its own SDS run (ε̂_q = ε: independent starts, no repulsion).
pub(crate) fn vsd_gradient(
    prior: &dyn ScorePrior,
    cond: &Condition,
    x: &Tensor,
    eps: &Tensor,
    alpha_bar: f64,
    temperature: Option<f64>,
) -> Result<Distilled> {
    // Fallible ops: an allocation that fails is an error, not a panic.
    let x = x.detach();
    let (sa, s1) = (alpha_bar.sqrt(), (1.0 - alpha_bar).sqrt());
    let x_t = x.f_mul_scalar(sa)?.f_add(&eps.f_mul_scalar(s1)?)?;
    let x0_prior = prior.predict_x0(&x_t, alpha_bar, cond)?;
    let eps_prior = x_t.f_sub(&x0_prior.f_mul_scalar(sa)?)?.f_div_scalar(s1)?;
    let eps_q = match temperature {
        Some(temperature) => particle_eps(&x_t, &x, alpha_bar, temperature)?,
        None => eps.shallow_clone(),
    };
    let grad = eps_prior.f_sub(&eps_q)?.f_mul_scalar(1.0 - alpha_bar)?;
    Ok(Distilled { grad, x0_prior })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_particle_score_is_the_noise() {
        let x = Tensor::rand([1, 1, 8, 8], (Kind::Float, tch::Device::Cpu)) * 2.0 - 1.0;
        let eps = Tensor::randn([1, 1, 8, 8], (Kind::Float, tch::Device::Cpu));
        let ab: f64 = 0.3;
        let x_t = &x * ab.sqrt() + &eps * (1.0 - ab).sqrt();
        let q = particle_eps(&x_t, &x, ab, 0.02).unwrap();
        let err = (q - &eps).abs().max().double_value(&[]);
        assert!(err < 1e-4, "max |eps_q - eps| = {err}");
    }
}

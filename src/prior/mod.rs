//! Score priors: what score distillation asks of a diffusion model, behind one
//! trait so the embedded closed-form prior and neural priors are interchangeable.
//!
//! Images are `[N, 1, H, W]` in diffusion space ([-1, 1], ink = 1). A prior
//! predicts the clean image x0 from x_t = √ᾱ x0 + √(1 − ᾱ) ε; the ε
//! prediction follows as ε̂ = (x_t − √ᾱ x̂0) / √(1 − ᾱ).

pub(crate) mod schedule;
pub(crate) mod silhouette;
pub(crate) mod torchscript;
pub(crate) mod vsd;

use tch::Tensor;

use crate::error::Result;

/// The text condition of a prior.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The prompt the prior is guided by.
    pub prompt: String,
    /// Classifier-free guidance scale (ignored by the closed-form prior).
    pub guidance_scale: f64,
}

/// A denoiser that score distillation can query.
pub trait ScorePrior: Send {
    /// A short name for reports.
    fn name(&self) -> String;
    /// The image side the prior works at.
    fn resolution(&self) -> usize;
    /// E[x0 | x_t] for a batch `x_t` `[N, 1, H, W]` at noise level `alpha_bar`.
    fn predict_x0(&self, x_t: &Tensor, alpha_bar: f64, cond: &Condition) -> Result<Tensor>;
    /// The predicted noise ε̂, from [`ScorePrior::predict_x0`] unless a prior has its own.
    fn predict_eps(&self, x_t: &Tensor, alpha_bar: f64, cond: &Condition) -> Result<Tensor> {
        let x0 = self.predict_x0(x_t, alpha_bar, cond)?;
        Ok((x_t - x0 * alpha_bar.sqrt()) / (1.0 - alpha_bar).sqrt())
    }
}

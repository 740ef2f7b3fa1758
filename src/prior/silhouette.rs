//! The embedded default prior: the exact posterior mean of x0 under the
//! empirical distribution of a prompt's library silhouettes (with augmentations).
//!
//! E[x0 | x_t] = Σ_i w_i x_i, w = softmax(−‖x_t − √ᾱ x_i‖² / (2(1 − ᾱ)) · T),
//! with T the posterior temperature. Training-free and fast on a CPU, and it
//! plugs into the same SDS/VSD formulas as a neural diffusion model.

use tch::{Device, Kind, Tensor};

use super::{Condition, ScorePrior};
use crate::error::{Error, Result};
use crate::library::Mask;

/// The closed-form silhouette prior.
pub struct SilhouettePrior {
    label: String,
    size: usize,
    /// `[M, H·W]` in [-1, 1].
    library: Tensor,
    /// ‖x_i‖² per entry, `[M]`.
    norms: Tensor,
    temperature: f64,
}

impl SilhouettePrior {
    /// A prior over `masks` (all `size × size`, values in [0, 1]).
    pub fn new(label: &str, masks: &[Mask], temperature: f64, device: Device) -> Result<Self> {
        let size = masks
            .first()
            .map(|m| m.size)
            .ok_or_else(|| Error::Other("the prior needs at least one silhouette".into()))?;
        if masks.iter().any(|m| m.size != size) {
            return Err(Error::Other("prior silhouettes differ in size".into()));
        }
        // Fallible all the way: an allocation libtorch cannot make is an
        // error, never a panic (the budget should have refused it first).
        let total = masks.len() * size * size;
        let mut flat: Vec<f32> = Vec::new();
        flat.try_reserve_exact(total).map_err(|_| {
            Error::Budget(format!(
                "cannot allocate the prior's {} silhouettes of {size}×{size}; lower prior.augmentations, \
                 prior.max_silhouettes or stage1.resolution",
                masks.len()
            ))
        })?;
        flat.extend(masks.iter().flat_map(|m| m.data.iter().map(|v| 2.0 * v - 1.0)));
        let library = Tensor::f_from_slice(&flat)?
            .f_reshape([masks.len() as i64, (size * size) as i64])?
            .f_to_device(device)?;
        let norms = library
            .f_mul(&library)?
            .f_sum_dim_intlist([1i64].as_slice(), false, Kind::Float)?;
        Ok(SilhouettePrior {
            label: label.to_owned(),
            size,
            library,
            norms,
            temperature,
        })
    }

    /// The library entries `[M, H·W]` in [-1, 1].
    pub fn library(&self) -> &Tensor {
        &self.library
    }

    /// Posterior weights `[N, M]` for flattened `x_t` `[N, H·W]`.
    pub fn weights(&self, x_t: &Tensor, alpha_bar: f64) -> Result<Tensor> {
        posterior_weights(x_t, &self.library, &self.norms, alpha_bar, self.temperature)
    }
}

/// softmax over entries of −‖x_t − √ᾱ x_i‖² · T / (2(1 − ᾱ)), for `x_t` `[N, D]`,
/// entries `[M, D]` with squared norms `[M]`.
pub(crate) fn posterior_weights(
    x_t: &Tensor,
    entries: &Tensor,
    norms: &Tensor,
    alpha_bar: f64,
    temperature: f64,
) -> Result<Tensor> {
    let sa = alpha_bar.sqrt();
    let xt2 = x_t
        .f_mul(x_t)?
        .f_sum_dim_intlist([1i64].as_slice(), true, Kind::Float)?; // [N, 1]
    let cross = x_t.f_matmul(&entries.f_transpose(0, 1)?)?; // [N, M]
    let d2 = xt2
        .f_sub(&cross.f_mul_scalar(2.0 * sa)?)?
        .f_add(&norms.f_unsqueeze(0)?.f_mul_scalar(alpha_bar)?)?;
    let logits = d2.f_mul_scalar(-temperature / (2.0 * (1.0 - alpha_bar)))?;
    Ok(logits.f_softmax(1, Kind::Float)?)
}

impl ScorePrior for SilhouettePrior {
    fn name(&self) -> String {
        format!(
            "closed-form silhouette prior ({}, {} silhouettes)",
            self.label,
            self.library.size()[0]
        )
    }

    fn resolution(&self) -> usize {
        self.size
    }

    fn predict_x0(&self, x_t: &Tensor, alpha_bar: f64, _cond: &Condition) -> Result<Tensor> {
        let shape = x_t.size();
        let n = shape.first().copied().unwrap_or(0);
        let d = (self.size * self.size) as i64;
        let flat = x_t.f_reshape([n, d])?;
        let w = self.weights(&flat, alpha_bar)?;
        Ok(w.f_matmul(&self.library)?.f_reshape(shape)?)
    }
}

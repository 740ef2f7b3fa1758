//! Stage 1's objective for one particle: the border-safe close and hole fill
//! that turn the letters into an occupancy, and the shape terms on the letters
//! (paper eqs. for L_overlap and L_single, plus the area-share floor).

use tch::{Kind, Tensor};

use super::morphology;
use super::render_ref::union;
use crate::params::Stage1Params;

/// The occupancy and the shape terms of one particle.
pub struct ParticleTerms {
    /// The filled occupancy x = fill(close(α)), `[H, W]`, differentiable.
    pub occupancy: Tensor,
    /// L_overlap: letters' masks covering one another.
    pub overlap: Tensor,
    /// L_single: occupancy outside the connected figure.
    pub single: Tensor,
    /// The area-share floor's term.
    pub area: Tensor,
    /// Each letter's rendered area, fraction of the canvas (detached values).
    pub areas: Vec<f64>,
}

/// Computes the occupancy and shape terms from per-letter masks `[K, H, W]`;
/// `area0` holds each letter's reference area (empty: the areas themselves).
pub fn particle_terms(alpha_k: &Tensor, band: &Tensor, p: &Stage1Params, area0: &[f64]) -> ParticleTerms {
    let m = morphology_terms(alpha_k, band, p);
    let (overlap, single, area, areas) = shape_terms(alpha_k, &m, p, area0);
    ParticleTerms {
        occupancy: m.occupancy,
        overlap,
        single,
        area,
        areas,
    }
}

/// The union, its border-safe close and the filled occupancy.
pub(crate) struct Morphology {
    pub(crate) alpha: Tensor,
    pub(crate) safe: Tensor,
    pub(crate) occupancy: Tensor,
}

/// The morphology half of [`particle_terms`].
pub(crate) fn morphology_terms(alpha_k: &Tensor, band: &Tensor, p: &Stage1Params) -> Morphology {
    let size = alpha_k.size();
    let (h, w) = (size[1], size[2]);
    let alpha = union(alpha_k);
    let safe = morphology::border_safe_close(
        &alpha.view([1, 1, h, w]),
        band,
        p.close_radius,
        p.close_temperature,
    )
    .view([h, w]);
    let occupancy = morphology::fill_holes(&safe);
    Morphology {
        alpha,
        safe,
        occupancy,
    }
}

/// The shape-term half of [`particle_terms`]: overlap, single component, area
/// (and each letter's area, detached).
pub(crate) fn shape_terms(
    alpha_k: &Tensor,
    m: &Morphology,
    p: &Stage1Params,
    area0: &[f64],
) -> (Tensor, Tensor, Tensor, Vec<f64>) {
    let overlap = (alpha_k.sum_dim_intlist([0i64].as_slice(), false, Kind::Float) - 1.0)
        .relu()
        .mean(Kind::Float);
    // c(x) is measured on the closed mask, where weak pseudo-connections count.
    let c = morphology::connectivity(&m.safe);
    let single = (&m.alpha * (-c + 1.0)).mean(Kind::Float);
    let per_letter = alpha_k.mean_dim([1i64, 2].as_slice(), false, Kind::Float); // [K]
    let areas = morphology::to_vec(&per_letter)
        .into_iter()
        .map(f64::from)
        .collect::<Vec<_>>();
    // A letter whose area falls below min_area_share of its starting area is
    // pulled back up: thin letters (i, l) keep their own size, not the mean's.
    let reference: Vec<f32> = (0..areas.len())
        .map(|k| {
            area0
                .get(k)
                .copied()
                .filter(|a| *a > 0.0)
                .unwrap_or(areas[k])
                .max(1e-9) as f32
        })
        .collect();
    let reference = Tensor::from_slice(&reference).to_device(alpha_k.device());
    let area = (-(per_letter / reference) + p.min_area_share)
        .relu()
        .square()
        .mean(Kind::Float);
    (overlap, single, area, areas)
}

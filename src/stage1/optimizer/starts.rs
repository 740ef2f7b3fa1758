//! The explored starts of an SDS run: for the first `start_fraction` of the
//! run, `starts` layouts (the layout and jittered copies) are optimised side by
//! side as independent particles; then the one the prior's denoiser keeps
//! closest to itself becomes particle 0 and the others are dropped.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tch::{Kind, Tensor};

use super::Stage1;
use crate::error::{Error, Result};
use crate::params::Params;
use crate::prior::schedule::alpha_bar;
use crate::stage1::morphology::to_vec;
use crate::stage1::state::ParticleState;

impl Stage1 {
    /// Makes particle `j` the first (the one Stage 2 realises and the UI
    /// follows). While an SDS run explores its starts, picking one ends the
    /// exploration with that start: the designer's choice, not the prior's.
    pub fn pick_particle(&mut self, j: usize) -> Result<()> {
        self.swap_first(j)?;
        let keep = self.spec.params.stage1.particles;
        if exploring(&self.spec.params.stage1, self.state.iteration) && self.state.particles.len() > keep {
            self.state.particles.truncate(keep);
        }
        Ok(())
    }

    /// Swaps particles 0 and `j` with everything that follows them.
    pub(super) fn swap_first(&mut self, j: usize) -> Result<()> {
        if j >= self.state.particles.len() {
            return Err(Error::Other(format!("there is no particle {j}")));
        }
        self.state.particles.swap(0, j);
        let particles = self.state.particles.len();
        self.read.swap_particles(j, particles)?;
        // The last iteration's outputs follow their particle.
        if let Some(last) = &mut self.last {
            for v in [&mut last.occupancy, &mut last.x0] {
                if j < v.len() {
                    v.swap(0, j);
                }
            }
            if j < last.areas.len() {
                last.areas.swap(0, j);
            }
        }
        Ok(())
    }

    /// Makes the explored start the prior finds nearest its figure particle
    /// 0, by the last iteration's occupancies: each is noised to the run's
    /// final level `t_min` without noise, and the prior's clean estimate is
    /// compared with it (the mean squared difference, in diffusion space).
    /// Any prior can answer this.
    pub(super) fn best_start_first(&mut self) -> Result<()> {
        let Some(last) = &self.last else {
            return Ok(());
        };
        let n = last.occupancy.len().min(self.state.particles.len());
        if n <= 1 || last.occupancy[..n].iter().any(|o| o.is_empty()) {
            return Ok(());
        }
        let res = self.spec.params.stage1.resolution as i64;
        let ab = alpha_bar(self.spec.params.stage1.t_min);
        let flat: Vec<f32> = last.occupancy[..n]
            .iter()
            .flatten()
            .map(|v| 2.0 * v - 1.0)
            .collect();
        let x = Tensor::from_slice(&flat)
            .reshape([n as i64, 1, res, res])
            .to_device(self.device);
        let x0 = tch::no_grad(|| self.prior.predict_x0(&(&x * ab.sqrt()), ab, &self.cond))?;
        let dist = to_vec(
            &(x0 - &x)
                .square()
                .mean_dim([1i64, 2, 3].as_slice(), false, Kind::Float),
        );
        let best = (0..n).min_by(|&a, &b| dist[a].total_cmp(&dist[b])).unwrap_or(0);
        // Particle 0 kept: nothing to swap (a swap collects the readability
        // evaluation in flight early, which would change the run).
        if best == 0 {
            return Ok(());
        }
        self.swap_first(best)
    }
}

/// The iteration an SDS run's exploration of starts ends at (`None`: it
/// explores none).
pub(super) fn exploration_end(p: &crate::params::Stage1Params) -> Option<usize> {
    (p.particles == 1 && p.starts > 1).then(|| ((p.start_fraction * p.steps as f64).round() as usize).max(1))
}

/// Whether iteration `it` is in the exploration of starts.
pub(super) fn exploring(p: &crate::params::Stage1Params, it: usize) -> bool {
    exploration_end(p).is_some_and(|end| it < end)
}

/// How many particles the run holds at iteration `it`.
pub(super) fn particles_at(p: &crate::params::Stage1Params, it: usize) -> usize {
    if exploring(p, it) {
        p.starts
    } else {
        p.particles
    }
}

/// The temperature of the particles' own score at iteration `it`; `None`
/// while starts are explored (each is its own SDS run).
pub(super) fn particle_temperature(params: &Params, it: usize) -> Option<f64> {
    (!exploring(&params.stage1, it)).then_some(params.prior.temperature)
}

/// A different starting layout for another particle: small moves, turns and scalings.
pub(super) fn jitter(p: &mut ParticleState, rng: &mut ChaCha8Rng) {
    for l in &mut p.letters {
        if l.pinned {
            continue;
        }
        l.pose.tx += rng.gen_range(-0.03..0.03);
        l.pose.ty += rng.gen_range(-0.03..0.03);
        l.pose.rot += rng.gen_range(-0.15..0.15);
        let s: f64 = rng.gen_range(-0.08..0.08);
        l.pose.sx *= s.exp();
        l.pose.sy *= s.exp();
    }
}

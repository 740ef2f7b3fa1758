//! One evaluation of Stage 1's objective: the render, the morphology, the
//! shape terms, the prior's score distillation and the gradients back to the
//! joints, on the fused CPU path or the libtorch reference path.

use std::time::Instant;

use tch::{Kind, Tensor};

use super::starts::particle_temperature;
use super::{ms, Stage1};
use crate::error::Result;
use crate::prior::vsd::{vsd_gradient, Distilled};
use crate::stage1::arrangement::{self, letter_geoms};
use crate::stage1::interior;
use crate::stage1::losses::particle_terms;
use crate::stage1::morphology::to_vec;
use crate::stage1::objective::{MaskTerms, Masks, ParticleObjective};
use crate::stage1::read_term::ReadInputs;
use crate::stage1::render_fused;
use crate::stage1::render_ref;
use crate::stage1::state::{Losses, Timings};
use crate::stage1::threads::{for_each_split, share_tasks, Task};

/// What one evaluation of the objective gives, whichever path computed it.
pub(super) struct Evaluated {
    /// Per particle, per letter, dL/d joint in semantic pixels.
    pub(super) grads: Vec<Vec<Vec<[f32; 2]>>>,
    pub(super) losses: Losses,
    pub(super) occupancy: Vec<Vec<f32>>,
    pub(super) x0: Vec<Vec<f32>>,
    pub(super) areas: Vec<Vec<f64>>,
}

/// One particle's backward pass: its objective and where its joints'
/// gradients go.
type Backward<'a> = (&'a mut ParticleObjective, &'a mut Vec<Vec<[f32; 2]>>);

impl Stage1 {
    /// The fused CPU path: the fused renderer, the fused objective
    /// ([`crate::stage1::objective`]) and the prior's gradient handed to it as pixels.
    ///
    /// The second core takes what does not depend on the critical path: the
    /// iteration's noise and the mask terms while a single particle's
    /// morphology runs (several particles share their morphology too), and
    /// the single-component terms while the prior runs. Every value is
    /// computed by one thread from the same inputs, so the result does not
    /// depend on it.
    pub(super) fn evaluate_fused(
        &mut self,
        geo: &[Vec<Vec<[f32; 2]>>],
        it: usize,
        alpha_bar: f64,
        timings: &mut Timings,
    ) -> Result<Evaluated> {
        let mut p = self.spec.params.stage1.clone();
        p.lambda_overlap = p.overlap_weight(it);
        let res = p.resolution;
        let n = res * res;
        let npx = n as f64;
        let n_particles = geo.len();
        let canvas = self.canvas(res);
        if self.fused.len() < n_particles {
            self.fused.resize_with(n_particles, Default::default);
        }
        if self.objective.len() < n_particles {
            self.objective.resize_with(n_particles, Default::default);
        }
        // Particles split between the two threads when there are several;
        // a single particle splits its letters instead.
        let two = self.threads >= 2;
        let by_particle = two && n_particles >= 2;
        let inner = if by_particle { 1 } else { self.threads };
        let letters = &self.letters;
        let t_render = Instant::now();
        for_each_split(&mut self.fused[..n_particles], by_particle, |j, out| {
            render_fused::render_into_threads(&canvas, &letter_geoms(&geo[j], letters), out, inner);
        });
        timings.render_ms = ms(t_render);

        let t_morph = Instant::now();
        let (fused, band) = (&self.fused, &self.band_px);
        let seed = self.state.seed;
        let area0: Vec<Vec<f64>> = self.state.particles[..n_particles]
            .iter()
            .map(|part| part.letters.iter().map(|l| l.area0).collect())
            .collect();
        // The mask terms (overlap, area) need only the masks: they run beside
        // the morphology, in their own values put back afterwards.
        let mut masks: Vec<(MaskTerms, f64)> = self.objective[..n_particles]
            .iter_mut()
            .map(|o| (std::mem::take(&mut o.mask), 0.0))
            .collect();
        let mask_terms = |j: usize, (m, took): &mut (MaskTerms, f64)| {
            let t = Instant::now();
            m.compute(Masks::from(&fused[j]), (res, res), &p, &area0[j]);
            *took = ms(t);
        };
        let objective = &mut self.objective[..n_particles];
        // The noise, each particle's mask terms and, with several particles
        // on two threads, their morphology: shared by the threads; otherwise
        // the morphology (a single particle's longest part) stays here.
        let mut eps = Vec::new();
        {
            let mut tasks: Vec<Task> = vec![Box::new(|| eps = noise_values(seed, it, n_particles, res))];
            let mut here = Vec::new();
            for (j, (o, m)) in objective.iter_mut().zip(masks.iter_mut()).enumerate() {
                let (mask_terms, p) = (&mask_terms, &p);
                if by_particle {
                    tasks.push(Box::new(move || {
                        o.morphology(Masks::from(&fused[j]), (res, res), band, p);
                        mask_terms(j, m);
                    }));
                } else {
                    tasks.push(Box::new(move || mask_terms(j, m)));
                    here.push((j, o));
                }
            }
            share_tasks(two, tasks, || {
                for (j, o) in here {
                    o.morphology(Masks::from(&fused[j]), (res, res), band, &p);
                }
            });
        }
        let mut shape_ms: f64 = masks.iter().map(|m| m.1).sum();
        for (o, (m, _)) in objective.iter_mut().zip(masks) {
            o.mask = m;
        }
        timings.morphology_ms = ms(t_morph);

        let t_prior = Instant::now();
        let occ: Vec<f32> = objective
            .iter()
            .flat_map(|o| o.occupancy.iter().map(|v| 2.0 * v - 1.0))
            .collect();
        let (prior, cond, temperature, device) = (
            self.prior.as_ref(),
            &self.cond,
            particle_temperature(&self.spec.params, it),
            self.device,
        );
        // The single-component terms need the morphology, not the prior:
        // they run beside it.
        let mut single_ms = vec![0.0; n_particles];
        let tasks: Vec<Task> = objective
            .iter_mut()
            .zip(single_ms.iter_mut())
            .map(|(o, took)| {
                Box::new(move || {
                    let t = Instant::now();
                    o.single_term();
                    *took = ms(t);
                }) as Task
            })
            .collect();
        let distilled = share_tasks(two, tasks, || {
            let shape = [n_particles as i64, 1, res as i64, res as i64];
            let x = Tensor::from_slice(&occ).reshape(shape).to_device(device);
            let eps = Tensor::from_slice(&eps).reshape(shape).to_device(device);
            vsd_gradient(prior, cond, &x, &eps, alpha_bar, temperature)
        })?;
        shape_ms += single_ms.iter().sum::<f64>();
        let g_prior = to_vec(&distilled.grad);
        let x0 = x0_images(&distilled, n_particles);
        timings.prior_ms = ms(t_prior);

        // The shape terms ran beside the morphology and the prior: their own
        // time is reported as the loss's (the phases' times include them
        // only where they were the longer side).
        let t_loss = Instant::now();
        let mut losses = Losses::default();
        let vsd = g_prior
            .iter()
            .zip(&occ)
            .map(|(g, x)| f64::from(g * x))
            .sum::<f64>()
            / npx;
        let mut total = vsd * p.w_sem;
        for o in &self.objective[..n_particles] {
            losses.overlap += o.mask.overlap;
            losses.single += o.single;
            losses.area += o.mask.area;
            total += o.weighted_shape(&p);
        }
        losses.vsd = vsd;
        losses.total = total;
        timings.loss_ms = ms(t_loss) + shape_ms;

        let t_back = Instant::now();
        let w_inside = self.spec.params.stage1.inside_weight(it);
        let w = (2.0 * p.w_sem / npx) as f32;
        let mut grads: Vec<Vec<Vec<[f32; 2]>>> = vec![Vec::new(); n_particles];
        let mut inside = vec![0.0f64; n_particles];
        let mut work: Vec<(Backward, &mut f64)> = self.objective[..n_particles]
            .iter_mut()
            .zip(grads.iter_mut())
            .zip(inside.iter_mut())
            .collect();
        let fused = &self.fused;
        for_each_split(&mut work, by_particle, |j, ((o, out), e_inside)| {
            let g_occ: Vec<f32> = g_prior[j * n..(j + 1) * n].iter().map(|v| v * w).collect();
            // The buffer goes back into the particle's objective: one
            // allocation for the run, not one per iteration.
            let mut g_alpha = std::mem::take(&mut o.grad_alpha);
            o.backward(Masks::from(&fused[j]), band, &g_occ, &p, &mut g_alpha);
            // The interior term: its gradient is the other letters' hulls,
            // drawn in the particle's own task.
            if w_inside > 0.0 {
                let hulls = interior::others_hulls(&geo[j], res);
                **e_inside = interior::add_interior(
                    Masks::from(&fused[j]),
                    &hulls,
                    res,
                    w_inside as f32,
                    &mut g_alpha,
                );
            }
            render_fused::backward_into_threads(
                &canvas,
                &letter_geoms(&geo[j], letters),
                &fused[j],
                &g_alpha,
                out,
                inner,
            );
            o.grad_alpha = g_alpha;
        });
        drop(work);
        losses.inside = inside.iter().sum();
        losses.total += w_inside * losses.inside;
        timings.backward_ms = ms(t_back);
        Ok(Evaluated {
            grads,
            losses,
            occupancy: self.objective[..n_particles]
                .iter()
                .map(|o| o.occupancy.clone())
                .collect(),
            x0,
            areas: self.objective[..n_particles]
                .iter()
                .map(|o| o.mask.areas.clone())
                .collect(),
        })
    }

    /// The reference path: libtorch ops with autograd for the renderer, the
    /// morphology and the losses (any device).
    pub(super) fn evaluate_reference(
        &mut self,
        geo: &[Vec<Vec<[f32; 2]>>],
        eps: &Tensor,
        alpha_bar: f64,
        timings: &mut Timings,
    ) -> Result<Evaluated> {
        let mut p = self.spec.params.stage1.clone();
        p.lambda_overlap = p.overlap_weight(self.state.iteration);
        let res = p.resolution;
        let radius = self.stroke_radius() * res as f64;
        let t_render = Instant::now();
        let edges: Vec<Vec<[u32; 2]>> = self.letters.iter().map(|l| l.edges.clone()).collect();
        let radii: Vec<Vec<f32>> = self.letters.iter().map(|l| l.radii.clone()).collect();
        let mut alphas = Vec::new();
        let mut joint_leaves: Vec<Vec<Tensor>> = Vec::new();
        for g in geo {
            let leaves = render_ref::joint_leaves(g, self.device);
            alphas.push(render_ref::render(
                &leaves, &edges, &radii, res, res, radius, p.softness,
            ));
            joint_leaves.push(leaves);
        }
        timings.render_ms = ms(t_render);

        let t_loss = Instant::now();
        let terms: Vec<_> = alphas
            .iter()
            .zip(&self.state.particles)
            .map(|(a, part)| {
                let area0: Vec<f64> = part.letters.iter().map(|l| l.area0).collect();
                particle_terms(a, &self.band, &p, &area0)
            })
            .collect();
        timings.morphology_ms = ms(t_loss);
        let t_prior = Instant::now();
        let occ = Tensor::stack(
            &terms
                .iter()
                .map(|t| t.occupancy.shallow_clone())
                .collect::<Vec<_>>(),
            0,
        )
        .unsqueeze(1); // [N,1,H,W]
        let x = &occ * 2.0 - 1.0;
        let distilled = self.distil(&x, eps, alpha_bar, self.state.iteration)?;
        timings.prior_ms = ms(t_prior);
        let t_loss = Instant::now();
        let npx = (res * res) as f64;
        let vsd = (&distilled.grad * &x).sum(Kind::Float) / npx;
        let mut total = &vsd * p.w_sem;
        let mut losses = Losses::default();
        for t in &terms {
            total =
                total + &t.overlap * p.lambda_overlap + &t.single * p.lambda_single + &t.area * p.lambda_area;
            losses.overlap += t.overlap.double_value(&[]);
            losses.single += t.single.double_value(&[]);
            losses.area += t.area.double_value(&[]);
        }
        let w_inside = self.spec.params.stage1.inside_weight(self.state.iteration);
        if w_inside > 0.0 {
            for (g, a) in geo.iter().zip(&alphas) {
                let hulls = Tensor::from_slice(&interior::others_hulls(g, res))
                    .reshape(a.size())
                    .to_device(self.device);
                let inside = (a * hulls).sum(Kind::Float) / npx;
                losses.inside += inside.double_value(&[]);
                total += inside * w_inside;
            }
        }
        losses.vsd = vsd.double_value(&[]);
        losses.total = total.double_value(&[]);
        timings.loss_ms = ms(t_loss);

        let t_back = Instant::now();
        total.backward();
        let grads = joint_leaves
            .iter()
            .map(|leaves| {
                leaves
                    .iter()
                    .map(|leaf| {
                        let g = to_vec(&leaf.grad());
                        g.chunks(2)
                            .map(|c| [c[0], c.get(1).copied().unwrap_or(0.0)])
                            .collect()
                    })
                    .collect()
            })
            .collect();
        timings.backward_ms = ms(t_back);
        let n_particles = geo.len();
        Ok(Evaluated {
            grads,
            losses,
            occupancy: (0..n_particles).map(|j| to_vec(&occ.get(j as i64))).collect(),
            x0: x0_images(&distilled, n_particles),
            areas: terms.into_iter().map(|t| t.areas).collect(),
        })
    }

    /// The prior's score-distillation gradient for the particles' clean images
    /// `x` (diffusion space, `[N, 1, H, W]`) at noise `eps` and level `alpha_bar`.
    pub(super) fn distil(&self, x: &Tensor, eps: &Tensor, alpha_bar: f64, it: usize) -> Result<Distilled> {
        vsd_gradient(
            self.prior.as_ref(),
            &self.cond,
            x,
            eps,
            alpha_bar,
            particle_temperature(&self.spec.params, it),
        )
    }

    /// The fused renderer's canvas at `res` pixels (radius and softness scaled).
    pub(super) fn canvas(&self, res: usize) -> render_fused::Canvas {
        arrangement::canvas(&self.spec.params, &self.state, res)
    }

    /// What the readability term's next evaluation needs: every particle's
    /// geometry at iteration `it` and the crop jitter's seeds.
    pub(super) fn read_inputs(
        &self,
        geo: Vec<Vec<Vec<[f32; 2]>>>,
        radius: f64,
        it: usize,
        with_grad: bool,
    ) -> ReadInputs {
        let seeds = (0..geo.len())
            .map(|j| self.state.seed ^ (it as u64).wrapping_mul(0x2545_F491_4F6C_DD1D) ^ j as u64)
            .collect();
        ReadInputs {
            geo,
            chars: self.letters.iter().map(|l| l.ch).collect(),
            edges: self.letters.iter().map(|l| l.edges.clone()).collect(),
            radii: self.letters.iter().map(|l| l.radii.clone()).collect(),
            radius,
            seeds,
            with_grad,
            context: self.spec.params.stage1.read_in_place,
        }
    }
}

/// The prior's x0 estimate of each of `n` particles as a [0, 1] image (one
/// copy out of libtorch, the mapping in Rust: the same f32 operations).
pub(super) fn x0_images(distilled: &Distilled, n: usize) -> Vec<Vec<f32>> {
    let all = to_vec(&distilled.x0_prior);
    let per = all.len().checked_div(n).unwrap_or(0);
    if per == 0 {
        return vec![Vec::new(); n];
    }
    all.chunks(per)
        .map(|c| c.iter().map(|v| (v + 1.0) * 0.5).collect())
        .collect()
}

/// Standard normal noise `[n, 1, res, res]` for iteration `it`, from the run's seed.
pub(super) fn noise(seed: u64, it: usize, n: usize, res: usize) -> Tensor {
    Tensor::from_slice(&noise_values(seed, it, n, res)).reshape([n as i64, 1, res as i64, res as i64])
}

/// The values of [`noise`], row-major.
pub(super) fn noise_values(seed: u64, it: usize, n: usize, res: usize) -> Vec<f32> {
    crate::stage1::noise::standard_normals(seed, it, n * res * res)
}

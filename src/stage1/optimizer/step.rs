//! One iteration: the objective evaluated, the readability term's
//! gradients weighed in, and the update of every letter under the selected
//! rule (direct, smoothed or hierarchical), within the pose limits.

use std::time::Instant;

use kurbo::{Point, Vec2};

use super::evaluate::{noise, Evaluated};
use super::starts::{exploration_end, exploring};
use super::{ms, Stage1, StepOutput};
use crate::error::{Error, Result};
use crate::params::{RendererKind, UpdateRule};
use crate::prior::schedule::{alpha_bar, annealed_t};
use crate::stage1::arrangement::LetterStatic;
use crate::stage1::clearance::add_clearance;
use crate::stage1::pose_limits::{self, PoseLimits};
use crate::stage1::projection::{affine_displacement, project_affine};
use crate::stage1::state::{LetterState, Timings};

impl Stage1 {
    /// One iteration: render, losses, gradients, update.
    pub fn step(&mut self) -> Result<()> {
        let start = Instant::now();
        let p = self.spec.params.stage1.clone();
        let res = p.resolution;
        let it = self.state.iteration;
        let t = annealed_t(it, p.steps, p.t_max, p.t_min);
        let ab = alpha_bar(t);
        let radius = self.stroke_radius() * res as f64;
        let n_particles = self.state.particles.len();
        let mut timings = Timings::default();
        let geo: Vec<Vec<Vec<[f32; 2]>>> = (0..n_particles).map(|j| self.pixel_geometry(j, res)).collect();
        let Evaluated {
            mut grads,
            mut losses,
            occupancy,
            x0,
            areas,
        } = match p.renderer {
            RendererKind::Fused => self.evaluate_fused(&geo, it, ab, &mut timings)?,
            RendererKind::Reference => {
                let eps = noise(self.state.seed, it, n_particles, res).to_device(self.device);
                self.evaluate_reference(&geo, &eps, ab, &mut timings)?
            }
        };
        if !losses.total.is_finite() {
            return Err(Error::NonFinite {
                iteration: it,
                what: "the loss".into(),
            });
        }
        // The first finite iteration fixes each letter's reference area.
        for (part, a) in self.state.particles.iter_mut().zip(&areas) {
            for (l, a) in part.letters.iter_mut().zip(a) {
                if l.area0 <= 0.0 {
                    l.area0 = *a;
                }
            }
        }

        // Readability: every `read_every` iterations, reused in between.
        let t_read = Instant::now();
        let every = p.read_every.max(1);
        // An evaluation started now is collected at the next multiple of
        // `read_every`; none is started that no iteration would collect.
        let collected = (it / every + 1) * every < p.steps;
        if it.is_multiple_of(every) {
            self.read.collect(n_particles)?;
            if collected {
                let inputs = self.read_inputs(geo.clone(), radius, it, p.lambda_read > 0.0);
                self.read.launch(inputs, self.threads)?;
            }
        } else if collected && !self.read.is_pending() && self.read.grads.len() != n_particles {
            // Particles were added or dropped: evaluate the new set for the next collection.
            let inputs = self.read_inputs(geo.clone(), radius, it, p.lambda_read > 0.0);
            self.read.launch(inputs, self.threads)?;
        }
        // The figure forms first; the weight rises over the first `read_ramp` of the run.
        let ramp = if p.read_ramp > 0.0 {
            (it as f64 / (p.read_ramp * p.steps as f64)).min(1.0)
        } else {
            1.0
        };
        if p.lambda_read > 0.0 && ramp > 0.0 {
            let w = (p.lambda_read * ramp) as f32;
            let target = p.read_target as f32;
            let no_probs = Vec::new();
            for (j, (gj, rj)) in grads.iter_mut().zip(&self.read.grads).enumerate() {
                let probs = self.read.readability.get(j).unwrap_or(&no_probs);
                for (k, (g, r)) in gj.iter_mut().zip(rj).enumerate() {
                    let w = w * read_gate(target, probs.get(k).copied());
                    for (a, b) in g.iter_mut().zip(r) {
                        a[0] += w * b[0];
                        a[1] += w * b[1];
                    }
                }
            }
        }
        // Clearance: letters' centre lines kept apart, from the first
        // iteration (a stroke that has crossed another is not pushed back out:
        // its joints either side of the other's line are pushed opposite ways).
        if p.lambda_clear > 0.0 {
            let edges: Vec<&[[u32; 2]]> = self.letters.iter().map(|l| l.edges.as_slice()).collect();
            let c = (p.clearance * radius) as f32;
            let mut energy = 0.0;
            for (g, pg) in grads.iter_mut().zip(&geo) {
                energy += add_clearance(pg, &edges, c, p.lambda_clear as f32, g);
            }
            losses.clear = energy;
            losses.total += p.lambda_clear * energy;
        }
        losses.read = self
            .read
            .readability
            .iter()
            .take(n_particles)
            .flatten()
            .map(|&v| -f64::from(v.max(1e-6)).ln())
            .sum();
        if exploring(&p, it) && n_particles > 1 {
            // Explored starts are one run: its losses are their mean, so the
            // curve does not jump when one start is kept.
            let n = n_particles as f64;
            for v in [
                &mut losses.total,
                &mut losses.vsd,
                &mut losses.overlap,
                &mut losses.single,
                &mut losses.area,
                &mut losses.read,
                &mut losses.clear,
                &mut losses.inside,
            ] {
                *v /= n;
            }
        }
        timings.read_ms = ms(t_read);
        if grads
            .iter()
            .flatten()
            .flatten()
            .any(|g| !g[0].is_finite() || !g[1].is_finite())
        {
            return Err(Error::NonFinite {
                iteration: it,
                what: "a joint gradient".into(),
            });
        }

        // Update (canvas units: dL/dp_canvas = res · dL/dp_px).
        let t_up = Instant::now();
        let before = self.state.clone();
        {
            // Every letter's update is its own (a split between the threads
            // was measured: its hand-over costs more than the ~4 µs a letter takes).
            let (iteration, base_scale) = (self.state.iteration, self.state.base_scale);
            let (statics, stage1) = (&self.letters, &self.spec.params.stage1);
            for (part, gj) in self.state.particles.iter_mut().zip(&grads) {
                for ((st, letter), g) in statics.iter().zip(part.letters.iter_mut()).zip(gj) {
                    let force: Vec<Vec2> = g
                        .iter()
                        .map(|v| Vec2::new(-(v[0] as f64) * res as f64, -(v[1] as f64) * res as f64))
                        .collect();
                    update_letter(stage1, st, letter, iteration, base_scale, &force);
                }
            }
        }
        if !self
            .state
            .particles
            .iter()
            .flat_map(|p| &p.letters)
            .all(|l| l.pose.is_finite() && l.joints.iter().all(|q| q[0].is_finite() && q[1].is_finite()))
        {
            self.state = before;
            return Err(Error::NonFinite {
                iteration: it,
                what: "a letter pose".into(),
            });
        }
        self.state.iteration += 1;
        timings.update_ms = ms(t_up);
        timings.total_ms = ms(start);

        self.last = Some(StepOutput {
            t,
            losses,
            timings,
            occupancy,
            x0,
            areas,
        });
        if exploration_end(&p) == Some(self.state.iteration) && self.state.particles.len() > p.particles {
            self.best_start_first()?;
            self.state.particles.truncate(p.particles);
        }
        Ok(())
    }
}

/// A reader's limits from the params.
pub(super) fn limits_of(p: &crate::params::Stage1Params) -> PoseLimits {
    PoseLimits {
        max_rotation_deg: p.max_rotation,
        max_aspect: p.max_aspect,
        max_shear: p.max_shear,
        stiffness: p.limit_stiffness,
    }
}

/// Applies one letter's force under the selected update rule.
pub(super) fn update_letter(
    p: &crate::params::Stage1Params,
    st: &LetterStatic,
    letter: &mut LetterState,
    iteration: usize,
    base_scale: f64,
    force: &[Vec2],
) {
    if letter.pinned || force.is_empty() {
        return;
    }
    // One shared step normaliser for the whole force of the letter.
    let ms_now = force.iter().map(|v| v.hypot2()).sum::<f64>() / force.len() as f64;
    letter.force_ms = p.normaliser_decay * letter.force_ms + (1.0 - p.normaliser_decay) * ms_now;
    let bias = 1.0 - p.normaliser_decay.powi(iteration as i32 + 1);
    let rms = (letter.force_ms / bias.max(1e-12)).sqrt();
    if rms <= 1e-20 {
        return;
    }
    let progress = iteration as f64 / p.steps.max(1) as f64;
    let eta = p.step_size * (1.0 - (1.0 - p.final_step_fraction) * progress.min(1.0));
    let kstep = eta / rms;
    let pose = letter.pose;
    let to_canvas = pose.to_canvas(st.centre);
    let world: Vec<Point> = letter
        .joints
        .iter()
        .map(|q| to_canvas * Point::new(q[0], q[1]))
        .collect();
    let world_delta: Vec<Vec2> = match p.update {
        UpdateRule::Direct => force.iter().map(|g| *g * kstep).collect(),
        UpdateRule::Smoothed => st.smooth.smooth(force).into_iter().map(|g| g * kstep).collect(),
        UpdateRule::Hierarchical => {
            let c = Point::new(pose.tx, pose.ty);
            let axis = Vec2::new(pose.rot.cos(), pose.rot.sin());
            // Work in coordinates normalised by the letter's size so the
            // ridge weight means the same for every basis direction.
            let rho = (world.iter().map(|q| (*q - c).hypot2()).sum::<f64>() / world.len() as f64)
                .sqrt()
                .max(1e-9);
            let local: Vec<Point> = world.iter().map(|q| Point::ORIGIN + (*q - c) / rho).collect();
            let a = project_affine(
                &local,
                force,
                Point::ORIGIN,
                axis,
                p.lambda_aff * world.len() as f64,
            );
            let resid: Vec<Vec2> = local
                .iter()
                .zip(force)
                .map(|(q, g)| *g - affine_displacement(&a, *q, Point::ORIGIN, axis))
                .collect();
            let pose = &mut letter.pose;
            pose.tx += kstep * a.tx;
            pose.ty += kstep * a.ty;
            pose.rot += kstep * a.rot / rho;
            pose.sx *= (kstep * (a.scale + a.aniso) / rho).clamp(-0.2, 0.2).exp();
            pose.sy *= (kstep * (a.scale - a.aniso) / rho).clamp(-0.2, 0.2).exp();
            let base = base_scale;
            pose.sx = pose.sx.clamp(p.min_scale * base, p.max_scale * base);
            pose.sy = pose.sy.clamp(p.min_scale * base, p.max_scale * base);
            st.skel
                .smooth(&resid)
                .into_iter()
                .map(|g| g * (kstep * p.skeleton_step))
                .collect()
        }
    };
    // Joint displacements go back into the letter's own frame (old pose).
    let inv = pose.linear().inverse();
    for (q, d) in letter.joints.iter_mut().zip(world_delta) {
        let l = inv * d.to_point();
        q[0] += l.x;
        q[1] += l.y;
    }
    pose_limits::apply(
        &limits_of(p),
        &mut letter.pose,
        &mut letter.joints,
        &st.template,
        st.thin,
    );
}

/// Width, in probability, over which the readability force of a letter rises
/// from 0 (read with `read_target`) to its full weight.
pub(crate) const READ_GATE_WIDTH: f32 = 0.2;

/// The share of the readability force a letter read with probability `p` gets
/// under `stage1.read_target` (1: always all of it; no reading yet: all of it).
fn read_gate(target: f32, p: Option<f32>) -> f32 {
    match p {
        Some(p) if target < 1.0 && p.is_finite() => ((target - p) / READ_GATE_WIDTH).clamp(0.0, 1.0),
        _ => 1.0,
    }
}

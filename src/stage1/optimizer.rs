//! The Stage 1 driver: owns the letters, the prior and the state, and steps
//! the optimisation one iteration at a time (the app's worker and the CLI both
//! call [`Stage1::step`]). Tensors live only inside a step.

use std::time::Instant;

use kurbo::{Affine, Point, Vec2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::{Device, Kind, Tensor};

use super::arrangement::{self, letter_geoms, Arrangement, LetterStatic};
use super::losses::particle_terms;
use super::morphology::to_vec;
use super::objective::{MaskTerms, Masks, ParticleObjective};
use super::pose_limits::{self, PoseLimits};
use super::projection::{affine_displacement, project_affine, Smoother};
use super::read_term::{ReadInputs, ReadTerm};
use super::render_fused;
use super::render_ref;
use super::state::{
    LetterSnapshot, LetterState, Losses, ParticleSnapshot, ParticleState, Snapshot, State, Timings,
};
use super::threads::{for_each_split, share_tasks, Task};
use crate::error::{Error, Result};
use crate::font::SkeletonFont;
use crate::layout::{Layout, Pose};
use crate::params::{Params, RendererKind, UpdateRule};
use crate::prior::schedule::{alpha_bar, annealed_t};
use crate::prior::vsd::{vsd_gradient, Distilled};
use crate::prior::{Condition, ScorePrior};
use crate::run::Run;
use crate::scorer::Scorer;

mod profile;
pub use profile::PartTiming;

/// Stage 1 of one text and prompt.
pub struct Stage1 {
    /// The run as given (its seed follows resets; its params, changes).
    spec: Run,
    font: SkeletonFont,
    letters: Vec<LetterStatic>,
    prior: Box<dyn ScorePrior>,
    cond: Condition,
    state: State,
    device: Device,
    /// The border band, as a tensor (reference path) and as values (fused path).
    band: Tensor,
    band_px: Vec<f32>,
    fused: Vec<render_fused::Render>,
    objective: Vec<ParticleObjective>,
    /// Threads the fused renderer may use (1 or 2; the result is the same).
    threads: usize,
    read: ReadTerm,
    last: Option<StepOutput>,
}

/// What one evaluation of the objective gives, whichever path computed it.
struct Evaluated {
    /// Per particle, per letter, dL/d joint in semantic pixels.
    grads: Vec<Vec<Vec<[f32; 2]>>>,
    losses: Losses,
    occupancy: Vec<Vec<f32>>,
    x0: Vec<Vec<f32>>,
    areas: Vec<Vec<f64>>,
}

/// Plain results of the last iteration, kept for snapshots.
#[derive(Clone, Debug, Default)]
struct StepOutput {
    t: f64,
    losses: Losses,
    timings: Timings,
    occupancy: Vec<Vec<f32>>,
    x0: Vec<Vec<f32>>,
    areas: Vec<Vec<f64>>,
}

/// A reader's limits from the params.
fn limits_of(p: &crate::params::Stage1Params) -> PoseLimits {
    PoseLimits {
        max_rotation_deg: p.max_rotation,
        max_aspect: p.max_aspect,
        max_shear: p.max_shear,
        stiffness: p.limit_stiffness,
    }
}

impl Stage1 {
    /// Lays out the text and sets up the run with `prior` (whose resolution
    /// must be the params' semantic resolution); the run's pins apply.
    pub fn new(spec: Run, prior: Box<dyn ScorePrior>, device: Device) -> Result<Self> {
        spec.params.validate()?;
        single_threaded_torch();
        let res = spec.params.stage1.resolution;
        if prior.resolution() != res {
            return Err(Error::Other(format!(
                "the prior works at {}px but stage1.resolution is {res}",
                prior.resolution()
            )));
        }
        let (font, lay, letters) = arrangement::lay_out(&spec.text, &spec.params, &spec.overrides)?;
        let state = initial_state(&lay, &letters, &spec.params, spec.seed, &spec.pins);
        let band = super::morphology::border_band(res, res, spec.params.stage1.border_band, device);
        let band_px = super::morphology::border_band_values(res, res, spec.params.stage1.border_band);
        let cond = Condition {
            prompt: spec.silhouette.typed(),
            guidance_scale: spec.params.prior.guidance_scale,
        };
        let pins = spec.pins.clone();
        let mut s1 = Stage1 {
            spec,
            font,
            letters,
            prior,
            cond,
            state,
            device,
            band,
            band_px,
            fused: Vec::new(),
            objective: Vec::new(),
            threads: default_threads(),
            read: ReadTerm::new(
                Scorer::embedded().map_err(|e| Error::Other(format!("the readability scorer: {e}")))?,
            ),
            last: None,
        };
        for (i, pinned) in pins.iter().enumerate() {
            if *pinned && i < s1.letters.len() {
                s1.set_pinned(i, true)?;
            }
        }
        Ok(s1)
    }

    /// Lets the fused renderer use up to `threads` threads (1 or 2; more
    /// counts as 2). The optimisation is the same bit for bit either way.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.clamp(1, 2);
    }

    pub fn params(&self) -> &Params {
        &self.spec.params
    }

    pub fn text(&self) -> &str {
        &self.spec.text
    }

    pub fn letters(&self) -> &[LetterStatic] {
        &self.letters
    }

    pub fn font(&self) -> &SkeletonFont {
        &self.font
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// The run this Stage 1 was set up from (its params are the current ones).
    pub fn run(&self) -> &Run {
        &self.spec
    }

    /// The text condition the prior is queried with.
    pub fn condition(&self) -> &Condition {
        &self.cond
    }

    /// The device Stage 1's tensors and the prior live on.
    pub fn device(&self) -> Device {
        self.device
    }

    pub fn prior_name(&self) -> String {
        self.prior.name()
    }

    pub fn is_done(&self) -> bool {
        self.state.iteration >= self.spec.params.stage1.steps
    }

    /// Replaces the params from the next iteration on. Layout settings (spacing,
    /// stroke radius, joint spacing) and the resolution take effect at the next
    /// [`Stage1::reset`]; everything else applies at once. Particles are added
    /// (copies of particle 0, jittered) or dropped to match.
    pub fn set_params(&mut self, params: Params) -> Result<()> {
        params.validate()?;
        if params.stage1.resolution != self.spec.params.stage1.resolution {
            return Err(Error::param(
                "stage1.resolution",
                "changes with a new run (reset with a new prior), not during one",
            ));
        }
        if params.stage1.border_band != self.spec.params.stage1.border_band {
            let res = params.stage1.resolution;
            self.band = super::morphology::border_band(res, res, params.stage1.border_band, self.device);
            self.band_px = super::morphology::border_band_values(res, res, params.stage1.border_band);
        }
        if params.stage1.lambda_skel != self.spec.params.stage1.lambda_skel
            || params.stage1.lambda_smooth != self.spec.params.stage1.lambda_smooth
        {
            for l in &mut self.letters {
                l.skel = Smoother::new(l.template.len(), &l.edges, params.stage1.lambda_skel);
                l.smooth = Smoother::new(l.template.len(), &l.edges, params.stage1.lambda_smooth);
            }
        }
        let want = particles_at(&params.stage1, self.state.iteration);
        let explored =
            self.state.particles.len() > want && exploring(&self.spec.params.stage1, self.state.iteration);
        let mut rng = ChaCha8Rng::seed_from_u64(self.state.seed ^ 0x5eed ^ self.state.iteration as u64);
        while self.state.particles.len() < want {
            let mut p = self.state.particles[0].clone();
            jitter(&mut p, &mut rng);
            self.state.particles.push(p);
        }
        self.cond.guidance_scale = params.prior.guidance_scale;
        self.spec.params = params;
        if explored {
            // The exploration ends early: the best start stays, not the first.
            self.best_start_first()?;
        }
        self.state.particles.truncate(want);
        Ok(())
    }

    /// Swaps the prior mid-run (e.g. the designer switched a target
    /// silhouette off): the state, the letters and the schedule carry on.
    pub fn set_prior(&mut self, prior: Box<dyn ScorePrior>) -> Result<()> {
        let res = self.spec.params.stage1.resolution;
        if prior.resolution() != res {
            return Err(Error::Other(format!(
                "the prior works at {}px but stage1.resolution is {res}",
                prior.resolution()
            )));
        }
        self.prior = prior;
        Ok(())
    }

    /// Pins or unpins letter `index` (reading order) in every particle.
    pub fn set_pinned(&mut self, index: usize, pinned: bool) -> Result<()> {
        if index >= self.letters.len() {
            return Err(Error::Other(format!(
                "there is no letter {index}; the text has {}",
                self.letters.len()
            )));
        }
        for p in &mut self.state.particles {
            p.letters[index].pinned = pinned;
        }
        if pinned && exploring(&self.spec.params.stage1, self.state.iteration) {
            // The explored starts are one run: the letter stays where the
            // designer saw it (particle 0), whichever start is kept.
            let held = self.state.particles[0].letters[index].clone();
            for p in &mut self.state.particles[1..] {
                p.letters[index] = held.clone();
            }
        }
        Ok(())
    }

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
    fn swap_first(&mut self, j: usize) -> Result<()> {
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

    /// Starts again from the layout, with `seed` if given. Pins are kept.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        let pins: Vec<bool> = self.state.particles[0].letters.iter().map(|l| l.pinned).collect();
        if let Some(s) = seed {
            self.spec.seed = s;
        }
        let (font, lay, letters) =
            arrangement::lay_out(&self.spec.text, &self.spec.params, &self.spec.overrides)?;
        self.font = font;
        self.letters = letters;
        self.state = initial_state(&lay, &self.letters, &self.spec.params, self.spec.seed, &pins);
        self.last = None;
        self.read.discard();
        Ok(())
    }

    /// Continues from a saved state; it must belong to this text.
    pub fn load_state(&mut self, state: State) -> Result<()> {
        arrangement::check_state(&self.letters, &state)?;
        self.state = state;
        let held = self.state.particles.len();
        if held != particles_at(&self.spec.params.stage1, self.state.iteration) {
            self.spec.params.stage1.particles = held;
        }
        self.last = None;
        self.read.discard();
        Ok(())
    }

    /// The canvas joints of letter `k` of particle `j`.
    pub fn canvas_joints(&self, j: usize, k: usize) -> Vec<Point> {
        arrangement::canvas_joints(&self.letters, &self.state, j, k)
    }

    /// The stroke radius in canvas units (frozen for the run).
    pub fn stroke_radius(&self) -> f64 {
        arrangement::stroke_radius(&self.spec.params, &self.state)
    }

    /// Renders particle `j`'s per-letter masks at `res` (no grad), `[K, res, res]`.
    pub fn render_letters(&self, j: usize, res: usize) -> Vec<f32> {
        arrangement::render_letters(&self.spec.params, &self.letters, &self.state, j, res)
    }

    fn pixel_geometry(&self, j: usize, res: usize) -> Vec<Vec<[f32; 2]>> {
        arrangement::pixel_geometry(&self.letters, &self.state, j, res)
    }

    /// The letters and the current state, as plain data without the prior
    /// (what Stage 2 and the exports start from).
    pub fn arrangement(&self) -> Arrangement {
        Arrangement::from_parts(self.spec.params.clone(), self.letters.clone(), self.state.clone())
    }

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

    /// Makes the explored start the prior finds nearest its figure particle
    /// 0, by the last iteration's occupancies: each is noised to the run's
    /// final level `t_min` without noise, and the prior's clean estimate is
    /// compared with it (the mean squared difference, in diffusion space).
    /// Any prior can answer this.
    fn best_start_first(&mut self) -> Result<()> {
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

    /// The fused CPU path: the fused renderer, the fused objective
    /// ([`super::objective`]) and the prior's gradient handed to it as pixels.
    ///
    /// The second core takes what does not depend on the critical path: the
    /// iteration's noise and the mask terms while a single particle's
    /// morphology runs (several particles share their morphology too), and
    /// the single-component terms while the prior runs. Every value is
    /// computed by one thread from the same inputs, so the result does not
    /// depend on it.
    fn evaluate_fused(
        &mut self,
        geo: &[Vec<Vec<[f32; 2]>>],
        it: usize,
        alpha_bar: f64,
        timings: &mut Timings,
    ) -> Result<Evaluated> {
        let p = self.spec.params.stage1.clone();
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
        let w = (2.0 * p.w_sem / npx) as f32;
        let mut grads: Vec<Vec<Vec<[f32; 2]>>> = vec![Vec::new(); n_particles];
        let mut work: Vec<(&mut ParticleObjective, &mut Vec<Vec<[f32; 2]>>)> = self.objective[..n_particles]
            .iter_mut()
            .zip(grads.iter_mut())
            .collect();
        let fused = &self.fused;
        for_each_split(&mut work, by_particle, |j, (o, out)| {
            let g_occ: Vec<f32> = g_prior[j * n..(j + 1) * n].iter().map(|v| v * w).collect();
            // The buffer goes back into the particle's objective: one
            // allocation for the run, not one per iteration.
            let mut g_alpha = std::mem::take(&mut o.grad_alpha);
            o.backward(Masks::from(&fused[j]), band, &g_occ, &p, &mut g_alpha);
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
    fn evaluate_reference(
        &mut self,
        geo: &[Vec<Vec<[f32; 2]>>],
        eps: &Tensor,
        alpha_bar: f64,
        timings: &mut Timings,
    ) -> Result<Evaluated> {
        let p = self.spec.params.stage1.clone();
        let res = p.resolution;
        let radius = self.stroke_radius() * res as f64;
        let t_render = Instant::now();
        let edges: Vec<Vec<[u32; 2]>> = self.letters.iter().map(|l| l.edges.clone()).collect();
        let mut alphas = Vec::new();
        let mut joint_leaves: Vec<Vec<Tensor>> = Vec::new();
        for g in geo {
            let leaves = render_ref::joint_leaves(g, self.device);
            alphas.push(render_ref::render(&leaves, &edges, res, res, radius, p.softness));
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
    fn distil(&self, x: &Tensor, eps: &Tensor, alpha_bar: f64, it: usize) -> Result<Distilled> {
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
    fn canvas(&self, res: usize) -> render_fused::Canvas {
        arrangement::canvas(&self.spec.params, &self.state, res)
    }

    /// What the readability term's next evaluation needs: every particle's
    /// geometry at iteration `it` and the crop jitter's seeds.
    fn read_inputs(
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
            radius,
            seeds,
            with_grad,
        }
    }

    /// A plain-data snapshot of the run (latest iteration's results).
    pub fn snapshot(&self) -> Snapshot {
        let last = self.last.clone().unwrap_or_default();
        let particles = (0..self.state.particles.len())
            .map(|j| {
                let areas = last.areas.get(j);
                let total: f64 = areas.map(|a| a.iter().sum()).unwrap_or(0.0);
                ParticleSnapshot {
                    letters: self.state.particles[j]
                        .letters
                        .iter()
                        .enumerate()
                        .map(|(k, l)| LetterSnapshot {
                            ch: l.ch,
                            pose: l.pose,
                            joints: self
                                .canvas_joints(j, k)
                                .iter()
                                .map(|p| [p.x as f32, p.y as f32])
                                .collect(),
                            pinned: l.pinned,
                            area_share: areas
                                .and_then(|a| a.get(k))
                                .map(|a| (a / total.max(1e-12)) as f32)
                                .unwrap_or(0.0),
                            area_kept: areas
                                .and_then(|a| a.get(k))
                                .map(|a| (a / l.area0.max(1e-12)) as f32)
                                .unwrap_or(1.0),
                            readability: self.read.readability.get(j).and_then(|r| r.get(k)).copied(),
                        })
                        .collect(),
                    occupancy: last.occupancy.get(j).cloned().unwrap_or_default(),
                    x0: last.x0.get(j).cloned(),
                }
            })
            .collect();
        Snapshot {
            iteration: self.state.iteration,
            steps: self.spec.params.stage1.steps,
            resolution: self.spec.params.stage1.resolution,
            t: last.t,
            losses: last.losses,
            timings: last.timings,
            params: self.spec.params.clone(),
            edges: self.letters.iter().map(|l| l.edges.clone()).collect(),
            particles,
        }
    }

    /// The filled occupancy of particle `j` at `res` pixels, without grad:
    /// the same capsules and morphology, radii and softness scaled with `res`.
    pub fn occupancy_at(&self, j: usize, res: usize) -> Vec<f32> {
        arrangement::occupancy_at(&self.spec.params, &self.letters, &self.state, j, res)
    }
}

/// Two render threads where the machine has two cores or more, else one;
/// `TELLIGRAM_THREADS=1` keeps Stage 1 on its own thread.
fn default_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let asked = std::env::var("TELLIGRAM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok());
    asked.unwrap_or(cores).clamp(1, 2)
}

/// Stage 1's tensors are small (96² images): libtorch's intra-op threads cost
/// more in start-up and spinning than they save, and they fight the UI and other
/// work for the cores, so CPU runs use one thread.
fn single_threaded_torch() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| tch::set_num_threads(1));
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The prior's x0 estimate of each of `n` particles as a [0, 1] image (one
/// copy out of libtorch, the mapping in Rust: the same f32 operations).
fn x0_images(distilled: &Distilled, n: usize) -> Vec<Vec<f32>> {
    let all = to_vec(&distilled.x0_prior);
    let per = all.len().checked_div(n).unwrap_or(0);
    if per == 0 {
        return vec![Vec::new(); n];
    }
    all.chunks(per)
        .map(|c| c.iter().map(|v| (v + 1.0) * 0.5).collect())
        .collect()
}

/// The state a run starts from: the layout, and for every further particle a
/// jittered copy (letters pinned in `pins` stay where the layout put them).
fn initial_state(lay: &Layout, letters: &[LetterStatic], params: &Params, seed: u64, pins: &[bool]) -> State {
    let base = ParticleState {
        letters: lay
            .letters
            .iter()
            .zip(letters)
            .enumerate()
            .map(|(k, (pl, st))| LetterState {
                ch: pl.ch,
                pose: pl.pose,
                joints: st.template.iter().map(|p| [p.x, p.y]).collect(),
                pinned: pins.get(k).copied().unwrap_or(false),
                force_ms: 0.0,
                area0: 0.0,
            })
            .collect(),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut particles = vec![base.clone()];
    for _ in 1..particles_at(&params.stage1, 0) {
        let mut p = base.clone();
        jitter(&mut p, &mut rng);
        particles.push(p);
    }
    State {
        iteration: 0,
        seed,
        base_scale: lay.base_scale,
        particles,
    }
}

/// The iteration an SDS run's exploration of starts ends at (`None`: it
/// explores none).
fn exploration_end(p: &crate::params::Stage1Params) -> Option<usize> {
    (p.particles == 1 && p.starts > 1).then(|| ((p.start_fraction * p.steps as f64).round() as usize).max(1))
}

/// Whether iteration `it` is in the exploration of starts.
fn exploring(p: &crate::params::Stage1Params, it: usize) -> bool {
    exploration_end(p).is_some_and(|end| it < end)
}

/// How many particles the run holds at iteration `it`.
fn particles_at(p: &crate::params::Stage1Params, it: usize) -> usize {
    if exploring(p, it) {
        p.starts
    } else {
        p.particles
    }
}

/// The temperature of the particles' own score at iteration `it`; `None`
/// while starts are explored (each is its own SDS run).
fn particle_temperature(params: &Params, it: usize) -> Option<f64> {
    (!exploring(&params.stage1, it)).then_some(params.prior.temperature)
}

/// A different starting layout for another particle: small moves, turns and scalings.
fn jitter(p: &mut ParticleState, rng: &mut ChaCha8Rng) {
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

/// Applies one letter's force under the selected update rule.
fn update_letter(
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

/// Standard normal noise `[n, 1, res, res]` for iteration `it`, from the run's seed.
fn noise(seed: u64, it: usize, n: usize, res: usize) -> Tensor {
    Tensor::from_slice(&noise_values(seed, it, n, res)).reshape([n as i64, 1, res as i64, res as i64])
}

/// The values of [`noise`], row-major.
fn noise_values(seed: u64, it: usize, n: usize, res: usize) -> Vec<f32> {
    super::noise::standard_normals(seed, it, n * res * res)
}

/// The letter's frame for Stage 2 crops: font units to canvas, as kurbo coefficients.
pub fn frame_coeffs(pose: &Pose, centre: Point, res: f64) -> [f64; 6] {
    (Affine::scale(res) * pose.to_canvas(centre)).as_coeffs()
}

/// Width, in probability, over which the readability force of a letter rises
/// from 0 (read with `read_target`) to its full weight.
pub const READ_GATE_WIDTH: f32 = 0.2;

/// The share of the readability force a letter read with probability `p` gets
/// under `stage1.read_target` (1: always all of it; no reading yet: all of it).
fn read_gate(target: f32, p: Option<f32>) -> f32 {
    match p {
        Some(p) if target < 1.0 && p.is_finite() => ((target - p) / READ_GATE_WIDTH).clamp(0.0, 1.0),
        _ => 1.0,
    }
}

//! The Stage 1 driver: owns the letters, the prior and the state, and steps
//! the optimisation one iteration at a time (the app's worker and the CLI both
//! call [`Stage1::step`]). Tensors live only inside a step.
//!
//! This file holds [`Stage1`] itself, what it shows (state, snapshot,
//! occupancy) and what changes it between iterations (params, prior, pins).
//! The rest of `impl Stage1` is split by concern: `setup.rs` (a run set up,
//! reset or continued from a saved state), `starts.rs` (the explored starts of
//! an SDS run), `evaluate.rs` (one evaluation of the objective, fused or
//! reference), `step.rs` (one iteration: the readability term weighed in and
//! each letter's update) and `profile.rs` (each part timed, for the bench).

use std::time::Instant;

use kurbo::Point;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::{Device, Tensor};

use super::arrangement::{self, Arrangement, LetterStatic};
use super::objective::ParticleObjective;
use super::projection::Smoother;
use super::read_term::ReadTerm;
use super::render_fused;
use super::state::{LetterSnapshot, Losses, ParticleSnapshot, Snapshot, State, Timings};
use crate::error::{Error, Result};
use crate::font::SkeletonFont;
use crate::params::Params;
use crate::prior::{Condition, ScorePrior};
use crate::run::Run;

mod evaluate;
pub(crate) mod profile;
mod setup;
mod starts;
mod step;

use starts::{exploring, jitter, particles_at};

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

impl Stage1 {
    /// Lets the fused renderer use up to `threads` threads (1 or 2; more
    /// counts as 2). The optimisation is the same bit for bit either way.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.clamp(1, 2);
    }

    /// The settings in force.
    pub fn params(&self) -> &Params {
        &self.spec.params
    }

    /// The text.
    pub fn text(&self) -> &str {
        &self.spec.text
    }

    /// The letters' fixed parts, in reading order.
    pub fn letters(&self) -> &[LetterStatic] {
        &self.letters
    }

    /// The skeleton font the letters come from.
    pub fn font(&self) -> &SkeletonFont {
        &self.font
    }

    /// The state now.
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

    /// The prior's short name, for reports.
    pub fn prior_name(&self) -> String {
        self.prior.name()
    }

    /// Whether the iterations `stage1.steps` asks for are done.
    pub fn is_done(&self) -> bool {
        self.state.iteration >= self.spec.params.stage1.steps
    }

    /// Replaces the params from the next iteration on. Layout settings (spacing,
    /// stroke radius and contrast, joint spacing) and the resolution take effect at the next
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

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

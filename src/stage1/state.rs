//! Stage 1's saved state (what a project file holds) and the plain-data
//! snapshots the worker sends to the UI. Neither holds a tensor.

use serde::{Deserialize, Serialize};

use crate::layout::Pose;
use crate::params::Params;

/// One letter's optimisable state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LetterState {
    /// The letter.
    pub ch: char,
    /// Its pose on the canvas.
    pub pose: Pose,
    /// Local skeleton joints, font units (the template's joints when undeformed).
    pub joints: Vec<[f64; 2]>,
    /// Pinned letters receive no update.
    #[serde(default)]
    pub pinned: bool,
    /// Running mean of the squared force, the letter's step normaliser.
    #[serde(default)]
    pub force_ms: f64,
    /// The letter's rendered area (fraction of the canvas) at the first
    /// iteration: the reference of the area-share floor. 0 until measured.
    #[serde(default)]
    pub area0: f64,
}

/// One VSD particle: a whole layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleState {
    /// Its letters, in reading order.
    pub letters: Vec<LetterState>,
}

/// Everything needed to continue a Stage 1 run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Iterations done.
    pub iteration: usize,
    /// The run's seed.
    pub seed: u64,
    /// Canvas units per font unit of the initial layout (the stroke radius scale).
    pub base_scale: f64,
    /// The VSD particles.
    pub particles: Vec<ParticleState>,
}

impl State {
    /// Particle `j` alone, as a one-particle state at the same iteration
    /// (one variant of a VSD run, to realise, save or continue on its own);
    /// `None` when there is no particle `j`.
    pub fn particle_alone(&self, j: usize) -> Option<State> {
        let p = self.particles.get(j)?;
        Some(State {
            iteration: self.iteration,
            seed: self.seed,
            base_scale: self.base_scale,
            particles: vec![p.clone()],
        })
    }

    /// Which letters are pinned, in reading order (particle 0's: a pin holds
    /// a letter in every particle).
    pub fn pins(&self) -> Vec<bool> {
        self.particles
            .first()
            .map(|p| p.letters.iter().map(|l| l.pinned).collect())
            .unwrap_or_default()
    }
}

/// Per-term losses of one iteration, summed over particles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Losses {
    /// The objective the step descends: `w_sem`·`vsd` plus the λ-weighted
    /// overlap, single, area, interior and clearance terms.
    pub total: f64,
    /// The score-distillation term: the prior's gradient times the occupancy,
    /// averaged over the pixels.
    pub vsd: f64,
    /// L_overlap: letters' masks covering one another.
    pub overlap: f64,
    /// L_single: occupancy outside the connected figure.
    pub single: f64,
    /// The area-share floor: letters shrunk below their share of their first area.
    pub area: f64,
    /// Σ −log P(letter | crop) of the readability scorer (its last evaluation;
    /// reported whether or not `lambda_read` weighs it in).
    #[serde(default)]
    pub read: f64,
    /// The clearance term: letters' centre lines closer than
    /// `stage1.clearance` stroke radii (unweighted; 0 when `lambda_clear` is 0).
    #[serde(default)]
    pub clear: f64,
    /// The interior term: letters' ink inside the other letters' hulls
    /// (unweighted; 0 when `lambda_inside` is 0).
    #[serde(default)]
    pub inside: f64,
}

/// Milliseconds spent in each part of one iteration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Rendering the letters' masks.
    pub render_ms: f64,
    /// Union, close, hole fill (the reference path: with the shape terms).
    #[serde(default)]
    pub morphology_ms: f64,
    /// The prior's query and the score-distillation gradient.
    #[serde(default)]
    pub prior_ms: f64,
    /// The shape terms and the total. On the fused path with two threads the
    /// shape terms run beside the morphology and the prior, so this is their
    /// own time and overlaps those phases'.
    pub loss_ms: f64,
    /// The backward pass, from the occupancy's gradient to the joints'.
    pub backward_ms: f64,
    /// Moving the letters' poses and joints by their forces.
    pub update_ms: f64,
    /// The readability term (0 on iterations that reuse its last gradients).
    #[serde(default)]
    pub read_ms: f64,
    /// The whole iteration.
    pub total_ms: f64,
}

/// A letter as the UI draws it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LetterSnapshot {
    /// The letter.
    pub ch: char,
    /// Its pose on the canvas.
    pub pose: Pose,
    /// Joints on the canvas ([0, 1]²).
    pub joints: Vec<[f32; 2]>,
    /// Whether the letter is pinned (it receives no update).
    pub pinned: bool,
    /// This letter's share of the letters' total rendered area.
    pub area_share: f32,
    /// This letter's rendered area over its area at the first iteration.
    pub area_kept: f32,
    /// P(letter | its image-frame crop) by the readability scorer at its last
    /// evaluation (`stage1.read_every`); `None` before the first iteration.
    #[serde(default)]
    pub readability: Option<f32>,
}

/// One particle as the UI draws it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleSnapshot {
    /// Its letters, in reading order.
    pub letters: Vec<LetterSnapshot>,
    /// The filled occupancy, `resolution²`, row-major, [0, 1].
    pub occupancy: Vec<f32>,
    /// The prior's current x0 estimate in [0, 1], when computed.
    pub x0: Option<Vec<f32>>,
}

/// A plain-data picture of the run after an iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Iterations done.
    pub iteration: usize,
    /// Iterations the run asks for (`stage1.steps`).
    pub steps: usize,
    /// Side of the occupancy in pixels (`stage1.resolution`).
    pub resolution: usize,
    /// Diffusion time of the last iteration.
    pub t: f64,
    /// The last iteration's losses.
    pub losses: Losses,
    /// The last iteration's timings.
    pub timings: Timings,
    /// The params in force for the last iteration.
    pub params: Params,
    /// Edges of every letter's joint graph, by letter (reading order).
    pub edges: Vec<Vec<[u32; 2]>>,
    /// The particles.
    pub particles: Vec<ParticleSnapshot>,
}

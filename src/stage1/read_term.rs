//! The readability term's evaluations, run one evaluation ahead on a second
//! thread so the scorer's forward and backward passes overlap the iterations.
//!
//! Every `read_every` iterations the optimiser collects the evaluation started
//! at the previous such iteration (waiting for it if need be), installs its
//! gradients for the next `read_every` iterations, and starts the next one from
//! the current geometry. What a run computes depends only on its inputs, never
//! on thread timing: with one thread the evaluation runs at once, but its
//! result is still installed at the next collection, so one and two threads
//! give the same run bit for bit.

use std::thread::JoinHandle;

use super::legibility::{self, LetterView};
use super::render_fused::Render;
use crate::error::{Error, Result};
use crate::scorer::Scorer;

/// What one evaluation needs, owned so it can move to another thread.
pub(crate) struct ReadInputs {
    /// Per particle, per letter: joints in semantic pixels.
    pub(crate) geo: Vec<Vec<Vec<[f32; 2]>>>,
    pub(crate) chars: Vec<char>,
    pub(crate) edges: Vec<Vec<[u32; 2]>>,
    /// Per letter: each edge's radius factor (empty: all 1).
    pub(crate) radii: Vec<Vec<f32>>,
    /// Stroke radius, semantic pixels.
    pub(crate) radius: f64,
    /// Per particle: the crop jitter's seed.
    pub(crate) seeds: Vec<u64>,
    pub(crate) with_grad: bool,
    /// How much of the neighbours' ink a letter's crop shows (`stage1.read_in_place`).
    pub(crate) context: f64,
}

/// One evaluation's results, per particle and letter.
struct Evaluation {
    grads: Vec<Vec<Vec<[f32; 2]>>>,
    readability: Vec<Vec<f32>>,
}

/// A finished evaluation with the scorer and buffers it borrowed.
struct Done {
    scorer: Scorer,
    renders: Vec<Render>,
    result: Result<Evaluation>,
}

enum Pending {
    Running(JoinHandle<Done>),
    Ready(Done),
}

/// The scorer, the evaluation in flight and the installed results.
pub(crate) struct ReadTerm {
    scorer: Option<Scorer>,
    renders: Vec<Render>,
    pending: Option<Pending>,
    /// Per particle, per letter: d(−log P)/d joint, semantic pixels.
    pub(crate) grads: Vec<Vec<Vec<[f32; 2]>>>,
    /// Per particle, per letter: P(letter | crop).
    pub(crate) readability: Vec<Vec<f32>>,
}

fn evaluate(scorer: &Scorer, renders: &mut Vec<Render>, inputs: &ReadInputs) -> Result<Evaluation> {
    let mut grads = Vec::with_capacity(inputs.geo.len());
    let mut readability = Vec::with_capacity(inputs.geo.len());
    for (g, seed) in inputs.geo.iter().zip(&inputs.seeds) {
        let views: Vec<LetterView<'_>> = g
            .iter()
            .zip(&inputs.chars)
            .zip(&inputs.edges)
            .zip(&inputs.radii)
            .map(|(((points, &ch), edges), radii)| LetterView {
                ch,
                points,
                edges,
                radii,
            })
            .collect();
        let judged = legibility::judge_in_place(
            scorer,
            &views,
            inputs.radius,
            inputs.context,
            Some(*seed),
            inputs.with_grad,
            renders,
        )?;
        grads.push(judged.grads);
        readability.push(judged.readability);
    }
    Ok(Evaluation { grads, readability })
}

impl ReadTerm {
    pub(crate) fn new(scorer: Scorer) -> Self {
        ReadTerm {
            scorer: Some(scorer),
            renders: Vec::new(),
            pending: None,
            grads: Vec::new(),
            readability: Vec::new(),
        }
    }

    /// Whether an evaluation has been started and not yet collected.
    pub(crate) fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Waits for the pending evaluation and takes its scorer back; its results
    /// replace the installed ones when they are for `particles` particles.
    pub(crate) fn collect(&mut self, particles: usize) -> Result<()> {
        let Some(done) = self.wait() else {
            return Ok(());
        };
        self.scorer = Some(done.scorer);
        self.renders = done.renders;
        let e = done.result?;
        if e.grads.len() == particles {
            self.grads = e.grads;
            self.readability = e.readability;
        }
        Ok(())
    }

    /// Drops the pending evaluation (after it finishes) and the installed results.
    pub(crate) fn discard(&mut self) {
        if let Some(done) = self.wait() {
            self.scorer = Some(done.scorer);
            self.renders = done.renders;
        }
        self.grads.clear();
        self.readability.clear();
    }

    /// Swaps particles 0 and `j` in the installed results (the pending
    /// evaluation is collected first, so its order follows too).
    pub(crate) fn swap_particles(&mut self, j: usize, particles: usize) -> Result<()> {
        self.collect(particles)?;
        if j < self.grads.len() {
            self.grads.swap(0, j);
        }
        if j < self.readability.len() {
            self.readability.swap(0, j);
        }
        Ok(())
    }

    /// Starts an evaluation of `inputs`: on its own thread when `threads >= 2`,
    /// else here and now. Either way [`ReadTerm::collect`] installs it.
    pub(crate) fn launch(&mut self, inputs: ReadInputs, threads: usize) -> Result<()> {
        if let Some(done) = self.wait() {
            // Never two in flight: an uncollected one is superseded.
            self.scorer = Some(done.scorer);
            self.renders = done.renders;
        }
        let scorer = match self.scorer.take() {
            Some(s) => s,
            None => Scorer::embedded().map_err(|e| Error::Other(format!("the readability scorer: {e}")))?,
        };
        let mut renders = std::mem::take(&mut self.renders);
        let inputs = std::sync::Arc::new(inputs);
        if threads >= 2 {
            let shared = std::sync::Arc::clone(&inputs);
            let spawned = std::thread::Builder::new()
                .name("telligram-read".into())
                .spawn(move || {
                    let result = evaluate(&scorer, &mut renders, &shared);
                    Done {
                        scorer,
                        renders,
                        result,
                    }
                });
            if let Ok(handle) = spawned {
                self.pending = Some(Pending::Running(handle));
                return Ok(());
            }
            // No thread could be started and the scorer went with the
            // closure: load it again and evaluate here.
            let scorer =
                Scorer::embedded().map_err(|e| Error::Other(format!("the readability scorer: {e}")))?;
            return self.launch_here(scorer, Vec::new(), &inputs);
        }
        self.launch_here(scorer, renders, &inputs)
    }

    fn launch_here(&mut self, scorer: Scorer, mut renders: Vec<Render>, inputs: &ReadInputs) -> Result<()> {
        let result = evaluate(&scorer, &mut renders, inputs);
        self.pending = Some(Pending::Ready(Done {
            scorer,
            renders,
            result,
        }));
        Ok(())
    }

    /// The pending evaluation, finished.
    fn wait(&mut self) -> Option<Done> {
        match self.pending.take()? {
            Pending::Ready(done) => Some(done),
            // A panicked thread took the scorer with it: a fresh one is loaded
            // at the next launch; that evaluation's results are lost.
            Pending::Running(handle) => handle.join().ok(),
        }
    }
}

impl Drop for ReadTerm {
    /// An evaluation still in flight is waited for: its thread holds libtorch
    /// tensors, which must not outlive the process's teardown.
    fn drop(&mut self) {
        let _ = self.wait();
    }
}

//! Setting a Stage 1 run up: the initial state from the layout, a reset to
//! it, a saved state loaded, and the threads the run uses.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::Device;

use super::starts::{jitter, particles_at};
use super::Stage1;
use crate::error::{Error, Result};
use crate::layout::Layout;
use crate::params::Params;
use crate::prior::{Condition, ScorePrior};
use crate::run::Run;
use crate::scorer::Scorer;
use crate::stage1::arrangement::{self, LetterStatic};
use crate::stage1::figure_start;
use crate::stage1::read_term::ReadTerm;
use crate::stage1::state::State;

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
        let (font, mut lay, letters) = arrangement::lay_out(&spec.text, &spec.params, &spec.overrides)?;
        let cond = Condition {
            prompt: spec.silhouette.typed(),
            guidance_scale: spec.params.prior.guidance_scale,
        };
        if starts_in_figure(&spec) {
            figure_start::fit(&mut lay, &letters, &spec.params, prior.as_ref(), &cond, device)?;
        }
        let state = initial_state(&lay, &letters, &spec.params, spec.seed, &spec.pins);
        let band = crate::stage1::morphology::border_band(res, res, spec.params.stage1.border_band, device);
        let band_px = crate::stage1::morphology::border_band_values(res, res, spec.params.stage1.border_band);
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

    /// Starts again from the layout, with `seed` if given. Pins are kept.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        let pins = self.state.pins();
        if let Some(s) = seed {
            self.spec.seed = s;
        }
        let (font, mut lay, letters) =
            arrangement::lay_out(&self.spec.text, &self.spec.params, &self.spec.overrides)?;
        if starts_in_figure(&self.spec) && !pins.iter().any(|&p| p) {
            figure_start::fit(
                &mut lay,
                &letters,
                &self.spec.params,
                self.prior.as_ref(),
                &self.cond,
                self.device,
            )?;
        }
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
}

/// Whether `spec` starts its letters in the figure: asked for, and nothing in
/// its layout set by hand (no hand-set pose, no pinned letter).
fn starts_in_figure(spec: &Run) -> bool {
    spec.params.stage1.figure_start
        && spec.overrides.iter().all(Option::is_none)
        && !spec.pins.iter().any(|&p| p)
}

/// The state a run starts from: the layout, and for every further particle a
/// jittered copy (letters pinned in `pins` stay where the layout put them).
fn initial_state(lay: &Layout, letters: &[LetterStatic], params: &Params, seed: u64, pins: &[bool]) -> State {
    let base = arrangement::layout_particle(lay, letters, pins);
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

//! Training the scorer (`telligram train-scorer`) and measuring it.
//!
//! Batches come from [`dataset::batch`] on `data_threads` worker threads (each
//! batch a pure function of the seed and its index, reassembled in order, so a
//! run is reproducible for a given seed and thread count of libtorch), the
//! network is trained with AdamW, a linear warm-up then cosine learning-rate
//! decay, and label-smoothed cross-entropy. Progress (loss, validation accuracy
//! on augmented training-font glyphs, clean held-out accuracy, clean skeleton
//! accuracy) goes to stderr every `eval_every` steps. The final weights are
//! saved with `VarStore::save`; checkpoints are never selected on the held-out
//! family.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::sync_channel;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;
use tch::{nn, nn::OptimizerConfig, Reduction, Tensor};

use super::dataset::{self, clean_set, DataConfig, GlyphBank, Samples};
use super::glyphs::{
    load_fonts, load_shipped, load_skeleton, GlyphSet, DEFAULT_FONT_DIR, HELDOUT_FONTS, SHIPPED_EXTRA_FACES,
    TRAIN_FONTS,
};
use super::{
    class_char, readable_prob, Scorer, ScorerError, CROP_LEN, CROP_PX, DEFAULT_SKELETON_FONT, NUM_OUTPUTS,
};

/// Settings of a training run. `Default` is the recipe of the shipped weights.
#[derive(Clone, Debug)]
pub struct TrainConfig {
    /// Where to save the weights (`.safetensors`).
    pub out: PathBuf,
    /// Directory the font lists are relative to.
    pub font_dir: PathBuf,
    /// The skeleton font's JSON (its glyphs join the training data).
    pub skeleton_font: PathBuf,
    /// Seed of the weights' initialisation and the generated batches.
    pub seed: u64,
    /// Optimiser steps.
    pub steps: usize,
    /// Crops per step.
    pub batch_size: usize,
    /// Peak learning rate (AdamW), reached after the warm-up, then cosine-decayed to 2 % of it.
    pub lr: f64,
    /// AdamW's weight decay.
    pub weight_decay: f64,
    /// Steps of linear learning-rate warm-up.
    pub warmup_steps: usize,
    /// Label smoothing of the cross-entropy (0: none).
    pub label_smoothing: f64,
    /// libtorch intra-op threads.
    pub torch_threads: i32,
    /// Batch generator threads.
    pub data_threads: usize,
    /// Evaluate and report every this many steps (0: only at the end).
    pub eval_every: usize,
    /// How the training crops are made.
    pub data: DataConfig,
    /// Copies of each shipped outline face that no Debian training package
    /// has (League Spartan Black, Dancing Script) added to the training fonts:
    /// 0 for the skeleton font's weights, [`OUTLINE_SHIPPED_FACES`] for the
    /// outline fonts' weights (README, "Readability scorer").
    pub shipped_faces: usize,
    /// No progress on stderr.
    pub quiet: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            out: PathBuf::from("scorer.safetensors"),
            font_dir: PathBuf::from(DEFAULT_FONT_DIR),
            skeleton_font: PathBuf::from(DEFAULT_SKELETON_FONT),
            seed: 1,
            steps: 3000,
            batch_size: 128,
            lr: 2e-3,
            weight_decay: 1e-4,
            warmup_steps: 200,
            label_smoothing: 0.05,
            torch_threads: 1,
            data_threads: 1,
            eval_every: 500,
            data: DataConfig::default(),
            shipped_faces: 0,
            quiet: false,
        }
    }
}

/// The recipe of the outline fonts' weights: each shipped face the Debian
/// training fonts lack is drawn this many times as often as one of them.
pub const OUTLINE_SHIPPED_FACES: usize = 4;

/// Accuracies of a scorer.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// Top-1 on clean glyphs of the held-out family, all 62 classes.
    pub heldout: f64,
    /// The same per held-out font, as (font, top-1).
    pub heldout_per_font: Vec<(String, f64)>,
    /// Held-out mistakes as (font, wanted, got).
    pub heldout_errors: Vec<(String, char, char)>,
    /// Top-1 on clean skeleton glyphs per capsule radius (font units).
    pub skeleton: Vec<(f32, f64)>,
    /// Mean `readable_prob` of the right character on
    /// clean skeleton glyphs per radius, including radii beyond training (6.5, 8).
    pub skeleton_mean_prob: Vec<(f32, f64)>,
    /// Skeleton mistakes as (radius, wanted, got).
    pub skeleton_errors: Vec<(f32, char, char)>,
    /// Top-1 on augmented training-font/skeleton glyphs (fixed validation seed).
    pub validation: f64,
    /// Per shipped outline font (`fonts/outline/`): (font, top-1, mean
    /// `readable_prob` of the right character) on its clean glyphs.
    pub shipped: Vec<(String, f64, f64)>,
}

/// What a training run did.
#[derive(Clone, Debug, Serialize)]
pub struct TrainReport {
    /// Optimiser steps done.
    pub steps: usize,
    /// Wall-clock time of the run, seconds.
    pub seconds: f64,
    /// Mean training loss over the last evaluation interval.
    pub final_loss: f64,
    /// Size of the saved weights file, bytes.
    pub weights_bytes: u64,
    /// Training fonts read.
    pub train_fonts: usize,
    /// The saved weights' accuracies.
    pub evaluation: Evaluation,
}

/// Skeleton radii the evaluation reports (training covers 0.8–5).
pub(crate) const EVAL_RADII: [f32; 8] = [0.8, 1.5, 2.5, 3.5, 4.5, 5.0, 6.5, 8.0];
const VAL_SAMPLES: usize = 2048;
const VAL_SEED_STREAM: u64 = 0xE7A1;

/// The fixed sets a scorer is measured on.
pub(crate) struct EvalSets {
    heldout: Vec<GlyphSet>,
    shipped: Vec<GlyphSet>,
    skeleton: GlyphSet,
    validation: Samples,
}

impl EvalSets {
    /// Loads the held-out family and the skeleton font, and generates the
    /// validation set from `bank` (fixed seed, independent of the training seed).
    pub(crate) fn new(font_dir: &Path, bank: &GlyphBank, data: &DataConfig) -> Result<EvalSets, ScorerError> {
        let heldout = load_fonts(font_dir, HELDOUT_FONTS)?;
        let mut validation = Samples::default();
        let per = 256;
        for i in 0..VAL_SAMPLES.div_ceil(per) {
            let b = dataset::batch(bank, data, VAL_SEED_STREAM, i as u64, per);
            validation.crops.extend(b.crops);
            validation.labels.extend(b.labels);
        }
        Ok(EvalSets {
            heldout,
            shipped: load_shipped(&crate::font::SHIPPED_FONTS)?,
            skeleton: bank.skeleton.clone(),
            validation,
        })
    }

    /// Measures `scorer`.
    pub(crate) fn evaluate(&self, scorer: &Scorer) -> Result<Evaluation, ScorerError> {
        let mut heldout_per_font = Vec::new();
        let mut heldout_errors = Vec::new();
        let (mut right, mut total) = (0usize, 0usize);
        for set in &self.heldout {
            let s = clean_set(std::slice::from_ref(set), 0.0, 128);
            let errs = mistakes(scorer, &s)?;
            right += s.len() - errs.len();
            total += s.len();
            heldout_per_font.push((set.name.clone(), 1.0 - errs.len() as f64 / s.len().max(1) as f64));
            heldout_errors.extend(errs.into_iter().map(|(w, g)| (set.name.clone(), w, g)));
        }
        let mut skeleton = Vec::new();
        let mut skeleton_errors = Vec::new();
        let mut skeleton_mean_prob = Vec::new();
        for &r in &EVAL_RADII {
            let s = clean_set(std::slice::from_ref(&self.skeleton), r, 128);
            skeleton_mean_prob.push((r, mean_prob(scorer, &s)?));
            let errs = mistakes(scorer, &s)?;
            skeleton.push((r, 1.0 - errs.len() as f64 / s.len().max(1) as f64));
            skeleton_errors.extend(errs.into_iter().map(|(w, g)| (r, w, g)));
        }
        let mut shipped = Vec::new();
        for set in &self.shipped {
            let s = clean_set(std::slice::from_ref(set), 0.0, 128);
            let errs = mistakes(scorer, &s)?;
            shipped.push((
                set.name.clone(),
                1.0 - errs.len() as f64 / s.len().max(1) as f64,
                mean_prob(scorer, &s)?,
            ));
        }
        let v = &self.validation;
        let probs = scorer.softmax(&v.crops)?;
        let hits = probs
            .chunks(NUM_OUTPUTS)
            .zip(&v.labels)
            .filter(|(row, &l)| argmax(row) == l as usize)
            .count();
        Ok(Evaluation {
            heldout: right as f64 / total.max(1) as f64,
            heldout_per_font,
            heldout_errors,
            skeleton,
            skeleton_mean_prob,
            skeleton_errors,
            validation: hits as f64 / v.len().max(1) as f64,
            shipped,
        })
    }
}

/// The mean `readable_prob` of the right character over `s`.
fn mean_prob(scorer: &Scorer, s: &Samples) -> Result<f64, ScorerError> {
    let probs = scorer.softmax(&s.crops)?;
    let sum: f64 = probs
        .chunks(NUM_OUTPUTS)
        .zip(&s.labels)
        .map(|(row, &l)| readable_prob(row, class_char(l as usize)) as f64)
        .sum();
    Ok(sum / s.len().max(1) as f64)
}

fn argmax(row: &[f32]) -> usize {
    row.iter()
        .enumerate()
        .fold((0, f32::MIN), |b, (k, &p)| if p > b.1 { (k, p) } else { b })
        .0
}

/// (wanted, got) for every misclassified crop of `s`.
fn mistakes(scorer: &Scorer, s: &Samples) -> Result<Vec<(char, char)>, ScorerError> {
    let got = scorer.classify(&s.crops)?;
    Ok(s.labels
        .iter()
        .zip(got)
        .filter(|(&l, (g, _))| class_char(l as usize) != *g)
        .map(|(&l, (g, _))| (class_char(l as usize), g))
        .collect())
}

/// Loads the training fonts (with `shipped_faces` copies of each of
/// [`SHIPPED_EXTRA_FACES`]) and the skeleton font.
pub(crate) fn load_bank(
    font_dir: &Path,
    skeleton_font: &Path,
    shipped_faces: usize,
) -> Result<GlyphBank, ScorerError> {
    let mut fonts = load_fonts(font_dir, TRAIN_FONTS)?;
    if shipped_faces > 0 {
        let extra = load_shipped(&SHIPPED_EXTRA_FACES)?;
        for _ in 0..shipped_faces {
            fonts.extend(extra.iter().cloned());
        }
    }
    Ok(GlyphBank {
        fonts,
        skeleton: load_skeleton(skeleton_font)?,
    })
}

fn lr_at(cfg: &TrainConfig, step: usize) -> f64 {
    if step < cfg.warmup_steps {
        return cfg.lr * (step + 1) as f64 / cfg.warmup_steps as f64;
    }
    let t = (step - cfg.warmup_steps) as f64 / (cfg.steps - cfg.warmup_steps).max(1) as f64;
    cfg.lr * (0.02 + 0.98 * 0.5 * (1.0 + (std::f64::consts::PI * t.min(1.0)).cos()))
}

/// Trains the scorer as `config` says, saves the weights to `config.out`, and
/// measures the result.
pub fn train(config: &TrainConfig) -> Result<TrainReport, ScorerError> {
    let start = Instant::now();
    let say = |msg: String| {
        if !config.quiet {
            eprintln!("[train-scorer {:6.1}s] {msg}", start.elapsed().as_secs_f64());
        }
    };
    if config.batch_size == 0 || config.steps == 0 {
        return Err(ScorerError::Input("steps and batch_size must be positive".into()));
    }
    tch::set_num_threads(config.torch_threads.max(1));
    tch::manual_seed(config.seed as i64);
    let bank = Arc::new(load_bank(
        &config.font_dir,
        &config.skeleton_font,
        config.shipped_faces,
    )?);
    let eval_sets = EvalSets::new(&config.font_dir, &bank, &config.data)?;
    say(format!(
        "{} training fonts + skeleton; {} steps of {}",
        bank.fonts.len(),
        config.steps,
        config.batch_size
    ));

    let scorer = Scorer::untrained();
    let mut opt = nn::AdamW {
        wd: config.weight_decay,
        ..Default::default()
    }
    .build(scorer.var_store(), config.lr)?;

    // Batch generators: worker w makes batches w, w + T, w + 2T, ...
    let threads = config.data_threads.max(1);
    let (tx, rx) = sync_channel::<(usize, Samples)>(2 * threads);
    let mut workers = Vec::new();
    for w in 0..threads {
        let (tx, bank, data) = (tx.clone(), Arc::clone(&bank), config.data.clone());
        let (seed, steps, bs) = (config.seed, config.steps, config.batch_size);
        let worker = std::thread::Builder::new()
            .name(format!("telligram-train-data-{w}"))
            .spawn(move || {
                for i in (w..steps).step_by(threads) {
                    if tx
                        .send((i, dataset::batch(&bank, &data, seed, i as u64, bs)))
                        .is_err()
                    {
                        return;
                    }
                }
            })
            .map_err(|e| ScorerError::Io(format!("starting a data thread: {e}")))?;
        workers.push(worker);
    }
    drop(tx);

    let mut pending = BTreeMap::new();
    let (mut loss_sum, mut loss_n, mut final_loss) = (0.0, 0usize, f64::NAN);
    let side = CROP_PX as i64;
    for step in 0..config.steps {
        let batch = loop {
            if let Some(b) = pending.remove(&step) {
                break b;
            }
            let (i, b) = rx
                .recv()
                .map_err(|_| ScorerError::Input("batch generator stopped".into()))?;
            pending.insert(i, b);
        };
        let n = (batch.crops.len() / CROP_LEN) as i64;
        let xs = Tensor::f_from_slice(&batch.crops)?.f_reshape([n, 1, side, side])?;
        let ys = Tensor::f_from_slice(&batch.labels)?;
        opt.set_lr(lr_at(config, step));
        let logits = scorer.net().f_forward(&xs, true)?;
        let loss = logits.f_cross_entropy_loss(
            &ys,
            None::<Tensor>,
            Reduction::Mean,
            -100,
            config.label_smoothing,
        )?;
        opt.zero_grad();
        loss.f_backward()?;
        opt.step();
        let l = loss.f_double_value(&[])?;
        loss_sum += l;
        loss_n += 1;
        let last = step + 1 == config.steps;
        if (config.eval_every > 0 && (step + 1) % config.eval_every == 0) || last {
            final_loss = loss_sum / loss_n as f64;
            if !config.quiet && !last {
                let e = eval_sets.evaluate(&scorer)?;
                let sk: Vec<String> = e.skeleton.iter().map(|(r, a)| format!("r{r}:{:.3}", a)).collect();
                say(format!(
                    "step {:5} lr {:.5} loss {:.4} | val {:.4} | held-out {:.4} | skeleton {}",
                    step + 1,
                    lr_at(config, step),
                    final_loss,
                    e.validation,
                    e.heldout,
                    sk.join(" ")
                ));
            }
            loss_sum = 0.0;
            loss_n = 0;
        }
    }
    drop(rx);
    for w in workers {
        let _ = w.join();
    }
    scorer.save(&config.out)?;
    let weights_bytes = std::fs::metadata(&config.out).map(|m| m.len()).unwrap_or(0);
    let evaluation = eval_sets.evaluate(&scorer)?;
    say(format!(
        "done: loss {final_loss:.4}, val {:.4}, held-out {:.4}, weights {} bytes -> {}",
        evaluation.validation,
        evaluation.heldout,
        weights_bytes,
        config.out.display()
    ));
    Ok(TrainReport {
        steps: config.steps,
        seconds: start.elapsed().as_secs_f64(),
        final_loss,
        weights_bytes,
        train_fonts: bank.fonts.len(),
        evaluation,
    })
}

/// Measures saved weights on the held-out family, the skeleton font and the
/// validation set.
pub fn evaluate_weights(
    weights: &Path,
    font_dir: &Path,
    skeleton_font: &Path,
) -> Result<Evaluation, ScorerError> {
    let scorer = Scorer::load(weights)?;
    let bank = load_bank(font_dir, skeleton_font, 0)?;
    EvalSets::new(font_dir, &bank, &DataConfig::default())?.evaluate(&scorer)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_few_steps_run_and_save() {
        let dir = std::env::temp_dir().join(format!("scorer-train-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp dir");
        let cfg = TrainConfig {
            out: dir.join("w.safetensors"),
            steps: 3,
            batch_size: 16,
            eval_every: 0,
            torch_threads: 1,
            quiet: true,
            ..Default::default()
        };
        let report = train(&cfg).expect("train");
        assert_eq!(report.steps, 3);
        assert!(report.final_loss.is_finite());
        Scorer::load(&cfg.out).expect("reload");
        let _ = std::fs::remove_dir_all(&dir);
        let bad = TrainConfig { steps: 0, ..cfg };
        assert!(train(&bad).is_err());
    }
}

//! `telligram train-scorer`: trains the readability scorer (README, "Readability
//! scorer") and `--eval` measures saved weights on held-out fonts.

use std::path::PathBuf;

use anyhow::Result;

use telligram::{evaluate_weights, TrainConfig};

#[derive(clap::Args)]
pub struct TrainArgs {
    /// Where to write the weights.
    #[arg(long, default_value = telligram::DEFAULT_WEIGHTS)]
    pub out: PathBuf,
    /// Only evaluate these weights (held-out fonts and the skeleton font).
    #[arg(long)]
    pub eval: Option<PathBuf>,
    #[arg(long, default_value_t = 3000)]
    pub steps: usize,
    #[arg(long, default_value_t = 128)]
    pub batch: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// libtorch threads.
    #[arg(long, default_value_t = 1)]
    pub threads: i32,
    /// Where the Debian font packages put their files.
    #[arg(long, default_value = "/usr/share/fonts")]
    pub font_dir: PathBuf,
    /// Copies of each shipped face the Debian training fonts lack (League
    /// Spartan Black, Dancing Script) among the training fonts: 0 for the
    /// skeleton font's weights, 4 for the outline fonts'
    /// (`--out assets/scorer_outline.safetensors`).
    #[arg(long, default_value_t = 0)]
    pub shipped_faces: usize,
    #[arg(long)]
    pub quiet: bool,
}

pub fn train_scorer(args: &TrainArgs) -> Result<()> {
    let cfg = TrainConfig {
        out: args.out.clone(),
        font_dir: args.font_dir.clone(),
        seed: args.seed,
        steps: args.steps,
        batch_size: args.batch,
        torch_threads: args.threads,
        quiet: args.quiet,
        shipped_faces: args.shipped_faces,
        ..TrainConfig::default()
    };
    let json = match &args.eval {
        Some(w) => {
            tch::set_num_threads(cfg.torch_threads.max(1));
            serde_json::to_string_pretty(&evaluate_weights(w, &cfg.font_dir, &cfg.skeleton_font)?)?
        }
        None => serde_json::to_string_pretty(&telligram::train_scorer(&cfg)?)?,
    };
    println!("{json}");
    Ok(())
}

//! `telligram generate`: Stage 1 (and Stage 2, once realised) headless.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use telligram::params::Params;
use telligram::pipeline::{self, Pipeline};
use telligram::project::Project;

use super::GenerateArgs;

/// What `report.json` holds.
#[derive(Serialize)]
pub struct Report {
    pub text: String,
    pub prompt: String,
    pub seed: u64,
    pub prior: String,
    pub params: Params,
    pub timings: ReportTimings,
    pub iou_initial: f64,
    pub iou_final: f64,
    pub letters: Vec<ReportLetter>,
    /// Largest letter area over the letters' total (paper Tables 3–4).
    pub max_region_ratio: f64,
    /// Variance of the letters' area ratios.
    pub region_variance: f64,
    pub warnings: Vec<String>,
}

#[derive(Serialize)]
pub struct ReportTimings {
    pub stage1_ms: f64,
    pub ms_per_iteration: f64,
    pub iterations: usize,
}

#[derive(Serialize)]
pub struct ReportLetter {
    pub index: usize,
    pub ch: char,
    pub area_ratio: f64,
}

/// Checks early that results can be written, before minutes of work.
pub fn ensure_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let probe = dir.join(".telligram-write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("cannot write to the output folder {}", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

pub fn generate(args: &GenerateArgs) -> Result<()> {
    let text = args.text.replace("\\n", "\n");
    let prompt = match (&args.prompt, &args.silhouette) {
        (Some(p), _) => p.clone(),
        (None, Some(f)) => f.display().to_string(),
        (None, None) => anyhow::bail!("give a --prompt (for example --prompt camel) or a --silhouette file"),
    };
    let params = args.run.params()?;
    let mut run = Pipeline::new(&text, &prompt, params.clone(), args.run.seed)?;
    ensure_writable(&args.out_dir)?;

    let res = params.stage1.resolution;
    let initial = run.stage1.occupancy_at(0, res)?;
    let iou_initial = run.best_iou(&initial);

    let steps = params.stage1.steps;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(steps as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("stage 1 {bar:30} {pos}/{len} {msg} [{elapsed_precise}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    while !run.stage1.is_done() {
        run.stage1.step()?;
        let it = run.stage1.state().iteration;
        if it % 5 == 0 || it == steps {
            let snap = run.stage1.snapshot();
            let rate = it as f64 / start.elapsed().as_secs_f64().max(1e-9);
            bar.set_position(it as u64);
            bar.set_message(format!("loss {:.4} {:.0} it/s", snap.losses.total, rate));
        }
    }
    bar.finish_and_clear();
    let stage1_ms = start.elapsed().as_secs_f64() * 1e3;

    let out = &args.out_dir;
    let size = params.stage2.output_size;
    let occ_hi = run.stage1.occupancy_at(0, size)?;
    pipeline::write_mask_png(&out.join("occupancy.png"), &occ_hi, size, size)?;
    let occ = run.stage1.occupancy_at(0, res)?;
    let snap = run.stage1.snapshot();
    let shares: Vec<f64> = snap.particles[0]
        .letters
        .iter()
        .map(|l| l.area_share as f64)
        .collect();
    let n = shares.len().max(1) as f64;
    let mean = shares.iter().sum::<f64>() / n;
    let report = Report {
        text: text.clone(),
        prompt: prompt.clone(),
        seed: args.run.seed,
        prior: run.stage1.prior_name(),
        params: params.clone(),
        timings: ReportTimings {
            stage1_ms,
            ms_per_iteration: stage1_ms / steps.max(1) as f64,
            iterations: steps,
        },
        iou_initial,
        iou_final: run.best_iou(&occ),
        letters: snap.particles[0]
            .letters
            .iter()
            .enumerate()
            .map(|(i, l)| ReportLetter {
                index: i,
                ch: l.ch,
                area_ratio: l.area_share as f64,
            })
            .collect(),
        max_region_ratio: shares.iter().copied().fold(0.0, f64::max),
        region_variance: shares.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n,
        warnings: Vec::new(),
    };
    pipeline::write_json(&out.join("report.json"), &report)?;
    let mut project = Project::new(&text, &prompt, args.run.seed, params);
    project.state = Some(run.stage1.state().clone());
    project.save(&out.join("project.json"))?;
    if !args.quiet {
        eprintln!(
            "wrote {} (IoU with the prompt's silhouette {:.2} -> {:.2}, {:.1} ms per iteration)",
            out.display(),
            report.iou_initial,
            report.iou_final,
            report.timings.ms_per_iteration
        );
    }
    Ok(())
}

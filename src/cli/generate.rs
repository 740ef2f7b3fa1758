//! `telligram generate` and `telligram realize`: one job, with a progress bar.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};

use telligram::{ProjectFile, Run, Silhouette};

use super::{scorer, GenerateArgs};

/// A progress bar for Stage 1 (hidden with --quiet or when stderr is not a terminal).
pub fn stage1_bar(steps: usize, quiet: bool) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(steps as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("stage 1 {bar:30} {pos}/{len} {msg} [{elapsed_precise}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

pub fn generate(args: &GenerateArgs) -> Result<()> {
    let text = args.text.replace("\\n", "\n");
    let silhouette = match (&args.prompt, &args.silhouette) {
        (Some(p), _) => Silhouette::from_typed(p),
        (None, Some(f)) => Silhouette::File(f.clone()),
        (None, None) => anyhow::bail!("give a --prompt (for example --prompt camel) or a --silhouette file"),
    };
    if let Silhouette::Prompt(p) = &silhouette {
        print_resolution(p, args.quiet);
    }
    let run = Run {
        text,
        silhouette,
        seed: args.run.seed(),
        params: args.run.params()?,
        ..Run::default()
    };
    let scorer = scorer(&run.params.layout.font)?;
    let bar = stage1_bar(run.params.stage1.steps, args.quiet);
    let start = Instant::now();
    let report = telligram::run_job(
        &run,
        args.stage1_only,
        &args.out_dir,
        scorer.as_ref(),
        &mut |s1| {
            let it = s1.state().iteration;
            if it % 5 == 0 || s1.is_done() {
                let snap = s1.snapshot();
                bar.set_position(it as u64);
                bar.set_message(format!(
                    "loss {:.4} {:.0} it/s",
                    snap.losses.total,
                    it as f64 / start.elapsed().as_secs_f64().max(1e-9)
                ));
            }
            if s1.is_done() {
                bar.set_message("stage 2…");
            }
        },
    )?;
    bar.finish_and_clear();
    print_summary(&args.out_dir, &report, args.quiet);
    Ok(())
}

/// Says which library word a prompt the library does not name went to.
fn print_resolution(prompt: &str, quiet: bool) {
    let Ok(lib) = telligram::Library::embedded() else {
        return;
    };
    if let Ok(telligram::SilhouetteSource::Library(m)) = telligram::SilhouetteSource::from_prompt(lib, prompt)
    {
        if let (Some(line), false) = (m.resolution(), quiet) {
            eprintln!("prompt: {line}");
        }
    }
}

fn print_summary(dir: &std::path::Path, r: &telligram::Report, quiet: bool) {
    if quiet {
        return;
    }
    eprintln!(
        "wrote {}: IoU with the prompt's silhouette {} -> {}; stage 1 {:.1} ms/iteration; stage 2 {:.0} ms",
        dir.display(),
        telligram::fmt_iou(r.iou_initial),
        telligram::fmt_iou(r.iou_final),
        r.timings.ms_per_iteration,
        r.timings.stage2_ms
    );
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
}

#[derive(clap::Args)]
pub struct RealizeArgs {
    /// A project.json written by `generate` (or saved by the app).
    pub project: PathBuf,
    /// Where to write the results (default: the project's folder). The project
    /// file itself is never written; a folder holding another project.json is refused.
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    #[arg(long)]
    pub quiet: bool,
}

pub fn realize(args: &RealizeArgs) -> Result<()> {
    let project = ProjectFile::load(&args.project)?;
    let dir = args
        .out_dir
        .clone()
        .unwrap_or_else(|| args.project.parent().map(|p| p.to_path_buf()).unwrap_or_default());
    let scorer = scorer(&project.project.run.params.layout.font)?;
    let report = telligram::realize_project(&project, Some(&args.project), &dir, scorer.as_ref())?;
    print_summary(&dir, &report, args.quiet);
    Ok(())
}

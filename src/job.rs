//! One headless job end to end, as `generate`, `realize` and `batch` run it:
//! Stage 1 from a [`Run`] (or a saved state, without a prior), then Stage 2 and
//! export, all files into one folder. Stage 2 and the files are the app's too:
//! [`Arrangement::from_run`], [`realize::realize`] and [`crate::export`]'s
//! writers are the one way a saved state becomes a calligram and files.

use std::path::Path;
use std::time::Instant;

use crate::budget;
use crate::error::{Error, Result};
use crate::export;
use crate::figure;
use crate::library::Mask;
use crate::pipeline;
use crate::pipeline::Pipeline;
use crate::project::{Project, ProjectFile};
use crate::readability::Readability;
use crate::realize::{self, Calligram};
use crate::report::{mean_variance, Report, ReportLetter, ReportTimings};
use crate::run::Run;
use crate::stage1::{Arrangement, Stage1};
use crate::stage2;

pub(crate) mod folder;
mod variants;
use folder::Staging;
pub use variants::{export_variants, variant_folder, CONTACT_SHEET};

/// Builds the run, makes `dir`'s staging folder (so an unwritable folder
/// fails before minutes of work), and measures the initial IoU.
fn prepare(run: &Run, stage1_only: bool, dir: &Path) -> Result<(Pipeline, Staging, Option<f64>)> {
    // Stage 1 and Stage 2 checked against the memory free before anything
    // runs (the prior's own part as it is built).
    let letters = run.text.chars().filter(|c| !c.is_whitespace()).count();
    let mut parts = vec![budget::stage1(&run.params, letters)];
    if !stage1_only {
        parts.push(budget::stage2(&run.params, letters));
    }
    budget::check(&parts)?;
    let p = Pipeline::from_run(run.clone())?;
    let staging = Staging::new(dir)?;
    let initial = p.stage1.occupancy_at(0, run.params.stage1.resolution);
    let iou = p.best_iou(&initial);
    Ok((p, staging, iou))
}

/// Runs Stage 1 to its end (calling `progress` after each iteration), then
/// Stage 2 unless `stage1_only`, writing every file of docs/DESIGN.md §5 into `dir`
/// (replacing whatever an earlier job wrote there, see `folder`).
pub fn run(
    run: &Run,
    stage1_only: bool,
    dir: &Path,
    scorer: &dyn Readability,
    progress: &mut dyn FnMut(&Stage1),
) -> Result<Report> {
    let (mut p, staging, iou_initial) = prepare(run, stage1_only, dir)?;
    let start = Instant::now();
    while !p.stage1.is_done() {
        p.stage1.step()?;
        progress(&p.stage1);
    }
    let stage1_ms = start.elapsed().as_secs_f64() * 1e3;
    let arrangement = p.stage1.arrangement();
    let last = arrangement.occupancy_at(0, run.params.stage1.resolution);
    let done = Stage1Done {
        iou_final: p.best_iou(&last),
        silhouettes: p.silhouettes.clone(),
        arrangement,
        prior: p.stage1.prior_name(),
        iou_initial,
        stage1_ms,
        saves_project: true,
    };
    let report = finish(&done, run, stage1_only, staging.path(), scorer)?;
    staging.commit(false)?;
    Ok(report)
}

/// Realises a saved project's Stage 1 state into `dir`. Stage 1 does not run,
/// no prior is built and the silhouette library is never read: Stage 2 starts
/// from the project's plain data, and the final IoU reported is the one the
/// job that saved the state measured (`None` when the project has none, e.g.
/// one saved by the app). A project whose silhouette file is gone realises.
///
/// No project file is written: the folder gets the calligram's files and
/// `report.json`. `input` is the file the project was read from; a
/// `project.json` in `dir` that is not that file (another run's) is refused
/// up front, since the folder would then hold two runs.
pub fn realize_project(
    file: &ProjectFile,
    input: Option<&Path>,
    dir: &Path,
    scorer: &dyn Readability,
) -> Result<Report> {
    let project = &file.project;
    let state = project.state.clone().ok_or_else(|| {
        Error::Project("the project has no Stage 1 state to realise; run generate first".into())
    })?;
    let run = &project.run;
    let arrangement = Arrangement::from_run(run, state)?;
    let existing = dir.join(folder::PROJECT);
    if existing.exists() {
        let same = match (input.and_then(|p| p.canonicalize().ok()), existing.canonicalize()) {
            (Some(a), Ok(b)) => a == b,
            _ => false,
        };
        if !same {
            return Err(Error::Project(format!(
                "{} holds another project; realise into a folder of its own (--out-dir) so its files stay one run's",
                existing.display()
            )));
        }
    }
    let staging = Staging::new(dir)?;
    let done = Stage1Done {
        arrangement,
        prior: "none: Stage 2 from the saved Stage 1 state".into(),
        iou_final: file.iou,
        silhouettes: Vec::new(),
        iou_initial: None,
        stage1_ms: 0.0,
        saves_project: false,
    };
    let report = finish(&done, run, false, staging.path(), scorer)?;
    staging.commit(true)?;
    Ok(report)
}

/// What a job knows once Stage 1 is over.
struct Stage1Done {
    arrangement: Arrangement,
    prior: String,
    /// Best IoU with the prompt's silhouettes before and after Stage 1.
    iou_initial: Option<f64>,
    iou_final: Option<f64>,
    /// The prompt's silhouettes at the semantic resolution (empty: not measured).
    silhouettes: Vec<Mask>,
    stage1_ms: f64,
    /// Whether the job writes `project.json` (not `realize`, whose input it is).
    saves_project: bool,
}

/// Stage 2 (unless `stage1_only`) and every file of docs/DESIGN.md §5 into the
/// staging folder `dir`; the project only for a job that ran Stage 1
/// (`done.saves_project`), the report last.
fn finish(
    done: &Stage1Done,
    run: &Run,
    stage1_only: bool,
    dir: &Path,
    scorer: &dyn Readability,
) -> Result<Report> {
    let a = &done.arrangement;
    let mut report = stage1_report(done, run);
    if stage1_only {
        let size = run.params.stage2.output_size;
        let occupied = stage2::occupied(&a.occupancy_at(0, size));
        export::write_mask_png(&dir.join("occupancy.png"), &occupied, size, size)?;
    } else {
        // The same Stage 2 and the same files as the app's Realize and Export.
        let c = realize::realize(a, scorer)?;
        export::write_all(&c, &run.params.export, &run.title(), dir)?;
        add_stage2(&mut report, &c);
        let ink = c.ink();
        report.calligram_coverage = Some(c.coverage(&ink));
        if !done.silhouettes.is_empty() {
            let res = run.params.stage1.resolution;
            let seen = figure::ink_at(&ink, c.size, res);
            report.calligram_iou = Some(pipeline::best_iou(&done.silhouettes, &seen.data));
        }
    }
    if done.saves_project {
        save_project(done, run, dir)?;
    }
    export::write_json(&dir.join(folder::REPORT), &report)?;
    Ok(report)
}

/// The run with the state it ended in, as `project.json`.
fn save_project(done: &Stage1Done, run: &Run, dir: &Path) -> Result<()> {
    let file = ProjectFile {
        project: Project::ended(run.clone(), done.arrangement.state().clone()),
        iou: done.iou_final,
    };
    file.save(&dir.join(folder::PROJECT))
}

/// The report as Stage 1 leaves it: region ratios are the letters' area shares.
fn stage1_report(done: &Stage1Done, run: &Run) -> Report {
    let a = &done.arrangement;
    let shares = a.area_shares(0);
    let iterations = a.state().iteration;
    Report {
        text: run.text.clone(),
        prompt: run.silhouette.typed(),
        seed: run.seed,
        prior: done.prior.clone(),
        params: run.params.clone(),
        timings: ReportTimings {
            stage1_ms: done.stage1_ms,
            ms_per_iteration: if done.stage1_ms > 0.0 {
                done.stage1_ms / iterations.max(1) as f64
            } else {
                0.0
            },
            iterations,
            stage2_ms: 0.0,
        },
        iou_initial: done.iou_initial,
        iou_final: done.iou_final,
        calligram_iou: None,
        calligram_coverage: None,
        letters: a
            .letters()
            .iter()
            .zip(&shares)
            .enumerate()
            .map(|(i, (l, share))| ReportLetter {
                index: i,
                ch: l.ch,
                stage1_area_ratio: *share,
                ..Default::default()
            })
            .collect(),
        max_region_ratio: shares.iter().copied().fold(0.0, f64::max),
        region_variance: mean_variance(&shares).1,
        warnings: Vec::new(),
        realized: false,
    }
}

/// What Stage 2 measured, per letter and for the word.
fn add_stage2(report: &mut Report, c: &Calligram) {
    report.realized = true;
    report.timings.stage2_ms = c.stage2_ms;
    report.max_region_ratio = c.output.max_region_ratio as f64;
    report.region_variance = c.output.region_variance as f64;
    for (r, l) in report.letters.iter_mut().zip(&c.output.letters) {
        r.area_ratio = l.area_ratio as f64;
        r.radius = l.radius as f64;
        r.readability = l.readability as f64;
        r.fill = l.fill as f64;
        let g = l.glyph.cropped();
        if g.area() > 0 {
            let (w, h) = (c.output.width.max(1) as f64, c.output.height.max(1) as f64);
            r.bbox = [
                g.x0 as f64 / w,
                g.y0 as f64 / h,
                (g.x0 + g.width) as f64 / w,
                (g.y0 + g.height) as f64 / h,
            ];
        }
        r.warnings = l.warnings.clone();
        for w in &l.warnings {
            report
                .warnings
                .push(format!("letter {} '{}': {w}", r.index, r.ch));
        }
    }
}

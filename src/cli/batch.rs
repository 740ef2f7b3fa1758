//! `telligram batch jobs.jsonl --out-dir DIR`: many jobs, one folder each,
//! resumable, spread over machines by shards (Slurm arrays, Kubernetes indexed Jobs).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Deserialize;

use telligram::{Params, Report, Run, Silhouette};

use super::scorer;

#[derive(clap::Args)]
pub struct BatchArgs {
    /// One JSON object per line: {"text": ..., "prompt": ..., "seed": 0, "params": {...},
    /// "preset": "Legible", "controls": {"figure": 0.8, "fill": 0.3, "weight": 0.5}, "name": ...}.
    pub jobs: PathBuf,
    #[arg(long)]
    pub out_dir: PathBuf,
    /// This machine's share, "I/N" (0-based I). Defaults from SLURM_ARRAY_TASK_ID and
    /// SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX with TELLIGRAM_SHARDS; else 0/1.
    #[arg(long)]
    pub shard: Option<String>,
    /// Stop every job after Stage 1.
    #[arg(long)]
    pub stage1_only: bool,
}

/// One line of the jobs file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobLine {
    text: String,
    prompt: String,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    params: Option<Params>,
    /// The designer's controls, each optional, applied after `params` (as
    /// `generate`'s `--figure`, `--fill`, `--weight`; the seed is `seed`).
    #[serde(default)]
    controls: Option<ControlValues>,
    /// A shipped preset's Figure, Fill and Weight, applied after `params`
    /// and before `controls`.
    #[serde(default)]
    preset: Option<String>,
    /// Folder name; default `job-NNNNN` by line number.
    #[serde(default)]
    name: Option<String>,
}

/// A jobs line's `"controls"`: the ones given are applied.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ControlValues {
    figure: Option<f64>,
    fill: Option<f64>,
    weight: Option<f64>,
}

impl ControlValues {
    /// Writes the given controls into `p`; a value outside [0, 1] is an
    /// error naming it.
    fn apply(&self, p: &mut Params) -> Result<()> {
        super::apply_controls(
            [self.figure, self.fill, self.weight],
            |c| format!("controls.{}", c.name()),
            p,
        )
    }
}

/// (index, count) of this shard.
pub fn shard_from(arg: Option<&str>, env: &dyn Fn(&str) -> Option<String>) -> Result<(usize, usize)> {
    let parse = |s: &str, what: &str| -> Result<usize> {
        s.trim()
            .parse::<usize>()
            .with_context(|| format!("{what} must be a number, got \"{s}\""))
    };
    let (i, n) = if let Some(s) = arg {
        let (i, n) = s
            .split_once('/')
            .with_context(|| format!("--shard must look like I/N (for example 0/4), got \"{s}\""))?;
        (parse(i, "the shard index")?, parse(n, "the shard count")?)
    } else if let (Some(id), Some(count)) = (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT")) {
        let min = env("SLURM_ARRAY_TASK_MIN")
            .map(|m| parse(&m, "SLURM_ARRAY_TASK_MIN"))
            .transpose()?
            .unwrap_or(0);
        (
            parse(&id, "SLURM_ARRAY_TASK_ID")?.saturating_sub(min),
            parse(&count, "SLURM_ARRAY_TASK_COUNT")?,
        )
    } else if let Some(idx) = env("JOB_COMPLETION_INDEX") {
        let n = env("TELLIGRAM_SHARDS")
            .context("JOB_COMPLETION_INDEX is set but TELLIGRAM_SHARDS (the Job's completions) is not")?;
        (
            parse(&idx, "JOB_COMPLETION_INDEX")?,
            parse(&n, "TELLIGRAM_SHARDS")?,
        )
    } else {
        (0, 1)
    };
    if n == 0 || i >= n {
        bail!("shard {i}/{n} is out of range: the index must be below the count");
    }
    Ok((i, n))
}

/// A job's folder: its `name`, or `job-NNNNN` by its index among the jobs.
fn folder_name(index: usize, name: Option<&str>) -> Result<String> {
    match name {
        Some(n)
            if !n.is_empty()
                && n.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
                && !n.starts_with('.') =>
        {
            Ok(n.to_owned())
        }
        Some(n) => bail!("the name \"{n}\" may only use letters, digits, '-', '_' and '.'"),
        None => Ok(format!("job-{index:05}")),
    }
}

/// One job: its index, folder, line and params.
pub type Job = (usize, String, JobLine, Params);

/// Parses and checks every line of a jobs file (`file` names it in errors)
/// before any work: a typo on line 900 should not surface after hours, nor
/// two jobs that share a folder.
pub fn parse_jobs(text: &str, file: &Path) -> Result<Vec<Job>> {
    let mut jobs = Vec::new();
    let mut folders = std::collections::HashMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let j: JobLine =
            serde_json::from_str(line).with_context(|| format!("{} line {}", file.display(), i + 1))?;
        let mut params = j.params.clone().unwrap_or_default();
        let at = || format!("{} line {}", file.display(), i + 1);
        if let Some(name) = &j.preset {
            super::apply_preset(name, &mut params).with_context(at)?;
        }
        if let Some(c) = &j.controls {
            c.apply(&mut params).with_context(at)?;
        }
        params.validate().with_context(at)?;
        let folder = folder_name(jobs.len(), j.name.as_deref())
            .with_context(|| format!("{} line {}", file.display(), i + 1))?;
        // One folder per job: a second job into the same folder would read as
        // finished. Compared without case, as some file systems do.
        if let Some(first) = folders.insert(folder.to_ascii_lowercase(), i + 1) {
            bail!(
                "{}: lines {first} and {} both write the folder \"{folder}\"; give each line its own \"name\"",
                file.display(),
                i + 1
            );
        }
        jobs.push((jobs.len(), folder, j, params));
    }
    Ok(jobs)
}

pub fn batch(args: &BatchArgs) -> Result<()> {
    let (shard, shards) = shard_from(args.shard.as_deref(), &|k| std::env::var(k).ok())?;
    let text = telligram::read_text_capped(&args.jobs, telligram::MAX_BATCH_BYTES, "a jobs file")
        .with_context(|| format!("cannot read {}", args.jobs.display()))?;
    let jobs = parse_jobs(&text, &args.jobs)?;
    // One scorer per font's weights, loaded when a job first needs it.
    let (mut hershey, mut outline) = (None, None);
    let mine: Vec<_> = jobs.iter().filter(|(i, ..)| i % shards == shard).collect();
    let (mut done, mut skipped, mut failed) = (0, 0, 0);
    for (i, folder, j, params) in mine {
        let dir = args.out_dir.join(folder);
        if telligram::job_is_finished(&dir) {
            skipped += 1;
            continue;
        }
        let run = Run {
            text: j.text.clone(),
            silhouette: Silhouette::from_typed(&j.prompt),
            seed: j.seed,
            params: params.clone(),
            ..Run::default()
        };
        let slot = if telligram::is_hershey(&params.layout.font) {
            &mut hershey
        } else {
            &mut outline
        };
        let scorer = match slot {
            Some(s) => s,
            None => slot.insert(scorer(&params.layout.font)?),
        };
        match telligram::run_job(&run, args.stage1_only, &dir, scorer.as_ref(), &mut |_| {}) {
            Ok(_) => {
                done += 1;
                eprintln!("[shard {shard}/{shards}] job {i} ({folder}) done");
            }
            Err(e) => {
                failed += 1;
                eprintln!("[shard {shard}/{shards}] job {i} ({folder}) failed: {e}");
            }
        }
    }
    write_summary(&args.out_dir, jobs.iter().map(|(_, f, ..)| f.as_str()))?;
    eprintln!(
        "shard {shard}/{shards}: {done} done, {skipped} already finished, {failed} failed; summary in {}",
        args.out_dir.join("summary.csv").display()
    );
    if failed > 0 {
        bail!("{failed} job(s) failed");
    }
    Ok(())
}

/// `summary.csv`: the report fields of every finished job folder, rewritten atomically.
fn write_summary<'a>(dir: &Path, folders: impl Iterator<Item = &'a str>) -> Result<()> {
    let mut out = String::from("folder,text,prompt,seed,iou_initial,iou_final,max_region_ratio,region_variance,stage1_ms,ms_per_iteration,stage2_ms,warnings\n");
    for f in folders {
        let p = dir.join(f).join("report.json");
        let Ok(s) = std::fs::read_to_string(&p) else {
            continue;
        };
        let Ok(r) = serde_json::from_str::<Report>(&s) else {
            continue;
        };
        let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\"").replace('\n', "\\n"));
        out.push_str(&format!(
            "{},{},{},{},{},{},{:.4},{:.6},{:.1},{:.3},{:.1},{}\n",
            q(f),
            q(&r.text),
            q(&r.prompt),
            r.seed,
            r.iou_initial.map_or_else(String::new, |v| format!("{v:.4}")),
            r.iou_final.map_or_else(String::new, |v| format!("{v:.4}")),
            r.max_region_ratio,
            r.region_variance,
            r.timings.stage1_ms,
            r.timings.ms_per_iteration,
            r.timings.stage2_ms,
            r.warnings.len()
        ));
    }
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".summary.csv.{}", std::process::id()));
    std::fs::write(&tmp, out)?;
    std::fs::rename(&tmp, dir.join("summary.csv"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_come_from_flags_or_the_scheduler() {
        let none = |_: &str| None;
        assert_eq!(shard_from(Some("1/3"), &none).unwrap(), (1, 3));
        assert!(shard_from(Some("3/3"), &none).is_err());
        assert!(shard_from(Some("x"), &none).is_err());
        assert_eq!(shard_from(None, &none).unwrap(), (0, 1));
        let slurm = |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some("5".into()),
            "SLURM_ARRAY_TASK_COUNT" => Some("4".into()),
            "SLURM_ARRAY_TASK_MIN" => Some("3".into()),
            _ => None,
        };
        assert_eq!(shard_from(None, &slurm).unwrap(), (2, 4));
        let k8s = |k: &str| match k {
            "JOB_COMPLETION_INDEX" => Some("1".into()),
            "TELLIGRAM_SHARDS" => Some("2".into()),
            _ => None,
        };
        assert_eq!(shard_from(None, &k8s).unwrap(), (1, 2));
    }

    #[test]
    fn a_jobs_line_takes_controls_and_names_a_bad_one() {
        let f = Path::new("jobs.jsonl");
        let jobs = parse_jobs(
            r#"{"text": "ox", "prompt": "ox", "params": {"stage2": {"fill": 0.9}}, "controls": {"figure": 1}}"#,
            f,
        )
        .unwrap();
        let p = &jobs[0].3;
        assert_eq!(p.stage1.lambda_read, 0.0);
        assert_eq!(p.stage2.fill, 0.9, "a control not given leaves the params alone");
        let Err(e) = parse_jobs(r#"{"text": "ox", "prompt": "ox", "controls": {"fill": 2}}"#, f) else {
            panic!("fill 2 was taken");
        };
        let m = format!("{e:#}");
        assert!(
            m.contains("jobs.jsonl line 1") && m.contains("controls.fill: must be between 0 and 1, got 2"),
            "{m}"
        );
        assert!(parse_jobs(r#"{"text": "ox", "prompt": "ox", "controls": {"fil": 0.2}}"#, f).is_err());
    }
}

//! `figure-rank`: where finished jobs' final calligrams and occupancies rank
//! among every name of the silhouette library by shape ([`telligram::Ranker`]).
//! An evaluation for `scripts/eval.py`; the pipeline never calls it.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::json;
use telligram::{ink_at, Library, Rank, Ranker, Report};

/// The semantic resolution shapes are seen at before ranking (Stage 1's default).
const SEEN_AT: usize = 96;

/// A dark-on-white PNG's ink (luminance below one half), as a mask seen at [`SEEN_AT`].
fn png_shape(path: &Path) -> Result<telligram::Mask> {
    let img = image::open(path)
        .with_context(|| format!("reading {}", path.display()))?
        .to_luma_alpha8();
    let (w, h) = img.dimensions();
    if w != h || w == 0 {
        bail!("{}: {w}×{h} px, expected a non-empty square", path.display());
    }
    let ink: Vec<bool> = img.pixels().map(|p| p.0[1] > 127 && p.0[0] < 128).collect();
    Ok(ink_at(&ink, w as usize, SEEN_AT))
}

fn rank_json(r: Option<Rank>) -> serde_json::Value {
    match r {
        Some(r) => json!({
            "rank": r.rank, "of": r.of, "iou": r.iou,
            "best_name": r.best_name, "best_iou": r.best_iou,
        }),
        None => serde_json::Value::Null,
    }
}

/// Prints one JSON line per folder: its prompt and the ranks of
/// `calligram.png` and `occupancy.png` (`null` where a file is missing or
/// the prompt is not a library prompt).
pub fn figure_rank(dirs: &[PathBuf]) -> Result<()> {
    let lib = Library::embedded()?;
    eprintln!(
        "figure-rank: normalising {} library silhouettes",
        lib.records().len()
    );
    let ranker = Ranker::new(lib)?;
    for dir in dirs {
        let report_path = dir.join("report.json");
        let text = std::fs::read_to_string(&report_path)
            .with_context(|| format!("reading {}", report_path.display()))?;
        let report: Report =
            serde_json::from_str(&text).with_context(|| format!("parsing {}", report_path.display()))?;
        let rank = |file: &str| -> Result<serde_json::Value> {
            let path = dir.join(file);
            if !path.exists() {
                return Ok(serde_json::Value::Null);
            }
            Ok(rank_json(ranker.rank(&report.prompt, &png_shape(&path)?)))
        };
        let line = json!({
            "dir": dir.display().to_string(),
            "prompt": report.prompt,
            "calligram": rank("calligram.png")?,
            "occupancy": rank("occupancy.png")?,
        });
        println!("{line}");
    }
    Ok(())
}

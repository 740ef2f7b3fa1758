//! `report.json`: what a run did and measured (docs/DESIGN.md §5; paper Tables 3–4).

use serde::{Deserialize, Serialize};

use crate::params::Params;

/// The report of one `generate`, `realize` or batch job.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Report {
    /// The text, as typed.
    pub text: String,
    /// The silhouette as typed: a library prompt or a file's path.
    pub prompt: String,
    /// The run's seed.
    pub seed: u64,
    /// The prior that guided Stage 1, by name (`realize`: none).
    pub prior: String,
    /// The settings of the run.
    pub params: Params,
    /// How long the stages took.
    pub timings: ReportTimings,
    /// Best IoU of the Stage 1 occupancy with the prompt's silhouettes, before
    /// and after Stage 1 (semantic resolution). `realize` never reads the
    /// library: it has no `iou_initial`, and its `iou_final` is the one the
    /// project saved (`None` when the project has none).
    pub iou_initial: Option<f64>,
    /// The same IoU after Stage 1.
    pub iou_final: Option<f64>,
    /// The final calligram's figure: its ink averaged down to the semantic
    /// resolution (`figure::ink_at`, the calligram seen from afar), best IoU
    /// with the prompt's silhouettes. `None` without Stage 2 or without
    /// silhouettes (`realize` never reads the library).
    #[serde(default)]
    pub calligram_iou: Option<f64>,
    /// The share of the Stage 1 occupancy the final calligram's ink covers.
    #[serde(default)]
    pub calligram_coverage: Option<f64>,
    /// Each letter, in reading order.
    pub letters: Vec<ReportLetter>,
    /// Largest letter region over the occupancy (Stage 2), or over the letters'
    /// total area when Stage 2 did not run.
    pub max_region_ratio: f64,
    /// Variance of the letters' region ratios.
    pub region_variance: f64,
    /// Stage 2's warnings, each naming its letter.
    pub warnings: Vec<String>,
    /// Whether Stage 2 ran.
    pub realized: bool,
}

/// How long a job's stages took, milliseconds.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ReportTimings {
    /// Stage 1, whole (0 for `realize`).
    pub stage1_ms: f64,
    /// Stage 1 over its iterations (0 for `realize`).
    pub ms_per_iteration: f64,
    /// Stage 1's iterations done.
    pub iterations: usize,
    /// Stage 2 (0 when it did not run).
    pub stage2_ms: f64,
}

/// One letter of a [`Report`].
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ReportLetter {
    /// Its index in reading order.
    pub index: usize,
    /// The letter.
    pub ch: char,
    /// Stage 1: the letter's share of the letters' rendered area.
    pub stage1_area_ratio: f64,
    /// Stage 2: the glyph's share of all glyph area.
    pub area_ratio: f64,
    /// Stage 2: the chosen fill radius, output pixels.
    pub radius: f64,
    /// Stage 2: the readability score of the chosen glyph.
    pub readability: f64,
    /// Stage 2: how far the glyph fills its region (0: the thin stroke).
    #[serde(default)]
    pub fill: f64,
    /// Stage 2: the glyph's ink box in the calligram, `[left, top, right,
    /// bottom]` as fractions of the image's width and height (all 0 before
    /// Stage 2 or for an empty glyph).
    #[serde(default)]
    pub bbox: [f64; 4],
    /// Stage 2's warnings about this letter.
    pub warnings: Vec<String>,
}

/// Mean and population variance.
pub(crate) fn mean_variance(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    (mean, v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n)
}

/// An IoU for people: two decimals, or `n/a` when it was not measured.
pub fn fmt_iou(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.2}"))
}

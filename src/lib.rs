//! Telligram's engine: text in, calligram out.
//!
//! A word and a prompt go through the paper's two stages: Stage 1 ([`Stage1`])
//! deforms skeleton letters ([`SkeletonFont`], [`layout()`]) under score
//! distillation from a prior ([`ScorePrior`], by default the closed-form
//! [`SilhouettePrior`] over the [`Library`]) into a semantic occupancy; Stage 2
//! ([`realize()`]) turns that occupancy into readable glyphs, a [`Calligram`].
//! Settings are data ([`Params`]). This crate has no GUI dependency; the app in
//! `ui/` builds on it.
//!
//! The modules are private: everything the app, the command line and the tests
//! use is re-exported here, at the crate root.
//!
//! ```no_run
//! use telligram::{Params, Pipeline};
//! let mut params = Params::default();
//! params.stage1.steps = 100;
//! let run = Pipeline::new("camel", "camel", 7, params).unwrap();
//! ```

#![warn(missing_docs, unreachable_pub, unnameable_types, unsafe_op_in_unsafe_fn)]

mod budget;
mod controls;
mod error;
mod export;
mod figure;
mod flood;
mod font;
mod job;
mod layout;
mod library;
mod limits;
mod params;
mod pipeline;
mod prior;
mod project;
mod readability;
mod realize;
mod report;
mod run;
mod scorer;
mod stage1;
mod stage2;

// A run and its settings.
pub use controls::{Control, Controls, ShippedPreset, PRESETS};
pub use error::{one_line, Error, Result, Stage2Error};
pub use params::fields::{
    Choice as FieldChoice, CountWidget, FieldSpec, Kind as FieldKind, NumberWidget, Range as FieldRange,
    Value as FieldValue, ValueMut as FieldValueMut,
};
pub use params::{
    cuda_devices, parse_color, Crossings, DeviceChoice, ExportParams, LayoutParams, Params, PriorChoice,
    PriorParams, RendererKind, Stage1Params, Stage2Params, UpdateRule, FIELDS,
};
pub use project::{Project, ProjectFile};
pub use run::{Run, Silhouette};

// Letters and their layout.
pub use font::graph::{components as graph_components, MERGE_EPS};
pub use font::{installed_font_families, is_hershey, Glyph, SkeletonFont, HERSHEY, SHIPPED_FONTS};
pub use layout::{layout, letters as text_letters, lines as text_lines, Layout, PlacedLetter, Pose};

// The silhouette library and the priors.
pub use library::lookup::{coverage as prompt_coverage, suggest as suggest_prompts};
pub use library::lookup::{Coverage as PromptCoverage, PromptMatch};
pub use library::raster::{augmentations, fill_holes, record_svg, Augment};
pub use library::raster::{Mask, SilhouetteSource};
pub use library::wordnet::{Relation, Walk as WordNetWalk, WordNet};
pub use library::{Library, Record as LibraryRecord, LIBRARY_ENV};
pub use prior::schedule::{alpha_bar, annealed_t};
pub use prior::silhouette::SilhouettePrior;
pub use prior::torchscript::{
    embed_command, ConditionSpec, Ink, Manifest, Prediction, TorchScriptPrior, FORMAT as TORCHSCRIPT_FORMAT,
};
pub use prior::{Condition, ScorePrior};

// Stage 1, and its parts the tests check one by one.
pub use pipeline::{build_prior, device_of, prior_changed, silhouette_source, Pipeline, PORTABLE_KERNELS};
pub use stage1::arrangement::{Arrangement, LetterStatic};
pub use stage1::legibility::{
    judge as judge_letters, judge_in_place as judge_letters_in_place, Judgement, LetterView,
};
pub use stage1::losses::{particle_terms, ParticleTerms};
pub use stage1::morphology::{border_band, border_band_values};
pub use stage1::objective::{MaskTerms, Masks as ObjectiveMasks, ParticleObjective};
pub use stage1::optimizer::profile::PartTiming;
pub use stage1::optimizer::Stage1;
pub use stage1::render_fused::{
    backward as render_fused_backward, render as render_fused, Canvas as FusedCanvas, LetterGeom,
    Render as FusedRender,
};
pub use stage1::render_ref::render as render_reference;
pub use stage1::state::{
    LetterSnapshot, LetterState, Losses, ParticleSnapshot, ParticleState, Snapshot, State, Timings,
};

// Stage 2 and the readability scorer.
pub use readability::{FontFrame, MaskRect, Readability};
pub use realize::{realize, stage2_config, stage2_input, Calligram};
pub use scorer::crop::crop_ink;
pub use scorer::dataset::DataConfig;
pub use scorer::render::AugmentRanges;
pub use scorer::train::{
    evaluate_weights, train as train_scorer, Evaluation, TrainConfig, TrainReport, OUTLINE_SHIPPED_FACES,
};
pub use scorer::{class_index, readable_classes, Scorer, ScorerError, DEFAULT_WEIGHTS, OUTLINE_WEIGHTS};
pub use stage2::config::Stage2Config;
pub use stage2::pipeline::realize as realize_stage2;
pub use stage2::radius::{CandidateScore, MIN_COUNTER_FRACTION};
pub use stage2::raster::{BoxMask, PixRect};
pub use stage2::{LetterInput, LetterOutput, Stage2Input, Stage2Output};

// Jobs, their files and reports.
pub use budget::BUDGET_ENV;
pub use export::{
    letter_crops, palette_color, parse_svg, render_png, svg as calligram_svg, write_letter_crops, write_png,
    write_svg,
};
pub use figure::{ink_at, Rank, Ranker};
pub use job::folder::is_finished as job_is_finished;
pub use job::{export_variants, realize_project, run as run_job, variant_folder, CONTACT_SHEET};
pub use limits::{read_text_capped, MAX_BATCH_BYTES};
pub use report::{fmt_iou, Report, ReportLetter, ReportTimings};

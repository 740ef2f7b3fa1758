//! Preparing a run, shared by the CLI's jobs and the app's worker: resolve the
//! prompt, build the prior, set Stage 1 up. Running a job end to end is
//! [`crate::job`]; Stage 2 starts from plain data ([`crate::realize`]).

use tch::Device;

use crate::error::{Error, Result};
use crate::library::raster::augmentations;
use crate::library::{Library, Mask, SilhouetteSource};
use crate::params::Params;
use crate::prior::silhouette::SilhouettePrior;
use crate::run::{Run, Silhouette};
use crate::stage1::Stage1;

/// A prepared run: the source of the prompt's silhouettes and Stage 1.
pub struct Pipeline {
    pub source: SilhouetteSource,
    /// The prompt's base silhouettes at the semantic resolution (for IoU).
    pub silhouettes: Vec<Mask>,
    pub stage1: Stage1,
}

impl Pipeline {
    /// A run of `text` towards `prompt` (a library word or a silhouette file).
    pub fn new(text: &str, prompt: &str, params: Params, seed: u64) -> Result<Self> {
        Self::from_run(Run::new(text, prompt, seed, params))
    }

    /// Validates the run's text and silhouette, builds the closed-form prior
    /// and sets Stage 1 up (the run's hand-set poses and pins apply).
    pub fn from_run(run: Run) -> Result<Self> {
        let params = &run.params;
        params.validate()?;
        let font = crate::font::SkeletonFont::embedded(params.layout.joint_spacing)?;
        crate::layout::validate_text(&run.text, &font, params.layout.max_letters)?;
        if run.silhouette.is_empty() {
            return Err(Error::EmptyPrompt);
        }
        let lib = Library::embedded()?;
        let source = SilhouetteSource::from_silhouette(lib, &run.silhouette)?;
        let (prior, silhouettes) = build_prior(lib, &source, params, run.seed)?;
        let stage1 = Stage1::new(run, Box::new(prior), Device::Cpu)?;
        Ok(Pipeline {
            source,
            silhouettes,
            stage1,
        })
    }

    /// The best IoU of an occupancy (semantic resolution) with the prompt's silhouettes.
    pub fn best_iou(&self, occupancy: &[f32]) -> f64 {
        best_iou(&self.silhouettes, occupancy)
    }
}

/// The closed-form prior for `source` under `params` (its switched-off
/// silhouettes left out, augmented with `seed`), and the base silhouettes it
/// pulls towards at the semantic resolution (for IoU and thumbnails).
pub fn build_prior(
    lib: &Library,
    source: &SilhouetteSource,
    params: &Params,
    seed: u64,
) -> Result<(SilhouettePrior, Vec<Mask>)> {
    let (res, pp) = (params.stage1.resolution, &params.prior);
    let source = source.excluding(lib, &pp.exclude)?;
    let augs = augmentations(pp.augmentations, pp.max_shift, pp.max_scale, pp.flip, seed);
    let masks = source.rasterise_augmented(lib, res, pp.margin, pp.max_silhouettes, &augs)?;
    let silhouettes = source.rasterise(lib, res, pp.margin, pp.max_silhouettes)?;
    let prior = SilhouettePrior::new(&source.label(), &masks, pp.temperature, Device::Cpu)?;
    Ok((prior, silhouettes))
}

/// Whether going from `a` to `b` changes the prior [`build_prior`] makes.
pub fn prior_changed(a: &Params, b: &Params) -> bool {
    let (p, q) = (&a.prior, &b.prior);
    p.temperature != q.temperature
        || p.augmentations != q.augmentations
        || p.max_shift != q.max_shift
        || p.max_scale != q.max_scale
        || p.flip != q.flip
        || p.max_silhouettes != q.max_silhouettes
        || p.margin != q.margin
        || p.exclude != q.exclude
}

/// The best IoU of an occupancy with any of `silhouettes` (same size).
pub fn best_iou(silhouettes: &[Mask], occupancy: &[f32]) -> f64 {
    let Some(size) = silhouettes.first().map(|s| s.size) else {
        return 0.0;
    };
    let m = Mask {
        size,
        data: occupancy.to_vec(),
    };
    silhouettes.iter().map(|s| s.iou(&m)).fold(0.0, f64::max)
}

/// The base silhouettes a prompt pulls towards under `params`, at the
/// semantic resolution (for IoU), without building a prior.
pub fn silhouettes(silhouette: &Silhouette, params: &Params) -> Result<Vec<Mask>> {
    let lib = Library::embedded()?;
    let pp = &params.prior;
    SilhouetteSource::from_silhouette(lib, silhouette)?
        .excluding(lib, &pp.exclude)?
        .rasterise(lib, params.stage1.resolution, pp.margin, pp.max_silhouettes)
}

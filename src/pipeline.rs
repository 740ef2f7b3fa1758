//! Preparing a run, shared by the CLI's jobs and the app's worker: resolve the
//! prompt, build the prior, set Stage 1 up. Running a job end to end is
//! [`crate::job`]; Stage 2 starts from plain data ([`crate::realize`]).

use tch::Device;

use crate::error::{Error, Result};
use crate::library::raster::augmentations;
use crate::library::{Library, Mask, SilhouetteSource};
use crate::params::{Params, PriorChoice};
use crate::prior::silhouette::SilhouettePrior;
use crate::prior::torchscript::TorchScriptPrior;
use crate::prior::{Condition, ScorePrior};
use crate::run::{Run, Silhouette};
use crate::stage1::Stage1;

/// The environment that caps libtorch's CPU kernels at AVX2 — its own (ATen),
/// MKL's and oneDNN's —, for runs that must repeat to the pixel across
/// x86-64 machines (the reference images, the app's snapshot tests). Set
/// before libtorch first runs. AVX-512 kernels sum in another order than AVX2
/// ones, and Stage 1 amplifies the difference past any pixel tolerance; capped,
/// an AVX-512 machine reproduces an AVX2 machine's runs (README, "Reference
/// images").
pub const PORTABLE_KERNELS: [(&str, &str); 3] = [
    ("ATEN_CPU_CAPABILITY", "avx2"),
    ("MKL_CBWR", "AVX2"),
    ("ONEDNN_MAX_CPU_ISA", "AVX2"),
];

/// A prepared run: the source of the prompt's silhouettes and Stage 1.
pub struct Pipeline {
    /// The library's silhouettes for the prompt (or the user's file). A neural
    /// prior also takes prompts the library does not know: then `None`.
    pub source: Option<SilhouetteSource>,
    /// The prompt's base silhouettes at the semantic resolution (for IoU;
    /// empty when there is no `source`).
    pub silhouettes: Vec<Mask>,
    /// Stage 1, ready to step.
    pub stage1: Stage1,
}

impl Pipeline {
    /// A run of `text` towards `prompt` (a library word or a silhouette
    /// file), in [`Run::new`]'s order.
    pub fn new(text: &str, prompt: &str, seed: u64, params: Params) -> Result<Self> {
        Self::from_run(Run::new(text, prompt, seed, params))
    }

    /// Validates the run's text and silhouette, builds the prior the params
    /// name on the device they name and sets Stage 1 up (the run's hand-set
    /// poses and pins apply).
    pub fn from_run(run: Run) -> Result<Self> {
        let params = &run.params;
        params.validate()?;
        let font = crate::font::SkeletonFont::load(&params.layout.font, params.layout.joint_spacing)?;
        crate::layout::validate_text(&run.text, &font, params.layout.max_letters)?;
        if run.silhouette.is_empty() {
            return Err(Error::EmptyPrompt);
        }
        let device = device_of(params)?;
        let source = silhouette_source(&run.silhouette, params)?;
        let cond = Condition {
            prompt: run.silhouette.typed(),
            guidance_scale: params.prior.guidance_scale,
        };
        let (prior, silhouettes) = build_prior(source.as_ref(), &cond, params, run.seed, device)?;
        let stage1 = Stage1::new(run, prior, device)?;
        Ok(Pipeline {
            source,
            silhouettes,
            stage1,
        })
    }

    /// The best IoU of an occupancy (semantic resolution) with the prompt's
    /// silhouettes; `None` when the library has none for the prompt.
    pub fn best_iou(&self, occupancy: &[f32]) -> Option<f64> {
        (!self.silhouettes.is_empty()).then(|| best_iou(&self.silhouettes, occupancy))
    }
}

/// The libtorch device `stage1.device` names, checked to exist here.
pub fn device_of(params: &Params) -> Result<Device> {
    params.stage1.device.to_device()
}

/// Where a run's silhouettes come from. The embedded prior needs the library
/// to know the prompt (or a file); a neural prior takes any prompt and uses
/// the library's silhouettes, when it has some, only to measure IoU.
pub fn silhouette_source(silhouette: &Silhouette, params: &Params) -> Result<Option<SilhouetteSource>> {
    match &params.prior.model {
        PriorChoice::Embedded => {
            let lib = Library::embedded()?;
            Ok(Some(SilhouetteSource::from_silhouette(lib, silhouette)?))
        }
        PriorChoice::TorchScript(dir) => match silhouette {
            Silhouette::File(path) => Err(Error::Prior {
                dir: dir.clone(),
                reason: format!(
                    "a neural prior is guided by a text prompt, not a silhouette file ({}); use the \
                     embedded prior for a file",
                    path.display()
                ),
            }),
            Silhouette::Prompt(_) => Ok(Library::embedded()
                .ok()
                .and_then(|lib| SilhouetteSource::from_silhouette(lib, silhouette).ok())),
        },
    }
}

/// The prior `params` name for the condition `cond`, on `device`, and the
/// base silhouettes the run is measured against at the semantic resolution
/// (for IoU and thumbnails; empty without a `source`). The embedded prior is
/// built from `source` (its switched-off silhouettes left out, augmented with
/// `seed`); a TorchScript prior is loaded from its folder.
pub fn build_prior(
    source: Option<&SilhouetteSource>,
    cond: &Condition,
    params: &Params,
    seed: u64,
    device: Device,
) -> Result<(Box<dyn ScorePrior>, Vec<Mask>)> {
    let (res, pp) = (params.stage1.resolution, &params.prior);
    // The base silhouettes, with the switched-off ones left out.
    let base = |lib: &Library, source: &SilhouetteSource| -> Result<(SilhouetteSource, Vec<Mask>)> {
        let kept = source.excluding(lib, &pp.exclude)?;
        let masks = kept.rasterise(lib, res, pp.margin, pp.max_silhouettes)?;
        Ok((kept, masks))
    };
    match &pp.model {
        PriorChoice::Embedded => {
            let lib = Library::embedded()?;
            let source =
                source.ok_or_else(|| Error::Other("the embedded prior needs a silhouette source".into()))?;
            let count = match source {
                SilhouetteSource::Library(m) => m.entries.len().min(pp.max_silhouettes.max(1)),
                SilhouetteSource::File(_) => 1,
            };
            // Before the masks are drawn: they are most of the prior's memory.
            crate::budget::check(&[crate::budget::prior(params, count)])?;
            let (kept, silhouettes) = base(lib, source)?;
            let augs = augmentations(pp.augmentations, pp.max_shift, pp.max_scale, pp.flip, seed);
            let masks = kept.rasterise_augmented(lib, res, pp.margin, pp.max_silhouettes, &augs)?;
            let prior = SilhouettePrior::new(&kept.label(), &masks, pp.temperature, device)?;
            Ok((Box::new(prior), silhouettes))
        }
        PriorChoice::TorchScript(dir) => {
            let prior = TorchScriptPrior::load(dir, res, device, cond)?;
            let silhouettes = match (source, Library::embedded()) {
                (Some(source), Ok(lib)) => base(lib, source).map(|(_, m)| m).unwrap_or_default(),
                _ => Vec::new(),
            };
            Ok((Box::new(prior), silhouettes))
        }
    }
}

/// Whether going from `a` to `b` changes the prior [`build_prior`] makes.
pub fn prior_changed(a: &Params, b: &Params) -> bool {
    let (p, q) = (&a.prior, &b.prior);
    if p.model != q.model {
        return true;
    }
    if !p.model.is_embedded() {
        // A neural prior reads only its folder; guidance is a condition of each query.
        return false;
    }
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
pub(crate) fn best_iou(silhouettes: &[Mask], occupancy: &[f32]) -> f64 {
    let Some(size) = silhouettes.first().map(|s| s.size) else {
        return 0.0;
    };
    let m = Mask {
        size,
        data: occupancy.to_vec(),
    };
    silhouettes.iter().map(|s| s.iou(&m)).fold(0.0, f64::max)
}

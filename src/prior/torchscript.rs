//! A neural diffusion prior: a TorchScript denoiser (DeepFloyd IF stage I, the
//! paper's prior, or any diffusers UNet) exported by `scripts/export_prior.py`.
//!
//! The prior folder holds `manifest.json` ([`Manifest`]), the module (`unet.pt`:
//! `forward(sample [B,C,R,R], timestep [B], text [B,L,D]) -> [B,C_out,R,R]`)
//! and the prompts' text embeddings (`embeddings.safetensors`, the empty prompt
//! included for classifier-free guidance).
//!
//! Stage 1's grey occupancy is mapped into the model's space inside the prior:
//! ink sign (dark ink on a light ground for natural-image models), resized to
//! the model's resolution (bilinear, antialiased when shrinking), repeated over
//! its channels. The model's prediction (ε, x0 or v; its first `channels`
//! outputs, IF's learned variance dropped) becomes x0, clipped to [-1, 1] when
//! the manifest says so, averaged over channels and mapped back. A Stage 1
//! noise level ᾱ becomes the fractional timestep where the model's own ᾱ table
//! takes that value. `scripts/export_prior.py` writes the same mapping in
//! Python for the parity test.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use tch::{CModule, Device, IValue, Kind, Tensor};

use super::{Condition, ScorePrior};
use crate::error::{Error, Result};

/// The manifest's `format` field.
pub const FORMAT: &str = "telligram-torchscript-prior";

/// What the model predicts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prediction {
    /// The noise ε.
    Epsilon,
    /// The clean image x0.
    Sample,
    /// v = √ᾱ ε − √(1 − ᾱ) x0.
    VPrediction,
}

/// Whether the figure is dark on a light ground or light on dark.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Ink {
    /// A dark figure on a light ground (the model's -1 is ink).
    Dark,
    /// A light figure on a dark ground (the model's +1 is ink).
    Light,
}

/// The text condition's description.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionSpec {
    /// Only `text-embeddings`.
    pub kind: String,
    /// The safetensors file of embeddings, relative to the folder.
    pub file: String,
    /// Tokens per embedding (L).
    pub tokens: usize,
    /// Width of a token (D).
    pub dim: usize,
    /// How a prompt was worded for the text encoder (`{}` is the prompt).
    #[serde(default)]
    pub template: String,
    /// Prompt → tensor name in `file`; `""` is the unconditional prompt.
    pub prompts: BTreeMap<String, String>,
}

/// The most text tokens, token width and timesteps a manifest may declare
/// (DeepFloyd IF: 77 tokens of 4096, 1000 timesteps).
const MAX_TOKENS: usize = 1024;
const MAX_DIM: usize = 16384;
const MAX_TIMESTEPS: usize = 100_000;

/// `manifest.json`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: String,
    /// The manifest's version; this Telligram reads 1.
    pub version: u32,
    /// The prior's name, as reports and the app show it.
    pub name: String,
    /// Where the weights came from (a model id, or `tiny:…`).
    #[serde(default)]
    pub source: String,
    /// The TorchScript file, relative to the folder.
    pub module: String,
    /// The model's image side.
    pub resolution: usize,
    /// The model's input channels.
    pub channels: usize,
    /// The model's output channels (≥ `channels`; the first `channels` are the prediction).
    pub out_channels: usize,
    /// What the model predicts.
    pub prediction: Prediction,
    /// Which way round the model's images are.
    pub ink: Ink,
    /// Whether x0 is clipped to [-1, 1].
    pub clip_sample: bool,
    /// `float32` or `float16`: what the module computes in.
    pub dtype: String,
    /// ᾱ_t for t = 0 .. T − 1, decreasing.
    pub alphas_cumprod: Vec<f64>,
    /// The text condition.
    pub condition: ConditionSpec,
}

/// How to add a prompt to a prior folder (the command an error names).
pub fn embed_command(dir: &Path, prompt: &str) -> String {
    format!(
        "scripts/export_prior.py embed {} --prompt {prompt:?}",
        dir.display()
    )
}

fn err(dir: &Path, reason: impl Into<String>) -> Error {
    Error::Prior {
        dir: dir.to_owned(),
        reason: reason.into(),
    }
}

impl Manifest {
    /// Reads and checks `DIR/manifest.json`.
    pub fn load(dir: &Path) -> Result<Self> {
        let path = dir.join("manifest.json");
        let text = crate::limits::read_text_capped(&path, crate::limits::MAX_MANIFEST_BYTES, "manifest.json")
            .map_err(|e| {
                err(
                    dir,
                    format!("cannot read {e} (export a prior with scripts/export_prior.py)"),
                )
            })?;
        let m: Manifest =
            serde_json::from_str(&text).map_err(|e| err(dir, format!("manifest.json is not valid: {e}")))?;
        m.check(dir)?;
        Ok(m)
    }

    fn check(&self, dir: &Path) -> Result<()> {
        if self.format != FORMAT {
            return Err(err(
                dir,
                format!("manifest.json has format {:?}, not {FORMAT:?}", self.format),
            ));
        }
        if self.version != 1 {
            return Err(err(
                dir,
                format!(
                    "manifest.json is version {}; this Telligram reads version 1",
                    self.version
                ),
            ));
        }
        if !(8..=4096).contains(&self.resolution) {
            return Err(err(
                dir,
                format!("resolution {} is not in 8..=4096", self.resolution),
            ));
        }
        if self.channels == 0 || self.out_channels < self.channels {
            return Err(err(
                dir,
                format!(
                    "channels {} / out_channels {}: need 1 ≤ channels ≤ out_channels",
                    self.channels, self.out_channels
                ),
            ));
        }
        if !matches!(self.dtype.as_str(), "float32" | "float16") {
            return Err(err(
                dir,
                format!("dtype {:?} is not float32 or float16", self.dtype),
            ));
        }
        let a = &self.alphas_cumprod;
        if a.len() < 2 || a.iter().any(|v| !(v.is_finite() && *v > 0.0 && *v < 1.0)) {
            return Err(err(dir, "alphas_cumprod must hold at least 2 values in (0, 1)"));
        }
        if a.windows(2).any(|w| w[1] >= w[0]) {
            return Err(err(dir, "alphas_cumprod must decrease with the timestep"));
        }
        let c = &self.condition;
        if c.kind != "text-embeddings" {
            return Err(err(
                dir,
                format!("condition kind {:?} is not \"text-embeddings\"", c.kind),
            ));
        }
        if c.tokens == 0 || c.dim == 0 {
            return Err(err(dir, "condition tokens and dim must be positive"));
        }
        if c.tokens > MAX_TOKENS || c.dim > MAX_DIM {
            return Err(err(
                dir,
                format!(
                    "condition tokens {} / dim {}: at most {MAX_TOKENS} tokens of {MAX_DIM}",
                    c.tokens, c.dim
                ),
            ));
        }
        if a.len() > MAX_TIMESTEPS {
            return Err(err(
                dir,
                format!(
                    "alphas_cumprod holds {} values, more than {MAX_TIMESTEPS}",
                    a.len()
                ),
            ));
        }
        // Every file the manifest names stays in the folder.
        for (what, rel) in [("module", &self.module), ("condition.file", &c.file)] {
            crate::limits::confined(dir, rel)
                .map_err(|e| err(dir, format!("manifest.json's {what}: {e}")))?;
        }
        Ok(())
    }

    /// The fractional timestep at which the model's ᾱ table equals `alpha_bar`
    /// (linear between entries, clamped to the table's ends).
    pub fn timestep(&self, alpha_bar: f64) -> f64 {
        let a = &self.alphas_cumprod;
        let last = a.len() - 1;
        if alpha_bar >= a[0] {
            return 0.0;
        }
        if alpha_bar <= a[last] {
            return last as f64;
        }
        // a is decreasing: the last index with a[i] ≥ alpha_bar.
        let lo = a.partition_point(|&v| v >= alpha_bar) - 1;
        let hi = lo + 1;
        lo as f64 + (a[lo] - alpha_bar) / (a[lo] - a[hi])
    }
}

/// A TorchScript denoiser behind [`ScorePrior`].
pub struct TorchScriptPrior {
    dir: PathBuf,
    manifest: Manifest,
    module: CModule,
    /// Prompt → embedding `[L, D]` on the device.
    embeddings: BTreeMap<String, Tensor>,
    /// Stage 1's resolution (what `predict_x0` takes and gives).
    work: usize,
    device: Device,
    kind: Kind,
}

impl TorchScriptPrior {
    /// Loads the prior in `dir` on `device` for Stage 1 images of side `work`,
    /// checking that the module takes what the manifest says and that the
    /// prompts Stage 1 will ask for (`cond.prompt`, and the empty prompt when
    /// guidance is on) have embeddings.
    pub fn load(dir: &Path, work: usize, device: Device, cond: &Condition) -> Result<Self> {
        let manifest = Manifest::load(dir)?;
        let module_path = crate::limits::confined(dir, &manifest.module)
            .map_err(|e| err(dir, format!("manifest.json's module: {e}")))?;
        if !module_path.is_file() {
            return Err(err(
                dir,
                format!("the module {} is not a file", module_path.display()),
            ));
        }
        let mut module = CModule::load_on_device(&module_path, device).map_err(|e| {
            err(
                dir,
                format!(
                    "{} is not a TorchScript module libtorch can load ({}); export it again with scripts/export_prior.py",
                    module_path.display(),
                    first_line(&e.to_string())
                ),
            )
        })?;
        module.set_eval();
        let kind = if manifest.dtype == "float16" {
            Kind::Half
        } else {
            Kind::Float
        };
        let embeddings = load_embeddings(dir, &manifest, device, kind)?;
        let prior = TorchScriptPrior {
            dir: dir.to_owned(),
            manifest,
            module,
            embeddings,
            work,
            device,
            kind,
        };
        prior.check_interface()?;
        prior.embedding(&cond.prompt)?;
        if cond.guidance_scale != 1.0 {
            prior.embedding("")?;
        }
        Ok(prior)
    }

    /// The manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The prompts this prior has embeddings for (the empty prompt left out).
    pub fn prompts(&self) -> Vec<String> {
        self.embeddings
            .keys()
            .filter(|p| !p.is_empty())
            .cloned()
            .collect()
    }

    /// The module's own statement of its interface, when it has one, must
    /// agree with the manifest; then one forward pass at the manifest's shapes
    /// must give the manifest's output shape.
    fn check_interface(&self) -> Result<()> {
        let m = &self.manifest;
        let c = &m.condition;
        if let Ok(iv) = self.module.method_is("telligram_interface", &[] as &[IValue]) {
            let got: Vec<i64> = match iv {
                IValue::IntList(l) => l,
                IValue::GenericList(v) | IValue::Tuple(v) => v
                    .iter()
                    .filter_map(|x| match x {
                        IValue::Int(i) => Some(*i),
                        _ => None,
                    })
                    .collect(),
                _ => Vec::new(),
            };
            let want = [m.resolution, m.channels, m.out_channels, c.tokens, c.dim].map(|x| x as i64);
            let names = [
                "resolution",
                "channels",
                "out_channels",
                "condition.tokens",
                "condition.dim",
            ];
            for ((g, w), name) in got.iter().zip(want).zip(names) {
                if *g != w {
                    return Err(err(
                        &self.dir,
                        format!("manifest.json says {name} {w} but the module was exported with {g}"),
                    ));
                }
            }
        }
        let r = m.resolution as i64;
        let x = Tensor::zeros([1, m.channels as i64, r, r], (self.kind, self.device));
        let t = Tensor::from_slice(&[(m.alphas_cumprod.len() / 2) as f32]).to_device(self.device);
        let e = Tensor::zeros([1, c.tokens as i64, c.dim as i64], (self.kind, self.device));
        let out = tch::no_grad(|| self.module.forward_ts(&[x, t, e])).map_err(|e| {
            err(
                &self.dir,
                format!(
                    "the module rejects a [1, {}, {r}, {r}] sample with [1, {}, {}] text (does manifest.json \
                     match the model?): {}",
                    m.channels,
                    c.tokens,
                    c.dim,
                    first_line(&e.to_string())
                ),
            )
        })?;
        let want = vec![1, m.out_channels as i64, r, r];
        if out.size() != want {
            return Err(err(
                &self.dir,
                format!(
                    "the module returns {:?} for a {r}×{r} sample; manifest.json says {want:?}",
                    out.size()
                ),
            ));
        }
        Ok(())
    }

    /// The embedding of `prompt` `[L, D]` (exact, then trimmed and lower-cased).
    fn embedding(&self, prompt: &str) -> Result<&Tensor> {
        if let Some(e) = self.embeddings.get(prompt) {
            return Ok(e);
        }
        let want = prompt.trim().to_lowercase();
        if let Some((_, e)) = self
            .embeddings
            .iter()
            .find(|(p, _)| p.trim().to_lowercase() == want)
        {
            return Ok(e);
        }
        let what = if prompt.is_empty() {
            "the empty prompt (needed for classifier-free guidance; set prior.guidance_scale = 1 to run without it)"
                .to_owned()
        } else {
            format!("the prompt {prompt:?}")
        };
        Err(err(
            &self.dir,
            format!(
                "no text embedding for {what}; it has {}. Add it with: {}",
                list(&self.prompts()),
                embed_command(&self.dir, prompt)
            ),
        ))
    }

    /// The model's raw output for a batch in its own space.
    fn forward(&self, x: &Tensor, timestep: f64, text: &Tensor) -> Result<Tensor> {
        let n = x.size()[0];
        let t = Tensor::full([n], timestep, (Kind::Float, self.device));
        let out = tch::no_grad(|| {
            self.module
                .forward_ts(&[x.to_kind(self.kind), t, text.to_kind(self.kind)])
        })
        .map_err(|e| {
            err(
                &self.dir,
                format!("the module failed: {}", first_line(&e.to_string())),
            )
        })?;
        Ok(out.to_kind(Kind::Float))
    }
}

fn first_line(s: &str) -> String {
    s.lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or(s)
        .trim()
        .to_owned()
}

fn list(prompts: &[String]) -> String {
    if prompts.is_empty() {
        "no prompts".into()
    } else {
        prompts
            .iter()
            .map(|p| format!("{p:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn load_embeddings(dir: &Path, m: &Manifest, device: Device, kind: Kind) -> Result<BTreeMap<String, Tensor>> {
    let c = &m.condition;
    let path = crate::limits::confined(dir, &c.file)
        .map_err(|e| err(dir, format!("manifest.json's condition.file: {e}")))?;
    let tensors = Tensor::read_safetensors(&path).map_err(|e| {
        err(
            dir,
            format!(
                "cannot read the text embeddings {}: {}",
                path.display(),
                first_line(&e.to_string())
            ),
        )
    })?;
    let by_name: BTreeMap<String, Tensor> = tensors.into_iter().collect();
    let mut out = BTreeMap::new();
    for (prompt, name) in &c.prompts {
        let t = by_name.get(name).ok_or_else(|| {
            err(
                dir,
                format!(
                    "manifest.json lists {prompt:?} as {name:?}, which {} does not hold; add it again with: {}",
                    c.file,
                    embed_command(dir, prompt)
                ),
            )
        })?;
        let size = t.size();
        let t = match size.as_slice() {
            [l, d] if *l == c.tokens as i64 && *d == c.dim as i64 => t.shallow_clone(),
            [1, l, d] if *l == c.tokens as i64 && *d == c.dim as i64 => t.squeeze_dim(0),
            _ => {
                return Err(err(
                    dir,
                    format!(
                        "the embedding of {prompt:?} is {size:?}; manifest.json says [{}, {}]",
                        c.tokens, c.dim
                    ),
                ))
            }
        };
        out.insert(prompt.clone(), t.to_kind(kind).to_device(device));
    }
    Ok(out)
}

impl ScorePrior for TorchScriptPrior {
    fn name(&self) -> String {
        format!("torchscript: {} ({})", self.manifest.name, self.dir.display())
    }

    fn resolution(&self) -> usize {
        self.work
    }

    fn predict_x0(&self, x_t: &Tensor, alpha_bar: f64, cond: &Condition) -> Result<Tensor> {
        let m = &self.manifest;
        let size = x_t.size();
        let [n, _, h, w] = size.as_slice() else {
            return Err(Error::Other(format!(
                "the prior takes [N, 1, H, W] images, got {size:?}"
            )));
        };
        let (n, h, w) = (*n, *h, *w);
        let (r, c) = (m.resolution as i64, m.channels as i64);
        let s = match m.ink {
            Ink::Dark => -1.0,
            Ink::Light => 1.0,
        };
        let mut x = x_t.to_device(self.device).to_kind(Kind::Float) * s;
        let resized = (h, w) != (r, r);
        if resized {
            x = if h > r {
                x.f_internal_upsample_bilinear2d_aa([r, r], false, None, None)?
            } else {
                x.f_upsample_bilinear2d([r, r], false, None, None)?
            };
        }
        let x = x.expand([n, c, r, r], false).contiguous();
        let t = m.timestep(alpha_bar);
        let cond_e = self
            .embedding(&cond.prompt)?
            .unsqueeze(0)
            .expand([n, -1, -1], false);
        let g = cond.guidance_scale;
        let out = if g == 1.0 {
            self.forward(&x, t, &cond_e)?.narrow(1, 0, c)
        } else {
            let unc = self.embedding("")?.unsqueeze(0).expand([n, -1, -1], false);
            let both = self
                .forward(&Tensor::cat(&[&x, &x], 0), t, &Tensor::cat(&[&cond_e, &unc], 0))?
                .narrow(1, 0, c);
            let (oc, ou) = (both.narrow(0, 0, n), both.narrow(0, n, n));
            &ou + (&oc - &ou) * g
        };
        let (sa, sb) = (alpha_bar.sqrt(), (1.0 - alpha_bar).sqrt());
        let mut x0 = match m.prediction {
            Prediction::Epsilon => (&x - out * sb) / sa,
            Prediction::Sample => out,
            Prediction::VPrediction => &x * sa - out * sb,
        };
        if m.clip_sample {
            x0 = x0.clamp(-1.0, 1.0);
        }
        let mut x0 = x0.mean_dim([1i64].as_slice(), true, Kind::Float) * s;
        if resized {
            x0 = x0.f_upsample_bilinear2d([h, w], false, None, None)?;
        }
        Ok(x0.to_device(x_t.device()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(alphas: Vec<f64>) -> Manifest {
        Manifest {
            format: FORMAT.into(),
            version: 1,
            name: "t".into(),
            source: String::new(),
            module: "unet.pt".into(),
            resolution: 32,
            channels: 3,
            out_channels: 6,
            prediction: Prediction::Epsilon,
            ink: Ink::Dark,
            clip_sample: true,
            dtype: "float32".into(),
            alphas_cumprod: alphas,
            condition: ConditionSpec {
                kind: "text-embeddings".into(),
                file: "e.safetensors".into(),
                tokens: 4,
                dim: 8,
                template: String::new(),
                prompts: BTreeMap::new(),
            },
        }
    }

    #[test]
    fn the_timestep_of_a_noise_level_is_found_in_the_models_table() {
        let m = manifest(vec![0.99, 0.9, 0.5, 0.1, 0.01]);
        for (k, a) in m.alphas_cumprod.iter().enumerate() {
            assert!((m.timestep(*a) - k as f64).abs() < 1e-12, "ᾱ = {a}");
        }
        assert!((m.timestep(0.7) - 1.5).abs() < 1e-12);
        assert_eq!(m.timestep(0.999), 0.0);
        assert_eq!(m.timestep(0.001), 4.0);
    }

    #[test]
    fn manifests_that_break_the_rules_are_refused_by_name() {
        let dir = Path::new("/x");
        let mut m = manifest(vec![0.9, 0.95]);
        let e = m.check(dir).unwrap_err().to_string();
        assert!(e.contains("decrease"), "{e}");
        m.alphas_cumprod = vec![0.9, 0.5];
        m.out_channels = 2;
        let e = m.check(dir).unwrap_err().to_string();
        assert!(e.contains("out_channels"), "{e}");
        m.out_channels = 6;
        m.format = "x".into();
        assert!(m.check(dir).unwrap_err().to_string().contains("format"));
    }
}

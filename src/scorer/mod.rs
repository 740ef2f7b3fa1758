//! The readability scorer: a small CNN character classifier (libtorch via
//! `tch`) that replaces the paper's TrOCR score in Stage 2.
//!
//! * [`Scorer`] loads trained weights (file or embedded bytes) and scores crops;
//!   it implements [`Readability`].
//! * [`crop_ink`] turns a glyph mask into the scorer's 32×32 input as a reader
//!   sees the glyph: upright in the image frame, cropped to its ink, in a square.
//! * [`train()`] trains the weights from glyphs rendered on the fly from open
//!   fonts and the project's skeleton font (`telligram train-scorer`).
//!
//! Classes are `0-9`, `A-Z`, `a-z` (62, see [`CLASSES`]). The network has one
//! more, internal output, "not a character", trained on blobs, scribbles and
//! noise; it takes probability away from every character on such crops (so the
//! 62 probabilities may sum to less than 1) and is never returned by
//! [`Scorer::classify`]. Characters outside [`CLASSES`] get a neutral 1.0 from
//! [`Readability::probabilities`] and [`Scorer::probs`].

pub(crate) mod crop;
pub(crate) mod dataset;
pub(crate) mod glyphs;
pub(crate) mod model;
pub(crate) mod render;
pub(crate) mod train;

use std::path::Path;

use tch::{nn, Device, Kind, Tensor};

pub(crate) use crop::crop_ink;

pub(crate) use crate::readability::{FontFrame, MaskRect, Readability, CROP_PX};

/// The characters the scorer knows, in output order.
pub(crate) const CLASSES: &str = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
/// Number of characters (62).
pub(crate) const NUM_CLASSES: usize = 62;
/// Index of the internal "not a character" output.
pub(crate) const REJECT: usize = NUM_CLASSES;
/// Outputs of the network: the characters plus "not a character".
pub(crate) const NUM_OUTPUTS: usize = NUM_CLASSES + 1;
/// Floats in one crop.
pub(crate) const CROP_LEN: usize = CROP_PX * CROP_PX;

/// The skeleton font of this crate (the engine's `fonts/hershey_simplex.json`).
pub(crate) const DEFAULT_SKELETON_FONT: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/fonts/hershey_simplex.json");
/// Where `telligram train-scorer` writes by default: the weights the engine embeds.
pub const DEFAULT_WEIGHTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scorer.safetensors");

/// Where `telligram train-scorer --shipped-faces 4` writes the outline fonts' weights.
pub const OUTLINE_WEIGHTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scorer_outline.safetensors");

/// The trained weights shipped in `assets/` (see README, "Readability scorer").
static EMBEDDED_WEIGHTS: &[u8] = include_bytes!("../../assets/scorer.safetensors");
/// The outline fonts' weights: the same recipe with the shipped faces that
/// no Debian training font has added (README, "Readability scorer").
static EMBEDDED_OUTLINE_WEIGHTS: &[u8] = include_bytes!("../../assets/scorer_outline.safetensors");

/// Errors of the scorer.
#[derive(Debug, thiserror::Error)]
pub enum ScorerError {
    /// A libtorch call failed.
    #[error("torch: {0}")]
    Torch(#[from] tch::TchError),
    /// The weights are missing a variable, have a wrong shape, or cannot be read.
    #[error("weights: {0}")]
    Weights(String),
    /// A training setting or input that cannot be used.
    #[error("input: {0}")]
    Input(String),
    /// A font (a training font or the skeleton font) could not be read or lacks a glyph.
    #[error("font: {0}")]
    Font(String),
    /// Reading or writing a file failed.
    #[error("io: {0}")]
    Io(String),
}

/// Index of `ch` in `CLASSES`, if it is one.
pub fn class_index(ch: char) -> Option<usize> {
    CLASSES.find(ch).filter(|_| ch.is_ascii_alphanumeric())
}

/// The character of class `index` (`'\u{FFFD}'` for the reject output).
pub(crate) fn class_char(index: usize) -> char {
    CLASSES
        .as_bytes()
        .get(index)
        .map(|&b| b as char)
        .unwrap_or('\u{FFFD}')
}

/// A trained character classifier (CPU).
pub struct Scorer {
    // Keeps the variables alive; `net` refers to them.
    _vs: nn::VarStore,
    net: model::Net,
}

impl Scorer {
    /// A scorer with freshly initialised (untrained) weights.
    pub fn untrained() -> Scorer {
        let vs = nn::VarStore::new(Device::Cpu);
        let net = model::Net::new(&vs.root());
        Scorer { _vs: vs, net }
    }

    /// Loads weights saved by [`train_scorer`](crate::train_scorer) (`.safetensors`).
    pub fn load(path: impl AsRef<Path>) -> Result<Scorer, ScorerError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| ScorerError::Io(format!("{}: {e}", path.display())))?;
        Scorer::from_bytes(&bytes)
    }

    /// The scorer with the skeleton font's weights shipped in `assets/`.
    pub fn embedded() -> Result<Scorer, ScorerError> {
        Self::from_bytes(EMBEDDED_WEIGHTS)
    }

    /// The shipped scorer that judges letters drawn in `font` (`layout.font`;
    /// Stage 2's choices, the report's readability, the app's Realize): the
    /// skeleton font's weights for the Hershey font, the outline fonts'
    /// weights (which also learnt League Spartan Black and Dancing Script)
    /// for any other. Stage 1's readability term optimises against
    /// [`Scorer::embedded`] whatever the font: as its target the more
    /// lenient outline weights let letters deform further and cost 1.5–6.6
    /// points of Tesseract (README, "Readability scorer").
    pub fn for_font(font: &str) -> Result<Scorer, ScorerError> {
        if crate::font::is_hershey(font) {
            Self::embedded()
        } else {
            Self::from_bytes(EMBEDDED_OUTLINE_WEIGHTS)
        }
    }

    /// Loads weights from the bytes of a `.safetensors` file (for `include_bytes!`).
    /// Every variable of the network must be present with its exact shape.
    pub fn from_bytes(bytes: &[u8]) -> Result<Scorer, ScorerError> {
        let st =
            safetensors::SafeTensors::deserialize(bytes).map_err(|e| ScorerError::Weights(e.to_string()))?;
        let mut scorer = Scorer::untrained();
        tch::no_grad(|| -> Result<(), ScorerError> {
            for (name, mut var) in scorer._vs.variables() {
                let view = st
                    .tensor(&name)
                    .map_err(|e| ScorerError::Weights(format!("{name}: {e}")))?;
                let src = Tensor::try_from(view)?;
                if src.size() != var.size() || src.kind() != Kind::Float {
                    return Err(ScorerError::Weights(format!(
                        "{name}: expected {:?} f32, found {:?} {:?}",
                        var.size(),
                        src.size(),
                        src.kind()
                    )));
                }
                var.f_copy_(&src)?;
            }
            Ok(())
        })?;
        // Trained weights are only read: gradients flow to the crops alone.
        scorer._vs.freeze();
        Ok(scorer)
    }

    /// Saves the weights (`.safetensors`).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ScorerError> {
        Ok(self._vs.save(path)?)
    }

    pub(crate) fn var_store(&self) -> &nn::VarStore {
        &self._vs
    }

    pub(crate) fn net(&self) -> &model::Net {
        &self.net
    }

    /// Softmax over all outputs, `[N, NUM_OUTPUTS]`, for crops given as a float
    /// tensor of shape `[N, 1, 32, 32]`, `[N, 32, 32]` or `[N, 1024]` (values in [0, 1]).
    pub fn softmax_tensor(&self, crops: &Tensor) -> Result<Tensor, ScorerError> {
        let size = crops.size();
        let n = *size
            .first()
            .ok_or_else(|| ScorerError::Input("a 0-d tensor is not a batch of crops".into()))?;
        let per: i64 = size.iter().skip(1).product();
        if per != CROP_LEN as i64 || size.len() < 2 || size.len() > 4 {
            return Err(ScorerError::Input(format!(
                "crops must be [N, 1, 32, 32], got {size:?}"
            )));
        }
        if n == 0 {
            return Ok(Tensor::zeros([0, NUM_OUTPUTS as i64], (Kind::Float, Device::Cpu)));
        }
        tch::no_grad(|| {
            let xs = crops
                .f_to_device(Device::Cpu)?
                .f_to_kind(Kind::Float)?
                .f_reshape([n, 1, CROP_PX as i64, CROP_PX as i64])?;
            let logits = self.net.f_forward(&xs, false)?;
            Ok(logits.f_softmax(-1, Kind::Float)?)
        })
    }

    /// Softmax over all outputs, row-major `N * NUM_OUTPUTS`, for `N` crops of
    /// `CROP_LEN` floats each.
    pub fn softmax(&self, crops: &[f32]) -> Result<Vec<f32>, ScorerError> {
        if !crops.len().is_multiple_of(CROP_LEN) {
            return Err(ScorerError::Input(format!(
                "{} floats is not a whole number of 32×32 crops",
                crops.len()
            )));
        }
        let n = (crops.len() / CROP_LEN) as i64;
        let xs = Tensor::f_from_slice(crops)?.f_reshape([n, 1, CROP_PX as i64, CROP_PX as i64])?;
        let p = self.softmax_tensor(&xs)?;
        Ok(Vec::<f32>::try_from(p.f_flatten(0, -1)?)?)
    }

    /// Top-1 character (of the 62; the reject output is skipped) and its
    /// probability for each crop.
    pub fn classify(&self, crops: &[f32]) -> Result<Vec<(char, f32)>, ScorerError> {
        Ok(self.softmax(crops)?.chunks(NUM_OUTPUTS).map(top1).collect())
    }

    /// [`Scorer::classify`] for a crop tensor (see [`Scorer::softmax_tensor`]).
    pub fn classify_tensor(&self, crops: &Tensor) -> Result<Vec<(char, f32)>, ScorerError> {
        let p = self.softmax_tensor(crops)?;
        let v = Vec::<f32>::try_from(p.f_flatten(0, -1)?)?;
        Ok(v.chunks(NUM_OUTPUTS).map(top1).collect())
    }

    /// P(`chars[i]` | crop `i`). `chars` has one character per crop, or a single
    /// character for all of them. Characters outside `CLASSES` get 1.0.
    pub fn probs(&self, crops: &[f32], chars: &[char]) -> Result<Vec<f32>, ScorerError> {
        let n = crops.len() / CROP_LEN;
        if chars.len() != n && chars.len() != 1 {
            return Err(ScorerError::Input(format!(
                "{} characters for {n} crops",
                chars.len()
            )));
        }
        let p = self.softmax(crops)?;
        Ok(p.chunks(NUM_OUTPUTS)
            .enumerate()
            .map(|(i, row)| {
                let ch = if chars.len() == 1 { chars[0] } else { chars[i] };
                class_index(ch).map_or(1.0, |k| row[k])
            })
            .collect())
    }

    /// P(`chars[k]` | crop `k`) as `readable_prob` counts it, and, when
    /// `with_grad`, d(Σ_k −log P_k)/d crop (`N * CROP_LEN`, row-major) for the
    /// readability term of Stage 1. Characters outside `CLASSES` get
    /// probability 1 and no gradient.
    pub fn readability_and_grad(
        &self,
        crops: &[f32],
        chars: &[char],
        with_grad: bool,
    ) -> Result<(Vec<f32>, Option<Vec<f32>>), ScorerError> {
        let n = chars.len();
        if crops.len() != n * CROP_LEN {
            return Err(ScorerError::Input(format!(
                "{} floats for {n} crops of {CROP_LEN}",
                crops.len()
            )));
        }
        if n == 0 {
            return Ok((Vec::new(), with_grad.then(Vec::new)));
        }
        let mut accept = vec![0.0f32; n * NUM_OUTPUTS];
        let mut known = vec![0.0f32; n];
        for (k, &ch) in chars.iter().enumerate() {
            let classes = readable_classes(ch);
            known[k] = if classes.is_empty() { 0.0 } else { 1.0 };
            for c in classes {
                accept[k * NUM_OUTPUTS + c] = 1.0;
            }
        }
        let side = CROP_PX as i64;
        let xs = Tensor::f_from_slice(crops)?.f_reshape([n as i64, 1, side, side])?;
        let xs = if with_grad { xs.set_requires_grad(true) } else { xs };
        let accept = Tensor::f_from_slice(&accept)?.f_reshape([n as i64, NUM_OUTPUTS as i64])?;
        let known_t = Tensor::f_from_slice(&known)?;
        let forward = || -> Result<Tensor, ScorerError> {
            let logp = self.net.f_forward(&xs, false)?.f_log_softmax(-1, Kind::Float)?;
            // −∞ (numerically) where a class does not count as reading the letter.
            let masked = logp.f_add(&((&accept - 1.0) * 1e4))?;
            Ok(masked.f_logsumexp([1], false)?)
        };
        let log_p = if with_grad {
            forward()?
        } else {
            tch::no_grad(forward)?
        };
        let p: Vec<f32> = Vec::<f32>::try_from(log_p.f_exp()?.f_detach()?)?;
        let p: Vec<f32> = p
            .iter()
            .zip(&known)
            .map(|(&v, &k)| if k > 0.0 { v.clamp(0.0, 1.0) } else { 1.0 })
            .collect();
        if !with_grad {
            return Ok((p, None));
        }
        let loss = -(log_p * known_t).f_sum(Kind::Float)?;
        loss.f_backward()?;
        let g = Vec::<f32>::try_from(xs.grad().f_flatten(0, -1)?)?;
        Ok((p, Some(g)))
    }
}

fn top1(row: &[f32]) -> (char, f32) {
    let (k, p) = row[..NUM_CLASSES.min(row.len())]
        .iter()
        .enumerate()
        .fold(
            (0, f32::MIN),
            |best, (k, &p)| if p > best.1 { (k, p) } else { best },
        );
    (class_char(k), p)
}

/// Characters the skeleton font draws identically (Hershey Simplex `I` and `l`
/// are the same vertical bar), so a Stage 2 glyph of one cannot be told from
/// the other by any classifier.
pub(crate) const SKELETON_TWINS: &[(char, char)] = &[('I', 'l')];

/// The classes that count as reading `ch`: the character itself, its other
/// case (crops are judged in the image frame, where `o` and `O`, `s` and `S`
/// ... differ only in size, which a crop no longer shows, and readers and
/// OCR are judged case-insensitively) and its `SKELETON_TWINS` partner.
/// Empty outside `CLASSES`.
pub fn readable_classes(ch: char) -> Vec<usize> {
    let Some(k) = class_index(ch) else {
        return Vec::new();
    };
    let mut out = vec![k];
    let other = if ch.is_ascii_lowercase() {
        ch.to_ascii_uppercase()
    } else {
        ch.to_ascii_lowercase()
    };
    let twin = SKELETON_TWINS.iter().find_map(|&(a, b)| {
        if a == ch {
            Some(b)
        } else if b == ch {
            Some(a)
        } else {
            None
        }
    });
    for c in [Some(other), twin].into_iter().flatten() {
        if let Some(i) = class_index(c) {
            if !out.contains(&i) {
                out.push(i);
            }
        }
    }
    out
}

/// P(`ch`) from a softmax row for readability: the summed probability of
/// [`readable_classes`]; 1.0 outside [`CLASSES`].
pub(crate) fn readable_prob(row: &[f32], ch: char) -> f32 {
    let classes = readable_classes(ch);
    if classes.is_empty() {
        return 1.0;
    }
    classes
        .iter()
        .map(|&i| row.get(i).copied().unwrap_or(0.0))
        .sum::<f32>()
        .min(1.0)
}

impl Readability for Scorer {
    /// Crops every candidate in the image frame ([`crop_ink`]; `frame` is not
    /// used: a reader sees the glyph as it stands, not in its font frame) and
    /// scores them in one forward pass. The score is `readable_prob`. A character outside `CLASSES`
    /// (space, punctuation, ...) gets 1.0 for every candidate; if the network
    /// fails (it should not) every candidate gets 0.
    fn probabilities(&self, candidates: &[MaskRect<'_>], _frame: &FontFrame, ch: char) -> Vec<f32> {
        if class_index(ch).is_none() {
            return vec![1.0; candidates.len()];
        }
        if candidates.is_empty() {
            return Vec::new();
        }
        let crops: Vec<f32> = candidates.iter().flat_map(crop_ink).collect();
        match self.softmax(&crops) {
            Ok(p) => p.chunks(NUM_OUTPUTS).map(|row| readable_prob(row, ch)).collect(),
            Err(_) => vec![0.0; candidates.len()],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scorer::glyphs::{load_fonts, load_skeleton, DEFAULT_FONT_DIR, HELDOUT_FONTS};
    use crate::scorer::render::{render_mask, Canvas, Style};

    fn trained() -> Scorer {
        let bytes = std::fs::read(DEFAULT_WEIGHTS).expect("trained weights next to Cargo.toml");
        assert!(bytes.len() < 5 << 20, "weights over 5 MB");
        Scorer::from_bytes(&bytes).expect("weights load")
    }

    #[test]
    fn scorer_is_send() {
        // `tch::Tensor` is `Send` but not `Sync`: move a scorer into a thread,
        // or give each thread its own.
        fn send<T: Send>() {}
        send::<Scorer>();
    }

    #[test]
    fn classes_are_consistent() {
        assert_eq!(CLASSES.len(), NUM_CLASSES);
        for (i, ch) in CLASSES.chars().enumerate() {
            assert_eq!(class_index(ch), Some(i));
            assert_eq!(class_char(i), ch);
        }
        assert_eq!(class_index(' '), None);
        assert_eq!(class_index('é'), None);
    }

    #[test]
    fn weights_load_and_bad_weights_are_errors() {
        let _ = Scorer::load(DEFAULT_WEIGHTS).expect("load from path");
        let _ = trained();
        assert!(Scorer::from_bytes(b"not safetensors").is_err());
        assert!(Scorer::load("/nonexistent/scorer.safetensors").is_err());
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let s = Scorer::untrained();
        assert!(s.classify(&[0.0; 1000]).is_err());
        assert!(s.probs(&[0.0; 2 * CROP_LEN], &['a', 'b', 'c']).is_err());
        assert!(s.classify(&[]).expect("empty batch").is_empty());
        let t = Tensor::zeros([2, 3, 32, 32], (Kind::Float, Device::Cpu));
        assert!(s.classify_tensor(&t).is_err());
        let t = Tensor::zeros([2, 32, 32], (Kind::Float, Device::Cpu));
        assert_eq!(s.classify_tensor(&t).expect("[N,32,32]").len(), 2);
    }

    #[test]
    fn heldout_font_clean_top1_at_least_95_percent() {
        // Top-1 as a reader of lone upright glyphs counts it: either case
        // (in the image frame `o` and `O` differ only in size, which a crop
        // cropped to its ink no longer shows).
        let scorer = trained();
        let fonts =
            load_fonts(Path::new(DEFAULT_FONT_DIR), HELDOUT_FONTS).expect("Noto fonts (fonts-noto-core)");
        let mut crops = Vec::new();
        let mut want = Vec::new();
        for set in &fonts {
            for g in &set.glyphs {
                let canvas = Canvas::new(128, g.advance, [0.0, 0.0]);
                crops.extend(canvas.crop(&render_mask(g, &Style::clean(0.0), &canvas)));
                want.push(g.ch);
            }
        }
        let got = scorer.classify(&crops).expect("classify");
        let wrong: Vec<(char, char)> = want
            .iter()
            .zip(&got)
            .filter(|(w, g)| !class_index(g.0).is_some_and(|k| readable_classes(**w).contains(&k)))
            .map(|(w, g)| (*w, g.0))
            .collect();
        let acc = 1.0 - wrong.len() as f64 / want.len() as f64;
        assert!(
            acc >= 0.95,
            "held-out accuracy {acc:.3}; confusions (want, got): {wrong:?}"
        );
    }

    /// Either-case top-1 of `scorer` on the clean glyphs of `set`.
    fn clean_either_case(scorer: &Scorer, set: &glyphs::GlyphSet) -> f64 {
        let mut crops = Vec::new();
        for g in &set.glyphs {
            let canvas = Canvas::new(128, g.advance, [0.0, 0.0]);
            crops.extend(canvas.crop(&render_mask(g, &Style::clean(0.0), &canvas)));
        }
        let got = scorer.classify(&crops).expect("classify");
        let right = set
            .glyphs
            .iter()
            .zip(&got)
            .filter(|(w, g)| class_index(g.0).is_some_and(|k| readable_classes(w.ch).contains(&k)))
            .count();
        right as f64 / set.glyphs.len() as f64
    }

    #[test]
    fn each_fonts_scorer_reads_the_shipped_faces() {
        // The outline fonts' weights learnt the two shipped faces that no
        // Debian training font has; the skeleton font's weights did not.
        // Measured, either case on clean glyphs with the outline weights:
        // 1.000 / 1.000 / 0.984 / 0.984 / 0.984 / 0.968 (DejaVu Sans,
        // Liberation Serif, League Spartan Black, Dancing Script, DejaVu Sans
        // Mono, EB Garamond);
        // League Spartan Black 0.968 and Dancing Script 0.661 with the
        // skeleton font's weights.
        let outline = Scorer::for_font("Dancing Script").expect("outline weights");
        let hershey = Scorer::for_font(crate::font::HERSHEY).expect("skeleton weights");
        for set in glyphs::load_shipped(&crate::font::SHIPPED_FONTS).expect("shipped fonts") {
            let acc = clean_either_case(&outline, &set);
            assert!(acc >= 0.9, "{}: {acc:.3} with the outline weights", set.name);
        }
        for set in glyphs::load_shipped(&glyphs::SHIPPED_EXTRA_FACES).expect("shipped faces") {
            let (o, h) = (
                clean_either_case(&outline, &set),
                clean_either_case(&hershey, &set),
            );
            assert!(
                o > h,
                "{}: outline weights {o:.3}, skeleton weights {h:.3}",
                set.name
            );
        }
    }

    #[test]
    fn skeleton_a_reads_as_a_through_the_readability_trait() {
        let scorer = trained();
        let skel = load_skeleton(Path::new(DEFAULT_SKELETON_FONT)).expect("skeleton font");
        let g = &skel.glyphs[class_index('A').unwrap_or(0)];
        // Output image: letter at 5 px per font unit; its mask rectangle starts
        // at pixel (60, 70), where the crop square's corner lands.
        let s = 5.0;
        let canvas = Canvas::new(185, g.advance, [0.0, 0.0]);
        let ink = render_mask(g, &Style::clean(1.5), &canvas);
        let [ox, oy] = [0.0f64; 2]; // the frame is not used by image-frame crops
        let (x0, y0) = (60usize, 70usize);
        let frame = FontFrame {
            to_pixels: kurbo::Affine::new([s, 0.0, 0.0, s, 60.0 - ox * s, 70.0 - oy * s]),
            advance: g.advance,
        };
        let mask = MaskRect {
            x0,
            y0,
            width: canvas.size,
            height: canvas.size,
            ink: &ink,
        };
        let empty = vec![false; 50 * 50];
        let blank = MaskRect {
            x0: 0,
            y0: 0,
            width: 50,
            height: 50,
            ink: &empty,
        };
        let pa = scorer.probabilities(&[mask.clone(), blank], &frame, 'A');
        let pb = scorer.probabilities(std::slice::from_ref(&mask), &frame, 'B');
        assert!(pa[0] > 0.8, "P(A | skeleton A) = {}", pa[0]);
        assert!(pb[0] < 0.05, "P(B | skeleton A) = {}", pb[0]);
        assert!(pa[1] < 0.5, "P(A | empty) = {}", pa[1]);
        assert_eq!(scorer.probabilities(&[mask], &frame, ' '), vec![1.0]);
        // Skeleton `l` (the same bar as `I`) reads as `l` through the trait.
        let l = &skel.glyphs[class_index('l').unwrap_or(0)];
        let canvas = Canvas::new(185, l.advance, [0.0, 0.0]);
        let ink = render_mask(l, &Style::clean(1.5), &canvas);
        let [ox, oy] = [0.0f64; 2];
        let frame = FontFrame {
            to_pixels: kurbo::Affine::new([s, 0.0, 0.0, s, 60.0 - ox * s, 70.0 - oy * s]),
            advance: l.advance,
        };
        let mask = MaskRect {
            x0,
            y0,
            width: canvas.size,
            height: canvas.size,
            ink: &ink,
        };
        let pl = scorer.probabilities(&[mask], &frame, 'l');
        assert!(pl[0] > 0.8, "P(l | skeleton l) = {}", pl[0]);
        assert!(scorer.probabilities(&[], &frame, 'A').is_empty());
    }
}

//! The character classifier: a small CNN over 32×32 image-frame crops (the
//! glyph upright, cropped to its ink, in a square; see [`super::crop`]).
//!
//! Layout (input `[N, 1, 32, 32]`, ink = 1, paper = 0):
//!
//! | block | op                                     | output       |
//! |-------|----------------------------------------|--------------|
//! | c0    | conv 3×3, 1→16, BN, ReLU, max-pool 2   | 16 × 16 × 16 |
//! | c1    | conv 3×3, 16→32, BN, ReLU, max-pool 2  | 32 × 8 × 8   |
//! | c2    | conv 3×3, 32→64, BN, ReLU              | 64 × 8 × 8   |
//! | c3    | conv 3×3, 64→64, BN, ReLU, max-pool 2  | 64 × 4 × 4   |
//! | fc1   | dropout, linear 1024→256, ReLU         | 256          |
//! | fc2   | dropout, linear 256→63                 | 63 logits    |
//!
//! The spatial layout is flattened rather than globally pooled so that the
//! position and size cues of the em box (x-height versus cap height, descenders)
//! reach the classifier. About 0.34 M parameters (≈ 1.4 MB as f32), ≈ 5 M
//! multiply-adds per crop, so it trains in minutes on two CPU cores.
//!
//! Every op goes through tch's fallible `f_*` functions, so a malformed input
//! is an error, never a panic.

use tch::{nn, TchError, Tensor};

use super::{CROP_PX, NUM_OUTPUTS};

/// Channels of the conv blocks, and whether each block ends with a 2×2 max-pool.
const BLOCKS: [(i64, bool); 4] = [(16, true), (32, true), (64, false), (64, true)];
/// Width of the hidden fully-connected layer.
const HIDDEN: i64 = 256;
/// Dropout before each linear layer (training only).
const DROPOUT: f64 = 0.3;
const BN_MOMENTUM: f64 = 0.1;
const BN_EPS: f64 = 1e-5;

struct ConvBlock {
    conv: nn::Conv2D,
    bn: nn::BatchNorm,
    pool: bool,
}

/// The network. Its variables live in the `VarStore` it was built from.
pub(crate) struct Net {
    blocks: Vec<ConvBlock>,
    fc1: nn::Linear,
    fc2: nn::Linear,
}

impl Net {
    /// Creates the variables of the network under `root` (names `c0.conv.weight`,
    /// `c0.bn.running_mean`, ..., `fc2.bias`), freshly initialised.
    pub(crate) fn new(root: &nn::Path) -> Net {
        Net::with_arch(root, &BLOCKS, HIDDEN)
    }

    /// A variant with other conv blocks `(channels, pool)` and hidden width
    /// (for experiments; the shipped weights use [`Net::new`]).
    pub(crate) fn with_arch(root: &nn::Path, arch: &[(i64, bool)], hidden: i64) -> Net {
        let mut blocks = Vec::with_capacity(arch.len());
        let mut in_ch = 1;
        let mut side = CROP_PX as i64;
        for (i, &(out_ch, pool)) in arch.iter().enumerate() {
            let p = root / format!("c{i}");
            let conv_cfg = nn::ConvConfig {
                padding: 1,
                bias: false,
                ..Default::default()
            };
            let conv = nn::conv2d(&p / "conv", in_ch, out_ch, 3, conv_cfg);
            let bn = nn::batch_norm2d(&p / "bn", out_ch, Default::default());
            blocks.push(ConvBlock { conv, bn, pool });
            in_ch = out_ch;
            if pool {
                side /= 2;
            }
        }
        let flat = in_ch * side * side;
        let fc1 = nn::linear(root / "fc1", flat, hidden, Default::default());
        let fc2 = nn::linear(root / "fc2", hidden, NUM_OUTPUTS as i64, Default::default());
        Net { blocks, fc1, fc2 }
    }

    /// Logits `[N, NUM_OUTPUTS]` for crops `[N, 1, CROP_PX, CROP_PX]` (float, CPU).
    /// `train` selects batch statistics and dropout.
    pub(crate) fn f_forward(&self, xs: &Tensor, train: bool) -> Result<Tensor, TchError> {
        let mut x = xs.shallow_clone();
        for b in &self.blocks {
            x = x.f_conv2d(&b.conv.ws, b.conv.bs.as_ref(), [1, 1], [1, 1], [1, 1], 1)?;
            x = x.f_batch_norm(
                b.bn.ws.as_ref(),
                b.bn.bs.as_ref(),
                Some(&b.bn.running_mean),
                Some(&b.bn.running_var),
                train,
                BN_MOMENTUM,
                BN_EPS,
                false,
            )?;
            x = x.f_relu()?;
            if b.pool {
                x = x.f_max_pool2d([2, 2], [2, 2], [0, 0], [1, 1], false)?;
            }
        }
        let x = x.f_flatten(1, -1)?.f_dropout(DROPOUT, train)?;
        let x = x.f_linear(&self.fc1.ws, self.fc1.bs.as_ref())?.f_relu()?;
        let x = x.f_dropout(DROPOUT, train)?;
        x.f_linear(&self.fc2.ws, self.fc2.bs.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{Device, Kind};

    #[test]
    fn shapes_and_size() {
        let vs = nn::VarStore::new(Device::Cpu);
        let net = Net::new(&vs.root());
        let xs = Tensor::zeros([3, 1, CROP_PX as i64, CROP_PX as i64], (Kind::Float, Device::Cpu));
        let ys = tch::no_grad(|| net.f_forward(&xs, false)).expect("forward");
        assert_eq!(ys.size(), vec![3, NUM_OUTPUTS as i64]);
        let params: i64 = vs.trainable_variables().iter().map(|t| t.numel() as i64).sum();
        assert!(params < 1_250_000, "{params} parameters: weights over 5 MB");
        // A wrong shape is an error, not a panic.
        let bad = Tensor::zeros([2, 3, 7], (Kind::Float, Device::Cpu));
        assert!(tch::no_grad(|| net.f_forward(&bad, false)).is_err());
    }
}

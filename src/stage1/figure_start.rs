//! A start laid out in the figure: before the first iteration, the prior's
//! clean estimate of the text's row is split into one part per letter, in
//! reading order (lines top to bottom, letters left to right, each letter a
//! share of its line's part as wide as the letter), and every letter is placed
//! on its part, scaled to it within a readable aspect.
//!
//! From a row of letters the figure has to be pulled out by the prior, and the
//! letters pile into its heaviest parts (the `l` of `camel` laid on the `e`).
//! Started in their own parts, they have a place each from the first step.
//! Any prior answers the estimate, so neural priors get the same start.

use tch::{Device, Tensor};

use super::arrangement::{self, template_box, LetterStatic};
use super::morphology::to_vec;
use super::state::State;
use crate::error::Result;
use crate::layout::{Layout, Pose};
use crate::params::Params;
use crate::prior::schedule::alpha_bar;
use crate::prior::{Condition, ScorePrior};

/// The diffusion time the row is noised to (without noise) for the estimate:
/// noisy enough that the prior answers with its figure rather than the row,
/// clean enough that it picks the silhouettes nearest the row. Measured on
/// the quality set (seed 0): 0.4 reads 70.9 % with the final calligram's IoU
/// 0.670, 0.6 69.3 % at 0.670, 0.8 69.8 % at 0.668 (and less in place).
const ESTIMATE_T: f64 = 0.4;
/// The widest a placed letter may be against its template, and the narrowest
/// (its inverse): the placement stays well inside the pose limits.
const MAX_START_ASPECT: f64 = 1.5;
/// The share of a part's pixels cut off each side when its box is measured,
/// so a stray pixel or a thin leg does not stretch the letter.
const BOX_QUANTILE: f64 = 0.05;
/// The figure estimate must cover at least this share of the canvas.
const MIN_FIGURE_SHARE: f64 = 0.02;

/// Moves every letter of `lay` onto its part of the prior's figure. Leaves the
/// layout as it is when the estimate has no figure to split.
pub(crate) fn fit(
    lay: &mut Layout,
    letters: &[LetterStatic],
    params: &Params,
    prior: &dyn ScorePrior,
    cond: &Condition,
    device: Device,
) -> Result<()> {
    let res = params.stage1.resolution;
    if lay.letters.is_empty() || letters.len() != lay.letters.len() {
        return Ok(());
    }
    let row = State {
        iteration: 0,
        seed: 0,
        base_scale: lay.base_scale,
        particles: vec![arrangement::layout_particle(lay, letters, &[])],
    };
    let occ = arrangement::occupancy_at(params, letters, &row, 0, res);
    let ab = alpha_bar(ESTIMATE_T);
    let flat: Vec<f32> = occ.iter().map(|v| (2.0 * v - 1.0) * ab.sqrt() as f32).collect();
    let x = Tensor::f_from_slice(&flat)?
        .f_reshape([1, 1, res as i64, res as i64])?
        .f_to_device(device)?;
    let x0 = tch::no_grad(|| prior.predict_x0(&x, ab, cond))?;
    let figure: Vec<bool> = to_vec(&x0).iter().map(|&v| v > 0.0).collect();
    if figure.len() != res * res {
        return Ok(());
    }
    let boxes = split(&figure, res, lay, letters, params);
    for (placed, (st, part)) in lay.letters.iter_mut().zip(letters.iter().zip(boxes)) {
        if let Some(b) = part {
            placed.pose = place(st, b, params, lay.base_scale);
        }
    }
    Ok(())
}

/// A part's box on the canvas (0–1 units): x0, y0, x1, y1.
type PartBox = [f64; 4];

/// One part of `figure` per letter, in reading order; `None` where a part is
/// empty (that letter stays where the layout put it).
fn split(
    figure: &[bool],
    res: usize,
    lay: &Layout,
    letters: &[LetterStatic],
    params: &Params,
) -> Vec<Option<PartBox>> {
    let mut out = vec![None; letters.len()];
    let total = figure.iter().filter(|&&v| v).count();
    if (total as f64) < MIN_FIGURE_SHARE * (res * res) as f64 {
        return out;
    }
    let line_ids: Vec<usize> = {
        let mut ids: Vec<usize> = lay.letters.iter().map(|l| l.line).collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    };
    if line_ids.is_empty() {
        return out;
    }
    // Rows to lines, an equal share of the figure's pixels each.
    let row_mass: Vec<usize> = (0..res)
        .map(|y| figure[y * res..(y + 1) * res].iter().filter(|&&v| v).count())
        .collect();
    let row_cuts = cuts(&row_mass, &vec![1.0; line_ids.len()]);
    let pad = params.layout.stroke_radius;
    for (b, &line) in line_ids.iter().enumerate() {
        let (y_lo, y_hi) = (row_cuts[b], row_cuts[b + 1]);
        let members: Vec<usize> = (0..lay.letters.len())
            .filter(|&i| lay.letters[i].line == line)
            .collect();
        let widths: Vec<f64> = members
            .iter()
            .map(|&i| template_box(&letters[i].template).0 + 2.0 * pad)
            .collect();
        let col_mass: Vec<usize> = (0..res)
            .map(|x| (y_lo..y_hi).filter(|&y| figure[y * res + x]).count())
            .collect();
        let col_cuts = cuts(&col_mass, &widths);
        for (m, &i) in members.iter().enumerate() {
            let (x_lo, x_hi) = (col_cuts[m], col_cuts[m + 1]);
            let mut xs = Vec::new();
            let mut ys = Vec::new();
            for y in y_lo..y_hi {
                for x in x_lo..x_hi {
                    if figure[y * res + x] {
                        xs.push(x);
                        ys.push(y);
                    }
                }
            }
            if xs.len() < 4 {
                continue;
            }
            let (ax, bx) = quantile_range(&mut xs);
            let (ay, by) = quantile_range(&mut ys);
            let r = res as f64;
            out[i] = Some([
                ax as f64 / r,
                ay as f64 / r,
                (bx + 1) as f64 / r,
                (by + 1) as f64 / r,
            ]);
        }
    }
    out
}

/// Cuts `mass` (per index) into `weights.len()` runs holding shares of the
/// total proportional to `weights`: the run boundaries, first 0, last
/// `mass.len()`.
fn cuts(mass: &[usize], weights: &[f64]) -> Vec<usize> {
    let total: usize = mass.iter().sum();
    let wsum: f64 = weights.iter().sum::<f64>().max(1e-12);
    let mut out = vec![0];
    let mut acc = 0usize;
    let mut idx = 0usize;
    let mut target = 0.0;
    for w in &weights[..weights.len().saturating_sub(1)] {
        target += w / wsum * total as f64;
        while idx < mass.len() && ((acc + mass[idx]) as f64) <= target {
            acc += mass[idx];
            idx += 1;
        }
        // The index where the share is crossed goes to whichever side it
        // leaves nearer its target.
        if idx < mass.len() && target - acc as f64 > (acc + mass[idx]) as f64 - target {
            acc += mass[idx];
            idx += 1;
        }
        out.push(idx);
    }
    out.push(mass.len());
    out
}

/// The range of `v` with `BOX_QUANTILE` cut from each end.
fn quantile_range(v: &mut [usize]) -> (usize, usize) {
    v.sort_unstable();
    let n = v.len();
    let lo = ((n as f64 * BOX_QUANTILE) as usize).min(n - 1);
    let hi = ((n as f64 * (1.0 - BOX_QUANTILE)) as usize).min(n - 1).max(lo);
    (v[lo], v[hi])
}

/// The pose that puts letter `st`'s ink box (its joints plus the stroke
/// radius) on `b`, upright, within `MAX_START_ASPECT` of its own proportions
/// and the scale limits.
fn place(st: &LetterStatic, b: PartBox, params: &Params, base: f64) -> Pose {
    let pad = params.layout.stroke_radius;
    let (w, h, mid) = template_box(&st.template);
    let (gw, gh) = (w + 2.0 * pad, h + 2.0 * pad);
    let (bw, bh) = (b[2] - b[0], b[3] - b[1]);
    let (mut sx, sy) = (bw / gw, bh / gh);
    if st.thin {
        // A bar's width says nothing about the part: it takes the height.
        sx = sy;
    }
    // The part's proportions within the allowed ones, at the part's mean
    // size. Measured on the quality set's seed 0 (final IoU / top-5): a letter
    // fitted inside its part starts smaller and ends with less figure (0.647 /
    // 68 % against 0.670 / 84 %) and reads no better; capped at 1.25 times
    // that, it reads and shows the same (70.9 %, 0.670 / 81 %).
    let a = (sx / sy).clamp(1.0 / MAX_START_ASPECT, MAX_START_ASPECT);
    let s = (sx * sy).sqrt();
    let lo = base * params.stage1.min_scale;
    let hi = base * params.stage1.max_scale;
    let s = s.clamp(lo, hi);
    let (sx, sy) = (s * a.sqrt(), s / a.sqrt());
    let cx = (b[0] + b[2]) / 2.0;
    let cy = (b[1] + b[3]) / 2.0;
    // The pose maps the glyph's centre to (tx, ty); its ink box's centre
    // lies `mid - centre` from it, scaled.
    Pose::new(
        cx - sx * (mid.x - st.centre.x),
        cy - sy * (mid.y - st.centre.y),
        sx,
        sy,
        0.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_split_mass_in_proportion() {
        let mass = vec![1; 10];
        assert_eq!(cuts(&mass, &[1.0, 1.0]), vec![0, 5, 10]);
        assert_eq!(cuts(&mass, &[3.0, 1.0, 1.0]), vec![0, 6, 8, 10]);
        assert_eq!(cuts(&mass, &[1.0]), vec![0, 10]);
        // Empty columns on either side go with their neighbours.
        let mass = vec![0, 0, 2, 2, 2, 2, 0, 0];
        let c = cuts(&mass, &[1.0, 1.0]);
        assert_eq!(c, vec![0, 4, 8]);
    }

    #[test]
    fn quantile_range_drops_strays() {
        let mut v: Vec<usize> = (10..=29).collect();
        v.push(90);
        let (lo, hi) = quantile_range(&mut v);
        assert_eq!(lo, 11);
        assert!(hi < 90, "{hi}");
    }
}

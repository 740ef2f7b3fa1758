//! Does a result show its figure? Two measures the optimisation never sees:
//!
//! - [`ink_at`]: the final calligram as a viewer sees it from afar — its ink
//!   averaged down to a small square (the semantic resolution), so the white
//!   between letters and strokes counts in proportion; thresholded at one half
//!   it is compared with the prompt's silhouettes like Stage 1's occupancy.
//! - [`Ranker`]: the figure's rank among *every* name of the silhouette library
//!   by shape match. Both shapes are first cropped to their ink and scaled into
//!   the same square (aspect kept, centred), so only the shape counts, not where
//!   it sits or how large it is; a name's score is its best silhouette's IoU.
//!   Stage 1 is pulled towards the prompt's silhouettes only, never pushed away
//!   from the others, so a rank of 1 means the figure looks more like its prompt
//!   than like any of the library's other 4,000-odd things.

use std::collections::HashMap;

use crate::error::Result;
use crate::library::{Library, Mask, PromptMatch, SilhouetteSource};

/// Side of the square shapes are compared in by [`Ranker`].
pub(crate) const RANK_SIZE: usize = 48;

/// `ink` (`size`×`size`, row-major) averaged over blocks into a `res`×`res`
/// mask of ink fractions in [0, 1].
pub fn ink_at(ink: &[bool], size: usize, res: usize) -> Mask {
    let mut m = Mask::new(res);
    if size == 0 || res == 0 || ink.len() != size * size {
        return m;
    }
    let mut count = vec![0u32; res * res];
    let mut total = vec![0u32; res * res];
    for y in 0..size {
        let by = y * res / size;
        for x in 0..size {
            let b = by * res + x * res / size;
            total[b] += 1;
            count[b] += u32::from(ink[y * size + x]);
        }
    }
    for (v, (c, t)) in m.data.iter_mut().zip(count.iter().zip(&total)) {
        *v = if *t > 0 { *c as f32 / *t as f32 } else { 0.0 };
    }
    m
}

/// The mask's pixels above one half, cropped to their box and scaled (aspect
/// kept, centred, nearest sample) into a [`RANK_SIZE`] square of 0 and 1;
/// `None` when empty.
pub(crate) fn normalised(m: &Mask) -> Option<Mask> {
    let (x0, y0, x1, y1) = m.ink_box()?;
    let (bw, bh) = ((x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64);
    let n = RANK_SIZE as f64;
    let scale = bw.max(bh) / n;
    let (ox, oy) = ((n - bw / scale) / 2.0, (n - bh / scale) / 2.0);
    let mut out = Mask::new(RANK_SIZE);
    for (j, row) in out.data.chunks_mut(RANK_SIZE).enumerate() {
        for (i, v) in row.iter_mut().enumerate() {
            let sx = x0 as f64 + (i as f64 + 0.5 - ox) * scale;
            let sy = y0 as f64 + (j as f64 + 0.5 - oy) * scale;
            if sx >= x0 as f64 && sy >= y0 as f64 && sx < (x1 + 1) as f64 && sy < (y1 + 1) as f64 {
                *v = f32::from(u8::from(m.data[sy as usize * m.size + sx as usize] > 0.5));
            }
        }
    }
    Some(out)
}

/// Where a shape ranks among the library's names.
#[derive(Clone, Debug, PartialEq)]
pub struct Rank {
    /// 1 + the number of other names that match better.
    pub rank: usize,
    /// How many names were ranked.
    pub of: usize,
    /// The best IoU among the prompt's own silhouettes.
    pub iou: f64,
    /// The best-matching name overall.
    pub best_name: String,
    /// Its IoU.
    pub best_iou: f64,
}

/// Every library silhouette, normalised once, grouped by name.
pub struct Ranker<'a> {
    lib: &'a Library,
    /// (record index, normalised shape).
    shapes: Vec<(usize, Mask)>,
}

impl<'a> Ranker<'a> {
    /// Rasterises and normalises every record of `lib` (a few seconds for
    /// the embedded library).
    pub fn new(lib: &'a Library) -> Result<Self> {
        let mut shapes = Vec::with_capacity(lib.records().len());
        for (i, r) in lib.records().iter().enumerate() {
            let source = SilhouetteSource::Library(PromptMatch::direct(&r.name, vec![i]));
            let masks = source.rasterise(lib, 2 * RANK_SIZE, 0.0, 1)?;
            if let Some(s) = masks.first().and_then(normalised) {
                shapes.push((i, s));
            }
        }
        Ok(Ranker { lib, shapes })
    }

    /// The rank of `prompt`'s silhouettes (as the library resolves it) for
    /// the shape `m`; `None` when the prompt resolves to nothing or `m` is empty.
    pub fn rank(&self, prompt: &str, m: &Mask) -> Option<Rank> {
        let shape = normalised(m)?;
        let own = self.lib.resolve(prompt).ok()?;
        let records = self.lib.records();
        let own_names: Vec<&str> = own.entries.iter().map(|&i| records[i].name.as_str()).collect();
        let mut best: HashMap<&str, f64> = HashMap::new();
        let mut own_iou: Option<f64> = None;
        for (i, s) in &self.shapes {
            let v = shape.iou(s);
            if own.entries.contains(i) {
                own_iou = Some(own_iou.map_or(v, |o| o.max(v)));
            } else if !own_names.contains(&records[*i].name.as_str()) {
                let e = best.entry(records[*i].name.as_str()).or_insert(0.0);
                *e = e.max(v);
            }
        }
        let iou = own_iou?;
        let better = best.values().filter(|&&v| v > iou).count();
        let (best_name, best_iou) = best
            .iter()
            .map(|(n, v)| (n.to_string(), *v))
            .chain(std::iter::once((own.prompt.clone(), iou)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or_default();
        Some(Rank {
            rank: better + 1,
            of: best.len() + 1,
            iou,
            best_name,
            best_iou,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ink_is_averaged_per_block() {
        // 4×4 image, left half inked: 2×2 blocks of 1, 0.
        let ink: Vec<bool> = (0..16).map(|i| i % 4 < 2).collect();
        let m = ink_at(&ink, 4, 2);
        assert_eq!(m.data, vec![1.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn normalising_ignores_position_and_size() {
        let square = |size: usize, x0: usize, side: usize| {
            let mut m = Mask::new(size);
            for y in x0..x0 + side {
                for x in x0..x0 + side {
                    m.data[y * size + x] = 1.0;
                }
            }
            m
        };
        let a = normalised(&square(64, 3, 10)).unwrap();
        let b = normalised(&square(96, 40, 30)).unwrap();
        assert_eq!(a.iou(&b), 1.0);
        assert!(normalised(&Mask::new(8)).is_none());
    }
}

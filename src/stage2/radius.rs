//! Radius selection: candidate glyphs G_k(r) = Dilate(S_k, r) ∩ M_k, each
//! scored by w_read · readability + w_cov · coverage · (readability / best
//! readability of the letter), and the best one kept as
//! Ĝ_k = G_k(r_k) \ C_k.
//!
//! The scorer sees each candidate as it would be drawn (band removed), since
//! that is what must read; coverage is |G_k(r)| / |M_k| as in the paper.
//!
//! A candidate that closes a counter the thinnest candidate still has (the
//! eye of `e`, the bowl of `a`, the holes of `B`) is never chosen, whatever
//! the scorer says: a glyph keeps its template's holes.

use crate::readability::{FontFrame, MaskRect, Readability};

use super::raster::{BoxMask, PixRect};

/// One candidate radius and how it scored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CandidateScore {
    /// Filling radius in output pixels.
    pub radius: f32,
    /// The scorer's P(ch | glyph), in [0, 1]; 0 for an empty candidate.
    pub readability: f32,
    /// |G_k(r)| / |M_k|, in [0, 1].
    pub coverage: f32,
    /// readability_weight · readability + coverage_weight · coverage.
    pub score: f32,
    /// Open counters of the candidate (see [`BoxMask::counters`]).
    pub counters: usize,
}

/// A hole counts as an open counter when it covers at least this share of
/// the glyph's box.
pub const MIN_COUNTER_FRACTION: f64 = 0.01;

/// Letter k's region M_k as the selection reads it.
pub(crate) struct Region<'a> {
    /// Bounding box of M_k.
    pub rect: PixRect,
    /// Image width (row stride of the slices below).
    pub width: usize,
    pub labels: &'a [i32],
    /// Distance of each pixel to its nearest skeleton (its own inside M_k).
    pub dist: &'a [f32],
    /// The protection band C.
    pub band: &'a [bool],
    pub letter: i32,
}

/// What the scorer is asked about one letter.
pub(crate) struct Query<'a> {
    pub scorer: &'a dyn Readability,
    pub frame: &'a FontFrame,
    pub ch: char,
    pub readability_weight: f64,
    pub coverage_weight: f64,
}

/// The selection's result: scores per radius, the chosen index, its glyph
/// (cropped to its ink; empty when every candidate was empty) and warnings.
pub(crate) struct Selection {
    pub candidates: Vec<CandidateScore>,
    pub chosen: usize,
    pub glyph: BoxMask,
    pub warnings: Vec<String>,
}

/// Builds one candidate per radius (ascending), asks the scorer once for all
/// non-empty ones, and keeps the best score (ties: the smaller radius).
pub(crate) fn select(region: &Region<'_>, radii: &[f64], q: &Query<'_>) -> Selection {
    let mut warnings = Vec::new();
    // Region pixels once: (local index, distance, in band).
    let (rw, rect) = (region.rect.width(), region.rect);
    let mut pixels = Vec::new();
    for y in rect.y0..rect.y1 {
        for x in rect.x0..rect.x1 {
            let i = y * region.width + x;
            if region.labels[i] == region.letter {
                pixels.push(((y - rect.y0) * rw + x - rect.x0, region.dist[i], region.band[i]));
            }
        }
    }
    let area = pixels.len().max(1) as f64;
    let mut masks = Vec::with_capacity(radii.len());
    let mut coverage = Vec::with_capacity(radii.len());
    for &r in radii {
        let mut mask = BoxMask::empty_over(rect);
        let mut inside = 0usize;
        for &(i, d, in_band) in &pixels {
            if f64::from(d) <= r {
                inside += 1;
                mask.ink[i] = !in_band;
            }
        }
        masks.push(mask.cropped());
        coverage.push(inside as f64 / area);
    }
    let asked: Vec<usize> = (0..masks.len()).filter(|&i| masks[i].area() > 0).collect();
    let rects: Vec<MaskRect<'_>> = asked.iter().map(|&i| masks[i].as_rect()).collect();
    let mut readability = vec![0.0f64; masks.len()];
    if !rects.is_empty() {
        let probs = q.scorer.probabilities(&rects, q.frame, q.ch);
        if probs.len() != rects.len() {
            warnings.push(format!(
                "scorer returned {} values for {} candidates; missing ones count as 0",
                probs.len(),
                rects.len()
            ));
        }
        if probs.iter().any(|p| !p.is_finite()) {
            warnings.push("scorer returned non-finite values; they count as 0".to_string());
        }
        for (&i, &p) in asked.iter().zip(&probs) {
            readability[i] = if p.is_finite() {
                f64::from(p).clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
    }
    // Coverage counts in proportion to how readable a candidate is next to the
    // letter's most readable one: filling the region never buys an unreadable blob.
    let counters: Vec<usize> = masks.iter().map(|m| m.counters(MIN_COUNTER_FRACTION)).collect();
    // The thinnest drawn candidate shows the counters the template keeps here.
    let keep = asked.first().map_or(0, |&i| counters[i]);
    let best_read = readability.iter().copied().fold(0.0, f64::max).max(1e-6);
    let candidates: Vec<CandidateScore> = (0..masks.len())
        .map(|i| {
            let gate = readability[i] / best_read;
            let score = q.readability_weight * readability[i] + q.coverage_weight * coverage[i] * gate;
            CandidateScore {
                radius: radii[i] as f32,
                readability: readability[i] as f32,
                coverage: coverage[i] as f32,
                score: score as f32,
                counters: counters[i],
            }
        })
        .collect();
    let mut chosen = asked.first().copied().unwrap_or(0);
    for (i, c) in candidates.iter().enumerate() {
        // Empty candidates and candidates with closed counters never win.
        if masks[i].area() > 0 && c.counters >= keep && c.score > candidates[chosen].score {
            chosen = i;
        }
    }
    let glyph = masks.into_iter().nth(chosen).unwrap_or_default();
    Selection {
        candidates,
        chosen,
        glyph,
        warnings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scores a candidate by its height in pixels divided by 100: taller reads better.
    struct Tall;
    impl Readability for Tall {
        fn probabilities(&self, c: &[MaskRect<'_>], _: &FontFrame, _: char) -> Vec<f32> {
            c.iter().map(|m| m.height as f32 / 100.0).collect()
        }
    }

    struct Broken;
    impl Readability for Broken {
        fn probabilities(&self, _: &[MaskRect<'_>], _: &FontFrame, _: char) -> Vec<f32> {
            vec![f32::NAN]
        }
    }

    const FRAME: FontFrame = FontFrame {
        to_pixels: kurbo::Affine::IDENTITY,
        advance: 10.0,
    };

    /// A 20×20 image, all letter 0, distance = |x - 10|, band at column 15.
    fn fixture() -> (Vec<i32>, Vec<f32>, Vec<bool>) {
        let labels = vec![0; 400];
        let dist = (0..400).map(|i| ((i % 20) as f32 + 0.5 - 10.0).abs()).collect();
        let band = (0..400).map(|i| i % 20 == 15).collect();
        (labels, dist, band)
    }

    fn query<'a>(scorer: &'a dyn Readability, w_cov: f64) -> Query<'a> {
        Query {
            scorer,
            frame: &FRAME,
            ch: 'I',
            readability_weight: 1.0,
            coverage_weight: w_cov,
        }
    }

    #[test]
    fn coverage_grows_and_band_is_removed() {
        let (labels, dist, band) = fixture();
        let region = Region {
            rect: PixRect::full(20, 20),
            width: 20,
            labels: &labels,
            dist: &dist,
            band: &band,
            letter: 0,
        };
        let s = select(&region, &[1.0, 3.0, 6.0], &query(&Tall, 1.0));
        let cov: Vec<f32> = s.candidates.iter().map(|c| c.coverage).collect();
        assert_eq!(cov, vec![0.1, 0.3, 0.6]);
        // All read equally (height 20), so the widest wins on coverage.
        assert_eq!(s.chosen, 2);
        assert!(!s.glyph.contains(15, 3) && s.glyph.contains(14, 3));
        assert_eq!(s.glyph.area(), 20 * 11);
        assert!(s.warnings.is_empty());
    }

    #[test]
    fn ties_keep_the_smaller_radius_and_bad_scores_warn() {
        let (labels, dist, band) = fixture();
        let region = Region {
            rect: PixRect::full(20, 20),
            width: 20,
            labels: &labels,
            dist: &dist,
            band: &band,
            letter: 0,
        };
        let s = select(&region, &[1.0, 3.0], &query(&Tall, 0.0));
        assert_eq!(s.chosen, 0);
        let s = select(&region, &[1.0, 3.0], &query(&Broken, 0.0));
        assert_eq!(s.warnings.len(), 2, "{:?}", s.warnings);
        assert!(s.candidates.iter().all(|c| c.readability == 0.0));
        assert!(s.glyph.area() > 0);
    }

    #[test]
    fn empty_region_gives_empty_glyph() {
        let (labels, dist, band) = fixture();
        let region = Region {
            rect: PixRect::full(20, 20),
            width: 20,
            labels: &labels,
            dist: &dist,
            band: &band,
            letter: 3,
        };
        let s = select(&region, &[1.0], &query(&Tall, 1.0));
        assert_eq!(s.glyph.area(), 0);
        assert_eq!(s.candidates[0].score, 0.0);
    }
}

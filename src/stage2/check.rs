//! Input checks: everything [`super::realize`] refuses, refused up front with
//! a clear error instead of a panic later.

use kurbo::Point;

use super::Stage2Input;
use crate::error::Stage2Error;
use crate::params::MAX_OUTPUT_SIZE;

/// Checks sizes and geometry; returns each letter's segments (an edgeless
/// letter's joints become zero-length segments, i.e. dots).
pub(super) fn check_input(input: &Stage2Input) -> Result<Vec<Vec<[usize; 2]>>, Stage2Error> {
    let (w, h) = (input.width, input.height);
    if w == 0 || h == 0 {
        return Err(Stage2Error::EmptyImage { width: w, height: h });
    }
    if w > MAX_OUTPUT_SIZE || h > MAX_OUTPUT_SIZE {
        return Err(Stage2Error::TooLarge {
            width: w,
            height: h,
            limit: MAX_OUTPUT_SIZE,
        });
    }
    let n = w * h;
    if input.occupancy.len() != n {
        return Err(Stage2Error::SizeMismatch {
            what: "occupancy".into(),
            expected: n,
            got: input.occupancy.len(),
        });
    }
    if input.letters.is_empty() {
        return Err(Stage2Error::NoLetters);
    }
    let mut all = Vec::with_capacity(input.letters.len());
    for (k, l) in input.letters.iter().enumerate() {
        let bad = |reason: String| Stage2Error::InvalidLetter { letter: k, reason };
        if l.template.is_empty() {
            return Err(bad("has no joints".into()));
        }
        if l.joints.len() != l.template.len() {
            return Err(bad(format!(
                "{} joints but {} template joints",
                l.joints.len(),
                l.template.len()
            )));
        }
        if !l.support.is_empty() && l.support.len() != n {
            return Err(Stage2Error::SizeMismatch {
                what: format!("support of letter {k}"),
                expected: n,
                got: l.support.len(),
            });
        }
        let finite = |pts: &[Point]| pts.iter().all(|p| p.is_finite());
        if !finite(&l.joints) || !finite(&l.template) {
            return Err(bad("non-finite joint coordinates".into()));
        }
        if !l.frame.to_pixels.is_finite() || !l.frame.advance.is_finite() {
            return Err(bad("non-finite font frame".into()));
        }
        if !(l.stroke_radius.is_finite() && l.stroke_radius >= 0.0) {
            return Err(bad(format!(
                "stroke radius must be finite and >= 0, got {}",
                l.stroke_radius
            )));
        }
        if !l.radii.is_empty()
            && (l.radii.len() != l.edges.len() || !l.radii.iter().all(|r| r.is_finite() && *r >= 0.0))
        {
            return Err(bad(format!(
                "{} edge radii for {} edges, each finite and >= 0 wanted",
                l.radii.len(),
                l.edges.len()
            )));
        }
        let m = l.template.len();
        let mut segs = Vec::with_capacity(l.edges.len().max(1));
        for e in &l.edges {
            let (i, j) = (e[0] as usize, e[1] as usize);
            if i >= m || j >= m {
                return Err(bad(format!("edge {e:?} refers past its {m} joints")));
            }
            segs.push([i, j]);
        }
        if segs.is_empty() {
            segs = (0..m).map(|i| [i, i]).collect();
        }
        all.push(segs);
    }
    Ok(all)
}

//! From what Stage 1 left (an [`Arrangement`]: plain data) to Stage 2's input
//! — the occupancy and the letters' skeletons at output resolution — and the
//! realised glyphs as a [`Calligram`], which [`crate::export`] writes.

use std::time::Instant;

use kurbo::Point;

use crate::error::Result;
use crate::params::Params;
use crate::readability::{FontFrame, Readability};
use crate::stage1::Arrangement;
use crate::stage2::{self, LetterInput, Stage2Config, Stage2Input, Stage2Output};

/// A realised calligram: Stage 2's output plus what export needs.
pub struct Calligram {
    /// Side of the output image, px.
    pub size: usize,
    /// Stage 2's glyphs and measurements.
    pub output: Stage2Output,
    /// Stage 2 wall time, ms.
    pub stage2_ms: f64,
}

impl Calligram {
    /// The union of every glyph's ink, `size`×`size` row-major.
    pub fn ink(&self) -> Vec<bool> {
        let (w, h) = (self.output.width, self.output.height);
        let mut ink = vec![false; w * h];
        for l in &self.output.letters {
            for (x, y) in l.glyph.pixels() {
                if x < w && y < h {
                    ink[y * w + x] = true;
                }
            }
        }
        ink
    }

    /// How much of the Stage 1 occupancy `ink` (this calligram's [`ink`](Self::ink))
    /// covers, |ink ∩ M| / |M| (0 when nothing is occupied).
    pub fn coverage(&self, ink: &[bool]) -> f64 {
        let occupied = self.output.occupied_area.max(1) as f64;
        let both = ink
            .iter()
            .zip(&self.output.occupied)
            .filter(|(a, b)| **a && **b)
            .count();
        both as f64 / occupied
    }
}

/// The Stage 2 settings for `params` (see [`Stage2Config::from_params`]).
pub fn stage2_config(params: &Params) -> Result<Stage2Config> {
    Stage2Config::from_params(params)
}

/// Stage 2's input at `size` pixels from particle 0 of an arrangement: a pure
/// function of the letters, their state and the params (no prior, no library).
pub fn stage2_input(a: &Arrangement, size: usize) -> Stage2Input {
    let occupancy = a.occupancy_at(0, size);
    let s = size as f64;
    let radius = (a.stroke_radius() * s) as f32;
    let mut letters = Vec::with_capacity(a.letters().len());
    for (k, st) in a.letters().iter().enumerate() {
        let l = &a.state().particles[0].letters[k];
        let to_canvas = l.pose.to_canvas(st.centre);
        let px = |p: Point| Point::new(p.x * s, p.y * s);
        letters.push(LetterInput {
            ch: st.ch,
            joints: a.canvas_joints(0, k).into_iter().map(px).collect(),
            template: st.template.iter().map(|p| px(to_canvas * *p)).collect(),
            edges: st.edges.clone(),
            frame: FontFrame::on_canvas(to_canvas, s, st.advance as f32),
            support: Vec::new(),
            stroke_radius: radius,
            radii: st.radii.clone(),
            pinned: l.pinned,
            outline: st.outline.clone(),
            curves: st.curves.clone(),
        });
    }
    Stage2Input {
        width: size,
        height: size,
        occupancy,
        letters,
    }
}

/// Runs Stage 2 on particle 0 of an arrangement at the params' output size:
/// the one way a calligram is made (the CLI's jobs, the app's Realize, the
/// bench). Plain data in, plain data out: no prior, no library.
pub fn realize(a: &Arrangement, scorer: &dyn Readability) -> Result<Calligram> {
    crate::budget::check(&[crate::budget::stage2(a.params(), a.letters().len())])?;
    let config = stage2_config(a.params())?;
    let input = stage2_input(a, a.params().stage2.output_size);
    let start = Instant::now();
    let output = stage2::realize(&input, &config, scorer)?;
    Ok(Calligram {
        size: input.width,
        output,
        stage2_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}

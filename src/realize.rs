//! From a Stage 1 state to Stage 2's input and back: the occupancy and the
//! letters' skeletons at output resolution, realised into glyphs.

use std::time::Instant;

use kurbo::Point;

use crate::error::{Error, Result};
use crate::params::Params;
use crate::readability::{FontFrame, Readability};
use crate::stage1::optimizer::frame_coeffs;
use crate::stage1::Stage1;
use crate::stage2::{self, LetterInput, Stage2Config, Stage2Input, Stage2Output};

/// A realised calligram: Stage 2's output plus what export needs.
pub struct Calligram {
    pub size: usize,
    pub output: Stage2Output,
    /// Stage 2 wall time, ms.
    pub stage2_ms: f64,
}

/// The Stage 2 settings for `params` (see [`Stage2Config::from_params`]).
pub fn stage2_config(params: &Params) -> Stage2Config {
    Stage2Config::from_params(&params.stage2)
}

/// Builds Stage 2's input from particle 0 of `stage1` at `size` pixels.
pub fn stage2_input(stage1: &mut Stage1, size: usize) -> Result<Stage2Input> {
    let occupancy = stage1.occupancy_at(0, size)?;
    let s = size as f64;
    let radius = (stage1.stroke_radius() * s) as f32;
    let mut letters = Vec::with_capacity(stage1.letters().len());
    for (k, st) in stage1.letters().iter().enumerate() {
        let l = &stage1.state().particles[0].letters[k];
        let to_canvas = l.pose.to_canvas(st.centre);
        let px = |p: Point| [(p.x * s) as f32, (p.y * s) as f32];
        letters.push(LetterInput {
            ch: st.ch,
            joints: stage1.canvas_joints(0, k).into_iter().map(px).collect(),
            template: st.template.iter().map(|p| px(to_canvas * *p)).collect(),
            edges: st.edges.clone(),
            frame: FontFrame {
                to_pixels: frame_coeffs(&l.pose, st.centre, s),
                advance: st.advance as f32,
            },
            support: Vec::new(),
            stroke_radius: radius,
            pinned: l.pinned,
        });
    }
    Ok(Stage2Input {
        width: size,
        height: size,
        occupancy,
        letters,
    })
}

/// Runs Stage 2 on particle 0 of `stage1` at the params' output size.
pub fn realize(stage1: &mut Stage1, scorer: &dyn Readability) -> Result<Calligram> {
    let start = Instant::now();
    let params = stage1.params().clone();
    let size = params.stage2.output_size;
    let input = stage2_input(stage1, size)?;
    let output = stage2::realize(&input, &stage2_config(&params), scorer).map_err(Error::Stage2)?;
    Ok(Calligram {
        size,
        output,
        stage2_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}

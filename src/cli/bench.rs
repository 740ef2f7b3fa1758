//! `telligram bench`: ms per Stage 1 iteration for 5-, 10- and 20-letter words
//! with each renderer, and a whole run.

use std::time::Instant;

use anyhow::Result;

use telligram::params::{Params, RendererKind};
use telligram::pipeline::Pipeline;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Iterations timed per configuration (after 3 warm-up iterations).
    #[arg(long, default_value_t = 30)]
    pub iterations: usize,
    /// Skip the (slow) reference renderer.
    #[arg(long)]
    pub fused_only: bool,
}

const WORDS: [(&str, usize); 3] = [("camel", 5), ("CALLIGRAMS", 10), ("PACIFIC\nGRAPHICS\nCAMEL", 20)];

pub fn bench(args: &BenchArgs) -> Result<()> {
    println!(
        "{:<28} {:>8} {:>10} {:>10} {:>10} {:>10}",
        "word", "renderer", "ms/iter", "render", "loss", "backward"
    );
    for (word, letters) in WORDS {
        let mut per = Vec::new();
        for renderer in [RendererKind::Fused, RendererKind::Reference] {
            if args.fused_only && renderer == RendererKind::Reference {
                continue;
            }
            let mut params = Params::default();
            params.stage1.renderer = renderer;
            params.stage1.steps = 1_000_000;
            let mut run = Pipeline::new(word, "camel", params, 1)?;
            for _ in 0..3 {
                run.stage1.step()?;
            }
            let (mut r, mut l, mut b) = (0.0, 0.0, 0.0);
            let start = Instant::now();
            for _ in 0..args.iterations {
                run.stage1.step()?;
                let t = run.stage1.snapshot().timings;
                r += t.render_ms;
                l += t.loss_ms;
                b += t.backward_ms;
            }
            let n = args.iterations.max(1) as f64;
            let ms = start.elapsed().as_secs_f64() * 1e3 / n;
            per.push(ms);
            println!(
                "{:<28} {:>8} {:>10.2} {:>10.2} {:>10.2} {:>10.2}",
                format!("{} ({letters} letters)", word.replace('\n', "/")),
                format!("{renderer:?}").to_lowercase(),
                ms,
                r / n,
                l / n,
                b / n
            );
        }
        if per.len() == 2 {
            println!("{:<28} fused is {:.1}x faster per iteration", "", per[1] / per[0]);
        }
    }
    let mut params = Params::default();
    params.stage1.steps = 400;
    let start = Instant::now();
    let mut run = Pipeline::new("camel", "camel", params, 1)?;
    while !run.stage1.is_done() {
        run.stage1.step()?;
    }
    println!(
        "whole Stage 1 run, camel/camel, 400 steps: {:.2} s",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

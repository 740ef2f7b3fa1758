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

/// Times the renderers alone (forward + backward) on one layout: (fused ms, reference ms).
fn renderer_times(run: &Pipeline, iterations: usize, with_reference: bool) -> (f64, f64) {
    use telligram::stage1::{render_fused, render_ref};
    let res = run.stage1.params().stage1.resolution;
    let softness = run.stage1.params().stage1.softness;
    let radius = run.stage1.stroke_radius() * res as f64;
    let letters = run.stage1.letters();
    let pts: Vec<Vec<[f32; 2]>> = (0..letters.len())
        .map(|k| {
            run.stage1
                .canvas_joints(0, k)
                .iter()
                .map(|p| [(p.x * res as f64) as f32, (p.y * res as f64) as f32])
                .collect()
        })
        .collect();
    let edges: Vec<Vec<[u32; 2]>> = letters.iter().map(|l| l.edges.clone()).collect();
    let canvas = render_fused::Canvas {
        width: res,
        height: res,
        radius: radius as f32,
        softness: softness as f32,
    };
    let geo: Vec<render_fused::LetterGeom> = pts
        .iter()
        .zip(&edges)
        .map(|(p, e)| render_fused::LetterGeom { points: p, edges: e })
        .collect();
    let grad = vec![1.0f32; letters.len() * res * res];
    let mut fwd = render_fused::Render::default();
    let mut out = Vec::new();
    let start = Instant::now();
    for _ in 0..iterations {
        render_fused::render_into(&canvas, &geo, &mut fwd);
        render_fused::backward_into(&canvas, &geo, &fwd, &grad, &mut out);
    }
    let fused = start.elapsed().as_secs_f64() * 1e3 / iterations as f64;
    if !with_reference {
        return (fused, f64::NAN);
    }
    let reps = iterations.clamp(1, 5);
    let start = Instant::now();
    for _ in 0..reps {
        let leaves: Vec<tch::Tensor> = pts
            .iter()
            .map(|p| {
                tch::Tensor::from_slice(&p.iter().flatten().copied().collect::<Vec<f32>>())
                    .reshape([-1, 2])
                    .set_requires_grad(true)
            })
            .collect();
        let a = render_ref::render(&leaves, &edges, res, res, radius, softness);
        a.sum(tch::Kind::Float).backward();
    }
    (fused, start.elapsed().as_secs_f64() * 1e3 / reps as f64)
}

pub fn bench(args: &BenchArgs) -> Result<()> {
    println!("renderers alone, forward + backward at 96x96:");
    for (word, letters) in WORDS {
        let run = Pipeline::new(word, "camel", Params::default(), 1)?;
        let (f, r) = renderer_times(&run, args.iterations.max(1) * 3, !args.fused_only);
        println!(
            "  {:<28} fused {:>7.3} ms   reference {:>8.2} ms   ({:.0}x)",
            format!("{} ({letters} letters)", word.replace('\n', "/")),
            f,
            r,
            r / f
        );
    }
    println!("each part of an iteration alone, fused against the libtorch reference (ms per call):");
    for (word, letters) in WORDS {
        let mut run = Pipeline::new(word, "camel", Params::default(), 1)?;
        for _ in 0..3 {
            run.stage1.step()?;
        }
        println!("  {} ({letters} letters)", word.replace('\n', "/"));
        for t in run
            .stage1
            .profile_parts(args.iterations.max(1) * 3, !args.fused_only)?
        {
            match t.reference_ms {
                Some(r) => println!(
                    "    {:<52} fused {:>7.3}   reference {:>8.3}   ({:.0}x)",
                    t.part,
                    t.fused_ms,
                    r,
                    r / t.fused_ms
                ),
                None => println!("    {:<52} {:>13.3}", t.part, t.fused_ms),
            }
        }
    }
    println!(
        "whole Stage 1 iterations (\"+read\": with the readability term, the default; \"x4\": 4 particles):"
    );
    println!(
        "{:<36} {:>11} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "word", "path", "ms/iter", "render", "morph", "prior", "loss", "backward", "read", "update"
    );
    for (word, letters) in WORDS {
        let mut per = Vec::new();
        for (renderer, read, particles) in [
            (RendererKind::Fused, true, 1),
            (RendererKind::Fused, false, 1),
            (RendererKind::Fused, true, 4),
            (RendererKind::Fused, false, 4),
            (RendererKind::Reference, true, 1),
        ] {
            if args.fused_only && renderer == RendererKind::Reference {
                continue;
            }
            let mut params = Params::default();
            params.stage1.renderer = renderer;
            params.stage1.steps = 1_000_000;
            params.stage1.particles = particles;
            if !read {
                params.stage1.lambda_read = 0.0;
                params.stage1.read_every = 1000;
            }
            let mut run = Pipeline::new(word, "camel", params, 1)?;
            for _ in 0..3 {
                run.stage1.step()?;
            }
            let mut sum = [0.0f64; 7];
            let start = Instant::now();
            for _ in 0..args.iterations {
                run.stage1.step()?;
                let t = run.stage1.snapshot().timings;
                for (s, v) in sum.iter_mut().zip([
                    t.render_ms,
                    t.morphology_ms,
                    t.prior_ms,
                    t.loss_ms,
                    t.backward_ms,
                    t.read_ms,
                    t.update_ms,
                ]) {
                    *s += v;
                }
            }
            let n = args.iterations.max(1) as f64;
            let ms = start.elapsed().as_secs_f64() * 1e3 / n;
            if read && particles == 1 {
                per.push(ms);
            }
            let parts: Vec<String> = sum.iter().map(|v| format!("{:>8.2}", v / n)).collect();
            println!(
                "{:<36} {:>11} {:>8.2} {}",
                format!("{} ({letters} letters)", word.replace('\n', "/")),
                format!(
                    "{renderer:?}{}{}",
                    if read { "+read" } else { "" },
                    if particles > 1 {
                        format!(" x{particles}")
                    } else {
                        String::new()
                    }
                )
                .to_lowercase(),
                ms,
                parts.join(" ")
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
    stage2_times()
}

/// Stage 2 at 1024 px for a 5- and a 10-letter word after a full Stage 1.
fn stage2_times() -> Result<()> {
    let scorer = telligram::scorer::Scorer::embedded()?;
    for (word, prompt) in [("camel", "camel"), ("CALLIGRAMS", "elephant")] {
        let mut run = Pipeline::new(word, prompt, Params::default(), 1)?;
        while !run.stage1.is_done() {
            run.stage1.step()?;
        }
        let reps = 3;
        let start = Instant::now();
        for _ in 0..reps {
            telligram::realize::realize(&mut run.stage1, &scorer)?;
        }
        let ms = start.elapsed().as_secs_f64() * 1e3 / reps as f64;
        println!("stage 2 at 1024 px, {word} ({} letters): {ms:.0} ms", word.len());
    }
    Ok(())
}

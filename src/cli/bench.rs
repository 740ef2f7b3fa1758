//! `telligram bench`: each part of a Stage 1 iteration alone (fused against the
//! libtorch reference), whole iterations of 5-, 10- and 20-letter words with
//! one and four particles, a whole run, and Stage 2.

use std::time::Instant;

use anyhow::Result;

use telligram::{Params, Pipeline, RendererKind};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Iterations timed per configuration (after 3 warm-up iterations).
    #[arg(long, default_value_t = 30)]
    pub iterations: usize,
    /// Skip the (slow) reference renderer.
    #[arg(long)]
    pub fused_only: bool,
    /// Only time opening the shipped fonts (the last part of the bench).
    #[arg(long)]
    pub fonts_only: bool,
}

const WORDS: [(&str, usize); 3] = [("camel", 5), ("CALLIGRAMS", 10), ("PACIFIC\nGRAPHICS\nCAMEL", 20)];

pub fn bench(args: &BenchArgs) -> Result<()> {
    if args.fonts_only {
        return font_times();
    }
    println!("each part of an iteration alone, fused against the libtorch reference (ms per call):");
    for (word, letters) in WORDS {
        let mut run = Pipeline::new(word, "camel", 1, Params::default())?;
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
        "whole Stage 1 iterations, median ms per step (parts: mean ms; \"+read\": with the readability term, the default; \"x4\": 4 particles):"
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
            let mut run = Pipeline::new(word, "camel", 1, params)?;
            for _ in 0..3 {
                run.stage1.step()?;
            }
            let mut sum = [0.0f64; 7];
            let mut steps = Vec::with_capacity(args.iterations);
            for _ in 0..args.iterations {
                let start = Instant::now();
                run.stage1.step()?;
                steps.push(start.elapsed().as_secs_f64() * 1e3);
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
            // The median step: a shared or virtual machine's stalls land in a
            // few iterations and would move a mean by more than a change does.
            let ms = median(&mut steps);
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
    let mut run = Pipeline::new("camel", "camel", 1, params)?;
    while !run.stage1.is_done() {
        run.stage1.step()?;
    }
    println!(
        "whole Stage 1 run, camel/camel, 400 steps: {:.2} s",
        start.elapsed().as_secs_f64()
    );
    stage2_times()?;
    font_times()
}

/// Picking each shipped outline font: opening it and turning the letters
/// of a word into skeletons (what the app's canvas waits for), then all 62
/// alphanumerics. Glyphs are built on first use and cached with the font.
fn font_times() -> Result<()> {
    let spacing = Params::default().layout.joint_spacing;
    for name in telligram::SHIPPED_FONTS {
        let (mut word, mut all) = (Vec::new(), Vec::new());
        for _ in 0..3 {
            let start = Instant::now();
            let font = telligram::SkeletonFont::load_uncached(name, spacing)?;
            "camel".chars().for_each(|c| {
                font.glyph(c);
            });
            word.push(start.elapsed().as_secs_f64() * 1e3);
            let start = Instant::now();
            let font = telligram::SkeletonFont::load_uncached(name, spacing)?;
            ('0'..='9').chain('a'..='z').chain('A'..='Z').for_each(|c| {
                font.glyph(c);
            });
            all.push(start.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "font {name}: opened with the skeletons of \"camel\" in {:.0} ms, of all 62 alphanumerics in {:.0} ms (medians of 3)",
            median(&mut word),
            median(&mut all)
        );
    }
    Ok(())
}

/// Stage 2 at 1024 px for a 5- and a 10-letter word after a full Stage 1.
fn stage2_times() -> Result<()> {
    let scorer = telligram::Scorer::embedded()?;
    for (word, prompt) in [("camel", "camel"), ("CALLIGRAMS", "elephant")] {
        let mut run = Pipeline::new(word, prompt, 1, Params::default())?;
        while !run.stage1.is_done() {
            run.stage1.step()?;
        }
        let reps = 3;
        let start = Instant::now();
        for _ in 0..reps {
            telligram::realize(&run.stage1.arrangement(), &scorer)?;
        }
        let ms = start.elapsed().as_secs_f64() * 1e3 / reps as f64;
        println!("stage 2 at 1024 px, {word} ({} letters): {ms:.0} ms", word.len());
    }
    Ok(())
}

/// The median of `v` (0 for none); sorts `v`.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

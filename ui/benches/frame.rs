//! UI frame time while Stage 1 runs on the worker with a 10-letter word, with
//! the live calligram (Stage 2 previews on `stage2-preview`) off and on.
//!
//! `cargo bench -p telligram-ui --bench frame [-- FRAMES [PARTICLES] [FONT]]` (PARTICLES 4:
//! the variants grid's default, every cell with its live calligram; FONT a
//! `layout.font`, e.g. "DejaVu Sans", whose outlines the canvas then bends) runs the app's own
//! frame (`ui_root` inside `Context::run_ui`, then tessellation) headless at a
//! 60 Hz pace, FRAMES per mode in alternating blocks, and prints mean / p95 /
//! max milliseconds and the worker's iterations per second for each mode.
//! Presentation (the GPU upload and swap) is not included. Goals on 2 cores:
//! at most 8 ms per frame (p95), and the live calligram costing Stage 1 at
//! most 10 % of its iterations per second.

use std::time::{Duration, Instant};

use egui::{Pos2, RawInput, Rect, Vec2};
use telligram::{Params, Project, Run};
use telligram_ui::toolbar::ToolbarAction;
use telligram_ui::{AppConfig, TelligramApp};

const WORD: &str = "CALLIGRAMS";
const FRAME: Duration = Duration::from_micros(16_667);

fn input(t: f64) -> RawInput {
    RawInput {
        screen_rect: Some(Rect::from_min_size(Pos2::ZERO, Vec2::new(1400.0, 880.0))),
        time: Some(t),
        ..Default::default()
    }
}

fn stats(name: &str, mut v: Vec<f64>) {
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let p95 = v[((v.len() as f64 * 0.95) as usize).min(v.len() - 1)];
    let max = v.last().copied().unwrap_or(0.0);
    println!("{name:<28} mean {mean:6.2} ms   p95 {p95:6.2} ms   max {max:6.2} ms");
}

/// Frames per block; blocks alternate between the live calligram off and on.
const BLOCK: usize = 100;

/// What one mode's blocks measured.
#[derive(Default)]
struct Mode {
    ui_ms: Vec<f64>,
    total_ms: Vec<f64>,
    prims: usize,
    secs: f64,
    iterations: usize,
    previews: usize,
}

impl Mode {
    fn rate(&self) -> f64 {
        self.iterations as f64 / self.secs.max(1e-9)
    }

    fn report(&self, name: &str, frames: usize) {
        println!("{name}:");
        stats("  ui (run_ui)", self.ui_ms.clone());
        stats("  ui + tessellation", self.total_ms.clone());
        println!(
            "  worker: {} iterations in {:.1} s ({:.0} it/s); {} previews ({:.1}/s); {:.0} clipped primitives per frame",
            self.iterations,
            self.secs,
            self.rate(),
            self.previews,
            self.previews as f64 / self.secs.max(1e-9),
            self.prims as f64 / frames.max(1) as f64
        );
    }
}

fn main() {
    // `-- FRAMES [PARTICLES]` (cargo passes `--bench` too; it is not a number).
    let numbers: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let frames = numbers.first().copied().unwrap_or(300).max(1);
    let particles = numbers.get(1).copied().unwrap_or(1);
    // A font name among the arguments (`-- 300 1 "DejaVu Sans"`): the word set
    // in it, so the canvas draws outline letters bent with their skeletons.
    let font = std::env::args()
        .skip(1)
        .find(|a| a.parse::<usize>().is_err() && !a.starts_with("--"));
    let dir = std::env::temp_dir().join(format!("telligram-bench-{}", std::process::id()));
    let mut params = Params::default();
    params.stage1.steps = 1_000_000;
    params.stage1.particles = particles;
    if let Some(f) = &font {
        params.layout.font = f.clone();
        println!("font: {f}");
    }
    let mut cfg = AppConfig::new(&dir).with_document(Project::new(Run::new(WORD, "camel", 0, params)));
    cfg.offer_recovery = false;
    cfg.autosave_interval = Duration::from_secs(5);
    // Auto on, as in the desktop app (it acts on edits; the bench makes none).
    cfg.auto = true;
    let mut app = TelligramApp::new(cfg);
    let ctx = egui::Context::default();
    let t0 = Instant::now();
    let frame = |app: &mut TelligramApp| {
        let out = ctx.run_ui(input(t0.elapsed().as_secs_f64()), |ui| app.ui_root(ui));
        let a = t0.elapsed();
        let prims = ctx.tessellate(out.shapes, out.pixels_per_point);
        (a, prims.len())
    };
    frame(&mut app);
    app.toolbar_action(&ctx, ToolbarAction::Start);
    let wait = Instant::now();
    while app.progress_received() < 3 {
        assert!(
            wait.elapsed() < Duration::from_secs(60),
            "Stage 1 did not start: {:?}",
            app.banner_text()
        );
        frame(&mut app);
        std::thread::sleep(FRAME);
    }
    // Blocks of frames alternate between the live calligram off and on, so a
    // drift of Stage 1's speed over the run falls on both alike.
    let mut off = Mode::default();
    let mut on = Mode::default();
    let blocks = frames.div_ceil(BLOCK);
    for b in 0..2 * blocks {
        let preview = b % 2 == 1;
        let mode = if preview { &mut on } else { &mut off };
        let mut view = app.view().clone();
        view.calligram = preview;
        app.set_view(view);
        if !preview {
            // The preview in flight (if any) ends before the block starts.
            while app.is_previewing() {
                frame(&mut app);
                std::thread::sleep(FRAME);
            }
        }
        let n = BLOCK.min(frames - (b / 2) * BLOCK);
        let it0 = app.latest_snapshot().map_or(0, |s| s.iteration);
        let previews0 = app.live_calligrams_received();
        let run = Instant::now();
        for _ in 0..n {
            let start = Instant::now();
            let out = ctx.run_ui(input(t0.elapsed().as_secs_f64()), |ui| app.ui_root(ui));
            let mid = Instant::now();
            mode.prims += ctx.tessellate(out.shapes, out.pixels_per_point).len();
            let end = Instant::now();
            mode.ui_ms.push((mid - start).as_secs_f64() * 1e3);
            mode.total_ms.push((end - start).as_secs_f64() * 1e3);
            if let Some(rest) = FRAME.checked_sub(start.elapsed()) {
                std::thread::sleep(rest);
            }
        }
        mode.secs += run.elapsed().as_secs_f64();
        mode.iterations += app.latest_snapshot().map_or(0, |s| s.iteration) - it0;
        mode.previews += app.live_calligrams_received() - previews0;
    }
    println!(
        "{frames} frames per mode in blocks of {BLOCK}, \"{WORD}\" (10 letters), default params, {particles} particle(s), Stage 1 on the worker"
    );
    off.report("live calligram off", frames);
    on.report("live calligram on", frames);
    if off.iterations > 0 {
        let loss = 1.0 - on.rate() / off.rate();
        println!(
            "Stage 1 loses {:.1} % of its iterations/s to the live calligram",
            loss * 100.0
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

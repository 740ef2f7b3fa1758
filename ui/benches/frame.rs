//! UI frame time while Stage 1 runs on the worker with a 10-letter word.
//!
//! `cargo bench -p telligram-ui --bench frame [-- FRAMES [PARTICLES]]` runs the app's own
//! frame (`ui_root` inside `Context::run_ui`, then tessellation) headless at a
//! 60 Hz pace, and prints mean / p95 / max milliseconds. Presentation (the GPU
//! upload and swap) is not included. Goal: at most 8 ms per frame on 2 cores.

use std::time::{Duration, Instant};

use egui::{Pos2, RawInput, Rect, Vec2};
use telligram::params::Params;
use telligram_ui::toolbar::ToolbarAction;
use telligram_ui::{AppConfig, Document, TelligramApp};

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

fn main() {
    // `-- FRAMES [PARTICLES]` (cargo passes `--bench` too; it is not a number).
    let numbers: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let frames = numbers.first().copied().unwrap_or(300).max(1);
    let particles = numbers.get(1).copied().unwrap_or(1);
    let dir = std::env::temp_dir().join(format!("telligram-bench-{}", std::process::id()));
    let mut params = Params::default();
    params.stage1.steps = 1_000_000;
    params.stage1.particles = particles;
    let mut cfg = AppConfig::new(&dir).with_document(Document::new(WORD, "camel", 0, params));
    cfg.offer_recovery = false;
    cfg.autosave_interval = Duration::from_secs(5);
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
    let it0 = app.latest_snapshot().map_or(0, |s| s.iteration);
    let (mut ui_ms, mut total_ms) = (Vec::new(), Vec::new());
    let mut prims = 0;
    let run = Instant::now();
    for _ in 0..frames {
        let start = Instant::now();
        let out = ctx.run_ui(input(t0.elapsed().as_secs_f64()), |ui| app.ui_root(ui));
        let mid = Instant::now();
        prims += ctx.tessellate(out.shapes, out.pixels_per_point).len();
        let end = Instant::now();
        ui_ms.push((mid - start).as_secs_f64() * 1e3);
        total_ms.push((end - start).as_secs_f64() * 1e3);
        if let Some(rest) = FRAME.checked_sub(start.elapsed()) {
            std::thread::sleep(rest);
        }
    }
    let secs = run.elapsed().as_secs_f64();
    let it1 = app.latest_snapshot().map_or(0, |s| s.iteration);
    println!(
        "{frames} frames, \"{WORD}\" (10 letters), default params, {particles} particle(s), Stage 1 on the worker"
    );
    stats("ui (run_ui)", ui_ms);
    stats("ui + tessellation", total_ms);
    println!(
        "worker: {} iterations in {secs:.1} s ({:.0} it/s), {:.0} clipped primitives per frame",
        it1 - it0,
        (it1 - it0) as f64 / secs,
        prims as f64 / frames as f64
    );
    let _ = std::fs::remove_dir_all(&dir);
}

//! Image snapshots of the main window (rendered with wgpu; on machines without
//! a GPU, Mesa's lavapipe). `UPDATE_SNAPSHOTS=1 cargo test -p telligram-ui
//! --release --test snapshot` regenerates `tests/snapshots/*.png`.

use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use telligram::{Params, Project, Run};
use telligram_ui::worker::RunStatus;
use telligram_ui::{AppConfig, TelligramApp};

fn app(dir: &std::path::Path, steps: usize) -> TelligramApp {
    // Stage 1 runs in this process: libtorch's kernels capped at AVX2 before
    // it first runs, so the snapshot repeats across x86-64 machines.
    for (k, v) in telligram::PORTABLE_KERNELS {
        std::env::set_var(k, v);
    }
    let mut p = Params::default();
    p.stage1.steps = steps;
    p.stage1.resolution = 64;
    p.prior.augmentations = 2;
    p.prior.max_silhouettes = 3;
    let mut cfg = AppConfig::new(dir).with_document(Project::new(Run::new("CAMEL", "camel", 7, p)));
    cfg.show_timings = false;
    cfg.offer_recovery = false;
    TelligramApp::new(cfg)
}

fn harness(app: TelligramApp) -> Harness<'static, TelligramApp> {
    Harness::builder()
        .with_size([1280.0, 820.0])
        .wgpu()
        .build_ui_state(|ui, app: &mut TelligramApp| app.ui_root(ui), app)
}

#[test]
fn main_window_layout_editor() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(app(dir.path(), 40));
    h.run();
    h.snapshot("main_window_editor");
}

#[test]
fn main_window_after_stage1() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(app(dir.path(), 40));
    h.get_by_label("Start").click();
    h.step();
    let start = Instant::now();
    while h.state().status() != Some(RunStatus::Finished) {
        assert!(
            start.elapsed() < Duration::from_secs(90),
            "{:?}",
            h.state().banner_text()
        );
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.run_ok();
    // The run itself is deterministic for a seed; a few pixels of libm/SIMD
    // difference in the loss digits are tolerated.
    h.snapshot_options(
        "main_window_after_stage1",
        &SnapshotOptions::new().max_failed_pixels(400),
    );
}

//! What the app's kittest suites share: fast Stage 1 settings, a harness of
//! the whole window, and waiting on the live worker.
#![allow(dead_code)] // each test crate uses its own part

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use telligram::{Params, Project};
use telligram_ui::{AppConfig, TelligramApp};

/// Settings that make a Stage 1 iteration take a few milliseconds.
pub fn fast_params(steps: usize) -> Params {
    let mut p = Params::default();
    p.stage1.steps = steps;
    p.stage1.resolution = 48;
    p.stage1.close_radius = 2;
    p.stage1.border_band = 2;
    p.prior.augmentations = 2;
    p.prior.max_silhouettes = 2;
    p
}

pub fn config(dir: &Path, doc: Project) -> AppConfig {
    let mut c = AppConfig::new(dir).with_document(doc);
    c.show_timings = false;
    c
}

pub fn harness(app: TelligramApp) -> Harness<'static, TelligramApp> {
    Harness::builder()
        .with_size([1280.0, 820.0])
        .build_ui_state(|ui, app: &mut TelligramApp| app.ui_root(ui), app)
}

/// Steps frames until `cond` holds; the worker runs meanwhile.
pub fn wait_for(
    h: &mut Harness<'_, TelligramApp>,
    what: &str,
    secs: u64,
    cond: impl Fn(&TelligramApp) -> bool,
) {
    let start = Instant::now();
    while !cond(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(secs),
            "timed out waiting for {what}; banner: {:?}, status: {:?}",
            h.state().banner_text(),
            h.state().status()
        );
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
}

pub fn iteration(app: &TelligramApp) -> usize {
    app.latest_snapshot().map_or(0, |s| s.iteration)
}

pub fn type_into(h: &mut Harness<'_, TelligramApp>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
}

pub fn start_run(h: &mut Harness<'_, TelligramApp>) {
    h.get_by_label("Start").click();
    h.step();
    wait_for(h, "the run to start", 60, |a| iteration(a) >= 2);
}

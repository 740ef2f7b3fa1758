//! The final calligram, live: with Stage 1 running and the Live calligram view
//! on, Stage 2 previews arrive from the `stage2-preview` thread while frames
//! keep coming (the UI never waits for a preview), and a reset drops the
//! preview of the old state.

use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use telligram::{Project, Run};
use telligram_ui::live_calligram::{self, PREVIEW_SIZE};
use telligram_ui::state::AppData;
use telligram_ui::TelligramApp;

use super::{config, fast_params, harness, start_run, wait_for};

/// A frame may take this long at most while a preview is being made; a
/// preview itself takes tens of milliseconds, and a frame that waited for
/// one would also end with none in flight, which the test counts too.
const FRAME_BOUND: Duration = Duration::from_millis(250);

#[test]
fn live_calligram_arrives_while_stage1_runs_and_never_blocks_a_frame() {
    let dir = tempfile::tempdir().unwrap();
    let doc = Project::new(Run::new("CAMEL", "camel", 0, fast_params(100_000)));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    h.step();
    h.get_by_label("Live calligram").click();
    h.step();
    assert!(
        AppData::load(dir.path()).unwrap().view.calligram,
        "the view flag is not saved"
    );
    assert!(h.state().preview_thread_name().is_none(), "started before a run");
    start_run(&mut h);

    // Frames go on while previews are made: a frame that starts and ends
    // with the preview thread busy did not wait for it.
    let start = Instant::now();
    let (mut frames_beside, mut worst) = (0usize, Duration::ZERO);
    while h.state().live_calligrams_received() < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no live calligram in time; banner: {:?}, status: {:?}",
            h.state().banner_text(),
            h.state().status()
        );
        let before = h.state().is_previewing();
        let t = Instant::now();
        h.step();
        let dt = t.elapsed();
        if before {
            worst = worst.max(dt);
            if h.state().is_previewing() {
                frames_beside += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(h.state().preview_thread_name(), Some(live_calligram::THREAD_NAME));
    assert!(
        frames_beside >= 3,
        "only {frames_beside} frames ran while a preview was being made"
    );
    assert!(
        worst < FRAME_BOUND,
        "a frame took {worst:?} while a preview was being made"
    );
    let c = h.state().live_calligram().expect("no live calligram");
    assert_eq!(c.output.letters.len(), 5);
    assert_eq!(c.size, PREVIEW_SIZE);
    assert!(
        h.query_by_label_contains("Calligram preview: iteration")
            .is_some(),
        "the status bar does not say which iteration the preview shows"
    );
    // No banner for previews; the full Realize is untouched.
    assert!(h.state().banner_text().is_none(), "{:?}", h.state().banner_text());
    assert!(h.state().calligram().is_none());

    // A reset drops the preview of the old state at once; a new one follows.
    let received = h.state().live_calligrams_received();
    h.get_by_label("Reset").click();
    h.step();
    assert!(h.state().live_calligram().is_none(), "a stale preview is shown");
    wait_for(&mut h, "a preview after the reset", 60, |a| {
        a.live_calligram().is_some() && a.live_calligrams_received() > received
    });

    // Switched off: no more previews are asked for.
    h.get_by_label("Live calligram").click();
    h.step();
    wait_for(&mut h, "the preview in flight", 30, |a| !a.is_previewing());
    let received = h.state().live_calligrams_received();
    for _ in 0..40 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(h.state().live_calligrams_received(), received);
}

/// A run in an outline font: the canvas's letters are the font's outlines,
/// bent with Stage 1's skeletons (built on the `live-outlines` thread), and
/// frames keep coming while they are built.
#[test]
fn an_outline_fonts_live_letters_are_its_outlines_bent_with_the_skeletons() {
    let dir = tempfile::tempdir().unwrap();
    let mut params = fast_params(100_000);
    params.layout.font = "DejaVu Sans".into();
    let doc = Project::new(Run::new("camel", "camel", 0, params));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    h.step();
    start_run(&mut h);
    let outlined = |a: &TelligramApp| {
        a.live_scene(0)
            .is_some_and(|s| s.letters.len() == 5 && s.letters.iter().all(|l| !l.outline.is_empty()))
    };
    let start = Instant::now();
    let mut worst = Duration::ZERO;
    while !outlined(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no outlines in time; banner: {:?}",
            h.state().banner_text()
        );
        let t = Instant::now();
        h.step();
        worst = worst.max(t.elapsed());
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(worst < FRAME_BOUND, "a frame took {worst:?}");
    // Let Stage 1 bend the letters a while: the outlines follow.
    wait_for(&mut h, "a bent state", 60, |a| {
        a.latest_snapshot().is_some_and(|s| s.iteration >= 60)
    });
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    let scene = h.state().live_scene(0).expect("a live scene").clone();
    for l in &scene.letters {
        // Each letter's outline lies around its current joints: its box holds
        // them (a stroke's width around), so it moved with the skeleton.
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in l.outline.iter().flatten() {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let slack = 2.0 * scene.radius;
        let inside = l
            .joints
            .iter()
            .filter(|j| (0..2).all(|k| j[k] >= lo[k] - slack && j[k] <= hi[k] + slack))
            .count();
        assert!(
            inside * 10 >= l.joints.len() * 9,
            "{}: {inside} of {} joints inside its outline's box",
            l.ch,
            l.joints.len()
        );
    }
}

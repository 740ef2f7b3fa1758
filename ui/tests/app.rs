//! The app driven through its widgets, as a user would: egui_kittest finds
//! widgets by label, types, clicks; the worker runs real (small, fast) Stage 1s.

mod common;

use std::time::Duration;

use egui::accesskit::Role;
use egui_kittest::kittest::{NodeT as _, Queryable};
use egui_kittest::Harness;
use telligram::{Params, Project, ProjectFile, Run};
use telligram_ui::worker::RunStatus;
use telligram_ui::{FixedDialog, TelligramApp};

// In `app/` so cargo does not build it as a test binary of its own.
#[path = "app/canvas_zoom.rs"]
mod canvas_zoom;
#[path = "app/controls_panel.rs"]
mod controls_panel;
#[path = "app/designer.rs"]
mod designer;
#[path = "app/live_calligram.rs"]
mod live_calligram;
#[path = "app/variants.rs"]
mod variants;

pub use common::*;

/// The iteration as the status bar shows it.
fn shown_iteration(h: &Harness<'_, TelligramApp>) -> usize {
    let node = h.get_by_label_contains("Iteration ").accesskit_node();
    let label = node
        .label()
        .filter(|l| !l.is_empty())
        .or(node.value())
        .unwrap_or_default();
    label
        .trim_start_matches("Iteration ")
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("cannot read the iteration from {label:?}"))
}

#[test]
fn typed_text_runs_and_pauses() {
    let dir = tempfile::tempdir().unwrap();
    let mut doc = Project::default();
    doc.run.params = fast_params(100_000);
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    type_into(&mut h, "Text", "CAMEL");
    type_into(&mut h, "Prompt", "camel");
    assert_eq!(h.state().document().run.text, "CAMEL");
    assert_eq!(h.state().document().run.silhouette.typed(), "camel");
    start_run(&mut h);
    assert_eq!(h.state().worker_thread_name(), Some("stage1-worker"));
    let first = shown_iteration(&h);
    wait_for(&mut h, "more iterations", 30, |a| iteration(a) >= first + 5);
    assert!(shown_iteration(&h) > first, "the counter did not rise");

    h.get_by_label("Pause").click();
    h.step();
    wait_for(&mut h, "the pause", 10, |a| a.status() == Some(RunStatus::Paused));
    let paused_at = shown_iteration(&h);
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(shown_iteration(&h), paused_at, "the counter moved while paused");

    h.get_by_label("Resume").click();
    h.step();
    wait_for(&mut h, "iterations after resume", 30, |a| {
        iteration(a) > paused_at + 2
    });
}

#[test]
fn pinned_letter_stays_while_others_move() {
    let dir = tempfile::tempdir().unwrap();
    let doc = Project::new(Run::new("CAMEL", "camel", 3, fast_params(100_000)));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    start_run(&mut h);
    h.get_by_label("Pin A (2)").click();
    h.step();
    wait_for(&mut h, "the pin", 20, |a| {
        a.latest_snapshot()
            .is_some_and(|s| s.particles[0].letters[1].pinned)
    });
    let before = h.state().latest_snapshot().unwrap().clone();
    wait_for(&mut h, "more iterations", 30, |a| {
        iteration(a) >= before.iteration + 15
    });
    let after = h.state().latest_snapshot().unwrap();
    let (b, a) = (&before.particles[0].letters, &after.particles[0].letters);
    assert_eq!(a[1].pose, b[1].pose, "the pinned letter moved");
    assert_eq!(a[1].joints, b[1].joints, "the pinned letter deformed");
    let moved = (0..a.len()).filter(|&k| k != 1 && a[k].pose != b[k].pose).count();
    assert!(moved >= 3, "only {moved} unpinned letters moved");
    assert!(h.state().document().is_pinned(1));
}

#[test]
fn parameter_edit_reaches_the_worker() {
    let dir = tempfile::tempdir().unwrap();
    let doc = Project::new(Run::new("CAMEL", "camel", 1, fast_params(100_000)));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    start_run(&mut h);
    h.get_by_label("Advanced").click();
    h.step();
    h.get_by_label("w_sem").set_value_accesskit(33.0);
    h.step();
    wait_for(&mut h, "w_sem in force", 20, |a| {
        a.latest_snapshot().is_some_and(|s| s.params.stage1.w_sem == 33.0)
    });
    assert_eq!(h.state().document().run.params.stage1.w_sem, 33.0);
    // A refused change (resolution during a run) shows the engine's message.
    h.get_by_label("resolution").set_value_accesskit(64.0);
    h.step();
    wait_for(&mut h, "the refusal", 20, |a| {
        a.banner_text().is_some_and(|b| b.contains("stage1.resolution"))
    });
    assert_eq!(h.state().document().run.params.stage1.resolution, 48);
}

#[test]
fn corrupt_project_shows_an_error_and_stays_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.json");
    let bytes = b"{ \"version\": 1, \"text\": \"CAMEL\", oops".to_vec();
    std::fs::write(&bad, &bytes).unwrap();
    let cfg = config(
        &dir.path().join("data"),
        Project::new(Run::new("CAMEL", "camel", 0, fast_params(50))),
    )
    .with_dialog(FixedDialog(bad.clone()));
    let mut h = harness(TelligramApp::new(cfg));
    h.get_by_label("Open").click();
    h.step();
    h.step();
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("broken.json"), "{banner}");
    assert!(
        h.query_by_label_contains("not a Telligram project file")
            .is_some(),
        "{banner}"
    );
    assert_eq!(std::fs::read(&bad).unwrap(), bytes, "the file was modified");
    // Still running and usable.
    assert_eq!(h.state().document().run.text, "CAMEL");
    h.get_by_label("Dismiss").click();
    h.step();
    assert!(h.state().banner_text().is_none());
    type_into(&mut h, "Text", "S");
    assert_eq!(h.state().document().run.text, "CAMELS");
}

#[test]
fn autosave_is_offered_back_and_restores() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(dir.path(), Project::default());
    cfg.autosave_interval = Duration::ZERO;
    let mut h = harness(TelligramApp::new(cfg));
    type_into(&mut h, "Text", "ELEPHANT");
    type_into(&mut h, "Prompt", "elephant");
    h.step();
    let autosave = h.state().autosave_path().to_owned();
    let saved = std::fs::read_to_string(&autosave).expect("no autosave written");
    assert!(saved.contains("ELEPHANT"), "{saved}");
    drop(h);

    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    assert!(h.state().has_recovery_offer());
    h.get_by_label("Restore autosave").click();
    h.step();
    assert_eq!(h.state().document().run.text, "ELEPHANT");
    assert_eq!(h.state().document().run.silhouette.typed(), "elephant");
    assert!(!h.state().has_recovery_offer());

    // After an explicit save, the autosave is no longer newer: no offer.
    let project = dir.path().join("mine.json");
    h.state_mut().set_dialog(Box::new(FixedDialog(project.clone())));
    h.get_by_label("Save").click();
    h.step();
    assert!(project.is_file());
    drop(h);
    let h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    assert!(!h.state().has_recovery_offer());
    assert!(h.query_by_label("Restore autosave").is_none());
}

/// An app editing OX/ox with `steps` Stage 1 steps whose autosave timer is
/// an hour: any autosave seen sooner was made by a state change.
fn ox_with_an_hourly_autosave(dir: &std::path::Path, steps: usize) -> Harness<'static, TelligramApp> {
    let mut doc = Project::default();
    doc.run.params = fast_params(steps);
    let mut cfg = config(dir, doc);
    cfg.autosave_interval = Duration::from_secs(3600);
    let mut h = harness(TelligramApp::new(cfg));
    type_into(&mut h, "Text", "OX");
    type_into(&mut h, "Prompt", "ox");
    h
}

/// Issue 20, case 4: the state a run finishes or pauses in is autosaved at
/// once, not on the next timer tick. With an interval far longer than the
/// run, a finished run is in the autosave one frame later, and an app
/// started afresh (as after `kill -9`: no exit hook runs) restores it.
#[test]
fn a_finished_or_paused_run_is_autosaved_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = ox_with_an_hourly_autosave(dir.path(), 12);
    let autosave = h.state().autosave_path().to_owned();
    let saved_iteration = || {
        let p = telligram::Project::load(&autosave).expect("an autosave");
        p.state.map(|s| s.iteration)
    };
    assert_eq!(saved_iteration(), None, "the first autosave holds no run yet");
    h.get_by_label("Start").click();
    h.step();
    wait_for(&mut h, "the run's end", 60, |a| {
        a.status() == Some(RunStatus::Finished)
    });
    assert_eq!(saved_iteration(), Some(12), "the finished run was not autosaved");
    // No exit hook: the process is gone as after kill -9.
    std::mem::forget(h);
    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    h.get_by_label("Restore autosave").click();
    h.step();
    let restored = h.state().document();
    assert_eq!(restored.run.text, "OX");
    assert_eq!(restored.state.as_ref().map(|s| s.iteration), Some(12));
    drop(h);

    // A pause is saved at once too.
    let dir = tempfile::tempdir().unwrap();
    let mut h = ox_with_an_hourly_autosave(dir.path(), 100_000);
    start_run(&mut h);
    h.get_by_label("Pause").click();
    h.step();
    wait_for(&mut h, "the pause", 10, |a| a.status() == Some(RunStatus::Paused));
    let paused_at = h.state().document().state.as_ref().map(|s| s.iteration);
    let autosave = h.state().autosave_path().to_owned();
    let p = telligram::Project::load(&autosave).expect("an autosave");
    assert!(paused_at.is_some());
    assert_eq!(
        p.state.map(|s| s.iteration),
        paused_at,
        "the paused state was not autosaved"
    );
    std::mem::forget(h);
}

#[test]
fn saved_project_opens_and_continues() {
    let dir = tempfile::tempdir().unwrap();
    let project = dir.path().join("camel.json");
    let cfg = config(
        &dir.path().join("data"),
        Project::new(Run::new("CAMEL", "camel", 5, fast_params(100_000))),
    )
    .with_dialog(FixedDialog(project.clone()));
    let mut h = harness(TelligramApp::new(cfg));
    start_run(&mut h);
    h.get_by_label("Stop").click();
    h.step();
    wait_for(&mut h, "the stop", 20, |a| a.status() == Some(RunStatus::Stopped));
    let stopped_at = h.state().document().state.as_ref().unwrap().iteration;
    h.get_by_label("Save").click();
    h.step();
    let p = telligram::Project::load(&project).unwrap();
    assert_eq!(p.state.as_ref().unwrap().iteration, stopped_at);

    let cfg = config(&dir.path().join("data2"), Project::default()).with_dialog(FixedDialog(project.clone()));
    let mut h = harness(TelligramApp::new(cfg));
    h.get_by_label("Open").click();
    h.step();
    assert_eq!(h.state().document().run.text, "CAMEL");
    assert_eq!(h.state().document().state.as_ref().unwrap().iteration, stopped_at);
    h.get_by_label("Start").click();
    h.step();
    wait_for(&mut h, "the continued run", 60, |a| iteration(a) > stopped_at);
}

#[test]
fn line_moves_and_canvas_drags_undo_and_redo() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(TelligramApp::new(config(
        dir.path(),
        Project::new(Run::new("AB\nCD", "camel", 0, fast_params(50))),
    )));
    h.get_all_by_label("Down").next().unwrap().click();
    h.step();
    assert_eq!(h.state().document().run.text, "CD\nAB");
    h.get_by_label("Undo").click();
    h.step();
    assert_eq!(h.state().document().run.text, "AB\nCD");
    h.get_by_label("Redo").click();
    h.step();
    assert_eq!(h.state().document().run.text, "CD\nAB");

    // Drag the first letter on the canvas: it gets a hand pose; Ctrl+Z takes it back.
    let canvas = h.get_by_role(Role::Canvas).rect();
    let side = canvas.width().min(canvas.height());
    let origin = canvas.center() - egui::Vec2::splat(side / 2.0);
    let (x, y) = {
        let s = h.state();
        let _ = s;
        // Letter 0 ('C') of "CD\nAB" sits in the upper left quadrant: find a joint on it.
        let font = telligram::SkeletonFont::embedded(1.6).unwrap();
        let l = telligram::layout("CD\nAB", &font, &Params::default().layout, 40, &[]).unwrap();
        let j = l.canvas_joints(&font, 0)[0];
        (j.x as f32, j.y as f32)
    };
    let from = origin + egui::Vec2::new(x, y) * side;
    h.drag_at(from);
    h.step();
    for k in 1..=5 {
        h.hover_at(from + egui::Vec2::new(8.0 * k as f32, 4.0 * k as f32));
        h.step();
    }
    h.drop_at(from + egui::Vec2::new(40.0, 20.0));
    h.step();
    let pose = h
        .state()
        .document()
        .run
        .overrides
        .first()
        .copied()
        .flatten()
        .expect("no hand pose after the drag");
    assert!(pose.tx > 0.0);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert!(h.state().document().run.overrides.iter().all(Option::is_none));
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.step();
    assert_eq!(
        h.state().document().run.overrides.first().copied().flatten(),
        Some(pose)
    );
}

#[test]
fn variants_side_by_side_and_pick() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = fast_params(100_000);
    p.stage1.particles = 3;
    let mut h = harness(TelligramApp::new(config(
        dir.path(),
        Project::new(Run::new("CAMEL", "camel", 2, p)),
    )));
    start_run(&mut h);
    h.get_by_label("Pause").click();
    h.step();
    wait_for(&mut h, "the pause", 10, |a| a.status() == Some(RunStatus::Paused));
    let before = h.state().latest_snapshot().unwrap().clone();
    assert_eq!(before.particles.len(), 3);
    // The strip scrolls sideways: bring the third variant into view, then click it.
    h.get_by_label("Use variant 3").scroll_to_me();
    h.step();
    h.get_by_label("Use variant 3").click();
    h.step();
    let geometry = |l: &[telligram::LetterSnapshot]| -> Vec<_> {
        l.iter().map(|l| (l.pose, l.joints.clone())).collect()
    };
    let want = geometry(&before.particles[2].letters);
    wait_for(&mut h, "the pick", 10, |a| {
        a.latest_snapshot()
            .is_some_and(|s| geometry(&s.particles[0].letters) == want)
    });
    let now = h.state().latest_snapshot().unwrap();
    assert_eq!(
        geometry(&now.particles[2].letters),
        geometry(&before.particles[0].letters)
    );
}

#[test]
fn unknown_prompt_explains_and_suggests() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(TelligramApp::new(config(
        dir.path(),
        Project::new(Run::new("CAMEL", "", 0, fast_params(50))),
    )));
    type_into(&mut h, "Prompt", "camell");
    h.step();
    assert!(h.query_by_label_contains("no silhouette matches").is_some());
    // A suggestion is one click away.
    h.get_all_by_label("camel")
        .next()
        .expect("no suggestion 'camel'")
        .click();
    h.step();
    assert_eq!(h.state().document().run.silhouette.typed(), "camel");
}

#[test]
fn a_run_that_cannot_start_explains_why() {
    let dir = tempfile::tempdir().unwrap();
    let doc = Project::new(Run::new("CAMEL", "no-such-figure-xyz", 0, fast_params(50)));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    h.get_by_label("Start").click();
    h.step();
    wait_for(&mut h, "the failure", 30, |a| {
        a.status() == Some(RunStatus::Stopped)
    });
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("no silhouette matches"), "{banner}");
    // Both the banner and the prompt field's note say what would match.
    assert_eq!(h.query_all_by_label_contains("closest prompts").count(), 2);
    // The app is usable: fix the prompt and start again.
    h.get_by_label("Prompt").focus();
    h.step();
    h.get_by_label("Prompt").set_text_value_accesskit("camel");
    h.step();
    h.get_by_label("Start").click();
    h.step();
    wait_for(&mut h, "the run", 60, |a| iteration(a) >= 2);
}

#[test]
fn realize_then_export_svg_and_png_through_the_dialog() {
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("out.svg");
    let mut params = fast_params(30);
    params.stage2.output_size = 256;
    params.export.png_size = 256;
    let cfg = config(
        &dir.path().join("data"),
        Project::new(Run::new("CAMEL", "camel", 0, params)),
    )
    .with_dialog(FixedDialog(svg_path.clone()));
    let mut h = harness(TelligramApp::new(cfg));
    start_run(&mut h);
    wait_for(&mut h, "the run to finish", 60, |a| {
        a.status() == Some(RunStatus::Finished)
    });
    h.get_by_label("Realize").click();
    h.step();
    assert!(h.state().is_realizing());
    wait_for(&mut h, "Stage 2", 60, |a| a.calligram().is_some());
    assert_eq!(h.state().calligram().map(|c| c.output.letters.len()), Some(5));
    assert!(
        h.query_by_label("realised calligram").is_some(),
        "the canvas does not show the calligram"
    );

    h.get_by_label("Export SVG").click();
    h.step();
    let svg = std::fs::read_to_string(&svg_path).expect("the SVG was written");
    assert!(svg.contains("<path") && !svg.contains("<image"));
    let tree = telligram::parse_svg(&svg).expect("the SVG parses");
    assert!(tree.root().has_children(), "the SVG draws nothing");
    // The app's Stage 2 and writers are `telligram realize`'s: the project it
    // would save realises headless into the same SVG, byte for byte.
    let project = ProjectFile::new(telligram_ui::state::for_file(h.state().document()));
    let scorer = telligram::Scorer::embedded().unwrap();
    let cli = dir.path().join("cli");
    telligram::realize_project(&project, None, &cli, &scorer).unwrap();
    let cli_svg = std::fs::read_to_string(cli.join("calligram.svg")).unwrap();
    assert!(cli_svg == svg, "the app's SVG differs from telligram realize's");

    let png_path = dir.path().join("out.png");
    h.state_mut().set_dialog(Box::new(FixedDialog(png_path.clone())));
    h.get_by_label("Export PNG").click();
    h.step();
    let img = image::open(&png_path).expect("the PNG was written").to_luma8();
    assert_eq!(img.dimensions(), (256, 256));
    assert!(img.pixels().any(|p| p[0] < 100), "the PNG is blank");

    // An unwritable path is an error in the banner, not a crash.
    let bad = dir.path().join("missing-dir").join("x.svg");
    h.state_mut().set_dialog(Box::new(FixedDialog(bad)));
    h.get_by_label("Export SVG").click();
    h.step();
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("cannot write"), "{banner}");
}

//! The designer's controls and Auto, through the whole window: the four
//! controls come first and the engine's settings sit under a closed Advanced
//! header; each control's ends give the engine's documented Params; a burst
//! of edits with Auto on starts one run (and its calligram is realised
//! without Start or Realize), with Auto off none.

use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use telligram::{Control, Controls, Params, Project, Run};
use telligram_ui::{FixedDialog, TelligramApp};

use super::*;

fn has(h: &Harness<'_, TelligramApp>, label: &str) -> bool {
    h.query_all_by_label(label).next().is_some()
}

/// The params `c` at `v` gives from the defaults, by the engine's mapping.
fn expected(c: Control, v: f64) -> Params {
    let mut p = Params::default();
    c.apply(v, &mut p);
    p
}

#[test]
fn the_designer_controls_come_first_and_the_settings_are_under_advanced() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    h.run();
    for l in [
        "Figure – Legibility",
        "Fill",
        "Weight",
        "Variation",
        "New variation",
        "Auto",
        "Advanced",
    ] {
        assert!(has(&h, l), "no {l:?}");
    }
    assert!(!has(&h, "w_sem"), "Advanced starts closed");
    h.get_by_label("Advanced").click();
    h.run();
    assert!(
        has(&h, "w_sem") && has(&h, "steps"),
        "Advanced opens the settings"
    );
}

#[test]
fn each_control_sets_its_documented_params() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    h.run();
    assert_eq!(h.state().document().run.params, Params::default());
    for (c, label) in [
        (Control::Figure, "Figure – Legibility"),
        (Control::Fill, "Fill"),
        (Control::Weight, "Weight"),
    ] {
        for end in [0.0, 1.0] {
            h.get_by_label(label).set_value_accesskit(end);
            h.run();
            let doc = h.state().document();
            assert_eq!(doc.run.params, expected(c, end), "{label} at {end}");
            assert_eq!(c.get(&doc.controls), end, "{label} at {end}");
        }
        // Back to the default point: the defaults again.
        h.get_by_label(label)
            .set_value_accesskit(c.get(&Controls::default()));
        h.run();
        assert_eq!(h.state().document().run.params, Params::default(), "{label}");
    }
    // The figure end the README names: no readability force, no pose limits.
    h.get_by_label("Figure – Legibility").set_value_accesskit(1.0);
    h.run();
    let s1 = &h.state().document().run.params.stage1;
    assert_eq!((s1.lambda_read, s1.limit_stiffness), (0.0, 0.0));
    h.get_by_label("New variation").click();
    h.run();
    let doc = h.state().document();
    assert_eq!((doc.run.seed, doc.controls.variation), (1, 1));
}

#[test]
fn the_controls_are_saved_and_reopened() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.json");
    let doc = Project::new(Run::new("OX", "ox", 0, fast_params(20)));
    let cfg = config(&dir.path().join("data"), doc).with_dialog(FixedDialog(file.clone()));
    let mut h = harness(TelligramApp::new(cfg));
    h.run();
    h.get_by_label("Fill").set_value_accesskit(0.9);
    h.get_by_label("Figure – Legibility").set_value_accesskit(0.25);
    h.run();
    h.get_by_label("Save").click();
    h.run();
    let chosen = h.state().document().controls;
    let saved = Project::load(&file).unwrap();
    assert_eq!(saved.controls, chosen);
    assert_eq!((chosen.fill, chosen.figure), (0.9, 0.25));
    let cfg = config(&dir.path().join("data2"), Project::default()).with_dialog(FixedDialog(file));
    let mut h = harness(TelligramApp::new(cfg));
    h.get_by_label("Open").click();
    h.run();
    assert_eq!(h.state().document().controls, chosen);
    assert_eq!(h.state().document().run.params.stage2.fill, 0.9);
}

fn auto_app(dir: &std::path::Path, on: bool) -> Harness<'static, TelligramApp> {
    let mut p = fast_params(40);
    p.stage2.output_size = 256;
    let mut doc = Project::new(Run::new("", "", 0, p));
    doc.controls = Controls::from_run(&doc.run);
    let mut cfg = config(dir, doc);
    cfg.auto = on;
    // Long enough that the whole burst below falls inside it.
    cfg.auto_debounce = Duration::from_millis(1500);
    harness(TelligramApp::new(cfg))
}

/// Typing a word and a prompt, then moving a control: many edits.
fn burst(h: &mut Harness<'_, TelligramApp>) -> Duration {
    let start = Instant::now();
    type_into(h, "Text", "OX");
    type_into(h, "Prompt", "ox");
    h.get_by_label("Fill").set_value_accesskit(0.7);
    h.step();
    h.get_by_label("Weight").set_value_accesskit(0.6);
    h.step();
    start.elapsed()
}

#[test]
fn a_burst_of_edits_with_auto_on_starts_one_run_and_realises_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = auto_app(dir.path(), true);
    h.run();
    let took = burst(&mut h);
    assert!(took < Duration::from_millis(1500), "the burst took {took:?}");
    assert_eq!(h.state().runs_started(), 0, "a run started before the quiet");
    assert!(h.state().auto_pending());
    wait_for(&mut h, "Auto's run", 20, |a| a.runs_started() > 0);
    wait_for(&mut h, "the realised calligram", 60, |a| a.calligram().is_some());
    assert_eq!(h.state().runs_started(), 1, "one run for the whole burst");
    assert_eq!(h.state().document().run.text, "OX");
    assert_eq!(h.state().document().run.params.stage2.fill, 0.7);
    // Fill alone on a finished run: Stage 2 again, no new Stage 1.
    assert_eq!(h.state().calligrams_made(), 1);
    h.get_by_label("Fill").set_value_accesskit(0.1);
    h.step();
    wait_for(&mut h, "Stage 2 again", 30, |a| a.calligrams_made() == 2);
    assert_eq!(h.state().runs_started(), 1, "Fill started Stage 1 again");
}

#[test]
fn with_auto_off_edits_start_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = auto_app(dir.path(), false);
    h.run();
    burst(&mut h);
    let end = Instant::now() + Duration::from_millis(2000);
    while Instant::now() < end {
        h.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(h.state().runs_started(), 0);
    assert!(!h.state().auto_pending());
    // Switched on, the next edit runs.
    h.get_by_label("Auto").click();
    h.step();
    assert!(h.state().auto());
    type_into(&mut h, "Text", "O");
    wait_for(&mut h, "Auto's run", 20, |a| a.runs_started() == 1);
}

#[test]
fn a_preset_saves_the_controls_and_picking_it_sets_them_again() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    h.run();
    h.get_by_label("Fill").set_value_accesskit(0.2);
    h.get_by_label("Figure – Legibility").set_value_accesskit(0.9);
    h.run();
    h.get_by(|n| n.placeholder() == Some("preset name")).focus();
    h.run();
    h.get_by(|n| n.placeholder() == Some("preset name"))
        .type_text("Mine");
    h.run();
    h.get_by_label("Save preset").click();
    h.run();
    h.get_by_label("Fill").set_value_accesskit(0.9);
    h.get_by_label("Figure – Legibility").set_value_accesskit(0.1);
    h.run();
    assert_eq!(h.state().document().run.params.stage2.fill, 0.9);
    // A new window with the same app data lists it.
    drop(h);
    let mut doc = Project::default();
    doc.run.seed = 4;
    doc.controls.variation = 4;
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    h.run();
    h.get_by_label("Preset").click();
    h.run();
    h.get_by_label("Mine").click();
    h.run();
    let doc = h.state().document();
    let want = Controls {
        figure: 0.9,
        fill: 0.2,
        weight: 0.5,
        variation: 4,
    };
    assert_eq!(doc.controls, want);
    let mut p = Params::default();
    want.apply(&mut p);
    assert_eq!(doc.run.params, p);
}

#[test]
fn the_figure_guide_shows_the_targets_behind_the_canvas() {
    let dir = tempfile::tempdir().unwrap();
    let doc = Project::new(Run::new("CAMEL", "camel", 0, fast_params(20)));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    h.run();
    assert!(!h.state().view().guide, "off at the start");
    assert!(!h.state().figure_guide_shown());
    h.get_by_label("Figure guide").click();
    h.run();
    assert!(h.state().view().guide);
    assert!(h.state().figure_guide_shown(), "no guide for camel");
    // A prompt with no library silhouettes has none; nothing fails.
    type_into(&mut h, "Prompt", "zzqx");
    h.run();
    assert!(!h.state().figure_guide_shown());
}

#[test]
fn auto_keeps_pins_and_hand_set_poses_when_it_restarts() {
    let dir = tempfile::tempdir().unwrap();
    let mut doc = Project::new(Run::new("OX", "ox", 0, fast_params(100_000)));
    let pose = telligram::Pose::new(0.3, 0.4, 0.02, 0.02, 0.1);
    doc.set_override(0, pose);
    doc.set_pinned(1, true);
    let mut cfg = config(dir.path(), doc);
    cfg.auto = true;
    cfg.auto_debounce = Duration::from_millis(100);
    let mut h = harness(TelligramApp::new(cfg));
    h.run();
    h.get_by_label("Figure – Legibility").set_value_accesskit(0.8);
    h.step();
    wait_for(&mut h, "Auto's run", 30, |a| iteration(a) >= 2);
    // Another control mid-run: Auto restarts the run, from the same layout.
    h.get_by_label("Figure – Legibility").set_value_accesskit(0.6);
    h.step();
    wait_for(&mut h, "the second run", 30, |a| {
        a.runs_started() == 2 && iteration(a) >= 2
    });
    let doc = h.state().document();
    assert_eq!(doc.run.overrides.first().copied().flatten(), Some(pose));
    assert!(doc.is_pinned(1));
    let snap = h.state().latest_snapshot().unwrap();
    let letters = &snap.particles[0].letters;
    assert!(letters[1].pinned && !letters[0].pinned);
}

#[test]
fn the_final_calligram_shows_beside_its_target_with_the_guide_on() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = fast_params(20);
    p.stage2.output_size = 256;
    let doc = Project::new(Run::new("OX", "ox", 0, p));
    let mut h = harness(TelligramApp::new(config(dir.path(), doc)));
    h.run();
    h.get_by_label("Figure guide").click();
    h.run();
    start_run(&mut h);
    wait_for(&mut h, "the end of the run", 60, |a| {
        a.status() == Some(telligram_ui::worker::RunStatus::Finished)
    });
    h.get_by_label("Realize").click();
    wait_for(&mut h, "the calligram", 60, |a| a.calligram().is_some());
    h.run();
    assert!(
        has(&h, "Target (the figure guide)"),
        "no target beside the calligram"
    );
    assert!(h.state().figure_guide_shown());
}

#[test]
fn a_project_whose_font_is_missing_opens_in_hershey_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let mut params = fast_params(5);
    params.layout.font = "No Such Family Anywhere".into();
    let path = dir.path().join("elsewhere.json");
    let mut doc = Project::new(Run::new("ox", "ox", 0, params));
    doc.state = None;
    telligram::ProjectFile {
        project: doc,
        iou: None,
    }
    .save(&path)
    .unwrap();
    let before = std::fs::read(&path).unwrap();
    let mut cfg = config(dir.path(), Project::default());
    cfg.open = Some(path.clone());
    let mut h = harness(TelligramApp::new(cfg));
    h.run();
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(
        banner.contains("No Such Family Anywhere") && banner.contains(telligram::HERSHEY),
        "{banner}"
    );
    assert_eq!(h.state().document().run.params.layout.font, telligram::HERSHEY);
    assert_eq!(h.state().document().run.text, "ox");
    // The file is as it was, and the letters are on the canvas.
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert!(has(&h, "Pin o (1)"));
}

/// The editor's layout of "ox" in `font`, as the canvas draws it.
fn layout_in(font: &str) -> telligram_ui::scene::Scene {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("temp dir: {e}"));
    let mut params = fast_params(5);
    params.layout.font = font.into();
    let cfg = config(dir.path(), Project::new(Run::new("ox", "ox", 0, params)));
    let mut h = harness(TelligramApp::new(cfg));
    h.run();
    match h.state().layout_scene() {
        Some(scene) => scene.clone(),
        None => panic!("no layout of \"ox\" in {font}"),
    }
}

#[test]
fn an_outline_font_shows_its_own_letters_on_the_canvas_at_once() {
    let scene = layout_in("DejaVu Sans");
    assert_eq!(scene.letters.len(), 2);
    for l in &scene.letters {
        // The font's outline, placed where the letter's skeleton is: every
        // joint lies inside the outline's box (within half a percent of the
        // paper: the centre line runs out to each stroke's end).
        assert!(
            l.outline.len() > 8,
            "{}: {} outline segments",
            l.ch,
            l.outline.len()
        );
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in l.outline.iter().flatten() {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        let e = 5e-3;
        for j in &l.joints {
            assert!(
                (lo[0] - e..=hi[0] + e).contains(&j[0]) && (lo[1] - e..=hi[1] + e).contains(&j[1]),
                "{}: joint {j:?} outside the outline's box {lo:?}..{hi:?}",
                l.ch
            );
        }
    }
    // The Hershey letters are their strokes: no outline.
    let scene = layout_in(telligram::HERSHEY);
    assert_eq!(scene.letters.len(), 2);
    assert!(scene.letters.iter().all(|l| l.outline.is_empty()));
}

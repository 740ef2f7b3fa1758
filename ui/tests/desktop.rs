//! The app as a desktop tool: keyboard shortcuts, export options reaching the
//! files, the target silhouettes steering a live run, files dropped on the
//! window, and the in-app file dialog where no portal answers.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::{Key, Modifiers};
use egui_kittest::kittest::{NodeT as _, Queryable};
use egui_kittest::Harness;
use telligram::{Library, Params, Project, Run, SilhouetteSource};
use telligram_ui::worker::RunStatus;
use telligram_ui::{FixedDialog, InAppDialog, TelligramApp};

pub use common::*;

const CMD: Modifiers = Modifiers::COMMAND;

fn finished_run(dir: &Path, params: Params, dialog: PathBuf) -> Harness<'static, TelligramApp> {
    let cfg = config(
        &dir.join("data"),
        Project::new(Run::new("CAMEL", "camel", 0, params)),
    )
    .with_dialog(FixedDialog(dialog));
    let mut h = harness(TelligramApp::new(cfg));
    h.key_press(Key::Space);
    h.step();
    wait_for(&mut h, "the run to finish", 60, |a| {
        a.status() == Some(RunStatus::Finished)
    });
    h
}

fn realize_by_shortcut(h: &mut Harness<'_, TelligramApp>) {
    h.key_press_modifiers(CMD, Key::R);
    h.step();
    assert!(h.state().is_realizing(), "Ctrl+R did not start Stage 2");
    wait_for(h, "Stage 2", 60, |a| a.calligram().is_some());
}

fn small_params(steps: usize) -> Params {
    let mut p = fast_params(steps);
    p.stage2.output_size = 256;
    p.export.png_size = 200;
    p
}

#[test]
fn shortcuts_run_realize_save_open_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("by-shortcut.svg");
    let mut h = finished_run(dir.path(), small_params(30), svg.clone());

    // Finished: nothing runs, so Stop is off and Start continues.
    assert!(
        h.get_by_label("Stop").accesskit_node().is_disabled(),
        "Stop stays enabled after the run finished"
    );
    assert!(!h.get_by_label("Start").accesskit_node().is_disabled());

    realize_by_shortcut(&mut h);
    h.key_press_modifiers(CMD, Key::E);
    h.step();
    let text = std::fs::read_to_string(&svg).expect("Ctrl+E wrote the SVG");
    telligram::parse_svg(&text).expect("the SVG parses");

    let png = dir.path().join("by-shortcut.png");
    h.state_mut().set_dialog(Box::new(FixedDialog(png.clone())));
    h.key_press_modifiers(CMD | Modifiers::SHIFT, Key::E);
    h.step();
    let img = image::open(&png).expect("Ctrl+Shift+E wrote the PNG");
    assert_eq!((img.width(), img.height()), (200, 200));

    let project = dir.path().join("by-shortcut.json");
    h.state_mut().set_dialog(Box::new(FixedDialog(project.clone())));
    h.key_press_modifiers(CMD, Key::S);
    h.step();
    let saved = Project::load(&project).expect("Ctrl+S saved the project");
    assert_eq!(saved.run.text, "CAMEL");

    // Ctrl+O opens it in a fresh window.
    let cfg = config(&dir.path().join("data2"), Project::default()).with_dialog(FixedDialog(project.clone()));
    let mut h2 = harness(TelligramApp::new(cfg));
    h2.key_press_modifiers(CMD, Key::O);
    h2.step();
    assert_eq!(h2.state().project_path(), Some(project.as_path()));
    assert_eq!(h2.state().document().run.text, "CAMEL");
}

#[test]
fn space_starts_pauses_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(
        dir.path(),
        Project::new(Run::new("OX", "ox", 0, fast_params(100_000))),
    );
    let mut h = harness(TelligramApp::new(cfg));
    h.key_press(Key::Space);
    h.step();
    wait_for(&mut h, "the run", 60, |a| {
        iteration(a) >= 2 && a.status() == Some(RunStatus::Running)
    });
    h.key_press(Key::Space);
    h.step();
    wait_for(&mut h, "the pause", 10, |a| a.status() == Some(RunStatus::Paused));
    h.key_press(Key::Space);
    h.step();
    wait_for(&mut h, "the resume", 10, |a| {
        a.status() == Some(RunStatus::Running)
    });
    // Typing a space into a text field is text, not a shortcut.
    h.get_by_label("Stop").click();
    h.step();
    wait_for(&mut h, "the stop", 10, |a| a.status() == Some(RunStatus::Stopped));
    h.get_by_label("Text").focus();
    h.step();
    h.key_press(Key::Space);
    h.step();
    h.step();
    assert_eq!(
        h.state().status(),
        Some(RunStatus::Stopped),
        "Space in the text field started a run"
    );
}

#[test]
fn export_options_reach_the_files_and_the_project() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("options.png");
    let mut h = finished_run(dir.path(), small_params(30), png.clone());
    realize_by_shortcut(&mut h);

    h.get_by_label("Export options").click();
    h.run();
    h.get_by_label("transparent").click();
    h.step();
    h.get_by_label("letter_crops").click();
    h.step();
    h.key_press(Key::Escape);
    h.step();
    let e = &h.state().document().run.params.export;
    assert!(
        e.transparent && e.letter_crops,
        "the options did not reach the document: {e:?}"
    );

    h.key_press_modifiers(CMD | Modifiers::SHIFT, Key::E);
    h.step();
    let img = image::open(&png).expect("the PNG was written").to_rgba8();
    assert_eq!(img.get_pixel(0, 0)[3], 0, "the background is not transparent");
    assert!(img.pixels().any(|p| p[3] == 255), "the PNG has no ink");
    let letters = dir.path().join("options_letters");
    let crops = std::fs::read_dir(&letters)
        .expect("the letter crops were written")
        .count();
    assert_eq!(crops, 5, "one crop per letter of CAMEL");
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("letter crops"), "{banner}");

    // Remembered per project.
    let project = dir.path().join("options.json");
    h.state_mut().set_dialog(Box::new(FixedDialog(project.clone())));
    h.key_press_modifiers(CMD, Key::S);
    h.step();
    let saved = Project::load(&project).expect("saved");
    assert!(saved.run.params.export.transparent && saved.run.params.export.letter_crops);
}

/// Intersection over union of `x0 > 0.5` with a mask.
fn iou(x0: &[f32], mask: &[f32]) -> f64 {
    let (mut i, mut u) = (0usize, 0usize);
    for (a, b) in x0.iter().zip(mask) {
        let (a, b) = (*a > 0.5, *b > 0.5);
        i += (a && b) as usize;
        u += (a || b) as usize;
    }
    i as f64 / u.max(1) as f64
}

#[test]
fn switching_a_target_off_steers_the_next_snapshot() {
    let dir = tempfile::tempdir().unwrap();
    let params = fast_params(100_000);
    let project = dir.path().join("targets.json");
    let cfg = config(
        dir.path(),
        Project::new(Run::new("CAMEL", "camel", 0, params.clone())),
    )
    .with_dialog(FixedDialog(project.clone()));
    let mut h = harness(TelligramApp::new(cfg));
    h.step();
    let ids = h.state().target_ids();
    assert!(ids.len() >= 2, "camel shows fewer than two targets: {ids:?}");

    // The base silhouettes of each target alone, as the prior sees them (a
    // target may hold more than one drawing: the prior's x0 can be any of them).
    let lib = Library::embedded().unwrap();
    let source = SilhouetteSource::from_prompt(lib, "camel").unwrap();
    let alone = |keep: &str| -> Vec<Vec<f32>> {
        let mut p = params.clone();
        p.prior.exclude = ids.iter().filter(|i| *i != keep).cloned().collect();
        let cond = telligram::Condition {
            prompt: "camel".into(),
            guidance_scale: 1.0,
        };
        telligram::build_prior(Some(&source), &cond, &p, 0, telligram::device_of(&p).unwrap())
            .unwrap()
            .1
            .iter()
            .map(|s| s.data.clone())
            .collect()
    };
    let kept = alone(&ids[0]);
    let dropped: Vec<Vec<f32>> = ids[1..].iter().flat_map(|i| alone(i)).collect();
    let best = |x0: &[f32], drawings: &[Vec<f32>]| drawings.iter().map(|d| iou(x0, d)).fold(0.0, f64::max);

    // Every target but the first switched off (camel has the first sets' two
    // and the colour sets' three drawings), one click each.
    start_run(&mut h);
    let off: Vec<String> = ids[1..].to_vec();
    for id in &off {
        h.get_by_label(&format!("silhouette {id}")).click();
        h.step();
    }
    assert_eq!(h.state().document().run.params.prior.exclude, off);
    // The worker answers the change with a snapshot of its last iteration
    // (still the old prior's x0); the iteration after it ran under the new one.
    wait_for(&mut h, "the worker to take the change", 30, |a| {
        a.latest_snapshot()
            .is_some_and(|s| s.params.prior.exclude.len() == off.len())
    });
    let switched_at = iteration(h.state());
    // The prior is rebuilt for the new targets; under a loaded machine (the
    // whole suite at once) that can take a few iterations, so the snapshot
    // looked at is the first after the switch whose x0 is one of the kept
    // target's drawings; it must then be nearer them than any drawing that
    // was switched off (a wait that never ends fails the test too).
    wait_for(&mut h, "a snapshot under the new prior", 30, |a| {
        a.latest_snapshot().is_some_and(|s| {
            s.iteration > switched_at + 1
                && s.particles[0].x0.as_ref().is_some_and(|x0| best(x0, &kept) > 0.8)
        })
    });
    let snap = h.state().latest_snapshot().unwrap();
    let x0 = snap.particles[0]
        .x0
        .as_ref()
        .expect("the snapshot has the prior's x0");
    let (to_kept, to_dropped) = (best(x0, &kept), best(x0, &dropped));
    eprintln!("x0 IoU: kept {to_kept:.3}, switched off {to_dropped:.3}");
    assert!(
        to_kept > 0.8 && to_kept > to_dropped + 0.1,
        "x0 follows the kept target {to_kept:.3} vs the switched-off one {to_dropped:.3}"
    );

    // Saved with the project.
    h.get_by_label("Stop").click();
    h.step();
    h.key_press_modifiers(CMD, Key::S);
    h.step();
    let saved = Project::load(&project).expect("saved");
    assert_eq!(saved.run.params.prior.exclude, off);
}

/// A user's silhouette file: an ellipse.
fn blob_svg(dir: &Path) -> PathBuf {
    let p = dir.join("blob.svg");
    std::fs::write(
        &p,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><ellipse cx="5" cy="5" rx="4.5" ry="3"/></svg>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    p
}

#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn drop_file(h: &mut Harness<'_, TelligramApp>, path: &Path) {
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.to_owned())));
    h.step();
    h.step();
}

#[test]
fn dropped_files_become_the_silhouette_or_open_the_project() {
    let dir = tempfile::tempdir().unwrap();
    let svg = blob_svg(dir.path());
    let cfg = config(
        &dir.path().join("data"),
        Project::new(Run::new("OX", "ox", 0, fast_params(20))),
    );
    let mut h = harness(TelligramApp::new(cfg));
    drop_file(&mut h, &svg);
    assert_eq!(
        h.state().document().run.silhouette.typed(),
        svg.display().to_string()
    );

    let txt = dir.path().join("notes.txt");
    std::fs::write(&txt, "hello").unwrap();
    drop_file(&mut h, &txt);
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("not a silhouette"), "{banner}");
    assert_eq!(
        h.state().document().run.silhouette.typed(),
        svg.display().to_string(),
        "a bad drop changed the prompt"
    );

    let project = dir.path().join("dropped.json");
    Project::new(Run::new("BOB", "cat", 3, fast_params(20)))
        .save(&project)
        .unwrap();
    drop_file(&mut h, &project);
    assert_eq!(h.state().document().run.text, "BOB");
    assert_eq!(h.state().project_path(), Some(project.as_path()));
}

#[test]
fn without_a_portal_the_in_app_dialog_confirms_cancels_and_asks_before_replacing() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = finished_run(dir.path(), small_params(30), PathBuf::new());
    h.state_mut().set_dialog(Box::new(InAppDialog));
    realize_by_shortcut(&mut h);

    // Ctrl+E: the dialog opens with the text's name; Enter writes it.
    h.key_press_modifiers(CMD, Key::E);
    h.run();
    let (req, _) = h
        .state()
        .open_file_dialog()
        .expect("Ctrl+E opened the in-app dialog");
    assert_eq!(req.default_name, "camel.svg");
    let typed = dir.path().join("camel.svg");
    // The name is selected: typing an absolute path replaces it.
    h.get_by_label("File name")
        .type_text(&typed.display().to_string());
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert!(h.state().open_file_dialog().is_none(), "Enter did not confirm");
    let first = std::fs::read_to_string(&typed).expect("the SVG was written where the dialog pointed");
    telligram::parse_svg(&first).expect("the SVG parses");

    // Again: the file exists, so Enter asks; Escape keeps it, Replace writes.
    std::fs::write(&typed, "old").unwrap();
    h.key_press_modifiers(CMD, Key::E);
    h.run();
    assert_eq!(
        h.state().open_file_dialog().map(|(r, _)| r.start_dir.clone()),
        Some(Some(dir.path().to_owned())),
        "the dialog does not start where the last file went"
    );
    h.key_press(Key::Enter);
    h.run();
    assert!(h
        .query_by_label("camel.svg already exists. Replace it?")
        .is_some());
    h.key_press(Key::Escape);
    h.run();
    assert_eq!(
        std::fs::read_to_string(&typed).unwrap(),
        "old",
        "Keep replaced the file"
    );
    assert!(h.state().open_file_dialog().is_some(), "Keep closed the dialog");
    h.key_press(Key::Enter);
    h.run();
    h.get_by_label("Replace").click();
    h.run();
    assert!(
        std::fs::read_to_string(&typed).unwrap().contains("<svg"),
        "Replace did not write"
    );

    // Ctrl+S on an unsaved project: the dialog; Escape cancels and writes nothing.
    h.key_press_modifiers(CMD, Key::S);
    h.run();
    let (req, _) = h
        .state()
        .open_file_dialog()
        .expect("Ctrl+S opened the in-app dialog");
    assert_eq!(req.default_name, "project.json");
    h.key_press(Key::Escape);
    h.run();
    assert!(h.state().open_file_dialog().is_none(), "Escape did not cancel");
    assert!(!dir.path().join("project.json").exists());
    assert_eq!(h.state().project_path(), None);
}

#[test]
fn realize_needs_no_silhouette_once_stage1_ran() {
    let dir = tempfile::tempdir().unwrap();
    let shape = blob_svg(dir.path());
    let prompt = shape.display().to_string();
    let cfg = config(
        &dir.path().join("data"),
        Project::new(Run::new("OX", &prompt, 0, small_params(20))),
    );
    let mut h = harness(TelligramApp::new(cfg));
    h.key_press(Key::Space);
    h.step();
    wait_for(&mut h, "the run to finish", 60, |a| {
        a.status() == Some(RunStatus::Finished)
    });
    // The silhouette goes away: Stage 2 works from the saved state alone.
    std::fs::remove_file(&shape).unwrap();
    realize_by_shortcut(&mut h);
    assert_eq!(h.state().calligram().map(|c| c.output.letters.len()), Some(2));
}

#[path = "../../tests/support/tiny_prior.rs"]
mod tiny;

/// The engine's tiny test prior, in the same folder the engine's tests use.
fn tiny_prior() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tiny-prior");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/export_prior.py");
    tiny::export_tiny_prior(&script, &dir);
    dir
}

#[test]
fn a_neural_prior_runs_a_prompt_the_library_does_not_know() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = fast_params(12);
    p.prior.model = telligram::PriorChoice::TorchScript(tiny_prior());
    let cfg = config(
        &dir.path().join("data"),
        Project::new(Run::new("MERLION", "merlion", 0, p)),
    );
    let mut h = harness(TelligramApp::new(cfg));
    h.step();
    // The editor answers from the model's embeddings, not the library.
    assert!(h
        .query_by_label_contains("Neural prior: tiny random UNet")
        .is_some());
    h.get_by_label("Start").click();
    h.step();
    wait_for(&mut h, "the run to finish", 60, |a| {
        a.status() == Some(RunStatus::Finished)
    });
    let snap = h.state().latest_snapshot().unwrap();
    assert_eq!(snap.iteration, 12);
    assert!(snap.losses.total.is_finite());
    // Dropping a prior folder (or its manifest) chooses it; a folder that is
    // not one leaves the prior as it was, with the reason.
    let mut h = harness(TelligramApp::new(config(
        &dir.path().join("data3"),
        Project::new(Run::new("CAT", "cat", 0, fast_params(12))),
    )));
    let empty = dir.path().join("not-a-prior");
    std::fs::create_dir_all(&empty).unwrap();
    drop_file(&mut h, &empty);
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("manifest.json"), "{banner}");
    assert_eq!(
        h.state().document().run.params.prior.model.to_string(),
        "embedded"
    );
    drop_file(&mut h, &tiny_prior().join("manifest.json"));
    assert_eq!(
        h.state().document().run.params.prior.model,
        telligram::PriorChoice::TorchScript(tiny_prior())
    );
    assert!(h
        .state()
        .banner_text()
        .unwrap_or_default()
        .starts_with("Neural prior: tiny random UNet"));
    // A prompt the model has no embedding for says how to add it.
    let doc = Project::new(Run::new(
        "CAT",
        "cello",
        0,
        h.state().document().run.params.clone(),
    ));
    let mut h = harness(TelligramApp::new(config(&dir.path().join("data2"), doc)));
    h.step();
    assert!(h
        .query_by_label_contains("scripts/export_prior.py embed")
        .is_some());
}

/// Start on a finished run has nothing left to run: it says so (how to go on,
/// how to run again) and leaves the run and what the canvas shows of it as
/// they were, instead of running no iteration and clearing the readings.
#[test]
fn start_on_a_finished_run_says_so_and_keeps_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = finished_run(dir.path(), small_params(30), dir.path().join("unused.svg"));
    let before = h.state().document().state.as_ref().map(|s| s.iteration);
    assert_eq!(before, Some(30), "the finished run is the document's state");
    h.get_by_label("Start").click();
    h.step();
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(
        banner.contains("finished") && banner.contains("steps") && banner.contains("Reset"),
        "{banner}"
    );
    assert_eq!(h.state().status(), Some(RunStatus::Finished));
    assert_eq!(h.state().document().state.as_ref().map(|s| s.iteration), before);
}

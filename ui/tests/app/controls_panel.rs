//! The parameter panel is generated from the engine's settings table: every
//! entry of `telligram::FIELDS` has a widget under its label once its section is
//! open, and the toolbar's Export options show the export rows alone.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use telligram::Params;
use telligram_ui::controls::{self, ControlsState};

fn panel() -> Harness<'static, ControlsState> {
    Harness::builder().with_size([480.0, 4000.0]).build_ui_state(
        |ui, st: &mut ControlsState| {
            controls::params_ui(ui, st, false);
        },
        ControlsState::new(&Params::default()),
    )
}

fn has_widget(h: &Harness<'_, ControlsState>, label: &str) -> bool {
    h.query_all_by_label(label).next().is_some()
}

#[test]
fn every_setting_has_a_widget_in_the_panel() {
    let mut h = panel();
    h.run();
    // Run and Stage 1 are open from the start; a closed section shows nothing.
    assert!(has_widget(&h, "steps") && has_widget(&h, "update") && has_widget(&h, "resolution"));
    assert!(!has_widget(&h, "band_width"), "Stage 2 starts closed");
    for (_, title, open) in controls::SECTIONS {
        if !open {
            h.get_by_label(title).click();
            h.run();
        }
    }
    for f in telligram::FIELDS {
        let label = f.label();
        assert!(
            has_widget(&h, &label),
            "no widget labelled {label:?} for {}",
            f.path
        );
    }
}

#[test]
fn a_widget_edits_its_field() {
    let mut h = panel();
    h.run();
    h.get_by_label("skeleton_step").set_value_accesskit(0.5);
    h.run();
    assert_eq!(h.state().edit.stage1.skeleton_step, 0.5);
    h.get_by_label("Stage 2").click();
    h.run();
    h.get_by_label("fit_iterations").set_value_accesskit(3.0);
    h.run();
    assert_eq!(h.state().edit.stage2.fit_iterations, 3);
}

#[test]
fn export_options_show_the_export_rows() {
    let mut h = Harness::builder().with_size([480.0, 400.0]).build_ui_state(
        |ui, st: &mut ControlsState| {
            controls::export_options_ui(ui, st);
        },
        ControlsState::new(&Params::default()),
    );
    h.run();
    for f in telligram::FIELDS {
        let shown = has_widget(&h, &f.label());
        assert_eq!(shown, f.section() == "export", "{}", f.path);
    }
}

#[test]
fn the_prior_selector_takes_a_model_folder_and_the_device_a_cpu() {
    let mut h = panel();
    h.run();
    h.get_by_label("Prior").click();
    h.run();
    assert!(has_widget(&h, "model") && has_widget(&h, "device"));
    h.get_by_label("model").click();
    h.run();
    h.get_by_label("TorchScript model").click();
    h.run();
    // Nothing changes until a folder is typed and the field is left.
    assert_eq!(h.state().edit.prior.model.to_string(), "embedded");
    let hint = "folder from scripts/export_prior.py";
    h.get_by(|n| n.placeholder() == Some(hint)).focus();
    h.run();
    h.get_by(|n| n.placeholder() == Some(hint))
        .type_text("/models/if-i-m");
    h.run();
    assert_eq!(
        h.state().edit.prior.model.to_string(),
        "embedded",
        "applied while typing"
    );
    h.key_press(egui::Key::Enter);
    h.run();
    assert_eq!(
        h.state().edit.prior.model.to_string(),
        "torchscript:/models/if-i-m"
    );
    h.state().edit.validate().unwrap();
    // Back to the embedded prior.
    h.get_by_label("model").click();
    h.run();
    h.get_by_label("Embedded silhouettes").click();
    h.run();
    assert_eq!(h.state().edit.prior.model.to_string(), "embedded");
    assert_eq!(h.state().edit.stage1.device.to_string(), "cpu");
}

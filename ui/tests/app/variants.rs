//! The variants grid: Run variants starts N side by side (4 by default),
//! each cell gets its own live final calligram, picking one makes it the
//! document, and Export all writes N folders (SVG, PNG, project) and a
//! contact sheet — through the window's own widgets.

use egui_kittest::kittest::{NodeT as _, Queryable};
use telligram::{Project, Run};
use telligram_ui::{FixedDialog, TelligramApp};

use super::*;

#[test]
fn run_variants_pick_one_and_export_all() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ox-variants");
    let mut p = fast_params(40);
    p.stage2.output_size = 256;
    p.export.png_size = 256;
    let app = TelligramApp::new(
        config(dir.path(), Project::new(Run::new("OX", "ox", 3, p))).with_dialog(FixedDialog(out.clone())),
    );
    let mut h = harness(app);
    h.run();
    assert_eq!(h.state().variants_count(), 4, "four by default");
    assert!(
        h.get_by_label("Export all…").accesskit_node().is_disabled(),
        "nothing to export with one run"
    );
    h.get_by_label("Run 4 variants").click();
    h.step();
    wait_for(&mut h, "the variants' run to finish", 60, |a| {
        a.status() == Some(RunStatus::Finished)
    });
    let state = h.state().document().state.clone().unwrap();
    assert_eq!(state.particles.len(), 4);
    assert_eq!(h.state().document().run.params.stage1.particles, 4);
    // Every cell gets its variant's final calligram.
    wait_for(&mut h, "a calligram for each variant", 60, |a| {
        a.live_variants_shown() == 4
    });

    // Picking the third makes it the document (and it is realised again).
    h.get_by_label("Use variant 3").scroll_to_me();
    h.step();
    h.get_by_label("Use variant 3").click();
    h.step();
    let doc = h.state().document().state.clone().unwrap();
    assert_eq!(doc.particles[0], state.particles[2]);
    assert_eq!(doc.particles[2], state.particles[0]);

    h.get_by_label("Export all…").click();
    h.step();
    wait_for(&mut h, "Export all", 60, |a| !a.is_exporting_variants());
    let banner = h.state().banner_text().unwrap_or_default().to_owned();
    assert!(banner.contains("Exported 4 variants"), "{banner}");
    for j in 1..=4 {
        let f = out.join(format!("variant-{j}"));
        for file in ["calligram.svg", "calligram.png", "project.json"] {
            assert!(f.join(file).is_file(), "{} has no {file}", f.display());
        }
    }
    // Variant 1 of the export is the document's first: the one picked.
    // (JSON keeps the numbers to their last bit or so: compared within 1e-9.)
    let first = telligram::ProjectFile::load(&out.join("variant-1/project.json")).unwrap();
    let saved = &first.project.state.unwrap().particles[0];
    let joints = |p: &telligram::ParticleState| -> Vec<[f64; 2]> {
        p.letters.iter().flat_map(|l| l.joints.iter().copied()).collect()
    };
    let (a, b) = (joints(saved), joints(&state.particles[2]));
    assert_eq!(a.len(), b.len());
    assert!(a
        .iter()
        .zip(&b)
        .all(|(p, q)| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9));
    assert!(out.join(telligram::CONTACT_SHEET).is_file());
}

#[test]
fn the_variant_count_is_the_users_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    h.run();
    h.get_by_label("Variants").set_value_accesskit(6.0);
    h.run();
    assert_eq!(h.state().variants_count(), 6);
    assert!(h.query_all_by_label("Run 6 variants").next().is_some());
    drop(h);
    // Saved with the app's data: a new window keeps it.
    let mut h = harness(TelligramApp::new(config(dir.path(), Project::default())));
    h.run();
    assert_eq!(h.state().variants_count(), 6);
}

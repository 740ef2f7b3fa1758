//! The engine crate must never depend on the GUI stack (docs/DESIGN.md §2).

#[test]
fn engine_does_not_depend_on_gui_crates() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args([
            "tree",
            "-p",
            "telligram",
            "-e",
            "normal,build",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.contains("tch v"), "cargo tree output looks wrong:\n{tree}");
    for line in tree.lines() {
        let name = line.split_whitespace().next().unwrap_or("");
        for forbidden in ["egui", "eframe", "winit", "egui-wgpu", "egui-winit"] {
            assert_ne!(name, forbidden, "the engine depends on {forbidden}");
        }
    }
}

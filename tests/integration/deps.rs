//! The engine crate must never depend on the GUI stack (docs/DESIGN.md §2),
//! and its library leaves the command line's parser to the binary.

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

/// clap is the binary's: the library's code (everything under `src/` but
/// `main.rs` and `cli/`) never names it, so its settings enums parse from
/// their settings names alone (`FromStr`).
#[test]
fn the_library_does_not_use_clap() {
    fn visit(dir: &std::path::Path, hits: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if !p.ends_with("cli") {
                    visit(&p, hits);
                }
            } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("src/main.rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                if text.contains("clap::") || text.contains("use clap") {
                    hits.push(p.display().to_string());
                }
            }
        }
    }
    let mut hits = Vec::new();
    visit(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut hits,
    );
    assert!(hits.is_empty(), "library files that use clap: {hits:?}");
}

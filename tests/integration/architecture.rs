//! ARCHITECTURE.md stays true: every source file of both crates is named in
//! it, and every `.rs` file it names exists.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The `code spans` of a Markdown text, outside fenced blocks.
fn code_spans(md: &str) -> Vec<String> {
    let mut prose = String::new();
    let mut fenced = false;
    for line in md.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            prose.push_str(line);
            prose.push('\n');
        }
    }
    prose.split('`').skip(1).step_by(2).map(str::to_owned).collect()
}

/// The `*.rs` names in a span (`a.rs`/`b.rs`, `stage1/arrangement.rs`, ...).
fn rs_names(span: &str) -> Vec<String> {
    span.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '/' || c == '.'))
        .filter(|w| w.ends_with(".rs"))
        .map(|w| w.rsplit('/').next().unwrap_or(w).to_owned())
        .collect()
}

#[test]
fn architecture_names_every_module_and_only_real_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let spans = code_spans(&doc);
    let named: Vec<String> = spans.iter().flat_map(|s| rs_names(s)).collect();

    let mut sources = Vec::new();
    for dir in ["src", "ui/src"] {
        rust_files(&root.join(dir), &mut sources);
    }
    let mut missing = Vec::new();
    for f in &sources {
        let base = f.file_name().unwrap().to_string_lossy().into_owned();
        let ok = if base == "mod.rs" {
            let dir = f.parent().unwrap().file_name().unwrap().to_string_lossy();
            spans.iter().any(|s| s.contains(&format!("{dir}/")))
        } else {
            named.contains(&base)
        };
        if !ok {
            missing.push(f.strip_prefix(root).unwrap().display().to_string());
        }
    }
    assert!(missing.is_empty(), "ARCHITECTURE.md does not name: {missing:?}");

    let mut all = sources.clone();
    for dir in ["tests", "ui/tests", "ui/benches", "benches"] {
        if root.join(dir).is_dir() {
            rust_files(&root.join(dir), &mut all);
        }
    }
    all.push(root.join("build.rs"));
    let bases: Vec<String> = all
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let ghosts: Vec<&String> = named.iter().filter(|n| !bases.contains(n)).collect();
    assert!(
        ghosts.is_empty(),
        "ARCHITECTURE.md names files that do not exist: {ghosts:?}"
    );
}

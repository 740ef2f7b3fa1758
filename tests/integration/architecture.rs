//! ARCHITECTURE.md stays true: every source file of both crates is named in
//! it by its path, and every `.rs` path it names exists.
//!
//! Names are paths, resolved where they stand, since several files share a
//! name (`raster.rs`, `pipeline.rs`, `realize.rs`, `mod.rs`, ...): a `## `
//! section whose heading names a folder (`src/`, `ui/src/`) is rooted there,
//! any other at the repository; a top-level bullet that opens with a folder
//! (`` - `stage2/` — ... ``) is that folder of its section. A name resolves
//! against the bullet's folder, then the section's root, then the repository,
//! and counts as the first of those paths that exists. A folder (`stage1/`)
//! names its `mod.rs`.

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

/// A block of the document (a bullet with its continuation lines, or a
/// paragraph or table) with the folders its names resolve against.
struct Block {
    text: String,
    /// The bullet's folder, if it opens with one; the section's root; the
    /// repository.
    bases: Vec<PathBuf>,
}

/// The text of every `code span` of a block.
fn spans_of(text: &str) -> Vec<&str> {
    text.split('`').skip(1).step_by(2).collect()
}

/// The blocks of a Markdown text outside fenced blocks (a code span may go
/// on over a line break, so spans are read per block, not per line).
fn blocks(md: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut fenced = false;
    let mut section = PathBuf::new();
    let mut cur: Option<Block> = None;
    for line in md.lines() {
        if line.trim_start().starts_with("```") {
            out.extend(cur.take());
            fenced = !fenced;
        } else if fenced {
            continue;
        } else if line.starts_with('#') {
            out.extend(cur.take());
            if let Some(heading) = line.strip_prefix("## ") {
                section = spans_of(heading)
                    .into_iter()
                    .find(|s| s.ends_with('/'))
                    .map(PathBuf::from)
                    .unwrap_or_default();
            }
        } else if line.trim().is_empty() {
            out.extend(cur.take());
        } else if let Some(rest) = line.strip_prefix("- ") {
            out.extend(cur.take());
            let folder = rest
                .strip_prefix('`')
                .and_then(|r| r.split_once('`'))
                .map(|(first, _)| first)
                .filter(|f| f.ends_with('/'))
                .map(|f| section.join(f));
            let mut bases: Vec<PathBuf> = folder.into_iter().collect();
            bases.extend([section.clone(), PathBuf::new()]);
            cur = Some(Block {
                text: line.to_owned(),
                bases,
            });
        } else if let Some(b) = &mut cur {
            // Markdown's continuation lines, indented or not.
            b.text.push('\n');
            b.text.push_str(line);
        } else {
            cur = Some(Block {
                text: line.to_owned(),
                bases: vec![section.clone(), PathBuf::new()],
            });
        }
    }
    out.extend(cur);
    out
}

/// The `*.rs` paths and the folders (`a/`) in a span, as written.
fn names(span: &str) -> Vec<&str> {
    span.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '/' || c == '.'))
        .filter(|w| w.ends_with(".rs") || (w.ends_with('/') && w.len() > 1))
        .collect()
}

#[test]
fn architecture_names_every_module_by_its_path_and_only_real_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let mut named = Vec::new();
    let mut ghosts = Vec::new();
    for block in blocks(&doc) {
        for span in spans_of(&block.text) {
            for name in names(span) {
                let found = block
                    .bases
                    .iter()
                    .map(|b| b.join(name))
                    .find(|p| root.join(p).exists());
                match found {
                    Some(p) if name.ends_with('/') => named.push(p.join("mod.rs")),
                    Some(p) => named.push(p),
                    None if name.ends_with(".rs") => ghosts.push(format!("{name} (in `{span}`)")),
                    // A folder that is no module of ours (`assets/`, `letters/`).
                    None => {}
                }
            }
        }
    }
    assert!(
        ghosts.is_empty(),
        "ARCHITECTURE.md names files that do not exist where it names them: {ghosts:?}"
    );

    let mut sources = Vec::new();
    for dir in ["src", "ui/src"] {
        rust_files(&root.join(dir), &mut sources);
    }
    let missing: Vec<String> = sources
        .iter()
        .map(|f| f.strip_prefix(root).unwrap().to_path_buf())
        .filter(|f| !named.contains(f))
        .map(|f| f.display().to_string())
        .collect();
    assert!(missing.is_empty(), "ARCHITECTURE.md does not name: {missing:?}");
}

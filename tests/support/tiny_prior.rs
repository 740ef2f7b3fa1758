//! The tiny test prior, shared by the engine's and the app's tests (included
//! with `#[path]`): `scripts/export_prior.py tiny` exports a random UNet with
//! DeepFloyd IF stage I's interface into the build's temp folder, again only
//! when the script changed (its stamp).

use std::path::Path;
use std::process::Command;

/// The prompts the tiny prior has embeddings for (plus the empty one).
pub const PROMPTS: [&str; 3] = ["camel", "cat", "merlion"];

/// Exports the tiny prior into `dir` with the project's `script`.
pub fn export_tiny_prior(script: &Path, dir: &Path) {
    let mut cmd = Command::new("python3");
    cmd.arg(script).args(["tiny", "--if-changed"]);
    for p in PROMPTS {
        cmd.args(["--prompt", p]);
    }
    let status = cmd
        .arg(dir)
        .status()
        .unwrap_or_else(|e| panic!("python3 does not run: {e}"));
    assert!(
        status.success(),
        "scripts/export_prior.py tiny failed: it needs python3 with venv and, once per machine, the \
         Python package index (torch 2.13.0, diffusers)"
    );
}

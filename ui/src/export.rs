//! File dialogs behind a trait, so the app can be driven headless in tests.
//!
//! Open/Save project use it now; Realize (Stage 2) and SVG/PNG export build on
//! the same trait: they ask [`SaveDialog::save_path`] for a path and write there.

use std::path::PathBuf;

/// Asks the user for a path. Returns `None` when the user cancels.
pub trait SaveDialog {
    /// A path to write, e.g. `save_path("Save project", "project.json", "json")`.
    fn save_path(&self, title: &str, default_name: &str, ext: &str) -> Option<PathBuf>;
    /// An existing file to read, restricted to the given extensions (no dots).
    fn open_path(&self, title: &str, exts: &[&str]) -> Option<PathBuf>;
}

/// Native dialogs through `rfd` (the XDG desktop portal on Linux).
#[derive(Clone, Copy, Debug, Default)]
pub struct RfdDialog;

impl SaveDialog for RfdDialog {
    fn save_path(&self, title: &str, default_name: &str, ext: &str) -> Option<PathBuf> {
        let path = rfd::FileDialog::new()
            .set_title(title)
            .set_file_name(default_name)
            .add_filter(ext.to_uppercase(), &[ext])
            .save_file()?;
        // Portals may drop the extension the user did not type.
        Some(if path.extension().is_none() {
            path.with_extension(ext)
        } else {
            path
        })
    }

    fn open_path(&self, title: &str, exts: &[&str]) -> Option<PathBuf> {
        let mut dialog = rfd::FileDialog::new().set_title(title);
        if !exts.is_empty() {
            dialog = dialog.add_filter(exts.join(", ").to_uppercase(), exts);
        }
        dialog.pick_file()
    }
}

/// Always answers the same path (tests, scripted runs).
#[derive(Clone, Debug)]
pub struct FixedDialog(pub PathBuf);

impl SaveDialog for FixedDialog {
    fn save_path(&self, _title: &str, _default_name: &str, _ext: &str) -> Option<PathBuf> {
        Some(self.0.clone())
    }

    fn open_path(&self, _title: &str, _exts: &[&str]) -> Option<PathBuf> {
        Some(self.0.clone())
    }
}

/// Always cancels (the default for headless runs without a dialog).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDialog;

impl SaveDialog for NoDialog {
    fn save_path(&self, _title: &str, _default_name: &str, _ext: &str) -> Option<PathBuf> {
        None
    }

    fn open_path(&self, _title: &str, _exts: &[&str]) -> Option<PathBuf> {
        None
    }
}

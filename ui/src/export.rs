//! How the app asks for a file: the desktop portal when one answers, else the
//! in-app dialog ([`crate::file_dialog`]), decided per call — behind a trait,
//! so tests can answer directly or drive the in-app dialog.

use std::path::PathBuf;

use crate::file_dialog::{DialogKind, FileRequest};
use crate::portal::portal_available;

/// What a [`SaveDialog`] answers for one request.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// The user chose this path.
    Path(PathBuf),
    Cancelled,
    /// No native dialog can answer: the app shows its own.
    InApp,
}

/// Asks the user for a path to write or a file to read.
pub trait SaveDialog {
    fn choose(&self, req: &FileRequest) -> Answer;
}

/// The desktop's dialog through `rfd` (the XDG desktop portal on Linux) when
/// [`portal_available`] says one answers; otherwise the in-app dialog.
#[derive(Clone, Copy, Debug, Default)]
pub struct RfdDialog;

impl SaveDialog for RfdDialog {
    fn choose(&self, req: &FileRequest) -> Answer {
        if !portal_available() {
            return Answer::InApp;
        }
        let mut dialog = rfd::FileDialog::new().set_title(&req.title);
        if let Some(d) = &req.start_dir {
            dialog = dialog.set_directory(d);
        }
        if !req.exts.is_empty() {
            dialog = dialog.add_filter(req.exts.join(", ").to_uppercase(), &req.exts);
        }
        let picked = match req.kind {
            DialogKind::Save => dialog.set_file_name(&req.default_name).save_file().map(|p| {
                // Portals may drop the extension the user did not type.
                match (p.extension(), req.exts.first()) {
                    (None, Some(ext)) => p.with_extension(ext),
                    _ => p,
                }
            }),
            DialogKind::Open => dialog.pick_file(),
        };
        picked.map_or(Answer::Cancelled, Answer::Path)
    }
}

/// Always the in-app dialog (tests, and `TELLIGRAM_FILE_DIALOG=builtin`).
#[derive(Clone, Copy, Debug, Default)]
pub struct InAppDialog;

impl SaveDialog for InAppDialog {
    fn choose(&self, _req: &FileRequest) -> Answer {
        Answer::InApp
    }
}

/// Always answers the same path (tests, scripted runs).
#[derive(Clone, Debug)]
pub struct FixedDialog(pub PathBuf);

impl SaveDialog for FixedDialog {
    fn choose(&self, _req: &FileRequest) -> Answer {
        Answer::Path(self.0.clone())
    }
}

/// Always cancels (the default for headless runs without a dialog).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDialog;

impl SaveDialog for NoDialog {
    fn choose(&self, _req: &FileRequest) -> Answer {
        Answer::Cancelled
    }
}

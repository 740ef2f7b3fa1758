//! An in-app file dialog drawn with egui, for desktops where no XDG desktop
//! portal answers (Xvfb, minimal window managers): there `rfd` returns nothing.
//!
//! [`FileDialog`] keeps its state across frames; call [`FileDialog::show`] every
//! frame until it returns an outcome. The folder is read once per navigation.
//! [`portal_available`] decides whether the native dialog can be used instead.
//!
//! ```no_run
//! use telligram_ui::file_dialog::{DialogOutcome, FileDialog, FileRequest};
//! let mut dialog = FileDialog::new(FileRequest::save("Export SVG", "camel.svg", &["svg"]));
//! # let ctx = egui::Context::default();
//! // In the frame's update:
//! if let Some(DialogOutcome::Picked(path)) = dialog.show(&ctx) {
//!     println!("write {}", path.display());
//! }
//! ```

use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};

use egui::text::CCursorRange;
use egui::text_edit::TextEditState;
use egui::{Atom, Button, Context, Frame, Id, Key, Modal, ScrollArea, TextEdit, Ui};

pub use crate::portal::portal_available;

/// Whether the dialog picks a file to write or one to read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DialogKind {
    Save,
    Open,
}

/// What the dialog asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct FileRequest {
    pub kind: DialogKind,
    /// Shown at the top, e.g. "Export SVG".
    pub title: String,
    /// Save: the prefilled file name, e.g. "camel.svg"; Open: "".
    pub default_name: String,
    /// Allowed extensions without dots, e.g. `["svg"]`; empty = any.
    pub exts: Vec<String>,
    /// The folder to show first; `None` = the current dir, else home.
    pub start_dir: Option<PathBuf>,
}

impl FileRequest {
    /// A Save request; the first extension is appended to names typed without one.
    pub fn save(title: &str, default_name: &str, exts: &[&str]) -> Self {
        Self::new(DialogKind::Save, title, default_name, exts)
    }

    /// An Open request for an existing file.
    pub fn open(title: &str, exts: &[&str]) -> Self {
        Self::new(DialogKind::Open, title, "", exts)
    }

    fn new(kind: DialogKind, title: &str, default_name: &str, exts: &[&str]) -> Self {
        Self {
            kind,
            title: title.to_owned(),
            default_name: default_name.to_owned(),
            exts: exts.iter().map(|e| (*e).to_owned()).collect(),
            start_dir: None,
        }
    }

    /// The same request, starting in `dir`.
    pub fn with_start_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.start_dir = Some(dir.into());
        self
    }
}

/// How the dialog ended.
#[derive(Clone, Debug, PartialEq)]
pub enum DialogOutcome {
    Picked(PathBuf),
    Cancelled,
}

/// One entry of the folder as read.
struct Entry {
    /// For display and matching (lossy for non-UTF-8 names).
    name: String,
    /// For joining, exact.
    os_name: OsString,
    is_dir: bool,
}

/// What the user did this frame; applied after drawing.
enum Action {
    Select(usize),
    Activate(usize),
    GoTo(String),
    Navigate(PathBuf),
    Refilter,
    Confirm,
    Replace,
    Keep,
    Cancel,
}

/// A modal file dialog; see the module docs.
pub struct FileDialog {
    req: FileRequest,
    dir: PathBuf,
    /// The folder field's text: the shown folder, or what the user is typing.
    folder_text: String,
    name: String,
    /// Folders first, then files, each sorted case-insensitively.
    entries: Vec<Entry>,
    /// Indices into `entries` that pass the filters.
    shown: Vec<usize>,
    selected: Option<usize>,
    all_files: bool,
    show_hidden: bool,
    list_error: Option<String>,
    error: Option<String>,
    /// A Save target that exists, waiting for Replace or Keep.
    replace: Option<PathBuf>,
    /// Focus the name field (with its text selected) on the next frame.
    focus_name: bool,
}

const ID: &str = "telligram_file_dialog";

impl FileDialog {
    pub fn new(req: FileRequest) -> Self {
        let cwd = std::env::current_dir().ok();
        let wanted = req
            .start_dir
            .as_ref()
            .map(|d| normalize(&cwd.as_deref().unwrap_or(Path::new("/")).join(d)));
        // The nearest folder that exists, so a stale start_dir still opens near it.
        let dir = wanted
            .as_deref()
            .and_then(|d| d.ancestors().find(|a| a.is_dir()).map(Path::to_path_buf))
            .or(cwd)
            .or_else(home_dir)
            .unwrap_or_else(|| PathBuf::from("/"));
        let mut dialog = Self {
            name: req.default_name.clone(),
            req,
            dir: PathBuf::new(),
            folder_text: String::new(),
            entries: Vec::new(),
            shown: Vec::new(),
            selected: None,
            all_files: false,
            show_hidden: false,
            list_error: None,
            error: None,
            replace: None,
            focus_name: true,
        };
        dialog.navigate(dir);
        dialog
    }

    pub fn request(&self) -> &FileRequest {
        &self.req
    }

    /// The folder shown now.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Draws the dialog (an `egui::Modal`) for this frame; `Some` once the user confirmed or cancelled.
    pub fn show(&mut self, ctx: &Context) -> Option<DialogOutcome> {
        let response = Modal::new(Id::unique(ID)).show(ctx, |ui| self.contents_ui(ui));
        // Buttons and rows first: a focused button also "clicks" on Enter.
        let action = response.inner.or_else(|| self.keyboard(ctx));
        let outcome = action.and_then(|a| self.apply(a));
        if self.focus_name {
            ctx.request_repaint();
        }
        outcome
    }

    fn contents_ui(&mut self, ui: &mut Ui) -> Option<Action> {
        let content = ui.ctx().content_rect().size();
        ui.set_width((content.x - 48.0).clamp(280.0, 600.0));
        ui.heading(&self.req.title);
        let mut action = self.folder_ui(ui);
        ui.separator();
        let list_height = (content.y - 260.0).clamp(120.0, 320.0);
        action = action.or(self.list_ui(ui, list_height));
        action = action.or(self.filters_ui(ui));
        self.name_ui(ui);
        if let Some(error) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
        ui.separator();
        action.or(self.buttons_ui(ui))
    }

    fn folder_ui(&mut self, ui: &mut Ui) -> Option<Action> {
        let mut action = None;
        ui.horizontal(|ui| {
            let parent = self.dir.parent().map(Path::to_path_buf);
            if ui.add_enabled(parent.is_some(), Button::new("Up")).clicked() {
                action = parent.map(Action::Navigate);
            }
            let home = home_dir();
            if ui.add_enabled(home.is_some(), Button::new("Home")).clicked() {
                action = home.map(Action::Navigate);
            }
            let label = ui.label("Folder");
            let field = TextEdit::singleline(&mut self.folder_text)
                .id(Id::unique(ID).with("folder"))
                .desired_width(f32::INFINITY);
            let response = ui.add(field).labelled_by(label.id);
            if response.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)) {
                action = Some(Action::GoTo(self.folder_text.clone()));
            }
        });
        action
    }

    fn list_ui(&self, ui: &mut Ui, height: f32) -> Option<Action> {
        let mut action = None;
        if let Some(error) = &self.list_error {
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
        let row_height = ui.spacing().interact_size.y;
        let by_key = ui.input(|i| i.key_pressed(Key::Enter));
        let scroll = ScrollArea::vertical()
            .id_salt("entries")
            .auto_shrink(false)
            .min_scrolled_height(height)
            .max_height(height);
        Frame::group(ui.style()).show(ui, |ui| {
            scroll.show_rows(ui, row_height, self.shown.len(), |ui, rows| {
                for &i in &self.shown[rows] {
                    let Some(entry) = self.entries.get(i) else {
                        continue;
                    };
                    let text = if entry.is_dir {
                        format!("{}/", entry.name)
                    } else {
                        entry.name.clone()
                    };
                    // The grow atom left-aligns the name in a full-width row.
                    let row = Button::selectable(self.selected == Some(i), (text, Atom::grow()))
                        .min_size(egui::vec2(ui.available_width(), row_height));
                    let response = ui.add(row);
                    if response.double_clicked() || (response.clicked() && by_key) {
                        action = Some(Action::Activate(i));
                    } else if response.clicked() {
                        action = Some(Action::Select(i));
                    }
                }
            });
        });
        action
    }

    fn filters_ui(&mut self, ui: &mut Ui) -> Option<Action> {
        let mut changed = false;
        ui.horizontal(|ui| {
            if !self.req.exts.is_empty() {
                let patterns: Vec<String> = self.req.exts.iter().map(|e| format!("*.{e}")).collect();
                ui.weak(patterns.join(", "));
                changed |= ui.checkbox(&mut self.all_files, "All files").changed();
            }
            changed |= ui.checkbox(&mut self.show_hidden, "Show hidden").changed();
        });
        changed.then_some(Action::Refilter)
    }

    fn name_ui(&mut self, ui: &mut Ui) {
        let id = Id::unique(ID).with("name");
        if self.focus_name {
            // The selection survives only while the field has focus, so focus first.
            ui.memory_mut(|m| m.request_focus(id));
            let mut state = TextEditState::load(ui.ctx(), id).unwrap_or_default();
            state
                .cursor
                .set_char_range(Some(CCursorRange::select_all_str(&self.name)));
            state.store(ui.ctx(), id);
        }
        ui.horizontal(|ui| {
            let label = ui.label("File name");
            // No return key: Enter keeps the focus here and confirms (see `keyboard`).
            let field = TextEdit::singleline(&mut self.name)
                .id(id)
                .return_key(None)
                .desired_width(f32::INFINITY);
            let response = ui.add(field).labelled_by(label.id);
            // A modal's first frame is an invisible sizing pass that refuses focus: ask again.
            if !ui.is_sizing_pass() {
                self.focus_name = false;
            }
            if response.changed() {
                self.selected = None;
                self.replace = None;
                self.error = None;
            }
        });
    }

    fn buttons_ui(&self, ui: &mut Ui) -> Option<Action> {
        let mut action = None;
        ui.horizontal(|ui| {
            if let Some(path) = &self.replace {
                let name = path.file_name().unwrap_or(path.as_os_str()).to_string_lossy();
                ui.label(format!("{name} already exists. Replace it?"));
                if ui.button("Replace").clicked() {
                    action = Some(Action::Replace);
                }
                if ui.button("Keep").clicked() {
                    action = Some(Action::Keep);
                }
                return;
            }
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                let confirm = match self.req.kind {
                    DialogKind::Save => "Save",
                    DialogKind::Open => "Open",
                };
                if ui.button(confirm).clicked() {
                    action = Some(Action::Confirm);
                }
                if ui.button("Cancel").clicked() {
                    action = Some(Action::Cancel);
                }
            });
        });
        action
    }

    /// Enter and Escape, wherever the focus is.
    fn keyboard(&self, ctx: &Context) -> Option<Action> {
        let (enter, escape) = ctx.input(|i| (i.key_pressed(Key::Enter), i.key_pressed(Key::Escape)));
        match (self.replace.is_some(), enter, escape) {
            (true, true, _) => Some(Action::Replace),
            (true, false, true) => Some(Action::Keep),
            (false, true, _) => Some(match self.selected {
                Some(i) if self.entries.get(i).is_some_and(|e| e.is_dir) => Action::Activate(i),
                _ => Action::Confirm,
            }),
            (false, false, true) => Some(Action::Cancel),
            _ => None,
        }
    }

    fn apply(&mut self, action: Action) -> Option<DialogOutcome> {
        match action {
            Action::Select(i) => {
                self.selected = Some(i);
                self.replace = None;
                if let Some(entry) = self.entries.get(i).filter(|e| !e.is_dir) {
                    self.name = entry.name.clone();
                    self.focus_name = true;
                }
            }
            Action::Activate(i) => {
                let entry = self.entries.get(i)?;
                let path = self.dir.join(&entry.os_name);
                if entry.is_dir {
                    self.navigate(path);
                } else {
                    self.name = entry.name.clone();
                    return self.confirm(path);
                }
            }
            Action::GoTo(text) => match resolve(&self.dir, &text) {
                Some(path) if path.is_dir() => self.navigate(path),
                _ => self.error = Some(format!("No such folder: {}", text.trim())),
            },
            Action::Navigate(path) => self.navigate(path),
            Action::Refilter => self.refilter(),
            Action::Confirm => match resolve(&self.dir, &self.name) {
                Some(path) => return self.confirm(path),
                None => {
                    self.error = Some("Type a file name.".to_owned());
                    self.focus_name = true;
                }
            },
            Action::Replace => return self.replace.take().map(DialogOutcome::Picked),
            Action::Keep => {
                self.replace = None;
                self.focus_name = true;
            }
            Action::Cancel => return Some(DialogOutcome::Cancelled),
        }
        None
    }

    /// Checks a resolved path for the request's kind; a folder is entered instead.
    fn confirm(&mut self, path: PathBuf) -> Option<DialogOutcome> {
        if path.is_dir() {
            self.navigate(path);
            self.name = self.req.default_name.clone();
            return None;
        }
        let outcome = match self.req.kind {
            DialogKind::Open if path.is_file() => Some(DialogOutcome::Picked(path)),
            DialogKind::Open if path.exists() => self.fail(format!("{} is not a file.", path.display())),
            DialogKind::Open => self.fail(format!("{} does not exist.", path.display())),
            DialogKind::Save => self.check_save(with_default_ext(path, &self.req.exts)),
        };
        if outcome.is_none() && self.replace.is_none() {
            self.focus_name = true;
        }
        outcome
    }

    fn check_save(&mut self, path: PathBuf) -> Option<DialogOutcome> {
        let parent = path.parent().unwrap_or(Path::new("/"));
        if path.is_dir() {
            self.navigate(path);
            None
        } else if path.file_name().is_none() {
            self.fail("Type a file name.".to_owned())
        } else if !parent.is_dir() {
            self.fail(format!("The folder {} does not exist.", parent.display()))
        } else if path.exists() {
            self.replace = Some(path);
            None
        } else {
            Some(DialogOutcome::Picked(path))
        }
    }

    fn fail(&mut self, message: String) -> Option<DialogOutcome> {
        self.error = Some(message);
        None
    }

    fn navigate(&mut self, dir: PathBuf) {
        self.dir = normalize(&dir);
        self.folder_text = self.dir.display().to_string();
        self.selected = None;
        self.replace = None;
        self.error = None;
        self.focus_name = true;
        match read_folder(&self.dir) {
            Ok(entries) => {
                self.entries = entries;
                self.list_error = None;
            }
            Err(err) => {
                self.entries.clear();
                self.list_error = Some(format!("Cannot read {}: {err}", self.dir.display()));
            }
        }
        self.refilter();
    }

    fn refilter(&mut self) {
        let exts: Vec<String> = self
            .req
            .exts
            .iter()
            .map(|e| format!(".{}", e.to_lowercase()))
            .collect();
        let any_file = self.all_files || exts.is_empty();
        let passes = |e: &Entry| {
            let lower = e.name.to_lowercase();
            (self.show_hidden || !e.name.starts_with('.'))
                && (e.is_dir || any_file || exts.iter().any(|x| lower.ends_with(x.as_str())))
        };
        let shown = self.entries.iter().enumerate().filter(|(_, e)| passes(e));
        self.shown = shown.map(|(i, _)| i).collect();
        if self.selected.is_some_and(|i| !self.shown.contains(&i)) {
            self.selected = None;
        }
    }
}

/// The folder's entries, folders first, each group sorted case-insensitively.
fn read_folder(dir: &Path) -> std::io::Result<Vec<Entry>> {
    let mut entries: Vec<Entry> = std::fs::read_dir(dir)?
        .filter_map(Result::ok)
        .map(|e| {
            // `file_type` is free from the listing; only symlinks need a stat.
            let is_dir = e
                .file_type()
                .is_ok_and(|t| t.is_dir() || (t.is_symlink() && e.path().is_dir()));
            let os_name = e.file_name();
            Entry {
                name: os_name.to_string_lossy().into_owned(),
                os_name,
                is_dir,
            }
        })
        .collect();
    entries.sort_by_cached_key(|e| (!e.is_dir, e.name.to_lowercase(), e.name.clone()));
    Ok(entries)
}

/// What the user typed, as a path: absolute as is, `~/...` from home, else relative to `dir`.
/// `None` when nothing was typed.
pub fn resolve(dir: &Path, typed: &str) -> Option<PathBuf> {
    let typed = typed.trim();
    if typed.is_empty() {
        return None;
    }
    let home = || home_dir().filter(|_| typed == "~" || typed.starts_with("~/"));
    let path = match home() {
        Some(home) => home.join(typed.trim_start_matches('~').trim_start_matches('/')),
        None => PathBuf::from(typed),
    };
    Some(normalize(&dir.join(path)))
}

/// Removes `.` and resolves `..` lexically, so the folder field shows a clean path.
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Appends `.{exts[0]}` to a path typed without an extension.
fn with_default_ext(path: PathBuf, exts: &[String]) -> PathBuf {
    match exts.first() {
        Some(ext) if path.extension().is_none() && path.file_name().is_some() => {
            let mut name = path.into_os_string();
            name.push(".");
            name.push(ext);
            name.into()
        }
        _ => path,
    }
}

fn home_dir() -> Option<PathBuf> {
    let var = if cfg!(windows) { "USERPROFILE" } else { "HOME" };
    std::env::var_os(var).filter(|h| !h.is_empty()).map(PathBuf::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_names_paths_and_home() {
        let dir = Path::new("/work/a");
        assert_eq!(resolve(dir, "  "), None);
        assert_eq!(resolve(dir, "x.svg"), Some(PathBuf::from("/work/a/x.svg")));
        assert_eq!(resolve(dir, "../b/./x.svg"), Some(PathBuf::from("/work/b/x.svg")));
        assert_eq!(resolve(dir, "/tmp/y.svg"), Some(PathBuf::from("/tmp/y.svg")));
        assert_eq!(resolve(dir, "/../.."), Some(PathBuf::from("/")));
        if let Some(home) = home_dir() {
            assert_eq!(resolve(dir, "~/z.svg"), Some(normalize(&home.join("z.svg"))));
            assert_eq!(resolve(dir, "~"), Some(normalize(&home)));
        }
        assert_eq!(resolve(dir, "~x"), Some(PathBuf::from("/work/a/~x")));
    }

    #[test]
    fn an_unreadable_folder_leaves_an_empty_list_and_a_message() {
        let mut dialog = FileDialog::new(FileRequest::open("Open", &[]));
        dialog.navigate(PathBuf::from("/no/such/telligram/folder"));
        assert!(dialog.entries.is_empty() && dialog.shown.is_empty());
        let message = dialog.list_error.as_deref().unwrap_or_default();
        assert!(
            message.starts_with("Cannot read /no/such/telligram/folder"),
            "{message}"
        );
        assert_eq!(dialog.apply(Action::Confirm), None, "still answers");
        assert_eq!(dialog.error.as_deref(), Some("Type a file name."));
    }

    #[test]
    fn appends_the_first_extension_only_when_missing() {
        let exts = vec!["svg".to_owned(), "png".to_owned()];
        assert_eq!(with_default_ext("/a/b".into(), &exts), PathBuf::from("/a/b.svg"));
        assert_eq!(
            with_default_ext("/a/b.png".into(), &exts),
            PathBuf::from("/a/b.png")
        );
        assert_eq!(with_default_ext("/a/b".into(), &[]), PathBuf::from("/a/b"));
        assert_eq!(with_default_ext("/".into(), &exts), PathBuf::from("/"));
    }
}

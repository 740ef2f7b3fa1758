//! The built-in file dialog driven as a user would: keys, typing, clicks, in
//! real temporary folders.

use std::fs;
use std::path::{Path, PathBuf};

use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use telligram_ui::file_dialog::{portal_available, DialogOutcome, FileDialog, FileRequest};

struct State {
    dialog: FileDialog,
    outcome: Option<DialogOutcome>,
}

fn harness(req: FileRequest) -> Harness<'static, State> {
    let state = State {
        dialog: FileDialog::new(req),
        outcome: None,
    };
    // Frames 1/60 s apart (kittest's default is 0.25 s), so two clicks make a double-click.
    let mut h = Harness::builder()
        .with_size([800.0, 600.0])
        .with_step_dt(1.0 / 60.0)
        .build_ui_state(
            |ui, s: &mut State| {
                if s.outcome.is_none() {
                    s.outcome = s.dialog.show(ui.ctx());
                }
            },
            state,
        );
    h.run();
    h
}

fn save(dir: &Path, name: &str) -> Harness<'static, State> {
    harness(FileRequest::save("Export SVG", name, &["svg"]).with_start_dir(dir))
}

fn open(dir: &Path) -> Harness<'static, State> {
    harness(FileRequest::open("Open project", &["json"]).with_start_dir(dir))
}

fn press(h: &mut Harness<'_, State>, key: Key) {
    h.key_press(key);
    h.run();
}

fn type_name(h: &mut Harness<'_, State>, text: &str) {
    h.get_by_label("File name").type_text(text);
    h.run();
}

fn click(h: &mut Harness<'_, State>, label: &str) {
    h.get_by_label(label).click();
    h.run();
}

fn double_click(h: &mut Harness<'_, State>, label: &str) {
    // Half a second apart from earlier clicks, else this counts as a triple-click.
    h.run_steps(30);
    h.get_by_label(label).click();
    h.step();
    h.get_by_label(label).click();
    h.run();
}

fn name_field(h: &Harness<'_, State>) -> String {
    h.get_by_label("File name").value().unwrap_or_default()
}

fn picked(h: &Harness<'_, State>) -> Option<PathBuf> {
    match &h.state().outcome {
        Some(DialogOutcome::Picked(p)) => Some(p.clone()),
        _ => None,
    }
}

fn shown(h: &Harness<'_, State>, label: &str) -> bool {
    h.query_by_label(label).is_some()
}

#[test]
fn enter_confirms_the_prefilled_name() {
    let tmp = tempfile::tempdir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    assert_eq!(h.state().dialog.dir(), tmp.path());
    assert!(
        h.get_by_label("File name").is_focused(),
        "the name field has focus on open"
    );
    assert_eq!(name_field(&h), "camel.svg");
    press(&mut h, Key::Enter);
    assert_eq!(picked(&h), Some(tmp.path().join("camel.svg")));
}

#[test]
fn typing_replaces_the_selected_default_name() {
    let tmp = tempfile::tempdir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    // The whole default is selected on open, so typing replaces it.
    type_name(&mut h, "horse");
    assert_eq!(name_field(&h), "horse");
    press(&mut h, Key::Enter);
    assert_eq!(
        picked(&h),
        Some(tmp.path().join("horse.svg")),
        "the first extension is appended"
    );
}

#[test]
fn an_absolute_path_is_used_as_is() {
    let tmp = tempfile::tempdir().unwrap();
    let other = tempfile::tempdir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    type_name(&mut h, "x");
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    let target = other.path().join("other.svg");
    type_name(&mut h, &target.display().to_string());
    assert_eq!(name_field(&h), target.display().to_string());
    press(&mut h, Key::Enter);
    assert_eq!(picked(&h), Some(target));
}

#[test]
fn a_relative_path_goes_below_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    fs::create_dir(tmp.path().join("sub")).unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    type_name(&mut h, "sub/./deep");
    press(&mut h, Key::Enter);
    assert_eq!(picked(&h), Some(tmp.path().join("sub/deep.svg")));
}

#[test]
fn escape_and_the_cancel_button_cancel() {
    let tmp = tempfile::tempdir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    press(&mut h, Key::Escape);
    assert_eq!(h.state().outcome, Some(DialogOutcome::Cancelled));

    let mut h = save(tmp.path(), "camel.svg");
    click(&mut h, "Cancel");
    assert_eq!(h.state().outcome, Some(DialogOutcome::Cancelled));
}

#[test]
fn the_save_button_confirms() {
    let tmp = tempfile::tempdir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    click(&mut h, "Save");
    assert_eq!(picked(&h), Some(tmp.path().join("camel.svg")));
}

#[test]
fn an_existing_target_asks_before_replacing() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("camel.svg"), "<svg/>").unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    press(&mut h, Key::Enter);
    assert_eq!(h.state().outcome, None);
    assert!(shown(&h, "camel.svg already exists. Replace it?"));

    // Escape keeps the file and returns to editing; the dialog stays open.
    press(&mut h, Key::Escape);
    assert_eq!(h.state().outcome, None);
    assert!(!shown(&h, "Replace"));
    assert!(h.get_by_label("File name").is_focused(), "editing again");

    press(&mut h, Key::Enter);
    assert!(shown(&h, "Replace"));
    click(&mut h, "Replace");
    assert_eq!(picked(&h), Some(tmp.path().join("camel.svg")));
}

#[test]
fn enter_on_the_question_replaces_and_keep_returns() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("camel.svg"), "<svg/>").unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    press(&mut h, Key::Enter);
    click(&mut h, "Keep");
    assert_eq!(h.state().outcome, None);
    assert!(!shown(&h, "Keep"));
    press(&mut h, Key::Enter);
    press(&mut h, Key::Enter);
    assert_eq!(picked(&h), Some(tmp.path().join("camel.svg")));
}

#[test]
fn save_reports_empty_names_and_missing_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let mut h = save(tmp.path(), "");
    press(&mut h, Key::Enter);
    assert!(shown(&h, "Type a file name."));
    type_name(&mut h, "nowhere/camel.svg");
    press(&mut h, Key::Enter);
    assert_eq!(h.state().outcome, None);
    let message = format!(
        "The folder {} does not exist.",
        tmp.path().join("nowhere").display()
    );
    assert!(shown(&h, &message), "expected {message:?}");
}

fn filter_dir() -> std::io::Result<tempfile::TempDir> {
    let tmp = tempfile::tempdir()?;
    for name in ["a.svg", "B.SVG", "b.png", "c.txt", ".hidden.svg"] {
        fs::write(tmp.path().join(name), "")?;
    }
    fs::create_dir(tmp.path().join("sub"))?;
    Ok(tmp)
}

#[test]
fn the_list_shows_folders_and_matching_files() {
    let tmp = filter_dir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    assert!(shown(&h, "sub/"));
    assert!(shown(&h, "a.svg"));
    assert!(shown(&h, "B.SVG"), "extensions match case-insensitively");
    assert!(!shown(&h, "b.png"));
    assert!(!shown(&h, "c.txt"));
    assert!(!shown(&h, ".hidden.svg"));

    click(&mut h, "All files");
    assert!(shown(&h, "b.png"));
    assert!(shown(&h, "c.txt"));
    click(&mut h, "Show hidden");
    assert!(shown(&h, ".hidden.svg"));

    // Folders first, then files, case-insensitively.
    let tops: Vec<f32> = ["sub/", ".hidden.svg", "a.svg", "b.png", "B.SVG", "c.txt"]
        .iter()
        .map(|label| h.get_by_label(label).rect().top())
        .collect();
    assert!(
        tops.windows(2).all(|w| w[0] < w[1]),
        "rows out of order: {tops:?}"
    );
}

#[test]
fn clicking_a_file_names_it_and_double_clicking_confirms() {
    let tmp = filter_dir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    click(&mut h, "a.svg");
    assert_eq!(name_field(&h), "a.svg");
    assert_eq!(h.state().outcome, None);

    let mut h = open(tmp.path());
    click(&mut h, "All files");
    double_click(&mut h, "c.txt");
    assert_eq!(picked(&h), Some(tmp.path().join("c.txt")));
}

#[test]
fn folders_are_entered_and_left() {
    let tmp = filter_dir().unwrap();
    fs::write(tmp.path().join("sub/inner.svg"), "").unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    double_click(&mut h, "sub/");
    assert_eq!(h.state().dialog.dir(), tmp.path().join("sub"));
    assert!(shown(&h, "inner.svg"));
    assert_eq!(name_field(&h), "camel.svg", "the typed name survives navigation");

    click(&mut h, "Up");
    assert_eq!(h.state().dialog.dir(), tmp.path());

    // Click to select, Enter to enter.
    click(&mut h, "sub/");
    assert_eq!(h.state().dialog.dir(), tmp.path());
    press(&mut h, Key::Enter);
    assert_eq!(h.state().dialog.dir(), tmp.path().join("sub"));
    assert_eq!(h.state().outcome, None);

    // A folder typed as the file name is entered, not saved over.
    click(&mut h, "Up");
    type_name(&mut h, "sub");
    press(&mut h, Key::Enter);
    assert_eq!(h.state().dialog.dir(), tmp.path().join("sub"));
    assert_eq!(h.state().outcome, None);
    assert_eq!(name_field(&h), "camel.svg");
}

#[test]
fn the_folder_field_navigates_and_reports_missing_folders() {
    let tmp = filter_dir().unwrap();
    let mut h = save(tmp.path(), "camel.svg");
    let missing = tmp.path().join("missing");
    h.get_by_label("Folder").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_label("Folder").type_text(&missing.display().to_string());
    h.run();
    press(&mut h, Key::Enter);
    assert_eq!(h.state().dialog.dir(), tmp.path());
    assert!(shown(&h, &format!("No such folder: {}", missing.display())));
    assert_eq!(
        h.state().outcome,
        None,
        "Enter in the folder field never confirms"
    );

    h.get_by_label("Folder").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_label("Folder")
        .type_text(&tmp.path().join("sub").display().to_string());
    h.run();
    press(&mut h, Key::Enter);
    assert_eq!(h.state().dialog.dir(), tmp.path().join("sub"));
    assert_eq!(h.state().outcome, None);
}

#[test]
fn an_unreadable_folder_shows_an_error_and_the_dialog_still_works() {
    let tmp = tempfile::tempdir().unwrap();
    let gone = tmp.path().join("gone");
    fs::create_dir(&gone).unwrap();
    let mut h = save(&gone, "camel.svg");
    // The folder vanishes after the dialog opened; Home or Up must still work.
    fs::remove_dir(&gone).unwrap();
    click(&mut h, "Up");
    assert_eq!(h.state().dialog.dir(), tmp.path());
    assert!(!shown(&h, "gone/"));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let locked = tmp.path().join("locked");
        fs::create_dir(&locked).unwrap();
        fs::set_permissions(&locked, fs::Permissions::from_mode(0o000)).unwrap();
        // Root reads anything; the check only means something for other users.
        if fs::read_dir(&locked).is_err() {
            double_click(&mut h, "locked/");
            assert!(h.query_by_label_contains("Cannot read").is_some());
            press(&mut h, Key::Escape);
            assert_eq!(h.state().outcome, Some(DialogOutcome::Cancelled));
        }
        fs::set_permissions(&locked, fs::Permissions::from_mode(0o755)).unwrap();
    }
}

#[test]
fn open_needs_an_existing_file() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("project.json"), "{}").unwrap();
    fs::create_dir(tmp.path().join("old")).unwrap();
    let mut h = open(tmp.path());
    assert_eq!(name_field(&h), "");
    assert!(shown(&h, "Open"));

    press(&mut h, Key::Enter);
    assert!(shown(&h, "Type a file name."));

    type_name(&mut h, "nope.json");
    press(&mut h, Key::Enter);
    assert_eq!(h.state().outcome, None);
    let message = format!("{} does not exist.", tmp.path().join("nope.json").display());
    assert!(shown(&h, &message), "expected {message:?}");

    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    type_name(&mut h, "old");
    press(&mut h, Key::Enter);
    assert_eq!(
        h.state().dialog.dir(),
        tmp.path().join("old"),
        "a folder name is entered"
    );

    click(&mut h, "Up");
    click(&mut h, "project.json");
    click(&mut h, "Open");
    assert_eq!(picked(&h), Some(tmp.path().join("project.json")));
}

#[test]
fn a_missing_start_dir_opens_its_nearest_existing_parent() {
    let tmp = tempfile::tempdir().unwrap();
    let h = save(&tmp.path().join("a/b/c"), "camel.svg");
    assert_eq!(h.state().dialog.dir(), tmp.path());
    assert_eq!(h.state().dialog.request().default_name, "camel.svg");
}

/// Every test that touches the environment, in one function: it is process-global.
#[test]
fn portal_detection_follows_the_override_and_the_bus() {
    let saved: Vec<_> = [
        "TELLIGRAM_FILE_DIALOG",
        "DBUS_SESSION_BUS_ADDRESS",
        "XDG_RUNTIME_DIR",
    ]
    .into_iter()
    .map(|k| (k, std::env::var_os(k)))
    .collect();

    std::env::set_var("TELLIGRAM_FILE_DIALOG", "builtin");
    assert!(!portal_available());
    std::env::set_var("TELLIGRAM_FILE_DIALOG", "portal");
    assert!(portal_available());

    std::env::remove_var("TELLIGRAM_FILE_DIALOG");
    let empty = tempfile::tempdir().unwrap();
    std::env::remove_var("DBUS_SESSION_BUS_ADDRESS");
    std::env::set_var("XDG_RUNTIME_DIR", empty.path());
    assert_eq!(
        portal_available(),
        cfg!(not(target_os = "linux")),
        "no session bus"
    );

    // A bus address that leads nowhere is an error, hence no portal, and quickly.
    std::env::set_var(
        "DBUS_SESSION_BUS_ADDRESS",
        format!("unix:path={}", empty.path().join("bus").display()),
    );
    assert_eq!(portal_available(), cfg!(not(target_os = "linux")), "a dead bus");

    #[cfg(target_os = "linux")]
    real_session_bus::check().unwrap();

    for (k, v) in saved {
        match v {
            Some(v) => std::env::set_var(k, v),
            None => std::env::remove_var(k),
        }
    }
}

/// `portal_available` against a private `dbus-daemon` (skipped where there is none):
/// no portal, a fake portal with a FileChooser, and one without.
#[cfg(target_os = "linux")]
mod real_session_bus {
    use std::io::{BufRead as _, BufReader};
    use std::process::{Child, Command, Stdio};

    use telligram_ui::file_dialog::portal_available;
    use zbus::blocking::connection::Builder;

    const PORTAL: &str = "org.freedesktop.portal.Desktop";

    struct FileChooser;

    #[zbus::interface(name = "org.freedesktop.portal.FileChooser")]
    impl FileChooser {
        #[zbus(property, name = "version")]
        fn version(&self) -> u32 {
            4
        }
    }

    /// Stops the daemon even when an assertion fails.
    struct Daemon(Child);

    impl Drop for Daemon {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }

    pub fn check() -> Result<(), Box<dyn std::error::Error>> {
        let spawned = Command::new("dbus-daemon")
            .args(["--session", "--nofork", "--print-address"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn();
        let Ok(child) = spawned else {
            eprintln!("no dbus-daemon: the real-bus part is skipped");
            return Ok(());
        };
        let mut daemon = Daemon(child);
        let stdout = daemon.0.stdout.take().ok_or("no stdout")?;
        let mut address = String::new();
        BufReader::new(stdout).read_line(&mut address)?;
        std::env::set_var("DBUS_SESSION_BUS_ADDRESS", address.trim());
        assert!(!portal_available(), "a bus without a portal");

        let portal = Builder::session()?
            .name(PORTAL)?
            .serve_at("/org/freedesktop/portal/desktop", FileChooser)?
            .build()?;
        assert!(portal_available(), "a portal with a FileChooser");
        drop(portal);

        let portal = Builder::session()?.name(PORTAL)?.build()?;
        assert!(!portal_available(), "a portal without a FileChooser");
        drop(portal);
        Ok(())
    }
}

//! The real binary in a real X window, as on a minimal Linux desktop with no
//! desktop portal: Xvfb, lavapipe Vulkan, keys typed with xdotool. Opens a
//! saved project, realises it (Ctrl+R), exports an SVG (Ctrl+E) and saves the
//! project under a new name (Ctrl+Shift+S), both through the in-app file
//! dialog: select the file-name field's text, type an absolute path, Enter.
//!
//! The app logs each message it shows the user to stderr; the test waits on
//! those lines. Skipped, with a message saying why, only where Xvfb or
//! xdotool is missing (`scripts/setup.sh` installs both).

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use telligram::{Pipeline, Project};

/// How long one step may take (lavapipe starts in a few seconds).
const STEP: Duration = Duration::from_secs(60);

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// A child killed when dropped.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts Xvfb on a display it picks itself; its number.
fn start_xvfb() -> Option<(Killed, String)> {
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1400x900x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut line = String::new();
    let out = child.stdout.take()?;
    BufReader::new(out).read_line(&mut line).ok()?;
    let n = line.trim().to_owned();
    if n.is_empty() {
        return None;
    }
    Some((Killed(child), format!(":{n}")))
}

fn xdotool(display: &str, args: &[&str]) -> String {
    let out = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .unwrap_or_else(|e| panic!("xdotool {args:?}: {e}"));
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

/// Waits up to `limit` for a stderr line of the app containing `what`.
fn wait_line_for(lines: &Receiver<String>, what: &str, seen: &mut Vec<String>, limit: Duration) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        match lines.recv_timeout(Duration::from_millis(100)) {
            Ok(l) => {
                let hit = l.contains(what);
                seen.push(l);
                if hit {
                    return true;
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    false
}

/// Waits for a stderr line of the app containing `what`.
fn wait_line(lines: &Receiver<String>, what: &str, seen: &mut Vec<String>) {
    if !wait_line_for(lines, what, seen, STEP) {
        panic!("the app never said {what:?}; it said:\n{}", seen.join("\n"));
    }
}

/// A project whose Stage 1 has run: Realize has something to work on.
fn saved_project(path: &Path) {
    let mut params = common::fast_params(30);
    params.stage2.output_size = 256;
    let mut run = Pipeline::new("CAMEL", "camel", 0, params.clone()).unwrap_or_else(|e| panic!("{e}"));
    while !run.stage1.is_done() {
        run.stage1.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let mut p = Project::new(telligram::Run::new("CAMEL", "camel", 0, params));
    p.state = Some(run.stage1.state().clone());
    p.save(path).unwrap_or_else(|e| panic!("{e}"));
}

/// Focuses the window and presses `keys` until the app says `what` (keys
/// sent while the window is still mapping are lost on an X server without
/// a window manager).
fn press_until(
    display: &str,
    window: &str,
    keys: &str,
    lines: &Receiver<String>,
    what: &str,
    seen: &mut Vec<String>,
) {
    let start = Instant::now();
    loop {
        xdotool(display, &["windowfocus", "--sync", window]);
        xdotool(display, &["key", keys]);
        if wait_line_for(lines, what, seen, Duration::from_secs(3)) {
            return;
        }
        assert!(
            start.elapsed() < STEP,
            "{keys} never made the app say {what:?}; it said:\n{}",
            seen.join("\n")
        );
    }
}

/// Types an absolute path into the in-app dialog's file-name field.
fn answer_dialog(display: &str, path: &Path) {
    xdotool(display, &["key", "--delay", "60", "ctrl+a"]);
    xdotool(display, &["type", "--delay", "30", &path.display().to_string()]);
    xdotool(display, &["key", "Return"]);
}

#[test]
fn real_window_exports_and_saves_through_the_in_app_dialog() {
    for tool in ["Xvfb", "xdotool"] {
        if !have(tool) {
            eprintln!("SKIPPED real_window: `{tool}` is not installed (scripts/setup.sh installs it)");
            return;
        }
    }
    let Some((_xvfb, display)) = start_xvfb() else {
        eprintln!("SKIPPED real_window: Xvfb could not start an X server here");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let runtime = dir.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::create_dir_all(&runtime).unwrap();
    let project = out.join("project.json");
    saved_project(&project);

    // No session bus and an empty runtime dir: no portal can answer.
    let mut app = Command::new(env!("CARGO_BIN_EXE_telligram-ui"))
        .arg(&project)
        .env("DISPLAY", &display)
        .env("WGPU_BACKEND", "vulkan")
        .env("TELLIGRAM_DATA_DIR", dir.path().join("data"))
        .env("XDG_RUNTIME_DIR", &runtime)
        .env_remove("DBUS_SESSION_BUS_ADDRESS")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("TELLIGRAM_FILE_DIALOG")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the app starts");
    let stderr = app.stderr.take().expect("piped stderr");
    let app = Killed(app);
    let (tx, lines) = mpsc::channel();
    let reader = std::thread::Builder::new()
        .name("app-stderr".into())
        .spawn(move || {
            for l in BufReader::new(stderr).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        })
        .unwrap();
    let mut seen = Vec::new();
    wait_line(&lines, "Opened", &mut seen);

    // The window, focused (there is no window manager to do it).
    let start = Instant::now();
    let window = loop {
        let w = xdotool(&display, &["search", "--onlyvisible", "--name", "^Telligram$"]);
        if let Some(id) = w.lines().next().filter(|l| !l.is_empty()) {
            break id.to_owned();
        }
        assert!(start.elapsed() < STEP, "no Telligram window appeared");
        std::thread::sleep(Duration::from_millis(200));
    };
    xdotool(&display, &["mousemove", "--window", &window, "700", "450"]);

    // The first keys can arrive before the window takes input.
    press_until(&display, &window, "ctrl+r", &lines, "Realizing", &mut seen);
    wait_line(&lines, "Realized", &mut seen);

    let svg = out.join("typed-by-hand.svg");
    press_until(
        &display,
        &window,
        "ctrl+e",
        &lines,
        "file dialog: Export SVG",
        &mut seen,
    );
    answer_dialog(&display, &svg);
    wait_line(&lines, "Exported", &mut seen);
    let text = std::fs::read_to_string(&svg).expect("the SVG exists");
    telligram::parse_svg(&text).expect("the SVG parses");

    let saved = out.join("saved-as.json");
    press_until(
        &display,
        &window,
        "ctrl+shift+s",
        &lines,
        "file dialog: Save project",
        &mut seen,
    );
    answer_dialog(&display, &saved);
    wait_line(&lines, "Saved", &mut seen);
    let p = Project::load(&saved).expect("the saved project opens");
    assert_eq!(p.run.text, "CAMEL");
    assert!(p.state.is_some(), "the saved project lost its Stage 1 state");

    drop(app);
    let _ = reader.join();
}

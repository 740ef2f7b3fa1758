//! `telligram-ui --screenshot PATH [--after N]`: runs the real app, starts
//! Stage 1, and after N iterations pauses and saves the rendered window as a
//! PNG, then closes (documentation screenshots, smoke tests under Xvfb).

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use egui::{Ui, ViewportCommand};

use crate::toolbar::ToolbarAction;
use crate::TelligramApp;

/// The app, plus the capture's progress.
pub struct Capture {
    app: TelligramApp,
    path: PathBuf,
    after: usize,
    step: Step,
    /// Set by the screenshot callback.
    result: Arc<Mutex<Option<Result<(), String>>>>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Step {
    Start,
    Running,
    /// Paused; a few frames for the last snapshot to show.
    Settling(u32),
    Requested,
}

impl Capture {
    pub fn new(app: TelligramApp, path: PathBuf, after: usize) -> Self {
        Capture {
            app,
            path,
            after,
            step: Step::Start,
            result: Arc::default(),
        }
    }

    fn advance(&mut self, ctx: &egui::Context) {
        let it = self.app.latest_snapshot().map_or(0, |s| s.iteration);
        self.step = match self.step {
            Step::Start => {
                self.app.toolbar_action(ctx, ToolbarAction::Start);
                Step::Running
            }
            Step::Running if it >= self.after => {
                self.app.toolbar_action(ctx, ToolbarAction::Pause);
                Step::Settling(0)
            }
            Step::Settling(n) if n >= 10 => {
                let (path, result) = (self.path.clone(), self.result.clone());
                let waker = ctx.clone();
                ctx.request_screenshot(move |img| {
                    let r = save_png(&path, &img);
                    if let Ok(mut slot) = result.lock() {
                        *slot = Some(r);
                    }
                    waker.request_repaint();
                });
                Step::Requested
            }
            Step::Settling(n) => Step::Settling(n + 1),
            s => s,
        };
        let done = self.result.lock().ok().and_then(|mut r| r.take());
        if let Some(r) = done {
            match r {
                Ok(()) => println!("saved {}", self.path.display()),
                Err(e) => eprintln!("screenshot failed: {e}"),
            }
            ctx.send_viewport_cmd(ViewportCommand::Close);
        }
        if self
            .app
            .banner_text()
            .is_some_and(|b| b.starts_with("Stage 1 could not start"))
        {
            eprintln!("{}", self.app.banner_text().unwrap_or_default());
            ctx.send_viewport_cmd(ViewportCommand::Close);
        }
        ctx.request_repaint();
    }
}

fn save_png(path: &std::path::Path, img: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = img.size;
    let bytes: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|c| [c.r(), c.g(), c.b(), 255])
        .collect();
    let buf = image::RgbaImage::from_raw(w as u32, h as u32, bytes).ok_or("bad screenshot size")?;
    buf.save(path).map_err(|e| e.to_string())
}

impl eframe::App for Capture {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.app.ui_root(ui);
        let ctx = ui.ctx().clone();
        self.advance(&ctx);
    }
}

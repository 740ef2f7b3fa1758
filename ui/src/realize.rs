//! Realize (Stage 2) off the UI thread, and the realised calligram as the UI
//! keeps it: plain data plus a texture, exported through [`crate::export::SaveDialog`].
//!
//! A short-lived thread named `stage2-realize` runs the engine's Stage 2 the
//! way `telligram realize` does ([`Arrangement::from_run`], then
//! [`telligram::realize`]: plain data, no prior, no silhouette
//! library) with the font's scorer (`Scorer::for_font`) and sends the [`Calligram`] back; exports
//! are written by the engine's writers (`telligram::write_svg`, `write_png`,
//! `write_letter_crops`), the files a job writes. The Stage 1 worker keeps running meanwhile.

use std::path::Path;
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::time::Instant;

use telligram::{Arrangement, Calligram, ExportParams, Project, Scorer};

/// The thread's name.
pub const THREAD_NAME: &str = "stage2-realize";
/// Side of the preview texture, pixels.
const PREVIEW_PX: usize = 768;

/// A running Stage 2.
pub struct RealizeJob {
    rx: Receiver<Result<Calligram, String>>,
    pub started: Instant,
}

impl RealizeJob {
    /// Starts Stage 2 on a project's letters (text, params, hand-set poses)
    /// and its Stage 1 state (its silhouette is not needed); `repaint` wakes
    /// the UI when it is done.
    pub fn spawn(req: Project, repaint: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel();
        std::thread::Builder::new()
            .name(THREAD_NAME.into())
            .spawn(move || {
                let _ = tx.send(run(&req));
                repaint();
            })?;
        Ok(RealizeJob {
            rx,
            started: Instant::now(),
        })
    }

    /// The result once it is there. Never blocks.
    pub fn poll(&mut self) -> Option<Result<Calligram, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err("Stage 2 ended without a result".into())),
        }
    }
}

fn run(req: &Project) -> Result<Calligram, String> {
    // Plain data only: no prior and no silhouette library.
    let state = req
        .state
        .clone()
        .ok_or("run Stage 1 first: there is nothing to realise yet")?;
    let a = Arrangement::from_run(&req.run, state).map_err(|e| e.to_string())?;
    let scorer = Scorer::for_font(&req.run.params.layout.font).map_err(|e| e.to_string())?;
    telligram::realize(&a, &scorer).map_err(|e| e.to_string())
}

/// A realised calligram in the UI.
pub struct Realized {
    pub calligram: Calligram,
    pub title: String,
    /// The preview and the export settings it was drawn with.
    texture: Option<(egui::TextureHandle, ExportParams)>,
}

impl Realized {
    pub fn new(calligram: Calligram, title: String) -> Self {
        Realized {
            calligram,
            title,
            texture: None,
        }
    }

    /// The calligram as a texture, drawn again when the export settings change.
    pub fn texture(&mut self, ctx: &egui::Context, export: &ExportParams) -> Option<&egui::TextureHandle> {
        if self.texture.as_ref().is_none_or(|(_, e)| e != export) {
            let pm = telligram::render_png(&self.calligram, export, PREVIEW_PX).ok()?;
            let img = egui::ColorImage::from_rgba_premultiplied([PREVIEW_PX, PREVIEW_PX], pm.data());
            let t = ctx.load_texture("calligram", img, egui::TextureOptions::LINEAR);
            self.texture = Some((t, export.clone()));
        }
        self.texture.as_ref().map(|(t, _)| t)
    }

    /// Writes the SVG to `path` (and the letter crops when `export` asks);
    /// returns what was written.
    pub fn write_svg(&self, path: &Path, export: &ExportParams) -> Result<String, String> {
        telligram::write_svg(&self.calligram, export, &self.title, path).map_err(message)?;
        self.write_crops(path, export)
    }

    /// Writes the PNG (`export.png_size`) to `path`, and the letter crops when asked.
    pub fn write_png(&self, path: &Path, export: &ExportParams) -> Result<String, String> {
        telligram::write_png(&self.calligram, export, path).map_err(message)?;
        self.write_crops(path, export)
    }

    fn write_crops(&self, path: &Path, export: &ExportParams) -> Result<String, String> {
        let mut what = path.display().to_string();
        if export.letter_crops {
            let dir = letters_dir(path);
            telligram::write_letter_crops(&self.calligram, &dir).map_err(message)?;
            what.push_str(&format!(" and the letter crops in {}", dir.display()));
        }
        Ok(what)
    }
}

/// An engine error as the banner says it: each cause once.
fn message(e: telligram::Error) -> String {
    telligram::one_line(&e)
}

/// Where an export's letter crops go: `NAME_letters/` beside `NAME.svg`.
pub fn letters_dir(path: &Path) -> std::path::PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(|| "calligram".to_owned(), |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}_letters"))
}

/// Draws the calligram into the available square.
/// The realised calligram filling the panel; with `target` (the figure
/// guide's texture) the calligram and its target side by side.
pub fn calligram_ui(
    ui: &mut egui::Ui,
    realized: &mut Realized,
    export: &ExportParams,
    target: Option<egui::TextureId>,
) {
    if let Some(target) = target {
        beside_target_ui(ui, realized, export, target);
        return;
    }
    let side = ui.available_width().min(ui.available_height()).max(64.0);
    let ctx = ui.ctx().clone();
    ui.vertical_centered(|ui| match realized.texture(&ctx, export) {
        Some(t) => {
            ui.add(
                egui::Image::new(t)
                    .fit_to_exact_size(egui::vec2(side, side))
                    .alt_text("realised calligram"),
            );
        }
        None => {
            ui.label("The calligram could not be drawn.");
        }
    });
}

/// The calligram and, beside it, the figure it was pulled towards.
fn beside_target_ui(
    ui: &mut egui::Ui,
    realized: &mut Realized,
    export: &ExportParams,
    target: egui::TextureId,
) {
    let gap = 12.0;
    let side = ((ui.available_width() - gap) / 2.0)
        .min(ui.available_height() - 24.0)
        .max(64.0);
    let ctx = ui.ctx().clone();
    let size = egui::vec2(side, side);
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            match realized.texture(&ctx, export) {
                Some(t) => {
                    ui.add(
                        egui::Image::new(t)
                            .fit_to_exact_size(size)
                            .alt_text("realised calligram"),
                    );
                }
                None => {
                    ui.allocate_exact_size(size, egui::Sense::hover());
                }
            }
            ui.weak("Calligram");
        });
        ui.add_space(gap);
        ui.vertical(|ui| {
            let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
            ui.painter().rect_filled(rect, 0.0, egui::Color32::WHITE);
            let uv = egui::Rect::from_min_max(egui::Pos2::ZERO, egui::pos2(1.0, 1.0));
            ui.painter().image(target, rect, uv, egui::Color32::WHITE);
            ui.weak("Target (the figure guide)");
        });
    });
}

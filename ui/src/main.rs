//! `telligram-ui [PROJECT.json]` opens the Telligram app (with a project).
//! `telligram-ui --screenshot OUT.png [--after N] [--text T] [--prompt P]`
//! runs Stage 1 for N iterations, saves the window and exits.

use eframe::egui;
use telligram_ui::capture::Capture;
use telligram_ui::{AppConfig, TelligramApp};

/// Rasteriser threads for Mesa's software renderers (lavapipe, llvmpipe)
/// unless `LP_NUM_THREADS` says otherwise: the cores Stage 1 leaves, at least
/// one. Stage 1 keeps two or three threads busy; on the 2-core machine
/// lavapipe's default of one thread per core took them, and the app's Stage 1
/// ran at about 150 iterations a second instead of about 530 (README, "The
/// app"). A hardware GPU's driver ignores it.
fn software_renderer_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    cores.saturating_sub(3).max(1)
}

fn main() -> eframe::Result {
    // Before any thread starts (and before the Vulkan driver loads).
    if std::env::var_os("LP_NUM_THREADS").is_none() {
        std::env::set_var("LP_NUM_THREADS", software_renderer_threads().to_string());
    }
    let mut config = AppConfig::desktop();
    let mut args = std::env::args().skip(1);
    let (mut shot, mut after) = (None, 150);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--screenshot" => shot = args.next().map(std::path::PathBuf::from),
            "--after" => after = args.next().and_then(|v| v.parse().ok()).unwrap_or(after),
            "--text" => config.document.run.text = args.next().unwrap_or_default().replace("\\n", "\n"),
            "--prompt" => {
                config.document.run.silhouette =
                    telligram::Silhouette::from_typed(&args.next().unwrap_or_default())
            }
            "-h" | "--help" => {
                println!("usage: telligram-ui [PROJECT.json] | --screenshot OUT.png [--after N] [--text T] [--prompt P]");
                return Ok(());
            }
            _ => config.open = Some(a.into()),
        }
    }
    if shot.is_some() {
        // A capture must not pick up (or offer) the user's autosave.
        config.offer_recovery = false;
        config.data_dir = std::env::temp_dir().join(format!("telligram-capture-{}", std::process::id()));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 880.0])
            .with_min_inner_size([900.0, 600.0])
            .with_title("Telligram"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "Telligram",
        options,
        Box::new(move |_cc| {
            let app = TelligramApp::new(config);
            Ok(match shot {
                Some(path) => Box::new(Capture::new(app, path, after)) as Box<dyn eframe::App>,
                None => Box::new(app),
            })
        }),
    )
}

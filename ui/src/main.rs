//! `telligram-ui [PROJECT.json]` opens the Telligram app (with a project).
//! `telligram-ui --screenshot OUT.png [--after N] [--text T] [--prompt P]`
//! runs Stage 1 for N iterations, saves the window and exits.

use eframe::egui;
use telligram_ui::capture::Capture;
use telligram_ui::{AppConfig, TelligramApp};

fn main() -> eframe::Result {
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

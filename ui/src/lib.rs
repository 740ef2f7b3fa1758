//! The Telligram desktop app: a calligram design tool on egui/eframe (wgpu).
//!
//! The user types a text and a prompt, arranges the letters by hand, and
//! watches Stage 1 bend them into the prompt's figure live: the engine runs on
//! a named worker thread ([`worker`]) that streams plain-data snapshots to the
//! UI, which never waits for it. [`app`] is the window; its panels are one
//! module each ([`toolbar`], [`editor`], [`canvas`], [`designer`], [`controls`],
//! [`variants`], [`plot`]); [`scene`] and [`textures`] turn snapshots into
//! drawable data once per arrival. The saved state ([`state`], [`history`],
//! [`autosave`]) is apart from the live state ([`live`]). Files are asked for
//! through [`export::SaveDialog`]: the desktop portal when one answers, else
//! the app's own [`file_dialog`]. [`targets`] shows the prompt's silhouettes.
//! [`live_calligram`] realises the running state at preview size on a
//! background thread for the canvas's Live calligram view (each variant's
//! too); [`export_all`] writes every variant on its own thread.
//!
//! ```no_run
//! use telligram_ui::{AppConfig, TelligramApp};
//! let app = TelligramApp::new(AppConfig::new("/tmp/telligram-data"));
//! # let _ = app;
//! ```

pub mod app;
pub mod autosave;
pub mod canvas;
pub mod capture;
pub mod controls;
pub mod designer;
pub mod editor;
pub mod export;
pub mod export_all;
pub mod file_dialog;
pub mod history;
pub mod live;
pub mod live_calligram;
pub mod live_outlines;
pub mod plot;
pub mod portal;
pub mod realize;
pub mod scene;
pub mod state;
pub mod targets;
pub mod textures;
pub mod toolbar;
pub mod variants;
pub mod worker;

pub use app::{AppConfig, TelligramApp};
pub use export::{Answer, FixedDialog, InAppDialog, NoDialog, RfdDialog, SaveDialog};

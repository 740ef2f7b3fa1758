//! The Telligram desktop app: a calligram design tool on egui/eframe (wgpu).
//!
//! The user types a text and a prompt, arranges the letters by hand, and
//! watches Stage 1 bend them into the prompt's figure live: the engine runs on
//! a worker thread ([`worker`]) that streams plain-data snapshots to the UI,
//! which never waits for it. Panels are one module each ([`editor`],
//! [`canvas`], [`controls`], [`variants`], [`plot`], [`toolbar`]); the saved
//! state ([`state`]) is apart from the live state ([`live`]).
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
pub mod editor;
pub mod export;
pub mod history;
pub mod live;
pub mod plot;
pub mod scene;
pub mod state;
pub mod toolbar;
pub mod variants;
pub mod worker;

pub use app::{AppConfig, TelligramApp};
pub use export::{FixedDialog, RfdDialog, SaveDialog};
pub use state::Document;

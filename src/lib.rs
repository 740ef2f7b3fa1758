//! Telligram's engine: text in, calligram out.
//!
//! A word and a prompt go through the paper's two stages: Stage 1 ([`stage1`])
//! deforms skeleton letters ([`font`], [`layout`]) under score distillation from
//! a prior ([`prior`], by default the closed-form silhouette prior over the
//! [`library`]) into a semantic occupancy; Stage 2 turns that occupancy into
//! readable glyphs. Settings are data ([`params`]). This crate has no GUI
//! dependency; the app in `ui/` builds on it.
//!
//! ```no_run
//! use telligram::{params::Params, pipeline};
//! let mut params = Params::default();
//! params.stage1.steps = 100;
//! let run = pipeline::Pipeline::new("camel", "camel", 7, params).unwrap();
//! ```

#![warn(unreachable_pub, unsafe_op_in_unsafe_fn)]

pub mod budget;
pub mod error;
pub mod export;
pub mod figure;
mod flood;
pub mod font;
pub mod job;
pub mod layout;
pub mod library;
pub mod limits;
pub mod params;
pub mod pipeline;
pub mod prior;
pub mod project;
pub mod readability;
pub mod realize;
pub mod report;
pub mod run;
pub mod scorer;
pub mod stage1;
pub mod stage2;

pub use error::{Error, Result};

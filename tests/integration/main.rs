//! Integration tests, one binary (as tiny-skia does): the CLI as a user runs
//! it, the font, layout and library contracts, the engine's dependency rule,
//! Stage 1 end to end, and reference images of whole runs (`reference.rs`).

// Test code: a failed unwrap is a failed test (the workspace lints deny it elsewhere).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod architecture;
mod cli;
mod crash;
mod deps;
mod font;
mod layout;
mod library;
mod neural_prior;
mod objective;
mod project;
mod quality;
mod readability;
mod reference;
mod stage1;
mod stage2;

/// Asserts |a − b| ≤ tol, printing both.
#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tolerance {tol})");
}

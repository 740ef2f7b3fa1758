//! Stage 1, semantic occupancy formation (paper §4.1): skeleton letters are
//! rendered as soft capsules, closed and filled into an occupancy, pulled by
//! score distillation from a prior towards the prompt's figure, regularised by
//! shape terms, and updated under one of three rules (direct, smoothed, or the
//! hierarchical affine-then-skeleton projection).

pub mod arrangement;
pub mod legibility;
pub mod losses;
pub mod morphology;
mod noise;
pub mod objective;
pub mod optimizer;
pub mod pose_limits;
pub mod projection;
pub mod read_term;
pub mod render_fused;
pub mod render_ref;
mod simd;
pub mod state;
mod threads;

pub use arrangement::Arrangement;
pub use arrangement::LetterStatic;
pub use optimizer::Stage1;
pub use state::{Losses, Snapshot, State, Timings};

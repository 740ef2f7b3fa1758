//! Stage 1, semantic occupancy formation (paper §4.1): skeleton letters are
//! rendered as soft capsules, closed and filled into an occupancy, pulled by
//! score distillation from a prior towards the prompt's figure, regularised by
//! shape terms, and updated under one of three rules (direct, smoothed, or the
//! hierarchical affine-then-skeleton projection).

pub(crate) mod arrangement;
pub(crate) mod clearance;
mod figure_start;
pub(crate) mod interior;
pub(crate) mod legibility;
pub(crate) mod losses;
pub(crate) mod morphology;
mod noise;
pub(crate) mod objective;
pub(crate) mod optimizer;
pub(crate) mod pose_limits;
pub(crate) mod projection;
pub(crate) mod read_term;
pub(crate) mod render_fused;
pub(crate) mod render_ref;
mod simd;
pub(crate) mod state;
mod threads;

pub(crate) use arrangement::Arrangement;
pub(crate) use optimizer::Stage1;
pub(crate) use state::State;

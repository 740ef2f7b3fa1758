//! A letter between Stage 2's steps, shared by the pipeline and its fallbacks
//! (its own module so neither depends on the other for it).

use kurbo::{Affine, Point};

/// A letter between the steps.
pub(super) struct Work {
    pub(super) segs: Vec<[usize; 2]>,
    pub(super) template: Vec<Point>,
    pub(super) joints: Vec<Point>,
    /// Where the joints were before they took Stage 1's bends
    /// (`stage2.bend`): the template as the fit placed it, under `frame`.
    /// An outline letter's outline follows the bones from here to `joints`.
    pub(super) rest: Vec<Point>,
    /// Fitted frame (fit ∘ input frame) and the input frame itself.
    pub(super) frame: Affine,
    pub(super) template_frame: Affine,
    pub(super) hull: Vec<Point>,
    pub(super) stroke: f64,
    /// The letter had no support in the occupancy (Stage 1 left it outside
    /// the figure): it takes no region and is drawn whole where it lies.
    pub(super) lost: bool,
    pub(super) warnings: Vec<String>,
}

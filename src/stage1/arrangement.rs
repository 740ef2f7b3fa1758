//! What Stage 1 leaves behind, as plain data: a run's letters and a state of
//! them, drawn without a prior. Stage 2, the exports and the reports start
//! from an [`Arrangement`], so realising a saved project needs the text, the
//! params, the hand-set poses and the state — never the silhouette library.
//!
//! The drawing functions here are the ones [`super::Stage1`] uses too, so a
//! live run and its saved state give the same pixels.

use kurbo::Point;

use super::morphology::border_band_values;
use super::objective::{Masks, ParticleObjective};
use super::projection::Smoother;
use super::render_fused;
use super::state::{LetterState, ParticleState, State};
use crate::error::{Error, Result};
use crate::font::SkeletonFont;
use crate::layout::{self, Layout, Pose, MAX_JOINT, MAX_POSE_SCALE};
use crate::params::Params;
use crate::run::Run;

/// The fixed part of a letter: its template skeleton and smoothers.
#[derive(Clone, Debug)]
pub struct LetterStatic {
    /// The letter.
    pub ch: char,
    /// Template joints, font units.
    pub template: Vec<Point>,
    /// The joint graph's edges, as pairs of joint indices.
    pub edges: Vec<[u32; 2]>,
    /// The glyph's local centre (font units) and advance.
    pub centre: Point,
    /// Advance width, font units.
    pub advance: f64,
    /// One bar (I, l, 1, ...): its width says nothing, so no aspect limit.
    pub thin: bool,
    /// The outline font's own outline (font units; empty for Hershey): what
    /// Stage 2 draws the letter from.
    pub outline: Vec<[Point; 2]>,
    /// The same outline as the font's own curves (font units; empty for
    /// Hershey): what the SVG draws the letter from.
    pub curves: kurbo::BezPath,
    /// Each edge's stroke radius as a factor of the layout's (the outline
    /// font's own width there, `layout.stroke_contrast`); empty: every edge
    /// is the layout's radius (the Hershey font).
    pub radii: Vec<f32>,
    pub(super) skel: Smoother,
    pub(super) smooth: Smoother,
}

/// A run's letters and one state of them.
#[derive(Clone)]
pub struct Arrangement {
    params: Params,
    letters: Vec<LetterStatic>,
    state: State,
}

impl Arrangement {
    /// Lays `text` out as Stage 1 did (same font, params and hand-set poses)
    /// and takes `state`, which must match it.
    pub fn new(text: &str, params: &Params, overrides: &[Option<Pose>], state: State) -> Result<Self> {
        params.validate()?;
        let (_, _, letters) = lay_out(text, params, overrides)?;
        check_state(&letters, &state)?;
        let mut params = params.clone();
        params.stage1.particles = state.particles.len();
        Ok(Arrangement {
            params,
            letters,
            state,
        })
    }

    /// A saved run's arrangement: its letters (text, params, hand-set poses)
    /// in `state`. What `telligram realize` and the app's Realize start from.
    pub fn from_run(run: &Run, state: State) -> Result<Self> {
        Self::new(&run.text, &run.params, &run.overrides, state)
    }

    pub(super) fn from_parts(params: Params, letters: Vec<LetterStatic>, state: State) -> Self {
        Arrangement {
            params,
            letters,
            state,
        }
    }

    /// The run's settings (with `stage1.particles` the state's particle count).
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The letters' fixed parts, in reading order.
    pub fn letters(&self) -> &[LetterStatic] {
        &self.letters
    }

    /// The letters' state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The canvas joints of letter `k` of particle `j`.
    pub fn canvas_joints(&self, j: usize, k: usize) -> Vec<Point> {
        canvas_joints(&self.letters, &self.state, j, k)
    }

    /// The stroke radius in canvas units.
    pub fn stroke_radius(&self) -> f64 {
        stroke_radius(&self.params, &self.state)
    }

    /// Particle `j`'s per-letter masks at `res`, `[K, res, res]`.
    pub fn render_letters(&self, j: usize, res: usize) -> Vec<f32> {
        render_letters(&self.params, &self.letters, &self.state, j, res)
    }

    /// Each letter's share of the letters' total area (particle `j`, semantic
    /// resolution).
    pub fn area_shares(&self, j: usize) -> Vec<f64> {
        let res = self.params.stage1.resolution;
        let alpha = self.render_letters(j, res);
        let areas: Vec<f64> = alpha
            .chunks(res * res)
            .map(|c| c.iter().map(|&v| f64::from(v)).sum())
            .collect();
        let total = areas.iter().sum::<f64>().max(1e-12);
        areas.iter().map(|a| a / total).collect()
    }

    /// Particle `j`'s filled occupancy at `res`, as Stage 1's objective sees it
    /// (the close radius and border band scaled to `res`).
    pub fn occupancy_at(&self, j: usize, res: usize) -> Vec<f32> {
        occupancy_at(&self.params, &self.letters, &self.state, j, res)
    }
}

/// The font, the layout and the letters of `text` under `params`.
pub(super) fn lay_out(
    text: &str,
    params: &Params,
    overrides: &[Option<Pose>],
) -> Result<(SkeletonFont, Layout, Vec<LetterStatic>)> {
    let font = SkeletonFont::load(&params.layout.font, params.layout.joint_spacing)?;
    let lay = layout::layout(text, &font, &params.layout, params.layout.max_letters, overrides)?;
    let letters = build_letters(&font, &lay, params);
    Ok((font, lay, letters))
}

/// A state fits the letters: same characters and joint counts, finite values.
pub(super) fn check_state(letters: &[LetterStatic], state: &State) -> Result<()> {
    let ok = !state.particles.is_empty()
        && state.particles.iter().all(|p| {
            p.letters.len() == letters.len()
                && p.letters.iter().zip(letters).all(|(a, b)| {
                    a.ch == b.ch
                        && a.joints.len() == b.template.len()
                        && a.pose.is_finite()
                        && a.joints.iter().all(|j| j[0].is_finite() && j[1].is_finite())
                })
        });
    if !ok {
        return Err(Error::Project(
            "the saved Stage 1 state does not match the text (letters or joints differ, or values are not finite)"
                .into(),
        ));
    }
    if state.particles.len() > crate::params::MAX_PARTICLES {
        return Err(Error::Project(format!(
            "the saved Stage 1 state has {} particles, more than the limit of {}",
            state.particles.len(),
            crate::params::MAX_PARTICLES
        )));
    }
    if !(state.base_scale > 0.0 && state.base_scale <= MAX_POSE_SCALE) {
        return Err(Error::Project(format!(
            "the saved Stage 1 state's base_scale must be in (0, {MAX_POSE_SCALE}], got {}",
            state.base_scale
        )));
    }
    for (j, p) in state.particles.iter().enumerate() {
        for (k, l) in p.letters.iter().enumerate() {
            if let Some(why) = l.pose.out_of_bounds() {
                return Err(Error::Project(format!(
                    "the saved Stage 1 state: letter {k} ('{}') of particle {j} has a pose out of bounds: {why}",
                    l.ch
                )));
            }
            if l.joints.iter().flatten().any(|v| v.abs() > MAX_JOINT) {
                return Err(Error::Project(format!(
                    "the saved Stage 1 state: letter {k} ('{}') of particle {j} has a joint beyond ±{MAX_JOINT} font units",
                    l.ch
                )));
            }
        }
    }
    Ok(())
}

pub(super) fn canvas_joints(letters: &[LetterStatic], state: &State, j: usize, k: usize) -> Vec<Point> {
    let l = &state.particles[j].letters[k];
    let m = l.pose.to_canvas(letters[k].centre);
    l.joints.iter().map(|p| m * Point::new(p[0], p[1])).collect()
}

pub(super) fn stroke_radius(params: &Params, state: &State) -> f64 {
    params.layout.stroke_radius * state.base_scale
}

/// The fused renderer's canvas at `res` pixels.
pub(super) fn canvas(params: &Params, state: &State, res: usize) -> render_fused::Canvas {
    render_fused::Canvas {
        width: res,
        height: res,
        radius: (stroke_radius(params, state) * res as f64) as f32,
        softness: (params.stage1.softness * res as f64 / params.stage1.resolution as f64) as f32,
    }
}

/// Every letter's canvas joints of particle `j`, in pixels at `res`.
pub(super) fn pixel_geometry(
    letters: &[LetterStatic],
    state: &State,
    j: usize,
    res: usize,
) -> Vec<Vec<[f32; 2]>> {
    (0..letters.len())
        .map(|k| {
            canvas_joints(letters, state, j, k)
                .iter()
                .map(|p| [(p.x * res as f64) as f32, (p.y * res as f64) as f32])
                .collect()
        })
        .collect()
}

pub(super) fn render_letters(
    params: &Params,
    letters: &[LetterStatic],
    state: &State,
    j: usize,
    res: usize,
) -> Vec<f32> {
    let geo = pixel_geometry(letters, state, j, res);
    render_fused::render(&canvas(params, state, res), &letter_geoms(&geo, letters)).into_alpha()
}

pub(super) fn occupancy_at(
    params: &Params,
    letters: &[LetterStatic],
    state: &State,
    j: usize,
    res: usize,
) -> Vec<f32> {
    let alpha = render_letters(params, letters, state, j, res);
    let scale = res as f64 / params.stage1.resolution as f64;
    let mut p = params.stage1.clone();
    p.close_radius = (p.close_radius as f64 * scale).round() as usize;
    p.border_band = (p.border_band as f64 * scale).round() as usize;
    let band = border_band_values(res, res, p.border_band);
    let mut objective = ParticleObjective::default();
    objective.morphology(Masks::dense(&alpha), (res, res), &band, &p);
    objective.occupancy
}

/// The fused renderer's view of the letters: pixel joints with their edges.
pub(super) fn letter_geoms<'a>(
    geo: &'a [Vec<[f32; 2]>],
    letters: &'a [LetterStatic],
) -> Vec<render_fused::LetterGeom<'a>> {
    geo.iter()
        .zip(letters)
        .map(|(points, l)| render_fused::LetterGeom {
            points,
            edges: &l.edges,
            radii: &l.radii,
        })
        .collect()
}

pub(super) fn build_letters(font: &SkeletonFont, lay: &Layout, params: &Params) -> Vec<LetterStatic> {
    let reference = font.reference_width();
    lay.letters
        .iter()
        .filter_map(|l| font.glyph(l.ch))
        .map(|g| LetterStatic {
            ch: g.ch,
            template: g.joints.clone(),
            edges: g.edges.clone(),
            centre: g.centre(),
            advance: g.advance,
            thin: is_thin(&g.joints),
            outline: g.outline.clone(),
            curves: g.curves.clone(),
            radii: edge_radii(g, reference, params.layout.stroke_contrast),
            skel: Smoother::new(g.joints.len(), &g.edges, params.stage1.lambda_skel),
            smooth: Smoother::new(g.joints.len(), &g.edges, params.stage1.lambda_smooth),
        })
        .collect()
}

/// The range [`edge_radii`] keeps an edge's factor in: a hairline still
/// draws, and a heavy junction does not swallow its neighbours.
pub(crate) const EDGE_RADIUS_RANGE: (f64, f64) = (0.35, 2.5);

/// Each edge's stroke radius over the layout's: the glyph's half-width at
/// the edge (its joints' mean) over the font's `reference`, to the power
/// `contrast`, kept in [`EDGE_RADIUS_RANGE`]. Empty (one radius) for a glyph
/// without widths (Hershey), without a reference, or at contrast 0.
pub(crate) fn edge_radii(g: &crate::font::Glyph, reference: Option<f64>, contrast: f64) -> Vec<f32> {
    let Some(reference) = reference.filter(|r| r.is_finite() && *r > 0.0) else {
        return Vec::new();
    };
    if g.widths.len() != g.joints.len() || !(contrast.is_finite() && contrast > 0.0) {
        return Vec::new();
    }
    g.edges
        .iter()
        .map(|&[a, b]| {
            let at = |i: u32| g.widths.get(i as usize).copied().unwrap_or(reference);
            let w = 0.5 * (at(a) + at(b));
            let f = (w / reference).powf(contrast);
            let f = if f.is_finite() { f } else { 1.0 };
            f.clamp(EDGE_RADIUS_RANGE.0, EDGE_RADIUS_RANGE.1) as f32
        })
        .collect()
}

/// The particle the layout draws: each letter its template at its layout pose
/// (pinned where `pins` says).
pub(super) fn layout_particle(lay: &Layout, letters: &[LetterStatic], pins: &[bool]) -> ParticleState {
    ParticleState {
        letters: lay
            .letters
            .iter()
            .zip(letters)
            .enumerate()
            .map(|(k, (pl, st))| LetterState {
                ch: pl.ch,
                pose: pl.pose,
                joints: st.template.iter().map(|p| [p.x, p.y]).collect(),
                pinned: pins.get(k).copied().unwrap_or(false),
                force_ms: 0.0,
                area0: 0.0,
            })
            .collect(),
    }
}

/// A template's joint box: its width, height and centre (zeros when empty).
pub(super) fn template_box(joints: &[Point]) -> (f64, f64, Point) {
    let (mut lo, mut hi) = (Point::new(f64::MAX, f64::MAX), Point::new(f64::MIN, f64::MIN));
    for p in joints {
        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    if lo.x > hi.x {
        return (0.0, 0.0, Point::ZERO);
    }
    (hi.x - lo.x, hi.y - lo.y, lo.midpoint(hi))
}

/// Whether a template is one bar: more than three times taller than wide.
fn is_thin(joints: &[Point]) -> bool {
    let (w, h, _) = template_box(joints);
    h > 3.0 * w.max(1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ink of row `y` (the first run of α > 0.5 from the left) and of
    /// column `x` (from the top), pixels.
    fn runs(alpha: &[f32], res: usize, y: usize, x: usize) -> (usize, usize) {
        let first_run =
            |it: &mut dyn Iterator<Item = f32>| it.skip_while(|&a| a <= 0.5).take_while(|&a| a > 0.5).count();
        let row = first_run(&mut alpha[y * res..(y + 1) * res].iter().copied());
        let col = first_run(&mut (0..res).map(|j| alpha[j * res + x]));
        (row, col)
    }

    /// Stage 1 draws an outline font's thick and thin strokes: a serif `o`,
    /// thick at its sides and thin at its top, is drawn so at contrast 1 and
    /// with one width at contrast 0; the Hershey `o` has one width.
    #[test]
    fn stage1_draws_an_outline_fonts_thick_and_thin_strokes() {
        let res = 192;
        let draw = |font: &str, contrast: f64| {
            let mut params = Params::default();
            params.layout.font = font.to_owned();
            params.layout.stroke_radius = 0.9;
            params.layout.stroke_contrast = contrast;
            let (_, lay, letters) = lay_out("o", &params, &[]).unwrap();
            let state = State {
                iteration: 0,
                seed: 0,
                base_scale: lay.base_scale,
                particles: vec![layout_particle(&lay, &letters, &[])],
            };
            let alpha = render_letters(&params, &letters, &state, 0, res);
            // Through the o's middle, across and down.
            let ink: Vec<(usize, usize)> = (0..res * res)
                .filter(|&i| alpha[i] > 0.5)
                .map(|i| (i % res, i / res))
                .collect();
            let (x0, x1) = (
                ink.iter().map(|p| p.0).min().unwrap(),
                ink.iter().map(|p| p.0).max().unwrap(),
            );
            let (y0, y1) = (
                ink.iter().map(|p| p.1).min().unwrap(),
                ink.iter().map(|p| p.1).max().unwrap(),
            );
            let (side, top) = runs(&alpha, res, (y0 + y1) / 2, (x0 + x1) / 2);
            (letters[0].radii.clone(), side as f64 / top.max(1) as f64)
        };
        let (radii, serif) = draw("Liberation Serif", 1.0);
        let (flat_radii, flat) = draw("Liberation Serif", 0.0);
        let (hershey_radii, hershey) = draw(crate::font::HERSHEY, 1.0);
        eprintln!(
            "side / top stroke: Liberation Serif {serif:.2} (contrast 0: {flat:.2}), Hershey {hershey:.2}"
        );
        assert!(!radii.is_empty() && flat_radii.is_empty() && hershey_radii.is_empty());
        let (lo, hi) = radii
            .iter()
            .fold((f32::MAX, f32::MIN), |a, &r| (a.0.min(r), a.1.max(r)));
        assert!(hi > 1.4 && lo < 0.9, "radius factors {lo}..{hi}");
        assert!(serif > 1.5, "{serif}");
        assert!(
            (flat - 1.0).abs() < 0.25 && (hershey - 1.0).abs() < 0.25,
            "{flat} {hershey}"
        );
    }
}

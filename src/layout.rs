//! Text layout: lines of letters placed in reading order, centred, and fitted
//! to the square canvas with a margin. Canvas coordinates are in [0, 1]² (x
//! right, y down), independent of the render resolution.
//!
//! A letter's pose maps its font-unit joints J to the canvas:
//! `p = T + R(θ) · diag(sx, sy) · (J − c)`, with c the glyph's local centre.

use kurbo::{Affine, Point, Vec2};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::font::{metrics, SkeletonFont};
use crate::params::LayoutParams;

/// Where one letter sits: translation (canvas units), scale (canvas units per
/// font unit, x and y in the letter's own frame) and rotation (radians).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Translation x, canvas units.
    pub tx: f64,
    /// Translation y, canvas units (y down).
    pub ty: f64,
    /// Scale along the letter's x, canvas units per font unit.
    pub sx: f64,
    /// Scale along the letter's y, canvas units per font unit.
    pub sy: f64,
    /// Rotation, radians.
    pub rot: f64,
}

/// Bounds of a pose ([`Pose::out_of_bounds`]): canvas units for the
/// translation, canvas units per font unit for the scales (the layout's are
/// about 0.02).
pub(crate) const MAX_POSE_TRANSLATION: f64 = 10.0;
pub(crate) const MAX_POSE_SCALE: f64 = 1.0;
pub(crate) const MAX_POSE_ROTATION: f64 = 1000.0;
/// The largest local joint coordinate a saved state may hold (font units;
/// glyphs span about 30).
pub(crate) const MAX_JOINT: f64 = 1000.0;

impl Pose {
    /// A pose from its five numbers.
    pub fn new(tx: f64, ty: f64, sx: f64, sy: f64, rot: f64) -> Self {
        Pose { tx, ty, sx, sy, rot }
    }

    /// Whether all five numbers are finite.
    pub fn is_finite(&self) -> bool {
        [self.tx, self.ty, self.sx, self.sy, self.rot]
            .iter()
            .all(|v| v.is_finite())
    }

    /// Why the pose is out of bounds, if it is: finite, translation within
    /// `MAX_POSE_TRANSLATION` of the canvas, scales at most
    /// `MAX_POSE_SCALE` (a letter some twenty canvases tall), rotation at
    /// most `MAX_POSE_ROTATION` radians. Saved files can say anything;
    /// beyond these the work to draw a letter grows without a use.
    pub fn out_of_bounds(&self) -> Option<String> {
        if !self.is_finite() {
            return Some("every value must be finite".into());
        }
        if self.tx.abs() > MAX_POSE_TRANSLATION || self.ty.abs() > MAX_POSE_TRANSLATION {
            return Some(format!(
                "tx and ty must be within ±{MAX_POSE_TRANSLATION}, got {} and {}",
                self.tx, self.ty
            ));
        }
        if self.sx.abs() > MAX_POSE_SCALE || self.sy.abs() > MAX_POSE_SCALE {
            return Some(format!(
                "sx and sy must be within ±{MAX_POSE_SCALE}, got {} and {}",
                self.sx, self.sy
            ));
        }
        if self.rot.abs() > MAX_POSE_ROTATION {
            return Some(format!(
                "rot must be within ±{MAX_POSE_ROTATION} radians, got {}",
                self.rot
            ));
        }
        None
    }

    /// The linear part R(θ)·diag(sx, sy) as kurbo coefficients without translation.
    pub fn linear(&self) -> Affine {
        Affine::rotate(self.rot) * Affine::scale_non_uniform(self.sx, self.sy)
    }

    /// The map from the letter's font units to the canvas, given its local centre.
    pub fn to_canvas(&self, centre: Point) -> Affine {
        Affine::translate(Vec2::new(self.tx, self.ty)) * self.linear() * Affine::translate(-centre.to_vec2())
    }
}

/// One letter of the laid-out text.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedLetter {
    /// Position in reading order (spaces and line breaks not counted).
    pub index: usize,
    /// The letter.
    pub ch: char,
    /// Line number, from 0.
    pub line: usize,
    /// Its pose on the canvas.
    pub pose: Pose,
}

/// The laid-out text.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// The letters, in reading order.
    pub letters: Vec<PlacedLetter>,
    /// The uniform canvas-per-font-unit scale of the initial fit; the stroke
    /// radius in canvas units is `stroke_radius * base_scale` (radius freezing).
    pub base_scale: f64,
}

/// Splits the text into lines, keeping the user's line order; `\r` is dropped.
pub fn lines(text: &str) -> Vec<&str> {
    text.split('\n').map(|l| l.trim_end_matches('\r')).collect()
}

/// The letters of `text` in reading order (no spaces or line breaks).
pub fn letters(text: &str) -> Vec<char> {
    text.chars().filter(|c| !c.is_whitespace()).collect()
}

/// Checks the text against the font and the letter limit.
pub(crate) fn validate_text(text: &str, font: &SkeletonFont, max_letters: usize) -> Result<()> {
    let count = letters(text).len();
    if count == 0 {
        return Err(Error::EmptyText);
    }
    let missing: Vec<char> = font.missing(text).into_iter().filter(|c| *c != '\t').collect();
    if !missing.is_empty() {
        let chars = missing
            .iter()
            .map(|c| format!("'{}' (U+{:04X})", c.escape_debug(), *c as u32))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(Error::UnsupportedCharacters {
            font: font.name().to_owned(),
            supported: font.repertoire(),
            chars,
        });
    }
    if count > max_letters {
        return Err(Error::TooManyLetters {
            count,
            limit: max_letters,
        });
    }
    Ok(())
}

/// Lays the text out: lines centred, letter and line spacing from `params`,
/// the whole fitted into the canvas with `params.margin` on every side.
/// `overrides[i]`, where given, replaces the pose of letter i (reading order).
pub fn layout(
    text: &str,
    font: &SkeletonFont,
    params: &LayoutParams,
    max_letters: usize,
    overrides: &[Option<Pose>],
) -> Result<Layout> {
    validate_text(text, font, max_letters)?;
    // Pass 1: positions in font units, each line centred on x = 0.
    struct Slot {
        ch: char,
        line: usize,
        centre: Point,
    }
    let mut slots = Vec::new();
    let mut ink_min = Point::new(f64::INFINITY, f64::INFINITY);
    let mut ink_max = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    let pitch = metrics::LINE_PITCH * params.line_spacing;
    for (line_no, line) in lines(text).iter().enumerate() {
        let chars: Vec<char> = line.chars().map(|c| if c == '\t' { ' ' } else { c }).collect();
        let width: f64 = chars
            .iter()
            .filter_map(|c| font.glyph(*c))
            .map(|g| g.advance + params.letter_spacing)
            .sum::<f64>()
            - if chars.is_empty() {
                0.0
            } else {
                params.letter_spacing
            };
        let mut x = -width / 2.0;
        let y0 = line_no as f64 * pitch;
        for ch in chars {
            let Some(g) = font.glyph(ch) else { continue };
            if !g.is_blank() {
                let offset = Vec2::new(x, y0);
                for p in &g.joints {
                    let q = *p + offset;
                    ink_min = Point::new(ink_min.x.min(q.x), ink_min.y.min(q.y));
                    ink_max = Point::new(ink_max.x.max(q.x), ink_max.y.max(q.y));
                }
                slots.push(Slot {
                    ch,
                    line: line_no,
                    centre: g.centre() + offset,
                });
            }
            x += g.advance + params.letter_spacing;
        }
    }
    // Pass 2: fit the ink box (plus the stroke radius) into the canvas.
    let pad = params.stroke_radius;
    let w = (ink_max.x - ink_min.x) + 2.0 * pad;
    let h = (ink_max.y - ink_min.y) + 2.0 * pad;
    let avail = 1.0 - 2.0 * params.margin;
    let scale = avail / w.max(h).max(1e-9);
    let mid = Point::new((ink_min.x + ink_max.x) / 2.0, (ink_min.y + ink_max.y) / 2.0);
    let mut letters = Vec::with_capacity(slots.len());
    for (index, s) in slots.into_iter().enumerate() {
        let c = (s.centre - mid) * scale;
        let mut pose = Pose::new(0.5 + c.x, 0.5 + c.y, scale, scale, 0.0);
        if let Some(Some(p)) = overrides.get(index) {
            if !p.is_finite() || p.sx <= 0.0 || p.sy <= 0.0 {
                return Err(Error::Layout(format!(
                    "letter {index} ('{}') has an invalid pose: scales must be positive and every value finite",
                    s.ch
                )));
            }
            if let Some(why) = p.out_of_bounds() {
                return Err(Error::Layout(format!(
                    "letter {index} ('{}') has an invalid pose: {why}",
                    s.ch
                )));
            }
            pose = *p;
        }
        letters.push(PlacedLetter {
            index,
            ch: s.ch,
            line: s.line,
            pose,
        });
    }
    Ok(Layout {
        letters,
        base_scale: scale,
    })
}

impl Layout {
    /// The canvas positions of letter `i`'s joints.
    pub fn canvas_joints(&self, font: &SkeletonFont, i: usize) -> Vec<Point> {
        let l = &self.letters[i];
        match font.glyph(l.ch) {
            Some(g) => {
                let m = l.pose.to_canvas(g.centre());
                g.joints.iter().map(|p| m * *p).collect()
            }
            None => Vec::new(),
        }
    }
}

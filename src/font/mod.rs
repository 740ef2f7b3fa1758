//! The skeleton font: every character as a joint graph in font units.
//!
//! The strokes come from `fonts/hershey_simplex.json` (Hershey Simplex Roman,
//! built by `scripts/assets/build_font.mjs` from the npm package `hersheytext`).
//! [`graph::build_joint_graph`] turns a glyph's polylines into a graph whose
//! touching strokes share joints and whose joints are at most `spacing` apart.
//!
//! ```
//! let font = telligram::SkeletonFont::embedded(1.6).unwrap();
//! let a = font.glyph('A').unwrap();
//! assert!(a.joints.len() > 10);
//! ```

pub(crate) mod graph;

use std::collections::BTreeMap;

use kurbo::Point;
use serde::Deserialize;

use crate::error::{Error, Result};
pub(crate) use graph::build_joint_graph;

const EMBEDDED: &str = include_str!("../../fonts/hershey_simplex.json");

/// One character of the skeleton font.
#[derive(Clone, Debug)]
pub struct Glyph {
    /// The character.
    pub ch: char,
    /// Advance width in font units; the glyph's box is x in [0, advance].
    pub advance: f64,
    /// The joint graph (font units, y down).
    pub joints: Vec<Point>,
    /// The joint graph's edges, as pairs of joint indices.
    pub edges: Vec<[u32; 2]>,
}

impl Glyph {
    /// True when the glyph draws nothing (space).
    pub fn is_blank(&self) -> bool {
        self.edges.is_empty()
    }

    /// The glyph's local centre, about which its pose scales and rotates.
    pub fn centre(&self) -> Point {
        Point::new(self.advance / 2.0, (metrics::CAP_TOP + metrics::BASELINE) / 2.0)
    }
}

/// Vertical metrics of the font, in font units (y down).
pub(crate) mod metrics {
    pub(crate) const CAP_TOP: f64 = 1.0;
    #[expect(dead_code, reason = "the em box's metrics stay written down whole")]
    pub(crate) const X_HEIGHT_TOP: f64 = 8.0;
    pub(crate) const BASELINE: f64 = 22.0;
    #[expect(dead_code, reason = "the em box's metrics stay written down whole")]
    pub(crate) const DESCENDER: f64 = 29.0;
    /// Distance between baselines at line spacing 1.
    pub(crate) const LINE_PITCH: f64 = 32.0;
}

#[derive(Deserialize)]
struct FontFile {
    glyphs: BTreeMap<String, GlyphFile>,
}

#[derive(Deserialize)]
struct GlyphFile {
    advance: f64,
    strokes: Vec<Vec<[f64; 2]>>,
}

/// The whole font with its joint graphs built at one joint spacing.
#[derive(Clone, Debug)]
pub struct SkeletonFont {
    glyphs: BTreeMap<char, Glyph>,
    /// The largest distance between neighbouring joints, font units.
    pub spacing: f64,
}

impl SkeletonFont {
    /// The font shipped in `fonts/`, with joints at most `spacing` font units apart.
    pub fn embedded(spacing: f64) -> Result<Self> {
        Self::from_json(EMBEDDED, spacing)
    }

    /// Parses a font in the `fonts/hershey_simplex.json` format.
    pub fn from_json(json: &str, spacing: f64) -> Result<Self> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::param("joint_spacing", "must be a positive number"));
        }
        let file: FontFile =
            serde_json::from_str(json).map_err(|e| Error::Other(format!("skeleton font: {e}")))?;
        let mut glyphs = BTreeMap::new();
        for (key, g) in file.glyphs {
            let mut chars = key.chars();
            let (Some(ch), None) = (chars.next(), chars.next()) else {
                continue;
            };
            let strokes: Vec<Vec<Point>> = g
                .strokes
                .iter()
                .map(|s| s.iter().map(|p| Point::new(p[0], p[1])).collect())
                .collect();
            let graph = build_joint_graph(&strokes, spacing);
            glyphs.insert(
                ch,
                Glyph {
                    ch,
                    advance: g.advance,
                    joints: graph.joints,
                    edges: graph.edges,
                },
            );
        }
        Ok(SkeletonFont { glyphs, spacing })
    }

    /// The glyph for `ch`, if the font has it.
    pub fn glyph(&self, ch: char) -> Option<&Glyph> {
        self.glyphs.get(&ch)
    }

    /// Every character the font can draw.
    pub fn chars(&self) -> impl Iterator<Item = char> + '_ {
        self.glyphs.keys().copied()
    }

    /// The characters of `text` the font lacks (newlines are fine), deduplicated.
    pub fn missing(&self, text: &str) -> Vec<char> {
        let mut out: Vec<char> = Vec::new();
        for ch in text.chars() {
            if ch != '\n' && ch != '\r' && !self.glyphs.contains_key(&ch) && !out.contains(&ch) {
                out.push(ch);
            }
        }
        out
    }
}

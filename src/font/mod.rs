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
pub(crate) mod outline;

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
    /// An outline font's own outline, closed contours flattened to line
    /// segments (font units, y down, non-zero fill); empty for the Hershey
    /// font, whose letters are their strokes.
    pub outline: Vec<[Point; 2]>,
    /// The same outline as the font draws it, its lines and quadratic or
    /// cubic Béziers (font units, y down; one closed subpath per contour):
    /// what the SVG carries along with the letter's bends. Empty for the
    /// Hershey font.
    pub curves: kurbo::BezPath,
    /// An outline font's stroke half-width at each joint (font units; the
    /// distance from the joint to the glyph's outline), one per joint; empty
    /// for the Hershey font, whose strokes are all one width.
    pub widths: Vec<f64>,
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

    /// An outline font's outline placed by `place` (font units → canvas) and
    /// bent from the glyph's joints (placed the same way) to `joints` (the
    /// same joints on the canvas, as Stage 1 left them), the way Stage 2
    /// carries it along the skeleton's bones (`stage2.bend` 1): along a bone
    /// it stretches, across it keeps its width. `reach` is the stroke's
    /// half-width and `px` the pixels a canvas unit spans on screen (the
    /// finer, the smoother the bends). Line segments, non-zero fill; empty
    /// for the Hershey font; only placed when `joints` are not this glyph's.
    pub fn bent_outline(
        &self,
        place: kurbo::Affine,
        joints: &[Point],
        reach: f64,
        px: f64,
    ) -> Vec<[Point; 2]> {
        crate::stage2::outline::bent_outline(
            &self.outline,
            &self.joints,
            &self.edges,
            place,
            joints,
            reach,
            px,
        )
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
    /// The Hershey font's glyphs (all built at once: they are a few polylines).
    glyphs: BTreeMap<char, Glyph>,
    /// An outline font's glyphs, each turned into a skeleton the first time
    /// it is asked for (shared by the clones of this font).
    lazy: Option<std::sync::Arc<LazyOutline>>,
    /// The largest distance between neighbouring joints, font units.
    pub spacing: f64,
    /// What messages call the font.
    name: String,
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
                    outline: Vec::new(),
                    curves: kurbo::BezPath::new(),
                    widths: Vec::new(),
                },
            );
        }
        Ok(SkeletonFont {
            glyphs,
            lazy: None,
            spacing,
            name: HERSHEY.to_owned(),
        })
    }

    /// The glyph for `ch`, if the font has it.
    pub fn glyph(&self, ch: char) -> Option<&Glyph> {
        match &self.lazy {
            Some(l) => l.glyph(ch, self.spacing),
            None => self.glyphs.get(&ch),
        }
    }

    /// Every character the font may draw (an outline font's: those its
    /// character map has in the repertoire Telligram asks for).
    pub fn chars(&self) -> Box<dyn Iterator<Item = char> + '_> {
        match &self.lazy {
            Some(l) => Box::new(l.glyphs.keys().copied()),
            None => Box::new(self.glyphs.keys().copied()),
        }
    }

    /// The characters of `text` the font lacks (newlines are fine), deduplicated.
    pub fn missing(&self, text: &str) -> Vec<char> {
        let mut out: Vec<char> = Vec::new();
        for ch in text.chars() {
            if ch != '\n' && ch != '\r' && self.glyph(ch).is_none() && !out.contains(&ch) {
                out.push(ch);
            }
        }
        out
    }
}

/// An outline font and the skeletons of the glyphs asked for so far.
struct LazyOutline {
    font: ab_glyph::FontVec,
    /// Font units to the letter frame's ([`outline::frame_scale`]).
    scale: f32,
    glyphs: BTreeMap<char, std::sync::OnceLock<Option<Glyph>>>,
    /// [`SkeletonFont::reference_width`], measured on first use.
    reference: std::sync::OnceLock<Option<f64>>,
}

/// The letters whose stroke half-widths give an outline font's typical one.
const REFERENCE_CHARS: &str = "noH";

impl std::fmt::Debug for LazyOutline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LazyOutline")
            .field("chars", &self.glyphs.len())
            .finish_non_exhaustive()
    }
}

impl LazyOutline {
    /// `ch`'s skeleton, built on first use; `None` when the font has no
    /// glyph for it (or one that draws nothing but is not a space).
    fn glyph(&self, ch: char, spacing: f64) -> Option<&Glyph> {
        self.glyphs
            .get(&ch)?
            .get_or_init(|| {
                let outline::GlyphOutline {
                    advance,
                    lines: segments,
                    curves,
                } = outline::glyph_outline(&self.font, ch, self.scale)?;
                let strokes = match outline::GlyphRaster::fill(&segments) {
                    Some(r) => outline::centre_lines(&r),
                    None if ch.is_whitespace() => Vec::new(),
                    None => return None,
                };
                let graph = build_joint_graph(&strokes, spacing);
                let outline: Vec<[Point; 2]> = segments
                    .iter()
                    .map(|s| s.map(|p| Point::new(f64::from(p[0]), f64::from(p[1]))))
                    .collect();
                let widths = outline::joint_widths(&graph.joints, &outline);
                Some(Glyph {
                    ch,
                    advance: f64::from(advance),
                    joints: graph.joints,
                    edges: graph.edges,
                    outline,
                    curves,
                    widths,
                })
            })
            .as_ref()
    }
}

/// The name of the built-in single-stroke skeleton font (`layout.font`'s default).
pub const HERSHEY: &str = "Hershey Simplex";

/// The outline fonts shipped in `fonts/outline/` (built by
/// `scripts/assets/build_fonts.sh` from their Debian packages): the names
/// `layout.font` accepts for them: a sans, a serif, a heavy display face, a
/// script face, then a monospaced sans and an old-style serif (the faces
/// whose lone letters Tesseract reads best, README "Fonts").
pub const SHIPPED_FONTS: [&str; 6] = [
    "DejaVu Sans",
    "Liberation Serif",
    "League Spartan Black",
    "Dancing Script",
    "DejaVu Sans Mono",
    "EB Garamond",
];

const SHIPPED_DATA: [&[u8]; 6] = [
    include_bytes!("../../fonts/outline/DejaVuSans.ttf"),
    include_bytes!("../../fonts/outline/LiberationSerif-Regular.ttf"),
    include_bytes!("../../fonts/outline/LeagueSpartan-Black.otf"),
    include_bytes!("../../fonts/outline/DancingScript-Regular.otf"),
    include_bytes!("../../fonts/outline/DejaVuSansMono.ttf"),
    include_bytes!("../../fonts/outline/EBGaramond12-Regular.otf"),
];

/// The bytes of the shipped outline font `name` (one of [`SHIPPED_FONTS`]).
pub(crate) fn shipped_font_data(name: &str) -> Option<&'static [u8]> {
    SHIPPED_FONTS
        .iter()
        .position(|n| n.eq_ignore_ascii_case(name))
        .map(|k| SHIPPED_DATA[k])
}

/// The characters an outline font is asked for: printable ASCII (what the
/// Hershey font has), then Latin-1's and Latin Extended-A's.
fn outline_chars() -> impl Iterator<Item = char> {
    (' '..='~').chain('\u{a1}'..='\u{17f}')
}

/// What [`outline_chars`] covers, for messages.
pub(crate) const OUTLINE_REPERTOIRE: &str =
    "a-z, A-Z, 0-9, space, newline, basic punctuation and the Latin-1 and Latin Extended-A characters the font has";

/// What the Hershey font covers, for messages.
pub(crate) const HERSHEY_REPERTOIRE: &str = "a-z, A-Z, 0-9, space, newline and basic punctuation";

/// Fonts already turned into skeletons, newest last: (choice, spacing bits, font).
type Cache = Vec<(String, u64, SkeletonFont)>;
static CACHE: std::sync::Mutex<Cache> = std::sync::Mutex::new(Vec::new());
/// Fonts the cache keeps.
const CACHE_LEN: usize = 8;

impl SkeletonFont {
    /// The font `choice` names (`layout.font`): [`HERSHEY`] (also `""` or
    /// `hershey`), one of [`SHIPPED_FONTS`], a path to a TTF/OTF/TTC file
    /// (`file.ttc#2` for a collection's third face), or the family name of
    /// an installed font. Outline fonts become skeletons once per choice and
    /// spacing (cached for the process).
    pub fn load(choice: &str, spacing: f64) -> Result<Self> {
        let key = choice.trim();
        if is_hershey(key) {
            return Self::embedded(spacing);
        }
        if let Ok(cache) = CACHE.lock() {
            if let Some((_, _, f)) = cache.iter().find(|(c, s, _)| c == key && *s == spacing.to_bits()) {
                return Ok(f.clone());
            }
        }
        let font = Self::load_uncached(key, spacing)?;
        if let Ok(mut cache) = CACHE.lock() {
            if cache.len() >= CACHE_LEN {
                cache.remove(0);
            }
            cache.push((key.to_owned(), spacing.to_bits(), font.clone()));
        }
        Ok(font)
    }

    /// [`SkeletonFont::load`] without the cache (for timing).
    pub fn load_uncached(choice: &str, spacing: f64) -> Result<Self> {
        let key = choice.trim();
        if is_hershey(key) {
            return Self::embedded(spacing);
        }
        let (data, index) = font_bytes(key)?;
        Self::from_outline_font(key, data, index, spacing)
    }

    /// An outline font's glyphs (printable ASCII) as skeletons
    /// ([`outline`]): `name` is what messages call the font.
    pub fn from_outline_font(name: &str, data: Vec<u8>, index: u32, spacing: f64) -> Result<Self> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::param("joint_spacing", "must be a positive number"));
        }
        let bad = |reason: String| Error::Font {
            font: name.to_owned(),
            reason,
        };
        let font = ab_glyph::FontVec::try_from_vec_and_index(data, index)
            .map_err(|e| bad(format!("not a font file this app can read ({e})")))?;
        let scale = outline::frame_scale(&font)
            .ok_or_else(|| bad("it has no usable 'H' to measure its cap height by".into()))?;
        use ab_glyph::Font as _;
        let glyphs: BTreeMap<char, std::sync::OnceLock<Option<Glyph>>> = outline_chars()
            .filter(|&ch| font.glyph_id(ch).0 != 0)
            .map(|ch| (ch, std::sync::OnceLock::new()))
            .collect();
        if !glyphs.keys().any(char::is_ascii_alphanumeric) {
            return Err(bad("it draws none of a-z, A-Z, 0-9".into()));
        }
        Ok(SkeletonFont {
            glyphs: BTreeMap::new(),
            lazy: Some(std::sync::Arc::new(LazyOutline {
                font,
                scale,
                glyphs,
                reference: std::sync::OnceLock::new(),
            })),
            spacing,
            name: name.to_owned(),
        })
    }

    /// An outline font's typical stroke half-width, font units: the median
    /// of [`Glyph::widths`] over its `n`, `o` and `H` (those it has), cached
    /// per font. `None` for the Hershey font (one width) or a font without
    /// those letters. Stage 1 draws each edge at `layout.stroke_radius` times
    /// its width over this one, raised to `layout.stroke_contrast`.
    pub fn reference_width(&self) -> Option<f64> {
        let lazy = self.lazy.as_ref()?;
        *lazy.reference.get_or_init(|| {
            let mut w: Vec<f64> = REFERENCE_CHARS
                .chars()
                .filter_map(|ch| lazy.glyph(ch, self.spacing))
                .flat_map(|g| g.widths.iter().copied())
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            w.sort_by(f64::total_cmp);
            w.get(w.len() / 2).copied()
        })
    }

    /// What messages call this font.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The characters this kind of font can draw at best, for messages.
    pub(crate) fn repertoire(&self) -> &'static str {
        if self.name == HERSHEY {
            HERSHEY_REPERTOIRE
        } else {
            OUTLINE_REPERTOIRE
        }
    }
}

/// The family names of the fonts installed on this machine (system and user
/// font folders), sorted, each once; looked up once per process.
pub fn installed_font_families() -> &'static [String] {
    static FAMILIES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    FAMILIES.get_or_init(|| {
        let mut db = fontdb::Database::new();
        db.load_system_fonts();
        let mut names: Vec<String> = db
            .faces()
            .filter_map(|f| f.families.first().map(|(n, _)| n.clone()))
            .collect();
        names.sort_by_key(|n| n.to_lowercase());
        names.dedup();
        names
    })
}

/// Whether a `layout.font` choice names the built-in Hershey font (`""`,
/// `hershey` or [`HERSHEY`], any case; trim it first).
pub fn is_hershey(choice: &str) -> bool {
    choice.is_empty() || choice.eq_ignore_ascii_case("hershey") || choice.eq_ignore_ascii_case(HERSHEY)
}

/// True when `choice` reads as a file path rather than a family name.
fn is_path(choice: &str) -> bool {
    let lower = choice.to_ascii_lowercase();
    let stem = lower.rsplit_once('#').map_or(lower.as_str(), |(a, _)| a);
    choice.contains('/')
        || choice.contains('\\')
        || [".ttf", ".otf", ".ttc", ".otc"].iter().any(|e| stem.ends_with(e))
}

/// The bytes and face index of the font `choice` names (not Hershey).
fn font_bytes(choice: &str) -> Result<(Vec<u8>, u32)> {
    let missing = |reason: String| Error::Font {
        font: choice.to_owned(),
        reason,
    };
    if let Some(data) = shipped_font_data(choice) {
        return Ok((data.to_vec(), 0));
    }
    if is_path(choice) {
        let (path, index) = match choice.rsplit_once('#') {
            Some((p, i)) if i.chars().all(|c| c.is_ascii_digit()) && !i.is_empty() => (
                p,
                i.parse::<u32>()
                    .map_err(|_| missing(format!("face index {i} is too large")))?,
            ),
            _ => (choice, 0),
        };
        let data = std::fs::read(path).map_err(|e| missing(format!("cannot read the file ({e})")))?;
        return Ok((data, index));
    }
    let mut db = fontdb::Database::new();
    db.load_system_fonts();
    let wanted = choice.to_lowercase();
    let mut best: Option<(u32, fontdb::ID)> = None;
    for face in db.faces() {
        let family = face.families.iter().any(|(f, _)| f.to_lowercase() == wanted);
        let full = face.post_script_name.to_lowercase() == wanted.replace(' ', "-")
            || face.post_script_name.to_lowercase() == wanted.replace(' ', "");
        if !(family || full) {
            continue;
        }
        // A family name picks its upright regular face where it has one.
        let rank = u32::from(face.style != fontdb::Style::Normal) * 1000
            + u32::from(face.weight.0.abs_diff(400))
            + if full { 0 } else { 1 };
        if best.is_none_or(|(r, _)| rank < r) {
            best = Some((rank, face.id));
        }
    }
    let Some((_, id)) = best else {
        return Err(missing(format!(
            "no such font is installed, and it is not a file; try {HERSHEY}, {}, a path to a .ttf/.otf/.ttc file or an installed family",
            SHIPPED_FONTS.join(", ")
        )));
    };
    db.with_face_data(id, |data, index| (data.to_vec(), index))
        .ok_or_else(|| missing("the installed file could not be read".into()))
}

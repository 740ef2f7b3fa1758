//! Glyph sources, placed in the letter's font frame (font units, y down,
//! cap top `CAP_TOP`, baseline `BASELINE`, box x in [0, advance]):
//!
//! * the project's skeleton font (Hershey Simplex polylines, already in that frame);
//! * outline fonts (TTF/OTF through `ab_glyph`), scaled so that the cap height
//!   (the top of `H`) spans [`CAP_TOP`, `BASELINE`] (21 units) with the baseline
//!   on `BASELINE`, keeping each glyph's own advance box, so x-height, ascender
//!   and descender cues survive.
//!
//! The fixed font lists for training and the held-out test are here.

use std::collections::HashMap;
use std::path::Path;

use ab_glyph::FontVec;
use serde::Deserialize;

use super::{ScorerError, CLASSES};
use crate::font::outline;
#[cfg(test)]
use crate::readability::{BASELINE, CAP_TOP};

/// A point in font units of the letter's frame.
pub(crate) type Pt = outline::Pt;

/// Training fonts, relative to the font directory (Debian: `/usr/share/fonts`).
/// Packages: fonts-dejavu-core, fonts-liberation, fonts-freefont-ttf,
/// fonts-urw-base35. No Noto font is used for training.
pub(crate) const TRAIN_FONTS: &[&str] = &[
    "truetype/dejavu/DejaVuSans.ttf",
    "truetype/dejavu/DejaVuSans-Bold.ttf",
    "truetype/dejavu/DejaVuSans-Oblique.ttf",
    "truetype/dejavu/DejaVuSans-BoldOblique.ttf",
    "truetype/dejavu/DejaVuSans-ExtraLight.ttf",
    "truetype/dejavu/DejaVuSansCondensed.ttf",
    "truetype/dejavu/DejaVuSansCondensed-Bold.ttf",
    "truetype/dejavu/DejaVuSansMono.ttf",
    "truetype/dejavu/DejaVuSansMono-Bold.ttf",
    "truetype/dejavu/DejaVuSerif.ttf",
    "truetype/dejavu/DejaVuSerif-Bold.ttf",
    "truetype/dejavu/DejaVuSerif-Italic.ttf",
    "truetype/dejavu/DejaVuSerif-BoldItalic.ttf",
    "truetype/dejavu/DejaVuSerifCondensed.ttf",
    "truetype/liberation/LiberationSans-Regular.ttf",
    "truetype/liberation/LiberationSans-Bold.ttf",
    "truetype/liberation/LiberationSans-Italic.ttf",
    "truetype/liberation/LiberationSans-BoldItalic.ttf",
    "truetype/liberation/LiberationSansNarrow-Regular.ttf",
    "truetype/liberation/LiberationSansNarrow-Bold.ttf",
    "truetype/liberation/LiberationSerif-Regular.ttf",
    "truetype/liberation/LiberationSerif-Bold.ttf",
    "truetype/liberation/LiberationSerif-Italic.ttf",
    "truetype/liberation/LiberationSerif-BoldItalic.ttf",
    "truetype/liberation/LiberationMono-Regular.ttf",
    "truetype/liberation/LiberationMono-Bold.ttf",
    "truetype/freefont/FreeSans.ttf",
    "truetype/freefont/FreeSansBold.ttf",
    "truetype/freefont/FreeSansOblique.ttf",
    "truetype/freefont/FreeSerif.ttf",
    "truetype/freefont/FreeSerifBold.ttf",
    "truetype/freefont/FreeSerifItalic.ttf",
    "truetype/freefont/FreeMono.ttf",
    "truetype/freefont/FreeMonoBold.ttf",
    "opentype/urw-base35/NimbusSans-Regular.otf",
    "opentype/urw-base35/NimbusSans-Bold.otf",
    "opentype/urw-base35/NimbusSans-Italic.otf",
    "opentype/urw-base35/NimbusSansNarrow-Regular.otf",
    "opentype/urw-base35/NimbusRoman-Regular.otf",
    "opentype/urw-base35/NimbusRoman-Bold.otf",
    "opentype/urw-base35/NimbusRoman-Italic.otf",
    "opentype/urw-base35/NimbusMonoPS-Regular.otf",
    "opentype/urw-base35/NimbusMonoPS-Bold.otf",
    "opentype/urw-base35/C059-Roman.otf",
    "opentype/urw-base35/C059-Bold.otf",
    "opentype/urw-base35/C059-Italic.otf",
    "opentype/urw-base35/P052-Roman.otf",
    "opentype/urw-base35/P052-Bold.otf",
    "opentype/urw-base35/P052-Italic.otf",
    "opentype/urw-base35/URWBookman-Light.otf",
    "opentype/urw-base35/URWBookman-Demi.otf",
    "opentype/urw-base35/URWBookman-LightItalic.otf",
    "opentype/urw-base35/URWGothic-Book.otf",
    "opentype/urw-base35/URWGothic-Demi.otf",
    "opentype/urw-base35/URWGothic-BookOblique.otf",
];

/// The shipped outline faces (`fonts/outline/`) that no Debian package of
/// [`TRAIN_FONTS`] has and the outline fonts' weights learnt
/// ([`TrainConfig::shipped_faces`](super::TrainConfig::shipped_faces)). EB
/// Garamond, shipped after those weights were trained, is not among them:
/// they read its clean glyphs 96.8 % without it.
pub(crate) const SHIPPED_EXTRA_FACES: [&str; 2] = ["League Spartan Black", "Dancing Script"];

/// The shipped outline faces, each as a glyph set named after it.
pub(crate) fn load_shipped(names: &[&str]) -> Result<Vec<GlyphSet>, ScorerError> {
    names
        .iter()
        .map(|name| {
            let data = crate::font::shipped_font_data(name)
                .ok_or_else(|| ScorerError::Font(format!("{name}: not a shipped font")))?;
            parse_outline_font(name, data.to_vec())
        })
        .collect()
}

/// The held-out family (package fonts-noto-core): Noto Sans and Noto Serif in
/// their four styles. Never used for training.
pub(crate) const HELDOUT_FONTS: &[&str] = &[
    "truetype/noto/NotoSans-Regular.ttf",
    "truetype/noto/NotoSans-Bold.ttf",
    "truetype/noto/NotoSans-Italic.ttf",
    "truetype/noto/NotoSans-BoldItalic.ttf",
    "truetype/noto/NotoSerif-Regular.ttf",
    "truetype/noto/NotoSerif-Bold.ttf",
    "truetype/noto/NotoSerif-Italic.ttf",
    "truetype/noto/NotoSerif-BoldItalic.ttf",
];

/// The default font directory (Debian).
pub(crate) const DEFAULT_FONT_DIR: &str = "/usr/share/fonts";

/// The geometry of a glyph in its font frame.
#[derive(Clone, Debug)]
pub(crate) enum Shape {
    /// Closed outline contours flattened to line segments (non-zero fill).
    Filled(Vec<[Pt; 2]>),
    /// Skeleton polylines, to be drawn as capsules of some radius.
    Strokes(Vec<Vec<Pt>>),
}

/// One character's glyph in its font frame.
#[derive(Clone, Debug)]
pub(crate) struct Glyph {
    pub(crate) ch: char,
    /// Advance width in font units: the glyph box is x in [0, advance].
    pub(crate) advance: f32,
    pub(crate) shape: Shape,
}

/// The glyphs of one font for all classes, in `CLASSES` order.
#[derive(Clone, Debug)]
pub(crate) struct GlyphSet {
    pub(crate) name: String,
    pub(crate) glyphs: Vec<Glyph>,
}

#[derive(Deserialize)]
struct SkeletonFile {
    glyphs: HashMap<String, SkeletonGlyph>,
}

#[derive(Deserialize)]
struct SkeletonGlyph {
    advance: f32,
    strokes: Vec<Vec<Pt>>,
}

/// Parses the skeleton font JSON (`{"glyphs": {"A": {"advance", "strokes"}}}`)
/// and returns the glyphs of all classes.
pub(crate) fn parse_skeleton(json: &str) -> Result<GlyphSet, ScorerError> {
    let file: SkeletonFile =
        serde_json::from_str(json).map_err(|e| ScorerError::Font(format!("skeleton font: {e}")))?;
    let mut glyphs = Vec::with_capacity(CLASSES.len());
    for ch in CLASSES.chars() {
        let g = file
            .glyphs
            .get(ch.encode_utf8(&mut [0; 4]) as &str)
            .ok_or_else(|| ScorerError::Font(format!("skeleton font has no glyph {ch:?}")))?;
        glyphs.push(Glyph {
            ch,
            advance: g.advance,
            shape: Shape::Strokes(g.strokes.clone()),
        });
    }
    Ok(GlyphSet {
        name: "skeleton".into(),
        glyphs,
    })
}

/// Loads the skeleton font from a JSON file.
pub(crate) fn load_skeleton(path: &Path) -> Result<GlyphSet, ScorerError> {
    let json =
        std::fs::read_to_string(path).map_err(|e| ScorerError::Io(format!("{}: {e}", path.display())))?;
    parse_skeleton(&json)
}

/// Loads an outline font (TTF/OTF bytes) and places all classes in the font frame.
pub(crate) fn parse_outline_font(name: &str, data: Vec<u8>) -> Result<GlyphSet, ScorerError> {
    let font = FontVec::try_from_vec(data).map_err(|e| ScorerError::Font(format!("{name}: {e}")))?;
    let s = outline::frame_scale(&font)
        .ok_or_else(|| ScorerError::Font(format!("{name}: no usable 'H' for the cap height")))?;
    let mut glyphs = Vec::with_capacity(CLASSES.len());
    for ch in CLASSES.chars() {
        let (advance, lines) = outline::glyph_segments(&font, ch, s)
            .ok_or_else(|| ScorerError::Font(format!("{name}: no glyph for {ch:?}")))?;
        if lines.is_empty() {
            return Err(ScorerError::Font(format!("{name}: empty outline for {ch:?}")));
        }
        glyphs.push(Glyph {
            ch,
            advance,
            shape: Shape::Filled(lines),
        });
    }
    Ok(GlyphSet {
        name: name.to_string(),
        glyphs,
    })
}

/// Loads the fonts `rel_paths` (relative to `font_dir`).
pub(crate) fn load_fonts(font_dir: &Path, rel_paths: &[&str]) -> Result<Vec<GlyphSet>, ScorerError> {
    rel_paths
        .iter()
        .map(|rel| {
            let path = font_dir.join(rel);
            let data =
                std::fs::read(&path).map_err(|e| ScorerError::Io(format!("{}: {e}", path.display())))?;
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            parse_outline_font(&name, data)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skeleton_font_has_all_classes() {
        let set = load_skeleton(Path::new(super::super::DEFAULT_SKELETON_FONT)).expect("skeleton");
        assert_eq!(set.glyphs.len(), CLASSES.len());
        assert!(parse_skeleton("{").is_err());
        assert!(parse_skeleton(r#"{"glyphs": {}}"#).is_err());
    }

    #[test]
    fn outline_font_is_placed_in_the_frame() {
        let sets = load_fonts(Path::new(DEFAULT_FONT_DIR), &HELDOUT_FONTS[..1]).expect("noto");
        let g = &sets[0].glyphs[CLASSES.find('H').unwrap_or(0)];
        let Shape::Filled(lines) = &g.shape else {
            panic!("not filled")
        };
        let ys = lines.iter().flat_map(|l| [l[0][1], l[1][1]]);
        let (lo, hi) = ys.fold((f32::MAX, f32::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
        assert!(
            (lo - CAP_TOP).abs() < 1e-3 && (hi - BASELINE).abs() < 1e-3,
            "{lo} {hi}"
        );
        assert!(parse_outline_font("junk", vec![1, 2, 3]).is_err());
    }
}

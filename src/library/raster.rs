//! Rasterising silhouettes: SVG (library icons or a user's file) through
//! resvg, PNG through `image`; holes filled from the border; the shape's box
//! fitted into the square canvas with a margin; optional augmentation.

use std::path::PathBuf;

use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg;

use super::{Library, PromptMatch, Record};
use crate::error::{Error, Result};
use crate::run::Silhouette;

/// A square soft mask in [0, 1], row-major, `size × size`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    /// Side in pixels.
    pub size: usize,
    /// The values, row-major.
    pub data: Vec<f32>,
}

impl Mask {
    /// An empty (all 0) mask of side `size`.
    pub fn new(size: usize) -> Self {
        Mask {
            size,
            data: vec![0.0; size * size],
        }
    }

    /// Fraction of pixels above one half.
    pub fn coverage(&self) -> f64 {
        self.data.iter().filter(|v| **v > 0.5).count() as f64 / self.data.len().max(1) as f64
    }

    /// Intersection over union of the two masks thresholded at one half.
    pub fn iou(&self, other: &Mask) -> f64 {
        let (mut i, mut u) = (0usize, 0usize);
        for (a, b) in self.data.iter().zip(&other.data) {
            let (a, b) = (*a > 0.5, *b > 0.5);
            i += usize::from(a && b);
            u += usize::from(a || b);
        }
        if u == 0 {
            0.0
        } else {
            i as f64 / u as f64
        }
    }

    /// Bounding box of pixels above one half: (x0, y0, x1, y1) inclusive.
    pub fn ink_box(&self) -> Option<(usize, usize, usize, usize)> {
        let n = self.size;
        let mut b: Option<(usize, usize, usize, usize)> = None;
        for y in 0..n {
            for x in 0..n {
                if self.data[y * n + x] > 0.5 {
                    b = Some(match b {
                        None => (x, y, x, y),
                        Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
                    });
                }
            }
        }
        b
    }
}

/// A small change of a silhouette: shift (fraction of the side), scale, mirror.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Augment {
    /// Shift right, fraction of the side.
    pub dx: f64,
    /// Shift down, fraction of the side.
    pub dy: f64,
    /// Scale factor on the fitted size.
    pub scale: f64,
    /// Mirror left to right.
    pub flip: bool,
}

impl Augment {
    /// No change.
    pub const IDENTITY: Augment = Augment {
        dx: 0.0,
        dy: 0.0,
        scale: 1.0,
        flip: false,
    };
}

/// Where a prompt's silhouettes come from.
#[derive(Clone, Debug, PartialEq)]
pub enum SilhouetteSource {
    /// Library entries for a prompt.
    Library(PromptMatch),
    /// A user's SVG or PNG file standing in for a prompt.
    File(PathBuf),
}

impl SilhouetteSource {
    /// A typed prompt: a name ending in `.svg`/`.png` is that file, else a
    /// library prompt (see [`Silhouette::from_typed`]).
    pub fn from_prompt(lib: &Library, prompt: &str) -> Result<Self> {
        Self::from_silhouette(lib, &Silhouette::from_typed(prompt))
    }

    /// A run's silhouette: the library's entries for a prompt, or the file.
    pub fn from_silhouette(lib: &Library, s: &Silhouette) -> Result<Self> {
        match s {
            Silhouette::File(p) => Ok(SilhouetteSource::File(p.clone())),
            Silhouette::Prompt(p) => Ok(SilhouetteSource::Library(lib.resolve(p)?)),
        }
    }

    /// The same source without the library entries whose [`Record::id`] is in
    /// `exclude`. Switching off every entry is an error; a file is never
    /// excluded.
    pub fn excluding(&self, lib: &Library, exclude: &[String]) -> Result<Self> {
        let SilhouetteSource::Library(m) = self else {
            return Ok(self.clone());
        };
        let entries: Vec<usize> = m
            .entries
            .iter()
            .copied()
            .filter(|&i| lib.records().get(i).is_some_and(|r| !exclude.contains(&r.id())))
            .collect();
        if entries.is_empty() {
            return Err(Error::param(
                "prior.exclude",
                format!(
                    "switches off every silhouette of '{}'; keep at least one",
                    m.prompt
                ),
            ));
        }
        Ok(SilhouetteSource::Library(PromptMatch { entries, ..m.clone() }))
    }

    /// A short label for reports.
    pub fn label(&self) -> String {
        match self {
            SilhouetteSource::Library(m) => m.prompt.clone(),
            SilhouetteSource::File(p) => p.display().to_string(),
        }
    }

    /// The base silhouettes (no augmentation) at `size`, at most `max` of them.
    pub fn rasterise(&self, lib: &Library, size: usize, margin: f64, max: usize) -> Result<Vec<Mask>> {
        self.rasterise_augmented(lib, size, margin, max, &[Augment::IDENTITY])
    }

    /// Every base silhouette under every augmentation.
    pub fn rasterise_augmented(
        &self,
        lib: &Library,
        size: usize,
        margin: f64,
        max: usize,
        augments: &[Augment],
    ) -> Result<Vec<Mask>> {
        let mut out = Vec::new();
        match self {
            SilhouetteSource::Library(m) => {
                for &i in m.entries.iter().take(max.max(1)) {
                    let svg = record_svg(&lib.records()[i]);
                    let tree = parse_svg(&svg, || lib.records()[i].name.clone())?;
                    for a in augments {
                        out.push(render_tree(&tree, size, margin, *a));
                    }
                }
            }
            SilhouetteSource::File(path) => {
                let bad = |reason: String| Error::Silhouette {
                    path: path.clone(),
                    reason,
                };
                let bytes = crate::limits::read_capped(path, crate::limits::MAX_SILHOUETTE_BYTES, "the file")
                    .map_err(|e| bad(crate::error::one_line(&e)))?;
                // Decoded or parsed once, drawn under every augmentation.
                let shape = if bytes.starts_with(b"\x89PNG") {
                    UserShape::Png(PngInk::new(&decode_png(&bytes).map_err(bad)?))
                } else {
                    let text = std::str::from_utf8(&bytes)
                        .map_err(|_| bad("neither a PNG nor a UTF-8 SVG file".into()))?;
                    UserShape::Svg(Box::new(parse_user_svg(text).map_err(bad)?))
                };
                for a in augments {
                    let m = match &shape {
                        UserShape::Png(img) => png_mask(img, size, margin, *a),
                        UserShape::Svg(tree) => render_tree(tree, size, margin, *a),
                    };
                    if m.coverage() == 0.0 {
                        return Err(bad("the image has no shape (nothing dark or opaque)".into()));
                    }
                    out.push(m);
                }
            }
        }
        Ok(out)
    }
}

/// The SVG document of a library icon, ink in black.
pub fn record_svg(r: &Record) -> String {
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}">{body}</svg>"#,
        w = r.width,
        h = r.height,
        body = r.body.replace("currentColor", "#000")
    )
}

fn parse_svg(svg: &str, name: impl Fn() -> String) -> Result<usvg::Tree> {
    usvg::Tree::from_str(svg, &usvg::Options::default())
        .map_err(|e| Error::Other(format!("silhouette {}: {e}", name())))
}

/// The transform fitting box (x, y, w, h) into the canvas with a margin, augmented.
fn fit_transform(bx: (f64, f64, f64, f64), size: usize, margin: f64, a: Augment) -> Transform {
    let (x, y, w, h) = bx;
    let n = size as f64;
    let avail = n * (1.0 - 2.0 * margin);
    let s = avail / w.max(h).max(1e-9) * a.scale;
    let (cx, cy) = (x + w / 2.0, y + h / 2.0);
    let fx = if a.flip { -1.0 } else { 1.0 };
    let tx = n / 2.0 + a.dx * n - fx * s * cx;
    let ty = n / 2.0 + a.dy * n - s * cy;
    Transform::from_row((fx * s) as f32, 0.0, 0.0, s as f32, tx as f32, ty as f32)
}

fn render_tree(tree: &usvg::Tree, size: usize, margin: f64, a: Augment) -> Mask {
    let mut mask = Mask::new(size);
    let Some(r) = tree.root().abs_bounding_box() else {
        return mask;
    };
    let bx = (r.x() as f64, r.y() as f64, r.width() as f64, r.height() as f64);
    let Some(mut pm) = Pixmap::new(size as u32, size as u32) else {
        return mask;
    };
    resvg::render(tree, fit_transform(bx, size, margin, a), &mut pm.as_mut());
    for (d, px) in mask.data.iter_mut().zip(pm.pixels()) {
        *d = px.alpha() as f32 / 255.0;
    }
    fill_holes(&mut mask);
    mask
}

/// The most pixels a user's PNG may decode to (a 6000×4000 photo fits).
pub(crate) const MAX_PNG_PIXELS: u64 = 25_000_000;
/// The most elements a user's SVG may hold, before and after `<use>` is expanded.
pub(crate) const MAX_SVG_ELEMENTS: usize = 20_000;

/// A user's silhouette file, decoded.
enum UserShape {
    Png(PngInk),
    Svg(Box<usvg::Tree>),
}

/// Decodes a PNG after checking its size in its header: a small file can
/// declare a huge image.
fn decode_png(bytes: &[u8]) -> std::result::Result<image::RgbaImage, String> {
    let reader = || image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png);
    let (w, h) = reader()
        .into_dimensions()
        .map_err(|e| format!("not a readable PNG: {e}"))?;
    if w == 0 || h == 0 {
        return Err("the image is empty".into());
    }
    if u64::from(w) * u64::from(h) > MAX_PNG_PIXELS {
        return Err(format!(
            "the image is {w}×{h} pixels, more than the limit of {} megapixels; scale it down",
            MAX_PNG_PIXELS / 1_000_000
        ));
    }
    let img = reader()
        .decode()
        .map_err(|e| format!("not a readable PNG: {e}"))?;
    Ok(img.to_rgba8())
}

/// Parses a user's SVG, refusing one with more than [`MAX_SVG_ELEMENTS`]
/// elements (counted in the text first, so a huge one is not even parsed).
fn parse_user_svg(text: &str) -> std::result::Result<usvg::Tree, String> {
    let too_many = |n: usize| {
        format!("the SVG has {n} elements or more, more than the limit of {MAX_SVG_ELEMENTS}; simplify it")
    };
    let tags = text
        .as_bytes()
        .windows(2)
        .filter(|w| w[0] == b'<' && w[1].is_ascii_alphabetic())
        .count();
    if tags > MAX_SVG_ELEMENTS {
        return Err(too_many(tags));
    }
    let tree =
        usvg::Tree::from_str(text, &usvg::Options::default()).map_err(|e| format!("not a valid SVG: {e}"))?;
    let nodes = count_nodes(tree.root());
    if nodes > MAX_SVG_ELEMENTS {
        return Err(too_many(nodes));
    }
    Ok(tree)
}

/// The nodes of a group and below.
fn count_nodes(g: &usvg::Group) -> usize {
    g.children()
        .iter()
        .map(|n| match n {
            usvg::Node::Group(g) => 1 + count_nodes(g),
            _ => 1,
        })
        .sum()
}

/// A decoded PNG's ink (its alpha where it has transparency, else its
/// darkness) and the box of its inked pixels, found once for every augmentation.
struct PngInk {
    w: u32,
    h: u32,
    ink: Vec<f32>,
    /// x0, y0, x1, y1 (inclusive); `None`: nothing inked.
    bounds: Option<(u32, u32, u32, u32)>,
}

impl PngInk {
    fn new(rgba: &image::RgbaImage) -> Self {
        let (w, h) = rgba.dimensions();
        let has_alpha = rgba.pixels().any(|p| p[3] < 250);
        let ink: Vec<f32> = rgba
            .pixels()
            .map(|p| {
                if has_alpha {
                    p[3] as f32 / 255.0
                } else {
                    let l = (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32) / 255.0;
                    1.0 - l
                }
            })
            .collect();
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
        for y in 0..h {
            for x in 0..w {
                if ink[(y * w + x) as usize] > 0.5 {
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x);
                    y1 = y1.max(y);
                }
            }
        }
        let bounds = (x0 != u32::MAX).then_some((x0, y0, x1, y1));
        PngInk { w, h, ink, bounds }
    }
}

/// A PNG's shape: its alpha where it has transparency, else its dark pixels.
fn png_mask(img: &PngInk, size: usize, margin: f64, a: Augment) -> Mask {
    let (w, h) = (img.w, img.h);
    let ink = |x: u32, y: u32| img.ink[(y as usize) * (w as usize) + x as usize];
    let (x0, y0, x1, y1) = img.bounds.unwrap_or((u32::MAX, 0, 0, 0));
    let mut mask = Mask::new(size);
    if x0 == u32::MAX {
        return mask;
    }
    let bx = (x0 as f64, y0 as f64, (x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64);
    let t = fit_transform(bx, size, margin, a);
    let Some(inv) = t.invert() else {
        return mask;
    };
    // Nearest-neighbour sampling with 2×2 supersampling per canvas pixel.
    for py in 0..size {
        for px in 0..size {
            let mut acc = 0.0;
            for (ox, oy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                let mut p = resvg::tiny_skia::Point::from_xy(px as f32 + ox, py as f32 + oy);
                inv.map_points(std::slice::from_mut(&mut p));
                let (sx, sy) = (p.x.floor(), p.y.floor());
                if sx >= 0.0 && sy >= 0.0 && (sx as u32) < w && (sy as u32) < h {
                    acc += ink(sx as u32, sy as u32);
                }
            }
            mask.data[py * size + px] = acc / 4.0;
        }
    }
    fill_holes(&mut mask);
    mask
}

/// Fills every background region (value ≤ 0.5) that the image border cannot
/// reach through background, 4-connected (the engine's one hole fill,
/// `flood::fill_holes`, on a grey mask: a hole becomes 1).
pub fn fill_holes(mask: &mut Mask) {
    let n = mask.size;
    let ink: Vec<bool> = mask.data.iter().map(|&v| v > 0.5 || v.is_nan()).collect();
    let filled = crate::flood::fill_holes(&ink, n, n);
    for ((v, &was), &now) in mask.data.iter_mut().zip(&ink).zip(&filled) {
        if now && !was {
            *v = 1.0;
        }
    }
}

/// Deterministic augmentations: the identity first, then `n − 1` drawn from `seed`.
pub fn augmentations(n: usize, max_shift: f64, max_scale: f64, flip: bool, seed: u64) -> Vec<Augment> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = vec![Augment::IDENTITY];
    for i in 1..n {
        out.push(Augment {
            dx: rng.gen_range(-max_shift..=max_shift),
            dy: rng.gen_range(-max_shift..=max_shift),
            scale: 1.0 + rng.gen_range(-max_scale..=max_scale),
            flip: flip && i % 2 == 1,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_hole_is_filled() {
        let n = 32;
        let mut m = Mask::new(n);
        for y in 0..n {
            for x in 0..n {
                let d = ((x as f64 - 15.5).powi(2) + (y as f64 - 15.5).powi(2)).sqrt();
                if (8.0..11.0).contains(&d) {
                    m.data[y * n + x] = 1.0;
                }
            }
        }
        fill_holes(&mut m);
        assert_eq!(m.data[16 * n + 16], 1.0);
        assert_eq!(m.data[0], 0.0);
    }
}

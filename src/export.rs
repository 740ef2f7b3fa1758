//! Every file a job or the app writes: `calligram.svg` (vector paths, no
//! raster), `calligram.png` (the same paths filled with tiny-skia), one crop
//! per letter in `letters/NNN_C.png`, mask PNGs (`occupancy.png`) and JSON
//! (reports).

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use resvg::tiny_skia::{self, FillRule, Paint, PathBuilder, Pixmap, Transform};

use crate::error::{Error, Result};
use crate::params::{parse_color, ExportParams, MAX_OUTPUT_SIZE};
use crate::realize::Calligram;
use crate::scorer::crop::ink_square;

use crate::stage2::raster::PixRect;

/// Telligram's one palette of distinct colours (sRGB): the letters of a
/// `color_per_letter` export, the app's letters on its canvas and its loss
/// curves, so a letter has the same colour on screen and in the file.
pub(crate) const PALETTE: [[u8; 3]; 10] = [
    [0x1f, 0x77, 0xb4],
    [0xd6, 0x27, 0x28],
    [0x2c, 0xa0, 0x2c],
    [0xff, 0x7f, 0x0e],
    [0x94, 0x67, 0xbd],
    [0x8c, 0x56, 0x4b],
    [0xe3, 0x77, 0xc2],
    [0x17, 0xbe, 0xcf],
    [0xbc, 0xbd, 0x22],
    [0x44, 0x44, 0x44],
];

/// The palette's colour `k`, from the start again past its end.
pub fn palette_color(k: usize) -> [u8; 3] {
    PALETTE[k % PALETTE.len()]
}

/// The ink colour of letter `k`.
pub(crate) fn letter_color(export: &ExportParams, k: usize) -> [u8; 3] {
    if export.color_per_letter {
        palette_color(k)
    } else {
        parse_color(&export.color).unwrap_or([0x11, 0x11, 0x11])
    }
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A file-name-safe form of a character: itself when alphanumeric, else its code point.
pub(crate) fn char_slug(ch: char) -> String {
    if ch.is_ascii_alphanumeric() {
        ch.to_string()
    } else {
        format!("U{:04X}", ch as u32)
    }
}

/// The calligram as an SVG document in output pixels.
pub fn svg(c: &Calligram, export: &ExportParams, title: &str) -> String {
    let s = c.size;
    let mut out = String::new();
    let _ = writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{s}" height="{s}" viewBox="0 0 {s} {s}">"#
    );
    let _ = writeln!(out, "<title>{}</title>", xml_escape(title));
    if !export.transparent {
        let _ = writeln!(
            out,
            r##"<rect x="0" y="0" width="{s}" height="{s}" fill="#ffffff"/>"##
        );
    }
    let clips = !c.output.occupied_path.is_empty();
    if clips {
        // The occupancy's outline: letters drawn from their font's curves
        // past its edge are clipped to it, as their glyphs are.
        let _ = writeln!(
            out,
            r#"<defs><clipPath id="occupancy"><path d="{}"/></clipPath></defs>"#,
            c.output.occupied_path
        );
    }
    let _ = writeln!(out, r#"<g fill-rule="nonzero" stroke="none">"#);
    for (k, l) in c.output.letters.iter().enumerate() {
        if l.path.is_empty() {
            continue;
        }
        let clip = if l.clipped && clips {
            r#" clip-path="url(#occupancy)""#
        } else {
            ""
        };
        let _ = writeln!(
            out,
            r#"<path id="letter-{k:03}-{}" fill="{}"{clip} d="{}"/>"#,
            char_slug(l.ch),
            hex(letter_color(export, k)),
            l.path
        );
    }
    out.push_str("</g>\n</svg>\n");
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A letter's SVG path data (what the SVG holds) as a tiny-skia path, so the
/// PNG is drawn from the very curves the SVG has.
fn letter_path(d: &str) -> Option<tiny_skia::Path> {
    let bez = kurbo::BezPath::from_svg(d).ok()?;
    let mut pb = PathBuilder::new();
    for el in bez.elements() {
        match *el {
            kurbo::PathEl::MoveTo(p) => pb.move_to(p.x as f32, p.y as f32),
            kurbo::PathEl::LineTo(p) => pb.line_to(p.x as f32, p.y as f32),
            kurbo::PathEl::QuadTo(a, b) => pb.quad_to(a.x as f32, a.y as f32, b.x as f32, b.y as f32),
            kurbo::PathEl::CurveTo(a, b, c) => pb.cubic_to(
                a.x as f32, a.y as f32, b.x as f32, b.y as f32, c.x as f32, c.y as f32,
            ),
            kurbo::PathEl::ClosePath => pb.close(),
        }
    }
    pb.finish()
}

/// Renders the calligram at `size` pixels (long side) with tiny-skia.
pub fn render_png(c: &Calligram, export: &ExportParams, size: usize) -> Result<Pixmap> {
    if size == 0 || size > MAX_OUTPUT_SIZE {
        return Err(Error::param(
            "export.png_size",
            format!("must be between 1 and {MAX_OUTPUT_SIZE} pixels, got {size}"),
        ));
    }
    let mut pm = Pixmap::new(size as u32, size as u32)
        .ok_or_else(|| Error::Other("cannot allocate the PNG".into()))?;
    if !export.transparent {
        pm.fill(tiny_skia::Color::WHITE);
    }
    let scale = size as f32 / c.size as f32;
    let t = Transform::from_scale(scale, scale);
    // The occupancy's outline as a mask, for the letters the SVG clips to it.
    let clip = letter_path(&c.output.occupied_path).and_then(|path| {
        let mut mask = tiny_skia::Mask::new(size as u32, size as u32)?;
        mask.fill_path(&path, FillRule::Winding, true, t);
        Some(mask)
    });
    for (k, l) in c.output.letters.iter().enumerate() {
        let Some(path) = letter_path(&l.path) else {
            continue;
        };
        let [r, g, b] = letter_color(export, k);
        let mut paint = Paint::default();
        paint.set_color_rgba8(r, g, b, 255);
        paint.anti_alias = true;
        let mask = if l.clipped { clip.as_ref() } else { None };
        pm.fill_path(&path, &paint, FillRule::Winding, t, mask);
    }
    Ok(pm)
}

/// One crop per letter, dark on white: the glyph upright as it stands in the
/// calligram, cropped to its ink and centred in a square with the margin of
/// the scorer's crop (`ink_square`) — what a reader and any OCR see, and
/// exactly what the readability scorer judges.
pub fn letter_crops(c: &Calligram) -> Vec<(String, image::GrayImage)> {
    c.output
        .letters
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let g = &l.glyph;
            let mut bounds = PixRect::default();
            for (x, y) in g.pixels() {
                bounds.include(x, y);
            }
            let (centre, side) = ink_square(
                bounds.x0 as f64,
                bounds.y0 as f64,
                bounds.x1 as f64,
                bounds.y1 as f64,
            );
            let side = (side.ceil() as usize).max(8);
            let x0 = centre.x - side as f64 / 2.0;
            let y0 = centre.y - side as f64 / 2.0;
            let mut img = image::GrayImage::from_pixel(side as u32, side as u32, image::Luma([255]));
            for (x, y) in g.pixels() {
                let (px, py) = ((x as f64 - x0).floor(), (y as f64 - y0).floor());
                if px >= 0.0 && py >= 0.0 && (px as usize) < side && (py as usize) < side {
                    img.put_pixel(px as u32, py as u32, image::Luma([17]));
                }
            }
            (format!("{k:03}_{}.png", char_slug(l.ch)), img)
        })
        .collect()
}

/// Writes what a job writes of a calligram into `dir`: `calligram.svg`,
/// `calligram.png` (`export.png_size`), `letters/` and `occupancy.png` (the
/// occupied pixels Stage 2 started from). The app writes the same files one
/// at a time where the user chooses ([`write_svg`], [`write_png`],
/// [`write_letter_crops`]).
pub(crate) fn write_all(c: &Calligram, export: &ExportParams, title: &str, dir: &Path) -> Result<()> {
    write_svg(c, export, title, &dir.join("calligram.svg"))?;
    write_png(c, export, &dir.join("calligram.png"))?;
    write_letter_crops(c, &dir.join("letters"))?;
    write_mask_png(&dir.join("occupancy.png"), &c.output.occupied, c.size, c.size)
}

/// Writes the calligram's SVG document ([`svg`]) to `path`.
pub fn write_svg(c: &Calligram, export: &ExportParams, title: &str, path: &Path) -> Result<()> {
    std::fs::write(path, svg(c, export, title)).map_err(|e| Error::write(path, e))
}

/// Writes the calligram as a PNG of `export.png_size` pixels ([`render_png`]) to `path`.
pub fn write_png(c: &Calligram, export: &ExportParams, path: &Path) -> Result<()> {
    render_png(c, export, export.png_size)?
        .save_png(path)
        .map_err(|e| Error::write(path, e))
}

/// Writes every letter crop ([`letter_crops`]) into the folder `dir`, made if need be.
pub fn write_letter_crops(c: &Calligram, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::OutputFolder {
        what: "create",
        path: dir.to_owned(),
        source,
    })?;
    for (name, img) in letter_crops(c) {
        let p = dir.join(name);
        img.save(&p).map_err(|e| Error::write(&p, e))?;
    }
    Ok(())
}

/// Parses an SVG document with usvg (what resvg renders from): a check that an
/// exported file is well-formed.
pub fn parse_svg(svg: &str) -> Result<resvg::usvg::Tree> {
    resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default())
        .map_err(|e| Error::Other(format!("not a valid SVG: {e}")))
}

/// Writes a binary mask (`width`·`height`, row-major) as a PNG, ink black on white.
pub(crate) fn write_mask_png(path: &Path, mask: &[bool], width: usize, height: usize) -> Result<()> {
    let px: Vec<u8> = mask.iter().map(|&ink| if ink { 0 } else { 255 }).collect();
    let img = image::GrayImage::from_raw(width as u32, height as u32, px)
        .ok_or_else(|| Error::Other("mask size mismatch".into()))?;
    img.save(path).map_err(|e| Error::write(path, e))
}

/// Writes a value as pretty JSON.
pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Other(e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
}

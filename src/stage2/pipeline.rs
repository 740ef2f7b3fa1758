//! [`realize`]: the Stage 2 steps in order, plus input checks and fallbacks.

use crate::params::Crossings;
use crate::readability::{FontFrame, Readability};

use super::check::check_input;
use super::config::Stage2Config;
use super::fit::{self, FitParams};
use crate::error::Stage2Error;
use kurbo::{Affine, BezPath, Point, Shape, Vec2};

use super::fill::{self, GapRule, Skeleton};
use super::geom::bounds;
use super::hull;
use super::outline;
use super::radius::{self, Query, Region};
use super::raster::{skeleton_mask, skeleton_mask_radii, BoxMask, PixRect};
use super::regions::{assign_regions, Segment};
use super::voronoi::protection_band;
use super::work::Work;
use super::{contour, fallback, LetterInput, LetterOutput, Stage2Input, Stage2Output};

/// Per-call constants, in output pixels.
struct Ctx<'a> {
    config: &'a Stage2Config,
    w: usize,
    h: usize,
    image: PixRect,
    /// Output long side / `config.reference_size`.
    scale: f64,
    min_radius: f64,
    occupied: Vec<bool>,
}

/// Runs Stage 2. Errors only for unusable input (a config is valid once
/// made); per-letter trouble (no support, collapsed skeleton, erased glyph)
/// is repaired and reported in that letter's `warnings`.
pub fn realize(
    input: &Stage2Input,
    config: &Stage2Config,
    scorer: &dyn Readability,
) -> Result<Stage2Output, Stage2Error> {
    let segs = check_input(input)?;
    let (w, h) = (input.width, input.height);
    let scale = w.max(h) as f64 / f64::from(config.reference_size);
    let ctx = Ctx {
        config,
        w,
        h,
        image: PixRect::full(w, h),
        scale,
        min_radius: (f64::from(config.min_radius) * scale).max(0.75),
        occupied: super::occupied(&input.occupancy),
    };
    // Steps 1–2: support, hull, fit.
    let supports: Vec<BoxMask> = input
        .letters
        .iter()
        .zip(&segs)
        .map(|(l, s)| letter_support(l, s, &ctx))
        .collect();
    // The size a letter with no support is drawn at: the others' median
    // (every letter's where none has support).
    let supported = input.letters.iter().zip(&supports).filter(|(_, s)| s.area() > 0);
    let typical = match median_scale(supported.map(|(l, _)| l)) {
        s if s > 0.0 => s,
        _ => median_scale(input.letters.iter()),
    };
    let mut work: Vec<Work> = input
        .letters
        .iter()
        .zip(segs)
        .zip(supports)
        .map(|((l, s), support)| prepare_letter(l, s, support, typical, &ctx))
        .collect();
    set_lost_apart(&mut work, w);
    // Step 3: regions.
    let segments: Vec<Segment> = work
        .iter()
        .enumerate()
        .filter(|(_, l)| !l.lost)
        .flat_map(|(k, l)| {
            l.segs.iter().map(move |&[i, j]| Segment {
                a: l.joints[i],
                b: l.joints[j],
                letter: k as u32,
            })
        })
        .collect();
    let (labels, dist) = assign_regions(&segments, w, h, &ctx.occupied);
    // Step 4: protection band.
    let site_spacing = f64::from(config.site_spacing) * scale;
    let band_width = f64::from(config.band_width) * scale;
    let mut band = protection_band(&segments, site_spacing, band_width, w, h);
    add_seam(&mut band, &labels, w, h);
    for (b, &o) in band.iter_mut().zip(&ctx.occupied) {
        *b &= o;
    }
    // Steps 5–6: glyphs and their paths.
    let regions = RegionMaps {
        labels: &labels,
        dist: &dist,
        band: &band,
    };
    let mut letters = realise_glyphs(input, work, &regions, scorer, &ctx);
    let stats = word_stats(&mut letters, &ctx.occupied);
    // The clip of the letters drawn from their font's curves past M's edge.
    let occupied_path = if letters.iter().any(|l| l.clipped) {
        let m = BoxMask {
            x0: 0,
            y0: 0,
            width: w,
            height: h,
            ink: ctx.occupied.clone(),
        };
        contour::bez_svg(&contour::curves(&trace(&m)))
    } else {
        String::new()
    };
    Ok(Stage2Output {
        width: w,
        height: h,
        occupied_path,
        occupied: ctx.occupied,
        labels,
        band,
        letters,
        occupied_area: stats.0,
        max_region_ratio: stats.1,
        region_variance: stats.2,
    })
}

/// Step 1's support of a letter: α_k > 0.5 on occupied pixels (its
/// capsules there when it brings no α_k).
fn letter_support(letter: &LetterInput, segs: &[[usize; 2]], ctx: &Ctx<'_>) -> BoxMask {
    let w = ctx.w;
    if letter.support.is_empty() {
        let stroke = f64::from(letter.stroke_radius).max(ctx.min_radius);
        let m = skeleton_mask_radii(&letter.joints, segs, stroke, &letter.radii, ctx.image);
        masked(&m, |x, y| ctx.occupied[y * w + x])
    } else {
        support_mask(&letter.support, &ctx.occupied, w, ctx.h)
    }
}

/// Steps 1–2 for one letter, its `support` made: hull Π_k, fitted skeleton
/// and frame. `typical` is the size (px per font unit) a letter with no
/// support is drawn at.
fn prepare_letter(
    letter: &LetterInput,
    segs: Vec<[usize; 2]>,
    mut support: BoxMask,
    typical: f64,
    ctx: &Ctx<'_>,
) -> Work {
    let (config, w) = (ctx.config, ctx.w);
    let stroke = f64::from(letter.stroke_radius).max(ctx.min_radius);
    let mut template = letter.template.clone();
    let mut template_frame = letter.frame.to_pixels;
    let mut warnings = Vec::new();
    let unsupported = support.area() == 0;
    // Stage 1 left it outside the figure (a pinned letter stays as pinned).
    let lost = unsupported && !letter.pinned;
    if lost {
        warnings.push(
            "no support in the occupancy (Stage 1 left it outside the figure); drawn whole, upright, inside the image"
                .to_string(),
        );
        // Its pose (stretched, squashed) shaped nothing: it is drawn as its
        // font draws it, upright at the word's size, where it lay.
        if let Some(upright) = upright_frame(&template, template_frame, typical, (w, ctx.h)) {
            let to_upright = upright * template_frame.inverse();
            template.iter_mut().for_each(|p| *p = to_upright * *p);
            template_frame = upright;
        }
    } else if unsupported {
        warnings.push("no support in the occupancy; the template's capsules stand in".to_string());
    }
    if unsupported {
        support = skeleton_mask_radii(&template, &segs, stroke, &letter.radii, ctx.image);
    }
    let hull_pts = if support.area() > 0 {
        hull::pixel_hull(support.row_extents())
    } else {
        hull::convex_hull(&template)
    };
    let params = FitParams {
        iterations: config.fit_iterations,
        step: f64::from(config.fit_step),
        smoothing: f64::from(config.fit_smoothing),
        max_scale: f64::from(config.max_fit_scale),
        max_shift: f64::from(config.max_joint_shift) * stroke,
    };
    // A lost letter is drawn as placed: a fit to its capsules cut at the
    // image's edge would squash it.
    let (mut joints, mut affine) = if letter.pinned || lost {
        (template.clone(), Affine::IDENTITY)
    } else {
        fit_letter(
            &template,
            &segs,
            &letter.radii,
            &support,
            &hull_pts,
            stroke,
            ctx.image,
            &params,
        )
    };
    let mut rest = joints.clone();
    let bend = f64::from(config.bend);
    // A letter with no support keeps no bends: they were drawn nowhere in
    // the figure (Stage 1 pushed it out, often far past the canvas).
    if !letter.pinned && !lost && bend > 0.0 && letter.joints.len() == joints.len() {
        // Towards Stage 1's bent skeleton (the support was drawn from it).
        for (j, &bent) in joints.iter_mut().zip(&letter.joints) {
            *j = j.lerp(bent, bend);
        }
    }
    // The drawn stroke (a shift below leaves the frame's scale as it is).
    let drawn = sized_stroke(stroke, affine * template_frame, config).max(ctx.min_radius);
    // A letter outside the figure is drawn whole (its skeleton's strokes),
    // half a stroke inside the image's edge; one with support stays where
    // Stage 1 put it unless its middle left the image.
    let shift = if lost {
        bounds(&joints).and_then(|r| box_into_image(r.inflate(drawn, drawn), 0.5 * drawn, w, ctx.h))
    } else {
        let shift = centre_into_image(&joints, w, ctx.h);
        if shift.is_some() {
            warnings.push("the letter lay outside the image; moved inside".to_string());
        }
        shift
    };
    if let Some(shift) = shift {
        joints.iter_mut().for_each(|p| *p += shift);
        rest.iter_mut().for_each(|p| *p += shift);
        affine = Affine::translate(shift) * affine;
    }
    let frame = affine * template_frame;
    Work {
        segs,
        template,
        joints,
        rest,
        frame,
        template_frame,
        hull: hull_pts,
        stroke: drawn,
        lost,
        warnings,
    }
}

/// Smallest and largest factor [`size_weight`] gives.
const SIZE_WEIGHT_RANGE: (f64, f64) = (0.75, 2.5);

/// How much bolder than the layout's stroke a letter `ratio` times its
/// layout size is drawn: `ratio` to the power `gamma`
/// (`stage2.weight_follows_size`), kept within [`SIZE_WEIGHT_RANGE`]; 1 for
/// `gamma` 0 or a ratio that is not a positive number.
fn size_weight(ratio: f64, gamma: f64) -> f64 {
    if gamma <= 0.0 || !ratio.is_finite() || ratio <= 0.0 {
        return 1.0;
    }
    let (lo, hi) = SIZE_WEIGHT_RANGE;
    ratio.powf(gamma).clamp(lo, hi)
}

/// The stroke radius a letter is drawn with: `stroke` (the layout's, px)
/// times its [`size_weight`]. The letter's scale is the geometric mean of its
/// fitted frame's axes (px per font unit); the layout's is `stroke` over the
/// stroke radius in font units.
fn sized_stroke(stroke: f64, frame: Affine, config: &Stage2Config) -> f64 {
    let units = f64::from(config.stroke_font_units);
    if units <= 0.0 {
        return stroke;
    }
    let ratio = frame.determinant().abs().sqrt() / (stroke / units);
    stroke * size_weight(ratio, f64::from(config.weight_follows_size))
}

/// The whole-image maps the glyph step reads.
struct RegionMaps<'a> {
    labels: &'a [i32],
    dist: &'a [f32],
    band: &'a [bool],
}

/// Steps 5–6: radius selection per letter, rescue of erased letters, paths.
/// Pieces of a glyph smaller than this fraction of its largest piece are dropped.
const ISLAND_FRACTION: f64 = 0.06;

fn realise_glyphs(
    input: &Stage2Input,
    work: Vec<Work>,
    maps: &RegionMaps<'_>,
    scorer: &dyn Readability,
    ctx: &Ctx<'_>,
) -> Vec<LetterOutput> {
    let (config, w) = (ctx.config, ctx.w);
    let n = work.len();
    let mut region_rect = vec![PixRect::default(); n];
    let mut region_area = vec![0usize; n];
    for (i, &l) in maps.labels.iter().enumerate() {
        if l >= 0 {
            region_rect[l as usize].include(i % w, i / w);
            region_area[l as usize] += 1;
        }
    }
    let mut letters = Vec::with_capacity(n);
    let mut rescues = Vec::new();
    // Per letter, an outline font's curves carried with its bends (output
    // pixels) and the whole outline's pixels.
    let mut fonts_curves: Vec<Option<(BezPath, BoxMask)>> = Vec::with_capacity(n);
    for (k, (l, letter)) in work.into_iter().zip(&input.letters).enumerate() {
        let radii = candidate_radii(&config.radius_factors, l.stroke, ctx.min_radius);
        let frame = FontFrame {
            to_pixels: l.frame,
            advance: letter.frame.advance,
        };
        let region = Region {
            rect: region_rect[k],
            width: w,
            labels: maps.labels,
            dist: maps.dist,
            band: maps.band,
            letter: k as i32,
        };
        let query = Query {
            scorer,
            frame: &frame,
            ch: letter.ch,
            readability_weight: f64::from(config.readability_weight),
            coverage_weight: f64::from(config.coverage_weight),
        };
        let selection = radius::select(&region, &radii, &query);
        let chosen = selection.candidates[selection.chosen];
        // An outline font's letter starts from its own outline, a Hershey
        // letter from the stroke the selection chose.
        let bones = outline::Bones {
            rest: &l.rest,
            bent: &l.joints,
            segs: &l.segs,
            reach: l.stroke,
            cutoff: f64::INFINITY,
            font_frame: Some(l.frame),
        };
        let whole = (!letter.outline.is_empty())
            .then(|| outline::whole_outline(&letter.outline, l.frame, &bones, ctx.image));
        let (thin, thin_radius, thin_read) = if let Some(whole) = &whole {
            let g = outline::in_region(whole, &region);
            let half = outline::half_width(&g, &l.joints, &l.segs).max(ctx.min_radius);
            let read = scorer
                .probabilities(&[g.as_rect()], &frame, letter.ch)
                .first()
                .copied()
                .map_or(0.0, f64::from);
            (g, half.min(f64::from(chosen.radius)), read)
        } else {
            (
                selection.glyph,
                f64::from(chosen.radius),
                f64::from(chosen.readability),
            )
        };
        let rule = GapRule {
            min_gap: f64::from(config.min_gap) * l.stroke,
            growth: f64::from(config.gap_growth),
            floor: l.stroke,
        };
        let skeleton = Skeleton {
            joints: &l.joints,
            segs: &l.segs,
        };
        let mut filled = fill::fill(
            &region,
            skeleton,
            &rule,
            &thin,
            thin_radius,
            thin_read,
            f64::from(config.fill),
            l.stroke,
            &query,
        );
        if config.crossings != Crossings::Cut {
            // The letter's own stroke (an outline font's letter: its whole
            // outline) where it runs across its neighbours' regions and the
            // band between them: crossing strokes overprint. Inside its own
            // region the glyph stays as the fill drew it (its counters and
            // gaps kept open).
            let skeleton_stroke;
            let stroke = match &whole {
                Some(whole) => whole,
                None => {
                    skeleton_stroke = skeleton_mask(&l.joints, &l.segs, thin_radius, ctx.image);
                    &skeleton_stroke
                }
            };
            let own = k as i32;
            let stroke = masked(stroke, |x, y| {
                let i = y * w + x;
                ctx.occupied[i] && (maps.labels[i] != own || maps.band[i])
            });
            filled.glyph = filled.glyph.union(&stroke);
        }
        let limits = fallback::Limits {
            r_min: radii[0],
            min_fraction: f64::from(config.min_glyph_fraction),
            min_extent: f64::from(config.min_glyph_extent) * ctx.scale,
        };
        // A lost letter has no region: it is drawn whole, as a rescue is.
        let area = if l.lost { 0 } else { filled.glyph.area() };
        if let Some(rescue) = fallback::rescue(&l, area, &limits, ctx.image) {
            // Its own warning says how a lost letter is drawn.
            rescues.push((k, if l.lost { rescue.quiet() } else { rescue }));
        }
        // The font's own curves, bent as the outline is: the letter's path
        // where its glyph keeps the whole outline.
        fonts_curves.push(
            whole
                .filter(|_| !letter.curves.is_empty())
                .map(|w| (bones.carry_path(&(l.frame * letter.curves.clone())), w)),
        );
        let mut warnings = l.warnings;
        warnings.extend(selection.warnings);
        letters.push(LetterOutput {
            ch: letter.ch,
            fitted_joints: l.joints,
            fitted_frame: frame,
            hull: l.hull,
            radius: thin_radius as f32,
            fill: filled.fill as f32,
            readability: filled.readability as f32,
            candidates: selection.candidates,
            glyph: filled.glyph,
            path: String::new(),
            clipped: false,
            region_area: region_area[k],
            area_ratio: 0.0,
            fallback: false,
            warnings,
        });
    }
    fallback::apply(&mut letters, rescues, w, ctx.h);
    if config.crossings == Crossings::Knockout {
        knock_out(&mut letters, f64::from(config.band_width) * ctx.scale);
    }
    for (out, curves) in letters.iter_mut().zip(fonts_curves) {
        // Slivers cut off by the band read as noise, not as part of the letter.
        out.glyph.drop_islands(ISLAND_FRACTION);
        let font =
            curves.and_then(|(curves, whole)| font_path(&out.glyph, &curves, &whole, &ctx.occupied, ctx.w));
        (out.path, out.clipped) = match font {
            Some(drawn) => drawn,
            None => (contour::bez_svg(&contour::curves(&trace(&out.glyph))), false),
        };
    }
    letters
}

/// A glyph's closed pixel outlines (output pixels).
fn trace(g: &BoxMask) -> Vec<contour::Polygon> {
    contour::trace(
        &g.ink,
        g.width,
        g.height,
        Vec2::new(g.x0 as f64, g.y0 as f64),
        0.0,
    )
}

/// The most of a letter's whole outline its glyph may lack, as a fraction of
/// the outline's pixels, for the font's curves still to stand for it (a few
/// pixels the band or a dropped island took).
const MISSING_FRACTION: f64 = 0.01;

/// A letter's path from its font's own `curves` (carried with its bends,
/// output pixels): the curves, and where the glyph reaches beyond the whole
/// outline `whole` (its fill) that part traced, one pixel into the outline
/// so that the two overlap where they meet, with the curves' winding (the
/// path fills with the non-zero rule). The outline is kept to the occupied
/// pixels M (`occupied`, `width` a row) as the glyph is: where more than
/// [`MISSING_FRACTION`] of it lies outside M the path is to be clipped to M
/// (`true`). `None` where the glyph lacks more than that of the outline
/// inside M (cut at its region, knocked out, rescued): then the glyph is
/// traced whole.
fn font_path(
    glyph: &BoxMask,
    curves: &BezPath,
    whole: &BoxMask,
    occupied: &[bool],
    width: usize,
) -> Option<(String, bool)> {
    let area = whole.area();
    if area == 0 || curves.is_empty() {
        return None;
    }
    let inside = |x: usize, y: usize| occupied.get(y * width + x).copied().unwrap_or(false);
    let (mut outside, mut missing) = (0usize, 0usize);
    for (x, y) in whole.pixels() {
        if !inside(x, y) {
            outside += 1;
        } else if !glyph.contains(x, y) {
            missing += 1;
        }
    }
    let limit = MISSING_FRACTION * area as f64;
    if missing as f64 > limit {
        return None;
    }
    // A glyph drawn outside M (a rescued letter) is not the outline clipped.
    if outside as f64 > limit && glyph.pixels().any(|(x, y)| !inside(x, y)) {
        return None;
    }
    let beyond = masked(glyph, |x, y| !whole.contains(x, y));
    let mut path = curves.clone();
    if beyond.area() > 0 {
        let near = |x: usize, y: usize| {
            (y.saturating_sub(1)..=y + 1)
                .any(|v| (x.saturating_sub(1)..=x + 1).any(|u| beyond.contains(u, v)))
        };
        let mut polygons = trace(&masked(glyph, near));
        if curves.area() < 0.0 {
            for p in &mut polygons {
                p.outer.reverse();
                for h in &mut p.holes {
                    h.reverse();
                }
            }
        }
        path.extend(contour::curves(&polygons));
    }
    Some((contour::bez_svg(&path), outside as f64 > limit))
}

/// Each letter passes over every earlier one: its ink, widened by `outline`
/// px, is taken out of theirs (a white outline where strokes cross).
fn knock_out(letters: &mut [LetterOutput], outline: f64) {
    for j in 1..letters.len() {
        let (below, above) = letters.split_at_mut(j);
        let top = &above[0].glyph;
        for l in below {
            l.glyph = l.glyph.knocked_out_by(top, outline);
        }
    }
}

/// Fills each letter's area ratio and returns (|M|, max_k |M_k| / |M|,
/// variance of |M_k| / |M|) — the paper's Tables 3–4 statistics.
fn word_stats(letters: &mut [LetterOutput], occupied: &[bool]) -> (usize, f32, f32) {
    let total_glyph: usize = letters.iter().map(|l| l.glyph.area()).sum();
    for l in letters.iter_mut() {
        l.area_ratio = if total_glyph > 0 {
            l.glyph.area() as f32 / total_glyph as f32
        } else {
            0.0
        };
    }
    let occupied_area = occupied.iter().filter(|&&o| o).count();
    let ratios: Vec<f64> = letters
        .iter()
        .map(|l| {
            if occupied_area > 0 {
                l.region_area as f64 / occupied_area as f64
            } else {
                0.0
            }
        })
        .collect();
    let n = ratios.len().max(1) as f64;
    let mean = ratios.iter().sum::<f64>() / n;
    let variance = ratios.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / n;
    (
        occupied_area,
        ratios.iter().copied().fold(0.0, f64::max) as f32,
        variance as f32,
    )
}

/// α_k > 0.5 on occupied pixels, over its bounding box.
fn support_mask(alpha: &[f32], occupied: &[bool], w: usize, h: usize) -> BoxMask {
    let inside = |i: usize| alpha[i] > 0.5 && occupied[i];
    let mut rect = PixRect::default();
    for i in (0..w * h).filter(|&i| inside(i)) {
        rect.include(i % w, i / w);
    }
    let mut m = BoxMask::empty_over(rect);
    for y in rect.y0..rect.y1 {
        for x in rect.x0..rect.x1 {
            m.ink[(y - rect.y0) * rect.width() + x - rect.x0] = inside(y * w + x);
        }
    }
    m
}

/// `m` ∩ {keep(x, y)}, cropped.
fn masked(m: &BoxMask, keep: impl Fn(usize, usize) -> bool) -> BoxMask {
    let mut out = m.clone();
    for (i, ink) in out.ink.iter_mut().enumerate() {
        *ink = *ink && keep(m.x0 + i % m.width, m.y0 + i / m.width);
    }
    out.cropped()
}

/// Affine moment fit of the template's capsules (each segment's radius
/// `stroke` times its factor in `radii`, as the support was drawn) onto the
/// support, joints projected into the hull, then local refinement.
#[allow(clippy::too_many_arguments)]
fn fit_letter(
    template: &[Point],
    segs: &[[usize; 2]],
    radii: &[f32],
    support: &BoxMask,
    hull_pts: &[Point],
    stroke: f64,
    image: PixRect,
    params: &FitParams,
) -> (Vec<Point>, Affine) {
    let mass = skeleton_mask_radii(template, segs, stroke, radii, image);
    let affine = match (fit::moments(&mass), fit::moments(support)) {
        (Some(t), Some(s)) => fit::moment_fit(&t, &s, params.max_scale),
        _ => Affine::IDENTITY,
    };
    let mut joints: Vec<Point> = template
        .iter()
        .map(|&p| hull::project_into(hull_pts, affine * p))
        .collect();
    fit::refine(&mut joints, segs, support, hull_pts, params);
    (joints, affine)
}

/// Lost letters (no support; each moved wholly inside the image on its
/// own, often onto the same edge) are set side by side in reading order:
/// those on the image's right half from the last one leftwards, those on
/// its left half from the first one rightwards, each moved sideways,
/// towards the image's middle, until its box (its joints widened by its
/// stroke) is half a stroke clear of those already set (at most to the
/// image's edge).
fn set_lost_apart(work: &mut [Work], w: usize) {
    let centre_x = |l: &Work| bounds(&l.joints).map(|r| r.center().x);
    let lost: Vec<usize> = (0..work.len()).filter(|&k| work[k].lost).collect();
    let right = |k: &usize| centre_x(&work[*k]).is_some_and(|x| x > 0.5 * w as f64);
    let (mut on_right, on_left): (Vec<usize>, Vec<usize>) = lost.into_iter().partition(right);
    on_right.reverse();
    let mut placed: Vec<kurbo::Rect> = Vec::new();
    for (k, leftwards) in on_right
        .into_iter()
        .map(|k| (k, true))
        .chain(on_left.into_iter().map(|k| (k, false)))
    {
        let l = &mut work[k];
        let Some(mut r) = bounds(&l.joints).map(|r| r.inflate(l.stroke, l.stroke)) else {
            continue;
        };
        let gap = 0.5 * l.stroke;
        let mut dx = 0.0;
        for _ in 0..placed.len() {
            let Some(o) = placed.iter().find(|o| o.intersect(r).area() > 0.0) else {
                break;
            };
            let step = if leftwards {
                o.x0 - gap - r.x1
            } else {
                o.x1 + gap - r.x0
            };
            r = r + Vec2::new(step, 0.0);
            dx += step;
        }
        // Kept on the image where it can be.
        let fix = if r.x0 < 0.0 {
            -r.x0
        } else if r.x1 > w as f64 {
            w as f64 - r.x1
        } else {
            0.0
        };
        dx += fix;
        r = r + Vec2::new(fix, 0.0);
        if dx != 0.0 {
            let v = Vec2::new(dx, 0.0);
            l.joints.iter_mut().for_each(|p| *p += v);
            l.rest.iter_mut().for_each(|p| *p += v);
            l.frame = Affine::translate(v) * l.frame;
        }
        placed.push(r);
    }
}

/// The median of the letters' scales (px per font unit along each frame's
/// shorter axis: a letter Stage 1 stretched counts at its unstretched
/// size); 0 where no frame has a finite, positive one.
fn median_scale<'a>(letters: impl Iterator<Item = &'a LetterInput>) -> f64 {
    let mut s: Vec<f64> = letters
        .map(|l| {
            let [a, b, c, d, _, _] = l.frame.to_pixels.as_coeffs();
            // The smaller singular value: √ of MᵀM's smaller eigenvalue.
            let (p, q, r) = (a * a + b * b, a * c + b * d, c * c + d * d);
            let mean = 0.5 * (p + r);
            let rad = (0.25 * (p - r) * (p - r) + q * q).sqrt();
            (mean - rad).max(0.0).sqrt()
        })
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(0.0)
}

/// The most of the image's width or height a lost letter's skeleton spans.
const LOST_FIT: f64 = 0.6;

/// The frame that draws a letter upright (no rotation, stretch or shear) at
/// `scale` px per font unit, its joints' box centred where `template` (the
/// joints placed by `frame`) has it, and at most [`LOST_FIT`] of the
/// `image`'s (width, height) across; the frame's handedness is kept (an
/// outline font's y-up units stay flipped). `None` where `frame` or `scale`
/// cannot give one.
fn upright_frame(template: &[Point], frame: Affine, scale: f64, image: (usize, usize)) -> Option<Affine> {
    let det = frame.determinant();
    if !(scale.is_finite() && scale > 0.0 && det.is_finite() && det.abs() > 1e-12) {
        return None;
    }
    let centre = bounds(template)?.center();
    let font = frame.inverse();
    let units: Vec<Point> = template.iter().map(|&p| font * p).collect();
    let b = bounds(&units)?;
    let middle = b.center();
    // At most [`LOST_FIT`] of the image's width and height.
    let room = |side: usize, extent: f64| {
        if extent > 1e-9 {
            LOST_FIT * side as f64 / extent
        } else {
            f64::INFINITY
        }
    };
    let scale = scale.min(room(image.0, b.width())).min(room(image.1, b.height()));
    let linear = Affine::new([scale, 0.0, 0.0, scale * det.signum(), 0.0, 0.0]);
    let upright = Affine::translate(centre.to_vec2()) * linear * Affine::translate(-middle.to_vec2());
    upright.is_finite().then_some(upright)
}

/// The translation that brings the box `r` (what a letter draws) wholly
/// into the image, `margin` px inside its edge where it has room (centred
/// where it has none), if it needs one.
fn box_into_image(r: kurbo::Rect, margin: f64, w: usize, h: usize) -> Option<Vec2> {
    if !r.is_finite() {
        return None;
    }
    let axis = |lo: f64, hi: f64, size: f64| {
        let m = margin.min(((size - (hi - lo)) * 0.5).max(0.0));
        if hi - lo > size - 2.0 * m {
            0.5 * size - 0.5 * (lo + hi)
        } else if lo < m {
            m - lo
        } else if hi > size - m {
            size - m - hi
        } else {
            0.0
        }
    };
    let v = Vec2::new(axis(r.x0, r.x1, w as f64), axis(r.y0, r.y1, h as f64));
    (v.hypot() > 1e-9).then_some(v)
}

/// The translation that brings the joints' bbox centre into the image, if
/// it lies outside.
fn centre_into_image(joints: &[Point], w: usize, h: usize) -> Option<Vec2> {
    let c = bounds(joints)?.center();
    let inside = Point::new(c.x.clamp(0.5, w as f64 - 0.5), c.y.clamp(0.5, h as f64 - 0.5));
    (inside != c).then(|| inside - c)
}

/// Marks, where two regions meet (4-neighbours with different labels), the
/// pixel of the higher label: glyphs then never 4-touch, even where the
/// sampled Voronoi and the segment-distance labels disagree by a pixel.
fn add_seam(band: &mut [bool], labels: &[i32], w: usize, h: usize) {
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let a = labels[i];
            if a < 0 {
                continue;
            }
            for j in [(x + 1 < w).then(|| i + 1), (y + 1 < h).then(|| i + w)]
                .into_iter()
                .flatten()
            {
                let b = labels[j];
                if b >= 0 && b != a {
                    band[if a > b { i } else { j }] = true;
                }
            }
        }
    }
}

/// Candidate radii in output pixels: factor × stroke radius, at least
/// `min_radius`, ascending without duplicates.
fn candidate_radii(factors: &[f32], stroke: f64, min_radius: f64) -> Vec<f64> {
    let mut radii: Vec<f64> = factors
        .iter()
        .map(|&f| (f64::from(f) * stroke).max(min_radius))
        .collect();
    radii.sort_by(f64::total_cmp);
    radii.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    radii
}

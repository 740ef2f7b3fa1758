//! End-to-end tests of [`realize`] on synthetic words: letters are simple
//! skeletons in font units ("I", "L", "O" ring), placed side by side by a
//! frame, and the occupancy is the union of their thick capsules.

use std::cell::Cell;

use kurbo::{Affine, Point, Vec2};

use super::geom::{segment_distance, tests::assert_approx};
use super::raster::{skeleton_mask, skeleton_mask_radii, PixRect};
use super::*;
use crate::error::Stage2Error;
use crate::params::{Crossings, Params};
use crate::readability::{FontFrame, MaskRect, Readability};

/// Stroke radius of the test font, font units.
const STROKE_FONT: f64 = 1.6;

/// (joints, edges, advance) of a test letter in font units (y down, cap top 1,
/// baseline 22).
fn shape(ch: char) -> (Vec<Point>, Vec<[u32; 2]>, f32) {
    match ch {
        'I' => (
            vec![Point::new(4.0, 1.0), Point::new(4.0, 22.0)],
            vec![[0, 1]],
            8.0,
        ),
        'L' => (
            vec![
                Point::new(3.0, 1.0),
                Point::new(3.0, 22.0),
                Point::new(15.0, 22.0),
            ],
            vec![[0, 1], [1, 2]],
            17.0,
        ),
        'O' => {
            let n = 16;
            let pts = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    Point::new(10.0 + 8.0 * a.cos(), 11.5 + 10.5 * a.sin())
                })
                .collect();
            let edges = (0..n).map(|i| [i, (i + 1) % n]).collect();
            (pts, edges, 20.0)
        }
        _ => (vec![Point::new(4.0, 12.0)], vec![], 8.0),
    }
}

/// Font units → pixels: scale `s`, em box origin at `origin`.
fn frame(s: f64, origin: Point, advance: f32) -> FontFrame {
    FontFrame {
        to_pixels: Affine::new([s, 0.0, 0.0, s, origin.x, origin.y]),
        advance,
    }
}

fn segs(edges: &[[u32; 2]], n: usize) -> Vec<[usize; 2]> {
    if edges.is_empty() {
        (0..n).map(|i| [i, i]).collect()
    } else {
        edges.iter().map(|e| [e[0] as usize, e[1] as usize]).collect()
    }
}

/// A letter placed at `origin` with font scale `s`; Stage 1 left it undeformed
/// unless `deform` moves its joints.
fn letter(ch: char, s: f64, origin: (f64, f64), deform: impl Fn(Point) -> Point) -> LetterInput {
    let (font, edges, advance) = shape(ch);
    let frame = frame(s, origin.into(), advance);
    let template: Vec<Point> = font.iter().map(|&p| frame.to_pixels * p).collect();
    LetterInput {
        ch,
        joints: template.iter().map(|&p| deform(p)).collect(),
        template,
        edges,
        frame,
        support: Vec::new(),
        stroke_radius: (STROKE_FONT * s) as f32,
        radii: Vec::new(),
        pinned: false,
        outline: Vec::new(),
        curves: kurbo::BezPath::new(),
    }
}

/// Occupancy = union of every letter's deformed capsules (plus `extra`).
fn input(w: usize, h: usize, letters: Vec<LetterInput>, extra: impl Fn(usize, usize) -> bool) -> Stage2Input {
    let mut occ = vec![0.0f32; w * h];
    for l in &letters {
        let m = skeleton_mask(
            &l.joints,
            &segs(&l.edges, l.joints.len()),
            f64::from(l.stroke_radius),
            PixRect::full(w, h),
        );
        for (x, y) in m.pixels() {
            occ[y * w + x] = 1.0;
        }
    }
    for (i, o) in occ.iter_mut().enumerate() {
        if extra(i % w, i / w) {
            *o = 1.0;
        }
    }
    Stage2Input {
        width: w,
        height: h,
        occupancy: occ,
        letters,
    }
}

/// The honest stand-in for the CNN scorer: it knows each letter's skeleton in
/// font units, places it by the frame it is given (as the real scorer crops in
/// that frame) and scores precision × recall: the share of ink within 2.5
/// stroke radii of the skeleton (blobs read badly) times the share of the
/// skeleton that is inked (missing strokes read badly).
struct SkeletonScorer {
    calls: Cell<usize>,
}

impl SkeletonScorer {
    fn new() -> Self {
        SkeletonScorer { calls: Cell::new(0) }
    }
}

impl Readability for SkeletonScorer {
    fn probabilities(&self, candidates: &[MaskRect<'_>], frame: &FontFrame, ch: char) -> Vec<f32> {
        self.calls.set(self.calls.get() + 1);
        let (font, edges, _) = shape(ch);
        let joints: Vec<Point> = font.iter().map(|&p| frame.to_pixels * p).collect();
        let segs = segs(&edges, joints.len());
        let near = 2.5 * STROKE_FONT * frame.to_pixels.determinant().abs().sqrt();
        let dist = |p: Point| {
            segs.iter()
                .map(|&[i, j]| segment_distance(p, joints[i], joints[j]))
                .fold(f64::INFINITY, f64::min)
        };
        let mut samples = Vec::new();
        for &[i, j] in &segs {
            let n = (joints[i].distance(joints[j]).ceil() as usize).max(1);
            samples.extend((0..=n).map(|t| joints[i] + (joints[j] - joints[i]) * (t as f64 / n as f64)));
        }
        candidates
            .iter()
            .map(|m| {
                let ink = |x: i64, y: i64| {
                    x >= m.x0 as i64
                        && y >= m.y0 as i64
                        && (x as usize) < m.x0 + m.width
                        && (y as usize) < m.y0 + m.height
                        && m.ink[(y as usize - m.y0) * m.width + x as usize - m.x0]
                };
                let (mut total, mut close) = (0usize, 0usize);
                for (i, &b) in m.ink.iter().enumerate() {
                    if b {
                        total += 1;
                        let p = Point::new(
                            (m.x0 + i % m.width) as f64 + 0.5,
                            (m.y0 + i / m.width) as f64 + 0.5,
                        );
                        close += usize::from(dist(p) <= near);
                    }
                }
                let hit = samples
                    .iter()
                    .filter(|p| ink(p.x.floor() as i64, p.y.floor() as i64))
                    .count();
                let precision = close as f64 / total.max(1) as f64;
                let recall = hit as f64 / samples.len().max(1) as f64;
                (precision * recall) as f32
            })
            .collect()
    }
}

/// The product's Stage 2 settings (`Params::default()`).
fn product() -> Stage2Config {
    settings(&Params::default())
}

/// Stage 2's settings for `params`, with the test font's stroke radius as
/// the layout's (a letter at its frame's scale is at the layout's size).
fn settings(params: &Params) -> Stage2Config {
    let mut params = params.clone();
    params.layout.stroke_radius = STROKE_FONT;
    Stage2Config::from_params(&params).expect("valid Stage 2 settings")
}

/// The largest distance between corresponding points of `a` and `b`.
fn farthest(a: &[Point], b: &[Point]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max)
}

fn run(input: &Stage2Input) -> Stage2Output {
    match realize(input, &product(), &SkeletonScorer::new()) {
        Ok(out) => out,
        Err(e) => panic!("realize failed: {e}"),
    }
}

/// "LIO" with touching, merged capsules; an extra blob bridges I and O.
fn lio(w: usize, h: usize) -> Stage2Input {
    let s = 6.0;
    let letters = vec![
        letter('L', s, (20.0, 20.0), |p| p),
        letter('I', s, (20.0 + 14.0 * s, 20.0), |p| p),
        letter('O', s, (20.0 + 20.0 * s, 20.0), |p| p),
    ];
    input(w, h, letters, |x, y| {
        (x as f64 - 150.0).abs() < 12.0 && (y as f64 - 90.0).abs() < 10.0
    })
}

#[test]
fn regions_partition_the_occupancy() {
    let inp = lio(260, 180);
    let out = run(&inp);
    for (i, (&l, &o)) in out.labels.iter().zip(&inp.occupancy).enumerate() {
        assert_eq!(l >= 0, o > 0.5, "pixel {i}: label {l}, occupancy {o}");
        assert!(l < 3, "pixel {i}: label {l}");
    }
    let total: usize = out.letters.iter().map(|l| l.region_area).sum();
    assert_eq!(total, out.occupied_area);
    // Each letter owns its own skeleton's pixels.
    for (k, l) in inp.letters.iter().enumerate() {
        let p = l.template[0];
        assert_eq!(
            out.labels[p.y as usize * inp.width + p.x as usize],
            k as i32,
            "letter {k}"
        );
    }
}

/// Fails if glyphs of two different letters are 4-adjacent (or overlap);
/// returns whether any two regions touch.
fn assert_glyphs_apart(out: &Stage2Output) -> bool {
    let (w, h) = (out.width, out.height);
    let mut owner = vec![-1i32; w * h];
    for (k, l) in out.letters.iter().enumerate() {
        for (x, y) in l.glyph.pixels() {
            let o = owner[y * w + x];
            assert!(o < 0, "glyphs {o} and {k} overlap at ({x}, {y})");
            owner[y * w + x] = k as i32;
        }
    }
    let mut regions_touch = false;
    for y in 0..h {
        for x in 0..w {
            for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                if nx >= w || ny >= h {
                    continue;
                }
                let (i, j) = (y * w + x, ny * w + nx);
                let (a, b) = (out.labels[i], out.labels[j]);
                regions_touch |= a >= 0 && b >= 0 && a != b;
                let (ga, gb) = (owner[i], owner[j]);
                assert!(
                    ga < 0 || gb < 0 || ga == gb,
                    "glyphs {ga} and {gb} touch at ({x}, {y})-({nx}, {ny})"
                );
            }
        }
    }
    regions_touch
}

#[test]
fn band_separates_touching_letters() {
    let inp = lio(260, 180);
    let out = run(&inp);
    assert!(assert_glyphs_apart(&out), "the fixture must make regions touch");
    assert!(out.band.iter().any(|&b| b));
    for l in &out.letters {
        assert!(!l.fallback, "{}: {:?}", l.ch, l.warnings);
    }
}

#[test]
fn swallowed_letter_is_redrawn_beside_its_neighbour() {
    // Stage 1 left this "I" with no mass of its own (its support lies off
    // the occupancy), its template crossing the "L"'s bar: it takes no
    // region, so it is drawn whole from its skeleton and carved out of the
    // "L".
    let s = 6.0;
    let only_l = input(260, 220, vec![letter('L', s, (20.0, 20.0), |p| p)], |_, _| false);
    let swallowed = letter('I', s, (56.0, 60.0), |p| p + Vec2::new(100.0, 0.0));
    let inp = Stage2Input {
        letters: vec![only_l.letters[0].clone(), swallowed],
        ..only_l
    };
    let out = run(&inp);
    let i = &out.letters[1];
    assert!(i.fallback, "{:?}", i.candidates);
    assert!(i.glyph.area() > 1000, "area {}", i.glyph.area());
    assert!(
        i.warnings.iter().any(|w| w.contains("drawn whole")),
        "{:?}",
        i.warnings
    );
    assert!(!out.letters[0].fallback);
    assert_glyphs_apart(&out);
}

#[test]
fn thick_region_gets_a_larger_radius() {
    // "I" sits in a slab 5 stroke radii wide; "L" has exactly its capsules.
    let s = 6.0;
    let r = STROKE_FONT * s;
    let letters = vec![
        letter('L', s, (20.0, 20.0), |p| p),
        letter('I', s, (200.0, 20.0), |p| p),
    ];
    let ix = 200.0 + 4.0 * s;
    let inp = input(320, 180, letters, |x, y| {
        (x as f64 + 0.5 - ix).abs() <= 5.0 * r && (26.0..152.0).contains(&(y as f64))
    });
    // Radii scored by coverage too, over a wide range of candidates (the
    // product reads two thin ones by readability alone).
    let mut params = Params::default();
    params.stage2.radius_factors = vec![1.0, 1.5, 2.0, 3.0, 4.0, 6.0];
    params.stage2.coverage_weight = 0.5;
    let config = settings(&params);
    let scorer = SkeletonScorer::new();
    let out = realize(&inp, &config, &scorer).expect("valid input");
    let (l, i) = (&out.letters[0], &out.letters[1]);
    assert!(
        i.radius > i.candidates[0].radius,
        "I: radius {} of {:?}",
        i.radius,
        i.candidates
    );
    assert!(
        f64::from(i.radius) >= 2.0 * r - 1e-3,
        "I: radius {} of {:?}",
        i.radius,
        i.candidates
    );
    // The thin letter's region is its own capsules: at most the next radius
    // (the refitted skeleton sits a fraction of a pixel off the rim).
    assert!(f64::from(l.radius) <= 1.5 * r + 1e-3, "L: {:?}", l.candidates);
    // At most two scorer calls per letter: all radii at once, then all fills at once.
    assert!(scorer.calls.get() <= 4, "{} calls", scorer.calls.get());
    assert_eq!(i.candidates.len(), params.stage2.radius_factors.len());
    for l in &out.letters {
        assert!(
            l.glyph.area() > 0 && l.warnings.is_empty(),
            "{}: {:?}",
            l.ch,
            l.warnings
        );
    }
    assert!(out.max_region_ratio > 0.5 && out.region_variance > 0.0);
    assert_approx(
        out.letters.iter().map(|l| f64::from(l.area_ratio)).sum(),
        1.0,
        1e-5,
    );
}

#[test]
fn letter_without_support_is_not_erased() {
    // The second "I" lies in an empty part of the image.
    let s = 6.0;
    let mut letters = vec![
        letter('L', s, (20.0, 20.0), |p| p),
        letter('I', s, (200.0, 20.0), |p| p),
    ];
    let only_l = input(300, 180, vec![letters.remove(0)], |_, _| false);
    let inp = Stage2Input {
        letters: vec![only_l.letters[0].clone(), letters.remove(0)],
        ..only_l
    };
    let out = run(&inp);
    let i = &out.letters[1];
    assert!(i.glyph.area() > 50, "area {}", i.glyph.area());
    assert!(i.fallback);
    assert!(
        i.warnings.iter().any(|w| w.contains("no support")),
        "{:?}",
        i.warnings
    );
    assert!(!i.path.is_empty());
    assert!(
        out.letters[0].warnings.is_empty(),
        "{:?}",
        out.letters[0].warnings
    );
}

#[test]
fn a_letter_pushed_off_the_image_is_drawn_whole_and_upright_inside_it() {
    // Stage 1 pushed the "L" past the right edge, turned it a quarter turn
    // and squashed it to a third of its height, as it does a bar of a heavy
    // face that finds no room in the figure.
    let (w, h) = (300, 180);
    let s = 6.0;
    let mut lost = letter('L', s, (0.0, 0.0), |p| p);
    let pose = Affine::translate((520.0, 40.0))
        * Affine::rotate(std::f64::consts::FRAC_PI_2)
        * Affine::scale_non_uniform(1.0, 1.0 / 3.0);
    lost.template.iter_mut().for_each(|p| *p = pose * *p);
    lost.joints = lost.template.clone();
    lost.frame.to_pixels = pose * lost.frame.to_pixels;
    let kept = input(w, h, vec![letter('I', s, (20.0, 20.0), |p| p)], |_, _| false);
    let inp = Stage2Input {
        letters: vec![kept.letters[0].clone(), lost],
        ..kept
    };
    let out = run(&inp);
    let l = &out.letters[1];
    // It takes no region: the figure stays the other letter's.
    assert!(out.labels.iter().all(|&k| k != 1));
    assert_eq!(out.letters[0].region_area, out.occupied_area);
    assert!(
        out.letters[0].warnings.is_empty(),
        "{:?}",
        out.letters[0].warnings
    );
    // Whole inside the image, clear of its edge.
    let g = &l.glyph;
    assert!(g.area() > 100, "area {}", g.area());
    assert!(
        g.x0 > 0 && g.x0 + g.width < w && g.y0 > 0 && g.y0 + g.height < h,
        "{g:?}"
    );
    // Upright at the word's size: the L's stem stands (its box taller than
    // wide, about the "I"'s height: 21 font units × 6), its foot to the right
    // of the stem at the bottom.
    let box_h = g.height as f64;
    assert!(
        box_h > 1.2 * g.width as f64 && (box_h - 21.0 * s).abs() < 3.0 * s,
        "{}×{}",
        g.width,
        g.height
    );
    let stem_x = l.fitted_joints[0].x;
    assert!((l.fitted_joints[1].x - stem_x).abs() < 1e-6 && l.fitted_joints[2].x > stem_x + 10.0 * s);
    assert!(l.fallback && !l.path.is_empty());
    // One warning says what happened, in the user's words.
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert!(l.warnings[0].contains("outside the figure") && l.warnings[0].contains("drawn whole"));
}

#[test]
fn letters_pushed_off_the_same_edge_are_set_side_by_side() {
    // Two "I"s Stage 1 pushed past the right edge at the same height.
    let (w, h) = (300, 180);
    let s = 6.0;
    let kept = input(w, h, vec![letter('L', s, (20.0, 20.0), |p| p)], |_, _| false);
    let mut letters = kept.letters.clone();
    for x in [420.0, 480.0] {
        letters.push(letter('I', s, (x, 20.0), |p| p));
    }
    let out = run(&Stage2Input { letters, ..kept });
    let boxes: Vec<(usize, usize)> = out.letters[1..]
        .iter()
        .map(|l| {
            let g = &l.glyph;
            assert!(g.area() > 50 && g.x0 + g.width < w, "{g:?}");
            (g.x0, g.x0 + g.width)
        })
        .collect();
    // Reading order kept: the first stands left of the second, clear of it.
    assert!(boxes[0].1 < boxes[1].0, "{boxes:?}");
    for l in &out.letters[1..] {
        assert!(
            !l.warnings.iter().any(|w| w.contains("overlaps")),
            "{:?}",
            l.warnings
        );
    }
}

#[test]
fn empty_occupancy_still_draws_every_letter() {
    let mut inp = lio(260, 180);
    inp.occupancy.fill(0.0);
    let out = run(&inp);
    assert!(out.labels.iter().all(|&l| l == -1));
    assert_eq!(
        (out.occupied_area, out.max_region_ratio, out.region_variance),
        (0, 0.0, 0.0)
    );
    for l in &out.letters {
        assert!(l.glyph.area() > 0 && l.fallback, "{}", l.ch);
    }
}

#[test]
fn collapsed_and_outside_letters_come_back() {
    let s = 6.0;
    // Stage 1 shrank this "L" to a point; its template is fine.
    let mut collapsed = letter('L', s, (20.0, 20.0), |_| Point::new(60.0, 80.0));
    collapsed.template = collapsed
        .template
        .iter()
        .map(|p| Point::new(p.x * 0.02 + 59.0, p.y * 0.02 + 79.0))
        .collect();
    // This one lies entirely left of the image.
    let outside = letter('I', s, (-500.0, 20.0), |p| p);
    let inp = input(200, 180, vec![collapsed, outside], |_, _| false);
    let out = run(&inp);
    let min_extent = f64::from(product().min_glyph_extent) * 200.0 / 1024.0;
    for l in &out.letters {
        let rect = l.glyph.rect();
        assert!(l.glyph.area() > 0, "{}: {:?}", l.ch, l.warnings);
        assert!(
            rect.width().max(rect.height()) as f64 >= min_extent,
            "{}: {rect:?}",
            l.ch
        );
    }
    assert!(
        out.letters[1].warnings.iter().any(|w| w.contains("outside")),
        "{:?}",
        out.letters[1].warnings
    );
}

#[test]
fn fitting_moves_the_template_onto_its_support() {
    // Stage 1 stretched and shifted the "I" and "L"; the template (input) is
    // the undeformed letter. The fit should land on the deformed mass.
    let s = 6.0;
    let warp = |p: Point| Point::new(p.x * 1.15 + 12.0, p.y * 1.2 - 4.0);
    let letters = vec![
        letter('L', s, (20.0, 20.0), warp),
        letter('I', s, (150.0, 20.0), warp),
    ];
    let inp = input(320, 220, letters, |_, _| false);
    let out = run(&inp);
    for (l, o) in inp.letters.iter().zip(&out.letters) {
        let err = farthest(&l.joints, &o.fitted_joints);
        let before = farthest(&l.joints, &l.template);
        assert!(
            err < 0.25 * before && err < f64::from(l.stroke_radius),
            "{}: error {err}, before {before}",
            l.ch
        );
        assert!(o.fitted_joints.iter().all(|&p| super::hull::contains(&o.hull, p)));
        // The fitted frame places the font skeleton near the fitted joints.
        let (font, _, _) = shape(l.ch);
        for (f, j) in font.iter().zip(&o.fitted_joints) {
            let p = o.fitted_frame.to_pixels * *f;
            assert!(
                p.distance(*j) < f64::from(l.stroke_radius),
                "{}: {p:?} vs {j:?}",
                l.ch
            );
        }
    }
}

#[test]
fn pinned_and_matching_letters_stay_put() {
    let mut inp = lio(260, 180);
    inp.letters[1].pinned = true;
    // Supports given explicitly as α_k for one letter.
    let l0 = &inp.letters[0];
    let m = skeleton_mask(
        &l0.joints,
        &segs(&l0.edges, 3),
        f64::from(l0.stroke_radius),
        PixRect::full(260, 180),
    );
    let mut alpha = vec![0.0; 260 * 180];
    m.pixels().for_each(|(x, y)| alpha[y * 260 + x] = 1.0);
    inp.letters[0].support = alpha;
    let out = run(&inp);
    assert_eq!(out.letters[1].fitted_joints, inp.letters[1].template);
    assert_eq!(out.letters[1].fitted_frame, inp.letters[1].frame);
    for (l, o) in inp.letters.iter().zip(&out.letters) {
        for (a, b) in l.template.iter().zip(&o.fitted_joints) {
            assert!(
                a.distance(*b) < 0.15 * f64::from(l.stroke_radius),
                "{}: {a:?} -> {b:?}",
                l.ch
            );
        }
    }
}

#[test]
fn bad_input_is_refused_not_panicked_on() {
    let scorer = SkeletonScorer::new();
    let config = product();
    let good = lio(260, 180);
    let err = |inp: &Stage2Input| realize(inp, &config, &scorer).err();
    let with = |f: &dyn Fn(&mut Stage2Input)| {
        let mut inp = good.clone();
        f(&mut inp);
        inp
    };
    assert!(matches!(
        err(&with(&|i| i.width = 0)),
        Some(Stage2Error::EmptyImage { .. })
    ));
    let big = Stage2Input {
        width: 9000,
        height: 1,
        occupancy: vec![],
        letters: good.letters.clone(),
    };
    assert!(matches!(
        err(&big),
        Some(Stage2Error::TooLarge { limit: 8192, .. })
    ));
    assert!(matches!(
        err(&with(&|i| {
            i.occupancy.pop();
        })),
        Some(Stage2Error::SizeMismatch { .. })
    ));
    assert_eq!(err(&with(&|i| i.letters.clear())), Some(Stage2Error::NoLetters));
    assert!(matches!(
        err(&with(&|i| i.letters[1].joints[0].x = f64::NAN)),
        Some(Stage2Error::InvalidLetter { letter: 1, .. })
    ));
    assert!(matches!(
        err(&with(&|i| i.letters[0].edges.push([0, 9]))),
        Some(Stage2Error::InvalidLetter { letter: 0, .. })
    ));
    assert!(matches!(
        err(&with(&|i| {
            i.letters[2].joints.pop();
        })),
        Some(Stage2Error::InvalidLetter { .. })
    ));
    assert!(matches!(
        err(&with(&|i| i.letters[0].support = vec![1.0; 7])),
        Some(Stage2Error::SizeMismatch { .. })
    ));
    assert!(matches!(
        err(&with(&|i| i.letters[0].stroke_radius = -1.0)),
        Some(Stage2Error::InvalidLetter { .. })
    ));
    assert!(matches!(
        err(&with(&|i| i.letters[0].radii = vec![1.0; 3])),
        Some(Stage2Error::InvalidLetter { .. })
    ));
    assert!(matches!(
        err(&with(
            &|i| i.letters[0].radii = vec![f32::NAN; i.letters[0].edges.len()]
        )),
        Some(Stage2Error::InvalidLetter { .. })
    ));
    assert!(matches!(
        err(&with(
            &|i| i.letters[0].frame.to_pixels = Affine::new([f64::INFINITY, 0.0, 0.0, 1.0, 0.0, 0.0])
        )),
        Some(Stage2Error::InvalidLetter { .. })
    ));
    assert!(matches!(
        err(&with(&|i| {
            i.letters[0].template.clear();
            i.letters[0].joints.clear()
        })),
        Some(Stage2Error::InvalidLetter { .. })
    ));
    // NaN occupancy is simply unoccupied; a zero stroke radius and an edgeless letter are fine.
    let odd = with(&|i| {
        i.occupancy[0] = f32::NAN;
        i.letters[0].stroke_radius = 0.0;
        i.letters[1].radii = vec![0.5; i.letters[1].edges.len()];
        i.letters.push(letter('.', 6.0, (200.0, 150.0), |p| p));
    });
    let out = realize(&odd, &config, &scorer).expect("odd but valid");
    assert!(out.letters.iter().all(|l| l.glyph.area() > 0));
    // A single-pixel image.
    let tiny = Stage2Input {
        width: 1,
        height: 1,
        occupancy: vec![1.0],
        letters: vec![letter('I', 0.01, (0.0, 0.0), |p| p)],
    };
    let out = realize(&tiny, &config, &scorer).expect("tiny but valid");
    assert_eq!(out.labels, vec![0]);
}

/// Ten letters on a `side`² canvas, touching, with a blob; returns ms per
/// `realize` (the scorer here is trivial, so this excludes scorer time).
/// Half the letters pass α_k as full W·H buffers, half let Stage 2 render it.
fn time_realize(side: usize, runs: usize) -> f64 {
    struct Flat;
    impl Readability for Flat {
        fn probabilities(&self, c: &[MaskRect<'_>], _: &FontFrame, _: char) -> Vec<f32> {
            vec![0.8; c.len()]
        }
    }
    let k_scale = side as f64 / 1024.0;
    let s = 8.0 * k_scale;
    let mut letters = Vec::new();
    let mut x = 30.0 * k_scale;
    for (k, ch) in "LIOLIOLIOL".chars().enumerate() {
        let y = (100.0 + 300.0 * (k / 5) as f64) * k_scale;
        if k % 5 == 0 {
            x = 30.0 * k_scale;
        }
        // A gentle Stage 1 style warp so fitting has work to do.
        letters.push(letter(ch, s, (x, y), move |p| {
            Point::new(p.x + 0.05 * (p.y - y), p.y * 1.05)
        }));
        x += f64::from(shape(ch).2) * s * 0.95;
    }
    let (cx, cy, r) = (500.0 * k_scale, 400.0 * k_scale, 120.0 * k_scale);
    let mut inp = input(side, side, letters, |x, y| {
        ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt() < r
    });
    for l in inp.letters.iter_mut().step_by(2) {
        let m = skeleton_mask(
            &l.joints,
            &segs(&l.edges, l.joints.len()),
            f64::from(l.stroke_radius),
            PixRect::full(side, side),
        );
        let mut alpha = vec![0.0; side * side];
        m.pixels().for_each(|(x, y)| alpha[y * side + x] = 1.0);
        l.support = alpha;
    }
    let config = product();
    let start = std::time::Instant::now();
    for _ in 0..runs {
        let out = realize(&inp, &config, &Flat).expect("valid input");
        assert!(out.letters.iter().all(|l| l.glyph.area() > 0 && !l.fallback));
    }
    start.elapsed().as_secs_f64() * 1000.0 / runs as f64
}

#[test]
#[ignore = "timing; run with --ignored --nocapture in release"]
fn timing_1024_ten_letters() {
    let ms = time_realize(1024, 5);
    println!("realize 1024x1024, 10 letters: {ms:.1} ms per run");
    assert!(ms < 1000.0, "{ms} ms");
}

#[test]
#[ignore = "timing; run with --ignored --nocapture in release"]
fn timing_4096_ten_letters() {
    let ms = time_realize(4096, 1);
    println!("realize 4096x4096, 10 letters: {ms:.1} ms per run");
}

/// An outline font's letter `ch` pinned where the layout puts it (`s` px per
/// font unit, its origin at `at`), and its outline in pixels.
fn pinned_outline_letter(
    font: &crate::font::SkeletonFont,
    ch: char,
    s: f64,
    at: Point,
) -> (LetterInput, Vec<[Point; 2]>) {
    let g = font.glyph(ch).expect("the glyph");
    let fr = frame(s, at, g.advance as f32);
    let template: Vec<Point> = g.joints.iter().map(|&p| fr.to_pixels * p).collect();
    let outline_px = g.outline.iter().map(|l| l.map(|p| fr.to_pixels * p)).collect();
    let letter = LetterInput {
        ch,
        joints: template.clone(),
        template,
        edges: g.edges.clone(),
        frame: fr,
        support: Vec::new(),
        stroke_radius: (STROKE_FONT * s) as f32,
        radii: Vec::new(),
        pinned: true,
        outline: g.outline.clone(),
        curves: g.curves.clone(),
    };
    (letter, outline_px)
}

/// An outline font's letter left where the layout put it (pinned, no fill)
/// is the font's own outline: the glyph is the outline's fill pixel for
/// pixel, and the path is the font's own lines and Béziers, placed (to the
/// SVG's two decimals).
#[test]
fn an_undeformed_outline_letter_is_the_fonts_own_outline() {
    for ch in ['o', 'B', 'e', 'n'] {
        let font = crate::font::SkeletonFont::load("DejaVu Sans", 1.6).expect("a shipped font");
        let (w, h) = (420, 560);
        let (l, outline_px) = pinned_outline_letter(&font, ch, 20.0, Point::new(60.0, 40.0));
        let own = crate::font::outline::fill_nonzero(&outline_px, w, h);
        let inp = input(w, h, vec![l], |x, y| own[y * w + x]);
        let mut params = Params::default();
        params.stage2.fill = 0.0;
        params.stage2.output_size = w.max(h);
        let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
        let glyph = &out.letters[0].glyph;
        let mut differ = 0;
        for y in 0..h {
            for x in 0..w {
                differ += usize::from(glyph.contains(x, y) != own[y * w + x]);
            }
        }
        assert_eq!(differ, 0, "{ch}: the glyph is the outline's own fill");
        // The path is the font's own lines and Béziers, placed.
        let curves = kurbo::BezPath::from_svg(&out.letters[0].path).expect("path data");
        let g = font.glyph(ch).expect("the glyph");
        let fr = frame(20.0, Point::new(60.0, 40.0), g.advance as f32);
        let own = fr.to_pixels * g.curves.clone();
        assert_eq!(
            curves.elements().len(),
            own.elements().len(),
            "{ch}: the font's curves"
        );
        for (a, b) in curves.elements().iter().zip(own.elements()) {
            let (pa, pb) = (el_points(a), el_points(b));
            assert_eq!(pa.len(), pb.len(), "{ch}: {a:?} against the font's {b:?}");
            for (p, q) in pa.iter().zip(&pb) {
                assert!(p.distance(*q) < 0.01, "{ch}: {a:?} against the font's {b:?}");
            }
        }
    }
}

/// A letter Stage 1 left undeformed, drawn with the font's thick and thin
/// strokes (a radius per edge), is fitted where it stands: the moment fit
/// compares the template's capsules with the support at the same radii. Fitted
/// with capsules of one width, the serif `e`'s frame would drift and shrink.
#[test]
fn a_letter_of_thick_and_thin_strokes_is_fitted_where_it_stands() {
    let font = crate::font::SkeletonFont::load("Liberation Serif", 1.6).expect("a shipped font");
    let reference = font.reference_width();
    let (w, h) = (420, 560);
    for ch in ['e', 'o', 'a'] {
        let (mut l, _) = pinned_outline_letter(&font, ch, 20.0, Point::new(60.0, 40.0));
        let g = font.glyph(ch).expect("the glyph");
        l.radii = crate::stage1::arrangement::edge_radii(g, reference, 1.0);
        l.pinned = false;
        let (lo, hi) = l
            .radii
            .iter()
            .fold((f32::MAX, f32::MIN), |a, &r| (a.0.min(r), a.1.max(r)));
        assert!(
            hi > 1.3 * lo,
            "{ch}: the serif has thick and thin strokes ({lo}..{hi})"
        );
        let segs: Vec<[usize; 2]> = l.edges.iter().map(|e| [e[0] as usize, e[1] as usize]).collect();
        let own = skeleton_mask_radii(
            &l.joints,
            &segs,
            f64::from(l.stroke_radius),
            &l.radii,
            PixRect::full(w, h),
        );
        let inp = input(w, h, vec![l.clone()], |x, y| own.contains(x, y));
        let mut params = Params::default();
        params.stage2.fill = 0.0;
        params.stage2.bend = 0.0;
        params.stage2.output_size = w.max(h);
        let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
        let worst = farthest(&out.letters[0].fitted_joints, &l.template);
        assert!(
            worst < 1.0,
            "{ch}: a joint fitted {worst:.2} px from where it stood"
        );
    }
}

/// Two `I`s drawn with the layout's one stroke, the second twice as large
/// (as Stage 1 often leaves a letter): with `weight_follows_size` 0 both get
/// the same stroke, with 1 the larger one is drawn twice as bold (the font's
/// proportions kept), with 0.5 √2 as bold; the smaller, at the layout's own
/// size, keeps the layout's stroke throughout.
#[test]
fn a_letters_weight_follows_its_size() {
    let s = 4.0;
    let mut small = letter('I', s, (40.0, 40.0), |p| p);
    let mut large = letter('I', 2.0 * s, (120.0, 20.0), |p| p);
    let stroke = (STROKE_FONT * s) as f32;
    small.stroke_radius = stroke;
    large.stroke_radius = stroke;
    let inp = input(260, 240, vec![small, large], |_, _| false);
    let mut params = Params::default();
    params.stage2.fill = 0.0;
    params.stage2.radius_factors = vec![1.0];
    for (gamma, ratio) in [(0.0, 1.0), (0.5, 2f64.sqrt()), (1.0, 2.0)] {
        params.stage2.weight_follows_size = gamma;
        let out = match realize(&inp, &settings(&params), &SkeletonScorer::new()) {
            Ok(out) => out,
            Err(e) => panic!("realize failed: {e}"),
        };
        let (a, b) = (f64::from(out.letters[0].radius), f64::from(out.letters[1].radius));
        assert_approx(a, f64::from(stroke), 0.05 * f64::from(stroke));
        assert_approx(b / a, ratio, 0.05 * ratio);
    }
}

/// An `L` whose foot runs through the middle of an `I`, both as the font
/// draws them (L: stem x = 58, y 26..152, foot y = 152, x 58..130; I: stem
/// x = 94, y 89..215), realised with `crossings`, unfilled.
fn crossing_l_and_i(crossings: Crossings) -> Stage2Output {
    let s = 6.0;
    let el = letter('L', s, (40.0, 20.0), |p| p);
    let i = letter('I', s, (70.0, 83.0), |p| p);
    let inp = input(240, 240, vec![el, i], |_, _| false);
    let mut params = Params::default();
    params.stage2.fill = 0.0;
    params.stage2.crossings = crossings;
    match realize(&inp, &settings(&params), &SkeletonScorer::new()) {
        Ok(out) => out,
        Err(e) => panic!("realize failed: {e}"),
    }
}

/// Pixels of the L's foot (row 152) and of the I's stem (column 94) that
/// their glyphs miss.
fn foot_and_stem_missing(out: &Stage2Output) -> (usize, usize) {
    let foot = (64..124)
        .filter(|&x| !out.letters[0].glyph.contains(x, 152))
        .count();
    let stem = (95..209)
        .filter(|&y| !out.letters[1].glyph.contains(94, y))
        .count();
    (foot, stem)
}

/// Cut along their regions' boundary, both letters lose their stroke where
/// the other crosses it; overprinted, each keeps its whole stroke through
/// the crossing, in one piece.
#[test]
fn crossing_letters_overprint_their_whole_strokes() {
    let (foot, stem) = foot_and_stem_missing(&crossing_l_and_i(Crossings::Cut));
    assert!(foot > 0 && stem > 0, "cut letters lose the crossing");
    let over = crossing_l_and_i(Crossings::Overprint);
    assert_eq!(
        foot_and_stem_missing(&over),
        (0, 0),
        "both run unbroken through the crossing"
    );
    for l in &over.letters {
        assert_eq!(l.glyph.counters(0.0), 0);
        let mut g = l.glyph.clone();
        let area = g.area();
        g.drop_islands(0.5);
        assert_eq!(g.area(), area, "one piece, not cut in two");
    }
}

/// Knocked out, the later letter (the `I`) runs whole over the `L`, whose
/// foot stops a white outline short of it on both sides and goes on beyond.
#[test]
fn a_knocked_out_crossing_keeps_the_later_letter_whole_with_a_white_outline() {
    let out = crossing_l_and_i(Crossings::Knockout);
    let (foot, stem) = foot_and_stem_missing(&out);
    assert_eq!(stem, 0, "the I runs unbroken over the L");
    assert!(foot > 0, "the L's foot is cut where the I passes over it");
    let (l, i) = (&out.letters[0].glyph, &out.letters[1].glyph);
    assert!(
        l.contains(70, 152) && l.contains(115, 152),
        "the foot goes on past the I"
    );
    // The white outline: no pixel of the L within the band's width of the I.
    let outline = f64::from(product().band_width) * 240.0 / f64::from(product().reference_size);
    for (x, y) in l.pixels() {
        for (ix, iy) in i.pixels() {
            let d = ((x as f64 - ix as f64).powi(2) + (y as f64 - iy as f64).powi(2)).sqrt();
            assert!(d > outline, "L pixel ({x}, {y}) is {d:.2} px from the I");
        }
    }
}

/// An outline font's `L` whose foot runs through an `I` (DejaVu Sans, both
/// pinned where the layout put them, unfilled, the occupancy their two
/// outlines): cut, each loses its outline where the other's region takes
/// it; overprinted, each glyph holds its whole outline.
#[test]
fn crossing_outline_letters_overprint_their_whole_outlines() {
    let font = crate::font::SkeletonFont::load("DejaVu Sans", 1.6).expect("a shipped font");
    let s = 10.0;
    let (w, h) = (300, 300);
    let mut letters = Vec::new();
    let mut fills = Vec::new();
    for (ch, at) in [('L', Point::new(40.0, 30.0)), ('I', Point::new(95.0, 110.0))] {
        let (l, px) = pinned_outline_letter(&font, ch, s, at);
        fills.push(crate::font::outline::fill_nonzero(&px, w, h));
        letters.push(l);
    }
    let both = |i: usize| fills[0][i] && fills[1][i];
    assert!((0..w * h).any(both), "the test letters cross");
    let inp = input(w, h, letters, |x, y| fills[0][y * w + x] || fills[1][y * w + x]);
    let missing = |crossings: Crossings| {
        let mut params = Params::default();
        params.stage2.fill = 0.0;
        params.stage2.output_size = w.max(h);
        params.stage2.crossings = crossings;
        let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
        (0..2)
            .map(|k| {
                (0..w * h)
                    .filter(|&i| fills[k][i] && !out.letters[k].glyph.contains(i % w, i / w))
                    .count()
            })
            .collect::<Vec<_>>()
    };
    let cut = missing(Crossings::Cut);
    assert!(cut.iter().all(|&m| m > 0), "cut, both lose the crossing: {cut:?}");
    let over = missing(Crossings::Overprint);
    assert_eq!(over, vec![0, 0], "overprinted, each keeps its whole outline");
}

/// A DejaVu Sans `l` that Stage 1 bent into an arc (its middle 24 px to the
/// right, its ends in place), unfilled: with `bend` 0 Stage 2 draws the
/// font's straight stem placed on the arc's mass; with `bend` 1 the font's
/// outline follows the arc, and the stem keeps its width on the way.
#[test]
fn an_outline_letter_follows_its_skeletons_bends() {
    let font = crate::font::SkeletonFont::load("DejaVu Sans", 1.6).expect("a shipped font");
    let (w, h) = (320, 420);
    let (mut l, _) = pinned_outline_letter(&font, 'l', 12.0, Point::new(120.0, 30.0));
    l.pinned = false;
    let stem = super::geom::bounds(&l.template).expect("joints");
    let (y0, y1) = (stem.y0, stem.y1);
    assert!(y1 - y0 > 100.0, "a tall stem: {y0}..{y1}");
    let arc = 24.0;
    l.joints = l
        .template
        .iter()
        .map(|p| {
            let t = (p.y - y0) / (y1 - y0);
            Point::new(p.x + arc * 4.0 * t * (1.0 - t), p.y)
        })
        .collect();
    let inp = input(w, h, vec![l], |_, _| true);
    // Each glyph row's ink: (centre, width), at a fraction of the glyph's height.
    let rows = |bend: f64| {
        let mut params = Params::default();
        params.stage2.fill = 0.0;
        params.stage2.bend = bend;
        params.stage2.output_size = w.max(h);
        let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
        let g = out.letters[0].glyph.clone();
        [0.12, 0.5, 0.88].map(|f| {
            let y = g.y0 + (f * g.height as f64) as usize;
            let xs: Vec<usize> = (g.x0..g.x0 + g.width).filter(|&x| g.contains(x, y)).collect();
            let (lo, hi) = (xs[0] as f64, *xs.last().expect("ink on the row") as f64 + 1.0);
            ((lo + hi) / 2.0, hi - lo)
        })
    };
    let straight = rows(0.0);
    let bent = rows(1.0);
    let lean = |r: [(f64, f64); 3]| r[1].0 - (r[0].0 + r[2].0) / 2.0;
    assert!(lean(straight).abs() < 3.0, "bend 0: a straight stem {straight:?}");
    assert!(
        lean(bent) > 0.5 * arc,
        "bend 1: the stem follows the arc {bent:?}"
    );
    for k in 0..3 {
        let (a, b) = (straight[k].1, bent[k].1);
        assert!(
            (b - a).abs() <= 0.2 * a,
            "row {k}: the stem keeps its width ({a} → {b})"
        );
    }
}

/// A path element's points (none for a close).
fn el_points(el: &kurbo::PathEl) -> Vec<Point> {
    match *el {
        kurbo::PathEl::MoveTo(p) | kurbo::PathEl::LineTo(p) => vec![p],
        kurbo::PathEl::QuadTo(a, b) => vec![a, b],
        kurbo::PathEl::CurveTo(a, b, c) => vec![a, b, c],
        kurbo::PathEl::ClosePath => Vec::new(),
    }
}

/// An outline letter bent by Stage 1 (a DejaVu Sans `e` whose skeleton is
/// swirled) keeps the font's curves in its path: Béziers carried with the
/// bones, a few per curve of the font, that fill the glyph's own pixels; and
/// filled, the fill beyond the outline is added to those curves.
#[test]
fn a_bent_outline_letters_path_is_the_fonts_curves_carried() {
    let font = crate::font::SkeletonFont::load("DejaVu Sans", 1.6).expect("a shipped font");
    let (w, h) = (360, 360);
    let (mut l, _) = pinned_outline_letter(&font, 'e', 12.0, Point::new(90.0, 60.0));
    l.pinned = false;
    let c = Point::new(170.0, 200.0);
    l.joints = l
        .template
        .iter()
        .map(|&p| {
            let d = p - c;
            let a = 0.004 * d.hypot();
            let (s, co) = a.sin_cos();
            c + kurbo::Vec2::new(co * d.x - s * d.y, s * d.x + co * d.y)
        })
        .collect();
    let own = font.glyph('e').expect("the glyph").curves.elements().len();
    for fill in [0.0, 1.0] {
        let inp = input(w, h, vec![l.clone()], |_, _| true);
        let mut params = Params::default();
        params.stage2.fill = fill;
        params.stage2.output_size = w.max(h);
        let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
        let letter = &out.letters[0];
        let path = kurbo::BezPath::from_svg(&letter.path).expect("path data");
        let curves = path
            .elements()
            .iter()
            .filter(|e| matches!(e, kurbo::PathEl::CurveTo(..)))
            .count();
        assert!(curves > 0, "fill {fill}: Béziers");
        let drawn = fill_path_data(&letter.path, w, h);
        let g = &letter.glyph;
        let (mut both, mut either) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let (a, b) = (drawn[y * w + x], g.contains(x, y));
                both += usize::from(a && b);
                either += usize::from(a || b);
            }
        }
        let iou = both as f64 / either.max(1) as f64;
        assert!(iou > 0.98, "fill {fill}: the path fills the glyph (IoU {iou:.3})");
        if fill == 0.0 {
            // Unfilled, the path is the carried curves alone.
            assert!(
                path.elements().len() <= 6 * own,
                "{} elements for the font's {own}",
                path.elements().len()
            );
        }
    }
}

/// Path data filled with the non-zero rule on a `w`×`h` grid.
fn fill_path_data(d: &str, w: usize, h: usize) -> Vec<bool> {
    let path = kurbo::BezPath::from_svg(d).expect("path data");
    let mut segments = Vec::new();
    let (mut at, mut start) = (Point::ZERO, Point::ZERO);
    kurbo::flatten(&path, 0.05, |el| match el {
        kurbo::PathEl::MoveTo(p) => (at, start) = (p, p),
        kurbo::PathEl::LineTo(p) => {
            segments.push([at, p]);
            at = p;
        }
        kurbo::PathEl::ClosePath => {
            segments.push([at, start]);
            at = start;
        }
        _ => {}
    });
    crate::font::outline::fill_nonzero(&segments, w, h)
}

/// An outline letter whose outline runs past the occupancy (here cut off by
/// its right third) is still drawn from the font's curves, clipped to the
/// occupancy's outline as its glyph is kept to it: the curves, filled within
/// the clip, are the glyph.
#[test]
fn an_outline_letter_past_the_occupancy_is_its_curves_clipped() {
    let font = crate::font::SkeletonFont::load("DejaVu Sans", 1.6).expect("a shipped font");
    let (w, h) = (360, 360);
    let (l, outline_px) = pinned_outline_letter(&font, 'o', 12.0, Point::new(90.0, 60.0));
    let xs: Vec<f64> = outline_px.iter().flatten().map(|p| p.x).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let cut = lo + (hi - lo) * 2.0 / 3.0;
    // The occupancy alone (not the strokes' union that `input` adds).
    let inp = Stage2Input {
        width: w,
        height: h,
        occupancy: (0..w * h)
            .map(|i| if ((i % w) as f64 + 0.5) < cut { 1.0 } else { 0.0 })
            .collect(),
        letters: vec![l],
    };
    let mut params = Params::default();
    params.stage2.fill = 0.0;
    params.stage2.output_size = w.max(h);
    let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
    let letter = &out.letters[0];
    assert!(letter.clipped, "clipped to the occupancy");
    assert!(!out.occupied_path.is_empty(), "the occupancy's outline");
    let path = kurbo::BezPath::from_svg(&letter.path).expect("path data");
    assert!(
        path.elements()
            .iter()
            .any(|e| matches!(e, kurbo::PathEl::QuadTo(..) | kurbo::PathEl::CurveTo(..))),
        "the font's curves"
    );
    let (drawn, clip) = (
        fill_path_data(&letter.path, w, h),
        fill_path_data(&out.occupied_path, w, h),
    );
    let g = &letter.glyph;
    let (mut both, mut either, mut cut_off) = (0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let a = drawn[y * w + x] && clip[y * w + x];
            let b = g.contains(x, y);
            both += usize::from(a && b);
            either += usize::from(a || b);
            cut_off += usize::from(drawn[y * w + x] && !clip[y * w + x]);
        }
    }
    let iou = both as f64 / either.max(1) as f64;
    assert!(iou > 0.98, "the clipped curves are the glyph (IoU {iou:.3})");
    assert!(
        cut_off > 100,
        "the clip takes the outline's right part off ({cut_off} px)"
    );
    // The SVG clips the letter to the occupancy's outline, and the PNG, drawn
    // from the same paths, is the glyph.
    let glyph = letter.glyph.clone();
    let c = crate::realize::Calligram {
        size: w,
        output: out,
        stage2_ms: 0.0,
    };
    let export = crate::params::ExportParams::default();
    let svg = crate::export::svg(&c, &export, "o");
    assert!(svg.contains(r#"<clipPath id="occupancy">"#) && svg.contains(r#"clip-path="url(#occupancy)""#));
    let png = crate::export::render_png(&c, &export, w).expect("a PNG");
    let (mut both, mut either) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let dark = png.pixel(x as u32, y as u32).expect("in the image").red() < 128;
            both += usize::from(dark && glyph.contains(x, y));
            either += usize::from(dark || glyph.contains(x, y));
        }
    }
    let iou = both as f64 / either.max(1) as f64;
    assert!(iou > 0.97, "the PNG is the glyph (IoU {iou:.3})");
    // An SVG renderer (resvg) draws the SVG's clip the same.
    let tree = crate::export::parse_svg(&svg).expect("a valid SVG");
    let mut other = resvg::tiny_skia::Pixmap::new(w as u32, h as u32).expect("a pixmap");
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::identity(),
        &mut other.as_mut(),
    );
    let (mut both, mut either) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let dark =
                |p: &resvg::tiny_skia::Pixmap| p.pixel(x as u32, y as u32).is_some_and(|c| c.red() < 128);
            both += usize::from(dark(&png) && dark(&other));
            either += usize::from(dark(&png) || dark(&other));
        }
    }
    let iou = both as f64 / either.max(1) as f64;
    assert!(iou > 0.99, "resvg draws the SVG as the PNG is (IoU {iou:.3})");
    // Within the occupancy, no clip.
    let inp = input(
        w,
        h,
        vec![pinned_outline_letter(&font, 'o', 12.0, Point::new(90.0, 60.0)).0],
        |_, _| true,
    );
    let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
    assert!(!out.letters[0].clipped && out.occupied_path.is_empty());
}

/// A Hershey letter: `bend` 0 draws the template as the fit placed it, 1
/// Stage 1's bent skeleton, 0.5 half way.
#[test]
fn bend_draws_a_skeleton_letter_from_its_template_to_stage1s_skeleton() {
    let (w, h) = (200, 200);
    let template = vec![
        Point::new(100.0, 40.0),
        Point::new(100.0, 100.0),
        Point::new(100.0, 160.0),
    ];
    let joints = vec![
        Point::new(100.0, 40.0),
        Point::new(130.0, 100.0),
        Point::new(100.0, 160.0),
    ];
    let letter = LetterInput {
        ch: 'l',
        joints: joints.clone(),
        template,
        edges: vec![[0, 1], [1, 2]],
        frame: frame(10.0, Point::new(90.0, 40.0), 10.0),
        support: Vec::new(),
        stroke_radius: 6.0,
        radii: Vec::new(),
        pinned: false,
        outline: Vec::new(),
        curves: kurbo::BezPath::new(),
    };
    let inp = input(w, h, vec![letter], |_, _| true);
    let middle = |bend: f64| {
        let mut params = Params::default();
        params.stage2.fill = 0.0;
        params.stage2.bend = bend;
        params.stage2.output_size = w;
        let out = realize(&inp, &settings(&params), &SkeletonScorer::new()).expect("valid input");
        let j = &out.letters[0].fitted_joints;
        (
            j[1].x - (j[0].x + j[2].x) / 2.0,
            out.letters[0].glyph.contains(128, 100),
        )
    };
    let (m0, ink0) = middle(0.0);
    let (m5, _) = middle(0.5);
    let (m1, ink1) = middle(1.0);
    // The fit keeps the template's joints inside the support's hull, which
    // bows the ends in a little towards the arc.
    assert!(m0.abs() < 8.0, "bend 0: the template as the fit placed it ({m0})");
    assert!((m1 - 30.0).abs() < 1e-9, "bend 1: Stage 1's joint ({m1})");
    assert!((m5 - (m0 + m1) / 2.0).abs() < 1e-9, "bend 0.5: half way ({m5})");
    assert!(!ink0 && ink1, "the glyph is drawn from the joints it keeps");
}

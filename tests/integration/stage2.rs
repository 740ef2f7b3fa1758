//! Stage 2 and export on real Stage 1 output: regions, readability of
//! undeformed layouts, SVG against PNG, letter crops.

use telligram::{Calligram, MaskRect, Params, Pipeline, Scorer};

fn realized(text: &str, prompt: &str, steps: usize, size: usize) -> (Pipeline, Calligram) {
    realized_with(text, prompt, steps, size, Params::default())
}

/// [`realized`] from `params` instead of the defaults.
fn realized_with(
    text: &str,
    prompt: &str,
    steps: usize,
    size: usize,
    mut params: Params,
) -> (Pipeline, Calligram) {
    params.stage1.steps = steps.max(1);
    params.stage2.output_size = size;
    if steps == 0 {
        // No step: the letters as laid out in a row, each its template.
        params.stage1.figure_start = false;
    }
    let mut run = Pipeline::new(text, prompt, 11, params).unwrap();
    for _ in 0..steps {
        run.stage1.step().unwrap();
    }
    let scorer = Scorer::embedded().unwrap();
    let c = telligram::realize(&run.stage1.arrangement(), &scorer).unwrap();
    (run, c)
}

#[test]
fn regions_partition_the_occupancy_and_the_band_separates_letters() {
    // Cut crossings: every glyph within its own region, the band between them
    // (overprinted crossings are the stage 2 unit tests').
    let mut params = Params::default();
    params.stage2.crossings = telligram::Crossings::Cut;
    let (run, c) = realized_with("camel", "camel", 150, 512, params);
    let occ = run.stage1.occupancy_at(0, 512);
    let out = &c.output;
    for (i, (&o, &l)) in occ.iter().zip(&out.labels).enumerate() {
        if o > 0.5 {
            assert!(
                l >= 0 && (l as usize) < out.letters.len(),
                "pixel {i} occupied but labelled {l}"
            );
        } else {
            assert_eq!(l, -1, "pixel {i} unoccupied but labelled {l}");
        }
    }
    // No glyph pixel of one letter 4-touches a glyph pixel of another.
    let n = 512;
    let mut owner = vec![-1i32; n * n];
    for (k, l) in out.letters.iter().enumerate() {
        for (x, y) in l.glyph.pixels() {
            assert_eq!(
                owner[y * n + x],
                -1,
                "glyphs {k} and {} overlap",
                owner[y * n + x]
            );
            owner[y * n + x] = k as i32;
        }
    }
    for y in 0..n {
        for x in 0..n - 1 {
            let (a, b) = (owner[y * n + x], owner[y * n + x + 1]);
            assert!(
                a < 0 || b < 0 || a == b,
                "letters {a} and {b} touch at ({x}, {y})"
            );
            if y + 1 < n {
                let c = owner[(y + 1) * n + x];
                assert!(
                    a < 0 || c < 0 || a == c,
                    "letters {a} and {c} touch at ({x}, {y})"
                );
            }
        }
    }
    assert!(
        out.letters.iter().all(|l| l.glyph.area() > 0),
        "a letter was erased"
    );
}

#[test]
fn undeformed_layouts_come_out_readable() {
    let scorer = Scorer::embedded().unwrap();
    let (mut total, mut correct) = (0, 0);
    let mut misses = Vec::new();
    for (text, prompt) in [
        ("camel", "camel"),
        ("Telligram", "cat"),
        ("PACIFIC\nGRAPHICS", "elephant"),
        ("xyz 2026", "tree"),
    ] {
        let (_, c) = realized(text, prompt, 0, 1024);
        for l in &c.output.letters {
            let g = &l.glyph;
            let rect = MaskRect {
                x0: g.x0,
                y0: g.y0,
                width: g.width,
                height: g.height,
                ink: &g.ink,
            };
            let crop = telligram::crop_ink(&rect);
            let (best, _) = scorer.classify(&crop).unwrap()[0];
            total += 1;
            // Judged as a reader judges a lone glyph: either case, and 'l' and
            // 'I' (the same vertical bar in the skeleton font) count alike.
            let twins =
                telligram::class_index(best).is_some_and(|k| telligram::readable_classes(l.ch).contains(&k));
            if twins {
                correct += 1;
            } else {
                misses.push(format!("{}->{}", l.ch, best));
            }
        }
    }
    let acc = correct as f64 / total as f64;
    eprintln!("undeformed readability: {correct}/{total} = {acc:.3}; misses {misses:?}");
    assert!(
        acc >= 0.95,
        "only {correct} of {total} letters read correctly: {misses:?}"
    );
}

/// `glyph`'s ink inside region `k` of `out` outside the band, cropped.
fn own_part(glyph: &telligram::BoxMask, out: &telligram::Stage2Output, k: usize) -> telligram::BoxMask {
    let mut own = glyph.clone();
    for (i, ink) in own.ink.iter_mut().enumerate() {
        let p = (glyph.y0 + i / glyph.width) * out.width + glyph.x0 + i % glyph.width;
        *ink = *ink && out.labels[p] == k as i32 && !out.band[p];
    }
    own.cropped()
}

#[test]
fn stage2_keeps_every_counter_of_the_template() {
    // Counters each skeleton letter has (Hershey Simplex); Stage 2 must not
    // close one, whatever radius the scorer would like.
    let holes = [
        ('a', 1),
        ('e', 1),
        ('o', 1),
        ('b', 1),
        ('d', 1),
        ('p', 1),
        ('q', 1),
        ('g', 1),
        ('8', 2),
        ('B', 2),
        ('O', 1),
        ('D', 1),
        ('R', 1),
        ('A', 1),
    ];
    let mut checked = 0;
    for (text, prompt, steps) in [
        ("aeobdpqg", "fish", 0),
        ("8BODRA", "heart", 0),
        ("aeobdpqg", "fish", 60),
    ] {
        let (_, c) = realized(text, prompt, steps, 1024);
        for (k, l) in c.output.letters.iter().enumerate() {
            let Some(&(_, want)) = holes.iter().find(|(ch, _)| *ch == l.ch) else {
                continue;
            };
            // The glyph within its own region, the band left out: where its
            // stroke overprints a neighbour's (`stage2.crossings`) the glyph's
            // box grows, but none of its counters does, and a counter is
            // measured against the box.
            let got = own_part(&l.glyph, &c.output, k).counters(telligram::MIN_COUNTER_FRACTION);
            if steps == 0 {
                assert!(
                    got >= want,
                    "{text}: '{}' has {got} open counters, its template {want} (radius {})",
                    l.ch,
                    l.radius
                );
            }
            // Whatever Stage 1 did, the chosen radius never has fewer counters than the thinnest candidate.
            let thinnest = l
                .candidates
                .iter()
                .find(|c| c.readability > 0.0 || c.coverage > 0.0)
                .map_or(0, |c| c.counters);
            let chosen = l
                .candidates
                .iter()
                .find(|c| c.radius == l.radius)
                .map_or(0, |c| c.counters);
            assert!(
                chosen >= thinnest,
                "{text}: '{}' chose a radius that closes a counter",
                l.ch
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} letters checked");
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let i = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let u = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    if u == 0 {
        1.0
    } else {
        i as f64 / u as f64
    }
}

#[test]
fn svg_rasterised_with_resvg_matches_the_png() {
    for (text, prompt) in [
        ("camel", "camel"),
        ("elephant", "elephant"),
        ("ART\nDECO", "violin"),
    ] {
        let (_, c) = realized(text, prompt, 120, 768);
        let mut ep = Params::default().export;
        ep.png_size = 768;
        let svg = telligram::calligram_svg(&c, &ep, text);
        assert!(!svg.contains("<image"), "the SVG must not embed a raster");
        let tree =
            resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).expect("the SVG parses");
        let mut pm = resvg::tiny_skia::Pixmap::new(768, 768).unwrap();
        resvg::render(&tree, resvg::tiny_skia::Transform::identity(), &mut pm.as_mut());
        let from_svg: Vec<bool> = pm.pixels().iter().map(|p| p.red() < 128).collect();
        let png = telligram::render_png(&c, &ep, 768).unwrap();
        let from_png: Vec<bool> = png.pixels().iter().map(|p| p.red() < 128).collect();
        let v = iou(&from_svg, &from_png);
        // And both against the glyph masks themselves.
        let mut masks = vec![false; 768 * 768];
        for l in &c.output.letters {
            for (x, y) in l.glyph.pixels() {
                masks[y * 768 + x] = true;
            }
        }
        let vm = iou(&from_png, &masks);
        eprintln!("{text}: IoU(svg, png) = {v:.4}, IoU(png, masks) = {vm:.4}");
        assert!(v >= 0.97, "{text}: IoU {v}");
        assert!(vm >= 0.95, "{text}: PNG vs glyph masks IoU {vm}");
    }
}

#[test]
fn letter_crops_are_named_in_reading_order() {
    let (_, c) = realized("Hi!\nyo", "cat", 5, 256);
    let crops = telligram::letter_crops(&c);
    let names: Vec<&str> = crops.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "000_H.png",
            "001_i.png",
            "002_U0021.png",
            "003_y.png",
            "004_o.png"
        ]
    );
    for (_, img) in &crops {
        assert!(img.pixels().any(|p| p[0] < 128), "an empty crop");
    }
}

#[test]
fn thick_regions_get_larger_radii_and_no_letter_is_erased() {
    let (_, c) = realized("camel", "camel", 300, 1024);
    let smallest = c
        .output
        .letters
        .iter()
        .map(|l| l.candidates.first().map(|c| c.radius).unwrap_or(0.0))
        .fold(f32::INFINITY, f32::min);
    assert!(c.output.letters.iter().all(|l| l.glyph.area() > 0));
    assert!(
        c.output.letters.iter().any(|l| l.radius > smallest),
        "every letter took the thinnest radius"
    );
}

/// A saved project realises from its plain data alone: with its silhouette
/// file deleted (nothing to build a prior from) the files match what
/// `generate` wrote from the live run, byte for byte, and the IoU is the one
/// the project saved.
#[test]
fn a_saved_project_realises_without_its_silhouette() {
    let dir = std::env::temp_dir().join(format!("telligram-realize-plain-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shape = dir.join("blob.svg");
    std::fs::write(
        &shape,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><ellipse cx="5" cy="5" rx="4.5" ry="3"/></svg>"#,
    )
    .unwrap();
    let mut params = Params::default();
    params.stage1.steps = 40;
    params.stage1.resolution = 64;
    params.stage2.output_size = 256;
    let run = telligram::Run {
        text: "OX".into(),
        silhouette: telligram::Silhouette::File(shape.clone()),
        seed: 3,
        params,
        ..Default::default()
    };
    let scorer = Scorer::embedded().unwrap();
    let generated = dir.join("generated");
    let first = telligram::run_job(&run, false, &generated, &scorer, &mut |_| {}).unwrap();
    assert!(first.iou_final.is_some());

    std::fs::remove_file(&shape).unwrap();
    let project = telligram::ProjectFile::load(&generated.join("project.json")).unwrap();
    let again = dir.join("realized");
    let second = telligram::realize_project(&project, None, &again, &scorer).unwrap();
    assert!(second.realized);
    assert_eq!(
        second.iou_final, first.iou_final,
        "realize reports the IoU the project saved, without the silhouette"
    );
    let mut files: Vec<String> = ["calligram.svg", "calligram.png", "occupancy.png"]
        .map(String::from)
        .to_vec();
    for e in std::fs::read_dir(generated.join("letters")).unwrap() {
        files.push(format!("letters/{}", e.unwrap().file_name().to_string_lossy()));
    }
    assert_eq!(files.len(), 5, "{files:?}");
    for f in &files {
        assert_eq!(
            std::fs::read(generated.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f} differs between generate and realize"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The undeformed layout of `text` in a solid occupancy (every letter's box
/// and the space around it occupied, as a figure that fills the canvas) —
/// realised with `fill` and everything else at the defaults.
fn realized_in_solid(text: &str, fill: f64) -> telligram::Stage2Output {
    let mut params = Params::default();
    params.stage1.steps = 1;
    params.stage1.figure_start = false; // the row, in a solid box around it
    params.stage2.output_size = 768;
    params.stage2.fill = fill;
    let run = Pipeline::new(text, "camel", 0, params.clone()).unwrap();
    let mut input = telligram::stage2_input(&run.stage1.arrangement(), 768);
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for l in &input.letters {
        for p in &l.joints {
            (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
        }
    }
    let pad = 3.0 * f64::from(input.letters[0].stroke_radius);
    for (i, o) in input.occupancy.iter_mut().enumerate() {
        let (x, y) = ((i % 768) as f64 + 0.5, (i / 768) as f64 + 0.5);
        *o = if x > x0 - pad && x < x1 + pad && y > y0 - pad && y < y1 + pad {
            1.0
        } else {
            0.0
        };
    }
    let scorer = Scorer::embedded().unwrap();
    let config = telligram::stage2_config(&params).unwrap();
    telligram::realize_stage2(&input, &config, &scorer).unwrap()
}

/// The paper runs strictly between two ink runs along one line of a glyph
/// (`row`: a row at `frac` of its box height, else a column at `frac` of its width).
fn gaps(g: &telligram::BoxMask, row: bool, frac: f64) -> Vec<(usize, usize)> {
    let (len, at) = if row {
        (g.width, ((g.height as f64 * frac) as usize).min(g.height - 1))
    } else {
        (g.height, ((g.width as f64 * frac) as usize).min(g.width - 1))
    };
    let ink = |i: usize| {
        if row {
            g.ink[at * g.width + i]
        } else {
            g.ink[i * g.width + at]
        }
    };
    let mut out = Vec::new();
    let mut last_ink: Option<usize> = None;
    for i in 0..len {
        if ink(i) {
            if let Some(l) = last_ink {
                if i > l + 1 {
                    out.push((l + 1, i));
                }
            }
            last_ink = Some(i);
        }
    }
    out
}

#[test]
fn filled_glyphs_keep_their_counters_and_the_gaps_between_their_strokes() {
    // Lines across each letter that cross its strokes where the paper
    // between them is the letter's own negative space: legs of n and m, arms
    // of E, the mouth of c (columns), the counters of e and B.
    let lines: [(char, bool, f64); 8] = [
        ('n', true, 0.6),
        ('n', true, 0.85),
        ('m', true, 0.6),
        ('m', true, 0.85),
        ('E', false, 0.5),
        ('E', false, 0.8),
        ('c', false, 0.75),
        ('e', true, 0.3),
    ];
    let text = "nmEceB";
    let thin = realized_in_solid(text, 0.0);
    let filled = realized_in_solid(text, 1.0);
    for (t, f) in thin.letters.iter().zip(&filled.letters) {
        let (tc, fc) = (
            t.glyph.counters(telligram::MIN_COUNTER_FRACTION),
            f.glyph.counters(telligram::MIN_COUNTER_FRACTION),
        );
        assert!(fc >= tc, "'{}': {fc} open counters filled, {tc} thin", t.ch);
        assert!(
            f.glyph.area() >= t.glyph.area(),
            "'{}' lost ink: {} px against {} thin",
            t.ch,
            f.glyph.area(),
            t.glyph.area()
        );
        for &(ch, row, frac) in lines.iter().filter(|l| l.0 == t.ch) {
            let want = gaps(&t.glyph, row, frac);
            assert!(!want.is_empty(), "'{ch}': the thin glyph has no gap at {frac}");
            for (a, b) in want {
                // The same paper in image coordinates, looked for in the filled glyph.
                let open = (a..b).any(|i| {
                    let (x, y) = if row {
                        (
                            t.glyph.x0 + i,
                            t.glyph.y0 + (t.glyph.height as f64 * frac) as usize,
                        )
                    } else {
                        (
                            t.glyph.x0 + (t.glyph.width as f64 * frac) as usize,
                            t.glyph.y0 + i,
                        )
                    };
                    !f.glyph.contains(x, y)
                });
                assert!(open, "'{ch}': the gap {a}..{b} at {frac} was filled");
            }
        }
    }
    // The word fills (a letter as tight as `e`, whose counter leaves no room,
    // may not). Measured at the defaults: 1.59× with the gaps narrowing
    // beyond the centred fill (since 2026-12-24), 1.48× before; 1.58× when
    // the thin strokes were drawn at 0.6–0.8 of the Stage 1 stroke, before
    // 2026-12-18.
    let area = |o: &telligram::Stage2Output| o.letters.iter().map(|l| l.glyph.area()).sum::<usize>();
    assert!(
        area(&filled) as f64 >= 1.3 * area(&thin) as f64,
        "the word did not fill: {} px against {} thin",
        area(&filled),
        area(&thin)
    );
    let want_counters = [('e', 1), ('B', 2)];
    for (ch, n) in want_counters {
        let l = filled.letters.iter().find(|l| l.ch == ch).unwrap();
        assert!(
            l.glyph.counters(telligram::MIN_COUNTER_FRACTION) >= n,
            "'{ch}' lost a counter"
        );
    }
}

#[test]
fn the_fill_setting_moves_coverage_monotonically() {
    let mut params = Params::default();
    params.stage1.steps = 150;
    params.stage2.output_size = 512;
    // From the row: 150 steps leave room between the strokes for the fill
    // (started in the figure, camel seed 1's thin strokes already cover 0.92
    // of its occupancy).
    params.stage1.figure_start = false;
    let mut run = Pipeline::new("camel", "camel", 1, params).unwrap();
    for _ in 0..150 {
        run.stage1.step().unwrap();
    }
    let scorer = Scorer::embedded().unwrap();
    let input = telligram::stage2_input(&run.stage1.arrangement(), 512);
    let mut last = 0.0;
    let mut all = Vec::new();
    for fill in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let mut p = Params::default();
        p.stage2.fill = fill;
        let out = telligram::realize_stage2(&input, &telligram::stage2_config(&p).unwrap(), &scorer).unwrap();
        let covered: usize = out
            .letters
            .iter()
            .map(|l| {
                l.glyph
                    .pixels()
                    .filter(|&(x, y)| out.occupied[y * 512 + x])
                    .count()
            })
            .sum();
        let cov = covered as f64 / out.occupied_area as f64;
        all.push(cov);
        assert!(cov >= last - 1e-9, "coverage fell: {all:?}");
        last = cov;
    }
    // Measured at the defaults: 0.808 → 0.809 → 0.811 (0.5) → 0.828 (0.75,
    // centred) → 0.868 (1, the gaps narrowed to thin white lines; 0.841
    // before they narrowed, 2026-12-24); with the letters keeping Stage 1's
    // bends (`bend` 0.75) they cover most of this early occupancy at once;
    // 0.625 → 0.679 drawn from their templates (`bend` 0), 0.49 → 0.64 with
    // the one light stroke before 2026-12-22.
    assert!(all[4] > all[0] + 0.04, "fill did little: {all:?}");
}

#[test]
fn export_all_writes_each_variant_and_a_contact_sheet() {
    let dir = std::env::temp_dir().join(format!("telligram-variants-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut params = Params::default();
    params.stage1.steps = 30;
    params.stage1.resolution = 64;
    params.stage1.particles = 3;
    params.stage2.output_size = 256;
    params.export.png_size = 256;
    let run = telligram::Run {
        text: "OX".into(),
        silhouette: telligram::Silhouette::Prompt("ox".into()),
        seed: 1,
        params,
        ..Default::default()
    };
    let mut p = telligram::Pipeline::from_run(run.clone()).unwrap();
    while !p.stage1.is_done() {
        p.stage1.step().unwrap();
    }
    let state = p.stage1.state().clone();
    assert_eq!(state.particles.len(), 3);
    let scorer = Scorer::embedded().unwrap();
    let mut calls = Vec::new();
    let folders =
        telligram::export_variants(&run, &state, &dir, &scorer, &mut |done, n| calls.push((done, n)))
            .unwrap();
    assert_eq!(calls, vec![(0, 3), (1, 3), (2, 3), (3, 3)]);
    assert_eq!(folders.len(), 3);
    for (j, f) in folders.iter().enumerate() {
        assert_eq!(f, &dir.join(format!("variant-{}", j + 1)));
        for file in [
            "calligram.svg",
            "calligram.png",
            "report.json",
            "project.json",
            "occupancy.png",
        ] {
            assert!(f.join(file).is_file(), "{} has no {file}", f.display());
        }
        // Each variant's project is that particle alone, and it realises again.
        let saved = telligram::ProjectFile::load(&f.join("project.json")).unwrap();
        let alone = saved.project.state.clone().unwrap();
        assert_eq!(alone.particles.len(), 1);
        // JSON keeps the numbers to about their last bit: compared within 1e-9.
        let poses = |p: &telligram::ParticleState| -> Vec<f64> {
            p.letters
                .iter()
                .flat_map(|l| [l.pose.tx, l.pose.ty, l.pose.sx, l.pose.sy, l.pose.rot])
                .collect()
        };
        let (a, b) = (poses(&alone.particles[0]), poses(&state.particles[j]));
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9),
            "{a:?} vs {b:?}"
        );
        assert_eq!(saved.project.run.params.stage1.particles, 1);
    }
    let sheet = image::open(dir.join(telligram::CONTACT_SHEET)).unwrap();
    // Three variants: two columns, two rows of 384 px tiles and 16 px gaps.
    assert_eq!(
        (sheet.width(), sheet.height()),
        (2 * 384 + 3 * 16, 2 * 384 + 3 * 16)
    );
    // The particles differ, so their calligrams do.
    let a = std::fs::read(folders[0].join("calligram.svg")).unwrap();
    let b = std::fs::read(folders[1].join("calligram.svg")).unwrap();
    assert_ne!(a, b);
    // An empty state is refused with a message, and writes nothing.
    let empty = telligram::State {
        particles: Vec::new(),
        ..state
    };
    let other = dir.join("empty");
    let err = telligram::export_variants(&run, &empty, &other, &scorer, &mut |_, _| {}).unwrap_err();
    assert!(err.to_string().contains("no Stage 1 state"), "{err}");
    assert!(!other.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

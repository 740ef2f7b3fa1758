//! Stage 1: the fused renderer against the reference, pinning, the prior, and
//! end-to-end runs whose occupancy takes the prompt's shape.

use tch::{Kind, Tensor};
use telligram::{Condition, Mask, Params, Pipeline, RendererKind, ScorePrior, SilhouettePrior, UpdateRule};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random layout: `k` letters, each a chain of joints wandering from a random start.
/// Per-letter joints and edges.
type Letters = (Vec<Vec<[f32; 2]>>, Vec<Vec<[u32; 2]>>);

fn random_letters(rng: &mut Rng, k: usize, size: f64) -> Letters {
    let mut pts = Vec::new();
    let mut edges = Vec::new();
    for _ in 0..k {
        let n = 5 + (rng.next() * 10.0) as usize;
        let mut p = [rng.next() * size, rng.next() * size];
        let mut v = Vec::new();
        for _ in 0..n {
            v.push([p[0] as f32 + 0.123, p[1] as f32 + 0.321]);
            p[0] = (p[0] + (rng.next() - 0.5) * 4.0).clamp(-2.0, size + 2.0);
            p[1] = (p[1] + (rng.next() - 0.5) * 4.0).clamp(-2.0, size + 2.0);
        }
        let mut e: Vec<[u32; 2]> = (0..n as u32 - 1).map(|i| [i, i + 1]).collect();
        e.push([0, n as u32 / 2]); // a loop, as in 'o' or 'e'
        pts.push(v);
        edges.push(e);
    }
    (pts, edges)
}

#[test]
fn fused_renderer_matches_the_reference_in_value_and_gradient() {
    let mut rng = Rng(0x1234_5678);
    let (h, w) = (40, 48);
    for case in 0..4 {
        let (pts, edges) = random_letters(&mut rng, 3 + case, 40.0);
        let (radius, softness) = (1.2 + case as f64 * 0.6, 0.4 + case as f64 * 0.2);
        let canvas = telligram::FusedCanvas {
            width: w,
            height: h,
            radius: radius as f32,
            softness: softness as f32,
        };
        // Every other letter has a radius of its own per edge (an outline
        // font's thick and thin strokes), the rest the canvas's.
        let radii: Vec<Vec<f32>> = edges
            .iter()
            .enumerate()
            .map(|(k, e)| match (k + case) % 2 {
                0 => e.iter().map(|_| 0.5 + 1.3 * rng.next() as f32).collect(),
                _ => Vec::new(),
            })
            .collect();
        let geo: Vec<telligram::LetterGeom> = pts
            .iter()
            .zip(&edges)
            .zip(&radii)
            .map(|((p, e), r)| telligram::LetterGeom {
                points: p,
                edges: e,
                radii: r,
            })
            .collect();
        let fwd = telligram::render_fused(&canvas, &geo);

        let leaves: Vec<Tensor> = pts
            .iter()
            .map(|p| {
                Tensor::from_slice(&p.iter().flatten().copied().collect::<Vec<f32>>())
                    .reshape([-1, 2])
                    .set_requires_grad(true)
            })
            .collect();
        let reference = telligram::render_reference(&leaves, &edges, &radii, h, w, radius, softness);
        let ref_vals = Vec::<f32>::try_from(&reference.detach().reshape([-1])).unwrap();
        let max_err = fwd
            .alpha()
            .iter()
            .zip(&ref_vals)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(max_err <= 1e-4, "case {case}: value error {max_err}");

        // A random weighted loss through both.
        let weights: Vec<f32> = (0..ref_vals.len())
            .map(|_| rng.next() as f32 * 2.0 - 1.0)
            .collect();
        let wt = Tensor::from_slice(&weights).reshape(reference.size());
        (&reference * &wt).sum(Kind::Float).backward();
        let fused_grad = telligram::render_fused_backward(&canvas, &geo, &fwd, &weights);
        let mut scale = 0.0f64;
        let mut worst = 0.0f64;
        for (leaf, fg) in leaves.iter().zip(&fused_grad) {
            let rg = Vec::<f32>::try_from(&leaf.grad().reshape([-1])).unwrap();
            for (r, f) in rg.iter().zip(fg.iter().flatten()) {
                scale = scale.max(r.abs() as f64);
                worst = worst.max((r - f).abs() as f64);
            }
        }
        assert!(
            worst <= 1e-3 * scale.max(1e-6),
            "case {case}: gradient error {worst} (scale {scale})"
        );
    }
}

#[test]
fn fused_gradients_match_central_differences() {
    let mut rng = Rng(99);
    let (h, w) = (24, 24);
    let (pts, edges) = random_letters(&mut rng, 2, 22.0);
    let canvas = telligram::FusedCanvas {
        width: w,
        height: h,
        radius: 1.8,
        softness: 0.7,
    };
    let weights: Vec<f32> = (0..2 * h * w).map(|_| rng.next() as f32).collect();
    let loss = |p: &Vec<Vec<[f32; 2]>>| -> f64 {
        let geo: Vec<telligram::LetterGeom> = p
            .iter()
            .zip(&edges)
            .map(|(p, e)| telligram::LetterGeom {
                points: p,
                edges: e,
                radii: &[],
            })
            .collect();
        telligram::render_fused(&canvas, &geo)
            .alpha()
            .iter()
            .zip(&weights)
            .map(|(a, w)| (*a as f64) * (*w as f64))
            .sum()
    };
    let geo: Vec<telligram::LetterGeom> = pts
        .iter()
        .zip(&edges)
        .map(|(p, e)| telligram::LetterGeom {
            points: p,
            edges: e,
            radii: &[],
        })
        .collect();
    let fwd = telligram::render_fused(&canvas, &geo);
    let g = telligram::render_fused_backward(&canvas, &geo, &fwd, &weights);
    let step = 1e-2f32;
    for k in 0..pts.len() {
        for i in 0..pts[k].len() {
            for c in 0..2 {
                let mut plus = pts.clone();
                plus[k][i][c] += step;
                let mut minus = pts.clone();
                minus[k][i][c] -= step;
                let fd = (loss(&plus) - loss(&minus)) / (2.0 * step as f64);
                let an = g[k][i][c] as f64;
                assert!(
                    (fd - an).abs() <= 1e-3 * fd.abs().max(an.abs()).max(1.0) + 2e-3,
                    "letter {k} joint {i} coord {c}: fd {fd} vs analytic {an}"
                );
            }
        }
    }
}

#[test]
fn posterior_mean_at_small_t_is_the_silhouette() {
    let lib = telligram::Library::embedded().unwrap();
    let src = telligram::SilhouetteSource::from_prompt(lib, "elephant").unwrap();
    let mut masks: Vec<Mask> = src.rasterise(lib, 48, 0.08, 4).unwrap();
    masks.extend(
        telligram::SilhouetteSource::from_prompt(lib, "camel")
            .unwrap()
            .rasterise(lib, 48, 0.08, 2)
            .unwrap(),
    );
    let prior = SilhouettePrior::new("test", &masks, 0.02, tch::Device::Cpu).unwrap();
    let cond = Condition {
        prompt: "elephant".into(),
        guidance_scale: 0.0,
    };
    let ab = telligram::alpha_bar(0.05);
    for i in 0..masks.len() {
        let x0 = prior.library().get(i as i64).reshape([1, 1, 48, 48]);
        let eps = Tensor::randn([1, 1, 48, 48], (Kind::Float, tch::Device::Cpu));
        let xt = &x0 * ab.sqrt() + eps * (1.0 - ab).sqrt();
        let est = prior.predict_x0(&xt, ab, &cond).unwrap();
        let err = (est - &x0).abs().max().double_value(&[]);
        assert!(err < 1e-3, "entry {i}: max error {err}");
    }
}

#[test]
fn pinned_letters_do_not_move() {
    let mut params = Params::default();
    params.stage1.steps = 30;
    let mut run = Pipeline::new("camel", "camel", 3, params).unwrap();
    run.stage1.set_pinned(2, true).unwrap();
    let before = run.stage1.state().particles[0].letters.clone();
    for _ in 0..30 {
        run.stage1.step().unwrap();
    }
    let after = &run.stage1.state().particles[0].letters;
    assert_eq!(after[2].pose, before[2].pose);
    assert_eq!(after[2].joints, before[2].joints);
    let moved = (0..5)
        .filter(|&k| k != 2)
        .filter(|&k| after[k].pose != before[k].pose)
        .count();
    assert_eq!(moved, 4, "every unpinned letter should move");
}

#[test]
fn every_update_rule_runs_and_the_state_round_trips() {
    for rule in [UpdateRule::Direct, UpdateRule::Smoothed, UpdateRule::Hierarchical] {
        let mut params = Params::default();
        params.stage1.steps = 10;
        params.stage1.update = rule;
        params.stage1.particles = 2;
        let mut run = Pipeline::new("ab", "camel", 1, params).unwrap();
        for _ in 0..5 {
            run.stage1.step().unwrap();
        }
        let saved = serde_json::to_string(run.stage1.state()).unwrap();
        let snap = run.stage1.snapshot();
        assert_eq!(snap.iteration, 5);
        assert_eq!(snap.particles.len(), 2);
        assert!(snap.losses.total.is_finite());
        run.stage1.reset(None).unwrap();
        assert_eq!(run.stage1.state().iteration, 0);
        run.stage1
            .load_state(serde_json::from_str(&saved).unwrap())
            .unwrap();
        assert_eq!(run.stage1.state().iteration, 5);
        run.stage1.step().unwrap();
    }
}

#[test]
fn reference_renderer_drives_the_same_optimisation() {
    let mut params = Params::default();
    params.stage1.steps = 4;
    let mut a = Pipeline::new("ab", "camel", 5, params.clone()).unwrap();
    params.stage1.renderer = RendererKind::Reference;
    let mut b = Pipeline::new("ab", "camel", 5, params).unwrap();
    for _ in 0..4 {
        a.stage1.step().unwrap();
        b.stage1.step().unwrap();
    }
    let (pa, pb) = (
        &a.stage1.state().particles[0].letters,
        &b.stage1.state().particles[0].letters,
    );
    for (x, y) in pa.iter().zip(pb) {
        crate::assert_close(x.pose.tx, y.pose.tx, 1e-4);
        crate::assert_close(x.pose.ty, y.pose.ty, 1e-4);
    }
}

/// The fused CPU path and the libtorch reference, same seed, a whole 400-step
/// run: the figures they reach agree. Measured 2026-12-16 on cat/cat, seeds
/// 0–7: every seed within 0.0026 of IoU, the means 0.5432 (fused) and 0.5440.
/// The two renderers differ by ~1e-6 per pixel, and a run can amplify that:
/// camel/camel seed 3 ends 0.542 against 0.533, so the test keeps to a run
/// measured as stable.
#[test]
fn fused_and_reference_paths_reach_the_same_figure() {
    let mut params = Params::default();
    params.stage1.steps = 400;
    let res = params.stage1.resolution;
    let mut ious = Vec::new();
    for renderer in [RendererKind::Fused, RendererKind::Reference] {
        let mut p = params.clone();
        p.stage1.renderer = renderer;
        let mut run = Pipeline::new("cat", "cat", 0, p).unwrap();
        while !run.stage1.is_done() {
            run.stage1.step().unwrap();
        }
        let occ = run.stage1.occupancy_at(0, res);
        ious.push(run.best_iou(&occ).unwrap());
    }
    eprintln!(
        "400 steps, cat/cat seed 0: IoU fused {:.4}, reference {:.4}",
        ious[0], ious[1]
    );
    crate::assert_close(ious[0], ious[1], 0.02);
}

/// Threads change the time, never the run: the renderer's split and the
/// readability term's second thread give the same state bit for bit.
#[test]
fn one_thread_or_two_give_the_same_run() {
    let mut params = Params::default();
    params.stage1.steps = 40;
    params.stage1.read_ramp = 0.0;
    for particles in [1, 3] {
        params.stage1.particles = particles;
        let mut states = Vec::new();
        for threads in [1, 2] {
            let mut run = Pipeline::new("CALLIGRAMS", "camel", 4, params.clone()).unwrap();
            run.stage1.set_threads(threads);
            for _ in 0..13 {
                run.stage1.step().unwrap();
            }
            states.push(serde_json::to_string(run.stage1.state()).unwrap());
        }
        assert!(
            states[0] == states[1],
            "{particles} particle(s): the runs differ with one and two threads"
        );
    }
}

/// One end-to-end run: (initial IoU, final IoU, the smallest fraction of its
/// starting area that a letter kept).
fn run_pair(text: &str, prompt: &str, seed: u64) -> (f64, f64, f64) {
    let params = Params::default();
    let res = params.stage1.resolution;
    let mut run = Pipeline::new(text, prompt, seed, params).unwrap();
    let occ = run.stage1.occupancy_at(0, res);
    let initial = run.best_iou(&occ).unwrap();
    while !run.stage1.is_done() {
        run.stage1.step().unwrap();
    }
    let occ = run.stage1.occupancy_at(0, res);
    let fin = run.best_iou(&occ).unwrap();
    let snap = run.stage1.snapshot();
    let min_kept = snap.particles[0]
        .letters
        .iter()
        .map(|l| l.area_kept as f64)
        .fold(f64::INFINITY, f64::min);
    (initial, fin, min_kept)
}

#[test]
fn end_to_end_occupancy_takes_the_prompts_shape() {
    for (text, prompt) in [("camel", "camel"), ("elephant", "elephant"), ("turtle", "turtle")] {
        let (initial, fin, min_kept) = run_pair(text, prompt, 0);
        eprintln!("{text}/{prompt}: IoU {initial:.3} -> {fin:.3}, smallest area kept {min_kept:.3}");
        assert!(
            fin >= IOU_FINAL_MIN,
            "{text}/{prompt}: final IoU {fin:.3} < {IOU_FINAL_MIN}"
        );
        assert!(
            fin >= initial + IOU_GAIN_MIN,
            "{text}/{prompt}: IoU {initial:.3} -> {fin:.3}"
        );
        assert!(
            min_kept >= MIN_AREA_KEPT,
            "{text}/{prompt}: a letter keeps only {min_kept:.3} of its area"
        );
    }
}

// Measured on the defaults (README, "Stage 1 quality"), with the readability
// term and pose limits on: final IoU 0.64 (camel), 0.70 (elephant), 0.40
// (violin, whose thin figure needs long stretched letters the limits hold
// back) from 0.17-0.23; with the figure settings of 2026-12-17 (stroke 3,
// silhouettes as drawn, explored starts) camel 0.32 -> 0.78, elephant
// 0.20 -> 0.78, turtle 0.42 -> 0.94. The thresholds leave room for platform
// noise while failing if no figure forms.
const IOU_FINAL_MIN: f64 = 0.35;
const IOU_GAIN_MIN: f64 = 0.12;
// A letter shrunk to a dot keeps a few percent of its area; the area floor
// (min_area_share = 0.5) holds letters near half or more.
const MIN_AREA_KEPT: f64 = 0.35;

/// A prior that answers NaN: the run must stop with the iteration named and
/// keep its last finite state.
struct BrokenPrior;

impl ScorePrior for BrokenPrior {
    fn name(&self) -> String {
        "broken".into()
    }
    fn resolution(&self) -> usize {
        96
    }
    fn predict_x0(&self, x_t: &Tensor, _alpha_bar: f64, _cond: &Condition) -> telligram::Result<Tensor> {
        Ok(x_t.full_like(f64::NAN))
    }
}

#[test]
fn non_finite_values_stop_the_run_and_keep_the_last_state() {
    use telligram::{Run, Stage1};
    let mut params = Params::default();
    params.stage1.steps = 10;
    let run = Run::new("ab", "broken", 0, params);
    let mut s1 = Stage1::new(run, Box::new(BrokenPrior), tch::Device::Cpu).unwrap();
    let before = s1.state().clone();
    let err = s1.step().unwrap_err().to_string();
    assert!(err.contains("iteration 0") && err.contains("non-finite"), "{err}");
    assert_eq!(s1.state().particles, before.particles);
    assert_eq!(s1.state().iteration, 0);
}

#[test]
fn a_prompt_resolved_through_wordnet_forms_its_figure() {
    // "stallion" is not a library name: WordNet leads to "horse" (two levels up).
    let lib = telligram::Library::embedded().unwrap();
    let m = lib.resolve("stallion").unwrap();
    assert_eq!(m.resolved_word(), Some("horse"), "{:?}", m.via);
    let horse = lib.resolve("horse").unwrap();
    assert_eq!(
        m.entries, horse.entries,
        "the walk uses the horse's own silhouettes"
    );

    let (initial, fin, min_kept) = run_pair("stallion", "stallion", 0);
    eprintln!("stallion/stallion: IoU {initial:.3} -> {fin:.3}, smallest area kept {min_kept:.3}");
    assert!(fin >= WORDNET_IOU_MIN, "final IoU {fin:.3} < {WORDNET_IOU_MIN}");
    assert!(fin >= initial + IOU_GAIN_MIN, "IoU {initial:.3} -> {fin:.3}");
    assert!(
        min_kept >= MIN_AREA_KEPT,
        "a letter keeps only {min_kept:.3} of its area"
    );
}

// Measured for stallion/stallion, seed 0, on the defaults (README, "Prompt
// coverage"): IoU 0.25 -> 0.57 with the horse's silhouettes (0.66 with the
// first two sets' horse alone), 0.28 -> 0.71 with the figure settings of
// 2026-12-17; the threshold leaves a margin of about 0.1.
const WORDNET_IOU_MIN: f64 = 0.45;

#[test]
fn an_sds_run_explores_its_starts_then_keeps_one() {
    let mut params = Params::default();
    params.stage1.steps = 20;
    params.stage1.starts = 3;
    params.stage1.start_fraction = 0.25; // 5 iterations
    let run_once = |params: &Params| {
        let mut run = Pipeline::new("camel", "camel", 4, params.clone()).unwrap();
        run.stage1.set_pinned(1, true).unwrap();
        let s = run.stage1.state();
        assert_eq!(s.particles.len(), 3, "the layout and two jittered starts");
        assert_ne!(s.particles[1].letters[0].pose, s.particles[0].letters[0].pose);
        let pinned = s.particles[0].letters[1].clone();
        for p in &s.particles {
            assert_eq!(
                p.letters[1].pose, pinned.pose,
                "a pinned letter is the same in every start"
            );
        }
        for it in 0..5 {
            assert_eq!(run.stage1.state().particles.len(), 3, "iteration {it}");
            run.stage1.step().unwrap();
        }
        assert_eq!(run.stage1.state().particles.len(), 1, "one start is kept");
        while !run.stage1.is_done() {
            run.stage1.step().unwrap();
        }
        let end = run.stage1.state().clone();
        assert_eq!(end.particles.len(), 1);
        assert_eq!(end.particles[0].letters[1].pose, pinned.pose);
        assert_eq!(end.particles[0].letters[1].joints, pinned.joints);
        end
    };
    let a = run_once(&params);
    let b = run_once(&params);
    assert_eq!(a.particles, b.particles, "the same seed keeps the same start");
    // A designer who picks a start while they run keeps that one.
    let mut picked = Pipeline::new("camel", "camel", 4, params.clone()).unwrap();
    picked.stage1.step().unwrap();
    picked.stage1.step().unwrap();
    let third = picked.stage1.state().particles[2].clone();
    picked.stage1.pick_particle(2).unwrap();
    assert_eq!(picked.stage1.state().particles, vec![third]);
    while !picked.stage1.is_done() {
        picked.stage1.step().unwrap();
        assert_eq!(picked.stage1.state().particles.len(), 1);
    }
    // One start: one particle all along.
    params.stage1.starts = 1;
    let mut one = Pipeline::new("camel", "camel", 4, params).unwrap();
    assert_eq!(one.stage1.state().particles.len(), 1);
    one.stage1.step().unwrap();
    assert_eq!(one.stage1.state().particles.len(), 1);
}

/// The share of a particle's joints whose centre line comes within `within`
/// (canvas units) of another letter's: strokes lying across a neighbour.
fn crowded_share(s1: &telligram::Stage1, within: f64) -> f64 {
    let letters = s1.letters();
    let joints: Vec<Vec<kurbo::Point>> = (0..letters.len()).map(|k| s1.canvas_joints(0, k)).collect();
    let dist = |q: kurbo::Point, k: usize| {
        let js = &joints[k];
        let mut best = f64::INFINITY;
        for e in &letters[k].edges {
            let seg = kurbo::Line::new(js[e[0] as usize], js[e[1] as usize]);
            best = best.min(
                kurbo::ParamCurveNearest::nearest(&seg, q, 1e-9)
                    .distance_sq
                    .sqrt(),
            );
        }
        for p in js {
            best = best.min((*p - q).hypot());
        }
        best
    };
    let (mut near, mut all) = (0usize, 0usize);
    for (k, js) in joints.iter().enumerate() {
        for &q in js {
            all += 1;
            near += (0..joints.len()).any(|o| o != k && dist(q, o) < within) as usize;
        }
    }
    near as f64 / all.max(1) as f64
}

/// `stage1.lambda_clear` keeps the letters' strokes off one another: on
/// camel/camel (whose `l` the figure lays on the `e` without it) far fewer
/// joints end within two stroke radii of another letter's centre line.
#[test]
fn the_clearance_term_keeps_letters_off_one_another() {
    let mut shares = Vec::new();
    for lambda in [0.0, 0.1] {
        let mut params = Params::default();
        params.stage1.lambda_clear = lambda;
        let mut run = Pipeline::new("camel", "camel", 0, params).unwrap();
        while !run.stage1.is_done() {
            run.stage1.step().unwrap();
        }
        let r = run.stage1.stroke_radius();
        shares.push(crowded_share(&run.stage1, 2.0 * r));
        // The term is reported (some joints stay within its reach) and only when on.
        let clear = run.stage1.snapshot().losses.clear;
        if lambda > 0.0 {
            assert!(clear > 0.0, "λ {lambda}: clear {clear}");
        } else {
            assert_eq!(clear, 0.0);
        }
    }
    eprintln!(
        "camel/camel seed 0, joints within 2 radii of another letter: λ 0 {:.3}, λ 0.1 {:.3}",
        shares[0], shares[1]
    );
    assert!(shares[1] < 0.5 * shares[0], "{shares:?}");
}

/// `stage1.figure_start` starts every letter in its own part of the prompt's
/// figure, in reading order: the start already has the figure's shape (the
/// row has little of it), the letters stay in order from left to right, and
/// the finished occupancy keeps more of the figure than a run from the row.
#[test]
fn the_figure_start_lays_the_letters_out_in_the_figure() {
    let mut starts = Vec::new();
    let mut ends = Vec::new();
    for on in [false, true] {
        let mut params = Params::default();
        params.stage1.figure_start = on;
        let res = params.stage1.resolution;
        let mut run = Pipeline::new("camel", "camel", 0, params).unwrap();
        starts.push(run.best_iou(&run.stage1.occupancy_at(0, res)).unwrap());
        if on {
            // Reading order: each letter's centre right of the one before.
            let centres: Vec<f64> = (0..run.stage1.letters().len())
                .map(|k| {
                    let js = run.stage1.canvas_joints(0, k);
                    js.iter().map(|p| p.x).sum::<f64>() / js.len() as f64
                })
                .collect();
            assert!(centres.windows(2).all(|w| w[0] < w[1]), "{centres:?}");
        }
        while !run.stage1.is_done() {
            run.stage1.step().unwrap();
        }
        ends.push(run.best_iou(&run.stage1.occupancy_at(0, res)).unwrap());
    }
    eprintln!(
        "camel/camel seed 0, IoU from the row: {:.3} → {:.3}; from the figure: {:.3} → {:.3}",
        starts[0], ends[0], starts[1], ends[1]
    );
    assert!(starts[1] > starts[0] + 0.15, "{starts:?}");
    assert!(ends[1] > ends[0], "{ends:?}");
}

/// A hand-set pose or a pinned letter keeps the layout as the designer left
/// it: the figure start moves nothing then.
#[test]
fn the_figure_start_keeps_a_hand_set_layout() {
    let mut params = Params::default();
    params.stage1.figure_start = true;
    let mut row_params = Params::default();
    row_params.stage1.figure_start = false;
    let row = Pipeline::new("camel", "camel", 0, row_params).unwrap();
    let row_joints: Vec<_> = (0..5).map(|k| row.stage1.canvas_joints(0, k)).collect();
    let mut spec = telligram::Run::new("camel", "camel", 0, params);
    spec.pins = vec![false, true];
    let pinned = Pipeline::from_run(spec).unwrap();
    for (k, js) in row_joints.iter().enumerate() {
        assert_eq!(&pinned.stage1.canvas_joints(0, k), js, "letter {k} moved");
    }
}

/// Raising the overlap weight once the figure has formed
/// (`stage1.overlap_rise`) takes letters laid over each other off one
/// another, and the figure stays.
#[test]
fn a_late_overlap_rise_takes_letters_off_each_other_and_keeps_the_figure() {
    let mut shared = Vec::new();
    let mut ious = Vec::new();
    for rise in [1.0, 40.0] {
        let mut params = Params::default();
        params.stage1.overlap_rise = rise;
        let res = params.stage1.resolution;
        let mut run = Pipeline::new("camel", "camel", 0, params).unwrap();
        while !run.stage1.is_done() {
            run.stage1.step().unwrap();
        }
        let masks = run.stage1.render_letters(0, res);
        let n = res * res;
        let k = masks.len() / n;
        let (mut inked, mut both) = (0usize, 0usize);
        for i in 0..n {
            let on = (0..k).filter(|&l| masks[l * n + i] > 0.5).count();
            inked += usize::from(on > 0);
            both += usize::from(on > 1);
        }
        shared.push(both as f64 / inked.max(1) as f64);
        ious.push(run.best_iou(&run.stage1.occupancy_at(0, res)).unwrap());
    }
    eprintln!(
        "camel/camel seed 0: ink shared by two letters {:.3} → {:.3}, IoU {:.3} → {:.3}",
        shared[0], shared[1], ious[0], ious[1]
    );
    assert!(shared[1] < 0.85 * shared[0], "{shared:?}");
    assert!(ious[1] > ious[0] - 0.05, "{ious:?}");
}

//! Readability in the image frame: the scorer judges a letter as it stands
//! (rotation, stretch and blobs visible), and the Stage 1 readability term's
//! gradient turns a badly rotated letter back towards upright.

use kurbo::Point;
use telligram::{judge_letters, judge_letters_in_place, LetterView, Scorer, SkeletonFont};

/// A skeleton letter placed at the middle of a 96 px image, 1.6 px per font
/// unit, turned by `rot` (radians) and scaled by (sx, sy) about its centre.
fn placed(font: &SkeletonFont, ch: char, rot: f64, sx: f64, sy: f64) -> (Vec<[f32; 2]>, Vec<[u32; 2]>) {
    let g = font.glyph(ch).expect("glyph");
    let c = g.centre();
    let (s, co) = rot.sin_cos();
    let pts = g
        .joints
        .iter()
        .map(|p| {
            let (x, y) = ((p.x - c.x) * sx * 1.6, (p.y - c.y) * sy * 1.6);
            [(48.0 + co * x - s * y) as f32, (48.0 + s * x + co * y) as f32]
        })
        .collect();
    (pts, g.edges.clone())
}

fn readability(scorer: &Scorer, ch: char, pts: &[[f32; 2]], edges: &[[u32; 2]], radius: f64) -> f32 {
    let view = [LetterView {
        ch,
        points: pts,
        edges,
        radii: &[],
    }];
    judge_letters(scorer, &view, radius, None, false, &mut Vec::new())
        .expect("judge")
        .readability[0]
}

#[test]
fn a_deformed_but_readable_letter_beats_rotated_stretched_and_blobbed_ones() {
    let font = SkeletonFont::embedded(1.6).unwrap();
    let scorer = Scorer::embedded().unwrap();
    let mut wins = 0;
    let letters = ['a', 'e', 'R', 'k', 'G', 'h'];
    for ch in letters {
        let (ok, edges) = placed(&font, ch, 0.12, 1.15, 0.9);
        let good = readability(&scorer, ch, &ok, &edges, 2.4);
        let (turned, _) = placed(&font, ch, 1.45, 1.0, 1.0);
        let (tall, _) = placed(&font, ch, 0.0, 0.3, 1.6);
        let bad = [
            readability(&scorer, ch, &turned, &edges, 2.4),
            readability(&scorer, ch, &tall, &edges, 2.4),
            readability(&scorer, ch, &ok, &edges, 9.0),
        ];
        eprintln!("{ch}: readable {good:.3}, turned / sliver / blob {bad:?}");
        assert!(good >= 0.5, "{ch}: a mildly deformed letter reads only {good}");
        if bad.iter().all(|&b| b < good) {
            wins += 1;
        }
    }
    assert!(
        wins == letters.len(),
        "only {wins} of {} letters beat every distortion",
        letters.len()
    );
}

#[test]
fn the_readability_gradient_turns_a_rotated_letter_back() {
    let font = SkeletonFont::embedded(1.6).unwrap();
    let scorer = Scorer::embedded().unwrap();
    let mut right = 0;
    let cases = [
        ('T', 0.8),
        ('T', -0.8),
        ('F', 0.7),
        ('F', -0.7),
        ('h', 0.8),
        ('E', -0.8),
    ];
    for (ch, rot) in cases {
        let (pts, edges) = placed(&font, ch, rot, 1.0, 1.0);
        let view = [LetterView {
            ch,
            points: &pts,
            edges: &edges,
            radii: &[],
        }];
        let j = judge_letters(&scorer, &view, 2.4, None, true, &mut Vec::new()).unwrap();
        // dL/dω for a turn ω about the centre: Σ g · (−(y − cy), x − cx).
        let n = pts.len() as f64;
        let c = pts.iter().fold(Point::ZERO, |s, p| {
            Point::new(s.x + p[0] as f64 / n, s.y + p[1] as f64 / n)
        });
        let d_omega: f64 = pts
            .iter()
            .zip(&j.grads[0])
            .map(|(p, g)| -(p[1] as f64 - c.y) * g[0] as f64 + (p[0] as f64 - c.x) * g[1] as f64)
            .sum();
        eprintln!("{ch} at {rot}: P = {:.3}, dL/dω = {d_omega:.4}", j.readability[0]);
        // Descent turns by −dL/dω: back towards 0 when it has the sign of the rotation.
        if d_omega * rot > 0.0 {
            right += 1;
        }
    }
    assert!(
        right >= cases.len() - 1,
        "the gradient turned only {right} of {} letters back",
        cases.len()
    );
}

#[test]
fn judged_in_place_a_neighbour_through_a_letter_spoils_it_and_is_pushed_out() {
    let font = SkeletonFont::embedded(1.6).unwrap();
    let scorer = Scorer::embedded().unwrap();
    // An `o` with a neighbour's bar (an `l`) standing across its middle.
    let (o, o_edges) = placed(&font, 'o', 0.0, 1.0, 1.0);
    let (bar, bar_edges) = placed(&font, 'l', 0.0, 1.0, 0.6);
    // A little right of the o's middle, so the push has a side.
    let bar: Vec<[f32; 2]> = bar.iter().map(|p| [p[0] + 2.5, p[1]]).collect();
    let views = [
        LetterView {
            ch: 'o',
            points: &o,
            edges: &o_edges,
            radii: &[],
        },
        LetterView {
            ch: 'l',
            points: &bar,
            edges: &bar_edges,
            radii: &[],
        },
    ];
    let alone = judge_letters(&scorer, &views, 2.4, None, true, &mut Vec::new()).unwrap();
    let at_zero = judge_letters_in_place(&scorer, &views, 2.4, 0.0, None, true, &mut Vec::new()).unwrap();
    assert_eq!(
        alone.readability, at_zero.readability,
        "context 0 is the letter alone"
    );
    assert_eq!(alone.grads, at_zero.grads);
    let in_place = judge_letters_in_place(&scorer, &views, 2.4, 1.0, None, true, &mut Vec::new()).unwrap();
    eprintln!(
        "o alone {:.3}, in place {:.3}",
        alone.readability[0], in_place.readability[0]
    );
    assert!(
        in_place.readability[0] < alone.readability[0] - 0.2,
        "a bar through the o should spoil it in place: {} against {} alone",
        in_place.readability[0],
        alone.readability[0]
    );
    // The bar gets a force from the o's reading; descent moves it by −g.
    let g_bar = |j: &telligram::Judgement| {
        j.grads[1]
            .iter()
            .fold([0.0f64; 2], |s, g| [s[0] + g[0] as f64, s[1] + g[1] as f64])
    };
    let (a, b) = (g_bar(&alone), g_bar(&in_place));
    eprintln!("bar's summed gradient alone {a:?}, in place {b:?}");
    assert!(
        b[0].hypot(b[1]) > a[0].hypot(a[1]),
        "in place the o's reading should reach the bar"
    );
}

//! Layout: reading order, line separation, canvas fit, hand-set poses.

use telligram::{layout, LayoutParams, Pose, SkeletonFont};

fn font() -> SkeletonFont {
    SkeletonFont::embedded(1.6).unwrap()
}

#[test]
fn multi_line_text_keeps_reading_order_and_lines_do_not_overlap() {
    let f = font();
    let p = LayoutParams::default();
    let lay = layout("PACIFIC\nGRAPHICS", &f, &p, 40, &[]).unwrap();
    let chars: String = lay.letters.iter().map(|l| l.ch).collect();
    assert_eq!(chars, "PACIFICGRAPHICS");
    for (i, l) in lay.letters.iter().enumerate() {
        assert_eq!(l.index, i);
        assert_eq!(l.line, usize::from(i >= 7));
    }
    // Within a line, letters run left to right.
    for w in lay.letters.windows(2) {
        if w[0].line == w[1].line {
            assert!(w[0].pose.tx < w[1].pose.tx);
        }
    }
    // Lines do not overlap: every joint of line 0 is above every joint of line 1.
    let mut bottom0 = f64::NEG_INFINITY;
    let mut top1 = f64::INFINITY;
    for i in 0..lay.letters.len() {
        for p in lay.canvas_joints(&f, i) {
            if lay.letters[i].line == 0 {
                bottom0 = bottom0.max(p.y);
            } else {
                top1 = top1.min(p.y);
            }
        }
    }
    let r = p.stroke_radius * lay.base_scale;
    assert!(
        bottom0 + r < top1 - r,
        "line 0 ends at {bottom0}, line 1 starts at {top1}"
    );
}

#[test]
fn layout_fits_the_canvas_with_margin() {
    let f = font();
    let p = LayoutParams::default();
    for text in [
        "camel",
        "a",
        "PACIFIC\nGRAPHICS",
        "wide words here\nx",
        "Hello, World!",
    ] {
        let lay = layout(text, &f, &p, 40, &[]).unwrap();
        let r = p.stroke_radius * lay.base_scale;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..lay.letters.len() {
            for q in lay.canvas_joints(&f, i) {
                for v in [q.x - r, q.y - r] {
                    lo = lo.min(v);
                }
                for v in [q.x + r, q.y + r] {
                    hi = hi.max(v);
                }
            }
        }
        assert!(lo >= p.margin - 1e-9, "{text}: ink starts at {lo}");
        assert!(hi <= 1.0 - p.margin + 1e-9, "{text}: ink ends at {hi}");
        // The long side fills the available space.
        assert!(hi - lo > 0.5, "{text}: {lo}..{hi}");
    }
}

#[test]
fn lines_are_centred() {
    let f = font();
    let lay = layout("WIDE LINE\nI", &f, &LayoutParams::default(), 40, &[]).unwrap();
    let i = lay.letters.iter().find(|l| l.line == 1).unwrap();
    assert_eq!(i.ch, 'I');
    assert!(
        (i.pose.tx - 0.5).abs() < 0.02,
        "the single I sits at {}",
        i.pose.tx
    );
}

#[test]
fn hand_set_poses_replace_the_layout() {
    let f = font();
    let pose = Pose::new(0.3, 0.7, 0.01, 0.02, 0.5);
    let lay = layout("abc", &f, &LayoutParams::default(), 40, &[None, Some(pose)]).unwrap();
    assert_eq!(lay.letters[1].pose, pose);
    assert_ne!(lay.letters[0].pose, pose);
    let bad = Pose::new(0.3, f64::NAN, 0.01, 0.02, 0.0);
    assert!(layout("abc", &f, &LayoutParams::default(), 40, &[Some(bad)]).is_err());
}

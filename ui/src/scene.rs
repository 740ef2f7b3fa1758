//! What the canvas draws, as plain geometry in canvas units ([0, 1]², y down):
//! letters as joint chains with a stroke radius. Built once per new layout or
//! snapshot (not per frame) from the editor's [`Layout`], a live [`Snapshot`]
//! particle, or a saved [`State`].

use kurbo::Point;
use telligram::{Layout, Pose, SkeletonFont, Snapshot, State};

/// One letter, ready to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneLetter {
    pub ch: char,
    pub pose: Pose,
    /// Joints on the canvas.
    pub joints: Vec<[f32; 2]>,
    /// The joint graph as polylines (indices into `joints`), split at ends and junctions.
    pub chains: Vec<Vec<u32>>,
    pub pinned: bool,
    /// The letter's ink box in its own frame, relative to the glyph centre
    /// (font units: min x, min y, max x, max y), for the editor's handles.
    pub local_box: [f64; 4],
    /// P(letter | its crop) by the readability scorer, while a run shows it.
    pub readability: Option<f32>,
    /// An outline font's outline of the letter placed by its pose and bent
    /// with its skeleton (canvas units, line segments, non-zero fill); empty
    /// for the Hershey letters, which draw their skeleton strokes.
    pub outline: Vec<[[f32; 2]; 2]>,
}

/// Letters and their common stroke radius.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub letters: Vec<SceneLetter>,
    /// Stroke radius, canvas units.
    pub radius: f32,
}

impl Scene {
    /// The editor's preview of a layout.
    pub fn from_layout(layout: &Layout, font: &SkeletonFont, stroke_radius: f64, pins: &[bool]) -> Scene {
        let letters = layout
            .letters
            .iter()
            .enumerate()
            .filter_map(|(i, l)| {
                let g = font.glyph(l.ch)?;
                let joints = layout
                    .canvas_joints(font, i)
                    .iter()
                    .map(|p| [p.x as f32, p.y as f32])
                    .collect();
                Some(SceneLetter {
                    ch: l.ch,
                    pose: l.pose,
                    joints,
                    chains: chains(g.joints.len(), &g.edges),
                    pinned: pins.get(i).copied().unwrap_or(false),
                    local_box: local_box(&g.joints, g.centre()),
                    readability: None,
                    outline: outline_on_canvas(g, &l.pose),
                })
            })
            .collect();
        Scene {
            letters,
            radius: (stroke_radius * layout.base_scale) as f32,
        }
    }

    /// Particle `j` of a live snapshot; `base_scale` comes from the run's
    /// state. With the run's `font`, an outline font's letters carry their
    /// own outlines bent along with their skeletons (Hershey letters, and
    /// letters whose joints are not the font's, draw their strokes).
    pub fn from_snapshot(s: &Snapshot, j: usize, base_scale: f64, font: Option<&SkeletonFont>) -> Scene {
        let Some(p) = s.particles.get(j) else {
            return Scene::default();
        };
        let radius = s.params.layout.stroke_radius * base_scale;
        let letters = p
            .letters
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let edges = s.edges.get(k).map(Vec::as_slice).unwrap_or(&[]);
                let outline = font
                    .and_then(|f| f.glyph(l.ch))
                    .filter(|g| !g.outline.is_empty() && g.joints.len() == l.joints.len())
                    .map(|g| {
                        let joints: Vec<Point> = l
                            .joints
                            .iter()
                            .map(|q| Point::new(f64::from(q[0]), f64::from(q[1])))
                            .collect();
                        bent_on_canvas(g, &l.pose, &joints, radius)
                    })
                    .unwrap_or_default();
                SceneLetter {
                    ch: l.ch,
                    pose: l.pose,
                    joints: l.joints.clone(),
                    chains: chains(l.joints.len(), edges),
                    pinned: l.pinned,
                    local_box: [0.0; 4],
                    readability: l.readability,
                    outline,
                }
            })
            .collect();
        Scene {
            letters,
            radius: radius as f32,
        }
    }

    /// Particle `j` of a saved state (a project opened from disk, before it runs).
    pub fn from_state(state: &State, j: usize, font: &SkeletonFont, stroke_radius: f64) -> Scene {
        let Some(p) = state.particles.get(j) else {
            return Scene::default();
        };
        let letters = p
            .letters
            .iter()
            .filter_map(|l| {
                let g = font.glyph(l.ch)?;
                if g.joints.len() != l.joints.len() {
                    return None;
                }
                let m = l.pose.to_canvas(g.centre());
                let on_canvas: Vec<Point> = l.joints.iter().map(|q| m * Point::new(q[0], q[1])).collect();
                let joints = on_canvas.iter().map(|c| [c.x as f32, c.y as f32]).collect();
                let outline = if g.outline.is_empty() {
                    Vec::new()
                } else {
                    bent_on_canvas(g, &l.pose, &on_canvas, stroke_radius * state.base_scale)
                };
                Some(SceneLetter {
                    ch: l.ch,
                    pose: l.pose,
                    joints,
                    chains: chains(g.joints.len(), &g.edges),
                    pinned: l.pinned,
                    local_box: local_box(&g.joints, g.centre()),
                    readability: None,
                    outline,
                })
            })
            .collect();
        Scene {
            letters,
            radius: (stroke_radius * state.base_scale) as f32,
        }
    }

    /// The letter under `p` (canvas units), nearest first, within `slack` beyond the stroke.
    pub fn hit(&self, p: [f32; 2], slack: f32) -> Option<usize> {
        let mut best: Option<(usize, f32)> = None;
        for (i, l) in self.letters.iter().enumerate() {
            let d = l.distance(p);
            if d <= self.radius + slack && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| i)
    }
}

impl SceneLetter {
    /// Distance from `p` to the letter's skeleton, canvas units.
    pub fn distance(&self, p: [f32; 2]) -> f32 {
        let mut best = f32::INFINITY;
        for c in &self.chains {
            for w in c.windows(2) {
                let (a, b) = (self.joint(w[0]), self.joint(w[1]));
                best = best.min(segment_distance(p, a, b));
            }
            if c.len() == 1 {
                let a = self.joint(c[0]);
                best = best.min(((p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2)).sqrt());
            }
        }
        best
    }

    fn joint(&self, i: u32) -> [f32; 2] {
        self.joints.get(i as usize).copied().unwrap_or([0.0, 0.0])
    }
}

/// A glyph's outline (font units) placed on the canvas by `pose`.
fn outline_on_canvas(g: &telligram::Glyph, pose: &Pose) -> Vec<[[f32; 2]; 2]> {
    let m = pose.to_canvas(g.centre());
    let c = |p: Point| {
        let q = m * p;
        [q.x as f32, q.y as f32]
    };
    g.outline.iter().map(|&[a, b]| [c(a), c(b)]).collect()
}

/// Pixels a canvas unit spans when a scene's outlines are bent: their edges
/// are cut into pieces of 2 px of it (the canvas is shown at about this size).
const BEND_PX: f64 = 512.0;

/// A glyph's outline placed on the canvas by `pose` and bent with its
/// skeleton to `joints` (canvas units), as Stage 2 bends it.
fn bent_on_canvas(g: &telligram::Glyph, pose: &Pose, joints: &[Point], radius: f64) -> Vec<[[f32; 2]; 2]> {
    let c = |q: Point| [q.x as f32, q.y as f32];
    g.bent_outline(pose.to_canvas(g.centre()), joints, radius, BEND_PX)
        .iter()
        .map(|&[a, b]| [c(a), c(b)])
        .collect()
}

fn local_box(joints: &[Point], centre: Point) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for p in joints {
        b[0] = b[0].min(p.x - centre.x);
        b[1] = b[1].min(p.y - centre.y);
        b[2] = b[2].max(p.x - centre.x);
        b[3] = b[3].max(p.y - centre.y);
    }
    if b[0].is_finite() {
        b
    } else {
        [0.0; 4]
    }
}

fn segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let (apx, apy) = (p[0] - a[0], p[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        ((apx * abx + apy * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (apx - t * abx, apy - t * aby);
    (dx * dx + dy * dy).sqrt()
}

/// Splits a joint graph into polylines that run between ends and junctions
/// (cycles come out closed), so each draws as one stroked path.
pub fn chains(n: usize, edges: &[[u32; 2]]) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<(u32, usize)>> = vec![Vec::new(); n];
    for (e, [a, b]) in edges.iter().enumerate() {
        if (*a as usize) < n && (*b as usize) < n && a != b {
            adj[*a as usize].push((*b, e));
            adj[*b as usize].push((*a, e));
        }
    }
    let mut used = vec![false; edges.len()];
    let mut out = Vec::new();
    let walk = |start: u32, first: (u32, usize), used: &mut Vec<bool>| {
        let mut path = vec![start];
        let (mut cur, mut e) = first;
        loop {
            used[e] = true;
            path.push(cur);
            if adj[cur as usize].len() != 2 {
                break;
            }
            match adj[cur as usize].iter().find(|(_, f)| !used[*f]) {
                Some(&(next, f)) => {
                    cur = next;
                    e = f;
                }
                None => break,
            }
        }
        path
    };
    // Open chains from every end or junction, then what is left: cycles.
    for (v, nbrs) in adj.iter().enumerate() {
        if nbrs.len() == 2 {
            continue;
        }
        for &step in nbrs {
            if !used[step.1] {
                out.push(walk(v as u32, step, &mut used));
            }
        }
        if nbrs.is_empty() {
            out.push(vec![v as u32]);
        }
    }
    for (v, nbrs) in adj.iter().enumerate() {
        for &step in nbrs {
            if !used[step.1] {
                out.push(walk(v as u32, step, &mut used));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_split_at_junctions_and_keep_cycles() {
        // A "T": 0-1-2 across, 1-3 down; plus a separate triangle 4-5-6.
        let edges = [[0, 1], [1, 2], [1, 3], [4, 5], [5, 6], [6, 4]];
        let c = chains(7, &edges);
        let total: usize = c.iter().map(|p| p.len() - 1).sum();
        assert_eq!(total, edges.len(), "{c:?}");
        assert_eq!(c.iter().filter(|p| p.len() == 2).count(), 3, "{c:?}");
        let cycle = c.iter().find(|p| p.len() == 4).unwrap();
        assert_eq!(cycle.first(), cycle.last());
    }

    /// A live run's scene draws an outline font's letter from its own
    /// outline, bent with its joints: a DejaVu Sans `l` whose top half Stage 1
    /// pushed sideways leans at the top and keeps its foot; a saved state's
    /// scene draws the same; the Hershey font (no font given) draws strokes.
    #[test]
    fn a_live_outline_letter_bends_with_its_skeleton() {
        let spacing = telligram::LayoutParams::default().joint_spacing;
        let font = SkeletonFont::load("DejaVu Sans", spacing).expect("a shipped font");
        let g = font.glyph('l').expect("a glyph for l");
        let pose = Pose::new(0.5, 0.5, 0.01, 0.01, 0.0);
        let m = pose.to_canvas(g.centre());
        let (top, foot) = g
            .joints
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.y), b.max(p.y))
            });
        let mid = (top + foot) / 2.0;
        // Joints in the letter's frame, the top half pushed 10 font units right.
        let local: Vec<[f64; 2]> = g
            .joints
            .iter()
            .map(|p| [p.x + 10.0 * ((mid - p.y) / (mid - top)).clamp(0.0, 1.0), p.y])
            .collect();
        let letter = telligram::LetterState {
            ch: 'l',
            pose,
            joints: local.clone(),
            pinned: false,
            force_ms: 0.0,
            area0: 0.0,
        };
        let state = State {
            iteration: 10,
            seed: 0,
            base_scale: 0.01,
            particles: vec![telligram::ParticleState {
                letters: vec![letter],
            }],
        };
        let lean = |outline: &[[[f32; 2]; 2]]| {
            let pts: Vec<[f32; 2]> = outline.iter().flatten().copied().collect();
            let (y0, y1) = pts.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
                (a.min(p[1]), b.max(p[1]))
            });
            let mean_x = |near: f32| {
                let xs: Vec<f32> = pts
                    .iter()
                    .filter(|p| (p[1] - near).abs() < 0.01)
                    .map(|p| p[0])
                    .collect();
                xs.iter().sum::<f32>() / xs.len().max(1) as f32
            };
            mean_x(y0 + 0.01) - mean_x(y1 - 0.01)
        };
        let saved = Scene::from_state(&state, 0, &font, 3.0);
        assert!(!saved.letters[0].outline.is_empty());
        assert!(
            lean(&saved.letters[0].outline) > 0.06,
            "{}",
            lean(&saved.letters[0].outline)
        );
        let joints: Vec<[f32; 2]> = local
            .iter()
            .map(|q| {
                let c = m * Point::new(q[0], q[1]);
                [c.x as f32, c.y as f32]
            })
            .collect();
        let snapshot = Snapshot {
            iteration: 10,
            steps: 400,
            resolution: 96,
            t: 0.5,
            losses: Default::default(),
            timings: Default::default(),
            params: telligram::Params::default(),
            edges: vec![g.edges.clone()],
            particles: vec![telligram::ParticleSnapshot {
                letters: vec![telligram::LetterSnapshot {
                    ch: 'l',
                    pose,
                    joints,
                    pinned: false,
                    area_share: 0.2,
                    area_kept: 1.0,
                    readability: None,
                }],
                occupancy: Vec::new(),
                x0: None,
            }],
        };
        let live = Scene::from_snapshot(&snapshot, 0, 0.01, Some(&font));
        assert!(
            lean(&live.letters[0].outline) > 0.06,
            "{}",
            lean(&live.letters[0].outline)
        );
        let (a, b) = (lean(&live.letters[0].outline), lean(&saved.letters[0].outline));
        assert!((a - b).abs() < 1e-3, "live {a} and saved {b} bend alike");
        let strokes = Scene::from_snapshot(&snapshot, 0, 0.01, None);
        assert!(strokes.letters[0].outline.is_empty());
        assert_eq!(strokes.letters[0].joints, live.letters[0].joints);
    }

    #[test]
    fn hit_finds_the_nearest_letter() {
        let letter = |x: f32| SceneLetter {
            ch: 'I',
            pose: Pose::new(x as f64, 0.5, 1.0, 1.0, 0.0),
            joints: vec![[x, 0.4], [x, 0.6]],
            chains: vec![vec![0, 1]],
            pinned: false,
            local_box: [0.0; 4],
            readability: None,
            outline: Vec::new(),
        };
        let s = Scene {
            letters: vec![letter(0.3), letter(0.5)],
            radius: 0.02,
        };
        assert_eq!(s.hit([0.31, 0.5], 0.0), Some(0));
        assert_eq!(s.hit([0.49, 0.45], 0.0), Some(1));
        assert_eq!(s.hit([0.9, 0.9], 0.01), None);
    }
}

//! The canvas: the letters (thick skeletons; an outline font's letters filled
//! from their own outlines in the editor's layout), their skeleton lines, the
//! occupancy, the prior's x0 estimate and the live calligram as textures; in
//! the editor, letters are dragged to move them, shift-dragged (or by the
//! corner handle) to scale, ctrl/alt-dragged (or by the round handle) to
//! rotate. The paper zooms and pans (`zoom.rs`); everything here draws and
//! picks in the zoomed paper rect.

mod zoom;

pub use crate::textures::{CanvasTextures, Layers};
pub use zoom::ZoomPan;

use egui::{
    Color32, CursorIcon, Painter, PointerButton, Pos2, Rect, Response, Sense, Shape, Stroke, StrokeKind, Ui,
    Vec2,
};
use telligram::Pose;

use crate::scene::{Scene, SceneLetter};
use crate::state::View;

pub const PAPER: Color32 = Color32::from_rgb(250, 248, 242);
const SKELETON: Color32 = Color32::from_rgb(40, 40, 48);
const PINNED: Color32 = Color32::from_rgb(128, 128, 136);
const PIN_HEAD: Color32 = Color32::from_rgb(215, 40, 50);
const SELECTED: Color32 = Color32::from_rgb(255, 196, 0);
const HANDLE: Color32 = Color32::from_rgb(30, 110, 230);
/// Pointer slack for picking a letter or a handle, screen points.
const PICK_SLACK: f32 = 6.0;
const HANDLE_RADIUS: f32 = 6.0;

/// Letter `i`'s colour: the engine's palette, as a `color_per_letter`
/// export colours it.
pub fn letter_color(i: usize) -> Color32 {
    let [r, g, b] = telligram::palette_color(i);
    Color32::from_rgb(r, g, b)
}

/// The largest square centred in `r`: the canvas is always square.
pub fn square_in(r: Rect) -> Rect {
    let side = r.width().min(r.height()).max(1.0);
    Rect::from_center_size(r.center(), Vec2::splat(side))
}

fn to_screen(rect: Rect, p: [f32; 2]) -> Pos2 {
    rect.min + Vec2::new(p[0], p[1]) * rect.width()
}

fn to_canvas(rect: Rect, p: Pos2) -> [f32; 2] {
    let v = (p - rect.min) / rect.width();
    [v.x, v.y]
}

/// The figure guide behind the letters: its texture at about two fifths.
pub const GUIDE_TINT: Color32 = Color32::from_rgba_premultiplied(100, 100, 100, 100);

/// Paints a scene into `rect` (square: the paper, zoomed or not), clipped to
/// `painter`'s clip rect, so a zoomed paper stays inside its panel. Drawing
/// cannot fail.
pub fn paint_scene(
    painter: &Painter,
    rect: Rect,
    scene: &Scene,
    layers: Layers,
    view: &View,
    selected: Option<usize>,
) {
    let painter = painter.with_clip_rect(rect);
    painter.rect_filled(rect, 0.0, PAPER);
    let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
    if let Some(t) = layers.guide {
        painter.image(t, rect, uv, GUIDE_TINT);
    }
    if let Some(t) = layers.occupancy {
        painter.image(t, rect, uv, Color32::WHITE);
    }
    if let Some(t) = layers.x0 {
        painter.image(t, rect, uv, Color32::WHITE);
    }
    let r = (scene.radius * rect.width()).max(0.75);
    if let Some(l) = selected.and_then(|i| scene.letters.get(i)) {
        stroke_letter(&painter, rect, l, r + 3.0, SELECTED);
    }
    if view.letters {
        for (i, l) in scene.letters.iter().enumerate() {
            let color = if l.pinned { PINNED } else { letter_color(i) };
            if l.outline.is_empty() {
                stroke_letter(&painter, rect, l, r, color);
            } else {
                fill_outline(&painter, rect, &l.outline, color);
            }
        }
    }
    // The live calligram covers the same paper square as the occupancy.
    if let Some(t) = layers.calligram {
        painter.image(t, rect, uv, Color32::WHITE);
    }
    if view.skeleton {
        let thin = Stroke::new(1.0, SKELETON);
        for l in &scene.letters {
            for c in &l.chains {
                if c.len() >= 2 {
                    painter.add(Shape::line(chain_points(rect, l, c), thin));
                }
            }
        }
    }
    if view.letters {
        readability_labels(&painter, rect, scene);
    }
    for l in scene.letters.iter().filter(|l| l.pinned) {
        pin_marker(
            &painter,
            to_screen(rect, [l.pose.tx as f32, l.pose.ty as f32]),
            rect.width(),
        );
    }
    painter.rect_stroke(
        rect,
        0.0,
        Stroke::new(1.0, Color32::from_gray(160)),
        StrokeKind::Inside,
    );
}

/// Each letter's live readability, above its ink, coloured as in the
/// letters list: the designer sees which letter is about to stop reading.
fn readability_labels(painter: &Painter, rect: Rect, scene: &Scene) {
    for l in &scene.letters {
        let Some(r) = l.readability else { continue };
        let (mut x, mut top) = (0.0f32, f32::MAX);
        for p in &l.joints {
            x += p[0];
            top = top.min(p[1]);
        }
        if l.joints.is_empty() {
            continue;
        }
        x /= l.joints.len() as f32;
        let at = to_screen(rect, [x, top - scene.radius * 1.5]);
        painter.text(
            at,
            egui::Align2::CENTER_BOTTOM,
            format!("{:.0}%", r * 100.0),
            egui::FontId::proportional(11.0),
            crate::editor::readability_color(r),
        );
    }
}

fn chain_points(rect: Rect, l: &SceneLetter, chain: &[u32]) -> Vec<Pos2> {
    chain
        .iter()
        .filter_map(|i| l.joints.get(*i as usize))
        .map(|p| to_screen(rect, *p))
        .collect()
}

/// A thick skeleton: one stroked path per chain, round caps at the chain ends.
fn stroke_letter(painter: &Painter, rect: Rect, l: &SceneLetter, r: f32, color: Color32) {
    for c in &l.chains {
        let pts = chain_points(rect, l, c);
        if let (Some(a), Some(b)) = (pts.first().copied(), pts.last().copied()) {
            painter.circle_filled(a, r, color);
            if pts.len() >= 2 {
                painter.circle_filled(b, r, color);
                painter.add(Shape::line(pts, Stroke::new(2.0 * r, color)));
            }
        }
    }
}

/// An outline font's letter, filled (non-zero winding) row by row at the
/// screen's pixel rows, its edge drawn over with an anti-aliased line.
fn fill_outline(painter: &Painter, rect: Rect, outline: &[[[f32; 2]; 2]], color: Color32) {
    let segs: Vec<[Pos2; 2]> = outline
        .iter()
        .map(|[a, b]| [to_screen(rect, *a), to_screen(rect, *b)])
        .collect();
    let mut mesh = egui::Mesh::default();
    for (y, x0, x1) in outline_spans(&segs, painter.clip_rect()) {
        mesh.add_colored_rect(
            Rect::from_min_max(Pos2::new(x0, y), Pos2::new(x1, y + 1.0)),
            color,
        );
    }
    painter.add(Shape::mesh(mesh));
    let edge = Stroke::new(1.0, color);
    for [a, b] in segs {
        painter.line_segment([a, b], edge);
    }
}

/// The spans (row top, x from, x to) inside a closed outline of line
/// segments by the non-zero rule, one per unit row of `clip`.
fn outline_spans(segs: &[[Pos2; 2]], clip: Rect) -> Vec<(f32, f32, f32)> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for [a, b] in segs {
        lo = lo.min(a.y.min(b.y));
        hi = hi.max(a.y.max(b.y));
    }
    let (lo, hi) = (lo.max(clip.top()).floor(), hi.min(clip.bottom()).ceil());
    let mut spans = Vec::new();
    let mut crossings: Vec<(f32, i32)> = Vec::new();
    let mut y = lo;
    while y < hi {
        let c = y + 0.5;
        crossings.clear();
        for [a, b] in segs {
            if (a.y <= c) != (b.y <= c) {
                let t = (c - a.y) / (b.y - a.y);
                crossings.push((a.x + t * (b.x - a.x), if b.y > a.y { 1 } else { -1 }));
            }
        }
        crossings.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut winding = 0;
        for w in crossings.windows(2) {
            winding += w[0].1;
            if winding != 0 && w[1].0 > w[0].0 {
                spans.push((y, w[0].0.max(clip.left()), w[1].0.min(clip.right())));
            }
        }
        y += 1.0;
    }
    spans.retain(|s| s.2 > s.1);
    spans
}

/// A push pin, sized to the canvas (small in the variant thumbnails).
fn pin_marker(painter: &Painter, at: Pos2, side: f32) {
    let r = (side / 110.0).clamp(2.0, 5.0);
    let head = at + Vec2::new(0.0, -2.8 * r);
    painter.line_segment([at, head], Stroke::new(r * 0.4, Color32::from_gray(60)));
    painter.circle_filled(head, r, PIN_HEAD);
    painter.circle_stroke(head, r, Stroke::new(1.0, Color32::from_gray(40)));
}

/// What a drag does to the letter under it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DragKind {
    Move,
    Scale,
    Rotate,
}

#[derive(Clone, Copy, Debug)]
struct Drag {
    letter: usize,
    kind: DragKind,
    /// A corner-handle scale follows the distance to the centre; a shift-drag the vertical motion.
    by_handle: bool,
    start_pose: Pose,
    press: [f32; 2],
}

/// The canvas's own interaction state, and its zoom and pan (per window,
/// not saved in the project).
#[derive(Default)]
pub struct CanvasState {
    drag: Option<Drag>,
    nav: zoom::Navigation,
}

impl CanvasState {
    /// A letter is being moved, scaled or rotated.
    pub fn is_dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// The paper is being panned (middle button, or primary with Space held).
    pub fn is_panning(&self) -> bool {
        self.nav.is_panning()
    }

    /// Where the paper sits in the canvas panel.
    pub fn view(&self) -> ZoomPan {
        self.nav.view
    }

    /// Back to 1×, centred.
    pub fn fit(&mut self) {
        self.nav.view = ZoomPan::FIT;
    }

    /// True once for each Space+primary-drag pan: set when such a pan starts,
    /// cleared by this call. A Space press that panned is not a shortcut, so
    /// ask on Space's release (before acting on it), and call it then even
    /// when the shortcut does not apply, so an old pan is not reported later.
    pub fn take_space_pan(&mut self) -> bool {
        std::mem::take(&mut self.nav.space_panned)
    }
}

/// What the user did on the canvas this frame.
#[derive(Clone, Debug, PartialEq)]
pub enum CanvasEvent {
    Select(Option<usize>),
    /// A pose edit begins (record undo now).
    DragStarted,
    SetPose {
        letter: usize,
        pose: Pose,
    },
    DragEnded,
    TogglePin(usize),
}

/// What [`canvas_ui`] draws and allows.
pub struct CanvasInput<'a> {
    pub scene: &'a Scene,
    pub layers: Layers,
    pub view: &'a View,
    pub selected: Option<usize>,
    /// The layout editor (drag, scale, rotate); otherwise click-to-select only.
    pub editable: bool,
    /// Stroke radius in font units (pads the handles' box).
    pub stroke_radius_font: f64,
    /// A line drawn over the canvas (e.g. an error or a hint), if any.
    pub overlay: Option<&'a str>,
}

/// The canvas panel. Returns what the user did; the caller applies it.
pub fn canvas_ui(ui: &mut Ui, st: &mut CanvasState, input: &CanvasInput<'_>) -> Vec<CanvasEvent> {
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "Canvas"));
    // Navigate first, so this frame draws and picks with this frame's view.
    st.nav.update(ui, &response);
    let rect = st.nav.view.paper(response.rect);
    paint_scene(
        &painter,
        rect,
        input.scene,
        input.layers,
        input.view,
        input.selected,
    );
    let handles = input.selected.filter(|_| input.editable).and_then(|i| {
        input
            .scene
            .letters
            .get(i)
            .map(|l| (i, Handles::of(l, rect, input.stroke_radius_font)))
    });
    if let Some((_, h)) = &handles {
        h.paint(&painter);
    }
    if let Some(text) = input.overlay {
        // In the middle of the panel, wherever the paper is.
        painter.text(
            square_in(response.rect).center(),
            egui::Align2::CENTER_CENTER,
            text,
            egui::FontId::proportional(15.0),
            Color32::from_gray(90),
        );
    }
    let mut events = Vec::new();
    interact(ui, st, input, &response, rect, handles.as_ref(), &mut events);
    events
}

fn interact(
    ui: &Ui,
    st: &mut CanvasState,
    input: &CanvasInput<'_>,
    response: &Response,
    rect: Rect,
    handles: Option<&(usize, Handles)>,
    events: &mut Vec<CanvasEvent>,
) {
    // Slack in screen points: the same reach at any zoom.
    let slack = PICK_SLACK / rect.width();
    let hit = |p: Pos2| input.scene.hit(to_canvas(rect, p), slack);
    // With the hand (Space held, or a pan under way) nothing is picked; a
    // letter drag already under way goes on.
    let hand = st.nav.is_hand();
    if let (Some(p), false) = (response.hover_pos(), hand) {
        let over_handle = handles.is_some_and(|(_, h)| h.at(p).is_some());
        if over_handle || (input.editable && hit(p).is_some()) {
            ui.ctx().set_cursor_icon(CursorIcon::Grab);
        }
    }
    if response.clicked() && !hand {
        let target = response.interact_pointer_pos().and_then(hit);
        events.push(CanvasEvent::Select(target));
    }
    if response.double_clicked() && !hand {
        if let Some(i) = response.interact_pointer_pos().and_then(hit) {
            events.push(CanvasEvent::TogglePin(i));
        }
    }
    if !input.editable {
        return;
    }
    if response.drag_started_by(PointerButton::Primary) && !hand {
        let press = ui
            .input(|i| i.pointer.press_origin())
            .or(response.interact_pointer_pos());
        if let Some(press) = press {
            let modifiers = ui.input(|i| i.modifiers);
            let picked = handles
                .and_then(|(i, h)| h.at(press).map(|k| (*i, k, true)))
                .or_else(|| {
                    hit(press).map(|i| {
                        let kind = if modifiers.shift {
                            DragKind::Scale
                        } else if modifiers.command || modifiers.alt {
                            DragKind::Rotate
                        } else {
                            DragKind::Move
                        };
                        (i, kind, false)
                    })
                });
            if let Some((letter, kind, by_handle)) = picked {
                if let Some(l) = input.scene.letters.get(letter) {
                    st.drag = Some(Drag {
                        letter,
                        kind,
                        by_handle,
                        start_pose: l.pose,
                        press: to_canvas(rect, press),
                    });
                    if input.selected != Some(letter) {
                        events.push(CanvasEvent::Select(Some(letter)));
                    }
                    events.push(CanvasEvent::DragStarted);
                }
            }
        }
    }
    if let (Some(d), Some(p)) = (st.drag, response.interact_pointer_pos()) {
        if response.dragged() {
            let pose = dragged_pose(&d, to_canvas(rect, p));
            events.push(CanvasEvent::SetPose {
                letter: d.letter,
                pose,
            });
        }
    }
    if response.drag_stopped() && st.drag.take().is_some() {
        events.push(CanvasEvent::DragEnded);
    }
}

/// The pose after dragging from `d.press` to `p` (canvas units).
fn dragged_pose(d: &Drag, p: [f32; 2]) -> Pose {
    let s = d.start_pose;
    let (px, py) = (p[0] as f64, p[1] as f64);
    let (qx, qy) = (d.press[0] as f64, d.press[1] as f64);
    match d.kind {
        DragKind::Move => Pose {
            tx: s.tx + px - qx,
            ty: s.ty + py - qy,
            ..s
        },
        DragKind::Scale => {
            let f = if d.by_handle {
                let r0 = (qx - s.tx).hypot(qy - s.ty).max(1e-4);
                (px - s.tx).hypot(py - s.ty) / r0
            } else {
                (-(py - qy) * 4.0).exp()
            };
            let f = f.clamp(0.05, 20.0);
            Pose {
                sx: s.sx * f,
                sy: s.sy * f,
                ..s
            }
        }
        DragKind::Rotate => {
            let a0 = (qy - s.ty).atan2(qx - s.tx);
            let a1 = (py - s.ty).atan2(px - s.tx);
            Pose {
                rot: s.rot + (a1 - a0),
                ..s
            }
        }
    }
}

/// The selected letter's box and its scale (corner) and rotate (top) handles.
struct Handles {
    corners: [Pos2; 4],
    scale: Pos2,
    rotate: Pos2,
    top: Pos2,
}

impl Handles {
    fn of(l: &SceneLetter, rect: Rect, pad: f64) -> Handles {
        let [x0, y0, x1, y1] = l.local_box;
        let (x0, y0, x1, y1) = (x0 - pad, y0 - pad, x1 + pad, y1 + pad);
        let m = l.pose.linear();
        let map = |x: f64, y: f64| {
            let v = m * kurbo::Point::new(x, y);
            to_screen(rect, [(l.pose.tx + v.x) as f32, (l.pose.ty + v.y) as f32])
        };
        let top = map((x0 + x1) / 2.0, y0);
        let centre = to_screen(rect, [l.pose.tx as f32, l.pose.ty as f32]);
        let up = (top - centre).normalized();
        let up = if up.is_finite() { up } else { Vec2::new(0.0, -1.0) };
        Handles {
            corners: [map(x0, y0), map(x1, y0), map(x1, y1), map(x0, y1)],
            scale: map(x1, y1),
            rotate: top + up * 18.0,
            top,
        }
    }

    fn paint(&self, painter: &Painter) {
        let stroke = Stroke::new(1.0, HANDLE);
        for k in 0..4 {
            painter.line_segment([self.corners[k], self.corners[(k + 1) % 4]], stroke);
        }
        painter.line_segment([self.top, self.rotate], stroke);
        painter.rect_filled(
            Rect::from_center_size(self.scale, Vec2::splat(2.0 * HANDLE_RADIUS)),
            1.0,
            HANDLE,
        );
        painter.circle_filled(self.rotate, HANDLE_RADIUS, HANDLE);
    }

    fn at(&self, p: Pos2) -> Option<DragKind> {
        let near = |q: Pos2| q.distance(p) <= HANDLE_RADIUS + 3.0;
        if near(self.scale) {
            Some(DragKind::Scale)
        } else if near(self.rotate) {
            Some(DragKind::Rotate)
        } else {
            None
        }
    }
}

/// The row of view toggles above the canvas; at its right end, the canvas's
/// Fit button and zoom percentage when `zoom` is given (not while the canvas
/// shows something else, such as the realised calligram). Returns whether a
/// toggle changed.
pub fn view_toggles_ui(ui: &mut Ui, view: &mut View, zoom: Option<&mut CanvasState>) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        changed |= ui.checkbox(&mut view.letters, "Letters").changed();
        changed |= ui.checkbox(&mut view.skeleton, "Skeleton").changed();
        changed |= ui.checkbox(&mut view.occupancy, "Occupancy").changed();
        changed |= ui.checkbox(&mut view.x0, "Prior x0").changed();
        changed |= ui
            .checkbox(&mut view.guide, "Figure guide")
            .on_hover_text("The target silhouettes in use, faint, behind the letters")
            .changed();
        changed |= ui
            .checkbox(&mut view.calligram, "Live calligram")
            .on_hover_text("The final calligram, live: Stage 2 at preview size while Stage 1 runs")
            .changed();
        if let Some(st) = zoom {
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                zoom::zoom_controls_ui(ui, &mut st.nav);
            });
        }
    });
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn approx(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-6, "{a} != {b}");
    }

    #[test]
    fn an_outline_fills_by_the_non_zero_rule_and_keeps_its_counter() {
        // A 10 × 10 square with a 4 × 4 counter wound the other way.
        let ring = |pts: [(f32, f32); 4]| {
            (0..4)
                .map(|k| {
                    [
                        Pos2::new(pts[k].0, pts[k].1),
                        Pos2::new(pts[(k + 1) % 4].0, pts[(k + 1) % 4].1),
                    ]
                })
                .collect::<Vec<_>>()
        };
        let mut segs = ring([(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]);
        segs.extend(ring([(3.0, 3.0), (3.0, 7.0), (7.0, 7.0), (7.0, 3.0)]));
        let clip = Rect::from_min_max(Pos2::new(-5.0, -5.0), Pos2::new(20.0, 20.0));
        let spans = outline_spans(&segs, clip);
        let area: f32 = spans.iter().map(|s| s.2 - s.1).sum();
        assert_eq!(area, 100.0 - 16.0);
        // Row 5 crosses the counter: two spans, the hole left open.
        let row: Vec<_> = spans.iter().filter(|s| s.0 == 5.0).collect();
        assert_eq!(row.len(), 2, "{row:?}");
        assert_eq!((row[0].1, row[0].2, row[1].1, row[1].2), (0.0, 3.0, 7.0, 10.0));
        // Clipped to the paper.
        let small = Rect::from_min_max(Pos2::new(0.0, 0.0), Pos2::new(5.0, 5.0));
        let area: f32 = outline_spans(&segs, small).iter().map(|s| s.2 - s.1).sum();
        assert_eq!(area, 25.0 - 4.0);
    }

    #[test]
    fn drags_move_scale_rotate() {
        let start = Pose::new(0.5, 0.5, 0.02, 0.02, 0.0);
        let d = |kind, by_handle| Drag {
            letter: 0,
            kind,
            by_handle,
            start_pose: start,
            press: [0.6, 0.5],
        };
        let p = dragged_pose(&d(DragKind::Move, false), [0.7, 0.4]);
        approx(p.tx, 0.6);
        approx(p.ty, 0.4);
        let p = dragged_pose(&d(DragKind::Scale, true), [0.7, 0.5]);
        approx(p.sx, 0.04);
        let p = dragged_pose(&d(DragKind::Rotate, false), [0.5, 0.6]);
        approx(p.rot, std::f64::consts::FRAC_PI_2);
    }
}

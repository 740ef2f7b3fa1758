//! Zoom and pan of the canvas: where the paper sits in the canvas panel
//! ([`ZoomPan`], plain geometry) and the input that moves it ([`Navigation`]:
//! the wheel and pinch zoom about the pointer; a middle-button drag, or a
//! primary drag with Space held, pans; `0`, Ctrl+0, a middle double-click or
//! the Fit button go back to 1×). Only the paper scales: pick slack and handle
//! sizes stay in screen points.

use egui::{CursorIcon, Key, Modifiers, PointerButton, Pos2, Rect, Response, Ui, Vec2};

use super::square_in;

/// Zoom per point of wheel scroll: egui's own Ctrl+wheel speed.
const WHEEL_ZOOM_SPEED: f32 = 1.0 / 200.0;
/// How much of the paper a pan keeps inside the panel, screen points (less on a tiny panel).
const KEEP_VISIBLE: f32 = 32.0;

/// The paper's place in the canvas panel: the panel's centred square, scaled
/// by `zoom` about its centre, then moved by `offset` (screen points).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZoomPan {
    pub zoom: f32,
    pub offset: Vec2,
}

impl Default for ZoomPan {
    fn default() -> Self {
        Self::FIT
    }
}

impl ZoomPan {
    pub const MIN_ZOOM: f32 = 0.5;
    pub const MAX_ZOOM: f32 = 16.0;
    /// 1×, centred: the paper is the panel's square.
    pub const FIT: ZoomPan = ZoomPan {
        zoom: 1.0,
        offset: Vec2::ZERO,
    };

    /// `zoom` clamped to the limits; anything not finite gives [`Self::FIT`].
    pub fn new(zoom: f32, offset: Vec2) -> Self {
        let v = ZoomPan {
            zoom: zoom.clamp(Self::MIN_ZOOM, Self::MAX_ZOOM),
            offset,
        };
        if v.is_finite() {
            v
        } else {
            Self::FIT
        }
    }

    pub fn is_finite(&self) -> bool {
        self.zoom.is_finite() && self.offset.is_finite()
    }

    pub fn is_fit(&self) -> bool {
        *self == Self::FIT
    }

    /// The paper on screen for the canvas panel `panel`. Paper coordinates
    /// ([0, 1]²) map to `paper.min + p * paper.width()` and back, as for an
    /// unzoomed square, so every drawing and picking function takes this rect.
    pub fn paper(&self, panel: Rect) -> Rect {
        let square = square_in(panel);
        Rect::from_center_size(square.center() + self.offset, square.size() * self.zoom)
    }

    /// Zoomed by `factor` about the screen point `at`: the paper point under
    /// `at` stays under it (unless the zoom limits or the pan limit bite).
    #[must_use]
    pub fn zoomed_about(self, panel: Rect, at: Pos2, factor: f32) -> Self {
        let zoom = self.zoom * factor;
        if zoom.is_nan() || zoom < 0.0 || !at.is_finite() || !panel.is_finite() {
            return self;
        }
        let zoom = zoom.clamp(Self::MIN_ZOOM, Self::MAX_ZOOM);
        // The paper's centre sits at `at - (at - centre) * ratio` after the zoom.
        let from_centre = at - square_in(panel).center();
        let offset = from_centre - (from_centre - self.offset) * (zoom / self.zoom);
        if !offset.is_finite() {
            return self;
        }
        ZoomPan { zoom, offset }.clamped(panel)
    }

    /// Moved by `delta` screen points, keeping some paper in the panel.
    #[must_use]
    pub fn panned(self, panel: Rect, delta: Vec2) -> Self {
        let offset = self.offset + delta;
        if !offset.is_finite() || !panel.is_finite() {
            return self;
        }
        ZoomPan { offset, ..self }.clamped(panel)
    }

    /// "150 %".
    pub fn percent(&self) -> String {
        format!("{:.0} %", self.zoom * 100.0)
    }

    /// At least [`KEEP_VISIBLE`] points of paper stay inside the panel on each
    /// axis, so a pan or zoom cannot lose the paper.
    fn clamped(self, panel: Rect) -> Self {
        let side = square_in(panel).width();
        let keep = KEEP_VISIBLE.min(side * 0.25);
        let reach = (Vec2::splat(side * self.zoom) + panel.size()) * 0.5 - Vec2::splat(keep);
        // `max` maps NaN to 0, so the clamp's bounds are ordered.
        let reach = reach.max(Vec2::ZERO);
        ZoomPan {
            offset: self.offset.clamp(-reach, reach),
            ..self
        }
    }
}

/// A pan drag under way: the pointer where the last frame left it.
#[derive(Clone, Copy, Debug)]
struct Pan {
    last: Pos2,
}

/// The canvas's view and the navigation input that moves it (per window,
/// never saved).
#[derive(Debug, Default)]
pub(super) struct Navigation {
    pub(super) view: ZoomPan,
    pan: Option<Pan>,
    /// Space is held or a pan is under way: the pointer is the hand, letters
    /// are not picked or dragged.
    hand: bool,
    /// A Space+primary pan started since `take_space_pan` last asked.
    pub(super) space_panned: bool,
}

impl Navigation {
    /// Reads this frame's navigation input over the canvas widget `response`
    /// (its rect is the panel), before anything is drawn with the view.
    pub(super) fn update(&mut self, ui: &Ui, response: &Response) {
        let space = ui.input(|i| i.key_down(Key::Space));
        self.pan_input(ui, response, space);
        if response.hovered() {
            self.zoom_input(ui, response.rect);
            if response.double_clicked_by(PointerButton::Middle) || reset_key(ui) {
                self.view = ZoomPan::FIT;
            }
        }
        self.hand = space || self.pan.is_some();
        if self.pan.is_some() {
            ui.ctx().set_cursor_icon(CursorIcon::Grabbing);
        } else if space && response.hovered() {
            ui.ctx().set_cursor_icon(CursorIcon::Grab);
        }
    }

    pub(super) fn is_hand(&self) -> bool {
        self.hand
    }

    pub(super) fn is_panning(&self) -> bool {
        self.pan.is_some()
    }

    fn pan_input(&mut self, ui: &Ui, response: &Response, space: bool) {
        if self.pan.is_none() && response.drag_started() {
            let by_middle = response.drag_started_by(PointerButton::Middle);
            let by_space = space && response.drag_started_by(PointerButton::Primary);
            let from = ui
                .input(|i| i.pointer.press_origin())
                .or(response.interact_pointer_pos());
            if let (true, Some(last)) = (by_middle || by_space, from) {
                self.pan = Some(Pan { last });
                self.space_panned |= by_space;
            }
        }
        let Some(pan) = self.pan.as_mut() else {
            return;
        };
        if !response.dragged() {
            self.pan = None;
            return;
        }
        if let Some(p) = response.interact_pointer_pos() {
            self.view = self.view.panned(response.rect, p - pan.last);
            pan.last = p;
        }
    }

    /// The wheel (plain: the canvas does not scroll), Ctrl+wheel and pinch,
    /// about the pointer.
    fn zoom_input(&mut self, ui: &Ui, panel: Rect) {
        let (scroll, pinch, at) =
            ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta(), i.pointer.hover_pos()));
        let factor = pinch * (scroll * WHEEL_ZOOM_SPEED).exp();
        let Some(at) = at else { return };
        if factor == 1.0 {
            return;
        }
        self.view = self.view.zoomed_about(panel, at, factor);
        // The wheel was spent here: nothing behind the canvas scrolls with it.
        ui.ctx().input_mut(|i| i.smooth_scroll_delta.y = 0.0);
    }
}

/// `0` or Ctrl+0 (taken before egui's own Ctrl+0, which resets the UI zoom),
/// unless a text field has the keyboard.
fn reset_key(ui: &Ui) -> bool {
    !ui.ctx().egui_wants_keyboard_input()
        && ui.ctx().input_mut(|i| {
            i.consume_key(Modifiers::COMMAND, Key::Num0) || i.consume_key(Modifiers::NONE, Key::Num0)
        })
}

/// Fit and the zoom percentage, laid out right to left (the percentage last on the row).
pub(super) fn zoom_controls_ui(ui: &mut Ui, nav: &mut Navigation) {
    let height = ui.spacing().interact_size.y;
    ui.add_sized([52.0, height], egui::Label::new(nav.view.percent()))
        .on_hover_text("Canvas zoom: the wheel zooms about the pointer; drag with the middle button, or with Space held, to pan");
    let fit = ui
        .button("Fit")
        .on_hover_text("Back to 100 %, centred (0 over the canvas, or double-click the middle button)");
    if fit.clicked() {
        nav.view = ZoomPan::FIT;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Pos2, b: Pos2) {
        assert!(a.distance(b) < 1e-3, "{a:?} != {b:?}");
    }

    /// A panel wider than tall, as in the app.
    fn panel() -> Rect {
        Rect::from_min_size(Pos2::new(300.0, 60.0), Vec2::new(700.0, 500.0))
    }

    fn to_screen(paper: Rect, p: [f32; 2]) -> Pos2 {
        super::super::to_screen(paper, p)
    }

    fn to_canvas(paper: Rect, p: Pos2) -> [f32; 2] {
        super::super::to_canvas(paper, p)
    }

    #[test]
    fn fit_is_the_centred_square() {
        assert_eq!(ZoomPan::FIT.paper(panel()), square_in(panel()));
        assert_eq!(ZoomPan::default().percent(), "100 %");
    }

    #[test]
    fn screen_and_canvas_round_trip_under_zoom_and_pan() {
        for v in [
            ZoomPan::FIT,
            ZoomPan::new(2.5, Vec2::new(-120.0, 40.0)),
            ZoomPan::new(0.5, Vec2::new(30.0, -10.0)),
            ZoomPan::new(16.0, Vec2::new(2000.0, -3000.0)),
        ] {
            let paper = v.paper(panel());
            for p in [[0.0, 0.0], [0.25, 0.75], [1.0, 0.5], [-0.2, 1.3]] {
                let q = to_canvas(paper, to_screen(paper, p));
                assert!(
                    (q[0] - p[0]).abs() < 1e-4 && (q[1] - p[1]).abs() < 1e-4,
                    "{v:?}: {p:?} -> {q:?}"
                );
            }
            let s = Pos2::new(512.0, 333.0);
            close(to_screen(paper, to_canvas(paper, s)), s);
        }
    }

    #[test]
    fn zoom_about_a_point_keeps_it_fixed() {
        let at = Pos2::new(700.0, 250.0);
        let mut v = ZoomPan::new(1.0, Vec2::new(15.0, -20.0));
        for factor in [2.0, 1.7, 0.6, 3.0] {
            let before = to_canvas(v.paper(panel()), at);
            v = v.zoomed_about(panel(), at, factor);
            close(to_screen(v.paper(panel()), before), at);
        }
        approx(v.zoom, 2.0 * 1.7 * 0.6 * 3.0);
    }

    #[test]
    fn zoom_is_clamped_and_pan_keeps_paper_in_view() {
        let at = square_in(panel()).center();
        assert_eq!(
            ZoomPan::FIT.zoomed_about(panel(), at, 1e6).zoom,
            ZoomPan::MAX_ZOOM
        );
        assert_eq!(
            ZoomPan::FIT.zoomed_about(panel(), at, 1e-6).zoom,
            ZoomPan::MIN_ZOOM
        );
        assert_eq!(
            ZoomPan::FIT.zoomed_about(panel(), at, 0.0).zoom,
            ZoomPan::MIN_ZOOM
        );
        let far = ZoomPan::FIT.panned(panel(), Vec2::new(1e7, -1e7));
        let overlap = far.paper(panel()).intersect(panel());
        assert!(
            overlap.width() >= KEEP_VISIBLE - 1e-3 && overlap.height() >= KEEP_VISIBLE - 1e-3,
            "{overlap:?}"
        );
    }

    #[test]
    fn non_finite_input_changes_nothing() {
        let v = ZoomPan::new(3.0, Vec2::new(10.0, 5.0));
        let nan = f32::NAN;
        let inf = f32::INFINITY;
        assert_eq!(v.zoomed_about(panel(), Pos2::new(nan, 1.0), 2.0), v);
        assert_eq!(v.zoomed_about(panel(), Pos2::new(500.0, 300.0), nan), v);
        assert_eq!(v.zoomed_about(panel(), Pos2::new(500.0, 300.0), -1.0), v);
        assert_eq!(v.zoomed_about(panel(), Pos2::new(inf, 300.0), 2.0), v);
        assert_eq!(v.panned(panel(), Vec2::new(nan, 0.0)), v);
        assert_eq!(v.panned(panel(), Vec2::new(inf, 0.0)), v);
        let bad = Rect::from_min_max(Pos2::new(nan, 0.0), Pos2::new(inf, nan));
        assert_eq!(v.zoomed_about(bad, Pos2::new(1.0, 1.0), 2.0), v);
        assert_eq!(v.panned(bad, Vec2::new(1.0, 1.0)), v);
        assert_eq!(ZoomPan::new(nan, Vec2::ZERO), ZoomPan::FIT);
        assert_eq!(ZoomPan::new(2.0, Vec2::new(inf, 0.0)), ZoomPan::FIT);
        // A huge zoom in gives the largest zoom; the view stays finite.
        let huge = v.zoomed_about(panel(), Pos2::new(500.0, 300.0), (1e30f32).exp());
        assert!(huge.is_finite() && huge.zoom == ZoomPan::MAX_ZOOM, "{huge:?}");
        // A zero-sized panel still gives a finite paper.
        let empty = Rect::from_min_size(Pos2::new(10.0, 10.0), Vec2::ZERO);
        assert!(v
            .zoomed_about(empty, Pos2::new(10.0, 10.0), 2.0)
            .paper(empty)
            .is_finite());
    }

    fn approx(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-4, "{a} != {b}");
    }
}

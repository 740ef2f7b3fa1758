//! Zoom and pan on the canvas: the wheel and pinch zoom about the pointer, Fit
//! and `0` go back to 100 %, the middle button and Space+drag pan, and letters
//! dragged under zoom move by the screen motion over the zoom.

use egui::accesskit::Role;
use egui::{
    Event, Key, Modifiers, MouseWheelSource, MouseWheelUnit, PointerButton, Pos2, Rect, TouchPhase, Vec2,
};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use telligram::{Layout, Params, Pose, Project, Run, SkeletonFont};
use telligram_ui::canvas::{self, CanvasEvent, CanvasInput, CanvasState, Layers, ZoomPan};
use telligram_ui::scene::Scene;
use telligram_ui::state::View;
use telligram_ui::TelligramApp;

use super::{config, fast_params, harness};

const TEXT: &str = "CD\nAB";

fn text_layout() -> (SkeletonFont, Layout) {
    let params = Params::default().layout;
    let font = SkeletonFont::embedded(params.joint_spacing).unwrap_or_else(|e| panic!("font: {e}"));
    let l = telligram::layout(TEXT, &font, &params, 40, &[]).unwrap_or_else(|e| panic!("layout: {e}"));
    (font, l)
}

/// A joint of letter 0 ('C') in canvas units, and the letter's pose.
fn letter_0() -> ([f32; 2], Pose) {
    let (font, l) = text_layout();
    let j = l.canvas_joints(&font, 0)[0];
    ([j.x as f32, j.y as f32], l.letters[0].pose)
}

fn on_screen(paper: Rect, p: [f32; 2]) -> Pos2 {
    paper.min + Vec2::new(p[0], p[1]) * paper.width()
}

fn in_canvas(paper: Rect, p: Pos2) -> [f32; 2] {
    let v = (p - paper.min) / paper.width();
    [v.x, v.y]
}

fn app_harness(dir: &std::path::Path) -> Harness<'static, TelligramApp> {
    let mut h = harness(TelligramApp::new(config(
        dir,
        Project::new(Run::new(TEXT, "camel", 0, fast_params(50))),
    )));
    h.step();
    h
}

fn panel(h: &Harness<'_, TelligramApp>) -> Rect {
    h.get_by_role(Role::Canvas).rect()
}

fn paper(h: &Harness<'_, TelligramApp>) -> Rect {
    h.state().canvas_view().paper(panel(h))
}

fn wheel(delta: Vec2, modifiers: Modifiers) -> Event {
    Event::MouseWheel {
        unit: MouseWheelUnit::Line,
        delta,
        phase: TouchPhase::Move,
        source: MouseWheelSource::Unknown,
        modifiers,
    }
}

fn button(pos: Pos2, button: PointerButton, pressed: bool) -> Event {
    Event::PointerButton {
        pos,
        button,
        pressed,
        modifiers: Modifiers::NONE,
    }
}

fn steps<S>(h: &mut Harness<'_, S>, n: usize) {
    for _ in 0..n {
        h.step();
    }
}

/// A primary drag from `from` by `by`, in five moves, the last frame at the end point before the release.
fn drag<S>(h: &mut Harness<'_, S>, from: Pos2, by: Vec2) {
    h.drag_at(from);
    h.step();
    for k in 1..=5 {
        h.hover_at(from + by * (k as f32 / 5.0));
        h.step();
    }
    h.drop_at(from + by);
    h.step();
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() < 1e-4, "{what}: {a} != {b}");
}

#[test]
fn wheel_zooms_about_the_pointer_and_fit_resets() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(dir.path());
    assert!(h.query_by_label("100 %").is_some(), "no zoom percentage");
    let at = panel(&h).center() + Vec2::new(60.0, -40.0);
    h.hover_at(at);
    h.step();
    let under = in_canvas(paper(&h), at);
    h.event(wheel(Vec2::new(0.0, 2.0), Modifiers::NONE));
    steps(&mut h, 40);
    let v = h.state().canvas_view();
    assert!(v.zoom > 1.2, "the wheel did not zoom in: {v:?}");
    assert!(h.query_by_label("100 %").is_none());
    assert!(
        h.query_by_label(&v.percent()).is_some(),
        "{} is not shown",
        v.percent()
    );
    let now = on_screen(paper(&h), under);
    assert!(
        now.distance(at) < 0.5,
        "the point under the pointer moved: {now:?} != {at:?}"
    );

    // Ctrl+wheel (egui's zoom gesture) zooms too; the other way zooms out.
    h.event(wheel(Vec2::new(0.0, -2.0), Modifiers::COMMAND));
    steps(&mut h, 40);
    assert!(
        h.state().canvas_view().zoom < v.zoom,
        "Ctrl+wheel did not zoom out"
    );

    h.get_by_label("Fit").click();
    h.step();
    assert_eq!(h.state().canvas_view(), ZoomPan::FIT);
    assert!(h.query_by_label("100 %").is_some());
}

#[test]
fn zero_key_and_middle_double_click_fit_over_the_canvas() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(dir.path());
    let at = panel(&h).center();
    h.hover_at(at);
    h.event(Event::Zoom(3.0));
    h.step();
    assert_eq!(h.state().canvas_view().zoom, 3.0);
    h.key_press(Key::Num0);
    h.step();
    assert!(h.state().canvas_view().is_fit(), "0 did not fit");

    h.event(Event::Zoom(2.0));
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Num0);
    h.step();
    assert!(h.state().canvas_view().is_fit(), "Ctrl+0 did not fit");

    h.event(Event::Zoom(2.0));
    h.step();
    // In one frame: the harness's frames are 0.25 s apart, a double-click is at most 0.3 s.
    for pressed in [true, false, true, false] {
        h.input_mut()
            .events
            .push(button(at, PointerButton::Middle, pressed));
    }
    h.step();
    assert!(
        h.state().canvas_view().is_fit(),
        "a middle double-click did not fit"
    );

    // Away from the canvas, 0 is not the canvas's.
    h.event(Event::Zoom(2.0));
    h.step();
    h.hover_at(Pos2::new(5.0, 5.0));
    h.key_press(Key::Num0);
    h.step();
    assert_eq!(h.state().canvas_view().zoom, 2.0);
}

#[test]
fn a_letter_dragged_under_zoom_moves_by_the_screen_motion_over_the_zoom() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(dir.path());
    let (joint, start) = letter_0();
    // Zoom 2.5× about the letter's joint: it stays under the pointer.
    let from = on_screen(paper(&h), joint);
    h.hover_at(from);
    h.event(Event::Zoom(2.5));
    h.step();
    let zoomed = paper(&h);
    assert_eq!(h.state().canvas_view().zoom, 2.5);
    assert!(on_screen(zoomed, joint).distance(from) < 1e-3);
    let side = panel(&h).width().min(panel(&h).height());
    assert!((zoomed.width() - 2.5 * side).abs() < 1e-3, "{zoomed:?}");

    let by = Vec2::new(40.0, 20.0);
    drag(&mut h, from, by);
    let pose = h
        .state()
        .document()
        .run
        .overrides
        .first()
        .copied()
        .flatten()
        .expect("no hand pose after the drag");
    let side = f64::from(zoomed.width());
    close(pose.tx - start.tx, f64::from(by.x) / side, "tx");
    close(pose.ty - start.ty, f64::from(by.y) / side, "ty");
    assert_eq!(
        (pose.sx, pose.rot),
        (start.sx, start.rot),
        "the drag did more than move"
    );
    assert_eq!(h.state().canvas_view().zoom, 2.5, "the drag changed the zoom");
}

#[test]
fn space_drag_and_middle_drag_pan_without_moving_letters() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(dir.path());
    let (joint, _) = letter_0();
    let from = on_screen(paper(&h), joint);
    h.hover_at(from);
    h.key_down(Key::Space);
    h.step();
    drag(&mut h, from, Vec2::new(40.0, 20.0));
    h.key_up(Key::Space);
    h.step();
    let v = h.state().canvas_view();
    assert!(
        h.state().document().run.overrides.iter().all(Option::is_none),
        "a letter moved"
    );
    assert_eq!(v.zoom, 1.0);
    assert!((v.offset - Vec2::new(40.0, 20.0)).length() < 1e-3, "{v:?}");

    // The middle button pans by the same rule, from where the paper is.
    let from = on_screen(paper(&h), joint);
    h.event(button(from, PointerButton::Middle, true));
    for k in 1..=4 {
        h.hover_at(from + Vec2::new(-10.0 * k as f32, 5.0 * k as f32));
    }
    h.event(button(
        from + Vec2::new(-40.0, 20.0),
        PointerButton::Middle,
        false,
    ));
    h.step();
    let v = h.state().canvas_view();
    assert!((v.offset - Vec2::new(0.0, 40.0)).length() < 1e-3, "{v:?}");
    assert!(
        h.state().document().run.overrides.iter().all(Option::is_none),
        "a letter moved"
    );
    // The paper is still picked where it is drawn: a plain drag moves the letter.
    let from = on_screen(paper(&h), joint);
    drag(&mut h, from, Vec2::new(10.0, 0.0));
    assert!(
        h.state().document().run.overrides[0].is_some(),
        "no hand pose after the drag"
    );
}

/// The canvas alone, to see its events and its Space-pan flag.
struct Alone {
    canvas: CanvasState,
    scene: Scene,
    events: Vec<CanvasEvent>,
}

fn canvas_harness() -> Harness<'static, Alone> {
    let (font, l) = text_layout();
    let scene = Scene::from_layout(&l, &font, Params::default().layout.stroke_radius, &[]);
    let alone = Alone {
        canvas: CanvasState::default(),
        scene,
        events: Vec::new(),
    };
    Harness::builder().with_size([600.0, 500.0]).build_ui_state(
        |ui, a: &mut Alone| {
            let view = View::default();
            let input = CanvasInput {
                scene: &a.scene,
                layers: Layers::default(),
                view: &view,
                selected: None,
                editable: true,
                stroke_radius_font: Params::default().layout.stroke_radius,
                overlay: None,
            };
            let events = canvas::canvas_ui(ui, &mut a.canvas, &input);
            a.events.extend(events);
        },
        alone,
    )
}

#[test]
fn take_space_pan_reports_each_space_pan_once() {
    let mut h = canvas_harness();
    h.step();
    let rect = h.get_by_role(Role::Canvas).rect();
    let (joint, _) = letter_0();
    let from = on_screen(h.state().canvas.view().paper(rect), joint);

    // A plain drag moves the letter and is no pan.
    drag(&mut h, from, Vec2::new(30.0, 0.0));
    assert!(h.state().events.contains(&CanvasEvent::DragStarted));
    assert!(!h.state_mut().canvas.take_space_pan());
    h.state_mut().events.clear();

    // With Space held: a pan, no letter event, reported once.
    h.key_down(Key::Space);
    h.step();
    h.drag_at(from);
    h.step();
    h.hover_at(from + Vec2::new(20.0, 10.0));
    h.step();
    assert!(h.state().canvas.is_panning());
    h.drop_at(from + Vec2::new(20.0, 10.0));
    h.step();
    h.key_up(Key::Space);
    h.step();
    assert!(!h.state().canvas.is_panning());
    assert!(h.state().events.is_empty(), "{:?}", h.state().events);
    assert!(h.state().canvas.view().offset.length() > 10.0);
    assert!(h.state_mut().canvas.take_space_pan());
    assert!(!h.state_mut().canvas.take_space_pan(), "reported twice");

    // A Space press without a drag, and a middle-button pan, are not Space pans.
    h.key_press(Key::Space);
    h.step();
    let at = rect.center();
    h.event(button(at, PointerButton::Middle, true));
    h.hover_at(at + Vec2::new(0.0, 30.0));
    h.event(button(at + Vec2::new(0.0, 30.0), PointerButton::Middle, false));
    h.step();
    assert!(!h.state_mut().canvas.take_space_pan());
    assert!(h.state().events.is_empty(), "{:?}", h.state().events);
}

#[test]
fn huge_and_non_finite_wheel_input_keeps_the_view_finite() {
    let mut h = canvas_harness();
    h.step();
    let at = h.get_by_role(Role::Canvas).rect().center();
    h.hover_at(at);
    for delta in [1e30, -1e30, f32::INFINITY, f32::NAN] {
        h.event(Event::MouseWheel {
            unit: MouseWheelUnit::Point,
            delta: Vec2::new(0.0, delta),
            phase: TouchPhase::Move,
            source: MouseWheelSource::Unknown,
            modifiers: Modifiers::NONE,
        });
        h.event(Event::Zoom(delta));
        steps(&mut h, 3);
        let v = h.state().canvas.view();
        assert!(v.is_finite(), "{delta}: {v:?}");
        assert!(
            (ZoomPan::MIN_ZOOM..=ZoomPan::MAX_ZOOM).contains(&v.zoom),
            "{delta}: {v:?}"
        );
    }
}

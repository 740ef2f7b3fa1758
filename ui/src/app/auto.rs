//! *Auto*, type to see: an edit (the text, the prompt, the layout, a control)
//! arms a timer; after [`AUTO_DEBOUNCE`] (`AppConfig::auto_debounce`) without another edit, Stage 1 starts
//! again from the layout (hand-set poses and pins kept, the Live calligram view
//! on so the calligram forms on the canvas) and, when it finishes, Stage 2
//! realises it. An edit that only Stage 2 reads (Fill, Weight) with a finished
//! state realises again without a new Stage 1. The work is the toolbar's:
//! `start` and `realize`, as Start and Realize call them.

use std::time::{Duration, Instant};

use super::TelligramApp;
use crate::worker::RunStatus;

/// The quiet after the last edit before Auto acts.
pub const AUTO_DEBOUNCE: Duration = Duration::from_millis(400);

/// What an edit asks Auto to redo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Redo {
    /// Stage 1 from the layout, then Stage 2.
    Stage1,
    /// Stage 2 on the state there is (Stage 1 when there is none).
    Stage2,
}

/// Auto's timer and what it owes.
#[derive(Debug)]
pub struct AutoState {
    /// The quiet time after the last edit.
    debounce: Duration,
    /// When the edits are quiet long enough to act.
    due: Option<Instant>,
    /// An edit since the last action needs Stage 1 again.
    stage1: bool,
    /// The run Auto started realises when it finishes.
    pub(super) realize_when_done: bool,
    /// Runs started (by Auto or by hand) since the app started, for tests.
    pub(super) runs_started: usize,
    /// Calligrams Stage 2 made (by Auto or Realize) since the app started.
    pub(super) calligrams_made: usize,
    /// The Stage 2 in flight is Auto's: it shows no banner (a banner coming
    /// and going moves the panels under the designer's typing).
    pub(super) quiet_realize: bool,
    /// When the last edit Auto heard of happened (its log measures from it).
    pub(super) last_edit: Option<Instant>,
}

impl AutoState {
    pub(super) fn new(debounce: Duration) -> Self {
        AutoState {
            debounce,
            due: None,
            stage1: false,
            realize_when_done: false,
            runs_started: 0,
            calligrams_made: 0,
            quiet_realize: false,
            last_edit: None,
        }
    }
}

impl TelligramApp {
    /// Whether Auto is on.
    pub fn auto(&self) -> bool {
        self.data.auto.unwrap_or(self.auto_default)
    }

    /// Switches Auto on or off (saved with the app's data).
    pub fn set_auto(&mut self, on: bool) {
        if self.data.auto != Some(on) {
            self.data.auto = Some(on);
            self.save_app_data();
        }
        if !on {
            self.auto_state.due = None;
            self.auto_state.stage1 = false;
            self.auto_state.realize_when_done = false;
        }
    }

    /// Stage 1 runs started since the app started (by Auto or Start).
    pub fn runs_started(&self) -> usize {
        self.auto_state.runs_started
    }

    /// Calligrams Stage 2 made since the app started (by Auto or Realize).
    pub fn calligrams_made(&self) -> usize {
        self.auto_state.calligrams_made
    }

    /// Whether Auto waits for the edits to go quiet.
    pub fn auto_pending(&self) -> bool {
        self.auto_state.due.is_some()
    }

    /// An edit happened: with Auto on, (re)arm the timer.
    pub(super) fn auto_edit(&mut self, redo: Redo) {
        if !self.auto() {
            return;
        }
        let now = Instant::now();
        self.auto_state.last_edit = Some(now);
        self.auto_state.due = Some(now + self.auto_state.debounce);
        self.auto_state.stage1 |= redo == Redo::Stage1;
    }

    /// Once per frame after the actions: act when the timer is due (asking
    /// for a frame then if it is not), realise a finished Auto run.
    pub(super) fn auto_tick(&mut self, ctx: &egui::Context) {
        if let Some(due) = self.auto_state.due {
            let now = Instant::now();
            if now < due {
                ctx.request_repaint_after(due - now);
            } else if self.realizing.is_none() {
                self.auto_state.due = None;
                self.auto_act(ctx);
            } else {
                // Stage 2 of an earlier edit is still out: act after it.
                ctx.request_repaint_after(Duration::from_millis(50));
            }
        }
        if self.auto_state.realize_when_done
            && !self.live.is_active()
            && self.live.status == Some(RunStatus::Finished)
            && self.realizing.is_none()
        {
            self.auto_state.realize_when_done = false;
            self.auto_realize(ctx);
        }
    }

    /// Realize, without its banners.
    fn auto_realize(&mut self, ctx: &egui::Context) {
        self.auto_state.quiet_realize = true;
        self.realize(ctx);
        if self.realizing.is_none() {
            self.auto_state.quiet_realize = false;
        }
    }

    fn auto_act(&mut self, ctx: &egui::Context) {
        let stage1 = std::mem::take(&mut self.auto_state.stage1);
        if self.doc.run.text.trim().is_empty()
            || self.doc.run.silhouette.is_empty()
            || self.layout_error().is_some()
        {
            return;
        }
        let has_state = self.live.latest.is_some() || self.doc.state.is_some();
        if !stage1 && has_state {
            if self.live.is_active() {
                // The run in progress already has the new params and
                // realises with them when it ends.
                return;
            }
            self.auto_realize(ctx);
            return;
        }
        self.clear_result();
        self.live_calligram.clear();
        if !self.data.view.calligram {
            self.data.view.calligram = true;
            self.save_app_data();
        }
        self.auto_state.realize_when_done = true;
        self.start(ctx);
    }
}

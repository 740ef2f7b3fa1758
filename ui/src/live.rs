//! Live state of a Stage 1 run on the UI side: the worker handle, the newest
//! progress and what is derived from it once per arrival (scenes, textures,
//! the loss history, the iteration rate). Nothing here is saved.

use std::collections::VecDeque;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::canvas::CanvasTextures;
use crate::live_outlines::{self, OutlineThread, Outlines};
use crate::plot::LossHistory;
use crate::scene::Scene;
use crate::worker::{Command, Event, Progress, RunRequest, RunStatus, Worker};

/// How long one frame may spend taking events off the channel.
pub const DRAIN_BUDGET: Duration = Duration::from_millis(2);

/// The UI's view of the run.
#[derive(Default)]
pub struct Live {
    worker: Option<Worker>,
    /// `None` before any run (or after a result was cleared).
    pub status: Option<RunStatus>,
    pub latest: Option<Box<Progress>>,
    /// One scene per particle of `latest`.
    pub scenes: Vec<Scene>,
    pub textures: CanvasTextures,
    pub losses: LossHistory,
    rate: RateMeter,
    /// Progress events taken off the channel since the run started (for tests and the bench).
    pub received: usize,
    /// A new progress arrived since the app last looked (set by `poll`).
    pub fresh: bool,
    /// Workers let go of, still finishing their last iteration.
    retired: Vec<JoinHandle<()>>,
    /// When the run started, and the iteration it started from.
    started: Option<(Instant, usize)>,
    /// Builds an outline font's bent outlines off the UI thread (started on
    /// the first snapshot that needs it).
    outline_thread: Option<OutlineThread>,
    /// The newest outlines built, on the scenes until newer ones come.
    outlines: Option<Outlines>,
}

impl Live {
    /// Spawns the worker; `ctx` is woken after every event it sends.
    pub fn start(&mut self, req: RunRequest, ctx: &egui::Context) -> std::io::Result<()> {
        let continuing = req.project.state.is_some();
        let from = req.project.state.as_ref().map_or(0, |s| s.iteration);
        self.started = Some((Instant::now(), from));
        let ctx = ctx.clone();
        let worker = Worker::spawn(req, move || ctx.request_repaint())?;
        self.retire();
        self.worker = Some(worker);
        self.status = Some(RunStatus::Preparing);
        self.rate = RateMeter::default();
        self.received = 0;
        if !continuing {
            self.losses.clear();
        }
        Ok(())
    }

    pub fn is_active(&self) -> bool {
        self.worker.is_some()
    }

    /// Sends a command; false if there is no worker to take it.
    pub fn send(&self, cmd: Command) -> bool {
        self.worker.as_ref().is_some_and(|w| w.send(cmd))
    }

    pub fn thread_name(&self) -> Option<&str> {
        self.worker.as_ref().and_then(Worker::thread_name)
    }

    /// Drains the channel under [`DRAIN_BUDGET`]; keeps the newest progress and
    /// returns the other events for the app to handle. Never blocks.
    pub fn poll(&mut self, ctx: &egui::Context) -> Vec<Event> {
        self.retired.retain(|t| !t.is_finished());
        if let Some(o) = self.outline_thread.as_mut().and_then(OutlineThread::take) {
            live_outlines::attach(&mut self.scenes, &o);
            self.outlines = Some(o);
        }
        let Some(w) = &mut self.worker else {
            return Vec::new();
        };
        let drained = w.drain(DRAIN_BUDGET);
        let connected = w.is_connected();
        for (it, l) in &drained.losses {
            self.losses.push(*it, l);
        }
        if let Some(p) = drained.latest {
            self.accept(ctx, p);
        }
        for e in &drained.events {
            match e {
                Event::Status(RunStatus::Finished) => {
                    self.status = Some(RunStatus::Finished);
                    self.log_finished();
                }
                Event::Status(s) => self.status = Some(*s),
                Event::Failed(_) => self.status = Some(RunStatus::Stopped),
                _ => {}
            }
        }
        // A finished run lets its worker go: nothing runs, Stop has nothing to
        // stop, and Start continues from the final state (e.g. with more steps).
        if !connected || matches!(self.status, Some(RunStatus::Stopped | RunStatus::Finished)) {
            self.retire();
            if !connected && self.status != Some(RunStatus::Finished) {
                self.status = Some(RunStatus::Stopped);
            }
        }
        drained.events
    }

    /// Writes the finished run's rate to stderr (what a real-window check
    /// reads; the status bar shows it live).
    fn log_finished(&mut self) {
        let (Some((t, from)), Some(p)) = (self.started.take(), &self.latest) else {
            return;
        };
        let secs = t.elapsed().as_secs_f64();
        let done = p.snapshot.iteration.saturating_sub(from);
        eprintln!(
            "telligram-ui: Stage 1 finished: {done} iterations in {secs:.2} s ({:.0} it/s, preparing included)",
            done as f64 / secs.max(1e-9)
        );
    }

    fn accept(&mut self, ctx: &egui::Context, p: Box<Progress>) {
        let base = p.state.base_scale;
        self.scenes = (0..p.snapshot.particles.len())
            .map(|j| Scene::from_snapshot(&p.snapshot, j, base, None))
            .collect();
        // An outline font's letters: their outlines, bent with the skeletons,
        // come from the outline thread; the newest ones stay on until then.
        if live_outlines::uses_outlines(&p.snapshot.params.layout.font) {
            if let Some(o) = &self.outlines {
                live_outlines::attach(&mut self.scenes, o);
            }
            if self.outline_thread.is_none() {
                let c = ctx.clone();
                self.outline_thread = OutlineThread::spawn(move || c.request_repaint()).ok();
            }
            if let Some(t) = &mut self.outline_thread {
                t.submit(&p.snapshot, base);
            }
        }
        self.textures.update(ctx, &p.snapshot);
        self.rate.record(p.snapshot.iteration);
        self.received += 1;
        self.fresh = true;
        self.latest = Some(p);
    }

    /// Makes particle `j` of the newest progress the first (the run has
    /// ended: a live run swaps in the worker, `Command::PickParticle`), and
    /// derives the scenes and textures again.
    pub fn swap_particles(&mut self, ctx: &egui::Context, j: usize) {
        let Some(mut p) = self.latest.take() else { return };
        if j < p.state.particles.len() && j < p.snapshot.particles.len() {
            p.state.particles.swap(0, j);
            p.snapshot.particles.swap(0, j);
            if let Some(o) = self.outlines.as_mut().filter(|o| j < o.len()) {
                o.swap(0, j);
            }
        }
        let received = self.received;
        self.accept(ctx, p);
        self.received = received;
    }

    /// Ends the worker (if any) without waiting for it, and forgets the run.
    pub fn clear(&mut self) {
        self.retire();
        self.status = None;
        self.latest = None;
        self.scenes.clear();
        self.outlines = None;
        self.textures.clear();
        self.losses.clear();
        self.rate = RateMeter::default();
    }

    fn retire(&mut self) {
        if let Some(t) = self.worker.take().and_then(Worker::retire) {
            self.retired.push(t);
        }
    }

    /// Ends every worker and waits (up to `timeout`) for their threads, so
    /// that none is inside libtorch when the process exits.
    pub fn shutdown(&mut self, timeout: Duration) {
        self.retire();
        let deadline = Instant::now() + timeout;
        while self.retired.iter().any(|t| !t.is_finished()) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(2));
        }
        for t in self.retired.drain(..) {
            if t.is_finished() {
                let _ = t.join();
            }
        }
    }

    /// Iterations per second over the last second or so, while running.
    pub fn iterations_per_second(&self) -> Option<f64> {
        if self.status == Some(RunStatus::Running) {
            self.rate.rate()
        } else {
            None
        }
    }
}

/// Iterations per second from the arrival times of recent snapshots.
#[derive(Debug, Default)]
struct RateMeter {
    samples: VecDeque<(Instant, usize)>,
}

impl RateMeter {
    const WINDOW: Duration = Duration::from_millis(1500);

    fn record(&mut self, iteration: usize) {
        let now = Instant::now();
        if self.samples.back().is_some_and(|(_, it)| iteration < *it) {
            self.samples.clear();
        }
        self.samples.push_back((now, iteration));
        while self
            .samples
            .front()
            .is_some_and(|(t, _)| now.duration_since(*t) > Self::WINDOW)
        {
            self.samples.pop_front();
        }
    }

    fn rate(&self) -> Option<f64> {
        let (t0, i0) = self.samples.front()?;
        let (t1, i1) = self.samples.back()?;
        let dt = t1.duration_since(*t0).as_secs_f64();
        (dt > 0.05).then(|| (i1 - i0) as f64 / dt)
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        self.shutdown(Duration::from_secs(5));
    }
}

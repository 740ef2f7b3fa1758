//! The Stage 1 worker: a named thread that owns the engine (its tensors never
//! leave it), steps it, and streams plain-data [`Progress`] to the UI.
//!
//! Two channels, one per direction. UI → worker: [`Command`]s over an
//! unbounded channel, read before every iteration (so they take effect at the
//! next one). Worker → UI: [`Event`]s over a small bounded channel filled with
//! `try_send`, so neither side ever waits for the other: when the UI is slow
//! (or its window hidden) the worker keeps stepping and coalesces its progress
//! in an outbox, newest snapshot kept and the loss history merged. Progress
//! goes out at most every [`PROGRESS_INTERVAL`] (the iterations between are
//! merged into the next one, so the loss plot still gets every iteration);
//! every other event goes at once. Every send wakes the UI through the
//! `repaint` callback (`ctx.request_repaint()`): a repaint per iteration kept
//! the UI drawing 200 frames a second, and on a software renderer those
//! frames took the cores Stage 1 runs on.

use std::collections::VecDeque;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, SyncSender, TryRecvError, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use telligram::{Losses, Params, Pipeline, Project, SilhouetteSource, Snapshot, Stage1, State};

/// The thread's name (shows up in debuggers and `top -H`).
pub const THREAD_NAME: &str = "stage1-worker";
/// Events in flight at most; the rest wait, coalesced, in the worker's outbox.
const CHANNEL_CAPACITY: usize = 8;
/// The shortest time between two progress events (about 40 a second, more
/// than a screen shows of a run).
pub const PROGRESS_INTERVAL: Duration = Duration::from_millis(25);

/// Everything a run starts from.
#[derive(Clone, Debug)]
pub struct RunRequest {
    /// The run, and a saved state to continue from instead of the initial
    /// layout (`None`: start from the layout).
    pub project: Project,
    /// Build the run but wait for [`Command::Resume`].
    pub start_paused: bool,
}

/// UI → worker. Each applies before the next iteration.
#[derive(Clone, Debug)]
pub enum Command {
    Pause,
    Resume,
    /// Ends the run; the last state has already been sent.
    Stop,
    /// Back to the initial layout, with a new seed if given.
    Reset {
        seed: Option<u64>,
    },
    /// The whole params; refused ones come back as [`Event::ParamsRejected`].
    SetParams(Box<Params>),
    SetPinned {
        index: usize,
        pinned: bool,
    },
    /// Makes particle `j` the one that continues (and that Stage 2 realises).
    PickParticle(usize),
}

/// Where the run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// Building the prior and the layout (up to a second).
    Preparing,
    Running,
    Paused,
    /// All steps done; Resume continues if `steps` was raised.
    Finished,
    /// The worker has ended.
    Stopped,
}

impl RunStatus {
    pub fn label(self) -> &'static str {
        match self {
            RunStatus::Preparing => "preparing",
            RunStatus::Running => "running",
            RunStatus::Paused => "paused",
            RunStatus::Finished => "finished",
            RunStatus::Stopped => "stopped",
        }
    }
}

/// One iteration's results as plain data.
#[derive(Clone, Debug)]
pub struct Progress {
    pub snapshot: Snapshot,
    /// The full state (small: poses and joints), so the app can save or continue.
    pub state: State,
    /// Losses of every iteration since the last progress the UI received.
    pub losses: Vec<(usize, Losses)>,
}

/// Worker → UI.
#[derive(Debug)]
pub enum Event {
    Progress(Box<Progress>),
    Status(RunStatus),
    ParamsRejected {
        error: String,
        in_force: Box<Params>,
    },
    /// A command or an iteration failed; the run is kept (paused).
    Error(String),
    /// Setting up failed (bad text, unknown prompt…); the worker has ended.
    Failed(String),
}

/// What one [`Worker::drain`] found.
#[derive(Debug, Default)]
pub struct Drained {
    /// The newest progress (older ones are dropped, their losses kept).
    pub latest: Option<Box<Progress>>,
    /// Every loss received, in order.
    pub losses: Vec<(usize, Losses)>,
    /// Other events, in order.
    pub events: Vec<Event>,
}

/// The UI's handle on a running worker. [`Worker::retire`] (or dropping it)
/// disconnects both channels, so the worker ends at its next check; nothing
/// joins on the UI thread while the app runs.
pub struct Worker {
    commands: Sender<Command>,
    events: Receiver<Event>,
    thread: Option<JoinHandle<()>>,
    connected: bool,
}

impl Worker {
    /// Starts the worker thread; `repaint` wakes the UI after each send.
    pub fn spawn(req: RunRequest, repaint: impl Fn() + Send + 'static) -> std::io::Result<Worker> {
        let (cmd_tx, cmd_rx) = mpsc::channel();
        let (ev_tx, ev_rx) = mpsc::sync_channel(CHANNEL_CAPACITY);
        let thread = std::thread::Builder::new()
            .name(THREAD_NAME.to_owned())
            .spawn(move || {
                let mut out = Outbox::new(ev_tx, Box::new(repaint));
                run(req, &cmd_rx, &mut out);
                out.flush_before_exit();
            })?;
        Ok(Worker {
            commands: cmd_tx,
            events: ev_rx,
            thread: Some(thread),
            connected: true,
        })
    }

    /// Queues a command; false if the worker has already ended.
    pub fn send(&self, cmd: Command) -> bool {
        self.commands.send(cmd).is_ok()
    }

    /// Takes what has arrived, for at most `budget`; never blocks.
    pub fn drain(&mut self, budget: Duration) -> Drained {
        let start = Instant::now();
        let mut d = Drained::default();
        loop {
            match self.events.try_recv() {
                Ok(Event::Progress(mut p)) => {
                    d.losses.append(&mut p.losses);
                    d.latest = Some(p);
                }
                Ok(other) => d.events.push(other),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    self.connected = false;
                    break;
                }
            }
            if start.elapsed() >= budget {
                break;
            }
        }
        d
    }

    /// False once the worker has ended and everything it sent was drained.
    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// Whether the thread has ended (for tests).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// The thread's name.
    pub fn thread_name(&self) -> Option<&str> {
        self.thread.as_ref().and_then(|t| t.thread().name())
    }

    /// Lets the worker go: both channels disconnect (so it ends after the
    /// iteration in progress) and the thread handle is returned for a later join.
    pub fn retire(mut self) -> Option<JoinHandle<()>> {
        self.thread.take()
    }
}

/// Events waiting for room in the channel.
struct Outbox {
    tx: SyncSender<Event>,
    queue: VecDeque<Event>,
    repaint: Box<dyn Fn() + Send>,
    closed: bool,
    /// When the last progress went out.
    last_progress: Option<Instant>,
}

impl Outbox {
    fn new(tx: SyncSender<Event>, repaint: Box<dyn Fn() + Send>) -> Self {
        Outbox {
            tx,
            queue: VecDeque::new(),
            repaint,
            closed: false,
            last_progress: None,
        }
    }

    /// Queues an event (a progress replaces a queued one, merging losses) and sends what fits.
    fn push(&mut self, ev: Event) {
        let merge = matches!(
            (&ev, self.queue.back()),
            (Event::Progress(_), Some(Event::Progress(_)))
        );
        if !merge {
            self.queue.push_back(ev);
        } else if let (Event::Progress(mut new), Some(Event::Progress(old))) = (ev, self.queue.back_mut()) {
            let mut losses = std::mem::take(&mut old.losses);
            losses.append(&mut new.losses);
            new.losses = losses;
            *old = new;
        }
        self.flush();
    }

    /// Sends what fits; a queue of progress alone waits until
    /// [`PROGRESS_INTERVAL`] has passed since the last one went out.
    fn flush(&mut self) {
        let only_progress = self.queue.iter().all(|e| matches!(e, Event::Progress(_)));
        let early = self
            .last_progress
            .is_some_and(|t| t.elapsed() < PROGRESS_INTERVAL);
        if only_progress && early {
            return;
        }
        self.send_all();
    }

    fn send_all(&mut self) {
        let mut sent = false;
        while let Some(ev) = self.queue.pop_front() {
            let progress = matches!(ev, Event::Progress(_));
            match self.tx.try_send(ev) {
                Ok(()) => {
                    sent = true;
                    if progress {
                        self.last_progress = Some(Instant::now());
                    }
                }
                Err(TrySendError::Full(ev)) => {
                    self.queue.push_front(ev);
                    break;
                }
                Err(TrySendError::Disconnected(_)) => {
                    self.closed = true;
                    self.queue.clear();
                    break;
                }
            }
        }
        if sent {
            (self.repaint)();
        }
    }

    fn has_pending(&self) -> bool {
        !self.queue.is_empty()
    }

    /// The last events (final state, Stopped) matter: wait a little for room.
    fn flush_before_exit(&mut self) {
        let deadline = Instant::now() + Duration::from_secs(2);
        while self.has_pending() && !self.closed && Instant::now() < deadline {
            self.send_all();
            if self.has_pending() {
                (self.repaint)();
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
}

/// What the loop does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Running,
    Paused,
    Finished,
}

impl Mode {
    fn status(self) -> RunStatus {
        match self {
            Mode::Running => RunStatus::Running,
            Mode::Paused => RunStatus::Paused,
            Mode::Finished => RunStatus::Finished,
        }
    }
}

fn progress(s1: &Stage1, losses: Vec<(usize, Losses)>) -> Event {
    Event::Progress(Box::new(Progress {
        snapshot: s1.snapshot(),
        state: s1.state().clone(),
        losses,
    }))
}

/// Sets the run up, then steps it until stopped or disconnected.
fn run(req: RunRequest, commands: &Receiver<Command>, out: &mut Outbox) {
    out.push(Event::Status(RunStatus::Preparing));
    let (mut s1, mut source) = match prepare(&req) {
        Ok(s) => s,
        Err(e) => {
            out.push(Event::Failed(e));
            return;
        }
    };
    let mut mode = if req.start_paused {
        Mode::Paused
    } else {
        Mode::Running
    };
    if s1.is_done() {
        mode = Mode::Finished;
    }
    out.push(progress(&s1, Vec::new()));
    out.push(Event::Status(mode.status()));
    loop {
        // Commands first: all that arrived, or wait for one while idle.
        let idle = mode != Mode::Running;
        let cmd = if idle {
            if out.has_pending() {
                match commands.recv_timeout(Duration::from_millis(10)) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => {
                        out.flush();
                        continue;
                    }
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            } else {
                match commands.recv() {
                    Ok(c) => Some(c),
                    Err(_) => return,
                }
            }
        } else {
            match commands.try_recv() {
                Ok(c) => Some(c),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => return,
            }
        };
        if let Some(cmd) = cmd {
            if !apply(cmd, &mut s1, &mut source, &mut mode, out) {
                return;
            }
            continue;
        }
        // One iteration.
        if let Err(e) = s1.step() {
            out.push(Event::Error(e.to_string()));
            mode = Mode::Paused;
            out.push(Event::Status(mode.status()));
            continue;
        }
        let snap = s1.snapshot();
        let losses = vec![(snap.iteration, snap.losses)];
        out.push(Event::Progress(Box::new(Progress {
            snapshot: snap,
            state: s1.state().clone(),
            losses,
        })));
        if s1.is_done() {
            mode = Mode::Finished;
            out.push(Event::Status(mode.status()));
        }
    }
}

fn prepare(req: &RunRequest) -> Result<(Stage1, Option<SilhouetteSource>), String> {
    let pipeline = Pipeline::from_run(req.project.run.clone()).map_err(|e| e.to_string())?;
    let mut s1 = pipeline.stage1;
    if let Some(state) = &req.project.state {
        s1.load_state(state.clone()).map_err(|e| e.to_string())?;
        // The saved particle count wins; the rest of the params are the request's.
        let mut p = req.project.run.params.clone();
        p.stage1.particles = s1.params().stage1.particles;
        s1.set_params(p).map_err(|e| e.to_string())?;
        // The document's pins win over the saved state's.
        for (i, pinned) in req.project.run.pins.iter().enumerate() {
            if *pinned && i < s1.letters().len() {
                s1.set_pinned(i, true).map_err(|e| e.to_string())?;
            }
        }
    }
    Ok((s1, pipeline.source))
}

/// New params mid-run; a change of the prior's settings (e.g. a target
/// silhouette switched off) rebuilds the prior first, so a refused one leaves
/// the run as it was.
fn set_params(s1: &mut Stage1, source: &mut Option<SilhouetteSource>, p: Params) -> telligram::Result<()> {
    p.validate()?;
    if telligram::prior_changed(s1.params(), &p) {
        // Another prior model: the prompt's silhouettes are looked up again
        // (the embedded prior needs them, a neural one only measures with them).
        let fresh = if p.prior.model != s1.params().prior.model {
            Some(telligram::silhouette_source(&s1.run().silhouette, &p)?)
        } else {
            None
        };
        let cond = s1.condition().clone();
        let src = fresh.as_ref().map_or(source.as_ref(), Option::as_ref);
        let (prior, _) = telligram::build_prior(src, &cond, &p, s1.state().seed, s1.device())?;
        s1.set_prior(prior)?;
        if let Some(f) = fresh {
            *source = f;
        }
    }
    s1.set_params(p)
}

/// Applies one command; false when the worker should end.
fn apply(
    cmd: Command,
    s1: &mut Stage1,
    source: &mut Option<SilhouetteSource>,
    mode: &mut Mode,
    out: &mut Outbox,
) -> bool {
    let before = *mode;
    match cmd {
        Command::Pause => {
            if *mode == Mode::Running {
                *mode = Mode::Paused;
            }
        }
        Command::Resume => {
            *mode = if s1.is_done() {
                Mode::Finished
            } else {
                Mode::Running
            };
        }
        Command::Stop => {
            out.push(progress(s1, Vec::new()));
            out.push(Event::Status(RunStatus::Stopped));
            return false;
        }
        Command::Reset { seed } => match s1.reset(seed) {
            Ok(()) => {
                if *mode == Mode::Finished {
                    *mode = Mode::Paused;
                }
                out.push(progress(s1, Vec::new()));
            }
            Err(e) => out.push(Event::Error(e.to_string())),
        },
        Command::SetParams(p) => match set_params(s1, source, *p) {
            Ok(()) => {
                if *mode == Mode::Finished && !s1.is_done() {
                    *mode = Mode::Paused;
                }
                out.push(progress(s1, Vec::new()));
            }
            Err(e) => out.push(Event::ParamsRejected {
                error: e.to_string(),
                in_force: Box::new(s1.params().clone()),
            }),
        },
        Command::SetPinned { index, pinned } => match s1.set_pinned(index, pinned) {
            Ok(()) => out.push(progress(s1, Vec::new())),
            Err(e) => out.push(Event::Error(e.to_string())),
        },
        Command::PickParticle(j) => match s1.pick_particle(j) {
            Ok(()) => out.push(progress(s1, Vec::new())),
            Err(e) => out.push(Event::Error(e.to_string())),
        },
    }
    if *mode != before {
        out.push(Event::Status(mode.status()));
    }
    true
}

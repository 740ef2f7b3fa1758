//! The outlines of a live run's letters in an outline font, bent with their
//! skeletons, built off the UI thread.
//!
//! Carrying a font's outline along a skeleton's bones costs a few
//! milliseconds a snapshot for a long word (more while Stage 1 holds both
//! cores), and snapshots arrive about every other frame, so the UI thread
//! would miss its frame budget doing it. A thread of its own builds them
//! instead: the UI sends the newest snapshot when the thread is free (one
//! job in flight, a newer snapshot replacing a waiting one, never a queue),
//! and until its outlines come back the canvas keeps the previous ones,
//! at most one build behind the skeletons. It builds at most every
//! [`MIN_INTERVAL`], so that Stage 1 keeps its cores.

use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::time::{Duration, Instant};

use telligram::{ParticleSnapshot, SkeletonFont, Snapshot};

use crate::scene::Scene;

/// The shortest time from one build's start to the next (10 a second: the
/// bends of a live run move little between them).
pub const MIN_INTERVAL: Duration = Duration::from_millis(100);

/// Per particle, per letter: the bent outline (canvas units), as
/// [`Scene::from_snapshot`] builds it with the run's font.
pub type Outlines = Vec<Vec<Vec<[[f32; 2]; 2]>>>;

struct Job {
    snapshot: Snapshot,
    base_scale: f64,
}

/// The thread and its one job in flight. Dropping it ends the thread after
/// its build in flight (it is not waited for).
pub struct OutlineThread {
    jobs: Sender<Job>,
    done: Receiver<Outlines>,
    busy: bool,
    waiting: Option<Job>,
}

/// Whether a run in `font` draws its letters from outlines (the Hershey
/// font draws strokes, and needs no thread).
pub fn uses_outlines(font: &str) -> bool {
    !telligram::is_hershey(font.trim())
}

impl OutlineThread {
    /// Starts the thread; `repaint` is called after each finished build.
    pub fn spawn(repaint: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (jobs, job_rx) = mpsc::channel::<Job>();
        let (done_tx, done) = mpsc::channel();
        std::thread::Builder::new()
            .name("live-outlines".into())
            .spawn(move || {
                while let Ok(job) = job_rx.recv() {
                    let began = Instant::now();
                    let out = build(&job);
                    if done_tx.send(out).is_err() {
                        break;
                    }
                    repaint();
                    // At most one build per interval: Stage 1 keeps its cores.
                    std::thread::sleep(MIN_INTERVAL.saturating_sub(began.elapsed()));
                }
            })?;
        Ok(OutlineThread {
            jobs,
            done,
            busy: false,
            waiting: None,
        })
    }

    /// Asks for the outlines of `snapshot` (its occupancy is not sent). Never
    /// blocks: with a build in flight the snapshot waits, replacing any
    /// older one waiting.
    pub fn submit(&mut self, snapshot: &Snapshot, base_scale: f64) {
        let particles = snapshot
            .particles
            .iter()
            .map(|p| ParticleSnapshot {
                letters: p.letters.clone(),
                occupancy: Vec::new(),
                x0: None,
            })
            .collect();
        let snapshot = Snapshot {
            params: snapshot.params.clone(),
            edges: snapshot.edges.clone(),
            particles,
            ..*snapshot
        };
        let job = Job { snapshot, base_scale };
        if self.busy {
            self.waiting = Some(job);
        } else {
            self.send(job);
        }
    }

    fn send(&mut self, job: Job) {
        self.busy = self.jobs.send(job).is_ok();
    }

    /// The newest finished outlines, if any arrived; sends the waiting
    /// snapshot on. Never blocks.
    pub fn take(&mut self) -> Option<Outlines> {
        let mut newest = None;
        loop {
            match self.done.try_recv() {
                Ok(d) => {
                    self.busy = false;
                    newest = Some(d);
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    self.busy = false;
                    break;
                }
            }
        }
        if !self.busy {
            if let Some(job) = self.waiting.take() {
                self.send(job);
            }
        }
        newest
    }
}

fn build(job: &Job) -> Outlines {
    let layout = &job.snapshot.params.layout;
    let Ok(font) = SkeletonFont::load(&layout.font, layout.joint_spacing) else {
        return Vec::new();
    };
    (0..job.snapshot.particles.len())
        .map(|j| {
            Scene::from_snapshot(&job.snapshot, j, job.base_scale, Some(&font))
                .letters
                .into_iter()
                .map(|l| l.outline)
                .collect()
        })
        .collect()
}

/// Puts `outlines` on `scenes` when they are of the same particles and
/// letters (else, a new layout, its strokes stay until its own come).
pub fn attach(scenes: &mut [Scene], outlines: &Outlines) {
    let same = scenes.len() == outlines.len()
        && scenes
            .iter()
            .zip(outlines)
            .all(|(s, o)| s.letters.len() == o.len());
    if !same {
        return;
    }
    for (s, o) in scenes.iter_mut().zip(outlines) {
        for (l, outline) in s.letters.iter_mut().zip(o) {
            l.outline.clone_from(outline);
        }
    }
}

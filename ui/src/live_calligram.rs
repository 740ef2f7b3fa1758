//! The final calligram, live: while Stage 1 runs, Stage 2 re-realises its
//! newest state at preview resolution on one persistent named thread
//! (`stage2-preview`), and the canvas can draw the result (the "Live
//! calligram" view) where the occupancy lies.
//!
//! Stage 2 runs exactly as the app's Realize does ([`Arrangement::from_run`],
//! then [`telligram::realize`] with the font's scorer, `Scorer::for_font`), on a clone
//! of the params whose `stage2.output_size` is [`PREVIEW_SIZE`]; the thread
//! also renders the glyphs into an image, so the UI only uploads a texture
//! when a new result arrives. With several particles (the variants grid) a
//! job realises each of them, the others at [`VARIANT_SIZE`], and the
//! cool-down below grows with the job. UI → thread: jobs over a channel (the thread
//! realises only the newest one pending); thread → UI: results over another,
//! taken with `try_recv` each frame. The UI never waits for the thread.
//!
//! Throttle: a new preview starts only when the previous one has come back,
//! the Stage 1 state has changed since the last one, and a cool-down has
//! passed: at least [`MIN_INTERVAL`] and [`IDLE_FACTOR`] times the last
//! realisation's time, so preview work is under a tenth of the wall time
//! and Stage 1 (which uses both cores of a small machine) keeps ≥ 90 % of its
//! iterations. Dropping the sender ends the thread.

use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use egui::{ColorImage, TextureHandle, TextureId, TextureOptions};
use telligram::{Arrangement, Calligram, ExportParams, Run, Scorer, State};

/// The thread's name.
pub const THREAD_NAME: &str = "stage2-preview";
/// Stage 2's output size for the preview, pixels (the params' own size when
/// smaller). Measured for a 10-letter word on one core of the 2-core dev
/// machine: 256 px ≈ 72 ms, 320 px ≈ 90 ms, 384 px ≈ 116 ms, 1024 px ≈ 630 ms
/// (about 50 ms of it does not shrink with the size: the scorer's calls).
pub const PREVIEW_SIZE: usize = 320;
/// Side of the preview image drawn on the canvas, pixels (the glyph polygons
/// rendered larger than Stage 2 ran, so edges stay smooth on screen).
const IMAGE_SIZE: usize = 512;
/// Stage 2's output size for the other variants' previews (the grid's
/// thumbnails), pixels: about 50 ms each, most of it the scorer's calls.
pub const VARIANT_SIZE: usize = 192;
/// Side of a variant's thumbnail image, pixels.
const VARIANT_IMAGE_SIZE: usize = 256;
/// The shortest time between the end of one preview and the start of the next.
pub const MIN_INTERVAL: Duration = Duration::from_millis(300);
/// After a realisation of `t`, the thread idles for at least `IDLE_FACTOR · t`
/// (preview work ≤ 1 / (1 + IDLE_FACTOR) ≈ 7.7 % of the wall time). With 9
/// (10 %) the frame bench measured Stage 1 losing 10.2 % of its iterations
/// per second on the 2-core dev machine (its two threads wait for each other,
/// so a core taken costs about its share): 12 leaves a margin.
pub const IDLE_FACTOR: u32 = 12;
/// How long dropping waits for a realisation in progress (it is inside libtorch).
const JOIN_TIMEOUT: Duration = Duration::from_secs(3);

/// UI → thread: one preview to make.
struct Job {
    run: Run,
    state: State,
    export: ExportParams,
    generation: u64,
    /// How many particles to realise (1: particle 0 only).
    variants: usize,
}

/// Thread → UI: a preview (or why there is none).
struct Reply {
    generation: u64,
    iteration: usize,
    /// The text it was made for.
    text: String,
    /// The thread's time on the job (Stage 2 and the rendering).
    busy: Duration,
    /// Particle 0's calligram and image, then the other variants' images.
    result: Result<(Calligram, ColorImage, Vec<ColorImage>), String>,
}

/// The preview thread: one per app, started on the first request.
struct PreviewThread {
    jobs: Option<Sender<Job>>,
    replies: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
}

impl PreviewThread {
    fn spawn(repaint: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (job_tx, job_rx) = mpsc::channel::<Job>();
        let (reply_tx, reply_rx) = mpsc::channel();
        let handle = std::thread::Builder::new()
            .name(THREAD_NAME.into())
            .spawn(move || serve(&job_rx, &reply_tx, &repaint))?;
        Ok(PreviewThread {
            jobs: Some(job_tx),
            replies: reply_rx,
            handle: Some(handle),
        })
    }

    fn thread_name(&self) -> Option<&str> {
        self.handle.as_ref().and_then(|t| t.thread().name())
    }
}

impl Drop for PreviewThread {
    /// Disconnects the jobs channel (the thread ends after the job in
    /// progress) and waits a little for it, so it is not inside libtorch when
    /// the process exits.
    fn drop(&mut self) {
        self.jobs = None;
        let Some(h) = self.handle.take() else { return };
        let deadline = Instant::now() + JOIN_TIMEOUT;
        while !h.is_finished() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(2));
        }
        if h.is_finished() {
            let _ = h.join();
        }
    }
}

/// The thread's loop: wait for a job, take the newest one pending, realise it.
fn serve(jobs: &Receiver<Job>, replies: &Sender<Reply>, repaint: &dyn Fn()) {
    let mut scorer: Option<(bool, Scorer)> = None;
    while let Ok(mut job) = jobs.recv() {
        // Coalesce: only the newest request pending is realised.
        loop {
            match jobs.try_recv() {
                Ok(newer) => job = newer,
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return,
            }
        }
        let start = Instant::now();
        let result = preview(&job, &mut scorer);
        let reply = Reply {
            generation: job.generation,
            iteration: job.state.iteration,
            text: job.run.text.clone(),
            busy: start.elapsed(),
            result,
        };
        if replies.send(reply).is_err() {
            return;
        }
        repaint();
    }
}

type Previews = (Calligram, ColorImage, Vec<ColorImage>);

/// Stage 2 at preview size, as the app's Realize runs it, and its image; then
/// the other variants' at [`VARIANT_SIZE`].
fn preview(job: &Job, scorer: &mut Option<(bool, Scorer)>) -> Result<Previews, String> {
    // The scorer of the job's font, loaded again when the font changes kind.
    let hershey = telligram::is_hershey(&job.run.params.layout.font);
    if scorer.as_ref().is_some_and(|(h, _)| *h != hershey) {
        *scorer = None;
    }
    let scorer = match scorer {
        Some((_, s)) => s,
        None => {
            let s = Scorer::for_font(&job.run.params.layout.font).map_err(|e| e.to_string())?;
            &mut scorer.insert((hershey, s)).1
        }
    };
    let (c, img) = realize_one(job, &job.state, PREVIEW_SIZE, IMAGE_SIZE, scorer)?;
    let n = job.variants.min(job.state.particles.len());
    let mut others = Vec::with_capacity(n.saturating_sub(1));
    for j in 1..n {
        let Some(alone) = job.state.particle_alone(j) else {
            break;
        };
        others.push(realize_one(job, &alone, VARIANT_SIZE, VARIANT_IMAGE_SIZE, scorer)?.1);
    }
    Ok((c, img, others))
}

/// Particle 0 of `state` realised at `size` (at most the params' own) and
/// drawn into an image of `image` pixels.
fn realize_one(
    job: &Job,
    state: &State,
    size: usize,
    image: usize,
    scorer: &Scorer,
) -> Result<(Calligram, ColorImage), String> {
    let mut run = job.run.clone();
    let out = &mut run.params.stage2.output_size;
    *out = (*out).min(size);
    let a = Arrangement::from_run(&run, state.clone()).map_err(|e| telligram::one_line(&e))?;
    let c = telligram::realize(&a, scorer).map_err(|e| telligram::one_line(&e))?;
    // Glyphs only, on a transparent ground: the canvas's paper shows through.
    let export = ExportParams {
        transparent: true,
        ..job.export.clone()
    };
    let pm = telligram::render_png(&c, &export, image).map_err(|e| telligram::one_line(&e))?;
    Ok((c, ColorImage::from_rgba_premultiplied([image, image], pm.data())))
}

/// How long to wait after a preview that kept the thread busy for `busy`.
fn cool_down(busy: Duration) -> Duration {
    busy.saturating_mul(IDLE_FACTOR).max(MIN_INTERVAL)
}

/// The preview the canvas shows.
struct Shown {
    calligram: Calligram,
    texture: TextureHandle,
    iteration: usize,
    text: String,
    /// The other variants' previews: particle `j` at `j − 1`.
    variants: Vec<TextureHandle>,
}

/// The UI's side of the live calligram: what to ask for and when, and the
/// newest preview as a texture. Nothing here is saved.
#[derive(Default)]
pub struct LiveCalligram {
    thread: Option<PreviewThread>,
    /// Bumped by [`LiveCalligram::clear`]: results of older requests are dropped.
    generation: u64,
    /// A job is with the thread (of any generation).
    busy: bool,
    /// The state of the last request: a preview is made only when it changes.
    sent: Option<State>,
    /// No request before this (the cool-down after the last one).
    next_at: Option<Instant>,
    shown: Option<Shown>,
    /// The last realisation's time on the thread, ms.
    last_ms: Option<f64>,
    /// Why the newest preview failed (the last good one stays shown).
    error: Option<String>,
    /// Previews received (for tests and the bench).
    pub received: usize,
}

impl LiveCalligram {
    /// Once per frame: takes what the thread sent (never blocks), and asks
    /// for a preview of `want` — the document's run and the newest Stage 1
    /// state, `None` when no preview should be made now — when the throttle
    /// allows; `variants`: how many of its particles to realise. `ctx` is
    /// woken when a result arrives or the cool-down ends.
    pub fn update(&mut self, ctx: &egui::Context, want: Option<(&Run, &State)>, variants: usize) {
        self.poll(ctx);
        let Some((run, state)) = want else { return };
        if self.busy || self.sent.as_ref() == Some(state) {
            return;
        }
        let now = Instant::now();
        if let Some(at) = self.next_at.filter(|at| *at > now) {
            ctx.request_repaint_after(at - now);
            return;
        }
        if self.thread.is_none() {
            let c = ctx.clone();
            match PreviewThread::spawn(move || c.request_repaint()) {
                Ok(t) => self.thread = Some(t),
                Err(e) => {
                    self.error = Some(format!("cannot start the preview thread: {e}"));
                    return;
                }
            }
        }
        let job = Job {
            run: run.clone(),
            state: state.clone(),
            export: run.params.export.clone(),
            generation: self.generation,
            variants: variants.max(1),
        };
        let sent = self
            .thread
            .as_ref()
            .and_then(|t| t.jobs.as_ref())
            .is_some_and(|tx| tx.send(job).is_ok());
        if sent {
            self.busy = true;
            self.sent = Some(state.clone());
        } else {
            self.thread = None;
            self.error = Some("the preview thread has ended".into());
        }
    }

    fn poll(&mut self, ctx: &egui::Context) {
        let Some(t) = &self.thread else { return };
        let mut newest = None;
        let mut ended = false;
        loop {
            match t.replies.try_recv() {
                Ok(r) => newest = Some(r),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    ended = true;
                    break;
                }
            }
        }
        if let Some(r) = newest {
            self.busy = false;
            self.next_at = Some(Instant::now() + cool_down(r.busy));
            self.last_ms = Some(r.busy.as_secs_f64() * 1e3);
            if r.generation == self.generation {
                self.accept(ctx, r);
            }
        }
        if ended {
            // It panicked: a fresh thread is tried after a longer pause.
            self.thread = None;
            self.busy = false;
            self.next_at = Some(Instant::now() + 10 * MIN_INTERVAL);
            self.error = Some("the preview thread has ended".into());
        }
    }

    fn accept(&mut self, ctx: &egui::Context, r: Reply) {
        match r.result {
            Ok((calligram, img, others)) => {
                match &mut self.shown {
                    Some(s) => {
                        s.texture.set(img, TextureOptions::LINEAR);
                        s.calligram = calligram;
                        s.iteration = r.iteration;
                        s.text = r.text;
                    }
                    None => {
                        let texture = ctx.load_texture("live-calligram", img, TextureOptions::LINEAR);
                        self.shown = Some(Shown {
                            calligram,
                            texture,
                            iteration: r.iteration,
                            text: r.text,
                            variants: Vec::new(),
                        });
                    }
                }
                if let Some(s) = &mut self.shown {
                    s.variants.truncate(others.len());
                    for (i, img) in others.into_iter().enumerate() {
                        match s.variants.get_mut(i) {
                            Some(t) => t.set(img, TextureOptions::LINEAR),
                            None => s.variants.push(ctx.load_texture(
                                format!("live-calligram-{}", i + 1),
                                img,
                                TextureOptions::LINEAR,
                            )),
                        }
                    }
                }
                self.error = None;
                self.received += 1;
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Forgets the preview (a reset, another document, a cleared run): a
    /// result still on its way is dropped. The thread stays.
    pub fn clear(&mut self) {
        self.generation += 1;
        self.sent = None;
        self.next_at = None;
        self.shown = None;
        self.error = None;
    }

    /// Whether a preview (or an error) is held that was made for another text.
    pub fn is_stale(&self, text: &str) -> bool {
        self.shown.as_ref().is_some_and(|s| s.text != text)
    }

    /// Whether there is anything to forget.
    pub fn is_empty(&self) -> bool {
        self.shown.is_none() && self.sent.is_none() && self.error.is_none()
    }

    /// The preview's texture, once one has arrived.
    pub fn texture_id(&self) -> Option<TextureId> {
        self.shown.as_ref().map(|s| s.texture.id())
    }

    /// The preview of variant (particle) `j`, once one has arrived: particle
    /// 0's is [`texture_id`](Self::texture_id).
    pub fn variant_texture_id(&self, j: usize) -> Option<TextureId> {
        let s = self.shown.as_ref()?;
        match j {
            0 => Some(s.texture.id()),
            _ => s.variants.get(j - 1).map(TextureHandle::id),
        }
    }

    /// How many variants the newest preview shows (0 before the first).
    pub fn variants_shown(&self) -> usize {
        self.shown.as_ref().map_or(0, |s| 1 + s.variants.len())
    }

    /// The newest preview's calligram (at preview size).
    pub fn calligram(&self) -> Option<&Calligram> {
        self.shown.as_ref().map(|s| &s.calligram)
    }

    /// Whether a preview is being made now.
    pub fn is_busy(&self) -> bool {
        self.busy
    }

    /// The preview thread's name, once it has started.
    pub fn thread_name(&self) -> Option<&str> {
        self.thread.as_ref().and_then(PreviewThread::thread_name)
    }

    /// What the status bar says about the preview: the iteration it shows,
    /// its time when `timings`, and whether the newest one failed (previews
    /// never raise banners; [`LiveCalligram::error`] says why).
    pub fn status_line(&self, timings: bool) -> String {
        let mut s = match &self.shown {
            Some(p) => format!("Calligram preview: iteration {}", p.iteration),
            None if self.error.is_some() => "Calligram preview".to_owned(),
            None if self.busy => "Calligram preview: realising…".to_owned(),
            None => "Calligram preview: starts with the run".to_owned(),
        };
        if let (true, Some(ms)) = (timings, self.last_ms) {
            s.push_str(&format!(" ({ms:.0} ms)"));
        }
        if self.error.is_some() {
            s.push_str("; the newest failed");
        }
        s
    }

    /// Why the newest preview failed (the status line's hover text).
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preview_work_stays_under_a_tenth_of_the_wall_time() {
        assert_eq!(cool_down(Duration::from_millis(10)), MIN_INTERVAL);
        for ms in [40u64, 90, 250, 1000] {
            let busy = Duration::from_millis(ms);
            let share = busy.as_secs_f64() / (busy + cool_down(busy)).as_secs_f64();
            assert!(share <= 1.0 / 13.0 + 1e-9, "{ms} ms: {share}");
        }
    }
}

//! *Export all* off the UI thread: a short-lived thread named
//! `stage2-export-all` runs the engine's [`telligram::export_variants`] (each
//! variant realised at the params' output size and written as a job folder,
//! then the contact sheet) and reports each variant as it starts. The Stage 1
//! worker and the UI keep running meanwhile.

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, TryRecvError};

use telligram::{Run, Scorer, State};

/// The thread's name.
pub const THREAD_NAME: &str = "stage2-export-all";

/// Thread → UI.
enum Message {
    /// Variant `done` of `total` is being written.
    Progress(usize, usize),
    /// The folders written, or why not.
    Done(Result<Vec<PathBuf>, String>),
}

/// A running Export all.
pub struct ExportAllJob {
    rx: Receiver<Message>,
    /// Where it writes.
    pub dir: PathBuf,
    /// `(done, total)`, as last reported.
    pub progress: (usize, usize),
}

impl ExportAllJob {
    /// Starts writing every particle of `state` into `dir`; `repaint` wakes
    /// the UI on each message.
    pub fn spawn(
        run: Run,
        state: State,
        dir: PathBuf,
        repaint: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel();
        let total = state.particles.len();
        let to = dir.clone();
        std::thread::Builder::new()
            .name(THREAD_NAME.into())
            .spawn(move || {
                let result = Scorer::for_font(&run.params.layout.font)
                    .map_err(|e| e.to_string())
                    .and_then(|scorer| {
                        telligram::export_variants(&run, &state, &to, &scorer, &mut |done, n| {
                            let _ = tx.send(Message::Progress(done, n));
                            repaint();
                        })
                        .map_err(|e| telligram::one_line(&e))
                    });
                let _ = tx.send(Message::Done(result));
                repaint();
            })?;
        Ok(ExportAllJob {
            rx,
            dir,
            progress: (0, total),
        })
    }

    /// The folders once it is done. Never blocks.
    pub fn poll(&mut self) -> Option<Result<Vec<PathBuf>, String>> {
        loop {
            match self.rx.try_recv() {
                Ok(Message::Progress(done, n)) => self.progress = (done, n),
                Ok(Message::Done(r)) => return Some(r),
                Err(TryRecvError::Empty) => return None,
                Err(TryRecvError::Disconnected) => {
                    return Some(Err("Export all ended without a result".into()))
                }
            }
        }
    }
}

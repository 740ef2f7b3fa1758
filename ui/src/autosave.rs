//! Autosave and recovery. While anything changed, the project is written to
//! `<data dir>/autosave.json` every few seconds (the ordinary project format,
//! so it also opens with Open…); on the next start, an autosave newer than the
//! last explicit save is offered back.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context as _;
use telligram::Project;

use crate::state::unix_ms;

/// The environment variable that overrides the data directory.
pub const DATA_DIR_ENV: &str = "TELLIGRAM_DATA_DIR";

/// `$TELLIGRAM_DATA_DIR`, else `$XDG_DATA_HOME/telligram`, else
/// `~/.local/share/telligram`, else a folder in the temp dir.
pub fn default_data_dir() -> PathBuf {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(d) = env(DATA_DIR_ENV) {
        return d;
    }
    if let Some(d) = env("XDG_DATA_HOME") {
        return d.join("telligram");
    }
    if let Some(h) = env("HOME") {
        return h.join(".local/share/telligram");
    }
    std::env::temp_dir().join("telligram")
}

/// Writes the autosave when the document changed and the interval has passed.
#[derive(Debug)]
pub struct Autosave {
    path: PathBuf,
    interval: Duration,
    last_write: Option<Instant>,
    dirty: bool,
    /// When the autosave was last written, for the status bar.
    pub written_at: Option<SystemTime>,
}

impl Autosave {
    pub fn new(dir: &Path, interval: Duration) -> Self {
        Autosave {
            path: autosave_path(dir),
            interval,
            last_write: None,
            dirty: false,
            written_at: None,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Something the autosave should hold has changed.
    pub fn mark_dirty(&mut self) {
        self.dirty = true;
    }

    /// The document was saved explicitly (or freshly opened): nothing pending.
    pub fn mark_clean(&mut self) {
        self.dirty = false;
    }

    pub fn is_dirty(&self) -> bool {
        self.dirty
    }

    /// Whether a write is due now.
    pub fn due(&self, now: Instant) -> bool {
        self.dirty
            && self
                .last_write
                .is_none_or(|t| now.duration_since(t) >= self.interval)
    }

    /// How long until a pending write falls due (`None`: nothing pending).
    pub fn wait(&self, now: Instant) -> Option<Duration> {
        if !self.dirty {
            return None;
        }
        Some(self.last_write.map_or(Duration::ZERO, |t| {
            self.interval.saturating_sub(now.duration_since(t))
        }))
    }

    /// Writes `project` (atomically) and clears the dirty flag.
    pub fn write(&mut self, project: &Project, now: Instant) -> anyhow::Result<()> {
        self.last_write = Some(now);
        self.dirty = false;
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        project
            .save(&self.path)
            .with_context(|| format!("autosave to {} failed", self.path.display()))?;
        self.written_at = Some(SystemTime::now());
        Ok(())
    }

    /// Removes the autosave (the user declined to restore it).
    pub fn discard(&mut self) -> anyhow::Result<()> {
        match std::fs::remove_file(&self.path) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(e).with_context(|| format!("cannot remove {}", self.path.display())),
        }
    }
}

pub fn autosave_path(dir: &Path) -> PathBuf {
    dir.join("autosave.json")
}

/// An autosave that can be restored.
#[derive(Clone, Debug)]
pub struct Recovery {
    pub project: Project,
    pub saved_at: SystemTime,
}

/// The autosave in `dir`, if it is newer than the last explicit save.
/// An unreadable autosave is reported as an error (and left in place).
pub fn find_recovery(dir: &Path, last_explicit_save_ms: Option<u64>) -> anyhow::Result<Option<Recovery>> {
    let path = autosave_path(dir);
    let meta = match std::fs::metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let saved_at = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
    if last_explicit_save_ms.is_some_and(|last| unix_ms(saved_at) <= last) {
        return Ok(None);
    }
    let project = Project::load(&path).context("the autosave cannot be restored")?;
    Ok(Some(Recovery { project, saved_at }))
}

/// "12:34:56" (UTC) for the status bar; no date or time zone crate needed.
pub fn clock(t: SystemTime) -> String {
    let s = unix_ms(t) / 1000;
    format!("{:02}:{:02}:{:02} UTC", (s / 3600) % 24, (s / 60) % 60, s % 60)
}

#[cfg(test)]
mod tests {
    use super::*;
    use telligram::Params;

    #[test]
    fn recovery_only_when_newer_than_explicit_save() {
        let dir = tempfile::tempdir().unwrap();
        let mut a = Autosave::new(dir.path(), Duration::ZERO);
        assert!(!a.due(Instant::now()));
        a.mark_dirty();
        assert!(a.due(Instant::now()));
        let p = Project::new(telligram::Run::new("CAMEL", "camel", 1, Params::default()));
        a.write(&p, Instant::now()).unwrap();
        assert!(!a.is_dirty());
        let r = find_recovery(dir.path(), None).unwrap().unwrap();
        assert_eq!(r.project, p);
        let later = unix_ms(SystemTime::now()) + 1000;
        assert!(find_recovery(dir.path(), Some(later)).unwrap().is_none());
        a.discard().unwrap();
        assert!(find_recovery(dir.path(), None).unwrap().is_none());
    }
}

//! A job's output folder, made complete in one short step: every file is
//! written into a staging folder inside it (`.telligram-partial-…`), and only
//! when all of them are there does [`Staging::commit`] take the previous
//! run's outputs away (its `report.json` first), move the new files in and
//! move `report.json` in last. So a folder holds one run's files, and a
//! `report.json` means they are all there: a job killed before the commit
//! leaves the previous run whole, one killed during it (milliseconds) leaves
//! no `report.json`, and the next run into the folder removes both the
//! leftover staging folder and whatever the previous run left.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The job's marker file, moved in last.
pub(crate) const REPORT: &str = "report.json";
/// The project a job writes (`realize` never writes one).
pub(crate) const PROJECT: &str = "project.json";
/// The letter crops' folder.
pub(crate) const LETTERS: &str = "letters";
/// The other files a job may write.
const FILES: [&str; 3] = ["calligram.svg", "calligram.png", "occupancy.png"];
/// Staging folders start with this.
const STAGING: &str = ".telligram-partial-";

/// Whether `name` is a letter crop's file name (`NNN_C.png`, see
/// [`crate::export::letter_crops`]).
fn is_crop(name: &str) -> bool {
    let Some((index, rest)) = name.split_once('_') else {
        return false;
    };
    !index.is_empty() && index.bytes().all(|b| b.is_ascii_digit()) && rest.ends_with(".png")
}

fn folder_error(what: &'static str, path: &Path, source: std::io::Error) -> Error {
    Error::OutputFolder {
        what,
        path: path.to_owned(),
        source,
    }
}

/// Removes a file; a file that is not there is fine.
fn remove_file(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(path, e)),
        _ => Ok(()),
    }
}

/// The files of a job being written, before they replace the folder's.
pub(crate) struct Staging {
    dir: PathBuf,
    tmp: PathBuf,
    committed: bool,
}

impl Staging {
    /// Makes `dir` (if need be) and an empty staging folder inside it, after
    /// removing the staging folders killed jobs left there. Fails early, before
    /// minutes of work, when `dir` cannot be written.
    pub(crate) fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| folder_error("create", dir, e))?;
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(STAGING) {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let tmp = dir.join(format!("{STAGING}{}-{nanos}", std::process::id()));
        std::fs::create_dir(&tmp).map_err(|e| folder_error("write to", dir, e))?;
        Ok(Staging {
            dir: dir.to_owned(),
            tmp,
            committed: false,
        })
    }

    /// Where the job writes its files.
    pub(crate) fn path(&self) -> &Path {
        &self.tmp
    }

    /// Replaces the previous run's outputs in the folder with the staged ones,
    /// `report.json` last. `keep_project`: the folder's `project.json` is not
    /// a previous output but the job's input (`realize`), left as it is.
    pub(crate) fn commit(mut self, keep_project: bool) -> Result<()> {
        let dir = self.dir.clone();
        // Without its report the folder reads as unfinished from here on.
        remove_file(&dir.join(REPORT))?;
        for f in FILES {
            remove_file(&dir.join(f))?;
        }
        if !keep_project {
            remove_file(&dir.join(PROJECT))?;
        }
        let letters = dir.join(LETTERS);
        if let Ok(entries) = std::fs::read_dir(&letters) {
            for e in entries.flatten() {
                if is_crop(&e.file_name().to_string_lossy()) {
                    remove_file(&e.path())?;
                }
            }
            // Only empty: files someone else put there stay.
            let _ = std::fs::remove_dir(&letters);
        }
        let entries = std::fs::read_dir(&self.tmp).map_err(|e| Error::io(&self.tmp, e))?;
        for e in entries {
            let e = e.map_err(|e| Error::io(&self.tmp, e))?;
            let name = e.file_name();
            if name == REPORT {
                continue;
            }
            let to = dir.join(&name);
            if name == LETTERS && to.is_dir() {
                for crop in std::fs::read_dir(e.path()).map_err(|err| Error::io(e.path(), err))? {
                    let crop = crop.map_err(|err| Error::io(e.path(), err))?;
                    let target = to.join(crop.file_name());
                    std::fs::rename(crop.path(), &target).map_err(|err| Error::io(target, err))?;
                }
            } else {
                std::fs::rename(e.path(), &to).map_err(|err| Error::io(&to, err))?;
            }
        }
        let report = dir.join(REPORT);
        std::fs::rename(self.tmp.join(REPORT), &report).map_err(|e| Error::io(&report, e))?;
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.tmp);
        Ok(())
    }
}

impl Drop for Staging {
    /// A job that failed leaves the folder as it was.
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Whether `dir` holds a finished job's files (its `report.json`, moved in last).
pub fn is_finished(dir: &Path) -> bool {
    dir.join(REPORT).is_file()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_names_are_recognised() {
        assert!(is_crop("000_c.png") && is_crop("012_U0021.png"));
        assert!(!is_crop("notes.txt") && !is_crop("_c.png") && !is_crop("a1_c.png") && !is_crop("000_c.jpg"));
    }

    #[test]
    fn a_commit_leaves_only_the_new_run() {
        let dir = std::env::temp_dir().join(format!("telligram-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join(LETTERS)).unwrap();
        for f in [
            "calligram.svg",
            "calligram.png",
            REPORT,
            PROJECT,
            "letters/000_c.png",
            "letters/005_s.png",
        ] {
            std::fs::write(dir.join(f), "old").unwrap();
        }
        std::fs::write(dir.join("mine.txt"), "user").unwrap();
        std::fs::create_dir_all(dir.join(".telligram-partial-1-2")).unwrap();
        let s = Staging::new(&dir).unwrap();
        assert!(
            !dir.join(".telligram-partial-1-2").exists(),
            "a killed job's staging is removed"
        );
        std::fs::create_dir(s.path().join(LETTERS)).unwrap();
        for f in ["occupancy.png", REPORT, PROJECT, "letters/000_o.png"] {
            std::fs::write(s.path().join(f), "new").unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(dir.join(REPORT)).unwrap(),
            "old",
            "untouched before the commit"
        );
        s.commit(false).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, [LETTERS, "mine.txt", "occupancy.png", PROJECT, REPORT]);
        let crops: Vec<_> = std::fs::read_dir(dir.join(LETTERS)).unwrap().collect();
        assert_eq!(crops.len(), 1);
        for f in ["occupancy.png", REPORT, PROJECT, "letters/000_o.png"] {
            assert_eq!(std::fs::read_to_string(dir.join(f)).unwrap(), "new", "{f}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

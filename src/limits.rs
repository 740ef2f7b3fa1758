//! Bounds on what a user's files may ask for: every file the engine reads
//! from a path is read with a size cap ([`read_capped`], so an endless file
//! such as `/dev/zero` is an error, not a read until memory runs out), and a
//! path a file names relative to its folder stays in it ([`confined`]).

use std::io::Read;
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// A params file (TOML or JSON).
pub(crate) const MAX_PARAMS_BYTES: u64 = 1 << 20;
/// A project file (the run and its Stage 1 state; 40 letters and 8
/// particles are well under 1 MB).
pub(crate) const MAX_PROJECT_BYTES: u64 = 64 << 20;
/// A batch's jobs file.
pub const MAX_BATCH_BYTES: u64 = 64 << 20;
/// A silhouette file (SVG or PNG).
pub(crate) const MAX_SILHOUETTE_BYTES: u64 = 16 << 20;
/// A prior's `manifest.json`.
pub(crate) const MAX_MANIFEST_BYTES: u64 = 16 << 20;
/// A silhouette library file as stored (gzip) and once decompressed (the
/// built-in one is 4.2 MB and 27 MB).
pub(crate) const MAX_LIBRARY_BYTES: u64 = 64 << 20;
pub(crate) const MAX_LIBRARY_TEXT_BYTES: u64 = 1 << 30;

fn mib(bytes: u64) -> String {
    format!("{} MiB", bytes >> 20)
}

/// Reads at most `max` bytes of `reader`; more is an error naming `what`.
pub(crate) fn read_capped_from(reader: impl Read, max: u64, what: &str, path: &Path) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    reader
        .take(max + 1)
        .read_to_end(&mut out)
        .map_err(|e| Error::io(path, e))?;
    if out.len() as u64 > max {
        return Err(Error::io(
            path,
            std::io::Error::other(format!("{what} is larger than {}, the limit", mib(max))),
        ));
    }
    Ok(out)
}

/// Reads the file at `path`, at most `max` bytes (`what` names it in the error).
pub(crate) fn read_capped(path: &Path, max: u64, what: &str) -> Result<Vec<u8>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_capped_from(f, max, what, path)
}

/// `read_capped` as UTF-8 text.
pub fn read_text_capped(path: &Path, max: u64, what: &str) -> Result<String> {
    let bytes = read_capped(path, max, what)?;
    String::from_utf8(bytes)
        .map_err(|_| Error::io(path, std::io::Error::other(format!("{what} is not UTF-8 text"))))
}

/// `dir/rel` for a path a file in `dir` names, refused (with the reason)
/// unless it stays inside `dir`: not absolute, no `..`, and — once symbolic
/// links are resolved — still under `dir`. The file must exist.
pub(crate) fn confined(dir: &Path, rel: &str) -> std::result::Result<PathBuf, String> {
    let p = Path::new(rel);
    if rel.is_empty() {
        return Err("the path is empty".into());
    }
    if let Some(c) = p
        .components()
        .find(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        let why = match c {
            Component::ParentDir => "it climbs out with \"..\"",
            _ => "it is absolute",
        };
        return Err(format!("{rel:?} must name a file inside the folder, but {why}"));
    }
    let joined = dir.join(p);
    let real = joined
        .canonicalize()
        .map_err(|e| format!("{} does not exist ({e})", joined.display()))?;
    let root = dir
        .canonicalize()
        .map_err(|e| format!("{} cannot be read ({e})", dir.display()))?;
    if !real.starts_with(&root) {
        return Err(format!(
            "{rel:?} leads outside the folder, to {} (a symbolic link)",
            real.display()
        ));
    }
    Ok(real)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_files_are_cut_at_the_cap() {
        let e = read_capped(Path::new("/dev/zero"), 1 << 16, "the params file").unwrap_err();
        assert!(e.to_string().contains("larger than"), "{e}");
        let ok = read_capped_from(&b"abc"[..], 3, "x", Path::new("x")).unwrap();
        assert_eq!(ok, b"abc");
    }

    #[test]
    fn paths_stay_in_their_folder() {
        let dir = std::env::temp_dir().join(format!("telligram-confined-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("in/sub")).unwrap();
        std::fs::write(dir.join("in/sub/a.pt"), "").unwrap();
        std::fs::write(dir.join("out.pt"), "").unwrap();
        let inside = dir.join("in");
        assert!(confined(&inside, "sub/a.pt").is_ok());
        assert!(confined(&inside, "./sub/a.pt").is_ok());
        for bad in ["../out.pt", "sub/../../out.pt", "/etc/passwd", "", "missing.pt"] {
            assert!(confined(&inside, bad).is_err(), "{bad:?} accepted");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(dir.join("out.pt"), inside.join("link.pt")).unwrap();
            let e = confined(&inside, "link.pt").unwrap_err();
            assert!(e.contains("outside the folder"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The silhouette library behind the embedded closed-form prior.
//!
//! `assets/silhouettes.json.gz` holds the SVG bodies of two open icon sets
//! (game-icons, CC BY 3.0; Fluent Emoji High Contrast, MIT) and the traced
//! alpha silhouettes of three colour emoji sets (Twemoji, CC BY 4.0; Noto
//! Emoji, Apache 2.0; Fluent Emoji Flat, MIT), with keywords from emojilib
//! (MIT); `scripts/assets/build_silhouettes.mjs` builds it. Prompts resolve by
//! name and keyword, and through WordNet's nouns when the library does not
//! name them ([`lookup`], [`wordnet`]); silhouettes rasterise with resvg,
//! holes filled, fitted to the canvas with a margin ([`raster`]).
//!
//! ```
//! let lib = telligram::Library::embedded().unwrap();
//! let m = lib.resolve("Camels").unwrap();
//! assert!(m.entries.iter().any(|&i| lib.records()[i].name == "camel"));
//! ```

pub(crate) mod lookup;
pub(crate) mod raster;
pub(crate) mod wordnet;

use std::io::Read;
use std::sync::OnceLock;

use serde::Deserialize;

use crate::error::{Error, Result};
pub(crate) use lookup::PromptMatch;
pub(crate) use raster::{Mask, SilhouetteSource};

static EMBEDDED: &[u8] = include_bytes!("../../assets/silhouettes.json.gz");

/// One icon of the library.
#[derive(Clone, Debug, Deserialize)]
pub struct Record {
    /// The icon's name (prompts are matched against it).
    pub name: String,
    /// `game-icons`, `fluent-emoji-high-contrast`, `twemoji`, `noto` or `fluent-emoji-flat`.
    pub set: String,
    /// Other words for it, also matched against prompts.
    pub keywords: Vec<String>,
    /// Width of the SVG's view box.
    pub width: f64,
    /// Height of the SVG's view box.
    pub height: f64,
    /// SVG inner markup.
    pub body: String,
}

impl Record {
    /// The id that names this icon in `prior.exclude`: `set:name`.
    pub fn id(&self) -> String {
        format!("{}:{}", self.set, self.name)
    }
}

#[derive(Deserialize)]
struct LibraryFile {
    records: Vec<Record>,
}

/// The silhouette library.
#[derive(Debug)]
pub struct Library {
    records: Vec<Record>,
    index: OnceLock<lookup::NameIndex>,
}

/// Names a gzipped library file to use instead of the one built into the
/// binary (a library built by `scripts/assets/build_silhouettes.mjs`; tests
/// point it at a missing file to prove a command never reads the library).
pub const LIBRARY_ENV: &str = "TELLIGRAM_LIBRARY";

impl Library {
    /// The library built into the binary from `assets/` (or the file
    /// [`LIBRARY_ENV`] names), parsed once per process, on first use.
    pub fn embedded() -> Result<&'static Library> {
        static LIB: OnceLock<std::result::Result<Library, String>> = OnceLock::new();
        LIB.get_or_init(|| load().map_err(|e| e.to_string()))
            .as_ref()
            .map_err(|e| Error::Other(e.clone()))
    }

    /// Parses a gzipped library file.
    pub fn from_gzip_json(bytes: &[u8]) -> Result<Library> {
        let json = gunzip(bytes, "silhouette library")?;
        let file: LibraryFile =
            serde_json::from_str(&json).map_err(|e| Error::Other(format!("silhouette library: {e}")))?;
        Ok(Library {
            records: file.records,
            index: OnceLock::new(),
        })
    }

    /// Every icon, in the file's order.
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    fn name_index(&self) -> &lookup::NameIndex {
        self.index.get_or_init(|| lookup::NameIndex::new(&self.records))
    }

    /// Resolves a prompt to library entries (see `lookup::resolve`).
    pub fn resolve(&self, prompt: &str) -> Result<PromptMatch> {
        lookup::resolve(self, prompt)
    }

    /// The names of every entry matching `query` (for `telligram prompts` and autocomplete).
    pub fn search(&self, query: &str, limit: usize) -> Vec<&Record> {
        lookup::search(self, query, limit)
    }
}

/// The library [`Library::embedded`] holds: the built-in one, or the file
/// [`LIBRARY_ENV`] names.
fn load() -> Result<Library> {
    let Some(path) = std::env::var_os(LIBRARY_ENV).filter(|p| !p.is_empty()) else {
        return Library::from_gzip_json(EMBEDDED);
    };
    let path = std::path::PathBuf::from(path);
    let named = |reason: String| {
        Error::Other(format!(
            "cannot read the silhouette library {} (named by {LIBRARY_ENV}): {reason}",
            path.display()
        ))
    };
    let bytes = crate::limits::read_capped(&path, crate::limits::MAX_LIBRARY_BYTES, "the file")
        .map_err(|e| named(crate::error::one_line(&e)))?;
    Library::from_gzip_json(&bytes).map_err(|e| named(e.to_string()))
}

/// A gzipped asset (`what` names it in errors) as text.
pub(crate) fn gunzip(bytes: &[u8], what: &str) -> Result<String> {
    let mut text = String::new();
    let max = crate::limits::MAX_LIBRARY_TEXT_BYTES;
    // A small gzip can inflate to any size: cut it at the cap.
    flate2::read::GzDecoder::new(bytes)
        .take(max + 1)
        .read_to_string(&mut text)
        .map_err(|e| Error::Other(format!("{what}: {e}")))?;
    if text.len() as u64 > max {
        return Err(Error::Other(format!(
            "{what}: it inflates to more than {} MiB, the limit",
            max >> 20
        )));
    }
    Ok(text)
}

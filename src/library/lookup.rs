//! Prompt lookup: case-insensitive, singular or plural, multi-word; a prompt
//! the library does not name goes through WordNet to the nearest word it does
//! ([`super::wordnet`]); suggestions when nothing matches.

use std::collections::HashMap;

use super::wordnet::{Walk, WordNet};
use super::{Library, Record};
use crate::error::{Error, Result};

/// The library entries a prompt resolved to.
#[derive(Clone, Debug, PartialEq)]
pub struct PromptMatch {
    /// The prompt as the user typed it.
    pub prompt: String,
    /// Indices into [`Library::records`], best first.
    pub entries: Vec<usize>,
    /// How the prompt was resolved when the library does not name it: the
    /// WordNet walk to the library word used (`None`: the library names it).
    pub via: Option<Walk>,
}

impl PromptMatch {
    /// A prompt the library names directly.
    pub fn direct(prompt: &str, entries: Vec<usize>) -> Self {
        PromptMatch {
            prompt: prompt.to_owned(),
            entries,
            via: None,
        }
    }

    /// The library word a WordNet walk ended at.
    pub fn resolved_word(&self) -> Option<&str> {
        self.via.as_ref().and_then(|w| w.words.last()).map(String::as_str)
    }

    /// "cello → violin (WordNet: sister term, via bowed stringed instrument)",
    /// or `None` for a prompt the library names.
    pub fn resolution(&self) -> Option<String> {
        let walk = self.via.as_ref()?;
        let last = walk.words.last()?;
        let between = &walk.words[1..walk.words.len().saturating_sub(1)];
        let via = if between.is_empty() {
            String::new()
        } else {
            format!(", via {}", between.join(" → "))
        };
        Some(format!(
            "{} → {last} (WordNet: {}{via})",
            self.prompt.trim(),
            walk.relation
        ))
    }
}

/// Lower-case words of a name or prompt, each singularised.
pub(crate) fn normalise(s: &str) -> Vec<String> {
    s.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(singular)
        .collect()
}

/// A small English singulariser: enough for "camels", "butterflies", "foxes", "wolves".
pub(crate) fn singular(w: &str) -> String {
    let w = w.to_lowercase();
    if w.len() <= 3 || w.ends_with("ss") || w.ends_with("us") || w.ends_with("is") {
        return w;
    }
    if let Some(s) = w.strip_suffix("ies") {
        return format!("{s}y");
    }
    if let Some(s) = w.strip_suffix("ves") {
        return format!("{s}f");
    }
    for suffix in ["sses", "xes", "zes", "ches", "shes"] {
        if let Some(s) = w.strip_suffix(suffix) {
            return format!("{s}{}", &suffix[..suffix.len() - 2]);
        }
    }
    match w.strip_suffix('s') {
        Some(s) => s.to_owned(),
        None => w,
    }
}

fn name_words(r: &Record) -> Vec<String> {
    normalise(&r.name)
}

/// The sets the library had first. While one of them names a prompt, the sets
/// added later do not change what it resolves to.
const FIRST_SETS: [&str; 2] = ["game-icons", "fluent-emoji-high-contrast"];

/// Exact-match maps over the library's names and keywords, built once.
#[derive(Debug, Default)]
pub(super) struct NameIndex {
    /// Normalised name words joined by `-` → entries.
    name: HashMap<String, Vec<usize>>,
    /// The same words sorted → entries.
    sorted: HashMap<String, Vec<usize>>,
    /// A normalised keyword → entries.
    keyword: HashMap<String, Vec<usize>>,
}

impl NameIndex {
    pub(super) fn new(records: &[Record]) -> Self {
        let mut ix = NameIndex::default();
        for (i, r) in records.iter().enumerate() {
            let mut words = name_words(r);
            ix.name.entry(words.join("-")).or_default().push(i);
            words.sort();
            ix.sorted.entry(words.join("-")).or_default().push(i);
            let mut keys: Vec<String> = r.keywords.iter().map(|k| normalise(k).join("-")).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                ix.keyword.entry(k).or_default().push(i);
            }
        }
        ix
    }
}

/// Resolves a prompt. Tiers, first non-empty wins: the name equals the prompt
/// (word order kept); the name has the same words in any order; a keyword
/// equals the prompt; the name contains every prompt word (shortest names first);
/// the name's words run together are the prompt's ("surfboard", `surf-board`).
/// The first sets are searched through every tier before the sets added later;
/// after a name match of the first sets come the added sets' icons of that name.
/// When no tier of any set matches, WordNet leads from the prompt to the
/// nearest word the library names (by its names, not its keywords).
pub(crate) fn resolve(lib: &Library, prompt: &str) -> Result<PromptMatch> {
    let count = prompt.chars().count();
    if count > MAX_PROMPT_CHARS {
        return Err(Error::PromptTooLong {
            count,
            limit: MAX_PROMPT_CHARS,
        });
    }
    let words = normalise(prompt);
    if words.is_empty() {
        return Err(Error::EmptyPrompt);
    }
    if let Some(entries) = direct(lib, &words, Match::Loose) {
        return Ok(PromptMatch::direct(prompt, entries));
    }
    if let Some((entries, walk)) = through_wordnet(lib, prompt, &words) {
        return Ok(PromptMatch {
            prompt: prompt.to_owned(),
            entries,
            via: Some(walk),
        });
    }
    let suggestions = suggest(lib, prompt, 6);
    Err(Error::UnknownPrompt {
        prompt: prompt.to_owned(),
        suggestions: if suggestions.is_empty() {
            "none".into()
        } else {
            suggestions.join(", ")
        },
    })
}

/// How a prompt resolves, for the coverage measurement: through the lookup
/// as it was before the emoji sets and WordNet were added (`before`), and now.
#[derive(Clone, Debug, PartialEq)]
pub struct Coverage {
    /// Whether the lookup before the additions resolved it.
    pub before: bool,
    /// How the lookup resolves it now (`None`: not at all).
    pub now: Option<PromptMatch>,
}

/// The prompt under the lookup before and now (see [`Coverage`]).
pub fn coverage(lib: &Library, prompt: &str) -> Coverage {
    let words = normalise(prompt);
    Coverage {
        before: !words.is_empty() && direct(lib, &words, Match::FirstSetsOnly).is_some(),
        now: resolve(lib, prompt).ok(),
    }
}

/// How much of a match [`direct`] accepts.
#[derive(Clone, Copy, PartialEq)]
enum Match {
    /// Every tier: names, keywords, names containing every word, compounds.
    Loose,
    /// Names only (exact, any word order, compounds): what a WordNet lemma
    /// must meet, since a keyword such as "string" names any icon with a string.
    Names,
    /// The lookup as it was before the added sets, compounds and WordNet
    /// (the first sets, the first four tiers): the baseline of the coverage
    /// measurement.
    FirstSetsOnly,
}

/// The library's own match for normalised prompt words: the first sets through
/// every tier, then the added sets.
fn direct(lib: &Library, words: &[String], mode: Match) -> Option<Vec<usize>> {
    let records = lib.records();
    let ix = lib.name_index();
    let joined = words.join("-");
    let mut sorted = words.to_vec();
    sorted.sort();
    let sorted = sorted.join("-");
    let compact = words.concat();
    let get = |m: &HashMap<String, Vec<usize>>, k: &str| m.get(k).cloned().unwrap_or_default();
    let scan = |keep: &dyn Fn(&[String]) -> bool| -> Vec<usize> {
        (0..records.len())
            .filter(|&i| keep(&name_words(&records[i])))
            .collect()
    };
    let loose = mode != Match::Names;
    let compounds = mode != Match::FirstSetsOnly;
    let tiers: [&dyn Fn() -> Vec<usize>; 5] = [
        &|| get(&ix.name, &joined),
        &|| get(&ix.sorted, &sorted),
        &|| {
            if loose {
                get(&ix.keyword, &joined)
            } else {
                Vec::new()
            }
        },
        &|| {
            if loose {
                scan(&|n| words.iter().all(|w| n.contains(w)))
            } else {
                Vec::new()
            }
        },
        // A compound written as one word or two: "surfboard" is `surf-board`.
        &|| {
            if compounds && compact.len() >= 4 {
                scan(&|n| n.len() > 1 && n.concat() == compact)
            } else {
                Vec::new()
            }
        },
    ];
    let groups: &[bool] = if mode == Match::FirstSetsOnly {
        &[true]
    } else {
        &[true, false]
    };
    let in_group = |hits: &[usize], first: bool| -> Vec<usize> {
        let mut h: Vec<usize> = hits
            .iter()
            .copied()
            .filter(|&i| FIRST_SETS.contains(&records[i].set.as_str()) == first)
            .collect();
        h.sort_by_key(|&i| (records[i].name.len(), set_rank(&records[i].set), i));
        h
    };
    for &first in groups {
        for (t, tier) in tiers.iter().enumerate() {
            let all = tier();
            let mut hits = in_group(&all, first);
            if !hits.is_empty() {
                // After a name match of the first sets come the added sets'
                // icons of the same name: more drawings of the concept, behind
                // the ones the prompt always had.
                if first && t < 2 && mode != Match::FirstSetsOnly {
                    hits.extend(in_group(&all, false));
                }
                return Some(hits);
            }
        }
    }
    None
}

/// The WordNet walk from the prompt (as typed, then singularised) to the first
/// lemma the library names (names only, no keywords).
fn through_wordnet(lib: &Library, prompt: &str, words: &[String]) -> Option<(Vec<usize>, Walk)> {
    let wn = WordNet::embedded().ok()?;
    let typed = prompt
        .trim()
        .to_lowercase()
        .split(|c: char| c.is_whitespace() || c == '_' || c == '-')
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    let singular = words.join(" ");
    let mut starts = vec![typed];
    if !starts.contains(&singular) {
        starts.push(singular);
    }
    let start = starts.into_iter().find(|s| !wn.synsets(s).is_empty())?;
    // Of the words at the nearest distance, the one most sets draw: a concept
    // several emoji sets have is a common one, while a lone icon may be a
    // homonym (game-icons' `viola` is the flower, not the cello's sister).
    let mut best: Option<(Vec<usize>, Walk)> = None;
    for (entries, walk) in wn.nearest_all(&start, |lemma| direct(lib, &normalise(lemma), Match::Names)) {
        let sets = |e: &[usize]| {
            let mut s: Vec<&str> = e.iter().map(|&i| lib.records()[i].set.as_str()).collect();
            s.sort_unstable();
            s.dedup();
            s.len()
        };
        if best.as_ref().is_none_or(|(b, _)| sets(&entries) > sets(b)) {
            best = Some((entries, walk));
        }
    }
    best
}

// Filled silhouettes (game-icons) read better than outline emoji once filled.
fn set_rank(set: &str) -> u8 {
    u8::from(set != "game-icons")
}

/// The longest prompt [`resolve`] takes: the lookup's work grows with the
/// prompt (edit distances against every name), and a figure is named in a few words.
pub(crate) const MAX_PROMPT_CHARS: usize = 200;

/// At most [`MAX_PROMPT_CHARS`] characters of `s`.
fn capped(s: &str) -> &str {
    s.char_indices().nth(MAX_PROMPT_CHARS).map_or(s, |(i, _)| &s[..i])
}

/// Entries whose name contains the query (or all entries for an empty query).
pub(crate) fn search<'a>(lib: &'a Library, query: &str, limit: usize) -> Vec<&'a Record> {
    let q = capped(query).trim().to_lowercase();
    let mut hits: Vec<&Record> = lib
        .records()
        .iter()
        .filter(|r| q.is_empty() || r.name.contains(&q) || r.keywords.iter().any(|k| k == &q))
        .collect();
    hits.sort_by_key(|r| (!r.name.starts_with(&q), r.name.len(), r.name.clone()));
    hits.dedup_by(|a, b| a.name == b.name);
    hits.truncate(limit);
    hits
}

/// The library names closest to `prompt` by edit distance.
pub fn suggest(lib: &Library, prompt: &str, n: usize) -> Vec<String> {
    let q = normalise(capped(prompt)).join("-");
    let mut scored: Vec<(usize, &str)> = lib
        .records()
        .iter()
        .map(|r| {
            let whole = levenshtein(&q, &r.name);
            let part = r
                .name
                .split('-')
                .map(|w| levenshtein(&q, w) + 1)
                .min()
                .unwrap_or(usize::MAX);
            (whole.min(part), r.name.as_str())
        })
        .collect();
    scored.sort();
    let mut out: Vec<String> = Vec::new();
    for (_, name) in scored {
        if !out.iter().any(|o| o == name) {
            out.push(name.to_owned());
        }
        if out.len() == n {
            break;
        }
    }
    out
}

/// Edit distance between two strings (by chars).
pub(crate) fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn singulars() {
        for (p, s) in [
            ("camels", "camel"),
            ("butterflies", "butterfly"),
            ("foxes", "fox"),
            ("wolves", "wolf"),
            ("glass", "glass"),
            ("cactus", "cactus"),
            ("bus", "bus"),
        ] {
            assert_eq!(singular(p), s);
        }
    }

    #[test]
    fn edit_distance() {
        assert_eq!(levenshtein("camel", "camel"), 0);
        assert_eq!(levenshtein("camle", "camel"), 2);
        assert_eq!(levenshtein("", "abc"), 3);
    }
}

//! Prompt lookup: case-insensitive, singular or plural, multi-word, with
//! suggestions when nothing matches.

use super::{Library, Record};
use crate::error::{Error, Result};

/// The library entries a prompt resolved to.
#[derive(Clone, Debug, PartialEq)]
pub struct PromptMatch {
    /// The prompt as the user typed it.
    pub prompt: String,
    /// Indices into [`Library::records`], best first.
    pub entries: Vec<usize>,
}

/// Lower-case words of a name or prompt, each singularised.
pub fn normalise(s: &str) -> Vec<String> {
    s.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(singular)
        .collect()
}

/// A small English singulariser: enough for "camels", "butterflies", "foxes", "wolves".
pub fn singular(w: &str) -> String {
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

/// Resolves a prompt. Tiers, first non-empty wins: the name equals the prompt
/// (word order kept); the name has the same words in any order; a keyword
/// equals the prompt; the name contains every prompt word (shortest names first).
pub fn resolve(lib: &Library, prompt: &str) -> Result<PromptMatch> {
    let words = normalise(prompt);
    if words.is_empty() {
        return Err(Error::EmptyPrompt);
    }
    let joined = words.join("-");
    let records = lib.records();
    let mut sorted = words.clone();
    sorted.sort();
    let tiers: [&dyn Fn(&Record) -> bool; 4] = [
        &|r| name_words(r).join("-") == joined,
        &|r| {
            let mut n = name_words(r);
            n.sort();
            n == sorted
        },
        &|r| r.keywords.iter().any(|k| normalise(k).join("-") == joined),
        &|r| {
            let n = name_words(r);
            words.iter().all(|w| n.contains(w))
        },
    ];
    for tier in tiers {
        let mut hits: Vec<usize> = (0..records.len()).filter(|&i| tier(&records[i])).collect();
        if !hits.is_empty() {
            hits.sort_by_key(|&i| (records[i].name.len(), set_rank(&records[i].set), i));
            return Ok(PromptMatch {
                prompt: prompt.to_owned(),
                entries: hits,
            });
        }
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

// Filled silhouettes (game-icons) read better than outline emoji once filled.
fn set_rank(set: &str) -> u8 {
    u8::from(set != "game-icons")
}

/// Entries whose name contains the query (or all entries for an empty query).
pub fn search<'a>(lib: &'a Library, query: &str, limit: usize) -> Vec<&'a Record> {
    let q = query.trim().to_lowercase();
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
    let q = normalise(prompt).join("-");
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
pub fn levenshtein(a: &str, b: &str) -> usize {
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

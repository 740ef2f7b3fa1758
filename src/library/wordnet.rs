//! WordNet's noun graph, for prompts the silhouette library does not name.
//!
//! `assets/wordnet_nouns.json.gz` (built by `scripts/assets/build_wordnet.mjs`
//! from WordNet 3.1, Princeton University, under the WordNet licence) holds each
//! noun synset's lemmas and hypernyms and each lemma's synsets in sense order.
//! [`WordNet::nearest`] walks it breadth-first from a word — synonyms, then
//! hypernyms and hyponyms, then sister terms and so on by distance — to the
//! first lemma a caller accepts.
//!
//! ```
//! use telligram::{Relation, WordNet};
//! let wn = WordNet::embedded().unwrap();
//! let (_, walk) = wn.nearest("cello", |w| (w == "violin").then_some(())).unwrap();
//! assert_eq!(walk.relation, Relation::SisterTerm);
//! assert_eq!(walk.words.last().map(String::as_str), Some("violin"));
//! ```

use std::collections::{HashMap, VecDeque};
use std::sync::OnceLock;

use serde::Deserialize;

use crate::error::{Error, Result};

static EMBEDDED: &[u8] = include_bytes!("../../assets/wordnet_nouns.json.gz");

/// How far the walk goes: at most this many steps up (towards more general
/// words), this many down, and this many in all. Two up and one down reaches
/// cousins' parents' children only through a common grandparent, which is
/// where WordNet's neighbours stop looking alike.
pub(crate) const MAX_UP: usize = 2;
pub(crate) const MAX_DOWN: usize = 2;
pub(crate) const MAX_STEPS: usize = 3;

/// How the word the walk found is related to the word it started from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// Another lemma of one of the word's synsets.
    Synonym,
    /// A more general word, `steps` levels up.
    Hypernym {
        /// Levels up.
        steps: usize,
    },
    /// A more specific word, `steps` levels down.
    Hyponym {
        /// Levels down.
        steps: usize,
    },
    /// Another child of one of the word's hypernyms.
    SisterTerm,
    /// Up `up` levels, then down `down`.
    Relative {
        /// Levels up.
        up: usize,
        /// Levels down after.
        down: usize,
    },
}

impl Relation {
    fn of(up: usize, down: usize) -> Relation {
        match (up, down) {
            (0, 0) => Relation::Synonym,
            (up, 0) => Relation::Hypernym { steps: up },
            (0, down) => Relation::Hyponym { steps: down },
            (1, 1) => Relation::SisterTerm,
            (up, down) => Relation::Relative { up, down },
        }
    }
}

impl std::fmt::Display for Relation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Relation::Synonym => write!(f, "synonym"),
            Relation::Hypernym { steps: 1 } => write!(f, "hypernym"),
            Relation::Hypernym { steps } => write!(f, "hypernym, {steps} levels up"),
            Relation::Hyponym { steps: 1 } => write!(f, "hyponym"),
            Relation::Hyponym { steps } => write!(f, "hyponym, {steps} levels down"),
            Relation::SisterTerm => write!(f, "sister term"),
            Relation::Relative { up, down } => write!(f, "related: {up} up, {down} down"),
        }
    }
}

/// A walk's result: the words from the start to the accepted lemma (one per
/// synset on the way: the start word, the head lemma of each synset between,
/// the accepted lemma) and how the two ends are related.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Walk {
    /// The words from the start to the accepted lemma.
    pub words: Vec<String>,
    /// How the two ends are related.
    pub relation: Relation,
}

#[derive(Deserialize)]
struct WordNetFile {
    synsets: Vec<String>,
    hypernyms: Vec<Vec<u32>>,
    index: HashMap<String, Vec<u32>>,
}

/// The noun graph.
#[derive(Debug)]
pub struct WordNet {
    /// Each synset's lemmas, lower case, the head lemma first.
    lemmas: Vec<Vec<String>>,
    hypernyms: Vec<Vec<u32>>,
    hyponyms: Vec<Vec<u32>>,
    /// Lemma → synsets in sense order.
    index: HashMap<String, Vec<u32>>,
}

/// One synset reached by the walk.
struct Visit {
    synset: u32,
    up: usize,
    down: usize,
    parent: Option<usize>,
}

impl WordNet {
    /// The graph shipped in `assets/`, parsed once per process.
    pub fn embedded() -> Result<&'static WordNet> {
        static WN: OnceLock<std::result::Result<WordNet, String>> = OnceLock::new();
        WN.get_or_init(|| WordNet::from_gzip_json(EMBEDDED).map_err(|e| e.to_string()))
            .as_ref()
            .map_err(|e| Error::Other(e.clone()))
    }

    /// Parses a gzipped graph file.
    pub fn from_gzip_json(bytes: &[u8]) -> Result<WordNet> {
        WordNet::from_json(&super::gunzip(bytes, "WordNet nouns")?)
    }

    /// Parses the graph's JSON (the format `build_wordnet.mjs` writes).
    pub fn from_json(json: &str) -> Result<WordNet> {
        let file: WordNetFile =
            serde_json::from_str(json).map_err(|e| Error::Other(format!("WordNet nouns: {e}")))?;
        let n = file.synsets.len();
        let bad = |what: &str| Error::Other(format!("WordNet nouns: {what} names a synset out of range"));
        if file.hypernyms.len() != n {
            return Err(Error::Other(
                "WordNet nouns: one hypernym list per synset expected".into(),
            ));
        }
        let mut hyponyms = vec![Vec::new(); n];
        for (child, parents) in file.hypernyms.iter().enumerate() {
            for &p in parents {
                hyponyms
                    .get_mut(p as usize)
                    .ok_or_else(|| bad("a hypernym"))?
                    .push(child as u32);
            }
        }
        if file.index.values().flatten().any(|&s| s as usize >= n) {
            return Err(bad("the index"));
        }
        Ok(WordNet {
            lemmas: file
                .synsets
                .iter()
                .map(|s| s.split('|').map(str::to_owned).collect())
                .collect(),
            hypernyms: file.hypernyms,
            hyponyms,
            index: file.index,
        })
    }

    /// The synsets of a lemma (lower case, spaces between words), in sense order.
    pub fn synsets(&self, lemma: &str) -> &[u32] {
        self.index.get(lemma).map_or(&[], Vec::as_slice)
    }

    /// The lemmas of a synset, the head lemma first.
    pub fn lemmas(&self, synset: u32) -> &[String] {
        self.lemmas.get(synset as usize).map_or(&[], Vec::as_slice)
    }

    /// Walks breadth-first from `word`'s synsets (all senses, in sense order)
    /// and returns the first lemma other than `word` that `accept` takes, with
    /// the walk (see [`WordNet::nearest_all`]); `None` if nothing is accepted.
    pub fn nearest<T>(&self, word: &str, accept: impl FnMut(&str) -> Option<T>) -> Option<(T, Walk)> {
        self.nearest_all(word, accept).into_iter().next()
    }

    /// Every lemma `accept` takes at the smallest distance where it takes any,
    /// in the order the walk found them; a lemma is offered only at the synset
    /// of its first sense. A walk goes up (hypernyms) and then
    /// down (hyponyms), never up again after going down, within `MAX_UP`,
    /// `MAX_DOWN` and `MAX_STEPS`; at each distance, synsets reached from
    /// earlier ones come first, a synset's hypernyms before its hyponyms.
    pub fn nearest_all<T>(&self, word: &str, mut accept: impl FnMut(&str) -> Option<T>) -> Vec<(T, Walk)> {
        let mut visits: Vec<Visit> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let mut queue = VecDeque::new();
        for &s in self.synsets(word) {
            if seen.insert(s) {
                visits.push(Visit {
                    synset: s,
                    up: 0,
                    down: 0,
                    parent: None,
                });
                queue.push_back(visits.len() - 1);
            }
        }
        let mut found: Vec<(T, Walk)> = Vec::new();
        let mut level = 0;
        while let Some(v) = queue.pop_front() {
            let (synset, up, down) = (visits[v].synset, visits[v].up, visits[v].down);
            if up + down > level {
                if !found.is_empty() {
                    break;
                }
                level = up + down;
            }
            for lemma in self.lemmas(synset) {
                let fresh = !found.iter().any(|(_, w)| w.words.last() == Some(lemma));
                // A word counts in its first sense only: that is what a library
                // icon of it shows (the frying pan called "spider" is no spider).
                let first_sense = self.synsets(lemma).first() == Some(&synset);
                if lemma != word && fresh && first_sense {
                    if let Some(t) = accept(lemma) {
                        found.push((t, self.walk(&visits, v, word, lemma)));
                    }
                }
            }
            if up + down >= MAX_STEPS {
                continue;
            }
            let mut next = Vec::new();
            if down == 0 && up < MAX_UP {
                next.extend(self.hypernyms[synset as usize].iter().map(|&s| (s, up + 1, 0)));
            }
            if down < MAX_DOWN {
                next.extend(self.hyponyms[synset as usize].iter().map(|&s| (s, up, down + 1)));
            }
            for (s, up, down) in next {
                if seen.insert(s) {
                    visits.push(Visit {
                        synset: s,
                        up,
                        down,
                        parent: Some(v),
                    });
                    queue.push_back(visits.len() - 1);
                }
            }
        }
        found
    }

    fn walk(&self, visits: &[Visit], end: usize, word: &str, lemma: &str) -> Walk {
        let mut chain = vec![end];
        while let Some(p) = visits[*chain.last().unwrap_or(&end)].parent {
            chain.push(p);
        }
        chain.reverse();
        let mut words = vec![word.to_owned()];
        // The synsets between the first and the last, by their head lemmas.
        for &v in chain.iter().skip(1).take(chain.len().saturating_sub(2)) {
            if let Some(head) = self.lemmas(visits[v].synset).first() {
                words.push(head.clone());
            }
        }
        words.push(lemma.to_owned());
        Walk {
            words,
            relation: Relation::of(visits[end].up, visits[end].down),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny graph: instrument > {bowed instrument > {violin|fiddle, cello|violoncello}, drum}.
    fn tiny() -> WordNet {
        WordNet::from_json(
            r#"{"synsets": ["instrument", "bowed instrument|string", "violin|fiddle", "cello|violoncello", "drum", "tom-tom"],
                "hypernyms": [[], [0], [1], [1], [0], [4]],
                "index": {"instrument": [0], "bowed instrument": [1], "string": [1], "violin": [2], "fiddle": [2],
                          "cello": [3], "violoncello": [3], "drum": [4], "tom-tom": [5]}}"#,
        )
        .unwrap()
    }

    fn find(wn: &WordNet, word: &str, known: &[&str]) -> Option<Walk> {
        wn.nearest(word, |w| known.contains(&w).then_some(()))
            .map(|(_, w)| w)
    }

    #[test]
    fn synonym_first() {
        let w = find(&tiny(), "fiddle", &["violin", "cello"]).unwrap();
        assert_eq!(w.relation, Relation::Synonym);
        assert_eq!(w.words, ["fiddle", "violin"]);
    }

    #[test]
    fn hypernym_then_hyponym_then_sister_term() {
        let wn = tiny();
        let w = find(&wn, "cello", &["bowed instrument", "violin"]).unwrap();
        assert_eq!(w.relation, Relation::Hypernym { steps: 1 });
        let w = find(&wn, "instrument", &["drum"]).unwrap();
        assert_eq!(w.relation, Relation::Hyponym { steps: 1 });
        let w = find(&wn, "cello", &["violin"]).unwrap();
        assert_eq!(w.relation, Relation::SisterTerm);
        assert_eq!(w.words, ["cello", "bowed instrument", "violin"]);
        // Two up: the grandparent; then its grandchild through another child.
        let w = find(&wn, "violin", &["instrument"]).unwrap();
        assert_eq!(w.relation, Relation::Hypernym { steps: 2 });
        let w = find(&wn, "violin", &["tom-tom"]);
        assert_eq!(w, None, "four steps is beyond the walk");
        let w = find(&wn, "violin", &["drum"]).unwrap();
        assert_eq!(w.relation, Relation::Relative { up: 2, down: 1 });
    }

    #[test]
    fn every_hit_at_the_nearest_distance() {
        let wn = tiny();
        let all = wn.nearest_all("cello", |w| {
            ["violin", "drum", "instrument"].contains(&w).then_some(())
        });
        let words: Vec<&str> = all
            .iter()
            .filter_map(|(_, w)| w.words.last().map(String::as_str))
            .collect();
        assert_eq!(
            words,
            ["instrument", "violin"],
            "both two steps away; the drum is three"
        );
    }

    #[test]
    fn a_word_counts_in_its_first_sense_only() {
        // "spider" is first the animal; its second sense is a frying pan.
        let wn = WordNet::from_json(
            r#"{"synsets": ["pan", "frying pan|skillet", "spider", "arachnid", "spider"],
                "hypernyms": [[], [0], [1], [], [3]],
                "index": {"pan": [0], "frying pan": [1], "skillet": [1], "spider": [4, 2], "arachnid": [3]}}"#,
        )
        .unwrap();
        assert_eq!(find(&wn, "frying pan", &["spider"]), None);
        assert!(find(&wn, "arachnid", &["spider"]).is_some());
    }

    #[test]
    fn nothing_found_and_garbage() {
        let wn = tiny();
        assert_eq!(find(&wn, "cello", &["piano"]), None);
        assert_eq!(find(&wn, "", &["violin"]), None);
        assert_eq!(find(&wn, "zzkq!!", &["violin"]), None);
        assert!(WordNet::from_json(r#"{"synsets": ["a"], "hypernyms": [[3]], "index": {}}"#).is_err());
        assert!(WordNet::from_json("not json").is_err());
    }

    #[test]
    fn embedded_graph_has_the_issue_examples() {
        let wn = WordNet::embedded().unwrap();
        let w = find(wn, "cello", &["violin"]).unwrap();
        assert_eq!(w.relation, Relation::SisterTerm);
        let w = find(wn, "stallion", &["horse"]).unwrap();
        assert_eq!(w.relation, Relation::Hypernym { steps: 2 });
        assert_eq!(w.words, ["stallion", "male horse", "horse"]);
    }
}

//! The silhouette library: lookup and rasterisation.

use telligram::{augmentations, Error, Library, SilhouetteSource};

#[test]
fn camel_prompts_resolve() {
    let lib = Library::embedded().unwrap();
    for prompt in ["camel", "Camels", "two-hump camel", "CAMEL", "  camel  "] {
        let m = lib.resolve(prompt).unwrap_or_else(|e| panic!("{prompt}: {e}"));
        assert!(!m.entries.is_empty());
        let names: Vec<&str> = m
            .entries
            .iter()
            .map(|&i| lib.records()[i].name.as_str())
            .collect();
        assert!(names.iter().any(|n| n.contains("camel")), "{prompt} -> {names:?}");
    }
    let m = lib.resolve("two-hump camel").unwrap();
    assert_eq!(lib.records()[m.entries[0]].name, "two-hump-camel");
}

#[test]
fn unknown_prompt_suggests_close_ones() {
    let lib = Library::embedded().unwrap();
    match lib.resolve("camle") {
        Err(Error::UnknownPrompt { suggestions, .. }) => {
            assert!(suggestions.contains("camel"), "{suggestions}")
        }
        other => panic!("expected an unknown-prompt error, got {other:?}"),
    }
    assert!(matches!(lib.resolve("   "), Err(Error::EmptyPrompt)));
}

#[test]
fn silhouettes_are_filled_non_empty_and_inside_the_margin() {
    let lib = Library::embedded().unwrap();
    let margin = 0.08;
    let size = 96;
    for prompt in ["camel", "elephant", "umbrella", "violin", "cat", "bird", "tree"] {
        let src = SilhouetteSource::from_prompt(lib, prompt).unwrap();
        let masks = src.rasterise(lib, size, margin, 6).unwrap();
        assert!(!masks.is_empty(), "{prompt}");
        for m in &masks {
            let cov = m.coverage();
            assert!(cov > 0.05 && cov < 0.9, "{prompt}: coverage {cov}");
            let (x0, y0, x1, y1) = m.ink_box().unwrap();
            let lo = (margin * size as f64).floor() as usize - 1;
            let hi = size - lo;
            assert!(
                x0 >= lo && y0 >= lo && x1 < hi && y1 < hi,
                "{prompt}: box {x0},{y0}-{x1},{y1}"
            );
            // Filled: a pixel enclosed by ink everywhere is ink.
            let mut copy = m.clone();
            telligram::fill_holes(&mut copy);
            assert_eq!(&copy, m, "{prompt}: holes remain");
        }
    }
}

#[test]
fn augmentations_shift_scale_and_flip() {
    let lib = Library::embedded().unwrap();
    let src = SilhouetteSource::from_prompt(lib, "camel").unwrap();
    let augs = augmentations(4, 0.03, 0.08, true, 3);
    let masks = src.rasterise_augmented(lib, 64, 0.08, 1, &augs).unwrap();
    assert_eq!(masks.len(), 4);
    assert!(masks[1..].iter().all(|m| m != &masks[0]));
    assert!(masks.iter().all(|m| m.coverage() > 0.05));
}

#[test]
fn user_silhouette_files_stand_in_for_prompts() {
    let lib = Library::embedded().unwrap();
    let dir = std::env::temp_dir().join(format!("telligram-sil-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("blob.svg");
    std::fs::write(
        &svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><circle cx="5" cy="5" r="4"/></svg>"#,
    )
    .unwrap();
    let m = &SilhouetteSource::from_prompt(lib, svg.to_str().unwrap())
        .unwrap()
        .rasterise(lib, 64, 0.1, 1)
        .unwrap()[0];
    assert!(
        (m.coverage() - std::f64::consts::PI * 0.4 * 0.4).abs() < 0.05,
        "{}",
        m.coverage()
    );
    let png = dir.join("square.png");
    let mut img = image::GrayImage::from_pixel(40, 20, image::Luma([255]));
    for y in 5..15 {
        for x in 10..30 {
            img.put_pixel(x, y, image::Luma([0]));
        }
    }
    img.save(&png).unwrap();
    let m = &SilhouetteSource::from_prompt(lib, png.to_str().unwrap())
        .unwrap()
        .rasterise(lib, 64, 0.1, 1)
        .unwrap()[0];
    // A 2:1 rectangle fitted into 80% of the side covers 0.8 × 0.4 of the canvas.
    assert!((m.coverage() - 0.32).abs() < 0.03, "{}", m.coverage());
    let broken = dir.join("broken.svg");
    std::fs::write(&broken, "<svg").unwrap();
    let e = SilhouetteSource::from_prompt(lib, broken.to_str().unwrap())
        .unwrap()
        .rasterise(lib, 64, 0.1, 1)
        .unwrap_err();
    assert!(e.to_string().contains("broken.svg"), "{e}");
}

#[test]
fn switched_off_silhouettes_leave_the_prior() {
    let lib = Library::embedded().unwrap();
    let prompt = ["dog", "horse", "bird", "fish", "tree", "elephant", "cat"]
        .into_iter()
        .find(|p| lib.resolve(p).is_ok_and(|m| m.entries.len() >= 3))
        .expect("a prompt with three silhouettes");
    let source = SilhouetteSource::from_prompt(lib, prompt).unwrap();
    let SilhouetteSource::Library(m) = &source else {
        panic!("{prompt} is a library prompt")
    };
    let ids: Vec<String> = m.entries.iter().map(|&i| lib.records()[i].id()).collect();

    // One off: the rest keep their order; ids of other prompts change nothing.
    let off = vec![ids[0].clone(), "game-icons:not-a-cat".to_owned()];
    let SilhouetteSource::Library(rest) = source.excluding(lib, &off).unwrap() else {
        panic!("still a library source")
    };
    assert_eq!(rest.entries, m.entries[1..].to_vec());

    // The prior pulls towards what is left: its first base silhouette is entry 1.
    let mut params = telligram::Params::default();
    params.stage1.resolution = 48;
    params.prior.max_silhouettes = 2;
    params.prior.exclude = off;
    let cond = telligram::Condition {
        prompt: prompt.into(),
        guidance_scale: 1.0,
    };
    let (_, masks) = telligram::build_prior(Some(&source), &cond, &params, 0, tch::Device::Cpu).unwrap();
    let second = SilhouetteSource::Library(telligram::PromptMatch::direct(prompt, vec![m.entries[1]]))
        .rasterise(lib, 48, params.prior.margin, 1)
        .unwrap();
    assert_eq!(masks.len(), 2);
    assert_eq!(masks[0], second[0]);

    // All off is a clear error naming the setting; a file is never excluded.
    match source.excluding(lib, &ids) {
        Err(Error::InvalidParam { field, reason }) => {
            assert_eq!(field, "prior.exclude");
            assert!(reason.contains("keep at least one"), "{reason}");
        }
        other => panic!("expected an invalid-param error, got {other:?}"),
    }
    let file = SilhouetteSource::File("blob.svg".into());
    assert_eq!(file.excluding(lib, &ids).unwrap(), file);

    params.prior.exclude = vec![" ".into()];
    assert!(params.validate().is_err(), "an empty id passes validation");
}

/// The first library entries (up to six) of the quality set's prompts, recorded
/// from the library and lookup before the emoji sets and WordNet were added:
/// growing the library must not change what an existing prompt pulls towards
/// first; the added sets' drawings of the same name may only follow.
const EXISTING_PROMPTS: &[(&str, &[&str])] = &[
    ("camel", &["game-icons:camel", "fluent-emoji-high-contrast:camel"]),
    (
        "elephant",
        &["game-icons:elephant", "fluent-emoji-high-contrast:elephant"],
    ),
    ("dog", &["fluent-emoji-high-contrast:dog"]),
    (
        "turtle",
        &["game-icons:turtle", "fluent-emoji-high-contrast:turtle"],
    ),
    (
        "violin",
        &["game-icons:violin", "fluent-emoji-high-contrast:violin"],
    ),
    ("horse", &["fluent-emoji-high-contrast:horse"]),
    ("fish", &["fluent-emoji-high-contrast:fish"]),
    ("bird", &["fluent-emoji-high-contrast:bird"]),
    (
        "guitar",
        &["game-icons:guitar", "fluent-emoji-high-contrast:guitar"],
    ),
    (
        "rabbit",
        &["game-icons:rabbit", "fluent-emoji-high-contrast:rabbit"],
    ),
    ("owl", &["game-icons:owl", "fluent-emoji-high-contrast:owl"]),
    ("whale", &["fluent-emoji-high-contrast:whale"]),
    ("shark", &["fluent-emoji-high-contrast:shark"]),
    ("snake", &["game-icons:snake", "fluent-emoji-high-contrast:snake"]),
    ("lion", &["game-icons:lion", "fluent-emoji-high-contrast:lion"]),
    ("frog", &["game-icons:frog", "fluent-emoji-high-contrast:frog"]),
    ("duck", &["game-icons:duck", "fluent-emoji-high-contrast:duck"]),
    (
        "penguin",
        &["game-icons:penguin", "fluent-emoji-high-contrast:penguin"],
    ),
    (
        "octopus",
        &["game-icons:octopus", "fluent-emoji-high-contrast:octopus"],
    ),
    ("spider", &["fluent-emoji-high-contrast:spider"]),
    ("snail", &["game-icons:snail", "fluent-emoji-high-contrast:snail"]),
    ("mouse", &["game-icons:mouse", "fluent-emoji-high-contrast:mouse"]),
    (
        "umbrella",
        &["game-icons:umbrella", "fluent-emoji-high-contrast:umbrella"],
    ),
    (
        "tree",
        &[
            "game-icons:deku-tree",
            "game-icons:evil-tree",
            "game-icons:palm-tree",
            "game-icons:pine-tree",
            "game-icons:tree-door",
            "game-icons:tree-face",
        ],
    ),
    (
        "house",
        &[
            "game-icons:house",
            "fluent-emoji-high-contrast:house",
            "fluent-emoji-high-contrast:houses",
        ],
    ),
    (
        "rocket",
        &["game-icons:rocket", "fluent-emoji-high-contrast:rocket"],
    ),
    (
        "anchor",
        &["game-icons:anchor", "fluent-emoji-high-contrast:anchor"],
    ),
    (
        "apple",
        &[
            "fluent-emoji-high-contrast:watch",
            "fluent-emoji-high-contrast:red-apple",
            "game-icons:apple-core",
            "game-icons:apple-seeds",
            "game-icons:shiny-apple",
            "fluent-emoji-high-contrast:green-apple",
        ],
    ),
    ("key", &["game-icons:key", "fluent-emoji-high-contrast:key"]),
    ("bell", &["fluent-emoji-high-contrast:bell"]),
    ("cat", &["game-icons:cat", "fluent-emoji-high-contrast:cat"]),
    ("tiger", &["game-icons:tiger", "fluent-emoji-high-contrast:tiger"]),
    ("bear", &["fluent-emoji-high-contrast:bear"]),
    ("heart", &["game-icons:hearts"]),
    ("fox", &["game-icons:fox", "fluent-emoji-high-contrast:fox"]),
    ("two-hump camel", &["fluent-emoji-high-contrast:two-hump-camel"]),
    (
        "Camels",
        &["game-icons:camel", "fluent-emoji-high-contrast:camel"],
    ),
];

#[test]
fn existing_prompts_keep_their_silhouettes() {
    let lib = Library::embedded().unwrap();
    for (prompt, want) in EXISTING_PROMPTS {
        let m = lib.resolve(prompt).unwrap_or_else(|e| panic!("{prompt}: {e}"));
        let got: Vec<String> = m.entries.iter().map(|&i| lib.records()[i].id()).collect();
        assert_eq!(&got[..want.len()], *want, "{prompt}");
        // Whatever follows (when the first sets had fewer than six) is an added set's.
        if want.len() < 6 {
            for id in &got[want.len()..] {
                assert!(
                    ["twemoji:", "noto:", "fluent-emoji-flat:"]
                        .iter()
                        .any(|s| id.starts_with(s)),
                    "{prompt}: {id}"
                );
            }
        }
    }
}

/// The names of a match's entries, first distinct ones first.
fn names(lib: &Library, m: &telligram::PromptMatch) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in m.entries.iter().map(|&i| &lib.records()[i]) {
        if !out.contains(&r.name) {
            out.push(r.name.clone());
        }
    }
    out
}

#[test]
fn prompts_beyond_the_library_go_through_wordnet() {
    use telligram::Relation;
    let lib = Library::embedded().unwrap();
    let m = lib.resolve("cello").unwrap();
    let walk = m.via.clone().expect("cello is not a library name");
    assert_eq!(walk.relation, Relation::SisterTerm, "{walk:?}");
    assert_eq!(m.resolved_word(), Some("violin"), "{walk:?}");
    assert_eq!(names(lib, &m)[0], "violin");
    let line = m.resolution().unwrap();
    assert!(line.starts_with("cello → violin (WordNet: sister term"), "{line}");

    let m = lib.resolve("Stallions").unwrap();
    assert_eq!(m.resolved_word(), Some("horse"), "{:?}", m.via);
    assert!(matches!(
        m.via.as_ref().unwrap().relation,
        Relation::Hypernym { .. }
    ));

    // A synonym: "violoncello" is the cello's other lemma, itself not in the library.
    let m = lib.resolve("violoncello").unwrap();
    assert_eq!(m.resolved_word(), Some("violin"), "{:?}", m.via);

    // A compound the library spells in two words resolves directly.
    let m = lib.resolve("surfboard").unwrap();
    assert_eq!(m.via, None);
    assert_eq!(names(lib, &m)[0], "surf-board");

    // Library names never take the WordNet path.
    assert_eq!(lib.resolve("camel").unwrap().via, None);
}

#[test]
fn nothing_in_wordnet_either_is_a_clear_error() {
    let lib = Library::embedded().unwrap();
    for prompt in [
        "Merlion",
        "zzqxv",
        "qwrtplk fnord",
        "!!!",
        "12345678",
        "ŋŋŋŋŋ",
        "ｃａｔｚｚ",
    ] {
        match lib.resolve(prompt) {
            Err(Error::UnknownPrompt {
                prompt: p,
                suggestions,
            }) => {
                assert_eq!(p, prompt);
                assert!(!suggestions.is_empty());
            }
            Err(Error::EmptyPrompt) => assert!(prompt.chars().all(|c| !c.is_alphanumeric())),
            other => panic!("{prompt}: expected an unknown-prompt error, got {other:?}"),
        }
    }
    // No input panics, however odd.
    for prompt in [
        "",
        " ",
        "-",
        "a",
        "a b c d e f g h",
        "horse\u{0}",
        &"x".repeat(10_000),
        "entity",
        "object",
    ] {
        let _ = lib.resolve(prompt);
    }
}

/// Prompt coverage on the picture-naming nouns (README, "Prompt coverage"):
/// `cargo test --release -p telligram --test integration prompt_coverage -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement: prints the README's coverage table"]
fn prompt_coverage_table() {
    let lib = Library::embedded().unwrap();
    let list =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/quality/nouns.txt")).unwrap();
    let nouns: Vec<&str> = list
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    let (mut before, mut first_sets, mut added_sets, mut wordnet, mut none) = (0, 0, 0, 0, Vec::new());
    for noun in &nouns {
        let c = telligram::prompt_coverage(lib, noun);
        before += usize::from(c.before);
        match &c.now {
            None => none.push(*noun),
            Some(m) if m.via.is_some() => {
                wordnet += 1;
                println!(
                    "  {}  [{}]",
                    m.resolution().unwrap(),
                    lib.records()[m.entries[0]].id()
                );
            }
            Some(m) => {
                let set = lib.records()[m.entries[0]].set.as_str();
                if set == "game-icons" || set == "fluent-emoji-high-contrast" {
                    first_sets += 1;
                } else {
                    added_sets += 1;
                    println!("  {noun}: {}", lib.records()[m.entries[0]].id());
                }
            }
        }
    }
    let n = nouns.len();
    let pct = |k: usize| 100.0 * k as f64 / n as f64;
    println!("| | nouns | share |\n|---|---|---|");
    println!(
        "| resolved before (two sets, direct lookup) | {before} | {:.1} % |",
        pct(before)
    );
    let now = first_sets + added_sets + wordnet;
    println!("| resolved now | {now} | {:.1} % |", pct(now));
    println!(
        "| — directly, first two sets | {first_sets} | {:.1} % |",
        pct(first_sets)
    );
    println!(
        "| — directly, added emoji sets | {added_sets} | {:.1} % |",
        pct(added_sets)
    );
    println!("| — through WordNet | {wordnet} | {:.1} % |", pct(wordnet));
    println!("| unresolved | {} | {:.1} % |", none.len(), pct(none.len()));
    println!("unresolved: {}", none.join(", "));
}

#[test]
fn added_sets_bring_no_face_emoji() {
    let lib = Library::embedded().unwrap();
    // Unicode draws these as heads (FOX FACE, LION FACE, FROG FACE, WOLF FACE).
    for prompt in ["fox", "lion", "frog", "wolf", "dog face", "cat face"] {
        let Ok(m) = lib.resolve(prompt) else { continue };
        for &i in &m.entries {
            let r = &lib.records()[i];
            assert!(
                ["game-icons", "fluent-emoji-high-contrast"].contains(&r.set.as_str()),
                "{prompt}: {}",
                r.id()
            );
        }
    }
    // Whole-body drawings of the same name follow the first sets' ones.
    let m = lib.resolve("camel").unwrap();
    let sets: Vec<&str> = m.entries.iter().map(|&i| lib.records()[i].set.as_str()).collect();
    assert_eq!(
        sets,
        [
            "game-icons",
            "fluent-emoji-high-contrast",
            "twemoji",
            "noto",
            "fluent-emoji-flat"
        ]
    );
}

//! The silhouette library: lookup and rasterisation.

use telligram::library::raster::augmentations;
use telligram::library::{Library, SilhouetteSource};
use telligram::Error;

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
            telligram::library::raster::fill_holes(&mut copy);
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
    let mut params = telligram::params::Params::default();
    params.stage1.resolution = 48;
    params.prior.max_silhouettes = 2;
    params.prior.exclude = off;
    let (_, masks) = telligram::pipeline::build_prior(lib, &source, &params, 0).unwrap();
    let second = SilhouetteSource::Library(telligram::library::PromptMatch {
        prompt: prompt.into(),
        entries: vec![m.entries[1]],
    })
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

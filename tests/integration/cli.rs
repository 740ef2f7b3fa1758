//! The command line as a user runs it: every bad input gets a clear message
//! and a non-zero exit, never a panic.

use std::path::PathBuf;
use std::process::{Command, Output};

fn telligram(args: &[&str]) -> Output {
    telligram_with(args, &[])
}

/// The binary with some environment variables set.
fn telligram_with(args: &[&str], env: &[(&str, &std::path::Path)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_telligram"));
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.args(args).output().expect("the binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("telligram-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[track_caller]
fn fails_with(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

fn gen<'a>(text: &'a str, prompt: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "generate",
        "--text",
        text,
        "--prompt",
        prompt,
        "--out-dir",
        out,
        "--quiet",
        "--steps",
        "3",
    ]
}

#[test]
fn generate_writes_every_output_file() {
    let d = tmp("ok");
    let out = telligram(&gen("camel", "camel", d.to_str().unwrap()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in [
        "occupancy.png",
        "report.json",
        "project.json",
        "calligram.svg",
        "calligram.png",
        "letters/000_c.png",
        "letters/004_l.png",
    ] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["letters"].as_array().unwrap().len(), 5);
    assert_eq!(report["realized"], true);
    assert!(report["letters"][0]["radius"].as_f64().unwrap() > 0.0);
    assert!(report["max_region_ratio"].as_f64().unwrap() > 0.0);
    assert!(report["timings"]["ms_per_iteration"].as_f64().unwrap() > 0.0);
    let project = telligram::Project::load(&d.join("project.json")).unwrap();
    assert_eq!(project.run.text, "camel");
    assert_eq!(project.state.unwrap().iteration, 3);
}

#[test]
fn empty_text_is_refused() {
    let d = tmp("empty");
    fails_with(&telligram(&gen("", "camel", d.to_str().unwrap())), &["empty"]);
    fails_with(
        &telligram(&gen("  \\n ", "camel", d.to_str().unwrap())),
        &["empty"],
    );
}

#[test]
fn unsupported_characters_are_named() {
    let d = tmp("chars");
    fails_with(
        &telligram(&gen("café☃", "camel", d.to_str().unwrap())),
        &["'é'", "'☃'"],
    );
}

#[test]
fn too_many_letters_names_the_limit() {
    let d = tmp("many");
    let long = "a".repeat(41);
    fails_with(
        &telligram(&gen(&long, "camel", d.to_str().unwrap())),
        &["41 letters", "limit of 40"],
    );
}

#[test]
fn unknown_prompt_gets_suggestions() {
    let d = tmp("prompt");
    fails_with(
        &telligram(&gen("camel", "camle", d.to_str().unwrap())),
        &["camle", "closest prompts", "camel"],
    );
}

#[test]
fn unreadable_silhouette_file_is_named() {
    let d = tmp("sil");
    let out = telligram(&[
        "generate",
        "--text",
        "camel",
        "--silhouette",
        "/nonexistent/shape.svg",
        "--out-dir",
        d.to_str().unwrap(),
        "--quiet",
    ]);
    fails_with(&out, &["/nonexistent/shape.svg"]);
}

#[test]
fn invalid_params_are_named() {
    let d = tmp("params");
    std::fs::create_dir_all(&d).unwrap();
    let bad = d.join("bad.toml");
    std::fs::write(&bad, "[stage1]\nstepz = 10\n").unwrap();
    let mut args = gen("camel", "camel", d.to_str().unwrap());
    args.extend(["--params", bad.to_str().unwrap()]);
    fails_with(&telligram(&args), &["stepz", "bad.toml"]);
    let zero = d.join("zero.json");
    std::fs::write(&zero, r#"{"layout": {"stroke_radius": -2}}"#).unwrap();
    let mut args = gen("camel", "camel", d.to_str().unwrap());
    args.extend(["--params", zero.to_str().unwrap()]);
    fails_with(&telligram(&args), &["layout.stroke_radius"]);
    let mut args = gen("camel", "camel", d.to_str().unwrap());
    args[9] = "0";
    fails_with(&telligram(&args), &["stage1.steps"]);
}

#[test]
fn control_flags_are_checked_by_name_and_saved_with_the_project() {
    let d = tmp("controls");
    for (flag, value) in [("--figure", "1.5"), ("--fill", "-0.2"), ("--weight", "NaN")] {
        let mut args = gen("camel", "camel", d.to_str().unwrap());
        args.extend([flag, value]);
        fails_with(&telligram(&args), &[flag, "must be between 0 and 1"]);
    }
    let mut args = gen("ox", "ox", d.to_str().unwrap());
    args.extend([
        "--stage1-only",
        "--figure",
        "1",
        "--fill",
        "0.2",
        "--weight",
        "1",
        "--variation",
        "5",
    ]);
    let out = telligram(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let p = telligram::Project::load(&d.join("project.json")).unwrap();
    assert_eq!(p.run.params.stage1.lambda_read, 0.0);
    assert_eq!(p.run.params.stage2.fill, 0.2);
    assert_eq!(p.run.seed, 5);
    let c = p.controls;
    assert_eq!((c.figure, c.fill, c.weight, c.variation), (1.0, 0.2, 1.0, 5));
    let mut args = gen("ox", "ox", d.to_str().unwrap());
    args.extend(["--seed", "1", "--variation", "2"]);
    fails_with(&telligram(&args), &["--variation", "--seed"]);
}

#[test]
fn a_preset_sets_the_controls_and_the_flags_override_it() {
    let d = tmp("preset");
    let mut args = gen("ox", "ox", d.to_str().unwrap());
    args.extend(["--preset", "bold"]);
    fails_with(
        &telligram(&args),
        &["\"bold\"", "Legible, Balanced, Figure first"],
    );
    let mut args = gen("ox", "ox", d.to_str().unwrap());
    args.extend(["--stage1-only", "--preset", "figure first", "--fill", "0.3"]);
    let out = telligram(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let p = telligram::Project::load(&d.join("project.json")).unwrap();
    let c = p.controls;
    assert_eq!((c.figure, c.fill, c.weight), (0.75, 0.3, 0.5));
    assert_eq!(p.run.params.stage1.lambda_read, 5.0);
}

#[test]
fn unwritable_out_dir_is_refused() {
    let d = tmp("unwritable");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let target = file.join("sub");
    fails_with(
        &telligram(&gen("camel", "camel", target.to_str().unwrap())),
        &["output folder"],
    );
}

#[test]
fn prompts_lists_and_suggests() {
    let out = telligram(&["prompts", "camel"]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.lines().any(|l| l == "camel"), "{s}");
    fails_with(&telligram(&["prompts", "zzzqqq"]), &["closest"]);
}

#[test]
fn prompts_and_generate_show_the_wordnet_walk() {
    let out = telligram(&["prompts", "cello"]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    let mut lines = s.lines();
    let first = lines.next().unwrap_or_default();
    assert!(first.starts_with("cello → violin (WordNet: sister term"), "{s}");
    assert_eq!(lines.next(), Some("violin"), "{s}");

    let d = tmp("wordnet");
    let mut args = gen("cello", "cello", d.to_str().unwrap());
    args.retain(|a| *a != "--quiet");
    args.push("--stage1-only");
    let out = telligram(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("prompt: cello → violin (WordNet: sister term"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn batch_shards_cover_every_job_once_and_resume() {
    let d = tmp("batch");
    std::fs::create_dir_all(&d).unwrap();
    let jobs = d.join("jobs.jsonl");
    let mut lines = String::new();
    for (i, (t, p)) in [
        ("cat", "cat"),
        ("dog", "dog"),
        ("bird", "bird"),
        ("fish", "fish"),
        ("tree", "tree"),
    ]
    .iter()
    .enumerate()
    {
        lines.push_str(&format!("{{\"text\": \"{t}\", \"prompt\": \"{p}\", \"seed\": {i}, \"params\": {{\"stage1\": {{\"steps\": 3}}, \"stage2\": {{\"output_size\": 128}}, \"export\": {{\"png_size\": 128}}}}}}\n"));
    }
    std::fs::write(&jobs, lines).unwrap();
    let out = d.join("out");
    let run = |shard: &str| {
        telligram(&[
            "batch",
            jobs.to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
            "--shard",
            shard,
        ])
    };
    let done_by = |o: &Output| -> Vec<usize> {
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .filter(|l| l.ends_with(") done"))
            .filter_map(|l| l.split("job ").nth(1)?.split(' ').next()?.parse().ok())
            .collect()
    };
    let a = run("0/2");
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = run("1/2");
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let (mut da, db) = (done_by(&a), done_by(&b));
    assert!(
        da.iter().all(|i| !db.contains(i)),
        "a job ran in both shards: {da:?} {db:?}"
    );
    da.extend(&db);
    da.sort();
    assert_eq!(da, [0, 1, 2, 3, 4]);
    for i in 0..5 {
        let f = out.join(format!("job-{i:05}"));
        for name in [
            "report.json",
            "project.json",
            "occupancy.png",
            "calligram.svg",
            "calligram.png",
        ] {
            assert!(f.join(name).is_file(), "{} missing", f.join(name).display());
        }
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 6, "{summary}");
    let again = run("0/2");
    assert!(again.status.success());
    assert!(done_by(&again).is_empty(), "finished jobs ran again");
    assert!(String::from_utf8_lossy(&again.stderr).contains("3 already finished"));
}

#[test]
fn realize_reads_a_project_and_refuses_corrupt_ones() {
    let d = tmp("realize");
    let mut args = gen("camel", "camel", d.to_str().unwrap());
    args.push("--stage1-only");
    let out = telligram(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!d.join("calligram.svg").exists());
    let project = d.join("project.json");
    let real = telligram(&["realize", project.to_str().unwrap(), "--quiet"]);
    assert!(real.status.success(), "{}", String::from_utf8_lossy(&real.stderr));
    assert!(d.join("calligram.svg").is_file() && d.join("letters").join("000_c.png").is_file());

    let corrupt = d.join("corrupt.json");
    std::fs::write(&corrupt, "{\"version\": 1, \"text\": ").unwrap();
    let before = std::fs::read(&corrupt).unwrap();
    fails_with(
        &telligram(&["realize", corrupt.to_str().unwrap()]),
        &["corrupt.json", "not a Telligram project"],
    );
    assert_eq!(
        std::fs::read(&corrupt).unwrap(),
        before,
        "the corrupt file was modified"
    );

    // A state whose letters do not match the text.
    let mut p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&project).unwrap()).unwrap();
    p["text"] = serde_json::Value::String("cat".into());
    let mismatched = d.join("mismatched.json");
    std::fs::write(&mismatched, serde_json::to_string(&p).unwrap()).unwrap();
    fails_with(
        &telligram(&["realize", mismatched.to_str().unwrap()]),
        &["does not match"],
    );
}

/// `realize` starts from the project's plain data: with the silhouette library
/// unavailable (`TELLIGRAM_LIBRARY` names a missing file) it still realises and
/// reports the IoU the project saved, while `generate`, which needs the
/// library, says which file it could not read.
#[test]
fn realize_never_reads_the_silhouette_library() {
    use telligram::LIBRARY_ENV;
    let d = tmp("no-library");
    let mut args = gen("ox", "ox", d.to_str().unwrap());
    args.push("--stage1-only");
    let out = telligram(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let project = d.join("project.json");
    let saved = telligram::ProjectFile::load(&project).unwrap();
    let iou = saved.iou.expect("generate saves the IoU it measured");
    let stage1: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    assert_eq!(stage1["iou_final"].as_f64(), Some(iou));

    let missing = d.join("no-such-library.json.gz");
    let env = [(LIBRARY_ENV, missing.as_path())];
    let real = telligram_with(&["realize", project.to_str().unwrap(), "--quiet"], &env);
    assert!(real.status.success(), "{}", String::from_utf8_lossy(&real.stderr));
    assert!(d.join("calligram.svg").is_file() && d.join("letters").join("000_o.png").is_file());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["realized"], true);
    assert_eq!(
        report["iou_final"].as_f64(),
        Some(iou),
        "the saved IoU is reported"
    );
    assert!(report["iou_initial"].is_null(), "{}", report["iou_initial"]);
    // realize writes no project: its input keeps the IoU of its state.
    let again = telligram::ProjectFile::load(&project).unwrap();
    assert_eq!((again.iou, again.project.state), (Some(iou), saved.project.state));

    let elsewhere = tmp("no-library-generate");
    fails_with(
        &telligram_with(&gen("ox", "ox", elsewhere.to_str().unwrap()), &env),
        &[
            "cannot read the silhouette library",
            "no-such-library.json.gz",
            LIBRARY_ENV,
        ],
    );
}

#[test]
fn oversized_outputs_are_refused_with_the_limit() {
    let d = tmp("big");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("big.toml");
    std::fs::write(&p, "[stage2]\noutput_size = 100000\n").unwrap();
    let mut args = gen("camel", "camel", d.to_str().unwrap());
    args.extend(["--params", p.to_str().unwrap()]);
    fails_with(&telligram(&args), &["stage2.output_size", "8192"]);
}

/// Every file in `dir` and below, relative, sorted.
fn files_in(dir: &std::path::Path) -> Vec<String> {
    fn walk(root: &std::path::Path, d: &std::path::Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Issue 20, case 1: `realize` writes no file the user did not name. Its
/// input stays byte for byte (a version 1 project is not upgraded in place),
/// and a folder holding another project is refused rather than overwritten.
#[test]
fn realize_never_writes_a_project_file() {
    let d = tmp("realize-writes");
    let (a, b) = (d.join("a"), d.join("b"));
    for (dir, text) in [(&a, "ox"), (&b, "cat")] {
        let mut args = gen(text, text, dir.to_str().unwrap());
        args.push("--stage1-only");
        let out = telligram(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    // A version 1 project, realised in its own folder.
    let y = d.join("y");
    std::fs::create_dir_all(&y).unwrap();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("project.json")).unwrap()).unwrap();
    v["version"] = 1.into();
    v.as_object_mut().unwrap().remove("silhouette");
    v["prompt"] = "ox".into();
    let v1 = serde_json::to_string(&v).unwrap();
    std::fs::write(y.join("project.json"), &v1).unwrap();
    let out = telligram(&["realize", y.join("project.json").to_str().unwrap(), "--quiet"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(y.join("project.json")).unwrap(),
        v1,
        "realize rewrote its input"
    );
    assert!(y.join("calligram.svg").is_file() && y.join("report.json").is_file());

    // X holds a's project; realising b's copy beside it must not replace it.
    let x = d.join("x");
    std::fs::create_dir_all(&x).unwrap();
    std::fs::copy(a.join("project.json"), x.join("project.json")).unwrap();
    std::fs::copy(b.join("project.json"), x.join("variant.json")).unwrap();
    let before = files_in(&x);
    let a_bytes = std::fs::read(x.join("project.json")).unwrap();
    fails_with(
        &telligram(&["realize", x.join("variant.json").to_str().unwrap(), "--quiet"]),
        &["project.json", "another project", "--out-dir"],
    );
    assert_eq!(std::fs::read(x.join("project.json")).unwrap(), a_bytes);
    assert_eq!(files_in(&x), before, "a refused realize wrote something");
    // Into a folder of its own it realises, and writes no project there.
    let z = d.join("z");
    let out = telligram(&[
        "realize",
        x.join("variant.json").to_str().unwrap(),
        "--out-dir",
        z.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(z.join("calligram.svg").is_file() && !z.join("project.json").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 20, case 2: two jobs of one batch file that would share a folder are
/// refused before any work, naming both lines.
#[test]
fn batch_folder_clashes_are_refused_up_front() {
    let d = tmp("batch-clash");
    std::fs::create_dir_all(&d).unwrap();
    let line = |name: &str| {
        let name = if name.is_empty() {
            String::new()
        } else {
            format!(", \"name\": \"{name}\"")
        };
        format!(
            "{{\"text\": \"ox\", \"prompt\": \"ox\", \"params\": {{\"stage1\": {{\"steps\": 2}}}}{name}}}\n"
        )
    };
    for (file, lines, needles) in [
        (
            "same.jsonl",
            [line("same"), line("other"), line("same")],
            ["lines 1 and 3", "\"same\""],
        ),
        (
            "default.jsonl",
            [line("job-00001"), line(""), line("x")],
            ["lines 1 and 2", "\"job-00001\""],
        ),
        (
            "case.jsonl",
            [line("Fox"), line("fox"), line("x")],
            ["lines 1 and 2", "\"fox\""],
        ),
    ] {
        let jobs = d.join(file);
        std::fs::write(&jobs, lines.concat()).unwrap();
        let out = d.join(format!("out-{file}"));
        fails_with(
            &telligram(&[
                "batch",
                jobs.to_str().unwrap(),
                "--out-dir",
                out.to_str().unwrap(),
            ]),
            &needles,
        );
        assert!(!out.exists(), "work started before the clash was found");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 20, case 3: a rerun into a used folder leaves nothing of the
/// previous run — a shorter word's crops alone in `letters/`, no calligram
/// beside a Stage 1-only rerun — and no staging folder.
#[test]
fn a_rerun_leaves_nothing_of_the_previous_run() {
    let d = tmp("rerun");
    let dir = d.to_str().unwrap();
    let out = telligram(&gen("camels", "camel", dir));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::write(d.join("notes.txt"), "mine").unwrap();
    let out = telligram(&gen("ox", "ox", dir));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        files_in(&d),
        [
            "calligram.png",
            "calligram.svg",
            "letters/000_o.png",
            "letters/001_x.png",
            "notes.txt",
            "occupancy.png",
            "project.json",
            "report.json"
        ]
    );
    let mut args = gen("ox", "ox", dir);
    args.push("--stage1-only");
    let out = telligram(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        files_in(&d),
        ["notes.txt", "occupancy.png", "project.json", "report.json"]
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A PNG of `w`×`h` 1-bit pixels, all black, written by hand (a few KB for
/// any size: the rows compress to nothing).
fn one_bit_png(w: u32, h: u32) -> Vec<u8> {
    use std::io::Write;
    let chunk = |out: &mut Vec<u8>, kind: &[u8], data: &[u8]| {
        out.extend((data.len() as u32).to_be_bytes());
        let mut crc = flate2::Crc::new();
        crc.update(kind);
        crc.update(data);
        out.extend(kind);
        out.extend(data);
        out.extend(crc.sum().to_be_bytes());
    };
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
    let row = vec![0u8; 1 + w.div_ceil(8) as usize];
    for _ in 0..h {
        z.write_all(&row).unwrap();
    }
    let idat = z.finish().unwrap();
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([1, 0, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &idat);
    chunk(&mut out, b"IEND", &[]);
    out
}

/// Issue 20, case 6: small or endless inputs that ask for unbounded work are
/// refused quickly, by name: a long list of radii, a PNG that decodes to
/// 400 megapixels, an SVG of 200,000 circles, an endless file as params,
/// silhouette, project or library, a 10,000-character prompt and a saved
/// pose of scale 1e19.
#[test]
fn inputs_that_ask_for_unbounded_work_are_refused_quickly() {
    use telligram::LIBRARY_ENV;
    let d = tmp("unbounded");
    std::fs::create_dir_all(&d).unwrap();
    let out_dir = d.join("out");
    let o = out_dir.to_str().unwrap();
    let quick = |args: &[&str], env: &[(&str, &std::path::Path)], needles: &[&str]| {
        let start = std::time::Instant::now();
        let out = telligram_with(args, env);
        let took = start.elapsed();
        fails_with(&out, needles);
        assert!(took.as_secs_f64() < 10.0, "{args:?} took {took:?}");
    };
    let radii = d.join("radii.toml");
    let list = vec!["1.0"; 5000].join(", ");
    std::fs::write(&radii, format!("[stage2]\nradius_factors = [{list}]\n")).unwrap();
    let mut args = gen("ox", "ox", o);
    args.extend(["--params", radii.to_str().unwrap()]);
    quick(
        &args,
        &[],
        &["stage2.radius_factors", "5000 entries", "limit of 16"],
    );

    let png = d.join("huge.png");
    std::fs::write(&png, one_bit_png(20000, 20000)).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() < 1 << 20);
    let svg = d.join("many.svg");
    let mut text = String::from(r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 1000">"#);
    for i in 0..200_000 {
        text.push_str(&format!(r#"<circle cx="{}" cy="{}" r="2"/>"#, i % 1000, i / 200));
    }
    text.push_str("</svg>");
    std::fs::write(&svg, text).unwrap();
    let with_silhouette = |file: &'static str| -> Vec<&str> {
        vec![
            "generate",
            "--text",
            "ox",
            "--silhouette",
            file,
            "--out-dir",
            o,
            "--quiet",
            "--steps",
            "2",
        ]
    };
    let (png, svg) = (png.to_string_lossy(), svg.to_string_lossy());
    let (png, svg): (&'static str, &'static str) = (png.into_owned().leak(), svg.into_owned().leak());
    quick(&with_silhouette(png), &[], &["20000×20000", "megapixels"]);
    quick(&with_silhouette(svg), &[], &["elements", "limit of 20000"]);
    quick(&with_silhouette("/dev/zero"), &[], &["/dev/zero", "larger than"]);

    let mut args = gen("ox", "ox", o);
    args.extend(["--params", "/dev/zero"]);
    quick(&args, &[], &["/dev/zero", "larger than"]);
    quick(
        &["realize", "/dev/zero", "--out-dir", o],
        &[],
        &["/dev/zero", "larger than"],
    );
    let zero = std::path::Path::new("/dev/zero");
    quick(
        &gen("ox", "ox", o),
        &[(LIBRARY_ENV, zero)],
        &["/dev/zero", LIBRARY_ENV, "larger than"],
    );

    let long = "camel ".repeat(1700);
    quick(
        &gen("ox", &long, o),
        &[],
        &["prompt has", "characters, more than the limit of 200"],
    );

    let mut args = gen("ox", "ox", o);
    args.push("--stage1-only");
    assert!(telligram(&args).status.success());
    let mut p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("project.json")).unwrap()).unwrap();
    p["state"]["particles"][0]["letters"][0]["pose"]["sx"] = 1e19.into();
    let big = d.join("big-pose.json");
    std::fs::write(&big, serde_json::to_string(&p).unwrap()).unwrap();
    let elsewhere = d.join("elsewhere");
    quick(
        &[
            "realize",
            big.to_str().unwrap(),
            "--out-dir",
            elsewhere.to_str().unwrap(),
        ],
        &[],
        &["pose out of bounds", "sx and sy"],
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 20, case 5: params within their ranges that need more memory than
/// is free are refused before the work, with a message naming what to lower
/// (the memory free set by `TELLIGRAM_MEMORY_BUDGET`, as on a small machine),
/// never a panic inside libtorch or an abort.
#[test]
fn runs_larger_than_the_memory_free_are_refused_up_front() {
    use telligram::BUDGET_ENV;
    let d = tmp("budget");
    std::fs::create_dir_all(&d).unwrap();
    let o = d.join("out");
    let prior = d.join("prior.toml");
    std::fs::write(
        &prior,
        "[prior]\naugmentations = 256\nmax_silhouettes = 256\n[stage1]\nresolution = 512\n",
    )
    .unwrap();
    let big = d.join("big.toml");
    std::fs::write(&big, "[stage2]\noutput_size = 8192\n").unwrap();
    let small = std::path::Path::new("2G");
    for (params, needles) in [
        (&prior, ["prior.augmentations", "the prior's silhouettes"]),
        (&big, ["stage2.output_size", "Stage 2 and its files"]),
    ] {
        let mut args = gen("camel", "camel", o.to_str().unwrap());
        args.extend(["--params", params.to_str().unwrap()]);
        let start = std::time::Instant::now();
        let out = telligram_with(&args, &[(BUDGET_ENV, small)]);
        fails_with(&out, &needles);
        fails_with(
            &out,
            &["not enough memory", "is free (TELLIGRAM_MEMORY_BUDGET=2G)"],
        );
        assert!(
            start.elapsed().as_secs() < 10,
            "refused only after {:?}",
            start.elapsed()
        );
        assert!(!o.join("report.json").exists());
    }
    // realize checks Stage 2 too, from a saved state.
    let mut args = gen("ox", "ox", o.to_str().unwrap());
    args.push("--stage1-only");
    assert!(telligram(&args).status.success());
    let mut p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("project.json")).unwrap()).unwrap();
    p["params"]["stage2"]["output_size"] = 8192.into();
    let project = d.join("big-output.json");
    std::fs::write(&project, serde_json::to_string(&p).unwrap()).unwrap();
    let elsewhere = d.join("realized");
    fails_with(
        &telligram_with(
            &[
                "realize",
                project.to_str().unwrap(),
                "--out-dir",
                elsewhere.to_str().unwrap(),
            ],
            &[(BUDGET_ENV, small)],
        ),
        &["not enough memory", "stage2.output_size"],
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// The fuzz harness's short run (README, "Fuzzing" for the long one): every
/// loader a user's file reaches, 150 mutated inputs each, no panic, none
/// slower than 5 s.
#[test]
fn fuzzed_inputs_never_panic_or_hang() {
    let out = telligram(&["fuzz", "--cases", "150", "--seed", "3"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for loader in ["project", "params", "batch", "manifest", "silhouette"] {
        assert!(
            stdout.contains(&format!("{loader:<10} 150 cases")),
            "{loader} did not run: {stdout}"
        );
    }
    assert!(stdout.contains("0 panics, 0 cases over 5000 ms"), "{stdout}");
}

/// Fonts as a user names them: a shipped one runs; a corrupt file, a missing
/// font and a character the font lacks each get a message naming the font
/// (and the character), and a project whose font is not on this machine says
/// which font it wants.
#[test]
fn fonts_are_named_in_every_message() {
    let d = tmp("fonts");
    let out_dir = d.join("out");
    let mut args = gen("Camel", "camel", out_dir.to_str().unwrap());
    args.extend(["--font", "DejaVu Sans"]);
    let ok = telligram(&args);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let project: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("project.json")).unwrap()).unwrap();
    assert_eq!(
        project["params"]["layout"]["font"], "DejaVu Sans",
        "the project records the font"
    );

    std::fs::create_dir_all(&d).unwrap();
    let corrupt = d.join("broken.ttf");
    std::fs::write(&corrupt, b"not a font at all").unwrap();
    let mut args = gen("camel", "camel", out_dir.to_str().unwrap());
    args.extend(["--font", corrupt.to_str().unwrap()]);
    fails_with(&telligram(&args), &["broken.ttf", "not a font file"]);

    let mut args = gen("camel", "camel", out_dir.to_str().unwrap());
    args.extend(["--font", "No Such Family Anywhere"]);
    fails_with(
        &telligram(&args),
        &["No Such Family Anywhere", "no such font is installed"],
    );

    let mut args = gen("camel☃", "camel", out_dir.to_str().unwrap());
    args.extend(["--font", "Liberation Serif"]);
    fails_with(&telligram(&args), &["Liberation Serif", "'☃'", "U+2603"]);

    // The project moved to a machine without its font.
    let mut p = project.clone();
    p["params"]["layout"]["font"] = serde_json::Value::String("/nowhere/Gone.otf".into());
    let moved = d.join("moved.json");
    std::fs::write(&moved, serde_json::to_string(&p).unwrap()).unwrap();
    let params = d.join("params.json");
    std::fs::write(&params, serde_json::to_string(&p["params"]).unwrap()).unwrap();
    let mut args = gen("camel", "camel", out_dir.to_str().unwrap());
    args.extend(["--params", params.to_str().unwrap()]);
    fails_with(&telligram(&args), &["Gone.otf", "cannot read the file"]);
    // Its Stage 1 state was formed on that font's skeletons: realising it
    // needs the font, and says which.
    fails_with(
        &telligram(&[
            "realize",
            moved.to_str().unwrap(),
            "--out-dir",
            d.join("re").to_str().unwrap(),
            "--quiet",
        ]),
        &["Gone.otf", "cannot read the file"],
    );
}

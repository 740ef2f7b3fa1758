//! The neural prior plug-in on CPU with no download: a tiny randomly
//! initialised UNet with DeepFloyd IF stage I's interface, exported by
//! `scripts/export_prior.py tiny` (its own virtual environment: torch 2.13.0,
//! diffusers). Parity with Python, Stage 1 with it, and manifests that lie.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex, OnceLock};

use tch::{CModule, Device, Kind, Tensor};
use telligram::{
    alpha_bar, annealed_t, Condition, Params, Pipeline, Run, ScorePrior, Stage1, TorchScriptPrior,
};

/// The parity tolerance, absolute: the same libtorch runs the same graph in
/// Python and here, so outputs agree to float rounding. Measured on the build
/// machine: module outputs (up to 4.3 in size) within 4.8e-6; the prior's x0
/// within 2.7e-5 (guidance 7.5 amplifies rounding). 1e-4 leaves room for
/// another CPU's kernels.
const PARITY_TOL: f64 = 1e-4;

#[path = "../support/tiny_prior.rs"]
mod support;

/// The tiny prior, exported once per test binary.
pub fn tiny_prior() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tiny-prior");
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/export_prior.py");
        support::export_tiny_prior(&script, &dir);
        dir
    })
}

fn parity() -> (Vec<(String, Tensor)>, serde_json::Value) {
    let dir = tiny_prior();
    let tensors = Tensor::read_safetensors(dir.join("parity.safetensors")).unwrap();
    let cases = serde_json::from_str(&std::fs::read_to_string(dir.join("parity.json")).unwrap()).unwrap();
    (tensors, cases)
}

fn get<'a>(t: &'a [(String, Tensor)], name: &str) -> &'a Tensor {
    &t.iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

fn max_abs(a: &Tensor, b: &Tensor) -> f64 {
    assert_eq!(a.size(), b.size());
    (a - b).abs().max().double_value(&[])
}

fn cond(prompt: &str, g: f64) -> Condition {
    Condition {
        prompt: prompt.into(),
        guidance_scale: g,
    }
}

/// A copy of the tiny prior to spoil.
fn copy_prior(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("telligram-prior-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for e in std::fs::read_dir(tiny_prior()).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
    }
    d
}

fn edit_manifest(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
    let p = dir.join("manifest.json");
    let mut m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    f(&mut m);
    std::fs::write(&p, serde_json::to_string(&m).unwrap()).unwrap();
}

fn load_err(dir: &Path, c: &Condition) -> String {
    match TorchScriptPrior::load(dir, 96, Device::Cpu, c) {
        Ok(_) => panic!("{} loaded", dir.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_module_gives_in_rust_what_it_gives_in_python() {
    let (t, _) = parity();
    let m = CModule::load(tiny_prior().join("unet.pt")).unwrap();
    let out = tch::no_grad(|| {
        m.forward_ts(&[
            get(&t, "module.sample"),
            get(&t, "module.timestep"),
            get(&t, "module.text"),
        ])
    })
    .unwrap();
    let want = get(&t, "module.out");
    let d = max_abs(&out, want);
    let scale = want.abs().max().double_value(&[]);
    println!("module: max |Rust − Python| = {d:.2e} (outputs up to {scale:.2})");
    assert!(scale > 0.1, "the tiny model's output is degenerate");
    assert!(d <= PARITY_TOL, "{d}");
}

#[test]
fn the_priors_x0_matches_the_python_mapping() {
    // Grey ↔ channels, resolution, ink, ᾱ → fractional timestep, guidance, ε → x0, clipping.
    let (t, cases) = parity();
    for case in cases["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let x_t = get(&t, &format!("{name}.x_t"));
        let res = x_t.size()[2] as usize;
        let c = cond(
            case["prompt"].as_str().unwrap(),
            case["guidance_scale"].as_f64().unwrap(),
        );
        let prior = TorchScriptPrior::load(tiny_prior(), res, Device::Cpu, &c).unwrap();
        let x0 = prior
            .predict_x0(x_t, case["alpha_bar"].as_f64().unwrap(), &c)
            .unwrap();
        let d = max_abs(&x0, get(&t, &format!("{name}.x0")));
        println!("{name} ({res}px, g {}): max |Δx0| = {d:.2e}", c.guidance_scale);
        assert!(d <= PARITY_TOL, "{name}: {d}");
    }
}

#[test]
fn guidance_follows_the_classifier_free_formula() {
    // x0 clipping is not linear; without it ε(g) = ε(0) + g (ε(1) − ε(0)).
    let dir = copy_prior("noclip");
    edit_manifest(&dir, |m| m["clip_sample"] = false.into());
    let x_t = Tensor::randn([2, 1, 32, 32], (Kind::Float, Device::Cpu));
    let ab = 0.4;
    let eps = |g: f64| {
        let c = cond("camel", g);
        let p = TorchScriptPrior::load(&dir, 32, Device::Cpu, &c).unwrap();
        p.predict_eps(&x_t, ab, &c).unwrap()
    };
    let (e0, e1, e75) = (eps(0.0), eps(1.0), eps(7.5));
    let want = &e0 + (&e1 - &e0) * 7.5;
    let d = max_abs(&e75, &want);
    let spread = max_abs(&e1, &e0);
    println!("guidance: |ε(7.5) − formula| = {d:.2e}, |ε(1) − ε(0)| = {spread:.2}");
    assert!(spread > 1e-2, "the prompt changes nothing");
    assert!(d <= 1e-3 * (1.0 + spread * 7.5), "{d}");
}

/// What a recording prior saw: each query's ᾱ and condition.
type Seen = Arc<Mutex<Vec<(f64, Condition)>>>;

/// Delegates to a prior and records each query's noise level and condition.
struct Recording {
    inner: Box<dyn ScorePrior>,
    seen: Seen,
}

impl ScorePrior for Recording {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn resolution(&self) -> usize {
        self.inner.resolution()
    }
    fn predict_x0(&self, x_t: &Tensor, ab: f64, c: &Condition) -> telligram::Result<Tensor> {
        self.seen.lock().unwrap().push((ab, c.clone()));
        self.inner.predict_x0(x_t, ab, c)
    }
}

fn tiny_params(steps: usize, guidance: f64) -> Params {
    let mut p = Params::default();
    p.prior.model = telligram::PriorChoice::TorchScript(tiny_prior().to_path_buf());
    p.prior.guidance_scale = guidance;
    p.stage1.steps = steps;
    p.stage1.resolution = 64;
    p.stage1.border_band = 4;
    p
}

fn stage1_with(steps: usize, guidance: f64) -> (Stage1, Seen) {
    let params = tiny_params(steps, guidance);
    let c = cond("merlion", guidance);
    let inner = TorchScriptPrior::load(tiny_prior(), 64, Device::Cpu, &c).unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let prior = Recording {
        inner: Box::new(inner),
        seen: seen.clone(),
    };
    let s1 = Stage1::new(
        Run::new("MER", "merlion", 3, params),
        Box::new(prior),
        Device::Cpu,
    )
    .unwrap();
    (s1, seen)
}

#[test]
fn stage1_runs_with_the_tiny_prior_on_its_schedule_and_guidance() {
    let steps = 30;
    let (mut s1, seen) = stage1_with(steps, 7.5);
    let start = s1.snapshot();
    while !s1.is_done() {
        s1.step().unwrap();
        let l = s1.snapshot().losses;
        assert!(l.total.is_finite() && l.vsd.is_finite(), "{l:?}");
    }
    let end = s1.snapshot();
    assert_eq!(end.iteration, steps);
    let moved: f32 = start.particles[0]
        .letters
        .iter()
        .zip(&end.particles[0].letters)
        .flat_map(|(a, b)| a.joints.iter().zip(&b.joints))
        .map(|(a, b)| (a[0] - b[0]).abs() + (a[1] - b[1]).abs())
        .sum();
    assert!(moved > 1e-3, "the letters did not move ({moved})");
    assert!(end.particles[0]
        .letters
        .iter()
        .flat_map(|l| &l.joints)
        .all(|j| j[0].is_finite() && j[1].is_finite()));
    // One query before the first iteration (the figure the start is laid
    // out in, at t 0.4), one per iteration at the annealed noise level, with
    // the run's prompt and guidance, and one more where the explored starts
    // end (the choice of the start, at the final level ᾱ(t_min)).
    let seen = seen.lock().unwrap();
    assert_eq!(seen.len(), steps + 2);
    assert!(
        (seen[0].0 - alpha_bar(0.4)).abs() < 1e-12,
        "the start's query: ᾱ {}",
        seen[0].0
    );
    assert_eq!(seen[0].1, cond("merlion", 7.5));
    let p = s1.params().stage1.clone();
    let end_of_starts = (p.start_fraction * steps as f64).round() as usize;
    for (i, (ab, c)) in seen[1..].iter().enumerate() {
        let want = match i.cmp(&end_of_starts) {
            std::cmp::Ordering::Less => alpha_bar(annealed_t(i, steps, p.t_max, p.t_min)),
            std::cmp::Ordering::Equal => alpha_bar(p.t_min),
            std::cmp::Ordering::Greater => alpha_bar(annealed_t(i - 1, steps, p.t_max, p.t_min)),
        };
        assert!((ab - want).abs() < 1e-12, "query {i}: ᾱ {ab} vs {want}");
        assert_eq!(c, &cond("merlion", 7.5));
    }
    assert!(seen.last().unwrap().0 > seen[1].0, "noise does not anneal");
    // Guidance changes the run: the same seed without it ends elsewhere.
    let (mut plain, _) = stage1_with(steps, 1.0);
    while !plain.is_done() {
        plain.step().unwrap();
    }
    assert_ne!(
        plain.state().particles[0].letters[0].pose,
        s1.state().particles[0].letters[0].pose
    );
}

#[test]
fn a_pipeline_with_the_neural_prior_takes_a_prompt_the_library_lacks() {
    let mut p = tiny_params(5, 7.5);
    p.stage1.resolution = 96;
    p.stage1.border_band = 8;
    let mut pipe = Pipeline::from_run(Run::new("MERLION", "merlion", 0, p)).unwrap();
    assert!(pipe.source.is_none() && pipe.best_iou(&[0.0; 96 * 96]).is_none());
    assert!(pipe.stage1.prior_name().starts_with("torchscript"));
    pipe.stage1.step().unwrap();
    // A library prompt keeps its silhouettes for IoU.
    let mut p = tiny_params(5, 7.5);
    p.stage1.resolution = 96;
    p.stage1.border_band = 8;
    let pipe = Pipeline::from_run(Run::new("CAT", "cat", 0, p)).unwrap();
    assert!(pipe.source.is_some() && pipe.best_iou(&[0.0; 96 * 96]).is_some());
}

#[test]
fn a_prompt_without_an_embedding_names_the_command_that_adds_it() {
    let e = load_err(tiny_prior(), &cond("cello", 7.5));
    assert!(
        e.contains("\"cello\"") && e.contains("scripts/export_prior.py embed"),
        "{e}"
    );
    assert!(e.contains("camel"), "lists what it has: {e}");
    // The command it names adds the prompt.
    let dir = copy_prior("embed");
    let status = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/export_prior.py"))
        .args(["embed", dir.to_str().unwrap(), "--prompt", "cello"])
        .status()
        .unwrap();
    assert!(status.success());
    let p = TorchScriptPrior::load(&dir, 96, Device::Cpu, &cond("cello", 7.5)).unwrap();
    assert_eq!(p.prompts(), ["camel", "cat", "cello", "merlion"]);
    // The empty prompt is only needed with guidance.
    let dir = copy_prior("nounc");
    edit_manifest(&dir, |m| {
        m["condition"]["prompts"].as_object_mut().unwrap().remove("");
    });
    TorchScriptPrior::load(&dir, 96, Device::Cpu, &cond("camel", 1.0)).unwrap();
    let e = load_err(&dir, &cond("camel", 7.5));
    assert!(e.contains("empty prompt") && e.contains("guidance_scale"), "{e}");
    // Listed in the manifest but missing from the file.
    let dir = copy_prior("lost");
    edit_manifest(&dir, |m| m["condition"]["prompts"]["dog"] = "prompt:dog".into());
    let e = load_err(&dir, &cond("camel", 7.5));
    assert!(e.contains("\"dog\"") && e.contains("does not hold"), "{e}");
}

#[test]
fn manifests_that_lie_are_clear_errors() {
    let c = cond("camel", 7.5);
    type Case = (&'static str, fn(&mut serde_json::Value), &'static [&'static str]);
    let cases: [Case; 5] = [
        (
            "res",
            |m| m["resolution"] = 64.into(),
            &["resolution 64", "exported with 32"],
        ),
        (
            "chan",
            |m| m["channels"] = 1.into(),
            &["channels 1", "exported with 3"],
        ),
        (
            "tok",
            |m| m["condition"]["tokens"] = 77.into(),
            &["manifest.json says [77, 24]"],
        ),
        (
            "pred",
            |m| m["prediction"] = "noise".into(),
            &["manifest.json is not valid", "prediction"],
        ),
        (
            "alpha",
            |m| m["alphas_cumprod"] = serde_json::json!([0.5, 0.9]),
            &["decrease"],
        ),
    ];
    for (name, edit, needles) in cases {
        let dir = copy_prior(name);
        edit_manifest(&dir, edit);
        let e = load_err(&dir, &c);
        for n in needles {
            assert!(e.contains(n), "{name}: {e:?} lacks {n:?}");
        }
    }
    let dir = copy_prior("corrupt");
    std::fs::write(dir.join("unet.pt"), b"not a zip archive").unwrap();
    let e = load_err(&dir, &c);
    assert!(
        e.contains("is not a TorchScript module") && e.contains("export_prior.py"),
        "{e}"
    );
    let dir = copy_prior("emb");
    std::fs::write(dir.join("embeddings.safetensors"), b"\x10\x00").unwrap();
    assert!(load_err(&dir, &c).contains("cannot read the text embeddings"));
    let dir = copy_prior("json");
    std::fs::write(dir.join("manifest.json"), b"{ nope").unwrap();
    assert!(load_err(&dir, &c).contains("manifest.json is not valid"));
    let e = load_err(Path::new("/nonexistent/prior"), &c);
    assert!(
        e.contains("manifest.json") && e.contains("export_prior.py"),
        "{e}"
    );
}

fn telligram(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_telligram"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_cli_runs_the_neural_prior_and_refuses_a_missing_gpu_clearly() {
    let out_dir = std::env::temp_dir().join(format!("telligram-neural-{}", std::process::id()));
    let prior = format!("torchscript:{}", tiny_prior().display());
    let od = out_dir.to_str().unwrap();
    let out = telligram(&[
        "generate",
        "--text",
        "MERLION",
        "--prompt",
        "merlion",
        "--prior",
        &prior,
        "--steps",
        "20",
        "--out-dir",
        od,
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("report.json")).unwrap()).unwrap();
    assert!(
        report["prior"].as_str().unwrap().starts_with("torchscript"),
        "{report}"
    );
    assert!(
        report["iou_final"].is_null(),
        "no library silhouette to measure against"
    );
    assert!(out_dir.join("calligram.svg").is_file());
    let out = telligram(&["prompts", "--prior", &prior]);
    assert_eq!(String::from_utf8_lossy(&out.stdout), "camel\ncat\nmerlion\n");
    // Each refusal is one clear line and a failure status, never a panic.
    let fails_with = |args: &[&str], needle: &str| {
        let mut all = vec!["generate", "--text", "CAT", "--out-dir", od];
        all.extend_from_slice(args);
        let e = telligram(&all);
        let err = String::from_utf8_lossy(&e.stderr);
        assert!(
            !e.status.success() && err.contains(needle) && !err.contains("panicked"),
            "{err}"
        );
    };
    fails_with(&["--prompt", "dog", "--prior", &prior], "export_prior.py embed");
    if !tch::Cuda::is_available() {
        fails_with(&["--prompt", "cat", "--device", "cuda:0"], "no CUDA GPU");
    }
    fails_with(&["--prompt", "cat", "--device", "tpu"], "stage1.device");
}

#[test]
fn the_diffusers_export_runs_offline_on_a_tiny_pipeline_folder() {
    // The DeepFloyd IF path (from_pretrained unet/ and scheduler/, T5 embeddings of
    // the prompts, tracing) on a random pipeline folder in IF's layout.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/export_prior.py");
    let tmp = std::env::temp_dir().join(format!("telligram-pipeline-{}", std::process::id()));
    let (pipe, prior) = (tmp.join("pipeline"), tmp.join("prior"));
    let run = |args: &[&std::ffi::OsStr]| {
        let ok = Command::new("python3")
            .arg(&script)
            .args(args)
            .status()
            .unwrap()
            .success();
        assert!(ok, "export_prior.py {args:?} failed");
    };
    run(&["tiny-pipeline".as_ref(), pipe.as_os_str()]);
    run(&[
        "diffusers".as_ref(),
        pipe.as_os_str(),
        prior.as_os_str(),
        "--prompt".as_ref(),
        "camel".as_ref(),
        "--tokens".as_ref(),
        "24".as_ref(),
    ]);
    let c = cond("camel", 7.5);
    let p = TorchScriptPrior::load(&prior, 48, Device::Cpu, &c).unwrap();
    let m = p.manifest();
    assert_eq!((m.resolution, m.channels, m.out_channels), (32, 3, 6));
    assert_eq!(m.alphas_cumprod.len(), 1000);
    assert_eq!(p.prompts(), ["camel"]);
    let x_t = Tensor::randn([1, 1, 48, 48], (Kind::Float, Device::Cpu));
    let x0 = p.predict_x0(&x_t, 0.5, &c).unwrap();
    assert_eq!(x0.size(), [1, 1, 48, 48]);
    assert!(x0.isfinite().all().int64_value(&[]) == 1);
    // The T5 encoder words the prompt: two prompts get two embeddings.
    run(&[
        "embed".as_ref(),
        prior.as_os_str(),
        "--prompt".as_ref(),
        "cello".as_ref(),
    ]);
    let p = TorchScriptPrior::load(&prior, 48, Device::Cpu, &cond("cello", 7.5)).unwrap();
    let a = p.predict_x0(&x_t, 0.5, &cond("cello", 1.0)).unwrap();
    let b = p.predict_x0(&x_t, 0.5, &cond("camel", 1.0)).unwrap();
    assert!(max_abs(&a, &b) > 1e-4, "the prompts' embeddings are the same");
    let _ = std::fs::remove_dir_all(&tmp);
}

/// Issue 20, case 7: every file a prior's manifest names stays in its folder
/// — a module or embeddings reached with `..`, an absolute path or a
/// symbolic link that leads out are refused by name, though the file they
/// reach is a good one.
#[test]
fn a_prior_folder_cannot_point_outside_itself() {
    let c = cond("camel", 7.5);
    let elsewhere = copy_prior("elsewhere");
    let abs_module = elsewhere.join("unet.pt").to_string_lossy().into_owned();
    let up_module = format!("../{}/unet.pt", elsewhere.file_name().unwrap().to_string_lossy());
    let up_file = format!(
        "../{}/embeddings.safetensors",
        elsewhere.file_name().unwrap().to_string_lossy()
    );
    let cases: [(&str, &str, String, &str); 3] = [
        ("up", "module", up_module, "\"..\""),
        ("abs", "module", abs_module, "absolute"),
        ("upfile", "file", up_file, "\"..\""),
    ];
    for (name, key, value, needle) in cases {
        let dir = copy_prior(name);
        edit_manifest(&dir, |m| {
            if key == "module" {
                m["module"] = value.clone().into();
            } else {
                m["condition"]["file"] = value.clone().into();
            }
        });
        let e = load_err(&dir, &c);
        assert!(
            e.contains(needle) && e.contains("inside the folder"),
            "{name}: {e}"
        );
    }
    #[cfg(unix)]
    {
        let dir = copy_prior("link");
        std::fs::remove_file(dir.join("unet.pt")).unwrap();
        std::os::unix::fs::symlink(elsewhere.join("unet.pt"), dir.join("unet.pt")).unwrap();
        let e = load_err(&dir, &c);
        assert!(e.contains("outside the folder"), "{e}");
    }
    // The untouched copy still loads.
    assert!(TorchScriptPrior::load(&elsewhere, 96, Device::Cpu, &c).is_ok());
}

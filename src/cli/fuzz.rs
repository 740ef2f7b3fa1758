//! `telligram fuzz`: mutated inputs thrown at every loader a user's file
//! reaches — project, params (TOML and JSON), batch lines, a prior's
//! manifest, silhouette files (SVG and PNG) — on stable Rust, in process.
//! Each loader starts from valid files and runs `--cases` inputs, each 1 to
//! 4 mutations away from one (bit flips, cut, repeated and swapped ranges,
//! tokens replaced by hostile values: huge, negative, NaN, wrong types, `..`
//! paths). A case may be refused or accepted; it must not panic, and must
//! not take longer than `--max-case-ms`. Every panic or slow case is written
//! to `--save` to replay. Deterministic from `--seed`.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use telligram::{Library, Params, Project, ProjectFile, Run, Silhouette, SilhouetteSource};

#[derive(clap::Args)]
pub struct FuzzArgs {
    /// Cases per loader.
    #[arg(long, default_value_t = 1000)]
    pub cases: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Only these loaders (project, params, batch, manifest, silhouette).
    #[arg(long)]
    pub loader: Vec<String>,
    /// A case slower than this is a failure (a hang).
    #[arg(long, default_value_t = 5000)]
    pub max_case_ms: u64,
    /// Where to write the inputs that panicked or were too slow.
    #[arg(long)]
    pub save: Option<PathBuf>,
}

/// xorshift64*: small, deterministic, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

/// Values a hostile file puts where a number, string or list was.
const HOSTILE: [&str; 24] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e19",
    "1e30",
    "NaN",
    "nan",
    "inf",
    "18446744073709551615",
    "4294967296",
    "65536",
    "8192",
    "1e-300",
    "\"\"",
    "\"../../x\"",
    "\"/etc/passwd\"",
    "null",
    "[]",
    "{}",
    "true",
    "[1e300, -5, 0]",
    "\"\\u0000\"",
    "99999999",
];

/// The most bytes a structurally mutated JSON case holds.
const JSON_CAP: usize = 4 << 20;

/// Every node of a JSON value, by a pointer.
fn pointers(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                pointers(
                    x,
                    format!("{at}/{}", k.replace('~', "~0").replace('/', "~1")),
                    out,
                );
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

/// A JSON input changed where it is valid JSON: one node replaced by a
/// hostile value, removed, or an array grown (what passes the parser and
/// reaches the checks behind it).
fn mutate_json(rng: &mut Rng, mut doc: serde_json::Value) -> Vec<u8> {
    for _ in 0..1 + rng.below(3) {
        let mut all = Vec::new();
        pointers(&doc, String::new(), &mut all);
        let at = all[rng.below(all.len())].clone();
        let Some(node) = doc.pointer_mut(&at) else {
            continue;
        };
        match rng.below(4) {
            0 | 1 => {
                let h = HOSTILE[rng.below(HOSTILE.len())];
                *node = serde_json::from_str(h).unwrap_or_else(|_| h.into());
            }
            2 => {
                if let serde_json::Value::Array(a) = node {
                    if let Some(first) = a.first().cloned() {
                        // Long lists of numbers; a few more of anything larger
                        // (so the harness itself stays small).
                        let n = if first.is_array() || first.is_object() {
                            [2, 17][rng.below(2)]
                        } else {
                            [2, 17, 1000, 20_000][rng.below(4)]
                        };
                        a.extend(std::iter::repeat_n(first, n));
                    }
                } else if let serde_json::Value::Object(m) = node {
                    m.insert("unknown_key".into(), 1.into());
                }
            }
            _ => {
                let parent = at.rsplit_once('/').map_or("", |(p, _)| p).to_owned();
                let key = at.rsplit('/').next().unwrap_or("").to_owned();
                match doc.pointer_mut(&parent) {
                    Some(serde_json::Value::Object(m)) => {
                        m.remove(&key);
                    }
                    Some(serde_json::Value::Array(a)) => {
                        if let Ok(i) = key.parse::<usize>() {
                            if i < a.len() {
                                a.remove(i);
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    serde_json::to_vec(&doc).unwrap_or_default()
}

/// One input 1 to 4 mutations away from `seed`, at most `cap` bytes: for a
/// JSON seed half the time a valid JSON one ([`mutate_json`]).
fn mutate(rng: &mut Rng, seed: &[u8], cap: usize) -> Vec<u8> {
    if rng.below(2) == 0 {
        if let Ok(doc) = serde_json::from_slice::<serde_json::Value>(seed) {
            let mut v = mutate_json(rng, doc);
            // Cut (so no longer JSON) past the cap on what a case may hold.
            v.truncate(JSON_CAP);
            return v;
        }
        // JSON lines (a jobs file): one line changed so.
        let mut lines: Vec<Vec<u8>> = seed.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
        let k = rng.below(lines.len());
        if let Ok(doc) = serde_json::from_slice::<serde_json::Value>(&lines[k]) {
            lines[k] = mutate_json(rng, doc);
            let mut v = lines.join(&b'\n');
            v.truncate(JSON_CAP);
            return v;
        }
    }
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let n = v.len();
        match rng.below(7) {
            0 if n > 0 => {
                let i = rng.below(n);
                v[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => {
                let a = rng.below(n);
                let b = (a + 1 + rng.below(64)).min(n);
                v.drain(a..b);
            }
            2 if n > 0 => {
                let a = rng.below(n);
                let b = (a + 1 + rng.below(256)).min(n);
                let chunk: Vec<u8> = v[a..b].to_vec();
                let at = rng.below(n + 1);
                for _ in 0..1 + rng.below(8) {
                    v.splice(at..at, chunk.iter().copied());
                }
            }
            3 => {
                // A number (or a token) replaced by a hostile value.
                let starts: Vec<usize> = (0..n)
                    .filter(|&i| {
                        v[i].is_ascii_digit()
                            && (i == 0 || !v[i - 1].is_ascii_alphanumeric() && v[i - 1] != b'.')
                    })
                    .collect();
                let h = HOSTILE[rng.below(HOSTILE.len())].as_bytes();
                if let Some(&a) = starts.get(rng.below(starts.len())) {
                    let mut b = a;
                    while b < n && (v[b].is_ascii_alphanumeric() || b"+-.".contains(&v[b])) {
                        b += 1;
                    }
                    v.splice(a..b, h.iter().copied());
                }
            }
            4 => {
                let at = rng.below(n + 1);
                let h = HOSTILE[rng.below(HOSTILE.len())].as_bytes();
                v.splice(at..at, h.iter().copied());
            }
            5 if n > 0 => v.truncate(rng.below(n)),
            _ if n > 1 => {
                let (a, b) = (rng.below(n), rng.below(n));
                v.swap(a, b);
            }
            _ => {}
        }
    }
    v.truncate(cap);
    v
}

/// A loader under test: its name, valid inputs, and the call (`Ok(true)`:
/// accepted, `Ok(false)`: refused with an error).
struct Target {
    name: &'static str,
    seeds: Vec<Vec<u8>>,
    run: Loader,
}

/// A loader's call on one input.
type Loader = Box<dyn Fn(&[u8]) -> bool>;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn project_seeds() -> Result<Vec<Vec<u8>>> {
    let mut params = Params::default();
    params.stage1.steps = 2;
    params.stage1.resolution = 32;
    params.stage1.border_band = 2;
    params.stage1.close_radius = 2;
    let run = Run {
        text: "ox".into(),
        silhouette: Silhouette::Prompt("ox".into()),
        params,
        ..Run::default()
    };
    let mut p = telligram::Pipeline::from_run(run.clone())?;
    p.stage1.step()?;
    let project = ProjectFile {
        project: Project::ended(run, p.stage1.state().clone()),
        iou: Some(0.5),
    };
    let v2 = project.to_json()?;
    let mut v: serde_json::Value = serde_json::from_str(&v2)?;
    v["version"] = 1.into();
    if let Some(o) = v.as_object_mut() {
        o.remove("silhouette");
        o.insert("prompt".into(), "ox".into());
    }
    Ok(vec![v2.into_bytes(), serde_json::to_vec(&v)?])
}

fn targets(work: &Path) -> Result<Vec<Target>> {
    let lib = Library::embedded()?;
    let mut out = Vec::new();
    out.push(Target {
        name: "project",
        seeds: project_seeds()?,
        run: Box::new(|b| {
            let Ok(p) = Project::from_json(&text(b)) else {
                return false;
            };
            // What realize and the app do first with a saved state.
            match p.state {
                Some(state) => match telligram::Arrangement::from_run(&p.run, state) {
                    Ok(a) => {
                        let _ = a.occupancy_at(0, 32);
                        true
                    }
                    Err(_) => false,
                },
                None => true,
            }
        }),
    });
    let toml_seed = toml::to_string(&Params::default())?;
    let json_seed = serde_json::to_string_pretty(&Params::default())?;
    out.push(Target {
        name: "params",
        seeds: vec![toml_seed.into_bytes(), json_seed.into_bytes()],
        run: Box::new(|b| {
            let s = text(b);
            // TOML and JSON both, whichever the input looks like.
            let t = Params::from_toml_str(&s).is_ok();
            let j = Params::from_json_str(&s).is_ok();
            t || j
        }),
    });
    let batch_seed = concat!(
        "{\"text\": \"camel\", \"prompt\": \"camel\", \"seed\": 3, \"params\": {\"stage1\": {\"steps\": 3}}}\n",
        "{\"text\": \"ox\", \"prompt\": \"ox\", \"name\": \"an-ox\"}\n",
        "\n",
        "{\"text\": \"cat\", \"prompt\": \"cat\", \"seed\": 1, \"name\": \"cat-1\"}\n"
    );
    out.push(Target {
        name: "batch",
        seeds: vec![batch_seed.as_bytes().to_vec()],
        run: Box::new(|b| super::batch::parse_jobs(&text(b), Path::new("jobs.jsonl")).is_ok()),
    });
    let prior = work.join("prior");
    std::fs::create_dir_all(&prior)?;
    for f in ["unet.pt", "embeddings.safetensors"] {
        std::fs::write(prior.join(f), b"")?;
    }
    let manifest = serde_json::json!({
        "format": telligram::TORCHSCRIPT_FORMAT,
        "version": 1,
        "name": "fuzz",
        "source": "tiny:fuzz",
        "module": "unet.pt",
        "resolution": 32,
        "channels": 3,
        "out_channels": 6,
        "prediction": "epsilon",
        "ink": "dark",
        "clip_sample": true,
        "dtype": "float32",
        "alphas_cumprod": [0.99, 0.9, 0.5, 0.1, 0.01],
        "condition": {
            "kind": "text-embeddings",
            "file": "embeddings.safetensors",
            "tokens": 4,
            "dim": 8,
            "template": "a photo of {}",
            "prompts": {"": "uncond", "camel": "camel"}
        }
    });
    let manifest_path = prior.join("manifest.json");
    out.push(Target {
        name: "manifest",
        seeds: vec![serde_json::to_vec_pretty(&manifest)?],
        run: Box::new(move |b| {
            if std::fs::write(&manifest_path, b).is_err() {
                return false;
            }
            let dir = manifest_path.parent().unwrap_or(Path::new("."));
            telligram::Manifest::load(dir).is_ok()
        }),
    });
    let camel = lib
        .records()
        .iter()
        .find(|r| r.name == "camel")
        .context("the library has no camel")?;
    let svg = telligram::record_svg(camel);
    let mut png = Vec::new();
    let mut img = image::GrayImage::from_pixel(48, 40, image::Luma([255]));
    for (x, y, p) in img.enumerate_pixels_mut() {
        if (x as i32 - 24).pow(2) + (y as i32 - 20).pow(2) < 200 {
            *p = image::Luma([0]);
        }
    }
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
    let shape = work.join("shape");
    out.push(Target {
        name: "silhouette",
        seeds: vec![svg.into_bytes(), png],
        run: Box::new(move |b| {
            if std::fs::write(&shape, b).is_err() {
                return false;
            }
            SilhouetteSource::File(shape.clone())
                .rasterise(lib, 48, 0.1, 1)
                .is_ok()
        }),
    });
    Ok(out)
}

/// Peak resident memory of this process so far (`VmHWM`), in MB.
fn peak_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

pub fn fuzz(args: &FuzzArgs) -> Result<()> {
    let work = std::env::temp_dir().join(format!("telligram-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&work).with_context(|| format!("cannot create {}", work.display()))?;
    let all = targets(&work)?;
    for l in &args.loader {
        if !all.iter().any(|t| t.name == l) {
            bail!("no loader \"{l}\": project, params, batch, manifest or silhouette");
        }
    }
    // Panics are counted, not printed one by one.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let limit = Duration::from_millis(args.max_case_ms);
    let (mut panics, mut slow) = (0usize, 0usize);
    let start = Instant::now();
    for (k, t) in all.iter().enumerate() {
        if !args.loader.is_empty() && !args.loader.iter().any(|l| l == t.name) {
            continue;
        }
        for (i, s) in t.seeds.iter().enumerate() {
            if !(t.run)(s) {
                bail!(
                    "{}: seed {i} is refused; the harness starts from valid inputs",
                    t.name
                );
            }
        }
        let mut rng = Rng(args
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(k as u64 + 1)
            | 1);
        let cap = t.seeds.iter().map(Vec::len).max().unwrap_or(0) * 4 + (64 << 10);
        let (mut accepted, mut worst, mut my_panics) = (0usize, Duration::ZERO, 0usize);
        for case in 0..args.cases {
            let seed = &t.seeds[rng.below(t.seeds.len())];
            let input = mutate(&mut rng, seed, cap);
            let t0 = Instant::now();
            let r = std::panic::catch_unwind(AssertUnwindSafe(|| (t.run)(&input)));
            let took = t0.elapsed();
            worst = worst.max(took);
            let bad = match r {
                Ok(ok) => {
                    accepted += usize::from(ok);
                    (took > limit).then_some("slow")
                }
                Err(_) => {
                    my_panics += 1;
                    Some("panic")
                }
            };
            if let Some(kind) = bad {
                slow += usize::from(kind == "slow");
                eprintln!("{}: case {case} ({kind}, {took:?})", t.name);
                if let Some(dir) = &args.save {
                    std::fs::create_dir_all(dir)?;
                    std::fs::write(dir.join(format!("{}-{case}-{kind}", t.name)), &input)?;
                }
            }
        }
        panics += my_panics;
        println!(
            "{:<10} {} cases: {} accepted, {} refused, {} panics, slowest {:.1} ms",
            t.name,
            args.cases,
            accepted,
            args.cases - accepted - my_panics,
            my_panics,
            worst.as_secs_f64() * 1e3
        );
    }
    std::panic::set_hook(hook);
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "{panics} panics, {slow} cases over {} ms; {:.1} s in all; peak memory {}",
        args.max_case_ms,
        start.elapsed().as_secs_f64(),
        peak_mb().map_or("unknown".into(), |m| format!("{m:.0} MB"))
    );
    if panics + slow > 0 {
        bail!("{panics} panic(s) and {slow} slow case(s)");
    }
    Ok(())
}

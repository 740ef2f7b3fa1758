//! Reference images, as resvg's test suite keeps them: a few fixed (text,
//! figure, seed) runs of the `telligram` binary, whose `occupancy.png`
//! (Stage 1) and `calligram.png` (Stage 2) are compared with the PNGs in
//! `tests/reference/`, so a change in output shows as a picture.
//!
//! The runs go through the CLI, whose arguments and output files are the
//! stable interface, not through the engine's API. On a mismatch the test
//! writes `<case>_<image>.new.png` (what was produced) and
//! `<case>_<image>.diff.png` (the reference greyed out, red where a pixel
//! differs) beside the reference. To accept a change, regenerate:
//!
//! ```sh
//! TELLIGRAM_UPDATE_REFERENCES=1 cargo test --release -p telligram --test integration reference::
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use image::{Rgba, RgbaImage};

/// Set (to anything but `0`) to overwrite the references with this build's output.
const UPDATE_VAR: &str = "TELLIGRAM_UPDATE_REFERENCES";
const ACCEPT: &str =
    "TELLIGRAM_UPDATE_REFERENCES=1 cargo test --release -p telligram --test integration reference::";

/// A pixel differs when one of its channels moves by more than this (of 255):
/// rasterisation noise moves anti-aliased edge pixels by a few levels, a
/// moved edge flips them from ink to paper.
const PIXEL_TOLERANCE: u8 = 32;
/// An image fails when more than this share of its pixels differ (0.5 %,
/// 327 of 256 × 256). Repeated runs, with one thread or two, are identical to
/// the bit; `prior.temperature` 0.02 → 0.021 moves 1.8–4.7 % of a calligram.
const MAX_DIFFERING_SHARE: f64 = 0.005;

/// Small and fast: a 64 px semantic canvas, 256 px outputs.
const PARAMS: &str = "\
[stage1]
resolution = 64
[stage2]
output_size = 256
[export]
png_size = 256
";

/// What the letters are to form.
enum Figure {
    /// A library prompt.
    Prompt(&'static str),
    /// A silhouette file in `tests/reference/`.
    Silhouette(&'static str),
}

struct Case {
    /// The references' file-name prefix.
    name: &'static str,
    text: &'static str,
    figure: Figure,
    seed: u64,
    steps: usize,
}

#[test]
fn camel_upper_case() {
    check(&Case {
        name: "camel",
        text: "CAMEL",
        figure: Figure::Prompt("camel"),
        seed: 0,
        steps: 200,
    });
}

#[test]
fn two_lines_with_digits() {
    check(&Case {
        name: "bob80_cat",
        text: "BOB\\n80",
        figure: Figure::Prompt("cat"),
        seed: 1,
        steps: 200,
    });
}

#[test]
fn two_letters() {
    check(&Case {
        name: "ox",
        text: "ox",
        figure: Figure::Prompt("ox"),
        seed: 2,
        steps: 200,
    });
}

#[test]
fn user_silhouette_file() {
    check(&Case {
        name: "love_heart",
        text: "love",
        figure: Figure::Silhouette("heart.svg"),
        seed: 0,
        steps: 200,
    });
}

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("reference")
}

fn updating() -> bool {
    std::env::var_os(UPDATE_VAR).is_some_and(|v| v != "0")
}

/// Runs the case and compares (or, when updating, stores) both images.
fn check(case: &Case) {
    let out = generate(case);
    let refs = reference_dir();
    let mut failures = Vec::new();
    for image in ["occupancy", "calligram"] {
        let produced = out.join(format!("{image}.png"));
        let stem = format!("{}_{image}", case.name);
        let reference = refs.join(format!("{stem}.png"));
        let new = refs.join(format!("{stem}.new.png"));
        let diff = refs.join(format!("{stem}.diff.png"));
        // Leftovers of an earlier failure would point at output that no longer exists.
        let _ = std::fs::remove_file(&new);
        let _ = std::fs::remove_file(&diff);
        if updating() {
            std::fs::copy(&produced, &reference).unwrap();
            // Straight to stderr: the test harness captures eprintln!.
            let _ = writeln!(std::io::stderr(), "updated reference {}", reference.display());
            continue;
        }
        if let Err(why) = compare(&produced, &reference, &diff) {
            std::fs::copy(&produced, &new).unwrap();
            let mut msg = format!("{}: {why}\n  produced: {}", reference.display(), new.display());
            if diff.exists() {
                msg.push_str(&format!("\n  diff:     {}", diff.display()));
            }
            failures.push(msg);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        failures.is_empty(),
        "case {} differs from its reference images:\n{}\nIf the change is intended, accept it with\n  {ACCEPT}",
        case.name,
        failures.join("\n")
    );
}

/// Runs `telligram generate` for the case into a fresh temporary folder.
fn generate(case: &Case) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "telligram-reference-{}-{}",
        std::process::id(),
        case.name
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let params = dir.join("params.toml");
    std::fs::write(&params, PARAMS).unwrap();
    let out = dir.join("out");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_telligram"));
    // libtorch picks its kernels by the CPU: AVX-512 ones round sums in
    // another order than AVX2 ones, and the optimisation amplifies that past
    // the tolerance (an AVX-512 machine moved 0.5–1.4 % of the calligrams'
    // pixels). Capped at AVX2 — ATen's own kernels, MKL's and oneDNN's — the
    // runs repeat across x86-64 machines that have it (the references were
    // made so); on a CPU without AVX2 they may not.
    for (k, v) in telligram::PORTABLE_KERNELS {
        cmd.env(k, v);
    }
    cmd.args(["generate", "--text", case.text, "--quiet", "--seed"])
        .arg(case.seed.to_string())
        .arg("--steps")
        .arg(case.steps.to_string())
        .arg("--params")
        .arg(&params)
        .arg("--out-dir")
        .arg(&out);
    match case.figure {
        Figure::Prompt(p) => cmd.args(["--prompt", p]),
        Figure::Silhouette(f) => cmd.arg("--silhouette").arg(reference_dir().join(f)),
    };
    let run = cmd.output().expect("the binary runs");
    assert!(
        run.status.success(),
        "telligram generate failed for case {}: {}",
        case.name,
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

/// How two images of the same size differ.
#[derive(Debug, PartialEq)]
struct Difference {
    /// Pixels with a channel off by more than [`PIXEL_TOLERANCE`].
    differing: usize,
    total: usize,
    /// The largest channel difference seen, 0–255.
    largest: u8,
}

impl Difference {
    fn share(&self) -> f64 {
        self.differing as f64 / self.total.max(1) as f64
    }
}

/// Compares `produced` with `reference`; on failure writes the diff image
/// when the sizes agree, and says why.
fn compare(produced: &Path, reference: &Path, diff: &Path) -> Result<(), String> {
    if !reference.exists() {
        return Err("no reference image yet".into());
    }
    let new = image::open(produced).unwrap().to_rgba8();
    let old = image::open(reference).unwrap().to_rgba8();
    if new.dimensions() != old.dimensions() {
        return Err(format!(
            "size {:?}, the reference is {:?}",
            new.dimensions(),
            old.dimensions()
        ));
    }
    let d = difference(&new, &old);
    eprintln!(
        "{}: {} of {} pixels differ by more than {PIXEL_TOLERANCE}, largest difference {}",
        reference.display(),
        d.differing,
        d.total,
        d.largest
    );
    if d.share() <= MAX_DIFFERING_SHARE {
        return Ok(());
    }
    diff_image(&new, &old).save(diff).unwrap();
    Err(format!(
        "{} of {} pixels ({:.2} %) differ by more than {PIXEL_TOLERANCE} of 255 (at most {:.1} % may)",
        d.differing,
        d.total,
        100.0 * d.share(),
        100.0 * MAX_DIFFERING_SHARE
    ))
}

/// The largest channel difference of two pixels.
fn pixel_delta(a: &Rgba<u8>, b: &Rgba<u8>) -> u8 {
    a.0.iter().zip(b.0).map(|(x, y)| x.abs_diff(y)).max().unwrap_or(0)
}

fn difference(new: &RgbaImage, old: &RgbaImage) -> Difference {
    let mut d = Difference {
        differing: 0,
        total: 0,
        largest: 0,
    };
    for (a, b) in new.pixels().zip(old.pixels()) {
        let delta = pixel_delta(a, b);
        d.total += 1;
        d.largest = d.largest.max(delta);
        if delta > PIXEL_TOLERANCE {
            d.differing += 1;
        }
    }
    d
}

/// The reference greyed out (ink becomes light grey), red where a pixel
/// differs beyond the tolerance, pale blue where it moved within it.
fn diff_image(new: &RgbaImage, old: &RgbaImage) -> RgbaImage {
    RgbaImage::from_fn(old.width(), old.height(), |x, y| {
        let (a, b) = (new.get_pixel(x, y), old.get_pixel(x, y));
        match pixel_delta(a, b) {
            d if d > PIXEL_TOLERANCE => Rgba([230, 0, 0, 255]),
            d if d > 0 => Rgba([150, 190, 255, 255]),
            _ => {
                let [r, g, bl, alpha] = b.0;
                let luma = (u32::from(r) * 3 + u32::from(g) * 6 + u32::from(bl)) / 10;
                // Composite on white, then squeeze into the light third.
                let on_white = 255 - (255 - luma) * u32::from(alpha) / 255;
                let grey = (170 + on_white / 3).min(255) as u8;
                Rgba([grey, grey, grey, 255])
            }
        }
    })
}

#[test]
fn difference_counts_pixels_beyond_the_tolerance() {
    let old = RgbaImage::from_pixel(10, 10, Rgba([255, 255, 255, 255]));
    let mut new = old.clone();
    new.put_pixel(0, 0, Rgba([255 - PIXEL_TOLERANCE, 255, 255, 255]));
    new.put_pixel(1, 0, Rgba([0, 0, 0, 255]));
    let d = difference(&new, &old);
    assert_eq!(
        d,
        Difference {
            differing: 1,
            total: 100,
            largest: 255
        }
    );
    let img = diff_image(&new, &old);
    assert_eq!(img.get_pixel(1, 0), &Rgba([230, 0, 0, 255]));
    assert_eq!(img.get_pixel(0, 0), &Rgba([150, 190, 255, 255]));
    assert_eq!(img.get_pixel(5, 5), &Rgba([255, 255, 255, 255]));
}

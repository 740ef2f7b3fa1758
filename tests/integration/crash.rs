//! Crash safety (issue 20, case 3): `generate` killed (SIGKILL) at random
//! moments into a folder that holds a finished run, then run again. At every
//! point the folder holds one run's files: a `report.json` only beside the
//! files of the run it describes, and after the rerun nothing of any other.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

fn generate(text: &str, dir: &Path, steps: &str) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_telligram"));
    cmd.args([
        "generate", "--text", text, "--prompt", "camel", "--quiet", "--steps", steps,
    ])
    .arg("--out-dir")
    .arg(dir)
    .args(["--seed", "1"])
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    cmd
}

/// The text of the finished run `dir` holds (`None`: no `report.json`), after
/// checking that every file there is that run's.
fn finished_run(dir: &Path) -> Option<String> {
    let report = std::fs::read_to_string(dir.join("report.json")).ok()?;
    let report: serde_json::Value = serde_json::from_str(&report).expect("a whole report");
    let text = report["text"].as_str().unwrap().to_owned();
    let project = telligram::Project::load(&dir.join("project.json")).expect("a whole project");
    assert_eq!(project.run.text, text, "the project is another run's");
    let svg = std::fs::read_to_string(dir.join("calligram.svg")).expect("the calligram");
    assert!(
        svg.contains(&format!("<title>{text} ")),
        "the SVG is another run's"
    );
    let mut crops: Vec<String> = std::fs::read_dir(dir.join("letters"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    crops.sort();
    let want: Vec<String> = text
        .chars()
        .enumerate()
        .map(|(k, c)| format!("{k:03}_{c}.png"))
        .collect();
    assert_eq!(crops, want, "letters/ holds another run's crops");
    for f in ["calligram.png", "occupancy.png"] {
        assert!(dir.join(f).is_file(), "{f} missing beside report.json");
    }
    Some(text)
}

#[test]
fn a_killed_generate_leaves_no_stale_or_mixed_folder() {
    let d = std::env::temp_dir().join(format!("telligram-crash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let steps = "40";
    let start = Instant::now();
    assert!(generate("camels", &d, steps).status().unwrap().success());
    let full = start.elapsed();
    assert_eq!(finished_run(&d).as_deref(), Some("camels"));
    // Kill points spread over a whole run (and a little past it), from a seed
    // printed so a failure can be replayed.
    let mut seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
        | 1;
    eprintln!("kill-point seed {seed}, a whole run {full:?}");
    let mut finished = Vec::new();
    for round in 0..6 {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let at = full.mul_f64((seed % 1000) as f64 / 1000.0 * 1.1);
        let text = if round % 2 == 0 { "ox" } else { "camels" };
        let mut child = generate(text, &d, steps).spawn().unwrap();
        std::thread::sleep(at);
        let _ = child.kill();
        let status = child.wait().unwrap();
        let seen = finished_run(&d);
        eprintln!("round {round}: {text} killed after {at:?} ({status}); the folder holds {seen:?}");
        finished.push(seen);
    }
    assert!(generate("ox", &d, "3").status().unwrap().success());
    assert_eq!(finished_run(&d).as_deref(), Some("ox"));
    let mut left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [
            "calligram.png",
            "calligram.svg",
            "letters",
            "occupancy.png",
            "project.json",
            "report.json"
        ],
        "a staging folder or a stale file is left"
    );
    let _ = std::fs::remove_dir_all(&d);
}

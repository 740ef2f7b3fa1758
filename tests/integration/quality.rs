//! The quality benchmark's short version (`scripts/eval.py --short`): a few
//! words of the public set through the real binary, each letter read by the
//! independent OCR of record (Tesseract), and the figure measured. The full
//! numbers are in the README; these thresholds sit below what was measured.

use std::path::Path;
use std::process::Command;

/// Measured on the short set, seed 0 (README, "Quality"): Tesseract reads
/// `SHORT_OCR_MEASURED` of the letters; the median Stage 1 IoU is
/// `SHORT_IOU_MEASURED`; the final calligram covers `SHORT_COVERAGE_MEASURED`
/// of the occupancy (median) and its IoU with the prompt's silhouette is
/// `SHORT_FINAL_IOU_MEASURED` (median; the defaults of 2026-12-24, started
/// in the figure, the overlap weight rising 20 times over the run's second
/// half: 16 of 22 letters; 17 of 22, 0.804, 0.754 and 0.618 with it
/// constant).
const SHORT_OCR_MEASURED: f64 = 0.727;
const SHORT_IOU_MEASURED: f64 = 0.802;
const SHORT_COVERAGE_MEASURED: f64 = 0.764;
const SHORT_FINAL_IOU_MEASURED: f64 = 0.623;

#[test]
fn short_quality_benchmark_reads_and_keeps_the_figure() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("telligram-quality-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new("/usr/bin/python3")
        .arg(root.join("scripts/eval.py"))
        .args(["--short", "--seeds", "0", "--workers", "2", "--out"])
        .arg(&out)
        .arg("--binary")
        .arg(env!("CARGO_BIN_EXE_telligram"))
        .output()
        .expect("python3 runs scripts/eval.py (scripts/setup.sh installs it with Tesseract and Pillow)");
    assert!(
        run.status.success(),
        "eval.py failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).expect("summary.json"))
            .expect("JSON");
    let ocr = summary["tesseract_accuracy"].as_f64().unwrap_or(0.0);
    let iou = summary["iou_median"].as_f64().unwrap_or(0.0);
    let coverage = summary["calligram_coverage_median"].as_f64().unwrap_or(0.0);
    let final_iou = summary["calligram_iou_median"].as_f64().unwrap_or(0.0);
    eprintln!(
        "short quality set: Tesseract {ocr:.3}, median IoU {iou:.3}, final coverage {coverage:.3}, final IoU {final_iou:.3}"
    );
    assert_eq!(
        summary["runs_failed"].as_u64(),
        Some(0),
        "a run failed: {summary}"
    );
    assert!(summary["letters"].as_u64().unwrap_or(0) >= 20, "{summary}");
    assert!(
        ocr >= SHORT_OCR_MEASURED - 0.12,
        "Tesseract reads only {ocr:.3} of the letters"
    );
    assert!(
        iou >= SHORT_IOU_MEASURED - 0.08,
        "median IoU {iou:.3}: the figure is lost"
    );
    assert!(
        coverage >= SHORT_COVERAGE_MEASURED - 0.08,
        "the final calligrams cover only {coverage:.3} of their occupancies"
    );
    assert!(
        final_iou >= SHORT_FINAL_IOU_MEASURED - 0.08,
        "final calligram IoU {final_iou:.3}: the figure is lost in Stage 2"
    );
    assert!(out.join("contact_sheet.png").exists());
    let _ = std::fs::remove_dir_all(&out);
}

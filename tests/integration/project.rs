//! Project files: today's (version 1, written 2026-12-16) still open, the
//! silhouette is a library prompt or a user's file (never a path inside the
//! prompt string once loaded), and a saved project round-trips.

use std::path::{Path, PathBuf};

use telligram::{Arrangement, Project, ProjectFile, Silhouette};

fn fixture() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/project-2026-12-16.json");
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn a_project_saved_by_the_previous_version_opens_and_realises() {
    let p = Project::from_json(&fixture()).unwrap();
    assert_eq!(p.run.text, "Ox");
    assert_eq!(p.run.silhouette, Silhouette::Prompt("ox".into()));
    assert_eq!(p.run.params.stage1.steps, 20);
    let state = p.state.clone().expect("the saved Stage 1 state");
    assert_eq!(state.iteration, 20);
    let a = Arrangement::new(&p.run.text, &p.run.params, &p.run.overrides, state).unwrap();
    let occ = a.occupancy_at(0, 64);
    assert!(occ.iter().any(|v| *v > 0.5), "the saved letters draw nothing");

    // A version-1 prompt that was a path is a file now.
    let with_file = fixture().replace("\"prompt\": \"ox\"", "\"prompt\": \"/shapes/Blob.SVG\"");
    let p = Project::from_json(&with_file).unwrap();
    assert_eq!(
        p.run.silhouette,
        Silhouette::File(PathBuf::from("/shapes/Blob.SVG"))
    );
}

#[test]
fn saved_projects_name_the_silhouette_and_round_trip() {
    let mut p = Project::from_json(&fixture()).unwrap();
    for s in [
        Silhouette::Prompt("two-hump camel".into()),
        Silhouette::File("/x/y.png".into()),
    ] {
        p.run.silhouette = s.clone();
        let json = p.to_json().unwrap();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["version"], 2);
        assert!(v.get("prompt").is_none(), "{json}");
        assert_eq!(Project::from_json(&json).unwrap(), p);
    }
}

#[test]
fn the_saved_iou_belongs_to_the_state() {
    let mut p = ProjectFile::from_json(&fixture()).unwrap();
    assert_eq!(p.iou, None, "the previous version wrote none");
    p.iou = Some(0.625);
    let json = p.to_json().unwrap();
    assert_eq!(ProjectFile::from_json(&json).unwrap().iou, Some(0.625));
    // Without a state an IoU describes nothing: neither written nor read.
    let mut bare = p.clone();
    bare.project.state = None;
    let v: serde_json::Value = serde_json::from_str(&bare.to_json().unwrap()).unwrap();
    assert!(v.get("iou").is_none(), "{v}");
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["state"] = serde_json::Value::Null;
    assert_eq!(ProjectFile::from_json(&v.to_string()).unwrap().iou, None);
    let bad = json.replace("\"iou\": 0.625", "\"iou\": 1.5");
    let e = Project::from_json(&bad).unwrap_err().to_string();
    assert!(e.contains("\"iou\" must be between 0 and 1, got 1.5"), "{e}");
}

#[test]
fn inconsistent_or_future_files_are_refused_by_name() {
    let both = fixture().replace(
        "\"prompt\": \"ox\"",
        "\"prompt\": \"ox\", \"silhouette\": {\"prompt\": \"ox\"}",
    );
    let e = Project::from_json(&both).unwrap_err().to_string();
    assert!(e.contains("version 1") && e.contains("\"prompt\""), "{e}");
    let future = fixture().replace("\"version\": 1", "\"version\": 9");
    let e = Project::from_json(&future).unwrap_err().to_string();
    assert!(e.contains("version 9 is not supported"), "{e}");
}

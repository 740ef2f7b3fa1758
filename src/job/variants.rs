//! *Export all*: every particle of a Stage 1 state — the app's variants —
//! realised and written as a job folder of its own, `variant-1/`,
//! `variant-2/`, … (the files a finished job writes: `calligram.svg`,
//! `calligram.png`, `letters/`, `occupancy.png`, `report.json`, and a
//! `project.json` holding that variant alone, so it reopens and continues as
//! one run), plus `contact_sheet.png`: every variant's calligram side by side,
//! in folder order, left to right and top to bottom.

use std::path::{Path, PathBuf};

use super::folder::Staging;
use super::{finish, Stage1Done};
use crate::error::{Error, Result};
use crate::readability::Readability;
use crate::run::Run;
use crate::stage1::{Arrangement, State};

/// The contact sheet's file name in the export folder.
pub const CONTACT_SHEET: &str = "contact_sheet.png";
/// Side of one variant's tile on the contact sheet, pixels.
const TILE: u32 = 384;
/// White between tiles and around them, pixels.
const GAP: u32 = 16;

/// The folder of variant `j` (counted from 0) inside the export folder.
pub fn variant_folder(j: usize) -> String {
    format!("variant-{}", j + 1)
}

/// Realises every particle of `state` with `run`'s settings and writes each
/// into `dir/variant-N/` (replacing what an earlier export wrote there), then
/// the contact sheet. `progress(done, total)` is called before each variant.
/// Returns the variant folders in order.
pub fn export_variants(
    run: &Run,
    state: &State,
    dir: &Path,
    scorer: &dyn Readability,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<PathBuf>> {
    let n = state.particles.len();
    if n == 0 {
        return Err(Error::Project(
            "there is no Stage 1 state to export yet: run Stage 1 first".into(),
        ));
    }
    // Each variant's project is a one-particle run.
    let mut one = run.clone();
    one.params.stage1.particles = 1;
    let mut folders = Vec::with_capacity(n);
    for j in 0..n {
        progress(j, n);
        let alone = state
            .particle_alone(j)
            .ok_or_else(|| Error::Other(format!("variant {} is missing from the state", j + 1)))?;
        let folder = dir.join(variant_folder(j));
        let staging = Staging::new(&folder)?;
        let done = Stage1Done {
            arrangement: Arrangement::from_run(&one, alone)?,
            prior: format!("variant {} of {n} of a Stage 1 run (its particle {j})", j + 1),
            iou_initial: None,
            iou_final: None,
            silhouettes: Vec::new(),
            stage1_ms: 0.0,
            saves_project: true,
        };
        finish(&done, &one, false, staging.path(), scorer)?;
        staging.commit(false)?;
        folders.push(folder);
    }
    progress(n, n);
    write_contact_sheet(&folders, &dir.join(CONTACT_SHEET))?;
    Ok(folders)
}

/// Tiles each folder's `calligram.png`, scaled to [`TILE`], on a white sheet
/// with about as many columns as rows.
fn write_contact_sheet(folders: &[PathBuf], path: &Path) -> Result<()> {
    let n = folders.len() as u32;
    let cols = (f64::from(n).sqrt().ceil() as u32).max(1);
    let rows = n.div_ceil(cols);
    let side = |k: u32| k * TILE + (k + 1) * GAP;
    let mut sheet = image::RgbaImage::from_pixel(side(cols), side(rows), image::Rgba([255, 255, 255, 255]));
    for (i, f) in folders.iter().enumerate() {
        let png = f.join("calligram.png");
        let img = image::open(&png)
            .map_err(|e| Error::Other(format!("cannot read {} back: {e}", png.display())))?
            .into_rgba8();
        let tile = image::imageops::resize(&img, TILE, TILE, image::imageops::FilterType::Triangle);
        let (c, r) = (i as u32 % cols, i as u32 / cols);
        let (x, y) = (GAP + c * (TILE + GAP), GAP + r * (TILE + GAP));
        image::imageops::overlay(&mut sheet, &tile, i64::from(x), i64::from(y));
    }
    sheet.save(path).map_err(|e| Error::write(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variant_folders_count_from_one() {
        assert_eq!(variant_folder(0), "variant-1");
        assert_eq!(variant_folder(3), "variant-4");
    }
}

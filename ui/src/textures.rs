//! The occupancy and the prior's x0 estimate as textures, uploaded once per
//! new snapshot (never per frame), one pair per particle.

use egui::{Color32, ColorImage, TextureHandle, TextureId, TextureOptions};
use telligram::Snapshot;

use crate::canvas::PAPER;
use crate::state::View;

const INK_OCCUPANCY: [u8; 3] = [150, 180, 225];

/// The occupancy and x0 textures of the newest snapshot, one per particle.
#[derive(Default)]
pub struct CanvasTextures {
    occupancy: Vec<TextureHandle>,
    x0: Vec<Option<TextureHandle>>,
}

impl CanvasTextures {
    /// Uploads the snapshot's images (call once per new snapshot, not per frame).
    pub fn update(&mut self, ctx: &egui::Context, snap: &Snapshot) {
        let res = snap.resolution;
        self.occupancy.truncate(snap.particles.len());
        self.x0.truncate(snap.particles.len());
        for (j, p) in snap.particles.iter().enumerate() {
            if p.occupancy.len() == res * res && res > 0 {
                let img = occupancy_image(res, &p.occupancy);
                set_texture(ctx, &mut self.occupancy, j, &format!("occupancy-{j}"), img);
            } else if j < self.occupancy.len() {
                self.occupancy.truncate(j);
            }
            let x0 = p.x0.as_ref().filter(|v| v.len() == res * res && res > 0);
            if self.x0.len() <= j {
                self.x0.resize_with(j + 1, || None);
            }
            match x0 {
                Some(v) => {
                    let img = x0_image(res, v);
                    match &mut self.x0[j] {
                        Some(h) => h.set(img, TextureOptions::LINEAR),
                        slot => {
                            *slot = Some(ctx.load_texture(format!("x0-{j}"), img, TextureOptions::LINEAR))
                        }
                    }
                }
                None => self.x0[j] = None,
            }
        }
    }

    pub fn clear(&mut self) {
        self.occupancy.clear();
        self.x0.clear();
    }

    pub fn layers(&self, j: usize, view: &View) -> Layers {
        Layers {
            guide: None,
            occupancy: self
                .occupancy
                .get(j)
                .filter(|_| view.occupancy)
                .map(TextureHandle::id),
            x0: self
                .x0
                .get(j)
                .and_then(Option::as_ref)
                .filter(|_| view.x0)
                .map(TextureHandle::id),
            calligram: None,
        }
    }
}

fn set_texture(ctx: &egui::Context, v: &mut Vec<TextureHandle>, j: usize, name: &str, img: ColorImage) {
    if let Some(h) = v.get_mut(j) {
        h.set(img, TextureOptions::LINEAR);
    } else if v.len() == j {
        v.push(ctx.load_texture(name, img, TextureOptions::LINEAR));
    }
}

fn occupancy_image(res: usize, v: &[f32]) -> ColorImage {
    let lerp = |a: u8, b: u8, t: f32| (a as f32 + (b as f32 - a as f32) * t).round() as u8;
    let px = v
        .iter()
        .map(|x| {
            let t = x.clamp(0.0, 1.0);
            Color32::from_rgb(
                lerp(PAPER.r(), INK_OCCUPANCY[0], t),
                lerp(PAPER.g(), INK_OCCUPANCY[1], t),
                lerp(PAPER.b(), INK_OCCUPANCY[2], t),
            )
        })
        .collect();
    ColorImage::new([res, res], px)
}

fn x0_image(res: usize, v: &[f32]) -> ColorImage {
    let px = v
        .iter()
        .map(|x| Color32::from_rgba_unmultiplied(235, 120, 30, (x.clamp(0.0, 1.0) * 140.0) as u8))
        .collect();
    ColorImage::new([res, res], px)
}

/// Textures to draw under the letters.
#[derive(Clone, Copy, Debug, Default)]
pub struct Layers {
    /// The figure guide: the target silhouettes, faint, under everything.
    pub guide: Option<TextureId>,
    pub occupancy: Option<TextureId>,
    pub x0: Option<TextureId>,
    /// The live calligram preview (drawn over the letters, under the skeleton lines).
    pub calligram: Option<TextureId>,
}

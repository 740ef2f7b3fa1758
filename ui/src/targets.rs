//! The target silhouettes (left panel, under the prompt): the library
//! silhouettes the embedded prior pulls towards for this prompt, as
//! thumbnails. The designer switches single ones off (or keeps only one);
//! the choice is `prior.exclude` in the params, so it is saved with the
//! project and reaches a running Stage 1 like any other parameter. The
//! same silhouettes, the ones in use averaged, are the canvas's faint
//! *Figure guide* ([`TargetsState::guide`]).

use egui::{Color32, ColorImage, RichText, TextureHandle, TextureOptions, Ui, Vec2};
use telligram::{Library, Mask, PriorParams, PromptMatch, SilhouetteSource};

/// Thumbnails shown at most (the prior uses `prior.max_silhouettes` of them).
pub const MAX_SHOWN: usize = 12;
/// Side of a thumbnail texture, pixels.
const THUMB_PX: usize = 64;
/// Side of a thumbnail on screen, points.
const THUMB_PT: f32 = 52.0;
/// Side of the figure guide's texture, pixels.
const GUIDE_PX: usize = 192;
/// The guide's ink at full coverage, out of 255 (the canvas draws it fainter:
/// `canvas::GUIDE_TINT`).
const GUIDE_ALPHA: f32 = 170.0;

/// One candidate silhouette of the prompt.
pub struct Target {
    /// `set:name`, the id `prior.exclude` holds.
    pub id: String,
    pub name: String,
    pub set: String,
    texture: TextureHandle,
}

/// What the prompt's silhouettes are, cached per prompt.
enum Targets {
    /// The prompt names no library silhouette (empty, unknown, or a file).
    None,
    Library(Vec<Target>),
}

/// The panel's state: thumbnails made once per prompt.
#[derive(Default)]
pub struct TargetsState {
    cache: Option<(String, Targets)>,
    /// The figure guide and what it was made from (prompt, ids in use, margin).
    guide: Option<(GuideKey, Option<TextureHandle>)>,
}

/// Prompt, `prior.exclude`, `prior.max_silhouettes`, `prior.margin`'s bits.
type GuideKey = (String, Vec<String>, usize, u64);

impl TargetsState {
    /// The ids of the thumbnails shown for `prompt` (tests, and "use all").
    pub fn ids(&self) -> Vec<String> {
        match &self.cache {
            Some((_, Targets::Library(t))) => t.iter().map(|t| t.id.clone()).collect(),
            _ => Vec::new(),
        }
    }

    /// The figure guide for `prompt`: the library silhouettes the prior uses
    /// (`prior.exclude` and `prior.max_silhouettes` applied), framed as the
    /// prior frames them (`prior.margin`) and averaged, as a faint texture
    /// for the canvas's paper square. Made again only when they change;
    /// `None` for a prompt with no library silhouettes or a neural prior.
    pub fn guide(
        &mut self,
        ctx: &egui::Context,
        prompt: &str,
        prior: &PriorParams,
    ) -> Option<egui::TextureId> {
        if !prior.model.is_embedded() {
            return None;
        }
        let p = prompt.trim();
        if p.is_empty() || crate::editor::is_silhouette_path(p) {
            return None;
        }
        let fresh = matches!(&self.guide, Some(((kp, ke, kn, km), _))
            if kp == p && *ke == prior.exclude && *kn == prior.max_silhouettes && *km == prior.margin.to_bits());
        if !fresh {
            let key = (
                p.to_owned(),
                prior.exclude.clone(),
                prior.max_silhouettes,
                prior.margin.to_bits(),
            );
            let texture = Library::embedded()
                .ok()
                .and_then(|lib| guide_image(lib, p, prior))
                .map(|img| ctx.load_texture("figure-guide", img, TextureOptions::LINEAR));
            self.guide = Some((key, texture));
        }
        self.guide
            .as_ref()
            .and_then(|(_, t)| t.as_ref().map(TextureHandle::id))
    }
}

/// The silhouettes of `prompt` the prior uses, averaged into one faint image.
fn guide_image(lib: &Library, prompt: &str, prior: &PriorParams) -> Option<ColorImage> {
    let mut m = lib.resolve(prompt).ok()?;
    let ids: Vec<String> = m
        .entries
        .iter()
        .filter_map(|&i| lib.records().get(i).map(|r| r.id()))
        .collect();
    let used = in_use(ids.iter().map(String::as_str), prior);
    m.entries.retain(|&i| {
        lib.records()
            .get(i)
            .is_some_and(|r| used.contains(&r.id().as_str()))
    });
    let masks = SilhouetteSource::Library(m)
        .rasterise(lib, GUIDE_PX, prior.margin, used.len().max(1))
        .ok()?;
    let n = masks.len().max(1) as f32;
    let px = (0..GUIDE_PX * GUIDE_PX)
        .map(|k| {
            let mean: f32 = masks
                .iter()
                .map(|mask| mask.data.get(k).copied().unwrap_or(0.0).clamp(0.0, 1.0))
                .sum::<f32>()
                / n;
            Color32::from_rgba_unmultiplied(70, 70, 80, (mean * GUIDE_ALPHA).round() as u8)
        })
        .collect();
    (!masks.is_empty()).then(|| ColorImage::new([GUIDE_PX, GUIDE_PX], px))
}

/// The prompt's library silhouettes, best first, at most [`MAX_SHOWN`].
fn candidates(lib: &Library, prompt: &str) -> Option<(PromptMatch, Vec<Mask>)> {
    let p = prompt.trim();
    if p.is_empty() || crate::editor::is_silhouette_path(p) {
        return None;
    }
    let mut m = lib.resolve(p).ok()?;
    m.entries.truncate(MAX_SHOWN);
    let masks = SilhouetteSource::Library(m.clone())
        .rasterise(lib, THUMB_PX, 0.06, MAX_SHOWN)
        .ok()?;
    (masks.len() == m.entries.len()).then_some((m, masks))
}

fn thumbnail(m: &Mask, ink: Color32) -> ColorImage {
    let px: Vec<Color32> = m
        .data
        .iter()
        .map(|v| {
            let a = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
            Color32::from_rgba_unmultiplied(ink.r(), ink.g(), ink.b(), a)
        })
        .collect();
    ColorImage::new([m.size, m.size], px)
}

fn load(ui: &Ui, prompt: &str) -> Targets {
    let Ok(lib) = Library::embedded() else {
        return Targets::None;
    };
    let Some((m, masks)) = candidates(lib, prompt) else {
        return Targets::None;
    };
    let targets = m
        .entries
        .iter()
        .zip(&masks)
        .filter_map(|(&i, mask)| {
            let r = lib.records().get(i)?;
            let texture = ui.ctx().load_texture(
                format!("target-{}", r.id()),
                thumbnail(mask, Color32::from_rgb(40, 40, 48)),
                TextureOptions::LINEAR,
            );
            Some(Target {
                id: r.id(),
                name: r.name.clone(),
                set: r.set.clone(),
                texture,
            })
        })
        .collect();
    Targets::Library(targets)
}

/// The ids the prior would use: the first `max` of the shown ones not excluded.
pub fn in_use<'a>(ids: impl IntoIterator<Item = &'a str>, prior: &PriorParams) -> Vec<&'a str> {
    ids.into_iter()
        .filter(|id| !prior.exclude.iter().any(|e| e == id))
        .take(prior.max_silhouettes)
        .collect()
}

/// Draws the thumbnails; returns the new `prior.exclude` when the designer
/// changed it.
pub fn targets_ui(
    ui: &mut Ui,
    st: &mut TargetsState,
    prompt: &str,
    prior: &PriorParams,
) -> Option<Vec<String>> {
    if !prior.model.is_embedded() {
        // A neural prior is guided by the prompt's text, not by library silhouettes.
        return None;
    }
    if !matches!(&st.cache, Some((p, _)) if p == prompt) {
        st.cache = Some((prompt.to_owned(), load(ui, prompt)));
    }
    let Some((_, Targets::Library(targets))) = &st.cache else {
        return None;
    };
    if targets.is_empty() {
        return None;
    }
    let ids: Vec<String> = targets.iter().map(|t| t.id.clone()).collect();
    let used = in_use(ids.iter().map(String::as_str), prior);
    let mut exclude = None;
    let toggle = |exclude: &mut Option<Vec<String>>, id: &str, on: bool| {
        let mut v = exclude.take().unwrap_or_else(|| prior.exclude.clone());
        v.retain(|e| e != id);
        if !on {
            v.push(id.to_owned());
        }
        *exclude = Some(v);
    };
    ui.horizontal(|ui| {
        ui.strong("Targets").on_hover_text(
            "The silhouettes the prior pulls the letters towards. Untick one to leave it \
             out (the next one takes its place); right-click for \"Use only this\".",
        );
        ui.weak(format!("{} of {} in use", used.len(), targets.len()));
        if !prior.exclude.is_empty() && ui.small_button("Use all").clicked() {
            exclude = Some(
                prior
                    .exclude
                    .iter()
                    .filter(|e| !ids.contains(e))
                    .cloned()
                    .collect(),
            );
        }
    });
    // Rows of as many thumbnails as fit: a wrapped layout let a sixth one
    // overflow and widen the panel.
    let gap = ui.spacing().item_spacing.x;
    let per_row = ((ui.available_width() + gap) / (THUMB_PT + 8.0 + gap))
        .floor()
        .max(1.0) as usize;
    for row in targets.chunks(per_row) {
        ui.horizontal(|ui| {
            for t in row {
                let excluded = prior.exclude.contains(&t.id);
                let active = used.contains(&t.id.as_str());
                ui.vertical(|ui| {
                    ui.set_width(THUMB_PT + 8.0);
                    let tint = if active {
                        Color32::WHITE
                    } else {
                        Color32::from_white_alpha(70)
                    };
                    let frame = egui::Frame::new()
                        .fill(Color32::from_rgb(250, 248, 242))
                        .stroke(egui::Stroke::new(
                            if active { 2.0 } else { 1.0 },
                            if active {
                                Color32::from_rgb(40, 140, 70)
                            } else {
                                Color32::from_gray(170)
                            },
                        ))
                        .corner_radius(3.0)
                        .inner_margin(2.0);
                    let img = frame
                        .show(ui, |ui| {
                            ui.add(
                                egui::Image::new(&t.texture)
                                    .fit_to_exact_size(Vec2::splat(THUMB_PT))
                                    .tint(tint)
                                    .sense(egui::Sense::click())
                                    .alt_text(format!("silhouette {}", t.id)),
                            )
                        })
                        .inner;
                    let mut on = !excluded;
                    let name = if t.name.chars().count() > 9 {
                        format!("{}…", t.name.chars().take(8).collect::<String>())
                    } else {
                        t.name.clone()
                    };
                    let check = ui
                        .checkbox(&mut on, RichText::new(name).small())
                        .on_hover_text(format!("{} ({})", t.name, t.set));
                    if check.changed() {
                        toggle(&mut exclude, &t.id, on);
                    }
                    if img.clicked() {
                        toggle(&mut exclude, &t.id, excluded);
                    }
                    img.on_hover_text(format!(
                        "{} ({}){}",
                        t.name,
                        t.set,
                        if active {
                            ": in use"
                        } else if excluded {
                            ": switched off"
                        } else {
                            ": not in use (prior.max_silhouettes)"
                        }
                    ))
                    .context_menu(|ui| {
                        if ui.button("Use only this").clicked() {
                            exclude = Some(only(&ids, &t.id, prior));
                            ui.close();
                        }
                    });
                });
            }
        });
    }
    exclude.filter(|v| v != &prior.exclude)
}

/// `prior.exclude` that keeps only `id` among `ids` (other ids untouched).
pub fn only(ids: &[String], id: &str, prior: &PriorParams) -> Vec<String> {
    let mut v: Vec<String> = prior
        .exclude
        .iter()
        .filter(|e| !ids.contains(e))
        .cloned()
        .collect();
    v.extend(ids.iter().filter(|o| o.as_str() != id).cloned());
    v
}

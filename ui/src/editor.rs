//! The text and layout editor (left panel): the text, the prompt with
//! autocomplete from the silhouette library or a silhouette file, the lines
//! (reorder, realign), the letters (select, pin), and the pure layout
//! operations behind them.

use egui::{Color32, RichText, TextEdit, Ui};
use telligram::{LayoutParams, Library, Pose, Silhouette, SkeletonFont};

use crate::state::LayoutDoc;
use telligram::Project;

const ERROR: Color32 = Color32::from_rgb(200, 60, 50);
const OK: Color32 = Color32::from_rgb(40, 140, 70);

/// What the prompt resolves to, cached per prompt string.
#[derive(Clone, Debug, PartialEq)]
pub enum PromptStatus {
    Empty,
    /// A `.svg`/`.png` path.
    File {
        exists: bool,
    },
    /// Library entries matched: how many, and their first distinct names;
    /// `via` is the library word WordNet led to when the library does not
    /// name the prompt ("cello → violin (WordNet: sister term, …)").
    Matched {
        names: Vec<String>,
        count: usize,
        via: Option<Via>,
    },
    /// A neural prior has a text embedding for the prompt (its model's name).
    Neural {
        model: String,
    },
    /// Nothing matched; the engine's message and its closest prompts.
    Unknown {
        message: String,
        suggestions: Vec<String>,
    },
}

/// A prompt resolved through WordNet: the library word and the whole line.
#[derive(Clone, Debug, PartialEq)]
pub struct Via {
    pub word: String,
    pub line: String,
}

impl PromptStatus {
    /// The prompt's status under the prior `model` (`prior.model`): a neural
    /// prior answers from its text embeddings, the embedded prior from the
    /// library.
    pub fn under(prompt: &str, model: &telligram::PriorChoice) -> (PromptStatus, Vec<String>) {
        let p = prompt.trim();
        let telligram::PriorChoice::TorchScript(dir) = model else {
            return Self::of(prompt);
        };
        if p.is_empty() || is_silhouette_path(p) {
            return Self::of(prompt);
        }
        let m = match telligram::Manifest::load(dir) {
            Ok(m) => m,
            Err(e) => {
                let status = PromptStatus::Unknown {
                    message: e.to_string(),
                    suggestions: Vec::new(),
                };
                return (status, Vec::new());
            }
        };
        let want = p.to_lowercase();
        let known: Vec<&String> = m.condition.prompts.keys().filter(|k| !k.is_empty()).collect();
        let completions = known
            .iter()
            .filter(|k| k.to_lowercase().contains(&want))
            .take(8)
            .map(|k| (*k).clone())
            .collect();
        if known.iter().any(|k| k.trim().to_lowercase() == want) {
            return (PromptStatus::Neural { model: m.name }, completions);
        }
        let status = PromptStatus::Unknown {
            message: format!(
                "the neural prior has no text embedding for \"{p}\"; add it with: {}",
                telligram::embed_command(dir, p)
            ),
            suggestions: known.iter().take(6).map(|k| (*k).clone()).collect(),
        };
        (status, completions)
    }

    pub fn of(prompt: &str) -> (PromptStatus, Vec<String>) {
        let p = prompt.trim();
        if p.is_empty() {
            return (PromptStatus::Empty, Vec::new());
        }
        if is_silhouette_path(p) {
            return (
                PromptStatus::File {
                    exists: std::path::Path::new(p).is_file(),
                },
                Vec::new(),
            );
        }
        let lib = match Library::embedded() {
            Ok(l) => l,
            Err(e) => {
                let status = PromptStatus::Unknown {
                    message: e.to_string(),
                    suggestions: Vec::new(),
                };
                return (status, Vec::new());
            }
        };
        let completions: Vec<String> = lib.search(p, 8).iter().map(|r| r.name.clone()).collect();
        let status = match lib.resolve(p) {
            Ok(m) => {
                let mut names: Vec<String> = Vec::new();
                for r in m.entries.iter().filter_map(|i| lib.records().get(*i)) {
                    if !names.contains(&r.name) && names.len() < 4 {
                        names.push(r.name.clone());
                    }
                }
                let via = m.resolution().map(|line| Via {
                    word: m.resolved_word().unwrap_or_default().to_owned(),
                    line,
                });
                PromptStatus::Matched {
                    names,
                    count: m.entries.len(),
                    via,
                }
            }
            Err(e) => PromptStatus::Unknown {
                message: e.to_string(),
                suggestions: telligram::suggest_prompts(lib, p, 6),
            },
        };
        (status, completions)
    }
}

pub fn is_silhouette_path(p: &str) -> bool {
    let l = p.to_ascii_lowercase();
    l.ends_with(".svg") || l.ends_with(".png")
}

/// The editor's own state.
#[derive(Default)]
pub struct EditorState {
    /// The prompt field's text and the silhouette it was last synced with
    /// (a change from elsewhere — open, drop, File — refills the field).
    prompt_text: String,
    prompt_synced: Option<Silhouette>,
    prompt_cache: Option<(String, PromptStatus, Vec<String>)>,
    /// An undo step was recorded for the text edit in progress (one per focus).
    text_session: bool,
}

/// What the user asked for in the editor panel; the app applies it.
#[derive(Clone, Debug, PartialEq)]
pub enum EditorAction {
    /// The text changed; `before` is the layout before the first keystroke of this edit.
    TextChanged {
        before: LayoutDoc,
        record_undo: bool,
    },
    PromptChanged,
    ChooseSilhouetteFile,
    MoveLine {
        line: usize,
        up: bool,
    },
    RealignLine(usize),
    ResetLayout,
    Select(usize),
    SetPinned {
        letter: usize,
        pinned: bool,
    },
}

/// Facts about the current layout the editor shows.
pub struct EditorInfo<'a> {
    /// The letters in reading order with their pins and, while a run shows
    /// it, their readability (from the live run when there is one).
    pub letters: &'a [(char, bool, Option<f32>)],
    pub selected: Option<usize>,
    /// A run is active: text and prompt are locked.
    pub locked: bool,
    /// Why the layout cannot be shown, if it cannot.
    pub layout_error: Option<&'a str>,
}

/// The left panel.
pub fn editor_ui(
    ui: &mut Ui,
    st: &mut EditorState,
    doc: &mut Project,
    info: &EditorInfo<'_>,
) -> Vec<EditorAction> {
    let mut actions = Vec::new();
    ui.add_enabled_ui(!info.locked, |ui| {
        text_ui(ui, st, doc, info, &mut actions);
        ui.add_space(6.0);
        prompt_ui(ui, st, doc, &mut actions);
    });
    if info.locked {
        ui.weak("Stop the run to edit the text or the prompt.");
    }
    ui.add_space(6.0);
    ui.add_enabled_ui(!info.locked, |ui| lines_ui(ui, &doc.run.text, &mut actions));
    ui.add_space(6.0);
    letters_ui(ui, info, &mut actions);
    actions
}

fn text_ui(
    ui: &mut Ui,
    st: &mut EditorState,
    doc: &mut Project,
    info: &EditorInfo<'_>,
    actions: &mut Vec<EditorAction>,
) {
    let label = ui.strong("Text");
    let before = LayoutDoc::of(doc);
    let out = TextEdit::multiline(&mut doc.run.text)
        .hint_text("Type a word, e.g. CAMEL (Enter for a new line)")
        .desired_rows(3)
        .desired_width(f32::INFINITY)
        .show(ui);
    let r = out.response.response.labelled_by(label.id);
    if r.changed() {
        actions.push(EditorAction::TextChanged {
            before,
            record_undo: !st.text_session,
        });
        st.text_session = true;
    }
    if r.lost_focus() || !r.has_focus() {
        st.text_session = false;
    }
    if let Some(e) = info.layout_error {
        ui.colored_label(ERROR, e);
    }
}

fn prompt_ui(ui: &mut Ui, st: &mut EditorState, doc: &mut Project, actions: &mut Vec<EditorAction>) {
    if st.prompt_synced.as_ref() != Some(&doc.run.silhouette) {
        st.prompt_text = doc.run.silhouette.typed();
        st.prompt_synced = Some(doc.run.silhouette.clone());
    }
    let label = ui.strong("Prompt");
    ui.horizontal(|ui| {
        let r = ui
            .add(
                TextEdit::singleline(&mut st.prompt_text)
                    .hint_text("camel, elephant, violin...")
                    .desired_width(ui.available_width() - 60.0),
            )
            .labelled_by(label.id);
        if r.changed() {
            doc.run.silhouette = Silhouette::from_typed(&st.prompt_text);
            st.prompt_synced = Some(doc.run.silhouette.clone());
            actions.push(EditorAction::PromptChanged);
        }
        if ui
            .button("File")
            .on_hover_text("Use a silhouette from an SVG or PNG file")
            .clicked()
        {
            actions.push(EditorAction::ChooseSilhouetteFile);
        }
    });
    // Cached per prompt and prior model.
    let key = format!("{}\n{}", st.prompt_text, doc.run.params.prior.model);
    let fresh = !matches!(&st.prompt_cache, Some((k, _, _)) if k == &key);
    if fresh {
        let (status, completions) = PromptStatus::under(&st.prompt_text, &doc.run.params.prior.model);
        st.prompt_cache = Some((key, status, completions));
    }
    let Some((_, status, completions)) = &st.prompt_cache else {
        return;
    };
    let mut pick = None;
    match status {
        PromptStatus::Empty => {
            ui.weak("Name a figure, or choose a silhouette file.");
        }
        PromptStatus::File { exists: true } => {
            ui.colored_label(OK, "Silhouette from the file");
        }
        PromptStatus::File { exists: false } => {
            ui.colored_label(ERROR, "No such silhouette file");
        }
        PromptStatus::Matched { names, count, via } => {
            ui.colored_label(
                OK,
                matched_line(st.prompt_text.trim(), names, *count, via.as_ref()),
            )
            .on_hover_text(via.as_ref().map_or("", |v| v.line.as_str()));
        }
        PromptStatus::Neural { model } => {
            ui.colored_label(OK, format!("Neural prior: {model}"));
        }
        PromptStatus::Unknown { message, suggestions } => {
            ui.colored_label(ERROR, message);
            pick = chips_ui(ui, "Did you mean", suggestions);
        }
    }
    let exact = matches!(status, PromptStatus::Neural { .. })
        || matches!(status, PromptStatus::Matched { names, .. } if names.iter().any(|n| n.eq_ignore_ascii_case(st.prompt_text.trim())));
    if !exact && pick.is_none() {
        pick = chips_ui(ui, "Matches", completions);
    }
    if let Some(p) = pick {
        doc.run.silhouette = Silhouette::Prompt(p);
        actions.push(EditorAction::PromptChanged);
    }
}

/// "3 silhouettes: violin, …", or for a prompt WordNet led elsewhere
/// "cello, as violin: 3 silhouettes" (the whole walk shows on hover; no
/// arrow: the app's UI font has none).
pub fn matched_line(prompt: &str, names: &[String], count: usize, via: Option<&Via>) -> String {
    let plural = if count == 1 { "" } else { "s" };
    match via {
        Some(v) => format!("{prompt}, as {}: {count} silhouette{plural}", v.word),
        None => format!("{count} silhouette{plural}: {}", names.join(", ")),
    }
}

/// Clickable prompt names; returns the one clicked.
fn chips_ui(ui: &mut Ui, title: &str, names: &[String]) -> Option<String> {
    if names.is_empty() {
        return None;
    }
    let mut picked = None;
    ui.horizontal_wrapped(|ui| {
        ui.weak(format!("{title}:"));
        for n in names {
            if ui.small_button(n).clicked() {
                picked = Some(n.clone());
            }
        }
    });
    picked
}

fn lines_ui(ui: &mut Ui, text: &str, actions: &mut Vec<EditorAction>) {
    let lines = telligram::text_lines(text);
    ui.horizontal(|ui| {
        ui.strong("Lines");
        if ui
            .button("Reset layout")
            .on_hover_text("Realign every line: drop all hand-placed poses")
            .clicked()
        {
            actions.push(EditorAction::ResetLayout);
        }
    });
    let n = lines.len();
    for (i, line) in lines.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.monospace(format!("{:>2} {}", i + 1, line));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui.add_enabled(i + 1 < n, egui::Button::new("Down")).clicked() {
                    actions.push(EditorAction::MoveLine { line: i, up: false });
                }
                if ui.add_enabled(i > 0, egui::Button::new("Up")).clicked() {
                    actions.push(EditorAction::MoveLine { line: i, up: true });
                }
                if ui
                    .button("Realign")
                    .on_hover_text("Put this line's letters back in the automatic layout")
                    .clicked()
                {
                    actions.push(EditorAction::RealignLine(i));
                }
            });
        });
    }
}

fn letters_ui(ui: &mut Ui, info: &EditorInfo<'_>, actions: &mut Vec<EditorAction>) {
    ui.strong("Letters");
    if info.letters.is_empty() {
        ui.weak("No letters yet.");
        return;
    }
    ui.weak("Click to select; pinned letters do not move. The percentage is how well the letter reads now (the readability scorer).");
    egui::Grid::new("letters")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| {
            for (i, (ch, pinned, readability)) in info.letters.iter().enumerate() {
                let text = RichText::new(format!("{:>2}  {ch}", i + 1)).monospace();
                if ui.selectable_label(info.selected == Some(i), text).clicked() {
                    actions.push(EditorAction::Select(i));
                }
                let mut p = *pinned;
                if ui.checkbox(&mut p, format!("Pin {ch} ({})", i + 1)).changed() {
                    actions.push(EditorAction::SetPinned { letter: i, pinned: p });
                }
                match readability {
                    Some(r) => {
                        ui.colored_label(readability_color(*r), format!("{:.0}%", r * 100.0))
                            .on_hover_text(format!(
                                "Letter {} ({ch}) reads at {:.0}% to the readability scorer",
                                i + 1,
                                r * 100.0
                            ));
                    }
                    None => {
                        ui.weak("–");
                    }
                }
                ui.end_row();
            }
        });
}

/// Green when a letter reads well, amber when it is slipping, red when it no
/// longer reads.
pub fn readability_color(r: f32) -> egui::Color32 {
    if r >= 0.8 {
        egui::Color32::from_rgb(30, 140, 60)
    } else if r >= 0.5 {
        egui::Color32::from_rgb(200, 130, 0)
    } else {
        egui::Color32::from_rgb(200, 40, 40)
    }
}

/// Letters per line (what reading-order indices each line owns).
pub fn line_letter_counts(text: &str) -> Vec<usize> {
    telligram::text_lines(text)
        .iter()
        .map(|l| l.chars().filter(|c| !c.is_whitespace()).count())
        .collect()
}

/// Moves line `line` up or down by one. Hand-set poses move with their line:
/// each keeps its offset from where the automatic layout puts the letter.
pub fn move_line(
    doc: &LayoutDoc,
    line: usize,
    up: bool,
    font: &SkeletonFont,
    params: &LayoutParams,
) -> Option<LayoutDoc> {
    let lines = telligram::text_lines(&doc.text);
    let other = if up { line.checked_sub(1)? } else { line + 1 };
    if other >= lines.len() || line >= lines.len() {
        return None;
    }
    let mut order: Vec<usize> = (0..lines.len()).collect();
    order.swap(line, other);
    let text = order.iter().map(|&i| lines[i]).collect::<Vec<_>>().join("\n");
    // Old reading-order index of every letter in the new order.
    let counts = line_letter_counts(&doc.text);
    let starts: Vec<usize> = counts
        .iter()
        .scan(0, |acc, c| {
            let s = *acc;
            *acc += c;
            Some(s)
        })
        .collect();
    let old_index: Vec<usize> = order
        .iter()
        .flat_map(|&l| starts[l]..starts[l] + counts[l])
        .collect();
    let auto = |t: &str| telligram::layout(t, font, params, usize::MAX, &[]).ok();
    let (auto_old, auto_new) = (auto(&doc.text), auto(&text));
    let overrides = old_index
        .iter()
        .enumerate()
        .map(|(new_k, &old_k)| {
            let o = doc.overrides.get(old_k).copied().flatten()?;
            let shift = match (&auto_old, &auto_new) {
                (Some(a), Some(b)) => {
                    let (pa, pb) = (a.letters.get(old_k)?.pose, b.letters.get(new_k)?.pose);
                    (pb.tx - pa.tx, pb.ty - pa.ty)
                }
                _ => (0.0, 0.0),
            };
            Some(Pose {
                tx: o.tx + shift.0,
                ty: o.ty + shift.1,
                ..o
            })
        })
        .collect();
    let pins = old_index
        .iter()
        .map(|&k| doc.pins.get(k).copied().unwrap_or(false))
        .collect();
    Some(LayoutDoc {
        text,
        overrides,
        pins,
    })
}

/// Drops the hand-set poses of one line's letters.
pub fn realign_line(doc: &LayoutDoc, line: usize) -> LayoutDoc {
    let counts = line_letter_counts(&doc.text);
    let start: usize = counts.iter().take(line).sum();
    let end = start + counts.get(line).copied().unwrap_or(0);
    let mut out = doc.clone();
    for k in start..end.min(out.overrides.len()) {
        out.overrides[k] = None;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_prompt_through_wordnet_says_where_it_went() {
        let (status, _) = PromptStatus::of("cello");
        let PromptStatus::Matched { names, count, via } = &status else {
            panic!("cello resolves: {status:?}")
        };
        let via = via.as_ref().expect("cello goes through WordNet");
        assert_eq!(via.word, "violin");
        assert!(via.line.contains("sister term"), "{}", via.line);
        let line = matched_line("cello", names, *count, Some(via));
        assert_eq!(line, format!("cello, as violin: {count} silhouettes"));
        let (status, _) = PromptStatus::of("camel");
        assert!(
            matches!(status, PromptStatus::Matched { via: None, .. }),
            "{status:?}"
        );
        assert_eq!(
            matched_line("camel", &["camel".into()], 1, None),
            "1 silhouette: camel"
        );
    }

    fn font() -> SkeletonFont {
        SkeletonFont::embedded(LayoutParams::default().joint_spacing).unwrap()
    }

    #[test]
    fn moving_a_line_carries_its_poses_and_pins() {
        let p = LayoutParams::default();
        let f = font();
        let auto = telligram::layout("AB\nCDE", &f, &p, 40, &[]).unwrap();
        let a0 = auto.letters[0].pose;
        let hand = Pose {
            tx: a0.tx + 0.05,
            ..a0
        };
        let doc = LayoutDoc {
            text: "AB\nCDE".into(),
            overrides: vec![Some(hand)],
            pins: vec![false, true],
        };
        let moved = move_line(&doc, 0, false, &f, &p).unwrap();
        assert_eq!(moved.text, "CDE\nAB");
        assert_eq!(moved.overrides.len(), 5);
        assert!(moved.overrides[..3].iter().all(Option::is_none));
        let new_auto = telligram::layout("CDE\nAB", &f, &p, 40, &[]).unwrap();
        let o = moved.overrides[3].unwrap();
        assert!((o.tx - (new_auto.letters[3].pose.tx + 0.05)).abs() < 1e-9);
        assert!((o.ty - new_auto.letters[3].pose.ty).abs() < 1e-9);
        assert_eq!(moved.pins, vec![false, false, false, false, true]);
        assert!(move_line(&doc, 0, true, &f, &p).is_none());
        let back = move_line(&moved, 1, true, &f, &p).unwrap();
        assert_eq!(back.text, doc.text);
    }

    #[test]
    fn realign_clears_one_line() {
        let pose = Some(Pose::new(0.5, 0.5, 0.02, 0.02, 0.0));
        let doc = LayoutDoc {
            text: "AB\nCD".into(),
            overrides: vec![pose, pose, pose, pose],
            pins: vec![],
        };
        let r = realign_line(&doc, 1);
        assert_eq!(r.overrides, vec![pose, pose, None, None]);
    }
}

//! The loss plot: every term against the iteration (egui_plot).

use egui::{Color32, RichText, Ui};
use egui_plot::{Line, Plot, PlotPoint};
use telligram::Losses;

/// Most points kept per series; beyond it every other point is dropped.
const MAX_POINTS: usize = 20_000;

/// The loss terms received so far, one series each.
#[derive(Clone, Debug, Default)]
pub struct LossHistory {
    series: [Vec<PlotPoint>; 8],
    last_iteration: Option<usize>,
}

const NAMES: [&str; 8] = [
    "total", "vsd", "overlap", "single", "area", "read", "clear", "inside",
];

/// One colour per series, shared by the curves and the legend above them:
/// the engine's palette, in its order.
fn colors() -> [Color32; 8] {
    std::array::from_fn(|i| {
        let [r, g, b] = telligram::palette_color(i);
        Color32::from_rgb(r, g, b)
    })
}

impl LossHistory {
    /// Adds one iteration; a smaller iteration than the last (a reset) starts over.
    pub fn push(&mut self, iteration: usize, l: &Losses) {
        if self.last_iteration.is_some_and(|last| iteration <= last) {
            if self.last_iteration == Some(iteration) {
                return;
            }
            self.clear();
        }
        self.last_iteration = Some(iteration);
        let x = iteration as f64;
        for (s, y) in self.series.iter_mut().zip([
            l.total, l.vsd, l.overlap, l.single, l.area, l.read, l.clear, l.inside,
        ]) {
            s.push(PlotPoint::new(x, if y.is_finite() { y } else { 0.0 }));
            if s.len() > MAX_POINTS {
                *s = s.iter().step_by(2).copied().collect();
            }
        }
    }

    pub fn clear(&mut self) {
        for s in &mut self.series {
            s.clear();
        }
        self.last_iteration = None;
    }

    pub fn len(&self) -> usize {
        self.series[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The plot panel.
pub fn loss_plot_ui(ui: &mut Ui, history: &LossHistory) {
    if history.is_empty() {
        ui.weak("Losses appear here once Stage 1 runs.");
        return;
    }
    // The legend sits above the plot, never over the curves.
    // Each entry (swatch, name and value) wraps as one, never split.
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 3.0;
        for ((name, color), s) in NAMES.iter().zip(colors()).zip(&history.series) {
            let last = s.last().map_or(0.0, |p| p.y);
            ui.horizontal(|ui| {
                let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 4.0), egui::Sense::hover());
                ui.painter().rect_filled(rect, 1.0, color);
                ui.label(RichText::new(format!("{name} {last:.3}")).small());
            });
            ui.add_space(4.0);
        }
    });
    Plot::new("losses")
        .height(ui.available_height().max(80.0))
        .allow_scroll(false)
        .x_axis_label("iteration")
        .show(ui, |plot| {
            for ((name, color), s) in NAMES.iter().zip(colors()).zip(&history.series) {
                plot.line(Line::new(*name, s.as_slice()).color(color));
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reset_starts_over() {
        let mut h = LossHistory::default();
        let l = Losses::default();
        h.push(1, &l);
        h.push(2, &l);
        h.push(2, &l);
        assert_eq!(h.len(), 2);
        h.push(0, &l);
        assert_eq!(h.len(), 1);
    }
}

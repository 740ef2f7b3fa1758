//! [`Controls`]: the four settings a designer moves — *Figure ↔ Legibility*,
//! *Fill*, *Weight* and *Variation* — and the one place they become
//! [`Params`] fields and a run's seed. The app's controls, the CLI's
//! `--figure`, `--fill`, `--weight`, `--variation` and the project file all
//! go through [`Controls::apply`] and read back with [`Controls::from_run`].
//!
//! The default point is the defaults: `Controls::default()` applied to
//! `Params::default()` changes nothing. The ends (README, "Controls"):
//!
//! | control | 0 | default | 1 |
//! |---|---|---|---|
//! | `figure` | `lambda_clear` 0.1 (letters kept apart: no stroke across a neighbour), `lambda_inside` 0, and below 0.5 the run starts from the row (`figure_start` off) | 0.5: the defaults | `lambda_read` 0, `lambda_inside` 0, `limit_stiffness` 0 (no readability force, letters may lie over each other, no pose limits) |
//! | `fill` | `stage2.fill` 0 (thin strokes) | `stage2.fill`'s default | `stage2.fill` 1 (filled) |
//! | `weight` | `stage2.radius_factors` ×½ | 0.5: the defaults | `stage2.radius_factors` ×2 |
//!
//! `variation` is the run's seed.
//!
//! ```
//! use telligram::{Controls, Params};
//! let mut p = Params::default();
//! Controls { figure: 1.0, ..Controls::default() }.apply(&mut p);
//! assert_eq!(p.stage1.lambda_read, 0.0);
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::params::Params;
use crate::run::Run;

/// A designer's four controls. Each of `figure`, `fill` and `weight` runs
/// from 0 to 1; `variation` is any seed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Controls {
    /// Figure ↔ Legibility: 0 puts legibility first, 1 the figure first, 0.5
    /// is the defaults. Moves the clearance between letters, the readability
    /// weight and the pose limits (module docs).
    pub figure: f64,
    /// Strokes ↔ filled: `stage2.fill`.
    pub fill: f64,
    /// Stroke thickness of the final letters: 0 draws them at half the default
    /// width (`stage2.radius_factors` ×½), 1 at twice it, 0.5 as the defaults.
    /// Stage 1's stroke (`layout.stroke_radius`, the width the figure is
    /// formed with) is left as it is.
    pub weight: f64,
    /// Which variation: the run's seed.
    pub variation: u64,
}

/// One of the three controls that read from `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Figure ↔ Legibility ([`Controls::figure`]).
    Figure,
    /// Strokes ↔ filled ([`Controls::fill`]).
    Fill,
    /// Stroke thickness ([`Controls::weight`]).
    Weight,
}

impl Control {
    /// Every one, in the order the app shows them.
    pub const ALL: [Control; 3] = [Control::Figure, Control::Fill, Control::Weight];

    /// Its name: the CLI's flag without `--` and the project file's key.
    pub fn name(self) -> &'static str {
        match self {
            Control::Figure => "figure",
            Control::Fill => "fill",
            Control::Weight => "weight",
        }
    }

    /// What it does, for a hover text or `--help`.
    pub fn doc(self) -> &'static str {
        match self {
            Control::Figure => {
                "0 legibility first (letters kept apart, no stroke across a neighbour), 1 the figure \
                 first (no readability force, no pose limits); 0.5 is the defaults"
            }
            Control::Fill => "0 draws each letter as its stroke, 1 fills its region but for thin white lines in its own gaps (stage2.fill)",
            Control::Weight => {
                "Stroke thickness of the final letters: 0 half the default width, 1 twice it \
                 (stage2.radius_factors)"
            }
        }
    }

    /// Its value in `c`.
    pub fn get(self, c: &Controls) -> f64 {
        match self {
            Control::Figure => c.figure,
            Control::Fill => c.fill,
            Control::Weight => c.weight,
        }
    }

    /// Sets its value in `c`.
    pub fn set(self, c: &mut Controls, v: f64) {
        match self {
            Control::Figure => c.figure = v,
            Control::Fill => c.fill = v,
            Control::Weight => c.weight = v,
        }
    }

    /// Writes this control alone at `v` into `params` (clamped to [0, 1]):
    /// the fields the module docs' table names on its row, the others left
    /// alone.
    pub fn apply(self, v: f64, params: &mut Params) {
        match self {
            Control::Figure => apply_figure(v, params),
            Control::Fill => apply_fill(v, params),
            Control::Weight => apply_weight(v, params),
        }
    }

    /// Whether Stage 1 reads what it writes (so a change needs a new Stage 1
    /// run; otherwise Stage 2 again is enough).
    pub fn moves_stage1(self) -> bool {
        self == Control::Figure
    }
}

/// A named Figure, Fill and Weight that ships with Telligram: the app's
/// preset list starts with these, the CLI takes `--preset NAME` and a batch
/// job `"preset"`. Their quality set numbers are in the README ("Presets").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShippedPreset {
    /// Its name, as the app lists it and `--preset` takes it.
    pub name: &'static str,
    /// [`Controls::figure`].
    pub figure: f64,
    /// [`Controls::fill`].
    pub fill: f64,
    /// [`Controls::weight`].
    pub weight: f64,
    /// What it is for, in a line.
    pub doc: &'static str,
}

/// The shipped presets, legibility first to figure first. "Balanced" is the
/// defaults.
pub const PRESETS: [ShippedPreset; 3] = [
    ShippedPreset {
        name: "Legible",
        figure: 0.0,
        fill: 0.0,
        weight: 0.1,
        doc: "letters first: kept apart (no stroke across a neighbour), each drawn as a thin stroke \
              (0.37-0.49 of Stage 1's at its size), unfilled",
    },
    ShippedPreset {
        name: "Balanced",
        figure: 0.5,
        fill: 0.6,
        weight: 0.5,
        doc: "the defaults",
    },
    ShippedPreset {
        name: "Figure first",
        figure: 0.75,
        fill: 1.0,
        weight: 0.5,
        doc: "the figure first: a quarter of the readability force, no interior term, letters filling their regions",
    },
];

impl ShippedPreset {
    /// The shipped preset of this name (case and spaces ignored, so
    /// `figure-first` names "Figure first"); the error lists them.
    pub fn named(name: &str) -> Result<ShippedPreset> {
        let key = |s: &str| {
            s.chars()
                .filter(|c| c.is_alphanumeric())
                .flat_map(char::to_lowercase)
                .collect::<String>()
        };
        PRESETS
            .iter()
            .find(|p| key(p.name) == key(name))
            .copied()
            .ok_or_else(|| {
                let names: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
                Error::param(
                    "preset",
                    format!(
                        "there is no preset \"{name}\"; the presets are {}",
                        names.join(", ")
                    ),
                )
            })
    }

    /// `to` with this preset's Figure, Fill and Weight (the variation stays).
    pub fn applied_to(&self, to: &Controls) -> Controls {
        Controls {
            figure: self.figure,
            fill: self.fill,
            weight: self.weight,
            variation: to.variation,
        }
    }
}

/// `stage1.lambda_clear` at the legibility end (README, "Letters kept apart":
/// at Legible's fill and weight 0.1 reads 53.3 % in place on seed 0, 0.03
/// 42.7 %, for about the same figure).
const LEGIBLE_CLEAR: f64 = 0.1;
/// Before the clearance term, the legibility half lowered `w_sem` to this
/// share of its default at 0 (and tightened the pose limits): a project saved
/// then still reads back on that side.
const OLD_LEGIBLE_W_SEM: f64 = 0.25;
/// The factor on `stage2.radius_factors` at `weight` 1 (its inverse at 0).
const WEIGHT_RANGE: f64 = 2.0;

impl Default for Controls {
    fn default() -> Self {
        Controls {
            figure: 0.5,
            fill: Params::default().stage2.fill,
            weight: 0.5,
            variation: 0,
        }
    }
}

impl Controls {
    /// Checks that `figure`, `fill` and `weight` are numbers in `[0, 1]`; the
    /// error names the control and the range.
    pub fn validate(&self) -> Result<()> {
        Control::ALL
            .iter()
            .try_for_each(|c| check_unit(c.name(), c.get(self)))
    }

    /// Writes the controls into `params` (every field the table in the module
    /// docs names; the others are left alone). Out-of-range values are
    /// clamped; call [`validate`](Self::validate) first to reject them.
    pub fn apply(&self, params: &mut Params) {
        for c in Control::ALL {
            c.apply(c.get(self), params);
        }
    }

    /// [`apply`](Self::apply) to the run's params, and `variation` as its seed.
    pub fn apply_to_run(&self, run: &mut Run) {
        self.apply(&mut run.params);
        run.seed = self.variation;
    }

    /// The controls a run's params and seed correspond to: the inverse of
    /// [`apply_to_run`](Self::apply_to_run) where the params lie on the
    /// controls' curves, and the nearest reading otherwise (for the figure:
    /// `lambda_read` below its default reads on the figure side, else `w_sem`
    /// below its default on the legibility side, else 0.5).
    pub fn from_run(run: &Run) -> Self {
        let p = &run.params;
        Controls {
            figure: figure_of(p),
            fill: clamp_unit(p.stage2.fill),
            weight: weight_of(p),
            variation: run.seed,
        }
    }
}

/// `name` must be a finite number in [0, 1].
fn check_unit(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(Error::param(name, format!("must be between 0 and 1, got {v}")))
    }
}

fn clamp_unit(v: f64) -> f64 {
    if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// Below 0.5 (`s` = 1 − 2·figure, 0 → 1): the run starts from the row, not
/// in the figure, the clearance term rises linearly to `LEGIBLE_CLEAR` and
/// the interior term falls linearly to 0 (with the clearance term at 0.1 it
/// cost *Legible* 2.4 points of the own crops and 6 of the final top-5 for
/// 0.4 in place: README, "Presets"),
/// the rest at the defaults (the earlier legibility half,
/// a weaker pull to the figure and tighter pose limits, read no better on the
/// quality set: README, "Presets"). Above 0.5 (`t` = 2·figure − 1, 0 → 1):
/// the readability weight falls as (1 − t)², through the sweep's measured
/// points 20, 5 (at 0.75) and 0, the interior term's weight linearly to 0 at
/// 0.75 (letters may lie over each other again: at 0.75 a quarter of it cost
/// *Figure first* 0.043 of the final IoU and 2 points of the final top-5 for
/// 4 points in place, README, "Presets") and the limits' stiffness to 0 (the
/// sweep's `no-read-no-limits` point).
fn apply_figure(figure: f64, p: &mut Params) {
    let d = Params::default().stage1;
    let f = clamp_unit(figure);
    let s1 = &mut p.stage1;
    s1.w_sem = d.w_sem;
    s1.max_rotation = d.max_rotation;
    s1.max_aspect = d.max_aspect;
    s1.max_shear = d.max_shear;
    // The legibility half starts from the row: started in the figure, the
    // Legible preset read 33.2 % in place against 49.4 % from the row.
    s1.figure_start = f >= 0.5;
    if f <= 0.5 {
        let s = 1.0 - 2.0 * f;
        s1.lambda_clear = d.lambda_clear + (LEGIBLE_CLEAR - d.lambda_clear) * s;
        s1.lambda_inside = d.lambda_inside * (1.0 - s);
        s1.lambda_read = d.lambda_read;
        s1.limit_stiffness = d.limit_stiffness;
    } else {
        let t = 2.0 * f - 1.0;
        s1.lambda_clear = d.lambda_clear;
        s1.lambda_read = d.lambda_read * (1.0 - t) * (1.0 - t);
        s1.lambda_inside = d.lambda_inside * (1.0 - 2.0 * t).max(0.0);
        s1.limit_stiffness = d.limit_stiffness * (1.0 - t);
    }
}

fn figure_of(p: &Params) -> f64 {
    let d = Params::default().stage1;
    let s1 = &p.stage1;
    let f = if d.lambda_read > 0.0 && s1.lambda_read < d.lambda_read {
        let t = 1.0 - (s1.lambda_read.max(0.0) / d.lambda_read).sqrt();
        0.5 + t / 2.0
    } else if s1.lambda_clear > d.lambda_clear {
        let s = (s1.lambda_clear - d.lambda_clear) / (LEGIBLE_CLEAR - d.lambda_clear);
        0.5 - s.min(1.0) / 2.0
    } else if d.w_sem > 0.0 && s1.w_sem < d.w_sem {
        let s = (1.0 - s1.w_sem.max(0.0) / d.w_sem) / (1.0 - OLD_LEGIBLE_W_SEM);
        0.5 - s.min(1.0) / 2.0
    } else {
        0.5
    };
    clamp_unit(f)
}

fn apply_fill(fill: f64, p: &mut Params) {
    p.stage2.fill = clamp_unit(fill);
}

/// `stage2.radius_factors` = the default factors × `WEIGHT_RANGE`^(2·weight − 1).
fn apply_weight(weight: f64, p: &mut Params) {
    let k = WEIGHT_RANGE.powf(2.0 * clamp_unit(weight) - 1.0);
    p.stage2.radius_factors = Params::default()
        .stage2
        .radius_factors
        .iter()
        .map(|r| r * k)
        .collect();
}

fn weight_of(p: &Params) -> f64 {
    let d = Params::default().stage2.radius_factors;
    match (p.stage2.radius_factors.first(), d.first()) {
        (Some(&r), Some(&r0)) if r > 0.0 && r0 > 0.0 => clamp_unit(0.5 + (r / r0).log(WEIGHT_RANGE) / 2.0),
        _ => 0.5,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-9, "{a} != {b}");
    }

    fn applied(c: Controls) -> Params {
        let mut p = Params::default();
        c.apply(&mut p);
        p
    }

    #[test]
    fn balanced_is_the_defaults_and_presets_are_found_by_name() {
        let balanced = ShippedPreset::named("balanced").unwrap();
        assert_eq!(balanced.applied_to(&Controls::default()), Controls::default());
        assert_eq!(ShippedPreset::named("figure-first").unwrap().name, "Figure first");
        assert_eq!(ShippedPreset::named("Figure First").unwrap().fill, 1.0);
        let err = ShippedPreset::named("bold").unwrap_err().to_string();
        assert!(
            err.contains("\"bold\"") && err.contains("Legible, Balanced, Figure first"),
            "{err}"
        );
        for p in PRESETS {
            let c = p.applied_to(&Controls {
                variation: 7,
                ..Controls::default()
            });
            c.validate().unwrap();
            assert_eq!(c.variation, 7);
        }
        // Legible draws thin strokes, figure first has less readability force.
        let d = Params::default().stage1;
        let legible = applied(
            ShippedPreset::named("legible")
                .unwrap()
                .applied_to(&Controls::default()),
        );
        assert_eq!(legible.stage2.fill, 0.0);
        assert!(legible.stage1.lambda_clear > d.lambda_clear);
        assert!(!legible.stage1.figure_start, "Legible starts from the row");
        assert_eq!(legible.stage1.lambda_inside, 0.0);
        let mut rest = legible.stage1.clone();
        rest.lambda_clear = d.lambda_clear;
        rest.lambda_inside = d.lambda_inside;
        rest.figure_start = d.figure_start;
        assert_eq!(
            rest, d,
            "Legible moves only the clearance, the interior term and the start in Stage 1"
        );
        let figure = applied(
            ShippedPreset::named("figure first")
                .unwrap()
                .applied_to(&Controls::default()),
        );
        assert!(figure.stage1.lambda_read < d.lambda_read);
        assert_eq!(figure.stage2.fill, 1.0);
    }

    #[test]
    fn the_default_controls_are_the_default_params() {
        assert_eq!(applied(Controls::default()), Params::default());
        let run = Run::default();
        assert_eq!(Controls::from_run(&run), Controls::default());
        let mut again = Run::default();
        Controls::default().apply_to_run(&mut again);
        assert_eq!(again, run);
    }

    #[test]
    fn the_figure_ends_give_the_documented_params() {
        let legible = applied(Controls {
            figure: 0.0,
            ..Controls::default()
        });
        let s = &legible.stage1;
        close(s.lambda_clear, 0.1);
        close(s.lambda_inside, 0.0);
        close(s.w_sem, 120.0);
        close(s.lambda_read, 20.0);
        close(s.max_rotation, 20.0);
        close(s.limit_stiffness, 0.2);
        let quarter = applied(Controls {
            figure: 0.25,
            ..Controls::default()
        });
        close(quarter.stage1.lambda_clear, 0.05);
        assert!(!quarter.stage1.figure_start && !s.figure_start);
        let figure = applied(Controls {
            figure: 1.0,
            ..Controls::default()
        });
        let s = &figure.stage1;
        close(s.w_sem, 120.0);
        close(s.lambda_clear, 0.0);
        close(s.lambda_read, 0.0);
        close(s.lambda_inside, 0.0);
        close(s.limit_stiffness, 0.0);
        close(s.max_rotation, 20.0);
        // The sweep's read-5 point.
        let three_quarters = applied(Controls {
            figure: 0.75,
            ..Controls::default()
        });
        close(three_quarters.stage1.lambda_read, 5.0);
        close(three_quarters.stage1.lambda_inside, 0.0);
        let five_eighths = applied(Controls {
            figure: 0.625,
            ..Controls::default()
        });
        close(five_eighths.stage1.lambda_inside, 6.0);
        for end in [legible, figure] {
            end.validate().unwrap();
            let mut other = end.clone();
            other.stage1 = Params::default().stage1;
            other.stage2.fill = Params::default().stage2.fill;
            assert_eq!(other, Params::default(), "figure moves only stage1 fields");
        }
    }

    #[test]
    fn fill_and_weight_ends_give_the_documented_params() {
        let d = Params::default();
        let p = applied(Controls {
            fill: 0.0,
            weight: 0.0,
            ..Controls::default()
        });
        close(p.stage2.fill, 0.0);
        let half: Vec<f64> = d.stage2.radius_factors.iter().map(|r| r / 2.0).collect();
        assert_eq!(p.stage2.radius_factors, half);
        let p = applied(Controls {
            fill: 1.0,
            weight: 1.0,
            ..Controls::default()
        });
        close(p.stage2.fill, 1.0);
        let double: Vec<f64> = d.stage2.radius_factors.iter().map(|r| r * 2.0).collect();
        assert_eq!(p.stage2.radius_factors, double);
        assert_eq!(p.stage1, d.stage1);
        p.validate().unwrap();
    }

    #[test]
    fn controls_read_back_from_their_params() {
        for figure in [0.0, 0.2, 0.5, 0.7, 0.75, 1.0] {
            for (fill, weight) in [(0.0, 0.0), (0.3, 0.9), (1.0, 1.0)] {
                let c = Controls {
                    figure,
                    fill,
                    weight,
                    variation: 7,
                };
                let mut run = Run::default();
                c.apply_to_run(&mut run);
                let back = Controls::from_run(&run);
                close(back.figure, figure);
                close(back.fill, fill);
                close(back.weight, weight);
                assert_eq!(back.variation, 7);
            }
        }
        // A project saved when the legibility half lowered the semantic
        // weight (30 at 0, 75 at 0.25) still reads on that side.
        for (w_sem, figure) in [(30.0, 0.0), (75.0, 0.25)] {
            let mut run = Run::default();
            run.params.stage1.w_sem = w_sem;
            close(Controls::from_run(&run).figure, figure);
        }
    }

    #[test]
    fn invalid_controls_are_refused_by_name() {
        for (c, msg) in [
            (
                Controls {
                    figure: 1.5,
                    ..Controls::default()
                },
                "invalid parameter figure: must be between 0 and 1, got 1.5",
            ),
            (
                Controls {
                    fill: -0.1,
                    ..Controls::default()
                },
                "invalid parameter fill: must be between 0 and 1, got -0.1",
            ),
            (
                Controls {
                    weight: f64::NAN,
                    ..Controls::default()
                },
                "invalid parameter weight: must be between 0 and 1, got NaN",
            ),
        ] {
            assert_eq!(c.validate().unwrap_err().to_string(), msg);
            // Applying anyway never panics and keeps the params valid.
            applied(c).validate().unwrap();
        }
    }
}

//! The table of settings: one [`FieldSpec`] per [`Params`](super::Params)
//! leaf, with its doc, valid range and widget kind, and access to its value.
//!
//! The table is not written by hand: the `params!` macro below, invoked once
//! in `params.rs`, declares each section struct, its `Default` and its rows of
//! [`FIELDS`](super::FIELDS)
//! from one declaration per field. `Params::validate` checks every row's
//! range, the app's controls panel draws one widget per row, and a test
//! checks that every serialised leaf of `Params` has a row.

use super::Params;
use crate::error::{Error, Result};

/// One setting: where it is, what it means, what it accepts.
#[derive(Clone, Copy)]
pub struct FieldSpec {
    /// Dotted path as in the params file and in error messages, e.g. `"stage1.steps"`.
    pub path: &'static str,
    /// The field's doc comment, one entry per line.
    pub doc_lines: &'static [&'static str],
    /// What values it accepts and how it is edited.
    pub kind: Kind,
    /// Reads the value.
    pub get: fn(&Params) -> Value<'_>,
    /// Edits the value in place.
    pub get_mut: fn(&mut Params) -> ValueMut<'_>,
}

/// What a setting accepts and how it is edited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A whole number in `min..=max`.
    Count {
        /// The smallest allowed.
        min: usize,
        /// The largest allowed.
        max: usize,
        /// How the app edits it.
        widget: CountWidget,
    },
    /// A real number in `range`.
    Number {
        /// The values allowed.
        range: Range,
        /// How the app edits it.
        widget: NumberWidget,
    },
    /// On or off.
    Bool,
    /// One of a few named options (an enum; names as serde writes them).
    Choice {
        /// The options' serde names, in the order the app lists them.
        names: &'static [&'static str],
    },
    /// A colour as `#rrggbb`.
    Color,
    /// The prior: `embedded` or `torchscript:DIR` ([`super::PriorChoice`]).
    Prior,
    /// A font: the Hershey skeleton font, a shipped outline font, a font
    /// file's path or an installed family (`crate::SkeletonFont::load`).
    Font,
    /// A libtorch device: `cpu`, `cuda` or `cuda:N` ([`super::DeviceChoice`]).
    Device,
    /// A non-empty list of at most `max` numbers, each in `item`; `what` names one entry.
    Numbers {
        /// The values each entry may take.
        item: Range,
        /// What one entry is, for messages.
        what: &'static str,
        /// The most entries.
        max: usize,
    },
    /// A list of at most `max` non-empty strings (each at most
    /// `MAX_STRING_LEN` bytes); `what` names one entry.
    Strings {
        /// What one entry is, for messages.
        what: &'static str,
        /// The most entries.
        max: usize,
    },
}

/// The longest entry of a list of strings.
pub(crate) const MAX_STRING_LEN: usize = 256;
/// The longest `layout.font` accepted, bytes (a path).
pub(crate) const MAX_FONT_LEN: usize = 4096;

/// How a count is edited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CountWidget {
    /// A slider over `min..=max`.
    Slider,
    /// A drag value (for wide ranges).
    Drag,
}

/// How a number is edited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NumberWidget {
    /// A linear slider over the whole (finite) range.
    Slider,
    /// A logarithmic slider over the whole (finite, positive) range.
    Log,
    /// A drag value with this speed per point (for open-ended ranges).
    Drag(f64),
}

/// A closed range of reals, optionally open at `min`; `max` may be infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The lower bound.
    pub min: f64,
    /// The upper bound, included; may be infinite.
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
}

impl Range {
    /// The closed range `min..=max`.
    pub const fn new(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_exclusive: false,
        }
    }

    /// Finite and > 0.
    pub const POSITIVE: Range = Range {
        min: 0.0,
        max: f64::INFINITY,
        min_exclusive: true,
    };

    /// Finite and >= 0.
    pub const NON_NEGATIVE: Range = Range::new(0.0, f64::INFINITY);

    /// Whether `v` is finite and in the range.
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.min_exclusive {
            v > self.min
        } else {
            v >= self.min
        };
        v.is_finite() && above && v <= self.max
    }

    /// Checks `v`, with the message the range's shape calls for.
    pub fn check(&self, field: &str, v: f64) -> Result<()> {
        if self.contains(v) {
            return Ok(());
        }
        let reason = if self.max.is_infinite() && self.min == 0.0 {
            if self.min_exclusive {
                format!("must be a positive number, got {v}")
            } else {
                format!("must be zero or more, got {v}")
            }
        } else {
            format!("must be between {} and {}, got {v}", self.min, self.max)
        };
        Err(Error::param(field, reason))
    }
}

/// Checks a count against `min..=max`.
pub(crate) fn check_count(field: &str, v: usize, min: usize, max: usize) -> Result<()> {
    if (min..=max).contains(&v) {
        Ok(())
    } else {
        Err(Error::param(
            field,
            format!("must be between {min} and {max}, got {v}"),
        ))
    }
}

// Short constructors for the declarations in `params.rs`.

/// A count edited with a drag value.
pub(crate) const fn count(min: usize, max: usize) -> Kind {
    Kind::Count {
        min,
        max,
        widget: CountWidget::Drag,
    }
}

/// A count edited with a slider.
pub(crate) const fn count_slider(min: usize, max: usize) -> Kind {
    Kind::Count {
        min,
        max,
        widget: CountWidget::Slider,
    }
}

/// A number in `min..=max` edited with a linear slider.
pub(crate) const fn slider(min: f64, max: f64) -> Kind {
    Kind::Number {
        range: Range::new(min, max),
        widget: NumberWidget::Slider,
    }
}

/// A number in `min..=max` edited with a logarithmic slider.
pub(crate) const fn log_slider(min: f64, max: f64) -> Kind {
    Kind::Number {
        range: Range::new(min, max),
        widget: NumberWidget::Log,
    }
}

/// A number in `range` edited with a drag value of `speed` per point.
pub(crate) const fn drag(range: Range, speed: f64) -> Kind {
    Kind::Number {
        range,
        widget: NumberWidget::Drag(speed),
    }
}

/// A value as the table reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value<'a> {
    /// A count.
    Count(usize),
    /// A number.
    Number(f64),
    /// On or off.
    Bool(bool),
    /// The index into the kind's `names`.
    Choice(usize),
    /// A string setting (a colour's `#rrggbb`).
    Text(&'a str),
    /// A list of numbers.
    Numbers(&'a [f64]),
    /// A list of strings.
    Strings(&'a [String]),
    /// The prior.
    Prior(&'a super::PriorChoice),
    /// The device.
    Device(super::DeviceChoice),
}

/// A value as the table edits it.
pub enum ValueMut<'a> {
    /// A count.
    Count(&'a mut usize),
    /// A number.
    Number(&'a mut f64),
    /// On or off.
    Bool(&'a mut bool),
    /// An enum setting, edited by option index.
    Choice(&'a mut dyn Choice),
    /// A string setting (a colour's `#rrggbb`).
    Text(&'a mut String),
    /// A list of numbers.
    Numbers(&'a mut Vec<f64>),
    /// A list of strings.
    Strings(&'a mut Vec<String>),
    /// The prior.
    Prior(&'a mut super::PriorChoice),
    /// The device.
    Device(&'a mut super::DeviceChoice),
}

/// An enum setting: its options by index, in the order the app lists them.
pub trait Choice {
    /// The options' serde names.
    fn names(&self) -> &'static [&'static str];
    /// The index of the option set now.
    fn index(&self) -> usize;
    /// Selects option `i` (out of range: unchanged).
    fn set_index(&mut self, i: usize);
}

/// A Rust type the table can hold (the macro's accessors go through it).
pub(crate) trait FieldValue {
    fn value(&self) -> Value<'_>;
    fn value_mut(&mut self) -> ValueMut<'_>;
}

macro_rules! field_value {
    ($($ty:ty => $variant:ident($v:ident => $get:expr)),* $(,)?) => {$(
        impl FieldValue for $ty {
            fn value(&self) -> Value<'_> {
                let $v = self;
                Value::$variant($get)
            }
            fn value_mut(&mut self) -> ValueMut<'_> {
                ValueMut::$variant(self)
            }
        }
    )*};
}

field_value! {
    usize => Count(v => *v),
    f64 => Number(v => *v),
    bool => Bool(v => *v),
    String => Text(v => v.as_str()),
    Vec<f64> => Numbers(v => v.as_slice()),
    Vec<String> => Strings(v => v.as_slice()),
    super::PriorChoice => Prior(v => v),
    super::DeviceChoice => Device(v => *v),
}

/// Implements [`Choice`] and [`FieldValue`] for a fieldless enum, listing its
/// options in the given order with their serde names.
macro_rules! choice_enum {
    ($ty:ident { $($variant:ident = $name:literal),* $(,)? }) => {
        impl $ty {
            /// The options' serde names, in the order the app lists them.
            pub const NAMES: &'static [&'static str] = &[$($name),*];
            const ALL: &'static [$ty] = &[$($ty::$variant),*];
        }
        impl ::std::str::FromStr for $ty {
            type Err = String;
            /// The option of that serde name.
            fn from_str(s: &str) -> ::std::result::Result<Self, String> {
                Self::NAMES
                    .iter()
                    .position(|n| *n == s)
                    .map(|i| Self::ALL[i])
                    .ok_or_else(|| format!("expected one of {}", Self::NAMES.join(", ")))
            }
        }
        impl $crate::params::fields::Choice for $ty {
            fn names(&self) -> &'static [&'static str] {
                Self::NAMES
            }
            fn index(&self) -> usize {
                Self::ALL.iter().position(|v| v == self).unwrap_or(0)
            }
            fn set_index(&mut self, i: usize) {
                if let Some(v) = Self::ALL.get(i) {
                    *self = *v;
                }
            }
        }
        impl $crate::params::fields::FieldValue for $ty {
            fn value(&self) -> $crate::params::fields::Value<'_> {
                $crate::params::fields::Value::Choice($crate::params::fields::Choice::index(self))
            }
            fn value_mut(&mut self) -> $crate::params::fields::ValueMut<'_> {
                $crate::params::fields::ValueMut::Choice(self)
            }
        }
    };
}

/// Declares the settings: `Params`, one struct per section with its
/// `Default`, and the table `FIELDS`. Each field is written once:
///
/// ```text
/// /// Doc comment (becomes the rustdoc and the app's hover text).
/// name: type = default, kind;
/// ```
macro_rules! params {
    (
        $(#[$pmeta:meta])*
        pub struct $params:ident {
            $(
                $(#[doc = $sdoc:literal])*
                $sec:ident: $Sec:ident {
                    $(
                        $(#[doc = $doc:literal])*
                        $field:ident: $ty:ty = $default:expr, $kind:expr;
                    )*
                }
            )*
        }
    ) => {
        $(#[$pmeta])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
        #[serde(default, deny_unknown_fields)]
        pub struct $params {
            $($(#[doc = $sdoc])* pub $sec: $Sec,)*
        }

        $(
            $(#[doc = $sdoc])*
            #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
            #[serde(default, deny_unknown_fields)]
            pub struct $Sec {
                $(
                    $(#[doc = $doc])*
                    pub $field: $ty,
                )*
            }

            impl Default for $Sec {
                fn default() -> Self {
                    $Sec {
                        $($field: $default,)*
                    }
                }
            }
        )*

        /// Every setting, in declaration order (section by section).
        pub static FIELDS: &[$crate::params::fields::FieldSpec] = &[
            $($(
                $crate::params::fields::FieldSpec {
                    path: concat!(stringify!($sec), ".", stringify!($field)),
                    doc_lines: &[$($doc),*],
                    kind: $kind,
                    get: |p| $crate::params::fields::FieldValue::value(&p.$sec.$field),
                    get_mut: |p| $crate::params::fields::FieldValue::value_mut(&mut p.$sec.$field),
                },
            )*)*
        ];
    };
}

pub(crate) use {choice_enum, params};

impl FieldSpec {
    /// The section, e.g. `"stage1"`.
    pub fn section(&self) -> &'static str {
        self.path.split_once('.').map_or(self.path, |(s, _)| s)
    }

    /// The field's own name, e.g. `"steps"`.
    pub fn name(&self) -> &'static str {
        self.path.split_once('.').map_or(self.path, |(_, n)| n)
    }

    /// The doc comment as one paragraph.
    pub fn doc(&self) -> String {
        let lines: Vec<&str> = self.doc_lines.iter().map(|l| l.trim()).collect();
        lines.join(" ")
    }

    /// The label a user sees: the field's name, or `section name` where an
    /// earlier section has a field of the same name (`prior margin`).
    pub fn label(&self) -> String {
        let earlier = super::FIELDS
            .iter()
            .take_while(|f| f.path != self.path)
            .any(|f| f.name() == self.name());
        if earlier {
            format!("{} {}", self.section(), self.name())
        } else {
            self.name().to_owned()
        }
    }

    /// Checks this field of `p` against its kind.
    pub fn check(&self, p: &Params) -> Result<()> {
        let field = self.path;
        match (self.kind, (self.get)(p)) {
            (Kind::Count { min, max, .. }, Value::Count(v)) => check_count(field, v, min, max),
            (Kind::Number { range, .. }, Value::Number(v)) => range.check(field, v),
            (Kind::Bool, Value::Bool(_)) => Ok(()),
            (Kind::Choice { names }, Value::Choice(i)) if i < names.len() => Ok(()),
            (Kind::Color, Value::Text(s)) => super::parse_color(s)
                .map(|_| ())
                .ok_or_else(|| Error::param(field, format!("must be #rrggbb, got \"{s}\""))),
            (Kind::Font, Value::Text(s)) => {
                if s.len() > MAX_FONT_LEN || s.chars().any(char::is_control) {
                    Err(Error::param(
                        field,
                        format!("must be a font name or path of at most {MAX_FONT_LEN} bytes without control characters"),
                    ))
                } else {
                    Ok(())
                }
            }
            // Parsed as the settings loaded: any value is a valid one.
            (Kind::Prior, Value::Prior(_)) | (Kind::Device, Value::Device(_)) => Ok(()),
            (Kind::Numbers { item, what, max }, Value::Numbers(v)) => {
                if v.is_empty() {
                    return Err(Error::param(field, format!("needs at least one {what}")));
                }
                if v.len() > max {
                    return Err(Error::param(
                        field,
                        format!("has {} entries, more than the limit of {max} ({what}s)", v.len()),
                    ));
                }
                v.iter().try_for_each(|x| item.check(field, *x))
            }
            (Kind::Strings { what, max }, Value::Strings(v)) => {
                if v.len() > max {
                    Err(Error::param(
                        field,
                        format!("has {} entries, more than the limit of {max} ({what}s)", v.len()),
                    ))
                } else if v.iter().any(|s| s.trim().is_empty()) {
                    Err(Error::param(field, format!("has an empty {what}")))
                } else if v.iter().any(|s| s.len() > MAX_STRING_LEN) {
                    Err(Error::param(
                        field,
                        format!("has a {what} longer than {MAX_STRING_LEN} bytes"),
                    ))
                } else {
                    Ok(())
                }
            }
            (kind, value) => Err(Error::param(
                field,
                format!("table entry {kind:?} does not fit its value {value:?}"),
            )),
        }
    }
}

/// The table entry for `path`.
#[cfg(test)]
pub(crate) fn field(path: &str) -> Option<&'static FieldSpec> {
    super::FIELDS.iter().find(|f| f.path == path)
}

#[cfg(test)]
mod tests {
    use super::super::{Params, FIELDS};
    use super::*;

    /// Every leaf path of a JSON value (arrays are leaves).
    fn leaves(prefix: &str, v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    let path = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&path, v, out);
                }
            }
            _ => out.push(prefix.to_owned()),
        }
    }

    #[test]
    fn every_params_leaf_has_a_table_entry() {
        let json = serde_json::to_value(Params::default()).unwrap();
        let mut paths = Vec::new();
        leaves("", &json, &mut paths);
        assert!(paths.len() > 50, "{paths:?}");
        for p in &paths {
            assert!(field(p).is_some(), "{p} has no entry in params::FIELDS");
        }
        assert_eq!(paths.len(), FIELDS.len(), "an entry without a field");
    }

    #[test]
    fn every_entry_fits_its_value_and_has_a_doc() {
        let p = Params::default();
        for f in FIELDS {
            f.check(&p).unwrap_or_else(|e| panic!("{}: {e}", f.path));
            assert!(!f.doc().is_empty(), "{} has no doc", f.path);
            if let Kind::Number { range, widget } = f.kind {
                if widget == NumberWidget::Log {
                    assert!(range.min > 0.0, "{}: a log slider needs min > 0", f.path);
                }
                if !matches!(widget, NumberWidget::Drag(_)) {
                    assert!(range.max.is_finite(), "{}: a slider needs a finite range", f.path);
                }
            }
        }
    }

    #[test]
    fn labels_are_unique() {
        let mut labels: Vec<String> = FIELDS.iter().map(FieldSpec::label).collect();
        assert_eq!(field("prior.margin").unwrap().label(), "prior margin");
        assert_eq!(field("stage1.steps").unwrap().label(), "steps");
        labels.sort();
        let n = labels.len();
        labels.dedup();
        assert_eq!(labels.len(), n);
    }

    #[test]
    fn choice_names_are_the_serde_names() {
        let mut p = Params::default();
        for f in FIELDS {
            if let Kind::Choice { names } = f.kind {
                for (i, name) in names.iter().enumerate() {
                    match (f.get_mut)(&mut p) {
                        ValueMut::Choice(c) => c.set_index(i),
                        _ => panic!("{} is not a choice", f.path),
                    }
                    assert_eq!((f.get)(&p), Value::Choice(i));
                    let json = serde_json::to_value(&p).unwrap();
                    let (sec, key) = f.path.split_once('.').unwrap();
                    assert_eq!(json[sec][key], *name, "{}", f.path);
                }
            }
        }
    }

    #[test]
    fn set_through_the_table() {
        let mut p = Params::default();
        if let ValueMut::Count(v) = (field("stage1.steps").unwrap().get_mut)(&mut p) {
            *v = 7;
        }
        assert_eq!(p.stage1.steps, 7);
        assert_eq!((field("stage1.steps").unwrap().get)(&p), Value::Count(7));
    }
}

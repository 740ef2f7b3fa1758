//! The resource budget: a cheap estimate of the memory a run's params imply,
//! checked against the memory the machine has free before the work starts, so
//! that a setting too large for this machine is a message naming what to
//! lower — not an allocation failure (a panic or an abort) minutes later.
//!
//! The estimates are per part, in bytes, measured on the release build
//! (peak resident memory, README "Limits"):
//! - the embedded prior's silhouettes: three f32 copies of each mask while
//!   the prior is built and the square of one for the norms
//!   (`16 · M · resolution²`, M = silhouettes ×
//!   augmentations);
//! - Stage 1's buffers: per particle and letter a few f32 rasters at the
//!   semantic resolution;
//! - Stage 2 and the files: about 72 bytes per output pixel plus 4 per
//!   letter, and the PNG's RGBA pixmap twice.
//!
//! The memory free is the smallest of `MemAvailable` in `/proc/meminfo` and
//! what the cgroup (v2) still allows; [`BUDGET_ENV`] sets it instead (bytes,
//! or with a `K`, `M` or `G` suffix). Where neither is known, nothing is refused.

use crate::error::{Error, Result};
use crate::params::Params;

/// Overrides the memory the budget counts as free.
pub const BUDGET_ENV: &str = "TELLIGRAM_MEMORY_BUDGET";

/// What the process holds besides the parts (libtorch, the scorer, the library).
const BASE_BYTES: u64 = 300 << 20;

/// One part of a run's memory and the settings that size it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Part {
    pub(crate) what: &'static str,
    pub(crate) bytes: u64,
    /// The settings to lower, as the params name them.
    pub(crate) lower: &'static str,
}

/// The embedded prior's silhouettes: `silhouettes` base masks under
/// `prior.augmentations` at `stage1.resolution`.
pub(crate) fn prior(params: &Params, silhouettes: usize) -> Part {
    let m = silhouettes as u64 * params.prior.augmentations as u64;
    let res = params.stage1.resolution as u64;
    Part {
        what: "the prior's silhouettes",
        bytes: 16u64.saturating_mul(m).saturating_mul(res * res),
        lower: "prior.augmentations, prior.max_silhouettes or stage1.resolution",
    }
}

/// Stage 1's rasters for `letters` letters.
pub(crate) fn stage1(params: &Params, letters: usize) -> Part {
    let res = params.stage1.resolution as u64;
    // An SDS run holds its explored starts side by side at first.
    let s = &params.stage1;
    let p = if s.particles == 1 {
        s.starts.max(1)
    } else {
        s.particles
    } as u64;
    Part {
        what: "Stage 1's rasters",
        bytes: p * (letters as u64 * 16 + 64) * res * res,
        lower: "stage1.resolution, stage1.particles or stage1.starts",
    }
}

/// Stage 2 and the files for `letters` letters.
pub(crate) fn stage2(params: &Params, letters: usize) -> Part {
    let out = params.stage2.output_size as u64;
    let png = params.export.png_size as u64;
    Part {
        what: "Stage 2 and its files",
        bytes: out * out * (72 + 4 * letters as u64) + png * png * 8,
        lower: "stage2.output_size or export.png_size",
    }
}

fn gb(bytes: u64) -> String {
    format!("{:.1} GB", bytes as f64 / 1e9)
}

/// Checks the parts against the memory free ([`available`]).
pub(crate) fn check(parts: &[Part]) -> Result<()> {
    check_against(parts, available())
}

/// Checks the parts against `free` (bytes and where the number came from).
pub(crate) fn check_against(parts: &[Part], free: Option<(u64, String)>) -> Result<()> {
    let Some((free, source)) = free else {
        return Ok(());
    };
    let need = parts
        .iter()
        .fold(BASE_BYTES, |sum, p| sum.saturating_add(p.bytes));
    if need <= free {
        return Ok(());
    }
    let mut sorted: Vec<&Part> = parts.iter().collect();
    sorted.sort_by_key(|p| std::cmp::Reverse(p.bytes));
    let largest = sorted
        .iter()
        .map(|p| format!("{} {}", p.what, gb(p.bytes)))
        .collect::<Vec<_>>()
        .join(", ");
    let lower = sorted.first().map_or("", |p| p.lower);
    Err(Error::Budget(format!(
        "this run needs about {} of memory and {} is free ({source}): {largest}; lower {lower}",
        gb(need),
        gb(free)
    )))
}

/// Parses a size such as `2000000000`, `512M` or `4G`.
fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, mult) = match s.chars().last()? {
        'k' | 'K' => (&s[..s.len() - 1], 1u64 << 10),
        'm' | 'M' => (&s[..s.len() - 1], 1 << 20),
        'g' | 'G' => (&s[..s.len() - 1], 1 << 30),
        _ => (s, 1),
    };
    num.trim().parse::<u64>().ok()?.checked_mul(mult)
}

/// The memory free for this process and where the number came from: the
/// setting [`BUDGET_ENV`], else the least of `MemAvailable` and the cgroup's room.
pub(crate) fn available() -> Option<(u64, String)> {
    if let Ok(v) = std::env::var(BUDGET_ENV) {
        return parse_size(&v).map(|b| (b, format!("{BUDGET_ENV}={v}")));
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let mem = meminfo.as_deref().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some((kb * 1024, "MemAvailable in /proc/meminfo".to_owned()))
    });
    let read = |p: &str| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
    };
    let cgroup = match (
        read("/sys/fs/cgroup/memory.max"),
        read("/sys/fs/cgroup/memory.current"),
    ) {
        (Some(max), Some(cur)) => Some((max.saturating_sub(cur), "the cgroup's memory.max".to_owned())),
        _ => None,
    };
    match (mem, cgroup) {
        (Some(a), Some(b)) => Some(if b.0 < a.0 { b } else { a }),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_suffixes() {
        assert_eq!(parse_size("512M"), Some(512 << 20));
        assert_eq!(parse_size("2g"), Some(2 << 30));
        assert_eq!(parse_size("1000"), Some(1000));
        assert_eq!(parse_size("lots"), None);
    }

    #[test]
    fn a_run_too_large_names_what_to_lower() {
        let mut p = Params::default();
        p.prior.augmentations = 256;
        p.prior.max_silhouettes = 256;
        p.stage1.resolution = 512;
        let parts = [prior(&p, 7), stage1(&p, 5), stage2(&p, 5)];
        let e = check_against(&parts, Some((2 << 30, "test".into())))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("prior.augmentations") && e.contains("2.1 GB is free"),
            "{e}"
        );
        // The defaults fit in 1 GB.
        let d = Params::default();
        let parts = [prior(&d, 6), stage1(&d, 10), stage2(&d, 10)];
        assert!(check_against(&parts, Some((1 << 30, "test".into()))).is_ok());
        assert!(check_against(&parts, None).is_ok());
    }
}

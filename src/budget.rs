//! The memory budget every large allocation is checked against before it is made: half of the
//! machine's memory by default (from `/proc/meminfo`; 8 GiB where that cannot be read), or what
//! the caller sets (the CLI's `--max-memory`). A request past it is bad input naming the field,
//! the value and the predicted size, not an allocation failure that aborts the process.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicU64, Ordering};

/// The budget in bytes; 0 means "not set yet" (the default is computed on first use).
static BUDGET: AtomicU64 = AtomicU64::new(0);

/// The budget when the machine's memory cannot be read.
pub(crate) const FALLBACK: u64 = 8 << 30;

/// Sets the budget (bytes, at least 1 MiB).
pub fn set_memory_budget(bytes: u64) {
    BUDGET.store(bytes.max(1 << 20), Ordering::Relaxed);
}

/// The budget in bytes: what [`set_memory_budget`] set, else half the machine's memory.
pub fn memory_budget() -> u64 {
    match BUDGET.load(Ordering::Relaxed) {
        0 => {
            let b = machine_memory().map_or(FALLBACK, |m| m / 2);
            BUDGET.store(b, Ordering::Relaxed);
            b
        }
        b => b,
    }
}

/// Total memory from `/proc/meminfo` (Linux), if readable.
fn machine_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// What the program needs before any work: code, the embedded font, the allocator's arenas and
/// small buffers. Measured peaks (`ru_maxrss`) of commands whose work is negligible: 4.3 MiB for
/// `specs`, 9–11 MiB for an 8×6 render, 12.3 MiB for an MTF chart; 16 MiB covers them. Every
/// prediction adds it, so a budget bounds the whole process, not only the large arrays.
pub const BASELINE: f64 = 16.0 * (1u64 << 20) as f64;

/// Bytes that live results hold against the budget ([`hold`]).
static HELD: AtomicU64 = AtomicU64::new(0);

/// Memory a result keeps while it lives (stage 1's samples through stage 2): every later
/// [`check`] counts it, so two stages' predictions add up instead of each fitting the budget
/// alone. Released when dropped.
#[derive(Debug)]
pub struct Held(u64);

impl Drop for Held {
    fn drop(&mut self) {
        HELD.fetch_sub(self.0, Ordering::Relaxed);
    }
}

/// Holds `bytes` against the budget until the returned [`Held`] is dropped.
pub fn hold(bytes: f64) -> Held {
    let b = if bytes.is_finite() && bytes > 0.0 {
        bytes as u64
    } else {
        0
    };
    HELD.fetch_add(b, Ordering::Relaxed);
    Held(b)
}

/// The largest prediction [`check`] has accepted in this process, bytes (0: none yet).
static LARGEST: AtomicU64 = AtomicU64::new(0);

/// The largest memory this process's work was predicted to need: the largest total [`check`]
/// accepted, and [`BASELINE`] at least. A harness holds the measured peak against it.
pub fn largest_prediction() -> f64 {
    (LARGEST.load(Ordering::Relaxed) as f64).max(BASELINE)
}

/// Refuses work predicted to need `bytes` (as f64, so an overflowing product still compares) when
/// that plus [`BASELINE`] and what live results [`hold`] exceeds the budget, naming `field` and
/// `value`.
pub fn check(field: &str, value: impl std::fmt::Display, bytes: f64) -> Result<()> {
    let budget = memory_budget();
    let total = bytes + BASELINE + HELD.load(Ordering::Relaxed) as f64;
    if total.is_finite() && total <= budget as f64 {
        LARGEST.fetch_max(total as u64, Ordering::Relaxed);
        return Ok(());
    }
    Err(Error::invalid(
        field,
        value,
        format!(
            "work within the memory budget of {} (predicted {}; `--max-memory` changes the budget)",
            size_text(budget as f64),
            size_text(total)
        ),
    ))
}

/// Parses a size: a number of bytes, or with a suffix `KiB`, `MiB`, `GiB`, `TiB` (or `K`, `M`,
/// `G`, `T`, powers of 1024).
pub fn parse_size(text: &str) -> Result<u64> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let scale: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kib" => 1 << 10,
        "m" | "mib" => 1 << 20,
        "g" | "gib" => 1 << 30,
        "t" | "tib" => 1 << 40,
        _ => return Err(Error::invalid("max-memory", text, "a size such as 512MiB or 8GiB")),
    };
    let n: f64 = number
        .parse()
        .map_err(|_| Error::invalid("max-memory", text, "a size such as 512MiB or 8GiB"))?;
    let bytes = n * scale as f64;
    if !(bytes.is_finite() && bytes >= (1u64 << 20) as f64 && bytes < 1.8e19) {
        return Err(Error::invalid("max-memory", text, "a size from 1MiB up"));
    }
    Ok(bytes as u64)
}

/// Bytes in MiB or GiB, for messages.
pub(crate) fn size_text(bytes: f64) -> String {
    if !bytes.is_finite() {
        "more than can be counted".into()
    } else if bytes >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", bytes / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", bytes / (1u64 << 20) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("512MiB").unwrap(), 512 << 20);
        assert_eq!(parse_size("8G").unwrap(), 8 << 30);
        assert_eq!(parse_size("1.5GiB").unwrap(), 3 << 29);
        assert_eq!(parse_size("1048576").unwrap(), 1 << 20);
        assert!(parse_size("12 parsecs").is_err());
        assert!(parse_size("-1G").is_err());
        assert!(parse_size("10").is_err(), "below 1 MiB");
    }
}

//! The memory budget: the most a command may hold of what grows with its input (the
//! files it reads, a world's rasters, a session's frames, the SLAM particles' maps).
//! Each is measured (a file's length) or estimated before it is allocated, or, for maps
//! that grow as the robot explores, counted as they grow, and refused above the budget
//! with the size in the message, instead of the allocation aborting the process.
//!
//! The budget is one per process, as the memory is: half of this machine's memory unless
//! set ([`set_max_memory`]; the CLI's `--max-memory`).

use std::sync::atomic::{AtomicU64, Ordering};

/// The budget set, in bytes; 0 while unset (the machine default applies).
static MAX_MEMORY: AtomicU64 = AtomicU64::new(0);

/// The budget when the machine's memory cannot be read (bytes): 4 GiB.
const FALLBACK: u64 = 4 << 30;

/// Sets the budget (bytes, at least 1) for the rest of the process.
pub fn set_max_memory(bytes: u64) {
    MAX_MEMORY.store(bytes.max(1), Ordering::Relaxed);
}

/// The budget in bytes: as set, else half of `MemTotal` in `/proc/meminfo`, else 4 GiB.
pub fn max_memory() -> u64 {
    match MAX_MEMORY.load(Ordering::Relaxed) {
        0 => machine_memory().map_or(FALLBACK, |total| total / 2),
        set => set,
    }
}

/// `MemTotal` of `/proc/meminfo` in bytes, where there is one.
fn machine_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Something the budget cannot hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}: {}{}, above the memory budget of {} (--max-memory; by default half this machine's memory)", human(*.bytes), if *.measured { "" } else { " (estimated)" }, human(*.limit as f64))]
pub struct BudgetError {
    /// What would be held, e.g. "4.1e7 frames of 360 beams".
    pub what: String,
    /// The estimate (bytes).
    pub bytes: f64,
    /// Whether `bytes` is a size measured (a file's length) rather than estimated.
    pub measured: bool,
    /// The budget (bytes).
    pub limit: u64,
}

/// Refuses `bytes` (an estimate; NaN counts as too much) of `what` above the budget.
pub fn check(what: impl FnOnce() -> String, bytes: f64) -> Result<(), BudgetError> {
    let limit = max_memory();
    if bytes <= limit as f64 {
        return Ok(());
    }
    Err(BudgetError {
        what: what(),
        bytes,
        measured: false,
        limit,
    })
}

/// Reads the file at `path` whole, refusing it before any of it is read if its length
/// is above the budget (an [`std::io::ErrorKind::OutOfMemory`] error with the
/// [`BudgetError`]'s message): what a reader parses from a file begins as the file.
pub fn read_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    check_file(path)?;
    std::fs::read(path)
}

/// [`read_file`] of a text file (UTF-8).
pub fn read_text_file(path: &std::path::Path) -> std::io::Result<String> {
    check_file(path)?;
    std::fs::read_to_string(path)
}

/// Refuses the file at `path` if its length is above the budget.
fn check_file(path: &std::path::Path) -> std::io::Result<()> {
    let length = std::fs::metadata(path)?.len() as f64;
    check(|| "the file, read whole".to_string(), length).map_err(|e| {
        let measured = BudgetError {
            measured: true,
            ..e
        };
        std::io::Error::new(std::io::ErrorKind::OutOfMemory, measured)
    })
}

/// `bytes` with a binary unit: `512 B`, `1.5 KiB`, `3.2 GiB`.
pub fn human(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes.is_nan() || bytes < 1024.0 {
        return format!("{bytes:.0} B");
    }
    let mut value = bytes / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// Parses a size: a number of bytes, or a number with `K`, `M`, `G` or `T` (powers of
/// 1024; `KiB`, `MB` and the like are read the same), e.g. `512M`, `1.5G`.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .parse()
        .map_err(|_| format!("`{text}` is not a size (e.g. 512M, 4G)"))?;
    let power = match unit
        .trim()
        .to_ascii_uppercase()
        .trim_end_matches(['B', 'I'])
    {
        "" => 0,
        "K" => 1,
        "M" => 2,
        "G" => 3,
        "T" => 4,
        _ => {
            return Err(format!(
                "`{text}`: unknown unit `{unit}` (use K, M, G or T)"
            ))
        }
    };
    let bytes = value * 1024f64.powi(power);
    if !(bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!(
            "`{text}` must be at least one byte and below 16 EiB"
        ));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_read_in_powers_of_1024() {
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("1.5G"), Ok(3 << 29));
        assert_eq!(parse_size("2GiB"), Ok(2 << 30));
        assert_eq!(parse_size("10 kb"), Ok(10 << 10));
        assert_eq!(parse_size("1T"), Ok(1 << 40));
        for bad in ["", "G", "-1G", "4X", "0", "0.1", "1e3", "99999999999E"] {
            assert!(parse_size(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn amounts_are_printed_with_binary_units() {
        assert_eq!(human(512.0), "512 B");
        assert_eq!(human(1536.0), "1.5 KiB");
        assert_eq!(human(3.0 * (1u64 << 30) as f64), "3.0 GiB");
        assert_eq!(human(f64::NAN), "NaN B");
    }

    #[test]
    fn the_machine_default_is_half_its_memory() {
        let total = machine_memory().expect("this test runs on Linux");
        // (Read while no test of this binary sets the budget: none does.)
        assert_eq!(max_memory(), total / 2);
    }
}

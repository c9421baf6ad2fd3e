//! The memory a grid needs against the memory this machine has free.
//!
//! Every command that builds a finite-difference grid (`run` through
//! `check`, `soil serve`, `bench soil`) asks here first, before it
//! allocates anything: a grid too large is bad input (exit 2) with both
//! numbers in the message, never an allocation failure that aborts the
//! process. The free memory is Linux's `MemAvailable` (`/proc/meminfo`),
//! the kernel's estimate of what can be allocated without swapping; where
//! it cannot be read (another OS) there is no check.

use std::path::Path;
use thiserror::Error;

/// A grid that does not fit.
#[derive(Debug, Error)]
pub enum MemoryError {
    /// More than the memory available.
    #[error(
        "{what} needs {} of memory, more than the {} available on this machine (MemAvailable in /proc/meminfo){hint}",
        fmt_bytes(*needed_bytes),
        fmt_bytes(*available_bytes as f64)
    )]
    TooLarge {
        /// What needs it (names the grid and the keys that size it).
        what: String,
        /// Bytes needed (f64: a grid can need more than usize counts).
        needed_bytes: f64,
        /// Bytes available.
        available_bytes: u64,
        /// How to make it smaller, with a leading separator, or empty.
        hint: String,
    },
}

/// The FD grid of `plan` for a message: its nodes, or, on grid blocks,
/// the cells of all blocks and the top block's nodes.
pub fn grid_text(plan: &soil::Plan) -> String {
    if plan.blocks.len() > 1 {
        format!(
            "{} cells in {} blocks, the top one {} x {} x {} nodes at soil.h_m = {} m",
            plan.cells,
            plan.blocks.len(),
            plan.nx,
            plan.ny,
            plan.nz,
            plan.h_m
        )
    } else {
        format!(
            "{} x {} x {} nodes at soil.h_m = {} m",
            plan.nx, plan.ny, plan.nz, plan.h_m
        )
    }
}

/// Refuses `needed_bytes` beyond the memory available; passes where the
/// available memory cannot be read.
pub fn ensure_fits(what: &str, needed_bytes: f64, hint: &str) -> Result<(), MemoryError> {
    match available_bytes() {
        Some(avail) => ensure_fits_in(what, needed_bytes, avail, hint),
        None => Ok(()),
    }
}

/// [`ensure_fits`] against a given `available_bytes`.
pub fn ensure_fits_in(
    what: &str,
    needed_bytes: f64,
    available_bytes: u64,
    hint: &str,
) -> Result<(), MemoryError> {
    // NaN (an overflowed estimate) never fits.
    if needed_bytes <= available_bytes as f64 {
        Ok(())
    } else {
        Err(MemoryError::TooLarge {
            what: what.to_string(),
            needed_bytes,
            available_bytes,
            hint: hint.to_string(),
        })
    }
}

/// `MemAvailable` of `/proc/meminfo` in bytes, or `None` where there is
/// no such file or line.
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string(Path::new("/proc/meminfo")).ok()?;
    parse_mem_available(&text)
}

/// The `MemAvailable:  123456 kB` line of a `/proc/meminfo` text, in bytes.
pub fn parse_mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let mut words = line.split_whitespace();
    let value: u64 = words.next()?.parse().ok()?;
    // The kernel writes kB (KiB) for every size line.
    match words.next() {
        Some("kB") => value.checked_mul(1024),
        None => Some(value),
        Some(_) => None,
    }
}

/// Bytes with a decimal unit: `2.8 MB`, `12.3 GB`, `3.2e9 TB` beyond.
pub fn fmt_bytes(b: f64) -> String {
    const UNITS: [(&str, f64); 4] = [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)];
    if !b.is_finite() {
        return "more bytes than a number holds".into();
    }
    if b >= 1e15 {
        return format!("{:.1e} TB", b / 1e12);
    }
    for (unit, scale) in UNITS {
        if b >= scale {
            return format!("{:.1} {unit}", b / scale);
        }
    }
    format!("{b:.0} B")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mem_available_parsed_in_bytes() {
        let text = "MemTotal:       16316412 kB\nMemFree:          812344 kB\nMemAvailable:    9438016 kB\nBuffers:          420100 kB\n";
        assert_eq!(parse_mem_available(text), Some(9_438_016 * 1024));
        assert_eq!(parse_mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(parse_mem_available("MemAvailable: lots kB\n"), None);
    }

    #[test]
    fn refuses_beyond_the_available_and_says_both() {
        assert!(ensure_fits_in("grid", 1e9, 2_000_000_000, "").is_ok());
        let e = ensure_fits_in("the grid", 3.2e9, 2_000_000_000, "; use a coarser h_m")
            .unwrap_err()
            .to_string();
        assert!(e.contains("the grid needs 3.2 GB"), "{e}");
        assert!(e.contains("the 2.0 GB available"), "{e}");
        assert!(e.ends_with("; use a coarser h_m"), "{e}");
        assert!(ensure_fits_in("nan", f64::NAN, u64::MAX, "").is_err());
        assert!(ensure_fits_in("inf", f64::INFINITY, u64::MAX, "").is_err());
    }

    #[test]
    fn bytes_formatted_with_their_unit() {
        assert_eq!(fmt_bytes(512.0), "512 B");
        assert_eq!(fmt_bytes(2.8e6), "2.8 MB");
        assert_eq!(fmt_bytes(1.26e12), "1.3 TB");
        assert_eq!(fmt_bytes(2.5e21), "2.5e9 TB");
    }
}

//! Number formatting and Markdown table pieces shared by the sections.

use std::fmt::Write as _;

/// `100 (a / b - 1)` formatted with a sign.
pub(super) fn pct(a: f64, b: f64) -> String {
    format!("{:+.1}%", 100.0 * (a / b - 1.0))
}

/// A number with 3 significant digits (at least 2 decimals below 10).
pub(super) fn g(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// "yes", or a bold "no".
pub(super) fn yes(ok: bool) -> &'static str {
    if ok { "yes" } else { "**no**" }
}

/// Appends a Markdown table's header row and rule for `columns`.
pub(super) fn table_head(body: &mut String, columns: &[String]) {
    let _ = writeln!(
        body,
        "| {} |\n|{}",
        columns.join(" | "),
        "---|".repeat(columns.len())
    );
}

/// A table's column names: `names`, then `extra` when given.
pub(super) fn columns(names: &[&str], extra: Option<String>) -> Vec<String> {
    names.iter().map(|n| n.to_string()).chain(extra).collect()
}

/// Column `j` (one speed) of a table indexed `[distance][speed]`.
pub(super) fn column(t: &[Vec<f64>], j: usize) -> Vec<f64> {
    t.iter().map(|row| row[j]).collect()
}

//! Reading user files: every failure names the file, the key and what is
//! allowed, and maps to exit code 2.

use std::path::{Path, PathBuf};

/// A problem with a file the user gave us (scenario, vehicle, profile).
///
/// The `Display` text is the whole user-facing message: it starts with the
/// file name and names the key (or line and column) and the allowed values.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be read at all.
    #[error("{}: cannot read file: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key, a wrong type or a missing key.
    ///
    /// The message from the TOML reader already states line and column.
    #[error("{}: {message}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// The reader's message (line, column, the offending key).
        message: String,
    },
    /// A well-formed value that is out of range or inconsistent.
    #[error("{}: {message}", file.display())]
    Invalid {
        /// The file.
        file: PathBuf,
        /// What is wrong: the key, the value and the allowed range.
        message: String,
    },
}

impl InputError {
    /// An out-of-range or inconsistent value in `file`.
    pub fn invalid(file: &Path, message: impl std::fmt::Display) -> Self {
        InputError::Invalid {
            file: file.to_path_buf(),
            message: message.to_string(),
        }
    }
}

/// Reads a whole text file.
pub fn read_text(file: &Path) -> Result<String, InputError> {
    std::fs::read_to_string(file).map_err(|source| InputError::Read {
        file: file.to_path_buf(),
        source,
    })
}

/// Parses TOML text into `T`, naming `file` in the error.
///
/// The TOML reader's message carries the line, the column and the key; it is
/// trimmed of trailing blank lines so that it reads well after the file name.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    file: &Path,
    text: &str,
) -> Result<T, InputError> {
    toml::from_str(text).map_err(|e| InputError::Parse {
        file: file.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Checks the mandatory `version` key of a versioned file before the full
/// parse, so that a file of another version gets a message about versions
/// rather than about keys it does not know.
pub fn check_version(file: &Path, text: &str, supported: i64) -> Result<(), InputError> {
    let table: toml::Table = parse_toml(file, text)?;
    match table.get("version") {
        None => Err(InputError::invalid(
            file,
            format!("missing required key `version` (this roadvib reads version = {supported})"),
        )),
        Some(toml::Value::Integer(v)) if *v == supported => Ok(()),
        Some(v) => Err(InputError::invalid(
            file,
            format!("key `version` = {v}: this roadvib reads version = {supported} only"),
        )),
    }
}

/// Finds where the value of a dotted key path (`pass[0].vehicle[1].speed_kmh`,
/// `soil.layer[2].poisson`) is written in TOML `text`, as 1-based (line,
/// column); `None` when the path is not in the text (a missing key).
pub fn locate_key(text: &str, path: &str) -> Option<(usize, usize)> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut span = root.span();
    let mut table: Option<&DeTable> = Some(root.get_ref());
    let mut value: Option<&DeValue> = None;
    for seg in path.split('.') {
        let (name, indices) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        let t = match (table, value) {
            (Some(t), _) => t,
            (None, Some(v)) => v.as_table()?,
            _ => return None,
        };
        let (_, v) = t.iter().find(|(k, _)| k.get_ref().as_ref() == name)?;
        span = v.span();
        let mut cur = v.get_ref();
        for idx in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            let i: usize = idx.parse().ok()?;
            let item = cur.as_array()?.get(i)?;
            span = item.span();
            cur = item.get_ref();
        }
        table = None;
        value = Some(cur);
    }
    let start = span.start.min(text.len());
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(start, |p| start - p - 1) + 1;
    Some((line, col))
}

/// Appends `(line L, column C)` to a validation message when a key path it
/// names (in backticks, or as a leading `a.b[0].c` token) is found in `text`.
pub fn with_location(text: &str, message: &str) -> String {
    let mut candidates: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
    candidates.extend(
        message
            .split_whitespace()
            .map(|w| w.trim_end_matches([':', ','])),
    );
    for c in candidates {
        if (c.contains('.') || c.contains('['))
            && c.chars()
                .all(|ch| ch.is_ascii_alphanumeric() || "_.[]".contains(ch))
            && let Some((l, col)) = locate_key(text, c)
        {
            return format!("{message} (line {l}, column {col})");
        }
    }
    message.to_string()
}

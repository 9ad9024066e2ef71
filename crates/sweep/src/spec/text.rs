//! The text of a spec and the words of its errors: reading it (UTF-8, or the place of
//! the first bad byte), line and column of a value, a TOML reader's message in a spec's
//! words, and values shortened for messages.

use super::SpecError;
use crate::error::{Error, Result};
use std::ops::Range;
use std::path::Path;
use toml::Value;

/// A TOML reader's message in the words of a spec: the key as written, and the kind of
/// value expected instead of the Rust type (`expected i64`, `expected struct
/// RawPerturbation`).
pub(super) fn serde_message(src: &str, span: Option<Range<usize>>, message: &str) -> String {
    let mut m = message.trim().replace('\n', "; ");
    // serde names the fields of a table given as a list: `... with 4 elements`.
    if let Some(i) = m
        .find(" with ")
        .filter(|_| m.contains("expected struct Raw"))
    {
        if m[i..].contains("elements") {
            m.truncate(i);
        }
    }
    // A long string or list echoed by the reader is cut.
    if m.chars().count() > 2 * MAX_ECHO + 100 {
        let head: String = m.chars().take(2 * MAX_ECHO).collect();
        m = format!("{head} ... (message shortened)");
    }
    for (rust, words) in [
        ("expected i64", "expected a whole number"),
        ("expected u64", "expected a whole number"),
        ("expected f64", "expected a number"),
        (
            "expected struct RawPerturbation",
            "expected a table such as { dv = 0.01 } or { eigenvector = 1e-4 }",
        ),
        ("expected struct RawLobes", "expected the table [lobes]"),
        (
            "expected struct RawFrontier",
            "expected the table [frontier]",
        ),
        (
            "expected struct RawStability",
            "expected the table [stability]",
        ),
        (
            "expected struct RawSimulation",
            "expected the table [simulation]",
        ),
        ("expected struct RawOutput", "expected the table [output]"),
        ("expected struct RawSpec", "expected a spec (TOML tables)"),
        ("floating point `", "number `"),
    ] {
        m = m.replace(rust, words);
    }
    match span.and_then(|s| key_at(src, s.start)) {
        Some(key) if m.starts_with("invalid") => {
            format!("`{key}`: {m}")
        }
        _ => m,
    }
}

/// The dotted key (`output.row_group`) whose value starts at byte `offset`, from the
/// line's `key =` and the last `[table]` header above it.
fn key_at(src: &str, offset: usize) -> Option<String> {
    let before = src.get(..offset)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = src[offset..].find('\n').map_or(src.len(), |i| offset + i);
    if let Some(header) = src
        .get(line_start..line_end)?
        .trim_start()
        .strip_prefix('[')
    {
        // A table where a value belongs: `[simulation.horizon]`.
        let name = header.trim_start_matches('[').split(']').next()?.trim();
        return (!name.is_empty()).then(|| name.to_string());
    }
    let (key, _) = src.get(line_start..offset)?.split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with('[') {
        return None;
    }
    let table = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

/// 1-based (line, column) of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The text of the spec file `path`: UTF-8, or a spec error placed at the first byte
/// that is not (line, column and byte offset).
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, e))?;
    String::from_utf8(bytes).map_err(|e| Error::spec(path.display(), not_utf8(&e)))
}

/// The spec error of text that is not UTF-8.
pub(super) fn not_utf8(e: &std::string::FromUtf8Error) -> SpecError {
    let at = e.utf8_error().valid_up_to();
    let bytes = e.as_bytes();
    let valid = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
    SpecError {
        location: Some(line_col(valid, at)),
        message: format!(
            "the spec is not UTF-8 text: byte {at} (0x{:02x}) is not valid UTF-8 (save the file as UTF-8)",
            bytes[at]
        ),
    }
}

/// Longest value echoed whole in a message (characters); a longer one is shortened.
const MAX_ECHO: usize = 60;

/// A spec value for a message: as written when short, else its start and its size
/// (`[1, 2, 3, ... (200000 items)]`), so that a huge list is never echoed whole.
pub fn value_text(v: &Value) -> String {
    let whole = match v {
        Value::Float(f) => drillsweep_model::params::fmt_num(*f),
        other => other.to_string(),
    };
    if whole.chars().count() <= MAX_ECHO {
        return whole;
    }
    let head: String = whole.chars().take(MAX_ECHO - 20).collect();
    match v {
        Value::Array(a) => format!("{head} ... ({} items)", a.len()),
        Value::Table(t) => format!("{head} ... ({} keys)", t.len()),
        _ => format!("{head} ... ({} characters)", whole.chars().count()),
    }
}

//! Reading input files with a size limit, so that a wrong path (a device, a
//! huge log) is refused with a message instead of filling the memory.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Largest scenario or study file read, bytes.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// Largest table file read, bytes.
pub const MAX_TABLE_BYTES: u64 = 256 << 20;

/// Reads `path` as UTF-8 text of at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut text = String::new();
    file.take(limit + 1)
        .read_to_string(&mut text)
        .map_err(|e| Error::io(path, e))?;
    check_size(path, text.len(), limit)?;
    Ok(text)
}

/// Reads `path` as bytes, at most `limit` of them.
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    check_size(path, bytes.len(), limit)?;
    Ok(bytes)
}

fn check_size(path: &Path, len: usize, limit: u64) -> Result<()> {
    if len as u64 > limit {
        return Err(Error::Syntax {
            file: path.display().to_string(),
            message: format!(
                "is larger than {} MiB, the most this kind of file may have",
                limit >> 20
            ),
        });
    }
    Ok(())
}

/// Most characters of an input's value that a message shows.
pub const MAX_SHOWN_CHARS: usize = 80;

/// A value from an input file as a message may show it: at most
/// `MAX_SHOWN_CHARS` characters (cut with `...`), control characters
/// escaped, so that a message never carries more of a file than the one
/// offending value.
pub fn shown(value: &str) -> String {
    let mut out = String::new();
    for (i, c) in value.chars().enumerate() {
        if i == MAX_SHOWN_CHARS {
            out.push_str("...");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A parser's message with every quoted or back-quoted part (where parsers
/// put the text they read) cut as `shown` cuts a value.
pub fn cut_quotes(message: &str) -> String {
    let mut out = String::new();
    let mut rest = message;
    while let Some(at) = rest.find(['"', '`']) {
        let q = rest[at..].chars().next().unwrap_or('"');
        out.push_str(&rest[..=at]);
        let inner = &rest[at + 1..];
        match inner.find(q) {
            Some(end) => {
                out.push_str(&shown(&inner[..end]));
                out.push(q);
                rest = &inner[end + 1..];
            }
            None => {
                out.push_str(&shown(inner));
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}

/// A TOML parse error of `file` (whose text is `text`) as a message that
/// names the line and column and shows none of the file's text.
pub fn toml_error(file: &str, text: &str, e: &toml::de::Error) -> Error {
    let at = e.span().map(|span| {
        let before = &text[..span.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        format!("line {line}, column {column}: ")
    });
    Error::Syntax {
        file: file.to_string(),
        message: format!(
            "{}{}",
            at.unwrap_or_default(),
            cut_quotes(e.message().trim_end())
        ),
    }
}

/// SHA-256 of `bytes`, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

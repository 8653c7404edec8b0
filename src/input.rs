//! Reading input files with a size limit, so that a wrong path (a device, a
//! huge log) is refused with a message instead of filling the memory.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Largest scenario or study file read, bytes.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// Largest table file read, bytes.
pub const MAX_TABLE_BYTES: u64 = 256 << 20;

/// Opens `path` for reading when it is a regular file (or a link to one):
/// a FIFO, a device or a folder is refused before it is opened, so that a
/// wrong path neither blocks (a FIFO without a writer) nor streams forever.
pub fn open_regular(path: &Path) -> Result<std::fs::File> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(Error::Syntax {
            file: path.display().to_string(),
            message: format!("is {kind}; give the path of a file"),
        });
    }
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// Reads `path` as UTF-8 text of at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String> {
    let file = open_regular(path)?;
    let mut text = String::new();
    file.take(limit + 1)
        .read_to_string(&mut text)
        .map_err(|e| Error::io(path, e))?;
    check_size(path, text.len(), limit)?;
    Ok(text)
}

/// Reads `path` as bytes, at most `limit` of them.
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let file = open_regular(path)?;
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
    // A number of more digits than a message shows (f64's Display writes
    // 1e300 as 301 digits) in at most `MESSAGE_DIGITS`; whole numbers of
    // up to 20 digits (seeds, ids) stay exact.
    if let Ok(x) = value.trim().parse::<f64>() {
        let mantissa = value.trim().split(['e', 'E']).next().unwrap_or("");
        let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
        let significant = digits.trim_start_matches('0').len();
        let whole = !mantissa.contains('.') && !value.contains(['e', 'E']);
        if (whole && digits.len() > 20) || (!whole && significant > MESSAGE_DIGITS) {
            return number(x);
        }
    }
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

/// Most significant digits a number in a message shows.
pub const MESSAGE_DIGITS: usize = 12;

/// `x` as a message shows it: at most `MESSAGE_DIGITS` significant digits,
/// in plain notation from 1e-4 to 1e12 and in exponent notation outside,
/// without trailing zeros (`1e300`, `0.1`, `-1.79769313486e308`, `NaN`).
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = format!("{:.*e}", MESSAGE_DIGITS - 1, x);
    let (mantissa, exp) = e.split_once('e').expect("exponent notation");
    let exp: i32 = exp.parse().expect("an exponent");
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    if (-4..12).contains(&exp) {
        // The same digits in plain notation.
        let plain: f64 = format!("{mantissa}e{exp}").parse().expect("a number");
        let decimals = (MESSAGE_DIGITS as i32 - 1 - exp).max(0) as usize;
        let s = format!("{plain:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{mantissa}e{exp}")
    }
}

/// `n` with the noun in its number: `1 trajectory`, `2 trajectories`.
pub fn count(n: u64, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// `count` for trajectories.
pub fn trajectories(n: u64) -> String {
    count(n, "trajectory", "trajectories")
}

#[cfg(test)]
mod number_tests {
    use super::number;

    #[test]
    fn numbers_in_messages_have_at_most_twelve_digits() {
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(-1.7976931348623157e308), "-1.79769313486e308");
        assert_eq!(number(0.1), "0.1");
        assert_eq!(number(0.1 + 0.2), "0.3");
        assert_eq!(number(1500.0), "1500");
        assert_eq!(number(4294967295.0), "4294967295");
        assert_eq!(number(2.5e-7), "2.5e-7");
        assert_eq!(number(-0.00012), "-0.00012");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
        assert_eq!(number(0.0), "0");
        for x in [
            1e300,
            123456789.12345679,
            1.0 / 3.0,
            -7.5e-300,
            9.99999999999999e11,
        ] {
            let shown: String = number(x)
                .split('e')
                .next()
                .unwrap()
                .chars()
                .filter(char::is_ascii_digit)
                .collect();
            let digits = shown.trim_start_matches('0').len();
            assert!(digits <= 12, "{x}: {}", number(x));
        }
    }
}

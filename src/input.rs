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

/// SHA-256 of `bytes`, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

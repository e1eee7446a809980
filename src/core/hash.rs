//! Content hashes (SHA-256, hex) for lock files and read-once inputs.

use sha2::{Digest, Sha256};

/// SHA-256 of bytes, hex.
pub fn hash_bytes(bytes: &[u8]) -> String {
    hash_pieces(std::iter::once(bytes))
}

/// SHA-256 of pieces of bytes one after another, hex.
pub fn hash_pieces<'a>(pieces: impl Iterator<Item = &'a [u8]>) -> String {
    let mut h = Sha256::new();
    pieces.for_each(|p| h.update(p));
    hex(&h.finalize())
}

/// SHA-256 of a file, hex, read in pieces (never held whole) through
/// [`crate::core::read::open`]: a regular file within `limit`.
pub fn hash_file(
    path: &std::path::Path,
    limit: crate::core::read::Limit,
) -> std::io::Result<String> {
    let mut h = Sha256::new();
    crate::core::read::open(path, limit)?.for_each_piece(|p| h.update(p))?;
    Ok(hex(&h.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_digits() {
        assert_eq!(hex(&[0, 255, 16]), "00ff10");
    }
}

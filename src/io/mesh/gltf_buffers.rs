//! The buffers a glTF document names, read without trusting its URIs: the GLB's BIN
//! chunk, `data:` URIs (decoded by the gltf crate), and files beside the document (or a
//! `file:` URI), each read through [`crate::core::read`] (a regular file, at most
//! [`read::MESH`]), so that a buffer naming `/dev/zero`, a FIFO or a 10 GB file is an
//! error naming the buffer rather than a hang or an abort. The gltf crate's own
//! `import_buffers` reads such files whole and panics on a URI whose percent-escapes do
//! not decode to UTF-8.

use std::path::{Path, PathBuf};

use crate::core::read;

/// Each buffer's bytes, padded to a multiple of 4 like the gltf crate pads them. `base`
/// is the document's folder; `None` refuses every file reference.
pub fn import(
    document: &gltf::Document,
    base: Option<&Path>,
    blob: Option<Vec<u8>>,
) -> Result<Vec<Vec<u8>>, String> {
    import_except(document, base, blob, &[])
}

/// [`import`], with the buffers flagged in `skip` left empty (not read): an
/// EXT_meshopt_compression fallback buffer has no bytes.
pub fn import_except(
    document: &gltf::Document,
    base: Option<&Path>,
    mut blob: Option<Vec<u8>>,
    skip: &[bool],
) -> Result<Vec<Vec<u8>>, String> {
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let i = buffer.index();
        if skip.get(i).copied().unwrap_or(false) {
            out.push(Vec::new());
            continue;
        }
        let mut data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                format!("buffers[{i}]: names the GLB's BIN chunk, which the file does not have")
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None)
                    .map_err(|e| format!("buffers[{i}].uri: {e}"))?
                    .0
            }
            gltf::buffer::Source::Uri(uri) => {
                let path = file_of(uri, base).map_err(|m| format!("buffers[{i}].uri: {m}"))?;
                read::read(&path, read::MESH)
                    .map_err(|e| format!("buffers[{i}].uri: {}: {e}", path.display()))?
            }
        };
        if data.len() < buffer.length() {
            return Err(format!(
                "buffers[{i}]: byteLength is {}, but the buffer has {} bytes",
                buffer.length(),
                data.len()
            ));
        }
        while data.len() % 4 != 0 {
            data.push(0);
        }
        out.push(data);
    }
    Ok(out)
}

/// The file a non-`data:` URI names, as the gltf crate resolves it: `file://p` and
/// `file:p` are `p`, another scheme is unsupported, and a relative reference is
/// percent-decoded and joined to `base`.
pub fn file_of(uri: &str, base: Option<&Path>) -> Result<PathBuf, String> {
    let Some(base) = base else {
        return Err("an external file, which is not read here".into());
    };
    if uri.contains(':') {
        let rest = uri
            .strip_prefix("file://")
            .or_else(|| uri.strip_prefix("file:"))
            .ok_or_else(|| format!("`{}`: an unsupported URI scheme", clip(uri)))?;
        return Ok(PathBuf::from(rest));
    }
    Ok(base.join(percent_decode(uri)?))
}

/// `%41` → `A`; an escape that is not two hex digits, or bytes that are not UTF-8, are an
/// error.
fn percent_decode(uri: &str) -> Result<String, String> {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("`{}`: a `%` not followed by two hex digits", clip(uri)))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out)
        .map_err(|_| format!("`{}`: its percent-escapes are not UTF-8", clip(uri)))
}

/// A URI as a message shows it: at most 80 characters.
fn clip(uri: &str) -> String {
    match uri.char_indices().nth(80) {
        Some((k, _)) => format!("{}…", &uri[..k]),
        None => uri.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_decode_like_the_gltf_crate_or_fail_without_a_panic() {
        assert_eq!(percent_decode("a%20b.bin").unwrap(), "a b.bin");
        assert!(percent_decode("%FF.bin").unwrap_err().contains("not UTF-8"));
        assert!(
            percent_decode("x%4")
                .unwrap_err()
                .contains("two hex digits")
        );
        let base = Path::new("/m");
        assert_eq!(file_of("b.bin", Some(base)).unwrap(), Path::new("/m/b.bin"));
        assert_eq!(
            file_of("file:///dev/zero", Some(base)).unwrap(),
            Path::new("/dev/zero")
        );
        assert!(file_of("http://x/b.bin", Some(base)).is_err());
        assert!(file_of("b.bin", None).is_err());
    }
}

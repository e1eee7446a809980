//! `facebake view FILE`: the viewer page (`output.viewer`, [`crate::export::viewer`]) for
//! a glTF file already on disk: an earlier bake, a gltfpack output, any .glb or .gltf.
//! The page holds the file itself (a .gltf with its buffers and images as `data:` URIs),
//! so it opens from the file system with no network. No marker points: a file does not
//! say where the markers were.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::core::error::{Error, Result};
use crate::core::read;
use crate::export::viewer::{self, PageInfo};
use crate::io::mesh::gltf_buffers;
use crate::tools::inspect::{self, GltfSummary};

/// The page `view` writes for `file`.
pub fn page_for(file: &Path) -> Result<String> {
    let bytes = crate::io::mesh::gltf_load::read_mesh_file(file)?;
    let summary = inspect::inspect_gltf_bytes(file, &bytes)?;
    let payload = if bytes.starts_with(b"glTF") {
        bytes
    } else {
        self_contained(file, &bytes)?
    };
    let name = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("glTF")
        .to_string();
    let info = PageInfo {
        name,
        numbers: numbers(&summary),
        markers: Vec::new(),
    };
    Ok(viewer::page(&payload, &info))
}

/// Writes the page for `file` to `out` (default: `file` with `.html`); an existing page
/// is kept unless `force`. Returns the page's path and size.
pub fn view(file: &Path, out: Option<&Path>, force: bool) -> Result<(PathBuf, usize)> {
    let out = out.map_or_else(|| file.with_extension("html"), Path::to_path_buf);
    if out.exists() && !force {
        return Err(Error::Usage(format!(
            "{} exists; use --force to overwrite it",
            out.display()
        )));
    }
    let page = page_for(file)?;
    crate::export::write::write_atomic(&out, page.as_bytes()).map_err(|e| Error::io(&out, e))?;
    Ok((out, page.len()))
}

/// The page's key numbers for a file.
fn numbers(s: &GltfSummary) -> Vec<(String, String)> {
    let primitives = || s.meshes.iter().flat_map(|m| &m.primitives);
    let targets = primitives().map(|p| p.targets).max().unwrap_or(0);
    let vertices: usize = primitives().map(|p| p.vertices).sum();
    let mut n = vec![
        ("targets".to_string(), targets.to_string()),
        ("clips".to_string(), s.animations.len().to_string()),
        ("vertices".to_string(), vertices.to_string()),
        ("file".to_string(), format!("{} bytes", s.bytes)),
        (
            "generator".to_string(),
            s.generator.clone().unwrap_or_else(|| "-".into()),
        ),
    ];
    if !s.extensions_used.is_empty() {
        n.push(("extensions".into(), s.extensions_used.join(", ")));
    }
    n
}

/// A .gltf's JSON with every buffer and image it refers to by file put in as a `data:`
/// URI (read as the bake reads its inputs: [`gltf_buffers::file_of`], size-limited).
fn self_contained(file: &Path, bytes: &[u8]) -> Result<Vec<u8>> {
    let err = |message: String| Error::Mesh {
        path: file.to_path_buf(),
        line: None,
        message,
    };
    let mut json: Value =
        serde_json::from_slice(bytes).map_err(|e| err(format!("not glTF JSON: {e}")))?;
    let base = file.parent();
    for key in ["buffers", "images"] {
        let Some(items) = json[key].as_array_mut() else {
            continue;
        };
        for (i, item) in items.iter_mut().enumerate() {
            let Some(uri) = item["uri"].as_str().map(str::to_string) else {
                continue;
            };
            if uri.starts_with("data:") {
                continue;
            }
            let path = gltf_buffers::file_of(&uri, base)
                .map_err(|m| err(format!("{key}[{i}].uri: {m}")))?;
            let limit = if key == "buffers" {
                read::MESH
            } else {
                read::IMAGE
            };
            let data = read::read(&path, limit)
                .map_err(|e| err(format!("{key}[{i}].uri: {}: {e}", path.display())))?;
            let mime = if key == "buffers" {
                "application/octet-stream".to_string()
            } else {
                image_mime(item, &uri).ok_or_else(|| {
                    err(format!("images[{i}]: cannot tell the MIME type of `{uri}`"))
                })?
            };
            item["uri"] = Value::String(format!("data:{mime};base64,{}", viewer::base64(&data)));
        }
    }
    Ok(serde_json::to_vec(&json).expect("JSON serializes"))
}

/// An image's MIME type: its `mimeType`, else from the file name's extension.
fn image_mime(image: &Value, uri: &str) -> Option<String> {
    image["mimeType"]
        .as_str()
        .or_else(|| crate::export::image_mime_of(uri))
        .map(str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gltf_s_files_go_in_as_data_uris_and_data_uris_stay() {
        let dir = std::env::temp_dir().join(format!("facebake-view-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a b.bin"), [1u8, 2, 3, 4]).unwrap();
        std::fs::write(dir.join("t.PNG"), [137u8, 80, 78, 71]).unwrap();
        let gltf = serde_json::json!({
            "asset": { "version": "2.0" },
            "buffers": [{ "uri": "a%20b.bin", "byteLength": 4 }, { "byteLength": 8 }],
            "images": [{ "uri": "t.PNG" }, { "uri": "data:image/jpeg;base64,AAAA" }],
        });
        let file = dir.join("x.gltf");
        let out = self_contained(&file, gltf.to_string().as_bytes()).unwrap();
        let j: Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(
            j["buffers"][0]["uri"],
            format!(
                "data:application/octet-stream;base64,{}",
                viewer::base64(&[1, 2, 3, 4])
            )
        );
        assert!(j["buffers"][1].get("uri").is_none());
        assert_eq!(
            j["images"][0]["uri"],
            format!(
                "data:image/png;base64,{}",
                viewer::base64(&[137, 80, 78, 71])
            )
        );
        assert_eq!(j["images"][1]["uri"], "data:image/jpeg;base64,AAAA");
        // A file that is not there is an error naming the buffer.
        let missing = serde_json::json!({ "asset": { "version": "2.0" }, "buffers": [{ "uri": "gone.bin", "byteLength": 4 }] });
        let e = self_contained(&file, missing.to_string().as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("buffers[0]") && e.contains("gone.bin"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

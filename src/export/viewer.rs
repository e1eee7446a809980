//! The viewer page (`output.viewer: true`): `<character>.html` beside the output, one
//! self-contained file that opens from the file system with no network. It holds the
//! baked file as a .glb in base64 and a three.js bundle vendored in the repository
//! (`assets/viewer/`, MIT, built by its `build.sh`, compiled into the binary), so a bake
//! writes the page without npm or a network.
//!
//! The page shows the character lit and shaded, a slider per morph target, the clips with
//! play/pause and a time scrubber, the marker points as dots, and the bake's key numbers.
//! `window.facebakeViewer` lets a test drive it (set a weight, a clip time) and read when
//! it has rendered.

use serde_json::{Value, json};

/// three.js 0.187.0 (GLTFLoader, OrbitControls, MeshoptDecoder) as one minified script
/// defining `FACEBAKE_THREE`.
const THREE_BUNDLE: &str = include_str!("../../assets/viewer/three.bundle.min.js");
/// Its licence, copied into the page beside it.
const THREE_LICENSE: &str = include_str!("../../assets/viewer/LICENSE-three.txt");
/// The page's own script and style.
const PAGE_SCRIPT: &str = include_str!("../../assets/viewer/viewer.js");
const PAGE_STYLE: &str = include_str!("../../assets/viewer/viewer.css");

/// A page past this many bytes is warned about: the browser holds the base64 text, the
/// decoded file and three.js's copies of it at once.
pub const WARN_BYTES: usize = 64 << 20;

/// The warning for a page of `bytes`, if it is past [`WARN_BYTES`].
pub fn size_warning(bytes: usize) -> Option<String> {
    (bytes > WARN_BYTES).then(|| {
        format!(
            "the page is {:.0} MB (the file inside it in base64); a browser may take long to open it, or fail",
            bytes as f64 / 1e6
        )
    })
}

/// What the page shows beside the model.
#[derive(Debug, Clone, Default)]
pub struct PageInfo {
    /// The character (the page's title).
    pub name: String,
    /// Key numbers, in order: (label, value as text).
    pub numbers: Vec<(String, String)>,
    /// Marker points on the rest mesh, scene space (metres).
    pub markers: Vec<(String, [f64; 3])>,
}

/// The page for the .glb bytes `glb`.
pub fn page(glb: &[u8], info: &PageInfo) -> String {
    let data = json!({
        "name": info.name,
        "numbers": info.numbers.iter().map(|(k, v)| json!([k, v])).collect::<Vec<Value>>(),
        "markers": info.markers.iter().map(|(n, p)| json!([n, p[0], p[1], p[2]])).collect::<Vec<Value>>(),
    });
    let title = escape_html(&info.name);
    let mut s = String::with_capacity(glb.len() * 4 / 3 + THREE_BUNDLE.len() + 16384);
    s += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
    s += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
    s += &format!("<title>{title} — facebake</title>\n<style>\n{PAGE_STYLE}</style>\n</head>\n");
    s += "<body>\n<canvas id=\"view\"></canvas>\n<aside id=\"panel\">\n";
    s += &format!("<h1>{title}</h1>\n<table id=\"numbers\"></table>\n");
    s += "<h2>Clips</h2>\n<div id=\"clips\"></div>\n<div id=\"transport\"><button id=\"play\" type=\"button\">play</button> <input id=\"time\" type=\"range\" min=\"0\" max=\"1\" step=\"0.001\" value=\"0\"> <span id=\"clock\">0.000 s</span></div>\n";
    s += "<h2>Targets</h2>\n<div id=\"targets\"></div>\n";
    s += "<label><input id=\"dots\" type=\"checkbox\" checked> marker points</label>\n";
    s += "<p id=\"status\">loading…</p>\n</aside>\n";
    s += "<script type=\"application/json\" id=\"facebake-info\">";
    s += &escape_script(&data.to_string());
    s += "</script>\n<script type=\"application/octet-stream\" id=\"facebake-glb\">";
    s += &base64(glb);
    s += "</script>\n<!-- three.js 0.187.0, bundled from npm (assets/viewer/build.sh)\n";
    s += &THREE_LICENSE.replace("--", "- -");
    s += "-->\n<script>\n";
    s += &escape_script(THREE_BUNDLE);
    s += "\n</script>\n<script>\n";
    s += &escape_script(PAGE_SCRIPT);
    s += "</script>\n</body>\n</html>\n";
    s
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Text inside a `<script>` element must not close it.
fn escape_script(s: &str) -> String {
    s.replace("</", "<\\/")
}

/// Standard base64 with padding (RFC 4648).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (c.get(1).copied().unwrap_or(0) as u32) << 8
            | c.get(2).copied().unwrap_or(0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_through_the_decoder() {
        for n in 0..7 {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 37 + 250) as u8).collect();
            let enc = base64(&bytes);
            assert_eq!(enc.len() % 4, 0);
            assert_eq!(super::super::write::base64_decode(&enc).unwrap(), bytes);
        }
    }

    #[test]
    fn the_page_holds_the_file_and_no_script_is_closed_early() {
        let info = PageInfo {
            name: "a<b".into(),
            numbers: vec![("targets".into(), "</script>".into())],
            markers: vec![("M".into(), [0.0, 1.0, 2.0])],
        };
        let p = page(b"glTF....", &info);
        assert!(p.contains(&base64(b"glTF....")));
        assert!(p.contains("<title>a&lt;b"));
        // One closing tag per script element: the info, the file, the bundle, the page.
        assert_eq!(p.matches("</script>").count(), 4);
        // Nothing is fetched: no external script, style or image.
        assert!(!p.contains("<script src") && !p.contains("<link") && !p.contains("<img"));
    }
}

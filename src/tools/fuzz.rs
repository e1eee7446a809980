//! Entry points for the fuzz targets (tests/fuzz, docs/fuzzing.md): one per reader a
//! user's file reaches, each taking any bytes. A reader must return its value or an
//! error; a panic, a hang or a huge allocation is a bug. Files the input names (a .gltf's
//! buffers, a recipe's meshes) are looked for in a folder that does not exist, so a run
//! reads nothing but its input.

use std::path::{Path, PathBuf};

use crate::io::mesh::gltf_load::{self, MeshSelect};
use crate::io::mocap::{self, MarkerClip, c3d, csv, trc};

/// Where the inputs "are": a folder that does not exist.
fn nowhere(name: &str) -> PathBuf {
    Path::new("/nonexistent-facebake-fuzz").join(name)
}

/// What every clip a reader returns holds: #T × #M samples, unique names, a rate.
fn check_clip(clip: &MarkerClip) {
    let m = clip.names.len();
    assert_eq!(clip.positions.len(), clip.present.len());
    if m > 0 {
        assert_eq!(clip.positions.len() % m, 0);
    }
    assert!(clip.rate_hz > 0.0, "rate {}", clip.rate_hz);
    let unique: std::collections::HashSet<&String> = clip.names.iter().collect();
    assert_eq!(unique.len(), m, "names are unique");
}

/// The TRC reader, on text as `facebake` reads it (lossy UTF-8).
pub fn trc(data: &[u8]) {
    if let Ok(clip) = trc::parse(&String::from_utf8_lossy(data)) {
        check_clip(&clip);
    }
}

/// The C3D reader.
pub fn c3d(data: &[u8]) {
    if let Ok(r) = c3d::parse_full(data) {
        check_clip(&r.clip);
    }
}

/// The CSV reader. The first byte picks the options (separator given or detected, a
/// rate, a unit, a label column), so that header shapes of every kind reach the data
/// rows: the label column, when asked for, is the header's first cell, which exists.
pub fn csv(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    let separator = [None, Some(','), Some(';'), Some('\t')][(pick & 3) as usize];
    let label_column = (pick & 4 != 0)
        .then(|| {
            let first = text.lines().next().unwrap_or("");
            let sep = separator.unwrap_or(',');
            first
                .split(sep)
                .next()
                .map(|c| c.trim().trim_matches('"').to_string())
        })
        .flatten();
    let opts = csv::CsvOptions {
        separator,
        rate_hz: (pick & 8 != 0).then_some(60.0),
        units: (pick & 16 != 0).then_some(mocap::Units::Mm),
        label_column,
    };
    if let Ok(r) = csv::parse(&text, &opts) {
        check_clip(&r.clip);
        if let Some(labels) = &r.labels {
            assert_eq!(labels.len(), r.clip.frame_count());
        }
    }
}

/// The glTF/GLB loader (a GLB when the input starts with its magic), then `inspect`'s
/// summary of the same bytes.
pub fn gltf(data: &[u8]) {
    let name = if data.starts_with(b"glTF") {
        "fuzz.glb"
    } else {
        "fuzz.gltf"
    };
    let path = nowhere(name);
    let _ = gltf_load::load_bytes(&path, data.to_vec(), &MeshSelect::default(), 1.0);
    let _ = crate::tools::inspect::inspect_gltf_bytes(&path, data);
}

/// The OBJ loader (parse, triangulation, welding, the mesh checks).
pub fn obj(data: &[u8]) {
    let _ = gltf_load::load_bytes(
        &nowhere("fuzz.obj"),
        data.to_vec(),
        &MeshSelect::default(),
        0.01,
    );
}

/// The bake recipe: parse, then resolve (its files are not found).
pub fn recipe(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = nowhere("fuzz.yaml");
    if let Ok(r) = crate::pipeline::recipe::parse(text, &path) {
        let _ = crate::pipeline::recipe::plan::resolve(r, &path, None);
    }
}

/// A marker map (`markers:`) and a points file (`points:`, `facebake markers` input).
pub fn marker_map(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = nowhere("markers.yaml");
    let _ = crate::pipeline::recipe::parse_marker_map(text, &path);
    let _ = crate::pipeline::recipe::points::parse(text, &path);
}

/// The eval recipe (parse, then resolve: its files are not found) and the capture recipe,
/// told apart as `facebake eval` tells them.
pub fn eval_recipe(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = nowhere("eval.yaml");
    if crate::tools::eval::capture::is_capture_recipe_text(text) {
        let _ = crate::tools::eval::capture::parse_recipe(text, &path);
    } else if let Ok(r) = crate::tools::eval::recipe::parse(text, &path) {
        let _ = crate::tools::eval::recipe::resolve(r, &path);
    }
}

/// The Live Link Face take reader (text as `facebake` reads it, lossy UTF-8). The first
/// byte's low bit gives a timecode rate, so both the inferred and the given rate are
/// reached.
pub fn livelink(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let opts = crate::io::take::TakeOptions {
        timecode_rate: (pick & 1 != 0).then_some(60.0),
    };
    if let Ok(t) = crate::io::take::livelink::parse(&String::from_utf8_lossy(rest), &opts) {
        let (n, k) = (t.times.len(), t.names.len());
        assert!(n > 0 && t.weights.len() == n * k);
        assert!(t.times.windows(2).all(|w| w[0] < w[1]) && t.times[0] == 0.0);
        for a in [&t.head, &t.left_eye, &t.right_eye].into_iter().flatten() {
            assert_eq!(a.len(), n);
        }
        assert!(t.rate_hz > 0.0);
    }
}

/// A fuzz entry: any bytes in, nothing out (a bug panics, hangs or allocates).
pub type Entry = fn(&[u8]);

/// Each entry by the name of its fuzz target.
pub const TARGETS: [(&str, Entry); 9] = [
    ("trc", trc),
    ("c3d", c3d),
    ("csv", csv),
    ("gltf", gltf),
    ("obj", obj),
    ("recipe", recipe),
    ("marker_map", marker_map),
    ("eval_recipe", eval_recipe),
    ("livelink", livelink),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Every entry takes the project's own files, truncated and bit-flipped, without a
    /// panic (the fuzz targets' seeds come from the same files).
    #[test]
    fn entries_take_the_fixtures_cut_and_flipped() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files: Vec<PathBuf> = [
            "fixtures",
            "fixtures/hostile",
            "recipes",
            "recipes/eval",
            "recipes/maps",
            "recipes/real",
        ]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).into_iter().flatten())
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
        files.sort();
        assert!(files.len() > 5, "fixtures found: {files:?}");
        for f in &files {
            let bytes = std::fs::read(f).unwrap();
            if bytes.len() > 4 << 20 {
                continue;
            }
            for (_, entry) in TARGETS {
                entry(&bytes);
                entry(&bytes[..bytes.len() / 2]);
                let mut flipped = bytes.clone();
                for k in (0..flipped.len()).step_by(97) {
                    flipped[k] ^= 0x5a;
                }
                entry(&flipped);
            }
        }
    }
}

//! `facebake inspect FILE`: a summary of a mocap file (markers, frames, rate, units, gaps
//! per marker) or of a glTF file (meshes, primitives, morph targets, animations, sizes).

use std::path::Path;

use serde::Serialize;

use crate::core::error::{Error, Result};
use crate::core::text::count;
use crate::io::mocap;

/// Gaps of one marker.
#[derive(Debug, Clone, Serialize)]
pub struct MarkerGaps {
    pub marker: String,
    pub missing_samples: usize,
    pub gaps: usize,
    pub longest_gap: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct MocapSummary {
    pub file: String,
    pub markers: Vec<String>,
    pub frames: usize,
    pub rate_hz: f64,
    pub duration_s: f64,
    pub units: Option<String>,
    /// Markers with at least one missing sample.
    pub gaps: Vec<MarkerGaps>,
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PrimitiveSummary {
    pub vertices: usize,
    pub triangles: usize,
    pub attributes: Vec<String>,
    pub targets: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct MeshSummary {
    pub name: Option<String>,
    pub primitives: Vec<PrimitiveSummary>,
    pub target_names: Vec<String>,
    pub nodes: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct AnimationSummary {
    pub name: Option<String>,
    pub channels: usize,
    pub keys: usize,
    pub duration_s: f32,
    pub paths: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct GltfSummary {
    pub file: String,
    pub bytes: u64,
    pub generator: Option<String>,
    pub nodes: usize,
    pub meshes: Vec<MeshSummary>,
    pub animations: Vec<AnimationSummary>,
    pub buffer_bytes: u64,
    pub extensions_used: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Summary {
    Mocap(MocapSummary),
    Gltf(GltfSummary),
}

/// Reads and summarises `path` (by extension).
pub fn inspect(path: &Path) -> Result<Summary> {
    inspect_with(path, &mocap::LoadOptions::default())
}

/// [`inspect`], reading a mocap file with `opts` (e.g. the rate of a CSV without a time
/// column).
pub fn inspect_with(path: &Path, opts: &mocap::LoadOptions) -> Result<Summary> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "gltf" || ext == "glb" {
        return inspect_gltf(path).map(Summary::Gltf);
    }
    let clip = mocap::load_with(path, opts)?.clip;
    let m = clip.names.len();
    let frames = clip.frame_count();
    let mut gaps = Vec::new();
    for (k, name) in clip.names.iter().enumerate() {
        let (mut missing, mut count, mut longest, mut run) = (0, 0, 0, 0);
        for f in 0..frames {
            if clip.present[f * m + k] {
                run = 0;
            } else {
                missing += 1;
                if run == 0 {
                    count += 1;
                }
                run += 1;
                longest = longest.max(run);
            }
        }
        if missing > 0 {
            gaps.push(MarkerGaps {
                marker: name.clone(),
                missing_samples: missing,
                gaps: count,
                longest_gap: longest,
            });
        }
    }
    Ok(Summary::Mocap(MocapSummary {
        file: path.display().to_string(),
        markers: clip.names.clone(),
        frames,
        rate_hz: clip.rate_hz,
        duration_s: frames.saturating_sub(1) as f64 / clip.rate_hz,
        units: clip.units.map(|u| u.as_str().to_string()),
        gaps,
        warnings: clip
            .warnings
            .iter()
            .map(|w| {
                format!(
                    "{}{}",
                    w.line.map(|l| format!("line {l}: ")).unwrap_or_default(),
                    w.message
                )
            })
            .collect(),
    }))
}

fn inspect_gltf(path: &Path) -> Result<GltfSummary> {
    if path.is_dir() {
        return Err(Error::Mesh {
            path: path.to_path_buf(),
            line: None,
            message: "is a directory, not a glTF file".into(),
        });
    }
    let file = crate::io::mesh::gltf_load::read_mesh_file(path)?;
    inspect_gltf_bytes(path, &file)
}

/// Per buffer of the glTF file `file`: whether it is an EXT_meshopt_compression fallback
/// buffer (no bytes stored: its views are decoded from another buffer's).
fn meshopt_fallback_buffers(file: &[u8]) -> Vec<bool> {
    let json: Option<serde_json::Value> = if file.starts_with(b"glTF") {
        gltf::Glb::from_slice(file)
            .ok()
            .and_then(|g| serde_json::from_slice(&g.json).ok())
    } else {
        serde_json::from_slice(file).ok()
    };
    json.and_then(|j| {
        j["buffers"].as_array().map(|b| {
            b.iter()
                .map(|x| {
                    x["extensions"][crate::io::mesh::gltf_load::MESHOPT_EXTENSION]["fallback"]
                        .as_bool()
                        .unwrap_or(false)
                })
                .collect()
        })
    })
    .unwrap_or_default()
}

/// The summary of a glTF file whose bytes are read (its external buffers are read from
/// beside `path`).
pub fn inspect_gltf_bytes(path: &Path, file: &[u8]) -> Result<GltfSummary> {
    let err = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let bytes = file.len() as u64;
    let g = crate::io::mesh::gltf_load::parse_for_structure(file)
        .map_err(|e| err(format!("cannot read: {e}")))?;
    let fallback = meshopt_fallback_buffers(file);
    let buffers =
        crate::io::mesh::gltf_buffers::import_except(&g.document, path.parent(), g.blob, &fallback)
            .map_err(|e| err(format!("cannot read its buffers: {e}")))?;
    let doc = g.document;
    let meshes = doc
        .meshes()
        .map(|mesh| {
            let primitives = mesh
                .primitives()
                .map(|p| {
                    let vertices = p.get(&gltf::Semantic::Positions).map_or(0, |a| a.count());
                    let triangles = p.indices().map_or(vertices, |a| a.count()) / 3;
                    PrimitiveSummary {
                        vertices,
                        triangles,
                        attributes: p.attributes().map(|(s, _)| s.to_string()).collect(),
                        targets: p.morph_targets().len(),
                    }
                })
                .collect();
            let target_names = mesh
                .extras()
                .as_ref()
                .and_then(|e| serde_json::from_str::<serde_json::Value>(e.get()).ok())
                .and_then(|v| {
                    v["targetNames"].as_array().map(|a| {
                        a.iter()
                            .filter_map(|n| n.as_str().map(str::to_string))
                            .collect()
                    })
                })
                .unwrap_or_default();
            let nodes = doc
                .nodes()
                .filter(|n| n.mesh().map(|m| m.index()) == Some(mesh.index()))
                .map(|n| n.name().unwrap_or("<unnamed>").to_string())
                .collect();
            MeshSummary {
                name: mesh.name().map(str::to_string),
                primitives,
                target_names,
                nodes,
            }
        })
        .collect();
    let animations = doc
        .animations()
        .map(|a| {
            let mut keys = 0;
            let mut duration = 0.0f32;
            let mut paths = Vec::new();
            for ch in a.channels() {
                // From the input accessor's count and max (the spec requires both), not
                // its data: a compressed view cannot be read as it is stored.
                let input = ch.sampler().input();
                keys = keys.max(input.count());
                let last = input
                    .max()
                    .and_then(|m| m.get(0).and_then(|x| x.as_f64()))
                    .unwrap_or(0.0) as f32;
                duration = duration.max(last);
                let p = match ch.target().property() {
                    gltf::animation::Property::Translation => "translation",
                    gltf::animation::Property::Rotation => "rotation",
                    gltf::animation::Property::Scale => "scale",
                    gltf::animation::Property::MorphTargetWeights => "weights",
                }
                .to_string();
                if !paths.contains(&p) {
                    paths.push(p);
                }
            }
            AnimationSummary {
                name: a.name().map(str::to_string),
                channels: a.channels().count(),
                keys,
                duration_s: duration,
                paths,
            }
        })
        .collect();
    Ok(GltfSummary {
        file: path.display().to_string(),
        bytes,
        generator: doc.as_json().asset.generator.clone(),
        nodes: doc.nodes().count(),
        meshes,
        animations,
        buffer_bytes: buffers.iter().map(|b| b.len() as u64).sum(),
        extensions_used: doc.extensions_used().map(str::to_string).collect(),
    })
}

impl Summary {
    /// Human-readable text.
    pub fn text(&self) -> String {
        let mut s = String::new();
        match self {
            Summary::Mocap(m) => {
                s += &format!(
                    "{}: {} markers, {} frames at {} Hz ({:.2} s), units {}\n",
                    m.file,
                    m.markers.len(),
                    m.frames,
                    m.rate_hz,
                    m.duration_s,
                    m.units.as_deref().unwrap_or("not stated")
                );
                s += &format!("markers: {}\n", m.markers.join(", "));
                if m.gaps.is_empty() {
                    s += "no missing samples\n";
                }
                for g in &m.gaps {
                    s += &format!(
                        "gap: {} misses {} in {}, longest {}\n",
                        g.marker,
                        count(g.missing_samples, "sample"),
                        count(g.gaps, "gap"),
                        count(g.longest_gap, "frame")
                    );
                }
                for w in &m.warnings {
                    s += &format!("warning: {w}\n");
                }
            }
            Summary::Gltf(g) => {
                s += &format!(
                    "{}: {} bytes, generator {}, {} nodes\n",
                    g.file,
                    g.bytes,
                    g.generator.as_deref().unwrap_or("-"),
                    g.nodes
                );
                if !g.extensions_used.is_empty() {
                    s += &format!("extensions: {}\n", g.extensions_used.join(", "));
                }
                for m in &g.meshes {
                    s += &format!(
                        "mesh {} (nodes: {})\n",
                        m.name.as_deref().unwrap_or("<unnamed>"),
                        m.nodes.join(", ")
                    );
                    for (i, p) in m.primitives.iter().enumerate() {
                        s += &format!(
                            "  primitive {i}: {} vertices, {} triangles, {}, attributes {}\n",
                            p.vertices,
                            p.triangles,
                            count(p.targets, "target"),
                            p.attributes.join(" ")
                        );
                    }
                    if !m.target_names.is_empty() {
                        s += &format!("  targets: {}\n", m.target_names.join(", "));
                    }
                }
                for a in &g.animations {
                    s += &format!(
                        "animation {}: {} ({}), {}, {:.3} s\n",
                        a.name.as_deref().unwrap_or("<unnamed>"),
                        count(a.channels, "channel"),
                        a.paths.join(", "),
                        count(a.keys, "key"),
                        a.duration_s
                    );
                }
            }
        }
        s
    }
}

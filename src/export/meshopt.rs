//! EXT_meshopt_compression (`output.compress: meshopt`), with the meshoptimizer library
//! itself (the `meshopt` crate builds its C++ sources).
//!
//! It runs on a finished, quantized document ([`super::quantize`], the grid of the deltas
//! chosen from `output.compress_tolerance_mm`) and rewrites its storage, one buffer view
//! per accessor:
//! - base POSITION of a mesh on a grid: UNSIGNED_SHORT codes of that grid, the offset in
//!   the translation of the leaf node that carries the grid's scale (the rest shape moves
//!   by at most half a step per component: measured and reported);
//! - base NORMAL and TANGENT: 8-bit octahedral (filter OCTAHEDRAL);
//! - TEXCOORD in [0, 1]: normalized UNSIGNED_SHORT;
//! - morph-target POSITION deltas: the integer codes, dense (sparse accessors become
//!   dense: runs of zeros cost almost nothing in the codec); NORMAL/TANGENT deltas as
//!   normalized BYTE (a component beyond ±1, a normal turned by more than 90° at a fold,
//!   is clamped: counted, measured and reported);
//! - indices: UNSIGNED_SHORT where they fit, mode TRIANGLES (INDICES for other modes);
//! - animation times and transforms: FLOAT; `weights` outputs: FLOAT with the
//!   EXPONENTIAL filter, each target on a power-of-two step, as coarse as keeps the
//!   motion the rounding causes (measured, or bounded for very large meshes) within the
//!   tolerance;
//! - everything else keeps its format; images are copied uncompressed.
//!
//! Every view is encoded (vertex codec version 0, the one the extension defines), decoded
//! again and compared with what was meant; the errors of the lossy steps are measured on
//! the decoded values. The uncompressed layout lives in a second buffer marked
//! `fallback` with no data, so the extension is listed in `extensionsRequired` too: a
//! loader without a meshopt decoder (Blender's importer, 5.0) refuses the file.

use rayon::prelude::*;
use serde_json::{Value, json};

use super::Document;
use crate::core::geom;
use crate::io::mesh::buffer::{
    ARRAY_BUFFER, BYTE, ELEMENT_ARRAY_BUFFER, FLOAT, SHORT, UNSIGNED_SHORT, array_mut, index_bytes,
};
use crate::io::mesh::gltf_load::QUANTIZATION_EXTENSION;
use crate::io::mesh::transform::{self, Affine};

/// Who loads a compressed file, as the bake summary says it.
pub const LOADERS: &str = "the file requires EXT_meshopt_compression: three.js with its MeshoptDecoder loads it; Blender's importer (bpy 5.0.1) refuses it (bake without output.compress for Blender)";

/// The extension's name.
pub const EXTENSION: &str = "EXT_meshopt_compression";

const UNSIGNED_INT: u64 = 5125;

/// What compression did and cost (the worst over the document).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Bytes of the binary buffer before (the quantized document) and after.
    pub bytes_before: usize,
    pub bytes_after: usize,
    /// Buffer views written compressed.
    pub compressed_views: usize,
    /// Guaranteed bound and measured maximum of the rest-position error, metres of scene.
    pub rest_bound_m: f64,
    pub rest_max_error_m: f64,
    /// Largest error of a base NORMAL/TANGENT component after the octahedral filter.
    pub max_normal_error: f64,
    /// Largest error of a NORMAL/TANGENT delta component (8-bit), against the 16-bit
    /// codes it was made from.
    pub max_normal_delta_error: f64,
    /// NORMAL/TANGENT delta components beyond ±1 that were clamped (normalized BYTE
    /// holds ±1).
    pub clamped_normal_components: usize,
    /// Largest error of a TEXCOORD component.
    pub max_texcoord_error: f64,
    /// Largest error of an animated weight.
    pub max_weight_error: f64,
    /// The most the weights' errors move a vertex at any time, metres of scene: measured
    /// ([`Driven`]), or Σ over targets of the target's worst weight error times its
    /// largest delta where the mesh is too large to measure.
    pub weight_bound_m: f64,
    /// Triangle primitives renumbered (`output.vertex_order: optimized`).
    pub reordered_primitives: usize,
}

/// How one accessor is used, which decides how it is stored.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Position(usize),
    Normal,
    Tangent,
    TexCoord,
    Attribute,
    Indices(bool),
    TargetPosition(usize),
    TargetUnit,
    AnimInput,
    Weights,
    AnimOutput,
    Other,
}

/// An accessor as stored after compression: tightly packed elements padded to `stride`.
struct Stored {
    component: u64,
    normalized: bool,
    /// Element size in bytes as the codec sees it (a multiple of 4 for attributes).
    stride: usize,
    count: usize,
    bytes: Vec<u8>,
    mode: &'static str,
    filter: Option<&'static str>,
    /// Buffer view target and whether the view states its stride (vertex attributes).
    target: Option<u32>,
    min_max: Option<(Vec<f64>, Vec<f64>)>,
}

fn component_size(c: u64) -> usize {
    match c {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    }
}

fn type_width(t: &str) -> usize {
    match t {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        _ => 0,
    }
}

fn u(v: &Value) -> usize {
    v.as_u64().unwrap_or(0) as usize
}

/// The dense, tightly packed bytes of accessor `a` (sparse substitution applied).
fn dense_bytes(json: &Value, bin: &[u8], a: &Value) -> Result<Vec<u8>, String> {
    let csize = component_size(a["componentType"].as_u64().unwrap_or(FLOAT as u64));
    let elem = csize * type_width(a["type"].as_str().unwrap_or(""));
    let count = u(&a["count"]);
    let mut out = vec![0u8; elem * count];
    let slice = |view: usize, offset: usize, len: usize| -> Result<&[u8], String> {
        let v = &json["bufferViews"][view];
        let start = u(&v["byteOffset"]) + offset;
        bin.get(start..start + len)
            .ok_or_else(|| format!("buffer view {view} is outside the buffer"))
    };
    if let Some(view) = a["bufferView"].as_u64().map(|v| v as usize) {
        let stride = json["bufferViews"][view]["byteStride"]
            .as_u64()
            .map_or(elem, |s| s as usize);
        let off = u(&a["byteOffset"]);
        for i in 0..count {
            out[i * elem..(i + 1) * elem].copy_from_slice(slice(view, off + i * stride, elem)?);
        }
    }
    if let Some(s) = a.get("sparse") {
        let n = u(&s["count"]);
        let ic = s["indices"]["componentType"]
            .as_u64()
            .unwrap_or(UNSIGNED_INT);
        let isz = component_size(ic);
        let idx = slice(
            u(&s["indices"]["bufferView"]),
            u(&s["indices"]["byteOffset"]),
            n * isz,
        )?;
        let vals = slice(
            u(&s["values"]["bufferView"]),
            u(&s["values"]["byteOffset"]),
            n * elem,
        )?;
        for k in 0..n {
            let b = &idx[k * isz..(k + 1) * isz];
            let i = match isz {
                1 => b[0] as usize,
                2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
            };
            if i >= count {
                return Err(format!(
                    "a sparse index ({i}) is beyond the accessor's count"
                ));
            }
            out[i * elem..(i + 1) * elem].copy_from_slice(&vals[k * elem..(k + 1) * elem]);
        }
    }
    Ok(out)
}

/// The component values of packed bytes (normalized ones as their glTF value).
fn values(bytes: &[u8], component: u64, normalized: bool) -> Vec<f64> {
    let n = |x: f64, m: f64| if normalized { (x / m).max(-1.0) } else { x };
    match component {
        5120 => bytes.iter().map(|&b| n(b as i8 as f64, 127.0)).collect(),
        5121 => bytes.iter().map(|&b| n(b as f64, 255.0)).collect(),
        5122 => bytes
            .chunks_exact(2)
            .map(|c| n(i16::from_le_bytes([c[0], c[1]]) as f64, 32767.0))
            .collect(),
        5123 => bytes
            .chunks_exact(2)
            .map(|c| n(u16::from_le_bytes([c[0], c[1]]) as f64, 65535.0))
            .collect(),
        5125 => bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
            .collect(),
        _ => bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
            .collect(),
    }
}

/// Pads each `elem`-byte element of `bytes` to `stride` bytes with zeros.
fn pad(bytes: &[u8], elem: usize, stride: usize) -> Vec<u8> {
    if elem == stride {
        return bytes.to_vec();
    }
    let mut out = Vec::with_capacity(bytes.len() / elem.max(1) * stride);
    for e in bytes.chunks_exact(elem) {
        out.extend_from_slice(e);
        out.resize(out.len() + stride - elem, 0);
    }
    out
}

/// The role of every accessor (`Other` where two uses disagree).
fn roles(json: &Value) -> Vec<Role> {
    let n = json["accessors"].as_array().map_or(0, Vec::len);
    let mut roles: Vec<Option<Role>> = vec![None; n];
    let mut set = |i: &Value, r: Role| {
        if let Some(i) = i.as_u64().map(|i| i as usize).filter(|&i| i < n) {
            roles[i] = Some(match roles[i] {
                None => r,
                Some(old) if old == r => r,
                Some(_) => Role::Other,
            });
        }
    };
    for (m, mesh) in json["meshes"].as_array().into_iter().flatten().enumerate() {
        for p in mesh["primitives"].as_array().into_iter().flatten() {
            for (k, a) in p["attributes"].as_object().into_iter().flatten() {
                let r = match k.as_str() {
                    "POSITION" => Role::Position(m),
                    "NORMAL" => Role::Normal,
                    "TANGENT" => Role::Tangent,
                    t if t.starts_with("TEXCOORD_") => Role::TexCoord,
                    _ => Role::Attribute,
                };
                set(a, r);
            }
            let triangles = p["mode"].as_u64().unwrap_or(4) == 4;
            set(&p["indices"], Role::Indices(triangles));
            for t in p["targets"].as_array().into_iter().flatten() {
                for (k, a) in t.as_object().into_iter().flatten() {
                    let r = match k.as_str() {
                        "POSITION" => Role::TargetPosition(m),
                        "NORMAL" | "TANGENT" => Role::TargetUnit,
                        _ => Role::Other,
                    };
                    set(a, r);
                }
            }
        }
    }
    for a in json["animations"].as_array().into_iter().flatten() {
        let samplers = a["samplers"].as_array().map_or(&[][..], Vec::as_slice);
        for ch in a["channels"].as_array().into_iter().flatten() {
            let Some(s) = samplers.get(u(&ch["sampler"])) else {
                continue;
            };
            set(&s["input"], Role::AnimInput);
            let r = if ch["target"]["path"] == "weights" {
                Role::Weights
            } else {
                Role::AnimOutput
            };
            set(&s["output"], r);
        }
    }
    roles
        .into_iter()
        .map(|r| r.unwrap_or(Role::Other))
        .collect()
}

/// A mesh whose deltas are on a grid: its nodes, their common uniform scale (the step),
/// and the integer offset of its base positions (`None`: they do not fit in 16 bits).
struct Grid {
    nodes: Vec<usize>,
    offset: Option<[f64; 3]>,
}

/// The grid of mesh `m`: every node instancing it is a quantization leaf (a uniform scale
/// and nothing else) and one of its target POSITION accessors is integer.
fn mesh_grid(json: &Value, bin: &[u8], m: usize) -> Result<Option<Grid>, String> {
    let nodes: Vec<usize> = json["nodes"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
        .filter(|(_, n)| n["mesh"].as_u64() == Some(m as u64))
        .map(|(i, _)| i)
        .collect();
    let leaf = |n: &Value| {
        let obj = n.as_object();
        let s = &n["scale"];
        obj.is_some_and(|o| {
            !o.contains_key("translation")
                && !o.contains_key("rotation")
                && !o.contains_key("matrix")
                && !o.contains_key("children")
                && !o.contains_key("skin")
        }) && s
            .as_array()
            .is_some_and(|a| a.len() == 3 && a[0] == a[1] && a[1] == a[2])
    };
    if nodes.is_empty() || !nodes.iter().all(|&n| leaf(&json["nodes"][n])) {
        return Ok(None);
    }
    let prims = json["meshes"][m]["primitives"]
        .as_array()
        .map_or(&[][..], Vec::as_slice);
    let integer_target = prims.iter().any(|p| {
        p["targets"].as_array().into_iter().flatten().any(|t| {
            t["POSITION"]
                .as_u64()
                .is_some_and(|a| json["accessors"][a as usize]["componentType"] != FLOAT)
        })
    });
    if !integer_target {
        return Ok(None);
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in prims {
        let a = &json["accessors"][u(&p["attributes"]["POSITION"])];
        if a["componentType"] != FLOAT || a["type"] != "VEC3" {
            return Ok(Some(Grid {
                nodes,
                offset: None,
            }));
        }
        let v = values(&dense_bytes(json, bin, a)?, FLOAT as u64, false);
        for q in v.chunks_exact(3) {
            for c in 0..3 {
                lo[c] = lo[c].min(q[c]);
                hi[c] = hi[c].max(q[c]);
            }
        }
    }
    let offset = lo.map(f64::floor);
    let fits = (0..3).all(|c| hi[c].is_finite() && (hi[c] - offset[c]).round() <= 65535.0);
    Ok(Some(Grid {
        nodes,
        offset: fits.then_some(offset),
    }))
}

/// The largest `|world (e)|` over the instances, `e` a per-component error.
fn scene_norm(worlds: &[Affine], e: [f64; 3]) -> f64 {
    worlds
        .iter()
        .map(|w| geom::norm(w.apply_vector(e)))
        .fold(0.0, f64::max)
}

/// Compresses `doc` (a quantized document): see the module comment. `tolerance` (metres
/// of scene) bounds what the animated weights' rounding may move a vertex.
pub fn compress(
    doc: &Document,
    tolerance: f64,
    order: super::VertexOrder,
) -> Result<(Document, Stats), String> {
    let mut json = doc.json.clone();
    let bin = doc.bin.contiguous();
    let bin = &bin[..];
    let mut stats = Stats {
        bytes_before: bin.len(),
        ..Default::default()
    };
    let roles = roles(&json);
    let mesh_count = json["meshes"].as_array().map_or(0, Vec::len);
    let grids = (0..mesh_count)
        .map(|m| mesh_grid(&json, bin, m))
        .collect::<Result<Vec<_>, _>>()?;
    // The offsets go into the leaves' translations first: the worlds below include them.
    for g in grids.iter().flatten() {
        if let Some(o) = g.offset {
            for &n in &g.nodes {
                let s = json["nodes"][n]["scale"][0].as_f64().unwrap_or(1.0);
                json["nodes"][n]["translation"] = json!(o.map(|x| x * s));
            }
        }
    }
    let worlds = transform::world_transforms(&json)?;
    let mesh_worlds: Vec<Vec<Affine>> = (0..mesh_count)
        .map(|m| {
            json["nodes"]
                .as_array()
                .into_iter()
                .flatten()
                .enumerate()
                .filter(|(_, n)| n["mesh"].as_u64() == Some(m as u64))
                .map(|(i, _)| worlds[i])
                .collect()
        })
        .collect();

    let accessors = json["accessors"].as_array().cloned().unwrap_or_default();
    let target_max = target_maxima(&json, bin, &mesh_worlds)?;
    // Per mesh, once its weights are met: the deltas their rounding is measured on.
    let mut driven: Vec<Option<Option<Driven>>> = (0..mesh_count).map(|_| None).collect();
    let mut stored = Vec::with_capacity(accessors.len());
    // Each accessor's storage (its bytes moved into its group) and its length in bytes.
    let mut stored_meta: Vec<(Stored, usize)> = Vec::with_capacity(accessors.len());
    for (i, a) in accessors.iter().enumerate() {
        let component = a["componentType"].as_u64().unwrap_or(FLOAT as u64);
        let normalized = a["normalized"].as_bool().unwrap_or(false);
        let ty = a["type"].as_str().unwrap_or("");
        let width = type_width(ty);
        let count = u(&a["count"]);
        if width == 0 {
            return Err(format!("accessor {i}: unknown type `{ty}`"));
        }
        let elem = component_size(component) * width;
        let raw = dense_bytes(&json, bin, a)?;
        let vals = || values(&raw, component, normalized);
        let keep = |mode: &'static str, target: Option<u32>| {
            // The format as it was, each element padded to a multiple of 4 bytes (the
            // codec's rule for attributes; integer matrices are refused below).
            let stride = elem.next_multiple_of(4);
            Stored {
                component,
                normalized,
                stride,
                count,
                bytes: pad(&raw, elem, stride),
                mode,
                filter: None,
                target,
                min_max: None,
            }
        };
        if ty.starts_with("MAT") && component != FLOAT as u64 {
            return Err(format!(
                "accessor {i}: integer matrices are not supported by output.compress"
            ));
        }
        let role = roles[i];
        let s = match role {
            Role::Position(m)
                if component == FLOAT as u64
                    && ty == "VEC3"
                    && grids[m].as_ref().is_some_and(|g| g.offset.is_some()) =>
            {
                let o = grids[m].as_ref().and_then(|g| g.offset).expect("checked");
                let v = vals();
                let mut bytes = Vec::with_capacity(count * 8);
                for q in v.chunks_exact(3) {
                    let mut e = [0.0; 3];
                    for c in 0..3 {
                        let code = (q[c] - o[c]).round().clamp(0.0, 65535.0);
                        e[c] = code + o[c] - q[c];
                        bytes.extend_from_slice(&(code as u16).to_le_bytes());
                    }
                    bytes.extend_from_slice(&[0, 0]);
                    stats.rest_max_error_m =
                        stats.rest_max_error_m.max(scene_norm(&mesh_worlds[m], e));
                }
                let half = [0.5; 3];
                let bound = (0..8)
                    .map(|k| {
                        scene_norm(
                            &mesh_worlds[m],
                            [0, 1, 2].map(|c| if k >> c & 1 == 1 { half[c] } else { -half[c] }),
                        )
                    })
                    .fold(0.0, f64::max);
                stats.rest_bound_m = stats.rest_bound_m.max(bound);
                let mut st = Stored {
                    component: UNSIGNED_SHORT as u64,
                    normalized: false,
                    stride: 8,
                    count,
                    bytes,
                    mode: "ATTRIBUTES",
                    filter: None,
                    target: Some(ARRAY_BUFFER),
                    min_max: None,
                };
                st.min_max = Some(min_max_of(&st, 3));
                st
            }
            Role::Normal | Role::Tangent
                if component == FLOAT as u64
                    && (ty == "VEC3" && role == Role::Normal
                        || ty == "VEC4" && role == Role::Tangent) =>
            {
                let v = vals();
                let unit: Vec<[f32; 4]> = v
                    .chunks_exact(width)
                    .map(|q| {
                        [
                            q[0] as f32,
                            q[1] as f32,
                            q[2] as f32,
                            if width == 4 { q[3] as f32 } else { 0.0 },
                        ]
                    })
                    .collect();
                if unit.iter().any(|q| {
                    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                    !(0.99..=1.01).contains(&n)
                }) {
                    keep("ATTRIBUTES", Some(ARRAY_BUFFER))
                } else {
                    let enc: Vec<[i8; 4]> = meshopt::encode_filter_oct(&unit, 8);
                    let mut dec = enc.clone();
                    meshopt::decode_filter_oct(&mut dec);
                    for (q, d) in unit.iter().zip(&dec) {
                        for c in 0..width {
                            let got = (d[c] as f64 / 127.0).max(-1.0);
                            stats.max_normal_error =
                                stats.max_normal_error.max((got - q[c] as f64).abs());
                        }
                    }
                    Stored {
                        component: BYTE as u64,
                        normalized: true,
                        stride: 4,
                        count,
                        bytes: enc.iter().flatten().map(|&b| b as u8).collect(),
                        mode: "ATTRIBUTES",
                        filter: Some("OCTAHEDRAL"),
                        target: Some(ARRAY_BUFFER),
                        min_max: None,
                    }
                }
            }
            Role::TexCoord
                if component == FLOAT as u64
                    && vals().iter().all(|&x| (0.0..=1.0).contains(&x)) =>
            {
                let v = vals();
                let mut bytes = Vec::with_capacity(v.len() * 2);
                for &x in &v {
                    // 12 bits of the 16 (gltfpack's default precision): 1/8192 of the
                    // texture at most.
                    let c = ((x * 4096.0).round() * 16.0).min(65535.0);
                    stats.max_texcoord_error =
                        stats.max_texcoord_error.max((c / 65535.0 - x).abs());
                    bytes.extend_from_slice(&(c as u16).to_le_bytes());
                }
                let stride = (2 * width).next_multiple_of(4);
                Stored {
                    component: UNSIGNED_SHORT as u64,
                    normalized: true,
                    stride,
                    count,
                    bytes: pad(&bytes, 2 * width, stride),
                    mode: "ATTRIBUTES",
                    filter: None,
                    target: Some(ARRAY_BUFFER),
                    min_max: None,
                }
            }
            Role::Indices(triangles) => {
                let v: Vec<u32> = vals().into_iter().map(|x| x as u32).collect();
                let short = v.iter().all(|&x| x < 65535);
                let bytes = index_bytes(&v, short);
                Stored {
                    component: if short {
                        UNSIGNED_SHORT as u64
                    } else {
                        UNSIGNED_INT
                    },
                    normalized: false,
                    stride: if short { 2 } else { 4 },
                    count,
                    bytes,
                    mode: if triangles && count.is_multiple_of(3) {
                        "TRIANGLES"
                    } else {
                        "INDICES"
                    },
                    filter: None,
                    target: Some(ELEMENT_ARRAY_BUFFER),
                    min_max: None,
                }
            }
            Role::TargetPosition(_) => {
                let mut st = keep("ATTRIBUTES", Some(ARRAY_BUFFER));
                st.min_max = Some(min_max_of(&st, width));
                st
            }
            Role::TargetUnit if component == FLOAT as u64 && width == 3 => {
                // Components beyond ±1 (a normal turned by more than 90°, a few vertices
                // of a fold) are clamped, counted and measured like the rest.
                let v = vals();
                let mut bytes = Vec::with_capacity(count * 4);
                for q in v.chunks_exact(3) {
                    for &x in q {
                        if x.abs() > 1.0 {
                            stats.clamped_normal_components += 1;
                        }
                        let c = (x * 127.0).round().clamp(-127.0, 127.0);
                        stats.max_normal_delta_error =
                            stats.max_normal_delta_error.max((c / 127.0 - x).abs());
                        bytes.push(c as i8 as u8);
                    }
                    bytes.push(0);
                }
                Stored {
                    component: BYTE as u64,
                    normalized: true,
                    stride: 4,
                    count,
                    bytes,
                    mode: "ATTRIBUTES",
                    filter: None,
                    target: Some(ARRAY_BUFFER),
                    min_max: None,
                }
            }
            Role::TargetUnit if component == SHORT as u64 && normalized => {
                let v = vals();
                let mut bytes = Vec::with_capacity(count * 4);
                for q in v.chunks_exact(width) {
                    for &x in q {
                        let c = (x * 127.0).round().clamp(-127.0, 127.0);
                        stats.max_normal_delta_error =
                            stats.max_normal_delta_error.max((c / 127.0 - x).abs());
                        bytes.push(c as i8 as u8);
                    }
                }
                let stride = width.next_multiple_of(4);
                Stored {
                    component: BYTE as u64,
                    normalized: true,
                    stride,
                    count,
                    bytes: pad(&bytes, width, stride),
                    mode: "ATTRIBUTES",
                    filter: None,
                    target: Some(ARRAY_BUFFER),
                    min_max: None,
                }
            }
            Role::Weights if component == FLOAT as u64 => {
                let v = vals();
                let keys = keys_of(&json, i);
                let k = (count / keys.max(1)).max(1);
                let mesh = weights_mesh(&json, i);
                let d: Vec<f64> = mesh
                    .and_then(|m| target_max.get(m))
                    .cloned()
                    .unwrap_or_default();
                let d_at = |t: usize| d.get(t).copied().unwrap_or(0.0);
                if let Some(m) = mesh
                    && driven[m].is_none()
                {
                    driven[m] = Some(Driven::of(&json, bin, m, &mesh_worlds[m], &d)?);
                }
                let measure = mesh
                    .and_then(|m| driven[m].as_ref())
                    .and_then(Option::as_ref);
                // A key wider than the codec's 256-byte element is coded value by value,
                // each against its neighbour target: one exponent for all keeps the
                // exponent bytes equal, one per target the mantissas small. The smaller
                // stream is kept.
                let store = |shared: bool| {
                    let (bytes, worst, motion) =
                        measured_weights(&v, k, &d_at, tolerance, shared, measure);
                    let st =
                        weights_stored(bytes, FLOAT as u64, 4, count, keys, Some("EXPONENTIAL"));
                    (st, worst, motion)
                };
                let (mut st, mut worst, mut motion) = store(false);
                if 4 * k > 256 {
                    let (other, w, m) = store(true);
                    if encode(&other)?.len() <= encode(&st)?.len() {
                        (st, worst, motion) = (other, w, m);
                    }
                }
                for &e in &worst {
                    stats.max_weight_error = stats.max_weight_error.max(e);
                }
                stats.weight_bound_m = stats.weight_bound_m.max(motion);
                st
            }
            Role::Weights => {
                let (bytes, c, k) = (raw.clone(), component, keys_of(&json, i));
                weights_stored(bytes, c, component_size(c), count, k, None)
            }
            Role::AnimInput | Role::AnimOutput => keep("ATTRIBUTES", None),
            Role::Position(_)
            | Role::Normal
            | Role::Tangent
            | Role::TexCoord
            | Role::Attribute
            | Role::TargetUnit => keep("ATTRIBUTES", Some(ARRAY_BUFFER)),
            Role::Other => keep("ATTRIBUTES", None),
        };
        stored.push(s);
    }

    if order == super::VertexOrder::Optimized {
        stats.reordered_primitives = reorder_primitives(&json, &mut stored)?;
    }

    // Accessors stored alike share one buffer view (fewer views, and the codec runs over
    // the streams one after another): attributes by stride, filter and target; indices
    // one view each.
    let mut groups: Vec<(Vec<usize>, Stored)> = Vec::new();
    for (i, mut st) in stored.into_iter().enumerate() {
        let len = st.bytes.len();
        let alike = |g: &Stored| {
            st.mode == "ATTRIBUTES"
                && g.mode == "ATTRIBUTES"
                && g.stride == st.stride
                && g.filter == st.filter
                && g.target == st.target
        };
        match groups.iter_mut().find(|(_, g)| alike(g)) {
            Some((members, g)) => {
                members.push(i);
                g.bytes.append(&mut st.bytes);
                g.count += len / st.stride;
            }
            None => {
                let first = Stored {
                    component: st.component,
                    normalized: st.normalized,
                    stride: st.stride,
                    count: len / st.stride,
                    bytes: std::mem::take(&mut st.bytes),
                    mode: st.mode,
                    filter: st.filter,
                    target: st.target,
                    min_max: None,
                };
                groups.push((vec![i], first));
            }
        }
        stored_meta.push((st, len));
    }
    // Encode in parallel (in order), then check each by decoding it.
    let encoded: Vec<Vec<u8>> = groups
        .par_iter()
        .map(|(_, g)| encode(g))
        .collect::<Result<_, _>>()?;
    for ((members, g), e) in groups.iter().zip(&encoded) {
        let back = decode(g, e).map_err(|m| format!("accessor {}: {m}", members[0]))?;
        if !same_data(g, &back) {
            return Err(format!(
                "accessor {}: meshopt did not decode to what was encoded (please report this)",
                members[0]
            ));
        }
    }

    // Layout: compressed data in buffer 0 (images kept raw there too), the uncompressed
    // layout in buffer 1, the fallback without data.
    let old_views = json["bufferViews"].as_array().cloned().unwrap_or_default();
    let mut new_bin = Vec::new();
    let mut views = Vec::new();
    let mut fallback = 0usize;
    let align = |v: &mut Vec<u8>| {
        while !v.len().is_multiple_of(4) {
            v.push(0);
        }
    };
    for ((members, g), e) in groups.iter().zip(&encoded) {
        align(&mut new_bin);
        let off = new_bin.len();
        new_bin.extend_from_slice(e);
        fallback = fallback.next_multiple_of(4);
        let length = g.bytes.len();
        let mut ext = json!({
            "buffer": 0, "byteOffset": off, "byteLength": e.len(),
            "byteStride": g.stride, "count": g.bytes.len() / g.stride, "mode": g.mode,
        });
        if let Some(f) = g.filter {
            ext["filter"] = json!(f);
        }
        let mut view = json!({
            "buffer": 1, "byteOffset": fallback, "byteLength": length,
            "extensions": { EXTENSION: ext },
        });
        if let Some(t) = g.target {
            view["target"] = json!(t);
            if t == ARRAY_BUFFER {
                view["byteStride"] = json!(g.stride);
            }
        }
        fallback += length;
        views.push(view);
        let mut within = 0usize;
        for &i in members {
            let (s, len) = &stored_meta[i];
            let a = &mut json["accessors"][i];
            let obj = a.as_object_mut().ok_or("accessor is not an object")?;
            obj.remove("sparse");
            obj.remove("byteOffset");
            if within > 0 {
                obj.insert("byteOffset".into(), json!(within));
            }
            within += len;
            obj.insert("bufferView".into(), json!(views.len() - 1));
            obj.insert("componentType".into(), json!(s.component));
            if s.normalized {
                obj.insert("normalized".into(), json!(true));
            } else {
                obj.remove("normalized");
            }
            match &s.min_max {
                Some((lo, hi)) => {
                    obj.insert("min".into(), json!(lo));
                    obj.insert("max".into(), json!(hi));
                }
                None if s.component != a_component(&accessors[i]) || s.normalized => {
                    obj.remove("min");
                    obj.remove("max");
                }
                None => {}
            }
        }
        stats.compressed_views += 1;
    }
    // Images (and anything else outside an accessor) keep their bytes, uncompressed.
    for (i, img) in json["images"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let Some(v) = img["bufferView"].as_u64().map(|v| v as usize) else {
            continue;
        };
        let ov = &old_views[v];
        let start = u(&ov["byteOffset"]);
        let data = bin
            .get(start..start + u(&ov["byteLength"]))
            .ok_or_else(|| format!("image {i}: its buffer view is outside the buffer"))?;
        align(&mut new_bin);
        views.push(json!({ "buffer": 0, "byteOffset": new_bin.len(), "byteLength": data.len() }));
        new_bin.extend_from_slice(data);
        json["images"][i]["bufferView"] = json!(views.len() - 1);
    }
    align(&mut new_bin);
    json["bufferViews"] = Value::Array(views);
    json["buffers"] = json!([
        { "byteLength": new_bin.len() },
        { "byteLength": fallback.max(4), "extensions": { EXTENSION: { "fallback": true } } },
    ]);
    for key in ["extensionsUsed", "extensionsRequired"] {
        let list = array_mut(&mut json, key);
        for ext in [QUANTIZATION_EXTENSION, EXTENSION] {
            if !list.iter().any(|e| e == ext) {
                list.push(json!(ext));
            }
        }
    }
    stats.bytes_after = new_bin.len();
    Ok((
        Document {
            json,
            bin: new_bin.into(),
            quantization: doc.quantization.clone(),
        },
        stats,
    ))
}

fn a_component(a: &Value) -> u64 {
    a["componentType"].as_u64().unwrap_or(FLOAT as u64)
}

/// `output.vertex_order: optimized`: each triangle primitive whose accessors no other
/// primitive shares is renumbered ([`super::reorder`]) where that makes its streams, each
/// encoded alone, smaller. How many were.
fn reorder_primitives(json: &Value, stored: &mut [Stored]) -> Result<usize, String> {
    let primitives: Vec<&Value> = json["meshes"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|m| m["primitives"].as_array().into_iter().flatten())
        .collect();
    let vertex_data = |p: &Value| -> Vec<usize> {
        let targets = p["targets"].as_array().into_iter().flatten();
        let maps = std::iter::once(&p["attributes"]).chain(targets);
        maps.flat_map(|m| m.as_object().into_iter().flatten().map(|(_, a)| u(a)))
            .collect()
    };
    let mut uses = vec![0usize; stored.len()];
    for p in &primitives {
        for a in vertex_data(p)
            .into_iter()
            .chain(p["indices"].as_u64().map(|i| i as usize))
        {
            if let Some(n) = uses.get_mut(a) {
                *n += 1;
            }
        }
    }
    let mut reordered = 0;
    for p in &primitives {
        let Some(ix) = p["indices"].as_u64().map(|i| i as usize) else {
            continue;
        };
        let attrs = vertex_data(p);
        let Some(&first) = attrs.first() else {
            continue;
        };
        let n = stored.get(first).map_or(0, |s| s.count);
        let own = |a: usize| uses.get(a) == Some(&1);
        if p["mode"].as_u64().unwrap_or(4) != 4
            || stored.get(ix).is_none_or(|s| s.mode != "TRIANGLES")
            || !own(ix)
            || !attrs.iter().all(|&a| {
                own(a)
                    && stored[a].mode == "ATTRIBUTES"
                    && stored[a].count == n
                    && stored[a].bytes.len() == n * stored[a].stride
            })
        {
            continue;
        }
        let indices = index_values(&stored[ix]);
        if indices.iter().any(|&i| i as usize >= n) {
            continue;
        }
        let (renumbered, remap) = super::reorder::plan(&indices, n);
        // Each stream in the new order, beside the one it would replace.
        let with = |s: &Stored, bytes: Vec<u8>| Stored {
            bytes,
            min_max: None,
            ..*s
        };
        let mut trials = vec![(
            ix,
            with(
                &stored[ix],
                index_bytes(&renumbered, stored[ix].stride == 2),
            ),
        )];
        for &a in &attrs {
            let s = &stored[a];
            trials.push((
                a,
                with(s, super::reorder::permute(&s.bytes, s.stride, &remap)),
            ));
        }
        let (mut before, mut after) = (0, 0);
        for (a, trial) in &trials {
            before += encode(&stored[*a])?.len();
            after += encode(trial)?.len();
        }
        if after < before {
            for (a, trial) in trials {
                stored[a].bytes = trial.bytes;
            }
            reordered += 1;
        }
    }
    Ok(reordered)
}

/// Keys of the sampler whose output is accessor `out`: weights per key is its count over
/// this.
fn keys_of(json: &Value, out: usize) -> usize {
    for a in json["animations"].as_array().into_iter().flatten() {
        for s in a["samplers"].as_array().into_iter().flatten() {
            if u(&s["output"]) == out {
                return u(&json["accessors"][u(&s["input"])]["count"]).max(1);
            }
        }
    }
    1
}

/// A weights output of `count` values of `size` bytes, `keys` keys: one codec element per
/// key where its weights make a legal element (the codec predicts each key from the one
/// before), else per whole keys making a multiple of 4 bytes (7 shorts: two keys, 28
/// bytes), else per 4 bytes; the view padded to whole elements.
fn weights_stored(
    bytes: Vec<u8>,
    component: u64,
    size: usize,
    count: usize,
    keys: usize,
    filter: Option<&'static str>,
) -> Stored {
    let per_key = (count / keys.max(1)) * size;
    // The fewest whole keys making a multiple of 4 bytes; a filter works per key.
    let whole_keys = per_key * 4 / gcd(per_key.max(1), 4);
    let stride = if count.is_multiple_of(keys.max(1))
        && per_key > 0
        && whole_keys <= 256
        && (filter.is_none() || whole_keys == per_key)
    {
        whole_keys
    } else {
        4
    };
    let mut bytes = bytes;
    bytes.resize(bytes.len().next_multiple_of(stride), 0);
    Stored {
        component,
        normalized: component != FLOAT as u64,
        stride,
        count,
        bytes,
        mode: "ATTRIBUTES",
        filter,
        target: None,
        min_max: None,
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Delta values held per mesh to measure its weights (64 MiB); a mesh with more (a
/// frames bake's thousand targets) keeps the steps of the sum bound.
const DRIVEN_LIMIT: usize = 1 << 23;

/// What a mesh's weight errors can move, per primitive: its targets' POSITION deltas and,
/// per vertex, `g(v) = √Σ_t (|delta_t(v)| / d_t)²` with `d_t` the target's largest delta
/// (metres of scene). By Cauchy–Schwarz a key's errors ε move vertex v by at most
/// `‖(ε_t d_t)_t‖ · g(v)`, so only the vertices where that exceeds the tolerance need the
/// exact sum.
struct Driven {
    primitives: Vec<DrivenPrimitive>,
    worlds: Vec<Affine>,
    d: Vec<f64>,
}

struct DrivenPrimitive {
    /// Target-major: target t's deltas at `t·3n..`, as the accessors hold them (the
    /// worlds take them to metres of scene).
    deltas: Vec<f64>,
    n: usize,
    g: Vec<f64>,
}

impl Driven {
    /// None when the deltas are too many to hold ([`DRIVEN_LIMIT`]) or a target has no
    /// POSITION.
    fn of(
        json: &Value,
        bin: &[u8],
        m: usize,
        worlds: &[Affine],
        d: &[f64],
    ) -> Result<Option<Self>, String> {
        let mut primitives = Vec::new();
        let mut held = 0usize;
        for p in json["meshes"][m]["primitives"]
            .as_array()
            .into_iter()
            .flatten()
        {
            let mut deltas = Vec::new();
            let mut n = 0;
            for target in p["targets"].as_array().into_iter().flatten() {
                let Some(acc) = target["POSITION"].as_u64() else {
                    return Ok(None);
                };
                let a = &json["accessors"][acc as usize];
                n = u(&a["count"]);
                held += 3 * n;
                if held > DRIVEN_LIMIT {
                    return Ok(None);
                }
                let normalized = a["normalized"].as_bool().unwrap_or(false);
                deltas.extend(values(
                    &dense_bytes(json, bin, a)?,
                    a_component(a),
                    normalized,
                ));
            }
            let mut g = vec![0.0f64; n];
            for (t, col) in deltas.chunks_exact((3 * n).max(1)).enumerate() {
                let dt = d.get(t).copied().unwrap_or(0.0);
                if dt > 0.0 {
                    for (gv, q) in g.iter_mut().zip(col.chunks_exact(3)) {
                        let r = scene_norm(worlds, [q[0], q[1], q[2]]) / dt;
                        *gv += r * r;
                    }
                }
            }
            for gv in &mut g {
                *gv = gv.sqrt();
            }
            primitives.push(DrivenPrimitive { deltas, n, g });
        }
        Ok(Some(Driven {
            primitives,
            worlds: worlds.to_vec(),
            d: d.to_vec(),
        }))
    }

    /// The most weight errors `errors` (keys of `k`) move any vertex at any key, metres
    /// of scene, if that is within `tolerance` (else None, found as soon as one vertex
    /// exceeds it): exact where the Cauchy–Schwarz bound exceeds `tolerance`, that bound
    /// elsewhere. Between two keys the error is their linear blend, so this holds at every
    /// time. Sums run in target order without fused products (the same bits on every
    /// CPU); the maxima do not depend on the order they are taken in.
    fn motion_within(&self, errors: &[f64], k: usize, tolerance: f64) -> Option<f64> {
        let scaled = errors
            .chunks(k)
            .map(|e| {
                let s: f64 = e
                    .iter()
                    .enumerate()
                    .map(|(t, x)| (x * self.d.get(t).copied().unwrap_or(0.0)).powi(2))
                    .sum();
                s.sqrt()
            })
            .fold(0.0, f64::max);
        let mut worst = 0.0f64;
        for p in &self.primitives {
            let n3 = 3 * p.n;
            let (risky, safe): (Vec<usize>, Vec<usize>) =
                (0..p.n).partition(|&v| scaled * p.g[v] > tolerance);
            let bounded = safe.iter().map(|&v| scaled * p.g[v]).fold(0.0, f64::max);
            let exact = risky
                .par_iter()
                .map(|&v| {
                    // This vertex's delta of every target, gathered once.
                    let own: Vec<[f64; 3]> = p
                        .deltas
                        .chunks_exact(n3.max(1))
                        .map(|col| [col[3 * v], col[3 * v + 1], col[3 * v + 2]])
                        .collect();
                    let mut most = 0.0f64;
                    for e in errors.chunks(k) {
                        let mut q = [0.0f64; 3];
                        for (&x, dv) in e.iter().zip(&own) {
                            for c in 0..3 {
                                q[c] += x * dv[c];
                            }
                        }
                        most = most.max(scene_norm(&self.worlds, q));
                        if most > tolerance {
                            return Err(());
                        }
                    }
                    Ok(most)
                })
                .try_reduce(|| 0.0, |a, b| Ok(a.max(b)))
                .ok()?;
            worst = worst.max(bounded).max(exact);
        }
        Some(worst)
    }
}

/// [`exp_weights`] with the motion measured ([`Driven::motion_within`]) where `measure` is
/// given: the steps of the sum bound (Σ_t error_t × d_t ≤ `tolerance`) hold, but the
/// errors of many targets rarely add up at one vertex, so the sum's budget is doubled
/// while the measured motion stays within `tolerance`. The bytes, each target's worst
/// error, and the motion (measured, or the sum bound).
fn measured_weights(
    v: &[f64],
    k: usize,
    d_at: &dyn Fn(usize) -> f64,
    tolerance: f64,
    shared: bool,
    measure: Option<&Driven>,
) -> (Vec<u8>, Vec<f64>, f64) {
    let (bytes, worst) = exp_weights(v, k, d_at, tolerance, shared);
    let sum: f64 = worst.iter().enumerate().map(|(t, e)| e * d_at(t)).sum();
    let Some(d) = measure else {
        return (bytes, worst, sum);
    };
    let mut best = (bytes, worst, sum);
    for widen in 1..=20 {
        let (b, w) = exp_weights(v, k, d_at, tolerance * 2f64.powi(widen), shared);
        let Some(m) = d.motion_within(&exp_errors(&b, v), k, tolerance) else {
            break;
        };
        best = (b, w, m);
    }
    best
}

/// What the EXPONENTIAL filter decodes `bytes` to (`m · 2^e`, exact in f32), minus the
/// weights `v`.
fn exp_errors(bytes: &[u8], v: &[f64]) -> Vec<f64> {
    bytes
        .chunks_exact(4)
        .zip(v)
        .map(|(b, &x)| {
            let code = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            let e = (code >> 24) as u8 as i8 as i32;
            let m = ((code << 8) as i32) >> 8;
            m as f64 * 2f64.powi(e) - x
        })
        .collect()
}

/// `v` (keys of `k` weights) as the EXPONENTIAL filter's values: weight t of every key
/// is `m · 2^e_t`, the steps `2^e_t` as coarse as the bound allows: Σ_t (worst error of
/// target t) × (its largest delta) ≤ `tolerance`. Each target starts from an equal share
/// of the bound, then steps are doubled while it still holds. With `shared`, one exponent
/// serves every target. The encoded bytes and each target's worst error.
fn exp_weights(
    v: &[f64],
    k: usize,
    d_at: &dyn Fn(usize) -> f64,
    tolerance: f64,
    shared: bool,
) -> (Vec<u8>, Vec<f64>) {
    let k = k.max(1);
    let column = |t: usize| v.iter().skip(t).step_by(k).copied();
    let range: Vec<f64> = (0..k)
        .map(|t| column(t).fold(0.0f64, |a, x| a.max(x.abs())))
        .collect();
    let moving = (0..k)
        .filter(|&t| range[t] > 0.0 && d_at(t) > 0.0)
        .count()
        .max(1);
    // Exponents an f32 decode holds exactly: |m| < 2^23 and 2^e a normal float.
    let lowest = |t: usize| (range[t].max(f64::MIN_POSITIVE).log2().ceil() as i32 - 23).max(-126);
    let worst_at = |t: usize, e: i32| -> f64 {
        let step = 2f64.powi(e);
        column(t)
            .map(|x| ((x / step).round() * step - x).abs())
            .fold(0.0, f64::max)
    };
    let total = |w: &[f64]| -> f64 { w.iter().enumerate().map(|(t, e)| e * d_at(t)).sum() };
    // 2^e > 2·range: every code of that target is 0 already.
    let saturated = |t: usize, e: i32| e >= 127 || 2f64.powi(e) > 2.0 * range[t];
    let share = |t: usize| {
        let s = tolerance / moving as f64 / d_at(t).max(f64::MIN_POSITIVE);
        ((2.0 * s).log2().floor() as i32).clamp(lowest(t), 127)
    };
    let exps: Vec<i32> = if shared {
        let floor = (0..k).map(lowest).max().unwrap_or(-126);
        let mut e = (0..k).map(share).min().unwrap_or(0).max(floor);
        let worst_all = |e: i32| (0..k).map(|t| worst_at(t, e)).collect::<Vec<_>>();
        while e > floor && total(&worst_all(e)) > tolerance {
            e -= 1;
        }
        while !(0..k).all(|t| saturated(t, e)) && total(&worst_all(e + 1)) <= tolerance {
            e += 1;
        }
        vec![e; k]
    } else {
        let mut exps: Vec<i32> = (0..k).map(share).collect();
        let mut worst: Vec<f64> = (0..k).map(|t| worst_at(t, exps[t])).collect();
        // Equal shares hold the bound unless an exponent was clamped up.
        while total(&worst) > tolerance {
            let Some(t) = (0..k)
                .filter(|&t| exps[t] > lowest(t))
                .max_by(|&a, &b| (worst[a] * d_at(a)).total_cmp(&(worst[b] * d_at(b))))
            else {
                break;
            };
            exps[t] -= 1;
            worst[t] = worst_at(t, exps[t]);
        }
        let mut changed = true;
        while changed {
            changed = false;
            for t in 0..k {
                if saturated(t, exps[t]) {
                    continue;
                }
                let old = std::mem::replace(&mut worst[t], worst_at(t, exps[t] + 1));
                if total(&worst) <= tolerance {
                    exps[t] += 1;
                    changed = true;
                } else {
                    worst[t] = old;
                }
            }
        }
        exps
    };
    let worst: Vec<f64> = (0..k).map(|t| worst_at(t, exps[t])).collect();
    let mut bytes = Vec::with_capacity(v.len() * 4);
    for (j, &x) in v.iter().enumerate() {
        let e = exps[j % k];
        let m = (x / 2f64.powi(e)).round() as i32;
        debug_assert!(m.unsigned_abs() < 1 << 23);
        let code = ((e as u32) << 24) | (m as u32 & 0x00ff_ffff);
        bytes.extend_from_slice(&code.to_le_bytes());
    }
    (bytes, worst)
}

/// Per mesh, per target: the largest delta of any vertex of any instance, metres of scene.
fn target_maxima(
    json: &Value,
    bin: &[u8],
    mesh_worlds: &[Vec<Affine>],
) -> Result<Vec<Vec<f64>>, String> {
    let mut out = Vec::with_capacity(mesh_worlds.len());
    for (m, worlds) in mesh_worlds.iter().enumerate() {
        let mut maxima: Vec<f64> = Vec::new();
        for p in json["meshes"][m]["primitives"]
            .as_array()
            .into_iter()
            .flatten()
        {
            for (t, target) in p["targets"].as_array().into_iter().flatten().enumerate() {
                let Some(acc) = target["POSITION"].as_u64() else {
                    continue;
                };
                let a = &json["accessors"][acc as usize];
                let c = a_component(a);
                let v = values(
                    &dense_bytes(json, bin, a)?,
                    c,
                    a["normalized"].as_bool().unwrap_or(false),
                );
                let worst = v
                    .chunks_exact(3)
                    .map(|q| scene_norm(worlds, [q[0], q[1], q[2]]))
                    .fold(0.0, f64::max);
                if maxima.len() <= t {
                    maxima.resize(t + 1, 0.0);
                }
                maxima[t] = maxima[t].max(worst);
            }
        }
        out.push(maxima);
    }
    Ok(out)
}

/// The mesh whose weights a sampler output drives (through its first channel's node).
fn weights_mesh(json: &Value, out: usize) -> Option<usize> {
    for a in json["animations"].as_array().into_iter().flatten() {
        let samplers = a["samplers"].as_array()?;
        for ch in a["channels"].as_array().into_iter().flatten() {
            if ch["target"]["path"] == "weights"
                && samplers
                    .get(u(&ch["sampler"]))
                    .is_some_and(|s| u(&s["output"]) == out)
            {
                return json["nodes"][u(&ch["target"]["node"])]["mesh"]
                    .as_u64()
                    .map(|m| m as usize);
            }
        }
    }
    None
}

/// Per-component min and max of an integer or float accessor as stored.
fn min_max_of(s: &Stored, width: usize) -> (Vec<f64>, Vec<f64>) {
    let elem = component_size(s.component) * width;
    let mut lo = vec![f64::INFINITY; width];
    let mut hi = vec![f64::NEG_INFINITY; width];
    for e in s.bytes.chunks_exact(s.stride).take(s.count) {
        let v = values(&e[..elem], s.component, s.normalized);
        for c in 0..width {
            lo[c] = lo[c].min(v[c]);
            hi[c] = hi[c].max(v[c]);
        }
    }
    if s.count == 0 {
        return (vec![0.0; width], vec![0.0; width]);
    }
    // f32 as JSON numbers: the validator compares them as f32.
    let f = |v: Vec<f64>| v.into_iter().map(|x| x as f32 as f64).collect();
    (f(lo), f(hi))
}

fn encode(s: &Stored) -> Result<Vec<u8>, String> {
    let err = |e: meshopt::Error| e.to_string();
    match s.mode {
        "TRIANGLES" | "INDICES" => {
            let idx = index_values(s);
            let vertices = idx.iter().copied().max().map_or(0, |m| m as usize + 1);
            if s.mode == "TRIANGLES" {
                meshopt::encode_index_buffer(&idx, vertices).map_err(err)
            } else {
                meshopt::encode_index_sequence(&idx, vertices).map_err(err)
            }
        }
        _ => {
            // The codec takes elements of `stride` bytes; version 0 is the extension's
            // (the crate's safe wrapper encodes the library's default, version 1).
            let n = s.bytes.len() / s.stride;
            // SAFETY: a pure function of two sizes.
            let mut out =
                vec![0u8; unsafe { meshopt::ffi::meshopt_encodeVertexBufferBound(n, s.stride) }];
            // SAFETY: `out` has the bound's size, `s.bytes` holds `n` elements of `stride`.
            let size = unsafe {
                meshopt::ffi::meshopt_encodeVertexBufferLevel(
                    out.as_mut_ptr(),
                    out.len(),
                    s.bytes.as_ptr().cast(),
                    n,
                    s.stride,
                    2,
                    0,
                )
            };
            if size == 0 && n > 0 {
                return Err("meshopt could not encode a vertex stream".into());
            }
            out.truncate(size);
            Ok(out)
        }
    }
}

/// Whether decoded bytes are what was encoded: equal, except that the TRIANGLES codec may
/// rotate a triangle's corners (its winding kept).
fn same_data(s: &Stored, back: &[u8]) -> bool {
    if s.mode != "TRIANGLES" {
        return back == s.bytes;
    }
    let want = index_values(s);
    let got: Vec<u32> = values(back, s.component, false)
        .into_iter()
        .map(|x| x as u32)
        .collect();
    want.len() == got.len()
        && want
            .chunks_exact(3)
            .zip(got.chunks_exact(3))
            .all(|(w, g)| (0..3).any(|r| (0..3).all(|k| w[k] == g[(k + r) % 3])))
}

fn index_values(s: &Stored) -> Vec<u32> {
    values(&s.bytes, s.component, false)
        .into_iter()
        .map(|x| x as u32)
        .collect()
}

/// The bytes a decoder gets back from `e` (before any filter).
fn decode(s: &Stored, e: &[u8]) -> Result<Vec<u8>, String> {
    let n = s.bytes.len() / s.stride;
    match s.mode {
        "TRIANGLES" | "INDICES" => {
            let to_bytes = |v: Vec<u32>| -> Vec<u8> {
                v.into_iter()
                    .flat_map(|x| {
                        if s.stride == 2 {
                            (x as u16).to_le_bytes().to_vec()
                        } else {
                            x.to_le_bytes().to_vec()
                        }
                    })
                    .collect()
            };
            let v: Vec<u32> = if s.mode == "TRIANGLES" {
                meshopt::decode_index_buffer::<u32>(e, n).map_err(|e| e.to_string())?
            } else {
                meshopt::decode_index_sequence::<u32>(e, n).map_err(|e| e.to_string())?
            };
            Ok(to_bytes(v))
        }
        _ => {
            let mut out = vec![0u8; s.bytes.len()];
            // SAFETY: `out` holds `n` elements of `stride`; the decoder checks `e`'s length.
            let rc = unsafe {
                meshopt::ffi::meshopt_decodeVertexBuffer(
                    out.as_mut_ptr().cast(),
                    n,
                    s.stride,
                    e.as_ptr(),
                    e.len(),
                )
            };
            if rc != 0 {
                return Err(format!("meshopt could not decode a vertex stream ({rc})"));
            }
            Ok(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_coded_in_whole_keys() {
        // 10 keys of 7 shorts: 14 bytes a key, two keys to a 28-byte element.
        let s = weights_stored(vec![1; 140], SHORT as u64, 2, 70, 10, None);
        assert_eq!(s.stride, 28);
        assert_eq!(s.bytes.len(), 140);
        let back = decode(&s, &encode(&s).unwrap()).unwrap();
        assert!(same_data(&s, &back));
        // 6 shorts: one key, 12 bytes; 9 keys of 7 shorts: padded to whole elements.
        assert_eq!(
            weights_stored(vec![0; 120], SHORT as u64, 2, 60, 10, None).stride,
            12
        );
        let odd = weights_stored(vec![0; 126], SHORT as u64, 2, 63, 9, None);
        assert_eq!((odd.stride, odd.bytes.len()), (28, 140));
        // 200 shorts a key (400 bytes) is past the codec's 256: per 4 bytes.
        assert_eq!(
            weights_stored(vec![0; 800], SHORT as u64, 2, 400, 2, None).stride,
            4
        );
    }

    /// One primitive of `n` vertices and `k` targets with scattered deltas (mm-sized, in
    /// metres), under the identity.
    fn driven(n: usize, k: usize) -> Driven {
        let deltas: Vec<f64> = (0..k * 3 * n)
            .map(|j| ((j as f64 * 0.37).sin() * 0.004) * if (j / 3) % 7 == 0 { 2.0 } else { 0.3 })
            .collect();
        let worlds = vec![Affine::IDENTITY];
        let d: Vec<f64> = deltas
            .chunks_exact(3 * n)
            .map(|c| {
                c.chunks_exact(3)
                    .map(|q| geom::norm([q[0], q[1], q[2]]))
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut g = vec![0.0; n];
        for (t, col) in deltas.chunks_exact(3 * n).enumerate() {
            for (gv, q) in g.iter_mut().zip(col.chunks_exact(3)) {
                *gv += (geom::norm([q[0], q[1], q[2]]) / d[t]).powi(2);
            }
        }
        let g = g.into_iter().map(f64::sqrt).collect();
        Driven {
            primitives: vec![DrivenPrimitive { deltas, n, g }],
            worlds,
            d,
        }
    }

    /// The most `errors` move a vertex of `dr`, every vertex summed.
    fn brute_motion(dr: &Driven, errors: &[f64], k: usize) -> f64 {
        let p = &dr.primitives[0];
        let mut most = 0.0f64;
        for e in errors.chunks(k) {
            for v in 0..p.n {
                let mut q = [0.0; 3];
                for (t, x) in e.iter().enumerate() {
                    for c in 0..3 {
                        q[c] += x * p.deltas[t * 3 * p.n + 3 * v + c];
                    }
                }
                most = most.max(geom::norm(q));
            }
        }
        most
    }

    #[test]
    fn the_weights_motion_is_measured_exactly_where_the_bound_does_not_settle_it() {
        let (n, k) = (200, 12);
        let dr = driven(n, k);
        let errors: Vec<f64> = (0..40 * k)
            .map(|j| ((j as f64 * 1.7).cos()) * 1e-3)
            .collect();
        let exact = brute_motion(&dr, &errors, k);
        // Within a tolerance above the exact motion: at least it, at most the sum bound.
        let sum: f64 = (0..k)
            .map(|t| {
                errors
                    .iter()
                    .skip(t)
                    .step_by(k)
                    .fold(0.0f64, |a, x| a.max(x.abs()))
                    * dr.d[t]
            })
            .sum();
        let got = dr.motion_within(&errors, k, 2.0 * exact).unwrap();
        assert!(got >= exact - 1e-18 && got <= 2.0 * exact, "{got} {exact}");
        assert!(got < sum, "{got} {sum}");
        // A tolerance below the exact motion is refused.
        assert_eq!(dr.motion_within(&errors, k, 0.99 * exact), None);
        // The same answer for any thread count.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let again = one.install(|| dr.motion_within(&errors, k, 2.0 * exact));
        assert_eq!(again.map(f64::to_bits), Some(got.to_bits()));
    }

    #[test]
    fn measured_weights_take_coarser_steps_and_keep_the_motion_within_the_tolerance() {
        let (n, k) = (150, 20);
        let dr = driven(n, k);
        let v: Vec<f64> = (0..60 * k)
            .map(|j| ((j / k) as f64 * 0.11 + (j % k) as f64).sin() * 0.5 + 0.5)
            .collect();
        let d_at = |t: usize| dr.d[t];
        let tol = 3e-5;
        let (plain, plain_worst) = exp_weights(&v, k, &d_at, tol, false);
        let (bytes, worst, motion) = measured_weights(&v, k, &d_at, tol, false, Some(&dr));
        assert_ne!(bytes, plain, "coarser steps");
        assert!(worst.iter().zip(&plain_worst).all(|(a, b)| a >= b));
        assert!(worst.iter().zip(&plain_worst).any(|(a, b)| a > b));
        let exact = brute_motion(&dr, &exp_errors(&bytes, &v), k);
        assert!(exact <= motion + 1e-18 && motion <= tol, "{exact} {motion}");
        // Without deltas to measure on, the sum bound's steps.
        let (b0, _, m0) = measured_weights(&v, k, &d_at, tol, false, None);
        assert_eq!(b0, plain);
        assert!(m0 <= tol);
    }

    #[test]
    fn weights_get_the_coarsest_steps_within_the_bound() {
        // 3 targets over 50 keys: two that move a vertex by 10 mm, one by 0.05 mm.
        let k = 3;
        let v: Vec<f64> = (0..50 * k)
            .map(|j| ((j / k) as f64 * 0.13 + (j % k) as f64).sin() * 0.9)
            .collect();
        let d = [0.010, 0.010, 0.000_05];
        let d_at = |t: usize| d[t];
        let (bytes, worst) = exp_weights(&v, k, &d_at, 3e-5, false);
        let bound: f64 = worst.iter().zip(&d).map(|(e, d)| e * d).sum();
        assert!(bound <= 3e-5, "{bound}");
        // The small target's step is coarser by far.
        assert!(worst[2] > 20.0 * worst[0].max(worst[1]), "{worst:?}");
        // meshoptimizer's decoder gives back m·2^e within each target's worst error.
        let mut back: Vec<u32> = bytes
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        // SAFETY: `back` holds 50 elements of 3 four-byte components.
        unsafe { meshopt::ffi::meshopt_decodeFilterExp(back.as_mut_ptr().cast(), 50, 12) };
        for (j, (x, b)) in v.iter().zip(&back).enumerate() {
            let got = f32::from_bits(*b) as f64;
            assert!((got - x).abs() <= worst[j % k] + 1e-12, "{j}: {got} {x}");
        }
        // Shared: one exponent byte for every value, still within the bound.
        let (b1, w1) = exp_weights(&v, k, &d_at, 3e-5, true);
        assert!(b1.chunks_exact(4).all(|c| c[3] == b1[3]));
        assert!(w1.iter().zip(&d).map(|(e, d)| e * d).sum::<f64>() <= 3e-5);
        assert!(b1 != bytes);
        // All-zero and beyond-±1 targets are coded too.
        let (b2, w2) = exp_weights(&[0.0, 3.5, 0.0, -2.25], 2, &|_| 0.01, 3e-5, false);
        assert_eq!(b2.len(), 16);
        assert_eq!(w2[0], 0.0);
        assert!(w2[1] * 0.01 <= 3e-5);
    }

    #[test]
    fn a_stream_decodes_to_what_was_encoded_and_triangles_keep_their_winding() {
        let attr = Stored {
            component: SHORT as u64,
            normalized: false,
            stride: 8,
            count: 100,
            bytes: (0..800).map(|i| (i * 7 % 251) as u8).collect(),
            mode: "ATTRIBUTES",
            filter: None,
            target: None,
            min_max: None,
        };
        let e = encode(&attr).unwrap();
        assert!(same_data(&attr, &decode(&attr, &e).unwrap()));
        let idx: Vec<u8> = [0u16, 1, 2, 2, 1, 3, 3, 1, 4]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let tri = Stored {
            component: UNSIGNED_SHORT as u64,
            stride: 2,
            count: 9,
            bytes: idx,
            mode: "TRIANGLES",
            ..attr
        };
        let e = encode(&tri).unwrap();
        let back = decode(&tri, &e).unwrap();
        assert!(same_data(&tri, &back));
        // A flipped triangle is not the same data.
        let mut flipped = back.clone();
        flipped.swap(0, 2);
        flipped.swap(1, 3);
        assert!(!same_data(&tri, &flipped));
    }
}

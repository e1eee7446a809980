//! KHR_mesh_quantization for morph-target deltas (`output.quantize: true`).
//!
//! The extension lets morph-target POSITION deltas be BYTE or SHORT (normalized or not)
//! and NORMAL/TANGENT deltas normalized BYTE or SHORT. A target has no transform of its
//! own: "deltas are quantized using the same transform as the base positions", i.e. the
//! dequantization scale is the transform of the node that instances the mesh. So, as
//! gltfpack does for its morph targets:
//! - POSITION deltas are integer SHORT (BYTE where a target's codes all fit in ±127) on
//!   a grid of `step` mesh units per code, not normalized (the spec's implementation
//!   note: signed normalized positions decode differently on some platforms);
//! - the mesh moves to a new leaf node under each node that instanced it, whose uniform
//!   `scale` is `step` (the spec: "this can require adding an extra leaf node so that
//!   animations that affect the mesh transformation are not disturbed": the original
//!   node keeps its transform, children, name and head-motion channels);
//! - the base POSITION (and any float target deltas already on the mesh) are divided by
//!   `step`. `step` is a power of two, so that division is exact in f32: the rest shape
//!   is unchanged to the bit, only the deltas carry a quantization error;
//! - NORMAL deltas are normalized SHORT (`c / 32767`), FLOAT where a component
//!   exceeds ±1 (the spec asks for FLOAT then).
//!
//! The error of a position delta is at most `step / 2` per component; the bound and the
//! measured maximum are reported in mm of scene space.

use serde_json::{Value, json};

use crate::core::geom::{self, V3};
use crate::io::mesh::buffer::{BufferWriter, array_mut};
use crate::io::mesh::gltf_load::{QUANTIZATION_EXTENSION, TargetAsset};
use crate::io::mesh::transform::Affine;

/// Largest code of a SHORT delta.
const SHORT_MAX: f64 = 32767.0;

/// What quantization did to one document (the worst over its meshes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Largest grid step of any mesh, metres of scene space (along the worst axis).
    pub step_m: f64,
    /// Guaranteed bound on a position delta's error at weight 1, metres of scene space.
    pub bound_m: f64,
    /// Largest measured error of any written position delta, metres of scene space.
    pub max_error_m: f64,
    /// Largest measured error of any written NORMAL delta component (unitless).
    pub max_normal_error: f64,
    /// POSITION/NORMAL delta accessors written as integers, and those left FLOAT
    /// (all-zero targets, NORMAL deltas beyond ±1).
    pub quantized_accessors: usize,
    pub float_accessors: usize,
}

/// The smallest power-of-two step whose SHORT codes reach `max_abs` (mesh units).
pub fn grid_step(max_abs: f64) -> f64 {
    if max_abs <= 0.0 || !max_abs.is_finite() {
        return 1.0;
    }
    let mut step = 2f64.powi((max_abs / SHORT_MAX).log2().ceil() as i32);
    // log2 rounding: make sure the largest delta fits (and not one step coarser than needed).
    while max_abs / step > SHORT_MAX {
        step *= 2.0;
    }
    while step > f64::MIN_POSITIVE && max_abs / (step / 2.0) <= SHORT_MAX {
        step /= 2.0;
    }
    step
}

/// The coarsest power-of-two step (mesh units) whose error bound (half a step per
/// component, through `to_scene`) is within `tol` metres of scene space.
pub fn tolerance_step(tol: f64, to_scene: &Affine) -> f64 {
    let per_unit = corner_bound(1.0, to_scene);
    if !(tol > 0.0) || !(per_unit > 0.0) || !per_unit.is_finite() {
        return f64::INFINITY;
    }
    let mut step = 2f64.powi((2.0 * tol / per_unit).log2().floor() as i32);
    while corner_bound(step / 2.0, to_scene) > tol {
        step /= 2.0;
    }
    while corner_bound(step, to_scene) <= tol {
        step *= 2.0;
    }
    step
}

/// Grid codes of position deltas and the largest error in scene metres (through the
/// part's `to_scene`).
pub fn grid_codes(data: &[[f32; 3]], step: f64, to_scene: &Affine) -> (Vec<[i16; 3]>, f64) {
    let mut worst: f64 = 0.0;
    let codes = data
        .iter()
        .map(|d| {
            let c = d.map(|x| (x as f64 / step).round().clamp(-SHORT_MAX, SHORT_MAX) as i16);
            let e: V3 = [0, 1, 2].map(|i| c[i] as f64 * step - d[i] as f64);
            worst = worst.max(geom::norm(to_scene.apply_vector(e)));
            c
        })
        .collect();
    (codes, worst)
}

/// Normalized SHORT codes of unit-range deltas (NORMAL, TANGENT) and the largest error
/// of a component, or `None` when a component is beyond ±1 (then FLOAT is required).
pub fn unit_codes(data: &[[f32; 3]]) -> Option<(Vec<[i16; 3]>, f64)> {
    if data.iter().flatten().any(|x| x.abs() > 1.0) {
        return None;
    }
    let mut worst: f64 = 0.0;
    let codes = data
        .iter()
        .map(|d| {
            d.map(|x| {
                let c = (x as f64 * SHORT_MAX).round() as i16;
                worst = worst.max((c as f64 / SHORT_MAX - x as f64).abs());
                c
            })
        })
        .collect();
    Some((codes, worst))
}

/// The largest `|to_scene (e)|` over errors `e` of at most `half` per component: the
/// largest over the cube's corners (a convex function peaks at a vertex).
pub fn corner_bound(half: f64, to_scene: &Affine) -> f64 {
    let mut worst: f64 = 0.0;
    for s in 0..8 {
        let e = [0, 1, 2].map(|i| if s >> i & 1 == 1 { half } else { -half });
        worst = worst.max(geom::norm(to_scene.apply_vector(e)));
    }
    worst
}

/// Makes `step` the dequantization scale of mesh `mesh`: every POSITION of its
/// primitives and every FLOAT target POSITION already on them is divided by `step`
/// (exact: a power of two), and each node in `nodes` hands the mesh to a new leaf child
/// scaled by `step`. Returns the leaf of each node (same order). Fails for skinned
/// instances (the node transform does not apply to them).
pub fn move_to_leaf_nodes(
    w: &mut BufferWriter,
    asset: &TargetAsset,
    mesh: usize,
    nodes: &[usize],
    step: f64,
) -> Result<Vec<usize>, String> {
    let root: gltf::json::Root =
        serde_json::from_value(asset.json.clone()).map_err(|e| e.to_string())?;
    let doc = gltf::Document::from_json(root).map_err(|e| format!("{e:?}"))?;
    let gm = doc
        .meshes()
        .nth(mesh)
        .ok_or_else(|| format!("mesh {mesh} is missing"))?;
    let inv = (1.0 / step) as f32;
    let scaled = |v: [f32; 3]| v.map(|x| x * inv);
    let mut done: Vec<(usize, usize)> = Vec::new();
    for prim in gm.primitives() {
        let p = prim.index();
        let reader = prim.reader(|b| asset.buffers.get(b.index()).map(|v| v.as_slice()));
        let mut rescale = |w: &mut BufferWriter, old: usize, data: Vec<[f32; 3]>, is_base| {
            if let Some(&(_, new)) = done.iter().find(|(o, _)| *o == old) {
                return new;
            }
            let data: Vec<[f32; 3]> = data.into_iter().map(scaled).collect();
            let new = if rewrite_in_place(w, old, &data) {
                old
            } else if is_base {
                w.push_vec3(&data, Some(crate::io::mesh::buffer::ARRAY_BUFFER))
            } else {
                w.push_delta_vec3(&data)
            };
            done.push((old, new));
            new
        };
        if let (Some(acc), Some(pos)) = (
            prim.get(&gltf::Semantic::Positions),
            reader.read_positions(),
        ) {
            let new = rescale(w, acc.index(), pos.collect(), true);
            w.json["meshes"][mesh]["primitives"][p]["attributes"]["POSITION"] = json!(new);
        }
        for (t, (target, data)) in prim
            .morph_targets()
            .zip(reader.read_morph_targets())
            .enumerate()
        {
            if let (Some(acc), Some(pos)) = (target.positions(), data.0) {
                let new = rescale(w, acc.index(), pos.collect(), false);
                w.json["meshes"][mesh]["primitives"][p]["targets"][t]["POSITION"] = json!(new);
            }
        }
    }
    let mut leaves = Vec::with_capacity(nodes.len());
    for &n in nodes {
        let node = &mut w.json["nodes"][n];
        if node.get("skin").is_some() {
            return Err(format!(
                "output.quantize (or output.compress): node {n} is skinned (a skin ignores the node transform that carries the dequantization scale); quantize and compress are not supported for skinned meshes"
            ));
        }
        let obj = node.as_object_mut().ok_or("node is not an object")?;
        let mesh_ref = obj.remove("mesh");
        let weights = obj.remove("weights");
        let name = obj.get("name").and_then(Value::as_str).map_or_else(
            || format!("node_{n}_quantized"),
            |s| format!("{s}_quantized"),
        );
        let mut leaf = json!({ "name": name, "mesh": mesh_ref, "scale": [step, step, step] });
        if let Some(wts) = weights {
            leaf["weights"] = wts;
        }
        let nodes_arr = array_mut(w.json, "nodes");
        nodes_arr.push(leaf);
        let li = nodes_arr.len() - 1;
        let children = w.json["nodes"][n]
            .as_object_mut()
            .expect("checked above")
            .entry("children")
            .or_insert_with(|| json!([]));
        children
            .as_array_mut()
            .ok_or("node children is not an array")?
            .push(json!(li));
        leaves.push(li);
    }
    Ok(leaves)
}

/// Overwrites accessor `acc` with `data` where it lies, when nothing else can see the
/// change: a dense FLOAT VEC3 accessor referenced once in the document (by the one
/// attribute being rescaled) whose buffer view holds nothing else. Otherwise a new
/// accessor is written and the old one is left unused (the validator's `UNUSED_OBJECT`
/// info) rather than risk changing what another mesh shows.
fn rewrite_in_place(w: &mut BufferWriter, acc: usize, data: &[[f32; 3]]) -> bool {
    let json = &*w.json;
    let a = &json["accessors"][acc];
    let Some(view) = a["bufferView"].as_u64().map(|v| v as usize) else {
        return false;
    };
    if a["componentType"] != crate::io::mesh::buffer::FLOAT
        || a["type"] != "VEC3"
        || a.get("sparse").is_some()
        || a["count"].as_u64() != Some(data.len() as u64)
        || accessor_references(json, acc) != 1
        || view_references(json, view) != 1
    {
        return false;
    }
    let v = &json["bufferViews"][view];
    let start = v["byteOffset"].as_u64().unwrap_or(0) as usize
        + a["byteOffset"].as_u64().unwrap_or(0) as usize;
    let stride = v["byteStride"].as_u64().unwrap_or(12) as usize;
    let end = v["byteOffset"].as_u64().unwrap_or(0) as usize
        + v["byteLength"].as_u64().unwrap_or(0) as usize;
    if stride < 12
        || data.is_empty()
        || start + stride * (data.len() - 1) + 12 > end.min(w.bin.len())
    {
        return false;
    }
    let Some(bytes) = w.bin.get_mut(start..start + stride * (data.len() - 1) + 12) else {
        return false;
    };
    for (i, d) in data.iter().enumerate() {
        let at = i * stride;
        for (c, x) in d.iter().enumerate() {
            bytes[at + 4 * c..at + 4 * c + 4].copy_from_slice(&x.to_le_bytes());
        }
    }
    let (min, max) = crate::io::mesh::buffer::min_max(data.iter().map(|v| &v[..]), 3);
    w.json["accessors"][acc]["min"] = json!(min);
    w.json["accessors"][acc]["max"] = json!(max);
    true
}

/// How many times the document names accessor `acc` (mesh attributes, indices and
/// targets, skins, animation samplers, instancing attributes).
fn accessor_references(json: &Value, acc: usize) -> usize {
    let is = |v: &Value| v.as_u64() == Some(acc as u64);
    let in_map = |m: &Value| {
        m.as_object()
            .map_or(0, |o| o.values().filter(|v| is(v)).count())
    };
    let mut n = 0;
    for mesh in json["meshes"].as_array().into_iter().flatten() {
        for p in mesh["primitives"].as_array().into_iter().flatten() {
            n += in_map(&p["attributes"]) + usize::from(is(&p["indices"]));
            n += p["targets"]
                .as_array()
                .into_iter()
                .flatten()
                .map(in_map)
                .sum::<usize>();
        }
    }
    for skin in json["skins"].as_array().into_iter().flatten() {
        n += usize::from(is(&skin["inverseBindMatrices"]));
    }
    for a in json["animations"].as_array().into_iter().flatten() {
        for s in a["samplers"].as_array().into_iter().flatten() {
            n += usize::from(is(&s["input"])) + usize::from(is(&s["output"]));
        }
    }
    for node in json["nodes"].as_array().into_iter().flatten() {
        n += in_map(&node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]);
    }
    n
}

/// How many accessors (dense data, sparse indices or values) and images use `view`.
fn view_references(json: &Value, view: usize) -> usize {
    let is = |v: &Value| v.as_u64() == Some(view as u64);
    let mut n = 0;
    for a in json["accessors"].as_array().into_iter().flatten() {
        n += usize::from(is(&a["bufferView"]))
            + usize::from(is(&a["sparse"]["indices"]["bufferView"]))
            + usize::from(is(&a["sparse"]["values"]["bufferView"]));
    }
    for img in json["images"].as_array().into_iter().flatten() {
        n += usize::from(is(&img["bufferView"]));
    }
    n
}

/// Lists the extension in extensionsUsed and extensionsRequired (once).
pub fn declare(json: &mut Value) {
    for key in ["extensionsUsed", "extensionsRequired"] {
        let list = array_mut(json, key);
        if !list.iter().any(|e| e == QUANTIZATION_EXTENSION) {
            list.push(json!(QUANTIZATION_EXTENSION));
        }
    }
}

/// Points every `weights` channel of an existing animation that targets `from` at `to`.
pub fn retarget_weights_channels(json: &mut Value, from: usize, to: usize) {
    let Some(anims) = json["animations"].as_array_mut() else {
        return;
    };
    for a in anims {
        let Some(chs) = a["channels"].as_array_mut() else {
            continue;
        };
        for ch in chs {
            if ch["target"]["path"] == "weights" && ch["target"]["node"] == json!(from) {
                ch["target"]["node"] = json!(to);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_is_the_finest_power_of_two_that_holds_the_largest_delta() {
        let s = grid_step(0.02);
        assert_eq!(s, 2f64.powi(-20));
        assert!(0.02 / s <= SHORT_MAX && 0.02 / (s / 2.0) > SHORT_MAX);
        assert_eq!(grid_step(0.0), 1.0);
        let (codes, err) = grid_codes(&[[0.02, -0.01, 0.0]], s, &Affine::IDENTITY);
        assert!(codes[0][0] > 20000 && codes[0][1] < -10000 && codes[0][2] == 0);
        assert!(err <= corner_bound(s / 2.0, &Affine::IDENTITY) + 1e-12);
        assert!((corner_bound(0.5, &Affine::IDENTITY) - 3f64.sqrt() / 2.0).abs() < 1e-12);
        assert!(unit_codes(&[[1.5, 0.0, 0.0]]).is_none());
        let (c, e) = unit_codes(&[[1.0, -0.5, 0.0]]).unwrap();
        assert_eq!(c[0], [32767, -16384, 0]);
        assert!(e <= 0.5 / SHORT_MAX);
    }
}

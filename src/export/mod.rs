//! Writing the baked asset: the input document passes through, every deformed or rigid
//! primitive gains morph targets (the other primitives of its mesh all-zero ones), each
//! such mesh gains `weights` and `extras.targetNames`, and each clip becomes an animation
//! with a `weights` channel on every node that instances one of those meshes.
//!
//! All buffers of the input are merged into one (buffer 0) and external or data-URI
//! images are embedded, so the output is self-contained wherever it is written.

pub mod combine;
pub mod meshopt;
pub mod quantize;
pub mod reorder;
pub mod texcoords;
pub mod viewer;
pub mod write;

use rayon::prelude::*;
use serde_json::{Value, json};

use crate::io::mesh::buffer::{self, ARRAY_BUFFER, Bin, BufferWriter, FLOAT, array_mut};
use crate::io::mesh::gltf_load::{MeshTargets, TargetAsset};
use crate::io::mesh::transform::Affine;
use crate::morph::WeightTrack;
use crate::morph::scatter::PrimitiveTarget;

// The output file: binary `.glb`, or `.gltf` JSON with a `.bin` beside it (no doc comment:
// it would become the schema's description).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Glb,
    Gltf,
}

// How the output's buffers are stored: `none`, or `meshopt` (EXT_meshopt_compression with
// KHR_mesh_quantization, see [`meshopt`]). No doc comment: it would become the schema's
// description.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    serde::Deserialize,
    serde::Serialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Compress {
    #[default]
    None,
    Meshopt,
}

/// `output.texcoords`: every texture coordinate set the mesh file has, or only those a
/// material samples ([`texcoords`]).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Deserialize,
    serde::Serialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Texcoords {
    #[default]
    All,
    Used,
}

/// `output.vertex_order`: the input mesh's vertex and triangle order, or meshoptimizer's
/// ([`reorder`], with `compress: meshopt` only).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Deserialize,
    serde::Serialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum VertexOrder {
    #[default]
    Input,
    Optimized,
}

/// Targets whose deltas are formed in parallel at a time (a few MB each at 200k vertices).
const DELTA_BATCH: usize = 16;

/// One target's deltas for a primitive, formed in parallel: encoded float accessors in
/// attribute order, or the raw deltas for the quantizer.
enum Prepared {
    Float(Vec<(&'static str, buffer::EncodedDelta)>),
    Raw(PrimitiveTarget),
}

/// What to add to the asset.
pub struct Bake<'a> {
    /// Names of the new targets, in order.
    pub names: &'a [String],
    /// The deltas of part `p` (index in `TargetAsset::parts`) for target `t`.
    pub deltas: &'a (dyn Fn(usize, usize) -> PrimitiveTarget + Sync),
    /// Target `t` of part `p` already encoded as a file stores it (float deltas), when the
    /// bake holds it so: written as it is, its bytes shared with the file's buffer.
    pub encoded:
        &'a (dyn Fn(usize, usize) -> Option<Vec<(&'static str, buffer::EncodedDelta)>> + Sync),
    /// `deltas(p, t).positions` alone, without forming the NORMAL and TANGENT deltas (the
    /// quantization grid's pass reads only positions).
    pub positions: &'a (dyn Fn(usize, usize) -> Vec<[f32; 3]> + Sync),
    pub animations: &'a [WeightTrack],
    /// Head motion per animation (same order), written as rotation/translation channels
    /// of every node that instances the mesh; empty for none (a track without keys: none
    /// for that animation).
    pub head_motion: &'a [crate::retarget::head::HeadTrack],
    /// More node motion per animation (same order; shorter: none for the rest): `(node,
    /// poses in the node's mesh space)`, written as its rotation/translation channels
    /// composed with its own transform (a take's eye angles).
    pub node_motion: &'a [Vec<(usize, crate::retarget::head::HeadTrack)>],
    /// Per animation (same order; shorter: none for the rest): `(node, targets)` whose
    /// weights that animation holds at 0 on that node (an eye its `node_motion` turns,
    /// in the look targets that would turn it again).
    pub node_held: &'a [Vec<(usize, Vec<usize>)>],
    /// Store our POSITION/NORMAL deltas with KHR_mesh_quantization (see [`quantize`]).
    pub quantize: bool,
    /// Which texture coordinate sets of the mesh file to keep ([`texcoords`]).
    pub texcoords: Texcoords,
    /// With `quantize`: the grid of the position deltas may be as coarse as this bound on
    /// a delta's error (metres of scene space; a power-of-two step whose half-step corner
    /// error is within it). `None`: the finest grid that holds the largest delta.
    pub grid_tolerance: Option<f64>,
}

/// A finished document: JSON plus the single binary buffer.
pub struct Document {
    pub json: Value,
    pub bin: Bin,
    /// What KHR_mesh_quantization did (`Bake::quantize`), else `None`.
    pub quantization: Option<quantize::Stats>,
}

/// Builds the output document.
pub fn build(asset: &TargetAsset, bake: &Bake) -> Result<Document, String> {
    let mut json = asset.json.clone();
    let mut bin = Bin::new();
    merge_buffers(&mut json, &asset.buffers, &mut bin);
    embed_images(&mut json, &asset.base_dir, &mut bin)?;
    if bake.texcoords != Texcoords::All {
        let mut flat = bin.to_vec();
        texcoords::drop_unused(&mut json, &mut flat, bake.texcoords)
            .map_err(|e| format!("output.texcoords: {e}"))?;
        bin = Bin::from(flat);
    }
    let new_k = bake.names.len();
    let input_accessors = json["accessors"].as_array().map_or(0, Vec::len);

    // Existing weights animations of these meshes' nodes get zero weights for our targets.
    pad_existing_weight_animations(&mut json, asset, &mut bin, new_k)?;

    let mut stats = bake.quantize.then(quantize::Stats::default);
    // Quantized meshes move to leaf nodes: (node, the node now holding its mesh).
    let mut holder: Vec<(usize, usize)> = Vec::new();
    for mt in &asset.meshes {
        if let Some(step) = add_mesh_targets(&mut json, &mut bin, asset, mt, bake, stats.as_mut())?
        {
            let mut w = BufferWriter {
                json: &mut json,
                bin: &mut bin,
            };
            let leaves = quantize::move_to_leaf_nodes(&mut w, asset, mt.mesh, &mt.nodes, step)?;
            for (&n, &leaf) in mt.nodes.iter().zip(&leaves) {
                quantize::retarget_weights_channels(&mut json, n, leaf);
                holder.push((n, leaf));
            }
        }
    }
    if stats.as_ref().is_some_and(|s| s.quantized_accessors > 0) {
        quantize::declare(&mut json);
    }
    let holding = |n: usize| holder.iter().find(|h| h.0 == n).map_or(n, |h| h.1);

    // Animations: one sampler per distinct count of existing targets (usually one).
    // (node holding the mesh, its existing targets, the node as in the input).
    let nodes: Vec<(usize, usize, usize)> = asset
        .meshes
        .iter()
        .flat_map(|m| {
            m.nodes
                .iter()
                .map(move |&n| (holding(n), m.existing_targets, n))
        })
        .collect();
    if !bake.animations.is_empty() && nodes.is_empty() {
        return Err("no node instances the mesh, so its weights cannot be animated".into());
    }
    let mut old_ks: Vec<usize> = nodes.iter().map(|n| n.1).collect();
    old_ks.sort_unstable();
    old_ks.dedup();
    let mut w = BufferWriter {
        json: &mut json,
        bin: &mut bin,
    };
    let mut anims = Vec::new();
    for track in bake.animations {
        let keys = track.times.len();
        assert_eq!(
            track.weights.len(),
            keys * new_k,
            "weights are keys × targets"
        );
        let input = w.push_scalars(&track.times);
        let mut samplers = Vec::new();
        for &old_k in &old_ks {
            let mut out = Vec::with_capacity(keys * (old_k + new_k));
            for t in 0..keys {
                out.extend(std::iter::repeat_n(0.0f32, old_k));
                out.extend_from_slice(&track.weights[t * new_k..(t + 1) * new_k]);
            }
            let output = w.push_scalars(&out);
            samplers.push(json!({ "input": input, "output": output, "interpolation": "LINEAR" }));
        }
        let held = bake
            .node_held
            .get(anims.len())
            .map_or(&[][..], Vec::as_slice);
        let mut channels = Vec::new();
        for &(node, old_k, input_node) in &nodes {
            let s = match held.iter().find(|h| h.0 == input_node) {
                Some((_, zero)) => {
                    let mut out = Vec::with_capacity(keys * (old_k + new_k));
                    for t in 0..keys {
                        let row = &track.weights[t * new_k..(t + 1) * new_k];
                        out.extend(std::iter::repeat_n(0.0f32, old_k));
                        out.extend(
                            (0..new_k).map(|k| if zero.contains(&k) { 0.0 } else { row[k] }),
                        );
                    }
                    let output = w.push_scalars(&out);
                    samplers.push(
                        json!({ "input": input, "output": output, "interpolation": "LINEAR" }),
                    );
                    samplers.len() - 1
                }
                None => old_ks.iter().position(|&k| k == old_k).expect("listed"),
            };
            channels.push(json!({ "sampler": s, "target": { "node": node, "path": "weights" } }));
        }
        // Head motion: on the nodes of the deformed (solve-space) mesh; the poses are in its
        // mesh space. Other meshes follow it when their nodes are its descendants.
        if let Some(head) = bake
            .head_motion
            .get(anims.len())
            .filter(|h| !h.times.is_empty())
        {
            let input = w.push_scalars(&head.times);
            for &node in &asset.meshes[asset.solve_mesh()].nodes {
                let own = crate::retarget::head::node_transform(&w.json["nodes"][node])
                    .map_err(|e| format!("node {node}: head motion: {e}"))?;
                let (t, r) = crate::retarget::head::node_keys(&own, &head.poses);
                for (path, output) in [
                    ("translation", w.push_output(&t)),
                    ("rotation", w.push_output(&r)),
                ] {
                    channels.push(json!({ "sampler": samplers.len(), "target": { "node": node, "path": path } }));
                    samplers.push(
                        json!({ "input": input, "output": output, "interpolation": "LINEAR" }),
                    );
                }
            }
        }
        for (node, track) in bake.node_motion.get(anims.len()).into_iter().flatten() {
            let own = crate::retarget::head::node_transform(&w.json["nodes"][*node])
                .map_err(|e| format!("node {node}: eye motion: {e}"))?;
            let input = w.push_scalars(&track.times);
            let (t, r) = crate::retarget::head::node_keys(&own, &track.poses);
            for (path, output) in [
                ("translation", w.push_output(&t)),
                ("rotation", w.push_output(&r)),
            ] {
                channels.push(
                    json!({ "sampler": samplers.len(), "target": { "node": node, "path": path } }),
                );
                samplers
                    .push(json!({ "input": input, "output": output, "interpolation": "LINEAR" }));
            }
        }
        anims.push(json!({
            "name": track.name,
            "samplers": samplers,
            "channels": channels,
        }));
    }
    if !anims.is_empty() {
        array_mut(&mut json, "animations").extend(anims);
    }

    back_zero_accessors(&mut json, &mut bin, input_accessors);
    json["buffers"] = json!([{ "byteLength": bin.len() }]);
    let generator = "facebake ".to_string() + env!("CARGO_PKG_VERSION");
    json["asset"]["generator"] = json!(generator);
    Ok(Document {
        json,
        bin,
        quantization: stats,
    })
}

/// Appends our targets to every primitive of one mesh (its parts' deltas, zeros for the
/// others: glTF wants the same number of targets on every primitive of a mesh), and
/// extends its `weights` and `extras.targetNames`. With `stats` (quantization), the
/// deltas are written as integers and the grid step (mesh units) is returned.
fn add_mesh_targets(
    json: &mut Value,
    bin: &mut Bin,
    asset: &TargetAsset,
    mt: &MeshTargets,
    bake: &Bake,
    mut stats: Option<&mut quantize::Stats>,
) -> Result<Option<f64>, String> {
    let mesh_i = mt.mesh;
    let new_k = bake.names.len();
    let prim_count = json["meshes"][mesh_i]["primitives"]
        .as_array()
        .map_or(0, Vec::len);
    let part_of = |p: usize| {
        asset
            .parts
            .iter()
            .position(|q| q.mesh == mesh_i && q.primitive == p)
    };
    let step = stats.is_some().then(|| {
        let parts: Vec<usize> = (0..prim_count).filter_map(part_of).collect();
        mesh_grid_step(&parts, bake, asset)
    });
    let mut w = BufferWriter { json, bin };
    let mut per_prim: Vec<Vec<Value>> = vec![Vec::new(); prim_count];
    for (p, slot) in per_prim.iter_mut().enumerate() {
        if let Some(pi) = part_of(p) {
            let to_scene = &asset.parts[pi].to_scene;
            *slot = part_targets(&mut w, bake, pi, to_scene, step, stats.as_deref_mut());
        } else if new_k > 0 {
            *slot = zero_targets(&mut w, mesh_i, p, new_k);
        }
    }
    attach_targets(json, mesh_i, mt.existing_targets, bake.names, per_prim)?;
    Ok(step)
}

/// The quantization grid of a mesh whose parts are `parts`: one for the whole mesh (its
/// primitives share the node), the finest that holds its largest delta.
fn mesh_grid_step(parts: &[usize], bake: &Bake, asset: &TargetAsset) -> f64 {
    let new_k = bake.names.len();
    let pairs: Vec<(usize, usize)> = parts
        .iter()
        .flat_map(|&pi| (0..new_k).map(move |t| (pi, t)))
        .collect();
    let max_abs = pairs
        .par_iter()
        .map(|&(pi, t)| {
            (bake.positions)(pi, t)
                .iter()
                .flatten()
                .fold(0.0f64, |m, &x| m.max(x.abs() as f64))
        })
        .reduce(|| 0.0, f64::max);
    let finest = quantize::grid_step(max_abs);
    let Some(tol) = bake.grid_tolerance else {
        return finest;
    };
    let coarse = parts
        .iter()
        .map(|&pi| quantize::tolerance_step(tol, &asset.parts[pi].to_scene))
        .fold(f64::INFINITY, f64::min);
    if coarse.is_finite() {
        coarse.max(finest)
    } else {
        finest
    }
}

/// Writes the targets of part `pi` (one `targets` entry per new target): float deltas,
/// or with `step` and `stats` quantized on that grid.
fn part_targets(
    w: &mut BufferWriter,
    bake: &Bake,
    pi: usize,
    to_scene: &Affine,
    step: Option<f64>,
    mut stats: Option<&mut quantize::Stats>,
) -> Vec<Value> {
    let new_k = bake.names.len();
    let mut slot = Vec::with_capacity(new_k);
    // The deltas of a batch of targets in parallel (bounded memory), written in
    // target order.
    // Float deltas are encoded there too; the quantized ones here (their grid
    // and statistics are the mesh's).
    let float = step.is_none() || stats.is_none();
    let prepared = (0..new_k).step_by(DELTA_BATCH).flat_map(|t0| {
        (t0..new_k.min(t0 + DELTA_BATCH))
            .into_par_iter()
            .map(|t| {
                if float && let Some(enc) = (bake.encoded)(pi, t) {
                    return Prepared::Float(enc);
                }
                let d = (bake.deltas)(pi, t);
                if !float {
                    return Prepared::Raw(d);
                }
                let mut enc = vec![("POSITION", buffer::encode_delta_vec3(&d.positions))];
                for (key, unit) in [("NORMAL", &d.normals), ("TANGENT", &d.tangents)] {
                    if let Some(n) = unit {
                        enc.push((key, buffer::encode_delta_vec3(n)));
                    }
                }
                Prepared::Float(enc)
            })
            .collect::<Vec<_>>()
    });
    for prepared in prepared {
        let entry = match (prepared, step, stats.as_deref_mut()) {
            (Prepared::Raw(d), Some(step), Some(st)) => quantized_target(w, &d, step, to_scene, st),
            (Prepared::Float(enc), _, _) => {
                let mut entry = json!({});
                for (key, e) in enc {
                    entry[key] = json!(w.push_encoded_delta(&e));
                }
                entry
            }
            (Prepared::Raw(_), _, _) => unreachable!("raw deltas only when quantizing"),
        };
        slot.push(entry);
    }
    slot
}

/// Writes one target's deltas as integers on the grid `step` (normals and tangents on
/// their own grid where it is fine enough), updating `st`; returns the `targets` entry.
fn quantized_target(
    w: &mut BufferWriter,
    d: &PrimitiveTarget,
    step: f64,
    to_scene: &Affine,
    st: &mut quantize::Stats,
) -> Value {
    let (codes, err) = quantize::grid_codes(&d.positions, step, to_scene);
    st.max_error_m = st.max_error_m.max(err);
    st.bound_m = st.bound_m.max(quantize::corner_bound(step / 2.0, to_scene));
    st.step_m = st
        .step_m
        .max(quantize::corner_bound(step, to_scene) / 3f64.sqrt());
    let acc = w.push_delta_codes(&codes, false);
    count_accessor(w.json, acc, st);
    let mut entry = json!({ "POSITION": acc });
    for (key, unit) in [("NORMAL", &d.normals), ("TANGENT", &d.tangents)] {
        if let Some(n) = unit {
            let acc = match quantize::unit_codes(n) {
                Some((codes, err)) => {
                    st.max_normal_error = st.max_normal_error.max(err);
                    w.push_delta_codes(&codes, true)
                }
                None => w.push_delta_vec3(n),
            };
            count_accessor(w.json, acc, st);
            entry[key] = json!(acc);
        }
    }
    entry
}

/// The targets of primitive `p` that holds no part: `new_k` times one all-zero accessor
/// (backed by the shared zeros, see `back_zero_accessors`).
fn zero_targets(w: &mut BufferWriter, mesh_i: usize, p: usize, new_k: usize) -> Vec<Value> {
    let pos_acc = w.json["meshes"][mesh_i]["primitives"][p]["attributes"]["POSITION"].as_u64();
    let count = pos_acc
        .and_then(|a| w.json["accessors"][a as usize]["count"].as_u64())
        .unwrap_or(0);
    let accessors = array_mut(w.json, "accessors");
    accessors.push(json!({ "componentType": FLOAT, "count": count, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0] }));
    let acc = accessors.len() - 1;
    (0..new_k).map(|_| json!({ "POSITION": acc })).collect()
}

/// Appends `per_prim` to the primitives' `targets` of mesh `mesh_i`, which had `old_k`
/// targets, and extends its default weights (ours at 0) and `extras.targetNames`
/// (`names` appended to theirs).
fn attach_targets(
    json: &mut Value,
    mesh_i: usize,
    old_k: usize,
    new_names: &[String],
    per_prim: Vec<Vec<Value>>,
) -> Result<(), String> {
    let new_k = new_names.len();
    let accessor_names: Vec<Option<String>> = json["accessors"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|x| x["name"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let mesh = &mut json["meshes"][mesh_i];
    for (prim, ours) in mesh["primitives"]
        .as_array_mut()
        .ok_or("mesh has no primitives array")?
        .iter_mut()
        .zip(per_prim)
    {
        let targets = prim
            .as_object_mut()
            .ok_or("primitive is not an object")?
            .entry("targets")
            .or_insert_with(|| json!([]));
        targets
            .as_array_mut()
            .ok_or("primitive targets is not an array")?
            .extend(ours);
    }
    // Default weights: keep theirs, ours start at 0.
    let mut weights: Vec<Value> = mesh["weights"]
        .as_array()
        .cloned()
        .unwrap_or_else(|| vec![json!(0.0); old_k]);
    weights.resize(old_k, json!(0.0));
    weights.extend(std::iter::repeat_n(json!(0.0), new_k));
    mesh["weights"] = Value::Array(weights);
    // Names: keep theirs; without targetNames, use what Blender shows (the name of the
    // target's POSITION accessor) or `target_i`. Ours are appended.
    let mut names: Vec<Value> = mesh["extras"]["targetNames"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    names.truncate(old_k);
    while names.len() < old_k {
        let i = names.len();
        let acc = mesh["primitives"][0]["targets"][i]["POSITION"].as_u64();
        let fallback = acc
            .and_then(|a| accessor_names.get(a as usize).cloned().flatten())
            .unwrap_or_else(|| format!("target_{i}"));
        names.push(json!(fallback));
    }
    names.extend(new_names.iter().map(|t| json!(t)));
    match mesh.get_mut("extras") {
        Some(Value::Object(extras)) => {
            extras.insert("targetNames".into(), Value::Array(names));
        }
        Some(_) => {
            return Err("the mesh's `extras` is not an object; cannot add targetNames".into());
        }
        None => mesh["extras"] = json!({ "targetNames": names }),
    }
    Ok(())
}

/// Counts accessor `acc` as quantized (integer) or FLOAT in `st`.
fn count_accessor(json: &Value, acc: usize, st: &mut quantize::Stats) {
    if json["accessors"][acc]["componentType"] == FLOAT {
        st.float_accessors += 1;
    } else {
        st.quantized_accessors += 1;
    }
}

/// Points every accessor we added without data (all-zero targets) at one shared block of
/// zeros. glTF allows such accessors without a bufferView, but common loaders (the Rust
/// `gltf` crate, and engines built on it) reject them; the block costs 12 bytes per
/// vertex of the largest such accessor, once per file.
fn back_zero_accessors(json: &mut Value, bin: &mut Bin, first: usize) {
    let Some(accessors) = json["accessors"].as_array() else {
        return;
    };
    let bare: Vec<usize> = (first..accessors.len())
        .filter(|&i| {
            accessors[i].get("bufferView").is_none() && accessors[i].get("sparse").is_none()
        })
        .collect();
    let Some(count) = bare
        .iter()
        .filter_map(|&i| accessors[i]["count"].as_u64())
        .max()
    else {
        return;
    };
    let mut w = BufferWriter { json, bin };
    let view = w.push_view(&vec![0u8; count as usize * 12], Some(ARRAY_BUFFER));
    // Several vertex accessors share it: the validator wants the stride stated.
    json["bufferViews"][view]["byteStride"] = json!(12);
    for i in bare {
        json["accessors"][i]["bufferView"] = json!(view);
    }
}

/// Concatenates every buffer into `bin` and points every buffer view at buffer 0.
fn merge_buffers(json: &mut Value, buffers: &[Vec<u8>], bin: &mut Bin) {
    let mut offsets = Vec::with_capacity(buffers.len());
    for b in buffers {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        offsets.push(bin.len());
        bin.extend_from_slice(b);
    }
    if let Some(views) = json["bufferViews"].as_array_mut() {
        for v in views {
            let b = v["buffer"].as_u64().unwrap_or(0) as usize;
            let off = v["byteOffset"].as_u64().unwrap_or(0) as usize
                + offsets.get(b).copied().unwrap_or(0);
            v["buffer"] = json!(0);
            v["byteOffset"] = json!(off);
        }
    }
}

/// Images stored as files or data URIs become buffer views of buffer 0.
fn embed_images(json: &mut Value, base_dir: &std::path::Path, bin: &mut Bin) -> Result<(), String> {
    let Some(images) = json["images"].as_array().cloned() else {
        return Ok(());
    };
    for (i, img) in images.iter().enumerate() {
        let Some(uri) = img["uri"].as_str() else {
            continue;
        };
        let (bytes, mime) = if let Some(rest) = uri.strip_prefix("data:") {
            let (meta, data) = rest
                .split_once(',')
                .ok_or_else(|| format!("image {i}: malformed data URI"))?;
            let mime = meta.split(';').next().unwrap_or("").to_string();
            if !meta.ends_with(";base64") {
                return Err(format!("image {i}: only base64 data URIs are supported"));
            }
            (
                write::base64_decode(data)
                    .ok_or_else(|| format!("image {i}: bad base64 in data URI"))?,
                mime,
            )
        } else {
            // Resolved and read as the mesh's buffers are: a FIFO or a device named by an
            // image must be refused, not read until memory runs out.
            let path = crate::io::mesh::gltf_buffers::file_of(uri, Some(base_dir))
                .map_err(|e| format!("image {i}: {e}"))?;
            let bytes = crate::core::read::read(&path, crate::core::read::IMAGE)
                .map_err(|e| format!("image {i}: cannot read {}: {e}", path.display()))?;
            let mime = image_mime_of(uri)
                .ok_or_else(|| format!("image {i}: cannot tell the MIME type of `{uri}`"))?;
            (bytes, mime.to_string())
        };
        let mut w = BufferWriter { json, bin };
        let view = w.push_view(&bytes, None);
        let obj = json["images"][i]
            .as_object_mut()
            .expect("image is an object");
        obj.remove("uri");
        obj.insert("bufferView".into(), json!(view));
        obj.insert("mimeType".into(), json!(mime));
    }
    Ok(())
}

/// The MIME type of an image file, from its name's extension (png, jpeg, webp, ktx2).
pub fn image_mime_of(uri: &str) -> Option<&'static str> {
    let lower = uri.to_ascii_lowercase();
    [
        (".png", "image/png"),
        (".jpg", "image/jpeg"),
        (".jpeg", "image/jpeg"),
        (".webp", "image/webp"),
        (".ktx2", "image/ktx2"),
    ]
    .iter()
    .find(|(ext, _)| lower.ends_with(ext))
    .map(|&(_, mime)| mime)
}

/// Rewrites the outputs of existing `weights` samplers on the mesh's nodes so that they
/// carry `old_k + new_k` weights per key (ours zero).
fn pad_existing_weight_animations(
    json: &mut Value,
    asset: &TargetAsset,
    bin: &mut Bin,
    new_k: usize,
) -> Result<(), String> {
    if new_k == 0 || json["animations"].as_array().is_none_or(Vec::is_empty) {
        return Ok(());
    }
    let root: gltf::json::Root =
        serde_json::from_value(asset.json.clone()).map_err(|e| e.to_string())?;
    // Checked before the crate reads it: an unknown channel path would panic in
    // `property()` (the loader has rejected it already; this is the writer's own guard).
    let doc = crate::io::mesh::gltf_guard::document(root)?;
    let mut done: Vec<(usize, usize)> = Vec::new();
    for anim in doc.animations() {
        for ch in anim.channels() {
            if ch.target().property() != gltf::animation::Property::MorphTargetWeights {
                continue;
            }
            let node = ch.target().node().index();
            let Some(mt) = asset.meshes.iter().find(|m| m.nodes.contains(&node)) else {
                continue;
            };
            let old_k = mt.existing_targets;
            let s = ch.sampler().index();
            if done.contains(&(anim.index(), s)) {
                continue;
            }
            done.push((anim.index(), s));
            let reader = ch.reader(|b| asset.buffers.get(b.index()).map(|v| v.as_slice()));
            let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(wts)) =
                reader.read_outputs()
            else {
                return Err(format!(
                    "animation {}: cannot read its weights output",
                    anim.index()
                ));
            };
            let vals: Vec<f32> = wts.into_f32().collect();
            if old_k == 0 || !vals.len().is_multiple_of(old_k) {
                return Err(format!(
                    "animation {}: {} weights do not divide into {old_k} targets",
                    anim.index(),
                    vals.len()
                ));
            }
            let mut padded = Vec::with_capacity(vals.len() / old_k * (old_k + new_k));
            for chunk in vals.chunks(old_k) {
                padded.extend_from_slice(chunk);
                padded.extend(std::iter::repeat_n(0.0f32, new_k));
            }
            let mut w = BufferWriter { json, bin };
            let acc = w.push_scalars(&padded);
            json["animations"][anim.index()]["samplers"][s]["output"] = json!(acc);
        }
    }
    Ok(())
}

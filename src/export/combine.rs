//! `output.combined`: the baked documents of several characters as one document.
//!
//! Each character's document is built exactly as for its own file, then appended: its
//! buffer after the others' (4-byte aligned), every index it holds (accessors, buffer
//! views, meshes, nodes, materials, textures, images, samplers, skins, cameras, lights)
//! moved by what came before it. The one scene has one root node per character, named
//! after it, whose children are the roots of the character's scene; the character's node
//! and mesh names are prefixed `<character>_`, so two characters made from one asset do
//! not share names (three.js binds animation tracks by node name). Animations with the
//! same name are one animation: a clip baked onto several characters plays on all of
//! them at once, as engines that play one animation at a time need.

use serde_json::{Map, Value, json};

use super::{Document, quantize};
use crate::io::mesh::buffer::Bin;

/// Extensions whose indices [`combine`] moves, or that hold none. A document using any
/// other is refused (its indices could not be trusted after the move).
pub(crate) const KNOWN_EXTENSIONS: &[&str] = &[
    crate::io::mesh::gltf_load::QUANTIZATION_EXTENSION,
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "KHR_materials_anisotropy",
    "KHR_materials_clearcoat",
    "KHR_materials_dispersion",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_volume",
];

/// Top-level arrays that are concatenated, each moving the indices that point into it.
const ARRAYS: &[&str] = &[
    "accessors",
    "bufferViews",
    "meshes",
    "nodes",
    "materials",
    "textures",
    "images",
    "samplers",
    "skins",
    "cameras",
];

/// How far each kind of index of one document moves.
#[derive(Default, Clone, Copy)]
struct Offsets {
    accessors: usize,
    views: usize,
    meshes: usize,
    nodes: usize,
    materials: usize,
    textures: usize,
    images: usize,
    samplers: usize,
    skins: usize,
    cameras: usize,
    lights: usize,
    /// Byte offset of the document's buffer in the combined one.
    bin: usize,
}

/// Adds `by` to the index at `v[key]`, if there is one.
fn shift(v: &mut Value, key: &str, by: usize) {
    if let Some(x) = v.get_mut(key) {
        shift_value(x, by);
    }
}

fn shift_value(x: &mut Value, by: usize) {
    if let Some(i) = x.as_u64() {
        *x = json!(i as usize + by);
    }
}

/// Every element of the array at `v[key]`, mutably (none when absent).
pub(super) fn items<'a>(v: &'a mut Value, key: &str) -> impl Iterator<Item = &'a mut Value> {
    v.get_mut(key)
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
}

/// Moves the texture indices of a material: every `*Texture` object (glTF's textureInfo,
/// and the KHR_materials_* extensions' ones) under it, `extras` left alone.
fn shift_texture_infos(v: &mut Value, by: usize) {
    let Some(obj) = v.as_object_mut() else {
        return;
    };
    for (key, child) in obj.iter_mut() {
        if key == "extras" {
            continue;
        }
        if key.ends_with("Texture") && child.get("index").is_some() {
            shift(child, "index", by);
        }
        shift_texture_infos(child, by);
    }
}

/// Moves every index of `json` (one character's document) by `off`, in place.
fn shift_document(json: &mut Value, off: &Offsets) {
    for v in items(json, "bufferViews") {
        v["buffer"] = json!(0);
        let at = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        v["byteOffset"] = json!(at + off.bin);
    }
    for a in items(json, "accessors") {
        shift(a, "bufferView", off.views);
        if let Some(sparse) = a.get_mut("sparse") {
            for part in ["indices", "values"] {
                if let Some(p) = sparse.get_mut(part) {
                    shift(p, "bufferView", off.views);
                }
            }
        }
    }
    for img in items(json, "images") {
        shift(img, "bufferView", off.views);
    }
    for t in items(json, "textures") {
        shift(t, "source", off.images);
        shift(t, "sampler", off.samplers);
        if let Some(ext) = t.get_mut("extensions").and_then(Value::as_object_mut) {
            for e in ext.values_mut() {
                shift(e, "source", off.images);
            }
        }
    }
    for m in items(json, "materials") {
        shift_texture_infos(m, off.textures);
    }
    for mesh in items(json, "meshes") {
        for p in items(mesh, "primitives") {
            if let Some(attrs) = p.get_mut("attributes").and_then(Value::as_object_mut) {
                attrs
                    .values_mut()
                    .for_each(|a| shift_value(a, off.accessors));
            }
            shift(p, "indices", off.accessors);
            shift(p, "material", off.materials);
            for t in items(p, "targets") {
                if let Some(t) = t.as_object_mut() {
                    t.values_mut().for_each(|a| shift_value(a, off.accessors));
                }
            }
        }
    }
    for n in items(json, "nodes") {
        for c in items(n, "children") {
            shift_value(c, off.nodes);
        }
        shift(n, "mesh", off.meshes);
        shift(n, "skin", off.skins);
        shift(n, "camera", off.cameras);
        if let Some(l) = n.pointer_mut("/extensions/KHR_lights_punctual") {
            shift(l, "light", off.lights);
        }
    }
    for s in items(json, "skins") {
        shift(s, "inverseBindMatrices", off.accessors);
        shift(s, "skeleton", off.nodes);
        for j in items(s, "joints") {
            shift_value(j, off.nodes);
        }
    }
    for a in items(json, "animations") {
        for s in items(a, "samplers") {
            shift(s, "input", off.accessors);
            shift(s, "output", off.accessors);
        }
        for c in items(a, "channels") {
            if let Some(t) = c.get_mut("target") {
                shift(t, "node", off.nodes);
            }
        }
    }
}

/// The roots of a document's scene (`scene`, else the first), or its parentless nodes
/// when it has no scene.
fn scene_roots(json: &Value) -> Vec<usize> {
    let scene = json["scene"].as_u64().unwrap_or(0) as usize;
    if let Some(nodes) = json["scenes"][scene]["nodes"].as_array() {
        return nodes
            .iter()
            .filter_map(Value::as_u64)
            .map(|n| n as usize)
            .collect();
    }
    let count = json["nodes"].as_array().map_or(0, Vec::len);
    let mut child = vec![false; count];
    for n in json["nodes"].as_array().into_iter().flatten() {
        for c in n["children"].as_array().into_iter().flatten() {
            if let Some(c) = c.as_u64().filter(|&c| (c as usize) < count) {
                child[c as usize] = true;
            }
        }
    }
    (0..count).filter(|&n| !child[n]).collect()
}

/// `name` made unique among `seen` (`name`, else `name_2`, `name_3`, ...), and recorded.
fn unique(name: &str, seen: &mut std::collections::BTreeSet<String>) -> String {
    let mut candidate = name.to_string();
    let mut k = 2;
    while seen.contains(&candidate) {
        candidate = format!("{name}_{k}");
        k += 1;
    }
    seen.insert(candidate.clone());
    candidate
}

/// Every document of `parts` (character name, its document, in recipe order) in one;
/// `name` names the scene.
pub fn combine(name: &str, parts: &[(&str, &Document)]) -> Result<Document, String> {
    let mut c = Combined {
        asset: None,
        bin: Bin::new(),
        arrays: vec![Vec::new(); ARRAYS.len()],
        lights: Vec::new(),
        animations: Vec::new(),
        used: Vec::new(),
        required: Vec::new(),
        characters: Vec::new(),
        stats: None,
    };
    for &(character, doc) in parts {
        let json = doc.json.clone();
        check_movable(character, &json)?;
        c.append(character, json, doc);
    }
    let scene_nodes = c.character_roots();
    Ok(c.finish(name, scene_nodes))
}

/// Fails when a character's document cannot be moved into a shared file: an extension
/// whose indices are unknown, or an image that still refers to a file.
fn check_movable(character: &str, json: &Value) -> Result<(), String> {
    for ext in json["extensionsUsed"].as_array().into_iter().flatten() {
        let e = ext.as_str().unwrap_or("");
        if !KNOWN_EXTENSIONS.contains(&e) {
            return Err(format!(
                "character `{character}` uses the extension {e}, which output.combined cannot move into a shared file; bake one file per character"
            ));
        }
    }
    for img in json["images"].as_array().into_iter().flatten() {
        if img.get("uri").is_some() {
            return Err(format!(
                "character `{character}`: an image still refers to a file (internal error: images are embedded)"
            ));
        }
    }
    Ok(())
}

/// The combined document as it is built, one character after another.
struct Combined<'a> {
    /// The first character's `asset`.
    asset: Option<Value>,
    bin: Bin,
    /// The concatenated [`ARRAYS`], in that order.
    arrays: Vec<Vec<Value>>,
    lights: Vec<Value>,
    animations: Vec<Value>,
    used: Vec<Value>,
    required: Vec<Value>,
    /// (character, its extras, its roots in the combined node list)
    characters: Vec<(&'a str, Option<Value>, Vec<usize>)>,
    stats: Option<quantize::Stats>,
}

impl<'a> Combined<'a> {
    /// Appends one character's document (`json`, a copy of `doc`'s): its buffer, its
    /// arrays with their indices moved and its names prefixed, its extensions, animations
    /// and quantization statistics.
    fn append(&mut self, character: &'a str, mut json: Value, doc: &Document) {
        let bin = &mut self.bin;
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let arrays = &self.arrays;
        let len = |k: &str| arrays[ARRAYS.iter().position(|a| *a == k).expect("listed")].len();
        let off = Offsets {
            accessors: len("accessors"),
            views: len("bufferViews"),
            meshes: len("meshes"),
            nodes: len("nodes"),
            materials: len("materials"),
            textures: len("textures"),
            images: len("images"),
            samplers: len("samplers"),
            skins: len("skins"),
            cameras: len("cameras"),
            lights: self.lights.len(),
            bin: bin.len(),
        };
        bin.append(&doc.bin);
        let roots: Vec<usize> = scene_roots(&json)
            .into_iter()
            .map(|n| n + off.nodes)
            .collect();
        shift_document(&mut json, &off);
        let prefix = |v: &mut Value| {
            if let Some(n) = v["name"].as_str() {
                v["name"] = json!(format!("{character}_{n}"));
            }
        };
        items(&mut json, "nodes").for_each(prefix);
        items(&mut json, "meshes").for_each(prefix);
        for (slot, key) in self.arrays.iter_mut().zip(ARRAYS) {
            if let Some(Value::Array(a)) = json.get_mut(*key).map(Value::take) {
                slot.extend(a);
            }
        }
        if let Some(Value::Array(l)) = json
            .pointer_mut("/extensions/KHR_lights_punctual/lights")
            .map(Value::take)
        {
            self.lights.extend(l);
        }
        for (list, key) in [
            (&mut self.used, "extensionsUsed"),
            (&mut self.required, "extensionsRequired"),
        ] {
            for e in json[key].as_array().into_iter().flatten() {
                if !list.contains(e) {
                    list.push(e.clone());
                }
            }
        }
        self.join_animations(&mut json);
        if let Some(q) = &doc.quantization {
            let s = self.stats.get_or_insert_with(quantize::Stats::default);
            s.step_m = s.step_m.max(q.step_m);
            s.bound_m = s.bound_m.max(q.bound_m);
            s.max_error_m = s.max_error_m.max(q.max_error_m);
            s.max_normal_error = s.max_normal_error.max(q.max_normal_error);
            s.quantized_accessors += q.quantized_accessors;
            s.float_accessors += q.float_accessors;
        }
        if self.asset.is_none() {
            self.asset = Some(json["asset"].clone());
        }
        self.characters
            .push((character, json.get("extras").cloned(), roots));
    }

    /// Takes one character's animations (indices already moved): each is joined by name
    /// with the first one of that name this character has not joined yet (so a
    /// character's own two animations of one name stay two), else appended.
    fn join_animations(&mut self, json: &mut Value) {
        let animations = &mut self.animations;
        let first_new = animations.len();
        let mut joined: Vec<usize> = Vec::new();
        for mut a in items(json, "animations").map(Value::take) {
            let target = a["name"].as_str().and_then(|n| {
                (0..first_new).find(|&i| animations[i]["name"] == n && !joined.contains(&i))
            });
            let Some(i) = target else {
                animations.push(a);
                continue;
            };
            joined.push(i);
            let base = animations[i]["samplers"].as_array().map_or(0, Vec::len);
            for c in items(&mut a, "channels") {
                shift(c, "sampler", base);
            }
            for key in ["samplers", "channels"] {
                if let Some(Value::Array(more)) = a.get_mut(key).map(Value::take) {
                    crate::io::mesh::buffer::array_mut(&mut animations[i], key).extend(more);
                }
            }
        }
    }

    /// Adds one root node per character, then makes node names unique (roots first: they
    /// keep theirs); returns the roots' indices, the scene's nodes.
    fn character_roots(&mut self) -> Vec<usize> {
        let nodes_at = ARRAYS.iter().position(|a| *a == "nodes").expect("listed");
        let nodes = &mut self.arrays[nodes_at];
        let mut scene_nodes = Vec::new();
        for (character, extras, roots) in &self.characters {
            let mut root = json!({ "name": character, "children": roots });
            if let Some(e) = extras {
                root["extras"] = e.clone();
            }
            scene_nodes.push(nodes.len());
            nodes.push(root);
        }
        let mut seen = std::collections::BTreeSet::new();
        let count = nodes.len();
        let chars = self.characters.len();
        for i in (count - chars..count).chain(0..count - chars) {
            let node = &mut nodes[i];
            if let Some(n) = node["name"].as_str().map(str::to_string) {
                node["name"] = json!(unique(&n, &mut seen));
            }
        }
        scene_nodes
    }

    /// The combined document, with one scene named `name` holding `scene_nodes`.
    fn finish(self, name: &str, scene_nodes: Vec<usize>) -> Document {
        let mut out = Map::new();
        if let Some(asset) = self.asset {
            out.insert("asset".into(), asset);
        }
        for (key, a) in ARRAYS.iter().zip(self.arrays) {
            if !a.is_empty() {
                out.insert((*key).into(), Value::Array(a));
            }
        }
        if !self.animations.is_empty() {
            out.insert("animations".into(), Value::Array(self.animations));
        }
        if !self.lights.is_empty() {
            out.insert(
                "extensions".into(),
                json!({ "KHR_lights_punctual": { "lights": self.lights } }),
            );
        }
        if !self.used.is_empty() {
            out.insert("extensionsUsed".into(), Value::Array(self.used));
        }
        if !self.required.is_empty() {
            out.insert("extensionsRequired".into(), Value::Array(self.required));
        }
        out.insert("scene".into(), json!(0));
        out.insert(
            "scenes".into(),
            json!([{ "name": name, "nodes": scene_nodes }]),
        );
        out.insert("buffers".into(), json!([{ "byteLength": self.bin.len() }]));
        Document {
            json: Value::Object(out),
            bin: self.bin,
            quantization: self.stats,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(json: Value, bin: &[u8]) -> Document {
        Document {
            json,
            bin: bin.into(),
            quantization: None,
        }
    }

    #[test]
    fn indices_move_and_names_get_their_character() {
        let one = json!({
            "asset": { "version": "2.0" },
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "name": "Head", "mesh": 0, "children": [1] }, { "name": "Eyes" }],
            "meshes": [{ "name": "m", "primitives": [{ "attributes": { "POSITION": 0 }, "material": 0, "targets": [{ "POSITION": 1 }] }] }],
            "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } }, "extras": { "x": { "index": 7 } } }],
            "textures": [{ "source": 0, "sampler": 0 }],
            "images": [{ "bufferView": 1, "mimeType": "image/png" }],
            "samplers": [{}],
            "accessors": [{ "bufferView": 0, "count": 1 }, { "count": 1, "sparse": { "count": 1, "indices": { "bufferView": 0 }, "values": { "bufferView": 1 } } }],
            "bufferViews": [{ "buffer": 0, "byteOffset": 0, "byteLength": 2 }, { "buffer": 0, "byteOffset": 4, "byteLength": 1 }],
            "animations": [{ "name": "smile", "samplers": [{ "input": 0, "output": 1 }], "channels": [{ "sampler": 0, "target": { "node": 0, "path": "weights" } }] }],
            "extras": { "note": 1 },
        });
        let (a, b) = (
            doc(one.clone(), &[1, 2, 0, 0, 3]),
            doc(one, &[9, 9, 0, 0, 8]),
        );
        let c = combine("cast", &[("a", &a), ("b", &b)]).unwrap();
        let j = &c.json;
        assert_eq!(c.bin.len(), 13); // 5 bytes, padded to 8, then 5
        assert_eq!(j["bufferViews"][3]["byteOffset"], 12);
        assert_eq!(j["accessors"][3]["sparse"]["values"]["bufferView"], 3);
        assert_eq!(j["images"][1]["bufferView"], 3);
        assert_eq!(j["textures"][1], json!({ "source": 1, "sampler": 1 }));
        let m = &j["materials"][1];
        assert_eq!(m["pbrMetallicRoughness"]["baseColorTexture"]["index"], 1);
        assert_eq!(m["extras"]["x"]["index"], 7, "extras are not indices");
        let p = &j["meshes"][1]["primitives"][0];
        assert_eq!(p["attributes"]["POSITION"], 2);
        assert_eq!(p["targets"][0]["POSITION"], 3);
        assert_eq!(p["material"], 1);
        assert_eq!(j["meshes"][1]["name"], "b_m");
        assert_eq!(
            j["nodes"][2],
            json!({ "name": "b_Head", "mesh": 1, "children": [3] })
        );
        assert_eq!(
            j["nodes"][4],
            json!({ "name": "a", "children": [0], "extras": { "note": 1 } })
        );
        assert_eq!(j["nodes"][5]["children"], json!([2]));
        assert_eq!(j["scenes"][0], json!({ "name": "cast", "nodes": [4, 5] }));
        let anims = j["animations"].as_array().unwrap();
        assert_eq!(anims.len(), 1, "one animation per name");
        assert_eq!(anims[0]["samplers"][1], json!({ "input": 2, "output": 3 }));
        assert_eq!(
            anims[0]["channels"][1],
            json!({ "sampler": 1, "target": { "node": 2, "path": "weights" } })
        );
    }

    #[test]
    fn an_extension_it_cannot_move_is_refused() {
        let d = doc(
            json!({ "asset": { "version": "2.0" }, "extensionsUsed": ["KHR_materials_variants"] }),
            &[],
        );
        let Err(e) = combine("cast", &[("alice", &d)]) else {
            panic!("combined a document using KHR_materials_variants");
        };
        assert!(
            e.contains("alice") && e.contains("KHR_materials_variants"),
            "{e}"
        );
    }
}

//! `output.texcoords: used`: the texture coordinate sets no material samples are left out of
//! the file, their accessors, buffer views and bytes with them (what gltfpack does by
//! default). A primitive without a material, or whose material has no texture, keeps no
//! TEXCOORD_n; one whose material samples set 1 only keeps TEXCOORD_1.

use serde_json::{Value, json};

use super::Texcoords;
use super::combine::items;

/// Extensions that hold no accessor or buffer view index (or that this pass moves), so a
/// document using only these can have its accessors and views renumbered. Others refuse.
const KNOWN_EXTENSIONS: &[&str] = super::combine::KNOWN_EXTENSIONS;

/// What [`drop_unused`] left out.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dropped {
    /// TEXCOORD_n attributes taken off primitives (and off their morph targets).
    pub attributes: usize,
    /// Bytes the buffer lost.
    pub bytes: usize,
}

/// The texture coordinate sets `material` samples: every textureInfo under it (any
/// `…Texture` object with an `index`; KHR_materials_* ones included) with its `texCoord`
/// (0 when absent), or the one KHR_texture_transform puts in its place.
fn sampled_sets(material: &Value, out: &mut Vec<u64>) {
    let Some(obj) = material.as_object() else {
        return;
    };
    for (key, child) in obj {
        if key == "extras" {
            continue;
        }
        if key.ends_with("Texture") && child.get("index").is_some() {
            let own = child["texCoord"].as_u64().unwrap_or(0);
            let set = child["extensions"]["KHR_texture_transform"]["texCoord"]
                .as_u64()
                .unwrap_or(own);
            out.push(set);
        }
        sampled_sets(child, out);
    }
}

/// How often each of `n` indices is among the values `visit` passes to its callback.
fn tally(n: usize, visit: impl FnOnce(&mut dyn FnMut(&Value))) -> Vec<usize> {
    let mut uses = vec![0; n];
    visit(&mut |x: &Value| {
        if let Some(i) = x.as_u64().filter(|&i| (i as usize) < n) {
            uses[i as usize] += 1;
        }
    });
    uses
}

/// Every element of the array at `v[key]` (none when absent).
fn each<'a>(v: &'a Value, key: &str) -> impl Iterator<Item = &'a Value> {
    v[key].as_array().into_iter().flatten()
}

/// Every accessor index the document refers to, with how often.
fn accessor_uses(json: &Value) -> Vec<usize> {
    tally(each(json, "accessors").count(), |count| {
        for m in each(json, "meshes") {
            for p in each(m, "primitives") {
                let attrs = p["attributes"].as_object().into_iter().flatten();
                attrs.for_each(|(_, a)| count(a));
                count(&p["indices"]);
                for t in each(p, "targets") {
                    t.as_object()
                        .into_iter()
                        .flatten()
                        .for_each(|(_, a)| count(a));
                }
            }
        }
        for a in each(json, "animations") {
            for s in each(a, "samplers") {
                count(&s["input"]);
                count(&s["output"]);
            }
        }
        for s in each(json, "skins") {
            count(&s["inverseBindMatrices"]);
        }
    })
}

/// Every buffer view index the document refers to, with how often.
fn view_uses(json: &Value) -> Vec<usize> {
    tally(each(json, "bufferViews").count(), |count| {
        for a in each(json, "accessors") {
            count(&a["bufferView"]);
            count(&a["sparse"]["indices"]["bufferView"]);
            count(&a["sparse"]["values"]["bufferView"]);
        }
        for i in each(json, "images") {
            count(&i["bufferView"]);
        }
    })
}

/// Which entries to keep: those used now, and those no one used before (this pass
/// removes only what it made unused).
fn still_used(before: &[usize], now: &[usize]) -> Vec<bool> {
    before
        .iter()
        .zip(now)
        .map(|(&b, &n)| n > 0 || b == 0)
        .collect()
}

/// Keeps the entries `keep` marks of the array at `json[key]`.
fn retain_kept(json: &mut Value, key: &str, keep: &[bool]) {
    if let Some(list) = json.get_mut(key).and_then(Value::as_array_mut) {
        let mut k = 0;
        list.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
}

/// New index of each old one (`None`: removed), keeping those for which `keep` holds.
fn renumbering(keep: &[bool]) -> Vec<Option<usize>> {
    let mut next = 0;
    keep.iter()
        .map(|&k| {
            k.then(|| {
                next += 1;
                next - 1
            })
        })
        .collect()
}

/// [`renumber`] of the index at `v[key]`, if there is one.
fn renumber_at(v: &mut Value, key: &str, map: &[Option<usize>]) {
    if let Some(x) = v.get_mut(key) {
        renumber(x, map);
    }
}

fn renumber(x: &mut Value, map: &[Option<usize>]) {
    if let Some(i) = x.as_u64()
        && let Some(Some(j)) = map.get(i as usize)
    {
        *x = json!(j);
    }
}

/// The texture coordinate sets each material samples.
struct SampledSets(Vec<Vec<u64>>);

impl SampledSets {
    fn of(json: &Value) -> SampledSets {
        SampledSets(
            each(json, "materials")
                .map(|m| {
                    let mut sets = Vec::new();
                    sampled_sets(m, &mut sets);
                    sets
                })
                .collect(),
        )
    }

    /// The sets primitive `p`'s material samples (none without a material).
    fn by(&self, p: &Value) -> &[u64] {
        p["material"]
            .as_u64()
            .and_then(|i| self.0.get(i as usize))
            .map_or(&[], Vec::as_slice)
    }
}

/// Whether attribute `key` is a TEXCOORD_n whose set is not among `sampled`.
fn unsampled(key: &str, sampled: &[u64]) -> bool {
    key.strip_prefix("TEXCOORD_")
        .and_then(|n| n.parse::<u64>().ok())
        .is_some_and(|n| !sampled.contains(&n))
}

/// The TEXCOORD_n attributes of primitives (not counting their morph targets') that no
/// material samples: what `texcoords: used` would leave out.
pub fn unsampled_count(json: &Value) -> usize {
    let sampled = SampledSets::of(json);
    each(json, "meshes")
        .flat_map(|m| each(m, "primitives"))
        .map(|p| {
            let sets = sampled.by(p);
            p["attributes"]
                .as_object()
                .map_or(0, |a| a.keys().filter(|k| unsampled(k, sets)).count())
        })
        .sum()
}

/// Leaves out of `json` and `bin` (the document's one buffer, every view in buffer 0) the
/// TEXCOORD_n no material samples, per `mode`. Accessors and views that only they used
/// go too, and the bytes of those views; every other byte keeps its alignment modulo 4.
pub fn drop_unused(
    json: &mut Value,
    bin: &mut Vec<u8>,
    mode: Texcoords,
) -> Result<Dropped, String> {
    if mode == Texcoords::All {
        return Ok(Dropped::default());
    }
    for e in each(json, "extensionsUsed") {
        let e = e.as_str().unwrap_or("");
        if !KNOWN_EXTENSIONS.contains(&e) {
            return Err(format!(
                "the mesh file uses the extension {e}, whose accessor or view indices output.texcoords: used cannot move; use texcoords: all"
            ));
        }
    }
    let sampled = SampledSets::of(json);
    let accessors_before = accessor_uses(json);
    let views_before = view_uses(json);
    let mut dropped = Dropped::default();
    for m in items(json, "meshes") {
        for p in items(m, "primitives") {
            let sets = sampled.by(p);
            let unused = |key: &str| unsampled(key, sets);
            if let Some(attrs) = p.get_mut("attributes").and_then(Value::as_object_mut) {
                let before = attrs.len();
                attrs.retain(|k, _| !unused(k));
                dropped.attributes += before - attrs.len();
            }
            for t in items(p, "targets") {
                if let Some(t) = t.as_object_mut() {
                    t.retain(|k, _| !unused(k));
                }
            }
        }
    }
    if dropped.attributes == 0 {
        return Ok(dropped);
    }
    // Accessors used before and not now go; then the views only they used.
    prune_accessors(json, &accessors_before);
    dropped.bytes = prune_views(json, bin, &views_before)?;
    Ok(dropped)
}

/// Removes the accessors `json` no longer uses that it used before (`before`: uses per
/// accessor then), and renumbers every reference to the others.
fn prune_accessors(json: &mut Value, before: &[usize]) {
    let keep_acc = still_used(before, &accessor_uses(json));
    let acc_map = renumbering(&keep_acc);
    retain_kept(json, "accessors", &keep_acc);
    for m in items(json, "meshes") {
        for p in items(m, "primitives") {
            if let Some(attrs) = p.get_mut("attributes").and_then(Value::as_object_mut) {
                attrs.values_mut().for_each(|a| renumber(a, &acc_map));
            }
            renumber_at(p, "indices", &acc_map);
            for t in items(p, "targets") {
                if let Some(t) = t.as_object_mut() {
                    t.values_mut().for_each(|a| renumber(a, &acc_map));
                }
            }
        }
    }
    for a in items(json, "animations") {
        for s in items(a, "samplers") {
            renumber_at(s, "input", &acc_map);
            renumber_at(s, "output", &acc_map);
        }
    }
    for s in items(json, "skins") {
        renumber_at(s, "inverseBindMatrices", &acc_map);
    }
}

/// Removes the buffer views `json` no longer uses that it used before, their bytes from
/// `bin`, and renumbers every reference to the others; returns the bytes removed.
fn prune_views(json: &mut Value, bin: &mut Vec<u8>, before: &[usize]) -> Result<usize, String> {
    let keep_view = still_used(before, &view_uses(json));
    let view_map = renumbering(&keep_view);
    // The kept views' bytes, in their order in the buffer, each at its old offset's
    // residue modulo 4.
    let views = json["bufferViews"].as_array().cloned().unwrap_or_default();
    let mut order: Vec<usize> = (0..views.len()).filter(|&i| keep_view[i]).collect();
    let offset = |v: &Value| v["byteOffset"].as_u64().unwrap_or(0) as usize;
    let length = |v: &Value| v["byteLength"].as_u64().unwrap_or(0) as usize;
    order.sort_by_key(|&i| (offset(&views[i]), i));
    let mut out = Vec::with_capacity(bin.len());
    let mut moved: Vec<Option<usize>> = vec![None; views.len()];
    let mut last: Option<(usize, usize, usize)> = None; // (old start, old end, new start)
    for &i in &order {
        let (start, len) = (offset(&views[i]), length(&views[i]));
        if start + len > bin.len() {
            return Err(format!("buffer view {i} runs past the end of the buffer"));
        }
        // A view inside the previous one (views may overlap) shares its bytes.
        if let Some((s0, e0, n0)) = last
            && start >= s0
            && start + len <= e0
        {
            moved[i] = Some(n0 + start - s0);
            continue;
        }
        while out.len() % 4 != start % 4 {
            out.push(0);
        }
        let at = out.len();
        out.extend_from_slice(&bin[start..start + len]);
        moved[i] = Some(at);
        last = Some((start, start + len, at));
    }
    for (v, at) in items(json, "bufferViews").zip(&moved) {
        if let Some(at) = at {
            v["byteOffset"] = json!(at);
        }
    }
    retain_kept(json, "bufferViews", &keep_view);
    for a in items(json, "accessors") {
        renumber_at(a, "bufferView", &view_map);
        for part in ["indices", "values"] {
            if let Some(v) = a
                .get_mut("sparse")
                .and_then(|s| s.get_mut(part))
                .and_then(|p| p.get_mut("bufferView"))
            {
                renumber(v, &view_map);
            }
        }
    }
    for i in items(json, "images") {
        renumber_at(i, "bufferView", &view_map);
    }
    let removed = bin.len().saturating_sub(out.len());
    *bin = out;
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two primitives over five accessors: `a` (material sampling set 1) has POSITION 0,
    /// TEXCOORD_0 1, TEXCOORD_1 2; `b` (no material) POSITION 3 and TEXCOORD_0 4, and a
    /// morph target with a TEXCOORD_0 delta (accessor 0, shared with POSITION: it stays).
    fn doc() -> (Value, Vec<u8>) {
        let mut bin = Vec::new();
        let mut views = Vec::new();
        for (i, len) in [12usize, 8, 8, 12, 8].into_iter().enumerate() {
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            views.push(json!({ "buffer": 0, "byteOffset": bin.len(), "byteLength": len }));
            bin.extend(std::iter::repeat_n(i as u8 + 1, len));
        }
        bin.extend([9u8; 6]); // an image view's bytes, used by no accessor
        views.push(json!({ "buffer": 0, "byteOffset": 48, "byteLength": 6 }));
        let accessors: Vec<Value> = (0..5)
            .map(|i| json!({ "bufferView": i, "componentType": 5126, "count": 1, "type": if i % 3 == 0 { "VEC3" } else { "VEC2" } }))
            .collect();
        let json = json!({
            "asset": { "version": "2.0" },
            "extensionsUsed": ["KHR_texture_transform"],
            "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0, "texCoord": 1 } } }],
            "textures": [{ "source": 0 }],
            "images": [{ "bufferView": 5, "mimeType": "image/png" }],
            "meshes": [{ "primitives": [
                { "attributes": { "POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 2 }, "material": 0 },
                { "attributes": { "POSITION": 3, "TEXCOORD_0": 4 }, "targets": [{ "POSITION": 0, "TEXCOORD_0": 0 }] },
            ] }],
            "accessors": accessors,
            "bufferViews": views,
            "buffers": [{ "byteLength": bin.len() }],
        });
        (json, bin)
    }

    #[test]
    fn only_the_sets_a_material_samples_are_kept_with_their_bytes() {
        let (mut json, mut bin) = doc();
        let d = drop_unused(&mut json, &mut bin, Texcoords::Used).unwrap();
        assert_eq!(d.attributes, 2, "a's TEXCOORD_0, b's TEXCOORD_0");
        let p = &json["meshes"][0]["primitives"];
        assert_eq!(
            p[0]["attributes"],
            json!({ "POSITION": 0, "TEXCOORD_1": 1 })
        );
        assert_eq!(p[1]["attributes"], json!({ "POSITION": 2 }));
        assert_eq!(p[1]["targets"], json!([{ "POSITION": 0 }]));
        assert_eq!(json["accessors"].as_array().unwrap().len(), 3);
        assert_eq!(json["bufferViews"].as_array().unwrap().len(), 4);
        assert_eq!(json["images"][0]["bufferView"], 3);
        // Each kept accessor still reads its own bytes (accessor i's bytes are its old index + 1).
        let bytes_of = |acc: usize| {
            let v = &json["bufferViews"]
                [json["accessors"][acc]["bufferView"].as_u64().unwrap() as usize];
            let (o, l) = (
                v["byteOffset"].as_u64().unwrap() as usize,
                v["byteLength"].as_u64().unwrap() as usize,
            );
            bin[o..o + l].to_vec()
        };
        assert_eq!(bytes_of(0), vec![1u8; 12]);
        assert_eq!(bytes_of(1), vec![3u8; 8]);
        assert_eq!(bytes_of(2), vec![4u8; 12]);
        let img = &json["bufferViews"][3];
        let o = img["byteOffset"].as_u64().unwrap() as usize;
        assert_eq!(&bin[o..o + 6], &[9u8; 6]);
        assert_eq!(d.bytes, 16, "two 8-byte views");
        assert_eq!(bin.len(), 54 - 16);
    }

    #[test]
    fn the_count_is_what_used_leaves_out() {
        let (mut json, mut bin) = doc();
        assert_eq!(unsampled_count(&json), 2);
        let d = drop_unused(&mut json, &mut bin, Texcoords::Used).unwrap();
        assert_eq!(d.attributes, 2);
        assert_eq!(unsampled_count(&json), 0);
        // A material sampling set 0 too: only the second primitive's set is unsampled.
        let (mut json, _) = doc();
        json["materials"][0]["normalTexture"] = json!({ "index": 0 });
        assert_eq!(unsampled_count(&json), 1);
    }

    #[test]
    fn nothing_is_added_where_the_document_had_nothing() {
        let (mut json, mut bin) = doc();
        drop_unused(&mut json, &mut bin, Texcoords::Used).unwrap();
        let a = &json["meshes"][0]["primitives"][0];
        assert!(
            a.get("targets").is_none() && a.get("indices").is_none(),
            "{a}"
        );
        assert!(json.get("animations").is_none() && json.get("skins").is_none());
        let acc = &json["accessors"][0];
        assert!(acc.get("sparse").is_none(), "{acc}");
    }

    #[test]
    fn all_keeps_everything_and_unknown_extensions_refuse() {
        let (json0, bin0) = doc();
        let (mut json, mut bin) = (json0.clone(), bin0.clone());
        assert_eq!(
            drop_unused(&mut json, &mut bin, Texcoords::All).unwrap(),
            Dropped::default()
        );
        assert_eq!((json, bin), (json0.clone(), bin0.clone()));
        let (mut json, mut bin) = (json0, bin0);
        json["extensionsUsed"] = json!(["EXT_mesh_gpu_instancing"]);
        let e = drop_unused(&mut json, &mut bin, Texcoords::Used).unwrap_err();
        assert!(
            e.contains("EXT_mesh_gpu_instancing") && e.contains("texcoords"),
            "{e}"
        );
    }

    #[test]
    fn a_transform_can_move_the_sampled_set() {
        let m = json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0, "extensions": { "KHR_texture_transform": { "texCoord": 2 } } } },
                        "extensions": { "KHR_materials_clearcoat": { "clearcoatTexture": { "index": 1, "texCoord": 1 } } },
                        "extras": { "fooTexture": { "index": 3, "texCoord": 5 } } });
        let mut sets = Vec::new();
        sampled_sets(&m, &mut sets);
        sets.sort();
        assert_eq!(sets, [1, 2]);
    }
}

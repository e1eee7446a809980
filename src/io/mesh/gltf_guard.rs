//! What the `gltf` crate's own validation leaves open, checked before it runs.
//!
//! `gltf-json` 1.4.1 validates most indices and enums, but not all, and part of its
//! validation trusts what it has not checked yet:
//!
//! - a primitive's POSITION accessor is looked up (to check its `min`/`max`) before its
//!   index is known to be in range, so an index past the accessors panics inside the
//!   validation itself;
//! - an animation channel's `target` (its node and its `path`) is not validated at all,
//!   so an unknown `path` reaches `Target::property()`, which unwraps it;
//! - nothing checks that an accessor's elements fit its buffer view, or a buffer view
//!   its buffer: such an accessor reads as absent (or reports a count it cannot hold);
//! - nothing checks an accessor's type against what uses it: the crate's readers hit
//!   `unreachable!()` on float indices or `UNSIGNED_INT` weights and rotations, and read a
//!   byte POSITION as if it were float.
//!
//! [`check`] answers each of these with the JSON place
//! (`meshes[0].primitives[0].attributes.POSITION: index 0 out of range …`), and
//! [`document`] runs it before the crate's validation, so that no untrusted document
//! reaches the crate's accessors.

use gltf::json::Root;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;

/// Most faults listed in one message.
const MAX_LISTED: usize = 5;

/// Checks what the crate's validation misses or panics on. The error lists the faults
/// (the first few), each with its JSON place.
pub fn check(root: &Root) -> Result<(), String> {
    let mut faults = Vec::new();
    check_primitives(root, &mut faults);
    check_animations(root, &mut faults);
    check_ranges(root, &mut faults);
    if faults.is_empty() {
        // Types are checked once every index is known to be in range.
        check_types(root, &mut faults);
    }
    if faults.is_empty() {
        return Ok(());
    }
    let more = faults.len().saturating_sub(MAX_LISTED);
    faults.truncate(MAX_LISTED);
    let mut message = faults.join("; ");
    if more > 0 {
        message.push_str(&format!(" (and {more} more)"));
    }
    Err(message)
}

/// Size of the GLB header (magic, version, length).
const GLB_HEADER: usize = 12;

/// Splits a glTF or GLB file without the crate's validation, once the GLB header's
/// length is known to cover the header: `gltf` 1.4.1 subtracts the header's size from
/// that length unchecked, which overflows (a panic in a debug build) on a length under 12.
pub fn parse(bytes: &[u8]) -> Result<gltf::Gltf, String> {
    if bytes.starts_with(b"glTF") {
        let Some(length) = bytes.get(8..GLB_HEADER) else {
            return Err(format!(
                "GLB header: the file ends at byte {} of its 12-byte header",
                bytes.len()
            ));
        };
        let length = u32::from_le_bytes(length.try_into().expect("4 bytes"));
        if (length as usize) < GLB_HEADER {
            return Err(format!(
                "GLB header: length {length} is less than the 12-byte header itself"
            ));
        }
    }
    // A file that is neither a GLB nor a JSON object would get serde's "expected value at
    // line 1 column 1", which does not say what is wrong with it.
    if bytes.is_empty() {
        return Err("not a glTF file: the file is empty".into());
    }
    sniff(bytes)?;
    // The spec lets a reader ignore a UTF-8 byte order mark before the JSON.
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gltf::Error::Deserialize(e) => format!("not valid glTF JSON: {e}"),
        e => e.to_string(),
    })
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

/// A glTF file's first bytes (its whole or its head): the GLB magic, or JSON's `{` after
/// any whitespace (and a UTF-8 byte order mark). Only whitespace is not refused here: a
/// head may stop before the `{`.
pub fn sniff(head: &[u8]) -> Result<(), String> {
    if head.starts_with(b"glTF") {
        return Ok(());
    }
    let text = head.strip_prefix(BOM).unwrap_or(head);
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') | None => Ok(()),
        Some(_) => {
            let shown: String = text
                .iter()
                .take(8)
                .map(|&b| {
                    if b.is_ascii_graphic() || b == b' ' {
                        (b as char).to_string()
                    } else {
                        format!("\\x{b:02X}")
                    }
                })
                .collect();
            Err(format!(
                "not a glTF file: a .glb starts with \"glTF\" and a .gltf is a JSON object; it starts with \"{shown}\""
            ))
        }
    }
}

/// [`check`], then the crate's validation: a document safe to read with the crate.
pub fn document(root: Root) -> Result<gltf::Document, String> {
    check(&root)?;
    gltf::Document::from_json(root).map_err(|e| format!("{e}"))
}

fn out_of_range(place: String, index: usize, what: &str, len: usize) -> String {
    format!("{place}: index {index} out of range (the file has {len} {what})")
}

/// Every attribute of every primitive names an existing accessor (the crate's
/// validation indexes the POSITION accessor before it checks the index).
fn check_primitives(root: &Root, faults: &mut Vec<String>) {
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let mut attributes: Vec<(String, usize)> = prim
                .attributes
                .iter()
                .map(|(semantic, index)| {
                    let name = match semantic {
                        Checked::Valid(s) => s.to_string(),
                        Checked::Invalid => "<unknown>".to_string(),
                    };
                    (name, index.value())
                })
                .collect();
            // HashMap order: sort, so the message is the same on every run.
            attributes.sort();
            for (name, index) in attributes {
                if index >= accessors {
                    faults.push(out_of_range(
                        format!("meshes[{m}].primitives[{p}].attributes.{name}"),
                        index,
                        "accessors",
                        accessors,
                    ));
                }
            }
        }
    }
}

/// Every channel targets an existing node with a known property (the crate does not
/// validate channel targets).
fn check_animations(root: &Root, faults: &mut Vec<String>) {
    let nodes = root.nodes.len();
    for (a, anim) in root.animations.iter().enumerate() {
        for (c, ch) in anim.channels.iter().enumerate() {
            let place = format!("animations[{a}].channels[{c}].target");
            let node = ch.target.node.value();
            if node >= nodes {
                faults.push(out_of_range(format!("{place}.node"), node, "nodes", nodes));
            }
            if matches!(ch.target.path, Checked::Invalid) {
                faults.push(format!(
                    "{place}.path: not a known property (translation, rotation, scale or weights)"
                ));
            }
            let sampler = ch.sampler.value();
            if sampler >= anim.samplers.len() {
                faults.push(out_of_range(
                    format!("animations[{a}].channels[{c}].sampler"),
                    sampler,
                    "samplers in this animation",
                    anim.samplers.len(),
                ));
            }
        }
    }
}

/// Accessor types fit what uses them: indices are unsigned SCALARs; POSITION and NORMAL
/// are VEC3, TANGENT VEC4 (VEC3 in morph targets), all float unless the file uses
/// KHR_mesh_quantization; animation inputs are float SCALARs, outputs of the property's
/// shape with a component the crate reads (no `UNSIGNED_INT`).
fn check_types(root: &Root, faults: &mut Vec<String>) {
    use gltf::json::accessor::GenericComponentType;
    use gltf::json::animation::Property;
    use gltf::json::mesh::Semantic;
    let quantized = root
        .extensions_used
        .iter()
        .any(|e| e == "KHR_mesh_quantization");
    let kind = |index: usize| -> Option<(ComponentType, Type)> {
        let acc = root.accessors.get(index)?;
        match (&acc.component_type, &acc.type_) {
            (Checked::Valid(GenericComponentType(c)), Checked::Valid(t)) => Some((*c, *t)),
            _ => None,
        }
    };
    let mut want = |place: String, index: usize, types: &[Type], components: &[ComponentType]| {
        if let Some((c, t)) = kind(index)
            && !(types.contains(&t) && components.contains(&c))
        {
            let list = |v: Vec<String>| v.join(" or ");
            faults.push(format!(
                "{place}: accessor {index} is {t:?} of {c:?}; it must be {} of {}",
                list(types.iter().map(|t| format!("{t:?}")).collect()),
                list(components.iter().map(|c| format!("{c:?}")).collect()),
            ));
        }
    };
    use ComponentType as C;
    let float: &[C] = if quantized {
        &[C::F32, C::I8, C::U8, C::I16, C::U16]
    } else {
        &[C::F32]
    };
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let place = format!("meshes[{m}].primitives[{p}]");
            if let Some(i) = &prim.indices {
                want(
                    format!("{place}.indices"),
                    i.value(),
                    &[Type::Scalar],
                    &[C::U8, C::U16, C::U32],
                );
            }
            for (semantic, index) in &prim.attributes {
                let (name, ty) = match semantic {
                    Checked::Valid(Semantic::Positions) => ("POSITION", Type::Vec3),
                    Checked::Valid(Semantic::Normals) => ("NORMAL", Type::Vec3),
                    Checked::Valid(Semantic::Tangents) => ("TANGENT", Type::Vec4),
                    _ => continue,
                };
                want(
                    format!("{place}.attributes.{name}"),
                    index.value(),
                    &[ty],
                    float,
                );
            }
            for (t, target) in prim.targets.iter().flatten().enumerate() {
                for (name, index) in [
                    ("POSITION", &target.positions),
                    ("NORMAL", &target.normals),
                    ("TANGENT", &target.tangents),
                ] {
                    if let Some(i) = index {
                        want(
                            format!("{place}.targets[{t}].{name}"),
                            i.value(),
                            &[Type::Vec3],
                            float,
                        );
                    }
                }
            }
        }
    }
    let any = [C::F32, C::I8, C::U8, C::I16, C::U16];
    for (a, anim) in root.animations.iter().enumerate() {
        for (s, sampler) in anim.samplers.iter().enumerate() {
            want(
                format!("animations[{a}].samplers[{s}].input"),
                sampler.input.value(),
                &[Type::Scalar],
                &[C::F32],
            );
        }
        for (c, ch) in anim.channels.iter().enumerate() {
            let Some(sampler) = anim.samplers.get(ch.sampler.value()) else {
                continue;
            };
            let (ty, components): (Type, &[C]) = match ch.target.path {
                Checked::Valid(Property::Translation) | Checked::Valid(Property::Scale) => {
                    (Type::Vec3, float)
                }
                Checked::Valid(Property::Rotation) => (Type::Vec4, &any),
                Checked::Valid(Property::MorphTargetWeights) => (Type::Scalar, &any),
                Checked::Invalid => continue,
            };
            want(
                format!("animations[{a}].channels[{c}] (its sampler's output)"),
                sampler.output.value(),
                &[ty],
                components,
            );
        }
    }
}

/// Bytes one element takes: columns of 1- and 2-byte matrices are padded to 4 bytes.
fn element_size(component: ComponentType, ty: Type) -> u64 {
    let c = component.size() as u64;
    match (ty, c) {
        (Type::Mat2, 1) => 8,
        (Type::Mat3, 1) => 12,
        (Type::Mat3, 2) => 24,
        _ => c * ty.multiplicity() as u64,
    }
}

/// Accessor elements fit their buffer view, and buffer views their buffer (by the
/// lengths the JSON declares; the loaded buffers are checked against those by the
/// crate's import). Indices out of range are left to the crate's validation.
fn check_ranges(root: &Root, faults: &mut Vec<String>) {
    for (v, view) in root.buffer_views.iter().enumerate() {
        let Some(buffer) = root.buffers.get(view.buffer.value()) else {
            continue;
        };
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start as u128 + view.byte_length.0 as u128;
        if end > buffer.byte_length.0 as u128 {
            faults.push(format!(
                "bufferViews[{v}]: bytes {start}..{end} do not fit buffer {} ({} bytes)",
                view.buffer.value(),
                buffer.byte_length.0
            ));
        }
    }
    // (place, view, offset, stride, count, element size)
    let fits = |place: String,
                view: usize,
                offset: u64,
                stride: Option<u64>,
                count: u64,
                elem: u64,
                faults: &mut Vec<String>| {
        let Some(view_json) = root.buffer_views.get(view) else {
            return;
        };
        if count == 0 {
            return;
        }
        let stride = stride.unwrap_or(elem).max(elem);
        let need = offset as u128 + stride as u128 * (count as u128 - 1) + elem as u128;
        let have = view_json.byte_length.0;
        if need > have as u128 {
            faults.push(format!(
                "{place}: {count} elements of {elem} bytes need {need} bytes of bufferView {view}, which has {have}"
            ));
        }
    };
    for (i, acc) in root.accessors.iter().enumerate() {
        // The crate computes `count - 1` for every read: a count of 0 overflows there.
        if acc.count.0 == 0 {
            faults.push(format!("accessors[{i}].count: 0 (glTF needs at least 1)"));
        }
        if acc.sparse.as_ref().is_some_and(|s| s.count.0 == 0) {
            faults.push(format!(
                "accessors[{i}].sparse.count: 0 (glTF needs at least 1)"
            ));
        }
        let (Checked::Valid(component), Checked::Valid(ty)) = (&acc.component_type, &acc.type_)
        else {
            continue;
        };
        let elem = element_size(component.0, *ty);
        if let Some(view) = acc.buffer_view {
            let stride = root
                .buffer_views
                .get(view.value())
                .and_then(|v| v.byte_stride)
                .map(|s| s.0 as u64);
            fits(
                format!("accessors[{i}]"),
                view.value(),
                acc.byte_offset.map_or(0, |o| o.0),
                stride,
                acc.count.0,
                elem,
                faults,
            );
        }
        if let Some(sparse) = &acc.sparse {
            let count = sparse.count.0;
            if count > acc.count.0 {
                faults.push(format!(
                    "accessors[{i}].sparse.count: {count} is more than the accessor's {}",
                    acc.count.0
                ));
            }
            if let Checked::Valid(ic) = &sparse.indices.component_type {
                fits(
                    format!("accessors[{i}].sparse.indices"),
                    sparse.indices.buffer_view.value(),
                    sparse.indices.byte_offset.0,
                    None,
                    count,
                    ic.0.size() as u64,
                    faults,
                );
            }
            fits(
                format!("accessors[{i}].sparse.values"),
                sparse.values.buffer_view.value(),
                sparse.values.byte_offset.0,
                None,
                count,
                elem,
                faults,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root(text: &str) -> Root {
        serde_json::from_str(text).unwrap()
    }

    #[test]
    fn a_file_that_is_no_gltf_says_so() {
        let e = parse(b"v 1 0 0\nf 1 2 3\n").err().unwrap();
        assert!(e.starts_with("not a glTF file"), "{e}");
        assert!(e.contains(r#"it starts with "v 1 0 0\x0A""#), "{e}");
        assert!(parse(b"").err().unwrap().contains("the file is empty"));
        assert!(
            parse(b"\x89PNG\r\n")
                .err()
                .unwrap()
                .contains(r"\x89PNG\x0D\x0A")
        );
        // JSON that is no glTF document is named as such, with serde's place.
        let e = parse(br#"{"asset": }"#).err().unwrap();
        assert!(e.starts_with("not valid glTF JSON:"), "{e}");
        assert!(e.contains("line 1 column"), "{e}");
        // A byte order mark before the JSON is ignored.
        let doc = b"\xEF\xBB\xBF {\"asset\":{\"version\":\"2.0\"}}";
        assert!(parse(doc).is_ok());
    }

    #[test]
    fn glb_length_shorter_than_its_header_is_an_error() {
        for length in [0u32, 11] {
            let mut glb = b"glTF".to_vec();
            glb.extend_from_slice(&2u32.to_le_bytes());
            glb.extend_from_slice(&length.to_le_bytes());
            glb.extend_from_slice(&[0; 20]);
            let Err(e) = parse(&glb) else {
                panic!("length {length}: not refused")
            };
            assert!(e.contains(&format!("length {length} is less than")), "{e}");
        }
        assert!(
            parse(b"glTF\x02\0")
                .err()
                .unwrap()
                .contains("ends at byte 6")
        );
    }

    #[test]
    fn position_past_the_accessors_is_named() {
        let r = root(
            r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]}"#,
        );
        let e = document(r).unwrap_err();
        assert_eq!(
            e,
            "meshes[0].primitives[0].attributes.POSITION: index 0 out of range (the file has 0 accessors)"
        );
    }

    #[test]
    fn unknown_channel_path_and_node_are_named() {
        let r = root(
            r#"{"asset":{"version":"2.0"},"nodes":[{}],"buffers":[{"byteLength":4}],"bufferViews":[{"buffer":0,"byteLength":4}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"SCALAR"}],"animations":[{"channels":[{"sampler":0,"target":{"node":3,"path":"x"}}],"samplers":[{"input":0,"output":0}]}]}"#,
        );
        let e = check(&r).unwrap_err();
        assert!(
            e.contains("animations[0].channels[0].target.node: index 3 out of range"),
            "{e}"
        );
        assert!(
            e.contains("animations[0].channels[0].target.path: not a known property"),
            "{e}"
        );
    }

    #[test]
    fn accessor_with_no_elements_is_named() {
        // The fuzzer's find: a count of 0 reached the crate's `count - 1`.
        let r = root(
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":0,"type":"VEC3"},{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","sparse":{"count":0,"indices":{"bufferView":0,"componentType":5125},"values":{"bufferView":0}}}]}"#,
        );
        let e = check(&r).unwrap_err();
        assert!(e.contains("accessors[0].count: 0"), "{e}");
        assert!(e.contains("accessors[1].sparse.count: 0"), "{e}");
    }

    #[test]
    fn accessor_too_long_for_its_view_is_named() {
        let r = root(
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":4294967295,"type":"VEC3"}]}"#,
        );
        let e = check(&r).unwrap_err();
        assert!(
            e.starts_with("accessors[0]: 4294967295 elements of 12 bytes"),
            "{e}"
        );
        let ok = root(
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3"}]}"#,
        );
        assert_eq!(check(&ok), Ok(()));
    }
}

//! Hostile glTF (issue 28): invalid indices and enums the `gltf` crate would panic on are
//! errors that name the file and the JSON place, in `inspect`, `check` and `bake` alike.

use std::path::{Path, PathBuf};

use crate::util::{demo_recipe, facebake, fixtures, s, temp_dir};

fn hostile(name: &str) -> PathBuf {
    fixtures().join("hostile").join(name)
}

/// The demo recipe with its mesh replaced by `mesh`, in `dir`.
fn recipe_with_mesh(dir: &Path, mesh: &Path) -> PathBuf {
    let demo = format!("mesh: {}", s(&fixtures().join("demo_head.glb")));
    demo_recipe(dir, &[(demo.as_str(), &format!("mesh: {}", s(mesh)))])
}

/// `check` and `bake` of a recipe whose mesh is `mesh` both fail with exit code 1 and
/// `error: <mesh>: …<place>…`; `inspect` of `inspected` names the file and the place too.
fn assert_rejected_everywhere(name: &str, mesh: &Path, inspected: &Path, place: &str) {
    let dir = temp_dir(name);
    let recipe = recipe_with_mesh(&dir, mesh);
    for args in [
        vec!["check", s(&recipe)],
        vec!["bake", s(&recipe), "--out", s(&dir)],
    ] {
        let (code, _, err) = facebake(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let head = format!("error: {}: ", mesh.display());
        assert!(err.contains(&head), "{args:?}: expected `{head}` in: {err}");
        assert!(
            err.contains(place),
            "{args:?}: expected `{place}` in: {err}"
        );
    }
    let (code, _, err) = facebake(&["inspect", s(inspected)]);
    assert_ne!(code, 0, "{err}");
    assert_ne!(code, 101, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(s(inspected)), "{err}");
    assert!(err.contains(place), "{err}");
}

#[test]
fn position_naming_a_missing_accessor_is_an_error_not_a_panic() {
    let f = hostile("missing_accessor.gltf");
    assert_rejected_everywhere(
        "hostile-missing-accessor",
        &f,
        &f,
        "meshes[0].primitives[0].attributes.POSITION: index 0 out of range",
    );
}

/// demo_head.glb with one more animation, whose channel targets the property `x`: the
/// file, and the index of that animation.
fn demo_with_unknown_channel_path(dir: &Path) -> (PathBuf, usize) {
    let glb = std::fs::read(fixtures().join("demo_head.glb")).unwrap();
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let anim = serde_json::json!({
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "x"}}],
        "samplers": [{"input": 0, "output": 0}]
    });
    if json["animations"].as_array().is_none() {
        json["animations"] = serde_json::json!([]);
    }
    let anims = json["animations"].as_array_mut().unwrap();
    anims.push(anim);
    let n = anims.len() - 1;
    let mut text = serde_json::to_vec(&json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let rest = &glb[20 + json_len..];
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + 8 + text.len() + rest.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(rest);
    let p = dir.join("demo_head_bad_channel.glb");
    std::fs::write(&p, out).unwrap();
    (p, n)
}

#[test]
fn animation_channel_with_an_unknown_path_is_an_error_not_a_panic() {
    let dir = temp_dir("hostile-channel-path-mesh");
    let (mesh, n) = demo_with_unknown_channel_path(&dir);
    // The fixture is the issue's file; the baked mesh is the demo with such a channel.
    let (code, _, err) = facebake(&["inspect", s(&mesh)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!("animations[{n}].channels[0].target.path")),
        "{err}"
    );
    assert_rejected_everywhere(
        "hostile-channel-path",
        &mesh,
        &hostile("unknown_path.gltf"),
        "channels[0].target.path: not a known property",
    );
}

#[test]
fn accessor_count_past_its_buffer_is_an_error_naming_the_accessor() {
    let dir = temp_dir("hostile-count");
    let mesh = dir.join("huge_count.gltf");
    let zeros = "A".repeat(48); // 36 zero bytes, base64
    std::fs::write(
        &mesh,
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{zeros}"}}],"bufferViews":[{{"buffer":0,"byteLength":36}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":4294967295,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"nodes":[{{"name":"Head","mesh":0}}]}}"#
        ),
    )
    .unwrap();
    assert_rejected_everywhere(
        "hostile-count-recipe",
        &mesh,
        &mesh,
        "accessors[0]: 4294967295 elements of 12 bytes need",
    );
}

#[test]
fn a_directory_given_as_a_gltf_is_named_a_directory() {
    let dir = temp_dir("hostile-dir");
    let d = dir.join("head.gltf");
    std::fs::create_dir_all(&d).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&d)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(s(&d)) && err.contains("is a directory"),
        "{err}"
    );
}

#[test]
fn a_mesh_path_that_is_a_directory_is_told_so() {
    let dir = temp_dir("hostile-dir-mesh");
    let folder = dir.join("head.glb");
    std::fs::create_dir_all(&folder).unwrap();
    let recipe = recipe_with_mesh(&dir, &folder);
    for cmd in ["check", "bake"] {
        let (code, _, err) = facebake(&[cmd, s(&recipe)]);
        assert_eq!(code, 2, "{cmd}: {err}");
        assert!(err.contains("is a directory, not a file"), "{cmd}: {err}");
        assert!(err.contains("characters[0].mesh"), "{cmd}: {err}");
    }
}

/// The fuzzer's find: a GLB header whose length field is shorter than the header, which
/// the `gltf` crate subtracts unchecked (a panic in a debug build).
#[test]
fn glb_length_under_its_header_is_an_error_not_a_panic() {
    let dir = temp_dir("hostile-glb-length");
    let mut glb = std::fs::read(fixtures().join("demo_head.glb")).unwrap();
    glb[8..12].copy_from_slice(&3u32.to_le_bytes());
    let mesh = dir.join("short_length.glb");
    std::fs::write(&mesh, &glb).unwrap();
    assert_rejected_everywhere(
        "hostile-glb-length-all",
        &mesh,
        &mesh,
        "GLB header: length 3 is less than the 12-byte header itself",
    );
}

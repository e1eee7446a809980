//! Hostile files (issue 28, part 4), generated here: a huge file is refused by its header
//! or its size before it is read whole, what is not a regular file (a FIFO, a directory,
//! a symlink to /dev/zero) is refused naming its path, a glTF buffer or image cannot make
//! the reader read a device, and C3D warnings are capped.

use std::path::{Path, PathBuf};

use crate::util::{demo_recipe, facebake, fixtures, s, temp_dir};

/// The demo recipe's mesh as [`demo_recipe`] writes it.
fn demo_mesh() -> String {
    format!("{}/demo_head.glb", fixtures().display())
}

/// A sparse file of `len` bytes (zeros after `start`), read as holes: no disk used.
fn sparse(dir: &Path, name: &str, start: &[u8], len: u64) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(&f, start).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&f)
        .unwrap()
        .set_len(len)
        .unwrap();
    f
}

const GIB: u64 = 1 << 30;

#[test]
fn a_2_gb_file_named_c3d_trc_or_glb_is_refused_by_its_header() {
    let d = temp_dir("hostile-huge-header");
    for (name, start, want) in [
        (
            "big.c3d",
            &b""[..],
            "big.c3d: byte 1: not a C3D file: byte 1 is 0x00, expected the key 0x50",
        ),
        (
            "big.trc",
            &b"hello\n"[..],
            "big.trc:1: not a TRC file: the first line should start with `PathFileType`",
        ),
        (
            "big.glb",
            &b"\x00\x01"[..],
            "big.glb: not a glTF file: a .glb starts with \"glTF\"",
        ),
    ] {
        let f = sparse(&d, name, start, 2 * GIB - 1);
        let (code, out, err) = facebake(&["inspect", s(&f)]);
        assert_eq!(code, 1, "{name}: {out}{err}");
        assert!(err.contains(want), "{name}: {err}");
    }
}

#[test]
fn a_file_past_its_size_limit_is_refused_before_it_is_read() {
    let d = temp_dir("hostile-huge-size");
    // A valid C3D key: only the size can refuse it before it is read.
    let f = sparse(&d, "huge.c3d", &[2, 0x50], 3 * GIB);
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("huge.c3d: is 3 GiB, more than the 2 GiB a mocap file may be"),
        "{err}"
    );
    let f = sparse(&d, "huge.gltf", b"{", 2 * GIB + 1);
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("huge.gltf: is 2.0 GiB, more than the 2 GiB a mesh file may be"),
        "{err}"
    );
    let f = sparse(&d, "huge.yaml", b"version: 1\n", 65 << 20);
    let (code, _, err) = facebake(&["check", s(&f)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("huge.yaml: (file): cannot read the recipe: is 65 MiB, more than the 64 MiB"),
        "{err}"
    );
}

/// A FIFO at `path` (by `mkfifo`), or None where there is no `mkfifo`.
fn fifo(path: PathBuf) -> Option<PathBuf> {
    let ok = std::process::Command::new("mkfifo")
        .arg(&path)
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(path)
}

#[cfg(unix)]
#[test]
fn what_is_not_a_regular_file_is_refused_naming_its_path() {
    let d = temp_dir("hostile-not-regular");
    let zero = d.join("zero.trc");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&zero)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!(
            "{}: is a character device (such as /dev/zero), not a regular file",
            s(&zero)
        )),
        "{err}"
    );
    let folder = d.join("take.c3d");
    std::fs::create_dir_all(&folder).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&folder)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!(
            "{}: is a directory, not a regular file",
            s(&folder)
        )),
        "{err}"
    );
    let Some(pipe) = fifo(d.join("pipe.glb")) else {
        crate::util::note("what_is_not_a_regular_file: SKIPPED the FIFO cases (no mkfifo)");
        return;
    };
    // Opening a FIFO would wait for a writer: it must be refused without being opened.
    let (code, _, err) = facebake(&["inspect", s(&pipe)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!(
            "{}: is a FIFO (named pipe), not a regular file",
            s(&pipe)
        )),
        "{err}"
    );
    // As a recipe's mesh, and as the recipe itself.
    let demo = demo_mesh();
    let recipe = demo_recipe(&d, &[(demo.as_str(), s(&pipe))]);
    let text = std::fs::read_to_string(&recipe).unwrap();
    assert!(
        text.contains(s(&pipe)),
        "the demo recipe names its mesh: {text}"
    );
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("characters[0].mesh")
            && err.contains("is a FIFO (named pipe), not a regular file"),
        "{err}"
    );
    let pipe_recipe = fifo(d.join("pipe.yaml")).unwrap();
    let (code, _, err) = facebake(&["check", s(&pipe_recipe)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cannot read the recipe: is a FIFO (named pipe), not a regular file"),
        "{err}"
    );
}

/// A one-triangle glTF whose only buffer is at `uri`.
fn gltf_with_buffer(uri: &str) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":36,"uri":"{uri}"}}],"bufferViews":[{{"buffer":0,"byteLength":36}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"nodes":[{{"name":"Head","mesh":0}}],"scenes":[{{"nodes":[0]}}]}}"#
    )
}

#[test]
fn a_gltf_buffer_cannot_name_a_device_or_undecodable_escapes() {
    let d = temp_dir("hostile-buffer-uri");
    for (uri, want) in [
        (
            "file:///dev/zero",
            "buffers[0].uri: /dev/zero: is a character device (such as /dev/zero), not a regular file",
        ),
        (
            "%FF.bin",
            "buffers[0].uri: `%FF.bin`: its percent-escapes are not UTF-8",
        ),
        (
            "x%4.bin",
            "buffers[0].uri: `x%4.bin`: a `%` not followed by two hex digits",
        ),
        ("missing.bin", "buffers[0].uri: "),
    ] {
        let f = d.join("head.gltf");
        std::fs::write(&f, gltf_with_buffer(uri)).unwrap();
        let (code, _, err) = facebake(&["inspect", s(&f)]);
        assert_eq!(code, 1, "{uri}: {err}");
        assert!(err.contains(want), "{uri}: {err}");
        let recipe = demo_recipe(&d, &[(demo_mesh().as_str(), s(&f))]);
        let (code, _, err) = facebake(&["check", s(&recipe)]);
        assert_ne!(code, 101, "{uri}: check panicked: {err}");
        assert!(err.contains(want), "{uri}: check: {err}");
    }
    // A buffer beside the file still reads.
    std::fs::write(d.join("tri.bin"), [0u8; 36]).unwrap();
    let f = d.join("head.gltf");
    std::fs::write(&f, gltf_with_buffer("tri.bin")).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("3 vertices"), "{out}");
}

/// A one-triangle glTF (3 float positions, then 3 indices) whose indices accessor has
/// `index_type` and whose POSITION accessor has `position_type` (component types).
fn gltf_typed(index_type: u32, position_type: u32) -> String {
    let zeros = "A".repeat(64); // 48 zero bytes, base64
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":48,"uri":"data:application/octet-stream;base64,{zeros}"}}],"bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":12}}],"accessors":[{{"bufferView":0,"componentType":{position_type},"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}},{{"bufferView":1,"componentType":{index_type},"count":3,"type":"SCALAR"}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],"nodes":[{{"name":"Head","mesh":0}}],"scenes":[{{"nodes":[0]}}]}}"#
    )
}

#[test]
fn accessor_types_that_the_gltf_crate_cannot_read_are_errors_naming_the_place() {
    // Found by the gltf fuzz target: float indices reached `unreachable!()` in the gltf
    // crate's index reader.
    let d = temp_dir("hostile-accessor-types");
    for (name, text, want) in [
        (
            "float_indices.gltf",
            gltf_typed(5126, 5126),
            "meshes[0].primitives[0].indices: accessor 1 is Scalar of F32; it must be Scalar of U8 or U16 or U32",
        ),
        (
            "byte_positions.gltf",
            gltf_typed(5125, 5121),
            "meshes[0].primitives[0].attributes.POSITION: accessor 0 is Vec3 of U8; it must be Vec3 of F32",
        ),
    ] {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        let (code, _, err) = facebake(&["inspect", s(&f)]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        let recipe = demo_recipe(&d, &[(demo_mesh().as_str(), s(&f))]);
        for cmd in ["check", "bake"] {
            let (code, _, err) = facebake(&[cmd, s(&recipe)]);
            assert_ne!(code, 101, "{name}: {cmd} panicked: {err}");
            assert_ne!(code, 0, "{name}: {cmd}: {err}");
            assert!(err.contains(want), "{name}: {cmd}: {err}");
        }
    }
    // The same file with unsigned-int indices and float positions loads.
    let f = d.join("ok.gltf");
    std::fs::write(&f, gltf_typed(5125, 5126)).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("3 vertices, 1 triangles"), "{out}");
}

#[cfg(unix)]
#[test]
fn a_gltf_target_s_image_file_is_embedded_and_a_device_or_fifo_is_refused() {
    let d = temp_dir("hostile-image-uri");
    let png = crate::util::png_1x1();
    // A real image, its name percent-escaped, goes into the glb as it is.
    std::fs::write(d.join("skin tone.png"), &png).unwrap();
    let recipe = crate::util::textured_gltf_demo(&d, "skin%20tone.png");
    let out = d.join("out");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let (json, bin) = crate::util::glb_parts(&std::fs::read(out.join("demo_head.glb")).unwrap());
    let image = &json["images"][0];
    assert_eq!(image["mimeType"], "image/png", "{image}");
    let view = &json["bufferViews"][image["bufferView"].as_u64().unwrap() as usize];
    let at = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let len = view["byteLength"].as_u64().unwrap() as usize;
    assert_eq!(&bin[at..at + len], &png[..]);

    // A percent-escape cut inside a UTF-8 character made the image's embedding panic
    // (it sliced the string there): an error naming the image and its URI.
    let recipe = crate::util::textured_gltf_demo(&d, "%a\u{e9}.png");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&d.join("out-escape")), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("image 0: `%a\u{e9}.png`: a `%` not followed by two hex digits"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");

    // An image that is /dev/zero or a FIFO is refused before a byte of it is read, naming
    // its file and what it is.
    let zero = d.join("zero.png");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let mut cases = vec![("zero.png", "is a character device (such as /dev/zero)")];
    if fifo(d.join("pipe.png")).is_some() {
        cases.push(("pipe.png", "is a FIFO (named pipe)"));
    } else {
        crate::util::note("a_gltf_target_s_image_file…: SKIPPED the FIFO case (no mkfifo)");
    }
    for (uri, what) in cases {
        let recipe = crate::util::textured_gltf_demo(&d, uri);
        let out = d.join(format!("out-{uri}"));
        let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
        assert_ne!(code, 0, "{uri}");
        assert!(
            err.contains(&format!("{uri}: {what}, not a regular file")),
            "{uri}: {err}"
        );
        assert!(!out.join("demo_head.glb").exists(), "{uri}");
    }
}

//! One build action per character: `bake --character`, `facebake inputs`, a Ninja build
//! generated from it, and finished characters kept when another fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::util::{STABLE, facebake_in, fixtures, note, rig_character, temp_dir, write_rig};

/// Two characters with no input in common, every path relative to the recipe:
/// `dir/recipes/two.yaml`, the demo head in `dir/head/`, the rig in `dir/rig/`.
fn two_characters(dir: &Path) -> PathBuf {
    for sub in ["recipes", "head", "rig", "capture"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    for f in ["demo_head.glb", "demo_head.markers.yaml"] {
        std::fs::copy(fixtures().join(f), dir.join("head").join(f)).unwrap();
    }
    std::fs::copy(
        fixtures().join("demo_expressions.trc"),
        dir.join("capture/demo_expressions.trc"),
    )
    .unwrap();
    write_rig(&dir.join("rig"));
    let recipe = dir.join("recipes/two.yaml");
    std::fs::write(
        &recipe,
        format!(
            "version: 1
characters:
  - name: demo_head
    mesh: ../head/demo_head.glb
    node: Head
    marker_file: ../head/demo_head.markers.yaml
  - name: rig
    mesh: ../rig/rig.glb
    marker_file: ../rig/rig.markers.yaml
{}expressions:
  - name: basic
    file: ../capture/demo_expressions.trc
    up_axis: y
    neutral_frame: 0
    stable_markers: {STABLE}
    clips:
      - {{ name: anger, frames: [30, 99] }}
      - {{ name: surprise, frames: [380, 449] }}
output:
  dir: ../out
",
            rig_character()
        ),
    )
    .unwrap();
    recipe
}

fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn inputs_lists_every_file_of_each_character_relative_to_the_working_folder() {
    let dir = temp_dir("inputs-list");
    two_characters(&dir);
    let (code, out, err) = facebake_in(&dir, &["inputs", "recipes/two.yaml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["recipe"], "recipes/two.yaml");
    assert_eq!(j["out"], "out");
    assert_eq!(j["combined"], serde_json::Value::Null);
    let chars = j["characters"].as_array().unwrap();
    assert_eq!(chars.len(), 2);
    assert_eq!(chars[0]["name"], "demo_head");
    assert_eq!(
        strings(&chars[0]["inputs"]),
        [
            "recipes/two.yaml",
            "head/demo_head.glb",
            "head/demo_head.markers.yaml",
            "capture/demo_expressions.trc"
        ]
    );
    assert_eq!(
        strings(&chars[0]["outputs"]),
        ["out/demo_head.glb", "out/demo_head.lock"]
    );
    assert_eq!(chars[1]["name"], "rig");
    assert_eq!(
        strings(&chars[1]["inputs"]),
        [
            "recipes/two.yaml",
            "rig/rig.glb",
            "rig/rig.markers.yaml",
            "capture/demo_expressions.trc"
        ]
    );
    // Every input exists; nothing was written.
    for c in chars {
        for p in strings(&c["inputs"]) {
            assert!(dir.join(&p).is_file(), "{p}");
        }
    }
    assert!(!dir.join("out").exists());

    // One character, as text; a .gltf output with the viewer page lists all its files.
    let (code, out, err) = facebake_in(
        &dir,
        &[
            "inputs",
            "recipes/two.yaml",
            "--character",
            "rig",
            "--out",
            "o",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out,
        "rig:\n  input recipes/two.yaml\n  input rig/rig.glb\n  input rig/rig.markers.yaml\n  input capture/demo_expressions.trc\n  output o/rig.glb\n  output o/rig.lock\n"
    );
    let text = std::fs::read_to_string(dir.join("recipes/two.yaml")).unwrap();
    std::fs::write(
        dir.join("recipes/gltf.yaml"),
        text.replace(
            "  dir: ../out\n",
            "  dir: ../out\n  format: gltf\n  viewer: true\n",
        ),
    )
    .unwrap();
    let (code, out, err) = facebake_in(
        &dir.join("recipes"),
        &["inputs", "gltf.yaml", "--character", "demo_head", "--json"],
    );
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        strings(&j["characters"][0]["inputs"])[1],
        "../head/demo_head.glb"
    );
    assert_eq!(
        strings(&j["characters"][0]["outputs"]),
        [
            "../out/demo_head.bin",
            "../out/demo_head.gltf",
            "../out/demo_head.html",
            "../out/demo_head.lock"
        ]
    );

    // An unknown name is refused, with the recipe's characters listed (bake and verify
    // alike).
    for cmd in ["inputs", "bake", "verify"] {
        let (code, _, err) = facebake_in(&dir, &[cmd, "recipes/two.yaml", "--character", "rigg"]);
        assert_eq!(code, 2, "{cmd}: {err}");
        assert!(
            err.contains(
                "has no character `rigg`; did you mean `rig`?; its characters: demo_head, rig"
            ),
            "{cmd}: {err}"
        );
    }
    assert!(!dir.join("out").exists());
}

#[test]
fn a_character_baked_alone_from_any_folder_has_the_bytes_of_the_whole_bake() {
    let dir = temp_dir("character-alone");
    let recipe = two_characters(&dir);
    let (code, out, err) = facebake_in(&dir, &["bake", "recipes/two.yaml"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("2 baked, 0 up to date"), "{out}");
    // Each character on its own, into another folder, from two other working folders
    // (one with relative paths, one with absolute ones).
    let (code, out, err) = facebake_in(
        &dir.join("recipes"),
        &[
            "bake",
            "two.yaml",
            "--character",
            "rig",
            "--out",
            "../apart",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1 baked, 0 up to date"), "{out}");
    assert!(
        !dir.join("apart/demo_head.glb").exists(),
        "only rig is baked"
    );
    let apart = dir.join("apart");
    let (code, _, err) = facebake_in(
        Path::new("/"),
        &[
            "bake",
            recipe.to_str().unwrap(),
            "--character",
            "demo_head",
            "--out",
            apart.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{err}");
    for f in ["demo_head.glb", "demo_head.lock", "rig.glb", "rig.lock"] {
        let whole = std::fs::read(dir.join("out").join(f)).unwrap();
        let alone = std::fs::read(apart.join(f)).unwrap();
        assert!(whole == alone, "{f}: baked alone, its bytes differ");
    }
    // Both together by name, up to date now.
    let (code, out, _) = facebake_in(
        &dir,
        &[
            "bake",
            "recipes/two.yaml",
            "--out",
            "apart",
            "--character",
            "rig",
            "--character",
            "demo_head",
        ],
    );
    assert_eq!(code, 0);
    assert!(out.contains("0 baked, 2 up to date"), "{out}");
    let (code, out, _) = facebake_in(
        &dir,
        &[
            "verify",
            "recipes/two.yaml",
            "--out",
            "apart",
            "--character",
            "rig",
        ],
    );
    assert_eq!((code, out.as_str()), (0, "ok rig\n"));
}

#[test]
fn a_failing_character_leaves_the_others_written_and_a_rerun_bakes_only_it() {
    let dir = temp_dir("character-fails");
    two_characters(&dir);
    let good_rig = std::fs::read(dir.join("rig/rig.glb")).unwrap();
    std::fs::write(dir.join("rig/rig.glb"), b"glTF broken").unwrap();
    let (code, out, err) = facebake_in(
        &dir,
        &["bake", "recipes/two.yaml", "--report", "report.json"],
    );
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains("\nrig: failed: rig/rig.glb"), "{out}");
    assert!(out.contains("1 baked, 0 up to date, 1 failed, "), "{out}");
    assert!(
        err.contains("error: rig/rig.glb") && err.contains("error: 1 of 2 characters failed (rig)"),
        "{err}"
    );
    // The other one is written, with its lock; the failed one has neither.
    assert!(dir.join("out/demo_head.glb").is_file());
    assert!(dir.join("out/demo_head.lock").is_file());
    assert!(!dir.join("out/rig.glb").exists() && !dir.join("out/rig.lock").exists());
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(rep["characters"][0]["status"], "baked");
    assert_eq!(rep["characters"][1]["status"], "failed");
    assert!(
        rep["characters"][1]["error"]
            .as_str()
            .unwrap()
            .starts_with("rig/rig.glb"),
        "{rep}"
    );
    let (code, out, _) = facebake_in(&dir, &["verify", "recipes/two.yaml"]);
    assert_eq!(code, 1);
    assert!(
        out.starts_with("ok demo_head\nstale rig: not baked (no lock file"),
        "{out}"
    );
    let head = std::fs::read(dir.join("out/demo_head.glb")).unwrap();

    // Fixed, the rerun bakes only the rig.
    std::fs::write(dir.join("rig/rig.glb"), &good_rig).unwrap();
    let (code, out, err) = facebake_in(&dir, &["bake", "recipes/two.yaml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let rep: serde_json::Value = serde_json::from_str(&out).unwrap();
    let status: Vec<(&str, &str)> = rep["characters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["name"].as_str().unwrap(), c["status"].as_str().unwrap()))
        .collect();
    assert_eq!(status, [("demo_head", "up to date"), ("rig", "baked")]);
    assert_eq!(std::fs::read(dir.join("out/demo_head.glb")).unwrap(), head);
    assert_eq!(facebake_in(&dir, &["verify", "recipes/two.yaml"]).0, 0);

    // Both broken: nothing else was baked, so the error is the bake's, as for one
    // character (the capture is read for both; each names it once).
    std::fs::write(
        dir.join("capture/demo_expressions.trc"),
        "PathFileType\t4\nnonsense\n",
    )
    .unwrap();
    let (code, out, err) = facebake_in(&dir, &["bake", "recipes/two.yaml"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(
        out.matches(": failed: capture/demo_expressions.trc")
            .count(),
        2,
        "{out}"
    );
    assert_eq!(err.matches("demo_expressions.trc").count(), 2, "{err}");
}

/// A Ninja file with one build edge per character, from `facebake inputs --json` (paths
/// relative to the folder ninja runs in).
fn ninja_file(inputs_json: &str) -> String {
    let esc = |p: &str| p.replace('$', "$$").replace(' ', "$ ").replace(':', "$:");
    let j: serde_json::Value = serde_json::from_str(inputs_json).unwrap();
    let mut s = format!(
        "rule bake\n  command = {} bake {} --out {} --character $name --quiet\n  description = bake $name\n  restat = 1\n\n",
        env!("CARGO_BIN_EXE_facebake"),
        j["recipe"].as_str().unwrap(),
        j["out"].as_str().unwrap()
    );
    for c in j["characters"].as_array().unwrap() {
        let list = |key: &str| {
            strings(&c[key])
                .iter()
                .map(|p| esc(p))
                .collect::<Vec<_>>()
                .join(" ")
        };
        s += &format!(
            "build {}: bake {}\n  name = {}\n\n",
            list("outputs"),
            list("inputs"),
            c["name"].as_str().unwrap()
        );
    }
    s
}

/// Runs ninja in `dir`; returns the characters it baked (its `bake NAME` status lines).
fn ninja(dir: &Path) -> Vec<String> {
    let out = Command::new("ninja")
        .current_dir(dir)
        .env("NINJA_STATUS", "")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut baked: Vec<String> = text
        .lines()
        .filter_map(|l| l.strip_prefix("bake ").map(str::to_string))
        .collect();
    baked.sort();
    baked
}

fn mtime(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn ninja_from_inputs_rebakes_only_the_character_whose_input_changed() {
    if Command::new("ninja").arg("--version").output().is_err() {
        if std::env::var("FACEBAKE_REQUIRE_CLIENTS").is_ok_and(|v| v == "1") {
            panic!(
                "ninja: FACEBAKE_REQUIRE_CLIENTS=1 but ninja is not installed (bash tests/clients/setup.sh ninja)"
            );
        }
        note(
            "SKIPPED ninja from facebake inputs: ninja is not installed (bash tests/clients/setup.sh ninja)",
        );
        return;
    }
    let dir = temp_dir("ninja");
    two_characters(&dir);
    let (code, json, err) = facebake_in(&dir, &["inputs", "recipes/two.yaml", "--json"]);
    assert_eq!(code, 0, "{err}");
    std::fs::write(dir.join("build.ninja"), ninja_file(&json)).unwrap();
    assert_eq!(ninja(&dir), ["demo_head", "rig"]);
    assert_eq!(
        ninja(&dir),
        Vec::<String>::new(),
        "a second run has nothing to do"
    );

    let (head, rig) = (dir.join("out/demo_head.glb"), dir.join("out/rig.glb"));
    let (head_t, rig_t) = (mtime(&head), mtime(&rig));
    let rig_bytes = std::fs::read(&rig).unwrap();
    // An edit to the rig's marker map (a comment: same map, new content) rebakes the rig
    // alone, to the same bytes.
    std::thread::sleep(std::time::Duration::from_millis(20));
    let map = dir.join("rig/rig.markers.yaml");
    let text = std::fs::read_to_string(&map).unwrap();
    std::fs::write(&map, text + "# edited\n").unwrap();
    assert_eq!(ninja(&dir), ["rig"]);
    assert_eq!(mtime(&head), head_t, "demo_head was not rewritten");
    assert_ne!(mtime(&rig), rig_t, "rig was rewritten");
    assert_eq!(std::fs::read(&rig).unwrap(), rig_bytes);
    assert_eq!(ninja(&dir), Vec::<String>::new());

    // A touch with no new content runs the head's action, which finds it up to date and
    // writes nothing (`restat`); the next run has nothing to do.
    let mesh = std::fs::File::options()
        .write(true)
        .open(dir.join("head/demo_head.glb"))
        .unwrap();
    mesh.set_modified(std::time::SystemTime::now()).unwrap();
    drop(mesh);
    assert_eq!(ninja(&dir), ["demo_head"]);
    assert_eq!(mtime(&head), head_t);
    assert_eq!(ninja(&dir), Vec::<String>::new());
}

#[test]
fn a_gltf_targets_percent_escaped_buffer_is_listed_as_the_file_it_names_and_bakes() {
    // The lock and `inputs` resolve a .gltf's buffer URIs as its reader does: before, the
    // escaped name was taken as the file name, so hashing it failed and the bake stopped.
    let dir = temp_dir("inputs-escaped");
    two_characters(&dir);
    let mesh = dir.join("head/demo head.gltf");
    let doc = facebake::tools::fixtures::head_document(
        facebake::tools::fixtures::HEAD_NU,
        facebake::tools::fixtures::HEAD_NV,
    );
    facebake::export::write::write_gltf(&mesh, &doc).unwrap();
    // The writer escapes the buffer's name as a URI.
    let text = std::fs::read_to_string(&mesh).unwrap();
    assert!(text.contains("\"demo%20head.bin\""), "{text}");
    let recipe = dir.join("recipes/two.yaml");
    let text = std::fs::read_to_string(&recipe).unwrap();
    std::fs::write(
        &recipe,
        text.replace(
            "mesh: ../head/demo_head.glb",
            "mesh: ../head/demo head.gltf",
        ),
    )
    .unwrap();
    let (code, out, err) = facebake_in(
        &dir,
        &[
            "inputs",
            "recipes/two.yaml",
            "--character",
            "demo_head",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        strings(&j["characters"][0]["inputs"])[1..3],
        ["head/demo head.gltf", "head/demo head.bin"]
    );
    let (code, _, err) = facebake_in(
        &dir,
        &["bake", "recipes/two.yaml", "--character", "demo_head", "-q"],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        facebake_in(
            &dir,
            &["verify", "recipes/two.yaml", "--character", "demo_head"]
        )
        .0,
        0
    );
}

//! `output.combined`: every character of a recipe in one file. The cast: the demo head,
//! the demo head again under another name (same node and mesh names, one more clip) and
//! the generated rig (several meshes and primitives, node transforms, rigid parts).

use std::path::{Path, PathBuf};

use facebake::export::{self};
use facebake::pipeline::recipe::plan;
use serde_json::Value;

use crate::util::temp_dir;
use crate::util::{VARIANTS, cast_recipe, facebake, s};

/// A document read back: its JSON and its one buffer.
struct Read {
    json: Value,
    bin: Vec<u8>,
}

/// Reads a .glb, or a .gltf and its .bin.
fn read(path: &Path) -> Read {
    let bytes = std::fs::read(path).unwrap();
    if path.extension().is_some_and(|e| e == "gltf") {
        let json: Value = serde_json::from_slice(&bytes).unwrap();
        let bin = std::fs::read(path.with_file_name(json["buffers"][0]["uri"].as_str().unwrap()))
            .unwrap();
        Read { json, bin }
    } else {
        let g = gltf::Gltf::from_slice_without_validation(&bytes).unwrap();
        let json = serde_json::from_slice(&bytes[20..20 + u32_at(&bytes, 12)]).unwrap();
        Read {
            json,
            bin: g.blob.clone().unwrap_or_default(),
        }
    }
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize
}

/// The elements of accessor `i` as f64 (dense or sparse; FLOAT, SHORT, BYTE; SCALAR,
/// VEC3, VEC4), read with the gltf crate.
fn values(r: &Read, i: usize) -> Vec<f64> {
    use gltf::accessor::{DataType as D, Dimensions as N, Iter};
    let root: gltf::json::Root = serde_json::from_value(r.json.clone()).unwrap();
    let doc = gltf::Document::from_json_without_validation(root);
    let a = doc.accessors().nth(i).unwrap();
    let get = |_: gltf::Buffer| Some(r.bin.as_slice());
    macro_rules! vecs {
        ($t:ty, $n:literal) => {
            Iter::<[$t; $n]>::new(a.clone(), get)
                .unwrap()
                .flat_map(|v| v.map(f64::from))
                .collect()
        };
    }
    match (a.data_type(), a.dimensions()) {
        (D::F32, N::Scalar) => Iter::<f32>::new(a.clone(), get)
            .unwrap()
            .map(f64::from)
            .collect(),
        (D::F32, N::Vec3) => vecs!(f32, 3),
        (D::F32, N::Vec4) => vecs!(f32, 4),
        (D::I16, N::Vec3) => vecs!(i16, 3),
        (D::I8, N::Vec3) => vecs!(i8, 3),
        t => panic!("accessor {i}: unexpected {t:?}"),
    }
}

/// Bakes `recipe` into `out` on a pool of `threads` threads.
fn bake_with(recipe: &Path, out: &Path, threads: usize) -> facebake::pipeline::report::BakeReport {
    let plan = plan::load(recipe, Some(out)).unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| facebake::pipeline::bake::bake(&plan))
        .unwrap()
}

fn len(json: &Value, key: &str) -> usize {
    json[key].as_array().map_or(0, Vec::len)
}

#[test]
fn combined_file_holds_each_characters_bake_unchanged() {
    for (name, output) in VARIANTS {
        let dir = temp_dir(&format!("combined-{name}"));
        // Each character's document as its own file would have it.
        let apart =
            plan::load(&cast_recipe(&dir, output, false), Some(&dir.join("apart"))).unwrap();
        let docs: Vec<export::Document> = facebake::pipeline::bake::bake_in_memory(&apart)
            .unwrap()
            .into_iter()
            .map(|b| b.document)
            .collect();
        let recipe = cast_recipe(&dir, output, true);
        let rep = bake_with(&recipe, &dir.join("out2"), 2);
        let c = rep
            .combined
            .as_ref()
            .expect("the report names the combined file");
        assert_eq!(c.characters, ["demo_head", "twin", "rig"]);
        let file = PathBuf::from(&c.output);
        assert_eq!(
            file.file_name().unwrap(),
            if name == "glb" {
                "cast.glb"
            } else {
                "cast.gltf"
            }
        );
        for ch in &rep.characters {
            assert_eq!(ch.output, c.output, "{}", ch.name);
            assert_eq!(ch.status, "baked");
        }
        assert!(!dir.join("out2/demo_head.glb").exists());
        // --jobs 1 and 2: the same bytes.
        let one = bake_with(&recipe, &dir.join("out1"), 1);
        for f in ["cast.glb", "cast.gltf", "cast.bin"] {
            let (a, b) = (dir.join("out1").join(f), dir.join("out2").join(f));
            assert_eq!(a.exists(), b.exists());
            if a.exists() {
                assert!(
                    std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
                    "{name}: {f} differs between 1 and 2 threads"
                );
            }
        }
        assert_eq!(one.combined.unwrap().output_bytes, c.output_bytes);

        let all = read(&file);
        let j = &all.json;
        // One scene of one root per character, named after it.
        let roots = j["scenes"][0]["nodes"].as_array().unwrap();
        assert_eq!(roots.len(), 3);
        let names: Vec<&str> = j["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|n| n["name"].as_str())
            .collect();
        for (r, want) in roots.iter().zip(["demo_head", "twin", "rig"]) {
            assert_eq!(j["nodes"][r.as_u64().unwrap() as usize]["name"], want);
        }
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "node names repeat: {names:?}");
        assert!(names.contains(&"demo_head_Head") && names.contains(&"twin_Head"));

        let (mut nodes, mut meshes) = (0, 0);
        for ((character, doc), ch) in ["demo_head", "twin", "rig"]
            .iter()
            .zip(&docs)
            .zip(&rep.characters)
        {
            let own = Read {
                json: doc.json.clone(),
                bin: doc.bin.to_vec(),
            };
            for m in 0..len(&own.json, "meshes") {
                let (a, b) = (&own.json["meshes"][m], &j["meshes"][meshes + m]);
                assert_eq!(
                    b["name"].as_str().unwrap(),
                    format!("{character}_{}", a["name"].as_str().unwrap())
                );
                assert_eq!(a["extras"], b["extras"], "{character}: targetNames");
                assert_eq!(a["weights"], b["weights"]);
                for (pa, pb) in a["primitives"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(b["primitives"].as_array().unwrap())
                {
                    let acc = |v: &Value| v.as_u64().unwrap() as usize;
                    assert_eq!(
                        values(&own, acc(&pa["attributes"]["POSITION"])),
                        values(&all, acc(&pb["attributes"]["POSITION"]))
                    );
                    let (ta, tb) = (
                        pa["targets"].as_array().unwrap(),
                        pb["targets"].as_array().unwrap(),
                    );
                    assert_eq!(ta.len(), tb.len());
                    for (x, y) in ta.iter().zip(tb) {
                        assert_eq!(
                            x.as_object().unwrap().keys().collect::<Vec<_>>(),
                            y.as_object().unwrap().keys().collect::<Vec<_>>()
                        );
                        for (k, v) in x.as_object().unwrap() {
                            assert!(
                                values(&own, acc(v)) == values(&all, acc(&y[k])),
                                "{name}: {character}: mesh {m}: target {k} deltas differ"
                            );
                        }
                    }
                }
            }
            // Nodes keep their transforms; each animation's channels are in the one of
            // that name, on the moved node, with the same keys.
            for n in 0..len(&own.json, "nodes") {
                for k in ["translation", "rotation", "scale", "matrix"] {
                    assert_eq!(own.json["nodes"][n][k], j["nodes"][nodes + n][k]);
                }
            }
            assert_eq!(len(&own.json, "animations"), ch.clips.len());
            for a in own.json["animations"].as_array().unwrap() {
                let b = j["animations"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|b| b["name"] == a["name"])
                    .unwrap_or_else(|| panic!("{character}: no animation {}", a["name"]));
                for ca in a["channels"].as_array().unwrap() {
                    let node = ca["target"]["node"].as_u64().unwrap() as usize + nodes;
                    let cb = b["channels"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .find(|c| {
                            c["target"]["node"] == node
                                && c["target"]["path"] == ca["target"]["path"]
                        })
                        .unwrap_or_else(|| panic!("{character}: {} lacks {ca}", b["name"]));
                    let sa = &a["samplers"][ca["sampler"].as_u64().unwrap() as usize];
                    let sb = &b["samplers"][cb["sampler"].as_u64().unwrap() as usize];
                    for key in ["input", "output"] {
                        assert_eq!(
                            values(&own, sa[key].as_u64().unwrap() as usize),
                            values(&all, sb[key].as_u64().unwrap() as usize),
                            "{character}: {} {key}",
                            a["name"]
                        );
                    }
                }
            }
            nodes += len(&own.json, "nodes");
            meshes += len(&own.json, "meshes");
        }
        assert_eq!(len(j, "nodes"), nodes + 3);
        assert_eq!(len(j, "meshes"), meshes);
        // anger and surprise are everyone's, happiness only the twin's.
        let anims: Vec<(&str, usize)> = j["animations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| {
                (
                    a["name"].as_str().unwrap(),
                    a["channels"].as_array().unwrap().len(),
                )
            })
            .collect();
        let per = |ch: usize| len(&docs[ch].json["animations"][0], "channels");
        assert_eq!(
            anims,
            [
                ("anger", per(0) + per(1) + per(2)),
                ("surprise", per(0) + per(1) + per(2)),
                ("happiness", per(1)),
            ]
        );
        if name == "gltf_quantized" {
            assert_eq!(
                j["extensionsRequired"],
                serde_json::json!(["KHR_mesh_quantization"])
            );
            assert!(names.contains(&"twin_Head_quantized"), "{names:?}");
        }
    }
}

#[test]
fn verify_and_rebake_follow_the_combined_file() {
    let dir = temp_dir("combined-verify");
    let recipe = cast_recipe(&dir, VARIANTS[0].1, true);
    let out = dir.join("out");
    let depfile = dir.join("cast.d");
    let (code, stdout, err) = facebake(&[
        "bake",
        s(&recipe),
        "--out",
        s(&out),
        "--depfile",
        s(&depfile),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("combined: ") && stdout.contains("cast.glb"),
        "{stdout}"
    );
    // One rule for the one file, with every character's inputs.
    let d = std::fs::read_to_string(&depfile).unwrap();
    assert_eq!(d.lines().count(), 1, "{d}");
    assert!(d.contains("demo_head.glb") && d.contains("rig.glb"), "{d}");
    let lock: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("twin.lock")).unwrap()).unwrap();
    assert_eq!(lock["outputs"][0]["path"], "cast.glb");
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(
        (code, stdout.as_str()),
        (0, "ok demo_head\nok twin\nok rig\n")
    );
    let (_, stdout, _) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(stdout.matches(": up to date").count(), 3, "{stdout}");

    // Edit one byte of the file: every character is stale; a bake repairs it.
    let glb = out.join("cast.glb");
    let first = std::fs::read(&glb).unwrap();
    let mut edited = first.clone();
    let last = edited.len() - 1;
    edited[last] ^= 1;
    std::fs::write(&glb, &edited).unwrap();
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 1);
    assert_eq!(
        stdout.matches("output missing or edited").count(),
        3,
        "{stdout}"
    );
    assert!(stdout.contains("cast.glb"), "{stdout}");
    let (code, stdout, _) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 0);
    assert!(stdout.contains("3 baked, 0 up to date"), "{stdout}");
    assert!(std::fs::read(&glb).unwrap() == first);
    assert_eq!(facebake(&["verify", s(&recipe), "--out", s(&out)]).0, 0);

    // A shard cannot bake part of one file.
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "--shard", "1/2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("output.combined"), "{err}");
}

#[test]
fn combined_names_that_are_not_file_names_or_clash_are_refused() {
    let dir = temp_dir("combined-names");
    let recipe = cast_recipe(&dir, VARIANTS[0].1, true);
    let text = std::fs::read_to_string(&recipe).unwrap();
    for (bad, why) in [
        ("sub/cast", "cannot be used as a file name"),
        (".cast", "cannot be used as a file name"),
        ("rig", "would overwrite the input"),
    ] {
        std::fs::write(
            &recipe,
            text.replace("combined: cast", &format!("combined: {bad}")),
        )
        .unwrap();
        let out = if bad == "rig" {
            dir.clone()
        } else {
            dir.join("out")
        };
        let err = plan::load(&recipe, Some(&out)).unwrap_err();
        assert!(err.is_usage(), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("output.combined") && msg.contains(why),
            "{bad}: {msg}"
        );
    }
}

#[test]
fn a_failing_character_leaves_the_combined_file_as_it_was() {
    let dir = temp_dir("combined-fail");
    let recipe = cast_recipe(&dir, VARIANTS[0].1, true);
    let out = dir.join("out");
    assert_eq!(facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]).0, 0);
    let glb = out.join("cast.glb");
    let (first, lock) = (
        std::fs::read(&glb).unwrap(),
        std::fs::read(out.join("demo_head.lock")).unwrap(),
    );
    // The twin's node no longer exists: its bake fails, nothing is written for anyone.
    let text = std::fs::read_to_string(&recipe).unwrap();
    let at = text.find("name: twin").unwrap();
    let broken = format!(
        "{}{}",
        &text[..at],
        text[at..].replacen("node: Head", "node: NoSuchNode", 1)
    );
    std::fs::write(&recipe, broken).unwrap();
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_ne!(code, 0, "the bake of a missing node succeeded");
    assert!(err.contains("NoSuchNode"), "{err}");
    assert!(std::fs::read(&glb).unwrap() == first, "cast.glb changed");
    assert_eq!(std::fs::read(out.join("demo_head.lock")).unwrap(), lock);
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp-")), "{names:?}");
}

//! Real glTF clients on files the tests bake: the Khronos glTF-Validator (0 errors, 0
//! warnings), three.js GLTFLoader (target names, clips, evaluated positions) and Blender's
//! importer (shape keys, actions and their frame ranges).

use std::path::PathBuf;

use facebake::tools::fixtures;

use crate::util::demo_recipe;
use crate::util::{self, Clients, clients, temp_dir};

/// Bakes the demo in several variants (and the real-data recipes when present); returns
/// every file written.
fn baked_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let variants: [(&str, &[(&str, &str)]); 8] = [
        ("keyshapes", &[]),
        (
            "frames",
            &[
                ("targets: keyshapes", "targets: frames"),
                ("[30, 99]", "[40, 45]"),
            ],
        ),
        ("rbf", &[("method: laplacian", "method: rbf")]),
        ("gltf", &[("format: glb", "format: gltf")]),
        ("head_motion", HEAD_MOTION),
        ("basis", &[("targets: keyshapes", "targets: basis")]),
        ("quantized", crate::util::QUANTIZE),
        (
            "quantized_frames",
            &[
                ("animations: true ", "animations: true\n  quantize: true "),
                ("targets: keyshapes", "targets: frames"),
                ("[30, 99]", "[40, 45]"),
            ],
        ),
    ];
    for (name, edits) in variants {
        let sub = dir.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let recipe = demo_recipe(&sub, edits);
        let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&sub.join("out"))).unwrap();
        let rep = facebake::pipeline::bake::bake(&plan).unwrap();
        files.extend(rep.characters.iter().map(|c| PathBuf::from(&c.output)));
    }
    if util::shared_data("clients: real-data files").is_some() {
        for name in ["jaw_lee_perry_smith", "jaw_suzanne", "jaw_suzanne_lowpoly"] {
            let rep = crate::util::bake_real(name, &dir.join(name));
            files.push(PathBuf::from(&rep.characters[0].output));
        }
    }
    files
}

/// The demo recipe with the head motion written as node channels.
const HEAD_MOTION: &[(&str, &str)] = &[(
    "animations: true ",
    "animations: true\n  head_motion: true ",
)];

#[test]
fn three_plays_the_head_motion_on_the_head_node() {
    let Some(c) = clients("three") else { return };
    let dir = temp_dir("clients-three-head");
    let recipe = demo_recipe(&dir, HEAD_MOTION);
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let file = PathBuf::from(&rep.characters[0].output);
    let j = c.three(&file, &[]);
    for (clip, ours) in j["clips"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&rep.characters[0].clips)
    {
        assert_eq!(clip["valid"], true, "{clip}");
        let tracks: Vec<(&str, u64)> = clip["tracks"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| (t["name"].as_str().unwrap(), t["times"].as_u64().unwrap()))
            .collect();
        let frames = ours.frames as u64;
        assert!(tracks.contains(&("Head.position", frames)), "{tracks:?}");
        assert!(tracks.contains(&("Head.quaternion", frames)), "{tracks:?}");
    }
    assert!(
        j["messages"].as_array().unwrap().is_empty(),
        "{}",
        j["messages"]
    );
}

/// The first primitive's positions and morph-target POSITION deltas, read with the gltf crate.
fn base_and_targets(file: &std::path::Path) -> (Vec<[f32; 3]>, Vec<Vec<[f32; 3]>>) {
    let m = util::read_morphs(&std::fs::read(file).unwrap());
    (m.base, m.targets)
}

/// The mesh object of a blender_inspect.py answer.
fn mesh_object(j: &serde_json::Value) -> &serde_json::Value {
    j["objects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["type"] == "MESH")
        .unwrap_or_else(|| panic!("no mesh object: {j}"))
}

/// The largest distance between `scale` × `got` (JSON positions) and `want`.
fn farthest(got: &serde_json::Value, scale: f64, want: &[[f64; 3]]) -> f64 {
    let got = got.as_array().unwrap();
    assert_eq!(got.len(), want.len());
    got.iter()
        .zip(want)
        .map(|(g, w)| {
            (0..3)
                .map(|i| (g[i].as_f64().unwrap() * scale - w[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// A JSON array of numbers.
fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_f64().unwrap())
        .collect()
}

/// A Blender mesh object has Basis and the demo's expressions as shape keys, in order.
fn assert_demo_shape_keys(obj: &serde_json::Value) {
    let keys = util::strs(&obj["shape_keys"]);
    let mut want = vec!["Basis"];
    want.extend(fixtures::EXPRESSIONS);
    assert_eq!(keys, want);
}

/// Bakes the demo recipe into a fresh folder: the report and the file written.
fn bake_demo(name: &str) -> (facebake::pipeline::report::BakeReport, PathBuf) {
    let dir = temp_dir(name);
    let recipe = demo_recipe(&dir, &[]);
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir)).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let file = PathBuf::from(&rep.characters[0].output);
    (rep, file)
}

#[test]
fn validator_reports_no_errors_and_no_warnings() {
    let Some(c) = clients("validator") else {
        return;
    };
    let dir = temp_dir("clients-validate");
    let files = baked_files(&dir);
    assert!(files.len() >= 8);
    for r in c.validate(&files) {
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
}

#[test]
fn three_sees_names_clips_and_our_blend() {
    let Some(c) = clients("three") else { return };
    let (rep, file) = bake_demo("clients-three");
    let j = c.three(&file, &[]);
    let mesh = &j["meshes"][0];
    for (k, name) in fixtures::EXPRESSIONS.iter().enumerate() {
        assert_eq!(mesh["morphTargetDictionary"][name], k, "{j}");
    }
    let clips: Vec<&str> = j["clips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(clips, fixtures::EXPRESSIONS);
    for (clip, ours) in j["clips"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&rep.characters[0].clips)
    {
        assert_eq!(clip["valid"], true);
        assert_eq!(clip["tracks"][0]["times"], ours.keys);
        assert_eq!(clip["tracks"][0]["valuesPerKey"], 6);
    }
    assert!(
        j["messages"].as_array().unwrap().is_empty(),
        "three printed: {}",
        j["messages"]
    );

    // At the surprise apex, three's morphed mesh equals base + Σ w_k Δ_k from our file.
    let surprise = &rep.characters[0].clips[5];
    let t = (surprise.apex_frame - 380) as f64 / 60.0;
    let s = c.three(&file, &["--time", &format!("{t}"), "--clip", "surprise"]);
    let sample = &s["meshes"][0]["sample"];
    let weights = numbers(&sample["weights"]);
    assert!(weights[5] > 0.9, "surprise weight at its apex: {weights:?}");
    let (base, targets) = base_and_targets(&file);
    let got = sample["positions"].as_array().unwrap();
    assert_eq!(got.len(), base.len());
    let mut worst: f64 = 0.0;
    for (i, g) in got.iter().enumerate() {
        for comp in 0..3 {
            let ours = base[i][comp] as f64
                + (0..6)
                    .map(|k| weights[k] * targets[k][i][comp] as f64)
                    .sum::<f64>();
            worst = worst.max((g[comp].as_f64().unwrap() - ours).abs());
        }
    }
    assert!(
        worst < 1e-6,
        "three's morphed mesh differs from ours by {worst} m"
    );
}

#[test]
fn blender_gets_shape_keys_and_actions() {
    let Some(c) = clients("blender") else { return };
    let (_, file) = bake_demo("clients-blender");
    let j = c.blender(&file, &[]);
    let obj = mesh_object(&j);
    assert_demo_shape_keys(obj);
    let actions = j["actions"].as_array().unwrap();
    assert_eq!(actions.len(), 6, "{j}");
    for a in actions {
        assert!(
            fixtures::EXPRESSIONS.contains(&a["name"].as_str().unwrap()),
            "{a}"
        );
        // 70 frames at 60 Hz, imported at 24 fps: frames 0 .. 69/60*24 = 27.6.
        let r = a["frame_range"].as_array().unwrap();
        assert!(
            (r[0].as_f64().unwrap()).abs() < 1e-6 && (r[1].as_f64().unwrap() - 27.6).abs() < 1e-3,
            "{a}"
        );
    }
}

#[test]
fn real_data_bakes_import_in_three_and_blender() {
    let Some(c) = clients("real data in three/blender") else {
        return;
    };
    if util::shared_data("real data in three/blender").is_none() {
        return;
    }
    let dir = temp_dir("clients-real");
    for name in ["jaw_lee_perry_smith", "jaw_suzanne", "jaw_suzanne_lowpoly"] {
        let rep = crate::util::bake_real(name, &dir.join(name));
        let ch = &rep.characters[0];
        let file = PathBuf::from(&ch.output);
        let j = c.three(&file, &[]);
        let dict = &j["meshes"][0]["morphTargetDictionary"];
        for (k, t) in ch.target_names.iter().enumerate() {
            assert_eq!(dict[t], k, "{name}: {j}");
        }
        let clips: Vec<&str> = j["clips"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap())
            .collect();
        assert_eq!(clips.len(), ch.clips.len(), "{name}");
        let b = c.blender(&file, &[]);
        let obj = mesh_object(&b);
        assert_eq!(
            obj["shape_keys"].as_array().unwrap().len(),
            ch.targets + 1,
            "{name}: {b}"
        );
        for clip in &ch.clips {
            let a = b["actions"]
                .as_array()
                .unwrap()
                .iter()
                .find(|a| a["name"] == clip.name.as_str())
                .unwrap_or_else(|| panic!("{name}: no action {}: {b}", clip.name));
            // frames at 60 Hz from the clip's first frame, imported at 24 fps
            let last = (clip.frames - 1) as f64 / clip.rate_hz * 24.0;
            let r = a["frame_range"].as_array().unwrap();
            assert!(
                (r[1].as_f64().unwrap() - last).abs() < 1e-3,
                "{name}: {a} vs {last}"
            );
        }
    }
}

#[test]
fn frames_mode_plays_our_solved_frames_in_three_and_blender() {
    // In `targets: frames` every key switches to its own target, so at a key's time both
    // clients must show exactly base + that frame's solved displacement (as written, f32).
    let Some(c) = clients("frames in three/blender") else {
        return;
    };
    let dir = temp_dir("clients-frames");
    let recipe = demo_recipe(
        &dir,
        &[
            ("targets: keyshapes", "targets: frames"),
            ("[380, 449], apex: auto", "[395, 404]"),
        ],
    );
    let text: String = std::fs::read_to_string(&recipe)
        .unwrap()
        .lines()
        .filter(|l| {
            !["anger", "disgust", "fear", "happiness", "sadness"]
                .iter()
                .any(|n| l.contains(&format!("name: {n}")))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&recipe, text).unwrap();
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir)).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let file = PathBuf::from(&rep.characters[0].output);
    let (base, targets) = base_and_targets(&file);
    assert_eq!(targets.len(), 10);
    let key = 7; // row 402
    let t = key as f64 / 60.0;
    let want: Vec<[f64; 3]> = base
        .iter()
        .zip(&targets[key])
        .map(|(b, d)| [0, 1, 2].map(|i| b[i] as f64 + d[i] as f64))
        .collect();
    let worst = |got: &serde_json::Value| farthest(got, 1.0, &want);
    let three = c.three(&file, &["--time", &format!("{t}")]);
    let e3 = worst(&three["meshes"][0]["sample"]["positions"]);
    assert!(
        e3 < 1e-4,
        "three.js at t = {t} s differs from our frame by {e3} m"
    );
    // Blender: the same instant is frame 24 t.
    let b = c.blender(&file, &["--frame", &format!("{}", 24.0 * t)]);
    let obj = mesh_object(&b);
    let eb = worst(&obj["evaluated_gltf_axes"]);
    assert!(
        eb < 1e-4,
        "Blender at frame {} differs from our frame by {eb} m",
        24.0 * t
    );
}

/// The largest distance between `got` (JSON positions) and base + delta.
fn worst_against(got: &serde_json::Value, base: &[[f32; 3]], delta: &[[f32; 3]]) -> f64 {
    let got = got.as_array().unwrap();
    assert_eq!(got.len(), base.len());
    got.iter()
        .zip(base.iter().zip(delta))
        .map(|(g, (b, d))| {
            (0..3)
                .map(|i| (g[i].as_f64().unwrap() - (b[i] as f64 + d[i] as f64)).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

#[test]
fn basis_mode_plays_our_solved_frames_in_three_and_blender() {
    // The compact basis at 0.09 mm: at any key time both clients must show the solved
    // frame (taken from a `targets: frames` bake, itself within 1 um) within 0.1 mm.
    let Some(c) = clients("basis in three/blender") else {
        return;
    };
    let dir = temp_dir("clients-basis");
    let plan = facebake::pipeline::recipe::plan::load(
        &demo_recipe(
            &dir,
            &[
                ("targets: keyshapes", "targets: frames"),
                crate::util::LINEAR,
            ],
        ),
        Some(&dir),
    )
    .unwrap();
    let frames = facebake::pipeline::bake::bake_in_memory(&plan)
        .unwrap()
        .remove(0);
    let solved = util::read_morphs(&facebake::export::write::glb_bytes(&frames.document)).targets;
    let bdir = dir.join("basis");
    std::fs::create_dir_all(&bdir).unwrap();
    let recipe = crate::util::basis_recipe(&bdir, 0.09);
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&bdir)).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let ch = &rep.characters[0];
    let file = PathBuf::from(&ch.output);
    let (base, _) = base_and_targets(&file);
    // The surprise clip (the last one), at its apex and at a frame on its way up.
    let surprise = ch.clips.last().unwrap();
    let offset = solved.len() - surprise.frames;
    for f in [surprise.apex_frame - 380, 5] {
        let t = f as f64 / 60.0;
        let three = c.three(&file, &["--time", &format!("{t}"), "--clip", "surprise"]);
        let mesh = &three["meshes"][0];
        assert_eq!(mesh["morphTargetDictionary"]["pc_00"], 0, "{three}");
        let e3 = worst_against(&mesh["sample"]["positions"], &base, &solved[offset + f]);
        assert!(
            e3 < 1e-4,
            "three.js at t = {t} s is {e3} m from the solved frame"
        );
        // Blender: the same instant is frame 24 t of the surprise action.
        let frame = format!("{}", 24.0 * t);
        let b = c.blender(&file, &["--action", "surprise", "--frame", &frame]);
        let obj = mesh_object(&b);
        assert_eq!(obj["shape_keys"].as_array().unwrap().len(), ch.targets + 1);
        let eb = worst_against(&obj["evaluated_gltf_axes"], &base, &solved[offset + f]);
        assert!(
            eb < 1e-4,
            "Blender at frame {frame} is {eb} m from the solved frame"
        );
    }
}

#[test]
fn quantized_bake_plays_in_three_and_blender_within_its_bound() {
    // three.js and Blender evaluate the quantized file in grid units (the scale is on the
    // node holding the mesh); times that scale, the surprise apex must be our float bake's
    // base + Σ w_k Δ_k within Σ w_k × the reported bound (+ f32 slack), and so within the
    // bound + 0.1 mm the issue asks for.
    let Some(c) = clients("quantized in three/blender") else {
        return;
    };
    let (_, ffile) = bake_demo("clients-quantize-ref");
    let dir = temp_dir("clients-quantize");
    let recipe = demo_recipe(&dir, crate::util::QUANTIZE);
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir)).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let ch = &rep.characters[0];
    let q = ch.quantization.as_ref().unwrap();
    let file = PathBuf::from(&ch.output);
    let f = util::decode_morphs(&std::fs::read(&ffile).unwrap());
    let scale = util::decode_morphs(&std::fs::read(&file).unwrap()).scale;
    let surprise = ch.clips.last().unwrap();
    let t = (surprise.apex_frame - 380) as f64 / 60.0;
    let three = c.three(&file, &["--time", &format!("{t}"), "--clip", "surprise"]);
    assert!(
        three["messages"].as_array().unwrap().is_empty(),
        "{}",
        three["messages"]
    );
    let mesh = &three["meshes"][0];
    for (k, name) in fixtures::EXPRESSIONS.iter().enumerate() {
        assert_eq!(mesh["morphTargetDictionary"][name], k, "{three}");
    }
    let weights = numbers(&mesh["sample"]["weights"]);
    assert!(weights[5] > 0.9, "{weights:?}");
    let want: Vec<[f64; 3]> = (0..f.base.len())
        .map(|i| {
            [0, 1, 2].map(|c| {
                f.base[i][c] + (0..6).map(|k| weights[k] * f.targets[k][i][c]).sum::<f64>()
            })
        })
        .collect();
    let worst = |got: &serde_json::Value| farthest(got, scale, &want);
    let allowed = weights.iter().map(|w| w.abs()).sum::<f64>() * q.bound_mm * 1e-3 + 1e-6;
    let e3 = worst(&mesh["sample"]["positions"]);
    assert!(
        e3 <= allowed && e3 <= q.bound_mm * 1e-3 + 1e-4,
        "three.js is {e3} m from our float blend (allowed {allowed})"
    );
    // Blender: shape keys with our names, and the same instant (frame 24 t).
    let frame = format!("{}", 24.0 * t);
    let b = c.blender(&file, &["--action", "surprise", "--frame", &frame]);
    let obj = mesh_object(&b);
    assert_demo_shape_keys(obj);
    let eb = worst(&obj["evaluated_gltf_axes"]);
    // Blender samples the F-curves itself: its weights can differ from three's by the
    // f32 time-to-frame rounding, so only the bound applies here.
    assert!(
        eb <= q.bound_mm * 1e-3 + 1e-4,
        "Blender at frame {frame} is {eb} m from our float blend"
    );
}

#[test]
fn tangent_bakes_validate_and_load_in_three_and_blender() {
    let Some(c) = clients("tangents in validator/three/blender") else {
        return;
    };
    let dir = temp_dir("clients-tangents");
    let mut files = Vec::new();
    for (name, edits) in [("float", &[][..]), ("quantized", crate::util::QUANTIZE)] {
        let sub = dir.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let recipe = crate::util::tangent_recipe(&sub, edits);
        let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&sub.join("out"))).unwrap();
        let rep = facebake::pipeline::bake::bake(&plan).unwrap();
        files.push(PathBuf::from(&rep.characters[0].output));
    }
    for r in c.validate(&files) {
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
    for file in &files {
        let j = c.three(file, &[]);
        assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
        let mesh = &j["meshes"][0];
        for (k, name) in fixtures::EXPRESSIONS.iter().enumerate() {
            assert_eq!(mesh["morphTargetDictionary"][name], k, "{j}");
        }
        assert_eq!(mesh["morphPositionCount"], 6, "{j}");
        assert_demo_shape_keys(mesh_object(&c.blender(file, &[])));
    }
}

#[test]
fn combined_cast_validates_and_loads_in_three_and_blender() {
    // Three characters in one file (two of them the same asset under two names), plain
    // and quantized with head motion: 0 errors / 0 warnings; three.js and Blender see
    // every character's meshes under its prefix with its own target names, and one clip
    // per clip name driving every character that has it.
    let Some(c) = clients("combined in validator/three/blender") else {
        return;
    };
    let dir = temp_dir("clients-combined");
    let mut baked = Vec::new();
    for (name, output) in crate::util::VARIANTS {
        let sub = dir.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let recipe = crate::util::cast_recipe(&sub, output, true);
        let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&sub.join("out"))).unwrap();
        let rep = facebake::pipeline::bake::bake(&plan).unwrap();
        baked.push((PathBuf::from(&rep.combined.as_ref().unwrap().output), rep));
    }
    let files: Vec<PathBuf> = baked.iter().map(|b| b.0.clone()).collect();
    for r in c.validate(&files) {
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
    let clips = ["anger", "surprise", "happiness"];
    for (file, rep) in &baked {
        let j = c.three(file, &[]);
        assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
        let b = c.blender(file, &[]);
        for ch in &rep.characters {
            let prefix = format!("{}_", ch.name);
            let morphed: Vec<&serde_json::Value> = j["meshes"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|m| {
                    m["name"].as_str().unwrap().starts_with(&prefix)
                        && m["morphTargetDictionary"]
                            .as_object()
                            .is_some_and(|d| !d.is_empty())
                })
                .collect();
            assert!(!morphed.is_empty(), "{}: no morphed mesh in {j}", ch.name);
            for m in morphed {
                for (k, t) in ch.target_names.iter().enumerate() {
                    assert_eq!(m["morphTargetDictionary"][t], k, "{}: {m}", ch.name);
                }
            }
            let keyed: Vec<&serde_json::Value> = b["objects"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|o| {
                    o["type"] == "MESH"
                        && o["name"].as_str().unwrap().starts_with(&prefix)
                        && !o["shape_keys"].is_null()
                })
                .collect();
            assert!(!keyed.is_empty(), "{}: no shape keys in {b}", ch.name);
            let mut want = vec!["Basis".to_string()];
            want.extend(ch.target_names.iter().cloned());
            for o in keyed {
                assert_eq!(o["shape_keys"], serde_json::json!(want), "{}", ch.name);
            }
        }
        let three_clips = j["clips"].as_array().unwrap();
        assert_eq!(
            three_clips
                .iter()
                .map(|c| c["name"].as_str().unwrap())
                .collect::<Vec<_>>(),
            clips
        );
        for clip in three_clips {
            assert_eq!(clip["valid"], true, "{clip}");
            let tracks: Vec<&str> = clip["tracks"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| t["name"].as_str().unwrap())
                .filter(|t| t.ends_with(".morphTargetInfluences"))
                .collect();
            for ch in &rep.characters {
                let has = ch.clips.iter().any(|c| c.name == clip["name"]);
                let drives = tracks
                    .iter()
                    .any(|t| t.starts_with(&format!("{}_", ch.name)));
                assert_eq!(has, drives, "{}: {clip}", ch.name);
            }
        }
        let mut actions: Vec<&str> = b["actions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["name"].as_str().unwrap())
            .collect();
        actions.sort_unstable();
        assert_eq!(actions, ["anger", "happiness", "surprise"], "{b}");
        for a in b["actions"].as_array().unwrap() {
            let r = a["frame_range"].as_array().unwrap();
            assert!((r[1].as_f64().unwrap() - 27.6).abs() < 1e-3, "{a}");
        }
    }
}

/// World positions of three.js's sample (`--world`).
fn world_positions(j: &serde_json::Value) -> Vec<[f64; 3]> {
    j["meshes"][0]["sample"]["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [0, 1, 2].map(|c| p[c].as_f64().unwrap()))
        .collect()
}

#[test]
fn meshopt_bake_validates_and_plays_in_three_within_its_bound() {
    // three.js with its MeshoptDecoder must show the plain bake's morphs within the stated
    // bounds: rest positions within rest_bound, each target's deltas within the delta
    // bound (so Σ|w| times it for a blend), and a clip's weights within their own bound.
    let Some(c) = clients("meshopt in validator/three") else {
        return;
    };
    let (_, plain) = bake_demo("clients-meshopt-ref");
    let dir = temp_dir("clients-meshopt");
    let recipe = demo_recipe(
        &dir,
        &[(
            "animations: true ",
            "animations: true\n  compress: meshopt ",
        )],
    );
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir)).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let ch = &rep.characters[0];
    let (q, z) = (
        ch.quantization.as_ref().unwrap(),
        ch.compression.as_ref().unwrap(),
    );
    let file = PathBuf::from(&ch.output);
    for r in c.validate(std::slice::from_ref(&file)) {
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
    // f32 in three, and its output rounded to 1e-7 m, on both sides.
    let slack = 5e-7;
    let mut cases: Vec<(Vec<String>, f64)> = Vec::new();
    for w in [
        "1,0,0,0,0,0",
        "0,0,0,0,0,1",
        "0.5,0.25,0,0.75,0,1",
        "0,0,0,0,0,0",
    ] {
        let sum: f64 = w.split(',').map(|x| x.parse::<f64>().unwrap().abs()).sum();
        let args = vec!["--time".into(), "0".into(), "--weights".into(), w.into()];
        cases.push((args, z.rest_bound_mm * 1e-3 + sum * q.bound_mm * 1e-3));
    }
    for (clip, t) in [("surprise", 0.2), ("surprise", 0.6), ("anger", 1.0)] {
        let args = vec![
            "--time".into(),
            format!("{t}"),
            "--clip".into(),
            clip.to_string(),
        ];
        cases.push((args, f64::NAN));
    }
    for (args, allowed) in cases {
        let mut a: Vec<&str> = args.iter().map(String::as_str).collect();
        a.push("--world");
        let got = c.three(&file, &a);
        let want = c.three(&plain, &a);
        assert!(
            got["messages"].as_array().unwrap().is_empty(),
            "{}",
            got["messages"]
        );
        let allowed = if allowed.is_nan() {
            // A clip: the weights three plays from the compressed file.
            let w = numbers(&got["meshes"][0]["sample"]["weights"]);
            z.rest_bound_mm * 1e-3
                + w.iter().map(|x| x.abs()).sum::<f64>() * q.bound_mm * 1e-3
                + z.weight_bound_mm * 1e-3
        } else {
            allowed
        };
        let e = world_positions(&got)
            .iter()
            .zip(world_positions(&want))
            .map(|(g, w)| (0..3).map(|k| (g[k] - w[k]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        assert!(
            e <= allowed + slack,
            "{args:?}: three.js shows the compressed file {e} m from the plain one (allowed {allowed})"
        );
        assert!(e > 0.0, "{args:?}: the compressed file is not quantized?");
    }
}

#[test]
fn optimized_vertex_order_validates_and_plays_in_three_as_the_input_order() {
    // The same quantized data renumbered: three.js plays exactly the same vertices.
    let Some(c) = clients("vertex_order: optimized in validator/three") else {
        return;
    };
    let bake_with = |order: &str| {
        let dir = temp_dir(&format!("clients-order-{order}"));
        let r = util::meshopt_basis_recipe(&dir, order);
        let plan = facebake::pipeline::recipe::plan::load(&r, Some(&dir)).unwrap();
        let rep = facebake::pipeline::bake::bake(&plan).unwrap();
        PathBuf::from(&rep.characters[0].output)
    };
    let (input, optimized) = (bake_with("input"), bake_with("optimized"));
    for r in c.validate(std::slice::from_ref(&optimized)) {
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
    for (clip, t) in [("surprise", "0.6"), ("anger", "1.0")] {
        let args = ["--time", t, "--clip", clip, "--world"];
        let sorted = |file: &std::path::Path| {
            let got = c.three(file, &args);
            assert!(
                got["messages"].as_array().unwrap().is_empty(),
                "{}",
                got["messages"]
            );
            let mut p = world_positions(&got);
            p.sort_by(|a, b| a.partial_cmp(b).unwrap());
            (p, world_positions(&got))
        };
        let ((a, a_order), (b, b_order)) = (sorted(&input), sorted(&optimized));
        assert_ne!(a_order, b_order, "{clip} {t}: the vertices are renumbered");
        assert_eq!(a, b, "{clip} {t}: three.js shows other vertices");
    }
}

#[test]
fn the_viewer_page_loads_offline_and_renders_like_three() {
    // Headless Chromium (the system's, driven by playwright-core): the page opens from
    // file:// with no console error and no request, lists the targets and clips, a slider
    // changes the picture, and the frame at a clip time is three.js's own render of it
    // (three's npm build in a bare page, same camera and lights) within 0.1% of the
    // pixels differing by more than 8/255.
    let Some(c) = viewer_clients("viewer page in chromium") else {
        return;
    };
    let dir = temp_dir("clients-viewer");
    let recipe = demo_recipe(
        &dir,
        &[(
            "animations: true ",
            "animations: true\n  compress: meshopt\n  viewer: true ",
        )],
    );
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir)).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let page = rep.characters[0].viewer.clone().unwrap();
    assert_viewer_page_works(&c, &page);
}

#[test]
fn the_view_command_s_page_of_a_compressed_gltf_loads_offline_and_renders_like_three() {
    // `facebake view` on a .gltf with its .bin beside it: the page holds them as data:
    // URIs, makes no request and shows the file as three.js does.
    let Some(c) = viewer_clients("view page in chromium") else {
        return;
    };
    let dir = temp_dir("clients-view");
    let recipe = demo_recipe(&dir, util::MESHOPT_GLTF);
    let out = dir.join("out");
    let (code, _, err) = util::facebake(&["bake", util::s(&recipe), "--out", util::s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = util::facebake(&["view", util::s(&out.join("demo_head.gltf"))]);
    assert_eq!(code, 0, "{err}");
    assert_viewer_page_works(&c, util::s(&out.join("demo_head.html")));
}

/// The clients, when the web ones (playwright-core and the system's Chromium) are there
/// (a skip note otherwise; a failure with FACEBAKE_REQUIRE_CLIENTS=1).
fn viewer_clients(what: &str) -> Option<Clients> {
    let c = clients(what)?;
    let web = c.cache.join("web/node_modules/playwright-core");
    let chromium = std::path::Path::new("/usr/bin/chromium");
    if !web.is_dir() || !chromium.exists() {
        if std::env::var("FACEBAKE_REQUIRE_CLIENTS").is_ok_and(|v| v == "1") {
            panic!("{what}: the web clients are not installed (bash tests/clients/setup.sh web)");
        }
        util::note(&format!("SKIPPED {what}: bash tests/clients/setup.sh web"));
        return None;
    }
    Some(c)
}

/// Opens `page` in headless Chromium (tests/clients/viewer_check.mjs): no console
/// message and no request, the demo's targets and clips listed, a slider changing the
/// picture, and surprise at 0.6 s within 0.1% of the pixels of three.js's own render.
fn assert_viewer_page_works(c: &Clients, page: &str) {
    let script = util::root().join("tests/clients/viewer_check.mjs");
    let out = std::process::Command::new("node")
        .args([
            script.to_str().unwrap(),
            page,
            "--clip",
            "surprise",
            "--time",
            "0.6",
        ])
        .env("FACEBAKE_CLIENTS_CACHE", &c.cache)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let j: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "viewer_check: {e}: {text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(j.get("error").is_none(), "{j}");
    assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
    assert!(j["requests"].as_array().unwrap().is_empty(), "{j}");
    let names: Vec<&str> = j["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names, fixtures::EXPRESSIONS);
    assert_eq!(j["clips"].as_array().unwrap().len(), 6);
    assert!(j["slider"]["changed"].as_u64().unwrap() > 1000, "{j}");
    let f = &j["frame"];
    assert_eq!(f["sameSize"], true, "{j}");
    let (differing, pixels) = (
        f["differing"].as_f64().unwrap(),
        f["pixels"].as_f64().unwrap(),
    );
    assert!(differing <= pixels * 1e-3, "{j}");
}

#[test]
fn texcoords_used_leaves_out_the_unsampled_uvs_and_nothing_else() {
    // The demo head's material has no texture: with `texcoords: used` its TEXCOORD_0 goes,
    // its bytes with it; every client still sees the same mesh, targets and clips.
    let Some(c) = clients("texcoords: used in validator/three/Blender") else {
        return;
    };
    let (_, plain) = bake_demo("clients-texcoords-ref");
    let bake = |name: &str, edits: &[(&str, &str)]| {
        let dir = temp_dir(name);
        let recipe = demo_recipe(&dir, edits);
        let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir)).unwrap();
        let rep = facebake::pipeline::bake::bake(&plan).unwrap();
        PathBuf::from(&rep.characters[0].output)
    };
    const USED: (&str, &str) = ("animations: true ", "animations: true\n  texcoords: used ");
    let used = bake("clients-texcoords", &[USED]);
    let meshopt = bake(
        "clients-texcoords-meshopt",
        &[(
            "animations: true ",
            "animations: true\n  texcoords: used\n  compress: meshopt ",
        )],
    );
    let meshopt_all = bake(
        "clients-texcoords-meshopt-all",
        &[(
            "animations: true ",
            "animations: true\n  compress: meshopt ",
        )],
    );
    let attrs = |f: &PathBuf| {
        let (j, _) = util::glb_parts(&std::fs::read(f).unwrap());
        let a = j["meshes"][0]["primitives"][0]["attributes"].clone();
        a.as_object().unwrap().keys().cloned().collect::<Vec<_>>()
    };
    assert!(attrs(&plain).contains(&"TEXCOORD_0".to_string()));
    for f in [&used, &meshopt] {
        assert_eq!(attrs(f), ["NORMAL", "POSITION"], "{}", f.display());
    }
    let size = |f: &PathBuf| std::fs::metadata(f).unwrap().len();
    // 4940 vertices × 8 bytes of float UVs.
    assert!(
        size(&used) + 4940 * 8 <= size(&plain) + 8,
        "{} {}",
        size(&used),
        size(&plain)
    );
    assert!(size(&meshopt) < size(&meshopt_all));
    for r in c.validate(&[used.clone(), meshopt.clone()]) {
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
    // three.js: the same world positions, bit for bit, with the targets blended and in a clip.
    for args in [
        vec!["--time", "0", "--weights", "0.5,0.25,0,0.75,0,1", "--world"],
        vec!["--time", "0.6", "--clip", "surprise", "--world"],
    ] {
        let (got, want) = (c.three(&used, &args), c.three(&plain, &args));
        assert!(
            got["messages"].as_array().unwrap().is_empty(),
            "{}",
            got["messages"]
        );
        assert_eq!(world_positions(&got), world_positions(&want), "{args:?}");
    }
    let j = c.blender(&used, &[]);
    assert_demo_shape_keys(mesh_object(&j));
    assert_eq!(j["actions"].as_array().unwrap().len(), 6, "{j}");
}

#[test]
fn a_textured_gltf_target_s_bake_keeps_its_image_for_three_and_blender() {
    let Some(c) = clients("textured target in validator/three/blender") else {
        return;
    };
    let dir = temp_dir("clients-textured");
    std::fs::write(dir.join("skin.png"), util::png_1x1()).unwrap();
    let recipe = util::textured_gltf_demo(&dir, "skin.png");
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let rep = facebake::pipeline::bake::bake(&plan).unwrap();
    let file = PathBuf::from(&rep.characters[0].output);
    let r = &c.validate(std::slice::from_ref(&file))[0];
    assert_eq!(
        (&r["numErrors"], &r["numWarnings"]),
        (&0.into(), &0.into()),
        "{r}"
    );
    let j = c.three(&file, &[]);
    assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
    assert_eq!(j["meshes"][0]["baseColorMap"], true, "{j}");
    assert_eq!(j["meshes"][0]["morphPositionCount"], 6, "{j}");
    let b = c.blender(&file, &[]);
    assert_demo_shape_keys(mesh_object(&b));
    let images = b["images"].as_array().unwrap();
    assert_eq!(images.len(), 1, "{b}");
    assert_eq!(images[0]["size"], serde_json::json!([1, 1]), "{b}");
    assert_eq!(images[0]["packed"], true, "{b}");
}

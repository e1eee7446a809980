//! Real captures and meshes (../shared/data): the 41-marker JawMoCap take cloned onto the
//! seed paper's human (Lee Perry-Smith) and monkey (Suzanne) targets with our maps.

use facebake::pipeline::bake;
use facebake::pipeline::recipe::plan;

use crate::util::{self, bake_real, shared_data, temp_dir};

#[test]
fn jaw_capture_loads_with_41_markers_at_60_hz_in_cm() {
    let Some(data) = shared_data("jaw_capture_loads") else {
        return;
    };
    let clip = facebake::io::mocap::load(&data.join("animface_mocap/JawMoCap.trc")).unwrap();
    assert_eq!(clip.names.len(), 41);
    assert_eq!(clip.frame_count(), 1590);
    assert_eq!(clip.rate_hz, 60.0);
    assert_eq!(clip.units, Some(facebake::io::mocap::Units::Cm));
}

fn check_report(rep: &facebake::pipeline::report::BakeReport, expect_clips: usize) {
    let c = &rep.characters[0];
    assert_eq!(c.constraints, 41);
    assert_eq!(c.clips.len(), expect_clips);
    assert_eq!(c.targets, expect_clips);
    for clip in &c.clips {
        assert!(clip.clean.stabilization_rms_mm_max.is_finite());
        assert!(
            clip.max_marker_motion_mm > 1.0,
            "{}: the take moves (got {} mm)",
            clip.name,
            clip.max_marker_motion_mm
        );
    }
    let bytes = std::fs::read(&c.output).unwrap();
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    for (p, _, _) in reader.read_morph_targets() {
        assert!(
            p.unwrap().flatten().all(|x| x.is_finite()),
            "NaN in a target"
        );
    }
}

#[test]
fn jaw_capture_onto_lee_perry_smith() {
    if shared_data("jaw_capture_onto_lee_perry_smith").is_none() {
        return;
    }
    let dir = temp_dir("real-lps");
    let rep = bake_real("jaw_lee_perry_smith", &dir);
    check_report(&rep, 4);
}

#[test]
fn jaw_capture_onto_suzanne() {
    if shared_data("jaw_capture_onto_suzanne").is_none() {
        return;
    }
    let dir = temp_dir("real-suzanne");
    let rep = bake_real("jaw_suzanne", &dir);
    check_report(&rep, 4);
    // Suzanne's eyeballs carry no marker: held at rest, with a warning.
    assert!(
        rep.characters[0]
            .warnings
            .iter()
            .any(|w| w.contains("held at rest")),
        "{:?}",
        rep.characters[0].warnings
    );
}

#[test]
fn jaw_capture_onto_low_poly_suzanne() {
    // 505 welded vertices, Z down and facing +Y: the map is the subdiv hand map carried over.
    if shared_data("jaw_capture_onto_low_poly_suzanne").is_none() {
        return;
    }
    let dir = temp_dir("real-suzanne-lowpoly");
    let rep = bake_real("jaw_suzanne_lowpoly", &dir);
    check_report(&rep, 4);
    // The residual at the markers, against the take's largest marker motion (this OBJ's
    // units are Blender's, read as metres): measured 11.1 of 436, 2.5%, on 505 vertices.
    let c = &rep.characters[0];
    let motion = c
        .clips
        .iter()
        .map(|k| k.max_marker_motion_mm)
        .fold(0.0, f64::max);
    assert!(
        c.max_constraint_residual_mm < 0.05 * motion,
        "{} against {motion}",
        c.max_constraint_residual_mm
    );
}

#[test]
fn khronos_morph_sample_keeps_its_targets_names_and_animation() {
    // AnimatedMorphSphere: 2 targets and a `Globe` animation. Ours (6) are appended;
    // theirs keep their place, data and animation.
    let Some(data) = shared_data("khronos_morph_sample") else {
        return;
    };
    let dir = temp_dir("khronos-sphere");
    let sphere = data.join("gltf_morph_samples/AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf");
    // The demo head's marker places, pushed onto the sphere (radius 0.01 m).
    let mut map = String::from("markers:\n");
    for (name, u, v) in facebake::tools::fixtures::MARKERS {
        let p = facebake::tools::fixtures::surface(u, v, 1.0);
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        map += &format!(
            "  {name}: {{ point: [{}, {}, {}] }}\n",
            p[0] / n * 0.0101,
            p[1] / n * 0.0101,
            p[2] / n * 0.0101
        );
    }
    std::fs::write(dir.join("map.yaml"), map).unwrap();
    let recipe = crate::util::demo_recipe(&dir, &[]);
    let text = std::fs::read_to_string(&recipe).unwrap();
    let head = util::fixtures().join("demo_head.glb");
    let head_map = util::fixtures().join("demo_head.markers.yaml");
    let text = text
        .replace(
            head_map.to_str().unwrap(),
            dir.join("map.yaml").to_str().unwrap(),
        )
        .replace(head.to_str().unwrap(), sphere.to_str().unwrap())
        .replace("node: Head", "node: AnimatedMorphSphere");
    std::fs::write(&recipe, &text).unwrap();
    let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let rep = bake::bake(&plan).unwrap();
    let out = std::path::PathBuf::from(&rep.characters[0].output);

    let (orig, orig_buf, _) = gltf::import(&sphere).unwrap();
    let (doc, buffers, _) = gltf::import(&out).unwrap();
    let mesh = doc.meshes().next().unwrap();
    let prim = mesh.primitives().next().unwrap();
    assert_eq!(prim.morph_targets().len(), 2 + 6);
    let extras: serde_json::Value =
        serde_json::from_str(mesh.extras().as_ref().unwrap().get()).unwrap();
    let names = util::strs(&extras["targetNames"]);
    assert_eq!(names.len(), 8);
    assert_eq!(&names[2..], facebake::tools::fixtures::EXPRESSIONS);
    // Their two targets are unchanged.
    let r_new = prim.reader(|b| Some(&buffers[b.index()]));
    let oprim = orig.meshes().next().unwrap().primitives().next().unwrap();
    let r_old = oprim.reader(|b| Some(&orig_buf[b.index()]));
    let old_targets: Vec<Vec<[f32; 3]>> = r_old
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    let new_targets: Vec<Vec<[f32; 3]>> = r_new
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    assert_eq!(old_targets[..], new_targets[..2]);
    // Their animation is still there, now with 8 weights per key (ours zero).
    let globe = doc
        .animations()
        .find(|a| a.name() == Some("Globe"))
        .expect("their animation survives");
    let ch = globe.channels().next().unwrap();
    let r = ch.reader(|b| Some(&buffers[b.index()]));
    let keys = r.read_inputs().unwrap().count();
    let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(w)) = r.read_outputs() else {
        panic!()
    };
    let w: Vec<f32> = w.into_f32().collect();
    assert_eq!(w.len(), keys * 8);
    assert!(w.chunks(8).all(|k| k[2..].iter().all(|&x| x == 0.0)));
    assert_eq!(doc.animations().count(), 1 + 6);
    if let Some(c) = util::clients("khronos sample through three/validator") {
        let v = &c.validate(std::slice::from_ref(&out))[0];
        assert_eq!(
            (v["numErrors"].as_u64(), v["numWarnings"].as_u64()),
            (Some(0), Some(0)),
            "{v}"
        );
        let j = c.three(&out, &[]);
        assert_eq!(
            j["meshes"][0]["morphTargetDictionary"]["surprise"], 7,
            "{j}"
        );
        assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
    }

    // With the demo head in one combined file (output.combined): their `Globe` stays on
    // the sphere alone, each expression drives both meshes, and the file still validates.
    let both = text.replace(
        "characters:\n",
        &format!(
            "characters:\n  - name: head\n    mesh: {}\n    node: Head\n    marker_file: {}\n",
            head.display(),
            head_map.display()
        ),
    ) + "  combined: both\n";
    std::fs::write(&recipe, both).unwrap();
    let plan = plan::load(&recipe, Some(&dir.join("out2"))).unwrap();
    let rep = bake::bake(&plan).unwrap();
    let out = std::path::PathBuf::from(&rep.combined.unwrap().output);
    let (doc, _, _) = gltf::import(&out).unwrap();
    assert_eq!(doc.meshes().count(), 2);
    let sphere_node = doc
        .nodes()
        .find(|n| n.name() == Some("demo_head_AnimatedMorphSphere"))
        .expect("the sphere's node, prefixed")
        .index();
    let globe = doc
        .animations()
        .find(|a| a.name() == Some("Globe"))
        .unwrap();
    assert!(
        globe
            .channels()
            .all(|c| c.target().node().index() == sphere_node)
    );
    assert_eq!(doc.animations().count(), 1 + 6);
    for a in doc.animations().filter(|a| a.name() != Some("Globe")) {
        assert_eq!(a.channels().count(), 2, "{:?}", a.name());
    }
    if let Some(c) = util::clients("khronos sample combined through three/validator") {
        let v = &c.validate(std::slice::from_ref(&out))[0];
        assert_eq!(
            (v["numErrors"].as_u64(), v["numWarnings"].as_u64()),
            (Some(0), Some(0)),
            "{v}"
        );
        let j = c.three(&out, &[]);
        assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
        assert_eq!(j["clips"].as_array().unwrap().len(), 7, "{j}");
    }
}

#[test]
fn blenderface_stimulus_labels_become_clips_with_a_neutral_clip() {
    let Some(data) = shared_data("blenderface_stimulus_labels_become_clips") else {
        return;
    };
    // The demo character bakes the demo set; the blenderface set is planned and cleaned.
    let dir = temp_dir("blender_labels");
    let demo = crate::util::demo_recipe(&dir, &[]);
    let mut text = std::fs::read_to_string(&demo).unwrap();
    text = text.replace(
        "    marker_file:",
        "    expressions: [basic]\n    marker_file:",
    );
    text = text.replace(
        "\nsolve:",
        &format!(
            "  - name: blender\n    file: {}\n    rate_hz: 25\n    units: mm\n    csv: {{ label_column: Stimulustype }}\n    clips_from_labels: true\n    neutral_clip: posed_neutral\n\nsolve:",
            data.join("blenderface_markers/Subject_01.csv").display()
        ),
    );
    std::fs::write(&demo, text).unwrap();
    let plan = plan::load(&demo, Some(&dir)).unwrap_or_else(|e| panic!("{e}"));
    let clips: Vec<(&str, Option<(usize, usize)>)> = plan
        .clips
        .iter()
        .filter(|c| c.set == "blender")
        .map(|c| (c.name.as_str(), c.frames))
        .collect();
    // `uniq -c` on the Stimulustype column: 799 unlabelled rows, then 186 posed_neutral,
    // 215 posed_disgust, 215 posed_happy, 235 posed_fear, 64 unlabelled.
    assert_eq!(
        clips,
        vec![
            ("posed_neutral", Some((799, 984))),
            ("posed_disgust", Some((985, 1199))),
            ("posed_happy", Some((1200, 1414))),
            ("posed_fear", Some((1415, 1649))),
        ]
    );
    let c = plan.clips.iter().find(|c| c.name == "posed_happy").unwrap();
    assert_eq!(c.neutral, facebake::clean::NeutralSpec::Within(799, 984));
    let loaded = facebake::io::mocap::load_with(&c.file, &c.load).unwrap();
    let names = loaded.clip.names.clone();
    let cleaned = facebake::clean::clean(
        &loaded.clip,
        &facebake::clean::CleanOptions {
            frames: c.frames,
            neutral: c.neutral,
            units: c.units,
            up_axis: c.up_axis,
            gaps: c.gaps,
            ..crate::util::clean_options(&names, &[])
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let n = cleaned.report.neutral_frame;
    assert!((799..=984).contains(&n), "neutral {n}");
    assert!(
        cleaned.report.neutral_from.contains("799"),
        "{:?}",
        cleaned.report
    );
    util::note(&format!(
        "blenderface Subject_01: 4 labelled clips; posed_happy's neutral is row {n} of posed_neutral; {} samples interpolated, longest gap {}",
        cleaned.report.interpolated_samples, cleaned.report.longest_gap
    ));

    // Both ways at once, or a neutral clip that is not there: recipe errors naming the key.
    let bad = std::fs::read_to_string(&demo)
        .unwrap()
        .replace("neutral_clip: posed_neutral", "neutral_clip: posed_calm");
    std::fs::write(&demo, bad).unwrap();
    let e = plan::load(&demo, Some(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("expressions[1].neutral_clip") && e.contains("posed_calm"),
        "{e}"
    );
}

/// Each clip's apex frame in a bake of `recipes/real/{name}.yaml` with its `solve:` line
/// `  weights: convex` replaced by `solve` (in memory; the recipe written as `{name}-{label}`).
fn real_apexes(
    data: &std::path::Path,
    dir: &std::path::Path,
    name: &str,
    label: &str,
    solve: &str,
) -> Vec<(String, usize)> {
    let text = std::fs::read_to_string(util::root().join(format!("recipes/real/{name}.yaml")))
        .unwrap()
        .replace("../../../shared/data", data.to_str().unwrap())
        .replace(
            "../maps/",
            &format!("{}/", util::root().join("recipes/maps").display()),
        );
    assert!(text.contains("  weights: convex\n"), "{name}");
    let recipe = dir.join(format!("{name}-{label}.yaml"));
    std::fs::write(&recipe, text.replace("  weights: convex\n", solve)).unwrap();
    let plan = plan::load(&recipe, Some(dir)).unwrap_or_else(|e| panic!("{e}"));
    bake::bake_in_memory(&plan).unwrap_or_else(|e| panic!("{e}"))[0]
        .report
        .clips
        .iter()
        .map(|c| (c.name.clone(), c.apex_frame))
        .collect()
}

#[test]
fn a_clips_keyshape_is_one_frame_for_every_solve_and_every_target() {
    let Some(data) = shared_data("a_clips_keyshape_is_one_frame") else {
        return;
    };
    let dir = temp_dir("real-apex");
    let default = "  weights: convex\n";
    let plain = "  weights: convex\n  tension: 0\n  rbf_prior: 0\n  far_pull: 0\n  rotations: 0\n  anchor_beyond: 0\n  incompressible: 0\n  jaw_bulge: 0\n  lip_pull: 0\n  lip_line_tension: 1\n";
    let rbf = "  method: rbf\n";
    // The frame of largest vertex motion put the default's and plain convex's cheeks
    // keyshape on different expressions (frames 246 and 1199).
    let lps = real_apexes(&data, &dir, "animface_lee_perry_smith", "default", default);
    assert_eq!(lps.len(), 7);
    for (label, solve) in [("plain", plain), ("rbf", rbf)] {
        assert_eq!(
            real_apexes(&data, &dir, "animface_lee_perry_smith", label, solve),
            lps,
            "{solve}"
        );
    }
    assert_eq!(
        real_apexes(&data, &dir, "animface_suzanne", "default", default),
        lps
    );
}

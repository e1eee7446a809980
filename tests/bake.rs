//! Recipe → glTF on the project's own demo fixtures.

use std::path::{Path, PathBuf};

use facebake::export::write;
use facebake::pipeline::bake;
use facebake::pipeline::recipe::plan;
use facebake::tools::fixtures;

use crate::util::{
    self, LINEAR, QUANTIZE, basis_recipe, demo_recipe, fixtures as fixture_dir, tangent_recipe,
    temp_dir,
};

/// [`glb_of`] on a pool of `threads` threads.
fn glb_with_threads(
    recipe: &Path,
    out: &Path,
    threads: usize,
) -> (Vec<u8>, facebake::pipeline::report::CharacterReport) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| glb_of(recipe, out))
}

fn glb_of(recipe: &Path, out: &Path) -> (Vec<u8>, facebake::pipeline::report::CharacterReport) {
    let plan = plan::load(recipe, Some(out)).unwrap();
    let mut baked = bake::bake_in_memory(&plan).unwrap();
    assert_eq!(baked.len(), 1);
    let b = baked.remove(0);
    (write::glb_bytes(&b.document), b.report)
}

#[test]
fn demo_bake_has_one_target_and_one_animation_per_expression() {
    let dir = temp_dir("demo");
    let (bytes, report) = glb_of(&demo_recipe(&dir, &[]), &dir);
    let (doc, buffers, _) =
        gltf::import_slice(&bytes).expect("our GLB re-imports with the gltf crate");
    let mesh = doc.meshes().next().unwrap();
    let prim = mesh.primitives().next().unwrap();
    assert_eq!(prim.morph_targets().len(), 6);
    assert_eq!(mesh.weights().unwrap(), &[0.0; 6]);
    let extras: serde_json::Value =
        serde_json::from_str(mesh.extras().as_ref().unwrap().get()).unwrap();
    assert_eq!(
        extras["targetNames"],
        serde_json::json!(fixtures::EXPRESSIONS)
    );
    let anims: Vec<_> = doc.animations().collect();
    assert_eq!(
        anims.iter().map(|a| a.name().unwrap()).collect::<Vec<_>>(),
        fixtures::EXPRESSIONS
    );
    for (a, clip) in anims.iter().zip(&report.clips) {
        let ch = a.channels().next().unwrap();
        assert_eq!(
            ch.target().property(),
            gltf::animation::Property::MorphTargetWeights
        );
        let r = ch.reader(|b| Some(&buffers[b.index()]));
        let times: Vec<f32> = r.read_inputs().unwrap().collect();
        // Keys reduced at 0.05 mm of vertex motion: the first and last frames always stay.
        assert_eq!(times.len(), clip.keys);
        assert!((2..=70).contains(&times.len()));
        assert_eq!(times[0], 0.0);
        assert!((times[times.len() - 1] - 69.0 / 60.0).abs() < 1e-6);
        assert!(times.windows(2).all(|t| t[0] < t[1]));
        let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(w)) = r.read_outputs()
        else {
            panic!()
        };
        let w: Vec<f32> = w.into_f32().collect();
        assert_eq!(w.len(), times.len() * 6);
        assert!(w.iter().all(|x| (0.0..=1.0).contains(x)));
    }
    // Keyshapes move the face, by a sensible amount (the synthetic capture's largest
    // motion is the 14 mm jaw drop of surprise).
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let targets: Vec<Vec<[f32; 3]>> = reader
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    let max_of = |t: &Vec<[f32; 3]>| {
        t.iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0f32, f32::max)
    };
    let surprise = max_of(&targets[5]);
    assert!(
        (0.010..0.020).contains(&surprise),
        "surprise moves {surprise} m"
    );
    assert!(
        targets
            .iter()
            .all(|t| t.iter().flatten().all(|x| x.is_finite()))
    );
    // Seams: split copies of a vertex move together.
    let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let mut by_pos = std::collections::BTreeMap::new();
    for (i, p) in positions.iter().enumerate() {
        by_pos
            .entry(p.map(f32::to_bits))
            .or_insert_with(Vec::new)
            .push(i);
    }
    let split: Vec<&Vec<usize>> = by_pos.values().filter(|v| v.len() > 1).collect();
    assert!(!split.is_empty(), "the demo head has a UV seam");
    for group in split {
        for &i in &group[1..] {
            assert_eq!(targets[5][i], targets[5][group[0]]);
        }
    }
    // Anchors: the back of the skull stays put (without them it moved 2-6 mm).
    for t in &targets {
        let back = positions
            .iter()
            .zip(t)
            .filter(|(p, _)| p[2] < -0.03)
            .map(|(_, d)| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0f32, f32::max);
        assert!(back < 5e-5, "the back of the head moves {back} m");
    }
    // Counted once each, apart from the far pull's (they once included the prior's
    // diagonal terms too: more "anchored" vertices than the mesh has).
    let solver = report.solver.as_ref().unwrap();
    assert!(solver.anchored_vertices > 1000, "{solver:?}");
    assert!(solver.far_pulled_vertices > 0, "{solver:?}");
    assert!(
        solver.anchored_vertices + solver.far_pulled_vertices <= solver.vertices,
        "{solver:?}"
    );
    assert_eq!(report.targets, 6);
    assert!(
        report.max_constraint_residual_mm < 0.5,
        "residual {} mm",
        report.max_constraint_residual_mm
    );
    // The input passes through: node extras and the material survive.
    let node = doc.nodes().find(|n| n.name() == Some("Head")).unwrap();
    assert!(
        node.extras()
            .as_ref()
            .unwrap()
            .get()
            .contains("passes through")
    );
    assert_eq!(prim.material().name(), Some("skin"));
    assert!(prim.get(&gltf::Semantic::TexCoords(0)).is_some());
}

/// The same above the size where nested dissection is tried (src/solve/ordering.rs), where the
/// two orderings are analysed side by side and the clips cleaned beside the factorization.
#[test]
fn bytes_do_not_depend_on_thread_count_with_nested_dissection() {
    let dir = temp_dir("determinism_nd");
    let case = facebake::tools::bench::bake_case::write_case(
        &dir,
        17_000,
        120,
        facebake::pipeline::recipe::TargetsMode::Basis,
    )
    .unwrap();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| glb_of(&case.recipe, &dir.join("out")))
    };
    let (a, report) = run(1);
    let (b, _) = run(2);
    let solver = report.solver.expect("a Laplacian solve");
    assert_eq!(
        solver.ordering,
        facebake::solve::ordering::Ordering::NestedDissection
    );
    assert!(a == b, "1 vs 2 threads differ");
}

#[test]
fn bytes_do_not_depend_on_thread_count_or_run() {
    let dir = temp_dir("determinism");
    let recipe = demo_recipe(&dir, &[]);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| glb_of(&recipe, &dir).0)
    };
    let a = run(1);
    let b = run(2);
    let c = run(2);
    assert!(a == b, "1 vs 2 threads differ");
    assert!(b == c, "two runs differ");
}

#[test]
fn committed_fixtures_are_what_the_generator_writes() {
    let dir = temp_dir("fixtures");
    fixtures::write_all(&dir).unwrap();
    for name in [
        "demo_head.glb",
        "demo_head.markers.yaml",
        "demo_expressions.trc",
    ] {
        let fresh = std::fs::read(dir.join(name)).unwrap();
        let committed = std::fs::read(fixture_dir().join(name)).unwrap();
        assert!(
            fresh == committed,
            "fixtures/{name} is stale: run `cargo run -- fixtures`"
        );
    }
}

#[test]
fn cleaning_and_alignment_recover_the_synthetic_expression() {
    // The synthetic performer is the demo head scaled by 1.08, moving rigidly: after
    // stabilization and alignment, each marker's displacement at the apex must be the
    // generator's displacement (face axes = target axes), up to noise (0.05 mm per axis).
    let clip = facebake::io::mocap::load(&fixture_dir().join("demo_expressions.trc")).unwrap();
    let names: Vec<String> = fixtures::MARKERS.iter().map(|m| m.0.to_string()).collect();
    let stable: Vec<String> = fixtures::STABLE_MARKERS
        .iter()
        .map(|s| s.to_string())
        .collect();
    let (a, b) = fixtures::expression_frames(3); // happiness
    let opts = facebake::clean::CleanOptions {
        frames: Some((a, b)),
        ..util::clean_options(&names, &stable)
    };
    let clean = facebake::clean::clean(&clip, &opts).unwrap();
    assert!(
        clean.report.stabilization_rms_mm_max < 0.2,
        "{:?}",
        clean.report
    );
    let target: Vec<[f64; 3]> = fixtures::MARKERS
        .iter()
        .map(|m| fixtures::surface(m.1, m.2, 1.0))
        .collect();
    let (xf, rep) = facebake::retarget::align(
        &clean.neutral,
        &target,
        facebake::pipeline::recipe::Align::Similarity,
    )
    .unwrap();
    assert!(
        (rep.scale - 1.0 / fixtures::PERFORMER_SCALE).abs() < 1e-3,
        "{rep:?}"
    );
    let order: Vec<usize> = (0..41).collect();
    let disp = facebake::retarget::displacements(&clean, &order, &xf, None);
    let apex = &disp[30]; // frame a + 30: the hold
    let mut worst: f64 = 0.0;
    for (k, m) in fixtures::MARKERS.iter().enumerate() {
        let want = fixtures::expression_displacement("happiness", m.0, m.1);
        for c in 0..3 {
            worst = worst.max((apex[k][c] * 1e3 - want[c]).abs());
        }
    }
    assert!(worst < 0.25, "displacement off by {worst} mm");
}

/// The demo head's markers as a performer with a 30% wider and 25% longer lower face
/// (a smooth warp below the nose), holding each expression's apex in turn. Returns the
/// clip (mm) and, per expression, the true displacement on the demo head itself.
fn wide_mouthed_performer() -> (facebake::io::mocap::MarkerClip, Vec<Vec<[f64; 3]>>) {
    use facebake::core::geom;
    let s = |y: f64| ((-0.004 - y) / 0.02).clamp(0.0, 1.0); // 0 at the nose, 1 at the mouth
    let warp = |p: [f64; 3]| {
        let t = s(p[1]);
        let t = t * t * (3.0 - 2.0 * t);
        [
            p[0] * (1.0 + 0.3 * t),
            p[1] + 0.25 * t * (p[1] + 0.004),
            p[2],
        ]
    };
    let rest: Vec<[f64; 3]> = fixtures::MARKERS
        .iter()
        .map(|m| fixtures::surface(m.1, m.2, 1.0))
        .collect();
    let mut positions: Vec<[f64; 3]> = rest.iter().map(|&p| geom::scale(warp(p), 1e3)).collect();
    let mut truth = Vec::new();
    for e in fixtures::EXPRESSIONS {
        let d: Vec<[f64; 3]> = fixtures::MARKERS
            .iter()
            .map(|m| geom::scale(fixtures::expression_displacement(e, m.0, m.1), 1e-3))
            .collect();
        for (p, dk) in rest.iter().zip(&d) {
            positions.push(geom::scale(warp(geom::add(*p, *dk)), 1e3));
        }
        truth.push(d);
    }
    let frames = positions.len() / rest.len();
    let clip = facebake::io::mocap::MarkerClip {
        names: fixtures::MARKERS.iter().map(|m| m.0.to_string()).collect(),
        rate_hz: 60.0,
        units: Some(facebake::io::mocap::Units::Mm),
        present: vec![true; positions.len()],
        positions,
        warnings: Vec::new(),
    };
    assert_eq!(clip.frame_count(), frames);
    (clip, truth)
}

#[test]
fn fapu_normalization_undoes_a_performers_wider_mouth() {
    // Global alignment gives the performer's lower-face motion 30% too wide and 25% too
    // tall on the demo head; per-region FAPU ratios must take most of that error away.
    let (clip, truth) = wide_mouthed_performer();
    let names = clip.names.clone();
    let opts = util::clean_options(&names, &[]);
    let clean = facebake::clean::clean(&clip, &opts).unwrap();
    let target: Vec<[f64; 3]> = fixtures::MARKERS
        .iter()
        .map(|m| fixtures::surface(m.1, m.2, 1.0))
        .collect();
    let (xf, _) = facebake::retarget::align(
        &clean.neutral,
        &target,
        facebake::pipeline::recipe::Align::Similarity,
    )
    .unwrap();
    let aligned: Vec<[f64; 3]> = clean.neutral.iter().map(|&p| xf.apply(p)).collect();
    let rs = facebake::retarget::normalize::region_scales(&names, &aligned, &target).unwrap();
    let order: Vec<usize> = (0..names.len()).collect();
    let rms_mm = |disp: &[Vec<[f64; 3]>]| {
        let (mut sum, mut n) = (0.0, 0);
        for (frame, want) in disp[1..].iter().zip(&truth) {
            for (d, w) in frame.iter().zip(want) {
                sum += facebake::core::geom::dist(*d, *w).powi(2);
                n += 1;
            }
        }
        (sum / n as f64).sqrt() * 1e3
    };
    let global = rms_mm(&facebake::retarget::displacements(
        &clean, &order, &xf, None,
    ));
    let fapu = rms_mm(&facebake::retarget::displacements(
        &clean,
        &order,
        &xf,
        Some(&rs.matrices),
    ));
    util::note(&format!(
        "wide-mouthed performer: marker displacement RMS error {global:.3} mm (global) -> {fapu:.3} mm (fapu); ratios {:?}",
        rs.report.ratio
    ));
    assert!(rs.report.ratio.mw < 0.85, "{:?}", rs.report);
    assert!(fapu < 0.6 * global, "global {global} mm, fapu {fapu} mm");
}

#[test]
fn frames_written_as_solved_are_the_bytes_of_frames_held_until_export() {
    // NORMAL and TANGENT deltas formed from each f64 frame when it is solved, then the
    // frame dropped: the file is the one formed from every frame held in f64 (float and
    // quantized deltas).
    let frames = ("targets: keyshapes", "targets: frames");
    for (name, edits) in [
        ("frames-written", vec![frames]),
        ("frames-written-q", vec![frames, QUANTIZE[0]]),
    ] {
        let dir = temp_dir(name);
        let (written, held) = util::frames_written_and_held(&tangent_recipe(&dir, &edits), &dir);
        assert!(written.len() > 1 << 20, "{name}: {} bytes", written.len());
        assert!(written == held, "{name}: the written frames differ");
    }
}

#[test]
fn frames_mode_writes_one_target_per_frame_with_switching_weights() {
    let dir = temp_dir("frames");
    let recipe = demo_recipe(
        &dir,
        &[
            ("targets: keyshapes", "targets: frames"),
            (
                "      - { name: anger,     frames: [30, 99] }\n",
                "      - { name: anger,     frames: [45, 50] }\n",
            ),
        ],
    );
    let text = std::fs::read_to_string(&recipe).unwrap();
    // Keep only anger and surprise (short ranges).
    let text = text.replace("frames: [380, 449], apex: auto", "frames: [400, 403]");
    let text: String = text
        .lines()
        .filter(|l| {
            !["disgust", "fear", "happiness", "sadness"]
                .iter()
                .any(|n| l.contains(&format!("name: {n}")))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&recipe, text).unwrap();
    let (bytes, report) = glb_of(&recipe, &dir);
    assert_eq!(report.targets, 10);
    assert_eq!(report.target_names[0], "anger_0045");
    assert_eq!(report.target_names[9], "surprise_0403");
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let a = doc.animations().nth(1).unwrap();
    let r = a
        .channels()
        .next()
        .unwrap()
        .reader(|b| Some(&buffers[b.index()]));
    let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(w)) = r.read_outputs() else {
        panic!()
    };
    let w: Vec<f32> = w.into_f32().collect();
    assert_eq!(w.len(), 4 * 10);
    for key in 0..4 {
        for t in 0..10 {
            assert_eq!(w[key * 10 + t], if t == 6 + key { 1.0 } else { 0.0 });
        }
    }
}

#[test]
fn rbf_and_other_schemes_bake_too() {
    for edit in ["method: rbf", "weights: uniform", "weights: cotangent"] {
        let dir = temp_dir(&edit.replace([':', ' '], "_"));
        let from = if edit.starts_with("method") {
            "method: laplacian"
        } else {
            "weights: convex "
        };
        let recipe = demo_recipe(&dir, &[(from, &format!("{edit} "))]);
        let (bytes, report) = glb_of(&recipe, &dir);
        assert!(gltf::import_slice(&bytes).is_ok(), "{edit}");
        assert_eq!(report.targets, 6, "{edit}");
        // RBF interpolates the feature points exactly, but the demo's markers sit inside
        // triangles, where the written (per-vertex) field is interpolated linearly: the
        // residual is that interpolation error (exactness at vertices: tests/solve.rs).
        assert!(
            report.max_constraint_residual_mm < 1.5,
            "{edit}: {}",
            report.max_constraint_residual_mm
        );
    }
}

#[test]
fn gltf_output_writes_json_and_bin() {
    let dir = temp_dir("gltf-format");
    let recipe = demo_recipe(&dir, &[("format: glb", "format: gltf")]);
    let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let rep = bake::bake(&plan).unwrap();
    let gltf_path = dir.join("out/demo_head.gltf");
    assert!(dir.join("out/demo_head.bin").is_file());
    let (doc, _, _) = gltf::import(&gltf_path).unwrap();
    assert_eq!(doc.animations().count(), 6);
    assert_eq!(rep.characters[0].output, gltf_path.display().to_string());
    // no temporary files are left behind
    let leftovers: Vec<_> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A character whose name has a space: the .gltf names its buffer as a URI
/// (`demo%20head.bin`), which the gltf crate, `inspect` and `verify` all read back.
#[test]
fn gltf_output_of_a_name_with_a_space_escapes_its_buffer_uri() {
    let dir = temp_dir("gltf-space");
    let recipe = demo_recipe(
        &dir,
        &[
            ("format: glb", "format: gltf"),
            ("name: demo_head", "name: demo head"),
        ],
    );
    let out = dir.join("out");
    let plan = plan::load(&recipe, Some(&out)).unwrap();
    bake::bake(&plan).unwrap();
    let gltf_path = out.join("demo head.gltf");
    assert!(out.join("demo head.bin").is_file());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&gltf_path).unwrap()).unwrap();
    assert_eq!(json["buffers"][0]["uri"], "demo%20head.bin");
    let (doc, _, _) = gltf::import(&gltf_path).unwrap();
    assert_eq!(doc.animations().count(), 6);
    let (code, _, err) = crate::util::facebake(&["inspect", crate::util::s(&gltf_path)]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = crate::util::facebake(&[
        "verify",
        crate::util::s(&recipe),
        "--out",
        crate::util::s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn filled_gaps_stay_close_to_the_truth() {
    // Delete random runs of samples (1 to 45 frames, about 6% of the samples) from the
    // synthetic capture, clean, and compare every filled sample with the deleted truth.
    let truth = facebake::io::mocap::load(&fixture_dir().join("demo_expressions.trc")).unwrap();
    let mut holed = truth.clone();
    let m = truth.names.len();
    let frames = truth.frame_count();
    let r = util::noise(42, 400);
    let mut deleted = Vec::new();
    for g in 0..60 {
        let k = ((r[3 * g] + 1.0) * 0.5 * m as f64) as usize % m;
        if fixtures::STABLE_MARKERS.contains(&truth.names[k].as_str()) {
            continue;
        }
        let len = 1 + ((r[3 * g + 1] + 1.0) * 22.0) as usize;
        let start = 40 + ((r[3 * g + 2] + 1.0) * 0.5 * (frames - 100) as f64) as usize;
        for f in start..(start + len).min(frames - 1) {
            if truth.present[f * m + k] {
                holed.present[f * m + k] = false;
                deleted.push((f, k));
            }
        }
    }
    let names = truth.names.clone();
    let stable: Vec<String> = fixtures::STABLE_MARKERS
        .iter()
        .map(|s| s.to_string())
        .collect();
    let opts = |clip: &facebake::io::mocap::MarkerClip| {
        facebake::clean::clean(clip, &util::clean_options(&names, &stable)).unwrap()
    };
    let want = opts(&truth);
    let got = opts(&holed);
    assert!(
        got.report.interpolated_samples > 0 && got.report.rigid_filled_samples > 0,
        "{:?}",
        got.report
    );
    let (mut sum, mut worst) = (0.0, 0.0f64);
    for &(f, k) in &deleted {
        let e = facebake::core::geom::dist(got.frames[f][k], want.frames[f][k]) * 1e3;
        sum += e * e;
        worst = worst.max(e);
    }
    let rms = (sum / deleted.len() as f64).sqrt();
    util::note(&format!(
        "gap filling: {} deleted samples ({} interpolated, {} rigid): RMS error {rms:.3} mm, max {worst:.3} mm",
        deleted.len(),
        got.report.interpolated_samples,
        got.report.rigid_filled_samples
    ));
    // The capture's expressions move markers up to 14 mm in 20 frames. Measured here:
    // 0.49 mm RMS, 2.3 mm at worst (gaps up to 45 frames across expression onsets; the
    // rigid group without its end-offset correction gave 0.96 / 4.5 mm).
    assert!(rms < 0.6, "fill RMS {rms} mm");
    assert!(worst < 3.0, "fill max {worst} mm");
}

/// The demo head written as an OBJ in units of `per_unit` metres (same vertex order), its
/// marker map's points in those units too, and a demo recipe for it with `units_line`
/// (e.g. `units: cm`) on the character, or none.
fn scaled_head_recipe(dir: &Path, per_unit: f64, units_line: Option<&str>) -> PathBuf {
    let head = fixtures::head_mesh(fixtures::HEAD_NU, fixtures::HEAD_NV);
    let k = 1.0 / per_unit;
    let mut obj = String::new();
    for p in &head.positions {
        obj += &format!("v {} {} {}\n", p[0] * k, p[1] * k, p[2] * k);
    }
    for t in &head.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(dir.join("head.obj"), obj).unwrap();
    let map = std::fs::read_to_string(fixture_dir().join("demo_head.markers.yaml")).unwrap();
    let mut scaled_map = String::new();
    for line in map.lines() {
        if let Some((head, rest)) = line.split_once("point: [") {
            let (nums, tail) = rest.split_once(']').unwrap();
            let v: Vec<String> = nums
                .split(',')
                .map(|x| format!("{}", x.trim().parse::<f64>().unwrap() * k))
                .collect();
            scaled_map += &format!("{head}point: [{}]{tail}\n", v.join(", "));
        } else {
            scaled_map += &format!("{line}\n");
        }
    }
    std::fs::write(dir.join("map.yaml"), scaled_map).unwrap();
    let units = units_line.map_or(String::new(), |u| format!("    {u}\n"));
    let recipe = demo_recipe(dir, &[("    node: Head ", &format!("{units}    #"))]);
    let text = std::fs::read_to_string(&recipe).unwrap();
    let text = text
        .replace(
            fixture_dir().join("demo_head.glb").to_str().unwrap(),
            dir.join("head.obj").to_str().unwrap(),
        )
        .replace(
            fixture_dir()
                .join("demo_head.markers.yaml")
                .to_str()
                .unwrap(),
            dir.join("map.yaml").to_str().unwrap(),
        );
    std::fs::write(&recipe, text).unwrap();
    recipe
}

/// The warnings about the markers' span in the scene.
fn span_warnings(r: &facebake::pipeline::report::CharacterReport) -> Vec<String> {
    r.warnings
        .iter()
        .filter(|w| w.contains("the markers span"))
        .cloned()
        .collect()
}

#[test]
fn obj_target_in_cm_with_point_markers_bakes_like_the_glb() {
    // The demo head written as an OBJ in centimetres (same vertex order), its marker map's
    // points in centimetres too: the bake must match the glTF bake of the same head.
    let dir = temp_dir("obj-cm");
    let recipe = scaled_head_recipe(&dir, 0.01, Some("units: cm"));
    let (obj_bytes, obj_report) = glb_of(&recipe, &dir);
    assert!(
        obj_report
            .warnings
            .iter()
            .all(|w| !w.contains("from the surface")),
        "{:?}",
        obj_report.warnings
    );
    let glb_recipe = demo_recipe(&temp_dir("obj-cm-ref"), &[]);
    let (ref_bytes, _) = glb_of(&glb_recipe, &dir);
    // Vertex order differs (the OBJ path makes one glTF vertex per distinct corner):
    // compare the deltas of vertices at the same place (positions rounded to 1 um).
    let by_position = |bytes: &[u8]| -> std::collections::BTreeMap<[i64; 3], Vec<[f32; 3]>> {
        let (doc, buffers, _) = gltf::import_slice(bytes).unwrap();
        let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
        let r = prim.reader(|b| Some(&buffers[b.index()]));
        let pos: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
        let targets: Vec<Vec<[f32; 3]>> = r
            .read_morph_targets()
            .map(|(p, _, _)| p.unwrap().collect())
            .collect();
        pos.iter()
            .enumerate()
            .map(|(i, p)| {
                (
                    p.map(|c| (c as f64 * 1e6).round() as i64),
                    targets.iter().map(|t| t[i]).collect(),
                )
            })
            .collect()
    };
    let (a, b) = (by_position(&obj_bytes), by_position(&ref_bytes));
    assert_eq!(a.len(), b.len(), "both files hold the same surface points");
    let mut worst = 0.0f32;
    for (key, da) in &a {
        let db = b.get(key).expect("same positions in both files");
        assert_eq!(da.len(), 6);
        for (x, y) in da.iter().zip(db) {
            for c in 0..3 {
                worst = worst.max((x[c] - y[c]).abs());
            }
        }
    }
    assert!(
        worst < 2e-6,
        "OBJ (cm) and glb (m) bakes differ by {worst} m"
    );

    // Metres per unit as a number: the same bytes as the named unit.
    let numeric = demo_recipe_text_replace(&recipe, "    units: cm\n", "    units: 0.01\n");
    std::fs::write(&recipe, numeric).unwrap();
    assert!(
        glb_of(&recipe, &dir).0 == obj_bytes,
        "`units: 0.01` bakes as `units: cm`"
    );

    // Without `units` the same OBJ is read as metres: a face 100 times its size, which the
    // report says (the demo head's markers span 0.13 m; read as metres, 13.3 m), with the
    // unit that makes it the performer's size.
    assert_eq!(span_warnings(&obj_report), Vec::<String>::new());
    std::fs::write(
        &recipe,
        demo_recipe_text_replace(&recipe, "    units: 0.01\n", ""),
    )
    .unwrap();
    let (_, metres_report) = glb_of(&recipe, &dir);
    let warned = span_warnings(&metres_report);
    assert_eq!(warned.len(), 1, "{:?}", metres_report.warnings);
    assert!(
        warned[0].starts_with("the markers span 13.")
            && warned[0].contains("m in the scene")
            && warned[0].ends_with(
                "set the mesh's `units` (`units: cm` makes its face about the performer's size)"
            ),
        "{}",
        warned[0]
    );
}

/// The recipe's text with `from` (which it must hold) replaced by `to`.
fn demo_recipe_text_replace(recipe: &Path, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(recipe).unwrap();
    assert!(text.contains(from), "{text}");
    text.replace(from, to)
}

#[test]
fn a_mesh_in_no_named_unit_gets_a_number_that_fits() {
    // A scan whose unit is 5.9 cm (as Lee Perry-Smith's): read as metres its face is 17
    // times too big, and no named unit fits; the warning gives metres per unit, and with
    // that number the face is the performer's size (no warning).
    let dir = temp_dir("obj-odd-units");
    let recipe = scaled_head_recipe(&dir, 0.059, None);
    let (_, report) = glb_of(&recipe, &dir);
    let warned = span_warnings(&report);
    assert_eq!(warned.len(), 1, "{:?}", report.warnings);
    let per_unit: f64 = warned[0]
        .split_once("(`units: ")
        .and_then(|(_, rest)| rest.split_once("`, metres per unit"))
        .map(|(x, _)| x.parse().unwrap())
        .unwrap_or_else(|| panic!("no number suggested: {}", warned[0]));
    // The demo capture's performer has a face 9% larger than the demo head's (the head
    // in cm read as metres is told `units: cm`, which the number for it, 0.0109, rounds to).
    assert!(
        (1.0..1.2).contains(&(per_unit / 0.059)),
        "suggested {per_unit} for a unit of 0.059 m"
    );
    let recipe = scaled_head_recipe(&dir, 0.059, Some(&format!("units: {per_unit}")));
    let (_, report) = glb_of(&recipe, &dir);
    assert_eq!(span_warnings(&report), Vec::<String>::new());
}

#[test]
fn head_motion_is_written_as_the_nodes_rotation_and_translation() {
    // The synthetic performer's head turns by a few degrees and sways by ~1 cm. With
    // `head_motion: true` every clip's animation also moves the Head node by that motion,
    // brought onto the demo head: rotation R0ᵀ Rf and translation R0ᵀ (sway_f - sway_0)
    // scaled by 1/1.08 (mm -> m), where frame 0 is the neutral.
    let dir = temp_dir("head_motion");
    let recipe = demo_recipe(
        &dir,
        &[(
            "animations: true ",
            "animations: true\n  head_motion: true ",
        )],
    );
    let (bytes, report) = glb_of(&recipe, &dir);
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let (r0, s0) = fixtures::head_pose(0);
    let mut worst_deg: f64 = 0.0;
    let mut worst_mm: f64 = 0.0;
    for (anim, clip) in doc.animations().zip(&report.clips) {
        let mut rotations = None;
        let mut translations = None;
        for ch in anim.channels() {
            assert_eq!(ch.target().node().name(), Some("Head"));
            let reader = ch.reader(|b| Some(&buffers[b.index()]));
            match reader.read_outputs().unwrap() {
                gltf::animation::util::ReadOutputs::Rotations(r) => {
                    rotations = Some(r.into_f32().collect::<Vec<_>>())
                }
                gltf::animation::util::ReadOutputs::Translations(t) => {
                    translations = Some(t.collect::<Vec<_>>())
                }
                _ => {}
            }
        }
        let (rotations, translations) = (rotations.unwrap(), translations.unwrap());
        assert_eq!(rotations.len(), clip.frames);
        for (i, (q, t)) in rotations.iter().zip(&translations).enumerate().step_by(7) {
            let row = clip.clean.first_frame + i;
            let (rf, sf) = fixtures::head_pose(row);
            let want_r = facebake::core::geom::mat_mul(&facebake::core::geom::transpose(&r0), &rf);
            let got_r = facebake::core::geom::quaternion_matrix(q.map(f64::from));
            let diff =
                facebake::core::geom::mat_mul(&facebake::core::geom::transpose(&want_r), &got_r);
            worst_deg = worst_deg.max(facebake::core::geom::rotation_angle(&diff).to_degrees());
            let want_t = facebake::core::geom::scale(
                facebake::core::geom::mat_vec(
                    &facebake::core::geom::transpose(&r0),
                    facebake::core::geom::sub(sf, s0),
                ),
                1e-3 / fixtures::PERFORMER_SCALE,
            );
            // Where the motion takes the face: the markers' places on the demo head.
            for m in fixtures::MARKERS {
                let p = fixtures::surface(m.1, m.2, 1.0);
                let want =
                    facebake::core::geom::add(facebake::core::geom::mat_vec(&want_r, p), want_t);
                let got = facebake::core::geom::add(
                    facebake::core::geom::mat_vec(&got_r, p),
                    t.map(f64::from),
                );
                worst_mm = worst_mm.max(facebake::core::geom::dist(got, want) * 1e3);
            }
        }
    }
    util::note(&format!(
        "head motion on the demo head: worst rotation error {worst_deg:.3} deg, worst error at a face marker {worst_mm:.3} mm"
    ));
    assert!(worst_deg < 0.25, "{worst_deg} deg");
    assert!(worst_mm < 0.4, "{worst_mm} mm");
}

#[test]
fn basis_mode_plays_every_solved_frame_within_its_tolerance() {
    // Reference: `targets: frames` stores every solved frame as a target (f32, deltas
    // under zero_below_mm = 1 um zeroed).
    let fdir = temp_dir("basis-ref");
    let (fbytes, frep) = glb_of(
        &demo_recipe(&fdir, &[("targets: keyshapes", "targets: frames"), LINEAR]),
        &fdir,
    );
    let solved = util::read_morphs(&fbytes).targets;
    let dir = temp_dir("basis");
    let tol_mm = 0.3;
    let recipe = basis_recipe(&dir, tol_mm);
    let run = |threads: usize| glb_with_threads(&recipe, &dir, threads);
    let (bytes, rep) = run(2);
    assert!(
        bytes == run(1).0,
        "basis bytes differ between 1 and 2 threads"
    );
    let b = rep.basis.as_ref().expect("basis report");
    let m = util::read_morphs(&bytes);
    let k = m.targets.len();
    assert_eq!(k, rep.targets);
    assert_eq!(k, b.components + usize::from(b.offset_target));
    assert!(
        k > 0 && k < solved.len() / 4,
        "{k} targets for {} frames",
        solved.len()
    );
    assert_eq!(rep.target_names[0], "pc_00");
    assert!(b.max_error_mm <= tol_mm && b.bound_mm <= tol_mm, "{b:?}");
    // Independently: every frame of every clip, played from the file's own targets and
    // keys, against the solved frame.
    let mut worst = 0.0f64;
    let mut offset = 0;
    for (clip, (name, times, weights)) in frep.clips.iter().zip(&m.animations) {
        assert_eq!(&clip.name, name);
        assert!(weights.iter().all(|w| (0.0..=1.0).contains(w)));
        for f in 0..clip.frames {
            let w = util::sample_weights(times, weights, (f as f64 / 60.0) as f32);
            for (i, want) in solved[offset + f].iter().enumerate() {
                let p: Vec<f64> = (0..3)
                    .map(|c| (0..k).map(|t| w[t] * m.targets[t][i][c] as f64).sum())
                    .collect();
                let e = (0..3)
                    .map(|c| (p[c] - want[c] as f64).powi(2))
                    .sum::<f64>()
                    .sqrt();
                worst = worst.max(e);
            }
        }
        offset += clip.frames;
    }
    assert_eq!(offset, solved.len());
    // The reference itself is off by up to 1 um (zeroed deltas).
    assert!(
        worst * 1e3 <= tol_mm + 1e-3,
        "played {worst} m from a solve"
    );
    assert!(
        (worst * 1e3 - b.max_error_mm).abs() <= 2e-3 + b.storage_bound_mm,
        "independent {} mm vs reported {} mm",
        worst * 1e3,
        b.max_error_mm
    );
}

#[test]
fn quantized_deltas_decode_within_half_a_step_and_the_rest_shape_is_unchanged() {
    let fdir = temp_dir("quantize-ref");
    let (fbytes, frep) = glb_of(&demo_recipe(&fdir, &[]), &fdir);
    let dir = temp_dir("quantize");
    let recipe = demo_recipe(&dir, QUANTIZE);
    let run = |threads: usize| glb_with_threads(&recipe, &dir, threads);
    let (bytes, rep) = run(2);
    assert!(
        bytes == run(1).0,
        "quantized bytes differ between 1 and 2 threads"
    );
    assert!(frep.quantization.is_none());
    let q = rep.quantization.as_ref().expect("quantization report");
    assert!(q.quantized_accessors >= 6, "{q:?}");
    assert!(
        q.max_error_mm > 0.0 && q.max_error_mm <= q.bound_mm,
        "{q:?}"
    );
    assert!(q.bound_mm < 1e-3, "{q:?}");
    assert!(
        rep.output_bytes < frep.output_bytes,
        "{} vs {}",
        rep.output_bytes,
        frep.output_bytes
    );

    let f = util::decode_morphs(&fbytes);
    let d = util::decode_morphs(&bytes);
    assert_eq!(f.scale, 1.0);
    assert!(
        d.scale < 1e-5 && d.scale.log2().fract() == 0.0,
        "step {}",
        d.scale
    );
    // The rest shape to the bit (the step is a power of two).
    assert!(d.base == f.base, "the quantized file moved the rest shape");
    assert!(d.position_types.contains(&gltf::accessor::DataType::I16));
    assert_eq!(d.targets.len(), f.targets.len());
    let half = d.scale / 2.0 * (1.0 + 1e-6);
    for (a, b) in d.targets.iter().zip(&f.targets) {
        for (x, y) in a.iter().zip(b) {
            for c in 0..3 {
                assert!((x[c] - y[c]).abs() <= half, "{x:?} vs {y:?}");
            }
        }
    }
    assert_eq!(d.normals.len(), f.normals.len());
    for (a, b) in d.normals.iter().zip(&f.normals) {
        for (x, y) in a.iter().zip(b) {
            for c in 0..3 {
                assert!(
                    (x[c] - y[c]).abs() <= 0.5 / 32767.0 + 1e-7,
                    "{x:?} vs {y:?}"
                );
            }
        }
    }
    let g = gltf::Gltf::from_slice_without_validation(&bytes).unwrap();
    let used: Vec<&str> = g.extensions_used().collect();
    let required: Vec<&str> = g.extensions_required().collect();
    assert_eq!(used, ["KHR_mesh_quantization"]);
    assert_eq!(required, ["KHR_mesh_quantization"]);
    let fg = gltf::Gltf::from_slice(&fbytes).unwrap();
    assert_eq!(fg.extensions_used().count(), 0);
}

#[test]
fn tangent_deltas_keep_tangents_unit_and_orthogonal_to_the_deformed_normals() {
    let dir = temp_dir("tangents");
    let (bytes, rep) = glb_of(&tangent_recipe(&dir, &[]), &dir);
    assert!(
        rep.warnings
            .iter()
            .any(|w| w.contains("x 3 attributes = 18")),
        "{:?}",
        rep.warnings
    );
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let r = prim.reader(|b| Some(&buffers[b.index()]));
    let n0: Vec<[f32; 3]> = r.read_normals().unwrap().collect();
    let t0: Vec<[f32; 4]> = r.read_tangents().unwrap().collect();
    let mut moved = 0;
    let mut targets = 0;
    for (_, dn, dt) in r.read_morph_targets() {
        targets += 1;
        let dn: Vec<[f32; 3]> = dn.unwrap().collect();
        let dt: Vec<[f32; 3]> = dt.expect("a TANGENT delta").collect();
        for i in 0..n0.len() {
            let t: Vec<f64> = (0..3).map(|c| (t0[i][c] + dt[i][c]) as f64).collect();
            let n: Vec<f64> = (0..3).map(|c| (n0[i][c] + dn[i][c]) as f64).collect();
            let len = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let dot: f64 = t.iter().zip(&n).map(|(a, b)| a * b).sum();
            assert!(
                (len(&t) - 1.0).abs() < 1e-3,
                "vertex {i}: |t| = {}",
                len(&t)
            );
            assert!(dot.abs() / len(&n) < 1e-3, "vertex {i}: t·n = {dot}");
            moved += usize::from(dt[i] != [0.0; 3]);
        }
    }
    assert_eq!(targets, 6);
    assert!(moved > 1000, "only {moved} tangent deltas are non-zero");
    // Quantized, the same deltas decode within a code.
    let (qbytes, _) = glb_of(&tangent_recipe(&dir, QUANTIZE), &dir);
    let g = gltf::Gltf::from_slice_without_validation(&qbytes).unwrap();
    let acc = g.meshes().next().unwrap().primitives().next().unwrap();
    let types: Vec<_> = acc
        .morph_targets()
        .map(|t| {
            (
                t.tangents().unwrap().data_type(),
                t.tangents().unwrap().normalized(),
            )
        })
        .collect();
    assert!(
        types.contains(&(gltf::accessor::DataType::I16, true)),
        "{types:?}"
    );
}

/// The mocap files are read and cleaned while the target is loaded and factored
/// (src/pipeline/bake/mod.rs); the error reported is still the one a bake step by step would meet
/// first: the mocap file's before the mesh's, the mesh's before a clip's. A broken file
/// is one error, not one per clip that reads it (it was six for the demo recipe).
#[test]
fn overlapped_steps_report_the_first_error_in_pipeline_order() {
    let dir = temp_dir("bake_error_order");
    let fixtures = fixture_dir();
    let bad_glb = dir.join("broken.glb");
    std::fs::write(&bad_glb, b"glTF but not really").unwrap();
    let bad_trc = dir.join("broken.trc");
    std::fs::write(
        &bad_trc,
        "PathFileType\t4\t(X/Y/Z)\tbroken.trc\nnot a header\n",
    )
    .unwrap();
    let glb = fixtures.join("demo_head.glb");
    let trc = fixtures.join("demo_expressions.trc");
    let error_of = |edits: &[(&str, &str)]| {
        let recipe = demo_recipe(&dir, edits);
        let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
        match bake::bake_in_memory(&plan) {
            Ok(_) => panic!("the bake of {edits:?} succeeded"),
            Err(e) => e.to_string(),
        }
    };
    let (glb, trc) = (glb.to_str().unwrap(), trc.to_str().unwrap());
    let (bad_glb, bad_trc) = (bad_glb.to_str().unwrap(), bad_trc.to_str().unwrap());

    let both = error_of(&[(glb, bad_glb), (trc, bad_trc)]);
    // Reported once, though six clips read the file.
    assert_eq!(both.matches("broken.trc").count(), 1, "{both}");
    assert!(!both.contains("broken.glb"), "{both}");

    let mesh_and_clip = error_of(&[(glb, bad_glb), ("[380, 449]", "[380, 99999]")]);
    assert!(mesh_and_clip.contains("broken.glb"), "{mesh_and_clip}");
    assert!(!mesh_and_clip.contains("surprise"), "{mesh_and_clip}");

    let clip = error_of(&[("[380, 449]", "[380, 99999]")]);
    assert!(
        clip.contains("surprise") && clip.contains("99999"),
        "{clip}"
    );
}

#[test]
fn a_marker_the_capture_lacks_is_one_error_for_every_clip_that_reads_it() {
    // The demo's six clips read one file. A mapped marker and a stable marker it does not
    // have were reported once per clip (twelve errors, the stable one with the file's 41
    // names each time): now once each, naming the clips, with the near name.
    let dir = temp_dir("missing-markers");
    let map = std::fs::read_to_string(fixture_dir().join("demo_head.markers.yaml")).unwrap();
    assert!(map.contains("\n  Chin: "));
    std::fs::write(dir.join("map.yaml"), map.replace("\n  Chin: ", "\n  Chn: ")).unwrap();
    let fixture_map = fixture_dir().join("demo_head.markers.yaml");
    let recipe = demo_recipe(
        &dir,
        &[
            (
                fixture_map.to_str().unwrap(),
                dir.join("map.yaml").to_str().unwrap(),
            ),
            (
                "stable_markers: [ForeHead_M,",
                "stable_markers: [ForeHed_M,",
            ),
        ],
    );
    let plan = plan::load(&recipe, Some(&dir)).unwrap();
    let lines = |e: facebake::core::error::Error| -> Vec<String> {
        match e {
            facebake::core::error::Error::Many(all) => all.iter().map(|e| e.to_string()).collect(),
            e => vec![e.to_string()],
        }
    };
    let clips = "(clips anger, disgust, fear, happiness, sadness, surprise)";
    for (what, errors) in [
        ("check", lines(bake::check(&plan).unwrap_err())),
        ("bake", lines(bake::bake_in_memory(&plan).err().unwrap())),
    ] {
        assert_eq!(errors.len(), 2, "{what}: {errors:#?}");
        let mapped = &errors[0];
        assert!(
            mapped.starts_with("character `demo_head`, marker `Chn`: mapped in ")
                && mapped.contains(clips)
                && mapped.ends_with("; did you mean `Chin`?"),
            "{what}: {mapped}"
        );
        let stable = &errors[1];
        assert!(
            stable.contains(": expressions[0].stable_markers: marker `ForeHed_M` is not in ")
                && stable.contains(clips)
                && stable.ends_with("; did you mean `ForeHead_M`?"),
            "{what}: {stable}"
        );
    }
}

/// The demo recipe with `edits`, baked in memory in its own folder `d`.
fn demo_in(
    d: &Path,
    edits: &[(&str, &str)],
) -> (Vec<u8>, facebake::pipeline::report::CharacterReport) {
    std::fs::create_dir_all(d).unwrap();
    glb_of(&demo_recipe(d, edits), d)
}

#[test]
fn the_jaw_bulge_is_on_for_keyshapes_and_frames_and_told_where_it_cannot_apply() {
    let dir = temp_dir("jaw-bulge-modes");
    let bake_with = |name: &str, edits: &[(&str, &str)]| demo_in(&dir.join(name), edits);
    let set = |g: &str| format!("  jaw_bulge: {g}\n  constraint_weight:");
    let told = |r: &facebake::pipeline::report::CharacterReport, what: &str| {
        r.warnings.iter().filter(|w| w.starts_with(what)).count()
    };
    // The demo clips open the jaw (fear, surprise): on by default, 0 turns it off.
    for (mode, edit) in [
        ("k", ("targets: keyshapes", "targets: keyshapes")),
        ("f", ("targets: keyshapes", "targets: frames   ")),
    ] {
        let (default, rep) = bake_with(&format!("{mode}-default"), &[edit]);
        let (off, off_rep) = bake_with(
            &format!("{mode}-off"),
            &[edit, ("  constraint_weight:", &set("0"))],
        );
        let (on, _) = bake_with(
            &format!("{mode}-on"),
            &[edit, ("  constraint_weight:", &set("0.3"))],
        );
        assert!(default == on && default != off, "{mode}: default is 0.3");
        let moved = rep
            .jaw_bulge_vertices
            .expect("the bulge's vertices are reported");
        assert!(moved > 0 && moved < rep.welded_vertices, "{moved}");
        assert_eq!(off_rep.jaw_bulge_vertices, None);
        assert_eq!(told(&rep, "solve.jaw_bulge"), 0, "{:?}", rep.warnings);
    }
    // Basis: it cannot apply; set, it is told.
    let basis = ("targets: keyshapes", "targets: basis    ");
    let (_, quiet) = bake_with("b-default", &[basis]);
    let (_, warned) = bake_with("b-set", &[basis, ("  constraint_weight:", &set("0.3"))]);
    assert_eq!(
        (
            told(&quiet, "solve.jaw_bulge"),
            told(
                &warned,
                "solve.jaw_bulge: 0.3 is not applied with `targets: basis`"
            )
        ),
        (0, 1),
        "{:?}",
        warned.warnings
    );
    assert_eq!(warned.jaw_bulge_vertices, None);
}

#[test]
fn the_incompressible_skin_is_on_for_keyshapes_off_for_frames_and_told_for_basis() {
    let dir = temp_dir("incompressible-modes");
    let bake_with = |name: &str, edits: &[(&str, &str)]| demo_in(&dir.join(name), edits);
    let set = |nu: &str| format!("  incompressible: {nu}\n  constraint_weight:");
    // Keyshapes: on unless set to 0 (the back of the demo head lies past the markers).
    let (default, _) = bake_with("k-default", &[]);
    let (off, _) = bake_with("k-off", &[("  constraint_weight:", &set("0"))]);
    let (on, _) = bake_with("k-on", &[("  constraint_weight:", &set("0.01"))]);
    assert!(
        default == on && default != off,
        "keyshapes: default is 0.01"
    );
    // Frames: off unless set (without the rotation step, which costs a solve a frame).
    let frames = ("targets: keyshapes", "targets: frames   ");
    let no_rotations = (
        "  constraint_weight:",
        "  rotations: 0\n  constraint_weight:",
    );
    let (default, _) = bake_with("f-default", &[frames, no_rotations]);
    let (off, _) = bake_with(
        "f-off",
        &[frames, no_rotations, ("  constraint_weight:", &set("0"))],
    );
    assert!(default == off, "frames: default is off");
    // Basis: it cannot apply; set, it is told.
    let basis = ("targets: keyshapes", "targets: basis    ");
    let told = |r: &facebake::pipeline::report::CharacterReport| {
        r.warnings
            .iter()
            .filter(|w| w.starts_with("solve.incompressible: 0.01 is not applied"))
            .count()
    };
    let (_, quiet) = bake_with("b-default", &[basis]);
    let (_, warned) = bake_with("b-set", &[basis, ("  constraint_weight:", &set("0.01"))]);
    assert_eq!(
        (told(&quiet), told(&warned)),
        (0, 1),
        "{:?}",
        warned.warnings
    );
}

#[test]
fn a_clean_error_names_the_clip_and_keeps_the_stage_error_as_its_source() {
    let dir = temp_dir("clean-error-source");
    let recipe = demo_recipe(&dir, &[("frames: [240, 309]", "frames: [240, 99999]")]);
    let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let err = bake::bake(&plan).unwrap_err();
    assert!(
        matches!(&err, facebake::Error::Clean { clip, .. } if clip == "happiness"),
        "{err:?}"
    );
    let source = std::error::Error::source(&err).expect("the clean stage's error");
    assert_eq!(
        source.downcast_ref::<facebake::clean::CleanError>(),
        Some(&facebake::clean::CleanError::FramesOutside {
            first: 240,
            last: 99999,
            total: 450
        })
    );
    assert!(
        err.to_string().starts_with(
            "clip `happiness`: frames [240, 99999] are outside the file, which has 450 frames"
        ),
        "{err}"
    );
    assert!(!dir.join("out").exists(), "nothing is written");
}

/// The demo's capture and map with every marker renamed `P00`, `P01`, ... (in name order, so
/// the solve sees the markers in the same order), the map's entries given `as:` their old
/// names or not; the demo recipe reading them.
fn renamed_layout_recipe(dir: &Path, with_as: bool) -> PathBuf {
    let map = std::fs::read_to_string(fixture_dir().join("demo_head.markers.yaml")).unwrap();
    let entries: Vec<(&str, &str)> = map
        .lines()
        .filter_map(|l| l.strip_prefix("  ")?.split_once(": "))
        .collect();
    let mut names: Vec<&str> = entries.iter().map(|(n, _)| *n).collect();
    names.sort_unstable();
    let new = |n: &str| format!("P{:02}", names.iter().position(|m| *m == n).unwrap());
    let mut out = String::from("markers:\n");
    for (n, body) in &entries {
        let body = body
            .trim()
            .trim_start_matches('{')
            .trim_end_matches('}')
            .trim();
        let role = if with_as {
            format!(", as: {n}")
        } else {
            String::new()
        };
        out += &format!("  {}: {{ {body}{role} }}\n", new(n));
    }
    std::fs::write(dir.join("map.yaml"), out).unwrap();
    let trc = std::fs::read_to_string(fixture_dir().join("demo_expressions.trc")).unwrap();
    let mut lines: Vec<String> = trc.lines().map(str::to_string).collect();
    lines[3] = lines[3]
        .split('\t')
        .map(|c| {
            if names.contains(&c) {
                new(c)
            } else {
                c.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\t");
    std::fs::write(dir.join("take.trc"), lines.join("\n") + "\n").unwrap();
    let stable = ["ForeHead_M", "ForeHead_L", "ForeHead_R", "NoseTop"].map(new);
    let fixture = |f: &str| fixture_dir().join(f).to_str().unwrap().to_string();
    demo_recipe(
        dir,
        &[
            (&fixture("demo_head.markers.yaml"), "map.yaml"),
            (&fixture("demo_expressions.trc"), "take.trc"),
            (
                "[ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]",
                &format!("[{}]", stable.join(", ")),
            ),
        ],
    )
}

#[test]
fn a_map_of_another_layout_gets_the_lip_and_jaw_refinements_through_as() {
    let dir = temp_dir("other-layout");
    let (reference, rep) = demo_in(&dir.join("ref"), &[]);
    let bake_renamed = |name: &str, with_as: bool| {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        glb_of(&renamed_layout_recipe(&d, with_as), &d)
    };
    let told = |r: &facebake::pipeline::report::CharacterReport| {
        r.warnings
            .iter()
            .filter(|w| w.contains("has a name of the 41-marker layout"))
            .count()
    };
    // The demo's names: the lip pull and the jaw bulge hold vertices, nothing is told.
    assert!(rep.lip_pull_vertices.is_some_and(|n| n > 0), "{rep:?}");
    assert!(rep.jaw_bulge_vertices.is_some_and(|n| n > 0));
    assert_eq!(told(&rep), 0, "{:?}", rep.warnings);
    // Names the layout does not know: neither applies, and the bake says so once.
    let (plain, plain_rep) = bake_renamed("plain", false);
    assert_eq!(plain_rep.lip_pull_vertices, Some(0));
    assert_eq!(plain_rep.jaw_bulge_vertices, None);
    assert_eq!(told(&plain_rep), 1, "{:?}", plain_rep.warnings);
    assert_ne!(plain, reference);
    // The same names, each with `as:` its 41-marker name: the demo's bytes.
    let (with_as, as_rep) = bake_renamed("as", true);
    assert_eq!(told(&as_rep), 0, "{:?}", as_rep.warnings);
    assert_eq!(as_rep.lip_pull_vertices, rep.lip_pull_vertices);
    assert!(with_as == reference, "`as:` bakes the demo's bytes");
    // An `as:` the layout does not have is an error that names the marker.
    let d = dir.join("bad");
    std::fs::create_dir_all(&d).unwrap();
    let recipe = renamed_layout_recipe(&d, true);
    let map = std::fs::read_to_string(d.join("map.yaml")).unwrap();
    std::fs::write(
        d.join("map.yaml"),
        map.replace("as: Mouth_Up }", "as: Mouth_Top }"),
    )
    .unwrap();
    let plan = plan::load(&recipe, Some(&d)).unwrap();
    let e = bake::bake_in_memory(&plan)
        .err()
        .expect("a bad `as:` fails")
        .to_string();
    assert!(
        e.contains("`as: Mouth_Top` is not a marker of the 41-marker layout"),
        "{e}"
    );
}

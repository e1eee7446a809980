//! Template expression sets: a template face's shapes cloned onto a character, one
//! morph target per shape, named as the template or in an ARKit convention.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::util::{self, V3, facebake, fixtures, glb_parts, read_morphs, s, temp_dir};

/// The demo head's welded surface and its marker points (mesh space, metres): `point:`
/// markers as the map gives them, `vertex:` markers at their vertex.
fn demo_face() -> (Vec<V3>, Vec<[u32; 3]>, BTreeMap<String, V3>) {
    let select = facebake::io::mesh::gltf_load::MeshSelect {
        node: Some("Head".into()),
        ..Default::default()
    };
    let asset =
        facebake::io::mesh::gltf_load::load(&fixtures().join("demo_head.glb"), &select, 1.0)
            .unwrap();
    let mesh = asset.mesh;
    let text = std::fs::read_to_string(fixtures().join("demo_head.markers.yaml")).unwrap();
    let mut points = BTreeMap::new();
    for line in text.lines() {
        let Some((name, rest)) = line.trim().split_once(": { ") else {
            continue;
        };
        let p = if let Some(v) = rest.strip_prefix("vertex: ") {
            let v: usize = v.trim_end_matches(" }").parse().unwrap();
            mesh.positions[mesh.vertex_to_weld[v] as usize]
        } else {
            let nums: Vec<f64> = rest
                .trim_start_matches("point: [")
                .split(']')
                .next()
                .unwrap()
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            [nums[0], nums[1], nums[2]]
        };
        points.insert(name.to_string(), p);
    }
    assert_eq!(points.len(), 41, "the demo map has 41 markers");
    (mesh.positions, mesh.triangles, points)
}

fn demo_points() -> BTreeMap<String, V3> {
    demo_face().2
}

/// A smooth bump: `amount` (m) at `centre`, Gaussian of width `sigma` (m).
struct Bump {
    centre: V3,
    amount: V3,
    sigma: f64,
}

impl Bump {
    fn at(&self, p: V3) -> V3 {
        let d2: f64 = (0..3).map(|i| (p[i] - self.centre[i]).powi(2)).sum();
        let g = (-d2 / (2.0 * self.sigma * self.sigma)).exp();
        self.amount.map(|a| a * g)
    }
}

/// The template's shapes: name → bumps (metres).
fn shapes(points: &BTreeMap<String, V3>) -> Vec<(&'static str, Vec<Bump>)> {
    let b = |m: &str, amount: V3, sigma: f64| Bump {
        centre: points[m],
        amount,
        sigma,
    };
    vec![
        ("jawOpen", vec![b("Chin", [0.0, -0.008, 0.001], 0.025)]),
        (
            "mouthSmile_L",
            vec![b("Mouth_Lend", [0.003, 0.003, 0.0], 0.012)],
        ),
        (
            "browInnerUp_L",
            vec![b("Leyebrow_Inside", [0.0, 0.004, 0.0], 0.012)],
        ),
        (
            "browInnerUp_R",
            vec![b("Reyebrow_Inside", [0.0, 0.004, 0.0], 0.012)],
        ),
        ("puff", vec![b("Lcheek_Down", [0.0, 0.0, 0.003], 0.015)]),
    ]
}

fn obj(positions: &[V3], triangles: &[[u32; 3]]) -> String {
    let mut t = String::new();
    for p in positions {
        t += &format!("v {:.9} {:.9} {:.9}\n", p[0], p[1], p[2]);
    }
    for f in triangles {
        t += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    t
}

/// The demo head written as a template face in `dir/template/`: its welded surface as
/// neutral.obj, the shapes of [`shapes`] beside it, its markers as the point map.
fn write_template(dir: &Path) {
    let (pos, tri, points) = demo_face();
    let t = dir.join("template");
    std::fs::create_dir_all(&t).unwrap();
    std::fs::write(t.join("neutral.obj"), obj(&pos, &tri)).unwrap();
    for (name, bumps) in shapes(&points) {
        let moved: Vec<V3> = pos
            .iter()
            .map(|&p| {
                bumps.iter().fold(p, |q, b| {
                    let d = b.at(p);
                    [q[0] + d[0], q[1] + d[1], q[2] + d[2]]
                })
            })
            .collect();
        std::fs::write(t.join(format!("{name}.obj")), obj(&moved, &tri)).unwrap();
    }
    let mut map = String::from("markers:\n");
    for (name, p) in &points {
        map += &format!(
            "  {name}: {{ point: [{:.9}, {:.9}, {:.9}] }}\n",
            p[0], p[1], p[2]
        );
    }
    std::fs::write(t.join("points.yaml"), map).unwrap();
}

/// A recipe baking the template in `dir/template` onto the demo head, with `template`
/// lines added to its `template:` block.
fn template_recipe(dir: &Path, template: &str) -> PathBuf {
    let text = format!(
        "version: 1
characters:
  - name: head
    mesh: {fx}/demo_head.glb
    node: Head
    marker_file: {fx}/demo_head.markers.yaml
expressions:
  - name: library
    template:
      neutral: template/neutral.obj
      marker_file: template/points.yaml
{template}",
        fx = fixtures().display()
    );
    let p = dir.join("recipe.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

fn target_names(json: &serde_json::Value) -> Vec<String> {
    json["meshes"][0]["extras"]["targetNames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

/// The render vertex nearest `p`.
fn nearest(base: &[[f32; 3]], p: V3) -> usize {
    let d = |q: &[f32; 3]| (0..3).map(|i| (q[i] as f64 - p[i]).powi(2)).sum::<f64>();
    (0..base.len())
        .min_by(|&a, &b| d(&base[a]).total_cmp(&d(&base[b])))
        .unwrap()
}

#[test]
fn a_template_cloned_onto_its_own_face_gives_its_shapes_named_in_arkit_order() {
    let dir = temp_dir("template-self");
    write_template(&dir);
    let recipe = template_recipe(&dir, "      naming: arkit\n");
    let out = dir.join("out");
    let (code, stdout, stderr) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    // `puff` is no ARKit shape; the ARKit shapes the template lacks are named.
    assert!(
        stdout.contains("not ARKit shapes, kept as the template names them: puff"),
        "{stdout}"
    );
    assert!(
        stdout.contains("the template has no eyeBlinkLeft,"),
        "{stdout}"
    );
    let bytes = std::fs::read(out.join("head.glb")).unwrap();
    let one = dir.join("one");
    let (code, _, stderr) = facebake(&["bake", s(&recipe), "--out", s(&one), "--jobs", "1"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        std::fs::read(one.join("head.glb")).unwrap() == bytes,
        "the same bytes with 1 thread and 2"
    );
    let (json, _) = glb_parts(&bytes);
    // ARKit's order; the two halves of browInnerUp are one target; others last.
    assert_eq!(
        target_names(&json),
        ["jawOpen", "mouthSmileLeft", "browInnerUp", "puff"]
    );
    assert!(
        json["animations"].as_array().is_none_or(Vec::is_empty),
        "a template's shapes are targets, not performances"
    );
    let m = read_morphs(&bytes);
    let points = demo_points();
    let sh = shapes(&points);
    let expected = |names: &[&str], p: V3| -> V3 {
        sh.iter()
            .filter(|(n, _)| names.contains(n))
            .flat_map(|(_, b)| b.iter())
            .fold([0.0; 3], |acc, b| {
                let d = b.at(p);
                [acc[0] + d[0], acc[1] + d[1], acc[2] + d[2]]
            })
    };
    let cases: [(usize, &[&str], &str); 4] = [
        (0, &["jawOpen"], "Chin"),
        (1, &["mouthSmile_L"], "Mouth_Lend"),
        (2, &["browInnerUp_L", "browInnerUp_R"], "Leyebrow_Inside"),
        (2, &["browInnerUp_L", "browInnerUp_R"], "Reyebrow_Inside"),
    ];
    for (target, names, marker) in cases {
        let p = points[marker];
        let v = nearest(&m.base, p);
        let got = m.targets[target][v];
        let want = expected(names, m.base[v].map(f64::from));
        let err = (0..3)
            .map(|i| (got[i] as f64 - want[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let size = want.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(size > 2e-3, "{marker}: the shape moves it ({size})");
        assert!(
            err < 0.25e-3,
            "target {target} at {marker}: {got:?} against the template's {want:?} ({:.3} mm)",
            err * 1e3
        );
    }
    // Far from every bump the clone stays still, as the template does.
    let back = nearest(&m.base, [0.0, 0.05, -0.09]);
    for t in &m.targets {
        let d = t[back];
        assert!(
            d.iter().all(|x| x.abs() < 1e-4),
            "the back of the head moved: {d:?}"
        );
    }
}

#[test]
fn correspondence_points_bring_a_template_closer_than_its_map_alone() {
    let dir = temp_dir("template-points");
    write_template(&dir);
    let points = demo_points();
    let sh = shapes(&points);
    // RMS over every vertex and target of the clone against the template's shapes, mm.
    let bake = |template: &str, out: &str| -> (Vec<u8>, f64, serde_json::Value, String) {
        let recipe = template_recipe(&dir, &format!("      naming: arkit\n{template}"));
        let out = dir.join(out);
        let report = dir.join(format!("{}.json", out.display()));
        let (code, stdout, stderr) =
            facebake(&["bake", s(&recipe), "--out", s(&out), "--report", s(&report)]);
        assert_eq!(code, 0, "{stdout}\n{stderr}");
        let bytes = std::fs::read(out.join("head.glb")).unwrap();
        let m = read_morphs(&bytes);
        let names: [&[&str]; 4] = [
            &["jawOpen"],
            &["mouthSmile_L"],
            &["browInnerUp_L", "browInnerUp_R"],
            &["puff"],
        ];
        let (mut e2, mut n) = (0.0, 0usize);
        for (t, names) in names.iter().enumerate() {
            for (v, p) in m.base.iter().enumerate() {
                let want = sh
                    .iter()
                    .filter(|(name, _)| names.contains(name))
                    .flat_map(|(_, b)| b.iter())
                    .fold([0.0; 3], |acc, b| {
                        let d = b.at(p.map(f64::from));
                        [acc[0] + d[0], acc[1] + d[1], acc[2] + d[2]]
                    });
                e2 += (0..3)
                    .map(|i| (m.targets[t][v][i] as f64 - want[i]).powi(2))
                    .sum::<f64>();
                n += 1;
            }
        }
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
        (bytes, 1e3 * (e2 / n as f64).sqrt(), report, stdout)
    };
    let (_, map_only, _, _) = bake("", "map");
    let (bytes, dense, report, stdout) = bake("      points: 300\n", "dense");
    let c = &report["characters"][0];
    assert_eq!(c["correspondence"]["points"], 300, "{c}");
    assert_eq!(
        c["correspondence"]["across_seams"], 0,
        "on its own face no point crosses the mouth or a lid"
    );
    assert_eq!(c["constraints"], 341, "the map's 41 and 300 more");
    assert!(
        c["max_constraint_residual_mm"].as_f64().unwrap() < 1.0,
        "the found points agree on the template's own face: {c}"
    );
    assert!(
        !stdout.contains("miss their correspondence points"),
        "{stdout}"
    );
    eprintln!("300 points: {dense:.4} mm RMS, the map alone {map_only:.4} mm");
    assert!(
        dense < 0.5 * map_only,
        "300 points: {dense:.4} mm RMS against the map alone's {map_only:.4} mm"
    );
    // (recipe.yaml is the 300-point one just baked.)
    let (code, _, stderr) = facebake(&[
        "bake",
        s(&dir.join("recipe.yaml")),
        "--out",
        s(&dir.join("one1")),
        "--jobs",
        "1",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        std::fs::read(dir.join("one1/head.glb")).unwrap() == bytes,
        "the same bytes with 1 thread and 2"
    );

    // Bad uses, each naming its key.
    for (template, key) in [
        ("      points: 0\n", "expressions[0].template.points"),
        (
            "      points: 10\nsolve:\n  method: rbf\n",
            "expressions[0].template.points",
        ),
    ] {
        let recipe = template_recipe(&dir, template);
        let (code, _, err) = facebake(&["check", s(&recipe)]);
        assert_ne!(code, 0, "{template}");
        assert!(err.contains(key), "{template}: {err}");
    }
    // A capture set beside it on the same character: no goal for its points.
    let recipe = template_recipe(
        &dir,
        &format!(
            "      points: 10\n  - name: takes\n    file: {}/demo_expressions.trc\n",
            fixtures().display()
        ),
    );
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("characters[0].expressions") && err.contains("two characters"),
        "{err}"
    );
}

#[test]
fn naming_conventions_include_and_complete_sets() {
    let dir = temp_dir("template-naming");
    write_template(&dir);
    let bake = |template: &str| -> (i32, String, Vec<String>) {
        let recipe = template_recipe(&dir, template);
        let out = dir.join("out");
        let _ = std::fs::remove_dir_all(&out);
        let (code, stdout, stderr) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
        let names = std::fs::read(out.join("head.glb"))
            .map(|b| target_names(&glb_parts(&b).0))
            .unwrap_or_default();
        (code, format!("{stdout}{stderr}"), names)
    };
    let (code, log, names) = bake("");
    assert_eq!(code, 0, "{log}");
    assert_eq!(
        names,
        [
            "browInnerUp_L",
            "browInnerUp_R",
            "jawOpen",
            "mouthSmile_L",
            "puff"
        ],
        "as the template names them, in file-name order"
    );
    let (_, _, names) =
        bake("      naming: livelink\n      include: [JawOpen, mouthSmileLeft, browInnerUp]\n");
    assert_eq!(names, ["JawOpen", "MouthSmileLeft", "BrowInnerUp"]);
    let (_, _, names) = bake("      naming: suffix\n      include: [mouthSmile_L, jawOpen]\n");
    assert_eq!(names, ["jawOpen", "mouthSmile_L"]);
    let (code, log, names) = bake("      naming: arkit\n      complete: true\n");
    assert_eq!(code, 0, "{log}");
    assert_eq!(names.len(), 53, "the 52 ARKit shapes and `puff`: {names:?}");
    let arkit: Vec<&str> = facebake::core::arkit::NAMES.to_vec();
    assert_eq!(&names[..52], &arkit[..]);
    assert!(log.contains("written as empty targets"), "{log}");
    let m = read_morphs(&std::fs::read(dir.join("out/head.glb")).unwrap());
    let blink = names.iter().position(|n| n == "eyeBlinkLeft").unwrap();
    assert!(
        m.targets[blink].iter().all(|d| d == &[0.0; 3]),
        "an empty target"
    );
}

#[test]
fn bad_templates_are_errors_naming_the_file_and_the_item() {
    let dir = temp_dir("template-bad");
    write_template(&dir);
    let run = |template: &str| -> (i32, String) {
        let recipe = template_recipe(&dir, template);
        let out = dir.join("out");
        let (code, stdout, stderr) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
        (code, format!("{stdout}{stderr}"))
    };
    let (code, log) = run("      include: [jawOpn]\n");
    assert_ne!(code, 0);
    assert!(log.contains("expressions[0].template.include[0]"), "{log}");
    assert!(log.contains("did you mean `jawOpen`?"), "{log}");

    let (code, log) = run("      complete: true\n");
    assert_ne!(code, 0);
    assert!(log.contains("expressions[0].template.complete"), "{log}");

    let recipe = template_recipe(&dir, "    clips: [{ name: x }]\n");
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("expressions[0].clips") && err.contains("for captures"),
        "{err}"
    );

    let recipe = template_recipe(&dir, "output:\n  targets: frames\n");
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    assert_ne!(code, 0);
    assert!(err.contains("output.targets"), "{err}");

    // A shape on another topology names its file.
    let t = dir.join("template");
    let neutral = std::fs::read_to_string(t.join("neutral.obj")).unwrap();
    std::fs::write(t.join("broken.obj"), format!("{neutral}v 0 0 0\n")).unwrap();
    let (code, log) = run("");
    assert_ne!(code, 0);
    assert!(
        log.contains("broken.obj") && log.contains("the neutral's topology"),
        "{log}"
    );
    std::fs::remove_file(t.join("broken.obj")).unwrap();

    // The template's map lacks a point the character has: named, with both maps.
    let map = std::fs::read_to_string(t.join("points.yaml")).unwrap();
    let fewer: String = map
        .lines()
        .filter(|l| !l.trim_start().starts_with("Chin:"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(t.join("points.yaml"), fewer).unwrap();
    let (code, log) = run("");
    assert_ne!(code, 0);
    assert!(
        log.contains("`Chin`") && log.contains("points.yaml lacks Chin"),
        "{log}"
    );
    assert!(!dir.join("out/head.glb").exists(), "nothing written");
}

/// recipes/real/arkit_lee_perry_smith.yaml with its paths made absolute (`data`: the
/// shared data folder), to be written elsewhere.
fn arkit_recipe(data: &Path) -> String {
    let root = util::root();
    std::fs::read_to_string(root.join("recipes/real/arkit_lee_perry_smith.yaml"))
        .unwrap()
        .replace("../../../shared/data", s(data))
        .replace("../maps/", &format!("{}/recipes/maps/", root.display()))
        .replace("../eval/", &format!("{}/recipes/eval/", root.display()))
}

#[test]
fn ict_arkit_shapes_on_three_real_targets_read_the_same_in_every_client() {
    let Some(data) = util::shared_data("ict_arkit_shapes_on_three_real_targets") else {
        return;
    };
    let dir = temp_dir("template-ict");
    let root = util::root();
    let text = arkit_recipe(&data).replace(
        "\nexpressions:",
        &format!(
            "  - name: mediapipe
    mesh: {data}/mediapipe_canonical/canonical_face_model.obj
    units: cm
    marker_file: {root}/recipes/maps/mediapipe_canonical.fitted.markers.yaml
  - name: demo_head
    mesh: {fx}/demo_head.glb
    node: Head
    marker_file: {fx}/demo_head.markers.yaml

expressions:",
            data = data.display(),
            root = root.display(),
            fx = fixtures().display()
        ),
    );
    let recipe = dir.join("arkit.yaml");
    std::fs::write(&recipe, text).unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("the template has no tongueOut"), "{stdout}");
    assert!(
        stdout.contains("take dao") && stdout.contains("drives 52 targets"),
        "{stdout}"
    );
    let arkit: Vec<String> = facebake::core::arkit::NAMES
        .iter()
        .map(|n| n.to_string())
        .collect();
    let files: Vec<PathBuf> = ["arkit_lee_perry_smith", "mediapipe", "demo_head"]
        .iter()
        .map(|n| out.join(format!("{n}.glb")))
        .collect();
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        let (json, _) = glb_parts(&bytes);
        assert_eq!(target_names(&json), arkit, "{}", f.display());
        let m = read_morphs(&bytes);
        let size = |t: &Vec<[f32; 3]>| {
            t.iter()
                .map(|d| d.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt())
                .fold(0.0, f64::max)
        };
        // Every shape ICT has moves the face; tongueOut (which it lacks) is empty.
        for (name, t) in arkit.iter().zip(&m.targets) {
            if name == "tongueOut" {
                assert_eq!(size(t), 0.0);
            } else {
                assert!(size(t) > 1e-4, "{}: {name} does not move", f.display());
            }
        }
        // The jaw opens downward.
        let jaw = &m.targets[arkit.iter().position(|n| n == "jawOpen").unwrap()];
        let lowest = jaw.iter().map(|d| d[1]).fold(0.0f32, f32::min);
        assert!(
            lowest < -0.005,
            "{}: jawOpen lowers by {lowest} m",
            f.display()
        );
    }
    if let Some(c) = util::clients("ict_arkit_shapes_on_three_real_targets clients") {
        for (f, v) in files.iter().zip(c.validate(&files)) {
            assert_eq!(
                (v["numErrors"].as_u64(), v["numWarnings"].as_u64()),
                (Some(0), Some(0)),
                "{}: {v}",
                f.display()
            );
            let j = c.three(f, &[]);
            assert!(j["messages"].as_array().unwrap().is_empty(), "{j}");
            let dict = j["meshes"][0]["morphTargetDictionary"].as_object().unwrap();
            for (i, n) in arkit.iter().enumerate() {
                assert_eq!(dict[n], i, "three.js {}: {n}", f.display());
            }
            // The Live Link Face take plays on the character's ARKit targets: at its keys
            // (before and after the 8-frame drop, the last) three.js shows the CSV's weights.
            if f.ends_with("arkit_lee_perry_smith.glb") {
                let bytes = std::fs::read(f).unwrap();
                let m = read_morphs(&bytes);
                let (_, times, _) = m
                    .animations
                    .iter()
                    .find(|(n, _, _)| n == "dao")
                    .expect("the take's animation");
                assert_eq!(times.len(), 180, "one key per row");
                let (columns, rows) = dao_csv(&data);
                for row in [0usize, 5, 6, 90, 179] {
                    let j = c.three(f, &["--time", &format!("{}", times[row]), "--clip", "dao"]);
                    let w = j["meshes"][0]["sample"]["weights"]
                        .as_array()
                        .unwrap()
                        .clone();
                    for (k, col) in columns.iter().enumerate() {
                        let target = facebake::core::arkit::canonical(col).unwrap();
                        let i = dict[target].as_u64().unwrap() as usize;
                        let got = w[i].as_f64().unwrap();
                        assert!(
                            (got - rows[row][k]).abs() < 1e-6,
                            "row {row} {col}: three.js {got}, the CSV {}",
                            rows[row][k]
                        );
                    }
                }
                // The drop is a gap in time, not filled: 8 frame periods between rows 5 and 6.
                let gap = (times[6] - times[5]) as f64 * 60.0;
                assert!(
                    (gap - 8.0).abs() < 0.01,
                    "rows 5 and 6 are {gap} frames apart"
                );
            }
            let b = c.blender(f, &[]);
            let obj = b["objects"]
                .as_array()
                .unwrap()
                .iter()
                .find(|o| o["type"] == "MESH")
                .unwrap();
            let keys = util::strs(&obj["shape_keys"]);
            assert_eq!(keys[0], "Basis");
            assert_eq!(
                &keys[1..],
                &arkit.iter().map(String::as_str).collect::<Vec<_>>()[..]
            );
        }
    }
}

#[test]
fn ict_points_onto_a_closed_mouth_leave_out_the_ones_found_across_it() {
    let Some(data) = util::shared_data("ict_points_onto_a_closed_mouth") else {
        return;
    };
    let dir = temp_dir("template-ict-points");
    // lee_perry_smith's mouth and eyes are closed, ICT's open: points on one lip of ICT
    // are found on the other lip of the scan as often as not.
    let text = arkit_recipe(&data)
        .replace(
            "      complete: true",
            "      complete: true\n      points: 500\n      include: [jawOpen, mouthPucker, eyeBlinkLeft]",
        );
    let recipe = dir.join("arkit.yaml");
    std::fs::write(&recipe, text).unwrap();
    let report = dir.join("report.json");
    let (code, stdout, stderr) = facebake(&[
        "bake",
        s(&recipe),
        "--out",
        s(&dir.join("out")),
        "--report",
        s(&report),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let c = &r["characters"][0];
    let k = &c["correspondence"];
    let (kept, across) = (
        k["points"].as_u64().unwrap(),
        k["across_seams"].as_u64().unwrap(),
    );
    assert_eq!(kept + across, 500, "{k}");
    assert!(
        across > 50,
        "the points across the closed mouth and lids: {k}"
    );
    assert_eq!(c["constraints"].as_u64().unwrap(), 41 + kept);
    // Kept, the points across pull jawOpen's lips through each other by 25-28 mm.
    let residual = c["max_constraint_residual_mm"].as_f64().unwrap();
    assert!(residual < 15.0, "{residual} mm");
    assert!(
        stdout.contains("left out, found across the mouth or a lid"),
        "{stdout}"
    );
}

#[test]
fn a_gltf_files_morph_targets_are_a_template_too() {
    // The demo bake's six keyshapes, as a template cloned back onto the demo head.
    let dir = temp_dir("template-gltf");
    let demo = util::demo_recipe(&dir, &[]);
    let first = dir.join("first");
    let (code, out, err) = facebake(&["bake", s(&demo), "--out", s(&first)]);
    assert_eq!(code, 0, "{out}\n{err}");
    let template = first.join("demo_head.glb");
    let recipe = dir.join("again.yaml");
    std::fs::write(
        &recipe,
        format!(
            "version: 1
characters:
  - name: again
    mesh: {fx}/demo_head.glb
    node: Head
    marker_file: {fx}/demo_head.markers.yaml
expressions:
  - name: from_gltf
    template:
      neutral: {t}
      node: Head
      marker_file: {fx}/demo_head.markers.yaml
      include: [happiness, surprise]
",
            fx = fixtures().display(),
            t = template.display()
        ),
    )
    .unwrap();
    let again = dir.join("again");
    let (code, out, err) = facebake(&["bake", s(&recipe), "--out", s(&again)]);
    assert_eq!(code, 0, "{out}\n{err}");
    let src = read_morphs(&std::fs::read(&template).unwrap());
    let bytes = std::fs::read(again.join("again.glb")).unwrap();
    assert_eq!(
        target_names(&glb_parts(&bytes).0),
        ["happiness", "surprise"]
    );
    let m = read_morphs(&bytes);
    // At every marker the clone moves as the template's target does.
    for (k, t) in [(3, 0), (5, 1)] {
        let mut worst: f64 = 0.0;
        for p in demo_points().values() {
            let v = nearest(&m.base, *p);
            let d: f64 = (0..3)
                .map(|c| (m.targets[t][v][c] as f64 - src.targets[k][v][c] as f64).powi(2))
                .sum::<f64>()
                .sqrt();
            worst = worst.max(d);
        }
        assert!(
            worst < 0.3e-3,
            "target {t}: {:.3} mm from the template's at a marker",
            worst * 1e3
        );
    }
    // `shapes` is for OBJ templates.
    let text = std::fs::read_to_string(&recipe).unwrap();
    std::fs::write(
        &recipe,
        text.replace("      node: Head\n", "      shapes: .\n"),
    )
    .unwrap();
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    assert_ne!(code, 0);
    assert!(err.contains("expressions[0].template.shapes"), "{err}");
}

/// The 52 weight columns of the Live Link Face take (names, rows of values).
fn dao_csv(data: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(data.join("arkit_livelink/dao_blendshapes.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = (0..header.len())
        .filter(|&i| facebake::core::arkit::canonical(header[i]).is_some())
        .collect();
    assert_eq!(cols.len(), 52);
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            cols.iter().map(|&i| cells[i].parse().unwrap()).collect()
        })
        .collect();
    (cols.iter().map(|&i| header[i].to_string()).collect(), rows)
}

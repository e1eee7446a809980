//! Eyes (`characters[].eyes`): the eyeLook targets turn the eyeball nodes rigidly about
//! their centres, and a take whose eye angles turn those nodes does not turn them twice.

use std::path::{Path, PathBuf};

use facebake::core::geom::{self, V3};
use facebake::export::write;
use facebake::pipeline::bake;
use facebake::pipeline::recipe::plan;
use facebake::retarget::head;
use facebake::tools::fixtures_rig;

use crate::util::{self, STABLE, fixtures as fixture_dir, temp_dir};

/// The rig with two eye nodes, its anger clip named `eyeLookDownLeft` and its happiness
/// `eyeLookInRight`, the eyes given with `eyes` (extra keys of the `eyes:` mapping), the
/// eye primitives' rules `rules`, and `rest` more top-level keys.
fn eyes_recipe(dir: &Path, eyes: &str, rules: &str, rest: &str) -> PathBuf {
    let character = format!(
        "    marker_space: scene
    primitives:
      - {{ material: skin, role: deform }}
      - {{ material: scalp, role: deform }}
      - {{ material: teeth_upper, role: rigid, markers: {STABLE} }}
{rules}      - {{ material: lashes, role: exclude }}
    eyes: {{ left: EyeL, right: EyeR{eyes} }}
"
    );
    let recipe = crate::meshes::rig_recipe(dir, false, &character, rest);
    write::write_glb(
        &dir.join("rig.glb"),
        &fixtures_rig::rig_document_with_eyes(false),
    )
    .unwrap();
    let text = std::fs::read_to_string(&recipe)
        .unwrap()
        .replace("{ name: anger,", "{ name: eyeLookDownLeft,")
        .replace("{ name: happiness,", "{ name: eyeLookInRight,");
    std::fs::write(&recipe, text).unwrap();
    recipe
}

const EYE_RULES: &str =
    "      - { node: EyeL, role: rigid, markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop] }
      - { node: EyeR, role: rigid, markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop] }
";

fn baked(recipe: &Path) -> bake::BakedCharacter {
    let plan = plan::load(recipe, Some(&recipe.with_file_name("out"))).unwrap();
    bake::bake_in_memory(&plan).unwrap().remove(0)
}

/// Per target name, the POSITION deltas of a mesh's vertices.
type Targets = Vec<(String, Vec<V3>)>;

/// Per mesh name: its rest positions (every primitive in order) and its targets.
struct Meshes {
    rest: Vec<(String, Vec<V3>)>,
    deltas: Vec<(String, Targets)>,
}

fn meshes(b: &bake::BakedCharacter) -> Meshes {
    meshes_of(&write::glb_bytes(&b.document))
}

fn meshes_of(bytes: &[u8]) -> Meshes {
    let (doc, buffers, _) = gltf::import_slice(bytes).unwrap();
    let (json, _) = util::glb_parts(bytes);
    let mut rest = Vec::new();
    let mut deltas = Vec::new();
    let names = |m: usize| -> Vec<String> {
        json["meshes"][m]["extras"]["targetNames"]
            .as_array()
            .map(|a| a.iter().map(|v| v.as_str().unwrap().to_string()).collect())
            .unwrap_or_default()
    };
    for mesh in doc.meshes() {
        let name = mesh.name().unwrap().to_string();
        let mut r = Vec::new();
        let targets = names(mesh.index());
        let mut d: Vec<(String, Vec<V3>)> =
            targets.iter().map(|t| (t.clone(), Vec::new())).collect();
        for p in mesh.primitives() {
            let reader = p.reader(|b| Some(&buffers[b.index()]));
            r.extend(reader.read_positions().unwrap().map(|x| x.map(f64::from)));
            for (k, (pos, _, _)) in reader.read_morph_targets().enumerate() {
                d[k].1.extend(pos.unwrap().map(|x| x.map(f64::from)));
            }
        }
        rest.push((name.clone(), r));
        deltas.push((name, d));
    }
    Meshes { rest, deltas }
}

impl Meshes {
    fn rest(&self, mesh: &str) -> &[V3] {
        &self.rest.iter().find(|m| m.0 == mesh).unwrap().1
    }
    fn delta(&self, mesh: &str, target: &str) -> &[V3] {
        let m = &self.deltas.iter().find(|m| m.0 == mesh).unwrap().1;
        &m.iter().find(|t| t.0 == target).unwrap().1
    }
}

fn centre(points: &[V3]) -> V3 {
    let (lo, hi) = geom::bounds(points);
    std::array::from_fn(|c| (lo[c] + hi[c]) / 2.0)
}

#[test]
fn eyelook_targets_turn_their_eyeball_about_its_centre() {
    let dir = temp_dir("eyes_look");
    let still = baked(&eyes_recipe(&dir, ", look_degrees: 0", EYE_RULES, ""));
    let looked = baked(&eyes_recipe(&dir, "", EYE_RULES, ""));
    assert_eq!(still.report.eye_look_targets, 0);
    // eyeLookDownLeft turns the left eye, eyeLookInRight the right one.
    assert_eq!(looked.report.eye_look_targets, 2);
    let (a, b) = (meshes(&still), meshes(&looked));
    // The skin and teeth are the solve's, the same with or without the eyes' turn.
    for t in ["eyeLookDownLeft", "eyeLookInRight", "surprise"] {
        assert_eq!(a.delta("Head", t), b.delta("Head", t), "{t}");
    }
    // Each eye is turned only in its own look targets.
    for (mesh, t) in [
        ("EyeL", "eyeLookInRight"),
        ("EyeL", "surprise"),
        ("EyeR", "eyeLookDownLeft"),
        ("EyeR", "surprise"),
    ] {
        assert_eq!(a.delta(mesh, t), b.delta(mesh, t), "{mesh} {t}");
    }
    // Where it turns: the eye follows the skull rigidly (`still`'s deltas), after its own
    // turn about its centre by the take convention's angles at 35° (the left eye down:
    // pitch +35°; the right eye in, toward the nose at +X: yaw −35°).
    let look = 35f64.to_radians();
    for (mesh, t, angles, gaze_moves) in [
        ("EyeL", "eyeLookDownLeft", [0.0, look, 0.0], (1, -1.0)),
        ("EyeR", "eyeLookInRight", [-look, 0.0, 0.0], (0, 1.0)),
    ] {
        let rest = a.rest(mesh);
        // The eyeball's centre: EyeL is a whole ball, EyeR its front half, whose bounds'
        // centre lies half a radius in front of it.
        let (c, r) = geom::fit_sphere(rest).unwrap();
        assert!((r - 0.011).abs() < 1e-4, "{mesh}: radius {r}");
        let off = geom::dist(c, centre(rest));
        if mesh == "EyeL" {
            assert!(off < 1e-4, "{mesh}: {off}");
        } else {
            assert!(off > 0.004, "{mesh}: {off}");
        }
        let rot = head::poses_from_angles(&[angles])[0].rotation;
        // The skull's motion of this eye in this target, from `still`.
        let skull: Vec<V3> = rest
            .iter()
            .zip(a.delta(mesh, t))
            .map(|(&x, &d)| geom::add(x, d))
            .collect();
        let fit = geom::fit_transform(rest, &skull, false).unwrap();
        assert!(fit.rms_residual(rest, &skull) < 1e-6);
        let mut worst = 0.0f64;
        for (i, &x) in rest.iter().enumerate() {
            let turned = geom::add(c, geom::mat_vec(&rot, geom::sub(x, c)));
            let want = fit.apply(turned);
            let got = geom::add(x, b.delta(mesh, t)[i]);
            worst = worst.max(geom::norm(geom::sub(want, got)));
        }
        assert!(worst < 2e-6, "{mesh} {t}: {worst} m from the turned eye");
        // The eyeball stays in its socket: every vertex as far from the centre (moved
        // with the skull) as at rest.
        let moved_c = fit.apply(c);
        for (i, &x) in rest.iter().enumerate() {
            let got = geom::add(x, b.delta(mesh, t)[i]);
            let (d0, d1) = (geom::dist(x, c), geom::dist(got, moved_c));
            assert!((d0 - d1).abs() < 2e-6, "{mesh} {t}: vertex {i} {d0} → {d1}");
        }
        // The iris (the vertices in front of the centre) moved the way the target says.
        let front: Vec<usize> = (0..rest.len())
            .filter(|&i| rest[i][2] - c[2] > 0.9 * 0.011)
            .collect();
        assert!(!front.is_empty());
        let moved: f64 = front
            .iter()
            .map(|&i| b.delta(mesh, t)[i][gaze_moves.0] - a.delta(mesh, t)[i][gaze_moves.0])
            .sum::<f64>()
            / front.len() as f64;
        assert!(
            moved * gaze_moves.1 > 0.004,
            "{mesh} {t}: iris moved {moved} m along axis {}",
            gaze_moves.0
        );
    }
}

#[test]
fn a_take_that_turns_the_eyes_holds_their_look_weights_at_zero() {
    let dir = temp_dir("eyes_take");
    let takes = format!(
        "takes:\n  - {{ name: look, file: {} }}\n",
        fixture_dir().join("livelink_take.csv").display()
    );
    let recipe = eyes_recipe(&dir, "", EYE_RULES, &takes);
    let b = baked(&recipe);
    assert_eq!(b.report.takes[0].eye_nodes, 2);
    let json = &b.document.json;
    let node = |name: &str| {
        json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .position(|n| n["name"] == name)
            .unwrap()
    };
    let names: Vec<String> = json["meshes"][0]["extras"]["targetNames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let bytes = write::glb_bytes(&b.document);
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let anim = doc.animations().find(|a| a.name() == Some("look")).unwrap();
    let weights = |n: usize| -> Vec<f32> {
        let ch = anim
            .channels()
            .find(|c| {
                c.target().node().index() == n
                    && c.target().property() == gltf::animation::Property::MorphTargetWeights
            })
            .unwrap();
        match ch
            .reader(|b| Some(&buffers[b.index()]))
            .read_outputs()
            .unwrap()
        {
            gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
            _ => unreachable!(),
        }
    };
    let k = names.len();
    let (head, left, right) = (
        weights(node("Head")),
        weights(node("EyeL")),
        weights(node("EyeR")),
    );
    let down_left = names.iter().position(|n| n == "eyeLookDownLeft").unwrap();
    let in_right = names.iter().position(|n| n == "eyeLookInRight").unwrap();
    let frames = head.len() / k;
    assert_eq!(frames, 8);
    for f in 0..frames {
        let row = |w: &[f32]| w[f * k..(f + 1) * k].to_vec();
        let (h, l, r) = (row(&head), row(&left), row(&right));
        // The skin plays the take's look weight (0.15 in the fixture)...
        assert_eq!(h[down_left], 0.15);
        // ...the left eye, which the take's angles turn, does not turn by it again...
        assert_eq!(l[down_left], 0.0);
        // ...and every other weight is the skin's on both eyes.
        for j in 0..k {
            if j != down_left {
                assert_eq!(l[j], h[j], "frame {f} target {}", names[j]);
            }
            if j != in_right {
                assert_eq!(r[j], h[j], "frame {f} target {}", names[j]);
            }
        }
    }
    if let Some(c) = util::clients("a_take_that_turns_the_eyes_holds_their_look_weights_at_zero") {
        let glb = dir.join("eyes.glb");
        std::fs::write(&glb, &bytes).unwrap();
        let v = c.validate(&[glb]);
        assert_eq!(
            (v[0]["numErrors"].as_u64(), v[0]["numWarnings"].as_u64()),
            (Some(0), Some(0)),
            "{}",
            v[0]
        );
    }
}

#[test]
fn eyes_that_cannot_turn_are_named() {
    let dir = temp_dir("eyes_bad");
    // Eye primitives that no rule makes rigid stay as they are, with a warning naming them.
    let rules = "      - { node: EyeR, role: rigid, markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop] }\n";
    let b = baked(&eyes_recipe(&dir, "", rules, ""));
    assert_eq!(b.report.eye_look_targets, 1);
    assert!(
        b.report
            .warnings
            .iter()
            .any(|w| w.contains("`EyeL`") && w.contains("rigid")),
        "{:?}",
        b.report.warnings
    );
    // A node that is not there is an error at its key, from `check` as from `bake`.
    let recipe = eyes_recipe(&dir, "", EYE_RULES, "");
    let text = std::fs::read_to_string(&recipe)
        .unwrap()
        .replace("left: EyeL,", "left: Eye_L,");
    std::fs::write(&recipe, text).unwrap();
    let out = dir.join("out");
    for args in [vec!["check"], vec!["bake", "--out", util::s(&out)]] {
        let command = args[0];
        let mut all = args.clone();
        all.insert(1, util::s(&recipe));
        let (code, _, err) = util::facebake(&all);
        assert_ne!(code, 0, "{command}");
        assert!(
            err.contains("characters[0].eyes.left") && err.contains("`Eye_L`"),
            "{command}: {err}"
        );
    }
    // Also when no target is an eyeLook one and no take turns the eyes.
    let text = std::fs::read_to_string(&recipe)
        .unwrap()
        .replace("{ name: eyeLookDownLeft,", "{ name: anger,")
        .replace("{ name: eyeLookInRight,", "{ name: happiness,");
    std::fs::write(&recipe, text).unwrap();
    let (code, _, err) = util::facebake(&["bake", util::s(&recipe), "--out", util::s(&out)]);
    assert_ne!(code, 0, "bake without look targets: {err}");
    assert!(
        err.contains("characters[0].eyes.left") && err.contains("`Eye_L`"),
        "{err}"
    );
    // An angle outside 0–90° is an error at its key.
    let recipe = eyes_recipe(&dir, ", look_degrees: 120", EYE_RULES, "");
    let e = plan::load(&recipe, None).err().unwrap().to_string();
    assert!(e.contains("characters[0].eyes.look_degrees"), "{e}");
}

/// ICT-FaceKit's neutral (metres) as node `Face`, with an eyeball in each eye hole as
/// nodes `EyeL` and `EyeR` (a sphere of 12.5 mm radius 8.5 mm behind the hole's centre,
/// an iris and a pupil cap on its +Z side): a real face whose eyes can turn. Returns the
/// file's bytes and each eye's centre (left, right).
fn ict_with_eyes(data: &Path) -> (Vec<u8>, [V3; 2]) {
    use facebake::io::mesh::buffer::{ARRAY_BUFFER, BufferWriter};
    use std::collections::BTreeMap;
    // Vertices and fanned triangles in file order, as the marker map counts them.
    let text = std::fs::read_to_string(data.join("ict_facekit/neutral.obj")).unwrap();
    let obj = facebake::io::mesh::obj::parse(&text).unwrap();
    let v: Vec<V3> = obj
        .positions
        .iter()
        .map(|&p| geom::scale(p, 0.01))
        .collect();
    let tri: Vec<[u32; 3]> = obj.triangles.iter().map(|t| t.map(|c| c.v)).collect();
    // The eye holes: boundary loops left and right of the nose, at the eyes' height.
    let mut edges: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for t in &tri {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut parent: Vec<u32> = (0..v.len() as u32).collect();
    fn root(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let border: Vec<(u32, u32)> = edges.iter().filter(|e| *e.1 == 1).map(|e| *e.0).collect();
    for &(a, b) in &border {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra as usize] = rb;
    }
    let mut loops: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for &(a, b) in &border {
        for x in [a, b] {
            let r = root(&mut parent, x);
            loops.entry(r).or_default().push(x);
        }
    }
    let mut centres = [None, None];
    for l in loops.values_mut() {
        l.sort_unstable();
        l.dedup();
        let c = geom::centroid(&l.iter().map(|&i| v[i as usize]).collect::<Vec<_>>());
        if l.len() < 200 && c[1] > 0.015 && c[1] < 0.05 && c[0].abs() > 0.01 {
            centres[usize::from(c[0] < 0.0)] = Some([c[0], c[1] - 0.001, c[2] - 0.0085]);
        }
    }
    let centres = centres.map(|c| c.expect("an eye hole on each side"));
    let r = 0.0125;
    // A cap of the sphere about +Z out to `half` radians (`half` = π: the whole sphere),
    // wound outward, with its exact normals.
    let cap = |c: V3, radius: f64, half: f64, rings: usize| {
        let (m, mut p, mut n, mut t) = (32usize, Vec::new(), Vec::new(), Vec::new());
        for j in 0..=rings {
            let a = half * j as f64 / rings as f64;
            for i in 0..=m {
                let ph = 2.0 * std::f64::consts::PI * i as f64 / m as f64;
                let d = [a.sin() * ph.cos(), a.sin() * ph.sin(), a.cos()];
                p.push(geom::add(c, geom::scale(d, radius)).map(|x| x as f32));
                n.push(d.map(|x| x as f32));
            }
        }
        let w = (m + 1) as u32;
        for j in 0..rings as u32 {
            for i in 0..m as u32 {
                let a = j * w + i;
                t.extend([a, a + w + 1, a + 1, a, a + w, a + w + 1]);
            }
        }
        (p, n, t)
    };
    let mut json = serde_json::json!({
        "asset": { "version": "2.0", "generator": "facebake tests/eyes.rs" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [
            { "name": "Face", "mesh": 0, "children": [1, 2] },
            { "name": "EyeL", "mesh": 1 },
            { "name": "EyeR", "mesh": 2 },
        ],
        "materials": [
            { "name": "skin", "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.62, 0.52, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.7 } },
            { "name": "sclera", "pbrMetallicRoughness": { "baseColorFactor": [0.95, 0.94, 0.92, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.3 } },
            { "name": "iris", "pbrMetallicRoughness": { "baseColorFactor": [0.18, 0.32, 0.45, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.3 } },
            { "name": "pupil", "pbrMetallicRoughness": { "baseColorFactor": [0.02, 0.02, 0.02, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.3 } },
        ],
        "buffers": [{ "byteLength": 0 }],
    });
    let mut bin = facebake::io::mesh::buffer::Bin::new();
    let mut w = BufferWriter {
        json: &mut json,
        bin: &mut bin,
    };
    let face_n: Vec<[f32; 3]> = facebake::io::mesh::vertex_normals(&v, &tri)
        .iter()
        .map(|n| n.map(|x| x as f32))
        .collect();
    let face_p: Vec<[f32; 3]> = v.iter().map(|p| p.map(|x| x as f32)).collect();
    let face_i: Vec<u32> = tri.iter().flatten().copied().collect();
    let face = serde_json::json!({
        "attributes": {
            "POSITION": w.push_vec3(&face_p, Some(ARRAY_BUFFER)),
            "NORMAL": w.push_vec3(&face_n, Some(ARRAY_BUFFER)),
        },
        "indices": w.push_indices(&face_i, face_p.len()),
        "material": 0,
    });
    let mut meshes = vec![serde_json::json!({ "name": "Face", "primitives": [face] })];
    for (k, name) in ["EyeL", "EyeR"].into_iter().enumerate() {
        let parts = [
            (std::f64::consts::PI, 1.0, 24),
            (24f64.to_radians(), 1.003, 6),
            (10f64.to_radians(), 1.006, 3),
        ];
        let prims: Vec<serde_json::Value> = parts
            .iter()
            .enumerate()
            .map(|(m, &(half, grow, rings))| {
                let (p, n, t) = cap(centres[k], r * grow, half, rings);
                serde_json::json!({
                    "attributes": {
                        "POSITION": w.push_vec3(&p, Some(ARRAY_BUFFER)),
                        "NORMAL": w.push_vec3(&n, Some(ARRAY_BUFFER)),
                    },
                    "indices": w.push_indices(&t, p.len()),
                    "material": 1 + m,
                })
            })
            .collect();
        meshes.push(serde_json::json!({ "name": name, "primitives": prims }));
    }
    json["meshes"] = serde_json::json!(meshes);
    json["buffers"][0]["byteLength"] = serde_json::json!(bin.len());
    let doc = facebake::export::Document {
        json,
        bin,
        quantization: None,
    };
    (write::glb_bytes(&doc), centres)
}

/// The eye's gaze: from its centre to the mean of its front vertices (iris and pupil).
fn gaze(points: &[V3], rest: &[V3]) -> V3 {
    let c = centre(points);
    let rc = centre(rest);
    let front: Vec<V3> = (0..rest.len())
        .filter(|&i| rest[i][2] - rc[2] > 0.9 * 0.0125)
        .map(|i| points[i])
        .collect();
    geom::normalize(geom::sub(geom::centroid(&front), c))
}

#[test]
fn ict_look_shapes_turn_the_eyeballs_of_a_real_face_in_every_client() {
    let Some(data) = util::shared_data("ict_look_shapes_turn_the_eyeballs_of_a_real_face") else {
        return;
    };
    let dir = temp_dir("eyes_ict");
    let (glb, _) = ict_with_eyes(&data);
    std::fs::write(dir.join("ict_eyes.glb"), &glb).unwrap();
    let root = util::root();
    let stable = "[ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]";
    let recipe = format!(
        "version: 1
characters:
  - name: ict_eyes
    mesh: ict_eyes.glb
    marker_file: {root}/recipes/eval/ict_facekit.markers.yaml
    primitives:
      - {{ node: Face, role: deform }}
      - {{ node: EyeL, role: rigid, markers: {stable} }}
      - {{ node: EyeR, role: rigid, markers: {stable} }}
    eyes: {{ left: EyeL, right: EyeR }}
expressions:
  - name: arkit
    template:
      neutral: {data}/ict_facekit/neutral.obj
      units: cm
      marker_file: {root}/recipes/eval/ict_facekit.markers.yaml
      naming: arkit
      complete: true
output:
  targets: keyshapes
takes:
  - name: dao
    file: {data}/arkit_livelink/dao_blendshapes.csv
",
        root = root.display(),
        data = data.display()
    );
    let recipe_path = dir.join("eyes.yaml");
    std::fs::write(&recipe_path, recipe).unwrap();
    let out = dir.join("out");
    let (code, stdout, err) =
        util::facebake(&["bake", util::s(&recipe_path), "--out", util::s(&out)]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(
        stdout.contains("eyes: 8 eyeLook targets turn their eyeball"),
        "{stdout}"
    );
    assert!(stdout.contains("eye angles turn 2 eye nodes"), "{stdout}");
    let file = out.join("ict_eyes.glb");
    let bytes = std::fs::read(&file).unwrap();
    let m = meshes_of(&bytes);
    let names: Vec<String> = m.deltas[0].1.iter().map(|t| t.0.clone()).collect();
    assert_eq!(names.len(), 52);
    let look = 35f64.to_radians();
    for (eye, side) in [("EyeL", "Left"), ("EyeR", "Right")] {
        let rest = m.rest(eye);
        let g0 = gaze(rest, rest);
        assert!(g0[2] > 0.999, "{eye} looks ahead at rest: {g0:?}");
        for t in &names {
            let moved: Vec<V3> = rest
                .iter()
                .zip(m.delta(eye, t))
                .map(|(&x, &d)| geom::add(x, d))
                .collect();
            let g = gaze(&moved, rest);
            let angle = geom::dot(g, g0).clamp(-1.0, 1.0).acos();
            // The forehead markers the eyes follow move a little in the brow shapes
            // (browDownLeft tilts the skull's fit by 0.9°).
            let own = t.starts_with("eyeLook") && t.ends_with(side);
            if !own {
                assert!(angle < 1.5f64.to_radians(), "{eye} {t}: turned {angle} rad");
                continue;
            }
            assert!(
                (angle - look).abs() < 1.5f64.to_radians(),
                "{eye} {t}: turned {angle} rad"
            );
            // Up and down along y, in (toward the nose, x = 0) and out along x.
            let toward_nose = if side == "Left" { -1.0 } else { 1.0 };
            let (axis, sign) = match &t["eyeLook".len()..t.len() - side.len()] {
                "Up" => (1, 1.0),
                "Down" => (1, -1.0),
                "In" => (0, toward_nose),
                "Out" => (0, -toward_nose),
                d => panic!("{d}"),
            };
            assert!(g[axis] * sign > 0.5, "{eye} {t}: gaze {g:?}");
        }
    }
    let Some(c) = util::clients("ict_look_shapes_turn_the_eyeballs_of_a_real_face") else {
        return;
    };
    let v = c.validate(std::slice::from_ref(&file));
    assert_eq!(
        (v[0]["numErrors"].as_u64(), v[0]["numWarnings"].as_u64()),
        (Some(0), Some(0)),
        "{}",
        v[0]
    );
    // three.js: with eyeLookUpLeft at 1, the left eye's vertices are where ours are.
    let k = names.iter().position(|n| n == "eyeLookUpLeft").unwrap();
    let weights: Vec<String> = (0..names.len())
        .map(|i| if i == k { "1" } else { "0" }.to_string())
        .collect();
    let j = c.three(
        &file,
        &["--weights", &weights.join(","), "--time", "0", "--world"],
    );
    let mut checked = 0;
    for mesh in j["meshes"].as_array().unwrap() {
        let Some(node) = mesh["nodeName"].as_str().filter(|n| n.starts_with("Eye")) else {
            continue;
        };
        let dict = &mesh["morphTargetDictionary"];
        assert_eq!(dict["eyeLookUpLeft"].as_u64(), Some(k as u64), "{node}");
        checked += 1;
    }
    assert!(
        checked >= 2,
        "three.js sees both eyes' targets: {}",
        j["meshes"]
    );
    let sampled: Vec<V3> = j["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|mesh| mesh["nodeName"] == "EyeL")
        .flat_map(|mesh| mesh["sample"]["positions"].as_array().unwrap().clone())
        .map(|p| std::array::from_fn(|c| p[c].as_f64().unwrap()))
        .collect();
    let ours: Vec<V3> = m
        .rest("EyeL")
        .iter()
        .zip(m.delta("EyeL", "eyeLookUpLeft"))
        .map(|(&x, &d)| geom::add(x, d))
        .collect();
    assert_eq!(sampled.len(), ours.len());
    let worst = sampled
        .iter()
        .zip(&ours)
        .map(|(a, b)| geom::norm(geom::sub(*a, *b)))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-5,
        "three.js puts the left eye {worst} m from ours"
    );
    // Blender: the eyes' shape keys by the same names.
    let b = c.blender(&file, &[]);
    for eye in ["EyeL", "EyeR"] {
        let obj = b["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["name"] == eye)
            .unwrap_or_else(|| panic!("Blender has no object {eye}: {}", b["objects"]));
        let keys = util::strs(&obj["shape_keys"]);
        assert_eq!(keys.len(), 53, "{eye}: {keys:?}");
        assert!(keys.contains(&"eyeLookUpLeft") && keys.contains(&"eyeLookInRight"));
    }
}

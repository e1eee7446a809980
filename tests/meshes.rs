//! Meshes as artists make them: several primitives and meshes with their own roles
//! (deform, exclude, rigid), node transforms, and every defect class of item 3, on the
//! generated rig (src/tools/fixtures_rig.rs).

use std::path::{Path, PathBuf};

use facebake::core::geom::{self, V3};
use facebake::export::write;
use facebake::io::mesh::transform::{self, Affine};
use facebake::pipeline::recipe::plan;
use facebake::pipeline::report::CharacterReport;
use facebake::tools::fixtures_rig::{self, HEAD_MATERIALS};
use facebake::{pipeline::bake, tools::fixtures};

use crate::util::{self, STABLE, fixtures as fixture_dir, rig_character, temp_dir};

/// Writes the rig (and its marker map) into `dir` and a recipe using `character` (the
/// character's selection keys) and `output` extra keys; returns the recipe path.
pub(crate) fn rig_recipe(dir: &Path, transformed: bool, character: &str, output: &str) -> PathBuf {
    let glb = dir.join("rig.glb");
    write::write_glb(&glb, &fixtures_rig::rig_document(transformed)).unwrap();
    std::fs::write(
        dir.join("rig.markers.yaml"),
        fixtures_rig::rig_marker_map_yaml(),
    )
    .unwrap();
    let trc = fixture_dir().join("demo_expressions.trc");
    let text = format!(
        "version: 1
characters:
  - name: rig
    mesh: rig.glb
    marker_file: rig.markers.yaml
{character}expressions:
  - name: basic
    file: {}
    stable_markers: {STABLE}
    clips:
      - {{ name: anger, frames: [30, 99] }}
      - {{ name: happiness, frames: [240, 309] }}
      - {{ name: surprise, frames: [380, 449] }}
output:
  format: glb
{output}",
        trc.display()
    );
    let p = dir.join("recipe.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A baked rig: the document's JSON, its GLB bytes, the report.
struct Baked {
    json: serde_json::Value,
    glb: Vec<u8>,
    report: CharacterReport,
}

fn bake_rig(name: &str, transformed: bool, character: &str, output: &str) -> Baked {
    let dir = temp_dir(name);
    let recipe = rig_recipe(&dir, transformed, character, output);
    let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let mut baked = bake::bake_in_memory(&plan).unwrap();
    let b = baked.remove(0);
    Baked {
        glb: write::glb_bytes(&b.document),
        json: b.document.json,
        report: b.report,
    }
}

/// One primitive as written: rest positions and per-target POSITION deltas, mesh space.
struct PrimData {
    mesh: usize,
    material: String,
    base: Vec<V3>,
    targets: Vec<Vec<V3>>,
    normals: Vec<Option<Vec<V3>>>,
}

fn primitives(glb: &[u8]) -> Vec<PrimData> {
    let (doc, buffers, _) = gltf::import_slice(glb).unwrap();
    let mut out = Vec::new();
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            let r = prim.reader(|b| Some(&buffers[b.index()]));
            let f = |v: [f32; 3]| v.map(f64::from);
            let mut targets = Vec::new();
            let mut normals = Vec::new();
            for (p, n, _) in r.read_morph_targets() {
                targets.push(p.unwrap().map(f).collect());
                normals.push(n.map(|n| n.map(f).collect()));
            }
            out.push(PrimData {
                mesh: mesh.index(),
                material: prim.material().name().unwrap_or("").to_string(),
                base: r.read_positions().unwrap().map(f).collect(),
                targets,
                normals,
            });
        }
    }
    out
}

fn prim<'a>(all: &'a [PrimData], material: &str) -> &'a PrimData {
    all.iter().find(|p| p.material == material).unwrap()
}

/// Mesh → scene transform of each primitive's node (Head for mesh 0, Eyes for mesh 1).
fn to_scene(json: &serde_json::Value, mesh: usize) -> Affine {
    transform::world_transforms(json).unwrap()[mesh + 1]
}

fn max_norm<'a>(v: impl Iterator<Item = &'a V3>) -> f64 {
    v.map(|&d| geom::norm(d)).fold(0.0, f64::max)
}

#[test]
fn rig_defects_are_counted_and_every_delta_is_finite() {
    let b = bake_rig("rig-defects", false, &rig_character(), "");
    let c = b.report.mesh_check.as_ref().unwrap();
    util::note(&format!("rig mesh check: {c:?}"));
    assert_eq!(c.unreferenced_vertices, fixtures_rig::UNREFERENCED_VERTICES);
    assert_eq!(
        c.repeated_index_triangles,
        fixtures_rig::REPEATED_INDEX_TRIANGLES
    );
    assert_eq!(c.zero_area_triangles, fixtures_rig::ZERO_AREA_TRIANGLES);
    assert_eq!(c.loose_vertices, fixtures_rig::LOOSE_VERTICES);
    assert_eq!(c.non_manifold_edges, fixtures_rig::NON_MANIFOLD_EDGES);
    assert_eq!(c.boundary_loops, fixtures_rig::BOUNDARY_LOOPS);
    assert_eq!(c.pieces, fixtures_rig::PIECES);
    assert!(c.welded_duplicates > 0, "UV seam and skin/scalp border");
    let solver = b.report.solver.as_ref().unwrap();
    assert_eq!(solver.held_pieces, 1, "the floating piece has no marker");
    assert_eq!(solver.loose_vertices, 1);
    assert_eq!(solver.weights.degenerate_triangles, 2);
    assert_eq!(b.report.parts.len(), 6, "{:?}", b.report.parts);

    let all = primitives(&b.glb);
    assert_eq!(all.len(), 7);
    for p in &all {
        assert_eq!(p.targets.len(), 3, "{}", p.material);
        for t in p.targets.iter().chain(p.normals.iter().flatten()) {
            assert!(t.iter().flatten().all(|x| x.is_finite()), "{}", p.material);
        }
    }
    // Excluded: zero. The skin's unreferenced vertex and floating piece: zero.
    let lashes = prim(&all, "lashes");
    assert_eq!(max_norm(lashes.targets.iter().flatten()), 0.0);
    let skin = prim(&all, "skin");
    let unref = skin
        .base
        .iter()
        .position(|p| geom::dist(*p, [0.5, 0.5, 0.5]) < 1e-6)
        .unwrap();
    let piece = skin.base.len() - 4..skin.base.len();
    for t in &skin.targets {
        assert_eq!(t[unref], [0.0; 3]);
        assert_eq!(max_norm(t[piece.clone()].iter()), 0.0);
    }
    // The face moves; the lower teeth move with the jaw (surprise opens it).
    let surprise = 2;
    let face = max_norm(skin.targets[surprise].iter());
    let jaw = max_norm(prim(&all, "teeth_lower").targets[surprise].iter());
    util::note(&format!(
        "rig surprise: face moves up to {:.2} mm, lower teeth {:.2} mm",
        face * 1e3,
        jaw * 1e3
    ));
    assert!(face > 0.005 && jaw > 0.002, "{face} {jaw}");
}

#[test]
fn skin_and_scalp_share_a_seam_by_position_and_move_as_one() {
    let b = bake_rig("rig-seam", false, &rig_character(), "");
    let all = primitives(&b.glb);
    let (skin, scalp) = (prim(&all, "skin"), prim(&all, "scalp"));
    let mut shared = 0;
    let mut worst: f64 = 0.0;
    for (i, p) in skin.base.iter().enumerate() {
        if let Some(j) = scalp.base.iter().position(|q| q == p) {
            shared += 1;
            for t in 0..3 {
                worst = worst.max(geom::dist(skin.targets[t][i], scalp.targets[t][j]));
            }
        }
    }
    util::note(&format!(
        "skin/scalp seam: {shared} shared vertices, deltas differ by {worst:e} m"
    ));
    assert!(
        shared >= 2 * 50,
        "the border runs over both sides: {shared}"
    );
    assert_eq!(worst, 0.0);
}

/// Kabsch from rest to moved points (scene space): the fit's worst residual.
fn rigid_residual(rest: &[V3], moved: &[V3]) -> f64 {
    let fit = geom::fit_transform(rest, moved, false).unwrap();
    rest.iter()
        .zip(moved)
        .map(|(&p, &q)| geom::dist(fit.apply(p), q))
        .fold(0.0, f64::max)
}

#[test]
fn rigid_primitives_move_rigidly_in_the_file() {
    for transformed in [false, true] {
        let b = bake_rig("rig-rigid-file", transformed, &rig_character(), "");
        let all = primitives(&b.glb);
        for m in ["teeth_upper", "teeth_lower", "tongue", "eye"] {
            let p = prim(&all, m);
            let xf = to_scene(&b.json, p.mesh);
            let rest: Vec<V3> = p.base.iter().map(|&x| xf.apply(x)).collect();
            for t in &p.targets {
                let moved: Vec<V3> = p
                    .base
                    .iter()
                    .zip(t)
                    .map(|(&x, &d)| xf.apply(geom::add(x, d)))
                    .collect();
                let r = rigid_residual(&rest, &moved);
                // f32 storage of ~0.1 m coordinates (through a 2x scale when transformed).
                assert!(r < 2e-7, "{m} (transformed {transformed}): residual {r} m");
            }
        }
        for part in b.report.parts.iter().filter(|p| p.role == "rigid") {
            let rms = part.marker_rms_mm_max.unwrap();
            util::note(&format!(
                "rigid {} (transformed {transformed}): markers move {rms:.3} mm RMS from rigid",
                part.part
            ));
        }
    }
}

#[test]
fn rigid_primitive_follows_a_rigid_motion_of_its_markers_within_1e9() {
    // Drive the scatter stage directly: the jaw markers move by an exact rigid motion
    // (in the scene), everything else arbitrarily; the lower teeth must follow it.
    use facebake::io::mesh::gltf_load::{self, MeshSelect, PartRule, Role};
    for transformed in [false, true] {
        let dir = temp_dir("rig-rigid-exact");
        let glb = dir.join("rig.glb");
        write::write_glb(&glb, &fixtures_rig::rig_document(transformed)).unwrap();
        let jaw: Vec<String> = ["Chin", "Chin_L1", "Chin_R1", "Chin_L2", "Chin_R2"]
            .map(String::from)
            .to_vec();
        let rule = |material: &str, role: Role| PartRule {
            node: None,
            mesh: None,
            primitive: None,
            material: Some(material.into()),
            role,
            key: "test".into(),
        };
        let select = MeshSelect {
            parts: vec![
                rule("skin", Role::Deform),
                rule("teeth_lower", Role::Rigid(jaw.clone())),
            ],
            ..Default::default()
        };
        let asset = gltf_load::load(&glb, &select, 1.0).unwrap();
        let inv = asset.solve_to_scene.inverse().unwrap();
        let specs: Vec<(String, facebake::pipeline::recipe::MarkerSpec)> = fixtures::MARKERS
            .iter()
            .map(|&(n, u, v)| {
                let p = inv.apply(fixtures::surface(u, v, 1.0));
                let spec = facebake::pipeline::recipe::MarkerSpec {
                    point: Some(p),
                    ..Default::default()
                };
                (n.to_string(), spec)
            })
            .collect();
        let features = facebake::retarget::resolve_markers(&asset.mesh, &specs).unwrap();
        // The motion: 7 degrees about an axis through the jaw hinge, plus 2 mm down.
        let q = transform::quat_matrix([
            (3.5f64).to_radians().sin(),
            0.0,
            0.0,
            (3.5f64).to_radians().cos(),
        ]);
        let hinge = [0.0, -0.02, -0.03];
        let motion = |x: V3| {
            geom::add(
                geom::add(geom::mat_vec(&q, geom::sub(x, hinge)), hinge),
                [0.0, -0.002, 0.0],
            )
        };
        let s = asset.solve_to_scene;
        let noise = util::noise(7, features.len() * 3);
        let d: Vec<V3> = features
            .iter()
            .enumerate()
            .map(|(k, f)| {
                if jaw.contains(&f.marker) {
                    let w = s.apply(f.position);
                    inv.apply_vector(geom::sub(motion(w), w))
                } else {
                    [noise[3 * k] * 1e-3, noise[3 * k + 1] * 1e-3, 0.0]
                }
            })
            .collect();
        let zero = vec![facebake::morph::deltas::Deltas::Dense(vec![
            [0.0; 3];
            asset
                .mesh
                .vertex_count(
                )
        ])];
        let sc = facebake::morph::scatter::Scatter::new(&asset, &features, &[d], &zero, None, 0.0)
            .unwrap();
        let teeth = asset
            .parts
            .iter()
            .position(|p| p.role != Role::Deform)
            .unwrap();
        let part = &asset.parts[teeth];
        // The positions-only path (quantization's grid pass) gives the written positions.
        for p in 0..asset.parts.len() {
            assert_eq!(sc.part_positions(p, 0), sc.part_target(p, 0).positions);
        }
        let (pos, _) = sc.part_target_f64(teeth, 0);
        let mut worst: f64 = 0.0;
        for (&x, &dx) in part.positions.iter().zip(&pos) {
            let got = part.to_scene.apply(geom::add(x, dx));
            worst = worst.max(geom::dist(got, motion(part.to_scene.apply(x))));
        }
        util::note(&format!(
            "rigid teeth vs the markers' exact rigid motion (transformed {transformed}): {worst:e} m"
        ));
        assert!(worst < 1e-9, "{worst}");
        assert!(sc.rigid[0].marker_rms[0] < 1e-12);
    }
}

#[test]
fn rig_frames_written_as_solved_are_the_bytes_of_frames_held_until_export() {
    // Deformed, rigid and excluded primitives, node transforms: only the parts that are
    // not rigid are written as solved; the file is the one formed from the f64 frames.
    let dir = temp_dir("rig-frames-written");
    let recipe = rig_recipe(&dir, true, &rig_character(), "  targets: frames\n");
    let (written, held) = util::frames_written_and_held(&recipe, &dir.join("out"));
    assert!(written == held, "the written frames differ");
}

#[test]
fn node_transformed_bake_equals_the_untransformed_one_in_the_scene() {
    // The transformed rig stands where the plain one does; its bake, mapped through the
    // node transforms, is the plain bake (up to the f32 rounding of the stored vertices).
    let plain = bake_rig("rig-plain", false, &rig_character(), "");
    let moved = bake_rig("rig-moved", true, &rig_character(), "");
    let (a, b) = (primitives(&plain.glb), primitives(&moved.glb));
    let mut worst: f64 = 0.0;
    let mut largest: f64 = 0.0;
    for (pa, pb) in a.iter().zip(&b) {
        let (xa, xb) = (
            to_scene(&plain.json, pa.mesh),
            to_scene(&moved.json, pb.mesh),
        );
        for (ta, tb) in pa.targets.iter().zip(&pb.targets) {
            for (da, db) in ta.iter().zip(tb) {
                let (wa, wb) = (xa.apply_vector(*da), xb.apply_vector(*db));
                largest = largest.max(geom::norm(wa));
                worst = worst.max(geom::dist(wa, wb));
            }
        }
    }
    util::note(&format!(
        "node transforms: scene deltas differ by at most {:.2e} m (largest delta {:.1} mm)",
        worst,
        largest * 1e3
    ));
    assert!(largest > 0.005);
    // Measured 8.6 µm, on the face's midline (the rest agrees to < 0.5 µm): a point marker
    // on the midline sits between two triangles and rounding of the stored vertices can
    // tip its projection (not verified further). A wrong transform is off by millimetres.
    assert!(worst < 2e-5, "{worst}");
}

#[test]
fn the_old_primitive_key_still_deforms_one_primitive() {
    let b = bake_rig(
        "rig-legacy",
        false,
        "    node: Head\n    primitive: 0\n    marker_space: scene\n",
        "",
    );
    let all = primitives(&b.glb);
    for p in &all {
        let m = max_norm(p.targets.iter().flatten());
        if p.material == "skin" {
            assert!(m > 0.005);
            assert_eq!(p.targets.len(), 3);
        } else if p.mesh == 0 {
            assert_eq!(m, 0.0, "{}", p.material);
            assert_eq!(p.targets.len(), 3);
        } else {
            assert!(p.targets.is_empty(), "mesh Eyes has no part: no targets");
        }
    }
    assert_eq!(b.json["meshes"][1].get("weights"), None);
}

#[test]
fn primitive_rules_that_cannot_work_are_errors_naming_the_key() {
    let dir = temp_dir("rig-rule-errors");
    let cases = [
        (
            "    primitives:\n      - { material: skin, role: deform }\n      - { material: hair, role: exclude }\n",
            "characters[0].primitives[1]",
            "matches no primitive",
        ),
        (
            "    primitives:\n      - { material: skin, role: deform }\n      - { material: eye, role: rigid, markers: [Chin, Chin] }\n",
            "characters[0].primitives[1].markers",
            "at least 3",
        ),
        (
            "    primitive: 0\n    primitives:\n      - { material: skin, role: deform }\n",
            "characters[0].primitive",
            "not both",
        ),
        (
            "    primitives:\n      - { material: skin, role: deform, markers: [Chin] }\n",
            "characters[0].primitives[0].markers",
            "rigid",
        ),
        (
            "    primitives:\n      - { material: teeth_lower, role: rigid, markers: [Chin, Jaw_L, Jaw_R] }\n      - { material: skin, role: deform }\n",
            "characters[0].primitives[0].markers",
            "Jaw_L",
        ),
        (
            "    primitives:\n      - { material: lashes, role: exclude }\n",
            "",
            "no primitive is given `role: deform`",
        ),
    ];
    for (character, key, message) in cases {
        let recipe = rig_recipe(&dir, false, character, "");
        let err = plan::load(&recipe, None)
            .and_then(|p| bake::bake_in_memory(&p).map(|_| ()))
            .unwrap_err()
            .to_string();
        assert!(err.contains(key) && err.contains(message), "{err}");
    }
}

#[test]
fn a_sliver_joining_an_unmarked_piece_leaves_it_held_not_singular() {
    // A grid with a marker, a separate unmarked quad, and a zero-area triangle from the
    // grid to the quad. Before the fix the sliver made them one piece: the quad's block
    // of A had no constraint and Cholesky failed (or returned garbage).
    use facebake::solve::laplacian::WeightScheme;
    use facebake::solve::{Constraint, Deformer, UnconstrainedPolicy};
    let (mut p, mut t) = util::grid(6, 6, 0.1);
    let g = p.len() as u32;
    p.extend([
        [0.3, 0.0, 0.0],
        [0.31, 0.0, 0.0],
        [0.3, 0.01, 0.0],
        [0.31, 0.01, 0.0],
    ]);
    t.extend([[g, g + 1, g + 3], [g, g + 3, g + 2]]);
    // Sliver: grid corner 5 (x = 0.1, y = 0), its midpoint with quad vertex g, and g.
    let mid = geom::scale(geom::add(p[5], p[g as usize]), 0.5);
    p.push(mid);
    t.push([5, g + 4, g]);
    for scheme in [
        WeightScheme::Convex,
        WeightScheme::Cotangent,
        WeightScheme::Uniform,
    ] {
        let c = [Constraint {
            stencil: vec![(14, 1.0)],
            weight: 5.0,
        }];
        let d = Deformer::new(&p, &t, scheme, &c, UnconstrainedPolicy::Rest).unwrap();
        assert_eq!(d.stats.held_pieces, 1);
        assert_eq!(d.stats.loose_vertices, 1);
        assert_eq!(d.stats.weights.degenerate_triangles, 1);
        let u = d.solve_frame(&[[0.0, 0.0, 0.01]]);
        assert!(u.iter().flatten().all(|x| x.is_finite()));
        assert!(u[g as usize..].iter().all(|x| *x == [0.0; 3]));
        assert!(u[14][2] > 0.009, "{:?}", u[14]);
        // Under `fail`, the quad is an unmarked piece; without the quad's own triangles
        // its vertices are loose (on the sliver only) and do not count.
        let fail = UnconstrainedPolicy::Fail;
        assert!(Deformer::new(&p, &t, scheme, &c, fail).is_err());
        let only_grid: Vec<[u32; 3]> = t
            .iter()
            .copied()
            .filter(|tr| tr.iter().all(|&v| v < g) || tr.contains(&(g + 4)))
            .collect();
        let d = Deformer::new(&p, &only_grid, scheme, &c, fail).unwrap();
        assert_eq!(d.stats.loose_vertices, 5);
        assert_eq!(d.stats.held_pieces, 0);
    }
}

#[test]
fn rig_outputs_pass_the_validator_and_import_with_every_primitives_morphs() {
    let Some(c) = util::clients("rig in validator/three/blender") else {
        return;
    };
    let mut files = Vec::new();
    for (name, transformed, format) in [
        ("rig-clients", false, "glb"),
        ("rig-clients-moved", true, "gltf"),
    ] {
        let dir = temp_dir(name);
        let recipe = rig_recipe(
            &dir,
            transformed,
            &rig_character(),
            &format!("  format: {format}\n"),
        );
        let text = std::fs::read_to_string(&recipe)
            .unwrap()
            .replace("  format: glb\n", "");
        std::fs::write(&recipe, text).unwrap();
        let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
        let rep = bake::bake(&plan).unwrap();
        files.push(PathBuf::from(&rep.characters[0].output));
    }
    for r in c.validate(&files) {
        util::note(&format!(
            "validator on {}: {} errors, {} warnings, {} infos",
            r["file"], r["numErrors"], r["numWarnings"], r["numInfos"]
        ));
        assert_eq!(r["numErrors"], 0, "{r}");
        assert_eq!(r["numWarnings"], 0, "{r}");
    }
    let names = ["anger", "happiness", "surprise"];
    for file in &files {
        let j = c.three(file, &[]);
        let meshes = j["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), HEAD_MATERIALS.len() + 1, "{j}");
        for m in meshes {
            for (k, n) in names.iter().enumerate() {
                assert_eq!(m["morphTargetDictionary"][n], k, "{m}");
            }
        }
        let clips = j["clips"].as_array().unwrap();
        assert_eq!(clips.len(), 3);
        for clip in clips {
            // one weights track per mesh object three makes (one per primitive)
            // One track per mesh object three makes (one per primitive), and one more: three
            // drives the morphs of a node's descendants from its weights channel too, so
            // Eyes (a child of Head) gets Head's track as well as its own (same values).
            assert_eq!(
                clip["tracks"].as_array().unwrap().len(),
                meshes.len() + 1,
                "{clip}"
            );
        }
        // At surprise's end, the lower teeth (mesh Head primitive 3) have moved.
        let s = c.three(file, &["--time", "1.0", "--clip", "surprise"]);
        let w = &s["meshes"][3]["sample"]["weights"];
        assert!(w[2].as_f64().unwrap() > 0.0, "{w}");

        let b = c.blender(file, &[]);
        let objs: Vec<&serde_json::Value> = b["objects"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|o| o["type"] == "MESH")
            .collect();
        assert_eq!(objs.len(), 2, "Head and Eyes: {b}");
        for o in objs {
            let keys = util::strs(&o["shape_keys"]);
            assert_eq!(keys, ["Basis", "anger", "happiness", "surprise"], "{o}");
        }
        assert_eq!(b["actions"].as_array().unwrap().len(), 3, "{b}");
    }
}

#[test]
fn the_demo_heads_uv_seam_is_welded() {
    // Its seam copies were surface(-π) and surface(+π): x = ∓1e-17, distinct in f32, so
    // the exact weld left the back of the head open along the seam (60 vertices).
    use facebake::io::mesh::gltf_load;
    let glb = fixture_dir().join("demo_head.glb");
    let a = gltf_load::load(&glb, &Default::default(), 1.0).unwrap();
    let c = &a.check;
    // seam: one copy per row; crown: one pole copy per fan triangle, welded to one
    assert_eq!(
        c.welded_duplicates,
        fixtures::HEAD_NV + fixtures::HEAD_NU - 1
    );
    assert_eq!(c.boundary_loops, 1, "only the neck opening: {c:?}");
    assert_eq!(c.non_manifold_edges, 0);
    assert_eq!(c.pieces, 1);
}

//! `facebake markers`: fitting maps from landmarks, maps from glTF nodes, region checks
//! and previews, on meshes the project generates (and on ../shared/data when present).

use facebake::core::geom::{self, V3};
use facebake::io::mesh::{TargetMesh, weld_exact};
use facebake::retarget;
use facebake::tools::fixtures;
use facebake::tools::markers::{self, FitOptions, fit::fit};

use crate::util::note;

/// The demo head as a welded mesh, its vertices moved by `warp`.
pub fn demo_mesh(warp: impl Fn(V3) -> V3) -> TargetMesh {
    let head = fixtures::head_mesh(fixtures::HEAD_NU, fixtures::HEAD_NV);
    let (welded, map) = weld_exact(&head.positions);
    let triangles = head
        .triangles
        .iter()
        .map(|t| t.map(|i| map[i as usize]))
        .collect();
    TargetMesh {
        name: "demo".into(),
        positions: welded.into_iter().map(warp).collect(),
        triangles,
        vertex_to_weld: map.clone(),
        render_to_weld: map,
    }
}

/// The true marker places on the demo head (closest point of the analytic surface point)
/// as (triangle, barycentric): they follow any warp of the vertices.
pub fn true_places(mesh: &TargetMesh) -> Vec<(String, usize, [f64; 3])> {
    fixtures::MARKERS
        .iter()
        .map(|&(n, u, v)| {
            let (t, b, _) = retarget::closest_point(mesh, fixtures::surface(u, v, 1.0)).unwrap();
            (n.to_string(), t, b)
        })
        .collect()
}

/// The synthetic capture's neutral frame (row 0), metres.
pub fn demo_source() -> Vec<(String, V3)> {
    let (pos, _) = fixtures::capture();
    fixtures::MARKERS
        .iter()
        .zip(&pos[0])
        .map(|(&(n, _, _), &p)| (n.to_string(), geom::scale(p, 1e-3)))
        .collect()
}

pub const LANDMARKS: [&str; 8] = [
    "NoseHead",
    "Leye_Inside",
    "Leye_Outside",
    "Reye_Inside",
    "Reye_Outside",
    "Mouth_Lend",
    "Mouth_Rend",
    "Chin",
];

/// A smooth non-similarity change of face shape: wider, flatter, the lower face pushed
/// forward and the sides bent back (metres; the demo head is ~0.2 m wide).
fn warp(p: V3) -> V3 {
    [
        p[0] * (1.18 + 0.8 * p[1]),
        p[1] * 0.93 + 1.5 * p[0] * p[0],
        p[2] * 0.85 - 0.6 * p[1] * p[1] - 2.0 * p[0] * p[0],
    ]
}

/// Fit on `mesh` and the max / RMS distance (m) to the true places.
fn fit_error(mesh: &TargetMesh, opts: &FitOptions, landmarks: &[&str]) -> (f64, f64, usize) {
    let truth: Vec<(String, V3)> = true_places(&demo_mesh(|p| p))
        .into_iter()
        .map(|(n, t, b)| (n, retarget::surface_point(mesh, t, b)))
        .collect();
    let lm: Vec<(String, V3)> = landmarks
        .iter()
        .map(|n| truth.iter().find(|(m, _)| m == n).unwrap().clone())
        .collect();
    let f = fit(mesh, &demo_source(), &lm, opts).unwrap();
    let d: Vec<f64> = f
        .markers
        .iter()
        .map(|m| {
            let t = truth.iter().find(|(n, _)| *n == m.name).unwrap().1;
            geom::dist(m.position, t)
        })
        .collect();
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    (d.iter().copied().fold(0.0, f64::max), rms, f.flags.len())
}

#[test]
fn fit_recovers_the_known_markers_on_the_own_neutral_and_on_a_reshaped_face() {
    // Own neutral: the capture is the demo face 8% larger, turned and moved, with 0.1 mm
    // noise; the map must come back within 0.5 mm (measured 0.26 mm max).
    let own = demo_mesh(|p| p);
    let (max, rms, flags) = fit_error(&own, &FitOptions::default(), &LANDMARKS);
    note(&format!(
        "markers fit, own neutral: max {:.2} mm, RMS {:.2} mm",
        max * 1e3,
        rms * 1e3
    ));
    assert!(max < 0.5e-3 && flags == 0, "max {max} flags {flags}");
    // A reshaped face (wider, flatter, bent): the landmark warp must bring every marker
    // within 3 mm of its true place (measured 2.71 mm max, 1.24 mm RMS), far better than
    // the similarity alone (6.61 / 3.74 mm).
    let warped = demo_mesh(warp);
    let (max, rms, flags) = fit_error(&warped, &FitOptions::default(), &LANDMARKS);
    let sim_only = FitOptions {
        landmark_warp: false,
        ..Default::default()
    };
    let (max0, rms0, _) = fit_error(&warped, &sim_only, &LANDMARKS);
    let icp = FitOptions {
        iterations: 20,
        ..Default::default()
    };
    let (max1, rms1, _) = fit_error(&warped, &icp, &LANDMARKS);
    note(&format!(
        "markers fit, reshaped face: max {:.2} mm, RMS {:.2} mm (similarity only: max {:.2}, RMS {:.2}; with 20 ICP passes: max {:.2}, RMS {:.2})",
        max * 1e3,
        rms * 1e3,
        max0 * 1e3,
        rms0 * 1e3,
        max1 * 1e3,
        rms1 * 1e3
    ));
    assert!(
        max < 3e-3 && rms < 1.5e-3 && flags == 0,
        "max {max} rms {rms}"
    );
    assert!(
        rms < 0.6 * rms0,
        "the warp must beat the similarity: {rms} vs {rms0}"
    );
    // Four landmarks (eye outer corners, mouth corners) still keep every marker in its region.
    let (max4, rms4, flags4) = fit_error(
        &warped,
        &FitOptions::default(),
        &["Leye_Outside", "Reye_Outside", "Mouth_Lend", "Mouth_Rend"],
    );
    note(&format!(
        "markers fit, reshaped face, 4 landmarks: max {:.2} mm, RMS {:.2} mm, {flags4} flags",
        max4 * 1e3,
        rms4 * 1e3
    ));
    assert!(flags4 == 0 && max4 < 8e-3, "max {max4}");
}

/// The demo head as OBJ text, its vertices numbered by `order` (order[k] = the welded
/// vertex written as line k) and its triangles reversed and rotated.
fn demo_obj(mesh: &TargetMesh, order: &[u32], reorder_faces: bool) -> String {
    let mut line_of = vec![0u32; order.len()];
    for (k, &v) in order.iter().enumerate() {
        line_of[v as usize] = k as u32;
    }
    let mut s = String::new();
    for &v in order {
        let p = mesh.positions[v as usize];
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    let mut tris = mesh.triangles.clone();
    if reorder_faces {
        tris.reverse();
        for t in &mut tris {
            t.rotate_left(1);
        }
    }
    for t in tris {
        s += &format!(
            "f {} {} {}\n",
            line_of[t[0] as usize] + 1,
            line_of[t[1] as usize] + 1,
            line_of[t[2] as usize] + 1
        );
    }
    s
}

fn landmarks_yaml(mesh: &TargetMesh) -> String {
    let truth = true_places(mesh);
    let mut s = String::from("markers:\n");
    for n in LANDMARKS {
        let (_, t, b) = truth.iter().find(|(m, _, _)| m == n).unwrap();
        let p = retarget::surface_point(mesh, *t, *b);
        s += &format!("  {n}: {{ point: [{}, {}, {}] }}\n", p[0], p[1], p[2]);
    }
    s
}

fn fit_request(dir: &std::path::Path, obj: &str, out: &str) -> markers::FitRequest {
    markers::FitRequest {
        target: markers::TargetSpec {
            path: dir.join(obj),
            select: Default::default(),
            units: None,
        },
        source: crate::util::fixtures().join("demo_expressions.trc"),
        neutral_frame: 0,
        source_units: None,
        up_axis: None,
        landmarks_file: Some(dir.join("landmarks.yaml")),
        landmarks: vec![],
        options: FitOptions::default(),
        out: dir.join(out),
    }
}

#[test]
fn a_fitted_map_survives_a_re_export_with_another_vertex_order() {
    let dir = crate::util::temp_dir("markers-reorder");
    let mesh = demo_mesh(warp);
    let n = mesh.positions.len() as u32;
    let identity: Vec<u32> = (0..n).collect();
    // A fixed scramble: multiply by a unit mod n.
    let scrambled: Vec<u32> = (0..n as u64)
        .map(|k| ((k * 7919 + 13) % n as u64) as u32)
        .collect();
    let mut seen = scrambled.clone();
    seen.sort();
    assert_eq!(seen, identity, "a permutation");
    std::fs::write(dir.join("a.obj"), demo_obj(&mesh, &identity, false)).unwrap();
    std::fs::write(dir.join("b.obj"), demo_obj(&mesh, &scrambled, true)).unwrap();
    std::fs::write(dir.join("landmarks.yaml"), landmarks_yaml(&mesh)).unwrap();

    let (fa, _) = markers::run_fit(&fit_request(&dir, "a.obj", "a.markers.yaml")).unwrap();
    // The map written for a.obj, read on b.obj: the same surface points.
    let target_b = markers::TargetSpec {
        path: dir.join("b.obj"),
        select: Default::default(),
        units: None,
    };
    let on_b = markers::run_check(&target_b, &dir.join("a.markers.yaml")).unwrap();
    assert!(on_b.flags.is_empty(), "{}", on_b.text);
    let mut worst: f64 = 0.0;
    for m in &fa.markers {
        let p = on_b.points.iter().find(|f| f.marker == m.name).unwrap();
        worst = worst.max(geom::dist(p.position, m.position));
    }
    assert!(worst < 1e-7, "map from a.obj moved on b.obj by {worst} m");
    // Fitting on b.obj itself gives the same places.
    let (fb, _) = markers::run_fit(&fit_request(&dir, "b.obj", "b.markers.yaml")).unwrap();
    let mut worst_fit: f64 = 0.0;
    for (a, b) in fa.markers.iter().zip(&fb.markers) {
        assert_eq!(a.name, b.name);
        worst_fit = worst_fit.max(geom::dist(a.position, b.position));
    }
    note(&format!(
        "markers re-export: map moved {worst:.1e} m, refit moved {worst_fit:.1e} m"
    ));
    assert!(worst_fit < 1e-6, "refit on b.obj differs by {worst_fit} m");
}

/// Swaps two entries' places in a marker-map text.
fn swap_entries(map: &str, a: &str, b: &str) -> String {
    let place = |name: &str| -> String {
        let line = map
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{name}:")))
            .unwrap();
        line.split_once(':').unwrap().1.to_string()
    };
    let (pa, pb) = (place(a), place(b));
    map.lines()
        .map(|l| {
            if l.trim_start().starts_with(&format!("{a}:")) {
                format!("  {a}:{pb}")
            } else if l.trim_start().starts_with(&format!("{b}:")) {
                format!("  {b}:{pa}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn region_check_catches_a_swapped_upper_and_lower_lip_marker() {
    let dir = crate::util::temp_dir("markers-swap");
    let head = crate::util::fixtures().join("demo_head.glb");
    let map =
        std::fs::read_to_string(crate::util::fixtures().join("demo_head.markers.yaml")).unwrap();
    std::fs::write(dir.join("ok.yaml"), &map).unwrap();
    std::fs::write(
        dir.join("swapped.yaml"),
        swap_entries(&map, "Mouth_UpR1", "Mouth_DownR"),
    )
    .unwrap();
    let run = |m: &str, png: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_facebake"))
            .args(["markers", "check"])
            .arg(&head)
            .arg("--map")
            .arg(dir.join(m))
            .output()
            .unwrap();
        let prev = std::process::Command::new(env!("CARGO_BIN_EXE_facebake"))
            .args(["markers", "preview"])
            .arg(&head)
            .arg("--map")
            .arg(dir.join(m))
            .arg("--out")
            .arg(dir.join(png))
            .args(["--height", "300"])
            .output()
            .unwrap();
        assert!(
            prev.status.success(),
            "{}",
            String::from_utf8_lossy(&prev.stderr)
        );
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    let (code, text) = run("ok.yaml", "ok.png");
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("every marker is where its name says"),
        "{text}"
    );
    let (code, text) = run("swapped.yaml", "swapped.png");
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("FLAG Mouth_UpR1: an upper-lip marker") && text.contains("FLAG Mouth_DownR"),
        "{text}"
    );
    // The preview shows the flagged markers in magenta, and only then.
    let magenta = |png: &str| {
        image::open(dir.join(png))
            .unwrap()
            .to_rgba8()
            .pixels()
            .filter(|p| p.0 == [230, 0, 200, 255])
            .count()
    };
    assert_eq!(magenta("ok.png"), 0);
    assert!(magenta("swapped.png") > 20, "flagged dots drawn");
    // Another layout's names with `as:` are checked as the names they stand for, and told
    // by their own; without `as:` there is nothing to check them against.
    let other_layout = |with_as: bool| {
        swap_entries(&map, "Mouth_UpR1", "Mouth_DownR")
            .lines()
            .map(
                |l| match l.strip_prefix("  ").and_then(|l| l.split_once(": {")) {
                    Some((n, rest)) if with_as => format!("  Q_{n}: {{ as: {n},{rest}"),
                    Some((n, rest)) => format!("  Q_{n}: {{{rest}"),
                    None => l.to_string(),
                },
            )
            .collect::<Vec<_>>()
            .join("\n")
    };
    std::fs::write(dir.join("as.yaml"), other_layout(true)).unwrap();
    std::fs::write(dir.join("unknown.yaml"), other_layout(false)).unwrap();
    let (code, text) = run("as.yaml", "as.png");
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("FLAG Q_Mouth_UpR1: (as Mouth_UpR1) an upper-lip marker"),
        "{text}"
    );
    assert!(magenta("as.png") > 20, "flagged dots drawn");
    let (_, text) = run("unknown.yaml", "unknown.png");
    assert!(text.contains("regions: not checked"), "{text}");
}

#[test]
fn a_map_from_gltf_nodes_reads_through_parented_scaled_rotated_nodes() {
    use facebake::io::mesh::transform::{Affine, local};
    use serde_json::json;
    let dir = crate::util::temp_dir("markers-nodes");
    let mut doc = fixtures::head_document(fixtures::HEAD_NU, fixtures::HEAD_NV);
    // Rig (rotated, scaled, moved) → Head (its own rotation and non-uniform scale) and
    // Markers (another rotation and scale) → one empty per marker.
    let rig = json!({ "name": "Rig", "translation": [0.3, 1.2, -0.5], "rotation": [0.0, 0.3826834, 0.0, 0.9238795], "scale": [2.0, 2.0, 2.0] });
    let head = json!({ "name": "Head", "mesh": 0, "rotation": [0.2588190, 0.0, 0.0, 0.9659258], "scale": [1.0, 1.5, 0.8], "translation": [0.0, 0.1, 0.0] });
    let group = json!({ "name": "Markers", "rotation": [0.0, 0.0, 0.5, 0.8660254], "scale": [0.5, 0.5, 0.5], "translation": [0.01, -0.02, 0.03] });
    let w_rig = local(&rig).unwrap();
    let w_head = local(&head).unwrap().then(&w_rig);
    let w_group = local(&group).unwrap().then(&w_rig);
    let to_group: Affine = w_group.inverse().unwrap();
    let mut nodes = vec![rig, head, group];
    let mut children = Vec::new();
    let mut truth = Vec::new();
    for (k, &(name, u, v)) in fixtures::MARKERS.iter().enumerate() {
        let p = fixtures::surface(u, v, 1.0);
        // 2 mm off the skin along the radius, as an artist's empty might be.
        let p = geom::scale(p, 1.0 + 0.002 / geom::norm(p));
        truth.push((name, p));
        let t = to_group.apply(w_head.apply(p));
        // One Blender duplicate suffix.
        let label = if k == 5 {
            format!("{name}.001")
        } else {
            name.to_string()
        };
        children.push(nodes.len());
        nodes.push(json!({ "name": label, "translation": t }));
    }
    nodes[0]["children"] = json!([1, 2]);
    nodes[2]["children"] = json!(children);
    doc.json["nodes"] = json!(nodes);
    doc.json["scenes"] = json!([{ "nodes": [0] }]);
    let glb = dir.join("rigged.glb");
    facebake::export::write::write_glb(&glb, &doc).unwrap();

    let target = markers::TargetSpec {
        path: glb.clone(),
        select: facebake::io::mesh::gltf_load::MeshSelect {
            node: Some("Head".into()),
            ..Default::default()
        },
        units: None,
    };
    let out = dir.join("nodes.markers.yaml");
    let (text, flags) = markers::run_nodes(&target, None, &out).unwrap();
    assert!(flags.is_empty(), "{text}");
    assert!(text.contains("41 of 41 markers found"), "{text}");
    let checked = markers::run_check(&target, &out).unwrap();
    let mesh = &checked.asset.mesh;
    let mut worst: f64 = 0.0;
    for (name, p) in &truth {
        let (t, b, d) = retarget::closest_point(mesh, *p).unwrap();
        assert!(d < 5e-3, "{name}: the empty is {d} m off the skin");
        let expect = retarget::surface_point(mesh, t, b);
        let got = checked.points.iter().find(|f| f.marker == *name).unwrap();
        worst = worst.max(geom::dist(got.position, expect));
    }
    assert!(worst < 1e-7, "node positions read wrong by {worst} m");
}

/// The fitted maps of the real targets (recipes/maps/fit_maps.sh): each passes its region
/// check on its target; on the ICT face the fit lands within a stated distance of the
/// eval's placement from the 68 Multi-PIE landmark vertices.
#[test]
fn fitted_maps_of_the_real_targets_check_out() {
    let Some(data) = crate::util::shared_data("fitted_maps_of_the_real_targets") else {
        return;
    };
    let maps = crate::util::root().join("recipes/maps");
    let cm = Some(facebake::io::mocap::Units::Cm);
    for (name, mesh, units) in [
        ("ict_facekit", "ict_facekit/neutral.obj", cm),
        ("lee_perry_smith", "lee_perry_smith/LeePerrySmith.obj", None),
        (
            "mediapipe_canonical",
            "mediapipe_canonical/canonical_face_model.obj",
            cm,
        ),
    ] {
        let target = markers::TargetSpec {
            path: data.join(mesh),
            select: Default::default(),
            units,
        };
        let map = maps.join(format!("{name}.fitted.markers.yaml"));
        let c = markers::run_check(&target, &map).unwrap();
        assert_eq!(c.points.len(), 41, "{name}");
        assert!(c.flags.is_empty(), "{name}: {}", c.text);
    }
    // ICT: the fit from 8 of the eval's markers against the eval's other 33.
    let target = markers::TargetSpec {
        path: data.join("ict_facekit/neutral.obj"),
        select: Default::default(),
        units: cm,
    };
    let fitted =
        markers::run_check(&target, &maps.join("ict_facekit.fitted.markers.yaml")).unwrap();
    let eval_map = crate::util::root().join("recipes/eval/ict_facekit.markers.yaml");
    let eval = markers::run_check(&target, &eval_map).unwrap();
    let mut d: Vec<f64> = Vec::new();
    for f in &fitted.points {
        if LANDMARKS.contains(&f.marker.as_str()) {
            continue;
        }
        let e = eval.points.iter().find(|e| e.marker == f.marker).unwrap();
        d.push(geom::dist(f.position, e.position));
    }
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    let max = d.iter().copied().fold(0.0, f64::max);
    note(&format!(
        "markers fit on ICT vs the eval placement: {} markers, RMS {:.1} mm, max {:.1} mm",
        d.len(),
        rms * 1e3,
        max * 1e3
    ));
    assert!(rms < 8e-3 && max < 16e-3, "rms {rms} max {max}");
}

/// Suzanne's hand map (subdiv) and its carry-over onto the low-poly mesh: both pass the
/// region check, and every low-poly marker is the subdiv one taken through the rotation
/// and scale stated in recipes/maps/suzanne_lowpoly.all41.landmarks.yaml, then projected
/// onto the low-poly surface (the subdiv mesh is the low-poly head smoothed by subdivision:
/// the two surfaces are up to ~0.02 units apart on a 2.7-unit head).
#[test]
fn suzanne_hand_map_carries_over_to_the_low_poly_mesh() {
    let Some(data) = crate::util::shared_data("suzanne_hand_map_carries_over") else {
        return;
    };
    let maps = crate::util::root().join("recipes/maps");
    let check = |mesh: &str, map: &str| {
        let target = markers::TargetSpec {
            path: data.join(mesh),
            select: Default::default(),
            units: None,
        };
        let c = markers::run_check(&target, &maps.join(map)).unwrap();
        assert_eq!(c.points.len(), 41, "{map}");
        assert!(c.flags.is_empty(), "{map}: {}", c.text);
        c
    };
    let sub = check("suzanne/suzanne_subdiv.obj", "suzanne_subdiv.markers.yaml");
    let low = check(
        "suzanne/suzanne_lowpoly.obj",
        "suzanne_lowpoly.markers.yaml",
    );
    // (x, y, z) -> (-x, -z, -y), scale and centre from the landmarks file's header.
    let (s, c) = (0.010212328, [6.2295e-7, -7.646312e-3, -7.396753e-3]);
    let mut worst = 0.0f64;
    for l in &low.points {
        let p = sub
            .points
            .iter()
            .find(|f| f.marker == l.marker)
            .unwrap()
            .position;
        let q = [-p[0] * s + c[0], -p[2] * s + c[1], -p[1] * s + c[2]];
        worst = worst.max(geom::dist(q, l.position));
    }
    note(&format!(
        "suzanne: low-poly map within {worst:.2e} units of the carried-over subdiv map (head 2.7 units wide)"
    ));
    // Measured 0.022 units (the projection between the two surfaces); a wrong axis or sign
    // puts markers on the other side of the head (> 1 unit).
    assert!(worst < 0.03, "{worst}");
}

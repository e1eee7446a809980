//! `retarget::correspond`: correspondence points found from a few landmarks, on the demo
//! head and on a known smooth warp of it (same topology, so the exact match of template
//! vertex v is warped vertex v).

use facebake::core::geom::{self, V3};
use facebake::io::mesh::{TargetMesh, weld_exact};
use facebake::retarget::correspond::{self, CorrespondOptions};
use facebake::retarget::{self, FeaturePoint};
use facebake::tools::fixtures;

use crate::util::note;

fn demo_mesh(warp: impl Fn(V3) -> V3) -> TargetMesh {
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

const LANDMARKS: [&str; 8] = [
    "NoseHead",
    "Leye_Inside",
    "Leye_Outside",
    "Reye_Inside",
    "Reye_Outside",
    "Mouth_Lend",
    "Mouth_Rend",
    "Chin",
];

/// The landmarks at the demo map's places (triangle + barycentric on the unwarped head),
/// on `mesh`.
fn landmarks(mesh: &TargetMesh) -> Vec<(String, V3)> {
    let plain = demo_mesh(|p| p);
    LANDMARKS
        .iter()
        .map(|&n| {
            let &(_, u, v) = fixtures::MARKERS.iter().find(|m| m.0 == n).unwrap();
            let (t, b, _) = retarget::closest_point(&plain, fixtures::surface(u, v, 1.0)).unwrap();
            (n.to_string(), retarget::surface_point(mesh, t, b))
        })
        .collect()
}

/// Gaussian bumps of 5–10 mm on a ~0.2 m head (metres): wider jaw, longer nose, eyes
/// closer together, as the eval's warped target does on the ICT face.
fn warp(p: V3) -> V3 {
    let bump = |c: V3, d: V3, s: f64| {
        let r2 = geom::dot(geom::sub(p, c), geom::sub(p, c));
        geom::scale(d, (-r2 / (2.0 * s * s)).exp())
    };
    let mut q = p;
    for side in [-1.0, 1.0] {
        q = geom::add(
            q,
            bump([0.06 * side, -0.06, 0.05], [0.010 * side, 0.0, 0.0], 0.04),
        );
        q = geom::add(
            q,
            bump([0.03 * side, 0.03, 0.08], [-0.005 * side, 0.0, 0.0], 0.025),
        );
    }
    geom::add(q, bump([0.0, 0.0, 0.1], [0.0, -0.003, 0.008], 0.02))
}

/// Distances (m) of the found character points from the warped template vertices.
fn errors(template: &[FeaturePoint], character: &[FeaturePoint], warped: &TargetMesh) -> Vec<f64> {
    template
        .iter()
        .zip(character)
        .map(|(t, c)| geom::dist(c.position, warped.positions[t.stencil[0].0 as usize]))
        .collect()
}

#[test]
fn correspondence_onto_the_template_itself_is_the_identity() {
    let mesh = demo_mesh(|p| p);
    let lm = landmarks(&mesh);
    let opts = CorrespondOptions {
        points: 150,
        ..Default::default()
    };
    let c = correspond::correspond(&mesh, &lm, &mesh, &lm, None, &opts).unwrap();
    assert_eq!(c.template.len(), 150);
    assert_eq!(c.character.len(), 150);
    let worst = errors(&c.template, &c.character, &mesh)
        .into_iter()
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "worst {worst}");
    // Distinct template vertices, every one of them.
    let mut v: Vec<u32> = c.template.iter().map(|f| f.stencil[0].0).collect();
    v.sort_unstable();
    v.dedup();
    assert_eq!(v.len(), 150);
}

#[test]
fn correspondence_on_a_known_warp_recovers_the_points_and_is_deterministic() {
    let template = demo_mesh(|p| p);
    let warped = demo_mesh(warp);
    let lm_t = landmarks(&template);
    let lm_c = landmarks(&warped);
    let moved = template
        .positions
        .iter()
        .zip(&warped.positions)
        .map(|(a, b)| geom::dist(*a, *b))
        .fold(0.0, f64::max);
    let mut means = Vec::new();
    for refine in [0, 3] {
        let opts = CorrespondOptions {
            points: 300,
            refine,
            ..Default::default()
        };
        let c = correspond::correspond(&template, &lm_t, &warped, &lm_c, None, &opts).unwrap();
        let e = errors(&c.template, &c.character, &warped);
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let max = e.iter().copied().fold(0.0, f64::max);
        note(&format!(
            "correspond on the warped demo head (warp up to {:.1} mm), refine {refine}: found vs exact mean {:.2} mm, max {:.2} mm; off surface before projection mean {:.2} mm; {} refined",
            moved * 1e3,
            mean * 1e3,
            max * 1e3,
            c.report.off_surface_mean * 1e3,
            c.report.refined
        ));
        means.push((mean, max));
        let again = correspond::correspond(&template, &lm_t, &warped, &lm_c, None, &opts).unwrap();
        assert_eq!(c, again, "the same inputs give the same points");
    }
    // The warp moves the face by up to 10 mm. Similarity and landmark warp alone leave the
    // points 4.0 mm from their exact places on average (7.7 max); the refinement (the
    // default) 2.9 mm (5.4 max). The demo head is smooth: little but the nose and the
    // eye sockets tell the surface where to slide (the ICT face in docs/eval.md: 2.0 →
    // 0.9 mm).
    let ((m0, x0), (m3, x3)) = (means[0], means[1]);
    assert!(
        m3 < 0.8 * m0 && x3 < x0,
        "refined {m3} / {x3} against {m0} / {x0}"
    );
    assert!(m3 < 3.5e-3 && x3 < 7e-3, "refined mean {m3}, max {x3}");
}

#[test]
fn correspondence_refuses_bad_landmarks_and_too_many_points() {
    let mesh = demo_mesh(|p| p);
    let lm = landmarks(&mesh);
    let opts = CorrespondOptions {
        points: 10,
        ..Default::default()
    };
    let e = correspond::correspond(&mesh, &lm[..3], &mesh, &lm, None, &opts).unwrap_err();
    assert!(e.contains("at least 4 landmarks"), "{e}");
    let e = correspond::correspond(&mesh, &lm, &mesh, &lm[1..], None, &opts).unwrap_err();
    assert!(
        e.contains("`NoseHead` is not given on the character"),
        "{e}"
    );
    let big = CorrespondOptions {
        points: mesh.positions.len() + 1,
        ..Default::default()
    };
    let e = correspond::correspond(&mesh, &lm, &mesh, &lm, None, &big).unwrap_err();
    assert!(e.contains("outer surface has"), "{e}");
}

//! The lip pull (`solve.lip_pull`) and the lip line's tension (`solve.lip_line_tension`).
//!
//! The RBF prior leaves the lips out (a function of space blends an upper-lip and a
//! lower-lip marker and closes the mouth), so between the markers the lips get only the
//! Laplacian's spread. The lip pull holds each lip vertex softly toward a field of its own
//! lip's markers: the vertex's lip is the one whose marker is nearest over the mesh's
//! edges (so the two lips of a closed mouth bag part where they touch), the field a
//! Shepard blend (`1/d²`, `d` over the edges) of that lip's markers and the mouth corners.
//! Its weight `q = b (h / s)² (1 − r / s)` fades to 0 at one marker spacing `s` from the
//! nearest lip marker (`r`); the energy gains `q² |u_v − Σ_k S_vk d_k|²`, linear in the
//! markers' motion like the prior, so `U = B d` keeps one column per marker.
//!
//! The tension holds the middle of each lip edge back like a string between the mouth
//! corners, so an opening mouth opens less than its markers. Near the lips (the vertices
//! the lip pull holds) each edge's tension is multiplied by `1 − (1 − t) cos²θ`, θ its
//! angle to the mouth's width (corner to corner, [`mouth_axis`]): `t` of the tension along
//! the lip line, all of it across.

use crate::core::edge_paths::{adjacency, distances as edge_distances};
use crate::core::geom::{self, V3};
pub use crate::retarget::Lip;

/// One lip vertex the pull holds: its weight `q` (enters squared) and its field's row,
/// `(marker, Shepard weight)` summing to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct PullRow {
    pub vertex: u32,
    pub weight: f64,
    pub field: Vec<(usize, f64)>,
}

/// How far over the edges, in marker spacings, the lips' distances are followed: beyond,
/// a vertex is on neither lip.
const REACH_SPACINGS: f64 = 4.0;

/// The rows of the lip pull at weight `q0 = b (h / s)²` (see the module docs) on the
/// vertices of `zone` (those the prior leaves out, `deform::lips_outside_prior`), in vertex
/// order. Empty without an upper-lip and a lower-lip marker.
pub fn rows(
    positions: &[V3],
    triangles: &[[u32; 3]],
    points: &[V3],
    lips: &[Option<Lip>],
    zone: &[bool],
    spacing: f64,
    q0: f64,
) -> Vec<PullRow> {
    let has = |l: Lip| lips.contains(&Some(l));
    if !(q0 > 0.0 && spacing > 0.0 && has(Lip::Upper) && has(Lip::Lower)) {
        return Vec::new();
    }
    let adjacent = adjacency(positions.len(), triangles);
    let reach = REACH_SPACINGS * spacing;
    let per_marker: Vec<Option<Vec<f64>>> = (0..points.len())
        .map(|k| {
            lips[k].map(|_| {
                let source = geom::nearest_point(positions, points[k]).unwrap_or(0) as u32;
                edge_distances(positions, &adjacent, &[source], reach)
            })
        })
        .collect();
    // Each lip's distance: the nearest of its markers' (what a search from all of them
    // at once gives, to the bit: rounding is monotone).
    let to = |lip: Lip, v: usize| {
        (0..points.len())
            .filter(|&k| lips[k] == Some(lip))
            .filter_map(|k| per_marker[k].as_ref().map(|d| d[v]))
            .fold(f64::INFINITY, f64::min)
    };
    let lip_points: Vec<V3> = (0..points.len())
        .filter(|&k| lips[k].is_some())
        .map(|k| points[k])
        .collect();
    let mut out = Vec::new();
    for (v, &p) in positions.iter().enumerate() {
        if !zone[v] {
            continue;
        }
        let r = lip_points
            .iter()
            .map(|&q| geom::dist(p, q))
            .fold(f64::INFINITY, f64::min);
        let fade = 1.0 - r / spacing;
        let (du, dl) = (to(Lip::Upper, v), to(Lip::Lower, v));
        if !(fade > 0.0) || !(du.min(dl) < f64::INFINITY) {
            continue;
        }
        let own = if du <= dl { Lip::Upper } else { Lip::Lower };
        let mut field: Vec<(usize, f64)> = Vec::new();
        let mut at_marker = None;
        for (k, d) in per_marker.iter().enumerate() {
            let (Some(d), Some(l)) = (d, lips[k]) else {
                continue;
            };
            if l != own && l != Lip::Corner || d[v] == f64::INFINITY {
                continue;
            }
            if d[v] == 0.0 {
                at_marker.get_or_insert(k);
            }
            field.push((k, 1.0 / (d[v] * d[v])));
        }
        if let Some(k) = at_marker {
            field = vec![(k, 1.0)];
        }
        let total: f64 = field.iter().map(|&(_, w)| w).sum();
        if !(total > 0.0 && total.is_finite()) {
            continue;
        }
        for f in &mut field {
            f.1 /= total;
        }
        out.push(PullRow {
            vertex: v as u32,
            weight: q0 * fade,
            field,
        });
    }
    out
}

/// The mouth's width direction: from one mouth-corner marker to the other (the two
/// farthest apart; without two corners, the two farthest-apart lip markers). Not the lip
/// markers' principal axis: a mouth ring as round as Suzanne's has none.
pub fn mouth_axis(points: &[V3], lips: &[Option<Lip>]) -> Option<V3> {
    let of = |keep: &dyn Fn(Lip) -> bool| -> Vec<V3> {
        points
            .iter()
            .zip(lips)
            .filter(|(_, l)| l.is_some_and(keep))
            .map(|(p, _)| *p)
            .collect()
    };
    let corners = of(&|l| l == Lip::Corner);
    let p = if corners.len() >= 2 {
        corners
    } else {
        of(&|_| true)
    };
    let mut best: Option<(f64, V3)> = None;
    for (k, &a) in p.iter().enumerate() {
        for &b in &p[k + 1..] {
            let d = geom::sub(a, b);
            if best.is_none_or(|(n, _)| geom::norm(d) > n) {
                best = Some((geom::norm(d), d));
            }
        }
    }
    best.filter(|&(n, _)| n > 0.0)
        .map(|(_, d)| geom::normalize(d))
}

/// The tension's factor on the edge `(a, b)` (see the module docs): `1 − (1 − t) cos²θ`
/// where both ends are near the lips (`near`, the vertices the prior leaves out), half
/// that reduction where one is, 1 elsewhere.
pub fn edge_factor(positions: &[V3], near: &[bool], axis: V3, t: f64, a: u32, b: u32) -> f64 {
    let (a, b) = (a as usize, b as usize);
    let share = (near[a] as u8 + near[b] as u8) as f64 / 2.0;
    if share == 0.0 {
        return 1.0;
    }
    let d = geom::sub(positions[a], positions[b]);
    let n = geom::norm(d);
    if !(n > 0.0) {
        return 1.0;
    }
    let c = geom::dot(d, axis) / n;
    1.0 - (1.0 - t) * share * c * c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two lip sheets 1 mm apart at their front edges (y = ±0.0005, z = 0) joined only
    /// through a bag behind; each 6 cm wide (x), vertices every 2 mm.
    fn lips() -> (Vec<V3>, Vec<[u32; 3]>) {
        let profile = [
            (0.02, 0.0),
            (0.012, 0.0),
            (0.006, 0.0),
            (0.0005, 0.0),
            (0.003, -0.004),
            (0.0, -0.01),
            (-0.003, -0.004),
            (-0.0005, 0.0),
            (-0.006, 0.0),
            (-0.012, 0.0),
            (-0.02, 0.0),
        ];
        crate::io::mesh::profile_sheet(&profile)
    }

    #[test]
    fn each_lip_vertex_follows_its_own_lip_s_markers_where_the_lips_touch() {
        let (p, t) = lips();
        let points = [
            [0.0, 0.006, 0.0],
            [0.0, -0.006, 0.0],
            [0.026, 0.0005, 0.0],
            [-0.026, 0.0005, 0.0],
        ];
        let lips = [
            Some(Lip::Upper),
            Some(Lip::Lower),
            Some(Lip::Corner),
            Some(Lip::Corner),
        ];
        // Every marker is a lip or corner marker: the zone is within one spacing of one.
        let zone: Vec<bool> = p
            .iter()
            .map(|&q| points.iter().any(|&m| geom::dist(q, m) < 0.012))
            .collect();
        let rows = rows(&p, &t, &points, &lips, &zone, 0.012, 1.0);
        assert!(!rows.is_empty());
        for r in &rows {
            let sum: f64 = r.field.iter().map(|&(_, w)| w).sum();
            assert!((sum - 1.0).abs() < 1e-12, "{r:?}");
            assert!(r.weight > 0.0 && r.weight <= 1.0);
            let q = p[r.vertex as usize];
            // The upper sheet (y > 0 at the front, the bag's upper half) never blends the
            // lower-lip marker, and the other way round, however near in space (the bag's
            // back row, y = 0, is as far from both).
            if q[1] == 0.0 {
                continue;
            }
            let upper = q[1] > 0.0;
            let other = if upper { 1 } else { 0 };
            assert!(r.field.iter().all(|&(k, _)| k != other), "{q:?}: {r:?}");
        }
        // The two front-edge vertices in the middle, 1 mm apart, are both held.
        let held = |y: f64| {
            rows.iter().any(|r| {
                p[r.vertex as usize] == [0.0, y, 0.0] || {
                    let q = p[r.vertex as usize];
                    q[0].abs() < 1e-12 && (q[1] - y).abs() < 1e-12 && q[2] == 0.0
                }
            })
        };
        assert!(held(0.0005) && held(-0.0005));
        // Without a lower-lip marker there is no pull.
        let no_lower = [Some(Lip::Upper), None, Some(Lip::Corner), Some(Lip::Corner)];
        assert!(super::rows(&p, &t, &points, &no_lower, &zone, 0.012, 1.0).is_empty());
    }

    #[test]
    fn the_lip_line_tension_scales_edges_along_the_mouth_only() {
        let p = [[0.0, 0.0, 0.0], [0.002, 0.0, 0.0], [0.0, 0.002, 0.0]];
        let near = [true, true, true];
        let axis = mouth_axis(
            &[
                [-0.025, 0.0, 0.0],
                [0.025, 0.0, 0.0],
                [0.0, 0.006, 0.0],
                [0.0, -0.006, 0.0],
            ],
            &[
                Some(Lip::Corner),
                Some(Lip::Corner),
                Some(Lip::Upper),
                Some(Lip::Lower),
            ],
        )
        .unwrap();
        assert!((axis[0].abs() - 1.0).abs() < 1e-12, "{axis:?}");
        // Along the mouth: t; across: 1; one end near the lips: half the reduction.
        assert!((edge_factor(&p, &near, axis, 0.25, 0, 1) - 0.25).abs() < 1e-12);
        assert!((edge_factor(&p, &near, axis, 0.25, 0, 2) - 1.0).abs() < 1e-12);
        assert!((edge_factor(&p, &[true, false, true], axis, 0.25, 0, 1) - 0.625).abs() < 1e-12);
        assert_eq!(
            edge_factor(&p, &[false, false, true], axis, 0.25, 0, 1),
            1.0
        );
    }
}

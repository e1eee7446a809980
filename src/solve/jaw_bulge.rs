//! The jaw bulge (`solve.jaw_bulge`, g): the soft tissue under the jaw moving out as the
//! jaw opens, where no marker reaches.
//!
//! When the chin moves down and back, the floor of the mouth drops and the tissue under
//! the jaw, squeezed between the jaw and a neck that stays, bulges out of the surface:
//! under the chin and at the jaw's angles below the ears. The 41 markers stop at the
//! chin, so nothing in the markers carries it; the Laplacian solve carries the chin's
//! backward motion on under it as a sheet, and the far pull holds it. On the ICT eval
//! (docs/eval.md) that is most of the error left in the far region: in surprise the truth
//! moves 10–11 mm out of the surface just under the chin and 1.4–3.6 mm at the neck's cut
//! edge, the solve without the bulge 9 mm and −1.5 mm (it sinks in).
//!
//! The bulge adds, to every solved shape, after the refinements,
//!
//! ```text
//! u_i += g · max(0, d̄ · b) · w_i n_i
//! ```
//!
//! - `d̄`: the mean displacement of the chin and jaw markers (markers::regions: `Chin`,
//!   `Chin_L1`, … `Chin_R2`), `b = −(up + forward)/√2` the face frame's down-and-back:
//!   the chin's opening, 0 when it moves up or forward;
//! - `n_i`: the rest vertex normal, oriented out of the head;
//! - `w_i` in [0, 1]: 1 below every marker (along the face frame's up axis) and, lower
//!   than the mouth corners, farther than [`FAR_SPACINGS`] marker spacings from every
//!   marker (the jaw's angles); ramped in over [`RAMP_SPACINGS`] marker spacings by a
//!   smoothstep, and faded out between [`FADE_SPACINGS`] and one spacing beyond (the
//!   default anchors start there: a neck and shoulders below stay).
//! - the normals are averaged over [`NORMAL_SPACINGS`] (see there).
//!
//! Every distance is in marker spacings and `g` is a length per length, so the bulge does
//! not depend on units or resolution. It is not linear in the markers (the opening is
//! clamped at 0), so it is not applied in `targets: basis`.

use crate::core::geom::{self, V3};
use crate::retarget;
use crate::retarget::regions::{self, Region};

/// Where the bulge's side part (lower than the mouth corners) starts, in marker
/// spacings from the nearest marker: where the far pull starts.
pub const FAR_SPACINGS: f64 = 1.0;
/// Width of the smoothstep ramps, marker spacings.
pub const RAMP_SPACINGS: f64 = 0.5;
/// Where the bulge starts to fade out, marker spacings from the nearest marker; it is 0
/// one spacing beyond.
pub const FADE_SPACINGS: f64 = 3.0;

/// Weight of the offset in the bulge's smooth solve, as the far pull's κ (see
/// [`solved_field`]): fitted with the gain on the ICT eval's single shapes.
pub const FIELD_FIT: f64 = 0.5;

/// How far around its region the bulge's field is solved, marker spacings (it fades
/// within about 1.4).
pub const BAND_SPACINGS: f64 = 3.0;

/// Radius of the normals' smoothing, marker spacings. Under the chin the surface turns
/// into the neck: the vertex normals there converge, and moved out along them by several
/// mm (a wide-open jaw) the crease folds over (ICT jawOpen: 18 more flipped triangles).
/// Normals averaged over half a spacing do not (and the eval's far RMS is 0.006 mm lower).
pub const NORMAL_SPACINGS: f64 = 0.5;

/// Unit normals at the vertices with `weight > 0` (zero elsewhere): the area normals of
/// the triangles whose centroids lie within `2 r`, weighted by `exp(−d²/r²)`. Triangles
/// are found through a grid of `2 r` cells, visited in a fixed order: the same sums on
/// every run.
fn smoothed_normals(positions: &[V3], triangles: &[[u32; 3]], weight: &[f64], r: f64) -> Vec<V3> {
    use std::collections::HashMap;
    let cell_of = |p: V3| p.map(|x| (x / (2.0 * r)).floor() as i64);
    let mut cells: HashMap<[i64; 3], Vec<(V3, V3)>> = HashMap::new();
    for t in triangles {
        let corners = t.map(|i| positions[i as usize]);
        let c = geom::scale(
            geom::add(geom::add(corners[0], corners[1]), corners[2]),
            1.0 / 3.0,
        );
        cells
            .entry(cell_of(c))
            .or_default()
            .push((c, geom::area_normal(corners)));
    }
    positions
        .iter()
        .zip(weight)
        .map(|(&p, &w)| {
            if w <= 0.0 {
                return [0.0; 3];
            }
            let k = cell_of(p);
            let mut acc = [0.0; 3];
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(list) = cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                            continue;
                        };
                        for &(c, n) in list {
                            let d2 = geom::dot(geom::sub(c, p), geom::sub(c, p));
                            if d2 < 4.0 * r * r {
                                acc = geom::add(acc, geom::scale(n, (-d2 / (r * r)).exp()));
                            }
                        }
                    }
                }
            }
            geom::normalize(acc)
        })
        .collect()
}

/// The bulge as a smooth surface motion rather than a per-vertex offset:
///
/// ```text
/// δ = argmin ‖L δ‖² + Σ_markers 5² |δ_m|² + Σ_i (c w_i)² |δ_i − n_i|²,   c = FIELD_FIT (h / s)²
/// ```
///
/// (uniform Laplacian, `h` the mean edge length, `s` the marker spacing; the vertices
/// beyond the fade anchored at rest). The offset `w_i n_i` rises from 0 to its full
/// length over half a marker spacing along normals that turn by 90° from the chin to the
/// neck: moved out by it, the skin folds along the ramps (on lee_perry_smith's jaw_open
/// 761 creases against 211 without it). The bending energy spreads the same motion as a
/// smooth sheet that stays at the markers.
fn solved_field(
    positions: &[V3],
    triangles: &[[u32; 3]],
    field: &[V3],
    weight: &[f64],
    markers: &[V3],
    spacing: f64,
) -> Result<Vec<V3>, String> {
    use crate::solve::{Constraint, Deformer, UnconstrainedPolicy};
    let h = crate::solve::deform::mean_edge_length(positions, triangles);
    let c = FIELD_FIT * (h / spacing).powi(2);
    // The field fades within about 1.4 spacings of its region (`1 / √FIELD_FIT`): it is
    // solved on the region and BAND_SPACINGS of mesh around it, held at 0 at the band's
    // edge, not on the whole mesh.
    let rings = if h > 0.0 {
        (BAND_SPACINGS * spacing / h).ceil() as usize
    } else {
        0
    };
    let (sub, edge) = band(positions.len(), triangles, weight, rings);
    let mut local = vec![u32::MAX; positions.len()];
    for (k, &v) in sub.iter().enumerate() {
        local[v as usize] = k as u32;
    }
    let sub_positions: Vec<V3> = sub.iter().map(|&v| positions[v as usize]).collect();
    let sub_triangles: Vec<[u32; 3]> = triangles
        .iter()
        .filter(|t| t.iter().all(|&v| local[v as usize] != u32::MAX))
        .map(|t| t.map(|v| local[v as usize]))
        .collect();
    let nearest_vertex = |p: V3| geom::nearest_point(positions, p).unwrap_or(0) as u32;
    let mut constraints: Vec<Constraint> = Vec::new();
    let mut goals: Vec<V3> = Vec::new();
    for &p in markers {
        let v = local[nearest_vertex(p) as usize];
        if v != u32::MAX {
            constraints.push(Constraint {
                stencil: vec![(v, 1.0)],
                weight: 5.0,
            });
            goals.push([0.0; 3]);
        }
    }
    for (k, &v) in sub.iter().enumerate() {
        constraints.push(Constraint {
            stencil: vec![(k as u32, 1.0)],
            weight: c,
        });
        goals.push(field[v as usize]);
    }
    let nearest = retarget::nearest_distances(&sub_positions, markers);
    let anchors: Vec<(u32, f64)> = (0..sub.len())
        .filter(|&k| edge[k] || nearest[k] > (FADE_SPACINGS + 1.0) * spacing)
        .map(|k| (k as u32, 1.0))
        .collect();
    let d = Deformer::with_anchors(
        &sub_positions,
        &sub_triangles,
        crate::solve::laplacian::WeightScheme::Uniform,
        &constraints,
        &anchors,
        0.0,
        UnconstrainedPolicy::Rest,
    )
    .map_err(|e| format!("the jaw bulge's field: {e}"))?;
    let solved = d.solve_frame(&goals);
    let mut out = vec![[0.0; 3]; positions.len()];
    for (k, &v) in sub.iter().enumerate() {
        out[v as usize] = solved[k];
    }
    Ok(out)
}

/// The vertices with `weight > 0` and those up to `rings` edges from them, ascending, and
/// per such vertex whether it is on the last ring (the band's edge).
fn band(n: usize, triangles: &[[u32; 3]], weight: &[f64], rings: usize) -> (Vec<u32>, Vec<bool>) {
    let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            adjacency[a as usize].push(b);
            adjacency[b as usize].push(a);
        }
    }
    let mut ring = vec![usize::MAX; n];
    let mut front: Vec<u32> = (0..n as u32)
        .filter(|&v| weight[v as usize] > 0.0)
        .collect();
    for &v in &front {
        ring[v as usize] = 0;
    }
    for r in 1..=rings {
        let mut next = Vec::new();
        for &v in &front {
            for &w in &adjacency[v as usize] {
                if ring[w as usize] == usize::MAX {
                    ring[w as usize] = r;
                    next.push(w);
                }
            }
        }
        front = next;
    }
    let sub: Vec<u32> = (0..n as u32)
        .filter(|&v| ring[v as usize] != usize::MAX)
        .collect();
    let edge = sub
        .iter()
        .map(|&v| rings > 0 && ring[v as usize] == rings)
        .collect();
    (sub, edge)
}

/// The bulge of one target: a field per unit of chin opening and the markers that drive it.
#[derive(Debug, Clone, PartialEq)]
pub struct JawBulge {
    /// The motion per unit of chin opening, mesh space ([`solved_field`]).
    field: Vec<V3>,
    /// `w_i`, the region's weight per vertex.
    region: Vec<f64>,
    /// The per-vertex offset `w_i n_i` the field is solved from.
    #[cfg(test)]
    offset: Vec<V3>,
    /// Indices of the chin and jaw markers (into the marker list the shapes' `d` follows).
    drivers: Vec<usize>,
    /// Down-and-back, unit, mesh space.
    direction: V3,
    gain: f64,
    /// Vertices with `w_i > 0`.
    pub vertices: usize,
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl JawBulge {
    /// The bulge of a target with rest `positions`, `triangles` and named marker points
    /// (mesh space, in the order of the shapes' marker displacements). Err says why the
    /// markers do not allow one: no face frame, no chin or jaw marker, no mouth corner.
    pub fn new(
        positions: &[V3],
        triangles: &[[u32; 3]],
        markers: &[(String, V3)],
        gain: f64,
    ) -> Result<JawBulge, String> {
        let frame = regions::face_frame(markers)?;
        let in_region = |rs: &[Region]| -> Vec<usize> {
            markers
                .iter()
                .enumerate()
                .filter(|(_, (n, _))| regions::classify(n).is_some_and(|(_, r)| rs.contains(&r)))
                .map(|(k, _)| k)
                .collect()
        };
        let drivers = in_region(&[Region::Chin, Region::Jaw]);
        if drivers.is_empty() {
            return Err(
                "no chin or jaw marker (Chin, Chin_L1, ...) to measure the jaw's opening".into(),
            );
        }
        let corners = in_region(&[Region::MouthCorner]);
        if corners.is_empty() {
            return Err("no mouth corner marker (Mouth_Lend, Mouth_Rend)".into());
        }
        let up = |p: V3| frame.local(p)[1];
        let lowest = markers
            .iter()
            .map(|(_, p)| up(*p))
            .fold(f64::INFINITY, f64::min);
        let mouth = corners.iter().map(|&k| up(markers[k].1)).sum::<f64>() / corners.len() as f64;
        let points: Vec<V3> = markers.iter().map(|(_, p)| *p).collect();
        let s = retarget::median_spacing(&points);
        if !(s > 0.0) {
            return Err("the markers have no spacing (fewer than 2, or all at one point)".into());
        }
        let nearest = retarget::nearest_distances(positions, &points);
        let ramp = RAMP_SPACINGS * s;
        let weight: Vec<f64> = positions
            .iter()
            .zip(&nearest)
            .map(|(&p, &r)| {
                let y = up(p);
                let below = smoothstep((lowest - y) / ramp);
                let side =
                    smoothstep((r - FAR_SPACINGS * s) / ramp) * smoothstep((mouth - y) / ramp);
                below.max(side) * (1.0 - smoothstep((r - FADE_SPACINGS * s) / s))
            })
            .collect();
        let normals = smoothed_normals(positions, triangles, &weight, NORMAL_SPACINGS * s);
        // Out of the head: the winding's normals, flipped if in the bulge's own region
        // they point toward the face frame's origin (a mesh wound the other way).
        let outward: f64 = (0..positions.len())
            .map(|i| weight[i] * geom::dot(normals[i], geom::sub(positions[i], frame.origin)))
            .sum();
        let sign = if outward < 0.0 { -1.0 } else { 1.0 };
        let field: Vec<V3> = normals
            .iter()
            .zip(&weight)
            .map(|(&n, &w)| {
                if w > 0.0 {
                    geom::scale(n, sign * w)
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let solved = solved_field(positions, triangles, &field, &weight, &points, s)?;
        Ok(JawBulge {
            vertices: weight.iter().filter(|&&w| w > 0.0).count(),
            #[cfg(test)]
            offset: field,
            field: solved,
            region: weight,
            drivers,
            direction: geom::scale(
                geom::add(frame.up, frame.forward),
                -std::f64::consts::FRAC_1_SQRT_2,
            ),
            gain,
        })
    }

    /// The chin's opening in a shape with marker displacements `d`: how far the chin and
    /// jaw markers moved down and back on average (0 if up or forward), mesh units.
    pub fn opening(&self, d: &[V3]) -> f64 {
        let mean = self
            .drivers
            .iter()
            .fold([0.0; 3], |a, &k| geom::add(a, d[k]));
        (geom::dot(mean, self.direction) / self.drivers.len() as f64).max(0.0)
    }

    /// Adds the bulge of the shape with marker displacements `d` to its vertex motion `u`.
    pub fn apply(&self, d: &[V3], u: &mut [V3]) {
        assert_eq!(u.len(), self.field.len(), "one motion per vertex");
        let s = self.gain * self.opening(d);
        if s == 0.0 {
            return;
        }
        for (ui, &f) in u.iter_mut().zip(&self.field) {
            *ui = geom::add(*ui, geom::scale(f, s));
        }
    }

    /// The region's weight `w_i` of vertex `i`.
    pub fn weight(&self, i: usize) -> f64 {
        self.region[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::fixtures;

    const G: f64 = 0.3;

    /// The demo head's rest positions, triangles and named marker points.
    type Face = (Vec<V3>, Vec<[u32; 3]>, Vec<(String, V3)>);

    fn demo() -> Face {
        let head = fixtures::head_mesh(48, 40);
        let markers = fixtures::MARKERS
            .iter()
            .map(|&(n, u, v)| (n.to_string(), fixtures::surface(u, v, 1.0)))
            .collect();
        (head.positions, head.triangles, markers)
    }

    /// Vertices well inside the region below every marker: more than a ramp below the
    /// lowest marker, less than the fade's start from the nearest.
    fn well_below(p: &[V3], m: &[(String, V3)]) -> Vec<usize> {
        let frame = regions::face_frame(m).unwrap();
        let points: Vec<V3> = m.iter().map(|(_, q)| *q).collect();
        let s = retarget::median_spacing(&points);
        let lowest = points
            .iter()
            .map(|&q| frame.local(q)[1])
            .fold(f64::INFINITY, f64::min);
        let nearest = retarget::nearest_distances(p, &points);
        (0..p.len())
            .filter(|&i| {
                frame.local(p[i])[1] < lowest - RAMP_SPACINGS * s && nearest[i] < FADE_SPACINGS * s
            })
            .collect()
    }

    fn chin_opening(m: &[(String, V3)], amount: f64) -> Vec<V3> {
        let frame = regions::face_frame(m).unwrap();
        let down_back = geom::scale(
            geom::add(frame.up, frame.forward),
            -amount * std::f64::consts::FRAC_1_SQRT_2,
        );
        m.iter()
            .map(|(n, _)| {
                if n.starts_with("Chin") {
                    down_back
                } else {
                    [0.0; 3]
                }
            })
            .collect()
    }

    #[test]
    fn the_region_is_under_the_jaw_and_nowhere_above_the_mouth() {
        let (p, t, m) = demo();
        let b = JawBulge::new(&p, &t, &m, G).unwrap();
        let frame = regions::face_frame(&m).unwrap();
        let mouth = frame.local(m.iter().find(|(n, _)| n == "Mouth_Lend").unwrap().1)[1];
        assert!(b.vertices > 0);
        let d = chin_opening(&m, 0.01);
        let mut u = vec![[0.0; 3]; p.len()];
        b.apply(&d, &mut u);
        let peak = u.iter().map(|&x| geom::norm(x)).fold(0.0, f64::max);
        let points: Vec<V3> = m.iter().map(|(_, q)| *q).collect();
        let spacing = retarget::median_spacing(&points);
        for (i, &q) in p.iter().enumerate() {
            let w = b.weight(i);
            assert!((0.0..=1.0 + 1e-12).contains(&w));
            assert!(
                frame.local(q)[1] <= mouth || w == 0.0,
                "vertex {i} at {q:?} is above the mouth corners and has weight {w}"
            );
            // The smooth field reaches a little past its region, not up the face.
            if frame.local(q)[1] > mouth + spacing {
                let len = geom::norm(u[i]);
                assert!(len < 0.05 * peak, "vertex {i} at {q:?}: {len} of {peak}");
            }
        }
        // At the markers it is (almost) still: the solve's constraints are not disturbed.
        for (_, q) in &m {
            let near = (0..p.len())
                .min_by(|&a, &c| geom::dist(p[a], *q).total_cmp(&geom::dist(p[c], *q)))
                .unwrap();
            assert!(geom::norm(u[near]) < 0.05 * peak, "{q:?}");
        }
        let under = well_below(&p, &m);
        assert!(under.len() > 10, "{} vertices under the chin", under.len());
        for &i in &under {
            assert!(
                b.weight(i) > 0.999,
                "vertex {i} at {:?}: {}",
                p[i],
                b.weight(i)
            );
        }
    }

    #[test]
    fn an_opening_jaw_pushes_the_tissue_out_and_a_closing_one_does_not() {
        let (p, t, m) = demo();
        let b = JawBulge::new(&p, &t, &m, G).unwrap();
        let d = chin_opening(&m, 0.01);
        assert!((b.opening(&d) - 0.01).abs() < 1e-12, "{}", b.opening(&d));
        let mut u = vec![[0.0; 3]; p.len()];
        b.apply(&d, &mut u);
        let normals = crate::io::mesh::vertex_normals(&p, &t);
        let peak = u.iter().map(|&x| geom::norm(x)).fold(0.0, f64::max);
        assert!(peak <= G * 0.01 * 1.05, "{peak}");
        // Under the chin the tissue moves out of the surface (the demo is wound outward)
        // by most of g times the opening.
        let under = well_below(&p, &m);
        for &i in &under {
            let len = geom::norm(u[i]);
            assert!(len > 0.5 * G * 0.01, "{i}: {len}");
            assert!(geom::dot(u[i], normals[i]) > 0.7 * len, "{i}");
        }
        // Twice the opening, twice the bulge.
        let mut u2 = vec![[0.0; 3]; p.len()];
        b.apply(&chin_opening(&m, 0.02), &mut u2);
        for i in 0..p.len() {
            assert!(geom::dist(u2[i], geom::scale(u[i], 2.0)) < 1e-15);
        }
        // The chin moving up and forward (a closing, pushing jaw): nothing.
        let mut u3 = vec![[0.0; 3]; p.len()];
        b.apply(&chin_opening(&m, -0.01), &mut u3);
        assert!(u3.iter().all(|&x| x == [0.0; 3]));
        // Sideways (jaw left): nothing either.
        let frame = regions::face_frame(&m).unwrap();
        let side: Vec<V3> = m
            .iter()
            .map(|(n, _)| {
                if n.starts_with("Chin") {
                    geom::scale(frame.left, 0.01)
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        assert!(b.opening(&side).abs() < 1e-15);
    }

    #[test]
    fn a_mesh_wound_the_other_way_still_bulges_out() {
        let (p, t, m) = demo();
        let flipped: Vec<[u32; 3]> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let b = JawBulge::new(&p, &t, &m, G).unwrap();
        let f = JawBulge::new(&p, &flipped, &m, G).unwrap();
        assert_eq!(b.vertices, f.vertices);
        // The same up to rounding (the centroids sum their corners in another order).
        let worst = b
            .field
            .iter()
            .zip(&f.field)
            .map(|(&x, &y)| geom::dist(x, y))
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "the fields differ by {worst}");
    }

    #[test]
    fn markers_without_a_chin_say_so() {
        let (p, t, m) = demo();
        let without = |drop: fn(&str) -> bool| -> String {
            let kept: Vec<(String, V3)> = m.iter().filter(|(n, _)| !drop(n)).cloned().collect();
            JawBulge::new(&p, &t, &kept, G).unwrap_err()
        };
        let e = without(|n| n.starts_with("Chin"));
        assert!(e.contains("no chin or jaw marker"), "{e}");
        let e = without(|n| n.ends_with("end"));
        assert!(e.contains("no mouth corner"), "{e}");
        let anonymous: Vec<(String, V3)> = m
            .iter()
            .enumerate()
            .map(|(k, (_, q))| (format!("M{k}"), *q))
            .collect();
        let e = JawBulge::new(&p, &t, &anonymous, G).unwrap_err();
        assert!(e.contains("pairs"), "{e}");
    }

    #[test]
    fn a_wide_open_jaw_bulges_the_skin_without_folding_it() {
        // The chin 4 cm down and back at g = 0.5: 2 cm of bulge under the chin of a head
        // 0.2 m tall. The per-vertex offset folds such skin; the solved field bends it.
        let (p, t, m) = demo();
        let b = JawBulge::new(&p, &t, &m, 0.5).unwrap();
        let mut u = vec![[0.0; 3]; p.len()];
        b.apply(&chin_opening(&m, 0.04), &mut u);
        let points: Vec<V3> = m.iter().map(|(_, q)| *q).collect();
        let mesh = crate::tools::eval::quality::QualityMesh::new(&p, &t, &[], &[], &points);
        let q = mesh.measure(&p, &u);
        assert!(q.far_max > 0.01, "{}", q.far_max);
        // The same motion as the per-vertex offset along the normals.
        let s = 0.5 * b.opening(&chin_opening(&m, 0.04));
        let raw: Vec<V3> = b.offset.iter().map(|&f| geom::scale(f, s)).collect();
        let r = mesh.measure(&p, &raw);
        assert!(
            q.deep_creases * 5 <= r.deep_creases && q.creases < r.creases && q.flipped <= r.flipped,
            "solved {q:?}, offset {r:?}"
        );
    }
}

//! What a person sees in a clone, measured without a ground truth: creases, flipped
//! triangles, lips and lids that cross, and how far the skin moves where no marker is.
//!
//! - **Creases**: edges of the position-welded mesh (UV seams joined) whose signed fold
//!   (dihedral) angle changes by more than [`CREASE_DEG`] (and [`DEEP_CREASE_DEG`])
//!   between rest and the clone. A smooth bend spread over many edges turns each one by a
//!   little; a fold turns a few by a lot.
//! - **Crossings**: triangles of a region (the lip band, the eyelid bands) that pass
//!   through another triangle of the same region sharing no vertex with it, counted only
//!   where they did not cross at rest: an upper lip pushed through the lower, a lid
//!   through the other.
//! - **Far motion**: the largest displacement of a vertex farther than
//!   [`FAR_SPACINGS`] marker spacings from every marker.

use crate::core::geom::{self, V3};

/// A fold angle change counted as a crease, degrees.
pub const CREASE_DEG: f64 = 15.0;
/// A fold angle change counted as a deep crease, degrees.
pub const DEEP_CREASE_DEG: f64 = 30.0;
/// Where "no marker reaches" starts, marker spacings from the nearest marker.
pub const FAR_SPACINGS: f64 = 1.5;

/// The numbers of one clone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quality {
    /// Edges whose fold angle changed by more than [`CREASE_DEG`] / [`DEEP_CREASE_DEG`].
    pub creases: usize,
    pub deep_creases: usize,
    /// Triangles turned past 90° from rest.
    pub flipped: usize,
    /// Crossing triangles in the lip band and in the eyelid bands (None: no such band).
    pub lip_crossings: Option<usize>,
    pub lid_crossings: Option<usize>,
    /// Largest |u| farther than [`FAR_SPACINGS`] from every marker, mesh units.
    pub far_max: f64,
}

/// An interior edge of the welded mesh: its two triangles and its ends as the first
/// triangle orders them.
#[derive(Debug, Clone, Copy)]
struct Edge {
    t: [u32; 2],
    ends: [u32; 2],
    rest_fold: f64,
}

/// A triangle set whose crossings are counted, with the triangles that already cross at
/// rest (never counted).
#[derive(Debug, Clone)]
struct Band {
    triangles: Vec<u32>,
    at_rest: Vec<bool>,
}

/// One rest mesh, prepared once for many clones.
#[derive(Debug, Clone)]
pub struct QualityMesh {
    rest: Vec<V3>,
    /// Triangles on the welded vertices.
    welded: Vec<[u32; 3]>,
    /// Input vertex → welded vertex.
    map: Vec<u32>,
    /// The original triangles (for flips).
    triangles: Vec<[u32; 3]>,
    edges: Vec<Edge>,
    lips: Option<Band>,
    lids: Option<Band>,
    far: Vec<bool>,
}

impl QualityMesh {
    /// `rest` and `triangles` as the clones are given; `lips`, `lids` per vertex (an
    /// empty or all-false mask: no band); `markers` the marker points on the rest mesh.
    pub fn new(
        rest: &[V3],
        triangles: &[[u32; 3]],
        lips: &[bool],
        lids: &[bool],
        markers: &[V3],
    ) -> QualityMesh {
        let (points, map) = crate::io::mesh::weld_exact(rest);
        let welded: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| map[i as usize]))
            .collect();
        let edges = interior_edges(&welded)
            .into_iter()
            .filter_map(|(t, ends)| {
                let fold = fold_angle(&points, &welded, t, ends)?;
                Some(Edge {
                    t,
                    ends,
                    rest_fold: fold,
                })
            })
            .collect();
        let band = |mask: &[bool]| -> Option<Band> {
            let tris: Vec<u32> = (0..triangles.len() as u32)
                .filter(|&k| {
                    triangles[k as usize]
                        .iter()
                        .all(|&i| mask.get(i as usize) == Some(&true))
                })
                .collect();
            if tris.is_empty() {
                return None;
            }
            let at_rest = crossing(&points, &welded, &tris);
            Some(Band {
                triangles: tris,
                at_rest,
            })
        };
        let spacing = crate::retarget::median_spacing(markers);
        let far = rest
            .iter()
            .map(|&p| {
                markers
                    .iter()
                    .all(|&m| geom::dist(p, m) > FAR_SPACINGS * spacing)
            })
            .collect();
        let (lips, lids) = (band(lips), band(lids));
        QualityMesh {
            rest: points,
            welded,
            map,
            triangles: triangles.to_vec(),
            edges,
            lips,
            lids,
            far,
        }
    }

    /// Welded positions of `rest + u`: each welded vertex moves as its first input vertex.
    fn moved(&self, u: &[V3]) -> Vec<V3> {
        let mut moved = self.rest.clone();
        let mut seen = vec![false; moved.len()];
        for (i, &w) in self.map.iter().enumerate() {
            if !seen[w as usize] {
                seen[w as usize] = true;
                moved[w as usize] = geom::add(self.rest[w as usize], u[i]);
            }
        }
        moved
    }

    /// Per interior edge, how much its fold angle changed from rest to `moved`, radians
    /// (None where a triangle is degenerate).
    fn fold_changes<'a>(&'a self, moved: &'a [V3]) -> impl Iterator<Item = Option<f64>> + 'a {
        self.edges.iter().map(move |e| {
            let fold = fold_angle(moved, &self.welded, e.t, e.ends)?;
            let change = (fold - e.rest_fold).abs();
            Some(if change > std::f64::consts::PI {
                2.0 * std::f64::consts::PI - change
            } else {
                change
            })
        })
    }

    /// Creases (over [`CREASE_DEG`]) of the clone `rest + u` at edges where the true
    /// shape `rest + truth` has none: the folds the truth does not make.
    pub fn creases_not_in(&self, u: &[V3], truth: &[V3]) -> usize {
        let lo = CREASE_DEG.to_radians();
        let (clone, real) = (self.moved(u), self.moved(truth));
        self.fold_changes(&clone)
            .zip(self.fold_changes(&real))
            .filter(|&(c, t)| c.is_some_and(|c| c > lo) && !t.is_some_and(|t| t > lo))
            .count()
    }

    /// The numbers of the clone `rest + u` (`u` per input vertex).
    pub fn measure(&self, rest: &[V3], u: &[V3]) -> Quality {
        let moved = self.moved(u);
        let (lo, hi) = (CREASE_DEG.to_radians(), DEEP_CREASE_DEG.to_radians());
        let (mut creases, mut deep_creases) = (0, 0);
        for change in self.fold_changes(&moved).flatten() {
            creases += usize::from(change > lo);
            deep_creases += usize::from(change > hi);
        }
        let flipped = geom::flipped_triangles(rest, &self.triangles, u)
            .iter()
            .filter(|&&f| f)
            .count();
        let count = |b: &Option<Band>| {
            b.as_ref().map(|b| {
                crossing(&moved, &self.welded, &b.triangles)
                    .iter()
                    .zip(&b.at_rest)
                    .filter(|&(&now, &before)| now && !before)
                    .count()
            })
        };
        let far_max = u
            .iter()
            .zip(&self.far)
            .filter(|&(_, &f)| f)
            .map(|(&d, _)| geom::norm(d))
            .fold(0.0, f64::max);
        Quality {
            creases,
            deep_creases,
            flipped,
            lip_crossings: count(&self.lips),
            lid_crossings: count(&self.lids),
            far_max,
        }
    }
}

/// Edges with exactly two triangles that run them in opposite directions (consistently
/// oriented): `([first, second], [a, b])` with `a → b` in the first, in a fixed order.
fn interior_edges(triangles: &[[u32; 3]]) -> Vec<([u32; 2], [u32; 2])> {
    let mut half: Vec<((u32, u32), u32, bool)> = Vec::with_capacity(3 * triangles.len());
    for (k, t) in triangles.iter().enumerate() {
        for j in 0..3 {
            let (a, b) = (t[j], t[(j + 1) % 3]);
            if a != b {
                half.push(((a.min(b), a.max(b)), k as u32, a < b));
            }
        }
    }
    half.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < half.len() {
        let mut j = i;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        if j - i == 2 && half[i].2 != half[i + 1].2 {
            let (key, (t0, fwd0), (t1, _)) = (
                half[i].0,
                (half[i].1, half[i].2),
                (half[i + 1].1, half[i + 1].2),
            );
            let ends = if fwd0 { [key.0, key.1] } else { [key.1, key.0] };
            out.push(([t0, t1], ends));
        }
        i = j;
    }
    out
}

/// The signed fold angle at an edge, radians in (−π, π]: 0 flat, positive when the
/// surface bends one way along the edge's direction in the first triangle. None when
/// either triangle has no area.
fn fold_angle(p: &[V3], triangles: &[[u32; 3]], t: [u32; 2], [a, b]: [u32; 2]) -> Option<f64> {
    let normal = |k: u32| {
        let n = geom::area_normal(triangles[k as usize].map(|i| p[i as usize]));
        let l = geom::norm(n);
        (l > 0.0 && l.is_finite()).then(|| geom::scale(n, 1.0 / l))
    };
    let (n0, n1) = (normal(t[0])?, normal(t[1])?);
    let e = geom::sub(p[b as usize], p[a as usize]);
    let el = geom::norm(e);
    if !(el > 0.0) {
        return None;
    }
    let sin = geom::dot(geom::cross(n0, n1), e) / el;
    Some(sin.atan2(geom::dot(n0, n1)))
}

/// Per triangle of `set`: whether it passes through another triangle of `set` that
/// shares no vertex with it. Candidates by sweep over the x extent.
fn crossing(p: &[V3], triangles: &[[u32; 3]], set: &[u32]) -> Vec<bool> {
    let boxes: Vec<(V3, V3)> = set
        .iter()
        .map(|&k| {
            let c = triangles[k as usize].map(|i| p[i as usize]);
            let mut lo = c[0];
            let mut hi = c[0];
            for q in &c[1..] {
                for d in 0..3 {
                    lo[d] = lo[d].min(q[d]);
                    hi[d] = hi[d].max(q[d]);
                }
            }
            (lo, hi)
        })
        .collect();
    let mut order: Vec<usize> = (0..set.len()).collect();
    order.sort_by(|&a, &b| boxes[a].0[0].total_cmp(&boxes[b].0[0]).then(a.cmp(&b)));
    let mut hit = vec![false; set.len()];
    for (oi, &i) in order.iter().enumerate() {
        for &j in &order[oi + 1..] {
            if boxes[j].0[0] > boxes[i].1[0] {
                break;
            }
            let overlap =
                (1..3).all(|d| boxes[j].0[d] <= boxes[i].1[d] && boxes[i].0[d] <= boxes[j].1[d]);
            if !overlap {
                continue;
            }
            let (ta, tb) = (triangles[set[i] as usize], triangles[set[j] as usize]);
            if ta.iter().any(|v| tb.contains(v)) {
                continue;
            }
            let (a, b) = (ta.map(|v| p[v as usize]), tb.map(|v| p[v as usize]));
            if triangles_cross(a, b) {
                hit[i] = true;
                hit[j] = true;
            }
        }
    }
    hit
}

/// Whether two triangles pass through each other: an edge of one crosses the other's
/// interior (touching and coplanar contact are not crossing).
fn triangles_cross(a: [V3; 3], b: [V3; 3]) -> bool {
    (0..3).any(|k| segment_crosses(a[k], a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_crosses(b[k], b[(k + 1) % 3], a))
}

fn volume(a: V3, b: V3, c: V3, d: V3) -> f64 {
    geom::dot(
        geom::sub(b, a),
        geom::cross(geom::sub(c, a), geom::sub(d, a)),
    )
}

fn segment_crosses(p: V3, q: V3, [a, b, c]: [V3; 3]) -> bool {
    let (vp, vq) = (volume(a, b, c, p), volume(a, b, c, q));
    if !(vp * vq < 0.0) {
        return false;
    }
    let s = [volume(p, q, a, b), volume(p, q, b, c), volume(p, q, c, a)];
    s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat grid of `n × n` squares in the xy plane, `h` apart, two triangles each.
    fn grid(n: usize, h: f64) -> (Vec<V3>, Vec<[u32; 3]>) {
        let p: Vec<V3> = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| [i as f64 * h, j as f64 * h, 0.0]))
            .collect();
        let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        (p, t)
    }

    fn mesh(p: &[V3], t: &[[u32; 3]]) -> QualityMesh {
        QualityMesh::new(p, t, &[], &[], &[[0.0; 3], [1.0, 0.0, 0.0]])
    }

    #[test]
    fn a_fold_put_in_on_purpose_is_a_crease_and_a_smooth_bend_is_not() {
        let (n, h) = (40, 0.01);
        let (p, t) = grid(n, h);
        let m = mesh(&p, &t);
        // A smooth bend: the sheet rolled onto a cylinder of radius 0.3 (0.4 m of sheet:
        // 76° in all, under 2° per edge).
        let r = 0.3;
        let bend: Vec<V3> = p
            .iter()
            .map(|q| {
                let a = q[0] / r;
                [r * a.sin() - q[0], 0.0, r * (1.0 - a.cos())]
            })
            .collect();
        let q = m.measure(&p, &bend);
        assert_eq!((q.creases, q.deep_creases, q.flipped), (0, 0, 0));
        // A fold: everything right of x = 0.2 lifted at `deg`, hinged on one column of
        // edges.
        let fold = |deg: f64| -> Vec<V3> {
            let (s, c) = deg.to_radians().sin_cos();
            p.iter()
                .map(|q| {
                    let x = q[0] - 0.2;
                    if x <= 1e-12 {
                        [0.0; 3]
                    } else {
                        [x * c - x, 0.0, x * s]
                    }
                })
                .collect()
        };
        // The hinge: n edges along the column, each folded by 40°.
        let q = m.measure(&p, &fold(40.0));
        assert_eq!((q.creases, q.deep_creases), (n, n));
        // The same fold at 20°: a crease, not a deep one.
        let q = m.measure(&p, &fold(20.0));
        assert_eq!((q.creases, q.deep_creases), (n, 0));
    }

    #[test]
    fn only_the_creases_the_truth_does_not_make_are_counted_against_it() {
        let (n, h) = (40, 0.01);
        let (p, t) = grid(n, h);
        let m = mesh(&p, &t);
        // Everything right of `at` lifted by 40°, hinged on one column of edges.
        let fold = |at: f64| -> Vec<V3> {
            let (s, c) = 40f64.to_radians().sin_cos();
            p.iter()
                .map(|q| {
                    let x = q[0] - at;
                    if x <= 1e-12 {
                        [0.0; 3]
                    } else {
                        [x * c - x, 0.0, x * s]
                    }
                })
                .collect()
        };
        let truth = fold(0.2);
        // The truth's own fold is not counted; the same fold 5 edges along is: its hinge
        // is n creases the truth does not make (the truth's hinge it misses is not one).
        assert_eq!(m.creases_not_in(&truth, &truth), 0);
        assert_eq!(m.creases_not_in(&fold(0.25), &truth), n);
        // Against a flat truth every crease counts; a flat clone has none.
        let flat = vec![[0.0; 3]; p.len()];
        assert_eq!(m.creases_not_in(&truth, &flat), n);
        assert_eq!(m.creases_not_in(&flat, &truth), 0);
    }

    #[test]
    fn split_seams_are_welded_before_folds_are_measured() {
        // Two halves of a strip that share a column of positions but not vertices (a UV
        // seam): the fold across the seam is seen.
        let (p, t) = grid(4, 0.1);
        let n = 4usize;
        let mut pts = p.clone();
        let mut tris = t.clone();
        // Duplicate the vertices of column i = 2 for the triangles right of it.
        let mut dup = std::collections::HashMap::new();
        for tri in tris.iter_mut() {
            let cx: f64 = tri.iter().map(|&v| p[v as usize][0]).sum::<f64>() / 3.0;
            if cx > 0.2 {
                for v in tri.iter_mut() {
                    if (p[*v as usize][0] - 0.2).abs() < 1e-12 {
                        *v = *dup.entry(*v).or_insert_with(|| {
                            pts.push(p[*v as usize]);
                            (pts.len() - 1) as u32
                        });
                    }
                }
            }
        }
        let m = mesh(&pts, &tris);
        let u: Vec<V3> = pts
            .iter()
            .map(|q| {
                let x = q[0] - 0.2;
                if x <= 1e-12 { [0.0; 3] } else { [-x, 0.0, x] }
            })
            .collect();
        let q = m.measure(&pts, &u);
        assert_eq!(q.creases, n);
    }

    #[test]
    fn two_sheets_pushed_through_each_other_are_counted_as_crossing() {
        // An upper and a lower lip: two strips 2 mm apart in z, overlapping in xy.
        let (a, ta) = grid(6, 0.002);
        let mut p = a.clone();
        let mut t = ta.clone();
        let off = p.len() as u32;
        p.extend(a.iter().map(|q| [q[0] + 0.001, q[1] + 0.001, -0.002]));
        t.extend(ta.iter().map(|tri| tri.map(|v| v + off)));
        let lips = vec![true; p.len()];
        let m = QualityMesh::new(&p, &t, &lips, &[], &[[0.0; 3], [1.0, 0.0, 0.0]]);
        let still = vec![[0.0; 3]; p.len()];
        assert_eq!(m.measure(&p, &still).lip_crossings, Some(0));
        assert_eq!(m.measure(&p, &still).lid_crossings, None);
        // The lower sheet tilted up through the upper one: it enters along a line (at
        // x = 4.4 mm, off both grids).
        let through: Vec<V3> = p
            .iter()
            .enumerate()
            .map(|(i, q)| {
                if i as u32 >= off {
                    [0.0, 0.0, 0.45 * q[0]]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let crossed = m.measure(&p, &through).lip_crossings.unwrap();
        assert!(crossed >= 12, "{crossed}");
        // Moved up together by 1 mm: nothing crosses.
        let together = vec![[0.0, 0.0, 0.001]; p.len()];
        assert_eq!(m.measure(&p, &together).lip_crossings, Some(0));
    }

    #[test]
    fn far_motion_is_measured_only_beyond_the_markers_reach() {
        let (p, t) = grid(10, 0.01);
        // Two markers 0.01 apart at the origin corner: spacing 0.01, far beyond 0.015.
        let m = QualityMesh::new(&p, &t, &[], &[], &[[0.0; 3], [0.01, 0.0, 0.0]]);
        let mut u = vec![[0.0; 3]; p.len()];
        u[1] = [0.0, 0.0, 0.5]; // next to a marker: not far
        assert_eq!(m.measure(&p, &u).far_max, 0.0);
        let last = p.len() - 1; // the far corner
        u[last] = [0.0, 0.0, 0.003];
        assert!((m.measure(&p, &u).far_max - 0.003).abs() < 1e-15);
    }
}

//! The lips and the eyelids: the bands of a target around its mouth and eye openings,
//! where a clone's error concentrates (the lip line, the lid rims) and where no marker
//! sits on the edge itself.
//!
//! An opening is a boundary loop of the mesh (edges with one triangle) whose centroid is
//! within [`OPENING_RADIUS_M`] of the centroid of a marker group and nearer to it than to
//! any other group: the mouth (markers named `Mouth*`), the left and the right eye
//! (`Leye*`, `Reye*`), the names of the 41-marker layout. Every other loop (the face's
//! outer border, a neck cut) belongs to neither. The lips are the vertices within
//! [`LIP_BAND_M`] of a mouth-opening vertex, the eyelids those within [`EYELID_BAND_M`] of
//! an eye-opening vertex (straight line, rest mesh). A mesh whose mouth is closed (no
//! opening) has no lip region.
//!
//! The mouth's opening is measured between two rim vertices: the one nearest the
//! `Mouth_Up` marker and the one nearest `Mouth_Down` (the middle of the upper and the
//! lower lip's edge); on a mesh whose mouth is no opening, across the lips' meeting line
//! (`closed_mouth_gap`). A clone that moves the lower lip less than the jaw says opens the
//! mouth too little, which the band's RMS error averages away.

use crate::core::edge_paths;
use crate::core::geom::{self, V3};

/// How near a loop's centroid must be to a marker group's centroid to be its opening.
pub const OPENING_RADIUS_M: f64 = 0.025;
/// Width of the lip band around the mouth opening.
pub const LIP_BAND_M: f64 = 0.008;
/// Width of the eyelid band around each eye opening.
pub const EYELID_BAND_M: f64 = 0.006;

/// Per vertex: in the lip band, in an eyelid band.
#[derive(Debug, Clone, PartialEq)]
pub struct Regions {
    pub lips: Vec<bool>,
    pub eyelids: Vec<bool>,
    /// The mouth rim vertices nearest `Mouth_Up` and `Mouth_Down`, or across the lips'
    /// meeting line of a closed mouth (`[upper, lower]`): the mouth's opening is measured
    /// between them (None without those markers).
    pub mouth_gap: Option<[u32; 2]>,
}

/// The lip and eyelid bands of a mesh, from its boundary loops and the named markers'
/// rest positions (`(name, position)`, mesh space, metres).
pub fn regions(positions: &[V3], triangles: &[[u32; 3]], markers: &[(&str, V3)]) -> Regions {
    let groups: Vec<(bool, V3)> = [("Mouth", true), ("Leye", false), ("Reye", false)]
        .iter()
        .filter_map(|&(prefix, mouth)| {
            let pts: Vec<V3> = markers
                .iter()
                .filter(|(n, _)| n.starts_with(prefix))
                .map(|&(_, p)| p)
                .collect();
            (!pts.is_empty()).then(|| (mouth, geom::centroid(&pts)))
        })
        .collect();
    let (mut mouth_loop, mut eye_rim): (Vec<u32>, Vec<V3>) = (Vec::new(), Vec::new());
    for lp in boundary_loops(positions.len(), triangles) {
        let pts: Vec<V3> = lp.iter().map(|&v| positions[v as usize]).collect();
        let c = geom::centroid(&pts);
        let nearest = groups
            .iter()
            .map(|&(mouth, g)| (geom::dist(c, g), mouth))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match nearest {
            Some((d, true)) if d < OPENING_RADIUS_M => mouth_loop.extend(lp),
            Some((d, false)) if d < OPENING_RADIUS_M => eye_rim.extend(pts),
            _ => {}
        }
    }
    let rim_nearest = |name: &str| -> Option<u32> {
        let (_, p) = markers.iter().find(|(n, _)| *n == name)?;
        mouth_loop.iter().copied().min_by(|&a, &b| {
            geom::dist(positions[a as usize], *p).total_cmp(&geom::dist(positions[b as usize], *p))
        })
    };
    let mouth_gap = match (rim_nearest("Mouth_Up"), rim_nearest("Mouth_Down")) {
        (Some(a), Some(b)) if a != b => Some([a, b]),
        _ if mouth_loop.is_empty() => closed_mouth_gap(positions, triangles, markers),
        _ => None,
    };
    let mouth_rim: Vec<V3> = mouth_loop.iter().map(|&v| positions[v as usize]).collect();
    let band = |rim: &[V3], width: f64| -> Vec<bool> {
        positions
            .iter()
            .map(|&p| rim.iter().any(|&r| geom::dist(p, r) < width))
            .collect()
    };
    Regions {
        lips: band(&mouth_rim, LIP_BAND_M),
        eyelids: band(&eye_rim, EYELID_BAND_M),
        mouth_gap,
    }
}

/// The lips' meeting line on a mesh whose mouth is no opening (sealed lips, or lips that
/// curl into a closed mouth bag): in the face frame of the markers, among the vertices
/// within a tenth of the mouth's width of its middle, between the heights of `Mouth_Down`
/// and `Mouth_Up` and in front of the mouth corners (not the mouth bag). Lips that are
/// separate sheets, joined only through the bag, meet where they touch: the gap is
/// measured between the upper-lip and the lower-lip vertex nearest each other
/// ([`touching_lips`]). Sealed lips meet in their groove: the deepest such vertex, the
/// gap measured between the nearest such vertex above it and the nearest below it. None
/// without the markers or such vertices.
fn closed_mouth_gap(
    positions: &[V3],
    triangles: &[[u32; 3]],
    markers: &[(&str, V3)],
) -> Option<[u32; 2]> {
    let named: Vec<(String, V3)> = markers.iter().map(|(n, p)| (n.to_string(), *p)).collect();
    let frame = crate::retarget::regions::face_frame(&named).ok()?;
    let point = |n: &str| markers.iter().find(|(m, _)| *m == n).map(|(_, p)| *p);
    let (up_at, down_at) = (point("Mouth_Up")?, point("Mouth_Down")?);
    let at = |n: &str| point(n).map(|p| frame.local(p));
    let (up, down, l, r) = (
        frame.local(up_at),
        frame.local(down_at),
        at("Mouth_Lend")?,
        at("Mouth_Rend")?,
    );
    let width = (l[0] - r[0]).abs();
    let mid = (up[0] + down[0]) / 2.0;
    let corner_depth = l[2].max(r[2]);
    let local: Vec<V3> = positions.iter().map(|&p| frame.local(p)).collect();
    let column: Vec<u32> = (0..positions.len() as u32)
        .filter(|&v| {
            let q = local[v as usize];
            (q[0] - mid).abs() < 0.1 * width
                && q[1] < up[1]
                && q[1] > down[1]
                && q[2] > corner_depth
        })
        .collect();
    let reach = 4.0 * geom::dist(up_at, down_at);
    if let Some(pair) = touching_lips(positions, triangles, &column, up_at, down_at, reach) {
        return Some(pair);
    }
    let deepest = *column.iter().min_by(|&&a, &&b| {
        local[a as usize][2]
            .total_cmp(&local[b as usize][2])
            .then(a.cmp(&b))
    })?;
    let c = local[deepest as usize];
    let nearest = |above: bool| {
        column
            .iter()
            .copied()
            .filter(|&v| {
                // Strictly above or below: the groove's own row runs along it.
                let h = local[v as usize][1];
                if above { h > c[1] } else { h < c[1] }
            })
            .min_by(|&a, &b| {
                geom::dist(local[a as usize], c)
                    .total_cmp(&geom::dist(local[b as usize], c))
                    .then(a.cmp(&b))
            })
    };
    match (nearest(true), nearest(false)) {
        (Some(a), Some(b)) => Some([a, b]),
        _ => None,
    }
}

/// How many times farther apart over the surface than in space an upper-lip and a
/// lower-lip vertex must be to be on separate sheets (lips that touch), not across a
/// sealed groove (one or two edges apart: the ratio is near 1).
const SEPARATE_SHEETS: f64 = 4.0;

/// Lips that are separate sheets: each of `column`'s vertices belongs to the lip whose
/// marker (`up`, `down`: its nearest vertex) is nearer over the edges; of the pairs of an
/// upper-lip and a lower-lip vertex that are [`SEPARATE_SHEETS`] times farther apart
/// over the edges than in space (or not joined within `reach`), the pair nearest in
/// space, `[upper, lower]`. None when every such pair is joined nearby (sealed lips).
fn touching_lips(
    positions: &[V3],
    triangles: &[[u32; 3]],
    column: &[u32],
    up: V3,
    down: V3,
    reach: f64,
) -> Option<[u32; 2]> {
    let adjacent = crate::core::edge_paths::adjacency(positions.len(), triangles);
    let nearest_vertex = |p: V3| geom::nearest_point(positions, p).map(|v| v as u32);
    let (su, sd) = (nearest_vertex(up)?, nearest_vertex(down)?);
    let from_up = edge_paths::distances(positions, &adjacent, &[su], f64::INFINITY);
    let from_down = edge_paths::distances(positions, &adjacent, &[sd], f64::INFINITY);
    let upper = |v: u32| from_up[v as usize] <= from_down[v as usize];
    let mut best: Option<(f64, [u32; 2])> = None;
    for &a in column.iter().filter(|&&v| upper(v)) {
        let over = edge_paths::distances(positions, &adjacent, &[a], reach);
        for &b in column.iter().filter(|&&v| !upper(v)) {
            let d = geom::dist(positions[a as usize], positions[b as usize]);
            if over[b as usize] > SEPARATE_SHEETS * d && best.is_none_or(|(e, _)| d < e) {
                best = Some((d, [a, b]));
            }
        }
    }
    best.map(|(_, pair)| pair)
}

/// The vertices of each boundary loop (connected set of boundary edges), in order of
/// their lowest vertex.
fn boundary_loops(n: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut count = std::collections::BTreeMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
        }
    }
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            parent[v as usize] = parent[parent[v as usize] as usize];
            v = parent[v as usize];
        }
        v
    }
    let mut on_border = vec![false; n];
    for (&(a, b), &c) in &count {
        if c == 1 {
            on_border[a as usize] = true;
            on_border[b as usize] = true;
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let mut loops: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for v in 0..n as u32 {
        if on_border[v as usize] {
            let r = root(&mut parent, v);
            loops.entry(r).or_default().push(v);
        }
    }
    loops.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions, triangles and named markers.
    type Face = (Vec<V3>, Vec<[u32; 3]>, Vec<(&'static str, V3)>);

    /// A 0.2 m square grid (step 2 mm) with two square holes: one under the mouth
    /// markers, one under the left-eye markers.
    fn face() -> Face {
        let (n, h) = (100usize, 0.002);
        let positions: Vec<V3> = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| [i as f64 * h, j as f64 * h, 0.0]))
            .collect();
        let triangles = crate::io::mesh::grid_triangles(n, |i, j| {
            let mouth = (40..60).contains(&i) && (20..26).contains(&j);
            let eye = (20..32).contains(&i) && (70..76).contains(&j);
            !(mouth || eye)
        });
        let markers = vec![
            ("Mouth_Up", [0.1, 0.054, 0.0]),
            ("Mouth_Down", [0.1, 0.038, 0.0]),
            ("Leye_Up", [0.052, 0.154, 0.0]),
            ("Leye_Down", [0.052, 0.138, 0.0]),
            ("Chin", [0.1, 0.01, 0.0]),
        ];
        (positions, triangles, markers)
    }

    #[test]
    fn the_bands_follow_the_openings_and_not_the_outer_border() {
        let (p, t, m) = face();
        let r = regions(&p, &t, &m);
        let near = |q: V3, x0: f64, x1: f64, y0: f64, y1: f64, w: f64| {
            // Distance from q to the rim of the hole [x0, x1] × [y0, y1].
            let dx = (x0 - q[0]).max(q[0] - x1).max(0.0);
            let dy = (y0 - q[1]).max(q[1] - y1).max(0.0);
            let outside = (dx * dx + dy * dy).sqrt();
            let inside = (q[0] - x0).min(x1 - q[0]).min(q[1] - y0).min(y1 - q[1]);
            if outside > 0.0 {
                outside < w
            } else {
                inside < w
            }
        };
        for (v, &q) in p.iter().enumerate() {
            let lip = near(q, 0.080, 0.120, 0.040, 0.052, LIP_BAND_M);
            let lid = near(q, 0.040, 0.064, 0.140, 0.152, EYELID_BAND_M);
            // Vertices exactly at the band's edge are left out of the check (rounding).
            let edge = |x0: f64, x1: f64, y0: f64, y1: f64, w: f64| {
                near(q, x0, x1, y0, y1, w + 1e-9) != near(q, x0, x1, y0, y1, w - 1e-9)
            };
            if !edge(0.080, 0.120, 0.040, 0.052, LIP_BAND_M) {
                assert_eq!(r.lips[v], lip, "lips at {q:?}");
            }
            if !edge(0.040, 0.064, 0.140, 0.152, EYELID_BAND_M) {
                assert_eq!(r.eyelids[v], lid, "eyelids at {q:?}");
            }
        }
        assert!(r.lips.iter().any(|&x| x) && r.eyelids.iter().any(|&x| x));
        // The outer border (x = 0 or 0.2, y = 0 or 0.2) is in neither band.
        let corner = 0;
        assert!(!r.lips[corner] && !r.eyelids[corner]);
        // The opening is measured across the middle of the hole, 12 mm high.
        let [a, b] = r.mouth_gap.expect("the mouth opening is measured");
        assert!(
            geom::dist(p[a as usize], [0.1, 0.052, 0.0]) < 1e-12,
            "{:?}",
            p[a as usize]
        );
        assert!(
            geom::dist(p[b as usize], [0.1, 0.04, 0.0]) < 1e-12,
            "{:?}",
            p[b as usize]
        );
    }

    #[test]
    fn no_opening_no_band() {
        let (p, _, m) = face();
        let closed = crate::io::mesh::grid_triangles(100, |_, _| true);
        let r = regions(&p, &closed, &m);
        assert!(r.lips.iter().all(|&x| !x) && r.eyelids.iter().all(|&x| !x));
        assert_eq!(r.mouth_gap, None);
        // Without the named markers, no opening is recognised either.
        let (p, t, _) = face();
        let r = regions(&p, &t, &[("Chin", [0.1, 0.01, 0.0])]);
        assert!(r.lips.iter().all(|&x| !x) && r.eyelids.iter().all(|&x| !x));
        assert_eq!(r.mouth_gap, None);
    }

    /// A face in profile (`(y, z)` from the forehead down to the chin; +y up, +z forward),
    /// extruded 6 cm across (x, 2 mm steps), with the 41-marker names a face frame needs.
    fn profile_face(profile: &[(f64, f64)]) -> Face {
        let (positions, triangles) = crate::io::mesh::profile_sheet(profile);
        let markers = vec![
            ("ForeHead_L", [0.02, 0.25, 0.0]),
            ("ForeHead_R", [-0.02, 0.25, 0.0]),
            ("Leye_Inside", [0.015, 0.08, 0.0]),
            ("Reye_Inside", [-0.015, 0.08, 0.0]),
            ("Leye_Outside", [0.028, 0.08, 0.0]),
            ("Reye_Outside", [-0.028, 0.08, 0.0]),
            ("Mouth_Lend", [0.025, 0.0, -0.007]),
            ("Mouth_Rend", [-0.025, 0.0, -0.007]),
            ("Mouth_Up", [0.0, 0.012, 0.0]),
            ("Mouth_Down", [0.0, -0.012, 0.0]),
            ("Chin", [0.0, -0.05, 0.0]),
        ];
        (positions, triangles, markers)
    }

    const FOREHEAD: [(f64, f64); 8] = [
        (0.3, 0.0),
        (0.2, 0.0),
        (0.1, 0.0),
        (0.05, 0.0),
        (0.03, 0.0),
        (0.015, 0.0),
        (0.008, 0.0),
        (0.003, 0.0),
    ];
    const CHIN: [(f64, f64); 5] = [
        (-0.008, 0.0),
        (-0.015, 0.0),
        (-0.03, 0.0),
        (-0.05, 0.0),
        (-0.07, 0.0),
    ];

    #[test]
    fn lips_joined_only_through_a_mouth_bag_are_measured_where_they_touch() {
        // The upper lip's front ends 0.5 mm above the lower lip's; behind them both curl
        // into a bag 14 mm deep, its inner lips 4 mm apart and deeper than the front.
        let bag = [
            (0.0005, 0.0),
            (0.002, -0.002),
            (0.004, -0.004),
            (0.005, -0.008),
            (0.004, -0.012),
            (0.0, -0.014),
            (-0.004, -0.012),
            (-0.005, -0.008),
            (-0.004, -0.004),
            (-0.002, -0.002),
            (-0.0005, 0.0),
        ];
        let profile: Vec<(f64, f64)> = FOREHEAD.iter().chain(&bag).chain(&CHIN).copied().collect();
        let (p, t, m) = profile_face(&profile);
        let r = regions(&p, &t, &m);
        assert!(r.lips.iter().all(|&x| !x), "a closed mouth has no lip band");
        let [a, b] = r.mouth_gap.expect("the lips' meeting line is found");
        let (pa, pb) = (p[a as usize], p[b as usize]);
        assert!(
            (pa[1] - 0.0005).abs() < 1e-12 && pa[2] == 0.0,
            "upper {pa:?}"
        );
        assert!(
            (pb[1] + 0.0005).abs() < 1e-12 && pb[2] == 0.0,
            "lower {pb:?}"
        );
        // Within the mouth's middle tenth of its width (5 mm), one across from the other.
        assert!(pa[0].abs() < 0.005 && pa[0] == pb[0], "{pa:?} {pb:?}");
    }

    #[test]
    fn sealed_lips_are_measured_across_their_groove() {
        // One sheet: the lips meet in a groove 3 mm deep at y = 0.
        let groove = [
            (0.0015, -0.0015),
            (0.0, -0.003),
            (-0.0015, -0.0015),
            (-0.003, 0.0),
        ];
        let profile: Vec<(f64, f64)> = FOREHEAD
            .iter()
            .chain(&groove)
            .chain(&CHIN)
            .copied()
            .collect();
        let (p, t, m) = profile_face(&profile);
        let [a, b] = regions(&p, &t, &m).mouth_gap.expect("the groove is found");
        let (pa, pb) = (p[a as usize], p[b as usize]);
        assert_eq!((pa[1], pa[2]), (0.0015, -0.0015), "upper {pa:?}");
        assert_eq!((pb[1], pb[2]), (-0.0015, -0.0015), "lower {pb:?}");
        assert!(pa[0].abs() < 0.005 && pa[0] == pb[0], "{pa:?} {pb:?}");
    }
}

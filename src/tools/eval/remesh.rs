//! Re-meshed copies of the source whose ground truth is known exactly: 1-to-4 midpoint
//! subdivision, optionally with one inner edge of every original triangle flipped.
//!
//! Every new vertex and every new triangle lies in the plane of an original triangle, so
//! the subdivided surface is the original surface, point for point. A displacement field
//! that is linear on each original triangle (what a mesh's vertex displacements mean) is
//! therefore carried over exactly by averaging the two ends of each split edge.

use std::collections::HashMap;

use crate::core::geom::{self, V3};

/// A subdivided mesh and how its vertices derive from the original ones.
#[derive(Debug, Clone, PartialEq)]
pub struct Remeshed {
    pub positions: Vec<V3>,
    pub triangles: Vec<[u32; 3]>,
    /// Original vertex count: vertices `0..original` are the original vertices.
    pub original: usize,
    /// Vertex `original + k` is the midpoint of edge `midpoints[k]`.
    pub midpoints: Vec<[u32; 2]>,
}

impl Remeshed {
    /// Carries a per-vertex field of the original mesh over to this one.
    pub fn interpolate(&self, field: &[V3]) -> Vec<V3> {
        assert_eq!(field.len(), self.original, "one value per original vertex");
        let mut out = field.to_vec();
        out.extend(
            self.midpoints
                .iter()
                .map(|&[a, b]| geom::scale(geom::add(field[a as usize], field[b as usize]), 0.5)),
        );
        out
    }
}

/// Splits every edge at its midpoint and every triangle into four.
///
/// `flip == false`: the regular split (three corner triangles and the middle one).
/// `flip == true`: in triangle `t`, the corner `t mod 3` gets the two triangles
/// (corner, m_next, m_opposite) and (corner, m_opposite, m_prev) instead of its corner
/// triangle and the middle one, i.e. the inner edge between the two is flipped to the
/// median from that corner. Valences change (6 → 4..8 inside), and the new triangles
/// are thinner, with angles up to ~180° − the corner's half angles: a harder mesh for
/// the cotangent weights. Windings are kept.
pub fn subdivide(positions: &[V3], triangles: &[[u32; 3]], flip: bool) -> Remeshed {
    let n = positions.len();
    let mut index: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoints: Vec<[u32; 2]> = Vec::new();
    let mut mid = |a: u32, b: u32, midpoints: &mut Vec<[u32; 2]>| -> u32 {
        let key = (a.min(b), a.max(b));
        *index.entry(key).or_insert_with(|| {
            midpoints.push([key.0, key.1]);
            (n + midpoints.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(triangles.len() * 4);
    for (t, tri) in triangles.iter().enumerate() {
        let r = if flip { t % 3 } else { 0 };
        let [a, b, c] = [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]];
        let ab = mid(a, b, &mut midpoints);
        let bc = mid(b, c, &mut midpoints);
        let ca = mid(c, a, &mut midpoints);
        if flip {
            out.push([a, ab, bc]);
            out.push([a, bc, ca]);
        } else {
            out.push([a, ab, ca]);
            out.push([ab, bc, ca]);
        }
        out.push([ab, b, bc]);
        out.push([ca, bc, c]);
    }
    let mut pos = positions.to_vec();
    pos.extend(
        midpoints.iter().map(|&[a, b]| {
            geom::scale(geom::add(positions[a as usize], positions[b as usize]), 0.5)
        }),
    );
    Remeshed {
        positions: pos,
        triangles: out,
        original: n,
        midpoints,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area_normal(p: &[V3], t: [u32; 3]) -> V3 {
        geom::area_normal(t.map(|i| p[i as usize]))
    }

    #[test]
    fn splits_keep_area_winding_and_share_edges() {
        // Two triangles sharing an edge.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.2],
        ];
        let t = vec![[0, 1, 2], [0, 2, 3]];
        for flip in [false, true] {
            let r = subdivide(&p, &t, flip);
            assert_eq!(r.positions.len(), 4 + 5, "one vertex per edge");
            assert_eq!(r.triangles.len(), 8);
            for (k, &orig) in t.iter().enumerate() {
                let n0 = area_normal(&p, orig);
                let sum = r.triangles[4 * k..4 * k + 4]
                    .iter()
                    .fold([0.0; 3], |acc, &s| {
                        geom::add(acc, area_normal(&r.positions, s))
                    });
                for c in 0..3 {
                    assert!((sum[c] - n0[c]).abs() < 1e-15, "area and winding kept");
                }
            }
        }
        let f = vec![
            [1.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [5.0, 2.0, 0.0],
            [0.0, 0.0, 4.0],
        ];
        let g = subdivide(&p, &t, true).interpolate(&f);
        assert_eq!(g.len(), 9);
        assert_eq!(g[4], [2.0, 0.0, 0.0]);
    }
}

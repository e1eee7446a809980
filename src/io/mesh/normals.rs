//! NORMAL deltas of a morph target, computed only where they can differ from zero.
//!
//! A target's NORMAL delta is `vertex_normals(V0 + U) − vertex_normals(V0)`. It is zero
//! at every vertex whose triangles have no moved vertex, and compact-basis targets move
//! 9–15% of a face's vertices (measured on the 200k bake case), so the whole-mesh pass
//! per target was mostly spent on zeros. [`normal_deltas`] visits only the triangles
//! around moved vertices (found from the moved vertices' incidence, or, for a target
//! that moves most of the mesh, one pass over the triangles), and at each vertex it does
//! visit it sums the same face normals in the same (triangle) order as
//! [`super::vertex_normals`]: the same bits.

use crate::core::geom::{self, V3};

/// Each vertex's triangles, in triangle order (a triangle that repeats a vertex is listed
/// once per corner, as [`super::vertex_normals`] adds it).
pub struct Incidence {
    start: Vec<usize>,
    triangles: Vec<u32>,
}

impl Incidence {
    pub fn new(vertices: usize, triangles: &[[u32; 3]]) -> Self {
        let mut start = vec![0usize; vertices + 1];
        for t in triangles {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..vertices {
            start[v + 1] += start[v];
        }
        let mut next = start[..vertices].to_vec();
        let mut list = vec![0u32; start[vertices]];
        for (k, t) in triangles.iter().enumerate() {
            for &v in t {
                list[next[v as usize]] = k as u32;
                next[v as usize] += 1;
            }
        }
        Self {
            start,
            triangles: list,
        }
    }

    fn of(&self, v: usize) -> &[u32] {
        &self.triangles[self.start[v]..self.start[v + 1]]
    }
}

/// `vertex_normals(positions + displacement) − rest` (`rest` the normals of `positions`):
/// computed at the vertices of triangles with a moved vertex, exactly zero elsewhere.
///
/// Each triangle those vertices touch is evaluated once, in triangle order, and added to
/// its corners that need it: every such vertex receives its triangles in the order
/// [`Incidence`] lists them, so the sums are the per-vertex sums bit for bit, with a third
/// of the triangle evaluations.
pub fn normal_deltas(
    positions: &[V3],
    triangles: &[[u32; 3]],
    incidence: &Incidence,
    rest: &[V3],
    displacement: &[V3],
) -> Vec<V3> {
    let n = positions.len();
    let moved = |v: u32| displacement[v as usize] != [0.0; 3];
    let moved_count = (0..n as u32).filter(|&v| moved(v)).count();
    // The vertices of every triangle with a moved vertex, and every triangle of those
    // vertices (its normal enters their sums). A compact-basis target moves a tenth of a
    // face: its moved vertices' own triangles are a tenth of the mesh. A frame of
    // `targets: frames` moves nearly all of it: there one pass over the triangles reads
    // less than the incidence lists. Either way the sets are the same.
    let (near, needed) = if moved_count * DENSE_FROM > n {
        let mut near = vec![false; n];
        for t in triangles.iter().filter(|t| t.iter().any(|&v| moved(v))) {
            for &v in t {
                near[v as usize] = true;
            }
        }
        let needed = triangles
            .iter()
            .map(|t| t.iter().any(|&v| near[v as usize]))
            .collect();
        (near, needed)
    } else {
        let mut near = vec![false; n];
        for v in (0..n as u32).filter(|&v| moved(v)) {
            for &t in incidence.of(v as usize) {
                for &w in &triangles[t as usize] {
                    near[w as usize] = true;
                }
            }
        }
        let mut needed = vec![false; triangles.len()];
        for v in (0..n).filter(|&v| near[v]) {
            for &t in incidence.of(v) {
                needed[t as usize] = true;
            }
        }
        (near, needed)
    };
    let at = |v: u32| geom::add(positions[v as usize], displacement[v as usize]);
    let mut out = vec![[0.0; 3]; n];
    for (tri, _) in triangles.iter().zip(&needed).filter(|&(_, &need)| need) {
        let a = geom::area_normal(tri.map(at));
        for &v in tri {
            if near[v as usize] {
                out[v as usize] = geom::add(out[v as usize], a);
            }
        }
    }
    for v in (0..n).filter(|&v| near[v]) {
        out[v] = geom::sub(geom::normalize(out[v]), rest[v]);
    }
    out
}

/// From this share of moved vertices (one in `DENSE_FROM`) [`normal_deltas`] finds its
/// vertices and triangles from the triangle list, not the incidence lists.
const DENSE_FROM: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole-mesh pass this replaces.
    fn plain(positions: &[V3], triangles: &[[u32; 3]], displacement: &[V3]) -> Vec<V3> {
        let rest = super::super::vertex_normals(positions, triangles);
        let moved: Vec<V3> = positions
            .iter()
            .zip(displacement)
            .map(|(&p, &u)| geom::add(p, u))
            .collect();
        super::super::vertex_normals(&moved, triangles)
            .iter()
            .zip(&rest)
            .map(|(&a, &b)| geom::sub(a, b))
            .collect()
    }

    #[test]
    fn the_same_bits_as_the_whole_mesh_pass() {
        let n = 12;
        let mut triangles = super::super::grid_triangles(n, |i, j| (i, j) != (5, 5));
        triangles.push([3, 3, 20]); // a triangle that repeats a vertex
        let positions: Vec<V3> = (0..(n + 1) * (n + 1))
            .map(|k| {
                let (i, j) = ((k % (n + 1)) as f64, (k / (n + 1)) as f64);
                [i * 0.1, j * 0.1, 0.02 * (i * j).sin()]
            })
            .collect();
        let incidence = Incidence::new(positions.len(), &triangles);
        let rest = super::super::vertex_normals(&positions, &triangles);
        let still = vec![[0.0; 3]; positions.len()];
        let mut local = still.clone();
        local[40] = [0.0, 0.0, 0.03];
        local[41] = [0.01, -0.0, 0.0];
        local[3] = [0.0, 0.02, 0.01];
        let everywhere: Vec<V3> = (0..positions.len())
            .map(|k| [0.0, 0.0, 0.001 * (k as f64).cos()])
            .collect();
        // Over a quarter of the vertices: the sets come from the triangles.
        let half: Vec<V3> = (0..positions.len())
            .map(|k| {
                if k < positions.len() / 2 {
                    everywhere[k]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        for (name, u) in [
            ("still", &still),
            ("local", &local),
            ("half", &half),
            ("everywhere", &everywhere),
        ] {
            let got = normal_deltas(&positions, &triangles, &incidence, &rest, u);
            let want = plain(&positions, &triangles, u);
            for (v, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(
                    g.map(f64::to_bits),
                    w.map(f64::to_bits),
                    "{name}: vertex {v}"
                );
            }
            let nonzero = got.iter().filter(|d| **d != [0.0; 3]).count();
            match name {
                "still" => assert_eq!(nonzero, 0),
                "local" => assert!(nonzero > 0 && nonzero < 40, "{nonzero}"),
                "half" => assert!(
                    nonzero > positions.len() / 2 && nonzero < positions.len() * 3 / 4,
                    "{nonzero}"
                ),
                _ => assert!(nonzero > positions.len() / 2, "{nonzero}"),
            }
        }
    }
}

//! Target meshes: what the solver sees (welded vertices and triangles) and how it maps
//! back to the vertices a file stores.
//!
//! glTF splits a vertex wherever its UV or normal changes (seams, hard edges). The
//! solver must see one vertex per surface point, so loaders weld vertices with equal
//! positions and keep the map back to every split copy.

pub mod bin;
pub mod buffer;
pub mod check;
pub mod gltf_buffers;
pub mod gltf_guard;
pub mod gltf_load;
pub mod morphs;
pub mod normals;
pub mod obj;
pub mod transform;

use crate::core::geom::{self, V3};

/// A triangle mesh prepared for the solve.
///
/// All positions are in the mesh's own space, in metres (glTF's unit; OBJ files are
/// scaled to metres when loaded).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetMesh {
    /// Name used in reports.
    pub name: String,
    /// Welded vertex positions: #V × 3, mesh space.
    pub positions: Vec<V3>,
    /// Triangles over welded vertices: #F, same order as the file's triangles
    /// (so a triangle index in a marker map means the same triangle here).
    pub triangles: Vec<[u32; 3]>,
    /// User-facing vertex index (what a marker map's `vertex:` means) → welded vertex.
    /// For glTF this is the primitive's vertex index, for OBJ the `v` line index (0-based).
    pub vertex_to_weld: Vec<u32>,
    /// Primitive (render) vertex → welded vertex: how a solved field is scattered back.
    pub render_to_weld: Vec<u32>,
}

impl TargetMesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Edge length statistics and the bounding-box diagonal, mesh units.
    pub fn bbox_diagonal(&self) -> f64 {
        bbox_diagonal(&self.positions)
    }
}

/// Whether `path` names an OBJ file (by its extension, any case), which carries no units
/// of its own; everything else is read as glTF.
pub fn is_obj(path: &std::path::Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
}

/// Length of the bounding-box diagonal of a point set.
pub fn bbox_diagonal(points: &[V3]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let (lo, hi) = geom::bounds(points);
    geom::dist(lo, hi)
}

/// Welds points with bit-identical coordinates.
///
/// Returns `(unique positions, index of each input point in them)`. Unique points keep
/// the order of their first occurrence, so an already-welded mesh keeps its numbering.
pub fn weld_exact(points: &[V3]) -> (Vec<V3>, Vec<u32>) {
    let key = |p: &V3| [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
    // -0.0 and 0.0 are the same point.
    let canon = |p: &V3| p.map(|c| if c == 0.0 { 0.0 } else { c });
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_by_key(|&i| (key(&canon(&points[i as usize])), i));
    let mut remap = vec![0u32; points.len()];
    // first occurrence (smallest index) of each key
    let mut first_of = vec![0u32; points.len()];
    let mut k = 0;
    while k < order.len() {
        let head = order[k];
        let hk = key(&canon(&points[head as usize]));
        let mut e = k;
        while e < order.len() && key(&canon(&points[order[e] as usize])) == hk {
            first_of[order[e] as usize] = head;
            e += 1;
        }
        k = e;
    }
    let mut unique = Vec::new();
    let mut slot = vec![u32::MAX; points.len()];
    for i in 0..points.len() {
        let f = first_of[i] as usize;
        if slot[f] == u32::MAX {
            slot[f] = unique.len() as u32;
            unique.push(canon(&points[f]));
        }
        remap[i] = slot[f];
    }
    (unique, remap)
}

/// Connected components of the vertex graph given by the triangles.
///
/// Returns the component id of each vertex (0-based, numbered in order of the smallest
/// vertex in each component) and the number of components. A vertex used by no
/// triangle is a component of its own.
pub fn components(vertex_count: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[x as usize];
            parent[x as usize] = parent[p as usize];
            x = p;
        }
        x
    }
    for t in triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2])] {
            let ra = find(&mut parent, a);
            let rb = find(&mut parent, b);
            if ra != rb {
                let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut id = vec![u32::MAX; vertex_count];
    let mut root_id = vec![u32::MAX; vertex_count];
    let mut count = 0u32;
    for v in 0..vertex_count {
        let r = find(&mut parent, v as u32) as usize;
        if root_id[r] == u32::MAX {
            root_id[r] = count;
            count += 1;
        }
        id[v] = root_id[r];
    }
    (id, count as usize)
}

/// Area-weighted vertex normals (unit length; zero for vertices on no triangle).
pub fn vertex_normals(positions: &[V3], triangles: &[[u32; 3]]) -> Vec<V3> {
    let mut acc = vec![[0.0; 3]; positions.len()];
    for t in triangles {
        // |n| = 2 area, so the sum is area weighted.
        let n = geom::area_normal(t.map(|i| positions[i as usize]));
        for &i in t {
            acc[i as usize] = geom::add(acc[i as usize], n);
        }
    }
    acc.into_iter().map(geom::normalize).collect()
}

/// A sheet 6 cm wide: each `(y, z)` point of `profile`, in order, swept along x at 31
/// columns 2 mm apart from x = −0.03, two triangles per cell (the lip test meshes: a
/// profile through the mouth).
#[cfg(test)]
pub(crate) fn profile_sheet(profile: &[(f64, f64)]) -> (Vec<V3>, Vec<[u32; 3]>) {
    let columns = 31;
    let positions: Vec<V3> = profile
        .iter()
        .flat_map(|&(y, z)| (0..columns).map(move |i| [-0.03 + 0.002 * i as f64, y, z]))
        .collect();
    let at = |i: usize, j: usize| (j * columns + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..profile.len().saturating_sub(1) {
        for i in 0..columns - 1 {
            triangles.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    (positions, triangles)
}

/// Triangles of an n × n grid of squares over (n + 1)² vertices numbered row by row, two
/// per square (split along the diagonal from its lowest corner), for the squares where
/// `keep(column, row)` holds: the test meshes of several modules.
#[cfg(test)]
pub(crate) fn grid_triangles(n: usize, keep: impl Fn(usize, usize) -> bool) -> Vec<[u32; 3]> {
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            if keep(i, j) {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weld_merges_equal_positions_and_keeps_first_order() {
        let pts = vec![
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
        ];
        let (u, map) = weld_exact(&pts);
        assert_eq!(u, vec![[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
        assert_eq!(map, vec![0, 1, 0, 1, 2]);
    }

    #[test]
    fn components_counts_pieces_and_isolated_vertices() {
        let tris = vec![[0, 1, 2], [2, 1, 3], [4, 5, 6]];
        let (id, n) = components(8, &tris);
        assert_eq!(n, 3);
        assert_eq!(&id[..4], &[0, 0, 0, 0]);
        assert_eq!(&id[4..7], &[1, 1, 1]);
        assert_eq!(id[7], 2);
    }
}

//! What is wrong with a target mesh, counted for the report: production meshes have
//! split vertices, loose vertices, slivers, fins and holes, and the solve copes with each
//! (see `solve`); the counts say what it coped with.

use serde::Serialize;

use super::TargetMesh;
use crate::core::geom::is_degenerate;

/// Defect counts of the welded solve mesh (and of the primitives it came from).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MeshCheck {
    /// Render vertices merged into another one with the same position (UV seams, hard
    /// edges, duplicates): they get the same motion.
    pub welded_duplicates: usize,
    /// Render vertices no triangle uses: outside the solve, written with zero deltas.
    pub unreferenced_vertices: usize,
    /// Triangles with a repeated vertex (after welding): skipped.
    pub repeated_index_triangles: usize,
    /// Triangles of (near) zero area with three distinct vertices: skipped.
    pub zero_area_triangles: usize,
    /// Welded vertices on no usable triangle (only on skipped ones): held at rest.
    pub loose_vertices: usize,
    /// Edges shared by more than two usable triangles (fins, fans).
    pub non_manifold_edges: usize,
    /// Edges of exactly one usable triangle, and the closed loops they form (holes such
    /// as an open mouth or eye holes, and the mesh's outer border).
    pub boundary_edges: usize,
    pub boundary_loops: usize,
    /// Connected pieces over the usable triangles (loose vertices not counted).
    pub pieces: usize,
}

/// Counts the defects of `mesh`; `render_vertices` is the number of vertices the
/// primitives store (so that welded duplicates and unreferenced ones can be told apart).
pub fn check(mesh: &TargetMesh, render_vertices: usize) -> MeshCheck {
    let n = mesh.vertex_count();
    let unreferenced = mesh
        .render_to_weld
        .iter()
        .filter(|&&w| w == u32::MAX)
        .count();
    let mut out = MeshCheck {
        unreferenced_vertices: unreferenced,
        welded_duplicates: render_vertices.saturating_sub(unreferenced + n),
        ..Default::default()
    };
    let mut usable = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            out.repeated_index_triangles += 1;
        } else if is_degenerate(
            mesh.positions[t[0] as usize],
            mesh.positions[t[1] as usize],
            mesh.positions[t[2] as usize],
        ) {
            out.zero_area_triangles += 1;
        } else {
            usable.push(*t);
        }
    }
    let mut on_triangle = vec![false; n];
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(usable.len() * 3);
    for t in &usable {
        for k in 0..3 {
            on_triangle[t[k] as usize] = true;
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.push((a.min(b), a.max(b)));
        }
    }
    out.loose_vertices = on_triangle.iter().filter(|&&b| !b).count();
    edges.sort_unstable();
    let mut boundary: Vec<(u32, u32)> = Vec::new();
    let mut k = 0;
    while k < edges.len() {
        let mut e = k;
        while e < edges.len() && edges[e] == edges[k] {
            e += 1;
        }
        match e - k {
            1 => boundary.push(edges[k]),
            2 => {}
            _ => out.non_manifold_edges += 1,
        }
        k = e;
    }
    out.boundary_edges = boundary.len();
    // Loops: connected groups of boundary edges.
    let bnd_tris: Vec<[u32; 3]> = boundary.iter().map(|&(a, b)| [a, b, b]).collect();
    let (comp, _) = super::components(n, &bnd_tris);
    let mut roots: Vec<u32> = boundary.iter().map(|&(a, _)| comp[a as usize]).collect();
    roots.sort_unstable();
    roots.dedup();
    out.boundary_loops = roots.len();
    let (comp, count) = super::components(n, &usable);
    let loose_comps = {
        let mut c: Vec<u32> = (0..n)
            .filter(|&v| !on_triangle[v])
            .map(|v| comp[v])
            .collect();
        c.sort_unstable();
        c.dedup();
        c.len()
    };
    out.pieces = count - loose_comps;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>, render: Vec<u32>) -> TargetMesh {
        TargetMesh {
            name: "t".into(),
            positions,
            triangles,
            vertex_to_weld: render.clone(),
            render_to_weld: render,
        }
    }

    #[test]
    fn counts_each_defect_once() {
        // A quad (two triangles), a fin on its diagonal (non-manifold), a sliver and a
        // repeated-index triangle on a loose vertex, one unreferenced and one duplicate.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 1.0],
            [2.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
        ];
        let t = vec![[0, 1, 2], [0, 2, 3], [0, 2, 4], [1, 5, 6], [5, 5, 6]];
        // render vertices: 0..7, plus a duplicate of 0 and an unreferenced one
        let render = vec![0, 1, 2, 3, 4, 5, 6, 0, u32::MAX];
        let c = check(&mesh(p, t, render.clone()), render.len());
        assert_eq!(c.welded_duplicates, 1);
        assert_eq!(c.unreferenced_vertices, 1);
        assert_eq!(c.repeated_index_triangles, 1);
        assert_eq!(c.zero_area_triangles, 1);
        assert_eq!(c.loose_vertices, 2);
        assert_eq!(c.non_manifold_edges, 1);
        // quad border (4) + fin's two free edges (2); one loop through vertex 0 and 2
        assert_eq!(c.boundary_edges, 6);
        assert_eq!(c.boundary_loops, 1);
        assert_eq!(c.pieces, 1);
    }
}

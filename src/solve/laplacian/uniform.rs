//! Uniform weights: `w_ij = 1` for every mesh edge (the graph Laplacian).

use super::{WeightStats, is_degenerate};
use crate::core::geom::V3;

/// `(i, j, 1)` for both directions of every distinct edge of the non-degenerate
/// triangles (an interior edge is listed once, not once per triangle).
pub fn weights(
    positions: &[V3],
    triangles: &[[u32; 3]],
    stats: &mut WeightStats,
) -> Vec<(u32, u32, f64)> {
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        if is_degenerate(a, b, c) {
            stats.degenerate_triangles += 1;
            continue;
        }
        for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            edges.push((i.min(j), i.max(j)));
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let mut out = Vec::with_capacity(edges.len() * 2);
    for (i, j) in edges {
        out.push((i, j, 1.0));
        out.push((j, i, 1.0));
    }
    out
}

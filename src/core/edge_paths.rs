//! Shortest paths over a mesh's edges (Dijkstra): how far apart two points are on the
//! surface, which the straight line between them does not say (two lips that touch are
//! near in space and far apart over the skin).

use crate::core::geom::{self, V3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Each vertex's neighbours over the triangles' edges, ascending, without repeats.
pub fn adjacency(n: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut adjacent = vec![Vec::new(); n];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                adjacent[a as usize].push(b);
                adjacent[b as usize].push(a);
            }
        }
    }
    for a in &mut adjacent {
        a.sort_unstable();
        a.dedup();
    }
    adjacent
}

/// Each vertex's shortest distance over the edges from the nearest of `sources`, infinite
/// beyond `reach`.
pub fn distances(positions: &[V3], adjacent: &[Vec<u32>], sources: &[u32], reach: f64) -> Vec<f64> {
    let mut dist = vec![f64::INFINITY; positions.len()];
    let mut heap = BinaryHeap::new();
    for &s in sources {
        dist[s as usize] = 0.0;
        // Non-negative f64s order as their bits.
        heap.push(Reverse((0.0f64.to_bits(), s)));
    }
    while let Some(Reverse((bits, v))) = heap.pop() {
        let d = f64::from_bits(bits);
        if d > dist[v as usize] {
            continue;
        }
        for &w in &adjacent[v as usize] {
            let e = d + geom::dist(positions[v as usize], positions[w as usize]);
            if e < dist[w as usize] && e <= reach {
                dist[w as usize] = e;
                heap.push(Reverse((e.to_bits(), w)));
            }
        }
    }
    dist
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_follow_the_edges_not_the_straight_line() {
        // A U of four edges: 0 and 4 are 1 apart in space, 4 apart over the edges.
        let p = [
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, -1.0, 0.0],
        ];
        let t = [[0, 1, 1], [1, 2, 2], [2, 3, 3], [3, 4, 4]];
        let adj = adjacency(p.len(), &t);
        assert_eq!(adj[1], vec![0, 2]);
        let d = distances(&p, &adj, &[0], f64::INFINITY);
        assert_eq!(d, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        // Within a reach of 2.5 the far end is not reached.
        let d = distances(&p, &adj, &[0], 2.5);
        assert!(d[3].is_infinite() && d[4].is_infinite() && d[2] == 2.0);
    }
}

//! Cotangent weights: `w_ij = 1/2 (cot alpha_ij + cot beta_ij)`, the angles opposite edge
//! (i, j) in its one or two triangles. Negative where those angles sum past 180 degrees;
//! negative weights are kept (this is the baseline the paper calls unstable) and counted.

use super::{WeightStats, is_degenerate};
use crate::core::geom::{V3, cross, dot, norm, sub};

pub fn weights(
    positions: &[V3],
    triangles: &[[u32; 3]],
    stats: &mut WeightStats,
) -> Vec<(u32, u32, f64)> {
    let mut out = Vec::with_capacity(triangles.len() * 6);
    for t in triangles {
        let [pa, pb, pc] = t.map(|i| positions[i as usize]);
        if is_degenerate(pa, pb, pc) {
            stats.degenerate_triangles += 1;
            continue;
        }
        let mut obtuse = false;
        for k in 0..3 {
            let (i, j, l) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let vi = positions[i as usize];
            let e1 = sub(positions[j as usize], vi);
            let e2 = sub(positions[l as usize], vi);
            let d = dot(e1, e2);
            obtuse |= d < 0.0;
            // The angle at i is opposite edge (j, l).
            let cot = d / norm(cross(e1, e2));
            out.push((j, l, 0.5 * cot));
            out.push((l, j, 0.5 * cot));
        }
        stats.obtuse_triangles += obtuse as usize;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::{WeightScheme, assemble};

    #[test]
    fn obtuse_triangles_give_negative_weights() {
        // Two triangles sharing edge (0, 1), both with a 150-degree angle opposite it.
        let h = (15.0f64).to_radians().tan();
        let p = vec![
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, h, 0.0],
            [0.0, -h, 0.0],
        ];
        let t = vec![[0, 1, 2], [1, 0, 3]];
        // The shared edge is negative; rows stay positive (the other edges outweigh it).
        let l = assemble(WeightScheme::Cotangent, &p, &t).unwrap();
        assert_eq!(l.stats.negative_edge_weights, 1);
        assert!(
            l.get(0, 1) > 0.0,
            "negative weight w01 gives a positive entry of L = I - D^-1 W"
        );
        let mut stats = Default::default();
        let w = super::weights(&p, &t, &mut stats);
        let w01: f64 = w.iter().filter(|e| (e.0, e.1) == (0, 1)).map(|e| e.2).sum();
        // cot(150 deg) = -sqrt(3): w = 1/2 (-sqrt3 - sqrt3)
        assert!((w01 + 3f64.sqrt()).abs() < 1e-12, "w01 = {w01}");
        assert_eq!(stats.obtuse_triangles, 2);
    }
}

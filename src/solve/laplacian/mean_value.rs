//! Mean-value weights (Floater 2003), the seed paper's "convex" weights:
//!
//! ```text
//! w_ij = (tan(theta1_ij / 2) + tan(theta2_ij / 2)) / |v_i - v_j|
//! ```
//!
//! `theta1`, `theta2` are the angles at `v_i` of the one or two triangles holding edge
//! (i, j). Positive for every angle below 180 degrees, so obtuse triangles are harmless.
//! Not symmetric (w_ij != w_ji); the solve uses LᵀL, which is.

use super::{WeightStats, is_degenerate};
use crate::core::geom::{V3, cross, dot, norm, sub};

/// `tan(theta / 2)` of the angle between `e1` and `e2`, without cancellation:
/// `s / (|a||b| + d)` for acute angles, `(|a||b| - d) / s` for obtuse ones
/// (`s = |a × b|`, `d = a · b`; equal since `s² = |a|²|b|² - d²`).
pub fn tan_half_angle(e1: V3, e2: V3) -> f64 {
    let s = norm(cross(e1, e2));
    let ll = norm(e1) * norm(e2);
    let d = dot(e1, e2);
    if d >= 0.0 { s / (ll + d) } else { (ll - d) / s }
}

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
            obtuse |= dot(e1, e2) < 0.0;
            let th = tan_half_angle(e1, e2);
            out.push((i, j, th / norm(e1)));
            out.push((i, l, th / norm(e2)));
        }
        stats.obtuse_triangles += obtuse as usize;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::{WeightScheme, assemble};
    use super::*;

    #[test]
    fn matches_the_formula_on_a_hand_computed_fan() {
        // Vertex 0 at the origin, neighbours on the unit circle at 0, 90, 180 degrees and
        // one at (0, -2): angles at vertex 0 are 90, 90, 90 and 90 degrees.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, -2.0, 0.0],
        ];
        let t = vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]];
        let mut stats = Default::default();
        let w = weights(&p, &t, &mut stats);
        let w0 = |j: u32| -> f64 { w.iter().filter(|e| e.0 == 0 && e.1 == j).map(|e| e.2).sum() };
        // tan(45 deg) = 1: w_01 = (1 + 1) / 1, w_04 = (1 + 1) / 2.
        assert!((w0(1) - 2.0).abs() < 1e-15);
        assert!((w0(2) - 2.0).abs() < 1e-15);
        assert!((w0(4) - 1.0).abs() < 1e-15);
        let l = assemble(WeightScheme::Convex, &p, &t).unwrap();
        // Row 0 normalized by d = 2 + 2 + 2 + 1 = 7.
        assert!((l.get(0, 1) + 2.0 / 7.0).abs() < 1e-15);
        assert!((l.get(0, 4) + 1.0 / 7.0).abs() < 1e-15);
        // Boundary vertex 1: angles at 1 in triangles (0,1,2) and (0,4,1).
        let a = tan_half_angle(sub(p[2], p[1]), sub(p[0], p[1]));
        assert!((a - (22.5f64).to_radians().tan()).abs() < 1e-15);
    }

    #[test]
    fn obtuse_angles_stay_positive() {
        let e1 = [1.0, 0.0, 0.0];
        let e2 = [
            (170f64).to_radians().cos(),
            (170f64).to_radians().sin(),
            0.0,
        ];
        let t = tan_half_angle(e1, e2);
        assert!((t - (85f64).to_radians().tan()).abs() < 1e-10 * t);
    }
}

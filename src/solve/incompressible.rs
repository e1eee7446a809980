//! Incompressible skin where no marker reaches (`solve.incompressible`, ν).
//!
//! Under the chin, when the jaw opens, the skin's motion fades toward the neck while the
//! floor of the mouth drops: skin pushed together along the surface bulges out of it. A
//! layer of incompressible tissue of depth `h` turns the surface divergence of the
//! tangential motion into normal motion, `u_n = −h div_s(u)`: where the surface is
//! compressed it moves outward, and it does not move along its normal otherwise. Per
//! triangle `t` whose three vertices are farther than [`BEYOND_SPACINGS`] marker spacings
//! from every marker, the energy gains
//!
//! ```text
//! w_t (n_t · ū_t + h Σ_j ∇φ_j · u_j)²,   w_t = ν (h_mesh / s)² A_t / Ā
//! ```
//!
//! (`n_t` the outward normal of the triangle's winding, `ū_t` its corners' mean motion,
//! `∇φ_j` the gradient of corner j's hat function, `h` = [`DEPTH_SPACINGS`] marker
//! spacings, `A_t / Ā` its area over the mean triangle area: the same resolution scaling
//! as the other terms, docs/eval.md). The term couples x, y and z, so it is not folded
//! into the per-coordinate factor: [`crate::solve::Deformer::refine_incompressible`]
//! solves the coupled system by conjugate gradients preconditioned with that factor (a
//! fixed [`PCG_ITERATIONS`]: on the ICT eval 3 are within 0.003 mm of 8 in the mean and
//! far RMS, at about 1.3 times the cost of a rotation step). Like the rotation-aware step it
//! refines each solved shape and is not applied in `targets: basis`.

use crate::core::geom::{self, V3};

/// The tissue depth `h`, in marker spacings (20 mm on the ICT face).
pub const DEPTH_SPACINGS: f64 = 1.0;
/// The term acts on triangles farther than this many marker spacings from every marker.
pub const BEYOND_SPACINGS: f64 = 1.5;
/// Conjugate-gradient iterations of the coupled solve.
pub const PCG_ITERATIONS: usize = 3;

/// One triangle's term: `w (Σ_j c_j · u_(v_j))²`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub v: [u32; 3],
    pub c: [V3; 3],
    pub w: f64,
}

/// The rows of the far triangles. `nearest[v]`: vertex v's distance to its nearest marker;
/// `spacing`: the median marker spacing; `weight`: `ν (h_mesh / s)²`.
pub fn rows(
    positions: &[V3],
    triangles: &[[u32; 3]],
    nearest: &[f64],
    spacing: f64,
    weight: f64,
) -> Vec<Row> {
    let area = |t: &[u32; 3]| {
        let p = t.map(|i| positions[i as usize]);
        0.5 * geom::norm(geom::cross(geom::sub(p[1], p[0]), geom::sub(p[2], p[0])))
    };
    let areas: Vec<f64> = triangles.iter().map(area).collect();
    let used: Vec<f64> = areas.iter().copied().filter(|&a| a > 0.0).collect();
    if used.is_empty() || !(weight > 0.0) || !(spacing > 0.0) {
        return Vec::new();
    }
    let mean_area = used.iter().sum::<f64>() / used.len() as f64;
    let depth = DEPTH_SPACINGS * spacing;
    let beyond = BEYOND_SPACINGS * spacing;
    triangles
        .iter()
        .zip(&areas)
        .filter(|&(t, &a)| a > 0.0 && t.iter().all(|&v| nearest[v as usize] > beyond))
        .map(|(t, &a)| {
            let p = t.map(|i| positions[i as usize]);
            let twice = geom::cross(geom::sub(p[1], p[0]), geom::sub(p[2], p[0]));
            let n = geom::scale(twice, 1.0 / (2.0 * a));
            // ∇φ_j = n × e_j / (2A), e_j the edge opposite corner j, counter-clockwise.
            let edges = [
                geom::sub(p[2], p[1]),
                geom::sub(p[0], p[2]),
                geom::sub(p[1], p[0]),
            ];
            let c = edges.map(|e| {
                geom::add(
                    geom::scale(n, 1.0 / 3.0),
                    geom::scale(geom::cross(n, e), depth / (2.0 * a)),
                )
            });
            Row {
                v: *t,
                c,
                w: weight * a / mean_area,
            }
        })
        .collect()
}

/// `out += Q u`, `Q = Σ_t w_t c_t c_tᵀ` (3 columns: x, y, z).
pub fn apply(rows: &[Row], u: &[V3], out: &mut [V3]) {
    for r in rows {
        let s: f64 = (0..3)
            .map(|j| geom::dot(r.c[j], u[r.v[j] as usize]))
            .sum::<f64>()
            * r.w;
        for j in 0..3 {
            let o = &mut out[r.v[j] as usize];
            *o = geom::add(*o, geom::scale(r.c[j], s));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_hold_the_hat_gradients_and_a_stretch_reads_its_divergence() {
        // One triangle in the z = 0 plane, counter-clockwise seen from +z.
        let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let r = &rows(&p, &[[0, 1, 2]], &[10.0; 3], 1.0, 1.0)[0];
        // c_j = n/3 + h ∇φ_j with n = +z and h = 1: ∇φ_0 = (−1, −1), ∇φ_1 = (1, 0), ∇φ_2 = (0, 1).
        let want = [
            [-1.0, -1.0, 1.0 / 3.0],
            [1.0, 0.0, 1.0 / 3.0],
            [0.0, 1.0, 1.0 / 3.0],
        ];
        for j in 0..3 {
            assert!(geom::dist(r.c[j], want[j]) < 1e-15, "{:?}", r.c[j]);
        }
        // u = (x, y, 0): div 2, no normal motion: the row reads h · 2.
        let u: Vec<V3> = p.iter().map(|q| [q[0], q[1], 0.0]).collect();
        let s: f64 = (0..3).map(|j| geom::dot(r.c[j], u[j])).sum();
        assert!((s - 2.0).abs() < 1e-15);
        // Near the markers: no row.
        assert!(rows(&p, &[[0, 1, 2]], &[10.0, 10.0, 1.0], 1.0, 1.0).is_empty());
    }
}

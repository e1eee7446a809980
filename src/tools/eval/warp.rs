//! The `warped` target: the source face carried through one smooth warp of space, so the
//! clone lands on a different face whose truth is known (the warped shapes).
//!
//! `W(x) = x + Σ_k d_k exp(−|x − c_k|² / (2 σ_k²))`, five Gaussian terms placed at the
//! source's Multi-PIE landmarks (0-based iBUG order) and pointing along the mesh's axes
//! (the ICT face: +x the performer's left, +y up, +z forward):
//!
//! | term | centre | displacement | σ |
//! |---|---|---|---|
//! | wider jaw (×2) | jaw points 4 and 12 | 10 mm outward along x | 30 mm |
//! | longer nose | nose tip 30 | 8 mm forward, 3 mm down | 15 mm |
//! | narrower eye spacing (×2) | each eye's 6 landmarks' centroid | 5 mm toward the midline along x | 20 mm |
//!
//! Each term's largest gradient is `|d| e^(−1/2) / σ` (0.20, 0.35 and 0.15): the warp is
//! smooth and one-to-one. A shape's truth on the warped face is `W(V0 + u) − W(V0)`.

use crate::core::geom::{self, V3};

/// One Gaussian term: centre, displacement, width (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    centre: V3,
    displacement: V3,
    sigma: f64,
}

/// The fixed warp of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Warp {
    terms: Vec<Term>,
}

impl Warp {
    /// The warp for a face whose 68 Multi-PIE landmark positions (metres, mesh space) are
    /// `landmarks`.
    pub fn from_landmarks(landmarks: &[V3]) -> Result<Self, String> {
        if landmarks.len() != 68 {
            return Err(format!(
                "the warp needs the 68 Multi-PIE landmarks, got {}",
                landmarks.len()
            ));
        }
        let mid = landmarks[30][0];
        let outward = |p: V3| if p[0] >= mid { 1.0 } else { -1.0 };
        let mut terms = Vec::new();
        for j in [4, 12] {
            let c = landmarks[j];
            terms.push(Term {
                centre: c,
                displacement: [0.010 * outward(c), 0.0, 0.0],
                sigma: 0.030,
            });
        }
        terms.push(Term {
            centre: landmarks[30],
            displacement: [0.0, -0.003, 0.008],
            sigma: 0.015,
        });
        for range in [36..42, 42..48] {
            let c = geom::centroid(&landmarks[range]);
            terms.push(Term {
                centre: c,
                displacement: [-0.005 * outward(c), 0.0, 0.0],
                sigma: 0.020,
            });
        }
        Ok(Self { terms })
    }

    /// `W(p)`.
    pub fn apply(&self, p: V3) -> V3 {
        self.terms.iter().fold(p, |acc, t| {
            let r2 = geom::dot(geom::sub(p, t.centre), geom::sub(p, t.centre));
            let g = (-r2 / (2.0 * t.sigma * t.sigma)).exp();
            geom::add(acc, geom::scale(t.displacement, g))
        })
    }

    /// The warped rest mesh's positions.
    pub fn positions(&self, rest: &[V3]) -> Vec<V3> {
        rest.iter().map(|&p| self.apply(p)).collect()
    }

    /// A displacement field of the source carried to the warped face: `W(V0 + u) − W(V0)`.
    pub fn displacement(&self, rest: &[V3], warped_rest: &[V3], u: &[V3]) -> Vec<V3> {
        rest.iter()
            .zip(warped_rest)
            .zip(u)
            .map(|((&p, &w), &d)| geom::sub(self.apply(geom::add(p, d)), w))
            .collect()
    }

    /// How far the warp moves `rest` at most, metres.
    pub fn largest_move(&self, rest: &[V3]) -> f64 {
        rest.iter()
            .map(|&p| geom::dist(self.apply(p), p))
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_warp_moves_only_near_its_terms_and_by_at_most_their_displacements() {
        let lm: Vec<V3> = (0..68)
            .map(|i| [(i as f64 - 34.0) * 0.002, (i % 7) as f64 * 0.01, 0.0])
            .collect();
        let w = Warp::from_landmarks(&lm).unwrap();
        // Far from every centre: unmoved.
        let far = [1.0, 1.0, 1.0];
        assert_eq!(w.apply(far), far);
        // At most the sum of the displacements anywhere.
        let bound = 0.010 * 2.0 + (0.003f64.hypot(0.008)) + 0.005 * 2.0;
        for &p in &lm {
            assert!(geom::dist(w.apply(p), p) <= bound);
        }
        // A zero displacement stays zero.
        let rest = lm.clone();
        let warped = w.positions(&rest);
        let u = w.displacement(&rest, &warped, &vec![[0.0; 3]; rest.len()]);
        assert!(u.iter().all(|d| *d == [0.0; 3]));
    }
}

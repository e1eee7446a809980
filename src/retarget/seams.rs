//! The face's seams: the mouth, and each eye's lids, where two sheets of skin meet. A
//! point found on the other side of a seam than its template point (on the lower lip for
//! an upper-lip point) gets the other sheet's motion, and the solve tears the skin
//! there; [`Seam::side`] tells the sides apart from the map's named points.

use super::regions::FaceFrame;
use crate::core::geom::V3;

/// Where a point is with respect to a seam.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeamSide {
    /// Beyond its corners (left or right of the seam).
    Beside,
    Above,
    Below,
}

/// One seam in the face frame's (lateral, up) plane: the curve through its two corners
/// and the midpoint of its two middle points (upper and lower lip, upper and lower lid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seam {
    frame: FaceFrame,
    corners: [[f64; 2]; 2],
    middle: [f64; 2],
}

/// The seams of the 41-marker layout: (corner, corner, upper middle, lower middle).
const SEAMS: [[&str; 4]; 3] = [
    ["Mouth_Lend", "Mouth_Rend", "Mouth_Up", "Mouth_Down"],
    ["Leye_Inside", "Leye_Outside", "Leye_Up", "Leye_Down"],
    ["Reye_Inside", "Reye_Outside", "Reye_Up", "Reye_Down"],
];

/// The seams whose four points the map names, in `frame`.
pub fn seams(frame: &FaceFrame, points: &[(String, V3)]) -> Vec<Seam> {
    let get = |n: &str| {
        points.iter().find(|(m, _)| m == n).map(|(_, p)| {
            let l = frame.local(*p);
            [l[0], l[1]]
        })
    };
    SEAMS
        .iter()
        .filter_map(|[a, b, up, down]| {
            let (a, b, up, down) = (get(a)?, get(b)?, get(up)?, get(down)?);
            Some(Seam {
                frame: *frame,
                corners: [a, b],
                middle: [(up[0] + down[0]) / 2.0, (up[1] + down[1]) / 2.0],
            })
        })
        .collect()
}

impl Seam {
    /// The side of the seam `p` is on.
    pub fn side(&self, p: V3) -> SeamSide {
        let l = self.frame.local(p);
        let (x, y) = (l[0], l[1]);
        let [a, b] = self.corners;
        if x < a[0].min(b[0]) || x > a[0].max(b[0]) {
            return SeamSide::Beside;
        }
        // The parabola through the corners and the middle (Lagrange form).
        let m = self.middle;
        let basis = |xi: f64, xj: f64, xk: f64| (x - xj) * (x - xk) / ((xi - xj) * (xi - xk));
        let curve = if (a[0] - m[0]).abs() > 1e-12 && (b[0] - m[0]).abs() > 1e-12 {
            a[1] * basis(a[0], m[0], b[0])
                + m[1] * basis(m[0], a[0], b[0])
                + b[1] * basis(b[0], a[0], m[0])
        } else {
            m[1]
        };
        if y > curve {
            SeamSide::Above
        } else {
            SeamSide::Below
        }
    }
}

/// Whether a template point and the point found for it are on the same side of every
/// seam (the seams of each face, in the same order).
pub fn same_sides(template: &[Seam], t: V3, character: &[Seam], c: V3) -> bool {
    template
        .iter()
        .zip(character)
        .all(|(st, sc)| st.side(t) == sc.side(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> FaceFrame {
        FaceFrame {
            origin: [0.0; 3],
            left: [1.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            forward: [0.0, 0.0, 1.0],
            width: 0.14,
        }
    }

    fn mouth(smile: f64) -> Vec<(String, V3)> {
        [
            ("Mouth_Lend", [0.025, smile, 0.0]),
            ("Mouth_Rend", [-0.025, smile, 0.0]),
            ("Mouth_Up", [0.0, 0.006, 0.01]),
            ("Mouth_Down", [0.0, -0.006, 0.01]),
        ]
        .map(|(n, p)| (n.to_string(), p))
        .to_vec()
    }

    #[test]
    fn sides_follow_the_curve_through_the_corners() {
        let f = frame();
        let s = seams(&f, &mouth(0.004));
        assert_eq!(s.len(), 1, "the mouth only: no eye points");
        let s = s[0];
        assert_eq!(s.side([0.0, 0.004, 0.0]), SeamSide::Above);
        assert_eq!(s.side([0.0, -0.004, 0.0]), SeamSide::Below);
        // Near a raised corner the curve is raised too.
        assert_eq!(s.side([0.02, 0.001, 0.0]), SeamSide::Below);
        assert_eq!(s.side([0.03, 0.0, 0.0]), SeamSide::Beside);
    }

    #[test]
    fn a_point_carried_across_the_seam_is_told() {
        let f = frame();
        let t = seams(&f, &mouth(0.0));
        let c = seams(&f, &mouth(0.0));
        assert!(same_sides(&t, [0.0, 0.004, 0.0], &c, [0.0, 0.005, 0.0]));
        assert!(!same_sides(&t, [0.0, 0.004, 0.0], &c, [0.0, -0.004, 0.0]));
        // A seam one face lacks (no eye points here) is no test.
        let eyes = seams(&f, &[]);
        assert!(same_sides(
            &eyes,
            [0.0, 0.004, 0.0],
            &eyes,
            [0.0, -0.004, 0.0]
        ));
        assert!(same_sides(&t, [0.05, 0.0, 0.0], &c, [0.05, -0.01, 0.0]));
    }
}

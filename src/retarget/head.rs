//! Head motion as node animation: the rigid motion that stabilization removed
//! (`CleanClip::head`, capture space) brought into the target's mesh space and composed
//! with the node's own transform, as glTF `rotation` and `translation` channels.
//!
//! Capture → target: with `A` the alignment (target = A(capture neutral)), a head pose `H`
//! in the capture becomes `A ∘ H ∘ A⁻¹` on the target: a rigid map of mesh space (metres),
//! applied before the node's local transform `N`, so the node's animated local transform
//! is `N ∘ A ∘ H ∘ A⁻¹`.

use serde_json::Value;

use crate::core::geom::{self, M3, Similarity, V3};

/// One clip's head motion on the target, in mesh space: a rigid map per key.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadTrack {
    /// Seconds from the clip's first frame, strictly increasing.
    pub times: Vec<f32>,
    pub poses: Vec<Similarity>,
}

/// Brings capture-space head poses into target mesh space through the alignment `xf`.
pub fn to_target(head: &[Similarity], xf: &Similarity) -> Vec<Similarity> {
    let inv = xf.inverse();
    head.iter()
        .map(|h| {
            let mut t = xf.then_after(h).then_after(&inv);
            t.scale = 1.0; // s · 1 · 1/s, exactly
            t
        })
        .collect()
}

/// A node's local transform as a similarity (uniform scale), from `matrix` or TRS.
pub fn node_transform(node: &Value) -> Result<Similarity, String> {
    let fields = crate::io::mesh::transform::node_fields(node)?;
    if let Some(m) = fields.matrix {
        // Column-major 4×4.
        let cols: [V3; 3] = [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]];
        let s = geom::norm(cols[0]);
        let uniform = cols
            .iter()
            .all(|c| (geom::norm(*c) - s).abs() <= 1e-6 * s.max(1e-12));
        if !(s > 0.0) || !uniform || m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 {
            return Err("its matrix is not a rotation with a uniform scale".into());
        }
        let mut r: M3 = [[0.0; 3]; 3];
        for (j, c) in cols.iter().enumerate() {
            for i in 0..3 {
                r[i][j] = c[i] / s;
            }
        }
        if geom::det(&r) < 0.0 {
            return Err("its matrix mirrors".into());
        }
        return Ok(Similarity {
            rotation: r,
            scale: s,
            translation: [m[12], m[13], m[14]],
        });
    }
    let (t, q, s) = (fields.translation, fields.rotation, fields.scale);
    if (s[0] - s[1]).abs() > 1e-9 * s[0].abs() || (s[0] - s[2]).abs() > 1e-9 * s[0].abs() {
        return Err(format!(
            "its scale {s:?} is not uniform, so a rigid head motion cannot be written as its TRS"
        ));
    }
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(n > 0.0) {
        return Err("its rotation is not a unit quaternion".into());
    }
    Ok(Similarity {
        rotation: geom::quaternion_matrix([q[0] / n, q[1] / n, q[2] / n, q[3] / n]),
        scale: s[0],
        translation: [t[0], t[1], t[2]],
    })
}

/// The node's animated local TRS for each pose: `(translation, rotation quaternion)`;
/// the scale stays the node's own. Successive quaternions keep the same hemisphere so
/// that linear interpolation takes the short way.
pub fn node_keys(node: &Similarity, poses: &[Similarity]) -> (Vec<[f32; 3]>, Vec<[f32; 4]>) {
    let mut translations = Vec::with_capacity(poses.len());
    let mut rotations = Vec::with_capacity(poses.len());
    let mut prev: Option<[f64; 4]> = None;
    for p in poses {
        let local = node.then_after(p);
        let mut q = geom::quaternion(&local.rotation);
        if let Some(pq) = prev
            && pq.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>() < 0.0
        {
            q = q.map(|x| -x);
        }
        prev = Some(q);
        translations.push(local.translation.map(|x| x as f32));
        rotations.push(q.map(|x| x as f32));
    }
    (translations, rotations)
}

/// A weight take's head (or eye) angles as rigid poses of mesh space: yaw, pitch and roll
/// in radians, the face looking along +Z with +Y up (glTF's convention). Positive yaw
/// turns the face to its right (about −Y), positive pitch down (about +X), positive
/// roll tilts its top to its left (about −Z); applied roll first, then pitch, then yaw,
/// as an FRotator is (docs/mocap.md says how these signs were found).
pub fn poses_from_angles(angles: &[[f64; 3]]) -> Vec<Similarity> {
    let axis = |a: usize, angle: f64| {
        let mut q = [0.0, 0.0, 0.0, (angle / 2.0).cos()];
        q[a] = (angle / 2.0).sin();
        geom::quaternion_matrix(q)
    };
    angles
        .iter()
        .map(|&[yaw, pitch, roll]| Similarity {
            rotation: geom::mat_mul(
                &axis(1, -yaw),
                &geom::mat_mul(&axis(0, pitch), &axis(2, -roll)),
            ),
            scale: 1.0,
            translation: [0.0; 3],
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn target_space_head_motion_conjugates_by_the_alignment() {
        let rot = |a: f64| geom::quaternion_matrix([0.0, (a / 2.0).sin(), 0.0, (a / 2.0).cos()]);
        // Capture in mm-sized units, rotated 90 degrees; target 10x smaller.
        let xf = Similarity {
            rotation: rot(std::f64::consts::FRAC_PI_2),
            scale: 0.1,
            translation: [1.0, 2.0, 3.0],
        };
        let h = Similarity {
            rotation: rot(0.2),
            scale: 1.0,
            translation: [10.0, 0.0, 0.0],
        };
        let ht = to_target(&[h], &xf)[0];
        // A target point moved by ht equals the capture point moved by h, mapped by xf.
        let p = [0.3, -0.2, 0.5];
        let want = xf.apply(h.apply(xf.inverse().apply(p)));
        assert!(geom::dist(ht.apply(p), want) < 1e-12);
        assert_eq!(ht.scale, 1.0);
        // 10 units of sway in the capture are 1 unit on the target.
        let still = to_target(
            &[Similarity {
                rotation: geom::IDENTITY,
                scale: 1.0,
                translation: [10.0, 0.0, 0.0],
            }],
            &xf,
        )[0];
        assert!((geom::norm(still.translation) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn node_transforms_from_trs_or_matrix_and_rejects_shear() {
        let n = json!({ "translation": [1.0, 2.0, 3.0], "scale": [2.0, 2.0, 2.0] });
        let s = node_transform(&n).unwrap();
        assert_eq!(s.scale, 2.0);
        assert!(geom::dist(s.apply([1.0, 0.0, 0.0]), [3.0, 2.0, 3.0]) < 1e-12);
        let m = json!({ "matrix": [0.0, 2.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 5.0, 0.0, 0.0, 1.0] });
        let s = node_transform(&m).unwrap();
        assert!(geom::dist(s.apply([1.0, 0.0, 0.0]), [5.0, 2.0, 0.0]) < 1e-12);
        let bad = json!({ "scale": [1.0, 2.0, 1.0] });
        assert!(node_transform(&bad).unwrap_err().contains("not uniform"));
        // The fields are decoded as the mesh loader decodes them (io::mesh::transform).
        assert_eq!(
            node_transform(&json!({ "scale": 2.0 })).unwrap_err(),
            "its `scale` is not 3 numbers"
        );
        // Keys compose the node with the pose and keep quaternions in one hemisphere.
        let poses: Vec<Similarity> = (0..8)
            .map(|i| Similarity {
                rotation: geom::quaternion_matrix({
                    let a = 3.0 + 0.1 * i as f64; // crosses pi: the sign of q flips
                    [0.0, 0.0, (a / 2.0).sin(), (a / 2.0).cos()]
                }),
                scale: 1.0,
                translation: [0.0; 3],
            })
            .collect();
        let (_, q) = node_keys(&Similarity::IDENTITY, &poses);
        for w in q.windows(2) {
            let d: f32 = w[0].iter().zip(&w[1]).map(|(a, b)| a * b).sum();
            assert!(d > 0.9, "{w:?}");
        }
    }
}

//! Node transforms: the scene graph of a glTF document as affine maps, f64.
//!
//! A mesh's vertices are in its own (mesh) space; the node that instances it places it in
//! the scene through the product of its ancestors' local transforms (`matrix`, or
//! translation · rotation · scale). The solve happens in one mesh's space; markers,
//! other primitives and the capture are brought into it with these maps.

use serde_json::Value;

use crate::core::geom::{self, M3, V3};

/// `x -> m x + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// Linear part, row-major (`m[row][col]`).
    pub m: M3,
    pub t: V3,
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        m: geom::IDENTITY,
        t: [0.0; 3],
    };

    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    #[inline]
    pub fn apply(&self, p: V3) -> V3 {
        geom::add(geom::mat_vec(&self.m, p), self.t)
    }

    /// The linear part only: for displacements.
    #[inline]
    pub fn apply_vector(&self, v: V3) -> V3 {
        geom::mat_vec(&self.m, v)
    }

    /// `self ∘ other`: first `other`, then `self`.
    pub fn then(&self, after: &Affine) -> Affine {
        Affine {
            m: geom::mat_mul(&after.m, &self.m),
            t: after.apply(self.t),
        }
    }

    /// The inverse map, or `None` when the linear part is singular (a zero scale).
    pub fn inverse(&self) -> Option<Affine> {
        let m = invert3(&self.m)?;
        Some(Affine {
            m,
            t: geom::scale(geom::mat_vec(&m, self.t), -1.0),
        })
    }

    /// How normals transform: the inverse transpose of the linear part.
    pub fn normal_matrix(&self) -> Option<M3> {
        invert3(&self.m).map(|i| geom::transpose(&i))
    }
}

/// Inverse of a 3×3 matrix by cofactors; `None` when (nearly) singular.
pub fn invert3(a: &M3) -> Option<M3> {
    let d = geom::det(a);
    let scale = a.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    if !(d.abs() > 1e-12 * scale * scale * scale) {
        return None;
    }
    let c =
        |r0: usize, r1: usize, c0: usize, c1: usize| a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
    // inv[i][j] = cofactor(j, i) / det
    let cof = [
        [c(1, 2, 1, 2), -c(1, 2, 0, 2), c(1, 2, 0, 1)],
        [-c(0, 2, 1, 2), c(0, 2, 0, 2), -c(0, 2, 0, 1)],
        [c(0, 1, 1, 2), -c(0, 1, 0, 2), c(0, 1, 0, 1)],
    ];
    let mut inv = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            inv[i][j] = cof[j][i] / d;
        }
    }
    Some(inv)
}

/// A node's transform as glTF stores it, checked: a present `matrix` is 16 numbers
/// (column-major), a present `translation`, `rotation` (`[x, y, z, w]`) or `scale` 3, 4
/// or 3 numbers; absent parts are the identity's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeFields {
    pub matrix: Option<[f64; 16]>,
    pub translation: V3,
    pub rotation: [f64; 4],
    pub scale: V3,
}

/// Decodes a node's transform fields; the error says which field is malformed.
pub fn node_fields(node: &Value) -> Result<NodeFields, String> {
    fn numbers<const N: usize>(node: &Value, key: &str) -> Result<Option<[f64; N]>, String> {
        let Some(v) = node.get(key) else {
            return Ok(None);
        };
        let a: Option<Vec<f64>> = v
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_f64).collect());
        match a {
            Some(a) if a.len() == N && v.as_array().is_some_and(|all| all.len() == N) => {
                Ok(Some(std::array::from_fn(|i| a[i])))
            }
            _ => Err(format!("its `{key}` is not {N} numbers")),
        }
    }
    Ok(NodeFields {
        matrix: numbers::<16>(node, "matrix")?,
        translation: numbers::<3>(node, "translation")?.unwrap_or([0.0; 3]),
        rotation: numbers::<4>(node, "rotation")?.unwrap_or([0.0, 0.0, 0.0, 1.0]),
        scale: numbers::<3>(node, "scale")?.unwrap_or([1.0; 3]),
    })
}

/// A node's local transform from its JSON (`matrix`, else TRS; absent parts are identity).
pub fn local(node: &Value) -> Result<Affine, String> {
    let f = node_fields(node)?;
    if let Some(m) = f.matrix {
        // glTF matrices are column-major: element (row r, col c) is m[c * 4 + r].
        let e = |r: usize, c: usize| m[c * 4 + r];
        return Ok(Affine {
            m: [0, 1, 2].map(|r| [0, 1, 2].map(|c| e(r, c))),
            t: [e(0, 3), e(1, 3), e(2, 3)],
        });
    }
    let (t, s, r) = (f.translation, f.scale, quat_matrix(f.rotation));
    // T · R · S: column c of R scaled by s[c].
    let m = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[i][j] * s[j]));
    Ok(Affine { m, t })
}

/// Rotation matrix of a unit quaternion `[x, y, z, w]` (glTF order; normalized here).
pub fn quat_matrix(q: [f64; 4]) -> M3 {
    let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
    if !(n > 0.0) {
        return geom::IDENTITY;
    }
    geom::quaternion_matrix(q.map(|c| c / n))
}

/// World (scene) transform of every node: the product of its ancestors' local transforms.
/// A node that no other node lists as a child is a root. Cycles (invalid glTF) stop at the
/// repeated node. A malformed transform is an error naming its node.
pub fn world_transforms(json: &Value) -> Result<Vec<Affine>, String> {
    let nodes = json["nodes"].as_array().map_or(&[][..], Vec::as_slice);
    let mut parent = vec![usize::MAX; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in n["children"].as_array().into_iter().flatten() {
            if let Some(c) = c.as_u64().map(|c| c as usize).filter(|&c| c < nodes.len())
                && parent[c] == usize::MAX
            {
                parent[c] = i;
            }
        }
    }
    let locals = nodes
        .iter()
        .enumerate()
        .map(|(i, n)| local(n).map_err(|e| format!("node {i}: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((0..nodes.len())
        .map(|i| {
            let mut chain = vec![i];
            let mut p = parent[i];
            while p != usize::MAX && !chain.contains(&p) {
                chain.push(p);
                p = parent[p];
            }
            chain
                .iter()
                .fold(Affine::IDENTITY, |acc, &n| acc.then(&locals[n]))
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn trs_and_matrix_agree_and_parents_compose() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // 90 degrees about +Z, scale 2, translation (1, 0, 0).
        let trs = json!({ "translation": [1.0, 0.0, 0.0], "rotation": [0.0, 0.0, h, h], "scale": [2.0, 2.0, 2.0] });
        let a = local(&trs).unwrap();
        let p = a.apply([1.0, 0.0, 0.0]);
        assert!(geom::dist(p, [1.0, 2.0, 0.0]) < 1e-12, "{p:?}");
        // The same as a column-major matrix.
        let m: Vec<f64> = (0..16)
            .map(|k| {
                let (c, r) = (k / 4, k % 4);
                if r == 3 {
                    if c == 3 { 1.0 } else { 0.0 }
                } else if c == 3 {
                    a.t[r]
                } else {
                    a.m[r][c]
                }
            })
            .collect();
        let b = local(&json!({ "matrix": m })).unwrap();
        assert!(geom::dist(b.apply([0.3, -0.2, 0.5]), a.apply([0.3, -0.2, 0.5])) < 1e-12);
        // Parent translates by (0, 0, 5): the child's world map is parent ∘ child.
        let doc = json!({ "nodes": [ { "children": [1], "translation": [0.0, 0.0, 5.0] }, trs ] });
        let w = world_transforms(&doc).unwrap();
        assert!(geom::dist(w[1].apply([1.0, 0.0, 0.0]), [1.0, 2.0, 5.0]) < 1e-12);
        let inv = w[1].inverse().unwrap();
        assert!(geom::dist(inv.apply([1.0, 2.0, 5.0]), [1.0, 0.0, 0.0]) < 1e-12);
        assert!(
            local(&json!({ "scale": [0.0, 1.0, 1.0] }))
                .unwrap()
                .inverse()
                .is_none()
        );
    }

    #[test]
    fn a_malformed_transform_is_an_error_naming_its_node_and_field() {
        assert_eq!(
            local(&json!({ "matrix": [1.0, 0.0] })).unwrap_err(),
            "its `matrix` is not 16 numbers"
        );
        assert_eq!(
            local(&json!({ "rotation": [0.0, 0.0, "x", 1.0] })).unwrap_err(),
            "its `rotation` is not 4 numbers"
        );
        let doc = json!({ "nodes": [ {}, { "scale": 2.0 } ] });
        assert_eq!(
            world_transforms(&doc).unwrap_err(),
            "node 1: its `scale` is not 3 numbers"
        );
    }
}

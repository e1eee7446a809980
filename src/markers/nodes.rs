//! A marker map from glTF nodes: artists place empties at the markers in Blender and
//! export them with the head. A node named like a marker (a Blender duplicate suffix such
//! as `.001` is ignored) gives that marker's position: its origin, through every parent's
//! transform, brought into the space of the mesh's own node (the space the solve runs in).

use serde_json::Value;

use crate::geom::{self, M3, V3};

/// `x -> m x + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    pub m: M3,
    pub t: V3,
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        m: geom::IDENTITY,
        t: [0.0; 3],
    };

    pub fn apply(&self, p: V3) -> V3 {
        geom::add(geom::mat_vec(&self.m, p), self.t)
    }

    /// `self ∘ other` (other first).
    pub fn then_after(&self, other: &Affine) -> Affine {
        Affine {
            m: geom::mat_mul(&self.m, &other.m),
            t: self.apply(other.t),
        }
    }

    pub fn inverse(&self) -> Option<Affine> {
        let m = &self.m;
        let d = geom::det(m);
        if !(d.abs() > 1e-300) || !d.is_finite() {
            return None;
        }
        // Adjugate / determinant.
        let c = |r0: usize, r1: usize, c0: usize, c1: usize| {
            m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
        };
        let inv = [
            [c(1, 2, 1, 2) / d, -c(0, 2, 1, 2) / d, c(0, 1, 1, 2) / d],
            [-c(1, 2, 0, 2) / d, c(0, 2, 0, 2) / d, -c(0, 1, 0, 2) / d],
            [c(1, 2, 0, 1) / d, -c(0, 2, 0, 1) / d, c(0, 1, 0, 1) / d],
        ];
        let t = geom::scale(geom::mat_vec(&inv, self.t), -1.0);
        Some(Affine { m: inv, t })
    }
}

fn numbers<const N: usize>(v: &Value, key: &str, node: usize) -> Result<Option<[f64; N]>, String> {
    let Some(a) = v.get(key) else {
        return Ok(None);
    };
    let arr = a
        .as_array()
        .filter(|a| a.len() == N)
        .ok_or_else(|| format!("node {node}: `{key}` is not an array of {N} numbers"))?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(arr) {
        *o = x
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("node {node}: `{key}` has a non-number"))?;
    }
    Ok(Some(out))
}

/// A node's local transform (`matrix`, column-major, or translation · rotation · scale).
pub fn local_transform(node: &Value, index: usize) -> Result<Affine, String> {
    if let Some(m) = numbers::<16>(node, "matrix", index)? {
        return Ok(Affine {
            m: [[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]],
            t: [m[12], m[13], m[14]],
        });
    }
    let t = numbers::<3>(node, "translation", index)?.unwrap_or([0.0; 3]);
    let [x, y, z, w] = numbers::<4>(node, "rotation", index)?.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let n = (x * x + y * y + z * z + w * w).sqrt();
    if !(n > 0.0) {
        return Err(format!("node {index}: zero rotation quaternion"));
    }
    let (x, y, z, w) = (x / n, y / n, z / n, w / n);
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let s = numbers::<3>(node, "scale", index)?.unwrap_or([1.0; 3]);
    let m = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[i][j] * s[j]));
    Ok(Affine { m, t })
}

/// Every node's world transform (parents through `children`).
pub fn world_transforms(json: &Value) -> Result<Vec<Affine>, String> {
    let nodes = json
        .get("nodes")
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    let mut parent = vec![None; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in n
            .get("children")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let c = c
                .as_u64()
                .map(|c| c as usize)
                .filter(|&c| c < nodes.len())
                .ok_or_else(|| format!("node {i}: bad child index {c}"))?;
            if parent[c].is_some() {
                return Err(format!("node {c} has two parents"));
            }
            parent[c] = Some(i);
        }
    }
    let local: Vec<Affine> = nodes
        .iter()
        .enumerate()
        .map(|(i, n)| local_transform(n, i))
        .collect::<Result<_, _>>()?;
    let mut world = vec![None; nodes.len()];
    for i in 0..nodes.len() {
        // Walk up to the root (bounded: a cycle would exceed the node count).
        let mut chain = vec![i];
        while let Some(p) = parent[*chain.last().expect("non-empty")] {
            if chain.len() > nodes.len() {
                return Err(format!("node {i}: the node hierarchy has a cycle"));
            }
            chain.push(p);
        }
        let mut w = Affine::IDENTITY;
        for &k in chain.iter().rev() {
            w = w.then_after(&local[k]);
        }
        world[i] = Some(w);
    }
    Ok(world.into_iter().map(|w| w.expect("every node")).collect())
}

/// A node name without a Blender duplicate suffix (`Chin.001` → `Chin`).
pub fn base_name(name: &str) -> &str {
    match name.rsplit_once('.') {
        Some((b, n)) if n.len() == 3 && n.bytes().all(|c| c.is_ascii_digit()) => b,
        _ => name,
    }
}

/// Positions, in the space of node `mesh_node`, of the nodes named like one of `names`
/// (in the order of `names`; names without a node are left out). Two nodes for one name
/// are an error.
pub fn marker_positions(
    json: &Value,
    mesh_node: usize,
    names: &[&str],
) -> Result<Vec<(String, V3)>, String> {
    let world = world_transforms(json)?;
    let to_mesh = world
        .get(mesh_node)
        .ok_or_else(|| format!("node {mesh_node} does not exist"))?
        .inverse()
        .ok_or("the mesh's node has a singular transform (a zero scale)")?;
    let nodes = json
        .get("nodes")
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    let mut out: Vec<(String, V3, usize)> = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        let Some(name) = n.get("name").and_then(Value::as_str) else {
            continue;
        };
        let base = base_name(name);
        if i == mesh_node || !names.contains(&base) {
            continue;
        }
        if let Some((_, _, j)) = out.iter().find(|(m, _, _)| m == base) {
            return Err(format!(
                "marker `{base}` is given by two nodes ({j} and {i}); keep one"
            ));
        }
        let p = to_mesh.apply(world[i].apply([0.0; 3]));
        out.push((base.to_string(), p, i));
    }
    Ok(names
        .iter()
        .filter_map(|n| out.iter().find(|(m, _, _)| m == n))
        .map(|(m, p, _)| (m.clone(), *p))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn parented_scaled_rotated_nodes_compose() {
        // Parent: translate (1, 0, 0), rotate 90° about z, scale 2. Child at (1, 0, 0).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let doc = json!({ "nodes": [
            { "name": "Rig", "translation": [1.0, 0.0, 0.0], "rotation": [0.0, 0.0, s, s], "scale": [2.0, 2.0, 2.0], "children": [1] },
            { "name": "Chin.001", "translation": [1.0, 0.0, 0.0] },
            { "name": "Head", "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1] }
        ]});
        let w = world_transforms(&doc).unwrap();
        let p = w[1].apply([0.0; 3]);
        assert!(geom::dist(p, [1.0, 2.0, 0.0]) < 1e-12, "{p:?}");
        let m = marker_positions(&doc, 2, &["Chin"]).unwrap();
        assert_eq!(m[0].0, "Chin");
        assert!(geom::dist(m[0].1, [1.0, 2.0, -5.0]) < 1e-12);
        let inv = w[0].inverse().unwrap();
        assert!(geom::dist(inv.apply(w[0].apply([0.3, -2.0, 7.0])), [0.3, -2.0, 7.0]) < 1e-12);
    }
}

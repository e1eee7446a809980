//! A marker map from glTF nodes: artists place empties at the markers in Blender and
//! export them with the head. A node named like a marker (a Blender duplicate suffix such
//! as `.001` is ignored) gives that marker's position: its origin, through every parent's
//! transform ([`crate::io::mesh::transform`]), brought into the solve space (the first deform
//! primitive's mesh space, where the solve runs).

use serde_json::Value;

use crate::core::geom::V3;
use crate::io::mesh::transform::{self, Affine};

/// A node name without a Blender duplicate suffix (`Chin.001` → `Chin`).
pub fn base_name(name: &str) -> &str {
    match name.rsplit_once('.') {
        Some((b, n)) if n.len() == 3 && n.bytes().all(|c| c.is_ascii_digit()) => b,
        _ => name,
    }
}

/// Positions, in the space `scene_to_solve` maps the scene into, of the nodes named like
/// one of `names` (in the order of `names`; names without a node are left out). Nodes
/// with a mesh are not markers. Two nodes for one name are an error.
pub fn marker_positions(
    json: &Value,
    scene_to_solve: &Affine,
    names: &[&str],
) -> Result<Vec<(String, V3)>, String> {
    let world = transform::world_transforms(json)?;
    let nodes = json["nodes"].as_array().map_or(&[][..], Vec::as_slice);
    let mut out: Vec<(String, V3, usize)> = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        let Some(name) = n["name"].as_str() else {
            continue;
        };
        let base = base_name(name);
        if n.get("mesh").is_some() || !names.contains(&base) {
            continue;
        }
        if let Some((_, _, j)) = out.iter().find(|(m, _, _)| m == base) {
            return Err(format!(
                "marker `{base}` is given by two nodes ({j} and {i}); keep one"
            ));
        }
        let p = scene_to_solve.apply(world[i].apply([0.0; 3]));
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
    use crate::core::geom;
    use serde_json::json;

    #[test]
    fn parented_scaled_rotated_nodes_compose() {
        // Parent: translate (1, 0, 0), rotate 90° about z, scale 2. Child at (1, 0, 0).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let doc = json!({ "nodes": [
            { "name": "Rig", "translation": [1.0, 0.0, 0.0], "rotation": [0.0, 0.0, s, s], "scale": [2.0, 2.0, 2.0], "children": [1] },
            { "name": "Chin.001", "translation": [1.0, 0.0, 0.0] },
            { "name": "Head", "mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1] }
        ]});
        let head = transform::world_transforms(&doc).unwrap()[2]
            .inverse()
            .unwrap();
        let m = marker_positions(&doc, &head, &["Chin", "NoseHead"]).unwrap();
        assert_eq!(m.len(), 1);
        assert_eq!(m[0].0, "Chin");
        assert!(geom::dist(m[0].1, [1.0, 2.0, -5.0]) < 1e-12, "{:?}", m[0].1);
    }
}

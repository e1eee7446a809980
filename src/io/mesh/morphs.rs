//! The morph targets a loaded glTF already has, as motions of its welded mesh: what a
//! template face stored in one glTF file (a character with its ARKit shapes) gives.

use super::gltf_load::{Role, TargetAsset};
use crate::core::geom::V3;

/// The existing targets of the deform parts: their names (the mesh's
/// `extras.targetNames`, else `target_<i>`) and each one's POSITION deltas per welded vertex
/// of [`TargetAsset::mesh`], in solve space (metres). A welded vertex takes the motion of
/// its first copy.
pub fn existing_targets(asset: &TargetAsset) -> Result<(Vec<String>, Vec<Vec<V3>>), String> {
    let root: gltf::json::Root =
        serde_json::from_value(asset.json.clone()).map_err(|e| format!("bad glTF JSON: {e}"))?;
    let doc = gltf::Document::from_json(root).map_err(|e| format!("invalid glTF: {e:?}"))?;
    let deform: Vec<_> = asset
        .parts
        .iter()
        .filter(|p| p.role == Role::Deform)
        .collect();
    let first = deform.first().ok_or("no deformed primitive")?;
    let solve_to_scene = asset.solve_to_scene;
    let scene_to_solve = solve_to_scene
        .inverse()
        .ok_or("the deformed mesh's node has a zero scale")?;
    let n = asset.mesh.vertex_count();
    let mut count = None;
    let mut deltas: Vec<Vec<V3>> = Vec::new();
    let mut seen = vec![false; n];
    for part in &deform {
        let prim = doc
            .meshes()
            .nth(part.mesh)
            .and_then(|m| m.primitives().nth(part.primitive))
            .ok_or("a part's primitive is missing")?;
        let reader = prim.reader(|b| asset.buffers.get(b.index()).map(|v| v.as_slice()));
        let targets: Vec<Vec<[f32; 3]>> = reader
            .read_morph_targets()
            .map(|(p, _, _)| p.map(|it| it.collect()).unwrap_or_default())
            .collect();
        match count {
            None => {
                count = Some(targets.len());
                deltas = vec![vec![[0.0; 3]; n]; targets.len()];
            }
            Some(c) if c != targets.len() => {
                return Err(format!(
                    "{} has {} morph targets and {} has {c}: the deformed primitives must have the same targets",
                    part.label,
                    targets.len(),
                    first.label
                ));
            }
            Some(_) => {}
        }
        let to_solve = |v: V3| {
            if part.to_scene == solve_to_scene {
                v
            } else {
                scene_to_solve.apply_vector(part.to_scene.apply_vector(v))
            }
        };
        for (t, d) in targets.iter().enumerate() {
            if !d.is_empty() && d.len() != part.vertex_count {
                return Err(format!(
                    "{}: morph target {t} has {} POSITION deltas for {} vertices",
                    part.label,
                    d.len(),
                    part.vertex_count
                ));
            }
        }
        for (r, &w) in part.render_to_weld.iter().enumerate() {
            if w == u32::MAX || seen[w as usize] {
                continue;
            }
            seen[w as usize] = true;
            for (t, d) in targets.iter().enumerate() {
                if let Some(x) = d.get(r) {
                    let v = to_solve(x.map(f64::from));
                    if v.iter().any(|c| !c.is_finite()) {
                        return Err(format!(
                            "{}: morph target {t} has a non-finite delta at vertex {r}",
                            part.label
                        ));
                    }
                    deltas[t][w as usize] = v;
                }
            }
        }
    }
    let count = count.unwrap_or(0);
    let mesh = doc.meshes().nth(first.mesh).ok_or("the mesh is missing")?;
    let given: Vec<String> = asset.json["meshes"][mesh.index()]["extras"]["targetNames"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|v| v.as_str().unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default();
    Ok((named(&given, count), deltas))
}

/// The names of the morph targets of a glTF file's mesh, read from its JSON alone: the
/// mesh node `node` instances, else the one mesh that has morph targets.
pub fn target_names(path: &std::path::Path, node: Option<&str>) -> Result<Vec<String>, String> {
    let bytes =
        crate::core::read::read(path, crate::core::read::MESH).map_err(|e| e.to_string())?;
    let gltf =
        super::gltf_guard::parse(&bytes).map_err(|e| format!("not a valid glTF 2.0 file: {e}"))?;
    let root = gltf.document.as_json();
    let with_targets = |m: &gltf::json::Mesh| {
        m.primitives
            .iter()
            .any(|p| p.targets.as_ref().is_some_and(|t| !t.is_empty()))
    };
    let mesh = match node {
        Some(name) => {
            let n = root
                .nodes
                .iter()
                .find(|n| n.name.as_deref() == Some(name))
                .ok_or_else(|| format!("no node named `{name}`"))?;
            let m = n.mesh.ok_or_else(|| format!("node `{name}` has no mesh"))?;
            root.meshes
                .get(m.value())
                .ok_or_else(|| format!("node `{name}`'s mesh is missing"))?
        }
        None => {
            let found: Vec<&gltf::json::Mesh> =
                root.meshes.iter().filter(|m| with_targets(m)).collect();
            match found.as_slice() {
                [m] => *m,
                [] => return Err(
                    "no mesh with morph targets: a glTF template's shapes are its morph targets"
                        .into(),
                ),
                _ => {
                    return Err(format!(
                        "{} meshes have morph targets: give the template's `node`",
                        found.len()
                    ));
                }
            }
        }
    };
    let count = mesh
        .primitives
        .first()
        .and_then(|p| p.targets.as_ref())
        .map_or(0, Vec::len);
    if count == 0 {
        return Err("the template's mesh has no morph targets".into());
    }
    let given: Vec<String> = mesh
        .extras
        .as_ref()
        .and_then(|e| serde_json::from_str::<serde_json::Value>(e.get()).ok())
        .and_then(|v| {
            v["targetNames"].as_array().map(|a| {
                a.iter()
                    .map(|x| x.as_str().unwrap_or("").to_string())
                    .collect()
            })
        })
        .unwrap_or_default();
    Ok(named(&given, count))
}

/// `count` target names: the given ones, `target_<i>` where none (or an empty one) is given.
fn named(given: &[String], count: usize) -> Vec<String> {
    (0..count)
        .map(|t| {
            given
                .get(t)
                .filter(|n| !n.is_empty())
                .cloned()
                .unwrap_or_else(|| format!("target_{t}"))
        })
        .collect()
}

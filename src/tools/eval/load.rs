//! Reading an eval's inputs: the neutral OBJ, the shapes, the marker map. The only file
//! reads of the eval besides the placement inputs.

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;

use super::compute::Expression;
use super::recipe::EvalPlan;
use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::io::mesh::{TargetMesh, obj, weld_exact};
use crate::retarget::{self, FeaturePoint};

/// The source face of an eval, in metres.
#[derive(Debug, Clone)]
pub struct Source {
    pub mesh: TargetMesh,
    /// Vertex count of the OBJ (before welding).
    pub obj_vertices: usize,
    pub markers: Vec<FeaturePoint>,
    pub expressions: Vec<Expression>,
    /// The 68 Multi-PIE landmarks on the neutral (metres), when the recipe has a
    /// `correspondence` section.
    pub multipie: Option<Vec<V3>>,
}

/// The `multipie68_landmarks` of a landmarks.json: 0-based vertex ids.
pub fn multipie_ids(path: &Path) -> Result<Vec<u32>> {
    let text = crate::core::read::read_string(path, crate::core::read::TEXT)
        .map_err(|e| Error::io(path, e))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::RecipeKey {
        path: path.into(),
        key: "(file)".into(),
        message: format!("not JSON: {e}"),
    })?;
    json["multipie68_landmarks"]
        .as_array()
        .and_then(|a| a.iter().map(|v| v.as_u64().map(|x| x as u32)).collect())
        .ok_or_else(|| Error::RecipeKey {
            path: path.into(),
            key: "multipie68_landmarks".into(),
            message: "expected a list of 68 vertex indices".into(),
        })
}

/// The 68 landmark vertices' welded positions.
fn multipie_positions(path: &Path, mesh: &TargetMesh) -> Result<Vec<V3>> {
    let ids = multipie_ids(path)?;
    if ids.len() != 68 {
        return Err(Error::RecipeKey {
            path: path.into(),
            key: "multipie68_landmarks".into(),
            message: format!("expected 68 vertex indices, got {}", ids.len()),
        });
    }
    ids.iter()
        .enumerate()
        .map(|(k, &v)| {
            mesh.vertex_to_weld
                .get(v as usize)
                .filter(|&&w| w != u32::MAX)
                .map(|&w| mesh.positions[w as usize])
                .ok_or_else(|| Error::RecipeKey {
                    path: path.into(),
                    key: format!("multipie68_landmarks[{k}]"),
                    message: format!(
                        "vertex {v} is not a vertex of the neutral ({} vertices)",
                        mesh.vertex_to_weld.len()
                    ),
                })
        })
        .collect()
}

fn read_obj(path: &Path) -> Result<obj::ObjData> {
    let bytes =
        crate::core::read::read(path, crate::core::read::MESH).map_err(|e| Error::io(path, e))?;
    obj::parse(&String::from_utf8_lossy(&bytes)).map_err(|e| Error::Mesh {
        path: path.to_path_buf(),
        line: Some(e.line),
        message: e.message,
    })
}

/// An OBJ as a welded [`TargetMesh`] scaled by `to_m`; triangles in file order (after fan
/// triangulation), so a marker map's `triangle:` means the same triangle.
pub fn obj_mesh(path: &Path, to_m: f64) -> Result<TargetMesh> {
    let data = read_obj(path)?;
    mesh_from_obj(&data, path, to_m)
}

fn mesh_from_obj(data: &obj::ObjData, path: &Path, to_m: f64) -> Result<TargetMesh> {
    if data.triangles.is_empty() {
        return Err(Error::Mesh {
            path: path.to_path_buf(),
            line: None,
            message: "the OBJ has no faces".into(),
        });
    }
    let scaled: Vec<V3> = data
        .positions
        .iter()
        .map(|&p| geom::scale(p, to_m))
        .collect();
    let (positions, map) = weld_exact(&scaled);
    let triangles = data
        .triangles
        .iter()
        .map(|t| t.map(|c| map[c.v as usize]))
        .collect();
    Ok(TargetMesh {
        name: path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("mesh")
            .to_string(),
        positions,
        triangles,
        vertex_to_weld: map.clone(),
        render_to_weld: map,
    })
}

/// Loads everything an eval needs: the neutral, each shape's displacement (shape −
/// neutral, per welded vertex), the composed expressions and the marker map.
pub fn load(plan: &EvalPlan) -> Result<Source> {
    let to_m = plan.units.to_m();
    let neutral = read_obj(&plan.neutral)?;
    let mesh = mesh_from_obj(&neutral, &plan.neutral, to_m)?;
    let nv = neutral.positions.len();

    // Welded vertex → its first OBJ vertex.
    let mut first = vec![u32::MAX; mesh.vertex_count()];
    for (i, &w) in mesh.vertex_to_weld.iter().enumerate() {
        if first[w as usize] == u32::MAX {
            first[w as usize] = i as u32;
        }
    }
    let files: Vec<(&String, &std::path::PathBuf)> = plan.shape_files.iter().collect();
    let deltas: Vec<(String, Vec<V3>)> = files
        .par_iter()
        .map(|(name, path)| -> Result<(String, Vec<V3>)> {
            let shape = read_obj(path)?;
            if shape.positions.len() != nv {
                return Err(Error::Mesh {
                    path: path.to_path_buf(),
                    line: None,
                    message: format!(
                        "shape `{name}` has {} vertices, the neutral {} has {nv}: shapes must share the neutral's vertex order",
                        shape.positions.len(),
                        plan.neutral.display()
                    ),
                });
            }
            let d = first
                .iter()
                .map(|&i| {
                    let i = i as usize;
                    geom::scale(geom::sub(shape.positions[i], neutral.positions[i]), to_m)
                })
                .collect();
            Ok(((*name).clone(), d))
        })
        .collect::<Result<_>>()?;
    let deltas: BTreeMap<String, Vec<V3>> = deltas.into_iter().collect();

    let expressions = plan
        .expressions
        .iter()
        .map(|e| {
            let mut u = vec![[0.0; 3]; mesh.vertex_count()];
            for (s, w) in &e.shapes {
                let d = &deltas[s];
                for (ui, di) in u.iter_mut().zip(d) {
                    *ui = geom::add(*ui, geom::scale(*di, *w));
                }
            }
            Expression {
                name: e.name.clone(),
                kind: e.kind,
                facs: e.facs.clone(),
                shapes: e.shapes.clone(),
                displacement: u,
            }
        })
        .collect();

    let markers = markers(plan, &mesh)?;
    let multipie = match &plan.correspondence {
        Some(c) => Some(multipie_positions(&c.landmark_file, &mesh)?),
        None => None,
    };
    Ok(Source {
        mesh,
        obj_vertices: nv,
        markers,
        expressions,
        multipie,
    })
}

/// The marker map resolved on the neutral. `point:` entries are in the OBJ's units.
pub fn markers(plan: &EvalPlan, mesh: &TargetMesh) -> Result<Vec<FeaturePoint>> {
    let path = &plan.markers;
    let text = crate::core::read::read_string(path, crate::core::read::TEXT).map_err(|e| {
        Error::RecipeKey {
            path: plan.recipe_path.clone(),
            key: "source.markers".into(),
            message: format!(
                "cannot read the marker map {}: {e}{}",
                path.display(),
                if plan.placement.is_some() {
                    " (write it with `facebake eval --place-markers`)"
                } else {
                    ""
                }
            ),
        }
    })?;
    let map = crate::pipeline::recipe::parse_marker_map(&text, path)?;
    let to_m = plan.units.to_m();
    let specs: Vec<(String, crate::pipeline::recipe::MarkerSpec)> = map
        .into_iter()
        .map(|(k, mut v)| {
            v.point = v.point.map(|p| geom::scale(p, to_m));
            (k, v)
        })
        .collect();
    if specs.is_empty() {
        return Err(Error::RecipeKey {
            path: path.clone(),
            key: "markers".into(),
            message: "the marker map is empty".into(),
        });
    }
    retarget::resolve_markers(mesh, &specs).map_err(|bad| {
        let (marker, message) = bad[0].clone();
        let more = if bad.len() > 1 {
            let names: Vec<&str> = bad[1..].iter().map(|b| b.0.as_str()).collect();
            format!("; {} more bad markers: {}", bad.len() - 1, names.join(", "))
        } else {
            String::new()
        };
        Error::Marker {
            character: plan.name.clone(),
            marker,
            message: format!("{message} (map in {}){more}", path.display()),
        }
    })
}

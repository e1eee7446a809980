//! A template set's shapes sampled at the template's points: each target becomes a
//! two-frame marker clip (the neutral, then the shape; metres, the template's axes), so it
//! is aligned, retargeted and solved as a capture's clip is.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::core::read;
use crate::io::mesh::{TargetMesh, gltf_load, morphs, obj};
use crate::io::mocap::{MarkerClip, Units};
use crate::pipeline::recipe::template::{ShapeRef, TemplateClip, TemplatePlan};
use crate::retarget::{self, FeaturePoint, correspond};

/// A template's neutral, loaded once for all its shapes.
pub(super) struct Loaded {
    /// The neutral, welded, metres (`vertex_to_weld`: the welded vertex of each `v` line).
    mesh: TargetMesh,
    points: Vec<FeaturePoint>,
    /// A glTF neutral's morph targets: deltas per welded vertex, metres.
    targets: Vec<Vec<V3>>,
    /// Correspondence points sampled so far, by count (`template.points`).
    dense: BTreeMap<usize, Vec<FeaturePoint>>,
}

/// Templates loaded, by neutral file.
pub(super) type Templates = BTreeMap<PathBuf, Loaded>;

/// Loads the neutral of `t` and places its points on it; `hashes` gets the files read.
pub(super) fn load(t: &TemplatePlan, hashes: &mut BTreeMap<PathBuf, String>) -> Result<Loaded> {
    let select = gltf_load::MeshSelect {
        node: t.node.clone(),
        ..Default::default()
    };
    let bytes = gltf_load::read_mesh_file(&t.neutral)?;
    hashes
        .entry(t.neutral.clone())
        .or_insert_with(|| crate::core::hash::hash_bytes(&bytes));
    let asset = gltf_load::load_bytes(&t.neutral, bytes, &select, t.units_to_m)?;
    let targets = if crate::io::mesh::is_obj(&t.neutral) {
        Vec::new()
    } else {
        morphs::existing_targets(&asset)
            .map_err(|message| Error::Mesh {
                path: t.neutral.clone(),
                line: None,
                message,
            })?
            .1
    };
    let points = retarget::resolve_markers(&asset.mesh, &t.markers).map_err(|bad| {
        Error::from_many(
            bad.into_iter()
                .map(|(marker, message)| Error::Mesh {
                    path: t.neutral.clone(),
                    line: None,
                    message: format!(
                        "template point `{marker}`: {message} (map in {})",
                        t.markers_from.display()
                    ),
                })
                .collect(),
        )
    })?;
    Ok(Loaded {
        points,
        targets,
        mesh: asset.mesh,
        dense: BTreeMap::new(),
    })
}

/// Samples the template's `template.points` correspondence points once (on its outer
/// surface as the map's points frame the face); nothing without `points`.
pub(super) fn densify(t: &TemplatePlan, loaded: &mut Loaded) -> Result<()> {
    let Some(n) = t.points else {
        return Ok(());
    };
    if loaded.dense.contains_key(&n) {
        return Ok(());
    }
    let landmarks = retarget::named_positions(&loaded.points);
    let (points, _) =
        correspond::template_points(&loaded.mesh, &landmarks, None, n).map_err(|message| {
            Error::Mesh {
                path: t.neutral.clone(),
                line: None,
                message: format!("template.points: {message}"),
            }
        })?;
    loaded.dense.insert(n, points);
    Ok(())
}

/// The clip of one target: its points at rest and with every shape's motion added.
pub(super) fn sample(
    clip: &TemplateClip,
    loaded: &Loaded,
    hashes: &mut BTreeMap<PathBuf, String>,
) -> Result<MarkerClip> {
    let t = &clip.template;
    let dense = t.points.map_or(&[][..], |n| &loaded.dense[&n][..]);
    let points: Vec<&FeaturePoint> = loaded.points.iter().chain(dense).collect();
    let rest: Vec<V3> = points.iter().map(|p| p.position).collect();
    let mut moved = rest.clone();
    for shape in &clip.shapes {
        let motion = match shape {
            ShapeRef::File(path) => &shape_motion(path, t, loaded, hashes)?,
            ShapeRef::Target(i) => &loaded.targets[*i],
        };
        for (m, p) in moved.iter_mut().zip(&points) {
            let at: V3 = p.stencil.iter().fold([0.0; 3], |acc, &(v, c)| {
                geom::add(acc, geom::scale(motion[v as usize], c))
            });
            *m = geom::add(*m, at);
        }
    }
    let mut positions = rest;
    positions.extend(moved);
    Ok(MarkerClip {
        names: points.iter().map(|p| p.marker.clone()).collect(),
        rate_hz: 1.0,
        units: Some(Units::M),
        present: vec![true; positions.len()],
        positions,
        warnings: Vec::new(),
    })
}

/// A shape's motion from the neutral per welded vertex, metres.
fn shape_motion(
    path: &Path,
    t: &TemplatePlan,
    loaded: &Loaded,
    hashes: &mut BTreeMap<PathBuf, String>,
) -> Result<Vec<V3>> {
    let bytes = read::read(path, read::MESH).map_err(|e| Error::io(path, e))?;
    hashes
        .entry(path.to_path_buf())
        .or_insert_with(|| crate::core::hash::hash_bytes(&bytes));
    let data = obj::parse(&String::from_utf8_lossy(&bytes)).map_err(|e| Error::Mesh {
        path: path.to_path_buf(),
        line: Some(e.line),
        message: e.message,
    })?;
    if data.positions.len() != loaded.mesh.vertex_to_weld.len() {
        return Err(Error::Mesh {
            path: path.to_path_buf(),
            line: None,
            message: format!(
                "the shape has {} vertices and the template's neutral {} has {}: a shape must be on the neutral's topology (the same `v` lines)",
                data.positions.len(),
                t.neutral.display(),
                loaded.mesh.vertex_to_weld.len()
            ),
        });
    }
    let n = loaded.mesh.positions.len();
    let mut motion = vec![[0.0; 3]; n];
    // Copies welded at rest take the first copy's motion (a template's copies move as one).
    let mut seen = vec![false; n];
    for (p, &w) in data.positions.iter().zip(&loaded.mesh.vertex_to_weld) {
        let w = w as usize;
        if !seen[w] {
            seen[w] = true;
            motion[w] = geom::sub(geom::scale(*p, t.units_to_m), loaded.mesh.positions[w]);
        }
    }
    Ok(motion)
}

//! A character's inputs made ready for the solve: the target loaded and its markers
//! mapped, the clips cleaned, aligned and brought into target space.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

use crate::clean::{self, CleanOptions};
use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::io::mesh::gltf_load;
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
use crate::pipeline::recipe::{MarkerSpace, MarkerSpec, MeshUnits, Method, Normalize};
use crate::pipeline::report::{CharacterReport, ClipReport, PartReport};
use crate::retarget::correspond;
use crate::retarget::head;
use crate::retarget::normalize;
use crate::retarget::{self, AlignReport};

use super::read::{ClipFiles, display, file_key};

/// A clip cleaned and mapped into target space.
pub(super) struct PreparedClip {
    pub(super) index: usize,
    pub(super) first: usize,
    /// File row of each frame (`drop` can leave holes).
    pub(super) rows: Vec<usize>,
    /// Index of the apex in `disp`.
    pub(super) apex: usize,
    pub(super) rate: f64,
    /// Feature point displacements: #T × #M, target space.
    pub(super) disp: Vec<Vec<V3>>,
    /// Head pose per frame, target mesh space (empty without stabilization).
    pub(super) head: Vec<geom::Similarity>,
    pub(super) report: ClipReport,
}

/// A character with its target loaded, markers mapped and clips prepared.
pub(super) struct Prepared {
    pub(super) features: Vec<retarget::FeaturePoint>,
    pub(super) clips: Vec<PreparedClip>,
    pub(super) report: CharacterReport,
}

/// A character's target, loaded, with its markers mapped.
pub(super) struct Target {
    pub(super) asset: gltf_load::TargetAsset,
    pub(super) features: Vec<retarget::FeaturePoint>,
    /// The feature points in the scene (metres), where the capture is aligned.
    pub(super) scene_points: Vec<V3>,
    /// Scene → solve space (the inverse of the asset's `solve_to_scene`).
    pub(super) scene_to_solve: crate::io::mesh::transform::Affine,
    pub(super) report: CharacterReport,
    /// Where in `report.warnings` the warning about the markers' span in the scene goes,
    /// if it is due: it is written once the clips are aligned (it suggests a unit from
    /// their scale).
    pub(super) span_warning_at: usize,
}

/// How far a face's markers spread in the scene, bounding-box diagonal, metres (0.13 m on
/// the demo head, 0.22-0.23 m on ICT FaceKit and MediaPipe's canonical face). Outside it
/// the scene is not in metres (an OBJ in mm or cm read as metres, a glTF authored in cm
/// without a node scale), and every length given in mm means something else than it says.
pub(super) const FACE_MARKER_SPAN_M: std::ops::RangeInclusive<f64> = 0.03..=1.0;

/// The warning for markers that span `span` metres in the scene, if no face is that size.
/// `obj`: the mesh is an OBJ, read at `units_to_m` metres per file unit. `scale`: the
/// median of the clips' alignment scales (scene metres per metre of the performer's face),
/// when a clip was aligned; it says which unit would make the target's face the
/// performer's size.
pub(super) fn scene_size_warning(
    span: f64,
    obj: bool,
    units_to_m: f64,
    scale: Option<f64>,
) -> Option<String> {
    if span == 0.0 || FACE_MARKER_SPAN_M.contains(&span) {
        return None;
    }
    let scale = scale.filter(|s| s.is_finite() && *s > 0.0);
    let fix = if obj {
        match scale.map(|s| MeshUnits::fitting(units_to_m / s)) {
            Some(u @ MeshUnits::Named(_)) => format!(
                "set the mesh's `units` (`units: {u}` makes its face about the performer's size)"
            ),
            Some(u @ MeshUnits::PerUnit(_)) => format!(
                "set the mesh's `units` (`units: {u}`, metres per unit, makes its face the performer's size)"
            ),
            None => "set the mesh's `units`".into(),
        }
    } else {
        let size = scale.map_or(String::new(), |s| {
            format!(
                " (its face is {}× the performer's)",
                crate::core::text::significant(s, 3)
            )
        });
        format!("glTF is in metres: check the mesh's node scale{size}")
    };
    Some(format!(
        "the markers span {span:.3} m in the scene, not the {}-{} m of a face: every length in mm (the report's, zero_below_mm, key_tolerance_mm, basis_tolerance_mm) is taken at that scale; {fix}",
        FACE_MARKER_SPAN_M.start(),
        FACE_MARKER_SPAN_M.end()
    ))
}

/// `ch`'s clips cleaned and placed on its loaded `target`.
pub(super) fn prepare(
    plan: &Plan,
    ch: &CharacterPlan,
    files: &ClipFiles,
    mut target: Target,
) -> Result<Prepared> {
    let cleaned = clean_clips(plan, ch, files);
    let clips = place_clips(plan, ch, files, &mut target, cleaned)?;
    Ok(Prepared {
        features: target.features,
        clips,
        report: target.report,
    })
}

pub(super) fn load_target(plan: &Plan, ch: &CharacterPlan) -> Result<Target> {
    let t0 = Instant::now();
    let asset = gltf_load::load(&ch.mesh_path, &ch.select, ch.units_to_m)?;
    let mesh = &asset.mesh;
    let mut report = CharacterReport {
        name: ch.name.clone(),
        mesh: display(&ch.mesh_path),
        vertices: asset.render_vertices,
        mesh_check: Some(asset.check.clone()),
        parts: asset
            .parts
            .iter()
            .map(|p| PartReport {
                part: p.label.clone(),
                role: p.role.name().into(),
                vertices: p.vertex_count,
                markers: match &p.role {
                    gltf_load::Role::Rigid(m) => m.clone(),
                    _ => Vec::new(),
                },
                marker_rms_mm_max: None,
            })
            .collect(),
        welded_vertices: mesh.vertex_count(),
        triangles: mesh.triangles.len(),
        method: format!("{:?}", plan.solve.method).to_lowercase(),
        weights: (plan.solve.method == Method::Laplacian)
            .then(|| plan.solve.weights.as_str().to_string()),
        ..Default::default()
    };

    let mut sets_told = BTreeSet::new();
    for &ci in &ch.clips {
        let cp = &plan.clips[ci];
        if let Some(tc) = &cp.template
            && sets_told.insert(&cp.set)
        {
            for w in &tc.template.warnings {
                report
                    .warnings
                    .push(format!("expression set `{}`: {w}", cp.set));
            }
        }
    }

    // Marker map on the target, in solve space (scene points brought into it).
    let scene_to_solve = asset
        .solve_to_scene
        .inverse()
        .expect("the loader checked that the solve space is invertible");
    let specs: Vec<(String, MarkerSpec)> = match ch.marker_space {
        MarkerSpace::Mesh => ch.markers.clone(),
        MarkerSpace::Scene => ch
            .markers
            .iter()
            .map(|(n, m)| {
                let mut m = m.clone();
                m.point = m.point.map(|p| scene_to_solve.apply(p));
                (n.clone(), m)
            })
            .collect(),
    };
    let features = retarget::resolve_markers(mesh, &specs).map_err(|bad| {
        Error::from_many(
            bad.into_iter()
                .map(|(marker, message)| Error::Marker {
                    character: ch.name.clone(),
                    marker,
                    message: format!("{message} (map in {})", ch.markers_from.display()),
                })
                .collect(),
        )
    })?;
    let diag = mesh.bbox_diagonal();
    for f in &features {
        if let Some(d) = f.projected_from
            && d > 0.02 * diag
        {
            // (reported in mesh units of the solve space)
            report.warnings.push(format!(
                "marker `{}`: its point was {:.1} mm from the surface before projection",
                f.marker,
                d * 1e3
            ));
        }
    }
    report.constraints = features.len();
    // The capture is aligned to the feature points in the scene (where a face has its real
    // proportions, whatever the node transforms), and its motion brought into solve space.
    let target_points: Vec<V3> = features
        .iter()
        .map(|f| asset.solve_to_scene.apply(f.position))
        .collect();
    let span_warning_at = report.warnings.len();
    report.load_s = t0.elapsed().as_secs_f64();

    Ok(Target {
        asset,
        features,
        scene_points: target_points,
        scene_to_solve,
        report,
        span_warning_at,
    })
}

/// A clip cleaned, or its problems.
pub(super) type CleanedClip = std::result::Result<clean::CleanClip, Vec<Error>>;

/// The names a clip is cleaned for: the mapped markers (recipe order), then its stable
/// markers not among them.
pub(super) fn wanted_markers(ch: &CharacterPlan, stable: &[String]) -> Vec<String> {
    let mut wanted: Vec<String> = ch.markers.iter().map(|(n, _)| n.clone()).collect();
    for s in stable {
        if !wanted.contains(s) {
            wanted.push(s.clone());
        }
    }
    wanted
}

/// Each clip of `ch` cleaned (gaps, spikes, smoothing, head stabilization), or its
/// problems: the mapped or stable markers its file lacks, or why cleaning failed. Needs
/// only the marker names, not the target.
///
/// A marker a file lacks is one problem however many clips read that file: it is given
/// with the file's first clip (naming them all; a stable marker once per expression set),
/// and the file's other clips fail without repeating it.
pub(super) fn clean_clips(plan: &Plan, ch: &CharacterPlan, files: &ClipFiles) -> Vec<CleanedClip> {
    let (mut files_reported, mut sets_reported) = (BTreeSet::new(), BTreeSet::new());
    ch.clips
        .iter()
        .map(|&ci| {
            let cp = &plan.clips[ci];
            let key = file_key(cp);
            let source = &files[&key];
            if let Some(tc) = &cp.template {
                // Told once per set, with its first target.
                let first = ch
                    .clips
                    .iter()
                    .find(|&&cj| plan.clips[cj].set_key == cp.set_key)
                    == Some(&ci);
                if let Some(e) = template_points_differ(ch, tc, &source.names) {
                    return Err(if first { vec![e] } else { Vec::new() });
                }
            }
            let mapped: Vec<&String> = ch
                .markers
                .iter()
                .map(|(n, _)| n)
                .filter(|n| source.marker_index(n).is_none())
                .collect();
            let stable: Vec<&String> = cp
                .stable_markers
                .iter()
                .filter(|n| source.marker_index(n).is_none())
                .collect();
            if !mapped.is_empty() || !stable.is_empty() {
                let mapped = if files_reported.insert(key.clone()) {
                    mapped
                } else {
                    Vec::new()
                };
                let stable = if sets_reported.insert((key.clone(), cp.set_key.clone())) {
                    stable
                } else {
                    Vec::new()
                };
                return Err(missing_markers(
                    plan,
                    ch,
                    cp,
                    &source.names,
                    &mapped,
                    &stable,
                ));
            }
            let mut wanted = wanted_markers(ch, &cp.stable_markers);
            if cp
                .template
                .as_ref()
                .is_some_and(|t| t.template.points.is_some())
            {
                // The correspondence points, in sampling order, as the target has them.
                wanted.extend(
                    source
                        .names
                        .iter()
                        .filter(|n| correspond::is_point_name(n))
                        .cloned(),
                );
            }
            let opts = CleanOptions {
                markers: &wanted,
                stable_markers: &cp.stable_markers,
                frames: cp.frames,
                neutral: cp.neutral,
                gaps: cp.gaps,
                smoothing: cp.smoothing,
                units: cp.units,
                up_axis: cp.up_axis,
            };
            clean::clean(source, &opts).map_err(|e| vec![clean_error(cp, e)])
        })
        .collect()
}

/// The error when the points of a template and a character's map are not the same names:
/// a template point the character lacks would drop that part of every shape's motion.
fn template_points_differ(
    ch: &CharacterPlan,
    tc: &crate::pipeline::recipe::template::TemplateClip,
    template_points: &[String],
) -> Option<Error> {
    let mapped: BTreeSet<&str> = ch.markers.iter().map(|(n, _)| n.as_str()).collect();
    let dense = tc.template.points.is_some();
    let points: BTreeSet<&str> = template_points
        .iter()
        .map(String::as_str)
        .filter(|n| !(dense && correspond::is_point_name(n)))
        .collect();
    let lacks: Vec<&str> = points.difference(&mapped).copied().collect();
    let extra: Vec<&str> = mapped.difference(&points).copied().collect();
    if lacks.is_empty() && extra.is_empty() {
        return None;
    }
    let mut parts = Vec::new();
    if !lacks.is_empty() {
        parts.push(format!(
            "the map {} lacks the template's {}",
            ch.markers_from.display(),
            lacks.join(", ")
        ));
    }
    if !extra.is_empty() {
        parts.push(format!(
            "the template's map {} lacks {}",
            tc.template.markers_from.display(),
            extra.join(", ")
        ));
    }
    Some(Error::Marker {
        character: ch.name.clone(),
        marker: lacks.first().or(extra.first()).unwrap_or(&"").to_string(),
        message: format!(
            "a template set needs the same points on the template and the character: {}",
            parts.join("; ")
        ),
    })
}

/// The errors for `mapped` and `stable` markers that the file of clip `cp` (whose markers
/// are `names`) lacks, naming every clip of `ch` that reads it and the nearest name.
pub(super) fn missing_markers(
    plan: &Plan,
    ch: &CharacterPlan,
    cp: &crate::pipeline::recipe::plan::ClipPlan,
    names: &[String],
    mapped: &[&String],
    stable: &[&String],
) -> Vec<Error> {
    let readers: Vec<&str> = ch
        .clips
        .iter()
        .map(|&cj| &plan.clips[cj])
        .filter(|c| file_key(c) == file_key(cp))
        .map(|c| c.name.as_str())
        .collect();
    let file = format!("{} (clips {})", cp.file.display(), readers.join(", "));
    let near = |name: &str| crate::core::text::did_you_mean(name, names);
    let mapped = mapped.iter().map(|&name| Error::Marker {
        character: ch.name.clone(),
        marker: name.clone(),
        message: format!(
            "mapped in {} but not in {file}{}",
            ch.markers_from.display(),
            near(name)
        ),
    });
    let stable = stable.iter().map(|&name| Error::RecipeKey {
        path: plan.recipe_path.clone(),
        key: format!("{}.stable_markers", cp.set_key),
        message: format!("marker `{name}` is not in {file}{}", near(name)),
    });
    mapped.chain(stable).collect()
}

/// A clip that could not be cleaned or aligned: the stage's error with the clip's file and
/// recipe key.
pub(super) fn clean_error(
    cp: &crate::pipeline::recipe::plan::ClipPlan,
    e: impl Into<crate::core::error::StageError>,
) -> Error {
    Error::Clean {
        clip: cp.name.clone(),
        file: cp.file.clone(),
        key: cp.key.clone(),
        source: e.into(),
    }
}

/// The cleaned clips aligned to the target and turned into feature point displacements
/// in solve space. Problems are collected clip by clip, in clip order.
pub(super) fn place_clips(
    plan: &Plan,
    ch: &CharacterPlan,
    files: &ClipFiles,
    target: &mut Target,
    cleaned: Vec<CleanedClip>,
) -> Result<Vec<PreparedClip>> {
    let asset = &target.asset;
    let target_points = &target.scene_points;
    let feature_names: Vec<String> = target.features.iter().map(|f| f.marker.clone()).collect();
    let scene_to_solve = &target.scene_to_solve;
    let report = &mut target.report;
    let mut clips = Vec::new();
    let mut scales = Vec::new();
    let mut problems = Vec::new();
    // A file read by several clips is reported once; mirrored clips in one warning.
    let mut files_warned = BTreeSet::new();
    let mut mirrored: Vec<(&str, AlignReport)> = Vec::new();
    for (&ci, cleaned) in ch.clips.iter().zip(cleaned) {
        let cp = &plan.clips[ci];
        let source = &files[&file_key(cp)];
        let cleaned = match cleaned {
            Ok(c) => c,
            Err(e) => {
                problems.extend(e);
                continue;
            }
        };
        // Each feature point's marker in the clip (the same order, but for a template's
        // correspondence points, of which the target may keep fewer).
        let index: BTreeMap<&str, usize> = cleaned
            .names
            .iter()
            .enumerate()
            .map(|(k, n)| (n.as_str(), k))
            .collect();
        let order: Vec<usize> = feature_names.iter().map(|n| index[n.as_str()]).collect();
        let neutral: Vec<V3> = order.iter().map(|&k| cleaned.neutral[k]).collect();
        let (xf, align) = match retarget::align(&neutral, target_points, plan.solve.align) {
            Ok(a) => a,
            Err(e) => {
                problems.push(clean_error(cp, e));
                continue;
            }
        };
        if align.looks_mirrored() {
            mirrored.push((&cp.name, align.clone()));
        }
        scales.push(align.scale);
        let fapu = match plan.solve.normalize {
            Normalize::Global => None,
            Normalize::Fapu => {
                let aligned: Vec<V3> = neutral.iter().map(|&p| xf.apply(p)).collect();
                match normalize::region_scales(&feature_names, &aligned, target_points) {
                    Ok(rs) => {
                        if !rs.report.clamped.is_empty() {
                            report.warnings.push(format!(
                                "clip `{}`: FAPU ratios clamped to {:?}: {}",
                                cp.name,
                                normalize::RATIO_RANGE,
                                rs.report.clamped.join(", ")
                            ));
                        }
                        Some(rs)
                    }
                    Err(e) => {
                        problems.push(clean_error(cp, e));
                        continue;
                    }
                }
            }
        };
        let mut disp = retarget::displacements(
            &cleaned,
            &order,
            &xf,
            fapu.as_ref().map(|r| r.matrices.as_slice()),
        );
        let max_motion = disp
            .iter()
            .flatten()
            .map(|&d| geom::norm(d))
            .fold(0.0, f64::max);
        if !asset.solve_to_scene.is_identity() {
            for d in disp.iter_mut().flatten() {
                *d = scene_to_solve.apply_vector(*d);
            }
        }
        let file_warnings = if files_warned.insert(file_key(cp)) {
            source.warnings.as_slice()
        } else {
            &[]
        };
        for w in file_warnings {
            report.warnings.push(format!(
                "{}{}: {}",
                cp.file.display(),
                w.line.map(|l| format!(":{l}")).unwrap_or_default(),
                w.message
            ));
        }
        for w in &cleaned.report.warnings {
            report.warnings.push(format!("clip `{}`: {w}", cp.name));
        }
        clips.push(PreparedClip {
            index: ci,
            first: cleaned.first_frame,
            rows: cleaned.rows.clone(),
            apex: 0,
            rate: cleaned.rate_hz,
            disp,
            head: to_solve_space(
                &head::to_target(&cleaned.head, &xf),
                &asset.solve_to_scene,
                scene_to_solve,
            ),
            report: ClipReport {
                name: cp.name.clone(),
                set: cp.set.clone(),
                file: display(&cp.file),
                frames: cleaned.frames.len(),
                rate_hz: cleaned.rate_hz,
                clean: cleaned.report.clone(),
                align: Some(align),
                fapu: fapu.map(|r| r.report),
                max_marker_motion_mm: max_motion * 1e3,
                template_shape: cp.template.is_some(),
                ..Default::default()
            },
        });
    }

    scales.sort_by(f64::total_cmp);
    let span = crate::io::mesh::bbox_diagonal(target_points);
    let obj = crate::io::mesh::is_obj(&ch.mesh_path);
    let scale = scales.get(scales.len() / 2).copied();
    if let Some(w) = scene_size_warning(span, obj, ch.units_to_m, scale) {
        report.warnings.insert(target.span_warning_at, w);
    }
    if let Some(w) = mirror_warning(&mirrored) {
        report.warnings.push(w);
    }
    if !problems.is_empty() {
        return Err(Error::from_many(problems));
    }
    Ok(clips)
}

/// One warning for the clips whose neutral markers a mirror image of the map fits far
/// better than any rotation does: `(clip, its alignment)`, the numbers from the first.
/// (A rotation alone is no warning: the alignment takes it out, whichever way the capture
/// or the target faces.)
pub(super) fn mirror_warning(mirrored: &[(&str, AlignReport)]) -> Option<String> {
    const LISTED: usize = 3;
    let (_, first) = mirrored.first()?;
    let mut clips = mirrored
        .iter()
        .take(LISTED)
        .map(|(c, _)| format!("`{c}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if mirrored.len() > LISTED {
        clips += &format!(" and {} more", mirrored.len() - LISTED);
    }
    Some(format!(
        "{} {clips}: the marker map looks like the capture's mirror image: a mirror image fits the neutral markers with {:.2} mm RMS, the best rotation with {:.2} mm; check that the map's left (`L`) markers are on the actor's left, which is the viewer's right",
        if mirrored.len() == 1 { "clip" } else { "clips" },
        first.mirrored_residual_rms_mm.unwrap_or(f64::NAN),
        first.residual_rms_mm
    ))
}

/// Head poses fitted in the scene, as maps of solve (mesh) space: `S⁻¹ ∘ P ∘ S`. Rigid
/// when the node transforms are similarities (head motion already needs a uniform scale).
pub(super) fn to_solve_space(
    poses: &[geom::Similarity],
    s: &crate::io::mesh::transform::Affine,
    inv: &crate::io::mesh::transform::Affine,
) -> Vec<geom::Similarity> {
    if s.is_identity() {
        return poses.to_vec();
    }
    poses
        .iter()
        .map(|p| geom::Similarity {
            rotation: geom::mat_mul(&inv.m, &geom::mat_mul(&p.rotation, &s.m)),
            scale: p.scale,
            translation: inv.apply(p.apply(s.t)),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{mirror_warning, scene_size_warning};
    use crate::retarget::AlignReport;

    #[test]
    fn a_face_of_the_wrong_size_is_told_the_unit_that_fits() {
        // A face's size: no warning.
        assert_eq!(scene_size_warning(0.2, true, 1.0, Some(1.0)), None);
        assert_eq!(scene_size_warning(0.0, true, 1.0, None), None);
        let w = |span, obj, units_to_m, scale| {
            scene_size_warning(span, obj, units_to_m, scale).expect("a warning")
        };
        // An OBJ in cm read as metres (its face 100 times the performer's): `cm`.
        let cm = w(13.3, true, 1.0, Some(100.0));
        assert!(
            cm.ends_with("(`units: cm` makes its face about the performer's size)"),
            "{cm}"
        );
        // 1.5 times off still names the unit; 17 times off gives the number.
        assert!(w(2.0, true, 1.0, Some(1.5 * 1000.0)).contains("`units: mm`"));
        let odd = w(4.39, true, 1.0, Some(16.8));
        assert!(
            odd.contains("(`units: 0.0595`, metres per unit, makes its face the performer's size)"),
            "{odd}"
        );
        // Read in cm and still 30 times too big: the number is metres per unit (6 times:
        // mm fits).
        assert!(w(4.5, true, 0.01, Some(30.0)).contains("`units: 0.000333`"));
        assert!(w(1.5, true, 0.01, Some(6.0)).contains("`units: mm`"));
        // Without an aligned clip there is nothing to go by.
        assert!(w(4.39, true, 1.0, None).ends_with("set the mesh's `units`"));
        // A glTF is metres: the node scale, and how far off the face is.
        let g = w(13.3, false, 1.0, Some(100.0));
        assert!(
            g.ends_with(
                "glTF is in metres: check the mesh's node scale (its face is 100× the performer's)"
            ),
            "{g}"
        );
        let small = w(0.002, false, 1.0, Some(0.01));
        assert!(
            small.ends_with("(its face is 0.0100× the performer's)"),
            "{small}"
        );
    }

    #[test]
    fn mirrored_clips_are_one_warning() {
        let align = AlignReport {
            mode: "similarity".into(),
            scale: 1.0,
            rotation_deg: 180.0,
            residual_rms_mm: 12.75,
            mirrored_residual_rms_mm: Some(0.61),
        };
        assert!(align.looks_mirrored());
        assert_eq!(mirror_warning(&[]), None);
        let one = mirror_warning(&[("smile", align.clone())]).unwrap();
        assert!(
            one.starts_with("clip `smile`: the marker map looks like the capture's mirror image: a mirror image fits the neutral markers with 0.61 mm RMS, the best rotation with 12.75 mm"),
            "{one}"
        );
        let five: Vec<(&str, AlignReport)> = ["a", "b", "c", "d", "e"]
            .iter()
            .map(|&c| (c, align.clone()))
            .collect();
        let many = mirror_warning(&five).unwrap();
        assert!(
            many.starts_with("clips `a`, `b`, `c` and 2 more: "),
            "{many}"
        );
        // Turned but not mirrored (Suzanne faces away from the capture): no warning.
        let turned = AlignReport {
            residual_rms_mm: 24.7,
            mirrored_residual_rms_mm: Some(34.4),
            ..align
        };
        assert!(!turned.looks_mirrored());
    }
}

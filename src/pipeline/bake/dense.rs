//! A template set's correspondence points (`template.points`) on a character: carried
//! from the template by the map's points (`retarget::correspond::carry`), then
//! constraints of the solve like the map's own, which the shapes are solved through one
//! at a time from one factorization (a response basis is #V × #points).

use std::time::Instant;

use rayon::prelude::*;

use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
use crate::pipeline::report::CorrespondenceReport;
use crate::retarget::{self, FeaturePoint, correspond, seams};
use crate::solve::deform::{self, LaplacianSetup, PerShape};

use super::prepare::{PreparedClip, Target};
use super::read::{ClipFiles, file_key};

/// Whether `ch` bakes a template set with `points` (then it bakes only that set).
pub(super) fn is_dense(plan: &Plan, ch: &CharacterPlan) -> bool {
    ch.clips.iter().any(|&ci| {
        plan.clips[ci]
            .template
            .as_ref()
            .is_some_and(|t| t.template.points.is_some())
    })
}

/// Adds the correspondence points of `ch`'s template set to its feature points, found
/// from the template's sampled clip in `files` (nothing when `ch` has no such set, or the
/// clip was not read: that is reported with the clip).
pub(super) fn add_points(
    plan: &Plan,
    ch: &CharacterPlan,
    files: &ClipFiles,
    target: &mut Target,
) -> Result<()> {
    let Some(clip) = ch.clips.iter().map(|&ci| &plan.clips[ci]).find(|c| {
        c.template
            .as_ref()
            .is_some_and(|t| t.template.points.is_some())
    }) else {
        return Ok(());
    };
    let Some(source) = files.get(&file_key(clip)) else {
        return Ok(());
    };
    let t0 = Instant::now();
    // The clip's first frame is the template at rest: its map points, then its own.
    let at_rest = |k: usize| (source.names[k].clone(), source.positions[k]);
    let (points, landmarks): (Vec<_>, Vec<_>) = (0..source.names.len())
        .map(at_rest)
        .partition(|(n, _)| correspond::is_point_name(n));
    let character = retarget::named_positions(&target.features);
    let (found, r) = correspond::carry(
        &points,
        &landmarks,
        &target.asset.mesh,
        &character,
        &correspond::CorrespondOptions::default(),
    )
    .map_err(|m| {
        Error::solve(
            &ch.name,
            format!(
                "set `{}`: the template's correspondence points could not be found on the target: {m}",
                clip.set
            ),
        )
    })?;
    // Points found across the mouth or a lid from their template point are left out.
    let (t_frame, c_frame) = (
        retarget::regions::face_frame(&landmarks),
        retarget::regions::face_frame(&character),
    );
    let found: Vec<FeaturePoint> = match (t_frame, c_frame) {
        (Ok(tf), Ok(cf)) => {
            let (ts, cs) = (seams::seams(&tf, &landmarks), seams::seams(&cf, &character));
            found
                .into_iter()
                .zip(&points)
                .filter(|(f, (_, t))| seams::same_sides(&ts, *t, &cs, f.position))
                .map(|(f, _)| f)
                .collect()
        }
        _ => found,
    };
    target.scene_points.extend(
        found
            .iter()
            .map(|f| target.asset.solve_to_scene.apply(f.position)),
    );
    let across_seams = points.len() - found.len();
    let kept = found.len();
    target.features.extend(found);
    target.report.constraints = target.features.len();
    target.report.correspondence = Some(CorrespondenceReport {
        points: kept,
        across_seams,
        landmarks: r.landmarks,
        scale: r.scale,
        landmark_rms_mm: r.landmark_rms * 1e3,
        off_surface_mean_mm: r.off_surface_mean * 1e3,
        off_surface_max_mm: r.off_surface_max * 1e3,
        refined: r.refined,
        seconds: t0.elapsed().as_secs_f64(),
    });
    Ok(())
}

/// The solve of a character with correspondence points: the Laplacian with every
/// feature point, without the refinements (tuned for a capture's sparse markers, they
/// move a densely constrained face away from its points: docs/method.md).
pub(super) fn build(plan: &Plan, ch: &CharacterPlan, target: &Target) -> Result<PerShape> {
    let mesh = &target.asset.mesh;
    let f = &target.features;
    let setup = LaplacianSetup {
        rbf_prior: 0.0,
        tension: 0.0,
        far_pull: 0.0,
        incompressible: 0.0,
        lip_pull: 0.0,
        lip_line_tension: 1.0,
        ..plan.solve.laplacian_setup()
    };
    let stencils: Vec<Vec<(u32, f64)>> = f.iter().map(|p| p.stencil.clone()).collect();
    let weights: Vec<f64> = f.iter().map(|p| p.weight).collect();
    let points: Vec<V3> = f.iter().map(|p| p.position).collect();
    deform::build_per_shape(
        &mesh.positions,
        &mesh.triangles,
        &stencils,
        &weights,
        &points,
        &vec![None; f.len()],
        &setup,
        plan.solve.unconstrained,
    )
    .map_err(|e| Error::solve(&ch.name, e))
}

/// Each clip's shape at its apex, solved through every feature point, and the largest
/// distance of a solved point from its goal (mm) into each clip's report.
pub(super) fn shapes(
    ch: &CharacterPlan,
    solver: &PerShape,
    target_positions: &[V3],
    features: &[FeaturePoint],
    clips: &mut [PreparedClip],
) -> Result<Vec<Vec<V3>>> {
    let points: Vec<V3> = features.iter().map(|p| p.position).collect();
    let keys: Vec<Vec<V3>> = clips.iter().map(|c| c.disp[c.apex].clone()).collect();
    let shapes = solver
        .solve(target_positions, &points, &keys)
        .map_err(|e| Error::solve(&ch.name, e))?;
    let residuals: Vec<f64> = shapes
        .par_iter()
        .zip(&keys)
        .map(|(u, d)| {
            features
                .iter()
                .zip(d)
                .map(|(f, &goal)| {
                    let at = f.stencil.iter().fold([0.0; 3], |acc, &(v, b)| {
                        geom::add(acc, geom::scale(u[v as usize], b))
                    });
                    geom::dist(at, goal)
                })
                .fold(0.0, f64::max)
        })
        .collect();
    for (c, r) in clips.iter_mut().zip(residuals) {
        c.report.max_constraint_residual_mm = r * 1e3;
    }
    Ok(shapes)
}

/// A solved point farther than this from its goal (mm) says the points disagree.
const DISAGREE_MM: f64 = 5.0;

/// The warning when solved shapes miss their correspondence points by more than
/// [`DISAGREE_MM`]: points found on the wrong lip or lid (a template with its mouth or
/// eyes open, a character with them closed) pull the skin apart there.
pub(super) fn disagreement(clips: &[PreparedClip]) -> Option<String> {
    let far: Vec<&PreparedClip> = clips
        .iter()
        .filter(|c| c.report.max_constraint_residual_mm > DISAGREE_MM)
        .collect();
    let worst = far.iter().max_by(|a, b| {
        a.report
            .max_constraint_residual_mm
            .total_cmp(&b.report.max_constraint_residual_mm)
    })?;
    Some(format!(
        "{} of {} targets miss their correspondence points by more than {DISAGREE_MM} mm (worst `{}`, {:.1} mm): points found on the wrong lip or lid tear the skin there (a character whose mouth or eyes are closed where the template's are open?); look at those targets, or leave `points` out",
        far.len(),
        clips.len(),
        worst.report.name,
        worst.report.max_constraint_residual_mm
    ))
}

//! The correspondence curve: the single shapes cloned through N points found by
//! `retarget::correspond` from the landmarks (N from `correspondence.points`), on every
//! target, solved per shape from one factorization (no response basis: it is #V × N).
//! On the `warped` target the same solve runs twice more: through the exact
//! correspondence (the warped template points themselves) with the template's motion,
//! and with the truth's own motion there (`W(p + u) − W(p)`). The three rows split the
//! error into the correspondence's share (found − exact), the share of carrying the
//! motion unchanged to a different face (exact − true motion) and the solve's own.

use std::time::Instant;

use super::recipe::{MethodPlan, TargetKind};
use super::report::CurveRow;
use super::warp::Warp;
use crate::core::geom::{self, V3};
use crate::io::mesh::TargetMesh;
use crate::retarget::correspond::{self, CorrespondOptions};
use crate::retarget::{self, FeaturePoint};
use crate::solve::UnconstrainedPolicy;
use crate::solve::deform;
use crate::solve::jaw_bulge::JawBulge;
use crate::solve::rbf;

/// One target as the curve sees it.
pub struct CurveTarget<'a> {
    pub kind: TargetKind,
    pub positions: &'a [V3],
    pub triangles: &'a [[u32; 3]],
    /// Per expression (the input's order).
    pub truth: &'a [Vec<V3>],
    /// The landmarks on this target (the source's names).
    pub landmarks: &'a [(String, V3)],
    pub warp: Option<&'a Warp>,
}

/// The curve's rows for one target: every N, every method, found (and on `warped`
/// exact) correspondence. `shapes`: (expression index, its displacement on the source).
#[allow(clippy::too_many_arguments)]
pub fn run(
    source: &TargetMesh,
    source_landmarks: &[(String, V3)],
    shapes: &[(usize, &[V3])],
    t: &CurveTarget,
    points: &[usize],
    methods: &[&MethodPlan],
    refine: usize,
) -> Result<Vec<CurveRow>, String> {
    if shapes.is_empty() {
        return Ok(Vec::new());
    }
    let character = TargetMesh {
        name: format!("{}_{}", source.name, t.kind.as_str()),
        positions: t.positions.to_vec(),
        triangles: t.triangles.to_vec(),
        vertex_to_weld: (0..t.positions.len() as u32).collect(),
        render_to_weld: (0..t.positions.len() as u32).collect(),
    };
    let mut rows = Vec::new();
    for &n in points {
        let opts = CorrespondOptions {
            points: n,
            refine,
            ..Default::default()
        };
        let start = Instant::now();
        let c = correspond::correspond(
            source,
            source_landmarks,
            &character,
            t.landmarks,
            None,
            &opts,
        )?;
        let correspond_s = start.elapsed().as_secs_f64();
        // Template motion at the template points: the same for both correspondences.
        let motion: Vec<Vec<V3>> = shapes
            .iter()
            .map(|&(_, u)| {
                c.template
                    .iter()
                    .map(|f| u[f.stencil[0].0 as usize])
                    .collect()
            })
            .collect();
        // The truth's own motion at the exact points, W(p + u) − W(p) (`warped` only).
        let true_motion: Vec<Vec<V3>> = match t.warp {
            Some(w) => motion
                .iter()
                .map(|d| {
                    c.template
                        .iter()
                        .zip(d)
                        .map(|(f, &u)| {
                            geom::sub(w.apply(geom::add(f.position, u)), w.apply(f.position))
                        })
                        .collect()
                })
                .collect(),
            None => Vec::new(),
        };
        type Run<'m> = (
            &'static str,
            Vec<FeaturePoint>,
            Option<Found>,
            &'m Vec<Vec<V3>>,
        );
        let mut runs: Vec<Run> = Vec::new();
        let exact = t.warp.map(|w| {
            c.template
                .iter()
                .map(|f| w.apply(f.position))
                .collect::<Vec<V3>>()
        });
        let found_stats = exact.as_ref().map(|e| found(&c.character, e));
        runs.push(("found", c.character.clone(), found_stats, &motion));

        if t.warp.is_some() {
            // Same topology: template vertex v is warped vertex v.
            let exact_points: Vec<FeaturePoint> = c
                .template
                .iter()
                .map(|f| {
                    let v = f.stencil[0].0;
                    FeaturePoint {
                        stencil: vec![(v, 1.0)],
                        position: t.positions[v as usize],
                        ..f.clone()
                    }
                })
                .collect();
            runs.push(("exact", exact_points.clone(), None, &motion));
            runs.push(("exact, true motion", exact_points, None, &true_motion));
        }
        for (how, pts, stats, motion) in runs {
            for m in methods {
                let start = Instant::now();
                let solved = solve_shapes(m, t, &pts, motion)?;
                let solve_s = start.elapsed().as_secs_f64();
                let (mut sum_rms, mut sum_max) = (0.0, 0.0);
                for (k, &(e, _)) in shapes.iter().enumerate() {
                    let truth = &t.truth[e];
                    let (mut e2, mut mx) = (0.0, 0.0f64);
                    for (a, b) in solved[k].iter().zip(truth) {
                        let d = geom::dist(*a, *b);
                        e2 += d * d;
                        mx = mx.max(d);
                    }
                    sum_rms += (e2 / truth.len() as f64).sqrt();
                    sum_max += mx;
                }
                let ns = shapes.len() as f64;
                rows.push(CurveRow {
                    target: t.kind.as_str().into(),
                    points: n,
                    method: m.label.clone(),
                    correspondence: how.into(),
                    shapes: shapes.len(),
                    mean_rms_mm: 1e3 * sum_rms / ns,
                    mean_max_mm: 1e3 * sum_max / ns,
                    found_mean_mm: stats.map(|s| 1e3 * s.mean),
                    found_max_mm: stats.map(|s| 1e3 * s.max),
                    off_surface_mean_mm: 1e3 * c.report.off_surface_mean,
                    correspond_s,
                    solve_s,
                });
            }
        }
    }
    Ok(rows)
}

/// A marker map found from landmarks against the exact one: distances, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Found {
    pub mean: f64,
    pub max: f64,
    /// Mean and max distance from the surface before the projection.
    pub off_mean: f64,
    pub off_max: f64,
}

/// Found points against their exact places.
pub fn found(points: &[FeaturePoint], exact: &[V3]) -> Found {
    let d: Vec<f64> = points
        .iter()
        .zip(exact)
        .map(|(f, &e)| geom::dist(f.position, e))
        .collect();
    let off: Vec<f64> = points
        .iter()
        .map(|f| f.projected_from.unwrap_or(0.0))
        .collect();
    let n = d.len().max(1) as f64;
    Found {
        mean: d.iter().sum::<f64>() / n,
        max: d.iter().copied().fold(0.0, f64::max),
        off_mean: off.iter().sum::<f64>() / n,
        off_max: off.iter().copied().fold(0.0, f64::max),
    }
}

/// Every shape cloned by method `m` through `points` on target `t`, per shape from one
/// factorization (the RBF method and prior as one batched interpolation), refined and
/// bulged as the method says.
fn solve_shapes(
    m: &MethodPlan,
    t: &CurveTarget,
    points: &[FeaturePoint],
    motion: &[Vec<V3>],
) -> Result<Vec<Vec<V3>>, String> {
    let pos: Vec<V3> = points.iter().map(|f| f.position).collect();
    let Some(setup) = m.laplacian_setup() else {
        return rbf::interpolate_frames(t.positions, &pos, m.kernel, motion)
            .map_err(|e| e.to_string());
    };
    let stencils: Vec<Vec<(u32, f64)>> = points.iter().map(|f| f.stencil.clone()).collect();
    let weights: Vec<f64> = points.iter().map(|f| f.weight).collect();
    let lip = retarget::lip_kinds(points);
    let solver = deform::build_per_shape(
        t.positions,
        t.triangles,
        &stencils,
        &weights,
        &pos,
        &lip,
        &setup,
        UnconstrainedPolicy::Rest,
    )
    .map_err(|e| e.to_string())?;
    let mut solved = solver
        .solve(t.positions, &pos, motion)
        .map_err(|e| e.to_string())?;
    if m.rotations > 0 || solver.deformer.incompressible_rows() > 0 {
        solved = solver.deformer.refine_all(solved, m.rotations);
    }
    if m.jaw_bulge > 0.0 {
        let named: Vec<(String, V3)> = points
            .iter()
            .map(|f| (f.marker.clone(), f.position))
            .collect();
        // Generated points carry no region names: the bulge finds no chin and is left out.
        if let Ok(b) = JawBulge::new(t.positions, t.triangles, &named, m.jaw_bulge) {
            for (u, d) in solved.iter_mut().zip(motion) {
                b.apply(d, u);
            }
        }
    }
    Ok(solved)
}

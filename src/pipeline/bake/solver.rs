//! A character's solver: the response basis, the refiner and the jaw bulge.

use std::time::Instant;

use rayon::prelude::*;

use crate::core::error::{Error, Result};
use crate::core::geom::V3;
use crate::pipeline::recipe::plan::{CharacterPlan, Plan, SolvePlan};
use crate::pipeline::recipe::{Method, TargetsMode};
use crate::retarget::{self, FeaturePoint};
use crate::solve::Deformer;
use crate::solve::basis::ResponseBasis;
use crate::solve::deform::{self, PerShape};
use crate::solve::jaw_bulge::JawBulge;
use crate::solve::rbf;

use super::prepare::Target;

/// The solver of one character: its response basis `U = B d`, and the factored system
/// when shapes are refined by rotations.
pub(super) struct Solver {
    pub(super) response: Response,
    pub(super) refiner: Option<Deformer>,
    /// Added to every refined shape (keyshapes, frames).
    pub(super) bulge: Option<JawBulge>,
    /// Vertices the lip pull holds, when it is on (0: no marker is known as a lip).
    pub(super) lip_pulled: Option<usize>,
    pub(super) stats: Option<crate::solve::DeformerStats>,
    /// Laplacian, normal matrix and factorization (or the RBF solve), seconds.
    pub(super) factor_s: f64,
    /// The response basis after the factorization, seconds.
    pub(super) basis_s: f64,
    pub(super) warnings: Vec<String>,
}

/// How marker displacements become shapes.
pub(super) enum Response {
    /// Through the response basis `U = B d` (then refined).
    Basis(ResponseBasis),
    /// One solve per shape from the factorization (a template set with `points`).
    PerShape(Box<PerShape>),
}

pub(super) fn build_solver(plan: &Plan, ch: &CharacterPlan, target: &Target) -> Result<Solver> {
    if super::dense::is_dense(plan, ch) {
        let t = Instant::now();
        let per_shape = super::dense::build(plan, ch, target)?;
        let mut warnings = Vec::new();
        held_warning(&per_shape.deformer.stats, &mut warnings);
        return Ok(Solver {
            stats: Some(per_shape.deformer.stats.clone()),
            response: Response::PerShape(Box::new(per_shape)),
            refiner: None,
            bulge: None,
            lip_pulled: None,
            factor_s: t.elapsed().as_secs_f64(),
            basis_s: 0.0,
            warnings,
        });
    }
    let mesh = &target.asset.mesh;
    let features = &target.features;
    let mut warnings = Vec::new();
    let factor_s;
    let (mut basis_s, mut stats) = (0.0, None);
    let target_points: Vec<V3> = features.iter().map(|f| f.position).collect();
    // The response basis: U = B d; the deformer is kept when shapes are refined.
    let t = Instant::now();
    let mut refiner: Option<Deformer> = None;
    let mut bulge: Option<JawBulge> = None;
    let mut lip_pulled = None;
    let basis: ResponseBasis = match plan.solve.method {
        Method::Laplacian => {
            let setup = plan.solve.laplacian_setup();
            let stencils: Vec<Vec<(u32, f64)>> =
                features.iter().map(|f| f.stencil.clone()).collect();
            let weights: Vec<f64> = features.iter().map(|f| f.weight).collect();
            let tb = Instant::now();
            let lip = retarget::lip_kinds(features);
            let built = deform::build(
                &mesh.positions,
                &mesh.triangles,
                &stencils,
                &weights,
                &target_points,
                &lip,
                &setup,
                plan.solve.unconstrained,
            )
            .map_err(|e| Error::solve(&ch.name, e))?;
            lip_pulled = (setup.lip_pull > 0.0).then_some(built.lip_pulled);
            if let Some(w) = unknown_layout_warning(features, &plan.solve) {
                warnings.push(w);
            }
            let deformer = built.deformer;
            let st = &deformer.stats;
            factor_s = st.laplacian_s + st.assemble_s + st.factor_s;
            held_warning(st, &mut warnings);
            basis_s = tb.elapsed().as_secs_f64() - factor_s;
            stats = Some(deformer.stats.clone());
            if plan.solve.rotations > 0 || deformer.incompressible_rows() > 0 {
                if plan.output.targets == TargetsMode::Basis {
                    // The basis is found from `B` without forming frames (docs/performance.md):
                    // it is linear in the markers and per coordinate; the rotation-aware
                    // step is not linear, the incompressible skin couples x, y and z.
                    if plan.solve.rotations > 0 {
                        warnings.push(format!(
                            "solve.rotations: {} is not applied with `targets: basis` (the compact basis is linear in the markers); set `rotations: 0` to silence this",
                            plan.solve.rotations
                        ));
                    }
                    if plan.solve.incompressible_set && plan.solve.incompressible > 0.0 {
                        warnings.push(format!(
                            "solve.incompressible: {} is not applied with `targets: basis` (the compact basis is per coordinate; the incompressible skin couples x, y and z); remove it to silence this",
                            plan.solve.incompressible
                        ));
                    }
                } else {
                    refiner = Some(deformer);
                }
            }
            if plan.solve.jaw_bulge > 0.0 {
                if plan.output.targets == TargetsMode::Basis {
                    warnings.push(format!(
                        "solve.jaw_bulge: {} is not applied with `targets: basis` (the bulge is not linear in the markers); remove it to silence this",
                        plan.solve.jaw_bulge
                    ));
                } else {
                    let named = retarget::layout_positions(features);
                    match JawBulge::new(
                        &mesh.positions,
                        &mesh.triangles,
                        &named,
                        plan.solve.jaw_bulge,
                    ) {
                        Ok(b) => bulge = Some(b),
                        // Not set: a marker layout without a named chin just has none.
                        Err(why) if plan.solve.jaw_bulge_set => warnings.push(format!(
                            "solve.jaw_bulge: {} is not applied: {why}",
                            plan.solve.jaw_bulge
                        )),
                        Err(_) => {}
                    }
                }
            }
            built.basis
        }
        Method::Rbf => {
            let b = rbf::response_basis(&mesh.positions, &target_points, plan.solve.rbf_kernel)
                .map_err(|e| Error::solve(&ch.name, e))?;
            factor_s = t.elapsed().as_secs_f64();
            b
        }
    };
    Ok(Solver {
        response: Response::Basis(basis),
        refiner,
        bulge,
        lip_pulled,
        stats,
        factor_s,
        basis_s,
        warnings,
    })
}

/// A map none of whose names (or `as:`) is of the 41-marker layout gets none of the
/// refinements that need to know the lips, the mouth corners and the chin: said once.
fn unknown_layout_warning(features: &[FeaturePoint], solve: &SolvePlan) -> Option<String> {
    let wanted = solve.lip_pull > 0.0 || solve.lip_line_tension < 1.0 || solve.jaw_bulge > 0.0;
    let known = features
        .iter()
        .any(|f| retarget::regions::classify(f.layout_name()).is_some());
    (wanted && !known && !features.is_empty()).then(|| {
        format!(
            "none of the {} markers has a name of the 41-marker layout, so the lip pull, the lip line's tension and the jaw bulge do not apply; give each lip, mouth-corner and chin marker an `as:` (docs/markers.md)",
            features.len()
        )
    })
}

/// What the Laplacian's setup tells the user: pieces held at rest, triangles left out,
/// negative cotangent weights.
fn held_warning(st: &crate::solve::DeformerStats, warnings: &mut Vec<String>) {
    if st.held_vertices > 0 {
        warnings.push(format!(
            "{} of the mesh with no marker ({} vertices): held at rest",
            crate::core::text::count(st.held_pieces, "piece"),
            st.held_vertices
        ));
    }
    if st.weights.degenerate_triangles > 0 {
        warnings.push(format!(
            "{} degenerate triangles were left out of the Laplacian",
            st.weights.degenerate_triangles
        ));
    }
    if st.weights.negative_edge_weights > 0 {
        warnings.push(format!(
            "cotangent weights: {} edges have negative weights (min {:.3}) from obtuse triangles; the solve may be unstable (the paper's point: try `weights: convex`)",
            st.weights.negative_edge_weights, st.weights.min_weight
        ));
    }
}

/// The incompressible skin (`solve.incompressible`), then the rotation-aware step
/// (`solve.rotations`), on solved shapes, in parallel, in order; then the jaw bulge
/// (`solve.jaw_bulge`) of each shape's marker displacements `disp`.
pub(super) fn refine(
    shapes: Vec<Vec<V3>>,
    disp: &[Vec<V3>],
    deformer: Option<&Deformer>,
    bulge: Option<&JawBulge>,
    iterations: usize,
) -> Vec<Vec<V3>> {
    let mut shapes = match deformer {
        Some(d) => d.refine_all(shapes, iterations),
        None => shapes,
    };
    if let Some(b) = bulge {
        shapes
            .par_iter_mut()
            .zip(disp)
            .for_each(|(u, d)| b.apply(d, u));
    }
    shapes
}

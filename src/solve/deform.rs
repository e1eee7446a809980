//! The Laplacian clone as a recipe sets it up, shared by `bake` and `eval`: soft marker
//! constraints, anchors far from the markers, the optional RBF prior, the response basis.
//!
//! The RBF prior (`solve.rbf_prior`, β) adds `λ² ||U − U_rbf||²` to the Laplacian energy,
//! `U_rbf = P d` the RBF clone of the same markers: the Laplacian keeps the mesh's
//! connectivity (lips are separate sheets, so a jaw opening does not drag the upper lip),
//! the RBF field supplies the smooth spread between markers that the Laplacian alone lacks
//! (see docs/eval.md for the measurements). Both are linear in `d`, so the bake's `U = B d`
//! fast path is unchanged: `B = A⁻¹ (Sᵀ W² + λ² P)`, with `λ² I` in `A`.
//!
//! λ is made resolution-independent: `λ = β (h / s)²`, `h` the mean edge length of the
//! mesh and `s` the median marker spacing. A row-normalized Laplacian of a smooth field
//! scales as `h²` (a second difference), so `||L U||² / λ²` does not change when the same
//! surface is meshed finer; `s` is the scale on which the markers say anything.
//!
//! The tension (`solve.tension`, γ) adds a membrane term `μ Σ_i Σ_(j in N(i)) |w_ij|
//! |u_i − u_j|²` to the bending energy `||L U||²`: a thin plate under tension. Alone, the
//! bending energy continues the motion linearly past the last marker (natural boundary
//! conditions), so the face's border and the free lip edges overshoot; the membrane term
//! makes it level off over a length of about `s / √γ`. The same count as above gives
//! `μ = γ (h / s)²`: the membrane sum is `∫|∇u|²` whatever `h`, the bending sum `h² ∫(∇²u)²`.
//!
//! The far pull (`solve.far_pull`, κ) adds `a² Σ_(i far) |u_i|²`, `a = κ (h / s)²`, over the
//! vertices farther than `far_pull_beyond` marker spacings from every marker: where no
//! marker says anything the face is pulled softly toward rest instead of following the
//! smooth continuation of the markers, which overshoots there (on the ICT eval the clone
//! moved the temples 2.5–4.5 mm where the truth moves ~1 mm, and the skin under the chin
//! ~14 mm where it moves 7–14). A diagonal term in `A`: no cost per frame. The prior still
//! holds those vertices; the anchors (`anchor_beyond`) replace both.

use crate::core::geom::{self, V3};
use crate::retarget;
use crate::solve::basis::ResponseBasis;
use crate::solve::laplacian::WeightScheme;
use crate::solve::lip_pull::{self, Lip, PullRow};
use crate::solve::rbf::{self, RbfKernel};
use crate::solve::{Constraint, Deformer, Prior, SolveError, UnconstrainedPolicy};

/// The Laplacian settings of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaplacianSetup {
    pub weights: WeightScheme,
    /// Multiplies each marker's own weight.
    pub constraint_weight: f64,
    /// Anchors beyond this many marker spacings (0: none), at `anchor_weight`.
    pub anchor_beyond: f64,
    pub anchor_weight: f64,
    /// β of the RBF prior (0: none), with the RBF kernel it uses.
    pub rbf_prior: f64,
    pub rbf_kernel: RbfKernel,
    /// γ of the tension (membrane) term (0: none): `μ = γ (h / s)²`, see the module docs.
    pub tension: f64,
    /// κ of the far pull (0: none): vertices beyond `far_pull_beyond` marker spacings from
    /// every marker are pulled toward rest at weight `κ (h / s)²`, see the module docs.
    pub far_pull: f64,
    pub far_pull_beyond: f64,
    /// b of the lip pull (0: none) and the share of the tension kept along the lip line
    /// (1: all), see [`crate::solve::lip_pull`].
    pub lip_pull: f64,
    pub lip_line_tension: f64,
    /// ν of the incompressible skin where no marker reaches (0: none), see
    /// [`crate::solve::incompressible`]; applied by `Deformer::refine_incompressible`.
    pub incompressible: f64,
    /// faer's kernels for the solves and the per-frame product (`solve.fast_math`): the
    /// bytes then depend on the CPU.
    pub fast_math: bool,
}

/// A factored deformer and its response basis.
pub struct Built {
    pub deformer: Deformer,
    pub basis: ResponseBasis,
    /// Vertices anchored at rest (beyond `anchor_beyond`) and the radius used, metres.
    pub anchored: usize,
    pub anchor_radius: f64,
    /// λ of the RBF prior, when there is one.
    pub prior_lambda: Option<f64>,
    /// Vertices around the lips the prior leaves out ([`lips_outside_prior`]).
    pub lip_prior_free: usize,
    /// Vertices the lip pull holds ([`crate::solve::lip_pull`]).
    pub lip_pulled: usize,
    /// Vertices under the far pull, its weight `κ (h / s)²` and where it starts, metres.
    pub far_pulled: usize,
    pub far_pull_weight: f64,
    pub far_pull_radius: f64,
}

/// Why the setup failed.
#[derive(Debug, thiserror::Error)]
pub enum DeformError {
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error("rbf prior: {0}")]
    Rbf(#[from] rbf::RbfError),
}

/// Mean length of the mesh's edges (each undirected edge once; 0 without triangles).
pub fn mean_edge_length(positions: &[V3], triangles: &[[u32; 3]]) -> f64 {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    if edges.is_empty() {
        return 0.0;
    }
    edges
        .iter()
        .map(|&(a, b)| geom::dist(positions[a as usize], positions[b as usize]))
        .sum::<f64>()
        / edges.len() as f64
}

/// `λ = β (h / s)²` (see the module docs); 0 when β is 0 or the spacing is undefined.
pub fn prior_lambda(positions: &[V3], triangles: &[[u32; 3]], points: &[V3], beta: f64) -> f64 {
    beta.max(0.0) * resolution_scale(positions, triangles, points)
}

/// `μ = γ (h / s)²`, the tension's weight (see the module docs).
pub fn tension_mu(positions: &[V3], triangles: &[[u32; 3]], points: &[V3], gamma: f64) -> f64 {
    gamma.max(0.0) * resolution_scale(positions, triangles, points)
}

/// `(h / s)²`, h the mean edge length and s the median marker spacing; 0 when the spacing
/// is undefined.
fn resolution_scale(positions: &[V3], triangles: &[[u32; 3]], points: &[V3]) -> f64 {
    let s = retarget::median_spacing(points);
    if s <= 0.0 {
        return 0.0;
    }
    let h = mean_edge_length(positions, triangles);
    (h / s) * (h / s)
}

/// How far from its nearest lip marker a vertex is left out of the RBF prior, in marker
/// spacings (see [`lips_outside_prior`]).
pub const LIP_PRIOR_FREE_SPACINGS: f64 = 1.0;

/// The vertices the RBF prior does not hold: those whose nearest marker is a lip marker
/// (`lip[k]`: upper lip, lower lip, mouth corner) and nearer than
/// [`LIP_PRIOR_FREE_SPACINGS`] marker spacings. The RBF field is a function of space, not
/// of the surface: between an upper-lip and a lower-lip marker it blends both, so pulled
/// toward it a jaw opening closes the mouth (docs/eval.md, the mouth opening). The lips
/// keep the Laplacian's connectivity, which holds them apart.
pub fn lips_outside_prior(
    positions: &[V3],
    points: &[V3],
    lip: &[bool],
    spacing: f64,
) -> Vec<bool> {
    if !lip.iter().any(|&l| l) || !(spacing > 0.0) {
        return vec![false; positions.len()];
    }
    let reach = LIP_PRIOR_FREE_SPACINGS * spacing;
    positions
        .iter()
        .map(|&p| {
            let mut best = (f64::INFINITY, false);
            for (q, &l) in points.iter().zip(lip) {
                let d = geom::dist(p, *q);
                if d < best.0 {
                    best = (d, l);
                }
            }
            best.1 && best.0 < reach
        })
        .collect()
}

/// Builds the deformer and basis. `stencils[k]`, `marker_weight[k]` and `points[k]` are
/// marker k's stencil on the welded mesh, its own weight and its rest position; `lip[k]`
/// whether it is a lip or mouth-corner marker (empty: none is).
#[allow(clippy::too_many_arguments)]
pub fn build(
    positions: &[V3],
    triangles: &[[u32; 3]],
    stencils: &[Vec<(u32, f64)>],
    marker_weight: &[f64],
    points: &[V3],
    lip: &[Option<Lip>],
    setup: &LaplacianSetup,
    policy: UnconstrainedPolicy,
) -> Result<Built, DeformError> {
    let p = prepare(
        positions,
        triangles,
        stencils,
        marker_weight,
        points,
        lip,
        setup,
        policy,
        true,
    )?;
    let prior = if p.lambda > 0.0 {
        Some(rbf::response_basis(positions, points, setup.rbf_kernel)?)
    } else {
        None
    };
    let mut basis = p.deformer.response_basis_with(
        prior.map(|field| Prior {
            field,
            lambda: p.lambda,
            held: &p.held,
        }),
        &p.pull,
    );
    basis.set_fast_math(setup.fast_math);
    Ok(Built {
        deformer: p.deformer,
        basis,
        anchored: p.anchored,
        anchor_radius: p.anchor_radius,
        prior_lambda: (p.lambda > 0.0).then_some(p.lambda),
        lip_prior_free: p.lip_prior_free,
        lip_pulled: p.pull.len(),
        far_pulled: p.far_pulled,
        far_pull_weight: p.far_pull_weight,
        far_pull_radius: p.far_pull_radius,
    })
}

/// The same clone as [`build`] without the response basis, for thousands of feature
/// points (the basis is #V × #M): the factored deformer, and each batch of frames solved
/// from it ([`PerShape::solve`]).
pub struct PerShape {
    pub deformer: Deformer,
    /// λ of the RBF prior (0: none) and the vertices it holds.
    pub lambda: f64,
    held: Vec<bool>,
    kernel: RbfKernel,
}

/// [`build`]'s setup, solved per frame instead of through a basis.
#[allow(clippy::too_many_arguments)]
pub fn build_per_shape(
    positions: &[V3],
    triangles: &[[u32; 3]],
    stencils: &[Vec<(u32, f64)>],
    marker_weight: &[f64],
    points: &[V3],
    lip: &[Option<Lip>],
    setup: &LaplacianSetup,
    policy: UnconstrainedPolicy,
) -> Result<PerShape, DeformError> {
    let p = prepare(
        positions,
        triangles,
        stencils,
        marker_weight,
        points,
        lip,
        setup,
        policy,
        false,
    )?;
    Ok(PerShape {
        deformer: p.deformer,
        lambda: p.lambda,
        held: p.held,
        kernel: setup.rbf_kernel,
    })
}

impl PerShape {
    /// Every frame's displacement of every welded vertex (`positions` and `points` as
    /// given to [`build_per_shape`]).
    pub fn solve(
        &self,
        positions: &[V3],
        points: &[V3],
        frames: &[Vec<V3>],
    ) -> Result<Vec<Vec<V3>>, DeformError> {
        if self.lambda > 0.0 {
            let fields = rbf::interpolate_frames(positions, points, self.kernel, frames)?;
            Ok(self
                .deformer
                .solve_frames(frames, Some((&fields, self.lambda, &self.held))))
        } else {
            Ok(self.deformer.solve_frames(frames, None))
        }
    }
}

/// What [`build`] and [`build_per_shape`] share: the factored deformer with every anchor,
/// far-pull and prior diagonal term, and the prior's λ and held vertices.
struct Prepared {
    deformer: Deformer,
    lambda: f64,
    held: Vec<bool>,
    anchored: usize,
    anchor_radius: f64,
    lip_prior_free: usize,
    far_pulled: usize,
    far_pull_weight: f64,
    far_pull_radius: f64,
    pull: Vec<PullRow>,
}

/// The setup of [`build`] up to the factorization; `with_pull`: the lip pull's rows (the
/// per-frame solve of [`build_per_shape`] has no right-hand side for them).
#[allow(clippy::too_many_arguments)]
fn prepare(
    positions: &[V3],
    triangles: &[[u32; 3]],
    stencils: &[Vec<(u32, f64)>],
    marker_weight: &[f64],
    points: &[V3],
    lip: &[Option<Lip>],
    setup: &LaplacianSetup,
    policy: UnconstrainedPolicy,
    with_pull: bool,
) -> Result<Prepared, DeformError> {
    let lip_flags: Vec<bool> = lip.iter().map(Option::is_some).collect();
    let constraints: Vec<Constraint> = stencils
        .iter()
        .zip(marker_weight)
        .map(|(s, &w)| Constraint {
            stencil: s.clone(),
            weight: setup.constraint_weight * w,
        })
        .collect();
    // Each vertex's distance to its nearest marker, once: the anchors and the far pull
    // both start beyond a multiple of the marker spacing.
    let spacing = retarget::median_spacing(points);
    let nearest: Vec<f64> =
        if setup.anchor_beyond > 0.0 || setup.far_pull > 0.0 || setup.incompressible > 0.0 {
            retarget::nearest_distances(positions, points)
        } else {
            Vec::new()
        };
    let beyond = |radius: f64| {
        nearest
            .iter()
            .enumerate()
            .filter(move |&(_, &d)| d > radius)
            .map(|(v, _)| v as u32)
    };
    let (mut anchors, anchor_radius) = if setup.anchor_beyond > 0.0 {
        let radius = setup.anchor_beyond * spacing;
        let a: Vec<(u32, f64)> = beyond(radius).map(|v| (v, setup.anchor_weight)).collect();
        (a, radius)
    } else {
        (Vec::new(), 0.0)
    };
    let anchored = anchors.len();
    // λ and μ share the mesh's (h / s)²: one pass over the edges.
    let scale = if setup.rbf_prior > 0.0
        || setup.tension > 0.0
        || setup.far_pull > 0.0
        || setup.incompressible > 0.0
    {
        resolution_scale(positions, triangles, points)
    } else {
        0.0
    };
    let lambda = setup.rbf_prior.max(0.0) * scale;
    // The prior holds every vertex the anchors do not: an anchored vertex stays at rest
    // (the RBF field is not zero far from the markers; pulled toward it, the back of the
    // demo head moved 0.1 mm).
    let mut held = vec![true; positions.len()];
    for &(v, _) in &anchors {
        held[v as usize] = false;
    }
    // The far pull: the vertices the anchors do not hold, beyond its radius.
    let far_pull_weight = setup.far_pull.max(0.0) * scale;
    let far_pull_radius = setup.far_pull_beyond * spacing;
    let mut far_pulled = 0;
    if far_pull_weight > 0.0 {
        for v in beyond(far_pull_radius) {
            if held[v as usize] {
                anchors.push((v, far_pull_weight));
                far_pulled += 1;
            }
        }
    }
    // The lips: the prior does not hold them (the far pull still may).
    let lip_zone = if !lip.is_empty()
        && (lambda > 0.0 || setup.lip_pull > 0.0 || setup.lip_line_tension < 1.0)
    {
        lips_outside_prior(positions, points, &lip_flags, spacing)
    } else {
        vec![false; positions.len()]
    };
    let mut lip_free = 0;
    for (v, &z) in lip_zone.iter().enumerate() {
        if z && held[v] && lambda > 0.0 {
            held[v] = false;
            lip_free += 1;
        }
    }
    if lambda > 0.0 {
        anchors.extend(
            (0..positions.len() as u32)
                .filter(|&v| held[v as usize])
                .map(|v| (v, lambda)),
        );
    }
    // The lip pull: its q² on the diagonal (an anchor term), its field in the basis.
    let pull = if with_pull && setup.lip_pull > 0.0 {
        lip_pull::rows(
            positions,
            triangles,
            points,
            lip,
            &lip_zone,
            spacing,
            setup.lip_pull * scale,
        )
    } else {
        Vec::new()
    };
    anchors.extend(pull.iter().map(|r| (r.vertex, r.weight)));
    let mu = setup.tension.max(0.0) * scale;
    let axis = (mu > 0.0 && setup.lip_line_tension < 1.0 && lip_zone.iter().any(|&z| z))
        .then(|| lip_pull::mouth_axis(points, lip))
        .flatten();
    let t = setup.lip_line_tension.clamp(0.0, 1.0);
    let line = |a: u32, b: u32| {
        lip_pull::edge_factor(positions, &lip_zone, axis.unwrap_or_default(), t, a, b)
    };
    let mut deformer = Deformer::with_edge_tension(
        positions,
        triangles,
        setup.weights,
        &constraints,
        &anchors,
        mu,
        axis.is_some()
            .then_some(&line as &(dyn Fn(u32, u32) -> f64 + Sync)),
        policy,
    )?;
    // `anchors` also holds the far pull's and the prior's diagonal terms.
    deformer.stats.anchored_vertices = anchored;
    deformer.stats.far_pulled_vertices = far_pulled;
    if setup.incompressible > 0.0 {
        deformer.set_incompressible(crate::solve::incompressible::rows(
            positions,
            triangles,
            &nearest,
            spacing,
            setup.incompressible * scale,
        ));
    }
    deformer.set_fast_math(setup.fast_math);
    Ok(Prepared {
        deformer,
        lambda,
        held,
        anchored,
        anchor_radius,
        lip_prior_free: lip_free,
        far_pulled,
        far_pull_weight,
        far_pull_radius,
        pull,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prior_leaves_out_what_is_nearest_a_lip_marker_within_a_spacing() {
        // Markers 1 apart on a line: two lip markers (1, 2), two others (0, 3).
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
        ];
        let lip = [false, true, true, false];
        let vertices = [
            [1.2, 0.3, 0.0], // nearest marker 1, a lip: left out
            [2.0, 0.9, 0.0], // nearest marker 2, within one spacing: left out
            [2.0, 1.5, 0.0], // nearest marker 2, farther than a spacing: held
            [0.2, 0.0, 0.0], // nearest marker 0: held
            [2.6, 0.0, 0.0], // nearest marker 3: held
        ];
        assert_eq!(
            lips_outside_prior(&vertices, &points, &lip, 1.0),
            [true, true, false, false, false]
        );
        // No lip marker (other names): nothing is left out.
        assert!(
            lips_outside_prior(&vertices, &points, &[false; 4], 1.0)
                .iter()
                .all(|&f| !f)
        );
    }
}

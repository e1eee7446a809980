//! The Laplacian deformer: soft positional constraints, normal equations factored once.
//!
//! For the displacement `U = V - V0` (#V × 3) it minimises
//!
//! ```text
//! ||L U||² + Σ_k w_k² |s_k · U - d_k|²
//! ```
//!
//! where `s_k` is constraint k's stencil (a vertex, or three barycentric weights) and
//! `d_k` the displacement of its feature point. Since `L V0 = δ`, this is the seed paper's
//! `||L V - δ||² + Σ w² |v - c|²` written for `U`, which is far better conditioned (the
//! right-hand side no longer cancels) and gives exactly `U = 0` for `d = 0`.
//! The normal matrix `A = LᵀL + Sᵀ W² S` depends on where the constraints sit, not on where
//! they go: it is factored once (sparse Cholesky, faer), and every frame is a solve, or,
//! through [`Deformer::response_basis`], a small dense product.

use std::time::Instant;

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, MatMut};

use rayon::prelude::*;

use crate::core::geom::{self, V3};
use crate::io::mesh;
use crate::solve::basis::ResponseBasis;
use crate::solve::incompressible;
use crate::solve::laplacian::{self, Laplacian, WeightScheme, WeightStats};
use crate::solve::ordering::{self, Ordering};
use crate::solve::{tree_llt, tree_solve};

const IDENTITY: geom::M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A pull toward another linear clone `P d` (see [`Deformer::response_basis_with_prior`]).
/// The field is given up to the solve: it is dropped once it is in the right-hand side.
pub struct Prior<'a> {
    pub field: ResponseBasis,
    pub lambda: f64,
    /// Per welded vertex: does the prior hold it?
    pub held: &'a [bool],
}

/// The prior of [`Deformer::solve_frames`]: per frame the prior's clone at every welded
/// vertex, λ, and the vertices it holds.
pub type FramePrior<'a> = (&'a [Vec<V3>], f64, &'a [bool]);

/// One soft constraint: `Σ_(v, b) b · u_v` should equal the feature point's displacement.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// Welded vertex and its coefficient (1 for a vertex, barycentric weights on a triangle).
    pub stencil: Vec<(u32, f64)>,
    /// Constraint weight `w` (enters the energy squared). Dimensionless: L is row-normalized.
    pub weight: f64,
}

/// What to do with a connected piece of the mesh that no constraint touches.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum UnconstrainedPolicy {
    /// Keep it at rest (zero displacement), with a warning.
    Rest,
    /// Stop with an error.
    Fail,
}

/// Why the system could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error(transparent)]
    Laplacian(#[from] laplacian::LaplacianError),
    #[error(
        "{} of the mesh with no marker ({vertices} vertices, first vertex {first}); map a marker onto each or set `unconstrained: rest`", crate::core::text::count(*pieces, "connected piece")
    )]
    Unconstrained {
        pieces: usize,
        vertices: usize,
        first: u32,
    },
    #[error("no constraint touches the mesh")]
    NoConstraints,
    #[error("constraint {index} is invalid: {message}")]
    BadConstraint { index: usize, message: String },
    #[error("sparse Cholesky failed ({0}): the system is not positive definite")]
    Factor(String),
}

/// Sizes and timings of the setup, for the report.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct DeformerStats {
    pub vertices: usize,
    /// Vertices in the solve (the rest are held at rest).
    pub solved_vertices: usize,
    pub held_vertices: usize,
    pub held_pieces: usize,
    /// Vertices on no usable triangle and under no constraint: held at rest, any policy.
    pub loose_vertices: usize,
    /// Vertices softly held at rest by anchors. [`crate::solve::deform::build`] counts only
    /// those beyond `anchor_beyond` here: the far pull's vertices are counted apart, and
    /// the RBF prior's diagonal terms (every other vertex) not at all.
    pub anchored_vertices: usize,
    /// Vertices under the far pull ([`crate::solve::deform::build`]; 0 elsewhere).
    pub far_pulled_vertices: usize,
    pub nnz_laplacian: usize,
    pub nnz_normal_matrix_lower: usize,
    pub laplacian_s: f64,
    pub assemble_s: f64,
    /// Ordering, symbolic analysis and numeric factorization.
    pub factor_s: f64,
    /// The fill-reducing ordering kept ([`crate::solve::ordering`]).
    pub ordering: Ordering,
    /// Entries of the Cholesky factor.
    pub factor_entries: usize,
    pub weights: WeightStats,
}

/// The factored system of one character.
pub struct Deformer {
    n: usize,
    /// Reduced index → welded vertex.
    active: Vec<u32>,
    llt: Factor,
    /// Constraints with stencils in reduced indices.
    constraints: Vec<Constraint>,
    /// The Laplacian over the reduced vertices, their rest positions and `δ = L V0`:
    /// what [`Deformer::refine_rotations`] needs.
    lap: Laplacian,
    rest: Vec<V3>,
    delta: Vec<V3>,
    /// The incompressible-skin rows, in reduced indices ([`crate::solve::incompressible`]).
    incompressible: Vec<incompressible::Row>,
    pub stats: DeformerStats,
}

impl Deformer {
    /// Builds L for `scheme`, assembles `A = LᵀL + SᵀW²S` and factors it.
    ///
    /// `positions`, `triangles`: the welded rest mesh. Pieces without a constraint are
    /// held at rest or rejected, per `policy`.
    pub fn new(
        positions: &[V3],
        triangles: &[[u32; 3]],
        scheme: WeightScheme,
        constraints: &[Constraint],
        policy: UnconstrainedPolicy,
    ) -> Result<Self, SolveError> {
        Self::with_anchors(positions, triangles, scheme, constraints, &[], 0.0, policy)
    }

    /// Like [`Deformer::new`], plus `anchors`: `(vertex, weight)` pairs softly held at rest
    /// (`w² |u_v|²` is added to the energy), and `tension` μ: the membrane term
    /// `μ Σ_i Σ_(j in N(i)) |w_ij| |u_i − u_j|²` (L's own weights), which turns the bending
    /// energy `|L U|²` into a spline in tension: motion no longer continues linearly past
    /// the last marker (the face's border, the free lip edges), it levels off. Both change
    /// `A` only, not the right-hand side, so the response basis keeps one column per
    /// constraint.
    pub fn with_anchors(
        positions: &[V3],
        triangles: &[[u32; 3]],
        scheme: WeightScheme,
        constraints: &[Constraint],
        anchors: &[(u32, f64)],
        tension: f64,
        policy: UnconstrainedPolicy,
    ) -> Result<Self, SolveError> {
        Self::with_edge_tension(
            positions,
            triangles,
            scheme,
            constraints,
            anchors,
            tension,
            None,
            policy,
        )
    }

    /// Like [`Deformer::with_anchors`], with each edge's tension multiplied by
    /// `edge_tension(a, b)` (welded vertices; the lip line's tension,
    /// [`crate::solve::lip_pull`]).
    #[allow(clippy::too_many_arguments)]
    pub fn with_edge_tension(
        positions: &[V3],
        triangles: &[[u32; 3]],
        scheme: WeightScheme,
        constraints: &[Constraint],
        anchors: &[(u32, f64)],
        tension: f64,
        edge_tension: Option<&(dyn Fn(u32, u32) -> f64 + Sync)>,
        policy: UnconstrainedPolicy,
    ) -> Result<Self, SolveError> {
        let n = positions.len();
        check_constraints(constraints, n)?;
        let Pieces {
            usable,
            degenerate,
            held,
            held_pieces,
            loose,
            reduced_of,
            active,
        } = Pieces::find(positions, triangles, constraints, policy)?;
        let sub_positions: Vec<V3> = active.iter().map(|&v| positions[v as usize]).collect();
        let sub_triangles: Vec<[u32; 3]> = usable
            .iter()
            .filter(|t| reduced_of[t[0] as usize] != u32::MAX)
            .map(|t| t.map(|v| reduced_of[v as usize]))
            .collect();
        let sub_constraints: Vec<Constraint> = constraints
            .iter()
            .map(|c| Constraint {
                stencil: c
                    .stencil
                    .iter()
                    .map(|&(v, b)| (reduced_of[v as usize], b))
                    .collect(),
                weight: c.weight,
            })
            .collect();

        let t0 = Instant::now();
        let mut lap = laplacian::assemble(scheme, &sub_positions, &sub_triangles)?;
        lap.stats.degenerate_triangles += degenerate;
        let laplacian_s = t0.elapsed().as_secs_f64();

        let t0 = Instant::now();
        let mut anchor_diag = vec![0.0; active.len()];
        for &(v, w) in anchors {
            let r = reduced_of.get(v as usize).copied().unwrap_or(u32::MAX);
            if r != u32::MAX && w > 0.0 && w.is_finite() {
                anchor_diag[r as usize] += w * w;
            }
        }
        let anchored = anchor_diag.iter().filter(|&&d| d > 0.0).count();
        let a = match edge_tension {
            Some(f) => normal_matrix_lower_scaled(
                &lap,
                &sub_constraints,
                &anchor_diag,
                tension,
                &|i, j| f(active[i], active[j]),
            ),
            None => normal_matrix_lower(&lap, &sub_constraints, &anchor_diag, tension),
        };
        let assemble_s = t0.elapsed().as_secs_f64();
        let nnz_a = a.val().len();

        let t0 = Instant::now();
        let llt = Factor::new(&a, &sub_positions)?;
        let factor_s = t0.elapsed().as_secs_f64();

        let stats = DeformerStats {
            vertices: n,
            solved_vertices: active.len(),
            held_vertices: held.len(),
            held_pieces,
            loose_vertices: loose,
            anchored_vertices: anchored,
            far_pulled_vertices: 0,
            nnz_laplacian: lap.val.len(),
            nnz_normal_matrix_lower: nnz_a,
            laplacian_s,
            assemble_s,
            factor_s,
            ordering: llt.ordering,
            factor_entries: llt.values.len(),
            weights: lap.stats.clone(),
        };
        let delta = lap.apply(&sub_positions);
        Ok(Self {
            n,
            active,
            llt,
            constraints: sub_constraints,
            lap,
            rest: sub_positions,
            delta,
            incompressible: Vec::new(),
            stats,
        })
    }

    /// Number of constraints (#M).
    pub fn constraint_count(&self) -> usize {
        self.constraints.len()
    }

    /// Right-hand side `Sᵀ W² R` for `cols` columns, `rhs(k, c)` = constraint k, column c.
    fn rhs(&self, cols: usize, value: impl Fn(usize, usize) -> f64) -> Mat<f64> {
        let mut b = Mat::<f64>::zeros(self.active.len(), cols);
        for (k, c) in self.constraints.iter().enumerate() {
            let w2 = c.weight * c.weight;
            for &(v, coef) in &c.stencil {
                for col in 0..cols {
                    b[(v as usize, col)] += w2 * coef * value(k, col);
                }
            }
        }
        b
    }

    fn scatter(&self, x: &Mat<f64>, col: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (r, &v) in self.active.iter().enumerate() {
            out[v as usize] = x[(r, col)];
        }
        out
    }

    /// faer's kernels for every solve from now on (`solve.fast_math`: faster, but the
    /// bytes depend on the CPU), or facebake's fixed-order ones (the default).
    pub fn set_fast_math(&mut self, on: bool) {
        self.llt.fast_math = on;
    }

    /// One frame by forward/backward substitution: `d[k]` is constraint k's displacement.
    /// Returns the displacement of every welded vertex (zero where held at rest).
    pub fn solve_frame(&self, d: &[V3]) -> Vec<V3> {
        assert_eq!(
            d.len(),
            self.constraints.len(),
            "one displacement per constraint"
        );
        let mut x = self.rhs(3, |k, c| d[k][c]);
        self.llt.solve_in_place(x.as_mut());
        let (ux, uy, uz) = (
            self.scatter(&x, 0),
            self.scatter(&x, 1),
            self.scatter(&x, 2),
        );
        (0..self.n).map(|i| [ux[i], uy[i], uz[i]]).collect()
    }

    /// Frames by substitution without a response basis, for many constraints: one solve
    /// with three right-hand sides per frame (`frames[f][k]` constraint k's displacement).
    /// With a prior `(fields, λ, held)`, `fields[f]` the prior's clone of frame f at every
    /// welded vertex, the right-hand side gains `λ² fields[f]` at the held vertices, as
    /// [`Self::response_basis_with_prior`] (same energy, so the same shapes up to
    /// rounding). Returns every welded vertex's displacement per frame.
    pub fn solve_frames(&self, frames: &[Vec<V3>], prior: Option<FramePrior<'_>>) -> Vec<Vec<V3>> {
        for d in frames {
            assert_eq!(
                d.len(),
                self.constraints.len(),
                "one displacement per constraint"
            );
        }
        let cols = 3 * frames.len();
        let mut x = self.rhs(cols, |k, col| frames[col / 3][k][col % 3]);
        if let Some((fields, lambda, held)) = prior {
            assert_eq!(fields.len(), frames.len(), "prior: one field per frame");
            assert_eq!(held.len(), self.n, "prior: one flag per welded vertex");
            let l2 = lambda * lambda;
            for (r, &v) in self.active.iter().enumerate() {
                if held[v as usize] {
                    for col in 0..cols {
                        x[(r, col)] += l2 * fields[col / 3][v as usize][col % 3];
                    }
                }
            }
        }
        // Columns are independent solves: two halves side by side, same bytes.
        let (left, right) = x.as_mut().split_at_col_mut(cols / 2);
        rayon::join(
            || self.llt.solve_in_place(left),
            || self.llt.solve_in_place(right),
        );
        (0..frames.len())
            .map(|f| {
                let mut u = vec![[0.0; 3]; self.n];
                for (r, &v) in self.active.iter().enumerate() {
                    u[v as usize] = [x[(r, 3 * f)], x[(r, 3 * f + 1)], x[(r, 3 * f + 2)]];
                }
                u
            })
            .collect()
    }

    /// Rotation-aware refinement of a solved shape (Sorkine et al. 2004, *Laplacian surface
    /// editing*, with the local rotations of as-rigid-as-possible iterations).
    ///
    /// The plain solve asks every vertex to keep its rest Laplacian coordinate `δ_i`
    /// unrotated, so a part that turns (the lower lip and chin when the jaw opens) shears.
    /// Each iteration fits, per vertex, the rotation `R_i` that best maps its rest one-ring
    /// edges onto the current solution's (weighted by `|L_ij|`, Kabsch) and solves again
    /// with the rotated coordinates, `min ||L U − (R_i − I) δ_i||² + (the same constraint
    /// and anchor terms)`. The system is linear with the same `A`, so the new solution is
    /// the plain one plus a correction: `U = u0 + A⁻¹ Lᵀ r`, `r_i = (R_i − I) δ_i` (three
    /// more columns per iteration, same factorization). `u0` is the plain solution of every
    /// welded vertex (from [`Self::solve_frame`] or the response basis, with or without a
    /// prior); zero motion stays exactly at rest (`R_i = I`).
    pub fn refine_rotations(&self, u0: &[V3], iterations: usize) -> Vec<V3> {
        assert_eq!(u0.len(), self.n, "one displacement per welded vertex");
        let mut shapes = vec![u0.to_vec()];
        self.refine_rotations_batch(&mut shapes, iterations, &mut RefineScratch::default());
        shapes.pop().expect("one shape in, one out")
    }

    /// [`Self::refine_rotations`] of several shapes at once, in place: the rotations are
    /// fitted shape by shape, the corrections `A⁻¹ Lᵀ r` solved together (3 columns a
    /// shape, the factor read once for all of them). Each column's arithmetic is its own,
    /// so neither the cut into batches ([`Self::refine_batch`]) nor the thread count
    /// changes a byte.
    fn refine_rotations_batch(
        &self,
        shapes: &mut [Vec<V3>],
        iterations: usize,
        scratch: &mut RefineScratch,
    ) {
        if iterations == 0 {
            return;
        }
        let m = self.active.len();
        let k = shapes.len();
        let RefineScratch {
            current,
            lt_r,
            rows,
            ..
        } = scratch;
        current.resize_with(k, Vec::new);
        lt_r.resize_with(k, Vec::new);
        current[..k]
            .par_iter_mut()
            .zip(shapes.par_iter())
            .for_each(|(cur, u)| {
                assert_eq!(u.len(), self.n, "one displacement per welded vertex");
                cur.clear();
                cur.extend(self.active.iter().map(|&v| u[v as usize]));
            });
        for _ in 0..iterations {
            // Lᵀ r per shape, r_i = (R_i − I) δ_i.
            current[..k]
                .par_iter()
                .zip(lt_r[..k].par_iter_mut())
                .for_each(|(u, out)| {
                    let r: Vec<V3> = (0..m)
                        .into_par_iter()
                        .map(|i| {
                            let rot = self.local_rotation(i, u);
                            geom::sub(geom::mat_vec(&rot, self.delta[i]), self.delta[i])
                        })
                        .collect();
                    out.clear();
                    out.resize(m, [0.0; 3]);
                    for (i, ri) in r.iter().enumerate() {
                        for e in self.lap.row_ptr[i]..self.lap.row_ptr[i + 1] {
                            let o = &mut out[self.lap.col[e] as usize];
                            for c in 0..3 {
                                o[c] += self.lap.val[e] * ri[c];
                            }
                        }
                    }
                });
            let mut rhs: Vec<&mut [V3]> = lt_r[..k].iter_mut().map(|x| x.as_mut_slice()).collect();
            self.solve_shapes(&mut rhs, rows);
            // The new solution is the plain one plus the correction.
            current[..k]
                .par_iter_mut()
                .zip(shapes.par_iter())
                .zip(lt_r[..k].par_iter())
                .for_each(|((cur, u), d)| {
                    for ((x, &v), d) in cur.iter_mut().zip(&self.active).zip(d) {
                        let plain = u[v as usize];
                        *x = std::array::from_fn(|c| plain[c] + d[c]);
                    }
                });
        }
        current[..k]
            .par_iter()
            .zip(shapes.par_iter_mut())
            .for_each(|(cur, u)| {
                for (&x, &v) in cur.iter().zip(&self.active) {
                    u[v as usize] = x;
                }
            });
    }

    /// `x = A⁻¹ x` for every shape's `x`, 3 columns a shape: the two halves of the shapes
    /// side by side, each in its own `rows` (the solves' layout, filled and read here),
    /// each column's arithmetic the same whichever half it is in.
    fn solve_shapes(&self, xs: &mut [&mut [V3]], rows: &mut [tree_solve::Rows; 2]) {
        let (first, second) = xs.split_at_mut(xs.len().div_ceil(2));
        let [r0, r1] = rows;
        rayon::join(
            || self.solve_shapes_on(first, r0),
            || self.solve_shapes_on(second, r1),
        );
    }

    fn solve_shapes_on(&self, xs: &mut [&mut [V3]], rows: &mut tree_solve::Rows) {
        if xs.is_empty() {
            return;
        }
        let m = self.active.len();
        rows.reshape(m, 3 * xs.len());
        let at = self.llt.position();
        for (i, &r) in at.iter().enumerate() {
            let row = rows.row_mut(r);
            for (s, x) in xs.iter().enumerate() {
                row[3 * s..3 * s + 3].copy_from_slice(&x[i]);
            }
        }
        self.llt.solve_rows(rows);
        for (i, &r) in at.iter().enumerate() {
            let row = rows.row(r);
            for (s, x) in xs.iter_mut().enumerate() {
                x[i] = [row[3 * s], row[3 * s + 1], row[3 * s + 2]];
            }
        }
    }

    /// Shapes per batch in [`Self::refine_all`]: at most 32, fewer on a mesh so large that
    /// their buffers would pass 128 MB (per shape: its 3 columns of right-hand side, padded
    /// to whole tiles, at most 2 vectors' worth; 2 vectors for the rotation step, 7 more for
    /// the incompressible skin's conjugate gradients); of the counts from half that up, the
    /// one whose two halves of right-hand sides fill the solves' tiles best (most shapes a
    /// padded column: at 50k vertices with the skin 10, halves of 15 columns in 16).
    /// Depends on the mesh and the kernel family, not on the thread count; no output does.
    fn refine_batch(&self) -> usize {
        const BUDGET_BYTES: usize = 128 << 20;
        let vectors = 4 + if self.incompressible.is_empty() { 0 } else { 7 };
        let most = (BUDGET_BYTES / (24 * vectors * self.active.len().max(1))).clamp(1, 32);
        let padded = |shapes: usize| tree_solve::padded_cols(3 * shapes.div_ceil(2));
        // Ties go to the larger batch (fewer batches).
        (most.div_ceil(2)..=most)
            .max_by(|&a, &b| (a * padded(b)).cmp(&(b * padded(a))))
            .unwrap_or(most)
    }

    /// Every refinement of one solved shape, in order: the incompressible skin (when the
    /// deformer has its rows), then `rotations` rotation-aware steps ([`Self::refine_all`],
    /// which `bake` and `eval` call, for one shape).
    pub fn refine(&self, u0: &[V3], rotations: usize) -> Vec<V3> {
        self.refine_all(vec![u0.to_vec()], rotations)
            .pop()
            .expect("one shape in, one out")
    }

    /// [`Self::refine`] of many shapes, in order and in place, in batches of
    /// [`Self::refine_batch`] shapes: the incompressible skin, then the rotation steps, each
    /// shape's own arithmetic with the solves of the whole batch together.
    pub fn refine_all(&self, mut shapes: Vec<Vec<V3>>, rotations: usize) -> Vec<Vec<V3>> {
        let mut scratch = RefineScratch::default();
        for chunk in shapes.chunks_mut(self.refine_batch()) {
            self.refine_incompressible_batch(chunk, &mut scratch);
            self.refine_rotations_batch(chunk, rotations, &mut scratch);
        }
        shapes
    }

    /// Sets the incompressible-skin rows (welded indices; rows touching a vertex held out of
    /// the solve are dropped).
    pub fn set_incompressible(&mut self, rows: Vec<incompressible::Row>) {
        let mut reduced = vec![u32::MAX; self.n];
        for (r, &v) in self.active.iter().enumerate() {
            reduced[v as usize] = r as u32;
        }
        self.incompressible = rows
            .into_iter()
            .filter_map(|mut row| {
                for v in &mut row.v {
                    *v = reduced[*v as usize];
                    if *v == u32::MAX {
                        return None;
                    }
                }
                Some(row)
            })
            .collect();
    }

    /// Triangles under the incompressible-skin term.
    pub fn incompressible_rows(&self) -> usize {
        self.incompressible.len()
    }

    /// The incompressible-skin refinement of a solved shape ([`crate::solve::incompressible`]):
    /// the minimizer of the solve's energy plus `Σ_t w_t (c_t · u)²`, from the plain
    /// solution `u0` of every welded vertex. The extra term couples x, y and z; with `K =
    /// A ⊗ I + Q` the correction `v = u − u0` solves `K v = −Q u0`, by conjugate gradients
    /// preconditioned with `A`'s factor (`A` is never needed itself: `A z = r` for `z =
    /// A⁻¹ r`, so `A p` follows `p`'s recurrence). A fixed number of iterations, each one
    /// solve with 3 columns: the same bytes on any thread count.
    pub fn refine_incompressible(&self, u0: &[V3]) -> Vec<V3> {
        assert_eq!(u0.len(), self.n, "one displacement per welded vertex");
        let mut shapes = vec![u0.to_vec()];
        self.refine_incompressible_batch(&mut shapes, &mut RefineScratch::default());
        shapes.pop().expect("one shape in, one out")
    }

    /// [`Self::refine_incompressible`] of several shapes at once, in place: each shape's
    /// conjugate-gradient steps on their own, the preconditioner's solves of all shapes
    /// together (3 columns a shape).
    fn refine_incompressible_batch(&self, shapes: &mut [Vec<V3>], scratch: &mut RefineScratch) {
        if self.incompressible.is_empty() {
            return;
        }
        let m = self.active.len();
        let k = shapes.len();
        let RefineScratch { pcg, rows, .. } = scratch;
        pcg.resize_with(k, Pcg::default);
        let q = |u: &[V3], out: &mut Vec<V3>| {
            out.clear();
            out.resize(m, [0.0; 3]);
            incompressible::apply(&self.incompressible, u, out);
        };
        let dot = |a: &[V3], b: &[V3]| a.iter().zip(b).map(|(x, y)| geom::dot(*x, *y)).sum::<f64>();
        let axpy = |y: &mut [V3], a: f64, x: &[V3]| {
            for (yi, xi) in y.iter_mut().zip(x) {
                *yi = geom::add(*yi, geom::scale(*xi, a));
            }
        };
        // z = A⁻¹ r for every shape still iterating.
        let precondition = |pcg: &mut [Pcg], rows: &mut [tree_solve::Rows; 2]| {
            pcg.par_iter_mut().for_each(|st| st.z.clone_from(&st.r));
            let mut zs: Vec<&mut [V3]> = pcg.iter_mut().map(|st| st.z.as_mut_slice()).collect();
            self.solve_shapes(&mut zs, rows);
        };
        pcg[..k]
            .par_iter_mut()
            .zip(shapes.par_iter())
            .for_each(|(st, u)| {
                assert_eq!(u.len(), self.n, "one displacement per welded vertex");
                st.base.clear();
                st.base.extend(self.active.iter().map(|&v| u[v as usize]));
                q(&st.base, &mut st.r);
                for x in &mut st.r {
                    *x = geom::scale(*x, -1.0);
                }
                st.x.clear();
                st.x.resize(m, [0.0; 3]);
                st.done = false;
            });
        precondition(&mut pcg[..k], rows);
        pcg[..k].par_iter_mut().for_each(|st| {
            st.p.clone_from(&st.z);
            st.ap.clone_from(&st.r);
            st.rz = dot(&st.r, &st.z);
        });
        for it in 0..incompressible::PCG_ITERATIONS {
            let last = it + 1 == incompressible::PCG_ITERATIONS;
            pcg[..k].par_iter_mut().for_each(|st| {
                if st.done || !(st.rz > 0.0) {
                    st.done = true;
                    return;
                }
                q(&st.p, &mut st.kp);
                axpy(&mut st.kp, 1.0, &st.ap);
                let alpha = st.rz / dot(&st.p, &st.kp);
                axpy(&mut st.x, alpha, &st.p);
                if !last {
                    axpy(&mut st.r, -alpha, &st.kp);
                }
            });
            if last {
                break; // the next direction would not be used: one solve fewer
            }
            precondition(&mut pcg[..k], rows);
            pcg[..k].par_iter_mut().for_each(|st| {
                if st.done {
                    return;
                }
                let rz_next = dot(&st.r, &st.z);
                let beta = rz_next / st.rz;
                st.rz = rz_next;
                for i in 0..m {
                    st.p[i] = geom::add(st.z[i], geom::scale(st.p[i], beta));
                    st.ap[i] = geom::add(st.r[i], geom::scale(st.ap[i], beta));
                }
            });
        }
        pcg[..k]
            .par_iter()
            .zip(shapes.par_iter_mut())
            .for_each(|(st, u)| {
                for (i, &v) in self.active.iter().enumerate() {
                    u[v as usize] = geom::add(st.base[i], st.x[i]);
                }
            });
    }

    /// The rotation that best maps reduced vertex `i`'s rest one-ring edges onto those of
    /// `V0 + u` (identity where the one-ring is degenerate).
    fn local_rotation(&self, i: usize, u: &[V3]) -> geom::M3 {
        if u[i] == [0.0; 3]
            && (self.lap.row_ptr[i]..self.lap.row_ptr[i + 1])
                .all(|k| u[self.lap.col[k] as usize] == [0.0; 3])
        {
            return IDENTITY;
        }
        let mut h = [[0.0; 3]; 3];
        let (pi, qi) = (self.rest[i], geom::add(self.rest[i], u[i]));
        for k in self.lap.row_ptr[i]..self.lap.row_ptr[i + 1] {
            let j = self.lap.col[k] as usize;
            if j == i {
                continue;
            }
            let w = self.lap.val[k].abs();
            let a = geom::sub(self.rest[j], pi);
            let b = geom::sub(geom::add(self.rest[j], u[j]), qi);
            for (x, hx) in h.iter_mut().enumerate() {
                for (y, hxy) in hx.iter_mut().enumerate() {
                    *hxy += w * a[x] * b[y];
                }
            }
        }
        geom::rotation_from_covariance(&h).map_or(IDENTITY, |(r, _)| r)
    }

    /// `B = A^-1 Sᵀ W²` (#V × #M), by #M solves: afterwards a frame is `U = B d`.
    pub fn response_basis(&self) -> ResponseBasis {
        self.response_basis_with_prior(None)
    }

    /// With a prior `(P, λ, held)`: the energy gains `λ² Σ_(held i) |u_i − (P d)_i|²` (a pull
    /// toward another linear clone, e.g. RBF's `U = P d`, #V × #M). The deformer must have
    /// been built with every held vertex anchored at weight λ (that puts `λ² I` into `A` for
    /// those rows); the right-hand side gains `λ² P` in the same rows, so
    /// `B = A⁻¹ (Sᵀ W² + λ² P)`: still linear in `d`, still #M solves.
    pub fn response_basis_with_prior(&self, prior: Option<Prior<'_>>) -> ResponseBasis {
        self.response_basis_with(prior, &[])
    }

    /// [`Self::response_basis_with_prior`] and the lip pull's right-hand side,
    /// `q² S_v` per row (its `q²` on the diagonal is among the anchors of `A`).
    pub fn response_basis_with(
        &self,
        prior: Option<Prior<'_>>,
        pull: &[crate::solve::lip_pull::PullRow],
    ) -> ResponseBasis {
        let m = self.constraints.len();
        let mut x = self.rhs(m, |k, col| if k == col { 1.0 } else { 0.0 });
        if let Some(Prior {
            field,
            lambda,
            held,
        }) = prior
        {
            assert_eq!(field.vertices(), self.n, "prior: one row per welded vertex");
            assert_eq!(field.constraints(), m, "prior: one column per constraint");
            assert_eq!(held.len(), self.n, "prior: one flag per welded vertex");
            let l2 = lambda * lambda;
            for (r, &v) in self.active.iter().enumerate() {
                if !held[v as usize] {
                    continue;
                }
                for k in 0..m {
                    x[(r, k)] += l2 * field.get(v as usize, k);
                }
            }
        }
        if !pull.is_empty() {
            let mut reduced = vec![u32::MAX; self.n];
            for (r, &v) in self.active.iter().enumerate() {
                reduced[v as usize] = r as u32;
            }
            for row in pull {
                let r = reduced[row.vertex as usize];
                if r == u32::MAX {
                    continue;
                }
                let q2 = row.weight * row.weight;
                for &(k, s) in &row.field {
                    x[(r as usize, k)] += q2 * s;
                }
            }
        }
        // The columns are independent solves: two halves side by side (each column's
        // arithmetic is the same whichever half it is in, so the bytes do not change).
        let (left, right) = x.as_mut().split_at_col_mut(m / 2);
        rayon::join(
            || self.llt.solve_in_place(left),
            || self.llt.solve_in_place(right),
        );
        // With every vertex in the solve, the reduced rows are the welded ones: no copy
        // (65 MB at 200k vertices, at the bake's peak).
        if self.active.len() == self.n {
            return ResponseBasis::from_mat(x);
        }
        let mut full = Mat::<f64>::zeros(self.n, m);
        for (r, &v) in self.active.iter().enumerate() {
            for k in 0..m {
                full[(v as usize, k)] = x[(r, k)];
            }
        }
        ResponseBasis::from_mat(full)
    }
}

/// Rejects what no solve can use: no constraint, an empty stencil, a weight that is not
/// positive, a vertex out of range or a coefficient that is not finite.
fn check_constraints(constraints: &[Constraint], n: usize) -> Result<(), SolveError> {
    if constraints.is_empty() {
        return Err(SolveError::NoConstraints);
    }
    for (k, c) in constraints.iter().enumerate() {
        let bad = |message: String| SolveError::BadConstraint { index: k, message };
        if c.stencil.is_empty() {
            return Err(bad("empty stencil".into()));
        }
        if !(c.weight.is_finite() && c.weight > 0.0) {
            return Err(bad(format!("weight {} must be positive", c.weight)));
        }
        if let Some(&(v, _)) = c
            .stencil
            .iter()
            .find(|(v, b)| *v as usize >= n || !b.is_finite())
        {
            return Err(bad(format!(
                "stencil vertex {v} out of range or coefficient not finite"
            )));
        }
    }
    Ok(())
}

/// The mesh's pieces as the solve sees them: the usable triangles, the vertices held at
/// rest (pieces without a constraint, and loose vertices), and the active vertices
/// renumbered (`reduced_of`; `u32::MAX` for a held one).
struct Pieces {
    usable: Vec<[u32; 3]>,
    degenerate: usize,
    held: Vec<u32>,
    held_pieces: usize,
    loose: usize,
    reduced_of: Vec<u32>,
    active: Vec<u32>,
}

impl Pieces {
    fn find(
        positions: &[V3],
        triangles: &[[u32; 3]],
        constraints: &[Constraint],
        policy: UnconstrainedPolicy,
    ) -> Result<Self, SolveError> {
        let n = positions.len();
        // Zero-area and repeated-index triangles carry no weights: leave them out before
        // finding pieces, or a sliver could join an unconstrained piece to a constrained
        // one and leave its block of A singular.
        let usable: Vec<[u32; 3]> = triangles
            .iter()
            .filter(|t| {
                !laplacian::is_degenerate(
                    positions[t[0] as usize],
                    positions[t[1] as usize],
                    positions[t[2] as usize],
                )
            })
            .copied()
            .collect();
        let degenerate = triangles.len() - usable.len();
        let mut on_triangle = vec![false; n];
        for t in &usable {
            for &v in t {
                on_triangle[v as usize] = true;
            }
        }
        // Pieces: keep those with a constraint, hold the others at rest.
        let (comp, count) = mesh::components(n, &usable);
        let mut constrained = vec![false; count];
        for c in constraints {
            for &(v, b) in &c.stencil {
                if b != 0.0 {
                    constrained[comp[v as usize] as usize] = true;
                }
            }
        }
        // Loose vertices (on no usable triangle) without a constraint are held at rest
        // whatever the policy: they are not a piece of the surface.
        let loose = (0..n)
            .filter(|&v| !on_triangle[v] && !constrained[comp[v] as usize])
            .count();
        let held: Vec<u32> = (0..n as u32)
            .filter(|&v| on_triangle[v as usize] && !constrained[comp[v as usize] as usize])
            .collect();
        let mut held_comps: Vec<u32> = held.iter().map(|&v| comp[v as usize]).collect();
        held_comps.dedup();
        held_comps.sort_unstable();
        held_comps.dedup();
        let held_pieces = held_comps.len();
        if !held.is_empty() && policy == UnconstrainedPolicy::Fail {
            return Err(SolveError::Unconstrained {
                pieces: held_pieces,
                vertices: held.len(),
                first: held[0],
            });
        }
        let mut reduced_of = vec![u32::MAX; n];
        let mut active = Vec::with_capacity(n - held.len());
        for v in 0..n as u32 {
            if constrained[comp[v as usize] as usize] {
                reduced_of[v as usize] = active.len() as u32;
                active.push(v);
            }
        }
        Ok(Pieces {
            usable,
            degenerate,
            held,
            held_pieces,
            loose,
            reduced_of,
            active,
        })
    }
}

/// Buffers of the batched refinements, kept from one batch to the next (fresh buffers of
/// this size are pages the kernel must zero: a fifth of a 50k-vertex frames bake).
#[derive(Default)]
struct RefineScratch {
    /// Each shape's current solution, reduced rows (the rotation step).
    current: Vec<Vec<V3>>,
    /// Each shape's `Lᵀ r` (the rotation step).
    lt_r: Vec<Vec<V3>>,
    /// Each shape's conjugate-gradient state (the incompressible skin).
    pcg: Vec<Pcg>,
    /// The right-hand sides of the two halves of the shapes, 3 columns a shape, solved in
    /// place.
    rows: [tree_solve::Rows; 2],
}

/// One shape's preconditioned conjugate gradients in [`Deformer::refine_incompressible`]:
/// `base` the plain solution, `x` the correction, `r` the residual, `z = A⁻¹ r`, `p` the
/// direction, `ap = A p` (by recurrence), `kp = K p`.
#[derive(Default)]
struct Pcg {
    base: Vec<V3>,
    x: Vec<V3>,
    r: Vec<V3>,
    z: Vec<V3>,
    p: Vec<V3>,
    ap: Vec<V3>,
    kp: Vec<V3>,
    rz: f64,
    done: bool,
}

/// The normal matrix's sparse Cholesky factor `P A Pᵀ = L Lᵀ`, `P` the cheaper of two
/// fill-reducing orderings ([`crate::solve::ordering`]), always supernodal: the numeric
/// factorization runs independent subtrees side by side ([`tree_llt`]) and the solves are
/// [`tree_solve`]'s, both in one summation order on every CPU and any thread count. The
/// solves run on one thread each, side by side in [`Deformer::response_basis`].
struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    ordering: Ordering,
    /// Solve with faer's kernels (`solve.fast_math`), whose order depends on the CPU.
    fast_math: bool,
}

impl Factor {
    fn new(a: &SparseColMat<usize, f64>, positions: &[V3]) -> Result<Self, SolveError> {
        let failed = |e: &dyn std::fmt::Debug| SolveError::Factor(format!("{e:?}"));
        let (symbolic, ordering) =
            ordering::symbolic_cholesky(a.symbolic(), positions).map_err(|e| failed(&e))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let (SymbolicCholeskyRaw::Supernodal(supernodal), Some(perm)) =
            (symbolic.raw(), symbolic.perm())
        else {
            return Err(failed(
                &"the symbolic factor is not supernodal with an ordering",
            ));
        };
        let permuted = tree_llt::permuted_lower(a.as_ref(), perm);
        tree_llt::factorize(supernodal, permuted.as_ref(), &mut values)
            .ok_or_else(|| failed(&"a supernode's parent comes before it"))?
            .map_err(|e| failed(&e))?;
        Ok(Self {
            symbolic,
            values,
            ordering,
            fast_math: false,
        })
    }

    /// Overwrites `rhs` with `A⁻¹ rhs`.
    fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        if self.fast_math {
            use faer::dyn_stack::{MemBuffer, MemStack};
            let k = rhs.ncols();
            let mut stack = MemBuffer::new(
                self.symbolic
                    .solve_in_place_scratch::<f64>(k, faer::Par::Seq),
            );
            faer::sparse::linalg::cholesky::LltRef::new(&self.symbolic, &self.values)
                .solve_in_place_with_conj(
                    faer::Conj::No,
                    rhs,
                    faer::Par::Seq,
                    MemStack::new(&mut stack),
                );
            return;
        }
        let (SymbolicCholeskyRaw::Supernodal(supernodal), Some(perm)) =
            (self.symbolic.raw(), self.symbolic.perm())
        else {
            unreachable!("checked in Factor::new");
        };
        tree_solve::solve_in_place(supernodal, perm.arrays().0, &self.values, rhs);
    }

    /// Where row `i` of `A` is in the factor's order (the row of [`tree_solve::Rows`]).
    fn position(&self) -> &[usize] {
        self.symbolic
            .perm()
            .expect("checked in Factor::new")
            .arrays()
            .1
    }

    /// Overwrites `rows` (in the factor's order) with `A⁻¹ rows`.
    fn solve_rows(&self, rows: &mut tree_solve::Rows) {
        let SymbolicCholeskyRaw::Supernodal(supernodal) = self.symbolic.raw() else {
            unreachable!("checked in Factor::new");
        };
        if self.fast_math {
            use faer::dyn_stack::{MemBuffer, MemStack};
            use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
            // faer's supernodal solve, which leaves the ordering to its caller: the rows are
            // in the factor's order.
            let mut x = rows.to_mat();
            let mut stack = MemBuffer::new(
                supernodal.solve_in_place_scratch::<f64>(rows.ncols(), faer::Par::Seq),
            );
            SupernodalLltRef::new(supernodal, &self.values).solve_in_place_with_conj(
                faer::Conj::No,
                x.as_mut(),
                faer::Par::Seq,
                MemStack::new(&mut stack),
            );
            rows.copy_from(x.as_ref());
            return;
        }
        tree_solve::solve_rows(supernodal, &self.values, rows);
    }
}

/// Lower triangle of `A = LᵀL + Σ_k w_k² s_k s_kᵀ` (+ `diag_extra` on the diagonal, + the
/// tension's membrane term), CSC, built column by column (Gustavson):
/// `A[:, j] = Σ_r L[r, j] L[r, :]ᵀ + constraint terms`. Also what `bench` times faer's
/// lower-level factorization on.
pub fn normal_matrix_lower(
    lap: &Laplacian,
    constraints: &[Constraint],
    diag_extra: &[f64],
    tension: f64,
) -> SparseColMat<usize, f64> {
    normal_matrix_lower_scaled(lap, constraints, diag_extra, tension, &|_, _| 1.0)
}

/// [`normal_matrix_lower`] with the tension of the edge `(i, j)` (reduced rows)
/// multiplied by `edge(i, j)`.
fn normal_matrix_lower_scaled(
    lap: &Laplacian,
    constraints: &[Constraint],
    diag_extra: &[f64],
    tension: f64,
    edge: &dyn Fn(usize, usize) -> f64,
) -> SparseColMat<usize, f64> {
    let n = lap.n;
    // Column access to L: for each column j, the rows r with L[r, j] != 0, ascending.
    let mut col_count = vec![0usize; n + 1];
    for &j in &lap.col {
        col_count[j as usize + 1] += 1;
    }
    for j in 0..n {
        col_count[j + 1] += col_count[j];
    }
    let mut fill = col_count.clone();
    let mut t_row = vec![0u32; lap.col.len()];
    let mut t_val = vec![0.0; lap.col.len()];
    for r in 0..n {
        for k in lap.row_ptr[r]..lap.row_ptr[r + 1] {
            let j = lap.col[k] as usize;
            t_row[fill[j]] = r as u32;
            t_val[fill[j]] = lap.val[k];
            fill[j] += 1;
        }
    }
    // Constraints touching each vertex.
    let mut touching: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (k, c) in constraints.iter().enumerate() {
        for &(v, b) in &c.stencil {
            touching[v as usize].push((k, b));
        }
    }

    let mut acc = vec![0.0; n];
    let mut seen = vec![usize::MAX; n];
    let mut rows: Vec<usize> = Vec::new();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::new();
    let mut vals = Vec::new();
    col_ptr.push(0);
    for j in 0..n {
        rows.clear();
        let mut add = |i: usize, x: f64, rows: &mut Vec<usize>| {
            if i < j {
                return;
            }
            if seen[i] != j {
                seen[i] = j;
                acc[i] = 0.0;
                rows.push(i);
            }
            acc[i] += x;
        };
        for t in col_count[j]..col_count[j + 1] {
            let (r, lrj) = (t_row[t] as usize, t_val[t]);
            for k in lap.row_ptr[r]..lap.row_ptr[r + 1] {
                add(lap.col[k] as usize, lrj * lap.val[k], &mut rows);
            }
        }
        if diag_extra[j] != 0.0 {
            add(j, diag_extra[j], &mut rows);
        }
        if tension != 0.0 {
            // μ Σ_i Σ_(k in N(i)) |w_ik| |u_i − u_k|²: per undirected edge (i, j) the
            // coefficient |w_ij| + |w_ji| (L's own weights, each row summing to 1).
            for k in lap.row_ptr[j]..lap.row_ptr[j + 1] {
                let i = lap.col[k] as usize;
                if i == j {
                    continue;
                }
                let w_ij = (lap.row_ptr[i]..lap.row_ptr[i + 1])
                    .find(|&q| lap.col[q] as usize == j)
                    .map_or(0.0, |q| lap.val[q].abs());
                let w = tension * (lap.val[k].abs() + w_ij) * edge(i, j);
                add(i, -w, &mut rows);
                add(j, w, &mut rows);
            }
        }
        for &(k, bj) in &touching[j] {
            let c = &constraints[k];
            let w2 = c.weight * c.weight;
            for &(v, bv) in &c.stencil {
                add(v as usize, w2 * bj * bv, &mut rows);
            }
        }
        rows.sort_unstable();
        for &i in &rows {
            row_idx.push(i);
            vals.push(acc[i]);
        }
        col_ptr.push(row_idx.len());
    }
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, vals)
}

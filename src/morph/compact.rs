//! The compact basis (`output.targets: basis`): the fewest morph targets that reproduce
//! every solved frame within a tolerance in mm, found without forming a dense frame.
//!
//! Every solved frame is `U_f = B D_f` (B: #V × #M response basis, D_f: #M × 3 marker
//! displacements), so all frames lie in the range of `I₃ ⊗ B`. With `BᵀB = V Λ Vᵀ` and
//! `Q = B V Λ^-½` (orthonormal columns), frame f has coordinates `e_f = (I₃ ⊗ Λ^½ Vᵀ) d_f`
//! (≤ 3·#M numbers) in the orthonormal basis `I₃ ⊗ Q`, and inner products of frames are
//! inner products of their coordinates. The principal components (uncentered: glTF morph
//! targets have no mean offset) are the eigenvectors W of `Σ_f e_f e_fᵀ`; the first k of
//! them, mapped back through `I₃ ⊗ Q`, are the targets, and a frame's weights are its
//! projections `W_kᵀ e_f`. All of this costs O(F·(3M)²) for F frames, independent of #V.
//!
//! The bound that picks k: the residual of frame f at vertex i is `Σ_{j≥k} p_fj t_ij`
//! (p_f = Wᵀ e_f, t_ij the displacement of vertex i in unit component j), so its length
//! is at most `μ_k |ρ_f|` with `|ρ_f|² = Σ_{j≥k} p_fj²` (a tail sum, no cancellation) and
//! the leverage `μ_k = max_i sqrt(λmax(Σ_{j≥k} t_ij t_ijᵀ))` ≤ 1: the largest share of a
//! residual one vertex can carry. Both are computed once (O(#V·(3M)²), no frame).
//! What storing adds (f32 rounding; at each vertex the shortest deltas summing to less
//! than `zero_below` written as 0; f32 weights) is bounded over all targets and added in.
//! [`max_error`] then measures the true maximum exactly by branch and bound over
//! (frame, vertex) pairs: only pairs whose bound exceeds the worst error found are
//! evaluated (a few percent on a face).
//!
//! glTF weights of a component are signed; Blender clamps shape-key values to their slider
//! range (0..1 unless the first key says otherwise), so weights are mapped to 0..1: target
//! k is scaled by the range of its weights, and the part below zero goes into one extra
//! `offset` target held at weight 1 throughout the animation.

use faer::Mat;
use rayon::prelude::*;

use crate::core::geom::{self, V3};
use crate::morph::deltas::Deltas;
use crate::solve::basis::{FRAMES_PER_CHUNK, ResponseBasis};
use crate::solve::{dense, jacobi};

/// Why a compact basis cannot be made within the recipe's tolerance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BasisError {
    #[error(
        "no basis reproduces every frame within {tolerance_mm:.4} mm: with all {components} components the bound is {bound_mm:.4} mm (output.zero_below_mm too large?)"
    )]
    Unreachable {
        tolerance_mm: f64,
        components: usize,
        bound_mm: f64,
    },
    /// The measured maximum error of what the file plays is over the tolerance: the
    /// bound's guarantee failed (a bug, to be reported).
    #[error(
        "internal error: the compact basis plays a frame {achieved_mm:.4} mm from its solve, over the {tolerance_mm:.4} mm tolerance"
    )]
    Missed { achieved_mm: f64, tolerance_mm: f64 },
}

/// Relative eigenvalue of `BᵀB` below which a direction of marker motion is treated as
/// producing no vertex motion (rank-deficient B, e.g. two markers on one vertex).
const RANK_EPS: f64 = 1e-12;

/// f32 weights: relative rounding of a stored weight in 0..1.
const F32_EPS: f64 = f32::EPSILON as f64;

/// Chunks per parallel batch when streaming frames: bounds memory to a few MB whatever
/// the number of frames, and sums in a fixed order (bytes independent of threads).
const CHUNKS_PER_BATCH: usize = 32;

/// The principal components of a set of solved frames, in response-basis coordinates.
pub struct Analysis {
    /// #M constraints, r = rank of B.
    m: usize,
    r: usize,
    /// `Λ^½ Vᵀ` (r × #M): marker displacements → orthonormal coordinates (per axis).
    to_coords: Mat<f64>,
    /// `V Λ^-½` (#M × r): coordinates → the marker displacements that produce them.
    from_coords: Mat<f64>,
    /// Principal directions W (3r × 3r), columns by decreasing energy.
    components: Mat<f64>,
    /// Energy (sum of squared coordinates over frames) of each component, decreasing.
    pub energy: Vec<f64>,
    /// `max_f |ρ_f(k)|` for k = 0 ..= 3r: the worst frame's L2 residual (mesh units,
    /// over all vertices) when k components are kept.
    pub max_residual: Vec<f64>,
    /// `μ_k` for k = 0 ..= 3r: bounds a vertex's share of a frame's L2 residual when k
    /// components are kept (see [`tail_leverage`]).
    pub leverage: Vec<f64>,
}

/// Vertices per block when forming the components' vertex responses: a block's responses
/// (this many rows × 3 × 3r numbers, ~1.5 MB at 41 markers) stay in cache while every
/// tail sum of the block is formed.
const VERTICES_PER_BLOCK: usize = 512;

/// `μ_k = max_i sqrt(λmax(Σ_{j≥k} t_ij t_ijᵀ))` for k = 0 ..= dim, where `t_ij` is the
/// displacement of vertex i in unit component j. A frame's residual at vertex i is
/// `Σ_{j≥k} p_j t_ij`, whose length is at most `μ_k |p_{≥k}| = μ_k |ρ|` (for any unit
/// direction x, `Σ_j p_j (x·t_ij) ≤ |p| sqrt(xᵀ S_i x)`). μ_0 = max_i |Q_i| ≤ 1.
fn tail_leverage(basis: &ResponseBasis, from_coords: &Mat<f64>, components: &Mat<f64>) -> Vec<f64> {
    use std::sync::atomic::{AtomicU64, Ordering};
    let dim = components.ncols();
    // The largest λmax found so far for each k, shared by the blocks so that most of
    // them only scan traces. Positive f64s order as their bits, and the maximum of exact
    // values does not depend on which block finds it first.
    let best: Vec<AtomicU64> = (0..=dim).map(|_| AtomicU64::new(0)).collect();
    tail_blocks(basis, from_coords, components, 0, |t| {
        let mut acc = vec![[[0.0f64; 3]; 3]; t.nrows()];
        for j in (0..dim).rev() {
            add_component(&mut acc, t, j);
            let floor = f64::from_bits(best[j].load(Ordering::Relaxed));
            let l = largest_eigenvalue(&acc, floor);
            // Only positive values are stored: the bits of -0.0 (or a NaN) would order
            // above every positive value.
            if l > 0.0 {
                best[j].fetch_max(l.to_bits(), Ordering::Relaxed);
            }
        }
    });
    best.iter()
        .map(|b| f64::from_bits(b.load(Ordering::Relaxed)).sqrt())
        .collect()
}

/// `max(floor, max_i λmax(S_i))` over positive semi-definite 3 × 3 matrices, exactly,
/// without the closed form for most of them. For such a matrix, with `q` a third of its
/// trace and `p² = (|S − qI|²_F) / 6`, `λmax = q + 2p cos θ ≤ q + 2p ≤ 3q`; once the one
/// with the largest trace is solved only matrices whose bounds exceed the best value
/// found can beat it. At 200k vertices the plain maximum was 30% of a basis bake's time,
/// one acos and one cos per vertex and component.
fn largest_eigenvalue(s: &[geom::M3], floor: f64) -> f64 {
    let trace = |m: &geom::M3| m[0][0] + m[1][1] + m[2][2];
    let Some(top) = s.iter().max_by(|a, b| trace(a).total_cmp(&trace(b))) else {
        return floor;
    };
    // The margin covers rounding in the bounds and the (tiny, possibly negative) other
    // eigenvalues.
    let margin = 1e-12 * trace(top).abs();
    if trace(top) <= floor - margin {
        return floor;
    }
    let first = geom::sym_max_eigenvalue(top).max(floor);
    let bar = first - margin;
    let upper = |m: &geom::M3| {
        let q = trace(m) / 3.0;
        let off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
        let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * off;
        q + 2.0 * (p2 / 6.0).sqrt()
    };
    s.iter()
        .filter(|m| trace(m) > bar && upper(m) > bar)
        .map(geom::sym_max_eigenvalue)
        .fold(first, f64::max)
}

/// Per vertex `sqrt(λmax(Σ_{j≥k} t_ij t_ijᵀ))`: the leverage of each vertex with k
/// components kept.
fn vertex_leverage(basis: &ResponseBasis, a: &Analysis, k: usize) -> Vec<f64> {
    let dim = a.components.ncols();
    tail_blocks(basis, &a.from_coords, &a.components, k, |t| {
        let mut acc = vec![[[0.0f64; 3]; 3]; t.nrows()];
        for j in (k..dim).rev() {
            add_component(&mut acc, t, j - k);
        }
        acc.iter()
            .map(|m| geom::sym_max_eigenvalue(m).max(0.0).sqrt())
            .collect::<Vec<f64>>()
    })
    .concat()
}

/// `S_i += t_ij t_ijᵀ` for the block's vertices, `t` being a block from [`tail_blocks`]
/// and `j` the component's column block in it.
fn add_component(acc: &mut [geom::M3], t: &Mat<f64>, j: usize) {
    let (cx, cy, cz) = vec3_columns(t, j);
    for (s, ((&x, &y), &z)) in acc.iter_mut().zip(cx.iter().zip(cy).zip(cz)) {
        let v = [x, y, z];
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] += v[a] * v[b];
            }
        }
    }
}

/// Columns `3k`, `3k + 1`, `3k + 2` of a block (x, y and z of its k-th field).
fn vec3_columns(t: &Mat<f64>, k: usize) -> (&[f64], &[f64], &[f64]) {
    (
        t.col_as_slice(3 * k),
        t.col_as_slice(3 * k + 1),
        t.col_as_slice(3 * k + 2),
    )
}

/// Maps `per_block(T)` over blocks of [`VERTICES_PER_BLOCK`] vertices in
/// parallel, in vertex order: `T` (block rows × 3 (dim − k)) holds the displacements of
/// the block's vertices in unit components k .. dim, column `3 (j − k) + c` being
/// coordinate c in component j. Nothing of the size of the mesh is formed.
fn tail_blocks<T: Send>(
    basis: &ResponseBasis,
    from_coords: &Mat<f64>,
    components: &Mat<f64>,
    k: usize,
    per_block: impl Fn(&Mat<f64>) -> T + Sync,
) -> Vec<T> {
    let r = from_coords.ncols();
    let dim = components.ncols();
    // Column 3(j - k) + c: coordinate block c of component j.
    let w = Mat::<f64>::from_fn(r, 3 * (dim - k), |row, col| {
        components[((col % 3) * r + row, k + col / 3)]
    });
    let n = basis.vertices();
    (0..n.div_ceil(VERTICES_PER_BLOCK))
        .into_par_iter()
        .map(|b| {
            let i0 = b * VERTICES_PER_BLOCK;
            let q = basis.times(i0..n.min(i0 + VERTICES_PER_BLOCK), from_coords);
            let mut t = Mat::<f64>::zeros(q.nrows(), w.ncols());
            dense::matmul(t.as_mut(), q.as_ref(), w.as_ref());
            per_block(&t)
        })
        .collect()
}

/// Coordinates of a chunk of frames: 3r × #frames (x block, y block, z block).
fn coords(to_coords: &Mat<f64>, chunk: &[&[V3]]) -> Mat<f64> {
    let (r, m, nf) = (to_coords.nrows(), to_coords.ncols(), chunk.len());
    let d = Mat::<f64>::from_fn(m, 3 * nf, |j, col| chunk[col / 3][j][col % 3]);
    let mut e = Mat::<f64>::zeros(r, 3 * nf);
    dense::matmul(e.as_mut(), to_coords.as_ref(), d.as_ref());
    Mat::from_fn(3 * r, nf, |row, f| e[(row % r, 3 * f + row / r)])
}

/// Maps `per_chunk` over fixed chunks of frames in parallel, in bounded batches, and
/// returns the results in frame order.
fn stream<T: Send>(frames: &[&[V3]], per_chunk: impl Fn(&[&[V3]]) -> T + Sync) -> Vec<T> {
    let batch = FRAMES_PER_CHUNK * CHUNKS_PER_BATCH;
    let mut out = Vec::with_capacity(frames.len().div_ceil(FRAMES_PER_CHUNK));
    for b in frames.chunks(batch) {
        let part: Vec<T> = b.par_chunks(FRAMES_PER_CHUNK).map(&per_chunk).collect();
        out.extend(part);
    }
    out
}

/// Eigen-decomposition of a symmetric matrix, eigenvalues decreasing: cyclic Jacobi, the
/// same bits on every CPU.
fn eigen_desc(a: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    jacobi::eigen_desc(a)
}

impl Analysis {
    /// Number of components available (3 × rank of B).
    pub fn dimension(&self) -> usize {
        3 * self.r
    }

    /// Per frame: its first `k` component weights and its L2 residual `|ρ_f(k)|`.
    pub fn project(&self, frames: &[&[V3]], k: usize) -> (Vec<f64>, Vec<f64>) {
        let dim = self.dimension();
        let parts = stream(frames, |chunk| {
            let e = coords(&self.to_coords, chunk);
            let mut p = Mat::<f64>::zeros(dim, chunk.len());
            dense::matmul(p.as_mut(), self.components.transpose(), e.as_ref());
            let mut w = Vec::with_capacity(chunk.len() * k);
            let mut rho = Vec::with_capacity(chunk.len());
            for f in 0..chunk.len() {
                w.extend((0..k).map(|j| p[(j, f)]));
                rho.push((k..dim).map(|j| p[(j, f)] * p[(j, f)]).sum::<f64>().sqrt());
            }
            (w, rho)
        });
        let mut w = Vec::with_capacity(frames.len() * k);
        let mut rho = Vec::with_capacity(frames.len());
        for (a, b) in parts {
            w.extend(a);
            rho.extend(b);
        }
        (w, rho)
    }

    /// The marker displacements (#M × 3) whose response is `Σ_j c_j · component_j`.
    pub fn pattern(&self, coefficients: &[(usize, f64)]) -> Vec<V3> {
        let r = self.r;
        let mut out = vec![[0.0; 3]; self.m];
        for &(j, c) in coefficients {
            for axis in 0..3 {
                for (i, o) in out.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for q in 0..r {
                        s += self.from_coords[(i, q)] * self.components[(axis * r + q, j)];
                    }
                    o[axis] += c * s;
                }
            }
        }
        out
    }
}

/// Principal components of `frames` (each #M constraint displacements) through `basis`.
pub fn analyse(basis: &ResponseBasis, frames: &[&[V3]]) -> Analysis {
    let m = basis.constraints();
    let gram = basis.gram();
    let g = Mat::<f64>::from_fn(m, m, |i, j| gram[i * m + j]);
    let (lambda, v) = eigen_desc(&g);
    let top = lambda.first().copied().unwrap_or(0.0).max(0.0);
    let r = lambda.iter().take_while(|&&l| l > RANK_EPS * top).count();
    let to_coords = Mat::<f64>::from_fn(r, m, |q, i| lambda[q].sqrt() * v[(i, q)]);
    let from_coords = Mat::<f64>::from_fn(m, r, |i, q| v[(i, q)] / lambda[q].sqrt());
    // Σ_f e_f e_fᵀ, summed chunk by chunk in frame order.
    let dim = 3 * r;
    let parts = stream(frames, |chunk| {
        let e = coords(&to_coords, chunk);
        let mut c = Mat::<f64>::zeros(dim, dim);
        dense::matmul(c.as_mut(), e.as_ref(), e.transpose());
        c
    });
    let mut cov = Mat::<f64>::zeros(dim, dim);
    for c in parts {
        cov += c;
    }
    let (energy, components) = eigen_desc(&cov);
    let leverage = tail_leverage(basis, &from_coords, &components);
    let mut a = Analysis {
        m,
        r,
        to_coords,
        from_coords,
        components,
        energy: energy.iter().map(|&e| e.max(0.0)).collect(),
        max_residual: Vec::new(),
        leverage,
    };
    // The worst frame's residual for every k, from tail sums of its squared projections.
    let tails = stream(frames, |chunk| {
        let e = coords(&a.to_coords, chunk);
        let mut p = Mat::<f64>::zeros(dim, chunk.len());
        dense::matmul(p.as_mut(), a.components.transpose(), e.as_ref());
        let mut worst = vec![0.0f64; dim + 1];
        for f in 0..chunk.len() {
            let mut tail = 0.0;
            for k in (0..dim).rev() {
                tail += p[(k, f)] * p[(k, f)];
                worst[k] = worst[k].max(tail);
            }
        }
        worst
    });
    let mut worst = vec![0.0f64; dim + 1];
    for t in tails {
        for (w, x) in worst.iter_mut().zip(t) {
            *w = w.max(x);
        }
    }
    a.max_residual = worst.iter().map(|x| x.sqrt()).collect();
    a
}

/// What the compact basis must meet.
#[derive(Debug, Clone, Copy)]
pub struct BasisOptions {
    /// Largest per-vertex distance between a played frame and the solved frame (mesh units).
    pub tolerance: f64,
    /// A vertex whose deltas over all targets sum to less than this is stored as 0.
    pub zero_below: f64,
}

/// The chosen basis: targets, their weights per frame, and per-frame error bounds.
pub struct CompactBasis {
    /// Principal components kept.
    pub components: usize,
    /// Whether the last target is the offset (weight 1 in every key).
    pub offset: bool,
    /// Marker displacements (#M × 3) whose response is each target (scaled, offset last).
    pub patterns: Vec<Vec<V3>>,
    /// Target displacements of the welded vertices (`B` times each pattern, still
    /// vertices zeroed), sparse: only the vertices a target moves are stored.
    pub targets: Vec<Deltas>,
    /// Weights, frame-major (#F × #targets), in 0..1.
    pub weights: Vec<f64>,
    /// Per frame: a bound on the largest per-vertex error of the played frame (truncation
    /// + storage + f32 weights), before key reduction.
    pub bounds: Vec<f64>,
    /// Largest displacement of each stored target (for key reduction and its bound).
    pub target_max: Vec<f64>,
    /// Energy share of the frames the kept components hold (uncentered), 0..1.
    pub energy_kept: f64,
    /// `max_f |ρ_f(k)|`: the worst frame's L2 residual over all vertices.
    pub max_l2_residual: f64,
    /// `μ_k`: the largest share of a frame's L2 residual one vertex can carry.
    pub leverage: f64,
    /// Bound on what storing adds to any vertex of any frame (f32, zeroed deltas).
    pub storage_bound: f64,
    /// Each target in the orthonormal coordinates (3r numbers).
    target_coords: Vec<Vec<f64>>,
    /// Per frame: its truncation residual `|ρ_f|` (L2 over all vertices).
    pub rho: Vec<f64>,
}

/// Target names: `pc_00`, `pc_01`, …, and `pc_offset`.
pub fn target_names(b: &CompactBasis) -> Vec<String> {
    let mut names: Vec<String> = (0..b.components).map(|k| format!("pc_{k:02}")).collect();
    if b.offset {
        names.push("pc_offset".into());
    }
    names
}

/// The fewest components (with their weights and storage) whose per-frame error bound is
/// within `opts.tolerance` for every frame. The targets are as the file must store them
/// (write them with no further zeroing).
pub fn choose(
    basis: &ResponseBasis,
    frames: &[&[V3]],
    opts: BasisOptions,
) -> Result<(CompactBasis, Analysis), BasisError> {
    let a = analyse(basis, frames);
    let dim = a.dimension();
    let total: f64 = a.energy.iter().sum();
    // Truncation alone must fit; storage is checked on the built targets.
    let mut k = (0..=dim)
        .find(|&k| a.leverage[k] * a.max_residual[k] <= opts.tolerance)
        .unwrap_or(dim);
    loop {
        let b = build(basis, &a, frames, k, opts);
        let worst = b.bounds.iter().copied().fold(0.0, f64::max);
        if worst <= opts.tolerance {
            let energy_kept = if total > 0.0 {
                a.energy[..k].iter().sum::<f64>() / total
            } else {
                1.0
            };
            return Ok((CompactBasis { energy_kept, ..b }, a));
        }
        if k == dim {
            return Err(BasisError::Unreachable {
                tolerance_mm: opts.tolerance * 1e3,
                components: dim,
                bound_mm: worst * 1e3,
            });
        }
        k += 1;
    }
}

fn build(
    basis: &ResponseBasis,
    a: &Analysis,
    frames: &[&[V3]],
    k: usize,
    opts: BasisOptions,
) -> CompactBasis {
    let (w, rho) = a.project(frames, k);
    let nf = frames.len();
    // Sign: the larger excursion positive; range → scale; the part below 0 → offset.
    let mut lo = vec![0.0f64; k];
    let mut hi = vec![0.0f64; k];
    for f in 0..nf {
        for j in 0..k {
            lo[j] = lo[j].min(w[f * k + j]);
            hi[j] = hi[j].max(w[f * k + j]);
        }
    }
    let sign: Vec<f64> = (0..k)
        .map(|j| if -lo[j] > hi[j] { -1.0 } else { 1.0 })
        .collect();
    let (lo, scale): (Vec<f64>, Vec<f64>) = (0..k)
        .map(|j| {
            let (l, h) = if sign[j] > 0.0 {
                (lo[j], hi[j])
            } else {
                (-hi[j], -lo[j])
            };
            let s = h - l;
            (l, if s > 0.0 { s } else { 1.0 })
        })
        .unzip();
    let offset = lo.iter().any(|&l| l < 0.0);
    let mut mix: Vec<Vec<(usize, f64)>> = (0..k).map(|j| vec![(j, sign[j] * scale[j])]).collect();
    if offset {
        mix.push((0..k).map(|j| (j, sign[j] * lo[j])).collect());
    }
    let patterns: Vec<Vec<V3>> = mix.iter().map(|c| a.pattern(c)).collect();
    let target_coords: Vec<Vec<f64>> = mix
        .iter()
        .map(|c| {
            (0..a.dimension())
                .map(|row| c.iter().map(|&(j, x)| x * a.components[(row, j)]).sum())
                .collect()
        })
        .collect();
    let (targets, per_vertex_max, target_max) = form_targets(basis, &patterns, opts.zero_below);
    let nt = targets.len();
    let mut weights = Vec::with_capacity(nf * nt);
    for f in 0..nf {
        weights.extend((0..k).map(|j| (sign[j] * w[f * k + j] - lo[j]) / scale[j]));
        if offset {
            weights.push(1.0);
        }
    }
    // f32 rounds a weight by 2⁻²⁴ (× the target's largest delta); the deltas' own
    // rounding is in `per_vertex_max`.
    let storage = per_vertex_max + F32_EPS / 2.0 * target_max.iter().sum::<f64>();
    let bounds = (0..nf).map(|f| a.leverage[k] * rho[f] + storage).collect();

    CompactBasis {
        components: k,
        offset,
        patterns,
        targets,
        weights,
        bounds,
        target_max,
        energy_kept: 0.0,
        max_l2_residual: a.max_residual[k],
        leverage: a.leverage[k],
        storage_bound: storage,
        target_coords,
        rho,
    }
}

/// The targets `B p_t`, one per pattern, formed in blocks of [`VERTICES_PER_BLOCK`]
/// vertices in parallel: each block's deltas are formed, the short ones zeroed
/// ([`zero_short_deltas`]), and only the moved vertices kept. Storage: at each vertex the
/// shortest deltas whose lengths sum to less than `zero_below` are stored as 0 (still
/// regions become sparse); with every weight in 0..1 that moves the vertex by less than
/// `zero_below`. Returns the targets, the largest per-vertex error zeroing and f32
/// rounding add, and each target's largest delta as stored. Nothing of the size of the
/// mesh times the targets is formed (the dense targets were 523 MB at 200k vertices and
/// 108 targets); the bytes do not depend on the thread count.
fn form_targets(
    basis: &ResponseBasis,
    patterns: &[Vec<V3>],
    zero_below: f64,
) -> (Vec<Deltas>, f64, Vec<f64>) {
    let (n, m, nt) = (basis.vertices(), basis.constraints(), patterns.len());
    // Column 3t + c: coordinate c of pattern t.
    let p = Mat::<f64>::from_fn(m, 3 * nt, |j, col| patterns[col / 3][j][col % 3]);
    struct Block {
        worst: f64,
        target_max: Vec<f64>,
        /// The block's moved vertices and their deltas, target after target: target t's
        /// are `index[start[t]..start[t + 1]]`.
        start: Vec<usize>,
        index: Vec<u32>,
        value: Vec<V3>,
    }
    let blocks: Vec<Block> = (0..n.div_ceil(VERTICES_PER_BLOCK))
        .into_par_iter()
        .map(|b| {
            let i0 = b * VERTICES_PER_BLOCK;
            let mut t = basis.times(i0..n.min(i0 + VERTICES_PER_BLOCK), &p);
            let worst = zero_short_deltas(&mut t, zero_below);
            let mut block = Block {
                worst,
                target_max: vec![0.0; nt],
                start: Vec::with_capacity(nt + 1),
                index: Vec::new(),
                value: Vec::new(),
            };
            for k in 0..nt {
                block.start.push(block.index.len());
                let (x, y, z) = vec3_columns(&t, k);
                for (i, ((&x, &y), &z)) in x.iter().zip(y).zip(z).enumerate() {
                    let d = [x, y, z];
                    if d != [0.0; 3] {
                        block.target_max[k] = block.target_max[k].max(geom::norm(d));
                        block.index.push((i0 + i) as u32);
                        block.value.push(d);
                    }
                }
            }
            block.start.push(block.index.len());
            block
        })
        .collect();
    let worst = blocks.iter().map(|b| b.worst).fold(0.0, f64::max);
    let target_max = (0..nt)
        .map(|k| blocks.iter().map(|b| b.target_max[k]).fold(0.0, f64::max))
        .collect();
    let targets = (0..nt)
        .into_par_iter()
        .map(|k| {
            let range = |b: &Block| b.start[k]..b.start[k + 1];
            let count = blocks.iter().map(|b| range(b).len()).sum();
            let (mut index, mut value) = (Vec::with_capacity(count), Vec::with_capacity(count));
            for b in &blocks {
                index.extend_from_slice(&b.index[range(b)]);
                value.extend_from_slice(&b.value[range(b)]);
            }
            Deltas::Sparse {
                len: n,
                index,
                value,
            }
        })
        .collect();
    (targets, worst, target_max)
}

/// Zeroes, at each vertex (row) of a block of targets (column `3t + c` coordinate c of
/// target t), the shortest deltas whose lengths sum to less than `zero_below`. Returns
/// the largest per-vertex error this and f32 rounding of the kept deltas (2⁻²⁴ of a
/// length) add.
fn zero_short_deltas(block: &mut Mat<f64>, zero_below: f64) -> f64 {
    let (len, nt) = (block.nrows(), block.ncols() / 3);
    let half_ulp = F32_EPS / 2.0;
    // lengths[i * nt + t]
    let mut lengths = vec![0.0f64; len * nt];
    for t in 0..nt {
        let (x, y, z) = vec3_columns(block, t);
        for (i, ((&x, &y), &z)) in x.iter().zip(y).zip(z).enumerate() {
            lengths[i * nt + t] = geom::norm([x, y, z]);
        }
    }
    // Which (vertex, target) deltas to zero, `drop[i * nt + t]`: found vertex by vertex,
    // applied column by column. The block is column-major, so zeroing a vertex's deltas
    // in place touched 3 × nt cache lines: 0.8 s of CPU at 200k vertices and 108 targets,
    // against 0.2 s this way.
    let mut drop = vec![false; len * nt];
    let mut short: Vec<(f64, usize)> = Vec::with_capacity(nt);
    let mut worst = 0.0f64;
    for i in 0..len {
        let l = &lengths[i * nt..(i + 1) * nt];
        let (mut kept, mut short_sum) = (0.0, 0.0);
        short.clear();
        for (t, &x) in l.iter().enumerate() {
            if x < zero_below {
                short.push((x, t));
                short_sum += x;
            } else {
                kept += x;
            }
        }
        // The dropped deltas are a prefix of the deltas sorted by length (once one is
        // kept every longer one is), all of them shorter than zero_below: only those are
        // sorted, and not even they when all of them fit.
        let mut err = 0.0;
        if short_sum < zero_below {
            for &(x, t) in &short {
                err += x;
                drop[i * nt + t] = true;
            }
        } else {
            short.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            for &(x, t) in &short {
                if err + x >= zero_below {
                    kept += x;
                } else {
                    err += x;
                    drop[i * nt + t] = true;
                }
            }
        }
        worst = worst.max(err + half_ulp * kept);
    }
    for t in 0..nt {
        for c in 0..3 {
            let col = block.col_as_slice_mut(3 * t + c);
            for (i, x) in col.iter_mut().enumerate() {
                if drop[i * nt + t] {
                    *x = 0.0;
                }
            }
        }
    }
    worst
}

/// How [`max_error`] established the maximum.
#[derive(Debug, Clone, Copy, Default)]
pub struct Measured {
    /// Largest per-vertex error over every frame (mesh units).
    pub max: f64,
    /// Frames evaluated at every vertex.
    pub dense_frames: usize,
    /// (frame, vertex) pairs evaluated, of #F × #V.
    pub pairs: u64,
}

/// The largest per-vertex distance, over every frame, between the solved frame `B d_f`
/// and the frame played with weights `played(f)` (one per target), computed exactly in
/// the orthonormal coordinates; what storing the targets adds (`storage_bound`) is not
/// included. Branch and bound: vertex i of frame f can be off by at most
/// `μ_i |ρ_f| + key[f]` (μ_i its leverage, ρ_f the frame's truncation residual, `key[f]`
/// a bound on what the played weights change). The frames of largest bound are evaluated
/// at every vertex first; then every frame is streamed in chunks, evaluated only at the
/// vertices whose bound exceeds the worst error found so far (a few percent of a face:
/// the residual sits where markers pull). Skipped pairs cannot exceed the result, so it
/// is the exact maximum.
pub fn max_error(
    basis: &ResponseBasis,
    a: &Analysis,
    cb: &CompactBasis,
    frames: &[&[V3]],
    played: &(dyn Fn(usize) -> Vec<f64> + Sync),
    key: &[f64],
) -> Measured {
    let (r, n, nf) = (a.r, basis.vertices(), frames.len());
    let lev = vertex_leverage(basis, a, cb.components);
    let lev_max = lev.iter().copied().fold(0.0, f64::max);
    let frame_bound = |f: usize| lev_max * cb.rho[f] + key[f];
    // Targets in coordinates: 3r × #targets.
    let nt = cb.target_coords.len();
    let tc = Mat::<f64>::from_fn(3 * r, nt, |row, t| cb.target_coords[t][row]);
    // The chunk's residuals in coordinates: 3r × chunk (solved minus played).
    let residual = |chunk: &[usize]| -> Mat<f64> {
        let ds: Vec<&[V3]> = chunk.iter().map(|&f| frames[f]).collect();
        let mut e = coords(&a.to_coords, &ds);
        let ws: Vec<Vec<f64>> = chunk.iter().map(|&f| played(f)).collect();
        let w = Mat::<f64>::from_fn(nt, chunk.len(), |t, j| ws[j][t]);
        e -= dense::product(tc.as_ref(), w.as_ref());
        e
    };
    // The largest residual length of frames `e` at the vertices whose rows of Q are `qs`.
    let max_len = |qs: &Mat<f64>, e: &Mat<f64>| -> f64 {
        let nc = e.ncols();
        let mut len2 = vec![0.0f64; qs.nrows() * nc];
        for axis in 0..3 {
            let mut y = Mat::<f64>::zeros(qs.nrows(), nc);
            dense::matmul(y.as_mut(), qs.as_ref(), e.subrows(axis * r, r));
            for j in 0..nc {
                for i in 0..qs.nrows() {
                    len2[j * qs.nrows() + i] += y[(i, j)] * y[(i, j)];
                }
            }
        }
        len2.into_iter().fold(0.0, f64::max).sqrt()
    };
    // Rows of Q = B V Λ^-½, a block of vertices at a time (nothing of the mesh's size).
    let blocks = n.div_ceil(VERTICES_PER_BLOCK);
    let q_block = |b: usize| {
        let i0 = b * VERTICES_PER_BLOCK;
        basis.times(i0..n.min(i0 + VERTICES_PER_BLOCK), &a.from_coords)
    };
    let mut out = Measured::default();
    // 1. The frames of largest bound, densely.
    let mut order: Vec<usize> = (0..nf).collect();
    order.sort_by(|&x, &y| frame_bound(y).total_cmp(&frame_bound(x)).then(x.cmp(&y)));
    let top: Vec<usize> = order.iter().copied().take(FRAMES_PER_CHUNK).collect();
    if !top.is_empty() {
        let e = residual(&top);
        out.max = (0..blocks)
            .into_par_iter()
            .map(|b| max_len(&q_block(b), &e))
            .reduce(|| 0.0, f64::max);
        out.dense_frames = top.len();
        out.pairs = (top.len() * n) as u64;
    }
    // 2. Every other frame, at the vertices that could still exceed the maximum.
    let key_max = key.iter().copied().fold(0.0, f64::max);
    let rho_max = cb.rho.iter().copied().fold(0.0, f64::max);
    // The rows of Q at those vertices, r numbers each, in vertex order.
    let hot: Vec<f64> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let i0 = b * VERTICES_PER_BLOCK;
            let rows = n.min(i0 + VERTICES_PER_BLOCK) - i0;
            let hot: Vec<usize> = (0..rows)
                .filter(|&i| lev[i0 + i] * rho_max + key_max > out.max)
                .collect();
            if hot.is_empty() {
                return Vec::new();
            }
            let q = q_block(b);
            let q = &q;
            hot.iter()
                .flat_map(|&i| (0..r).map(move |j| q[(i, j)]))
                .collect::<Vec<f64>>()
        })
        .flatten()
        .collect();
    let hot_count = hot.len() / r.max(1);
    let qh = Mat::<f64>::from_fn(hot_count, r, |i, j| hot[i * r + j]);
    let mut done = vec![false; nf];
    for &f in &top {
        done[f] = true;
    }
    let rest: Vec<usize> = (0..nf).filter(|&f| !done[f]).collect();
    for b in rest.chunks(FRAMES_PER_CHUNK * CHUNKS_PER_BATCH) {
        let worst = out.max;
        let todo: Vec<usize> = b
            .iter()
            .copied()
            .filter(|&f| frame_bound(f) > worst)
            .collect();
        let errs: Vec<f64> = todo
            .par_chunks(FRAMES_PER_CHUNK)
            .map(|chunk| max_len(&qh, &residual(chunk)))
            .collect();
        out.pairs += (todo.len() * hot_count) as u64;
        out.max = errs.into_iter().fold(out.max, f64::max);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// A smooth-ish random response basis (n × m) and frames of rank ~3 plus small noise.
    fn case(n: usize, m: usize, frames: usize, noise_amp: f64) -> (ResponseBasis, Vec<Vec<V3>>) {
        let mut s = 7;
        let b: Vec<f64> = (0..n * m)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                let d = (i as f64 / n as f64 - j as f64 / m as f64).abs();
                // The last fifth barely moves (like vertices held at rest).
                let still = if i * 5 >= 4 * n { 1e-4 } else { 1.0 };
                still * ((-8.0 * d).exp() + 0.05 * noise(&mut s))
            })
            .collect();
        let shapes: Vec<Vec<V3>> = (0..3)
            .map(|_| {
                (0..m)
                    .map(|_| [0, 1, 2].map(|_| 0.01 * noise(&mut s)))
                    .collect()
            })
            .collect();
        let fr = (0..frames)
            .map(|f| {
                let t = f as f64 / frames as f64;
                let a = [(6.0 * t).sin(), (11.0 * t).cos(), t * t];
                (0..m)
                    .map(|j| {
                        [0, 1, 2].map(|c| {
                            (0..3).map(|q| a[q] * shapes[q][j][c]).sum::<f64>()
                                + noise_amp * noise(&mut s)
                        })
                    })
                    .collect()
            })
            .collect();
        (ResponseBasis::from_col_major(n, m, &b), fr)
    }

    fn dense_targets(cb: &CompactBasis) -> Vec<Vec<V3>> {
        cb.targets.iter().map(|t| t.dense().into_owned()).collect()
    }

    /// Brute force: every frame formed densely, played with the exact weights.
    fn dense_max_error(basis: &ResponseBasis, frames: &[&[V3]], cb: &CompactBasis) -> f64 {
        let nt = cb.targets.len();
        let targets = dense_targets(cb);
        frames
            .iter()
            .enumerate()
            .map(|(f, d)| {
                let u = basis.apply(d);
                (0..u.len())
                    .map(|i| {
                        let mut p = [0.0; 3];
                        for t in 0..nt {
                            p = geom::add(p, geom::scale(targets[t][i], cb.weights[f * nt + t]));
                        }
                        geom::norm(geom::sub(p, u[i]))
                    })
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn basis_meets_its_tolerance_and_the_measured_maximum_is_exact() {
        let (basis, fr) = case(300, 8, 500, 2e-5);
        let frames: Vec<&[V3]> = fr.iter().map(Vec::as_slice).collect();
        let mut last_k = usize::MAX;
        for tol in [1e-5, 1e-4, 1e-3, 1e-2] {
            let opts = BasisOptions {
                tolerance: tol,
                zero_below: 0.0,
            };
            let (cb, a) = choose(&basis, &frames, opts).unwrap();
            assert!(cb.bounds.iter().all(|&b| b <= tol), "bound over {tol}");
            assert!(
                cb.weights
                    .iter()
                    .all(|w| (-1e-12..=1.0 + 1e-12).contains(w))
            );
            let dense = dense_max_error(&basis, &frames, &cb);
            assert!(dense <= tol, "{dense} > {tol}");
            // The targets are B times their patterns, and target_max their largest delta.
            for (t, u) in dense_targets(&cb).iter().enumerate() {
                let want = basis.apply(&cb.patterns[t]);
                for (a, b) in u.iter().zip(&want) {
                    assert!(geom::dist(*a, *b) <= 1e-12 * cb.target_max[t].max(1e-300));
                }
                let max = u.iter().map(|&d| geom::norm(d)).fold(0.0, f64::max);
                assert_eq!(cb.target_max[t], max);
            }
            let nt = cb.targets.len();
            let played = |f: usize| cb.weights[f * nt..(f + 1) * nt].to_vec();
            let got = max_error(&basis, &a, &cb, &frames, &played, &vec![0.0; frames.len()]);
            assert!(
                (got.max - dense).abs() <= 1e-12 + 1e-9 * dense,
                "branch and bound {} vs dense {dense}",
                got.max
            );
            assert!(
                cb.components <= last_k,
                "a larger tolerance needs no more targets"
            );
            last_k = cb.components;
        }
        // Rank 3 motion + noise of 2e-5: 1e-3 needs at most the 3 shapes' components.
        let opts = BasisOptions {
            tolerance: 1e-3,
            zero_below: 0.0,
        };
        assert!(choose(&basis, &frames, opts).unwrap().0.components <= 3);
    }

    #[test]
    fn zeroed_deltas_stay_within_the_storage_bound() {
        let (basis, fr) = case(200, 6, 100, 0.0);
        let frames: Vec<&[V3]> = fr.iter().map(Vec::as_slice).collect();
        let opts = BasisOptions {
            tolerance: 1e-4,
            zero_below: 2e-5,
        };
        let (cb, a) = choose(&basis, &frames, opts).unwrap();
        assert!(
            cb.targets.iter().any(|t| t.stored().len() < t.len()),
            "something is zeroed (and not stored)"
        );
        assert!(cb.storage_bound <= 2e-5 * (1.0 + 1e-6));
        let dense = dense_max_error(&basis, &frames, &cb);
        let nt = cb.targets.len();
        let played = |f: usize| cb.weights[f * nt..(f + 1) * nt].to_vec();
        let exact = max_error(&basis, &a, &cb, &frames, &played, &vec![0.0; frames.len()]).max;
        assert!(
            dense <= exact + cb.storage_bound,
            "{dense} vs {exact} + {}",
            cb.storage_bound
        );
        assert!(dense <= 1e-4);
    }

    #[test]
    fn zeroing_short_deltas_is_the_plain_sort_of_every_vertex() {
        // 40 targets over 300 vertices, lengths spread over 1e-7 .. 1e-2 so that some
        // vertices drop everything, some nothing, most a few.
        let mut seed = 99u64;
        let targets: Vec<Vec<V3>> = (0..40)
            .map(|_| {
                (0..300)
                    .map(|_| {
                        let scale = 10f64.powf(-7.0 + 5.0 * (0.5 + 0.5 * noise(&mut seed)));
                        [0, 1, 2].map(|_| scale * noise(&mut seed))
                    })
                    .collect()
            })
            .collect();
        let zero_below = 2e-5;
        // The plain rule: sort every vertex's deltas, drop while the sum stays below.
        let mut plain = targets.clone();
        let mut plain_worst = 0.0f64;
        for i in 0..300 {
            let mut len: Vec<(f64, usize)> =
                (0..40).map(|t| (geom::norm(targets[t][i]), t)).collect();
            len.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let (mut err, mut kept) = (0.0, 0.0);
            for (l, t) in len {
                if err + l >= zero_below {
                    kept += l;
                } else {
                    err += l;
                    plain[t][i] = [0.0; 3];
                }
            }
            plain_worst = plain_worst.max(err + F32_EPS / 2.0 * kept);
        }
        // One block, vertex per row, column 3t + c.
        let mut block = Mat::<f64>::from_fn(300, 120, |i, col| targets[col / 3][i][col % 3]);
        let worst = zero_short_deltas(&mut block, zero_below);
        let fast: Vec<Vec<V3>> = (0..40)
            .map(|t| {
                (0..300)
                    .map(|i| [0, 1, 2].map(|c| block[(i, 3 * t + c)]))
                    .collect()
            })
            .collect();
        assert_eq!(fast, plain);
        assert!((worst - plain_worst).abs() <= 1e-15 * plain_worst);
        assert!(plain.iter().flatten().any(|&d| d == [0.0; 3]));
        assert!(plain.iter().flatten().any(|&d| d != [0.0; 3]));
    }

    #[test]
    fn the_pruned_largest_eigenvalue_is_the_plain_maximum() {
        // Sums of outer products (positive semi-definite), of very different sizes.
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for scale_spread in [1.0f64, 10.0, 1e3] {
            let s: Vec<geom::M3> = (0..2000)
                .map(|i| {
                    let mut m = [[0.0; 3]; 3];
                    for _ in 0..(1 + i % 4) {
                        let w = scale_spread.powf(next() + 0.5);
                        let t = [next() * w, next() * w, next() * w];
                        for a in 0..3 {
                            for b in 0..3 {
                                m[a][b] += t[a] * t[b];
                            }
                        }
                    }
                    m
                })
                .collect();
            let plain = s.iter().map(geom::sym_max_eigenvalue).fold(0.0, f64::max);
            assert_eq!(largest_eigenvalue(&s, 0.0), plain, "spread {scale_spread}");
            // A floor from elsewhere: below the maximum it changes nothing, above it wins.
            assert_eq!(largest_eigenvalue(&s, 0.5 * plain), plain);
            assert_eq!(largest_eigenvalue(&s, 2.0 * plain), 2.0 * plain);
            // Split in blocks, each starting from the best of the blocks before.
            let blocked = s
                .chunks(97)
                .fold(0.0, |best, b| largest_eigenvalue(b, best).max(best));
            assert_eq!(blocked, plain);
        }
        assert_eq!(largest_eigenvalue(&[], 0.0), 0.0);
        assert_eq!(largest_eigenvalue(&[], 3.0), 3.0);
    }
}

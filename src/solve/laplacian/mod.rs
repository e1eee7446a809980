//! Mesh Laplacians for the deformation energy.
//!
//! Every scheme produces directed edge weights `w_ij` (one file each, same signature);
//! [`assemble`] turns them into the row-normalized Laplacian
//!
//! ```text
//! L = I - D^-1 W,   D = diag(sum_j w_ij),   so (L V)_i = v_i - sum_j (w_ij / d_i) v_j
//! ```
//!
//! Rows sum to zero (L·1 = 0) and L is not symmetric in general. This is the seed paper's
//! form and the Python peer's (`shared/peers`), so results can be compared number for number.

pub mod cotangent;
pub mod mean_value;
pub mod uniform;

pub use crate::core::geom::{DEGENERATE_AREA_RATIO, DEGENERATE_F32_ULPS, is_degenerate};
use rayon::prelude::*;

use crate::core::geom::V3;

/// Edge-weight scheme of the Laplacian.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum WeightScheme {
    /// Floater's mean-value weights, the seed paper's "convex" weights: always positive.
    Convex,
    /// Cotangent weights (Meyer et al.): can go negative at obtuse angles.
    Cotangent,
    /// Uniform (graph) weights: 1 per neighbour.
    Uniform,
}

impl WeightScheme {
    pub fn as_str(self) -> &'static str {
        match self {
            WeightScheme::Convex => "convex",
            WeightScheme::Cotangent => "cotangent",
            WeightScheme::Uniform => "uniform",
        }
    }
}

/// What a scheme saw while computing weights (reported to the user).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct WeightStats {
    /// Triangles with (near) zero area or a zero-length edge: skipped.
    pub degenerate_triangles: usize,
    /// Triangles with an angle above 90 degrees.
    pub obtuse_triangles: usize,
    /// Undirected edges whose summed weight is negative (cotangent only).
    pub negative_edge_weights: usize,
    /// Number of distinct directed weights.
    pub weights: usize,
    pub min_weight: f64,
    pub max_weight: f64,
}

/// A sparse, row-normalized Laplacian in CSR form (#V × #V).
#[derive(Debug, Clone, PartialEq)]
pub struct Laplacian {
    pub n: usize,
    /// Row pointers: #V + 1.
    pub row_ptr: Vec<usize>,
    /// Column index of each entry, ascending within a row (the diagonal included).
    pub col: Vec<u32>,
    /// Entry values: 1 on the diagonal, -w_ij / d_i off it.
    pub val: Vec<f64>,
    pub scheme: WeightScheme,
    pub stats: WeightStats,
}

/// Why a Laplacian could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LaplacianError {
    /// A row's weights sum to zero or less, so it cannot be normalized.
    #[error(
        "{count} vertices (first: {first}) have a non-positive sum of {scheme} weights; row normalization is undefined (try `weights: convex`)"
    )]
    NonPositiveRow {
        scheme: &'static str,
        count: usize,
        first: u32,
    },
}

/// Directed weights of `scheme`: `(i, j, w_ij)`, one entry per triangle corner
/// contribution (duplicates are summed by [`assemble`]).
pub fn weights(
    scheme: WeightScheme,
    positions: &[V3],
    triangles: &[[u32; 3]],
    stats: &mut WeightStats,
) -> Vec<(u32, u32, f64)> {
    match scheme {
        WeightScheme::Convex => mean_value::weights(positions, triangles, stats),
        WeightScheme::Cotangent => cotangent::weights(positions, triangles, stats),
        WeightScheme::Uniform => uniform::weights(positions, triangles, stats),
    }
}

/// Builds `L = I - D^-1 W` over `n` vertices.
///
/// Vertices with no neighbour (no triangle) get an identity row. The caller removes
/// unconstrained pieces before the solve; see `solve`.
pub fn assemble(
    scheme: WeightScheme,
    positions: &[V3],
    triangles: &[[u32; 3]],
) -> Result<Laplacian, LaplacianError> {
    let n = positions.len();
    let mut stats = WeightStats::default();
    let mut w = weights(scheme, positions, triangles, &mut stats);
    // Deterministic order, then sum duplicates. The sort is stable (equal keys keep
    // their order, so duplicates are summed in triangle order) on any number of threads.
    w.par_sort_by_key(|&(i, j, _)| (i, j));
    let mut merged: Vec<(u32, u32, f64)> = Vec::with_capacity(w.len());
    for (i, j, x) in w {
        match merged.last_mut() {
            Some(last) if last.0 == i && last.1 == j => last.2 += x,
            _ => merged.push((i, j, x)),
        }
    }
    stats.weights = merged.len();
    stats.min_weight = merged.iter().map(|e| e.2).fold(f64::INFINITY, f64::min);
    stats.max_weight = merged.iter().map(|e| e.2).fold(f64::NEG_INFINITY, f64::max);
    if merged.is_empty() {
        stats.min_weight = 0.0;
        stats.max_weight = 0.0;
    }
    if scheme == WeightScheme::Cotangent {
        // Cotangent weights are symmetric: count each undirected edge once.
        stats.negative_edge_weights = merged.iter().filter(|e| e.0 < e.1 && e.2 < 0.0).count();
    }

    let mut row_sum = vec![0.0; n];
    let mut has_nbr = vec![false; n];
    for &(i, _, x) in &merged {
        row_sum[i as usize] += x;
        has_nbr[i as usize] = true;
    }
    let bad: Vec<u32> = (0..n as u32)
        .filter(|&i| has_nbr[i as usize] && !(row_sum[i as usize] > 0.0))
        .collect();
    if let Some(&first) = bad.first() {
        return Err(LaplacianError::NonPositiveRow {
            scheme: scheme.as_str(),
            count: bad.len(),
            first,
        });
    }

    let mut row_ptr = Vec::with_capacity(n + 1);
    let mut col = Vec::with_capacity(merged.len() + n);
    let mut val = Vec::with_capacity(merged.len() + n);
    row_ptr.push(0);
    let mut k = 0;
    for i in 0..n as u32 {
        let d = row_sum[i as usize];
        let mut diag_done = false;
        while k < merged.len() && merged[k].0 == i {
            let (_, j, x) = merged[k];
            if !diag_done && j > i {
                col.push(i);
                val.push(1.0);
                diag_done = true;
            }
            if j != i {
                col.push(j);
                val.push(-x / d);
            }
            k += 1;
        }
        if !diag_done {
            col.push(i);
            val.push(1.0);
        }
        row_ptr.push(col.len());
    }
    Ok(Laplacian {
        n,
        row_ptr,
        col,
        val,
        scheme,
        stats,
    })
}

impl Laplacian {
    /// `L X` for an #V × 3 field.
    pub fn apply(&self, x: &[V3]) -> Vec<V3> {
        (0..self.n)
            .map(|i| {
                let mut acc = [0.0; 3];
                for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let xj = x[self.col[k] as usize];
                    for c in 0..3 {
                        acc[c] += self.val[k] * xj[c];
                    }
                }
                acc
            })
            .collect()
    }

    /// Entry `(i, j)` (zero when not stored).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        match self.col[r.clone()].binary_search(&(j as u32)) {
            Ok(k) => self.val[r.start + k],
            Err(_) => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fan of 6 triangles around vertex 0 plus an outer ring: a small bumpy disk.
    pub(crate) fn bumpy_disk() -> (Vec<V3>, Vec<[u32; 3]>) {
        let mut p = vec![[0.0, 0.0, 0.3]];
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::PI / 3.0 + 0.1 * k as f64;
            p.push([a.cos(), a.sin(), 0.05 * k as f64]);
        }
        let t = (0..6)
            .map(|k| [0, 1 + k as u32, 1 + ((k + 1) % 6) as u32])
            .collect();
        (p, t)
    }

    #[test]
    fn rows_sum_to_zero_for_every_scheme() {
        let (p, t) = bumpy_disk();
        for s in [
            WeightScheme::Convex,
            WeightScheme::Cotangent,
            WeightScheme::Uniform,
        ] {
            let l = assemble(s, &p, &t).unwrap();
            let ones = vec![[1.0, 1.0, 1.0]; p.len()];
            for r in l.apply(&ones) {
                for c in r {
                    assert!(c.abs() < 1e-14, "{s:?}: L·1 = {c}");
                }
            }
        }
    }

    #[test]
    fn uniform_row_is_one_over_valence() {
        let (p, t) = bumpy_disk();
        let l = assemble(WeightScheme::Uniform, &p, &t).unwrap();
        for j in 1..=6 {
            assert!((l.get(0, j) + 1.0 / 6.0).abs() < 1e-15);
        }
        // boundary vertex 1: neighbours 0, 2, 6
        assert!((l.get(1, 0) + 1.0 / 3.0).abs() < 1e-15);
    }
}

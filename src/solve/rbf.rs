//! RBF expression cloning (Noh & Neumann 2001), the seed paper's other baseline.
//!
//! The marker displacements are interpolated over the target by radial basis functions
//! centred at the feature points plus an affine term:
//!
//! ```text
//! u(x) = Σ_j λ_j φ(|x - p_j|) + a0 + A x,     u(p_j) = d_j exactly.
//! ```
//!
//! Like the Laplacian solve this is linear in the displacements: `U = R d` with
//! `R = E M^-1[:, :m]` precomputed, so frames cost the same dense product.

use faer::Mat;
use rayon::prelude::*;

use crate::core::geom::{V3, dist};
use crate::solve::basis::ResponseBasis;
use crate::solve::{dense, lu};

/// Radial kernel.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum RbfKernel {
    /// `sqrt(r² + s_j²)`, `s_j` = distance from centre j to its nearest other centre
    /// (Noh & Neumann's choice).
    Multiquadric,
    /// `r³`.
    Cubic,
    /// `r² log r`.
    ThinPlate,
    /// `r`.
    Linear,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RbfError {
    #[error("RBF needs at least 4 feature points not all in one plane, got {0}")]
    TooFewCentres(usize),
    #[error("feature points {0} and {1} coincide; RBF interpolation is singular")]
    Coincident(usize, usize),
    #[error("the RBF system is singular (feature points coplanar?)")]
    Singular,
}

fn phi(kernel: RbfKernel, r: f64, s: f64) -> f64 {
    match kernel {
        RbfKernel::Multiquadric => (r * r + s * s).sqrt(),
        RbfKernel::Cubic => r * r * r,
        RbfKernel::ThinPlate => {
            if r > 0.0 {
                r * r * r.ln()
            } else {
                0.0
            }
        }
        RbfKernel::Linear => r,
    }
}

/// The #V × #M response of `vertices` to unit displacements of the `centres`.
pub fn response_basis(
    vertices: &[V3],
    centres: &[V3],
    kernel: RbfKernel,
) -> Result<ResponseBasis, RbfError> {
    let m = centres.len();
    let (sys, width) = system(centres, kernel)?;
    let mut rhs = Mat::<f64>::zeros(m + 4, m);
    for k in 0..m {
        rhs[(k, k)] = 1.0;
    }
    let coef = solve_checked(&sys, &rhs, 1.0)?;
    Ok(ResponseBasis::from_mat(evaluate(
        vertices, centres, &width, kernel, &coef,
    )))
}

/// The RBF clone of each frame (`frames[f][j]` centre j's displacement) at every vertex,
/// without the #V × #M basis: one solve with three right-hand sides per frame. What
/// [`response_basis`] gives times each frame, up to rounding.
pub fn interpolate_frames(
    vertices: &[V3],
    centres: &[V3],
    kernel: RbfKernel,
    frames: &[Vec<V3>],
) -> Result<Vec<Vec<V3>>, RbfError> {
    let m = centres.len();
    let (sys, width) = system(centres, kernel)?;
    let mut rhs = Mat::<f64>::zeros(m + 4, 3 * frames.len());
    let mut largest = 0.0f64;
    for (f, d) in frames.iter().enumerate() {
        assert_eq!(d.len(), m, "one displacement per centre");
        for (k, dk) in d.iter().enumerate() {
            for c in 0..3 {
                rhs[(k, 3 * f + c)] = dk[c];
                largest = largest.max(dk[c].abs());
            }
        }
    }
    let coef = solve_checked(&sys, &rhs, largest)?;
    let u = evaluate(vertices, centres, &width, kernel, &coef);
    Ok((0..frames.len())
        .map(|f| {
            (0..vertices.len())
                .map(|i| [u[(i, 3 * f)], u[(i, 3 * f + 1)], u[(i, 3 * f + 2)]])
                .collect()
        })
        .collect())
}

/// The interpolation system (m + 4 square: kernel block and affine terms) and each
/// centre's width (its nearest other centre).
fn system(centres: &[V3], kernel: RbfKernel) -> Result<(Mat<f64>, Vec<f64>), RbfError> {
    let m = centres.len();
    if m < 4 {
        return Err(RbfError::TooFewCentres(m));
    }
    // Per-centre width: nearest other centre.
    let mut width = vec![f64::INFINITY; m];
    for i in 0..m {
        for j in 0..m {
            if i != j {
                let d = dist(centres[i], centres[j]);
                if d == 0.0 {
                    return Err(RbfError::Coincident(i.min(j), i.max(j)));
                }
                width[i] = width[i].min(d);
            }
        }
    }
    let size = m + 4;
    let mut sys = Mat::<f64>::zeros(size, size);
    for i in 0..m {
        for j in 0..m {
            sys[(i, j)] = phi(kernel, dist(centres[i], centres[j]), width[j]);
        }
        let q = [1.0, centres[i][0], centres[i][1], centres[i][2]];
        for (c, &x) in q.iter().enumerate() {
            sys[(i, m + c)] = x;
            sys[(m + c, i)] = x;
        }
    }
    Ok((sys, width))
}

/// `sys⁻¹ rhs`, refused when singular: non-finite, or a residual above 1e-6 of `scale`
/// (the right-hand side's largest entry).
fn solve_checked(sys: &Mat<f64>, rhs: &Mat<f64>, scale: f64) -> Result<Mat<f64>, RbfError> {
    let coef = lu::solve(sys, rhs);
    // A singular system shows up as non-finite coefficients or a poor residual.
    let resid = dense::product(sys.as_ref(), coef.as_ref()) - rhs;
    let worst = (0..rhs.nrows())
        .flat_map(|i| (0..rhs.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| resid[(i, j)].abs())
        .fold(0.0, f64::max);
    if !worst.is_finite() || worst > 1e-6 * scale {
        return Err(RbfError::Singular);
    }
    Ok(coef)
}

/// `E coef`, E (#V × (m + 4)) the kernel and affine terms at each vertex: formed and
/// multiplied in blocks of rows, side by side (E is never whole: 72 MB at 200k vertices).
/// Each row's arithmetic is the same in any block, so the bytes do not depend on the
/// thread count.
fn evaluate(
    vertices: &[V3],
    centres: &[V3],
    width: &[f64],
    kernel: RbfKernel,
    coef: &Mat<f64>,
) -> Mat<f64> {
    const ROWS: usize = 4096;
    let m = centres.len();
    let size = m + 4;
    let n = vertices.len();
    let mut r = Mat::<f64>::zeros(n, coef.ncols());
    r.as_mut()
        .par_row_chunks_mut(ROWS)
        .enumerate()
        .for_each(|(b, out)| {
            let i0 = b * ROWS;
            let e = Mat::<f64>::from_fn(out.nrows(), size, |i, j| {
                let v = vertices[i0 + i];
                if j < m {
                    phi(kernel, dist(v, centres[j]), width[j])
                } else if j == m {
                    1.0
                } else {
                    v[j - m - 1]
                }
            });
            dense::matmul(out, e.as_ref(), coef.as_ref());
        });
    r
}

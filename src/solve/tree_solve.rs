//! Solves with the supernodal Cholesky factor `P A Pᵀ = L Lᵀ`: `A⁻¹ B` for a block of
//! right-hand sides, in one summation order on every CPU.
//!
//! The right-hand sides are held row-major (one row per unknown, its columns side by
//! side), so SIMD lanes run across the columns, which are independent. Forward: supernode
//! by supernode ascending; row i's value is its right-hand side less `l_ij x_j` for
//! every j < i in ascending j (fused, `mul_add`), then divided by the pivot. Backward:
//! supernodes descending; row j's value less `l_ij x_i` for every i > j in descending i,
//! then divided by the pivot. Blocked: a supernode's columns in chunks of [`CHUNK`], the
//! triangle inside a chunk column by column, the rows below a chunk (and the supernode's
//! off-diagonal rows) by the register-tiled kernel of [`crate::solve::dense`], which keeps
//! each output's order; compiled per kernel family ([`crate::solve::simd`]) from one
//! body, so neither the family nor the blocking changes a bit.

use faer::MatMut;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

use crate::solve::dense::{Cols, dispatch, gemm_order};
use crate::solve::simd::{Family, family};

/// Overwrites `rhs` (n × k) with `A⁻¹ rhs`, `values` the factor of `symbolic` under the
/// ordering `forward` (`(P x)[i] = x[forward[i]]`).
pub fn solve_in_place(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    forward: &[usize],
    values: &[f64],
    rhs: MatMut<'_, f64>,
) {
    solve_in_place_with(family(), symbolic, forward, values, rhs);
}

/// [`solve_in_place`] with the given family.
pub fn solve_in_place_with(
    fam: Family,
    symbolic: &SymbolicSupernodalCholesky<usize>,
    forward: &[usize],
    values: &[f64],
    mut rhs: MatMut<'_, f64>,
) {
    let (n, k) = (rhs.nrows(), rhs.ncols());
    assert_eq!(n, symbolic.nrows());
    assert_eq!(forward.len(), n);
    if n == 0 || k == 0 {
        return;
    }
    let mut w = vec![0.0; n * k];
    for c in 0..k {
        let col = rhs.rb().col(c);
        for (i, &f) in forward.iter().enumerate() {
            w[i * k + c] = col[f];
        }
    }
    dispatch!((fam) solve_body(symbolic, values, &mut w, k));
    for c in 0..k {
        let mut col = rhs.rb_mut().col_mut(c);
        for (i, &f) in forward.iter().enumerate() {
            col[f] = w[i * k + c];
        }
    }
}

/// Columns of a supernode per chunk of the blocked solves.
const CHUNK: usize = 32;

#[inline(always)]
fn solve_body<const MR: usize, const NR: usize>(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    values: &[f64],
    w: &mut [f64],
    k: usize,
) {
    // A few right-hand sides (a frame's 3) fill a narrower register better.
    if k <= 4 {
        blocked::<4, 8>(symbolic, values, w, k);
    } else {
        blocked::<MR, NR>(symbolic, values, w, k);
    }
}

#[inline(always)]
fn blocked<const MR: usize, const NR: usize>(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    values: &[f64],
    w: &mut [f64],
    k: usize,
) {
    let ns = symbolic.n_supernodes();
    let begin = symbolic.supernode_begin();
    let end = |s: usize| begin.get(s + 1).copied().unwrap_or(symbolic.nrows());
    let col_ptr_val = symbolic.col_ptr_for_val();
    let pattern = |s: usize| {
        let start = symbolic.col_ptr_for_row_idx()[s];
        &symbolic.row_idx()[start..start + symbolic.nnz_per_super()[s]]
    };
    let widest = symbolic.nnz_per_super().iter().copied().max().unwrap_or(0);
    // The off-diagonal rows of one supernode, gathered (row-major, k wide).
    let mut g = vec![0.0; widest * k];
    for s in 0..ns {
        let (s_start, s_ncols, pat) = (begin[s], end(s) - begin[s], pattern(s));
        let s_nrows = s_ncols + pat.len();
        let l = &values[col_ptr_val[s]..col_ptr_val[s + 1]];
        let diag = &mut w[s_start * k..(s_start + s_ncols) * k];
        let mut j0 = 0;
        while j0 < s_ncols {
            let j1 = (j0 + CHUNK).min(s_ncols);
            for j in j0..j1 {
                let col = &l[j * s_nrows..(j + 1) * s_nrows];
                let (head, below) = diag.split_at_mut((j + 1) * k);
                let xj = &mut head[j * k..];
                let d = col[j];
                for v in xj.iter_mut() {
                    *v /= d;
                }
                for i in j + 1..j1 {
                    let nl = -col[i];
                    for (t, &xv) in below[(i - j - 1) * k..(i - j) * k].iter_mut().zip(&*xj) {
                        *t = xv.mul_add(nl, *t);
                    }
                }
            }
            if j1 < s_ncols {
                let (done, rest) = diag.split_at_mut(j1 * k);
                gemm_order::<MR, NR, false, false>(
                    rest,
                    k,
                    Cols {
                        data: &done[j0 * k..],
                        ld: k,
                    },
                    Cols {
                        data: &l[j1 + j0 * s_nrows..],
                        ld: s_nrows,
                    },
                    (k, s_ncols - j1, j1 - j0),
                    None,
                );
            }
            j0 = j1;
        }
        if !pat.is_empty() {
            let g = &mut g[..pat.len() * k];
            for (t, &r) in g.chunks_exact_mut(k).zip(pat) {
                t.copy_from_slice(&w[r * k..(r + 1) * k]);
            }
            gemm_order::<MR, NR, false, false>(
                g,
                k,
                Cols {
                    data: &w[s_start * k..(s_start + s_ncols) * k],
                    ld: k,
                },
                Cols {
                    data: &l[s_ncols..],
                    ld: s_nrows,
                },
                (k, pat.len(), s_ncols),
                None,
            );
            for (t, &r) in g.chunks_exact(k).zip(pat) {
                w[r * k..(r + 1) * k].copy_from_slice(t);
            }
        }
    }
    for s in (0..ns).rev() {
        let (s_start, s_ncols, pat) = (begin[s], end(s) - begin[s], pattern(s));
        let s_nrows = s_ncols + pat.len();
        let l = &values[col_ptr_val[s]..col_ptr_val[s + 1]];
        if !pat.is_empty() {
            let g = &mut g[..pat.len() * k];
            for (t, &r) in g.chunks_exact_mut(k).zip(pat) {
                t.copy_from_slice(&w[r * k..(r + 1) * k]);
            }
            gemm_order::<MR, NR, true, true>(
                &mut w[s_start * k..(s_start + s_ncols) * k],
                k,
                Cols { data: g, ld: k },
                Cols {
                    data: &l[s_ncols..],
                    ld: s_nrows,
                },
                (k, s_ncols, pat.len()),
                None,
            );
        }
        let diag = &mut w[s_start * k..(s_start + s_ncols) * k];
        for chunk in (0..s_ncols.div_ceil(CHUNK)).rev() {
            let j0 = chunk * CHUNK;
            let j1 = (j0 + CHUNK).min(s_ncols);
            if j1 < s_ncols {
                let (head, solved) = diag.split_at_mut(j1 * k);
                gemm_order::<MR, NR, true, true>(
                    &mut head[j0 * k..],
                    k,
                    Cols {
                        data: solved,
                        ld: k,
                    },
                    Cols {
                        data: &l[j1 + j0 * s_nrows..],
                        ld: s_nrows,
                    },
                    (k, j1 - j0, s_ncols - j1),
                    None,
                );
            }
            for j in (j0..j1).rev() {
                let col = &l[j * s_nrows..(j + 1) * s_nrows];
                let (head, below) = diag.split_at_mut((j + 1) * k);
                let xj = &mut head[j * k..];
                for i in (j + 1..j1).rev() {
                    let nl = -col[i];
                    for (a, &t) in xj.iter_mut().zip(&below[(i - j - 1) * k..(i - j) * k]) {
                        *a = t.mul_add(nl, *a);
                    }
                }
                let d = col[j];
                for v in xj.iter_mut() {
                    *v /= d;
                }
            }
        }
    }
}

/// The order of [`solve_in_place`] written out element by element, unblocked, in
/// scalar code: what every family and blocking must give bit for bit.
#[cfg(test)]
pub(crate) fn reference(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    forward: &[usize],
    values: &[f64],
    mut rhs: MatMut<'_, f64>,
) {
    let (n, k) = (rhs.nrows(), rhs.ncols());
    let begin = symbolic.supernode_begin();
    let end = |s: usize| begin.get(s + 1).copied().unwrap_or(n);
    let col_ptr_val = symbolic.col_ptr_for_val();
    let pattern = |s: usize| {
        let start = symbolic.col_ptr_for_row_idx()[s];
        &symbolic.row_idx()[start..start + symbolic.nnz_per_super()[s]]
    };
    // Row of storage index i of supernode s.
    let row = |s: usize, i: usize| {
        let nc = end(s) - begin[s];
        if i < nc {
            begin[s] + i
        } else {
            pattern(s)[i - nc]
        }
    };
    for c in 0..k {
        let mut x: Vec<f64> = forward.iter().map(|&f| rhs[(f, c)]).collect();
        let ns = symbolic.n_supernodes();
        for s in 0..ns {
            let nc = end(s) - begin[s];
            let nr = nc + pattern(s).len();
            let l = &values[col_ptr_val[s]..];
            for j in 0..nc {
                let xj = x[begin[s] + j] / l[j * nr + j];
                x[begin[s] + j] = xj;
                for i in j + 1..nr {
                    let r = row(s, i);
                    x[r] = xj.mul_add(-l[j * nr + i], x[r]);
                }
            }
        }
        for s in (0..ns).rev() {
            let nc = end(s) - begin[s];
            let nr = nc + pattern(s).len();
            let l = &values[col_ptr_val[s]..];
            for j in (0..nc).rev() {
                let mut a = x[begin[s] + j];
                for i in (j + 1..nr).rev() {
                    a = x[row(s, i)].mul_add(-l[j * nr + i], a);
                }
                x[begin[s] + j] = a / l[j * nr + j];
            }
        }
        for (i, &f) in forward.iter().enumerate() {
            rhs[(f, c)] = x[i];
        }
    }
}

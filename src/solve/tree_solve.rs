//! Solves with the supernodal Cholesky factor `P A Pᵀ = L Lᵀ`: `A⁻¹ B` for a block of
//! right-hand sides, in one summation order on every CPU.
//!
//! The right-hand sides are held row-major (one row per unknown, its columns side by
//! side), so SIMD lanes run across the columns, which are independent. Forward: supernode
//! by supernode ascending, column by column, each row's value divided by the pivot and
//! then subtracted (fused, `mul_add`) from the rows below it. Backward: supernodes
//! descending, columns descending, each value less the column's entries times the rows
//! already solved, in ascending storage order, then divided by the pivot. Compiled per
//! kernel family ([`crate::solve::simd`]) from one body, so every family gives the same
//! bits.

use faer::MatMut;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

use crate::solve::dense::dispatch;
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

#[inline(always)]
fn solve_body<const MR: usize, const NR: usize>(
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
    let mut x = vec![0.0; k];
    for s in 0..ns {
        let (s_start, s_ncols, pat) = (begin[s], end(s) - begin[s], pattern(s));
        let s_nrows = s_ncols + pat.len();
        let l = &values[col_ptr_val[s]..col_ptr_val[s + 1]];
        for j in 0..s_ncols {
            let col = &l[j * s_nrows..(j + 1) * s_nrows];
            let d = col[j];
            let xj = &mut w[(s_start + j) * k..(s_start + j + 1) * k];
            for v in xj.iter_mut() {
                *v /= d;
            }
            x.copy_from_slice(xj);
            for (i, &lij) in col.iter().enumerate().skip(j + 1) {
                let r = if i < s_ncols {
                    s_start + i
                } else {
                    pat[i - s_ncols]
                };
                let nl = -lij;
                for (t, &xv) in w[r * k..(r + 1) * k].iter_mut().zip(&x) {
                    *t = xv.mul_add(nl, *t);
                }
            }
        }
    }
    for s in (0..ns).rev() {
        let (s_start, s_ncols, pat) = (begin[s], end(s) - begin[s], pattern(s));
        let s_nrows = s_ncols + pat.len();
        let l = &values[col_ptr_val[s]..col_ptr_val[s + 1]];
        for j in (0..s_ncols).rev() {
            let col = &l[j * s_nrows..(j + 1) * s_nrows];
            x.copy_from_slice(&w[(s_start + j) * k..(s_start + j + 1) * k]);
            for (i, &lij) in col.iter().enumerate().skip(j + 1) {
                let r = if i < s_ncols {
                    s_start + i
                } else {
                    pat[i - s_ncols]
                };
                let nl = -lij;
                for (a, &t) in x.iter_mut().zip(&w[r * k..(r + 1) * k]) {
                    *a = t.mul_add(nl, *a);
                }
            }
            let d = col[j];
            for (o, a) in w[(s_start + j) * k..(s_start + j + 1) * k]
                .iter_mut()
                .zip(&x)
            {
                *o = a / d;
            }
        }
    }
}

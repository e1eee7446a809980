//! Dense kernels with one summation order on every CPU: the products, the dense Cholesky
//! steps of the supernodal factorization, and a plain matrix product for the small dense
//! work elsewhere (RBF fields, the compact basis).
//!
//! Every output element is one sum over k taken in ascending k with a fused multiply-add
//! (`f64::mul_add`), starting from the element's old value (or zero). SIMD lanes run across
//! independent output elements (the rows of a register tile, as in a GEMM microkernel),
//! never across a sum, and threads split the outputs, never a sum. Rust neither contracts
//! `a * b + c` nor reassociates floating-point arithmetic, so one body compiled for the
//! scalar baseline, for AVX2 + FMA and for AVX-512F ([`crate::solve::simd`]) gives the same
//! bits: the families differ in speed only. The tile shape is per family and changes no
//! bit.

use faer::{Mat, MatMut, MatRef};
use rayon::prelude::*;

use crate::solve::simd::{Family, family};

/// A column-major matrix in a slice: element (i, j) at `i + j * ld`.
#[derive(Clone, Copy)]
pub struct Cols<'a> {
    pub data: &'a [f64],
    pub ld: usize,
}

/// Calls `$body::<MR, NR>(args)` compiled for the family in force, with that family's
/// register tile (rows × columns of the output per microkernel).
macro_rules! dispatch {
    ($body:ident($($arg:expr),* $(,)?)) => {
        $crate::solve::dense::dispatch!(($crate::solve::simd::family()) $body($($arg),*))
    };
    (($fam:expr) $body:ident($($arg:expr),* $(,)?)) => {{
        match $fam {
            #[cfg(target_arch = "x86_64")]
            $crate::solve::simd::Family::Avx512 => {
                #[target_feature(enable = "avx512f,avx2,fma")]
                fn run<F: FnOnce() -> R, R>(f: F) -> R { f() }
                // SAFETY: the family is in force only where the CPU has it.
                unsafe { run(#[inline(always)] || $body::<16, 8>($($arg),*)) }
            }
            #[cfg(target_arch = "x86_64")]
            $crate::solve::simd::Family::Avx2 => {
                #[target_feature(enable = "avx2,fma")]
                fn run<F: FnOnce() -> R, R>(f: F) -> R { f() }
                // SAFETY: as above.
                unsafe { run(#[inline(always)] || $body::<8, 6>($($arg),*)) }
            }
            _ => $body::<4, 4>($($arg),*),
        }
    }};
}
pub(crate) use dispatch;

/// The output rows of the family's register tile (the `MR` of [`dispatch`]).
pub fn tile_rows(fam: Family) -> usize {
    #[inline(always)]
    fn rows<const MR: usize, const NR: usize>() -> usize {
        MR
    }
    dispatch!((fam) rows())
}

/// `C[i, j] -= Σ_p A[i, p] · B[j, p]` for i < m, j < n, p < k (A m × k, B n × k, C m × n),
/// p ascending. With `lower = Some(off)`, only the elements with `i + off >= j` (the rest
/// are not touched).
pub fn gemm_nt_minus(
    c: &mut [f64],
    ldc: usize,
    a: Cols<'_>,
    b: Cols<'_>,
    dims: (usize, usize, usize),
    lower: Option<usize>,
    parallel: bool,
) {
    gemm_nt_minus_with(family(), c, ldc, a, b, dims, lower, parallel);
}

/// [`gemm_nt_minus`] with the given family.
#[allow(clippy::too_many_arguments)]
pub fn gemm_nt_minus_with(
    fam: Family,
    c: &mut [f64],
    ldc: usize,
    a: Cols<'_>,
    b: Cols<'_>,
    (m, n, k): (usize, usize, usize),
    lower: Option<usize>,
    parallel: bool,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(ldc >= m && c.len() >= (n - 1) * ldc + m);
    if k == 0 {
        return;
    }
    assert!(a.ld >= m && a.data.len() >= (k - 1) * a.ld + m);
    assert!(b.ld >= n && b.data.len() >= (k - 1) * b.ld + n);
    // Columns per task: a multiple of every family's tile width.
    const COLS: usize = 48;
    if parallel && n > COLS {
        let c = &mut c[..(n - 1) * ldc + m];
        c.par_chunks_mut(ldc * COLS)
            .enumerate()
            .for_each(|(t, part)| {
                let j0 = t * COLS;
                let w = COLS.min(n - j0);
                let b = Cols {
                    data: &b.data[j0..],
                    ld: b.ld,
                };
                dispatch!((fam) gemm_body(
                    part,
                    ldc,
                    a,
                    b,
                    (m, w, k),
                    lower.map(|off| off as isize - j0 as isize)
                ));
            });
    } else {
        dispatch!((fam) gemm_body(
            c,
            ldc,
            a,
            b,
            (m, n, k),
            lower.map(|off| off as isize)
        ));
    }
}

/// [`gemm_nt_minus`] on one thread, `lower` the offset `off` with `i + off >= j` kept
/// (negative when the block starts right of the diagonal). Each element is `fma(A[i,p], −B[j,p], acc)` from its old value in ascending p,
/// whichever path (register tile, partial tile, element by element) takes it: the tile
/// shape `MR × NR` changes no bit.
#[inline(always)]
fn gemm_body<const MR: usize, const NR: usize>(
    c: &mut [f64],
    ldc: usize,
    a: Cols<'_>,
    b: Cols<'_>,
    (m, n, k): (usize, usize, usize),
    lower: Option<isize>,
) {
    let keep = |i: usize, j: usize| lower.is_none_or(|off| i as isize + off >= j as isize);
    let mut j0 = 0;
    while j0 < n {
        let nr = NR.min(n - j0);
        let mut i = 0;
        while i < m {
            // Whole tiles, then the last rows in tiles of 8, 4 and 1: each a register tile.
            let left = m - i;
            let mr = if left >= MR {
                MR
            } else if left >= 8 {
                8
            } else if left >= 4 {
                4
            } else {
                1
            };
            if keep(i + mr - 1, j0) {
                // Narrower tiles too, not one column at a time: its columns are
                // independent chains of fused multiply-adds, which is what hides their
                // latency.
                macro_rules! cols {
                    ($h:expr) => {
                        match nr {
                            w if w == NR => block::<{ $h }, NR>(c, ldc, a, b, i, j0, k, &keep),
                            1 => block::<{ $h }, 1>(c, ldc, a, b, i, j0, k, &keep),
                            2 => block::<{ $h }, 2>(c, ldc, a, b, i, j0, k, &keep),
                            3 => block::<{ $h }, 3>(c, ldc, a, b, i, j0, k, &keep),
                            4 => block::<{ $h }, 4>(c, ldc, a, b, i, j0, k, &keep),
                            5 => block::<{ $h }, 5>(c, ldc, a, b, i, j0, k, &keep),
                            6 => block::<{ $h }, 6>(c, ldc, a, b, i, j0, k, &keep),
                            7 => block::<{ $h }, 7>(c, ldc, a, b, i, j0, k, &keep),
                            _ => unreachable!("at most 8 columns a tile"),
                        }
                    };
                }
                match mr {
                    h if h == MR => cols!(MR),
                    8 => cols!(8),
                    4 => cols!(4),
                    _ => cols!(1),
                }
            }
            i += mr;
        }
        j0 += NR;
    }
}

/// The `H × W` block of `C` at `(i0, j0)`, its elements kept by `keep`: the register
/// tile of [`products`] from the block's old values, written back where kept (the others
/// are computed and dropped).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block<const H: usize, const W: usize>(
    c: &mut [f64],
    ldc: usize,
    a: Cols<'_>,
    b: Cols<'_>,
    i0: usize,
    j0: usize,
    k: usize,
    keep: &impl Fn(usize, usize) -> bool,
) {
    let at = |j: usize| i0 + (j0 + j) * ldc;
    let t: [[f64; H]; W] = std::array::from_fn(|j| c[at(j)..at(j) + H].try_into().expect("H rows"));
    let t = products(t, a, b, i0, j0, k);
    let all = keep(i0, j0 + W - 1);
    for (j, col) in t.iter().enumerate() {
        let dst = &mut c[at(j)..at(j) + H];
        if all {
            dst.copy_from_slice(col);
        } else {
            for (r, (d, &v)) in dst.iter_mut().zip(col).enumerate() {
                if keep(i0 + r, j0 + j) {
                    *d = v;
                }
            }
        }
    }
}

/// `t[j][r] −= Σ_p A[i0 + r, p] · B[j0 + j, p]`, p ascending, by value (the tile stays in
/// registers).
#[inline(always)]
fn products<const H: usize, const W: usize>(
    mut t: [[f64; H]; W],
    a: Cols<'_>,
    b: Cols<'_>,
    i0: usize,
    j0: usize,
    k: usize,
) -> [[f64; H]; W] {
    if k == 0 {
        return t;
    }
    assert!((k - 1) * a.ld + i0 + H <= a.data.len() && (k - 1) * b.ld + j0 + W <= b.data.len());
    let (ap, bp) = (a.data.as_ptr(), b.data.as_ptr());
    for p in 0..k {
        // SAFETY: p < k, in bounds by the assert.
        let (x, y) = unsafe {
            (
                read::<H>(ap.add(i0 + p * a.ld)),
                read::<W>(bp.add(j0 + p * b.ld)),
            )
        };
        step(&mut t, x, y);
    }
    t
}

/// `t[j][r] = fma(x[r], −y[j], t[j][r])`: one term of every element of the tile, the
/// tile's rows in SIMD lanes.
#[inline(always)]
pub(crate) fn step<const H: usize, const W: usize>(
    t: &mut [[f64; H]; W],
    x: [f64; H],
    y: [f64; W],
) {
    for j in 0..W {
        let ny = -y[j];
        for r in 0..H {
            t[j][r] = x[r].mul_add(ny, t[j][r]);
        }
    }
}

/// `N` values from `p` on.
///
/// # Safety
/// `p .. p + N` lies in one slice.
#[inline(always)]
pub(crate) unsafe fn read<const N: usize>(p: *const f64) -> [f64; N] {
    // SAFETY: the caller's.
    unsafe { std::ptr::read_unaligned(p.cast::<[f64; N]>()) }
}

/// The pivot at this column (of the panel) was not positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonPositivePivot(pub usize);

/// Columns per block of [`cholesky_panel`].
const BLOCK: usize = 48;

/// Cholesky of a supernode's panel in place: `panel` is `nrows × ncols` column-major
/// (`ld = nrows`, `nrows >= ncols`), its top `ncols × ncols` block symmetric (lower
/// triangle read) and the rows below it the block under the diagonal. On return the top
/// block's lower triangle is `L` and the rows below are `B L⁻ᵀ`; the strict upper
/// triangle is not touched. Each element is `(a − Σ_p l_ip l_jp) / l_jj` with p ascending
/// (the diagonal: `sqrt(a − Σ_p l_jp²)`), the same bits whatever the blocking.
/// `parallel`: the updates between blocks on all threads (split by columns).
pub fn cholesky_panel(
    panel: &mut [f64],
    nrows: usize,
    ncols: usize,
    parallel: bool,
) -> Result<(), NonPositivePivot> {
    cholesky_panel_with(family(), panel, nrows, ncols, parallel)
}

/// [`cholesky_panel`] with the given family.
pub fn cholesky_panel_with(
    fam: Family,
    panel: &mut [f64],
    nrows: usize,
    ncols: usize,
    parallel: bool,
) -> Result<(), NonPositivePivot> {
    assert!(nrows >= ncols && panel.len() == nrows * ncols);
    let ld = nrows;
    let mut j0 = 0;
    while j0 < ncols {
        let jb = BLOCK.min(ncols - j0);
        dispatch!((fam) panel_block(panel, ld, j0, jb))?;
        let rest = j0 + jb;
        if rest < ncols {
            let (left, right) = panel.split_at_mut(rest * ld);
            // Columns rest.. of rows rest.., minus rows rest.. of the block times the
            // block's rows rest..ncols, transposed.
            let a = Cols {
                data: &left[rest + j0 * ld..],
                ld,
            };
            let b = a;
            gemm_nt_minus_with(
                fam,
                &mut right[rest..],
                ld,
                a,
                b,
                (nrows - rest, ncols - rest, jb),
                Some(0),
                parallel,
            );
        }
        j0 = rest;
    }
    Ok(())
}

/// Columns `j0 .. j0 + jb` of [`cholesky_panel`], their updates from the columns before
/// already applied: right-looking within the block, every row below the diagonal.
#[inline(always)]
fn panel_block<const MR: usize, const NR: usize>(
    panel: &mut [f64],
    ld: usize,
    j0: usize,
    jb: usize,
) -> Result<(), NonPositivePivot> {
    let nrows = ld;
    for j in j0..j0 + jb {
        let (done, rest) = panel.split_at_mut((j + 1) * ld);
        let col = &mut done[j * ld..];
        let d = col[j];
        if !(d > 0.0) {
            return Err(NonPositivePivot(j));
        }
        let d = d.sqrt();
        col[j] = d;
        for v in &mut col[j + 1..nrows] {
            *v /= d;
        }
        for c in j + 1..j0 + jb {
            let target = &mut rest[(c - j - 1) * ld..(c - j) * ld];
            let l = -col[c];
            for (t, &x) in target[c..].iter_mut().zip(&col[c..nrows]) {
                *t = x.mul_add(l, *t);
            }
        }
    }
    Ok(())
}

/// `C = A B` (C m × n, A m × k, B k × n), each element `Σ_p A[i, p] B[p, j]` in ascending
/// p from zero, on one thread. For the small dense work (fields and projections); any
/// strides.
pub fn matmul(mut c: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
    let (m, n, k) = (a.nrows(), b.ncols(), a.ncols());
    assert!(b.nrows() == k && c.nrows() == m && c.ncols() == n);
    if m == 0 || n == 0 {
        return;
    }
    // Packed: A column-major, Bᵀ column-major (n × k); the sum is formed negated (exact:
    // fma(a, −b, −s) = −fma(a, b, s)) and negated back.
    let mut ap = vec![0.0; m * k];
    let mut bp = vec![0.0; n * k];
    for p in 0..k {
        for i in 0..m {
            ap[i + p * m] = a[(i, p)];
        }
        for j in 0..n {
            bp[j + p * n] = b[(p, j)];
        }
    }
    let mut cp = vec![0.0; m * n];
    gemm_nt_minus(
        &mut cp,
        m,
        Cols { data: &ap, ld: m },
        Cols { data: &bp, ld: n },
        (m, n, k),
        None,
        false,
    );
    for j in 0..n {
        for i in 0..m {
            c[(i, j)] = -cp[i + j * m];
        }
    }
}

/// [`matmul`] into a new matrix.
pub fn product(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), a, b);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `f` with each family this CPU has in force, through the same dispatch the
    /// kernels use, and returns the results.
    fn with_families<T>(f: impl Fn(Family) -> T) -> Vec<(Family, T)> {
        Family::supported()
            .into_iter()
            .map(|fam| (fam, f(fam)))
            .collect()
    }

    fn values(len: usize, seed: f64) -> Vec<f64> {
        (0..len)
            .map(|i| ((i as f64 + seed) * 0.7548).sin())
            .collect()
    }

    #[test]
    fn every_family_gives_the_scalar_bits_on_odd_sizes() {
        let sizes = [1, 3, 7, 9, 17, 33];
        for &m in &sizes {
            for &n in &sizes {
                for &k in &[1, 5, 33] {
                    for lower in [None, Some(0), Some(4)] {
                        let a = values(m * k, 1.0);
                        let b = values(n * k, 2.0);
                        let c0 = values(m * n, 3.0);
                        let runs = with_families(|fam| {
                            let mut c = c0.clone();
                            gemm_nt_minus_with(
                                fam,
                                &mut c,
                                m,
                                Cols { data: &a, ld: m },
                                Cols { data: &b, ld: n },
                                (m, n, k),
                                lower,
                                false,
                            );
                            c
                        });
                        let (_, want) = &runs[0];
                        // The element-wise definition, in ascending p.
                        for j in 0..n {
                            for i in 0..m {
                                let mut acc = c0[i + j * m];
                                if lower.is_none_or(|o| i + o >= j) {
                                    for p in 0..k {
                                        acc = a[i + p * m].mul_add(-b[j + p * n], acc);
                                    }
                                }
                                assert_eq!(acc.to_bits(), want[i + j * m].to_bits());
                            }
                        }
                        for (fam, got) in &runs {
                            assert!(
                                got.iter()
                                    .zip(want)
                                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                                "{fam:?} {m}×{n}×{k} {lower:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_panel_cholesky_is_the_same_on_threads_and_factors() {
        for (nrows, ncols) in [(1, 1), (3, 3), (9, 7), (33, 17), (130, 101), (200, 150)] {
            // A = G Gᵀ + n I over the panel's rows, its first ncols columns.
            let g = values(nrows * nrows, 0.5);
            let full = |i: usize, j: usize| {
                let s: f64 = (0..nrows)
                    .map(|p| g[i * nrows + p] * g[j * nrows + p])
                    .sum();
                s + if i == j { nrows as f64 } else { 0.0 }
            };
            let mut a0 = vec![0.0; nrows * ncols];
            for j in 0..ncols {
                for i in j..nrows {
                    a0[i + j * nrows] = full(i, j);
                }
            }
            let mut one = a0.clone();
            cholesky_panel_with(Family::Scalar, &mut one, nrows, ncols, false).unwrap();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap();
            for (fam, parallel) in with_families(|f| f)
                .into_iter()
                .flat_map(|(f, _)| [(f, false), (f, true)])
            {
                let mut two = a0.clone();
                pool.install(|| cholesky_panel_with(fam, &mut two, nrows, ncols, parallel))
                    .unwrap();
                assert!(
                    one.iter()
                        .zip(&two)
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{fam:?} parallel {parallel} {nrows}×{ncols}"
                );
            }
            // L Lᵀ is A on the panel's lower part.
            for j in 0..ncols {
                for i in j..nrows {
                    let s: f64 = (0..=j)
                        .map(|p| one[i + p * nrows] * one[j + p * nrows])
                        .sum();
                    assert!((s - full(i, j)).abs() < 1e-10 * full(j, j), "{i} {j}");
                }
            }
            // The upper triangle is not touched.
            for j in 0..ncols {
                for i in 0..j {
                    assert_eq!(one[i + j * nrows], 0.0);
                }
            }
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(
            cholesky_panel(&mut bad, 2, 2, false),
            Err(NonPositivePivot(1))
        );
    }

    #[test]
    fn matmul_is_the_plain_product_on_any_strides() {
        let a = Mat::<f64>::from_fn(7, 5, |i, j| ((i * 5 + j) as f64).sin());
        let b = Mat::<f64>::from_fn(9, 5, |i, j| ((i * 3 + j) as f64).cos());
        let c = product(a.as_ref(), b.transpose());
        for i in 0..7 {
            for j in 0..9 {
                let mut acc = 0.0f64;
                for p in 0..5 {
                    acc = a[(i, p)].mul_add(b[(j, p)], acc);
                }
                assert_eq!(c[(i, j)].to_bits(), acc.to_bits());
            }
        }
    }
}

//! Solves with the supernodal Cholesky factor `P A Pᵀ = L Lᵀ`: `A⁻¹ B` for a block of
//! right-hand sides, in one summation order on every CPU.
//!
//! The right-hand sides are held row-major (one row per unknown, its columns side by
//! side, padded with zero columns to a whole number of SIMD tiles), so SIMD lanes run
//! across the columns, which are independent. Forward: supernode by supernode ascending;
//! row i's value is its right-hand side less `l_ij x_j` for every j < i in ascending j
//! (fused, `mul_add`), then divided by the pivot. Backward: supernodes descending; row j's
//! value less `l_ij x_i` for every i > j in descending i, then divided by the pivot.
//! Blocked by rows: a register tile holds a few rows of a supernode (its own, or of its
//! pattern, addressed in place) across a tile of columns, takes every term of those rows
//! from the supernode, and for its own rows then the triangle inside the tile, so each
//! row's value is loaded and stored once per supernode; compiled per kernel family
//! ([`crate::solve::simd`]) from one body, so neither the family, the tile nor the padding
//! changes a bit.

use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Mat, MatMut, MatRef};

use crate::solve::dense::{dispatch, read, step, tile_rows};
use crate::solve::simd::{Family, family};

/// Right-hand sides in the solves' own layout, for callers that fill and read them
/// directly: row-major in the factor's order (row `i` is the permuted system's row `i`),
/// each row padded with zero columns to whole register tiles of the family. The padding
/// stays zero (±0) through the solves.
#[derive(Default)]
pub struct Rows {
    data: Vec<f64>,
    n: usize,
    cols: usize,
    stride: usize,
}

impl Rows {
    /// `n` rows of `cols` zeros, tiled for the family in force.
    pub fn new(n: usize, cols: usize) -> Self {
        Self::with_family(family(), n, cols)
    }

    /// [`Rows::new`] tiled for `fam`.
    pub fn with_family(fam: Family, n: usize, cols: usize) -> Self {
        let mut rows = Rows::default();
        rows.reshape_with(fam, n, cols);
        rows
    }

    /// `n` rows of `cols`: the values as they were if that is the shape already, else
    /// zeros (the buffer is kept).
    pub fn reshape(&mut self, n: usize, cols: usize) {
        self.reshape_with(family(), n, cols);
    }

    fn reshape_with(&mut self, fam: Family, n: usize, cols: usize) {
        let stride = padded_cols_with(fam, cols);
        if (n, cols, stride) != (self.n, self.cols, self.stride) {
            self.data.clear();
            self.data.resize(n * stride, 0.0);
            (self.n, self.cols, self.stride) = (n, cols, stride);
        }
    }

    pub fn nrows(&self) -> usize {
        self.n
    }

    pub fn ncols(&self) -> usize {
        self.cols
    }

    /// Row `i` (of the permuted system).
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.stride..i * self.stride + self.cols]
    }

    /// Row `i` (of the permuted system), to fill.
    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.data[i * self.stride..i * self.stride + self.cols]
    }

    /// The values as a column-major matrix, in the same row order.
    pub fn to_mat(&self) -> Mat<f64> {
        let mut x = Mat::<f64>::zeros(self.n, self.cols);
        for r0 in (0..self.n).step_by(COPY_ROWS) {
            for c in 0..self.cols {
                let mut col = x.as_mut().col_mut(c);
                for r in r0..(r0 + COPY_ROWS).min(self.n) {
                    col[r] = self.data[r * self.stride + c];
                }
            }
        }
        x
    }

    /// Takes the values of `x` (n × cols, the same row order).
    pub fn copy_from(&mut self, x: MatRef<'_, f64>) {
        assert!(x.nrows() == self.n && x.ncols() == self.cols);
        for r0 in (0..self.n).step_by(COPY_ROWS) {
            for c in 0..self.cols {
                let col = x.col(c);
                for r in r0..(r0 + COPY_ROWS).min(self.n) {
                    self.data[r * self.stride + c] = col[r];
                }
            }
        }
    }
}

/// The width of a row of [`Rows`] of `cols` values, for the family in force: what a solve
/// computes on.
pub fn padded_cols(cols: usize) -> usize {
    padded_cols_with(family(), cols)
}

fn padded_cols_with(fam: Family, cols: usize) -> usize {
    // A few right-hand sides (a frame's 3) fill a narrower tile better.
    let lanes = if cols <= 4 { 4 } else { tile_rows(fam) };
    cols.div_ceil(lanes) * lanes
}

/// Overwrites `rows` with `A⁻¹ rows`, `values` the factor of `symbolic`, the rows in its
/// order.
pub fn solve_rows(symbolic: &SymbolicSupernodalCholesky<usize>, values: &[f64], rows: &mut Rows) {
    solve_rows_with(family(), symbolic, values, rows);
}

/// [`solve_rows`] with the given family.
pub fn solve_rows_with(
    fam: Family,
    symbolic: &SymbolicSupernodalCholesky<usize>,
    values: &[f64],
    rows: &mut Rows,
) {
    assert_eq!(rows.n, symbolic.nrows());
    if rows.n == 0 || rows.cols == 0 {
        return;
    }
    dispatch!((fam) solve_body(symbolic, values, rows));
}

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

/// Rows per block of the copies in and out: every column's stretch read (written) in
/// order, every row of the permuted copy written (read) whole.
const COPY_ROWS: usize = 64;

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
    let mut inverse = vec![0usize; n];
    for (i, &f) in forward.iter().enumerate() {
        inverse[f] = i;
    }
    let mut rows = Rows::with_family(fam, n, k);
    let stride = rows.stride;
    for r0 in (0..n).step_by(COPY_ROWS) {
        let block = r0..(r0 + COPY_ROWS).min(n);
        for c in 0..k {
            let col = rhs.rb().col(c);
            for r in block.clone() {
                rows.data[inverse[r] * stride + c] = col[r];
            }
        }
    }
    solve_rows_with(fam, symbolic, values, &mut rows);
    for r0 in (0..n).step_by(COPY_ROWS) {
        let block = r0..(r0 + COPY_ROWS).min(n);
        for c in 0..k {
            let mut col = rhs.rb_mut().col_mut(c);
            for r in block.clone() {
                col[r] = rows.data[inverse[r] * stride + c];
            }
        }
    }
}

#[inline(always)]
fn solve_body<const MR: usize, const NR: usize>(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    values: &[f64],
    rows: &mut Rows,
) {
    if rows.cols > 4 && rows.stride.is_multiple_of(MR) {
        blocked::<MR, NR>(symbolic, values, &mut rows.data, rows.stride);
    } else {
        blocked::<4, 8>(symbolic, values, &mut rows.data, rows.stride);
    }
}

/// One supernode: its factor columns (`nr` rows each, column-major: its own `nc` rows,
/// then the pattern's), its first row and its pattern (the rows below, ascending).
struct Supernode<'a> {
    l: &'a [f64],
    start: usize,
    nc: usize,
    nr: usize,
    pattern: &'a [usize],
}

/// The solves on `w` (n × kp, row-major, permuted), tiles of `W` columns × up to `NR` rows.
#[inline(always)]
fn blocked<const W: usize, const NR: usize>(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    values: &[f64],
    w: &mut [f64],
    kp: usize,
) {
    assert!(kp.is_multiple_of(W) && w.len() == symbolic.nrows() * kp);
    let n = symbolic.nrows();
    let begin = symbolic.supernode_begin();
    let col_ptr_val = symbolic.col_ptr_for_val();
    let supernode = |s: usize| {
        let start = symbolic.col_ptr_for_row_idx()[s];
        let pattern = &symbolic.row_idx()[start..start + symbolic.nnz_per_super()[s]];
        let nc = begin.get(s + 1).copied().unwrap_or(n) - begin[s];
        let l = &values[col_ptr_val[s]..col_ptr_val[s + 1]];
        assert_eq!(l.len(), nc * (nc + pattern.len()));
        // The tiles read and write the pattern's rows unchecked.
        assert!(pattern.iter().all(|&r| r >= begin[s] + nc && r < n));
        Supernode {
            l,
            start: begin[s],
            nc,
            nr: nc + pattern.len(),
            pattern,
        }
    };
    // Checked once for both directions.
    let supernodes: Vec<Supernode<'_>> = (0..symbolic.n_supernodes()).map(supernode).collect();
    for s in &supernodes {
        forward::<W, NR>(s, w, kp);
    }
    for s in supernodes.iter().rev() {
        backward::<W, NR>(s, w, kp);
    }
}

/// `$f::<W, R>(args)` with the const `R` the runtime row count `$rows` (1 ..= NR, NR <= 8).
macro_rules! with_rows {
    ($rows:expr, $NR:ident, $f:ident::<$W:ident>($($arg:expr),*)) => {{
        let rows = $rows;
        if rows == $NR {
            $f::<$W, $NR>($($arg),*)
        } else {
            match rows {
                1 => $f::<$W, 1>($($arg),*),
                2 => $f::<$W, 2>($($arg),*),
                3 => $f::<$W, 3>($($arg),*),
                4 => $f::<$W, 4>($($arg),*),
                5 => $f::<$W, 5>($($arg),*),
                6 => $f::<$W, 6>($($arg),*),
                7 => $f::<$W, 7>($($arg),*),
                _ => unreachable!("at most 8 rows a tile"),
            }
        }
    }};
}

/// A tile: `R` rows × `W` columns.
type Tile<const W: usize, const R: usize> = [[f64; W]; R];

#[inline(always)]
fn load<const W: usize, const R: usize>(w: &[f64], at: [usize; R]) -> Tile<W, R> {
    std::array::from_fn(|j| w[at[j]..at[j] + W].try_into().expect("W values"))
}

#[inline(always)]
fn store<const W: usize, const R: usize>(w: &mut [f64], at: [usize; R], t: &Tile<W, R>) {
    for (j, row) in t.iter().enumerate() {
        w[at[j]..at[j] + W].copy_from_slice(row);
    }
}

/// Forward, supernode `s`: its own rows `R` at a time (the terms of the columns before
/// the tile, then the tile's triangle), then its pattern's rows.
#[inline(always)]
fn forward<const W: usize, const NR: usize>(s: &Supernode<'_>, w: &mut [f64], kp: usize) {
    let (head, below) = w.split_at_mut((s.start + s.nc) * kp);
    let own = &mut head[s.start * kp..];
    let mut t0 = 0;
    while t0 < s.nc {
        let rows = NR.min(s.nc - t0);
        let (done, rest) = own.split_at_mut(t0 * kp);
        for c0 in (0..kp).step_by(W) {
            with_rows!(rows, NR, forward_own::<W>(s, done, rest, kp, t0, c0));
        }
        t0 += rows;
    }
    let own = &*own;
    let first = s.start + s.nc;
    let mut r0 = 0;
    while r0 < s.pattern.len() {
        let rows = NR.min(s.pattern.len() - r0);
        // The next tile's rows, from anywhere below (measured: a tenth of the forward
        // solve on supernodes of 9 to 64 columns).
        for &r in s.pattern.iter().skip(r0 + NR).take(NR) {
            let row = below.as_ptr().wrapping_add((r - first) * kp);
            for c in (0..kp).step_by(LINE) {
                prefetch(row.wrapping_add(c));
            }
        }
        for c0 in (0..kp).step_by(W) {
            with_rows!(rows, NR, forward_pattern::<W>(s, own, below, kp, r0, c0));
        }
        r0 += rows;
    }
}

/// Own rows `t0 .. t0 + R` (the first `R` rows of `rest`), columns `c0 .. c0 + W`; `done`
/// the supernode's solved rows before them.
#[inline(always)]
fn forward_own<const W: usize, const R: usize>(
    s: &Supernode<'_>,
    done: &[f64],
    rest: &mut [f64],
    kp: usize,
    t0: usize,
    c0: usize,
) {
    let at: [usize; R] = std::array::from_fn(|j| j * kp + c0);
    let t = terms::<W, R>(load(rest, at), s.l, t0, s.nr, done, kp, c0, t0);
    let t = triangle::<W, R, false>(t, s, t0);
    store(rest, at, &t);
}

/// `t` less the terms of the supernode's first `count` columns, ascending: row `j` of the
/// tile is storage row `row + j` of `l` (`ld` rows a column), column `p`'s value is row
/// `p` of `x` (`kp` wide, from `c0`). By value: the tile stays in registers.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn terms<const W: usize, const R: usize>(
    mut t: Tile<W, R>,
    l: &[f64],
    row: usize,
    ld: usize,
    x: &[f64],
    kp: usize,
    c0: usize,
    count: usize,
) -> Tile<W, R> {
    if count == 0 {
        return t;
    }
    assert!(row + R <= ld && (count - 1) * ld + row + R <= l.len());
    assert!(c0 + W <= kp && (count - 1) * kp + c0 + W <= x.len());
    let (xp, lp) = (x.as_ptr(), l.as_ptr());
    for p in 0..count {
        if c0 == 0 {
            prefetch(lp.wrapping_add(row + p * ld + AHEAD));
        }
        // SAFETY: p < count, in bounds by the asserts.
        unsafe {
            step(
                &mut t,
                read::<W>(xp.add(p * kp + c0)),
                read::<R>(lp.add(row + p * ld)),
            )
        };
    }
    t
}

/// How far down a factor column [`terms`] asks for the values of the tiles to come. A
/// tile reads a few rows of each of a supernode's columns, as many streams as columns,
/// more than the hardware prefetcher follows (measured: a fifth of the forward solve).
const AHEAD: usize = 24;

/// Values of a 64-byte cache line.
const LINE: usize = 8;

/// A hint to bring the cache line at `p` in (any address; no value depends on it).
#[inline(always)]
fn prefetch(p: *const f64) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing the program sees and cannot fault.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Pattern rows `r0 .. r0 + R`, columns `c0 .. c0 + W`, in place in `below` (the rows
/// after the supernode's own); `own` its solved rows.
#[inline(always)]
fn forward_pattern<const W: usize, const R: usize>(
    s: &Supernode<'_>,
    own: &[f64],
    below: &mut [f64],
    kp: usize,
    r0: usize,
    c0: usize,
) {
    let first = s.start + s.nc;
    let at: [usize; R] = std::array::from_fn(|j| (s.pattern[r0 + j] - first) * kp + c0);
    let t = terms::<W, R>(load(below, at), s.l, s.nc + r0, s.nr, own, kp, c0, s.nc);
    store(below, at, &t);
}

/// Backward, supernode `s`: its own rows `NR` at a time from the last.
#[inline(always)]
fn backward<const W: usize, const NR: usize>(s: &Supernode<'_>, w: &mut [f64], kp: usize) {
    let (head, below) = w.split_at_mut((s.start + s.nc) * kp);
    let own = &mut head[s.start * kp..];
    let below = &*below;
    let mut t1 = s.nc;
    while t1 > 0 {
        let rows = if t1.is_multiple_of(NR) { NR } else { t1 % NR };
        let t0 = t1 - rows;
        let (todo, solved) = own.split_at_mut(t1 * kp);
        let tile = &mut todo[t0 * kp..];
        for c0 in (0..kp).step_by(W) {
            with_rows!(
                rows,
                NR,
                backward_own::<W>(s, tile, solved, below, kp, t0, c0)
            );
        }
        t1 = t0;
    }
}

/// Own rows `t0 .. t0 + R` (`tile`), columns `c0 .. c0 + W`: the terms of the pattern's
/// rows, descending, then of the solved own rows after the tile, descending, then the
/// tile's triangle.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn backward_own<const W: usize, const R: usize>(
    s: &Supernode<'_>,
    tile: &mut [f64],
    solved: &[f64],
    below: &[f64],
    kp: usize,
    t0: usize,
    c0: usize,
) {
    let at: [usize; R] = std::array::from_fn(|j| j * kp + c0);
    let t = backward_terms::<W, R>(load(tile, at), s, solved, below, kp, t0, c0);
    let t = triangle::<W, R, true>(t, s, t0);
    store(tile, at, &t);
}

/// The terms of [`backward_own`] before its triangle, by value (the tile stays in
/// registers): row `j` of the tile is column `t0 + j` of the supernode, and row `i`'s
/// term is `l_(i, t0+j) x_i`.
#[inline(always)]
fn backward_terms<const W: usize, const R: usize>(
    mut t: Tile<W, R>,
    s: &Supernode<'_>,
    solved: &[f64],
    below: &[f64],
    kp: usize,
    t0: usize,
    c0: usize,
) -> Tile<W, R> {
    let (ld, first) = (s.nr, s.start + s.nc);
    assert!((t0 + R) * ld <= s.l.len() && c0 + W <= kp);
    let lp = s.l.as_ptr();
    // SAFETY: i < ld and columns t0 .. t0 + R are in l (asserted).
    let l =
        |i: usize| -> [f64; R] { std::array::from_fn(|j| unsafe { *lp.add(i + (t0 + j) * ld) }) };
    let bp = below.as_ptr();
    for (q, &r) in s.pattern.iter().enumerate().rev() {
        // SAFETY: first <= r < n (checked with the pattern), and below holds rows first .. n.
        let x = unsafe { read::<W>(bp.add((r - first) * kp + c0)) };
        step(&mut t, x, l(s.nc + q));
    }
    let t1 = t0 + R;
    if t1 < s.nc {
        assert!((s.nc - t1 - 1) * kp + c0 + W <= solved.len());
        let sp = solved.as_ptr();
        for i in (t1..s.nc).rev() {
            // SAFETY: i - t1 < nc - t1 rows of solved (asserted).
            step(
                &mut t,
                unsafe { read::<W>(sp.add((i - t1) * kp + c0)) },
                l(i),
            );
        }
    }
    t
}

/// The triangle of own rows `t0 .. t0 + R` on their tile, by value (in registers, every
/// loop of a constant length): forward, rows down, each divided by its pivot and then its
/// term taken from the rows below; backward (`BACK`), rows up, the terms transposed.
#[inline(always)]
fn triangle<const W: usize, const R: usize, const BACK: bool>(
    mut t: Tile<W, R>,
    s: &Supernode<'_>,
    t0: usize,
) -> Tile<W, R> {
    let ld = s.nr;
    assert!(t0 + R <= s.nc && (t0 + R - 1) * (ld + 1) < s.l.len());
    let lp = s.l.as_ptr();
    // SAFETY: t0 + i and t0 + j are own rows and columns (asserted).
    let l = |i: usize, j: usize| unsafe { *lp.add(t0 + i + (t0 + j) * ld) };
    for q in 0..R {
        let j = if BACK { R - 1 - q } else { q };
        let d = l(j, j);
        for v in &mut t[j] {
            *v /= d;
        }
        for i in 0..R {
            if (!BACK && i > j) || (BACK && i < j) {
                let nl = if BACK { -l(j, i) } else { -l(i, j) };
                for c in 0..W {
                    t[i][c] = t[j][c].mul_add(nl, t[i][c]);
                }
            }
        }
    }
    t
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

//! The numeric supernodal Cholesky factorization, with independent subtrees of the
//! elimination tree factored side by side.
//!
//! faer's supernodal factorization (`factorize_supernodal_numeric_llt`) is left-looking:
//! supernode `s` gathers the updates of every descendant `d` whose pattern reaches into
//! its columns, then factors its own block. It visits the supernodes one after another
//! and parallelizes only inside the dense blocks, which on these matrices is slower than
//! one thread (docs/performance.md). But a supernode reads only its descendants, so two
//! subtrees of the tree can be factored at the same time; a nested-dissection ordering
//! makes the two halves of the mesh two such subtrees. [`factorize`] does the same
//! left-looking steps per supernode, on the subtrees of the tree in parallel (rayon),
//! each subtree's supernodes in order, a parent after its children.
//!
//! A supernode's arithmetic is the same whichever thread runs it and whenever, and on
//! every CPU: its descendants' updates are applied in ascending order, and the dense
//! steps are [`crate::solve::dense`]'s fixed-order kernels (the few large enough to split,
//! the top separators, split by output columns). So the factor's bits depend neither on
//! the number of threads nor on the SIMD width. They are not faer's bits (faer's dense
//! kernels sum in an order that depends on the CPU); the two factors agree to rounding.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltError;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::SymbolicCholesky;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Par, Side};
use std::sync::Mutex;

use crate::solve::dense::{self, Cols};
use crate::solve::simd::{self, Family};

const NONE: usize = usize::MAX;

/// The factorization failed: the matrix is not positive definite (pivot `column`, in
/// the factor's order).
#[derive(Debug)]
pub struct NotPositiveDefinite {
    pub column: usize,
}

/// The supernodes' tree, and who updates whom.
struct Tree {
    /// The columns of supernode s: `begin[s] .. begin[s + 1]`.
    begin: Vec<usize>,
    /// Children of each supernode, ascending.
    child_start: Vec<usize>,
    children: Vec<usize>,
    /// The descendants that update each supernode, ascending (faer's order).
    update_start: Vec<usize>,
    updates: Vec<usize>,
    /// Multiply-adds of each subtree, roughly (`Σ` over its supernodes of
    /// columns × rows²).
    subtree_work: Vec<f64>,
}

impl Tree {
    /// `None` when a supernode's parent does not come after it.
    fn new(symbolic: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let ns = symbolic.n_supernodes();
        // faer's `supernode_begin` has no end: `begin[s] .. begin[s + 1]` are s's columns.
        let mut begin = symbolic.supernode_begin().to_vec();
        begin.push(symbolic.nrows());
        let mut super_of = vec![0usize; symbolic.nrows()];
        for s in 0..ns {
            super_of[begin[s]..begin[s + 1]].fill(s);
        }
        // The supernodes a descendant's pattern rows fall in, ascending, once each.
        let reached = |d: usize| {
            let mut last = NONE;
            pattern(symbolic, d)
                .iter()
                .map(|&r| super_of[r])
                .filter(move |&s| std::mem::replace(&mut last, s) != s)
        };
        let parent: Vec<usize> = (0..ns).map(|d| reached(d).next().unwrap_or(NONE)).collect();
        if parent.iter().enumerate().any(|(s, &p)| p != NONE && p <= s) {
            return None;
        }
        // Each supernode's own work, then summed over its subtree below.
        let mut subtree_work: Vec<f64> = (0..ns)
            .map(|d| {
                let cols = (begin[d + 1] - begin[d]) as f64;
                let rows = pattern(symbolic, d).len() as f64 + cols;
                cols * rows * rows
            })
            .collect();
        let updated: Vec<(usize, usize)> = (0..ns)
            .flat_map(|d| reached(d).map(move |s| (s, d)))
            .collect();
        let (update_start, updates) = group_by_key(ns, &updated);
        let parented: Vec<(usize, usize)> = (0..ns)
            .filter(|&s| parent[s] != NONE)
            .map(|s| (parent[s], s))
            .collect();
        let (child_start, children) = group_by_key(ns, &parented);
        // Children come before their parent, so one ascending pass sums the subtrees.
        for &(p, s) in &parented {
            subtree_work[p] += subtree_work[s];
        }
        Some(Self {
            begin,
            child_start,
            children,
            update_start,
            updates,
            subtree_work,
        })
    }

    fn children(&self, s: usize) -> &[usize] {
        &self.children[self.child_start[s]..self.child_start[s + 1]]
    }

    /// The subtree rooted at `s`, children before parents.
    fn postorder(&self, s: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![(s, false)];
        while let Some((t, expanded)) = stack.pop() {
            if expanded {
                out.push(t);
            } else {
                stack.push((t, true));
                stack.extend(self.children(t).iter().map(|&c| (c, false)));
            }
        }
        out
    }

    fn updates(&self, s: usize) -> &[usize] {
        &self.updates[self.update_start[s]..self.update_start[s + 1]]
    }
}

/// `pairs` (key, value) grouped by key, each key's values in the order given:
/// `values[start[k] .. start[k + 1]]` are key k's.
fn group_by_key(keys: usize, pairs: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
    let mut start = vec![0usize; keys + 1];
    for &(k, _) in pairs {
        start[k + 1] += 1;
    }
    for k in 0..keys {
        start[k + 1] += start[k];
    }
    let mut next = start.clone();
    let mut values = vec![0usize; pairs.len()];
    for &(k, v) in pairs {
        values[next[k]] = v;
        next[k] += 1;
    }
    (start, values)
}

/// The rows of supernode `s` below its diagonal block.
fn pattern(symbolic: &SymbolicSupernodalCholesky<usize>, s: usize) -> &[usize] {
    let start = symbolic.col_ptr_for_row_idx()[s];
    &symbolic.row_idx()[start..start + symbolic.nnz_per_super()[s]]
}

/// `L_values` of `P A Pᵀ = L Lᵀ` for the symbolic factor `symbolic`, `a_lower` the lower
/// triangle of the already permuted matrix. `None` when a supernode's parent does not
/// come after it (faer's numbering always has it so; the caller would then use faer's
/// own factorization).
pub fn factorize(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    a_lower: SparseColMatRef<'_, usize, f64>,
    values: &mut [f64],
) -> Option<Result<(), NotPositiveDefinite>> {
    factorize_with(symbolic, a_lower, values, Split::DEFAULT)
}

/// Where [`factorize`] splits its work (tests set both to 0, to take every path on a
/// small matrix).
#[derive(Debug, Clone, Copy)]
pub struct Split {
    /// A subtree with less work than this (multiply-adds, roughly) is one task.
    pub task_work: f64,
    /// A dense step (an update, or a supernode's own factorization) with at least this
    /// many multiply-adds runs on all threads, split by output columns; its bits are the
    /// sequential ones.
    pub dense_parallel_from: usize,
    /// The kernel family (`None`: the one in force, [`crate::solve::simd::family`]).
    pub family: Option<Family>,
}

impl Split {
    pub const DEFAULT: Self = Self {
        task_work: 2e7,
        dense_parallel_from: 1 << 27,
        family: None,
    };

    fn parallel(&self, work: usize) -> bool {
        work >= self.dense_parallel_from
    }
}

/// [`factorize`] with the given [`Split`].
pub fn factorize_with(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    a_lower: SparseColMatRef<'_, usize, f64>,
    values: &mut [f64],
    split: Split,
) -> Option<Result<(), NotPositiveDefinite>> {
    assert_eq!(values.len(), symbolic.len_val());
    let tree = Tree::new(symbolic)?;
    let shared = Values(values.as_mut_ptr(), values.len());
    let job = Job {
        symbolic,
        a: a_lower,
        tree: &tree,
        values: &shared,
        pool: Mutex::new(Vec::new()),
        split,
    };
    let ns = symbolic.n_supernodes();
    let roots: Vec<usize> = (0..ns)
        .filter(|&s| pattern(symbolic, s).is_empty())
        .collect();
    Some(job.forest(&roots))
}

/// faer's own numeric factorization of `a` (lower triangle, unpermuted) on one thread:
/// what [`factorize`] replaces, used below its size and as the tests' reference.
pub fn faer_factorize(
    symbolic: &SymbolicCholesky<usize>,
    a_lower: SparseColMatRef<'_, usize, f64>,
    values: &mut [f64],
) -> Result<(), LltError> {
    let mut scratch =
        MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
    symbolic.factorize_numeric_llt(
        values,
        a_lower,
        Side::Lower,
        Default::default(),
        Par::Seq,
        MemStack::new(&mut scratch),
        Default::default(),
    )?;
    Ok(())
}

/// `P A Pᵀ`, lower triangle (`a` lower), as faer's factorization forms it.
pub fn permuted_lower(
    a: SparseColMatRef<'_, usize, f64>,
    perm: PermRef<'_, usize>,
) -> SparseColMat<usize, f64> {
    let n = a.nrows();
    let nnz = a.compute_nnz();
    let mut values = vec![0.0; nnz];
    let mut col_ptr = vec![0usize; n + 1];
    let mut row_idx = vec![0usize; nnz];
    let mut scratch = MemBuffer::new(faer::sparse::utils::permute_self_adjoint_scratch::<usize>(
        n,
    ));
    faer::sparse::utils::permute_self_adjoint_to_unsorted(
        &mut values,
        &mut col_ptr,
        &mut row_idx,
        a,
        perm,
        Side::Lower,
        Side::Lower,
        MemStack::new(&mut scratch),
    );
    let pattern = SymbolicSparseColMat::new_unsorted_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(pattern, values)
}

/// The factor's values, written by many tasks at once: each supernode's slice by the one
/// task that factors it, read by its ancestors' tasks only after it is complete.
struct Values(*mut f64, usize);

// SAFETY: see `Job::supernode`: no two tasks touch one supernode's slice while it is
// being written.
unsafe impl Sync for Values {}

struct Job<'a> {
    symbolic: &'a SymbolicSupernodalCholesky<usize>,
    a: SparseColMatRef<'a, usize, f64>,
    tree: &'a Tree,
    values: &'a Values,
    /// Scratch not in use (one per task running at a time, so about one per thread).
    pool: Mutex<Vec<Scratch>>,
    split: Split,
}

/// A task's scratch: faer's `global_to_local` and the dense update.
struct Scratch {
    local: Vec<usize>,
    update: Vec<f64>,
}

impl Job<'_> {
    /// The subtrees rooted at `roots`, side by side.
    fn forest(&self, roots: &[usize]) -> Result<(), NotPositiveDefinite> {
        match roots {
            [] => Ok(()),
            [s] => self.subtree(*s),
            _ => {
                let (a, b) = roots.split_at(roots.len() / 2);
                let (ra, rb) = rayon::join(|| self.forest(a), || self.forest(b));
                ra.and(rb)
            }
        }
    }

    /// The subtree rooted at `s`: its children's subtrees side by side, then `s`; a
    /// small subtree as one task, children before parents. (Which of two unrelated
    /// supernodes comes first changes no bit: each one reads only its descendants.)
    fn subtree(&self, s: usize) -> Result<(), NotPositiveDefinite> {
        let order = if self.tree.subtree_work[s] < self.split.task_work {
            self.tree.postorder(s)
        } else {
            self.forest(self.tree.children(s))?;
            vec![s]
        };
        let mut scratch = self
            .pool
            .lock()
            .unwrap()
            .pop()
            .unwrap_or_else(|| self.scratch());
        order
            .into_iter()
            .try_for_each(|t| self.supernode(t, &mut scratch))?;
        // Only a clean scratch goes back (a failed supernode leaves its rows marked).
        self.pool.lock().unwrap().push(scratch);
        Ok(())
    }

    fn scratch(&self) -> Scratch {
        Scratch {
            local: vec![NONE; self.symbolic.nrows()],
            update: Vec::new(),
        }
    }

    /// Factors supernode `s`, whose descendants are all factored: faer's left-looking
    /// step (`factorize_supernodal_numeric_llt`).
    fn supernode(&self, s: usize, scratch: &mut Scratch) -> Result<(), NotPositiveDefinite> {
        let sym = self.symbolic;
        let fam = self.split.family.unwrap_or_else(simd::family);
        let begin = &self.tree.begin;
        let col_ptr_val = sym.col_ptr_for_val();
        let (s_start, s_end) = (begin[s], begin[s + 1]);
        let s_pattern = pattern(sym, s);
        let s_ncols = s_end - s_start;
        let s_nrows = s_pattern.len() + s_ncols;
        let local = &mut scratch.local;
        for (i, &row) in s_pattern.iter().enumerate() {
            local[row] = i + s_ncols;
        }
        // SAFETY: this task alone writes supernode s's slice (each supernode is factored
        // by exactly one task), and no task reads it before this one returns: only s's
        // ancestors read it, and they are factored after s (a parent after its children,
        // whether in one task's postorder range or after `rayon::join` returns).
        let ls_slice = unsafe {
            std::slice::from_raw_parts_mut(
                self.values.0.add(col_ptr_val[s]),
                col_ptr_val[s + 1] - col_ptr_val[s],
            )
        };
        debug_assert!(col_ptr_val[s + 1] <= self.values.1);
        ls_slice.fill(0.0);
        for j in s_start..s_end {
            let rows = self.a.row_idx_of_col_raw(j);
            for (&i, &v) in rows.iter().zip(self.a.val_of_col(j)) {
                if i < j {
                    continue;
                }
                let ix = if i >= s_end { local[i] } else { i - s_start };
                ls_slice[ix + (j - s_start) * s_nrows] += v;
            }
        }
        for &d in self.tree.updates(s) {
            let (d_start, d_end) = (begin[d], begin[d + 1]);
            let d_pattern = pattern(sym, d);
            let d_ncols = d_end - d_start;
            let d_nrows = d_pattern.len() + d_ncols;
            // SAFETY: d is a descendant of s, factored before this task reached s, and
            // no longer written by anyone.
            let ld_slice = unsafe {
                std::slice::from_raw_parts(
                    self.values.0.add(col_ptr_val[d]),
                    col_ptr_val[d + 1] - col_ptr_val[d],
                )
            };
            let start = d_pattern.partition_point(|&r| r < s_start);
            let mid = d_pattern[start..].partition_point(|&r| r < s_end);
            let rows = &d_pattern[start..];
            // below = rows d_ncols + start.. of d's panel, across = its first `mid`.
            let below = Cols {
                data: &ld_slice[d_ncols + start..],
                ld: d_nrows,
            };
            // The update `−below · acrossᵀ` (lower part), then added to s's lower
            // triangle and the rows under it.
            scratch.update.clear();
            scratch.update.resize(rows.len() * mid, 0.0);
            let parallel = self.split.parallel(rows.len() * mid * d_ncols);
            dense::gemm_nt_minus_with(
                fam,
                &mut scratch.update,
                rows.len(),
                below,
                below,
                (rows.len(), mid, d_ncols),
                Some(0),
                parallel,
            );
            let upd = &scratch.update;
            for j in 0..mid {
                let col = rows[j] - s_start;
                for (i, &r) in rows.iter().enumerate().skip(j) {
                    let row = if i < mid { r - s_start } else { local[r] };
                    ls_slice[row + col * s_nrows] += upd[i + j * rows.len()];
                }
            }
        }
        let parallel = self.split.parallel(s_ncols * s_ncols * s_nrows);
        dense::cholesky_panel_with(fam, ls_slice, s_nrows, s_ncols, parallel).map_err(|e| {
            NotPositiveDefinite {
                column: e.0 + s_start,
            }
        })?;
        for &row in s_pattern {
            local[row] = NONE;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, LltRef, SymbolicCholeskyRaw, SymmetricOrdering,
        factorize_symbolic_cholesky,
    };

    /// The lower triangle of an SPD matrix on a `w × h` grid with the two-ring stencil
    /// of LᵀL: off-diagonal entries −1 − (i + j) mod 3 / 4, the diagonal dominant by
    /// `shift` (negative `shift`: not positive definite).
    fn grid(w: usize, h: usize, shift: f64) -> SparseColMat<usize, f64> {
        let n = w * h;
        let mut triplets = Vec::new();
        let mut diag = vec![shift; n];
        for j in 0..n {
            let (x, y) = ((j % w) as i64, (j / w) as i64);
            for dy in -2i64..=2 {
                for dx in -2i64..=2 {
                    let (u, v) = (x + dx, y + dy);
                    if (1..=2).contains(&(dx.abs() + dy.abs()))
                        && (0..w as i64).contains(&u)
                        && (0..h as i64).contains(&v)
                    {
                        let i = v as usize * w + u as usize;
                        let a = -1.0 - ((i + j) % 3) as f64 / 4.0;
                        diag[j] += a.abs();
                        if i > j {
                            triplets.push(faer::sparse::Triplet::new(i, j, a));
                        }
                    }
                }
            }
        }
        triplets.extend(
            diag.iter()
                .enumerate()
                .map(|(j, &d)| faer::sparse::Triplet::new(j, j, d)),
        );
        SparseColMat::try_new_from_triplets(n, n, &triplets).unwrap()
    }

    fn analyse(a: &SparseColMat<usize, f64>) -> SymbolicCholesky<usize> {
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
            .unwrap()
    }

    fn ours(
        symbolic: &SymbolicCholesky<usize>,
        a: &SparseColMat<usize, f64>,
        split: Split,
        threads: usize,
    ) -> Result<Vec<f64>, NotPositiveDefinite> {
        let SymbolicCholeskyRaw::Supernodal(supernodal) = symbolic.raw() else {
            panic!("forced supernodal");
        };
        let permuted = permuted_lower(a.as_ref(), symbolic.perm().unwrap());
        let mut values = vec![f64::NAN; symbolic.len_val()];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| factorize_with(supernodal, permuted.as_ref(), &mut values, split))
            .expect("faer numbers its supernodes children first")?;
        Ok(values)
    }

    #[test]
    fn the_same_factor_as_faer_and_the_same_bits_on_one_thread_or_two() {
        let a = grid(57, 43, 0.5);
        let symbolic = analyse(&a);
        let SymbolicCholeskyRaw::Supernodal(supernodal) = symbolic.raw() else {
            unreachable!()
        };
        assert!(
            supernodal.n_supernodes() > 100,
            "{}",
            supernodal.n_supernodes()
        );
        let mut want = vec![0.0; symbolic.len_val()];
        faer_factorize(&symbolic, a.as_ref(), &mut want).unwrap();
        // faer leaves values in the unused strict upper triangle of a supernode's
        // diagonal block; ours leaves zeros there. Compare the factor itself.
        let begin = supernodal.supernode_begin();
        let col_ptr_val = supernodal.col_ptr_for_val();
        for s in 0..supernodal.n_supernodes() {
            let ncols = begin.get(s + 1).copied().unwrap_or(supernodal.nrows()) - begin[s];
            let nrows = (col_ptr_val[s + 1] - col_ptr_val[s]) / ncols;
            for j in 0..ncols {
                for i in 0..j {
                    want[col_ptr_val[s] + i + j * nrows] = 0.0;
                }
            }
        }
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // Every supernode a task of its own and every dense step on the pool; one task
        // for the whole tree; the defaults.
        let splits = [
            Split {
                task_work: 0.0,
                dense_parallel_from: 0,
                family: Some(Family::Scalar),
            },
            Split {
                task_work: f64::INFINITY,
                dense_parallel_from: usize::MAX,
                family: None,
            },
            Split::DEFAULT,
        ];
        // And every kernel family this CPU has, on the finest split.
        let splits: Vec<Split> = splits
            .into_iter()
            .chain(Family::supported().into_iter().map(|f| Split {
                task_work: 0.0,
                dense_parallel_from: 0,
                family: Some(f),
            }))
            .collect();
        let first = ours(&symbolic, &a, splits[0], 1).unwrap();
        let diff = first
            .iter()
            .zip(&want)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            diff <= 1e-13 * scale,
            "differs from faer by {diff} (scale {scale})"
        );
        for &split in &splits {
            for threads in [1, 2] {
                let got = ours(&symbolic, &a, split, threads).unwrap();
                let same = got
                    .iter()
                    .zip(&first)
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "{split:?} on {threads} thread(s)");
            }
        }
        // And it solves: A x = b.
        let n = a.nrows();
        let x_true = Mat::<f64>::from_fn(n, 2, |i, k| ((i * 7 + k * 3) % 11) as f64 - 5.0);
        let mut full = a.to_dense();
        for j in 0..n {
            for i in 0..j {
                full[(i, j)] = full[(j, i)];
            }
        }
        let mut x = &full * &x_true;
        let mut stack = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(2, Par::Seq));
        LltRef::new(&symbolic, &first).solve_in_place_with_conj(
            faer::Conj::No,
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut stack),
        );
        let err = (&x - &x_true).norm_max();
        assert!(err < 1e-9, "solve error {err}");
        // The fixed-order solve: the same bits with every family, and the same solution.
        let b = &full * &x_true;
        let perm = symbolic.perm().unwrap();
        let solved: Vec<Mat<f64>> = Family::supported()
            .into_iter()
            .map(|f| {
                let mut y = b.clone();
                crate::solve::tree_solve::solve_in_place_with(
                    f,
                    supernodal,
                    perm.arrays().0,
                    &first,
                    y.as_mut(),
                );
                y
            })
            .collect();
        assert!((&solved[0] - &x).norm_max() < 1e-9);
        for y in &solved {
            assert!(
                (0..n).all(|i| (0..2).all(|k| y[(i, k)].to_bits() == solved[0][(i, k)].to_bits()))
            );
        }
    }

    #[test]
    fn the_blocked_solves_give_the_bits_of_the_element_wise_order() {
        let a = grid(57, 43, 0.5);
        let symbolic = analyse(&a);
        let SymbolicCholeskyRaw::Supernodal(supernodal) = symbolic.raw() else {
            unreachable!()
        };
        let begin = supernodal.supernode_begin();
        let widest = (0..supernodal.n_supernodes())
            .map(|s| begin.get(s + 1).copied().unwrap_or(supernodal.nrows()) - begin[s])
            .max()
            .unwrap();
        assert!(widest > 64, "a supernode of many tiles: {widest}");
        let values = ours(&symbolic, &a, Split::DEFAULT, 1).unwrap();
        let perm = symbolic.perm().unwrap().arrays().0;
        let n = a.nrows();
        // Up to a frame's 3, one tile, and past one, two or three tiles of every family.
        for k in [1, 3, 4, 5, 8, 9, 16, 17, 21, 40] {
            let b = Mat::<f64>::from_fn(n, k, |i, c| ((i * 31 + c * 7) as f64 * 0.37).sin());
            let mut want = b.clone();
            crate::solve::tree_solve::reference(supernodal, perm, &values, want.as_mut());
            for f in Family::supported() {
                let mut got = b.clone();
                crate::solve::tree_solve::solve_in_place_with(
                    f,
                    supernodal,
                    perm,
                    &values,
                    got.as_mut(),
                );
                let same =
                    (0..n).all(|i| (0..k).all(|c| got[(i, c)].to_bits() == want[(i, c)].to_bits()));
                assert!(same, "{f:?} with {k} right-hand sides");
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_an_error() {
        let a = grid(30, 20, -40.0);
        let symbolic = analyse(&a);
        for threads in [1, 2] {
            let got = ours(
                &symbolic,
                &a,
                Split {
                    task_work: 0.0,
                    dense_parallel_from: 0,
                    family: None,
                },
                threads,
            );
            assert!(matches!(got, Err(NotPositiveDefinite { .. })), "{threads}");
        }
    }
}

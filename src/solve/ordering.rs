//! Fill-reducing ordering of the normal matrix: the better of minimum degree and
//! geometric nested dissection, by the floating-point work of the factor they give.
//!
//! The normal matrix `A = LᵀL + …` of a surface mesh has the graph of the mesh's two-ring
//! neighbourhoods: a 2-manifold. A plane through the median vertex splits a piece of it
//! into two halves that only a thin band of vertices joins (the separator). Ordering each
//! half first and the band last keeps the Cholesky factor's fill inside the halves, and
//! the halves are cut the same way, recursively (George's nested dissection, with the
//! vertices' own positions as the geometry). Of the three axis-aligned planes through the
//! median, the one with the smallest separator is taken. Pieces of [`LEAF`] vertices or
//! fewer are not cut; their order, and a separator's, matters little (they become small
//! dense blocks of the factor).
//!
//! Neither ordering wins everywhere (measured, docs/performance.md). On the generated
//! heads (closed, with a pole at the crown) nested dissection needs half the work of
//! faer's approximate minimum degree at 50k–200k vertices; on a flat grid it wins only
//! from about 90k rows, and on ICT's artist-made face it needs 40–65% more entries. So
//! [`symbolic_cholesky`] analyses both, side by side, and keeps the cheaper (CHOLMOD's
//! default likewise tries AMD and then METIS, keeping the better). Both depend only on
//! the pattern and the positions, so the choice, the factor and every output byte are the
//! same on any number of threads.

use faer::perm::PermRef;
use faer::sparse::FaerError;
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::cholesky::{
    SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};

use crate::core::geom::V3;

/// Which ordering the factor uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ordering {
    /// faer's approximate minimum degree.
    #[default]
    MinimumDegree,
    /// [`nested_dissection`].
    NestedDissection,
}

/// Smallest matrix for which nested dissection is tried. Below it the two orderings
/// differ by a few milliseconds of factorization, less than the second analysis costs
/// (measured: at 1k rows it tripled the factor time, at 8k it broke even).
const NESTED_DISSECTION_FROM: usize = 16_384;

/// The symbolic Cholesky factorization of the matrix whose lower triangle is `lower`,
/// under whichever of the two orderings needs fewer floating-point operations (minimum
/// degree on a tie, and below [`NESTED_DISSECTION_FROM`] rows). `positions[i]` is row
/// i's vertex.
pub fn symbolic_cholesky(
    lower: SymbolicSparseColMatRef<'_, usize>,
    positions: &[V3],
) -> Result<(SymbolicCholesky<usize>, Ordering), FaerError> {
    // Always supernodal: the numeric factorization and the solves are `tree_llt`'s and
    // `tree_solve`'s, whose summation order is the same on every CPU.
    let params = faer::sparse::linalg::cholesky::CholeskySymbolicParams {
        supernodal_flop_ratio_threshold:
            faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
        ..Default::default()
    };
    let analyse = |ordering: SymmetricOrdering<'_, usize>| {
        factorize_symbolic_cholesky(lower, faer::Side::Lower, ordering, params)
    };
    if lower.ncols() < NESTED_DISSECTION_FROM {
        return Ok((analyse(SymmetricOrdering::Amd)?, Ordering::MinimumDegree));
    }
    let (amd, nd) = rayon::join(
        || analyse(SymmetricOrdering::Amd),
        || {
            let (forward, inverse) = nested_dissection(lower, positions);
            let perm = PermRef::new_checked(&forward, &inverse, forward.len());
            analyse(SymmetricOrdering::Custom(perm))
        },
    );
    let (amd, nd) = (amd?, nd?);
    Ok(if work(&nd) < work(&amd) {
        (nd, Ordering::NestedDissection)
    } else {
        (amd, Ordering::MinimumDegree)
    })
}

/// The factorization's multiply-adds, up to a constant factor: `Σ_j c_j²` over the
/// factor's columns, `c_j` the entries of column j (diagonal included).
pub fn work(symbolic: &SymbolicCholesky<usize>) -> f64 {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => s
            .col_ptr()
            .windows(2)
            .map(|w| ((w[1] - w[0]) as f64).powi(2))
            .sum(),
        SymbolicCholeskyRaw::Supernodal(s) => {
            let (begin, end) = (s.supernode_begin(), s.supernode_end());
            let below = s.col_ptr_for_row_idx();
            (0..s.n_supernodes())
                .map(|k| {
                    let cols = end[k] - begin[k];
                    let rows = cols + below[k + 1] - below[k];
                    (0..cols).map(|c| ((rows - c) as f64).powi(2)).sum::<f64>()
                })
                .sum()
        }
    }
}

/// Largest piece that is not cut again (measured: 8–32 give the same factor at 50k and
/// 200k vertices; larger leaves add fill).
const LEAF: usize = 32;

/// A fill-reducing permutation of a symmetric matrix given by its lower triangle, as
/// `(forward, inverse)`: `forward[k]` is the row eliminated k-th, `inverse[forward[k]] = k`.
/// `positions[i]` is where row i's vertex sits (any units, any axes).
pub fn nested_dissection(
    lower: SymbolicSparseColMatRef<'_, usize>,
    positions: &[V3],
) -> (Vec<usize>, Vec<usize>) {
    let n = lower.ncols();
    assert_eq!(positions.len(), n, "one position per row");
    let graph = Graph::new(lower, positions);
    let mut state = State {
        graph: &graph,
        positions,
        side: vec![0; n],
        owner: vec![u32::MAX; n],
        next_owner: 0,
        order: Vec::with_capacity(n),
    };
    state.dissect((0..n as u32).collect());
    let forward: Vec<usize> = state.order.iter().map(|&v| v as usize).collect();
    let mut inverse = vec![0; n];
    for (k, &v) in forward.iter().enumerate() {
        inverse[v] = k;
    }
    (forward, inverse)
}

/// The matrix's symmetric adjacency, diagonal left out (compressed rows).
struct Graph {
    start: Vec<usize>,
    adjacent: Vec<u32>,
    /// Per vertex, the largest coordinate difference along any axis to a neighbour: a
    /// vertex farther than this from a cutting plane has no neighbour across it.
    reach: Vec<f64>,
}

impl Graph {
    fn new(lower: SymbolicSparseColMatRef<'_, usize>, positions: &[V3]) -> Self {
        let n = lower.ncols();
        let off_diagonal = |j: usize| {
            lower
                .row_idx_of_col_raw(j)
                .iter()
                .copied()
                .filter(move |&i| i != j)
        };
        let mut start = vec![0usize; n + 1];
        for j in 0..n {
            for i in off_diagonal(j) {
                start[i + 1] += 1;
                start[j + 1] += 1;
            }
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut next = start[..n].to_vec();
        let mut adjacent = vec![0u32; start[n]];
        let mut reach = vec![0.0f64; n];
        for j in 0..n {
            for i in off_diagonal(j) {
                adjacent[next[i]] = j as u32;
                next[i] += 1;
                adjacent[next[j]] = i as u32;
                next[j] += 1;
                for a in 0..3 {
                    let d = (positions[i][a] - positions[j][a]).abs();
                    reach[i] = reach[i].max(d);
                    reach[j] = reach[j].max(d);
                }
            }
        }
        Self {
            start,
            adjacent,
            reach,
        }
    }

    fn neighbours(&self, v: u32) -> &[u32] {
        &self.adjacent[self.start[v as usize]..self.start[v as usize + 1]]
    }
}

struct State<'a> {
    graph: &'a Graph,
    positions: &'a [V3],
    /// For the piece being cut: 0 below the plane, 1 above.
    side: Vec<u8>,
    /// Which cut last labelled the vertex, so that a neighbour outside the piece being
    /// cut is told apart from one inside it.
    owner: Vec<u32>,
    next_owner: u32,
    order: Vec<u32>,
}

impl State<'_> {
    fn dissect(&mut self, mut piece: Vec<u32>) {
        if piece.len() <= LEAF {
            self.order.extend_from_slice(&piece);
            return;
        }
        let positions = self.positions;
        let mid = piece.len() / 2;
        let split_along = |piece: &mut [u32], axis: usize| {
            piece.select_nth_unstable_by(mid, |&a, &b| {
                positions[a as usize][axis]
                    .total_cmp(&positions[b as usize][axis])
                    .then(a.cmp(&b))
            });
        };
        let mut best = (usize::MAX, 0);
        for axis in 0..3 {
            split_along(&mut piece, axis);
            let size = self.separator(&piece, mid, axis).len();
            if size < best.0 {
                best = (size, axis);
            }
        }
        split_along(&mut piece, best.1);
        let separator = self.separator(&piece, mid, best.1);
        const IN_SEPARATOR: u8 = 2;
        for &v in &separator {
            self.side[v as usize] = IN_SEPARATOR;
        }
        let (below, above): (Vec<u32>, Vec<u32>) = piece
            .iter()
            .filter(|&&v| self.side[v as usize] != IN_SEPARATOR)
            .partition(|&&v| self.side[v as usize] == 0);
        if below.is_empty() || above.is_empty() {
            // Nearly all separator (a piece too densely connected to cut): leave it whole.
            self.order.extend_from_slice(&piece);
            return;
        }
        drop(piece);
        self.dissect(below);
        self.dissect(above);
        self.order.extend_from_slice(&separator);
    }

    /// Labels `piece`, partitioned at its `mid`-th vertex along `axis`, as below and above
    /// that vertex, and returns the smaller one-sided boundary: the vertices of one side
    /// with a neighbour on the other. Either set separates the two sides.
    fn separator(&mut self, piece: &[u32], mid: usize, axis: usize) -> Vec<u32> {
        let id = self.next_owner;
        self.next_owner += 1;
        for (k, &v) in piece.iter().enumerate() {
            self.owner[v as usize] = id;
            self.side[v as usize] = u8::from(k >= mid);
        }
        let plane = self.positions[piece[mid] as usize][axis];
        let mut boundary = [Vec::new(), Vec::new()];
        for &v in piece {
            if (self.positions[v as usize][axis] - plane).abs() > self.graph.reach[v as usize] {
                continue;
            }
            let s = self.side[v as usize];
            let crosses = self
                .graph
                .neighbours(v)
                .iter()
                .any(|&u| self.owner[u as usize] == id && self.side[u as usize] != s);
            if crosses {
                boundary[s as usize].push(v);
            }
        }
        let [below, above] = boundary;
        if above.len() <= below.len() {
            above
        } else {
            below
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::SymbolicSparseColMat;

    /// The lower pattern of a `w × h` grid graph joined to its two-ring (the stencil
    /// of LᵀL on a quad grid) and its vertex positions.
    fn grid(w: usize, h: usize) -> (SymbolicSparseColMat<usize>, Vec<V3>) {
        let n = w * h;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            let (x, y) = ((j % w) as i64, (j / w) as i64);
            let mut rows: Vec<usize> = Vec::new();
            for dy in -2i64..=2 {
                for dx in -2i64..=2 {
                    let (u, v) = (x + dx, y + dy);
                    if dx.abs() + dy.abs() <= 2
                        && (0..w as i64).contains(&u)
                        && (0..h as i64).contains(&v)
                    {
                        let i = (v as usize) * w + u as usize;
                        if i >= j {
                            rows.push(i);
                        }
                    }
                }
            }
            rows.sort_unstable();
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        let positions = (0..n)
            .map(|j| [(j % w) as f64, (j / w) as f64, 0.0])
            .collect();
        (
            SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            positions,
        )
    }

    #[test]
    fn is_a_permutation_and_its_inverse() {
        for (w, h) in [(1, 1), (3, 2), (7, 5), (40, 31)] {
            let (a, p) = grid(w, h);
            let (forward, inverse) = nested_dissection(a.as_ref(), &p);
            let mut seen = forward.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..w * h).collect::<Vec<_>>(), "{w}×{h}");
            for (k, &v) in forward.iter().enumerate() {
                assert_eq!(inverse[v], k);
            }
        }
    }

    /// The invariant the ordering rests on: once the separator is taken out, no edge
    /// joins the two sides, along any axis, wherever the median falls.
    #[test]
    fn a_separator_leaves_no_edge_between_the_sides() {
        let (a, mut p) = grid(23, 17);
        // Bend the grid out of its plane so that all three axes are in play.
        for q in &mut p {
            q[2] = 0.05 * q[0] * q[1];
        }
        let graph = Graph::new(a.as_ref(), &p);
        let n = p.len();
        for axis in 0..3 {
            let mut state = State {
                graph: &graph,
                positions: &p,
                side: vec![0; n],
                owner: vec![u32::MAX; n],
                next_owner: 0,
                order: Vec::new(),
            };
            let mut piece: Vec<u32> = (0..n as u32).collect();
            let mid = n / 2;
            piece.select_nth_unstable_by(mid, |&x, &y| {
                p[x as usize][axis]
                    .total_cmp(&p[y as usize][axis])
                    .then(x.cmp(&y))
            });
            let separator = state.separator(&piece, mid, axis);
            assert!(
                !separator.is_empty() && separator.len() < n / 4,
                "axis {axis}"
            );
            let mut side = state.side.clone();
            for &v in &separator {
                side[v as usize] = 2;
            }
            for v in 0..n as u32 {
                for &u in graph.neighbours(v) {
                    let (s, t) = (side[v as usize], side[u as usize]);
                    assert!(
                        s == 2 || t == 2 || s == t,
                        "axis {axis}: edge {v}–{u} crosses"
                    );
                }
            }
        }
    }

    /// The lower pattern of LᵀL on a triangle mesh: each vertex with the vertices within
    /// two edges of it.
    fn two_ring(n: usize, triangles: &[[u32; 3]]) -> SymbolicSparseColMat<usize> {
        let mut ring = vec![std::collections::BTreeSet::new(); n];
        for t in triangles {
            for a in 0..3 {
                ring[t[a] as usize].insert(t[(a + 1) % 3] as usize);
                ring[t[a] as usize].insert(t[(a + 2) % 3] as usize);
            }
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            let mut rows = std::collections::BTreeSet::from([j]);
            for &k in &ring[j] {
                rows.insert(k);
                rows.extend(ring[k].iter().copied());
            }
            row_idx.extend(rows.into_iter().filter(|&i| i >= j));
            col_ptr.push(row_idx.len());
        }
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx)
    }

    /// The generated head with its UV seam welded, as the solve sees it.
    fn welded_head(nu: usize, nv: usize) -> (SymbolicSparseColMat<usize>, Vec<V3>) {
        let head = crate::tools::fixtures::head_mesh(nu, nv);
        let mut first = std::collections::HashMap::new();
        let mut welded = Vec::new();
        let index: Vec<u32> = head
            .positions
            .iter()
            .map(|p| {
                *first.entry(p.map(f64::to_bits)).or_insert_with(|| {
                    welded.push(*p);
                    welded.len() as u32 - 1
                })
            })
            .collect();
        let triangles: Vec<[u32; 3]> = head
            .triangles
            .iter()
            .map(|t| t.map(|v| index[v as usize]))
            .collect();
        (two_ring(welded.len(), &triangles), welded)
    }

    /// Each ordering wins somewhere, and the one kept is the one with less work: minimum
    /// degree on a flat 200 × 200 grid, nested dissection on the generated (closed) head
    /// of 20k vertices (at 200k it needs half of minimum degree's work). Below the size
    /// where it is tried, minimum degree whatever the work.
    #[test]
    fn keeps_the_ordering_with_less_work() {
        let cases = [
            ("grid", grid(200, 200), Ordering::MinimumDegree),
            ("head", welded_head(200, 100), Ordering::NestedDissection),
            ("small head", welded_head(96, 50), Ordering::MinimumDegree),
        ];
        for (name, (a, p), expected) in cases {
            let (kept, ordering) = symbolic_cholesky(a.as_ref(), &p).unwrap();
            let (forward, inverse) = nested_dissection(a.as_ref(), &p);
            let perm = PermRef::new_checked(&forward, &inverse, forward.len());
            let analyse = |ordering| {
                factorize_symbolic_cholesky(
                    a.as_ref(),
                    faer::Side::Lower,
                    ordering,
                    Default::default(),
                )
                .unwrap()
            };
            let nd = work(&analyse(SymmetricOrdering::Custom(perm)));
            let amd = work(&analyse(SymmetricOrdering::Amd));
            eprintln!(
                "{name} ({} rows): nested dissection {nd:.3e}, minimum degree {amd:.3e}",
                p.len()
            );
            assert_eq!(ordering, expected, "{name}: nd {nd:.3e} amd {amd:.3e}");
            if p.len() >= NESTED_DISSECTION_FROM {
                assert_eq!(work(&kept), nd.min(amd), "{name}");
            } else {
                assert!(
                    nd < amd,
                    "{name}: the small head is one nested dissection would win"
                );
            }
        }
    }

    /// `work` is the sum of squared column counts whichever form faer picked: checked
    /// against the column counts of a simplicial and a supernodal analysis of one matrix.
    #[test]
    fn work_counts_the_same_in_either_form() {
        use faer::sparse::linalg::SupernodalThreshold;
        use faer::sparse::linalg::cholesky::CholeskySymbolicParams;
        let (a, _) = grid(30, 20);
        let analyse = |threshold| {
            let params = CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: threshold,
                supernodal_params: faer::sparse::linalg::SymbolicSupernodalParams { relax: None },
                ..Default::default()
            };
            factorize_symbolic_cholesky(
                a.as_ref(),
                faer::Side::Lower,
                SymmetricOrdering::Amd,
                params,
            )
            .unwrap()
        };
        let simplicial = analyse(SupernodalThreshold::FORCE_SIMPLICIAL);
        let supernodal = analyse(SupernodalThreshold::FORCE_SUPERNODAL);
        assert!(matches!(
            simplicial.raw(),
            SymbolicCholeskyRaw::Simplicial(_)
        ));
        assert!(matches!(
            supernodal.raw(),
            SymbolicCholeskyRaw::Supernodal(_)
        ));
        assert!(work(&simplicial) > 0.0);
        assert_eq!(work(&simplicial), work(&supernodal));
    }

    /// Every vertex at one point: ties are cut by index, and the result is still a
    /// permutation, the same on every call.
    #[test]
    fn coincident_positions_still_give_a_permutation() {
        let (a, _) = grid(9, 9);
        let same = vec![[0.5; 3]; 81];
        let (forward, _) = nested_dissection(a.as_ref(), &same);
        let mut seen = forward.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..81).collect::<Vec<_>>());
        assert_eq!(nested_dissection(a.as_ref(), &same).0, forward);
    }
}

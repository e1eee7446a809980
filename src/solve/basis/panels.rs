//! B repacked for the per-frame product's kernels: panels of [`PANEL`] rows, column k of
//! a panel contiguous.

use faer::MatRef;

use crate::core::geom::V3;

/// Rows of B per panel: four AVX-512 registers of doubles, eight AVX2 ones.
pub(super) const PANEL: usize = 32;

/// B (n × m) in panels of [`PANEL`] rows: panel p holds column k's rows
/// `p·PANEL .. p·PANEL + PANEL` at `(p·m + k)·PANEL`, zero padded past n.
#[derive(Debug, Clone)]
pub(super) struct Panels {
    n: usize,
    m: usize,
    data: Vec<f64>,
}

impl Panels {
    pub(super) fn new(b: MatRef<'_, f64>) -> Self {
        let (n, m) = (b.nrows(), b.ncols());
        let count = n.div_ceil(PANEL);
        let mut data = vec![0.0; count * m * PANEL];
        for (p, panel) in data.chunks_exact_mut(m * PANEL).enumerate() {
            for (k, col) in panel.chunks_exact_mut(PANEL).enumerate() {
                for (r, v) in col.iter_mut().enumerate() {
                    let i = p * PANEL + r;
                    if i < n {
                        *v = b[(i, k)];
                    }
                }
            }
        }
        Self { n, m, data }
    }

    pub(super) fn n(&self) -> usize {
        self.n
    }

    pub(super) fn m(&self) -> usize {
        self.m
    }

    /// Panel p: m columns of [`PANEL`] values.
    pub(super) fn panel(&self, p: usize) -> &[f64] {
        &self.data[p * self.m * PANEL..(p + 1) * self.m * PANEL]
    }

    /// `base` padded to whole panels, interleaved (`x y z` per vertex); zeros for none.
    pub(super) fn padded_base(&self, base: Option<&[V3]>) -> Vec<f64> {
        let mut out = vec![0.0; self.n.div_ceil(PANEL) * PANEL * 3];
        if let Some(b) = base {
            out[..self.n * 3].copy_from_slice(b.as_flattened());
        }
        out
    }
}

//! The per-frame product `out[f] = base + B d_f` for the scalar kernel family, with the
//! SIMD kernels' operations in their order: every output value is
//! `base[i][c] + fma(B[i,m-1], d[m-1][c], ... fma(B[i,0], d[0][c], 0))`. One body compiled
//! per family ([`crate::solve::dense`]'s dispatch); a register tile is [`ROWS`] vertices ×
//! [`FRAMES`] frames × 3 coordinates, the vertices in SIMD lanes.

use super::panels::{PANEL, Panels};
use crate::core::geom::V3;
use crate::solve::dense::dispatch;

/// Vertices per register tile (two AVX2 registers).
const ROWS: usize = 8;
/// Frames per register tile.
const FRAMES: usize = 2;

/// One task: `out[f] = base + B d_f` for the `frames.len() / m` frames of `frames`,
/// `base` from [`Panels::padded_base`].
pub(super) fn apply_task(panels: &Panels, frames: &[V3], base: &[f64], out: &mut [&mut [f64]]) {
    let (n, m) = (panels.n(), panels.m());
    let count = frames.len() / m;
    assert_eq!(frames.len(), count * m);
    assert_eq!(out.len(), count);
    assert!(out.iter().all(|o| o.len() == n * 3));
    assert_eq!(base.len(), n.div_ceil(PANEL) * PANEL * 3);
    dispatch!(task_body(panels, frames.as_flattened(), base, out));
}

#[inline(always)]
fn task_body<const MR: usize, const NR: usize>(
    panels: &Panels,
    d: &[f64],
    base: &[f64],
    out: &mut [&mut [f64]],
) {
    let (n, m) = (panels.n(), panels.m());
    let count = out.len();
    for p in 0..n.div_ceil(PANEL) {
        let panel = panels.panel(p);
        let base = &base[p * PANEL * 3..(p + 1) * PANEL * 3];
        for g in 0..PANEL / ROWS {
            let i0 = p * PANEL + g * ROWS;
            if i0 >= n {
                break;
            }
            let rows = ROWS.min(n - i0);
            let mut f = 0;
            while f + FRAMES <= count {
                tile::<FRAMES>(panel, g, m, &d[f * m * 3..], base, out, f, i0, rows);
                f += FRAMES;
            }
            while f < count {
                tile::<1>(panel, g, m, &d[f * m * 3..], base, out, f, i0, rows);
                f += 1;
            }
        }
    }
}

/// Rows `g·ROWS ..` of a panel × frames `f0 .. f0 + F` (`d` starts at frame f0), the
/// first `rows` of them written to vertices `i0 ..`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn tile<const F: usize>(
    panel: &[f64],
    g: usize,
    m: usize,
    d: &[f64],
    base: &[f64],
    out: &mut [&mut [f64]],
    f0: usize,
    i0: usize,
    rows: usize,
) {
    // acc[f][c][r]: coordinate c of frame f for row g·ROWS + r of the panel.
    let mut acc = [[[0.0f64; ROWS]; 3]; F];
    for k in 0..m {
        let b: &[f64; ROWS] = panel[k * PANEL + g * ROWS..][..ROWS].try_into().unwrap();
        for f in 0..F {
            for c in 0..3 {
                let s = d[(f * m + k) * 3 + c];
                for r in 0..ROWS {
                    acc[f][c][r] = b[r].mul_add(s, acc[f][c][r]);
                }
            }
        }
    }
    let base = &base[g * ROWS * 3..(g + 1) * ROWS * 3];
    for f in 0..F {
        let o = &mut out[f0 + f][i0 * 3..(i0 + rows) * 3];
        for r in 0..rows {
            for c in 0..3 {
                o[r * 3 + c] = acc[f][c][r] + base[r * 3 + c];
            }
        }
    }
}

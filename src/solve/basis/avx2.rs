//! The AVX2 + FMA kernel of [`super::ResponseBasis::apply_frames_into`]: `out[f] = base +
//! B d_f` in one pass, like the AVX-512 one, on 256-bit registers.
//!
//! A register tile is 8 vertices (two registers) of one panel × [`FRAMES`] frames × 3
//! coordinates: 12 accumulators. Per column k it loads 2 registers of B and broadcasts 6
//! displacements into 12 fused multiply-adds. The accumulators are interleaved to
//! `x y z x y z ...` by in-lane shuffles and lane permutes, `base` is added, and the 24
//! values of a frame go out as six 32-byte stores. (Non-temporal stores, as the AVX-512
//! kernel uses, are slower here: a caller's buffer is rarely 32-byte aligned, and the
//! partial lines at each tile's ends cost more than the reads for ownership they save.)
//!
//! Every output value is `base[i][c] + fma(B[i,m-1], d[m-1][c], ... fma(B[i,0], d[0][c], 0))`,
//! the operations and order of [`super::fixed`] and of the AVX-512 kernel: the same bytes.

use std::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_broadcast_sd, _mm256_fmadd_pd, _mm256_loadu_pd,
    _mm256_permute2f128_pd, _mm256_setzero_pd, _mm256_shuffle_pd, _mm256_storeu_pd,
};

use super::panels::{PANEL, Panels};
use crate::core::geom::V3;

/// Vertices per register tile (two registers).
const ROWS: usize = 8;
/// Frames per register tile.
const FRAMES: usize = 2;

impl Panels {
    /// One task: `out[f] = base + B d_f` for the `frames.len() / m` frames of `frames`
    /// (frame-major, #F × m), `out[f]` being n × 3, `base` from [`Self::padded_base`].
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn apply_task_avx2(
        &self,
        frames: &[V3],
        base: &[f64],
        out: &mut [&mut [f64]],
    ) {
        let (n, m) = (self.n(), self.m());
        let count = frames.len() / m;
        assert_eq!(frames.len(), count * m);
        assert_eq!(out.len(), count);
        assert!(out.iter().all(|o| o.len() == n * 3));
        assert_eq!(base.len(), n.div_ceil(PANEL) * PANEL * 3);
        let d = frames.as_flattened();
        for p in 0..n.div_ceil(PANEL) {
            let panel = self.panel(p);
            // Frames outermost within a panel: the panel (m·PANEL values) and the frames'
            // displacements both stay in L1.
            let groups = (PANEL / ROWS).min((n - p * PANEL).div_ceil(ROWS));
            let mut f = 0;
            while f < count {
                let take = FRAMES.min(count - f);
                for g in 0..groups {
                    let i0 = p * PANEL + g * ROWS;
                    let d = &d[f * m * 3..];
                    // SAFETY: AVX2 and FMA are enabled here; `tile` reads within the slices.
                    unsafe {
                        if take == FRAMES {
                            tile::<FRAMES>(panel, g, m, d, base, out, f, i0, n)
                        } else {
                            tile::<1>(panel, g, m, d, base, out, f, i0, n)
                        }
                    };
                }
                f += take;
            }
        }
    }
}

/// Rows `g·ROWS ..` of a panel × frames `f0 .. f0 + F` (`d` starts at frame f0), written
/// to vertices `i0 .. min(i0 + ROWS, n)`.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn tile<const F: usize>(
    panel: &[f64],
    g: usize,
    m: usize,
    d: &[f64],
    base: &[f64],
    out: &mut [&mut [f64]],
    f0: usize,
    i0: usize,
    n: usize,
) {
    debug_assert!(panel.len() == m * PANEL && d.len() >= F * m * 3);
    debug_assert!(out.len() >= f0 + F && i0 < n);
    // acc[3 f + c][h]: coordinate c of frame f for rows 4 h .. 4 h + 4 of the tile.
    let mut acc = [[_mm256_setzero_pd(); 2]; 3 * FRAMES];
    let b = panel.as_ptr();
    let dp = d.as_ptr();
    for k in 0..m {
        // SAFETY: k < m, so the panel has ROWS values at k·PANEL + g·ROWS, and d has
        // frame f's three values at (f m + k)·3 for f < F.
        unsafe {
            let col = b.add(k * PANEL + g * ROWS);
            let bv = [_mm256_loadu_pd(col), _mm256_loadu_pd(col.add(4))];
            for f in 0..F {
                for c in 0..3 {
                    let s = _mm256_broadcast_sd(&*dp.add((f * m + k) * 3 + c));
                    for h in 0..2 {
                        acc[3 * f + c][h] = _mm256_fmadd_pd(bv[h], s, acc[3 * f + c][h]);
                    }
                }
            }
        }
    }
    let rows = ROWS.min(n - i0);
    // The base of global vertex i0 sits at offset i0·3 of the padded base.
    let base = &base[i0 * 3..i0 * 3 + ROWS * 3];
    for f in 0..F {
        let mut r = [_mm256_setzero_pd(); 6];
        for h in 0..2 {
            let xyz = interleave(acc[3 * f][h], acc[3 * f + 1][h], acc[3 * f + 2][h]);
            for (q, v) in xyz.into_iter().enumerate() {
                let at = h * 12 + q * 4;
                // SAFETY: `base` holds ROWS·3 values and at + 4 <= ROWS·3.
                r[3 * h + q] = _mm256_add_pd(v, unsafe { _mm256_loadu_pd(base.as_ptr().add(at)) });
            }
        }
        let o = &mut out[f0 + f][i0 * 3..(i0 + rows) * 3];
        if rows == ROWS {
            let dst = o.as_mut_ptr();
            for (q, v) in r.iter().enumerate() {
                // SAFETY: `o` holds ROWS·3 = 24 values, six registers.
                unsafe { _mm256_storeu_pd(dst.add(4 * q), *v) };
            }
        } else {
            let mut spill = [0.0f64; ROWS * 3];
            for (q, v) in r.iter().enumerate() {
                // SAFETY: the spill holds six registers.
                unsafe { _mm256_storeu_pd(spill.as_mut_ptr().add(4 * q), *v) };
            }
            o.copy_from_slice(&spill[..rows * 3]);
        }
    }
}

/// `x`, `y`, `z` (4 vertices each) as `x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3`.
#[target_feature(enable = "avx2")]
#[inline]
fn interleave(x: __m256d, y: __m256d, z: __m256d) -> [__m256d; 3] {
    // In-lane pairs: [x0 y0 | x2 y2], [z0 x1 | z2 x3], [y1 z1 | y3 z3].
    let xy = _mm256_shuffle_pd::<0b0000>(x, y);
    let zx = _mm256_shuffle_pd::<0b1010>(z, x);
    let yz = _mm256_shuffle_pd::<0b1111>(y, z);
    [
        _mm256_permute2f128_pd::<0x20>(xy, zx),
        _mm256_permute2f128_pd::<0x30>(yz, xy),
        _mm256_permute2f128_pd::<0x31>(zx, yz),
    ]
}

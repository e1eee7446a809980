//! The AVX-512 kernel of [`super::ResponseBasis::apply_frames_into`]: `out[f] = base + B d_f`
//! in one pass, with no scratch and no separate interleave.
//!
//! B is repacked once into panels of [`PANEL`] rows (column k of a panel is 32 contiguous
//! doubles, four registers). A register tile is one panel × [`FRAMES`] frames × 3
//! coordinates: 24 accumulators, each 8 vertices of one coordinate of one frame. Per
//! column k the tile loads 4 registers of B and broadcasts 6 displacements into 24 fused
//! multiply-adds, so the multiply-adds, not the loads, set the pace. The panel (10 KiB at
//! 41 markers) stays in L1 while every frame of a task is computed. The accumulators are
//! interleaved to `x y z x y z ...` by two-source permutes, `base` is added, and the
//! result is stored straight into each frame's n × 3 output.
//!
//! Every output value is `base[i][c] + fma(B[i,m-1], d[m-1][c], ... fma(B[i,0], d[0][c], 0))`,
//! the same operations in the same order wherever the vertex sits in a panel and whichever
//! task computes the frame: the bytes do not depend on the thread count or on the chunking.

use std::arch::x86_64::{
    __m512d, __m512i, __mmask8, _mm_sfence, _mm512_add_epi64, _mm512_add_pd, _mm512_fmadd_pd,
    _mm512_loadu_pd, _mm512_mask_storeu_pd, _mm512_permutex2var_pd, _mm512_set1_epi64,
    _mm512_set1_pd, _mm512_setr_epi64, _mm512_setzero_pd, _mm512_storeu_pd, _mm512_stream_pd,
};

use super::panels::{PANEL, Panels};
use crate::core::geom::V3;

/// Frames per register tile.
const FRAMES: usize = 2;

impl Panels {
    /// One task: `out[f] = base + B d_f` for the `frames.len() / m` frames of `frames`
    /// (frame-major, #F × m), `out[f]` being n × 3, `base` from [`Self::padded_base`].
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn apply_task(&self, frames: &[V3], base: &[f64], out: &mut [&mut [f64]]) {
        let (n, m) = (self.n(), self.m());
        let count = frames.len() / m;
        assert_eq!(frames.len(), count * m);
        assert_eq!(out.len(), count);
        assert!(out.iter().all(|o| o.len() == n * 3));
        assert_eq!(base.len(), n.div_ceil(PANEL) * PANEL * 3);
        let d = frames.as_flattened();
        for p in 0..n.div_ceil(PANEL) {
            let panel = self.panel(p);
            let base = &base[p * PANEL * 3..(p + 1) * PANEL * 3];
            let mut f = 0;
            while f + FRAMES <= count {
                // SAFETY: AVX-512F is enabled here; the slices have the lengths `tile` reads.
                unsafe { self.tile::<FRAMES>(panel, &d[f * m * 3..], base, out, f, p) };
                f += FRAMES;
            }
            while f < count {
                // SAFETY: as above.
                unsafe { self.tile::<1>(panel, &d[f * m * 3..], base, out, f, p) };
                f += 1;
            }
        }
        // The streaming stores are weakly ordered: make them visible before the task ends.
        _mm_sfence();
    }

    /// Panel `p` × frames `f0 .. f0 + F`: `d` starts at frame f0.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn tile<const F: usize>(
        &self,
        panel: &[f64],
        d: &[f64],
        base: &[f64],
        out: &mut [&mut [f64]],
        f0: usize,
        p: usize,
    ) {
        let (n, m) = (self.n(), self.m());
        debug_assert!(panel.len() == m * PANEL && d.len() >= F * m * 3);
        debug_assert!(base.len() == PANEL * 3 && out.len() >= f0 + F);
        // acc[3 f + c][g]: coordinate c of frame f for rows 8 g .. 8 g + 8 of the panel.
        let mut acc = [[_mm512_setzero_pd(); 4]; 3 * FRAMES];
        let b = panel.as_ptr();
        let dp = d.as_ptr();
        for k in 0..m {
            // SAFETY: k < m, so the panel has PANEL values at k·PANEL and d has frame f's
            // three values at (f m + k)·3 for f < F.
            unsafe {
                let col = b.add(k * PANEL);
                let bv = [
                    _mm512_loadu_pd(col),
                    _mm512_loadu_pd(col.add(8)),
                    _mm512_loadu_pd(col.add(16)),
                    _mm512_loadu_pd(col.add(24)),
                ];
                for f in 0..F {
                    for c in 0..3 {
                        let s = _mm512_set1_pd(*dp.add((f * m + k) * 3 + c));
                        for g in 0..4 {
                            acc[3 * f + c][g] = _mm512_fmadd_pd(bv[g], s, acc[3 * f + c][g]);
                        }
                    }
                }
            }
        }
        let i0 = p * PANEL;
        let rows = PANEL.min(n - i0);
        for f in 0..F {
            // The frame's 32 vertices as 12 registers of `x y z` triples, plus base.
            let mut r = [_mm512_setzero_pd(); 12];
            for g in 0..4 {
                let xyz = interleave(acc[3 * f][g], acc[3 * f + 1][g], acc[3 * f + 2][g]);
                for (q, v) in xyz.into_iter().enumerate() {
                    let at = g * 24 + q * 8;
                    // SAFETY: `base` holds PANEL·3 values and at + 8 <= PANEL·3.
                    r[3 * g + q] =
                        _mm512_add_pd(v, unsafe { _mm512_loadu_pd(base.as_ptr().add(at)) });
                }
            }
            let o = &mut out[f0 + f][i0 * 3..(i0 + rows) * 3];
            if rows == PANEL {
                // SAFETY: `o` holds PANEL·3 values.
                unsafe { store_streaming(o.as_mut_ptr(), &r) };
            } else {
                let mut spill = [0.0f64; PANEL * 3];
                for (q, v) in r.iter().enumerate() {
                    // SAFETY: the spill holds 12 registers.
                    unsafe { _mm512_storeu_pd(spill.as_mut_ptr().add(8 * q), *v) };
                }
                o.copy_from_slice(&spill[..rows * 3]);
            }
        }
    }
}

/// Stores the 96 doubles of `r` at `dst` (8-byte aligned, not necessarily 64) so that
/// every cache line wholly inside goes out with a non-temporal store (no read for
/// ownership: the output is written once and not read back here, and at 8k vertices the
/// plain stores cost half the time of the product). The two lines at the ends, shared
/// with the neighbouring panels, get ordinary masked stores. The caller fences.
///
/// # Safety
/// `dst` must be valid for 96 doubles and AVX-512F available.
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn store_streaming(dst: *mut f64, r: &[__m512d; 12]) {
    let shift = (dst as usize / 8) % 8;
    // SAFETY: the caller's promise; every store is within dst .. dst + 96.
    unsafe {
        if shift == 0 {
            for (q, v) in r.iter().enumerate() {
                _mm512_stream_pd(dst.add(8 * q), *v);
            }
            return;
        }
        // Line j (from dst - shift) holds r[j-1][8-shift..] then r[j][..8-shift].
        let line = dst.sub(shift);
        let idx = _mm512_add_epi64(
            _mm512_set1_epi64((8 - shift) as i64),
            _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let zero = _mm512_setzero_pd();
        let head = _mm512_permutex2var_pd(zero, idx, r[0]);
        _mm512_mask_storeu_pd(line, (0xffu8 << shift) as __mmask8, head);
        for j in 1..12 {
            _mm512_stream_pd(line.add(8 * j), _mm512_permutex2var_pd(r[j - 1], idx, r[j]));
        }
        let tail = _mm512_permutex2var_pd(r[11], idx, zero);
        _mm512_mask_storeu_pd(line.add(96), ((1u16 << shift) - 1) as __mmask8, tail);
    }
}

/// `x`, `y`, `z` (8 vertices each) as `x0 y0 z0 x1 ... z7` in three registers.
#[target_feature(enable = "avx512f")]
#[inline]
fn interleave(x: __m512d, y: __m512d, z: __m512d) -> [__m512d; 3] {
    // Indices 0-7 pick from the first operand, 8-15 from the second.
    let idx = |a: [i64; 8]| -> __m512i {
        _mm512_setr_epi64(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])
    };
    let xy0 = _mm512_permutex2var_pd(x, idx([0, 8, 0, 1, 9, 0, 2, 10]), y);
    let o0 = _mm512_permutex2var_pd(xy0, idx([0, 1, 8, 3, 4, 9, 6, 7]), z);
    let xy1 = _mm512_permutex2var_pd(x, idx([0, 3, 11, 0, 4, 12, 0, 5]), y);
    let o1 = _mm512_permutex2var_pd(xy1, idx([10, 1, 2, 11, 4, 5, 12, 7]), z);
    let xy2 = _mm512_permutex2var_pd(x, idx([13, 0, 6, 14, 0, 7, 15, 0]), y);
    let o2 = _mm512_permutex2var_pd(xy2, idx([0, 13, 2, 3, 14, 5, 6, 15]), z);
    [o0, o1, o2]
}

//! The response basis: the solution is affine in the constraint displacements,
//! `U = B d` (B: #V × #M, d: #M × 3), for the Laplacian solve (`B = A^-1 Sᵀ W²`) and
//! for RBF cloning alike. A keyframe is one small dense product; a clip is a matrix product.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use rayon::prelude::*;

use crate::core::geom::V3;
use crate::solve::dense;
use crate::solve::simd::{Family, family};

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod fixed;
mod panels;

/// Frames per dense product. Fixed, so that the floating-point work per frame (and so the
/// output bytes) do not depend on the number of threads.
pub const FRAMES_PER_CHUNK: usize = 64;

/// Rows of B per dense product in [`ResponseBasis::apply_frames_into`]: the scratch
/// (GEMM_ROWS × 3 × FRAMES_PER_CHUNK doubles, 3 MiB) stays in L2/L3 and is reused.
pub const GEMM_ROWS: usize = 2048;

/// `U = B d`: #V × #M, column-major (column k = response of vertex positions to a unit
/// displacement of constraint k, in every coordinate).
#[derive(Debug, Clone)]
pub struct ResponseBasis {
    mat: Mat<f64>,
    /// B repacked for the per-frame kernels, built on first use.
    panels: std::sync::OnceLock<panels::Panels>,
    /// faer's product (`solve.fast_math`), whose order depends on the CPU.
    fast_math: bool,
}

impl ResponseBasis {
    /// From a column-major #V × #M array.
    pub fn from_col_major(n: usize, m: usize, values: &[f64]) -> Self {
        assert_eq!(values.len(), n * m);
        Self::from_mat(Mat::from_fn(n, m, |i, j| values[j * n + i]))
    }

    pub(crate) fn from_mat(mat: Mat<f64>) -> Self {
        Self {
            mat,
            panels: std::sync::OnceLock::new(),
            fast_math: false,
        }
    }

    /// faer's product for every call from now on (`solve.fast_math`: the bytes then
    /// depend on the CPU), or the fixed-order kernels (the default).
    pub fn set_fast_math(&mut self, on: bool) {
        self.fast_math = on;
    }

    /// Number of vertices (#V).
    pub fn vertices(&self) -> usize {
        self.mat.nrows()
    }

    /// Number of constraints (#M).
    pub fn constraints(&self) -> usize {
        self.mat.ncols()
    }

    /// `B[i, k]`.
    pub fn get(&self, i: usize, k: usize) -> f64 {
        self.mat[(i, k)]
    }

    /// Displacement of every vertex for one frame of constraint displacements (#M).
    pub fn apply(&self, d: &[V3]) -> Vec<V3> {
        self.apply_frames(&[d.to_vec()])
            .pop()
            .expect("one frame in, one out")
    }

    /// Displacements for many frames, `frames[f]` being #M constraint displacements.
    /// Chunks of [`FRAMES_PER_CHUNK`] frames run in parallel; the result is in frame order
    /// and bit-identical for any thread count. The product of
    /// [`Self::apply_frames_into`], written straight into one `Vec` per frame.
    pub fn apply_frames(&self, frames: &[Vec<V3>]) -> Vec<Vec<V3>> {
        let (n, m) = (self.vertices(), self.constraints());
        for f in frames {
            assert_eq!(
                f.len(),
                m,
                "frame has {} constraint displacements, basis has {m}",
                f.len()
            );
        }
        // One fresh (calloc'd) allocation per frame: `vec![v; F]` would copy the zeros.
        let mut out: Vec<Vec<V3>> = frames.iter().map(|_| vec![[0.0; 3]; n]).collect();
        if n == 0 || frames.is_empty() {
            return out;
        }
        let flat: Vec<V3> = frames.iter().flatten().copied().collect();
        let mut views: Vec<&mut [f64]> = out.iter_mut().map(|o| o.as_flattened_mut()).collect();
        self.product(&flat, None, &mut views, false);
        out
    }

    /// `out[f] = base + B d_f` for every frame, written straight into the caller's buffer:
    /// `frames` is frame-major (#F × #M), `out` is #F × #V × 3 (C order: the layout of a
    /// glTF VEC3 array and of a NumPy (F, n, 3) array), `base` is #V or none (zero).
    ///
    /// Chunks of [`FRAMES_PER_CHUNK`] frames run in parallel. The product, the interleave
    /// and `base` are one fused kernel of the family in force (`basis/avx512.rs`,
    /// `basis/avx2.rs`, `basis/fixed.rs`), each output value summed in marker order with fused
    /// multiply-adds: the bytes depend neither on the thread count nor on the CPU.
    /// [`Self::apply_frames_into_faer`] differs from it by rounding (~1e-16 relative).
    pub fn apply_frames_into(&self, frames: &[V3], base: Option<&[V3]>, out: &mut [f64]) {
        if self.frame_count(frames, base, out) == 0 {
            return;
        }
        let mut views: Vec<&mut [f64]> = out.chunks_exact_mut(self.vertices() * 3).collect();
        self.product(frames, base, &mut views, false);
    }

    /// [`Self::apply_frames_into`] on faer's matmul, on any CPU: per chunk, D is #M × 3k
    /// and B is multiplied in blocks of [`GEMM_ROWS`] rows into one scratch (3 MiB: L3,
    /// not L2) that is interleaved into `out`, so nothing of the size of a frame is
    /// allocated and no fresh memory is faulted in per call (docs/performance.md: 2.3×
    /// faster than the former per-chunk n × 192 scratch at 50k vertices, 9× at 200k).
    /// The bytes are those of one faer product per chunk.
    pub fn apply_frames_into_faer(&self, frames: &[V3], base: Option<&[V3]>, out: &mut [f64]) {
        if self.frame_count(frames, base, out) == 0 {
            return;
        }
        let mut views: Vec<&mut [f64]> = out.chunks_exact_mut(self.vertices() * 3).collect();
        self.product(frames, base, &mut views, true);
    }

    /// `out[f] = base + B d_f` into one n × 3 slice per frame (shapes checked by the
    /// callers): the fixed-order kernel, or faer's matmul when `faer` is true.
    fn product(&self, frames: &[V3], base: Option<&[V3]>, out: &mut [&mut [f64]], faer: bool) {
        self.product_with(frames, base, out, (!faer && !self.fast_math).then(family));
    }

    /// [`Self::product`] with the given kernel family (`None`: faer).
    fn product_with(
        &self,
        frames: &[V3],
        base: Option<&[V3]>,
        out: &mut [&mut [f64]],
        fam: Option<Family>,
    ) {
        let m = self.constraints();
        let Some(fam) = fam else {
            out.par_chunks_mut(FRAMES_PER_CHUNK)
                .zip(frames.par_chunks(FRAMES_PER_CHUNK * m))
                .for_each(|(o, d)| self.apply_chunk_into(d, base, o));
            return;
        };
        let panels = self
            .panels
            .get_or_init(|| panels::Panels::new(self.mat.as_ref()));
        let base = panels.padded_base(base);
        out.par_chunks_mut(FRAMES_PER_CHUNK)
            .zip(frames.par_chunks(FRAMES_PER_CHUNK * m))
            .for_each(|(o, d)| match fam {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: the family is in force only where the CPU has AVX-512F.
                Family::Avx512 => unsafe { panels.apply_task(d, &base, o) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: the family is in force only where the CPU has AVX2 and FMA.
                Family::Avx2 => unsafe { panels.apply_task_avx2(d, &base, o) },
                _ => fixed::apply_task(panels, d, &base, o),
            });
    }

    /// Checks the shapes of an `apply_frames_into` call; the frames to compute (0 when
    /// there are no frames or no vertices).
    fn frame_count(&self, frames: &[V3], base: Option<&[V3]>, out: &[f64]) -> usize {
        let (n, m) = (self.vertices(), self.constraints());
        assert!(
            m > 0 && frames.len().is_multiple_of(m),
            "frames are F × {m}"
        );
        let count = frames.len() / m;
        assert_eq!(out.len(), count * n * 3, "out is F × n × 3");
        if let Some(b) = base {
            assert_eq!(b.len(), n, "base is n positions");
        }
        if n == 0 { 0 } else { count }
    }

    /// Which product [`Self::apply_frames_into`] runs, in words.
    pub fn kernel(&self) -> &'static str {
        match family() {
            Family::Avx512 => {
                "fused AVX-512 kernel: B in 32-row panels, 32 vertices × 2 frames × 3 coordinates per register tile, V0 added and the result interleaved and streamed straight into the buffer"
            }
            Family::Avx2 => {
                "fused AVX2 kernel (the fixed-order body for AVX2 + FMA): B in 32-row panels, 8 vertices × 2 frames × 3 coordinates per register tile, V0 added and interleaved into the buffer"
            }
            Family::Scalar => {
                "fused scalar kernel (the fixed-order body without SIMD): B in 32-row panels, V0 added and interleaved into the buffer"
            }
        }
    }

    fn apply_chunk_into(&self, frames: &[V3], base: Option<&[V3]>, out: &mut [&mut [f64]]) {
        use faer::reborrow::{Reborrow, ReborrowMut};
        let (n, m) = (self.vertices(), self.constraints());
        let k = frames.len() / m;
        // D: #M × 3k, column 3f + c = coordinate c of frame f.
        let d = Mat::<f64>::from_fn(m, 3 * k, |j, col| frames[(col / 3) * m + j][col % 3]);
        let mut scratch = Mat::<f64>::zeros(GEMM_ROWS.min(n), 3 * k);
        for i0 in (0..n).step_by(GEMM_ROWS) {
            let rows = GEMM_ROWS.min(n - i0);
            let mut s = scratch.as_mut().subrows_mut(0, rows);
            matmul(
                s.rb_mut(),
                Accum::Replace,
                self.mat.as_ref().subrows(i0, rows),
                d.as_ref(),
                1.0,
                Par::Seq,
            );
            for f in 0..k {
                let (cx, cy, cz) = (
                    s.rb().col(3 * f),
                    s.rb().col(3 * f + 1),
                    s.rb().col(3 * f + 2),
                );
                let o = &mut out[f][i0 * 3..(i0 + rows) * 3];
                match base {
                    Some(b) => {
                        for (i, (o, p)) in o.chunks_exact_mut(3).zip(&b[i0..i0 + rows]).enumerate()
                        {
                            o[0] = p[0] + cx[i];
                            o[1] = p[1] + cy[i];
                            o[2] = p[2] + cz[i];
                        }
                    }
                    None => {
                        for (i, o) in o.chunks_exact_mut(3).enumerate() {
                            o[0] = cx[i];
                            o[1] = cy[i];
                            o[2] = cz[i];
                        }
                    }
                }
            }
        }
    }

    /// Rows `rows` of `B M` for a small #M × c matrix: rows.len() × c.
    pub(crate) fn times(&self, rows: std::ops::Range<usize>, rhs: &Mat<f64>) -> Mat<f64> {
        dense::product(
            self.mat.as_ref().subrows(rows.start, rows.len()),
            rhs.as_ref(),
        )
    }

    /// Gram matrix `Bᵀ B` (#M × #M, row-major): inner products of vertex-space responses,
    /// so `|U|² = Σ_c d_cᵀ G d_c` needs no dense frame.
    pub fn gram(&self) -> Vec<f64> {
        let m = self.constraints();
        let g = dense::product(self.mat.transpose(), self.mat.as_ref());
        (0..m * m).map(|k| g[(k / m, k % m)]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn apply_frames_into_is_the_plain_product() {
        // n not a multiple of GEMM_ROWS, frames not a multiple of FRAMES_PER_CHUNK.
        let (n, m, frames) = (GEMM_ROWS + 37, 5, FRAMES_PER_CHUNK + 3);
        let vals: Vec<f64> = (0..n * m)
            .map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect();
        let b = ResponseBasis::from_col_major(n, m, &vals);
        let d: Vec<V3> = (0..frames * m)
            .map(|i| [(i % 13) as f64 * 0.1, 0.2, -((i % 7) as f64)])
            .collect();
        let base: Vec<V3> = (0..n).map(|i| [i as f64, 1.0, -2.0]).collect();
        let mut out = vec![f64::NAN; frames * n * 3];
        b.apply_frames_into(&d, Some(&base), &mut out);
        let mut plain = vec![f64::NAN; frames * n * 3];
        b.apply_frames_into(&d, None, &mut plain);
        for f in 0..frames {
            for i in 0..n {
                for c in 0..3 {
                    let want: f64 = (0..m).map(|k| vals[k * n + i] * d[f * m + k][c]).sum();
                    let u = plain[(f * n + i) * 3 + c];
                    assert!(
                        (u - want).abs() < 1e-12,
                        "frame {f} vertex {i}: {u} vs {want}"
                    );
                    assert_eq!(out[(f * n + i) * 3 + c], base[i][c] + u);
                }
            }
        }
        let per_frame: Vec<Vec<V3>> = d.chunks(m).map(<[V3]>::to_vec).collect();
        assert_eq!(
            b.apply_frames(&per_frame).concat().as_flattened(),
            &plain[..]
        );
    }

    /// A basis with `n` rows and 41 columns, `frames` frames of displacements, a base.
    fn case(n: usize, frames: usize) -> (ResponseBasis, Vec<V3>, Vec<V3>) {
        let m = 41;
        let vals: Vec<f64> = (0..n * m).map(|i| ((i as f64) * 0.618).sin()).collect();
        let d = (0..frames * m)
            .map(|i| [(i as f64 * 0.1).sin(), 0.01, -(i as f64) * 1e-3])
            .collect();
        let base = (0..n)
            .map(|i| [(i as f64).cos(), 1.0 / (1.0 + i as f64), 0.3])
            .collect();
        (ResponseBasis::from_col_major(n, m, &vals), d, base)
    }

    #[test]
    fn the_fast_product_agrees_with_faer_at_every_alignment_and_leaves_the_rest_alone() {
        // 3 panels and a tail of 7; n odd, so the frames start at every 8-byte offset
        // within a cache line; and the whole output at each of the 8 offsets too.
        let (n, frames) = (32 * 3 + 7, 2 * FRAMES_PER_CHUNK + 5);
        let (b, d, base) = case(n, frames);
        let len = frames * n * 3;
        let mut want = vec![0.0; len];
        b.apply_frames_into_faer(&d, Some(&base), &mut want);
        for offset in 0..8 {
            let mut buf = vec![-7.0; len + 16];
            b.apply_frames_into(&d, Some(&base), &mut buf[offset..offset + len]);
            assert!(buf[..offset].iter().all(|&x| x == -7.0), "offset {offset}");
            assert!(
                buf[offset + len..].iter().all(|&x| x == -7.0),
                "offset {offset}"
            );
            for (k, (x, y)) in buf[offset..offset + len].iter().zip(&want).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                    "offset {offset}, value {k}: {x} vs {y}"
                );
            }
        }
    }

    #[test]
    fn fast_math_runs_faers_product() {
        let (n, frames) = (32 * 2 + 5, FRAMES_PER_CHUNK + 3);
        let (mut b, d, base) = case(n, frames);
        let mut want = vec![0.0; frames * n * 3];
        b.apply_frames_into_faer(&d, Some(&base), &mut want);
        b.set_fast_math(true);
        let mut got = vec![0.0; frames * n * 3];
        b.apply_frames_into(&d, Some(&base), &mut got);
        assert!(
            got.iter()
                .zip(&want)
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
    }

    #[test]
    fn apply_frames_into_gives_the_same_bytes_on_one_thread_or_two() {
        let (n, frames) = (32 * 5 + 3, 3 * FRAMES_PER_CHUNK + 1);
        let (b, d, base) = case(n, frames);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = vec![0.0; frames * n * 3];
            pool.install(|| b.apply_frames_into(&d, Some(&base), &mut out));
            out.iter().map(|x| x.to_bits()).collect::<Vec<u64>>()
        };
        assert_eq!(run(1), run(2));
    }

    /// Every family this CPU has gives the bits of the element-wise definition
    /// `base + fma(B[i,m-1], d, ... fma(B[i,0], d, 0))`, on odd sizes, with and without a
    /// base, on one thread and two.
    #[test]
    fn every_kernel_family_gives_the_same_bits() {
        for (n, m, frames) in [(1, 1, 1), (3, 7, 3), (9, 17, 5), (33, 3, 9), (71, 41, 67)] {
            let vals: Vec<f64> = (0..n * m).map(|i| ((i as f64) * 0.618).sin()).collect();
            let b = ResponseBasis::from_col_major(n, m, &vals);
            let d: Vec<V3> = (0..frames * m)
                .map(|i| [(i as f64 * 0.1).sin(), -0.0, (i as f64 * 0.3).cos()])
                .collect();
            let base: Vec<V3> = (0..n).map(|i| [(i as f64).cos(), 1.0, -0.0]).collect();
            for base in [None, Some(&base[..])] {
                let mut want = vec![0.0; frames * n * 3];
                for f in 0..frames {
                    for i in 0..n {
                        for c in 0..3 {
                            let mut acc = 0.0f64;
                            for k in 0..m {
                                acc = vals[k * n + i].mul_add(d[f * m + k][c], acc);
                            }
                            let b0 = base.map_or(0.0, |b| b[i][c]);
                            want[(f * n + i) * 3 + c] = acc + b0;
                        }
                    }
                }
                for fam in Family::supported() {
                    for threads in [1, 2] {
                        let pool = rayon::ThreadPoolBuilder::new()
                            .num_threads(threads)
                            .build()
                            .unwrap();
                        let mut out = vec![f64::NAN; frames * n * 3];
                        let mut views: Vec<&mut [f64]> = out.chunks_exact_mut(n * 3).collect();
                        pool.install(|| b.product_with(&d, base, &mut views, Some(fam)));
                        assert!(
                            out.iter()
                                .zip(&want)
                                .all(|(x, y)| x.to_bits() == y.to_bits()),
                            "{fam:?} n {n} m {m} frames {frames} base {} threads {threads}",
                            base.is_some()
                        );
                    }
                }
            }
        }
    }
}

//! The machine's bound on the per-frame product, measured in the run that times it: a
//! dense product of n·m·3 multiply-adds cannot beat the machine's dgemm rate, and its
//! n·3 doubles cannot be written faster than one thread fills touched memory.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// What bounds the per-frame product here, and how far the bake's kernel is from it.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Bound {
    /// faer's dense f64 product (2048² × 2048²) on every rayon thread, best of 5, GFLOP/s.
    pub dgemm_gflops: f64,
    /// One thread filling a touched 256 MiB buffer, best of 3, GB/s.
    pub write_gbps: f64,
    /// max(6·n·m / dgemm rate, 24·n bytes / write rate), seconds a frame.
    pub per_frame_s: f64,
    /// The bake's kernel into touched memory over `per_frame_s`.
    pub ratio: f64,
}

/// Measures the bound for an n-vertex, m-constraint product; `best_s` is the kernel's
/// per-frame time into touched memory.
pub fn measure(n: usize, m: usize, best_s: f64) -> Bound {
    let size = 2048;
    let a = Mat::<f64>::from_fn(size, size, |i, j| ((i * 7 + j * 3) % 17) as f64 * 0.1);
    let b = Mat::<f64>::from_fn(size, size, |i, j| ((i * 5 + j) % 13) as f64 * 0.1);
    let mut c = Mat::<f64>::zeros(size, size);
    let par = Par::rayon(rayon::current_num_threads());
    let mut gemm = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        matmul(c.as_mut(), Accum::Replace, a.as_ref(), b.as_ref(), 1.0, par);
        gemm = gemm.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&c);
    let dgemm_gflops = 2.0 * (size as f64).powi(3) / gemm / 1e9;

    let mut buf = vec![1.0f64; 32 << 20];
    let mut fill = f64::INFINITY;
    for k in 0..3 {
        let t = Instant::now();
        buf.fill(k as f64);
        std::hint::black_box(&buf);
        fill = fill.min(t.elapsed().as_secs_f64());
    }
    let write_gbps = (buf.len() * 8) as f64 / fill / 1e9;

    let flops = 6.0 * n as f64 * m as f64 / (dgemm_gflops * 1e9);
    let bytes = 24.0 * n as f64 / (write_gbps * 1e9);
    let per_frame_s = flops.max(bytes);
    Bound {
        dgemm_gflops,
        write_gbps,
        per_frame_s,
        ratio: best_s / per_frame_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_is_the_slower_of_flops_and_writing() {
        // Many markers: flop-bound; one marker on many vertices: write-bound.
        for (n, m) in [(1000, 4000), (4_000_000, 1)] {
            let b = measure(n, m, 1e-3);
            assert!(b.dgemm_gflops > 0.1 && b.write_gbps > 0.1, "{b:?}");
            let flops = 6.0 * (n * m) as f64 / (b.dgemm_gflops * 1e9);
            let bytes = 24.0 * n as f64 / (b.write_gbps * 1e9);
            assert_eq!(b.per_frame_s, flops.max(bytes));
            assert!((b.ratio * b.per_frame_s - 1e-3).abs() < 1e-12);
        }
    }
}

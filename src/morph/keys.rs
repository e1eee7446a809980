//! Morph targets and weights tracks from solved frames: which shapes to bake, and the
//! weights that make the blend of those shapes follow each clip.

use crate::core::geom::{self, V3};
use crate::morph::deltas::Deltas;
use rayon::prelude::*;

/// One morph target: a displacement per welded vertex (solve space).
#[derive(Debug, Clone, PartialEq)]
pub struct MorphTarget {
    pub name: String,
    pub displacement: Deltas,
}

/// A weights animation over the targets of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightTrack {
    pub name: String,
    /// Key times, seconds from the clip's first frame: #T, strictly increasing.
    pub times: Vec<f32>,
    /// Weights, key-major: `weights[t * K + k]`, #T × #K (K = our targets only).
    pub weights: Vec<f32>,
}

/// `|U_f|²` for every frame without forming `U_f = B d_f`: `Σ_c d_cᵀ G d_c`, `G = BᵀB`.
pub fn motion_energy(gram: &[f64], d: &[V3]) -> f64 {
    // One pass over G for all three coordinates.
    let m = d.len();
    let mut e = 0.0;
    for (i, g) in gram.chunks_exact(m).enumerate().take(m) {
        let mut row = [0.0; 3];
        for (gij, dj) in g.iter().zip(d) {
            row[0] += gij * dj[0];
            row[1] += gij * dj[1];
            row[2] += gij * dj[2];
        }
        e += d[i][0] * row[0] + d[i][1] * row[1] + d[i][2] * row[2];
    }
    e
}

/// Vertex-space inner product `<B a, B b>` of two constraint displacement sets.
pub fn inner(gram: &[f64], a: &[V3], b: &[V3]) -> f64 {
    let m = a.len();
    let mut e = 0.0;
    for c in 0..3 {
        for i in 0..m {
            let mut row = 0.0;
            for j in 0..m {
                row += gram[i * m + j] * b[j][c];
            }
            e += a[i][c] * row;
        }
    }
    e
}

/// Index of the frame of largest marker motion, `Σ_k |d_k|²` (ties: the earliest). Not
/// the vertex motion `|B d|²`: that frame moves with the solve's settings, and in a take
/// of several expressions it is another expression.
pub fn apex_frame(frames: &[Vec<V3>]) -> usize {
    let energies: Vec<f64> = frames
        .par_iter()
        .map(|d| d.iter().map(|&x| geom::dot(x, x)).sum())
        .collect();
    let mut best = (0, f64::NEG_INFINITY);
    for (f, &e) in energies.iter().enumerate() {
        if e > best.1 {
            best = (f, e);
        }
    }
    best.0
}

/// Upper bound of fitted keyshape weights (lower bound 0).
pub const MAX_WEIGHT: f64 = 1.0;

/// Fits weights `α ∈ [0, MAX_WEIGHT]^K` so that `Σ α_k U_k` is closest to `U_f` in
/// vertex space (least squares over all vertices), for every frame, where the shapes are
/// given by their constraint displacements (`keys[k]`) and all products go through the
/// Gram matrix. Returns `(weights #T × #K key-major, RMS fit error per frame in mesh
/// units per vertex)`. Projected Gauss–Seidel with a fixed sweep count: deterministic.
pub fn fit_weights(
    gram: &[f64],
    keys: &[Vec<V3>],
    frames: &[Vec<V3>],
    vertex_count: usize,
) -> (Vec<f64>, Vec<f64>) {
    let k = keys.len();
    let mut h = vec![0.0; k * k];
    for a in 0..k {
        for b in 0..k {
            h[a * k + b] = inner(gram, &keys[a], &keys[b]);
        }
    }
    // G key_a once, so that each frame's right-hand side is 3m multiply-adds per key
    // instead of 3m² (a 100k-frame clip spent most of its fit there).
    let m = keys.first().map_or(0, Vec::len);
    let g_keys: Vec<Vec<V3>> = keys
        .iter()
        .map(|key| {
            (0..m)
                .map(|i| {
                    let mut r = [0.0; 3];
                    for j in 0..m {
                        for c in 0..3 {
                            r[c] += gram[i * m + j] * key[j][c];
                        }
                    }
                    r
                })
                .collect()
        })
        .collect();
    let mut weights = Vec::with_capacity(frames.len() * k);
    let mut rms = Vec::with_capacity(frames.len());
    let mut alpha = vec![0.0; k];
    let mut rhs = vec![0.0; k];
    let energies: Vec<f64> = frames.par_iter().map(|d| motion_energy(gram, d)).collect();
    for (d, energy) in frames.iter().zip(energies) {
        for (r, gk) in rhs.iter_mut().zip(&g_keys) {
            *r = gk
                .iter()
                .zip(d)
                .map(|(g, x)| g[0] * x[0] + g[1] * x[1] + g[2] * x[2])
                .sum();
        }
        // Warm start from the previous frame (frames are continuous).
        for _sweep in 0..100 {
            for a in 0..k {
                if h[a * k + a] <= 0.0 {
                    alpha[a] = 0.0;
                    continue;
                }
                let mut r = rhs[a];
                for b in 0..k {
                    if b != a {
                        r -= h[a * k + b] * alpha[b];
                    }
                }
                alpha[a] = (r / h[a * k + a]).clamp(0.0, MAX_WEIGHT);
            }
        }
        // |U_f - Σ α U_k|² = |U_f|² - 2 α·rhs + αᵀ H α
        let mut err = energy;
        for a in 0..k {
            err -= 2.0 * alpha[a] * rhs[a];
            for b in 0..k {
                err += alpha[a] * h[a * k + b] * alpha[b];
            }
        }
        rms.push((err.max(0.0) / vertex_count.max(1) as f64).sqrt());
        weights.extend_from_slice(&alpha);
    }
    (weights, rms)
}

/// Drops keys that linear interpolation between the kept neighbours reproduces within
/// `tolerance` of vertex motion. `scale[k]` is target k's largest vertex displacement, so
/// `Σ_k |Δw_k| scale[k]` bounds how far any vertex can move from the full-rate animation.
/// The first and last keys are kept. Greedy, deterministic.
pub fn reduce_keys(
    times: &[f32],
    weights: &[f32],
    scale: &[f64],
    tolerance: f64,
) -> (Vec<f32>, Vec<f32>) {
    reduce_keys_within(times, weights, scale, &vec![tolerance; times.len()])
}

/// [`reduce_keys`] with a tolerance per key: key m may be dropped only when
/// `tolerance[m] > 0` and interpolation reproduces it within `tolerance[m]`.
pub fn reduce_keys_within(
    times: &[f32],
    weights: &[f32],
    scale: &[f64],
    tolerance: &[f64],
) -> (Vec<f32>, Vec<f32>) {
    // Checking a span costs its length, so a span is capped: a long hold costs
    // T × MAX_SPAN instead of T² (a 25k-frame hold took minutes). One key per
    // MAX_SPAN frames is a negligible cost in size.
    const MAX_SPAN: usize = 256;
    let k = scale.len();
    let t = times.len();
    assert_eq!(tolerance.len(), t);
    if tolerance.iter().all(|&x| x <= 0.0) || t <= 2 || k == 0 {
        return (times.to_vec(), weights.to_vec());
    }
    let key = |i: usize| &weights[i * k..(i + 1) * k];
    let fits = |a: usize, b: usize| -> bool {
        (a + 1..b).all(|m| {
            tolerance[m] > 0.0
                && interpolation_error(times, weights, scale, a, b, m) <= tolerance[m]
        })
    };
    let mut kept = vec![0usize];
    let mut a = 0;
    while a < t - 1 {
        let mut b = a + 1;
        while b + 1 < t && b + 1 - a <= MAX_SPAN && fits(a, b + 1) {
            b += 1;
        }
        kept.push(b);
        a = b;
    }
    let out_t = kept.iter().map(|&i| times[i]).collect();
    let out_w = kept.iter().flat_map(|&i| key(i).iter().copied()).collect();
    (out_t, out_w)
}

/// `Σ_c |lerp(key a, key b) − key m| · scale[c]` at key m's time.
fn interpolation_error(
    times: &[f32],
    weights: &[f32],
    scale: &[f64],
    a: usize,
    b: usize,
    m: usize,
) -> f64 {
    let k = scale.len();
    let (ta, tb) = (times[a] as f64, times[b] as f64);
    let s = (times[m] as f64 - ta) / (tb - ta);
    (0..k)
        .map(|c| {
            let interp = weights[a * k + c] as f64 * (1.0 - s) + weights[b * k + c] as f64 * s;
            (interp - weights[m * k + c] as f64).abs() * scale[c]
        })
        .sum()
}

/// The weights a LINEAR sampler with keys `(times, weights)` (#K per key) plays at `t`
/// (held before the first and after the last key).
pub fn play(times: &[f32], weights: &[f32], k: usize, t: f32) -> Vec<f64> {
    let key = |i: usize| weights[i * k..(i + 1) * k].iter().map(|&w| w as f64);
    let b = times.partition_point(|&x| x <= t);
    if b == 0 {
        return key(0).collect();
    }
    if b == times.len() {
        return key(b - 1).collect();
    }
    let a = b - 1;
    let (ta, tb) = (times[a] as f64, times[b] as f64);
    let s = (t as f64 - ta) / (tb - ta);
    key(a)
        .zip(key(b))
        .map(|(x, y)| x * (1.0 - s) + y * s)
        .collect()
}

/// Key times of a clip: file row r at `(r - first) / rate` seconds.
pub fn row_times(rows: &[usize], first: usize, rate_hz: f64) -> Vec<f32> {
    rows.iter()
        .map(|&r| ((r - first) as f64 / rate_hz) as f32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_reduction_keeps_what_interpolation_cannot_reproduce() {
        // One target moving 10 mm at weight 1: a ramp up, a hold, a ramp down.
        let times: Vec<f32> = (0..9).map(|i| i as f32 / 8.0).collect();
        let w = vec![0.0, 0.25, 0.5, 0.75, 1.0, 1.0, 1.0, 0.5, 0.0];
        let (t, r) = reduce_keys(&times, &w, &[0.01], 1e-6);
        assert_eq!(r, vec![0.0, 1.0, 1.0, 0.0]);
        assert_eq!(t, vec![0.0, 0.5, 0.75, 1.0]);
        // A bump of 0.02 in weight is 0.2 mm: kept at 0.1 mm tolerance, dropped at 0.3 mm.
        let w2 = vec![0.0, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(reduce_keys(&times, &w2, &[0.01], 1e-4).0.len(), 4);
        assert_eq!(reduce_keys(&times, &w2, &[0.01], 3e-4).0.len(), 2);
        // A long hold is cut every 256 frames (the span cap), not kept whole or quadratic.
        let hold: Vec<f32> = (0..2000).map(|i| i as f32 / 60.0).collect();
        let (t, _) = reduce_keys(&hold, &vec![0.5; 2000], &[0.01], 1e-4);
        assert_eq!(t.len(), 1999usize.div_ceil(256) + 1);
        // Zero tolerance keeps everything.
        assert_eq!(reduce_keys(&times, &w2, &[0.01], 0.0).0.len(), 9);
        // Per-key tolerance: a key with none is kept even where interpolation is exact.
        let mut tol = vec![1e-6; 9];
        tol[2] = 0.0;
        let (t3, _) = reduce_keys_within(&times, &w, &[0.01], &tol);
        assert_eq!(t3, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        // What a LINEAR sampler plays between and outside the kept keys.
        let (kt, kw) = reduce_keys(&times, &w, &[0.01], 1e-6);
        assert_eq!(play(&kt, &kw, 1, 0.25), vec![0.5]);
        assert_eq!(play(&kt, &kw, 1, -1.0), vec![0.0]);
        assert_eq!(play(&kt, &kw, 1, 2.0), vec![0.0]);
        for (i, &ti) in times.iter().enumerate() {
            assert!((play(&kt, &kw, 1, ti)[0] - w[i] as f64).abs() < 1e-6);
        }
    }

    #[test]
    fn fit_recovers_a_blend_of_two_shapes() {
        // Identity Gram (B orthonormal): vertex space = constraint space.
        let m = 2;
        let gram = vec![1.0, 0.0, 0.0, 1.0];
        let keys = vec![
            vec![[1.0, 0.0, 0.0], [0.0; 3]],
            vec![[0.0; 3], [0.0, 2.0, 0.0]],
        ];
        let frames = vec![
            vec![[0.25, 0.0, 0.0], [0.0, 1.5, 0.0]],
            vec![[2.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
        ];
        let (w, rms) = fit_weights(&gram, &keys, &frames, m);
        assert!((w[0] - 0.25).abs() < 1e-12 && (w[1] - 0.75).abs() < 1e-12);
        assert!(rms[0] < 1e-12);
        // Out of range: clamped to [0, 1], error reported.
        assert_eq!((w[2], w[3]), (1.0, 0.0));
        assert!((rms[1] - ((1.0 + 1.0) / 2.0f64).sqrt()).abs() < 1e-12);
        assert_eq!(apex_frame(&frames), 1);
    }
}

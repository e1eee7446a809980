//! The eigen-decomposition of a small symmetric matrix by cyclic Jacobi rotations: plain
//! scalar code in one fixed order (compiled once, no SIMD dispatch), so the bits are the
//! same on every CPU. For the compact basis's principal components (at most a few hundred
//! rows), where faer's decomposition would pick its kernels by CPU.

use faer::Mat;

/// Eigenvalues, decreasing (a tie keeps the lower index first), and the eigenvectors as
/// the columns of the second matrix, each signed so that its largest-magnitude entry (the
/// first of equals) is positive. `a` is symmetrized as `(A + Aᵀ) / 2` first.
pub fn eigen_desc(a: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    let n = a.nrows();
    assert_eq!(a.ncols(), n);
    // Row-major working copies.
    let mut s: Vec<f64> = (0..n * n)
        .map(|x| 0.5 * (a[(x / n, x % n)] + a[(x % n, x / n)]))
        .collect();
    let mut v: Vec<f64> = (0..n * n)
        .map(|x| if x / n == x % n { 1.0 } else { 0.0 })
        .collect();
    let frob = s.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Below this an off-diagonal entry is left alone: it moves no eigenvalue by more than
    // rounding of the largest.
    let small = 1e-18 * frob;
    for _sweep in 0..64 {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let apq = s[p * n + q];
                if !(apq.abs() > small) {
                    continue;
                }
                rotated = true;
                let (app, aqq) = (s[p * n + p], s[q * n + q]);
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let sn = t * c;
                // A ← Jᵀ A J on rows and columns p, q.
                for k in 0..n {
                    let (akp, akq) = (s[k * n + p], s[k * n + q]);
                    s[k * n + p] = c * akp - sn * akq;
                    s[k * n + q] = sn * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (s[p * n + k], s[q * n + k]);
                    s[p * n + k] = c * apk - sn * aqk;
                    s[q * n + k] = sn * apk + c * aqk;
                }
                s[p * n + q] = 0.0;
                s[q * n + p] = 0.0;
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - sn * vkq;
                    v[k * n + q] = sn * vkp + c * vkq;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| s[j * n + j].total_cmp(&s[i * n + i]).then(i.cmp(&j)));
    let vals = order.iter().map(|&i| s[i * n + i]).collect();
    let mut vecs = Mat::<f64>::from_fn(n, n, |i, j| v[i * n + order[j]]);
    for j in 0..n {
        let mut big = 0;
        for i in 1..n {
            if vecs[(i, j)].abs() > vecs[(big, j)].abs() {
                big = i;
            }
        }
        if vecs[(big, j)] < 0.0 {
            for i in 0..n {
                vecs[(i, j)] = -vecs[(i, j)];
            }
        }
    }
    (vals, vecs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decomposes_a_symmetric_matrix_with_a_null_space() {
        // G Gᵀ with G 9 × 6: rank 6, three zero eigenvalues.
        let g = Mat::<f64>::from_fn(9, 6, |i, j| ((i * 6 + j) as f64 * 0.37).sin());
        let a = &g * g.transpose();
        let (vals, vecs) = eigen_desc(&a);
        assert!(vals.windows(2).all(|w| w[0] >= w[1]));
        assert!(vals[6..].iter().all(|v| v.abs() < 1e-12 * vals[0]));
        let back = &vecs
            * Mat::<f64>::from_fn(9, 9, |i, j| if i == j { vals[i] } else { 0.0 })
            * vecs.transpose();
        assert!((&back - &a).norm_max() < 1e-12 * vals[0]);
        let eye = vecs.transpose() * &vecs;
        assert!((&eye - Mat::<f64>::identity(9, 9)).norm_max() < 1e-13);
    }
}

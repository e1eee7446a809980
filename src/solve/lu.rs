//! A small dense LU solve with partial pivoting, in one fixed order: plain scalar code
//! (compiled once, no SIMD dispatch), so its bits are the same on every CPU. For the RBF
//! system (#M + 4 unknowns), where faer's LU would pick its kernels by CPU.

use faer::Mat;

/// `A⁻¹ B` for a square `A` (n × n) and `B` (n × k), by Gaussian elimination with row
/// pivoting (the largest magnitude in the column, the first on a tie). A singular `A`
/// gives non-finite values, as a division by a zero pivot does.
pub fn solve(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    assert!(a.ncols() == n && b.nrows() == n);
    let k = b.ncols();
    // Row-major copies: row swaps are slice swaps.
    let mut lu: Vec<f64> = (0..n * n).map(|x| a[(x / n, x % n)]).collect();
    let mut x: Vec<f64> = (0..n * k).map(|y| b[(y / k, y % k)]).collect();
    for j in 0..n {
        let mut p = j;
        for i in j + 1..n {
            if lu[i * n + j].abs() > lu[p * n + j].abs() {
                p = i;
            }
        }
        if p != j {
            for c in 0..n {
                lu.swap(j * n + c, p * n + c);
            }
            for c in 0..k {
                x.swap(j * k + c, p * k + c);
            }
        }
        let pivot = lu[j * n + j];
        for i in j + 1..n {
            let l = lu[i * n + j] / pivot;
            if l == 0.0 {
                continue;
            }
            for c in j + 1..n {
                lu[i * n + c] -= l * lu[j * n + c];
            }
            for c in 0..k {
                x[i * k + c] -= l * x[j * k + c];
            }
        }
    }
    for j in (0..n).rev() {
        for c in 0..k {
            let mut s = x[j * k + c];
            for i in j + 1..n {
                s -= lu[j * n + i] * x[i * k + c];
            }
            x[j * k + c] = s / lu[j * n + j];
        }
    }
    Mat::from_fn(n, k, |i, c| x[i * k + c])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        // A zero on the first pivot: without row exchanges this would divide by zero.
        let a = Mat::<f64>::from_fn(5, 5, |i, j| {
            if i == j && i == 0 {
                0.0
            } else {
                1.0 / (1.0 + i as f64 + 2.0 * j as f64) + if i == j { 1.0 } else { 0.0 }
            }
        });
        let want = Mat::<f64>::from_fn(5, 2, |i, c| i as f64 - 2.0 * c as f64);
        let b = &a * &want;
        let got = solve(&a, &b);
        assert!((&got - &want).norm_max() < 1e-12);
        let singular = Mat::<f64>::zeros(3, 3);
        let x = solve(&singular, &Mat::<f64>::identity(3, 3));
        assert!(x.col(0).iter().any(|v| !v.is_finite()));
    }
}

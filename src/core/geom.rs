//! Small fixed-size vector maths on `[f64; 3]` and rigid / similarity fits.
//!
//! Everything here is f64. Points are `[x, y, z]` in whatever space the caller
//! says; the functions are unit-agnostic.

/// A 3-vector.
pub type V3 = [f64; 3];
/// A 3 × 3 matrix, row-major: `m[row][col]`.
pub type M3 = [[f64; 3]; 3];

#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// The normal of triangle `[a, b, c]` scaled by twice its area: `(b − a) × (c − a)`.
#[inline]
pub fn area_normal([a, b, c]: [V3; 3]) -> V3 {
    cross(sub(b, a), sub(c, a))
}
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub fn dist(a: V3, b: V3) -> f64 {
    norm(sub(a, b))
}
/// `a / |a|`, or zero when `a` is zero.
#[inline]
pub fn normalize(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 { scale(a, 1.0 / n) } else { [0.0; 3] }
}

pub const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

#[inline]
pub fn mat_vec(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

pub fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

pub fn transpose(a: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in a.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            out[j][i] = x;
        }
    }
    out
}

/// Largest eigenvalue of a symmetric 3×3 matrix (closed form, Smith 1961).
pub fn sym_max_eigenvalue(m: &M3) -> f64 {
    let p1 = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    if p1 == 0.0 {
        return m[0][0].max(m[1][1]).max(m[2][2]);
    }
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = *m;
    for (i, row) in b.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (*x - if i == j { q } else { 0.0 }) / p;
        }
    }
    let r = (det(&b) / 2.0).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

pub fn det(m: &M3) -> f64 {
    dot(m[0], cross(m[1], m[2]))
}

/// Rotation angle of a rotation matrix, in radians (0..=pi).
pub fn rotation_angle(r: &M3) -> f64 {
    let c = ((r[0][0] + r[1][1] + r[2][2]) - 1.0) / 2.0;
    c.clamp(-1.0, 1.0).acos()
}

/// Unit quaternion `[x, y, z, w]` (glTF order) of a rotation matrix (Shepperd's method).
pub fn quaternion(r: &M3) -> [f64; 4] {
    let t = r[0][0] + r[1][1] + r[2][2];
    let q = if t > 0.0 {
        let s = (t + 1.0).sqrt() * 2.0;
        [
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
            0.25 * s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        ]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        ]
    };
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.map(|x| x / n)
}

/// Rotation matrix of a unit quaternion `[x, y, z, w]`.
pub fn quaternion_matrix(q: [f64; 4]) -> M3 {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// Index of the point of `points` nearest to `p` (the first of equals; None when empty).
pub fn nearest_point(points: &[V3], p: V3) -> Option<usize> {
    (0..points.len()).min_by(|&a, &b| dist(points[a], p).total_cmp(&dist(points[b], p)))
}

/// Mean of a set of points (zero for an empty set).
pub fn centroid(points: &[V3]) -> V3 {
    if points.is_empty() {
        return [0.0; 3];
    }
    let s = points.iter().fold([0.0; 3], |acc, &p| add(acc, p));
    scale(s, 1.0 / points.len() as f64)
}

/// Per-axis minimum and maximum of a set of points (infinities for an empty set).
pub fn bounds(points: &[V3]) -> (V3, V3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    (lo, hi)
}

/// The least-squares sphere through `points` (algebraic fit: `|p − c|² = r²` as a linear
/// system in `c` and `r² − |c|²`, about the centroid): its centre and radius, or `None`
/// when the points do not pin one down (fewer than 4, or all on a plane or a line) or
/// lie off it by more than a tenth of the radius (RMS). Points on a part of a sphere (a
/// front half, a ball with a bulge) give the sphere's centre, where the centre of their
/// bounds does not.
pub fn fit_sphere(points: &[V3]) -> Option<(V3, f64)> {
    if points.len() < 4 {
        return None;
    }
    let o = centroid(points);
    // Normal equations of [2q 1] [c; d] = |q|², q = p − o.
    let mut a = [[0.0; 4]; 4];
    let mut b = [0.0; 4];
    for &p in points {
        let q = sub(p, o);
        let row = [2.0 * q[0], 2.0 * q[1], 2.0 * q[2], 1.0];
        let rhs = dot(q, q);
        for i in 0..4 {
            for j in 0..4 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let d = det4(&a);
    // The product of each row's largest magnitude: what det A is small against.
    let scale: f64 = a
        .iter()
        .map(|r| r.iter().fold(0.0f64, |m, x| m.max(x.abs())))
        .product();
    if !(d.abs() > 1e-12 * scale) {
        return None;
    }
    // Cramer's rule: x_j = Σ_i adj(A)_(j,i) b_i / det A.
    let x: [f64; 4] =
        std::array::from_fn(|j| (0..4).map(|i| cofactor4(&a, i, j) * b[i]).sum::<f64>() / d);
    let c = [x[0], x[1], x[2]];
    let r2 = x[3] + dot(c, c);
    if !(r2 > 0.0) || !r2.is_finite() {
        return None;
    }
    let r = r2.sqrt();
    let off: f64 = points
        .iter()
        .map(|&p| (norm(sub(sub(p, o), c)) - r).powi(2))
        .sum::<f64>()
        / points.len() as f64;
    (off.sqrt() <= 0.1 * r).then(|| (add(o, c), r))
}

/// A similarity transform `x -> s R x + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub rotation: M3,
    pub scale: f64,
    pub translation: V3,
}

impl Similarity {
    pub const IDENTITY: Similarity = Similarity {
        rotation: IDENTITY,
        scale: 1.0,
        translation: [0.0; 3],
    };

    #[inline]
    pub fn apply(&self, p: V3) -> V3 {
        add(
            scale(mat_vec(&self.rotation, p), self.scale),
            self.translation,
        )
    }

    /// Applies only the linear part (`s R v`): for displacements.
    #[inline]
    pub fn apply_vector(&self, v: V3) -> V3 {
        scale(mat_vec(&self.rotation, v), self.scale)
    }

    /// The inverse map (`scale` must be non-zero).
    pub fn inverse(&self) -> Similarity {
        let rt = transpose(&self.rotation);
        let inv = 1.0 / self.scale;
        Similarity {
            rotation: rt,
            scale: inv,
            translation: scale(mat_vec(&rt, self.translation), -inv),
        }
    }

    /// `self ∘ other`: applies `other` first.
    pub fn then_after(&self, other: &Similarity) -> Similarity {
        Similarity {
            rotation: mat_mul(&self.rotation, &other.rotation),
            scale: self.scale * other.scale,
            translation: self.apply(other.translation),
        }
    }

    /// Root-mean-square distance between `apply(from[k])` and `to[k]`.
    pub fn rms_residual(&self, from: &[V3], to: &[V3]) -> f64 {
        if from.is_empty() {
            return 0.0;
        }
        let s: f64 = from
            .iter()
            .zip(to)
            .map(|(&p, &q)| dot(sub(self.apply(p), q), sub(self.apply(p), q)))
            .sum();
        (s / from.len() as f64).sqrt()
    }
}

/// Why a rigid or similarity fit could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("needs at least 3 point pairs, got {0}")]
    TooFewPoints(usize),
    #[error("the points are (nearly) collinear, so the rotation is undetermined")]
    Degenerate,
}

/// The proper rotation `R` maximizing `tr(R h) = Σ bᵀ R a` for the cross-covariance
/// `h = Σ a bᵀ` (the Kabsch problem), and that maximum (`s_0 + s_1 ± s_2` from `h`'s
/// singular values). `None` when `h` has rank < 2 (collinear or coincident points: the
/// rotation is undetermined).
///
/// Horn's quaternion form solved as in Theobald's QCP (2005): the best rotation's
/// quaternion is the eigenvector of the largest eigenvalue `λ` of the symmetric traceless
/// 4 × 4 matrix `N(h)`, and `λ` is the maximum. `λ` is the largest root of `det(N − λI)`,
/// found by Newton's method from an upper bound (from the right the quartic is increasing
/// and convex, so the steps fall monotonically onto the root); the eigenvector is the
/// largest column of the adjugate of `N − λI`. No allocation and no general SVD: the
/// rotation-aware step calls this once per vertex per morph target. A fixed sequence of
/// operations, so the same `h` gives the same bits on any thread.
pub fn rotation_from_covariance(h: &M3) -> Option<(M3, f64)> {
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = *h;
    let frob2: f64 = h.iter().flatten().map(|x| x * x).sum();
    if !(frob2 > 0.0) || !frob2.is_finite() {
        return None;
    }
    // Rank < 2: every 2 × 2 minor vanishes. ‖adj h‖_F lies between s_0 s_1 and √3 s_0 s_1
    // and ‖h‖²_F between s_0² and 3 s_0², so this is s_1 ≲ 10⁻¹² s_0.
    let minors: f64 = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| {
            let (r, c) = ([(i + 1) % 3, (i + 2) % 3], [(j + 1) % 3, (j + 2) % 3]);
            let m = h[r[0]][c[0]] * h[r[1]][c[1]] - h[r[0]][c[1]] * h[r[1]][c[0]];
            m * m
        })
        .sum();
    if minors.sqrt() <= 1e-12 * frob2 {
        return None;
    }
    let n = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    // det(N − λI) = λ⁴ + c2 λ² + c1 λ + c0 (N is traceless).
    let (c2, c1, c0) = (-2.0 * frob2, -8.0 * det(h), det4(&n));
    // λ ≤ s_0 + s_1 + s_2 ≤ √3 ‖h‖_F.
    let mut lambda = (3.0 * frob2).sqrt();
    for _ in 0..64 {
        let l2 = lambda * lambda;
        let p = (l2 + c2) * l2 + c1 * lambda + c0;
        let dp = (4.0 * l2 + 2.0 * c2) * lambda + c1;
        let step = p / dp;
        if !(step > 1e-16 * lambda) {
            if step.is_finite() && step > 0.0 {
                lambda -= step;
            }
            break;
        }
        lambda -= step;
    }
    let mut m = n;
    for (k, row) in m.iter_mut().enumerate() {
        row[k] -= lambda;
    }
    // adj(M) = Π_(k≠0) (λ_k − λ) q qᵀ: every column is a multiple of q. Take the largest.
    let (mut q, mut best) = ([0.0; 4], 0.0);
    for j in 0..4 {
        let col: [f64; 4] = std::array::from_fn(|i| cofactor4(&m, i, j));
        let size: f64 = col.iter().map(|x| x * x).sum();
        if size > best {
            (q, best) = (col, size);
        }
    }
    if !(best > 0.0) || !best.is_finite() {
        return None;
    }
    let inv = 1.0 / best.sqrt();
    let [w, x, y, z] = q.map(|c| c * inv);
    let r = [
        [
            w * w + x * x - y * y - z * z,
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            w * w - x * x + y * y - z * z,
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            w * w - x * x - y * y + z * z,
        ],
    ];
    Some((r, lambda))
}

/// The determinant of a 4 × 4 matrix (expansion along the first row).
fn det4(m: &[[f64; 4]; 4]) -> f64 {
    (0..4).map(|j| m[0][j] * cofactor4(m, 0, j)).sum()
}

/// The `(i, j)` cofactor of a 4 × 4 matrix, `(−1)^(i+j)` times the minor without row `i`
/// and column `j`: the `(j, i)` entry of the adjugate.
fn cofactor4(m: &[[f64; 4]; 4], i: usize, j: usize) -> f64 {
    let rows: [usize; 3] = std::array::from_fn(|k| k + usize::from(k >= i));
    let cols: [usize; 3] = std::array::from_fn(|k| k + usize::from(k >= j));
    let minor: M3 = std::array::from_fn(|a| std::array::from_fn(|b| m[rows[a]][cols[b]]));
    let d = det(&minor);
    if (i + j).is_multiple_of(2) { d } else { -d }
}

/// Least-squares rigid (`with_scale == false`, Kabsch) or similarity
/// (`with_scale == true`, Umeyama 1991) transform mapping `from[k]` onto `to[k]`.
///
/// Proper rotations only (det R = +1): a reflection is never returned.
pub fn fit_transform(from: &[V3], to: &[V3], with_scale: bool) -> Result<Similarity, FitError> {
    assert_eq!(
        from.len(),
        to.len(),
        "fit_transform: point sets differ in length"
    );
    let n = from.len();
    if n < 3 {
        return Err(FitError::TooFewPoints(n));
    }
    let cf = centroid(from);
    let ct = centroid(to);
    // Cross-covariance H = sum (p - cf)(q - ct)^T.
    let mut h = [[0.0; 3]; 3];
    let mut var_from = 0.0;
    for (&p, &q) in from.iter().zip(to) {
        let a = sub(p, cf);
        let b = sub(q, ct);
        var_from += dot(a, a);
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] += a[i] * b[j];
            }
        }
    }
    let (r, trace) = rotation_from_covariance(&h).ok_or(FitError::Degenerate)?;
    let scale_factor = if with_scale {
        if var_from > 0.0 {
            trace / var_from
        } else {
            1.0
        }
    } else {
        1.0
    };
    let translation = sub(ct, scale(mat_vec(&r, cf), scale_factor));
    Ok(Similarity {
        rotation: r,
        scale: scale_factor,
        translation,
    })
}

/// RMS residuals of the best similarity from `from` onto `to` (Umeyama) with a proper
/// rotation, and with a reflection instead: `(rotation, reflection)`. A mirror image of
/// `to` fits `from` with a reflection far better than with any rotation. `None` for
/// fewer than 3 points or collinear ones.
pub fn similarity_residuals(from: &[V3], to: &[V3]) -> Option<(f64, f64)> {
    let n = from.len();
    if n < 3 || to.len() != n {
        return None;
    }
    let (cf, ct) = (centroid(from), centroid(to));
    let mut h = [[0.0; 3]; 3];
    let (mut var_from, mut var_to) = (0.0, 0.0);
    for (&p, &q) in from.iter().zip(to) {
        let (a, b) = (sub(p, cf), sub(q, ct));
        var_from += dot(a, a);
        var_to += dot(b, b);
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] += a[i] * b[j];
            }
        }
    }
    // The best rotation's trace is s_0 + s_1 + d s_2; a reflection `−R` of `h` is a
    // rotation of `−h`, whose best trace is s_0 + s_1 − d s_2.
    let (_, proper) = rotation_from_covariance(&h)?;
    let minus_h = h.map(|row| row.map(|x| -x));
    let (_, mirrored) = rotation_from_covariance(&minus_h)?;
    // The residual of the best similarity with trace t: Σ|b|² − t² / Σ|a|² (Umeyama).
    let rms = |t: f64| ((var_to - t * t / var_from).max(0.0) / n as f64).sqrt();
    Some((rms(proper), rms(mirrored)))
}

/// A triangle whose height is below this many f32 units in the last place of its largest
/// coordinate is flat within the precision glTF stores (a vertex put on an edge's midpoint
/// is off the line only by rounding): treated as degenerate too.
pub const DEGENERATE_F32_ULPS: f64 = 4.0;

/// Triangles with an angle-free area below this fraction of the squared longest edge are
/// treated as degenerate (their weights would divide by ~0).
pub const DEGENERATE_AREA_RATIO: f64 = 1e-12;

/// True when the triangle `(a, b, c)` has (near) zero area: relative to its longest edge,
/// or within the f32 rounding of its coordinates.
pub fn is_degenerate(a: V3, b: V3, c: V3) -> bool {
    let (e0, e1, e2) = (sub(b, a), sub(c, b), sub(a, c));
    let longest = dot(e0, e0).max(dot(e1, e1)).max(dot(e2, e2));
    let twice_area = norm(area_normal([a, b, c]));
    if !(longest > 0.0) || twice_area <= DEGENERATE_AREA_RATIO * longest {
        return true;
    }
    let reach = [a, b, c]
        .iter()
        .flatten()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    let height = twice_area / longest.sqrt();
    height <= DEGENERATE_F32_ULPS * f64::from(f32::EPSILON) * reach
}

/// Per triangle: whether its normal turned past 90° from the rest mesh's under `u`.
pub fn flipped_triangles(rest: &[V3], triangles: &[[u32; 3]], u: &[V3]) -> Vec<bool> {
    let normal = |t: &[u32; 3], moved: bool| {
        area_normal(t.map(|i| {
            let i = i as usize;
            if moved { add(rest[i], u[i]) } else { rest[i] }
        }))
    };
    triangles
        .iter()
        .map(|t| dot(normal(t, false), normal(t, true)) < 0.0)
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_sphere_is_found_from_a_part_of_it() {
        use std::f64::consts::{FRAC_PI_4, FRAC_PI_6};
        let (c, r) = ([0.03, 0.02, 0.08], 0.012);
        // The front half only, and a bulge (a cornea) in front of it.
        let mut p = Vec::new();
        for i in 0..12 {
            for j in 0..=6 {
                let (ph, th) = (i as f64 * FRAC_PI_6, j as f64 * FRAC_PI_6 / 2.0);
                p.push(add(
                    c,
                    scale([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()], r),
                ));
            }
        }
        let (fc, fr) = fit_sphere(&p).unwrap();
        assert!(dist(fc, c) < 1e-12 && (fr - r).abs() < 1e-12, "{fc:?} {fr}");
        // The centre of their bounds is half the radius in front of it.
        let (lo, hi) = bounds(&p);
        assert!((((lo[2] + hi[2]) / 2.0) - c[2]).abs() > 0.4 * r);
        p.extend((0..8).map(|k| {
            let ph = k as f64 * FRAC_PI_4;
            add(c, [0.003 * ph.cos(), 0.003 * ph.sin(), 1.08 * r])
        }));
        let (fc, _) = fit_sphere(&p).unwrap();
        assert!(dist(fc, c) < 0.05 * r, "{fc:?}");
        // A plane pins down no sphere.
        let flat: Vec<V3> = (0..20)
            .map(|k| [k as f64 * 0.01, (k % 4) as f64 * 0.01, 0.0])
            .collect();
        assert_eq!(fit_sphere(&flat), None);
    }

    use super::*;

    #[test]
    fn a_mirror_image_fits_with_a_reflection_not_a_rotation() {
        let cloud: Vec<V3> = (0..12)
            .map(|k| {
                let t = k as f64;
                [
                    t.sin() * (1.0 + 0.1 * t),
                    (0.7 * t).cos(),
                    0.3 * t - 1.0 + (1.3 * t).sin(),
                ]
            })
            .collect();
        let turned: Vec<V3> = cloud
            .iter()
            .map(|p| [-p[1] * 2.0 + 1.0, p[0] * 2.0, p[2] * 2.0])
            .collect();
        let mirrored: Vec<V3> = turned.iter().map(|p| [-p[0], p[1], p[2]]).collect();
        // An exact fit leaves `Σ|b|² − t²/Σ|a|²` at rounding level (about 1e-15 of Σ|b|²
        // here), whose square root is of the order of 1e-7.
        let (rot, refl) = similarity_residuals(&cloud, &turned).unwrap();
        assert!(rot < 1e-6 && refl > 0.1, "{rot} {refl}");
        let (rot, refl) = similarity_residuals(&cloud, &mirrored).unwrap();
        assert!(refl < 1e-6 && rot > 0.1, "{rot} {refl}");
        // The rotation's residual is fit_transform's.
        let xf = fit_transform(&cloud, &mirrored, true).unwrap();
        assert!((xf.rms_residual(&cloud, &mirrored) - rot).abs() < 1e-9);
    }

    #[test]
    fn quaternions_round_trip_and_similarities_invert() {
        for (axis, angle) in [
            ([0.0, 1.0, 0.0], 0.3),
            ([1.0, 1.0, 0.0], 3.1),
            ([0.2, -1.0, 0.5], 1.7),
        ] {
            let a = normalize(axis);
            let h = [
                a[0] * (angle / 2.0f64).sin(),
                a[1] * (angle / 2.0f64).sin(),
                a[2] * (angle / 2.0f64).sin(),
                (angle / 2.0f64).cos(),
            ];
            let r = quaternion_matrix(h);
            let q = quaternion(&r);
            let same = q.iter().zip(&h).all(|(x, y)| (x - y).abs() < 1e-12);
            let negated = q.iter().zip(&h).all(|(x, y)| (x + y).abs() < 1e-12);
            assert!(same || negated, "{q:?} vs {h:?}");
            let s = Similarity {
                rotation: r,
                scale: 1.7,
                translation: [0.1, -2.0, 3.0],
            };
            let id = s.then_after(&s.inverse());
            let p = [0.3, 0.4, -0.5];
            assert!(dist(id.apply(p), p) < 1e-12);
            assert!(dist(s.inverse().apply(s.apply(p)), p) < 1e-12);
        }
    }

    #[test]
    fn largest_eigenvalue_of_symmetric_matrices() {
        assert_eq!(
            sym_max_eigenvalue(&[[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 2.0]]),
            3.0
        );
        // [[2,1,0],[1,2,0],[0,0,1]]: eigenvalues 3, 1, 1.
        let m = [[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]];
        assert!((sym_max_eigenvalue(&m) - 3.0).abs() < 1e-12);
        // Rank one v vᵀ: |v|².
        let v = [0.3, -1.2, 0.5];
        let r1: M3 = [0, 1, 2].map(|i| [0, 1, 2].map(|j| v[i] * v[j]));
        assert!((sym_max_eigenvalue(&r1) - dot(v, v)).abs() < 1e-12);
    }

    fn rot_z(a: f64) -> M3 {
        [
            [a.cos(), -a.sin(), 0.0],
            [a.sin(), a.cos(), 0.0],
            [0.0, 0.0, 1.0],
        ]
    }

    #[test]
    fn similarity_fit_recovers_a_known_transform() {
        let from = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.3, 0.1, 1.5],
            [-1.0, 0.4, 0.2],
        ];
        let truth = Similarity {
            rotation: mat_mul(
                &rot_z(0.7),
                &[[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
            ),
            scale: 2.5,
            translation: [0.1, -3.0, 7.0],
        };
        let to: Vec<V3> = from.iter().map(|&p| truth.apply(p)).collect();
        let fit = fit_transform(&from, &to, true).unwrap();
        assert!((fit.scale - 2.5).abs() < 1e-12);
        for i in 0..3 {
            for j in 0..3 {
                assert!((fit.rotation[i][j] - truth.rotation[i][j]).abs() < 1e-12);
            }
        }
        assert!(fit.rms_residual(&from, &to) < 1e-12);
        let rigid = fit_transform(&from, &to, false).unwrap();
        assert_eq!(rigid.scale, 1.0);
        assert!((det(&rigid.rotation) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn collinear_points_are_rejected() {
        let from = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(
            fit_transform(&from, &from, false),
            Err(FitError::Degenerate)
        );
        assert_eq!(
            fit_transform(&from[..2], &from[..2], false),
            Err(FitError::TooFewPoints(2))
        );
    }

    /// Kabsch from faer's general SVD, `R = V diag(1, 1, d) Uᵀ`: what
    /// `rotation_from_covariance` computed before it had its own 3 × 3 kernel.
    fn kabsch_by_faer(h: &M3) -> (M3, [f64; 3], f64) {
        let hm = faer::Mat::<f64>::from_fn(3, 3, |i, j| h[i][j]);
        let svd = hm.svd().unwrap();
        let (u, s, v) = (svd.U(), svd.S(), svd.V());
        let mut vut = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                vut[i][j] = (0..3).map(|k| v[(i, k)] * u[(j, k)]).sum();
            }
        }
        let d = if det(&vut) < 0.0 { -1.0 } else { 1.0 };
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3)
                    .map(|k| v[(i, k)] * if k == 2 { d } else { 1.0 } * u[(j, k)])
                    .sum();
            }
        }
        (r, [s[0], s[1], s[2]], d)
    }

    #[test]
    fn the_quaternion_kabsch_agrees_with_a_general_svd() {
        // Covariances of one-rings: a turned and stretched fan of edges, flat (rank 2,
        // the usual case on a surface), curved, mirrored (d = −1), nearly isotropic
        // (two equal singular values) and tiny.
        let mut cases = Vec::new();
        for seed in 0..200u32 {
            let f = |k: u32| ((seed * 7 + k) as f64 * 0.618_034).fract() - 0.5;
            let rot = rot_z(3.0 * f(1));
            let (stretch, lift) = (1.0 + 0.4 * f(2), [0.0, 0.2, 1.0][seed as usize % 3] * f(3));
            let mirror = if seed % 5 == 4 { -1.0 } else { 1.0 };
            let size = [1.0, 1e-3, 1e3][seed as usize % 3 / 2];
            let mut h = [[0.0; 3]; 3];
            for e in 0..6 {
                let t = e as f64 * std::f64::consts::TAU / 6.0 + 0.3 * f(10 + e);
                let a = scale([t.cos(), t.sin(), lift * (2.0 * t).cos()], size);
                let moved = mat_vec(
                    &rot,
                    [stretch * a[0], a[1], mirror * a[2] + 0.1 * f(20 + e) * size],
                );
                for i in 0..3 {
                    for j in 0..3 {
                        h[i][j] += a[i] * moved[j];
                    }
                }
            }
            cases.push(h);
        }
        // An exactly flat fan, turned: the third singular value is 0.
        let flat: M3 = {
            let mut h = [[0.0; 3]; 3];
            for e in 0..5 {
                let t = e as f64 * 1.3;
                let (a, b) = (
                    [t.cos(), t.sin(), 0.0],
                    mat_vec(&rot_z(0.4), [t.cos(), t.sin(), 0.0]),
                );
                for i in 0..3 {
                    for j in 0..3 {
                        h[i][j] += a[i] * b[j];
                    }
                }
            }
            h
        };
        cases.push(flat);
        let mut mirrored = 0;
        for h in &cases {
            let (r, trace) = rotation_from_covariance(h).expect("rank 2 or more");
            let (r_ref, sv, d) = kabsch_by_faer(h);
            mirrored += usize::from(d < 0.0 && sv[2] > 1e-3 * sv[0]);
            let trace_ref = sv[0] + sv[1] + d * sv[2];
            assert!(
                (trace - trace_ref).abs() <= 1e-12 * sv[0],
                "{trace} {trace_ref}"
            );
            assert!((det(&r) - 1.0).abs() < 1e-12);
            for i in 0..3 {
                for j in 0..3 {
                    assert!((r[i][j] - r_ref[i][j]).abs() < 1e-9, "{r:?} {r_ref:?}");
                }
            }
        }
        assert!(mirrored >= 20, "{mirrored} mirrored cases");
        let (r, _) = rotation_from_covariance(&flat).unwrap();
        assert!(
            r.iter()
                .flatten()
                .zip(rot_z(0.4).iter().flatten())
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
        // Rank 1 (collinear points) and zero have no rotation.
        let line = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.5, 1.0, 1.5]];
        assert!(rotation_from_covariance(&line).is_none());
        assert!(rotation_from_covariance(&[[0.0; 3]; 3]).is_none());
    }
}

//! Fitting a source's neutral marker cloud onto a target surface from a few landmarks.
//!
//! 1. Similarity (Umeyama: rotation, uniform scale, translation) from the landmark
//!    markers to their given places on the target.
//! 2. A smooth warp that carries the landmarks (nearly, see [`LANDMARK_RIDGE`]) onto their places: a Gaussian
//!    radial-basis field of the landmark residuals, width `sigma` (by default twice the
//!    RMS distance of the target landmarks from their centroid: on a face, about half its
//!    width, which measured best on the reshaped demo head of tests/markers.rs).
//! 3. Optional (`iterations` > 0, off by default): iterated closest point. Every other
//!    marker is pulled toward its nearest outer-surface point by a regularized Gaussian
//!    field over all markers (width sigma / 2; landmarks held, others a ridge penalty
//!    `stiffness`), repeated until nothing moves by more than 1e-4 of the face width.
//!    Measured on the reshaped demo head (tests/markers.rs prints it), 20 passes lowered
//!    the RMS error from 1.21 to 1.00 mm but raised the worst from 2.82 to 2.91 mm:
//!    closest points only correct the distance along the normal, which the final
//!    projection corrects anyway, while the regularized field drags markers sideways.
//! 4. Every marker is projected onto the closest outer-surface point (triangle +
//!    barycentric); its distance before that projection is reported.
//!
//! A function of plain data: the caller loads the mesh, the source and the landmarks.

use super::outer;
use crate::core::geom::{self, V3};
use crate::io::mesh::TargetMesh;
use crate::retarget;
use crate::retarget::regions::{self, FaceFrame, Flag};

/// Ridge of the landmark warp (the kernel's diagonal is 1). Exact interpolation with a
/// face-wide Gaussian overshoots between the landmarks. Measured on the demo head
/// (tests/markers.rs, 8 landmarks; max / RMS error in mm): ridge 1e-9: own neutral
/// 1.34 / 0.48; 1e-2: own 0.83 / 0.30, reshaped 2.43 / 0.87; 1e-1: own 0.26 / 0.13,
/// reshaped 2.71 / 1.24; 1: own 0.17 / 0.10, reshaped 4.82 / 2.71 (similarity alone:
/// reshaped 6.61 / 3.74). The landmarks' own outputs are their given places either way.
pub const LANDMARK_RIDGE: f64 = 0.1;

/// Which triangles markers may land on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceMode {
    /// Only those seen from in front of the face (see [`outer`]).
    Outer,
    /// Every triangle.
    All,
}

/// Options of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Carry the landmarks exactly onto their places with a smooth warp (step 2).
    pub landmark_warp: bool,
    /// Refinement passes at most (0: similarity + landmark warp only).
    pub iterations: usize,
    /// Width of the Gaussian warp, mesh units (default: from the landmarks' spacing).
    pub sigma: Option<f64>,
    /// Ridge penalty of the refinement (relative to the kernel's diagonal, 1): larger
    /// keeps the landmark-warped cloud's shape, smaller lets each marker go to its own
    /// nearest point.
    pub stiffness: f64,
    pub surface: SurfaceMode,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            landmark_warp: true,
            iterations: 0,
            sigma: None,
            stiffness: 0.1,
            surface: SurfaceMode::Outer,
        }
    }
}

/// A marker on the target.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Placed {
    pub name: String,
    pub landmark: bool,
    pub triangle: usize,
    pub bary: [f64; 3],
    /// On the surface, mesh space.
    pub position: V3,
    /// User-facing index (glTF primitive vertex, OBJ `v` line) of the nearest corner.
    pub nearest_vertex: u32,
    /// Distance from the surface before the final projection, mesh units.
    pub off_surface: f64,
    /// Distance from the surface of the plain similarity image of the source marker.
    pub similarity_off_surface: f64,
    /// How far the landmark warp and the refinement moved it from the similarity image.
    pub moved: f64,
}

/// The result of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub markers: Vec<Placed>,
    pub scale: f64,
    pub rotation_deg: f64,
    /// Similarity residual at the landmarks, mesh units.
    pub landmark_rms: f64,
    pub landmark_max: f64,
    pub sigma: f64,
    pub iterations: usize,
    /// Triangles markers could land on / all triangles.
    pub outer_triangles: usize,
    pub triangles: usize,
    pub frame: FaceFrame,
    pub flags: Vec<Flag>,
}

/// Fits `source` (name, neutral position, any frame and units) onto `mesh` through the
/// `landmarks` (source marker name, place on the target, mesh space).
pub fn fit(
    mesh: &TargetMesh,
    source: &[(String, V3)],
    landmarks: &[(String, V3)],
    opts: &FitOptions,
) -> Result<Fit, String> {
    let lm_idx = landmark_indices(source, landmarks)?;
    let from: Vec<V3> = lm_idx.iter().map(|&i| source[i].1).collect();
    let to: Vec<V3> = landmarks.iter().map(|(_, p)| *p).collect();
    let xf = geom::fit_transform(&from, &to, true)
        .map_err(|e| format!("similarity from the landmarks: {e}"))?;
    let resid: Vec<f64> = from
        .iter()
        .zip(&to)
        .map(|(&f, &t)| geom::dist(xf.apply(f), t))
        .collect();
    let aligned: Vec<V3> = source.iter().map(|(_, p)| xf.apply(*p)).collect();

    // Outer surface, seen from in front of the aligned cloud's face.
    let named: Vec<(String, V3)> = source
        .iter()
        .zip(&aligned)
        .map(|((n, _), &p)| (n.clone(), p))
        .collect();
    let allowed = match opts.surface {
        SurfaceMode::All => None,
        SurfaceMode::Outer => {
            let frame = regions::face_frame(&named)
                .map_err(|e| format!("finding the face's forward direction: {e}"))?;
            Some(outer::outer_triangles(mesh, frame.forward, frame.up, 768))
        }
    };
    let f = Fitting {
        mesh,
        allowed: allowed.as_deref(),
        lm_idx: &lm_idx,
        to: &to,
        aligned: &aligned,
    };
    let sigma = warp_sigma(opts.sigma, &to)?;
    let current = f.landmark_warp(opts.landmark_warp, sigma)?;
    let width = regions::face_frame(&named)
        .map(|f| f.width)
        .unwrap_or_else(|_| crate::io::mesh::bbox_diagonal(&aligned));
    let (current, iterations) = f.refine(current, opts, sigma, width)?;
    let markers = f.place(source, &current)?;
    let placed: Vec<(String, V3)> = markers
        .iter()
        .map(|m| (m.name.clone(), m.position))
        .collect();
    let (frame, flags) = regions::check(&placed)?;
    let rms = (resid.iter().map(|r| r * r).sum::<f64>() / resid.len() as f64).sqrt();
    Ok(Fit {
        markers,
        scale: xf.scale,
        rotation_deg: geom::rotation_angle(&xf.rotation).to_degrees(),
        landmark_rms: rms,
        landmark_max: resid.iter().copied().fold(0.0, f64::max),
        sigma,
        iterations,
        outer_triangles: allowed
            .as_ref()
            .map_or(mesh.triangles.len(), |a| a.iter().filter(|&&x| x).count()),
        triangles: mesh.triangles.len(),
        frame,
        flags,
    })
}

/// The source index of every landmark, in landmark order: at least 4, each a source
/// marker, none given twice.
fn landmark_indices(
    source: &[(String, V3)],
    landmarks: &[(String, V3)],
) -> Result<Vec<usize>, String> {
    if landmarks.len() < 4 {
        return Err(format!(
            "needs at least 4 landmarks (eye corners, nose tip, mouth corners, chin), got {}",
            landmarks.len()
        ));
    }
    let index = |n: &str| source.iter().position(|(m, _)| m == n);
    let mut lm_idx = Vec::new();
    for (n, _) in landmarks {
        let i = index(n).ok_or_else(|| format!("landmark `{n}` is not a source marker"))?;
        if lm_idx.contains(&i) {
            return Err(format!("landmark `{n}` is given twice"));
        }
        lm_idx.push(i);
    }
    Ok(lm_idx)
}

/// The landmark warp's width: the given one, or twice the RMS distance of the target
/// landmarks `to` from their centroid.
pub(crate) fn warp_sigma(given: Option<f64>, to: &[V3]) -> Result<f64, String> {
    let sigma = match given {
        Some(s) if s > 0.0 => s,
        Some(s) => return Err(format!("sigma {s} must be positive")),
        None => {
            let c = geom::centroid(to);
            let ms = to
                .iter()
                .map(|&p| geom::dot(geom::sub(p, c), geom::sub(p, c)))
                .sum::<f64>()
                / to.len() as f64;
            2.0 * ms.sqrt()
        }
    };
    if !(sigma > 0.0) {
        return Err("the landmarks coincide".into());
    }
    Ok(sigma)
}

/// The similarity-aligned cloud and where it is fitted to: what steps 2 to 4 share.
struct Fitting<'a> {
    mesh: &'a TargetMesh,
    /// Triangles markers may land on (None: every triangle).
    allowed: Option<&'a [bool]>,
    /// Source index of each landmark, and its place on the target.
    lm_idx: &'a [usize],
    to: &'a [V3],
    /// Every source marker through the similarity.
    aligned: &'a [V3],
}

impl Fitting<'_> {
    /// The closest allowed surface point to `p`: triangle, barycentric, distance.
    fn project(&self, p: V3) -> Result<(usize, [f64; 3], f64), String> {
        retarget::closest_point_among(self.mesh, p, self.allowed)
            .ok_or_else(|| "the mesh has no usable triangle to project onto".to_string())
    }

    /// Step 2: the aligned cloud moved by a Gaussian field of the landmark residuals
    /// (unmoved when `warp` is off).
    fn landmark_warp(&self, warp: bool, sigma: f64) -> Result<Vec<V3>, String> {
        // Landmark warp: exact at the landmarks.
        let lm_centres: Vec<V3> = self.lm_idx.iter().map(|&i| self.aligned[i]).collect();
        let lm_values: Vec<V3> = lm_centres
            .iter()
            .zip(self.to)
            .map(|(&c, &t)| geom::sub(t, c))
            .collect();
        let mut current = self.aligned.to_vec();
        if warp {
            let w = gaussian_fit(
                &lm_centres,
                &lm_values,
                &vec![LANDMARK_RIDGE; self.lm_idx.len()],
                sigma,
            )?;
            for (c, &a) in current.iter_mut().zip(self.aligned) {
                *c = geom::add(a, gaussian_eval(&lm_centres, &w, sigma, a));
            }
        }
        Ok(current)
    }

    /// Step 3: at most `opts.iterations` closest-point passes, until nothing moves by
    /// more than 1e-4 of the face `width`; returns the cloud and the passes made.
    fn refine(
        &self,
        mut current: Vec<V3>,
        opts: &FitOptions,
        sigma: f64,
        width: f64,
    ) -> Result<(Vec<V3>, usize), String> {
        let aligned = self.aligned;
        let reg: Vec<f64> = (0..aligned.len())
            .map(|i| self.lm_idx.contains(&i))
            .map(|l| if l { 1e-9 } else { opts.stiffness.max(1e-9) })
            .collect();
        let refine_sigma = 0.5 * sigma;
        let mut iterations = 0;
        for _ in 0..opts.iterations {
            iterations += 1;
            let mut goals = Vec::with_capacity(aligned.len());
            for (i, &x) in current.iter().enumerate() {
                let goal = match self.lm_idx.iter().position(|&k| k == i) {
                    Some(k) => self.to[k],
                    None => {
                        let (t, b, _) = self.project(x)?;
                        retarget::surface_point(self.mesh, t, b)
                    }
                };
                goals.push(geom::sub(goal, aligned[i]));
            }
            let w = gaussian_fit(aligned, &goals, &reg, refine_sigma)?;
            let next: Vec<V3> = aligned
                .iter()
                .map(|&a| geom::add(a, gaussian_eval(aligned, &w, refine_sigma, a)))
                .collect();
            let step = next
                .iter()
                .zip(&current)
                .map(|(&a, &b)| geom::dist(a, b))
                .fold(0.0, f64::max);
            current = next;
            if step < 1e-4 * width {
                break;
            }
        }
        Ok((current, iterations))
    }

    /// Step 4: every marker projected onto the surface (a landmark from where it was
    /// given), with its distances before projection and its nearest user vertex.
    fn place(&self, source: &[(String, V3)], current: &[V3]) -> Result<Vec<Placed>, String> {
        let mesh = self.mesh;
        let mut first_user = vec![u32::MAX; mesh.positions.len()];
        for (u, &wv) in mesh.vertex_to_weld.iter().enumerate().rev() {
            if wv != u32::MAX {
                first_user[wv as usize] = u as u32;
            }
        }
        let mut markers = Vec::with_capacity(source.len());
        for (i, (name, _)) in source.iter().enumerate() {
            // A landmark sits where it was given.
            let at = match self.lm_idx.iter().position(|&k| k == i) {
                Some(k) => self.to[k],
                None => current[i],
            };
            let (t, b, d) = self.project(at)?;
            let q = retarget::surface_point(mesh, t, b);
            let (_, _, d_sim) = self.project(self.aligned[i])?;
            let nearest = retarget::nearest_corner(mesh, t, q);
            markers.push(Placed {
                name: name.clone(),
                landmark: self.lm_idx.contains(&i),
                triangle: t,
                bary: b,
                position: q,
                nearest_vertex: first_user[nearest as usize],
                off_surface: d,
                similarity_off_surface: d_sim,
                moved: geom::dist(current[i], self.aligned[i]),
            });
        }
        Ok(markers)
    }
}

/// Weights of a Gaussian radial-basis field through `values` at `centres`, with a ridge
/// `reg[i]` on each centre's diagonal: `(K + diag(reg)) w = values`.
pub(crate) fn gaussian_fit(
    centres: &[V3],
    values: &[V3],
    reg: &[f64],
    sigma: f64,
) -> Result<Vec<V3>, String> {
    let n = centres.len();
    let mut k = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            k[i * n + j] = kernel(geom::dist(centres[i], centres[j]), sigma);
        }
        k[i * n + i] += reg[i];
    }
    cholesky_solve(&mut k, n, values)
        .ok_or_else(|| "the warp's system is singular (two markers at the same place?)".to_string())
}

pub(crate) fn gaussian_eval(centres: &[V3], w: &[V3], sigma: f64, x: V3) -> V3 {
    centres.iter().zip(w).fold([0.0; 3], |acc, (&c, &wi)| {
        geom::add(acc, geom::scale(wi, kernel(geom::dist(x, c), sigma)))
    })
}

#[inline]
fn kernel(r: f64, sigma: f64) -> f64 {
    (-(r * r) / (2.0 * sigma * sigma)).exp()
}

/// Solves `A x = b` for a symmetric positive definite `A` (n × n, row-major, overwritten
/// by its Cholesky factor) and three right-hand sides; `None` when `A` is not positive
/// definite.
pub(crate) fn cholesky_solve(a: &mut [f64], n: usize, b: &[V3]) -> Option<Vec<V3>> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    let mut x = b.to_vec();
    for i in 0..n {
        for k in 0..i {
            x[i] = geom::sub(x[i], geom::scale(x[k], a[i * n + k]));
        }
        x[i] = geom::scale(x[i], 1.0 / a[i * n + i]);
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            x[i] = geom::sub(x[i], geom::scale(x[k], a[k * n + i]));
        }
        x[i] = geom::scale(x[i], 1.0 / a[i * n + i]);
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_small_system() {
        let mut a = vec![4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
        let x_true = [[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0], [2.0, 0.0, -2.0]];
        let a0 = a.clone();
        let b: Vec<V3> = (0..3)
            .map(|i| {
                (0..3).fold([0.0; 3], |acc, j| {
                    geom::add(acc, geom::scale(x_true[j], a0[i * 3 + j]))
                })
            })
            .collect();
        let x = cholesky_solve(&mut a, 3, &b).unwrap();
        for i in 0..3 {
            assert!(geom::dist(x[i], x_true[i]) < 1e-12);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(cholesky_solve(&mut bad, 2, &b[..2]).is_none());
    }
}

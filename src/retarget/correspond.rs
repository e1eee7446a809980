//! Dense correspondence between a template face and a character from a few landmarks.
//!
//! 1. `points` correspondence points on the template: farthest-point sampling of the
//!    template's vertices on its outer surface ([`super::outer`]: what a camera in front
//!    of the face sees, so no point lands in the mouth bag or an eye socket, which a fit
//!    from the outside cannot find on the character), optionally restricted further by
//!    the caller (e.g. to where the template's shapes move). The first point is the
//!    candidate nearest the landmarks' centroid, each next one the candidate farthest
//!    (straight-line) from those chosen; ties go to the lower vertex index.
//! 2. Carried to the character as `markers fit` carries a marker cloud
//!    ([`super::fit`]): the similarity from the template landmarks to the character's,
//!    then the Gaussian landmark warp of the residuals.
//! 3. A non-rigid refinement (`refine` passes, see [`CorrespondOptions::refine`]):
//!    point-to-plane ICP of a smooth field, landmarks held. Measured on the eval's warped
//!    ICT face (docs/eval.md), 3 passes bring the found points from 2.0 to 0.9 mm mean
//!    distance from their exact places and the clone at 2000 points from 0.58 to 0.25 mm
//!    mean RMS; more passes change nothing.
//! 4. Every point projected onto the character's outer surface; its distance before the
//!    projection is reported.
//!
//! A function of plain data: the caller loads both meshes and the landmarks.

use rayon::prelude::*;

use super::fit::{self, LANDMARK_RIDGE};
use super::{FeaturePoint, outer};
use crate::core::geom::{self, V3};
use crate::io::mesh::TargetMesh;
use crate::retarget;

/// Pixels of each view of the outer-surface test (as `markers fit`).
const OUTER_PIXELS: u32 = 768;

/// Options of [`correspond`].
#[derive(Debug, Clone, PartialEq)]
pub struct CorrespondOptions {
    /// Correspondence points to place.
    pub points: usize,
    /// Width of the landmark warp, character units (default: twice the RMS distance of
    /// the character's landmarks from their centroid, as `markers fit`).
    pub sigma: Option<f64>,
    /// Passes of the non-rigid refinement (default 3; 0: similarity and landmark warp
    /// only): a smooth correction field fitted so the points lie on the character's
    /// surface along its normals (point-to-plane ICP, landmarks held).
    pub refine: usize,
    /// Ridge of the refinement's least squares, relative to its mean diagonal.
    pub stiffness: f64,
}

impl Default for CorrespondOptions {
    fn default() -> Self {
        Self {
            points: 500,
            sigma: None,
            refine: 3,
            stiffness: 0.1,
        }
    }
}

/// What [`correspond`] did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CorrespondReport {
    pub points: usize,
    /// Template vertices the points were sampled from (outer and in the given region).
    pub candidates: usize,
    pub landmarks: usize,
    /// The similarity: scale, rotation, residual at the landmarks (character units).
    pub scale: f64,
    pub rotation_deg: f64,
    pub landmark_rms: f64,
    pub landmark_max: f64,
    pub sigma: f64,
    /// Distance of the carried points from the character's outer surface before the
    /// projection, character units: mean and max.
    pub off_surface_mean: f64,
    pub off_surface_max: f64,
    /// Refinement passes made, and the points they moved by more than 1e-4 of the
    /// landmarks' spread.
    pub refine_passes: usize,
    pub refined: usize,
}

/// Both sides of the correspondence, point `k` of one matching point `k` of the other,
/// both named `cp0000`, `cp0001`, … in sampling order.
#[derive(Debug, Clone, PartialEq)]
pub struct Correspondence {
    /// On the template: vertices (stencil of one vertex).
    pub template: Vec<FeaturePoint>,
    /// On the character's outer surface (triangle stencils).
    pub character: Vec<FeaturePoint>,
    pub report: CorrespondReport,
}

/// Places `opts.points` points on `template` and their matches on `character` from
/// landmarks given on both (name, position on that mesh; the character's must name every
/// template landmark, at least 4, one of them standing out of the face's plane as the
/// nose tip does). `region`, one flag per welded template vertex, limits where the
/// template points may go (None: the whole outer surface). Deterministic.
pub fn correspond(
    template: &TargetMesh,
    template_landmarks: &[(String, V3)],
    character: &TargetMesh,
    character_landmarks: &[(String, V3)],
    region: Option<&[bool]>,
    opts: &CorrespondOptions,
) -> Result<Correspondence, String> {
    let (template_points, candidates) =
        template_points(template, template_landmarks, region, opts.points)?;
    let named: Vec<(String, V3)> = template_points
        .iter()
        .map(|f| (f.marker.clone(), f.position))
        .collect();
    let (character_points, mut report) = carry(
        &named,
        template_landmarks,
        character,
        character_landmarks,
        opts,
    )?;
    report.candidates = candidates;
    Ok(Correspondence {
        template: template_points,
        character: character_points,
        report,
    })
}

/// Step 1 alone: `points` template vertices (stencils of one vertex, named `cp0000`, …)
/// sampled on the template's outer surface as seen from the landmarks' face frame, and
/// how many candidate vertices there were. Needs only the template.
pub fn template_points(
    template: &TargetMesh,
    template_landmarks: &[(String, V3)],
    region: Option<&[bool]>,
    points: usize,
) -> Result<(Vec<FeaturePoint>, usize), String> {
    if points == 0 {
        return Err("asks for 0 correspondence points".into());
    }
    if let Some(r) = region
        && r.len() != template.positions.len()
    {
        return Err(format!(
            "the region has {} flags for {} template vertices",
            r.len(),
            template.positions.len()
        ));
    }
    if template_landmarks.len() < MIN_LANDMARKS {
        return Err(too_few_landmarks(template_landmarks.len()));
    }
    let from: Vec<V3> = template_landmarks.iter().map(|(_, p)| *p).collect();
    let (forward, up) = landmark_frame(&from)?;
    let t_outer = outer::outer_triangles(template, forward, up, OUTER_PIXELS);
    let mut candidate = vec![false; template.positions.len()];
    for (t, tri) in template.triangles.iter().enumerate() {
        if t_outer[t] {
            for &v in tri {
                candidate[v as usize] = region.is_none_or(|r| r[v as usize]);
            }
        }
    }
    let picked = farthest_points(
        &template.positions,
        &candidate,
        geom::centroid(&from),
        points,
    );
    if picked.len() < points {
        return Err(format!(
            "asks for {points} points, the template's outer surface{} has {} vertices",
            if region.is_some() {
                " in the region"
            } else {
                ""
            },
            picked.len()
        ));
    }
    let out = picked
        .iter()
        .enumerate()
        .map(|(k, &v)| FeaturePoint {
            marker: point_name(k),
            stencil: vec![(v, 1.0)],
            position: template.positions[v as usize],
            weight: 1.0,
            projected_from: None,
            role: None,
        })
        .collect();
    Ok((out, candidate.iter().filter(|&&c| c).count()))
}

/// Fewest landmarks a correspondence is found from.
const MIN_LANDMARKS: usize = 4;

fn too_few_landmarks(n: usize) -> String {
    format!(
        "needs at least {MIN_LANDMARKS} landmarks (eye corners, nose tip, mouth corners, chin), got {n}"
    )
}

/// The name of correspondence point `k`.
pub fn point_name(k: usize) -> String {
    format!("cp{k:04}")
}

/// Whether `name` is one [`point_name`] gives (`cp` and four or more digits).
pub fn is_point_name(name: &str) -> bool {
    name.strip_prefix("cp")
        .is_some_and(|d| d.len() >= 4 && d.bytes().all(|b| b.is_ascii_digit()))
}

/// Carries given template points (name, position) onto the character's outer surface
/// through the landmarks, as [`correspond`] carries its sampled points (steps 2 to 4):
/// for a marker map made on the template. `report.candidates` is 0.
pub fn carry(
    points: &[(String, V3)],
    template_landmarks: &[(String, V3)],
    character: &TargetMesh,
    character_landmarks: &[(String, V3)],
    opts: &CorrespondOptions,
) -> Result<(Vec<FeaturePoint>, CorrespondReport), String> {
    let map = LandmarkMap::new(template_landmarks, character_landmarks, opts.sigma)?;
    let (forward, up) = landmark_frame(&map.from)?;
    carry_with(&map, forward, up, points, character, opts)
}

/// The smooth map from template space to character space that the landmarks give: the
/// similarity, then the Gaussian field of the landmark residuals (ridge
/// [`LANDMARK_RIDGE`]). Also what carries template motion: `apply(p + u) − apply(p)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkMap {
    /// Template landmarks, and the character's in the same order.
    pub from: Vec<V3>,
    pub to: Vec<V3>,
    pub similarity: geom::Similarity,
    /// The field's centres (the template landmarks through the similarity) and weights.
    centres: Vec<V3>,
    weights: Vec<V3>,
    pub sigma: f64,
}

impl LandmarkMap {
    /// Matches the landmarks by name (every template one on the character, at least 4,
    /// none twice) and fits the map.
    pub fn new(
        template_landmarks: &[(String, V3)],
        character_landmarks: &[(String, V3)],
        sigma: Option<f64>,
    ) -> Result<Self, String> {
        if template_landmarks.len() < MIN_LANDMARKS {
            return Err(too_few_landmarks(template_landmarks.len()));
        }
        let mut from = Vec::with_capacity(template_landmarks.len());
        let mut to = Vec::with_capacity(template_landmarks.len());
        for (i, (name, p)) in template_landmarks.iter().enumerate() {
            if template_landmarks[..i].iter().any(|(n, _)| n == name) {
                return Err(format!("landmark `{name}` is given twice"));
            }
            let q = character_landmarks
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, q)| *q)
                .ok_or_else(|| format!("landmark `{name}` is not given on the character"))?;
            from.push(*p);
            to.push(q);
        }
        let similarity = geom::fit_transform(&from, &to, true)
            .map_err(|e| format!("similarity from the landmarks: {e}"))?;
        let sigma = fit::warp_sigma(sigma, &to)?;
        let centres: Vec<V3> = from.iter().map(|&p| similarity.apply(p)).collect();
        let values: Vec<V3> = centres
            .iter()
            .zip(&to)
            .map(|(&c, &t)| geom::sub(t, c))
            .collect();
        let weights = fit::gaussian_fit(
            &centres,
            &values,
            &vec![LANDMARK_RIDGE; centres.len()],
            sigma,
        )?;
        Ok(Self {
            from,
            to,
            similarity,
            centres,
            weights,
            sigma,
        })
    }

    /// A template point in character space.
    pub fn apply(&self, p: V3) -> V3 {
        let a = self.similarity.apply(p);
        geom::add(
            a,
            fit::gaussian_eval(&self.centres, &self.weights, self.sigma, a),
        )
    }

    /// The similarity's residual at each landmark, character units.
    pub fn residuals(&self) -> Vec<f64> {
        self.from
            .iter()
            .zip(&self.to)
            .map(|(&f, &t)| geom::dist(self.similarity.apply(f), t))
            .collect()
    }
}

/// Steps 2 to 4 for `points` with the template's face frame (`forward`, `up`).
fn carry_with(
    map: &LandmarkMap,
    forward: V3,
    up: V3,
    points: &[(String, V3)],
    character: &TargetMesh,
    opts: &CorrespondOptions,
) -> Result<(Vec<FeaturePoint>, CorrespondReport), String> {
    let warped: Vec<V3> = points.par_iter().map(|(_, p)| map.apply(*p)).collect();
    let rot = &map.similarity.rotation;
    let c_outer = outer::outer_triangles(
        character,
        geom::mat_vec(rot, forward),
        geom::mat_vec(rot, up),
        OUTER_PIXELS,
    );
    let project = |p: V3| {
        retarget::closest_point_among(character, p, Some(&c_outer))
            .ok_or_else(|| "the character has no outer triangle to project onto".to_string())
    };
    let spread = map.sigma / 2.0;
    let (current, passes) = refine(&warped, map, opts, character, &project)?;
    let refined = current
        .iter()
        .zip(&warped)
        .filter(|(a, b)| geom::dist(**a, **b) > 1e-4 * spread)
        .count();
    let placed: Vec<(usize, [f64; 3], f64)> = current
        .par_iter()
        .map(|&p| project(p))
        .collect::<Result<_, _>>()?;
    let features = placed
        .iter()
        .zip(points)
        .map(|(&(t, b, d), (name, _))| FeaturePoint {
            marker: name.clone(),
            stencil: retarget::surface_stencil(character, t, b),
            position: retarget::surface_point(character, t, b),
            weight: 1.0,
            projected_from: Some(d),
            role: None,
        })
        .collect();
    let resid = map.residuals();
    let off: Vec<f64> = placed.iter().map(|p| p.2).collect();
    let rms = (resid.iter().map(|r| r * r).sum::<f64>() / resid.len() as f64).sqrt();
    let report = CorrespondReport {
        points: points.len(),
        candidates: 0,
        landmarks: map.from.len(),
        scale: map.similarity.scale,
        rotation_deg: geom::rotation_angle(rot).to_degrees(),
        landmark_rms: rms,
        landmark_max: resid.iter().copied().fold(0.0, f64::max),
        sigma: map.sigma,
        off_surface_mean: off.iter().sum::<f64>() / off.len().max(1) as f64,
        off_surface_max: off.iter().copied().fold(0.0, f64::max),
        refine_passes: passes,
        refined,
    };
    Ok((features, report))
}

/// The face's forward and up directions from its landmarks: forward is the normal of
/// their best-fit plane, turned toward the landmark farthest from that plane (the nose
/// tip stands out in front); up is the plane's longest spread, which only orients the
/// ring of views of the outer-surface test.
fn landmark_frame(points: &[V3]) -> Result<(V3, V3), String> {
    let c = geom::centroid(points);
    let mut cov = [[0.0; 3]; 3];
    for &p in points {
        let d = geom::sub(p, c);
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += d[i] * d[j];
            }
        }
    }
    let top = geom::sym_max_eigenvalue(&cov);
    if !(top > 0.0) {
        return Err("the landmarks coincide".into());
    }
    // Largest axis of C, and of (top I - C), whose largest is C's smallest.
    let mut shifted = cov;
    for (i, row) in shifted.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = if i == j { top - *x } else { -*x };
        }
    }
    let up = power_axis(&cov);
    let normal = power_axis(&shifted);
    let normal = geom::normalize(geom::sub(normal, geom::scale(up, geom::dot(normal, up))));
    let out = points
        .iter()
        .map(|&p| geom::dot(geom::sub(p, c), normal))
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(0.0);
    if out == 0.0 {
        return Err("the landmarks lie in one plane: none stands out as the nose tip".into());
    }
    let forward = if out > 0.0 {
        normal
    } else {
        geom::scale(normal, -1.0)
    };
    Ok((forward, up))
}

/// The dominant eigenvector of a symmetric positive semi-definite 3 × 3 matrix (power
/// iteration from a fixed start, so the sign is fixed too).
fn power_axis(m: &[[f64; 3]; 3]) -> V3 {
    let mut v = geom::normalize([1.0, 0.7, 0.4]);
    for _ in 0..500 {
        let next = geom::mat_vec(m, v);
        if geom::norm(next) == 0.0 {
            break;
        }
        v = geom::normalize(next);
    }
    v
}

/// Farthest-point sampling of the `candidate` vertices: first the one nearest `start_at`,
/// then each time the one farthest from every chosen one; ties to the lower index. Fewer
/// than `n` when there are fewer candidates.
pub fn farthest_points(positions: &[V3], candidate: &[bool], start_at: V3, n: usize) -> Vec<u32> {
    let mut best: Option<(usize, f64)> = None;
    for (v, &p) in positions.iter().enumerate() {
        if candidate[v] {
            let d = geom::dist(p, start_at);
            if best.is_none_or(|(_, b)| d < b) {
                best = Some((v, d));
            }
        }
    }
    let Some((first, _)) = best else {
        return Vec::new();
    };
    let mut nearest: Vec<f64> = positions
        .iter()
        .enumerate()
        .map(|(v, _)| if candidate[v] { f64::INFINITY } else { -1.0 })
        .collect();
    let mut out = Vec::with_capacity(n);
    let mut next = first;
    while out.len() < n {
        out.push(next as u32);
        let q = positions[next];
        nearest[next] = -1.0;
        let mut far: Option<(usize, f64)> = None;
        for (v, d) in nearest.iter_mut().enumerate() {
            if *d < 0.0 {
                continue;
            }
            *d = d.min(geom::dist(positions[v], q));
            if far.is_none_or(|(_, f)| *d > f) {
                far = Some((v, *d));
            }
        }
        match far {
            Some((v, _)) => next = v,
            None => break,
        }
    }
    out
}

/// Centres of the refinement's field: the first points, at most this many (the points
/// come in farthest-point order, so the first ones spread over the face).
const REFINE_CENTRES: usize = 150;

/// Step 3: at most `opts.refine` passes of point-to-plane non-rigid ICP. The correction
/// is a Gaussian field over the first [`REFINE_CENTRES`] warped points (width 1.5 times
/// their median spacing); each pass fits it, by regularized least squares, to the
/// distance along the character's normal from each point to its closest character point
/// (points farther than `sigma / 4` left out), with the landmarks' images held at the
/// character's landmarks; ridge `stiffness` times the mean diagonal. It stops when no
/// point moves by more than 1e-4 of `sigma / 2`.
fn refine(
    warped: &[V3],
    map: &LandmarkMap,
    opts: &CorrespondOptions,
    character: &TargetMesh,
    project: &(dyn Fn(V3) -> Result<(usize, [f64; 3], f64), String> + Sync),
) -> Result<(Vec<V3>, usize), String> {
    if opts.refine == 0 || warped.len() < 4 {
        return Ok((warped.to_vec(), 0));
    }
    let centres: Vec<V3> = warped[..warped.len().min(REFINE_CENTRES)].to_vec();
    let k = centres.len();
    let width = 1.5 * retarget::median_spacing(&centres);
    if !(width > 0.0) {
        return Ok((warped.to_vec(), 0));
    }
    let kernel = |a: V3, b: V3| {
        let d = geom::dist(a, b);
        (-(d * d) / (2.0 * width * width)).exp()
    };
    let lm_at: Vec<V3> = map.from.iter().map(|&p| map.apply(p)).collect();
    let phi: Vec<Vec<f64>> = warped
        .par_iter()
        .map(|&p| centres.iter().map(|&c| kernel(p, c)).collect())
        .collect();
    let phi_lm: Vec<Vec<f64>> = lm_at
        .iter()
        .map(|&p| centres.iter().map(|&c| kernel(p, c)).collect())
        .collect();
    let reject = map.sigma / 4.0;
    let n = 3 * k;
    let mut w = vec![[0.0; 3]; k];
    let mut current = warped.to_vec();
    let mut passes = 0;
    for _ in 0..opts.refine {
        passes += 1;
        let hits: Vec<(usize, [f64; 3], f64)> = current
            .par_iter()
            .map(|&p| project(p))
            .collect::<Result<_, _>>()?;
        let mut m = vec![0.0; n * n];
        let mut rhs = vec![0.0; n];
        let mut add_row = |row: &[(usize, f64)], value: f64, weight: f64| {
            for &(i, a) in row {
                rhs[i] += weight * a * value;
                for &(j, b) in row {
                    m[i * n + j] += weight * a * b;
                }
            }
        };
        for (i, &(t, b, d)) in hits.iter().enumerate() {
            if d > reject {
                continue;
            }
            let q = retarget::surface_point(character, t, b);
            let tri = character.triangles[t].map(|v| character.positions[v as usize]);
            let nrm = geom::normalize(geom::area_normal(tri));
            if geom::norm(nrm) == 0.0 {
                continue;
            }
            // n · (warped + f(warped) − q) = 0, f = Σ_c φ_c w_c.
            let ph = &phi[i];
            let row: Vec<(usize, f64)> = (0..k)
                .flat_map(|c| (0..3).map(move |a| (3 * c + a, ph[c] * nrm[a])))
                .collect();
            add_row(&row, geom::dot(nrm, geom::sub(q, warped[i])), 1.0);
        }
        // The landmarks stay where they are given (the landmark warp put them there).
        for (l, &p) in lm_at.iter().enumerate() {
            for a in 0..3 {
                let row: Vec<(usize, f64)> = (0..k).map(|c| (3 * c + a, phi_lm[l][c])).collect();
                add_row(&row, map.to[l][a] - p[a], 100.0);
            }
        }
        let mean_diag = (0..n).map(|i| m[i * n + i]).sum::<f64>() / n as f64;
        let ridge = opts.stiffness.max(1e-9) * mean_diag.max(1e-300);
        for i in 0..n {
            m[i * n + i] += ridge;
        }
        let b: Vec<V3> = rhs.iter().map(|&r| [r, 0.0, 0.0]).collect();
        let x = fit::cholesky_solve(&mut m, n, &b).ok_or("the refinement's system is singular")?;
        for (c, wc) in w.iter_mut().enumerate() {
            *wc = [x[3 * c][0], x[3 * c + 1][0], x[3 * c + 2][0]];
        }
        let next: Vec<V3> = warped
            .iter()
            .zip(&phi)
            .map(|(&p, ph)| (0..k).fold(p, |acc, c| geom::add(acc, geom::scale(w[c], ph[c]))))
            .collect();
        let step = next
            .iter()
            .zip(&current)
            .map(|(a, b)| geom::dist(*a, *b))
            .fold(0.0, f64::max);
        current = next;
        if step < 1e-4 * map.sigma / 2.0 {
            break;
        }
    }
    Ok((current, passes))
}

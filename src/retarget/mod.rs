//! From source markers to target feature points: resolving the marker map on the target
//! surface, aligning the source's neutral marker cloud to the feature points, and mapping
//! per-frame marker displacements into the target's space and proportions.

pub mod correspond;
mod error;
pub mod fit;
pub mod head;
pub mod normalize;
pub mod outer;
pub mod regions;
pub mod seams;

pub use error::{AlignError, FapuError};

use crate::clean::CleanClip;
use crate::core::geom::{self, Similarity, V3};
use crate::io::mesh::TargetMesh;

use rayon::prelude::*;

/// How source marker motion is brought into the target's frame.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Align {
    /// Rotation + uniform scale fitted from the neutral markers to the feature points.
    Similarity,
    /// Uniform scale only (source axes must already match the target's).
    Scale,
    /// Displacements used as they are (after unit and axis conversion).
    None,
}

/// Where a marker sits on the target: exactly one of `vertex`, `triangle` + `bary`, or
/// `point`. A bare integer means `vertex` (see [`MarkerPlace`] for the mapping form).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MarkerSpec {
    pub vertex: Option<u32>,
    pub triangle: Option<u32>,
    pub bary: Option<[f64; 3]>,
    pub point: Option<[f64; 3]>,
    pub weight: Option<f64>,
    /// The 41-marker layout's marker this one stands for (`as:`), for a map of another
    /// layout: its region turns on what needs one (the lip pull, the jaw bulge).
    pub as_marker: Option<String>,
}

/// A marker's place on the target.
#[derive(Debug, Clone, PartialEq)]
pub struct FeaturePoint {
    pub marker: String,
    /// Welded vertices and coefficients (1 for a vertex, barycentric on a triangle).
    pub stencil: Vec<(u32, f64)>,
    /// Position on the rest surface, mesh space.
    pub position: V3,
    /// Multiplier of the constraint weight.
    pub weight: f64,
    /// For `point:` markers, how far the given point was from the surface (mesh units).
    pub projected_from: Option<f64>,
    /// The 41-marker layout's name it stands for, when not its own (`as:`).
    pub role: Option<String>,
}

impl FeaturePoint {
    /// The name whose region this marker has: its `as:`, else its own.
    pub fn layout_name(&self) -> &str {
        self.role.as_deref().unwrap_or(&self.marker)
    }
}

/// Each feature point's marker name and rest position.
pub fn named_positions(features: &[FeaturePoint]) -> Vec<(String, V3)> {
    features
        .iter()
        .map(|f| (f.marker.clone(), f.position))
        .collect()
}

/// Each feature point's layout name ([`FeaturePoint::layout_name`]) and rest position:
/// what the jaw bulge reads its face frame and regions from.
pub fn layout_positions(features: &[FeaturePoint]) -> Vec<(String, V3)> {
    features
        .iter()
        .map(|f| (f.layout_name().to_string(), f.position))
        .collect()
}

/// Which lip a marker is on (what the lip pull blends, `solve::lip_pull`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lip {
    Upper,
    Lower,
    Corner,
}

/// Which lip each feature point's marker is on (by its layout name; None: no lip, or a
/// name the 41-marker layout does not have).
pub fn lip_kinds(features: &[FeaturePoint]) -> Vec<Option<Lip>> {
    features
        .iter()
        .map(|f| match regions::classify(f.layout_name()) {
            Some((_, regions::Region::UpperLip)) => Some(Lip::Upper),
            Some((_, regions::Region::LowerLip)) => Some(Lip::Lower),
            Some((_, regions::Region::MouthCorner)) => Some(Lip::Corner),
            _ => None,
        })
        .collect()
}

/// Resolves every marker spec; on failure, every bad marker with its message.
pub fn resolve_markers(
    mesh: &TargetMesh,
    specs: &[(String, MarkerSpec)],
) -> Result<Vec<FeaturePoint>, Vec<(String, String)>> {
    // Markers resolve independently (a `point:` marker scans the whole surface): side by
    // side, in map order.
    let resolved: Vec<Result<FeaturePoint, String>> = specs
        .par_iter()
        .map(|(_, spec)| resolve_one(mesh, spec))
        .collect();
    let mut ok = Vec::with_capacity(specs.len());
    let mut bad = Vec::new();
    for ((name, spec), r) in specs.iter().zip(resolved) {
        match r {
            Ok(mut fp) => {
                fp.marker = name.clone();
                fp.role = spec.as_marker.clone();
                ok.push(fp);
            }
            Err(m) => bad.push((name.clone(), m)),
        }
    }
    if bad.is_empty() { Ok(ok) } else { Err(bad) }
}

fn resolve_one(mesh: &TargetMesh, spec: &MarkerSpec) -> Result<FeaturePoint, String> {
    let weight = spec.weight.unwrap_or(1.0);
    if let Some(a) = &spec.as_marker
        && regions::classify(a).is_none()
    {
        return Err(format!(
            "`as: {a}` is not a marker of the 41-marker layout (docs/markers.md lists them)"
        ));
    }
    if !(weight.is_finite() && weight > 0.0) {
        return Err(format!("weight {weight} must be a positive number"));
    }
    let tri_stencil =
        |t: usize, b: [f64; 3]| (surface_stencil(mesh, t, b), surface_point(mesh, t, b));
    let given = [
        spec.vertex.is_some(),
        spec.triangle.is_some() || spec.bary.is_some(),
        spec.point.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err("give exactly one of `vertex`, `triangle` + `bary`, or `point`".into());
    }
    if let Some(v) = spec.vertex {
        let w = *mesh.vertex_to_weld.get(v as usize).ok_or_else(|| {
            format!(
                "vertex {v} out of range (the mesh has {} vertices)",
                mesh.vertex_to_weld.len()
            )
        })?;
        if w == u32::MAX {
            return Err(format!("vertex {v} is not used by any face"));
        }
        return Ok(FeaturePoint {
            marker: String::new(),
            stencil: vec![(w, 1.0)],
            position: mesh.positions[w as usize],
            weight,
            projected_from: None,
            role: None,
        });
    }
    if let Some(p) = spec.point {
        if p.iter().any(|c| !c.is_finite()) {
            return Err("point has a non-finite coordinate".into());
        }
        let (t, b, d) =
            closest_point(mesh, p).ok_or("the mesh has no usable triangle to project onto")?;
        let (stencil, position) = tri_stencil(t, b);
        return Ok(FeaturePoint {
            marker: String::new(),
            stencil,
            position,
            weight,
            projected_from: Some(d),
            role: None,
        });
    }
    let (Some(t), Some(b)) = (spec.triangle, spec.bary) else {
        return Err("`triangle` and `bary` go together".into());
    };
    if t as usize >= mesh.triangles.len() {
        return Err(format!(
            "triangle {t} out of range (the mesh has {} triangles)",
            mesh.triangles.len()
        ));
    }
    let sum: f64 = b.iter().sum();
    if b.iter().any(|x| !x.is_finite() || *x < -1e-9) || (sum - 1.0).abs() > 1e-6 {
        return Err(format!(
            "bary {b:?} must be non-negative and sum to 1 (sum {sum})"
        ));
    }
    let b = b.map(|x| x.max(0.0) / sum);
    let (stencil, position) = tri_stencil(t as usize, b);
    Ok(FeaturePoint {
        marker: String::new(),
        stencil,
        position,
        weight,
        projected_from: None,
        role: None,
    })
}

/// Median distance from each point to its nearest other point (0 for fewer than 2).
pub fn median_spacing(points: &[V3]) -> f64 {
    let mut nn: Vec<f64> = points
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            points
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &q)| geom::dist(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .filter(|d| d.is_finite())
        .collect();
    if nn.is_empty() {
        return 0.0;
    }
    nn.sort_by(f64::total_cmp);
    nn[nn.len() / 2]
}

/// Distance from each position to its nearest point of `features` (infinite when there
/// are none): a vertex is farther than r from every feature exactly when this exceeds r.
pub fn nearest_distances(positions: &[V3], features: &[V3]) -> Vec<f64> {
    positions
        .iter()
        .map(|&p| {
            features
                .iter()
                .map(|&f| geom::dist(p, f))
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// The stencil of triangle `t` at barycentric `b`: repeated welded vertices (a triangle of
/// a degenerate fan) merged, zero coefficients dropped.
pub fn surface_stencil(mesh: &TargetMesh, t: usize, b: [f64; 3]) -> Vec<(u32, f64)> {
    let tri = mesh.triangles[t];
    let mut st: Vec<(u32, f64)> = Vec::new();
    for k in 0..3 {
        match st.iter_mut().find(|e| e.0 == tri[k]) {
            Some(e) => e.1 += b[k],
            None => st.push((tri[k], b[k])),
        }
    }
    st.retain(|e| e.1 != 0.0);
    st
}

/// The point of triangle `t` at barycentric `b`, mesh space.
pub fn surface_point(mesh: &TargetMesh, t: usize, b: [f64; 3]) -> V3 {
    let tri = mesh.triangles[t];
    (0..3).fold([0.0; 3], |acc, k| {
        geom::add(acc, geom::scale(mesh.positions[tri[k] as usize], b[k]))
    })
}

/// The corner of triangle `t` nearest to `q` (a welded vertex).
pub fn nearest_corner(mesh: &TargetMesh, t: usize, q: V3) -> u32 {
    *mesh.triangles[t]
        .iter()
        .min_by(|&&a, &&b| {
            geom::dist(mesh.positions[a as usize], q)
                .total_cmp(&geom::dist(mesh.positions[b as usize], q))
        })
        .expect("three corners")
}

/// Closest point on the mesh surface: `(triangle, barycentric, distance)`.
/// Degenerate triangles are skipped. Ties go to the lowest triangle index.
pub fn closest_point(mesh: &TargetMesh, p: V3) -> Option<(usize, [f64; 3], f64)> {
    closest_point_among(mesh, p, None)
}

/// [`closest_point`] over the triangles `allowed` marks (all when `None`).
pub fn closest_point_among(
    mesh: &TargetMesh,
    p: V3,
    allowed: Option<&[bool]>,
) -> Option<(usize, [f64; 3], f64)> {
    let mut best: Option<(usize, [f64; 3], f64)> = None;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if allowed.is_some_and(|a| !a[t]) {
            continue;
        }
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        // The closest point lies in the triangle's bounding box: a box farther than the
        // best distance found cannot hold a closer point (the margin covers rounding, so
        // the result, ties included, is the plain scan's).
        if let Some((_, _, bd)) = best
            && box_distance2(p, a, b, c) > bd * bd * (1.0 + 1e-9)
        {
            continue;
        }
        if crate::core::geom::is_degenerate(a, b, c) {
            continue;
        }
        let bary = closest_on_triangle(p, a, b, c);
        let q = geom::add(
            geom::add(geom::scale(a, bary[0]), geom::scale(b, bary[1])),
            geom::scale(c, bary[2]),
        );
        let d = geom::dist(p, q);
        if best.is_none_or(|(_, _, bd)| d < bd) {
            best = Some((t, bary, d));
        }
    }
    best
}

/// Squared distance from `p` to the axis-aligned box around `a`, `b`, `c`.
fn box_distance2(p: V3, a: V3, b: V3, c: V3) -> f64 {
    (0..3)
        .map(|k| {
            let lo = a[k].min(b[k]).min(c[k]);
            let hi = a[k].max(b[k]).max(c[k]);
            let d = (lo - p[k]).max(p[k] - hi).max(0.0);
            d * d
        })
        .sum()
}

/// Barycentric coordinates of the point of triangle (a, b, c) closest to p (Ericson,
/// Real-Time Collision Detection, 5.1.5).
pub fn closest_on_triangle(p: V3, a: V3, b: V3, c: V3) -> [f64; 3] {
    use geom::{dot, sub};
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [1.0 - v - w, v, w]
}

/// How source displacements map into target space: `d_target = s R d_source`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AlignReport {
    pub mode: String,
    pub scale: f64,
    pub rotation_deg: f64,
    /// RMS distance between the aligned neutral markers and the feature points, mm.
    pub residual_rms_mm: f64,
    /// `residual_rms_mm` had a mirror image been fitted instead of a rotation (mode
    /// `similarity`): far below it, the marker map is the capture's mirror image.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mirrored_residual_rms_mm: Option<f64>,
}

impl AlignReport {
    /// The map is the capture's mirror image (left and right swapped): a reflection fits
    /// the neutral markers with less than half the residual of the best rotation.
    pub fn looks_mirrored(&self) -> bool {
        self.mirrored_residual_rms_mm
            .is_some_and(|m| m < 0.5 * self.residual_rms_mm)
    }
}

/// Fits the source neutral cloud to the feature points.
pub fn align(
    source: &[V3],
    target: &[V3],
    mode: Align,
) -> Result<(Similarity, AlignReport), AlignError> {
    let xf = match mode {
        Align::Similarity => geom::fit_transform(source, target, true).map_err(AlignError::Fit)?,
        Align::Scale | Align::None => {
            let (cs, ct) = (geom::centroid(source), geom::centroid(target));
            let var = |pts: &[V3], c: V3| {
                pts.iter()
                    .map(|&p| geom::dot(geom::sub(p, c), geom::sub(p, c)))
                    .sum::<f64>()
            };
            let s = if mode == Align::Scale {
                let vs = var(source, cs);
                if !(vs > 0.0) {
                    return Err(AlignError::Coincident);
                }
                (var(target, ct) / vs).sqrt()
            } else {
                1.0
            };
            Similarity {
                rotation: geom::IDENTITY,
                scale: s,
                translation: geom::sub(ct, geom::scale(cs, s)),
            }
        }
    };
    let report = AlignReport {
        mode: format!("{mode:?}").to_lowercase(),
        scale: xf.scale,
        rotation_deg: geom::rotation_angle(&xf.rotation).to_degrees(),
        residual_rms_mm: xf.rms_residual(source, target) * 1e3,
        mirrored_residual_rms_mm: (mode == Align::Similarity)
            .then(|| geom::similarity_residuals(source, target))
            .flatten()
            .map(|(_, mirrored)| mirrored * 1e3),
    };
    Ok((xf, report))
}

/// Per-frame displacements of the feature points (#T × #M), target space.
/// `order[k]` is the clip's marker index of feature point k; `regions`, when given, holds
/// one map per feature point applied after the alignment (see `normalize`).
pub fn displacements(
    clip: &CleanClip,
    order: &[usize],
    xf: &Similarity,
    regions: Option<&[geom::M3]>,
) -> Vec<Vec<V3>> {
    clip.frames
        .iter()
        .map(|frame| {
            order
                .iter()
                .enumerate()
                .map(|(i, &k)| {
                    let d = xf.apply_vector(geom::sub(frame[k], clip.neutral[k]));
                    match regions {
                        Some(m) => geom::mat_vec(&m[i], d),
                        None => d,
                    }
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closest point by scanning every triangle, no pruning.
    fn plain_closest(mesh: &TargetMesh, p: V3) -> Option<(usize, [f64; 3], f64)> {
        let mut best: Option<(usize, [f64; 3], f64)> = None;
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
            if crate::core::geom::is_degenerate(a, b, c) {
                continue;
            }
            let bary = closest_on_triangle(p, a, b, c);
            let q = surface_point(mesh, t, bary);
            let d = geom::dist(p, q);
            if best.is_none_or(|(_, _, bd)| d < bd) {
                best = Some((t, bary, d));
            }
        }
        best
    }

    #[test]
    fn the_pruned_closest_point_is_the_plain_scans() {
        // A grid, flat (exact ties between triangles sharing an edge or corner) and bumpy.
        for bump in [0.0, 0.3] {
            let n = 12usize;
            let positions: Vec<V3> = (0..=n)
                .flat_map(|j| {
                    (0..=n).map(move |i| {
                        let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                        [x, y, bump * (7.0 * x).sin() * (5.0 * y).cos()]
                    })
                })
                .collect();
            let triangles = crate::io::mesh::grid_triangles(n, |_, _| true);
            let mesh = TargetMesh {
                name: "grid".into(),
                vertex_to_weld: (0..positions.len() as u32).collect(),
                render_to_weld: (0..positions.len() as u32).collect(),
                positions: positions.clone(),
                triangles,
            };
            let mut queries: Vec<V3> = positions.iter().map(|p| [p[0], p[1], p[2] + 0.1]).collect();
            for k in 0..200 {
                let t = k as f64;
                queries.push([
                    1.4 * (0.37 * t).sin(),
                    1.4 * (0.91 * t).cos(),
                    0.5 * (0.13 * t).sin(),
                ]);
            }
            for q in queries {
                let (got, want) = (closest_point(&mesh, q), plain_closest(&mesh, q));
                assert_eq!(got, want, "query {q:?}, bump {bump}");
            }
        }
    }

    #[test]
    fn markers_resolve_in_map_order_with_every_error() {
        let n = 6usize;
        let positions: Vec<V3> = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| [i as f64 / n as f64, j as f64 / n as f64, 0.0]))
            .collect();
        let mesh = TargetMesh {
            name: "grid".into(),
            vertex_to_weld: (0..positions.len() as u32).collect(),
            render_to_weld: (0..positions.len() as u32).collect(),
            positions,
            triangles: crate::io::mesh::grid_triangles(n, |_, _| true),
        };
        let point = |p: V3| MarkerSpec {
            point: Some(p),
            ..Default::default()
        };
        let vertex = |v: u32| MarkerSpec {
            vertex: Some(v),
            ..Default::default()
        };
        let good: Vec<(String, MarkerSpec)> = (0..40)
            .map(|k| {
                let t = k as f64 / 40.0;
                let spec = if k % 3 == 0 {
                    vertex(k as u32)
                } else {
                    point([t, 1.0 - t, 0.2])
                };
                (format!("m{k:02}"), spec)
            })
            .collect();
        let got = resolve_markers(&mesh, &good).unwrap();
        for ((name, spec), fp) in good.iter().zip(&got) {
            assert_eq!(&fp.marker, name);
            let one = resolve_markers(&mesh, &[(name.clone(), spec.clone())]).unwrap();
            assert_eq!(fp, &one[0]);
        }
        let mut mixed = good.clone();
        mixed[5].1 = vertex(10_000);
        mixed[30].1 = point([f64::NAN, 0.0, 0.0]);
        let bad = resolve_markers(&mesh, &mixed).unwrap_err();
        let names: Vec<&str> = bad.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["m05", "m30"]);
        assert!(bad[0].1.contains("out of range") && bad[1].1.contains("non-finite"));
    }

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let inside = closest_on_triangle([0.2, 0.2, 5.0], a, b, c);
        assert!(
            (inside[0] - 0.6).abs() < 1e-15
                && (inside[1] - 0.2).abs() < 1e-15
                && (inside[2] - 0.2).abs() < 1e-15
        );
        assert_eq!(
            closest_on_triangle([-1.0, -1.0, 0.0], a, b, c),
            [1.0, 0.0, 0.0]
        );
        let e = closest_on_triangle([0.5, -1.0, 0.0], a, b, c);
        assert!((e[1] - 0.5).abs() < 1e-15 && e[2] == 0.0);
    }
}

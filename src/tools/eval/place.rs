//! Placing a real capture's marker layout on a face that has known landmark vertices.
//!
//! The capture's markers sit on the skin *around* the features (a ring around each eye
//! and around the mouth, on the brows, the nose, the cheeks and the chin), not on the
//! landmarks themselves: in the AnimFace capture the outer eye markers are 11.7 cm
//! apart where outer eye corners are ~9 cm, and the mouth-corner markers 7.3 cm where lip
//! corners are ~5 cm. So markers are not pinned to landmarks. Instead each feature group
//! (a brow, an eye, the nose, the mouth) is matched by its centroid to the centroid of its
//! Multi-PIE landmarks; a similarity fit of those centroids maps the whole marker cloud;
//! the fit's residual at each centroid is spread smoothly to the markers (normalized
//! Gaussian weights), which moves each ring onto its feature without changing its shape;
//! and every point is projected onto the closest surface point.

use crate::core::geom::{self, V3};
use crate::io::mesh::TargetMesh;
use crate::retarget;

/// Feature groups: (name, capture markers, Multi-PIE 68 landmarks, 0-based iBUG order:
/// 17–21 right brow, 22–26 left brow, 27–30 nose bridge to tip, 31–35 nostrils, 36–41
/// right eye, 42–47 left eye, 48–59 outer lip). "Left" is the performer's left (+x).
pub const GROUPS: [(&str, &[&str], &[usize]); 7] = [
    (
        "left brow",
        &["Leyebrow_Inside", "Leyebrow_M", "Leyebrow_Outside"],
        &[22, 23, 24, 25, 26],
    ),
    (
        "right brow",
        &["Reyebrow_Inside", "Reyebrow_M", "Reyebrow_Outside"],
        &[17, 18, 19, 20, 21],
    ),
    (
        "left eye",
        &["Leye_Up", "Leye_Down", "Leye_Inside", "Leye_Outside"],
        &[42, 43, 44, 45, 46, 47],
    ),
    (
        "right eye",
        &["Reye_Up", "Reye_Down", "Reye_Inside", "Reye_Outside"],
        &[36, 37, 38, 39, 40, 41],
    ),
    ("nose bridge", &["NoseTop"], &[27]),
    (
        "nose",
        &["NoseHead", "NoseHead_L", "NoseHead_R"],
        &[30, 31, 32, 33, 34, 35],
    ),
    (
        "mouth",
        &[
            "Mouth_Up",
            "Mouth_Down",
            "Mouth_UpL1",
            "Mouth_Lend",
            "Mouth_UpR1",
            "Mouth_Rend",
            "Mouth_DownL",
            "Mouth_DownR",
        ],
        &[48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59],
    ),
];

/// One placed marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    pub name: String,
    /// The feature group whose centroid residual moved it, or `spread`.
    pub how: String,
    pub triangle: usize,
    pub bary: [f64; 3],
    /// On the surface, mesh units.
    pub position: V3,
    pub nearest_vertex: u32,
    /// How far the point before projection was from the surface, mesh units.
    pub projected_by: f64,
    /// Distance from the plain similarity-fit image of the capture marker, mesh units.
    pub from_fit: f64,
}

/// The placement and its fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub markers: Vec<Placed>,
    pub scale: f64,
    pub rotation_deg: f64,
    /// Residual of the similarity fit at the group centroids: RMS and max, mesh units.
    pub anchor_rms: f64,
    pub anchor_max: f64,
    pub sigma: f64,
}

/// Places `capture` (name, neutral position, in the mesh's units after scaling: metres
/// here) on `mesh`. `landmarks` are the 68 Multi-PIE vertex ids (user-facing indices).
/// `sigma` (mesh units) is the width of the Gaussian that spreads the anchor residuals.
pub fn place(
    mesh: &TargetMesh,
    landmarks: &[u32],
    capture: &[(String, V3)],
    sigma: f64,
) -> Result<Placement, String> {
    if landmarks.len() != 68 {
        return Err(format!(
            "expected 68 Multi-PIE landmark vertices, got {}",
            landmarks.len()
        ));
    }
    let vertex = |v: u32| -> Result<V3, String> {
        let w = *mesh
            .vertex_to_weld
            .get(v as usize)
            .ok_or_else(|| format!("landmark vertex {v} is out of range"))?;
        Ok(mesh.positions[w as usize])
    };
    let project = |p: V3| -> Result<(usize, [f64; 3], V3, f64), String> {
        let (t, b, d) = retarget::closest_point(mesh, p)
            .ok_or("the mesh has no usable triangle to project onto")?;
        let tri = mesh.triangles[t];
        let q = (0..3).fold([0.0; 3], |acc, k| {
            geom::add(acc, geom::scale(mesh.positions[tri[k] as usize], b[k]))
        });
        Ok((t, b, q, d))
    };
    let find = |name: &str| capture.iter().find(|(n, _)| n == name).map(|(_, p)| *p);

    // Group centroids: capture → landmarks.
    let mut from = Vec::new();
    let mut to = Vec::new();
    // Marker → (its group's name, index of the group's centroid in `from`/`to`).
    let mut group_of: Vec<(&str, &str, usize)> = Vec::new();
    for (group, names, ids) in GROUPS {
        let pts: Vec<V3> = names.iter().filter_map(|n| find(n)).collect();
        if pts.len() != names.len() {
            continue;
        }
        let mut sum = [0.0; 3];
        for &i in ids {
            let v = *landmarks.get(i).ok_or("landmark index out of range")?;
            sum = geom::add(sum, vertex(v)?);
        }
        for n in names {
            group_of.push((n, group, from.len()));
        }
        from.push(geom::centroid(&pts));
        to.push(geom::scale(sum, 1.0 / ids.len() as f64));
    }
    if from.len() < 4 {
        return Err(format!(
            "the capture has only {} complete feature groups (need at least 4)",
            from.len()
        ));
    }
    let xf = geom::fit_transform(&from, &to, true).map_err(|e| e.to_string())?;
    let resid: Vec<V3> = from
        .iter()
        .zip(&to)
        .map(|(&c, &t)| geom::sub(t, xf.apply(c)))
        .collect();
    let anchor_rms = xf.rms_residual(&from, &to);
    let anchor_max = resid.iter().map(|&r| geom::norm(r)).fold(0.0, f64::max);

    let mut markers = Vec::new();
    for (name, c) in capture {
        let fit = xf.apply(*c);
        let group = group_of.iter().find(|(n, _, _)| n == name);
        // A group's markers move with their centroid's residual (the ring keeps its shape);
        // the others get a normalized Gaussian spread of the residuals (Shepard-like).
        let mut wsum = 0.0;
        let mut corr = [0.0; 3];
        for (t, r) in to.iter().zip(&resid) {
            let d = geom::dist(fit, *t);
            let w = (-(d * d) / (2.0 * sigma * sigma)).exp();
            wsum += w;
            corr = geom::add(corr, geom::scale(*r, w));
        }
        let point = match group {
            Some(&(_, _, k)) => geom::add(fit, resid[k]),
            None if wsum > 0.0 => geom::add(fit, geom::scale(corr, 1.0 / wsum)),
            None => fit,
        };
        let how = group.map_or("spread".to_string(), |g| g.1.to_string());
        let (t, b, q, d) = project(point)?;
        let nearest = retarget::nearest_corner(mesh, t, q);
        markers.push(Placed {
            name: name.clone(),
            how,
            triangle: t,
            bary: b,
            position: q,
            nearest_vertex: nearest,
            projected_by: d,
            from_fit: geom::dist(q, fit),
        });
    }
    Ok(Placement {
        markers,
        scale: xf.scale,
        rotation_deg: geom::rotation_angle(&xf.rotation).to_degrees(),
        anchor_rms,
        anchor_max,
        sigma,
    })
}

/// The marker map file (`markers:` with `triangle` + `bary`), with the placement recorded
/// in comments. `unit` and `per_m` say how positions are printed (e.g. `cm`, 100).
pub fn marker_map_yaml(p: &Placement, header: &[String], unit: &str, per_m: f64) -> String {
    let mut s = String::new();
    for h in header {
        s += &format!("# {h}\n");
    }
    s += &format!(
        "# Similarity fit of the capture's feature-group centroids to their landmark centroids: scale {:.6}, rotation {:.2} deg, residual RMS {:.2} mm, max {:.2} mm.\n",
        p.scale,
        p.rotation_deg,
        p.anchor_rms * 1e3,
        p.anchor_max * 1e3
    );
    s += &format!(
        "# Every marker: the fit, plus its group's centroid residual (group markers) or a normalized Gaussian spread (sigma {:.0} mm) of them (`spread`), projected onto the surface.\n",
        p.sigma * 1e3
    );
    s += &format!(
        "# Comment columns: how placed | nearest vertex (0-based OBJ v) | point ({unit}) | projected by (mm) | moved from the plain fit (mm).\n"
    );
    s += "markers:\n";
    let w = p.markers.iter().map(|m| m.name.len()).max().unwrap_or(0) + 1;
    for m in &p.markers {
        let key = format!("{}:", m.name);
        let pt = m.position.map(|x| x * per_m);
        s += &format!(
            "  {key:<w$} {{ triangle: {}, bary: [{:.9}, {:.9}, {:.9}] }}  # {} | v {} | [{:.4}, {:.4}, {:.4}] | {:.2} | {:.2}\n",
            m.triangle,
            m.bary[0],
            m.bary[1],
            m.bary[2],
            m.how,
            m.nearest_vertex,
            pt[0],
            pt[1],
            pt[2],
            m.projected_by * 1e3,
            m.from_fit * 1e3,
            w = w + 1
        );
    }
    s
}

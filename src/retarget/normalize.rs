//! Per-region normalization of marker motion into the target's proportions, in the spirit
//! of MPEG-4 facial animation parameter units (FAPUs).
//!
//! After the global similarity (`retarget::align`) the capture has the target's overall
//! size, but a performer with a wide mouth still drives a narrow-mouthed character with
//! wide mouth motion. MPEG-4 measures motion in units of the face's own distances and
//! rescales by the target's: eye separation (ES), eye–nose separation (ENS), mouth–nose
//! separation (MNS) and mouth width (MW). Here each marker's displacement `d` (already in
//! target space) becomes `M_k d`, with `M_k = r_lat x̂x̂ᵀ + r_vert ŷŷᵀ + ẑẑᵀ` in the face
//! frame of the target (x̂ across the eyes, ŷ up the face, ẑ out of it) and the ratios
//! `r = FAPU_target / FAPU_source` (source measured after the global alignment, so the
//! ratios are relative to the global scale and are 1 when proportions match).
//!
//! Regions (41-marker layout of the real capture; other names keep the global scale):
//! brows, forehead, eyes and nose move in ES (across) and ENS (up); mouth, chin and the
//! lower cheeks in MW and MNS; the outer cheeks in the geometric mean of both.
//!
//! All distances are metres in target space; reported in mm.

use super::error::FapuError;
use crate::core::geom::{self, M3, V3};

/// Ratios outside this range are clamped (and reported): a factor of 2 between two faces'
/// proportions means a map or a marker name is wrong, not a face.
pub const RATIO_RANGE: (f64, f64) = (0.5, 2.0);

/// The four MPEG-4 distances of one face, metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fapu {
    /// Eye separation: between the eye centres.
    pub es: f64,
    /// Eye–nose separation: eye line to nose tip, along the face's vertical.
    pub ens: f64,
    /// Mouth–nose separation: nose tip to mouth centre, along the vertical.
    pub mns: f64,
    /// Mouth width: corner to corner, across the face.
    pub mw: f64,
}

/// What normalization did, for the report (distances in mm).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FapuReport {
    pub source_mm: Fapu,
    pub target_mm: Fapu,
    /// target / source, after clamping: es, ens, mns, mw.
    pub ratio: Fapu,
    /// FAPUs whose ratio was clamped to RATIO_RANGE.
    pub clamped: Vec<String>,
    /// Markers outside every region (global scale only).
    pub unscaled_markers: Vec<String>,
}

/// Per-marker 3×3 maps, in the order of `names`.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionScales {
    pub matrices: Vec<M3>,
    pub report: FapuReport,
}

/// Which FAPUs scale a marker: (lateral, vertical), or a blend of the upper and lower face.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Region {
    Upper,
    Lower,
    Between,
    Unscaled,
}

fn region_of(name: &str) -> Region {
    let n = name.to_ascii_lowercase();
    if n.starts_with("mouth") || n.starts_with("chin") || n.ends_with("cheek_down") {
        Region::Lower
    } else if n.ends_with("cheek_outside") {
        Region::Between
    } else if n.ends_with("cheek_up")
        || n.contains("eye")
        || n.starts_with("nose")
        || n.starts_with("forehead")
    {
        Region::Upper
    } else {
        Region::Unscaled
    }
}

/// The landmarks the FAPUs are measured from (41-marker layout).
const LEFT_EYE: [&str; 2] = ["Leye_Inside", "Leye_Outside"];
const RIGHT_EYE: [&str; 2] = ["Reye_Inside", "Reye_Outside"];
const NOSE_TIP: &str = "NoseHead";
const MOUTH_CENTRE: [&str; 2] = ["Mouth_Up", "Mouth_Down"];
const MOUTH_CORNERS: [&str; 2] = ["Mouth_Lend", "Mouth_Rend"];

/// Every landmark `region_scales` needs.
pub fn landmarks() -> Vec<&'static str> {
    let mut v: Vec<&str> = Vec::new();
    v.extend(LEFT_EYE);
    v.extend(RIGHT_EYE);
    v.push(NOSE_TIP);
    v.extend(MOUTH_CENTRE);
    v.extend(MOUTH_CORNERS);
    v
}

struct Face {
    fapu: Fapu,
    lateral: V3,
    vertical: V3,
}

fn measure(names: &[String], points: &[V3], frame: Option<(V3, V3)>) -> Result<Face, FapuError> {
    let at = |want: &str| -> Result<V3, FapuError> {
        names
            .iter()
            .position(|n| n == want)
            .map(|k| points[k])
            .ok_or_else(|| FapuError::MissingLandmarks {
                landmarks: landmarks().into_iter().map(String::from).collect(),
                missing: vec![want.to_string()],
            })
    };
    let mean = |set: &[&str]| -> Result<V3, FapuError> {
        let mut c = [0.0; 3];
        for s in set {
            c = geom::add(c, at(s)?);
        }
        Ok(geom::scale(c, 1.0 / set.len() as f64))
    };
    let missing: Vec<String> = landmarks()
        .into_iter()
        .filter(|l| !names.iter().any(|n| n == l))
        .map(String::from)
        .collect();
    if !missing.is_empty() {
        return Err(FapuError::MissingLandmarks {
            landmarks: landmarks().into_iter().map(String::from).collect(),
            missing,
        });
    }
    let (le, re) = (mean(&LEFT_EYE)?, mean(&RIGHT_EYE)?);
    let eyes = geom::scale(geom::add(le, re), 0.5);
    let nose = at(NOSE_TIP)?;
    let mouth = mean(&MOUTH_CENTRE)?;
    let (ml, mr) = (at(MOUTH_CORNERS[0])?, at(MOUTH_CORNERS[1])?);
    let (lateral, vertical) = match frame {
        Some(f) => f,
        None => {
            let lateral = geom::normalize(geom::sub(le, re));
            let up = geom::sub(eyes, mouth);
            let vertical =
                geom::normalize(geom::sub(up, geom::scale(lateral, geom::dot(up, lateral))));
            if !(geom::norm(lateral) > 0.0) || !(geom::norm(vertical) > 0.0) {
                return Err(FapuError::NoFaceFrame);
            }
            (lateral, vertical)
        }
    };
    let fapu = Fapu {
        es: geom::dot(geom::sub(le, re), lateral).abs(),
        ens: geom::dot(geom::sub(eyes, nose), vertical).abs(),
        mns: geom::dot(geom::sub(nose, mouth), vertical).abs(),
        mw: geom::dot(geom::sub(ml, mr), lateral).abs(),
    };
    Ok(Face {
        fapu,
        lateral,
        vertical,
    })
}

/// Per-marker maps taking the aligned source displacements into the target's proportions.
/// `source` is the neutral marker cloud after the global alignment, `target` the markers'
/// places on the target, both in the order of `names`.
pub fn region_scales(
    names: &[String],
    source: &[V3],
    target: &[V3],
) -> Result<RegionScales, FapuError> {
    let t = measure(names, target, None)?;
    let s = measure(names, source, Some((t.lateral, t.vertical)))?;
    let mut clamped = Vec::new();
    let mut ratio = |label: &'static str, tv: f64, sv: f64| -> Result<f64, FapuError> {
        if !(sv > 1e-9) || !(tv > 1e-9) {
            return Err(FapuError::ZeroFapu {
                label,
                on: if sv > 1e-9 { "target" } else { "capture" },
            });
        }
        let r = tv / sv;
        let c = r.clamp(RATIO_RANGE.0, RATIO_RANGE.1);
        if c != r {
            clamped.push(format!("{label} ({r:.2})"));
        }
        Ok(c)
    };
    let r = Fapu {
        es: ratio("ES", t.fapu.es, s.fapu.es)?,
        ens: ratio("ENS", t.fapu.ens, s.fapu.ens)?,
        mns: ratio("MNS", t.fapu.mns, s.fapu.mns)?,
        mw: ratio("MW", t.fapu.mw, s.fapu.mw)?,
    };
    let depth = geom::cross(t.lateral, t.vertical);
    let outer = |a: V3, b: V3| -> M3 {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = a[i] * b[j];
            }
        }
        m
    };
    let (xx, yy, zz) = (
        outer(t.lateral, t.lateral),
        outer(t.vertical, t.vertical),
        outer(depth, depth),
    );
    let map = |rl: f64, rv: f64| -> M3 {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = rl * xx[i][j] + rv * yy[i][j] + zz[i][j];
            }
        }
        m
    };
    let mut unscaled = Vec::new();
    let matrices = names
        .iter()
        .map(|n| match region_of(n) {
            Region::Upper => map(r.es, r.ens),
            Region::Lower => map(r.mw, r.mns),
            Region::Between => map((r.es * r.mw).sqrt(), (r.ens * r.mns).sqrt()),
            Region::Unscaled => {
                unscaled.push(n.clone());
                geom::IDENTITY
            }
        })
        .collect();
    let mm = |f: Fapu| Fapu {
        es: f.es * 1e3,
        ens: f.ens * 1e3,
        mns: f.mns * 1e3,
        mw: f.mw * 1e3,
    };
    Ok(RegionScales {
        matrices,
        report: FapuReport {
            source_mm: mm(s.fapu),
            target_mm: mm(t.fapu),
            ratio: r,
            clamped,
            unscaled_markers: unscaled,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A schematic 41-marker-style face: x across (left +x), y up, z out; metres.
    fn face(mouth_width: f64, mouth_drop: f64) -> (Vec<String>, Vec<V3>) {
        let pts: Vec<(&str, V3)> = vec![
            ("Leye_Inside", [0.015, 0.02, 0.09]),
            ("Leye_Outside", [0.045, 0.02, 0.08]),
            ("Reye_Inside", [-0.015, 0.02, 0.09]),
            ("Reye_Outside", [-0.045, 0.02, 0.08]),
            ("Leyebrow_M", [0.03, 0.035, 0.09]),
            ("NoseHead", [0.0, -0.01, 0.11]),
            ("Mouth_Up", [0.0, -0.01 - mouth_drop, 0.1]),
            ("Mouth_Down", [0.0, -0.02 - mouth_drop, 0.1]),
            ("Mouth_Lend", [mouth_width / 2.0, -0.015 - mouth_drop, 0.09]),
            (
                "Mouth_Rend",
                [-mouth_width / 2.0, -0.015 - mouth_drop, 0.09],
            ),
            ("Lcheek_Outside", [0.05, -0.005, 0.08]),
            ("Ear", [0.07, 0.0, 0.0]),
        ];
        (
            pts.iter().map(|p| p.0.to_string()).collect(),
            pts.iter().map(|p| p.1).collect(),
        )
    }

    #[test]
    fn equal_proportions_give_identity() {
        let (names, pts) = face(0.05, 0.015);
        let rs = region_scales(&names, &pts, &pts).unwrap();
        for m in &rs.matrices {
            for i in 0..3 {
                for j in 0..3 {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((m[i][j] - want).abs() < 1e-12, "{m:?}");
                }
            }
        }
        assert_eq!(rs.report.unscaled_markers, vec!["Ear".to_string()]);
    }

    #[test]
    fn a_wide_mouthed_performer_drives_a_narrow_mouth_in_proportion() {
        // Performer's mouth is 1.5x as wide and sits lower; eyes are the same.
        let (names, src) = face(0.075, 0.015);
        let (_, tgt) = face(0.05, 0.005);
        let rs = region_scales(&names, &src, &tgt).unwrap();
        let r = rs.report.ratio;
        assert!((r.mw - 0.05 / 0.075).abs() < 1e-12, "{r:?}");
        assert!((r.es - 1.0).abs() < 1e-12 && (r.ens - 1.0).abs() < 1e-12);
        // MNS: nose tip to mouth centre 0.015+0.015 → 0.015+0.005 (vertical).
        assert!((r.mns - 0.010 / 0.020).abs() < 1e-12, "{r:?}");
        // A mouth-corner pull of 6 mm outward becomes 4 mm; a brow raise is unchanged.
        let k = names.iter().position(|n| n == "Mouth_Lend").unwrap();
        let d = geom::mat_vec(&rs.matrices[k], [0.006, 0.0, 0.0]);
        assert!((d[0] - 0.004).abs() < 1e-12 && d[1].abs() < 1e-12, "{d:?}");
        let b = names.iter().position(|n| n == "Leyebrow_M").unwrap();
        let d = geom::mat_vec(&rs.matrices[b], [0.0, 0.003, 0.001]);
        assert!((d[1] - 0.003).abs() < 1e-12 && (d[2] - 0.001).abs() < 1e-12);
    }

    #[test]
    fn missing_landmarks_and_absurd_ratios_are_reported() {
        let (mut names, pts) = face(0.05, 0.015);
        names[5] = "Nose".into();
        let e = region_scales(&names, &pts, &pts).unwrap_err();
        assert!(
            matches!(&e, FapuError::MissingLandmarks { missing, .. } if missing == &["NoseHead"]),
            "{e:?}"
        );
        assert!(e.to_string().contains("missing: NoseHead"), "{e}");
        let (names, src) = face(0.05, 0.015);
        let (_, tgt) = face(0.2, 0.015);
        let rs = region_scales(&names, &src, &tgt).unwrap();
        assert_eq!(rs.report.ratio.mw, RATIO_RANGE.1);
        assert_eq!(rs.report.clamped.len(), 1, "{:?}", rs.report.clamped);
    }
}

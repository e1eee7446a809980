//! What a marker's name says about where it sits, and checks that a placed map agrees.
//!
//! The 41 markers of the AnimFace capture (and of the demo fixtures) name their region:
//! forehead, brow, eye (upper/lower lid, inner/outer corner), nose, cheek, upper lip,
//! lower lip, mouth corner, chin, jaw; and their side: `L…`/`…_L…` is the performer's
//! left. A map is checked in a face frame built from the map itself (robust to a few
//! wrong markers): the lateral axis from every left/right pair, the up axis from the chin
//! to the forehead, forward their cross product. Each marker is then tested against the
//! rules its region implies: the side of the midline, above or below the line through the
//! mouth corners (an upper-lip marker on the lower lip is the classic failure), and the
//! order of neighbouring features (brow above eye, upper lid above lower lid, ...).

use crate::core::geom::{self, V3};

/// Side of the face, the performer's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
    Middle,
}

/// Region of the face a marker name says it is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    Forehead,
    Brow,
    UpperLid,
    LowerLid,
    EyeCorner,
    Nose,
    Cheek,
    UpperLip,
    LowerLip,
    MouthCorner,
    Chin,
    Jaw,
}

impl Region {
    pub fn as_str(self) -> &'static str {
        match self {
            Region::Forehead => "forehead",
            Region::Brow => "brow",
            Region::UpperLid => "upper eyelid",
            Region::LowerLid => "lower eyelid",
            Region::EyeCorner => "eye corner",
            Region::Nose => "nose",
            Region::Cheek => "cheek",
            Region::UpperLip => "upper lip",
            Region::LowerLip => "lower lip",
            Region::MouthCorner => "mouth corner",
            Region::Chin => "chin",
            Region::Jaw => "jaw",
        }
    }
}

/// The 41 capture markers: name, side, region.
pub const LAYOUT: [(&str, Side, Region); 41] = {
    use Region::*;
    use Side::*;
    [
        ("ForeHead_M", Middle, Forehead),
        ("ForeHead_L", Left, Forehead),
        ("ForeHead_R", Right, Forehead),
        ("Leyebrow_M", Left, Brow),
        ("Leyebrow_Inside", Left, Brow),
        ("Leyebrow_Outside", Left, Brow),
        ("Eyebrow_Center", Middle, Brow),
        ("Reyebrow_M", Right, Brow),
        ("Reyebrow_Inside", Right, Brow),
        ("Reyebrow_Outside", Right, Brow),
        ("NoseTop", Middle, Nose),
        ("NoseHead", Middle, Nose),
        ("NoseHead_L", Left, Nose),
        ("NoseHead_R", Right, Nose),
        ("Leye_Up", Left, UpperLid),
        ("Leye_Down", Left, LowerLid),
        ("Leye_Inside", Left, EyeCorner),
        ("Leye_Outside", Left, EyeCorner),
        ("Reye_Up", Right, UpperLid),
        ("Reye_Down", Right, LowerLid),
        ("Reye_Inside", Right, EyeCorner),
        ("Reye_Outside", Right, EyeCorner),
        ("Lcheek_Up", Left, Cheek),
        ("Lcheek_Down", Left, Cheek),
        ("Lcheek_Outside", Left, Cheek),
        ("Rcheek_Up", Right, Cheek),
        ("Rcheek_Down", Right, Cheek),
        ("Rcheek_Outside", Right, Cheek),
        ("Mouth_Up", Middle, UpperLip),
        ("Mouth_Down", Middle, LowerLip),
        ("Mouth_UpL1", Left, UpperLip),
        ("Mouth_Lend", Left, MouthCorner),
        ("Mouth_UpR1", Right, UpperLip),
        ("Mouth_Rend", Right, MouthCorner),
        ("Mouth_DownL", Left, LowerLip),
        ("Mouth_DownR", Right, LowerLip),
        ("Chin", Middle, Chin),
        ("Chin_R1", Right, Chin),
        ("Chin_R2", Right, Jaw),
        ("Chin_L1", Left, Chin),
        ("Chin_L2", Left, Jaw),
    ]
};

/// Side and region of a known marker name.
pub fn classify(name: &str) -> Option<(Side, Region)> {
    LAYOUT
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(_, s, r)| (s, r))
}

/// Left/right pairs (left first).
const PAIRS: [(&str, &str); 17] = [
    ("ForeHead_L", "ForeHead_R"),
    ("Leyebrow_M", "Reyebrow_M"),
    ("Leyebrow_Inside", "Reyebrow_Inside"),
    ("Leyebrow_Outside", "Reyebrow_Outside"),
    ("NoseHead_L", "NoseHead_R"),
    ("Leye_Up", "Reye_Up"),
    ("Leye_Down", "Reye_Down"),
    ("Leye_Inside", "Reye_Inside"),
    ("Leye_Outside", "Reye_Outside"),
    ("Lcheek_Up", "Rcheek_Up"),
    ("Lcheek_Down", "Rcheek_Down"),
    ("Lcheek_Outside", "Rcheek_Outside"),
    ("Mouth_UpL1", "Mouth_UpR1"),
    ("Mouth_Lend", "Mouth_Rend"),
    ("Mouth_DownL", "Mouth_DownR"),
    ("Chin_L1", "Chin_R1"),
    ("Chin_L2", "Chin_R2"),
];

/// "a is above b" (along the face's up axis), for neighbouring features.
const ABOVE: [(&str, &str); 26] = [
    ("ForeHead_M", "Eyebrow_Center"),
    ("ForeHead_L", "Leyebrow_M"),
    ("ForeHead_R", "Reyebrow_M"),
    ("Leyebrow_M", "Leye_Up"),
    ("Reyebrow_M", "Reye_Up"),
    ("Leye_Up", "Leye_Down"),
    ("Reye_Up", "Reye_Down"),
    ("Eyebrow_Center", "NoseTop"),
    ("NoseTop", "NoseHead"),
    ("Leye_Down", "NoseHead_L"),
    ("Reye_Down", "NoseHead_R"),
    ("Leye_Down", "Lcheek_Up"),
    ("Reye_Down", "Rcheek_Up"),
    ("Lcheek_Up", "Lcheek_Down"),
    ("Rcheek_Up", "Rcheek_Down"),
    ("NoseHead", "Mouth_Up"),
    ("NoseHead_L", "Mouth_UpL1"),
    ("NoseHead_R", "Mouth_UpR1"),
    ("Mouth_Up", "Mouth_Down"),
    ("Mouth_UpL1", "Mouth_DownL"),
    ("Mouth_UpR1", "Mouth_DownR"),
    ("Mouth_Down", "Chin"),
    ("Mouth_DownL", "Chin_L1"),
    ("Mouth_DownR", "Chin_R1"),
    ("Mouth_Lend", "Chin_L1"),
    ("Mouth_Rend", "Chin_R1"),
];

/// "a is farther from the midline than b" (same side).
const OUTSIDE: [(&str, &str); 12] = [
    ("Leye_Outside", "Leye_Inside"),
    ("Reye_Outside", "Reye_Inside"),
    ("Leyebrow_Outside", "Leyebrow_Inside"),
    ("Reyebrow_Outside", "Reyebrow_Inside"),
    ("Mouth_Lend", "Mouth_UpL1"),
    ("Mouth_Rend", "Mouth_UpR1"),
    ("Mouth_Lend", "Mouth_DownL"),
    ("Mouth_Rend", "Mouth_DownR"),
    ("Lcheek_Outside", "Lcheek_Up"),
    ("Rcheek_Outside", "Rcheek_Up"),
    ("Chin_L2", "Chin_L1"),
    ("Chin_R2", "Chin_R1"),
];

/// The face frame of a map: origin on the midline, unit axes (performer's left, up,
/// forward out of the face), and the face's width (widest left/right pair).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceFrame {
    pub origin: V3,
    pub left: V3,
    pub up: V3,
    pub forward: V3,
    pub width: f64,
}

impl FaceFrame {
    /// (lateral, up, forward) coordinates of `p`.
    pub fn local(&self, p: V3) -> V3 {
        let d = geom::sub(p, self.origin);
        [
            geom::dot(d, self.left),
            geom::dot(d, self.up),
            geom::dot(d, self.forward),
        ]
    }

    /// World → camera rotation for a front view (rows: right of the image = the
    /// performer's right... seen from the front, the performer's left is on the image's
    /// right; up; toward the viewer).
    pub fn view_rotation(&self) -> geom::M3 {
        [self.left, self.up, self.forward]
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { 0.0 } else { v[v.len() / 2] }
}

/// Builds the face frame from named points. Needs at least 3 left/right pairs and a
/// forehead/brow and a chin/lower-lip marker.
pub fn face_frame(points: &[(String, V3)]) -> Result<FaceFrame, String> {
    let get = |n: &str| points.iter().find(|(m, _)| m == n).map(|(_, p)| *p);
    let pairs: Vec<(V3, V3)> = PAIRS
        .iter()
        .filter_map(|(l, r)| Some((get(l)?, get(r)?)))
        .collect();
    if pairs.len() < 3 {
        return Err(format!(
            "only {} left/right marker pairs: cannot find the face's midline",
            pairs.len()
        ));
    }
    let lateral = pairs
        .iter()
        .fold([0.0; 3], |a, (l, r)| geom::add(a, geom::sub(*l, *r)));
    let left = geom::normalize(lateral);
    let of = |regions: &[Region]| -> Vec<V3> {
        points
            .iter()
            .filter(|(n, _)| classify(n).is_some_and(|(_, r)| regions.contains(&r)))
            .map(|(_, p)| *p)
            .collect()
    };
    let top = of(&[Region::Forehead, Region::Brow]);
    let bottom = of(&[Region::Chin, Region::LowerLip, Region::Jaw]);
    if top.is_empty() || bottom.is_empty() {
        return Err("needs forehead or brow markers and chin or lower-lip markers".into());
    }
    let up0 = geom::sub(geom::centroid(&top), geom::centroid(&bottom));
    let up = geom::normalize(geom::sub(up0, geom::scale(left, geom::dot(up0, left))));
    let forward = geom::cross(left, up);
    // Origin: the midline (median lateral coordinate of the pairs' midpoints), at the
    // centroid of the points otherwise.
    let c = geom::centroid(&points.iter().map(|(_, p)| *p).collect::<Vec<_>>());
    let mid = median(
        pairs
            .iter()
            .map(|(l, r)| geom::dot(geom::scale(geom::add(*l, *r), 0.5), left))
            .collect(),
    );
    let origin = geom::add(c, geom::scale(left, mid - geom::dot(c, left)));
    let width = pairs
        .iter()
        .map(|(l, r)| geom::dot(geom::sub(*l, *r), left))
        .fold(0.0, f64::max);
    Ok(FaceFrame {
        origin,
        left,
        up,
        forward,
        width,
    })
}

/// One disagreement between a marker's name and where it sits.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Flag {
    pub marker: String,
    pub message: String,
}

/// Checks every named point against its region's rules. `points` are on the target
/// (mesh space). Returns the frame used and the flags (empty: the map agrees with its
/// names). Distances in messages are printed in mm, assuming metres.
pub fn check(points: &[(String, V3)]) -> Result<(FaceFrame, Vec<Flag>), String> {
    let frame = face_frame(points)?;
    let local: Vec<(String, V3)> = points
        .iter()
        .map(|(n, p)| (n.clone(), frame.local(*p)))
        .collect();
    let get = |n: &str| local.iter().find(|(m, _)| m == n).map(|(_, p)| *p);
    let mm = |x: f64| x * 1e3;
    let mut flags = Vec::new();
    let mut flag = |marker: &str, message: String| {
        flags.push(Flag {
            marker: marker.to_string(),
            message,
        })
    };
    // A globally mirrored map shows as a nose behind the eyes.
    if let (Some(nose), eyes) = (
        get("NoseHead"),
        ["Leye_Inside", "Reye_Inside", "Leye_Outside", "Reye_Outside"]
            .iter()
            .filter_map(|n| get(n))
            .collect::<Vec<_>>(),
    ) && !eyes.is_empty()
        && nose[2] <= geom::centroid(&eyes)[2]
    {
        flag(
                "NoseHead",
                "the nose tip is behind the eyes in the map's own frame: left and right are swapped for the whole map (mirrored)".into(),
            );
    }
    let mid_tol = 0.08 * frame.width;
    for (name, q) in &local {
        let Some((side, region)) = classify(name) else {
            continue;
        };
        match side {
            Side::Left if q[0] <= 0.0 => flag(
                name,
                format!(
                    "a left-side {} marker on the right of the midline ({:.1} mm)",
                    region.as_str(),
                    mm(q[0])
                ),
            ),
            Side::Right if q[0] >= 0.0 => flag(
                name,
                format!(
                    "a right-side {} marker on the left of the midline (+{:.1} mm)",
                    region.as_str(),
                    mm(q[0])
                ),
            ),
            Side::Middle if q[0].abs() > mid_tol => flag(
                name,
                format!(
                    "a midline {} marker {:.1} mm off the midline (tolerance {:.1} mm)",
                    region.as_str(),
                    mm(q[0]),
                    mm(mid_tol)
                ),
            ),
            _ => {}
        }
    }
    // Lips against the line through the mouth corners.
    if let (Some(l), Some(r)) = (get("Mouth_Lend"), get("Mouth_Rend")) {
        let line_at = |x: f64| {
            let t = if (l[0] - r[0]).abs() > 0.0 {
                (x - r[0]) / (l[0] - r[0])
            } else {
                0.5
            };
            r[1] + t * (l[1] - r[1])
        };
        for (name, q) in &local {
            let h = q[1] - line_at(q[0]);
            match classify(name).map(|c| c.1) {
                Some(Region::UpperLip) if h <= 0.0 => flag(
                    name,
                    format!(
                        "an upper-lip marker {:.1} mm below the line through the mouth corners (on the lower lip?)",
                        mm(-h)
                    ),
                ),
                Some(Region::LowerLip) if h >= 0.0 => flag(
                    name,
                    format!(
                        "a lower-lip marker {:.1} mm above the line through the mouth corners (on the upper lip?)",
                        mm(h)
                    ),
                ),
                _ => {}
            }
        }
    }
    for (a, b) in ABOVE {
        if let (Some(pa), Some(pb)) = (get(a), get(b))
            && pa[1] <= pb[1]
        {
            flag(
                a,
                format!(
                    "should be above {b} but is {:.1} mm below it",
                    mm(pb[1] - pa[1])
                ),
            );
        }
    }
    for (a, b) in OUTSIDE {
        if let (Some(pa), Some(pb)) = (get(a), get(b))
            && pa[0].abs() <= pb[0].abs()
        {
            flag(
                a,
                format!(
                    "should be farther from the midline than {b} but is {:.1} mm nearer",
                    mm(pb[0].abs() - pa[0].abs())
                ),
            );
        }
    }
    Ok((frame, flags))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo_points() -> Vec<(String, V3)> {
        crate::tools::fixtures::MARKERS
            .iter()
            .map(|&(n, u, v)| (n.to_string(), crate::tools::fixtures::surface(u, v, 1.0)))
            .collect()
    }

    #[test]
    fn layout_covers_the_capture_names() {
        for (n, _, _) in crate::tools::fixtures::MARKERS {
            assert!(classify(n).is_some(), "{n}");
        }
    }

    #[test]
    fn demo_layout_passes_and_a_lip_swap_is_caught() {
        let pts = demo_points();
        let (frame, flags) = check(&pts).unwrap();
        assert!(flags.is_empty(), "{flags:?}");
        assert!(frame.left[0] > 0.99 && frame.up[1] > 0.99 && frame.forward[2] > 0.99);
        let mut swapped = pts.clone();
        let i = swapped.iter().position(|(n, _)| n == "Mouth_UpL1").unwrap();
        let j = swapped
            .iter()
            .position(|(n, _)| n == "Mouth_DownL")
            .unwrap();
        let (pi, pj) = (swapped[i].1, swapped[j].1);
        swapped[i].1 = pj;
        swapped[j].1 = pi;
        let (_, flags) = check(&swapped).unwrap();
        let who: Vec<&str> = flags.iter().map(|f| f.marker.as_str()).collect();
        assert!(
            who.contains(&"Mouth_UpL1") && who.contains(&"Mouth_DownL"),
            "{flags:?}"
        );
    }

    #[test]
    fn a_mirrored_map_is_caught() {
        let pts: Vec<(String, V3)> = demo_points()
            .into_iter()
            .map(|(n, p)| (n, [-p[0], p[1], p[2]]))
            .collect();
        let (_, flags) = check(&pts).unwrap();
        assert!(
            flags.iter().any(|f| f.message.contains("mirrored")),
            "{flags:?}"
        );
    }
}

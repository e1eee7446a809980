//! The project's own demo data, generated here so nothing third-party is committed:
//!
//! - `demo_head.glb`: a head-like closed-top surface (brow ridge, eye sockets, nose, lips,
//!   chin, cheeks) with a UV seam down the back of the head (split vertices) and a fan at
//!   the crown; open at the neck. Metres, +Y up, the face looks down +Z.
//! - `demo_head.markers.yaml`: the 41-marker map for it (the real capture's marker names).
//! - `demo_expressions.trc`: a synthetic 41-marker capture of the six basic expressions
//!   (anger, disgust, fear, happiness, sadness, surprise) by a performer whose face is 8%
//!   larger, in mm, with rigid head motion, sensor noise and a few dropped samples.
//!
//! Everything is deterministic: `facebake fixtures` rewrites the committed files byte for
//! byte (a test checks it).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use serde_json::json;

use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::export::{self, write};
use crate::io::mesh::buffer::{ARRAY_BUFFER, BufferWriter};

/// The 41 marker names of the real capture (shared/data/animface_mocap), in its order,
/// with their place on the demo face as (longitude u, latitude v) in radians.
/// Positive u is the performer's left (+X).
pub const MARKERS: [(&str, f64, f64); 41] = [
    ("ForeHead_M", 0.0, 0.45),
    ("ForeHead_L", 0.25, 0.42),
    ("ForeHead_R", -0.25, 0.42),
    ("Leyebrow_M", 0.30, 0.28),
    ("Leyebrow_Inside", 0.14, 0.27),
    ("Leyebrow_Outside", 0.46, 0.25),
    ("Eyebrow_Center", 0.0, 0.27),
    ("Reyebrow_M", -0.30, 0.28),
    ("Reyebrow_Inside", -0.14, 0.27),
    ("Reyebrow_Outside", -0.46, 0.25),
    ("NoseTop", 0.0, 0.16),
    ("NoseHead", 0.0, -0.05),
    ("NoseHead_L", 0.08, -0.08),
    ("NoseHead_R", -0.08, -0.08),
    ("Leye_Up", 0.30, 0.19),
    ("Leye_Down", 0.30, 0.11),
    ("Leye_Inside", 0.20, 0.15),
    ("Leye_Outside", 0.40, 0.15),
    ("Reye_Up", -0.30, 0.19),
    ("Reye_Down", -0.30, 0.11),
    ("Reye_Inside", -0.20, 0.15),
    ("Reye_Outside", -0.40, 0.15),
    ("Lcheek_Up", 0.34, 0.02),
    ("Lcheek_Down", 0.30, -0.14),
    ("Lcheek_Outside", 0.50, -0.04),
    ("Rcheek_Up", -0.34, 0.02),
    ("Rcheek_Down", -0.30, -0.14),
    ("Rcheek_Outside", -0.50, -0.04),
    ("Mouth_Up", 0.0, -0.21),
    ("Mouth_Down", 0.0, -0.30),
    ("Mouth_UpL1", 0.09, -0.215),
    ("Mouth_Lend", 0.19, -0.255),
    ("Mouth_UpR1", -0.09, -0.215),
    ("Mouth_Rend", -0.19, -0.255),
    ("Mouth_DownL", 0.10, -0.295),
    ("Mouth_DownR", -0.10, -0.295),
    ("Chin", 0.0, -0.42),
    ("Chin_R1", -0.12, -0.40),
    ("Chin_R2", -0.24, -0.36),
    ("Chin_L1", 0.12, -0.40),
    ("Chin_L2", 0.24, -0.36),
];

/// Markers that move only with the skull in the synthetic capture.
pub const STABLE_MARKERS: [&str; 4] = ["ForeHead_M", "ForeHead_L", "ForeHead_R", "NoseTop"];

/// The six basic expressions, in the order they are performed.
pub const EXPRESSIONS: [&str; 6] = [
    "anger",
    "disgust",
    "fear",
    "happiness",
    "sadness",
    "surprise",
];

/// Head semi-axes, metres: half width, half height, half depth.
const AXES: V3 = [0.085, 0.115, 0.095];
/// Latitude range of the surface, radians: neck opening to just below the crown.
const V_LO: f64 = -0.75;
const V_HI: f64 = 1.45;

fn bump(du: f64, dv: f64, su: f64, sv: f64) -> f64 {
    (-((du / su).powi(2) + (dv / sv).powi(2))).exp()
}

/// Radial relief of the face at (u, v): 0 away from the face.
pub fn relief(u: f64, v: f64) -> f64 {
    let mut r = 0.0;
    // nose: bridge to tip, and its wings
    r += 0.20 * bump(u, v + 0.01, 0.065, 0.13) + 0.05 * bump(u, v + 0.05, 0.05, 0.04);
    r += 0.04 * (bump(u - 0.08, v + 0.07, 0.04, 0.035) + bump(u + 0.08, v + 0.07, 0.04, 0.035));
    // eye sockets
    r -= 0.07 * (bump(u - 0.30, v - 0.15, 0.10, 0.055) + bump(u + 0.30, v - 0.15, 0.10, 0.055));
    // brow ridge
    r += 0.045 * (-((v - 0.27) / 0.05).powi(2)).exp() * (-(u / 0.5).powi(2)).exp();
    // lips: upper, lower, and the line between them
    r += 0.04 * bump(u, v + 0.215, 0.19, 0.03) + 0.04 * bump(u, v + 0.29, 0.17, 0.032);
    r -= 0.02 * bump(u, v + 0.252, 0.2, 0.014);
    // chin and cheeks
    r += 0.05 * bump(u, v + 0.42, 0.17, 0.07);
    r += 0.03 * (bump(u - 0.38, v + 0.03, 0.15, 0.12) + bump(u + 0.38, v + 0.03, 0.15, 0.12));
    r
}

/// A point of the demo head surface, metres (`scale` 1 for the target).
pub fn surface(u: f64, v: f64, scale: f64) -> V3 {
    let r = (1.0 + relief(u, v)) * scale;
    [
        AXES[0] * r * v.cos() * u.sin(),
        AXES[1] * r * v.sin(),
        AXES[2] * r * v.cos() * u.cos(),
    ]
}

/// The demo head as glTF vertex data: positions, uvs, triangles (render vertices).
pub struct HeadMesh {
    pub positions: Vec<V3>,
    pub uvs: Vec<[f64; 2]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Vertices of [`head_mesh`]`(nu, nv)`: `nv` rows of `nu + 1` (the seam column repeated)
/// and one crown pole per fan triangle.
pub fn head_vertices(nu: usize, nv: usize) -> usize {
    nv * (nu + 1) + nu
}

/// `nu` columns around the head, `nv` rows from neck to crown.
pub fn head_mesh(nu: usize, nv: usize) -> HeadMesh {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    // nu + 1 columns: the last repeats the first with u = 1 (the UV seam, at the back).
    for j in 0..nv {
        let v = V_LO + (V_HI - V_LO) * j as f64 / (nv - 1) as f64;
        for i in 0..=nu {
            let t = i as f64 / nu as f64;
            let u = -PI + 2.0 * PI * t;
            // The seam copy repeats the first column's position bit for bit, as exporters
            // write split vertices (surface(±π) differ in x by ±1e-17, which f32 keeps).
            let p = if i == nu {
                positions[positions.len() - nu]
            } else {
                surface(u, v, 1.0)
            };
            positions.push(p);
            uvs.push([t, 1.0 - (v - V_LO) / (V_HI - V_LO) * 0.95]);
        }
    }
    let row = nu + 1;
    let mut triangles = Vec::new();
    for j in 0..nv - 1 {
        for i in 0..nu {
            let a = (j * row + i) as u32;
            let b = a + 1;
            let c = a + row as u32 + 1;
            let d = a + row as u32;
            if (i + j) % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    // Crown: one pole vertex per fan triangle (each with its own uv), as exporters write it.
    let top = (nv - 1) * row;
    let pole = [0.0, AXES[1], 0.0];
    for i in 0..nu {
        let p = positions.len() as u32;
        positions.push(pole);
        uvs.push([(i as f64 + 0.5) / nu as f64, 0.0]);
        triangles.push([(top + i) as u32, (top + i + 1) as u32, p]);
    }
    HeadMesh {
        positions,
        uvs,
        triangles,
    }
}

/// Demo head resolution.
pub const HEAD_NU: usize = 80;
pub const HEAD_NV: usize = 60;

/// The demo head as a glTF document (one node `Head`, one mesh `Head`, a skin material).
pub fn head_document(nu: usize, nv: usize) -> export::Document {
    let head = head_mesh(nu, nv);
    let (welded, map) = crate::io::mesh::weld_exact(&head.positions);
    let tris: Vec<[u32; 3]> = head
        .triangles
        .iter()
        .map(|t| t.map(|i| map[i as usize]))
        .collect();
    let wn = crate::io::mesh::vertex_normals(&welded, &tris);
    let normals: Vec<[f32; 3]> = map
        .iter()
        .map(|&w| wn[w as usize].map(|x| x as f32))
        .collect();
    let positions: Vec<[f32; 3]> = head.positions.iter().map(|p| p.map(|x| x as f32)).collect();
    let uvs: Vec<[f32; 2]> = head.uvs.iter().map(|t| t.map(|x| x as f32)).collect();
    let indices: Vec<u32> = head.triangles.iter().flatten().copied().collect();
    let mut json = json!({
        "asset": { "version": "2.0", "generator": "facebake fixtures" },
        "scene": 0,
        "scenes": [{ "name": "demo", "nodes": [0] }],
        "nodes": [{ "name": "Head", "mesh": 0, "extras": { "note": "facebake demo head: passes through a bake unchanged" } }],
        "materials": [{ "name": "skin", "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.62, 0.53, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.6 } }],
        "buffers": [{ "byteLength": 0 }],
    });
    let mut bin = crate::io::mesh::buffer::Bin::new();
    let mut w = BufferWriter {
        json: &mut json,
        bin: &mut bin,
    };
    let pos = w.push_vec3(&positions, Some(ARRAY_BUFFER));
    let nrm = w.push_vec3(&normals, Some(ARRAY_BUFFER));
    let uv = w.push_vec2(&uvs, Some(ARRAY_BUFFER));
    let ind = w.push_indices(&indices, positions.len());
    json["meshes"] = json!([{
        "name": "Head",
        "primitives": [{ "attributes": { "POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv }, "indices": ind, "material": 0, "mode": 4 }],
    }]);
    json["buffers"][0]["byteLength"] = json!(bin.len());
    export::Document {
        json,
        bin,
        quantization: None,
    }
}

/// The demo head with a TANGENT attribute (for tangent deltas): per vertex, the UV
/// tangent (∂position/∂u, accumulated over the vertex's triangles, Lengyel's method)
/// made orthogonal to its normal, w = +1 or -1 for the handedness of (T, N × T, ∂/∂v).
/// Where the UVs give no direction (the crown's poles), any unit vector orthogonal
/// to the normal.
pub fn head_document_with_tangents(nu: usize, nv: usize) -> export::Document {
    let mut doc = head_document(nu, nv);
    let head = head_mesh(nu, nv);
    let attr = |doc: &export::Document, key: &str| -> Vec<[f64; 3]> {
        let a = &doc.json["accessors"][doc.json["meshes"][0]["primitives"][0]["attributes"][key]
            .as_u64()
            .expect("attribute") as usize];
        let off = doc.json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize]["byteOffset"]
            .as_u64()
            .unwrap_or(0) as usize;
        let bin = doc.bin.contiguous();
        (0..a["count"].as_u64().unwrap() as usize)
            .map(|i| {
                [0, 1, 2].map(|c| {
                    let at = off + 12 * i + 4 * c;
                    f32::from_le_bytes(bin[at..at + 4].try_into().unwrap()) as f64
                })
            })
            .collect()
    };
    let normals = attr(&doc, "NORMAL");
    let n = head.positions.len();
    let (mut tu, mut tv) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    for t in &head.triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let (e1, e2) = (
            geom::sub(head.positions[b], head.positions[a]),
            geom::sub(head.positions[c], head.positions[a]),
        );
        let (du1, dv1) = (
            head.uvs[b][0] - head.uvs[a][0],
            head.uvs[b][1] - head.uvs[a][1],
        );
        let (du2, dv2) = (
            head.uvs[c][0] - head.uvs[a][0],
            head.uvs[c][1] - head.uvs[a][1],
        );
        let det = du1 * dv2 - du2 * dv1;
        if det.abs() < 1e-20 {
            continue;
        }
        let su = geom::scale(
            geom::sub(geom::scale(e1, dv2), geom::scale(e2, dv1)),
            1.0 / det,
        );
        let sv = geom::scale(
            geom::sub(geom::scale(e2, du1), geom::scale(e1, du2)),
            1.0 / det,
        );
        for v in [a, b, c] {
            tu[v] = geom::add(tu[v], su);
            tv[v] = geom::add(tv[v], sv);
        }
    }
    let tangents: Vec<[f32; 4]> = (0..n)
        .map(|i| {
            let nn = normals[i];
            let ortho = |d: [f64; 3]| geom::sub(d, geom::scale(nn, geom::dot(nn, d)));
            let mut t = ortho(tu[i]);
            if geom::norm(t) < 1e-9 {
                let pick = if nn[0].abs() < 0.9 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 1.0, 0.0]
                };
                t = ortho(pick);
            }
            let t = geom::normalize(t);
            let w = if geom::dot(geom::cross(nn, t), tv[i]) < 0.0 {
                -1.0
            } else {
                1.0
            };
            [t[0] as f32, t[1] as f32, t[2] as f32, w]
        })
        .collect();
    let mut w = BufferWriter {
        json: &mut doc.json,
        bin: &mut doc.bin,
    };
    let acc = w.push_output(&tangents);
    let view = w.json["accessors"][acc]["bufferView"].as_u64().unwrap() as usize;
    w.json["bufferViews"][view]["target"] = json!(ARRAY_BUFFER);
    doc.json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = json!(acc);
    doc.json["buffers"][0]["byteLength"] = json!(doc.bin.len());
    doc
}

/// Marker map YAML for the demo head: the forehead and nose-bridge markers on their
/// nearest vertex, every other marker as a surface point (projected by the tool).
pub fn marker_map_yaml(nu: usize, nv: usize) -> String {
    let head = head_mesh(nu, nv);
    let mut s = String::from(
        "# Marker map for fixtures/demo_head.glb, written by `facebake fixtures`.\n\
         # Marker name -> place on the target: `vertex` (index of the glTF primitive's vertex)\n\
         # or `point` (mesh-space metres; the baker projects it onto the nearest surface point).\n\
         markers:\n",
    );
    for (name, u, v) in MARKERS {
        let p = surface(u, v, 1.0);
        if STABLE_MARKERS.contains(&name) {
            let nearest = geom::nearest_point(&head.positions, p).expect("mesh has vertices");
            s += &format!("  {name}: {{ vertex: {nearest} }}\n");
        } else {
            s += &format!(
                "  {name}: {{ point: [{:.6}, {:.6}, {:.6}] }}\n",
                p[0], p[1], p[2]
            );
        }
    }
    s
}

/// Face-local displacement of a marker at the apex of an expression, mm.
/// Axes: +x the performer's left, +y up, +z out of the face.
/// `u` is the marker's longitude: its sign says the side of the face.
pub fn expression_displacement(expression: &str, marker: &str, u: f64) -> V3 {
    let side = if u > 0.0 {
        1.0
    } else if u < 0.0 {
        -1.0
    } else {
        0.0
    };
    let m = marker;
    let brow_inner = m.ends_with("eyebrow_Inside");
    let brow = m.contains("eyebrow") || m == "Eyebrow_Center";
    let eye_up = m.ends_with("eye_Up");
    let eye_down = m.ends_with("eye_Down");
    let corner = m == "Mouth_Lend" || m == "Mouth_Rend";
    let upper_lip = m == "Mouth_Up" || m.starts_with("Mouth_Up");
    let lower_lip = m == "Mouth_Down" || m.starts_with("Mouth_Down");
    let chin = m.starts_with("Chin");
    let cheek = m.contains("cheek");
    let nose_wing = m == "NoseHead_L" || m == "NoseHead_R";
    match expression {
        "happiness" => {
            if corner {
                [5.0 * side, 6.0, -2.0]
            } else if upper_lip && m != "Mouth_Up" {
                [2.0 * side, 2.5, -0.5]
            } else if lower_lip {
                [2.0 * side, 1.0, -0.5]
            } else if cheek {
                [1.0 * side, 4.0, 1.5]
            } else if eye_down {
                [0.0, 1.5, 0.5]
            } else if chin {
                [0.0, 1.0, 0.0]
            } else {
                [0.0; 3]
            }
        }
        "sadness" => {
            if brow_inner {
                [-side, 4.0, 0.5]
            } else if m == "Eyebrow_Center" {
                [0.0, 2.0, 0.0]
            } else if corner {
                [0.5 * side, -4.0, -0.5]
            } else if m == "Mouth_Down" || m.starts_with("Mouth_Down") {
                [0.0, -0.5, 1.5]
            } else if chin {
                [0.0, 2.0, 2.0]
            } else if eye_up {
                [0.0, -0.8, 0.0]
            } else {
                [0.0; 3]
            }
        }
        "surprise" => {
            if brow {
                [
                    0.0,
                    if brow_inner || m == "Eyebrow_Center" {
                        7.0
                    } else {
                        6.0
                    },
                    0.5,
                ]
            } else if eye_up {
                [0.0, 2.0, 0.5]
            } else if m == "Mouth_Down" {
                [0.0, -12.0, -2.0]
            } else if lower_lip {
                [0.0, -11.0, -2.0]
            } else if m == "Chin" {
                [0.0, -14.0, -4.0]
            } else if chin {
                [0.0, if m.ends_with('1') { -12.0 } else { -8.0 }, -3.0]
            } else if corner {
                [-2.0 * side, -5.0, -1.0]
            } else if upper_lip {
                [0.0, 0.5, 0.5]
            } else {
                [0.0; 3]
            }
        }
        "anger" => {
            if brow_inner {
                [-3.0 * side, -4.0, 1.0]
            } else if m == "Eyebrow_Center" {
                [0.0, -3.0, 1.0]
            } else if brow {
                [-side, -2.0, 0.5]
            } else if eye_up || eye_down {
                [0.0, 1.0, 0.0]
            } else if upper_lip {
                [-0.5 * side, -1.0, 0.0]
            } else if lower_lip {
                [-0.5 * side, 1.5, 0.5]
            } else if corner {
                [-2.0 * side, 0.0, 0.0]
            } else if nose_wing {
                [0.5 * side, 1.0, 0.0]
            } else {
                [0.0; 3]
            }
        }
        "disgust" => {
            if nose_wing {
                [0.5 * side, 3.0, 0.5]
            } else if m == "Mouth_Up" {
                [0.0, 4.0, 0.5]
            } else if upper_lip {
                [0.5 * side, 4.5, 0.5]
            } else if lower_lip {
                [0.0, 1.0, 1.5]
            } else if corner {
                [-0.5 * side, 1.0, 0.0]
            } else if brow_inner {
                [-1.5 * side, -2.0, 0.5]
            } else if cheek && m.ends_with("_Up") {
                [0.0, 2.0, 0.5]
            } else if eye_down {
                [0.0, 1.0, 0.0]
            } else {
                [0.0; 3]
            }
        }
        "fear" => {
            if brow_inner {
                [-2.0 * side, 4.0, 0.5]
            } else if brow {
                [0.0, 3.5, 0.5]
            } else if eye_up {
                [0.0, 2.5, 0.5]
            } else if corner {
                [5.0 * side, -2.0, -1.5]
            } else if lower_lip {
                [1.5 * side, -4.0, -0.5]
            } else if chin {
                [0.0, -4.0, -1.0]
            } else if upper_lip {
                [1.0 * side, -0.5, 0.0]
            } else {
                [0.0; 3]
            }
        }
        _ => [0.0; 3],
    }
}

/// Rows of the synthetic capture: 30 neutral frames, then per expression 20 frames of
/// onset, 20 at the apex, 20 of offset and 10 of rest.
pub const NEUTRAL_FRAMES: usize = 30;
pub const FRAMES_PER_EXPRESSION: usize = 70;
/// Frames in the synthetic capture: the neutral, then every expression.
pub const CAPTURE_FRAMES: usize = NEUTRAL_FRAMES + EXPRESSIONS.len() * FRAMES_PER_EXPRESSION;
pub const CAPTURE_RATE_HZ: f64 = 60.0;

/// First and last row (inclusive) of expression `k`.
pub fn expression_frames(k: usize) -> (usize, usize) {
    let a = NEUTRAL_FRAMES + k * FRAMES_PER_EXPRESSION;
    (a, a + FRAMES_PER_EXPRESSION - 1)
}

/// Envelope of an expression at frame `i` of its 70 (0 at rest, 1 at the apex).
fn envelope(i: usize) -> f64 {
    let s = |x: f64| x * x * (3.0 - 2.0 * x); // smoothstep
    match i {
        0..20 => s(i as f64 / 20.0),
        20..40 => 1.0,
        40..60 => s(1.0 - (i - 40) as f64 / 20.0),
        _ => 0.0,
    }
}

/// A tiny deterministic generator (SplitMix64), for noise.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Samples dropped from the capture (marker, first row, count): interior gaps only.
pub const DROPPED: [(&str, usize, usize); 3] = [
    ("Lcheek_Outside", 100, 4),
    ("Mouth_DownR", 250, 2),
    ("Chin_L2", 400, 3),
];

/// Performer's face scale relative to the demo head.
pub const PERFORMER_SCALE: f64 = 1.08;

/// The performer's rigid head pose at capture frame `f`: rotation and sway (mm, capture
/// axes) applied to the face-local marker positions (mm), before `CAPTURE_ORIGIN_MM`.
pub fn head_pose(f: usize) -> (geom::M3, V3) {
    let t = f as f64 / CAPTURE_RATE_HZ;
    // Rigid head motion: yaw, pitch and roll of a few degrees and a sway of ~1 cm.
    let (yaw, pitch, roll) = (
        (6.0 * (2.0 * PI * t / 5.0).sin()).to_radians(),
        (4.0 * (2.0 * PI * t / 3.3 + 1.0).sin()).to_radians(),
        (2.0 * (2.0 * PI * t / 4.1).sin()).to_radians(),
    );
    let ry = [
        [yaw.cos(), 0.0, yaw.sin()],
        [0.0, 1.0, 0.0],
        [-yaw.sin(), 0.0, yaw.cos()],
    ];
    let rx = [
        [1.0, 0.0, 0.0],
        [0.0, pitch.cos(), -pitch.sin()],
        [0.0, pitch.sin(), pitch.cos()],
    ];
    let rz = [
        [roll.cos(), -roll.sin(), 0.0],
        [roll.sin(), roll.cos(), 0.0],
        [0.0, 0.0, 1.0],
    ];
    let rot = geom::mat_mul(&ry, &geom::mat_mul(&rx, &rz));
    let sway = [
        8.0 * (2.0 * PI * t / 6.0).sin(),
        3.0 * (2.0 * PI * t / 2.7).sin(),
        5.0 * (2.0 * PI * t / 4.4).sin(),
    ];
    (rot, sway)
}

/// Where the performer's head sits in the capture volume, mm (added after `head_pose`).
pub const CAPTURE_ORIGIN_MM: V3 = [120.0, 1650.0, 40.0];

/// Synthetic capture: positions (#T × 41, mm, Y up) and presence.
pub fn capture() -> (Vec<Vec<V3>>, Vec<Vec<bool>>) {
    let frames = CAPTURE_FRAMES;
    let mut rng = Rng(2016);
    let mut pos = Vec::with_capacity(frames);
    let mut present = Vec::with_capacity(frames);
    for f in 0..frames {
        let (rot, sway) = head_pose(f);
        let (expr, i) = if f < NEUTRAL_FRAMES {
            (None, 0)
        } else {
            (
                Some((f - NEUTRAL_FRAMES) / FRAMES_PER_EXPRESSION),
                (f - NEUTRAL_FRAMES) % FRAMES_PER_EXPRESSION,
            )
        };
        let mut row = Vec::with_capacity(41);
        let mut ok = Vec::with_capacity(41);
        for (name, u, v) in MARKERS {
            let rest = geom::scale(surface(u, v, PERFORMER_SCALE), 1e3);
            let d = match expr {
                Some(k) => geom::scale(
                    expression_displacement(EXPRESSIONS[k], name, u),
                    envelope(i) * PERFORMER_SCALE,
                ),
                None => [0.0; 3],
            };
            let noise = [
                rng.next_f64() - 0.5,
                rng.next_f64() - 0.5,
                rng.next_f64() - 0.5,
            ];
            let local = geom::add(geom::add(rest, d), geom::scale(noise, 0.1));
            let p = geom::add(
                geom::add(geom::mat_vec(&rot, local), sway),
                CAPTURE_ORIGIN_MM,
            );
            row.push(p);
            ok.push(
                !DROPPED
                    .iter()
                    .any(|&(m, a, n)| m == name && f >= a && f < a + n),
            );
        }
        pos.push(row);
        present.push(ok);
    }
    (pos, present)
}

/// The synthetic capture as TRC text (tab separated, mm, empty cells where dropped).
pub fn capture_trc() -> String {
    capture_trc_frames(CAPTURE_FRAMES)
}

/// The synthetic capture as a TRC of `frames` rows: row f is capture frame f mod its
/// length (the take played again and again), with its own frame number and time.
pub fn capture_trc_frames(frames: usize) -> String {
    let (pos, present) = capture();
    let take = pos.len();
    let mut s = String::new();
    s += "PathFileType\t4\t(X/Y/Z)\tdemo_expressions.trc\n";
    s += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
    s += &format!(
        "{r}\t{r}\t{frames}\t41\tmm\t{r}\t1\t{frames}\n",
        r = CAPTURE_RATE_HZ as u32
    );
    s += "Frame#\tTime";
    for (name, _, _) in MARKERS {
        s += &format!("\t{name}\t\t");
    }
    s += "\n\t";
    for k in 1..=41 {
        s += &format!("\tX{k}\tY{k}\tZ{k}");
    }
    s += "\n\n";
    for f in 0..frames {
        s += &format!("{}\t{:.6}", f + 1, f as f64 / CAPTURE_RATE_HZ);
        for (k, p) in pos[f % take].iter().enumerate() {
            if present[f % take][k] {
                s += &format!("\t{:.6}\t{:.6}\t{:.6}", p[0], p[1], p[2]);
            } else {
                s += "\t\t\t";
            }
        }
        s += "\n";
    }
    s
}

/// Writes every fixture into `dir`; returns the paths written.
pub fn write_all(dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let head = dir.join("demo_head.glb");
    write::write_glb(&head, &head_document(HEAD_NU, HEAD_NV)).map_err(|e| Error::io(&head, e))?;
    let map = dir.join("demo_head.markers.yaml");
    write::write_atomic(&map, marker_map_yaml(HEAD_NU, HEAD_NV).as_bytes())
        .map_err(|e| Error::io(&map, e))?;
    let trc = dir.join("demo_expressions.trc");
    write::write_atomic(&trc, capture_trc().as_bytes()).map_err(|e| Error::io(&trc, e))?;
    Ok(vec![head, map, trc])
}

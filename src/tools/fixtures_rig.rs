//! A generated production-style rig: the demo head split into several primitives and
//! two meshes, with every defect class a real asset has, for the tests of per-primitive
//! roles and mesh repair.
//!
//! Nodes: `Rig` (root) → `Head` (mesh `Head`) → `Eyes` (mesh `Eyes`, translated).
//! Mesh `Head` primitives: 0 `skin` (the face: mouth hole, two eye holes, a floating
//! piece, a zero-area sliver, a repeated-index triangle, an unreferenced vertex), 1
//! `scalp` (the rest of the head, sharing the face's border by position; a non-manifold
//! fin at the back), 2 `teeth_upper`, 3 `teeth_lower`, 4 `tongue`, 5 `lashes`. Mesh
//! `Eyes`: 0 `eye` (two eyeballs). Every primitive has NORMAL; skin and scalp TEXCOORD_0.
//!
//! With `transformed`, `Rig` and `Head` get rotations, uniform scales and translations,
//! and the vertex data is stored through their inverse, so the rig stands in the scene
//! exactly where the untransformed one does (up to f32 rounding).

use std::f64::consts::PI;

use serde_json::{Value, json};

use crate::core::geom::{self, V3};
use crate::export::{self};
use crate::io::mesh::buffer::{ARRAY_BUFFER, BufferWriter};
use crate::io::mesh::transform::{self, Affine};
use crate::tools::fixtures::{self, HEAD_NU, HEAD_NV};

/// Material names, in primitive order of mesh `Head`, then mesh `Eyes`.
pub const HEAD_MATERIALS: [&str; 6] = [
    "skin",
    "scalp",
    "teeth_upper",
    "teeth_lower",
    "tongue",
    "lashes",
];
pub const EYE_MATERIAL: &str = "eye";
/// The iris of [`rig_document_with_eyes`]'s eyes.
pub const IRIS_MATERIAL: &str = "iris";

/// Defects built into the `skin` and `scalp` primitives (what the mesh check must find).
pub const UNREFERENCED_VERTICES: usize = 1;
pub const REPEATED_INDEX_TRIANGLES: usize = 1;
pub const ZERO_AREA_TRIANGLES: usize = 1;
/// The sliver's extra vertex lies on no usable triangle.
pub const LOOSE_VERTICES: usize = 1;
pub const NON_MANIFOLD_EDGES: usize = 1;
/// Neck opening, mouth, two eyes, the fin's border, the floating piece's border.
pub const BOUNDARY_LOOPS: usize = 6;
/// The head and the floating piece.
pub const PIECES: usize = 2;

/// Local transforms of `Rig`, `Head` and `Eyes` (node TRS JSON).
fn node_trs(transformed: bool) -> [Value; 3] {
    let eyes = json!({ "translation": [0.0, 0.01, 0.02] });
    if !transformed {
        return [json!({}), json!({}), eyes];
    }
    let axis = geom::normalize([1.0, 2.0, 3.0]);
    let a = 40f64.to_radians() / 2.0;
    let q1 = [
        axis[0] * a.sin(),
        axis[1] * a.sin(),
        axis[2] * a.sin(),
        a.cos(),
    ];
    let b = 90f64.to_radians() / 2.0;
    let q2 = [0.0, b.sin(), 0.0, b.cos()];
    [
        json!({ "translation": [0.3, 1.2, -0.5], "rotation": q1, "scale": [2.5, 2.5, 2.5] }),
        json!({ "translation": [0.0, 0.05, 0.0], "rotation": q2, "scale": [0.8, 0.8, 0.8] }),
        eyes,
    ]
}

/// One primitive's data in scene space.
struct Prim {
    positions: Vec<V3>,
    uvs: Option<Vec<[f64; 2]>>,
    triangles: Vec<[u32; 3]>,
}

impl Prim {
    fn new() -> Self {
        Prim {
            positions: Vec::new(),
            uvs: None,
            triangles: Vec::new(),
        }
    }

    /// A band of quads between `rows` (each a polyline of the same length).
    fn band(&mut self, rows: &[Vec<V3>]) {
        let base = self.positions.len() as u32;
        let w = rows[0].len() as u32;
        for r in rows {
            self.positions.extend(r);
        }
        for j in 0..rows.len() as u32 - 1 {
            for i in 0..w - 1 {
                let a = base + j * w + i;
                self.triangles.push([a, a + 1, a + w + 1]);
                self.triangles.push([a, a + w + 1, a + w]);
            }
        }
    }

    /// A UV sphere.
    fn sphere(&mut self, c: V3, r: f64, n: usize) {
        let rows: Vec<Vec<V3>> = (0..=n)
            .map(|j| {
                let th = PI * j as f64 / n as f64;
                (0..=2 * n)
                    .map(|i| {
                        let ph = PI * i as f64 / n as f64;
                        [
                            c[0] + r * th.sin() * ph.sin(),
                            c[1] + r * th.cos(),
                            c[2] + r * th.sin() * ph.cos(),
                        ]
                    })
                    .collect()
            })
            .collect();
        self.band(&rows);
    }
}

/// Points of the head surface at latitude `v` over longitudes `us`, radius factor `s`.
fn arc(us: impl Iterator<Item = f64>, v: f64, s: f64) -> Vec<V3> {
    us.map(|u| fixtures::surface(u, v, s)).collect()
}

fn lin(a: f64, b: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..=n).map(move |k| a + (b - a) * k as f64 / n as f64)
}

/// The rig's primitives in scene space: mesh `Head`'s six, then the eyeballs.
fn scene_prims() -> (Vec<Prim>, Prim) {
    let head = fixtures::head_mesh(HEAD_NU, HEAD_NV);
    let row = HEAD_NU + 1;
    // Each grid triangle's (u, v) centre decides where it goes.
    let uv_of = |i: u32| -> (f64, f64) {
        let i = i as usize;
        if i >= HEAD_NV * row {
            return (0.0, 1.45);
        }
        let (col, r) = (i % row, i / row);
        (
            -PI + 2.0 * PI * col as f64 / HEAD_NU as f64,
            -0.75 + 2.2 * r as f64 / (HEAD_NV - 1) as f64,
        )
    };
    let mut skin_tris = Vec::new();
    let mut scalp_tris = Vec::new();
    for t in &head.triangles {
        let (mut uc, mut vc) = (0.0, 0.0);
        for &i in t {
            let (u, v) = uv_of(i);
            uc += u / 3.0;
            vc += v / 3.0;
        }
        let mouth = uc.abs() < 0.16 && (vc + 0.255).abs() < 0.02;
        let eye = ((uc.abs() - 0.30).abs() < 0.06) && (vc - 0.15).abs() < 0.02;
        if mouth || eye {
            continue;
        }
        if uc.abs() < PI / 2.0 && t.iter().all(|&i| (i as usize) < HEAD_NV * row) {
            skin_tris.push(*t);
        } else {
            scalp_tris.push(*t);
        }
    }
    // Compact a triangle subset of the head into its own primitive.
    let take = |tris: &[[u32; 3]]| -> Prim {
        let mut map = vec![u32::MAX; head.positions.len()];
        let mut p = Prim::new();
        let mut uvs = Vec::new();
        for t in tris {
            let nt = t.map(|i| {
                if map[i as usize] == u32::MAX {
                    map[i as usize] = p.positions.len() as u32;
                    p.positions.push(head.positions[i as usize]);
                    uvs.push(head.uvs[i as usize]);
                }
                map[i as usize]
            });
            p.triangles.push(nt);
        }
        p.uvs = Some(uvs);
        p
    };
    let mut skin = take(&skin_tris);
    let mut scalp = take(&scalp_tris);

    // Skin defects. A zero-area sliver: two neighbours and their midpoint (a loose vertex).
    let [a, b, _] = skin.triangles[skin.triangles.len() / 2];
    let mid = geom::scale(
        geom::add(skin.positions[a as usize], skin.positions[b as usize]),
        0.5,
    );
    let m = skin.positions.len() as u32;
    skin.positions.push(mid);
    skin.triangles.push([a, b, m]);
    // A repeated-index triangle.
    skin.triangles.push([a, a, b]);
    // An unreferenced vertex.
    skin.positions.push([0.5, 0.5, 0.5]);
    // A floating piece (no marker on it): a small quad 3 mm off the cheek.
    let c = fixtures::surface(0.55, 0.0, 1.0);
    let n = geom::normalize(c);
    let off = |du: f64, dv: f64| {
        geom::add(
            geom::add(c, geom::scale(n, 0.003)),
            [du * 0.004, dv * 0.004, 0.0],
        )
    };
    let rows = vec![
        vec![off(0.0, 0.0), off(1.0, 0.0)],
        vec![off(0.0, 1.0), off(1.0, 1.0)],
    ];
    skin.band(&rows);
    let uv_count = skin.positions.len();
    if let Some(uv) = skin.uvs.as_mut() {
        uv.resize(uv_count, [0.0, 0.0]);
    }

    // Scalp defect: a fin on an edge at the back of the head (4 triangles on one edge).
    let [a, b, _] = scalp.triangles[scalp.triangles.len() / 3];
    let (pa, pb) = (scalp.positions[a as usize], scalp.positions[b as usize]);
    let mid = geom::scale(geom::add(pa, pb), 0.5);
    let out = geom::normalize(mid);
    let side = geom::normalize(geom::cross(out, geom::sub(pb, pa)));
    let f1 = geom::add(mid, geom::scale(out, 0.01));
    let f2 = geom::add(mid, geom::scale(geom::add(out, side), 0.007));
    let k = scalp.positions.len() as u32;
    scalp.positions.extend([f1, f2]);
    scalp.triangles.push([a, b, k]);
    scalp.triangles.push([b, a, k + 1]);
    let uv_count = scalp.positions.len();
    if let Some(uv) = scalp.uvs.as_mut() {
        uv.resize(uv_count, [0.5, 0.5]);
    }

    // Teeth, tongue: bands inside the mouth. Lashes: bands over the eye holes.
    let mut upper = Prim::new();
    upper.band(&[
        arc(lin(-0.2, 0.2, 12), -0.235, 0.92),
        arc(lin(-0.2, 0.2, 12), -0.25, 0.92),
    ]);
    let mut lower = Prim::new();
    lower.band(&[
        arc(lin(-0.2, 0.2, 12), -0.262, 0.92),
        arc(lin(-0.2, 0.2, 12), -0.28, 0.92),
    ]);
    let mut tongue = Prim::new();
    tongue.band(&[
        arc(lin(-0.12, 0.12, 8), -0.255, 0.85),
        arc(lin(-0.12, 0.12, 8), -0.275, 0.83),
        arc(lin(-0.12, 0.12, 8), -0.29, 0.85),
    ]);
    let mut lashes = Prim::new();
    for s in [-1.0, 1.0] {
        lashes.band(&[
            arc(lin(s * 0.24, s * 0.36, 6), 0.17, 1.0),
            arc(lin(s * 0.24, s * 0.36, 6), 0.18, 1.03),
        ]);
    }
    let mut eyes = Prim::new();
    for s in [-1.0, 1.0] {
        let c = fixtures::surface(s * 0.30, 0.15, 0.9);
        eyes.sphere(c, 0.011, 8);
    }
    // `band` winds a sphere inward (see `eye_prims`): outward, it faces the camera.
    for t in &mut eyes.triangles {
        t.swap(1, 2);
    }
    (vec![skin, scalp, upper, lower, tongue, lashes], eyes)
}

/// Writes one primitive (positions through `to_local`) and returns its JSON.
fn push_prim(w: &mut BufferWriter, p: &Prim, to_local: &Affine, material: usize) -> Value {
    let local: Vec<V3> = p.positions.iter().map(|&x| to_local.apply(x)).collect();
    let normals = crate::io::mesh::vertex_normals(&local, &p.triangles);
    let pos: Vec<[f32; 3]> = local.iter().map(|x| x.map(|c| c as f32)).collect();
    let nrm: Vec<[f32; 3]> = normals
        .iter()
        .map(|&n| {
            if n == [0.0; 3] {
                [0.0, 0.0, 1.0]
            } else {
                n.map(|c| c as f32)
            }
        })
        .collect();
    let mut attributes = json!({
        "POSITION": w.push_vec3(&pos, Some(ARRAY_BUFFER)),
        "NORMAL": w.push_vec3(&nrm, Some(ARRAY_BUFFER)),
    });
    if let Some(uv) = &p.uvs {
        let uv: Vec<[f32; 2]> = uv.iter().map(|t| t.map(|c| c as f32)).collect();
        attributes["TEXCOORD_0"] = json!(w.push_vec2(&uv, Some(ARRAY_BUFFER)));
    }
    let indices: Vec<u32> = p.triangles.iter().flatten().copied().collect();
    let ind = w.push_indices(&indices, pos.len());
    json!({ "attributes": attributes, "indices": ind, "material": material, "mode": 4 })
}

/// The rig as a glTF document.
pub fn rig_document(transformed: bool) -> export::Document {
    rig(transformed, false)
}

/// The rig with an eye node each (`EyeL`, the face's left, and `EyeR`, children of
/// `Head`, placed as `Eyes` is), whose meshes `EyeL` and `EyeR` hold a finer eyeball
/// (material `eye`; `EyeR`'s only its front half) and a dark iris on its front (+Z,
/// material `iris`): an eye's turn shows in a picture.
pub fn rig_document_with_eyes(transformed: bool) -> export::Document {
    rig(transformed, true)
}

/// One eye: the eyeball and its iris, in scene space.
fn eye_prims(side: f64) -> [Prim; 2] {
    let c = fixtures::surface(side * 0.30, 0.15, 0.9);
    let r = 0.011;
    // A cap of the sphere about +Z, out to `half` radians from its front.
    let cap = |radius: f64, half: f64, rings: usize| {
        let mut p = Prim::new();
        let rows: Vec<Vec<V3>> = (0..=rings)
            .map(|j| {
                let a = half * j as f64 / rings as f64;
                (0..=16)
                    .map(|i| {
                        let ph = 2.0 * PI * i as f64 / 16.0;
                        [
                            c[0] + radius * a.sin() * ph.cos(),
                            c[1] + radius * a.sin() * ph.sin(),
                            c[2] + radius * a.cos(),
                        ]
                    })
                    .collect()
            })
            .collect();
        p.band(&rows);
        p
    };
    // The left eyeball whole, the right one its front half only (as many game eyes are:
    // the centre of its bounds is not the eyeball's).
    let mut ball = if side > 0.0 {
        let mut b = Prim::new();
        b.sphere(c, r, 16);
        b
    } else {
        cap(r, PI / 2.0, 8)
    };
    // Just above the ball's front, so the left mesh's bounds stay centred on the ball.
    let mut iris = cap(1.002 * r, 25f64.to_radians(), 4);
    // `band` winds these inward; a renderer that culls back faces shows their outside
    // only when wound the other way.
    for p in [&mut ball, &mut iris] {
        for t in &mut p.triangles {
            t.swap(1, 2);
        }
    }
    [ball, iris]
}

fn rig(transformed: bool, split_eyes: bool) -> export::Document {
    let (head_prims, eyes) = scene_prims();
    let trs = node_trs(transformed);
    let mut nodes = if split_eyes {
        vec![
            json!({ "name": "Rig", "children": [1] }),
            json!({ "name": "Head", "mesh": 0, "children": [2, 3] }),
            json!({ "name": "EyeL", "mesh": 1 }),
            json!({ "name": "EyeR", "mesh": 2 }),
        ]
    } else {
        vec![
            json!({ "name": "Rig", "children": [1] }),
            json!({ "name": "Head", "mesh": 0, "children": [2] }),
            json!({ "name": "Eyes", "mesh": 1 }),
        ]
    };
    let trs: Vec<&Value> = trs.iter().chain(split_eyes.then_some(&trs[2])).collect();
    for (n, t) in nodes.iter_mut().zip(trs) {
        for (k, v) in t.as_object().expect("object") {
            n[k] = v.clone();
        }
    }
    let mut json = json!({
        "asset": { "version": "2.0", "generator": "facebake fixtures" },
        "scene": 0,
        "scenes": [{ "name": "rig", "nodes": [0] }],
        "nodes": nodes,
        "buffers": [{ "byteLength": 0 }],
    });
    let world =
        transform::world_transforms(&json).expect("the rig's node transforms are well formed");
    let inv = |n: usize| world[n].inverse().expect("invertible node transforms");
    let mut materials: Vec<Value> = HEAD_MATERIALS
        .iter()
        .chain([&EYE_MATERIAL])
        .map(|m| json!({ "name": m }))
        .collect();
    if split_eyes {
        materials[HEAD_MATERIALS.len()]["pbrMetallicRoughness"] =
            json!({ "baseColorFactor": [0.95, 0.93, 0.9, 1.0], "metallicFactor": 0.0 });
        materials.push(json!({
            "name": IRIS_MATERIAL,
            "pbrMetallicRoughness": { "baseColorFactor": [0.12, 0.22, 0.35, 1.0], "metallicFactor": 0.0 },
        }));
    }
    json["materials"] = json!(materials);
    let mut bin = crate::io::mesh::buffer::Bin::new();
    let mut w = BufferWriter {
        json: &mut json,
        bin: &mut bin,
    };
    let head_inv = inv(1);
    let prims: Vec<Value> = head_prims
        .iter()
        .enumerate()
        .map(|(k, p)| push_prim(&mut w, p, &head_inv, k))
        .collect();
    if split_eyes {
        let mut meshes = vec![json!({ "name": "Head", "primitives": prims })];
        for (k, (name, side)) in [("EyeL", 1.0), ("EyeR", -1.0)].into_iter().enumerate() {
            let eye: Vec<Value> = eye_prims(side)
                .iter()
                .enumerate()
                .map(|(m, p)| push_prim(&mut w, p, &inv(2 + k), HEAD_MATERIALS.len() + m))
                .collect();
            meshes.push(json!({ "name": name, "primitives": eye }));
        }
        json["meshes"] = json!(meshes);
    } else {
        let eye = push_prim(&mut w, &eyes, &inv(2), HEAD_MATERIALS.len());
        json["meshes"] = json!([
            { "name": "Head", "primitives": prims },
            { "name": "Eyes", "primitives": [eye] },
        ]);
    }
    json["buffers"][0]["byteLength"] = json!(bin.len());
    export::Document {
        json,
        bin,
        quantization: None,
    }
}

/// Marker map for the rig: every marker as a point in scene space (use it with
/// `marker_space: scene`).
pub fn rig_marker_map_yaml() -> String {
    let mut s = String::from("markers:\n");
    for (name, u, v) in fixtures::MARKERS {
        let p = fixtures::surface(u, v, 1.0);
        s += &format!(
            "  {name}: {{ point: [{:.6}, {:.6}, {:.6}] }}\n",
            p[0], p[1], p[2]
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Six times the signed volume a closed primitive's triangles enclose: positive when
    /// they are wound outward.
    fn signed_volume(p: &Prim) -> f64 {
        p.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| p.positions[i as usize]);
                geom::dot(a, geom::cross(b, c))
            })
            .sum()
    }

    #[test]
    fn the_eyeballs_are_wound_outward() {
        let (_, eyes) = scene_prims();
        assert!(signed_volume(&eyes) > 0.0, "{}", signed_volume(&eyes));
        let [ball, _] = eye_prims(1.0);
        assert!(signed_volume(&ball) > 0.0, "{}", signed_volume(&ball));
    }
}

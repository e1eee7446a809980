//! From the solve to every primitive's morph deltas.
//!
//! The solve moves the welded deform mesh in solve space. A deform primitive takes the
//! motion of its welded vertices (every split copy the same), brought into its own mesh
//! space; a rigid primitive takes, per target, the best rigid motion (Kabsch, in the
//! scene, where "rigid" means what it says) of its markers from rest to their goals,
//! after a turn of its own in the targets that have one ([`Turn`]: an eyeball looking).
//! Deltas are zeroed when shorter than the threshold measured in the scene (metres).

use crate::core::geom::{self, M3, Similarity, V3};
use crate::io::mesh::buffer::{EncodedDelta, encode_delta_vec3};
use crate::io::mesh::gltf_load::{Part, Role, TargetAsset};
use crate::io::mesh::normals;
use crate::io::mesh::transform::Affine;
use crate::morph::deltas::Deltas;
use crate::retarget::FeaturePoint;

/// Why a rigid part cannot follow its markers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScatterError {
    #[error("{part}: marker `{marker}` is not in the marker map")]
    UnknownMarker { part: String, marker: String },
    #[error("{part}: rigid fit of its markers: {source}")]
    RigidFit {
        part: String,
        #[source]
        source: geom::FitError,
    },
}

/// NORMAL deltas shorter than this (unit-normal lengths, ~0.006 degrees) are written as 0.
pub const NORMAL_ZERO_BELOW: f64 = 1e-4;

/// One target of one primitive, as written: POSITION (and NORMAL) deltas per vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveTarget {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    /// TANGENT deltas (xyz; glTF morph targets have no w) when the part has tangents.
    pub tangents: Option<Vec<[f32; 3]>>,
}

/// A rigid part's motion per target: `x -> R x + t` in the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidMotion {
    pub part: usize,
    pub motions: Vec<Similarity>,
    /// Per target, RMS distance between the moved markers and their goals (m): how far
    /// the markers moved from a rigid motion.
    pub marker_rms: Vec<f64>,
}

/// A rigid part that also turns about a point of its own in some targets (an eyeball in
/// the look targets): in those, each vertex is first turned by `rotations[t]` about
/// `pivot` (both in the part's mesh space), then moved by the part's rigid motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Turn {
    pub part: usize,
    pub pivot: V3,
    /// Per target: the turn, or `None` for none.
    pub rotations: Vec<Option<M3>>,
}

/// The welded deform mesh (solve space), for NORMAL deltas formed target by target
/// ([`normals::normal_deltas`]) instead of all held at once (523 MB at 200k vertices and
/// 109 targets).
pub struct SurfaceNormals<'a> {
    pub positions: &'a [V3],
    pub triangles: &'a [[u32; 3]],
    pub incidence: &'a normals::Incidence,
    /// Its rest vertex normals.
    pub rest: &'a [V3],
}

/// Everything needed to write any (part, target): computed once, evaluated lazily so that
/// no bake holds every primitive's dense deltas at once (a frames bake holds its frames
/// [`Written`], their zeros left out).
pub struct Scatter<'a> {
    asset: &'a TargetAsset,
    /// Per target, displacement of every welded vertex (solve space).
    displacements: &'a [Deltas],
    /// Per target, per part: its deltas already formed ([`Written`]), for the parts that
    /// are not rigid; empty when they are formed from `displacements`.
    written: &'a [Vec<Option<Written>>],
    /// The welded surface whose NORMAL deltas are formed per target when it is written.
    normals: Option<SurfaceNormals<'a>>,
    zero_below: f64,
    pub rigid: Vec<RigidMotion>,
    /// Part → index in `rigid`.
    rigid_of: Vec<Option<usize>>,
    /// Part → its turns ([`Scatter::with_turns`]).
    turns: Vec<Option<Turn>>,
}

impl<'a> Scatter<'a> {
    /// `target_disp[t][k]`: feature point k's displacement in target t (solve space).
    pub fn new(
        asset: &'a TargetAsset,
        features: &[FeaturePoint],
        target_disp: &[Vec<V3>],
        displacements: &'a [Deltas],
        normals: Option<SurfaceNormals<'a>>,
        zero_below: f64,
    ) -> Result<Self, ScatterError> {
        let s = &asset.solve_to_scene;
        let mut rigid = Vec::new();
        let mut rigid_of = vec![None; asset.parts.len()];
        for (pi, part) in asset.parts.iter().enumerate() {
            let Role::Rigid(names) = &part.role else {
                continue;
            };
            let idx: Vec<usize> = names
                .iter()
                .map(|n| {
                    features.iter().position(|f| &f.marker == n).ok_or_else(|| {
                        ScatterError::UnknownMarker {
                            part: part.label.clone(),
                            marker: n.clone(),
                        }
                    })
                })
                .collect::<Result<_, _>>()?;
            let rest: Vec<V3> = idx.iter().map(|&k| s.apply(features[k].position)).collect();
            let mut motions = Vec::with_capacity(target_disp.len());
            let mut marker_rms = Vec::with_capacity(target_disp.len());
            for d in target_disp {
                let goal: Vec<V3> = idx
                    .iter()
                    .zip(&rest)
                    .map(|(&k, &q)| geom::add(q, s.apply_vector(d[k])))
                    .collect();
                let fit = geom::fit_transform(&rest, &goal, false).map_err(|source| {
                    ScatterError::RigidFit {
                        part: part.label.clone(),
                        source,
                    }
                })?;
                marker_rms.push(fit.rms_residual(&rest, &goal));
                motions.push(fit);
            }
            rigid_of[pi] = Some(rigid.len());
            rigid.push(RigidMotion {
                part: pi,
                motions,
                marker_rms,
            });
        }
        Ok(Self {
            asset,
            displacements,
            written: &[],
            normals,
            zero_below,
            rigid,
            rigid_of,
            turns: vec![None; asset.parts.len()],
        })
    }

    /// Rigid parts that also turn in some targets (only a rigid part can).
    pub fn with_turns(mut self, turns: Vec<Turn>) -> Self {
        for t in turns {
            assert!(
                self.rigid_of[t.part].is_some(),
                "{} is not a rigid part, so it cannot turn",
                self.asset.parts[t.part].label
            );
            let p = t.part;
            self.turns[p] = Some(t);
        }
        self
    }

    /// Part `p`'s own turn in target `t`, if any.
    fn turn(&self, p: usize, t: usize) -> Option<(V3, &M3)> {
        let turn = self.turns[p].as_ref()?;
        Some((turn.pivot, turn.rotations.get(t)?.as_ref()?))
    }

    /// A scatter of the parts that are not rigid only (no rigid fit: [`Self::part_target`]
    /// of a rigid part is not theirs), to form [`Written`] targets from `displacements`.
    pub fn deformed(
        asset: &'a TargetAsset,
        displacements: &'a [Deltas],
        normals: Option<SurfaceNormals<'a>>,
        zero_below: f64,
    ) -> Self {
        Self {
            asset,
            displacements,
            written: &[],
            normals,
            zero_below,
            rigid: Vec::new(),
            rigid_of: vec![None; asset.parts.len()],
            turns: vec![None; asset.parts.len()],
        }
    }

    /// Target `t` of every part that is not rigid, as written (`None` for the rigid ones):
    /// what [`Self::with_written`] takes back.
    pub fn written(&self, t: usize) -> Vec<Option<Written>> {
        self.asset
            .parts
            .iter()
            .enumerate()
            .map(|(p, part)| {
                (!matches!(part.role, Role::Rigid(_))).then(|| Written::of(self.part_target(p, t)))
            })
            .collect()
    }

    /// This scatter, its parts that are not rigid written from `written[t][p]` (made by
    /// [`Self::written`] with the same asset, surface and threshold) instead of formed from
    /// the displacements, which may then be empty.
    pub fn with_written(mut self, written: &'a [Vec<Option<Written>>]) -> Self {
        self.written = written;
        self
    }

    /// Target `t` of part `p` as [`Self::written`] held it, if it did.
    fn held(&self, p: usize, t: usize) -> Option<&Written> {
        self.written.get(t).and_then(|w| w[p].as_ref())
    }

    /// Deltas of part `p` in target `t`, f64, in the part's mesh space (`None` for NORMAL
    /// when the part has none). Positions below the threshold are exactly zero.
    pub fn part_target_f64(&self, p: usize, t: usize) -> (Vec<V3>, Option<Vec<V3>>) {
        self.deltas(p, t, true, |d| d)
    }

    /// POSITION deltas of part `p` in target `t`, as written (f32): `part_target`'s,
    /// without forming the NORMAL and TANGENT deltas.
    pub fn part_positions(&self, p: usize, t: usize) -> Vec<[f32; 3]> {
        if let Some(w) = self.held(p, t) {
            return w.positions.decode();
        }
        self.deltas(p, t, false, to_f32).0
    }

    /// [`Self::part_target_f64`], with the NORMAL deltas only when `normals` is set, and
    /// each POSITION delta passed through `out` as it is formed (to f32 for writing,
    /// without a second pass).
    fn deltas<T>(
        &self,
        p: usize,
        t: usize,
        normals: bool,
        out: impl Fn(V3) -> T,
    ) -> (Vec<T>, Option<Vec<V3>>) {
        let part = &self.asset.parts[p];
        let to_part = solve_to_part(self.asset, part);
        let eps2 = self.zero_below * self.zero_below;
        let keep = |d: V3| -> T {
            let w = part.to_scene.apply_vector(d);
            out(if geom::dot(w, w) < eps2 { [0.0; 3] } else { d })
        };
        match (&part.role, self.rigid_of[p]) {
            (Role::Rigid(_), Some(r)) => {
                let m = &self.rigid[r].motions[t];
                let back = part.to_scene.inverse().unwrap_or(Affine::IDENTITY);
                let turn = self.turn(p, t);
                // About the pivot: c + R (x − c).
                let turned = |x: V3| {
                    turn.map_or(x, |(c, rot)| {
                        geom::add(c, geom::mat_vec(rot, geom::sub(x, c)))
                    })
                };
                let pos = part
                    .positions
                    .iter()
                    .map(|&x| {
                        let w = part.to_scene.apply(x);
                        let moved = m.apply(part.to_scene.apply(turned(x)));
                        keep(back.apply_vector(geom::sub(moved, w)))
                    })
                    .collect();
                let nrm = (normals && part.has_normals).then(|| {
                    let to_world = part.to_scene.normal_matrix().unwrap_or(geom::IDENTITY);
                    let from_world = geom::transpose(&part.to_scene.m);
                    part.normals
                        .iter()
                        .flatten()
                        .map(|&n| {
                            let own = turn.map_or(n, |(_, rot)| geom::mat_vec(rot, n));
                            let w = geom::normalize(geom::mat_vec(&to_world, own));
                            let moved = geom::mat_vec(&m.rotation, w);
                            let back = geom::normalize(geom::mat_vec(&from_world, moved));
                            small_to_zero(geom::sub(back, n))
                        })
                        .collect()
                });
                (pos, nrm)
            }
            _ => {
                let u = self.displacements[t].dense();
                let u = &u[..];
                let pos = part
                    .render_to_weld
                    .iter()
                    .map(|&w| {
                        if w == u32::MAX {
                            out([0.0; 3])
                        } else {
                            keep(to_part.map_or(u[w as usize], |a| a.apply_vector(u[w as usize])))
                        }
                    })
                    .collect();
                let nrm = match &self.normals {
                    Some(surface) if normals && part.has_normals => {
                        let deltas = normals::normal_deltas(
                            surface.positions,
                            surface.triangles,
                            surface.incidence,
                            surface.rest,
                            u,
                        );
                        let rest = surface.rest;
                        let nm = to_part.and_then(|a| a.normal_matrix());
                        let into = |n: V3| nm.map_or(n, |m| geom::normalize(geom::mat_vec(&m, n)));
                        Some(
                            part.render_to_weld
                                .iter()
                                .map(|&w| {
                                    if w == u32::MAX {
                                        return [0.0; 3];
                                    }
                                    let (r, d) = (rest[w as usize], deltas[w as usize]);
                                    let dn = if nm.is_none() {
                                        d
                                    } else {
                                        geom::sub(into(geom::add(r, d)), into(r))
                                    };
                                    small_to_zero(dn)
                                })
                                .collect(),
                        )
                    }
                    _ => None,
                };
                (pos, nrm)
            }
        }
    }

    /// Target `t` of part `p` in the file's encoding, when [`Self::with_written`] holds it.
    pub fn part_encoded(&self, p: usize, t: usize) -> Option<Vec<(&'static str, EncodedDelta)>> {
        self.held(p, t).map(Written::encoded)
    }

    /// Deltas of part `p` in target `t`, as written (f32).
    pub fn part_target(&self, p: usize, t: usize) -> PrimitiveTarget {
        if let Some(w) = self.held(p, t) {
            return w.unpack();
        }
        let (positions, nrm) = self.deltas(p, t, true, to_f32);
        let tan = nrm.as_ref().and_then(|n| self.tangent_deltas(p, t, n));
        let f = |v: Vec<V3>| v.into_iter().map(to_f32).collect();
        PrimitiveTarget {
            positions,
            normals: nrm.map(f),
            tangents: tan.map(f),
        }
    }

    /// TANGENT deltas of part `p` in target `t`, given its NORMAL deltas `dn`, or `None`
    /// when the part has no tangents. A rigid part's tangents turn with its rotation. A
    /// deformed part's rest tangent is carried by the smallest rotation that takes the
    /// rest normal to the deformed one (rest + `dn`): the result stays unit length and
    /// orthogonal to the deformed normal, keeps its handedness (w), needs no UVs, and is
    /// exactly zero wherever the normal does not change, whatever convention (MikkTSpace
    /// or other) produced the input's tangents. Re-deriving tangents from the UVs of the
    /// deformed surface would also turn them within the surface where it shears, but
    /// would give non-zero deltas at rest unless our derivation matched the input's.
    pub fn tangent_deltas(&self, p: usize, t: usize, dn: &[V3]) -> Option<Vec<V3>> {
        let part = &self.asset.parts[p];
        let (tangents, normals) = (part.tangents.as_ref()?, part.normals.as_ref()?);
        let xyz = |q: &[f64; 4]| [q[0], q[1], q[2]];
        let deltas = match (&part.role, self.rigid_of[p]) {
            (Role::Rigid(_), Some(r)) => {
                let rot = &self.rigid[r].motions[t].rotation;
                let to_world = part.to_scene.m;
                let from_world = crate::io::mesh::transform::invert3(&to_world)?;
                let turn = self.turn(p, t);
                tangents
                    .iter()
                    .map(|q| {
                        let own = turn.map_or(xyz(q), |(_, r)| geom::mat_vec(r, xyz(q)));
                        let w = geom::mat_vec(rot, geom::mat_vec(&to_world, own));
                        let back = geom::normalize(geom::mat_vec(&from_world, w));
                        small_to_zero(geom::sub(back, xyz(q)))
                    })
                    .collect()
            }
            _ => tangents
                .iter()
                .zip(normals)
                .zip(dn)
                .map(|((q, &n0), &d)| {
                    if d == [0.0; 3] {
                        return [0.0; 3];
                    }
                    let n1 = geom::normalize(geom::add(n0, d));
                    let moved = rotate_between(n0, n1, xyz(q));
                    small_to_zero(geom::sub(moved, xyz(q)))
                })
                .collect(),
        };
        Some(deltas)
    }
}

/// One target of one primitive as written ([`PrimitiveTarget`]), already in the file's
/// encoding ([`EncodedDelta`]: its zeros left out where sparse is smaller): what a frames
/// bake keeps of each frame until it is written, instead of the frame's f64 displacement
/// of every welded vertex. The file's buffer shares these bytes rather than copying them.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    positions: EncodedDelta,
    normals: Option<EncodedDelta>,
    tangents: Option<EncodedDelta>,
}

impl Written {
    pub fn of(d: PrimitiveTarget) -> Self {
        let enc = |v: Vec<[f32; 3]>| encode_delta_vec3(&v);
        Self {
            positions: enc(d.positions),
            normals: d.normals.map(enc),
            tangents: d.tangents.map(enc),
        }
    }

    /// The deltas again, bit for bit but for a `-0.0` left out as zero
    /// ([`EncodedDelta::decode`]).
    pub fn unpack(&self) -> PrimitiveTarget {
        PrimitiveTarget {
            positions: self.positions.decode(),
            normals: self.normals.as_ref().map(EncodedDelta::decode),
            tangents: self.tangents.as_ref().map(EncodedDelta::decode),
        }
    }

    /// Each attribute's accessor, in the order a target lists them.
    pub fn encoded(&self) -> Vec<(&'static str, EncodedDelta)> {
        let mut out = vec![("POSITION", self.positions.clone())];
        for (key, e) in [("NORMAL", &self.normals), ("TANGENT", &self.tangents)] {
            if let Some(e) = e {
                out.push((key, e.clone()));
            }
        }
        out
    }
}

/// `v` turned by the smallest rotation taking unit `a` to unit `b` (Rodrigues:
/// `v + k×v + k×(k×v)/(1 + a·b)`, `k = a×b`); `v` unchanged when `b` is opposite `a`.
fn rotate_between(a: V3, b: V3, v: V3) -> V3 {
    let k = geom::cross(a, b);
    let c = geom::dot(a, b);
    if c <= -1.0 + 1e-12 {
        return v;
    }
    let kv = geom::cross(k, v);
    geom::add(
        geom::add(v, kv),
        geom::scale(geom::cross(k, kv), 1.0 / (1.0 + c)),
    )
}

fn to_f32(d: V3) -> [f32; 3] {
    d.map(|x| x as f32)
}

fn small_to_zero(d: V3) -> V3 {
    if geom::dot(d, d) < NORMAL_ZERO_BELOW * NORMAL_ZERO_BELOW {
        [0.0; 3]
    } else {
        d
    }
}

/// Solve space → the part's mesh space; `None` when they are the same.
fn solve_to_part(asset: &TargetAsset, part: &Part) -> Option<Affine> {
    if part.to_scene == asset.solve_to_scene {
        return None;
    }
    part.to_scene
        .inverse()
        .map(|inv| asset.solve_to_scene.then(&inv))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_targets_unpack_to_the_same_bits() {
        let mut positions = vec![[0.0f32; 3]; 40];
        positions[3] = [1.0, -2.0, 0.5];
        positions[7] = [-0.0, 0.5, 0.0];
        let dense: Vec<[f32; 3]> = (0..40).map(|i| [i as f32, 1.0, -0.0]).collect();
        let d = PrimitiveTarget {
            positions: positions.clone(),
            normals: Some(dense.clone()),
            tangents: None,
        };
        let w = Written::of(d.clone());
        let back = w.unpack();
        let bits =
            |v: &[[f32; 3]]| -> Vec<u32> { v.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(bits(&back.positions), bits(&positions));
        assert_eq!(bits(back.normals.as_ref().unwrap()), bits(&dense));
        assert_eq!(back.tangents, None);
        // What is held is what a file stores: the same accessors as encoding afresh.
        let keys: Vec<&str> = w.encoded().iter().map(|e| e.0).collect();
        assert_eq!(keys, ["POSITION", "NORMAL"]);
        assert_eq!(w.encoded()[0].1, encode_delta_vec3(&positions));
        assert_eq!(w.encoded()[1].1, encode_delta_vec3(&dense));
    }
}

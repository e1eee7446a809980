//! Loading a target: a glTF 2.0 file (.gltf with its buffers, or .glb), or an OBJ file
//! that is turned into an equivalent one-mesh glTF document in memory, so the writer
//! has a single path.
//!
//! The document is kept as raw JSON (`serde_json::Value`) so that everything in it,
//! unknown extensions and extras included, passes through to the output unchanged.
//! The `gltf` crate is used to validate the document and read the geometry.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::check::{self, MeshCheck};
use super::transform::{self, Affine};
use super::{TargetMesh, obj, weld_exact};
use super::{gltf_buffers, gltf_guard};
use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::core::read;
use crate::io::mesh::buffer::{ARRAY_BUFFER, BufferWriter};

/// The glTF extension that lets accessors be integers (quantized positions and deltas).
pub const QUANTIZATION_EXTENSION: &str = "KHR_mesh_quantization";
/// Compressed buffer views (a facebake bake with `output.compress: meshopt`, gltfpack).
pub const MESHOPT_EXTENSION: &str = "EXT_meshopt_compression";

/// Which primitives of the file deform, follow markers rigidly, or stay as they are.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshSelect {
    /// Node name: the mesh this node instances.
    pub node: Option<String>,
    /// Mesh name.
    pub mesh: Option<String>,
    /// Primitive index inside the mesh (when `parts` is empty: the one deformed primitive).
    pub primitive: usize,
    /// Per-primitive rules, first match wins; primitives no rule matches are excluded.
    /// Empty: only `primitive` of the selected mesh deforms.
    pub parts: Vec<PartRule>,
}

/// What a primitive does in the bake.
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// Joins the Laplacian solve (primitives sharing positions are welded into one system).
    Deform,
    /// Untouched: zero deltas (or no targets at all when its mesh has no other part).
    Exclude,
    /// Follows the best rigid fit of these markers, frame by frame.
    Rigid(Vec<String>),
}

impl Role {
    pub fn name(&self) -> &'static str {
        match self {
            Role::Deform => "deform",
            Role::Exclude => "exclude",
            Role::Rigid(_) => "rigid",
        }
    }
}

/// One rule of the recipe's `primitives:`: the selectors that are given must all match.
#[derive(Debug, Clone, PartialEq)]
pub struct PartRule {
    pub node: Option<String>,
    pub mesh: Option<String>,
    pub primitive: Option<usize>,
    pub material: Option<String>,
    pub role: Role,
    /// Recipe key, for messages (`characters[0].primitives[2]`).
    pub key: String,
}

/// A primitive that gets morph targets: deformed, or rigidly following markers.
#[derive(Debug, Clone)]
pub struct Part {
    pub mesh: usize,
    pub primitive: usize,
    /// The node whose transform places the primitive (none: identity).
    pub node: Option<usize>,
    pub role: Role,
    /// `mesh `Head` primitive 1 (material `teeth`)`, for reports.
    pub label: String,
    /// Mesh space of this primitive → scene.
    pub to_scene: Affine,
    /// Vertices the primitive stores.
    pub vertex_count: usize,
    /// Deform parts: primitive vertex → welded vertex of [`TargetAsset::mesh`]
    /// (`u32::MAX`: used by no triangle, written with zero deltas). Empty for rigid parts.
    pub render_to_weld: Vec<u32>,
    /// Rigid parts: rest positions, this primitive's space.
    pub positions: Vec<V3>,
    /// NORMAL values (unit), this primitive's space: rigid parts, and any part with
    /// tangents (the rotation that carries its tangents starts from them).
    pub normals: Option<Vec<V3>>,
    pub has_normals: bool,
    /// TANGENT values (xyz unit, w the handedness) when the primitive has NORMAL and
    /// TANGENT.
    pub tangents: Option<Vec<[f64; 4]>>,
}

/// A mesh that gets targets (it holds a part): all its primitives get the same count.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshTargets {
    pub mesh: usize,
    /// Morph targets its primitives already have (ours are appended after them).
    pub existing_targets: usize,
    /// Nodes that instance the mesh: weights animations target each of them.
    pub nodes: Vec<usize>,
}

/// A loaded target file plus what each primitive does.
#[derive(Debug, Clone)]
pub struct TargetAsset {
    /// The target file read (.gltf, .glb or .obj), as given to `load`.
    pub path: PathBuf,
    /// The whole glTF document, as read.
    pub json: Value,
    /// Contents of each buffer, by buffer index.
    pub buffers: Vec<Vec<u8>>,
    /// Folder that relative URIs (images) are resolved against.
    pub base_dir: PathBuf,
    /// Deform and rigid parts, in file order (mesh, then primitive).
    pub parts: Vec<Part>,
    /// Meshes holding a part, ascending.
    pub meshes: Vec<MeshTargets>,
    /// Solve space (the first deform primitive's mesh space) → scene.
    pub solve_to_scene: Affine,
    /// The deform parts welded into one mesh, in solve space. Vertex and triangle indices
    /// count through the deform parts in order.
    pub mesh: TargetMesh,
    /// Vertices the deform parts store.
    pub render_vertices: usize,
    /// What was wrong with the deform parts.
    pub check: MeshCheck,
}

impl TargetAsset {
    /// Whether any part has NORMAL (then NORMAL deltas are written for those that do).
    pub fn has_normals(&self) -> bool {
        self.parts.iter().any(|p| p.has_normals)
    }

    /// Whether any part has TANGENT (and NORMAL).
    pub fn has_tangents(&self) -> bool {
        self.parts.iter().any(|p| p.tangents.is_some())
    }

    /// Index in `meshes` of the mesh whose space the solve is in (the first deform part's).
    pub fn solve_mesh(&self) -> usize {
        let m = self
            .parts
            .iter()
            .find(|p| p.role == Role::Deform)
            .expect("a target has a deform part")
            .mesh;
        self.meshes
            .iter()
            .position(|x| x.mesh == m)
            .expect("listed")
    }
}

/// Loads `.gltf`, `.glb` or `.obj`. `units_to_m` scales OBJ coordinates to metres
/// (glTF is metres by definition and is not scaled).
pub fn load(path: &Path, select: &MeshSelect, units_to_m: f64) -> Result<TargetAsset> {
    if path.is_dir() {
        return Err(Error::Mesh {
            path: path.to_path_buf(),
            line: None,
            message: "is a directory, not a mesh file (.gltf, .glb or .obj)".into(),
        });
    }
    let bytes = read_mesh_file(path)?;
    load_bytes(path, bytes, select, units_to_m)
}

/// [`load`] on the bytes of `path` already read (the format by its extension; a .gltf's
/// external buffers are read from beside `path`).
pub fn load_bytes(
    path: &Path,
    bytes: Vec<u8>,
    select: &MeshSelect,
    units_to_m: f64,
) -> Result<TargetAsset> {
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mesh_err = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let (json, buffers, vertex_map) = match ext.as_str() {
        "obj" => {
            let text = String::from_utf8_lossy(&bytes);
            let data = obj::parse(&text).map_err(|e| Error::Mesh {
                path: path.to_path_buf(),
                line: Some(e.line),
                message: e.message,
            })?;
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("mesh")
                .to_string();
            let (json, bin, v_of_render) =
                obj_to_gltf(&data, &name, units_to_m).map_err(mesh_err)?;
            (json, vec![bin], Some((data.positions.len(), v_of_render)))
        }
        "gltf" | "glb" => {
            // Parsed without the crate's validation, which is not safe on untrusted
            // input (see gltf_guard): our checks first, then the crate's.
            let raw = gltf_guard::parse(&bytes)
                .map_err(|e| mesh_err(format!("not a valid glTF 2.0 file: {e}")))?;
            gltf_guard::check(raw.document.as_json())
                .map_err(|e| mesh_err(format!("not a valid glTF 2.0 file: {e}")))?;
            let blob = raw.blob;
            let compressed = raw
                .document
                .extensions_required()
                .any(|x| x == MESHOPT_EXTENSION);
            let document = gltf::Document::from_json(raw.document.into_json()).map_err(|e| {
                let known = parse_for_structure(&bytes).is_ok();
                if known && compressed {
                    mesh_err(
                        "is compressed with EXT_meshopt_compression (e.g. a facebake bake with `output.compress: meshopt`, or gltfpack's output): targets must be uncompressed float meshes; bake from the uncompressed file".into(),
                    )
                } else if known {
                    mesh_err(
                        "uses KHR_mesh_quantization (integer-coded attributes, e.g. a facebake bake with `output.quantize: true`): targets must be float meshes; bake from the unquantized file".into(),
                    )
                } else {
                    mesh_err(format!("not a valid glTF 2.0 file: {e}"))
                }
            })?;
            let json_bytes: Vec<u8> = if bytes.starts_with(b"glTF") {
                gltf::Glb::from_slice(&bytes)
                    .map_err(|e| mesh_err(format!("bad GLB container: {e}")))?
                    .json
                    .into_owned()
            } else {
                bytes.clone()
            };
            let json: Value = serde_json::from_slice(&json_bytes)
                .map_err(|e| mesh_err(format!("bad JSON: {e}")))?;
            let buffers = gltf_buffers::import(&document, Some(&base_dir), blob)
                .map_err(|e| mesh_err(format!("cannot read buffers: {e}")))?;
            (json, buffers, None)
        }
        _ => {
            return Err(mesh_err(format!(
                "unsupported target format `.{ext}` (use .gltf, .glb or .obj)"
            )));
        }
    };
    let mut asset = from_document(path, json, buffers, base_dir, select)?;
    // OBJ: a marker map's vertex index is the `v` line, not the split glTF vertex.
    // A `v` that no face uses maps to u32::MAX (the marker map rejects it).
    if let Some((v_count, v_of_render)) = vertex_map {
        let mut v_to_weld = vec![u32::MAX; v_count];
        for (r, &v) in v_of_render.iter().enumerate() {
            v_to_weld[v as usize] = asset.mesh.render_to_weld[r];
        }
        asset.mesh.vertex_to_weld = v_to_weld;
    }
    Ok(asset)
}

/// Bytes of a mesh file's start its header is checked by before the rest is read.
const HEAD: usize = 4096;

/// The bytes of a mesh file: a regular file within [`read::MESH`]. A glTF file longer
/// than its head that starts neither with the GLB magic `glTF` nor with JSON's `{` is
/// refused before the rest is read ([`gltf_guard::sniff`]).
pub fn read_mesh_file(path: &Path) -> Result<Vec<u8>> {
    let io = |e| Error::io(path, e);
    let mut input = read::open(path, read::MESH).map_err(io)?;
    let gltf = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    if gltf && input.len() > HEAD as u64 {
        gltf_guard::sniff(input.head(HEAD).map_err(io)?).map_err(|message| Error::Mesh {
            path: path.to_path_buf(),
            line: None,
            message,
        })?;
    }
    input.read_all().map_err(io)
}

/// Geometry of one deform primitive, as stored.
struct DeformGeometry {
    positions: Vec<V3>,
    triangles: Vec<[u32; 3]>,
}

/// Picks the parts in a parsed document and reads their geometry.
fn from_document(
    path: &Path,
    json: Value,
    buffers: Vec<Vec<u8>>,
    base_dir: PathBuf,
    select: &MeshSelect,
) -> Result<TargetAsset> {
    let mesh_err = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let root: gltf::json::Root = serde_json::from_value(json.clone())
        .map_err(|e| mesh_err(format!("bad glTF JSON: {e}")))?;
    gltf_guard::check(&root).map_err(|e| mesh_err(format!("invalid glTF: {e}")))?;
    let doc =
        gltf::Document::from_json(root).map_err(|e| mesh_err(format!("invalid glTF: {e:?}")))?;
    let world = transform::world_transforms(&json).map_err(mesh_err)?;
    let picked = pick_parts(&doc, select).map_err(mesh_err)?;

    let mut parts = Vec::new();
    let mut geometry: Vec<DeformGeometry> = Vec::new();
    for p in picked {
        let (part, geo) = read_part(&doc, &buffers, &world, p).map_err(mesh_err)?;
        geometry.extend(geo);
        parts.push(part);
    }
    let (solve_to_scene, mesh) =
        weld_deform_parts(&doc, &mut parts, &geometry).map_err(mesh_err)?;
    let render_vertices: usize = geometry.iter().map(|g| g.positions.len()).sum();
    let check = check::check(&mesh, render_vertices);
    let meshes = mesh_targets(&doc, &parts);
    Ok(TargetAsset {
        path: path.to_path_buf(),
        json,
        buffers,
        base_dir,
        parts,
        meshes,
        solve_to_scene,
        mesh,
        render_vertices,
        check,
    })
}

/// Reads one picked primitive: the part, and for a deform part its geometry (which
/// must be triangles with valid indices). Errors start with the part's label.
fn read_part(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    world: &[Affine],
    (mesh_i, prim_i, node, role): Picked,
) -> Result<(Part, Option<DeformGeometry>), String> {
    let mesh = doc.meshes().nth(mesh_i).expect("index from pick_parts");
    let prim = mesh
        .primitives()
        .nth(prim_i)
        .expect("index from pick_parts");
    let label = part_label(&mesh, &prim);
    let err = |m: String| format!("{label}: {m}");
    let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
    let positions: Vec<V3> = reader
        .read_positions()
        .ok_or_else(|| err("no POSITION attribute".into()))?
        .map(|p| p.map(f64::from))
        .collect();
    if let Some(bad) = positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(err(format!("vertex {bad} has a non-finite position")));
    }
    let to_scene = node.map_or(Affine::IDENTITY, |n| world[n]);
    let has_normals = prim.get(&gltf::Semantic::Normals).is_some();
    let mut part = Part {
        mesh: mesh_i,
        primitive: prim_i,
        node,
        role: role.clone(),
        label: label.clone(),
        to_scene,
        vertex_count: positions.len(),
        render_to_weld: Vec::new(),
        positions: Vec::new(),
        normals: None,
        has_normals,
        tangents: None,
    };
    if has_normals {
        part.tangents = reader.read_tangents().map(|t| {
            t.map(|v| {
                let d = geom::normalize([v[0], v[1], v[2]].map(f64::from));
                [d[0], d[1], d[2], if v[3] < 0.0 { -1.0 } else { 1.0 }]
            })
            .collect()
        });
    }
    if part.tangents.is_some() || role != Role::Deform {
        part.normals = reader
            .read_normals()
            .map(|n| n.map(|v| geom::normalize(v.map(f64::from))).collect());
    }
    if role != Role::Deform {
        part.positions = positions;
        return Ok((part, None));
    }
    if prim.mode() != gltf::mesh::Mode::Triangles {
        return Err(err(format!(
            "mode {:?}, only triangles can deform (make it `rigid` or `exclude`)",
            prim.mode()
        )));
    }
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if !indices.len().is_multiple_of(3) {
        return Err(err(format!(
            "index count {} is not a multiple of 3",
            indices.len()
        )));
    }
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(err(format!(
            "index {bad} out of range ({} vertices)",
            positions.len()
        )));
    }
    let triangles = indices
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Ok((
        part,
        Some(DeformGeometry {
            positions,
            triangles,
        }),
    ))
}

/// Welds the deform parts into one mesh in solve space (the first deform part's mesh
/// space) and sets each deform part's vertex map; returns solve space → scene and the
/// mesh. Fails when solve space cannot be inverted.
fn weld_deform_parts(
    doc: &gltf::Document,
    parts: &mut [Part],
    geometry: &[DeformGeometry],
) -> Result<(Affine, TargetMesh), String> {
    let solve_to_scene = parts
        .iter()
        .find(|p| p.role == Role::Deform)
        .map(|p| p.to_scene)
        .expect("pick_parts returns a deform part");
    let scene_to_solve = solve_to_scene.inverse().ok_or_else(|| {
        "the deformed mesh's node has a zero scale: its space cannot be solved in".to_string()
    })?;
    let deform_parts: Vec<usize> = (0..parts.len())
        .filter(|&i| parts[i].role == Role::Deform)
        .collect();
    let to_solve: Vec<Affine> = deform_parts
        .iter()
        .map(|&i| {
            if parts[i].to_scene == solve_to_scene {
                Affine::IDENTITY
            } else {
                parts[i].to_scene.then(&scene_to_solve)
            }
        })
        .collect();
    let (mesh, maps) = weld_parts(geometry, &to_solve);
    let name = doc
        .meshes()
        .nth(parts[deform_parts[0]].mesh)
        .and_then(|m| m.name().map(str::to_string))
        .unwrap_or_else(|| "mesh".into());
    let mesh = TargetMesh { name, ..mesh };
    for (&i, map) in deform_parts.iter().zip(maps) {
        parts[i].render_to_weld = map;
    }
    Ok((solve_to_scene, mesh))
}

/// The meshes holding a part (in part order, consecutive repeats merged), with their
/// existing target counts and the nodes that instance them.
fn mesh_targets(doc: &gltf::Document, parts: &[Part]) -> Vec<MeshTargets> {
    let mut mesh_ids: Vec<usize> = parts.iter().map(|p| p.mesh).collect();
    mesh_ids.dedup();
    mesh_ids
        .into_iter()
        .map(|m| MeshTargets {
            mesh: m,
            existing_targets: doc
                .meshes()
                .nth(m)
                .and_then(|mm| mm.primitives().next())
                .map_or(0, |p| p.morph_targets().len()),
            nodes: doc
                .nodes()
                .filter(|n| n.mesh().map(|mm| mm.index()) == Some(m))
                .map(|n| n.index())
                .collect(),
        })
        .collect()
}

/// Welds the deform primitives (brought into solve space by `to_solve`) into one mesh.
/// Only vertices some triangle uses are welded; the others map to `u32::MAX`. Returns
/// the mesh (vertex and triangle indices counting through the primitives in order) and
/// each primitive's vertex → welded vertex map.
fn weld_parts(geometry: &[DeformGeometry], to_solve: &[Affine]) -> (TargetMesh, Vec<Vec<u32>>) {
    let mut points: Vec<V3> = Vec::new();
    let mut owner: Vec<(usize, u32)> = Vec::new();
    for (g, (geo, xf)) in geometry.iter().zip(to_solve).enumerate() {
        let mut used = vec![false; geo.positions.len()];
        for t in &geo.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        for (i, &p) in geo.positions.iter().enumerate() {
            if used[i] {
                points.push(if xf.is_identity() { p } else { xf.apply(p) });
                owner.push((g, i as u32));
            }
        }
    }
    let (welded, remap) = weld_exact(&points);
    let mut maps: Vec<Vec<u32>> = geometry
        .iter()
        .map(|g| vec![u32::MAX; g.positions.len()])
        .collect();
    for (k, &(g, i)) in owner.iter().enumerate() {
        maps[g][i as usize] = remap[k];
    }
    let triangles = geometry
        .iter()
        .zip(&maps)
        .flat_map(|(g, map)| g.triangles.iter().map(|t| t.map(|i| map[i as usize])))
        .collect();
    let all: Vec<u32> = maps.iter().flatten().copied().collect();
    (
        TargetMesh {
            name: String::new(),
            positions: welded,
            triangles,
            vertex_to_weld: all.clone(),
            render_to_weld: all,
        },
        maps,
    )
}

fn part_label(mesh: &gltf::Mesh, prim: &gltf::Primitive) -> String {
    let mut s = format!(
        "mesh `{}` primitive {}",
        mesh.name().unwrap_or("<unnamed>"),
        prim.index()
    );
    if let Some(m) = prim.material().name() {
        s += &format!(" (material `{m}`)");
    }
    s
}

/// `(mesh, primitive, node, role)` of a primitive that is not excluded.
type Picked = (usize, usize, Option<usize>, Role);

/// Every primitive that is not excluded, file order.
fn pick_parts(doc: &gltf::Document, select: &MeshSelect) -> Result<Vec<Picked>, String> {
    let first_node = |m: usize| {
        doc.nodes()
            .find(|n| n.mesh().map(|mm| mm.index()) == Some(m))
            .map(|n| n.index())
    };
    let named_node = |name: &str| -> Result<gltf::Node, String> {
        doc.nodes().find(|n| n.name() == Some(name)).ok_or_else(|| {
            format!(
                "no node named `{name}` (nodes: {})",
                names(doc.nodes().map(|n| n.name()))
            )
        })
    };
    if select.parts.is_empty() {
        let mesh_index = pick_mesh(doc, select)?;
        let mesh = doc.meshes().nth(mesh_index).expect("index from pick_mesh");
        if select.primitive >= mesh.primitives().len() {
            return Err(format!(
                "mesh `{}` has {}; primitive {} does not exist",
                mesh.name().unwrap_or("mesh"),
                crate::core::text::count(mesh.primitives().len(), "primitive"),
                select.primitive
            ));
        }
        let node = match &select.node {
            Some(n) => Some(named_node(n)?.index()),
            None => first_node(mesh_index),
        };
        return Ok(vec![(mesh_index, select.primitive, node, Role::Deform)]);
    }
    // Resolve each rule's node once (an unknown node name is an error).
    let mut rule_nodes = Vec::with_capacity(select.parts.len());
    for r in &select.parts {
        rule_nodes.push(match &r.node {
            Some(n) => Some(named_node(n).map_err(|e| format!("recipe key {}: {e}", r.key))?),
            None => None,
        });
    }
    let mut matched = vec![false; select.parts.len()];
    let mut out = Vec::new();
    let mut all = Vec::new();
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            all.push(part_label(&mesh, &prim));
            let hit = select.parts.iter().enumerate().find(|(k, r)| {
                rule_nodes[*k]
                    .as_ref()
                    .is_none_or(|n| n.mesh().map(|m| m.index()) == Some(mesh.index()))
                    && r.mesh.as_deref().is_none_or(|m| mesh.name() == Some(m))
                    && r.primitive.is_none_or(|p| p == prim.index())
                    && r.material
                        .as_deref()
                        .is_none_or(|m| prim.material().name() == Some(m))
            });
            let Some((k, rule)) = hit else { continue };
            matched[k] = true;
            if rule.role == Role::Exclude {
                continue;
            }
            let node = rule_nodes[k]
                .as_ref()
                .map(|n| n.index())
                .or_else(|| first_node(mesh.index()));
            out.push((mesh.index(), prim.index(), node, rule.role.clone()));
        }
    }
    if let Some(k) = matched.iter().position(|&m| !m) {
        return Err(format!(
            "recipe key {}: matches no primitive (or only ones an earlier rule took); the file has: {}",
            select.parts[k].key,
            all.join(", ")
        ));
    }
    if !out.iter().any(|p| p.3 == Role::Deform) {
        return Err(format!(
            "no primitive is given `role: deform` (the file has: {})",
            all.join(", ")
        ));
    }
    Ok(out)
}

fn pick_mesh(doc: &gltf::Document, select: &MeshSelect) -> Result<usize, String> {
    if let Some(node_name) = &select.node {
        let node = doc
            .nodes()
            .find(|n| n.name() == Some(node_name.as_str()))
            .ok_or_else(|| {
                format!(
                    "no node named `{node_name}` (nodes: {})",
                    names(doc.nodes().map(|n| n.name()))
                )
            })?;
        let mesh = node
            .mesh()
            .ok_or_else(|| format!("node `{node_name}` has no mesh"))?;
        if let Some(mesh_name) = &select.mesh
            && mesh.name() != Some(mesh_name.as_str())
        {
            return Err(format!(
                "node `{node_name}` instances mesh `{}`, not `{mesh_name}`",
                mesh.name().unwrap_or("")
            ));
        }
        return Ok(mesh.index());
    }
    if let Some(mesh_name) = &select.mesh {
        return doc
            .meshes()
            .find(|m| m.name() == Some(mesh_name.as_str()))
            .map(|m| m.index())
            .ok_or_else(|| {
                format!(
                    "no mesh named `{mesh_name}` (meshes: {})",
                    names(doc.meshes().map(|m| m.name()))
                )
            });
    }
    match doc.meshes().len() {
        0 => Err("the file has no mesh".into()),
        1 => Ok(0),
        n => Err(format!(
            "the file has {n} meshes ({}); say which with `node:` or `mesh_name:`",
            names(doc.meshes().map(|m| m.name()))
        )),
    }
}

fn names<'a>(it: impl Iterator<Item = Option<&'a str>>) -> String {
    let v: Vec<String> = it
        .map(|n| format!("`{}`", n.unwrap_or("<unnamed>")))
        .collect();
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

/// Builds a one-node, one-mesh glTF document from OBJ data, positions scaled to metres.
///
/// Returns the JSON, the binary buffer and, per glTF vertex, the OBJ `v` index it came from.
fn obj_to_gltf(
    data: &obj::ObjData,
    name: &str,
    units_to_m: f64,
) -> Result<(Value, Vec<u8>, Vec<u32>), String> {
    if data.triangles.is_empty() {
        return Err("the OBJ file has no faces".into());
    }
    // Render vertices: one per distinct (v, vt, vn) corner, first-occurrence order.
    let use_uv = data
        .triangles
        .iter()
        .all(|t| t.iter().all(|c| c.vt.is_some()));
    let use_vn = data
        .triangles
        .iter()
        .all(|t| t.iter().all(|c| c.vn.is_some()));
    let key = |c: &obj::Corner| {
        (
            c.v,
            if use_uv { c.vt } else { None },
            if use_vn { c.vn } else { None },
        )
    };
    let mut corner_index = std::collections::BTreeMap::new();
    let mut render: Vec<obj::Corner> = Vec::new();
    let mut indices = Vec::with_capacity(data.triangles.len() * 3);
    for t in &data.triangles {
        for c in t {
            let k = key(c);
            let idx = *corner_index.entry(k).or_insert_with(|| {
                render.push(*c);
                render.len() as u32 - 1
            });
            indices.push(idx);
        }
    }
    let scaled: Vec<V3> = data
        .positions
        .iter()
        .map(|p| p.map(|c| c * units_to_m))
        .collect();
    let (welded, v_to_weld) = weld_exact(&scaled);
    let positions: Vec<[f32; 3]> = render
        .iter()
        .map(|c| scaled[c.v as usize].map(|x| x as f32))
        .collect();
    let normals: Vec<[f32; 3]> = if use_vn {
        render
            .iter()
            .map(|c| {
                crate::core::geom::normalize(data.normals[c.vn.expect("use_vn") as usize])
                    .map(|x| x as f32)
            })
            .collect()
    } else {
        let tris: Vec<[u32; 3]> = data
            .triangles
            .iter()
            .map(|t| t.map(|c| v_to_weld[c.v as usize]))
            .collect();
        let n = super::vertex_normals(&welded, &tris);
        render
            .iter()
            .map(|c| {
                let v = n[v_to_weld[c.v as usize] as usize];
                // glTF wants unit normals: give isolated vertices an arbitrary unit normal.
                if v == [0.0; 3] {
                    [0.0, 0.0, 1.0]
                } else {
                    v.map(|x| x as f32)
                }
            })
            .collect()
    };

    let mut json = json!({
        "asset": { "version": "2.0", "generator": "facebake (from OBJ)" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": name, "mesh": 0 }],
        "buffers": [{ "byteLength": 0 }],
    });
    let mut bin = super::bin::Bin::new();
    let mut w = BufferWriter {
        json: &mut json,
        bin: &mut bin,
    };
    let pos = w.push_vec3(&positions, Some(ARRAY_BUFFER));
    let nrm = w.push_vec3(&normals, Some(ARRAY_BUFFER));
    let mut attributes = json!({ "POSITION": pos, "NORMAL": nrm });
    if use_uv {
        // OBJ's v runs up from the bottom of the image, glTF's down from the top.
        let uvs: Vec<[f32; 2]> = render
            .iter()
            .map(|c| {
                let t = data.uvs[c.vt.expect("use_uv") as usize];
                [t[0] as f32, (1.0 - t[1]) as f32]
            })
            .collect();
        attributes["TEXCOORD_0"] = json!(w.push_vec2(&uvs, Some(ARRAY_BUFFER)));
    }
    let ind = w.push_indices(&indices, render.len());
    json["meshes"] = json!([{ "name": name, "primitives": [{ "attributes": attributes, "indices": ind, "mode": 4 }] }]);
    json["buffers"][0]["byteLength"] = json!(bin.len());
    Ok((json, bin.to_vec(), render.iter().map(|c| c.v).collect()))
}

/// Parses a glTF/GLB, also when its only unsupported required extensions are
/// KHR_mesh_quantization and EXT_meshopt_compression (which the gltf crate does not know):
/// for reading a file's structure (`facebake inspect` on a quantized or compressed bake),
/// not its vertex data.
pub fn parse_for_structure(bytes: &[u8]) -> Result<gltf::Gltf, String> {
    let g = gltf_guard::parse(bytes)?;
    // The crate's validation is not safe on untrusted input: ours first (gltf_guard).
    gltf_guard::check(g.document.as_json())?;
    let only_known = g
        .document
        .extensions_required()
        .all(|x| x == QUANTIZATION_EXTENSION || x == MESHOPT_EXTENSION);
    let blob = g.blob;
    let json = g.document.into_json();
    match gltf::Document::from_json(json.clone()) {
        Ok(document) => Ok(gltf::Gltf { document, blob }),
        Err(e) => {
            let unsupported_only = matches!(&e, gltf::Error::Validation(errs)
            if errs.iter().all(|(path, v)| {
                matches!(v, gltf::json::validation::Error::Unsupported)
                    && path.as_str().starts_with("extensionsRequired")
            }));
            if only_known && unsupported_only {
                Ok(gltf::Gltf {
                    document: gltf::Document::from_json_without_validation(json),
                    blob,
                })
            } else {
                Err(e.to_string())
            }
        }
    }
}

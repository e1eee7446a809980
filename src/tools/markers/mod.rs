//! `facebake markers`: making, checking and looking at marker maps.
//!
//! - `fit`: a map from a source's neutral marker cloud and 4–8 landmarks on the target
//!   ([`fit`]); every marker projected onto the target's outer surface ([`outer`]).
//! - `nodes`: a map from glTF nodes named like the markers ([`nodes`]).
//! - `check`: every marker of a map against the region its name says ([`regions`]).
//! - `preview`: a PNG of the target with the markers and their names.
//!
//! This file holds the commands' edges: loading the target, the source and the landmarks,
//! writing the map (atomically). Everything between is plain data.

pub mod nodes;

// The fit is plain data the bake may call too: it lives in `retarget`.
pub use crate::retarget::{fit, outer};

use std::path::{Path, PathBuf};

use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::core::read;
use crate::export::write::write_atomic;
use crate::io::mesh::gltf_load::{self, MeshSelect, TargetAsset};
use crate::io::mocap::{self, Units};
use crate::pipeline::recipe::{MarkerSpec, UpAxis};
use crate::retarget;
use crate::retarget::regions;

pub use fit::{Fit, FitOptions, SurfaceMode};

/// The target mesh and which primitive of it, as in a recipe's character.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSpec {
    pub path: PathBuf,
    pub select: MeshSelect,
    /// Units of an OBJ's coordinates (default m); not allowed for glTF.
    pub units: Option<Units>,
}

impl TargetSpec {
    fn is_obj(&self) -> bool {
        crate::io::mesh::is_obj(&self.path)
    }

    /// Metres per file unit.
    pub fn to_m(&self) -> Result<f64> {
        match (self.units, self.is_obj()) {
            (Some(_), false) => Err(usage(
                &self.path,
                "--units",
                "glTF is always in metres; --units is for OBJ files".into(),
            )),
            (u, _) => Ok(u.map_or(1.0, Units::to_m)),
        }
    }

    pub fn load(&self) -> Result<TargetAsset> {
        gltf_load::load(&self.path, &self.select, self.to_m()?)
    }
}

fn usage(path: &Path, key: &str, message: String) -> Error {
    Error::RecipeKey {
        path: path.to_path_buf(),
        key: key.to_string(),
        message,
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A source's neutral marker positions in metres, glTF axes (+Y up): from a mocap file at
/// `frame` (0-based row), or from a points YAML file (`.yaml`/`.yml`, see
/// [`crate::pipeline::recipe::points`]). `units` is used when the file states none; `up_axis`
/// overrides the points file's.
pub fn load_source(
    path: &Path,
    frame: usize,
    units: Option<Units>,
    up_axis: Option<UpAxis>,
) -> Result<Vec<(String, V3)>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "yaml" || ext == "yml" {
        let text = read::read_string(path, read::TEXT).map_err(|e| Error::io(path, e))?;
        let f = crate::pipeline::recipe::points::parse(&text, path)?;
        let to_m = f.units.or(units).map_or(1.0, Units::to_m);
        let up = up_axis.or(f.up_axis).unwrap_or(UpAxis::Y);
        return Ok(f
            .points
            .into_iter()
            .map(|(n, p)| (n, crate::clean::to_gltf_axes(geom::scale(p, to_m), up)))
            .collect());
    }
    let clip = mocap::load(path)?;
    let frames = clip.frame_count();
    if frame >= frames {
        return Err(usage(
            path,
            "--neutral-frame",
            format!("row {frame} does not exist (the file has {frames} frames)"),
        ));
    }
    let u = clip.units.or(units).ok_or_else(|| {
        usage(
            path,
            "--source-units",
            "the file does not state its units: give --source-units".into(),
        )
    })?;
    let m = clip.names.len();
    let missing: Vec<&str> = (0..m)
        .filter(|&k| !clip.present[frame * m + k])
        .map(|k| clip.names[k].as_str())
        .collect();
    if !missing.is_empty() {
        return Err(usage(
            path,
            "--neutral-frame",
            format!(
                "row {frame} lacks markers {}: pick a frame where every marker is recorded",
                missing.join(", ")
            ),
        ));
    }
    let up = up_axis.unwrap_or(UpAxis::Y);
    Ok((0..m)
        .map(|k| {
            let p = geom::scale(clip.positions[frame * m + k], u.to_m());
            (clip.names[k].clone(), crate::clean::to_gltf_axes(p, up))
        })
        .collect())
}

/// `NAME=VERTEX` or `NAME=X,Y,Z` (a point in the mesh file's coordinates).
pub fn parse_landmark(arg: &str) -> std::result::Result<(String, MarkerSpec), String> {
    let (name, place) = arg
        .split_once('=')
        .ok_or_else(|| format!("landmark `{arg}`: expected NAME=VERTEX or NAME=X,Y,Z"))?;
    let name = name.trim().to_string();
    let parts: Vec<&str> = place.split(',').map(str::trim).collect();
    let spec = match parts.as_slice() {
        [v] => MarkerSpec {
            vertex: Some(
                v.parse()
                    .map_err(|_| format!("landmark `{arg}`: `{v}` is not a vertex index"))?,
            ),
            ..Default::default()
        },
        [x, y, z] => {
            let mut p = [0.0; 3];
            for (o, s) in p.iter_mut().zip([x, y, z]) {
                *o = s
                    .parse()
                    .map_err(|_| format!("landmark `{arg}`: `{s}` is not a number"))?;
            }
            MarkerSpec {
                point: Some(p),
                ..Default::default()
            }
        }
        _ => {
            return Err(format!(
                "landmark `{arg}`: expected NAME=VERTEX or NAME=X,Y,Z"
            ));
        }
    };
    Ok((name, spec))
}

/// Reads a marker-map file (`markers:` mapping).
pub fn read_map(path: &Path) -> Result<Vec<(String, MarkerSpec)>> {
    let text = read::read_string(path, read::TEXT).map_err(|e| Error::io(path, e))?;
    Ok(crate::pipeline::recipe::parse_marker_map(&text, path)?
        .into_iter()
        .collect())
}

/// Resolves specs on the mesh (OBJ points in file units, as in recipes): name and
/// surface position (metres), with how far each `point` was from the surface.
pub fn resolve(
    asset: &TargetAsset,
    to_m: f64,
    specs: &[(String, MarkerSpec)],
    what: &str,
) -> Result<Vec<retarget::FeaturePoint>> {
    let scaled: Vec<(String, MarkerSpec)> = specs
        .iter()
        .map(|(n, s)| {
            let mut s = s.clone();
            s.point = s.point.map(|p| geom::scale(p, to_m));
            (n.clone(), s)
        })
        .collect();
    retarget::resolve_markers(&asset.mesh, &scaled).map_err(|bad| {
        Error::from_many(
            bad.into_iter()
                .map(|(marker, message)| Error::Marker {
                    character: format!("{} ({what})", file_name(&asset.path)),
                    marker,
                    message,
                })
                .collect(),
        )
    })
}

/// One marker of a written map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapEntry {
    pub name: String,
    /// On the surface, mesh space, metres.
    pub position: V3,
    pub triangle: usize,
    pub bary: [f64; 3],
    pub nearest_vertex: u32,
    /// Free text after the entry (how it was placed, distances, flags).
    pub note: String,
}

/// The marker-map YAML: `point:` entries (mesh space, in the file's units: `per_m` file
/// units per metre), which survive a re-export with another vertex order; the triangle,
/// barycentric and nearest vertex of this mesh in each comment.
pub fn map_yaml(header: &[String], entries: &[MapEntry], per_m: f64) -> String {
    let mut s = String::new();
    for h in header {
        s += &format!("# {h}\n");
    }
    s += "markers:\n";
    let w = entries.iter().map(|m| m.name.len()).max().unwrap_or(0) + 2;
    for m in entries {
        let key = format!("{}:", m.name);
        let p = m.position.map(|x| x * per_m);
        s += &format!(
            "  {key:<w$}{{ point: [{:.9}, {:.9}, {:.9}] }}  # t {} bary [{:.4}, {:.4}, {:.4}] | v {} | {}\n",
            p[0], p[1], p[2], m.triangle, m.bary[0], m.bary[1], m.bary[2], m.nearest_vertex, m.note
        );
    }
    s
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    write_atomic(path, text.as_bytes()).map_err(|e| Error::io(path, e))
}

/// `facebake markers fit`'s inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct FitRequest {
    pub target: TargetSpec,
    pub source: PathBuf,
    pub neutral_frame: usize,
    pub source_units: Option<Units>,
    pub up_axis: Option<UpAxis>,
    pub landmarks_file: Option<PathBuf>,
    pub landmarks: Vec<String>,
    pub options: FitOptions,
    pub out: PathBuf,
}

/// Fits, writes the map, returns the fit and a printable summary.
pub fn run_fit(req: &FitRequest) -> Result<(Fit, String)> {
    let asset = req.target.load()?;
    let to_m = req.target.to_m()?;
    let source = load_source(
        &req.source,
        req.neutral_frame,
        req.source_units,
        req.up_axis,
    )?;
    let mut specs: Vec<(String, MarkerSpec)> = match &req.landmarks_file {
        Some(p) => read_map(p)?,
        None => Vec::new(),
    };
    for a in &req.landmarks {
        let (n, s) = parse_landmark(a).map_err(|m| usage(&req.target.path, "--landmark", m))?;
        specs.retain(|(m, _)| *m != n);
        specs.push((n, s));
    }
    let lm = resolve(&asset, to_m, &specs, "landmarks")?;
    let landmarks = crate::retarget::named_positions(&lm);
    for (n, _) in &landmarks {
        if !source.iter().any(|(m, _)| m == n) {
            return Err(usage(
                &req.source,
                "--landmark",
                format!("`{n}` is not a marker of the source"),
            ));
        }
    }
    let fit = fit::fit(&asset.mesh, &source, &landmarks, &req.options).map_err(|message| {
        Error::Mesh {
            path: req.target.path.clone(),
            line: None,
            message: format!("fitting the markers: {message}"),
        }
    })?;
    let mm = 1e3;
    let header = vec![
        format!(
            "facebake marker map: {} markers of {} (row {}) on {} ({} welded vertices, {} triangles).",
            fit.markers.len(),
            file_name(&req.source),
            req.neutral_frame,
            file_name(&req.target.path),
            asset.mesh.positions.len(),
            fit.triangles
        ),
        "Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).".into(),
        format!(
            "Landmarks: {}.",
            landmarks.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
        ),
        fit_line(&fit),
        "point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.".into(),
    ];
    let entries: Vec<MapEntry> = fit
        .markers
        .iter()
        .map(|m| {
            let flags: Vec<&str> = fit
                .flags
                .iter()
                .filter(|f| f.marker == m.name)
                .map(|f| f.message.as_str())
                .collect();
            MapEntry {
                name: m.name.clone(),
                position: m.position,
                triangle: m.triangle,
                bary: m.bary,
                nearest_vertex: m.nearest_vertex,
                note: format!(
                    "{} | off {:.2} mm | similarity off {:.2} mm{}",
                    if m.landmark { "landmark" } else { "fitted" },
                    m.off_surface * mm / fit.scale,
                    m.similarity_off_surface * mm / fit.scale,
                    if flags.is_empty() {
                        String::new()
                    } else {
                        format!(" | FLAG: {}", flags.join("; "))
                    }
                ),
            }
        })
        .collect();
    write_text(&req.out, &map_yaml(&header, &entries, 1.0 / to_m))?;
    Ok((fit.clone(), fit_summary(&fit)))
}

/// The table `markers fit` prints.
/// The fit's numbers in one line.
fn fit_line(fit: &Fit) -> String {
    let mm = 1e3;
    format!(
        "similarity: scale {:.6}, rotation {:.2} deg, landmark residual RMS {:.2} mm, max {:.2} mm (target); warp sigma {:.1} mm; {} refinement passes; {} of {} triangles outer; face width {:.1} mm.",
        fit.scale,
        fit.rotation_deg,
        fit.landmark_rms * mm,
        fit.landmark_max * mm,
        fit.sigma * mm,
        fit.iterations,
        fit.outer_triangles,
        fit.triangles,
        fit.frame.width * mm
    )
}

/// Distances are printed in mm of the source face (mesh distance divided by the fit's
/// scale), so they compare across targets of any size and unit; the landmark residual and
/// sigma are in the target's mm.
pub fn fit_summary(fit: &Fit) -> String {
    let smm = 1e3 / fit.scale;
    let mut s = format!("{}\n", fit_line(fit));
    s += "distances below: mm of the source face (mesh distance / scale)\n";
    s += &format!(
        "{:<18} {:>9} {:>12} {:>14} {:>9}\n",
        "marker", "kind", "off (mm)", "sim off (mm)", "moved"
    );
    for m in &fit.markers {
        s += &format!(
            "{:<18} {:>9} {:>12.2} {:>14.2} {:>9.2}\n",
            m.name,
            if m.landmark { "landmark" } else { "fitted" },
            m.off_surface * smm,
            m.similarity_off_surface * smm,
            m.moved * smm
        );
    }
    let off: Vec<f64> = fit.markers.iter().map(|m| m.off_surface).collect();
    let rms = (off.iter().map(|d| d * d).sum::<f64>() / off.len().max(1) as f64).sqrt();
    s += &format!(
        "distance from the surface before projection: RMS {:.2} mm, max {:.2} mm (source face)\n",
        rms * smm,
        off.iter().copied().fold(0.0, f64::max) * smm
    );
    s += &flags_text(&fit.flags);
    s
}

fn flags_text(flags: &[regions::Flag]) -> String {
    if flags.is_empty() {
        return "regions: every marker is where its name says\n".into();
    }
    let mut s = format!(
        "regions: {}\n",
        crate::core::text::count(flags.len(), "flag")
    );
    for f in flags {
        s += &format!("  FLAG {}: {}\n", f.marker, f.message);
    }
    s
}

/// `facebake markers nodes`: the map from nodes named like markers (in `nodes_file`, or in
/// the target itself), projected onto the target's surface. Returns the summary and the
/// region flags.
pub fn run_nodes(
    target: &TargetSpec,
    nodes_file: Option<&Path>,
    out: &Path,
) -> Result<(String, Vec<regions::Flag>)> {
    let asset = target.load()?;
    if target.is_obj() {
        return Err(usage(
            &target.path,
            "target",
            "an OBJ file has no nodes: give a glTF target".into(),
        ));
    }
    let to_solve = asset.solve_to_scene.inverse().ok_or_else(|| Error::Mesh {
        path: target.path.clone(),
        line: None,
        message: "the mesh's node has a singular transform (a zero scale)".into(),
    })?;
    let json = match nodes_file {
        Some(p) => gltf_load::load(p, &MeshSelect::default(), 1.0)
            .map(|a| a.json)
            .or_else(|_| {
                let bytes = read::read(p, read::MESH).map_err(|e| Error::io(p, e))?;
                serde_json::from_slice(&bytes).map_err(|e| Error::Mesh {
                    path: p.to_path_buf(),
                    line: None,
                    message: format!("not glTF JSON: {e}"),
                })
            })?,
        None => asset.json.clone(),
    };
    let names: Vec<&str> = regions::LAYOUT.iter().map(|(n, _, _)| *n).collect();
    let found =
        nodes::marker_positions(&json, &to_solve, &names).map_err(|message| Error::Mesh {
            path: nodes_file.unwrap_or(&target.path).to_path_buf(),
            line: None,
            message,
        })?;
    if found.is_empty() {
        return Err(Error::Mesh {
            path: nodes_file.unwrap_or(&target.path).to_path_buf(),
            line: None,
            message: "no node is named like a marker (ForeHead_M, NoseHead, Mouth_Up, ...)".into(),
        });
    }
    let mut entries = Vec::new();
    let mut text = format!("{:<18} {:>14}\n", "marker", "off (mm)");
    for (name, p) in &found {
        let (t, b, d) = retarget::closest_point(&asset.mesh, *p).ok_or_else(|| Error::Mesh {
            path: target.path.clone(),
            line: None,
            message: "the mesh has no usable triangle".into(),
        })?;
        let q = retarget::surface_point(&asset.mesh, t, b);
        let nearest = retarget::nearest_corner(&asset.mesh, t, q);
        let user = asset
            .mesh
            .vertex_to_weld
            .iter()
            .position(|&w| w == nearest)
            .unwrap_or(0) as u32;
        text += &format!("{name:<18} {:>14.3}\n", d * 1e3);
        entries.push(MapEntry {
            name: name.clone(),
            position: q,
            triangle: t,
            bary: b,
            nearest_vertex: user,
            note: format!("node | off {:.3} mm", d * 1e3),
        });
    }
    let placed: Vec<(String, V3)> = entries
        .iter()
        .map(|e| (e.name.clone(), e.position))
        .collect();
    let flags = match regions::check(&placed) {
        Ok((_, f)) => f,
        Err(e) => {
            text += &format!("regions: not checked ({e})\n");
            Vec::new()
        }
    };
    let header = vec![
        format!(
            "facebake marker map: {} markers from glTF nodes of {} on {}.",
            entries.len(),
            file_name(nodes_file.unwrap_or(&target.path)),
            file_name(&target.path)
        ),
        "Written by `facebake markers nodes`: node origins through their parents' transforms, in the mesh node's space, projected onto the surface.".into(),
    ];
    write_text(out, &map_yaml(&header, &entries, 1.0))?;
    text += &format!(
        "{} of {} markers found as nodes\n",
        entries.len(),
        names.len()
    );
    text += &flags_text(&flags);
    Ok((text, flags))
}

/// A map resolved on its target: positions and the region check.
pub struct Checked {
    pub asset: TargetAsset,
    pub points: Vec<retarget::FeaturePoint>,
    pub frame: Option<regions::FaceFrame>,
    pub flags: Vec<regions::Flag>,
    pub text: String,
}

/// `facebake markers check`: resolves the map on the target and checks every marker's
/// region.
pub fn run_check(target: &TargetSpec, map: &Path) -> Result<Checked> {
    let asset = target.load()?;
    let to_m = target.to_m()?;
    let specs = read_map(map)?;
    let points = resolve(&asset, to_m, &specs, "map")?;
    let named = crate::retarget::layout_positions(&points);
    let mut text = format!(
        "{} markers of {} on {}\n",
        points.len(),
        file_name(map),
        file_name(&target.path)
    );
    let far: Vec<String> = points
        .iter()
        .filter_map(|f| {
            f.projected_from
                .filter(|&d| d > 1e-3 * asset.mesh.bbox_diagonal())
                .map(|d| format!("{} ({:.2} mm)", f.marker, d * 1e3))
        })
        .collect();
    if !far.is_empty() {
        text += &format!("points off the surface, projected: {}\n", far.join(", "));
    }
    let (frame, flags) = match regions::check(&named) {
        Ok((fr, mut f)) => {
            // Told by the map's own names; an `as:` says which layout marker it stands for.
            for g in &mut f {
                if let Some(p) = points.iter().find(|p| p.layout_name() == g.marker)
                    && p.marker != g.marker
                {
                    g.message = format!("(as {}) {}", g.marker, g.message);
                    g.marker = p.marker.clone();
                }
            }
            (Some(fr), f)
        }
        Err(e) => {
            text += &format!("regions: not checked ({e})\n");
            (None, Vec::new())
        }
    };
    text += &flags_text(&flags);
    Ok(Checked {
        asset,
        points,
        frame,
        flags,
        text,
    })
}

/// `facebake markers preview`: front and three-quarter views with the markers and their
/// names; flagged markers drawn larger, in magenta, their label prefixed with `!`.
pub fn run_preview(target: &TargetSpec, map: &Path, out: &Path, height: u32) -> Result<String> {
    use crate::tools::preview::markers::{Dot, marker_sheet};
    let c = run_check(target, map)?;
    let dots: Vec<Dot> = c
        .points
        .iter()
        .map(|f| {
            let flagged = c.flags.iter().any(|g| g.marker == f.marker);
            let colour = match regions::classify(f.layout_name()).map(|x| x.1) {
                _ if flagged => [230, 0, 200, 255],
                Some(regions::Region::UpperLip) => [220, 30, 30, 255],
                Some(regions::Region::LowerLip) => [30, 60, 220, 255],
                Some(regions::Region::MouthCorner) => [140, 0, 140, 255],
                Some(
                    regions::Region::UpperLid
                    | regions::Region::LowerLid
                    | regions::Region::EyeCorner,
                ) => [0, 130, 160, 255],
                Some(regions::Region::Brow | regions::Region::Forehead) => [20, 140, 40, 255],
                _ => [40, 40, 40, 255],
            };
            Dot {
                label: if flagged {
                    format!("!{}", f.marker)
                } else {
                    f.marker.clone()
                },
                position: f.position,
                colour,
                label_colour: if flagged { colour } else { [20, 20, 90, 255] },
                radius: if flagged { 4.0 } else { 2.5 },
            }
        })
        .collect();
    let m = &c.asset.mesh;
    let rot = c.frame.map(|f| f.view_rotation());
    let title = format!(
        "{}: {} markers, {} flagged",
        file_name(&target.path),
        c.points.len(),
        c.flags.len()
    );
    let focus: Vec<V3> = dots.iter().map(|d| d.position).collect();
    let img = marker_sheet(
        &m.positions,
        &m.triangles,
        None,
        &dots,
        rot.as_ref(),
        Some(&focus),
        &[0.0, 40.0],
        height,
        &title,
    );
    crate::tools::preview::write_png(out, &img)?;
    Ok(c.text)
}

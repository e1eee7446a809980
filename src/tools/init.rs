//! `facebake init`: a commented starter recipe for one target and one capture.
//!
//! What can be read from the files is filled in (paths relative to the new recipe, the
//! mesh to deform, the capture's units); what can be measured is suggested with the
//! measurement beside it: the neutral frame (as `neutral_frame: auto` would pick it), the
//! stable markers (the set whose mutual distances vary least over the take, i.e. the one
//! that moves most like a rigid skull) and the clips (the stretches where the stabilized
//! face moves away from the neutral pose). Everything else is a commented default.

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use crate::clean::auto_neutral;
use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::core::paths::relative;
use crate::io::mesh::gltf_load::{self, MeshSelect};
use crate::io::mocap::{self, MarkerClip};
use crate::tools::inspect::{self, Summary};

/// What `facebake init` was given.
#[derive(Debug, Clone, PartialEq)]
pub struct InitOptions {
    pub mesh: PathBuf,
    pub mocap: PathBuf,
    pub markers: Option<PathBuf>,
    /// Where the recipe will be written (paths in it are relative to its folder).
    pub recipe: PathBuf,
    /// Character name (default: the mesh's file stem).
    pub name: Option<String>,
    /// Frame rate for a capture that does not state one (CSV without a time column).
    pub rate_hz: Option<f64>,
}

/// A suggested clip: inclusive 0-based rows and where it moves most.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipGuess {
    pub first: usize,
    pub last: usize,
    pub peak_row: usize,
    /// Distance from the neutral pose at the peak (90th-percentile marker), file units.
    pub peak: f64,
}

/// What the capture suggests.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureGuess {
    pub neutral: usize,
    /// Up to 4 markers, and the largest standard deviation of a distance between two of
    /// them over the take (file units).
    pub stable: Vec<String>,
    pub stable_spread: f64,
    /// Threshold used for the clips (distance from neutral, file units).
    pub threshold: f64,
    pub clips: Vec<ClipGuess>,
    /// `z` when the capture's height above the floor is along Z.
    pub z_up: bool,
}

/// Frames as rows of optional positions.
fn rows(clip: &MarkerClip) -> Vec<Vec<Option<V3>>> {
    let m = clip.names.len();
    (0..clip.frame_count())
        .map(|f| {
            (0..m)
                .map(|k| clip.present[f * m + k].then(|| clip.positions[f * m + k]))
                .collect()
        })
        .collect()
}

/// The most rigid set of (up to) 4 markers: starting from the pair whose distance varies
/// least (among pairs at least half the median pair distance apart, so the set spans
/// the head), add the marker whose largest distance variation to the set is smallest
/// (again among markers that far from every member: a spread set gives a well-posed fit).
///
/// Markers named like skull landmarks (forehead, nose top or bridge, temples) are taken
/// first when there are at least 3: a take that moves only the brows would otherwise
/// make the still chin look rigid. Markers missing in more than 5% of the frames are
/// never taken.
fn stable_markers(data: &[Vec<Option<V3>>], names: &[String]) -> (Vec<usize>, f64) {
    let m = data.first().map_or(0, Vec::len);
    if m < 3 {
        return (Vec::new(), 0.0);
    }
    let recorded = |k: usize| data.iter().filter(|r| r[k].is_some()).count();
    let usable: Vec<bool> = (0..m)
        .map(|k| recorded(k) * 20 >= data.len() * 19)
        .collect();
    let skull: Vec<usize> = (0..m)
        .filter(|&k| usable[k])
        .filter(|&k| {
            let n = names[k].to_ascii_lowercase().replace(['_', ' ', '-'], "");
            ["forehead", "nosetop", "nosebridge", "nasion", "temple"]
                .iter()
                .any(|p| n.contains(p))
        })
        .collect();
    // Standard deviation and mean of every pair's distance over frames where both exist.
    let mut sd = vec![f64::INFINITY; m * m];
    let mut mean = vec![0.0; m * m];
    for i in 0..m {
        for j in i + 1..m {
            let d: Vec<f64> = data
                .iter()
                .filter_map(|r| Some(geom::dist(r[i]?, r[j]?)))
                .collect();
            if d.len() < 2 {
                continue;
            }
            let mu = d.iter().sum::<f64>() / d.len() as f64;
            let var = d.iter().map(|x| (x - mu) * (x - mu)).sum::<f64>() / d.len() as f64;
            for (a, b) in [(i, j), (j, i)] {
                sd[a * m + b] = var.sqrt();
                mean[a * m + b] = mu;
            }
        }
    }
    if skull.len() >= 3 {
        let spread = skull
            .iter()
            .flat_map(|&i| skull.iter().map(move |&j| (i, j)))
            .filter(|(i, j)| i < j)
            .map(|(i, j)| sd[i * m + j])
            .fold(0.0, f64::max);
        return (skull, spread);
    }
    let mut means: Vec<f64> = (0..m)
        .flat_map(|i| (i + 1..m).map(move |j| (i, j)))
        .map(|(i, j)| mean[i * m + j])
        .collect();
    means.sort_by(f64::total_cmp);
    let far = 0.5 * means[means.len() / 2];
    let Some((a, b)) = (0..m)
        .flat_map(|i| (i + 1..m).map(move |j| (i, j)))
        .filter(|&(i, j)| usable[i] && usable[j] && mean[i * m + j] >= far)
        .filter(|&(i, j)| sd[i * m + j].is_finite())
        .min_by(|&(i, j), &(k, l)| sd[i * m + j].total_cmp(&sd[k * m + l]))
    else {
        return (Vec::new(), 0.0);
    };
    let mut set = vec![a, b];
    let mut spread = sd[a * m + b];
    while set.len() < 4 {
        let worst = |k: usize| set.iter().map(|&s| sd[k * m + s]).fold(0.0, f64::max);
        let Some(k) = (0..m)
            .filter(|&k| usable[k] && !set.contains(&k))
            .filter(|&k| set.iter().all(|&s| mean[k * m + s] >= far))
            .min_by(|&x, &y| worst(x).total_cmp(&worst(y)))
        else {
            break;
        };
        if !worst(k).is_finite() {
            break;
        }
        spread = spread.max(worst(k));
        set.push(k);
    }
    (set, spread)
}

/// How far each frame's face is from the neutral pose: the 90th percentile of the marker
/// distances (a jaw or a brow moves a few markers a lot, so a mean would dilute it),
/// after fitting the stable markers rigidly onto their neutral places (head motion
/// removed); `None` where fewer than 3 stable markers are recorded.
fn motion(data: &[Vec<Option<V3>>], neutral: usize, stable: &[usize]) -> Vec<Option<f64>> {
    let n0 = &data[neutral];
    data.iter()
        .map(|r| {
            let pairs: Vec<(V3, V3)> = stable
                .iter()
                .filter_map(|&k| Some((r[k]?, n0[k]?)))
                .collect();
            let from: Vec<V3> = pairs.iter().map(|p| p.0).collect();
            let to: Vec<V3> = pairs.iter().map(|p| p.1).collect();
            let xf = geom::fit_transform(&from, &to, false).ok()?;
            let mut d: Vec<f64> = r
                .iter()
                .zip(n0)
                .filter_map(|(p, q)| Some(geom::dist(xf.apply((*p)?), (*q)?)))
                .collect();
            d.sort_by(f64::total_cmp);
            (!d.is_empty()).then(|| d[(d.len() - 1) * 9 / 10])
        })
        .collect()
}

/// Stretches where `motion` exceeds 12% of the way from its calm level (10th percentile)
/// to its peak level (99th): runs closer than 0.3 s merged, runs shorter than 0.25 s
/// dropped, 0.1 s of padding on each side.
fn segment(motion: &[Option<f64>], rate_hz: f64) -> (f64, Vec<ClipGuess>) {
    let mut v: Vec<f64> = motion.iter().flatten().copied().collect();
    if v.is_empty() {
        return (0.0, Vec::new());
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let threshold = q(0.10) + 0.12 * (q(0.99) - q(0.10));
    let frames = |s: f64| (s * rate_hz).round() as usize;
    let (merge, shortest, pad) = (frames(0.3), frames(0.25).max(2), frames(0.1));
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for (f, m) in motion.iter().enumerate() {
        if !m.is_some_and(|m| m > threshold) {
            continue;
        }
        match runs.last_mut() {
            Some(r) if f - r.1 <= merge => r.1 = f,
            _ => runs.push((f, f)),
        }
    }
    let last_row = motion.len() - 1;
    let clips = runs
        .into_iter()
        .filter(|(a, b)| b - a + 1 >= shortest)
        .map(|(a, b)| {
            let (first, last) = (a.saturating_sub(pad), (b + pad).min(last_row));
            let (peak_row, peak) = (first..=last)
                .filter_map(|f| Some((f, motion[f]?)))
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap_or((a, threshold));
            ClipGuess {
                first,
                last,
                peak_row,
                peak,
            }
        })
        .collect();
    (threshold, clips)
}

/// Neutral frame, stable markers, clips and up axis suggested by a capture.
pub fn guess(clip: &MarkerClip) -> Result<CaptureGuess, String> {
    let data = rows(clip);
    if data.len() < 2 {
        return Err("the capture has fewer than 2 frames".into());
    }
    let neutral = auto_neutral(&data).ok_or("no frame has every marker recorded")?;
    let (stable, stable_spread) = stable_markers(&data, &clip.names);
    let (threshold, clips) = if stable.len() >= 3 {
        segment(&motion(&data, neutral, &stable), clip.rate_hz)
    } else {
        (0.0, Vec::new())
    };
    let c = geom::centroid(&data[neutral].iter().flatten().copied().collect::<Vec<_>>());
    Ok(CaptureGuess {
        neutral,
        stable: stable.iter().map(|&k| clip.names[k].clone()).collect(),
        stable_spread,
        threshold,
        clips,
        z_up: c[2] > 2.0 * c[1].abs(),
    })
}

/// A name usable as a file stem and a YAML plain scalar.
fn slug(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let t = t.trim_matches('_').to_string();
    if t.is_empty() { "character".into() } else { t }
}

fn stem(p: &Path) -> String {
    slug(
        &p.file_stem()
            .map(|s| s.to_string_lossy())
            .unwrap_or_default(),
    )
}

/// YAML-quoted when needed.
fn scalar(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
        && !s.starts_with('-')
        && s.parse::<f64>().is_err()
        && !["true", "false", "null", "yes", "no", "on", "off", "auto"]
            .contains(&s.to_ascii_lowercase().as_str());
    if plain {
        s.to_string()
    } else {
        serde_json::to_string(s).expect("strings serialize")
    }
}

/// The mesh part: which mesh, how big, and a `mesh_name:` line when the file has several.
struct MeshInfo {
    select_line: Option<String>,
    description: String,
    obj_span: Option<f64>,
    /// The welded mesh, in file units (OBJ) or metres (glTF).
    mesh: crate::io::mesh::TargetMesh,
}

fn mesh_info(path: &Path) -> Result<MeshInfo> {
    let is_obj = crate::io::mesh::is_obj(path);
    let mut select = MeshSelect::default();
    let mut select_line = None;
    if !is_obj {
        let Summary::Gltf(g) = inspect::inspect(path)? else {
            unreachable!("glTF files summarise as glTF")
        };
        let with_vertices =
            |m: &inspect::MeshSummary| m.primitives.first().map_or(0, |p| p.vertices);
        if g.meshes.len() > 1 {
            let (i, m) = g
                .meshes
                .iter()
                .enumerate()
                .max_by_key(|(i, m)| (with_vertices(m), std::cmp::Reverse(*i)))
                .expect("several meshes");
            let others: Vec<String> = g
                .meshes
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, m)| m.name.clone().unwrap_or_else(|| "(unnamed)".into()))
                .collect();
            let comment = format!(
                "the largest of {} meshes ({} vertices); the others: {}",
                g.meshes.len(),
                with_vertices(m),
                others.join(", ")
            );
            if let Some(name) = &m.name {
                select.mesh = Some(name.clone());
                select_line = Some(format!("mesh_name: {}   # {comment}", scalar(name)));
            } else if let Some(node) = m.nodes.first() {
                select.node = Some(node.clone());
                select_line = Some(format!("node: {}   # {comment}", scalar(node)));
            }
        }
    }
    let asset = gltf_load::load(path, &select, 1.0)?;
    let mesh = &asset.mesh;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &mesh.positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let span = geom::dist(lo, hi);
    Ok(MeshInfo {
        select_line,
        description: format!(
            "{} vertices, {} triangles, {} across",
            mesh.render_to_weld.len(),
            mesh.triangles.len(),
            if is_obj {
                format!("{span:.3} units")
            } else {
                format!("{:.0} mm", span * 1e3)
            }
        ),
        obj_span: is_obj.then_some(span),
        mesh: asset.mesh,
    })
}

/// Metres per OBJ unit that make the mapped face the performer's size: the scale that fits
/// the capture's neutral markers (metres) to the map's points on the mesh (file units),
/// as the bake aligns them. None when fewer than 4 mapped markers are in the neutral frame
/// or the map does not resolve.
fn per_unit_from_capture(
    mesh: &crate::io::mesh::TargetMesh,
    markers: &std::collections::BTreeMap<String, crate::pipeline::recipe::MarkerSpec>,
    clip: &MarkerClip,
    neutral: usize,
    capture_to_m: f64,
) -> Option<f64> {
    let m = clip.names.len();
    let (specs, source): (Vec<_>, Vec<V3>) = markers
        .iter()
        .filter_map(|(name, spec)| {
            let k = clip.marker_index(name)?;
            clip.present[neutral * m + k].then(|| {
                let p = clip.positions[neutral * m + k];
                ((name.clone(), spec.clone()), geom::scale(p, capture_to_m))
            })
        })
        .unzip();
    if specs.len() < 4 {
        return None;
    }
    let target: Vec<V3> = crate::retarget::resolve_markers(mesh, &specs)
        .ok()?
        .iter()
        .map(|f| f.position)
        .collect();
    let (_, report) =
        crate::retarget::align(&source, &target, crate::pipeline::recipe::Align::Scale).ok()?;
    (report.scale.is_finite() && report.scale > 0.0).then(|| 1.0 / report.scale)
}

/// A head's size: the bounding-box diagonal of a head mesh, in metres.
const HEAD_SPAN_M: RangeInclusive<f64> = 0.15..=0.6;

/// The span of a face's markers (bounding-box diagonal of the neutral pose), in metres:
/// the 41 markers of the demo capture span 0.14 m, those of the animface takes 0.25 m.
const FACE_MARKERS_SPAN_M: RangeInclusive<f64> = 0.08..=0.45;

/// The unit (mm, cm or m) in which `span` file units are `size` metres, if exactly one is.
fn units_guess(span: f64, size: &RangeInclusive<f64>) -> Option<&'static str> {
    let fits: Vec<&str> = [("m", 1.0), ("cm", 0.01), ("mm", 0.001)]
        .into_iter()
        .filter(|(_, to_m)| size.contains(&(span * to_m)))
        .map(|(u, _)| u)
        .collect();
    (fits.len() == 1).then(|| fits[0])
}

/// The unit in which an OBJ `span` units across (bounding-box diagonal) is a head's size,
/// if exactly one is.
fn obj_units_guess(span: f64) -> Option<&'static str> {
    units_guess(span, &HEAD_SPAN_M)
}

/// Bounding-box diagonal of the markers present in `frame`, in file units.
fn marker_span(clip: &MarkerClip, frame: usize) -> f64 {
    let m = clip.names.len();
    let present: Vec<V3> = (0..m)
        .filter(|&k| clip.present[frame * m + k])
        .map(|k| clip.positions[frame * m + k])
        .collect();
    crate::io::mesh::bbox_diagonal(&present)
}

/// Ignored CSV columns tried as a label column, in file order: init reads the file once
/// more for each.
const LABEL_COLUMNS_TRIED: usize = 8;

/// A CSV column whose text labels mark segments of the take (at least two runs, ten frames
/// a run on average), and those runs: `(column, [(label, first row, last row)])`.
fn label_column_guess(
    opts: &InitOptions,
    loaded: &mocap::Loaded,
) -> Option<(String, Vec<mocap::LabelRun>)> {
    let frames = loaded.clip.frame_count();
    loaded
        .ignored_columns
        .iter()
        .take(LABEL_COLUMNS_TRIED)
        .find_map(|column| {
            let mut o = mocap::LoadOptions::with_rate(opts.rate_hz);
            o.csv.label_column = Some(column.clone());
            let labels = mocap::load_with(&opts.mocap, &o).ok()?.frame_labels?;
            let runs = mocap::label_runs(&labels);
            let text = runs.iter().any(|(l, ..)| l.parse::<f64>().is_err());
            (text && runs.len() >= 2 && runs.len() * 10 <= frames).then(|| (column.clone(), runs))
        })
}

/// The text of a starter recipe, and notes for the user (stderr).
pub fn starter_recipe(opts: &InitOptions) -> Result<(String, Vec<String>)> {
    let base = opts
        .recipe
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let mesh = mesh_info(&opts.mesh)?;
    let loaded = mocap::load_with(&opts.mocap, &mocap::LoadOptions::with_rate(opts.rate_hz))?;
    let labelled = label_column_guess(opts, &loaded);
    let clip = loaded.clip;
    let g = guess(&clip).map_err(|message| Error::Mocap {
        path: opts.mocap.clone(),
        line: None,
        column: None,
        message,
    })?;
    // A file that does not state its units: the unit its markers' span suggests, if any
    // (then the millimetres in the comments below are in it too).
    let span = marker_span(&clip, g.neutral);
    let guessed = clip
        .units
        .is_none()
        .then(|| units_guess(span, &FACE_MARKERS_SPAN_M))
        .flatten();
    let capture_unit = clip.units.or_else(|| guessed.and_then(mocap::Units::parse));
    let map_markers = match &opts.markers {
        Some(map) => {
            let text = crate::core::read::read_string(map, crate::core::read::TEXT)
                .map_err(|e| Error::io(map, e))?;
            Some((map, crate::pipeline::recipe::parse_marker_map(&text, map)?))
        }
        None => None,
    };
    let mut w = Starter {
        opts,
        base,
        mesh,
        clip,
        g,
        labelled,
        span,
        guessed,
        capture_unit,
        mm: capture_unit.map_or(1.0, |u| u.to_m() * 1e3),
        map_markers,
        s: String::new(),
        notes: Vec::new(),
    };
    w.header();
    w.character();
    w.expression();
    w.solve_and_output();
    Ok((w.s, w.notes))
}

/// What the starter recipe is written from (the mesh, the capture and what was guessed
/// from them), and the recipe text and notes written so far.
struct Starter<'a> {
    opts: &'a InitOptions,
    /// The recipe's folder: paths in it are relative to this.
    base: PathBuf,
    mesh: MeshInfo,
    clip: MarkerClip,
    g: CaptureGuess,
    /// A CSV label column and its runs, when one marks segments of the take.
    labelled: Option<(String, Vec<mocap::LabelRun>)>,
    /// The markers' span at the neutral frame, file units.
    span: f64,
    /// The unit the span suggests, for a file that does not state its units.
    guessed: Option<&'static str>,
    /// The capture's unit, stated or guessed.
    capture_unit: Option<mocap::Units>,
    /// Millimetres per capture unit (1 when the unit is unknown).
    mm: f64,
    map_markers: Option<(
        &'a PathBuf,
        std::collections::BTreeMap<String, crate::pipeline::recipe::MarkerSpec>,
    )>,
    s: String,
    notes: Vec<String>,
}

impl Starter<'_> {
    /// `p` relative to the recipe's folder, as a YAML scalar.
    fn rel(&self, p: &Path) -> String {
        scalar(&relative(p, &self.base))
    }

    /// The comment at the top: what the recipe was written from and what to do next.
    fn header(&mut self) {
        let (opts, clip) = (self.opts, &self.clip);
        let units = clip.units.map(|u| u.as_str()).unwrap_or("file units");
        let s = &mut self.s;
        *s += "# facebake starter recipe, written by `facebake init` from\n";
        *s += &format!(
            "#   mesh:  {} ({})\n",
            relative(&opts.mesh, &self.base),
            self.mesh.description
        );
        *s += &format!(
            "#   mocap: {} ({} markers, {} frames at {} Hz, {})\n",
            relative(&opts.mocap, &self.base),
            clip.names.len(),
            clip.frame_count(),
            clip.rate_hz,
            units
        );
        *s += "# Suggestions measured on the capture are marked `suggested`: check them with\n";
        *s += "# `facebake inspect` and rename the clips. Every path is relative to this file;\n";
        *s += "# every key, its default and unit: docs/recipe.md. Then `facebake check` and\n";
        *s += "# `facebake bake` this file.\n";
        *s += "version: 1\n\ncharacters:\n";
    }

    /// The `characters:` entry: name, mesh, its units and the markers.
    fn character(&mut self) {
        let opts = self.opts;
        let name = scalar(
            &opts
                .name
                .clone()
                .map_or_else(|| stem(&opts.mesh), |n| slug(&n)),
        );
        self.s += &format!("  - name: {name}                  # output file stem: <name>.glb\n");
        self.s += &format!("    mesh: {}\n", self.rel(&opts.mesh));
        if let Some(line) = &self.mesh.select_line {
            self.s += &format!("    {line}\n");
        }
        if let Some(span) = self.mesh.obj_span {
            self.mesh_units(span);
        }
        self.markers();
    }

    /// An OBJ's `units:` line: a named unit its size suggests, else the one that fits the
    /// mapped markers to the capture, else a placeholder (and a note).
    fn mesh_units(&mut self, span: f64) {
        let guess = obj_units_guess(span);
        // No named unit makes the mesh a head: with a marker map and a capture in known
        // units, the unit that makes the mapped face the performer's size (what `check`
        // would suggest).
        let fitted = self
            .map_markers
            .as_ref()
            .zip(self.capture_unit)
            .filter(|_| guess.is_none())
            .and_then(|((_, markers), u)| {
                per_unit_from_capture(
                    &self.mesh.mesh,
                    markers,
                    &self.clip,
                    self.g.neutral,
                    u.to_m(),
                )
            });
        let s = &mut self.s;
        match (guess, fitted) {
            (Some(u), _) => {
                *s += &format!(
                    "    units: {u}                     # OBJ coordinates: mm, cm or m; guessed: the mesh is {span:.3} units across, a head in {u}\n"
                )
            }
            (None, Some(per_unit)) => {
                let value = crate::pipeline::recipe::MeshUnits::fitting(per_unit);
                *s += &format!(
                    "    units: {value}                # OBJ coordinates: mm, cm, m or metres per unit; suggested: the mapped markers at the size of the performer's (the mesh is {span:.3} units across, a head in no named unit)\n"
                );
            }
            (None, None) => {
                *s += &format!(
                    "    units: m                      # OBJ coordinates: mm, cm, m or metres per unit: UNKNOWN, set them (the mesh is {span:.3} units across; a head is 0.15-0.6 m; `facebake check` suggests a value from the capture)\n"
                );
                self.notes.push(format!(
                    "{} is {span:.3} units across, not a head's size in m, cm or mm: `units: m` is a placeholder; set `units` (it scales the report's mm and the output's size; `facebake check` suggests metres per unit from the capture)",
                    self.opts.mesh.display()
                ));
            }
        }
    }

    /// The `marker_file:` line (and a note on mapped markers the capture lacks), or a
    /// commented template to fill in when no map was given.
    fn markers(&mut self) {
        let clip = &self.clip;
        match &self.map_markers {
            Some((map, markers)) => {
                let unknown: Vec<&str> = markers
                    .keys()
                    .filter(|k| clip.marker_index(k).is_none())
                    .map(String::as_str)
                    .collect();
                self.s += &format!(
                    "    marker_file: {}   # {} of the capture's {} markers are mapped\n",
                    self.rel(map),
                    markers.len() - unknown.len(),
                    clip.names.len()
                );
                if !unknown.is_empty() {
                    self.notes.push(format!(
                        "{}: {} not in the capture: {} (check will fail until they are renamed or removed)",
                        map.display(),
                        crate::core::text::count(unknown.len(), "mapped marker"),
                        unknown.join(", ")
                    ));
                }
            }
            None => {
                let s = &mut self.s;
                *s += "    # No marker map was given (facebake init --markers MAP). Map the capture's\n";
                *s += "    # markers to places on the mesh, here or in a file (`marker_file: MAP.yaml`\n";
                *s += "    # with a `markers:` mapping): a vertex index, { triangle: T, bary: [a, b, c] }\n";
                *s += "    # or { point: [x, y, z] } (projected onto the surface).\n";
                *s += "    # markers:\n";
                for n in &clip.names {
                    *s += &format!("    #   {}: VERTEX\n", scalar(n));
                }
                self.notes.push(
                    "no --markers: fill in characters[0].markers before baking (check fails until then)"
                        .into(),
                );
            }
        }
    }

    /// The `expressions:` entry: the capture file, its units, rate and axis, the
    /// suggested neutral, stable markers and clips.
    fn expression(&mut self) {
        let opts = self.opts;
        self.s += "\nexpressions:\n";
        self.s += &format!("  - name: {}\n", scalar(&stem(&opts.mocap)));
        self.s += &format!("    file: {}\n", self.rel(&opts.mocap));
        self.capture_units();
        let (s, g) = (&mut self.s, &self.g);
        if let Some(r) = opts.rate_hz {
            *s += &format!(
                "    rate_hz: {r}                    # given to init with --rate: the file's own rate, if it states one, wins\n"
            );
        }
        *s += &format!(
            "    up_axis: {}                      # suggested: the capture's height above the floor is along {}\n",
            if g.z_up { "z" } else { "y" },
            if g.z_up { "Z" } else { "Y" }
        );
        let neutral_run = self.labelled.as_ref().and_then(|(_, runs)| {
            runs.iter()
                .find(|(l, ..)| l.to_ascii_lowercase().contains("neutral"))
        });
        match neutral_run {
            Some((l, a, b)) => {
                *s += &format!(
                    "    neutral_clip: {}             # suggested: the rest pose is picked among its rows ({a}-{b}), as `auto` does\n",
                    scalar(l)
                )
            }
            None => {
                *s += &format!(
                    "    neutral_frame: {}                # suggested: the calmest frame near the median pose (what `auto` picks)\n",
                    g.neutral
                )
            }
        }
        if g.stable.len() >= 3 {
            *s += &format!(
                "    stable_markers: [{}]   # suggested: skull markers; their distances vary <= {:.2} mm in this take\n",
                g.stable
                    .iter()
                    .map(|n| scalar(n))
                    .collect::<Vec<_>>()
                    .join(", "),
                g.stable_spread * self.mm
            );
        } else {
            *s += "    # stable_markers: [A, B, C]      # markers that move only with the skull (>= 3)\n";
        }
        self.clips();
    }

    /// The capture's `units:` line: stated by the file (commented), guessed from the
    /// markers' span, or a placeholder (with a note).
    fn capture_units(&mut self) {
        let (s, span) = (&mut self.s, self.span);
        match self.clip.units {
            Some(u) => {
                *s += &format!(
                    "    # units: {}                    # stated by the file\n",
                    u.as_str()
                )
            }
            None => match self.guessed {
                Some(u) => {
                    *s += &format!(
                        "    units: {u}                       # the file does not state its units; guessed: its markers span {span:.3} units, a face in {u}\n"
                    );
                    self.notes.push(format!(
                            "{} does not state its units: `units: {u}` is guessed from the markers' span ({span:.3} units)",
                            self.opts.mocap.display()
                        ));
                }
                None => {
                    *s += &format!(
                        "    units: mm                       # the file does not state its units: UNKNOWN, set them (its markers span {span:.3} units; a face's markers span 0.08-0.45 m)\n"
                    );
                    self.notes.push(format!(
                            "{} does not state its units and its markers span {span:.3} units, not a face's size in mm, cm or m: `units: mm` is a placeholder; set `units`",
                            self.opts.mocap.display()
                        ));
                }
            },
        }
    }

    /// The clips: from a CSV label column when one marks the take, else the segments
    /// that move away from neutral, else a comment that the file is one clip.
    fn clips(&mut self) {
        let (s, g, clip, mm) = (&mut self.s, &self.g, &self.clip, self.mm);
        if let Some((column, runs)) = &self.labelled {
            *s += &format!(
                "    csv: {{ label_column: {} }}   # suggested: its labels mark {} segments of the take\n",
                scalar(column),
                runs.len()
            );
            *s += "    clips_from_labels: true      # one clip per run of equal labels, named after it; rows 0-based, inclusive:\n";
            for (l, a, b) in runs {
                *s += &format!(
                    "    #   {l}: rows {a}-{b} ({:.2} s)\n",
                    (b - a + 1) as f64 / clip.rate_hz
                );
            }
        } else if g.clips.is_empty() {
            *s += "    # clips: none found; the whole file is one clip named after the set\n";
        } else {
            *s += &format!(
                "    clips:   # suggested: where a tenth of the markers are over {:.1} mm from neutral (head motion removed); rows are 0-based, inclusive\n",
                g.threshold * mm
            );
            for (i, c) in g.clips.iter().enumerate() {
                *s += &format!(
                    "      - {{ name: clip_{:02}, frames: [{}, {}] }}   # {:.2} s, peak {:.1} mm at row {}\n",
                    i + 1,
                    c.first,
                    c.last,
                    (c.last - c.first + 1) as f64 / clip.rate_hz,
                    c.peak * mm,
                    c.peak_row
                );
            }
        }
    }

    /// The `solve:` and `output:` sections: the defaults, spelled out to edit.
    fn solve_and_output(&mut self) {
        let s = &mut self.s;
        *s += "\nsolve:\n";
        *s += "  method: laplacian        # or rbf\n";
        *s += "  weights: convex          # mean-value weights (the seed paper's); cotangent, uniform\n";
        *s +=
            "  constraint_weight: 5.0   # soft-constraint weight; marker residual falls as 1/w^2\n";
        *s += "\noutput:\n";
        *s += "  dir: out                 # relative to this file; --out overrides it\n";
        *s += "  format: glb              # or gltf (.gltf + .bin)\n";
        *s += "  targets: keyshapes       # one morph target per clip (its apex); or frames\n";
        *s += "  animations: true         # one weights animation per clip\n";
    }
}

#[cfg(test)]
mod tests {
    use super::obj_units_guess;

    #[test]
    fn obj_units_are_guessed_from_a_heads_size_or_not_at_all() {
        assert_eq!(obj_units_guess(0.3), Some("m"));
        assert_eq!(obj_units_guess(31.0), Some("cm")); // the ICT face
        assert_eq!(obj_units_guess(330.0), Some("mm")); // Suzanne subdiv
        assert_eq!(obj_units_guess(12.8), None); // Lee Perry-Smith: unit unknown
        assert_eq!(obj_units_guess(2.7), None); // Suzanne low-poly (Blender units)
    }

    #[test]
    fn capture_units_are_guessed_from_a_faces_markers_or_not_at_all() {
        let face = |span| super::units_guess(span, &super::FACE_MARKERS_SPAN_M);
        assert_eq!(face(144.0), Some("mm")); // the demo capture
        assert_eq!(face(24.9), Some("cm")); // the animface takes
        assert_eq!(face(0.2), Some("m"));
        assert_eq!(face(0.829), None); // blenderface Subject_01: its own units
        assert_eq!(face(3.0), None);
    }
}

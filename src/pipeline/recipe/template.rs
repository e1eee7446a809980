//! A template expression set resolved: the template face's files, its point map and the
//! morph targets it gives (which shapes, in which order, under which names).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{ExpressionSetSpec, MarkerSpec, Naming, TemplateSpec};
use crate::core::arkit::{self, Convention, Match};
use crate::core::error::{Error, Result};
use crate::core::paths::normalize;
use crate::retarget::correspond::is_point_name;

/// Most dense correspondence points a template set may ask for.
pub const MAX_POINTS: usize = 20_000;

/// A template face, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplatePlan {
    /// The neutral mesh; checked to exist.
    pub neutral: PathBuf,
    /// glTF neutral: the node whose mesh holds the shapes.
    pub node: Option<String>,
    /// Metres per unit of the template's coordinates.
    pub units_to_m: f64,
    /// The template's point map, sorted by name; `point:` places in metres.
    pub markers: Vec<(String, MarkerSpec)>,
    /// Where the map came from (recipe or marker file), for messages.
    pub markers_from: PathBuf,
    /// Dense correspondence points beside the map's (`points`), if any.
    pub points: Option<usize>,
    /// What resolving noticed (a shape that is not an ARKit one, an ARKit shape missing),
    /// for the report of every character the set is baked onto.
    pub warnings: Vec<String>,
}

/// One morph target of a template set.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateClip {
    pub template: Arc<TemplatePlan>,
    /// The shapes whose motions add up to this target: one; both halves of an ARKit shape
    /// the template has per side; none for an empty target of a `complete` set.
    pub shapes: Vec<ShapeRef>,
}

/// Where a template's shape is.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum ShapeRef {
    /// An OBJ on the neutral's topology.
    File(PathBuf),
    /// A morph target of the glTF neutral, by index.
    Target(usize),
}

impl TemplateClip {
    /// The shape files this target reads (none for glTF targets).
    pub fn files(&self) -> impl Iterator<Item = &PathBuf> {
        self.shapes.iter().filter_map(|s| match s {
            ShapeRef::File(p) => Some(p),
            ShapeRef::Target(_) => None,
        })
    }
}

/// A target of the set: its name and what it is made of.
pub struct TemplateTarget {
    pub name: String,
    pub clip: TemplateClip,
}

/// Resolves the template of set `set` (recipe key `skey`), whose point map (read as a
/// character's) and its file are `map`; `dir` is the recipe's folder and `existing` the
/// recipe's check of a path at a key (against `dir`, a regular file).
pub fn resolve(
    recipe_path: &Path,
    dir: &Path,
    existing: &dyn Fn(String, &Path) -> Result<PathBuf>,
    skey: &str,
    set: &ExpressionSetSpec,
    t: &TemplateSpec,
    map: (BTreeMap<String, MarkerSpec>, PathBuf),
) -> Result<Vec<TemplateTarget>> {
    let tkey = format!("{skey}.template");
    let err = |key: String, message: String| Error::RecipeKey {
        path: recipe_path.into(),
        key,
        message,
    };
    for (given, key) in [
        (set.file.is_some(), "file"),
        (set.clips.is_some(), "clips"),
        (set.clips_from_labels, "clips_from_labels"),
        (set.neutral_clip.is_some(), "neutral_clip"),
        (set.neutral_frame.is_some(), "neutral_frame"),
        (set.stable_markers.is_some(), "stable_markers"),
        (set.gaps.is_some(), "gaps"),
        (set.smoothing.is_some(), "smoothing"),
        (set.csv.is_some(), "csv"),
        (set.rate_hz.is_some(), "rate_hz"),
        (set.units.is_some(), "units"),
        (set.up_axis.is_some(), "up_axis"),
    ] {
        if given {
            return Err(err(
                format!("{skey}.{key}"),
                format!(
                    "`{key}` is for captures; a set with `template` takes its shapes from the template{}",
                    if key == "units" {
                        " (give the template's `units` inside `template:`)"
                    } else {
                        ""
                    }
                ),
            ));
        }
    }
    let neutral = existing(format!("{tkey}.neutral"), &t.neutral)?;
    let obj = crate::io::mesh::is_obj(&neutral);
    if !obj {
        for (given, key) in [(t.shapes.is_some(), "shapes"), (t.units.is_some(), "units")] {
            if given {
                return Err(err(
                    format!("{tkey}.{key}"),
                    format!(
                        "{}: a glTF template's shapes are its morph targets, in metres; `{key}` is for an OBJ neutral",
                        neutral.display()
                    ),
                ));
            }
        }
    } else if t.node.is_some() {
        return Err(err(
            format!("{tkey}.node"),
            "`node` picks the mesh of a glTF template; an OBJ has none".into(),
        ));
    }
    if let Some(n) = t.points
        && !(1..=MAX_POINTS).contains(&n)
    {
        return Err(err(
            format!("{tkey}.points"),
            format!(
                "{n} points: give 1 to {MAX_POINTS} (or leave `points` out for the map's points only)"
            ),
        ));
    }
    let units_to_m = t.units.map_or(1.0, |u| u.to_m());
    let (markers, markers_from) = map;
    if t.points.is_some()
        && let Some(name) = markers.keys().find(|n| is_point_name(n))
    {
        return Err(err(
            format!("{tkey}.points"),
            format!(
                "the map's point `{name}` has the form of a correspondence point's name (cp0000, …); rename it in {}",
                markers_from.display()
            ),
        ));
    }
    let markers: Vec<(String, MarkerSpec)> = markers
        .into_iter()
        .map(|(k, mut v)| {
            v.point = v.point.map(|p| p.map(|x| x * units_to_m));
            (k, v)
        })
        .collect();

    let shapes = if obj {
        let folder = match &t.shapes {
            Some(s) => normalize(&dir.join(s)),
            None => neutral.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        list_shapes(&folder, &neutral).map_err(|m| err(format!("{tkey}.shapes"), m))?
    } else {
        crate::io::mesh::morphs::target_names(&neutral, t.node.as_deref())
            .map_err(|m| {
                err(
                    format!("{tkey}.neutral"),
                    format!("{}: {m}", neutral.display()),
                )
            })?
            .into_iter()
            .enumerate()
            .map(|(i, n)| (n, ShapeRef::Target(i)))
            .collect()
    };
    let shapes = match &t.include {
        None => shapes,
        Some(wanted) => {
            include(&shapes, wanted).map_err(|(i, m)| err(format!("{tkey}.include[{i}]"), m))?
        }
    };
    let naming = t.naming.unwrap_or(Naming::Template);
    let convention = naming.convention();
    if t.complete && convention == Convention::Template {
        return Err(err(
            format!("{tkey}.complete"),
            "a complete set is ARKit's 52 shapes: give `naming: arkit`, `livelink` or `suffix`"
                .into(),
        ));
    }
    let mut warnings = Vec::new();
    let named = name_targets(&shapes, convention, &mut warnings);
    // Two files under one target name would write the name twice.
    for (k, (name, files)) in named.iter().enumerate() {
        if let Some((_, other)) = named[..k].iter().find(|(n, _)| n == name) {
            return Err(err(
                format!("{tkey}.naming"),
                format!(
                    "shapes {} and {} are both named `{name}` as {}",
                    shown(&other[0]),
                    shown(&files[0]),
                    convention.as_str()
                ),
            ));
        }
    }
    let mut targets = named;
    if convention != Convention::Template && t.include.is_none() {
        let missing: Vec<&str> = arkit::NAMES
            .iter()
            .copied()
            .filter(|n| {
                !targets
                    .iter()
                    .any(|(name, _)| arkit::canonical(name) == Some(n))
            })
            .collect();
        if !missing.is_empty() {
            if t.complete {
                warnings.push(format!(
                    "the template has no {}: written as empty targets (`complete: true`)",
                    missing.join(", ")
                ));
                for n in &missing {
                    targets.push((arkit::spell(n, convention), Vec::new()));
                }
                targets.sort_by_key(|(name, _)| order(name));
            } else {
                warnings.push(format!(
                    "the template has no {} (`complete: true` writes an empty target for each)",
                    missing.join(", ")
                ));
            }
        }
    }
    let template = Arc::new(TemplatePlan {
        neutral,
        node: t.node.clone(),
        units_to_m,
        markers,
        markers_from,
        points: t.points,
        warnings,
    });
    Ok(targets
        .into_iter()
        .map(|(name, shapes)| TemplateTarget {
            name,
            clip: TemplateClip {
                template: template.clone(),
                shapes,
            },
        })
        .collect())
}

fn shown(s: &ShapeRef) -> String {
    match s {
        ShapeRef::File(p) => p.display().to_string(),
        ShapeRef::Target(i) => format!("morph target {i}"),
    }
}

/// Every OBJ in `folder` but the neutral, as (file stem, path), sorted by name.
fn list_shapes(
    folder: &Path,
    neutral: &Path,
) -> std::result::Result<Vec<(String, ShapeRef)>, String> {
    let entries = std::fs::read_dir(folder)
        .map_err(|e| format!("cannot list the shapes folder {}: {e}", folder.display()))?;
    let mut shapes = Vec::new();
    for entry in entries.flatten() {
        let path = normalize(&entry.path());
        if path == neutral || !path.is_file() || !crate::io::mesh::is_obj(&path) {
            continue;
        }
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
            continue;
        };
        shapes.push((stem.to_string(), ShapeRef::File(path)));
    }
    shapes.sort();
    if shapes.is_empty() {
        return Err(format!(
            "{} holds no shape (.obj files other than the neutral)",
            folder.display()
        ));
    }
    Ok(shapes)
}

/// The shapes `wanted` names (a template name, or an ARKit name in any convention, which
/// takes both halves of a shape the template has per side), in the template's order.
fn include(
    shapes: &[(String, ShapeRef)],
    wanted: &[String],
) -> std::result::Result<Vec<(String, ShapeRef)>, (usize, String)> {
    let mut keep = vec![false; shapes.len()];
    for (i, w) in wanted.iter().enumerate() {
        let want = arkit::identify(w);
        let mut found = false;
        for (k, (stem, _)) in shapes.iter().enumerate() {
            let hit = stem == w
                || match (want, arkit::identify(stem)) {
                    (Some(a), Some(b)) if a == b => true,
                    (Some(Match::Whole(a)), Some(Match::Half(b, _))) => a == b,
                    _ => false,
                };
            if hit {
                keep[k] = true;
                found = true;
            }
        }
        if !found {
            let names: Vec<String> = shapes.iter().map(|(s, _)| s.clone()).collect();
            return Err((
                i,
                format!(
                    "the template has no shape `{w}`{}",
                    crate::core::text::did_you_mean(w, &names)
                ),
            ));
        }
    }
    Ok(shapes
        .iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(s, _)| s.clone())
        .collect())
}

/// Where a target goes: ARKit's order, then other names alphabetically.
fn order(name: &str) -> (usize, String) {
    let i = arkit::canonical(name)
        .and_then(|c| arkit::NAMES.iter().position(|n| *n == c))
        .unwrap_or(arkit::NAMES.len());
    (i, name.to_string())
}

/// Target names and files: as the template names them, or in an ARKit convention (where
/// both halves of a shape ARKit has as one become that shape, their motions added).
fn name_targets(
    shapes: &[(String, ShapeRef)],
    convention: Convention,
    warnings: &mut Vec<String>,
) -> Vec<(String, Vec<ShapeRef>)> {
    if convention == Convention::Template {
        return shapes
            .iter()
            .map(|(s, p)| (s.clone(), vec![p.clone()]))
            .collect();
    }
    let mut out: Vec<(String, Vec<ShapeRef>)> = Vec::new();
    let mut halves: BTreeMap<&str, Vec<(arkit::Side, &ShapeRef)>> = BTreeMap::new();
    let mut other = Vec::new();
    for (stem, path) in shapes {
        match arkit::identify(stem) {
            Some(Match::Whole(n)) => out.push((arkit::spell(n, convention), vec![path.clone()])),
            Some(Match::Half(n, side)) => halves.entry(n).or_default().push((side, path)),
            None => {
                other.push(stem.clone());
                out.push((stem.clone(), vec![path.clone()]));
            }
        }
    }
    for (n, mut sides) in halves {
        sides.sort();
        if sides.len() == 2 && sides[0].0 != sides[1].0 {
            out.push((
                arkit::spell(n, convention),
                sides.iter().map(|(_, p)| (*p).clone()).collect(),
            ));
        } else {
            for (side, p) in sides {
                out.push((arkit::spell_half(n, side, convention), vec![p.clone()]));
            }
            warnings.push(format!(
                "the template has `{n}` on one side only: kept as a half"
            ));
        }
    }
    if !other.is_empty() {
        warnings.push(format!(
            "not ARKit shapes, kept as the template names them: {}",
            other.join(", ")
        ));
    }
    out.sort_by_key(|(name, _)| order(name));
    out
}

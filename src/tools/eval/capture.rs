//! `facebake eval` on a capture recipe: a real capture cloned onto a real target with
//! every method, as a contact sheet to look at (there is no ground truth to measure).
//!
//! A capture recipe (YAML, version 1, recognized by its top-level `capture:` key) names a
//! bake recipe; each method is that bake run in memory ([`crate::pipeline::bake::solve_in_memory`])
//! with the recipe's `solve:` section replaced, so every cell shows what `facebake bake`
//! would write with that method. Columns are the bake's clips at their apex frames (the
//! frames of largest marker motion: every row shows the same frame).
//! See docs/eval.md, "The real capture on Lee Perry-Smith and Suzanne".
//!
//! ```text
//! capture recipe ─▶ bake recipe ─(per method: solve section replaced)─▶ Solved targets
//!   ─▶ |U| per vertex (mm of the performer's face) ─▶ table / JSON / contact sheet
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::capture_sheet::{self, CaptureSheet, SheetColumn, SheetRow};
use super::quality::QualityMesh;
use super::recipe::Method;
use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::pipeline::bake::{self, Solved};
use crate::pipeline::recipe::{self, SolveSpec, TargetsMode};

/// The capture recipe file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureRecipe {
    /// Schema version; must be 1.
    pub version: u32,
    /// Name in the table and on the sheet (default: the character's).
    #[serde(default)]
    pub name: Option<String>,
    pub capture: CaptureSpec,
    /// Rows (default: convex, cotangent, uniform, rbf, default).
    #[serde(default = "default_methods")]
    pub methods: Vec<Method>,
    /// More rows after the methods: each the bake with this `solve:` section in place of
    /// the bake recipe's (every key the bake takes, its default when left out).
    #[serde(default)]
    pub variants: Vec<CaptureVariant>,
    /// JSON report (the CLI's `--report` overrides it).
    #[serde(default)]
    pub report: Option<PathBuf>,
    /// Markdown file to write the table of largest |U| and flipped triangles into, between
    /// this eval's markers (replaced in place, appended when absent).
    #[serde(default)]
    pub markdown: Option<PathBuf>,
    #[serde(default)]
    pub sheet: Option<CaptureSheetSpec>,
    /// Full-size renders of two rows side by side.
    #[serde(default)]
    pub renders: Option<CaptureRendersSpec>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureRendersSpec {
    /// PNG to write, relative to this file.
    pub path: PathBuf,
    /// Height of one render, pixels (default 600).
    #[serde(default = "default_render_height")]
    pub height: u32,
    /// Rows to compare, by label (default: convex and default).
    #[serde(default = "default_render_rows")]
    pub rows: Vec<String>,
    /// Yaw of the second view from the face front, degrees (default 35).
    #[serde(default = "default_three_quarter")]
    pub three_quarter_deg: f64,
}

fn default_render_height() -> u32 {
    600
}
fn default_render_rows() -> Vec<String> {
    vec!["convex".into(), "default".into()]
}
fn default_three_quarter() -> f64 {
    35.0
}

/// A row with solve settings of its own.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureVariant {
    /// Row label; not a method's name and not another variant's.
    pub name: String,
    #[serde(default)]
    pub solve: SolveSpec,
}

/// What is cloned onto what: a bake recipe, one of its characters, some of its clips.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureSpec {
    /// Bake recipe, relative to this file.
    pub bake: PathBuf,
    /// Character of the bake recipe (default: its first).
    #[serde(default)]
    pub character: Option<String>,
    /// Columns: clip names, in order (default: every clip of the character).
    #[serde(default)]
    pub clips: Option<Vec<String>>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureSheetSpec {
    /// PNG to write, relative to this file.
    pub path: PathBuf,
    /// Height of one render, pixels (default 150).
    #[serde(default = "default_cell")]
    pub cell_height: u32,
    /// |U| at the top of the colour scale, mm of the performer's face (default 20).
    #[serde(default = "default_motion_scale")]
    pub motion_scale_mm: f64,
    /// Camera yaw and pitch from the face's front, degrees (default 0).
    #[serde(default)]
    pub yaw_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
}

fn default_methods() -> Vec<Method> {
    vec![
        Method::Convex,
        Method::Cotangent,
        Method::Uniform,
        Method::Rbf,
        Method::Default,
    ]
}
fn default_cell() -> u32 {
    150
}
fn default_motion_scale() -> f64 {
    20.0
}

/// Whether `text` is a capture recipe (a mapping with a top-level `capture:` key). Read
/// without building the document (every other key is skipped), behind the recipes'
/// nesting limit.
pub fn is_capture_recipe_text(text: &str) -> bool {
    fn present<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<bool, D::Error> {
        serde::de::IgnoredAny::deserialize(d).map(|_| true)
    }
    #[derive(Deserialize)]
    struct Probe {
        #[serde(default, deserialize_with = "present")]
        capture: bool,
    }
    recipe::from_yaml::<Probe>(text, Path::new("")).is_ok_and(|p| p.capture)
}

/// Whether the file at `path` is a capture recipe (unreadable files are not: the eval
/// recipe loader then reports them).
pub fn is_capture_recipe(path: &Path) -> bool {
    crate::core::read::read_string(path, crate::core::read::TEXT)
        .is_ok_and(|t| is_capture_recipe_text(&t))
}

/// One clip (column) of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaptureClip {
    pub name: String,
    /// File row of the apex (0-based), held for every method.
    pub apex_frame: usize,
    /// Scene metres per metre of the performer's face (the clip's alignment).
    pub align_scale: f64,
    /// Largest marker motion at the apex, mm of the performer's face.
    pub marker_max_mm: f64,
    /// How much the capture opens the mouth at the apex: the change of the distance
    /// between `Mouth_Up` and `Mouth_Down`, mm of the performer's face (None without
    /// those markers).
    pub marker_mouth_opening_mm: Option<f64>,
}

/// One cell of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaptureRow {
    pub method: String,
    pub clip: String,
    /// Largest and RMS |U| over the vertices, mm of the performer's face.
    pub max_mm: Option<f64>,
    pub rms_mm: Option<f64>,
    /// Triangles whose normal turned by more than 90° from the rest mesh's.
    pub flipped: Option<usize>,
    /// Edges of the welded mesh whose fold angle changed by more than 15° / 30°
    /// (tools::eval::quality).
    pub creases: Option<usize>,
    pub deep_creases: Option<usize>,
    /// Triangles of the lip band / the eyelid bands crossing another of the same band
    /// (None: the mesh has no mouth / eye opening).
    pub lip_crossings: Option<usize>,
    pub lid_crossings: Option<usize>,
    /// How much the clone opens the mouth (the change of the distance between the mouth
    /// rim's middle vertices), mm of the performer's face, and that minus the capture's
    /// opening: negative when the clone opens the mouth less than the capture.
    pub mouth_opening_mm: Option<f64>,
    pub mouth_opening_err_mm: Option<f64>,
    /// Largest |U| farther than 1.5 marker spacings from every marker, mm of the
    /// performer's face.
    pub far_max_mm: Option<f64>,
    /// Why the method failed, when it did.
    pub error: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaptureReport {
    pub name: String,
    pub bake_recipe: String,
    pub character: String,
    pub mesh: String,
    pub vertices: usize,
    pub triangles: usize,
    pub markers: usize,
    pub clips: Vec<CaptureClip>,
    pub rows: Vec<CaptureRow>,
}

impl CaptureReport {
    /// The plain-text table `facebake eval` prints.
    pub fn table(&self) -> String {
        let mut s = format!(
            "facebake eval (capture) {}: {} onto {} ({} vertices, {} markers); lengths in mm of the performer's face\n",
            self.name, self.bake_recipe, self.mesh, self.vertices, self.markers
        );
        s += &format!(
            "{:<10} {:<12} {:>5} {:>7} {:>6} {:>5} {:>6} {:>5} {:>5} {:>5} {:>7} {:>7} {:>6}\n",
            "method",
            "clip",
            "apex",
            "max|U|",
            "rms",
            "flip",
            ">15°",
            ">30°",
            "lips",
            "lids",
            "mouth",
            "m.err",
            "far"
        );
        let opt = |v: Option<usize>| v.map_or("—".to_string(), |v| v.to_string());
        let optf = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
        for r in &self.rows {
            let apex = self
                .clips
                .iter()
                .find(|c| c.name == r.clip)
                .map_or(0, |c| c.apex_frame);
            match (&r.error, r.max_mm, r.rms_mm) {
                (None, Some(max), Some(rms)) => {
                    s += &format!(
                        "{:<10} {:<12} {:>5} {:>7.2} {:>6.2} {:>5} {:>6} {:>5} {:>5} {:>5} {:>7} {:>7} {:>6}\n",
                        r.method,
                        r.clip,
                        apex,
                        max,
                        rms,
                        opt(r.flipped),
                        opt(r.creases),
                        opt(r.deep_creases),
                        opt(r.lip_crossings),
                        opt(r.lid_crossings),
                        optf(r.mouth_opening_mm),
                        optf(r.mouth_opening_err_mm),
                        optf(r.far_max_mm),
                    )
                }
                (e, ..) => {
                    s += &format!(
                        "{:<10} {:<12} {:>5} failed: {}\n",
                        r.method,
                        r.clip,
                        apex,
                        e.as_deref().unwrap_or("no result")
                    )
                }
            }
        }
        s += "totals over the clips (creases >15°, >30°, flipped):";
        for (m, t) in self.totals() {
            s += &format!(" {m} {} {} {};", t[0], t[1], t[2]);
        }
        s += "\nmarkers (what the capture asks for: max motion / mouth opening, mm):";
        for c in &self.clips {
            s += &format!(
                " {} {:.2} / {};",
                c.name,
                c.marker_max_mm,
                optf(c.marker_mouth_opening_mm)
            );
        }
        s += "\n";
        s
    }

    /// The methods in report order.
    fn methods(&self) -> Vec<&str> {
        let mut methods: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !methods.contains(&r.method.as_str()) {
                methods.push(&r.method);
            }
        }
        methods
    }

    /// Per method: creases over 15°, over 30° and flipped triangles summed over the clips.
    pub fn totals(&self) -> Vec<(String, [usize; 3])> {
        self.methods()
            .into_iter()
            .map(|m| {
                let mut t = [0; 3];
                for r in self.rows.iter().filter(|r| r.method == m) {
                    t[0] += r.creases.unwrap_or(0);
                    t[1] += r.deep_creases.unwrap_or(0);
                    t[2] += r.flipped.unwrap_or(0);
                }
                (m.to_string(), t)
            })
            .collect()
    }

    /// The Markdown tables `markdown:` writes: the clips (apex, what the markers ask
    /// for), then a row per clip and method with every measure, then the totals.
    pub fn markdown(&self) -> String {
        let f1 = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.1}"));
        let n = |v: Option<usize>| v.map_or("—".to_string(), |v| v.to_string());
        let mut s = format!(
            "*`facebake eval` of {} onto {} ({} vertices, {} triangles). Lengths in mm of the performer's face. \
             \"creases\": edges whose fold angle changed by more than 15° / 30°; \"crossings\": lip / eyelid triangles through another; \
             \"mouth\": how much the clone opens the mouth rim, and that minus what the markers open (`Mouth_Up`–`Mouth_Down`); \
             \"far\": the largest |U| beyond 1.5 marker spacings.*\n\n",
            self.bake_recipe, self.mesh, self.vertices, self.triangles
        );
        s +=
            "| clip | method | max \\|U\\| | flipped | creases | crossings | mouth (err) | far |\n";
        s += "|---|---|---:|---:|---:|---:|---:|---:|\n";
        for c in &self.clips {
            s += &format!(
                "| **{}** (frame {}) | markers | {:.1} | | | | {} | |\n",
                c.name,
                c.apex_frame,
                c.marker_max_mm,
                f1(c.marker_mouth_opening_mm)
            );
            for r in self.rows.iter().filter(|r| r.clip == c.name) {
                if r.error.is_some() {
                    s += &format!("| | {} | failed | | | | | |\n", r.method);
                    continue;
                }
                s += &format!(
                    "| | {} | {} | {} | {} / {} | {} / {} | {} ({}) | {} |\n",
                    r.method,
                    f1(r.max_mm),
                    n(r.flipped),
                    n(r.creases),
                    n(r.deep_creases),
                    n(r.lip_crossings),
                    n(r.lid_crossings),
                    f1(r.mouth_opening_mm),
                    r.mouth_opening_err_mm
                        .map_or("—".to_string(), |v| format!("{v:+.1}")),
                    f1(r.far_max_mm)
                );
            }
        }
        s += "\n| totals over the clips | creases >15° | >30° | flipped |\n|---|---:|---:|---:|\n";
        for (m, t) in self.totals() {
            s += &format!("| {m} | {} | {} | {} |\n", t[0], t[1], t[2]);
        }
        s
    }
}

/// What [`run`] produced.
#[derive(Debug, Clone)]
pub struct CaptureOutput {
    pub report: CaptureReport,
    pub written: Vec<PathBuf>,
    /// Where the sheet's cells are, when one was drawn.
    pub layout: Option<capture_sheet::Layout>,
}

/// The solve section of one row. Everything about the data (`align`, `normalize`,
/// `unconstrained`) is the bake recipe's; the method settings are either the bake's
/// defaults (`default`) or the paper's plain method: the refinements off, as the eval's
/// plain rows (src/tools/eval/recipe.rs).
pub fn solve_spec(method: Method, recipe: &SolveSpec) -> SolveSpec {
    let data = SolveSpec {
        align: recipe.align,
        normalize: recipe.normalize,
        unconstrained: recipe.unconstrained,
        ..SolveSpec::default()
    };
    let plain = |weights| SolveSpec {
        method: recipe::Method::Laplacian,
        weights,
        anchor_beyond: 0.0,
        rotations: 0,
        rbf_prior: 0.0,
        tension: 0.0,
        far_pull: 0.0,
        incompressible: Some(0.0),
        jaw_bulge: Some(0.0),
        ..data.clone()
    };
    use crate::solve::laplacian::WeightScheme;
    match method {
        Method::Default => data,
        Method::Convex => plain(WeightScheme::Convex),
        Method::Cotangent => plain(WeightScheme::Cotangent),
        Method::Uniform => plain(WeightScheme::Uniform),
        Method::Rbf => SolveSpec {
            method: recipe::Method::Rbf,
            ..data
        },
    }
}

fn key_err(path: &Path, key: &str, message: String) -> Error {
    Error::RecipeKey {
        path: path.into(),
        key: key.into(),
        message,
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Runs a capture recipe. `report_override` overrides the recipe's `report`; `out_dir` writes the
/// outputs there under their file names; `no_sheet` skips the picture.
pub fn run(
    recipe_path: &Path,
    report_override: Option<&Path>,
    out_dir: Option<&Path>,
    no_sheet: bool,
) -> Result<CaptureOutput> {
    let r = read_recipe(recipe_path)?;
    let dir = recipe_path.parent().unwrap_or(Path::new(""));
    let bake_path = crate::core::paths::normalize(&dir.join(&r.capture.bake));
    let bake_text =
        crate::core::read::read_string(&bake_path, crate::core::read::TEXT).map_err(|e| {
            key_err(
                recipe_path,
                "capture.bake",
                format!("cannot read the bake recipe {}: {e}", bake_path.display()),
            )
        })?;
    let bake_recipe = recipe::parse(&bake_text, &bake_path)?;
    let capture = Capture {
        recipe_path,
        r: &r,
        bake_path: &bake_path,
        bake_recipe: &bake_recipe,
    };
    let solved = capture.solve_methods()?;
    let Some(first) = solved.iter().find_map(|(_, b)| b.as_ref().ok()) else {
        return Err(Error::solve(
            &r.name.clone().unwrap_or_default(),
            format!(
                "every method failed: {}",
                solved
                    .iter()
                    .filter_map(|(m, b)| b.as_ref().err().map(|e| format!("{m}: {e}")))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        ));
    };
    let sheet = sheet_of(first, &solved);
    let name = r.name.clone().unwrap_or_else(|| first.report.name.clone());
    let report = report_of(&name, &bake_path, first, &sheet);
    let redirect = |p: &Path| match (out_dir, p.file_name()) {
        (Some(d), Some(f)) => d.join(f),
        _ => crate::core::paths::normalize(&dir.join(p)),
    };
    let report_path = report_override
        .map(Path::to_path_buf)
        .or_else(|| r.report.as_deref().map(redirect));
    let (written, layout) = write_outputs(
        &r,
        &Written {
            recipe_path,
            name: &name,
            bake_path: &bake_path,
            report: &report,
            sheet: &sheet,
        },
        report_path,
        &redirect,
        no_sheet,
    )?;
    Ok(CaptureOutput {
        report,
        written,
        layout,
    })
}

/// Reads and parses a capture recipe ([`parse_recipe`]).
fn read_recipe(recipe_path: &Path) -> Result<CaptureRecipe> {
    let text = crate::core::read::read_string(recipe_path, crate::core::read::TEXT)
        .map_err(|e| Error::io(recipe_path, e))?;
    parse_recipe(&text, recipe_path)
}

/// Parses a capture recipe (once) and checks what the schema cannot: methods listed once
/// each, the sheet's scale and cell size. `recipe_path` is for messages.
pub fn parse_recipe(text: &str, recipe_path: &Path) -> Result<CaptureRecipe> {
    let r: CaptureRecipe =
        recipe::parse_versioned(text, recipe_path, "capture recipe ", |r: &CaptureRecipe| {
            r.version
        })?;
    if r.methods.is_empty() {
        return Err(key_err(recipe_path, "methods", "no methods".into()));
    }
    for (k, m) in r.methods.iter().enumerate() {
        if r.methods[..k].contains(m) {
            return Err(key_err(
                recipe_path,
                &format!("methods[{k}]"),
                format!("`{}` is listed twice", m.as_str()),
            ));
        }
    }
    for (k, v) in r.variants.iter().enumerate() {
        let taken = r.methods.iter().any(|m| m.as_str() == v.name)
            || r.variants[..k].iter().any(|w| w.name == v.name);
        if taken || v.name.trim().is_empty() {
            return Err(key_err(
                recipe_path,
                &format!("variants[{k}].name"),
                format!("`{}` is empty or already a row's label", v.name),
            ));
        }
    }
    if let Some(s) = &r.sheet {
        if !(s.motion_scale_mm.is_finite() && s.motion_scale_mm > 0.0) {
            return Err(key_err(
                recipe_path,
                "sheet.motion_scale_mm",
                format!("{} must be a positive number", s.motion_scale_mm),
            ));
        }
        if s.cell_height < 16 {
            return Err(key_err(
                recipe_path,
                "sheet.cell_height",
                format!("{} pixels is too small (at least 16)", s.cell_height),
            ));
        }
    }
    if let Some(s) = &r.renders {
        if !(16..=4096).contains(&s.height) {
            return Err(key_err(
                recipe_path,
                "renders.height",
                format!("{} pixels is outside 16 … 4096", s.height),
            ));
        }
        if s.rows.is_empty() {
            return Err(key_err(recipe_path, "renders.rows", "no rows".into()));
        }
        for (k, l) in s.rows.iter().enumerate() {
            let known = r.methods.iter().any(|m| m.as_str() == l)
                || r.variants.iter().any(|v| &v.name == l);
            if !known {
                return Err(key_err(
                    recipe_path,
                    &format!("renders.rows[{k}]"),
                    format!("`{l}` is not one of the methods or variants"),
                ));
            }
        }
    }
    Ok(r)
}

/// One row's bake in memory: its label and character, or why its solve failed.
type MethodResult = (String, std::result::Result<bake::BakedCharacter, String>);

/// A capture recipe with the bake recipe it names: what every method's plan starts from.
struct Capture<'a> {
    recipe_path: &'a Path,
    r: &'a CaptureRecipe,
    bake_path: &'a Path,
    bake_recipe: &'a recipe::Recipe,
}

impl Capture<'_> {
    /// The plan of one method: the bake recipe with its solve section replaced, one
    /// character, the chosen clips in the chosen order, keyshapes only.
    fn plan_for(&self, solve: SolveSpec) -> Result<recipe::plan::Plan> {
        let (recipe_path, bake_path) = (self.recipe_path, self.bake_path);
        let mut rr = self.bake_recipe.clone();
        rr.solve = solve;
        let mut plan = recipe::plan::resolve(rr, bake_path, None)?;
        let ci = match &self.r.capture.character {
            None => 0,
            Some(name) => plan
                .characters
                .iter()
                .position(|c| &c.name == name)
                .ok_or_else(|| {
                    key_err(
                        recipe_path,
                        "capture.character",
                        format!("no character `{name}` in {}", bake_path.display()),
                    )
                })?,
        };
        let mut ch = plan.characters.swap_remove(ci);
        if let Some(names) = &self.r.capture.clips {
            let mut picked = Vec::new();
            for (k, n) in names.iter().enumerate() {
                let Some(&i) = ch.clips.iter().find(|&&i| &plan.clips[i].name == n) else {
                    return Err(key_err(
                        recipe_path,
                        &format!("capture.clips[{k}]"),
                        format!("character `{}` has no clip `{n}`", ch.name),
                    ));
                };
                picked.push(i);
            }
            ch.clips = picked;
        }
        if ch.clips.is_empty() {
            return Err(key_err(recipe_path, "capture.clips", "no clips".into()));
        }
        plan.characters = vec![ch];
        plan.output.targets = TargetsMode::Keyshapes;
        plan.output.animations = false;
        plan.output.normals = false;
        plan.output.quantize = false;
        Ok(plan)
    }

    /// Bakes every method in memory, in recipe order. Every method finds the same apexes:
    /// they are the frames of largest marker motion.
    fn solve_methods(&self) -> Result<Vec<MethodResult>> {
        let mut solved: Vec<MethodResult> = Vec::new();
        let rows = self
            .r
            .methods
            .iter()
            .map(|&m| {
                (
                    m.as_str().to_string(),
                    solve_spec(m, &self.bake_recipe.solve),
                )
            })
            .chain(
                self.r
                    .variants
                    .iter()
                    .map(|v| (v.name.clone(), v.solve.clone())),
            );
        for (m, solve) in rows {
            let plan = self.plan_for(solve)?;
            match bake::solve_in_memory(&plan).map(|mut v| v.remove(0)) {
                Ok(b) => solved.push((m, Ok(b))),
                // A recipe or data problem fails every method alike: stop on it. Only the
                // solve itself is allowed to fail one row.
                Err(e @ Error::Solve { .. }) => solved.push((m, Err(e.to_string()))),
                Err(e) => return Err(e),
            }
        }
        Ok(solved)
    }
}

/// The contact sheet's data in scene units: the rest mesh and markers of the first method
/// that solved, a column per clip at its apex, a row per method.
fn sheet_of(first: &bake::BakedCharacter, solved: &[MethodResult]) -> CaptureSheet {
    let base: &Solved = first.solved.as_ref().expect("solve_in_memory keeps it");
    let to_scene = base.to_scene;
    let rest: Vec<V3> = base
        .mesh
        .positions
        .iter()
        .map(|&p| to_scene.apply(p))
        .collect();
    let triangles = base.mesh.triangles.clone();
    let markers: Vec<(String, V3)> = base
        .markers
        .iter()
        .map(|(n, p)| (n.clone(), to_scene.apply(*p)))
        .collect();
    let columns: Vec<SheetColumn> = first
        .report
        .clips
        .iter()
        .zip(&base.targets)
        .map(|(c, t)| SheetColumn {
            title: format!("{} (frame {})", c.name, c.apex_frame),
            name: c.name.clone(),
            apex_frame: c.apex_frame,
            align_scale: c.align.as_ref().map_or(1.0, |a| a.scale),
            marker_motion: t
                .markers
                .iter()
                .map(|&d| to_scene.apply_vector(d))
                .collect(),
        })
        .collect();
    let rows: Vec<SheetRow> = solved
        .iter()
        .map(|(m, b)| SheetRow {
            label: m.clone(),
            result: match b {
                Ok(b) => Ok(b
                    .solved
                    .as_ref()
                    .expect("solve_in_memory keeps it")
                    .targets
                    .iter()
                    .map(|t| {
                        t.displacement
                            .iter()
                            .map(|&u| to_scene.apply_vector(u))
                            .collect()
                    })
                    .collect()),
                Err(e) => Err(e.clone()),
            },
        })
        .collect();
    CaptureSheet {
        rest,
        triangles,
        markers,
        columns,
        rows,
    }
}

/// The report: what was cloned onto what, the clips and the numbers of every cell.
fn report_of(
    name: &str,
    bake_path: &Path,
    first: &bake::BakedCharacter,
    sheet: &CaptureSheet,
) -> CaptureReport {
    CaptureReport {
        name: name.to_string(),
        bake_recipe: file_name(bake_path),
        character: first.report.name.clone(),
        mesh: file_name(Path::new(&first.report.mesh)),
        vertices: sheet.rest.len(),
        triangles: sheet.triangles.len(),
        markers: sheet.markers.len(),
        clips: sheet
            .columns
            .iter()
            .map(|c| CaptureClip {
                name: c.name.clone(),
                apex_frame: c.apex_frame,
                align_scale: c.align_scale,
                marker_max_mm: c.marker_max_mm(),
                marker_mouth_opening_mm: marker_opening(sheet, c).map(|o| c.mm(o)),
            })
            .collect(),
        rows: measure(sheet),
    }
}

/// What the outputs are made of.
struct Written<'a> {
    recipe_path: &'a Path,
    name: &'a str,
    bake_path: &'a Path,
    report: &'a CaptureReport,
    sheet: &'a CaptureSheet,
}

/// Writes the JSON report, the Markdown table and the contact sheet the recipe asks for;
/// returns the files written and where the sheet's cells are.
fn write_outputs(
    r: &CaptureRecipe,
    w: &Written,
    report_path: Option<PathBuf>,
    redirect: &dyn Fn(&Path) -> PathBuf,
    no_sheet: bool,
) -> Result<(Vec<PathBuf>, Option<capture_sheet::Layout>)> {
    let (name, report, sheet) = (w.name, w.report, w.sheet);
    let mut written = Vec::new();
    let mut layout = None;
    if let Some(p) = report_path {
        let text = serde_json::to_string_pretty(report).expect("the report serializes");
        super::write_file(&p, format!("{text}\n").as_bytes())?;
        written.push(p);
    }
    if let Some(md) = &r.markdown {
        let p = redirect(md);
        super::write_markdown_block(&p, &format!("capture {name}"), &report.markdown())?;
        written.push(p);
    }
    if let (Some(s), false) = (&r.sheet, no_sheet) {
        let opts = capture_sheet::Options {
            title: format!(
                "facebake eval {name}: {} onto {} ({} vertices, {} markers)",
                file_name(w.bake_path),
                report.mesh,
                report.vertices,
                report.markers
            ),
            cell_height: s.cell_height,
            motion_scale_mm: s.motion_scale_mm,
            yaw_deg: s.yaw_deg,
            pitch_deg: s.pitch_deg,
        };
        let img =
            capture_sheet::draw(sheet, &opts).map_err(|message| Error::solve(name, message))?;
        let p = redirect(&s.path);
        crate::tools::preview::write_png(&p, &img)?;
        written.push(p);
        layout = capture_sheet::sheet_layout(sheet, &opts).ok();
    }
    if let (Some(s), false) = (&r.renders, no_sheet) {
        let opts = super::capture_renders::RenderOptions {
            title: format!(
                "facebake eval {name}: {} onto {}, {} vs {}",
                file_name(w.bake_path),
                report.mesh,
                s.rows.first().map_or("", String::as_str),
                s.rows.get(1).map_or("", String::as_str),
            ),
            height: s.height,
            rows: s.rows.clone(),
            three_quarter_deg: s.three_quarter_deg,
        };
        let img = super::capture_renders::draw(sheet, &opts)
            .map_err(|message| key_err(w.recipe_path, "renders.rows", message))?;
        let p = redirect(&s.path);
        crate::tools::preview::write_png(&p, &img)?;
        written.push(p);
    }
    Ok((written, layout))
}

/// What the measures of one sheet share: the quality mesh (bands, far region), the mouth
/// rim's gap vertices and the markers' rest separation across the mouth.
struct Measures {
    quality: QualityMesh,
    mouth: Option<MouthGap>,
}

/// The two rim vertices the mouth's opening is measured between, and `Mouth_Up` −
/// `Mouth_Down` at rest (scene metres).
struct MouthGap {
    rim: [u32; 2],
    markers_apart: V3,
}

impl Measures {
    fn new(sheet: &CaptureSheet) -> Measures {
        let named: Vec<(&str, V3)> = sheet
            .markers
            .iter()
            .map(|(n, p)| (n.as_str(), *p))
            .collect();
        let bands = super::regions::regions(&sheet.rest, &sheet.triangles, &named);
        let points: Vec<V3> = sheet.markers.iter().map(|(_, p)| *p).collect();
        let at = |name: &str| named.iter().find(|(n, _)| *n == name).map(|(_, p)| *p);
        let mouth = bands
            .mouth_gap
            .zip(at("Mouth_Up").zip(at("Mouth_Down")))
            .map(|(rim, (up, down))| MouthGap {
                rim,
                markers_apart: geom::sub(up, down),
            });
        Measures {
            quality: QualityMesh::new(
                &sheet.rest,
                &sheet.triangles,
                &bands.lips,
                &bands.eyelids,
                &points,
            ),
            mouth,
        }
    }

    /// The mouth's opening under `u`, scene metres (see [`rim_opening`]).
    fn opening(&self, u: &[V3]) -> Option<f64> {
        let m = self.mouth.as_ref()?;
        let [a, b] = m.rim;
        Some(rim_opening(m.markers_apart, u[a as usize], u[b as usize]))
    }
}

/// How far the mouth opens when its rim's upper vertex moves by `ua` and its lower one by
/// `ub`: their relative motion applied to the markers' rest separation `apart`
/// (`|apart + ua − ub| − |apart|`), so that it compares with the markers' own opening
/// like with like. The rim pair's own distance would not: lips that touch at rest part by
/// any sliding (a jaw moving 8 mm forward "opens" them 8 mm where markers 14 mm apart
/// open 2).
fn rim_opening(apart: V3, ua: V3, ub: V3) -> f64 {
    geom::norm(geom::add(apart, geom::sub(ua, ub))) - geom::norm(apart)
}

/// The capture's own mouth opening at a column's apex: the change of the distance
/// between `Mouth_Up` and `Mouth_Down`, scene metres.
fn marker_opening(sheet: &CaptureSheet, c: &SheetColumn) -> Option<f64> {
    let at = |name: &str| sheet.markers.iter().position(|(n, _)| n == name);
    let (a, b) = (at("Mouth_Up")?, at("Mouth_Down")?);
    let (pa, pb) = (sheet.markers[a].1, sheet.markers[b].1);
    let (da, db) = (c.marker_motion[a], c.marker_motion[b]);
    Some(geom::dist(geom::add(pa, da), geom::add(pb, db)) - geom::dist(pa, pb))
}

/// The numbers of every cell, lengths in mm of the performer's face.
fn measure(sheet: &CaptureSheet) -> Vec<CaptureRow> {
    let m = Measures::new(sheet);
    let mut out = Vec::new();
    for row in &sheet.rows {
        for (k, c) in sheet.columns.iter().enumerate() {
            let mut cell = CaptureRow {
                method: row.label.clone(),
                clip: c.name.clone(),
                max_mm: None,
                rms_mm: None,
                flipped: None,
                creases: None,
                deep_creases: None,
                lip_crossings: None,
                lid_crossings: None,
                mouth_opening_mm: None,
                mouth_opening_err_mm: None,
                far_max_mm: None,
                error: None,
            };
            match &row.result {
                Ok(fields) => {
                    let u = &fields[k];
                    let (max, rms) = motion_norms(u);
                    let q = m.quality.measure(&sheet.rest, u);
                    let opening = m.opening(u);
                    cell.max_mm = Some(c.mm(max));
                    cell.rms_mm = Some(c.mm(rms));
                    cell.flipped = Some(q.flipped);
                    cell.creases = Some(q.creases);
                    cell.deep_creases = Some(q.deep_creases);
                    cell.lip_crossings = q.lip_crossings;
                    cell.lid_crossings = q.lid_crossings;
                    cell.mouth_opening_mm = opening.map(|o| c.mm(o));
                    cell.mouth_opening_err_mm = opening
                        .zip(marker_opening(sheet, c))
                        .map(|(o, want)| c.mm(o - want));
                    cell.far_max_mm = Some(c.mm(q.far_max));
                }
                Err(e) => cell.error = Some(e.clone()),
            }
            out.push(cell);
        }
    }
    out
}

/// Largest and RMS length of `u`.
fn motion_norms(u: &[V3]) -> (f64, f64) {
    let (mut max, mut s2) = (0.0f64, 0.0);
    for &d in u {
        let n = geom::norm(d);
        max = max.max(n);
        s2 += n * n;
    }
    (max, (s2 / u.len().max(1) as f64).sqrt())
}

/// Largest and RMS length of `u`, and the count of [`flipped_triangles`].
pub fn motion_stats(rest: &[V3], triangles: &[[u32; 3]], u: &[V3]) -> (f64, f64, usize) {
    let (max, rms) = motion_norms(u);
    let flipped = geom::flipped_triangles(rest, triangles, u)
        .iter()
        .filter(|&&f| f)
        .count();
    (max, rms, flipped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rim_opens_as_the_markers_would_moving_as_it_does() {
        // Markers 14 mm apart (up); the rim's two vertices touch at rest.
        let apart = [0.0, 0.014, 0.0];
        // Parting straight up and down by 10 mm: 10 mm, as the markers would.
        let open = rim_opening(apart, [0.0, 0.004, 0.0], [0.0, -0.006, 0.0]);
        assert!((open - 0.010).abs() < 1e-15, "{open}");
        // The lower lip sliding 8 mm forward: what 14 mm-apart markers show (2.1 mm),
        // not the 8 mm the touching pair's own distance grows by.
        let slide = rim_opening(apart, [0.0; 3], [0.0, 0.0, 0.008]);
        let want = (0.014f64.powi(2) + 0.008f64.powi(2)).sqrt() - 0.014;
        assert!((slide - want).abs() < 1e-15 && slide < 0.0025, "{slide}");
        // Closing: negative.
        assert!(rim_opening(apart, [0.0, -0.002, 0.0], [0.0; 3]) < 0.0);
    }

    #[test]
    fn a_capture_recipe_is_told_apart_by_its_capture_key() {
        assert!(is_capture_recipe_text(
            "version: 1\ncapture: { bake: demo.yaml }\n"
        ));
        assert!(!is_capture_recipe_text("version: 1\nname: x\nsource: {}\n"));
        assert!(!is_capture_recipe_text("- a list\n"));
        assert!(!is_capture_recipe_text(": not yaml ["));
    }

    #[test]
    fn plain_rows_turn_the_refinements_off_and_default_keeps_the_data_settings() {
        let recipe = SolveSpec {
            align: recipe::Align::Scale,
            rotations: 7,
            ..SolveSpec::default()
        };
        let c = solve_spec(Method::Cotangent, &recipe);
        assert_eq!(c.weights, crate::solve::laplacian::WeightScheme::Cotangent);
        assert_eq!(
            (
                c.anchor_beyond,
                c.rotations,
                c.rbf_prior,
                c.tension,
                c.far_pull
            ),
            (0.0, 0, 0.0, 0.0, 0.0)
        );
        // The rows are keyshapes, where the skin and the jaw bulge are on unless set:
        // plain means off.
        assert_eq!(c.incompressible_for(recipe::TargetsMode::Keyshapes), 0.0);
        assert_eq!(c.jaw_bulge_for(recipe::TargetsMode::Keyshapes), 0.0);
        assert_eq!(c.align, recipe::Align::Scale);
        let d = solve_spec(Method::Default, &recipe);
        assert_eq!(
            d,
            SolveSpec {
                align: recipe::Align::Scale,
                ..SolveSpec::default()
            }
        );
        assert_eq!(
            d.jaw_bulge_for(recipe::TargetsMode::Keyshapes),
            recipe::DEFAULT_JAW_BULGE
        );
        assert_eq!(solve_spec(Method::Rbf, &recipe).method, recipe::Method::Rbf);
    }

    #[test]
    fn flips_are_counted_against_the_rest_mesh() {
        let rest = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let tri = [[0u32, 1, 2]];
        let still = [[0.0; 3]; 3];
        assert_eq!(motion_stats(&rest, &tri, &still), (0.0, 0.0, 0));
        // Vertex 2 pulled through the opposite edge: the triangle turns over.
        let through = [[0.0; 3], [0.0; 3], [0.0, -2.0, 0.0]];
        let (max, rms, flipped) = motion_stats(&rest, &tri, &through);
        assert_eq!((max, flipped), (2.0, 1));
        assert!((rms - (4.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}

//! The eval recipe (YAML, version 1): schema, parsing with line:column errors, and
//! resolution into an [`EvalPlan`] of absolute paths, defaults and checked names.
//! See docs/eval.md for the reference and recipes/eval/ for examples.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde::de::{self, IntoDeserializer, MapAccess, SeqAccess, Visitor};

use crate::core::error::{Error, Result};
use crate::core::paths::normalize;
use crate::io::mocap::Units;
use crate::pipeline::recipe::DEFAULT_CONSTRAINT_WEIGHT;
use crate::solve::rbf::RbfKernel;

/// The whole eval recipe file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalRecipe {
    /// Schema version; must be 1.
    pub version: u32,
    /// Name used in the report and on the contact sheet.
    pub name: String,
    pub source: SourceSpec,
    /// Methods to compare (default: convex, cotangent, uniform, rbf).
    #[serde(default = "default_methods")]
    pub methods: Vec<MethodSpec>,
    /// Targets the markers are cloned onto (default: same, subdivided).
    #[serde(default = "default_targets")]
    pub targets: Vec<TargetKind>,
    /// A vertex farther than this from every marker (rest mesh, straight line) belongs to
    /// the "far" region that no marker reaches (default 30 mm; keep it above the marker
    /// spacing, or the gaps between markers count as far).
    #[serde(default = "default_far")]
    pub far_from_markers_mm: f64,
    /// Composed expressions (the six basic ones).
    #[serde(default)]
    pub expressions: Vec<ExpressionSpec>,
    /// Every shape on its own too: `all`, `none` (default) or a list of names.
    #[serde(default)]
    pub single_shapes: SingleShapes,
    /// How `facebake eval --place-markers` builds the marker map.
    #[serde(default)]
    pub placement: Option<PlacementSpec>,
    /// Correspondence found from landmarks (`retarget::correspond`): the `warped`
    /// target's marker map, and the curve against the number of points.
    #[serde(default)]
    pub correspondence: Option<CorrespondenceSpec>,
    #[serde(default)]
    pub outputs: OutputsSpec,
}

/// Landmarks on the source (and, warped, on the `warped` target) and the curve's sizes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrespondenceSpec {
    /// landmarks.json with `multipie68_landmarks` (0-based vertex ids of the neutral).
    pub landmark_file: PathBuf,
    /// Which of the 68 (0-based iBUG order) are the landmarks, 4 to 68 of them.
    pub landmarks: Vec<usize>,
    /// Numbers of correspondence points of the curve (empty: no curve).
    #[serde(default)]
    pub points: Vec<usize>,
    /// Methods of the curve, by label (default: convex and default, those listed).
    #[serde(default)]
    pub methods: Option<Vec<String>>,
    /// Refinement passes of the correspondence (`CorrespondOptions::refine`, default 3).
    #[serde(default = "default_refine")]
    pub refine: usize,
}

/// The ground-truth face: a neutral mesh and a folder of shapes on its topology.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceSpec {
    /// Neutral OBJ.
    pub neutral: PathBuf,
    /// Folder of `<shape>.obj` files, absolute meshes with the neutral's vertex order.
    pub shapes: PathBuf,
    /// Units of the OBJ coordinates.
    pub units: Units,
    /// Marker map on the neutral (`markers:` mapping, as in a bake recipe).
    pub markers: PathBuf,
}

/// A cloning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Laplacian, mean-value ("convex") weights: the seed paper's method.
    Convex,
    /// Laplacian, cotangent weights.
    Cotangent,
    /// Laplacian, uniform weights.
    Uniform,
    /// RBF cloning (Noh & Neumann 2001).
    Rbf,
    /// Whatever `facebake bake` does with an empty `solve:` section (resolved from
    /// [`crate::pipeline::recipe::SolveSpec::default`], so it follows the defaults as they change).
    Default,
}

impl Method {
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Convex => "convex",
            Method::Cotangent => "cotangent",
            Method::Uniform => "uniform",
            Method::Rbf => "rbf",
            Method::Default => "default",
        }
    }
}

/// One entry of `methods`: a bare name (`convex`) or a mapping with options.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSpec {
    /// Row label (default: the method name).
    pub label: Option<String>,
    pub method: Method,
    /// Laplacian methods only (default [`DEFAULT_CONSTRAINT_WEIGHT`]).
    pub constraint_weight: Option<f64>,
    /// RBF only (default multiquadric).
    pub kernel: Option<RbfKernel>,
    /// Laplacian only: softly hold at rest the vertices farther than this many marker
    /// spacings from every marker, as `solve.anchor_beyond` does in a bake (default 0: off,
    /// the paper's plain method).
    pub anchor_beyond: Option<f64>,
    /// Weight of each anchored vertex (default 1).
    pub anchor_weight: Option<f64>,
    /// Laplacian only: rotation-aware refinement iterations, as `solve.rotations` in a
    /// bake (default 0: the paper's plain method).
    pub rotations: Option<usize>,
    /// Laplacian only: β of the RBF prior, as `solve.rbf_prior` in a bake (default 0).
    pub rbf_prior: Option<f64>,
    /// Laplacian only: γ of the tension, as `solve.tension` in a bake (default 0).
    pub tension: Option<f64>,
    /// Laplacian only: κ of the far pull, as `solve.far_pull` in a bake (default 0).
    pub far_pull: Option<f64>,
    /// Where the far pull starts, as `solve.far_pull_beyond` (default 1).
    pub far_pull_beyond: Option<f64>,
    /// Laplacian only: ν of the incompressible skin, as `solve.incompressible` (default 0).
    pub incompressible: Option<f64>,
    /// Laplacian only: g of the jaw bulge, as `solve.jaw_bulge` (default 0).
    pub jaw_bulge: Option<f64>,
    /// Laplacian only: b of the lip pull, as `solve.lip_pull` (default 0).
    pub lip_pull: Option<f64>,
    /// Laplacian only: the tension's share along the lip line, as
    /// `solve.lip_line_tension` (default 1: unchanged).
    pub lip_line_tension: Option<f64>,
}

impl<'de> Deserialize<'de> for MethodSpec {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MethodSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a method name (convex, cotangent, uniform, rbf, default) or a mapping with `method`",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<MethodSpec, E> {
                let method = Method::deserialize(v.into_deserializer())?;
                Ok(MethodSpec {
                    label: None,
                    method,
                    constraint_weight: None,
                    kernel: None,
                    anchor_beyond: None,
                    anchor_weight: None,
                    rotations: None,
                    rbf_prior: None,
                    tension: None,
                    far_pull: None,
                    far_pull_beyond: None,
                    incompressible: None,
                    jaw_bulge: None,
                    lip_pull: None,
                    lip_line_tension: None,
                })
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<MethodSpec, A::Error> {
                #[derive(Deserialize)]
                #[serde(deny_unknown_fields)]
                struct Full {
                    method: Method,
                    #[serde(default)]
                    label: Option<String>,
                    #[serde(default)]
                    constraint_weight: Option<f64>,
                    #[serde(default)]
                    kernel: Option<RbfKernel>,
                    #[serde(default)]
                    anchor_beyond: Option<f64>,
                    #[serde(default)]
                    anchor_weight: Option<f64>,
                    #[serde(default)]
                    rotations: Option<usize>,
                    #[serde(default)]
                    rbf_prior: Option<f64>,
                    #[serde(default)]
                    tension: Option<f64>,
                    #[serde(default)]
                    far_pull: Option<f64>,
                    #[serde(default)]
                    far_pull_beyond: Option<f64>,
                    #[serde(default)]
                    incompressible: Option<f64>,
                    #[serde(default)]
                    jaw_bulge: Option<f64>,
                    #[serde(default)]
                    lip_pull: Option<f64>,
                    #[serde(default)]
                    lip_line_tension: Option<f64>,
                }
                let f = Full::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(MethodSpec {
                    label: f.label,
                    method: f.method,
                    constraint_weight: f.constraint_weight,
                    kernel: f.kernel,
                    anchor_beyond: f.anchor_beyond,
                    anchor_weight: f.anchor_weight,
                    rotations: f.rotations,
                    rbf_prior: f.rbf_prior,
                    tension: f.tension,
                    far_pull: f.far_pull,
                    far_pull_beyond: f.far_pull_beyond,
                    incompressible: f.incompressible,
                    jaw_bulge: f.jaw_bulge,
                    lip_pull: f.lip_pull,
                    lip_line_tension: f.lip_line_tension,
                })
            }
        }
        d.deserialize_any(V)
    }
}

fn default_methods() -> Vec<MethodSpec> {
    [
        Method::Convex,
        Method::Cotangent,
        Method::Uniform,
        Method::Rbf,
    ]
    .into_iter()
    .map(|method| MethodSpec {
        label: None,
        method,
        constraint_weight: None,
        kernel: None,
        anchor_beyond: None,
        anchor_weight: None,
        rotations: None,
        rbf_prior: None,
        tension: None,
        far_pull: None,
        far_pull_beyond: None,
        incompressible: None,
        jaw_bulge: None,
        lip_pull: None,
        lip_line_tension: None,
    })
    .collect()
}

/// Which mesh the markers are cloned onto.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetKind {
    /// The source mesh itself.
    Same,
    /// 1-to-4 midpoint subdivision with one inner edge of every original triangle flipped
    /// (a different vertex count, valences and triangle shapes; same surface).
    Subdivided,
    /// Plain 1-to-4 midpoint subdivision.
    SubdividedRegular,
    /// The source and its shapes through one smooth warp of space (a different face;
    /// `warp.rs`), its marker map found from the `correspondence` landmarks.
    Warped,
}

impl TargetKind {
    pub fn as_str(self) -> &'static str {
        match self {
            TargetKind::Same => "same",
            TargetKind::Subdivided => "subdivided",
            TargetKind::SubdividedRegular => "subdivided_regular",
            TargetKind::Warped => "warped",
        }
    }
}

fn default_targets() -> Vec<TargetKind> {
    vec![TargetKind::Same, TargetKind::Subdivided]
}

fn default_far() -> f64 {
    30.0
}

/// A composed expression: `neutral + Σ weight · (shape − neutral)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpressionSpec {
    pub name: String,
    /// FACS action units it stands for (documentation; shown in the report).
    #[serde(default)]
    pub facs: Option<String>,
    /// Shape name (file stem in `source.shapes`) → weight.
    pub shapes: BTreeMap<String, f64>,
}

/// `single_shapes`: which shapes are also evaluated on their own.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum SingleShapes {
    #[default]
    None,
    /// Every `.obj` in the shapes folder except the neutral, sorted by name.
    All,
    List(Vec<String>),
}

impl<'de> Deserialize<'de> for SingleShapes {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SingleShapes;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`all`, `none` or a list of shape names")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<SingleShapes, E> {
                match v {
                    "all" => Ok(SingleShapes::All),
                    "none" => Ok(SingleShapes::None),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<SingleShapes, E> {
                Ok(if v {
                    SingleShapes::All
                } else {
                    SingleShapes::None
                })
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<SingleShapes, A::Error> {
                let mut names = Vec::new();
                while let Some(n) = seq.next_element::<String>()? {
                    names.push(n);
                }
                Ok(SingleShapes::List(names))
            }
        }
        d.deserialize_any(V)
    }
}

/// Marker placement from landmarks and a real capture's neutral frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementSpec {
    /// The capture whose marker layout is copied (.trc).
    pub capture: PathBuf,
    /// 0-based row of the capture's neutral frame (default 0).
    #[serde(default)]
    pub frame: usize,
    /// landmarks.json with `multipie68_landmarks` (0-based vertex ids of the neutral).
    pub landmarks: PathBuf,
    /// Width of the Gaussian that spreads the landmark residuals to the other markers,
    /// mm on the target (default 25).
    #[serde(default = "default_sigma")]
    pub sigma_mm: f64,
}

fn default_refine() -> usize {
    3
}

fn default_sigma() -> f64 {
    25.0
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsSpec {
    /// JSON report (the CLI's `--report` overrides it).
    #[serde(default)]
    pub report: Option<PathBuf>,
    /// Markdown file that receives the tables (between the eval markers, see docs/eval.md).
    #[serde(default)]
    pub markdown: Option<PathBuf>,
    #[serde(default)]
    pub contact_sheet: Option<SheetSpec>,
    /// PNG of the marker layout on the source (front and three-quarter views).
    #[serde(default)]
    pub marker_preview: Option<PathBuf>,
}

/// The contact sheet: rows are the truth and the methods, columns the expressions, each
/// cell a shaded render beside a per-vertex error heat map.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetSpec {
    /// PNG to write.
    pub path: PathBuf,
    /// Which target is drawn (default `same`).
    #[serde(default = "default_sheet_target")]
    pub target: TargetKind,
    /// Height of one render, pixels (default 150).
    #[serde(default = "default_cell")]
    pub cell_height: u32,
    /// Error at the top of the colour scale, mm (default 5).
    #[serde(default = "default_scale")]
    pub error_scale_mm: f64,
    /// Motion at the top of the truth row's colour scale, mm (default 20).
    #[serde(default = "default_motion_scale")]
    pub motion_scale_mm: f64,
    /// Camera yaw and pitch, degrees (default 0: front view).
    #[serde(default)]
    pub yaw_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
    /// Columns (default: the composed expressions, in recipe order).
    #[serde(default)]
    pub expressions: Option<Vec<String>>,
    /// Rows below the truth (method labels; default: every method).
    #[serde(default)]
    pub methods: Option<Vec<String>>,
}

fn default_sheet_target() -> TargetKind {
    TargetKind::Same
}
fn default_cell() -> u32 {
    150
}
fn default_scale() -> f64 {
    5.0
}
fn default_motion_scale() -> f64 {
    20.0
}

/// Parses eval recipe text. `path` is used in messages only.
pub fn parse(text: &str, path: &Path) -> Result<EvalRecipe> {
    crate::pipeline::recipe::parse_versioned(text, path, "eval recipe ", |r: &EvalRecipe| r.version)
}

/// A method with its options resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodPlan {
    pub label: String,
    /// Never [`Method::Default`]: that is resolved to what it stands for.
    pub method: Method,
    /// Laplacian methods: the soft-constraint weight.
    pub constraint_weight: f64,
    pub kernel: RbfKernel,
    /// Laplacian methods: anchors beyond this many marker spacings (0: none).
    pub anchor_beyond: f64,
    pub anchor_weight: f64,
    /// Laplacian methods: rotation-aware refinement iterations (0: none).
    pub rotations: usize,
    /// Laplacian methods: β of the RBF prior (0: none).
    pub rbf_prior: f64,
    /// Laplacian methods: γ of the tension (0: none).
    pub tension: f64,
    /// Laplacian methods: κ of the far pull (0: none) and where it starts, in spacings.
    pub far_pull: f64,
    pub far_pull_beyond: f64,
    /// Laplacian methods: ν of the incompressible skin (0: none).
    pub incompressible: f64,
    /// Laplacian methods: g of the jaw bulge (0: none).
    pub jaw_bulge: f64,
    /// Laplacian methods: b of the lip pull (0: none) and the tension's share along the
    /// lip line (1: unchanged).
    pub lip_pull: f64,
    pub lip_line_tension: f64,
    /// Resolved from `default`.
    pub is_default: bool,
}

impl MethodPlan {
    /// The Laplacian setup of this method; `None` for the RBF method.
    pub fn laplacian_setup(&self) -> Option<crate::solve::deform::LaplacianSetup> {
        use crate::solve::laplacian::WeightScheme;
        let weights = match self.method {
            Method::Convex => WeightScheme::Convex,
            Method::Cotangent => WeightScheme::Cotangent,
            Method::Uniform => WeightScheme::Uniform,
            Method::Default => unreachable!("`default` is resolved when the recipe is read"),
            Method::Rbf => return None,
        };
        Some(crate::solve::deform::LaplacianSetup {
            weights,
            constraint_weight: self.constraint_weight,
            anchor_beyond: self.anchor_beyond,
            anchor_weight: self.anchor_weight,
            rbf_prior: self.rbf_prior,
            rbf_kernel: self.kernel,
            tension: self.tension,
            far_pull: self.far_pull,
            far_pull_beyond: self.far_pull_beyond,
            lip_pull: self.lip_pull,
            lip_line_tension: self.lip_line_tension,
            incompressible: self.incompressible,
            fast_math: false,
        })
    }
}

/// What `default` stands for: the bake's solve settings when a recipe sets none.
pub fn default_method_plan(label: &str) -> MethodPlan {
    let d = crate::pipeline::recipe::SolveSpec::default();
    let method = match (d.method, d.weights) {
        (crate::pipeline::recipe::Method::Rbf, _) => Method::Rbf,
        (
            crate::pipeline::recipe::Method::Laplacian,
            crate::solve::laplacian::WeightScheme::Convex,
        ) => Method::Convex,
        (
            crate::pipeline::recipe::Method::Laplacian,
            crate::solve::laplacian::WeightScheme::Cotangent,
        ) => Method::Cotangent,
        (
            crate::pipeline::recipe::Method::Laplacian,
            crate::solve::laplacian::WeightScheme::Uniform,
        ) => Method::Uniform,
    };
    MethodPlan {
        label: label.into(),
        method,
        constraint_weight: d.constraint_weight,
        kernel: d.rbf_kernel,
        anchor_beyond: if method == Method::Rbf {
            0.0
        } else {
            d.anchor_beyond
        },
        anchor_weight: d.anchor_weight,
        rotations: if method == Method::Rbf {
            0
        } else {
            d.rotations
        },
        rbf_prior: if method == Method::Rbf {
            0.0
        } else {
            d.rbf_prior
        },
        tension: if method == Method::Rbf {
            0.0
        } else {
            d.tension
        },
        far_pull: if method == Method::Rbf {
            0.0
        } else {
            d.far_pull
        },
        far_pull_beyond: d.far_pull_beyond,
        // The eval clones one shape per expression: the keyshapes setting.
        incompressible: if method == Method::Rbf {
            0.0
        } else {
            d.incompressible_for(crate::pipeline::recipe::TargetsMode::Keyshapes)
        },
        jaw_bulge: if method == Method::Rbf {
            0.0
        } else {
            d.jaw_bulge_for(crate::pipeline::recipe::TargetsMode::Keyshapes)
        },
        lip_pull: if method == Method::Rbf {
            0.0
        } else {
            d.lip_pull
        },
        lip_line_tension: if method == Method::Rbf {
            1.0
        } else {
            d.lip_line_tension
        },
        is_default: true,
    }
}

/// Whether an expression is one of the composed ones or a single shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExpressionKind {
    Basic,
    Shape,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ExpressionPlan {
    pub name: String,
    pub kind: ExpressionKind,
    pub facs: Option<String>,
    pub shapes: Vec<(String, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlacementPlan {
    pub capture: PathBuf,
    pub frame: usize,
    pub landmarks: PathBuf,
    pub sigma_mm: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CorrespondencePlan {
    pub landmark_file: PathBuf,
    pub landmarks: Vec<usize>,
    pub points: Vec<usize>,
    /// Indices into `EvalPlan::methods`.
    pub methods: Vec<usize>,
    pub refine: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SheetPlan {
    pub path: PathBuf,
    pub target: TargetKind,
    pub cell_height: u32,
    pub error_scale_mm: f64,
    pub motion_scale_mm: f64,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
    /// Indices into `EvalPlan::expressions`.
    pub expressions: Vec<usize>,
    /// Indices into `EvalPlan::methods`.
    pub methods: Vec<usize>,
}

/// A resolved eval recipe: absolute paths, defaults applied, names checked.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalPlan {
    pub recipe_path: PathBuf,
    pub name: String,
    pub neutral: PathBuf,
    pub shapes_dir: PathBuf,
    pub units: Units,
    pub markers: PathBuf,
    pub methods: Vec<MethodPlan>,
    pub targets: Vec<TargetKind>,
    pub far_mm: f64,
    /// Composed expressions first (recipe order), then single shapes (by name).
    pub expressions: Vec<ExpressionPlan>,
    /// Every shape some expression uses → its file.
    pub shape_files: BTreeMap<String, PathBuf>,
    pub placement: Option<PlacementPlan>,
    pub correspondence: Option<CorrespondencePlan>,
    pub report: Option<PathBuf>,
    pub markdown: Option<PathBuf>,
    pub sheet: Option<SheetPlan>,
    pub marker_preview: Option<PathBuf>,
}

/// Reads, parses and resolves an eval recipe.
pub fn load(recipe_path: &Path) -> Result<EvalPlan> {
    let text =
        crate::core::read::read_string(recipe_path, crate::core::read::TEXT).map_err(|e| {
            Error::RecipeKey {
                path: recipe_path.into(),
                key: "(file)".into(),
                message: format!("cannot read the eval recipe: {e}"),
            }
        })?;
    resolve(parse(&text, recipe_path)?, recipe_path)
}

/// Resolves a parsed recipe against the folder of `recipe_path`. The marker map need not
/// exist yet when a `placement` section says how to make it.
pub fn resolve(r: EvalRecipe, recipe_path: &Path) -> Result<EvalPlan> {
    let cx = Cx {
        recipe_path,
        dir: recipe_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
    };
    let (neutral, shapes_dir, markers) = cx.source(&r.source, r.placement.is_some())?;
    let methods = cx.methods(&r.methods)?;
    cx.check_targets(&r.targets, r.far_from_markers_mm)?;
    let (expressions, shape_files) =
        cx.expressions(&r.expressions, &r.single_shapes, &shapes_dir, &neutral)?;
    let placement = match &r.placement {
        None => None,
        Some(p) => Some(cx.placement(p)?),
    };
    let correspondence = match &r.correspondence {
        None => None,
        Some(c) => Some(cx.correspondence(c, &methods)?),
    };
    if correspondence.is_none()
        && let Some(k) = r.targets.iter().position(|&t| t == TargetKind::Warped)
    {
        return Err(cx.err(
            format!("targets[{k}]"),
            "`warped` needs a `correspondence` section: the landmarks its marker map is found from"
                .into(),
        ));
    }
    let sheet = match &r.outputs.contact_sheet {
        None => None,
        Some(s) => Some(cx.sheet(s, &r.targets, &expressions, &methods)?),
    };
    Ok(EvalPlan {
        recipe_path: recipe_path.to_path_buf(),
        name: r.name,
        neutral,
        shapes_dir,
        units: r.source.units,
        markers,
        methods,
        targets: r.targets,
        far_mm: r.far_from_markers_mm,
        expressions,
        shape_files,
        placement,
        correspondence,
        report: r.outputs.report.as_deref().map(|p| cx.path_of(p)),
        markdown: r.outputs.markdown.as_deref().map(|p| cx.path_of(p)),
        sheet,
        marker_preview: r.outputs.marker_preview.as_deref().map(|p| cx.path_of(p)),
    })
}

/// What every resolution phase shares: the recipe's path (named in errors) and its folder
/// (relative paths are resolved against it).
struct Cx<'a> {
    recipe_path: &'a Path,
    dir: PathBuf,
}

impl Cx<'_> {
    /// An error located at `key` of the recipe.
    fn err(&self, key: String, message: String) -> Error {
        Error::RecipeKey {
            path: self.recipe_path.into(),
            key,
            message,
        }
    }

    /// A recipe-relative path made absolute.
    fn path_of(&self, rel: &Path) -> PathBuf {
        normalize(&self.dir.join(rel))
    }

    /// A recipe-relative path that must name an existing file.
    fn existing(&self, key: &str, rel: &Path) -> Result<PathBuf> {
        let p = self.path_of(rel);
        if p.is_file() {
            Ok(p)
        } else {
            Err(self.err(key.into(), format!("file not found: {}", p.display())))
        }
    }

    /// `value` if it is a finite number >= 0, else an error at `key.field`.
    fn non_negative(&self, key: &str, field: &str, value: f64) -> Result<f64> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.err(
                format!("{key}.{field}"),
                format!("{value} must be a number >= 0"),
            ))
        }
    }

    /// The source section: the neutral, the shapes folder and the marker map (which may
    /// be missing when `placement` will make it).
    fn source(&self, s: &SourceSpec, has_placement: bool) -> Result<(PathBuf, PathBuf, PathBuf)> {
        let neutral = self.existing("source.neutral", &s.neutral)?;
        let shapes_dir = self.path_of(&s.shapes);
        if !shapes_dir.is_dir() {
            return Err(self.err(
                "source.shapes".into(),
                format!("folder not found: {}", shapes_dir.display()),
            ));
        }
        let markers = self.path_of(&s.markers);
        if !markers.is_file() && !has_placement {
            return Err(self.err(
                "source.markers".into(),
                format!("file not found: {}", markers.display()),
            ));
        }
        Ok((neutral, shapes_dir, markers))
    }

    /// The methods, each with a unique label and its options checked and defaulted.
    fn methods(&self, specs: &[MethodSpec]) -> Result<Vec<MethodPlan>> {
        if specs.is_empty() {
            return Err(self.err("methods".into(), "no methods".into()));
        }
        let mut methods = Vec::new();
        for (k, m) in specs.iter().enumerate() {
            let key = format!("methods[{k}]");
            let label = m.label.clone().unwrap_or_else(|| m.method.as_str().into());
            if label.is_empty() {
                return Err(self.err(format!("{key}.label"), "empty label".into()));
            }
            if methods.iter().any(|p: &MethodPlan| p.label == label) {
                return Err(self.err(
                    key,
                    format!("label `{label}` is used twice; give each entry its own `label`"),
                ));
            }
            if m.method == Method::Default {
                if m.constraint_weight.is_some()
                    || m.kernel.is_some()
                    || m.anchor_beyond.is_some()
                    || m.anchor_weight.is_some()
                    || m.rotations.is_some()
                    || m.rbf_prior.is_some()
                    || m.tension.is_some()
                    || m.far_pull.is_some()
                    || m.far_pull_beyond.is_some()
                    || m.incompressible.is_some()
                    || m.jaw_bulge.is_some()
                    || m.lip_pull.is_some()
                    || m.lip_line_tension.is_some()
                {
                    return Err(self.err(
                        key,
                        "`default` takes no options: it is what `facebake bake` does when the recipe sets none".into(),
                    ));
                }
                methods.push(default_method_plan(&label));
                continue;
            }
            methods.push(self.method(&key, m, label)?);
        }
        Ok(methods)
    }

    /// One explicit (not `default`) method: options checked against its kind, ranges
    /// checked, defaults filled in.
    fn method(&self, key: &str, m: &MethodSpec, label: String) -> Result<MethodPlan> {
        let laplacian = m.method != Method::Rbf;
        let only_laplacian = |set: bool, field: &str, what: &str| {
            if !laplacian && set {
                Err(self.err(format!("{key}.{field}"), what.into()))
            } else {
                Ok(())
            }
        };
        only_laplacian(
            m.rotations.is_some(),
            "rotations",
            "the rotation-aware refinement is for the Laplacian methods",
        )?;
        only_laplacian(
            m.rbf_prior.is_some(),
            "rbf_prior",
            "the rbf prior is for the Laplacian methods",
        )?;
        let rbf_prior = self.non_negative(key, "rbf_prior", m.rbf_prior.unwrap_or(0.0))?;
        only_laplacian(
            m.tension.is_some(),
            "tension",
            "the tension is for the Laplacian methods",
        )?;
        let tension = self.non_negative(key, "tension", m.tension.unwrap_or(0.0))?;
        only_laplacian(
            m.far_pull.is_some() || m.far_pull_beyond.is_some(),
            "far_pull",
            "the far pull is for the Laplacian methods",
        )?;
        let far_pull = self.non_negative(key, "far_pull", m.far_pull.unwrap_or(0.0))?;
        only_laplacian(
            m.incompressible.is_some(),
            "incompressible",
            "the incompressible skin is for the Laplacian methods",
        )?;
        let incompressible =
            self.non_negative(key, "incompressible", m.incompressible.unwrap_or(0.0))?;
        only_laplacian(
            m.jaw_bulge.is_some(),
            "jaw_bulge",
            "the jaw bulge is for the Laplacian methods",
        )?;
        let jaw_bulge = self.non_negative(key, "jaw_bulge", m.jaw_bulge.unwrap_or(0.0))?;
        only_laplacian(
            m.lip_pull.is_some() || m.lip_line_tension.is_some(),
            "lip_pull",
            "the lip pull is for the Laplacian methods",
        )?;
        let lip_pull = self.non_negative(key, "lip_pull", m.lip_pull.unwrap_or(0.0))?;
        let lip_line_tension = m.lip_line_tension.unwrap_or(1.0);
        if !(0.0..=1.0).contains(&lip_line_tension) {
            return Err(self.err(
                format!("{key}.lip_line_tension"),
                format!("{lip_line_tension} must be a share of the tension from 0 to 1"),
            ));
        }
        let far_pull_beyond = m
            .far_pull_beyond
            .unwrap_or(crate::pipeline::recipe::DEFAULT_FAR_PULL_BEYOND);
        if !(far_pull_beyond.is_finite() && far_pull_beyond > 0.0) {
            return Err(self.err(
                format!("{key}.far_pull_beyond"),
                format!("{far_pull_beyond} must be a positive number"),
            ));
        }
        only_laplacian(
            m.anchor_beyond.is_some() || m.anchor_weight.is_some(),
            "anchor_beyond",
            "anchors are for the Laplacian methods",
        )?;
        let anchor_beyond =
            self.non_negative(key, "anchor_beyond", m.anchor_beyond.unwrap_or(0.0))?;
        let anchor_weight = m.anchor_weight.unwrap_or(1.0);
        if !(anchor_weight.is_finite() && anchor_weight > 0.0) {
            return Err(self.err(
                format!("{key}.anchor_weight"),
                format!("{anchor_weight} must be a positive number"),
            ));
        }
        if m.kernel.is_some() && laplacian {
            return Err(self.err(
                format!("{key}.kernel"),
                format!("`kernel` is for rbf, not for {}", m.method.as_str()),
            ));
        }
        if m.constraint_weight.is_some() && !laplacian {
            return Err(self.err(
                format!("{key}.constraint_weight"),
                "`constraint_weight` is for the Laplacian methods (rbf interpolates exactly)"
                    .into(),
            ));
        }
        let w = m.constraint_weight.unwrap_or(DEFAULT_CONSTRAINT_WEIGHT);
        if !(w.is_finite() && w > 0.0) {
            return Err(self.err(
                format!("{key}.constraint_weight"),
                format!("{w} must be a positive number"),
            ));
        }
        Ok(MethodPlan {
            label,
            method: m.method,
            constraint_weight: w,
            kernel: m.kernel.unwrap_or(RbfKernel::Multiquadric),
            anchor_beyond,
            anchor_weight,
            rotations: m.rotations.unwrap_or(0),
            rbf_prior,
            tension,
            far_pull,
            far_pull_beyond,
            incompressible,
            jaw_bulge,
            lip_pull,
            lip_line_tension,
            is_default: false,
        })
    }

    /// The targets (at least one, none twice) and the far-region distance.
    fn check_targets(&self, targets: &[TargetKind], far_mm: f64) -> Result<()> {
        if targets.is_empty() {
            return Err(self.err("targets".into(), "no targets".into()));
        }
        let mut seen = BTreeSet::new();
        for (k, t) in targets.iter().enumerate() {
            if !seen.insert(*t) {
                return Err(self.err(
                    format!("targets[{k}]"),
                    format!("`{}` is listed twice", t.as_str()),
                ));
            }
        }
        if !(far_mm.is_finite() && far_mm > 0.0) {
            return Err(self.err(
                "far_from_markers_mm".into(),
                format!("{far_mm} must be a positive number"),
            ));
        }
        Ok(())
    }

    /// The composed expressions then the single shapes, with the file of every shape
    /// they use; at least one of either.
    fn expressions(
        &self,
        specs: &[ExpressionSpec],
        single_shapes: &SingleShapes,
        shapes_dir: &Path,
        neutral: &Path,
    ) -> Result<(Vec<ExpressionPlan>, BTreeMap<String, PathBuf>)> {
        let mut shape_files: BTreeMap<String, PathBuf> = BTreeMap::new();
        let mut expressions = self.composed(specs, shapes_dir, &mut shape_files)?;
        let shape_file = |name: &str| shapes_dir.join(format!("{name}.obj"));
        for (key, name) in single_shape_names(single_shapes, shapes_dir, neutral)? {
            let p = shape_file(&name);
            if !p.is_file() {
                return Err(self.err(key, format!("shape file not found: {}", p.display())));
            }
            if expressions.iter().any(|x| x.name == name) {
                return Err(self.err(
                    key,
                    format!("shape `{name}` has the name of an expression (or is listed twice)"),
                ));
            }
            shape_files.insert(name.clone(), p);
            expressions.push(ExpressionPlan {
                name: name.clone(),
                kind: ExpressionKind::Shape,
                facs: None,
                shapes: vec![(name, 1.0)],
            });
        }
        if expressions.is_empty() {
            return Err(self.err(
                "expressions".into(),
                "nothing to evaluate: give `expressions` or `single_shapes`".into(),
            ));
        }
        Ok((expressions, shape_files))
    }

    /// The composed expressions in recipe order, names unique, every shape file present
    /// (and recorded in `shape_files`).
    fn composed(
        &self,
        specs: &[ExpressionSpec],
        shapes_dir: &Path,
        shape_files: &mut BTreeMap<String, PathBuf>,
    ) -> Result<Vec<ExpressionPlan>> {
        let mut expressions: Vec<ExpressionPlan> = Vec::new();
        for (k, e) in specs.iter().enumerate() {
            let key = format!("expressions[{k}]");
            if e.name.is_empty() {
                return Err(self.err(format!("{key}.name"), "empty name".into()));
            }
            if expressions.iter().any(|x| x.name == e.name) {
                return Err(self.err(
                    format!("{key}.name"),
                    format!("expression `{}` is defined twice", e.name),
                ));
            }
            if e.shapes.is_empty() {
                return Err(self.err(format!("{key}.shapes"), "no shapes".into()));
            }
            for (s, &w) in &e.shapes {
                if !w.is_finite() {
                    return Err(self.err(
                        format!("{key}.shapes.{s}"),
                        format!("weight {w} is not a finite number"),
                    ));
                }
                let p = shapes_dir.join(format!("{s}.obj"));
                if !p.is_file() {
                    return Err(self.err(
                        format!("{key}.shapes.{s}"),
                        format!("shape file not found: {}", p.display()),
                    ));
                }
                shape_files.insert(s.clone(), p);
            }
            expressions.push(ExpressionPlan {
                name: e.name.clone(),
                kind: ExpressionKind::Basic,
                facs: e.facs.clone(),
                shapes: e.shapes.iter().map(|(s, &w)| (s.clone(), w)).collect(),
            });
        }
        Ok(expressions)
    }

    /// The placement section with its files checked.
    fn placement(&self, p: &PlacementSpec) -> Result<PlacementPlan> {
        if !(p.sigma_mm.is_finite() && p.sigma_mm > 0.0) {
            return Err(self.err(
                "placement.sigma_mm".into(),
                format!("{} must be a positive number", p.sigma_mm),
            ));
        }
        Ok(PlacementPlan {
            capture: self.existing("placement.capture", &p.capture)?,
            frame: p.frame,
            landmarks: self.existing("placement.landmarks", &p.landmarks)?,
            sigma_mm: p.sigma_mm,
        })
    }

    /// The correspondence section: its file, 4 to 68 distinct landmarks below 68, point
    /// counts of at least 4, and the curve's methods among `methods`.
    fn correspondence(
        &self,
        c: &CorrespondenceSpec,
        methods: &[MethodPlan],
    ) -> Result<CorrespondencePlan> {
        let key = "correspondence";
        if !(4..=68).contains(&c.landmarks.len()) {
            return Err(self.err(
                format!("{key}.landmarks"),
                format!("give 4 to 68 landmarks, got {}", c.landmarks.len()),
            ));
        }
        for (k, &l) in c.landmarks.iter().enumerate() {
            if l >= 68 {
                return Err(self.err(
                    format!("{key}.landmarks[{k}]"),
                    format!("{l} is not a Multi-PIE landmark (0 to 67)"),
                ));
            }
            if c.landmarks[..k].contains(&l) {
                return Err(self.err(
                    format!("{key}.landmarks[{k}]"),
                    format!("{l} is listed twice"),
                ));
            }
        }
        for (k, &n) in c.points.iter().enumerate() {
            if n < 4 {
                return Err(self.err(
                    format!("{key}.points[{k}]"),
                    format!("{n} points: the solve needs at least 4"),
                ));
            }
        }
        let labels: Vec<String> = match &c.methods {
            Some(m) => m.clone(),
            None => ["convex", "default"]
                .iter()
                .filter(|l| methods.iter().any(|m| m.label == **l))
                .map(|l| l.to_string())
                .collect(),
        };
        let mut idx = Vec::new();
        for (k, l) in labels.iter().enumerate() {
            let i = methods.iter().position(|m| &m.label == l).ok_or_else(|| {
                self.err(
                    format!("{key}.methods[{k}]"),
                    format!("`{l}` is not one of the recipe's methods"),
                )
            })?;
            idx.push(i);
        }
        Ok(CorrespondencePlan {
            landmark_file: self.existing(&format!("{key}.landmark_file"), &c.landmark_file)?,
            landmarks: c.landmarks.clone(),
            points: c.points.clone(),
            methods: idx,
            refine: c.refine,
        })
    }

    /// The contact sheet: its target among `targets`, sizes in range, its columns and
    /// rows looked up by name in the resolved expressions and methods.
    fn sheet(
        &self,
        s: &SheetSpec,
        targets: &[TargetKind],
        expressions: &[ExpressionPlan],
        methods: &[MethodPlan],
    ) -> Result<SheetPlan> {
        let key = "outputs.contact_sheet";
        if !targets.contains(&s.target) {
            return Err(self.err(
                format!("{key}.target"),
                format!("`{}` is not one of `targets`", s.target.as_str()),
            ));
        }
        if !(16..=1024).contains(&s.cell_height) {
            return Err(self.err(
                format!("{key}.cell_height"),
                format!("{} must be between 16 and 1024 pixels", s.cell_height),
            ));
        }
        for (k, v) in [
            ("error_scale_mm", s.error_scale_mm),
            ("motion_scale_mm", s.motion_scale_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(
                    format!("{key}.{k}"),
                    format!("{v} must be a positive number"),
                ));
            }
        }
        let cols: Vec<usize> = match &s.expressions {
            None => (0..expressions.len())
                .filter(|&i| expressions[i].kind == ExpressionKind::Basic)
                .collect(),
            Some(names) => names
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    expressions
                        .iter()
                        .position(|e| &e.name == n)
                        .ok_or_else(|| {
                            self.err(
                                format!("{key}.expressions[{k}]"),
                                format!("no expression `{n}` in this recipe"),
                            )
                        })
                })
                .collect::<Result<_>>()?,
        };
        if cols.is_empty() {
            return Err(self.err(
                format!("{key}.expressions"),
                "no columns: the recipe composes no expressions; list some".into(),
            ));
        }
        let rows: Vec<usize> = match &s.methods {
            None => (0..methods.len()).collect(),
            Some(labels) => labels
                .iter()
                .enumerate()
                .map(|(k, l)| {
                    methods.iter().position(|m| &m.label == l).ok_or_else(|| {
                        self.err(
                            format!("{key}.methods[{k}]"),
                            format!("no method labelled `{l}` in `methods`"),
                        )
                    })
                })
                .collect::<Result<_>>()?,
        };
        Ok(SheetPlan {
            path: self.path_of(&s.path),
            target: s.target,
            cell_height: s.cell_height,
            error_scale_mm: s.error_scale_mm,
            motion_scale_mm: s.motion_scale_mm,
            yaw_deg: s.yaw_deg,
            pitch_deg: s.pitch_deg,
            expressions: cols,
            methods: rows,
        })
    }
}

/// The single shapes as (recipe key, name): every `.obj` in the folder but the neutral,
/// sorted, for `all`; the listed names for a list.
fn single_shape_names(
    single_shapes: &SingleShapes,
    shapes_dir: &Path,
    neutral: &Path,
) -> Result<Vec<(String, String)>> {
    Ok(match single_shapes {
        SingleShapes::None => Vec::new(),
        SingleShapes::All => {
            let rd = std::fs::read_dir(shapes_dir).map_err(|e| Error::io(shapes_dir, e))?;
            let mut names = Vec::new();
            for entry in rd {
                let entry = entry.map_err(|e| Error::io(shapes_dir, e))?;
                let p = entry.path();
                if !crate::io::mesh::is_obj(&p) || !p.is_file() || normalize(&p) == neutral {
                    continue;
                }
                if let Some(stem) = p.file_stem().and_then(|s| s.to_str()) {
                    names.push(stem.to_string());
                }
            }
            names.sort();
            names
                .into_iter()
                .map(|n| ("single_shapes".to_string(), n))
                .collect()
        }
        SingleShapes::List(list) => list
            .iter()
            .enumerate()
            .map(|(k, n)| (format!("single_shapes[{k}]"), n.clone()))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = "version: 1\nname: t\nsource: { neutral: n.obj, shapes: s, units: cm, markers: m.yaml }\nmethods: [convex, { method: rbf, kernel: cubic, label: rbf3 }]\nexpressions:\n  - { name: a, shapes: { x: 1.0 } }\n";

    #[test]
    fn parses_method_forms() {
        let r = parse(MIN, Path::new("e.yaml")).unwrap();
        assert_eq!(r.methods[0].method, Method::Convex);
        assert_eq!(r.methods[1].kernel, Some(RbfKernel::Cubic));
        assert_eq!(r.methods[1].label.as_deref(), Some("rbf3"));
        assert_eq!(r.targets, default_targets());
        assert_eq!(r.single_shapes, SingleShapes::None);
    }

    #[test]
    fn unknown_method_is_located_and_named() {
        let bad = MIN.replace("methods: [convex,", "methods: [convex, cotan,");
        let msg = parse(&bad, Path::new("e.yaml")).unwrap_err().to_string();
        assert!(msg.starts_with("e.yaml:4:"), "{msg}");
        assert!(msg.contains("cotan") && msg.contains("cotangent"), "{msg}");
    }

    #[test]
    fn unknown_key_is_located() {
        let bad = MIN.replace("name: t\n", "name: t\nfar_mm: 3\n");
        let msg = parse(&bad, Path::new("e.yaml")).unwrap_err().to_string();
        assert!(
            msg.starts_with("e.yaml:3:") && msg.contains("far_mm"),
            "{msg}"
        );
    }

    #[test]
    fn another_version_is_named_before_its_keys() {
        let newer = MIN.replace("version: 1\n", "version: 2\nshapes_dir: s\n");
        let msg = parse(&newer, Path::new("e.yaml")).unwrap_err().to_string();
        assert_eq!(
            msg,
            "e.yaml: version: version 2 is not supported (this facebake reads eval recipe version 1)"
        );
    }
}

//! The YAML recipe (version 1): schema, parsing with line:column errors, and resolution
//! into a [`plan::Plan`] of absolute paths and defaults.
//!
//! The YAML crate is `serde_norway`, a maintained fork of the archived `serde_yaml` 0.9
//! with the same API (see docs/recipe.md). It is used in this module only.

pub mod plan;
pub mod points;
pub mod schema;
pub mod template;

pub use crate::clean::UpAxis;
pub use crate::export::{Compress, Format};
pub use crate::retarget::{Align, MarkerSpec};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde::de::{self, MapAccess, Visitor};

pub use crate::clean::NeutralSpec;
use crate::clean::{GapOptions, LongGaps, OneEuro, Unfillable};
use crate::core::error::{Error, Result};
use crate::io::mocap::Units;
use crate::solve::UnconstrainedPolicy;
use crate::solve::laplacian::WeightScheme;
use crate::solve::rbf::RbfKernel;

/// The whole recipe file.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Recipe {
    /// Schema version; must be 1.
    #[schemars(range(min = 1, max = 1))]
    pub version: u32,
    /// Target characters.
    pub characters: Vec<CharacterSpec>,
    /// Expression sets: groups of clips from mocap files.
    pub expressions: Vec<ExpressionSetSpec>,
    #[serde(default)]
    pub solve: SolveSpec,
    #[serde(default)]
    pub output: OutputSpec,
    /// Weight takes (Live Link Face CSV) played on the characters' ARKit-named targets.
    #[serde(default)]
    pub takes: Vec<TakeSpec>,
}

/// One target character.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CharacterSpec {
    /// Name: output file stem and report key.
    pub name: String,
    /// Target mesh file (.glb, .gltf or .obj), relative to the recipe.
    pub mesh: PathBuf,
    /// glTF node whose mesh is deformed.
    #[serde(default)]
    pub node: Option<String>,
    /// glTF mesh name to deform (when `node` is not given).
    #[serde(default)]
    pub mesh_name: Option<String>,
    /// Primitive index within the mesh (default 0): the one deformed primitive, when
    /// `primitives` is not given.
    #[serde(default)]
    pub primitive: Option<usize>,
    /// Per-primitive roles (deform / exclude / rigid), first match wins.
    #[serde(default)]
    pub primitives: Option<Vec<PrimitiveSpec>>,
    /// Space of `point:` markers: the deformed mesh's own (default) or the scene's.
    #[serde(default)]
    pub marker_space: Option<MarkerSpace>,
    /// Units of an OBJ file's coordinates (default m): `mm`, `cm`, `m`, or metres per unit
    /// (a positive number, for a scan or a sculpt in arbitrary units). glTF is always metres.
    #[serde(default)]
    pub units: Option<MeshUnits>,
    /// Marker map inline: marker name → vertex / surface point.
    #[serde(default)]
    pub markers: Option<BTreeMap<String, MarkerSpec>>,
    /// Marker map in a separate YAML file (`markers:` mapping), relative to the recipe.
    #[serde(default)]
    pub marker_file: Option<PathBuf>,
    /// Names of the expression sets baked onto this character (default: all).
    #[serde(default)]
    pub expressions: Option<Vec<String>>,
    /// Nodes that a take's eye angles turn: `{ left: EyeL, right: EyeR }` (default none).
    #[serde(default)]
    pub eyes: Option<EyeNodes>,
}

/// What one rule of `primitives:` matches (every selector given must match) and what the
/// primitives it matches do.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PrimitiveSpec {
    /// Primitives of the mesh this node instances.
    #[serde(default)]
    pub node: Option<String>,
    /// Primitives of the mesh with this name.
    #[serde(default)]
    pub mesh_name: Option<String>,
    /// The primitive with this index (in its mesh).
    #[serde(default)]
    pub primitive: Option<usize>,
    /// Primitives whose material has this name.
    #[serde(default)]
    pub material: Option<String>,
    pub role: PrimitiveRole,
    /// `rigid`: the markers whose best rigid motion the primitive follows (at least 3).
    #[serde(default)]
    pub markers: Option<Vec<String>>,
}

/// What a primitive does in the bake.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum PrimitiveRole {
    Deform,
    Exclude,
    Rigid,
}

/// The space `point:` markers are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum MarkerSpace {
    /// The deformed mesh's own coordinates (its vertex positions as stored).
    Mesh,
    /// Scene coordinates: after the node transforms (what Blender shows).
    Scene,
}

/// The mapping form of a marker place.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MarkerPlace {
    /// Vertex index (glTF: the primitive's vertex; OBJ: the 0-based `v` line).
    #[serde(default)]
    #[schemars(range(min = 0))]
    pub vertex: Option<u32>,
    /// Triangle index in the primitive (OBJ: after fan triangulation, in file order).
    #[serde(default)]
    pub triangle: Option<u32>,
    /// Barycentric coordinates in `triangle` (non-negative, sum 1).
    #[serde(default)]
    pub bary: Option<[f64; 3]>,
    /// A 3D point in mesh space (OBJ: file units; see `marker_space`), projected onto the
    /// nearest surface point.
    #[serde(default)]
    pub point: Option<[f64; 3]>,
    /// Multiplies `solve.constraint_weight` for this marker (default 1).
    #[serde(default)]
    pub weight: Option<f64>,
    /// For a map of another marker layout: the marker of the 41-marker layout this one
    /// stands for (`Mouth_Up`, `Mouth_Lend`, `Chin`, ...). Its region and side turn on the
    /// refinements that need them: the lip pull, the lip line, the jaw bulge.
    #[serde(default, rename = "as")]
    #[schemars(schema_with = "schema::layout_marker")]
    pub as_marker: Option<String>,
}

/// A marker map file: `markers:` mapping, as in a character.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MarkerFile {
    pub markers: BTreeMap<String, MarkerSpec>,
}

/// A set of clips, usually from one capture session.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExpressionSetSpec {
    pub name: String,
    /// Mocap file for clips that do not name their own (.trc), relative to the recipe.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Units, when the file does not state them.
    #[serde(default)]
    pub units: Option<Units>,
    /// Frame rate, Hz, for files that do not state it (CSV without a time column).
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// CSV reading options.
    #[serde(default)]
    pub csv: Option<CsvSpec>,
    /// Up axis of the capture: y (default) or z.
    #[serde(default)]
    pub up_axis: Option<UpAxis>,
    /// Neutral (rest) frame: a 0-based row of the file (default 0), or `auto`.
    #[serde(default)]
    pub neutral_frame: Option<NeutralSpec>,
    /// Gap filling (see docs/recipe.md).
    #[serde(default)]
    pub gaps: Option<GapsSpec>,
    /// One Euro jitter filter after stabilization (off when absent).
    #[serde(default)]
    pub smoothing: Option<OneEuro>,
    /// Markers that move with the skull only, for removing head motion (at least 3; empty
    /// list: no stabilization).
    #[serde(default)]
    pub stable_markers: Option<Vec<String>>,
    /// The clips. Absent: the whole file is one clip named after the set.
    #[serde(default)]
    pub clips: Option<Vec<ClipSpec>>,
    /// Make one clip of every run of equal, non-empty labels in the CSV `label_column`
    /// (named after the label), instead of listing `clips` (default false).
    #[serde(default)]
    pub clips_from_labels: bool,
    /// The neutral of every clip of the set: the stillest frame near the median pose of
    /// this clip (by name), instead of `neutral_frame`.
    #[serde(default)]
    pub neutral_clip: Option<String>,
    /// A template face instead of a capture: each of its shapes becomes a clip (one morph
    /// target), its motion sampled at the template's points. Not with `file` or `clips`.
    #[serde(default)]
    pub template: Option<TemplateSpec>,
}

/// A template face: a neutral mesh, its shapes on the same topology, and its point map.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TemplateSpec {
    /// The neutral mesh, relative to the recipe: an OBJ with its shapes as OBJ files, or a
    /// glTF file whose morph targets are the shapes.
    pub neutral: PathBuf,
    /// OBJ neutral: folder of `<shape>.obj` files on the neutral's topology (same `v`
    /// lines), relative to the recipe; every OBJ in it but the neutral is a shape. Default:
    /// the neutral's folder.
    #[serde(default)]
    pub shapes: Option<PathBuf>,
    /// glTF neutral: the node whose mesh holds the shapes (default: the one mesh with morph
    /// targets).
    #[serde(default)]
    pub node: Option<String>,
    /// Units of the template's coordinates (default m): `mm`, `cm`, `m`, or metres per unit.
    #[serde(default)]
    pub units: Option<MeshUnits>,
    /// The template's marker/point map inline (the same names as the characters' maps).
    #[serde(default)]
    pub markers: Option<BTreeMap<String, MarkerSpec>>,
    /// The template's map in its own YAML file (`markers:` mapping), relative to the recipe.
    #[serde(default)]
    pub marker_file: Option<PathBuf>,
    /// The shapes to take (names as the template has them, or in any ARKit convention);
    /// default all.
    #[serde(default)]
    pub include: Option<Vec<String>>,
    /// How the targets are named: as the template names them (default), or in an ARKit
    /// convention.
    #[serde(default)]
    pub naming: Option<Naming>,
    /// Write an empty target for every ARKit shape the template lacks (needs an ARKit
    /// `naming`); default false (each is a warning).
    #[serde(default)]
    pub complete: bool,
    /// Dense correspondence: this many points (1 to 20000) sampled on the template's outer
    /// surface and found on each character from the map's points, constraining the solve
    /// beside them, shape by shape, without the solve's refinements; points found across
    /// the mouth or a lid are left out. Default: the map's points only.
    #[serde(default)]
    #[schemars(range(min = 1, max = 20000))]
    pub points: Option<usize>,
}

/// Target naming of a template set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Naming {
    /// As the template's files are named.
    Template,
    /// ARKit's: `eyeBlinkLeft`.
    Arkit,
    /// Live Link Face's: `EyeBlinkLeft`.
    Livelink,
    /// Side suffixes: `eyeBlink_L`.
    Suffix,
}

impl Naming {
    pub fn convention(self) -> crate::core::arkit::Convention {
        use crate::core::arkit::Convention;
        match self {
            Naming::Template => Convention::Template,
            Naming::Arkit => Convention::Arkit,
            Naming::Livelink => Convention::LiveLink,
            Naming::Suffix => Convention::Suffix,
        }
    }
}

/// One named clip (one expression).
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClipSpec {
    pub name: String,
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// `[first, last]`, 0-based rows of the file, inclusive (default: the whole file).
    #[serde(default)]
    pub frames: Option<[usize; 2]>,
    #[serde(default)]
    pub neutral_frame: Option<NeutralSpec>,
    /// Apex frame for the keyshape: `auto` (default: the frame of largest motion) or a row.
    #[serde(default)]
    pub apex: Option<ApexSpec>,
}

/// CSV options of an expression set.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CsvSpec {
    /// Cell separator (one character: `,`, `;`, a tab...); detected when absent.
    #[serde(default)]
    pub separator: Option<char>,
    /// A column whose values label the rows (reported per clip).
    #[serde(default)]
    pub label_column: Option<String>,
}

/// How gaps are filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GapsSpec {
    /// Longest gap filled by interpolation in time, frames (default 30).
    #[serde(default = "default_max_interpolate")]
    pub max_interpolate: usize,
    /// Longer gaps: `rigid` (default: from the 4 nearest recorded markers) or `none`.
    #[serde(default = "default_long")]
    pub long: LongGaps,
    /// What nothing can fill: `fail` (default), `hold` or `drop`.
    #[serde(default = "default_unfillable")]
    pub unfillable: Unfillable,
}

fn default_max_interpolate() -> usize {
    GapOptions::default().max_interpolate
}
fn default_long() -> LongGaps {
    GapOptions::default().long
}
fn default_unfillable() -> Unfillable {
    GapOptions::default().unfillable
}

impl GapsSpec {
    pub fn options(&self) -> GapOptions {
        GapOptions {
            max_interpolate: self.max_interpolate,
            long: self.long,
            unfillable: self.unfillable,
        }
    }
}

/// `auto` or a frame number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ApexSpec {
    Auto,
    Frame(usize),
}

/// Deformation method.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    Laplacian,
    Rbf,
}

/// How marker motion is brought into the target's proportions after `align`.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Normalize {
    /// The alignment's one global scale.
    #[default]
    Global,
    /// Per-region MPEG-4 FAPU ratios (needs the eye, nose and mouth landmark markers).
    Fapu,
}

#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolveSpec {
    #[serde(default = "default_method")]
    pub method: Method,
    #[serde(default = "default_weights")]
    pub weights: WeightScheme,
    #[serde(default = "default_constraint_weight")]
    pub constraint_weight: f64,
    #[serde(default = "default_kernel")]
    pub rbf_kernel: RbfKernel,
    #[serde(default = "default_unconstrained")]
    pub unconstrained: UnconstrainedPolicy,
    #[serde(default = "default_align")]
    pub align: Align,
    /// After `align`: `global` keeps its one scale; `fapu` rescales each face region's
    /// motion by the target's MPEG-4 distances (eye separation, eye–nose, mouth–nose,
    /// mouth width) over the performer's (see src/retarget/normalize.rs).
    #[serde(default)]
    pub normalize: Normalize,
    /// Vertices farther than this many marker spacings from every marker are softly held
    /// at rest (the back of the head, the neck). 0 turns anchoring off.
    #[serde(default = "default_anchor_beyond")]
    pub anchor_beyond: f64,
    /// Weight of each anchored vertex (enters squared, like `constraint_weight`).
    #[serde(default = "default_anchor_weight")]
    pub anchor_weight: f64,
    /// Rotation-aware refinement iterations per solved shape (Laplacian only; see
    /// `Deformer::refine_rotations`). 0 turns it off.
    #[serde(default = "default_rotations")]
    pub rotations: usize,
    /// β of the RBF prior (Laplacian only; see src/solve/deform.rs): the solve is pulled toward
    /// the RBF clone of the same markers with `λ = β (mean edge / marker spacing)²`, except
    /// around the lips (vertices whose nearest marker is a lip marker). 0 off.
    #[serde(default = "default_rbf_prior")]
    pub rbf_prior: f64,
    /// γ of the tension (Laplacian only; see src/solve/deform.rs): a membrane term
    /// `μ Σ |w_ij| |u_i − u_j|²` with `μ = γ (mean edge / marker spacing)²`, so that motion
    /// levels off past the last marker instead of continuing. 0 off.
    #[serde(default = "default_tension")]
    pub tension: f64,
    /// κ of the far pull (Laplacian only; see src/solve/deform.rs): vertices farther than
    /// `far_pull_beyond` marker spacings from every marker are pulled softly toward rest
    /// with weight `κ (mean edge / marker spacing)²`. 0 off.
    #[serde(default = "default_far_pull")]
    pub far_pull: f64,
    /// Where the far pull starts, in marker spacings from the nearest marker.
    #[serde(default = "default_far_pull_beyond")]
    pub far_pull_beyond: f64,
    /// b of the lip pull (Laplacian only; see src/solve/lip_pull.rs): each vertex near the
    /// lips is pulled softly toward a Shepard blend of its own lip's markers and the mouth
    /// corners (its lip: the one nearer over the mesh's edges), with weight
    /// `b (mean edge / marker spacing)²`, fading out at one spacing. Needs the 41-marker
    /// lip names. 0 off.
    #[serde(default = "default_lip_pull")]
    pub lip_pull: f64,
    /// The share of the tension kept along the lip line near the lips (Laplacian only; see
    /// src/solve/lip_pull.rs): each edge there has its tension multiplied by
    /// `1 − (1 − t) cos²θ`, θ its angle to the mouth's width. 1: the tension unchanged.
    #[serde(default = "default_lip_line_tension")]
    pub lip_line_tension: f64,
    /// ν of the incompressible skin (Laplacian only; see src/solve/incompressible.rs): beyond 1.5
    /// marker spacings from every marker, the skin's normal motion follows its tangential
    /// compression as over incompressible tissue one marker spacing deep. 0 off. Not set:
    /// 0.01 for `targets: keyshapes`, off for `frames` (it costs 3
    /// solves a frame) and `basis` (where it cannot apply).
    #[serde(default)]
    pub incompressible: Option<f64>,
    /// g of the jaw bulge (Laplacian only; see src/solve/jaw_bulge.rs): below every marker and
    /// at the jaw's angles, the tissue moves out of the surface, a smooth field solved once
    /// per character, by g times the chin markers' down-and-back motion. 0 off. Not set: 0.3
    /// in `keyshapes` and `frames`, off in `basis` (where it cannot apply).
    #[serde(default)]
    pub jaw_bulge: Option<f64>,
    /// faer's dense kernels for the Laplacian solve's triangular solves and the per-frame
    /// product instead of facebake's fixed-order ones: faster where the fixed order costs
    /// more than 10% (docs/performance.md), but the bytes depend on the CPU. Never the
    /// default; written in the lock.
    #[serde(default)]
    pub fast_math: bool,
}

/// Default ν of the incompressible skin in `targets: keyshapes`: 0.01, from the ICT eval's
/// six expressions (docs/eval.md).
pub const DEFAULT_INCOMPRESSIBLE: f64 = 0.01;

impl SolveSpec {
    /// ν of the incompressible skin for this output mode (see `incompressible`).
    pub fn incompressible_for(&self, targets: TargetsMode) -> f64 {
        match (self.incompressible, targets) {
            (Some(nu), _) => nu,
            (None, TargetsMode::Keyshapes) => DEFAULT_INCOMPRESSIBLE,
            (None, _) => 0.0,
        }
    }

    /// g of the jaw bulge for this output mode (see `jaw_bulge`).
    pub fn jaw_bulge_for(&self, targets: TargetsMode) -> f64 {
        match (self.jaw_bulge, targets) {
            (Some(g), _) => g,
            (None, TargetsMode::Basis) => 0.0,
            (None, _) => DEFAULT_JAW_BULGE,
        }
    }
}

/// Default g of the jaw bulge: 0.3, the largest gain that adds no crease to
/// lee_perry_smith's jaw_open capture (docs/eval.md, where the ICT eval and the other
/// captures report it).
pub const DEFAULT_JAW_BULGE: f64 = 0.3;

/// Default β of the RBF prior: 0.2, with the default tension the best of 0.1 … 0.3 on the
/// ICT eval (docs/eval.md; without tension 0.3 was best).
pub const DEFAULT_RBF_PRIOR: f64 = 0.2;

/// Default γ of the tension: 0.1, of 0.05 … 0.2 the one whose mouth opens most like the
/// truth on the ICT eval's 53 single shapes (docs/eval.md, where the six expressions and
/// the real captures report it); more tension holds the free lip edges back and closes
/// open mouths.
pub const DEFAULT_TENSION: f64 = 0.1;

fn default_tension() -> f64 {
    DEFAULT_TENSION
}

/// Default b of the lip pull: 0.5, of 0.25 … 2 on the ICT eval's 53 single shapes the
/// largest gain whose mouth opens no worse than without it (docs/eval.md, where the six
/// expressions and the real captures report it).
pub const DEFAULT_LIP_PULL: f64 = 0.5;

/// Default share of the tension along the lip line: 0, of 0, 0.3 and 1 the one whose
/// capture mouths open most like their markers (docs/eval.md, where the ICT eval reports
/// it).
pub const DEFAULT_LIP_LINE_TENSION: f64 = 0.0;

fn default_lip_pull() -> f64 {
    DEFAULT_LIP_PULL
}

fn default_lip_line_tension() -> f64 {
    DEFAULT_LIP_LINE_TENSION
}

/// Default κ of the far pull: 0.4, from the ICT eval's six expressions (docs/eval.md).
pub const DEFAULT_FAR_PULL: f64 = 0.4;

/// Default start of the far pull: one marker spacing from the nearest marker.
pub const DEFAULT_FAR_PULL_BEYOND: f64 = 1.0;

fn default_far_pull() -> f64 {
    DEFAULT_FAR_PULL
}

fn default_far_pull_beyond() -> f64 {
    DEFAULT_FAR_PULL_BEYOND
}

fn default_rbf_prior() -> f64 {
    DEFAULT_RBF_PRIOR
}

/// Default rotation-aware iterations: 1. On the ICT eval one iteration lowers the mean
/// RMS, more raise it again (docs/eval.md).
pub const DEFAULT_ROTATIONS: usize = 1;

fn default_rotations() -> usize {
    DEFAULT_ROTATIONS
}

fn default_anchor_beyond() -> f64 {
    3.0
}
fn default_anchor_weight() -> f64 {
    1.0
}

fn default_method() -> Method {
    Method::Laplacian
}
fn default_weights() -> WeightScheme {
    WeightScheme::Convex
}
/// Default constraint weight. The residual falls as 1/w²: on the 4.9k-vertex demo head
/// w = 1, 3, 5, 10 leave 1.7, 0.31, ~0.1, 0.03 mm at the markers; 5 puts it at the level
/// of optical-marker noise (~0.1 mm).
pub const DEFAULT_CONSTRAINT_WEIGHT: f64 = 5.0;

fn default_constraint_weight() -> f64 {
    DEFAULT_CONSTRAINT_WEIGHT
}
fn default_kernel() -> RbfKernel {
    RbfKernel::Multiquadric
}
fn default_unconstrained() -> UnconstrainedPolicy {
    UnconstrainedPolicy::Rest
}
fn default_align() -> Align {
    Align::Similarity
}

impl Default for SolveSpec {
    fn default() -> Self {
        Self {
            method: default_method(),
            weights: default_weights(),
            constraint_weight: default_constraint_weight(),
            rbf_kernel: default_kernel(),
            unconstrained: default_unconstrained(),
            align: default_align(),
            normalize: Normalize::default(),
            anchor_beyond: default_anchor_beyond(),
            anchor_weight: default_anchor_weight(),
            rotations: default_rotations(),
            rbf_prior: default_rbf_prior(),
            tension: default_tension(),
            far_pull: default_far_pull(),
            far_pull_beyond: default_far_pull_beyond(),
            lip_pull: default_lip_pull(),
            lip_line_tension: default_lip_line_tension(),
            incompressible: None,
            jaw_bulge: None,
            fast_math: false,
        }
    }
}

/// Which morph targets a bake writes.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum TargetsMode {
    /// One target per clip, at its apex frame; animations are fitted weights.
    Keyshapes,
    /// One target per frame of every clip (short clips); animations switch between them.
    Frames,
    /// The fewest principal components that reproduce every frame within
    /// `basis_tolerance_mm`; animations are the components' weights.
    Basis,
}

impl TargetsMode {
    /// Every mode.
    pub const ALL: [TargetsMode; 3] = [
        TargetsMode::Keyshapes,
        TargetsMode::Frames,
        TargetsMode::Basis,
    ];

    /// As a recipe writes it (`output.targets`).
    pub fn as_str(self) -> &'static str {
        match self {
            TargetsMode::Keyshapes => "keyshapes",
            TargetsMode::Frames => "frames",
            TargetsMode::Basis => "basis",
        }
    }

    /// The mode a recipe word names.
    pub fn parse(s: &str) -> Option<TargetsMode> {
        Self::ALL.into_iter().find(|m| m.as_str() == s)
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output folder, relative to the recipe (`--out` overrides it). Default `out`.
    #[serde(default = "default_dir")]
    pub dir: PathBuf,
    #[serde(default = "default_format")]
    pub format: Format,
    #[serde(default = "default_targets")]
    pub targets: TargetsMode,
    /// Write one weights animation per clip (default true).
    #[serde(default = "default_true")]
    pub animations: bool,
    /// Write NORMAL deltas when the primitive has normals, and TANGENT deltas when it also
    /// has tangents (default true).
    #[serde(default = "default_true")]
    pub normals: bool,
    /// Position deltas shorter than this are written as 0 (stored sparsely), mm.
    #[serde(default = "default_zero_below_mm")]
    pub zero_below_mm: f64,
    /// Animation keys that linear interpolation reproduces within this much vertex motion
    /// are dropped, mm (0 keeps every key).
    #[serde(default = "default_key_tolerance_mm")]
    pub key_tolerance_mm: f64,
    /// Write the head motion removed by stabilization as rotation/translation channels of
    /// the mesh's node(s), in each clip's animation (default false).
    #[serde(default)]
    pub head_motion: bool,
    /// `targets: basis`: largest per-vertex error of any played frame against the solved
    /// frame, mm.
    #[serde(default = "default_basis_tolerance_mm")]
    pub basis_tolerance_mm: f64,
    /// Store our morph-target POSITION/NORMAL deltas with KHR_mesh_quantization (SHORT or
    /// BYTE; the dequantization scale goes on a new leaf node holding the mesh). Default
    /// false.
    #[serde(default)]
    pub quantize: bool,
    #[serde(default)]
    pub compress: Compress,
    /// `compress: meshopt`: bound on a morph-target position delta's error at weight 1
    /// (and on the rest positions' error), mm; the grid is the coarsest power-of-two step
    /// within it. Default 0.03.
    #[serde(default = "default_compress_tolerance_mm")]
    pub compress_tolerance_mm: f64,
    /// Write `<character>.html` beside the output: a self-contained page (the file and
    /// three.js embedded) showing the character with a slider per target and its clips.
    /// Default false.
    #[serde(default)]
    pub viewer: bool,
    /// `all`: every texture coordinate set of the mesh file is written; `used`: only the
    /// sets a primitive's material samples (a primitive without a textured material keeps
    /// none), their accessors and bytes left out. Default `all`.
    #[serde(default)]
    pub texcoords: crate::export::Texcoords,
    /// With `compress: meshopt`: `input` keeps the mesh file's vertex and triangle order
    /// (a vertex keeps its index); `optimized` reorders each triangle primitive for the
    /// GPU's vertex cache and numbers its vertices in first use (meshoptimizer), where that
    /// makes the compressed file smaller. Default `input`.
    #[serde(default)]
    pub vertex_order: crate::export::VertexOrder,
    /// Write every character into one file, `<combined>.glb` (or `.gltf`), instead of one
    /// file per character: one scene with a root node per character (its nodes and meshes
    /// prefixed `<character>_`), one animation per clip name. Default: absent, one file
    /// per character.
    #[serde(default)]
    pub combined: Option<String>,
}

fn default_basis_tolerance_mm() -> f64 {
    0.1
}

fn default_compress_tolerance_mm() -> f64 {
    0.03
}

fn default_zero_below_mm() -> f64 {
    0.001
}
fn default_key_tolerance_mm() -> f64 {
    0.05
}

fn default_dir() -> PathBuf {
    PathBuf::from("out")
}
fn default_format() -> Format {
    Format::Glb
}
fn default_targets() -> TargetsMode {
    TargetsMode::Keyshapes
}
fn default_true() -> bool {
    true
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            dir: default_dir(),
            format: default_format(),
            targets: default_targets(),
            animations: true,
            normals: true,
            zero_below_mm: default_zero_below_mm(),
            key_tolerance_mm: default_key_tolerance_mm(),
            head_motion: false,
            basis_tolerance_mm: default_basis_tolerance_mm(),
            quantize: false,
            compress: Compress::None,
            compress_tolerance_mm: default_compress_tolerance_mm(),
            viewer: false,
            texcoords: crate::export::Texcoords::All,
            vertex_order: crate::export::VertexOrder::Input,
            combined: None,
        }
    }
}

// ---- takes: weight takes played on targets the character has ----

/// The eye nodes of a character, for a take's eye angles and the eyeLook targets: each
/// turns about the centre of the sphere its rigid primitives lie on, else of its mesh's
/// bounds (its origin when it has no mesh), composed with its own transform.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EyeNodes {
    /// The node of the face's left eye (`LeftEyeYaw`, `LeftEyePitch`, `LeftEyeRoll`).
    #[serde(default)]
    pub left: Option<String>,
    /// The node of the face's right eye (`RightEyeYaw` …).
    #[serde(default)]
    pub right: Option<String>,
    /// How far an eye turns in its eyeLook target at weight 1 (degrees, 0–90; default 35,
    /// Live Link Face's angle per unit weight); 0 leaves the eyeballs out of those targets.
    #[serde(default)]
    #[schemars(range(min = 0, max = 90))]
    pub look_degrees: Option<f64>,
}

/// One weight take: a Live Link Face CSV whose weights drive the characters' morph targets
/// of the same ARKit names (any spelling), as one animation per character.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TakeSpec {
    /// Animation name: unique among the takes and the clips of every character it plays on.
    pub name: String,
    /// The take's CSV file, relative to the recipe.
    pub file: PathBuf,
    /// Characters it plays on (default: every character).
    #[serde(default)]
    pub characters: Option<Vec<String>>,
    /// Frames per second of the `ff` field of the app's `Timecode` (default: the smallest
    /// of 24, 25, 30, 48, 50, 60, 100, 120 above the largest `ff` in the file).
    #[serde(default)]
    #[schemars(range(min = 1))]
    pub timecode_rate: Option<f64>,
    /// Write the file's head angles as the rotation of the mesh's node(s), composed with
    /// the node's own (default true; a file without head angles writes none).
    #[serde(default = "default_true")]
    pub head_motion: bool,
}

/// The length unit of an OBJ target: a named one or metres per unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeshUnits {
    Named(Units),
    /// Metres per file unit (positive, finite).
    PerUnit(f64),
}

impl MeshUnits {
    /// Metres per file unit.
    pub fn to_m(self) -> f64 {
        match self {
            MeshUnits::Named(u) => u.to_m(),
            MeshUnits::PerUnit(m) => m,
        }
    }

    /// The unit to suggest for `per_unit` metres per file unit: the named one within a
    /// factor of 2 ([`Units::near`]), else the number.
    pub fn fitting(per_unit: f64) -> MeshUnits {
        Units::near(per_unit).map_or(MeshUnits::PerUnit(per_unit), MeshUnits::Named)
    }
}

/// As a recipe writes it: `cm`, or metres per unit to 3 significant digits (`0.0594`).
impl fmt::Display for MeshUnits {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            MeshUnits::Named(u) => f.write_str(u.as_str()),
            MeshUnits::PerUnit(m) => f.write_str(&crate::core::text::significant(*m, 3)),
        }
    }
}

impl<'de> Deserialize<'de> for MeshUnits {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = MeshUnits;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`mm`, `cm`, `m`, or metres per unit (a positive number)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<MeshUnits, E> {
                if v.is_finite() && v > 0.0 {
                    Ok(MeshUnits::PerUnit(v))
                } else {
                    Err(E::invalid_value(de::Unexpected::Float(v), &self))
                }
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<MeshUnits, E> {
                if v > 0 {
                    Ok(MeshUnits::PerUnit(v as f64))
                } else {
                    Err(E::invalid_value(de::Unexpected::Unsigned(v), &self))
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<MeshUnits, E> {
                Err(E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<MeshUnits, E> {
                // The names as `Units` spells them in a recipe.
                Units::deserialize(de::value::StrDeserializer::<de::value::Error>::new(v))
                    .map(MeshUnits::Named)
                    .map_err(|_| E::invalid_value(de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for ApexSpec {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ApexSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`auto` or a frame number")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<ApexSpec, E> {
                Ok(ApexSpec::Frame(v as usize))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<ApexSpec, E> {
                if v == "auto" {
                    Ok(ApexSpec::Auto)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for NeutralSpec {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        match ApexSpec::deserialize(d)? {
            ApexSpec::Auto => Ok(NeutralSpec::Auto),
            ApexSpec::Frame(f) => Ok(NeutralSpec::Frame(f)),
        }
    }
}

/// A marker entry: a bare vertex index or a [`MarkerPlace`] mapping.
impl<'de> Deserialize<'de> for MarkerSpec {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MarkerSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a vertex index or a mapping with `vertex`, `triangle` + `bary`, or `point`",
                )
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<MarkerSpec, E> {
                let v = u32::try_from(v).map_err(|_| E::custom("vertex index too large"))?;
                Ok(MarkerSpec {
                    vertex: Some(v),
                    ..Default::default()
                })
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<MarkerSpec, A::Error> {
                let p = MarkerPlace::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(MarkerSpec {
                    vertex: p.vertex,
                    triangle: p.triangle,
                    bary: p.bary,
                    point: p.point,
                    weight: p.weight,
                    as_marker: p.as_marker,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// Deserializes `name: <marker>` maps with the short form allowed.
pub(crate) fn parse_marker_map(text: &str, path: &Path) -> Result<BTreeMap<String, MarkerSpec>> {
    Ok(from_yaml::<MarkerFile>(text, path)?.markers)
}

/// Parses recipe text. `path` is used in error messages only.
pub fn parse(text: &str, path: &Path) -> Result<Recipe> {
    parse_versioned(text, path, "", |r: &Recipe| r.version)
}

/// A recipe of some kind (`kind` as [`check_version`] takes it) whose `version` is read
/// by `version`, parsed once: only a text that fails (or is not version 1) is read again
/// for its version, which is told before whatever else is wrong.
pub(crate) fn parse_versioned<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
    kind: &str,
    version: impl Fn(&T) -> u32,
) -> Result<T> {
    match from_yaml::<T>(text, path) {
        Ok(r) if version(&r) == 1 => Ok(r),
        parsed => {
            check_version(text, path, kind)?;
            parsed
        }
    }
}

/// The version of a recipe (`kind` names which: "" for a bake recipe, "eval recipe "...),
/// read before its keys: a recipe of another version is told so, not that its keys are
/// unknown or missing here. A text whose top is not a mapping with a `version` passes
/// here; its full parse says what is wrong.
pub(crate) fn check_version(text: &str, path: &Path, kind: &str) -> Result<()> {
    #[derive(serde::Deserialize)]
    struct Versioned {
        version: Option<serde_norway::Value>,
    }
    match from_yaml::<Versioned>(text, path) {
        Ok(Versioned { version: Some(v) }) if v.as_u64() != Some(1) => {
            let shown = serde_norway::to_string(&v).unwrap_or_default();
            Err(Error::RecipeKey {
                path: path.into(),
                key: "version".into(),
                message: format!(
                    "version {} is not supported (this facebake reads {kind}version 1)",
                    shown.trim()
                ),
            })
        }
        _ => Ok(()),
    }
}

/// Parses YAML `text` into `T`, with the file's `line:column` on errors. The one place YAML
/// text is parsed (recipes, marker maps, eval recipes).
pub(crate) fn from_yaml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T> {
    if let Some((line, column)) = too_deep(text) {
        return Err(Error::Recipe {
            path: path.into(),
            line: Some(line),
            column: Some(column),
            message: format!(
                "nested more than {MAX_NESTING} levels deep (the most a YAML file read here may be)"
            ),
        });
    }
    serde_norway::from_str(text).map_err(|e| yaml_error(path, e))
}

/// The deepest nesting a YAML text may have: the YAML crate's own recursion limit, checked
/// before the text is handed to it (which takes time quadratic in the depth to refuse it).
pub(crate) const MAX_NESTING: usize = 128;

/// Where `text` first nests deeper than [`MAX_NESTING`] (1-based line and column), if it
/// does. Levels are counted over-generously, so a text it passes is within the YAML
/// crate's limit: each indentation level, each `- ` or `? ` that starts a node on a line,
/// and each open `[` or `{` (outside quotes and comments). Block scalars (`|`, `>`) are
/// skipped.
fn too_deep(text: &str) -> Option<(usize, usize)> {
    let mut indents: Vec<usize> = Vec::new();
    let mut flow = 0usize;
    let mut quote: Option<u8> = None;
    // Block scalar: lines indented more than this are its text.
    let mut scalar_of: Option<usize> = None;
    for (l, line) in text.lines().enumerate() {
        let b = line.as_bytes();
        let indent = b.iter().take_while(|&&c| c == b' ').count();
        let blank = b[indent..].iter().all(|c| c.is_ascii_whitespace());
        if let Some(parent) = scalar_of {
            if blank || indent > parent {
                continue;
            }
            scalar_of = None;
        }
        let mut i = indent;
        if quote.is_none() && flow == 0 {
            if blank || b[i] == b'#' {
                continue;
            }
            while indents.last().is_some_and(|&top| top >= indent) {
                indents.pop();
            }
            indents.push(indent);
            // `- ` and `? ` at the start of a node open one more level each.
            while i < b.len()
                && matches!(b[i], b'-' | b'?')
                && b.get(i + 1).is_none_or(|c| *c == b' ' || *c == b'\t')
            {
                i += 1;
                while i < b.len() && matches!(b[i], b' ' | b'\t') {
                    i += 1;
                }
                indents.push(i);
                if indents.len() > MAX_NESTING {
                    return Some((l + 1, i + 1));
                }
            }
            if indents.len() > MAX_NESTING {
                return Some((l + 1, indent + 1));
            }
        }
        // Where a node may start: after a separator, not inside a plain scalar.
        let mut at_node = true;
        while i < b.len() {
            let c = b[i];
            match quote {
                Some(b'"') => match c {
                    b'\\' => i += 1,
                    b'"' => quote = None,
                    _ => {}
                },
                Some(_) => {
                    if c == b'\'' {
                        if b.get(i + 1) == Some(&b'\'') {
                            i += 1;
                        } else {
                            quote = None;
                        }
                    }
                }
                None => match c {
                    b'#' if i == 0 || matches!(b[i - 1], b' ' | b'\t') => break,
                    b'"' | b'\'' if at_node => quote = Some(c),
                    b'[' | b'{' if at_node || flow > 0 => {
                        flow += 1;
                        if indents.len() + flow > MAX_NESTING {
                            return Some((l + 1, i + 1));
                        }
                    }
                    b']' | b'}' if flow > 0 => flow -= 1,
                    b'|' | b'>' if at_node && flow == 0 => {
                        // A block scalar: its text is on the lines indented more.
                        let rest = line[i + 1..].trim_start_matches(|c: char| {
                            c.is_ascii_digit() || c == '+' || c == '-'
                        });
                        let rest = rest.trim_start();
                        if rest.is_empty() || rest.starts_with('#') {
                            scalar_of = Some(indent);
                            break;
                        }
                    }
                    _ => {}
                },
            }
            at_node = quote.is_none()
                && (matches!(c, b' ' | b'\t' | b',' | b'[' | b'{') || (c == b':' && flow > 0));
            i += 1;
        }
    }
    None
}

fn yaml_error(path: &Path, e: serde_norway::Error) -> Error {
    let loc = e.location();
    let mut message = e.to_string();
    // The crate ends its message with the place, which the error already leads with.
    if let Some(l) = &loc {
        let suffix = format!(" at line {} column {}", l.line(), l.column());
        if let Some(head) = message.strip_suffix(&suffix) {
            message = head.to_string();
        }
    }
    message += &unknown_field_hint(&message);
    Error::Recipe {
        path: path.into(),
        line: loc.as_ref().map(|l| l.line()),
        column: loc.as_ref().map(|l| l.column()),
        message,
    }
}

/// For serde's "unknown field `x`, expected one of `a`, `b`, …": the expected key nearest
/// to `x`, as "; did you mean `a`?" (or "" when none is near).
fn unknown_field_hint(message: &str) -> String {
    let Some((_, rest)) = message.split_once("unknown field `") else {
        return String::new();
    };
    let Some((name, expected)) = rest.split_once('`') else {
        return String::new();
    };
    let keys: Vec<String> = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(String::from)
        .collect();
    crate::core::text::did_you_mean(name, &keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "version: 1\ncharacters:\n  - name: a\n    mesh: a.obj\n    markers:\n      Chin: 3\n      Nose: { triangle: 1, bary: [0.2, 0.3, 0.5] }\nexpressions:\n  - name: s\n    file: s.trc\n";

    #[test]
    fn parses_minimal_recipe_with_defaults() {
        let r = parse(MINIMAL, Path::new("r.yaml")).unwrap();
        assert_eq!(r.solve.weights, WeightScheme::Convex);
        assert_eq!(r.output.targets, TargetsMode::Keyshapes);
        let m = r.characters[0].markers.as_ref().unwrap();
        assert_eq!(m["Chin"].vertex, Some(3));
        assert_eq!(m["Nose"].triangle, Some(1));
    }

    #[test]
    fn targets_modes_are_named_as_a_recipe_reads_them() {
        for m in TargetsMode::ALL {
            let yaml = MINIMAL.to_string() + &format!("output:\n  targets: {}\n", m.as_str());
            assert_eq!(parse(&yaml, Path::new("r.yaml")).unwrap().output.targets, m);
            assert_eq!(TargetsMode::parse(m.as_str()), Some(m));
        }
        assert_eq!(TargetsMode::parse("Frames"), None);
    }

    #[test]
    fn unknown_key_names_line_and_column() {
        let bad = MINIMAL.replace("    mesh: a.obj", "    mesh: a.obj\n    wieghts: 3");
        let e = parse(&bad, Path::new("r.yaml")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("r.yaml:5:"), "{msg}");
        assert!(msg.contains("wieghts"), "{msg}");
        // The place is given once, in front; no key of a character is near `wieghts`.
        assert!(!msg.contains(" at line "), "{msg}");
        assert!(msg.ends_with('`') && !msg.contains("did you mean"), "{msg}");
        // A key near one of the expected is suggested.
        let bad = MINIMAL.replace(
            "    mesh: a.obj",
            "    mesh: a.obj\n    marker_flie: m.yaml",
        );
        let msg = parse(&bad, Path::new("r.yaml")).unwrap_err().to_string();
        assert!(msg.ends_with("; did you mean `marker_file`?"), "{msg}");
    }

    #[test]
    fn mesh_units_are_a_name_or_metres_per_unit() {
        let units = |v: &str| {
            let text = MINIMAL.replace(
                "    mesh: a.obj",
                &format!("    mesh: a.obj\n    units: {v}"),
            );
            parse(&text, Path::new("r.yaml")).map(|r| r.characters[0].units)
        };
        assert_eq!(units("cm").unwrap(), Some(MeshUnits::Named(Units::Cm)));
        assert_eq!(units("0.0594").unwrap(), Some(MeshUnits::PerUnit(0.0594)));
        assert_eq!(units("2").unwrap(), Some(MeshUnits::PerUnit(2.0)));
        assert_eq!(units("0.0594").unwrap().unwrap().to_m(), 0.0594);
        for bad in ["0", "-0.5", "-3", "inch", ".nan"] {
            let msg = units(bad).unwrap_err().to_string();
            assert!(
                msg.starts_with("r.yaml:5:")
                    && msg.contains("`mm`, `cm`, `m`, or metres per unit (a positive number)"),
                "{bad}: {msg}"
            );
        }
    }

    #[test]
    fn another_version_is_named_before_its_keys() {
        for (version, shown) in [("2", "2"), ("\"1.1\"", "'1.1'")] {
            let text = format!("version: {version}\nshots: []\n");
            let msg = parse(&text, Path::new("r.yaml")).unwrap_err().to_string();
            assert_eq!(
                msg,
                format!(
                    "r.yaml: version: version {shown} is not supported (this facebake reads version 1)"
                )
            );
        }
        // Version 1 with a mistake is still told the mistake.
        let msg = parse("version: 1\nshots: []\n", Path::new("r.yaml"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("unknown field `shots`"), "{msg}");
    }

    #[test]
    fn wrong_type_is_located() {
        let bad = MINIMAL.replace(
            "version: 1\n",
            "version: 1\nsolve:\n  constraint_weight: heavy\n",
        );
        let msg = parse(&bad, Path::new("r.yaml")).unwrap_err().to_string();
        assert!(msg.contains("r.yaml:3:"), "{msg}");
    }
}

//! A parsed recipe resolved into a bake plan: paths joined to the recipe's folder,
//! defaults applied, names checked. Files are checked for existence here; their contents
//! are read by the loaders.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{
    Align, ApexSpec, CharacterSpec, ExpressionSetSpec, Format, MarkerSpace, MarkerSpec, Method,
    NeutralSpec, Normalize, OutputSpec, PrimitiveRole, Recipe, SolveSpec, TargetsMode, UpAxis,
};
use crate::clean::{GapOptions, OneEuro};
use crate::core::error::{Error, Result};
use crate::core::paths::normalize;
use crate::core::read;
use crate::io::mesh::gltf_load::{MeshSelect, PartRule, Role};
use crate::io::mocap::LoadOptions;
use crate::io::mocap::Units;
use crate::io::mocap::csv::CsvOptions;
use crate::io::take::TakeOptions;
use crate::solve::UnconstrainedPolicy;
use crate::solve::laplacian::WeightScheme;
use crate::solve::rbf::RbfKernel;

/// An eye's turn in its eyeLook target at weight 1 when `eyes.look_degrees` is not given:
/// Live Link Face's eye angles are this many degrees per unit of the look weights
/// (docs/recipe.md, "Eyes").
pub const DEFAULT_EYE_LOOK_DEGREES: f64 = 35.0;

/// Everything a bake needs, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The recipe file, as given; relative paths in it start from its folder.
    pub recipe_path: PathBuf,
    /// SHA-256 of the files read while resolving (the recipe, marker files), of the bytes
    /// that were parsed: a lock records these, not a later re-read.
    pub read_hashes: BTreeMap<PathBuf, String>,
    /// The characters, in recipe order.
    pub characters: Vec<CharacterPlan>,
    /// Every clip of every expression set, set by set in recipe order.
    pub clips: Vec<ClipPlan>,
    /// The `solve:` settings, defaults applied.
    pub solve: SolvePlan,
    /// The `output:` settings, lengths in metres.
    pub output: OutputPlan,
    /// The `takes:`, in recipe order.
    pub takes: Vec<TakePlan>,
}

/// One character, resolved: its mesh, primitive selection, marker map and clips.
#[derive(Debug, Clone, PartialEq)]
pub struct CharacterPlan {
    /// The recipe's `name`: output file stem, lock file name and report key (unique).
    pub name: String,
    /// Target mesh (.glb, .gltf or .obj), against the recipe's folder; checked to exist.
    pub mesh_path: PathBuf,
    /// Which primitives are deformed, excluded or rigid (`node`, `mesh_name`, `primitive(s)`).
    pub select: MeshSelect,
    /// Space of `point:` markers.
    pub marker_space: MarkerSpace,
    /// Metres per unit of an OBJ target.
    pub units_to_m: f64,
    /// Marker map, sorted by marker name.
    pub markers: Vec<(String, MarkerSpec)>,
    /// Where the marker map came from (recipe or marker file), for messages.
    pub markers_from: PathBuf,
    /// Indices into `Plan::clips`.
    pub clips: Vec<usize>,
    /// Node names a take's left and right eye angles turn (`eyes:`), and the eyeLook
    /// targets.
    pub eyes: [Option<String>; 2],
    /// An eye's turn in its eyeLook target at weight 1, radians (`eyes.look_degrees`).
    pub eye_look: f64,
}

/// One clip of an expression set, resolved: its file, rows, neutral, apex and the set's
/// cleaning options.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipPlan {
    /// Name of its expression set.
    pub set: String,
    /// Clip name (the set's name when it lists no clips; the label with `clips_from_labels`).
    pub name: String,
    /// Mocap file (the clip's `file`, else its set's), against the recipe's folder; checked
    /// to exist.
    pub file: PathBuf,
    /// Inclusive 0-based rows, if given.
    pub frames: Option<(usize, usize)>,
    /// Neutral frame: the clip's `neutral_frame`, else the set's (or `neutral_clip`), else
    /// row 0.
    pub neutral: NeutralSpec,
    /// Apex frame for the keyshape: the clip's `apex`, default `auto`.
    pub apex: ApexSpec,
    /// Gap filling: the set's `gaps`, defaults when absent.
    pub gaps: GapOptions,
    /// One Euro filter of the set (`smoothing`); `None`: off.
    pub smoothing: Option<OneEuro>,
    /// How to read `file`.
    pub load: LoadOptions,
    /// The set's stable markers for head stabilization (none, or at least 3).
    pub stable_markers: Vec<String>,
    /// The set's `units`, for files that do not state theirs.
    pub units: Option<Units>,
    /// Up axis of the capture: the set's `up_axis`, default y.
    pub up_axis: UpAxis,
    /// Recipe key of this clip, e.g. `expressions[0].clips[2]`, for messages.
    pub key: String,
    /// Recipe key of its expression set, e.g. `expressions[0]`.
    pub set_key: String,
    /// For a template set's target: the template and its shapes (then `file` is the first
    /// shape, or the neutral for an empty target).
    pub template: Option<super::template::TemplateClip>,
}

/// The `solve:` settings, defaults applied (each term is described on `SolveSpec`).
#[derive(Debug, Clone, PartialEq)]
pub struct SolvePlan {
    /// Deformation method (`solve.method`, default laplacian).
    pub method: Method,
    /// Laplacian edge weights (`solve.weights`, default convex).
    pub weights: WeightScheme,
    /// Weight of each marker constraint (`solve.constraint_weight`, > 0, default 5).
    pub constraint_weight: f64,
    /// RBF kernel of `method: rbf` and of the RBF prior (`solve.rbf_kernel`).
    pub rbf_kernel: RbfKernel,
    /// Mesh pieces with no marker: held at rest or an error (`solve.unconstrained`).
    pub unconstrained: UnconstrainedPolicy,
    /// How each clip's neutral markers are fitted to the target's (`solve.align`).
    pub align: Align,
    /// After `align`: one global scale, or per-region FAPU ratios (`solve.normalize`).
    pub normalize: Normalize,
    /// Marker spacings beyond which vertices are softly held at rest; 0: off.
    pub anchor_beyond: f64,
    /// Weight of each anchored vertex (> 0).
    pub anchor_weight: f64,
    /// Rotation-aware refinement iterations per solved shape (Laplacian only); 0: off.
    pub rotations: usize,
    /// β of the RBF prior (Laplacian only); 0: off.
    pub rbf_prior: f64,
    /// γ of the tension (Laplacian only); 0: off.
    pub tension: f64,
    /// κ of the far pull (Laplacian only); 0: off.
    pub far_pull: f64,
    /// Where the far pull starts, in marker spacings from the nearest marker.
    pub far_pull_beyond: f64,
    /// b of the lip pull (Laplacian only); 0: off.
    pub lip_pull: f64,
    /// Share of the tension kept along the lip line (0 … 1; 1: unchanged).
    pub lip_line_tension: f64,
    /// ν of the incompressible skin for this recipe's output mode
    /// (`SolveSpec::incompressible_for`).
    pub incompressible: f64,
    /// Whether `solve.incompressible` is set in the recipe (else the output mode's default).
    pub incompressible_set: bool,
    /// g of the jaw bulge for this recipe's output mode (`SolveSpec::jaw_bulge_for`).
    pub jaw_bulge: f64,
    /// Whether `solve.jaw_bulge` is set in the recipe (else the output mode's default).
    pub jaw_bulge_set: bool,
    /// faer's CPU-dependent kernels for the solves and the per-frame product
    /// (`solve.fast_math`).
    pub fast_math: bool,
}

impl SolvePlan {
    /// The Laplacian's setup as the recipe gives it.
    pub fn laplacian_setup(&self) -> crate::solve::deform::LaplacianSetup {
        crate::solve::deform::LaplacianSetup {
            weights: self.weights,
            constraint_weight: self.constraint_weight,
            anchor_beyond: self.anchor_beyond,
            anchor_weight: self.anchor_weight,
            rbf_prior: self.rbf_prior,
            rbf_kernel: self.rbf_kernel,
            tension: self.tension,
            far_pull: self.far_pull,
            far_pull_beyond: self.far_pull_beyond,
            lip_pull: self.lip_pull,
            lip_line_tension: self.lip_line_tension,
            incompressible: self.incompressible,
            fast_math: self.fast_math,
        }
    }
}

/// The `output:` settings, resolved: lengths in metres (the recipe gives them in mm).
#[derive(Debug, Clone, PartialEq)]
pub struct OutputPlan {
    /// Output folder: `--out` as given, else `output.dir` against the recipe's folder.
    pub dir: PathBuf,
    /// File format: `glb`, or `gltf` with a `.bin` beside it (`output.format`).
    pub format: Format,
    /// Which morph targets are written (`output.targets`, default keyshapes).
    pub targets: TargetsMode,
    /// Write one weights animation per clip (`output.animations`).
    pub animations: bool,
    /// Write NORMAL (and TANGENT) deltas where the primitive has them (`output.normals`).
    pub normals: bool,
    /// Metres.
    pub zero_below: f64,
    /// Metres.
    pub key_tolerance: f64,
    /// Write the head motion removed by stabilization as node rotation/translation.
    pub head_motion: bool,
    /// Metres (`targets: basis`).
    pub basis_tolerance: f64,
    /// KHR_mesh_quantization for our deltas.
    pub quantize: bool,
    /// How the buffers are stored (`output.compress`).
    pub compress: crate::export::Compress,
    /// Metres (`output.compress_tolerance_mm`).
    pub compress_tolerance: f64,
    /// Write `<character>.html` beside the output (`output.viewer`).
    pub viewer: bool,
    /// Which texture coordinate sets to keep (`output.texcoords`).
    pub texcoords: crate::export::Texcoords,
    /// Vertex and triangle order of compressed files (`output.vertex_order`).
    pub vertex_order: crate::export::VertexOrder,
    /// File stem of the one file holding every character (`output.combined`); `None`:
    /// one file per character.
    pub combined: Option<String>,
}

/// Reads, parses and resolves a recipe file. `out_override` is `--out`.
pub fn load(recipe_path: &Path, out_override: Option<&Path>) -> Result<Plan> {
    let text = read::read_string(recipe_path, read::TEXT).map_err(|e| Error::RecipeKey {
        path: recipe_path.into(),
        key: "(file)".into(),
        message: format!("cannot read the recipe: {e}"),
    })?;
    let recipe = super::parse(&text, recipe_path)?;
    let mut plan = resolve(recipe, recipe_path, out_override)?;
    plan.read_hashes.insert(
        recipe_path.to_path_buf(),
        crate::core::hash::hash_bytes(text.as_bytes()),
    );
    Ok(plan)
}

/// Resolves a parsed recipe against the folder of `recipe_path`.
pub fn resolve(recipe: Recipe, recipe_path: &Path, out_override: Option<&Path>) -> Result<Plan> {
    let r = Resolver {
        recipe_path,
        dir: recipe_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
    };
    if recipe.characters.is_empty() {
        return Err(r.key_err("characters".into(), "no characters".into()));
    }
    if recipe.expressions.is_empty() {
        return Err(r.key_err("expressions".into(), "no expression sets".into()));
    }
    let s = &recipe.solve;
    r.check_solve(s)?;
    let mut read_hashes = BTreeMap::new();
    let (clips, set_clips) = r.clips(&recipe, &mut read_hashes)?;
    let mut characters = Vec::new();
    let mut seen_names = Vec::new();
    for (i, c) in recipe.characters.iter().enumerate() {
        characters.push(r.character(
            i,
            c,
            &clips,
            &set_clips,
            &mut seen_names,
            &mut read_hashes,
        )?);
    }
    let out = &recipe.output;
    r.check_output(out)?;
    let takes = r.takes(&recipe, &characters, &clips)?;
    let plan = Plan {
        recipe_path: recipe_path.to_path_buf(),
        read_hashes,
        characters,
        clips,
        solve: solve_plan(s, out.targets),
        output: OutputPlan {
            dir: match out_override {
                Some(p) => p.to_path_buf(),
                None => r.dir.join(&out.dir),
            },
            format: out.format,
            targets: out.targets,
            animations: out.animations,
            normals: out.normals,
            zero_below: out.zero_below_mm * 1e-3,
            key_tolerance: out.key_tolerance_mm * 1e-3,
            head_motion: out.head_motion,
            basis_tolerance: out.basis_tolerance_mm * 1e-3,
            quantize: out.quantize,
            compress: out.compress,
            compress_tolerance: out.compress_tolerance_mm * 1e-3,
            viewer: out.viewer,
            texcoords: out.texcoords,
            vertex_order: out.vertex_order,
            combined: out.combined.clone(),
        },
        takes,
    };
    check_outputs(&plan)?;
    Ok(plan)
}

/// The solve settings of a plan, with ν and g for the output mode `targets`.
fn solve_plan(s: &SolveSpec, targets: TargetsMode) -> SolvePlan {
    SolvePlan {
        method: s.method,
        weights: s.weights,
        constraint_weight: s.constraint_weight,
        rbf_kernel: s.rbf_kernel,
        unconstrained: s.unconstrained,
        align: s.align,
        normalize: s.normalize,
        anchor_beyond: s.anchor_beyond,
        anchor_weight: s.anchor_weight,
        rotations: s.rotations,
        rbf_prior: s.rbf_prior,
        tension: s.tension,
        far_pull: s.far_pull,
        far_pull_beyond: s.far_pull_beyond,
        lip_pull: s.lip_pull,
        lip_line_tension: s.lip_line_tension,
        incompressible: s.incompressible_for(targets),
        incompressible_set: s.incompressible.is_some(),
        jaw_bulge: s.jaw_bulge_for(targets),
        jaw_bulge_set: s.jaw_bulge.is_some(),
        fast_math: s.fast_math,
    }
}

/// The indices into `Plan::clips` of each expression set's clips, by set name.
type SetClips = BTreeMap<String, Vec<usize>>;

/// What resolving needs throughout: where the recipe is, for located errors and for
/// relative paths.
struct Resolver<'a> {
    recipe_path: &'a Path,
    /// The recipe's folder, which relative paths start from.
    dir: PathBuf,
}

impl Resolver<'_> {
    /// An error at recipe key `key`.
    fn key_err(&self, key: String, message: String) -> Error {
        Error::RecipeKey {
            path: self.recipe_path.into(),
            key,
            message,
        }
    }

    /// `rel` against the recipe's folder, which must be a file (else an error at `key`).
    fn existing(&self, key: String, rel: &Path) -> Result<PathBuf> {
        let p = normalize(&self.dir.join(rel));
        if p.is_file() {
            Ok(p)
        } else if p.is_dir() {
            Err(self.key_err(key, format!("{} is a directory, not a file", p.display())))
        } else if let Some(what) = read::not_regular(&p) {
            Err(self.key_err(key, format!("{} {what}, not a regular file", p.display())))
        } else {
            Err(self.key_err(key, format!("file not found: {}", p.display())))
        }
    }

    /// Checks the solve numbers' ranges (the optional terms: 0 switches one off).
    fn check_solve(&self, s: &SolveSpec) -> Result<()> {
        if !(s.constraint_weight.is_finite() && s.constraint_weight > 0.0) {
            return Err(self.key_err(
                "solve.constraint_weight".into(),
                format!("{} must be a positive number", s.constraint_weight),
            ));
        }
        let off_or_positive = |key: &str, value: f64| -> Result<()> {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(self.key_err(
                    key.into(),
                    format!("{value} must be 0 (off) or a positive number"),
                ))
            }
        };
        off_or_positive("solve.anchor_beyond", s.anchor_beyond)?;
        if !(s.anchor_weight.is_finite() && s.anchor_weight > 0.0) {
            return Err(self.key_err(
                "solve.anchor_weight".into(),
                format!("{} must be a positive number", s.anchor_weight),
            ));
        }
        off_or_positive("solve.rbf_prior", s.rbf_prior)?;
        off_or_positive("solve.tension", s.tension)?;
        off_or_positive("solve.far_pull", s.far_pull)?;
        off_or_positive("solve.lip_pull", s.lip_pull)?;
        if !(0.0..=1.0).contains(&s.lip_line_tension) {
            return Err(self.key_err(
                "solve.lip_line_tension".into(),
                format!(
                    "{} must be a share of the tension from 0 to 1",
                    s.lip_line_tension
                ),
            ));
        }
        if let Some(nu) = s.incompressible {
            off_or_positive("solve.incompressible", nu)?;
        }
        if let Some(g) = s.jaw_bulge {
            off_or_positive("solve.jaw_bulge", g)?;
        }
        if !(s.far_pull_beyond.is_finite() && s.far_pull_beyond > 0.0) {
            return Err(self.key_err(
                "solve.far_pull_beyond".into(),
                format!(
                    "{} must be a positive number of marker spacings",
                    s.far_pull_beyond
                ),
            ));
        }
        Ok(())
    }

    /// Every clip, set by set, and the indices of each set's clips by set name.
    fn clips(
        &self,
        recipe: &Recipe,
        read_hashes: &mut BTreeMap<PathBuf, String>,
    ) -> Result<(Vec<ClipPlan>, SetClips)> {
        let mut clips = Vec::new();
        let mut set_clips: SetClips = BTreeMap::new();
        for (si, set) in recipe.expressions.iter().enumerate() {
            let skey = format!("expressions[{si}]");
            if set_clips.contains_key(&set.name) {
                return Err(self.key_err(
                    format!("{skey}.name"),
                    format!("expression set `{}` is defined twice", set.name),
                ));
            }
            let ids = match &set.template {
                Some(t) => self.template_clips(&skey, set, t, recipe, read_hashes, &mut clips)?,
                None => self.set_clips(&skey, set, recipe.output.head_motion, &mut clips)?,
            };
            set_clips.insert(set.name.clone(), ids);
        }
        Ok((clips, set_clips))
    }

    /// Resolves a template set (recipe key `skey`): one clip per target, of two frames
    /// (the neutral and the shape, in metres), its apex the shape.
    fn template_clips(
        &self,
        skey: &str,
        set: &ExpressionSetSpec,
        t: &super::TemplateSpec,
        recipe: &Recipe,
        read_hashes: &mut BTreeMap<PathBuf, String>,
        clips: &mut Vec<ClipPlan>,
    ) -> Result<Vec<usize>> {
        if recipe.output.targets != TargetsMode::Keyshapes {
            return Err(self.key_err(
                "output.targets".into(),
                format!(
                    "`{}` needs captures; a template set ({skey}) gives one keyshape per shape: use `targets: keyshapes`",
                    recipe.output.targets.as_str()
                ),
            ));
        }
        if recipe.output.head_motion {
            return Err(self.key_err(
                "output.head_motion".into(),
                format!("a template set ({skey}) has no head motion to write"),
            ));
        }
        if t.points.is_some() && recipe.solve.method != super::Method::Laplacian {
            return Err(self.key_err(
                format!("{skey}.template.points"),
                "correspondence points are constraints of the Laplacian solve: they need `solve.method: laplacian`".into(),
            ));
        }
        let map = self.marker_map(
            &format!("{skey}.template"),
            &t.markers,
            &t.marker_file,
            read_hashes,
        )?;
        let targets = super::template::resolve(
            self.recipe_path,
            &self.dir,
            &|key, rel| self.existing(key, rel),
            skey,
            set,
            t,
            map,
        )?;
        let mut ids = Vec::new();
        for target in targets {
            let file = target
                .clip
                .files()
                .next()
                .unwrap_or(&target.clip.template.neutral)
                .clone();
            ids.push(clips.len());
            clips.push(ClipPlan {
                set: set.name.clone(),
                name: target.name,
                file,
                frames: None,
                neutral: NeutralSpec::Frame(0),
                apex: ApexSpec::Frame(1),
                gaps: GapOptions::default(),
                smoothing: None,
                load: LoadOptions::default(),
                stable_markers: Vec::new(),
                units: Some(Units::M),
                up_axis: UpAxis::Y,
                key: format!("{skey}.template"),
                set_key: skey.to_string(),
                template: Some(target.clip),
            });
        }
        Ok(ids)
    }

    /// Resolves the clips of one expression set (recipe key `skey`) onto `clips`, and
    /// returns their indices.
    fn set_clips(
        &self,
        skey: &str,
        set: &ExpressionSetSpec,
        head_motion: bool,
        clips: &mut Vec<ClipPlan>,
    ) -> Result<Vec<usize>> {
        if let Some(r) = set.rate_hz
            && !(r.is_finite() && r > 0.0)
        {
            return Err(self.key_err(
                format!("{skey}.rate_hz"),
                format!("{r} must be a positive number"),
            ));
        }
        let stable = self.stable_markers(skey, set, head_motion)?;
        let load = LoadOptions {
            csv: CsvOptions {
                separator: set.csv.as_ref().and_then(|c| c.separator),
                rate_hz: set.rate_hz,
                units: set.units,
                label_column: set.csv.as_ref().and_then(|c| c.label_column.clone()),
            },
        };
        let specs = self.clip_specs(skey, set, &load)?;
        let set_neutral = self.set_neutral(skey, set, &specs)?;
        let mut ids = Vec::new();
        for (ci, c) in specs.iter().enumerate() {
            let ckey = if set.clips_from_labels {
                format!("{skey}.clips_from_labels[{ci}]")
            } else if set.clips.is_some() {
                format!("{skey}.clips[{ci}]")
            } else {
                skey.to_string()
            };
            let rel = c.file.as_ref().or(set.file.as_ref()).ok_or_else(|| {
                self.key_err(
                    format!("{ckey}.file"),
                    "no mocap file (give `file` on the clip or its set)".into(),
                )
            })?;
            let file_key = if c.file.is_some() {
                format!("{ckey}.file")
            } else {
                format!("{skey}.file")
            };
            let file = self.existing(file_key, rel)?;
            if let Some([a, b]) = c.frames
                && a > b
            {
                return Err(self.key_err(
                    format!("{ckey}.frames"),
                    format!("[{a}, {b}]: the first frame is after the last"),
                ));
            }
            if let (Some(ApexSpec::Frame(f)), Some([a, b])) = (c.apex, c.frames)
                && (f < a || f > b)
            {
                return Err(self.key_err(
                    format!("{ckey}.apex"),
                    format!("apex frame {f} is outside the clip's frames [{a}, {b}]"),
                ));
            }
            ids.push(clips.len());
            clips.push(ClipPlan {
                set: set.name.clone(),
                name: c.name.clone(),
                file,
                frames: c.frames.map(|[a, b]| (a, b)),
                neutral: c
                    .neutral_frame
                    .or(set_neutral)
                    .unwrap_or(NeutralSpec::Frame(0)),
                gaps: set.gaps.map(|g| g.options()).unwrap_or_default(),
                smoothing: set.smoothing,
                load: load.clone(),
                apex: c.apex.unwrap_or(ApexSpec::Auto),
                stable_markers: stable.clone(),
                units: set.units,
                up_axis: set.up_axis.unwrap_or(UpAxis::Y),
                key: ckey,
                set_key: skey.to_string(),
                template: None,
            });
        }
        Ok(ids)
    }

    /// A set's stable markers (none, or at least 3 for a rigid fit; some are needed
    /// when `head_motion` writes what stabilization removes).
    fn stable_markers(
        &self,
        skey: &str,
        set: &ExpressionSetSpec,
        head_motion: bool,
    ) -> Result<Vec<String>> {
        let stable = set.stable_markers.clone().unwrap_or_default();
        if head_motion && stable.is_empty() {
            return Err(self.key_err(
                format!("{skey}.stable_markers"),
                "output.head_motion writes the head motion that stabilization removes, so every expression set needs stable_markers".into(),
            ));
        }
        if !stable.is_empty() && stable.len() < 3 {
            return Err(self.key_err(
                format!("{skey}.stable_markers"),
                format!(
                    "{} given; a rigid fit needs at least 3 (or an empty list for none)",
                    crate::core::text::count(stable.len(), "marker")
                ),
            ));
        }
        Ok(stable)
    }

    /// A set's clip list: as given, one clip per label run of the set's file
    /// (`clips_from_labels`, which reads the file), or the whole file as one clip.
    fn clip_specs(
        &self,
        skey: &str,
        set: &ExpressionSetSpec,
        load: &LoadOptions,
    ) -> Result<Vec<super::ClipSpec>> {
        Ok(match &set.clips {
            _ if set.clips_from_labels => {
                let lkey = format!("{skey}.clips_from_labels");
                if set.clips.is_some() {
                    return Err(self.key_err(
                        lkey,
                        "give either `clips` or `clips_from_labels`, not both".into(),
                    ));
                }
                if load.csv.label_column.is_none() {
                    return Err(self.key_err(
                        lkey,
                        "needs `csv: { label_column: ... }` naming the column of labels".into(),
                    ));
                }
                let rel = set.file.as_ref().ok_or_else(|| {
                    self.key_err(
                        format!("{skey}.file"),
                        "`clips_from_labels` needs the set's `file`".into(),
                    )
                })?;
                let file = self.existing(format!("{skey}.file"), rel)?;
                let loaded = crate::io::mocap::load_with(&file, load)?;
                let labels = loaded.frame_labels.unwrap_or_default();
                let runs = crate::io::mocap::label_runs(&labels);
                if runs.is_empty() {
                    return Err(
                        self.key_err(lkey, format!("no row of {} has a label", file.display()))
                    );
                }
                runs.into_iter()
                    .map(|(name, a, b)| super::ClipSpec {
                        name,
                        file: None,
                        frames: Some([a, b]),
                        neutral_frame: None,
                        apex: None,
                    })
                    .collect()
            }
            Some(c) if c.is_empty() => {
                return Err(self.key_err(format!("{skey}.clips"), "empty clip list".into()));
            }
            Some(c) => c.clone(),
            None => vec![super::ClipSpec {
                name: set.name.clone(),
                file: None,
                frames: None,
                neutral_frame: None,
                apex: None,
            }],
        })
    }

    /// The set's default neutral: `neutral_frame`, or within the frames of the clip named
    /// by `neutral_clip`.
    fn set_neutral(
        &self,
        skey: &str,
        set: &ExpressionSetSpec,
        specs: &[super::ClipSpec],
    ) -> Result<Option<NeutralSpec>> {
        let Some(name) = &set.neutral_clip else {
            return Ok(set.neutral_frame);
        };
        let nkey = format!("{skey}.neutral_clip");
        if set.neutral_frame.is_some() {
            return Err(self.key_err(
                nkey,
                "give either `neutral_frame` or `neutral_clip`, not both".into(),
            ));
        }
        let c = specs.iter().find(|c| &c.name == name).ok_or_else(|| {
            let names: Vec<&str> = specs.iter().map(|c| c.name.as_str()).collect();
            self.key_err(
                nkey.clone(),
                format!(
                    "no clip named `{name}` in this set (clips: {})",
                    names.join(", ")
                ),
            )
        })?;
        let [a, b] = c.frames.ok_or_else(|| {
            self.key_err(
                nkey,
                format!("clip `{name}` has no `frames` range to find the neutral in"),
            )
        })?;
        Ok(Some(NeutralSpec::Within(a, b)))
    }

    /// Resolves character `i`: its name (unique, in `seen_names`), mesh, marker map (a
    /// marker file's hash goes to `read_hashes`) and clips.
    fn character(
        &self,
        i: usize,
        c: &CharacterSpec,
        clips: &[ClipPlan],
        set_clips: &SetClips,
        seen_names: &mut Vec<String>,
        read_hashes: &mut BTreeMap<PathBuf, String>,
    ) -> Result<CharacterPlan> {
        let key = format!("characters[{i}]");
        if c.name.is_empty() || c.name.contains(['/', '\\']) || c.name.starts_with('.') {
            return Err(self.key_err(
                format!("{key}.name"),
                format!("`{}` cannot be used as a file name", c.name),
            ));
        }
        if seen_names.contains(&c.name) {
            return Err(self.key_err(
                format!("{key}.name"),
                format!(
                    "character `{}` is defined twice (its output file would be written twice)",
                    c.name
                ),
            ));
        }
        seen_names.push(c.name.clone());
        let mesh_path = self.existing(format!("{key}.mesh"), &c.mesh)?;
        let (markers, markers_from) =
            self.marker_map(&key, &c.markers, &c.marker_file, read_hashes)?;
        let ext = mesh_path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if c.units.is_some() && ext != "obj" {
            return Err(self.key_err(
                format!("{key}.units"),
                "`units` applies to OBJ targets only (glTF is metres)".into(),
            ));
        }
        let ids = self.character_clips(&key, c, clips, set_clips)?;
        self.dense_alone(&key, c, clips, &ids, &markers)?;
        let look = c.eyes.as_ref().and_then(|e| e.look_degrees);
        let eye_look = match look {
            None => DEFAULT_EYE_LOOK_DEGREES.to_radians(),
            Some(d) if (0.0..=90.0).contains(&d) => d.to_radians(),
            Some(d) => {
                return Err(self.key_err(
                    format!("{key}.eyes.look_degrees"),
                    format!("{d} is outside 0–90 degrees"),
                ));
            }
        };
        let select = mesh_select(c, &key, &markers).map_err(|(k, m)| self.key_err(k, m))?;
        // `point:` markers are in the file's units; the mesh is loaded in metres.
        let units_to_m = c.units.map_or(1.0, |u| u.to_m());
        let markers: BTreeMap<String, MarkerSpec> = markers
            .into_iter()
            .map(|(k, mut v)| {
                v.point = v.point.map(|p| p.map(|x| x * units_to_m));
                (k, v)
            })
            .collect();
        Ok(CharacterPlan {
            name: c.name.clone(),
            mesh_path,
            select,
            marker_space: c.marker_space.unwrap_or(MarkerSpace::Mesh),
            units_to_m,
            markers: markers.into_iter().collect(),
            markers_from,
            clips: ids,
            eyes: c.eyes.clone().map_or([None, None], |e| [e.left, e.right]),
            eye_look,
        })
    }

    /// A template set with `points` constrains the solve at its correspondence points,
    /// which no other set moves: a character that bakes one bakes no other set.
    fn dense_alone(
        &self,
        key: &str,
        c: &CharacterSpec,
        clips: &[ClipPlan],
        ids: &[usize],
        markers: &BTreeMap<String, MarkerSpec>,
    ) -> Result<()> {
        let dense = |i: &usize| {
            clips[*i]
                .template
                .as_ref()
                .filter(|t| t.template.points.is_some())
        };
        let Some(first) = ids.iter().find(|i| dense(i).is_some()) else {
            return Ok(());
        };
        if let Some(other) = ids.iter().find(|i| clips[**i].set != clips[*first].set) {
            return Err(self.key_err(
                format!("{key}.expressions"),
                format!(
                    "set `{}` has `template.points`, so its correspondence points constrain `{}`'s solve, and set `{}` has none of them: bake the sets as two characters (the same mesh under two names)",
                    clips[*first].set, c.name, clips[*other].set
                ),
            ));
        }
        if let Some(name) = markers
            .keys()
            .find(|n| crate::retarget::correspond::is_point_name(n))
        {
            return Err(self.key_err(
                format!("{key}.markers"),
                format!(
                    "marker `{name}` has the form of a correspondence point's name (cp0000, …), which set `{}`'s `template.points` gives; rename it",
                    clips[*first].set
                ),
            ));
        }
        Ok(())
    }

    /// A character's marker map (inline, or read from its marker file) and where it came
    /// from; fails when there is none, both, or it is empty.
    /// (A template's point map too: `key` is then its `template` key.)
    fn marker_map(
        &self,
        key: &str,
        inline: &Option<BTreeMap<String, MarkerSpec>>,
        file: &Option<PathBuf>,
        read_hashes: &mut BTreeMap<PathBuf, String>,
    ) -> Result<(BTreeMap<String, MarkerSpec>, PathBuf)> {
        let (markers, markers_from) = match (inline, file) {
            (Some(_), Some(_)) => {
                return Err(self.key_err(
                    format!("{key}.markers"),
                    "give `markers` or `marker_file`, not both".into(),
                ));
            }
            (None, None) => {
                return Err(self.key_err(
                    format!("{key}.markers"),
                    "no marker map (`markers` or `marker_file`)".into(),
                ));
            }
            (Some(m), None) => (m.clone(), self.recipe_path.to_path_buf()),
            (None, Some(f)) => {
                let p = self.existing(format!("{key}.marker_file"), f)?;
                let text = read::read_string(&p, read::TEXT).map_err(|e| Error::io(&p, e))?;
                read_hashes.insert(p.clone(), crate::core::hash::hash_bytes(text.as_bytes()));
                (super::parse_marker_map(&text, &p)?, p)
            }
        };
        if markers.is_empty() {
            return Err(self.key_err(format!("{key}.markers"), "the marker map is empty".into()));
        }
        Ok((markers, markers_from))
    }

    /// The sorted indices of the clips a character is baked with (its `expressions`, else
    /// every set); fails on an unknown set or two clips of the same name.
    fn character_clips(
        &self,
        key: &str,
        c: &CharacterSpec,
        clips: &[ClipPlan],
        set_clips: &SetClips,
    ) -> Result<Vec<usize>> {
        let sets: Vec<String> = match &c.expressions {
            Some(names) => names.clone(),
            None => set_clips.keys().cloned().collect(),
        };
        let mut ids: Vec<usize> = Vec::new();
        for name in &sets {
            let Some(set_ids) = set_clips.get(name) else {
                return Err(self.key_err(
                    format!("{key}.expressions"),
                    format!("no expression set named `{name}`"),
                ));
            };
            ids.extend(set_ids);
        }
        // Clip names become morph-target and animation names: unique per character.
        for (k, &a) in ids.iter().enumerate() {
            if let Some(&b) = ids[..k].iter().find(|&&b| clips[b].name == clips[a].name) {
                return Err(self.key_err(
                    format!("{}.name", clips[a].key),
                    format!(
                        "clip name `{}` is also used by {} and both are baked onto `{}`",
                        clips[a].name, clips[b].key, c.name
                    ),
                ));
            }
        }
        ids.sort_unstable();
        Ok(ids)
    }

    /// Checks the output tolerances and the combined file's name.
    fn check_output(&self, out: &OutputSpec) -> Result<()> {
        for (key, v) in [
            ("output.zero_below_mm", out.zero_below_mm),
            ("output.key_tolerance_mm", out.key_tolerance_mm),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(self.key_err(key.into(), format!("{v} must be a number >= 0")));
            }
        }
        if !(out.basis_tolerance_mm.is_finite() && out.basis_tolerance_mm > 0.0) {
            return Err(self.key_err(
                "output.basis_tolerance_mm".into(),
                format!("{} must be a number > 0", out.basis_tolerance_mm),
            ));
        }
        if !(out.compress_tolerance_mm.is_finite() && out.compress_tolerance_mm > 0.0) {
            return Err(self.key_err(
                "output.compress_tolerance_mm".into(),
                format!("{} must be a number > 0", out.compress_tolerance_mm),
            ));
        }
        if out.compress == crate::export::Compress::Meshopt && out.combined.is_some() {
            return Err(self.key_err(
                "output.compress".into(),
                "`meshopt` cannot be used with output.combined (the combined file is merged from uncompressed documents); drop one of the two".into(),
            ));
        }
        if out.vertex_order != crate::export::VertexOrder::Input
            && out.compress != crate::export::Compress::Meshopt
        {
            return Err(self.key_err(
                "output.vertex_order".into(),
                "`optimized` reorders the vertices of compressed files; it needs output.compress: meshopt".into(),
            ));
        }
        if out.viewer && out.combined.is_some() {
            return Err(self.key_err(
                "output.viewer".into(),
                "the viewer page is written beside each character's own file, and output.combined writes none; drop one of the two".into(),
            ));
        }
        if let Some(name) = &out.combined
            && (name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.'))
        {
            return Err(self.key_err(
                "output.combined".into(),
                format!("`{name}` cannot be used as a file name"),
            ));
        }
        Ok(())
    }
}

/// Every file a character's bake reads, besides the recipe.
pub fn character_inputs(plan: &Plan, ch: &CharacterPlan) -> Vec<PathBuf> {
    let mut files = vec![ch.mesh_path.clone()];
    // A .gltf reads its external buffers and images too.
    if ch
        .mesh_path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"))
        && let Ok(text) = read::read(&ch.mesh_path, read::MESH)
        && let Ok(json) = serde_json::from_slice::<serde_json::Value>(&text)
    {
        let dir = ch.mesh_path.parent().unwrap_or(Path::new(""));
        for key in ["buffers", "images"] {
            for item in json[key].as_array().into_iter().flatten() {
                // Resolved as the reader resolves it (`%20` is a space); a URI it refuses
                // is the mesh's error, not a file read.
                if let Some(uri) = item["uri"].as_str().filter(|u| !u.starts_with("data:"))
                    && let Ok(file) = crate::io::mesh::gltf_buffers::file_of(uri, Some(dir))
                {
                    files.push(normalize(&file));
                }
            }
        }
    }
    if ch.markers_from != plan.recipe_path {
        files.push(ch.markers_from.clone());
    }
    for &ci in &ch.clips {
        let c = &plan.clips[ci];
        let mut read = vec![c.file.clone()];
        if let Some(t) = &c.template {
            read.push(t.template.neutral.clone());
            read.extend(t.files().cloned());
            if t.template.markers_from != plan.recipe_path {
                read.push(t.template.markers_from.clone());
            }
        }
        for f in read {
            if !files.contains(&f) {
                files.push(f);
            }
        }
    }
    for t in plan.takes_of(ch) {
        if !files.contains(&t.file) {
            files.push(t.file.clone());
        }
    }
    files
}

/// Output files of a character, in write order: its own file, or with
/// `output.combined` the one file every character is written into.
pub fn character_outputs(plan: &Plan, ch: &CharacterPlan) -> Vec<PathBuf> {
    let mut files = output_files(plan, plan.output.combined.as_deref().unwrap_or(&ch.name));
    files.extend(viewer_file(plan, ch));
    files
}

/// The viewer page of a character (`output.viewer`), written after its file.
pub fn viewer_file(plan: &Plan, ch: &CharacterPlan) -> Option<PathBuf> {
    plan.output
        .viewer
        .then(|| plan.output.dir.join(format!("{}.html", ch.name)))
}

/// The files written for output stem `stem`, in write order.
pub fn output_files(plan: &Plan, stem: &str) -> Vec<PathBuf> {
    match plan.output.format {
        Format::Glb => vec![plan.output.dir.join(format!("{stem}.glb"))],
        Format::Gltf => vec![
            plan.output.dir.join(format!("{stem}.bin")),
            plan.output.dir.join(format!("{stem}.gltf")),
        ],
    }
}

/// The lock file of a character (`<out>/<character>.lock`).
pub fn lock_path(plan: &Plan, ch: &CharacterPlan) -> PathBuf {
    plan.output.dir.join(format!("{}.lock", ch.name))
}

/// Every file a bake would write must be written once and must not be one of the bake's
/// inputs. Paths are compared absolute and case-insensitively: `Head.glb` and `head.glb`
/// are one file on macOS and Windows, and a recipe must bake the same everywhere.
fn check_outputs(plan: &Plan) -> Result<()> {
    let same = |p: &Path| {
        let abs = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        normalize(&abs).to_string_lossy().to_lowercase()
    };
    let mut inputs: BTreeMap<String, PathBuf> = BTreeMap::new();
    inputs.insert(same(&plan.recipe_path), plan.recipe_path.clone());
    for ch in &plan.characters {
        for f in character_inputs(plan, ch) {
            inputs.insert(same(&f), f);
        }
    }
    let mut written: BTreeMap<String, (PathBuf, String)> = BTreeMap::new();
    // (recipe key, who, files): the combined file once, then each character's files and
    // lock.
    let mut owners: Vec<(String, String, Vec<PathBuf>)> = Vec::new();
    if let Some(stem) = &plan.output.combined {
        let key = "output.combined".to_string();
        owners.push((key.clone(), key, output_files(plan, stem)));
    }
    for (i, ch) in plan.characters.iter().enumerate() {
        let mut outs = match plan.output.combined {
            Some(_) => Vec::new(),
            None => character_outputs(plan, ch),
        };
        outs.push(lock_path(plan, ch));
        owners.push((
            format!("characters[{i}].name"),
            format!("characters[{i}]"),
            outs,
        ));
    }
    for (key, who, outs) in owners {
        for out in outs {
            let k = same(&out);
            let err = |message: String| Error::RecipeKey {
                path: plan.recipe_path.clone(),
                key: key.clone(),
                message,
            };
            if let Some(input) = inputs.get(&k) {
                return Err(err(format!(
                    "its output {} would overwrite the input {} (choose another output.dir or name)",
                    out.display(),
                    input.display()
                )));
            }
            if let Some((other, j)) = written.get(&k) {
                return Err(err(format!(
                    "its output {} is also written by {j} as {} (names that differ only in case are one file on macOS and Windows)",
                    out.display(),
                    other.display()
                )));
            }
            written.insert(k, (out, who.clone()));
        }
    }
    Ok(())
}

/// The primitive selection of a character: the old single `primitive:`, or its
/// `primitives:` rules (the character's `node` / `mesh_name` are their defaults).
/// Errors are `(recipe key, message)`.
fn mesh_select(
    c: &CharacterSpec,
    key: &str,
    markers: &BTreeMap<String, MarkerSpec>,
) -> std::result::Result<MeshSelect, (String, String)> {
    let Some(rules) = &c.primitives else {
        return Ok(MeshSelect {
            node: c.node.clone(),
            mesh: c.mesh_name.clone(),
            primitive: c.primitive.unwrap_or(0),
            parts: Vec::new(),
        });
    };
    if c.primitive.is_some() {
        return Err((
            format!("{key}.primitive"),
            "give `primitive` or `primitives`, not both".into(),
        ));
    }
    if rules.is_empty() {
        return Err((format!("{key}.primitives"), "empty list".into()));
    }
    let mut parts = Vec::with_capacity(rules.len());
    for (i, r) in rules.iter().enumerate() {
        let rkey = format!("{key}.primitives[{i}]");
        let role = match (r.role, &r.markers) {
            (PrimitiveRole::Rigid, Some(names)) => {
                let mut distinct = names.clone();
                distinct.sort();
                distinct.dedup();
                if distinct.len() < 3 {
                    return Err((
                        format!("{rkey}.markers"),
                        format!(
                            "{}; a rigid fit needs at least 3",
                            crate::core::text::count(distinct.len(), "distinct marker")
                        ),
                    ));
                }
                if let Some(bad) = names.iter().find(|n| !markers.contains_key(*n)) {
                    return Err((
                        format!("{rkey}.markers"),
                        format!("marker `{bad}` is not in the character's marker map"),
                    ));
                }
                Role::Rigid(names.clone())
            }
            (PrimitiveRole::Rigid, None) => {
                return Err((
                    format!("{rkey}.markers"),
                    "`role: rigid` needs `markers`: the markers it follows".into(),
                ));
            }
            (_, Some(_)) => {
                return Err((
                    format!("{rkey}.markers"),
                    "`markers` goes with `role: rigid` only".into(),
                ));
            }
            (PrimitiveRole::Deform, None) => Role::Deform,
            (PrimitiveRole::Exclude, None) => Role::Exclude,
        };
        parts.push(PartRule {
            node: r.node.clone().or_else(|| c.node.clone()),
            mesh: r.mesh_name.clone().or_else(|| c.mesh_name.clone()),
            primitive: r.primitive,
            material: r.material.clone(),
            role,
            key: rkey,
        });
    }
    Ok(MeshSelect {
        node: c.node.clone(),
        mesh: c.mesh_name.clone(),
        primitive: 0,
        parts,
    })
}

// ---- takes ----

/// One take of `takes:`, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct TakePlan {
    /// Animation name.
    pub name: String,
    /// The take's file, against the recipe's folder; checked to exist.
    pub file: PathBuf,
    pub options: TakeOptions,
    /// Write the file's head angles as node rotation.
    pub head_motion: bool,
    /// Names of the characters it plays on, in recipe order.
    pub characters: Vec<String>,
    /// Its recipe key (`takes[2]`), for messages.
    pub key: String,
}

impl Plan {
    /// The takes played on `ch`, in recipe order.
    pub fn takes_of<'a>(
        &'a self,
        ch: &CharacterPlan,
    ) -> impl Iterator<Item = &'a TakePlan> + use<'a> {
        let name = ch.name.clone();
        self.takes
            .iter()
            .filter(move |t| t.characters.contains(&name))
    }
}

impl Resolver<'_> {
    /// Every take: names unique among the takes and the clips of its characters, the
    /// characters it names defined, its file there.
    fn takes(
        &self,
        recipe: &Recipe,
        characters: &[CharacterPlan],
        clips: &[ClipPlan],
    ) -> Result<Vec<TakePlan>> {
        let mut takes: Vec<TakePlan> = Vec::new();
        for (i, t) in recipe.takes.iter().enumerate() {
            let key = format!("takes[{i}]");
            if t.name.is_empty() {
                return Err(self.key_err(format!("{key}.name"), "empty name".into()));
            }
            if let Some(other) = takes.iter().find(|o| o.name == t.name) {
                return Err(self.key_err(
                    format!("{key}.name"),
                    format!("take `{}` is also {}", t.name, other.key),
                ));
            }
            if !recipe.output.animations {
                return Err(self.key_err(
                    key,
                    "a take is written as an animation, and `output.animations` is false".into(),
                ));
            }
            if let Some(r) = t.timecode_rate
                && !(r.is_finite() && r >= 1.0)
            {
                return Err(self.key_err(
                    format!("{key}.timecode_rate"),
                    format!("{r} must be a number of frames per second, at least 1"),
                ));
            }
            let names: Vec<String> = match &t.characters {
                None => characters.iter().map(|c| c.name.clone()).collect(),
                Some(list) => {
                    for (j, n) in list.iter().enumerate() {
                        if !characters.iter().any(|c| &c.name == n) {
                            return Err(self.key_err(
                                format!("{key}.characters[{j}]"),
                                format!("no character named `{n}`"),
                            ));
                        }
                    }
                    characters
                        .iter()
                        .filter(|c| list.contains(&c.name))
                        .map(|c| c.name.clone())
                        .collect()
                }
            };
            // Animation names are unique per character.
            for ch in characters.iter().filter(|c| names.contains(&c.name)) {
                if let Some(&ci) = ch.clips.iter().find(|&&ci| clips[ci].name == t.name) {
                    return Err(self.key_err(
                        format!("{key}.name"),
                        format!(
                            "take name `{}` is also the clip {} baked onto `{}`",
                            t.name, clips[ci].key, ch.name
                        ),
                    ));
                }
            }
            let file = self.existing(format!("{key}.file"), &t.file)?;
            takes.push(TakePlan {
                name: t.name.clone(),
                file,
                options: TakeOptions {
                    timecode_rate: t.timecode_rate,
                },
                head_motion: t.head_motion,
                characters: names,
                key,
            });
        }
        Ok(takes)
    }
}

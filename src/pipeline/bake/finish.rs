//! From a solved character to its document: targets and tracks per output mode, the
//! scatter onto every primitive, and the glTF built in memory.

use std::time::Instant;

use rayon::prelude::*;

use crate::core::error::{Error, Result};
use crate::core::geom::{self, V3};
use crate::export;
use crate::io::mesh::{self, gltf_load};
use crate::morph::compact;
use crate::morph::deltas::Deltas;
use crate::morph::scatter::{Scatter, SurfaceNormals, Written};
use crate::morph::{self, MorphTarget, WeightTrack};
use crate::pipeline::progress::{Progress, Stage};
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
use crate::pipeline::recipe::{ApexSpec, Format, TargetsMode};
use crate::pipeline::report::CharacterReport;
use crate::pipeline::report::{
    BasisReport, CompressionReport, QuantizationReport, TexcoordsReport,
};
use crate::retarget;
use crate::retarget::head;
use crate::solve::Deformer;
use crate::solve::basis::{FRAMES_PER_CHUNK, ResponseBasis};
use crate::solve::jaw_bulge::JawBulge;

use super::dense;
use super::eyes;
use super::prepare::{PreparedClip, Target};
use super::read::display;
use super::solver::{Response, Solver, refine};
use super::takes::{self, LoadedTake};
use super::{BakedCharacter, Solved, SolvedTarget};

/// The targets, tracks and each target's marker displacements (for the rigid parts) that
/// one output mode forms from the prepared clips.
struct Formed {
    targets: Vec<MorphTarget>,
    target_disp: Vec<Vec<V3>>,
    tracks: Vec<WeightTrack>,
    /// `targets: frames`: per target, per part, its deltas as written ([`Written`]); the
    /// targets' displacements are then empty. Empty otherwise.
    written: Vec<Vec<Option<Written>>>,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn finish(
    plan: &Plan,
    ch: &CharacterPlan,
    target: Target,
    solver: Solver,
    clips: &mut [PreparedClip],
    takes: &[LoadedTake],
    progress: &dyn Progress,
    keep: bool,
) -> Result<BakedCharacter> {
    let Target {
        asset,
        features,
        mut report,
        ..
    } = target;
    report.factor_s = solver.factor_s;
    report.basis_s = solver.basis_s;
    report.solver = solver.stats;
    report.warnings.extend(solver.warnings);
    report.jaw_bulge_vertices = solver.bulge.as_ref().map(|b| b.vertices);
    report.lip_pull_vertices = solver.lip_pulled;
    let (basis, refiner, bulge) = match solver.response {
        Response::Basis(b) => (b, solver.refiner, solver.bulge),
        Response::PerShape(ps) => {
            progress.advance(1);
            let ts = Instant::now();
            let frames: usize = clips.iter().map(|c| c.disp.len()).sum();
            progress.start(&ch.name, Stage::Solve, frames as u64);
            let formed = per_shape(plan, ch, &ps, &asset.mesh.positions, &features, clips)?;
            report.max_constraint_residual_mm = clips
                .iter()
                .map(|c| c.report.max_constraint_residual_mm)
                .fold(0.0, f64::max);
            report.warnings.extend(dense::disagreement(clips));
            progress.advance(frames as u64);
            report.solve_s = ts.elapsed().as_secs_f64();
            check_targets(ch, &formed.targets)?;
            return document(
                plan, ch, asset, &features, formed, clips, takes, report, progress, keep,
            );
        }
    };
    progress.advance(1);
    let gram = basis.gram();

    // Targets and animations.
    let ts = Instant::now();
    let frames: usize = clips.iter().map(|c| c.disp.len()).sum();
    progress.start(&ch.name, Stage::Solve, frames as u64);
    place_apexes(plan, &basis, &features, clips, &mut report)?;
    let shape = Shapes {
        basis: &basis,
        refiner: refiner.as_ref(),
        bulge: bulge.as_ref(),
        rotations: plan.solve.rotations,
    };
    let formed = match plan.output.targets {
        TargetsMode::Keyshapes => keyshapes(
            plan,
            &shape,
            &gram,
            clips,
            asset.mesh.vertex_count(),
            progress,
        ),
        TargetsMode::Frames if keep => frames_as_targets(plan, &shape, clips, progress),
        TargetsMode::Frames => frames_written(plan, ch, &shape, clips, &asset, progress)?,
        TargetsMode::Basis => {
            let (targets, tracks, basis_report, target_disp) =
                bake_basis(plan, &basis, clips).map_err(|m| Error::solve(&ch.name, m))?;
            report.basis = Some(basis_report);
            Formed {
                targets,
                target_disp,
                tracks,
                written: Vec::new(),
            }
        }
    };
    report.solve_s = ts.elapsed().as_secs_f64();
    check_targets(ch, &formed.targets)?;
    document(
        plan, ch, asset, &features, formed, clips, takes, report, progress, keep,
    )
}

/// Each clip's apex (found, or the recipe's frame) and its largest constraint residual:
/// how far the solved feature points land from their goals, through `S B`.
fn place_apexes(
    plan: &Plan,
    basis: &ResponseBasis,
    features: &[retarget::FeaturePoint],
    clips: &mut [PreparedClip],
    report: &mut CharacterReport,
) -> Result<()> {
    // S B: the response at the constraints themselves, for residuals.
    let m = features.len();
    let sb: Vec<f64> = (0..m * m)
        .map(|kj| {
            let (k, j) = (kj / m, kj % m);
            features[k]
                .stencil
                .iter()
                .map(|&(v, b)| b * basis.get(v as usize, j))
                .sum()
        })
        .collect();
    let residual = |d: &[V3]| -> f64 {
        (0..m)
            .map(|k| {
                let mut r = [-d[k][0], -d[k][1], -d[k][2]];
                for j in 0..m {
                    for c in 0..3 {
                        r[c] += sb[k * m + j] * d[j][c];
                    }
                }
                geom::norm(r)
            })
            .fold(0.0, f64::max)
    };
    for clip in clips.iter_mut() {
        clip.apex = apex_index(plan, clip)?;
        clip.report.apex_frame = clip.rows[clip.apex];
        clip.report.max_constraint_residual_mm = clip
            .disp
            .par_iter()
            .map(|d| residual(d))
            .reduce(|| 0.0, f64::max)
            * 1e3;
        report.max_constraint_residual_mm = report
            .max_constraint_residual_mm
            .max(clip.report.max_constraint_residual_mm);
    }
    Ok(())
}

/// The targets of a character with correspondence points: each clip's apex solved on its
/// own (no animation: its clips are a template's shapes).
fn per_shape(
    plan: &Plan,
    ch: &CharacterPlan,
    solver: &crate::solve::deform::PerShape,
    positions: &[V3],
    features: &[retarget::FeaturePoint],
    clips: &mut [PreparedClip],
) -> Result<Formed> {
    for clip in clips.iter_mut() {
        clip.apex = apex_index(plan, clip)?;
        clip.report.apex_frame = clip.rows[clip.apex];
    }
    let shapes = dense::shapes(ch, solver, positions, features, clips)?;
    Ok(Formed {
        targets: clips
            .iter()
            .zip(shapes)
            .map(|(c, u)| MorphTarget {
                name: c.report.name.clone(),
                displacement: Deltas::Dense(u),
            })
            .collect(),
        target_disp: clips.iter().map(|c| c.disp[c.apex].clone()).collect(),
        tracks: Vec::new(),
        written: Vec::new(),
    })
}

/// Where in `clip` its apex is: the recipe's frame, or the frame of largest marker motion.
fn apex_index(plan: &Plan, clip: &PreparedClip) -> Result<usize> {
    match plan.clips[clip.index].apex {
        ApexSpec::Auto => Ok(morph::apex_frame(&clip.disp)),
        ApexSpec::Frame(f) => {
            clip.rows
                .iter()
                .position(|&r| r == f)
                .ok_or_else(|| Error::RecipeKey {
                    path: plan.recipe_path.clone(),
                    key: format!("{}.apex", plan.clips[clip.index].key),
                    message: format!(
                        "apex frame {f} is outside the clip's frames (or was dropped)"
                    ),
                })
        }
    }
}

/// What turns marker displacements into shapes: `U = B d`, then the refinements.
struct Shapes<'a> {
    basis: &'a ResponseBasis,
    refiner: Option<&'a Deformer>,
    bulge: Option<&'a JawBulge>,
    rotations: usize,
}

impl Shapes<'_> {
    fn of(&self, disp: &[Vec<V3>]) -> Vec<Vec<V3>> {
        refine(
            self.basis.apply_frames(disp),
            disp,
            self.refiner,
            self.bulge,
            self.rotations,
        )
    }
}

/// `targets: keyshapes`: one target per clip at its apex, and each clip's weights fitted
/// through the Gram matrix, keys reduced within `output.key_tolerance`.
fn keyshapes(
    plan: &Plan,
    shape: &Shapes,
    gram: &[f64],
    clips: &mut [PreparedClip],
    vertex_count: usize,
    progress: &dyn Progress,
) -> Formed {
    let keys: Vec<Vec<V3>> = clips.iter().map(|c| c.disp[c.apex].clone()).collect();
    let targets: Vec<MorphTarget> = clips
        .iter()
        .zip(shape.of(&keys))
        .map(|(c, u)| MorphTarget {
            name: c.report.name.clone(),
            displacement: Deltas::Dense(u),
        })
        .collect();
    let mut tracks = Vec::new();
    if plan.output.animations {
        // A template's shape is a target, not a performance: it has no animation.
        let animated = |c: &PreparedClip| plan.clips[c.index].template.is_none();
        // Clips are independent (each fit runs sequentially over its own frames,
        // warm-started): in parallel, in clip order, the same bytes.
        let fitted: Vec<(Vec<f64>, Vec<f64>)> = clips
            .par_iter()
            .filter(|c| animated(c))
            .map(|c| morph::fit_weights(gram, &keys, &c.disp, vertex_count))
            .collect();
        let still: usize = clips
            .iter()
            .filter(|c| !animated(c))
            .map(|c| c.disp.len())
            .sum();
        progress.advance(still as u64);
        for (c, (w, rms)) in clips.iter_mut().filter(|c| animated(c)).zip(fitted) {
            c.report.fit_rms_mm_max = Some(rms.iter().copied().fold(0.0, f64::max) * 1e3);
            let scale: Vec<f64> = targets
                .iter()
                .map(|t| {
                    t.displacement
                        .stored()
                        .iter()
                        .map(|&u| geom::norm(u))
                        .fold(0.0, f64::max)
                })
                .collect();
            let w32: Vec<f32> = w.iter().map(|&x| x as f32).collect();
            let (times, weights) = morph::reduce_keys(
                &morph::row_times(&c.rows, c.first, c.rate),
                &w32,
                &scale,
                plan.output.key_tolerance,
            );
            c.report.keys = times.len();
            tracks.push(WeightTrack {
                name: c.report.name.clone(),
                times,
                weights,
            });
            progress.advance(c.disp.len() as u64);
        }
    }
    Formed {
        targets,
        target_disp: keys,
        tracks,
        written: Vec::new(),
    }
}

/// `targets: frames`: one target per frame, each clip's track stepping through its own,
/// every frame held in f64 (for a caller that keeps the solved targets; the bake writes
/// them as solved, [`frames_written`]).
fn frames_as_targets(
    plan: &Plan,
    shape: &Shapes,
    clips: &mut [PreparedClip],
    progress: &dyn Progress,
) -> Formed {
    let total: usize = clips.iter().map(|c| c.disp.len()).sum();
    let mut formed = Formed {
        targets: Vec::new(),
        target_disp: Vec::new(),
        tracks: Vec::new(),
        written: Vec::new(),
    };
    let mut offset = 0;
    for c in clips.iter_mut() {
        let shapes = shape.of(&c.disp);
        formed.target_disp.extend(c.disp.iter().cloned());
        for (f, u) in shapes.into_iter().enumerate() {
            formed.targets.push(MorphTarget {
                name: frame_name(c, f),
                displacement: Deltas::Dense(u),
            });
        }
        frame_track(plan, c, offset, total, &mut formed.tracks);
        offset += c.disp.len();
        progress.advance(c.disp.len() as u64);
    }
    formed
}

/// Frame `f` of clip `c`'s target name.
fn frame_name(c: &PreparedClip, f: usize) -> String {
    format!("{}_{:04}", c.report.name, c.rows[f])
}

/// Clip `c`'s track in `targets: frames` (its frames are targets `offset..` of `total`):
/// one key a frame, its own target at 1.
fn frame_track(
    plan: &Plan,
    c: &mut PreparedClip,
    offset: usize,
    total: usize,
    tracks: &mut Vec<WeightTrack>,
) {
    if plan.output.animations {
        let n = c.disp.len();
        c.report.keys = n;
        let mut w = vec![0.0f32; n * total];
        for f in 0..n {
            w[f * total + offset + f] = 1.0;
        }
        tracks.push(WeightTrack {
            name: c.report.name.clone(),
            times: morph::row_times(&c.rows, c.first, c.rate),
            weights: w,
        });
    }
}

/// Frames solved at a time in [`frames_written`]: about `FRAME_BATCH_VALUES` vertex
/// displacements (96 MiB of f64), in whole chunks of the basis product (so that its
/// chunks are those of one product of the clip), at least one chunk.
fn frame_batch(vertices: usize) -> usize {
    const FRAME_BATCH_VALUES: usize = 1 << 22;
    (FRAME_BATCH_VALUES / vertices.max(1) / FRAMES_PER_CHUNK).max(1) * FRAMES_PER_CHUNK
}

/// [`frames_as_targets`], each batch of frames turned into every part's deltas as written
/// right when solved (the NORMAL and TANGENT deltas formed from the f64 frame, as export
/// would) and the f64 frames dropped: the bake holds its frames as the file will, not
/// every welded vertex of every frame in f64. The same bytes: export takes the written
/// deltas instead of forming them.
fn frames_written(
    plan: &Plan,
    ch: &CharacterPlan,
    shape: &Shapes,
    clips: &mut [PreparedClip],
    asset: &gltf_load::TargetAsset,
    progress: &dyn Progress,
) -> Result<Formed> {
    let surface = Surface::of(plan, asset);
    let total: usize = clips.iter().map(|c| c.disp.len()).sum();
    let mut formed = Formed {
        targets: Vec::new(),
        target_disp: Vec::new(),
        tracks: Vec::new(),
        written: Vec::with_capacity(total),
    };
    let batch = frame_batch(shape.basis.vertices());
    let mut offset = 0;
    for c in clips.iter_mut() {
        for (b, disp) in c.disp.chunks(batch).enumerate() {
            let solved: Vec<Deltas> = shape.of(disp).into_iter().map(Deltas::Dense).collect();
            let named: Vec<MorphTarget> = (0..disp.len())
                .map(|f| MorphTarget {
                    name: frame_name(c, b * batch + f),
                    displacement: Deltas::Dense(Vec::new()),
                })
                .collect();
            // The first non-finite frame stops the bake, as `check_targets` would after
            // the solve.
            for (t, u) in named.iter().zip(&solved) {
                check_target(ch, &t.name, u)?;
            }
            let s = Scatter::deformed(
                asset,
                &solved,
                surface.normals(&asset.mesh),
                zero_below(plan),
            );
            let written: Vec<Vec<Option<Written>>> = (0..disp.len())
                .into_par_iter()
                .map(|t| s.written(t))
                .collect();
            formed.written.extend(written);
            formed.targets.extend(named);
            progress.advance(disp.len() as u64);
        }
        formed.target_disp.extend(c.disp.iter().cloned());
        frame_track(plan, c, offset, total, &mut formed.tracks);
        offset += c.disp.len();
    }
    Ok(formed)
}

/// Never a NaN in a file: the solve is finite by construction, and this says so.
fn check_targets(ch: &CharacterPlan, targets: &[MorphTarget]) -> Result<()> {
    targets
        .iter()
        .try_for_each(|t| check_target(ch, &t.name, &t.displacement))
}

/// [`check_targets`] of one target.
fn check_target(ch: &CharacterPlan, name: &str, d: &Deltas) -> Result<()> {
    if d.stored().iter().flatten().all(|x| x.is_finite()) {
        return Ok(());
    }
    Err(Error::solve(
        &ch.name,
        format!("target `{name}` has a non-finite displacement (please report this with the mesh)"),
    ))
}

/// The welded deform surface whose NORMAL deltas are written (none when the output has
/// no normals): its incidence and rest vertex normals.
struct Surface(Option<(mesh::normals::Incidence, Vec<V3>)>);

impl Surface {
    fn of(plan: &Plan, asset: &gltf_load::TargetAsset) -> Self {
        let mesh = &asset.mesh;
        Surface((asset.has_normals() && plan.output.normals).then(|| {
            (
                mesh::normals::Incidence::new(mesh.vertex_count(), &mesh.triangles),
                mesh::vertex_normals(&mesh.positions, &mesh.triangles),
            )
        }))
    }

    fn normals<'a>(&'a self, mesh: &'a mesh::TargetMesh) -> Option<SurfaceNormals<'a>> {
        self.0.as_ref().map(|(incidence, rest)| SurfaceNormals {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            incidence,
            rest,
        })
    }
}

/// Deltas shorter than this are written as zero (the compact basis zeroes small deltas
/// itself, within its error budget).
fn zero_below(plan: &Plan) -> f64 {
    if plan.output.targets == TargetsMode::Basis {
        0.0
    } else {
        plan.output.zero_below
    }
}

/// What engines may not play: more than 8 morphed attributes active at once, or more than
/// 256 targets on a mesh.
fn attribute_warnings(targets: usize, attributes: usize) -> Vec<String> {
    let mut warnings = Vec::new();
    if targets * attributes > 8 {
        warnings.push(format!(
            "{} targets x {} = {} morphed attributes; the glTF spec only guarantees 8 active at once (three.js and Blender blend all of them)",
            targets,
            crate::core::text::count(attributes, "attribute"),
            targets * attributes
        ));
    }
    if targets > 256 {
        warnings.push(format!("{} morph targets: some engines cap a mesh at 256 (WebGL 2 guarantees 256 texture layers)", targets));
    }
    warnings
}

/// The document: the targets scattered onto every primitive (NORMAL deltas from the
/// deformed surface, target by target as written), the tracks and head motion, built
/// into glTF in memory; the report completed.
#[allow(clippy::too_many_arguments)]
fn document(
    plan: &Plan,
    ch: &CharacterPlan,
    asset: gltf_load::TargetAsset,
    features: &[retarget::FeaturePoint],
    formed: Formed,
    clips: &[PreparedClip],
    takes: &[LoadedTake],
    mut report: CharacterReport,
    progress: &dyn Progress,
    keep: bool,
) -> Result<BakedCharacter> {
    let Formed {
        mut targets,
        target_disp,
        mut tracks,
        written,
    } = formed;
    let mesh = &asset.mesh;
    // POSITION, NORMAL, TANGENT (written where the primitive has NORMAL and TANGENT).
    let with_normals = asset.has_normals() && plan.output.normals;
    let attributes =
        1 + usize::from(with_normals) + usize::from(with_normals && asset.has_tangents());
    report
        .warnings
        .extend(attribute_warnings(targets.len(), attributes));

    // NORMAL deltas from the deformed surface, formed target by target as written.
    let te = Instant::now();
    let surface = Surface::of(plan, &asset);
    progress.start(&ch.name, Stage::Build, targets.len() as u64);
    let head_motion: Vec<head::HeadTrack> = if plan.output.head_motion {
        clips
            .iter()
            .map(|c| head::HeadTrack {
                times: morph::row_times(&c.rows, c.first, c.rate),
                poses: c.head.clone(),
            })
            .collect()
    } else {
        Vec::new()
    };
    let names: Vec<String> = targets.iter().map(|t| t.name.clone()).collect();
    let mut head_motion = head_motion;
    let mut node_motion = Vec::new();
    let mut node_held = Vec::new();
    let mut eye_nodes = [None, None];
    let mut turns = Vec::new();
    // Resolved whenever named, so that a wrong name is an error as in `check`.
    if !takes.is_empty() || ch.eyes.iter().any(Option::is_some) {
        eye_nodes = eyes::resolve(plan, ch, &asset)?;
        let (t, warnings) = eyes::turns(&asset, &mut eye_nodes, &names, ch.eye_look);
        turns = t;
        report.warnings.extend(warnings);
        report.eye_look_targets = eye_nodes.iter().flatten().map(|e| e.looks.len()).sum();
    }
    if !takes.is_empty() {
        // Head and eye motion beside each animation, empty where a clip or take has none.
        let none = head::HeadTrack {
            times: Vec::new(),
            poses: Vec::new(),
        };
        head_motion.resize(tracks.len(), none);
        node_motion = vec![Vec::new(); tracks.len()];
        node_held = vec![Vec::new(); tracks.len()];
        for t in takes {
            let played = takes::play(t.plan, &t.take, &ch.name, &names, &eye_nodes)?;
            tracks.push(played.track);
            head_motion.push(played.head);
            node_motion.push(played.eyes);
            node_held.push(played.held);
            report.takes.push(played.report);
            report.warnings.extend(played.warning);
        }
    }
    let displacements: Vec<Deltas> = std::mem::take(&mut targets)
        .into_iter()
        .map(|t| t.displacement)
        .collect();
    let scatter = Scatter::new(
        &asset,
        features,
        &target_disp,
        &displacements,
        surface.normals(mesh),
        zero_below(plan),
    )
    .map_err(|m| Error::solve(&ch.name, m))?
    .with_written(&written)
    .with_turns(turns);
    for r in &scatter.rigid {
        let worst = r.marker_rms.iter().copied().fold(0.0, f64::max) * 1e3;
        if let Some(pr) = report
            .parts
            .iter_mut()
            .find(|p| p.part == asset.parts[r.part].label)
        {
            pr.marker_rms_mm_max = Some(worst);
        }
    }
    let deltas = |p: usize, t: usize| {
        let d = scatter.part_target(p, t);
        if p == 0 {
            progress.advance(1);
        }
        d
    };
    let encoded = |p: usize, t: usize| {
        let e = scatter.part_encoded(p, t);
        if p == 0 && e.is_some() {
            progress.advance(1);
        }
        e
    };
    let positions = |p: usize, t: usize| scatter.part_positions(p, t);
    let meshopt = plan.output.compress == export::Compress::Meshopt;
    let bake = export::Bake {
        names: &names,
        deltas: &deltas,
        encoded: &encoded,
        positions: &positions,
        animations: &tracks,
        head_motion: if tracks.is_empty() { &[] } else { &head_motion },
        node_motion: &node_motion,
        node_held: &node_held,
        quantize: plan.output.quantize || meshopt,
        texcoords: plan.output.texcoords,
        grid_tolerance: meshopt.then_some(plan.output.compress_tolerance),
    };
    let unsampled = export::texcoords::unsampled_count(&asset.json);
    report.texcoords = (unsampled > 0).then(|| TexcoordsReport {
        unsampled,
        left_out: plan.output.texcoords == export::Texcoords::Used,
    });
    let mut document = export::build(&asset, &bake).map_err(|message| Error::Mesh {
        path: ch.mesh_path.clone(),
        line: None,
        message,
    })?;
    if meshopt {
        let (compressed, z) = export::meshopt::compress(
            &document,
            plan.output.compress_tolerance,
            plan.output.vertex_order,
        )
        .map_err(|message| Error::RecipeKey {
            path: plan.recipe_path.clone(),
            key: "output.compress".into(),
            message: format!("{}: {message}", ch.name),
        })?;
        document = compressed;
        report.compression = Some(CompressionReport {
            method: "meshopt".into(),
            bytes_before: z.bytes_before,
            bytes_after: z.bytes_after,
            rest_bound_mm: z.rest_bound_m * 1e3,
            rest_max_error_mm: z.rest_max_error_m * 1e3,
            max_normal_error: z.max_normal_error,
            max_normal_delta_error: z.max_normal_delta_error
                + document
                    .quantization
                    .as_ref()
                    .map_or(0.0, |q| q.max_normal_error),
            clamped_normal_components: z.clamped_normal_components,
            max_texcoord_error: z.max_texcoord_error,
            max_weight_error: z.max_weight_error,
            weight_bound_mm: z.weight_bound_m * 1e3,
            reordered_primitives: z.reordered_primitives,
            note: export::meshopt::LOADERS.into(),
        });
        if z.clamped_normal_components > 0 {
            report.warnings.push(format!(
                "output.compress: {} NORMAL/TANGENT delta components beyond ±1 (normals turned by more than 90°) were clamped to ±1 (largest normal-delta error {:.3})",
                z.clamped_normal_components, z.max_normal_delta_error
            ));
        }
    }
    report.export_s = te.elapsed().as_secs_f64();
    let ext = match plan.output.format {
        Format::Glb => "glb",
        Format::Gltf => "gltf",
    };
    let path = plan.output.dir.join(format!("{}.{ext}", ch.name));
    report.output = display(&path);
    report.output_bytes = document.bin.len();
    report.quantization = document.quantization.as_ref().map(|q| QuantizationReport {
        step_mm: q.step_m * 1e3,
        bound_mm: q.bound_m * 1e3,
        max_error_mm: q.max_error_m * 1e3,
        max_normal_error: q.max_normal_error,
        quantized_accessors: q.quantized_accessors,
        float_accessors: q.float_accessors,
    });
    report.targets = names.len();
    report.clips = clips.iter().map(|c| c.report.clone()).collect();
    let markers: Vec<(String, V3)> = retarget::named_positions(features)
        .into_iter()
        .map(|(n, p)| (n, asset.solve_to_scene.apply(p)))
        .collect();
    // Moved, not copied, and only when the caller asked for it (a compact basis's sparse
    // targets would be made dense here).
    let solved = keep.then(|| Solved {
        markers: retarget::named_positions(features),
        targets: names
            .iter()
            .zip(target_disp)
            .zip(displacements)
            .map(|((name, markers), displacement)| SolvedTarget {
                name: name.clone(),
                markers,
                displacement: displacement.into_dense(),
            })
            .collect(),
        to_scene: asset.solve_to_scene,
        mesh: asset.mesh,
    });
    report.target_names = names;
    Ok(BakedCharacter {
        path,
        document,
        report,
        solved,
        markers,
    })
}

/// What `targets: basis` adds: targets, one track per clip, the report, and each target's
/// marker displacements (for rigid parts).
pub(super) type BasisBake = (
    Vec<MorphTarget>,
    Vec<WeightTrack>,
    BasisReport,
    Vec<Vec<V3>>,
);

/// `targets: basis`: the compact basis of every frame of every clip, one weights track per
/// clip (keys reduced within what the tolerance leaves each frame), and the achieved
/// error measured on what the file plays.
pub(super) fn bake_basis(
    plan: &Plan,
    basis: &ResponseBasis,
    clips: &mut [PreparedClip],
) -> std::result::Result<BasisBake, compact::BasisError> {
    let out = &plan.output;
    let frames: Vec<&[V3]> = clips
        .iter()
        .flat_map(|c| c.disp.iter().map(Vec::as_slice))
        .collect();
    let opts = compact::BasisOptions {
        tolerance: out.basis_tolerance,
        zero_below: out.zero_below,
    };
    let (mut cb, analysis) = compact::choose(basis, &frames, opts)?;
    let names = compact::target_names(&cb);
    let nt = names.len();
    let targets: Vec<MorphTarget> = names
        .iter()
        .zip(std::mem::take(&mut cb.targets))
        .map(|(n, u)| MorphTarget {
            name: n.clone(),
            displacement: u,
        })
        .collect();

    // Per clip: the keys as written, and where each frame's key sits in time.
    let mut tracks = Vec::new();
    let mut keyed: Vec<(Vec<f32>, Vec<f32>, Vec<f32>)> = Vec::new(); // (key times, key weights, frame times)
    let mut first = 0;
    let mut key_counts = Vec::new();
    for c in clips.iter() {
        let n = c.disp.len();
        let w32: Vec<f32> = cb.weights[first * nt..(first + n) * nt]
            .iter()
            .map(|&x| x as f32)
            .collect();
        let times = morph::row_times(&c.rows, c.first, c.rate);
        let (kt, kw) = if out.animations && nt > 0 {
            let tol: Vec<f64> = (0..n)
                .map(|f| {
                    out.key_tolerance
                        .min(out.basis_tolerance - cb.bounds[first + f])
                })
                .collect();
            morph::reduce_keys_within(&times, &w32, &cb.target_max, &tol)
        } else {
            (times.clone(), w32)
        };
        if out.animations && nt > 0 {
            key_counts.push(kt.len());
            tracks.push(WeightTrack {
                name: c.report.name.clone(),
                times: kt.clone(),
                weights: kw.clone(),
            });
        }
        keyed.push((kt, kw, times));
        first += n;
    }
    let mut owner = Vec::with_capacity(frames.len()); // (clip, frame in clip)
    for (ci, c) in clips.iter().enumerate() {
        owner.extend((0..c.disp.len()).map(|f| (ci, f)));
    }
    let played = |f: usize| -> Vec<f64> {
        let (ci, lf) = owner[f];
        let (kt, kw, times) = &keyed[ci];
        morph::play(kt, kw, nt, times[lf])
    };
    // What the played weights (f32, keys reduced) change, per frame, at most.
    let key_bound: Vec<f64> = (0..frames.len())
        .map(|f| {
            let p = played(f);
            let exact = &cb.weights[f * nt..(f + 1) * nt];
            (0..nt)
                .map(|t| (p[t] - exact[t]).abs() * cb.target_max[t])
                .sum::<f64>()
        })
        .collect();
    let bound = (0..frames.len())
        .map(|f| cb.bounds[f] + key_bound[f])
        .fold(0.0, f64::max);
    let measured = compact::max_error(basis, &analysis, &cb, &frames, &played, &key_bound);
    let achieved = measured.max + cb.storage_bound;
    if achieved > out.basis_tolerance {
        return Err(compact::BasisError::Missed {
            achieved_mm: achieved * 1e3,
            tolerance_mm: out.basis_tolerance * 1e3,
        });
    }
    let nframes = frames.len();
    drop(frames);
    for (c, k) in clips.iter_mut().zip(key_counts) {
        c.report.keys = k;
    }
    let report = BasisReport {
        tolerance_mm: out.basis_tolerance * 1e3,
        components: cb.components,
        offset_target: cb.offset,
        frames: nframes,
        energy_kept: cb.energy_kept,
        leverage: cb.leverage,
        max_l2_residual_mm: cb.max_l2_residual * 1e3,
        bound_mm: bound * 1e3,
        max_error_mm: achieved * 1e3,
        storage_bound_mm: cb.storage_bound * 1e3,
        dense_frames: measured.dense_frames,
        evaluated_share: measured.pairs as f64 / (nframes as f64 * basis.vertices() as f64),
    };
    Ok((targets, tracks, report, cb.patterns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_batches_are_whole_chunks_of_the_product() {
        for n in [0, 1, 8_000, 50_000, 200_000, 10_000_000] {
            let b = frame_batch(n);
            assert!(
                b >= FRAMES_PER_CHUNK && b.is_multiple_of(FRAMES_PER_CHUNK),
                "{n}: {b}"
            );
            assert!(b == FRAMES_PER_CHUNK || b * n <= 1 << 22, "{n}: {b}");
        }
    }
}

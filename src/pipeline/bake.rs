//! The bake: plan → (load, clean, map, solve, build) per character → files.
//!
//! Reading happens first and writing last: every character's document is built in memory
//! before any file is written, so a failing character leaves every output as it was.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::clean::{self, CleanOptions};
use crate::core::error::{Error, Result};
use crate::export::{self, write};
use crate::morph::compact;
use crate::solve::basis::ResponseBasis;
use rayon::prelude::*;

use crate::core::geom::{self, V3};
use crate::io::mesh::{self, gltf_load};
use crate::io::mocap::{self, MarkerClip};
use crate::morph::deltas::Deltas;
use crate::morph::scatter::{Scatter, SurfaceNormals};
use crate::morph::{self, MorphTarget, WeightTrack};
use crate::pipeline::manifest;
use crate::pipeline::progress::{Progress, Silent, Stage};
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
use crate::pipeline::recipe::{
    ApexSpec, Format, MarkerSpace, MarkerSpec, MeshUnits, Method, Normalize, TargetsMode,
};
use crate::pipeline::report::{
    BakeReport, BasisReport, CharacterReport, ClipReport, CombinedReport, PartReport,
    QuantizationReport,
};
use crate::retarget::head;
use crate::retarget::normalize;
use crate::retarget::{self, AlignReport};
use crate::solve::Deformer;
use crate::solve::deform::{self, LaplacianSetup};
use crate::solve::jaw_bulge::JawBulge;
use crate::solve::rbf;

/// A baked character, ready to write.
pub struct BakedCharacter {
    pub path: PathBuf,
    pub document: export::Document,
    pub report: CharacterReport,
    /// The solved targets before they were scattered into the document: only from
    /// [`solve_in_memory`] (pictures such as `facebake eval`'s capture sheet).
    pub solved: Option<Solved>,
}

/// What the solve produced for one character, in solve space (the welded deform mesh,
/// OBJ coordinates scaled to metres as loaded): the fields the document's morph targets
/// are scattered from (before `zero_below` and f32).
#[derive(Debug, Clone)]
pub struct Solved {
    pub mesh: crate::io::mesh::TargetMesh,
    /// Solve space → scene (the node transforms of the deformed primitive).
    pub to_scene: crate::io::mesh::transform::Affine,
    /// Feature points: each mapped marker on the rest mesh.
    pub markers: Vec<(String, V3)>,
    /// One per morph target, in the document's order.
    pub targets: Vec<SolvedTarget>,
}

#[derive(Debug, Clone)]
pub struct SolvedTarget {
    pub name: String,
    /// What the markers asked for: each feature point's displacement (as `markers`).
    pub markers: Vec<V3>,
    /// The solved displacement of every welded vertex.
    pub displacement: Vec<V3>,
}

/// How to run a bake (beyond the plan).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BakeOptions {
    /// Bake even characters whose lock says they are up to date.
    pub force: bool,
    /// `(k, n)`: bake only characters `i` with `i % n == k - 1` (1-based `k`).
    pub shard: Option<(usize, usize)>,
}

/// The characters a shard owns, in recipe order.
pub fn shard_characters(plan: &Plan, shard: Option<(usize, usize)>) -> Vec<&CharacterPlan> {
    plan.characters
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|(k, n)| i % n == k - 1))
        .map(|(_, c)| c)
        .collect()
}

/// Runs the whole recipe and writes its outputs (and their locks).
pub fn bake(plan: &Plan) -> Result<BakeReport> {
    bake_with(
        plan,
        &BakeOptions {
            force: true,
            shard: None,
        },
    )
}

/// Bakes the characters of `opts.shard` whose lock is not up to date (all with
/// `opts.force`), writes their outputs and locks.
pub fn bake_with(plan: &Plan, opts: &BakeOptions) -> Result<BakeReport> {
    bake_with_progress(plan, opts, &Silent)
}

/// [`bake_with`], reporting each stage of each character to `progress`.
pub fn bake_with_progress(
    plan: &Plan,
    opts: &BakeOptions,
    progress: &dyn Progress,
) -> Result<BakeReport> {
    let t0 = Instant::now();
    let combined = plan.output.combined.as_deref();
    if combined.is_some() && opts.shard.is_some() {
        return Err(Error::Usage(
            "output.combined writes one file from every character, so a shard cannot bake a part of it; bake without --shard".into(),
        ));
    }
    let dir = &plan.output.dir;
    if dir.exists() && !dir.is_dir() {
        // Found now, not after every character is solved.
        return Err(Error::Usage(format!(
            "{}: the output folder is a file (--out, or the recipe's output.dir, names a folder)",
            dir.display()
        )));
    }
    let mine = shard_characters(plan, opts.shard);
    let mut report = BakeReport {
        facebake: env!("CARGO_PKG_VERSION").into(),
        recipe: plan.recipe_path.display().to_string(),
        threads: rayon::current_num_threads(),
        ..Default::default()
    };
    let mut stale = Vec::with_capacity(mine.len());
    for ch in &mine {
        stale.push(opts.force || manifest::check(plan, ch)?.is_some());
    }
    // One combined file is made from every character: one stale character bakes them all.
    let all = combined.is_some() && stale.contains(&true);
    let mut todo = Vec::new();
    for (ch, stale) in mine.iter().zip(stale) {
        if stale || all {
            todo.push(*ch);
        } else {
            report.characters.push(CharacterReport {
                name: ch.name.clone(),
                mesh: display(&ch.mesh_path),
                output: manifest::character_outputs(plan, ch)
                    .last()
                    .map(|p| display(p))
                    .unwrap_or_default(),
                status: "up to date".into(),
                ..Default::default()
            });
        }
    }
    // Inputs are hashed before they are read, the captures as they are parsed (below), and
    // again before anything is written.
    let before = todo
        .iter()
        .map(|ch| manifest::hash_inputs(plan, ch))
        .collect::<Result<Vec<_>>>()?;
    let (baked, read) = bake_characters(plan, &todo, progress, false)?;
    // The captures' hashes are of the bytes the bake parsed.
    let before = before
        .into_iter()
        .map(|b| b.with_read(&read))
        .collect::<Result<Vec<_>>>()?;
    if !todo.is_empty() {
        std::fs::create_dir_all(&plan.output.dir).map_err(|e| Error::Write {
            path: plan.output.dir.clone(),
            source: e,
        })?;
    }
    match combined {
        Some(stem) if !todo.is_empty() => {
            let t = Instant::now();
            let parts: Vec<(&str, &export::Document)> = todo
                .iter()
                .zip(&baked)
                .map(|(ch, b)| (ch.name.as_str(), &b.document))
                .collect();
            let doc =
                export::combine::combine(stem, &parts).map_err(|message| Error::RecipeKey {
                    path: plan.recipe_path.clone(),
                    key: "output.combined".into(),
                    message,
                })?;
            let outputs = manifest::output_files(plan, stem);
            let path = outputs.last().expect("a format writes a file");
            let files = write::document_files(path, &doc, plan.output.format);
            let locks: Vec<_> = todo.iter().copied().zip(&before).collect();
            commit(plan, stem, &files, &locks, progress)?;
            report.combined = Some(CombinedReport {
                output: display(path),
                output_bytes: files.iter().map(|(_, bytes)| bytes.len()).sum(),
                characters: todo.iter().map(|ch| ch.name.clone()).collect(),
                write_s: t.elapsed().as_secs_f64(),
            });
            for mut b in baked {
                b.report.output = display(path);
                b.report.status = "baked".into();
                report.characters.push(b.report);
            }
        }
        _ => {
            for ((mut b, ch), before) in baked.into_iter().zip(&todo).zip(&before) {
                let t = Instant::now();
                let files = write::document_files(&b.path, &b.document, plan.output.format);
                // What lands on disk (the .gltf and its .bin together), not only the buffer.
                b.report.output_bytes = files.iter().map(|(_, bytes)| bytes.len()).sum();
                commit(plan, &ch.name, &files, &[(ch, before)], progress)?;
                b.report.export_s += t.elapsed().as_secs_f64();
                b.report.status = "baked".into();
                report.characters.push(b.report);
            }
        }
    }
    // Recipe order, whichever were skipped.
    report
        .characters
        .sort_by_key(|c| plan.characters.iter().position(|p| p.name == c.name));
    report.total_s = t0.elapsed().as_secs_f64();
    report.peak_memory_mib = crate::core::memory::peak_memory_mib();
    Ok(report)
}

/// Writes the files of one output (`label`: a character, or the combined file) and the
/// locks of the characters it holds so that, whenever the process stops, every file is
/// either its old or its new complete self and a lock never vouches for a file that is
/// not on disk:
/// 1. every output and lock is written in full to a temporary file (a full disk or a
///    read-only folder fails here, with nothing replaced);
/// 2. the inputs are hashed again: one that changed since the bake read it stops here;
/// 3. the old locks are removed, the outputs are renamed into place, the new locks
///    written.
fn commit(
    plan: &Plan,
    label: &str,
    files: &[(PathBuf, write::FileBytes)],
    locks: &[(&CharacterPlan, &manifest::InputHashes)],
    progress: &dyn Progress,
) -> Result<()> {
    let total: usize = files.iter().map(|(_, bytes)| bytes.len()).sum();
    progress.start(label, Stage::Write, total as u64);
    // The locks' hashes of the outputs are taken on the other core while they are written.
    let (staged, hashes) = rayon::join(
        || {
            files
                .iter()
                .map(|(path, bytes)| {
                    write::remove_stale_temps(path);
                    let written = |n| progress.advance(n);
                    write::stage_with(path, bytes, &written).map_err(|e| Error::Write {
                        path: path.clone(),
                        source: e,
                    })
                })
                .collect::<Result<Vec<_>>>()
        },
        || {
            files
                .iter()
                .map(|(path, bytes)| {
                    (
                        path.as_path(),
                        crate::core::hash::hash_pieces(bytes.pieces()),
                    )
                })
                .collect::<Vec<_>>()
        },
    );
    let staged = staged?;
    let mut staged_locks = Vec::new();
    for (ch, before) in locks {
        let lock_path = manifest::lock_path(plan, ch);
        write::remove_stale_temps(&lock_path);
        let lock = manifest::lock_bytes(&manifest::lock_for(plan, before, &hashes));
        staged_locks.push(
            write::stage(&lock_path, &lock.into()).map_err(|e| Error::Write {
                path: lock_path.clone(),
                source: e,
            })?,
        );
    }
    for (ch, before) in locks {
        if let Some(path) = manifest::changed_since(before) {
            return Err(Error::InputChanged {
                path,
                character: ch.name.clone(),
            });
        }
    }
    for (ch, _) in locks {
        let lock_path = manifest::lock_path(plan, ch);
        match std::fs::remove_file(&lock_path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(Error::Write {
                    path: lock_path,
                    source: e,
                });
            }
            _ => {}
        }
    }
    for s in staged.into_iter().chain(staged_locks) {
        let path = s.path().to_path_buf();
        s.commit().map_err(|e| Error::Write { path, source: e })?;
    }
    Ok(())
}

/// Everything but writing: one document per character.
pub fn bake_in_memory(plan: &Plan) -> Result<Vec<BakedCharacter>> {
    let all: Vec<&CharacterPlan> = plan.characters.iter().collect();
    bake_characters(plan, &all, &Silent, false).map(|(baked, _)| baked)
}

/// [`bake_in_memory`], keeping each character's [`Solved`] targets beside its document.
pub fn solve_in_memory(plan: &Plan) -> Result<Vec<BakedCharacter>> {
    let all: Vec<&CharacterPlan> = plan.characters.iter().collect();
    bake_characters(plan, &all, &Silent, true).map(|(baked, _)| baked)
}

fn bake_characters(
    plan: &Plan,
    characters: &[&CharacterPlan],
    progress: &dyn Progress,
    keep: bool,
) -> Result<(Vec<BakedCharacter>, ReadHashes)> {
    let Some((&first, rest)) = characters.split_first() else {
        return Ok((Vec::new(), ReadHashes::new()));
    };
    let clips: Vec<usize> = characters
        .iter()
        .flat_map(|ch| ch.clips.iter().copied())
        .collect();
    // Reading the mocap files and cleaning a character's clips need no target, and the
    // factorization runs on one thread: they run while the target is loaded and its
    // system factored. Errors keep the order of one step after the other: the files',
    // then the target's, the clips', the solver's.
    progress.start(&first.name, Stage::Prepare, first.clips.len() as u64);
    let ((files, read, problems, cleaned), built) = beside(
        || {
            let (files, read, problems) = read_clip_files(plan, &clips);
            let cleaned = problems
                .is_empty()
                .then(|| clean_clips(plan, first, &files));
            (files, read, problems, cleaned)
        },
        || target_and_solver(plan, first),
    );
    let Some(cleaned) = cleaned else {
        return Err(Error::from_many(problems));
    };
    let mut baked = vec![bake_character(
        plan, first, &files, cleaned, built, progress, keep,
    )?];
    for &ch in rest {
        progress.start(&ch.name, Stage::Prepare, ch.clips.len() as u64);
        let (cleaned, built) = beside(
            || clean_clips(plan, ch, &files),
            || target_and_solver(plan, ch),
        );
        baked.push(bake_character(
            plan, ch, &files, cleaned, built, progress, keep,
        )?);
    }
    Ok((baked, read))
}

/// Runs `here` on this thread and `there` beside it, or, with a pool of one thread
/// (`--jobs 1`), one after the other.
///
/// From outside a rayon pool (the command line's main thread) `there` gets a thread of its
/// own, not `rayon::join`: from there, join runs both closures on pool threads, so the
/// clips' many small allocations land in those threads' malloc arenas, where the later
/// stages on this thread cannot reuse them once freed. That raised the peak of a
/// 100k-frame bake from 559 to 785 MiB (540 with a single arena). Inside a pool (a caller
/// that `install`ed one) `rayon::join` keeps `here` on this worker and `there` in that pool.
fn beside<H, T, RH, RT>(here: H, there: T) -> (RH, RT)
where
    H: FnOnce() -> RH + Send,
    T: FnOnce() -> RT + Send,
    RH: Send,
    RT: Send,
{
    if rayon::current_num_threads() < 2 {
        let h = here();
        return (h, there());
    }
    if rayon::current_thread_index().is_some() {
        return rayon::join(here, there);
    }
    std::thread::scope(|scope| {
        let there = scope.spawn(there);
        let h = here();
        let t = there
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (h, t)
    })
}

/// Mocap files read once per (path, read options).
type ClipFiles = BTreeMap<(PathBuf, String), MarkerClip>;

/// SHA-256 of the bytes of each mocap file, as its reader parsed them (the first read of a
/// file read with two sets of options; had it changed in between, the check before
/// anything is written stops the bake).
type ReadHashes = BTreeMap<PathBuf, String>;

/// Reads the mocap file of each clip once; the files that fail are returned as problems,
/// each once however many clips it holds.
fn read_clip_files(plan: &Plan, clips: &[usize]) -> (ClipFiles, ReadHashes, Vec<Error>) {
    let mut files = ClipFiles::new();
    let mut read = ReadHashes::new();
    let mut failed = BTreeSet::new();
    let mut problems = Vec::new();
    for &ci in clips {
        let c = &plan.clips[ci];
        let key = file_key(c);
        if files.contains_key(&key) || failed.contains(&key) {
            continue;
        }
        match mocap::load_with(&c.file, &c.load) {
            Ok(l) => {
                read.entry(c.file.clone()).or_insert(l.sha256);
                files.insert(key, l.clip);
            }
            Err(e) => {
                problems.push(e);
                failed.insert(key);
            }
        }
    }
    (files, read, problems)
}

fn file_key(c: &crate::pipeline::recipe::plan::ClipPlan) -> (PathBuf, String) {
    (c.file.clone(), format!("{:?}", c.load))
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

/// Checks a plan without solving: loads every mesh and clip, maps every marker, cleans
/// every clip. Returns a summary, or the first problem of each character joined.
pub fn check(plan: &Plan) -> Result<String> {
    let all: Vec<usize> = (0..plan.clips.len()).collect();
    let (clips_by_file, _, mut problems) = read_clip_files(plan, &all);
    let mut out = String::new();
    for ch in &plan.characters {
        if ch
            .clips
            .iter()
            .any(|&ci| !clips_by_file.contains_key(&file_key(&plan.clips[ci])))
        {
            continue; // its mocap file is already listed as a problem
        }
        match prepare(plan, ch, &clips_by_file) {
            Ok(p) => {
                out += &format!(
                    "{}: {} vertices ({} welded), {} markers mapped, {} clips ({} frames)\n",
                    ch.name,
                    p.report.vertices,
                    p.report.welded_vertices,
                    p.features.len(),
                    p.clips.len(),
                    p.clips.iter().map(|c| c.disp.len()).sum::<usize>()
                );
                for w in &p.report.warnings {
                    out += &format!("  warning: {w}\n");
                }
            }
            Err(Error::Many(all)) => problems.extend(all),
            Err(e) => problems.push(e),
        }
    }
    if !problems.is_empty() {
        return Err(Error::Many(problems));
    }
    out += "ok\n";
    Ok(out)
}

/// A clip cleaned and mapped into target space.
struct PreparedClip {
    index: usize,
    first: usize,
    /// File row of each frame (`drop` can leave holes).
    rows: Vec<usize>,
    /// Index of the apex in `disp`.
    apex: usize,
    rate: f64,
    /// Feature point displacements: #T × #M, target space.
    disp: Vec<Vec<V3>>,
    /// Head pose per frame, target mesh space (empty without stabilization).
    head: Vec<geom::Similarity>,
    report: ClipReport,
}

/// A character with its target loaded, markers mapped and clips prepared.
struct Prepared {
    features: Vec<retarget::FeaturePoint>,
    clips: Vec<PreparedClip>,
    report: CharacterReport,
}

/// The target, and its solver or why it could not be built.
type Built = Result<(Target, Result<Solver>)>;

fn target_and_solver(plan: &Plan, ch: &CharacterPlan) -> Built {
    let target = load_target(plan, ch)?;
    let solver = build_solver(plan, ch, &target);
    Ok((target, solver))
}

fn bake_character(
    plan: &Plan,
    ch: &CharacterPlan,
    files: &ClipFiles,
    cleaned: Vec<CleanedClip>,
    built: Built,
    progress: &dyn Progress,
    keep: bool,
) -> Result<BakedCharacter> {
    let (mut target, solver) = built?;
    let mut clips = place_clips(plan, ch, files, &mut target, cleaned)?;
    progress.advance(ch.clips.len() as u64);
    progress.start(&ch.name, Stage::Factor, 1);
    let solver = solver?;
    finish(plan, ch, target, solver, &mut clips, progress, keep)
}

/// A character's target, loaded, with its markers mapped.
struct Target {
    asset: gltf_load::TargetAsset,
    features: Vec<retarget::FeaturePoint>,
    /// The feature points in the scene (metres), where the capture is aligned.
    scene_points: Vec<V3>,
    /// Scene → solve space (the inverse of the asset's `solve_to_scene`).
    scene_to_solve: crate::io::mesh::transform::Affine,
    report: CharacterReport,
    /// Where in `report.warnings` the warning about the markers' span in the scene goes,
    /// if it is due: it is written once the clips are aligned (it suggests a unit from
    /// their scale).
    span_warning_at: usize,
}

/// How far a face's markers spread in the scene, bounding-box diagonal, metres (0.13 m on
/// the demo head, 0.22-0.23 m on ICT FaceKit and MediaPipe's canonical face). Outside it
/// the scene is not in metres (an OBJ in mm or cm read as metres, a glTF authored in cm
/// without a node scale), and every length given in mm means something else than it says.
const FACE_MARKER_SPAN_M: std::ops::RangeInclusive<f64> = 0.03..=1.0;

/// The warning for markers that span `span` metres in the scene, if no face is that size.
/// `obj`: the mesh is an OBJ, read at `units_to_m` metres per file unit. `scale`: the
/// median of the clips' alignment scales (scene metres per metre of the performer's face),
/// when a clip was aligned; it says which unit would make the target's face the
/// performer's size.
fn scene_size_warning(span: f64, obj: bool, units_to_m: f64, scale: Option<f64>) -> Option<String> {
    if span == 0.0 || FACE_MARKER_SPAN_M.contains(&span) {
        return None;
    }
    let scale = scale.filter(|s| s.is_finite() && *s > 0.0);
    let fix = if obj {
        match scale.map(|s| MeshUnits::fitting(units_to_m / s)) {
            Some(u @ MeshUnits::Named(_)) => format!(
                "set the mesh's `units` (`units: {u}` makes its face about the performer's size)"
            ),
            Some(u @ MeshUnits::PerUnit(_)) => format!(
                "set the mesh's `units` (`units: {u}`, metres per unit, makes its face the performer's size)"
            ),
            None => "set the mesh's `units`".into(),
        }
    } else {
        let size = scale.map_or(String::new(), |s| {
            format!(
                " (its face is {}× the performer's)",
                crate::core::text::significant(s, 3)
            )
        });
        format!("glTF is in metres: check the mesh's node scale{size}")
    };
    Some(format!(
        "the markers span {span:.3} m in the scene, not the {}-{} m of a face: every length in mm (the report's, zero_below_mm, key_tolerance_mm, basis_tolerance_mm) is taken at that scale; {fix}",
        FACE_MARKER_SPAN_M.start(),
        FACE_MARKER_SPAN_M.end()
    ))
}

fn prepare(plan: &Plan, ch: &CharacterPlan, files: &ClipFiles) -> Result<Prepared> {
    let mut target = load_target(plan, ch)?;
    let cleaned = clean_clips(plan, ch, files);
    let clips = place_clips(plan, ch, files, &mut target, cleaned)?;
    Ok(Prepared {
        features: target.features,
        clips,
        report: target.report,
    })
}

fn load_target(plan: &Plan, ch: &CharacterPlan) -> Result<Target> {
    let t0 = Instant::now();
    let asset = gltf_load::load(&ch.mesh_path, &ch.select, ch.units_to_m)?;
    let mesh = &asset.mesh;
    let mut report = CharacterReport {
        name: ch.name.clone(),
        mesh: display(&ch.mesh_path),
        vertices: asset.render_vertices,
        mesh_check: Some(asset.check.clone()),
        parts: asset
            .parts
            .iter()
            .map(|p| PartReport {
                part: p.label.clone(),
                role: p.role.name().into(),
                vertices: p.vertex_count,
                markers: match &p.role {
                    gltf_load::Role::Rigid(m) => m.clone(),
                    _ => Vec::new(),
                },
                marker_rms_mm_max: None,
            })
            .collect(),
        welded_vertices: mesh.vertex_count(),
        triangles: mesh.triangles.len(),
        method: format!("{:?}", plan.solve.method).to_lowercase(),
        weights: (plan.solve.method == Method::Laplacian)
            .then(|| plan.solve.weights.as_str().to_string()),
        ..Default::default()
    };

    // Marker map on the target, in solve space (scene points brought into it).
    let scene_to_solve = asset
        .solve_to_scene
        .inverse()
        .expect("the loader checked that the solve space is invertible");
    let specs: Vec<(String, MarkerSpec)> = match ch.marker_space {
        MarkerSpace::Mesh => ch.markers.clone(),
        MarkerSpace::Scene => ch
            .markers
            .iter()
            .map(|(n, m)| {
                let mut m = m.clone();
                m.point = m.point.map(|p| scene_to_solve.apply(p));
                (n.clone(), m)
            })
            .collect(),
    };
    let features = retarget::resolve_markers(mesh, &specs).map_err(|bad| {
        Error::from_many(
            bad.into_iter()
                .map(|(marker, message)| Error::Marker {
                    character: ch.name.clone(),
                    marker,
                    message: format!("{message} (map in {})", ch.markers_from.display()),
                })
                .collect(),
        )
    })?;
    let diag = mesh.bbox_diagonal();
    for f in &features {
        if let Some(d) = f.projected_from
            && d > 0.02 * diag
        {
            // (reported in mesh units of the solve space)
            report.warnings.push(format!(
                "marker `{}`: its point was {:.1} mm from the surface before projection",
                f.marker,
                d * 1e3
            ));
        }
    }
    report.constraints = features.len();
    // The capture is aligned to the feature points in the scene (where a face has its real
    // proportions, whatever the node transforms), and its motion brought into solve space.
    let target_points: Vec<V3> = features
        .iter()
        .map(|f| asset.solve_to_scene.apply(f.position))
        .collect();
    let span_warning_at = report.warnings.len();
    report.load_s = t0.elapsed().as_secs_f64();

    Ok(Target {
        asset,
        features,
        scene_points: target_points,
        scene_to_solve,
        report,
        span_warning_at,
    })
}

/// A clip cleaned, or its problems.
type CleanedClip = std::result::Result<clean::CleanClip, Vec<Error>>;

/// The names a clip is cleaned for: the mapped markers (recipe order), then its stable
/// markers not among them.
fn wanted_markers(ch: &CharacterPlan, stable: &[String]) -> Vec<String> {
    let mut wanted: Vec<String> = ch.markers.iter().map(|(n, _)| n.clone()).collect();
    for s in stable {
        if !wanted.contains(s) {
            wanted.push(s.clone());
        }
    }
    wanted
}

/// Each clip of `ch` cleaned (gaps, spikes, smoothing, head stabilization), or its
/// problems: the mapped or stable markers its file lacks, or why cleaning failed. Needs
/// only the marker names, not the target.
///
/// A marker a file lacks is one problem however many clips read that file: it is given
/// with the file's first clip (naming them all; a stable marker once per expression set),
/// and the file's other clips fail without repeating it.
fn clean_clips(plan: &Plan, ch: &CharacterPlan, files: &ClipFiles) -> Vec<CleanedClip> {
    let (mut files_reported, mut sets_reported) = (BTreeSet::new(), BTreeSet::new());
    ch.clips
        .iter()
        .map(|&ci| {
            let cp = &plan.clips[ci];
            let key = file_key(cp);
            let source = &files[&key];
            let mapped: Vec<&String> = ch
                .markers
                .iter()
                .map(|(n, _)| n)
                .filter(|n| source.marker_index(n).is_none())
                .collect();
            let stable: Vec<&String> = cp
                .stable_markers
                .iter()
                .filter(|n| source.marker_index(n).is_none())
                .collect();
            if !mapped.is_empty() || !stable.is_empty() {
                let mapped = if files_reported.insert(key.clone()) {
                    mapped
                } else {
                    Vec::new()
                };
                let stable = if sets_reported.insert((key.clone(), cp.set_key.clone())) {
                    stable
                } else {
                    Vec::new()
                };
                return Err(missing_markers(
                    plan,
                    ch,
                    cp,
                    &source.names,
                    &mapped,
                    &stable,
                ));
            }
            let wanted = wanted_markers(ch, &cp.stable_markers);
            let opts = CleanOptions {
                markers: &wanted,
                stable_markers: &cp.stable_markers,
                frames: cp.frames,
                neutral: cp.neutral,
                gaps: cp.gaps,
                smoothing: cp.smoothing,
                units: cp.units,
                up_axis: cp.up_axis,
            };
            clean::clean(source, &opts).map_err(|e| vec![clean_error(cp, e)])
        })
        .collect()
}

/// The errors for `mapped` and `stable` markers that the file of clip `cp` (whose markers
/// are `names`) lacks, naming every clip of `ch` that reads it and the nearest name.
fn missing_markers(
    plan: &Plan,
    ch: &CharacterPlan,
    cp: &crate::pipeline::recipe::plan::ClipPlan,
    names: &[String],
    mapped: &[&String],
    stable: &[&String],
) -> Vec<Error> {
    let readers: Vec<&str> = ch
        .clips
        .iter()
        .map(|&cj| &plan.clips[cj])
        .filter(|c| file_key(c) == file_key(cp))
        .map(|c| c.name.as_str())
        .collect();
    let file = format!("{} (clips {})", cp.file.display(), readers.join(", "));
    let near = |name: &str| crate::core::text::did_you_mean(name, names);
    let mapped = mapped.iter().map(|&name| Error::Marker {
        character: ch.name.clone(),
        marker: name.clone(),
        message: format!(
            "mapped in {} but not in {file}{}",
            ch.markers_from.display(),
            near(name)
        ),
    });
    let stable = stable.iter().map(|&name| Error::RecipeKey {
        path: plan.recipe_path.clone(),
        key: format!("{}.stable_markers", cp.set_key),
        message: format!("marker `{name}` is not in {file}{}", near(name)),
    });
    mapped.chain(stable).collect()
}

fn clean_error(cp: &crate::pipeline::recipe::plan::ClipPlan, message: String) -> Error {
    Error::Clean {
        clip: cp.name.clone(),
        message: format!(
            "{message} (file {}, recipe key {})",
            cp.file.display(),
            cp.key
        ),
    }
}

/// The cleaned clips aligned to the target and turned into feature point displacements
/// in solve space. Problems are collected clip by clip, in clip order.
fn place_clips(
    plan: &Plan,
    ch: &CharacterPlan,
    files: &ClipFiles,
    target: &mut Target,
    cleaned: Vec<CleanedClip>,
) -> Result<Vec<PreparedClip>> {
    let asset = &target.asset;
    let target_points = &target.scene_points;
    let feature_names: Vec<String> = target.features.iter().map(|f| f.marker.clone()).collect();
    let scene_to_solve = &target.scene_to_solve;
    let report = &mut target.report;
    let mut clips = Vec::new();
    let mut scales = Vec::new();
    let mut problems = Vec::new();
    // A file read by several clips is reported once; mirrored clips in one warning.
    let mut files_warned = BTreeSet::new();
    let mut mirrored: Vec<(&str, AlignReport)> = Vec::new();
    for (&ci, cleaned) in ch.clips.iter().zip(cleaned) {
        let cp = &plan.clips[ci];
        let clean_err = |message: String| clean_error(cp, message);
        let source = &files[&file_key(cp)];
        let cleaned = match cleaned {
            Ok(c) => c,
            Err(e) => {
                problems.extend(e);
                continue;
            }
        };
        let order: Vec<usize> = (0..feature_names.len()).collect();
        let neutral: Vec<V3> = order.iter().map(|&k| cleaned.neutral[k]).collect();
        let (xf, align) = match retarget::align(&neutral, target_points, plan.solve.align) {
            Ok(a) => a,
            Err(e) => {
                problems.push(clean_err(e));
                continue;
            }
        };
        if align.looks_mirrored() {
            mirrored.push((&cp.name, align.clone()));
        }
        scales.push(align.scale);
        let fapu = match plan.solve.normalize {
            Normalize::Global => None,
            Normalize::Fapu => {
                let aligned: Vec<V3> = neutral.iter().map(|&p| xf.apply(p)).collect();
                match normalize::region_scales(&feature_names, &aligned, target_points) {
                    Ok(rs) => {
                        if !rs.report.clamped.is_empty() {
                            report.warnings.push(format!(
                                "clip `{}`: FAPU ratios clamped to {:?}: {}",
                                cp.name,
                                normalize::RATIO_RANGE,
                                rs.report.clamped.join(", ")
                            ));
                        }
                        Some(rs)
                    }
                    Err(e) => {
                        problems.push(clean_err(e));
                        continue;
                    }
                }
            }
        };
        let mut disp = retarget::displacements(
            &cleaned,
            &order,
            &xf,
            fapu.as_ref().map(|r| r.matrices.as_slice()),
        );
        let max_motion = disp
            .iter()
            .flatten()
            .map(|&d| geom::norm(d))
            .fold(0.0, f64::max);
        if !asset.solve_to_scene.is_identity() {
            for d in disp.iter_mut().flatten() {
                *d = scene_to_solve.apply_vector(*d);
            }
        }
        let file_warnings = if files_warned.insert(file_key(cp)) {
            source.warnings.as_slice()
        } else {
            &[]
        };
        for w in file_warnings {
            report.warnings.push(format!(
                "{}{}: {}",
                cp.file.display(),
                w.line.map(|l| format!(":{l}")).unwrap_or_default(),
                w.message
            ));
        }
        for w in &cleaned.report.warnings {
            report.warnings.push(format!("clip `{}`: {w}", cp.name));
        }
        clips.push(PreparedClip {
            index: ci,
            first: cleaned.first_frame,
            rows: cleaned.rows.clone(),
            apex: 0,
            rate: cleaned.rate_hz,
            disp,
            head: to_solve_space(
                &head::to_target(&cleaned.head, &xf),
                &asset.solve_to_scene,
                scene_to_solve,
            ),
            report: ClipReport {
                name: cp.name.clone(),
                set: cp.set.clone(),
                file: display(&cp.file),
                frames: cleaned.frames.len(),
                rate_hz: cleaned.rate_hz,
                clean: cleaned.report.clone(),
                align: Some(align),
                fapu: fapu.map(|r| r.report),
                max_marker_motion_mm: max_motion * 1e3,
                ..Default::default()
            },
        });
    }

    scales.sort_by(f64::total_cmp);
    let span = crate::io::mesh::bbox_diagonal(target_points);
    let obj = crate::io::mesh::is_obj(&ch.mesh_path);
    let scale = scales.get(scales.len() / 2).copied();
    if let Some(w) = scene_size_warning(span, obj, ch.units_to_m, scale) {
        report.warnings.insert(target.span_warning_at, w);
    }
    if let Some(w) = mirror_warning(&mirrored) {
        report.warnings.push(w);
    }
    if !problems.is_empty() {
        return Err(Error::from_many(problems));
    }
    Ok(clips)
}

/// One warning for the clips whose neutral markers a mirror image of the map fits far
/// better than any rotation does: `(clip, its alignment)`, the numbers from the first.
/// (A rotation alone is no warning: the alignment takes it out, whichever way the capture
/// or the target faces.)
fn mirror_warning(mirrored: &[(&str, AlignReport)]) -> Option<String> {
    const LISTED: usize = 3;
    let (_, first) = mirrored.first()?;
    let mut clips = mirrored
        .iter()
        .take(LISTED)
        .map(|(c, _)| format!("`{c}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if mirrored.len() > LISTED {
        clips += &format!(" and {} more", mirrored.len() - LISTED);
    }
    Some(format!(
        "{} {clips}: the marker map looks like the capture's mirror image: a mirror image fits the neutral markers with {:.2} mm RMS, the best rotation with {:.2} mm; check that the map's left (`L`) markers are on the actor's left, which is the viewer's right",
        if mirrored.len() == 1 { "clip" } else { "clips" },
        first.mirrored_residual_rms_mm.unwrap_or(f64::NAN),
        first.residual_rms_mm
    ))
}

/// Head poses fitted in the scene, as maps of solve (mesh) space: `S⁻¹ ∘ P ∘ S`. Rigid
/// when the node transforms are similarities (head motion already needs a uniform scale).
fn to_solve_space(
    poses: &[geom::Similarity],
    s: &crate::io::mesh::transform::Affine,
    inv: &crate::io::mesh::transform::Affine,
) -> Vec<geom::Similarity> {
    if s.is_identity() {
        return poses.to_vec();
    }
    poses
        .iter()
        .map(|p| geom::Similarity {
            rotation: geom::mat_mul(&inv.m, &geom::mat_mul(&p.rotation, &s.m)),
            scale: p.scale,
            translation: inv.apply(p.apply(s.t)),
        })
        .collect()
}

/// The solver of one character: its response basis `U = B d`, and the factored system
/// when shapes are refined by rotations.
struct Solver {
    basis: ResponseBasis,
    refiner: Option<Deformer>,
    /// Added to every refined shape (keyshapes, frames).
    bulge: Option<JawBulge>,
    stats: Option<crate::solve::DeformerStats>,
    /// Laplacian, normal matrix and factorization (or the RBF solve), seconds.
    factor_s: f64,
    /// The response basis after the factorization, seconds.
    basis_s: f64,
    warnings: Vec<String>,
}

fn build_solver(plan: &Plan, ch: &CharacterPlan, target: &Target) -> Result<Solver> {
    let solve_err = |message: String| Error::Solve {
        character: ch.name.clone(),
        message,
    };
    let mesh = &target.asset.mesh;
    let features = &target.features;
    let mut warnings = Vec::new();
    let factor_s;
    let (mut basis_s, mut stats) = (0.0, None);
    let target_points: Vec<V3> = features.iter().map(|f| f.position).collect();
    // The response basis: U = B d; the deformer is kept when shapes are refined.
    let t = Instant::now();
    let mut refiner: Option<Deformer> = None;
    let mut bulge: Option<JawBulge> = None;
    let basis: ResponseBasis = match plan.solve.method {
        Method::Laplacian => {
            let setup = LaplacianSetup {
                weights: plan.solve.weights,
                constraint_weight: plan.solve.constraint_weight,
                anchor_beyond: plan.solve.anchor_beyond,
                anchor_weight: plan.solve.anchor_weight,
                rbf_prior: plan.solve.rbf_prior,
                rbf_kernel: plan.solve.rbf_kernel,
                tension: plan.solve.tension,
                far_pull: plan.solve.far_pull,
                far_pull_beyond: plan.solve.far_pull_beyond,
                incompressible: plan.solve.incompressible,
            };
            let stencils: Vec<Vec<(u32, f64)>> =
                features.iter().map(|f| f.stencil.clone()).collect();
            let weights: Vec<f64> = features.iter().map(|f| f.weight).collect();
            let tb = Instant::now();
            let built = deform::build(
                &mesh.positions,
                &mesh.triangles,
                &stencils,
                &weights,
                &target_points,
                &setup,
                plan.solve.unconstrained,
            )
            .map_err(|e| solve_err(e.to_string()))?;
            let deformer = built.deformer;
            let st = &deformer.stats;
            factor_s = st.laplacian_s + st.assemble_s + st.factor_s;
            if st.held_vertices > 0 {
                warnings.push(format!(
                    "{} of the mesh with no marker ({} vertices): held at rest",
                    crate::core::text::count(st.held_pieces, "piece"),
                    st.held_vertices
                ));
            }
            if st.weights.degenerate_triangles > 0 {
                warnings.push(format!(
                    "{} degenerate triangles were left out of the Laplacian",
                    st.weights.degenerate_triangles
                ));
            }
            if st.weights.negative_edge_weights > 0 {
                warnings.push(format!(
                    "cotangent weights: {} edges have negative weights (min {:.3}) from obtuse triangles; the solve may be unstable (the paper's point: try `weights: convex`)",
                    st.weights.negative_edge_weights, st.weights.min_weight
                ));
            }
            basis_s = tb.elapsed().as_secs_f64() - factor_s;
            stats = Some(deformer.stats.clone());
            if plan.solve.rotations > 0 || deformer.incompressible_rows() > 0 {
                if plan.output.targets == TargetsMode::Basis {
                    // The basis is found from `B` without forming frames (docs/performance.md):
                    // it is linear in the markers and per coordinate; the rotation-aware
                    // step is not linear, the incompressible skin couples x, y and z.
                    if plan.solve.rotations > 0 {
                        warnings.push(format!(
                            "solve.rotations: {} is not applied with `targets: basis` (the compact basis is linear in the markers); set `rotations: 0` to silence this",
                            plan.solve.rotations
                        ));
                    }
                    if plan.solve.incompressible_set && plan.solve.incompressible > 0.0 {
                        warnings.push(format!(
                            "solve.incompressible: {} is not applied with `targets: basis` (the compact basis is per coordinate; the incompressible skin couples x, y and z); remove it to silence this",
                            plan.solve.incompressible
                        ));
                    }
                } else {
                    refiner = Some(deformer);
                }
            }
            if plan.solve.jaw_bulge > 0.0 {
                if plan.output.targets == TargetsMode::Basis {
                    warnings.push(format!(
                        "solve.jaw_bulge: {} is not applied with `targets: basis` (the bulge is not linear in the markers); remove it to silence this",
                        plan.solve.jaw_bulge
                    ));
                } else {
                    let named = retarget::named_positions(features);
                    match JawBulge::new(
                        &mesh.positions,
                        &mesh.triangles,
                        &named,
                        plan.solve.jaw_bulge,
                    ) {
                        Ok(b) => bulge = Some(b),
                        // Not set: a marker layout without a named chin just has none.
                        Err(why) if plan.solve.jaw_bulge_set => warnings.push(format!(
                            "solve.jaw_bulge: {} is not applied: {why}",
                            plan.solve.jaw_bulge
                        )),
                        Err(_) => {}
                    }
                }
            }
            built.basis
        }
        Method::Rbf => {
            let b = rbf::response_basis(&mesh.positions, &target_points, plan.solve.rbf_kernel)
                .map_err(|e| solve_err(e.to_string()))?;
            factor_s = t.elapsed().as_secs_f64();
            b
        }
    };
    Ok(Solver {
        basis,
        refiner,
        bulge,
        stats,
        factor_s,
        basis_s,
        warnings,
    })
}

fn finish(
    plan: &Plan,
    ch: &CharacterPlan,
    target: Target,
    solver: Solver,
    clips: &mut [PreparedClip],
    progress: &dyn Progress,
    keep: bool,
) -> Result<BakedCharacter> {
    let solve_err = |message: String| Error::Solve {
        character: ch.name.clone(),
        message,
    };
    let Target {
        asset,
        features,
        mut report,
        ..
    } = target;
    let mesh = &asset.mesh;
    report.factor_s = solver.factor_s;
    report.basis_s = solver.basis_s;
    report.solver = solver.stats;
    report.warnings.extend(solver.warnings);
    report.jaw_bulge_vertices = solver.bulge.as_ref().map(|b| b.vertices);
    let (basis, refiner, bulge) = (solver.basis, solver.refiner, solver.bulge);
    progress.advance(1);
    let gram = basis.gram();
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

    // Targets and animations.
    let ts = Instant::now();
    let frames: usize = clips.iter().map(|c| c.disp.len()).sum();
    progress.start(&ch.name, Stage::Solve, frames as u64);
    let mut targets: Vec<MorphTarget> = Vec::new();
    // Feature point displacements of each target (for the rigid parts).
    let mut target_disp: Vec<Vec<V3>> = Vec::new();
    let mut tracks: Vec<WeightTrack> = Vec::new();
    for clip in clips.iter_mut() {
        let apex_local = match plan.clips[clip.index].apex {
            ApexSpec::Auto => morph::apex_frame(&gram, &clip.disp),
            ApexSpec::Frame(f) => {
                let Some(i) = clip.rows.iter().position(|&r| r == f) else {
                    return Err(Error::RecipeKey {
                        path: plan.recipe_path.clone(),
                        key: format!("{}.apex", plan.clips[clip.index].key),
                        message: format!(
                            "apex frame {f} is outside the clip's frames (or was dropped)"
                        ),
                    });
                };
                i
            }
        };
        clip.apex = apex_local;
        clip.report.apex_frame = clip.rows[apex_local];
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
    match plan.output.targets {
        TargetsMode::Keyshapes => {
            let keys: Vec<Vec<V3>> = clips.iter().map(|c| c.disp[c.apex].clone()).collect();
            target_disp = keys.clone();
            let shapes = refine(
                basis.apply_frames(&keys),
                &keys,
                refiner.as_ref(),
                bulge.as_ref(),
                plan.solve.rotations,
            );
            for (c, u) in clips.iter().zip(shapes) {
                targets.push(MorphTarget {
                    name: c.report.name.clone(),
                    displacement: Deltas::Dense(u),
                });
            }
            if plan.output.animations {
                // Clips are independent (each fit runs sequentially over its own frames,
                // warm-started): in parallel, in clip order, the same bytes.
                let fitted: Vec<(Vec<f64>, Vec<f64>)> = clips
                    .par_iter()
                    .map(|c| morph::fit_weights(&gram, &keys, &c.disp, mesh.vertex_count()))
                    .collect();
                for (c, (w, rms)) in clips.iter_mut().zip(fitted) {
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
        }
        TargetsMode::Frames => {
            let total: usize = clips.iter().map(|c| c.disp.len()).sum();
            let mut offset = 0;
            for c in clips.iter_mut() {
                let shapes = refine(
                    basis.apply_frames(&c.disp),
                    &c.disp,
                    refiner.as_ref(),
                    bulge.as_ref(),
                    plan.solve.rotations,
                );
                target_disp.extend(c.disp.iter().cloned());
                for (f, u) in shapes.into_iter().enumerate() {
                    targets.push(MorphTarget {
                        name: format!("{}_{:04}", c.report.name, c.rows[f]),
                        displacement: Deltas::Dense(u),
                    });
                }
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
                offset += c.disp.len();
                progress.advance(c.disp.len() as u64);
            }
        }
        TargetsMode::Basis => {
            let (t, k, basis_report, patterns) =
                bake_basis(plan, &basis, clips).map_err(solve_err)?;
            targets = t;
            target_disp = patterns;
            tracks = k;
            report.basis = Some(basis_report);
        }
    }
    report.solve_s = ts.elapsed().as_secs_f64();
    // Never a NaN in a file: the solve is finite by construction, and this says so.
    if let Some(t) = targets.iter().find(|t| {
        t.displacement
            .stored()
            .iter()
            .flatten()
            .any(|x| !x.is_finite())
    }) {
        return Err(solve_err(format!(
            "target `{}` has a non-finite displacement (please report this with the mesh)",
            t.name
        )));
    }
    // POSITION, NORMAL, TANGENT (written where the primitive has NORMAL and TANGENT).
    let with_normals = asset.has_normals() && plan.output.normals;
    let attributes =
        1 + usize::from(with_normals) + usize::from(with_normals && asset.has_tangents());
    if targets.len() * attributes > 8 {
        report.warnings.push(format!(
            "{} targets x {} = {} morphed attributes; the glTF spec only guarantees 8 active at once (three.js and Blender blend all of them)",
            targets.len(),
            crate::core::text::count(attributes, "attribute"),
            targets.len() * attributes
        ));
    }
    if targets.len() > 256 {
        report.warnings.push(format!("{} morph targets: some engines cap a mesh at 256 (WebGL 2 guarantees 256 texture layers)", targets.len()));
    }

    // NORMAL deltas from the deformed surface, formed target by target as written.
    let te = Instant::now();
    let surface = with_normals.then(|| {
        (
            mesh::normals::Incidence::new(mesh.vertex_count(), &mesh.triangles),
            mesh::vertex_normals(&mesh.positions, &mesh.triangles),
        )
    });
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
    let displacements: Vec<Deltas> = std::mem::take(&mut targets)
        .into_iter()
        .map(|t| t.displacement)
        .collect();
    let scatter = Scatter::new(
        &asset,
        &features,
        &target_disp,
        &displacements,
        surface.as_ref().map(|(incidence, rest)| SurfaceNormals {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            incidence,
            rest,
        }),
        // The compact basis zeroes small deltas itself, within its error budget.
        if plan.output.targets == TargetsMode::Basis {
            0.0
        } else {
            plan.output.zero_below
        },
    )
    .map_err(solve_err)?;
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
    let positions = |p: usize, t: usize| scatter.part_positions(p, t);
    let bake = export::Bake {
        names: &names,
        deltas: &deltas,
        positions: &positions,
        animations: &tracks,
        head_motion: if tracks.is_empty() { &[] } else { &head_motion },
        quantize: plan.output.quantize,
    };
    let document = export::build(&asset, &bake).map_err(|message| Error::Mesh {
        path: ch.mesh_path.clone(),
        line: None,
        message,
    })?;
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
    // Moved, not copied, and only when the caller asked for it (a compact basis's sparse
    // targets would be made dense here).
    let solved = keep.then(|| Solved {
        markers: retarget::named_positions(&features),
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
    })
}

/// What `targets: basis` adds: targets, one track per clip, the report, and each target's
/// marker displacements (for rigid parts).
type BasisBake = (
    Vec<MorphTarget>,
    Vec<WeightTrack>,
    BasisReport,
    Vec<Vec<V3>>,
);

/// `targets: basis`: the compact basis of every frame of every clip, one weights track per
/// clip (keys reduced within what the tolerance leaves each frame), and the achieved
/// error measured on what the file plays.
fn bake_basis(
    plan: &Plan,
    basis: &ResponseBasis,
    clips: &mut [PreparedClip],
) -> std::result::Result<BasisBake, String> {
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
        return Err(format!(
            "internal error: the compact basis plays a frame {:.4} mm from its solve, over the {:.4} mm tolerance",
            achieved * 1e3,
            out.basis_tolerance * 1e3
        ));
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

/// The incompressible skin (`solve.incompressible`), then the rotation-aware step
/// (`solve.rotations`), on solved shapes, in parallel, in order; then the jaw bulge
/// (`solve.jaw_bulge`) of each shape's marker displacements `disp`.
fn refine(
    shapes: Vec<Vec<V3>>,
    disp: &[Vec<V3>],
    deformer: Option<&Deformer>,
    bulge: Option<&JawBulge>,
    iterations: usize,
) -> Vec<Vec<V3>> {
    let mut shapes = match deformer {
        Some(d) => d.refine_all(shapes, iterations),
        None => shapes,
    };
    if let Some(b) = bulge {
        shapes
            .par_iter_mut()
            .zip(disp)
            .for_each(|(u, d)| b.apply(d, u));
    }
    shapes
}

#[cfg(test)]
mod tests {
    use super::{mirror_warning, scene_size_warning};
    use crate::retarget::AlignReport;

    #[test]
    fn a_face_of_the_wrong_size_is_told_the_unit_that_fits() {
        // A face's size: no warning.
        assert_eq!(scene_size_warning(0.2, true, 1.0, Some(1.0)), None);
        assert_eq!(scene_size_warning(0.0, true, 1.0, None), None);
        let w = |span, obj, units_to_m, scale| {
            scene_size_warning(span, obj, units_to_m, scale).expect("a warning")
        };
        // An OBJ in cm read as metres (its face 100 times the performer's): `cm`.
        let cm = w(13.3, true, 1.0, Some(100.0));
        assert!(
            cm.ends_with("(`units: cm` makes its face about the performer's size)"),
            "{cm}"
        );
        // 1.5 times off still names the unit; 17 times off gives the number.
        assert!(w(2.0, true, 1.0, Some(1.5 * 1000.0)).contains("`units: mm`"));
        let odd = w(4.39, true, 1.0, Some(16.8));
        assert!(
            odd.contains("(`units: 0.0595`, metres per unit, makes its face the performer's size)"),
            "{odd}"
        );
        // Read in cm and still 30 times too big: the number is metres per unit (6 times:
        // mm fits).
        assert!(w(4.5, true, 0.01, Some(30.0)).contains("`units: 0.000333`"));
        assert!(w(1.5, true, 0.01, Some(6.0)).contains("`units: mm`"));
        // Without an aligned clip there is nothing to go by.
        assert!(w(4.39, true, 1.0, None).ends_with("set the mesh's `units`"));
        // A glTF is metres: the node scale, and how far off the face is.
        let g = w(13.3, false, 1.0, Some(100.0));
        assert!(
            g.ends_with(
                "glTF is in metres: check the mesh's node scale (its face is 100× the performer's)"
            ),
            "{g}"
        );
        let small = w(0.002, false, 1.0, Some(0.01));
        assert!(
            small.ends_with("(its face is 0.0100× the performer's)"),
            "{small}"
        );
    }

    #[test]
    fn mirrored_clips_are_one_warning() {
        let align = AlignReport {
            mode: "similarity".into(),
            scale: 1.0,
            rotation_deg: 180.0,
            residual_rms_mm: 12.75,
            mirrored_residual_rms_mm: Some(0.61),
        };
        assert!(align.looks_mirrored());
        assert_eq!(mirror_warning(&[]), None);
        let one = mirror_warning(&[("smile", align.clone())]).unwrap();
        assert!(
            one.starts_with("clip `smile`: the marker map looks like the capture's mirror image: a mirror image fits the neutral markers with 0.61 mm RMS, the best rotation with 12.75 mm"),
            "{one}"
        );
        let five: Vec<(&str, AlignReport)> = ["a", "b", "c", "d", "e"]
            .iter()
            .map(|&c| (c, align.clone()))
            .collect();
        let many = mirror_warning(&five).unwrap();
        assert!(
            many.starts_with("clips `a`, `b`, `c` and 2 more: "),
            "{many}"
        );
        // Turned but not mirrored (Suzanne faces away from the capture): no warning.
        let turned = AlignReport {
            residual_rms_mm: 24.7,
            mirrored_residual_rms_mm: Some(34.4),
            ..align
        };
        assert!(!turned.looks_mirrored());
    }
}

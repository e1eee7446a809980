//! The bake: plan → (load, clean, map, solve, build) per character → files.
//!
//! Characters are baked one after the other, and each one's files and lock are written as
//! soon as it is done: a character that fails leaves its own old outputs as they were and
//! the others written. With `output.combined` every document is built before the one file
//! is written.

mod commit;
mod dense;
pub mod eyes;
mod finish;
mod prepare;
mod read;
mod solver;
pub mod takes;
mod template;

use std::path::PathBuf;
use std::time::Instant;

use crate::core::error::{Error, Result};
use crate::core::geom::V3;
use crate::export::{self, write};
use crate::pipeline::manifest;
use crate::pipeline::progress::{Progress, Silent, Stage};
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
use crate::pipeline::report::{BakeReport, CharacterReport, CombinedReport};

use commit::commit;
use finish::finish;
use prepare::{CleanedClip, Target, clean_clips, load_target, place_clips, prepare};
use read::{ClipFiles, ReadHashes, ReadProblem, beside, display, file_key, read_clip_files};
use solver::{Solver, build_solver};

/// A baked character, ready to write.
pub struct BakedCharacter {
    /// Its own file, `<out>/<name>.glb` or `.gltf` (with `output.combined` the combined
    /// file is written instead).
    pub path: PathBuf,
    /// The glTF built in memory: JSON and the one binary buffer.
    pub document: export::Document,
    /// Its report; `status` and the written `output_bytes` are set when the files are written.
    pub report: CharacterReport,
    /// The solved targets before they were scattered into the document: only from
    /// [`solve_in_memory`] (pictures such as `facebake eval`'s capture sheet).
    pub solved: Option<Solved>,
    /// The marker points on the rest mesh, scene space (the viewer page's dots).
    pub markers: Vec<(String, V3)>,
}

/// What the solve produced for one character, in solve space (the welded deform mesh,
/// OBJ coordinates scaled to metres as loaded): the fields the document's morph targets
/// are scattered from (before `zero_below` and f32).
#[derive(Debug, Clone)]
pub struct Solved {
    /// The welded deform mesh (the asset's `mesh`), in solve space.
    pub mesh: crate::io::mesh::TargetMesh,
    /// Solve space → scene (the node transforms of the deformed primitive).
    pub to_scene: crate::io::mesh::transform::Affine,
    /// Feature points: each mapped marker on the rest mesh.
    pub markers: Vec<(String, V3)>,
    /// One per morph target, in the document's order.
    pub targets: Vec<SolvedTarget>,
}

/// One solved morph target, in solve space.
#[derive(Debug, Clone)]
pub struct SolvedTarget {
    /// Target name, as in the document.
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
    /// Bake only the characters of these names (`--character`); empty: every character.
    pub characters: Vec<String>,
}

/// A character whose bake failed; the others were baked and written.
#[derive(Debug)]
pub struct Failure {
    /// The character's name.
    pub character: String,
    /// Why.
    pub error: Error,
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

/// The characters of a shard that `names` selects (every one when `names` is empty), in
/// recipe order; a name the recipe does not have is an error listing those it has.
pub fn select_characters<'a>(
    plan: &'a Plan,
    shard: Option<(usize, usize)>,
    names: &[String],
) -> Result<Vec<&'a CharacterPlan>> {
    let all: Vec<String> = plan.characters.iter().map(|c| c.name.clone()).collect();
    for name in names {
        if !all.contains(name) {
            return Err(Error::Usage(format!(
                "--character {name}: {} has no character `{name}`{}; its characters: {}",
                plan.recipe_path.display(),
                crate::core::text::did_you_mean(name, &all),
                all.join(", ")
            )));
        }
    }
    Ok(shard_characters(plan, shard)
        .into_iter()
        .filter(|c| names.is_empty() || names.contains(&c.name))
        .collect())
}

/// Runs the whole recipe and writes its outputs (and their locks).
pub fn bake(plan: &Plan) -> Result<BakeReport> {
    bake_with(
        plan,
        &BakeOptions {
            force: true,
            ..Default::default()
        },
    )
}

/// Bakes the characters of `opts.shard` whose lock is not up to date (all with
/// `opts.force`), writes their outputs and locks.
pub fn bake_with(plan: &Plan, opts: &BakeOptions) -> Result<BakeReport> {
    bake_with_progress(plan, opts, &Silent)
}

/// [`bake_with`], reporting each stage of each character to `progress`. A character that
/// fails makes this an error (all of them, as [`Error::Many`]), but the characters that
/// were baked are written: [`bake_each`] returns their report too.
pub fn bake_with_progress(
    plan: &Plan,
    opts: &BakeOptions,
    progress: &dyn Progress,
) -> Result<BakeReport> {
    let (report, failures) = bake_each(plan, opts, progress)?;
    if failures.is_empty() {
        Ok(report)
    } else {
        Err(Error::from_many(
            failures.into_iter().map(|f| f.error).collect(),
        ))
    }
}

/// Bakes the selected characters one after the other and writes each one's files and
/// lock as soon as it is done, so a character that fails (listed in the failures, and in
/// the report with `status: failed`) leaves the others written, and a rerun finds them up
/// to date. With `output.combined` every character goes into one file: the first failure
/// stops the bake and nothing is written. The error is for what stops the whole bake (a
/// usage error, a combined file that fails).
pub fn bake_each(
    plan: &Plan,
    opts: &BakeOptions,
    progress: &dyn Progress,
) -> Result<(BakeReport, Vec<Failure>)> {
    let t0 = Instant::now();
    let combined = plan.output.combined.as_deref();
    if combined.is_some() && opts.shard.is_some() {
        return Err(Error::Usage(
            "output.combined writes one file from every character, so a shard cannot bake a part of it; bake without --shard".into(),
        ));
    }
    if combined.is_some() && !opts.characters.is_empty() {
        return Err(Error::Usage(
            "output.combined writes one file from every character, so --character cannot bake a part of it; bake without --character".into(),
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
    let mine = select_characters(plan, opts.shard, &opts.characters)?;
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
            // A bake killed while writing leaves its temporary files; one that finds the
            // outputs up to date writes nothing, so it sweeps them here.
            let stem = combined.unwrap_or(&ch.name);
            let files = manifest::output_files(plan, stem)
                .into_iter()
                .chain(manifest::viewer_file(plan, ch))
                .chain([manifest::lock_path(plan, ch)]);
            files.for_each(|path| write::remove_stale_temps(&path));
            report.characters.push(CharacterReport {
                status: "up to date".into(),
                ..unbaked(plan, ch)
            });
        }
    }
    let failures = match combined {
        Some(stem) if !todo.is_empty() => {
            bake_combined(plan, stem, &todo, progress, &mut report)?;
            Vec::new()
        }
        _ => bake_apart(plan, &todo, progress, &mut report),
    };
    // Recipe order, whichever were skipped.
    report
        .characters
        .sort_by_key(|c| plan.characters.iter().position(|p| p.name == c.name));
    report.total_s = t0.elapsed().as_secs_f64();
    report.peak_memory_mib = crate::core::memory::peak_memory_mib();
    Ok((report, failures))
}

/// The report of a character that is not baked now: its name, mesh and output.
fn unbaked(plan: &Plan, ch: &CharacterPlan) -> CharacterReport {
    CharacterReport {
        name: ch.name.clone(),
        mesh: display(&ch.mesh_path),
        output: manifest::output_files(plan, plan.output.combined.as_deref().unwrap_or(&ch.name))
            .last()
            .map(|p| display(p))
            .unwrap_or_default(),
        ..Default::default()
    }
}

/// Each character baked and written in turn; the failures, in recipe order.
fn bake_apart(
    plan: &Plan,
    todo: &[&CharacterPlan],
    progress: &dyn Progress,
    report: &mut BakeReport,
) -> Vec<Failure> {
    // Inputs are hashed before they are read, the captures as they are parsed (below), and
    // again before anything is written.
    let mut before: Vec<Option<Result<manifest::InputHashes>>> = todo
        .iter()
        .map(|ch| Some(manifest::hash_inputs(plan, ch)))
        .collect();
    let mut failures = Vec::new();
    let mut each = |ch: &CharacterPlan, baked: Result<BakedCharacter>, read: &ReadHashes| {
        let i = todo
            .iter()
            .position(|c| c.name == ch.name)
            .expect("a character of the list");
        let before = before[i].take().expect("each character is baked once");
        // The captures' hashes are of the bytes the bake parsed.
        let written = before
            .and_then(|b| b.with_read(read))
            .and_then(|before| write_character(plan, ch, baked?, &before, progress));
        match written {
            Ok(r) => report.characters.push(r),
            Err(error) => {
                report.characters.push(CharacterReport {
                    status: "failed".into(),
                    error: Some(error.to_string()),
                    ..unbaked(plan, ch)
                });
                failures.push(Failure {
                    character: ch.name.clone(),
                    error,
                });
            }
        }
        Ok(())
    };
    bake_characters(plan, todo, progress, false, &mut each)
        .expect("the callback keeps every failure");
    failures
}

/// One character's files (its document, its viewer page) and lock, committed.
fn write_character(
    plan: &Plan,
    ch: &CharacterPlan,
    mut b: BakedCharacter,
    before: &manifest::InputHashes,
    progress: &dyn Progress,
) -> Result<CharacterReport> {
    create_out_dir(plan)?;
    let t = Instant::now();
    let mut files = write::document_files(&b.path, &b.document, plan.output.format);
    // What lands on disk (the .gltf and its .bin together), not only the buffer.
    b.report.output_bytes = files.iter().map(|(_, bytes)| bytes.len()).sum();
    if let Some(page) = manifest::viewer_file(plan, ch) {
        // The page embeds the document as a .glb, whatever the format on disk
        // (a .gltf's external .bin is inside it too).
        let html = viewer_page(&b);
        b.report.warnings.extend(viewer_warning(html.len()));
        b.report.viewer = Some(display(&page));
        files.push((page, html.into_bytes().into()));
    }
    commit(plan, &ch.name, &files, &[(ch, before)], progress)?;
    b.report.export_s += t.elapsed().as_secs_f64();
    b.report.status = "baked".into();
    Ok(b.report)
}

fn create_out_dir(plan: &Plan) -> Result<()> {
    std::fs::create_dir_all(&plan.output.dir).map_err(|e| Error::Write {
        path: plan.output.dir.clone(),
        source: e,
    })
}

/// Every character of `todo` baked, then the one combined file written; the first
/// failure stops it.
fn bake_combined(
    plan: &Plan,
    stem: &str,
    todo: &[&CharacterPlan],
    progress: &dyn Progress,
    report: &mut BakeReport,
) -> Result<()> {
    let before = todo
        .iter()
        .map(|ch| manifest::hash_inputs(plan, ch))
        .collect::<Result<Vec<_>>>()?;
    let mut baked = Vec::new();
    let read = bake_characters(plan, todo, progress, false, &mut |_, b, _| {
        baked.push(b?);
        Ok(())
    })?;
    let before = before
        .into_iter()
        .map(|b| b.with_read(&read))
        .collect::<Result<Vec<_>>>()?;
    create_out_dir(plan)?;
    let t = Instant::now();
    let parts: Vec<(&str, &export::Document)> = todo
        .iter()
        .zip(&baked)
        .map(|(ch, b)| (ch.name.as_str(), &b.document))
        .collect();
    let doc = export::combine::combine(stem, &parts).map_err(|message| Error::RecipeKey {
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
    Ok(())
}

/// The warning for a page of `bytes`, if it is past [`export::viewer::WARN_BYTES`].
fn viewer_warning(bytes: usize) -> Option<String> {
    export::viewer::size_warning(bytes).map(|w| {
        format!("output.viewer: {w}: view a keyshapes, basis or compress: meshopt bake instead")
    })
}

/// The viewer page of a baked character: its document as a .glb, and the key numbers.
fn viewer_page(b: &BakedCharacter) -> String {
    let r = &b.report;
    let mut numbers = vec![
        ("targets".to_string(), r.targets.to_string()),
        ("clips".to_string(), r.clips.len().to_string()),
        ("vertices".to_string(), r.vertices.to_string()),
        ("markers".to_string(), r.constraints.to_string()),
        (
            "max constraint residual".to_string(),
            format!("{:.3} mm", r.max_constraint_residual_mm),
        ),
    ];
    if let Some(fit) = r
        .clips
        .iter()
        .filter_map(|c| c.fit_rms_mm_max)
        .reduce(f64::max)
    {
        numbers.push(("max fit RMS".into(), format!("{fit:.3} mm")));
    }
    if let Some(basis) = &r.basis {
        numbers.push((
            "basis error".into(),
            format!(
                "{:.4} mm (bound {:.4} mm)",
                basis.max_error_mm, basis.bound_mm
            ),
        ));
    }
    if let Some(q) = &r.quantization {
        numbers.push((
            "delta error".into(),
            format!("{:.4} mm (bound {:.4} mm)", q.max_error_mm, q.bound_mm),
        ));
    }
    if let Some(z) = &r.compression {
        numbers.push((
            "rest error".into(),
            format!(
                "{:.4} mm (bound {:.4} mm)",
                z.rest_max_error_mm, z.rest_bound_mm
            ),
        ));
    }
    numbers.push(("file".into(), format!("{} bytes", r.output_bytes)));
    let info = export::viewer::PageInfo {
        name: r.name.clone(),
        numbers,
        markers: b.markers.clone(),
    };
    export::viewer::page(&write::glb_bytes(&b.document), &info)
}

/// Everything but writing: one document per character.
pub fn bake_in_memory(plan: &Plan) -> Result<Vec<BakedCharacter>> {
    in_memory(plan, false)
}

/// [`bake_in_memory`], keeping each character's [`Solved`] targets beside its document.
pub fn solve_in_memory(plan: &Plan) -> Result<Vec<BakedCharacter>> {
    in_memory(plan, true)
}

fn in_memory(plan: &Plan, keep: bool) -> Result<Vec<BakedCharacter>> {
    let all: Vec<&CharacterPlan> = plan.characters.iter().collect();
    let mut baked = Vec::new();
    bake_characters(plan, &all, &Silent, keep, &mut |_, b, _| {
        baked.push(b?);
        Ok(())
    })?;
    Ok(baked)
}

/// What is done with each baked character (or why it failed), given the captures' hashes
/// as read; an error stops the bake.
type Each<'a> = dyn FnMut(&CharacterPlan, Result<BakedCharacter>, &ReadHashes) -> Result<()> + 'a;

/// Bakes `characters` one after the other, handing each to `each` as soon as it is done
/// (so only one character's document is held at a time). Returns the captures' hashes.
fn bake_characters(
    plan: &Plan,
    characters: &[&CharacterPlan],
    progress: &dyn Progress,
    keep: bool,
    each: &mut Each,
) -> Result<ReadHashes> {
    let Some((&first, rest)) = characters.split_first() else {
        return Ok(ReadHashes::new());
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
    let ((files, read, mut problems, cleaned), built) = if dense::is_dense(plan, first) {
        // Its correspondence points are found from the template's clip: read first.
        let (files, read, problems) = read_clip_files(plan, &clips);
        let (cleaned, built) = beside(
            || clips_read(plan, first, &files).then(|| clean_clips(plan, first, &files)),
            || target_and_solver(plan, first, Some(&files)),
        );
        ((files, read, problems, cleaned), built)
    } else {
        beside(
            || {
                let (files, read, problems) = read_clip_files(plan, &clips);
                let cleaned =
                    clips_read(plan, first, &files).then(|| clean_clips(plan, first, &files));
                (files, read, problems, cleaned)
            },
            || target_and_solver(plan, first, None),
        )
    };
    let baked = match cleaned {
        Some(cleaned) => bake_character(plan, first, &files, cleaned, built, progress, keep),
        None => Err(files_error(plan, first, &mut problems)),
    };
    each(first, baked, &read)?;
    for &ch in rest {
        progress.start(&ch.name, Stage::Prepare, ch.clips.len() as u64);
        let baked = if clips_read(plan, ch, &files) {
            let (cleaned, built) = beside(
                || clean_clips(plan, ch, &files),
                || target_and_solver(plan, ch, Some(&files)),
            );
            bake_character(plan, ch, &files, cleaned, built, progress, keep)
        } else {
            Err(files_error(plan, ch, &mut problems))
        };
        each(ch, baked, &read)?;
    }
    Ok(read)
}

/// Whether every capture of `ch` was read.
fn clips_read(plan: &Plan, ch: &CharacterPlan, files: &ClipFiles) -> bool {
    ch.clips
        .iter()
        .all(|&ci| files.contains_key(&file_key(&plan.clips[ci])))
}

/// Why the captures of `ch` could not be read: each of its files' problems once. A file
/// another character reported already is read again for its error (errors are not
/// copied).
fn files_error(plan: &Plan, ch: &CharacterPlan, problems: &mut [ReadProblem]) -> Error {
    let mut mine = Vec::new();
    let mut seen = Vec::new();
    for &ci in &ch.clips {
        let c = &plan.clips[ci];
        let key = file_key(c);
        if seen.contains(&key) {
            continue;
        }
        if let Some((_, e)) = problems.iter_mut().find(|(k, _)| *k == key) {
            mine.push(e.take().unwrap_or_else(|| {
                crate::io::mocap::load_with(&c.file, &c.load)
                    .err()
                    .unwrap_or_else(|| Error::InputChanged {
                        path: c.file.clone(),
                        character: ch.name.clone(),
                    })
            }));
        }
        seen.push(key);
    }
    Error::from_many(mine)
}

/// Checks a plan without solving: loads every mesh and clip, maps every marker, cleans
/// every clip. Returns a summary, or the first problem of each character joined.
pub fn check(plan: &Plan) -> Result<String> {
    let all: Vec<usize> = (0..plan.clips.len()).collect();
    let (clips_by_file, _, problems) = read_clip_files(plan, &all);
    let mut problems: Vec<Error> = problems.into_iter().filter_map(|(_, e)| e).collect();
    let mut out = String::new();
    for ch in &plan.characters {
        if ch
            .clips
            .iter()
            .any(|&ci| !clips_by_file.contains_key(&file_key(&plan.clips[ci])))
        {
            continue; // its mocap file is already listed as a problem
        }
        let prepared = load_target(plan, ch).and_then(|mut target| {
            eyes::resolve(plan, ch, &target.asset)?;
            dense::add_points(plan, ch, &clips_by_file, &mut target)?;
            prepare(plan, ch, &clips_by_file, target)
        });
        match prepared {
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
    for t in &plan.takes {
        match crate::io::take::load(&t.file, &t.options) {
            Ok(l) => {
                out += &format!(
                    "take {}: {} frames @ {} Hz, {} weight columns{}, on {}\n",
                    t.name,
                    l.take.frame_count(),
                    l.take.rate_hz,
                    l.take.names.len(),
                    if l.take.head.is_some() {
                        ", head angles"
                    } else {
                        ""
                    },
                    t.characters.join(", ")
                );
                for w in &l.take.warnings {
                    out += &format!("  warning: {}\n", w.message);
                }
            }
            Err(e) => problems.push(e),
        }
    }
    if !problems.is_empty() {
        return Err(Error::Many(problems));
    }
    out += "ok\n";
    Ok(out)
}

/// The target, and its solver or why it could not be built.
type Built = Result<(Target, Result<Solver>)>;

fn target_and_solver(plan: &Plan, ch: &CharacterPlan, files: Option<&ClipFiles>) -> Built {
    let mut target = load_target(plan, ch)?;
    if let Some(files) = files {
        dense::add_points(plan, ch, files, &mut target)?;
    }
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
    let takes = takes::load(plan, ch)?;
    let mut clips = place_clips(plan, ch, files, &mut target, cleaned)?;
    progress.advance(ch.clips.len() as u64);
    progress.start(&ch.name, Stage::Factor, 1);
    let solver = solver?;
    finish(plan, ch, target, solver, &mut clips, &takes, progress, keep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_page_past_64_mib_is_warned_about() {
        assert_eq!(viewer_warning(export::viewer::WARN_BYTES), None);
        let w = viewer_warning(300_000_000).unwrap();
        assert!(w.starts_with("output.viewer: the page is 300 MB"), "{w}");
    }
}

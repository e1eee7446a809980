//! Reading the captures once per file and options, beside the target.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::core::error::Error;
use crate::io::mocap::{self, MarkerClip};
use crate::pipeline::recipe::plan::Plan;

/// Runs `here` on this thread and `there` beside it, or, with a pool of one thread
/// (`--jobs 1`), one after the other.
///
/// From outside a rayon pool (the command line's main thread) `there` gets a thread of its
/// own, not `rayon::join`: from there, join runs both closures on pool threads, so the
/// clips' many small allocations land in those threads' malloc arenas, where the later
/// stages on this thread cannot reuse them once freed. That raised the peak of a
/// 100k-frame bake from 559 to 785 MiB (540 with a single arena). Inside a pool (a caller
/// that `install`ed one) `rayon::join` keeps `here` on this worker and `there` in that pool.
pub(super) fn beside<H, T, RH, RT>(here: H, there: T) -> (RH, RT)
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
pub(super) type ClipFiles = BTreeMap<(PathBuf, String), MarkerClip>;

/// SHA-256 of the bytes of each mocap file, as its reader parsed them (the first read of a
/// file read with two sets of options; had it changed in between, the check before
/// anything is written stops the bake).
pub(super) type ReadHashes = BTreeMap<PathBuf, String>;

/// A mocap file (path, read options) that could not be read, and why (taken by the first
/// character that reports it).
pub(super) type ReadProblem = ((PathBuf, String), Option<Error>);

/// Reads the mocap file of each clip once; the files that fail are returned as problems,
/// each once however many clips it holds.
pub(super) fn read_clip_files(
    plan: &Plan,
    clips: &[usize],
) -> (ClipFiles, ReadHashes, Vec<ReadProblem>) {
    let mut files = ClipFiles::new();
    let mut read = ReadHashes::new();
    let mut failed = BTreeSet::new();
    let mut problems = Vec::new();
    let mut templates = super::template::Templates::new();
    let mut failed_templates = BTreeSet::new();
    for &ci in clips {
        let c = &plan.clips[ci];
        let key = file_key(c);
        if files.contains_key(&key) || failed.contains(&key) {
            continue;
        }
        if let Some(tc) = &c.template {
            let neutral = &tc.template.neutral;
            if failed_templates.contains(neutral) {
                // Its neutral's problem is told once, with the first of its targets.
                problems.push((key.clone(), None));
                failed.insert(key);
                continue;
            }
            if !templates.contains_key(neutral) {
                match super::template::load(&tc.template, &mut read) {
                    Ok(l) => {
                        templates.insert(neutral.clone(), l);
                    }
                    Err(e) => {
                        problems.push((key.clone(), Some(e)));
                        failed.insert(key);
                        failed_templates.insert(neutral.clone());
                        continue;
                    }
                }
            }
            let loaded = templates.get_mut(neutral).expect("loaded above");
            if let Err(e) = super::template::densify(&tc.template, loaded) {
                problems.push((key.clone(), Some(e)));
                failed.insert(key);
                failed_templates.insert(neutral.clone());
                continue;
            }
            match super::template::sample(tc, loaded, &mut read) {
                Ok(clip) => {
                    files.insert(key, clip);
                }
                Err(e) => {
                    problems.push((key.clone(), Some(e)));
                    failed.insert(key);
                }
            }
            continue;
        }
        match mocap::load_with(&c.file, &c.load) {
            Ok(l) => {
                read.entry(c.file.clone()).or_insert(l.sha256);
                files.insert(key, l.clip);
            }
            Err(e) => {
                problems.push((key.clone(), Some(e)));
                failed.insert(key);
            }
        }
    }
    (files, read, problems)
}

pub(super) fn file_key(c: &crate::pipeline::recipe::plan::ClipPlan) -> (PathBuf, String) {
    match &c.template {
        // One clip per target: the same file can be a half of two targets' sums.
        Some(t) => (c.file.clone(), format!("template {:?}", t.shapes)),
        None => (c.file.clone(), format!("{:?}", c.load)),
    }
}

pub(super) fn display(p: &Path) -> String {
    p.display().to_string()
}

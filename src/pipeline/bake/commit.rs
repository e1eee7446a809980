//! Committing one output: staged files, inputs hashed again, locks, renames.

use std::path::PathBuf;

use crate::core::error::{Error, Result};
use crate::export::write;
use crate::pipeline::manifest;
use crate::pipeline::progress::{Progress, Stage};
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};

/// Writes the files of one output (`label`: a character, or the combined file) and the
/// locks of the characters it holds so that, whenever the process stops, every file is
/// either its old or its new complete self and a lock never vouches for a file that is
/// not on disk:
/// 1. every output and lock is written in full to a temporary file (a full disk or a
///    read-only folder fails here, with nothing replaced);
/// 2. the inputs are hashed again: one that changed since the bake read it stops here;
/// 3. the old locks are removed, the outputs are renamed into place, the new locks
///    written.
pub(super) fn commit(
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

//! Lock files: what a bake read and wrote, by content hash, so that an unchanged
//! character is not baked again and `facebake verify` can tell a CI job which output is
//! stale.
//!
//! One lock per character, beside its output: `<out>/<character>.lock` (JSON). Shards of
//! a recipe write disjoint sets of lock files, so nothing needs merging. With
//! `output.combined` every character's lock lists the one combined file as its output
//! (edit it and every character is stale; they are baked together). Paths in a lock
//! are relative to the recipe's folder with `/` separators, so a lock written in one
//! checkout is valid in another.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::core::error::{Error, Result};
use crate::core::paths::relative;
use crate::core::read;
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
pub use crate::pipeline::recipe::plan::{
    character_inputs, character_outputs, lock_path, output_files, viewer_file,
};

/// A file and the SHA-256 of its contents.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileHash {
    pub path: String,
    pub sha256: String,
}

/// The lock of one character.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Lock {
    pub facebake: String,
    pub character: String,
    /// The recipe itself (every option lives in it).
    pub recipe: FileHash,
    /// Every other file the bake of this character read: target (and its buffers and
    /// images), marker map, mocap files.
    pub inputs: Vec<FileHash>,
    /// The files written (the .gltf's .bin included), relative to the lock's folder.
    pub outputs: Vec<FileHash>,
    /// `solve.fast_math`: the outputs came from faer's kernels and their bytes depend on
    /// the CPU (not written when false: the bytes are the same on every CPU).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fast_math: bool,
}

/// Why a character is not up to date.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stale {
    /// No lock, or a lock from another facebake or for another recipe layout.
    NotBaked(String),
    /// An input changed (its path).
    InputChanged(String),
    /// An output is missing or was edited (its path).
    OutputChanged(String),
    /// The recipe changed.
    RecipeChanged,
}

impl std::fmt::Display for Stale {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stale::NotBaked(why) => write!(f, "not baked ({why})"),
            Stale::InputChanged(p) => write!(f, "input changed: {p}"),
            Stale::OutputChanged(p) => write!(f, "output missing or edited: {p}"),
            Stale::RecipeChanged => write!(f, "the recipe changed"),
        }
    }
}

/// SHA-256 of a file (an input or an output), hex, read in pieces: a regular file of at
/// most [`read::OUTPUT`].
pub fn hash_file(path: &Path) -> Result<String> {
    crate::core::hash::hash_file(path, read::OUTPUT).map_err(|e| Error::io(path, e))
}

fn recipe_dir(plan: &Plan) -> PathBuf {
    plan.recipe_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The hashes of a character's inputs, taken before the bake reads them, or of the very
/// bytes it parsed: the recipe and marker files (by the plan), the captures (by their
/// reader, see [`InputHashes::with_read`]). Compared again with [`changed_since`] before
/// anything is written, so a lock never records an input the output was not made from.
#[derive(Debug, Clone)]
pub struct InputHashes {
    character: String,
    recipe: FileHash,
    /// An empty `sha256`: a capture, hashed by its reader as it is parsed.
    inputs: Vec<FileHash>,
    /// The files of `recipe` and `inputs`, in that order.
    files: Vec<PathBuf>,
}

/// Hashes every input of `ch` as it is now, but its captures: their readers hash the
/// bytes they parse (the hashes [`InputHashes::with_read`] takes).
pub fn hash_inputs(plan: &Plan, ch: &CharacterPlan) -> Result<InputHashes> {
    let base = recipe_dir(plan);
    let captures: Vec<&Path> = ch
        .clips
        .iter()
        .map(|&ci| plan.clips[ci].file.as_path())
        .collect();
    let hash = |f: &Path| match plan.read_hashes.get(f) {
        Some(h) => Ok(h.clone()),
        None if captures.contains(&f) => Ok(String::new()),
        None => hash_file(f),
    };
    let files = character_inputs(plan, ch);
    Ok(InputHashes {
        character: ch.name.clone(),
        recipe: FileHash {
            path: relative(&plan.recipe_path, &base),
            sha256: hash(&plan.recipe_path)?,
        },
        inputs: files
            .iter()
            .map(|f| {
                Ok(FileHash {
                    path: relative(f, &base),
                    sha256: hash(f)?,
                })
            })
            .collect::<Result<_>>()?,
        files: std::iter::once(plan.recipe_path.clone())
            .chain(files)
            .collect(),
    })
}

impl InputHashes {
    /// With the captures' hashes of the bytes the bake parsed (`read`: path → SHA-256). A
    /// capture the bake did not read is hashed as it is now.
    pub fn with_read(mut self, read: &BTreeMap<PathBuf, String>) -> Result<Self> {
        for (f, h) in self.files[1..].iter().zip(&mut self.inputs) {
            if h.sha256.is_empty() {
                h.sha256 = match read.get(f) {
                    Some(r) => r.clone(),
                    None => hash_file(f)?,
                };
            }
        }
        Ok(self)
    }
}

/// The first input whose content on disk is no longer what `before` recorded (or that is
/// gone).
pub fn changed_since(before: &InputHashes) -> Option<PathBuf> {
    let hashes = std::iter::once(&before.recipe).chain(&before.inputs);
    before
        .files
        .iter()
        .zip(hashes)
        .find(|(f, h)| hash_file(f).map_or(true, |now| now != h.sha256))
        .map(|(f, _)| f.clone())
}

/// The lock of a bake that read `before` and wrote `outputs` (path and SHA-256, hex).
pub fn lock_for(plan: &Plan, before: &InputHashes, outputs: &[(&Path, String)]) -> Lock {
    Lock {
        facebake: env!("CARGO_PKG_VERSION").into(),
        character: before.character.clone(),
        recipe: before.recipe.clone(),
        inputs: before.inputs.clone(),
        outputs: outputs
            .iter()
            .map(|(p, sha256)| FileHash {
                path: relative(p, &plan.output.dir),
                sha256: sha256.clone(),
            })
            .collect(),
        fast_math: plan.solve.fast_math,
    }
}

/// The bytes of a lock file.
pub fn lock_bytes(lock: &Lock) -> Vec<u8> {
    (serde_json::to_string_pretty(lock).expect("lock serializes") + "\n").into_bytes()
}

/// Compares the lock on disk with the inputs and outputs on disk.
pub fn check(plan: &Plan, ch: &CharacterPlan) -> Result<Option<Stale>> {
    let path = lock_path(plan, ch);
    let Ok(text) = read::read_string(&path, read::TEXT) else {
        return Ok(Some(Stale::NotBaked(format!(
            "no lock file {}",
            path.display()
        ))));
    };
    let Ok(lock) = serde_json::from_str::<Lock>(&text) else {
        return Ok(Some(Stale::NotBaked(format!(
            "unreadable lock file {}",
            path.display()
        ))));
    };
    if lock.facebake != env!("CARGO_PKG_VERSION") {
        return Ok(Some(Stale::NotBaked(format!(
            "baked by facebake {}",
            lock.facebake
        ))));
    }
    let base = recipe_dir(plan);
    if lock.recipe.sha256 != hash_file(&plan.recipe_path)? {
        return Ok(Some(Stale::RecipeChanged));
    }
    let inputs = character_inputs(plan, ch);
    if inputs.len() != lock.inputs.len() {
        return Ok(Some(Stale::NotBaked("the set of inputs changed".into())));
    }
    for (f, h) in inputs.iter().zip(&lock.inputs) {
        let rel = relative(f, &base);
        if rel != h.path || !f.is_file() || hash_file(f)? != h.sha256 {
            return Ok(Some(Stale::InputChanged(f.display().to_string())));
        }
    }
    let outputs = character_outputs(plan, ch);
    if outputs.len() != lock.outputs.len() {
        return Ok(Some(Stale::NotBaked("the output format changed".into())));
    }
    for (f, h) in outputs.iter().zip(&lock.outputs) {
        if !f.is_file() || hash_file(f)? != h.sha256 {
            return Ok(Some(Stale::OutputChanged(f.display().to_string())));
        }
    }
    Ok(None)
}

/// A Make/Ninja depfile: one rule per output, listing every file its bake read (a
/// combined output: every file any of its characters read).
pub fn depfile(plan: &Plan, characters: &[&CharacterPlan]) -> String {
    let esc = |p: &Path| p.display().to_string().replace(' ', "\\ ");
    let mut rules: Vec<(String, Vec<String>)> = Vec::new();
    for ch in characters {
        let mut deps = vec![esc(&plan.recipe_path)];
        deps.extend(character_inputs(plan, ch).iter().map(|p| esc(p)));
        for out in character_outputs(plan, ch) {
            let out = esc(&out);
            match rules.iter_mut().find(|r| r.0 == out) {
                Some((_, have)) => {
                    for d in &deps {
                        if !have.contains(d) {
                            have.push(d.clone());
                        }
                    }
                }
                None => rules.push((out, deps.clone())),
            }
        }
    }
    rules
        .iter()
        .map(|(out, deps)| format!("{out}: {}\n", deps.join(" ")))
        .collect()
}

/// The files of one character's bake, as `facebake inputs` lists them for a build system.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct BuildFiles {
    /// The character's name (`bake --character NAME`).
    pub name: String,
    /// Every file its bake reads: the recipe, then the target (a `.gltf`'s buffers and
    /// images), its marker file and its captures.
    pub inputs: Vec<String>,
    /// Every file its bake writes: its glTF (a `.gltf` with its `.bin`; with
    /// `output.combined` the one combined file), its viewer page, then its lock.
    pub outputs: Vec<String>,
}

/// What `facebake inputs --json` prints: the build actions of a recipe, one per
/// character.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct BuildGraph {
    /// Version of facebake (a lock from another version is stale).
    pub facebake: String,
    /// The recipe, as given.
    pub recipe: String,
    /// The output folder (`--out`, or the recipe's `output.dir` against its folder).
    pub out: String,
    /// `output.combined`: the stem of the one file every character is written into (then
    /// the recipe is one action: bake it without `--character`).
    pub combined: Option<String>,
    /// The characters asked for, in recipe order.
    pub characters: Vec<BuildFiles>,
}

/// The inputs and outputs of each of `characters`. Paths are the recipe's (and `--out`'s)
/// as given, joined and with `.` and `name/..` removed: relative to the working folder
/// when those are relative, absolute when they are.
pub fn build_graph(plan: &Plan, characters: &[&CharacterPlan]) -> BuildGraph {
    let show = |p: &Path| crate::core::paths::normalize(p).display().to_string();
    BuildGraph {
        facebake: env!("CARGO_PKG_VERSION").into(),
        recipe: show(&plan.recipe_path),
        out: show(&plan.output.dir),
        combined: plan.output.combined.clone(),
        characters: characters
            .iter()
            .map(|ch| BuildFiles {
                name: ch.name.clone(),
                inputs: std::iter::once(plan.recipe_path.clone())
                    .chain(character_inputs(plan, ch))
                    .map(|p| show(&p))
                    .collect(),
                outputs: character_outputs(plan, ch)
                    .into_iter()
                    .chain([lock_path(plan, ch)])
                    .map(|p| show(&p))
                    .collect(),
            })
            .collect(),
    }
}

impl BuildGraph {
    /// One path a line, grouped by character: `NAME:`, then `  input PATH` and
    /// `  output PATH` lines.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for c in &self.characters {
            s += &format!("{}:\n", c.name);
            for p in &c.inputs {
                s += &format!("  input {p}\n");
            }
            for p in &c.outputs {
                s += &format!("  output {p}\n");
            }
        }
        s
    }
}

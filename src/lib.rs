//! facebake: a glTF asset baker for facial expression cloning.
//!
//! A YAML recipe names target characters, marker maps and motion-capture clips. The baker
//! cleans the mocap, maps marker displacements onto each target, deforms the target by
//! Laplacian deformation with soft constraints (mean-value weights by default, as in
//! Zhang et al. 2016; uniform, cotangent and RBF as baselines), and writes glTF 2.0 files
//! with morph targets and weights animations.
//!
//! The source is laid out in layers, each folder a stage that only uses the ones before
//! it (plain data between stages; only the readers, the lock files and the writers touch
//! files; `tests/layers.rs` checks the rule):
//!
//! `core` → `io` (mesh and capture readers) → `clean` → `retarget` → `solve` → `morph`
//! → `export` → `pipeline` (recipe, plan, bake, lock files, report) → `tools` (eval,
//! bench, init, inspect, markers, preview, fixtures).

// Numeric loops over coordinates and matrix entries read best with indices.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod clean;
pub mod core;
pub mod export;
pub mod io;
pub mod morph;
pub mod pipeline;
pub mod retarget;
pub mod solve;
/// The commands beside `bake` (eval, bench, init, inspect, markers, fixtures): reached
/// through the `facebake` binary and used by the tests; not part of the library's API.
#[doc(hidden)]
pub mod tools;

/// The library in a few names: load a recipe, bake it, read what it reports.
///
/// ```no_run
/// let plan = facebake::Plan::load("recipes/demo.yaml".as_ref(), None)?;
/// let report = facebake::bake(&plan)?;
/// print!("{}", report.summary());
/// # Ok::<(), facebake::Error>(())
/// ```
pub use crate::core::error::{Error, Result};
pub use crate::io::mesh::gltf_load::{TargetAsset, load as read_target};
pub use crate::io::mocap::{MarkerClip, load as read_capture};
pub use crate::pipeline::bake::{BakeOptions, BakedCharacter, bake, bake_in_memory, bake_with};
pub use crate::pipeline::recipe::plan::Plan;
pub use crate::pipeline::report::{BakeReport, CharacterReport, ClipReport};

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
pub mod tools;

pub use crate::core::error::{Error, Result};

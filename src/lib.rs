//! facebake: a glTF asset baker for facial expression cloning.
//!
//! A YAML recipe names target characters, marker maps and motion-capture clips. The baker
//! cleans the mocap, maps marker displacements onto each target, deforms the target by
//! Laplacian deformation with soft constraints (mean-value weights by default, as in
//! Zhang et al. 2016; uniform, cotangent and RBF as baselines), and writes glTF 2.0 files
//! with morph targets and weights animations.
//!
//! Pipeline (plain data between stages; only loaders and writers touch files):
//! `recipe` → `mesh` + `mocap` → `clean` → `retarget` → `laplacian` → `solve` / `rbf`
//! → `basis` → `morph` → `export`, orchestrated by `bake`.

// Numeric loops over coordinates and matrix entries read best with indices.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bake;
pub mod bake_case;
pub mod basis;
pub mod bench;
pub mod clean;
pub mod compact;
pub mod deform;
pub mod deltas;
pub mod error;
pub mod eval;
pub mod export;
pub mod fixtures;
pub mod fixtures_rig;
pub mod geom;
pub mod head;
pub mod incompressible;
pub mod init;
pub mod inspect;
pub mod jaw_bulge;
pub mod laplacian;
pub mod manifest;
pub mod markers;
pub mod mesh;
pub mod mocap;
pub mod morph;
pub mod normalize;
pub mod ordering;
pub mod preview;
pub mod progress;
pub mod rbf;
pub mod recipe;
pub mod report;
pub mod retarget;
pub mod scatter;
pub mod solve;
pub mod tree_llt;

pub use error::{Error, Result};

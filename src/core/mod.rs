//! The bottom layer: what every stage shares and nothing above it defines. Errors, small
//! vector maths and rigid fits, shortest paths over a mesh's edges, plain-text helpers for messages, ARKit shape names, content hashing, path
//! handling and bounded reading of input files. Takes nothing from the rest of the crate.

pub mod arkit;
pub mod edge_paths;
pub mod error;
pub mod geom;
pub mod hash;
pub mod memory;
pub mod paths;
pub mod raster;
pub mod read;
pub mod text;

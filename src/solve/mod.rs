//! The solve: a welded target mesh and its marker constraints in, a response basis out
//! (`B`, #V × #M: the mesh's motion for a unit motion of each marker), and the shapes
//! refined past the markers. Laplacians (`laplacian`), the fill-reducing ordering and the
//! supernodal Cholesky factorization and its solves (`ordering`, `tree_llt`, `tree_solve`,
//! `deformer`), the fixed-order dense kernels and their SIMD families (`dense`, `simd`), the response
//! basis and its per-frame product (`basis`), RBF cloning (`rbf`), the recipe's clone set-up
//! (`deform`, with the lips' own terms in `lip_pull`) and the refinements (`incompressible`,
//! `jaw_bulge`).

pub mod basis;
pub mod deform;
pub mod deformer;
pub mod dense;
pub mod incompressible;
pub mod jacobi;
pub mod jaw_bulge;
pub mod laplacian;
pub mod lip_pull;
pub mod lu;
pub mod ordering;
pub mod rbf;
pub mod simd;
pub mod tree_llt;
pub mod tree_solve;

pub use deformer::*;

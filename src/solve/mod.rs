//! The solve: a welded target mesh and its marker constraints in, a response basis out
//! (`B`, #V × #M: the mesh's motion for a unit motion of each marker), and the shapes
//! refined past the markers. Laplacians (`laplacian`), the fill-reducing ordering and the
//! supernodal Cholesky factorization (`ordering`, `tree_llt`, `deformer`), the response
//! basis and its per-frame product (`basis`), RBF cloning (`rbf`), the recipe's clone set-up
//! (`deform`) and the refinements (`incompressible`, `jaw_bulge`).

pub mod basis;
pub mod deform;
pub mod deformer;
pub mod incompressible;
pub mod jaw_bulge;
pub mod laplacian;
pub mod ordering;
pub mod rbf;
pub mod tree_llt;

pub use deformer::*;

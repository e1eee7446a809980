//! The commands beside `bake`, built on the pipeline: `eval` (fidelity against ground
//! truth, capture contact sheets), `bench` (timings against the Python peer, bake cases),
//! `init` (a starter recipe), `inspect` (a mocap or glTF file summarised), `markers` (map
//! fitting and checks), `preview` (the software renderer behind the pictures), and the
//! generated demo `fixtures` and multi-primitive test rig (`fixtures_rig`).

pub mod bench;
pub mod eval;
pub mod fixtures;
pub mod fixtures_rig;
#[doc(hidden)]
pub mod fuzz;
pub mod init;
pub mod inspect;
pub mod markers;
pub mod preview;
pub mod view;

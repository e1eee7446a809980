//! The one integration-test binary (ripgrep style): each module is a topic.

mod util;

// The solver's mathematical promises on small generated meshes.
mod solve;
// The refinements on the plain solve: the RBF prior, the rotation-aware step.
mod refine;
// Mocap readers (TRC, C3D, CSV) on real and generated files, and their failure modes.
mod mocap;
// Weight takes (Live Link Face CSV) read and played on ARKit-named targets.
mod takes;
// Eyes: the eyeLook targets turn eyeball nodes; a take's eye angles do not turn them twice.
mod eyes;
// Recipe → glTF on the project's own demo fixtures: outputs, determinism, errors.
mod bake;
// The command line: exit codes and messages.
mod cli;
// facebake eval: cloning measured against ground truth (generated, and ICT-FaceKit).
mod eval;
// facebake eval on a capture recipe: every method on a real capture, as a contact sheet.
mod capture_sheet;
// facebake markers: fitted maps, maps from glTF nodes, region checks, previews.
mod markers;
// retarget::correspond: dense correspondence from a few landmarks.
mod correspond;
// Real captures and meshes from ../shared/data (skipped, with a note, when absent).
mod real_data;
// Real glTF clients: Khronos validator, three.js, Blender (skipped when not installed,
// required in CI via FACEBAKE_REQUIRE_CLIENTS=1).
mod clients;
// Faults during a bake: kill -9 while writing, read-only folder, full disk, inputs
// edited mid-bake, one output named twice.
mod faults;
// facebake init: starter recipes that check.
mod init;
// Production meshes: several primitives and meshes, roles, node transforms, defects.
mod meshes;
// output.combined: every character in one file.
mod combined;
// One build action per character: bake --character, facebake inputs, Ninja; finished
// characters kept when another fails.
mod build_actions;
// output.compress (EXT_meshopt_compression) and output.viewer (the page beside a bake).
mod compress;
// The recipe's JSON Schema: generated, checked in, in agreement with the parser.
mod schema;
// Hostile glTF: invalid indices and enums are errors naming the file and place, not panics.
mod hostile;
mod hostile_files;
// The source layout: no file imports from a layer above it, no import cycles.
mod layers;
// The same bytes with every SIMD kernel family (FACEBAKE_SIMD).
mod simd;
// Template expression sets: a template face's shapes cloned onto a character.
mod template;
// Hostile files: short rows, many names, columns and groups, deep nesting (issue 28).
mod hostile_readers;

//! Any bytes into the glTF/GLB loader and inspect's summary: a value or an error, never a
//! panic, a hang or a huge allocation (facebake::tools::fuzz::gltf, docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::gltf(data));

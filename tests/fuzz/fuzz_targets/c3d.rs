//! Any bytes into the C3D reader: a value or an error, never a panic, a hang or a huge
//! allocation (facebake::tools::fuzz::c3d, docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::c3d(data));

//! Any bytes into the OBJ loader (parse, triangulate, weld, check): a value or an error,
//! never a panic, a hang or a huge allocation (facebake::tools::fuzz::obj,
//! docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::obj(data));

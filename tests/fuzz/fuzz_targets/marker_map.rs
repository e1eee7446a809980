//! Any text into the marker-map and points-file parsers: a value or an error, never a
//! panic, a hang or a huge allocation (facebake::tools::fuzz::marker_map, docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::marker_map(data));

//! Any bytes into the Live Link Face take reader; the first byte picks whether the
//! timecode rate is given: a take or an error, never a panic, a hang or a huge allocation
//! (facebake::tools::fuzz::livelink, docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::livelink(data));

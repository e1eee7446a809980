//! Any bytes into the TRC reader (as facebake reads them: lossy UTF-8): a value or an
//! error, never a panic, a hang or a huge allocation (facebake::tools::fuzz::trc,
//! docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::trc(data));

//! Any text into the bake recipe's parser and resolver: a value or an error, never a panic,
//! a hang or a huge allocation (facebake::tools::fuzz::recipe, docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::recipe(data));

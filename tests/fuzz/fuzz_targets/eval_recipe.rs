//! Any text into the eval and capture recipe parsers: a value or an error, never a panic, a
//! hang or a huge allocation (facebake::tools::fuzz::eval_recipe, docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::eval_recipe(data));

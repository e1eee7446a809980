//! Any bytes into the CSV reader; the first byte picks the options (separator, rate, unit,
//! label column) so that every header shape reaches the data rows: a value or an error,
//! never a panic, a hang or a huge allocation (facebake::tools::fuzz::csv,
//! docs/fuzzing.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| facebake::tools::fuzz::csv(data));

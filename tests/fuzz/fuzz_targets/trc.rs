//! Any bytes into the TRC reader: it must return a clip or an error, never panic or hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(clip) = facebake::io::mocap::trc::parse(text) {
            assert_eq!(clip.positions.len(), clip.present.len());
        }
    }
});

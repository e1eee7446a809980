//! Any bytes into the C3D reader: a clip or an error, never a panic, a hang or a huge
//! allocation from a lying header.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(clip) = facebake::io::mocap::c3d::parse(data) {
        assert_eq!(clip.positions.len(), clip.present.len());
    }
});

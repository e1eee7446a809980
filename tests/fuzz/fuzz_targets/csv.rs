//! Any text into the CSV reader, with a rate so that files without a time column load.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let opts = facebake::io::mocap::csv::CsvOptions {
            rate_hz: Some(60.0),
            label_column: Some("label".into()),
            ..Default::default()
        };
        let _ = facebake::io::mocap::csv::parse(text, &opts);
    }
});

//! The demonstration reader (`parse_demo`) on arbitrary text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = pbd_learn::parse_demo(text, "fuzz.demo");
    }
});

//! The scenario TOML (`Config::from_toml`, also what `ctl load` reads) on arbitrary text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = pbd_rt_ctrl::config::Config::from_toml(text, "fuzz.toml");
    }
});

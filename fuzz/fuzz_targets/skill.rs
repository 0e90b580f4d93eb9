//! The skill-file loaders: `Skill::from_json` (pbd-learn) and the player's
//! `PlaySkill::from_json` (pbd-ctrl mode play, for the embedded robot's joints) on arbitrary
//! text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = pbd_learn::Skill::from_json(text);
        let _ = pbd_rt_ctrl::controller::PlaySkill::from_json(
            text,
            &pbd_rt_ctrl::controller::WIRE_JOINTS,
        );
    }
});

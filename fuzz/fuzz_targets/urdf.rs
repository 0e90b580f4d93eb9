//! The URDF loader (`Model::from_urdf_str`) on arbitrary text; a model that loads must also
//! survive the algorithms at the zero and a mid-range configuration.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pbd_dualarm::{crba, forward_kinematics, Data, Model};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for (a, b) in [("left_tcp", "right_tcp"), ("arm_a_tcp", "arm_b_tcp")] {
        if let Ok(model) = Model::from_urdf_str(text, a, b) {
            let mut d = Data::new(&model);
            for v in [0.0, 0.3] {
                let q = vec![v; model.nv()];
                let _ = forward_kinematics(&model, &mut d, &q);
                let _ = crba(&model, &mut d, &q);
            }
        }
    }
});

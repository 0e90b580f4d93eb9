//! The DMP and phase-signal loaders on arbitrary text. A DMP that loads rolls out: every step
//! the DMP accepts leaves a finite state (the loader's bounds promise that).
#![no_main]
use libfuzzer_sys::fuzz_target;
use pbd_dmp::{BimanualDmp, CartesianDmp, Dmp, PhaseSignal, TransformationSystem, VectorDmp};

fn roll<S: TransformationSystem>(dmp: &Dmp<S>) {
    let mut state = dmp.start_state();
    for (i, nu) in [1.0, 1.0, 3.0, -1.0, 0.0, -2.0].into_iter().enumerate() {
        if dmp.step(&mut state, 5e-4 * (i + 1) as f64, nu).is_ok() {
            let s = format!("{:?}", state.system());
            assert!(
                state.phase().is_finite() && !s.contains("NaN") && !s.contains("inf"),
                "step {i} accepted but the state is not finite: {s}"
            );
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(d) = BimanualDmp::from_json(text) {
        roll(&d);
    }
    if let Ok(d) = CartesianDmp::from_json(text) {
        roll(&d);
    }
    if let Ok(d) = VectorDmp::from_json(text) {
        roll(&d);
    }
    if let Ok(p) = PhaseSignal::from_json(text) {
        for x in [1.0, 0.5, 1e-3, 0.0] {
            let _ = p.eval(x);
        }
    }
});

//! `Dmp::step` and `PhaseSignal::eval_into` never touch the heap: a counting global
//! allocator sees zero allocations across thousands of steps, direction switches included.

mod common;

use counting_alloc::{counted, so_far, Counting};
use pbd_dmp::{cartesian_samples, BimanualDmp, DmpSettings, PhaseSignal};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_does_not_allocate() {
    let (t, p, q) = common::smooth_demo(2.0, 500.0);
    let samples = cartesian_samples(&p, &q).unwrap();
    let pairs: Vec<_> = samples.iter().map(|s| (s.clone(), s.clone())).collect();
    let settings = DmpSettings::default();
    let dmp = BimanualDmp::fit(settings, &t, &pairs).unwrap();
    let nu = PhaseSignal::constant(&settings, &[1.2]).unwrap();
    let mut state = dmp.start_state();
    let mut scratch = vec![0.0; nu.n_basis()];
    let mut out = [0.0];

    let ((), allocations) = counted(|| {
        for k in 0..20_000 {
            nu.eval_into(state.phase(), &mut scratch, &mut out).unwrap();
            // forward, stop, backward, forward again: every switch path is exercised
            let sign = match (k / 1500) % 4 {
                0 | 3 => 1.0,
                1 => 0.0,
                _ => -1.0,
            };
            dmp.step(&mut state, 0.0005, sign * out[0]).unwrap();
        }
    });
    // the counter itself works: an allocation on this thread is seen
    let ((), probe) = counted(|| {
        let before = so_far();
        std::hint::black_box(vec![0u8; 16]);
        assert_eq!(so_far(), before + 1);
    });
    assert_eq!(probe, 1);
    assert_eq!(allocations, 0, "the 2 kHz path allocated");
}

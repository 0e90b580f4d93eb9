//! Insertion-point errors of the skill learned from synthetic demo sets (the embedded seed
//! 2026 set and a few others): `cargo run --release -p pbd-learn --example orientation_errors`.

use pbd_learn::evaluate::{insertion_errors, PoseError};
use pbd_learn::pipeline::{align, encode, nominal, observe_demo, segment, smooth, LearnSettings};
use pbd_learn::synth::{generate, SynthSettings};

fn show(e: &Option<PoseError>) -> String {
    match e {
        Some(e) => format!(
            "abs {:5.1} mm {:5.1} deg  rel {:5.1} mm {:5.1} deg  TCP L {:5.1} mm {:5.1} deg  R {:5.1} mm {:5.1} deg",
            e.absolute_position * 1e3,
            e.absolute_orientation_deg,
            e.relative_position * 1e3,
            e.relative_orientation_deg,
            e.arm_position[0] * 1e3,
            e.arm_orientation_deg[0],
            e.arm_position[1] * 1e3,
            e.arm_orientation_deg[1],
        ),
        None => "missing".into(),
    }
}

fn main() {
    let s = LearnSettings::default();
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let seeds = if seeds.is_empty() { vec![2026, 1, 2, 3, 5] } else { seeds };
    for seed in seeds {
        let set = generate(seed, &SynthSettings::default());
        let obs: Vec<_> = set
            .demos
            .iter()
            .map(|d| observe_demo(d, &s).unwrap())
            .collect();
        let al = align(&obs, &s).unwrap();
        let sm = smooth(&nominal(&al, &s).unwrap(), s.smoothing);
        let seg = segment(&sm, &s, pbd_dmp::DmpSettings::default().alpha_x);
        let dmp = encode(&sm, &s).unwrap();
        let e = insertion_errors(&dmp, &seg, &set.task).unwrap();
        println!("seed {seed:5}  relative insertion: {}", show(&e.relative_insertion));
        println!("seed {seed:5}  absolute insertion: {}", show(&e.absolute_insertion));
    }
}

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
    for hands in [false, true] {
        println!(
            "hand points {}",
            if hands { "used" } else { "ignored (before)" }
        );
        run(&LearnSettings::default().with_hand_points(hands));
    }
}

fn run(s: &LearnSettings) {
    let mut s = *s;
    if let Some(v) = std::env::var("RS").ok().and_then(|v| v.parse().ok()) {
        s.hand_rotation_smoothing = v;
    }
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let seeds = if seeds.is_empty() {
        vec![2026, 1, 2, 3, 5]
    } else {
        seeds
    };
    for seed in seeds {
        let set = generate(seed, &SynthSettings::default());
        let s = s.for_demos(&set.demos);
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
        if std::env::var("SPEEDS").is_ok() {
            let h = smooth(&sm, s.segmentation_smoothing);
            let v = pbd_learn::pipeline::speeds(&h);
            for (k, x) in v.iter().enumerate().step_by(3) {
                println!(
                    "    t {:5.2}  pa {:6.3} pr {:6.3} w {:6.3}",
                    h.times[k], x[0], x[1], x[2]
                );
            }
        }
        let labels: Vec<&str> = seg.iter().map(|g| g.label.as_str()).collect();
        if labels != pbd_learn::synth::TASK_LABELS {
            println!("seed {seed:5}  labels {labels:?}");
        }
        if std::env::var("SEGMENTS").is_ok() {
            for g in &seg {
                println!("    {:<20} {:6.2} .. {:6.2}", g.label, g.t_start, g.t_end);
            }
        }
        println!(
            "seed {seed:5}  relative insertion: {}",
            show(&e.relative_insertion)
        );
        println!(
            "seed {seed:5}  absolute insertion: {}",
            show(&e.absolute_insertion)
        );
    }
}

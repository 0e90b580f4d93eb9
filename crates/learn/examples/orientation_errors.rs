//! Insertion-point errors of the skill learned from synthetic demo sets (the embedded seed
//! 2026 set and a few others), with the hand points' orientations used and ignored:
//! `cargo run --release -p pbd-learn --example orientation_errors [SEED ...]`.

use pbd_learn::config::ConfigSettings;
use pbd_learn::evaluate::{insertion_errors, PoseError};
use pbd_learn::pipeline::LearnSettings;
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
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let seeds = if seeds.is_empty() {
        vec![2026, 1, 2, 3, 5]
    } else {
        seeds
    };
    let model = pbd_learn::embedded::default_model().expect("the default robot model loads");
    for hands in [false, true] {
        println!(
            "hand points {}",
            if hands { "used" } else { "ignored (before)" }
        );
        let settings = LearnSettings::default().with_hand_points(hands);
        for &seed in &seeds {
            let set = generate(seed, &SynthSettings::default());
            let l = pbd_learn::learn(
                &set.demos,
                &settings,
                &ConfigSettings::default(),
                &model,
                "lwr",
                &mut |_, _, _| {},
            )
            .expect("the synthetic set learns");
            let labels: Vec<&str> = l.skill.segments.iter().map(|g| g.label.as_str()).collect();
            if labels != pbd_learn::synth::TASK_LABELS {
                println!("seed {seed:5}  labels {labels:?}");
            }
            let e = insertion_errors(&l.skill.dmp, &l.skill.segments, &set.task).expect("scored");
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
}

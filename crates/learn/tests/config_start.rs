//! The configuration search's initial configuration is already at rest in the task's null
//! space, so the posture path a playback follows (and whose joint speeds cap `nu`,
//! docs/playback.md) has no start-up transient.

use pbd_dualarm::{cooperative_jacobians, Data};
use pbd_learn::config::{optimise, track_from, ConfigSettings, HOME_Q};

/// Largest joint change between two samples of a tracked joint path (rad).
fn largest_step(trajectory: &[Vec<f64>]) -> f64 {
    trajectory
        .windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn a_task_that_stands_still_gets_a_posture_path_without_a_start_up_transient() {
    let model = pbd_learn::embedded::default_model().unwrap();
    let s = ConfigSettings::default();
    let mut data = Data::new(&model);
    cooperative_jacobians(&model, &mut data, &HOME_Q).unwrap();
    // 3 s of the task at the plant's home pose; at 10 samples per second 0.01 rad per sample
    // is 0.1 rad/s of joint speed at the task's nominal pace (the joint centring of the
    // null space drifts at a few mrad per sample; without the rest at the start the first
    // samples moved the torso by up to 0.29 rad each)
    let path = vec![data.coop.arm_pose; (3.0 * s.path_rate) as usize];
    let bound = 0.01;
    let r = optimise(&model, &path, &s, |_, _| {}).unwrap();
    let chosen = largest_step(&r.chosen.trajectory);
    assert!(chosen < bound, "the chosen posture path steps {chosen} rad");
    // every torso angle of the grid, the ones far off centre too
    for torso in &s.torso_grid {
        let mut seed = HOME_Q.to_vec();
        seed[0] = *torso;
        let rep = track_from(&model, &seed, &path, &s, false).unwrap();
        let step = largest_step(&rep.trajectory);
        assert!(
            step < bound,
            "from torso {torso}: the posture path steps {step} rad"
        );
    }
}

//! Orientation paths that turn more than 180 degrees (start to goal about a fixed axis): the
//! goal error is continued beyond pi, so the SS-DMP reproduces the path between start and
//! goal, forward and after a reversal, whatever the demonstration's quaternion signs.

mod common;

use common::min_jerk;
use nalgebra::Vector3;
use pbd_dmp::{cartesian_pose, cartesian_samples, unwrap_rotation, CartesianDmp, DmpSettings};
use pbd_quat::{rotation_error, Quat};

const DT: f64 = 0.001;

/// A rotation by `degrees` about a tilted fixed axis over 2 s (minimum jerk), the position
/// still; every other quaternion negated (the same rotations).
fn turn(degrees: f64) -> (Vec<f64>, Vec<Vector3<f64>>, Vec<Quat>) {
    let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
    let q0 = Quat::from_rotation_vector(&Vector3::new(0.2, 0.1, -0.3));
    let n = 1001;
    let t: Vec<f64> = (0..n).map(|k| 2.0 * k as f64 / (n - 1) as f64).collect();
    let q: Vec<Quat> = t
        .iter()
        .enumerate()
        .map(|(k, &tk)| {
            let r = Quat::from_rotation_vector(&(axis * degrees.to_radians() * min_jerk(tk / 2.0)));
            let q = r * q0;
            if k % 2 == 1 {
                q.negated()
            } else {
                q
            }
        })
        .collect();
    (t, vec![Vector3::zeros(); n], q)
}

fn fit(degrees: f64) -> (CartesianDmp, Vec<Quat>) {
    let (t, p, q) = turn(degrees);
    let dmp = CartesianDmp::fit(
        DmpSettings::default(),
        &t,
        &cartesian_samples(&p, &q).unwrap(),
    )
    .unwrap();
    (dmp, q)
}

#[test]
fn turns_beyond_180_degrees_are_reproduced_within_a_degree() {
    for degrees in [90.0, 190.0, 220.0, 300.0, 400.0] {
        let (dmp, q) = fit(degrees);
        let rollout = dmp.rollout(DT, &vec![1.0; q.len() - 1 + 3000]).unwrap();
        let worst = q
            .iter()
            .enumerate()
            .map(|(k, qk)| rotation_error(qk, &cartesian_pose(&rollout[2 * k].1).1).norm())
            .fold(0.0f64, f64::max)
            .to_degrees();
        // the demo's samples are 2 ms apart, the rollout's 1 ms
        let end = rotation_error(
            q.last().unwrap(),
            &cartesian_pose(&rollout.last().unwrap().1).1,
        )
        .norm()
        .to_degrees();
        println!("{degrees} deg: worst {worst:.3} deg along the path, {end:.4} deg at the end");
        assert!(
            worst < 1.0,
            "{degrees} deg turn: {worst} deg off the demonstration"
        );
        assert!(end < 0.05, "{degrees} deg turn ends {end} deg off the goal");
    }
}

#[test]
fn a_reversal_halfway_along_a_300_degree_turn_returns_to_the_start() {
    let (dmp, q) = fit(300.0);
    let mut state = dmp.start_state();
    let half = (dmp.tau() * 2.0f64.ln() / dmp.settings().alpha_x / DT).round() as usize;
    for _ in 0..half {
        dmp.step(&mut state, DT, 1.0).unwrap();
    }
    let mut worst_step = 0.0f64;
    for _ in 0..4000 {
        let before = cartesian_pose(state.system()).1;
        dmp.step(&mut state, DT, -1.0).unwrap();
        worst_step =
            worst_step.max(rotation_error(&cartesian_pose(state.system()).1, &before).norm());
    }
    let back = rotation_error(&q[0], &cartesian_pose(state.system()).1)
        .norm()
        .to_degrees();
    println!(
        "back at the start: {back:.4} deg; largest step {:.3} deg",
        worst_step.to_degrees()
    );
    assert!(back < 0.1, "{back} deg from the start");
    // no jump at the switch: no step much larger than the path's own (300 deg over 2 s peaks
    // at about 0.28 deg per ms)
    assert!(
        worst_step.to_degrees() < 0.5,
        "{} deg in one step",
        worst_step.to_degrees()
    );
}

#[test]
fn unwrapping_picks_the_nearest_representative_of_the_rotation() {
    let axis = Vector3::new(0.0, 0.6, 0.8);
    let e = axis * 0.5;
    assert!((unwrap_rotation(&e, &Vector3::zeros()) - e).norm() < 1e-15);
    // the same rotation as a turn of 0.5 - 2 pi the other way round, beyond pi
    let far = axis * (0.5 - std::f64::consts::TAU);
    assert!((unwrap_rotation(&e, &(axis * -5.5)) - far).norm() < 1e-12);
    assert!(
        (unwrap_rotation(&-e, &(axis * 5.9)) - axis * (std::f64::consts::TAU - 0.5)).norm() < 1e-12
    );
    // a zero error next to a reference of almost a full turn: the full turn
    let full = unwrap_rotation(&Vector3::zeros(), &(axis * 6.0));
    assert!((full - axis * std::f64::consts::TAU).norm() < 1e-12);
}

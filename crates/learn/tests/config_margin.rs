//! The configuration search on a task that must pass close to a joint limit.

use pbd_dualarm::{cooperative_jacobians, Data, Pose};
use pbd_learn::config::{optimise, ConfigSettings, HOME_Q, SEARCH_MARGIN_FALLBACK};

/// Both TCP poses along a joint path that sweeps left joint 2 alone from its home value to
/// `inside_deg` inside its lower limit, and the joint's index.
fn path_to_the_limit(model: &pbd_dualarm::Model, inside_deg: f64) -> (Vec<[Pose; 2]>, usize) {
    let j2 = model.joint_index("left_joint_2").unwrap();
    let lo = model.joints[j2].lower;
    let goal = lo + inside_deg.to_radians();
    let mut data = Data::new(model);
    let n = 40;
    let path = (0..=n)
        .map(|k| {
            let u = k as f64 / n as f64;
            let mut q = HOME_Q.to_vec();
            q[j2] = HOME_Q[j2] + u * (goal - HOME_Q[j2]);
            cooperative_jacobians(model, &mut data, &q).unwrap();
            data.coop.arm_pose
        })
        .collect();
    (path, j2)
}

#[test]
fn a_task_close_to_a_limit_is_followed_at_a_smaller_margin() {
    let model = pbd_learn::embedded::default_model().unwrap();
    let s = ConfigSettings::default();
    let tracks = |r: &pbd_learn::config::ConfigResult| {
        r.chosen.max_position_error <= s.max_position_error
            && r.chosen.max_orientation_error_deg <= s.max_orientation_error_deg
    };
    // 10 deg inside the limit: the default margin (6 deg) holds, one pass of candidates
    let (path, _) = path_to_the_limit(&model, 10.0);
    let mut calls = Vec::new();
    let r = optimise(&model, &path, &s, |d, n| calls.push((d, n))).unwrap();
    assert_eq!(r.margin_deg, s.margin_deg);
    assert!(r.feasible > 0 && tracks(&r), "{r:?}");
    assert_eq!(calls.last(), Some(&(r.candidates, r.candidates)));
    // 1 deg inside: no candidate follows the task 6 deg off the limit, so the search runs
    // again at half the margin and follows it there, still inside the limits
    let (path, j2) = path_to_the_limit(&model, 1.0);
    let mut calls = Vec::new();
    let r = optimise(&model, &path, &s, |d, n| calls.push((d, n))).unwrap();
    assert!(r.margin_deg < s.margin_deg, "margin {}", r.margin_deg);
    assert!(r.feasible > 0 && tracks(&r), "{r:?}");
    assert!(
        r.chosen.min_limit_margin_deg >= 0.0,
        "{}",
        r.chosen.min_limit_margin_deg
    );
    assert_eq!(r.chosen.tightest_joint, model.joints[j2].name);
    let passes = 1 + SEARCH_MARGIN_FALLBACK
        .iter()
        .position(|f| f * s.margin_deg == r.margin_deg)
        .unwrap();
    assert_eq!(
        calls.last(),
        Some(&(passes * r.candidates, passes * r.candidates))
    );
    // and a skill says so
    let ic = pbd_learn::skill::InitialConfiguration::from_result(&r, &s, Vec::new());
    assert_eq!(ic.search_margin_deg, Some(r.margin_deg));
}

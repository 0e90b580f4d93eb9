//! The acceptance numbers of the foundation issue, against the demonstrated trajectory.

mod common;

use common::{fit_smooth_demo, smooth_demo};
use nalgebra::Vector3;
use pbd_dmp::{
    cartesian_pose, cartesian_samples, CartesianDmp, Direction, DmpError, DmpSettings, PhaseSignal,
    TransformationSystem,
};
use pbd_quat::{rotation_error, Quat};

const DT: f64 = 0.001;

fn pose_errors(a: &(Vector3<f64>, Quat), b: &(Vector3<f64>, Quat)) -> (f64, f64) {
    ((a.0 - b.0).norm(), rotation_error(&a.1, &b.1).norm())
}

#[test]
fn reproduces_the_demo_and_converges_to_the_goal() {
    let (dmp, _t, p, q) = fit_smooth_demo(DmpSettings::default().with_basis(50));
    let n = p.len();
    let rollout = dmp.rollout(DT, &vec![1.0; n - 1 + 6000]).unwrap();
    let (mut se_p, mut se_q) = (0.0, 0.0);
    for k in 0..n {
        let (ep, eq) = pose_errors(&cartesian_pose(&rollout[k].1), &(p[k], q[k]));
        se_p += ep * ep;
        se_q += eq * eq;
    }
    let rmse_p = (se_p / n as f64).sqrt();
    let rmse_q = (se_q / n as f64).sqrt().to_degrees();
    println!(
        "position RMSE {:.4} mm, orientation RMSE {:.4} deg",
        rmse_p * 1e3,
        rmse_q
    );
    assert!(rmse_p <= 0.5e-3, "position RMSE {rmse_p}");
    assert!(rmse_q <= 0.2, "orientation RMSE {rmse_q} deg");
    // 6 s after the end of the demo the phase has decayed: at rest on the goal
    let (phase, last) = rollout.last().unwrap();
    assert!(*phase < 1e-3);
    let (ep, eq) = pose_errors(&cartesian_pose(last), &(p[n - 1], q[n - 1]));
    println!("final error {:.5} mm, {:.5} deg", ep * 1e3, eq.to_degrees());
    assert!(ep <= 0.1e-3, "final position error {ep}");
    assert!(eq.to_degrees() <= 0.05, "final orientation error {eq}");
}

#[test]
fn double_speed_follows_the_same_path_in_half_the_time() {
    let (dmp, _, p, _) = fit_smooth_demo(DmpSettings::default());
    let n = p.len() - 1; // 2000 steps = 2 s at nu = 1
    let slow = dmp.rollout(DT, &vec![1.0; n]).unwrap();
    let fast = dmp.rollout(DT, &vec![2.0; n / 2]).unwrap();
    let mut worst: f64 = 0.0;
    for (k, (x, s)) in fast.iter().enumerate() {
        let (xs, ss) = &slow[2 * k];
        assert!((x - xs).abs() <= 1e-12 * xs, "phases must match");
        worst = worst.max(pose_errors(&cartesian_pose(s), &cartesian_pose(ss)).0);
    }
    println!("max deviation at matched phase {:.4} mm", worst * 1e3);
    assert!(worst <= 0.5e-3);
    // half the time: after 1 s at nu = 2 the phase is at the demo's end
    assert!((fast.last().unwrap().0 - dmp.final_phase()).abs() < 1e-12);
}

#[test]
fn zero_speed_holds_the_pose_exactly() {
    let (dmp, ..) = fit_smooth_demo(DmpSettings::default());
    let mut state = dmp.start_state();
    for _ in 0..700 {
        dmp.step(&mut state, DT, 1.0).unwrap();
    }
    let before = state.clone();
    for _ in 0..500 {
        dmp.step(&mut state, DT, 0.0).unwrap();
    }
    assert_eq!(state.phase(), before.phase());
    assert_eq!(state.system(), before.system());
}

/// Distance from `x` to the demonstrated path (the polyline through `path`).
fn path_distance(x: &Vector3<f64>, path: &[Vector3<f64>]) -> f64 {
    path.windows(2)
        .map(|w| {
            let d = w[1] - w[0];
            let u = if d.norm_squared() > 0.0 {
                ((x - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (x - (w[0] + u * d)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Drives the DMP with a sequence of `(nu, steps)` legs and returns the largest step
/// displacement, the largest excess of a switch step's displacement over the step before it
/// (a jump), the largest distance from the demonstrated path, and the final state.
fn drive(
    dmp: &CartesianDmp,
    legs: &[(f64, usize)],
    path: &[Vector3<f64>],
) -> (f64, f64, f64, pbd_dmp::DmpState<pbd_dmp::CartesianSystem>) {
    let mut state = dmp.start_state();
    let (mut largest_step, mut worst_jump, mut worst_off_path) = (0.0f64, 0.0f64, 0.0f64);
    let mut previous_step = 0.0;
    for (leg, &(nu, steps)) in legs.iter().enumerate() {
        for k in 0..steps {
            let before = cartesian_pose(state.system()).0;
            dmp.step(&mut state, DT, nu).unwrap();
            let after = cartesian_pose(state.system()).0;
            let moved = (after - before).norm();
            if k == 0 && leg > 0 {
                worst_jump = worst_jump.max(moved - previous_step);
            }
            largest_step = largest_step.max(moved);
            previous_step = moved;
            if k % 10 == 0 {
                worst_off_path = worst_off_path.max(path_distance(&after, path));
            }
        }
    }
    (largest_step, worst_jump, worst_off_path, state)
}

#[test]
fn reverses_to_the_start_without_a_jump() {
    let (dmp, _, p, q) = fit_smooth_demo(DmpSettings::default());
    // forward until x = 0.5, then nu = -1
    let to_half = (dmp.tau() * 2.0f64.ln() / dmp.settings().alpha_x / DT).round() as usize;
    let (largest, jump, off_path, state) = drive(&dmp, &[(1.0, to_half), (-1.0, 4000)], &p);
    assert_eq!(state.direction(), Direction::Reverse);
    let (ep, eq) = pose_errors(&cartesian_pose(state.system()), &(p[0], q[0]));
    println!(
        "back at start: {:.4} mm, {:.4} deg; jump {:.2e} m; largest step {:.2e} m; off path {:.3} mm",
        ep * 1e3, eq.to_degrees(), jump, largest, off_path * 1e3
    );
    assert!(ep <= 1e-3);
    assert!(jump <= 0.1e-3);
    assert!(off_path <= 0.5e-3);
}

#[test]
fn switching_ten_times_along_the_path_never_jumps() {
    let (dmp, _, p, _) = fit_smooth_demo(DmpSettings::default());
    // forward 600 ms, back 300 ms, ... progressing along the path; then finish forward
    let mut legs: Vec<(f64, usize)> = (0..20)
        .map(|leg| {
            if leg % 2 == 0 {
                (1.0, 600)
            } else {
                (-1.0, 300)
            }
        })
        .collect();
    legs.push((1.0, 6000));
    let (largest, jump, off_path, state) = drive(&dmp, &legs, &p);
    println!(
        "20 switches: jump {jump:.2e} m, largest step {largest:.2e} m, off path {:.3} mm",
        off_path * 1e3
    );
    assert!(jump <= 0.1e-3);
    // the demo's peak speed is ~0.5 m/s, i.e. 0.5 mm per 1 ms step
    assert!(largest <= 0.6e-3);
    assert!(off_path <= 0.5e-3);
    let end = cartesian_pose(state.system()).0;
    assert!((end - p[p.len() - 1]).norm() <= 0.1e-3);
}

#[test]
fn demo_quaternion_signs_do_not_change_the_weights() {
    let (t, p, q) = smooth_demo(2.0, 1000.0);
    let flipped: Vec<Quat> = q
        .iter()
        .enumerate()
        .map(|(k, q)| if k % 2 == 1 { q.negated() } else { *q })
        .collect();
    let s = DmpSettings::default();
    let a = CartesianDmp::fit(s, &t, &cartesian_samples(&p, &q).unwrap()).unwrap();
    let b = CartesianDmp::fit(s, &t, &cartesian_samples(&p, &flipped).unwrap()).unwrap();
    for (sa, sb) in [(a.forward(), b.forward()), (a.reverse(), b.reverse())] {
        let (wa, wb) = (sa.weights(), sb.weights());
        let scale = wa
            .iter()
            .flat_map(|r| r.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (ra, rb) in wa.iter().zip(&wb) {
            for (x, y) in ra.iter().zip(rb.iter()) {
                assert!((x - y).abs() <= 1e-9 * scale, "{x} vs {y}");
            }
        }
    }
}

#[test]
fn learns_a_speed_profile() {
    // a nu(x) like the paper's Fig. 6: fast in free motion, slow around an insertion
    let s = DmpSettings::default().with_basis(30);
    let xs: Vec<f64> = (0..=400)
        .map(|k| (-s.alpha_x * k as f64 / 400.0).exp())
        .collect();
    let profile = |x: f64| 1.6 - 1.1 * (-((x - 0.4) / 0.08).powi(2)).exp();
    let nus: Vec<f64> = xs.iter().map(|&x| profile(x)).collect();
    let nu = PhaseSignal::fit(&s, &xs, &nus, 1).unwrap();
    let range = 1.1;
    let rmse = (xs
        .iter()
        .map(|&x| (nu.eval(x).unwrap()[0] - profile(x)).powi(2))
        .sum::<f64>()
        / xs.len() as f64)
        .sqrt();
    println!("nu RMSE {:.3}% of range", 100.0 * rmse / range);
    assert!(rmse <= 0.02 * range);
    let back = PhaseSignal::from_json(&nu.to_json()).unwrap();
    assert_eq!(back, nu);
}

#[test]
fn learned_speed_profile_drives_playback() {
    let (dmp, ..) = fit_smooth_demo(DmpSettings::default());
    let nu = PhaseSignal::constant(dmp.settings(), &[1.5]).unwrap();
    let mut scratch = vec![0.0; nu.n_basis()];
    let mut out = [0.0];
    let mut state = dmp.start_state();
    let mut steps = 0;
    while state.phase() > dmp.final_phase() {
        nu.eval_into(state.phase(), &mut scratch, &mut out).unwrap();
        dmp.step(&mut state, DT, out[0]).unwrap();
        steps += 1;
    }
    // 2 s at nu = 1.5 take 1.333 s
    assert!((steps as f64 * DT - 2.0 / 1.5).abs() <= 2.0 * DT, "{steps}");
}

#[test]
fn json_round_trip_and_version_check() {
    let (dmp, ..) = fit_smooth_demo(DmpSettings::default().with_basis(20));
    let text = dmp.to_json();
    let back = CartesianDmp::from_json(&text).unwrap();
    assert_eq!(back, dmp);
    let newer = text.replacen("\"format_version\": 1", "\"format_version\": 99", 1);
    assert_eq!(
        CartesianDmp::from_json(&newer),
        Err(DmpError::FormatVersion {
            found: 99,
            supported: 1
        })
    );
    assert!(matches!(
        pbd_dmp::VectorDmp::from_json(&text),
        Err(DmpError::Parse(m)) if m.contains("cartesian") || m.contains("pair")
    ));
    let truncated = &text[..text.len() / 2];
    assert!(matches!(
        CartesianDmp::from_json(truncated),
        Err(DmpError::Parse(_))
    ));
}

#[test]
fn bad_input_gets_typed_errors() {
    let s = DmpSettings::default();
    let (t, p, q) = smooth_demo(1.0, 100.0);
    let samples = cartesian_samples(&p, &q).unwrap();
    let fit = |t: &[f64], s_: &[(Vec<f64>, Quat)]| CartesianDmp::fit(s, t, s_);
    assert!(matches!(
        fit(&[], &[]),
        Err(DmpError::TooFewSamples { got: 0, .. })
    ));
    assert!(matches!(
        fit(&t[..1], &samples[..1]),
        Err(DmpError::TooFewSamples { got: 1, .. })
    ));
    let mut back_in_time = t.clone();
    back_in_time[10] = back_in_time[9];
    assert_eq!(
        fit(&back_in_time, &samples).unwrap_err(),
        DmpError::TimeNotIncreasing {
            index: 10,
            prev: t[9],
            next: t[9]
        }
    );
    let mut nan_time = t.clone();
    nan_time[5] = f64::NAN;
    assert!(matches!(
        fit(&nan_time, &samples),
        Err(DmpError::NonFinite {
            what: "time",
            index: 5
        })
    ));
    let mut nan_pos = samples.clone();
    nan_pos[7].0[1] = f64::INFINITY;
    assert!(matches!(
        fit(&t, &nan_pos),
        Err(DmpError::NonFinite {
            what: "position",
            index: 7
        })
    ));
    assert!(matches!(
        fit(&t, &samples[..50]),
        Err(DmpError::LengthMismatch { .. })
    ));
    assert!(matches!(
        cartesian_samples(&p, &q[..3]),
        Err(DmpError::LengthMismatch { .. })
    ));
    assert!(CartesianDmp::fit(s.with_basis(1), &t, &samples).is_err());
    assert!(CartesianDmp::fit(s.with_alpha_z(f64::NAN), &t, &samples).is_err());
    let dmp = fit(&t, &samples).unwrap();
    let mut state = dmp.start_state();
    assert!(matches!(
        dmp.step(&mut state, -1e-3, 1.0),
        Err(DmpError::BadStep { name: "dt", .. })
    ));
    assert!(matches!(
        dmp.step(&mut state, 1e-3, f64::NAN),
        Err(DmpError::BadStep { name: "nu", .. })
    ));
    assert!(PhaseSignal::fit(&s, &[0.5], &[1.0], 1).is_err());
    assert!(PhaseSignal::fit(&s, &[0.5, 0.4], &[1.0], 1).is_err());
}

#[test]
fn non_uniform_time_stamps_are_handled() {
    let (t, p, q) = smooth_demo(2.0, 1000.0);
    // keep a jittered subset: intervals of 1..3 ms
    let keep: Vec<usize> = (0..t.len()).filter(|k| k % 3 != 1 || k % 7 == 0).collect();
    let tt: Vec<f64> = keep.iter().map(|&k| t[k]).collect();
    let pp: Vec<_> = keep.iter().map(|&k| p[k]).collect();
    let qq: Vec<_> = keep.iter().map(|&k| q[k]).collect();
    let dmp = CartesianDmp::fit(
        DmpSettings::default(),
        &tt,
        &cartesian_samples(&pp, &qq).unwrap(),
    )
    .unwrap();
    let rollout = dmp.rollout(DT, &vec![1.0; 2000]).unwrap();
    let worst = (0..=2000)
        .map(|k| pose_errors(&cartesian_pose(&rollout[k].1), &(p[k], q[k])).0)
        .fold(0.0f64, f64::max);
    println!("non-uniform grid: max position error {:.3} mm", worst * 1e3);
    assert!(worst <= 1e-3);
}

#[test]
fn a_step_too_long_and_absurd_loaded_values_are_typed_errors() {
    let (dmp, _, _, _) = fit_smooth_demo(DmpSettings::default());
    let mut state = dmp.start_state();
    dmp.step(&mut state, DT, 1.0).unwrap();
    let before = state.clone();
    // alpha_z |nu| dt / tau = 48 * 1000 * 1e-3 / 2 = 24: the explicit step would diverge (NaN)
    match dmp.step(&mut state, DT, 1000.0) {
        Err(DmpError::StepTooLong { nu, ratio, .. }) => {
            assert_eq!(nu, 1000.0);
            assert!(ratio > 1.0);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(state, before, "a refused step leaves the state as it was");
    // a loaded weight of 1e300 or a goal of 1e308 rolled out NaN before it was bounded
    let text = dmp.to_json();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["forward"]["first"]["weights"][0][3] = serde_json::json!(1e300);
    let e = CartesianDmp::from_json(&v.to_string()).unwrap_err();
    assert!(matches!(e, DmpError::OutOfRange { .. }), "{e}");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["forward"]["first"]["goal"][1] = serde_json::json!(1e308);
    let e = CartesianDmp::from_json(&v.to_string()).unwrap_err();
    assert!(
        matches!(e, DmpError::OutOfRange { what: "goal", .. }),
        "{e}"
    );
}

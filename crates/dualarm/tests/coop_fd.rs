//! The cooperative task space against finite differences of the pose maps (eq. 1-5), the
//! exact inverse, and the virtual-power identity of the force maps (eq. 21-24).
#![allow(clippy::needless_range_loop)]

mod common;
use common::Rng;
use nalgebra::Vector3;
use pbd_dualarm::*;
use pbd_quat::{rotation_error, Quat};

/// The cooperative pose at `q`, on the branch nearest `hint` when given.
fn coop_at(model: &Model, data: &mut Data, q: &[f64], hint: Option<&Quat>) -> CoopPose {
    match hint {
        None => cooperative_jacobians(model, data, q).unwrap(),
        Some(h) => cooperative_state_near(model, data, q, &vec![0.0; q.len()], h).unwrap(),
    }
    data.coop.geometry.pose
}

/// `J_e` at `q` on the branch nearest `hint`.
fn je_at(model: &Model, data: &mut Data, q: &[f64], hint: Option<&Quat>) -> nalgebra::DMatrix<f64> {
    coop_at(model, data, q, hint);
    data.coop.j_e.clone()
}

fn pose_diff(a: &CoopPose, b: &CoopPose, h2: f64) -> Vector12 {
    let mut v = Vector12::zeros();
    v.fixed_rows_mut::<3>(0).copy_from(&((a.p_a - b.p_a) / h2));
    v.fixed_rows_mut::<3>(3)
        .copy_from(&(rotation_error(&a.q_a, &b.q_a) / h2));
    v.fixed_rows_mut::<3>(6).copy_from(&((a.p_r - b.p_r) / h2));
    v.fixed_rows_mut::<3>(9)
        .copy_from(&(rotation_error(&a.q_r, &b.q_r) / h2));
    v
}

/// `long_branch`: on the other branch of eq. 5 (`q_a` rotated by 180 deg, relative rotation
/// angle `2 pi - theta`), selected by its `q_a` as hint; only where `theta > pi / 2`, since
/// the long branch is singular at `theta = 0`.
fn check_model(model: &Model, seed: u64, long_branch: bool) {
    let n = model.nv();
    let mut data = Data::new(model);
    let mut rng = Rng::new(seed);
    let h = 1e-6;
    let mut worst_j: f64 = 0.0;
    let mut worst_jd: f64 = 0.0;
    let mut checked = 0;
    while checked < 40 {
        let q = rng.config(model);
        let qd = rng.velocity(n, 1.0);
        let short = coop_at(model, &mut data, &q, None);
        let hint = if long_branch {
            if short.q_r.angle() < std::f64::consts::FRAC_PI_2 {
                continue;
            }
            // q_a of the long branch: q1 * (-q_r)^(1/2)
            let q1 = data.coop.arm_pose[0].q;
            Some(q1 * Quat::exp(&(0.5 * short.q_r.negated().log())))
        } else {
            None
        };
        checked += 1;
        match &hint {
            None => cooperative_state(model, &mut data, &q, &qd).unwrap(),
            Some(hq) => cooperative_state_near(model, &mut data, &q, &qd, hq).unwrap(),
        }
        if let Some(hq) = &hint {
            assert!((data.coop.geometry.pose.q_a.dot(hq).abs() - 1.0).abs() < 1e-12);
            assert!(data.coop.geometry.pose.q_a.dot(&short.q_a).abs() < 0.75);
        }
        let je = data.coop.j_e.clone();
        let jdq = data.coop.jdq_e;
        let ve = data.coop.v_e;
        // v_e = J_e qdot
        let ve2 = &je * nalgebra::DVector::from_column_slice(&qd);
        for r in 0..12 {
            assert!((ve[r] - ve2[r]).abs() < 1e-12);
        }
        // J_e column j against central differences of the pose maps
        for j in 0..n {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[j] += h;
            qm[j] -= h;
            let cp = coop_at(model, &mut data, &qp, hint.as_ref());
            let cm = coop_at(model, &mut data, &qm, hint.as_ref());
            let fd = pose_diff(&cp, &cm, 2.0 * h);
            for r in 0..12 {
                let e = (fd[r] - je[(r, j)]).abs();
                worst_j = worst_j.max(e);
                assert!(
                    e <= 1e-6,
                    "J_e[{r},{j}] = {} vs finite difference {}",
                    je[(r, j)],
                    fd[r]
                );
            }
        }
        // Jdot_e qdot against d/dt J_e(q + t qdot) qdot
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let jp = je_at(model, &mut data, &qp, hint.as_ref());
        let jm = je_at(model, &mut data, &qm, hint.as_ref());
        let fd = (jp - jm) / (2.0 * h) * nalgebra::DVector::from_column_slice(&qd);
        for r in 0..12 {
            let e = (fd[r] - jdq[r]).abs();
            worst_jd = worst_jd.max(e);
            assert!(
                e <= 1e-6,
                "Jdot_e qdot [{r}] = {} vs finite difference {}",
                jdq[r],
                fd[r]
            );
        }
    }
    eprintln!(
        "{}: worst |J_e - FD| {worst_j:.1e}, |Jdot_e qdot - FD| {worst_jd:.1e}",
        model.name
    );
}

#[test]
fn extended_jacobian_matches_finite_differences_lwr() {
    check_model(&common::lwr(), 1, false);
}

#[test]
fn extended_jacobian_matches_finite_differences_six_dof() {
    check_model(&common::six(), 2, false);
}

#[test]
fn extended_jacobian_matches_finite_differences_on_the_long_branch() {
    check_model(&common::lwr(), 5, true);
    check_model(&common::six(), 6, true);
}

#[test]
fn branch_hint_keeps_q_a_continuous_through_180_degrees() {
    // arm 2 faces arm 1 (relative rotation ~180 deg) and the angle crosses pi: the
    // shortest-path branch flips q_a by 180 deg, the hinted one stays continuous
    let a = Pose::new(Vector3::zeros(), Quat::IDENTITY);
    let mut previous: Option<(CoopPose, CoopPose)> = None;
    let mut flips = 0;
    for k in 0..=40 {
        let angle = std::f64::consts::PI + 0.02 * (k as f64 - 20.0) / 20.0;
        let b = Pose::new(
            Vector3::new(0.0, 0.0, 0.1),
            Quat::from_axis_angle(&Vector3::x(), angle).unwrap(),
        );
        let short = absolute_relative(&a, &b);
        let near = match &previous {
            None => short,
            Some((_, p)) => absolute_relative_near(&a, &b, &p.q_a),
        };
        if let Some((ps, pn)) = &previous {
            assert!(
                rotation_error(&near.q_a, &pn.q_a).norm() < 0.02,
                "hinted q_a jumped"
            );
            if rotation_error(&short.q_a, &ps.q_a).norm() > 1.0 {
                flips += 1;
            }
        }
        // either branch inverts exactly
        let (a2, b2) = arms_from_absolute_relative(&near);
        assert!(rotation_error(&a2.q, &a.q).norm() < 1e-12);
        assert!(rotation_error(&b2.q, &b.q).norm() < 1e-12);
        assert!((b2.p - b.p).norm() < 1e-12);
        previous = Some((short, near));
    }
    assert!(
        flips >= 1,
        "the shortest-path branch should flip at 180 deg"
    );
}

fn random_pose(rng: &mut Rng, max_angle: f64) -> Pose {
    let axis = Vector3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    let q = Quat::from_axis_angle(&axis, rng.range(-max_angle, max_angle)).unwrap();
    Pose::new(
        Vector3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(0.0, 2.0),
        ),
        q,
    )
}

fn random12(rng: &mut Rng) -> Vector12 {
    Vector12::from_fn(|_, _| rng.range(-10.0, 10.0))
}

#[test]
fn pose_maps_have_an_exact_inverse() {
    let mut rng = Rng::new(3);
    for k in 0..500 {
        let a = random_pose(&mut rng, 3.1);
        // include nearly equal and nearly opposite orientations
        let b = match k % 3 {
            0 => random_pose(&mut rng, 3.1),
            1 => Pose::new(
                a.p + Vector3::new(0.1, 0.2, 0.0),
                Quat::from_axis_angle(&Vector3::z(), 1e-9).unwrap() * a.q,
            ),
            _ => Pose::new(
                a.p - Vector3::x(),
                Quat::from_axis_angle(&Vector3::y(), 3.1).unwrap() * a.q,
            ),
        };
        let c = absolute_relative(&a, &b);
        // eq. 1, 3, 4 literally
        assert!((c.p_a - 0.5 * (a.p + b.p)).norm() < 1e-15);
        assert!((c.q_a.rotate(&c.p_r) - (b.p - a.p)).norm() < 1e-12);
        let qr = (a.q.conj() * b.q).canonical();
        assert!(
            (c.q_r
                .to_array()
                .iter()
                .zip(qr.to_array())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max))
                < 1e-15
        );
        // q_a is halfway: the rotation from q1 to q_a is half of that from q1 to q2 (shortest)
        let half = rotation_error(&c.q_a, &a.q);
        let full = rotation_error(&b.q, &a.q);
        assert!((2.0 * half - full).norm() < 1e-9, "{half} {full}");
        let (a2, b2) = arms_from_absolute_relative(&c);
        assert!((a2.p - a.p).norm() < 1e-12 && (b2.p - b.p).norm() < 1e-12);
        assert!(rotation_error(&a2.q, &a.q).norm() < 1e-12);
        assert!(rotation_error(&b2.q, &b.q).norm() < 1e-12);
        // arm 1 and the relative pose give the same pose back
        let w = with_relative(&a, &c.p_r, &c.q_r);
        assert!((w.p_a - c.p_a).norm() < 1e-12, "{k}");
        assert!(rotation_error(&w.q_a, &c.q_a).norm() < 1e-12);
        assert!(w.q_r == c.q_r && w.p_r == c.p_r);
    }
}

#[test]
fn force_maps_are_the_kinetostatic_dual() {
    let mut rng = Rng::new(4);
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let a = random_pose(&mut rng, 3.1);
        let b = random_pose(&mut rng, 3.1);
        let f = random12(&mut rng);
        let t = random12(&mut rng);
        let fe = force_map(&a, &b, &f);
        let ve = task_velocity(&a, &b, &t);
        let lhs = fe.dot(&ve);
        let rhs = f.dot(&t);
        // relative to the scale |F| |t| of the products summed
        let rel = (lhs - rhs).abs() / (f.norm() * t.norm());
        worst = worst.max(rel);
        assert!(rel <= 1e-12, "{lhs} vs {rhs}");
        // the inverse maps back
        let f2 = force_map_inverse(&a, &b, &fe);
        assert!((f2 - f).norm() <= 1e-12 * f.norm());
        // T T^-1 = I
        let g = CoopGeometry::new(&a, &b);
        let e = (g.velocity_map() * g.velocity_map_inverse() - Matrix12::identity())
            .abs()
            .max();
        assert!(e < 1e-12, "{e}");
        // position part: F_a = F1 + F2, F_r = R_a^T (F2 - F1)/2
        let f1 = f.fixed_rows::<3>(0).into_owned();
        let f2v = f.fixed_rows::<3>(6).into_owned();
        let c = absolute_relative(&a, &b);
        assert!((fe.fixed_rows::<3>(0) - (f1 + f2v)).norm() < 1e-12 * f.norm());
        assert!(
            (fe.fixed_rows::<3>(6) - c.q_a.conj().rotate(&(0.5 * (f2v - f1)))).norm()
                < 1e-12 * f.norm()
        );
    }
    eprintln!("virtual power: worst |F_e.v_e - F.t| / (|F||t|) = {worst:.1e}");
}

#[test]
fn extended_jacobian_transpose_maps_forces_like_the_tcp_jacobians() {
    let model = common::lwr();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let q = rng.config(&model);
        cooperative_jacobians(&model, &mut data, &q).unwrap();
        let f = random12(&mut rng);
        let fe = force_map(&data.coop.arm_pose[0], &data.coop.arm_pose[1], &f);
        let fe_d = nalgebra::DVector::from_column_slice(fe.as_slice());
        let f_d = nalgebra::DVector::from_column_slice(f.as_slice());
        let tau_e: nalgebra::DVector<f64> = data.coop.j_e.transpose() * fe_d;
        let tau_t: nalgebra::DVector<f64> = data.coop.j_tcp.transpose() * f_d;
        assert!((tau_e - &tau_t).norm() <= 1e-11 * tau_t.norm().max(1.0));
    }
}

#[test]
fn frame_jacobian_and_jdot_qdot_match_finite_differences() {
    for model in [common::lwr(), common::six()] {
        let n = model.nv();
        let mut d = Data::new(&model);
        let mut rng = Rng::new(8);
        let h = 1e-6;
        for _ in 0..10 {
            let q = rng.config(&model);
            let qd = rng.velocity(n, 1.0);
            for frame in 0..model.links.len() {
                compute_frame_jacobian(&model, &mut d, &q, frame).unwrap();
                let j = d.jacobian.clone();
                let jdq = frame_jdot_qdot(&model, &mut d, &q, &qd, frame).unwrap();
                // J against differences of the frame pose
                for k in 0..n {
                    let mut qp = q.clone();
                    let mut qm = q.clone();
                    qp[k] += h;
                    qm[k] -= h;
                    forward_kinematics(&model, &mut d, &qp).unwrap();
                    let a = frame_pose(&d, frame);
                    forward_kinematics(&model, &mut d, &qm).unwrap();
                    let b = frame_pose(&d, frame);
                    let v = (a.p - b.p) / (2.0 * h);
                    let w = rotation_error(&a.q, &b.q) / (2.0 * h);
                    for r in 0..3 {
                        assert!((v[r] - j[(r, k)]).abs() < 1e-6);
                        assert!((w[r] - j[(r + 3, k)]).abs() < 1e-6);
                    }
                }
                // Jdot qdot against d/dt (J(q + t qdot) qdot)
                let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
                let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
                compute_frame_jacobian(&model, &mut d, &qp, frame).unwrap();
                let jp = d.jacobian.clone();
                compute_frame_jacobian(&model, &mut d, &qm, frame).unwrap();
                let jm = d.jacobian.clone();
                let fd = (jp - jm) / (2.0 * h) * nalgebra::DVector::from_column_slice(&qd);
                for r in 0..6 {
                    assert!(
                        (fd[r] - jdq[r]).abs() < 1e-6,
                        "{} frame {frame} row {r}: {} vs {}",
                        model.name,
                        jdq[r],
                        fd[r]
                    );
                }
            }
        }
    }
}

//! The factored control law equals the printed eq. 28 (eq. 29 as a physical wrench, module docs
//! of `pbd_dualarm::control`) with an explicit eq. 32 pseudo-inverse
//! and null-space projector; projector properties; saturation is reported.
#![allow(clippy::needless_range_loop)]

mod common;
use nalgebra::{DMatrix, DVector, Vector6};
use pbd_dualarm::control::task_error;
use pbd_dualarm::*;

#[test]
fn factored_law_equals_printed_eq_28() {
    for model in [common::lwr(), common::six()] {
        let n = model.nv();
        let mut d = Data::new(&model);
        let mut rng = common::Rng::new(11);
        for trial in 0..20 {
            let q = rng.config(&model);
            let qd = rng.velocity(n, 0.5);
            let qd0 = rng.velocity(n, 0.2);
            let mut gains = ControlGains::diagonal(&model, 800.0, 200.0, 5.0);
            gains.w_a = Vector6::from_fn(|i, _| [1.0, 0.5, 0.0, 1e-3, 1.0, 0.2][(i + trial) % 6]);
            gains.lambda = 1e-3;
            gains.k[(0, 1)] = 50.0;
            gains.k[(1, 0)] = 50.0;
            gains.k_f = Matrix12::identity() * 0.5;
            cooperative_jacobians(&model, &mut d, &rng.config(&model)).unwrap();
            let mut reference = Reference::at_rest(d.coop.geometry.pose);
            reference.velocity = Vector12::from_fn(|_, _| rng.range(-0.1, 0.1));
            reference.acceleration = Vector12::from_fn(|_, _| rng.range(-0.5, 0.5));
            let fd = Vector12::from_fn(|_, _| rng.range(-5.0, 5.0));
            let fm = Vector12::from_fn(|_, _| rng.range(-5.0, 5.0));
            let input = ControlInput {
                q: &q,
                qd: &qd,
                reference: &reference,
                f_desired: &fd,
                f_measured: &fm,
                qd0: &qd0,
            };
            control_law(&model, &mut d, &gains, &input).unwrap();
            let tau = d.control.tau_raw.clone();
            // printed form, built independently (the actual pose on the reference's branch)
            cooperative_state_near(&model, &mut d, &q, &qd, &reference.pose.q_a).unwrap();
            let je = d.coop.j_e.clone();
            let ve = d.coop.v_e;
            let jdq = d.coop.jdq_e;
            let x = d.coop.geometry.pose;
            crba(&model, &mut d, &q).unwrap();
            let h = d.mass_matrix.clone();
            bias_forces(&model, &mut d, &q, &qd).unwrap();
            let hb = d.bias.clone();
            let mut w = DMatrix::<f64>::identity(12, 12);
            for i in 0..6 {
                w[(i, i)] = gains.w_a[i];
            }
            let jw = &w * &je;
            let jp = damped_pseudo_inverse(&h, &jw, gains.lambda).unwrap();
            let ne = null_space_projector(&h, &jw, gains.lambda).unwrap();
            let e = task_error(&reference.pose, &x);
            // eq. 29 as a physical wrench, with the modal damping on
            // Lambda = (J_e H^-1 J_e^T + lambda I)^-1: D = Lambda^1/2 (2 S) Lambda^1/2 where
            // S = (Lambda^-1/2 K Lambda^-1/2)^1/2 (symmetric square roots, another factorisation
            // of the same design)
            let ji = &je * h.clone().cholesky().unwrap().inverse() * je.transpose();
            let lam = (ji + DMatrix::identity(12, 12) * gains.lambda)
                .try_inverse()
                .unwrap();
            let sqrtm = |m: &DMatrix<f64>, p: f64| {
                let e = m.clone().symmetric_eigen();
                &e.eigenvectors
                    * DMatrix::from_diagonal(&e.eigenvalues.map(|v| v.powf(p)))
                    * e.eigenvectors.transpose()
            };
            let lh = sqrtm(&lam, 0.5);
            let lhi = sqrtm(&lam, -0.5);
            let kd = DMatrix::from_column_slice(12, 12, gains.k.as_slice());
            let ks = (&kd + kd.transpose()) * 0.5;
            let dmat = &lh * (sqrtm(&(&lhi * ks * &lhi), 0.5) * 2.0) * &lh;
            let rate = DVector::from_column_slice((reference.velocity - ve).as_slice());
            let d_term = Vector12::from_column_slice((dmat * rate).as_slice());
            let f = gains.k * e + d_term + gains.k_f * (fd - fm) + fm;
            let u = DVector::from_column_slice((reference.acceleration - jdq).as_slice());
            let xi = DVector::from_fn(n, |j, _| gains.k_n[j] * (qd0[j] - qd[j]));
            let fv = DVector::from_column_slice(f.as_slice());
            let printed = &h * &jp * (&w * u) + &hb + &h * &ne * &xi + jw.transpose() * fv;
            let err = (&printed - &tau).norm() / printed.norm().max(1.0);
            assert!(err < 1e-9, "{}: factored vs printed {err:e}", model.name);
        }
    }
}

#[test]
fn projector_properties() {
    let model = common::lwr();
    let mut d = Data::new(&model);
    let q = common::Rng::new(3).config(&model);
    cooperative_jacobians(&model, &mut d, &q).unwrap();
    let je = d.coop.j_e.clone();
    crba(&model, &mut d, &q).unwrap();
    let h = d.mass_matrix.clone();
    let n = null_space_projector(&h, &je, 0.0).unwrap();
    let jp = damped_pseudo_inverse(&h, &je, 0.0).unwrap();
    assert!((&je * &jp - DMatrix::<f64>::identity(12, 12)).abs().max() < 1e-8);
    assert!((&je * &n).abs().max() < 1e-8);
    assert!((&n * &n - &n).abs().max() < 1e-8);
    // dynamically consistent: N H^-1 J^T = 0
    let hinv = h.clone().try_inverse().unwrap();
    assert!((&n * hinv * je.transpose()).abs().max() < 1e-8);
}

#[test]
fn saturation_is_reported() {
    let model = common::lwr();
    let mut d = Data::new(&model);
    let q = common::Rng::new(4).config(&model);
    cooperative_jacobians(&model, &mut d, &q).unwrap();
    let mut target = d.coop.geometry.pose;
    target.p_a.x += 2.0; // absurd reference: huge torques
    let r = Reference::at_rest(target);
    let z = Vector12::zeros();
    let qz = vec![0.0; model.nv()];
    let g = ControlGains::diagonal(&model, 5000.0, 300.0, 1.0);
    let rep = control_law(
        &model,
        &mut d,
        &g,
        &ControlInput {
            q: &q,
            qd: &qz,
            reference: &r,
            f_desired: &z,
            f_measured: &z,
            qd0: &qz,
        },
    )
    .unwrap();
    assert!(rep.saturated > 0 && rep.max_effort_ratio > 1.0);
    for (j, joint) in model.joints.iter().enumerate() {
        assert!(d.control.tau[j].abs() <= joint.effort + 1e-12);
        assert_eq!(
            d.control.saturated[j],
            d.control.tau_raw[j].abs() > joint.effort
        );
    }
    assert_eq!(
        d.control.saturated.iter().filter(|s| **s).count(),
        rep.saturated
    );
}

#[test]
fn singularity_avoidance_is_the_manipulability_gradient() {
    for model in [common::lwr(), common::six()] {
        let n = model.nv();
        let mut d = Data::new(&model);
        let mut rng = common::Rng::new(21);
        for _ in 0..10 {
            let q = rng.config(&model);
            let mut g = vec![0.0; n];
            singularity_avoidance_velocity(&model, &mut d, &q, 1.0, &mut g).unwrap();
            let h = 1e-6;
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                cooperative_jacobians(&model, &mut d, &qp).unwrap();
                let wp: f64 = manipulability(&d).iter().sum();
                cooperative_jacobians(&model, &mut d, &qm).unwrap();
                let wm: f64 = manipulability(&d).iter().sum();
                let fd = (wp - wm) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() <= 1e-6 * fd.abs().max(1.0),
                    "{}: dof {k}: {} vs {fd}",
                    model.name,
                    g[k]
                );
            }
        }
    }
}

#[test]
fn joint_limit_band_velocity_acts_only_near_the_limits() {
    let model = common::lwr();
    let n = model.nv();
    let (gain, margin) = (5.0, 0.15);
    let limited: Vec<usize> = (0..n).filter(|&i| model.joints[i].limited).collect();
    assert!(!limited.is_empty());
    let mut out = vec![0.0; n];
    // mid-range: nothing
    let mid: Vec<f64> = model
        .joints
        .iter()
        .map(|j| {
            if j.limited {
                0.5 * (j.lower + j.upper)
            } else {
                0.0
            }
        })
        .collect();
    joint_limit_band_velocity(&model, &mid, gain, margin, &mut out).unwrap();
    assert!(out.iter().all(|v| *v == 0.0));
    // 0.05 inside the upper limit, 0.1 inside the lower one, 0.2 past the upper one
    for (depth, upper, expected) in [
        (0.05, true, -gain * 0.10),
        (0.1, false, gain * 0.05),
        (-0.2, true, -gain * 0.35),
    ] {
        let mut q = mid.clone();
        for &i in &limited {
            let j = &model.joints[i];
            q[i] = if upper {
                j.upper - depth
            } else {
                j.lower + depth
            };
        }
        joint_limit_band_velocity(&model, &q, gain, margin, &mut out).unwrap();
        for &i in &limited {
            assert!(
                (out[i] - expected).abs() < 1e-12,
                "joint {i}: {} vs {expected}",
                out[i]
            );
        }
        for i in (0..n).filter(|i| !model.joints[*i].limited) {
            assert_eq!(out[i], 0.0);
        }
    }
    assert!(joint_limit_band_velocity(&model, &mid, -1.0, margin, &mut out).is_err());
    assert!(joint_limit_band_velocity(&model, &mid, gain, f64::NAN, &mut out).is_err());
    assert!(joint_limit_band_velocity(&model, &mid, gain, margin, &mut out[1..]).is_err());
}

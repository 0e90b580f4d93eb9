//! Closed-loop sanity of the control law (eq. 28-32) around the Rust dynamics, integrated by
//! semi-implicit Euler at 2 kHz: a constant external force at one TCP deflects the task by
//! `K^{-1} F` (physical stiffness, `K_f = I`), and with `W_a = 0` the absolute pose is free
//! while the relative pose is held.
#![allow(clippy::needless_range_loop)]

mod common;
use nalgebra::{DVector, Matrix3, Vector3, Vector6};
use pbd_dualarm::control::task_error;
use pbd_dualarm::*;

const DT: f64 = 0.0005;

/// A comfortable configuration in front of the robot (both elbows and wrists bent).
fn home(model: &Model) -> Vec<f64> {
    let mut q = vec![0.0; model.nv()];
    let set = |q: &mut Vec<f64>, name: &str, v: f64| q[model.joint_index(name).unwrap()] = v;
    set(&mut q, "torso_joint", 0.1);
    let arm = [0.4, 0.7, 0.2, -1.4, 0.3, 0.9, 0.1];
    for (k, v) in arm.iter().enumerate() {
        set(&mut q, &format!("left_joint_{}", k + 1), *v);
        let s = if k % 2 == 0 { -1.0 } else { 1.0 };
        set(&mut q, &format!("right_joint_{}", k + 1), s * v);
    }
    q
}

struct Sim {
    model: Model,
    data: Data,
    plant: Data,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl Sim {
    fn new(model: Model) -> Self {
        let q = home(&model);
        let n = model.nv();
        Sim {
            data: Data::new(&model),
            plant: Data::new(&model),
            model,
            q,
            qd: vec![0.0; n],
        }
    }

    fn coop(&mut self) -> CoopPose {
        cooperative_jacobians(&self.model, &mut self.plant, &self.q).unwrap();
        self.plant.coop.geometry.pose
    }

    /// Runs `steps` ticks with a constant external force at each TCP (world, on the robot).
    fn run(
        &mut self,
        gains: &ControlGains,
        reference: &Reference,
        f_ext: [Vector3<f64>; 2],
        steps: usize,
    ) {
        self.run_sensed(gains, reference, f_ext, steps, true)
    }

    /// As [`Sim::run`]; `sensed = false` feeds no wrench measurement to the law (a push above
    /// the wrist sensors, as the operator's).
    fn run_sensed(
        &mut self,
        gains: &ControlGains,
        reference: &Reference,
        f_ext: [Vector3<f64>; 2],
        steps: usize,
        sensed: bool,
    ) {
        let n = self.model.nv();
        let zero = Vector12::zeros();
        let qd0 = vec![0.0; n];
        for _ in 0..steps {
            // the wrist sensors measure the wrench the robot exerts: minus the external one
            cooperative_jacobians(&self.model, &mut self.plant, &self.q).unwrap();
            let mut f_tcp = Vector12::zeros();
            let mut f_robot = Vector12::zeros();
            for arm in 0..2 {
                f_tcp.fixed_rows_mut::<3>(6 * arm).copy_from(&f_ext[arm]);
                f_robot
                    .fixed_rows_mut::<3>(6 * arm)
                    .copy_from(&(-f_ext[arm]));
            }
            let (a1, a2) = (self.plant.coop.arm_pose[0], self.plant.coop.arm_pose[1]);
            let f_e = if sensed {
                force_map(&a1, &a2, &f_robot)
            } else {
                Vector12::zeros()
            };
            let tau_ext: DVector<f64> =
                self.plant.coop.j_tcp.transpose() * DVector::from_column_slice(f_tcp.as_slice());
            let input = ControlInput {
                q: &self.q,
                qd: &self.qd,
                reference,
                f_desired: &zero,
                f_measured: &f_e,
                qd0: &qd0,
            };
            let rep = control_law(&self.model, &mut self.data, gains, &input).unwrap();
            assert_eq!(rep.saturated, 0, "no saturation expected in this test");
            // plant: H qdd = tau - h + J^T F_ext
            crba(&self.model, &mut self.plant, &self.q).unwrap();
            bias_forces(&self.model, &mut self.plant, &self.q, &self.qd).unwrap();
            let rhs = &self.data.control.tau - &self.plant.bias + tau_ext;
            let qdd = self
                .plant
                .mass_matrix
                .clone()
                .cholesky()
                .unwrap()
                .solve(&rhs);
            for j in 0..n {
                self.qd[j] += DT * qdd[j];
                self.q[j] += DT * self.qd[j];
            }
        }
    }
}

fn gains(model: &Model) -> ControlGains {
    let mut g = ControlGains::diagonal(model, 1000.0, 300.0, 20.0);
    g.lambda = 1e-8;
    g
}

#[test]
fn static_deflection_is_f_over_k_in_every_direction() {
    for (dir, nondiag) in [(0usize, false), (1, false), (2, false), (0, true)] {
        let mut sim = Sim::new(common::lwr());
        let mut g = gains(&sim.model);
        if nondiag {
            // not necessarily diagonal 3x3 blocks (paper footnote 4): SPD, coupled x-y-z
            let blk = Matrix3::new(
                1200.0, 300.0, -100.0, 300.0, 900.0, 150.0, -100.0, 150.0, 1000.0,
            );
            g.k.fixed_view_mut::<3, 3>(0, 0).copy_from(&blk);
            g.k.fixed_view_mut::<3, 3>(6, 6).copy_from(&blk);
        }
        let x0 = sim.coop();
        let reference = Reference::at_rest(x0);
        let mut f = Vector3::zeros();
        f[dir] = 10.0;
        sim.run(&g, &reference, [f, Vector3::zeros()], 6000);
        let x = sim.coop();
        // deflection x - x_n = -e; expected K^{-1} F_e,ext
        let defl = -task_error(&reference.pose, &x);
        let mut f_ext = Vector12::zeros();
        f_ext.fixed_rows_mut::<3>(0).copy_from(&f);
        let fe_ext = force_map(
            &sim.plant.coop.arm_pose[0],
            &sim.plant.coop.arm_pose[1],
            &f_ext,
        );
        let expected = g.k.try_inverse().unwrap() * fe_ext;
        for (block, name) in [(0, "absolute"), (6, "relative")] {
            let d = defl.fixed_rows::<3>(block).into_owned();
            let e = expected.fixed_rows::<3>(block).into_owned();
            eprintln!(
                "force along {dir} (nondiag {nondiag}): {name} deflection {d:?} expected {e:?}"
            );
            for c in 0..3 {
                assert!(
                    (d[c] - e[c]).abs() <= 0.05 * e.norm(),
                    "{name} translation [{c}]: {} vs F/K {}",
                    d[c],
                    e[c]
                );
            }
        }
        // sanity: the TCP really moved (mm range), and the robot is at rest
        assert!(expected.fixed_rows::<3>(0).norm() > 5e-3);
        assert!(sim.qd.iter().map(|v| v.abs()).fold(0.0, f64::max) < 1e-3);
    }
}

#[test]
fn zero_absolute_weight_frees_the_absolute_pose_and_holds_the_relative_one() {
    // (1) an absolute reference offset: tracked with W_a = I, ignored with W_a = 0
    for w in [1.0, 0.0] {
        let mut sim = Sim::new(common::lwr());
        let mut g = gains(&sim.model);
        g.w_a = Vector6::repeat(w);
        let x0 = sim.coop();
        let mut target = x0;
        target.p_a += Vector3::new(0.03, -0.02, 0.02);
        let reference = Reference::at_rest(target);
        sim.run(&g, &reference, [Vector3::zeros(); 2], 3000);
        let x = sim.coop();
        let e = task_error(&target, &x);
        let ea = e.fixed_rows::<3>(0).norm();
        let er = e.fixed_rows::<6>(6).norm();
        eprintln!("W_a = {w}: absolute error {ea:.2e} m, relative error {er:.2e}");
        if w == 1.0 {
            assert!(ea < 1e-3, "absolute task tracked with W_a = I: {ea}");
        } else {
            assert!(ea > 0.03, "absolute task ignored with W_a = 0: {ea}");
        }
        assert!(er < 1e-4, "relative pose held: {er}");
    }
    // (2) the same push on both hands: stiff with W_a = I, drifting with W_a = 0
    let mut moved = [0.0; 2];
    for (i, w) in [1.0, 0.0].into_iter().enumerate() {
        let mut sim = Sim::new(common::lwr());
        let mut g = gains(&sim.model);
        g.w_a = Vector6::repeat(w);
        let x0 = sim.coop();
        let reference = Reference::at_rest(x0);
        let f = Vector3::new(0.0, 5.0, 0.0);
        sim.run(&g, &reference, [f, f], 2000);
        let x = sim.coop();
        let e = task_error(&x0, &x);
        moved[i] = e.fixed_rows::<3>(0).norm();
        let er = e.fixed_rows::<3>(6).norm();
        eprintln!(
            "W_a = {w}: absolute displacement {:.2e} m, relative displacement {er:.2e} m",
            moved[i]
        );
        assert!(er < 0.1 * moved[i].max(1e-3), "relative pose held: {er}");
    }
    // W_a = I: F/K = 10 N / 1000 N/m = 1 cm; W_a = 0: nothing holds the absolute pose
    assert!((moved[0] - 0.01).abs() < 5e-4, "{}", moved[0]);
    assert!(
        moved[1] > 3.0 * moved[0],
        "absolute pose drifts freely with W_a = 0: {moved:?}"
    );
}

#[test]
fn unsensed_push_deflects_by_f_over_k_along_every_task_axis() {
    // the operator's push is not measured (K_f = 0, F_e = 0): the stiffness must still be
    // the commanded one in N/m, not Lambda(q) K (docs/architecture.md section 3)
    for (block, dir) in [(0usize, 0usize), (0, 1), (0, 2), (6, 0), (6, 1), (6, 2)] {
        let mut sim = Sim::new(common::lwr());
        let mut g = gains(&sim.model);
        g.k_f = Matrix12::zeros();
        let x0 = sim.coop();
        let reference = Reference::at_rest(x0);
        // absolute push: the same force on both hands (F_a = 2 f); relative: opposite
        // forces (F_r = R_a^T (f2 - f1)/2 = R_a^T f2)
        let mut f = Vector3::zeros();
        f[dir] = 8.0;
        let forces = if block == 0 { [f, f] } else { [-f, f] };
        sim.run_sensed(&g, &reference, forces, 6000, false);
        let x = sim.coop();
        let defl = -task_error(&reference.pose, &x);
        let mut f_tcp = Vector12::zeros();
        f_tcp.fixed_rows_mut::<3>(0).copy_from(&forces[0]);
        f_tcp.fixed_rows_mut::<3>(6).copy_from(&forces[1]);
        let fe = force_map(
            &sim.plant.coop.arm_pose[0],
            &sim.plant.coop.arm_pose[1],
            &f_tcp,
        );
        let expected = g.k.try_inverse().unwrap() * fe;
        let d = defl.fixed_rows::<3>(block).into_owned();
        let e = expected.fixed_rows::<3>(block).into_owned();
        eprintln!("block {block} dir {dir}: deflection {d:?} expected {e:?}");
        assert!(
            (d - e).norm() <= 0.05 * e.norm(),
            "block {block} dir {dir}: {d:?} vs K^-1 F {e:?}"
        );
        assert!(e.norm() > 3e-3);
    }
}

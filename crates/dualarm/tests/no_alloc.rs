//! Nothing allocates after set-up: FK, Jacobians, CRBA, RNEA, the cooperative task space and
//! the control law run under a counting global allocator (counted per thread).
#![allow(clippy::needless_range_loop)]

mod common;
use pbd_dualarm::*;
#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

fn allocations<F: FnMut()>(f: F) -> usize {
    counting_alloc::counted(f).1
}

#[test]
fn hot_path_does_not_allocate() {
    for model in [common::lwr(), common::six()] {
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut rng = common::Rng::new(9);
        let q = rng.config(&model);
        let qd = rng.velocity(n, 0.5);
        let qdd = rng.velocity(n, 0.5);
        let qd0 = vec![0.0; n];
        let mut jl = vec![0.0; n];
        let gains = ControlGains::diagonal(&model, 1000.0, 300.0, 10.0);
        cooperative_jacobians(&model, &mut data, &q).unwrap();
        let reference = Reference::at_rest(data.coop.geometry.pose);
        let zero = Vector12::zeros();
        let mut jac = nalgebra::DMatrix::zeros(6, n);
        let tcp = model.arms[0].tcp;
        let mut k = [0.0; 3];
        let count = allocations(|| {
            for _ in 0..10 {
                forward_kinematics(&model, &mut data, &q).unwrap();
                let _ = frame_pose(&data, tcp);
                frame_jacobian(&model, &data, tcp, &mut jac);
                compute_frame_jacobian(&model, &mut data, &q, tcp).unwrap();
                let _ = frame_jdot_qdot(&model, &mut data, &q, &qd, tcp).unwrap();
                crba(&model, &mut data, &q).unwrap();
                rnea(&model, &mut data, &q, &qd, &qdd).unwrap();
                bias_forces(&model, &mut data, &q, &qd).unwrap();
                gravity_torques(&model, &mut data, &q).unwrap();
                cooperative_state(&model, &mut data, &q, &qd).unwrap();
                let a = data.coop.arm_pose[0];
                let b = data.coop.arm_pose[1];
                let _ = force_map(&a, &b, &zero);
                let _ = absolute_relative(&a, &b);
                joint_limit_velocity(&model, &q, 1.0, &mut jl).unwrap();
                joint_limit_band_velocity(&model, &q, 5.0, 0.15, &mut jl).unwrap();
                singularity_avoidance_velocity(&model, &mut data, &q, 1.0, &mut jl).unwrap();
                let _ = manipulability(&data);
                adapt_stiffness(1000.0, &[100.0, 2000.0, 0.0], 100.0, &mut k).unwrap();
                let input = ControlInput {
                    q: &q,
                    qd: &qd,
                    reference: &reference,
                    f_desired: &zero,
                    f_measured: &zero,
                    qd0: &qd0,
                };
                control_law(&model, &mut data, &gains, &input).unwrap();
            }
        });
        assert_eq!(
            count, 0,
            "{}: {count} allocations on the hot path",
            model.name
        );
    }
}

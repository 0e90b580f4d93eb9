//! Kinematics and dynamics against MuJoCo golden data (tests/golden/*_mujoco.json, written by
//! tests/golden/gen_dualarm_golden.py from the same URDF). Tolerance 1e-9, absolute or
//! relative whichever is larger.
#![allow(clippy::needless_range_loop)]

mod common;
use common::{arr, close, repo};
use pbd_dualarm::{
    bias_forces, crba, forward_kinematics, frame_jacobian, frame_pose, rnea, Data, Model,
};
use serde_json::Value;

const TOL: f64 = 1e-9;

fn check_golden(model: &Model, file: &str) {
    let text = std::fs::read_to_string(repo().join(file)).unwrap();
    let g: Value = serde_json::from_str(&text).unwrap();
    let names: Vec<String> = g["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    assert_eq!(names.len(), model.nv());
    // golden index -> our dof
    let map: Vec<usize> = names
        .iter()
        .map(|n| model.joint_index(n).unwrap())
        .collect();
    let gr = arr(&g["gravity"]);
    assert_eq!(gr, vec![model.gravity.x, model.gravity.y, model.gravity.z]);
    let mut data = Data::new(model);
    let mut jac = nalgebra::DMatrix::zeros(6, model.nv());
    let states = g["states"].as_array().unwrap();
    assert!(states.len() >= 200, "at least 200 states");
    let mut worst = [0.0f64; 4];
    let mut upd = |k: usize, a: f64, b: f64| {
        let e = (a - b).abs() / b.abs().max(1.0);
        worst[k] = worst[k].max(e);
        assert!(close(a, b, TOL), "{file}: quantity {k}: {a} vs {b}");
    };
    for s in states {
        let gq = arr(&s["q"]);
        let gqd = arr(&s["qd"]);
        let mut q = vec![0.0; model.nv()];
        let mut qd = vec![0.0; model.nv()];
        for (i, &d) in map.iter().enumerate() {
            q[d] = gq[i];
            qd[d] = gqd[i];
        }
        forward_kinematics(model, &mut data, &q).unwrap();
        for arm in 0..2 {
            let tcp = model.arms[arm].tcp;
            let pose = frame_pose(&data, tcp);
            let gp = arr(&s["tcp_pose"][arm]);
            for c in 0..3 {
                upd(0, pose.p[c], gp[c]);
            }
            // quaternion up to sign
            let mq = pose.q.to_array();
            let sign = if mq.iter().zip(&gp[3..]).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
                -1.0
            } else {
                1.0
            };
            for c in 0..4 {
                upd(0, sign * mq[c], gp[3 + c]);
            }
            frame_jacobian(model, &data, tcp, &mut jac);
            let gj = s["tcp_jacobian"][arm].as_array().unwrap();
            for r in 0..6 {
                let row = arr(&gj[r]);
                for (i, &d) in map.iter().enumerate() {
                    upd(1, jac[(r, d)], row[i]);
                }
            }
        }
        crba(model, &mut data, &q).unwrap();
        let gm = s["mass_matrix"].as_array().unwrap();
        for (i, &di) in map.iter().enumerate() {
            let row = arr(&gm[i]);
            for (j, &dj) in map.iter().enumerate() {
                upd(2, data.mass_matrix[(di, dj)], row[j]);
            }
        }
        bias_forces(model, &mut data, &q, &qd).unwrap();
        let gb = arr(&s["bias"]);
        for (i, &d) in map.iter().enumerate() {
            upd(3, data.bias[d], gb[i]);
        }
        // RNEA with an acceleration: tau = H qdd + h (MuJoCo's H and qfrc_bias)
        let qdd: Vec<f64> = (0..model.nv()).map(|k| ((k as f64) * 0.7).sin()).collect();
        rnea(model, &mut data, &q, &qd, &qdd).unwrap();
        for (i, &di) in map.iter().enumerate() {
            let row = arr(&gm[i]);
            let expect: f64 = gb[i]
                + map
                    .iter()
                    .enumerate()
                    .map(|(j, &dj)| row[j] * qdd[dj])
                    .sum::<f64>();
            upd(3, data.tau[di], expect);
        }
    }
    eprintln!(
        "{file}: worst scaled errors pose {:.1e} jacobian {:.1e} H {:.1e} bias {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
}

#[test]
fn lwr_matches_mujoco() {
    let m = common::lwr();
    assert_eq!(m.nv(), 15);
    check_golden(&m, "tests/golden/bimanual_lwr4_mujoco.json");
}

#[test]
fn six_dof_pair_matches_mujoco() {
    let m = common::six();
    assert!(m.shared_dofs.is_empty());
    check_golden(&m, "tests/golden/two_arm6_mujoco.json");
}

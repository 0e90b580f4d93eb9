//! Public dual-arm descriptions (tests/public_robots: Baxter, Centauro, Unitree G1, PR2, Simple
//! Humanoid, TIAGo Pro, from example-robot-data) against pinocchio's answers for them
//! (tests/public_robots/make_golden.py): the loader takes the files as they are (massless and
//! point-mass links on fixed joints, malformed visual elements) and the tool-frame poses,
//! world-aligned Jacobians, mass matrix and inverse dynamics agree within 1e-9 (absolute, or
//! relative above 1). Joints are matched by name (pinocchio orders a link's children
//! alphabetically, we keep the file's order).

mod common;
use common::{arr, close, repo};
use pbd_dualarm::{crba, forward_kinematics, frame_jacobian, frame_pose, rnea, Data, Model};
use serde_json::Value;

const TOL: f64 = 1e-9;
const ROBOTS: [&str; 6] = [
    "baxter",
    "centauro",
    "g1_29dof",
    "pr2",
    "simple_humanoid",
    "tiago_pro",
];

fn check(robot: &str) -> f64 {
    let dir = repo().join("tests/public_robots");
    let g: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("{robot}_pinocchio.json"))).unwrap(),
    )
    .unwrap();
    let tools: Vec<&str> = g["tools"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    let model =
        Model::from_urdf_file(dir.join(format!("{robot}.urdf")), tools[0], tools[1]).unwrap();
    let names = g["joint_names"].as_array().unwrap();
    assert_eq!(names.len(), model.nv(), "{robot}: dof count");
    // pinocchio's index -> our dof
    let map: Vec<usize> = names
        .iter()
        .map(|n| model.joint_index(n.as_str().unwrap()).unwrap())
        .collect();
    let mut data = Data::new(&model);
    let mut jac = nalgebra::DMatrix::zeros(6, model.nv());
    let mut worst = 0.0f64;
    let mut expect = |what: &str, ours: f64, theirs: f64| {
        worst = worst.max((ours - theirs).abs() / theirs.abs().max(1.0));
        assert!(
            close(ours, theirs, TOL),
            "{robot}: {what}: {ours} vs pinocchio {theirs}"
        );
    };
    for s in g["samples"].as_array().unwrap() {
        let ours = |v: &[f64]| {
            let mut out = vec![0.0; model.nv()];
            for (i, &d) in map.iter().enumerate() {
                out[d] = v[i];
            }
            out
        };
        let (q, v, a) = (
            ours(&arr(&s["q"])),
            ours(&arr(&s["v"])),
            ours(&arr(&s["a"])),
        );
        forward_kinematics(&model, &mut data, &q).unwrap();
        for (arm, t) in s["tools"].as_array().unwrap().iter().enumerate() {
            let frame = model.arms[arm].tcp;
            let pose = frame_pose(&data, frame);
            let (p, r) = (arr(&t["p"]), t["R"].as_array().unwrap());
            let rot = pose.q.to_rotation_matrix();
            for i in 0..3 {
                expect("tool position", pose.p[i], p[i]);
                let row = arr(&r[i]);
                for j in 0..3 {
                    expect("tool rotation", rot[(i, j)], row[j]);
                }
            }
            frame_jacobian(&model, &data, frame, &mut jac);
            for (row, theirs) in t["J"].as_array().unwrap().iter().enumerate() {
                for (i, x) in arr(theirs).iter().enumerate() {
                    expect("tool Jacobian", jac[(row, map[i])], *x);
                }
            }
        }
        crba(&model, &mut data, &q).unwrap();
        for (i, row) in s["H"].as_array().unwrap().iter().enumerate() {
            for (j, x) in arr(row).iter().enumerate() {
                expect("mass matrix", data.mass_matrix[(map[i], map[j])], *x);
            }
        }
        rnea(&model, &mut data, &q, &v, &a).unwrap();
        for (i, x) in arr(&s["rnea"]).iter().enumerate() {
            expect("inverse dynamics", data.tau[map[i]], *x);
        }
    }
    worst
}

#[test]
fn public_dual_arm_robots_match_pinocchio() {
    for robot in ROBOTS {
        let worst = check(robot);
        eprintln!("{robot}: worst scaled error {worst:.1e}");
    }
}

//! The counting allocator of the no-allocation tests (`tests/support/counting_alloc.rs`; each
//! test binary declares it as its `#[global_allocator]`) and a minimal plant around the
//! controller's own dynamics.

#![allow(dead_code)] // each test binary uses part of it

use nalgebra::{DVector, Vector3};
use pbd_dualarm::{bias_forces, cooperative_jacobians, crba, Data, Model, Vector12};
use pbd_rt_ctrl::wire::{PlantCommand, PlantState, LAYOUT_VERSION};

#[path = "../../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
#[allow(unused_imports)] // each test binary uses part of it
pub use counting_alloc::{counted, Counting};

/// Tick of the test plants [s].
pub const DT: f64 = 5e-4;

/// A path in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// Writes a `BimanualDmp` JSON for mode "dmp" to `path`: the start pose of the embedded robot's
/// tasks, the relative one moving 1 cm in 50 ms.
pub fn write_small_dmp(path: &std::path::Path) {
    let times: Vec<f64> = (0..101).map(|i| i as f64 * 5e-4).collect();
    let qa = pbd_quat::Quat::normalize(0.0, 0.6, 0.8, 0.0).unwrap();
    let samples: Vec<_> = times
        .iter()
        .map(|t| {
            (
                (vec![0.45, -0.025, 0.95], qa),
                (vec![0.0, 0.33 - 0.2 * t, 0.0], pbd_quat::Quat::IDENTITY),
            )
        })
        .collect();
    let dmp = pbd_dmp::BimanualDmp::fit(pbd_dmp::DmpSettings::default(), &times, &samples).unwrap();
    std::fs::write(path, dmp.to_json()).unwrap();
}

/// The robot (the controller's own model, with the plant's armature) integrated by
/// semi-implicit Euler, pushed at both TCPs by pure forces `f_push` (left, right; world, env on
/// robot), as an operator pushing the wrists.
pub struct MiniPlant {
    pub model: Model,
    pub data: Data,
    pub perm: Vec<usize>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
}

impl MiniPlant {
    pub fn state(&self, seq: u64) -> PlantState {
        let mut st = PlantState {
            seq,
            layout_version: LAYOUT_VERSION,
            sim_time: seq as f64 * DT,
            gripper_state: [1, 1],
            ..PlantState::default().for_robot(&pbd_rt_ctrl::controller::WIRE_JOINTS)
        };
        for i in 0..self.perm.len() {
            st.q[i] = self.q[self.perm[i]];
            st.qdot[i] = self.qd[self.perm[i]];
        }
        st
    }

    pub fn step(&mut self, cmd: &PlantCommand, f_push: &[Vector3<f64>; 2]) {
        let n = self.model.nv();
        cooperative_jacobians(&self.model, &mut self.data, &self.q).unwrap();
        let mut f_tcp = Vector12::zeros();
        f_tcp.fixed_rows_mut::<3>(0).copy_from(&f_push[0]);
        f_tcp.fixed_rows_mut::<3>(6).copy_from(&f_push[1]);
        let tau_ext: DVector<f64> =
            self.data.coop.j_tcp.transpose() * DVector::from_column_slice(f_tcp.as_slice());
        crba(&self.model, &mut self.data, &self.q).unwrap();
        bias_forces(&self.model, &mut self.data, &self.q, &self.qd).unwrap();
        let mut rhs = tau_ext - &self.data.bias;
        for i in 0..self.perm.len() {
            rhs[self.perm[i]] += cmd.tau[i];
        }
        let qdd = self
            .data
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

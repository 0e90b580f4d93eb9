//! The preallocated workspace and results of the algorithms (pinocchio's `Data`): created once
//! per model by [`Data::new`], then filled in place by every algorithm without allocating.

use crate::model::Model;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Preallocated workspace and results (pinocchio's `Data`). Create once per model.
#[derive(Debug, Clone)]
pub struct Data {
    /// World rotation of every link frame (valid after [`crate::forward_kinematics`]).
    pub link_rot: Vec<Matrix3<f64>>,
    /// World position of every link frame.
    pub link_pos: Vec<Vector3<f64>>,
    /// Joint axis of each dof in the world.
    pub axis: Vec<Vector3<f64>>,
    // motion subspace of each dof at the world origin (angular, linear)
    pub(crate) s_ang: Vec<Vector3<f64>>,
    pub(crate) s_lin: Vec<Vector3<f64>>,
    // body twists and spatial accelerations
    pub(crate) v_ang: Vec<Vector3<f64>>,
    pub(crate) v_lin: Vec<Vector3<f64>>,
    pub(crate) a_ang: Vec<Vector3<f64>>,
    pub(crate) a_lin: Vec<Vector3<f64>>,
    // body wrenches
    pub(crate) f_ang: Vec<Vector3<f64>>,
    pub(crate) f_lin: Vec<Vector3<f64>>,
    // world spatial inertia of each body / composite: mass, first moment, inertia at origin
    pub(crate) im: Vec<f64>,
    pub(crate) ih: Vec<Vector3<f64>>,
    pub(crate) ii: Vec<Matrix3<f64>>,
    /// Joint-space inertia matrix `H(q)` (CRBA, symmetric, full).
    pub mass_matrix: DMatrix<f64>,
    /// Joint torques of the last [`rnea`] call.
    pub tau: DVector<f64>,
    /// Bias forces `h(q, qdot) = C(q, qdot) qdot + g(q)` of the last [`bias_forces`] call.
    pub bias: DVector<f64>,
    /// Gravity torques `g(q)` of the last [`gravity_torques`] call.
    pub gravity: DVector<f64>,
    /// Frame Jacobian of the last [`compute_frame_jacobian`] call (6 x nv, `[lin; ang]`).
    pub jacobian: DMatrix<f64>,
    /// Cooperative task space (absolute/relative pose, `T`, `J_e`, `Jdot_e qdot`).
    pub coop: crate::coop::CoopData,
    /// Control-law workspace and result.
    pub control: crate::control::ControlData,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let nl = model.links.len();
        let nv = model.nv();
        let z3 = vec![Vector3::zeros(); nv];
        Data {
            link_rot: vec![Matrix3::identity(); nl],
            link_pos: vec![Vector3::zeros(); nl],
            axis: z3.clone(),
            s_ang: z3.clone(),
            s_lin: z3.clone(),
            v_ang: z3.clone(),
            v_lin: z3.clone(),
            a_ang: z3.clone(),
            a_lin: z3.clone(),
            f_ang: z3.clone(),
            f_lin: z3.clone(),
            im: vec![0.0; nv],
            ih: z3,
            ii: vec![Matrix3::zeros(); nv],
            mass_matrix: DMatrix::zeros(nv, nv),
            tau: DVector::zeros(nv),
            bias: DVector::zeros(nv),
            gravity: DVector::zeros(nv),
            jacobian: DMatrix::zeros(6, nv),
            coop: crate::coop::CoopData::new(model),
            control: crate::control::ControlData::new(model),
        }
    }
}

//! `pbd-dualarm`: the bi-manual robot model of the PbD stack — URDF loading, kinematics,
//! dynamics, the cooperative (absolute/relative) task space and the bi-manual impedance
//! control law of the paper's section IV.
//!
//! # Structure (pinocchio's Model/Data split)
//! - [`Model`]: immutable, built once from any URDF ([`Model::from_urdf_str`]); the two arms
//!   are the chains ending at two named TCP frames; joints on both chains (a torso) are shared.
//! - [`Data`]: every buffer the algorithms need, preallocated by [`Data::new`].
//! - algorithms are free functions `f(&model, &mut data, ...)`; none allocates after set-up
//!   (a counting-allocator test proves it).
//!
//! # Notation and conventions
//! | paper | code | meaning |
//! |---|---|---|
//! | `theta`, `theta-dot` | `q`, `qd` | joint positions/velocities in dof order ([`Model::joints`]) |
//! | `H`, `h` | [`crba`], [`bias_forces`] | joint-space inertia, `C qdot + g` (whole robot: with a torso, `H` is *not* block diagonal) |
//! | `J_i` | `coop.j_tcp` rows `6i..6i+6` | geometric TCP Jacobian, world-aligned, rows `[linear; angular]` |
//! | `p_a, q_a, p_r, q_r` (eq. 1-5) | [`CoopPose`], [`absolute_relative`], [`absolute_relative_near`] | `q_r = conj(q1) q2`, `q_a = q1 q_r^(1/2)` (shortest path, or the branch nearest a hint), `p_r = R_a^T (p2 - p1)` |
//! | `J_a, J_r` (eq. 26-27) | `coop.j_e` = `[J_a; J_r]` = `T(x) [J1; J2]` | exact derivative of eq. 1-4 |
//! | `F_a, M_a, F_r, M_r` (eq. 21-24) | [`force_map`] | `F_e = T^{-T} [F1; M1; F2; M2]` |
//! | `W_a`, `lambda`, `J_e^+` (eq. 32) | [`ControlGains`], [`damped_pseudo_inverse`] | |
//! | `K, D, K_f, K_n` (eq. 29-30) | [`ControlGains`] | 12x12 (6x6 diagonal for `W_a`, nv for `K_n`) |
//! | `kappa, Sigma` (eq. 33-34) | [`adapt_stiffness`] | |
//!
//! *Velocities.* `v_e = [pdot_a; w_a; pdot_r; w_r]` where `pdot` are plain time derivatives of
//! `p_a`, `p_r` and `w_a`, `w_r` are the angular velocities with `qdot = 1/2 w * q`
//! (the DMP convention of eq. 9): `w_a` is world-frame, `w_r = R1^T (w2 - w1)` is in arm 1's
//! frame (which is also the absolute frame's view of `q_r`, since `q_a = q1 q_r^(1/2)` and
//! `q_r` commute). The exact maps (verified by finite differences) are
//! `pdot_a = (v1 + v2)/2`, `w_a = (w1 + w2)/2 - g x (w2 - w1)/2` with `g = tan(theta/4)/theta
//! phi` (`phi` the world rotation vector of `q2 conj(q1)`; the paper's print uses `g = 0`),
//! `pdot_r = R_a^T (v2 - v1 - w_a x (p2 - p1))`. The paper's print of eq. 27 differs
//! (sign of the `Lambda` term, `R_a^T` on the angular rows); per the errata of docs/architecture.md the
//! verified derivation is used.
//!
//! *Forces.* TCP wrenches `F_i, M_i` are world-frame at the TCP points and are the wrenches
//! the robot *exerts on the environment*. `F_e = T^{-T} F`, hence `F_e . v_e = sum F_i . t_i`
//! and `J_e^T F_e = sum J_i^T F_i`. Position part: `F_a = F1 + F2`, `F_r = R_a^T (F2 - F1)/2`
//! (print: `(F1 - F2)/2`, opposite sign because `p_r` points from arm 1 to arm 2);
//! `M_a, M_r` include the lever-arm terms of the exact dual.
//!
//! *Errors.* Orientation errors of eq. 31 are rotation vectors `2 log(q_n conj(q))`
//! ([`pbd_quat::rotation_error`], docs/architecture.md section 3), so `K` multiplies radians.
//!
//! See [`control`] for the control law's conventions (weighting by `W_a`, saturation).
//!
//! # Conventions chosen where the paper's print is ambiguous or wrong
//! 1. Eq. 5: [`absolute_relative`] takes the half rotation on the shortest path (`q_r`
//!    stored with `w >= 0`, angle in `[0, pi]`), so `q_a` is the midway orientation. Eq. 5 is
//!    singular at a relative rotation of 180 deg (two parts held facing each other, the
//!    reference task): there the shortest-path branch flips with noise and `q_a` jumps by
//!    180 deg. [`absolute_relative_near`] picks the branch whose `q_a` is closest to a hint and
//!    stores `q_r` with that branch's sign; the control law uses the reference's `q_a` as the
//!    hint, so the task error stays continuous. [`arms_from_absolute_relative`] inverts either
//!    branch exactly (it takes the half of `q_r` as signed).
//! 2. Eq. 3: `p_r` is expressed in the absolute frame and points from arm 1 to arm 2.
//! 3. Eq. 26-27: `w_r` is the angular velocity of `q_r` with `qdot_r = 1/2 w_r q_r`
//!    (`= R1^T (w2 - w1)`), not `R_a^T (w2 - w1)`; `w_a` includes the exact
//!    `-g x (w2 - w1) / 2` term; `pdot_r` has `+ R_a^T [p2 - p1]x w_a`. All verified by
//!    central differences of the pose maps (<= 1e-6, observed ~1e-9).
//! 4. Eq. 21-24: derived as the kinetostatic dual (`F_e = T^{-T} F`), observed
//!    `|F_e.v_e - F.t| / (|F||t|) ~ 1e-16`; `F_r = R_a^T (F2 - F1)/2` (print: `F1 - F2`), and
//!    `F_a = F1 + F2` in world axes (print: each force rotated into its own TCP frame).
//! 5. Eq. 28: `J_e^T F_e` (errata), with the `W_a`-weighted `J_e`; `H`, `h` of the whole
//!    robot (the print's block-diagonal `H_e` is only exact without a shared torso).
//! 6. Eq. 31: rotation errors are `2 log(q_n conj(q))` (rotation vectors, docs/architecture.md section 3).
//! 7. `W_a` weights rows of the task equation (Chiaverini-style weighted DLS), see [`control`].
//! 8. Eq. 29 acts as a wrench (`K e + D edot + K_f (F_d - F_e)` through `J_w^T`) and the
//!    nominal acceleration through the task-space inertia, so a wrench `F` deflects the task by
//!    `K^{-1} F` (`K` in N/m and N m/rad as in the paper's experiments), see [`control`].
//!
//! # Frames updated by each algorithm
//! [`forward_kinematics`] and [`control_law`] update every frame; [`compute_frame_jacobian`]
//! only the frame's support (pinocchio's semantics); [`crba`], [`rnea`], [`bias_forces`] and
//! [`gravity_torques`] only the links the dynamics needs (not the TCP/sensor leaves).

pub mod algorithms;
pub mod control;
pub mod coop;
pub mod data;
pub mod error;
pub mod linalg;
pub mod model;
mod urdf_locate;

pub use algorithms::{
    bias_forces, compute_frame_jacobian, crba, forward_kinematics, frame_jacobian, frame_jdot_qdot,
    frame_pose, gravity_torques, quat_from_rotation, rnea, Data, Pose,
};
pub use control::{
    adapt_stiffness, adapted_stiffness_matrix, control_law, damped_pseudo_inverse,
    joint_limit_band_velocity, joint_limit_velocity, manipulability, manipulability_of,
    null_space_projector, singularity_avoidance_velocity, ControlGains, ControlInput,
    ControlReport, Damping, Reference,
};
pub use coop::{
    absolute_relative, absolute_relative_branch, absolute_relative_near,
    arms_from_absolute_relative, cooperative_jacobians, cooperative_state, cooperative_state_near,
    force_map, force_map_inverse, task_velocity, with_relative, CoopGeometry, CoopPose, Matrix12,
    Vector12,
};
pub use error::DualArmError;
pub use model::{
    AxisKind, Body, Joint, JointKind, Link, LoadOptions, LoadWarning, Model, Sign,
    INERTIA_NEGATIVE_TOL, URDF_MASS_MAX, URDF_ORIGIN_MAX,
};

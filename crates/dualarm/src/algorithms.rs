//! The kinematics and dynamics algorithms on the preallocated [`Data`] (pinocchio style:
//! `algorithm(&model, &mut data, ...)`). Nothing here allocates after [`Data::new`].
//!
//! All quantities are world-frame. Internally, spatial vectors are Plücker coordinates at the
//! world origin, `(angular; linear)`: a body's twist is `(omega, v_O)` with `v_O` the velocity
//! of the body point passing through the origin, and a wrench is `(n_O, f)`. Public results
//! (Jacobians, `J-dot q-dot`) use the robotics convention `[linear; angular]` at a frame point.

use crate::error::DualArmError;
use crate::model::{AxisKind, JointKind, Model, Sign};
use nalgebra::{DMatrix, Matrix3, Vector3, Vector6};
use pbd_quat::Quat;

pub use crate::data::Data;

/// A pose: position and unit quaternion (w, x, y, z) of a frame in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub p: Vector3<f64>,
    pub q: Quat,
}

impl Pose {
    pub fn new(p: Vector3<f64>, q: Quat) -> Self {
        Pose { p, q }
    }
}

pub(crate) fn check_vec(what: &'static str, v: &[f64], n: usize) -> Result<(), DualArmError> {
    if v.len() != n {
        return Err(DualArmError::WrongLength {
            what,
            expected: n,
            got: v.len(),
        });
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(DualArmError::NonFinite(what));
    }
    Ok(())
}

#[inline]
fn axis_rotation(a: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = pbd_quat::skew(a);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// `r * Rot(axis, angle)` with a fast path for (signed) coordinate axes.
#[inline]
fn rotate_about(r: &Matrix3<f64>, kind: AxisKind, axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    match kind {
        AxisKind::Coordinate { index, sign } => {
            let (mut s, c) = crate::linalg::sin_cos(angle);
            if sign == Sign::Minus {
                s = -s;
            }
            // columns (i, j, k) cyclic: Rot_k(q) mixes columns i and j
            let (i, j) = match index {
                0 => (1, 2),
                1 => (2, 0),
                _ => (0, 1),
            };
            let ci = r.column(i).into_owned();
            let cj = r.column(j).into_owned();
            let mut out = *r;
            out.set_column(i, &(ci * c + cj * s));
            out.set_column(j, &(cj * c - ci * s));
            out
        }
        AxisKind::General => r * axis_rotation(axis, angle),
    }
}

/// Pose of link `k` from its parent's (which must be current) and the joint value.
#[inline]
fn fk_link(model: &Model, data: &mut Data, k: usize, q: &[f64]) {
    let l = &model.links[k];
    let (pr, pp) = match l.parent {
        Some(p) => (data.link_rot[p], data.link_pos[p]),
        None => (Matrix3::identity(), Vector3::zeros()),
    };
    let mut r = if l.origin_is_identity {
        pr
    } else {
        pr * l.origin_rot
    };
    let mut p = pp + pr * l.origin_pos;
    if let Some(d) = l.dof {
        match l.kind {
            JointKind::Revolute => r = rotate_about(&r, l.axis_kind, &l.axis, q[d]),
            JointKind::Prismatic => p += r * (l.axis * q[d]),
            JointKind::Fixed => {}
        }
        let a = match l.axis_kind {
            AxisKind::Coordinate { index, sign } => {
                let col = r.column(index).into_owned();
                if sign == Sign::Minus {
                    -col
                } else {
                    col
                }
            }
            AxisKind::General => r * l.axis,
        };
        data.axis[d] = a;
        match l.kind {
            JointKind::Prismatic => {
                data.s_ang[d] = Vector3::zeros();
                data.s_lin[d] = a;
            }
            _ => {
                data.s_ang[d] = a;
                data.s_lin[d] = p.cross(&a);
            }
        }
    }
    data.link_rot[k] = r;
    data.link_pos[k] = p;
}

/// Forward kinematics of every link frame and the world joint axes (no validation).
pub(crate) fn fk_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    for k in 0..model.links.len() {
        fk_link(model, data, k, q);
    }
}

/// Forward kinematics of the links the dynamics needs (no TCP or sensor leaves).
pub(crate) fn fk_dynamics(model: &Model, data: &mut Data, q: &[f64]) {
    for &k in &model.dynamics_links {
        fk_link(model, data, k, q);
    }
}

/// Forward kinematics of the links from the root to `frame` only (pinocchio's
/// `computeFrameJacobian` semantics: other frames are not updated).
pub(crate) fn fk_support(model: &Model, data: &mut Data, frame: usize, q: &[f64]) {
    for &k in &model.links[frame].support {
        fk_link(model, data, k, q);
    }
}

/// Forward kinematics: world pose of every frame (link) for configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    fk_unchecked(model, data, q);
    Ok(())
}

/// Rotation matrix (from FK, hence orthonormal) to quaternion without allocation, `w >= 0`.
pub fn quat_from_rotation(m: &Matrix3<f64>) -> Quat {
    Quat::from_orthonormal_matrix(m)
}

/// Pose of a frame after [`forward_kinematics`] (allocation-free).
pub fn frame_pose(data: &Data, frame: usize) -> Pose {
    Pose {
        p: data.link_pos[frame],
        q: quat_from_rotation(&data.link_rot[frame]),
    }
}

/// Geometric Jacobian of `frame` after [`forward_kinematics`]: world-aligned, at the frame
/// origin, rows `[linear; angular]`, `[v; omega] = J qdot`. Writes into `jac` (6 x nv).
pub fn frame_jacobian(model: &Model, data: &Data, frame: usize, jac: &mut DMatrix<f64>) {
    jac.as_mut_slice().fill(0.0);
    let pf = data.link_pos[frame];
    let mut k = Some(frame);
    while let Some(i) = k {
        let l = &model.links[i];
        if let Some(d) = l.dof {
            let a = data.axis[d];
            match l.kind {
                JointKind::Prismatic => {
                    jac[(0, d)] = a.x;
                    jac[(1, d)] = a.y;
                    jac[(2, d)] = a.z;
                }
                _ => {
                    let v = a.cross(&(pf - data.link_pos[i]));
                    jac[(0, d)] = v.x;
                    jac[(1, d)] = v.y;
                    jac[(2, d)] = v.z;
                    jac[(3, d)] = a.x;
                    jac[(4, d)] = a.y;
                    jac[(5, d)] = a.z;
                }
            }
        }
        k = l.parent;
    }
}

/// Runs FK for `q` along the frame's support (other frames are not updated, as in
/// pinocchio's `computeFrameJacobian`) and writes the Jacobian of `frame` into
/// `data.jacobian`.
pub fn compute_frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    frame: usize,
) -> Result<(), DualArmError> {
    check_frame(model, frame)?;
    check_vec("q", q, model.nv())?;
    fk_support(model, data, frame, q);
    let mut jac = std::mem::take(&mut data.jacobian);
    frame_jacobian(model, data, frame, &mut jac);
    data.jacobian = jac;
    Ok(())
}

pub(crate) fn check_frame(model: &Model, frame: usize) -> Result<(), DualArmError> {
    if frame >= model.links.len() {
        return Err(DualArmError::InvalidArgument {
            what: "frame",
            reason: format!("index {frame} >= {} frames", model.links.len()),
        });
    }
    Ok(())
}

/// Forward velocity/acceleration pass (after FK): body twists and spatial accelerations
/// for `qdot`, `qddot` and a base acceleration (`-gravity` for inverse dynamics).
fn forward_motion(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: Option<&[f64]>,
    base_lin_acc: Vector3<f64>,
) {
    for (b, body) in model.bodies.iter().enumerate() {
        let (pw, pv, paw, pav) = match body.parent {
            Some(p) => (data.v_ang[p], data.v_lin[p], data.a_ang[p], data.a_lin[p]),
            None => (
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
                base_lin_acc,
            ),
        };
        let sa = data.s_ang[b];
        let sl = data.s_lin[b];
        let w = pw + sa * qd[b];
        let v = pv + sl * qd[b];
        // A = A_p + S qdd + V x_m (S qd)
        let (xa, xl) = (sa * qd[b], sl * qd[b]);
        let mut aw = paw + w.cross(&xa);
        let mut av = pav + w.cross(&xl) + v.cross(&xa);
        if let Some(qdd) = qdd {
            aw += sa * qdd[b];
            av += sl * qdd[b];
        }
        data.v_ang[b] = w;
        data.v_lin[b] = v;
        data.a_ang[b] = aw;
        data.a_lin[b] = av;
    }
}

/// World spatial inertia (mass, first moment, inertia at the origin) of every body.
fn world_inertias(model: &Model, data: &mut Data) {
    for (b, body) in model.bodies.iter().enumerate() {
        let r = data.link_rot[body.link];
        let c = data.link_pos[body.link] + r * body.com; // world COM
        let m = body.mass;
        // I_O = R I_c R^T + m ([c]x^T [c]x)
        let ic = r * body.inertia_com * r.transpose();
        let cc = c.dot(&c);
        let mut i_o = ic - (c * c.transpose()) * m;
        i_o[(0, 0)] += m * cc;
        i_o[(1, 1)] += m * cc;
        i_o[(2, 2)] += m * cc;
        data.im[b] = m;
        data.ih[b] = c * m;
        data.ii[b] = i_o;
    }
}

#[inline]
fn inertia_times(
    m: f64,
    h: &Vector3<f64>,
    i: &Matrix3<f64>,
    w: &Vector3<f64>,
    v: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    (i * w + h.cross(v), v * m - h.cross(w))
}

fn rnea_unchecked(model: &Model, data: &mut Data, qd: &[f64], qdd: Option<&[f64]>, g: bool) {
    let base = if g { -model.gravity } else { Vector3::zeros() };
    forward_motion(model, data, qd, qdd, base);
    world_inertias(model, data);
    for b in 0..model.bodies.len() {
        let (w, v) = (data.v_ang[b], data.v_lin[b]);
        let (n1, f1) = inertia_times(
            data.im[b],
            &data.ih[b],
            &data.ii[b],
            &data.a_ang[b],
            &data.a_lin[b],
        );
        let (n2, f2) = inertia_times(data.im[b], &data.ih[b], &data.ii[b], &w, &v);
        // f = I A + V x_f (I V)
        data.f_ang[b] = n1 + w.cross(&n2) + v.cross(&f2);
        data.f_lin[b] = f1 + w.cross(&f2);
    }
    for b in (0..model.bodies.len()).rev() {
        let (n, f) = (data.f_ang[b], data.f_lin[b]);
        data.tau[b] = data.s_ang[b].dot(&n) + data.s_lin[b].dot(&f);
        if let Some(qdd) = qdd {
            data.tau[b] += model.joints[b].armature * qdd[b];
        }
        if let Some(p) = model.bodies[b].parent {
            data.f_ang[p] += n;
            data.f_lin[p] += f;
        }
    }
}

/// Recursive Newton-Euler inverse dynamics `tau = H(q) qddot + C(q, qdot) qdot + g(q)`,
/// written to `data.tau`.
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<(), DualArmError> {
    let n = model.nv();
    check_vec("q", q, n)?;
    check_vec("qdot", qd, n)?;
    check_vec("qddot", qdd, n)?;
    fk_dynamics(model, data, q);
    rnea_unchecked(model, data, qd, Some(qdd), true);
    Ok(())
}

/// Bias forces `h(q, qdot) = C qdot + g` (RNEA with zero acceleration; MuJoCo's
/// `qfrc_bias`), written to `data.bias`.
pub fn bias_forces(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DualArmError> {
    let n = model.nv();
    check_vec("q", q, n)?;
    check_vec("qdot", qd, n)?;
    fk_dynamics(model, data, q);
    rnea_unchecked(model, data, qd, None, true);
    data.bias
        .as_mut_slice()
        .copy_from_slice(data.tau.as_slice());
    Ok(())
}

/// Gravity torques `g(q)`, written to `data.gravity`.
pub fn gravity_torques(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DualArmError> {
    let n = model.nv();
    check_vec("q", q, n)?;
    fk_dynamics(model, data, q);
    rnea_zero_velocity(model, data);
    data.gravity
        .as_mut_slice()
        .copy_from_slice(data.tau.as_slice());
    Ok(())
}

fn rnea_zero_velocity(model: &Model, data: &mut Data) {
    let base = -model.gravity;
    for (b, body) in model.bodies.iter().enumerate() {
        data.v_ang[b] = Vector3::zeros();
        data.v_lin[b] = Vector3::zeros();
        data.a_ang[b] = Vector3::zeros();
        data.a_lin[b] = match body.parent {
            Some(p) => data.a_lin[p],
            None => base,
        };
    }
    world_inertias(model, data);
    for b in 0..model.bodies.len() {
        let (n1, f1) = inertia_times(
            data.im[b],
            &data.ih[b],
            &data.ii[b],
            &data.a_ang[b],
            &data.a_lin[b],
        );
        data.f_ang[b] = n1;
        data.f_lin[b] = f1;
    }
    for b in (0..model.bodies.len()).rev() {
        let (n, f) = (data.f_ang[b], data.f_lin[b]);
        data.tau[b] = data.s_ang[b].dot(&n) + data.s_lin[b].dot(&f);
        if let Some(p) = model.bodies[b].parent {
            data.f_ang[p] += n;
            data.f_lin[p] += f;
        }
    }
}

/// After FK: the CRBA on the current link poses (no validation).
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data) {
    world_inertias(model, data);
    let nb = model.bodies.len();
    for b in (0..nb).rev() {
        if let Some(p) = model.bodies[b].parent {
            let (m, h, i) = (data.im[b], data.ih[b], data.ii[b]);
            data.im[p] += m;
            data.ih[p] += h;
            data.ii[p] += i;
        }
    }
    for b in 0..nb {
        let (n, f) = inertia_times(
            data.im[b],
            &data.ih[b],
            &data.ii[b],
            &data.s_ang[b],
            &data.s_lin[b],
        );
        let mut j = Some(b);
        while let Some(k) = j {
            let hkb = data.s_ang[k].dot(&n) + data.s_lin[k].dot(&f);
            data.mass_matrix[(k, b)] = hkb;
            data.mass_matrix[(b, k)] = hkb;
            j = model.bodies[k].parent;
        }
    }
    // entries of dofs not on a common chain are structurally zero: never written, they keep
    // the zeros of `Data::new`
    for (b, joint) in model.joints.iter().enumerate() {
        data.mass_matrix[(b, b)] += joint.armature;
    }
}

/// Composite-rigid-body algorithm: the joint-space inertia matrix `H(q)` (full, symmetric),
/// written to `data.mass_matrix`.
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    fk_dynamics(model, data, q);
    crba_unchecked(model, data);
    Ok(())
}

/// After FK: `J-dot qdot` of `frame` for `qdot` (world-aligned, `[linear; angular]`): the
/// frame point's classical acceleration and the angular acceleration at zero `qddot`.
/// Also leaves the twist `[v; omega]` of the frame in the second return value.
pub(crate) fn frame_jdot_qdot_after_fk(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    frame: usize,
    motion_ready: bool,
) -> (Vector6<f64>, Vector6<f64>) {
    if !motion_ready {
        forward_motion(model, data, qd, None, Vector3::zeros());
    }
    match model.links[frame].body {
        None => (Vector6::zeros(), Vector6::zeros()),
        Some(b) => {
            let p = data.link_pos[frame];
            let (w, v) = (data.v_ang[b], data.v_lin[b]);
            let (aw, av) = (data.a_ang[b], data.a_lin[b]);
            let vp = v + w.cross(&p);
            let ap = av + aw.cross(&p) + w.cross(&vp);
            (
                Vector6::new(ap.x, ap.y, ap.z, aw.x, aw.y, aw.z),
                Vector6::new(vp.x, vp.y, vp.z, w.x, w.y, w.z),
            )
        }
    }
}

/// Prepares the velocity/acceleration pass (zero qddot, no gravity) after FK.
pub(crate) fn motion_pass(model: &Model, data: &mut Data, qd: &[f64]) {
    forward_motion(model, data, qd, None, Vector3::zeros());
}

/// `J-dot(q, qdot) qdot` of `frame` (world-aligned, `[linear; angular]`, the acceleration of
/// the frame point at zero joint acceleration).
pub fn frame_jdot_qdot(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    frame: usize,
) -> Result<Vector6<f64>, DualArmError> {
    check_frame(model, frame)?;
    check_vec("q", q, model.nv())?;
    check_vec("qdot", qd, model.nv())?;
    fk_unchecked(model, data, q);
    Ok(frame_jdot_qdot_after_fk(model, data, qd, frame, false).0)
}

/// After FK: bias forces `h(q, qdot)` into `data.bias` (clobbers the motion buffers).
pub(crate) fn bias_after_fk(model: &Model, data: &mut Data, qd: &[f64]) {
    rnea_unchecked(model, data, qd, None, true);
    data.bias
        .as_mut_slice()
        .copy_from_slice(data.tau.as_slice());
}

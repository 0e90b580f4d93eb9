//! The cooperative task space of a bi-manual robot (paper section II eq. 1-5 and section IV
//! eq. 21-27), derived exactly from the pose maps (see the crate docs for the conventions).
//!
//! TCP twists and wrenches are world-frame at the TCP points, stacked arm 1 then arm 2:
//! `t = [v1; w1; v2; w2]`, `F = [F1; M1; F2; M2]`. Extended task velocities and wrenches are
//! `v_e = [pdot_a; w_a; pdot_r; w_r]`, `F_e = [F_a; M_a; F_r; M_r]`, with `v_e = T(x) t` and
//! `F_e = T(x)^{-T} F`, so that `F_e . v_e = F . t` (virtual power).

use crate::algorithms::{
    check_vec, fk_unchecked, frame_jacobian, frame_jdot_qdot_after_fk, frame_pose, motion_pass,
    Data, Pose,
};
use crate::error::DualArmError;
use crate::model::Model;
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use pbd_quat::{skew, Quat};

pub type Vector12 = SVector<f64, 12>;
pub type Matrix12 = SMatrix<f64, 12, 12>;

/// Absolute and relative coordinates of eq. 1-4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoopPose {
    /// Eq. 1: `p_a = (p1 + p2) / 2` (world).
    pub p_a: Vector3<f64>,
    /// Eq. 2, 5: `q_a = q1 * q_r^(1/2)` on the shortest path (world).
    pub q_a: Quat,
    /// Eq. 3: `p_r = R_a^T (p2 - p1)`, the relative position in the absolute frame.
    pub p_r: Vector3<f64>,
    /// Eq. 4: `q_r = conj(q1) * q2` (arm 2 in the frame of arm 1, sign as computed).
    pub q_r: Quat,
}

impl Default for CoopPose {
    fn default() -> Self {
        CoopPose {
            p_a: Vector3::zeros(),
            q_a: Quat::IDENTITY,
            p_r: Vector3::zeros(),
            q_r: Quat::IDENTITY,
        }
    }
}

/// `q_r^(1/2) = exp(log(q_r) / 2)` for `q_r` as signed: `q_r` and `-q_r` are the same
/// rotation but give the two branches of eq. 5 (halves of `theta` and of `theta - 2 pi`).
#[inline]
fn half_relative(q_r: &Quat) -> Quat {
    Quat::exp(&(0.5 * q_r.log()))
}

fn coop_pose(arm1: &Pose, arm2: &Pose, q_r: Quat) -> CoopPose {
    let q_a = arm1.q * half_relative(&q_r);
    CoopPose {
        p_a: 0.5 * (arm1.p + arm2.p),
        q_a,
        p_r: q_a.conj().rotate(&(arm2.p - arm1.p)),
        q_r,
    }
}

/// Eq. 1-5: absolute and relative coordinates from the two arm poses, on the shortest-path
/// branch of eq. 5 (`q_r` with `w >= 0`, `q_a` half way between the arms).
pub fn absolute_relative(arm1: &Pose, arm2: &Pose) -> CoopPose {
    coop_pose(arm1, arm2, (arm1.q.conj() * arm2.q).canonical())
}

/// Eq. 1-5 on the branch of eq. 5 whose `q_a` is closest to `q_a_hint` (e.g. the reference
/// being tracked, or the previous sample). Needed where the relative rotation is near
/// 180 deg (two tubes held facing each other): there the shortest-path branch flips with
/// noise and `q_a` would jump by 180 deg. `q_r` is stored with the sign of its branch;
/// [`arms_from_absolute_relative`] inverts either branch exactly.
pub fn absolute_relative_near(arm1: &Pose, arm2: &Pose, q_a_hint: &Quat) -> CoopPose {
    let short = absolute_relative(arm1, arm2);
    let long = coop_pose(arm1, arm2, short.q_r.negated());
    if long.q_a.dot(q_a_hint).abs() > short.q_a.dot(q_a_hint).abs() {
        long
    } else {
        short
    }
}

/// Eq. 1-5 on the branch of eq. 5 nearest `q_a_hint` ([`absolute_relative_near`]), or on the
/// shortest-path branch without a hint ([`absolute_relative`]): the one place that choice is
/// made.
pub fn absolute_relative_branch(arm1: &Pose, arm2: &Pose, q_a_hint: Option<&Quat>) -> CoopPose {
    match q_a_hint {
        Some(hint) => absolute_relative_near(arm1, arm2, hint),
        None => absolute_relative(arm1, arm2),
    }
}

/// Eq. 1-5 from arm 1's pose and the relative pose (`p_r`, `q_r` as signed): arm 2 is
/// `q2 = q1 q_r`, `p2 = p1 + R_a p_r` with `q_a = q1 q_r^(1/2)`.
pub fn with_relative(arm1: &Pose, p_r: &Vector3<f64>, q_r: &Quat) -> CoopPose {
    let q_a = arm1.q * half_relative(q_r);
    CoopPose {
        p_a: arm1.p + 0.5 * q_a.rotate(p_r),
        q_a,
        p_r: *p_r,
        q_r: *q_r,
    }
}

/// The exact inverse of [`absolute_relative`] and [`absolute_relative_near`]:
/// `q1 = q_a * conj(q_r^(1/2))`, `q2 = q1 * q_r`, `p1,2 = p_a -/+ R_a p_r / 2`.
pub fn arms_from_absolute_relative(c: &CoopPose) -> (Pose, Pose) {
    let q1 = c.q_a * half_relative(&c.q_r).conj();
    let q2 = q1 * c.q_r;
    let d = c.q_a.rotate(&c.p_r);
    (
        Pose::new(c.p_a - 0.5 * d, q1),
        Pose::new(c.p_a + 0.5 * d, q2),
    )
}

/// `f(theta) = tan(theta/4) / theta` and `c(theta) = f'(theta) / theta`.
#[inline]
fn f_and_c(theta: f64) -> (f64, f64) {
    if theta < 1e-2 {
        let t2 = theta * theta;
        (
            0.25 + t2 / 192.0 + t2 * t2 / 7680.0,
            1.0 / 96.0 + t2 / 1920.0,
        )
    } else {
        let t = (0.25 * theta).tan();
        let sec2 = 1.0 + t * t;
        let f = t / theta;
        let fp = (0.25 * theta * sec2 - t) / (theta * theta);
        (f, fp / theta)
    }
}

/// Inverse of the SO(3) left Jacobian, `phidot = J_l(phi)^{-1} omega`.
#[inline]
fn left_jacobian_inv(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let beta = if theta < 1e-2 {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let h = 0.5 * theta;
        1.0 / (theta * theta) - h.cos() / (h.sin() * 2.0 * theta)
    };
    let k = skew(phi);
    Matrix3::identity() - 0.5 * k + beta * k * k
}

/// State-dependent geometry of the velocity map `T(x)`.
#[derive(Debug, Clone, Copy)]
pub struct CoopGeometry {
    pub pose: CoopPose,
    /// Rotation of arm 1 and of the absolute frame.
    pub r1: Matrix3<f64>,
    pub r2: Matrix3<f64>,
    pub ra: Matrix3<f64>,
    /// `d = p2 - p1` (world).
    pub d: Vector3<f64>,
    /// Rotation vector (world) of `q2 * conj(q1)` on the pose's branch of eq. 5
    /// (angle in `[0, 2 pi)`; beyond `pi` on the long branch).
    pub phi_w: Vector3<f64>,
    /// `g = tan(theta/4)/theta * phi_w`: `w_a = (w1 + w2)/2 - g x (w2 - w1) / 2`.
    pub g: Vector3<f64>,
}

impl CoopGeometry {
    /// On the shortest-path branch of eq. 5 ([`absolute_relative`]).
    pub fn new(arm1: &Pose, arm2: &Pose) -> Self {
        Self::from_pose(arm1, arm2, absolute_relative(arm1, arm2))
    }

    /// On the branch given by `pose` (from [`absolute_relative`] or
    /// [`absolute_relative_near`] of the same arm poses).
    pub fn from_pose(arm1: &Pose, arm2: &Pose, pose: CoopPose) -> Self {
        let r1 = arm1.q.to_rotation_matrix();
        let phi_r = 2.0 * pose.q_r.log();
        let phi_w = r1 * phi_r;
        let (f, _) = f_and_c(phi_w.norm());
        CoopGeometry {
            pose,
            r1,
            r2: arm2.q.to_rotation_matrix(),
            ra: pose.q_a.to_rotation_matrix(),
            d: arm2.p - arm1.p,
            phi_w,
            g: f * phi_w,
        }
    }

    /// The velocity map: `v_e = T t` with `t = [v1; w1; v2; w2]` (eq. 26-27, derived).
    pub fn velocity_map(&self) -> Matrix12 {
        let i = Matrix3::identity();
        let gx = skew(&self.g);
        let a1 = 0.5 * (i + gx);
        let a2 = 0.5 * (i - gx);
        let rat = self.ra.transpose();
        let dx = skew(&self.d);
        let mut t = Matrix12::zeros();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&(0.5 * i));
        t.fixed_view_mut::<3, 3>(0, 6).copy_from(&(0.5 * i));
        t.fixed_view_mut::<3, 3>(3, 3).copy_from(&a1);
        t.fixed_view_mut::<3, 3>(3, 9).copy_from(&a2);
        t.fixed_view_mut::<3, 3>(6, 0).copy_from(&(-rat));
        t.fixed_view_mut::<3, 3>(6, 3).copy_from(&(rat * dx * a1));
        t.fixed_view_mut::<3, 3>(6, 6).copy_from(&rat);
        t.fixed_view_mut::<3, 3>(6, 9).copy_from(&(rat * dx * a2));
        t.fixed_view_mut::<3, 3>(9, 3)
            .copy_from(&(-self.r1.transpose()));
        t.fixed_view_mut::<3, 3>(9, 9)
            .copy_from(&self.r1.transpose());
        t
    }

    /// The exact inverse of [`CoopGeometry::velocity_map`]: `t = T^{-1} v_e`.
    pub fn velocity_map_inverse(&self) -> Matrix12 {
        let i = Matrix3::identity();
        let gx = skew(&self.g);
        let dx = skew(&self.d);
        let mut t = Matrix12::zeros();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&i);
        t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(0.5 * dx));
        t.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-0.5 * self.ra));
        t.fixed_view_mut::<3, 3>(3, 3).copy_from(&i);
        t.fixed_view_mut::<3, 3>(3, 9)
            .copy_from(&(0.5 * (gx - i) * self.r1));
        t.fixed_view_mut::<3, 3>(6, 0).copy_from(&i);
        t.fixed_view_mut::<3, 3>(6, 3).copy_from(&(-0.5 * dx));
        t.fixed_view_mut::<3, 3>(6, 6).copy_from(&(0.5 * self.ra));
        t.fixed_view_mut::<3, 3>(9, 3).copy_from(&i);
        t.fixed_view_mut::<3, 3>(9, 9)
            .copy_from(&(0.5 * (gx + i) * self.r1));
        t
    }

    /// `d/dt (v_e)` from the TCP twists `t` and TCP accelerations `tdot`
    /// (`[a1; alpha1; a2; alpha2]`, classical point accelerations): `T tdot + Tdot t`.
    /// With `tdot = Jdot qdot` this is `Jdot_e qdot`.
    pub fn task_acceleration(&self, t: &Vector12, tdot: &Vector12) -> Vector12 {
        let v1 = t.fixed_rows::<3>(0).into_owned();
        let w1 = t.fixed_rows::<3>(3).into_owned();
        let v2 = t.fixed_rows::<3>(6).into_owned();
        let w2 = t.fixed_rows::<3>(9).into_owned();
        let a1 = tdot.fixed_rows::<3>(0).into_owned();
        let al1 = tdot.fixed_rows::<3>(3).into_owned();
        let a2 = tdot.fixed_rows::<3>(6).into_owned();
        let al2 = tdot.fixed_rows::<3>(9).into_owned();
        let g = self.g;
        let d = self.d;
        let w_a = 0.5 * (w1 + w2) - 0.5 * g.cross(&(w2 - w1));
        // gdot = c(theta) (phi . phidot) phi + f(theta) phidot, phidot = J_l^{-1} w_w
        let theta = self.phi_w.norm();
        let (f, c) = f_and_c(theta);
        let r_w = self.r2 * self.r1.transpose();
        let w_w = w2 - r_w * w1;
        let phidot = left_jacobian_inv(&self.phi_w) * w_w;
        let gdot = c * self.phi_w.dot(&phidot) * self.phi_w + f * phidot;
        let wdot_a = 0.5 * (al1 + al2) - 0.5 * gdot.cross(&(w2 - w1)) - 0.5 * g.cross(&(al2 - al1));
        let dv = v2 - v1;
        let da = a2 - a1;
        let rat = self.ra.transpose();
        let pdd_r =
            rat * (da - wdot_a.cross(&d) - 2.0 * w_a.cross(&dv) + w_a.cross(&w_a.cross(&d)));
        let wdot_r = self.r1.transpose() * (al2 - al1 - w1.cross(&w2));
        let pdd_a = 0.5 * (a1 + a2);
        let mut out = Vector12::zeros();
        out.fixed_rows_mut::<3>(0).copy_from(&pdd_a);
        out.fixed_rows_mut::<3>(3).copy_from(&wdot_a);
        out.fixed_rows_mut::<3>(6).copy_from(&pdd_r);
        out.fixed_rows_mut::<3>(9).copy_from(&wdot_r);
        out
    }
}

/// Eq. 21-24 (derived as the kinetostatic dual of `T`): extended wrench
/// `F_e = [F_a; M_a; F_r; M_r] = T^{-T} [F1; M1; F2; M2]` from world-frame TCP wrenches.
/// Position part: `F_a = F1 + F2`, `F_r = R_a^T (F2 - F1) / 2`.
pub fn force_map(arm1: &Pose, arm2: &Pose, f_tcp: &Vector12) -> Vector12 {
    let g = CoopGeometry::new(arm1, arm2);
    g.velocity_map_inverse().tr_mul(f_tcp)
}

/// Inverse of [`force_map`]: TCP wrenches from the extended wrench, `F = T^T F_e`.
pub fn force_map_inverse(arm1: &Pose, arm2: &Pose, f_e: &Vector12) -> Vector12 {
    let g = CoopGeometry::new(arm1, arm2);
    g.velocity_map().tr_mul(f_e)
}

/// Extended task velocity `v_e = T t` from the two TCP twists.
pub fn task_velocity(arm1: &Pose, arm2: &Pose, t: &Vector12) -> Vector12 {
    CoopGeometry::new(arm1, arm2).velocity_map() * t
}

/// Cooperative-task-space workspace (part of [`Data`]).
#[derive(Debug, Clone)]
pub struct CoopData {
    /// TCP poses of arm 1 and arm 2.
    pub arm_pose: [Pose; 2],
    pub geometry: CoopGeometry,
    /// `T(x)` and its inverse.
    pub t: Matrix12,
    pub t_inv: Matrix12,
    /// Stacked TCP Jacobians `[J1; J2]` (12 x nv, each `[lin; ang]`, world-aligned).
    pub j_tcp: DMatrix<f64>,
    /// Extended Jacobian without weights, `J_e = [J_a; J_r] = T [J1; J2]` (12 x nv).
    pub j_e: DMatrix<f64>,
    /// Stacked TCP twists `[J1; J2] qdot` and `Jdot qdot`.
    pub t_tcp: Vector12,
    pub jdq_tcp: Vector12,
    /// Extended velocity `v_e = J_e qdot` and `Jdot_e qdot`.
    pub v_e: Vector12,
    pub jdq_e: Vector12,
    jac6: DMatrix<f64>,
}

impl CoopData {
    pub fn new(model: &Model) -> Self {
        let nv = model.nv();
        let p = Pose::new(Vector3::zeros(), Quat::IDENTITY);
        CoopData {
            arm_pose: [p, p],
            geometry: CoopGeometry::new(&p, &Pose::new(Vector3::x(), Quat::IDENTITY)),
            t: Matrix12::zeros(),
            t_inv: Matrix12::zeros(),
            j_tcp: DMatrix::zeros(12, nv),
            j_e: DMatrix::zeros(12, nv),
            t_tcp: Vector12::zeros(),
            jdq_tcp: Vector12::zeros(),
            v_e: Vector12::zeros(),
            jdq_e: Vector12::zeros(),
            jac6: DMatrix::zeros(6, nv),
        }
    }
}

/// After FK (and, with `qd`, without touching data.tau): fills the cooperative quantities.
/// Updates the cooperative quantities after FK; `q_a_hint` selects the branch of eq. 5
/// (see [`absolute_relative_near`]), `None` the shortest-path one.
pub(crate) fn coop_update(
    model: &Model,
    data: &mut Data,
    qd: Option<&[f64]>,
    q_a_hint: Option<&Quat>,
) {
    let mut jac6 = std::mem::take(&mut data.coop.jac6);
    for arm in 0..2 {
        let tcp = model.arms[arm].tcp;
        data.coop.arm_pose[arm] = frame_pose(data, tcp);
        frame_jacobian(model, data, tcp, &mut jac6);
        let nv = jac6.ncols();
        for col in 0..nv {
            let src = &jac6.as_slice()[6 * col..6 * col + 6];
            data.coop.j_tcp.as_mut_slice()[12 * col + 6 * arm..12 * col + 6 * arm + 6]
                .copy_from_slice(src);
        }
    }
    data.coop.jac6 = jac6;
    let c = &mut data.coop;
    let (a1, a2) = (&c.arm_pose[0], &c.arm_pose[1]);
    let pose = absolute_relative_branch(a1, a2, q_a_hint);
    c.geometry = CoopGeometry::from_pose(a1, a2, pose);
    c.t = c.geometry.velocity_map();
    c.t_inv = c.geometry.velocity_map_inverse();
    // J_e = T [J1; J2] (explicit loops: nalgebra's mixed static/dynamic gemm allocates)
    let nv = c.j_tcp.ncols();
    for col in 0..nv {
        for r in 0..12 {
            let mut acc = 0.0;
            for k in 0..12 {
                acc += c.t[(r, k)] * c.j_tcp[(k, col)];
            }
            c.j_e[(r, col)] = acc;
        }
    }
    if let Some(qd) = qd {
        motion_pass(model, data, qd);
        for arm in 0..2 {
            let tcp = model.arms[arm].tcp;
            let (jdq, tw) = frame_jdot_qdot_after_fk(model, data, qd, tcp, true);
            data.coop
                .jdq_tcp
                .fixed_rows_mut::<6>(6 * arm)
                .copy_from(&jdq);
            data.coop.t_tcp.fixed_rows_mut::<6>(6 * arm).copy_from(&tw);
        }
        let c = &mut data.coop;
        c.v_e = c.t * c.t_tcp;
        c.jdq_e = c.geometry.task_acceleration(&c.t_tcp, &c.jdq_tcp);
    }
}

/// Runs FK and computes the cooperative pose, `T`, `[J1; J2]` and `J_e = [J_a; J_r]`
/// (eq. 26-27) into `data.coop`.
pub fn cooperative_jacobians(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    fk_unchecked(model, data, q);
    coop_update(model, data, None, None);
    Ok(())
}

/// As [`cooperative_jacobians`], plus the extended velocity `v_e = J_e qdot` and the term
/// `Jdot_e qdot` of eq. 28 into `data.coop`.
pub fn cooperative_state(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    check_vec("qdot", qd, model.nv())?;
    fk_unchecked(model, data, q);
    coop_update(model, data, Some(qd), None);
    Ok(())
}

/// As [`cooperative_state`], with the cooperative pose (and so `J_e`, `v_e`, `Jdot_e qdot`)
/// on the branch of eq. 5 nearest `q_a_hint` (see [`absolute_relative_near`]); this is what
/// [`crate::control_law`] uses with the reference's `q_a`.
pub fn cooperative_state_near(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    q_a_hint: &Quat,
) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    check_vec("qdot", qd, model.nv())?;
    fk_unchecked(model, data, q);
    coop_update(model, data, Some(qd), Some(q_a_hint));
    Ok(())
}

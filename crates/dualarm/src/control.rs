//! The bi-manual impedance control law (eq. 28-32), stiffness adaptation (eq. 33-34) and the
//! null-space helpers.
//!
//! # Conventions
//! - **Physical impedance.** `K`, `D` are what the operator and the environment feel: N/m,
//!   N m/rad, N s/m, N m s/rad (the paper's teaching 500 N/m and 300 N m/rad, eq. 17's
//!   `F = K e`, eq. 33-34's `kappa - Sigma` in N/m). The spring-damper wrench
//!   `f = K e + D edot + K_f (F_d - F_e)` (eq. 29, errata applied; `e` as eq. 31 with rotation
//!   vectors `2 log(q_n conj(q))`, `edot = v_n - v_e`) acts on the task directly, while the
//!   nominal acceleration `vdot_n` goes through the task-space inertia. The closed loop is
//!   `Lambda edd + D edot + K e = K_f (F_e - F_d)` with `Lambda = (J_e H^-1 J_e^T)^-1`, so a
//!   constant external wrench deflects the task by `K^-1 F` in every direction whatever the
//!   configuration (tested in the plant). Printing eq. 29 as an acceleration (unit apparent
//!   inertia) would give the closed-loop stiffness `Lambda K` instead, e.g. four times stiffer
//!   vertically than commanded for the LWR arms.
//! - Damping: a fixed matrix `D`, or a damping ratio `zeta` designed on `Lambda` of the current
//!   configuration ([`Damping::Ratio`]).
//! - `W_a` (eq. 32 discussion) weights the **rows** of the absolute task: with
//!   `W = diag(W_a, I_6)` and `J_w = W J_e`, the nominal acceleration enters as
//!   `J_w qddot = W (vdot_n - Jdot_e qdot)` and the wrench as `J_w^T (f + F_e)`, so the absolute
//!   spring, damper, force and feed-forward terms are all weighted, as the paper recommends for
//!   numerical stability. `W_a = 0` leaves only the relative task.
//! - Eq. 32: `J^+ = H^{-1} J_w^T (J_w H^{-1} J_w^T + lambda I)^{-1}`, `N = I - J^+ J_w`.
//! - Eq. 28 (errata: `J_e^T F_e`): `rho = H J^+ W (vdot_n - Jdot_e qdot) + h + H N xi +
//!   J_w^T (f + F_e)`, `xi = K_n (qdot_0 - qdot)` (eq. 30). It is evaluated in the factored form
//!   `rho = J_w^T [A^{-1} (u - J_w xi) + f + F_e] + H xi + h`, `A = J_w H^{-1} J_w^T + lambda I`,
//!   which equals the printed form exactly (`H J^+ = J_w^T A^{-1}`).
//! - `H` and `h` are those of the whole robot (with a shared torso `H` is not block diagonal).
//! - `F_e` and `F_d` are extended wrenches the robot exerts on the environment
//!   ([`crate::force_map`]). With `K_f = I` and a measured `F_e` the static deflection under
//!   an external wrench is `K^-1 F` as without measurement (`K_f = I` is "no force feedback";
//!   `K_f` away from `I` adds it).
//! - The torques are saturated to the URDF effort limits; the unsaturated torques and the
//!   saturated joints are reported ([`ControlReport`], [`ControlData`]), never silently.

use crate::algorithms::{check_vec, crba_unchecked, fk_unchecked, Data};
use crate::coop::{coop_update, CoopPose, Matrix12, Vector12};
use crate::error::DualArmError;
use crate::linalg::{cholesky_in_place, forward_substitution};
use crate::model::{JointKind, Model};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use pbd_quat::rotation_error;

/// The nominal extended reference: pose `x_n`, velocity `v_n`, acceleration `vdot_n`
/// (layouts `[p_a, q_a, p_r, q_r]` and `[pdot_a; w_a; pdot_r; w_r]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub pose: CoopPose,
    pub velocity: Vector12,
    pub acceleration: Vector12,
}

impl Reference {
    /// A reference at rest at `pose`.
    pub fn at_rest(pose: CoopPose) -> Self {
        Reference {
            pose,
            velocity: Vector12::zeros(),
            acceleration: Vector12::zeros(),
        }
    }
}

/// The damping `D` of eq. 29.
// a gain set is built once, off the control path; a boxed matrix would only add a pointer
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// A fixed 12 x 12 matrix (N s/m, N m s/rad).
    Fixed(Matrix12),
    /// A damping ratio `zeta >= 0`, designed each tick on the task-space inertia
    /// `Lambda = (J_e H^-1 J_e^T + lambda I)^-1` of the current configuration (modal design:
    /// with `Lambda = L L^T` and `L^-1 K L^-T = Q diag(mu) Q^T`,
    /// `D = L Q diag(2 zeta sqrt(mu)) Q^T L^T`; critical damping of every mode for `zeta = 1`).
    Ratio(f64),
}

/// Gains of eq. 29-32 (physical units, see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlGains {
    /// Stiffness `K` (12 x 12, blocks of 3 x 3, not necessarily diagonal; N/m, N m/rad).
    pub k: Matrix12,
    /// Damping `D`.
    pub damping: Damping,
    /// Force feedback gain `K_f` (12 x 12, dimensionless).
    pub k_f: Matrix12,
    /// Diagonal of `W_a` (absolute task weights, each >= 0).
    pub w_a: Vector6<f64>,
    /// Damping `lambda >= 0` of the pseudo-inverse (eq. 32).
    pub lambda: f64,
    /// Diagonal of `K_n` (null-space velocity gains, length nv, each >= 0).
    pub k_n: DVector<f64>,
}

impl ControlGains {
    /// Diagonal gains: translational/rotational stiffness `k_p` (N/m), `k_o` (N m/rad) for
    /// both the absolute and relative task, critical damping (`zeta = 1`), `K_f = I`,
    /// `W_a = I`, `lambda = 1e-6`, `K_n = k_n I`.
    pub fn diagonal(model: &Model, k_p: f64, k_o: f64, k_n: f64) -> Self {
        let mut k = Matrix12::zeros();
        for i in 0..12 {
            k[(i, i)] = if (i / 3) % 2 == 0 { k_p } else { k_o };
        }
        ControlGains {
            k,
            damping: Damping::Ratio(1.0),
            k_f: Matrix12::identity(),
            w_a: Vector6::repeat(1.0),
            lambda: 1e-6,
            k_n: DVector::from_element(model.nv(), k_n),
        }
    }

    /// Task stiffness that makes each hand feel `k_p`, `k_o` on its own, as two independent
    /// Cartesian springs would (the paper's teaching stiffness "of both robot arms"): with
    /// `p_a = (p1 + p2)/2` and `p_r = R_a^T (p2 - p1)` the spring energy
    /// `k/2 (|d1|^2 + |d2|^2)` equals `(2k)/2 |d_a|^2 + (k/2)/2 |d_r|^2`, so
    /// `K_a = 2 k`, `K_r = k / 2` (likewise for the rotations, to first order).
    pub fn per_arm(model: &Model, k_p: f64, k_o: f64, k_n: f64) -> Self {
        let mut g = Self::diagonal(model, k_p, k_o, k_n);
        for i in 0..12 {
            g.k[(i, i)] *= if i < 6 { 2.0 } else { 0.5 };
        }
        g
    }
}

/// Per-call inputs of [`control_law`].
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub reference: &'a Reference,
    /// Desired extended wrench `F_{e,d}`.
    pub f_desired: &'a Vector12,
    /// Measured extended wrench `F_e` (robot on environment), see [`crate::force_map`].
    pub f_measured: &'a Vector12,
    /// Secondary joint velocity `qdot_0` projected into the null space (eq. 30).
    pub qd0: &'a [f64],
}

/// Summary of one control-law evaluation (the torques are in [`ControlData::tau`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlReport {
    /// Number of joints whose torque was clipped to the URDF effort limit.
    pub saturated: usize,
    /// `max_i |tau_raw_i| / effort_i` (> 1 means saturation).
    pub max_effort_ratio: f64,
}

/// Control-law workspace and results (part of [`Data`]).
#[derive(Debug, Clone)]
pub struct ControlData {
    /// Commanded torques after saturation.
    pub tau: DVector<f64>,
    /// Torques of eq. 28 before saturation.
    pub tau_raw: DVector<f64>,
    /// Which joints were saturated.
    pub saturated: Vec<bool>,
    /// Task error `e_e` (eq. 31, rotation vectors) and its rate `v_n - v_e`.
    pub error: Vector12,
    pub error_rate: Vector12,
    /// Impedance wrench `f = K e + D edot + K_f (F_d - F_e)` of eq. 29 (before `W_a`).
    pub wrench: Vector12,
    /// The damping `D` used (from [`Damping`]): a caller may keep the modal design of one tick
    /// as [`Damping::Fixed`] for the next ones (it changes with the configuration slowly).
    pub damping_matrix: Matrix12,
    /// Null-space joint acceleration `xi` of eq. 30.
    pub xi: DVector<f64>,
    /// Weighted extended Jacobian `J_w = diag(W_a, I) J_e`.
    pub j_w: DMatrix<f64>,
    chol: DMatrix<f64>,
    y: DMatrix<f64>,
    col: Vec<f64>,
}

impl ControlData {
    pub fn new(model: &Model) -> Self {
        let nv = model.nv();
        ControlData {
            tau: DVector::zeros(nv),
            tau_raw: DVector::zeros(nv),
            saturated: vec![false; nv],
            error: Vector12::zeros(),
            error_rate: Vector12::zeros(),
            wrench: Vector12::zeros(),
            damping_matrix: Matrix12::zeros(),
            xi: DVector::zeros(nv),
            j_w: DMatrix::zeros(12, nv),
            chol: DMatrix::zeros(nv, nv),
            y: DMatrix::zeros(nv, 12),
            col: vec![0.0; nv],
        }
    }
}

fn check12(what: &'static str, v: &Vector12) -> Result<(), DualArmError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(DualArmError::NonFinite(what));
    }
    Ok(())
}

fn check_gains(model: &Model, g: &ControlGains) -> Result<(), DualArmError> {
    if g.k.iter().any(|x| !x.is_finite()) {
        return Err(DualArmError::NonFinite("K"));
    }
    match g.damping {
        Damping::Fixed(d) if d.iter().any(|x| !x.is_finite()) => {
            return Err(DualArmError::NonFinite("D"))
        }
        Damping::Ratio(z) if !z.is_finite() || z < 0.0 => {
            return Err(DualArmError::InvalidArgument {
                what: "damping ratio",
                reason: format!("must be finite and >= 0, got {z:?}"),
            })
        }
        Damping::Ratio(_) if (0..12).any(|i| g.k[(i, i)] < 0.0) => {
            return Err(DualArmError::InvalidArgument {
                what: "K",
                reason: "a damping ratio needs a non-negative diagonal of K".into(),
            })
        }
        _ => {}
    }
    if g.k_f.iter().any(|x| !x.is_finite()) {
        return Err(DualArmError::NonFinite("K_f"));
    }
    if g.w_a.iter().any(|x| !x.is_finite() || *x < 0.0) {
        return Err(DualArmError::InvalidArgument {
            what: "W_a",
            reason: "weights must be finite and >= 0".into(),
        });
    }
    if !g.lambda.is_finite() || g.lambda < 0.0 {
        return Err(DualArmError::InvalidArgument {
            what: "lambda",
            reason: format!("must be finite and >= 0, got {}", g.lambda),
        });
    }
    check_vec("K_n", g.k_n.as_slice(), model.nv())?;
    Ok(())
}

/// Task error of eq. 31 (rotation vectors on the shortest path).
pub fn task_error(nominal: &CoopPose, actual: &CoopPose) -> Vector12 {
    let mut e = Vector12::zeros();
    e.fixed_rows_mut::<3>(0)
        .copy_from(&(nominal.p_a - actual.p_a));
    e.fixed_rows_mut::<3>(3)
        .copy_from(&rotation_error(&nominal.q_a, &actual.q_a));
    e.fixed_rows_mut::<3>(6)
        .copy_from(&(nominal.p_r - actual.p_r));
    e.fixed_rows_mut::<3>(9)
        .copy_from(&rotation_error(&nominal.q_r, &actual.q_r));
    e
}

/// The bi-manual impedance control law, eq. 28-32 (see the module docs for conventions).
/// Writes the torques into `data.control.tau` (saturated) and `data.control.tau_raw`; also
/// leaves `H`, `h`, the cooperative quantities and the task error in `data`.
///
/// ```
/// use pbd_dualarm::*;
/// let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/bimanual_lwr4.urdf");
/// let model = Model::from_urdf_file(urdf, "left_tcp", "right_tcp").unwrap();
/// let mut data = Data::new(&model);
/// let q = [0.0, -0.7, -0.6, 0.3, 1.5, -0.2, -1.0, -1.9, 0.7, -0.6, -0.3, 1.8, 0.3, -0.8, 1.8];
/// let still = [0.0; 15];
/// // hold the cooperative pose the robot is in: 1000 N/m, 300 N m/rad, critical damping
/// cooperative_jacobians(&model, &mut data, &q).unwrap();
/// let reference = Reference::at_rest(data.coop.geometry.pose);
/// let gains = ControlGains::diagonal(&model, 1000.0, 300.0, 10.0);
/// let zero = Vector12::zeros();
/// let input = ControlInput {
///     q: &q,
///     qd: &still,
///     reference: &reference,
///     f_desired: &zero,
///     f_measured: &zero,
///     qd0: &still,
/// };
/// control_law(&model, &mut data, &gains, &input).unwrap();
/// // at the reference and at rest the law only compensates gravity: tau = g(q)
/// let tau = data.control.tau.clone();
/// gravity_torques(&model, &mut data, &q).unwrap();
/// assert!((tau - &data.gravity).norm() < 1e-6);
/// ```
pub fn control_law(
    model: &Model,
    data: &mut Data,
    gains: &ControlGains,
    input: &ControlInput<'_>,
) -> Result<ControlReport, DualArmError> {
    let nv = model.nv();
    check_vec("q", input.q, nv)?;
    check_vec("qdot", input.qd, nv)?;
    check_vec("qdot_0", input.qd0, nv)?;
    check12("reference velocity", &input.reference.velocity)?;
    check12("reference acceleration", &input.reference.acceleration)?;
    check12("desired wrench", input.f_desired)?;
    check12("measured wrench", input.f_measured)?;
    {
        let p = &input.reference.pose;
        if p.p_a.iter().chain(p.p_r.iter()).any(|x| !x.is_finite()) {
            return Err(DualArmError::NonFinite("reference pose"));
        }
    }
    check_gains(model, gains)?;

    // Kinematics and dynamics at (q, qdot).
    fk_unchecked(model, data, input.q);
    crba_unchecked(model, data);
    // the actual pose on the reference's branch of eq. 5 (continuous near 180 deg)
    coop_update(model, data, Some(input.qd), Some(&input.reference.pose.q_a));
    crate::algorithms::bias_after_fk(model, data, input.qd);

    let c = &data.coop;
    let ctl = &mut data.control;
    // J_w = W J_e
    ctl.j_w.as_mut_slice().copy_from_slice(c.j_e.as_slice());
    for i in 0..6 {
        let w = gains.w_a[i];
        for j in 0..nv {
            ctl.j_w[(i, j)] *= w;
        }
    }
    // Z = L^{-1} J_e^T with H = L L^T: A_0 = J_e H^{-1} J_e^T = Z^T Z, and the weighted
    // A = J_w H^{-1} J_w^T + lambda I = W A_0 W + lambda I
    ctl.chol
        .as_mut_slice()
        .copy_from_slice(data.mass_matrix.as_slice());
    if !cholesky_in_place(&mut ctl.chol) {
        return Err(DualArmError::NotPositiveDefinite("joint-space inertia H"));
    }
    for r in 0..12 {
        for j in 0..nv {
            ctl.col[j] = c.j_e[(r, j)];
        }
        forward_substitution(&ctl.chol, &mut ctl.col);
        ctl.y.column_mut(r).copy_from_slice(&ctl.col);
    }
    let mut a0 = Matrix12::zeros();
    for r in 0..12 {
        let zr = ctl.y.column(r);
        for s in r..12 {
            let acc = zr.dot(&ctl.y.column(s));
            a0[(r, s)] = acc;
            a0[(s, r)] = acc;
        }
    }
    let weight = |i: usize| if i < 6 { gains.w_a[i] } else { 1.0 };
    let a = Matrix12::from_fn(|r, s| {
        weight(r) * weight(s) * a0[(r, s)] + if r == s { gains.lambda } else { 0.0 }
    });
    let chol_a = nalgebra::Cholesky::new(a).ok_or(DualArmError::NotPositiveDefinite(
        "J_w H^-1 J_w^T + lambda I",
    ))?;
    // eq. 31, 29 (physical: a wrench)
    ctl.error = task_error(&input.reference.pose, &c.geometry.pose);
    ctl.error_rate = input.reference.velocity - c.v_e;
    let damping_term = match gains.damping {
        Damping::Fixed(d) => {
            ctl.damping_matrix = d;
            d * ctl.error_rate
        }
        Damping::Ratio(zeta) => {
            // Modal design on the task-space inertia Lambda = A_0^-1 = L L^T (L = R^-T with
            // A_0 + lambda I = R R^T): in z = L^T e the loop is z'' + L^-1 D L^-T z' + M z = 0
            // with M = R^T K R = Q diag(mu) Q^T, and D = L Q diag(2 zeta sqrt(mu)) Q^T L^T
            // damps every mode at the ratio zeta.
            let r = nalgebra::Cholesky::new(a0 + Matrix12::identity() * gains.lambda.max(1e-9))
                .ok_or(DualArmError::NotPositiveDefinite(
                    "J_e H^-1 J_e^T + lambda I",
                ))?
                .l();
            let r_inv = r.solve_lower_triangular(&Matrix12::identity()).ok_or(
                DualArmError::NotPositiveDefinite("J_e H^-1 J_e^T + lambda I"),
            )?;
            let k_sym = (gains.k + gains.k.transpose()) * 0.5;
            let modes = nalgebra::SymmetricEigen::new(r.transpose() * k_sym * r);
            let rates = modes.eigenvalues.map(|mu| 2.0 * zeta * mu.max(0.0).sqrt());
            let lq = r_inv.transpose() * modes.eigenvectors;
            ctl.damping_matrix = lq * Matrix12::from_diagonal(&rates) * lq.transpose();
            ctl.damping_matrix * ctl.error_rate
        }
    };
    ctl.wrench =
        gains.k * ctl.error + damping_term + gains.k_f * (input.f_desired - input.f_measured);
    // u = W (vdot_n - Jdot_e qdot)
    let mut u = input.reference.acceleration - c.jdq_e;
    for i in 0..6 {
        u[i] *= gains.w_a[i];
    }
    // xi = K_n (qdot_0 - qdot)
    for j in 0..nv {
        ctl.xi[j] = gains.k_n[j] * (input.qd0[j] - input.qd[j]);
    }
    // r = u - J_w xi; y = A^{-1} r + f + F_e
    let mut rvec = u;
    for r in 0..12 {
        let mut acc = 0.0;
        for j in 0..nv {
            acc += ctl.j_w[(r, j)] * ctl.xi[j];
        }
        rvec[r] -= acc;
    }
    let y = chol_a.solve(&rvec) + ctl.wrench + input.f_measured;
    // tau = J_w^T y + H xi + h
    for j in 0..nv {
        let mut acc = data.bias[j];
        for r in 0..12 {
            acc += ctl.j_w[(r, j)] * y[r];
        }
        for k in 0..nv {
            acc += data.mass_matrix[(j, k)] * ctl.xi[k];
        }
        ctl.tau_raw[j] = acc;
    }
    // saturation to the URDF effort limits (reported)
    let mut saturated = 0;
    let mut max_ratio: f64 = 0.0;
    for (j, joint) in model.joints.iter().enumerate() {
        let t = ctl.tau_raw[j];
        let lim = joint.effort;
        max_ratio = max_ratio.max(t.abs() / lim);
        if t.abs() > lim {
            ctl.tau[j] = t.signum() * lim;
            ctl.saturated[j] = true;
            saturated += 1;
        } else {
            ctl.tau[j] = t;
            ctl.saturated[j] = false;
        }
    }
    Ok(ControlReport {
        saturated,
        max_effort_ratio: max_ratio,
    })
}

/// Eq. 32: the inertia-weighted damped pseudo-inverse `H^{-1} J^T (J H^{-1} J^T + lambda I)^{-1}`
/// (nv x m). Allocates: for analysis; [`control_law`] uses an allocation-free factored form.
pub fn damped_pseudo_inverse(
    h: &DMatrix<f64>,
    j: &DMatrix<f64>,
    lambda: f64,
) -> Result<DMatrix<f64>, DualArmError> {
    let n = h.nrows();
    if h.ncols() != n || j.ncols() != n {
        return Err(DualArmError::InvalidArgument {
            what: "H/J",
            reason: format!(
                "H is {}x{}, J is {}x{}",
                h.nrows(),
                h.ncols(),
                j.nrows(),
                j.ncols()
            ),
        });
    }
    if !lambda.is_finite() || lambda < 0.0 {
        return Err(DualArmError::InvalidArgument {
            what: "lambda",
            reason: format!("must be finite and >= 0, got {lambda:?}"),
        });
    }
    let hc = h
        .clone()
        .cholesky()
        .ok_or(DualArmError::NotPositiveDefinite("H"))?;
    let y = hc.solve(&j.transpose());
    let mut a = j * &y;
    for i in 0..a.nrows() {
        a[(i, i)] += lambda;
    }
    let ac = a
        .cholesky()
        .ok_or(DualArmError::NotPositiveDefinite("J H^-1 J^T + lambda I"))?;
    Ok(ac.solve(&y.transpose()).transpose())
}

/// The null-space projector `N = I - J^+ J` with `J^+` of eq. 32 (dynamically consistent for
/// `lambda = 0`). Allocates: for analysis.
pub fn null_space_projector(
    h: &DMatrix<f64>,
    j: &DMatrix<f64>,
    lambda: f64,
) -> Result<DMatrix<f64>, DualArmError> {
    let jp = damped_pseudo_inverse(h, j, lambda)?;
    Ok(DMatrix::identity(h.nrows(), h.nrows()) - jp * j)
}

/// An output buffer of one value per dof.
fn check_out(out: &[f64], nv: usize) -> Result<(), DualArmError> {
    if out.len() == nv {
        Ok(())
    } else {
        Err(DualArmError::WrongLength {
            what: "out",
            expected: nv,
            got: out.len(),
        })
    }
}

/// Secondary joint velocity for joint-limit avoidance (eq. 30's `qdot_0`): the negative
/// gradient of `w(q) = 1/2 sum ((q_i - qmid_i) / (qmax_i - qmin_i))^2`, scaled by `gain`;
/// zero for unlimited joints. Writes into `out` (length nv).
pub fn joint_limit_velocity(
    model: &Model,
    q: &[f64],
    gain: f64,
    out: &mut [f64],
) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    check_out(out, model.nv())?;
    for (i, j) in model.joints.iter().enumerate() {
        out[i] = if j.limited {
            let range = j.upper - j.lower;
            let mid = 0.5 * (j.upper + j.lower);
            -gain * (q[i] - mid) / (range * range)
        } else {
            0.0
        };
    }
    Ok(())
}

/// Secondary joint velocity for joint-limit avoidance near the limits only (eq. 30's
/// `qdot_0`): within `margin` of a limit, `gain` times the depth in that band, back towards
/// the free range (`gain (qmin + margin - q)` below, `-gain (q - qmax + margin)` above); zero
/// in the free range and for unlimited joints, so it adds to a posture pull without bending
/// it elsewhere. Writes into `out` (length nv).
pub fn joint_limit_band_velocity(
    model: &Model,
    q: &[f64],
    gain: f64,
    margin: f64,
    out: &mut [f64],
) -> Result<(), DualArmError> {
    check_vec("q", q, model.nv())?;
    check_out(out, model.nv())?;
    if !(gain.is_finite() && margin.is_finite() && gain >= 0.0 && margin >= 0.0) {
        return Err(DualArmError::InvalidArgument {
            what: "joint-limit band",
            reason: format!("gain and margin must be finite and >= 0, got {gain:?}, {margin:?}"),
        });
    }
    for (i, j) in model.joints.iter().enumerate() {
        out[i] = if j.limited {
            let below = (j.lower + margin - q[i]).max(0.0);
            let above = (q[i] - (j.upper - margin)).max(0.0);
            gain * (below - above)
        } else {
            0.0
        };
    }
    Ok(())
}

/// Eq. 33-34: stiffness from the target stiffness `kappa` and the estimated environment
/// stiffness `sigma`, `K_i = max(kappa - Sigma_i, floor)` elementwise (the floor keeps the
/// robot compliant, never negative, where the environment is stiffer than the target).
pub fn adapt_stiffness(
    kappa: f64,
    sigma: &[f64],
    floor: f64,
    out: &mut [f64],
) -> Result<(), DualArmError> {
    if !kappa.is_finite() || kappa <= 0.0 {
        return Err(DualArmError::InvalidArgument {
            what: "kappa",
            reason: format!("must be finite and > 0, got {kappa:?}"),
        });
    }
    if !floor.is_finite() || floor <= 0.0 || floor > kappa {
        return Err(DualArmError::InvalidArgument {
            what: "floor",
            reason: format!("must be in (0, kappa], got {floor:?}"),
        });
    }
    if out.len() != sigma.len() {
        return Err(DualArmError::WrongLength {
            what: "out",
            expected: sigma.len(),
            got: out.len(),
        });
    }
    if sigma.iter().any(|s| !s.is_finite()) {
        return Err(DualArmError::NonFinite("sigma"));
    }
    for (o, s) in out.iter_mut().zip(sigma) {
        *o = (kappa - s).max(floor);
    }
    Ok(())
}

/// Manipulability `w_i = sqrt(det(J_i J_i^T))` of both arms (TCP Jacobians after FK or any
/// call that computed them into `data.coop.j_tcp`, e.g. [`crate::cooperative_jacobians`]).
pub fn manipulability(data: &Data) -> [f64; 2] {
    manipulability_of(&data.coop.j_tcp)
}

/// [`manipulability`] of both arms from a `(12, nv)` TCP Jacobian (arm 1's rows first).
/// Does not allocate.
pub fn manipulability_of(j_tcp: &DMatrix<f64>) -> [f64; 2] {
    let mut w = [0.0; 2];
    for (arm, wi) in w.iter_mut().enumerate() {
        let m = jjt(j_tcp, arm);
        *wi = m.determinant().max(0.0).sqrt();
    }
    w
}

fn arm_jjt(data: &Data, arm: usize) -> nalgebra::Matrix6<f64> {
    jjt(&data.coop.j_tcp, arm)
}

fn jjt(j: &DMatrix<f64>, arm: usize) -> nalgebra::Matrix6<f64> {
    let mut m = nalgebra::Matrix6::zeros();
    for r in 0..6 {
        for s in r..6 {
            let mut acc = 0.0;
            for c in 0..j.ncols() {
                acc += j[(6 * arm + r, c)] * j[(6 * arm + s, c)];
            }
            m[(r, s)] = acc;
            m[(s, r)] = acc;
        }
    }
    m
}

/// Secondary joint velocity for singularity avoidance (eq. 30's `qdot_0`): `gain` times the
/// gradient of `w_1 + w_2` (the arms' manipulabilities), computed analytically from the
/// derivative of the geometric Jacobian (`dJ/dq_k`), so no extra kinematics passes are
/// needed. Runs FK and the TCP Jacobians for `q`; writes into `out` (length nv).
pub fn singularity_avoidance_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    gain: f64,
    out: &mut [f64],
) -> Result<(), DualArmError> {
    let nv = model.nv();
    check_vec("q", q, nv)?;
    check_out(out, nv)?;
    fk_unchecked(model, data, q);
    coop_update(model, data, None, None);
    out.fill(0.0);
    for arm in 0..2 {
        let mjt = arm_jjt(data, arm);
        let w = mjt.determinant().max(0.0).sqrt();
        let Some(minv) = mjt.try_inverse() else {
            continue; // exactly singular: no gradient information
        };
        let pf = data.link_pos[model.arms[arm].tcp];
        let dofs = &model.arms[arm].dofs;
        // B = M^{-1} J (6 x nv); dw/dq_k = w * sum_ij B_ij dJ_ij/dq_k
        for (kk, &k) in dofs.iter().enumerate() {
            let lk = &model.links[model.joints[k].link];
            let ak = data.axis[k];
            let pk = data.link_pos[model.joints[k].link];
            let k_rev = lk.kind != JointKind::Prismatic;
            // derivative of a point x on the chain beyond joint k
            let dpoint = |x: &Vector3<f64>| if k_rev { ak.cross(&(x - pk)) } else { ak };
            let dpf = dpoint(&pf);
            let mut acc = 0.0;
            for (ii, &i) in dofs.iter().enumerate() {
                let li = &model.links[model.joints[i].link];
                let ai = data.axis[i];
                let pi = data.link_pos[model.joints[i].link];
                let k_before_i = kk < ii; // dofs are in chain order
                let dai = if k_before_i && k_rev {
                    ak.cross(&ai)
                } else {
                    Vector3::zeros()
                };
                let i_rev = li.kind != JointKind::Prismatic;
                let (dlin, dang) = if i_rev {
                    let dpi = if k_before_i {
                        dpoint(&pi)
                    } else {
                        Vector3::zeros()
                    };
                    (dai.cross(&(pf - pi)) + ai.cross(&(dpf - dpi)), dai)
                } else {
                    (dai, Vector3::zeros())
                };
                for r in 0..6 {
                    let mut b = 0.0;
                    for s in 0..6 {
                        b += minv[(r, s)] * data.coop.j_tcp[(6 * arm + s, i)];
                    }
                    let dj = if r < 3 { dlin[r] } else { dang[r - 3] };
                    acc += b * dj;
                }
            }
            out[k] += gain * w * acc;
        }
    }
    Ok(())
}

/// The 12 x 12 stiffness `K` of eq. 29 adapted by eq. 34 in its positional blocks:
/// `K_{a,i} = max(kappa - Sigma_{a,i}, floor)`, `K_{r,i} = max(kappa - Sigma_{r,i}, floor)`
/// (diagonal 3 x 3 position blocks, as in the paper's playback), rotational blocks
/// `k_rot_a I`, `k_rot_r I`.
pub fn adapted_stiffness_matrix(
    kappa: f64,
    sigma_a: &[f64; 3],
    sigma_r: &[f64; 3],
    floor: f64,
    k_rot_a: f64,
    k_rot_r: f64,
) -> Result<Matrix12, DualArmError> {
    let mut ka = [0.0; 3];
    let mut kr = [0.0; 3];
    adapt_stiffness(kappa, sigma_a, floor, &mut ka)?;
    adapt_stiffness(kappa, sigma_r, floor, &mut kr)?;
    if !(k_rot_a.is_finite() && k_rot_r.is_finite()) || k_rot_a < 0.0 || k_rot_r < 0.0 {
        return Err(DualArmError::InvalidArgument {
            what: "rotational stiffness",
            reason: "must be finite and >= 0".into(),
        });
    }
    let mut k = Matrix12::zeros();
    for i in 0..3 {
        k[(i, i)] = ka[i];
        k[(3 + i, 3 + i)] = k_rot_a;
        k[(6 + i, 6 + i)] = kr[i];
        k[(9 + i, 9 + i)] = k_rot_r;
    }
    Ok(k)
}

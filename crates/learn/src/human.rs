//! The demonstrator model: a 4-dof human arm per side (3 shoulder angles, 1 elbow angle)
//! and the calibrated transform from the tracker frame to the robot base (paper section II:
//! joint angles `Theta in R^{4 x 2 x k}` mapped to wrist poses `[p; q] in R^{7 x 2 x k}`
//! "using the human kinematic model [11]").
//!
//! # Kinematics of one arm (tracker frame)
//! - `R_s = B * Rz(theta_1) * Ry(theta_2) * Rx(theta_3)`: the shoulder, `B` the arm's base
//!   orientation (upper arm along the base `x` axis at zero angles);
//! - `R_f = R_s * Rz(theta_4)`: the forearm frame (`x` from the elbow to the wrist, `z` the
//!   elbow flexion axis), `theta_4` the elbow flexion;
//! - wrist position `p = s + R_s (L_u e_x + Rz(theta_4) L_f e_x)`, with `L_f` measured from
//!   the elbow to the grasp point (forearm and hand);
//! - wrist orientation `q = R_f * H`, `H` the calibrated hand frame (the TCP-equivalent frame
//!   in the forearm frame).
//!
//! A 4-dof arm cannot produce an arbitrary 6-dof wrist pose: for a given wrist position the
//! orientation has one free parameter (the elbow swivel), so the demonstrated orientations are
//! approximate.
//!
//! # Hand points (demo format v2)
//! A Kinect-2-class tracker also reports each hand's *tip* and *thumb* points. With their
//! offsets `o_tip`, `o_thumb` in the hand frame (`HumanArm::tip`, `HumanArm::thumb`, from the
//! grasp point), the hand frame is estimated per sample by [`HumanArm::hand_from_points`]:
//! the points relative to the arm model's wrist, in the forearm frame, `l = R_f^T (x - p)`,
//! are matched to the offsets by the weighted Wahba problem
//! `min_H' w_d |l_d - H' o_d|^2 + w_m |l_m - H' o_m|^2 + w_f |H' - H|_F^2 / 2`
//! with the difference `d = tip - thumb` (free of the wrist position error, weight
//! `1 / (2 s_x^2)`), the midpoint `m = (tip + thumb) / 2` relative to the wrist (weight
//! `1 / (s_x^2 / 2 + s_p^2)`, `s_x` the point noise, `s_p` the arm model's wrist position
//! error) and a weak prior on the calibrated hand frame `H` (the forearm-based orientation,
//! the fallback when the points are degenerate). Solved in closed form by the SVD. The wrist
//! orientation is then `q = R_f H'`; the position stays the arm model's.

use crate::LearnError;
use nalgebra::{Matrix3, Rotation3, Vector3};
use pbd_dualarm::Pose;
use pbd_quat::Quat;
use serde::{Deserialize, Serialize};

/// Angles per sample: left arm `theta_1..4` then right arm `theta_1..4` (rad).
pub const ANGLES_PER_SAMPLE: usize = 8;

/// Human range of a segment length (upper arm, forearm to the grasp point) [m]: a small child
/// to a very tall adult. Demonstrations outside it are refused with the demo's name.
pub const SEGMENT_LENGTH_RANGE_M: (f64, f64) = (0.1, 0.7);
/// Largest distance of a hand point (tip, thumb) from the grasp point [m].
pub const HAND_POINT_OFFSET_MAX_M: f64 = 0.3;
/// Largest coordinate of a shoulder, the tracker or a tracked point in the tracker or base
/// frame [m] (a tracker sees a room, not a stadium).
pub const TRACKED_COORDINATE_MAX_M: f64 = 20.0;

/// One human arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HumanArm {
    /// Shoulder centre in the tracker frame (m).
    pub shoulder: [f64; 3],
    /// Shoulder to elbow (m).
    pub upper_arm: f64,
    /// Elbow to the grasp point (m).
    pub forearm: f64,
    /// Orientation `B` of the arm's base frame in the tracker frame (w, x, y, z).
    pub base: Quat,
    /// Hand frame `H`: the TCP-equivalent frame in the forearm frame (w, x, y, z).
    pub hand: Quat,
    /// The tracker's hand-tip point in the hand frame, from the grasp point (m).
    #[serde(default = "default_tip_left")]
    pub tip: [f64; 3],
    /// The tracker's thumb point in the hand frame, from the grasp point (m).
    #[serde(default = "default_thumb_left")]
    pub thumb: [f64; 3],
}

/// Default hand-tip offset of the left hand in its hand (TCP) frame: the fingers along the
/// approach axis `z`, curled 3 cm to `+y` around the part (m).
pub const DEFAULT_TIP_LEFT: [f64; 3] = [0.0, 0.03, 0.08];
/// Default thumb offset of the left hand: 4 cm towards the part along `x`, 3 cm to `-y`,
/// 5 cm along the approach axis (m).
pub const DEFAULT_THUMB_LEFT: [f64; 3] = [0.04, -0.03, 0.05];
/// Default hand-tip offset of the right hand (the left hand mirrored in `y`).
pub const DEFAULT_TIP_RIGHT: [f64; 3] = [0.0, -0.03, 0.08];
/// Default thumb offset of the right hand (the left hand mirrored in `y`).
pub const DEFAULT_THUMB_RIGHT: [f64; 3] = [0.04, 0.03, 0.05];

fn default_tip_left() -> [f64; 3] {
    DEFAULT_TIP_LEFT
}
fn default_thumb_left() -> [f64; 3] {
    DEFAULT_THUMB_LEFT
}

/// Weights of the hand-point orientation estimate (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPointWeights {
    /// Noise of a tracked hand point, per axis (m): `s_x`.
    pub point_sigma: f64,
    /// Error of the arm model's wrist position, per axis (m): `s_p`.
    pub wrist_sigma: f64,
    /// Weight `w_f` of the prior on the calibrated hand frame (dimensionless; small).
    pub prior_weight: f64,
}

/// Both arms and the tracker calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HumanModel {
    /// Left (arm 1 of eq. 1-5) and right (arm 2).
    pub arms: [HumanArm; 2],
    /// Pose of the tracker frame in the robot base frame: position (m).
    pub tracker_position: [f64; 3],
    /// Orientation of the tracker frame in the robot base frame (w, x, y, z).
    pub tracker_orientation: Quat,
}

fn rot(q: &Quat) -> Matrix3<f64> {
    q.to_rotation_matrix()
}

fn quat_of(m: &Matrix3<f64>) -> Quat {
    pbd_dualarm::quat_from_rotation(m)
}

fn rz(a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::z_axis(), a).matrix()
}

impl Default for HumanModel {
    /// A 1.80 m subject (upper arm 0.33 m, forearm + hand 0.38 m, shoulders 0.40 m apart),
    /// seen by a tracker 1.5 m in front of the robot base facing it (tracker `x` = base `-x`,
    /// `y` = base `-y`, `z` up). Arm base frames point forward (base `+x`); hand frames are the
    /// identity until calibrated (see [`crate::synth::calibrated_model`]).
    fn default() -> Self {
        let facing = Quat::from_axis_angle(&Vector3::z(), std::f64::consts::PI).expect("axis");
        let arm = |y: f64, tip: [f64; 3], thumb: [f64; 3]| HumanArm {
            // base (0.25, y, 1.2) seen from the tracker at (1.5, 0, 0) rotated by 180 deg about z
            shoulder: [1.25, -y, 1.2],
            upper_arm: 0.33,
            forearm: 0.38,
            base: facing.conj(),
            hand: Quat::IDENTITY,
            tip,
            thumb,
        };
        HumanModel {
            arms: [
                arm(0.2, DEFAULT_TIP_LEFT, DEFAULT_THUMB_LEFT),
                arm(-0.2, DEFAULT_TIP_RIGHT, DEFAULT_THUMB_RIGHT),
            ],
            tracker_position: [1.5, 0.0, 0.0],
            tracker_orientation: facing,
        }
    }
}

impl HumanArm {
    /// Checks finiteness and human ranges ([`SEGMENT_LENGTH_RANGE_M`],
    /// [`HAND_POINT_OFFSET_MAX_M`], [`TRACKED_COORDINATE_MAX_M`]).
    pub fn validate(&self, side: &str) -> Result<(), LearnError> {
        let bad = |m: String| Err(LearnError::BadHumanModel(format!("{side} arm: {m}")));
        let (lo, hi) = SEGMENT_LENGTH_RANGE_M;
        for (name, v) in [("upper_arm", self.upper_arm), ("forearm", self.forearm)] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(format!(
                    "{name} = {v:.4e} m is outside the human range [{lo}, {hi}] m"
                ));
            }
        }
        if self.shoulder.iter().any(|v| !v.is_finite()) {
            return bad("shoulder position is not finite".into());
        }
        if let Some(v) = self
            .shoulder
            .iter()
            .find(|v| v.abs() > TRACKED_COORDINATE_MAX_M)
        {
            return bad(format!(
                "shoulder coordinate {v:.4e} m is beyond {TRACKED_COORDINATE_MAX_M} m"
            ));
        }
        self.validate_hand_points(&format!("{side} arm"))
    }

    /// Checks the hand-point offsets: finite, within [`HAND_POINT_OFFSET_MAX_M`] of the grasp
    /// point, distinct and not collinear with it.
    pub fn validate_hand_points(&self, side: &str) -> Result<(), LearnError> {
        let bad = |m: String| Err(LearnError::BadHumanModel(format!("{side}: {m}")));
        if self.tip.iter().chain(&self.thumb).any(|v| !v.is_finite()) {
            return bad("hand-point offsets are not finite".into());
        }
        let (t, b) = (Vector3::from(self.tip), Vector3::from(self.thumb));
        if t.norm().max(b.norm()) > HAND_POINT_OFFSET_MAX_M {
            return bad(format!(
                "hand-point offsets ({:.4e} m, {:.4e} m) exceed {HAND_POINT_OFFSET_MAX_M} m from the grasp point",
                t.norm(),
                b.norm()
            ));
        }
        if (t - b).norm() < 1e-3 || t.cross(&b).norm() < 1e-6 {
            return bad(
                "hand-point offsets must be distinct and not collinear with the grasp point".into(),
            );
        }
        Ok(())
    }

    /// Shoulder rotation `R_s` (tracker frame).
    fn shoulder_rotation(&self, a: &[f64]) -> Matrix3<f64> {
        rot(&self.base) * Rotation3::from_euler_angles(a[2], a[1], a[0]).matrix()
    }

    /// Wrist position and orientation in the tracker frame for `a = [theta_1..4]`.
    pub fn forward(&self, a: &[f64]) -> (Vector3<f64>, Quat) {
        let rs = self.shoulder_rotation(a);
        let re = rz(a[3]);
        let p = Vector3::from(self.shoulder)
            + rs * (Vector3::x() * self.upper_arm + re * Vector3::x() * self.forearm);
        let q = quat_of(&(rs * re)) * self.hand;
        (p, q)
    }

    /// Forearm frame `R_f` (tracker frame) for `a`.
    pub fn forearm_frame(&self, a: &[f64]) -> Quat {
        quat_of(&(self.shoulder_rotation(a) * rz(a[3])))
    }

    /// The tracker's tip and thumb points (tracker frame) of a hand at TCP pose `(p, q)`
    /// (tracker frame).
    pub fn hand_points(&self, p: &Vector3<f64>, q: &Quat) -> [Vector3<f64>; 2] {
        [
            p + q.rotate(&Vector3::from(self.tip)),
            p + q.rotate(&Vector3::from(self.thumb)),
        ]
    }

    /// The hand points of a sample relative to the arm model's wrist, in the forearm frame:
    /// `[tip (3), thumb (3)]` from `points = [tip, thumb]` (tracker frame) and the angles `a`.
    pub fn local_points(&self, a: &[f64], points: &[f64]) -> [f64; 6] {
        let (p, _) = self.forward(a);
        let rf = rot(&self.forearm_frame(a)).transpose();
        let mut out = [0.0; 6];
        for j in 0..2 {
            let x = Vector3::new(points[3 * j], points[3 * j + 1], points[3 * j + 2]);
            let l = rf * (x - p);
            out[3 * j..3 * j + 3].copy_from_slice(l.as_slice());
        }
        out
    }

    /// The hand frame `H'` (in the forearm frame) estimated from the local hand points
    /// `local = [tip (3), thumb (3)]` (see [`HumanArm::local_points`] and the module docs).
    pub fn hand_from_points(&self, local: &[f64], w: &HandPointWeights) -> Quat {
        let (lt, lb) = (
            Vector3::new(local[0], local[1], local[2]),
            Vector3::new(local[3], local[4], local[5]),
        );
        let (ot, ob) = (Vector3::from(self.tip), Vector3::from(self.thumb));
        let sx2 = w.point_sigma * w.point_sigma;
        let sp2 = w.wrist_sigma * w.wrist_sigma;
        let wd = 1.0 / (2.0 * sx2).max(1e-12);
        let wm = 1.0 / (0.5 * sx2 + sp2).max(1e-12);
        let b = (lt - lb) * (ot - ob).transpose() * wd
            + (lt + lb) * (ot + ob).transpose() * (0.25 * wm)
            + rot(&self.hand) * w.prior_weight;
        wahba(&b).map(|m| quat_of(&m)).unwrap_or(self.hand)
    }

    /// Wrist pose (tracker frame) for angles `a` with the hand frame estimated from the local
    /// hand points (position from the arm model, orientation `R_f H'`).
    pub fn forward_with_points(
        &self,
        a: &[f64],
        local: &[f64],
        w: &HandPointWeights,
    ) -> (Vector3<f64>, Quat) {
        let (p, _) = self.forward(a);
        (p, self.forearm_frame(a) * self.hand_from_points(local, w))
    }

    /// Inverse kinematics of the wrist *position* (tracker frame) with elbow swivel `phi`
    /// about the shoulder-wrist line (`phi = 0`: elbow below the line, the natural posture;
    /// `down` is the gravity direction in the tracker frame). Targets out of reach are pulled
    /// onto the reachable shell. Returns `[theta_1..4]`.
    pub fn inverse_position(
        &self,
        target: &Vector3<f64>,
        phi: f64,
        down: &Vector3<f64>,
    ) -> [f64; 4] {
        let (lu, lf) = (self.upper_arm, self.forearm);
        let d = target - Vector3::from(self.shoulder);
        let r_min = (lu - lf).abs() + 1e-6;
        let r = d.norm().clamp(r_min, lu + lf - 1e-6);
        let dh = if d.norm() > 1e-12 {
            d / d.norm()
        } else {
            Vector3::x()
        };
        let c4 = ((r * r - lu * lu - lf * lf) / (2.0 * lu * lf)).clamp(-1.0, 1.0);
        let t4 = c4.acos();
        let v = Vector3::x() * lu + rz(t4) * Vector3::x() * lf;
        let vh = v / v.norm();
        // local frame [v, z x v, z] onto world frame [d, n x d, n], n = down x d (elbow down)
        let mut n = down.cross(&dh);
        if n.norm() < 1e-9 {
            n = dh.cross(&Vector3::x()).cross(&dh);
        }
        let n = n.normalize();
        let l = Matrix3::from_columns(&[vh, Vector3::z().cross(&vh), Vector3::z()]);
        let w = Matrix3::from_columns(&[dh, n.cross(&dh), n]);
        let swivel = *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(dh), phi).matrix();
        let rs = swivel * w * l.transpose();
        let local = rot(&self.base).transpose() * rs;
        let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(local).euler_angles();
        [yaw, pitch, roll, t4]
    }
}

/// The rotation `R` maximising `tr(R^T B)` (Wahba's problem, `B = sum w v r^T`), or `None`
/// when the SVD fails.
fn wahba(b: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let svd = b.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let d = (u * vt).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt;
    r.iter().all(|v| v.is_finite()).then_some(r)
}

impl HumanModel {
    /// Checks both arms.
    pub fn validate(&self) -> Result<(), LearnError> {
        self.arms[0].validate("left")?;
        self.arms[1].validate("right")?;
        if self
            .tracker_position
            .iter()
            .any(|v| !(v.is_finite() && v.abs() <= TRACKED_COORDINATE_MAX_M))
        {
            return Err(LearnError::BadHumanModel(format!(
                "tracker position {:?} is not finite or beyond {TRACKED_COORDINATE_MAX_M} m",
                self.tracker_position
            )));
        }
        Ok(())
    }

    /// Robot-base pose of a tracker-frame pose.
    pub fn to_base(&self, p: &Vector3<f64>, q: &Quat) -> Pose {
        let t = &self.tracker_orientation;
        Pose::new(t.rotate(p) + Vector3::from(self.tracker_position), *t * *q)
    }

    /// Tracker-frame pose of a robot-base pose.
    pub fn to_tracker(&self, pose: &Pose) -> (Vector3<f64>, Quat) {
        let t = self.tracker_orientation.conj();
        (
            t.rotate(&(pose.p - Vector3::from(self.tracker_position))),
            t * pose.q,
        )
    }

    /// Gravity direction in the tracker frame.
    pub fn down(&self) -> Vector3<f64> {
        self.tracker_orientation.conj().rotate(&-Vector3::z())
    }

    /// Both wrist poses in the robot base frame for the 8 angles of one sample
    /// (left `theta_1..4`, right `theta_1..4`).
    pub fn wrist_poses(&self, angles: &[f64]) -> [Pose; 2] {
        let f = |i: usize| {
            let (p, q) = self.arms[i].forward(&angles[4 * i..4 * i + 4]);
            self.to_base(&p, &q)
        };
        [f(0), f(1)]
    }

    /// Both wrist poses (robot base frame) with the hand orientations estimated from the
    /// local hand points of one sample (`local`: left tip, left thumb, right tip, right thumb,
    /// each relative to its wrist in its forearm frame, see [`HumanArm::local_points`]).
    pub fn wrist_poses_with_points(
        &self,
        angles: &[f64],
        local: &[f64],
        w: &HandPointWeights,
    ) -> [Pose; 2] {
        let f = |i: usize| {
            let (p, q) = self.arms[i].forward_with_points(
                &angles[4 * i..4 * i + 4],
                &local[6 * i..6 * i + 6],
                w,
            );
            self.to_base(&p, &q)
        };
        [f(0), f(1)]
    }
}

//! Unit quaternions for the bi-manual PbD stack.
//!
//! Conventions (shared by every crate of the workspace):
//! - storage order is `(w, x, y, z)`, Hamilton product, right-handed frames;
//! - [`Quat::log`] is the paper's eq. 11 and returns the *half-angle* vector
//!   (`|log q| = theta / 2`), [`Quat::exp`] is its inverse, eq. 12;
//! - a rotation error is `2 log(a * conj(b))` on the shortest path
//!   ([`rotation_error`]), which is also the world-frame rotation vector taking `b` to `a`.
//!
//! A [`Quat`] is always unit: the checked constructors accept inputs whose norm is within
//! [`NORM_TOLERANCE`] of one and renormalise them exactly.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::ops::Mul;

/// Largest accepted deviation `| |q| - 1 |` of an input quaternion in the checked constructors.
pub const NORM_TOLERANCE: f64 = 1e-6;

/// Largest accepted deviation of `R^T R` from the identity, elementwise, in
/// [`Quat::from_rotation_matrix`].
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-6;

/// Why a quaternion, axis or rotation matrix was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QuatError {
    #[error("quaternion has a non-finite component: {0:?} (w, x, y, z)")]
    NotFinite([f64; 4]),
    #[error("quaternion has zero norm")]
    ZeroNorm,
    #[error("quaternion is not unit: norm {norm:?} deviates from 1 by more than {NORM_TOLERANCE}")]
    NotUnit { norm: f64 },
    #[error("rotation axis must be finite and non-zero, got {0:?}")]
    BadAxis([f64; 3]),
    #[error("angle must be finite, got {0}")]
    BadAngle(f64),
    #[error("matrix is not a rotation: {reason}")]
    NotRotation { reason: String },
}

/// A unit quaternion `w + x i + y j + z k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[f64; 4]", into = "[f64; 4]")]
pub struct Quat {
    w: f64,
    x: f64,
    y: f64,
    z: f64,
}

impl Default for Quat {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl TryFrom<[f64; 4]> for Quat {
    type Error = QuatError;
    fn try_from(a: [f64; 4]) -> Result<Self, QuatError> {
        Quat::new(a[0], a[1], a[2], a[3])
    }
}

impl From<Quat> for [f64; 4] {
    fn from(q: Quat) -> Self {
        q.to_array()
    }
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// A unit quaternion from components whose norm is within [`NORM_TOLERANCE`] of one;
    /// the result is renormalised exactly.
    pub fn new(w: f64, x: f64, y: f64, z: f64) -> Result<Self, QuatError> {
        let norm = checked_norm(w, x, y, z)?;
        if (norm - 1.0).abs() > NORM_TOLERANCE {
            return Err(QuatError::NotUnit { norm });
        }
        Ok(Self::scaled(w, x, y, z, norm))
    }

    /// A unit quaternion from any finite, non-zero components (divides by the norm).
    pub fn normalize(w: f64, x: f64, y: f64, z: f64) -> Result<Self, QuatError> {
        let norm = checked_norm(w, x, y, z)?;
        Ok(Self::scaled(w, x, y, z, norm))
    }

    /// Components in `(w, x, y, z)` order.
    pub fn from_array(a: [f64; 4]) -> Result<Self, QuatError> {
        Self::new(a[0], a[1], a[2], a[3])
    }

    fn scaled(w: f64, x: f64, y: f64, z: f64, norm: f64) -> Self {
        // Already unit to rounding: keep the bits, so that (de)serialisation round-trips.
        if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
            return Quat { w, x, y, z };
        }
        Quat {
            w: w / norm,
            x: x / norm,
            y: y / norm,
            z: z / norm,
        }
    }

    pub fn w(&self) -> f64 {
        self.w
    }
    pub fn x(&self) -> f64 {
        self.x
    }
    pub fn y(&self) -> f64 {
        self.y
    }
    pub fn z(&self) -> f64 {
        self.z
    }
    /// The vector part `(x, y, z)`.
    pub fn vector(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
    /// Components in `(w, x, y, z)` order.
    pub fn to_array(&self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// The conjugate (for a unit quaternion, the inverse rotation).
    pub fn conj(&self) -> Self {
        Quat {
            w: self.w,
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }

    /// `-q`: the same rotation on the other hemisphere.
    pub fn negated(&self) -> Self {
        Quat {
            w: -self.w,
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }

    /// Four-dimensional dot product; its sign tells whether two quaternions share a hemisphere.
    pub fn dot(&self, other: &Quat) -> f64 {
        self.w * other.w + self.x * other.x + self.y * other.y + self.z * other.z
    }

    /// Eq. 11: `log(v, u) = arccos(v) u / |u|`, the half-angle vector (`|log q| = theta/2`,
    /// in `[0, pi]`). Computed with `atan2` for accuracy near the identity.
    pub fn log(&self) -> Vector3<f64> {
        let u = self.vector();
        let s = u.norm();
        if s == 0.0 {
            return Vector3::zeros();
        }
        u * (s.atan2(self.w) / s)
    }

    /// Eq. 12: `exp(r) = (cos|r|, sin|r| r/|r|)`, the inverse of [`Quat::log`]
    /// (a rotation by `2 |r|` about `r`). Accurate for small `|r|`.
    pub fn exp(r: &Vector3<f64>) -> Self {
        let a = r.norm();
        let sinc = if a < 1e-4 {
            1.0 - a * a / 6.0
        } else {
            a.sin() / a
        };
        Quat {
            w: a.cos(),
            x: r.x * sinc,
            y: r.y * sinc,
            z: r.z * sinc,
        }
    }

    /// The same rotation with `w >= 0` (rotation angle in `[0, pi]`).
    pub fn canonical(&self) -> Self {
        if self.w < 0.0 {
            self.negated()
        } else {
            *self
        }
    }

    /// The rotation angle in `[0, pi]`.
    pub fn angle(&self) -> f64 {
        2.0 * self.canonical().log().norm()
    }

    /// Rotation by `angle` (rad) about `axis` (any non-zero length).
    pub fn from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Result<Self, QuatError> {
        let n = axis.norm();
        if !n.is_finite() || n == 0.0 {
            return Err(QuatError::BadAxis([axis.x, axis.y, axis.z]));
        }
        if !angle.is_finite() {
            return Err(QuatError::BadAngle(angle));
        }
        Ok(Self::exp(&(axis * (0.5 * angle / n))))
    }

    /// Unit axis and angle in `[0, pi]`; the axis is `(1, 0, 0)` for the identity.
    pub fn to_axis_angle(&self) -> (Vector3<f64>, f64) {
        let r = self.canonical().log();
        let half = r.norm();
        if half == 0.0 {
            (Vector3::x(), 0.0)
        } else {
            (r / half, 2.0 * half)
        }
    }

    /// The rotation vector `theta * axis` (shortest path), i.e. `2 log(q)` with `w >= 0`.
    pub fn to_rotation_vector(&self) -> Vector3<f64> {
        2.0 * self.canonical().log()
    }

    /// Inverse of [`Quat::to_rotation_vector`].
    pub fn from_rotation_vector(v: &Vector3<f64>) -> Self {
        Self::exp(&(0.5 * v))
    }

    /// Rotates a vector: `q * (0, v) * conj(q)`.
    pub fn rotate(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let u = self.vector();
        let t = 2.0 * u.cross(v);
        v + self.w * t + u.cross(&t)
    }

    /// The rotation matrix `R` with `R v = q * v * conj(q)`.
    pub fn to_rotation_matrix(&self) -> Matrix3<f64> {
        let (w, x, y, z) = (self.w, self.x, self.y, self.z);
        Matrix3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        )
    }

    /// From a rotation matrix (orthonormal within [`ORTHONORMAL_TOLERANCE`], determinant +1),
    /// by Shepperd's method; the result has `w >= 0`.
    pub fn from_rotation_matrix(m: &Matrix3<f64>) -> Result<Self, QuatError> {
        if m.iter().any(|v| !v.is_finite()) {
            return Err(QuatError::NotRotation {
                reason: "non-finite entry".into(),
            });
        }
        let err = (m.transpose() * m - Matrix3::identity()).abs().max();
        if err > ORTHONORMAL_TOLERANCE {
            return Err(QuatError::NotRotation {
                reason: format!("|R^T R - I| = {err:e} exceeds {ORTHONORMAL_TOLERANCE:e}"),
            });
        }
        if m.determinant() < 0.0 {
            return Err(QuatError::NotRotation {
                reason: "determinant is negative (a reflection)".into(),
            });
        }
        Ok(Self::from_orthonormal_matrix(m))
    }

    /// From a matrix already known to be a rotation (e.g. a product of rotations from
    /// forward kinematics), without the checks of [`Quat::from_rotation_matrix`]; Shepperd's
    /// method, `w >= 0`. Does not allocate.
    pub fn from_orthonormal_matrix(m: &Matrix3<f64>) -> Self {
        let tr = m.trace();
        let (w, x, y, z) = if tr > m[(0, 0)] && tr > m[(1, 1)] && tr > m[(2, 2)] {
            let s = 2.0 * (1.0 + tr).sqrt();
            (
                0.25 * s,
                (m[(2, 1)] - m[(1, 2)]) / s,
                (m[(0, 2)] - m[(2, 0)]) / s,
                (m[(1, 0)] - m[(0, 1)]) / s,
            )
        } else if m[(0, 0)] >= m[(1, 1)] && m[(0, 0)] >= m[(2, 2)] {
            let s = 2.0 * (1.0 + m[(0, 0)] - m[(1, 1)] - m[(2, 2)]).sqrt();
            (
                (m[(2, 1)] - m[(1, 2)]) / s,
                0.25 * s,
                (m[(0, 1)] + m[(1, 0)]) / s,
                (m[(0, 2)] + m[(2, 0)]) / s,
            )
        } else if m[(1, 1)] >= m[(2, 2)] {
            let s = 2.0 * (1.0 - m[(0, 0)] + m[(1, 1)] - m[(2, 2)]).sqrt();
            (
                (m[(0, 2)] - m[(2, 0)]) / s,
                (m[(0, 1)] + m[(1, 0)]) / s,
                0.25 * s,
                (m[(1, 2)] + m[(2, 1)]) / s,
            )
        } else {
            let s = 2.0 * (1.0 - m[(0, 0)] - m[(1, 1)] + m[(2, 2)]).sqrt();
            (
                (m[(1, 0)] - m[(0, 1)]) / s,
                (m[(0, 2)] + m[(2, 0)]) / s,
                (m[(1, 2)] + m[(2, 1)]) / s,
                0.25 * s,
            )
        };
        let n = (w * w + x * x + y * y + z * z).sqrt();
        Self::scaled(w, x, y, z, n).canonical()
    }

    /// Fractional power `q^t = exp(t log q)` (eq. 5 uses `t = 1/2`). Follows the hemisphere
    /// of `q` as given; call [`Quat::canonical`] first for the shortest-path power.
    pub fn powf(&self, t: f64) -> Self {
        Self::exp(&(t * self.log()))
    }

    /// Spherical linear interpolation on the shortest path: `a * (conj(a) * b)^t`.
    pub fn slerp(&self, other: &Quat, t: f64) -> Self {
        *self * (self.conj() * *other).canonical().powf(t)
    }

    /// This quaternion flipped, if needed, onto the hemisphere of `reference`
    /// (`dot >= 0`), for sign continuity of a sampled sequence.
    pub fn aligned_with(&self, reference: &Quat) -> Self {
        if self.dot(reference) < 0.0 {
            self.negated()
        } else {
            *self
        }
    }
}

fn checked_norm(w: f64, x: f64, y: f64, z: f64) -> Result<f64, QuatError> {
    if ![w, x, y, z].iter().all(|v| v.is_finite()) {
        return Err(QuatError::NotFinite([w, x, y, z]));
    }
    let norm = (w * w + x * x + y * y + z * z).sqrt();
    if norm == 0.0 || !norm.is_finite() {
        return Err(QuatError::ZeroNorm);
    }
    Ok(norm)
}

impl Mul for Quat {
    type Output = Quat;
    /// Hamilton product.
    fn mul(self, b: Quat) -> Quat {
        let a = self;
        Quat {
            w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        }
    }
}

impl From<UnitQuaternion<f64>> for Quat {
    fn from(q: UnitQuaternion<f64>) -> Self {
        let c = q.quaternion();
        Quat {
            w: c.w,
            x: c.i,
            y: c.j,
            z: c.k,
        }
    }
}

impl From<Quat> for UnitQuaternion<f64> {
    fn from(q: Quat) -> Self {
        UnitQuaternion::new_unchecked(Quaternion::new(q.w, q.x, q.y, q.z))
    }
}

/// Rotation error `2 log(a * conj(b))` on the shortest path: the world-frame rotation vector
/// that takes `b` to `a` (docs/architecture.md section 3; used by eq. 8, 17 and 31).
pub fn rotation_error(a: &Quat, b: &Quat) -> Vector3<f64> {
    2.0 * (*a * b.conj()).canonical().log()
}

/// World-frame angular velocity that takes `q0` to `q1` in `dt` seconds (shortest path):
/// `2 log(q1 * conj(q0)) / dt`. `dt` must be positive.
pub fn angular_velocity(q0: &Quat, q1: &Quat, dt: f64) -> Vector3<f64> {
    rotation_error(q1, q0) / dt
}

/// Integrates a world-frame angular velocity over `dt`: `exp(omega dt / 2) * q` (eq. 9).
pub fn integrate(q: &Quat, omega: &Vector3<f64>, dt: f64) -> Quat {
    Quat::exp(&(0.5 * dt * omega)) * *q
}

/// Flips each sample onto the hemisphere of its predecessor, in place (sign continuity).
pub fn make_continuous(samples: &mut [Quat]) {
    for k in 1..samples.len() {
        samples[k] = samples[k].aligned_with(&samples[k - 1]);
    }
}

/// The skew-symmetric matrix `[v]x` with `[v]x w = v x w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

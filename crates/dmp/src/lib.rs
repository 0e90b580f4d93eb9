//! Speed-scaled Cartesian dynamic movement primitives (SS-DMPs), eq. 6-16 of the paper,
//! with a time-reversed twin for backward motion (footnote 2).
//!
//! # Notation (paper symbol -> code)
//!
//! | paper | code | meaning |
//! |---|---|---|
//! | `x` | [`DmpState::phase`] | phase, eq. 10; 1 at the start, `x_T = exp(-alpha_x)` at `t = tau` |
//! | `tau` | [`Dmp::tau`] | duration of the demonstration |
//! | `nu` | `nu` argument of [`Dmp::step`]; [`PhaseSignal`] for `nu(x)` | speed scale, eq. 16-18 |
//! | `alpha_z, beta_z, alpha_x` | [`DmpSettings`] | gains, eq. 6-10 |
//! | `Psi_i, c_i, h_i` | [`RbfBasis`] | Gaussian kernels, eq. 15 |
//! | `w_{i,p}, w_{i,o}` | `weights()` of [`VectorSystem`], [`OrientationSystem`] | eq. 13-14 |
//! | `p, z` | [`VectorState`] `y, z` | position and scaled velocity `z = tau dp/dt`, eq. 6-7 |
//! | `q, eta` | [`OrientationState`] `q, eta` | orientation and scaled angular velocity, eq. 8-9 |
//! | `g_p, g_o` | `goal()` | attractor goals |
//!
//! # Conventions and errata
//!
//! - Speed scaling: the print writes `nu(x) tau dz/dt = ...`; the text requires speed
//!   proportional to `nu` (`nu = 0` stands still), so the code integrates
//!   `dz/dt = nu (...) / tau` (see [`Dmp`]).
//! - Forcing terms vanish with the phase: `f(x) = x sum w_i Psi_i / sum Psi_i`, as in [14],
//!   so that the system converges to the goal as the text states (eq. 13-14 omit the `x`).
//! - Goal errors use the shortest path, `2 log(g * conj(q))` with the product's `w >= 0`;
//!   learning is therefore invariant to the sign of each demo quaternion.
//! - Integration is semi-implicit Euler for `z` and `p`, exact for the phase and for
//!   `q <- exp(h eta / 2) * q` (eq. 9).
//!
//! # Model and data
//!
//! [`Dmp`] is the immutable learned model (serialisable, versioned JSON); [`DmpState`] is
//! the preallocated integration state. [`Dmp::step`] never allocates.

mod basis;
pub mod demo;
mod dmp;
mod encoder;
mod error;
mod settings;
mod system;

pub use basis::{PhaseRegression, RbfBasis};
pub use dmp::{Direction, Dmp, DmpFitter, DmpState, FORMAT_VERSION};
pub use encoder::PhaseSignal;
pub use error::DmpError;
pub use settings::{DmpSettings, MAX_BASIS};
pub use system::{
    unwrap_rotation, Activations, FitContext, OrientationState, OrientationSystem, Pair,
    TransformationSystem, VectorState, VectorSystem,
};

use nalgebra::Vector3;
use pbd_quat::Quat;

/// Position (3-D vector system) and orientation on one phase.
pub type CartesianSystem = Pair<VectorSystem, OrientationSystem>;
/// A Cartesian pose SS-DMP.
pub type CartesianDmp = Dmp<CartesianSystem>;
/// Absolute and relative Cartesian systems (eq. 1-4) on one phase.
pub type BimanualSystem = Pair<CartesianSystem, CartesianSystem>;
/// The bi-manual task DMP: `first` is the absolute pose, `second` the relative pose.
pub type BimanualDmp = Dmp<BimanualSystem>;
/// An N-dimensional SS-DMP.
pub type VectorDmp = Dmp<VectorSystem>;
/// A quaternion SS-DMP.
pub type OrientationDmp = Dmp<OrientationSystem>;

/// One Cartesian sample as [`CartesianSystem`] takes it.
pub fn cartesian_sample(position: &Vector3<f64>, orientation: Quat) -> (Vec<f64>, Quat) {
    (position.iter().copied().collect(), orientation)
}

/// Zips positions and orientations into Cartesian samples, checking lengths and finiteness.
pub fn cartesian_samples(
    positions: &[Vector3<f64>],
    orientations: &[Quat],
) -> Result<Vec<(Vec<f64>, Quat)>, DmpError> {
    demo::check_len("orientations", positions.len(), orientations.len())?;
    Ok(positions
        .iter()
        .zip(orientations)
        .map(|(p, q)| cartesian_sample(p, *q))
        .collect())
}

/// Position and orientation of a Cartesian state.
pub fn cartesian_pose(state: &(VectorState, OrientationState)) -> (Vector3<f64>, Quat) {
    let y = &state.0.y;
    (Vector3::new(y[0], y[1], y[2]), state.1.q)
}

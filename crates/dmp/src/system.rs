//! Transformation systems (eq. 6-9): what evolves along the shared phase.
//!
//! A [`TransformationSystem`] is the learned part of one DMP (start, goal, forcing weights);
//! its `State` is what integrates. The N-dimensional [`VectorSystem`] (positions are its
//! 3-D case), the [`OrientationSystem`] (unit quaternions) and the generic [`Pair`] compose
//! into the Cartesian pose DMP and the bi-manual (absolute + relative) DMP without copying code.

use crate::demo::{angular_velocities, check_finite, differentiate};
use crate::{DmpError, DmpSettings};
use nalgebra::Vector3;
use pbd_quat::{rotation_error, Quat};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::ops::Range;

/// What every system sees while it fits its weights to one demonstration.
pub struct FitContext<'a> {
    pub settings: &'a DmpSettings,
    /// Strictly increasing sample times (checked).
    pub times: &'a [f64],
    /// `tau`, the duration of the demonstration.
    pub tau: f64,
    /// The forcing-term regression over the samples' phases (eq. 13-14).
    pub regression: &'a crate::PhaseRegression,
}

/// The normalised activations at the current phase, shared by every system of a DMP.
pub struct Activations<'a> {
    /// The phase `x` the activations were evaluated at.
    pub phase: f64,
    pub psi: &'a [f64],
    pub range: Range<usize>,
}

impl Activations<'_> {
    /// The forcing term `x sum_i w_i Psi_i(x) / sum_i Psi_i(x)` (eq. 13-14).
    pub fn forcing(&self, weights: &[f64]) -> f64 {
        let r = self.range.clone();
        let s: f64 = weights[r.clone()]
            .iter()
            .zip(&self.psi[r])
            .map(|(w, p)| w * p)
            .sum();
        self.phase * s
    }
}

/// One transformation system of an SS-DMP.
pub trait TransformationSystem: Clone + Debug + Serialize + DeserializeOwned {
    /// One demonstrated sample (a pose).
    type Sample: Clone + Debug;
    /// The integrated state: the pose and its scaled velocity (`z`, `eta` of eq. 6-9).
    type State: Clone + Debug + PartialEq;

    /// A name for the file format, e.g. `"cartesian"`.
    fn kind() -> String;
    /// Fits start, goal and weights to `samples` taken at `ctx.times`.
    fn fit(ctx: &FitContext<'_>, samples: &[&Self::Sample]) -> Result<Self, DmpError>;
    /// At the start pose with zero velocity.
    fn start_state(&self) -> Self::State;
    /// One semi-implicit Euler step of eq. 6-9 with `h = |nu| dt / tau`.
    fn step(&self, settings: &DmpSettings, state: &mut Self::State, act: &Activations<'_>, h: f64);
    /// Maps a state of this system onto the time-reversed system `to` at the same pose:
    /// velocities change sign (and an orientation's goal error moves to `to`'s goal).
    fn mirror(&self, to: &Self, state: &mut Self::State);
    /// Checks a deserialised system against the basis size.
    fn check(&self, n_basis: usize) -> Result<(), DmpError>;
    /// The forcing weights, one row of `N` per dimension (for comparisons and analysis).
    fn weights(&self) -> Vec<&[f64]>;
}

fn check_weights(
    what: &'static str,
    weights: &[Vec<f64>],
    dim: usize,
    n: usize,
) -> Result<(), DmpError> {
    if weights.len() != dim {
        return Err(DmpError::LengthMismatch {
            what,
            expected: dim,
            got: weights.len(),
        });
    }
    for w in weights {
        if w.len() != n {
            return Err(DmpError::LengthMismatch {
                what,
                expected: n,
                got: w.len(),
            });
        }
        check_finite(what, w, 1)?;
        check_bound(what, w, MAX_WEIGHT)?;
    }
    Ok(())
}

/// Largest forcing weight a loaded DMP may have (fitted ones are below 1e6).
const MAX_WEIGHT: f64 = 1e12;
/// Largest coordinate of a start or goal [m].
const MAX_COORDINATE: f64 = 1e6;

fn check_bound(what: &'static str, values: &[f64], bound: f64) -> Result<(), DmpError> {
    if values.iter().any(|v| v.abs() > bound) {
        return Err(DmpError::OutOfRange { what, bound });
    }
    Ok(())
}

/// An N-dimensional point attractor with forcing term (eq. 6-7); positions are `dim = 3`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorSystem {
    start: Vec<f64>,
    goal: Vec<f64>,
    weights: Vec<Vec<f64>>,
}

/// `y` and `z = tau dy/dt` (at nominal speed) of eq. 6-7.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorState {
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

impl VectorSystem {
    pub fn dim(&self) -> usize {
        self.goal.len()
    }
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }
}

impl TransformationSystem for VectorSystem {
    type Sample = Vec<f64>;
    type State = VectorState;

    fn kind() -> String {
        "vector".into()
    }

    fn fit(ctx: &FitContext<'_>, samples: &[&Vec<f64>]) -> Result<Self, DmpError> {
        let dim = samples.first().map_or(0, |s| s.len());
        if dim == 0 {
            return Err(DmpError::LengthMismatch {
                what: "vector sample dimension",
                expected: 1,
                got: 0,
            });
        }
        let mut y = Vec::with_capacity(samples.len() * dim);
        for (k, s) in samples.iter().enumerate() {
            if s.len() != dim {
                return Err(DmpError::LengthMismatch {
                    what: "vector sample dimension",
                    expected: dim,
                    got: s.len(),
                });
            }
            if s.iter().any(|v| !v.is_finite()) {
                return Err(DmpError::NonFinite {
                    what: "position",
                    index: k,
                });
            }
            y.extend_from_slice(s);
        }
        let v = differentiate(ctx.times, &y, dim);
        let a = differentiate(ctx.times, &v, dim);
        let goal = samples[samples.len() - 1].clone();
        let (az, bz, tau) = (ctx.settings.alpha_z, ctx.settings.beta_z, ctx.tau);
        // eq. 6 solved for f with z = tau v and tau dz/dt = tau^2 a
        let targets: Vec<f64> = (0..y.len())
            .map(|i| tau * tau * a[i] - az * (bz * (goal[i % dim] - y[i]) - tau * v[i]))
            .collect();
        Ok(Self {
            start: samples[0].clone(),
            goal,
            weights: ctx.regression.solve(&targets, dim),
        })
    }

    fn start_state(&self) -> VectorState {
        VectorState {
            y: self.start.clone(),
            z: vec![0.0; self.dim()],
        }
    }

    fn step(&self, s: &DmpSettings, state: &mut VectorState, act: &Activations<'_>, h: f64) {
        for d in 0..self.dim() {
            let f = act.forcing(&self.weights[d]);
            let dz = s.alpha_z * (s.beta_z * (self.goal[d] - state.y[d]) - state.z[d]) + f;
            state.z[d] += h * dz;
            state.y[d] += h * state.z[d];
        }
    }

    fn mirror(&self, _: &Self, state: &mut VectorState) {
        state.z.iter_mut().for_each(|z| *z = -*z);
    }

    fn check(&self, n_basis: usize) -> Result<(), DmpError> {
        let dim = self.goal.len();
        if dim == 0 || self.start.len() != dim {
            return Err(DmpError::LengthMismatch {
                what: "start",
                expected: dim.max(1),
                got: self.start.len(),
            });
        }
        check_finite("start", &self.start, dim)?;
        check_finite("goal", &self.goal, dim)?;
        check_bound("start", &self.start, MAX_COORDINATE)?;
        check_bound("goal", &self.goal, MAX_COORDINATE)?;
        check_weights("vector weights", &self.weights, dim, n_basis)
    }

    fn weights(&self) -> Vec<&[f64]> {
        self.weights.iter().map(Vec::as_slice).collect()
    }
}

/// The rotation vector of the same rotation as `e` (`|e| <= pi`, as `rotation_error` gives
/// it) nearest `reference`: `(|e| + 2 pi k) e / |e|` for the integer `k` that fits best (about
/// `reference`'s direction when `e` is zero). A path that turns more than 180 degrees keeps
/// its goal error continuous this way, beyond pi.
pub fn unwrap_rotation(e: &Vector3<f64>, reference: &Vector3<f64>) -> Vector3<f64> {
    let theta = e.norm();
    let axis = if theta > 1e-12 {
        e / theta
    } else if reference.norm() > 1e-12 {
        reference.normalize()
    } else {
        return *e;
    };
    let u = reference.dot(&axis);
    let k = ((u - theta) / std::f64::consts::TAU).round();
    axis * (theta + std::f64::consts::TAU * k)
}

/// The orientation system of eq. 8-9 on unit quaternions. The goal error is
/// `2 log(g * conj(q))` continued along the path (a demonstration that turns more than 180
/// degrees has a goal error beyond pi, which the shortest-path logarithm cannot represent):
/// the fit unwraps it backwards from the goal ([`unwrap_rotation`]), keeps the
/// error at the start (`start_error`), and a rollout carries the error in its state and
/// unwraps each step's logarithm next to the last one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrientationSystem {
    start: Quat,
    goal: Quat,
    weights: Vec<Vec<f64>>,
    /// The continued goal error at the start (`|e| > pi` for a path turning more than 180
    /// degrees); files written before it existed read the shortest one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    start_error: Option<[f64; 3]>,
}

/// `q`, `eta = tau omega` (world-frame angular velocity at nominal speed) of eq. 8-9, and the
/// continued goal error `e` the last step used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationState {
    pub q: Quat,
    pub eta: Vector3<f64>,
    pub e: Vector3<f64>,
}

impl OrientationSystem {
    pub fn start(&self) -> Quat {
        self.start
    }
    pub fn goal(&self) -> Quat {
        self.goal
    }
    /// The continued goal error at the start.
    pub fn start_error(&self) -> Vector3<f64> {
        self.start_error
            .map(Vector3::from)
            .unwrap_or_else(|| rotation_error(&self.goal, &self.start))
    }
}

impl TransformationSystem for OrientationSystem {
    type Sample = Quat;
    type State = OrientationState;

    fn kind() -> String {
        "orientation".into()
    }

    fn fit(ctx: &FitContext<'_>, samples: &[&Quat]) -> Result<Self, DmpError> {
        let omega = angular_velocities(ctx.times, samples);
        let domega = differentiate(ctx.times, &omega, 3);
        let goal = *samples[samples.len() - 1];
        let (az, bz, tau) = (ctx.settings.alpha_z, ctx.settings.beta_z, ctx.tau);
        // the goal error continued backwards from the goal (0 there) along the demonstration
        let mut errors = vec![Vector3::zeros(); samples.len()];
        let mut next = Vector3::zeros();
        for (k, q) in samples.iter().enumerate().rev() {
            next = unwrap_rotation(&rotation_error(&goal, q), &next);
            errors[k] = next;
        }
        let mut targets = Vec::with_capacity(samples.len() * 3);
        for (k, e) in errors.iter().enumerate() {
            // eq. 8 solved for f
            for d in 0..3 {
                let i = 3 * k + d;
                targets.push(tau * tau * domega[i] - az * (bz * e[d] - tau * omega[i]));
            }
        }
        let e0 = errors[0];
        Ok(Self {
            start: *samples[0],
            goal,
            weights: ctx.regression.solve(&targets, 3),
            start_error: Some([e0.x, e0.y, e0.z]),
        })
    }

    fn start_state(&self) -> OrientationState {
        OrientationState {
            q: self.start,
            eta: Vector3::zeros(),
            e: self.start_error(),
        }
    }

    fn step(&self, s: &DmpSettings, state: &mut OrientationState, act: &Activations<'_>, h: f64) {
        let e = unwrap_rotation(&rotation_error(&self.goal, &state.q), &state.e);
        state.e = e;
        for d in 0..3 {
            let f = act.forcing(&self.weights[d]);
            state.eta[d] += h * (s.alpha_z * (s.beta_z * e[d] - state.eta[d]) + f);
        }
        // eq. 9: tau dq/dt = 1/2 eta * q, integrated exactly over the step
        state.q = Quat::exp(&(0.5 * h * state.eta)) * state.q;
    }

    fn mirror(&self, to: &Self, state: &mut OrientationState) {
        state.eta = -state.eta;
        // the error to `to`'s goal (this system's start) continues this system's error minus
        // its whole turn (exact for a turn about a fixed axis)
        let reference = state.e - self.start_error();
        state.e = unwrap_rotation(&rotation_error(&to.goal, &state.q), &reference);
    }

    fn check(&self, n_basis: usize) -> Result<(), DmpError> {
        if let Some(e) = self.start_error {
            check_finite("orientation start_error", &e, 3)?;
            check_bound("orientation start_error", &e, MAX_COORDINATE)?;
        }
        check_weights("orientation weights", &self.weights, 3, n_basis)
    }

    fn weights(&self) -> Vec<&[f64]> {
        self.weights.iter().map(Vec::as_slice).collect()
    }
}

/// Two systems on one phase: `(position, orientation)` for a Cartesian pose,
/// `(absolute, relative)` for the bi-manual task (eq. 1-4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "A: TransformationSystem, B: TransformationSystem")]
pub struct Pair<A, B> {
    pub first: A,
    pub second: B,
}

impl<A: TransformationSystem, B: TransformationSystem> TransformationSystem for Pair<A, B> {
    type Sample = (A::Sample, B::Sample);
    type State = (A::State, B::State);

    fn kind() -> String {
        format!("pair({},{})", A::kind(), B::kind())
    }

    fn fit(ctx: &FitContext<'_>, samples: &[&Self::Sample]) -> Result<Self, DmpError> {
        let (a, b): (Vec<&A::Sample>, Vec<&B::Sample>) =
            samples.iter().map(|(a, b)| (a, b)).unzip();
        Ok(Self {
            first: A::fit(ctx, &a)?,
            second: B::fit(ctx, &b)?,
        })
    }

    fn start_state(&self) -> Self::State {
        (self.first.start_state(), self.second.start_state())
    }

    fn step(&self, s: &DmpSettings, state: &mut Self::State, act: &Activations<'_>, h: f64) {
        self.first.step(s, &mut state.0, act, h);
        self.second.step(s, &mut state.1, act, h);
    }

    fn mirror(&self, to: &Self, state: &mut Self::State) {
        self.first.mirror(&to.first, &mut state.0);
        self.second.mirror(&to.second, &mut state.1);
    }

    fn check(&self, n_basis: usize) -> Result<(), DmpError> {
        self.first.check(n_basis)?;
        self.second.check(n_basis)
    }

    fn weights(&self) -> Vec<&[f64]> {
        let mut w = self.first.weights();
        w.extend(self.second.weights());
        w
    }
}

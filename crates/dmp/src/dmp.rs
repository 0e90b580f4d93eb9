//! The speed-scaled DMP (eq. 6-10) with its time-reversed twin (paper footnote 2).

use crate::basis::{PhaseRegression, RbfBasis};
use crate::demo::{check_len, check_times};
use crate::system::{Activations, FitContext, TransformationSystem};
use crate::{DmpError, DmpSettings};
use serde::{Deserialize, Serialize};

/// Version of the JSON format written by [`Dmp::to_json`].
pub const FORMAT_VERSION: u32 = 1;

/// Which of the two learned systems is integrating.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    Forward,
    Reverse,
}

/// A learned SS-DMP: a forward system fitted to the demonstration and a reverse system
/// fitted to the time-reversed demonstration, on one phase `x`.
///
/// Speed scaling. The print of eq. 6-10 multiplies `tau` by `nu(x)`, which would make
/// `nu = 0` infinitely fast; the text (and [15]) mean the opposite: the speed is
/// proportional to `nu`, `nu = 0` stands still and `nu < 0` moves backwards. This crate
/// integrates `(tau / nu) dy/dt = f(y)`, i.e. `dy/dt = nu f(y) / tau`.
///
/// Reverse motion (footnote 2). With `nu < 0` the forward DMP is unstable, so the reverse
/// DMP runs at speed `|nu|`. The phase stays the forward phase `x` throughout (eq. 10 with
/// `nu < 0` simply lets `x` grow back towards 1); the reverse DMP is evaluated at its own
/// phase `x_r = x_T / x` with `x_T = exp(-alpha_x)`, the phase at the end of the demo, which
/// is exactly the reverse DMP's phase at the same point of the path. At a switch the pose
/// is kept and the scaled velocities change sign ([`TransformationSystem::mirror`]), so the
/// motion continues from the current pose without a jump.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "DmpFile<S>",
    into = "DmpFile<S>",
    bound = "S: TransformationSystem"
)]
pub struct Dmp<S: TransformationSystem> {
    settings: DmpSettings,
    tau: f64,
    forward: S,
    reverse: S,
    basis: RbfBasis,
}

/// The on-disk form of a [`Dmp`] (JSON).
#[derive(Serialize, Deserialize)]
#[serde(bound = "S: TransformationSystem")]
struct DmpFile<S> {
    format_version: u32,
    kind: String,
    settings: DmpSettings,
    tau: f64,
    forward: S,
    reverse: S,
}

impl<S: TransformationSystem> TryFrom<DmpFile<S>> for Dmp<S> {
    type Error = DmpError;
    fn try_from(f: DmpFile<S>) -> Result<Self, DmpError> {
        if f.format_version != FORMAT_VERSION {
            return Err(DmpError::FormatVersion {
                found: f.format_version,
                supported: FORMAT_VERSION,
            });
        }
        if f.kind != S::kind() {
            return Err(DmpError::Parse(format!(
                "file holds a `{}` DMP, expected `{}`",
                f.kind,
                S::kind()
            )));
        }
        f.settings.validate()?;
        if !(f.tau.is_finite() && f.tau > 0.0) {
            return Err(DmpError::BadSetting {
                name: "tau",
                value: f.tau,
                why: "must be finite and > 0",
            });
        }
        f.forward.check(f.settings.n_basis)?;
        f.reverse.check(f.settings.n_basis)?;
        let basis = basis_for(&f.settings)?;
        Ok(Self {
            settings: f.settings,
            tau: f.tau,
            forward: f.forward,
            reverse: f.reverse,
            basis,
        })
    }
}

impl<S: TransformationSystem> From<Dmp<S>> for DmpFile<S> {
    fn from(d: Dmp<S>) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            kind: S::kind(),
            settings: d.settings,
            tau: d.tau,
            forward: d.forward,
            reverse: d.reverse,
        }
    }
}

fn basis_for(s: &DmpSettings) -> Result<RbfBasis, DmpError> {
    RbfBasis::new(s.n_basis, s.alpha_x, s.basis_overlap)
}

/// The part of [`Dmp::fit`] that depends only on the settings and the sample times: the basis
/// and the factorised regressions of both directions (eq. 11-15). Fitting many paths on the
/// same time grid (the teaching worker re-encodes the blended path at every turn,
/// docs/teaching.md) builds it once.
pub struct DmpFitter {
    settings: DmpSettings,
    times: Vec<f64>,
    reversed_times: Vec<f64>,
    tau: f64,
    basis: RbfBasis,
    regression: PhaseRegression,
    /// `None`: the grid is symmetric in time and the reverse demo uses `regression`.
    reverse_regression: Option<PhaseRegression>,
}

impl DmpFitter {
    /// `times` strictly increasing (possibly non-uniform); `tau` is their span.
    pub fn new(settings: DmpSettings, times: &[f64]) -> Result<Self, DmpError> {
        settings.validate()?;
        check_times(times)?;
        let basis = basis_for(&settings)?;
        let (t0, t1) = (times[0], times[times.len() - 1]);
        let tau = t1 - t0;
        let phases = |ts: &[f64]| -> Vec<f64> {
            ts.iter()
                .map(|t| (-settings.alpha_x * (t - t0) / tau).exp())
                .collect()
        };
        let regression =
            PhaseRegression::new(&basis, &phases(times), true, settings.regularization)?;
        // the reverse demo: samples in reverse order at times t0 + t1 - t_{K-1-k}
        let reversed_times: Vec<f64> = times.iter().rev().map(|t| t0 + t1 - t).collect();
        let symmetric_grid = reversed_times
            .iter()
            .zip(times)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * tau);
        let reverse_regression = if symmetric_grid {
            None
        } else {
            Some(PhaseRegression::new(
                &basis,
                &phases(&reversed_times),
                true,
                settings.regularization,
            )?)
        };
        Ok(DmpFitter {
            settings,
            times: times.to_vec(),
            reversed_times,
            tau,
            basis,
            regression,
            reverse_regression,
        })
    }

    /// Fits both directions to `samples` (one per time of [`DmpFitter::new`]).
    pub fn fit<S: TransformationSystem>(&self, samples: &[S::Sample]) -> Result<Dmp<S>, DmpError> {
        check_len("samples", self.times.len(), samples.len())?;
        let forward_samples: Vec<&S::Sample> = samples.iter().collect();
        let forward = S::fit(
            &FitContext {
                settings: &self.settings,
                times: &self.times,
                tau: self.tau,
                regression: &self.regression,
            },
            &forward_samples,
        )?;
        let reversed_samples: Vec<&S::Sample> = samples.iter().rev().collect();
        let reverse = S::fit(
            &FitContext {
                settings: &self.settings,
                times: &self.reversed_times,
                tau: self.tau,
                regression: self.reverse_regression.as_ref().unwrap_or(&self.regression),
            },
            &reversed_samples,
        )?;
        Ok(Dmp {
            settings: self.settings,
            tau: self.tau,
            forward,
            reverse,
            basis: self.basis.clone(),
        })
    }
}

/// The integration state of a [`Dmp`] (the "data" of the model/data split): allocated once
/// by [`Dmp::start_state`], then stepped without allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct DmpState<S: TransformationSystem> {
    phase: f64,
    direction: Direction,
    system: S::State,
    speed_over_tau: f64,
    psi: Vec<f64>,
}

impl<S: TransformationSystem> DmpState<S> {
    /// The forward phase `x` (eq. 10): 1 at the start, `exp(-alpha_x)` at the end of the demo.
    pub fn phase(&self) -> f64 {
        self.phase
    }
    /// Which system integrated the last step.
    pub fn direction(&self) -> Direction {
        self.direction
    }
    /// Pose and scaled velocity of the active system.
    pub fn system(&self) -> &S::State {
        &self.system
    }
    /// `|nu| / tau` of the last step: the physical velocity is this times the scaled one
    /// (`dy/dt = |nu| z / tau`; `z` already points backwards when reversing).
    pub fn speed_over_tau(&self) -> f64 {
        self.speed_over_tau
    }
}

impl<S: TransformationSystem> Dmp<S> {
    /// Fits both directions to a demonstration with strictly increasing (possibly
    /// non-uniform) `times`; `tau` is the demo's duration.
    ///
    /// ```
    /// use pbd_dmp::{DmpSettings, VectorDmp};
    /// // a 2 s demonstration of a 1-D reach from 0 to 1 (smooth step)
    /// let times: Vec<f64> = (0..=200).map(|k| k as f64 * 0.01).collect();
    /// let samples: Vec<Vec<f64>> = times
    ///     .iter()
    ///     .map(|t| vec![0.5 - 0.5 * (std::f64::consts::PI * t / 2.0).cos()])
    ///     .collect();
    /// let dmp = VectorDmp::fit(DmpSettings::default(), &times, &samples).unwrap();
    /// let mut state = dmp.start_state();
    /// for _ in 0..2000 {
    ///     dmp.step(&mut state, 0.001, 1.0).unwrap(); // nu = 1: as demonstrated
    /// }
    /// assert!((state.system().y[0] - 1.0).abs() < 0.01); // at the goal after tau
    /// for _ in 0..2000 {
    ///     dmp.step(&mut state, 0.001, -1.0).unwrap(); // nu < 0: back along the path
    /// }
    /// assert!(state.system().y[0].abs() < 0.01);
    /// ```
    pub fn fit(
        settings: DmpSettings,
        times: &[f64],
        samples: &[S::Sample],
    ) -> Result<Self, DmpError> {
        DmpFitter::new(settings, times)?.fit(samples)
    }

    pub fn settings(&self) -> &DmpSettings {
        &self.settings
    }
    /// `tau`: the demonstration's duration, the time constant of eq. 6-10.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// The system fitted to the demonstration.
    pub fn forward(&self) -> &S {
        &self.forward
    }
    /// The system fitted to the time-reversed demonstration.
    pub fn reverse(&self) -> &S {
        &self.reverse
    }
    pub fn basis(&self) -> &RbfBasis {
        &self.basis
    }
    /// `x_T = exp(-alpha_x)`, the phase at the end of the demonstration.
    pub fn final_phase(&self) -> f64 {
        self.settings.final_phase()
    }

    /// A state at the start of the movement (`x = 1`, start pose, at rest). Allocates.
    pub fn start_state(&self) -> DmpState<S> {
        DmpState {
            phase: 1.0,
            direction: Direction::Forward,
            system: self.forward.start_state(),
            speed_over_tau: 0.0,
            psi: vec![0.0; self.basis.len()],
        }
    }

    /// Back to the start of the movement, in place.
    pub fn reset(&self, state: &mut DmpState<S>) {
        state.phase = 1.0;
        state.direction = Direction::Forward;
        state.system = self.forward.start_state();
        state.speed_over_tau = 0.0;
    }

    /// Advances `state` by `dt >= 0` seconds at speed scale `nu` (eq. 6-10, 18): `nu > 0`
    /// forward, `nu = 0` holds the state exactly, `nu < 0` backward along the same path.
    /// `alpha_z |nu| dt / tau <= 1` (e.g. `|nu| <= 416` at 0.5 ms for a 10 s skill), else
    /// [`DmpError::StepTooLong`]. Does not allocate.
    pub fn step(&self, state: &mut DmpState<S>, dt: f64, nu: f64) -> Result<(), DmpError> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(DmpError::BadStep {
                name: "dt",
                value: dt,
            });
        }
        if !nu.is_finite() {
            return Err(DmpError::BadStep {
                name: "nu",
                value: nu,
            });
        }
        let ratio = self.settings.alpha_z * nu.abs() * dt / self.tau;
        if ratio > 1.0 {
            // the semi-implicit Euler step of eq. 6-9 diverges beyond this
            return Err(DmpError::StepTooLong { nu, dt, ratio });
        }
        let wanted = if nu > 0.0 {
            Direction::Forward
        } else if nu < 0.0 {
            Direction::Reverse
        } else {
            state.direction
        };
        let x_end = self.final_phase();
        if wanted != state.direction {
            // Outside [x_T, 1] the active system is settled at its goal, which is the other
            // system's start: restart the other one there.
            state.phase = state.phase.clamp(x_end, 1.0);
            let (from, to) = match wanted {
                Direction::Forward => (&self.reverse, &self.forward),
                Direction::Reverse => (&self.forward, &self.reverse),
            };
            from.mirror(to, &mut state.system);
            state.direction = wanted;
        }
        state.speed_over_tau = nu.abs() / self.tau;
        let h = nu.abs() * dt / self.tau;
        if h == 0.0 {
            return Ok(());
        }
        let (system, x) = match state.direction {
            Direction::Forward => (&self.forward, state.phase),
            Direction::Reverse => (&self.reverse, x_end / state.phase),
        };
        let range = self.basis.activations(x, &mut state.psi);
        let act = Activations {
            phase: x,
            psi: &state.psi,
            range,
        };
        system.step(&self.settings, &mut state.system, &act, h);
        // eq. 10 with the speed scale: dx/dt = -nu alpha_x x / tau, exact over the step
        state.phase *= (-nu * self.settings.alpha_x * dt / self.tau).exp();
        Ok(())
    }

    /// Integrates from the start with one `nu` per step and returns the phase and state
    /// after every step (the first entry is the start). Allocates; for offline use.
    pub fn rollout(&self, dt: f64, nus: &[f64]) -> Result<Vec<(f64, S::State)>, DmpError> {
        let mut state = self.start_state();
        let mut out = Vec::with_capacity(nus.len() + 1);
        out.push((state.phase, state.system.clone()));
        for &nu in nus {
            self.step(&mut state, dt, nu)?;
            out.push((state.phase, state.system.clone()));
        }
        Ok(out)
    }

    /// The DMP as versioned JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a DMP always serialises")
    }

    /// Reads [`Dmp::to_json`]'s output; checks the format version first, then the kind and
    /// every field, with typed errors.
    pub fn from_json(text: &str) -> Result<Self, DmpError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| DmpError::Parse(e.to_string()))?;
        check_format_version(&value)?;
        let kind = value.get("kind").and_then(serde_json::Value::as_str);
        if kind != Some(S::kind().as_str()) {
            return Err(DmpError::Parse(format!(
                "file holds a `{}` DMP, expected `{}`",
                kind.unwrap_or("?"),
                S::kind()
            )));
        }
        // from the text again (not the value): serde's errors then carry line and column
        let file: DmpFile<S> =
            serde_json::from_str(text).map_err(|e| DmpError::Parse(e.to_string()))?;
        Self::try_from(file)
    }
}

/// Checks the `format_version` field of a parsed JSON document.
pub(crate) fn check_format_version(value: &serde_json::Value) -> Result<(), DmpError> {
    match value
        .get("format_version")
        .and_then(serde_json::Value::as_u64)
    {
        Some(v) if v == u64::from(FORMAT_VERSION) => Ok(()),
        Some(v) => Err(DmpError::FormatVersion {
            found: u32::try_from(v).unwrap_or(u32::MAX),
            supported: FORMAT_VERSION,
        }),
        None => Err(DmpError::Parse(
            "missing or non-integer `format_version`".into(),
        )),
    }
}

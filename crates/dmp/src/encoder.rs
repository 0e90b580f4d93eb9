//! Phase-indexed RBF encoding of arbitrary vector signals: the speed profile `nu(x)`
//! (eq. 16) and, later, force, stiffness and `W_a` profiles along the task.

use crate::basis::{PhaseRegression, RbfBasis};
use crate::dmp::{check_format_version, FORMAT_VERSION};
use crate::{DmpError, DmpSettings};
use serde::{Deserialize, Serialize};

/// `y(x) = sum_j v_j Psi_j(x) / sum_j Psi_j(x)` for a `dim`-dimensional signal (eq. 16; no
/// phase factor, so the signal need not vanish at the end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PhaseSignalFile", into = "PhaseSignalFile")]
pub struct PhaseSignal {
    alpha_x: f64,
    basis_overlap: f64,
    weights: Vec<Vec<f64>>,
    basis: RbfBasis,
}

#[derive(Serialize, Deserialize)]
struct PhaseSignalFile {
    format_version: u32,
    alpha_x: f64,
    basis_overlap: f64,
    /// One row of `M` weights per dimension.
    weights: Vec<Vec<f64>>,
}

impl TryFrom<PhaseSignalFile> for PhaseSignal {
    type Error = DmpError;
    fn try_from(f: PhaseSignalFile) -> Result<Self, DmpError> {
        if f.format_version != FORMAT_VERSION {
            return Err(DmpError::FormatVersion {
                found: f.format_version,
                supported: FORMAT_VERSION,
            });
        }
        let m = f.weights.first().map_or(0, Vec::len);
        let basis = RbfBasis::new(m, f.alpha_x, f.basis_overlap)?;
        for (d, w) in f.weights.iter().enumerate() {
            if w.len() != m {
                return Err(DmpError::LengthMismatch {
                    what: "signal weights",
                    expected: m,
                    got: w.len(),
                });
            }
            if w.iter().any(|v| !v.is_finite()) {
                return Err(DmpError::NonFinite {
                    what: "signal weights row",
                    index: d,
                });
            }
        }
        Ok(Self {
            alpha_x: f.alpha_x,
            basis_overlap: f.basis_overlap,
            weights: f.weights,
            basis,
        })
    }
}

impl From<PhaseSignal> for PhaseSignalFile {
    fn from(s: PhaseSignal) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            alpha_x: s.alpha_x,
            basis_overlap: s.basis_overlap,
            weights: s.weights,
        }
    }
}

impl PhaseSignal {
    /// A constant signal (e.g. `nu(x) = 1`, the paper's initial speed profile).
    pub fn constant(settings: &DmpSettings, value: &[f64]) -> Result<Self, DmpError> {
        settings.validate()?;
        if let Some(i) = value.iter().position(|v| !v.is_finite()) {
            return Err(DmpError::NonFinite {
                what: "constant value",
                index: i,
            });
        }
        Ok(Self {
            alpha_x: settings.alpha_x,
            basis_overlap: settings.basis_overlap,
            weights: value.iter().map(|v| vec![*v; settings.n_basis]).collect(),
            basis: RbfBasis::new(settings.n_basis, settings.alpha_x, settings.basis_overlap)?,
        })
    }

    /// Fits `settings.n_basis` weights per dimension to `values` (row-major, `dim` values per
    /// sample) observed at `phases` (any order, each in `(0, 1]`-ish range of the task), by
    /// regularised least squares.
    pub fn fit(
        settings: &DmpSettings,
        phases: &[f64],
        values: &[f64],
        dim: usize,
    ) -> Result<Self, DmpError> {
        settings.validate()?;
        if phases.len() < 2 {
            return Err(DmpError::TooFewSamples {
                what: "phase signal",
                got: phases.len(),
                min: 2,
            });
        }
        if dim == 0 {
            return Err(DmpError::LengthMismatch {
                what: "signal dimension",
                expected: 1,
                got: 0,
            });
        }
        if values.len() != phases.len() * dim {
            return Err(DmpError::LengthMismatch {
                what: "signal values",
                expected: phases.len() * dim,
                got: values.len(),
            });
        }
        if let Some(i) = phases.iter().position(|v| !v.is_finite() || *v <= 0.0) {
            return Err(DmpError::NonFinite {
                what: "phase (must be finite and > 0)",
                index: i,
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(DmpError::NonFinite {
                what: "signal value",
                index: i / dim,
            });
        }
        let basis = RbfBasis::new(settings.n_basis, settings.alpha_x, settings.basis_overlap)?;
        let regression = PhaseRegression::new(&basis, phases, false, settings.regularization)?;
        let weights = regression.solve(values, dim);
        Ok(Self {
            alpha_x: settings.alpha_x,
            basis_overlap: settings.basis_overlap,
            weights,
            basis,
        })
    }

    pub fn dim(&self) -> usize {
        self.weights.len()
    }

    /// `M`, the number of basis functions.
    pub fn n_basis(&self) -> usize {
        self.basis.len()
    }

    pub fn weights(&self) -> &[Vec<f64>] {
        &self.weights
    }

    /// Evaluates the signal at phase `x` into `out` (length `dim`), using `scratch`
    /// (length `n_basis`) for the activations. Does not allocate.
    pub fn eval_into(&self, x: f64, scratch: &mut [f64], out: &mut [f64]) -> Result<(), DmpError> {
        if scratch.len() != self.n_basis() {
            return Err(DmpError::LengthMismatch {
                what: "scratch",
                expected: self.n_basis(),
                got: scratch.len(),
            });
        }
        if out.len() != self.dim() {
            return Err(DmpError::LengthMismatch {
                what: "output",
                expected: self.dim(),
                got: out.len(),
            });
        }
        if !x.is_finite() {
            return Err(DmpError::BadStep {
                name: "phase",
                value: x,
            });
        }
        let range = self.basis.activations(x, scratch);
        for (o, w) in out.iter_mut().zip(&self.weights) {
            *o = w[range.clone()]
                .iter()
                .zip(&scratch[range.clone()])
                .map(|(a, b)| a * b)
                .sum();
        }
        Ok(())
    }

    /// Evaluates the signal at phase `x`. Allocates; for offline use.
    pub fn eval(&self, x: f64) -> Result<Vec<f64>, DmpError> {
        let mut scratch = vec![0.0; self.n_basis()];
        let mut out = vec![0.0; self.dim()];
        self.eval_into(x, &mut scratch, &mut out)?;
        Ok(out)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a phase signal always serialises")
    }

    pub fn from_json(text: &str) -> Result<Self, DmpError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| DmpError::Parse(e.to_string()))?;
        check_format_version(&value)?;
        // from the text again (not the value): serde's errors then carry line and column
        let file: PhaseSignalFile =
            serde_json::from_str(text).map_err(|e| DmpError::Parse(e.to_string()))?;
        Self::try_from(file)
    }
}

use crate::DmpError;
use serde::{Deserialize, Serialize};

/// Most basis functions per DMP (`n_basis`): the fit's regression grows with samples times
/// basis functions.
pub const MAX_BASIS: usize = 500;

/// Gains and basis of an SS-DMP (eq. 6-16), builder-style with the defaults of Ude et al.
/// (the paper's ref. [14]): `alpha_z = 48`, `beta_z = alpha_z / 4` (critically damped),
/// `alpha_x = 2`, 50 basis functions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmpSettings {
    /// `alpha_z` of eq. 6 and 8.
    pub alpha_z: f64,
    /// `beta_z` of eq. 6 and 8.
    pub beta_z: f64,
    /// `alpha_x` of the phase system, eq. 10.
    pub alpha_x: f64,
    /// `N`, the number of RBFs per dimension (eq. 13-15), 2..=[`MAX_BASIS`].
    pub n_basis: usize,
    /// Kernel width as a multiple of the inverse squared spacing of neighbouring centres.
    pub basis_overlap: f64,
    /// Relative ridge parameter of the weight regression (`lambda = r trace(A^T A) / N`).
    pub regularization: f64,
}

impl Default for DmpSettings {
    fn default() -> Self {
        Self {
            alpha_z: 48.0,
            beta_z: 12.0,
            alpha_x: 2.0,
            n_basis: 50,
            basis_overlap: 1.0,
            regularization: 1e-10,
        }
    }
}

impl DmpSettings {
    /// Sets `alpha_z` and the critically damped `beta_z = alpha_z / 4`.
    pub fn with_alpha_z(mut self, alpha_z: f64) -> Self {
        self.alpha_z = alpha_z;
        self.beta_z = alpha_z / 4.0;
        self
    }
    pub fn with_alpha_x(mut self, alpha_x: f64) -> Self {
        self.alpha_x = alpha_x;
        self
    }
    pub fn with_basis(mut self, n_basis: usize) -> Self {
        self.n_basis = n_basis;
        self
    }
    pub fn with_regularization(mut self, regularization: f64) -> Self {
        self.regularization = regularization;
        self
    }

    /// Checks every field; called by every constructor that takes settings.
    pub fn validate(&self) -> Result<(), DmpError> {
        for (name, value) in [
            ("alpha_z", self.alpha_z),
            ("beta_z", self.beta_z),
            ("alpha_x", self.alpha_x),
            ("basis_overlap", self.basis_overlap),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DmpError::BadSetting {
                    name,
                    value,
                    why: "must be finite and > 0",
                });
            }
        }
        if !(self.regularization.is_finite() && self.regularization >= 0.0) {
            return Err(DmpError::BadSetting {
                name: "regularization",
                value: self.regularization,
                why: "must be finite and >= 0",
            });
        }
        if !(2..=MAX_BASIS).contains(&self.n_basis) {
            return Err(DmpError::BadSetting {
                name: "n_basis",
                value: self.n_basis as f64,
                why: "must be in 2..=500 basis functions",
            });
        }
        Ok(())
    }

    /// The phase `x_T = exp(-alpha_x)` reached at the end of the demonstration (`t = tau`).
    pub fn final_phase(&self) -> f64 {
        (-self.alpha_x).exp()
    }
}

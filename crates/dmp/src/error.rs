use pbd_quat::QuatError;

/// Why a demonstration, a setting, a step or a file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DmpError {
    #[error("{what}: {got} samples, at least {min} are needed")]
    TooFewSamples {
        what: &'static str,
        got: usize,
        min: usize,
    },
    #[error("time stamps must be strictly increasing: t[{index}] = {next:?} after t[{}] = {prev:?}", index - 1)]
    TimeNotIncreasing { index: usize, prev: f64, next: f64 },
    #[error("{what}[{index}] is not finite")]
    NonFinite { what: &'static str, index: usize },
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("orientation sample {index}: {source}")]
    Quaternion { index: usize, source: QuatError },
    #[error("setting `{name}` = {value:?} is invalid: {why}")]
    BadSetting {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error("step input `{name}` = {value:?} is invalid (must be finite{})", if *name == "dt" { " and >= 0" } else { "" })]
    BadStep { name: &'static str, value: f64 },
    /// A step too long for the explicit integration: `alpha_z |nu| dt / tau` must be <= 1.
    #[error(
        "step too long: alpha_z |nu| dt / tau = {ratio:.3} (must be <= 1; nu = {nu}, dt = {dt} s)"
    )]
    StepTooLong { nu: f64, dt: f64, ratio: f64 },
    /// A value of a loaded DMP beyond the plausible range (weights within 1e12, positions
    /// within 1e6).
    #[error("{what} has a value beyond {bound:e}")]
    OutOfRange { what: &'static str, bound: f64 },
    #[error(
        "file format version {found} is not supported (this library reads version {supported})"
    )]
    FormatVersion { found: u32, supported: u32 },
    #[error("malformed DMP file: {0}")]
    Parse(String),
    #[error("the regression is singular; raise `regularization` (currently {0})")]
    Singular(f64),
}

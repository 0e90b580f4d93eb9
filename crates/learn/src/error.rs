//! The typed error of the crate: every refusal says what was wrong and where.

use pbd_dmp::DmpError;
use pbd_dualarm::DualArmError;

/// Why a demonstration file, a demonstration, a setting or a skill file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// Malformed text in a demonstration file (1-based line and column).
    #[error("{source_name}:{line}:{column}: {message}")]
    Parse {
        source_name: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A file declares a format version this library does not read.
    #[error(
        "{what} format version {found} is not supported (this library reads version {supported})"
    )]
    FormatVersion {
        what: &'static str,
        found: u32,
        supported: u32,
    },
    /// A demonstration has too few samples.
    #[error("demonstration `{demo}`: {got} samples, at least {min} are needed")]
    TooFewSamples {
        demo: String,
        got: usize,
        min: usize,
    },
    /// A demonstration beyond the size bounds ([`crate::format::MAX_DEMO_SAMPLES`],
    /// [`crate::format::MAX_DEMO_DURATION_S`]).
    #[error("demonstration `{demo}`: {what}, at most {max} are supported")]
    DemoTooLarge {
        demo: String,
        what: String,
        max: String,
    },
    /// A NaN or infinite value (sample index and column within the sample).
    #[error("demonstration `{demo}`: sample {index} ({field}) is not finite")]
    NonFinite {
        demo: String,
        index: usize,
        field: String,
    },
    /// Time stamps must increase strictly.
    #[error(
        "demonstration `{demo}`: time goes backwards at sample {index}: t = {next:?} after {prev:?}"
    )]
    TimeNotIncreasing {
        demo: String,
        index: usize,
        prev: f64,
        next: f64,
    },
    /// Fewer demonstrations than the pipeline needs.
    #[error("{got} demonstrations given, at least {min} are needed")]
    TooFewDemos { got: usize, min: usize },
    /// A setting out of range.
    #[error("setting `{name}` = {value:?} is invalid: {why}")]
    BadSetting {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    /// A setting out of range, with the reason in words.
    #[error("setting `{name}`: {reason}")]
    InvalidSetting { name: &'static str, reason: String },
    /// A human model parameter out of range.
    #[error("human model: {0}")]
    BadHumanModel(String),
    /// A malformed skill file.
    #[error("malformed skill file: {0}")]
    Skill(String),
    /// A malformed ground-truth file (`truth.json` of a generated demo set).
    #[error("truth file {path}: {message}")]
    Truth { path: String, message: String },
    /// An error in one demonstration (its name, then what was wrong in it).
    #[error("demonstration `{demo}`: {error}")]
    InDemo {
        demo: String,
        error: Box<LearnError>,
    },
    /// An error in a named file (the file's path, then what was wrong in it).
    #[error("{path}: {error}")]
    InFile {
        path: String,
        error: Box<LearnError>,
    },
    /// The initial-configuration search found no configuration reaching the task start.
    #[error("initial configuration: {0}")]
    Configuration(String),
    #[error(transparent)]
    Dmp(#[from] DmpError),
    #[error(transparent)]
    DualArm(#[from] DualArmError),
}

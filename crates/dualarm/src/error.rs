//! The typed error of the crate: every refusal names the element (link, joint, frame or
//! argument) it is about.

/// Why a robot description or an argument was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DualArmError {
    /// The URDF text could not be parsed at all (XML or schema error).
    #[error("URDF parse error: {0}")]
    Parse(String),
    /// A `<joint type="...">` that URDF does not define.
    #[error("joint '{joint}' has unknown type '{kind}'")]
    UnknownJointType { joint: String, kind: String },
    /// A URDF joint type this library does not model (floating, planar, spherical).
    #[error("joint '{joint}' has unsupported type '{kind}' (revolute, continuous, prismatic and fixed are supported)")]
    UnsupportedJointType { joint: String, kind: String },
    /// A joint names a parent or child link that the URDF does not declare.
    #[error("joint '{joint}' refers to missing link '{link}'")]
    MissingLink { joint: String, link: String },
    /// Two links or two joints share a name.
    #[error("duplicate {element} name '{name}'")]
    DuplicateName { element: &'static str, name: String },
    /// A link is the child of more than one joint (the kinematic graph is not a tree).
    #[error("link '{link}' is the child of more than one joint ('{first}' and '{second}')")]
    MultipleParents {
        link: String,
        first: String,
        second: String,
    },
    /// The joints form a closed loop through this link.
    #[error("kinematic loop through link '{link}'")]
    Loop { link: String },
    /// The URDF has no root link or more than one.
    #[error("the URDF must have exactly one root link, found {found:?}")]
    Root { found: Vec<String> },
    /// A joint moves a body without mass (its link and the links fixed to it).
    #[error("link '{link}' is moved by joint '{joint}' but has no mass (neither it nor the links fixed to it)")]
    MissingInertial { link: String, joint: String },
    /// Mass not positive (moving link) or negative (any link).
    #[error("link '{link}' has non-positive mass {mass:?}")]
    NonPositiveMass { link: String, mass: f64 },
    /// A moving body's rotational inertia (its link and the links fixed to it) has a negative
    /// principal moment beyond rounding.
    #[error("link '{link}' (with the links fixed to it): inertia is not positive semi-definite (principal moments {moments:?})")]
    InertiaNotPositiveDefinite { link: String, moments: [f64; 3] },
    /// The principal moments violate the triangle inequality `I1 + I2 >= I3`.
    #[error("link '{link}' (with the links fixed to it): principal moments {moments:?} violate the triangle inequality")]
    InertiaTriangleInequality { link: String, moments: [f64; 3] },
    /// A joint axis is zero or not finite.
    #[error("joint '{joint}' has an invalid axis {axis:?}")]
    BadAxis { joint: String, axis: [f64; 3] },
    /// Joint limits are inconsistent (lower > upper, negative effort or velocity).
    #[error("joint '{joint}' has invalid limits: {reason}")]
    BadLimits { joint: String, reason: String },
    /// A number in the description is NaN, infinite or beyond its bound
    /// ([`crate::URDF_ORIGIN_MAX`], [`crate::URDF_MASS_MAX`]).
    #[error("{element} '{name}' has a non-finite or out-of-range {field} (origins within 1e3 m and rad, masses and inertias within 1e5)")]
    NonFiniteElement {
        element: &'static str,
        name: String,
        field: &'static str,
    },
    /// A frame (link) name that the model does not contain.
    #[error("frame '{0}' not found in the model")]
    FrameNotFound(String),
    /// The two TCP frames are the same link or one lies on the other's chain.
    #[error("invalid arm frames: {0}")]
    BadArms(String),
    /// An argument has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    WrongLength {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// An argument contains NaN or infinity.
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    /// An argument is out of its admissible range.
    #[error("invalid argument {what}: {reason}")]
    InvalidArgument { what: &'static str, reason: String },
    /// A matrix that must be symmetric positive definite is not (at run time).
    #[error("{0} is not positive definite")]
    NotPositiveDefinite(&'static str),
    /// A quaternion argument was refused by `pbd-quat`.
    #[error("quaternion: {0}")]
    Quat(#[from] pbd_quat::QuatError),
}

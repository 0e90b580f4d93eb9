"""Unit quaternions ``(w, x, y, z)`` (pbd-quat) as ``(4,)`` arrays, or batches of them.

Every function but `to_axis_angle` and `make_continuous` also takes batches: a quaternion is
``(4,)`` or ``(N, 4)``, a vector ``(3,)`` or ``(N, 3)``, a rotation matrix ``(3, 3)`` or
``(N, 3, 3)``; a single value goes with every row of a batch, two batches must have the same
``N``, and the result has the batch's leading ``N`` (shapes below are those of one value)."""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["NORM_TOLERANCE", "normalize", "mul", "conj", "log", "exp", "rotation_error", "angular_velocity", "powf", "slerp", "rotate", "from_axis_angle", "to_axis_angle", "to_rotation_matrix", "from_rotation_matrix", "make_continuous"]

_Array = NDArray[np.float64]

#: largest deviation of |q| from 1 the functions accept
NORM_TOLERANCE: float

def angular_velocity(q0: ArrayLike, q1: ArrayLike, dt: float) -> _Array:
    """World-frame angular velocity (3,) [rad/s] that turns `q0` into `q1` in `dt` seconds."""
def conj(a: ArrayLike) -> _Array:
    """Conjugate (4,) (the inverse of a unit quaternion)."""
def exp(r: ArrayLike) -> _Array:
    """Eq. 12: the quaternion (4,) of the half-angle vector `r` (3,), inverse of `log`."""
def from_axis_angle(axis: ArrayLike, angle: float) -> _Array:
    """The rotation by `angle` [rad] about the unit `axis` (3,) as a quaternion (4,)."""
def from_rotation_matrix(m: ArrayLike) -> _Array:
    """The quaternion (4,) of a rotation matrix (3, 3)."""
def log(a: ArrayLike) -> _Array:
    """Eq. 11: the half-angle vector (3,) of a unit quaternion."""
def make_continuous(qs: ArrayLike) -> _Array:
    """`(K, 4)` samples flipped onto the hemisphere of their predecessors."""
def mul(a: ArrayLike, b: ArrayLike) -> _Array:
    """Hamilton product `a b` (4,)."""
def normalize(a: ArrayLike) -> _Array:
    """`a / |a|` (4,)."""
def powf(a: ArrayLike, t: float) -> _Array:
    """`a^t = exp(t log a)` (4,)."""
def rotate(a: ArrayLike, v: ArrayLike) -> _Array:
    """The vector `v` (3,) rotated by `a`."""
def rotation_error(a: ArrayLike, b: ArrayLike) -> _Array:
    """`2 log(a * conj(b))` (3,) [rad] on the shortest path."""
def slerp(a: ArrayLike, b: ArrayLike, t: float) -> _Array:
    """Spherical interpolation (4,) from `a` (t = 0) to `b` (t = 1), shortest path."""
def to_axis_angle(a: ArrayLike) -> tuple[_Array, float]:
    """`(unit axis (3,), angle in [0, pi] rad)`."""
def to_rotation_matrix(a: ArrayLike) -> _Array:
    """The rotation matrix (3, 3) of `a`."""

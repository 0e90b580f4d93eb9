"""Unit quaternions ``(w, x, y, z)`` (Hamilton product), the one set of quaternion helpers of the
plant, the scene and the simulated operator: plain numpy, no unit-norm check (the operator
works on measured, slightly non-unit orientations; ``pbd.quat`` is the checked library)."""

from __future__ import annotations

import math

import numpy as np


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product (broadcasts over leading axes)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion)."""
    q = np.array(q, float)
    q[..., 1:] *= -1.0
    return q


def from_axis_angle(axis, angle: float) -> np.ndarray:
    """The rotation by ``angle`` [rad] about ``axis`` (normalised here)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * a])


def rotation_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``2 log(a conj(b))`` on the shortest path, as an axis-angle vector [rad] (world frame when
    ``a`` and ``b`` are world orientations): the rotation that takes ``b`` to ``a``."""
    aw, ax, ay, az = np.asarray(a, float).tolist()
    bw, bx, by, bz = np.asarray(b, float).tolist()
    bx, by, bz = -bx, -by, -bz  # conj(b)
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-12:
        return np.array([2.0 * x, 2.0 * y, 2.0 * z])
    ang = 2.0 * math.atan2(n, w)
    return np.array([x, y, z]) * (ang / n)

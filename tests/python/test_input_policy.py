"""One input policy across ``pbd.*`` (issue: safety under bad input, defect 5): every array
argument is converted with ``numpy.asarray(x, float64)`` -- lists, integer and float32 arrays
give the same answer as float64 arrays -- and a NaN or infinity in any array argument raises
``ValueError`` naming that argument, never a NaN result."""

import numpy as np
import pytest

import pbd
from pbd import dmp, dualarm, learn, quat

I = [1.0, 0.0, 0.0, 0.0]
X = [0.0, 1.0, 0.0, 0.0]
Q0 = np.zeros(15)


def _model():
    if not hasattr(_model, "m"):
        _model.m = dualarm.Model.from_urdf_str(_urdf())
    return _model.m


def _urdf():
    import pathlib
    return (pathlib.Path(__file__).resolve().parents[2] / "models" / "bimanual_lwr4.urdf").read_text()


def _path(k=6):
    t = np.arange(k, dtype=float)
    return ([[0.1 * i, 0.0, 0.0] for i in t], [I] * k, [[0.0, 0.1 * i, 0.2] for i in t], [I] * k)


# (name, callable taking the array arguments, the array arguments as float64-exact lists)
CASES = [
    ("quat.mul", quat.mul, [I, X]),
    ("quat.conj", quat.conj, [X]),
    ("quat.log", quat.log, [X]),
    ("quat.exp", quat.exp, [[0.0, 0.0, 1.0]]),
    ("quat.rotate", quat.rotate, [X, [1.0, 2.0, 3.0]]),
    ("quat.rotation_error", quat.rotation_error, [I, X]),
    ("quat.slerp", lambda a, b: quat.slerp(a, b, 0.5), [I, X]),
    ("quat.to_rotation_matrix", quat.to_rotation_matrix, [X]),
    ("quat.from_axis_angle", lambda a: quat.from_axis_angle(a, 1.0), [[0.0, 0.0, 1.0]]),
    ("quat.from_rotation_matrix", quat.from_rotation_matrix, [np.eye(3).tolist()]),
    ("quat.normalize", quat.normalize, [[2.0, 0.0, 0.0, 0.0]]),
    ("quat.angular_velocity", lambda a, b: quat.angular_velocity(a, b, 0.5), [I, X]),
    ("quat.make_continuous", quat.make_continuous, [[I, [-1.0, 0.0, 0.0, 0.0]]]),
    ("dualarm.absolute_relative", dualarm.absolute_relative, [[0.0, 0.0, 0.0], I, [1.0, 0.0, 0.0], X]),
    ("dualarm.arms_from_absolute_relative", dualarm.arms_from_absolute_relative, [[0.0, 0.0, 1.0], I, [1.0, 0.0, 0.0], X]),
    ("dualarm.force_map", dualarm.force_map, [[0.0, 0.0, 0.0], I, [1.0, 0.0, 0.0], I, [1.0] * 12]),
    ("dualarm.force_map_inverse", dualarm.force_map_inverse, [[0.0, 0.0, 0.0], I, [1.0, 0.0, 0.0], I, [1.0] * 12]),
    ("dualarm.task_velocity", dualarm.task_velocity, [[0.0, 0.0, 0.0], I, [1.0, 0.0, 0.0], I, [1.0] * 12]),
    ("dualarm.adapt_stiffness", lambda s: dualarm.adapt_stiffness(1000.0, s, 100.0), [[100.0, 200.0, 950.0]]),
    ("dualarm.damped_pseudo_inverse", lambda h, j: dualarm.damped_pseudo_inverse(h, j, 0.01),
     [(2 * np.eye(3)).tolist(), [[1.0, 0.0, 0.0]]]),
    ("Model.crba", lambda q: _model().crba(q), [Q0.tolist()]),
    ("Model.rnea", lambda q, v, a: _model().rnea(q, v, a), [Q0.tolist(), Q0.tolist(), Q0.tolist()]),
    ("Model.gravity_torques", lambda q: _model().gravity_torques(q), [Q0.tolist()]),
    ("Model.tcp_poses", lambda q: _model().tcp_poses(q), [Q0.tolist()]),
    ("learn.w_a_schedule", learn.w_a_schedule, [[0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 10.0, 10.0, 10.0]]),
    ("learn.tangents", lambda pa, qa, pr, qr: learn.tangents((pa, qa, pr, qr)), list(_path())),
    ("dmp.CartesianDmp.fit", lambda t, p, o: dmp.CartesianDmp.fit(t, p, o, n_basis=5).tau,
     [[0.0, 1.0, 2.0, 3.0], [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0], [3.0, 1.0, 0.0]], [I, I, X, X]]),
    ("dmp.PhaseSignal.fit", lambda x, v: dmp.PhaseSignal.fit(x, v, n_basis=5).eval(0.5),
     [[1.0, 0.5, 0.25, 0.125], [1.0, 2.0, 3.0, 4.0]]),
]


def _same(a, b):
    if isinstance(a, dict):
        return all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return all(_same(x, y) for x, y in zip(a, b))
    return np.allclose(np.asarray(a, float), np.asarray(b, float), atol=1e-6)


def _integral(v):
    return np.all(np.asarray(v, float) == np.round(np.asarray(v, float)))


@pytest.mark.parametrize("name,fn,args", CASES, ids=[c[0] for c in CASES])
def test_lists_ints_and_float32_are_accepted_like_float64(name, fn, args):
    ref = fn(*[np.asarray(a, np.float64) for a in args])
    assert _same(ref, fn(*args)), f"{name}: lists"
    assert _same(ref, fn(*[np.asarray(a, np.float32) for a in args])), f"{name}: float32"
    if all(_integral(a) for a in args):
        assert _same(ref, fn(*[np.asarray(a, np.int64) for a in args])), f"{name}: int64"


@pytest.mark.parametrize("name,fn,args", CASES, ids=[c[0] for c in CASES])
def test_a_non_finite_value_in_any_array_argument_is_refused(name, fn, args):
    for i in range(len(args)):
        for bad in (np.nan, np.inf):
            a = [np.array(x, np.float64) for x in args]
            a[i].flat[0] = bad
            with pytest.raises(ValueError, match="not finite|non-finite"):
                fn(*a)

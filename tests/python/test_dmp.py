"""pbd.dmp from Python: fit from numpy arrays, step, reverse, speed profiles, save/load."""

import copy
import pickle

import numpy as np
import pytest

from pbd import dmp, quat


def demo(rate=1000.0, duration=2.0):
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    u = t / duration
    s = u**3 * (10 - 15 * u + 6 * u * u)
    p = np.stack([0.4 + 0.3 * s, -0.2 + 0.4 * s, 0.9 + 0.08 * np.sin(np.pi * s)], axis=1)
    q = np.array([quat.from_axis_angle(np.array([0.2, 0.3, 1.0]), np.pi / 2 * si) for si in s])
    return t, p, q


def orientation_error_deg(q, ref):
    return np.degrees([np.linalg.norm(quat.rotation_error(a, b)) for a, b in zip(q, ref)])


def test_fit_and_rollout_reproduce_the_demo():
    t, p, q = demo()
    d = dmp.CartesianDmp.fit(t, p, q, n_basis=50)
    phases, pos, ori = d.rollout(0.001, np.ones(len(t) - 1))
    assert pos.shape == (len(t), 3) and ori.shape == (len(t), 4)
    assert np.sqrt(np.mean(np.sum((pos - p) ** 2, axis=1))) <= 0.5e-3
    assert np.sqrt(np.mean(orientation_error_deg(ori, q) ** 2)) <= 0.2
    assert phases[0] == 1.0 and abs(phases[-1] - d.final_phase) < 1e-12


def test_step_forward_stop_and_back():
    t, p, q = demo()
    d = dmp.CartesianDmp.fit(t, p, q)
    while d.phase > 0.5:
        d.step(0.001, 1.0)
    held = d.position.copy()
    for _ in range(100):
        d.step(0.001, 0.0)
    np.testing.assert_array_equal(d.position, held)
    before = d.position.copy()
    d.step(0.001, -1.0)
    assert d.direction == "reverse"
    assert np.linalg.norm(d.position - before) < 0.6e-3
    for _ in range(4000):
        d.step(0.001, -1.0)
    assert np.linalg.norm(d.position - p[0]) <= 1e-3


def test_bimanual_pair_on_one_phase():
    t, p, q = demo(rate=200.0)
    d = dmp.BimanualDmp.fit(t, p, q, p - p[0], q)
    assert d.step(0.005, 1.0) < 1.0
    pa, qa, pr, qr = d.pose()
    assert pa.shape == (3,) and qr.shape == (4,)
    phases, *arrays = d.rollout(0.005, np.ones(len(t) - 1))
    np.testing.assert_allclose(arrays[0][-1], p[-1], atol=2e-3)
    np.testing.assert_allclose(arrays[2][-1], p[-1] - p[0], atol=2e-3)
    assert d.weights().shape == (12, 50)


def test_speed_profile_learning():
    x = np.exp(-2.0 * np.linspace(0, 1, 300))
    nu = 1.6 - 1.1 * np.exp(-(((x - 0.4) / 0.08) ** 2))
    signal = dmp.PhaseSignal.fit(x, nu, n_basis=30)
    fitted = signal.eval_many(x)[:, 0]
    assert np.sqrt(np.mean((fitted - nu) ** 2)) <= 0.02 * np.ptp(nu)
    again = dmp.PhaseSignal.from_json(signal.to_json())
    np.testing.assert_array_equal(again.eval_many(x), signal.eval_many(x))


def test_save_and_load(tmp_path):
    t, p, q = demo(rate=100.0)
    d = dmp.CartesianDmp.fit(t, p, q, n_basis=20)
    path = str(tmp_path / "dmp.json")
    d.save(path)
    e = dmp.CartesianDmp.load(path)
    np.testing.assert_array_equal(e.weights(), d.weights())
    np.testing.assert_array_equal(e.weights(reverse=True), d.weights(reverse=True))
    with pytest.raises(ValueError, match="format version 7"):
        dmp.CartesianDmp.from_json(d.to_json().replace('"format_version": 1', '"format_version": 7'))
    with pytest.raises(ValueError, match="No such file"):
        dmp.CartesianDmp.load(str(tmp_path / "missing.json"))


def test_pickle_copy_and_repr():
    t, p, q = demo(rate=200.0)
    for d in (dmp.CartesianDmp.fit(t, p, q, n_basis=20), dmp.BimanualDmp.fit(t, p, q, p - p[0], q, n_basis=20),
              dmp.VectorDmp.fit(t, p, n_basis=20)):
        name = type(d).__name__
        assert repr(d) == f"{name}(tau={d.tau:.3f} s, n_basis=20, phase=1.0000, direction='forward')"
        for _ in range(50):
            d.step(0.005, 1.0)
        d.step(0.005, -1.0)
        # a copy keeps the state, and stepping it leaves the original alone
        where = {"CartesianDmp": lambda x: x.position, "BimanualDmp": lambda x: x.pose()[0],
                 "VectorDmp": lambda x: x.values}[name]
        for c in (copy.copy(d), copy.deepcopy(d)):
            assert (c.phase, c.direction) == (d.phase, "reverse") and c.phase < 1.0
            np.testing.assert_array_equal(where(c), where(d))
            c.step(0.005, 1.0)
            assert c.phase < d.phase
        # pickling keeps the model (its file format); the copy starts at phase 1
        u = pickle.loads(pickle.dumps(d))
        assert type(u) is type(d) and u.to_json() == d.to_json() and u.phase == 1.0
        np.testing.assert_array_equal(u.rollout(0.005, np.ones(40))[1], d.rollout(0.005, np.ones(40))[1])
    s = dmp.PhaseSignal.fit(np.linspace(1.0, 0.1, 50), np.c_[np.linspace(0, 1, 50), np.ones(50)], n_basis=12)
    assert repr(s) == "PhaseSignal(dim=2, n_basis=12)"
    for c in (copy.copy(s), copy.deepcopy(s), pickle.loads(pickle.dumps(s))):
        assert c.to_json() == s.to_json()
        np.testing.assert_array_equal(c.eval(0.3), s.eval(0.3))


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda t, p, q: (t[:1], p[:1], q[:1]), "at least 3"),
        (lambda t, p, q: (t[:0], p[:0], q[:0]), "at least 3"),
        (lambda t, p, q: (np.r_[t[:5], t[4], t[6:]], p, q), "strictly increasing"),
        (lambda t, p, q: (t, np.where(np.arange(len(p))[:, None] == 3, np.nan, p), q), "positions?\\[3\\]"),
        (lambda t, p, q: (t, p[:-1], q[:-1]), "expected"),
        (lambda t, p, q: (t, p, q * 1.01), "not unit"),
        (lambda t, p, q: (t, p, q * 0.0), "zero norm"),
        (lambda t, p, q: (t, p[:, :2], q), "shape \\(K, 3\\)"),
    ],
)
def test_bad_demos_raise_value_error(mutate, message):
    t, p, q = demo(rate=50.0)
    with pytest.raises(ValueError, match=message):
        dmp.CartesianDmp.fit(*mutate(t, p, q))


def test_bad_steps_raise_value_error():
    t, p, q = demo(rate=50.0)
    d = dmp.CartesianDmp.fit(t, p, q)
    with pytest.raises(ValueError, match="dt"):
        d.step(-0.001, 1.0)
    with pytest.raises(ValueError, match="nu"):
        d.step(0.001, float("nan"))

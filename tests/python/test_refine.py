"""pbd.learn's refinement functions (paper section III) against closed forms."""

import numpy as np
import pytest

from pbd import learn, quat


def path(n=50, angle=0.0):
    s = np.linspace(0.0, 1.0, n)
    p_a = np.stack([0.5 + 0.1 * s, 0.0 * s, 0.9 + 0.0 * s], axis=1)
    q_a = np.array([quat.from_axis_angle(np.array([0, 0, 1.0]), angle * v) for v in s])
    p_r = np.stack([0.0 * s, 0.3 - 0.05 * s, 0.0 * s], axis=1)
    q_r = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return p_a, q_a, p_r, q_r


def test_blend_is_eq_19_20():
    nominal = path()
    measured = list(path(angle=0.4))
    measured[0] = measured[0] + np.array([0.0, 0.01, 0.0])  # both hands 1 cm along y
    for zeta in (0.0, 0.8, 1.0):
        b = learn.blend(nominal, tuple(measured), zeta)
        assert np.allclose(b["p_a"], nominal[0] + zeta * (measured[0] - nominal[0]), atol=1e-12)
        # each arm turned zeta of the way: the absolute orientation too (same turn on both)
        for k in (0, 25, 49):
            err = quat.rotation_error(b["q_a"][k], nominal[1][k])
            full = quat.rotation_error(measured[1][k], nominal[1][k])
            assert np.allclose(err, zeta * full, atol=1e-9)
    with pytest.raises(ValueError, match="zeta"):
        learn.blend(nominal, tuple(measured), 1.5)


def test_blend_with_its_own_relative_weight_moves_arm_2_only():
    nominal = path()
    measured = list(path())
    measured[2] = measured[2] + np.array([0.0, 0.02, 0.0])  # the hands 2 cm further apart
    arms = learn.blend(nominal, tuple(measured), 0.5)
    b = learn.blend(nominal, tuple(measured), 0.5, zeta_relative=1.0)
    # the relative task as measured, arm 1 where the arms' blend put it
    assert np.allclose(b["p_r"], measured[2], atol=1e-12)
    assert np.allclose(b["p1"], arms["p1"], atol=1e-12)
    assert not np.allclose(b["p2"], arms["p2"], atol=1e-3)
    with pytest.raises(ValueError, match="zeta_relative"):
        learn.blend(nominal, tuple(measured), 0.5, zeta_relative=-0.1)


def test_tangents_follow_the_path_and_bridge_a_pause():
    p_a, q_a, p_r, q_r = path()
    p_a[20:30] = p_a[20]  # a pause of both coordinates
    p_r[20:30] = p_r[20]
    t = learn.tangents((p_a, q_a, p_r, q_r), 0.005)
    assert t.shape == (50, 12)
    expected = np.array([0.1, 0, 0, 0, -0.05, 0]) / np.hypot(0.1, 0.05)
    assert np.allclose(t[5, :6], expected, atol=1e-9)
    assert np.allclose(t[25, :6], expected, atol=1e-9)  # inside the pause: the chord ahead
    assert np.allclose(t[:, 6:], 0.0)  # no rotation


def test_stiffness_estimator_recovers_a_spring():
    est = learn.StiffnessEstimator(alpha_s=0.95, window=40, contact_force=2.0)
    k = np.array([2000.0, 0.0, 20000.0])
    x0 = np.array([0.5, 0.0, 0.9])
    n = 300
    s = np.clip(np.arange(n) - 50, 0, None) * 2e-5
    p = x0 + np.stack([s, 0.005 * np.sin(np.arange(n) * 0.05), 0.5 * s], axis=1)
    f = np.clip(p - x0, 0, None) * k
    f[:50] = 0.0
    sigma = est.run(p, f)
    assert sigma[-1] == pytest.approx([2000.0, 0.0, 20000.0], rel=0.05, abs=50.0)
    assert np.all(sigma[:50] == 0.0)  # no contact, no stiffness
    assert est.contact_onset is not None
    with pytest.raises(ValueError, match="window"):
        learn.StiffnessEstimator(window=0)
    with pytest.raises(ValueError):
        est.update(np.array([np.nan, 0, 0]), np.zeros(3))


def test_w_a_schedule_rises_smoothly_before_the_absolute_contact():
    t = np.arange(0.0, 10.0, 0.01)
    f = np.where(t >= 6.999, 8.0, 0.0)
    f[(t > 1.98) & (t < 2.02)] = 20.0  # a short inertial spike is no contact (median over 0.3 s)
    w = learn.w_a_schedule(t, f)
    # defaults: 0.05 until 7 - 0.5 - 2 = 4.5 s, a quintic to 1 at 6.5 s
    u = np.clip((t - 4.5) / 2.0, 0.0, 1.0)
    assert np.allclose(w, 0.05 + 0.95 * u**3 * (10 - 15 * u + 6 * u**2), atol=1e-12)
    assert learn.w_a_schedule(t, np.zeros_like(t)) is None  # no absolute contact: W_a = I
    with pytest.raises(ValueError, match="low"):
        learn.w_a_schedule(t, f, low=2.0)
    with pytest.raises(ValueError, match="f_a"):
        learn.w_a_schedule(t, f[:10])

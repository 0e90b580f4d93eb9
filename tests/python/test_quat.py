"""pbd.quat against closed forms and MuJoCo's quaternion routines (an independent oracle)."""

import mujoco
import numpy as np
import pytest

from pbd import quat


def random_quats(n, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_product_rotation_and_matrix_match_mujoco():
    for a, b in zip(random_quats(50, 1), random_quats(50, 2)):
        expected = np.zeros(4)
        mujoco.mju_mulQuat(expected, a, b)
        np.testing.assert_allclose(quat.mul(a, b), expected, atol=1e-12)
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, a)
        np.testing.assert_allclose(quat.to_rotation_matrix(a), m.reshape(3, 3), atol=1e-12)
        v = np.array([0.3, -1.0, 2.0])
        rotated = np.zeros(3)
        mujoco.mju_rotVecQuat(rotated, v, a)
        np.testing.assert_allclose(quat.rotate(a, v), rotated, atol=1e-12)
        back = quat.from_rotation_matrix(m.reshape(3, 3))
        assert abs(abs(np.dot(back, a)) - 1.0) < 1e-12


def test_log_is_the_half_angle_vector_and_exp_inverts_it():
    q = quat.from_axis_angle(np.array([0.0, 0.0, 2.0]), np.pi / 2)
    np.testing.assert_allclose(quat.log(q), [0, 0, np.pi / 4], atol=1e-15)
    for q in random_quats(20, 3):
        np.testing.assert_allclose(quat.exp(quat.log(q)), q, atol=1e-12)


def test_rotation_error_and_angular_velocity_match_mujoco_subquat():
    for a, b in zip(random_quats(30, 4), random_quats(30, 5)):
        # mju_subQuat gives the body-frame vector of conj(b) * a; ours is world-frame.
        body = np.zeros(3)
        mujoco.mju_subQuat(body, a, b)
        world = quat.rotate(b, body)
        np.testing.assert_allclose(quat.rotation_error(a, b), world, atol=1e-9)
        np.testing.assert_allclose(quat.angular_velocity(b, a, 0.5), 2 * world, atol=1e-9)


def test_slerp_power_and_continuity():
    a, b = random_quats(2, 6)
    np.testing.assert_allclose(quat.slerp(a, b, 0.0), a, atol=1e-12)
    h = quat.powf(a, 0.5)
    np.testing.assert_allclose(quat.mul(h, h), a, atol=1e-12)
    seq = random_quats(1, 7).repeat(6, axis=0) * np.array([[1], [-1], [1], [-1], [1], [-1]])
    cont = quat.make_continuous(seq)
    assert np.all(np.sum(cont[1:] * cont[:-1], axis=1) > 0)


def test_bad_quaternions_raise_value_error_with_the_reason():
    with pytest.raises(ValueError, match="not unit"):
        quat.log(np.array([2.0, 0, 0, 0]))
    with pytest.raises(ValueError, match="zero norm"):
        quat.normalize(np.zeros(4))
    with pytest.raises(ValueError, match=r"shape \(4,\) or \(N, 4\), got \[3\]"):
        quat.conj(np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        quat.conj(np.array([np.nan, 0, 0, 1.0]))
    assert quat.NORM_TOLERANCE == 1e-6
    np.testing.assert_allclose(quat.normalize(np.array([2.0, 0, 0, 0])), [1, 0, 0, 0])


def test_batches_match_the_single_calls():
    a, b = random_quats(7, 8), random_quats(7, 9)
    v = np.random.default_rng(10).normal(size=(7, 3))
    one = lambda f, *args: np.array([f(*row) for row in zip(*args)])  # noqa: E731
    for f, args in [(quat.mul, (a, b)), (quat.rotation_error, (a, b)), (quat.rotate, (a, v)),
                    (lambda x, y: quat.slerp(x, y, 0.3), (a, b)), (lambda x, y: quat.angular_velocity(x, y, 0.1), (a, b)),
                    (quat.conj, (a,)), (quat.log, (a,)), (quat.exp, (v,)), (lambda x: quat.powf(x, 0.4), (a,)),
                    (quat.normalize, (3.0 * a,)), (quat.to_rotation_matrix, (a,)),
                    (lambda x: quat.from_axis_angle(x, 0.7), (v,))]:
        batch = f(*args)
        assert batch.shape[0] == 7
        np.testing.assert_array_equal(batch, one(f, *args))
    # one value goes with every row (broadcasting), the other way round too
    np.testing.assert_array_equal(quat.mul(a[2], b), one(quat.mul, [a[2]] * 7, b))
    np.testing.assert_array_equal(quat.rotate(a, v[0]), one(quat.rotate, a, [v[0]] * 7))
    m = quat.to_rotation_matrix(a)
    assert m.shape == (7, 3, 3)
    back = quat.from_rotation_matrix(m)
    np.testing.assert_allclose(np.abs(np.sum(back * a, axis=1)), 1.0, atol=1e-12)
    # lists and float32 as everywhere; an empty batch is an empty result
    np.testing.assert_allclose(quat.conj(a.astype(np.float32).tolist()), quat.conj(a.astype(np.float32)))
    assert quat.conj(np.zeros((0, 4))).shape == (0, 4)
    # errors name the row
    bad = a.copy()
    bad[4] *= 2.0
    with pytest.raises(ValueError, match=r"a\[4\]: .*not unit"):
        quat.mul(bad, b)
    with pytest.raises(ValueError, match="same length"):
        quat.mul(a, b[:5])
    with pytest.raises(ValueError, match=r"shape \(3, 3\) or \(N, 3, 3\)"):
        quat.from_rotation_matrix(np.eye(4))

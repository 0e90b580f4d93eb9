"""pbd.dualarm bindings: Rust names, cooperative maps, control law, bad input -> ValueError."""

import pathlib

import numpy as np
import pytest

from pbd import dualarm, quat

ROOT = pathlib.Path(__file__).resolve().parents[2]
LWR = str(ROOT / "models/bimanual_lwr4.urdf")


@pytest.fixture(scope="module")
def model():
    return dualarm.Model.from_urdf_file(LWR, "left_tcp", "right_tcp")


def home(model):
    q = np.zeros(model.nv)
    arm = [0.4, 0.7, 0.2, -1.4, 0.3, 0.9, 0.1]
    for k, v in enumerate(arm):
        q[model.joint_index(f"left_joint_{k + 1}")] = v
        q[model.joint_index(f"right_joint_{k + 1}")] = (-1) ** (k + 1) * v
    return q


def test_model_facts(model):
    assert model.nv == 15
    assert model.joint_names[0] == "torso_joint"
    assert model.shared_dofs == [model.joint_index("torso_joint")]
    assert model.frame_names[model.tcp_frames[0]] == "left_tcp"
    assert model.effort_limits[model.joint_index("left_joint_6")] == pytest.approx(38.0)
    assert model.upper_limits[model.joint_index("left_joint_2")] == pytest.approx(np.deg2rad(120))


def test_dynamics_consistency(model):
    rng = np.random.default_rng(1)
    q = home(model)
    qd = rng.normal(size=model.nv)
    qdd = rng.normal(size=model.nv)
    h = model.crba(q)
    assert np.allclose(h, h.T) and np.all(np.linalg.eigvalsh(h) > 0)
    tau = model.rnea(q, qd, qdd)
    assert np.allclose(tau, h @ qdd + model.bias_forces(q, qd), atol=1e-10)
    assert np.allclose(model.gravity_torques(q), model.rnea(q, np.zeros(15), np.zeros(15)), atol=1e-12)


def test_absolute_relative_roundtrip_and_force_duality():
    rng = np.random.default_rng(2)
    for _ in range(50):
        p1, p2 = rng.normal(size=3), rng.normal(size=3)
        q1 = quat.normalize(rng.normal(size=4))
        q2 = quat.normalize(rng.normal(size=4))
        p_a, q_a, p_r, q_r = dualarm.absolute_relative(p1, q1, p2, q2)
        assert np.allclose(p_a, (p1 + p2) / 2)
        assert np.allclose(quat.rotate(q_a, p_r), p2 - p1)
        b1, c1, b2, c2 = dualarm.arms_from_absolute_relative(p_a, q_a, p_r, q_r)
        assert np.allclose(b1, p1) and np.allclose(b2, p2)
        assert np.allclose(quat.rotation_error(c1, q1), 0, atol=1e-12)
        assert np.allclose(quat.rotation_error(c2, q2), 0, atol=1e-12)
        f = rng.normal(size=12)
        t = rng.normal(size=12)
        fe = dualarm.force_map(p1, q1, p2, q2, f)
        ve = dualarm.task_velocity(p1, q1, p2, q2, t)
        assert fe @ ve == pytest.approx(f @ t, rel=1e-12, abs=1e-12)
        assert np.allclose(dualarm.force_map_inverse(p1, q1, p2, q2, fe), f)
        assert np.allclose(fe[:3], f[:3] + f[6:9])


def test_cooperative_jacobians_finite_differences(model):
    q = home(model)
    j_a, j_r = model.cooperative_jacobians(q)
    h = 1e-6
    for j in (0, 3, 9):
        dq = np.zeros(15)
        dq[j] = h
        (p1, q1), (p2, q2) = model.tcp_poses(q + dq)
        plus = dualarm.absolute_relative(p1, q1, p2, q2)
        (p1, q1), (p2, q2) = model.tcp_poses(q - dq)
        minus = dualarm.absolute_relative(p1, q1, p2, q2)
        fd_pa = (plus[0] - minus[0]) / (2 * h)
        fd_wa = quat.rotation_error(plus[1], minus[1]) / (2 * h)
        fd_pr = (plus[2] - minus[2]) / (2 * h)
        fd_wr = quat.rotation_error(plus[3], minus[3]) / (2 * h)
        assert np.allclose(j_a[:, j], np.concatenate([fd_pa, fd_wa]), atol=1e-6)
        assert np.allclose(j_r[:, j], np.concatenate([fd_pr, fd_wr]), atol=1e-6)


def control_args(model, q):
    st = model.cooperative_state(q, np.zeros(model.nv))
    k = np.diag([1000.0] * 3 + [300.0] * 3 + [1000.0] * 3 + [300.0] * 3)
    return dict(
        q=q,
        qd=np.zeros(model.nv),
        reference=st["pose"],
        reference_velocity=np.zeros(12),
        reference_acceleration=np.zeros(12),
        k=k,
        d=2 * np.sqrt(k),
        k_f=np.eye(12),
        w_a=np.ones(6),
        lam=1e-6,
        k_n=np.full(model.nv, 10.0),
        f_desired=np.zeros(12),
        f_measured=np.zeros(12),
        qd0=np.zeros(model.nv),
    )


def test_control_law_at_rest_is_gravity_compensation(model):
    q = home(model)
    out = model.control_law(**control_args(model, q))
    assert out["n_saturated"] == 0 and not any(out["saturated"])
    assert np.allclose(out["tau"], model.gravity_torques(q), atol=1e-9)
    assert np.allclose(out["error"], 0, atol=1e-12)


def test_control_law_saturation_is_reported(model):
    q = home(model)
    args = control_args(model, q)
    p_a, q_a, p_r, q_r = args["reference"]
    args["reference"] = (p_a + np.array([3.0, 0, 0]), q_a, p_r, q_r)
    out = model.control_law(**args)
    assert out["n_saturated"] > 0 and out["max_effort_ratio"] > 1
    assert np.all(np.abs(out["tau"]) <= model.effort_limits + 1e-12)
    assert np.any(np.abs(out["tau_raw"]) > model.effort_limits)


def test_stiffness_rule_and_helpers(model):
    assert np.allclose(dualarm.adapt_stiffness(1000.0, np.array([0.0, 250.0, 2000.0]), 100.0), [1000, 750, 100])
    k = dualarm.adapted_stiffness_matrix(1000.0, np.zeros(3), np.array([2000.0, 250.0, 950.0]), 100.0, 300.0, 200.0)
    assert np.allclose(np.diag(k), [1000] * 3 + [300] * 3 + [100, 750, 100] + [200] * 3)
    h = model.crba(home(model))
    j_a, j_r = model.cooperative_jacobians(home(model))
    j = np.vstack([j_a, j_r])
    jp = dualarm.damped_pseudo_inverse(h, j, 0.0)
    assert np.allclose(j @ jp, np.eye(12), atol=1e-8)
    n = dualarm.null_space_projector(h, j, 0.0)
    assert np.allclose(j @ n, 0, atol=1e-8)
    assert model.joint_limit_velocity(np.zeros(15), 1.0) == pytest.approx(np.zeros(15))
    q = home(model)
    g = model.singularity_avoidance_velocity(q, 1.0)
    dq = np.zeros(15)
    dq[4] = 1e-6
    fd = (sum(model.manipulability(q + dq)) - sum(model.manipulability(q - dq))) / 2e-6
    assert g[4] == pytest.approx(fd, rel=1e-5, abs=1e-8)


def test_wrong_lengths_raise_value_error(model):
    with pytest.raises(ValueError, match="length"):
        model.forward_kinematics(np.zeros(14))
    with pytest.raises(ValueError):
        model.crba(np.zeros(16))
    with pytest.raises(ValueError):
        model.rnea(np.zeros(15), np.zeros(15), np.zeros(3))
    with pytest.raises(ValueError):
        model.compute_frame_jacobian(np.zeros(15), 10_000)
    with pytest.raises(ValueError):
        dualarm.force_map(np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(11))
    with pytest.raises(ValueError):
        dualarm.absolute_relative(np.zeros(2), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([1.0, 0, 0, 0]))
    args = control_args(model, home(model))
    args["k"] = np.eye(6)
    with pytest.raises(ValueError, match="12, 12"):
        model.control_law(**args)
    args = control_args(model, home(model))
    args["qd0"] = np.zeros(3)
    with pytest.raises(ValueError, match="qdot_0"):
        model.control_law(**args)
    with pytest.raises(ValueError, match="1-D"):
        model.crba(np.zeros((15, 1)))
    assert np.allclose(model.crba(list(home(model))), model.crba(home(model)))  # lists are fine
    with pytest.raises(ValueError, match="nan|non-finite"):
        q = np.zeros(15)
        q[2] = np.nan
        model.forward_kinematics(q)


def test_bad_urdf_raises_value_error_naming_the_element():
    text = pathlib.Path(LWR).read_text()
    with pytest.raises(ValueError, match="no_such_tcp"):
        dualarm.Model.from_urdf_str(text, "left_tcp", "no_such_tcp")
    bad = text.replace('<child link="left_link_4"/>', '<child link="left_link_40"/>', 1)
    with pytest.raises(ValueError, match="left_link_40"):
        dualarm.Model.from_urdf_str(bad)
    bad = text.replace('name="left_joint_3" type="revolute"', 'name="left_joint_3" type="hinge"', 1)
    with pytest.raises(ValueError, match="left_joint_3"):
        dualarm.Model.from_urdf_str(bad)
    with pytest.raises(ValueError):
        dualarm.Model.from_urdf_file(str(ROOT / "does/not/exist.urdf"))


def test_armature_matches_mujoco():
    """With joint armature, H and inverse dynamics match MuJoCo's (the plant adds armature)."""
    mujoco = pytest.importorskip("mujoco")
    armature = 0.01
    ours = dualarm.Model.from_urdf_file(LWR, "left_tcp", "right_tcp", armature=armature)
    mj = mujoco.MjModel.from_xml_path(LWR)
    mj.dof_armature[:] = armature
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(7)
    # MuJoCo's joint order may differ from ours: map by name
    order = [ours.joint_index(mj.joint(j).name) for j in range(mj.njnt)]
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, size=ours.nv)
        qd = rng.normal(size=ours.nv)
        qdd = rng.normal(size=ours.nv)
        data.qpos[:] = q[order]
        data.qvel[:] = qd[order]
        data.qacc[:] = qdd[order]
        mujoco.mj_inverse(mj, data)
        full = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, full)
        np.testing.assert_allclose(ours.crba(q)[np.ix_(order, order)], full, atol=1e-9)
        np.testing.assert_allclose(ours.rnea(q, qd, qdd)[order], data.qfrc_inverse, atol=1e-8)
    with pytest.raises(ValueError, match="armature"):
        dualarm.Model.from_urdf_file(LWR, armature=-1.0)


def test_public_descriptions_load_with_their_warnings_and_strict_refuses():
    # PR2 as published: placeholder inertias (the triangle inequality) on links fixed to moving
    # bodies; it loads, and the bodies pass after lumping
    pr2 = dualarm.Model.from_urdf_file(str(ROOT / "tests/public_robots/pr2.urdf"),
                                       "l_gripper_tool_frame", "r_gripper_tool_frame")
    assert pr2.nv == 30 and pr2.warnings == []
    # a moving body that violates the triangle inequality: a warning naming it, or refused
    text = (ROOT / "tests/golden/two_arm6.urdf").read_text()
    start = text.index('<link name="a_link5">')
    bad = text[:start] + text[start:].replace('izz="0.003"', 'izz="0.02"', 1)
    m = dualarm.Model.from_urdf_str(bad, "arm_a_tcp", "arm_b_tcp")
    assert len(m.warnings) == 1 and "a_link5" in m.warnings[0] and "triangle" in m.warnings[0]
    with pytest.raises(ValueError, match="a_link5.*triangle"):
        dualarm.Model.from_urdf_str(bad, "arm_a_tcp", "arm_b_tcp", strict=True)


def test_model_pickle_copy_and_repr(model):
    import copy
    import pickle

    assert repr(model) == "Model('bimanual_lwr4', nv=15, tcp1='left_tcp', tcp2='right_tcp')"
    q = home(model)
    for c in (copy.copy(model), copy.deepcopy(model), pickle.loads(pickle.dumps(model))):
        assert c is not model and c.joint_names == model.joint_names and repr(c) == repr(model)
        np.testing.assert_array_equal(c.crba(q), model.crba(q))
    # the load options travel with it
    heavy = pickle.loads(pickle.dumps(dualarm.Model.from_urdf_file(LWR, armature=0.05)))
    np.testing.assert_allclose(np.diag(heavy.crba(q)) - np.diag(model.crba(q)), 0.05, atol=1e-12)

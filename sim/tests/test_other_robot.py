"""The plant runs any dual-arm URDF: the second robot ``models/bimanual_6dof.urdf`` (12 joints,
other names, other frames) in the bare scene, with the wire carrying its joint count and the
hash of its joint names; its gravity torques agree with ``pbd.dualarm`` (an independent reading
of the same URDF). No ``pbd-ctrl`` here."""

import importlib.util
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from pbd_sim.plant import DEFAULT_Q0, DEFAULT_URDF, REPO_ROOT, CommandError, Plant, PlantConfig
from pbd_sim.wire import (
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    LAYOUT_VERSION,
    LWR_JOINT_NAMES,
    MAX_JOINTS,
    PlantCommand,
    joint_names_hash,
    urdf_joint_names,
)

URDF_6DOF = os.path.join(REPO_ROOT, "models", "bimanual_6dof.urdf")
GENERATOR = os.path.join(REPO_ROOT, "models", "gen_bimanual_6dof.py")
NAMES_6DOF = [f"{s}_{j}" for s in "lr" for j in
              ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")]
TOOLS = ("l_tool0", "r_tool0")
FTS = ("l_wrist_ft", "r_wrist_ft")


def _generator():
    spec = importlib.util.spec_from_file_location("gen_bimanual_6dof", GENERATOR)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


Q_NOMINAL = np.array(_generator().Q_NOMINAL)


def cfg_6dof(**kw) -> PlantConfig:
    return PlantConfig(**{"urdf": URDF_6DOF, "scene_kind": "bare", "tool_frames": TOOLS, "ft_frames": FTS, **kw})


@pytest.fixture(scope="module")
def plant6():
    return Plant(cfg_6dof(q0=Q_NOMINAL))


def command(plant, tau=None, **fields) -> PlantCommand:
    c = PlantCommand()
    c.seq = plant.seq
    c.layout_version = LAYOUT_VERSION
    c.n_joints = plant.n
    for i, t in enumerate(plant.gravity_torques() if tau is None else tau):
        c.tau[i] = t
    for k, v in fields.items():
        setattr(c, k, v)
    return c


# ----------------------------------------------------------------------------- wire order, hash
def test_urdf_joint_names_of_both_robots():
    assert urdf_joint_names(DEFAULT_URDF) == LWR_JOINT_NAMES  # the LWR's order is unchanged
    assert LWR_JOINT_NAMES[:2] == ["torso_joint", "left_joint_1"] and len(LWR_JOINT_NAMES) == 15
    assert urdf_joint_names(URDF_6DOF) == NAMES_6DOF
    with open(URDF_6DOF) as f:
        assert urdf_joint_names(f.read()) == NAMES_6DOF  # the text works as well as the path


def test_urdf_joint_names_skips_fixed_and_mimic_joints_and_refuses_bad_robots(tmp_path):
    def robot(joints):
        return "<robot name='r'><link name='b'/>" + "".join(joints) + "</robot>"

    j = "<joint name='{}' type='{}'><parent link='b'/><child link='{}'/>{}</joint>"
    text = robot([j.format("a", "revolute", "l1", ""), j.format("f", "fixed", "l2", ""),
                  j.format("m", "revolute", "l3", "<mimic joint='a'/>"), j.format("c", "continuous", "l4", ""),
                  j.format("p", "prismatic", "l5", "")])
    assert urdf_joint_names(text) == ["a", "c", "p"]
    none = tmp_path / "none.urdf"
    none.write_text(robot([j.format("f", "fixed", "l1", "")]))
    with pytest.raises(ValueError, match="none.urdf"):
        urdf_joint_names(str(none))
    many = tmp_path / "many.urdf"
    many.write_text(robot([j.format(f"j{i}", "revolute", f"l{i}", "") for i in range(MAX_JOINTS + 1)]))
    with pytest.raises(ValueError, match=f"many.urdf: {MAX_JOINTS + 1} joints"):
        urdf_joint_names(str(many))


def test_joint_names_hash_is_fnv1a_over_zero_terminated_names():
    basis, prime = 0xCBF29CE484222325, 0x100000001B3
    assert joint_names_hash([]) == basis
    # FNV-1a 64 of "a" is 0xaf63dc4c8601ec8c (published test vector); then the 0 byte: h * prime
    assert joint_names_hash(["a"]) == (0xAF63DC4C8601EC8C * prime) % 2**64 == 0x089BE207B544F1E4
    # by hand, byte by byte, for ["ab", "c"]
    h = basis
    for b in (0x61, 0x62, 0x00, 0x63, 0x00):
        h = ((h ^ b) * prime) % 2**64
    assert joint_names_hash(["ab", "c"]) == h
    assert joint_names_hash(["a", "bc"]) != h  # the separator makes the split matter
    assert joint_names_hash(LWR_JOINT_NAMES) != joint_names_hash(NAMES_6DOF)


# ----------------------------------------------------------------------------- the second robot
def test_the_urdf_is_what_its_generator_writes(tmp_path):
    out = tmp_path / "gen.urdf"
    subprocess.run([sys.executable, GENERATOR, str(out)], check=True)
    with open(URDF_6DOF) as f:
        assert out.read_text() == f.read(), "models/bimanual_6dof.urdf is stale: rerun the generator"


def test_the_6dof_plant_builds_with_its_frames(plant6):
    p, m = plant6, plant6.model
    assert p.n == 12 and p.joint_names == NAMES_6DOF and m.nu == 12
    assert [m.body(b).name for b in p.tcp_body.values()] == list(TOOLS)
    assert [m.body(b).name for b in p.wrist_body.values()] == ["l_wrist_3_link", "r_wrist_3_link"]
    np.testing.assert_allclose(p.tau_limit, [150, 150, 150, 28, 28, 28] * 2)
    np.testing.assert_allclose(p.qdot_limit, [2.5, 2.5, 3.0, 3.0, 3.0, 3.0] * 2)
    # bare scene: the robot and a floor, nothing else
    assert p.insertion() is None and p.seat() is None and p.fixture() is None
    assert p.part_body == {} and m.neq == 0
    assert m.geom("floor").id >= 0
    with pytest.raises(KeyError):
        m.body("tube_a")
    assert p._fast is not None  # contiguous joints: the fast path is used


def test_the_state_carries_12_joints_and_the_names_hash(plant6):
    p = plant6
    p.reset()
    st = p.state()
    assert (st.layout_version, st.n_joints, st.joint_names_hash) == (LAYOUT_VERSION, 12, joint_names_hash(NAMES_6DOF))
    for field, value in (("q", Q_NOMINAL), ("qdot", np.zeros(12))):
        arr = np.ctypeslib.as_array(getattr(st, field))
        assert arr.shape == (MAX_JOINTS,)
        np.testing.assert_array_equal(arr[:12], value)
        assert not arr[12:].any()
    assert not np.ctypeslib.as_array(st.tau_measured)[12:].any()
    assert list(st.gripper_state) == [GRIPPER_OPEN, GRIPPER_OPEN]


def test_gravity_compensation_holds_the_6dof_robot_still(plant6):
    p = plant6
    p.reset()
    d = p.data
    tcp0 = {a: d.xpos[b].copy() for a, b in p.tcp_body.items()}

    def answer(seq):
        return command(p)

    states = []
    for _ in range(int(round(1.0 / p.model.opt.timestep))):
        p.lockstep_tick(states.append if len(states) < 2 else (lambda st: None), answer)
    for a, b in p.tcp_body.items():
        assert np.linalg.norm(d.xpos[b] - tcp0[a]) < 1e-3, a
    assert np.abs(p.q() - Q_NOMINAL).max() < 1e-3
    assert p.limits.ok and p.limits.joint_violations == 0
    # nothing hangs below the F/T sensors (massless tool frames): they read ~0
    for a in ("left", "right"):
        assert np.abs(p.wrist_wrench(a)).max() < 1e-6


def test_commands_for_another_robot_are_refused(plant6):
    p = plant6
    p.reset()
    with pytest.raises(CommandError, match="15 joints.*has 12"):
        p.apply_command(command(p, n_joints=15))
    with pytest.raises(CommandError, match="15 joints.*has 12"):
        p.check_command(command(p, n_joints=15))
    with pytest.raises(CommandError, match="layout version"):
        p.apply_command(command(p, layout_version=LAYOUT_VERSION - 1))
    with pytest.raises(CommandError, match="12 finite"):
        p.apply(np.zeros(15))
    p.check_command(command(p))


def test_bare_scene_grippers_are_accepted_and_ignored(plant6):
    p = plant6
    p.reset()
    p.step1()
    c = command(p)
    c.gripper_cmd[0] = c.gripper_cmd[1] = GRIPPER_CLOSED
    p.apply_command(c)
    p.step2()
    assert p.gripper_state == [GRIPPER_OPEN, GRIPPER_OPEN] and not p.holding("left") and not p.holding("right")
    assert p.state().gripper_state[1] == GRIPPER_OPEN and p.latched is False
    p.step1()
    bad = command(p)
    bad.gripper_cmd[0] = 5
    with pytest.raises(CommandError):
        p.apply_command(bad)


def test_default_start_is_the_midpoint_of_the_limits(tmp_path):
    assert np.array_equal(Plant(cfg_6dof()).q(), np.zeros(12))  # symmetric limits
    text = open(URDF_6DOF).read()
    old = 'name="l_elbow" type="revolute"'
    i = text.index(old)
    j = text.index('<limit lower="', i)
    k = text.index('"', text.index('upper="', j) + 7)
    text = text[:j] + '<limit lower="0.2" upper="2.8' + text[k:]
    path = tmp_path / "shifted.urdf"
    path.write_text(text)
    p = Plant(PlantConfig(urdf=str(path), scene_kind="bare", tool_frames=TOOLS, ft_frames=FTS))
    assert p.q()[2] == pytest.approx(1.5) and not np.delete(p.q(), 2).any()
    with pytest.raises(ValueError, match="12 entries"):
        p.reset(q0=DEFAULT_Q0)


def test_missing_frames_are_named():
    with pytest.raises(ValueError, match="left_ft_sensor"):
        Plant(PlantConfig(urdf=URDF_6DOF, scene_kind="bare"))
    with pytest.raises(ValueError, match="scene_kind"):
        Plant(cfg_6dof(scene_kind="moon"))


def test_the_lwr_keeps_its_defaults():
    p = Plant(PlantConfig(grasped=(False, False)))
    assert p.joint_names == LWR_JOINT_NAMES and p.n == 15
    np.testing.assert_array_equal(p.q(), DEFAULT_Q0)
    st = p.state()
    assert (st.n_joints, st.joint_names_hash) == (15, joint_names_hash(LWR_JOINT_NAMES))
    bare = Plant(PlantConfig(scene_kind="bare"))  # the LWR alone works too
    assert bare.n == 15 and bare.insertion() is None


# ----------------------------------------------------------------------------- independent oracle
def _mujoco_gravity(plant, q):
    plant.reset(q0=q)
    assert not plant.data.qvel.any()
    return plant.gravity_torques()  # qfrc_bias at rest: gravity only


@pytest.mark.parametrize("which", ["6dof", "lwr"])
def test_gravity_torques_agree_with_pbd_dualarm(which, plant6):
    from pbd import dualarm

    if which == "6dof":
        plant, q, urdf, tools = plant6, Q_NOMINAL, URDF_6DOF, TOOLS
    else:
        plant, q, urdf, tools = Plant(PlantConfig(grasped=(False, False))), np.array(DEFAULT_Q0), DEFAULT_URDF, (
            "left_tcp", "right_tcp")
    model = dualarm.Model.from_urdf_file(urdf, *tools)
    assert sorted(model.joint_names) == sorted(plant.joint_names)
    to_pbd = [model.joint_names.index(n) for n in plant.joint_names]  # wire index -> pbd dof
    q_pbd = np.zeros(model.nv)
    q_pbd[to_pbd] = q
    g_pbd = np.asarray(model.gravity_torques(q_pbd))[to_pbd]
    g_mj = _mujoco_gravity(plant, q)
    assert np.abs(g_mj).max() > 1.0  # a real load, not two zeros
    np.testing.assert_allclose(g_mj, g_pbd, rtol=1e-6, atol=1e-6 * np.abs(g_pbd).max())
    # and the same tool points
    (p1, _), (p2, _) = model.tcp_poses(q_pbd)
    d = plant.data
    np.testing.assert_allclose(d.xpos[plant.tcp_body["left"]], p1, atol=1e-9)
    np.testing.assert_allclose(d.xpos[plant.tcp_body["right"]], p2, atol=1e-9)


def test_q_nominal_is_the_documented_pose(plant6):
    p = plant6
    p.reset()
    d = p.data
    for a, y in (("left", 0.075), ("right", -0.075)):
        b = p.tcp_body[a]
        np.testing.assert_allclose(d.xpos[b], [0.45, y, 0.75], atol=5e-4)
        assert d.xmat[b].reshape(3, 3)[:, 2] @ [0, 0, -1] > 0.999  # pointing down
    # away from singularities: each arm's 6x6 Jacobian well conditioned; away from the limits
    m = p.model
    for k, b in enumerate(p.tcp_body.values()):
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacBody(m, d, jp, jr, b)
        idx = p.dof_adr[6 * k : 6 * k + 6]
        s = np.linalg.svd(np.vstack([jp[:, idx], jr[:, idx]]), compute_uv=False)
        assert s[-1] > 0.1, s
    assert np.minimum(Q_NOMINAL - p.q_lo, p.q_hi - Q_NOMINAL).min() > 0.9

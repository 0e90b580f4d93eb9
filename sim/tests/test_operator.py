"""The simulated teacher (pbd_sim.operator.TeachingOperator): human limits on its output, plan
validation, the progress estimate, the lateral correction in closed loop against a Python
impedance controller, jam handling, and its hook into the plant's (lockstep) tick."""

import json
import math

import mujoco
import numpy as np
import pytest

from pbd_sim import ipc, scripted
from pbd_sim.operator import (
    HUMAN_MAX_FORCE,
    HUMAN_MAX_MOMENT,
    OperatorConfig,
    TeachingOperator,
    TruthPath,
    parse_plan,
)
from pbd_sim.plant import Plant, PlantConfig
from pbd_sim.quaternion import mul as quat_mul
from pbd_sim.quaternion import rotation_error
from pbd_sim.wire import LAYOUT_VERSION, PlantCommand

learn = pytest.importorskip("pbd.learn")


@pytest.fixture(scope="module")
def truth() -> TruthPath:
    return TruthPath.from_canonical(learn.generate(2026, 5).canonical(100.0))


def _rot(axis, ang):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * axis])


def _mat(q):
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(q, float))
    return r.reshape(3, 3)


class CartesianHold:
    """A stand-in controller: load compensation + a Cartesian spring (500 N/m, 20 N m/rad) on
    each TCP to a fixed pose, light joint damping and posture."""

    K, D, KR, DR = 500.0, 60.0, 20.0, 1.5

    def __init__(self, plant, targets):
        self.plant, self.targets = plant, targets
        m = plant.model
        self.jp, self.jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        self.carried = {a: [plant.part_body[a]] for a in ("left", "right")}
        self.q_ref = plant.q()
        self.cols = {"left": list(range(1, 8)), "right": list(range(8, 15))}

    def __call__(self):
        p, m, d = self.plant, self.plant.model, self.plant.data
        q, qd = p.q(), p.qdot()
        tau = scripted.load_compensation(p, self.carried) + 0.5 * (self.q_ref - q) - 1.0 * qd
        tau[0] += 300.0 * (self.q_ref[0] - q[0]) - 20.0 * qd[0]
        for arm, (pt, qt) in zip(("left", "right"), self.targets):
            b = p.tcp_body[arm]
            mujoco.mj_jacBody(m, d, self.jp, self.jr, b)
            v, w = self.jp @ d.qvel, self.jr @ d.qvel
            f = self.K * (pt - d.xpos[b]) - self.D * v
            mo = self.KR * rotation_error(qt, d.xquat[b]) - self.DR * w
            jt = np.vstack([self.jp, self.jr])[:, p.dof_adr].T @ np.concatenate([f, mo])
            tau[self.cols[arm]] += jt[self.cols[arm]]
        return tau


def _place(plant, poses):
    """Joint configuration with the TCPs at ``poses`` [(p, q), (p, q)] (IK), parts in the hands."""
    q = plant.q()
    for arm, (pt, qt) in zip(("left", "right"), poses):
        q, err = scripted.ik_tcp(plant, arm, q, pt, _mat(qt))
        assert err < 1e-6, (arm, err)
    plant.reset(q0=q)


def _offset_targets(truth, s, dist=0.02, ang_deg=10.0):
    p1, q1, p2, q2 = truth.pose(s)
    k = truth.index(s)
    out = []
    for p, q, v, axis in ((p1, q1, truth.v1[k], [1, 0, 0]), (p2, q2, truth.v2[k], [0, 1, 0])):
        n = np.cross(v, [0.0, 0.0, 1.0])
        n /= np.linalg.norm(n)  # across the path
        out.append((p + dist * n, quat_mul(_rot(axis, math.radians(ang_deg)), q)))
    return out


# ----------------------------------------------------------------------------- limits
def test_output_stays_within_human_force_moment_and_slew_limits_when_saturated(truth):
    """Far off the truth path (a robot holding a pose 8 cm / 35 deg off it) the operator
    saturates; its output per tick never exceeds 40 N / 10 N m per hand nor the slew limits
    (400 N/s, 100 N m/s)."""
    op = TeachingOperator(truth, [{"action": "advance", "to": 3.0, "speed": 1.0, "correct": True}])
    plant = Plant(PlantConfig(fixture_stiffness=None), operator=op)
    targets = _offset_targets(truth, 1.2, dist=0.08, ang_deg=35.0)
    _place(plant, targets)
    ctrl = CartesianHold(plant, targets)
    dt = plant.model.opt.timestep
    prev = np.zeros((2, 6))
    f_max = m_max = rate_f = rate_m = 0.0
    for _ in range(3000):
        plant.step1()
        plant.apply(ctrl())
        out = op.output.copy()
        # the plant applied exactly this at the wrist links (on top of nothing else)
        assert np.allclose(plant.data.xfrc_applied[plant.wrist_body["left"]], out[0])
        assert np.allclose(plant.data.xfrc_applied[plant.wrist_body["right"]], out[1])
        plant.step2()
        f_max = max(f_max, np.linalg.norm(out[:, :3], axis=1).max())
        m_max = max(m_max, np.linalg.norm(out[:, 3:], axis=1).max())
        rate_f = max(rate_f, np.linalg.norm(out[:, :3] - prev[:, :3], axis=1).max() / dt)
        rate_m = max(rate_m, np.linalg.norm(out[:, 3:] - prev[:, 3:], axis=1).max() / dt)
        prev = out
    assert f_max <= HUMAN_MAX_FORCE + 1e-9 and m_max <= HUMAN_MAX_MOMENT + 1e-9
    assert f_max > 0.95 * HUMAN_MAX_FORCE and m_max > 0.95 * HUMAN_MAX_MOMENT  # it did saturate
    assert rate_f <= 400.0 * (1 + 1e-6) and rate_m <= 100.0 * (1 + 1e-6)
    assert rate_f > 300.0  # and the slew limit was what bounded it
    s = op.summary()
    assert max(s["peak_force"]) <= HUMAN_MAX_FORCE + 1e-6 and max(s["max_force_rate"]) <= 400.0 * (1 + 1e-6)


@pytest.mark.parametrize("step, field", [
    ({"action": "advance", "to": 3.0, "speed": float("nan")}, "speed"),
    ({"action": "advance", "to": float("inf"), "speed": 1.0}, "to"),
    ({"action": "advance", "to": 3.0, "push": 100.0}, "push"),
    ({"action": "advance", "to": 3.0, "speed_profile": [[0.0, 1.0], [2.0, float("nan")]]}, "speed_profile[1][1]"),
    ({"action": "pause", "duration": -1.0}, "duration"),
    ({"action": "jump", "to": 3.0}, "action"),
    ({"action": "advance", "to": 3.0, "stall_end": float("nan")}, "stall_end"),
    ({"action": "retreat", "to": 0.5, "stall_end": 0.6}, "stall_end"),
    ({"action": "pause", "duration": 0.5, "stall_end": 0.6}, "stall_end"),
])
def test_bad_plan_entries_raise_naming_entry_and_field(truth, step, field):
    plan = [{"action": "advance", "to": 1.0}, step]
    with pytest.raises(ValueError) as e:
        TeachingOperator(truth, plan)
    assert "plan[1]" in str(e.value) and field in str(e.value)


def test_over_limit_operator_settings_raise(truth):
    with pytest.raises(ValueError, match="max_force"):
        OperatorConfig(max_force=100.0)
    with pytest.raises(ValueError, match="max_moment"):
        parse_plan({"steps": [{"action": "pause", "duration": 1}], "config": {"max_moment": 20.0}})
    with pytest.raises(ValueError, match="bandwidth_hz"):
        parse_plan({"steps": [], "config": {"bandwidth_hz": float("nan")}})


# ----------------------------------------------------------------------------- truth path
def test_truth_path_json_round_trip(truth, tmp_path):
    f = tmp_path / "path.json"
    truth.save(str(f))
    again = TruthPath.load(str(f))
    assert np.array_equal(again.t, truth.t) and np.allclose(again.q2, truth.q2) and np.allclose(again.p1, truth.p1)
    assert list(again.boundaries) == list(truth.boundaries)
    obj = json.loads(f.read_text())
    assert set(obj) == {"t", "p1", "q1", "p2", "q2", "boundaries"}
    obj["p1"][3][0] = float("nan")
    with pytest.raises(ValueError, match="p1"):
        TruthPath.from_json(obj)


def test_progress_estimate_on_noisy_truth_samples(truth):
    rng = np.random.default_rng(1)
    for s in (0.8, 1.3, 3.0, 5.0, 5.6, 7.5, 9.0):
        p1, q1, p2, q2 = truth.pose(s)
        noisy = [p1 + rng.normal(0, 0.001, 3), quat_mul(_rot(rng.normal(size=3), 0.01), q1),
                 p2 + rng.normal(0, 0.001, 3), quat_mul(_rot(rng.normal(size=3), 0.01), q2)]
        for prev in (s - 0.3, s + 0.3, None):
            got = truth.locate(*noisy, s_prev=prev)
            assert abs(got - s) <= 0.05, (s, prev, got)


def test_progress_stays_in_a_truth_pause_until_the_hands_move_on(truth):
    # the truth path holds still around 2.0-2.5 s: a hand pose from inside the pause keeps the
    # estimate where it entered, the pose after it moves the estimate past the pause
    pause = truth.pose(2.2)
    assert truth.locate(*pause, s_prev=1.95) <= 2.05
    assert truth.locate(*truth.pose(2.9), s_prev=2.0) == pytest.approx(2.9, abs=0.03)


def test_operator_locates_a_robot_placed_on_the_truth_path(truth):
    op = TeachingOperator(truth, [{"action": "pause", "duration": 0.1}])
    plant = Plant(PlantConfig(fixture_stiffness=None), operator=op)
    p1, q1, p2, q2 = truth.pose(1.2)
    _place(plant, [(p1, q1), (p2, q2)])
    plant.step1()
    plant.apply(plant.gravity_torques())
    plant.step2()
    assert op.progress == pytest.approx(1.2, abs=0.02)


# ----------------------------------------------------------------------------- closed loop
def test_lateral_push_moves_the_hands_toward_the_truth_pose(truth):
    """A robot holding a pose 2 cm / 10 deg off the truth path (500 N/m, 20 N m/rad): the
    operator's correction brings both hands much closer (here the robot does not give way, so
    the residual is the spring ratio, about 1/5 in position and 1/4 in orientation)."""
    s0 = 1.2
    targets = _offset_targets(truth, s0)
    op = TeachingOperator(truth, [{"action": "advance", "to": 1.8, "speed": 0.3, "correct": True, "timeout": 4.0}])
    plant = Plant(PlantConfig(fixture_stiffness=None), operator=op)
    _place(plant, targets)
    ctrl = CartesianHold(plant, targets)
    d = plant.data

    def errors():
        s = op.progress if op.progress is not None else s0
        pose = truth.pose(s)
        out = []
        for i, arm in enumerate(("left", "right")):
            b = plant.tcp_body[arm]
            path = truth.p1 if i == 0 else truth.p2
            out.append((float(np.min(np.linalg.norm(path - d.xpos[b], axis=1))),
                        float(np.linalg.norm(rotation_error(pose[1 + 2 * i], d.xquat[b])))))
        return out

    e0 = errors()
    assert all(abs(p - 0.02) < 1e-3 and abs(math.degrees(r) - 10.0) < 0.5 for p, r in e0)
    tail = []
    for k in range(6000):
        plant.step(ctrl())
        if k >= 4000:
            tail.append(errors())
    e1 = errors()
    for (p0, r0), (p1, r1) in zip(e0, e1):
        assert p1 < p0 / 3.0 and r1 < r0 / 3.0, (e0, e1)
    # converged, not ringing: over the last second the errors stay within a narrow band
    tail = np.array(tail)
    assert np.ptp(tail[:, :, 0], axis=0).max() < 0.002 and np.ptp(tail[:, :, 1], axis=0).max() < math.radians(1.0)
    assert op.summary()["peak_force"][0] <= HUMAN_MAX_FORCE + 1e-9


def _run_against_hold(truth, plan, cfg, targets, ticks):
    """The operator's plan against a robot placed at and held to ``targets`` (CartesianHold),
    for at most ``ticks`` plant ticks or until the plan is done."""
    op = TeachingOperator(truth, plan, config=cfg)
    plant = Plant(PlantConfig(fixture_stiffness=None), operator=op)
    _place(plant, targets)
    ctrl = CartesianHold(plant, targets)
    for _ in range(ticks):
        plant.step(ctrl())
        if op.done:
            break
    return op


def test_a_jam_backs_off_and_retries_then_moves_on(truth):
    """Against a robot that holds a fixed pose the operator cannot make progress: it backs off
    and retries max_retries times, then gives the step up and finishes the plan."""
    s0 = 1.2
    p1, q1, p2, q2 = truth.pose(s0)
    targets = [(p1, q1), (p2, q2)]
    cfg = OperatorConfig(jam_window=0.3, jam_progress=0.005, backoff_timeout=0.3, max_retries=2)
    plan = [{"action": "advance", "to": 1.9, "speed": 0.5, "correct": True, "timeout": 10.0},
            {"action": "pause", "duration": 0.2}]
    op = _run_against_hold(truth, plan, cfg, targets, 14000)
    s = op.summary()
    assert op.done, s
    assert s["retries"] == 2 and s["jams"] == 3 and s["log"][0]["gave_up"], s
    assert s["direction_changes"] == 4 and s["passes"] == 1 and s["timeouts"] == 0
    assert s["log"][1]["action"] == "pause" and s["log"][1]["duration"] == pytest.approx(0.2, abs=0.01)


def test_a_step_that_cannot_finish_times_out_and_the_plan_goes_on(truth):
    p1, q1, p2, q2 = truth.pose(1.2)
    plan = [{"action": "retreat", "to": 0.0, "speed": 1.0, "timeout": 0.3},
            {"action": "advance", "to": 1.0, "speed": 1.0}]  # already there: ends at once
    op = TeachingOperator(truth, plan)
    plant = Plant(PlantConfig(fixture_stiffness=None), operator=op)
    _place(plant, [(p1, q1), (p2, q2)])
    ctrl = CartesianHold(plant, [(p1, q1), (p2, q2)])
    for _ in range(1000):
        plant.step(ctrl())
    s = op.summary()
    assert op.done and s["timeouts"] == 1 and s["log"][0]["timed_out"] and not s["log"][1]["timed_out"]
    assert s["passes"] == 2 and s["direction_changes"] == 1
    assert s["log"][0]["duration"] == pytest.approx(0.3, abs=0.01)


@pytest.mark.parametrize("stall_end, stalled", [(1.0, True), (1.5, False)])
def test_a_stall_past_stall_end_ends_the_step_before_it_is_a_timeout(truth, stall_end, stalled):
    """Against a robot held at progress 1.2 (a spring: the push deflects it to about 1.42) an
    advance whose ``stall_end`` the hands pass ends after ``jam_window`` of no progress
    (stalled, not timed out); one whose ``stall_end`` lies ahead of the stall runs to its
    timeout."""
    p1, q1, p2, q2 = truth.pose(1.2)
    targets = [(p1, q1), (p2, q2)]
    cfg = OperatorConfig(jam_window=0.3)
    plan = [{"action": "advance", "to": 1.9, "speed": 0.5, "timeout": 3.0, "stall_end": stall_end}]
    op = _run_against_hold(truth, plan, cfg, targets, 8000)
    s = op.summary()
    rec = s["log"][0]
    assert op.done and rec["stalled"] == stalled and rec["timed_out"] != stalled, s
    assert s["timeouts"] == (0 if stalled else 1) and s["direction_changes"] == 0
    assert 1.3 < rec["s_end"] < 1.5, rec
    if stalled:  # the push builds up and deflects the spring, then jam_window of no progress
        assert 0.3 <= rec["duration"] < 2.5, rec
    else:
        assert rec["duration"] == pytest.approx(3.0, abs=0.01)


# ----------------------------------------------------------------------------- plant hook
class _Echo:
    """In-process controller: answers each state with gravity compensation."""

    def __init__(self, plant):
        self.plant = plant
        self.cmd = PlantCommand()
        self.cmd.layout_version = LAYOUT_VERSION
        self.cmd.n_joints = plant.n
        self.cmd.gripper_cmd[0] = self.cmd.gripper_cmd[1] = 1
        self.tau = np.ctypeslib.as_array(self.cmd.tau)[: plant.n]

    def publish(self, st):
        self.st = st

    def receive(self, timeout):
        self.tau[:] = self.plant.data.qfrc_bias[self.plant.dof_adr]
        self.cmd.seq = self.st.seq
        return self.cmd


def test_lockstep_with_the_teaching_operator_equals_plain_steps(truth):
    plan = [{"action": "advance", "to": 2.0, "speed": 1.0, "correct": True}]
    a = Plant(operator=TeachingOperator(truth, plan))
    ipc.run_lockstep(a, _Echo(a), 600)
    b = Plant(operator=TeachingOperator(truth, plan))
    for _ in range(600):
        b.step1()
        b.apply(b.data.qfrc_bias[b.dof_adr].copy(), (1, 1))
        b.step2()
    assert np.array_equal(a.data.qpos, b.data.qpos) and np.array_equal(a.data.xfrc_applied, b.data.xfrc_applied)
    assert a.operator._ticks == 600 and np.abs(a.operator.output).max() > 1.0


def test_the_push_along_the_path_follows_where_the_robot_yields(truth):
    """yield_weight: the along-path push of each hand points along the truth tangent plus the
    direction the hand has moved going forward (low-passed), normalised; 0 keeps the tangent."""
    s0 = 1.2
    k = truth.index(s0)
    kt = truth.ahead[k]
    pose = truth.pose(s0)
    for w in (0.0, 1.0):
        op = TeachingOperator(truth, [{"action": "advance", "to": 3.0, "speed": 1.0, "correct": False}],
                              config=OperatorConfig(yield_weight=w))
        op._direction, op.progress, op._dt_op = 1, s0, 0.005  # (bound to a plant: 10 ticks of 0.5 ms)
        obs, moved = [], []
        for i in range(2):
            t = truth.v1[kt] if i == 0 else truth.v2[kt]
            t = t / np.linalg.norm(t)
            d = np.cross(t, [0.0, 0.0, 1.0])
            d /= np.linalg.norm(d)  # the hand moves across the truth tangent
            moved.append((t, d))
            obs.append((pose[2 * i], pose[2 * i + 1], 0.05 * d, np.zeros(3), pose[2 * i]))
        for _ in range(400):  # 2 s of operator updates: the observed direction has settled
            op._observe_yield(obs)
        wrench = op._push(obs, 1, 1.0, False, None)
        checked = 0
        for i, (t, d) in enumerate(moved):
            f = wrench[i, :3]
            if np.linalg.norm(f) < 1e-9:
                continue  # a hand that stands still on the truth path gets no push
            expected = t if w == 0.0 else (t + d) / np.linalg.norm(t + d)
            assert np.allclose(f / np.linalg.norm(f), expected, atol=1e-3), (w, i, f, expected)
            checked += 1
        assert checked >= 1

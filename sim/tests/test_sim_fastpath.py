"""The lockstep fast path changes nothing: the run_lockstep tick (state published before
mj_step1, latch/wrench/limit work done while the controller computes) gives bit for bit the
plain step1/apply/step2 result; the batched limit monitor gives the per-tick numbers."""

import hashlib

import numpy as np

from pbd_sim import ipc
from pbd_sim.ground_truth import LimitMonitor
from pbd_sim.plant import OperatorProfile, Plant, Segment
from pbd_sim.wire import LAYOUT_VERSION, PlantCommand, PlantState

OPERATOR = OperatorProfile([Segment(0.1, 0.6, "left", [20, 0, -10, 0, 1, 0]),
                            Segment(0.3, 0.9, "right", [0, 15, 0, 0.5, 0, 0])])
TICKS = 2400


def pd(q, qd, q_ref):
    # stiff enough to move, with an offset that exceeds one effort limit (clamped, counted)
    return 600.0 * (q_ref - q) - 30.0 * qd + 80.0 * np.sin(np.arange(15))


def gripper(seq):
    return (1 if seq < 1200 else 0), 1  # the left hand lets tube A go half way


class InProcessController:
    """Endpoint stand-in: answers each published state with the PD command."""

    def __init__(self, plant):
        self.cmd = PlantCommand()
        self.cmd.layout_version = LAYOUT_VERSION
        self.cmd.n_joints = plant.n
        self.tau = np.ctypeslib.as_array(self.cmd.tau)[: plant.n]
        self.q_ref = plant.q0
        self.n = plant.n
        self.states = []

    def publish(self, st):
        self.st = st
        self.states.append(bytes(st))

    def receive(self, timeout):
        st = self.st
        n = self.n
        self.tau[:] = pd(np.ctypeslib.as_array(st.q)[:n], np.ctypeslib.as_array(st.qdot)[:n], self.q_ref)
        self.cmd.seq = st.seq
        self.cmd.gripper_cmd[0], self.cmd.gripper_cmd[1] = gripper(st.seq)
        return self.cmd


def fingerprint(p):
    d, lim = p.data, p.limits
    h = hashlib.sha256(np.concatenate([d.qpos, d.qvel, d.ctrl, d.xfrc_applied.ravel()]).tobytes()).hexdigest()
    return (h, lim.joint_violations, lim.torque_violations, lim.velocity_violations, lim.max_joint_excess,
            lim.max_torque_ratio, lim.max_velocity_ratio, sorted(p.contacts.peak.items()),
            p.contacts.max_penetration, list(p.gripper_state), p.latched, p.seq)


def new_plant():
    p = Plant(operator=OPERATOR)
    p.extra_wrench["right"][:] = [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]
    return p


def test_lockstep_tick_equals_plain_steps_bit_for_bit():
    a = new_plant()
    ctrl = InProcessController(a)
    ipc.run_lockstep(a, ctrl, TICKS)
    b = new_plant()
    q_ref = b.q0
    plain_states = []
    for _ in range(TICKS):
        b.step1()
        plain_states.append(bytes(b.state()))  # published after mj_step1, as the protocol reads
        b.apply(pd(b.q(), b.qdot(), q_ref), gripper(b.seq))
        b.step2()
    assert ctrl.states == plain_states
    fa = fingerprint(a)
    assert fa == fingerprint(b)
    assert fa[2] > 0 and fa[9] == [0, 1]  # the slow path (clamp) and a gripper change were exercised


def reference_update(m, q, tau, qd):
    """The per-tick limit monitor, as it was (one numpy pass per tick)."""
    mid = 0.5 * (m.q_lo + m.q_hi)
    v = (np.abs(qd) * (1.0 / m.qdot_lim)).max()
    e = (np.abs(q - mid) - (m.q_hi - mid)).max()
    r = (np.abs(tau) * (1.0 / m.tau_lim)).max()
    return e, v, r


def test_batched_limit_monitor_gives_the_per_tick_numbers():
    rng = np.random.default_rng(7)
    n = 15
    lo, hi = -rng.uniform(1, 3, n), rng.uniform(1, 3, n)
    tl, vl = rng.uniform(50, 200, n), rng.uniform(1, 3, n)
    adr = np.arange(n)
    mon = LimitMonitor(adr, lo, hi, tl, dof_adr=adr, qdot_lim=vl)
    ref = dict(jv=0, tv=0, vv=0, je=0.0, tr=0.0, vr=0.0)
    for k in range(1000):
        s = rng.uniform(0.5, 1.02)
        q = rng.uniform(lo * s, hi * s)
        qd = rng.normal(0, 1, n) * rng.uniform(0.1, 1.5)
        tau = rng.normal(0, 60, n)
        if k % 97 == 0:
            q[3] = np.nan
        if k % 89 == 0:
            qd[2] = np.nan
        if k % 3 == 0:
            packed = np.concatenate([q, qd])
            mon.stage_state(packed)
            mon.commit_staged()
            mon.commit_torque(mon.torque_ratio(tau))
        else:
            mon.update(q, tau, qd)
        e, v, r = reference_update(mon, q, tau, qd)
        # NaN never counts nor becomes a maximum
        ref["je"] = e if e > ref["je"] else ref["je"]
        ref["jv"] += bool(e > mon.q_tol)
        ref["vr"] = v if v > ref["vr"] else ref["vr"]
        ref["vv"] += bool(v > 1.0)
        ref["tr"] = r if r > ref["tr"] else ref["tr"]
        ref["tv"] += bool(r > 1.0 + 1e-9)
        if k % 50 == 0 or k == 999:
            got = dict(jv=mon.joint_violations, tv=mon.torque_violations, vv=mon.velocity_violations,
                       je=mon.max_joint_excess, tr=mon.max_torque_ratio, vr=mon.max_velocity_ratio)
            assert got == ref, k
    assert ref["jv"] > 0 and ref["vv"] > 0 and ref["tv"] > 0


def test_mj_step1_changes_nothing_in_the_published_state():
    p = new_plant()
    for _ in range(300):
        before = bytes(p.fill_state(PlantState()))
        p.step1()
        assert bytes(p.fill_state(PlantState())) == before
        p.apply(p.gravity_torques(), (1, 1))
        p.step2()


def test_the_documented_operator_profile_loads():
    """examples/operator_push.json (sim/README.md) is a valid --operator profile."""
    import json
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "examples" / "operator_push.json"
    prof = OperatorProfile.from_json(json.loads(path.read_text()))
    w = prof.wrenches(1.2)
    assert w["left"][0] > 0 and w["right"][1] < 0

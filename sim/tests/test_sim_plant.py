"""The plant built from the URDF: motors, F/T sensors, grasp welds, operator wrenches, latch,
pedestal seating, and the lockstep sequence check (no IPC here)."""

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from pbd_sim.plant import (
    ARMS,
    DEFAULT_URDF,
    CommandError,
    OperatorProfile,
    Plant,
    PlantConfig,
    Segment,
    SequenceError,
)
from pbd_sim.wire import GRIPPER_CLOSED, GRIPPER_OPEN, LAYOUT_VERSION, PlantCommand
from pbd_sim.wire import LWR_JOINT_NAMES as JOINT_NAMES


@pytest.fixture(scope="module")
def free_plant():
    """Parts on the table, not in the hands."""
    return Plant(PlantConfig(grasped=(False, False)))


def hold_torques(plant, wrenches=None):
    """Torques that keep the robot static (qacc = 0 at qvel = 0) under gravity and the given
    external wrenches {body_id: (force, torque[, point])} acting on a robot body at ``point``
    (default: the body's COM, where xfrc_applied acts)."""
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    qf = np.zeros(m.nv)
    for bid, w in (wrenches or {}).items():
        f, t = w[0], w[1]
        point = w[2] if len(w) > 2 else d.xipos[bid].copy()
        mujoco.mj_applyFT(m, d, np.asarray(f, float), np.asarray(t, float), np.asarray(point, float), bid, qf)
    return d.qfrc_bias[plant.dof_adr] - qf[plant.dof_adr]


def test_motors_have_the_urdf_effort_limits(free_plant):
    root = ET.parse(DEFAULT_URDF).getroot()
    effort = {j.get("name"): float(j.find("limit").get("effort")) for j in root.iter("joint") if j.get("type") == "revolute"}
    assert sorted(effort) == sorted(JOINT_NAMES)
    m = free_plant.model
    assert m.nu == 15
    for name in JOINT_NAMES:
        a = m.actuator(f"{name}_motor")
        assert m.actuator_trnid[a.id][0] == m.joint(name).id
        assert m.actuator_gear[a.id][0] == 1.0
        np.testing.assert_allclose(m.actuator_ctrlrange[a.id], [-effort[name], effort[name]])
    assert m.opt.timestep == 0.0005


def test_zero_torque_arms_fall_under_gravity():
    p = Plant(PlantConfig(grasped=(False, False)))
    z0 = {a: p.data.xpos[p.tcp_body[a]][2] for a in ARMS}
    for _ in range(400):  # 0.2 s
        p.step(np.zeros(15))
    for a in ARMS:
        assert p.data.xpos[p.tcp_body[a]][2] < z0[a] - 0.02
    assert np.abs(p.qdot()).max() > 0.1


def test_gravity_compensation_holds_the_robot_still():
    p = Plant(PlantConfig(grasped=(False, False)))
    q0 = p.q()
    for _ in range(1000):  # 0.5 s
        p.step1()
        p.apply(p.data.qfrc_bias[p.dof_adr].copy())
        p.step2()
    np.testing.assert_allclose(p.q(), q0, atol=2e-4)
    assert p.limits.ok


def test_known_wrench_below_the_sensor_shows_up_in_the_ft_reading():
    p = Plant(PlantConfig(grasped=(False, False)))
    m, d = p.model, p.data
    f = np.array([3.0, -2.0, 5.0])
    t = np.array([0.1, 0.2, -0.3])
    for a in ARMS:
        tcp = p.tcp_body[a]
        p.extra_wrench = {b: np.zeros(6) for b in ARMS}
        d.xfrc_applied[:] = 0
        tau = hold_torques(p, {tcp: (f, t)})
        d.ctrl[p.act_id] = tau
        d.xfrc_applied[tcp] = np.concatenate([f, t])
        mujoco.mj_forward(m, d)
        assert np.abs(d.qacc[p.dof_adr]).max() < 1e-6  # static: the reading is pure load
        sid = m.site(f"{a}_ft_site").id
        r = d.site_xmat[sid].reshape(3, 3)
        lever = d.xipos[tcp] - d.site_xpos[sid]
        expected = np.concatenate([r.T @ f, r.T @ (t + np.cross(lever, f))])
        np.testing.assert_allclose(p.wrist_wrench(a), expected, atol=1e-6)
        d.xfrc_applied[:] = 0


def test_operator_wrench_at_the_wrist_is_not_measured_by_the_ft_sensor():
    p = Plant(PlantConfig(grasped=(False, False)))
    m, d = p.model, p.data
    w = p.wrist_body["left"]
    f, t = np.array([10.0, 0.0, -5.0]), np.array([0.0, 1.0, 0.0])
    d.ctrl[p.act_id] = hold_torques(p, {w: (f, t)})
    d.xfrc_applied[w] = np.concatenate([f, t])
    mujoco.mj_forward(m, d)
    assert np.abs(d.qacc[p.dof_adr]).max() < 1e-6
    np.testing.assert_allclose(p.wrist_wrench("left"), 0.0, atol=1e-6)


def test_held_part_weight_reads_in_the_sensor():
    p = Plant()
    m, d = p.model, p.data
    g = np.array([0.0, 0.0, -9.81])
    mass = {a: m.body_subtreemass[p.part_body[a]] for a in ARMS}
    for _ in range(400):  # settle the soft weld (0.2 s) with the arm held static
        p.step1()
        # the part's weight, carried by the TCP body through the weld
        loads = {p.tcp_body[a]: (mass[a] * g, np.zeros(3), d.xipos[p.part_body[a]].copy()) for a in ARMS}
        p.apply(hold_torques(p, loads))
        p.step2()
    assert np.abs(p.qdot()).max() < 1e-3
    for a in ARMS:
        sid = m.site(f"{a}_ft_site").id
        r = d.site_xmat[sid].reshape(3, 3)
        # the weight m g (world), expressed in the sensor frame, and its moment about the sensor
        lever = d.xipos[p.part_body[a]] - d.site_xpos[sid]
        w = p.wrist_wrench(a)
        np.testing.assert_allclose(w[:3], r.T @ (mass[a] * g), atol=0.01 * mass[a] * 9.81)
        np.testing.assert_allclose(w[3:], r.T @ np.cross(lever, mass[a] * g), atol=0.01 * mass[a] * 9.81 * 0.2)


def pd_hold(p, q_ref, kp=400.0, kd=20.0):
    return p.data.qfrc_bias[p.dof_adr] + kp * (q_ref - p.q()) - kd * p.qdot()


def test_grasp_weld_holds_and_release_drops_the_part():
    p = Plant()
    q_ref = p.q()
    a = "left"
    tcp, part = p.tcp_body[a], p.part_body[a]

    def rel():
        return p.data.xpos[part] - p.data.xpos[tcp]

    r0 = rel()
    for _ in range(400):
        p.step1()
        p.apply(pd_hold(p, q_ref), (GRIPPER_CLOSED, GRIPPER_CLOSED))
        p.step2()
    assert p.holding(a)
    assert np.linalg.norm(rel() - r0) < 1e-3
    z_before = p.data.xpos[part][2]
    for _ in range(300):  # 0.15 s of free fall: ~0.11 m
        p.step1()
        p.apply(pd_hold(p, q_ref), (GRIPPER_OPEN, GRIPPER_CLOSED))
        p.step2()
    assert not p.holding(a)
    assert p.state().gripper_state[0] == GRIPPER_OPEN
    assert p.data.xpos[part][2] < z_before - 0.08
    assert p.holding("right")
    # re-closing out of reach grasps nothing
    p.step1()
    p.apply(pd_hold(p, q_ref), (GRIPPER_CLOSED, GRIPPER_CLOSED))
    p.step2()
    assert p.state().gripper_state[0] == GRIPPER_CLOSED and not p.holding(a)


def test_scripted_operator_push_moves_the_compliant_arm():
    seg = Segment(t0=0.0, t1=0.3, arm="left", wrench=[20.0, 0, 0, 0, 0, 0], ramp=0.05)
    assert seg.value(0.025)[0] == pytest.approx(10.0)
    assert seg.value(0.15)[0] == pytest.approx(20.0)
    assert seg.value(0.31)[0] == 0.0
    p = Plant(PlantConfig(grasped=(False, False)), operator=OperatorProfile([seg]))
    q_ref = p.q()
    x0 = {a: p.data.xpos[p.tcp_body[a]].copy() for a in ARMS}
    for _ in range(400):
        p.step1()
        p.apply(pd_hold(p, q_ref, kp=100.0, kd=10.0))
        p.step2()
    dx = p.data.xpos[p.tcp_body["left"]] - x0["left"]
    assert dx[0] > 0.005  # pushed along +x
    # the right arm only feels it through the torso
    assert np.linalg.norm(p.data.xpos[p.tcp_body["right"]] - x0["right"]) < 0.3 * np.linalg.norm(dx)
    prof = OperatorProfile.from_json({"segments": [{"t0": 0, "t1": 1, "arm": "right", "wrench": [0, 0, 1, 0, 0, 0]}]})
    assert prof.wrenches(0.5)["right"][2] == pytest.approx(1.0)


def place_parts(p, pose_a, inserted: float, tilt_deg=0.0):
    """Put A at pose_a (pos, quat) and B coaxial with its tip ``inserted`` below A's mouth."""
    d = p.data
    pa, qa = pose_a
    adr = p.part_qadr["left"]
    d.qpos[adr : adr + 3] = pa
    d.qpos[adr + 3 : adr + 7] = qa
    ra = np.zeros(9)
    mujoco.mju_quat2Mat(ra, np.asarray(qa, float))
    za = ra.reshape(3, 3)[:, 2]
    qflip = np.zeros(4)
    mujoco.mju_mulQuat(qflip, np.asarray(qa, float), np.array([0.0, 1.0, 0.0, 0.0]))  # B's z = -A's z
    qt = np.zeros(4)
    mujoco.mju_axisAngle2Quat(qt, ra.reshape(3, 3)[:, 0], math.radians(tilt_deg))
    qb = np.zeros(4)
    mujoco.mju_mulQuat(qb, qt, qflip)
    adr = p.part_qadr["right"]
    d.qpos[adr : adr + 3] = np.asarray(pa) - inserted * za
    d.qpos[adr + 3 : adr + 7] = qb
    d.qvel[:] = 0
    mujoco.mj_forward(p.model, d)


def test_latch_joins_the_tubes_once_inserted_and_the_joined_tube_seats_on_the_pedestal():
    p = Plant(PlantConfig(grasped=(False, False)))
    sp = p.cfg.scene
    q_ref = p.q()
    seat_p, seat_q = sp.seated_pose_a()
    # joined tube, 5 mm above its seat, coaxial with the peg, B fully inserted into A's top
    place_parts(p, (seat_p + np.array([0, 0, 0.005]), seat_q), inserted=sp.depth)
    assert p.insertion().success
    for _ in range(1200):  # 0.6 s: latch, fall onto the peg, settle
        p.step1()
        p.apply(pd_hold(p, q_ref))
        p.step2()
    assert p.latched
    ins = p.insertion()
    assert ins.depth_ratio > 0.95 and ins.misalignment_deg < 1.0  # still joined
    seat = p.seat()
    assert seat.success, seat
    assert abs(seat.height_error) < 0.003
    assert p.contacts.peak_between("pedestal", "tube_a") > 1.0


@pytest.mark.parametrize("offset, seats", [(0.006, True), (0.025, False)])
def test_the_peg_tip_guides_small_offsets_and_a_misplaced_tube_does_not_seat(offset, seats):
    p = Plant(PlantConfig(grasped=(False, False)))
    sp = p.cfg.scene
    q_ref = p.q()
    seat_p, seat_q = sp.seated_pose_a()
    # released 45 mm above its seat (A's bottom above the peg tip), `offset` off the peg axis
    place_parts(p, (seat_p + np.array([offset, 0, 0.045]), seat_q), inserted=sp.depth)
    for _ in range(1400):
        p.step1()
        p.apply(pd_hold(p, q_ref))
        p.step2()
    seat = p.seat()
    assert seat.success == seats, seat


def test_wrong_sequence_number_is_detected():
    p = Plant(PlantConfig(grasped=(False, False)))
    sent = []

    def publish(st):
        sent.append(st.seq)

    def answer(seq):
        c = PlantCommand()
        c.seq = seq
        c.layout_version = LAYOUT_VERSION
        c.n_joints = p.n
        for i, t in enumerate(p.data.qfrc_bias[p.dof_adr]):
            c.tau[i] = t
        return c

    for _ in range(3):
        p.lockstep_tick(publish, answer)
    assert sent == [0, 1, 2] and p.seq == 3

    def stale(seq):
        return answer(seq - 1)

    with pytest.raises(SequenceError) as e:
        p.lockstep_tick(publish, stale)
    assert e.value.expected == 3 and e.value.got == 2
    bad = answer(p.seq)
    bad.tau[4] = float("nan")
    with pytest.raises(CommandError):
        p.apply_command(bad)
    old = answer(p.seq)
    old.layout_version = LAYOUT_VERSION - 1
    with pytest.raises(CommandError):
        p.apply_command(old)
    odd = answer(p.seq)
    odd.gripper_cmd[1] = 5
    with pytest.raises(CommandError):
        p.apply_command(odd)


def test_torque_beyond_the_effort_limit_is_clamped_and_counted():
    p = Plant(PlantConfig(grasped=(False, False)))
    tau = np.zeros(15)
    tau[1] = 500.0  # left_joint_1: 176 N m
    p.step(tau)
    assert p.data.ctrl[p.act_id[1]] == pytest.approx(176.0)
    assert p.limits.torque_violations == 1 and not p.limits.ok


def test_velocity_limits_come_from_the_urdf_and_are_monitored(free_plant):
    root = ET.parse(DEFAULT_URDF).getroot()
    vel = {j.get("name"): float(j.find("limit").get("velocity")) for j in root.iter("joint") if j.get("type") == "revolute"}
    np.testing.assert_allclose(free_plant.qdot_limit, [vel[n] for n in JOINT_NAMES])
    p = Plant(PlantConfig(grasped=(False, False)))
    for _ in range(600):  # zero torque: the arms fall fast
        p.step(np.zeros(15))
    assert p.limits.max_velocity_ratio > 0.5


def test_robot_collides_with_the_scene_but_not_with_itself():
    p = Plant(PlantConfig(grasped=(False, False)))
    m = p.model
    robot_geoms = [g for g in range(m.ngeom) if m.body(m.geom_bodyid[g]).name.startswith(("left_", "right_", "torso"))
                   and m.geom_contype[g] != 0]
    assert robot_geoms  # the URDF's link primitives collide
    for _ in range(1600):  # 0.8 s falling with zero torque onto the table / pedestal
        p.step(np.zeros(15))
    hits = {k for k in p.contacts.peak if any(b.startswith(("left_link", "right_link")) for b in k)}
    assert hits, p.contacts.peak
    for a, b in hits:  # never a robot-robot pair
        assert not (a.startswith(("left_", "right_", "torso")) and b.startswith(("left_", "right_", "torso")))


def test_robot_pushes_tube_b_home_into_tube_a_and_the_latch_snaps():
    """Plant feasibility with the robot in the loop: from the default start (tubes coaxial, 50 mm
    apart), a Cartesian impedance on the right TCP (1500 N/m, 60 N m/rad, target 105 mm along
    +y) inserts B into A held by the left arm (joint PD); the latch snaps at the stop."""
    p = Plant()
    m, d = p.model, p.data
    q_ref = p.q()
    tcp = p.tcp_body["right"]
    x0, r0 = d.xpos[tcp].copy(), d.xmat[tcp].reshape(3, 3).copy()
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for k in range(4000):
        t = k * m.opt.timestep
        p.step1()
        loads = {p.tcp_body[a]: (m.body_subtreemass[p.part_body[a]] * np.array([0, 0, -9.81]), np.zeros(3),
                                 d.xipos[p.part_body[a]].copy()) for a in ARMS}
        tau = hold_torques(p, loads) + 200.0 * (q_ref - p.q()) - 20.0 * p.qdot()
        mujoco.mj_jacBody(m, d, jp, jr, tcp)
        r = d.xmat[tcp].reshape(3, 3)
        x_d = x0 + np.array([0.0, 0.105 * min(1.0, t / 1.5), 0.0])
        f = 1500.0 * (x_d - d.xpos[tcp]) - 80.0 * (jp @ d.qvel)
        mom = 60.0 * 0.5 * sum(np.cross(r[:, i], r0[:, i]) for i in range(3)) - 3.0 * (jr @ d.qvel)
        jt = np.vstack([jp, jr])[:, p.dof_adr].T @ np.concatenate([f, mom])
        right = slice(8, 15)
        tau[right] = hold_torques(p, loads)[right] + jt[right] - 2.0 * p.qdot()[right]
        p.apply(tau, (GRIPPER_CLOSED, GRIPPER_CLOSED))
        p.step2()
    ins = p.insertion()
    assert ins.success and ins.depth_ratio > 0.99 and ins.misalignment_deg < 1.0, ins
    assert p.latched
    assert p.limits.ok
    assert 1.0 < p.contacts.peak_between("tube_a", "tube_b") < 200.0

"""Seeded scene randomisation (``pbd_sim.randomise``): deterministic draws within their ranges, a
zero range is today's scene, and the plant built from a draw has the drawn geometry, friction
and holds (measured on the compiled model, not from the formulas that set them)."""

import json
import math
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from pbd_sim.__main__ import main, peak_force_times, peak_forces
from pbd_sim.ground_truth import ContactMonitor
from pbd_sim.plant import ARMS, Plant, PlantConfig, _pose_inv_mul, default_hold
from pbd_sim.randomise import CLEARANCE_MAX, FRICTION_MAX, Ranges, sample
from pbd_sim.scene import PEDESTAL, TUBE_A, TUBE_B, SceneParams

SIM = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOMINAL = SceneParams()
#: wider than the defaults, so that every drawn value is far from its nominal one
WIDE = Ranges(grasp_lateral=0.003, grasp_axial=0.004, grasp_tilt_deg=1.5, pedestal_xy=0.008,
              friction=(0.45, 0.5), clearance=(0.0012, 0.0013))


def model_bytes(m: mujoco.MjModel) -> bytes:
    buf = np.zeros(mujoco.mj_sizeModel(m), np.uint8)
    mujoco.mj_saveModel(m, None, buf)
    return buf.tobytes()


def hold_offset(hold, nominal):
    """The offset (translation, rotation as axis * angle) that takes ``nominal`` to ``hold``,
    both part poses in the TCP frame: hold = offset * nominal."""
    q_nom_inv = np.zeros(4)
    mujoco.mju_negQuat(q_nom_inv, np.asarray(nominal.quat, float))
    q_off = np.zeros(4)
    mujoco.mju_mulQuat(q_off, np.asarray(hold.quat, float), q_nom_inv)
    rotated = np.zeros(3)
    mujoco.mju_rotVecQuat(rotated, np.asarray(nominal.pos, float), q_off)
    rotvec = np.zeros(3)
    mujoco.mju_quat2Vel(rotvec, q_off, 1.0)
    return np.asarray(hold.pos) - rotated, rotvec


def test_the_same_seed_gives_the_same_draw():
    assert sample(42) == sample(42)
    assert sample(42, WIDE).as_dict() == sample(42, Ranges.from_dict(WIDE.as_dict())).as_dict()
    assert json.loads(json.dumps(sample(42).as_dict())) == sample(42).as_dict()


def test_different_seeds_give_different_draws():
    draws = [sample(s) for s in range(50)]
    for field in ("friction", "clearance", "pedestal_offset"):
        assert len({getattr(d, field) for d in draws}) == len(draws), field
    for i in range(2):
        assert len({d.grasp[i] for d in draws}) == len(draws)
    assert sample(0).grasp[0] != sample(0).grasp[1]  # the hands get their own draws


@pytest.mark.parametrize("ranges", [Ranges(), WIDE], ids=["default", "wide"])
def test_every_drawn_value_is_within_its_range_and_the_range_is_used(ranges):
    draws = [sample(s, ranges) for s in range(200)]
    cfg = PlantConfig()

    def spans(values, lo, hi):
        """All within [lo, hi], reaching within 10 % of both ends."""
        v = np.asarray(values)
        tol = 0.1 * (hi - lo)
        return v.min() >= lo and v.max() <= hi and v.min() < lo + tol and v.max() > hi - tol

    g = ranges.grasp_lateral, ranges.grasp_axial
    for i, arm in enumerate(ARMS):
        offsets = [d.grasp[i] for d in draws]
        assert spans([o.axial for o in offsets], -g[1], g[1])
        assert spans([o.lateral[0] for o in offsets], -g[0], g[0])
        assert spans([o.lateral[1] for o in offsets], -g[0], g[0])
        assert spans([o.tilt_deg for o in offsets], 0.0, ranges.grasp_tilt_deg)
        assert spans([o.tilt_axis_deg for o in offsets], 0.0, 360.0)
        # the holds the plant gets carry exactly these offsets
        for d, o in zip(draws, offsets):
            shift, rotvec = hold_offset(d.apply(cfg).hold(arm), cfg.hold(arm))
            np.testing.assert_allclose(shift, [o.axial, *o.lateral], atol=1e-12)
            assert math.degrees(np.linalg.norm(rotvec)) == pytest.approx(o.tilt_deg, abs=1e-9)
            assert abs(rotvec[0]) < 1e-12  # about an axis across the tube axis (TCP x)
    h = ranges.pedestal_xy
    assert spans([d.pedestal_offset[0] for d in draws], -h, h)
    assert spans([d.pedestal_offset[1] for d in draws], -h, h)
    assert spans([d.friction for d in draws], *ranges.friction)
    assert spans([d.clearance for d in draws], *ranges.clearance)


def test_zero_ranges_reproduce_the_default_scene():
    default = Plant()
    for seed in (0, 7):
        p = Plant(sample(seed, Ranges.zero()).apply(PlantConfig()))
        assert p.holds == default.holds
        assert model_bytes(p.model) == model_bytes(default.model)  # includes the grasp welds
        for field in ("qpos", "qvel", "xpos", "xquat", "eq_active"):
            assert np.array_equal(getattr(p.data, field), getattr(default.data, field)), field
    # the comparison sees a randomised scene
    assert model_bytes(Plant(sample(0).apply(PlantConfig())).model) != model_bytes(default.model)


@pytest.fixture(scope="module")
def drawn():
    d = sample(3, WIDE)
    return d, Plant(d.apply(PlantConfig()))


def radial_hits(plant, body, z, r0=0.0, n=1024):
    """Distances along ``n`` rays across the body's axis at height ``z`` (body frame): outwards
    from the axis (``r0`` 0) or inwards from radius ``r0``; each must hit a geom of ``body``."""
    m, d = plant.model, plant.data
    bid = m.body(body).id
    rot = d.xmat[bid].reshape(3, 3)
    geomid = np.zeros(1, np.int32)
    hits = []
    for th in np.linspace(0.0, 2 * math.pi, n, endpoint=False):
        radial = np.array([math.cos(th), math.sin(th), 0.0])
        start = np.array([0.0, 0.0, z]) + r0 * radial
        direction = -radial if r0 > 0 else radial
        dist = mujoco.mj_ray(m, d, d.xpos[bid] + rot @ start, rot @ direction, None, 1, -1, geomid)
        assert dist > 0 and m.geom_bodyid[geomid[0]] == bid, (th, dist, geomid)
        hits.append(dist)
    return np.array(hits)


def test_the_plant_has_the_drawn_clearance(drawn):
    d, p = drawn
    assert abs(d.clearance - NOMINAL.clearance) > 1e-4
    z = -0.5 * NOMINAL.depth  # inside the socket, between the mouth and the stop ring
    r_bore = radial_hits(p, TUBE_A, z).min()  # inscribed radius of the bore
    r0 = 0.03  # rays from 30 mm off B's axis towards it, near its tip
    r_b = r0 - radial_hits(p, TUBE_B, -0.02, r0=r0).min()  # B's outer radius
    assert r_b == pytest.approx(NOMINAL.r_b, abs=1e-6)
    assert 2 * (r_bore - r_b) == pytest.approx(d.clearance, abs=2e-6)


def test_the_plant_has_the_drawn_pedestal_position_and_friction(drawn):
    d, p = drawn
    m, data = p.model, p.data
    expected = np.asarray(NOMINAL.pedestal_pos) + d.pedestal_offset
    assert np.linalg.norm(expected - NOMINAL.pedestal_pos) > 1e-3
    ped = m.body(PEDESTAL).id
    np.testing.assert_allclose(data.xpos[ped][:2], expected, atol=1e-12)
    np.testing.assert_allclose(data.geom_xpos[m.geom(f"{PEDESTAL}_peg").id][:2], expected, atol=1e-12)
    np.testing.assert_allclose(data.site_xpos[m.site(f"{PEDESTAL}_top").id][:2], expected, atol=1e-12)
    assert abs(d.friction - NOMINAL.friction) > 0.1
    for body in (TUBE_A, TUBE_B, PEDESTAL):
        geoms = np.flatnonzero(m.geom_bodyid == m.body(body).id)
        assert geoms.size and np.all(m.geom_friction[geoms, 0] == d.friction), body


def test_the_parts_start_at_the_drawn_hold(drawn):
    d, p = drawn
    cfg = d.apply(PlantConfig())
    p.reset()
    data = p.data
    for i, arm in enumerate(ARMS):
        assert p.holding(arm)
        tcp, part = p.tcp_body[arm], p.part_body[arm]
        pos, quat = _pose_inv_mul(data.xpos[tcp], data.xquat[tcp], data.xpos[part], data.xquat[part])
        hold = cfg.holds[i]
        np.testing.assert_allclose(pos, hold.pos, atol=1e-9)
        assert min(np.abs(quat - hold.quat).max(), np.abs(quat + hold.quat).max()) < 1e-9
        length = NOMINAL.length_a if arm == "left" else NOMINAL.length_b
        assert np.linalg.norm(pos - default_hold(length).pos) > 1e-3  # not the default hold


@pytest.mark.parametrize("text, field", [
    ('{"grasp_offset": 0.001}', "grasp_offset"),
    ('{"grasp_lateral": -0.001}', "grasp_lateral"),
    ('{"grasp_axial": NaN}', "grasp_axial"),
    ('{"pedestal_xy": Infinity}', "pedestal_xy"),
    ('{"grasp_tilt_deg": "1"}', "grasp_tilt_deg"),
    ('{"grasp_tilt_deg": 3.0}', "grasp_tilt_deg"),
    ('{"pedestal_xy": 0.02}', "pedestal_xy"),
    ('{"friction": []}', "friction"),
    ('{"friction": 0.3}', "friction"),
    ('{"friction": [0.5, 0.2]}', "friction"),
    ('{"friction": [0.0, 0.3]}', "friction"),
    ('{"friction": [0.3, 1.2]}', "friction"),
    ('{"clearance": [-0.0001, 0.001]}', "clearance"),
    ('{"clearance": [0.0, 0.001]}', "clearance"),
    ('{"clearance": [0.001, 0.002]}', "clearance"),
    ('[0.001]', "ranges"),
])
def test_bad_ranges_are_rejected_naming_the_field(text, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        Ranges.from_json(text)


def test_ranges_file_keys_and_bounds():
    r = Ranges.from_json('{"clearance": [0.0009, 0.0011]}')
    assert r.clearance == (0.0009, 0.0011) and r.friction == Ranges().friction  # missing keys: defaults
    assert Ranges.from_dict(Ranges().as_dict()) == Ranges()
    assert 1.3e-3 < CLEARANCE_MAX < 1.4e-3 and FRICTION_MAX == 1.0
    with pytest.raises(ValueError, match="^seed: "):
        sample(-1)


def test_cli_rejects_ranges_without_a_seed(tmp_path, capsys):
    ranges = tmp_path / "ranges.json"
    ranges.write_text("{}")
    quick = ["--connect-timeout", "0.01", "--duration", "0.001"]  # should it run after all
    with pytest.raises(SystemExit) as e:
        main(["--randomise-ranges", str(ranges), *quick])
    assert e.value.code == 2 and "--randomise" in capsys.readouterr().err
    ranges.write_text('{"friction": [0.5, 0.2]}')
    with pytest.raises(SystemExit) as e:
        main(["--randomise", "1", "--randomise-ranges", str(ranges), *quick])
    assert e.value.code == 2 and "friction" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--randomise", "one", *quick])


def test_peak_forces_of_the_two_insertions():
    m = Plant().model
    for geom in (f"{PEDESTAL}_block", f"{PEDESTAL}_peg"):  # the pedestal pairs cover the peg
        assert m.body(m.geom_bodyid[m.geom(geom).id]).name == PEDESTAL
    contacts = ContactMonitor(m)
    contacts.peak = {(TUBE_A, TUBE_B): 12.345, (PEDESTAL, TUBE_A): 3.0, (PEDESTAL, TUBE_B): 7.5,
                     ("table", TUBE_A): 99.0, ("right_tcp", TUBE_B): 50.0}
    assert peak_forces(contacts) == {"relative_insertion": 12.35, "relative_with_latch": 12.35,
                                     "absolute_insertion": 7.5, "absolute_with_release": 7.5}
    # latched: the relative insertion's peak is the one before the snap; released: the
    # absolute insertion's the one before the hands let go
    assert peak_forces(contacts, {(TUBE_A, TUBE_B): 4.0}, {(PEDESTAL, TUBE_A): 2.5, (PEDESTAL, TUBE_B): 1.0}) == {
        "relative_insertion": 4.0, "relative_with_latch": 12.35, "absolute_insertion": 2.5,
        "absolute_with_release": 7.5}
    contacts.peak = {(PEDESTAL, TUBE_A): 3.0}
    assert peak_forces(contacts) == {"relative_insertion": 0.0, "relative_with_latch": 0.0,
                                     "absolute_insertion": 3.0, "absolute_with_release": 3.0}
    # and when each peak happened (the larger pedestal pair's; None: no such contact)
    contacts.peak = {(TUBE_A, TUBE_B): 12.345, (PEDESTAL, TUBE_A): 3.0, (PEDESTAL, TUBE_B): 7.5}
    contacts.peak_time = {(TUBE_A, TUBE_B): 4.2, (PEDESTAL, TUBE_A): 6.0, (PEDESTAL, TUBE_B): 6.5}
    assert peak_force_times(contacts, {(TUBE_A, TUBE_B): 3.9}) == {
        "relative_insertion": 3.9, "relative_with_latch": 4.2, "absolute_insertion": 6.5,
        "absolute_with_release": 6.5}
    # released: the larger pedestal pair then (tube A's), at the time the monitor had for it
    assert peak_force_times(contacts, None, {(PEDESTAL, TUBE_A): 5.9, (PEDESTAL, TUBE_B): 5.0},
                            {(PEDESTAL, TUBE_A): 2.5, (PEDESTAL, TUBE_B): 1.0})["absolute_insertion"] == 5.9
    contacts.peak, contacts.peak_time = {}, {}
    assert peak_force_times(contacts) == {"relative_insertion": None, "relative_with_latch": None,
                                          "absolute_insertion": None, "absolute_with_release": None}


def run_cli(prefix, *args):
    """The plant without a controller: it gives up at once and prints its summary."""
    r = subprocess.run([sys.executable, "-m", "pbd_sim", "--prefix", prefix, "--duration", "0.01",
                        "--connect-timeout", "0.1", *args], cwd=SIM, capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_cli_summary_reports_the_scene_and_the_peak_forces(prefix, tmp_path):
    ranges = tmp_path / "ranges.json"
    ranges.write_text(json.dumps(WIDE.as_dict()))
    s = run_cli(prefix, "--randomise", "5", "--randomise-ranges", str(ranges))
    draw = sample(5, WIDE)
    assert s["scene"] == json.loads(json.dumps(draw.as_dict()))
    assert s["peak_force"] == {"relative_insertion": 0.0, "relative_with_latch": 0.0, "absolute_insertion": 0.0,
                               "absolute_with_release": 0.0}
    assert s["peak_force_time"] == {"relative_insertion": None, "relative_with_latch": None,
                                    "absolute_insertion": None, "absolute_with_release": None} and s["latched_at"] is None
    assert {"insertion", "seat", "peak_contact_force", "limits", "final_q", "fixture"} <= set(s)
    nominal = run_cli(prefix + "-n")
    assert nominal["scene"] is None
    # no tick ran: the ground truth is that of the start, in the drawn scene (holds, pedestal)
    p = Plant(draw.apply(PlantConfig()))
    ins, seat = p.insertion(), p.seat()
    start = {"misalignment_deg": round(ins.misalignment_deg, 3), "lateral_error": round(seat.lateral_error, 5)}
    assert {"misalignment_deg": s["insertion"]["misalignment_deg"], "lateral_error": s["seat"]["lateral_error"]} == start
    assert nominal["insertion"]["misalignment_deg"] != start["misalignment_deg"]
    assert nominal["seat"]["lateral_error"] != start["lateral_error"]


def test_the_release_snapshot_is_taken_when_both_hands_have_let_go():
    from pbd_sim.wire import GRIPPER_OPEN
    plant = Plant()
    assert plant.holding("left") and plant.holding("right") and plant.peak_at_release is None
    plant.contacts.peak = {(PEDESTAL, TUBE_A): 4.0}
    plant.set_gripper("left", GRIPPER_OPEN)
    assert plant.peak_at_release is None  # the right hand still holds its part
    plant.set_gripper("right", GRIPPER_OPEN)
    assert plant.peak_at_release == {(PEDESTAL, TUBE_A): 4.0}
    plant.contacts.peak = {(PEDESTAL, TUBE_A): 40.0}  # the tube settling afterwards
    assert peak_forces(plant.contacts, None, plant.peak_at_release)["absolute_insertion"] == 4.0
    plant.reset()
    assert plant.peak_at_release is None

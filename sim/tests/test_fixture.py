"""The calibration fixture: a plate on a slide joint with a known spring, off to the side of the
task, that only the tubes touch; its displacement under a known force is F / k."""

import mujoco
import numpy as np
import pytest

from pbd_sim import scene, scripted
from pbd_sim.quaternion import rotation_error
from pbd_sim.plant import Plant, PlantConfig

STIFFNESSES = (scene.FIXTURE_STIFFNESS_SOFT, scene.FIXTURE_STIFFNESS_STIFF)


def _hold(plant):
    """Gravity (and load) compensation with a joint PD: the robot stays put."""
    q0 = plant.q()
    carried = {a: [plant.part_body[a]] for a in ("left", "right")}
    return lambda: scripted.load_compensation(plant, carried) + 300.0 * (q0 - plant.q()) - 20.0 * plant.qdot()


def test_disabled_fixture_adds_nothing():
    off = Plant(PlantConfig(fixture_stiffness=None))
    on = Plant(PlantConfig())
    assert off.fixture() is None and off.fixture_body is None
    assert on.model.nbody == off.model.nbody + 1 and on.model.nv == off.model.nv + 1
    names = [off.model.body(i).name for i in range(off.model.nbody)]
    assert scene.FIXTURE not in names
    # every existing body, joint and dof keeps its id and address
    assert [on.model.body(i).name for i in range(off.model.nbody)] == names
    assert np.array_equal(on.qpos_adr, off.qpos_adr) and np.array_equal(on.dof_adr, off.dof_adr)


def test_fixture_does_not_change_the_existing_scene():
    """The same run with and without the fixture: the robot and parts move identically (the
    plate is a decoupled dof nothing touches)."""
    runs = []
    for k in (None, scene.FIXTURE_STIFFNESS_SOFT):
        p = Plant(PlantConfig(fixture_stiffness=k))
        hold = _hold(p)
        for i in range(400):
            tau = hold() + 3.0 * np.sin(0.01 * i + np.arange(15))
            p.step(tau, (1, 1))
        runs.append(p.data.qpos[: p.model.nq - (1 if k else 0)].copy())
    assert np.allclose(runs[0], runs[1], atol=1e-12, rtol=0)


def test_fixture_geometry_is_off_the_task_and_reachable_with_tube_b():
    f = scene.FIXTURE_DEFAULT
    c = np.asarray(f.centre)
    assert c[1] < -0.35  # clear of the task (y -0.2..0.35) and the pedestal
    assert np.allclose(f.axis, -np.asarray(f.normal)) and np.isclose(np.linalg.norm(f.axis), 1.0)
    plant = Plant()
    # the right TCP with B's axis (TCP x) along the push direction, tip 5 mm off the face
    grasp_to_tip = plant.holds["right"].pos[0]  # TCP to B's tip along TCP x
    tx = f.axis
    tz = np.array([0.0, 0.0, -1.0])
    r = np.column_stack([tx, np.cross(tz, tx), tz])
    p_tcp = f.face_point - (grasp_to_tip + 0.005) * tx
    q, err = scripted.ik_tcp(plant, "right", plant.q(), p_tcp, r)
    assert err < 1e-6
    plant.reset(q0=q)
    tip = plant.data.site_xpos[plant.model.site(f"{scene.TUBE_B}_tip").id]
    assert np.allclose(tip, f.face_point - 0.005 * tx, atol=1e-6)


@pytest.mark.parametrize("k", STIFFNESSES)
def test_known_force_on_the_plate_displaces_it_by_f_over_k(k):
    plant = Plant(PlantConfig(fixture_stiffness=k))
    hold = _hold(plant)
    force = 30.0
    plant.xfrc_base[plant.fixture_body, :3] = force * plant.cfg.fixture.axis
    for _ in range(1600):
        plant.step(hold(), (1, 1))
    fx = plant.fixture()
    assert fx.stiffness == k
    assert fx.displacement == pytest.approx(force / k, rel=0.05)
    assert fx.spring_force == pytest.approx(force, rel=0.05)
    assert abs(fx.velocity) < 1e-3 and fx.contact_force == 0.0


class _PushTip:
    """Right arm: a Cartesian spring that pulls the TCP to ``p_d`` (beyond the plate face, so
    tube B's tip presses into it); left arm and torso: joint PD."""

    def __init__(self, plant, p_d, r_d, k=1500.0):
        self.plant, self.p_d, self.r_d, self.k = plant, p_d, r_d, k
        self.hold = _hold(plant)
        m = plant.model
        self.jp, self.jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, r_d.flatten())
        self.q_d = q

    def __call__(self):
        p, m, d = self.plant, self.plant.model, self.plant.data
        tau = self.hold()
        b = p.tcp_body["right"]
        mujoco.mj_jacBody(m, d, self.jp, self.jr, b)
        f = self.k * (self.p_d - d.xpos[b]) - 80.0 * (self.jp @ d.qvel)
        mo = 60.0 * rotation_error(self.q_d, d.xquat[b]) - 3.0 * (self.jr @ d.qvel)
        jt = np.vstack([self.jp, self.jr])[:, p.dof_adr].T @ np.concatenate([f, mo])
        carried = {"right": [p.part_body["right"]]}
        comp = scripted.load_compensation(p, carried)
        tau[8:] = comp[8:] + jt[8:] - 2.0 * p.qdot()[8:]
        return tau


@pytest.mark.parametrize("k", STIFFNESSES)
def test_tube_b_tip_pushed_into_the_plate_compresses_the_spring(k):
    """The right arm pushes tube B's tip into the plate: the plate gives way, the contact force
    balances the spring (k x) and only tube B touches the plate."""
    plant = Plant(PlantConfig(fixture_stiffness=k))
    f = plant.cfg.fixture
    grasp_to_tip = plant.holds["right"].pos[0]
    tx, tz = f.axis, np.array([0.0, 0.0, -1.0])
    r = np.column_stack([tx, np.cross(tz, tx), tz])
    q, err = scripted.ik_tcp(plant, "right", plant.q(), f.face_point - (grasp_to_tip + 0.01) * tx, r)
    assert err < 1e-6
    plant.reset(q0=q)
    # the spring target 20 mm beyond the face: ~ k_arm * (20 mm - x) = k x at rest
    ctrl = _PushTip(plant, f.face_point - (grasp_to_tip - 0.02) * tx, r)
    for _ in range(3000):
        plant.step(ctrl(), (1, 1))
    fx = plant.fixture()
    assert fx.displacement > 0.0005
    assert fx.contact_force == pytest.approx(fx.spring_force, rel=0.1)
    d, m = plant.data, plant.model
    for i in range(d.ncon):
        c = d.contact[i]
        if plant.fixture_geom in (c.geom1, c.geom2):
            other = c.geom2 if c.geom1 == plant.fixture_geom else c.geom1
            assert m.geom_bodyid[other] == plant.part_body["right"]

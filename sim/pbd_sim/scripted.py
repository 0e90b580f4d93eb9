"""A scripted run of the whole assembly in the plant, from ground truth (not a controller).

It proves that the scene is solvable by this robot and exercises the success criteria of
docs/architecture.md section 10; it is test and reference material (e.g. a source of nominal paths), never
something the controller uses. Phases, from the default start (tubes in the hands, coaxial
along world y, 50 mm apart):

1. ``0 - 2.0 s`` insert: Cartesian impedance on the right TCP (1500 N/m, 60 N m/rad) pushes B
   105 mm along +y into A, which the left arm holds with a joint PD; the latch snaps at the stop;
2. ``2.0 s`` release B (right gripper opens);
3. ``2.2 - 4.0 s`` carry: the left arm moves (joint-space minimum-jerk, PD + gravity and load
   compensation) to a pose 110 mm above the seat with the joined tube vertical (IK on the model);
4. ``4.0 - 4.6 s`` over the peg, ``4.6 - 5.4 s`` down onto the peg (its rounded tip guides);
5. ``5.6 s`` release A; the tube settles on the pedestal.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from .plant import Plant

GRAVITY = np.array([0.0, 0.0, -9.81])


def _min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def ik_tcp(plant: Plant, arm: str, q: np.ndarray, p_target, r_target, iters: int = 400) -> tuple[np.ndarray, float]:
    """Damped least-squares IK of one arm's TCP (torso fixed) on a scratch MjData."""
    m = plant.model
    dd = mujoco.MjData(m)
    dd.qpos[:] = plant.data.qpos
    q = np.array(q, float)
    cols = list(range(1, 8)) if arm == "left" else list(range(8, 15))
    b = plant.tcp_body[arm]
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    err = np.inf
    for _ in range(iters):
        dd.qpos[plant.qpos_adr] = q
        mujoco.mj_kinematics(m, dd)
        mujoco.mj_comPos(m, dd)
        mujoco.mj_jacBody(m, dd, jp, jr, b)
        r = dd.xmat[b].reshape(3, 3)
        e = np.concatenate([np.asarray(p_target) - dd.xpos[b], 0.5 * sum(np.cross(r[:, i], r_target[:, i]) for i in range(3))])
        err = float(np.linalg.norm(e))
        j = np.vstack([jp, jr])[:, plant.dof_adr][:, cols]
        q[cols] += 0.5 * (j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(6), e))
        q = np.clip(q, plant.q_lo * 0.95, plant.q_hi * 0.95)
    return q, err


def load_compensation(plant: Plant, carried: dict[str, list[int]]) -> np.ndarray:
    """Gravity + Coriolis torques of the robot plus the weight of the bodies each hand carries."""
    m, d = plant.model, plant.data
    qf = np.zeros(m.nv)
    for arm, bodies in carried.items():
        if not bodies:
            continue
        mass = sum(m.body_mass[b] for b in bodies)
        com = sum(m.body_mass[b] * d.xipos[b] for b in bodies) / mass
        mujoco.mj_applyFT(m, d, mass * GRAVITY, np.zeros(3), com, plant.tcp_body[arm], qf)
    return d.qfrc_bias[plant.dof_adr] - qf[plant.dof_adr]


@dataclasses.dataclass
class ScriptResult:
    inserted_at_release: bool  #: insertion success when B was released
    latched: bool
    ik_error: float


def run_assembly(plant: Plant, duration: float = 6.5) -> ScriptResult:
    """Runs the scripted assembly on ``plant`` (fresh from :meth:`Plant.reset`)."""
    m, d = plant.model, plant.data
    sp = plant.cfg.scene
    dt = m.opt.timestep
    q0 = plant.q()
    a_body, b_body = plant.part_body["left"], plant.part_body["right"]
    tcp_r = plant.tcp_body["right"]
    x0, r0 = d.xpos[tcp_r].copy(), d.xmat[tcp_r].reshape(3, 3).copy()
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    # left TCP for a vertical joined tube: TCP x (the tube axis) up, approaching along +x
    tx, tz = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    r_place = np.column_stack([tx, np.cross(tz, tx), tz])
    grasp_to_bottom = sp.length_a - plant.holds["left"].pos[0]  # TCP above A's bottom
    above = np.array([sp.pedestal_pos[0], sp.pedestal_pos[1], sp.pedestal_top_z + grasp_to_bottom + 0.05])
    high, down = above + np.array([0, 0, 0.06]), above - np.array([0, 0, 0.05])
    grip = [1, 1]
    plan = None
    q_right_hold = q0
    result = ScriptResult(False, False, 0.0)
    for k in range(int(round(duration / dt))):
        t = k * dt
        plant.step1()
        if t < 2.0:
            carried = {"left": [a_body], "right": [b_body]}
            comp = load_compensation(plant, carried)
            tau = comp + 300.0 * (q0 - plant.q()) - 30.0 * plant.qdot()
            mujoco.mj_jacBody(m, d, jp, jr, tcp_r)
            r = d.xmat[tcp_r].reshape(3, 3)
            x_d = x0 + np.array([0.0, 0.105 * min(1.0, t / 1.5), 0.0])
            f = 1500.0 * (x_d - d.xpos[tcp_r]) - 80.0 * (jp @ d.qvel)
            mom = 60.0 * 0.5 * sum(np.cross(r[:, i], r0[:, i]) for i in range(3)) - 3.0 * (jr @ d.qvel)
            jt = np.vstack([jp, jr])[:, plant.dof_adr].T @ np.concatenate([f, mom])
            tau[8:] = comp[8:] + jt[8:] - 2.0 * plant.qdot()[8:]
            q_right_hold = plant.q()
        else:
            if plan is None:
                result.inserted_at_release = plant.insertion().success
                result.latched = plant.latched
                grip = [1, 0]
                q_start = plant.q()
                q_high, e0 = ik_tcp(plant, "left", q_start, high, r_place)
                q_above, e1 = ik_tcp(plant, "left", q_high, above, r_place)
                q_down, e2 = ik_tcp(plant, "left", q_above, down, r_place)
                result.ik_error = max(e0, e1, e2)
                plan = (q_start, q_high, q_above, q_down)
            q_start, q_high, q_above, q_down = plan
            if t < 4.0:
                q_d = q_start + (q_high - q_start) * _min_jerk((t - 2.2) / 1.8)
            elif t < 4.6:
                q_d = q_high + (q_above - q_high) * _min_jerk((t - 4.0) / 0.6)
            elif t < 5.4:
                q_d = q_above + (q_down - q_above) * _min_jerk((t - 4.6) / 0.8)
            else:
                q_d = q_down
            if t > 5.6:
                grip = [0, 0]
            q_d = q_d.copy()
            q_d[0] = 0.0
            q_d[8:] = q_right_hold[8:]
            carried = {"left": [a_body, b_body]} if grip[0] else {}
            tau = load_compensation(plant, carried) + 400.0 * (q_d - plant.q()) - 40.0 * plant.qdot()
        plant.apply(tau, grip)
        plant.step2()
    return result

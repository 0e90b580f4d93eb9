"""Robot-free insertion experiments: tube A fixed, tube B driven by a compliant "hand".

The hand is a Cartesian impedance (spring-damper on position and orientation, plus gravity
compensation) applied to B's body as an external wrench each step, i.e. what an impedance
controlled robot holding B would do. It is the physics check of the scene's contact tuning,
independent of the robot model.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from . import ground_truth as gt
from .quaternion import from_axis_angle
from .scene import TUBE_A, TUBE_B, SceneParams, parts_spec


@dataclasses.dataclass
class Hand:
    """Cartesian impedance acting on one free body, applied as ``xfrc_applied``:
    ``F = K (p_d - p) - D v + m g`` and, per principal axis of the body,
    ``M_i = K_i e_i - D_i w_i`` with ``K_i = min(k_rot, I_i w_max^2)`` and critical damping
    ``D_i = 2 sqrt(K_i I_i)``, so the explicit coupling stays stable at the 0.5 ms step even about
    the tube's own axis (whose inertia is tiny)."""

    k_pos: float = 2000.0
    d_pos: float = 40.0
    k_rot: float = 30.0
    w_max: float = 300.0  #: bound on the rotational natural frequency [rad/s]

    def wrench(self, model, data, bid: int, p_d, q_d) -> np.ndarray:
        p_frame = data.xpos[bid]
        v6 = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, bid, v6, 0)  # world frame
        w, v = v6[:3], v6[3:]
        f = self.k_pos * (np.asarray(p_d) - p_frame) - self.d_pos * v
        f = f - model.body_subtreemass[bid] * model.opt.gravity
        dq = np.zeros(4)
        qc = np.zeros(4)
        mujoco.mju_negQuat(qc, data.xquat[bid])
        mujoco.mju_mulQuat(dq, np.asarray(q_d, float), qc)
        rv = np.zeros(3)
        mujoco.mju_quat2Vel(rv, dq, 1.0)  # rotation vector of q_d * conj(q), world frame
        r_i = data.ximat[bid].reshape(3, 3)  # principal inertia frame
        inertia = model.body_inertia[bid]
        k = np.minimum(self.k_rot, inertia * self.w_max**2)
        dmp = 2.0 * np.sqrt(k * inertia)
        tq = r_i @ (k * (r_i.T @ rv) - dmp * (r_i.T @ w))
        return np.concatenate([f, tq])


@dataclasses.dataclass
class InsertionRun:
    final: gt.InsertionResult
    max_depth: float
    peak_force: float
    max_penetration: float
    min_misalignment_deg: float
    steps: int
    wall_s: float


def run_insertion(
    tilt_deg: float = 0.0,
    lateral: float = 0.0,
    duration: float = 2.0,
    speed: float = 0.05,
    overshoot: float = 0.02,
    params: SceneParams | None = None,
    hand: Hand | None = None,
) -> InsertionRun:
    """Start B's tip 10 mm above A's mouth, tilted by ``tilt_deg`` about x and offset by
    ``lateral`` along y, and move the hand's target down A's axis at ``speed`` to ``overshoot``
    beyond the stop (the hand's orientation target keeps the tilt)."""
    import time

    p = params or SceneParams()
    hand = hand or Hand()
    a_mouth = np.array([0.0, 0.0, 0.3])
    spec = parts_spec(p, a_pos=tuple(a_mouth))
    model = spec.compile()
    data = mujoco.MjData(model)
    bid = model.body(TUBE_B).id
    # B points down (its +z along world -z), tilted about world x
    q_down = np.array([0.0, 1.0, 0.0, 0.0])
    q_b = np.zeros(4)
    mujoco.mju_mulQuat(q_b, from_axis_angle([1, 0, 0], np.radians(tilt_deg)), q_down)
    start = a_mouth + np.array([0.0, lateral, 0.010])
    jadr = model.jnt_qposadr[model.joint(f"{TUBE_B}_free").id]
    data.qpos[jadr : jadr + 3] = start
    data.qpos[jadr + 3 : jadr + 7] = q_b
    mujoco.mj_forward(model, data)
    mon = gt.ContactMonitor(model)
    z_end = a_mouth[2] - p.depth - overshoot
    max_depth = -1.0
    min_mis = 180.0
    n = int(round(duration / model.opt.timestep))
    t0 = time.perf_counter()
    for k in range(n):
        t = k * model.opt.timestep
        target = start.copy()
        target[2] = max(start[2] - speed * t, z_end)
        data.xfrc_applied[bid] = hand.wrench(model, data, bid, target, q_b)
        mujoco.mj_step(model, data)
        mon.update(data)
        max_depth = max(max_depth, gt.insertion_depth(model, data))
        min_mis = min(min_mis, gt.axis_misalignment_deg(model, data))
    wall = time.perf_counter() - t0
    return InsertionRun(
        final=gt.insertion_result(model, data, p),
        max_depth=max_depth,
        peak_force=mon.peak_between(TUBE_A, TUBE_B),
        max_penetration=mon.max_penetration,
        min_misalignment_deg=min_mis,
        steps=n,
        wall_s=wall,
    )

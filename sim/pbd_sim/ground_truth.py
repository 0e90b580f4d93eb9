"""Ground-truth queries on the simulation, for tests and evaluation only.

The controller never reads these: they use the true part poses that a real robot would not
know. Success criteria (docs/architecture.md sections 8 and 10):

* relative insertion: depth / nominal depth >= 0.90 with axis misalignment <= 2 deg;
* placement: after release the joined tube is seated on the pedestal within 3 mm of its seated
  height (A's bottom face on the pedestal top, the peg inside A's bore);
* no joint limit or torque limit exceeded (tracked by the plant, :class:`LimitMonitor`);
* peak contact forces reported (:class:`ContactMonitor`).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from .scene import PEDESTAL, TUBE_A, TUBE_B, SceneParams

DEPTH_RATIO_MIN = 0.90
MISALIGNMENT_MAX_DEG = 2.0
SEAT_TOL = 0.003


def site_pose(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> tuple[np.ndarray, np.ndarray]:
    """World position and rotation matrix (3x3) of a site."""
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if sid < 0:
        raise KeyError(f"no site {name!r} in the model")
    return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()


def body_pose(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> tuple[np.ndarray, np.ndarray]:
    """World position and quaternion (w, x, y, z) of a body frame."""
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if bid < 0:
        raise KeyError(f"no body {name!r} in the model")
    return data.xpos[bid].copy(), data.xquat[bid].copy()


def insertion_depth(model, data) -> float:
    """Depth [m] of B's tip below A's mouth, measured along A's axis (negative: not entered)."""
    pa, ra = site_pose(model, data, f"{TUBE_A}_mouth")
    pb, _ = site_pose(model, data, f"{TUBE_B}_tip")
    return float(-(pb - pa) @ ra[:, 2])


def axis_misalignment_deg(model, data) -> float:
    """Angle [deg] between A's axis and B's axis (B's +z points into A when aligned)."""
    _, ra = site_pose(model, data, f"{TUBE_A}_mouth")
    _, rb = site_pose(model, data, f"{TUBE_B}_tip")
    c = float(np.clip(-(ra[:, 2] @ rb[:, 2]), -1.0, 1.0))
    return math.degrees(math.acos(c))


def radial_offset(model, data) -> float:
    """Distance [m] of B's tip from A's axis."""
    pa, ra = site_pose(model, data, f"{TUBE_A}_mouth")
    pb, _ = site_pose(model, data, f"{TUBE_B}_tip")
    d = pb - pa
    return float(np.linalg.norm(d - (d @ ra[:, 2]) * ra[:, 2]))


@dataclasses.dataclass
class InsertionResult:
    depth: float
    depth_ratio: float
    misalignment_deg: float
    success: bool


def insertion_result(model, data, params: SceneParams) -> InsertionResult:
    d = insertion_depth(model, data)
    ratio = d / params.depth
    mis = axis_misalignment_deg(model, data)
    return InsertionResult(d, ratio, mis, ratio >= DEPTH_RATIO_MIN and mis <= MISALIGNMENT_MAX_DEG)


@dataclasses.dataclass
class SeatResult:
    height_error: float  #: A's bottom centre above the pedestal top [m] (0 = seated)
    lateral_error: float  #: A's bottom centre from the peg axis [m]
    tilt_deg: float  #: A's axis from vertical [deg]
    success: bool


def seat_result(model, data, params: SceneParams) -> SeatResult:
    pb, ra = site_pose(model, data, f"{TUBE_A}_bottom")
    pt, _ = site_pose(model, data, f"{PEDESTAL}_top")
    h = float(pb[2] - pt[2])
    lat = float(np.linalg.norm(pb[:2] - pt[:2]))
    tilt = math.degrees(math.acos(float(np.clip(ra[2, 2], -1, 1))))
    ok = abs(h) <= SEAT_TOL and lat <= params.r_bore and tilt <= 5.0
    return SeatResult(h, lat, tilt, ok)


def contact_wrench_world(model, data, i: int) -> np.ndarray:
    """Force (3,) of contact i in the world frame (acting on geom2 from geom1)."""
    f6 = np.zeros(6)
    mujoco.mj_contactForce(model, data, i, f6)
    frame = data.contact[i].frame.reshape(3, 3)
    return frame.T @ f6[:3]


class ContactMonitor:
    """Tracks peak contact force magnitude per pair of bodies and the deepest penetration.

    Runs every tick: the contacts are read as arrays (forces straight from ``efc_force`` with
    elliptic cones, where that is what ``mj_contactForce`` returns; ``mj_contactForce`` per
    contact otherwise), the pair names are cached per body pair."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.peak: dict[tuple[str, str], float] = {}
        #: simulation time [s] of each pair's peak
        self.peak_time: dict[tuple[str, str], float] = {}
        self.max_penetration = 0.0
        self._geom_body = np.asarray(model.geom_bodyid).copy()
        self._body_names = [model.body(i).name for i in range(model.nbody)]
        self._keys: dict[tuple[int, int], tuple[str, str]] = {}
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._f6 = np.zeros(6)

    def _key(self, b1: int, b2: int) -> tuple[str, str]:
        k = self._keys.get((b1, b2))
        if k is None:
            k = self._keys[(b1, b2)] = tuple(sorted((self._body_names[b1], self._body_names[b2])))
        return k

    def update(self, data: mujoco.MjData) -> None:
        n = data.ncon
        if n == 0:
            return
        con = data.contact
        adr = con.efc_address
        sel = np.flatnonzero((con.exclude == 0) & (adr >= 0))
        if sel.size == 0:
            return
        frames = con.frame[sel].reshape(-1, 3, 3)
        if self._elliptic:
            # elliptic cones: the contact-frame force is efc_force[adr : adr + min(dim, 3)]
            a, dim = adr[sel], con.dim[sel]
            f = np.zeros((sel.size, 3))
            efc = data.efc_force
            f[:, 0] = efc[a]
            fr = dim >= 3
            if fr.any():
                f[fr, 1] = efc[a[fr] + 1]
                f[fr, 2] = efc[a[fr] + 2]
        else:
            f = np.zeros((sel.size, 3))
            for j, i in enumerate(sel.tolist()):
                mujoco.mj_contactForce(self.model, data, i, self._f6)
                f[j] = self._f6[:3]
        w = np.einsum("kji,kj->ki", frames, f)  # frame rows are the contact axes (world)
        mag = np.sqrt(np.einsum("ki,ki->k", w, w)).tolist()
        gb = self._geom_body
        b1 = gb[con.geom1[sel]].tolist()
        b2 = gb[con.geom2[sel]].tolist()
        peak = self.peak
        for fm, i1, i2 in zip(mag, b1, b2):
            key = self._key(i1, i2)
            if fm > peak.get(key, 0.0):
                peak[key] = fm
                self.peak_time[key] = data.time
        pen = -float(con.dist[sel].min())
        if pen > self.max_penetration:
            self.max_penetration = pen

    def peak_between(self, a: str, b: str) -> float:
        return self.peak.get(tuple(sorted((a, b))), 0.0)

    @property
    def peak_force(self) -> float:
        return max(self.peak.values(), default=0.0)


class LimitMonitor:
    """Counts joint-limit and torque-limit violations of the actuated joints.

    :meth:`update` takes one tick. The plant's tick splits it: :meth:`torque_ratio` (pure) and
    :meth:`commit_torque` for the torques, every tick (the plant clamps on it), and
    :meth:`record_state`, which only stores the tick's joint positions and velocities; the
    joint and velocity checks run on ``BATCH`` ticks at once, whenever the batch is full or a
    count or maximum is read (the attributes flush it), with exactly the per-tick numbers."""

    BATCH = 64

    def __init__(self, qpos_adr, q_lo, q_hi, tau_lim, q_tol: float = 1e-3, dof_adr=None, qdot_lim=None):
        self.qpos_adr = np.asarray(qpos_adr)
        self.q_lo = np.asarray(q_lo)
        self.q_hi = np.asarray(q_hi)
        self.tau_lim = np.asarray(tau_lim)
        self.q_tol = q_tol
        self.dof_adr = None if dof_adr is None else np.asarray(dof_adr)
        self.qdot_lim = None if qdot_lim is None else np.asarray(qdot_lim)
        self._joint_violations = 0
        self.torque_violations = 0
        self._velocity_violations = 0
        self._max_joint_excess = 0.0
        self.max_torque_ratio = 0.0
        self._max_velocity_ratio = 0.0
        n = len(self.qpos_adr)
        self._qi = self._index(self.qpos_adr)
        self._vi = None if self.dof_adr is None else self._index(self.dof_adr)
        self._mid = 0.5 * (self.q_lo + self.q_hi)
        self._half = self.q_hi - self._mid
        self._inv_v = None if self.qdot_lim is None else 1.0 / self.qdot_lim
        self._inv_t = 1.0 / self.tau_lim
        self._bn = np.zeros(n)
        self._ring = np.zeros((self.BATCH, 2 * n))  # per tick [q, qdot]
        self._ring_q = self._ring[:, :n]
        self._ring_v = self._ring[:, n:]
        self._rows = [(self._ring[i], self._ring_q[i], self._ring_v[i], memoryview(self._ring[i]))
                      for i in range(self.BATCH)]
        self._nring = 0

    @staticmethod
    def _index(adr):
        """A slice when the addresses are contiguous (a view: cheaper than fancy indexing)."""
        adr = np.asarray(adr)
        if len(adr) and np.all(np.diff(adr) == 1):
            return slice(int(adr[0]), int(adr[-1]) + 1)
        return adr

    # ------------------------------------------------------- joints and velocities (batched)
    def record_state(self, q: np.ndarray, qdot: np.ndarray | None) -> None:
        """Store one tick's positions and velocities of the monitored joints (``qdot`` may be
        None: no velocity check for that tick)."""
        k = self._nring
        _, rq, rv, _ = self._rows[k]
        np.copyto(rq, q)
        if qdot is None or self._inv_v is None:
            rv.fill(np.nan)  # NaN: never a violation, never the maximum (as before)
        else:
            np.copyto(rv, qdot)
        self.commit_staged()

    def stage_state(self, qqd: np.ndarray | memoryview) -> None:
        """Store the packed ``[q, qdot]`` (float64 array or memoryview) of the next tick without
        counting it yet: :meth:`commit_staged` counts it, another :meth:`stage_state` /
        :meth:`record_state` overwrites it."""
        row = self._rows[self._nring]
        if isinstance(qqd, memoryview):
            row[3][:] = qqd
        else:
            np.copyto(row[0], qqd)
        if self._inv_v is None:
            row[2].fill(np.nan)

    def commit_staged(self) -> None:
        k = self._nring + 1
        self._nring = k
        if k == self.BATCH:
            self.flush()

    def flush(self) -> None:
        """Evaluate the stored ticks (the per-tick formulas, row-wise)."""
        k = self._nring
        if k == 0:
            return
        self._nring = 0
        e = (np.abs(self._ring_q[:k] - self._mid) - self._half).max(axis=1)  # > 0: beyond a limit by e
        self._joint_violations += int(np.count_nonzero(e > self.q_tol))
        e = e[e == e]
        if e.size and e.max() > self._max_joint_excess:
            self._max_joint_excess = float(e.max())
        if self._inv_v is not None:
            v = (np.abs(self._ring_v[:k]) * self._inv_v).max(axis=1)
            self._velocity_violations += int(np.count_nonzero(v > 1.0))
            v = v[v == v]
            if v.size and v.max() > self._max_velocity_ratio:
                self._max_velocity_ratio = float(v.max())

    @property
    def joint_violations(self) -> int:
        self.flush()
        return self._joint_violations

    @property
    def velocity_violations(self) -> int:
        """Ticks above the URDF velocity limit (reported, not in ``ok``)."""
        self.flush()
        return self._velocity_violations

    @property
    def max_joint_excess(self) -> float:
        self.flush()
        return self._max_joint_excess

    @property
    def max_velocity_ratio(self) -> float:
        self.flush()
        return self._max_velocity_ratio

    # ------------------------------------------------------------------ torques (per tick)
    def torque_ratio(self, tau: np.ndarray) -> float:
        """max |tau| / limit (NaN if any entry is NaN). Changes nothing."""
        b = self._bn
        # |tau * (1 / lim)| == |tau| * (1 / lim) bit for bit (the limits are positive)
        np.multiply(tau, self._inv_t, out=b)
        lst = b.tolist()
        s = sum(lst)
        return max(map(abs, lst)) if s == s else float("nan")

    def commit_torque(self, ratio: float) -> None:
        if ratio > self.max_torque_ratio:
            self.max_torque_ratio = float(ratio)
        if ratio > 1.0 + 1e-9:
            self.torque_violations += 1

    def update(self, qpos: np.ndarray, tau_requested: np.ndarray, qvel: np.ndarray | None = None) -> None:
        self.record_state(qpos[self._qi], None if qvel is None or self._vi is None else qvel[self._vi])
        self.commit_torque(self.torque_ratio(np.asarray(tau_requested, float)))

    @property
    def ok(self) -> bool:
        return self.joint_violations == 0 and self.torque_violations == 0

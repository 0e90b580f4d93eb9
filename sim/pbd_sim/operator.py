"""A simulated person teaching the robot kinesthetically: :class:`TeachingOperator`.

The stand-in for a human teacher in the teach mode of ``pbd-ctrl``: it looks at ground truth as a
person would (the TCP poses and velocities, the parts), never at controller internals, and acts
only by external wrenches at the wrist links ``left_link_7`` / ``right_link_7`` (above the F/T
sensors, through ``xfrc_applied``, where :class:`~pbd_sim.plant.OperatorProfile` wrenches go).

Inputs
------

* a **truth path** (:class:`TruthPath`): the ground-truth TCP poses of the left (1) and right (2)
  hand over the task's time axis, JSON ``{"t": [...], "p1": [[x, y, z], ...], "q1": [[w, x, y, z],
  ...], "p2": ..., "q2": ..., "boundaries": [...]}``; from
  ``pbd.learn.generate(seed=2026, n_demos=5).canonical(rate)`` by :meth:`TruthPath.from_canonical`;
* a **plan**: a JSON list of steps (or ``{"steps": [...], "config": {...}}`` with
  :class:`OperatorConfig` fields)::

    {"action": "advance", "to": 3.2, "speed": 1.0, "correct": false}
    {"action": "advance", "to": 4.6, "speed": 0.5, "correct": true}
    {"action": "retreat", "to": 3.4, "speed": 0.5, "correct": true}
    {"action": "pause", "duration": 0.5}
    {"action": "advance", "to": 10.0, "speed_profile": [[0, 1.5], [4.0, 1.5], [4.5, 0.4], ...]}

  ``to``: a progress value (seconds of the truth path's time axis); ``speed``: the wanted progress
  rate relative to the truth path's timing (1 = as fast as the truth path); ``speed_profile``:
  piecewise-linear wanted speed against progress ``[[s, v], ...]`` (instead of ``speed``);
  ``correct``: also push across the path toward the true poses (default false). Optional per
  step: ``timeout`` [s], ``push`` (feed-forward push at speed 1 [N]), ``stall_end`` (advance:
  the progress from which a stall ends the step, below).

Behaviour
---------

Every ``every`` plant ticks (default 10 = 5 ms) the operator

1. estimates its **progress** ``s`` along the truth path (:meth:`TruthPath.locate`: the nearest
   truth sample to both hands' poses, positions in m plus ``rot_weight`` m/rad of orientation,
   searched in a window around the previous ``s``, ties broken toward it);
2. forms the wanted wrench of each hand (world frame, about the TCP):

   * along the path (advance/retreat): ``b_v (speed |v_i*| - v_i . t_i) + push speed |v_i*| / max_j
     |v_j*|`` along the unit tangent ``t_i`` of hand i's true velocity ``v_i*`` (negated for
     retreat); where the truth pauses the nearest moving sample ahead (advance) / behind (retreat)
     gives the tangent, and a hand that does not move there gets no along-push;
   * across the path (``correct``): ``k_c (p_i*(s) - p_i)`` without its tangent component, minus
     ``d_c`` times the lateral velocity, and the moment ``k_r rot_err(q_i*(s), q_i) - d_r w_i``
     (``rot_err(a, b) = 2 log(a conj(b))``, shortest path, as an axis-angle vector);
   * clipped to the human limits, then made into the wrench at the wrist link's centre of mass
     (where ``xfrc_applied`` acts: the moment is corrected by the lever arm to the TCP);
3. filters it like a human arm: a critically damped 2nd-order low-pass (two cascaded first-order
   stages, ``bandwidth_hz`` = its -3 dB frequency), then a slew-rate limit on the change of the
   output (``slew_force`` N/s, ``slew_moment`` N m/s, norms per hand), then norm clipping
   (``max_force`` <= 40 N, ``max_moment`` <= 10 N m per hand). Between two updates the output is
   interpolated linearly tick by tick, so its rate never exceeds the slew limits and it never
   jumps.

A step ends when progress reaches ``to`` (advance: ``s >= to``; retreat: ``s <= to``) or after
its timeout (recorded as a timeout), or, past an advance's ``stall_end``, when progress stalls
(less than ``jam_progress`` over ``jam_window``: recorded as ``stalled``; a person stops pushing a
part that is seated and goes no further), ``pause`` after ``duration`` (zero wanted wrench: the
output decays through the filter). During an ``advance`` with ``correct``, no progress of
``jam_progress`` (1 mm of truth-path length) over ``jam_window`` (1.5 s) outside the truth path's
own pauses is a jam: the operator backs off (``backoff`` s of progress back) and retries, at most
``max_retries`` times, then goes on with the next step.
"""

from __future__ import annotations

import dataclasses
import json
import math

import mujoco
import numpy as np

from .quaternion import rotation_error

#: human limits (per hand): the operator's output never exceeds them
HUMAN_MAX_FORCE = 40.0  #: [N]
HUMAN_MAX_MOMENT = 10.0  #: [N m]
MAX_SPEED = 5.0  #: highest wanted speed a plan may ask for (relative to the truth path)

ACTIONS = ("advance", "retreat", "pause")


def _norm(v: np.ndarray) -> float:
    """Euclidean norm of a short vector (cheaper than np.linalg.norm at this size)."""
    return math.hypot(*v.tolist())


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def _clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    n = _norm(v)
    return v * (limit / n) if n > limit else v


# --------------------------------------------------------------------------- truth path
class TruthPath:
    """Ground-truth TCP poses of both hands along the task: ``t`` (K,), ``p1``/``p2`` (K, 3),
    ``q1``/``q2`` (K, 4, unit, (w, x, y, z), sign-continuous), ``boundaries`` (segment
    boundaries on the time axis)."""

    #: a hand moving slower than this [m/s] (both hands: the 6-D tangent) counts as paused
    STILL_SPEED = 2e-3

    def __init__(self, t, p1, q1, p2, q2, boundaries=(), rot_weight: float = 0.05):
        t = np.asarray(t, float)
        arrs = {"p1": np.asarray(p1, float), "q1": np.asarray(q1, float),
                "p2": np.asarray(p2, float), "q2": np.asarray(q2, float)}
        if t.ndim != 1 or len(t) < 2:
            raise ValueError(f"truth path: t must be a 1-D array of at least 2 samples, got shape {t.shape}")
        if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
            raise ValueError("truth path: t must be finite and strictly increasing")
        for k, a in arrs.items():
            want = (len(t), 3 if k[0] == "p" else 4)
            if a.shape != want:
                raise ValueError(f"truth path: {k} has shape {a.shape}, expected {want}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"truth path: {k} has NaN or inf")
        for k in ("q1", "q2"):
            q = arrs[k]
            n = np.linalg.norm(q, axis=1)
            if np.any(np.abs(n - 1.0) > 1e-3):
                raise ValueError(f"truth path: {k} has quaternions that are not unit (norm off by {np.abs(n - 1).max():.3g})")
            q = q / n[:, None]
            for i in range(1, len(q)):  # sign continuity
                if q[i] @ q[i - 1] < 0.0:
                    q[i] = -q[i]
            arrs[k] = q
        self.t = t
        self.p1, self.q1, self.p2, self.q2 = arrs["p1"], arrs["q1"], arrs["p2"], arrs["q2"]
        b = np.asarray(boundaries, float).reshape(-1)
        if not np.all(np.isfinite(b)):
            raise ValueError("truth path: boundaries has NaN or inf")
        self.boundaries = b
        self.rot_weight = float(rot_weight)
        # velocities of both hands in truth time [m/s]
        self.v1 = np.gradient(self.p1, t, axis=0)
        self.v2 = np.gradient(self.p2, t, axis=0)
        speed6 = np.sqrt((self.v1**2).sum(1) + (self.v2**2).sum(1))
        self.moving = speed6 > self.STILL_SPEED
        k = len(t)
        ahead = np.full(k, -1, dtype=np.int64)
        behind = np.full(k, -1, dtype=np.int64)
        nxt = -1
        for i in range(k - 1, -1, -1):
            if self.moving[i]:
                nxt = i
            ahead[i] = nxt
        prv = -1
        for i in range(k):
            if self.moving[i]:
                prv = i
            behind[i] = prv
        self.ahead, self.behind = ahead, behind  #: nearest moving sample at/after, at/before (-1: none)
        # path length (positions of both hands + rot_weight x rotation angles)
        dl = (np.linalg.norm(np.diff(self.p1, axis=0), axis=1) + np.linalg.norm(np.diff(self.p2, axis=0), axis=1)
              + self.rot_weight * (self._angles(self.q1[1:], self.q1[:-1]) + self._angles(self.q2[1:], self.q2[:-1])))
        self.length = np.concatenate([[0.0], np.cumsum(dl)])  #: (K,) path length at each sample [m-equivalent]
        self.dt = float(np.median(np.diff(t)))

    @staticmethod
    def _angles(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
        d = np.abs(np.sum(qa * qb, axis=-1))
        return 2.0 * np.arccos(np.minimum(d, 1.0))

    # -------------------------------------------------------------- I/O
    @classmethod
    def from_canonical(cls, d: dict, rot_weight: float = 0.05) -> TruthPath:
        """From ``pbd.learn.generate(...).canonical(rate)`` (keys ``times``, ``p1``, ``q1``, ``p2``,
        ``q2``, ``boundaries``)."""
        t = d["times"] if "times" in d else d["t"]
        return cls(t, d["p1"], d["q1"], d["p2"], d["q2"], d.get("boundaries", ()), rot_weight=rot_weight)

    @classmethod
    def from_json(cls, obj: dict, rot_weight: float = 0.05) -> TruthPath:
        missing = [k for k in ("t", "p1", "q1", "p2", "q2") if k not in obj]
        if missing:
            raise ValueError(f"truth path: missing {missing}")
        return cls(obj["t"], obj["p1"], obj["q1"], obj["p2"], obj["q2"], obj.get("boundaries", ()), rot_weight=rot_weight)

    def to_json(self) -> dict:
        return {"t": self.t.tolist(), "p1": self.p1.tolist(), "q1": self.q1.tolist(), "p2": self.p2.tolist(),
                "q2": self.q2.tolist(), "boundaries": self.boundaries.tolist()}

    @classmethod
    def load(cls, path: str, rot_weight: float = 0.05) -> TruthPath:
        with open(path) as f:
            return cls.from_json(json.load(f), rot_weight=rot_weight)

    def save(self, path: str) -> None:
        with open(path, "w") as f:
            json.dump(self.to_json(), f)

    # -------------------------------------------------------------- queries
    @property
    def t0(self) -> float:
        return float(self.t[0])

    @property
    def t1(self) -> float:
        return float(self.t[-1])

    def index(self, s: float) -> int:
        """Index of the sample at or just before progress ``s`` (clamped)."""
        k = int(np.searchsorted(self.t, s, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)

    def pose(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(p1, q1, p2, q2) at progress ``s``: linear in position, normalised linear (nlerp) in
        orientation between the neighbouring samples (clamped to the ends)."""
        t = self.t
        if s <= t[0]:
            return self.p1[0], self.q1[0], self.p2[0], self.q2[0]
        if s >= t[-1]:
            return self.p1[-1], self.q1[-1], self.p2[-1], self.q2[-1]
        k = self.index(s)
        a = (s - t[k]) / (t[k + 1] - t[k])
        q1 = (1 - a) * self.q1[k] + a * self.q1[k + 1]
        q2 = (1 - a) * self.q2[k] + a * self.q2[k + 1]
        return ((1 - a) * self.p1[k] + a * self.p1[k + 1], q1 / _norm(q1),
                (1 - a) * self.p2[k] + a * self.p2[k + 1], q2 / _norm(q2))

    def length_at(self, s: float) -> float:
        return float(np.interp(s, self.t, self.length))

    def distance(self, k: slice | np.ndarray, p1, q1, p2, q2) -> np.ndarray:
        """Pose distance of both hands to the samples ``k``: |dp1| + |dp2| + rot_weight (angle1 +
        angle2) [m-equivalent]."""
        d = np.linalg.norm(self.p1[k] - p1, axis=1) + np.linalg.norm(self.p2[k] - p2, axis=1)
        if self.rot_weight > 0.0:
            d += self.rot_weight * (self._angles(self.q1[k], q1) + self._angles(self.q2[k], q2))
        return d

    def locate(self, p1, q1, p2, q2, s_prev: float | None = None, window: float = 1.0) -> float:
        """Progress estimate: the time of the truth sample nearest (pose distance) to the hands'
        poses, among the samples within ``window`` seconds of ``s_prev`` (all samples when
        ``s_prev`` is None); near-ties (within 0.1 mm) go to the sample nearest ``s_prev``, so
        progress stays put in the truth path's pauses until the hands move on."""
        if s_prev is None:
            lo, hi = 0, len(self.t)
            kp = 0
        else:
            kp = self.index(s_prev)
            w = max(1, int(round(window / self.dt)))
            lo, hi = max(0, kp - w), min(len(self.t), kp + w + 1)
        d = self.distance(slice(lo, hi), p1, q1, p2, q2)
        dmin = float(d.min())
        cand = np.flatnonzero(d <= dmin + 1e-4) + lo
        k = int(cand[np.argmin(np.abs(cand - kp))]) if s_prev is not None else int(cand[0])
        return self._refine(k, p1, p2)

    def _refine(self, k: int, p1, p2) -> float:
        """Between samples: project both hands' positions (6-D) onto the neighbouring segments."""
        x = np.concatenate([p1, p2])
        best_s, best_d = float(self.t[k]), math.inf
        for a, b in ((k - 1, k), (k, k + 1)):
            if a < 0 or b >= len(self.t):
                continue
            xa = np.concatenate([self.p1[a], self.p2[a]])
            dx = np.concatenate([self.p1[b], self.p2[b]]) - xa
            n2 = float(dx @ dx)
            if n2 < 1e-18:
                continue
            u = min(1.0, max(0.0, float((x - xa) @ dx) / n2))
            r = x - xa - u * dx
            dist = float(r @ r)
            if dist < best_d:
                best_d, best_s = dist, float(self.t[a] + u * (self.t[b] - self.t[a]))
        return best_s


# --------------------------------------------------------------------------- plan
@dataclasses.dataclass(frozen=True)
class Step:
    """One step of the plan (see the module docstring for the JSON form)."""

    action: str
    to: float | None = None
    speed: float | None = None
    speed_profile: tuple[tuple[float, float], ...] | None = None
    correct: bool = False
    duration: float | None = None
    timeout: float | None = None
    push: float | None = None
    stall_end: float | None = None

    def wanted_speed(self, s: float) -> float:
        if self.speed_profile is not None:
            sp = self.speed_profile
            return float(np.interp(s, [a for a, _ in sp], [b for _, b in sp]))
        return 1.0 if self.speed is None else float(self.speed)

    def to_json(self) -> dict:
        return {k: (list(map(list, v)) if k == "speed_profile" else v)
                for k, v in dataclasses.asdict(self).items() if v is not None}


def _finite(where: str, field: str, v, lo: float | None = None, hi: float | None = None,
            lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"{where}: {field} must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{where}: {field} must be finite, got {v}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ValueError(f"{where}: {field} = {v} is below {'or at ' if lo_open else ''}its minimum {lo}")
    if hi is not None and v > hi:
        raise ValueError(f"{where}: {field} = {v} exceeds its limit {hi}")
    return v


def parse_step(i: int, obj: dict, max_force: float = HUMAN_MAX_FORCE) -> Step:
    """Validate one plan entry; errors name the entry (``plan[i]``) and the field."""
    where = f"plan[{i}]"
    if not isinstance(obj, dict):
        raise ValueError(f"{where}: a step must be an object, got {obj!r}")
    known = {"action", "to", "speed", "speed_profile", "correct", "duration", "timeout", "push", "stall_end"}
    extra = sorted(set(obj) - known)
    if extra:
        raise ValueError(f"{where}: unknown field(s) {extra}")
    action = obj.get("action")
    if action not in ACTIONS:
        raise ValueError(f"{where}: action must be one of {ACTIONS}, got {action!r}")
    timeout = None if obj.get("timeout") is None else _finite(where, "timeout", obj["timeout"], 0.0, lo_open=True)
    if action == "pause":
        if "duration" not in obj:
            raise ValueError(f"{where}: pause needs a duration")
        bad = sorted({"to", "speed", "speed_profile", "correct", "push", "stall_end"} & set(obj))
        if bad:
            raise ValueError(f"{where}: pause takes no {bad}")
        return Step("pause", duration=_finite(where, "duration", obj["duration"], 0.0), timeout=timeout)
    if "duration" in obj:
        raise ValueError(f"{where}: {action} takes no duration")
    if "to" not in obj:
        raise ValueError(f"{where}: {action} needs a 'to' (progress target)")
    to = _finite(where, "to", obj["to"])
    correct = obj.get("correct", False)
    if not isinstance(correct, bool):
        raise ValueError(f"{where}: correct must be true or false, got {correct!r}")
    if "speed" in obj and "speed_profile" in obj:
        raise ValueError(f"{where}: give speed or speed_profile, not both")
    speed = profile = None
    if "speed_profile" in obj:
        sp = obj["speed_profile"]
        if not isinstance(sp, (list, tuple)) or len(sp) < 1:
            raise ValueError(f"{where}: speed_profile must be a non-empty list of [progress, speed] pairs")
        pts = []
        for j, pair in enumerate(sp):
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                raise ValueError(f"{where}: speed_profile[{j}] must be a [progress, speed] pair, got {pair!r}")
            s_j = _finite(where, f"speed_profile[{j}][0] (progress)", pair[0])
            v_j = _finite(where, f"speed_profile[{j}][1] (speed)", pair[1], 0.0, MAX_SPEED, lo_open=True)
            if pts and s_j <= pts[-1][0]:
                raise ValueError(f"{where}: speed_profile[{j}] progress {s_j} is not after {pts[-1][0]}")
            pts.append((s_j, v_j))
        profile = tuple(pts)
    else:
        speed = _finite(where, "speed", obj.get("speed", 1.0), 0.0, MAX_SPEED, lo_open=True)
    push = None if obj.get("push") is None else _finite(where, "push", obj["push"], 0.0, max_force)
    stall_end = None
    if obj.get("stall_end") is not None:
        if action != "advance":
            raise ValueError(f"{where}: stall_end is for an advance, not a {action}")
        stall_end = _finite(where, "stall_end", obj["stall_end"])
    return Step(action, to=to, speed=speed, speed_profile=profile, correct=correct, timeout=timeout, push=push,
                stall_end=stall_end)


@dataclasses.dataclass(frozen=True)
class OperatorConfig:
    """The simulated person's settings (SI units). Limits above the human ones raise."""

    max_force: float = HUMAN_MAX_FORCE  #: |F| per hand [N] (<= 40)
    max_moment: float = HUMAN_MAX_MOMENT  #: |M| per hand [N m] (<= 10)
    bandwidth_hz: float = 3.0  #: -3 dB frequency of the critically damped 2nd-order low-pass
    slew_force: float = 400.0  #: [N/s]
    slew_moment: float = 100.0  #: [N m/s]
    every: int = 10  #: plant ticks per operator update (10 x 0.5 ms = 5 ms)
    b_v: float = 150.0  #: along-path velocity gain [N s/m]
    push: float = 12.0  #: along-path feed-forward push at speed 1 [N]
    k_c: float = 2000.0  #: lateral correction stiffness [N/m] (saturates 40 N at 2 cm)
    d_c: float = 200.0  #: lateral damping [N s/m] (a person's arm: no ringing against a 500 N/m robot)
    k_r: float = 60.0  #: rotational correction stiffness [N m/rad] (saturates 10 N m at ~10 deg)
    d_r: float = 3.0  #: rotational damping [N m s/rad]
    rot_weight: float = 0.05  #: orientation weight of the progress estimate [m/rad]
    window: float = 1.0  #: progress search window around the last estimate [s of progress]
    step_timeout: float = 20.0  #: default per-step timeout [s]
    jam_window: float = 1.5  #: [s]
    jam_progress: float = 0.001  #: progress of less than this [m-equivalent] over jam_window = jam
    backoff: float = 0.3  #: back-off on a jam [s of progress]
    backoff_timeout: float = 3.0  #: a back-off gives up after this [s]
    max_retries: int = 3
    #: integral gains of the correction (a person keeps pushing until the pose looks right):
    #: the integrated push is bounded by the human limits (anti-windup) and decays with
    #: ``leak`` [1/s] when the step does not correct
    #: how much a hand's push along the path follows where the robot actually moves when it
    #: goes forward (a person feels which way it yields) instead of the truth path's tangent
    #: alone: the along direction is ``t_truth + yield_weight * d_robot`` (0: the truth alone)
    yield_weight: float = 0.0
    yield_time: float = 0.3  #: time constant of the observed motion direction [s]
    k_ci: float = 0.0  #: lateral [N/(m s)]
    k_ri: float = 0.0  #: rotational [N m/(rad s)]
    leak: float = 2.0
    #: ground-truth trace in the summary (B's tip against A's axis, A's tilt, progress, push)
    #: every this many operator updates (0: none)
    trace_every: int = 4

    def __post_init__(self):
        where = "operator config"
        _finite(where, "max_force", self.max_force, 0.0, HUMAN_MAX_FORCE, lo_open=True)
        _finite(where, "max_moment", self.max_moment, 0.0, HUMAN_MAX_MOMENT, lo_open=True)
        _finite(where, "bandwidth_hz", self.bandwidth_hz, 0.0, 50.0, lo_open=True)
        _finite(where, "slew_force", self.slew_force, 0.0, 1e4, lo_open=True)
        _finite(where, "slew_moment", self.slew_moment, 0.0, 1e4, lo_open=True)
        if isinstance(self.every, bool) or not isinstance(self.every, int) or not 1 <= self.every <= 100:
            raise ValueError(f"{where}: every must be an integer in 1..100, got {self.every!r}")
        if isinstance(self.max_retries, bool) or not isinstance(self.max_retries, int) or self.max_retries < 0:
            raise ValueError(f"{where}: max_retries must be a non-negative integer, got {self.max_retries!r}")
        if isinstance(self.trace_every, bool) or not isinstance(self.trace_every, int) or self.trace_every < 0:
            raise ValueError(f"{where}: trace_every must be a non-negative integer, got {self.trace_every!r}")
        for f in ("b_v", "k_c", "d_c", "k_r", "d_r", "rot_weight", "jam_progress", "backoff", "k_ci", "k_ri", "leak"):
            _finite(where, f, getattr(self, f), 0.0)
        _finite(where, "yield_weight", self.yield_weight, 0.0, 10.0)
        _finite(where, "push", self.push, 0.0, self.max_force)
        for f in ("window", "step_timeout", "jam_window", "backoff_timeout", "yield_time"):
            _finite(where, f, getattr(self, f), 0.0, lo_open=True)


def parse_plan(obj, config: OperatorConfig | None = None) -> tuple[list[Step], OperatorConfig]:
    """A plan (list of steps, or ``{"steps": [...], "config": {...}}``) -> validated steps and
    config. Raises ValueError naming the entry and field."""
    cfg_obj = {}
    if isinstance(obj, dict):
        if "steps" not in obj:
            raise ValueError("plan: an object plan needs 'steps'")
        cfg_obj = obj.get("config", {}) or {}
        obj = obj["steps"]
    if not isinstance(obj, (list, tuple)):
        raise ValueError(f"plan: must be a list of steps, got {type(obj).__name__}")
    if config is None:
        names = {f.name for f in dataclasses.fields(OperatorConfig)}
        bad = sorted(set(cfg_obj) - names)
        if bad:
            raise ValueError(f"plan config: unknown field(s) {bad}")
        for k, v in cfg_obj.items():
            if k not in ("every", "max_retries", "trace_every"):
                _finite("plan config", k, v)
        config = OperatorConfig(**cfg_obj)
    steps = [parse_step(i, s, config.max_force) for i, s in enumerate(obj)]
    return steps, config


# --------------------------------------------------------------------------- the operator
@dataclasses.dataclass
class StepRecord:
    """What happened in one plan step."""

    index: int
    action: str
    to: float | None
    t_start: float
    s_start: float
    t_end: float | None = None
    s_end: float | None = None
    timed_out: bool = False
    jams: int = 0
    retries: int = 0
    gave_up: bool = False  #: jammed after the last retry
    stalled: bool = False  #: ended by a stall past the step's ``stall_end``

    @property
    def duration(self) -> float | None:
        return None if self.t_end is None else self.t_end - self.t_start

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["duration"] = self.duration
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()}


class TeachingOperator:
    """The simulated teacher. Give it to the plant: ``Plant(cfg, operator=TeachingOperator(...))``;
    the plant calls :meth:`update` once per tick before applying the wrenches.

    ``TeachingOperator(truth, plan, config=None, s0=None)``: ``truth`` a :class:`TruthPath`,
    ``plan`` a list of step dicts / :class:`Step` s or a plan object (:func:`parse_plan`),
    ``s0`` the initial progress (default: located globally at the first update).

    Readable: :attr:`progress`, :attr:`done`, :attr:`output` ((2, 6): the wrench applied now at
    the left / right wrist link, world frame), :attr:`log` (:class:`StepRecord` s), counters
    (:attr:`passes`, :attr:`direction_changes`, :attr:`jams`, :attr:`retries`,
    :attr:`timeouts`), :meth:`summary`."""

    def __init__(self, truth: TruthPath, plan, config: OperatorConfig | None = None, s0: float | None = None):
        if not isinstance(truth, TruthPath):
            raise TypeError("truth must be a TruthPath")
        if plan and all(isinstance(s, Step) for s in plan):
            self.steps, self.cfg = list(plan), config or OperatorConfig()
        else:
            self.steps, self.cfg = parse_plan(plan, config)
        self.truth = truth
        if truth.rot_weight != self.cfg.rot_weight:
            truth = TruthPath(truth.t, truth.p1, truth.q1, truth.p2, truth.q2, truth.boundaries, self.cfg.rot_weight)
            self.truth = truth
        if s0 is not None:
            _finite("operator", "s0", s0)
        self.progress: float | None = None if s0 is None else float(s0)
        self.segments = ()  # not a scripted profile
        self.output = np.zeros((2, 6))  #: wrench applied now (left, right) at the wrist links
        self.wanted = np.zeros((2, 6))  #: wanted wrench of the last update (before the filter)
        self._y1 = np.zeros((2, 6))  # low-pass stages
        self._y2 = np.zeros((2, 6))
        self._seg_start = np.zeros((2, 6))
        self._seg_delta = np.zeros((2, 6))
        self._j = 0  # ticks since the last update
        self._ticks = 0
        self._dt_tick: float | None = None
        self._ids = None
        self.step_index = 0
        self.done = not self.steps
        self.log: list[StepRecord] = []
        self.passes = 0
        self.direction_changes = 0
        self.jams = 0
        self.retries = 0
        self.timeouts = 0
        self.backoffs = 0
        self._direction = 0  # last direction of motion: +1 advance, -1 retreat
        self._rec: StepRecord | None = None
        self._backoff_to: float | None = None
        self._backoff_t0 = 0.0
        self._jam_ref = (0.0, 0.0)
        self.peak_force = [0.0, 0.0]
        self.peak_moment = [0.0, 0.0]
        self.max_force_rate = [0.0, 0.0]
        self.max_moment_rate = [0.0, 0.0]
        self.time = 0.0
        self._int = np.zeros((2, 6))  # integrated correction (force, moment) per hand
        self._yield = np.zeros((2, 3))  # each hand's recent direction of forward motion (unit or 0)
        self._updates = 0
        self._sites = None
        #: ground-truth trace (every ``trace_every`` updates): time, progress, step, B's tip
        #: against A's axis (depth, radial offset [m], misalignment [deg]), A's tilt from the
        #: vertical [deg], A's bottom against the pedestal top (lateral, height [m]), wanted
        #: |F|, |M| per hand
        self.trace: dict[str, list] = {k: [] for k in (
            "t", "s", "step", "depth", "radial", "misalignment_deg", "tilt_a_deg", "lateral_a", "height_a",
            "force_l", "force_r", "moment_l", "moment_r")}

    @classmethod
    def from_files(cls, truth_path: str, plan_path: str, config: OperatorConfig | None = None) -> TeachingOperator:
        with open(plan_path) as f:
            plan = json.load(f)
        return cls(TruthPath.load(truth_path), plan, config)

    # -------------------------------------------------------------- plant protocol
    def wrenches(self, t: float) -> dict[str, np.ndarray]:
        """The wrenches applied now (the scripted profiles' interface)."""
        return {"left": self.output[0].copy(), "right": self.output[1].copy()}

    def update(self, plant) -> np.ndarray:
        """One plant tick (after ``mj_step1``, before the wrenches are applied): every
        ``cfg.every`` ticks the operator looks, decides and filters; between, its output is
        interpolated. Returns :attr:`output` ((2, 6), left / right, world frame, at the wrist
        links' centres of mass), which the plant adds to ``xfrc_applied``."""
        if self._dt_tick is None:
            self._bind(plant)
        self._ticks += 1
        if self._j >= self.cfg.every or self._ticks == 1:
            self._look_and_decide(plant)
            self._j = 0
        self._j += 1
        out = self.output
        np.multiply(self._seg_delta, self._j, out=out)
        out += self._seg_start
        return out

    def _bind(self, plant) -> None:
        self._dt_tick = float(plant.model.opt.timestep)
        self._dt_op = self._dt_tick * self.cfg.every
        w = 2.0 * math.pi * self.cfg.bandwidth_hz / math.sqrt(math.sqrt(2.0) - 1.0)  # -3 dB -> pole
        self._alpha = 1.0 - math.exp(-w * self._dt_op)
        self._ids = {a: (plant.tcp_body[a], plant.wrist_body[a]) for a in ("left", "right")}
        try:
            m = plant.model
            self._sites = tuple(m.site(n).id for n in ("tube_a_mouth", "tube_b_tip", "tube_a_bottom", "pedestal_top"))
        except (KeyError, AttributeError):
            self._sites = None

    def _record_trace(self, plant, t: float) -> None:
        d = plant.data
        sm, st, sb, sp = self._sites
        za = d.site_xmat[sm].reshape(3, 3)[:, 2]
        zb = d.site_xmat[st].reshape(3, 3)[:, 2]
        dd = d.site_xpos[st] - d.site_xpos[sm]
        ax = float(dd @ za)
        rad = _norm(dd - ax * za)
        mis = math.degrees(math.acos(min(1.0, max(-1.0, -float(za @ zb)))))
        za_b = d.site_xmat[sb].reshape(3, 3)[:, 2]
        tilt = math.degrees(math.acos(min(1.0, max(-1.0, float(za_b[2])))))
        db = d.site_xpos[sb] - d.site_xpos[sp]
        w = self.wanted
        tr = self.trace
        for k, v in (("t", t), ("s", self.progress), ("step", self.step_index), ("depth", -ax), ("radial", rad),
                     ("misalignment_deg", mis), ("tilt_a_deg", tilt), ("lateral_a", math.hypot(db[0], db[1])),
                     ("height_a", float(db[2])), ("force_l", _norm(w[0, :3])), ("force_r", _norm(w[1, :3])),
                     ("moment_l", _norm(w[0, 3:])), ("moment_r", _norm(w[1, 3:]))):
            tr[k].append(round(float(v), 5) if k != "step" else int(v))

    # -------------------------------------------------------------- perception
    def _observe(self, plant):
        d, m = plant.data, plant.model
        obs = []
        vel = np.zeros(6)
        for a in ("left", "right"):
            tb, wb = self._ids[a]
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, tb, vel, 0)
            obs.append((d.xpos[tb].copy(), d.xquat[tb].copy(), vel[3:].copy(), vel[:3].copy(), d.xipos[wb].copy()))
        return obs

    # -------------------------------------------------------------- decision
    def _look_and_decide(self, plant) -> None:
        t = float(plant.data.time)
        self.time = t
        obs = self._observe(plant)
        (p1, q1, _, _, _), (p2, q2, _, _, _) = obs
        self._observe_yield(obs)
        tr = self.truth
        self.progress = tr.locate(p1, q1, p2, q2, self.progress, self.cfg.window)
        wanted = self._advance_plan(t)
        if wanted is None:
            self.wanted[:] = 0.0
        else:
            direction, speed, correct, push = wanted
            self.wanted[:] = self._push(obs, direction, speed, correct, push)
        if wanted is None or not wanted[2]:
            self._int *= math.exp(-self.cfg.leak * self._dt_op)
        self._filter()
        self._updates += 1
        if self.cfg.trace_every and self._sites is not None and self._updates % self.cfg.trace_every == 0:
            self._record_trace(plant, t)

    def _observe_yield(self, obs) -> None:
        """Low-passes each hand's direction of motion while it moves forward along the stroke
        (``direction``), what a person pushing feels the robot yield to."""
        if self.cfg.yield_weight <= 0.0 or self._direction == 0:
            return
        a = min(1.0, self._dt_op / self.cfg.yield_time)
        for i in range(2):
            v = obs[i][2] * self._direction
            n = _norm(v)
            if n > TruthPath.STILL_SPEED:
                y = self._yield[i] + a * (v / n - self._yield[i])
                ny = _norm(y)
                self._yield[i] = y / ny if ny > 1e-9 else y

    def _start_step(self, t: float) -> None:
        st = self.steps[self.step_index]
        self._rec = StepRecord(self.step_index, st.action, st.to, t, self.progress)
        self._backoff_to = None
        self._jam_ref = (t, self.truth.length_at(self.progress))
        if st.action != "pause":
            self._set_direction(1 if st.action == "advance" else -1)

    def _set_direction(self, d: int) -> None:
        if self._direction != 0 and d != self._direction:
            self.direction_changes += 1
        self._direction = d

    def _end_step(self, t: float) -> None:
        rec = self._rec
        rec.t_end, rec.s_end = t, self.progress
        self.log.append(rec)
        if rec.action != "pause":
            self.passes += 1
        self._rec = None
        self.step_index += 1
        if self.step_index >= len(self.steps):
            self.done = True

    def _advance_plan(self, t: float):
        """Step bookkeeping; returns (direction, speed, correct, push) or None (no push)."""
        cfg = self.cfg
        s = self.progress
        while not self.done:
            if self._rec is None:
                self._start_step(t)
            st = self.steps[self.step_index]
            rec = self._rec
            elapsed = t - rec.t_start
            if st.action == "pause":
                if elapsed >= st.duration:
                    self._end_step(t)
                    continue
                return None
            timeout = cfg.step_timeout if st.timeout is None else st.timeout
            if self._backoff_to is not None:
                # backing off after a jam: retreat, then retry the advance
                if s <= self._backoff_to or t - self._backoff_t0 >= cfg.backoff_timeout:
                    self._backoff_to = None
                    self._set_direction(1)
                    self._jam_ref = (t, self.truth.length_at(s))
                else:
                    return (-1, st.wanted_speed(s), st.correct, st.push)
            reached = s >= st.to if st.action == "advance" else s <= st.to
            if reached:
                self._end_step(t)
                continue
            if elapsed >= timeout:
                rec.timed_out = True
                self.timeouts += 1
                self._end_step(t)
                continue
            if st.action == "advance" and st.stall_end is not None and s >= st.stall_end:
                # past stall_end a stall ends the step, in the truth path's pauses too (nothing
                # ahead to wait for: the part is where it goes)
                if self._time_without_progress(t, s, pauses_count=False) >= cfg.jam_window:
                    rec.stalled = True
                    self._end_step(t)
                    continue
            elif st.action == "advance" and st.correct:
                if self._time_without_progress(t, s, pauses_count=True) >= cfg.jam_window:
                    self.jams += 1
                    rec.jams += 1
                    if rec.retries >= cfg.max_retries:
                        rec.gave_up = True
                        self._end_step(t)
                        continue
                    rec.retries += 1
                    self.retries += 1
                    self.backoffs += 1
                    self._backoff_to = s - cfg.backoff
                    self._backoff_t0 = t
                    self._set_direction(-1)
                    return (-1, st.wanted_speed(s), st.correct, st.push)
            return (1 if st.action == "advance" else -1, st.wanted_speed(s), st.correct, st.push)
        return None

    def _time_without_progress(self, t: float, s: float, pauses_count: bool) -> float:
        """Seconds since progress last went ``jam_progress`` of truth-path length beyond its best
        so far (``_jam_ref``, updated here); with ``pauses_count`` standing in one of the truth
        path's own pauses counts as progress."""
        L = self.truth.length_at(s)
        t_ref, l_ref = self._jam_ref
        if L - l_ref >= self.cfg.jam_progress or (pauses_count and not self.truth.moving[self.truth.index(s)]):
            self._jam_ref = (t, max(L, l_ref))
            return 0.0
        return t - t_ref

    def _push(self, obs, direction: int, speed: float, correct: bool, push: float | None) -> np.ndarray:
        """Wanted wrench (2, 6) at the wrist links' COMs, world frame."""
        cfg, tr = self.cfg, self.truth
        s = self.progress
        k = tr.index(s)
        kt = tr.ahead[k] if direction > 0 else tr.behind[k]
        if kt < 0:  # nothing moves ahead / behind: look the other way for a tangent
            kt = tr.behind[k] if direction > 0 else tr.ahead[k]
        ff = cfg.push if push is None else push
        out = np.zeros((2, 6))
        if kt >= 0:
            vt = (tr.v1[kt], tr.v2[kt])
            vmax = max(_norm(vt[0]), _norm(vt[1]))
        else:
            vt, vmax = None, 0.0
        target = tr.pose(s) if correct else None
        for i in range(2):
            p, q, v, w, com = obs[i]
            f = np.zeros(3)
            mom = np.zeros(3)
            tang = None
            if vt is not None and vmax > 0.0:
                vn = _norm(vt[i])
                if vn > 0.05 * vmax and vn > TruthPath.STILL_SPEED * 0.5:
                    tang = direction * vt[i] / vn
                    if cfg.yield_weight > 0.0 and _norm(self._yield[i]) > 0.5:
                        mix = tang + cfg.yield_weight * direction * self._yield[i]
                        nm = _norm(mix)
                        if nm > 1e-6:
                            tang = mix / nm
                    along = cfg.b_v * (speed * vn - float(v @ tang)) + ff * speed * vn / vmax
                    f += along * tang
            if correct:
                pt, qt = (target[0], target[1]) if i == 0 else (target[2], target[3])
                e = pt - p
                vl = v.copy()
                if tang is not None:
                    e = e - (e @ tang) * tang
                    vl = vl - (vl @ tang) * tang
                er = rotation_error(qt, q)
                acc = self._int[i]
                if cfg.k_ci > 0.0:
                    acc[:3] = _clip_norm(acc[:3] + (cfg.k_ci * self._dt_op) * e, cfg.max_force)
                if cfg.k_ri > 0.0:
                    acc[3:] = _clip_norm(acc[3:] + (cfg.k_ri * self._dt_op) * er, cfg.max_moment)
                f += cfg.k_c * e - cfg.d_c * vl + acc[:3]
                mom += cfg.k_r * er - cfg.d_r * w + acc[3:]
            f = _clip_norm(f, cfg.max_force)
            mom = _clip_norm(mom, cfg.max_moment)
            # the wrench acts at the wrist link's COM: same force, moment about the COM
            mom_com = mom - _cross(com - p, f)
            out[i, :3] = f
            out[i, 3:] = _clip_norm(mom_com, cfg.max_moment)
        return out

    def _filter(self) -> None:
        """Low-pass (2 first-order stages), slew limit against the current output, norm clip;
        sets the interpolation segment for the next ``every`` ticks."""
        cfg = self.cfg
        a = self._alpha
        self._y1 += a * (self.wanted - self._y1)
        self._y2 += a * (self._y1 - self._y2)
        cur = self.output.copy()
        nxt = np.empty((2, 6))
        df_max = cfg.slew_force * self._dt_op
        dm_max = cfg.slew_moment * self._dt_op
        for i in range(2):
            df = _clip_norm(self._y2[i, :3] - cur[i, :3], df_max)
            dm = _clip_norm(self._y2[i, 3:] - cur[i, 3:], dm_max)
            # clipping onto the ball does not lengthen the step (a projection is non-expansive)
            nxt[i, :3] = _clip_norm(cur[i, :3] + df, cfg.max_force)
            nxt[i, 3:] = _clip_norm(cur[i, 3:] + dm, cfg.max_moment)
        self._seg_start = cur
        self._seg_delta = (nxt - cur) * (1.0 / cfg.every)
        # the output moves linearly from cur to nxt over the next ticks: its peaks are at the
        # ends (norms are convex) and its rate is constant
        step = nxt - cur
        for i in range(2):
            self.peak_force[i] = max(self.peak_force[i], _norm(nxt[i, :3]))
            self.peak_moment[i] = max(self.peak_moment[i], _norm(nxt[i, 3:]))
            self.max_force_rate[i] = max(self.max_force_rate[i], _norm(step[i, :3]) / self._dt_op)
            self.max_moment_rate[i] = max(self.max_moment_rate[i], _norm(step[i, 3:]) / self._dt_op)

    # -------------------------------------------------------------- report
    @property
    def current_step(self) -> Step | None:
        return None if self.done else self.steps[self.step_index]

    def summary(self) -> dict:
        recs = list(self.log) + ([self._rec] if self._rec is not None else [])
        return {
            "steps": len(self.steps),
            "steps_done": len(self.log),
            "done": self.done,
            "progress": None if self.progress is None else round(self.progress, 4),
            "passes": self.passes,
            "direction_changes": self.direction_changes,
            "jams": self.jams,
            "retries": self.retries,
            "timeouts": self.timeouts,
            "peak_force": [round(x, 3) for x in self.peak_force],
            "peak_moment": [round(x, 3) for x in self.peak_moment],
            "max_force_rate": [round(x, 2) for x in self.max_force_rate],
            "max_moment_rate": [round(x, 2) for x in self.max_moment_rate],
            "log": [r.as_dict() for r in recs],
            "trace": self.trace,
        }

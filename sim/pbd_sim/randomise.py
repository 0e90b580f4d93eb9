"""Seeded randomisation of the assembly scene, for trial benchmarks (``docs/randomisation.md``).

:func:`sample` draws a :class:`SceneDraw` from a seed and :class:`Ranges`; its
:meth:`SceneDraw.apply` gives the :class:`~pbd_sim.plant.PlantConfig` of that scene:

* each part's grasp in its hand (:class:`GraspOffset`: position offset in the TCP frame, along
  the tube axis and across it, and a tilt about the grasp point), the pose the part starts
  welded at;
* the pedestal position (x, y);
* the friction coefficient of the scene geoms (tubes, pedestal and peg, table, floor, fixture);
* the diametral clearance between tube B and A's bore (the peg follows the bore: its own
  clearance in A stays ``SceneParams.peg_clearance``).

Only the plant gets the draw; the controller never sees it (ground truth only scores a trial).

Every quantity is one uniform draw from ``numpy.random.default_rng(seed)`` in a fixed order, so a
seed gives the same unit draws whatever the ranges: scaling a range scales that seed's draw.
"""

from __future__ import annotations

import dataclasses
import json
import math

import mujoco
import numpy as np

from .ground_truth import MISALIGNMENT_MAX_DEG
from .plant import ARMS, GRASP_FROM_END, Hold, PlantConfig
from .scene import SceneParams

_NOMINAL = SceneParams()

# Upper bounds of the ranges (strict; for the default scene dimensions), see Ranges.
#: the TCP stays inside the tube's cross-section (radius >= r_b) on the diagonal of the box
GRASP_LATERAL_MAX = _NOMINAL.r_b / math.sqrt(2.0)
#: the TCP stays on the tube (it holds the part GRASP_FROM_END from its far end)
GRASP_AXIAL_MAX = GRASP_FROM_END
#: one hand's tilt alone stays inside the 2 deg window of the latch and the success criterion
GRASP_TILT_MAX_DEG = MISALIGNMENT_MAX_DEG
#: the peg's axis stays inside A's bore (radius >= r_b) for a tube placed at the nominal seat
PEDESTAL_XY_MAX = _NOMINAL.r_b / math.sqrt(2.0)
#: tan 45 deg: a tip pushed onto the 45 deg chamfer (or the peg's round tip) still slides in
FRICTION_MAX = 1.0
#: B pushed home (depth of engagement ``depth``, diameter 2 r_b) can tilt in the bore by at
#: most 2 deg, the latch's window: home still means latched (about 1.38 mm)
CLEARANCE_MAX = (_NOMINAL.depth * math.sin(math.radians(MISALIGNMENT_MAX_DEG))
                 - 2.0 * _NOMINAL.r_b * (1.0 - math.cos(math.radians(MISALIGNMENT_MAX_DEG))))


def _finite_number(name: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{name}: must be a finite number, got {v!r}")
    return float(v)


def _half_range(name: str, v, upper: float) -> float:
    h = _finite_number(name, v)
    if h < 0.0:
        raise ValueError(f"{name}: a half-range must not be negative, got {h}")
    if h >= upper:
        raise ValueError(f"{name}: {h} must be below {upper:.6g}")
    return h


def _interval(name: str, v, upper: float) -> tuple[float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"{name}: must be an interval [lo, hi], got {v!r}")
    lo, hi = (_finite_number(name, x) for x in v)
    if lo > hi:
        raise ValueError(f"{name}: inverted interval [{lo}, {hi}] (lo > hi)")
    if lo <= 0.0:
        raise ValueError(f"{name}: must be positive, got lo = {lo}")
    if hi >= upper:
        raise ValueError(f"{name}: hi = {hi} must be below {upper:.6g}")
    return lo, hi


@dataclasses.dataclass(frozen=True)
class Ranges:
    """How far each randomised quantity may vary (SI units, angles in degrees).

    A half-range ``h`` draws uniformly from ``[-h, h]`` about the nominal value (per axis), an
    interval ``(lo, hi)`` uniformly from ``[lo, hi]``. Each must be below its bound (the
    ``*_MAX`` constants of this module), else ``ValueError`` naming the field."""

    #: grasp offset across the tube axis, per TCP axis (y, z), each hand [m]; < GRASP_LATERAL_MAX
    grasp_lateral: float = 0.0015
    #: grasp offset along the tube axis (TCP x), each hand [m]; < GRASP_AXIAL_MAX
    grasp_axial: float = 0.002
    #: largest tilt of a part's axis in its hand, about the grasp point [deg]; < GRASP_TILT_MAX_DEG
    grasp_tilt_deg: float = 1.0
    #: pedestal position offset per axis (x, y) [m]; < PEDESTAL_XY_MAX
    pedestal_xy: float = 0.003
    #: friction coefficient of the scene geoms (nominal 0.3); 0 < lo, hi < FRICTION_MAX
    friction: tuple[float, float] = (0.2, 0.5)
    #: diametral clearance of B in A's bore [m] (nominal 1 mm); 0 < lo, hi < CLEARANCE_MAX
    clearance: tuple[float, float] = (0.0008, 0.0012)

    def __post_init__(self):
        checked = {
            "grasp_lateral": _half_range("grasp_lateral", self.grasp_lateral, GRASP_LATERAL_MAX),
            "grasp_axial": _half_range("grasp_axial", self.grasp_axial, GRASP_AXIAL_MAX),
            "grasp_tilt_deg": _half_range("grasp_tilt_deg", self.grasp_tilt_deg, GRASP_TILT_MAX_DEG),
            "pedestal_xy": _half_range("pedestal_xy", self.pedestal_xy, PEDESTAL_XY_MAX),
            "friction": _interval("friction", self.friction, FRICTION_MAX),
            "clearance": _interval("clearance", self.clearance, CLEARANCE_MAX),
        }
        for name, v in checked.items():
            object.__setattr__(self, name, v)

    @classmethod
    def zero(cls, scene: SceneParams = _NOMINAL) -> Ranges:
        """No randomisation: half-ranges 0, intervals collapsed to ``scene``'s values."""
        return cls(grasp_lateral=0.0, grasp_axial=0.0, grasp_tilt_deg=0.0, pedestal_xy=0.0,
                   friction=(scene.friction, scene.friction), clearance=(scene.clearance, scene.clearance))

    @classmethod
    def from_dict(cls, d: dict) -> Ranges:
        """Ranges from the JSON keys (the field names); a missing key keeps its default."""
        if not isinstance(d, dict):
            raise ValueError(f"ranges: must be a JSON object, got {type(d).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"{unknown[0]}: unknown key (known: {', '.join(sorted(known))})")
        return cls(**d)

    @classmethod
    def from_json(cls, text: str) -> Ranges:
        return cls.from_dict(json.loads(text))

    def as_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass(frozen=True)
class GraspOffset:
    """Error of a part's pose in its hand, in the TCP frame (x along the tube axis): the part is
    tilted about the grasp point (the TCP), then shifted."""

    axial: float  #: shift along the tube axis (TCP x) [m]
    lateral: tuple[float, float]  #: shift along TCP y and z [m]
    tilt_deg: float  #: tilt of the tube axis [deg]
    tilt_axis_deg: float  #: direction of the tilt axis in the TCP y-z plane, from y towards z [deg]

    def applied_to(self, hold: Hold) -> Hold:
        """``hold`` (the part's pose in the TCP frame) with this error."""
        phi, half = math.radians(self.tilt_axis_deg), 0.5 * math.radians(self.tilt_deg)
        q_tilt = np.array([math.cos(half), 0.0, math.sin(half) * math.cos(phi), math.sin(half) * math.sin(phi)])
        pos = np.zeros(3)
        mujoco.mju_rotVecQuat(pos, np.asarray(hold.pos, float), q_tilt)
        pos += (self.axial, *self.lateral)
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, q_tilt, np.asarray(hold.quat, float))
        return Hold(pos=tuple(pos.tolist()), quat=tuple(quat.tolist()))

    def as_dict(self) -> dict:
        return {"axial": self.axial, "lateral": list(self.lateral), "tilt_deg": self.tilt_deg,
                "tilt_axis_deg": self.tilt_axis_deg}


@dataclasses.dataclass(frozen=True)
class SceneDraw:
    """One randomised scene: the values :func:`sample` drew for ``seed`` within ``ranges``."""

    seed: int
    ranges: Ranges
    grasp: tuple[GraspOffset, GraspOffset]  #: left (tube A), right (tube B)
    pedestal_offset: tuple[float, float]  #: added to the pedestal position (x, y) [m]
    friction: float
    clearance: float  #: diametral, B in A's bore [m]

    def apply(self, cfg: PlantConfig) -> PlantConfig:
        """``cfg`` with this scene: friction, clearance and pedestal position in its scene, and
        the grasp offsets applied to its holds (``cfg.hold``)."""
        sp = cfg.scene
        scene = dataclasses.replace(
            sp, friction=self.friction, clearance=self.clearance,
            pedestal_pos=(sp.pedestal_pos[0] + self.pedestal_offset[0], sp.pedestal_pos[1] + self.pedestal_offset[1]))
        holds = tuple(g.applied_to(cfg.hold(arm)) for arm, g in zip(ARMS, self.grasp))
        return dataclasses.replace(cfg, scene=scene, holds=holds)

    def as_dict(self) -> dict:
        """JSON-friendly: the seed, the drawn values and the ranges they were drawn from."""
        return {
            "seed": self.seed,
            "grasp": {arm: g.as_dict() for arm, g in zip(ARMS, self.grasp)},
            "pedestal_offset": list(self.pedestal_offset),
            "friction": self.friction,
            "clearance": self.clearance,
            "ranges": self.ranges.as_dict(),
        }


def _draw_grasp(rng: np.random.Generator, r: Ranges) -> GraspOffset:
    axial = rng.uniform(-r.grasp_axial, r.grasp_axial)
    lateral = (rng.uniform(-r.grasp_lateral, r.grasp_lateral), rng.uniform(-r.grasp_lateral, r.grasp_lateral))
    tilt = rng.uniform(0.0, r.grasp_tilt_deg)
    return GraspOffset(axial=axial, lateral=lateral, tilt_deg=tilt, tilt_axis_deg=rng.uniform(0.0, 360.0))


def sample(seed: int, ranges: Ranges = Ranges()) -> SceneDraw:
    """The scene of ``seed`` (a non-negative integer) within ``ranges``; deterministic."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(seed)
    grasp = (_draw_grasp(rng, ranges), _draw_grasp(rng, ranges))
    h = ranges.pedestal_xy
    pedestal = (rng.uniform(-h, h), rng.uniform(-h, h))
    friction = rng.uniform(*ranges.friction)
    clearance = rng.uniform(*ranges.clearance)
    return SceneDraw(seed=int(seed), ranges=ranges, grasp=grasp, pedestal_offset=pedestal, friction=friction,
                     clearance=clearance)

"""The MuJoCo plant: a dual-arm robot from its URDF (default ``models/bimanual_lwr4.urdf``) in
the assembly scene, or alone on a floor (``PlantConfig.scene_kind = "bare"``).

Model (built with ``mujoco.MjSpec`` from the URDF, the single source of truth of the robot):

* the joints on the wire are the URDF's revolute, continuous and prismatic ones in document
  order (:func:`pbd_sim.wire.urdf_joint_names`; the LWR's: torso, left 1..7, right 1..7);
* one torque motor per joint (``<joint>_motor``, gear 1, ``ctrlrange`` = the URDF effort limit);
  small joint armature/damping from :class:`PlantConfig` (the URDF carries none);
* a site at each wrist F/T sensor frame (``PlantConfig.ft_frames``, default ``left_ft_sensor`` /
  ``right_ft_sensor``) with a MuJoCo ``force`` and ``torque`` sensor: the interaction wrench
  between the last arm link (the sensor frame's parent) and the sensor's subtree (tool, TCP,
  held part), expressed in the sensor frame. MuJoCo's sensor gives the force that the link
  exerts on the tool side; the plant reports its negative, i.e. the wrench the tool side exerts
  on the arm, as a real wrist sensor reads it (a hanging load of mass m reads ``m g`` downwards);
* the TCPs are the links ``PlantConfig.tool_frames`` (default ``left_tcp`` / ``right_tcp``);
* the scene of :mod:`pbd_sim.scene` (table, pedestal with peg, tube A and tube B as free bodies);
  the bare scene has only the floor: no parts, no grasp welds, no latch, no fixture; the
  grippers' commands are checked and ignored (``gripper_state`` stays open) and the part ground
  truth (:meth:`Plant.insertion`, :meth:`Plant.seat`) is ``None``;
  the URDF has no ``<collision>`` elements, so its primitive link geoms are made to collide with
  the scene (never with the robot itself) when ``PlantConfig.robot_collisions`` (default);
* grasp welds ``grasp_left`` (left_tcp - tube A) and ``grasp_right`` (right_tcp - tube B),
  switched by the gripper command. Closing a gripper welds the part at its *current* pose
  relative to the TCP if the TCP is within ``grasp_radius`` (3 cm) of the part's axis, between
  its ends; otherwise the gripper closes empty. A part that starts in the hand starts welded at
  ``PlantConfig.hold(arm)`` (:func:`default_hold` unless ``PlantConfig.holds`` says otherwise);
* a snap-fit latch ``latch`` (tube A - tube B weld), switched on by the plant when B is pushed
  home (>= ``latch_depth_ratio`` = 97 % of the depth, within 2 deg): the joined vacuum-cleaner
  tube then holds together when the hands release it.

Operator input: external wrenches at the wrists, applied to the F/T frames' parent links
(``left_link_7`` / ``right_link_7`` on the LWR: above the F/T sensor, like the paper's operator
pushing the wrist), from a scripted :class:`OperatorProfile`; with ``--viewer`` the MuJoCo
viewer's mouse perturbations act too.

Lockstep protocol (one tick k, timestep 0.5 ms), see :meth:`Plant.lockstep_tick`:

1. ``mj_step1``: positions, velocities (and pos/vel-stage quantities) of tick k;
2. publish :class:`~pbd_sim.wire.PlantState` with ``seq = k`` (q, qdot of tick k; the wrist
   wrenches and ``tau_measured`` are those of the last completed step, tick k-1, as a real
   sensor's reading lags one sample);
3. wait for the :class:`~pbd_sim.wire.PlantCommand`; its ``seq`` must equal k
   (:class:`SequenceError` otherwise);
4. apply torques (clamped to the effort limits; a clamp counts as a torque-limit violation),
   gripper commands and operator wrenches, then ``mj_step2``.

:func:`pbd_sim.ipc.run_lockstep` publishes the state of step 2 just before step 1 (``mj_step1``
changes nothing in it) and does the work of step 4 that needs no command (latch check, external
wrenches, limit record: :meth:`Plant.monitor_state`) while it waits, with the same results.

Ground truth (part poses, insertion depth, misalignment, seat height, peak contact forces,
joint/torque limit violations, and velocity against the URDF's velocity limits) is available through :mod:`pbd_sim.ground_truth` and :attr:`Plant.contacts` /
:attr:`Plant.limits`; the controller never sees it.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import struct
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from . import ground_truth as gt
from . import scene
from .quaternion import from_axis_angle
from .scene import FIXTURE, FIXTURE_JOINT, FIXTURE_STIFFNESS_SOFT, TUBE_A, TUBE_B, FixtureParams, SceneParams
from .wire import (
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    LAYOUT_VERSION,
    LWR_JOINT_NAMES,
    PlantCommand,
    PlantState,
    joint_names_hash,
    urdf_joint_names,
)

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _default_urdf() -> str:
    """The repository's ``models/bimanual_lwr4.urdf``; installed without the repository, the
    copy embedded in the ``pbd`` wheel (``pbd.dualarm.DEFAULT_URDF``), written once to the
    user's cache for MuJoCo to read."""
    path = os.path.join(REPO_ROOT, "models", "bimanual_lwr4.urdf")
    if os.path.exists(path):
        return path
    from pbd import dualarm

    cache = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "pbd")
    os.makedirs(cache, exist_ok=True)
    path = os.path.join(cache, "bimanual_lwr4.urdf")
    if not os.path.exists(path) or open(path).read() != dualarm.DEFAULT_URDF:
        tmp = f"{path}.{os.getpid()}"
        with open(tmp, "w") as f:
            f.write(dualarm.DEFAULT_URDF)
        os.replace(tmp, path)
    return path


DEFAULT_URDF = _default_urdf()

ARMS = ("left", "right")
SCENES = ("assembly", "bare")
_HEADER = struct.Struct("=6Qd")  #: PlantState.seq .. sim_time (see wire.py)
assert (PlantState.seq.offset, PlantState.n_joints.offset, PlantState.joint_names_hash.offset,
        PlantState.gripper_state.offset, PlantState.sim_time.offset, PlantState.q.offset) == (
    0, 16, 24, 32, 48, _HEADER.size), "PlantState header layout changed: update _HEADER"
_CMD_HEADER = 6  #: PlantCommand.seq .. gripper_cmd[1], u64 (see wire.py)
assert (PlantCommand.n_joints.offset, PlantCommand.mode.offset, PlantCommand.gripper_cmd.offset,
        PlantCommand.tau.offset) == (16, 24, 32, 8 * _CMD_HEADER), "PlantCommand header layout changed"
PART_OF_ARM = {"left": TUBE_A, "right": TUBE_B}


class SequenceError(RuntimeError):
    """The command's sequence number is not the one of the state it must answer."""

    def __init__(self, expected: int, got: int):
        super().__init__(f"command seq {got} does not answer state seq {expected}")
        self.expected = expected
        self.got = got


class CommandError(ValueError):
    """A malformed command (NaN torque, bad gripper value, wrong layout version or joint count)."""


@dataclasses.dataclass(frozen=True)
class Hold:
    """Pose of a part's body frame relative to the TCP when held: the part's axis (z) along the
    TCP's x axis, the TCP on the part's axis at ``grasp_from_end`` from its far end."""

    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]


#: the TCP's distance from the far end of the part it holds, along the part's axis [m]
GRASP_FROM_END = 0.06


def default_hold(length: float, grasp_from_end: float = GRASP_FROM_END) -> Hold:
    q = from_axis_angle((0, 1, 0), math.pi / 2)  # part z -> TCP x
    return Hold(pos=(length - grasp_from_end, 0.0, 0.0), quat=tuple(q))


#: initial joint configuration (torso, left 1..7, right 1..7), from a damped least-squares IK on
#: the URDF: left TCP at (0.45, 0.14, 0.95), right TCP at (0.45, -0.19, 0.95), both pointing down
#: (TCP z = -world z) with their x axes facing each other, so the held tubes are coaxial along
#: world y with A's mouth 50 mm from B's tip.
DEFAULT_Q0 = (
    0.0,
    -0.762, -0.687, 0.322, 1.701, -0.284, -0.8, -1.879,
    0.688, -0.647, -0.329, 1.778, 0.286, -0.764, 1.783,
)


@dataclasses.dataclass
class PlantConfig:
    #: the robot. What a description needs to run here: links' geometry as primitives (box,
    #: cylinder, sphere) or no geometry at all (MuJoCo loads mesh files otherwise, relative to
    #: the URDF, and fails without them); an effort limit on every revolute/continuous/
    #: prismatic joint (the motors' range), a velocity limit on each (the monitor's); the tool
    #: and F/T frames as links (fixed joints) and the element
    #: ``<mujoco><compiler discardvisual="false" fusestatic="false"/></mujoco>`` so that MuJoCo
    #: keeps those frames as bodies and keeps the visual geoms (the collision geometry here)
    urdf: str = DEFAULT_URDF
    scene: SceneParams = dataclasses.field(default_factory=SceneParams)
    #: ``"assembly"``: table, pedestal, tubes, fixture; ``"bare"``: the robot alone on a floor
    scene_kind: str = "assembly"
    tool_frames: tuple[str, str] = ("left_tcp", "right_tcp")  #: TCP links (left, right arm)
    ft_frames: tuple[str, str] = ("left_ft_sensor", "right_ft_sensor")  #: wrist F/T sensor links
    #: joint armature [kg m^2]: reflected rotor inertia (the URDF has none). Needed: with 0 the
    #: wrist joint (link 7 alone: ~2e-4 kg m^2) makes any 2 kHz joint damping above ~0.8 N m s/rad
    #: explicitly unstable. A model-based controller should add it to its inertia matrix.
    armature: float = 0.01
    damping: float = 0.0  #: joint viscous damping [N m s/rad]
    #: initial joint configuration in wire order; ``None``: :data:`DEFAULT_Q0` on the LWR (a
    #: robot with its joint names), otherwise every joint at the midpoint of its limits (0 for
    #: an unlimited joint), see :attr:`Plant.q0`
    q0: Sequence[float] | None = None
    grasped: tuple[bool, bool] = (True, True)  #: parts start in the hands (welds active)
    grasp_radius: float = 0.03
    weld_solref: tuple[float, float] = (0.002, 1.0)
    weld_solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    latch: bool = True  #: snap-fit latch once pushed home
    latch_depth_ratio: float = 0.97  #: relative depth at which the latch snaps (within 2 deg)
    robot_collisions: bool = True  #: the URDF's (visual) link geoms collide with the scene
    gravity: bool = True
    #: spring stiffness [N/m] of the calibration fixture (:class:`~pbd_sim.scene.FixtureParams`),
    #: ``None`` = no fixture. Documented settings: 2000 (soft, ``scene.FIXTURE_STIFFNESS_SOFT``)
    #: and 20000 (stiff, ``scene.FIXTURE_STIFFNESS_STIFF``)
    fixture_stiffness: float | None = FIXTURE_STIFFNESS_SOFT
    fixture: FixtureParams = dataclasses.field(default_factory=FixtureParams)  #: its geometry
    #: pose of each part in its TCP's frame (left: tube A, right: tube B) when it starts in the
    #: hand; ``None``: :func:`default_hold` of both (:mod:`pbd_sim.randomise` draws them)
    holds: tuple[Hold, Hold] | None = None

    def hold(self, arm: str) -> Hold:
        """Pose of ``arm``'s part in the TCP frame when it starts in the hand."""
        if self.holds is not None:
            return self.holds[ARMS.index(arm)]
        return default_hold(self.scene.length_a if arm == "left" else self.scene.length_b)


@dataclasses.dataclass
class Segment:
    """Operator wrench ``wrench`` (world frame, at the wrist link's COM) on ``arm`` between
    ``t0`` and ``t1``, ramped in and out with half-cosines of ``ramp`` seconds."""

    t0: float
    t1: float
    arm: str
    wrench: Sequence[float]
    ramp: float = 0.05

    def value(self, t: float) -> np.ndarray:
        if t <= self.t0 or t >= self.t1:
            return np.zeros(6)
        r = max(self.ramp, 1e-9)
        s = min(1.0, (t - self.t0) / r, (self.t1 - t) / r)
        return 0.5 * (1 - math.cos(math.pi * s)) * np.asarray(self.wrench, float)


@dataclasses.dataclass
class OperatorProfile:
    """Scripted operator: a list of :class:`Segment` s (they add up where they overlap)."""

    segments: list[Segment] = dataclasses.field(default_factory=list)

    def wrenches(self, t: float) -> dict[str, np.ndarray]:
        out = {a: np.zeros(6) for a in ARMS}
        for s in self.segments:
            out[s.arm] = out[s.arm] + s.value(t)
        return out

    @classmethod
    def from_json(cls, obj: dict | list) -> OperatorProfile:
        segs = obj["segments"] if isinstance(obj, dict) else obj
        return cls([Segment(**s) for s in segs])


@dataclasses.dataclass(frozen=True)
class FixtureState:
    """Ground truth of the calibration fixture, see :meth:`Plant.fixture`."""

    displacement: float  #: plate displacement along the slide axis [m] (positive = pushed in)
    velocity: float  #: [m/s]
    spring_force: float  #: stiffness * displacement [N]: the force the spring pushes back with
    stiffness: float  #: configured spring stiffness [N/m]
    contact_force: float  #: sum of the normal contact forces on the plate now [N]

    def as_dict(self) -> dict:
        return {k: round(v, 6) for k, v in dataclasses.asdict(self).items()}


def urdf_velocity_limits(path: str, names: Sequence[str] | None = None) -> np.ndarray:
    """Joint velocity limits [rad/s] of ``names`` (default: the URDF's wire order,
    :func:`~pbd_sim.wire.urdf_joint_names`); MuJoCo does not keep them."""
    names = urdf_joint_names(path) if names is None else list(names)
    root = ET.parse(path).getroot()
    lim = {}
    for j in root.iter("joint"):
        el = j.find("limit")
        if el is not None and el.get("velocity") is not None:
            lim[j.get("name")] = float(el.get("velocity"))
    missing = [n for n in names if n not in lim]
    if missing:
        raise ValueError(f"{path}: no velocity limit for {missing}")
    return np.array([lim[n] for n in names])


def build_spec(cfg: PlantConfig, names: Sequence[str] | None = None) -> mujoco.MjSpec:
    """URDF -> MjSpec, plus motors (one per joint of ``names``, default the URDF's wire order),
    F/T sensors, and the scene: floor, table, pedestal, parts, grasp welds, latch and fixture
    (``"assembly"``), or the floor alone (``"bare"``)."""
    if cfg.scene_kind not in SCENES:
        raise ValueError(f"PlantConfig.scene_kind {cfg.scene_kind!r}: must be one of {SCENES}")
    names = urdf_joint_names(cfg.urdf) if names is None else list(names)
    # MuJoCo's URDF import: fixed joints vanish (their child links merged into the parent) and
    # visual geoms are dropped unless the URDF's <mujoco><compiler discardvisual="false"
    # fusestatic="false"/></mujoco> element says otherwise; the plant needs the tool and F/T
    # frames as bodies, so the description must carry it. Mesh geometry is read from files
    # next to the URDF: a description to run here uses primitives (or none)
    try:
        spec = mujoco.MjSpec.from_file(cfg.urdf)
    except ValueError as e:
        raise ValueError(f"{cfg.urdf}: MuJoCo cannot load it: {e}") from e
    spec.modelname = "pbd_plant"
    scene.set_options(spec)
    if not cfg.gravity:
        spec.option.gravity = [0.0, 0.0, 0.0]
    for name in names:
        j = spec.joint(name)
        if j is None:
            raise ValueError(f"{cfg.urdf}: no joint {name!r}")
        j.armature = cfg.armature
        j.damping = [cfg.damping, 0.0, 0.0]  # MuJoCo 4: damping polynomial coefficients
        lo, hi = j.actfrcrange
        if not hi > 0:
            raise ValueError(f"{cfg.urdf}: joint {name!r} has no effort limit")
        act = spec.add_actuator(
            name=f"{name}_motor",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=[lo, hi],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
        act.set_to_motor()
        # the plant clamps explicitly and reports it; keep MuJoCo's own clamp as a backstop
        j.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    if cfg.robot_collisions:
        # the URDF has no <collision> elements: its primitive visual geoms serve as collision
        # geometry against the scene (table, pedestal, parts), never against the robot itself
        for g in spec.geoms:
            g.contype = scene.ROBOT_CONTYPE
            g.conaffinity = scene.ROBOT_CONAFFINITY
            g.friction = [0.5, 0.005, 0.0001]
    for arm, ft_name, tcp_name in zip(ARMS, cfg.ft_frames, cfg.tool_frames):
        ft = spec.body(ft_name)
        tcp = spec.body(tcp_name)
        if ft is None or tcp is None:
            missing = [n for n, b in ((ft_name, ft), (tcp_name, tcp)) if b is None]
            raise ValueError(f"{cfg.urdf}: no link {missing} ({arm} F/T sensor / TCP frame; a fixed "
                             "joint's child needs <compiler fusestatic=\"false\"/> to stay a body)")
        ft.add_site(name=f"{arm}_ft_site", size=[0.005, 0.005, 0.005])
        spec.add_sensor(name=f"{arm}_ft_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{arm}_ft_site")
        spec.add_sensor(name=f"{arm}_ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{arm}_ft_site")
        tcp.add_site(name=f"{arm}_tcp_site", size=[0.004, 0.004, 0.004], rgba=[1, 0, 0, 1])
        # visual-only gripper jaws (the robot has no collision geometry)
        for side in (-1, 1):
            tcp.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.012, 0.004, 0.03],
                         pos=[0.0, side * 0.024, -0.02], contype=0, conaffinity=0,
                         group=1, rgba=[0.3, 0.3, 0.3, 1.0], mass=0.0)
    p = cfg.scene
    if cfg.scene_kind == "bare":
        # the floor of the assembly scene (same contact parameters), nothing else
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.1],
                                rgba=[0.9, 0.9, 0.9, 1.0], **scene._contact_kw(p))
        return spec
    scene.add_table_and_pedestal(spec, p)
    scene.add_tube_a(spec.worldbody, p, pos=(0.4, 0.1, 1.5), free=True)
    scene.add_tube_b(spec.worldbody, p, pos=(0.4, -0.1, 1.5), free=True)
    for arm, tcp_name in zip(ARMS, cfg.tool_frames):
        name = f"grasp_{arm}"
        spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                          name1=tcp_name, name2=PART_OF_ARM[arm], active=False,
                          solref=list(cfg.weld_solref), solimp=list(cfg.weld_solimp))
    spec.add_equality(name="latch", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                      name1=TUBE_A, name2=TUBE_B, active=False, solref=list(cfg.weld_solref),
                      solimp=list(cfg.weld_solimp))
    if cfg.fixture_stiffness is not None:
        # added last: the bodies, joints and dofs above keep their ids and addresses
        scene.add_fixture(spec, p, cfg.fixture, float(cfg.fixture_stiffness))
    return spec


def _pose_inv_mul(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    """Pose of frame 2 in frame 1: (p1, q1)^-1 * (p2, q2)."""
    q1c = np.zeros(4)
    mujoco.mju_negQuat(q1c, q1)
    dp = np.zeros(3)
    mujoco.mju_rotVecQuat(dp, np.asarray(p2) - np.asarray(p1), q1c)
    dq = np.zeros(4)
    mujoco.mju_mulQuat(dq, q1c, q2)
    return dp, dq


def _pose_mul(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    dp = np.zeros(3)
    mujoco.mju_rotVecQuat(dp, np.asarray(p2, float), np.asarray(q1, float))
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, np.asarray(q1, float), np.asarray(q2, float))
    return np.asarray(p1) + dp, q


class Plant:
    """The simulated robot + scene. Not thread-safe; one instance per process."""

    def __init__(self, cfg: PlantConfig | None = None, operator: OperatorProfile | None = None):
        self.cfg = cfg or PlantConfig()
        #: the wire order (the URDF's actuated joints) and its length
        self.joint_names: list[str] = urdf_joint_names(self.cfg.urdf)
        self.n = len(self.joint_names)
        self.joint_names_hash = joint_names_hash(self.joint_names)
        #: the scene has the parts (tubes, grasp welds, latch); the bare scene has none
        self.has_parts = self.cfg.scene_kind == "assembly"
        self.spec = build_spec(self.cfg, self.joint_names)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.operator = operator or OperatorProfile()
        #: an operator with ``update(plant) -> (2, 6) array`` (e.g. the teaching operator of
        #: :mod:`pbd_sim.operator`) is called once per tick, before the wrenches are applied;
        #: a scripted :class:`OperatorProfile` gives ``wrenches(t)``
        self._op_update = getattr(self.operator, "update", None)
        m = self.model
        n = self.n
        jid = [m.joint(name).id for name in self.joint_names]
        self.qpos_adr = np.array([m.jnt_qposadr[j] for j in jid])
        self.dof_adr = np.array([m.jnt_dofadr[j] for j in jid])
        self.act_id = np.array([m.actuator(f"{name}_motor").id for name in self.joint_names])
        self.tau_limit = np.array([m.actuator_ctrlrange[a][1] for a in self.act_id])
        self._neg_tau_limit = -self.tau_limit
        self._ctrl_buf = np.zeros(n)
        self._qqd_buf = memoryview(np.zeros(2 * n))  #: packed [q, qdot] for the limit monitor
        self.q_lo = np.array([m.jnt_range[j][0] for j in jid])
        self.q_hi = np.array([m.jnt_range[j][1] for j in jid])
        #: the default start posture (``PlantConfig.q0 = None``): DEFAULT_Q0 on the LWR, the
        #: midpoints of the joint ranges otherwise (0 for an unlimited joint)
        if self.joint_names == LWR_JOINT_NAMES:
            self.q0_default = np.asarray(DEFAULT_Q0, float)
        else:
            limited = np.array([bool(m.jnt_limited[j]) for j in jid])
            self.q0_default = np.clip(np.where(limited, 0.5 * (self.q_lo + self.q_hi), 0.0),
                                      np.where(limited, self.q_lo, -np.inf), np.where(limited, self.q_hi, np.inf))
        self.tcp_body = {a: m.body(name).id for a, name in zip(ARMS, self.cfg.tool_frames)}
        ft_body = {a: m.body(name).id for a, name in zip(ARMS, self.cfg.ft_frames)}
        #: where the operator pushes: the F/T frame's parent link (the LWR's link 7)
        self.wrist_body = {a: int(m.body_parentid[ft_body[a]]) for a in ARMS}
        if self.has_parts:
            self.part_body = {a: m.body(PART_OF_ARM[a]).id for a in ARMS}
            self.part_qadr = {a: m.jnt_qposadr[m.joint(f"{PART_OF_ARM[a]}_free").id] for a in ARMS}
            self.grasp_eq = {a: m.equality(f"grasp_{a}").id for a in ARMS}
            self.latch_eq = m.equality("latch").id
        else:
            self.part_body, self.part_qadr, self.grasp_eq, self.latch_eq = {}, {}, {}, None
        self.ft_adr = {}
        for a in ARMS:
            fs = m.sensor(f"{a}_ft_force").id
            ts = m.sensor(f"{a}_ft_torque").id
            self.ft_adr[a] = (m.sensor_adr[fs], m.sensor_adr[ts])
        self.holds = {a: self.cfg.hold(a) for a in ARMS} if self.has_parts else {}
        self.qdot_limit = urdf_velocity_limits(self.cfg.urdf, self.joint_names)
        self.extra_wrench: dict[str, np.ndarray] = {a: np.zeros(6) for a in ARMS}
        #: external wrenches (nbody x 6) under the operator's, e.g. the viewer's mouse perturbation
        self.xfrc_base = np.zeros((m.nbody, 6))
        self._state_view = None
        self._cmd_view = None
        self._latch_checked = False
        self._wrenches_set = False
        self._state_staged = False
        self._xfrc_base_mv = None
        self._fast = self._bind_fast()
        self.fixture_body = self.fixture_joint = self.fixture_geom = None
        if self.cfg.fixture_stiffness is not None and self.has_parts:
            self.fixture_body = m.body(FIXTURE).id
            self.fixture_joint = m.joint(FIXTURE_JOINT).id
            self.fixture_geom = m.geom(f"{FIXTURE}_geom").id
        if self.has_parts:
            self._site_mouth = m.site(f"{TUBE_A}_mouth").id
            self._site_tip = m.site(f"{TUBE_B}_tip").id
            self._site_mouth_v = self.data.site_xpos[self._site_mouth]  # views (rows of site_xpos)
            self._site_tip_v = self.data.site_xpos[self._site_tip]
        self.gripper_state = [GRIPPER_OPEN, GRIPPER_OPEN]
        self.latched = False
        self.reset()  # the ground-truth monitors, the tick counter and the start posture

    # ------------------------------------------------------------------ setup
    def reset(self, q0: Sequence[float] | None = None, grasped: tuple[bool, bool] | None = None) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q0 = np.asarray(self.q0 if q0 is None else q0, float)
        if q0.shape != (self.n,):
            raise ValueError(f"q0 must have {self.n} entries ({self.cfg.urdf}), got {q0.shape}")
        d.qpos[self.qpos_adr] = q0
        mujoco.mj_kinematics(m, d)
        if self.has_parts:
            self._reset_parts(self.cfg.grasped if grasped is None else grasped)
        else:
            self.gripper_state[:] = [GRIPPER_OPEN, GRIPPER_OPEN]
            self.latched = False
        mujoco.mj_forward(m, d)
        self.contacts = gt.ContactMonitor(m)
        #: the contact monitor's peaks (and their times) when the latch snapped (``None``: not latched)
        self.peak_at_latch: dict | None = None
        self.peak_time_at_latch: dict | None = None
        self.latched_at: float | None = None
        #: the same when both hands had let go of their parts (``None``: not released)
        self.peak_at_release: dict | None = None
        self.peak_time_at_release: dict | None = None
        self.limits = self._new_limit_monitor()
        self.seq = 0
        self._stepped1 = False

    @property
    def q0(self) -> np.ndarray:
        """The start posture: ``PlantConfig.q0``, or :attr:`q0_default` when that is ``None``."""
        return self.q0_default.copy() if self.cfg.q0 is None else np.asarray(self.cfg.q0, float)

    def _reset_parts(self, grasped: tuple[bool, bool]) -> None:
        m, d = self.model, self.data
        for a in ARMS:
            d.eq_active[self.grasp_eq[a]] = 0
        d.eq_active[self.latch_eq] = 0
        self.latched = False
        # parts in the hands (at the hold pose) or parked beside the table
        for i, a in enumerate(ARMS):
            h = self.holds[a]
            if grasped[i]:
                p, q = _pose_mul(d.xpos[self.tcp_body[a]], d.xquat[self.tcp_body[a]], h.pos, h.quat)
            else:
                p, q = self.park_pose(a)
            adr = self.part_qadr[a]
            d.qpos[adr : adr + 3] = p
            d.qpos[adr + 3 : adr + 7] = q
        mujoco.mj_kinematics(m, d)
        for i, a in enumerate(ARMS):
            self.gripper_state[i] = GRIPPER_OPEN
            if grasped[i]:
                self._close(a)

    def _new_limit_monitor(self) -> gt.LimitMonitor:
        return gt.LimitMonitor(self.qpos_adr, self.q_lo, self.q_hi, self.tau_limit,
                               dof_adr=self.dof_adr, qdot_lim=self.qdot_limit)

    def park_pose(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        """Where a part that is not in a hand starts: lying on the table, axis along world x."""
        sp = self.cfg.scene
        r = sp.r_bore + sp.wall if arm == "left" else sp.r_b
        y = sp.table_pos[1] + (0.45 if arm == "left" else -0.45)
        p = np.array([sp.table_pos[0] + 0.1, y, sp.table_height + r + 0.0005])
        return p, from_axis_angle((0, 1, 0), math.pi / 2)

    # ----------------------------------------------------------- grippers
    def _close(self, arm: str) -> bool:
        """Close the gripper: weld the part at its current relative pose if it is in reach."""
        m, d = self.model, self.data
        i = ARMS.index(arm)
        self.gripper_state[i] = GRIPPER_CLOSED
        tb, pb = self.tcp_body[arm], self.part_body[arm]
        rel_p, rel_q = _pose_inv_mul(d.xpos[tb], d.xquat[tb], d.xpos[pb], d.xquat[pb])
        # in reach if the TCP is within grasp_radius of the part's axis, between its ends
        tcp_in_part, _ = _pose_inv_mul(d.xpos[pb], d.xquat[pb], d.xpos[tb], d.xquat[tb])
        length = self.cfg.scene.length_a if arm == "left" else self.cfg.scene.length_b
        if np.hypot(tcp_in_part[0], tcp_in_part[1]) > self.cfg.grasp_radius or not (
            -length <= tcp_in_part[2] <= 0.0
        ):
            return False
        e = self.grasp_eq[arm]
        # weld eq_data: anchor(3), relpose pos(3), relpose quat(4), torquescale(1)
        m.eq_data[e, 0:3] = 0.0
        m.eq_data[e, 3:6] = rel_p
        m.eq_data[e, 6:10] = rel_q
        m.eq_data[e, 10] = 1.0
        d.eq_active[e] = 1
        return True

    def _open(self, arm: str) -> None:
        i = ARMS.index(arm)
        self.gripper_state[i] = GRIPPER_OPEN
        self.data.eq_active[self.grasp_eq[arm]] = 0
        if self.peak_at_release is None and not any(self.holding(a) for a in ARMS):
            # the robot has let go: what the parts meet from now on (the joined tube settling
            # on the pedestal) is no longer the insertion's doing
            self.peak_at_release = dict(self.contacts.peak)
            self.peak_time_at_release = dict(self.contacts.peak_time)

    def set_gripper(self, arm: str, cmd: int) -> None:
        i = ARMS.index(arm)
        if not self.has_parts:
            # bare scene: nothing to grasp; the command is checked and ignored (stays open)
            if cmd not in (GRIPPER_OPEN, GRIPPER_CLOSED):
                raise CommandError(f"gripper command {cmd} for {arm} is neither open (0) nor closed (1)")
            return
        if cmd == GRIPPER_CLOSED and self.gripper_state[i] != GRIPPER_CLOSED:
            self._close(arm)
        elif cmd == GRIPPER_OPEN and self.gripper_state[i] != GRIPPER_OPEN:
            self._open(arm)
        elif cmd not in (GRIPPER_OPEN, GRIPPER_CLOSED):
            raise CommandError(f"gripper command {cmd} for {arm} is neither open (0) nor closed (1)")

    def holding(self, arm: str) -> bool:
        return self.has_parts and bool(self.data.eq_active[self.grasp_eq[arm]])

    def _update_latch(self) -> None:
        if not self.cfg.latch or self.latched or not self.has_parts:
            return
        d = self.data
        # cheap test first: B's tip near A's mouth (this runs every tick; plain floats are
        # cheaper than numpy on 3-vectors). Only a pre-filter: the latch needs |tip - mouth|
        # close to the depth, well inside this bound
        mx, my, mz = self._site_mouth_v.tolist()
        tx, ty, tz = self._site_tip_v.tolist()
        dx, dy, dz = tx - mx, ty - my, tz - mz
        if dx * dx + dy * dy + dz * dz > self.cfg.scene.depth**2 * 1.5:
            return
        r = gt.insertion_result(self.model, d, self.cfg.scene)
        if r.depth_ratio >= self.cfg.latch_depth_ratio and r.misalignment_deg <= gt.MISALIGNMENT_MAX_DEG:
            m, d = self.model, self.data
            pa, pb = self.part_body["left"], self.part_body["right"]
            _, rel_q = _pose_inv_mul(d.xpos[pa], d.xquat[pa], d.xpos[pb], d.xquat[pb])
            # the snap pulls B home: tip at the stop, coaxial, keeping B's current roll
            r = np.zeros(9)
            mujoco.mju_quat2Mat(r, rel_q)
            x = r.reshape(3, 3)[:, 0].copy()
            z = np.array([0.0, 0.0, -1.0])
            x -= (x @ z) * z
            x /= np.linalg.norm(x)
            home = np.column_stack([x, np.cross(z, x), z])
            rel_q = np.zeros(4)
            mujoco.mju_mat2Quat(rel_q, home.flatten())
            rel_p = np.array([0.0, 0.0, -self.cfg.scene.depth])
            e = self.latch_eq
            m.eq_data[e, 0:3] = 0.0
            m.eq_data[e, 3:6] = rel_p
            m.eq_data[e, 6:10] = rel_q
            m.eq_data[e, 10] = 1.0
            d.eq_active[e] = 1
            self.latched = True
            self.latched_at = float(d.time)
            self.peak_at_latch = dict(self.contacts.peak)
            self.peak_time_at_latch = dict(self.contacts.peak_time)

    # ----------------------------------------------------------- measurements
    @property
    def time(self) -> float:
        return float(self.data.time)

    def q(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr].copy()

    def qdot(self) -> np.ndarray:
        return self.data.qvel[self.dof_adr].copy()

    def tau_measured(self) -> np.ndarray:
        return self.data.actuator_force[self.act_id].copy()

    def wrist_wrench(self, arm: str) -> np.ndarray:
        """Wrench [f, t] that the tool side exerts on the arm, in the F/T sensor frame."""
        fa, ta = self.ft_adr[arm]
        s = self.data.sensordata
        return -np.concatenate([s[fa : fa + 3], s[ta : ta + 3]])

    def _bind_fast(self):
        """Views onto the mjData arrays the tick reads and writes (MuJoCo never reallocates them),
        when the joints, motors and F/T sensors have contiguous addresses (the URDF's do);
        ``None`` otherwise (the generic, slower path is used then)."""
        d = self.data
        idx = gt.LimitMonitor._index
        qi, vi, ai = idx(self.qpos_adr), idx(self.dof_adr), idx(self.act_id)
        fl, tl = self.ft_adr["left"]
        fr, tr = self.ft_adr["right"]
        if not all(isinstance(i, slice) for i in (qi, vi, ai)) or [tl, fr, tr] != [fl + 3, fl + 6, fl + 9]:
            return None
        qpos, qvel, act, ctrl = d.qpos[qi], d.qvel[vi], d.actuator_force[ai], d.ctrl[ai]
        # memoryviews: a slice assignment between two of them is a bare memcpy, several times
        # cheaper than np.copyto on arrays this small
        mv = memoryview
        return dataclasses.make_dataclass(
            "_Fast", ["qpos", "qvel", "act", "ctrl", "wrench", "xfrc", "mv_qpos", "mv_qvel", "mv_act", "mv_ctrl"])(
            qpos=qpos, qvel=qvel, act=act, ctrl=ctrl, wrench=d.sensordata[int(fl) : int(fl) + 12],
            xfrc=d.xfrc_applied, mv_qpos=mv(qpos), mv_qvel=mv(qvel), mv_act=mv(act), mv_ctrl=mv(ctrl),
        )

    def _state_views(self, st: PlantState):
        """Views onto ``st``: the first ``n`` entries of q, qdot, tau_measured (the rest stay
        0) and both wrenches (12 contiguous f64, see wire.py), as arrays and memoryviews."""
        v = self._state_view
        if v is None or v[0] is not st:
            n = self.n

            def f64(offset, count):
                # native-order float64 view: ctypes exports "<d", which memoryview cannot assign
                return np.ctypeslib.as_array((ctypes.c_double * count).from_buffer(st, offset)).view(np.float64)

            q, qd, tau = (f64(PlantState.q.offset, n), f64(PlantState.qdot.offset, n),
                          f64(PlantState.tau_measured.offset, n))
            wr = f64(PlantState.wrench_left.offset, 12)
            v = self._state_view = (st, q, qd, tau, wr, memoryview(q), memoryview(qd), memoryview(tau))
        return v

    def fill_state(self, st: PlantState) -> PlantState:
        d = self.data
        f = self._fast
        v = self._state_views(st)
        wr = v[4]
        gs = self.gripper_state
        # seq, layout_version, n_joints, joint_names_hash, gripper_state[2] (u64), sim_time (f64)
        _HEADER.pack_into(st, 0, self.seq, LAYOUT_VERSION, self.n, self.joint_names_hash, gs[0], gs[1], d.time)
        if f is not None:
            v[5][:] = f.mv_qpos
            v[6][:] = f.mv_qvel
            v[7][:] = f.mv_act
            np.negative(f.wrench, out=wr)
            return st
        v[1][:] = d.qpos[self.qpos_adr]
        v[2][:] = d.qvel[self.dof_adr]
        v[3][:] = d.actuator_force[self.act_id]
        sd = d.sensordata
        for k, arm in enumerate(ARMS):
            fa, ta = self.ft_adr[arm]
            np.negative(sd[fa : fa + 3], out=wr[6 * k : 6 * k + 3])
            np.negative(sd[ta : ta + 3], out=wr[6 * k + 3 : 6 * k + 6])
        return st

    def monitor_state(self, st: PlantState | None = None) -> None:
        """Work of tick k (after ``step1``) that needs no command, done while the controller
        computes; :meth:`apply` and :meth:`step2` then skip it, with the same result:

        * the latch check (``mj_step2`` moves no site, the gripper welds do not enter it);
        * the external wrenches (base, operator, extra: none depends on the command);
        * the joint/velocity limit record, from ``st`` (the state of this tick just published:
          its q and qdot are the joints' ``qpos`` and ``qvel``), counted once the command is
          accepted."""
        self._update_latch()
        self._latch_checked = True
        self._apply_wrenches()
        self._wrenches_set = True
        if st is not None and self._fast is not None:
            v, buf, n = self._state_views(st), self._qqd_buf, self.n
            buf[:n] = v[5]
            buf[n:] = v[6]
            self.limits.stage_state(buf)
            self._state_staged = True

    def state(self) -> PlantState:
        return self.fill_state(PlantState())

    # ----------------------------------------------------------- stepping
    def step1(self) -> None:
        """First half of the tick: kinematics/velocities of tick ``self.seq``."""
        mujoco.mj_step1(self.model, self.data)
        self._stepped1 = True
        self._latch_checked = False
        self._wrenches_set = False
        self._state_staged = False

    def apply(self, tau: np.ndarray, gripper: Sequence[int] | None = None) -> None:
        """Set motor torques (clamped; violations counted), grippers and external wrenches."""
        tau = np.asarray(tau, float)
        if gripper is None:
            self._apply(tau, None, None, None)
        else:
            self._apply(tau, int(gripper[0]), int(gripper[1]), None)

    def _apply(self, tau: np.ndarray, g0: int | None, g1: int | None, tau_mv: memoryview | None) -> None:
        """``tau_mv``: a float64 memoryview of ``tau`` (the command's), for the copy into ctrl."""
        lim = self.limits
        f = self._fast
        n = self.n
        ratio = lim.torque_ratio(tau) if f is not None and tau.shape == (n,) else float("nan")
        # within the limits (hence finite): nothing to clamp; otherwise the full checks
        fast = ratio <= 1.0
        # tau . tau is finite iff every entry is (NaN and +-inf propagate): one cheap check
        if not fast and (tau.shape != (n,) or not math.isfinite(float(tau @ tau))):
            raise CommandError(f"torques must be {n} finite numbers ({self.cfg.urdf}), got {tau!r}")
        if g0 is not None and (g0 not in (GRIPPER_OPEN, GRIPPER_CLOSED) or g1 not in (GRIPPER_OPEN, GRIPPER_CLOSED)):
            raise CommandError(f"gripper command {(g0, g1)}: each must be open (0) or closed (1)")
        d = self.data
        staged, self._state_staged = self._state_staged, False
        if fast:
            if staged:
                lim.commit_staged()
            else:
                lim.record_state(f.qpos, f.qvel)
            lim.commit_torque(ratio)
            if tau_mv is None:
                np.copyto(f.ctrl, tau)
            else:
                f.mv_ctrl[:] = tau_mv
        else:
            lim.update(d.qpos, tau, d.qvel)
            np.minimum(np.maximum(tau, self._neg_tau_limit, out=self._ctrl_buf), self.tau_limit, out=self._ctrl_buf)
            d.ctrl[self.act_id] = self._ctrl_buf
        if g0 is not None:
            gs = self.gripper_state
            if g0 != gs[0]:
                self.set_gripper("left", g0)
            if g1 != gs[1]:
                self.set_gripper("right", g1)
        if self._wrenches_set:
            self._wrenches_set = False
        else:
            self._apply_wrenches()

    def _apply_wrenches(self) -> None:
        """xfrc_applied = base + operator + extra wrenches."""
        d = self.data
        f = self._fast
        xf = d.xfrc_applied if f is None else f.xfrc
        xb = self.xfrc_base
        c = self._xfrc_base_mv
        if c is None or c[0] is not xb:
            ok = (f is not None and isinstance(xb, np.ndarray) and xb.dtype == np.float64 and xb.shape == xf.shape
                  and xb.flags.c_contiguous and xb.dtype.isnative)
            c = self._xfrc_base_mv = (xb, memoryview(xb.reshape(-1)) if ok else None,
                                      memoryview(xf.reshape(-1)) if ok else None)
        if c[1] is not None:
            c[2][:] = c[1]
        else:
            np.copyto(xf, xb)
        upd = self._op_update
        if upd is not None:
            w = upd(self)
            xf[self.wrist_body["left"]] += w[0]
            xf[self.wrist_body["right"]] += w[1]
        elif self.operator.segments:
            ops = self.operator.wrenches(d.time)
            for a in ARMS:
                xf[self.wrist_body[a]] += ops[a]
        ew = self.extra_wrench
        wl, wr = ew["left"], ew["right"]
        # any(): cheaper on a 6-list than ndarray.any() (NaN counts as non-zero in both)
        if any(wl.tolist()) or any(wr.tolist()):
            for a in ARMS:
                xf[self.wrist_body[a]] += ew[a]

    def step2(self) -> None:
        """Second half of the tick: constraint forces, integration; then the monitors."""
        if not self._stepped1:
            raise RuntimeError("step2 without step1")
        mujoco.mj_step2(self.model, self.data)
        self._stepped1 = False
        self.contacts.update(self.data)
        if self._latch_checked:
            # done by monitor_state() on the same positions (step2 does not change site poses)
            self._latch_checked = False
        else:
            self._update_latch()
        self.seq += 1

    def step(self, tau: np.ndarray, gripper: Sequence[int] | None = None) -> None:
        """One full tick without IPC (step1, apply, step2)."""
        self.step1()
        self.apply(tau, gripper)
        self.step2()

    def check_command(self, cmd: PlantCommand) -> None:
        """Raise :class:`SequenceError` / :class:`CommandError` if ``cmd`` does not answer the
        current state (tick ``self.seq``)."""
        if cmd.seq != self.seq:
            raise SequenceError(self.seq, cmd.seq)
        self._check_header(cmd.layout_version, cmd.n_joints)

    def _check_header(self, version: int, n_joints: int) -> None:
        if version != LAYOUT_VERSION:
            raise CommandError(f"command layout version {version}, expected {LAYOUT_VERSION}")
        if n_joints != self.n:
            raise CommandError(f"command for {n_joints} joints, the plant's robot ({self.cfg.urdf}) has {self.n}")

    def apply_command(self, cmd: PlantCommand) -> None:
        """:meth:`check_command`, then :meth:`apply` its torques and gripper commands."""
        v = self._cmd_view
        if v is None or v[0] is not cmd:
            # seq, layout_version, n_joints, mode, gripper_cmd[2] (u64) and tau (f64, the first
            # n of them), see wire.py
            hdr = np.ctypeslib.as_array((ctypes.c_uint64 * _CMD_HEADER).from_buffer(cmd, 0))
            tau = np.ctypeslib.as_array((ctypes.c_double * self.n).from_buffer(cmd, PlantCommand.tau.offset)).view(np.float64)
            v = self._cmd_view = (cmd, hdr, tau, memoryview(tau))
        seq, version, n_joints, _mode, g0, g1 = v[1].tolist()
        if seq != self.seq:
            raise SequenceError(self.seq, seq)
        if version != LAYOUT_VERSION or n_joints != self.n:
            self._check_header(version, n_joints)
        self._apply(v[2], g0, g1, v[3])

    def lockstep_tick(self, publish: Callable[[PlantState], None], receive: Callable[[int], PlantCommand]) -> PlantCommand:
        """One lockstep tick: step1, publish state k, receive command k (checked), step2."""
        self.step1()
        publish(self.fill_state(PlantState()))
        cmd = receive(self.seq)
        self.apply_command(cmd)
        self.step2()
        return cmd

    # ----------------------------------------------------------- ground truth
    def insertion(self) -> gt.InsertionResult | None:
        """Tube B in tube A (``None`` in the bare scene: no parts)."""
        if not self.has_parts:
            return None
        return gt.insertion_result(self.model, self.data, self.cfg.scene)

    def seat(self) -> gt.SeatResult | None:
        """Tube A on the pedestal (``None`` in the bare scene: no parts)."""
        if not self.has_parts:
            return None
        return gt.seat_result(self.model, self.data, self.cfg.scene)

    def fixture(self) -> FixtureState | None:
        """Ground truth of the calibration fixture (``None`` without one): the plate's
        displacement along the slide axis (positive = pushed in), its spring force and the
        configured stiffness, plus the normal force the tubes exert on it now."""
        if self.fixture_joint is None:
            return None
        m, d = self.model, self.data
        j = self.fixture_joint
        x = float(d.qpos[m.jnt_qposadr[j]])
        k = float(self.cfg.fixture_stiffness)
        fc = np.zeros(6)
        total = 0.0
        g = self.fixture_geom
        for i in range(d.ncon):
            c = d.contact[i]
            if c.geom1 == g or c.geom2 == g:
                mujoco.mj_contactForce(m, d, i, fc)
                total += float(fc[0])
        return FixtureState(displacement=x, velocity=float(d.qvel[m.jnt_dofadr[j]]), spring_force=k * x,
                            stiffness=k, contact_force=total)

    def gravity_torques(self) -> np.ndarray:
        """Generalised bias forces (gravity + Coriolis) at the actuated joints, from MuJoCo."""
        return self.data.qfrc_bias[self.dof_adr].copy()

"""The assembly scene, built from primitive geoms with ``mujoco.MjSpec``.

Parts (all dimensions in :class:`SceneParams`, SI units):

* **tube A** (outer, held by the left hand): a hollow tube made of a ring of ``n_segments`` boxes.
  Its body frame has the origin at the centre of the *socket mouth* and ``+z`` pointing out of the
  mouth; the tube occupies ``-length_a <= z <= 0``. The socket bore is a regular polygon whose
  inscribed radius is ``r_bore = r_b + clearance / 2`` (diametral clearance ``clearance``, ~1 mm),
  a 45 deg lead-in chamfer of ``chamfer`` sits above the mouth (``0 <= z <= chamfer``), and an
  internal stop ring at ``z = -depth`` (~40 mm) limits the insertion. The bottom end
  (``z = -length_a``) is open so the joined tube slides onto the pedestal peg.
* **tube B** (inner, held by the right hand): a cylinder of radius ``r_b``. Its body frame has the
  origin at the centre of the *tip* that goes into A and ``+z`` pointing out of the tip; the tube
  occupies ``-length_b <= z <= 0``.
* **table**: a box whose top is at ``table_height``.
* **pedestal**: a box on the table with a vertical peg (a capsule: its hemispherical tip is the
  lead-in), ``peg_length`` high above the pedestal top; the joined tube is seated when
  A's bottom face rests on the pedestal top with the peg inside A's bore. Site ``pedestal_top``
  marks the centre of the pedestal top face (``+z`` up).

Insertion depth (ground truth, see :mod:`pbd_sim.ground_truth`) is the distance of B's tip below
A's mouth along A's axis; it equals ``depth`` when B's tip touches the stop ring.

Contact parameters (``solref`` 2 ms time constant with the 0.5 ms timestep, hard ``solimp``,
3 mm walls) are tuned so that an aligned insertion slides in and a misaligned one jams at the
geometric jamming depth instead of tunnelling (``sim/tests/test_sim_parts.py`` shows both).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from .quaternion import from_axis_angle, mul

TIMESTEP = 0.0005

#: body, site and geom-name conventions shared with the plant and the ground-truth queries
TUBE_A = "tube_a"
TUBE_B = "tube_b"
PEDESTAL = "pedestal"
TABLE = "table"


@dataclasses.dataclass(frozen=True)
class SceneParams:
    """Dimensions and contact parameters of the scene."""

    r_b: float = 0.016  #: outer radius of tube B (32 mm OD, a vacuum-cleaner tube)
    clearance: float = 0.001  #: diametral clearance between B and A's bore
    depth: float = 0.040  #: insertion depth: A's mouth to its internal stop
    wall: float = 0.003  #: wall thickness of A (ring boxes)
    chamfer: float = 0.002  #: 45 deg lead-in at A's mouth (radial = axial size)
    stop_height: float = 0.003  #: axial thickness of A's internal stop ring
    stop_inset: float = 0.004  #: how far the stop ring reaches inside B's radius
    length_a: float = 0.20
    length_b: float = 0.20
    mass_a: float = 0.15
    mass_b: float = 0.12
    n_segments: int = 16  #: boxes per ring of A
    b_shape: str = "capsules"  #: B's wall: "capsules" (ring of capsules), "boxes" or "cylinder"
    n_segments_b: int = 16  #: capsules / boxes in B's wall
    capsule_radius: float = 0.003
    multiccd: bool = False
    friction: float = 0.3
    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.0005, 0.5, 2.0)
    # table and pedestal (world frame = robot base frame)
    table_pos: tuple[float, float] = (0.65, 0.0)  #: table centre (x, y)
    table_size: tuple[float, float] = (0.3, 0.6)  #: table half sizes (x, y)
    table_height: float = 0.60  #: z of the table top in the world frame
    pedestal_pos: tuple[float, float] = (0.55, 0.30)  #: pedestal centre (x, y) on the table
    pedestal_half: float = 0.05  #: pedestal half size in x and y
    pedestal_height: float = 0.10  #: pedestal top above the table top
    peg_clearance: float = 0.002  #: diametral clearance between peg and A's bore
    peg_length: float = 0.040

    @property
    def r_bore(self) -> float:
        """Inscribed radius of A's bore polygon."""
        return self.r_b + 0.5 * self.clearance

    @property
    def r_peg(self) -> float:
        return self.r_bore - 0.5 * self.peg_clearance

    @property
    def pedestal_top_z(self) -> float:
        return self.table_height + self.pedestal_height

    def seated_pose_a(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose (pos, quat wxyz) of tube A's body frame when seated on the pedestal."""
        pos = np.array([self.pedestal_pos[0], self.pedestal_pos[1], self.pedestal_top_z + self.length_a])
        return pos, np.array([1.0, 0.0, 0.0, 0.0])


#: collision bits: scene geoms collide with the scene and the robot; robot geoms (see
#: :func:`pbd_sim.plant.build_spec`) collide with the scene only, never with each other
SCENE_CONTYPE = 1
SCENE_CONAFFINITY = 1 | 2
ROBOT_CONTYPE = 2
ROBOT_CONAFFINITY = 0


def _contact_kw(p: SceneParams) -> dict:
    return dict(
        contype=SCENE_CONTYPE,
        conaffinity=SCENE_CONAFFINITY,
        friction=[p.friction, 0.005, 0.0001],
        solref=list(p.solref),
        solimp=list(p.solimp),
        condim=3,
    )


def _ring(body, name: str, n: int, r_in: float, thickness: float, z0: float, z1: float, rgba, kw) -> None:
    """Ring of ``n`` boxes whose inner faces form a regular polygon of inscribed radius ``r_in``
    between heights ``z0 < z1`` (body frame). Neighbouring boxes overlap on the outside, so the
    bore is exactly the polygon."""
    half_w = (r_in + thickness) * math.tan(math.pi / n)
    for i in range(n):
        th = 2 * math.pi * i / n
        rc = r_in + 0.5 * thickness
        body.add_geom(
            name=f"{name}_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * thickness, half_w, 0.5 * (z1 - z0)],
            pos=[rc * math.cos(th), rc * math.sin(th), 0.5 * (z0 + z1)],
            quat=from_axis_angle((0, 0, 1), th),
            rgba=rgba,
            **kw,
        )


def _chamfer_ring(body, name: str, n: int, r_in: float, c: float, thickness: float, rgba, kw) -> None:
    """45 deg lead-in: box faces from (r_in, z=0) to (r_in + c, z=c)."""
    half_w = (r_in + c + thickness) * math.tan(math.pi / n)
    s = math.sqrt(0.5)
    # tilt about the local tangential (y) axis: local x (thickness) -> (s, 0, -s), local z -> (s, 0, s)
    q_tilt = np.array([math.cos(math.pi / 8), 0.0, math.sin(math.pi / 8), 0.0])
    for i in range(n):
        th = 2 * math.pi * i / n
        r_c = r_in + 0.5 * c + 0.5 * thickness * s
        z_c = 0.5 * c - 0.5 * thickness * s
        body.add_geom(
            name=f"{name}_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * thickness, half_w, 0.5 * c * math.sqrt(2.0)],
            pos=[r_c * math.cos(th), r_c * math.sin(th), z_c],
            quat=mul(from_axis_angle((0, 0, 1), th), q_tilt),
            rgba=rgba,
            **kw,
        )


def _tube_inertia(mass: float, r: float, length: float) -> list[float]:
    """Thin-walled tube about its centre: Ixx = Iyy = m (6 r^2 + L^2) / 12, Izz = m r^2."""
    ixx = mass * (6 * r * r + length * length) / 12.0
    return [ixx, ixx, mass * r * r]


def add_tube_a(parent, p: SceneParams, pos=(0, 0, 0), quat=(1, 0, 0, 0), free: bool = True):
    """Add tube A under ``parent`` (a free body when ``free``). Returns the MjsBody."""
    body = parent.add_body(name=TUBE_A, pos=list(pos), quat=list(quat))
    if free:
        body.add_freejoint(name=f"{TUBE_A}_free")
    kw = _contact_kw(p)
    rgba = [0.2, 0.4, 0.8, 1.0]
    _ring(body, f"{TUBE_A}_wall", p.n_segments, p.r_bore, p.wall, -p.length_a, 0.0, rgba, kw)
    _chamfer_ring(body, f"{TUBE_A}_chamfer", p.n_segments, p.r_bore, p.chamfer, p.wall, rgba, kw)
    r_stop = p.r_b - p.stop_inset
    _ring(
        body, f"{TUBE_A}_stop", p.n_segments, r_stop, p.r_bore - r_stop + 0.5 * p.wall,
        -p.depth - p.stop_height, -p.depth, [0.8, 0.3, 0.2, 1.0], kw,
    )
    body.add_site(name=f"{TUBE_A}_mouth", size=[0.003, 0.003, 0.003])
    body.add_site(name=f"{TUBE_A}_bottom", pos=[0, 0, -p.length_a], size=[0.003, 0.003, 0.003])
    body.explicitinertial = True
    body.mass = p.mass_a
    body.ipos = [0.0, 0.0, -0.5 * p.length_a]
    body.inertia = _tube_inertia(p.mass_a, p.r_bore + 0.5 * p.wall, p.length_a)
    return body


def add_tube_b(parent, p: SceneParams, pos=(0, 0, 0), quat=(1, 0, 0, 0), free: bool = True):
    """Add tube B under ``parent`` (a free body when ``free``). Returns the MjsBody."""
    body = parent.add_body(name=TUBE_B, pos=list(pos), quat=list(quat))
    if free:
        body.add_freejoint(name=f"{TUBE_B}_free")
    kw = _contact_kw(p)
    rgba = [0.8, 0.7, 0.2, 1.0]
    if p.b_shape == "cylinder":
        body.add_geom(
            name=f"{TUBE_B}_shell",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[p.r_b, 0.5 * p.length_b, 0.0],
            pos=[0.0, 0.0, -0.5 * p.length_b],
            rgba=rgba,
            **kw,
        )
    elif p.b_shape == "boxes":
        # outer faces at r_b (inscribed radius of the outer polygon)
        _ring(body, f"{TUBE_B}_wall", p.n_segments_b, p.r_b - p.wall, p.wall, -p.length_b, 0.0, rgba, kw)
    elif p.b_shape == "capsules":
        rc = p.capsule_radius
        for i in range(p.n_segments_b):
            th = 2 * math.pi * i / p.n_segments_b
            r = p.r_b - rc
            x, y = r * math.cos(th), r * math.sin(th)
            body.add_geom(
                name=f"{TUBE_B}_wall_{i}",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[x, y, -p.length_b + rc, x, y, -rc],
                size=[rc, 0, 0],
                rgba=rgba,
                **kw,
            )
    else:
        raise ValueError(f"unknown b_shape {p.b_shape!r}")
    body.add_site(name=f"{TUBE_B}_tip", size=[0.003, 0.003, 0.003])
    body.explicitinertial = True
    body.mass = p.mass_b
    body.ipos = [0.0, 0.0, -0.5 * p.length_b]
    body.inertia = _tube_inertia(p.mass_b, p.r_b, p.length_b)
    return body


def add_table_and_pedestal(spec: mujoco.MjSpec, p: SceneParams) -> None:
    wb = spec.worldbody
    kw = _contact_kw(p)
    tx, ty = p.table_pos
    wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.1],
                rgba=[0.9, 0.9, 0.9, 1.0], **kw)
    wb.add_geom(
        name=TABLE,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[p.table_size[0], p.table_size[1], 0.02],
        pos=[tx, ty, p.table_height - 0.02],
        rgba=[0.6, 0.5, 0.4, 1.0],
        **kw,
    )
    ped = wb.add_body(name=PEDESTAL, pos=[p.pedestal_pos[0], p.pedestal_pos[1], p.pedestal_top_z])
    ped.add_geom(
        name=f"{PEDESTAL}_block",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[p.pedestal_half, p.pedestal_half, 0.5 * p.pedestal_height],
        pos=[0, 0, -0.5 * p.pedestal_height],
        rgba=[0.5, 0.5, 0.5, 1.0],
        **kw,
    )
    # a capsule: cylindrical over its length with a hemispherical tip as the lead-in
    ped.add_geom(
        name=f"{PEDESTAL}_peg",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, 0.0, 0.0, p.peg_length - p.r_peg],
        size=[p.r_peg, 0.0, 0.0],
        rgba=[0.4, 0.4, 0.45, 1.0],
        **kw,
    )
    ped.add_site(name=f"{PEDESTAL}_top", size=[0.003, 0.003, 0.003])


def set_options(spec: mujoco.MjSpec) -> None:
    """Timestep 0.5 ms, implicit-in-velocity integration, elliptic friction cones, one
    constraint island.

    Constraint islands are off (``mjDSBL_ISLAND``): the scene has at most two or three coupled
    groups of a few dozen rows, where finding islands every step costs more than it saves
    (~10 % of a plant step); the solution is the same up to rounding (same contact peaks, same
    insertion results), not bit for bit the one with islands."""
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 1.0
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND


def parts_spec(p: SceneParams | None = None, a_pos=(0.0, 0.0, 0.3)) -> mujoco.MjSpec:
    """Robot-free scene for physics tests: tube A fixed to the world with its mouth at ``a_pos``
    (axis vertical, mouth up), tube B free (positioned by the caller), table and pedestal."""
    p = p or SceneParams()
    spec = mujoco.MjSpec()
    spec.modelname = "pbd_parts"
    set_options(spec)
    add_table_and_pedestal(spec, p)
    add_tube_a(spec.worldbody, p, pos=a_pos, free=False)
    add_tube_b(spec.worldbody, p, pos=(0.0, 0.0, 0.6), quat=(0.0, 1.0, 0.0, 0.0), free=True)
    return spec


# --------------------------------------------------------------------------- calibration fixture
#: name conventions of the calibration fixture (a spring-loaded plate on a slide joint)
FIXTURE = "fixture_plate"
FIXTURE_JOINT = "fixture_slide"


@dataclasses.dataclass(frozen=True)
class FixtureParams:
    """A plate on a slide joint with a linear spring: ground truth for a stiffness estimator.

    The plate sits off to the side of the task (which happens around x 0.45-0.6,
    y -0.2..0.35, z 0.85-1.05, the pedestal at (0.55, 0.30)), in reach of the right arm holding
    tube B with B's axis along ``-normal`` (world -y): the right TCP at about
    ``face_point + (length_b - 0.06 + gap) * normal`` with its x axis along ``-normal`` and z down
    (checked by IK, ``sim/tests/test_fixture.py``). Pushing B's tip into the face along ``axis``
    compresses the spring: the plate moves by ``F / k`` along ``axis``.

    The plate only collides with the tubes (collision bits of the scene, not the robot's, and
    contact exclusions with the world body and the pedestal)."""

    centre: tuple[float, float, float] = (0.55, -0.45, 0.95)  #: plate centre at rest [m], world
    #: outward face normal (towards the task: the side B's tip comes from)
    normal: tuple[float, float, float] = (0.0, 1.0, 0.0)
    half_size: tuple[float, float] = (0.06, 0.06)  #: face half sizes (world x, z) [m]
    half_thickness: float = 0.005  #: along the normal [m]
    mass: float = 0.2  #: plate mass [kg]
    damping_ratio: float = 0.3  #: slide damping = 2 * ratio * sqrt(k m)
    travel: float = 0.05  #: joint range +- [m] (a backstop; 40 N on 2 kN/m is 20 mm)

    @property
    def axis(self) -> np.ndarray:
        """Slide axis = push direction (into the plate, ``-normal``); the joint coordinate is the
        plate's displacement along it (positive = pushed in)."""
        return -np.asarray(self.normal, float)

    @property
    def face_point(self) -> np.ndarray:
        """Centre of the outward face at rest (where B's tip touches first)."""
        return np.asarray(self.centre, float) + self.half_thickness * np.asarray(self.normal, float)


#: documented stiffness settings of the fixture [N/m] (soft and stiff environment)
FIXTURE_STIFFNESS_SOFT = 2000.0
FIXTURE_STIFFNESS_STIFF = 20000.0
FIXTURE_DEFAULT = FixtureParams()


def add_fixture(spec: mujoco.MjSpec, p: SceneParams, f: FixtureParams, stiffness: float) -> None:
    """Add the spring-loaded plate (body :data:`FIXTURE`, slide joint :data:`FIXTURE_JOINT`)."""
    if not (math.isfinite(stiffness) and stiffness > 0.0):
        raise ValueError(f"fixture stiffness must be a positive finite number, got {stiffness!r}")
    n = np.asarray(f.normal, float)
    if abs(np.linalg.norm(n) - 1.0) > 1e-9:
        raise ValueError(f"fixture normal must be a unit vector, got {f.normal}")
    # plate frame: z along the slide axis (push direction)
    z = -n
    x = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    rot = np.column_stack([x, np.cross(z, x), z])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    body = spec.worldbody.add_body(name=FIXTURE, pos=list(f.centre), quat=quat.tolist())
    damping = 2.0 * f.damping_ratio * math.sqrt(stiffness * f.mass)
    body.add_joint(name=FIXTURE_JOINT, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, 1.0],
                   stiffness=[stiffness, 0.0, 0.0], springref=0.0, damping=[damping, 0.0, 0.0],
                   range=[-f.travel, f.travel], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
    kw = _contact_kw(p)
    # contype 1 / conaffinity 1: the tubes (contype 1) hit it, the robot (contype 2) does not
    kw["conaffinity"] = SCENE_CONTYPE
    body.add_geom(name=f"{FIXTURE}_geom", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[f.half_size[0], f.half_size[1], f.half_thickness],
                  rgba=[0.2, 0.7, 0.3, 1.0], **kw)
    body.add_site(name=f"{FIXTURE}_face", pos=[0.0, 0.0, -f.half_thickness], size=[0.003, 0.003, 0.003])
    body.explicitinertial = True
    body.mass = f.mass
    body.ipos = [0.0, 0.0, 0.0]
    i = f.mass / 12.0
    hx, hy, ht = f.half_size[0], f.half_size[1], f.half_thickness
    body.inertia = [i * 4 * (hy * hy + ht * ht), i * 4 * (hx * hx + ht * ht), i * 4 * (hx * hx + hy * hy)]
    # no contacts with the static scene (world body: floor, table) or the pedestal
    spec.add_exclude(bodyname1="world", bodyname2=FIXTURE)
    spec.add_exclude(bodyname1=PEDESTAL, bodyname2=FIXTURE)

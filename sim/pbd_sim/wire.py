"""ctypes mirror of the wire contract defined in ``crates/rt-ctrl/src/wire.rs``.

The Rust file is the single source of truth; ``sim/tests/test_sim_wire.py`` compares these
structures against the JSON printed by ``pbd-ctrl wire-layout`` (sizes, offsets, element types,
type names), so a change on one side that is not made on the other fails the tests.

Layout version 2 (all fields 8 bytes, ``#[repr(C)]``, no padding). The joint arrays have room
for ``MAX_JOINTS`` = 32 joints; only the first ``n_joints`` entries are meaningful, the rest are 0.
The joint order is the robot's: :func:`urdf_joint_names` of its URDF (for the default robot,
``models/bimanual_lwr4.urdf``: :data:`LWR_JOINT_NAMES`, ``torso_joint``, ``left_joint_1..7``,
``right_joint_1..7``); ``joint_names_hash`` (:func:`joint_names_hash`) lets the controller check
it drives the robot it was configured for. Wrenches ``[fx, fy, fz, tx, ty, tz]`` in the wrist F/T
sensor frame, the wrench the tool side exerts on the arm:

``PlantState`` (type name ``pbd::PlantState``, 8 * (6 + 1 + 3 * 32 + 12) = 920 bytes)::

    u64 seq; u64 layout_version; u64 n_joints; u64 joint_names_hash; u64 gripper_state[2];
    f64 sim_time; f64 q[32]; f64 qdot[32]; f64 tau_measured[32];
    f64 wrench_left[6]; f64 wrench_right[6]

``PlantCommand`` (type name ``pbd::PlantCommand``, 8 * (6 + 32) = 304 bytes)::

    u64 seq; u64 layout_version; u64 n_joints; u64 mode; u64 gripper_cmd[2]; f64 tau[32]
"""

from __future__ import annotations

import ctypes
import xml.etree.ElementTree as ET

MAX_JOINTS = 32
N_ARMS = 2
LAYOUT_VERSION = 2

GRIPPER_OPEN = 0
GRIPPER_CLOSED = 1

#: wire order of the default robot (``models/bimanual_lwr4.urdf``, 15 joints)
LWR_JOINT_NAMES = (
    ["torso_joint"] + [f"left_joint_{i}" for i in range(1, 8)] + [f"right_joint_{i}" for i in range(1, 8)]
)

#: URDF joint types that carry a wire entry (one dof each); fixed, floating and planar carry none
ACTUATED_TYPES = ("revolute", "continuous", "prismatic")

_FNV_OFFSET = 0xCBF29CE484222325
_FNV_PRIME = 0x100000001B3


def joint_names_hash(names) -> int:
    """FNV-1a 64-bit over the UTF-8 bytes of each name followed by one 0 byte, in wire order."""
    h = _FNV_OFFSET
    for name in names:
        for b in name.encode("utf-8") + b"\0":
            h = ((h ^ b) * _FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return h


def urdf_joint_names(path_or_text: str) -> list[str]:
    """Wire order of a URDF (a file path or the XML text itself): its revolute, continuous and
    prismatic joints in document order, mimic joints excluded."""
    text = path_or_text.lstrip()
    if text.startswith("<"):
        where, root = "URDF text", ET.fromstring(text)
    else:
        where = path_or_text
        try:
            root = ET.parse(path_or_text).getroot()
        except (OSError, ET.ParseError) as e:
            raise ValueError(f"{where}: cannot read the URDF: {e}") from e
    names = [j.get("name") for j in root.iter("joint")
             if j.get("type") in ACTUATED_TYPES and j.find("mimic") is None]
    if not names:
        raise ValueError(f"{where}: no revolute, continuous or prismatic joint")
    if len(names) > MAX_JOINTS:
        raise ValueError(f"{where}: {len(names)} joints, the wire carries at most {MAX_JOINTS}")
    if None in names or len(set(names)) != len(names):
        raise ValueError(f"{where}: joint names must be present and unique")
    return names


class Mode:
    """Mirror of ``wire::mode``."""

    ZERO_TORQUE = 0
    HOLD = 1
    TEACH = 2
    PLAY = 3
    ECHO = 100


class PlantState(ctypes.Structure):
    """Plant -> controller, one per tick (see ``wire.rs``)."""

    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("layout_version", ctypes.c_uint64),
        ("n_joints", ctypes.c_uint64),
        ("joint_names_hash", ctypes.c_uint64),
        ("gripper_state", ctypes.c_uint64 * N_ARMS),
        ("sim_time", ctypes.c_double),
        ("q", ctypes.c_double * MAX_JOINTS),
        ("qdot", ctypes.c_double * MAX_JOINTS),
        ("tau_measured", ctypes.c_double * MAX_JOINTS),
        ("wrench_left", ctypes.c_double * 6),
        ("wrench_right", ctypes.c_double * 6),
    ]

    @staticmethod
    def type_name() -> str:
        return "pbd::PlantState"


class PlantCommand(ctypes.Structure):
    """Controller -> plant, one per state, same ``seq`` (see ``wire.rs``)."""

    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("layout_version", ctypes.c_uint64),
        ("n_joints", ctypes.c_uint64),
        ("mode", ctypes.c_uint64),
        ("gripper_cmd", ctypes.c_uint64 * N_ARMS),
        ("tau", ctypes.c_double * MAX_JOINTS),
    ]

    @staticmethod
    def type_name() -> str:
        return "pbd::PlantCommand"


def _elem_name(t) -> tuple[str, int]:
    if hasattr(t, "_length_"):
        e, n = t._type_, t._length_
    else:
        e, n = t, 1
    if e is ctypes.c_uint64:
        return "u64", n
    if e is ctypes.c_double:
        return "f64", n
    raise TypeError(f"wire field of type {e!r}: only u64 and f64 are allowed")


def layout(cls) -> dict:
    """Same shape as one struct entry of ``pbd-ctrl wire-layout``."""
    fields = []
    for name, t in cls._fields_:
        elem, count = _elem_name(t)
        fields.append({"name": name, "offset": getattr(cls, name).offset, "elem": elem, "count": count})
    return {
        "type_name": cls.type_name(),
        "size": ctypes.sizeof(cls),
        "align": ctypes.alignment(cls),
        "fields": fields,
    }


def layout_dict() -> dict:
    return {
        "layout_version": LAYOUT_VERSION,
        "max_joints": MAX_JOINTS,
        "state": layout(PlantState),
        "command": layout(PlantCommand),
    }

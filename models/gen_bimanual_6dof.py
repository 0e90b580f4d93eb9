#!/usr/bin/env python3
"""Generates models/bimanual_6dof.urdf (run from the repository root; the output is committed).

A second robot for the plant and the controller, deliberately unlike the LWR of
models/gen_bimanual_lwr4.py: two 6-joint arms (12 joints, no torso) of a UR5-like geometry
(shoulder pan, shoulder lift, elbow, three wrist joints with the UR's lateral offsets), scaled
by ~0.75 so that both tool points reach a shared workspace in front of the base. The arms stand
on a fixed base (the root link ``base_link``, fixed to the world) 0.3 m apart, shoulders at
z = 0.8 m; the first link of each arm (``l_shoulder_link`` / ``r_shoulder_link``) is a child of
the base. Joint names ``l_shoulder_pan, l_shoulder_lift, l_elbow, l_wrist_1, l_wrist_2,
l_wrist_3`` (and ``r_...``), wrist F/T frames ``l_wrist_ft`` / ``r_wrist_ft`` (fixed children of
the last link, z along the flange normal), tool frames ``l_tool0`` / ``r_tool0`` (fixed, 0.1 m
beyond the F/T frame along its z).

At q = 0 an arm stands upright (upper arm and forearm along world z), the wrist_2 axis points
forward (world x) and the flange sideways (world y); every frame is then parallel to the world.

Inertias: every moving link is a uniform solid cylinder of the stated mass and dimensions along
its stated axis, the inertia tensor about the COM from the textbook formula
    cylinder (axis a): I_aa = m r^2 / 2, the two others m (3 r^2 + L^2) / 12,
so they are physically consistent (positive definite, triangle inequality) by construction.
Masses are design values, not identified ones. Geometry: the same cylinders as ``<visual>``
elements, primitives only (MuJoCo needs no mesh files); like the LWR file there are no
``<collision>`` elements, the plant makes the visual geoms collide with the scene. No joint
damping/friction/armature.

Nominal configuration ``Q_NOMINAL`` (wire order l_shoulder_pan .. l_wrist_3, r_shoulder_pan ..
r_wrist_3, rad), from a damped least-squares IK on this URDF: left tool0 at (0.45, 0.075, 0.75),
right tool0 at (0.45, -0.075, 0.75), both pointing down (tool z = -world z) with their x axes
forward (world x), elbows bent ("elbow up"), wrist_2 at -90 deg (farthest from the wrist
singularity at 0 / 180 deg), at least 0.98 rad from every joint limit:

    Q_NOMINAL = (-0.341, 0.67, 1.822, -2.492, -1.571, -0.341,
                 -0.011, 0.67, 1.822, -2.492, -1.571, -0.011)

The arms are identical (not mirrored), so the lateral offsets make the two pan angles differ.
Joint limits: +-180 deg pan and lift, +-160 deg elbow, +-360 deg wrists (as on a UR5).
"""

import math
import sys

# wire order of one arm: (name, axis, origin in the parent link, lower, upper [rad], effort N m,
# velocity rad/s). The parent of the first joint is the base, of each other one the previous link.
D1 = 0.09  # shoulder pan to shoulder lift, up
SHOULDER_OFFSET = 0.10  # lateral (y) offset of the shoulder lift joint
ELBOW_OFFSET = 0.09  # lateral (-y) offset of the elbow joint
A2 = 0.32  # upper arm
A3 = 0.29  # forearm
D4 = 0.07  # wrist 1 to wrist 2, lateral (y)
D5 = 0.075  # wrist 2 to wrist 3, forward (x)
D6 = 0.06  # wrist 3 to the flange = F/T sensor frame, lateral (y)
TOOL = 0.10  # flange to the tool point, along the flange normal
PI = math.pi
JOINTS = [
    ("shoulder_pan", "0 0 1", (0.0, 0.0, 0.0), -PI, PI, 150, 2.5),
    ("shoulder_lift", "0 1 0", (0.0, SHOULDER_OFFSET, D1), -PI, PI, 150, 2.5),
    ("elbow", "0 1 0", (0.0, -ELBOW_OFFSET, A2), -2.8, 2.8, 150, 3.0),
    ("wrist_1", "0 1 0", (0.0, 0.0, A3), -2 * PI, 2 * PI, 28, 3.0),
    ("wrist_2", "1 0 0", (0.0, D4, 0.0), -2 * PI, 2 * PI, 28, 3.0),
    ("wrist_3", "0 1 0", (D5, 0.0, 0.0), -2 * PI, 2 * PI, 28, 3.0),
]
# per link (child of the joint above): (name, mass, radius, length, cylinder axis, com = centre)
LINKS = [
    ("shoulder_link", 2.5, 0.055, 0.12, "z", (0.0, 0.0, 0.06)),
    ("upper_arm_link", 5.0, 0.050, A2, "z", (0.0, 0.0, A2 / 2)),
    ("forearm_link", 1.8, 0.040, A3, "z", (0.0, 0.0, A3 / 2)),
    ("wrist_1_link", 0.8, 0.040, 0.08, "y", (0.0, D4 / 2, 0.0)),
    ("wrist_2_link", 0.8, 0.040, 0.08, "x", (D5 / 2, 0.0, 0.0)),
    ("wrist_3_link", 0.25, 0.035, 0.05, "y", (0.0, D6 / 2, 0.0)),
]
MOUNT_Z = 0.8  # shoulder pan joints above the floor (world z)
MOUNT_Y = 0.15  # arms 0.3 m apart
BASE = (0.20, 0.50, 0.05)  # the base plate under both arms (box size), top at MOUNT_Z
# flange frame: z along wrist_3's y (the flange normal): rotate by -90 deg about x
FLANGE_RPY = (-PI / 2, 0.0, 0.0)

Q_NOMINAL = (
    -0.341, 0.67, 1.822, -2.492, -1.571, -0.341,
    -0.011, 0.67, 1.822, -2.492, -1.571, -0.011,
)

ARMS = (("l", MOUNT_Y), ("r", -MOUNT_Y))


def joint_names() -> list[str]:
    """The wire order: l_shoulder_pan .. l_wrist_3, r_shoulder_pan .. r_wrist_3."""
    return [f"{side}_{j[0]}" for side, _ in ARMS for j in JOINTS]


def cyl(m, r, L, axis):
    a, o = m * r * r / 2.0, m * (3 * r * r + L * L) / 12.0
    return {"x": (a, o, o), "y": (o, a, o), "z": (o, o, a)}[axis]


CYL_RPY = {"x": (0.0, PI / 2, 0.0), "y": (PI / 2, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}  # URDF cylinders are along z


def xyz(v):
    return " ".join(f"{x:.9g}" for x in v)


def inertial(m, com, i):
    return (
        f'    <inertial>\n      <origin xyz="{xyz(com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{m:.6g}"/>\n'
        f'      <inertia ixx="{i[0]:.9g}" ixy="0" ixz="0" iyy="{i[1]:.9g}" iyz="0" izz="{i[2]:.9g}"/>\n'
        f"    </inertial>\n"
    )


def cyl_geom(r, L, com, axis):
    return (
        f'    <visual>\n      <origin xyz="{xyz(com)}" rpy="{xyz(CYL_RPY[axis])}"/>\n'
        f'      <geometry><cylinder radius="{r:.6g}" length="{L:.6g}"/></geometry>\n'
        f'      <material name="steel_blue"/>\n    </visual>\n'
    )


def arm(side, y):
    out = []
    parent = "base_link"
    for k, ((jn, axis, origin, lo, hi, eff, vel), (ln, m, r, L, ax, com)) in enumerate(zip(JOINTS, LINKS)):
        link = f"{side}_{ln}"
        out.append(
            f'  <link name="{link}">\n' + inertial(m, com, cyl(m, r, L, ax)) + cyl_geom(r, L, com, ax) + "  </link>\n"
        )
        o = (origin[0], origin[1] + y, origin[2] + MOUNT_Z) if k == 0 else origin
        out.append(
            f'  <joint name="{side}_{jn}" type="revolute">\n    <parent link="{parent}"/>\n'
            f'    <child link="{link}"/>\n    <origin xyz="{xyz(o)}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{lo:.9f}" upper="{hi:.9f}" effort="{eff}" velocity="{vel}"/>\n'
            f"  </joint>\n"
        )
        parent = link
    out.append(f"  <!-- {side} wrist force/torque sensor frame at the flange, z along the flange normal (a frame) -->\n")
    out.append(f'  <link name="{side}_wrist_ft"/>\n')
    out.append(
        f'  <joint name="{side}_wrist_ft_joint" type="fixed">\n    <parent link="{parent}"/>\n'
        f'    <child link="{side}_wrist_ft"/>\n    <origin xyz="0 {D6:.6g} 0" rpy="{xyz(FLANGE_RPY)}"/>\n  </joint>\n'
    )
    out.append(f"  <!-- {side} tool point, {TOOL} m beyond the flange along its z axis -->\n")
    out.append(f'  <link name="{side}_tool0"/>\n')
    out.append(
        f'  <joint name="{side}_tool0_joint" type="fixed">\n    <parent link="{side}_wrist_ft"/>\n'
        f'    <child link="{side}_tool0"/>\n    <origin xyz="0 0 {TOOL:.6g}" rpy="0 0 0"/>\n  </joint>\n'
    )
    return "".join(out)


def main():
    a, b, c = BASE
    qn = ", ".join(f"{v:g}" for v in Q_NOMINAL)
    s = []
    s.append('<?xml version="1.0"?>\n')
    s.append("<!-- GENERATED by models/gen_bimanual_6dof.py: edit the generator, not this file.\n")
    s.append("     Bi-manual robot: two UR5-like 6-joint arms, 0.3 m apart on a fixed base, shoulders at\n")
    s.append("     z = 0.8 m. 12 joints: l_shoulder_pan, l_shoulder_lift, l_elbow, l_wrist_1..3, then r_...\n")
    s.append("     F/T frames l_wrist_ft / r_wrist_ft, tool frames l_tool0 / r_tool0 (0.1 m beyond).\n")
    s.append("     Inertias: uniform solid cylinders, see the generator's docstring. Primitive geometry only.\n")
    s.append("     No joint damping/friction/armature.\n")
    s.append(f"     Q_NOMINAL (wire order, rad): [{qn}]\n")
    s.append("     tool0 at (0.45, +-0.075, 0.75), pointing down, elbows bent. -->\n")
    s.append('<robot name="bimanual_6dof">\n')
    s.append("  <!-- MuJoCo URDF import: keep fixed frames (sensor, tool) as bodies and keep visuals -->\n")
    s.append('  <mujoco>\n    <compiler discardvisual="false" fusestatic="false"/>\n  </mujoco>\n')
    s.append('  <material name="steel_blue"><color rgba="0.3 0.45 0.7 1"/></material>\n')
    s.append('  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>\n')
    s.append("  <!-- the fixed base (the root: fixed to the world), its plate's top at the shoulders -->\n")
    s.append(
        '  <link name="base_link">\n'
        f'    <visual>\n      <origin xyz="0 0 {MOUNT_Z - c / 2:.6g}" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{a} {b} {c}"/></geometry>\n      <material name="grey"/>\n    </visual>\n'
        "  </link>\n"
    )
    for side, y in ARMS:
        s.append(arm(side, y))
    s.append("</robot>\n")
    text = "".join(s)
    path = sys.argv[1] if len(sys.argv) > 1 else "models/bimanual_6dof.urdf"
    with open(path, "w") as f:
        f.write(text)


if __name__ == "__main__":
    main()

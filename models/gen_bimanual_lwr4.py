#!/usr/bin/env python3
"""Generates models/bimanual_lwr4.urdf (run from the repository root; the output is committed).

The URDF is the single source of truth for the robot; this script only documents how its
numbers were obtained. Kinematics and limits: docs/architecture.md section 10 (KUKA LWR-4 facts).
Inertias: every moving link is modelled as a uniform solid cylinder (or box for the torso)
of the stated mass and dimensions, with the centre of mass offset from the joint axis as
noted; the inertia tensor about the COM follows from the textbook formulas
    cylinder (axis z): Ixx = Iyy = m (3 r^2 + L^2) / 12,  Izz = m r^2 / 2
    box (a, b, c):     Ixx = m (b^2 + c^2) / 12, ...
which makes them physically consistent (positive definite, triangle inequality) by
construction. Masses are in the ranges given in docs/architecture.md section 10 (links 1-5 ~2-2.5 kg, link 6
~1.1-1.5 kg, link 7 ~0.1-0.3 kg); they are design values, not identified LWR parameters.
"""

import math
import sys

DEG = math.pi / 180.0

# LWR-4, per joint: (axis, offset of this joint from the previous one along z, limit deg,
# effort N m, velocity deg/s). Base to A2 = 0.1105 + 0.2 = 0.3105; A2 to A4 = 0.4;
# A4 to A6 = 0.2 + 0.19 = 0.39; A6 to flange = 0.078 (joint 7 sits at the wrist point A6).
JOINTS = [
    ("0 0 1", 0.1105, 170, 176, 110),
    ("0 -1 0", 0.2000, 120, 176, 110),
    ("0 0 1", 0.2000, 170, 100, 128),
    ("0 1 0", 0.2000, 120, 100, 128),
    ("0 0 1", 0.2000, 170, 100, 204),
    ("0 -1 0", 0.1900, 120, 38, 184),
    ("0 0 1", 0.0000, 170, 38, 184),
]
FLANGE = 0.078  # A6 (joint 7 origin) to the flange = F/T sensor frame
TOOL = 0.12  # flange to TCP: a short tool
# Per link 1..7: (mass, radius, length, com xyz in the link frame)
LINKS = [
    (2.35, 0.060, 0.20, (0.0, 0.010, 0.100)),
    (2.30, 0.060, 0.20, (0.0, -0.010, 0.100)),
    (2.25, 0.060, 0.20, (0.0, 0.010, 0.100)),
    (2.20, 0.060, 0.20, (0.0, -0.010, 0.100)),
    (2.10, 0.055, 0.19, (0.0, 0.010, 0.090)),
    (1.30, 0.050, 0.12, (0.0, 0.005, 0.000)),
    (0.25, 0.040, 0.03, (0.0, 0.000, 0.060)),
]
ARM_BASE = (2.0, 0.07, 0.11)  # fixed base of each arm (mass, radius, height)
TORSO = (15.0, (0.20, 1.00, 0.30), (0.0, 0.0, 0.10))  # mass, box size, com
TORSO_HEIGHT = 0.6  # torso joint above the floor/base frame
MOUNT_Z = 0.2  # arm bases above the torso joint frame (world z 0.8)
MOUNT_Y = 0.4  # arms 0.8 m apart


def cyl(m, r, L):
    ixx = m * (3 * r * r + L * L) / 12.0
    return ixx, ixx, m * r * r / 2.0


def box(m, a, b, c):
    return m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0


def inertial(m, com, i):
    return (
        f'    <inertial>\n      <origin xyz="{com[0]:.6g} {com[1]:.6g} {com[2]:.6g}" rpy="0 0 0"/>\n'
        f'      <mass value="{m:.6g}"/>\n'
        f'      <inertia ixx="{i[0]:.9g}" ixy="0" ixz="0" iyy="{i[1]:.9g}" iyz="0" izz="{i[2]:.9g}"/>\n'
        f"    </inertial>\n"
    )


def cyl_visual(r, L, z):
    return (
        f'    <visual>\n      <origin xyz="0 0 {z:.6g}" rpy="0 0 0"/>\n'
        f'      <geometry><cylinder radius="{r:.6g}" length="{L:.6g}"/></geometry>\n'
        f'      <material name="lwr_orange"/>\n    </visual>\n'
    )


def arm(side, y):
    out = []
    m, r, h = ARM_BASE
    out.append(f'  <link name="{side}_link_0">\n' + inertial(m, (0, 0, h / 2), cyl(m, r, h)) + cyl_visual(r, h, h / 2) + "  </link>\n")
    out.append(
        f'  <joint name="{side}_arm_mount" type="fixed">\n    <parent link="torso_link"/>\n'
        f'    <child link="{side}_link_0"/>\n    <origin xyz="0 {y:.6g} {MOUNT_Z:.6g}" rpy="0 0 0"/>\n  </joint>\n'
    )
    parent = f"{side}_link_0"
    for k, ((axis, off, lim, eff, vel), (m, r, L, com)) in enumerate(zip(JOINTS, LINKS), start=1):
        link = f"{side}_link_{k}"
        out.append(
            f'  <link name="{link}">\n' + inertial(m, com, cyl(m, r, L)) + cyl_visual(r, L, com[2]) + "  </link>\n"
        )
        out.append(
            f'  <joint name="{side}_joint_{k}" type="revolute">\n    <parent link="{parent}"/>\n'
            f'    <child link="{link}"/>\n    <origin xyz="0 0 {off:.6g}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{-lim * DEG:.9f}" upper="{lim * DEG:.9f}" effort="{eff}" velocity="{vel * DEG:.9f}"/>\n'
            f"  </joint>\n"
        )
        parent = link
    out.append(f'  <!-- {side} wrist force/torque sensor frame at the flange (no inertia: a frame) -->\n')
    out.append(f'  <link name="{side}_ft_sensor"/>\n')
    out.append(
        f'  <joint name="{side}_ft_sensor_joint" type="fixed">\n    <parent link="{side}_link_7"/>\n'
        f'    <child link="{side}_ft_sensor"/>\n    <origin xyz="0 0 {FLANGE}" rpy="0 0 0"/>\n  </joint>\n'
    )
    out.append(f'  <!-- {side} tool centre point, {TOOL} m beyond the flange along the flange z axis -->\n')
    out.append(f'  <link name="{side}_tcp"/>\n')
    out.append(
        f'  <joint name="{side}_tcp_joint" type="fixed">\n    <parent link="{side}_ft_sensor"/>\n'
        f'    <child link="{side}_tcp"/>\n    <origin xyz="0 0 {TOOL}" rpy="0 0 0"/>\n  </joint>\n'
    )
    return "".join(out)


def main():
    tm, (a, b, c), tcom = TORSO
    s = []
    s.append('<?xml version="1.0"?>\n')
    s.append("<!-- GENERATED by models/gen_bimanual_lwr4.py: edit the generator, not this file.\n")
    s.append("     Bi-manual robot: a 1-dof torso (revolute about the vertical) carrying two KUKA LWR-4\n")
    s.append("     arms 0.8 m apart. 15 joints: torso_joint, left_joint_1..7, right_joint_1..7.\n")
    s.append("     Kinematics/limits: docs/architecture.md section 10. Inertias: uniform solid cylinders (box for the\n")
    s.append("     torso) of the listed masses about the stated COM, see the generator's docstring.\n")
    s.append("     No joint damping/friction/armature: the plant adds those, the golden tests need none. -->\n")
    s.append('<robot name="bimanual_lwr4">\n')
    s.append("  <!-- MuJoCo URDF import: keep fixed frames (sensor, TCP) as bodies and keep visuals -->\n")
    s.append('  <mujoco>\n    <compiler discardvisual="false" fusestatic="false"/>\n  </mujoco>\n')
    s.append('  <material name="lwr_orange"><color rgba="1.0 0.5 0.1 1"/></material>\n')
    s.append('  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>\n')
    s.append('  <link name="base_link"/>\n')
    s.append(
        '  <link name="torso_link">\n'
        + inertial(tm, tcom, box(tm, a, b, c))
        + f'    <visual>\n      <origin xyz="{tcom[0]} {tcom[1]} {tcom[2]}" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{a} {b} {c}"/></geometry>\n      <material name="grey"/>\n    </visual>\n'
        "  </link>\n"
    )
    s.append(
        '  <joint name="torso_joint" type="revolute">\n    <parent link="base_link"/>\n'
        f'    <child link="torso_link"/>\n    <origin xyz="0 0 {TORSO_HEIGHT}" rpy="0 0 0"/>\n'
        '    <axis xyz="0 0 1"/>\n'
        f'    <limit lower="{-90 * DEG:.9f}" upper="{90 * DEG:.9f}" effort="200" velocity="{60 * DEG:.9f}"/>\n'
        "  </joint>\n"
    )
    s.append(arm("left", MOUNT_Y))
    s.append(arm("right", -MOUNT_Y))
    s.append("</robot>\n")
    text = "".join(s)
    path = sys.argv[1] if len(sys.argv) > 1 else "models/bimanual_lwr4.urdf"
    with open(path, "w") as f:
        f.write(text)


if __name__ == "__main__":
    main()

"""`make demo` v1 driver: the bi-manual assembly under Cartesian impedance, in simulation.

Authors the motion from the scene's geometry (``pbd_sim.scene.SceneParams`` and the plant's
start posture, as ``sim/pbd_sim/scripted.py`` does), writes it as the ``[[script]]`` of a
``pbd-ctrl`` scenario (``out/demo_scenario.toml``), runs ``pbd-ctrl run`` (which spawns and
supervises the MuJoCo plant in lockstep and writes ``out/demo.mcap``), then prints the loop
statistics, the TCP tracking error and the success criteria that the plant reports from
``pbd_sim.ground_truth``.

Phases (the plant starts with both tubes lying on the table, ``--no-grasp``; ``--in-hand``
starts with them in the hands and skips 0.):

0. home -> pre-grasp (100 mm above each tube) -> approach -> close both grippers -> lift, then
   carry both tubes to the coaxial start pose (tubes along world y, 50 mm apart);
1. insert: the right TCP moves B along its axis into A, to 95 % of the socket depth;
2. release B and lift the right hand off it, then clear the way;
3. transport: the left hand turns the joined tube upright (90 deg about world x; B slides home
   under its weight and the snap-fit latch closes) and carries it above the pedestal;
4. align over the peg, insert onto the peg (down), release A, retreat.

Every segment is Cartesian impedance (``pbd_dualarm`` eq. 28-32) on minimum-jerk TCP targets,
with null-space postures from a damped least-squares IK (``pbd_sim.scripted.ik_tcp``) that keep
the arms off their joint limits, and payload compensation of the held tubes.

Usage: ``python examples/demo_assembly.py [--binary target/release/pbd-ctrl] [--out out]``.
Exit status 0 when the ground-truth success criteria hold.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "sim"))

import mujoco  # noqa: E402

from pbd_sim.plant import Plant, PlantConfig  # noqa: E402
from pbd_sim.scripted import ik_tcp  # noqa: E402


#: the TCP stops this far above a lying tube's axis when grasping it from the table
GRASP_OFFSET = 0.01


def mat_quat(r: np.ndarray) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(r, float).flatten())
    return [float(x) for x in q]


def fmt(v) -> str:
    return "[" + ", ".join(f"{float(x):.6f}" for x in v) + "]"


def grasp_segments(table: Plant, start_q: np.ndarray, offset: float) -> list[dict]:
    """Home -> pre-grasp -> grasp both tubes lying on the table -> lift. The TCP goes to
    ``offset`` above each tube's axis, 60 mm from its bottom end (the hold of the in-hand start),
    TCP x along the tube axis (towards its mouth/tip), TCP z down."""
    d = table.data
    r_grasp = np.column_stack([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    q_grasp = mat_quat(r_grasp)
    segs = {"left": [], "right": []}
    q = np.array(start_q, float)
    out = []
    targets = {}
    for arm in ("left", "right"):
        pb = table.part_body[arm]
        p, r = d.xpos[pb].copy(), d.xmat[pb].reshape(3, 3)
        length = table.cfg.scene.length_a if arm == "left" else table.cfg.scene.length_b
        g = p + r[:, 2] * -(length - 0.06) + np.array([0.0, 0.0, offset])
        pre = g + np.array([0.0, 0.0, 0.10])
        q_pre, e1 = ik_tcp(table, arm, q, pre, r_grasp)
        q_g, e2 = ik_tcp(table, arm, q_pre, g, r_grasp)
        q = q_g
        targets[arm] = (pre, g, q_pre, q_g)
        del e1, e2
    del segs
    (lpre, lg, _, _), (rpre, rg, _, _) = targets["left"], targets["right"]
    q_pre_both = np.array(start_q, float)
    q_pre_both[1:8] = targets["left"][2][1:8]
    q_pre_both[8:] = targets["right"][2][8:]
    q_g_both = np.array(start_q, float)
    q_g_both[1:8] = targets["left"][3][1:8]
    q_g_both[8:] = targets["right"][3][8:]
    out = [
        dict(name="home", duration=0.3, gripper=[0, 0], payload_mass=[0.0, 0.0]),
        dict(name="pre_grasp", duration=2.0, left_pos=lpre, left_quat=q_grasp, right_pos=rpre, right_quat=q_grasp,
             posture=q_pre_both),
        dict(name="approach", duration=1.0, left_pos=lg, right_pos=rg, posture=q_g_both),
        dict(name="grasp", duration=0.3, gripper=[1, 1]),
        dict(name="lift", duration=1.0, left_pos=lpre, right_pos=rpre, posture=q_pre_both,
             payload_mass=[table.cfg.scene.mass_a, table.cfg.scene.mass_b]),
    ]
    return out


def author_script(plant: Plant, offset: float = 0.0) -> list[dict]:
    """The demo's segments: per-arm TCP targets (world), grippers and payloads. ``offset``: the
    tube axes lie this far below the TCPs (along TCP z) instead of through them."""
    d = plant.data
    sp = plant.cfg.scene
    pl = d.xpos[plant.tcp_body["left"]].copy()
    pr = d.xpos[plant.tcp_body["right"]].copy()
    ql = d.xquat[plant.tcp_body["left"]].copy()
    qr = d.xquat[plant.tcp_body["right"]].copy()
    # insertion direction: along the right TCP's x axis (B's axis points into A)
    axis = d.xmat[plant.tcp_body["right"]].reshape(3, 3)[:, 0].copy()
    mouth = d.site_xpos[plant.model.site("tube_a_mouth").id]
    tip = d.site_xpos[plant.model.site("tube_b_tip").id]
    gap = float((mouth - tip) @ axis)  # 50 mm at the default start
    # B goes in to 95 % of the depth and is released there: pressing on to the snap-fit latch
    # (97 %) with both hands closed would close a loop of three welds; once the tube is turned
    # upright B slides home under its weight and the latch snaps
    push = gap + 0.95 * sp.depth
    # the joined tube upright over the pedestal: left TCP x (tube axis) up, TCP z along -y (the
    # smallest turn from the start: 90 deg about world x, which keeps the wrist off its limits)
    tx, tz = np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0])
    q_place = mat_quat(np.column_stack([tx, np.cross(tz, tx), tz]))
    grasp_to_bottom = sp.length_a - plant.holds["left"].pos[0]
    above = np.array([sp.pedestal_pos[0], sp.pedestal_pos[1], sp.pedestal_top_z + grasp_to_bottom + sp.peg_length + 0.015])
    high = above + np.array([0.0, 0.0, 0.06])
    down = np.array([above[0], above[1], sp.pedestal_top_z + grasp_to_bottom - 0.004])
    # the tube axis is `offset` along TCP z (= -y when placing) from the TCP
    shift = -offset * tz
    above, high, down = above + shift, high + shift, down + shift
    # payloads: each tube's centre of mass on the TCP's x axis
    com_a = plant.holds["left"].pos[0] - 0.5 * sp.length_a
    com_b = plant.holds["right"].pos[0] - 0.5 * sp.length_b
    # joined: B's centre sits (length_b / 2 - depth) beyond A's mouth
    com_b_joined = plant.holds["left"].pos[0] + 0.5 * sp.length_b - sp.depth
    com_joined = (sp.mass_a * com_a + sp.mass_b * com_b_joined) / (sp.mass_a + sp.mass_b)
    # the right hand leaves B upwards (against its approach axis, TCP z), then moves clear of
    # the joined tube's sweep when the left hand turns it upright
    r_up = pr + push * axis + np.array([0.0, 0.0, 0.08])
    r_retreat = r_up + np.array([0.0, -0.2, 0.0])
    # null-space postures (IK on the plant's model, torso fixed) keep the arms off their limits
    q0 = plant.q()
    r_right = d.xmat[plant.tcp_body["right"]].reshape(3, 3).copy()
    r_pl = np.column_stack([tx, np.cross(tz, tx), tz])
    q_ins, _ = ik_tcp(plant, "right", q0, pr + push * axis, r_right)
    q_up, _ = ik_tcp(plant, "right", q_ins, r_up, r_right)
    q_ret, _ = ik_tcp(plant, "right", q_up, r_retreat, r_right)
    q_high, _ = ik_tcp(plant, "left", q_ret, high, r_pl)
    q_above, _ = ik_tcp(plant, "left", q_high, above, r_pl)
    q_down, _ = ik_tcp(plant, "left", q_above, down, r_pl)
    q_off, e_off = ik_tcp(plant, "left", q_down, down + np.array([0.0, 0.06, 0.02]), r_pl)
    return [
        dict(name="to_start", duration=0.3 if offset == 0.0 else 2.0, left_pos=pl, left_quat=ql, right_pos=pr,
             right_quat=qr, gripper=[1, 1], posture=q0),
        dict(name="insert", duration=1.6, right_pos=pr + push * axis, posture=q_ins),
        dict(name="settle_insert", duration=0.2),
        dict(name="release_b", duration=0.2, gripper=[1, 0], payload_mass=[sp.mass_a + sp.mass_b, 0.0],
             left_com=[com_joined, 0.0, 0.0]),
        dict(name="lift_right", duration=0.6, right_pos=r_up, posture=q_up),
        dict(name="retreat_right", duration=0.8, right_pos=r_retreat, posture=q_ret),
        dict(name="transport", duration=2.0, left_pos=high, left_quat=q_place, posture=q_high),
        dict(name="align", duration=0.6, left_pos=above, posture=q_above),
        dict(name="insert_peg", duration=1.0, left_pos=down, posture=q_down),
        dict(name="seat", duration=0.3),
        dict(name="release_a", duration=0.4, gripper=[0, 0], payload_mass=[0.0, 0.0]),
        dict(name="retreat_left", duration=0.6, left_pos=down + np.array([0.0, 0.06, 0.02]), posture=q_off),
    ], dict(com_a=com_a, com_b=com_b)


def write_scenario(path: pathlib.Path, segments: list[dict], coms: dict, log: pathlib.Path, plant_json: pathlib.Path,
                   prefix: str, plant_args: list[str]) -> float:
    duration = sum(s["duration"] for s in segments) + 0.3
    lines = [
        'mode = "script"',
        "[plant]",
        f"duration = {duration:.4f}",
        "args = [" + ", ".join(f'"{x}"' for x in ["--json", str(plant_json), *plant_args]) + "]",
        f'prefix = "{prefix}"',
        "[log]",
        f'path = "{log}"',
        "[payload]",
        "left_mass = 0.15",
        f"left_com = [{coms['com_a']:.6f}, 0.0, 0.0]",
        "right_mass = 0.12",
        f"right_com = [{coms['com_b']:.6f}, 0.0, 0.0]",
    ]
    for s in segments:
        lines.append("[[script]]")
        for k, v in s.items():
            if k == "name":
                lines.append(f'name = "{v}"')
            elif k in ("duration", "k_pos", "k_rot"):
                lines.append(f"{k} = {v}")
            elif k == "gripper":
                lines.append(f"gripper = [{int(v[0])}, {int(v[1])}]")
            else:
                lines.append(f"{k} = {fmt(v)}")
    path.write_text("\n".join(lines) + "\n")
    return duration


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "pbd-ctrl"))
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--prefix", default=f"pbd/demo-{os.getpid()}")
    ap.add_argument("--in-hand", action="store_true", help="start with the tubes in the hands (skip the grasp)")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if not os.path.exists(a.binary):
        subprocess.run(["cargo", "build", "--release", "-p", "pbd-rt-ctrl"], cwd=ROOT, check=True)
    plant = Plant(PlantConfig())
    offset = 0.0 if a.in_hand else GRASP_OFFSET
    segments, coms = author_script(plant, offset)
    if not a.in_hand:
        table = Plant(PlantConfig(grasped=(False, False)))
        segments = grasp_segments(table, plant.q(), offset) + segments
    scenario = out / "demo_scenario.toml"
    log = out / "demo.mcap"
    plant_json = out / "demo_plant.json"
    if plant_json.exists():
        plant_json.unlink()
    write_scenario(scenario, segments, coms, log, plant_json, a.prefix, [] if a.in_hand else ["--no-grasp"])
    proc = subprocess.run([a.binary, "run", "--config", str(scenario)], cwd=ROOT, capture_output=True, text=True)
    sys.stderr.write(proc.stderr)
    ctrl = next((json.loads(x)["pbd_ctrl"] for x in proc.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    if ctrl is None or not plant_json.exists():
        print(f"demo: pbd-ctrl failed (exit {proc.returncode})\n{proc.stdout}")
        return 1
    gt = json.loads(plant_json.read_text())
    c = ctrl["compute"]
    lim = gt["limits"]
    ins, seat = gt["insertion"], gt["seat"]
    no_limits = lim["joint_violations"] == 0 and lim["torque_violations"] == 0
    print(f"demo: {ctrl['ticks']} ticks, {ctrl['sim_s']:.2f} s simulated in {ctrl['wall_s']:.2f} s "
          f"({ctrl['realtime_factor']:.2f}x real time), ended by {ctrl['ended_by']}, faults {ctrl['faults']}")
    print(f"demo: tick compute p50 {c['p50_us']:.1f} us, p99 {c['p99_us']:.1f} us, p99.9 {c['p999_us']:.1f} us, "
          f"max {c['max_us']:.1f} us; plant round trip p99 {gt['lockstep']['rtt_p99_us']:.1f} us")
    print(f"demo: TCP tracking error rms {ctrl['tracking_rms_mm']:.3f} mm, max {ctrl['tracking_max_mm']:.3f} mm")
    print(f"demo: insertion depth ratio {ins['depth_ratio']:.3f} (>= 0.90), misalignment {ins['misalignment_deg']:.2f} deg "
          f"(<= 2), latched {gt['latched']}")
    print(f"demo: seat height error {seat['height_error'] * 1e3:.2f} mm, lateral {seat['lateral_error'] * 1e3:.2f} mm "
          f"(within 3 mm): {seat['success']}")
    print(f"demo: limits: joint violations {lim['joint_violations']}, torque violations {lim['torque_violations']}, "
          f"max torque ratio {lim['max_torque_ratio']:.2f}; peak contact forces {gt['peak_contact_force']}")
    ok = bool(ins["success"] and seat["success"] and no_limits)
    print(f"demo: success = {ok}  (log: {log})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
